/* Tests for the motion estimation (track.c, track_cost.c, track_error.c):
 * exact cases (a frame tracked against itself, a whole-voxel shift), the
 * accuracy targets on synthetic and CesiumMan sequences, gradient versus
 * full search, one- versus two-sided cost, thread-count independence, a
 * segment missing from a frame (held, its cost NaN). `midframe track` is
 * tested in tests/cli/track.sh; the full sweeps with timings live in
 * bench/bench_track.c. */
#include "test_support.h"

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "track_fixture.h"
#include "base/internal.h"
#include "base/mathx.h"
#include "model/model_internal.h"
#include "tools/synth_internal.h"
#include "volume/volume_internal.h"

static void fixture_synth(mf_synth_motion motion, size_t step, int resolution, fixture *f)
{
    mf_error err;
    if (fixture_make_synth(motion, 30, 30.0, step, resolution, MF_DISTANCE_L1, f, &err) != MF_OK)
        fail_msg("synthetic %s: %s", mf_synth_motion_name(motion), err.message);
}

/* Tracks and scores; errors in voxels. */
static void track_and_score(const fixture *f, const mf_track_options *options, fixture_score *score,
                            mf_motion **out_motion)
{
    mf_motion *motion = NULL;
    mf_error err;
    if (fixture_track(f, options, 0, &motion, &err) != MF_OK)
        fail_msg("tracking: %s", err.message);
    mf_joint_error *errors = calloc(f->count, sizeof *errors);
    assert_non_null(errors);
    if (fixture_score_motion(f, motion, errors, score, &err) != MF_OK)
        fail_msg("scoring: %s", err.message);
    free(errors);
    if (out_motion)
        *out_motion = motion;
    else
        mf_motion_free(motion);
}

static void print_score(const char *what, const fixture_score *s)
{
    print_message("%-34s joints mean %.3f max %.3f | ends mean %.3f max %.3f | frame 1 %.3f, last %.3f | "
                  "%.0f evaluations/frame (voxels)\n",
                  what, s->summary.mean, s->summary.max, s->summary.end_mean_all, s->summary.end_max_all,
                  s->first_frame_mean, s->last_frame_mean, s->evaluations_per_frame);
}

static void print_joints(const fixture_score *s)
{
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        print_message("    %-16s mean %.3f max %.3f\n", mf_joint_name(j), s->summary.joint_mean[j],
                      s->summary.joint_max[j]);
    for (int e = 0; e < MF_END_COUNT; e++)
        print_message("    %-16s mean %.3f max %.3f\n", mf_end_name(e), s->summary.end_mean[e], s->summary.end_max[e]);
}

/* ---------------------------------------------------------------------
 * Exact cases.
 * ------------------------------------------------------------------- */

static void test_frame_tracked_against_itself_stays_put(void **state)
{
    (void)state;
    fixture f;
    fixture_synth(MF_SYNTH_MOTION_ARMS, 1, 64, &f);
    /* Frame 1 := frame 0 again. */
    mf_volume *keep_volume = f.volumes[1];
    mf_distance_field *keep_field = f.fields[1];
    f.volumes[1] = f.volumes[0];
    f.fields[1] = f.fields[0];
    size_t keep_count = f.count;
    f.count = 2;
    mf_motion *motion = NULL;
    mf_error err;
    assert_int_equal(fixture_track(&f, NULL, 0, &motion, &err), MF_OK);
    for (size_t i = 0; i < 2; i++) {
        const mf_motion_frame *fr = &motion->frames[i];
        for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
            assert_true(fr->pose.rotations[s][0] == 1.0);
            assert_true(fr->cost[s] == 0.0);
            assert_true(fr->inside_share[s] < 0.05);
        }
        for (int a = 0; a < 3; a++)
            assert_true(fr->pose.translation[a] == 0.0);
        for (int j = 0; j < MF_JOINT_COUNT; j++)
            for (int a = 0; a < 3; a++)
                assert_true(fabs(fr->posed.joints[j][a] - f.rest.joints[j][a]) < 1e-12);
    }
    assert_true(motion->frames[1].evaluations > 10);
    mf_motion_free(motion);
    f.volumes[1] = keep_volume;
    f.fields[1] = keep_field;
    f.count = keep_count;
    fixture_free(&f);
}

/* Re-anchoring on a body that does not move: every frame's voxels become
 * the reference, and they are the same voxels, so nothing moves (the
 * reference is carried back exactly through the identity pose). */
static void test_reanchoring_a_still_body_stays_put(void **state)
{
    (void)state;
    fixture f;
    fixture_synth(MF_SYNTH_MOTION_ARMS, 1, 64, &f);
    mf_volume *keep_volumes[4];
    mf_distance_field *keep_fields[4];
    for (size_t i = 0; i < 4; i++) {
        keep_volumes[i] = f.volumes[i];
        keep_fields[i] = f.fields[i];
        f.volumes[i] = f.volumes[0];
        f.fields[i] = f.fields[0];
    }
    size_t keep_count = f.count;
    f.count = 4;
    mf_track_options options;
    mf_track_options_default(&options);
    options.reanchor = 1;
    mf_motion *motion = NULL;
    mf_error err;
    assert_int_equal(fixture_track(&f, &options, 0, &motion, &err), MF_OK);
    for (size_t i = 0; i < 4; i++) {
        const mf_motion_frame *fr = &motion->frames[i];
        for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
            assert_true(fr->pose.rotations[s][0] == 1.0);
            assert_true(fr->inside_share[s] < 0.05);
        }
        for (int a = 0; a < 3; a++)
            assert_true(fr->pose.translation[a] == 0.0);
    }
    mf_motion_free(motion);
    for (size_t i = 0; i < 4; i++) {
        f.volumes[i] = keep_volumes[i];
        f.fields[i] = keep_fields[i];
    }
    f.count = keep_count;
    fixture_free(&f);
}

static void test_whole_voxel_shift_is_found_exactly(void **state)
{
    (void)state;
    mf_synth_options o;
    mf_synth_options_default(&o);
    o.frames = 2;
    o.resolution = 96;
    mf_synth *synth = NULL;
    mf_mesh *mesh = NULL, *shifted = NULL;
    uint8_t *labels = NULL;
    mf_error err;
    assert_int_equal(mf_synth_create(&o, &synth, &err), MF_OK);
    assert_int_equal(mf_synth_frame(synth, 0, &mesh, &labels, &err), MF_OK);
    mf_rig rig;
    mf_synth_rest_rig(synth, &rig);
    float lo[3], hi[3];
    mf_mesh_compute_bounds(mesh, lo, hi);
    mf_grid grid;
    mf_grid_options g;
    mf_grid_options_default(&g);
    g.resolution = 64;
    assert_int_equal(mf_grid_fit(lo, hi, &g, &grid, &err), MF_OK);
    const int shift[3] = {2, -1, 3};
    assert_int_equal(mf_mesh_copy(mesh, &shifted, &err), MF_OK);
    for (uint32_t v = 0; v < shifted->vertex_count; v++)
        for (int a = 0; a < 3; a++)
            shifted->positions[3 * v + a] += (float)(shift[a] * grid.voxel_size);
    mf_volume *v0 = NULL, *v1 = NULL;
    mf_distance_field *d0 = NULL, *d1 = NULL;
    assert_int_equal(mf_volume_build(mesh, &grid, NULL, &v0, &err), MF_OK);
    assert_int_equal(mf_volume_build(shifted, &grid, NULL, &v1, &err), MF_OK);
    assert_int_equal(mf_distance_build(v0, MF_DISTANCE_L1, &d0, &err), MF_OK);
    assert_int_equal(mf_distance_build(v1, MF_DISTANCE_L1, &d1, &err), MF_OK);
    mf_reference_body *body = NULL;
    mf_tracker *tracker = NULL;
    assert_int_equal(mf_reference_build_from_labels(v0, mesh, labels, mesh->vertex_count, &rig, &body, &err), MF_OK);
    for (int cost = 0; cost < 2; cost++) {
        mf_track_options options;
        mf_track_options_default(&options);
        options.cost = (mf_track_cost)cost;
        assert_int_equal(mf_tracker_create(body, &options, &tracker, &err), MF_OK);
        mf_motion_frame frame;
        assert_int_equal(mf_tracker_track_frame(tracker, v0, d0, &frame, &err), MF_OK);
        assert_int_equal(mf_tracker_track_frame(tracker, v1, d1, &frame, &err), MF_OK);
        for (int a = 0; a < 3; a++)
            assert_true(fabs(frame.pose.translation[a] - shift[a] * grid.voxel_size) < 1e-9);
        /* The one-sided cost finds the shift exactly. The two-sided one first
         * places the torso with the surface voxels given out before the
         * shift, and may keep a small turn where the cost is flat (the
         * round head); the joints still land within a voxel. */
        for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
            if (options.cost == MF_TRACK_COST_ONE_SIDED) {
                assert_true(frame.cost[s] == 0.0);
                assert_true(mf_quat_angle(frame.pose.rotations[s]) < 1e-12);
            }
        }
        for (int j = 0; j < MF_JOINT_COUNT; j++) {
            double expected[3];
            for (int a = 0; a < 3; a++)
                expected[a] = rig.joints[j][a] + shift[a] * grid.voxel_size;
            assert_true(mf_v3_distance(frame.posed.joints[j], expected) < grid.voxel_size);
        }
        mf_tracker_free(tracker);
        tracker = NULL;
    }
    /* A frame on another grid is refused. */
    mf_volume other = *v1;
    other.grid.dims[0]++;
    assert_int_equal(mf_tracker_create(body, NULL, &tracker, &err), MF_OK);
    mf_motion_frame frame;
    assert_int_equal(mf_tracker_track_frame(tracker, &other, d1, &frame, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "grid"));
    /* So is an empty frame. */
    other = *v1;
    other.occupied_count = 0;
    assert_int_equal(mf_tracker_track_frame(tracker, &other, d1, &frame, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "no occupied voxel"));
    mf_tracker_free(tracker);
    mf_reference_free(body);
    mf_distance_free(d0);
    mf_distance_free(d1);
    mf_volume_free(v0);
    mf_volume_free(v1);
    free(labels);
    mf_mesh_free(mesh);
    mf_mesh_free(shifted);
    mf_synth_free(synth);
}

/* The pose does not depend on where a frame's window sits on the lattice:
 * frames 1 and 2 of a walk, each on its own window and on that window moved
 * by whole voxels (and grown), give the same motion, re-anchoring or not. A
 * window off the lattice, or of another voxel size, is refused by frame. */
static void build_on(const mf_mesh *mesh, const mf_grid *grid, mf_volume **out_volume, mf_distance_field **out_field)
{
    mf_error err;
    if (mf_volume_build(mesh, grid, NULL, out_volume, &err) != MF_OK ||
        mf_distance_build(*out_volume, MF_DISTANCE_L1, out_field, &err) != MF_OK)
        fail_msg("%s", err.message);
}

static void track_windows(const mf_reference_body *body, const mf_track_options *options, mf_volume *const *volumes,
                          mf_distance_field *const *fields, mf_motion_frame out[3])
{
    mf_tracker *tracker = NULL;
    mf_error err;
    assert_int_equal(mf_tracker_create(body, options, &tracker, &err), MF_OK);
    for (int i = 0; i < 3; i++)
        if (mf_tracker_track_frame(tracker, volumes[i], fields[i], &out[i], &err) != MF_OK)
            fail_msg("frame %d: %s", i, err.message);
    mf_tracker_free(tracker);
}

static void test_shifted_window_gives_the_same_pose(void **state)
{
    (void)state;
    mf_synth_options o;
    mf_synth_options_default(&o);
    o.motion = MF_SYNTH_MOTION_WALK;
    o.frames = 9;
    o.resolution = 96;
    mf_synth *synth = NULL;
    mf_error err;
    assert_int_equal(mf_synth_create(&o, &synth, &err), MF_OK);
    mf_rig rig;
    mf_synth_rest_rig(synth, &rig);
    mf_mesh *meshes[3] = {NULL};
    uint8_t *labels = NULL;
    float lo[9], hi[9];
    for (int i = 0; i < 3; i++) {
        assert_int_equal(mf_synth_frame(synth, 4 * i, &meshes[i], i == 0 ? &labels : NULL, &err), MF_OK);
        mf_mesh_compute_bounds(meshes[i], lo + 3 * i, hi + 3 * i);
    }
    mf_grid_options g;
    mf_grid_options_default(&g);
    g.resolution = 64;
    mf_sequence_grid fit;
    assert_int_equal(mf_grid_fit_frames(lo, hi, 3, NULL, &g, &fit, &err), MF_OK);
    mf_volume *own[3] = {NULL}, *moved[3] = {NULL};
    mf_distance_field *own_fields[3] = {NULL}, *moved_fields[3] = {NULL};
    const int shift[3] = {-5, 3, -7};
    for (int i = 0; i < 3; i++) {
        mf_grid window, other;
        assert_int_equal(mf_grid_window(&fit.lattice, meshes[i], &window, &err), MF_OK);
        other = window;
        for (int a = 0; a < 3 && i > 0; a++) {
            other.origin[a] += shift[a] * window.voxel_size;
            other.dims[a] += 12; /* the body stays inside */
        }
        build_on(meshes[i], &window, &own[i], &own_fields[i]);
        build_on(meshes[i], &other, &moved[i], &moved_fields[i]);
    }
    mf_reference_body *body = NULL;
    assert_int_equal(mf_reference_build_from_labels(own[0], meshes[0], labels, meshes[0]->vertex_count, &rig, &body,
                                                    &err), MF_OK);
    for (int reanchor = 0; reanchor < 2; reanchor++) {
        mf_track_options options;
        mf_track_options_default(&options);
        options.reanchor = reanchor;
        mf_motion_frame a[3], b[3];
        track_windows(body, &options, own, own_fields, a);
        track_windows(body, &options, moved, moved_fields, b);
        assert_true(mf_v3_distance(a[2].pose.translation, a[0].pose.translation) > 2 * fit.lattice.voxel_size);
        for (int i = 1; i < 3; i++) {
            for (int k = 0; k < 3; k++)
                assert_true(fabs(a[i].pose.translation[k] - b[i].pose.translation[k]) < 1e-9);
            for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
                for (int k = 0; k < 4; k++)
                    assert_true(fabs(a[i].pose.rotations[s][k] - b[i].pose.rotations[s][k]) < 1e-9);
                assert_true(fabs(a[i].cost[s] - b[i].cost[s]) < 1e-9);
                assert_true(fabs(a[i].inside_share[s] - b[i].inside_share[s]) < 1e-12);
            }
        }
    }
    /* Off the lattice by a third of a voxel, or with another voxel size: refused. */
    mf_tracker *tracker = NULL;
    mf_motion_frame frame;
    assert_int_equal(mf_tracker_create(body, NULL, &tracker, &err), MF_OK);
    assert_int_equal(mf_tracker_track_frame(tracker, own[0], own_fields[0], &frame, &err), MF_OK);
    mf_volume off = *own[1];
    mf_distance_field off_field = *own_fields[1];
    off.grid.origin[1] += off.grid.voxel_size / 3;
    off_field.grid = off.grid;
    assert_int_equal(mf_tracker_track_frame(tracker, &off, &off_field, &frame, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "frame 1 is not on the reference body's lattice"));
    off = *own[1];
    off.grid.voxel_size *= 1.001;
    off_field.grid = off.grid;
    assert_int_equal(mf_tracker_track_frame(tracker, &off, &off_field, &frame, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "lattice"));
    mf_tracker_free(tracker);
    mf_reference_free(body);
    for (int i = 0; i < 3; i++) {
        mf_volume_free(own[i]);
        mf_volume_free(moved[i]);
        mf_distance_free(own_fields[i]);
        mf_distance_free(moved_fields[i]);
        mf_mesh_free(meshes[i]);
    }
    free(labels);
    mf_synth_free(synth);
}

/* ---------------------------------------------------------------------
 * Accuracy targets (errors in voxels of the 128 grid).
 * ------------------------------------------------------------------- */

/* Accepts a joint error up to about 1.5x the one measured (the figures in
 * the callers' comments): enough for a change of rounding, not for a change
 * of method (dropping the mirror term doubles the error on arms). */
static void check_synthetic(mf_synth_motion motion, size_t step, double mean_limit, double max_limit)
{
    fixture f;
    fixture_synth(motion, step, 128, &f);
    fixture_score score;
    track_and_score(&f, NULL, &score, NULL);
    char what[64];
    snprintf(what, sizeof what, "%s, every %zu%s frame, 30 fps", mf_synth_motion_name(motion), step,
             step == 1 ? "st" : "rd");
    print_score(what, &score);
    assert_true(score.summary.mean <= mean_limit);
    assert_true(score.summary.max <= max_limit);
    /* No drift: the error does not build up over the sequence. */
    assert_true(score.last_frame_mean <= 2 * score.first_frame_mean);
    fixture_free(&f);
}

static void test_synthetic_arms_every_frame(void **state)
{
    (void)state;
    check_synthetic(MF_SYNTH_MOTION_ARMS, 1, 0.09, 0.90); /* measured mean 0.059, max 0.594 */
}

static void test_synthetic_arms_every_third_frame(void **state)
{
    (void)state;
    check_synthetic(MF_SYNTH_MOTION_ARMS, 3, 0.075, 0.66); /* measured mean 0.048, max 0.438 */
}

static void test_synthetic_walk_every_frame(void **state)
{
    (void)state;
    check_synthetic(MF_SYNTH_MOTION_WALK, 1, 0.91, 2.6); /* measured mean 0.607, max 1.747 */
}

static void test_synthetic_walk_every_third_frame(void **state)
{
    (void)state;
    check_synthetic(MF_SYNTH_MOTION_WALK, 3, 0.77, 1.6); /* measured mean 0.510, max 1.055 */
}

static int load_cesiumman(size_t step, int resolution, fixture *f)
{
    const char *dir = mf_test_shared("cesiumman-walk/joints.json");
    if (!dir)
        return 0;
    char folder[2048];
    snprintf(folder, sizeof folder, "%s", mf_test_shared("cesiumman-walk"));
    mf_error err;
    if (fixture_load_cesiumman(folder, step, resolution, MF_DISTANCE_L1, f, &err) != MF_OK)
        fail_msg("CesiumMan: %s", err.message);
    return 1;
}

/* Limits about 1.5x the measured joint error (mean, max) and end error (mean). */
static void check_cesiumman(size_t step, double mean_limit, double max_limit, double end_mean_limit)
{
    fixture f;
    MF_TEST_SKIP_UNLESS(load_cesiumman(step, 128, &f));
    fixture_score two, one;
    track_and_score(&f, NULL, &two, NULL);
    mf_track_options options;
    mf_track_options_default(&options);
    options.cost = MF_TRACK_COST_ONE_SIDED;
    track_and_score(&f, &options, &one, NULL);
    char what[64];
    snprintf(what, sizeof what, "CesiumMan every %zu, two-sided", step);
    print_score(what, &two);
    print_joints(&two);
    snprintf(what, sizeof what, "CesiumMan every %zu, one-sided", step);
    print_score(what, &one);
    assert_true(two.summary.mean <= mean_limit);
    assert_true(two.summary.max <= max_limit);
    assert_true(two.summary.end_mean_all <= end_mean_limit);
    /* The paper's one-sided cost loses limbs; the two-sided one must not be worse. */
    assert_true(two.summary.mean <= one.summary.mean);
    assert_true(two.summary.end_mean_all <= one.summary.end_mean_all);
    fixture_free(&f);
}

static void test_cesiumman_every_frame(void **state)
{
    (void)state;
    check_cesiumman(1, 1.15, 3.4, 1.9); /* measured 0.775, 2.254, 1.265 (was <= 1.2, 4.0, 2.0) */
}

static void test_cesiumman_every_third_frame(void **state)
{
    (void)state;
    check_cesiumman(3, 1.25, 3.3, 2.0); /* measured 0.834, 2.186, 1.361 (was <= 1.2, 4.0, 2.0) */
}

/* Without the manual labels, the nearest-bone segmentation of the rig. */
static void test_cesiumman_every_third_frame_from_the_rig_alone(void **state)
{
    (void)state;
    fixture f;
    MF_TEST_SKIP_UNLESS(load_cesiumman(3, 128, &f));
    mf_motion *motion = NULL;
    mf_error err;
    assert_int_equal(fixture_track(&f, NULL, 1, &motion, &err), MF_OK);
    mf_joint_error *errors = calloc(f.count, sizeof *errors);
    assert_non_null(errors);
    fixture_score score;
    assert_int_equal(fixture_score_motion(&f, motion, errors, &score, &err), MF_OK);
    print_score("CesiumMan every 3, nearest bone", &score);
    assert_true(score.summary.mean <= 1.3);         /* measured 0.870 (was 1.2) */
    assert_true(score.summary.max <= 4.0);          /* measured 2.964; 1.5x would be looser than before */
    assert_true(score.summary.end_mean_all <= 1.8); /* measured 1.178 (was 2.0) */
    free(errors);
    mf_motion_free(motion);
    fixture_free(&f);
}

/* The default tracker, and the same with the lost-limb recovery off. */
static void score_with_and_without_recovery(const fixture *f, const char *what, fixture_score *recovered,
                                            fixture_score *plain)
{
    mf_track_options options;
    mf_track_options_default(&options);
    track_and_score(f, &options, recovered, NULL);
    options.recover_threshold = -1;
    track_and_score(f, &options, plain, NULL);
    char line[96];
    snprintf(line, sizeof line, "%s, recovery", what);
    print_score(line, recovered);
    snprintf(line, sizeof line, "%s, no recovery", what);
    print_score(line, plain);
}

/* Issue 9: with large steps the local search settles a limb inside another
 * part; the wide search of lost limbs brings it back. The synthetic dance
 * over 37 frames (the fidelity bench's clip), every 6th, turns forearms by up
 * to 130 degrees and upper arms by up to 90 between inputs. */
static void test_lost_limbs_are_recovered_at_large_steps(void **state)
{
    (void)state;
    fixture f;
    mf_error err;
    if (fixture_make_synth(MF_SYNTH_MOTION_DANCE, 37, 30.0, 6, 128, MF_DISTANCE_L1, &f, &err) != MF_OK)
        fail_msg("synthetic dance: %s", err.message);
    fixture_score recovered, plain;
    score_with_and_without_recovery(&f, "dance every 6th", &recovered, &plain);
    assert_true(plain.summary.max > 10.0); /* the case needs recovering */
    assert_true(recovered.summary.mean <= 1.2);        /* measured 0.801 */
    assert_true(recovered.summary.max <= 3.3);         /* measured 2.203 (was 3.5) */
    assert_true(recovered.summary.end_max_all <= 3.3); /* measured 2.203 (was 6.0) */
    fixture_free(&f);
}

/* Small steps lose nothing, so the recovery must leave them as they were. */
static void test_recovery_does_not_disturb_small_steps(void **state)
{
    (void)state;
    fixture f;
    fixture_synth(MF_SYNTH_MOTION_WALK, 3, 128, &f);
    fixture_score recovered, plain;
    score_with_and_without_recovery(&f, "walk every 3rd", &recovered, &plain);
    assert_true(recovered.summary.mean <= plain.summary.mean + 0.05);
    assert_true(recovered.summary.max <= plain.summary.max + 0.25);
    fixture_free(&f);
}

static void test_recovery_options_are_checked(void **state)
{
    (void)state;
    fixture f;
    fixture_synth(MF_SYNTH_MOTION_ARMS, 30, 48, &f);
    mf_reference_body *body = NULL;
    mf_error err;
    assert_int_equal(mf_reference_build_from_labels(f.volumes[0], f.mesh0, f.labels, f.label_count, &f.rest, &body,
                                                    &err),
                     MF_OK);
    mf_track_options options;
    mf_track_options_default(&options);
    options.recover_step_degrees = 15; /* not a multiple of the 2-degree step */
    mf_tracker *tracker = NULL;
    assert_int_equal(mf_tracker_create(body, &options, &tracker, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "not a multiple"));
    assert_null(tracker);
    options.recover_threshold = -1; /* recovery off: the torso re-search still turns on its lattice */
    assert_int_equal(mf_tracker_create(body, &options, &tracker, &err), MF_ERROR_INVALID);
    options.refit_ratio = -1; /* neither: the lattice is not used */
    assert_int_equal(mf_tracker_create(body, &options, &tracker, &err), MF_OK);
    mf_tracker_free(tracker);
    /* A zero struct is taken literally: a step of 0 degrees is refused, not read as the default. */
    mf_track_options zero;
    memset(&zero, 0, sizeof zero);
    tracker = NULL;
    assert_int_equal(mf_tracker_create(body, &zero, &tracker, &err), MF_ERROR_INVALID);
    assert_null(tracker);
    mf_reference_free(body);
    fixture_free(&f);
}

static void test_two_sided_is_not_worse_on_synthetic_walk(void **state)
{
    (void)state;
    fixture f;
    fixture_synth(MF_SYNTH_MOTION_WALK, 3, 128, &f);
    mf_track_options options;
    mf_track_options_default(&options);
    fixture_score two, one;
    track_and_score(&f, &options, &two, NULL);
    options.cost = MF_TRACK_COST_ONE_SIDED;
    track_and_score(&f, &options, &one, NULL);
    print_score("walk every 3rd, two-sided", &two);
    print_score("walk every 3rd, one-sided", &one);
    assert_true(two.summary.mean <= one.summary.mean);
    fixture_free(&f);
}

/* The paper's claim: the window descent needs far fewer evaluations than an
 * exhaustive search for the same accuracy. Few frames on a coarse grid keep
 * the exhaustive search affordable. */
static void test_gradient_matches_full_search_with_far_fewer_evaluations(void **state)
{
    (void)state;
    for (int motion = MF_SYNTH_MOTION_ARMS; motion <= MF_SYNTH_MOTION_WALK; motion++) {
        fixture f;
        fixture_synth((mf_synth_motion)motion, 3, 64, &f);
        size_t all = f.count;
        f.count = 3;
        mf_track_options options;
        mf_track_options_default(&options);
        fixture_score gradient, full;
        mf_motion *mg = NULL, *mfull = NULL;
        track_and_score(&f, &options, &gradient, &mg);
        options.search = MF_TRACK_SEARCH_FULL;
        track_and_score(&f, &options, &full, &mfull);
        char what[64];
        snprintf(what, sizeof what, "%s at 64, gradient", mf_synth_motion_name((mf_synth_motion)motion));
        print_score(what, &gradient);
        snprintf(what, sizeof what, "%s at 64, full", mf_synth_motion_name((mf_synth_motion)motion));
        print_score(what, &full);
        /* One 2-degree step moves a point 30 voxels out by about one voxel. */
        double one_step = 30 * 2 * MF_PI / 180;
        assert_true(fabs(gradient.summary.mean - full.summary.mean) <= one_step);
        assert_true(full.evaluations_per_frame >= 20 * gradient.evaluations_per_frame);
        mf_motion_free(mg);
        mf_motion_free(mfull);
        f.count = all;
        fixture_free(&f);
    }
}

/* ---------------------------------------------------------------------
 * Determinism, diagnostics, joint errors.
 * ------------------------------------------------------------------- */

static void test_results_do_not_depend_on_the_thread_count(void **state)
{
    (void)state;
    fixture f;
    fixture_synth(MF_SYNTH_MOTION_WALK, 3, 64, &f);
    f.count = 4 < f.count ? 4 : f.count;
    mf_motion *motions[2] = {NULL, NULL};
    for (int k = 0; k < 2; k++) {
        mf_track_options options;
        mf_track_options_default(&options);
        options.threads = k + 1;
        options.sample = MF_TRACK_SAMPLE_TRILINEAR; /* the floating-point sums */
        mf_error err;
        assert_int_equal(fixture_track(&f, &options, 0, &motions[k], &err), MF_OK);
    }
    for (size_t i = 0; i < f.count; i++) {
        const mf_motion_frame *a = &motions[0]->frames[i], *b = &motions[1]->frames[i];
        assert_memory_equal(&a->pose, &b->pose, sizeof a->pose);
        assert_memory_equal(a->cost, b->cost, sizeof a->cost);
        assert_memory_equal(a->inside_share, b->inside_share, sizeof a->inside_share);
        assert_int_equal(a->evaluations, b->evaluations);
    }
    mf_motion_free(motions[0]);
    mf_motion_free(motions[1]);
    /* restore the count so every volume is freed */
    f.count = (30 + 2) / 3;
    fixture_free(&f);
}

/* A second tracker on the same body, given the first one's state after frame
 * 2 (as `run --resume` does after tracking frame 0 again), tracks frames 3
 * and 4 exactly as the first one does: the state is everything it carries.
 * With the constant-velocity guess, so that the frame before counts too. */
static void test_tracker_state_continues_a_sequence_exactly(void **state)
{
    (void)state;
    fixture f;
    fixture_synth(MF_SYNTH_MOTION_WALK, 3, 48, &f);
    assert_true(f.count >= 5);
    mf_track_options options;
    mf_track_options_default(&options);
    options.predict = 1;
    options.threads = 1;
    mf_error err;
    mf_reference_body *body = NULL;
    mf_tracker *first = NULL, *second = NULL;
    assert_int_equal(mf_reference_build_from_labels(f.volumes[0], f.mesh0, f.labels, f.label_count, &f.rest, &body,
                                                    &err), MF_OK);
    assert_int_equal(mf_tracker_create(body, &options, &first, &err), MF_OK);
    assert_int_equal(mf_tracker_create(body, &options, &second, &err), MF_OK);
    mf_motion_frame frames[5], again;
    mf_tracker_state saved;
    for (size_t i = 0; i < 5; i++) {
        assert_int_equal(mf_tracker_track_frame(first, f.volumes[i], f.fields[i], &frames[i], &err), MF_OK);
        if (i == 2)
            mf_tracker_get_state(first, &saved);
    }
    assert_int_equal(saved.frames_done, 3);
    assert_int_equal(mf_tracker_track_frame(second, f.volumes[0], f.fields[0], &again, &err), MF_OK);
    assert_int_equal(mf_tracker_set_state(second, &saved, &err), MF_OK);
    for (size_t i = 3; i < 5; i++) {
        assert_int_equal(mf_tracker_track_frame(second, f.volumes[i], f.fields[i], &again, &err), MF_OK);
        assert_memory_equal(&again.pose, &frames[i].pose, sizeof again.pose);
        assert_memory_equal(again.cost, frames[i].cost, sizeof again.cost);
        assert_int_equal(again.evaluations, frames[i].evaluations);
    }
    /* Without the state, the second tracker's frame 3 starts from frame 0's pose: not the same. */
    mf_tracker_free(second);
    second = NULL;
    assert_int_equal(mf_tracker_create(body, &options, &second, &err), MF_OK);
    assert_int_equal(mf_tracker_track_frame(second, f.volumes[0], f.fields[0], &again, &err), MF_OK);
    assert_int_equal(mf_tracker_track_frame(second, f.volumes[3], f.fields[3], &again, &err), MF_OK);
    assert_true(memcmp(&again.pose, &frames[3].pose, sizeof again.pose) != 0);
    mf_tracker_free(second);
    /* A re-anchoring tracker refuses: its reference body is not in the state. */
    options.reanchor = 1;
    assert_int_equal(mf_tracker_create(body, &options, &second, &err), MF_OK);
    assert_int_equal(mf_tracker_set_state(second, &saved, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "re-anchoring"));
    mf_tracker_free(second);
    mf_tracker_free(first);
    mf_reference_free(body);
    fixture_free(&f);
}

/* A frame without its left arm: the paper's one-sided cost lets the arm
 * hide inside the torso, where it costs nothing; the inside share shows it. */
static void test_inside_share_reveals_a_limb_hidden_in_the_body(void **state)
{
    (void)state;
    fixture f;
    fixture_synth(MF_SYNTH_MOTION_WALK, 1, 64, &f);
    mf_error err;
    mf_reference_body *body = NULL;
    assert_int_equal(mf_reference_build_from_labels(f.volumes[0], f.mesh0, f.labels, f.label_count, &f.rest, &body,
                                                    &err),
                     MF_OK);
    /* Cut the arm's voxels out of frame 0's occupancy and rebuild the volume's field. */
    mf_volume *cut = f.volumes[1];
    const mf_grid *g = &cut->grid;
    memcpy(cut->occupancy, f.volumes[0]->occupancy, mf_grid_voxel_count(g));
    for (size_t i = body->segment_start[MF_SEGMENT_LEFT_UPPER_ARM]; i < body->segment_start[MF_SEGMENT_LEFT_FOREARM + 1];
         i++) {
        const float *p = body->points + 3 * i;
        cut->occupancy[(size_t)p[0] + (size_t)g->dims[0] * ((size_t)p[1] + (size_t)g->dims[1] * (size_t)p[2])] = 0;
    }
    size_t n = 0, m = 0, voxels = mf_grid_voxel_count(g);
    for (size_t v = 0; v < voxels; v++) {
        if (!cut->occupancy[v])
            continue;
        cut->occupied[n++] = (uint32_t)v;
        size_t x = v % (size_t)g->dims[0], y = (v / (size_t)g->dims[0]) % (size_t)g->dims[1];
        size_t z = v / ((size_t)g->dims[0] * (size_t)g->dims[1]), sy = (size_t)g->dims[0], sz = sy * (size_t)g->dims[1];
        int border = x == 0 || y == 0 || z == 0 || x + 1 == (size_t)g->dims[0] || y + 1 == (size_t)g->dims[1] ||
                     z + 1 == (size_t)g->dims[2];
        if (border || !cut->occupancy[v - 1] || !cut->occupancy[v + 1] || !cut->occupancy[v - sy] ||
            !cut->occupancy[v + sy] || !cut->occupancy[v - sz] || !cut->occupancy[v + sz])
            cut->surface[m++] = (uint32_t)v;
    }
    cut->occupied_count = n;
    cut->surface_count = m;
    mf_distance_field *field = NULL;
    assert_int_equal(mf_distance_build(cut, MF_DISTANCE_L1, &field, &err), MF_OK);
    mf_track_options options;
    mf_track_options_default(&options);
    options.cost = MF_TRACK_COST_ONE_SIDED;
    mf_tracker *tracker = NULL;
    assert_int_equal(mf_tracker_create(body, &options, &tracker, &err), MF_OK);
    mf_motion_frame frame;
    assert_int_equal(mf_tracker_track_frame(tracker, f.volumes[0], f.fields[0], &frame, &err), MF_OK);
    assert_int_equal(mf_tracker_track_frame(tracker, cut, field, &frame, &err), MF_OK);
    double hidden = frame.inside_share[MF_SEGMENT_LEFT_UPPER_ARM] > frame.inside_share[MF_SEGMENT_LEFT_FOREARM]
                        ? frame.inside_share[MF_SEGMENT_LEFT_UPPER_ARM]
                        : frame.inside_share[MF_SEGMENT_LEFT_FOREARM];
    print_message("left arm cut away: inside share upper arm %.2f, forearm %.2f (right arm %.2f)\n",
                  frame.inside_share[MF_SEGMENT_LEFT_UPPER_ARM], frame.inside_share[MF_SEGMENT_LEFT_FOREARM],
                  frame.inside_share[MF_SEGMENT_RIGHT_UPPER_ARM]);
    assert_true(hidden > 0.3);
    assert_true(frame.inside_share[MF_SEGMENT_RIGHT_UPPER_ARM] < 0.3);
    mf_tracker_free(tracker);
    mf_distance_free(field);
    mf_reference_free(body);
    fixture_free(&f);
}

/* Ten 3-voxel boxes 10 voxels apart, one per segment, each with its joint
 * at its centre: turning a segment about its joint keeps it on its own box.
 * missing: the segment whose box is left out, or -1. */
static mf_mesh *make_box_body(int missing, uint8_t **out_labels)
{
    uint32_t vertices = 0, triangles = 0;
    mf_mesh *boxes[MF_SEGMENT_COUNT] = {NULL};
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        const float lo[3] = {10.0f * (float)s - 1.5f, -1.5f, -1.5f}, hi[3] = {10.0f * (float)s + 1.5f, 1.5f, 1.5f};
        boxes[s] = mf_test_make_box(lo, hi);
        if (s != missing) {
            vertices += boxes[s]->vertex_count;
            triangles += boxes[s]->triangle_count;
        }
    }
    mf_mesh *mesh = NULL;
    mf_error err;
    assert_int_equal(mf_mesh_create(vertices, triangles, 0, &mesh, &err), MF_OK);
    uint8_t *labels = malloc(vertices);
    assert_non_null(labels);
    uint32_t v = 0, t = 0;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        const mf_mesh *b = boxes[s];
        if (s != missing) {
            memcpy(mesh->positions + 3 * (size_t)v, b->positions, 3 * sizeof(float) * b->vertex_count);
            for (uint32_t k = 0; k < 3 * b->triangle_count; k++)
                mesh->triangles[3 * (size_t)t + k] = b->triangles[k] + v;
            memset(labels + v, s, b->vertex_count);
            v += b->vertex_count;
            t += b->triangle_count;
        }
        mf_mesh_free(boxes[s]);
    }
    *out_labels = labels;
    return mesh;
}

static void test_segment_missing_from_a_frame_is_held_and_flagged(void **state)
{
    (void)state;
    const int lost = MF_SEGMENT_LEFT_FOREARM;
    uint8_t *labels = NULL, *unused = NULL;
    mf_mesh *whole = make_box_body(-1, &labels);
    mf_mesh *partial = make_box_body(lost, &unused);
    free(unused);
    mf_rig rig;
    memset(&rig, 0, sizeof rig);
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        mf_v3_set(rig.joints[s], 10.0 * s, 0.0, 0.0);
    float lo[3], hi[3];
    mf_mesh_compute_bounds(whole, lo, hi);
    mf_grid_options g;
    mf_grid_options_default(&g);
    g.voxel_size = 1.0;
    mf_grid grid;
    mf_error err;
    assert_int_equal(mf_grid_fit(lo, hi, &g, &grid, &err), MF_OK);
    mf_volume *volumes[2] = {NULL, NULL};
    mf_distance_field *fields[2] = {NULL, NULL};
    const mf_mesh *meshes[2] = {whole, partial};
    for (int i = 0; i < 2; i++) {
        assert_int_equal(mf_volume_build(meshes[i], &grid, NULL, &volumes[i], &err), MF_OK);
        assert_int_equal(mf_distance_build(volumes[i], MF_DISTANCE_L1, &fields[i], &err), MF_OK);
    }
    mf_reference_body *body = NULL;
    assert_int_equal(mf_reference_build_from_labels(volumes[0], whole, labels, whole->vertex_count, &rig, &body, &err),
                     MF_OK);
    mf_tracker *tracker = NULL;
    assert_int_equal(mf_tracker_create(body, NULL, &tracker, &err), MF_OK);
    /* Frames: whole, the forearm missing, whole again. */
    const int order[3] = {0, 1, 0};
    mf_motion_frame frames[3];
    for (int i = 0; i < 3; i++)
        assert_int_equal(mf_tracker_track_frame(tracker, volumes[order[i]], fields[order[i]], &frames[i], &err), MF_OK);
    for (int i = 0; i < 3; i++) {
        for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
            if (i == 1 && s == lost)
                assert_true(isnan(frames[i].cost[s]));
            else
                assert_true(isfinite(frames[i].cost[s]));
        }
    }
    /* Held at frame 0's motion: the identity, exactly. */
    assert_true(frames[1].pose.rotations[lost][0] == 1.0);
    for (int a = 0; a < 3; a++)
        assert_true(frames[1].posed.joints[lost][a] == frames[0].posed.joints[lost][a]);
    mf_tracker_free(tracker);
    mf_reference_free(body);
    for (int i = 0; i < 2; i++) {
        mf_distance_free(fields[i]);
        mf_volume_free(volumes[i]);
    }
    mf_mesh_free(whole);
    mf_mesh_free(partial);
    free(labels);
}

static void test_joint_errors_and_their_summary(void **state)
{
    (void)state;
    mf_motion *truth = NULL, *tracked = NULL;
    mf_error err;
    assert_int_equal(mf_motion_create(7, &truth, &err), MF_OK);
    assert_int_equal(mf_motion_create(3, &tracked, &err), MF_OK);
    for (size_t i = 0; i < 7; i++) {
        memset(&truth->frames[i].posed, 0, sizeof truth->frames[i].posed);
        for (int e = 0; e < MF_END_COUNT; e++)
            truth->frames[i].posed.has_end[e] = 1;
        truth->frames[i].posed.joints[MF_JOINT_NECK][1] = (double)i; /* neck rises one unit a frame */
    }
    for (size_t i = 0; i < 3; i++) {
        mf_motion_frame *fr = &tracked->frames[i];
        memset(&fr->posed, 0, sizeof fr->posed);
        fr->index = (int32_t)i;
        fr->posed.joints[MF_JOINT_NECK][1] = 3.0 * (double)i + 0.5;           /* truth step 3: off by 0.5 */
        fr->posed.joints[MF_JOINT_LEFT_KNEE][0] = (double)i;                    /* off by i */
        fr->posed.has_end[MF_END_LEFT_HAND] = 1;
        fr->posed.ends[MF_END_LEFT_HAND][2] = 2.0;                               /* off by 2 */
    }
    mf_joint_error errors[3];
    assert_int_equal(mf_motion_compare_joints(tracked, truth, 3, errors, &err), MF_OK);
    for (size_t i = 0; i < 3; i++) {
        assert_true(fabs(errors[i].joints[MF_JOINT_NECK] - 0.5) < 1e-12);
        assert_true(fabs(errors[i].joints[MF_JOINT_LEFT_KNEE] - (double)i) < 1e-12);
        assert_true(errors[i].joints[MF_JOINT_TORSO_CENTER] == 0);
        assert_true(fabs(errors[i].ends[MF_END_LEFT_HAND] - 2.0) < 1e-12);
        assert_true(isnan(errors[i].ends[MF_END_RIGHT_HAND])); /* the tracked rig has no such end */
    }
    mf_joint_error_summary s;
    mf_joint_error_summarize(errors, 3, 1, &s);
    assert_int_equal(s.frame_count, 2);
    assert_true(fabs(s.joint_mean[MF_JOINT_LEFT_KNEE] - 1.5) < 1e-12);
    assert_true(fabs(s.joint_max[MF_JOINT_LEFT_KNEE] - 2.0) < 1e-12);
    assert_true(fabs(s.mean - (0.5 + 1.5) / MF_JOINT_COUNT) < 1e-12);
    assert_true(fabs(s.max - 2.0) < 1e-12);
    assert_int_equal(s.max_joint, MF_JOINT_LEFT_KNEE);
    /* Frame 0 alone: the neck (0.5) is worst, the knee is exact there. */
    mf_joint_error_summarize(errors, 1, 0, &s);
    assert_int_equal(s.max_joint, MF_JOINT_NECK);
    mf_joint_error_summarize(errors, 3, 1, &s);
    assert_true(fabs(s.end_mean_all - 2.0) < 1e-12);
    assert_true(isnan(s.end_mean[MF_END_HEAD_TOP]));
    /* Step 4 would need truth frame 8 of 7. */
    assert_int_equal(mf_motion_compare_joints(tracked, truth, 4, errors, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "8"));
    mf_motion_free(truth);
    mf_motion_free(tracked);
}

/* ---------------------------------------------------------------------
 * The command.
 * ------------------------------------------------------------------- */

/* The track command is tested in tests/cli/track.sh. */

/* The defaults are a contract (the README's option table and `run --help`
 * print them), and the paper's preset changes exactly the paper's fields
 * (section 3: the one-sided cost over every reference voxel, one sweep, no
 * recovery) and keeps the rest, so that later options still apply. */
static void test_defaults_and_the_paper_preset(void **state)
{
    (void)state;
    mf_track_options d;
    mf_track_options_default(&d);
    assert_int_equal(d.cost, MF_TRACK_COST_TWO_SIDED);
    assert_int_equal(d.sample, MF_TRACK_SAMPLE_NEAREST);
    assert_int_equal(d.search, MF_TRACK_SEARCH_GRADIENT);
    assert_int_equal(d.voxels, MF_TRACK_VOXELS_SURFACE);
    assert_true(d.step_degrees == 2.0 && d.range_degrees == 30.0);
    assert_true(d.reverse_weight == 2.0 && d.cap == 8.0);
    assert_int_equal(d.passes, 3);
    assert_int_equal(d.max_iterations, 50);
    assert_true(d.recover_threshold == 2.0 && d.recover_range_degrees == 90.0 && d.recover_step_degrees == 16.0);
    assert_true(d.refit_ratio == 2.5 && d.poor_fit_ratio == 3.0);
    assert_int_equal(d.predict, 0);
    assert_int_equal(d.reanchor, 0);
    assert_int_equal(d.threads, 0);
    mf_track_options paper = d;
    paper.step_degrees = 3.0; /* set before the preset: kept */
    mf_track_options_paper(&paper);
    assert_int_equal(paper.cost, MF_TRACK_COST_ONE_SIDED);
    assert_int_equal(paper.voxels, MF_TRACK_VOXELS_ALL);
    assert_int_equal(paper.passes, 1);
    assert_true(paper.recover_threshold < 0);
    assert_true(paper.refit_ratio < 0);
    assert_true(paper.step_degrees == 3.0);
    mf_track_options rest = paper;
    rest.cost = d.cost;
    rest.voxels = d.voxels;
    rest.passes = d.passes;
    rest.recover_threshold = d.recover_threshold;
    rest.refit_ratio = d.refit_ratio;
    rest.step_degrees = d.step_degrees;
    assert_memory_equal(&rest, &d, sizeof d);
}

int main(void)
{
    /* One thread: CI machines are small and shared; the thread-count test
     * asks for two explicitly. */
    omp_set_num_threads(1);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frame_tracked_against_itself_stays_put),
        cmocka_unit_test(test_reanchoring_a_still_body_stays_put),
        cmocka_unit_test(test_whole_voxel_shift_is_found_exactly),
        cmocka_unit_test(test_shifted_window_gives_the_same_pose),
        cmocka_unit_test(test_synthetic_arms_every_frame),
        cmocka_unit_test(test_synthetic_arms_every_third_frame),
        cmocka_unit_test(test_synthetic_walk_every_frame),
        cmocka_unit_test(test_synthetic_walk_every_third_frame),
        cmocka_unit_test(test_cesiumman_every_frame),
        cmocka_unit_test(test_cesiumman_every_third_frame),
        cmocka_unit_test(test_cesiumman_every_third_frame_from_the_rig_alone),
        cmocka_unit_test(test_lost_limbs_are_recovered_at_large_steps),
        cmocka_unit_test(test_recovery_does_not_disturb_small_steps),
        cmocka_unit_test(test_recovery_options_are_checked),
        cmocka_unit_test(test_two_sided_is_not_worse_on_synthetic_walk),
        cmocka_unit_test(test_gradient_matches_full_search_with_far_fewer_evaluations),
        cmocka_unit_test(test_results_do_not_depend_on_the_thread_count),
        cmocka_unit_test(test_tracker_state_continues_a_sequence_exactly),
        cmocka_unit_test(test_inside_share_reveals_a_limb_hidden_in_the_body),
        cmocka_unit_test(test_segment_missing_from_a_frame_is_held_and_flagged),
        cmocka_unit_test(test_joint_errors_and_their_summary),
        cmocka_unit_test(test_defaults_and_the_paper_preset),
    };
    return MF_TEST_RUN(tests);
}
