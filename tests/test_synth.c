/* Tests for the synthetic sequence generator (synth.c). Most checks run at a
 * coarse grid to stay fast; one runs at the default resolution. */
#include "test_support.h"

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/mathx.h"
#include "tools/synth_internal.h"

static mf_synth *make_synth(mf_synth_motion motion, int frames, int resolution, uint64_t seed)
{
    mf_synth_options o;
    mf_synth_options_default(&o);
    o.motion = motion;
    o.frames = frames;
    if (resolution) /* 0: keep the default */
        o.resolution = resolution;
    o.seed = seed;
    mf_synth *synth = NULL;
    mf_error err;
    if (mf_synth_create(&o, &synth, &err) != MF_OK)
        fail_msg("mf_synth_create: %s", err.message);
    return synth;
}

static mf_mesh *make_frame(const mf_synth *synth, int frame, uint8_t **labels)
{
    mf_mesh *mesh = NULL;
    mf_error err;
    if (mf_synth_frame(synth, frame, &mesh, labels, &err) != MF_OK)
        fail_msg("mf_synth_frame %d: %s", frame, err.message);
    return mesh;
}

static double signed_volume(const mf_mesh *mesh)
{
    double volume = 0;
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        const float *a = mesh->positions + 3 * mesh->triangles[3 * t];
        const float *b = mesh->positions + 3 * mesh->triangles[3 * t + 1];
        const float *c = mesh->positions + 3 * mesh->triangles[3 * t + 2];
        volume += ((double)a[0] * ((double)b[1] * c[2] - (double)b[2] * c[1]) -
                   (double)a[1] * ((double)b[0] * c[2] - (double)b[2] * c[0]) +
                   (double)a[2] * ((double)b[0] * c[1] - (double)b[1] * c[0])) / 6.0;
    }
    return volume;
}

static void assert_closed_oriented(const mf_mesh *mesh, const char *what, int frame)
{
    mf_mesh_stats stats;
    mf_error err;
    assert_int_equal(mf_mesh_compute_stats(mesh, &stats, &err), MF_OK);
    if (!stats.is_closed || stats.boundary_edge_count || stats.nonmanifold_edge_count ||
        stats.misoriented_edge_count || stats.degenerate_triangle_count || stats.component_count != 1)
        fail_msg("%s frame %d: closed %d, boundary %llu, non-manifold %llu, misoriented %llu, degenerate %llu, "
                 "components %u", what, frame, stats.is_closed, (unsigned long long)stats.boundary_edge_count,
                 (unsigned long long)stats.nonmanifold_edge_count, (unsigned long long)stats.misoriented_edge_count,
                 (unsigned long long)stats.degenerate_triangle_count, stats.component_count);
    /* Counter-clockwise seen from outside: the divergence theorem gives the body's positive volume
     * (a 1.7 m body holds some 0.04 to 0.08 m^3). */
    double volume = signed_volume(mesh);
    if (!(volume > 0.03 && volume < 0.1))
        fail_msg("%s frame %d: signed volume %.4f m^3", what, frame, volume);
}

static void test_every_motion_gives_closed_oriented_frames(void **state)
{
    (void)state;
    for (int m = 0; m < MF_SYNTH_MOTION_COUNT; m++) {
        mf_synth *synth = make_synth((mf_synth_motion)m, 12, 64, 7);
        for (int f = 0; f < 12; f += 2) {
            mf_mesh *mesh = make_frame(synth, f, NULL);
            assert_closed_oriented(mesh, mf_synth_motion_name((mf_synth_motion)m), f);
            mf_mesh_free(mesh);
        }
        mf_synth_free(synth);
    }
}

static void test_default_resolution_frame_size(void **state)
{
    (void)state;
    for (int m = 0; m < MF_SYNTH_MOTION_COUNT; m++) {
        mf_synth *synth = make_synth((mf_synth_motion)m, 10, 0, 0);
        mf_mesh *mesh = make_frame(synth, 5, NULL);
        assert_closed_oriented(mesh, mf_synth_motion_name((mf_synth_motion)m), 5);
        /* The issue asks for some 20-40k vertices a frame at the default resolution. */
        if (mesh->vertex_count < 18000 || mesh->vertex_count > 40000)
            fail_msg("%u vertices", mesh->vertex_count);
        mf_mesh_free(mesh);
        mf_synth_free(synth);
    }
}

static double squared_difference(double a, double b)
{
    return (a - b) * (a - b);
}

/* Nearest vertex by brute force (the meshes here are small). */
static uint32_t nearest_vertex(const mf_mesh *mesh, const double p[3], double *out_distance)
{
    uint32_t best = 0;
    double best_d2 = HUGE_VAL;
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        const float *q = mesh->positions + 3 * v;
        double d2 = squared_difference(p[0], q[0]) + squared_difference(p[1], q[1]) + squared_difference(p[2], q[2]);
        if (d2 < best_d2) {
            best_d2 = d2;
            best = v;
        }
    }
    *out_distance = sqrt(best_d2);
    return best;
}

static void test_frames_have_their_own_vertices(void **state)
{
    (void)state;
    /* In the arms motion the legs hardly move; their samples must still differ frame to frame. */
    mf_synth *synth = make_synth(MF_SYNTH_MOTION_ARMS, 40, 64, 3);
    mf_synth_options o;
    mf_synth_get_options(synth, &o);
    const double cell = o.height / o.resolution;
    mf_mesh *previous = make_frame(synth, 0, NULL);
    int all_far = 0, all_checked = 0;
    for (int f = 1; f < 5; f++) {
        mf_mesh *mesh = make_frame(synth, f, NULL);
        assert_int_not_equal(mesh->vertex_count, previous->vertex_count);
        int far = 0, checked = 0;
        for (uint32_t v = 0; v < mesh->vertex_count; v += 7) {
            const float *p = mesh->positions + 3 * v;
            if (p[1] > 0.4) /* below the knees only */
                continue;
            double q[3] = {p[0], p[1], p[2]}, d;
            nearest_vertex(previous, q, &d);
            far += d > 0.05 * cell;
            checked++;
        }
        assert_true(checked > 20);
        assert_true(far > checked / 2); /* two offsets may happen to be close on one axis */
        all_far += far;
        all_checked += checked;
        mf_mesh_free(previous);
        previous = mesh;
    }
    assert_true(all_far > all_checked * 4 / 5);
    mf_mesh_free(previous);
    mf_synth_free(synth);
}

static void test_labels_cover_every_vertex_and_segment(void **state)
{
    (void)state;
    for (int m = 0; m < MF_SYNTH_MOTION_COUNT; m++) {
        mf_synth *synth = make_synth((mf_synth_motion)m, 8, 96, 1);
        for (int f = 0; f < 8; f += 7) {
            uint8_t *labels = NULL;
            mf_mesh *mesh = make_frame(synth, f, &labels);
            size_t counts[MF_SEGMENT_COUNT] = {0};
            for (uint32_t v = 0; v < mesh->vertex_count; v++) {
                assert_true(labels[v] < MF_SEGMENT_COUNT);
                counts[labels[v]]++;
            }
            for (int s = 0; s < MF_SEGMENT_COUNT; s++)
                if (counts[s] < 100)
                    fail_msg("%s frame %d: segment %s has %zu vertices", mf_synth_motion_name((mf_synth_motion)m),
                             f, mf_segment_name(s), counts[s]);
            /* A vertex is labelled with the segment that dominates the field there. */
            for (uint32_t v = 0; v < mesh->vertex_count; v += 101) {
                const float *p = mesh->positions + 3 * v;
                const double q[3] = {p[0], p[1], p[2]};
                int segment = -1;
                mf_synth_field(synth, f, q, &segment);
                assert_int_equal(segment, labels[v]);
            }
            free(labels);
            mf_mesh_free(mesh);
        }
        mf_synth_free(synth);
    }
}

/* Points of the rigid segment transform: moved = R p + t, so p = R^T (moved - t). */
static void undo_segment_motion(const mf_rig *rest, const mf_pose *pose, int segment, const double moved[3],
                                double out_rest[3])
{
    double r[9], t[3], d[3];
    mf_pose_segment_transform(rest, pose, segment, r, t);
    mf_v3_sub(d, moved, t);
    for (int a = 0; a < 3; a++)
        out_rest[a] = r[a] * d[0] + r[3 + a] * d[1] + r[6 + a] * d[2];
}

static void test_written_ground_truth_matches_the_meshes(void **state)
{
    (void)state;
    const int frames = 6;
    mf_synth *synth = make_synth(MF_SYNTH_MOTION_DANCE, frames, 64, 11);
    const char *dir = mf_test_make_tmpdir("synth-truth");
    char path[1024];
    mf_error err;
    assert_int_equal(mf_synth_write(synth, dir, NULL, NULL, &err), MF_OK);
    mf_rig rest;
    snprintf(path, sizeof path, "%s/rig.json", dir);
    assert_int_equal(mf_rig_read(path, &rest, &err), MF_OK);
    for (int e = 0; e < MF_END_COUNT; e++)
        assert_int_equal(rest.has_end[e], 1);
    mf_motion *truth = NULL;
    snprintf(path, sizeof path, "%s/joints.json", dir);
    assert_int_equal(mf_motion_read(path, &truth, &err), MF_OK);
    assert_int_equal(truth->frame_count, frames);
    assert_true(truth->fps == 30);
    uint8_t *labels = NULL;
    size_t label_count = 0;
    snprintf(path, sizeof path, "%s/labels.txt", dir);
    assert_int_equal(mf_labels_read(path, &labels, &label_count, &err), MF_OK);

    mf_synth_options o;
    mf_synth_get_options(synth, &o);
    const double cell = o.height / o.resolution;
    mf_mesh *first = NULL;
    snprintf(path, sizeof path, "%s/frame_0000.ply", dir);
    assert_int_equal(mf_mesh_read(path, &first, NULL, &err), MF_OK);
    assert_int_equal(label_count, first->vertex_count);

    for (int f = 0; f < frames; f++) {
        const mf_motion_frame *record = &truth->frames[f];
        assert_true(fabs(record->time - f / 30.0) < 1e-6);
        for (int s = 0; s < MF_SEGMENT_COUNT; s++)
            assert_true(record->pose.rotations[s][0] >= 0);
        if (f == 0)
            for (int s = 0; s < MF_SEGMENT_COUNT; s++)
                assert_true(fabs(record->pose.rotations[s][0] - 1) < 1e-9);
        /* Joints and ends recomputed by forward kinematics from the written rig and rotations. */
        mf_rig fk;
        mf_pose_apply_rig(&rest, &record->pose, &fk);
        for (int j = 0; j < MF_JOINT_COUNT; j++)
            assert_true(mf_v3_distance(fk.joints[j], record->posed.joints[j]) < 1e-5);
        for (int e = 0; e < MF_END_COUNT; e++)
            assert_true(mf_v3_distance(fk.ends[e], record->posed.ends[e]) < 1e-5);
        /* Every rig point lies inside the body in every frame. */
        for (int j = 0; j < MF_JOINT_COUNT; j++)
            if (!(mf_synth_field(synth, f, record->posed.joints[j], NULL) < 0))
                fail_msg("frame %d: joint %s outside the body", f, mf_joint_name(j));
        for (int e = 0; e < MF_END_COUNT; e++)
            if (!(mf_synth_field(synth, f, record->posed.ends[e], NULL) < 0))
                fail_msg("frame %d: end %s outside the body", f, mf_end_name(e));
        /* The frame's surface, moved back by the true motion of each vertex's
         * segment, lies on frame 0's surface (except where moving segments blend). */
        snprintf(path, sizeof path, "%s/frame_%04d.ply", dir, f);
        mf_mesh *mesh = NULL;
        assert_int_equal(mf_mesh_read(path, &mesh, NULL, &err), MF_OK);
        int on_surface = 0, checked = 0;
        for (uint32_t v = 0; v < mesh->vertex_count; v += 7) {
            const float *p = mesh->positions + 3 * v;
            const double q[3] = {p[0], p[1], p[2]};
            int segment;
            mf_synth_field(synth, f, q, &segment);
            double back[3];
            undo_segment_motion(&rest, &record->pose, segment, q, back);
            on_surface += fabs(mf_synth_field(synth, 0, back, NULL)) < 0.1 * cell;
            checked++;
        }
        if (on_surface < checked * 9 / 10)
            fail_msg("frame %d: only %d of %d vertices return to frame 0's surface", f, on_surface, checked);
        mf_mesh_free(mesh);
    }
    free(labels);
    mf_mesh_free(first);
    mf_motion_free(truth);
    mf_synth_free(synth);
}

static int same_color(const uint8_t *a, const uint8_t *b)
{
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

static void test_colours_move_with_the_body(void **state)
{
    (void)state;
    mf_synth *synth = make_synth(MF_SYNTH_MOTION_DANCE, 12, 96, 5);
    mf_rig rest;
    mf_synth_rest_rig(synth, &rest);
    mf_mesh *first = make_frame(synth, 0, NULL);
    const int frame = 4;
    mf_pose pose;
    mf_synth_pose(synth, frame, &pose);
    uint8_t *labels = NULL;
    mf_mesh *mesh = make_frame(synth, frame, &labels);
    int moved = 0, kept_undone = 0, kept_in_place = 0;
    for (uint32_t v = 0; v < mesh->vertex_count; v += 5) {
        const float *p = mesh->positions + 3 * v;
        const double q[3] = {p[0], p[1], p[2]};
        double back[3], d_undone, d_in_place;
        undo_segment_motion(&rest, &pose, labels[v], q, back);
        if (mf_v3_distance(back, q) < 0.08) /* only points that really moved */
            continue;
        uint32_t undone = nearest_vertex(first, back, &d_undone);
        uint32_t in_place = nearest_vertex(first, q, &d_in_place);
        moved++;
        kept_undone += same_color(mesh->colors + 3 * v, first->colors + 3 * undone);
        kept_in_place += same_color(mesh->colors + 3 * v, first->colors + 3 * in_place);
    }
    print_message("colour kept: %d of %d moved points after undoing the motion, %d without\n", kept_undone, moved,
                  kept_in_place);
    assert_true(moved > 300);
    assert_true(kept_undone >= moved * 85 / 100);
    assert_true(kept_in_place < moved / 2); /* the check above is not vacuous */
    free(labels);
    mf_mesh_free(mesh);
    mf_mesh_free(first);
    mf_synth_free(synth);
}

static void assert_same_mesh(const mf_mesh *a, const mf_mesh *b)
{
    assert_int_equal(a->vertex_count, b->vertex_count);
    assert_int_equal(a->triangle_count, b->triangle_count);
    assert_memory_equal(a->positions, b->positions, 3 * sizeof(float) * a->vertex_count);
    assert_memory_equal(a->colors, b->colors, 3 * (size_t)a->vertex_count);
    assert_memory_equal(a->triangles, b->triangles, 3 * sizeof(uint32_t) * a->triangle_count);
}

static void test_same_options_give_identical_files(void **state)
{
    (void)state;
    mf_synth *a = make_synth(MF_SYNTH_MOTION_WALK, 5, 48, 42), *b = make_synth(MF_SYNTH_MOTION_WALK, 5, 48, 42);
    mf_synth *other_seed = make_synth(MF_SYNTH_MOTION_WALK, 5, 48, 43);
    mf_mesh *ma = make_frame(a, 3, NULL), *mb = make_frame(b, 3, NULL), *mc = make_frame(other_seed, 3, NULL);
    assert_same_mesh(ma, mb);
    assert_true(mc->vertex_count != ma->vertex_count ||
                memcmp(mc->positions, ma->positions, 3 * sizeof(float) * ma->vertex_count) != 0);
    mf_mesh_free(ma);
    mf_mesh_free(mb);
    mf_mesh_free(mc);
    /* Whole folders, written with one thread and with two. */
    char dir_one[1024], dir_two[1024];
    snprintf(dir_one, sizeof dir_one, "%s", mf_test_make_tmpdir("synth-one"));
    snprintf(dir_two, sizeof dir_two, "%s", mf_test_make_tmpdir("synth-two"));
    mf_error err;
    int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    assert_int_equal(mf_synth_write(a, dir_one, NULL, NULL, &err), MF_OK);
    omp_set_num_threads(2);
    assert_int_equal(mf_synth_write(b, dir_two, NULL, NULL, &err), MF_OK);
    omp_set_num_threads(threads);
    assert_true(mf_test_same_tree(dir_one, dir_two));
    const char *expected[] = {"frame_0004.ply", "rig.json", "labels.txt", "joints.json"};
    for (int i = 0; i < 4; i++)
        if (!mf_test_is_file(mf_test_join(dir_one, expected[i])))
            fail_msg("%s/%s is missing", dir_one, expected[i]);
    /* No temporary file is left behind. */
    assert_int_equal(mf_test_count_entries(dir_one), 8);
    mf_synth_free(a);
    mf_synth_free(b);
    mf_synth_free(other_seed);
}

/* Largest angle of a segment's rotation over the clip, degrees. */
static double largest_rotation(const mf_synth *synth, int segment)
{
    mf_synth_options o;
    mf_synth_get_options(synth, &o);
    double largest = 0;
    for (int f = 0; f < o.frames; f++) {
        mf_pose pose;
        mf_synth_pose(synth, f, &pose);
        largest = fmax(largest, mf_quat_angle(pose.rotations[segment]) * 180 / MF_PI);
    }
    return largest;
}

/* A posed point in the torso's own frame-0 coordinates (x: the subject's left). */
static void in_torso_frame(const mf_synth *synth, const mf_pose *pose, const double point[3], double out[3])
{
    mf_rig rest;
    mf_synth_rest_rig(synth, &rest);
    undo_segment_motion(&rest, pose, MF_SEGMENT_TORSO, point, out);
    mf_v3_sub(out, out, rest.joints[MF_JOINT_TORSO_CENTER]);
}

static void test_motions_do_what_they_say(void **state)
{
    (void)state;
    mf_synth *arms = make_synth(MF_SYNTH_MOTION_ARMS, 30, 64, 0);
    assert_true(fabs(largest_rotation(arms, MF_SEGMENT_LEFT_UPPER_ARM) - 120) < 1);
    assert_true(fabs(largest_rotation(arms, MF_SEGMENT_RIGHT_UPPER_ARM) - 120) < 1);
    assert_true(largest_rotation(arms, MF_SEGMENT_LEFT_THIGH) < 1e-6);
    /* Up and back: the last frame is near the first. */
    mf_pose last;
    mf_synth_pose(arms, 29, &last);
    assert_true(mf_quat_angle(last.rotations[MF_SEGMENT_LEFT_UPPER_ARM]) * 180 / MF_PI < 5);

    mf_synth *walk = make_synth(MF_SYNTH_MOTION_WALK, 30, 64, 0);
    double thigh = largest_rotation(walk, MF_SEGMENT_LEFT_THIGH);
    assert_true(thigh > 28 && thigh < 36);
    mf_synth_pose(walk, 29, &last);
    assert_true(last.translation[2] > 0.8); /* travels forward (+z) */

    mf_synth *turn = make_synth(MF_SYNTH_MOTION_TURN, 30, 64, 0);
    mf_synth_pose(turn, 29, &last);
    assert_true(fabs(mf_quat_angle(last.rotations[MF_SEGMENT_TORSO]) * 180 / MF_PI - 90) < 0.5);

    mf_synth *dance = make_synth(MF_SYNTH_MOTION_DANCE, 40, 64, 0);
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        assert_true(largest_rotation(dance, s) > 15);
    /* Elbows and knees cross the body's midline in front of it. */
    double left_elbow = HUGE_VAL, right_elbow = -HUGE_VAL, left_knee = HUGE_VAL, right_knee = -HUGE_VAL;
    mf_rig rest, posed;
    mf_synth_rest_rig(dance, &rest);
    for (int f = 0; f < 40; f++) {
        mf_pose pose;
        mf_synth_pose(dance, f, &pose);
        mf_pose_apply_rig(&rest, &pose, &posed);
        double p[3];
        in_torso_frame(dance, &pose, posed.joints[MF_JOINT_LEFT_ELBOW], p);
        if (p[2] > 0.1)
            left_elbow = fmin(left_elbow, p[0]);
        in_torso_frame(dance, &pose, posed.joints[MF_JOINT_RIGHT_ELBOW], p);
        if (p[2] > 0.1)
            right_elbow = fmax(right_elbow, p[0]);
        in_torso_frame(dance, &pose, posed.joints[MF_JOINT_LEFT_KNEE], p);
        if (p[2] > 0.1)
            left_knee = fmin(left_knee, p[0]);
        in_torso_frame(dance, &pose, posed.joints[MF_JOINT_RIGHT_KNEE], p);
        if (p[2] > 0.1)
            right_knee = fmax(right_knee, p[0]);
    }
    assert_true(left_elbow < 0 && right_elbow > 0 && left_knee < 0 && right_knee > 0);
    mf_synth_free(arms);
    mf_synth_free(walk);
    mf_synth_free(turn);
    mf_synth_free(dance);
}

static void test_options_defaults_and_errors(void **state)
{
    (void)state;
    mf_synth *synth = NULL;
    mf_error err;
    assert_int_equal(mf_synth_create(NULL, &synth, &err), MF_OK);
    mf_synth_options o;
    mf_synth_get_options(synth, &o);
    assert_int_equal(o.motion, MF_SYNTH_MOTION_ARMS);
    assert_int_equal(o.frames, 60);
    assert_true(o.fps == 30 && o.height == 1.7 && o.amplitude == 1);
    assert_int_equal(o.resolution, 160);
    assert_int_equal(o.build, MF_SYNTH_BUILD_AVERAGE);
    mf_rig rig;
    mf_synth_rest_rig(synth, &rig);
    /* Standing: head top near 1.7 m - 1 cm, feet (ankles) near the floor. */
    assert_true(fabs(rig.ends[MF_END_HEAD_TOP][1] - 1.69) < 0.01);
    assert_true(rig.ends[MF_END_LEFT_FOOT][1] < 0.1 && rig.ends[MF_END_LEFT_FOOT][0] > 0);
    mf_synth_free(synth);

    const struct { int frames; double fps, height, amplitude; int resolution; } bad[] = {
        {-1, 0, 0, 0, 0}, {0, -5, 0, 0, 0}, {0, 0, -1, 0, 0}, {0, 0, 0, 3, 0}, {0, 0, 0, 0, 4}, {0, 0, 0, 0, 5000},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        mf_synth_options_default(&o); /* then the one bad value (0 in the table: keep) */
        o.frames = bad[i].frames ? bad[i].frames : o.frames;
        o.fps = bad[i].fps ? bad[i].fps : o.fps;
        o.height = bad[i].height ? bad[i].height : o.height;
        o.amplitude = bad[i].amplitude ? bad[i].amplitude : o.amplitude;
        o.resolution = bad[i].resolution ? bad[i].resolution : o.resolution;
        synth = (mf_synth *)1;
        assert_int_equal(mf_synth_create(&o, &synth, &err), MF_ERROR_INVALID);
        assert_null(synth);
        assert_non_null(strstr(err.message, "synth"));
    }
    mf_synth_options_default(&o);
    o.motion = MF_SYNTH_MOTION_COUNT;
    assert_int_equal(mf_synth_create(&o, &synth, &err), MF_ERROR_INVALID);
    /* 0 means 0: a zero-initialised struct (0 frames) is rejected; an amplitude of 0 is a still body. */
    memset(&o, 0, sizeof o);
    assert_int_equal(mf_synth_create(&o, &synth, &err), MF_ERROR_INVALID);
    mf_synth_options_default(&o);
    o.amplitude = 0;
    o.frames = 2;
    assert_int_equal(mf_synth_create(&o, &synth, &err), MF_OK);
    mf_pose still;
    mf_synth_pose(synth, 1, &still);
    assert_true(fabs(still.rotations[MF_SEGMENT_LEFT_UPPER_ARM][0] - 1) < 1e-12);
    assert_true(fabs(still.translation[0]) < 1e-12);
    mf_synth_free(synth);
    for (int m = 0; m < MF_SYNTH_MOTION_COUNT; m++)
        assert_int_equal(mf_synth_motion_from_name(mf_synth_motion_name((mf_synth_motion)m)), m);
    for (int b = 0; b < MF_SYNTH_BUILD_COUNT; b++)
        assert_int_equal(mf_synth_build_from_name(mf_synth_build_name((mf_synth_build)b)), b);
    assert_int_equal(mf_synth_motion_from_name("jump"), -1);
    assert_int_equal(mf_synth_build_from_name("fat"), -1);
    mf_synth_free(NULL);
}

static void test_builds_and_heights_scale_the_body(void **state)
{
    (void)state;
    double volumes[MF_SYNTH_BUILD_COUNT];
    for (int b = 0; b < MF_SYNTH_BUILD_COUNT; b++) {
        mf_synth_options o;
        mf_synth_options_default(&o);
        o.build = (mf_synth_build)b;
        o.frames = 1;
        o.resolution = 64;
        mf_synth *synth = NULL;
        assert_int_equal(mf_synth_create(&o, &synth, NULL), MF_OK);
        mf_mesh *mesh = make_frame(synth, 0, NULL);
        assert_closed_oriented(mesh, mf_synth_build_name((mf_synth_build)b), 0);
        volumes[b] = signed_volume(mesh);
        mf_mesh_free(mesh);
        mf_synth_free(synth);
    }
    assert_true(volumes[MF_SYNTH_BUILD_SLIM] < volumes[MF_SYNTH_BUILD_AVERAGE]);
    assert_true(volumes[MF_SYNTH_BUILD_AVERAGE] < volumes[MF_SYNTH_BUILD_BROAD]);
    mf_synth_options o;
    mf_synth_options_default(&o);
    o.height = 2.0;
    o.frames = 1;
    o.resolution = 64;
    mf_synth *tall = NULL;
    assert_int_equal(mf_synth_create(&o, &tall, NULL), MF_OK);
    mf_mesh *mesh = make_frame(tall, 0, NULL);
    float lo[3], hi[3];
    mf_mesh_compute_bounds(mesh, lo, hi);
    assert_true(fabs(hi[1] - lo[1] - 2.0) < 2.0 / 64);
    mf_mesh_free(mesh);
    mf_synth_free(tall);
}


/* ---------------------------------------------------------------- start poses and outfits */

static mf_synth *make_dressed(mf_synth_motion motion, mf_synth_start_pose pose, mf_synth_outfit outfit, int frames,
                              int resolution, mf_synth_build build)
{
    mf_synth_options o;
    mf_synth_options_default(&o);
    o.motion = motion;
    o.start_pose = pose;
    o.outfit = outfit;
    o.frames = frames;
    o.resolution = resolution;
    o.build = build;
    mf_synth *synth = NULL;
    mf_error err;
    if (mf_synth_create(&o, &synth, &err) != MF_OK)
        fail_msg("mf_synth_create: %s", err.message);
    return synth;
}

/* The largest field value along the segment a-b (21 samples): < 0 when the
 * straight path between them stays inside the body. */
static double field_along(const mf_synth *synth, int frame, const double a[3], const double b[3])
{
    double worst = -HUGE_VAL;
    for (int i = 0; i <= 20; i++) {
        double p[3];
        mf_v3_lerp(p, a, b, i / 20.0);
        worst = fmax(worst, mf_synth_field(synth, frame, p, NULL));
    }
    return worst;
}

static double angle_between(const double a[3], const double b[3])
{
    return acos(fmax(-1, fmin(1, mf_v3_dot(a, b) / (mf_v3_length(a) * mf_v3_length(b))))) * 180 / MF_PI;
}

/* The unit-length bone from joint or end p to q. */
static void bone(double out[3], const double p[3], const double q[3])
{
    mf_v3_sub(out, q, p);
    mf_v3_normalize(out);
}

/* The hand's centre: a quarter forearm beyond the wrist (the hand primitive sits there). */
static void hand_centre(const mf_rig *rig, int side, double out[3])
{
    const double *elbow = rig->joints[side > 0 ? MF_JOINT_LEFT_ELBOW : MF_JOINT_RIGHT_ELBOW];
    const double *wrist = rig->ends[side > 0 ? MF_END_LEFT_HAND : MF_END_RIGHT_HAND];
    for (int a = 0; a < 3; a++)
        out[a] = wrist[a] + 0.25 * (wrist[a] - elbow[a]);
}

/* The nearest point to p on the segment a-b. */
static void nearest_on_segment(const double a[3], const double b[3], const double p[3], double out[3])
{
    double ab[3], ap[3];
    mf_v3_sub(ab, b, a);
    mf_v3_sub(ap, p, a);
    double t = fmax(0, fmin(1, mf_v3_dot(ap, ab) / mf_v3_dot(ab, ab)));
    mf_v3_lerp(out, a, b, t);
}

/* Frame 0's rig is the construction rig moved by rigid segments: every bone and the torso's joints
 * keep their lengths (the construction rig is the stand pose's, where the arms motion starts at rest). */
static void assert_rigid_fk(const mf_rig *construction, const mf_rig *rig, const char *what)
{
    static const int bones[][2] = {{MF_JOINT_TORSO_CENTER, MF_JOINT_NECK}, {MF_JOINT_NECK, MF_JOINT_LEFT_SHOULDER},
                                   {MF_JOINT_TORSO_CENTER, MF_JOINT_LEFT_HIP}, {MF_JOINT_LEFT_HIP, MF_JOINT_RIGHT_HIP},
                                   {MF_JOINT_LEFT_SHOULDER, MF_JOINT_LEFT_ELBOW}, {MF_JOINT_RIGHT_SHOULDER, MF_JOINT_RIGHT_ELBOW},
                                   {MF_JOINT_LEFT_HIP, MF_JOINT_LEFT_KNEE}, {MF_JOINT_RIGHT_HIP, MF_JOINT_RIGHT_KNEE}};
    for (size_t i = 0; i < sizeof bones / sizeof bones[0]; i++) {
        double a = mf_v3_distance(construction->joints[bones[i][0]], construction->joints[bones[i][1]]);
        double b = mf_v3_distance(rig->joints[bones[i][0]], rig->joints[bones[i][1]]);
        if (fabs(a - b) > 1e-9)
            fail_msg("%s: bone %zu is %.6f m long, %.6f in the construction", what, i, b, a);
    }
    static const int ends[][2] = {{MF_JOINT_LEFT_ELBOW, MF_END_LEFT_HAND}, {MF_JOINT_RIGHT_ELBOW, MF_END_RIGHT_HAND},
                                  {MF_JOINT_LEFT_KNEE, MF_END_LEFT_FOOT}, {MF_JOINT_RIGHT_KNEE, MF_END_RIGHT_FOOT},
                                  {MF_JOINT_NECK, MF_END_HEAD_TOP}};
    for (size_t i = 0; i < sizeof ends / sizeof ends[0]; i++) {
        double a = mf_v3_distance(construction->joints[ends[i][0]], construction->ends[ends[i][1]]);
        double b = mf_v3_distance(rig->joints[ends[i][0]], rig->ends[ends[i][1]]);
        if (fabs(a - b) > 1e-9)
            fail_msg("%s: end %zu is %.6f m from its joint, %.6f in the construction", what, i, b, a);
    }
}

/* Every joint and end inside the body (the field negative there). */
static void assert_joints_inside(const mf_synth *synth, int frame, const mf_rig *rig, const char *what)
{
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        if (!(mf_synth_field(synth, frame, rig->joints[j], NULL) < 0))
            fail_msg("%s: joint %s outside the body", what, mf_joint_name(j));
    for (int e = 0; e < MF_END_COUNT; e++)
        if (!(mf_synth_field(synth, frame, rig->ends[e], NULL) < 0))
            fail_msg("%s: end %s outside the body", what, mf_end_name(e));
}

/* Hands on the hips: elbows out, each hand joined to the body, a hole inside each arm's loop. */
static void assert_hands_on_hips(const mf_synth *synth, const mf_rig *r, const char *what)
{
    const double H = 1.7;
    for (int side = 1; side >= -1; side -= 2) {
        const double *shoulder = r->joints[side > 0 ? MF_JOINT_LEFT_SHOULDER : MF_JOINT_RIGHT_SHOULDER];
        const double *elbow = r->joints[side > 0 ? MF_JOINT_LEFT_ELBOW : MF_JOINT_RIGHT_ELBOW];
        const double *wrist = r->ends[side > 0 ? MF_END_LEFT_HAND : MF_END_RIGHT_HAND];
        assert_true(side * (elbow[0] - shoulder[0]) > 0.06 * H);
        double hand[3], mid[3];
        hand_centre(r, side, hand);
        double centre[3] = {0, hand[1], hand[2]};
        if (!(field_along(synth, 0, hand, centre) < 0))
            fail_msg("%s: the hand is off the hip (%g)", what, field_along(synth, 0, hand, centre));
        for (int a = 0; a < 3; a++)
            mid[a] = (shoulder[a] + elbow[a] + wrist[a]) / 3;
        assert_true(mf_synth_field(synth, 0, mid, NULL) > 0);
    }
}

/* Arms straight down, each wrist within 1.5 hip radii of its thigh's axis, the hand joined to it. */
static void assert_hands_on_thighs(const mf_synth *synth, const mf_rig *r, const char *what)
{
    const double H = 1.7;
    for (int side = 1; side >= -1; side -= 2) {
        const double *hip = r->joints[side > 0 ? MF_JOINT_LEFT_HIP : MF_JOINT_RIGHT_HIP];
        const double *knee = r->joints[side > 0 ? MF_JOINT_LEFT_KNEE : MF_JOINT_RIGHT_KNEE];
        const double *wrist = r->ends[side > 0 ? MF_END_LEFT_HAND : MF_END_RIGHT_HAND];
        double hand[3], near[3];
        nearest_on_segment(hip, knee, wrist, near);
        assert_true(mf_v3_distance(near, wrist) < 1.5 * 0.045 * H);
        hand_centre(r, side, hand);
        nearest_on_segment(hip, knee, hand, near);
        if (!(field_along(synth, 0, hand, near) < 0))
            fail_msg("%s: the hand does not touch the thigh (%g)", what, field_along(synth, 0, hand, near));
    }
}

/* Each wrist past the midline; the forearms touch where they cross, in front of the chest. */
static void assert_forearms_crossed(const mf_synth *synth, const mf_rig *r)
{
    const double H = 1.7;
    assert_true(r->ends[MF_END_LEFT_HAND][0] < 0 && r->ends[MF_END_RIGHT_HAND][0] > 0);
    double best = HUGE_VAL, a_best[3] = {0}, b_best[3] = {0}, mid[3];
    for (int i = 0; i <= 50; i++) {
        double a[3], b[3];
        mf_v3_lerp(a, r->joints[MF_JOINT_LEFT_ELBOW], r->ends[MF_END_LEFT_HAND], i / 50.0);
        nearest_on_segment(r->joints[MF_JOINT_RIGHT_ELBOW], r->ends[MF_END_RIGHT_HAND], a, b);
        if (mf_v3_distance(a, b) < best) {
            best = mf_v3_distance(a, b);
            mf_v3_copy(a_best, a);
            mf_v3_copy(b_best, b);
        }
    }
    assert_true(best < 2 * 0.018 * H);
    mf_v3_lerp(mid, a_best, b_best, 0.5);
    assert_true(mf_synth_field(synth, 0, mid, NULL) < 0);
    assert_true(a_best[2] > 0.06 * H && b_best[2] > 0.06 * H);
}

/* Legs together: the ankles close, joined between the legs from half way down the thighs to them. */
static void assert_legs_together(const mf_synth *synth, const mf_rig *r, const char *what)
{
    assert_true(mf_v3_distance(r->ends[MF_END_LEFT_FOOT], r->ends[MF_END_RIGHT_FOOT]) < 2 * 0.020 * 1.7);
    for (int i = 0; i <= 10; i++) {
        double t = i / 10.0, left[3], right[3], mid[3];
        if (t < 0.5) {
            mf_v3_lerp(left, r->joints[MF_JOINT_LEFT_HIP], r->joints[MF_JOINT_LEFT_KNEE], 0.5 + t);
            mf_v3_lerp(right, r->joints[MF_JOINT_RIGHT_HIP], r->joints[MF_JOINT_RIGHT_KNEE], 0.5 + t);
        } else {
            mf_v3_lerp(left, r->joints[MF_JOINT_LEFT_KNEE], r->ends[MF_END_LEFT_FOOT], 2 * (t - 0.5));
            mf_v3_lerp(right, r->joints[MF_JOINT_RIGHT_KNEE], r->ends[MF_END_RIGHT_FOOT], 2 * (t - 0.5));
        }
        mf_v3_lerp(mid, left, right, 0.5);
        if (!(mf_synth_field(synth, 0, mid, NULL) < 0))
            fail_msg("%s: a gap between the legs at %d/10", what, i);
    }
}

/* The step's and the crouch's angles; the crouch's feet on the ground. */
static void assert_leg_angles(mf_synth_start_pose pose, const mf_rig *r)
{
    const double H = 1.7, down[3] = {0, -1, 0}, up[3] = {0, 1, 0};
    double thigh[3], shin[3], back[3], spine[3];
    bone(thigh, r->joints[MF_JOINT_LEFT_HIP], r->joints[MF_JOINT_LEFT_KNEE]);
    bone(shin, r->joints[MF_JOINT_LEFT_KNEE], r->ends[MF_END_LEFT_FOOT]);
    if (pose == MF_SYNTH_START_STEP) {
        bone(back, r->joints[MF_JOINT_RIGHT_HIP], r->joints[MF_JOINT_RIGHT_KNEE]);
        assert_true(thigh[2] > 0 && fabs(angle_between(thigh, down) - 25) < 3);
        assert_true(back[2] < 0 && fabs(angle_between(back, down) - 20) < 3);
        assert_true(angle_between(thigh, shin) > 5 && angle_between(thigh, shin) < 20);
        return;
    }
    double knee_bend = angle_between(thigh, shin);
    assert_true(knee_bend > 60 && knee_bend < 90);
    bone(spine, r->joints[MF_JOINT_TORSO_CENTER], r->joints[MF_JOINT_NECK]);
    assert_true(spine[2] > 0 && fabs(angle_between(spine, up) - 30) < 3);
    /* Feet on the ground: the ankles as high as standing (0.039 H). */
    assert_true(fabs(fmin(r->ends[MF_END_LEFT_FOOT][1], r->ends[MF_END_RIGHT_FOOT][1]) - 0.039 * H) < 0.003 * H);
}

/* What each pose promises, on frame 0's rig (H = 1.7 m). */
static void assert_pose_shape(const mf_synth *synth, mf_synth_start_pose pose, const mf_rig *r, const char *what)
{
    const double H = 1.7, down[3] = {0, -1, 0};
    double upper[3], fore[3];
    bone(upper, r->joints[MF_JOINT_LEFT_SHOULDER], r->joints[MF_JOINT_LEFT_ELBOW]);
    bone(fore, r->joints[MF_JOINT_LEFT_ELBOW], r->ends[MF_END_LEFT_HAND]);
    switch (pose) {
    case MF_SYNTH_START_A:
        assert_true(fabs(angle_between(upper, down) - 45) < 0.5 && angle_between(upper, fore) < 0.5);
        break;
    case MF_SYNTH_START_T:
        for (int side = 0; side < 2; side++)
            assert_true(fabs(r->ends[side ? MF_END_RIGHT_HAND : MF_END_LEFT_HAND][1] -
                             r->joints[side ? MF_JOINT_RIGHT_SHOULDER : MF_JOINT_LEFT_SHOULDER][1]) < 0.005 * H);
        break;
    case MF_SYNTH_START_THIGHS:
        assert_true(angle_between(upper, down) < 5 && angle_between(upper, fore) < 0.5);
        assert_hands_on_thighs(synth, r, what);
        break;
    case MF_SYNTH_START_HIPS: assert_hands_on_hips(synth, r, what); break;
    case MF_SYNTH_START_CROSSED: assert_forearms_crossed(synth, r); break;
    case MF_SYNTH_START_TOGETHER: assert_legs_together(synth, r, what); break;
    case MF_SYNTH_START_STEP:
    case MF_SYNTH_START_CROUCH: assert_leg_angles(pose, r); break;
    default: break;
    }
}

static void test_start_poses_are_what_they_say(void **state)
{
    (void)state;
    mf_synth *stand = make_dressed(MF_SYNTH_MOTION_ARMS, MF_SYNTH_START_STAND, MF_SYNTH_OUTFIT_NONE, 8, 160,
                                   MF_SYNTH_BUILD_AVERAGE);
    mf_rig construction;
    mf_synth_rest_rig(stand, &construction);
    for (int p = 0; p < MF_SYNTH_START_COUNT; p++) {
        const char *what = mf_synth_start_pose_name((mf_synth_start_pose)p);
        assert_int_equal(mf_synth_start_pose_from_name(what), p);
        mf_synth *synth = make_dressed(MF_SYNTH_MOTION_ARMS, (mf_synth_start_pose)p, MF_SYNTH_OUTFIT_NONE, 8, 160,
                                       MF_SYNTH_BUILD_AVERAGE);
        mf_rig rig;
        mf_synth_rest_rig(synth, &rig);
        assert_rigid_fk(&construction, &rig, what);
        assert_joints_inside(synth, 0, &rig, what);
        assert_pose_shape(synth, (mf_synth_start_pose)p, &rig, what);
        mf_mesh *mesh = make_frame(synth, 0, NULL);
        assert_closed_oriented(mesh, what, 0);
        mf_mesh_free(mesh);
        /* Frame 0 is the start pose itself; the motion plays from it (the wrists rise). */
        mf_pose pose;
        mf_synth_pose(synth, 0, &pose);
        for (int s = 0; s < MF_SEGMENT_COUNT; s++)
            assert_true(mf_quat_angle(pose.rotations[s]) < 1e-9);
        mf_synth_pose(synth, 4, &pose);
        mf_rig moved;
        mf_pose_apply_rig(&rig, &pose, &moved);
        assert_true(mf_v3_distance(moved.ends[MF_END_LEFT_HAND], rig.ends[MF_END_LEFT_HAND]) > 0.2);
        assert_joints_inside(synth, 4, &moved, what);
        mf_synth_free(synth);
    }
    mf_synth_free(stand);
}

/* The contacts hold for every build (the aim comes from the body's sizes). */
static void test_start_pose_contacts_hold_for_every_build(void **state)
{
    (void)state;
    const mf_synth_start_pose touching[] = {MF_SYNTH_START_THIGHS, MF_SYNTH_START_HIPS, MF_SYNTH_START_CROSSED,
                                            MF_SYNTH_START_TOGETHER};
    for (int b = 0; b < MF_SYNTH_BUILD_COUNT; b++)
        for (size_t i = 0; i < sizeof touching / sizeof touching[0]; i++) {
            mf_synth *synth = make_dressed(MF_SYNTH_MOTION_ARMS, touching[i], MF_SYNTH_OUTFIT_NONE, 2, 96,
                                           (mf_synth_build)b);
            mf_rig rig;
            mf_synth_rest_rig(synth, &rig);
            char what[64];
            snprintf(what, sizeof what, "%s, %s build", mf_synth_start_pose_name(touching[i]),
                     mf_synth_build_name((mf_synth_build)b));
            assert_pose_shape(synth, touching[i], &rig, what);
            mf_mesh *mesh = make_frame(synth, 0, NULL);
            assert_closed_oriented(mesh, what, 0);
            mf_mesh_free(mesh);
            mf_synth_free(synth);
        }
}

/* Without the pose the same probes find gaps: the checks above are not vacuous. */
static void test_the_stand_pose_has_the_gaps_the_others_close(void **state)
{
    (void)state;
    mf_synth *stand = make_dressed(MF_SYNTH_MOTION_ARMS, MF_SYNTH_START_STAND, MF_SYNTH_OUTFIT_NONE, 2, 64,
                                   MF_SYNTH_BUILD_AVERAGE);
    mf_rig r;
    mf_synth_rest_rig(stand, &r);
    double hand[3], near[3], left[3], right[3], mid[3];
    hand_centre(&r, 1, hand);
    nearest_on_segment(r.joints[MF_JOINT_LEFT_HIP], r.joints[MF_JOINT_LEFT_KNEE], hand, near);
    assert_true(field_along(stand, 0, hand, near) > 0);
    mf_v3_lerp(left, r.joints[MF_JOINT_LEFT_KNEE], r.ends[MF_END_LEFT_FOOT], 0.5);
    mf_v3_lerp(right, r.joints[MF_JOINT_RIGHT_KNEE], r.ends[MF_END_RIGHT_FOOT], 0.5);
    mf_v3_lerp(mid, left, right, 0.5);
    assert_true(mf_synth_field(stand, 0, mid, NULL) > 0);
    mf_synth_free(stand);
}

/* The motion's local turns act in the start pose's frame: in the walk from a T-pose the level arms
 * swing forward and back (they would only spin about themselves if turned about the world's x). */
static void test_motions_play_from_the_start_pose(void **state)
{
    (void)state;
    mf_synth *synth = make_dressed(MF_SYNTH_MOTION_WALK, MF_SYNTH_START_T, MF_SYNTH_OUTFIT_NONE, 20, 64,
                                   MF_SYNTH_BUILD_AVERAGE);
    mf_rig rig, moved;
    mf_synth_rest_rig(synth, &rig);
    mf_pose pose;
    mf_synth_pose(synth, 5, &pose);
    mf_pose_apply_rig(&rig, &pose, &moved);
    double before[3], after[3];
    mf_v3_sub(before, rig.ends[MF_END_LEFT_HAND], rig.joints[MF_JOINT_LEFT_SHOULDER]);
    mf_v3_sub(after, moved.ends[MF_END_LEFT_HAND], moved.joints[MF_JOINT_LEFT_SHOULDER]);
    assert_true(fabs(after[2] - before[2]) > 0.1);   /* swung by ~20 deg: some 0.2 m at the wrist */
    assert_true(fabs(after[1] - before[1]) < 0.05);  /* still about level */
    /* The crouch walks crouched: the knees stay bent through the clip. */
    mf_synth *crouch = make_dressed(MF_SYNTH_MOTION_WALK, MF_SYNTH_START_CROUCH, MF_SYNTH_OUTFIT_NONE, 20, 64,
                                    MF_SYNTH_BUILD_AVERAGE);
    mf_synth_rest_rig(crouch, &rig);
    for (int f = 0; f < 20; f += 3) {
        mf_synth_pose(crouch, f, &pose);
        mf_pose_apply_rig(&rig, &pose, &moved);
        double thigh[3], shin[3];
        bone(thigh, moved.joints[MF_JOINT_RIGHT_HIP], moved.joints[MF_JOINT_RIGHT_KNEE]);
        bone(shin, moved.joints[MF_JOINT_RIGHT_KNEE], moved.ends[MF_END_RIGHT_FOOT]);
        assert_true(angle_between(thigh, shin) > 45);
    }
    mf_synth_free(crouch);
    mf_synth_free(synth);
}

static void assert_one_closed_surface(const mf_mesh *mesh, const char *what, int frame)
{
    mf_mesh_stats stats;
    assert_int_equal(mf_mesh_compute_stats(mesh, &stats, NULL), MF_OK);
    if (!stats.is_closed || stats.boundary_edge_count || stats.nonmanifold_edge_count ||
        stats.misoriented_edge_count || stats.component_count != 1)
        fail_msg("%s frame %d: closed %d, %u components", what, frame, stats.is_closed, stats.component_count);
    assert_true(signed_volume(mesh) > 0.03);
}

static void test_outfits_cover_the_body(void **state)
{
    (void)state;
    /* The arms motion starts at the construction pose, so its points are known. */
    mf_synth *outfits[MF_SYNTH_OUTFIT_COUNT];
    for (int o = 0; o < MF_SYNTH_OUTFIT_COUNT; o++)
        outfits[o] = make_dressed(MF_SYNTH_MOTION_ARMS, MF_SYNTH_START_STAND, (mf_synth_outfit)o, 4, 64,
                                  MF_SYNTH_BUILD_AVERAGE);
    mf_rig rig;
    mf_synth_rest_rig(outfits[0], &rig);
    /* The dress closes the space between the knees; the coat thickens the chest (1.5 cm in front of it). */
    double knees[3], chest[3] = {0, 0.735 * 1.7, 0.066 * 1.7 + 0.015};
    mf_v3_lerp(knees, rig.joints[MF_JOINT_LEFT_KNEE], rig.joints[MF_JOINT_RIGHT_KNEE], 0.5);
    knees[1] += 0.02; /* just above the knees */
    assert_true(mf_synth_field(outfits[MF_SYNTH_OUTFIT_NONE], 0, knees, NULL) > 0);
    assert_true(mf_synth_field(outfits[MF_SYNTH_OUTFIT_DRESS], 0, knees, NULL) < 0);
    assert_true(mf_synth_field(outfits[MF_SYNTH_OUTFIT_COAT], 0, knees, NULL) > 0);
    assert_true(mf_synth_field(outfits[MF_SYNTH_OUTFIT_NONE], 0, chest, NULL) > 0);
    assert_true(mf_synth_field(outfits[MF_SYNTH_OUTFIT_COAT], 0, chest, NULL) < 0);
    /* The truth is the body's: the same joints with or without clothes. */
    for (int o = 1; o < MF_SYNTH_OUTFIT_COUNT; o++) {
        mf_motion *a = NULL, *b = NULL;
        assert_int_equal(mf_synth_truth(outfits[0], &a, NULL), MF_OK);
        assert_int_equal(mf_synth_truth(outfits[o], &b, NULL), MF_OK);
        assert_memory_equal(a->frames[3].posed.joints, b->frames[3].posed.joints, sizeof a->frames[3].posed.joints);
        mf_motion_free(a);
        mf_motion_free(b);
    }
    for (int o = 0; o < MF_SYNTH_OUTFIT_COUNT; o++)
        mf_synth_free(outfits[o]);
    /* In the walk: one closed surface; the labels are the body part underneath (the skirt's: torso or legs). */
    for (int o = MF_SYNTH_OUTFIT_DRESS; o < MF_SYNTH_OUTFIT_COUNT; o++) {
        mf_synth *walk = make_dressed(MF_SYNTH_MOTION_WALK, MF_SYNTH_START_STAND, (mf_synth_outfit)o, 12, 96,
                                      MF_SYNTH_BUILD_AVERAGE);
        const char *what = mf_synth_outfit_name((mf_synth_outfit)o);
        for (int f = 0; f < 12; f += 5) {
            uint8_t *labels = NULL;
            mf_mesh *mesh = make_frame(walk, f, &labels);
            assert_one_closed_surface(mesh, what, f);
            for (uint32_t v = 0; v < mesh->vertex_count; v += 53) {
                const float *p = mesh->positions + 3 * v;
                const double q[3] = {p[0], p[1], p[2]};
                int segment = -1;
                mf_synth_field(walk, f, q, &segment);
                assert_int_equal(segment, labels[v]);
                if (o == MF_SYNTH_OUTFIT_DRESS && p[1] < 0.36 * 1.7 && p[1] > 0.25 * 1.7) /* below the hands */
                    assert_true(labels[v] == MF_SEGMENT_TORSO || labels[v] >= MF_SEGMENT_LEFT_THIGH);
            }
            free(labels);
            mf_mesh_free(mesh);
        }
        mf_synth_free(walk);
    }
}

/* The skirt swings with a lag: in the dance the left thigh comes up to its highest at a quarter of
 * the clip (frame 10 of 40) and down again, symmetrically; the skirt's axis follows the thighs' mean
 * direction two frames late, so its back edge (behind the legs, where only the skirt is) comes
 * farthest forward after frame 10, not at it. */
static void test_the_skirt_follows_the_thighs_late(void **state)
{
    (void)state;
    mf_synth *dress = make_dressed(MF_SYNTH_MOTION_DANCE, MF_SYNTH_START_STAND, MF_SYNTH_OUTFIT_DRESS, 40, 64,
                                   MF_SYNTH_BUILD_AVERAGE);
    int latest = -1;
    double most_forward = -HUGE_VAL;
    for (int f = 4; f <= 16; f++) {
        /* The back edge along the midline at 0.26 H, walking back from z = 0 (beyond the front when
         * the skirt has swung off that point altogether). */
        double z = 0, p[3] = {0, 0.26 * 1.7, 0};
        if (mf_synth_field(dress, f, p, NULL) > 0)
            z = 1;
        else
            for (; z > -0.5; z -= 0.002) {
                p[2] = z;
                if (mf_synth_field(dress, f, p, NULL) > 0)
                    break;
            }
        if (z > most_forward) {
            most_forward = z;
            latest = f;
        }
    }
    if (latest < 11 || latest > 13)
        fail_msg("the skirt's back edge comes farthest forward at frame %d, not 11..13", latest);
    mf_synth_free(dress);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_motion_gives_closed_oriented_frames),
        cmocka_unit_test(test_default_resolution_frame_size),
        cmocka_unit_test(test_frames_have_their_own_vertices),
        cmocka_unit_test(test_labels_cover_every_vertex_and_segment),
        cmocka_unit_test(test_written_ground_truth_matches_the_meshes),
        cmocka_unit_test(test_colours_move_with_the_body),
        cmocka_unit_test(test_same_options_give_identical_files),
        cmocka_unit_test(test_motions_do_what_they_say),
        cmocka_unit_test(test_options_defaults_and_errors),
        cmocka_unit_test(test_builds_and_heights_scale_the_body),
        cmocka_unit_test(test_start_poses_are_what_they_say),
        cmocka_unit_test(test_start_pose_contacts_hold_for_every_build),
        cmocka_unit_test(test_the_stand_pose_has_the_gaps_the_others_close),
        cmocka_unit_test(test_motions_play_from_the_start_pose),
        cmocka_unit_test(test_outfits_cover_the_body),
        cmocka_unit_test(test_the_skirt_follows_the_thighs_late),
    };
    return MF_TEST_RUN(tests);
}
