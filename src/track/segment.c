/* First-frame segmentation (Xu, Yamasaki and Aizawa, section 3: "the first
 * frame is segmented manually into the 10 body parts"): frame 0's occupied
 * voxels become the reference body, each labelled with its segment, either
 * by the nearest vertex of the user's labelled mesh or, with a rig only, by
 * the nearest bone of the skeleton tree. The points keep their exact voxel
 * centres; the tracker moves them in floating point and never re-rounds. */
#include <assert.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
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

/* Every rig point must lie in the grid, or the tracker would pivot segments
 * about places the volumes cannot see. */
static mf_status check_rig_inside(const mf_grid *grid, const mf_rig *rest, mf_error *err)
{
    double v[3];
    for (int j = 0; j < MF_JOINT_COUNT; j++) {
        mf_grid_world_to_voxel(grid, rest->joints[j], v);
        if (!voxel_inside_grid(grid, v))
            return mf__error_set(err, MF_ERROR_INVALID,
                                 "rig: joint %s at (%g, %g, %g) lies outside the grid", mf_joint_name(j),
                                 rest->joints[j][0], rest->joints[j][1], rest->joints[j][2]);
    }
    for (int e = 0; e < MF_END_COUNT; e++) {
        if (!rest->has_end[e])
            continue;
        mf_grid_world_to_voxel(grid, rest->ends[e], v);
        if (!voxel_inside_grid(grid, v))
            return mf__error_set(err, MF_ERROR_INVALID, "rig: end %s at (%g, %g, %g) lies outside the grid",
                                 mf_end_name(e), rest->ends[e][0], rest->ends[e][1], rest->ends[e][2]);
    }
    return MF_OK;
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
    mf_status status = check_rig_inside(&frame0->grid, rest, err);
    if (status != MF_OK)
        return status;
    mf__point_buckets buckets = {0};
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
    status = assemble_body(frame0, rest, voxel_labels, out_body, err);
cleanup:
    mf__point_buckets_free(&buckets);
    free(vertices);
    free(voxel_labels);
    return status;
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
 * bone's start (the bone may not claim it). */
static double bone_distance2(const bone *b, const double p[3])
{
    double axis[3], rel[3];
    mf_v3_sub(axis, b->to, b->from);
    mf_v3_sub(rel, p, b->from);
    double length2 = mf_v3_dot(axis, axis);
    double t = length2 > 0 ? mf_v3_dot(rel, axis) / length2 : 0.0;
    if (t < 0) {
        if (b->beyond_joint_only)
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

mf_status mf_reference_build_from_rig(const mf_volume *frame0, const mf_rig *rest,
                                      mf_reference_body **out_body, mf_error *err)
{
    assert(frame0 && rest && out_body);
    *out_body = NULL;
    if (frame0->occupied_count == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "segmentation: frame 0 has no occupied voxel");
    mf_status status = check_rig_inside(&frame0->grid, rest, err);
    if (status != MF_OK)
        return status;
    bone bones[MAX_BONES];
    int bone_count = build_bones(&frame0->grid, rest, bones);
    uint8_t *voxel_labels = malloc(frame0->occupied_count);
    if (!voxel_labels)
        return mf__error_set(err, MF_ERROR_NOMEM, "segmentation: out of memory");
    ptrdiff_t n = (ptrdiff_t)frame0->occupied_count;
#pragma omp parallel for schedule(static)
    for (ptrdiff_t i = 0; i < n; i++) {
        double p[3];
        voxel_of_index(&frame0->grid, frame0->occupied[i], p);
        double best = DBL_MAX;
        int best_segment = MF_SEGMENT_TORSO;
        /* Bones are listed parent before child, so a tie keeps the parent. */
        for (int k = 0; k < bone_count; k++) {
            double d2 = bone_distance2(&bones[k], p);
            if (d2 >= 0 && d2 < best) {
                best = d2;
                best_segment = bones[k].segment;
            }
        }
        voxel_labels[i] = (uint8_t)best_segment;
    }
    status = assemble_body(frame0, rest, voxel_labels, out_body, err);
    free(voxel_labels);
    return status;
}
