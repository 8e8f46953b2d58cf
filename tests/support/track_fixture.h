/* Sequences with ground truth for the tracker's accuracy tests
 * (tests/test_track.c) and benchmark (bench/bench_track.c): the shared
 * CesiumMan walk or a synthetic motion, voxelized once on the sequence grid
 * and then tracked with any options. Only the public API is used, and no
 * cmocka: the benchmarks include it too (benches may use tests/support/,
 * tests never use bench/). */
#ifndef MF_TRACK_FIXTURE_H
#define MF_TRACK_FIXTURE_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "midframe_tools.h"
#include "model/model_internal.h"
#include "tools/synth_internal.h"
#include "volume/volume_internal.h"

typedef struct fixture {
    size_t count;               /* frames tracked */
    size_t truth_step;          /* frame i is truth frame i * truth_step */
    mf_rig rest;                /* frame 0's rig */
    uint8_t *labels;            /* frame 0's vertex labels */
    size_t label_count;
    mf_mesh *mesh0;             /* frame 0's mesh (for the labels) */
    mf_motion *truth;
    mf_grid grid;
    mf_volume **volumes;        /* count */
    mf_distance_field **fields; /* count, the metric asked for */
    mf_distance_field **euclidean_fields; /* count, or NULL until fixture_add_euclidean */
} fixture;

static inline void fixture_free(fixture *f)
{
    for (size_t i = 0; i < f->count; i++) {
        if (f->volumes)
            mf_volume_free(f->volumes[i]);
        if (f->fields)
            mf_distance_free(f->fields[i]);
        if (f->euclidean_fields)
            mf_distance_free(f->euclidean_fields[i]);
    }
    free(f->volumes);
    free(f->fields);
    free(f->euclidean_fields);
    free(f->labels);
    mf_mesh_free(f->mesh0);
    mf_motion_free(f->truth);
    memset(f, 0, sizeof *f);
}

/* Fits the grid over all meshes, then voxelizes each and builds its field. */
static inline mf_status fixture_voxelize(fixture *f, mf_mesh **meshes, int resolution, mf_distance_metric metric,
                                  mf_error *err)
{
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < f->count; i++) {
        float a[3], b[3];
        mf_mesh_compute_bounds(meshes[i], a, b);
        for (int k = 0; k < 3; k++) {
            lo[k] = a[k] < lo[k] ? a[k] : lo[k];
            hi[k] = b[k] > hi[k] ? b[k] : hi[k];
        }
    }
    mf_grid_options grid_options;
    mf_grid_options_default(&grid_options);
    grid_options.resolution = resolution;
    mf_status status = mf_grid_fit(lo, hi, &grid_options, &f->grid, err);
    if (status != MF_OK)
        return status;
    f->volumes = calloc(f->count, sizeof *f->volumes);
    f->fields = calloc(f->count, sizeof *f->fields);
    if (!f->volumes || !f->fields)
        return MF_ERROR_NOMEM;
    for (size_t i = 0; i < f->count && status == MF_OK; i++) {
        status = mf_volume_build(meshes[i], &f->grid, NULL, &f->volumes[i], err);
        if (status == MF_OK)
            status = mf_distance_build(f->volumes[i], metric, &f->fields[i], err);
    }
    return status;
}

/* CesiumMan frames 0, step, 2 step, ... from dir (the data set's folder). */
static inline mf_status fixture_load_cesiumman(const char *dir, size_t step, int resolution, mf_distance_metric metric,
                                        fixture *f, mf_error *err)
{
    memset(f, 0, sizeof *f);
    char path[8192];
    mf_status status;
    snprintf(path, sizeof path, "%s/joints.json", dir);
    if ((status = mf_motion_read(path, &f->truth, err)) != MF_OK)
        return status;
    snprintf(path, sizeof path, "%s/rig.json", dir);
    if ((status = mf_rig_read(path, &f->rest, err)) != MF_OK)
        return status;
    snprintf(path, sizeof path, "%s/labels.txt", dir);
    if ((status = mf_labels_read(path, &f->labels, &f->label_count, err)) != MF_OK)
        return status;
    f->truth_step = step;
    f->count = (f->truth->frame_count + step - 1) / step;
    mf_mesh **meshes = calloc(f->count, sizeof *meshes);
    if (!meshes)
        return MF_ERROR_NOMEM;
    for (size_t i = 0; i < f->count && status == MF_OK; i++) {
        snprintf(path, sizeof path, "%s/frames/frame_%03zu.ply", dir, i * step);
        status = mf_mesh_read(path, &meshes[i], NULL, err);
    }
    if (status == MF_OK)
        status = fixture_voxelize(f, meshes, resolution, metric, err);
    if (status == MF_OK)
        status = mf_mesh_copy(meshes[0], &f->mesh0, err);
    for (size_t i = 0; i < f->count; i++)
        mf_mesh_free(meshes[i]);
    free(meshes);
    return status;
}

/* A synthetic sequence: frames 0, step, 2 step, ... of a clip of
 * clip_frames frames at fps. */
static inline mf_status fixture_make_synth(mf_synth_motion motion, int clip_frames, double fps, size_t step,
                                    int resolution, mf_distance_metric metric, fixture *f, mf_error *err)
{
    memset(f, 0, sizeof *f);
    mf_synth_options options;
    mf_synth_options_default(&options);
    options.motion = motion;
    options.frames = clip_frames;
    options.fps = fps;
    mf_synth *synth = NULL;
    mf_status status = mf_synth_create(&options, &synth, err);
    if (status != MF_OK)
        return status;
    mf_synth_rest_rig(synth, &f->rest);
    status = mf_synth_truth(synth, &f->truth, err);
    f->truth_step = step;
    f->count = ((size_t)clip_frames + step - 1) / step;
    mf_mesh **meshes = calloc(f->count, sizeof *meshes);
    if (!meshes)
        status = MF_ERROR_NOMEM;
    for (size_t i = 0; i < f->count && status == MF_OK; i++)
        status = mf_synth_frame(synth, (int)(i * step), &meshes[i], i == 0 ? &f->labels : NULL, err);
    if (status == MF_OK) {
        f->label_count = meshes[0]->vertex_count;
        status = fixture_voxelize(f, meshes, resolution, metric, err);
    }
    if (status == MF_OK)
        status = mf_mesh_copy(meshes[0], &f->mesh0, err);
    for (size_t i = 0; meshes && i < f->count; i++)
        mf_mesh_free(meshes[i]);
    free(meshes);
    mf_synth_free(synth);
    return status;
}

/* Adds exact Euclidean fields of every frame (for comparisons of metrics). */
static inline mf_status fixture_add_euclidean(fixture *f, mf_error *err)
{
    f->euclidean_fields = calloc(f->count, sizeof *f->euclidean_fields);
    if (!f->euclidean_fields)
        return MF_ERROR_NOMEM;
    mf_status status = MF_OK;
    for (size_t i = 0; i < f->count && status == MF_OK; i++)
        status = mf_distance_build(f->volumes[i], MF_DISTANCE_EUCLIDEAN, &f->euclidean_fields[i], err);
    return status;
}

/* Tracks the fixture's frames; out_motion: one tracked frame per frame,
 * index i. from_rig: segment by the nearest bone instead of the labels.
 * euclidean: track on the fields of fixture_add_euclidean. */
static inline mf_status fixture_track_on(const fixture *f, const mf_track_options *options, int from_rig, int euclidean,
                                  mf_motion **out_motion, mf_error *err)
{
    mf_distance_field **fields = euclidean ? f->euclidean_fields : f->fields;
    mf_reference_body *body = NULL;
    mf_tracker *tracker = NULL;
    mf_motion *motion = NULL;
    mf_status status = from_rig ? mf_reference_build_from_rig(f->volumes[0], &f->rest, &body, err)
                                : mf_reference_build_from_labels(f->volumes[0], f->mesh0, f->labels,
                                                                 f->label_count, &f->rest, &body, err);
    if (status == MF_OK)
        status = mf_tracker_create(body, options, &tracker, err);
    if (status == MF_OK)
        status = mf_motion_create(f->count, &motion, err);
    for (size_t i = 0; i < f->count && status == MF_OK; i++) {
        status = mf_tracker_track_frame(tracker, f->volumes[i], fields[i], &motion->frames[i], err);
        motion->frames[i].index = (int32_t)i;
    }
    if (status == MF_OK) {
        motion->kind = MF_MOTION_TRACKED;
        motion->fps = f->truth->fps / (double)f->truth_step;
        *out_motion = motion;
        motion = NULL;
    }
    mf_motion_free(motion);
    mf_tracker_free(tracker);
    mf_reference_free(body);
    return status;
}

static inline mf_status fixture_track(const fixture *f, const mf_track_options *options, int from_rig,
                               mf_motion **out_motion, mf_error *err)
{
    return fixture_track_on(f, options, from_rig, 0, out_motion, err);
}

/* Errors in voxels of every frame, and their summary over frames 1.. */
typedef struct fixture_score {
    mf_joint_error_summary summary; /* in voxels */
    double first_frame_mean;        /* mean joint error of frame 1 (voxels) */
    double last_frame_mean;         /* of the last frame */
    double ms_per_frame;            /* mean over frames 1.. */
    double evaluations_per_frame;
} fixture_score;

static inline mf_status fixture_score_motion(const fixture *f, const mf_motion *motion, mf_joint_error *errors,
                                      fixture_score *out, mf_error *err)
{
    mf_status status = mf_motion_compare_joints(motion, f->truth, f->truth_step, errors, err);
    if (status != MF_OK)
        return status;
    double voxel = f->grid.voxel_size;
    for (size_t i = 0; i < motion->frame_count; i++) {
        for (int j = 0; j < MF_JOINT_COUNT; j++)
            errors[i].joints[j] /= voxel;
        for (int e = 0; e < MF_END_COUNT; e++)
            errors[i].ends[e] /= voxel;
    }
    memset(out, 0, sizeof *out);
    mf_joint_error_summarize(errors, motion->frame_count, 1, &out->summary);
    mf_joint_error_summary one;
    mf_joint_error_summarize(errors, 2, 1, &one);
    out->first_frame_mean = one.mean;
    mf_joint_error_summarize(errors, motion->frame_count, motion->frame_count - 1, &one);
    out->last_frame_mean = one.mean;
    for (size_t i = 1; i < motion->frame_count; i++) {
        out->ms_per_frame += motion->frames[i].milliseconds;
        out->evaluations_per_frame += (double)motion->frames[i].evaluations;
    }
    if (motion->frame_count > 1) {
        out->ms_per_frame /= (double)(motion->frame_count - 1);
        out->evaluations_per_frame /= (double)(motion->frame_count - 1);
    }
    return MF_OK;
}

#endif
