/* The tracker's cost of a candidate segment motion (Xu, Yamasaki and
 * Aizawa, section 3: "the sum of the distance values at the positions where
 * the reference voxels of the segment move"), with the mirror term that the
 * one-sided cost needs: a limb pushed inside the torso costs nothing to the
 * paper's term, but leaves the frame's own limb surface uncovered, which the
 * mirror term charges (capped, so far-away parts cannot dominate).
 *
 * Both terms are per-voxel means so they stay comparable whatever the
 * segment's size. The mirror term never runs a distance transform per
 * candidate: the frame's surface voxels are mapped back by the inverse of
 * the candidate motion into one distance field of the segment's start
 * position, built once per segment search in a small box around it. */
#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "track/track_internal.h"
#include "volume/sample.h"
#include "volume/volume_internal.h"

void mf__segment_box_free(mf__segment_box *box)
{
    if (!box)
        return;
    free(box->occupancy);
    free(box->l1);
    free(box->euclidean);
    memset(box, 0, sizeof *box);
}

static mf_status box_reserve(mf__segment_box *box, size_t voxels, mf_error *err)
{
    if (voxels <= box->capacity)
        return MF_OK;
    mf__segment_box_free(box);
    box->occupancy = malloc(voxels);
    box->l1 = malloc(voxels * sizeof *box->l1);
    box->euclidean = malloc(voxels * sizeof *box->euclidean);
    if (!box->occupancy || !box->l1 || !box->euclidean) {
        mf__segment_box_free(box);
        return mf__error_set(err, MF_ERROR_NOMEM, "tracking: out of memory for a %zu-voxel segment box", voxels);
    }
    box->capacity = voxels;
    return MF_OK;
}

mf_status mf__segment_box_build(mf__segment_box *box, mf__segment_problem *problem, mf_distance_metric metric,
                                const mf__segment_shape *shape, int threads, mf_error *err)
{
    assert(box && problem && shape && problem->point_count > 0);
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < problem->point_count; i++) {
        for (int a = 0; a < 3; a++) {
            double v = problem->relative_points[3 * i + a];
            lo[a] = v < lo[a] ? v : lo[a];
            hi[a] = v > hi[a] ? v : hi[a];
        }
    }
    /* Beyond cap voxels from the segment every distance is capped, so the box
     * needs only that much room (plus one for rounding). */
    double pad = ceil(problem->cap) + 2;
    int32_t dims[3];
    double origin[3];
    size_t voxels = 1;
    for (int a = 0; a < 3; a++) {
        origin[a] = floor(lo[a] + problem->joint[a]) - pad;
        double extent = ceil(hi[a] + problem->joint[a]) + pad - origin[a] + 1;
        if (!(extent < 4096))
            return mf__error_set(err, MF_ERROR_LIMIT, "tracking: a segment spans %g voxels", extent);
        dims[a] = (int32_t)extent;
        voxels *= (size_t)dims[a];
        problem->box_offset[a] = problem->joint[a] - origin[a];
    }
    mf_status status = box_reserve(box, voxels, err);
    if (status != MF_OK)
        return status;
    /* The moved segment as a solid: a box voxel is inside when the inverse
     * motion takes it to one of the segment's rest voxels. (Rounding the
     * moved points instead would leave holes wherever a rotation spreads
     * them apart, and the holes would read as distance.) */
    const mf__field_view rest = {NULL, NULL, {shape->dims[0], shape->dims[1], shape->dims[2]}};
    ptrdiff_t slices = dims[2];
#pragma omp parallel for num_threads(mf__thread_team(threads)) schedule(static) if (voxels > (1u << 20))
    for (ptrdiff_t z = 0; z < slices; z++) {
        for (int32_t y = 0; y < dims[1]; y++) {
            for (int32_t x = 0; x < dims[0]; x++) {
                uint8_t inside = 0;
                for (int m = 0; m < shape->member_count && !inside; m++) {
                    const double *r = shape->rotations[m], *tr = shape->translations[m];
                    double u[3] = {origin[0] + x - tr[0], origin[1] + y - tr[1], origin[2] + (double)z - tr[2]};
                    double p[3] = {r[0] * u[0] + r[3] * u[1] + r[6] * u[2], r[1] * u[0] + r[4] * u[1] + r[7] * u[2],
                                   r[2] * u[0] + r[5] * u[1] + r[8] * u[2]};
                    size_t v = mf__field_nearest_index(&rest, p);
                    inside = v != SIZE_MAX && shape->rest_labels[v] == shape->segments[m];
                }
                box->occupancy[mf__voxel_index(dims, (size_t)x, (size_t)y, (size_t)z)] = inside;
            }
        }
    }
    memset(&problem->box, 0, sizeof problem->box);
    memcpy(problem->box.dims, dims, sizeof dims);
    if (metric == MF_DISTANCE_EUCLIDEAN) {
        status = mf__distance_compute_euclidean_threads(box->occupancy, dims, box->euclidean, threads, err);
        if (status != MF_OK)
            return status;
        problem->box.euclidean = box->euclidean;
    } else {
        mf__distance_compute_l1_threads(box->occupancy, dims, box->l1, threads);
        problem->box.l1 = box->l1;
    }
    return MF_OK;
}

/* Every sum below gives up (returns INFINITY) once it exceeds `limit`: all
 * terms are non-negative, so such a candidate cannot beat the one that set
 * the limit. The check runs every CHECK_EVERY points, in a fixed order, so
 * whether a candidate gives up never depends on timing. */
#define CHECK_EVERY 64

static MF_ALWAYS_INLINE double forward_sum(const mf__segment_problem *p, const double r[9], const double t[3],
                                           double limit, const int trilinear, const int is_l1)
{
    double sum = 0;
    for (size_t i = 0; i < p->point_count; i++) {
        const double *q = p->relative_points + 3 * i;
        double moved[3] = {r[0] * q[0] + r[1] * q[1] + r[2] * q[2] + t[0],
                           r[3] * q[0] + r[4] * q[1] + r[5] * q[2] + t[1],
                           r[6] * q[0] + r[7] * q[1] + r[8] * q[2] + t[2]};
        sum += mf__field_sample_window(&p->frame, moved, trilinear, is_l1);
        if (i % CHECK_EVERY == CHECK_EVERY - 1 && sum > limit)
            return INFINITY;
    }
    return sum;
}

/* The paper's own configuration (L1 field, nearest voxel) in integers: exact,
 * and free of the floating-point addition chain. */
static double forward_sum_l1_nearest(const mf__segment_problem *p, const double r[9], const double t[3],
                                     double limit)
{
    uint64_t sum = 0;
    const int64_t *top = p->frame_top;
    for (size_t i = 0; i < p->point_count; i++) {
        const double *q = p->relative_points + 3 * i;
        double moved[3] = {r[0] * q[0] + r[1] * q[1] + r[2] * q[2] + t[0],
                           r[3] * q[0] + r[4] * q[1] + r[5] * q[2] + t[1],
                           r[6] * q[0] + r[7] * q[1] + r[8] * q[2] + t[2]};
        /* mf__field_sample_window's rule, in integers: beyond the window, the
         * nearest window voxel's distance plus the L1 steps to it. */
        int64_t c[3], beyond = 0;
        for (int a = 0; a < 3; a++) {
            int64_t v = (int64_t)(moved[a] + (0.5 + MF__FLOOR_OFFSET)) - (int64_t)MF__FLOOR_OFFSET;
            c[a] = v < 0 ? 0 : v > top[a] ? top[a] : v;
            beyond += v > c[a] ? v - c[a] : c[a] - v;
        }
        sum += (uint64_t)beyond + p->frame.l1[mf__voxel_index(p->frame.dims, (size_t)c[0], (size_t)c[1], (size_t)c[2])];
        if (i % CHECK_EVERY == CHECK_EVERY - 1 && (double)sum > limit)
            return INFINITY;
    }
    return (double)sum;
}

/* Mean frame distance at the moved reference voxels (the problem's points:
 * all of the segment's, or its frame-0 surface ones); t: the moved joint. */
static double forward_term(const mf__segment_problem *p, const double r[9], const double t[3], double bound)
{
    double n = (double)p->point_count, limit = bound * n, sum;
    if (p->frame.l1)
        sum = p->trilinear ? forward_sum(p, r, t, limit, 1, 1) : forward_sum_l1_nearest(p, r, t, limit);
    else
        sum = p->trilinear ? forward_sum(p, r, t, limit, 1, 0) : forward_sum(p, r, t, limit, 0, 0);
    return sum / n;
}

/* Surface voxel v lies at the same distance from the moved segment as
 * R^T (v - joint - translation) + joint from the segment at the start. */
static MF_ALWAYS_INLINE double mirror_sum(const mf__segment_problem *p, const double r[9],
                                          const double translation[3], double limit, const int trilinear,
                                          const int is_l1)
{
    double sum = 0;
    for (size_t k = 0; k < p->surface_count; k++) {
        const double *w = p->relative_surface + 3 * k;
        double u[3] = {w[0] - translation[0], w[1] - translation[1], w[2] - translation[2]};
        double back[3] = {r[0] * u[0] + r[3] * u[1] + r[6] * u[2] + p->box_offset[0],
                          r[1] * u[0] + r[4] * u[1] + r[7] * u[2] + p->box_offset[1],
                          r[2] * u[0] + r[5] * u[1] + r[8] * u[2] + p->box_offset[2]};
        double d = mf__field_sample(&p->box, back, p->cap, trilinear, is_l1);
        sum += d < p->cap ? d : p->cap;
        if (k % CHECK_EVERY == CHECK_EVERY - 1 && sum > limit)
            return INFINITY;
    }
    return sum;
}

/* Capped distances counted as a whole sum plus a number of caps, both exact. */
static double mirror_sum_l1_nearest(const mf__segment_problem *p, const double r[9], const double translation[3],
                                    double limit)
{
    uint64_t sum = 0;
    size_t capped = 0;
    for (size_t k = 0; k < p->surface_count; k++) {
        const double *w = p->relative_surface + 3 * k;
        double u[3] = {w[0] - translation[0], w[1] - translation[1], w[2] - translation[2]};
        double back[3] = {r[0] * u[0] + r[3] * u[1] + r[6] * u[2] + p->box_offset[0],
                          r[1] * u[0] + r[4] * u[1] + r[7] * u[2] + p->box_offset[1],
                          r[2] * u[0] + r[5] * u[1] + r[8] * u[2] + p->box_offset[2]};
        size_t v = mf__field_nearest_index(&p->box, back);
        if (v != SIZE_MAX && p->box.l1[v] < p->cap)
            sum += p->box.l1[v];
        else
            capped++;
        if (k % CHECK_EVERY == CHECK_EVERY - 1 && (double)sum + p->cap * (double)capped > limit)
            return INFINITY;
    }
    return (double)sum + p->cap * (double)capped;
}

/* Mean capped distance of the segment's frame surface voxels to the moved segment. */
static double mirror_term(const mf__segment_problem *p, const double r[9], const double translation[3],
                          double bound)
{
    double m = (double)p->surface_count, limit = bound * m, sum;
    if (p->box.l1)
        sum = p->trilinear ? mirror_sum(p, r, translation, limit, 1, 1)
                           : mirror_sum_l1_nearest(p, r, translation, limit);
    else
        sum = p->trilinear ? mirror_sum(p, r, translation, limit, 1, 0)
                           : mirror_sum(p, r, translation, limit, 0, 0);
    return sum / m;
}

double mf__segment_cost(const mf__segment_problem *problem, const double rotation[9],
                        const double translation[3], double bound)
{
    double moved_joint[3];
    for (int a = 0; a < 3; a++)
        moved_joint[a] = problem->joint[a] + translation[a];
    double cost = forward_term(problem, rotation, moved_joint, bound);
    if (problem->surface_count > 0 && cost <= bound) {
        double mirror_bound = (bound - cost) / problem->reverse_weight;
        cost += problem->reverse_weight * mirror_term(problem, rotation, translation, mirror_bound);
    }
    return cost > bound ? INFINITY : cost;
}
