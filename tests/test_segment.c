/* Tests for the first-frame segmentation (segment.c) and the nearest-point
 * bucket index it shares with the tracker (point_buckets.c). */
#include "test_support.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/mathx.h"
#include "base/point_buckets.h"
#include "tools/synth_internal.h"
#include "volume/volume_internal.h"

/* Frame 0 of a synthetic body with its labels, voxelized on a 64 grid. */
typedef struct frame0 {
    mf_synth *synth;
    mf_mesh *mesh;
    uint8_t *labels;
    mf_rig rig;
    mf_grid grid;
    mf_volume *volume;
} frame0;

static void frame0_make(frame0 *f, mf_synth_motion motion, int resolution)
{
    memset(f, 0, sizeof *f);
    mf_synth_options o;
    mf_synth_options_default(&o);
    o.motion = motion;
    o.frames = 4;
    o.resolution = 96;
    mf_error err;
    if (mf_synth_create(&o, &f->synth, &err) != MF_OK ||
        mf_synth_frame(f->synth, 0, &f->mesh, &f->labels, &err) != MF_OK)
        fail_msg("synth: %s", err.message);
    mf_synth_rest_rig(f->synth, &f->rig);
    float lo[3], hi[3];
    mf_mesh_compute_bounds(f->mesh, lo, hi);
    mf_grid_options g;
    mf_grid_options_default(&g);
    g.resolution = resolution;
    if (mf_grid_fit(lo, hi, &g, &f->grid, &err) != MF_OK ||
        mf_volume_build(f->mesh, &f->grid, NULL, &f->volume, &err) != MF_OK)
        fail_msg("volume: %s", err.message);
}

static void frame0_free(frame0 *f)
{
    mf_volume_free(f->volume);
    free(f->labels);
    mf_mesh_free(f->mesh);
    mf_synth_free(f->synth);
}

static int brute_nearest_label(const frame0 *f, const double voxel[3])
{
    double best = DBL_MAX;
    int label = -1;
    for (uint32_t v = 0; v < f->mesh->vertex_count; v++) {
        const double world[3] = {f->mesh->positions[3 * v], f->mesh->positions[3 * v + 1],
                                 f->mesh->positions[3 * v + 2]};
        double p[3];
        mf_grid_world_to_voxel(&f->grid, world, p);
        double d = (p[0] - voxel[0]) * (p[0] - voxel[0]) + (p[1] - voxel[1]) * (p[1] - voxel[1]) +
                   (p[2] - voxel[2]) * (p[2] - voxel[2]);
        if (d < best) {
            best = d;
            label = f->labels[v];
        }
    }
    return label;
}

static void assert_body_is_frame0(const mf_reference_body *body, const mf_volume *volume)
{
    assert_int_equal(body->point_count, volume->occupied_count);
    assert_int_equal(body->segment_start[0], 0);
    assert_int_equal(body->segment_start[MF_SEGMENT_COUNT], body->point_count);
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        assert_true(mf_reference_segment_count(body, s) > 0);
        for (size_t i = body->segment_start[s]; i < body->segment_start[s + 1]; i++)
            assert_int_equal(body->labels[i], s);
    }
    /* Every point is the exact centre of an occupied voxel, each voxel once. */
    uint8_t *seen = calloc(mf_grid_voxel_count(&volume->grid), 1);
    assert_non_null(seen);
    for (size_t i = 0; i < body->point_count; i++) {
        const float *p = body->points + 3 * i;
        for (int a = 0; a < 3; a++)
            assert_true(p[a] == floorf(p[a]) && p[a] >= 0 && p[a] < volume->grid.dims[a]);
        size_t v = (size_t)p[0] + (size_t)volume->grid.dims[0] * ((size_t)p[1] + (size_t)volume->grid.dims[1] * (size_t)p[2]);
        assert_int_equal(volume->occupancy[v], 1);
        assert_int_equal(seen[v], 0);
        seen[v] = 1;
    }
    free(seen);
}

static void test_labels_give_each_voxel_its_nearest_vertex_label(void **state)
{
    (void)state;
    frame0 f;
    frame0_make(&f, MF_SYNTH_MOTION_ARMS, 64);
    mf_reference_body *body = NULL;
    mf_error err;
    assert_int_equal(mf_reference_build_from_labels(f.volume, f.mesh, f.labels, f.mesh->vertex_count, &f.rig,
                                                    &body, &err),
                     MF_OK);
    assert_body_is_frame0(body, f.volume);
    /* Against brute force on every 5th voxel (the bucket search must be exact). */
    size_t checked = 0;
    for (size_t i = 0; i < body->point_count; i += 5) {
        const double p[3] = {body->points[3 * i], body->points[3 * i + 1], body->points[3 * i + 2]};
        assert_int_equal(brute_nearest_label(&f, p), body->labels[i]);
        checked++;
    }
    assert_true(checked > 100);
    mf_reference_free(body);
    frame0_free(&f);
}

/* Share of voxels whose label is the segment that dominates the synthetic
 * body's implicit function there (the true segmentation). */
static double agreement_with_truth(const frame0 *f, const mf_reference_body *body, double per_segment[MF_SEGMENT_COUNT])
{
    size_t agree = 0, counts[MF_SEGMENT_COUNT] = {0}, agree_segment[MF_SEGMENT_COUNT] = {0};
    for (size_t i = 0; i < body->point_count; i++) {
        const double voxel[3] = {body->points[3 * i], body->points[3 * i + 1], body->points[3 * i + 2]};
        double world[3];
        mf_grid_voxel_to_world(&f->grid, voxel, world);
        int truth = -1;
        mf_synth_field(f->synth, 0, world, &truth);
        counts[truth]++;
        if (truth == body->labels[i]) {
            agree++;
            agree_segment[truth]++;
        }
    }
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        per_segment[s] = counts[s] ? (double)agree_segment[s] / (double)counts[s] : 1.0;
    return (double)agree / (double)body->point_count;
}

static void test_labels_and_bones_recover_the_true_segmentation(void **state)
{
    (void)state;
    for (int motion = MF_SYNTH_MOTION_ARMS; motion <= MF_SYNTH_MOTION_WALK; motion++) {
        frame0 f;
        frame0_make(&f, (mf_synth_motion)motion, 96);
        mf_reference_body *by_labels = NULL, *by_bones = NULL;
        mf_error err;
        assert_int_equal(mf_reference_build_from_labels(f.volume, f.mesh, f.labels, f.mesh->vertex_count, &f.rig,
                                                        &by_labels, &err),
                         MF_OK);
        assert_int_equal(mf_reference_build_from_rig(f.volume, &f.rig, &by_bones, &err), MF_OK);
        assert_body_is_frame0(by_bones, f.volume);
        double labels_seg[MF_SEGMENT_COUNT], bones_seg[MF_SEGMENT_COUNT];
        double labels_all = agreement_with_truth(&f, by_labels, labels_seg);
        double bones_all = agreement_with_truth(&f, by_bones, bones_seg);
        print_message("%s: voxels agreeing with the true segmentation: labels %.1f%%, nearest bone %.1f%%\n",
                      mf_synth_motion_name((mf_synth_motion)motion), 100 * labels_all, 100 * bones_all);
        assert_true(labels_all > 0.97);
        assert_true(bones_all > 0.85);
        for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
            if (labels_seg[s] < 0.9 || bones_seg[s] < 0.6)
                fail_msg("%s: labels %.3f, bones %.3f", mf_segment_name(s), labels_seg[s], bones_seg[s]);
        }
        mf_reference_free(by_labels);
        mf_reference_free(by_bones);
        frame0_free(&f);
    }
}

/* A voxel on a joint is as near the parent's bone (which ends there) as the
 * child's (which starts there): the tie goes to the parent. On a unit grid
 * with the joints on voxel centres, so the distances are exactly 0. */
static void test_nearest_bone_tie_goes_to_the_parent(void **state)
{
    (void)state;
    const float lo[3] = {-0.5f, -0.5f, -0.5f}, hi[3] = {20.5f, 30.5f, 10.5f};
    mf_mesh *block = mf_test_make_box(lo, hi);
    mf_grid grid = {{-0.5, -0.5, -0.5}, 1.0, {21, 31, 11}};
    mf_volume *volume = NULL;
    assert_int_equal(mf_volume_build(block, &grid, NULL, &volume, NULL), MF_OK);
    mf_rig rig;
    memset(&rig, 0, sizeof rig);
    const double joints[MF_JOINT_COUNT][3] = {{10, 10, 5}, {10, 20, 5}, {13, 20, 5}, {16, 20, 5}, {7, 20, 5},
                                              {4, 20, 5},  {12, 10, 5}, {12, 5, 5},  {8, 10, 5},  {8, 5, 5}};
    const double ends[MF_END_COUNT][3] = {{10, 28, 5}, {19, 20, 5}, {1, 20, 5}, {12, 1, 5}, {8, 1, 5}};
    memcpy(rig.joints, joints, sizeof joints);
    memcpy(rig.ends, ends, sizeof ends);
    for (int e = 0; e < MF_END_COUNT; e++)
        rig.has_end[e] = 1;
    mf_reference_body *body = NULL;
    mf_error err;
    if (mf_reference_build_from_rig(volume, &rig, &body, &err) != MF_OK)
        fail_msg("%s", err.message);
    const struct {
        int joint, parent;
    } cases[4] = {{MF_JOINT_LEFT_ELBOW, MF_SEGMENT_LEFT_UPPER_ARM},
                  {MF_JOINT_RIGHT_ELBOW, MF_SEGMENT_RIGHT_UPPER_ARM},
                  {MF_JOINT_LEFT_KNEE, MF_SEGMENT_LEFT_THIGH},
                  {MF_JOINT_RIGHT_KNEE, MF_SEGMENT_RIGHT_THIGH}};
    for (int c = 0; c < 4; c++) {
        const double *j = joints[cases[c].joint];
        int label = -1;
        for (size_t i = 0; i < body->point_count; i++)
            if (body->points[3 * i] == (float)j[0] && body->points[3 * i + 1] == (float)j[1] &&
                body->points[3 * i + 2] == (float)j[2])
                label = body->labels[i];
        if (label != cases[c].parent)
            fail_msg("the voxel on %s is labelled %d, not %s", mf_joint_name(cases[c].joint), label,
                     mf_segment_name(cases[c].parent));
    }
    mf_reference_free(body);
    mf_volume_free(volume);
    mf_mesh_free(block);
}

static void test_rig_outside_the_grid_is_refused(void **state)
{
    (void)state;
    frame0 f;
    frame0_make(&f, MF_SYNTH_MOTION_ARMS, 48);
    mf_rig rig = f.rig;
    rig.joints[MF_JOINT_LEFT_ELBOW][0] += 100.0;
    mf_reference_body *body = NULL;
    mf_error err;
    assert_int_equal(mf_reference_build_from_rig(f.volume, &rig, &body, &err), MF_ERROR_INVALID);
    assert_null(body);
    assert_non_null(strstr(err.message, "left_elbow"));
    assert_int_equal(mf_reference_build_from_labels(f.volume, f.mesh, f.labels, f.mesh->vertex_count, &rig,
                                                    &body, &err),
                     MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "outside the grid"));
    rig = f.rig;
    rig.ends[MF_END_RIGHT_FOOT][1] -= 100.0;
    assert_int_equal(mf_reference_build_from_rig(f.volume, &rig, &body, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "right_foot"));
    frame0_free(&f);
}

static void test_a_segment_without_voxels_is_refused(void **state)
{
    (void)state;
    frame0 f;
    frame0_make(&f, MF_SYNTH_MOTION_ARMS, 48);
    mf_reference_body *body = NULL;
    mf_error err;
    /* Relabel the head as torso: the head gets nothing. */
    for (uint32_t v = 0; v < f.mesh->vertex_count; v++) {
        if (f.labels[v] == MF_SEGMENT_HEAD)
            f.labels[v] = MF_SEGMENT_TORSO;
    }
    assert_int_equal(mf_reference_build_from_labels(f.volume, f.mesh, f.labels, f.mesh->vertex_count, &f.rig,
                                                    &body, &err),
                     MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "head"));
    /* An empty frame has no voxels at all. */
    mf_volume empty = *f.volume;
    empty.occupied_count = 0;
    assert_int_equal(mf_reference_build_from_rig(&empty, &f.rig, &body, &err), MF_ERROR_INVALID);
    frame0_free(&f);
}

static void test_label_count_must_match_the_vertices(void **state)
{
    (void)state;
    frame0 f;
    frame0_make(&f, MF_SYNTH_MOTION_ARMS, 48);
    mf_reference_body *body = NULL;
    mf_error err;
    assert_int_equal(mf_reference_build_from_labels(f.volume, f.mesh, f.labels, f.mesh->vertex_count - 1, &f.rig,
                                                    &body, &err),
                     MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "labels"));
    f.labels[7] = 10;
    assert_int_equal(mf_reference_build_from_labels(f.volume, f.mesh, f.labels, f.mesh->vertex_count, &f.rig,
                                                    &body, &err),
                     MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "line 8"));
    assert_null(body);
    mf_reference_free(NULL);
    frame0_free(&f);
}

/* refused: mf_reference_build refuses rig (with or without the labels)
 * with MF_ERROR_INVALID, a message naming the files and each text. */
static void expect_refused(const frame0 *f, const mf_rig *rig, int with_labels, const char *text, const char *text2)
{
    mf_reference_source source = {f->volume, f->mesh, rig, with_labels ? f->labels : NULL, f->mesh->vertex_count,
                                  "frame_0000.ply", "rig.json", "labels.txt"};
    mf_reference_body *body = NULL;
    mf_error err;
    assert_int_equal(mf_reference_build(&source, &body, &err), MF_ERROR_INVALID);
    assert_null(body);
    const char *prefix = with_labels ? "frame_0000.ply with labels.txt and rig.json: rig: "
                                     : "frame_0000.ply with rig.json: rig: ";
    if (strncmp(err.message, prefix, strlen(prefix)) != 0 || !strstr(err.message, text) ||
        (text2 && !strstr(err.message, text2)))
        fail_msg("%s: expected '%s%s ... %s'", err.message, prefix, text, text2 ? text2 : "");
}

/* The rig against frame 0's body (issue 14, item 3), with the labels and
 * without: each degenerate rig is refused naming its joints; the synthetic
 * rig of every motion and build passes at coarse and fine grids. */
static void test_rig_that_does_not_fit_the_body_is_refused(void **state)
{
    (void)state;
    frame0 f;
    frame0_make(&f, MF_SYNTH_MOTION_ARMS, 48);
    mf_rig rig;
    for (int with_labels = 0; with_labels < 2; with_labels++) {
        rig = f.rig; /* every point at one place */
        for (int j = 0; j < MF_JOINT_COUNT; j++)
            memcpy(rig.joints[j], f.rig.joints[MF_JOINT_TORSO_CENTER], sizeof rig.joints[j]);
        for (int e = 0; e < MF_END_COUNT; e++)
            memcpy(rig.ends[e], f.rig.joints[MF_JOINT_TORSO_CENTER], sizeof rig.ends[e]);
        expect_refused(&f, &rig, with_labels, "joints torso_center and neck are at the same place", NULL);
        rig = f.rig; /* a shin of no length */
        memcpy(rig.ends[MF_END_LEFT_FOOT], rig.joints[MF_JOINT_LEFT_KNEE], sizeof rig.ends[0]);
        expect_refused(&f, &rig, with_labels, "end left_foot is at joint left_knee", "no length");
        rig = f.rig; /* a joint far off the body, inside the grid */
        rig.joints[MF_JOINT_RIGHT_KNEE][2] += 0.4;
        expect_refused(&f, &rig, with_labels, "joint right_knee at", "voxels outside the body");
        rig = f.rig; /* in millimetres */
        for (int j = 0; j < MF_JOINT_COUNT; j++)
            mf_v3_scale(rig.joints[j], f.rig.joints[j], 1000);
        for (int e = 0; e < MF_END_COUNT; e++)
            mf_v3_scale(rig.ends[e], f.rig.ends[e], 1000);
        expect_refused(&f, &rig, with_labels, "outside the grid",
                       "are the rig and the frames in different units (mm vs m)?");
        for (int j = 0; j < MF_JOINT_COUNT; j++) /* in kilometres */
            mf_v3_scale(rig.joints[j], f.rig.joints[j], 0.001);
        for (int e = 0; e < MF_END_COUNT; e++)
            mf_v3_scale(rig.ends[e], f.rig.ends[e], 0.001);
        expect_refused(&f, &rig, with_labels, "at the same place", "different units (mm vs m)?");
    }
    /* Left and right swapped: the labels tell; without them it is a rig. */
    const int sides[][2] = {{MF_JOINT_LEFT_SHOULDER, MF_JOINT_RIGHT_SHOULDER}, {MF_JOINT_LEFT_ELBOW, MF_JOINT_RIGHT_ELBOW},
                            {MF_JOINT_LEFT_HIP, MF_JOINT_RIGHT_HIP},           {MF_JOINT_LEFT_KNEE, MF_JOINT_RIGHT_KNEE}};
    const int end_sides[][2] = {{MF_END_LEFT_HAND, MF_END_RIGHT_HAND}, {MF_END_LEFT_FOOT, MF_END_RIGHT_FOOT}};
    rig = f.rig;
    for (int k = 0; k < 4; k++) {
        memcpy(rig.joints[sides[k][0]], f.rig.joints[sides[k][1]], sizeof rig.joints[0]);
        memcpy(rig.joints[sides[k][1]], f.rig.joints[sides[k][0]], sizeof rig.joints[0]);
    }
    for (int k = 0; k < 2; k++) {
        memcpy(rig.ends[end_sides[k][0]], f.rig.ends[end_sides[k][1]], sizeof rig.ends[0]);
        memcpy(rig.ends[end_sides[k][1]], f.rig.ends[end_sides[k][0]], sizeof rig.ends[0]);
    }
    expect_refused(&f, &rig, 1, "the labels' left_upper_arm lies at the rig's right_upper_arm (joint right_shoulder)",
                   "are left and right swapped");
    mf_reference_body *body = NULL;
    mf_error err;
    assert_int_equal(mf_reference_build_from_rig(f.volume, &rig, &body, &err), MF_OK);
    mf_reference_free(body);
    frame0_free(&f);
    /* Without names, the message still says what disagrees. */
    frame0_make(&f, MF_SYNTH_MOTION_DANCE, 24);
    rig = f.rig;
    rig.joints[MF_JOINT_NECK][0] = 1e3;
    mf_reference_source unnamed = {f.volume, f.mesh, &rig, NULL, 0, NULL, NULL, NULL};
    assert_int_equal(mf_reference_build(&unnamed, &body, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "frame 0 with the rig: rig: joint neck"));
    frame0_free(&f);
    /* Real rigs pass. */
    const mf_synth_motion motions[] = {MF_SYNTH_MOTION_ARMS, MF_SYNTH_MOTION_WALK, MF_SYNTH_MOTION_TURN,
                                       MF_SYNTH_MOTION_DANCE};
    for (int m = 0; m < 4; m++) {
        for (int resolution = 24; resolution <= 96; resolution += 72) {
            frame0_make(&f, motions[m], resolution);
            mf_reference_source source = {f.volume, f.mesh, &f.rig, f.labels, f.mesh->vertex_count, NULL, NULL, NULL};
            for (int with_labels = 0; with_labels < 2; with_labels++) {
                source.labels = with_labels ? f.labels : NULL;
                if (mf_reference_build(&source, &body, &err) != MF_OK)
                    fail_msg("motion %d at %d: %s", m, resolution, err.message);
                mf_reference_free(body);
            }
            frame0_free(&f);
        }
    }
}

/* Two points at the same distance from the query, in cells the search
 * visits in either order: the lower index wins both times (the documented
 * tie rule that keeps the segmentation independent of the visiting order). */
static void test_point_buckets_breaks_ties_by_the_lower_index(void **state)
{
    (void)state;
    const int32_t dims[3] = {16, 10, 10};
    const double query[3] = {7.5, 5.25, 5.5};
    for (int order = 0; order < 2; order++) {
        double points[6] = {4.5, 5.25, 5.5, 10.5, 5.25, 5.5}; /* 3 voxels left and right of the query */
        if (order) {
            points[0] = 10.5;
            points[3] = 4.5;
        }
        for (double cell = 1; cell <= 2; cell++) {
            mf__point_buckets grid;
            memset(&grid, 0, sizeof grid);
            assert_int_equal(mf__point_buckets_build(&grid, dims, cell, points, 2, NULL), MF_OK);
            double d2 = -1;
            assert_int_equal(mf__point_buckets_nearest(&grid, query, &d2), 0);
            assert_true(fabs(d2 - 9.0) < 1e-12);
            mf__point_buckets_free(&grid);
        }
    }
}

static void test_point_buckets_finds_the_nearest_point(void **state)
{
    (void)state;
    const int32_t dims[3] = {40, 25, 31};
    enum { POINTS = 700, QUERIES = 3000 };
    double *points = malloc(POINTS * 3 * sizeof *points);
    assert_non_null(points);
    uint64_t seed = 12345;
    for (int i = 0; i < POINTS * 3; i++) {
        seed = seed * 6364136223846793005ull + 1442695040888963407ull;
        /* Some points a little outside the volume too, and a duplicate pair. */
        points[i] = ((double)(seed >> 11) / 9007199254740992.0) * (dims[i % 3] + 6) - 3.5;
    }
    memcpy(points + 3 * 5, points + 3 * 9, 3 * sizeof *points);
    /* One grid rebuilt with several cell sizes and point counts reuses its arrays. */
    mf__point_buckets grid;
    memset(&grid, 0, sizeof grid);
    for (int round = 0; round < 6; round++) {
        int cell = 1 + round % 3;
        size_t count = round < 3 ? POINTS : POINTS / 2 + 10;
        mf_error err;
        assert_int_equal(mf__point_buckets_build(&grid, dims, cell, points, count, &err), MF_OK);
        for (int q = 0; q < QUERIES; q++) {
            double p[3];
            for (int a = 0; a < 3; a++) {
                seed = seed * 6364136223846793005ull + 1442695040888963407ull;
                p[a] = ((double)(seed >> 11) / 9007199254740992.0) * (dims[a] + 20) - 10;
            }
            if (q < 50)
                memcpy(p, points + 3 * 9, sizeof p); /* equidistant pair: the lower index wins */
            double best = DBL_MAX;
            size_t best_index = 0;
            for (size_t i = 0; i < count; i++) {
                const double *c = points + 3 * i;
                double d = (c[0] - p[0]) * (c[0] - p[0]) + (c[1] - p[1]) * (c[1] - p[1]) + (c[2] - p[2]) * (c[2] - p[2]);
                if (d < best) {
                    best = d;
                    best_index = i;
                }
            }
            double found_d2;
            size_t found = mf__point_buckets_nearest(&grid, p, &found_d2);
            assert_int_equal(found, best_index);
            assert_true(found_d2 == best);
        }
    }
    mf__point_buckets_free(&grid);
    mf__point_buckets empty;
    memset(&empty, 0, sizeof empty);
    mf_error err;
    assert_int_equal(mf__point_buckets_build(&empty, dims, 2, points, 0, &err), MF_OK);
    const double origin[3] = {0, 0, 0};
    assert_int_equal(mf__point_buckets_nearest(&empty, origin, NULL), SIZE_MAX);
    mf__point_buckets_free(&empty);
    free(points);
}

static void test_cesiumman_labels_and_bones(void **state)
{
    (void)state;
    const char *dir = mf_test_shared("cesiumman-walk/frames/frame_000.ply");
    MF_TEST_SKIP_UNLESS(dir != NULL);
    char mesh_path[2048], rig_path[2048], labels_path[2048];
    snprintf(mesh_path, sizeof mesh_path, "%s", dir);
    snprintf(rig_path, sizeof rig_path, "%s", mf_test_shared("cesiumman-walk/rig.json"));
    snprintf(labels_path, sizeof labels_path, "%s", mf_test_shared("cesiumman-walk/labels.txt"));
    mf_error err;
    mf_mesh *mesh = NULL;
    mf_rig rig;
    uint8_t *labels = NULL;
    size_t label_count = 0;
    assert_int_equal(mf_mesh_read(mesh_path, &mesh, NULL, &err), MF_OK);
    assert_int_equal(mf_rig_read(rig_path, &rig, &err), MF_OK);
    assert_int_equal(mf_labels_read(labels_path, &labels, &label_count, &err), MF_OK);
    float lo[3], hi[3];
    mf_mesh_compute_bounds(mesh, lo, hi);
    mf_grid grid;
    mf_volume *volume = NULL;
    assert_int_equal(mf_grid_fit(lo, hi, NULL, &grid, &err), MF_OK);
    assert_int_equal(mf_volume_build(mesh, &grid, NULL, &volume, &err), MF_OK);
    mf_reference_body *by_labels = NULL, *by_bones = NULL;
    assert_int_equal(mf_reference_build_from_labels(volume, mesh, labels, label_count, &rig, &by_labels, &err), MF_OK);
    assert_int_equal(mf_reference_build_from_rig(volume, &rig, &by_bones, &err), MF_OK);
    assert_body_is_frame0(by_labels, volume);
    assert_body_is_frame0(by_bones, volume);
    /* Both orders are by voxel index within a segment: compare voxel by voxel. */
    uint8_t *label_of = malloc(mf_grid_voxel_count(&grid));
    assert_non_null(label_of);
    for (size_t i = 0; i < by_labels->point_count; i++) {
        const float *p = by_labels->points + 3 * i;
        label_of[(size_t)p[0] + (size_t)grid.dims[0] * ((size_t)p[1] + (size_t)grid.dims[1] * (size_t)p[2])] =
            by_labels->labels[i];
    }
    size_t agree = 0;
    for (size_t i = 0; i < by_bones->point_count; i++) {
        const float *p = by_bones->points + 3 * i;
        agree += label_of[(size_t)p[0] + (size_t)grid.dims[0] * ((size_t)p[1] + (size_t)grid.dims[1] * (size_t)p[2])] ==
                 by_bones->labels[i];
    }
    double share = (double)agree / (double)by_bones->point_count;
    print_message("CesiumMan at 128: %zu voxels; nearest-bone labels agree with the manual labels on %.1f%%\n",
                  by_bones->point_count, 100 * share);
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        print_message("  %-16s labels %6zu  bones %6zu\n", mf_segment_name(s), mf_reference_segment_count(by_labels, s),
                      mf_reference_segment_count(by_bones, s));
    assert_true(share > 0.8);
    free(label_of);
    mf_reference_free(by_labels);
    mf_reference_free(by_bones);
    mf_volume_free(volume);
    free(labels);
    mf_mesh_free(mesh);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_labels_give_each_voxel_its_nearest_vertex_label),
        cmocka_unit_test(test_labels_and_bones_recover_the_true_segmentation),
        cmocka_unit_test(test_rig_outside_the_grid_is_refused),
        cmocka_unit_test(test_rig_that_does_not_fit_the_body_is_refused),
        cmocka_unit_test(test_a_segment_without_voxels_is_refused),
        cmocka_unit_test(test_label_count_must_match_the_vertices),
        cmocka_unit_test(test_point_buckets_finds_the_nearest_point),
        cmocka_unit_test(test_point_buckets_breaks_ties_by_the_lower_index),
        cmocka_unit_test(test_nearest_bone_tie_goes_to_the_parent),
        cmocka_unit_test(test_cesiumman_labels_and_bones),
    };
    return MF_TEST_RUN(tests);
}
