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

#include "internal.h"
#include "track_internal.h"

void mf__field_view_of(const mf_distance_field *field, mf__field_view *out_view)
{
    assert(field && out_view);
    out_view->l1 = field->metric == MF_DISTANCE_L1 ? field->l1 : NULL;
    out_view->euclidean = field->metric == MF_DISTANCE_EUCLIDEAN ? field->euclidean : NULL;
    memcpy(out_view->dims, field->grid.dims, sizeof out_view->dims);
}

static inline double view_value(const mf__field_view *view, size_t index)
{
    return view->euclidean ? (double)view->euclidean[index] : (double)view->l1[index];
}

static inline double sample_nearest(const mf__field_view *view, const double p[3], double outside)
{
    double x = p[0] + 0.5, y = p[1] + 0.5, z = p[2] + 0.5;
    if (!(x >= 0 && y >= 0 && z >= 0 && x < view->dims[0] && y < view->dims[1] && z < view->dims[2]))
        return outside;
    size_t i = (size_t)x + (size_t)view->dims[0] * ((size_t)y + (size_t)view->dims[1] * (size_t)z);
    return view_value(view, i);
}

static inline double sample_trilinear(const mf__field_view *view, const double p[3], double outside)
{
    int32_t base[3];
    double frac[3];
    for (int a = 0; a < 3; a++) {
        if (!(p[a] >= 0 && p[a] <= (double)(view->dims[a] - 1)))
            return outside;
        int32_t i = (int32_t)p[a];
        if (i > view->dims[a] - 2)
            i = view->dims[a] - 2 < 0 ? 0 : view->dims[a] - 2;
        base[a] = i;
        frac[a] = p[a] - i;
    }
    size_t sx = 1, sy = (size_t)view->dims[0], sz = sy * (size_t)view->dims[1];
    size_t i0 = (size_t)base[0] + sy * (size_t)base[1] + sz * (size_t)base[2];
    /* A one-voxel-thick axis has no neighbour to blend with. */
    if (view->dims[0] < 2)
        sx = 0;
    if (view->dims[1] < 2)
        sy = 0;
    if (view->dims[2] < 2)
        sz = 0;
    double c00 = view_value(view, i0) * (1 - frac[0]) + view_value(view, i0 + sx) * frac[0];
    double c10 = view_value(view, i0 + sy) * (1 - frac[0]) + view_value(view, i0 + sy + sx) * frac[0];
    double c01 = view_value(view, i0 + sz) * (1 - frac[0]) + view_value(view, i0 + sz + sx) * frac[0];
    double c11 = view_value(view, i0 + sz + sy) * (1 - frac[0]) + view_value(view, i0 + sz + sy + sx) * frac[0];
    double c0 = c00 * (1 - frac[1]) + c10 * frac[1];
    double c1 = c01 * (1 - frac[1]) + c11 * frac[1];
    return c0 * (1 - frac[2]) + c1 * frac[2];
}

static inline double sample(const mf__field_view *view, const double p[3], double outside, int trilinear)
{
    return trilinear ? sample_trilinear(view, p, outside) : sample_nearest(view, p, outside);
}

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

mf_status mf__segment_box_build(mf__segment_box *box, mf__segment_problem *problem,
                                mf_distance_metric metric, mf_error *err)
{
    assert(box && problem && problem->point_count > 0);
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
    memset(box->occupancy, 0, voxels);
    for (size_t i = 0; i < problem->point_count; i++) {
        size_t index = 0, stride = 1;
        for (int a = 0; a < 3; a++) {
            double c = floor(problem->relative_points[3 * i + a] + problem->box_offset[a] + 0.5);
            index += stride * (size_t)c;
            stride *= (size_t)dims[a];
        }
        box->occupancy[index] = 1;
    }
    memset(&problem->box, 0, sizeof problem->box);
    memcpy(problem->box.dims, dims, sizeof dims);
    if (metric == MF_DISTANCE_EUCLIDEAN) {
        status = mf_distance_compute_euclidean(box->occupancy, dims, box->euclidean, err);
        if (status != MF_OK)
            return status;
        problem->box.euclidean = box->euclidean;
    } else {
        mf_distance_compute_l1(box->occupancy, dims, box->l1);
        problem->box.l1 = box->l1;
    }
    return MF_OK;
}

static double forward_term(const mf__segment_problem *p, const double r[9], const double t[3])
{
    double sum = 0;
    for (size_t i = 0; i < p->point_count; i++) {
        const double *q = p->relative_points + 3 * i;
        double moved[3] = {r[0] * q[0] + r[1] * q[1] + r[2] * q[2] + t[0],
                           r[3] * q[0] + r[4] * q[1] + r[5] * q[2] + t[1],
                           r[6] * q[0] + r[7] * q[1] + r[8] * q[2] + t[2]};
        sum += sample(&p->frame, moved, p->outside_cost, p->trilinear);
    }
    return sum / (double)p->point_count;
}

/* Surface voxel v lies at the same distance from the moved segment as
 * R^T (v - joint - translation) + joint from the segment at the start. */
static double mirror_term(const mf__segment_problem *p, const double r[9], const double translation[3])
{
    double sum = 0;
    for (size_t k = 0; k < p->surface_count; k++) {
        const double *w = p->relative_surface + 3 * k;
        double u[3] = {w[0] - translation[0], w[1] - translation[1], w[2] - translation[2]};
        double back[3] = {r[0] * u[0] + r[3] * u[1] + r[6] * u[2] + p->box_offset[0],
                          r[1] * u[0] + r[4] * u[1] + r[7] * u[2] + p->box_offset[1],
                          r[2] * u[0] + r[5] * u[1] + r[8] * u[2] + p->box_offset[2]};
        double d = sample(&p->box, back, p->cap, p->trilinear);
        sum += d < p->cap ? d : p->cap;
    }
    return sum / (double)p->surface_count;
}

double mf__segment_cost(const mf__segment_problem *problem, const double rotation[9],
                        const double translation[3])
{
    double moved_joint[3];
    for (int a = 0; a < 3; a++)
        moved_joint[a] = problem->joint[a] + translation[a];
    double cost = forward_term(problem, rotation, moved_joint);
    if (problem->surface_count > 0)
        cost += problem->reverse_weight * mirror_term(problem, rotation, translation);
    return cost;
}
