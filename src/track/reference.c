/* The tracker's reference in motion (Xu, Yamasaki and Aizawa, section 3:
 * the reference body carried forward by the pose): the rest labels and the
 * order of the reference points, the reference moved by the current pose,
 * the frame's surface voxels given to the segments by their nearest moved
 * reference voxel, and the per-segment search problem (the points that pay
 * the cost, relative to the segment's joint) with the candidate that wins
 * applied back to the pose. Used by the frame loop (track.c), recovery
 * (recover.c), re-anchoring (reanchor.c) and the diagnostics (diagnostics.c). */
#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "base/mathx.h"
#include "base/point_buckets.h"
#include "track/track_internal.h"

typedef struct point_key {
    uint32_t index;
    uint32_t interior;  /* 0 on frame 0's surface */
    double distance2;   /* from the segment's joint */
} point_key;

static int compare_point_keys(const void *a, const void *b)
{
    const point_key *x = a, *y = b;
    if (x->interior != y->interior)
        return x->interior < y->interior ? -1 : 1;
    if (x->distance2 != y->distance2)
        return x->distance2 > y->distance2 ? -1 : 1;
    return x->index < y->index ? -1 : (x->index > y->index);
}

/* The rest voxel nearest to p, or -1 outside the grid. */
static int64_t rest_voxel_of(const mf_grid *grid, const float p[3], int32_t out[3])
{
    for (int a = 0; a < 3; a++) {
        float c = p[a] + 0.5f;
        if (!(c >= 0 && c < (float)grid->dims[a]))
            return -1;
        out[a] = (int32_t)c;
    }
    return (int64_t)mf__voxel_index(grid->dims, (size_t)out[0], (size_t)out[1], (size_t)out[2]);
}

/* Paints the reference voxels into rest_labels, each at its nearest voxel
 * (a voxel reached by several keeps the last). */
void mf__tracker_paint_rest_labels(mf_tracker *t)
{
    const mf_reference_body *b = t->body;
    memset(t->rest_labels, 0xff, mf_grid_voxel_count(&b->grid));
    for (size_t i = 0; i < b->point_count; i++) {
        int32_t c[3];
        int64_t v = rest_voxel_of(&b->grid, b->points + 3 * i, c);
        if (v >= 0)
            t->rest_labels[v] = b->labels[i];
    }
}

static int rest_voxel_on_surface(const mf_tracker *t, const float p[3])
{
    const int32_t *d = t->body->grid.dims;
    int32_t c[3];
    if (rest_voxel_of(&t->body->grid, p, c) < 0)
        return 1;
    int32_t x = c[0], y = c[1], z = c[2];
    if (x == 0 || y == 0 || z == 0 || x + 1 == d[0] || y + 1 == d[1] || z + 1 == d[2])
        return 1;
    size_t v = mf__voxel_index(d, (size_t)x, (size_t)y, (size_t)z);
    size_t sy = (size_t)d[0], sz = sy * (size_t)d[1];
    return t->rest_labels[v - 1] == 0xff || t->rest_labels[v + 1] == 0xff || t->rest_labels[v - sy] == 0xff ||
           t->rest_labels[v + sy] == 0xff || t->rest_labels[v - sz] == 0xff || t->rest_labels[v + sz] == 0xff;
}

/* Orders each segment's voxels so that a candidate's cost grows fastest:
 * the surface (where the cost is paid) first, far from the joint (where a
 * turn moves voxels most) first. The order is fixed, so sums stay
 * deterministic; a bounded evaluation then gives up early. */
mf_status mf__tracker_order_points(mf_tracker *t)
{
    const mf_reference_body *b = t->body;
    point_key *keys = malloc((b->point_count + 1) * sizeof *keys);
    if (!keys)
        return MF_ERROR_NOMEM;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        size_t lo = b->segment_start[s], hi = b->segment_start[s + 1];
        t->surface_points[s] = 0;
        for (size_t i = lo; i < hi; i++) {
            const float *p = b->points + 3 * i;
            const double q[3] = {p[0], p[1], p[2]};
            double d[3];
            mf_v3_sub(d, q, t->rest.joints[s]);
            keys[i].index = (uint32_t)i;
            keys[i].interior = !rest_voxel_on_surface(t, p);
            keys[i].distance2 = mf_v3_dot(d, d);
            t->surface_points[s] += !keys[i].interior;
        }
        qsort(keys + lo, hi - lo, sizeof *keys, compare_point_keys);
    }
    for (size_t i = 0; i < b->point_count; i++)
        t->point_order[i] = keys[i].index;
    free(keys);
    return MF_OK;
}

void mf__tracker_move_reference(mf_tracker *t)
{
    const mf_reference_body *b = t->body;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        double r[9], tr[3];
        mf_pose_segment_transform(&t->rest, &t->pose, s, r, tr);
        /* Serial: a few microseconds of work, less than a parallel region costs. */
        size_t lo = b->segment_start[s], hi = b->segment_start[s + 1];
        for (size_t i = lo; i < hi; i++) {
            const double p[3] = {b->points[3 * i], b->points[3 * i + 1], b->points[3 * i + 2]};
            mf_mat3_apply(r, p, t->moved + 3 * i);
            mf_v3_add(t->moved + 3 * i, t->moved + 3 * i, tr);
        }
    }
}

void mf__voxel_coordinates(const mf_grid *grid, uint32_t index, double out[3])
{
    uint32_t nx = (uint32_t)grid->dims[0], ny = (uint32_t)grid->dims[1];
    out[0] = (double)(index % nx);
    out[1] = (double)((index / nx) % ny);
    out[2] = (double)(index / (nx * ny));
}

/* Gives each surface voxel of the frame the segment of its nearest moved
 * reference voxel, and groups the surface voxels by segment. */
mf_status mf__tracker_assign_surface(mf_tracker *t, const mf_volume *volume, mf_error *err)
{
    size_t n = volume->surface_count;
    if (n > t->surface_capacity) {
        free(t->surface_order);
        free(t->surface_label);
        free(t->surface_gap2_found);
        free(t->surface_gap2);
        free(t->relative_surface);
        t->surface_order = malloc(n * sizeof *t->surface_order);
        t->surface_label = malloc(n);
        t->surface_gap2_found = malloc(n * sizeof *t->surface_gap2_found);
        t->surface_gap2 = malloc(n * sizeof *t->surface_gap2);
        t->relative_surface = malloc(n * 3 * sizeof *t->relative_surface);
        t->surface_capacity = n;
        if (!t->surface_order || !t->surface_label || !t->surface_gap2_found || !t->surface_gap2 ||
            !t->relative_surface) {
            t->surface_capacity = 0;
            return mf__error_set(err, MF_ERROR_NOMEM, "tracking: out of memory for %zu surface voxels", n);
        }
    }
    mf__tracker_move_reference(t);
    mf__point_buckets *buckets = &t->buckets;
    mf_status status = mf__point_buckets_build(buckets, volume->grid.dims, ASSIGNMENT_CELL, t->moved,
                                            t->body->point_count, err);
    if (status != MF_OK)
        return status;
    const uint8_t *labels = t->body->labels;
    ptrdiff_t count = (ptrdiff_t)n;
#pragma omp parallel for num_threads(t->options.threads) schedule(dynamic, 256)
    for (ptrdiff_t k = 0; k < count; k++) {
        double v[3];
        mf__voxel_coordinates(&volume->grid, volume->surface[k], v);
        double gap2;
        t->surface_label[k] = labels[mf__point_buckets_nearest(buckets, v, &gap2)];
        t->surface_gap2_found[k] = (float)gap2;
    }
    size_t next[MF_SEGMENT_COUNT], counts[MF_SEGMENT_COUNT] = {0};
    for (size_t k = 0; k < n; k++)
        counts[t->surface_label[k]]++;
    t->surface_start[0] = 0;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        t->surface_start[s + 1] = t->surface_start[s] + counts[s];
        next[s] = t->surface_start[s];
    }
    for (size_t k = 0; k < n; k++) {
        size_t slot = next[t->surface_label[k]]++;
        t->surface_order[slot] = volume->surface[k];
        t->surface_gap2[slot] = t->surface_gap2_found[k];
    }
    return MF_OK;
}

int mf__segment_is_descendant(int segment, int ancestor)
{
    for (int s = segment; s >= 0; s = mf_segment_parent(s)) {
        if (s == ancestor)
            return 1;
    }
    return 0;
}

/* The members of the search (the segment, and with_children the children
 * it carries) and their motions at the current pose; the segment's joint. */
static void pose_members(const mf_tracker *t, int segment, int with_children, mf__segment_shape *shape,
                         double out_joint[3])
{
    shape->rest_labels = t->rest_labels;
    memcpy(shape->dims, t->body->grid.dims, sizeof shape->dims);
    shape->member_count = 0;
    for (int s = segment; s < MF_SEGMENT_COUNT; s++) {
        if (s == segment || (with_children && mf__segment_is_descendant(s, segment)))
            shape->segments[shape->member_count++] = s;
    }
    double tr0[3];
    mf_pose_segment_transform(&t->rest, &t->pose, segment, shape->rotations[0], tr0);
    mf_mat3_apply(shape->rotations[0], t->rest.joints[segment], out_joint);
    mf_v3_add(out_joint, out_joint, tr0);
    for (int m = 0; m < shape->member_count; m++)
        mf_pose_segment_transform(&t->rest, &t->pose, shape->segments[m], shape->rotations[m],
                                  shape->translations[m]);
}

/* The members' reference voxels at the current pose, relative to the joint,
 * into t->relative; returns how many, and the squared reach of the farthest. */
static size_t relative_points(mf_tracker *t, const mf__segment_shape *shape, const double joint[3],
                              double *out_reach2)
{
    const mf_reference_body *b = t->body;
    double reach2 = 0;
    size_t n = 0;
    for (int m = 0; m < shape->member_count; m++) {
        int member = shape->segments[m];
        const double *r = shape->rotations[m], *tr = shape->translations[m];
        size_t lo = b->segment_start[member], count = b->segment_start[member + 1] - lo;
        /* Interior voxels pay only once the segment has moved by their depth;
         * the surface carries the fit (and a cost per voxel comparable with the
         * mirror term's, which is over surface voxels too). */
        if (t->options.voxels == MF_TRACK_VOXELS_SURFACE && t->surface_points[member] > 0)
            count = t->surface_points[member];
        for (size_t i = 0; i < count; i++, n++) {
            const float *q = b->points + 3 * (size_t)t->point_order[lo + i];
            const double point[3] = {q[0], q[1], q[2]};
            double *out = t->relative + 3 * n;
            mf_mat3_apply(r, point, out);
            for (int a = 0; a < 3; a++)
                out[a] += tr[a] - joint[a];
            double d2 = mf_v3_dot(out, out);
            reach2 = d2 > reach2 ? d2 : reach2;
        }
    }
    *out_reach2 = reach2;
    return n;
}

/* The frame surface voxels of the mirror term, relative to the joint, into
 * t->relative_surface: those assigned to the members and (with_children)
 * those no segment explains within reach of the joint. Returns how many. */
static size_t relative_surface(mf_tracker *t, const mf_volume *volume, const mf__segment_shape *shape,
                               const double joint[3], int with_children, double reach)
{
    size_t m = 0;
    for (int i = 0; i < shape->member_count; i++) {
        int member = shape->segments[i];
        for (size_t k = t->surface_start[member]; k < t->surface_start[member + 1]; k++) {
            double v[3];
            mf__voxel_coordinates(&volume->grid, t->surface_order[k], v);
            mf_v3_sub(t->relative_surface + 3 * m++, v, joint);
        }
    }
    if (!with_children)
        return m;
    uint16_t members = 0;
    for (int i = 0; i < shape->member_count; i++)
        members |= (uint16_t)(1u << shape->segments[i]);
    for (int other = 0; other < MF_SEGMENT_COUNT; other++) {
        if ((members >> other) & 1u)
            continue;
        for (size_t k = t->surface_start[other]; k < t->surface_start[other + 1]; k++) {
            if (!(t->surface_gap2[k] > UNEXPLAINED_GAP * UNEXPLAINED_GAP))
                continue;
            double v[3], d[3];
            mf__voxel_coordinates(&volume->grid, t->surface_order[k], v);
            mf_v3_sub(d, v, joint);
            if (mf_v3_dot(d, d) <= reach * reach)
                memcpy(t->relative_surface + 3 * m++, d, sizeof d);
        }
    }
    return m;
}

/* Sets up the cost of one segment at the current pose. with_children: the
 * segment and the children it carries are scored together (the wide search
 * of a lost limb), and the frame surface voxels that no segment explains
 * within the chain's reach join its mirror term. */
mf_status mf__tracker_prepare_problem(mf_tracker *t, int segment, int with_children, const mf_volume *volume,
                                      const mf_distance_field *field, mf__segment_problem *p, mf_error *err)
{
    memset(p, 0, sizeof *p);
    mf__segment_shape shape;
    pose_members(t, segment, with_children, &shape, p->joint);
    double reach2;
    p->point_count = relative_points(t, &shape, p->joint, &reach2);
    p->relative_points = t->relative;
    mf__field_view_of(field, &p->frame);
    for (int a = 0; a < 3; a++)
        p->frame_top[a] = (int64_t)field->grid.dims[a] - 1;
    p->trilinear = t->options.sample == MF_TRACK_SAMPLE_TRILINEAR;
    p->reverse_weight = t->options.reverse_weight;
    p->cap = t->options.cap;
    if (t->options.cost != MF_TRACK_COST_TWO_SIDED)
        return MF_OK;
    p->surface_count = relative_surface(t, volume, &shape, p->joint, with_children, sqrt(reach2) + UNEXPLAINED_GAP);
    p->relative_surface = t->relative_surface;
    if (p->surface_count == 0)
        return MF_OK;
    return mf__segment_box_build(&t->box, p, field->metric, &shape, t->options.threads, err);
}

/* Applies a segment's correction to it and to everything it carries. */
void mf__tracker_apply_candidate(mf_tracker *t, int segment, const mf__candidate *c)
{
    double q[4];
    mf__candidate_rotation(t->search.step_radians, c, q);
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        if (!mf__segment_is_descendant(s, segment))
            continue;
        double turned[4];
        mf_quat_multiply(turned, q, t->pose.rotations[s]);
        mf_quat_normalize(turned);
        mf_quat_canonicalize(turned);
        memcpy(t->pose.rotations[s], turned, sizeof turned);
    }
    if (segment == MF_SEGMENT_TORSO) {
        for (int a = 0; a < 3; a++)
            t->pose.translation[a] += c->k[3 + a];
    }
}
