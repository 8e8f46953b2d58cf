/* Non-rigid endpoint refinement: a correction on top of the articulated
 * motion of Xu, Yamasaki and Aizawa, "Frame Rate Up-conversion in Time-
 * Varying Mesh by Motion Information" (section 4 moves mesh t1 to t2 by the
 * ten segments' rigid motions, Eq. 1, and blends, Eq. 3). Beyond the paper:
 * what ten rigid segments cannot follow (clothing, skin, breathing, and the
 * tracker's residual) is measured at s = 1 and spread over the mid-frames.
 *
 * One round, as in one step of non-rigid ICP with a membrane prior:
 *  1. match: every moved vertex takes its closest point on mesh t2
 *     (mf_surface_index_nearest, exact, in the first round; later rounds
 *     project onto the triangle matched first, point-to-plane ICP's
 *     linearisation); the match is rejected when it lies farther than
 *     max_distance (a limb the fit lost, a part of t2 that t1 does not
 *     have), when mesh t2's triangle there faces away from the moved
 *     vertex's normal (at the articulated pose, before any correction: the
 *     far side of a thin part, a neighbouring limb),
 *     or when the offset leaves that triangle more than 60 degrees off its
 *     normal (the closest point is on an edge: the rim of a hole in t2,
 *     which would drag the vertex sideways);
 *  2. fill: rejected vertices take the mean offset of their already known
 *     neighbours, ring after ring outwards from the matched ones (a breadth-
 *     first order, so the result does not depend on the vertex order of a
 *     ring); a component with no match at all keeps a zero offset;
 *  3. smooth: Jacobi passes of the umbrella operator,
 *     d_i <- d_i + lambda (mean_j d_j - d_i), lambda = 1/2, over mesh t1's
 *     edges: closest points on a coarse t2 jump from one triangle to the next,
 *     and the smoothing keeps neighbouring vertices moving together.
 * The next round matches again from the corrected positions, so the field
 * converges onto the surface while each round's residual is smoothed.
 * The defaults (10 voxels, cosine 0.3, 2 passes, 6 rounds) measured best
 * on CesiumMan (bench/fidelity.sh; 4 passes and 4 rounds cost about as much
 * and leave mid-frames 2% farther from the held-out frames, and the last
 * one farther from the next input than the step between mid-frames).
 * Every step writes only its own vertex's entry (reads come from the
 * previous state), so the result is the same for any number of threads.
 * Cost: the first round's exact queries are most of it (they run in Morton
 * order of the moved vertices, for the cache); later rounds project onto
 * the triangles found then and take their normals from the index. */
#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "base/mathx.h"
#include "base/morton.h"
#include "base/radix_sort.h"

#define SMOOTHING_LAMBDA 0.5
#define MAX_OBLIQUITY_DEGREES 60.0
#define OBLIQUE_FLOOR_VOXELS 0.05
/* Queries are under 1 us each: threads pay off above a few thousand vertices. */
#define PARALLEL_VERTICES 2048

typedef struct refine_params {
    double max_distance; /* mesh units */
    double min_normal_dot;
    int smoothing_passes;
    int iterations;
    int displacement;
    int colors;
    double max_obliquity_cos; /* offsets leaving the t2 triangle more obliquely are rejected */
    double oblique_floor;     /* mesh units: shorter offsets have no direction to test */
} refine_params;

/* The defaults, written here only (the command-line help prints them). */
void mf_refine_options_default(mf_refine_options *out_options)
{
    memset(out_options, 0, sizeof *out_options);
    out_options->max_distance = 10.0;
    out_options->min_normal_dot = 0.3;
    out_options->smoothing_passes = 2;
    out_options->iterations = 6;
}

/* The caller's options (the defaults for NULL), checked. */
static mf_status resolve_params(const mf_refine_options *options, double scale, refine_params *out, mf_error *err)
{
    mf_refine_options o;
    if (options)
        o = *options;
    else
        mf_refine_options_default(&o);
    if (!(o.max_distance >= 0) || o.smoothing_passes < 0 || o.iterations < 1 || isnan(o.min_normal_dot))
        return mf__error_set(err, MF_ERROR_INVALID,
                             "refine: distance %g, normal cosine %g, %d smoothing passes, %d iterations (the "
                             "distance and passes must be >= 0, the iterations >= 1)",
                             o.max_distance, o.min_normal_dot, o.smoothing_passes, o.iterations);
    out->max_distance = o.max_distance * scale;
    out->min_normal_dot = o.min_normal_dot;
    out->smoothing_passes = o.smoothing_passes;
    out->iterations = o.iterations;
    out->displacement = !o.no_displacement;
    out->colors = !o.no_colors;
    out->max_obliquity_cos = cos(MAX_OBLIQUITY_DEGREES * MF_PI / 180.0);
    out->oblique_floor = OBLIQUE_FLOOR_VOXELS * scale;
    return MF_OK;
}

/* ------------------------------------------------------ mesh adjacency */

/* Vertex neighbours over the triangle edges, compressed rows, each row
 * ascending and without repeats. */
typedef struct adjacency {
    uint32_t *start; /* vertex_count + 1 */
    uint32_t *neighbours;
} adjacency;

static void adjacency_release(adjacency *a)
{
    free(a->start);
    free(a->neighbours);
    memset(a, 0, sizeof *a);
}

static int compare_u32(const void *x, const void *y)
{
    uint32_t a = *(const uint32_t *)x, b = *(const uint32_t *)y;
    return (a > b) - (a < b);
}

/* A row holds a vertex's neighbours: half a dozen entries, for which
 * insertion sort is quickest; a fan's hub may have thousands. */
static void sort_row(uint32_t *row, uint32_t count)
{
    if (count > 32) {
        qsort(row, count, sizeof *row, compare_u32);
        return;
    }
    for (uint32_t i = 1; i < count; i++) {
        uint32_t value = row[i], j = i;
        for (; j > 0 && row[j - 1] > value; j--)
            row[j] = row[j - 1];
        row[j] = value;
    }
}

static mf_status adjacency_build(const mf_mesh *mesh, adjacency *out, mf_error *err)
{
    memset(out, 0, sizeof *out);
    const uint32_t n = mesh->vertex_count;
    size_t slots;
    if (mf__mul_size(mesh->triangle_count, 6, &slots) || slots > UINT32_MAX)
        return mf__error_set(err, MF_ERROR_LIMIT, "too many triangles (%u) for the refinement", mesh->triangle_count);
    out->start = calloc((size_t)n + 1, sizeof *out->start);
    out->neighbours = malloc((slots + 1) * sizeof *out->neighbours);
    uint32_t *fill = malloc(((size_t)n + 1) * sizeof *fill);
    if (!out->start || !out->neighbours || !fill) {
        free(fill);
        adjacency_release(out);
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory for the adjacency of %u vertices", n);
    }
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        const uint32_t *tri = mesh->triangles + 3 * (size_t)t;
        for (int e = 0; e < 3; e++) {
            if (tri[e] == tri[(e + 1) % 3])
                continue;
            out->start[tri[e] + 1]++;
            out->start[tri[(e + 1) % 3] + 1]++;
        }
    }
    for (uint32_t v = 0; v < n; v++)
        out->start[v + 1] += out->start[v];
    memcpy(fill, out->start, ((size_t)n + 1) * sizeof *fill);
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        const uint32_t *tri = mesh->triangles + 3 * (size_t)t;
        for (int e = 0; e < 3; e++) {
            uint32_t a = tri[e], b = tri[(e + 1) % 3];
            if (a == b)
                continue;
            out->neighbours[fill[a]++] = b;
            out->neighbours[fill[b]++] = a;
        }
    }
    /* Compact each row in place, keeping the first of repeats (fill now
     * marks the row a vertex was last kept in), then sort what is left. */
    uint32_t *kept_in = fill, write = 0;
    for (uint32_t v = 0; v < n; v++)
        kept_in[v] = UINT32_MAX;
    for (uint32_t v = 0; v < n; v++) {
        uint32_t begin = out->start[v], end = out->start[v + 1];
        out->start[v] = write;
        for (uint32_t i = begin; i < end; i++) {
            uint32_t u = out->neighbours[i];
            if (kept_in[u] == v)
                continue;
            kept_in[u] = v;
            out->neighbours[write++] = u;
        }
        sort_row(out->neighbours + out->start[v], write - out->start[v]);
    }
    out->start[n] = write;
    free(fill);
    return MF_OK;
}

/* -------------------------------------------------------------- normals */

static void triangle_normal(const float *positions, const uint32_t *tri, double out[3])
{
    const float *a = positions + 3 * (size_t)tri[0], *b = positions + 3 * (size_t)tri[1],
                *c = positions + 3 * (size_t)tri[2];
    double ab[3] = {(double)b[0] - a[0], (double)b[1] - a[1], (double)b[2] - a[2]};
    double ac[3] = {(double)c[0] - a[0], (double)c[1] - a[1], (double)c[2] - a[2]};
    mf_v3_cross(out, ab, ac);
}

/* Area-weighted vertex normals of mesh t1's triangles at the moved
 * positions (unit length, zero for a vertex in no triangle of non-zero
 * area). Accumulated in triangle order, so deterministic. */
static void vertex_normals(const mf_mesh *mesh, const float *positions, double *out)
{
    memset(out, 0, 3 * (size_t)mesh->vertex_count * sizeof *out);
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        const uint32_t *tri = mesh->triangles + 3 * (size_t)t;
        double normal[3];
        triangle_normal(positions, tri, normal);
        double *na = out + 3 * (size_t)tri[0], *nb = out + 3 * (size_t)tri[1], *nc = out + 3 * (size_t)tri[2];
        mf_v3_add(na, na, normal);
        mf_v3_add(nb, nb, normal);
        mf_v3_add(nc, nc, normal);
    }
    for (uint32_t v = 0; v < mesh->vertex_count; v++)
        mf_v3_normalize(out + 3 * (size_t)v);
}

/* ------------------------------------------------------------- matching */

/* The state of one refinement, released in one place. */
typedef struct refine_work {
    adjacency adj;
    double *position; /* 3 per vertex: moved + the field so far */
    double *normal;   /* 3 per vertex */
    double *offset;   /* 3 per vertex: this round's field */
    double *scratch;  /* 3 per vertex: Jacobi buffer */
    double *distance; /* per vertex: this round's match distance, NaN where rejected */
    uint32_t *order;  /* breadth-first fill order */
    int32_t *ring;    /* per vertex: fill ring, -1 unknown */
    uint32_t *matched_triangle; /* per vertex: mesh t2's triangle of the first match, UINT32_MAX for none yet */
    uint32_t *query_order;      /* the vertices in Morton order of their moved positions */
    uint64_t *sort_keys;        /* 2 per vertex: their Morton codes, and the sort's room */
    double inverse_degree[64];  /* 1 / k, for the smoothing's means */
} refine_work;

static void work_release(refine_work *w)
{
    adjacency_release(&w->adj);
    free(w->position);
    free(w->normal);
    free(w->offset);
    free(w->scratch);
    free(w->distance);
    free(w->order);
    free(w->ring);
    free(w->matched_triangle);
    free(w->query_order);
    free(w->sort_keys);
}

/* The unit normal of mesh t2's triangle, as the index keeps it; a sliver
 * (no reliable normal in the index) gets its own cross product normalised.
 * Returns whether it has a direction at all. */
static int target_normal(const mf_mesh *mesh_t2, const mf_surface_index *index_t2, uint32_t triangle, double out[3])
{
    if (mf_surface_index_triangle_normal(index_t2, triangle, out))
        return 1;
    triangle_normal(mesh_t2->positions, mesh_t2->triangles + 3 * (size_t)triangle, out);
    return mf_v3_normalize(out) > 0;
}

/* Barycentric colour of mesh t2 at a hit. */
static void hit_color(const mf_mesh *mesh_t2, const mf_surface_hit *hit, uint8_t out[3])
{
    const uint32_t *tri = mesh_t2->triangles + 3 * (size_t)hit->triangle;
    for (int k = 0; k < 3; k++) {
        double value = 0;
        for (int corner = 0; corner < 3; corner++)
            value += hit->barycentric[corner] * mesh_t2->colors[3 * (size_t)tri[corner] + k];
        value = floor(value + 0.5);
        out[k] = (uint8_t)(value < 0 ? 0 : value > 255 ? 255 : value);
    }
}

/* Matches every vertex at w->position: offset to its closest point on
 * mesh t2 (the first round searches the whole surface, within
 * max_distance; later rounds, from positions already corrected, project
 * onto the triangle matched first, as point-to-plane ICP does, at a
 * twentieth of the cost; a vertex without a match so far searches again),
 * or NaN distance when rejected. colors: NULL, or (in the last round) the
 * colour of mesh t2 under each matched vertex, mesh t1's own elsewhere. */
static void match_vertices(const mf_mesh *mesh_t1, const mf_mesh *mesh_t2, const mf_surface_index *index_t2,
                           const refine_params *p, refine_work *w, uint8_t *colors)
{
    const long long n = (long long)mesh_t1->vertex_count;
#pragma omp parallel for schedule(dynamic, 256) if (n > PARALLEL_VERTICES)
    for (long long k = 0; k < n; k++) {
        const long long v = w->query_order[k];
        const double *x = w->position + 3 * v;
        uint32_t *triangle = &w->matched_triangle[v];
        double *offset = w->offset + 3 * v;
        w->distance[v] = NAN;
        mf_v3_set(offset, 0, 0, 0);
        if (colors)
            memcpy(colors + 3 * v, mesh_t1->colors + 3 * v, 3);
        mf_surface_hit hit;
        int found;
        if (*triangle != UINT32_MAX) {
            mf_surface_index_project(index_t2, *triangle, x, &hit);
            found = hit.distance < p->max_distance;
        } else {
            /* The first round, or a vertex nothing was found for yet: the
             * filled-in offset may have brought it within reach. */
            found = mf_surface_index_nearest(index_t2, x, p->max_distance, &hit);
        }
        if (!found) {
            *triangle = UINT32_MAX;
            continue;
        }
        /* Rejections below keep the triangle: the next round projects onto it again. */
        *triangle = hit.triangle;
        double target[3];
        int has_normal = target_normal(mesh_t2, index_t2, hit.triangle, target);
        const double *own = w->normal + 3 * v;
        /* A vertex without a normal (in no proper triangle) has no side to check. */
        if (p->min_normal_dot > -1 && has_normal && mf_v3_dot(own, own) > 0 &&
            mf_v3_dot(own, target) < p->min_normal_dot)
            continue;
        mf_v3_sub(offset, hit.point, x);
        if (has_normal && hit.distance > p->oblique_floor &&
            fabs(mf_v3_dot(offset, target)) < p->max_obliquity_cos * hit.distance) {
            mf_v3_set(offset, 0, 0, 0);
            continue;
        }
        w->distance[v] = hit.distance;
        if (colors)
            hit_color(mesh_t2, &hit, colors + 3 * v);
    }
}

/* The order of the queries: Morton order of the moved vertices (21 bits
 * an axis over their box, ties in vertex order), so that one query follows
 * another nearby and finds the index's nodes still in the cache -- a tenth
 * faster than mesh order on marching-cubes meshes. Each vertex's result is
 * its own, so the order changes nothing else. The sort's room: w->sort_keys
 * and w->order (not needed before the first fill). */
static void order_queries(const float *moved, uint32_t n, refine_work *w)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t v = 0; v < n; v++)
        for (int k = 0; k < 3; k++) {
            double c = moved[3 * (size_t)v + k];
            lo[k] = c < lo[k] ? c : lo[k];
            hi[k] = c > hi[k] ? c : hi[k];
        }
    double cells[3];
    for (int k = 0; k < 3; k++)
        cells[k] = hi[k] > lo[k] ? (double)MF_MORTON_CELLS / (hi[k] - lo[k]) : 0.0;
    uint64_t *keys = w->sort_keys, *scratch_keys = keys + n;
    for (uint32_t v = 0; v < n; v++) {
        const double p[3] = {moved[3 * (size_t)v], moved[3 * (size_t)v + 1], moved[3 * (size_t)v + 2]};
        keys[v] = mf__morton_code(p, lo, cells);
        w->query_order[v] = v;
    }
    mf__radix_sort(keys, w->query_order, n, scratch_keys, w->order);
}

/* Rejected vertices take the mean of their known neighbours, ring by ring
 * outwards from the matched ones (each ring reads only earlier rings). */
static void fill_rejected(uint32_t n, refine_work *w)
{
    const adjacency *a = &w->adj;
    uint32_t rejected = 0;
    for (uint32_t v = 0; v < n; v++) {
        w->ring[v] = isnan(w->distance[v]) ? -1 : 0;
        rejected += w->ring[v] < 0;
    }
    if (rejected == 0)
        return;
    /* Ring 1: rejected vertices next to a matched one; then breadth first
     * through the rejected ones (a ring's values depend only on earlier
     * rings, so the order within a ring does not matter). */
    uint32_t head = 0, tail = 0;
    for (uint32_t v = 0; v < n; v++) {
        if (w->ring[v] >= 0)
            continue;
        for (uint32_t i = a->start[v]; i < a->start[v + 1]; i++) {
            if (w->ring[a->neighbours[i]] == 0) {
                w->ring[v] = 1;
                w->order[tail++] = v;
                break;
            }
        }
    }
    while (head < tail) {
        uint32_t v = w->order[head++];
        for (uint32_t i = a->start[v]; i < a->start[v + 1]; i++) {
            uint32_t u = a->neighbours[i];
            if (w->ring[u] >= 0)
                continue;
            w->ring[u] = w->ring[v] + 1;
            w->order[tail++] = u;
        }
    }
    for (uint32_t k = 0; k < tail; k++) {
        uint32_t v = w->order[k];
        int32_t ring = w->ring[v];
        double sum[3] = {0, 0, 0};
        int count = 0;
        for (uint32_t i = a->start[v]; i < a->start[v + 1]; i++) {
            uint32_t u = a->neighbours[i];
            if (w->ring[u] >= 0 && w->ring[u] < ring) {
                mf_v3_add(sum, sum, w->offset + 3 * (size_t)u);
                count++;
            }
        }
        assert(count > 0);
        mf_v3_scale(w->offset + 3 * (size_t)v, sum, 1.0 / count);
    }
}

/* Jacobi passes of the umbrella operator over the field. */
static void smooth_field(uint32_t n, int passes, refine_work *w)
{
    const adjacency *a = &w->adj;
    const long long count = (long long)n;
    for (int pass = 0; pass < passes; pass++) {
#pragma omp parallel for schedule(static) if (count > PARALLEL_VERTICES)
        for (long long v = 0; v < count; v++) {
            const double *own = w->offset + 3 * v;
            double *out = w->scratch + 3 * v;
            uint32_t begin = a->start[v], end = a->start[v + 1];
            if (begin == end) {
                mf_v3_copy(out, own);
                continue;
            }
            /* Written out per axis: this loop is most of the refinement's own work. */
            double x = 0, y = 0, z = 0;
            for (uint32_t i = begin; i < end; i++) {
                const double *d = w->offset + 3 * (size_t)a->neighbours[i];
                x += d[0];
                y += d[1];
                z += d[2];
            }
            uint32_t degree = end - begin;
            double inverse = degree < 64 ? w->inverse_degree[degree] : 1.0 / (double)degree;
            x *= inverse;
            y *= inverse;
            z *= inverse;
            out[0] = own[0] + SMOOTHING_LAMBDA * (x - own[0]);
            out[1] = own[1] + SMOOTHING_LAMBDA * (y - own[1]);
            out[2] = own[2] + SMOOTHING_LAMBDA * (z - own[2]);
        }
        double *swap = w->offset;
        w->offset = w->scratch;
        w->scratch = swap;
    }
}

/* Mean match distance and number of matched vertices of the last match. */
static double mean_match_distance(uint32_t n, const refine_work *w, uint32_t *out_matched)
{
    double sum = 0;
    uint32_t matched = 0;
    for (uint32_t v = 0; v < n; v++) {
        if (!isnan(w->distance[v])) {
            sum += w->distance[v];
            matched++;
        }
    }
    *out_matched = matched;
    return matched ? sum / matched : 0.0;
}

/* ---------------------------------------------------------------- API */

void mf_refinement_free(mf_refinement *refinement)
{
    if (!refinement)
        return;
    free(refinement->displacements);
    free(refinement->target_colors);
    free(refinement);
}

static mf_status check_triangles(const mf_mesh *mesh, const char *name, mf_error *err)
{
    for (size_t i = 0; i < 3 * (size_t)mesh->triangle_count; i++) {
        if (mesh->triangles[i] >= mesh->vertex_count)
            return mf__error_set(err, MF_ERROR_INVALID, "%s: triangle %zu uses vertex %u of %u", name, i / 3,
                                 mesh->triangles[i], mesh->vertex_count);
    }
    return MF_OK;
}

static mf_status allocate(uint32_t n, int colors, refine_work *w, mf_refinement **out, mf_error *err)
{
    size_t vec = 3 * ((size_t)n + 1) * sizeof(double);
    w->position = malloc(vec);
    w->normal = malloc(vec);
    w->offset = malloc(vec);
    w->scratch = malloc(vec);
    w->distance = malloc(((size_t)n + 1) * sizeof *w->distance);
    w->order = malloc(((size_t)n + 1) * sizeof *w->order);
    w->ring = malloc(((size_t)n + 1) * sizeof *w->ring);
    w->matched_triangle = malloc(((size_t)n + 1) * sizeof *w->matched_triangle);
    w->query_order = malloc(((size_t)n + 1) * sizeof *w->query_order);
    w->sort_keys = malloc(2 * ((size_t)n + 1) * sizeof *w->sort_keys);
    mf_refinement *r = calloc(1, sizeof *r);
    if (r) {
        r->vertex_count = n;
        r->displacements = calloc(3 * (size_t)n + 1, sizeof *r->displacements);
        if (colors)
            r->target_colors = malloc(3 * (size_t)n + 1);
    }
    if (!w->position || !w->normal || !w->offset || !w->scratch || !w->distance || !w->order || !w->ring ||
        !w->matched_triangle || !w->query_order || !w->sort_keys || !r || !r->displacements || (colors && !r->target_colors)) {
        mf_refinement_free(r);
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory refining %u vertices", n);
    }
    *out = r;
    return MF_OK;
}

mf_status mf_refine_compute(const mf_mesh *mesh_t1, const float *moved, const mf_mesh *mesh_t2,
                            const struct mf_surface_index *index_t2, double scale,
                            const mf_refine_options *options, mf_refinement **out_refinement, mf_error *err)
{
    assert(mesh_t1 && moved && mesh_t2 && index_t2 && out_refinement);
    assert(scale > 0);
    *out_refinement = NULL;
    refine_params p;
    mf_status status = resolve_params(options, scale, &p, err);
    if (status != MF_OK)
        return status;
    const uint32_t n = mesh_t1->vertex_count;
    refine_work w;
    memset(&w, 0, sizeof w);
    mf_refinement *r = NULL;
    status = check_triangles(mesh_t1, "mesh t1", err);
    if (status == MF_OK)
        status = check_triangles(mesh_t2, "mesh t2", err);
    if (status == MF_OK)
        status = allocate(n, p.colors && mesh_t1->colors && mesh_t2->colors, &w, &r, err);
    if (status == MF_OK)
        status = adjacency_build(mesh_t1, &w.adj, err);
    if (status != MF_OK)
        goto cleanup;
    for (size_t i = 0; i < 3 * (size_t)n; i++)
        w.position[i] = moved[i];
    for (uint32_t v = 0; v < n; v++)
        w.matched_triangle[v] = UINT32_MAX;
    order_queries(moved, n, &w);
    for (int k = 1; k < 64; k++)
        w.inverse_degree[k] = 1.0 / (double)k;
    /* The facing test of every round uses the normals of the articulated
     * pose: the corrections are small and smooth, and recomputing them each
     * round cost a tenth of the refinement for no better match (a hair
     * better on every sequence of bench/fidelity.sh, issue 9). */
    vertex_normals(mesh_t1, moved, w.normal);
    /* The field is zero without displacement: one match, for the colours. */
    int rounds = p.displacement ? p.iterations : 1;
    for (int round = 0; round < rounds; round++) {
        match_vertices(mesh_t1, mesh_t2, index_t2, &p, &w, round == rounds - 1 ? r->target_colors : NULL);
        double distance = mean_match_distance(n, &w, &r->matched);
        if (round == 0)
            r->first_distance = distance;
        r->last_distance = distance;
        if (!p.displacement)
            break;
        fill_rejected(n, &w);
        smooth_field(n, p.smoothing_passes, &w);
        for (size_t i = 0; i < 3 * (size_t)n; i++)
            w.position[i] += w.offset[i];
    }
    for (size_t i = 0; i < 3 * (size_t)n; i++)
        r->displacements[i] = p.displacement ? (float)(w.position[i] - (double)moved[i]) : 0.0f;
cleanup:
    work_release(&w);
    if (status != MF_OK) {
        mf_refinement_free(r);
        r = NULL;
    }
    *out_refinement = r;
    return status;
}

void mf_refine_blend_colors(const mf_mesh *mesh_t1, const mf_refinement *refinement, double fraction,
                            uint8_t *out_colors)
{
    assert(mesh_t1 && mesh_t1->colors && refinement && refinement->target_colors && out_colors);
    assert(refinement->vertex_count == mesh_t1->vertex_count);
    assert(fraction >= 0 && fraction <= 1);
    const uint8_t *from = mesh_t1->colors, *to = refinement->target_colors;
    const size_t count = 3 * (size_t)mesh_t1->vertex_count;
    for (size_t i = 0; i < count; i++) {
        double value = (1.0 - fraction) * from[i] + fraction * to[i];
        /* value + 0.5 is positive, so truncation is floor. */
        out_colors[i] = (uint8_t)(unsigned)(value + 0.5);
    }
}
