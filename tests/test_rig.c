/* Tests for the rig, labels and motion files (rig.c). */
#include "test_support.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/mathx.h"

static const char *const rig_text =
    "{\"format\":\"midframe-rig/1\",\"joints\":{\"torso_center\":[0,1,0],\"neck\":[0,1.5,0],"
    "\"left_shoulder\":[0.2,1.4,0],\"left_elbow\":[0.45,1.4,0],\"right_shoulder\":[-0.2,1.4,0],"
    "\"right_elbow\":[-0.45,1.4,0],\"left_hip\":[0.1,0.9,0],\"left_knee\":[0.1,0.5,0],"
    "\"right_hip\":[-0.1,0.9,0],\"right_knee\":[-0.1,0.5,0]},"
    "\"ends\":{\"head_top\":[0,1.7,0],\"left_hand\":[0.7,1.4,0.125]}}";

static void test_rig_reads_joints_and_optional_ends(void **state)
{
    (void)state;
    const char *dir = mf_test_make_tmpdir("rig");
    const char *path = mf_test_join(dir, "rig.json");
    mf_test_write_text(path, rig_text);
    mf_rig rig;
    mf_error err;
    assert_int_equal(mf_rig_read(path, &rig, &err), MF_OK);
    assert_true(rig.joints[MF_JOINT_LEFT_ELBOW][0] == 0.45);
    assert_true(rig.joints[MF_JOINT_NECK][1] == 1.5);
    assert_int_equal(rig.has_end[MF_END_HEAD_TOP], 1);
    assert_int_equal(rig.has_end[MF_END_LEFT_HAND], 1);
    assert_int_equal(rig.has_end[MF_END_RIGHT_HAND], 0);
    assert_true(rig.ends[MF_END_LEFT_HAND][2] == 0.125);

    /* Write and read back: 6 decimals, same ends. */
    const char *copy = mf_test_join(dir, "copy.json");
    rig.joints[MF_JOINT_LEFT_KNEE][2] = 0.1234564;
    assert_int_equal(mf_rig_write(copy, &rig, &err), MF_OK);
    mf_rig back;
    assert_int_equal(mf_rig_read(copy, &back, &err), MF_OK);
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        for (int a = 0; a < 3; a++)
            assert_true(fabs(back.joints[j][a] - rig.joints[j][a]) <= 5e-7);
    assert_memory_equal(back.has_end, rig.has_end, sizeof rig.has_end);
    assert_int_equal((int)mf_test_count_entries(dir), 2); /* no temporary file left behind */
}

static void expect_rig_error(const char *text, mf_status status, const char *fragment)
{
    const char *dir = mf_test_make_tmpdir("rigerr");
    const char *path = mf_test_join(dir, "bad.json");
    mf_test_write_text(path, text);
    mf_rig rig;
    mf_error err;
    assert_int_equal(mf_rig_read(path, &rig, &err), status);
    if (!strstr(err.message, fragment) || !strstr(err.message, "bad.json"))
        fail_msg("message \"%s\" lacks \"%s\" or the file name", err.message, fragment);
}

static void test_rig_errors_name_file_place_and_key(void **state)
{
    (void)state;
    char *text = strdup(rig_text);
    char *knee = strstr(text, "\"left_knee\"");
    memcpy(knee + 1, "left_kne_", 9);
    expect_rig_error(text, MF_ERROR_PARSE, "missing joint \"left_knee\"");
    free(text);
    expect_rig_error("{\"format\":\"midframe-rig/1\",\n \"joints\":{\"torso_center\":[0,1,]}}", MF_ERROR_PARSE,
                     "line 2");
    expect_rig_error("{\"format\":\"midframe-rig/1\",\"joints\":{\"torso_center\":[0,\"1\",0]}}", MF_ERROR_PARSE,
                     "joint \"torso_center\" is not an array of 3 numbers");
    expect_rig_error("{\"format\":\"midframe-rig/2\",\"joints\":{}}", MF_ERROR_PARSE, "midframe-rig/2");
    expect_rig_error("[1,2]", MF_ERROR_PARSE, "top level");
    mf_rig rig;
    mf_error err;
    assert_int_equal(mf_rig_read("/nonexistent/rig.json", &rig, &err), MF_ERROR_IO);
    assert_non_null(strstr(err.message, "/nonexistent/rig.json"));
}

static void test_labels_round_trip_and_errors(void **state)
{
    (void)state;
    const char *dir = mf_test_make_tmpdir("labels");
    const char *path = mf_test_join(dir, "labels.txt");
    uint8_t labels[23];
    for (size_t i = 0; i < sizeof labels; i++)
        labels[i] = (uint8_t)(i * 7 % 10);
    mf_error err;
    assert_int_equal(mf_labels_write(path, labels, sizeof labels, &err), MF_OK);
    uint8_t *back = NULL;
    size_t count = 0;
    assert_int_equal(mf_labels_read(path, &back, &count, &err), MF_OK);
    assert_int_equal(count, sizeof labels);
    assert_memory_equal(back, labels, sizeof labels);
    free(back);

    /* CRLF and a missing last newline are fine. */
    mf_test_write_text(path, "0\r\n9\r\n3");
    assert_int_equal(mf_labels_read(path, &back, &count, &err), MF_OK);
    assert_int_equal(count, 3);
    assert_int_equal(back[1], 9);
    free(back);

    const char *bad[][2] = {
        {"0\n1\n10\n", "line 3"}, {"0\n\n1\n", "line 2"}, {"4\nx\n", "line 2"}, {"-1\n", "line 1"}, {"", "no labels"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        mf_test_write_text(path, bad[i][0]);
        back = (uint8_t *)1;
        assert_int_equal(mf_labels_read(path, &back, &count, &err), MF_ERROR_PARSE);
        assert_null(back);
        if (!strstr(err.message, bad[i][1]) || !strstr(err.message, "labels.txt"))
            fail_msg("labels error \"%s\" lacks \"%s\"", err.message, bad[i][1]);
    }
}

static mf_motion *make_motion(mf_motion_kind kind, size_t frames)
{
    mf_motion *motion = NULL;
    assert_int_equal(mf_motion_create(frames, &motion, NULL), MF_OK);
    motion->kind = kind;
    motion->fps = 29.97;
    for (size_t f = 0; f < frames; f++) {
        mf_motion_frame *frame = &motion->frames[f];
        frame->index = (int32_t)(3 * f);
        frame->time = frame->index / motion->fps;
        for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
            mf_quat_from_euler_xyz(frame->pose.rotations[s], 0.1 * f, -0.05 * s, 0.02 * (double)(s + f));
            if (s == 3)
                for (int k = 0; k < 4; k++)
                    frame->pose.rotations[s][k] = -frame->pose.rotations[s][k]; /* same rotation, w < 0 */
            frame->cost[s] = 0.5 * s + (double)f;
            frame->inside_share[s] = s == 2 ? NAN : 0.01 * s;
        }
        mf_v3_set(frame->pose.translation, 0.01 * f, 0, -0.02 * f);
        for (int j = 0; j < MF_JOINT_COUNT; j++)
            mf_v3_set(frame->posed.joints[j], j + 0.25 * f, -(double)j, 0.5);
        for (int e = 0; e < MF_END_COUNT; e++) {
            frame->posed.has_end[e] = e != 2;
            mf_v3_set(frame->posed.ends[e], e, 1.0 / 3.0, 0);
        }
        frame->evaluations = 1000 + f;
        frame->milliseconds = 12.5 + f;
        frame->fit.cost = 0.25 + f;
        frame->fit.unexplained = 0.125 * f;
        frame->fit.typical_cost = f < 2 ? NAN : 0.5;
        frame->fit.typical_unexplained = f < 2 ? NAN : 0.0625;
        frame->fit.refit = f == 2;
        frame->fit.poor = f == 3;
    }
    return motion;
}

static void compare_motions(const mf_motion *a, const mf_motion *b, int with_diagnostics)
{
    assert_int_equal(a->kind, b->kind);
    assert_true(a->fps == b->fps);
    assert_int_equal(a->frame_count, b->frame_count);
    for (size_t f = 0; f < a->frame_count; f++) {
        const mf_motion_frame *x = &a->frames[f], *y = &b->frames[f];
        assert_true(fabs(x->time - y->time) <= 5e-7);
        for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
            double qx[4], qy[4];
            memcpy(qx, x->pose.rotations[s], sizeof qx);
            memcpy(qy, y->pose.rotations[s], sizeof qy);
            mf_quat_canonicalize(qx);
            assert_true(qy[0] >= 0);
            for (int k = 0; k < 4; k++)
                assert_true(fabs(qx[k] - qy[k]) <= 2e-6);
        }
        for (int j = 0; j < MF_JOINT_COUNT; j++)
            for (int k = 0; k < 3; k++)
                assert_true(fabs(x->posed.joints[j][k] - y->posed.joints[j][k]) <= 5e-7);
        assert_memory_equal(x->posed.has_end, y->posed.has_end, sizeof x->posed.has_end);
        for (int k = 0; k < 3; k++)
            assert_true(fabs(x->pose.translation[k] - y->pose.translation[k]) <= 5e-7);
        if (!with_diagnostics)
            continue;
        assert_int_equal(x->index, y->index);
        assert_int_equal(x->evaluations, y->evaluations);
        assert_true(fabs(x->milliseconds - y->milliseconds) <= 5e-4);
        const double fx[4] = {x->fit.cost, x->fit.unexplained, x->fit.typical_cost, x->fit.typical_unexplained};
        const double fy[4] = {y->fit.cost, y->fit.unexplained, y->fit.typical_cost, y->fit.typical_unexplained};
        for (int k = 0; k < 4; k++)
            assert_true(isnan(fx[k]) ? isnan(fy[k]) : fabs(fx[k] - fy[k]) <= 5e-7);
        assert_int_equal(x->fit.refit, y->fit.refit);
        assert_int_equal(x->fit.poor, y->fit.poor);
        for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
            assert_true(fabs(x->cost[s] - y->cost[s]) <= 5e-7);
            if (isnan(x->inside_share[s]))
                assert_true(isnan(y->inside_share[s]));
            else
                assert_true(fabs(x->inside_share[s] - y->inside_share[s]) <= 5e-7);
        }
    }
}

static void test_motion_round_trips_in_both_formats(void **state)
{
    (void)state;
    const char *dir = mf_test_make_tmpdir("motion");
    mf_error err;
    for (int kind = MF_MOTION_JOINTS; kind <= MF_MOTION_TRACKED; kind++) {
        mf_motion *motion = make_motion((mf_motion_kind)kind, 4);
        if (kind == MF_MOTION_JOINTS) {
            /* Joints files carry no translation: the reader derives it from torso_center. */
            for (size_t f = 0; f < motion->frame_count; f++)
                mf_v3_sub(motion->frames[f].pose.translation, motion->frames[f].posed.joints[0],
                          motion->frames[0].posed.joints[0]);
        }
        const char *path = mf_test_join(dir, kind == MF_MOTION_JOINTS ? "joints.json" : "motion.json");
        assert_int_equal(mf_motion_write(path, motion, &err), MF_OK);
        mf_motion *back = NULL;
        assert_int_equal(mf_motion_read(path, &back, &err), MF_OK);
        compare_motions(motion, back, kind == MF_MOTION_TRACKED);
        mf_motion_free(back);
        mf_motion_free(motion);
    }
    mf_motion_free(NULL);
    assert_int_equal((int)mf_test_count_entries(dir), 2);
}

/* A whole file as a NUL-terminated string (free()). */
static char *read_text(const char *path)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    size_t size = (size_t)ftell(f);
    rewind(f);
    char *text = calloc(size + 1, 1);
    assert_non_null(text);
    assert_int_equal(fread(text, 1, size, f), size);
    fclose(f);
    return text;
}

/* midframe-motion/1 files written before the fit record (issue 14, item 4)
 * still read, with no fit; a fit record of the wrong type is named. */
static void test_motion_without_a_fit_record_reads(void **state)
{
    (void)state;
    const char *dir = mf_test_make_tmpdir("motionfit");
    const char *path = mf_test_join(dir, "motion.json");
    mf_motion *motion = make_motion(MF_MOTION_TRACKED, 2);
    for (size_t f = 0; f < motion->frame_count; f++)
        motion->frames[f].fit.cost = NAN; /* never measured: no "fit" written */
    mf_error err;
    assert_int_equal(mf_motion_write(path, motion, &err), MF_OK);
    mf_motion_free(motion);
    char *text = read_text(path);
    assert_null(strstr(text, "\"fit\""));
    motion = NULL;
    assert_int_equal(mf_motion_read(path, &motion, &err), MF_OK);
    for (size_t f = 0; f < motion->frame_count; f++) {
        const mf_frame_fit *fit = &motion->frames[f].fit;
        assert_true(isnan(fit->cost) && isnan(fit->unexplained) && isnan(fit->typical_cost));
        assert_int_equal(fit->refit + fit->poor, 0);
    }
    mf_motion_free(motion);
    /* A fit whose flag is not a boolean. */
    char *ms = strstr(text, ",\"evaluations\"");
    assert_non_null(ms);
    size_t at = (size_t)(ms - text);
    const char *bad = ",\"fit\":{\"cost\":1,\"poor\":1}";
    char *broken = malloc(strlen(text) + strlen(bad) + 1);
    assert_non_null(broken);
    memcpy(broken, text, at);
    strcpy(broken + at, bad);
    strcat(broken, text + at);
    motion = (mf_motion *)1;
    assert_int_equal(mf_motion_read_memory(broken, strlen(broken), "m.json", &motion, &err), MF_ERROR_PARSE);
    assert_null(motion);
    if (!strstr(err.message, "m.json: frame 0: fit \"poor\" is not true or false"))
        fail_msg("message: %s", err.message);
    free(broken);
    free(text);
}

static void test_motion_errors_name_the_frame(void **state)
{
    (void)state;
    const char *dir = mf_test_make_tmpdir("motionerr");
    const char *path = mf_test_join(dir, "joints.json");
    mf_motion *motion = make_motion(MF_MOTION_JOINTS, 3);
    mf_error err;
    assert_int_equal(mf_motion_write(path, motion, &err), MF_OK);
    mf_motion_free(motion);
    char *text = read_text(path);
    /* Break frame 2's head rotation name. */
    char *line = strrchr(text, '{');
    while (line > text && line[-1] != '\n')
        line--;
    char *head = strstr(line, "\"head\"");
    assert_non_null(head);
    head[1] = 'H';
    mf_test_write_text(path, text);
    motion = (mf_motion *)1;
    assert_int_equal(mf_motion_read(path, &motion, &err), MF_ERROR_PARSE);
    assert_null(motion);
    if (!strstr(err.message, "frame 2") || !strstr(err.message, "missing rotation \"head\""))
        fail_msg("message: %s", err.message);
    free(text);
    mf_test_write_text(path, "{\"format\":\"midframe-joints/1\",\"fps\":24,\"frames\":[]}");
    assert_int_equal(mf_motion_read(path, &motion, &err), MF_ERROR_PARSE);
    assert_non_null(strstr(err.message, "frames"));
}

static void test_shared_cesiumman_files_read(void **state)
{
    (void)state;
    const char *found = mf_test_shared("cesiumman-walk/labels.txt");
    MF_TEST_SKIP_UNLESS(found);
    char labels_path[2048], rig_path[2048], joints_path[2048];
    snprintf(labels_path, sizeof labels_path, "%s", found);
    snprintf(rig_path, sizeof rig_path, "%s", mf_test_shared("cesiumman-walk/rig.json"));
    snprintf(joints_path, sizeof joints_path, "%s", mf_test_shared("cesiumman-walk/joints.json"));
    mf_error err;
    uint8_t *labels = NULL;
    size_t count = 0;
    assert_int_equal(mf_labels_read(labels_path, &labels, &count, &err), MF_OK);
    assert_int_equal(count, 2338);
    size_t per_segment[MF_SEGMENT_COUNT] = {0};
    for (size_t i = 0; i < count; i++)
        per_segment[labels[i]]++;
    assert_int_equal(per_segment[MF_SEGMENT_HEAD], 1392); /* README's table */
    assert_int_equal(per_segment[MF_SEGMENT_LEFT_SHIN], 179);
    free(labels);
    mf_rig rig;
    assert_int_equal(mf_rig_read(rig_path, &rig, &err), MF_OK);
    for (int e = 0; e < MF_END_COUNT; e++)
        assert_int_equal(rig.has_end[e], 1);
    mf_motion *motion = NULL;
    assert_int_equal(mf_motion_read(joints_path, &motion, &err), MF_OK);
    assert_int_equal(motion->kind, MF_MOTION_JOINTS);
    assert_true(motion->fps == 24);
    assert_int_equal(motion->frame_count, 48);
    assert_true(fabs(motion->frames[47].time - 47.0 / 24) < 1e-6);
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        for (int a = 0; a < 3; a++)
            assert_true(motion->frames[0].posed.joints[j][a] == rig.joints[j][a]);
    /* Writing it again gives the same text, byte for byte, as the shared file. */
    const char *dir = mf_test_make_tmpdir("cesium");
    const char *copy = mf_test_join(dir, "joints.json");
    assert_int_equal(mf_motion_write(copy, motion, &err), MF_OK);
    assert_true(mf_test_same_file(joints_path, copy));
    const char *rig_copy = mf_test_join(dir, "rig.json");
    assert_int_equal(mf_rig_write(rig_copy, &rig, &err), MF_OK);
    assert_true(mf_test_same_file(rig_path, rig_copy));
    mf_motion_free(motion);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rig_reads_joints_and_optional_ends),
        cmocka_unit_test(test_rig_errors_name_file_place_and_key),
        cmocka_unit_test(test_labels_round_trip_and_errors),
        cmocka_unit_test(test_motion_round_trips_in_both_formats),
        cmocka_unit_test(test_motion_without_a_fit_record_reads),
        cmocka_unit_test(test_motion_errors_name_the_frame),
        cmocka_unit_test(test_shared_cesiumman_files_read),
    };
    return MF_TEST_RUN(tests);
}
