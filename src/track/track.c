/* Motion estimation of the 10-segment model, frame after frame (Xu,
 * Yamasaki and Aizawa, section 3): each frame starts from the previous
 * frame's pose, the torso is searched first (translation and rotation
 * alternately), then every segment parent before child, so only the
 * current segment's motion is unknown when its cost is evaluated.
 *
 * Searches (the paper's and its baseline):
 *  - gradient: full search of a 5x5x5 window of Euler-angle steps around a
 *    centre; the centre moves to the window's minimum until it is the
 *    minimum itself. The torso alternates that with a 5x5x5 window of
 *    one-voxel translations until neither moves.
 *  - full: every Euler-angle offset within +-range at the same step.
 * Candidate rotations are R_delta * R_current with R_delta =
 * mf_quat_from_euler_xyz(offset * step) about the segment's current joint
 * in world axes; poses are stored as quaternions. A segment's correction
 * carries its descendants along rigidly (the paper's relative rotations),
 * so a child's search starts where its parent put it.
 *
 * Extensions of the paper, each measured in bench/bench_track.c:
 *  - the two-sided cost (track_cost.c); the frame's surface voxels are
 *    given to segments by their nearest moved reference voxel before each
 *    level of the tree (torso; head, upper limbs; lower limbs);
 *  - passes: the whole sweep runs again from the pose found, with the
 *    surface voxels re-assigned (with large motions the first sweep places
 *    the torso while the limbs still sit where they were);
 *  - the descent's rotations stay within the full search's +-range box;
 *  - by default only frame 0's surface voxels pay the one-sided term
 *    (interior ones pay only once a segment has moved by their depth):
 *    as accurate, and a third of the work.
 * Bounded evaluations (track_cost.c) give up on a candidate as soon as it
 * costs more than the window's centre, which changes no result.
 *
 * Each frame may sit in its own window of the sequence's lattice (grid.c):
 * the search runs in the frame window's voxels, the pose's torso translation
 * shifted by the windows' whole-voxel offset, so no pose depends on where a
 * window sits; a body whose box jumps by more than its size between frames
 * is followed by the start pose (a frame moved by mistake costs only itself).
 *
 * The reference voxels are never moved in place: each frame applies the
 * current pose to the rest (frame-0) positions, which is the paper's
 * propagated reference without ever rounding it to the grid.
 *
 * Candidates are independent, so they are evaluated in parallel; the
 * minimum is chosen serially with a fixed tie-break, and every cost is
 * summed in one fixed order, so results never depend on the thread count.
 *
 * This file holds the tracker and its frame loop; the moved reference and
 * the per-segment problem are in reference.c, the searches in search.c, the
 * cost in track_cost.c, recovery in recover.c, re-anchoring in reanchor.c and
 * the frame diagnostics in diagnostics.c. */
#include <assert.h>
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "base/internal.h"
#include "base/mathx.h"
#include "base/point_buckets.h"
#include "track/track_internal.h"
#include "volume/volume_internal.h"

/* ---------------------------------------------------------------------
 * The options: midframe's defaults (written here only; the command-line
 * help prints them from here) and the paper's search (section 3: the
 * one-sided cost over every reference voxel, one sweep a frame).
 * ------------------------------------------------------------------- */

void mf_track_options_default(mf_track_options *out_options)
{
    memset(out_options, 0, sizeof *out_options);
    out_options->cost = MF_TRACK_COST_TWO_SIDED;
    out_options->sample = MF_TRACK_SAMPLE_NEAREST;
    out_options->search = MF_TRACK_SEARCH_GRADIENT;
    out_options->voxels = MF_TRACK_VOXELS_SURFACE;
    out_options->step_degrees = 2.0;
    out_options->range_degrees = 30.0;
    out_options->reverse_weight = 2.0;
    out_options->cap = 8.0;
    out_options->passes = 3;
    out_options->max_iterations = 50;
    out_options->recover_threshold = 2.0;
    out_options->recover_range_degrees = 90.0;
    out_options->recover_step_degrees = 16.0;
    out_options->refit_ratio = 2.5;
    out_options->poor_fit_ratio = 3.0;
    out_options->threads = 0; /* the OpenMP default */
    out_options->max_candidates = 2000000; /* about 200 MB: a full search of +-120 degrees at 2 */
}

void mf_track_options_paper(mf_track_options *options)
{
    options->cost = MF_TRACK_COST_ONE_SIDED;
    options->voxels = MF_TRACK_VOXELS_ALL;
    options->passes = 1;
    options->recover_threshold = -1;
    options->refit_ratio = -1;
}

/* ---------------------------------------------------------------------
 * The tracker.
 * ------------------------------------------------------------------- */

static double elapsed_ms(const struct timespec *since)
{
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return 1e3 * (double)(now.tv_sec - since->tv_sec) + 1e-6 * (double)(now.tv_nsec - since->tv_nsec);
}

/* Rotations a search of +-range at step lists: (2 floor(range / step) + 1)^3. */
static double search_candidates(double range_degrees, double step_degrees)
{
    double side = 2 * floor(range_degrees / step_degrees) + 1;
    return side * side * side;
}

/* Each field on its own. */
static mf_status check_ranges(const mf_track_options *o, mf_error *err)
{
    if (!(o->step_degrees > 0 && o->step_degrees * (2 * WINDOW_RADIUS) < 180))
        return mf__error_set(err, MF_ERROR_INVALID,
                             "tracking: `step_degrees` %g must be above 0 and below 45 (the 5x5x5 window spans "
                             "four steps, under 180 degrees)",
                             o->step_degrees);
    if (!(o->range_degrees > 0 && o->range_degrees <= 180))
        return mf__error_set(err, MF_ERROR_INVALID, "tracking: `range_degrees` %g must be above 0, at most 180",
                             o->range_degrees);
    if (!(o->cap > 0 && isfinite(o->cap)) || !(o->reverse_weight >= 0 && isfinite(o->reverse_weight)))
        return mf__error_set(err, MF_ERROR_INVALID,
                             "tracking: `cap` %g must be above 0 and `reverse_weight` %g at least 0", o->cap,
                             o->reverse_weight);
    if (!(o->recover_range_degrees > 0 && o->recover_range_degrees <= 180) ||
        !(o->recover_step_degrees > 0 && o->recover_step_degrees <= 180) || isnan(o->recover_threshold) ||
        isnan(o->refit_ratio) || isnan(o->poor_fit_ratio))
        return mf__error_set(err, MF_ERROR_INVALID,
                             "tracking: `recover_range_degrees` %g and `recover_step_degrees` %g must be above 0, "
                             "at most 180 (and `recover_threshold`, `refit_ratio`, `poor_fit_ratio` numbers)",
                             o->recover_range_degrees, o->recover_step_degrees);
    if (!(isfinite(o->max_memory) && o->max_memory >= 0))
        return mf__error_set(err, MF_ERROR_INVALID, "tracking: `max_memory` %g is not a number of bytes >= 0",
                             o->max_memory);
    if (o->passes < 1 || o->max_iterations < 1 || o->max_candidates < 1 || o->threads < 0)
        return mf__error_set(err, MF_ERROR_INVALID,
                             "tracking: `passes` %d, `max_iterations` %d and `max_candidates` %d must each be "
                             ">= 1 (`threads` %d >= 0)",
                             o->passes, o->max_iterations, o->max_candidates, o->threads);
    return MF_OK;
}

/* The lost-limb search: its step on the search's lattice, its size. */
static mf_status check_recovery(const mf_track_options *o, mf_error *err)
{
    if (o->recover_threshold < 0 && o->refit_ratio < 0)
        return MF_OK; /* recovery and the torso re-search off: their lattice is not used */
    double stride = o->recover_step_degrees / o->step_degrees;
    if (stride < 1 || fabs(stride - round(stride)) > 1e-6 * stride)
        return mf__error_set(err, MF_ERROR_INVALID,
                             "tracking: `recover_step_degrees` %g is not a multiple of `step_degrees` %g (a whole one)",
                             o->recover_step_degrees, o->step_degrees);
    double side = 2 * floor(o->recover_range_degrees / o->recover_step_degrees) + 1;
    if (side > 101 || o->recover_range_degrees / o->step_degrees > 1000)
        return mf__error_set(err, MF_ERROR_INVALID,
                             "tracking: `recover_range_degrees` %g at `recover_step_degrees` %g needs %.0f steps "
                             "a side (at most 101, and at most 1000 steps of `step_degrees` %g)",
                             o->recover_range_degrees, o->recover_step_degrees, side, o->step_degrees);
    double count = search_candidates(o->recover_range_degrees, o->recover_step_degrees);
    if (count > o->max_candidates)
        return mf__error_set(err, MF_ERROR_LIMIT,
                             "tracking: the lost-limb search of `recover_range_degrees` %g at `recover_step_degrees` "
                             "%g lists %.0f candidates, above `max_candidates` %d",
                             o->recover_range_degrees, o->recover_step_degrees, count, o->max_candidates);
    return MF_OK;
}

mf_status mf_track_options_check(const mf_track_options *options, mf_error *err)
{
    assert(options);
    const mf_track_options *o = options;
    mf_status status = check_ranges(o, err);
    if (status != MF_OK)
        return status;
    if (o->range_degrees / o->step_degrees > 1000)
        return mf__error_set(err, MF_ERROR_INVALID,
                             "tracking: `range_degrees` %g at `step_degrees` %g is %.0f steps (at most 1000)",
                             o->range_degrees, o->step_degrees, o->range_degrees / o->step_degrees);
    /* The full search lists its whole box at once: refused before anything is allocated. */
    double count = search_candidates(o->range_degrees, o->step_degrees);
    if (o->search == MF_TRACK_SEARCH_FULL && count > o->max_candidates)
        return mf__error_set(err, MF_ERROR_LIMIT,
                             "tracking: the full search of `range_degrees` %g at `step_degrees` %g lists %.0f "
                             "candidates (about %.0f MiB), above `max_candidates` %d",
                             o->range_degrees, o->step_degrees, count, count * 100 / 1048576.0, o->max_candidates);
    return check_recovery(o, err);
}

/* The caller's options (the defaults for NULL), checked: a zero struct
 * is refused rather than read as the defaults. */
static mf_status resolve_options(const mf_track_options *in, mf_track_options *out, mf_error *err)
{
    mf_track_options o;
    if (in)
        o = *in;
    else
        mf_track_options_default(&o);
    mf_status status = mf_track_options_check(&o, err);
    if (status != MF_OK)
        return status;
    if (o.threads <= 0)
        o.threads = omp_get_max_threads();
    *out = o;
    return MF_OK;
}

/* A frame's working set, refused before anything is allocated: the volumes
 * of a frame on the body's window, the tracker's per-voxel arrays (the
 * inside-share mask, the rest labels, the segment box's occupancy and
 * distance, at most the window) and its per-reference-voxel ones (moved and
 * relative positions, the order). */
static mf_status check_working_memory(const mf_reference_body *body, const mf_track_options *o, mf_error *err)
{
    const double voxels = (double)mf_grid_voxel_count(&body->grid), points = (double)body->point_count;
    const double volumes = mf__grid_frame_bytes(body->grid.dims);
    const double tracker = voxels * (sizeof(uint16_t) + 1 + 1 + sizeof(float)) +
                           points * (6 * sizeof(double) + sizeof(uint32_t));
    const double limit = mf__grid_memory_limit(o->max_memory);
    if (volumes + tracker <= limit)
        return MF_OK;
    const int32_t *d = body->grid.dims;
    return mf__error_set(err, MF_ERROR_LIMIT,
                         "tracking: a frame's volumes on the %d x %d x %d window (%.1f MiB) and the tracker's arrays "
                         "for %zu reference voxels (%.1f MiB) need %.1f MiB, above the limit of %.1f MiB",
                         (int)d[0], (int)d[1], (int)d[2], volumes / 1048576.0, body->point_count, tracker / 1048576.0,
                         (volumes + tracker) / 1048576.0, limit / 1048576.0);
}

void mf_tracker_free(mf_tracker *tracker)
{
    if (!tracker)
        return;
    free(tracker->moved);
    free(tracker->relative);
    free(tracker->surface_order);
    free(tracker->surface_label);
    free(tracker->surface_gap2_found);
    free(tracker->surface_gap2);
    free(tracker->relative_surface);
    free(tracker->segment_mask);
    free(tracker->rest_labels);
    free(tracker->point_order);
    mf_reference_free(tracker->own_body);
    mf__segment_box_free(&tracker->box);
    mf__point_buckets_free(&tracker->buckets);
    free(tracker->search.memo.slots);
    free(tracker->search.pending);
    free(tracker->search.pending_cost);
    free(tracker);
}

/* Diagonal of the box of a reference body's voxels. */
static double reference_size(const mf_reference_body *body)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, d2 = 0;
    for (size_t i = 0; i < body->point_count; i++) {
        for (int a = 0; a < 3; a++) {
            lo[a] = body->points[3 * i + a] < lo[a] ? body->points[3 * i + a] : lo[a];
            hi[a] = body->points[3 * i + a] > hi[a] ? body->points[3 * i + a] : hi[a];
        }
    }
    for (int a = 0; a < 3 && body->point_count > 0; a++)
        d2 += (hi[a] - lo[a]) * (hi[a] - lo[a]);
    return sqrt(d2);
}

mf_status mf_tracker_create(const mf_reference_body *body, const mf_track_options *options, mf_tracker **out_tracker,
                            mf_error *err)
{
    assert(body && out_tracker);
    *out_tracker = NULL;
    mf_tracker *t = calloc(1, sizeof *t);
    if (!t)
        return mf__error_set(err, MF_ERROR_NOMEM, "tracking: out of memory");
    t->body = body;
    mf_status resolved = resolve_options(options, &t->options, err);
    if (resolved != MF_OK) {
        mf_tracker_free(t);
        return resolved;
    }
    mf_status fits = check_working_memory(body, &t->options, err);
    if (fits != MF_OK) {
        mf_tracker_free(t);
        return fits;
    }
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        mf_grid_world_to_voxel(&body->grid, body->rest.joints[j], t->rest.joints[j]);
    for (int e = 0; e < MF_END_COUNT; e++) {
        t->rest.has_end[e] = body->rest.has_end[e];
        mf_grid_world_to_voxel(&body->grid, body->rest.ends[e], t->rest.ends[e]);
    }
    mf_pose_set_identity(&t->pose);
    t->previous = t->pose;
    t->moved = malloc((body->point_count + 1) * 3 * sizeof *t->moved);
    t->relative = malloc((body->point_count + 1) * 3 * sizeof *t->relative); /* a segment with its children */
    size_t voxels = mf_grid_voxel_count(&body->grid);
    t->segment_mask = calloc(voxels, sizeof *t->segment_mask);
    t->rest_labels = malloc(voxels);
    t->point_order = malloc((body->point_count + 1) * sizeof *t->point_order);
    t->point_capacity = body->point_count;
    if (!t->moved || !t->relative || !t->segment_mask || !t->rest_labels || !t->point_order) {
        mf_tracker_free(t);
        return mf__error_set(err, MF_ERROR_NOMEM, "tracking: out of memory for %zu reference voxels",
                             body->point_count);
    }
    mf__tracker_paint_rest_labels(t);
    t->body_size = reference_size(body);
    if (mf__tracker_order_points(t) != MF_OK) {
        mf_tracker_free(t);
        return mf__error_set(err, MF_ERROR_NOMEM, "tracking: out of memory for %zu reference voxels",
                             body->point_count);
    }
    t->search.threads = t->options.threads;
    t->search.step_radians = t->options.step_degrees * MF_PI / 180.0;
    *out_tracker = t;
    return MF_OK;
}

/* Moves every reference voxel by the current pose. */

/* Constant velocity: the last frame-to-frame motion repeated once more. */
static void predict_pose(const mf_pose *current, const mf_pose *previous, mf_pose *out)
{
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        double back[4], step[4], next[4];
        mf_quat_conjugate(back, previous->rotations[s]);
        mf_quat_multiply(step, current->rotations[s], back);
        mf_quat_multiply(next, step, current->rotations[s]);
        mf_quat_normalize(next);
        mf_quat_canonicalize(next);
        memcpy(out->rotations[s], next, sizeof next);
    }
    for (int a = 0; a < 3; a++)
        out->translation[a] = 2 * current->translation[a] - previous->translation[a];
}

static int same_grid(const mf_grid *a, const mf_grid *b)
{
    for (int i = 0; i < 3; i++) {
        if (a->dims[i] != b->dims[i] || a->origin[i] != b->origin[i])
            return 0;
    }
    return a->voxel_size == b->voxel_size;
}

/* Moves a pose between the body window's voxel coordinates and a frame
 * window's (sign -1: into the frame's): windows of one lattice differ by a
 * whole-voxel offset, and the torso translation carries every segment, so
 * shifting it moves the whole reference. Translations are whole voxels, so
 * the round trip is exact. */
static void shift_pose(mf_pose *pose, const double offset[3], double sign)
{
    for (int a = 0; a < 3; a++)
        pose->translation[a] += sign * offset[a];
}

/* The frame's window relative to the body's (whole voxels), or an error. */
static mf_status frame_offset(const mf_tracker *t, const mf_volume *volume, const mf_distance_field *field,
                              double out_offset[3], mf_error *err)
{
    const mf_grid *body = &t->body->grid, *frame = &volume->grid;
    if (!same_grid(frame, &field->grid))
        return mf__error_set(err, MF_ERROR_INVALID,
                             "tracking: frame %zu: its volume and distance field are on different grids",
                             t->frames_done);
    if (!mf__grid_lattice_offset(body, frame, out_offset))
        return mf__error_set(err, MF_ERROR_INVALID,
                             "tracking: frame %zu is not on the reference body's lattice (voxel size %.9g against "
                             "%.9g, or its window origin is not a whole number of voxels from the body's)",
                             t->frames_done, frame->voxel_size, body->voxel_size);
    return MF_OK;
}

/* Centre of the box of a frame's occupied voxels, in the body window's
 * voxels (offset: the frame window's origin from the body's). */
static void occupied_centre(const mf_volume *volume, const double offset[3], double out[3])
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < volume->occupied_count; i++) {
        double v[3];
        mf__voxel_coordinates(&volume->grid, volume->occupied[i], v);
        for (int a = 0; a < 3; a++) {
            lo[a] = v[a] < lo[a] ? v[a] : lo[a];
            hi[a] = v[a] > hi[a] ? v[a] : hi[a];
        }
    }
    for (int a = 0; a < 3; a++)
        out[a] = 0.5 * (lo[a] + hi[a]) + offset[a];
}

/* A body that jumped by more than its own size since the last frame (a
 * frame moved by mistake, or back from one; a cut) would cost the search,
 * which follows motion voxel by voxel, a walk of hundreds of voxels (the
 * cost beyond a window pulls it there, at about twice the frame's work):
 * the start pose jumps with it, by the whole voxels its box centre moved. */
static void follow_jump(mf_tracker *t, const mf_volume *volume, const double offset[3])
{
    double centre[3], jump[3];
    occupied_centre(volume, offset, centre);
    mf_v3_sub(jump, centre, t->last_centre);
    memcpy(t->last_centre, centre, sizeof centre);
    if (t->frames_done == 0 || !(sqrt(mf_v3_dot(jump, jump)) > t->body_size))
        return;
    for (int a = 0; a < 3; a++) {
        t->pose.translation[a] += round(jump[a]);
        t->previous.translation[a] += round(jump[a]); /* the velocity stays */
    }
}

/* Searches one segment (frame 0 is only scored) and moves the pose there. */
static mf_status track_segment(mf_tracker *t, int segment, const mf_volume *volume, const mf_distance_field *field,
                               double *out_cost, mf_error *err)
{
    mf__segment_problem problem;
    mf_status status = mf__tracker_prepare_problem(t, segment, 0, volume, field, &problem, err);
    if (status != MF_OK)
        return status;
    t->search.problem = &problem;
    mf__memo_clear(&t->search.memo);
    mf__candidate best;
    memset(&best, 0, sizeof best);
    if (t->frames_done == 0)
        status = mf__search_evaluate(&t->search, &best, 1, INFINITY, out_cost, err);
    else
        status = mf__search_segment(t, segment, &best, out_cost, err);
    t->search.problem = NULL;
    if (status == MF_OK)
        mf__tracker_apply_candidate(t, segment, &best);
    return status;
}

/* The frame's sweeps over the body, from the current pose: each level of
 * the tree, options->passes times, with the lost-limb recovery after the
 * first. costs: each segment's cost per voxel from its last search. */
static mf_status sweep_body(mf_tracker *t, const mf_volume *volume, const mf_distance_field *field,
                            double costs[MF_SEGMENT_COUNT], mf_error *err)
{
    mf_status status = MF_OK;
    for (int level = 0; level < LEVEL_COUNT * t->options.passes; level++) {
        if (t->options.cost == MF_TRACK_COST_TWO_SIDED) {
            status = mf__tracker_assign_surface(t, volume, err);
            if (status != MF_OK)
                return status;
        }
        for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
            if (mf__segment_level[s] != level % LEVEL_COUNT)
                continue;
            status = track_segment(t, s, volume, field, &costs[s], err);
            if (status != MF_OK)
                return status;
        }
        if (level == LEVEL_COUNT - 1 && t->frames_done > 0 && t->options.recover_threshold >= 0 &&
            t->options.cost == MF_TRACK_COST_TWO_SIDED) {
            status = mf__tracker_recover_lost_segments(t, volume, field, err);
            if (status != MF_OK)
                return status;
        }
    }
    return MF_OK;
}

/* A frame far worse than the typical one: from the frame's start pose, the
 * torso re-search (recover.c), then the sweeps again; kept when the whole
 * body costs less, else the pose found first stays. */
static mf_status refit_frame(mf_tracker *t, const mf_volume *volume, const mf_distance_field *field,
                             const mf_pose *start, double costs[MF_SEGMENT_COUNT], mf_frame_fit *fit, mf_error *err)
{
    mf_pose found = t->pose;
    uint32_t recovered = t->recovered;
    double found_costs[MF_SEGMENT_COUNT], cost, unexplained;
    memcpy(found_costs, costs, sizeof found_costs);
    t->pose = *start;
    mf_status status = mf__tracker_research_torso(t, volume, field, err);
    if (status == MF_OK)
        status = sweep_body(t, volume, field, costs, err);
    if (status == MF_OK)
        status = mf__tracker_measure_fit(t, volume, costs, &cost, &unexplained, err);
    if (status != MF_OK)
        return status;
    if (cost < fit->cost) {
        fit->cost = cost;
        fit->unexplained = unexplained;
        fit->refit = 1;
        return MF_OK;
    }
    t->pose = found;
    t->recovered = recovered;
    memcpy(costs, found_costs, sizeof found_costs);
    return MF_OK;
}

/* The frame's fit against the typical one (mf_frame_fit), after the
 * re-search where it is far worse; frame 0 is measured, not judged. */
static mf_status judge_fit(mf_tracker *t, const mf_volume *volume, const mf_distance_field *field,
                           const mf_pose *start, double costs[MF_SEGMENT_COUNT], mf_frame_fit *fit, mf_error *err)
{
    memset(fit, 0, sizeof *fit);
    mf__tracker_typical_fit(t, &fit->typical_cost, &fit->typical_unexplained);
    mf_status status = mf__tracker_measure_fit(t, volume, costs, &fit->cost, &fit->unexplained, err);
    if (status != MF_OK || t->frames_done == 0)
        return status;
    if (mf__fit_is_far_worse(fit, t->options.refit_ratio))
        status = refit_frame(t, volume, field, start, costs, fit, err);
    if (status != MF_OK)
        return status;
    fit->poor = mf__fit_is_far_worse(fit, t->options.poor_fit_ratio);
    mf__tracker_remember_fit(t, fit->cost, fit->unexplained);
    return MF_OK;
}

static mf_status estimate_pose(mf_tracker *t, const mf_volume *volume, const mf_distance_field *field,
                               mf_motion_frame *out_frame, mf_error *err)
{
    double offset[3];
    mf_status status = frame_offset(t, volume, field, offset, err);
    if (status != MF_OK)
        return status;
    if (volume->occupied_count == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "tracking: frame %zu has no occupied voxel", t->frames_done);
    struct timespec started;
    clock_gettime(CLOCK_MONOTONIC, &started);
    follow_jump(t, volume, offset);
    mf_pose last = t->pose;
    if (t->options.predict && t->frames_done >= 2)
        predict_pose(&t->pose, &t->previous, &t->pose);
    /* The search runs in the frame window's voxels, where its volume and
     * field are read; the pose goes back to the body's afterwards. */
    shift_pose(&t->pose, offset, -1);
    mf_pose start = t->pose;
    mf_pose last_here = last;
    shift_pose(&last_here, offset, -1);
    t->search.evaluations = 0;
    t->recovered = 0;
    double costs[MF_SEGMENT_COUNT];
    mf_frame_fit fit;
    status = sweep_body(t, volume, field, costs, err);
    if (status == MF_OK)
        status = judge_fit(t, volume, field, &start, costs, &fit, err);
    if (status != MF_OK)
        return status;
    memset(out_frame, 0, sizeof *out_frame);
    memcpy(out_frame->cost, costs, sizeof costs);
    if (t->frames_done > 0)
        mf__tracker_hold_lost_segments(t, volume, &last_here, out_frame->cost);
    shift_pose(&t->pose, offset, 1);
    mf__tracker_measure_inside_share(t, out_frame->inside_share); /* on the body's window */
    out_frame->pose = t->pose;
    mf_v3_scale(out_frame->pose.translation, t->pose.translation, t->body->grid.voxel_size);
    mf_pose_apply_rig(&t->body->rest, &out_frame->pose, &out_frame->posed);
    out_frame->evaluations = t->search.evaluations;
    out_frame->recovered = t->recovered;
    out_frame->fit = fit;
    if (t->options.reanchor && t->frames_done > 0) {
        shift_pose(&t->pose, offset, -1); /* the frame's voxels, carried back to rest coordinates */
        status = mf__tracker_reanchor(t, volume, err);
        shift_pose(&t->pose, offset, 1);
        if (status != MF_OK)
            return status;
    }
    t->previous = last;
    t->frames_done++;
    out_frame->milliseconds = elapsed_ms(&started);
    return MF_OK;
}

mf_status mf_tracker_track_frame(mf_tracker *tracker, const mf_volume *volume, const mf_distance_field *field,
                                 mf_motion_frame *out_frame, mf_error *err)
{
    assert(tracker && volume && field && out_frame);
    return estimate_pose(tracker, volume, field, out_frame, err);
}

void mf_tracker_get_state(const mf_tracker *tracker, mf_tracker_state *out_state)
{
    assert(tracker && out_state);
    memset(out_state, 0, sizeof *out_state);
    out_state->pose = tracker->pose;
    out_state->previous = tracker->previous;
    out_state->frames_done = tracker->frames_done;
    memcpy(out_state->fit_history, tracker->fit_history, sizeof out_state->fit_history);
    out_state->fit_count = tracker->fit_count;
    memcpy(out_state->last_centre, tracker->last_centre, sizeof out_state->last_centre);
}

mf_status mf_tracker_set_state(mf_tracker *tracker, const mf_tracker_state *state, mf_error *err)
{
    assert(tracker && state);
    /* A re-anchored reference is rebuilt from every frame so far: not worth a
     * checkpoint of its voxels. */
    if (tracker->options.reanchor)
        return mf__error_set(err, MF_ERROR_INVALID, "tracking: the state of a re-anchoring tracker cannot be set");
    tracker->pose = state->pose;
    tracker->previous = state->previous;
    tracker->frames_done = (size_t)state->frames_done;
    memcpy(tracker->fit_history, state->fit_history, sizeof tracker->fit_history);
    tracker->fit_count = (size_t)state->fit_count;
    memcpy(tracker->last_centre, state->last_centre, sizeof tracker->last_centre);
    return MF_OK;
}
