/*
 * The spatial index of a triangle surface: closest points, nearest-surface
 * queries and uniform samples, used by the refinement (refine.c) and by the
 * surface comparison (surface_compare.c).
 *
 * - Closest point on a triangle: Ericson, "Real-Time Collision Detection"
 *   (2005), section 5.1.5, ClosestPtPointTriangle (Voronoi-region tests on
 *   the vertices, then the edges, then the face).
 * - Nearest point on a surface: a bounding-volume hierarchy over the
 *   triangles, built as a linear BVH (Lauterbach et al., "Fast BVH
 *   Construction on GPUs", 2009): the centroids sorted by 63-bit Morton
 *   code (radix sort), each range split at the highest bit in which its
 *   codes differ (the middle when they are all equal), two such levels
 *   making one node of four children whose boxes a query tests together.
 *   Searched depth-first into the nearest child, the others stacked,
 *   pruning boxes (and triangle planes) farther than the best triangle so
 *   far. Exact: it returns what a brute-force loop over every triangle
 *   returns, ties going to the lowest triangle index, whatever the tree's
 *   shape or the order of the visits.
 * - Area-weighted uniform surface sampling (triangle by binary search over
 *   the cumulative areas, point by the square-root barycentric map of Osada
 *   et al., "Shape Distributions", 2002) with the splitmix64 generator
 *   (rng.c), so the samples depend only on the mesh and the seed.
 */
#include <assert.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "base/morton.h"
#include "base/radix_sort.h"
#include "base/mathx.h"
#include "base/rng.h"
#include "base/spatial_internal.h"

#define LEAF_SIZE 2
#define BRANCHES 4 /* children per node */
#define STACK_SIZE 128
/* Deeper subtrees become one leaf, so the query stack (BRANCHES writes a level) never overflows. */
#define MAX_DEPTH ((STACK_SIZE - BRANCHES - 1) / (BRANCHES - 1))
/* Relative slack (of the mesh's bounding-box diagonal) when pruning boxes:
 * keeps rounding in the box distances from skipping the exact nearest triangle. */
#define PRUNE_SLACK 1e-9
#define PRUNE_RELATIVE 1e-12
/* sin^2 of the smallest angle below which a triangle counts as a sliver. */
#define SLIVER_SIN2 1e-10

/* A node of the tree holds the boxes of its (up to four) children, axis
 * by axis, so one query step tests them all in the same operations (lanes
 * of doubles). A missing child has an empty box, lo > hi, no point near it. */
typedef struct bvh_node {
    double lo[3][BRANCHES], hi[3][BRANCHES]; /* [axis][child] */
    uint32_t child[BRANCHES]; /* an inner child: its node index; a leaf: its first triangle slot */
    uint32_t count[BRANCHES]; /* a leaf: its number of triangles (at least 1); inner or missing: 0 */
} bvh_node;

struct mf_surface_index {
    uint32_t triangle_count;
    float *corners;           /* 9 per slot (leaf order): a, b, c, as in the mesh */
    double *normals;          /* 3 doubles per slot: unit normal; all 0 for slivers */
    uint32_t *slot_triangle;  /* slot -> triangle index in the mesh */
    uint32_t *triangle_slot;  /* triangle index -> slot */
    double *cumulative_area;  /* per triangle in mesh order: sum of areas up to and including it */
    bvh_node *nodes;
    uint32_t node_count;
    double prune_slack;       /* absolute, mesh units */
};

/* ---------------------------------------------------------------------
 * Closest point on a triangle
 * ------------------------------------------------------------------- */

static double closest_on_segment(const double p[3], const double a[3], const double b[3], double out[3],
                                 double *out_t)
{
    double ab[3], ap[3], d[3];
    mf_v3_sub(ab, b, a);
    mf_v3_sub(ap, p, a);
    double length2 = mf_v3_dot(ab, ab);
    double t = length2 > 0 ? mf_v3_dot(ap, ab) / length2 : 0.0;
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    for (int i = 0; i < 3; i++)
        out[i] = a[i] + t * ab[i];
    *out_t = t;
    mf_v3_sub(d, p, out);
    return mf_v3_dot(d, d);
}

/* The nearest point among the three edges: exact for a degenerate triangle. */
static double closest_on_edges(const double p[3], const double a[3], const double b[3], const double c[3],
                               double out_point[3], double out_bary[3])
{
    const double *ends[3][2] = {{a, b}, {b, c}, {c, a}};
    double best = INFINITY;
    for (int e = 0; e < 3; e++) {
        double q[3], t;
        double d2 = closest_on_segment(p, ends[e][0], ends[e][1], q, &t);
        if (d2 < best) {
            best = d2;
            mf_v3_copy(out_point, q);
            double w[3] = {0, 0, 0};
            w[e] = 1 - t;
            w[(e + 1) % 3] = t;
            mf_v3_copy(out_bary, w);
        }
    }
    return best;
}

static double finish(const double p[3], const double a[3], const double ab[3], const double ac[3], double v,
                     double w, double out_point[3], double out_bary[3])
{
    double d[3];
    for (int i = 0; i < 3; i++)
        out_point[i] = a[i] + v * ab[i] + w * ac[i];
    out_bary[0] = 1 - v - w;
    out_bary[1] = v;
    out_bary[2] = w;
    mf_v3_sub(d, p, out_point);
    return mf_v3_dot(d, d);
}

static double ericson_closest(const double p[3], const double a[3], const double b[3], const double c[3],
                              double out_point[3], double out_bary[3])
{
    double ab[3], ac[3], ap[3], bp[3], cp[3];
    mf_v3_sub(ab, b, a);
    mf_v3_sub(ac, c, a);
    mf_v3_sub(ap, p, a);
    double d1 = mf_v3_dot(ab, ap), d2 = mf_v3_dot(ac, ap);
    if (d1 <= 0 && d2 <= 0)
        return finish(p, a, ab, ac, 0, 0, out_point, out_bary); /* vertex a */
    mf_v3_sub(bp, p, b);
    double d3 = mf_v3_dot(ab, bp), d4 = mf_v3_dot(ac, bp);
    if (d3 >= 0 && d4 <= d3)
        return finish(p, a, ab, ac, 1, 0, out_point, out_bary); /* vertex b */
    double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0)
        return finish(p, a, ab, ac, d1 / (d1 - d3), 0, out_point, out_bary); /* edge ab */
    mf_v3_sub(cp, p, c);
    double d5 = mf_v3_dot(ab, cp), d6 = mf_v3_dot(ac, cp);
    if (d6 >= 0 && d5 <= d6)
        return finish(p, a, ab, ac, 0, 1, out_point, out_bary); /* vertex c */
    double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0)
        return finish(p, a, ab, ac, 0, d2 / (d2 - d6), out_point, out_bary); /* edge ac */
    double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        double w = (d4 - d3) / ((d4 - d3) + (d5 - d6)); /* edge bc */
        return finish(p, a, ab, ac, 1 - w, w, out_point, out_bary);
    }
    double denom = va + vb + vc;
    if (!(denom > 0))
        return closest_on_edges(p, a, b, c, out_point, out_bary);
    return finish(p, a, ab, ac, vb / denom, vc / denom, out_point, out_bary); /* inside the face */
}

/* Slivers: the region tests rest on products of nearly parallel edges.
 * out_normal: receives ab x ac. */
static int is_sliver(const double a[3], const double b[3], const double c[3], double out_normal[3])
{
    double ab[3], ac[3];
    mf_v3_sub(ab, b, a);
    mf_v3_sub(ac, c, a);
    mf_v3_cross(out_normal, ab, ac);
    return mf_v3_dot(out_normal, out_normal) <= SLIVER_SIN2 * mf_v3_dot(ab, ab) * mf_v3_dot(ac, ac);
}

double mf_triangle_closest_point(const double p[3], const double a[3], const double b[3], const double c[3],
                                 double out_point[3], double out_barycentric[3])
{
    double bary[3], n[3];
    double *weights = out_barycentric ? out_barycentric : bary;
    double best = ericson_closest(p, a, b, c, out_point, weights);
    /* For a sliver, check the edges too and keep whichever point is nearer. */
    if (is_sliver(a, b, c, n)) {
        double q[3], w[3];
        double d2 = closest_on_edges(p, a, b, c, q, w);
        if (d2 < best) {
            best = d2;
            mf_v3_copy(out_point, q);
            mf_v3_copy(weights, w);
        }
    }
    return best;
}

/* ---------------------------------------------------------------------
 * The index
 * ------------------------------------------------------------------- */

static double min_of(double x, double y) { return y < x ? y : x; }
static double max_of(double x, double y) { return y > x ? y : x; }

/* Where to split sorted codes[begin, end): at the first code with the
 * highest bit in which the range differs (a spatial median of the Morton
 * grid), or in the middle when all codes are equal. Both halves are non-empty. */
static size_t split_position(const uint64_t *codes, size_t begin, size_t end)
{
    uint64_t differ = codes[begin] ^ codes[end - 1];
    if (differ == 0)
        return begin + (end - begin) / 2;
    uint64_t bit = 1ull << 63;
    while (!(differ & bit))
        bit >>= 1;
    size_t lo = begin + 1, hi = end - 1; /* the answer lies in [lo, hi] */
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (codes[mid] & bit)
            hi = mid;
        else
            lo = mid + 1;
    }
    return lo;
}

typedef struct build_context {
    mf_surface_index *index;
    const uint64_t *codes; /* Morton code per slot, ascending */
} build_context;

/* A subtree as its parent sees it: box and reference. */
typedef struct subtree {
    double lo[3], hi[3];
    uint32_t ref, count; /* as bvh_node's child and count */
} subtree;

/* The box of the triangles in slots [begin, end). */
static void slots_box(const mf_surface_index *index, size_t begin, size_t end, subtree *out)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (const float *c = index->corners + 9 * begin; c < index->corners + 9 * end; c += 3)
        for (int k = 0; k < 3; k++) {
            lo[k] = min_of(lo[k], c[k]);
            hi[k] = max_of(hi[k], c[k]);
        }
    mf_v3_copy(out->lo, lo);
    mf_v3_copy(out->hi, hi);
}

static void set_child(bvh_node *node, int which, const subtree *child)
{
    for (int k = 0; k < 3; k++) {
        node->lo[k][which] = child->lo[k];
        node->hi[k][which] = child->hi[k];
    }
    node->child[which] = child->ref;
    node->count[which] = child->count;
}

static const subtree empty_subtree = {{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}, 0, 0};

/* Builds the subtree of slots [begin, end): a leaf, or a node at index
 * ctx->index->node_count (before its descendants) whose children are the
 * binary Morton splits two levels down (leaves stay whole). */
static void build_subtree(build_context *ctx, size_t begin, size_t end, int depth, subtree *out)
{
    mf_surface_index *index = ctx->index;
    if (end - begin <= LEAF_SIZE || depth >= MAX_DEPTH) {
        slots_box(index, begin, end, out);
        out->ref = (uint32_t)begin;
        out->count = (uint32_t)(end - begin);
        return;
    }
    uint32_t self = index->node_count++;
    size_t halves[3] = {begin, split_position(ctx->codes, begin, end), end};
    size_t bounds[BRANCHES + 1];
    int ranges = 0;
    for (int h = 0; h < 2; h++) {
        bounds[ranges++] = halves[h];
        if (halves[h + 1] - halves[h] > LEAF_SIZE)
            bounds[ranges++] = split_position(ctx->codes, halves[h], halves[h + 1]);
    }
    bounds[ranges] = end;
    *out = empty_subtree;
    for (int c = 0; c < BRANCHES; c++) {
        subtree child = empty_subtree;
        if (c < ranges)
            build_subtree(ctx, bounds[c], bounds[c + 1], depth + 1, &child);
        set_child(&index->nodes[self], c, &child);
        for (int k = 0; k < 3; k++) {
            out->lo[k] = min_of(out->lo[k], child.lo[k]);
            out->hi[k] = max_of(out->hi[k], child.hi[k]);
        }
    }
    out->ref = self;
    out->count = 0;
}

/* The tree: node 0 is the root (a mesh small enough for one leaf gets a
 * root holding just that leaf). */
static void build_tree(build_context *ctx, size_t count)
{
    subtree root;
    build_subtree(ctx, 0, count, 0, &root);
    if (root.count == 0)
        return;
    bvh_node *node = &ctx->index->nodes[ctx->index->node_count++];
    set_child(node, 0, &root);
    for (int c = 1; c < BRANCHES; c++)
        set_child(node, c, &empty_subtree);
}

static mf_status check_mesh(const mf_mesh *mesh, mf_error *err)
{
    for (uint64_t i = 0; i < 3 * (uint64_t)mesh->triangle_count; i++)
        if (mesh->triangles[i] >= mesh->vertex_count)
            return mf__error_set(err, MF_ERROR_INVALID, "triangle %llu uses vertex %u of %u",
                                 (unsigned long long)(i / 3), mesh->triangles[i], mesh->vertex_count);
    for (uint64_t i = 0; i < 3 * (uint64_t)mesh->vertex_count; i++)
        if (!isfinite(mesh->positions[i]))
            return mf__error_set(err, MF_ERROR_INVALID, "vertex %llu has a coordinate that is not finite",
                                 (unsigned long long)(i / 3));
    return MF_OK;
}

static double triangle_area(const double *corner)
{
    double ab[3], ac[3], n[3];
    mf_v3_sub(ab, corner + 3, corner);
    mf_v3_sub(ac, corner + 6, corner);
    mf_v3_cross(n, ab, ac);
    return 0.5 * mf_v3_length(n);
}

static void load_corners(const mf_mesh *mesh, size_t triangle, double out[9])
{
    for (size_t v = 0; v < 3; v++)
        for (size_t k = 0; k < 3; k++)
            out[3 * v + k] = mesh->positions[3 * (size_t)mesh->triangles[3 * triangle + v] + k];
}

/* Three times the centroid: the tree needs only the order of the centroids. */
static void centroid_sum(const double corner[9], double out[3])
{
    for (int k = 0; k < 3; k++)
        out[k] = corner[k] + corner[3 + k] + corner[6 + k];
}

/* Areas and Morton codes of the centroids of every triangle, in mesh order
 * (centroids: 3 per triangle, scratch); returns the diagonal of the mesh's
 * bounding box. */
static double measure_triangles(const mf_mesh *mesh, mf_surface_index *index, double *centroids, uint64_t *codes)
{
    double total = 0, lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    double centroid_lo[3] = {INFINITY, INFINITY, INFINITY}, centroid_hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t t = 0; t < index->triangle_count; t++) {
        double corner[9], *centroid = centroids + 3 * t;
        load_corners(mesh, t, corner);
        centroid_sum(corner, centroid);
        for (int k = 0; k < 3; k++) {
            lo[k] = min_of(lo[k], min_of(min_of(corner[k], corner[3 + k]), corner[6 + k]));
            hi[k] = max_of(hi[k], max_of(max_of(corner[k], corner[3 + k]), corner[6 + k]));
            centroid_lo[k] = min_of(centroid_lo[k], centroid[k]);
            centroid_hi[k] = max_of(centroid_hi[k], centroid[k]);
        }
        total += triangle_area(corner);
        index->cumulative_area[t] = total;
        index->slot_triangle[t] = (uint32_t)t;
    }
    double cells_per_unit[3];
    for (int k = 0; k < 3; k++) {
        double extent = centroid_hi[k] - centroid_lo[k];
        cells_per_unit[k] = extent > 0 ? (double)MF_MORTON_CELLS / extent : 0.0;
    }
    for (size_t t = 0; t < index->triangle_count; t++)
        codes[t] = mf__morton_code(centroids + 3 * t, centroid_lo, cells_per_unit);
    double diagonal[3];
    mf_v3_sub(diagonal, hi, lo);
    return mf_v3_length(diagonal);
}

/* The corners of the triangle in a slot, in double. */
static void slot_corners(const mf_surface_index *index, size_t slot, double out[9])
{
    const float *c = index->corners + 9 * slot;
    out[0] = c[0], out[1] = c[1], out[2] = c[2];
    out[3] = c[3], out[4] = c[4], out[5] = c[5];
    out[6] = c[6], out[7] = c[7], out[8] = c[8];
}

/* The unit normal of the triangle in each slot, zero for a sliver. */
static void compute_normals(mf_surface_index *index)
{
    for (size_t slot = 0; slot < index->triangle_count; slot++) {
        double corner[9], *normal = index->normals + 3 * slot;
        slot_corners(index, slot, corner);
        if (is_sliver(corner, corner + 3, corner + 6, normal))
            mf_v3_set(normal, 0, 0, 0);
        else
            mf_v3_normalize(normal);
    }
}

/* What the build needs for a while: per triangle, its centroid (times
 * three) and its Morton code, and the radix sort's room. */
typedef struct build_scratch {
    double *centroids;
    uint64_t *codes, *sorted_codes;
    uint32_t *sorted_ids;
} build_scratch;

static void scratch_release(build_scratch *scratch)
{
    free(scratch->centroids);
    free(scratch->codes);
    free(scratch->sorted_codes);
    free(scratch->sorted_ids);
}

/* The triangles in Morton order of their centroids (scratch->codes, in
 * mesh order, sorted in place), their corners copied in that (leaf) order
 * so a leaf's triangles sit side by side, the tree, and the normals. */
static void arrange_and_build(const mf_mesh *mesh, mf_surface_index *index, build_scratch *scratch)
{
    size_t count = index->triangle_count;
    mf__radix_sort(scratch->codes, index->slot_triangle, count, scratch->sorted_codes, scratch->sorted_ids);
    for (size_t slot = 0; slot < count; slot++) {
        uint32_t triangle = index->slot_triangle[slot];
        for (size_t v = 0; v < 3; v++)
            memcpy(index->corners + 9 * slot + 3 * v,
                   mesh->positions + 3 * (size_t)mesh->triangles[3 * (size_t)triangle + v], 3 * sizeof(float));
        index->triangle_slot[triangle] = (uint32_t)slot;
    }
    build_context ctx = {index, scratch->codes};
    build_tree(&ctx, count);
    compute_normals(index);
}

mf_status mf_surface_index_build(const mf_mesh *mesh, mf_surface_index **out_index, mf_error *err)
{
    assert(mesh && out_index);
    *out_index = NULL;
    mf_status status = check_mesh(mesh, err);
    if (status != MF_OK)
        return status;
    size_t count = mesh->triangle_count, bytes;
    if (count == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "the mesh has no triangles");
    if (mf__mul_size(count, sizeof(bvh_node), &bytes) || count > UINT32_MAX / 2)
        return mf__error_set(err, MF_ERROR_LIMIT, "too many triangles for the surface index (%zu)", count);

    mf_surface_index *index = calloc(1, sizeof *index);
    build_scratch scratch = {malloc(count * 3 * sizeof(double)), malloc(count * sizeof(uint64_t)),
                             malloc(count * sizeof(uint64_t)), malloc(count * sizeof(uint32_t))};
    if (index) {
        index->triangle_count = (uint32_t)count;
        index->corners = malloc(count * 9 * sizeof *index->corners);
        index->normals = malloc(count * 3 * sizeof *index->normals);
        index->slot_triangle = malloc(count * sizeof *index->slot_triangle);
        index->triangle_slot = malloc(count * sizeof *index->triangle_slot);
        index->cumulative_area = malloc(count * sizeof *index->cumulative_area);
        /* Every node splits a range of two or more triangles: at most count - 1 of them (one at least).
         * Most of the room stays untouched (a node has up to four children). */
        index->nodes = malloc(bytes);
    }
    if (!index || !index->corners || !index->normals || !index->slot_triangle || !index->triangle_slot ||
        !index->cumulative_area || !index->nodes || !scratch.centroids || !scratch.codes || !scratch.sorted_codes ||
        !scratch.sorted_ids) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "out of memory building the surface index");
        goto cleanup;
    }
    double diagonal = measure_triangles(mesh, index, scratch.centroids, scratch.codes);
    if (!(mf_surface_index_area(index) > 0)) {
        status = mf__error_set(err, MF_ERROR_INVALID, "the mesh's triangles have no area");
        goto cleanup;
    }
    index->prune_slack = PRUNE_SLACK * max_of(diagonal, 1e-300);
    arrange_and_build(mesh, index, &scratch);
    assert(index->node_count >= 1 && index->node_count <= count);

cleanup:
    scratch_release(&scratch);
    if (status != MF_OK) {
        mf_surface_index_free(index);
        return status;
    }
    *out_index = index;
    return MF_OK;
}

void mf_surface_index_free(mf_surface_index *index)
{
    if (!index)
        return;
    free(index->corners);
    free(index->normals);
    free(index->slot_triangle);
    free(index->triangle_slot);
    free(index->cumulative_area);
    free(index->nodes);
    free(index);
}

double mf_surface_index_area(const mf_surface_index *index)
{
    assert(index);
    return index->cumulative_area[index->triangle_count - 1];
}

/* Per axis, the gap between a point and a box: the larger of lo - p and
 * p - hi, or 0 inside (written so the compiler can do it in vector lanes). */
static double axis_gap(double lo, double hi, double p)
{
    double below = lo - p, above = p - hi;
    double gap = below > 0.0 ? below : 0.0;
    return above > gap ? above : gap;
}

/* The squared distances from p to the boxes of a node's children, in the
 * same operations for all of them (two lanes of doubles at a time). */
static void child_distances2(const bvh_node *node, const double p[3], double out[BRANCHES])
{
    for (int c = 0; c < BRANCHES; c++) {
        double x = axis_gap(node->lo[0][c], node->hi[0][c], p[0]);
        double y = axis_gap(node->lo[1][c], node->hi[1][c], p[1]);
        double z = axis_gap(node->lo[2][c], node->hi[2][c], p[2]);
        out[c] = x * x + y * y + z * z;
    }
}

typedef struct nearest_state {
    double best2;   /* squared distance of the best triangle so far (or the limit) */
    double bound2;  /* boxes farther than this are skipped */
    uint32_t best_triangle;
    int found;
    double point[3], bary[3];
} nearest_state;

/* Boxes and planes farther than this (squared) cannot hold a triangle as
 * near as best2, with room for rounding (absolute and relative). */
static double prune_bound2(const mf_surface_index *index, double best2)
{
    double reach = sqrt(best2) * (1 + PRUNE_RELATIVE) + index->prune_slack;
    return min_of(reach * reach, DBL_MAX);
}

/* The squared distance from p to the triangle in a slot, and the closest
 * point: slivers (normal all zero) get the edge check that
 * mf_triangle_closest_point adds, the others exactly what it would return. */
static double slot_distance2(const mf_surface_index *index, size_t slot, const double p[3], double out_point[3],
                             double out_bary[3])
{
    const double *normal = index->normals + 3 * slot;
    double corner[9];
    slot_corners(index, slot, corner);
    return normal[0] == 0 && normal[1] == 0 && normal[2] == 0
               ? mf_triangle_closest_point(p, corner, corner + 3, corner + 6, out_point, out_bary)
               : ericson_closest(p, corner, corner + 3, corner + 6, out_point, out_bary);
}

/* Takes the triangle in slot s when it is nearer than the best so far, or
 * as near with a lower index (the order of the visits does not matter). */
static void consider_slot(const mf_surface_index *index, size_t slot, const double p[3], nearest_state *st)
{
    double q[3], w[3];
    double d2 = slot_distance2(index, slot, p, q, w);
    uint32_t triangle = index->slot_triangle[slot];
    if (d2 < st->best2 || (st->found && d2 == st->best2 && triangle < st->best_triangle)) {
        st->best2 = d2;
        st->best_triangle = triangle;
        st->found = 1;
        mf_v3_copy(st->point, q);
        mf_v3_copy(st->bary, w);
        st->bound2 = prune_bound2(index, d2);
    }
}

static void visit_leaf(const mf_surface_index *index, uint32_t first, uint32_t count, const double p[3],
                       nearest_state *st)
{
    for (uint32_t s = first; s < first + count; s++) {
        const float *corner = index->corners + 9 * (size_t)s;
        const double *normal = index->normals + 3 * (size_t)s;
        /* The distance to the triangle's plane bounds the distance to the triangle from below. */
        double offset[3] = {p[0] - corner[0], p[1] - corner[1], p[2] - corner[2]};
        double to_plane = mf_v3_dot(normal, offset);
        if (to_plane * to_plane > st->bound2)
            continue;
        consider_slot(index, s, p, st);
    }
}

/* The child with the nearest box (the first of equals), by a tournament
 * the compiler can do without branches (their outcome is a coin toss). */
static int nearest_child(const double d2[BRANCHES])
{
    _Static_assert(BRANCHES == 4, "a tournament of four");
    int left = d2[1] < d2[0], right = 2 + (d2[3] < d2[2]);
    double left_d2 = d2[left], right_d2 = d2[right];
    return right_d2 < left_d2 ? right : left;
}

/* The exact search: depth first into the nearest child, skipping subtrees
 * whose box is farther than the best triangle so far. */
static int nearest_search(const mf_surface_index *index, const double point[3], double max_distance,
                          mf_surface_hit *out_hit)
{
    nearest_state st;
    memset(&st, 0, sizeof st);
    st.best2 = max_distance < INFINITY ? max_distance * max_distance : INFINITY;
    /* Finite even without a limit, so a missing child (infinitely far) is never visited. */
    st.bound2 = max_distance < INFINITY ? prune_bound2(index, st.best2) : DBL_MAX;

    /* From the root down into the nearest child each time, the others put
     * aside on the stack with the distances to their boxes. */
    uint32_t stack_ref[STACK_SIZE], stack_count[STACK_SIZE];
    double stack_d2[STACK_SIZE];
    int top = 0;
    uint32_t ref = 0, count = 0; /* the subtree being visited: as bvh_node's child and count */
    for (;;) {
        if (count) {
            visit_leaf(index, ref, count, point, &st);
        } else {
            const bvh_node *node = &index->nodes[ref];
            double d2[BRANCHES];
            child_distances2(node, point, d2);
            int near = nearest_child(d2);
            /* The build caps the depth, so the pushes of every level fit. */
            assert(top + BRANCHES <= STACK_SIZE);
            /* Every child is written, and kept when near enough: no branches to mispredict. */
            for (int c = BRANCHES - 1; c >= 0; c--) {
                stack_ref[top] = node->child[c];
                stack_count[top] = node->count[c];
                stack_d2[top] = d2[c];
                top += (c != near) & (d2[c] <= st.bound2);
            }
            if (d2[near] <= st.bound2) {
                ref = node->child[near];
                count = node->count[near];
                continue;
            }
        }
        while (top > 0 && stack_d2[top - 1] > st.bound2)
            top--;
        if (top == 0)
            break;
        top--;
        ref = stack_ref[top];
        count = stack_count[top];
    }
    if (!st.found)
        return 0;
    mf_v3_copy(out_hit->point, st.point);
    mf_v3_copy(out_hit->barycentric, st.bary);
    out_hit->distance = sqrt(st.best2);
    out_hit->triangle = st.best_triangle;
    return 1;
}

int mf_surface_index_nearest(const mf_surface_index *index, const double point[3], double max_distance,
                             mf_surface_hit *out_hit)
{
    assert(index && point && out_hit);
    return nearest_search(index, point, max_distance, out_hit);
}

void mf_surface_index_project(const mf_surface_index *index, uint32_t triangle, const double point[3],
                              mf_surface_hit *out_hit)
{
    assert(index && point && out_hit && triangle < index->triangle_count);
    size_t slot = index->triangle_slot[triangle];
    out_hit->distance = sqrt(slot_distance2(index, slot, point, out_hit->point, out_hit->barycentric));
    out_hit->triangle = triangle;
}

int mf_surface_index_triangle_normal(const mf_surface_index *index, uint32_t triangle, double out_normal[3])
{
    assert(index && out_normal && triangle < index->triangle_count);
    const double *normal = index->normals + 3 * (size_t)index->triangle_slot[triangle];
    mf_v3_copy(out_normal, normal);
    return !(normal[0] == 0 && normal[1] == 0 && normal[2] == 0);
}

/* ---------------------------------------------------------------------
 * Sampling
 * ------------------------------------------------------------------- */

/* The first triangle whose cumulative area exceeds target (zero-area triangles are never chosen). */
static uint32_t pick_triangle(const mf_surface_index *index, double target)
{
    uint32_t lo = 0, hi = index->triangle_count - 1;
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2;
        if (index->cumulative_area[mid] > target)
            hi = mid;
        else
            lo = mid + 1;
    }
    return lo;
}

void mf_surface_index_sample(const mf_surface_index *index, uint32_t count, uint64_t seed, double *out_points)
{
    assert(index && (out_points || count == 0));
    uint64_t state = seed;
    double total = mf_surface_index_area(index);
    for (uint32_t i = 0; i < count; i++) {
        uint32_t triangle = pick_triangle(index, mf__rng_unit(&state) * total);
        const float *corner = index->corners + 9 * (size_t)index->triangle_slot[triangle];
        double s = sqrt(mf__rng_unit(&state)), r = mf__rng_unit(&state);
        double wa = 1 - s, wb = s * (1 - r), wc = s * r;
        for (int k = 0; k < 3; k++)
            out_points[3 * (size_t)i + (size_t)k] = wa * corner[k] + wb * corner[3 + k] + wc * corner[6 + k];
    }
}
