/*
 * Surface metrics: how far apart two triangle surfaces are.
 *
 * - Closest point on a triangle: Ericson, "Real-Time Collision Detection"
 *   (2005), section 5.1.5, ClosestPtPointTriangle (Voronoi-region tests on
 *   the vertices, then the edges, then the face).
 * - Nearest point on a surface: a bounding-volume hierarchy over the
 *   triangles (median split of the centroids along the longest axis),
 *   searched depth-first, nearer child first, pruning boxes farther than the
 *   best triangle found so far. Exact: it returns what a brute-force loop
 *   over every triangle returns, ties going to the lowest triangle index.
 * - Area-weighted uniform surface sampling (triangle by binary search over
 *   the cumulative areas, point by the square-root barycentric map of Osada
 *   et al., "Shape Distributions", 2002) with a splitmix64 generator
 *   (Steele, Lea and Flood, "Fast splittable pseudorandom number
 *   generators", 2014), so the samples depend only on the mesh and the seed.
 * - Symmetric Chamfer distance: the mean of the two directed mean
 *   point-to-surface distances. 95th-percentile Hausdorff distance: the
 *   larger of the two directed 95th percentiles (nearest rank), which keeps
 *   the max-of-directed form of the Hausdorff distance itself.
 */
#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"
#include "mathx.h"

#define DEFAULT_SAMPLES 20000u
#define LEAF_SIZE 4 /* at least 3: then every leaf of a split node holds 2 or more, bounding the node count */
_Static_assert(LEAF_SIZE >= 3, "the node array is sized for leaves of two or more triangles");
#define STACK_SIZE 128
/* Samples on the second surface use a seed derived from the first's. */
#define SECOND_SURFACE_SEED_XOR 0xD1B54A32D192ED03ull
/* Relative slack (of the mesh's bounding-box diagonal) when pruning boxes:
 * keeps rounding in the box distances from skipping the exact nearest triangle. */
#define PRUNE_SLACK 1e-9
#define PRUNE_RELATIVE 1e-12
/* sin^2 of the smallest angle below which a triangle counts as a sliver. */
#define SLIVER_SIN2 1e-10

typedef struct bvh_node {
    double lo[3], hi[3];
    uint32_t first; /* leaf: first triangle slot; inner node: index of the right child (left is the next node) */
    uint32_t count; /* leaf: number of triangles; inner node: 0 */
} bvh_node;

struct mf_surface_index {
    uint32_t triangle_count;
    double *corners;          /* 9 doubles per slot (leaf order): a, b, c */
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

typedef struct build_context {
    mf_surface_index *index;
    const double *centroids; /* 3 per triangle, mesh order */
    const double *boxes;     /* 6 per triangle (lo, hi), mesh order */
    uint32_t *slots;         /* triangle ids being arranged into leaf order */
} build_context;

static double centroid_key(const build_context *ctx, uint32_t triangle, int axis)
{
    return ctx->centroids[3 * (size_t)triangle + (size_t)axis];
}

/* Orders by centroid along the axis, then by triangle id, so the build is deterministic. */
static int key_less(const build_context *ctx, uint32_t x, uint32_t y, int axis)
{
    double kx = centroid_key(ctx, x, axis), ky = centroid_key(ctx, y, axis);
    return kx < ky || (kx == ky && x < y);
}

static void swap_ids(uint32_t *ids, size_t i, size_t j)
{
    uint32_t t = ids[i];
    ids[i] = ids[j];
    ids[j] = t;
}

/* Hoare-style quickselect with a median-of-three pivot: afterwards
 * ids[begin..nth) <= ids[nth] <= ids[nth+1..end) in key order. */
static void select_nth(const build_context *ctx, uint32_t *ids, size_t begin, size_t end, size_t nth, int axis)
{
    while (end - begin > 2) {
        size_t mid = begin + (end - begin) / 2, last = end - 1;
        if (key_less(ctx, ids[mid], ids[begin], axis))
            swap_ids(ids, mid, begin);
        if (key_less(ctx, ids[last], ids[begin], axis))
            swap_ids(ids, last, begin);
        if (key_less(ctx, ids[last], ids[mid], axis))
            swap_ids(ids, last, mid);
        uint32_t pivot = ids[mid];
        size_t i = begin, j = last;
        for (;;) {
            while (key_less(ctx, ids[i], pivot, axis))
                i++;
            while (key_less(ctx, pivot, ids[j], axis))
                j--;
            if (i >= j)
                break;
            swap_ids(ids, i, j);
            i++;
            j--;
        }
        /* Now ids[begin..j] <= pivot <= ids[j+1..end). */
        if (nth <= j)
            end = j + 1;
        else
            begin = j + 1;
    }
    if (end - begin == 2 && key_less(ctx, ids[begin + 1], ids[begin], axis))
        swap_ids(ids, begin, begin + 1);
}

static double min_of(double x, double y) { return y < x ? y : x; }
static double max_of(double x, double y) { return y > x ? y : x; }

static void box_of_triangles(const build_context *ctx, size_t begin, size_t end, bvh_node *node,
                             double centroid_lo[3], double centroid_hi[3])
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    double clo[3] = {INFINITY, INFINITY, INFINITY}, chi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t s = begin; s < end; s++) {
        uint32_t triangle = ctx->slots[s];
        const double *box = ctx->boxes + 6 * (size_t)triangle;
        const double *centroid = ctx->centroids + 3 * (size_t)triangle;
        for (int k = 0; k < 3; k++) {
            lo[k] = min_of(lo[k], box[k]);
            hi[k] = max_of(hi[k], box[3 + k]);
            clo[k] = min_of(clo[k], centroid[k]);
            chi[k] = max_of(chi[k], centroid[k]);
        }
    }
    for (int k = 0; k < 3; k++) {
        node->lo[k] = lo[k];
        node->hi[k] = hi[k];
        centroid_lo[k] = clo[k];
        centroid_hi[k] = chi[k];
    }
}

/* Builds the subtree of slots [begin, end) at node index ctx->index->node_count. */
static void build_node(build_context *ctx, size_t begin, size_t end, int depth)
{
    mf_surface_index *index = ctx->index;
    uint32_t self = index->node_count++;
    bvh_node *node = &index->nodes[self];
    double clo[3], chi[3];
    box_of_triangles(ctx, begin, end, node, clo, chi);
    if (end - begin <= LEAF_SIZE || depth >= STACK_SIZE / 2 - 2) {
        node->first = (uint32_t)begin;
        node->count = (uint32_t)(end - begin);
        return;
    }
    int axis = 0;
    for (int k = 1; k < 3; k++)
        if (chi[k] - clo[k] > chi[axis] - clo[axis])
            axis = k;
    size_t mid = begin + (end - begin) / 2;
    select_nth(ctx, ctx->slots, begin, end, mid, axis);
    node->count = 0;
    build_node(ctx, begin, mid, depth + 1);
    index->nodes[self].first = index->node_count;
    build_node(ctx, mid, end, depth + 1);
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

/* Areas, boxes and centroids of every triangle; returns the bounding-box diagonal. */
static double measure_triangles(const mf_mesh *mesh, mf_surface_index *index, double *boxes, double *centroids)
{
    double total = 0, lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t t = 0; t < index->triangle_count; t++) {
        double corner[9], *box = boxes + 6 * t;
        load_corners(mesh, t, corner);
        for (int k = 0; k < 3; k++) {
            box[k] = min_of(min_of(corner[k], corner[3 + k]), corner[6 + k]);
            box[3 + k] = max_of(max_of(corner[k], corner[3 + k]), corner[6 + k]);
            lo[k] = min_of(lo[k], box[k]);
            hi[k] = max_of(hi[k], box[3 + k]);
            centroids[3 * t + (size_t)k] = (corner[k] + corner[3 + k] + corner[6 + k]) / 3.0;
        }
        total += triangle_area(corner);
        index->cumulative_area[t] = total;
        index->slot_triangle[t] = (uint32_t)t;
    }
    double diagonal[3];
    mf_v3_sub(diagonal, hi, lo);
    return mf_v3_length(diagonal);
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
    if (mf__mul_size(count, 9 * sizeof(double), &bytes) || count > UINT32_MAX / 2)
        return mf__error_set(err, MF_ERROR_LIMIT, "too many triangles for the surface index (%zu)", count);

    mf_surface_index *index = calloc(1, sizeof *index);
    double *centroids = NULL, *boxes = NULL;
    if (!index)
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory building the surface index");
    index->triangle_count = (uint32_t)count;
    index->corners = malloc(bytes);
    index->normals = malloc(count * 3 * sizeof *index->normals);
    index->slot_triangle = malloc(count * sizeof *index->slot_triangle);
    index->triangle_slot = malloc(count * sizeof *index->triangle_slot);
    index->cumulative_area = malloc(count * sizeof *index->cumulative_area);
    /* Leaves above one triangle hold at least two, so there are at most count - 1 nodes. */
    index->nodes = malloc(count * sizeof *index->nodes);
    centroids = malloc(count * 3 * sizeof *centroids);
    boxes = malloc(count * 6 * sizeof *boxes);
    if (!index->corners || !index->normals || !index->slot_triangle || !index->triangle_slot || !index->cumulative_area ||
        !index->nodes || !centroids || !boxes) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "out of memory building the surface index");
        goto cleanup;
    }
    double diagonal = measure_triangles(mesh, index, boxes, centroids);
    if (!(mf_surface_index_area(index) > 0)) {
        status = mf__error_set(err, MF_ERROR_INVALID, "the mesh's triangles have no area");
        goto cleanup;
    }
    index->prune_slack = PRUNE_SLACK * max_of(diagonal, 1e-300);

    build_context ctx = {index, centroids, boxes, index->slot_triangle};
    build_node(&ctx, 0, count, 0);
    assert(index->node_count <= count);
    /* Corners in leaf order, so a leaf's triangles sit side by side in memory. */
    for (size_t slot = 0; slot < count; slot++) {
        double *corner = index->corners + 9 * slot, *normal = index->normals + 3 * slot;
        load_corners(mesh, index->slot_triangle[slot], corner);
        index->triangle_slot[index->slot_triangle[slot]] = (uint32_t)slot;
        if (is_sliver(corner, corner + 3, corner + 6, normal))
            mf_v3_set(normal, 0, 0, 0);
        else
            mf_v3_normalize(normal);
    }

cleanup:
    free(centroids);
    free(boxes);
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

static double box_distance2(const bvh_node *node, const double p[3])
{
    double d2 = 0;
    for (int k = 0; k < 3; k++) {
        /* Branch-free: at most one of the two is positive. */
        double d = max_of(max_of(node->lo[k] - p[k], p[k] - node->hi[k]), 0.0);
        d2 += d * d;
    }
    return d2;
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
    return reach * reach;
}

static void visit_leaf(const mf_surface_index *index, const bvh_node *node, const double p[3], nearest_state *st)
{
    for (uint32_t s = node->first; s < node->first + node->count; s++) {
        const double *corner = index->corners + 9 * (size_t)s, *normal = index->normals + 3 * (size_t)s;
        /* The distance to the triangle's plane bounds the distance to the triangle from below. */
        double offset[3];
        mf_v3_sub(offset, p, corner);
        double to_plane = mf_v3_dot(normal, offset);
        if (to_plane * to_plane > st->bound2)
            continue;
        double q[3], w[3];
        /* Slivers (normal all zero) need the edge check that mf_triangle_closest_point adds;
         * the others get exactly what it would return. */
        double d2 = normal[0] == 0 && normal[1] == 0 && normal[2] == 0
                        ? mf_triangle_closest_point(p, corner, corner + 3, corner + 6, q, w)
                        : ericson_closest(p, corner, corner + 3, corner + 6, q, w);
        uint32_t triangle = index->slot_triangle[s];
        if (d2 < st->best2 || (st->found && d2 == st->best2 && triangle < st->best_triangle)) {
            st->best2 = d2;
            st->best_triangle = triangle;
            st->found = 1;
            mf_v3_copy(st->point, q);
            mf_v3_copy(st->bary, w);
            st->bound2 = prune_bound2(index, d2);
        }
    }
}

int mf_surface_index_nearest(const mf_surface_index *index, const double point[3], double max_distance,
                             mf_surface_hit *out_hit)
{
    assert(index && point && out_hit);
    nearest_state st;
    memset(&st, 0, sizeof st);
    st.best2 = max_distance < INFINITY ? max_distance * max_distance : INFINITY;
    st.bound2 = max_distance < INFINITY ? prune_bound2(index, st.best2) : INFINITY;

    uint32_t stack[STACK_SIZE];
    double stack_d2[STACK_SIZE];
    int top = 0;
    double root_d2 = box_distance2(&index->nodes[0], point);
    if (root_d2 <= st.bound2) {
        stack[top] = 0;
        stack_d2[top++] = root_d2;
    }
    while (top > 0) {
        top--;
        if (stack_d2[top] > st.bound2)
            continue;
        const bvh_node *node = &index->nodes[stack[top]];
        if (node->count) {
            visit_leaf(index, node, point, &st);
            continue;
        }
        uint32_t near = stack[top] + 1, far = node->first;
        double near_d2 = box_distance2(&index->nodes[near], point);
        double far_d2 = box_distance2(&index->nodes[far], point);
        if (far_d2 < near_d2) {
            uint32_t t = near;
            near = far;
            far = t;
            double td = near_d2;
            near_d2 = far_d2;
            far_d2 = td;
        }
        /* The build caps the depth, so two pushes per level always fit. */
        assert(top + 2 <= STACK_SIZE);
        if (far_d2 <= st.bound2) {
            stack[top] = far;
            stack_d2[top++] = far_d2;
        }
        if (near_d2 <= st.bound2) {
            stack[top] = near;
            stack_d2[top++] = near_d2;
        }
    }
    if (!st.found)
        return 0;
    mf_v3_copy(out_hit->point, st.point);
    mf_v3_copy(out_hit->barycentric, st.bary);
    out_hit->distance = sqrt(st.best2);
    out_hit->triangle = st.best_triangle;
    return 1;
}

/* ---------------------------------------------------------------------
 * Sampling
 * ------------------------------------------------------------------- */

static uint64_t splitmix64_next(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* Uniform in [0, 1) with 53 random bits. */
static double next_unit(uint64_t *state)
{
    return (double)(splitmix64_next(state) >> 11) * 0x1.0p-53;
}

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
        uint32_t triangle = pick_triangle(index, next_unit(&state) * total);
        const double *corner = index->corners + 9 * (size_t)index->triangle_slot[triangle];
        double s = sqrt(next_unit(&state)), r = next_unit(&state);
        double wa = 1 - s, wb = s * (1 - r), wc = s * r;
        for (int k = 0; k < 3; k++)
            out_points[3 * (size_t)i + (size_t)k] = wa * corner[k] + wb * corner[3 + k] + wc * corner[6 + k];
    }
}

/* ---------------------------------------------------------------------
 * Chamfer and Hausdorff
 * ------------------------------------------------------------------- */

/* The k-th smallest of values (0-based), reordering them: Wirth's
 * selection ("Algorithms + Data Structures = Programs", 1976). No NaNs. */
static double select_kth(double *values, size_t count, size_t kth)
{
    ptrdiff_t lo = 0, hi = (ptrdiff_t)count - 1, k = (ptrdiff_t)kth;
    while (lo < hi) {
        double pivot = values[k];
        ptrdiff_t i = lo, j = hi;
        do {
            while (values[i] < pivot)
                i++;
            while (pivot < values[j])
                j--;
            if (i <= j) {
                double t = values[i];
                values[i] = values[j];
                values[j] = t;
                i++;
                j--;
            }
        } while (i <= j);
        if (j < k)
            lo = i;
        if (k < i)
            hi = j;
    }
    return values[k];
}

/* Distances from count samples of from (seeded) to the surface of to; then
 * their mean (summed in sample order), nearest-rank 95th percentile and max. */
static mf_status directed_distance(const mf_surface_index *from, const mf_surface_index *to, uint32_t count,
                                   uint64_t seed, double *points, double *distances, mf_directed_distance *out)
{
    mf_surface_index_sample(from, count, seed, points);
    long n = (long)count;
#pragma omp parallel for schedule(dynamic, 256)
    for (long i = 0; i < n; i++) {
        mf_surface_hit hit;
        int found = mf_surface_index_nearest(to, points + 3 * i, INFINITY, &hit);
        distances[i] = found ? hit.distance : NAN;
    }
    double sum = 0, max = 0;
    for (long i = 0; i < n; i++) {
        if (!(distances[i] >= 0))
            return MF_ERROR_INTERNAL;
        sum += distances[i];
        max = max_of(max, distances[i]);
    }
    size_t rank = (size_t)ceil(0.95 * (double)n);
    out->mean = sum / (double)n;
    out->p95 = select_kth(distances, (size_t)n, rank > 0 ? rank - 1 : 0);
    out->max = max;
    return MF_OK;
}

mf_status mf_surface_compare_indexed(const mf_surface_index *a, const mf_surface_index *b,
                                     const mf_metrics_options *options, mf_surface_distance *out, mf_error *err)
{
    assert(a && b && out);
    uint32_t count = options && options->samples ? options->samples : DEFAULT_SAMPLES;
    uint64_t seed = options ? options->seed : 0;
    size_t point_bytes;
    if (mf__mul_size(count, 3 * sizeof(double), &point_bytes))
        return mf__error_set(err, MF_ERROR_LIMIT, "too many samples (%u)", count);
    double *points = malloc(point_bytes);
    double *distances = malloc((size_t)count * sizeof *distances);
    mf_status status = MF_OK;
    if (!points || !distances) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "out of memory for %u surface samples", count);
        goto cleanup;
    }
    memset(out, 0, sizeof *out);
    out->samples = count;
    if (directed_distance(a, b, count, seed, points, distances, &out->a_to_b) != MF_OK ||
        directed_distance(b, a, count, seed ^ SECOND_SURFACE_SEED_XOR, points, distances, &out->b_to_a) != MF_OK) {
        status = mf__error_set(err, MF_ERROR_INTERNAL, "a surface sample found no nearest point");
        goto cleanup;
    }
    out->chamfer = 0.5 * (out->a_to_b.mean + out->b_to_a.mean);
    out->hausdorff95 = fmax(out->a_to_b.p95, out->b_to_a.p95);

cleanup:
    free(points);
    free(distances);
    return status;
}

mf_status mf_surface_compare(const mf_mesh *a, const mf_mesh *b, const mf_metrics_options *options,
                             mf_surface_distance *out, mf_error *err)
{
    assert(a && b && out);
    mf_surface_index *index_a = NULL, *index_b = NULL;
    mf_status status = mf_surface_index_build(a, &index_a, err);
    if (status == MF_OK)
        status = mf_surface_index_build(b, &index_b, err);
    if (status == MF_OK)
        status = mf_surface_compare_indexed(index_a, index_b, options, out, err);
    mf_surface_index_free(index_a);
    mf_surface_index_free(index_b);
    return status;
}
