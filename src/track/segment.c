/* First-frame segmentation (Xu, Yamasaki and Aizawa, section 3: "the first
 * frame is segmented manually into the 10 body parts"): frame 0's occupied
 * voxels become the reference body, each labelled with its segment, either
 * by the nearest vertex of the user's labelled mesh or, with a rig only, by
 * the nearest bone of the skeleton tree. The points keep their exact voxel
 * centres; the tracker moves them in floating point and never re-rounds.
 * Before either builder, the rig is checked against frame 0's body (both
 * ways in one place, check_rig): a rig that does not fit the body would pivot
 * segments about empty space, or swap the sides, and the tracker would then
 * fit the wrong body without a word. */
#include <assert.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>

#include "base/internal.h"
#include "base/mathx.h"
#include "base/point_buckets.h"

/* Cell edge (voxels) of the bucket index used for nearest-vertex queries. */
#define VERTEX_CELL 4

size_t mf_reference_segment_count(const mf_reference_body *body, int segment)
{
    assert(body && segment >= 0 && segment < MF_SEGMENT_COUNT);
    return body->segment_start[segment + 1] - body->segment_start[segment];
}

void mf_reference_free(mf_reference_body *body)
{
    if (!body)
        return;
    free(body->points);
    free(body->labels);
    free(body);
}

static void voxel_of_index(const mf_grid *grid, uint32_t index, double out[3])
{
    uint32_t nx = (uint32_t)grid->dims[0], ny = (uint32_t)grid->dims[1];
    out[0] = (double)(index % nx);
    out[1] = (double)((index / nx) % ny);
    out[2] = (double)(index / (nx * ny));
}

static int voxel_inside_grid(const mf_grid *grid, const double v[3])
{
    for (int a = 0; a < 3; a++) {
        if (!(v[a] >= -0.5 && v[a] <= (double)grid->dims[a] - 0.5))
            return 0;
    }
    return 1;
}

/* ---------------------------------------------------------------------
 * Rig -> voxels: nearest bone of the tree.
 * ------------------------------------------------------------------- */

typedef struct bone {
    int segment;
    int beyond_joint_only; /* a limb bone: points behind its start belong to the parent side */
    double from[3], to[3]; /* voxel coordinates */
} bone;

enum { MAX_BONES = 16 };

/* End of a childless segment: the rig's end, or the joint pushed on along
 * the parent bone by `reach` times its length when the rig has no such end. */
static void segment_end(const mf_rig *rig, int end, int joint, int parent_joint, double reach, double out[3])
{
    if (rig->has_end[end]) {
        mf_v3_copy(out, rig->ends[end]);
        return;
    }
    double d[3];
    mf_v3_sub(d, rig->joints[joint], rig->joints[parent_joint]);
    mf_v3_scale(d, d, reach);
    mf_v3_add(out, rig->joints[joint], d);
}

static void add_bone(bone *bones, int *count, const mf_grid *grid, int segment, int beyond_joint_only,
                     const double from[3], const double to[3])
{
    bone *b = &bones[(*count)++];
    assert(*count <= MAX_BONES);
    b->segment = segment;
    b->beyond_joint_only = beyond_joint_only;
    mf_grid_world_to_voxel(grid, from, b->from);
    mf_grid_world_to_voxel(grid, to, b->to);
}

static int build_bones(const mf_grid *grid, const mf_rig *r, bone *bones)
{
    int n = 0;
    const double(*j)[3] = r->joints;
    double end[3];
    add_bone(bones, &n, grid, MF_SEGMENT_TORSO, 0, j[MF_JOINT_TORSO_CENTER], j[MF_JOINT_NECK]);
    add_bone(bones, &n, grid, MF_SEGMENT_TORSO, 0, j[MF_JOINT_TORSO_CENTER], j[MF_JOINT_LEFT_HIP]);
    add_bone(bones, &n, grid, MF_SEGMENT_TORSO, 0, j[MF_JOINT_TORSO_CENTER], j[MF_JOINT_RIGHT_HIP]);
    add_bone(bones, &n, grid, MF_SEGMENT_TORSO, 0, j[MF_JOINT_NECK], j[MF_JOINT_LEFT_SHOULDER]);
    add_bone(bones, &n, grid, MF_SEGMENT_TORSO, 0, j[MF_JOINT_NECK], j[MF_JOINT_RIGHT_SHOULDER]);
    /* Missing ends: a head about 0.7 of the trunk above the neck, forearm
     * (with hand) and shin (with foot) about as long as the bone above. */
    segment_end(r, MF_END_HEAD_TOP, MF_JOINT_NECK, MF_JOINT_TORSO_CENTER, 0.7, end);
    add_bone(bones, &n, grid, MF_SEGMENT_HEAD, 1, j[MF_JOINT_NECK], end);
    add_bone(bones, &n, grid, MF_SEGMENT_LEFT_UPPER_ARM, 1, j[MF_JOINT_LEFT_SHOULDER], j[MF_JOINT_LEFT_ELBOW]);
    segment_end(r, MF_END_LEFT_HAND, MF_JOINT_LEFT_ELBOW, MF_JOINT_LEFT_SHOULDER, 1.0, end);
    add_bone(bones, &n, grid, MF_SEGMENT_LEFT_FOREARM, 1, j[MF_JOINT_LEFT_ELBOW], end);
    add_bone(bones, &n, grid, MF_SEGMENT_RIGHT_UPPER_ARM, 1, j[MF_JOINT_RIGHT_SHOULDER], j[MF_JOINT_RIGHT_ELBOW]);
    segment_end(r, MF_END_RIGHT_HAND, MF_JOINT_RIGHT_ELBOW, MF_JOINT_RIGHT_SHOULDER, 1.0, end);
    add_bone(bones, &n, grid, MF_SEGMENT_RIGHT_FOREARM, 1, j[MF_JOINT_RIGHT_ELBOW], end);
    add_bone(bones, &n, grid, MF_SEGMENT_LEFT_THIGH, 1, j[MF_JOINT_LEFT_HIP], j[MF_JOINT_LEFT_KNEE]);
    segment_end(r, MF_END_LEFT_FOOT, MF_JOINT_LEFT_KNEE, MF_JOINT_LEFT_HIP, 1.0, end);
    add_bone(bones, &n, grid, MF_SEGMENT_LEFT_SHIN, 1, j[MF_JOINT_LEFT_KNEE], end);
    add_bone(bones, &n, grid, MF_SEGMENT_RIGHT_THIGH, 1, j[MF_JOINT_RIGHT_HIP], j[MF_JOINT_RIGHT_KNEE]);
    segment_end(r, MF_END_RIGHT_FOOT, MF_JOINT_RIGHT_KNEE, MF_JOINT_RIGHT_HIP, 1.0, end);
    add_bone(bones, &n, grid, MF_SEGMENT_RIGHT_SHIN, 1, j[MF_JOINT_RIGHT_KNEE], end);
    return n;
}

/* Squared distance from p to the bone; negative when p lies behind a limb
 * bone's start (the bone may not claim it) unless behind_too. */
static double bone_distance2(const bone *b, const double p[3], int behind_too)
{
    double axis[3], rel[3];
    mf_v3_sub(axis, b->to, b->from);
    mf_v3_sub(rel, p, b->from);
    double length2 = mf_v3_dot(axis, axis);
    double t = length2 > 0 ? mf_v3_dot(rel, axis) / length2 : 0.0;
    if (t < 0) {
        if (b->beyond_joint_only && !behind_too)
            return -1.0;
        t = 0;
    } else if (t > 1) {
        t = 1;
    }
    double closest[3], d[3];
    mf_v3_scale(closest, axis, t);
    mf_v3_add(closest, closest, b->from);
    mf_v3_sub(d, p, closest);
    return mf_v3_dot(d, d);
}

/* The segment of the bone nearest to p (voxel coordinates). Bones are listed
 * parent before child, so a tie keeps the parent. */
static int nearest_bone_segment(const bone *bones, int bone_count, const double p[3])
{
    double best = DBL_MAX;
    int best_segment = MF_SEGMENT_TORSO;
    for (int k = 0; k < bone_count; k++) {
        double d2 = bone_distance2(&bones[k], p, 0);
        if (d2 >= 0 && d2 < best) {
            best = d2;
            best_segment = bones[k].segment;
        }
    }
    return best_segment;
}

/* Labels every occupied voxel of frame 0 by its nearest bone. */
static void label_by_bones(const mf_volume *frame0, const bone *bones, int bone_count, uint8_t *out_labels)
{
    ptrdiff_t n = (ptrdiff_t)frame0->occupied_count;
#pragma omp parallel for schedule(static)
    for (ptrdiff_t i = 0; i < n; i++) {
        double p[3];
        voxel_of_index(&frame0->grid, frame0->occupied[i], p);
        out_labels[i] = (uint8_t)nearest_bone_segment(bones, bone_count, p);
    }
}

void mf_rig_label_vertices(const mf_mesh *mesh, const mf_rig *rig, uint8_t *out_labels)
{
    assert(mesh && rig && (out_labels || mesh->vertex_count == 0));
    /* The bones in mesh units: on this grid, voxel coordinates are world ones. */
    const mf_grid unit = {{-0.5, -0.5, -0.5}, 1.0, {1, 1, 1}};
    bone bones[MAX_BONES];
    int bone_count = build_bones(&unit, rig, bones);
    for (size_t v = 0; v < mesh->vertex_count; v++) {
        const float *q = &mesh->positions[3 * v];
        double p[3] = {q[0], q[1], q[2]};
        out_labels[v] = (uint8_t)nearest_bone_segment(bones, bone_count, p);
    }
}

/* ---------------------------------------------------------------------
 * The rig against frame 0's body, for both builders. Thresholds are shares
 * of the body's size (the longest side of its occupied box), so they hold
 * at any resolution and in any units; each leaves a wide margin over the
 * rigs of ../shared/data and of `midframe synth` at resolutions 10 to 160
 * (measured: their closest joints are 5% of the body apart, their joints
 * and ends lie inside the body, and each labelled segment lies for at
 * least 57% nearest its own bone; a rig with left and right swapped puts
 * 0-33% there, 12-39% of the body's size from it on the median).
 * ------------------------------------------------------------------- */

/* Two rig points of different segments closer than this are one place. */
#define SAME_PLACE_SHARE 0.015
/* A rig point farther than this from every voxel of the body is off it,
 * never within 2 voxels (a thin limb may lose its voxels on a coarse grid). */
#define OFF_BODY_SHARE 0.15
#define OFF_BODY_MIN_VOXELS 2.0
/* A labelled segment lies elsewhere in the rig when under a quarter of its
 * voxels lie nearest its own bone and, on the median, they lie farther
 * than 5% of the body from it (a part lying along a neighbour's bone, in a
 * body of separate parts, is still near its own). Segments of under 8
 * voxels are not judged: on a coarse grid they may lie nearest a neighbour. */
#define OWN_BONE_SHARE 0.25
#define NEAR_OWN_BONE_SHARE 0.05
#define OWN_BONE_MIN_VOXELS 8
/* A rig this many times larger or smaller than the body is in other units. */
#define UNITS_RATIO 30.0

/* What the checks compare with: the rig in voxel coordinates and the body's box. */
typedef struct rig_check {
    const mf_volume *frame0;
    const mf_rig *rest;
    double joints[MF_JOINT_COUNT][3], ends[MF_END_COUNT][3]; /* voxels */
    double body_size;                                         /* voxels */
    char hint[160]; /* "" or the units question, appended to every message */
} rig_check;

/* The longest side of the occupied voxels' box, and its diagonal. */
static void body_box(const mf_volume *frame0, double *out_side, double *out_diagonal)
{
    double lo[3] = {DBL_MAX, DBL_MAX, DBL_MAX}, hi[3] = {-DBL_MAX, -DBL_MAX, -DBL_MAX};
    for (size_t i = 0; i < frame0->occupied_count; i++) {
        double v[3];
        voxel_of_index(&frame0->grid, frame0->occupied[i], v);
        for (int a = 0; a < 3; a++) {
            lo[a] = v[a] < lo[a] ? v[a] : lo[a];
            hi[a] = v[a] > hi[a] ? v[a] : hi[a];
        }
    }
    double side = 0, d[3];
    for (int a = 0; a < 3; a++) {
        d[a] = hi[a] - lo[a] + 1; /* voxel centres: one voxel more */
        side = d[a] > side ? d[a] : side;
    }
    *out_side = side;
    *out_diagonal = mf_v3_length(d);
}

/* The rig's box diagonal over its joints and ends (voxels). */
static double rig_diagonal(const rig_check *c)
{
    double lo[3], hi[3], d[3];
    mf_v3_copy(lo, c->joints[0]);
    mf_v3_copy(hi, c->joints[0]);
    for (int k = 0; k < MF_JOINT_COUNT + MF_END_COUNT; k++) {
        const double *p = k < MF_JOINT_COUNT ? c->joints[k] : c->ends[k - MF_JOINT_COUNT];
        if (k >= MF_JOINT_COUNT && !c->rest->has_end[k - MF_JOINT_COUNT])
            continue;
        for (int a = 0; a < 3; a++) {
            lo[a] = p[a] < lo[a] ? p[a] : lo[a];
            hi[a] = p[a] > hi[a] ? p[a] : hi[a];
        }
    }
    mf_v3_sub(d, hi, lo);
    return mf_v3_length(d);
}

static void rig_check_init(rig_check *c, const mf_volume *frame0, const mf_rig *rest)
{
    memset(c, 0, sizeof *c);
    c->frame0 = frame0;
    c->rest = rest;
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        mf_grid_world_to_voxel(&frame0->grid, rest->joints[j], c->joints[j]);
    for (int e = 0; e < MF_END_COUNT; e++)
        mf_grid_world_to_voxel(&frame0->grid, rest->ends[e], c->ends[e]);
    double body_diagonal;
    body_box(frame0, &c->body_size, &body_diagonal);
    /* A rig in millimetres over frames in metres (or the reverse) fails one
     * of the checks below; say why. */
    double ratio = rig_diagonal(c) / body_diagonal;
    if (ratio > UNITS_RATIO || (ratio > 0 && ratio < 1 / UNITS_RATIO))
        snprintf(c->hint, sizeof c->hint,
                 " (the rig spans %.3g times the body of frame 0: are the rig and the frames in different "
                 "units (mm vs m)?)",
                 ratio);
}

/* Every rig point must lie in the grid, or the tracker would pivot segments
 * about places the volumes cannot see. */
static mf_status check_rig_inside(const rig_check *c, mf_error *err)
{
    const mf_rig *rest = c->rest;
    for (int j = 0; j < MF_JOINT_COUNT; j++) {
        if (!voxel_inside_grid(&c->frame0->grid, c->joints[j]))
            return mf__error_set(err, MF_ERROR_INVALID, "rig: joint %s at (%g, %g, %g) lies outside the grid%s",
                                 mf_joint_name(j), rest->joints[j][0], rest->joints[j][1], rest->joints[j][2],
                                 c->hint);
    }
    for (int e = 0; e < MF_END_COUNT; e++) {
        if (rest->has_end[e] && !voxel_inside_grid(&c->frame0->grid, c->ends[e]))
            return mf__error_set(err, MF_ERROR_INVALID, "rig: end %s at (%g, %g, %g) lies outside the grid%s",
                                 mf_end_name(e), rest->ends[e][0], rest->ends[e][1], rest->ends[e][2], c->hint);
    }
    return MF_OK;
}

/* No two joints at one place (every joint pivots its own segment), and each
 * end away from its segment's joint: every bone has a length. */
static mf_status check_bones_have_length(const rig_check *c, mf_error *err)
{
    double least = SAME_PLACE_SHARE * c->body_size;
    for (int a = 0; a < MF_JOINT_COUNT; a++) {
        for (int b = a + 1; b < MF_JOINT_COUNT; b++) {
            double d = mf_v3_distance(c->joints[a], c->joints[b]);
            if (d < least)
                return mf__error_set(err, MF_ERROR_INVALID,
                                     "rig: joints %s and %s are at the same place (%.2g voxels apart, under "
                                     "%.3g%% of the body's size)%s",
                                     mf_joint_name(a), mf_joint_name(b), d, 100 * SAME_PLACE_SHARE, c->hint);
        }
    }
    for (int e = 0; e < MF_END_COUNT; e++) {
        int joint = mf_end_segment(e); /* joint s pivots segment s */
        double d = mf_v3_distance(c->ends[e], c->joints[joint]);
        if (c->rest->has_end[e] && d < least)
            return mf__error_set(err, MF_ERROR_INVALID,
                                 "rig: end %s is at joint %s (%.2g voxels apart, under %.3g%% of the body's "
                                 "size): its bone has no length%s",
                                 mf_end_name(e), mf_joint_name(joint), d, 100 * SAME_PLACE_SHARE, c->hint);
    }
    return MF_OK;
}

/* Distance (voxels) from p to the nearest occupied voxel of frame 0. */
static double distance_to_body(const mf_volume *frame0, const double p[3])
{
    const mf_grid *g = &frame0->grid;
    if (voxel_inside_grid(g, p)) {
        size_t v[3];
        for (int a = 0; a < 3; a++) {
            double r = floor(p[a] + 0.5);
            v[a] = (size_t)(r < g->dims[a] ? r : g->dims[a] - 1);
        }
        if (frame0->occupancy[mf__voxel_index(g->dims, v[0], v[1], v[2])])
            return 0;
    }
    double best2 = INFINITY; /* the nearest occupied voxel of an outside point is on the surface */
    for (size_t k = 0; k < frame0->surface_count; k++) {
        double q[3], d[3];
        voxel_of_index(g, frame0->surface[k], q);
        mf_v3_sub(d, p, q);
        double d2 = mf_v3_dot(d, d);
        best2 = d2 < best2 ? d2 : best2;
    }
    return sqrt(best2);
}

/* Every joint and end inside the body or near its surface. */
static mf_status check_near_body(const rig_check *c, mf_error *err)
{
    double most = fmax(OFF_BODY_SHARE * c->body_size, OFF_BODY_MIN_VOXELS);
    for (int k = 0; k < MF_JOINT_COUNT + MF_END_COUNT; k++) {
        int is_end = k >= MF_JOINT_COUNT, index = is_end ? k - MF_JOINT_COUNT : k;
        if (is_end && !c->rest->has_end[index])
            continue;
        const double *world = is_end ? c->rest->ends[index] : c->rest->joints[index];
        double d = distance_to_body(c->frame0, is_end ? c->ends[index] : c->joints[index]);
        if (d > most)
            return mf__error_set(err, MF_ERROR_INVALID,
                                 "rig: %s %s at (%g, %g, %g) lies %.0f voxels outside the body (over %.0f%% of "
                                 "its size)%s",
                                 is_end ? "end" : "joint", is_end ? mf_end_name(index) : mf_joint_name(index),
                                 world[0], world[1], world[2], d, 100 * OFF_BODY_SHARE, c->hint);
    }
    return MF_OK;
}

/* The same segment on the subject's other side (left <-> right), or itself. */
static int mirror_segment(int s)
{
    switch (s) {
    case MF_SEGMENT_LEFT_UPPER_ARM: case MF_SEGMENT_LEFT_FOREARM: case MF_SEGMENT_LEFT_THIGH:
    case MF_SEGMENT_LEFT_SHIN: return s + 2;
    case MF_SEGMENT_RIGHT_UPPER_ARM: case MF_SEGMENT_RIGHT_FOREARM: case MF_SEGMENT_RIGHT_THIGH:
    case MF_SEGMENT_RIGHT_SHIN: return s - 2;
    default: return s;
    }
}

/* Distance (voxels) from p to the nearest bone of segment s. */
static double own_bone_distance(const bone *bones, int bone_count, int s, const double p[3])
{
    double best = DBL_MAX;
    for (int k = 0; k < bone_count; k++) {
        if (bones[k].segment == s)
            best = fmin(best, bone_distance2(&bones[k], p, 1));
    }
    return sqrt(best);
}

/* Per labelled segment: the median distance of its voxels to its own bone
 * (out_median), and how many of them lie nearest each segment's bone. */
static mf_status measure_labels_against_bones(const rig_check *c, const uint8_t *voxel_labels,
                                              double out_median[MF_SEGMENT_COUNT],
                                              size_t out_nearest[MF_SEGMENT_COUNT][MF_SEGMENT_COUNT], mf_error *err)
{
    bone bones[MAX_BONES];
    int bone_count = build_bones(&c->frame0->grid, c->rest, bones);
    size_t n = c->frame0->occupied_count;
    uint8_t *by_bones = malloc(n + 1);
    double *distances = malloc((n + 1) * sizeof *distances);
    if (!by_bones || !distances) {
        free(by_bones);
        free(distances);
        return mf__error_set(err, MF_ERROR_NOMEM, "segmentation: out of memory");
    }
    label_by_bones(c->frame0, bones, bone_count, by_bones);
    memset(out_nearest, 0, sizeof(size_t) * MF_SEGMENT_COUNT * MF_SEGMENT_COUNT);
    for (size_t i = 0; i < n; i++)
        out_nearest[voxel_labels[i]][by_bones[i]]++;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        size_t m = 0;
        for (size_t i = 0; i < n; i++) {
            if (voxel_labels[i] != s)
                continue;
            double p[3];
            voxel_of_index(&c->frame0->grid, c->frame0->occupied[i], p);
            distances[m++] = own_bone_distance(bones, bone_count, s, p);
        }
        out_median[s] = m ? mf_percentile(distances, m, 0.5) : 0;
    }
    free(by_bones);
    free(distances);
    return MF_OK;
}

/* Each labelled segment lies near its own bone of the rig: a segment whose
 * voxels lie far from it and mostly nearest another bone is elsewhere in
 * the rig; at its mirror image, left and right disagree. */
static mf_status check_labels_match_bones(const rig_check *c, const uint8_t *voxel_labels, mf_error *err)
{
    double median[MF_SEGMENT_COUNT];
    size_t nearest[MF_SEGMENT_COUNT][MF_SEGMENT_COUNT];
    mf_status status = measure_labels_against_bones(c, voxel_labels, median, nearest, err);
    if (status != MF_OK)
        return status;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        size_t count = 0;
        int at = s;
        for (int k = 0; k < MF_SEGMENT_COUNT; k++) {
            count += nearest[s][k];
            at = nearest[s][k] > nearest[s][at] ? k : at;
        }
        if (count < OWN_BONE_MIN_VOXELS || (double)nearest[s][s] >= OWN_BONE_SHARE * (double)count ||
            median[s] <= NEAR_OWN_BONE_SHARE * c->body_size)
            continue;
        if (at == mirror_segment(s) && at != s)
            return mf__error_set(err, MF_ERROR_INVALID,
                                 "rig: the labels' %s lies at the rig's %s (joint %s), not at its own joint %s: "
                                 "are left and right swapped in the rig or in the labels?%s",
                                 mf_segment_name(s), mf_segment_name(at), mf_joint_name(at), mf_joint_name(s),
                                 c->hint);
        return mf__error_set(err, MF_ERROR_INVALID,
                             "rig: the labels' %s lies at the rig's %s (joint %s), %.0f voxels from its own bone "
                             "(joint %s) on the median%s",
                             mf_segment_name(s), mf_segment_name(at), mf_joint_name(at), median[s],
                             mf_joint_name(s), c->hint);
    }
    return MF_OK;
}

/* The rig against frame 0's body: inside the grid, bones with length,
 * joints on or near the body and, with labels (one per occupied voxel, or
 * NULL), each labelled segment at its own bone. */
static mf_status check_rig(const mf_volume *frame0, const mf_rig *rest, const uint8_t *voxel_labels, mf_error *err)
{
    rig_check c;
    rig_check_init(&c, frame0, rest);
    mf_status status = check_rig_inside(&c, err);
    if (status == MF_OK)
        status = check_bones_have_length(&c, err);
    if (status == MF_OK)
        status = check_near_body(&c, err);
    if (status == MF_OK && voxel_labels)
        status = check_labels_match_bones(&c, voxel_labels, err);
    return status;
}

/* Sorts the labelled occupied voxels into a body grouped by segment
 * (counting sort, so the order inside a segment stays ascending by index). */
static mf_status assemble_body(const mf_volume *frame0, const mf_rig *rest, const uint8_t *voxel_labels,
                               mf_reference_body **out_body, mf_error *err)
{
    size_t n = frame0->occupied_count;
    size_t counts[MF_SEGMENT_COUNT] = {0};
    for (size_t i = 0; i < n; i++)
        counts[voxel_labels[i]]++;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        if (counts[s] == 0)
            return mf__error_set(err, MF_ERROR_INVALID,
                                 "segmentation: segment %s gets no voxel of frame 0 (check the rig or labels)",
                                 mf_segment_name(s));
    }
    mf_reference_body *body = calloc(1, sizeof *body);
    size_t bytes;
    if (!body || mf__mul_size(n, 3 * sizeof(float), &bytes))
        goto nomem;
    body->points = malloc(bytes);
    body->labels = malloc(n);
    if (!body->points || !body->labels)
        goto nomem;
    body->grid = frame0->grid;
    body->rest = *rest;
    body->point_count = n;
    size_t next[MF_SEGMENT_COUNT];
    body->segment_start[0] = 0;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        body->segment_start[s + 1] = body->segment_start[s] + counts[s];
        next[s] = body->segment_start[s];
    }
    for (size_t i = 0; i < n; i++) {
        size_t slot = next[voxel_labels[i]]++;
        double v[3];
        voxel_of_index(&frame0->grid, frame0->occupied[i], v);
        for (int a = 0; a < 3; a++)
            body->points[3 * slot + a] = (float)v[a];
        body->labels[slot] = voxel_labels[i];
    }
    *out_body = body;
    return MF_OK;
nomem:
    mf_reference_free(body);
    return mf__error_set(err, MF_ERROR_NOMEM, "segmentation: out of memory for %zu voxels", n);
}

/* ---------------------------------------------------------------------
 * Labels -> voxels: nearest labelled vertex.
 * ------------------------------------------------------------------- */

mf_status mf_reference_build_from_labels(const mf_volume *frame0, const mf_mesh *mesh0,
                                         const uint8_t *labels, size_t label_count,
                                         const mf_rig *rest, mf_reference_body **out_body,
                                         mf_error *err)
{
    assert(frame0 && mesh0 && rest && out_body);
    assert(labels || label_count == 0);
    *out_body = NULL;
    if (label_count != mesh0->vertex_count)
        return mf__error_set(err, MF_ERROR_INVALID, "labels: %zu labels for the %u vertices of frame 0",
                             label_count, mesh0->vertex_count);
    if (frame0->occupied_count == 0 || label_count == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "segmentation: frame 0 has no %s",
                             label_count == 0 ? "labelled vertex" : "occupied voxel");
    for (size_t i = 0; i < label_count; i++) {
        if (labels[i] >= MF_SEGMENT_COUNT)
            return mf__error_set(err, MF_ERROR_INVALID, "labels: line %zu: segment %u is not in 0..9", i + 1,
                                 (unsigned)labels[i]);
    }
    mf__point_buckets buckets = {0};
    mf_status status;
    uint8_t *voxel_labels = malloc(frame0->occupied_count);
    double *vertices = malloc(((size_t)mesh0->vertex_count + 1) * 3 * sizeof *vertices);
    if (!voxel_labels || !vertices) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "segmentation: out of memory");
        goto cleanup;
    }
    for (uint32_t v = 0; v < mesh0->vertex_count; v++) {
        const double world[3] = {mesh0->positions[3 * v], mesh0->positions[3 * v + 1],
                                 mesh0->positions[3 * v + 2]};
        mf_grid_world_to_voxel(&frame0->grid, world, vertices + 3 * (size_t)v);
    }
    status = mf__point_buckets_build(&buckets, frame0->grid.dims, VERTEX_CELL, vertices, mesh0->vertex_count, err);
    if (status != MF_OK)
        goto cleanup;
    ptrdiff_t n = (ptrdiff_t)frame0->occupied_count;
#pragma omp parallel for schedule(dynamic, 1024)
    for (ptrdiff_t i = 0; i < n; i++) {
        double p[3];
        voxel_of_index(&frame0->grid, frame0->occupied[i], p);
        voxel_labels[i] = labels[mf__point_buckets_nearest(&buckets, p, NULL)];
    }
    status = check_rig(frame0, rest, voxel_labels, err);
    if (status == MF_OK)
        status = assemble_body(frame0, rest, voxel_labels, out_body, err);
cleanup:
    mf__point_buckets_free(&buckets);
    free(vertices);
    free(voxel_labels);
    return status;
}

mf_status mf_reference_build_from_rig(const mf_volume *frame0, const mf_rig *rest,
                                      mf_reference_body **out_body, mf_error *err)
{
    assert(frame0 && rest && out_body);
    *out_body = NULL;
    if (frame0->occupied_count == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "segmentation: frame 0 has no occupied voxel");
    mf_status status = check_rig(frame0, rest, NULL, err);
    if (status != MF_OK)
        return status;
    bone bones[MAX_BONES];
    int bone_count = build_bones(&frame0->grid, rest, bones);
    uint8_t *voxel_labels = malloc(frame0->occupied_count);
    if (!voxel_labels)
        return mf__error_set(err, MF_ERROR_NOMEM, "segmentation: out of memory");
    label_by_bones(frame0, bones, bone_count, voxel_labels);
    status = assemble_body(frame0, rest, voxel_labels, out_body, err);
    free(voxel_labels);
    return status;
}

/* ---------------------------------------------------------------------
 * Either builder, with the files named (run and track alike).
 * ------------------------------------------------------------------- */

mf_status mf_reference_build(const mf_reference_source *source, mf_reference_body **out_body, mf_error *err)
{
    assert(source && source->frame0 && source->rest && out_body);
    assert(!source->labels || source->mesh0);
    mf_error inner = {0};
    mf_status status;
    if (source->labels)
        status = mf_reference_build_from_labels(source->frame0, source->mesh0, source->labels, source->label_count,
                                                source->rest, out_body, &inner);
    else
        status = mf_reference_build_from_rig(source->frame0, source->rest, out_body, &inner);
    if (status == MF_OK)
        return MF_OK;
    const char *frame = source->frame_name ? source->frame_name : "frame 0";
    const char *rig = source->rig_name ? source->rig_name : "the rig";
    if (source->labels)
        return mf__error_set(err, status, "%s with %s and %s: %s", frame,
                             source->labels_name ? source->labels_name : "the labels", rig, inner.message);
    return mf__error_set(err, status, "%s with %s: %s", frame, rig, inner.message);
}
