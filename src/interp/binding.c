/* Vertex binding (Xu, Yamasaki and Aizawa, section 4): every vertex of mesh
 * t1 takes the segment of its nearest reference point (the reference body
 * deformed to t1), found through a uniform grid of the points.
 *
 * Joint blending (beyond the paper): a vertex near the boundary between its
 * segment and an adjacent one also records that partner segment and a
 * smoothstep weight that reaches 1/2 on the boundary, which interpolate.c
 * blends with dual quaternions, so triangles across a joint neither tear
 * nor fold. */
#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "base/point_buckets.h"

/* ------------------------------------------------------------- binding */

/* Segments that share a joint with a segment: its parent and its children. */
static uint32_t adjacent_mask(int segment)
{
    uint32_t mask = 0;
    int parent = mf_segment_parent(segment);
    if (parent >= 0)
        mask |= 1u << parent;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        if (mf_segment_parent(s) == segment)
            mask |= 1u << s;
    }
    return mask;
}

static double smoothstep(double t)
{
    if (t <= 0)
        return 0;
    if (t >= 1)
        return 1;
    return t * t * (3 - 2 * t);
}

void mf_binding_free(mf_binding *binding)
{
    if (!binding)
        return;
    free(binding->segments);
    free(binding->partners);
    free(binding->partner_weights);
    free(binding);
}

static mf_status binding_allocate(uint32_t vertex_count, mf_binding **out_binding, mf_error *err)
{
    mf_binding *binding = calloc(1, sizeof *binding);
    if (binding) {
        binding->vertex_count = vertex_count;
        binding->segments = malloc((size_t)vertex_count + 1);
        binding->partners = malloc((size_t)vertex_count + 1);
        binding->partner_weights = malloc(((size_t)vertex_count + 1) * sizeof(float));
    }
    if (!binding || !binding->segments || !binding->partners || !binding->partner_weights) {
        mf_binding_free(binding);
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory binding %u vertices", vertex_count);
    }
    *out_binding = binding;
    return MF_OK;
}

/* The boundary between two labelled solids, seen from a point on the side of
 * segment a: its distance to b's points minus its distance to a's points. For
 * dense point sets such as voxels this is the distance to the boundary (the
 * nearest a point lies under the vertex, the nearest b point across the
 * boundary), and it is 0 on the boundary from either side, so the weights of
 * the two sides meet at 1/2 there. */
static void bind_vertex(const mf__point_buckets *grid, const double q[3], double blend_width, uint8_t *out_segment,
                        uint8_t *out_partner, float *out_weight)
{
    double own_distance2, other_distance2;
    size_t own = mf__point_buckets_nearest(grid, q, &own_distance2);
    assert(own != SIZE_MAX);
    uint8_t label = grid->labels[own];
    *out_segment = label;
    *out_partner = label;
    *out_weight = 0;
    if (!(blend_width > 0))
        return;
    double own_distance = sqrt(own_distance2);
    size_t other = mf__point_buckets_nearest_labelled(grid, q, adjacent_mask(label), own_distance + blend_width,
                                                   &other_distance2);
    if (other == SIZE_MAX)
        return;
    double to_boundary = sqrt(other_distance2) - own_distance;
    if (to_boundary >= blend_width)
        return;
    *out_partner = grid->labels[other];
    *out_weight = (float)(0.5 * (1.0 - smoothstep(to_boundary / blend_width)));
}

void mf_binding_options_default(mf_binding_options *out_options)
{
    memset(out_options, 0, sizeof *out_options);
    out_options->blend_width = 0.0; /* hard assignment, the paper's */
}

mf_status mf_binding_compute(const mf_mesh *mesh, const double *points, const uint8_t *labels,
                             size_t point_count, const mf_binding_options *options,
                             mf_binding **out_binding, mf_error *err)
{
    assert(mesh && out_binding && (point_count == 0 || (points && labels)));
    *out_binding = NULL;
    mf_binding_options defaults;
    if (!options) {
        mf_binding_options_default(&defaults);
        options = &defaults;
    }
    double blend_width = options->blend_width;
    if (point_count == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "no reference points to bind the mesh to");
    if (!(blend_width >= 0) || !isfinite(blend_width))
        return mf__error_set(err, MF_ERROR_INVALID, "blend width must be finite and >= 0, not %g", blend_width);
    for (size_t i = 0; i < point_count; i++) {
        if (labels[i] >= MF_SEGMENT_COUNT)
            return mf__error_set(err, MF_ERROR_INVALID, "reference point %zu has segment %u (expected 0..%d)", i,
                                 labels[i], MF_SEGMENT_COUNT - 1);
    }
    if (point_count > UINT32_MAX)
        return mf__error_set(err, MF_ERROR_LIMIT, "too many reference points (%zu)", point_count);
    for (size_t i = 0; i < 3 * point_count; i++) {
        if (!isfinite(points[i]))
            return mf__error_set(err, MF_ERROR_INVALID, "reference point %zu is not finite", i / 3);
    }
    mf__point_buckets grid = {0};
    mf_status status = mf__point_buckets_build_labelled(&grid, points, labels, point_count, err);
    if (status != MF_OK)
        return status;
    mf_binding *binding = NULL;
    status = binding_allocate(mesh->vertex_count, &binding, err);
    if (status != MF_OK) {
        mf__point_buckets_free(&grid);
        return status;
    }
    const long long vertex_count = (long long)mesh->vertex_count;
    /* Small meshes bind faster than a team of threads starts. */
#pragma omp parallel for schedule(dynamic, 256) if (vertex_count > 2048)
    for (long long v = 0; v < vertex_count; v++) {
        const float *p = mesh->positions + 3 * v;
        const double q[3] = {p[0], p[1], p[2]};
        bind_vertex(&grid, q, blend_width, &binding->segments[v], &binding->partners[v],
                    &binding->partner_weights[v]);
    }
    mf__point_buckets_free(&grid);
    *out_binding = binding;
    return MF_OK;
}
