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
    };
    return MF_TEST_RUN(tests);
}
