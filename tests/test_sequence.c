/* Tests for the streaming driver (sequence.c): output names, the output
 * folder rules, and whole runs on the shared CesiumMan frames (skipped when
 * ../shared/data is absent): frames at input times are the inputs, mid-frames
 * keep the earlier input's triangles and colours, progress and interruption.
 * On a small synthetic clip (made by `midframe synth`): a frame that becomes
 * unreadable during the run, the cancel poll, and a frame in other units. */
#include "test_support.h"

#include <dirent.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static void test_frame_names(void **state)
{
    (void)state;
    char name[64];
    assert_int_equal(mf_sequence_frame_name(12, MF_MESH_FORMAT_AUTO, name, sizeof name), 16);
    assert_string_equal(name, "frame_000012.ply");
    mf_sequence_frame_name(1234567, MF_MESH_FORMAT_OBJ, name, sizeof name);
    assert_string_equal(name, "frame_1234567.obj");
    mf_sequence_frame_name(0, MF_MESH_FORMAT_OFF, name, sizeof name);
    assert_string_equal(name, "frame_000000.off");
    mf_sequence_frame_name(3, MF_MESH_FORMAT_PLY_ASCII, name, sizeof name);
    assert_string_equal(name, "frame_000003.ply");
    assert_string_equal(mf_sequence_stage_name(MF_STAGE_TRACK), "track");
    /* A zero options struct is taken literally (a rate of 0/0) and refused before any file is touched. */
    mf_sequence_options zero;
    memset(&zero, 0, sizeof zero);
    const char *inputs[1] = {"no-such-frame.ply"};
    mf_rig rig;
    memset(&rig, 0, sizeof rig);
    mf_error err;
    assert_int_equal(mf_sequence_run(inputs, 1, &rig, NULL, 0, "no-such-folder", &zero, NULL, &err),
                     MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "rate"));
}

static void test_output_folder_rules(void **state)
{
    (void)state;
    const char *tmp = mf_test_make_tmpdir("sequence-out");
    char dir[1024], input_dir[1024], input[1100], missing[1100], plain_file[1100];
    snprintf(dir, sizeof dir, "%s/out", tmp);
    snprintf(input_dir, sizeof input_dir, "%s/in", tmp);
    snprintf(input, sizeof input, "%s/in/a.ply", tmp);
    snprintf(missing, sizeof missing, "%s/not-yet", tmp);
    snprintf(plain_file, sizeof plain_file, "%s/file.txt", tmp);
    assert_int_equal(mkdir(dir, 0755), 0);
    assert_int_equal(mkdir(input_dir, 0755), 0);
    mf_test_write_text(input, "ply\n");
    mf_test_write_text(plain_file, "x\n");
    const char *inputs[1] = {input};
    mf_error err;

    assert_int_equal(mf_sequence_check_output(missing, inputs, 1, 0, &err), MF_OK);
    assert_int_equal(mf_sequence_check_output(dir, inputs, 1, 0, &err), MF_OK);
    /* Files that are not ours do not block. */
    mf_test_write_text(mf_test_join(dir, "notes.txt"), "keep\n");
    mf_test_write_text(mf_test_join(dir, "frame_12.png"), "keep\n");
    assert_int_equal(mf_sequence_check_output(dir, inputs, 1, 0, &err), MF_OK);
    /* An earlier run's frame or motion file does, unless forced. */
    mf_test_write_text(mf_test_join(dir, "frame_000004.obj"), "v 0 0 0\n");
    assert_int_equal(mf_sequence_check_output(dir, inputs, 1, 0, &err), MF_ERROR_IO);
    assert_non_null(strstr(err.message, "frame_000004.obj"));
    assert_non_null(strstr(err.message, "--force"));
    assert_int_equal(mf_sequence_check_output(dir, inputs, 1, 1, &err), MF_OK);
    remove(mf_test_join(dir, "frame_000004.obj"));
    mf_test_write_text(mf_test_join(dir, "motion.json"), "{}\n");
    assert_int_equal(mf_sequence_check_output(dir, inputs, 1, 0, &err), MF_ERROR_IO);
    /* The inputs' own folder never, not even forced, and by any name. */
    assert_int_equal(mf_sequence_check_output(input_dir, inputs, 1, 1, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "a.ply"));
    char other_name[1100];
    snprintf(other_name, sizeof other_name, "%s/in/../in", tmp);
    assert_int_equal(mf_sequence_check_output(other_name, inputs, 1, 1, &err), MF_ERROR_INVALID);
    /* A file where the folder should be. */
    assert_int_equal(mf_sequence_check_output(plain_file, inputs, 1, 1, &err), MF_ERROR_INVALID);
}

/* ------------------------------------------------- runs on CesiumMan */

#define CESIUM_INPUTS 4 /* frames 0, 3, 6, 9 */

typedef struct cesium_fixture {
    char paths[CESIUM_INPUTS][1024];
    const char *inputs[CESIUM_INPUTS];
    mf_rig rest;
    uint8_t *labels;
    size_t label_count;
} cesium_fixture;

static int load_cesium(cesium_fixture *f)
{
    const char *rig = mf_test_shared("cesiumman-walk/rig.json");
    const char *labels = rig ? mf_test_shared("cesiumman-walk/labels.txt") : NULL;
    if (!labels)
        return 0;
    assert_int_equal(mf_labels_read(labels, &f->labels, &f->label_count, NULL), MF_OK);
    rig = mf_test_shared("cesiumman-walk/rig.json");
    assert_int_equal(mf_rig_read(rig, &f->rest, NULL), MF_OK);
    for (int i = 0; i < CESIUM_INPUTS; i++) {
        char name[64];
        snprintf(name, sizeof name, "cesiumman-walk/frames/frame_%03d.ply", 3 * i);
        const char *path = mf_test_shared(name);
        if (!path)
            return 0;
        snprintf(f->paths[i], sizeof f->paths[i], "%s", path);
        f->inputs[i] = f->paths[i];
    }
    return 1;
}

static mf_mesh *read_output(const char *dir, uint64_t index)
{
    char name[64];
    mf_sequence_frame_name(index, MF_MESH_FORMAT_PLY, name, sizeof name);
    mf_mesh *mesh = NULL;
    mf_error err;
    if (mf_mesh_read(mf_test_join(dir, name), &mesh, NULL, &err) != MF_OK)
        fail_msg("%s", err.message);
    return mesh;
}

typedef struct progress_log {
    size_t calls;
    size_t last_done;
    uint64_t last_written;
    size_t stop_after; /* 0: never */
} progress_log;

static int record_progress(void *user, const mf_sequence_progress *p)
{
    progress_log *log = user;
    log->calls++;
    assert_int_equal(p->inputs_done, log->last_done + 1);
    assert_true(p->outputs_written >= log->last_written);
    assert_non_null(p->frame);
    assert_int_equal(p->frame->index, (int32_t)p->inputs_done - 1);
    log->last_done = p->inputs_done;
    log->last_written = p->outputs_written;
    return log->stop_after && p->inputs_done >= log->stop_after;
}

static void small_run_options(mf_sequence_options *options)
{
    mf_sequence_options_default(options);
    options->grid.resolution = 64;
    options->track.threads = 1;
}

static size_t count_entries(const char *dir, const char *prefix)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    size_t count = 0;
    struct dirent *entry;
    while ((entry = readdir(d)) != NULL)
        count += strncmp(entry->d_name, prefix, strlen(prefix)) == 0;
    closedir(d);
    return count;
}

/* Hidden entries other than ".", "..", the run marker and the checkpoint: temporaries. */
static size_t count_temporaries(const char *dir)
{
    return count_entries(dir, ".") - 2 - count_entries(dir, ".midframe-run.json") -
           count_entries(dir, ".midframe-checkpoint");
}

/* The small run below, scored against the true frames (2,000 samples):
 * every mid-frame's Chamfer (worst 0.00358 measured, output 1) and their sum
 * over the repeated inputs' (0.220 measured), limits about 1.5x those. */
#define MIDFRAME_CHAMFER_LIMIT 0.0054
#define MIDFRAME_RATIO_LIMIT 0.33

static void test_run_writes_inputs_and_midframes(void **state)
{
    (void)state;
    cesium_fixture f;
    memset(&f, 0, sizeof f);
    MF_TEST_SKIP_UNLESS(load_cesium(&f));
    const char *tmp = mf_test_make_tmpdir("sequence-run");
    char out[1100];
    snprintf(out, sizeof out, "%s/out", tmp);
    mf_sequence_options options;
    small_run_options(&options);
    options.color = MF_COLOR_KEEP; /* the paper's: mid-frames carry t1's colours */
    progress_log log = {0, 0, 0, 0};
    options.progress = record_progress;
    options.progress_user = &log;
    mf_sequence_summary summary;
    mf_error err;
    mf_status status = mf_sequence_run(f.inputs, CESIUM_INPUTS, &f.rest, f.labels, f.label_count, out, &options,
                                       &summary, &err);
    if (status != MF_OK)
        fail_msg("%s", err.message);
    assert_int_equal(summary.output_count, 3 * (CESIUM_INPUTS - 1) + 1);
    assert_int_equal(log.calls, CESIUM_INPUTS);
    assert_int_equal(log.last_written, summary.output_count);
    assert_true(summary.reference_points > 1000);
    assert_int_equal(count_entries(out, "frame_"), summary.output_count);
    assert_int_equal(count_temporaries(out), 0);

    double midframe_sum = 0, repeat_sum = 0;
    for (uint64_t k = 0; k < summary.output_count; k++) {
        mf_mesh *frame = read_output(out, k);
        mf_mesh *source = NULL;
        assert_int_equal(mf_mesh_read(f.inputs[k / 3], &source, NULL, NULL), MF_OK);
        assert_int_equal(frame->vertex_count, source->vertex_count);
        assert_int_equal(frame->triangle_count, source->triangle_count);
        assert_memory_equal(frame->triangles, source->triangles, 3 * sizeof(uint32_t) * source->triangle_count);
        assert_memory_equal(frame->colors, source->colors, 3 * (size_t)source->vertex_count);
        if (k % 3 == 0) {
            assert_memory_equal(frame->positions, source->positions, 3 * sizeof(float) * source->vertex_count);
        } else {
            /* A mid-frame is close to the true frame at its time (CesiumMan's
             * frame k: inputs every 3rd), far closer than the earlier input. */
            char name[64];
            snprintf(name, sizeof name, "cesiumman-walk/frames/frame_%03d.ply", (int)k);
            mf_mesh *truth = NULL;
            assert_int_equal(mf_mesh_read(mf_test_shared(name), &truth, NULL, NULL), MF_OK);
            mf_metrics_options metrics = {2000, 1};
            mf_surface_distance mid, repeat;
            assert_int_equal(mf_surface_compare(frame, truth, &metrics, &mid, NULL), MF_OK);
            assert_int_equal(mf_surface_compare(source, truth, &metrics, &repeat, NULL), MF_OK);
            print_message("output %d: chamfer to the truth %.5f, the repeated input's %.5f\n", (int)k, mid.chamfer,
                          repeat.chamfer);
            assert_true(mid.chamfer <= MIDFRAME_CHAMFER_LIMIT);
            midframe_sum += mid.chamfer;
            repeat_sum += repeat.chamfer;
            mf_mesh_free(truth);
        }
        mf_mesh_free(frame);
        mf_mesh_free(source);
    }
    print_message("mid-frames over repeated inputs: chamfer ratio %.3f\n", midframe_sum / repeat_sum);
    assert_true(midframe_sum <= MIDFRAME_RATIO_LIMIT * repeat_sum);
    mf_motion *motion = NULL;
    assert_int_equal(mf_motion_read(mf_test_join(out, "motion.json"), &motion, &err), MF_OK);
    assert_int_equal(motion->frame_count, CESIUM_INPUTS);
    assert_true(fabs(motion->fps - 8.0) < 1e-9);
    mf_motion_free(motion);

    /* A second run into the same folder is refused and changes nothing ... */
    struct stat before, after;
    assert_int_equal(stat(mf_test_join(out, "frame_000001.ply"), &before), 0);
    options.progress = NULL;
    status = mf_sequence_run(f.inputs, CESIUM_INPUTS, &f.rest, f.labels, f.label_count, out, &options, &summary,
                             &err);
    assert_int_equal(status, MF_ERROR_IO);
    assert_true(summary.failed_writing);
    assert_int_equal(stat(mf_test_join(out, "frame_000001.ply"), &after), 0);
    assert_int_equal(before.st_ino, after.st_ino);
    /* ... unless forced; a shorter forced run removes the longer run's extra frames. */
    options.force = 1;
    status = mf_sequence_run(f.inputs, 2, &f.rest, f.labels, f.label_count, out, &options, &summary, &err);
    if (status != MF_OK)
        fail_msg("%s", err.message);
    assert_int_equal(summary.output_count, 4);
    assert_int_equal(count_entries(out, "frame_"), 4);
    free(f.labels);
}

static void test_refined_run_is_thread_independent_and_blends_colours(void **state)
{
    (void)state;
    cesium_fixture f;
    memset(&f, 0, sizeof f);
    MF_TEST_SKIP_UNLESS(load_cesium(&f));
    const char *tmp = mf_test_make_tmpdir("sequence-refine");
    char out[2][1100];
    mf_sequence_summary summary[2];
    for (int run = 0; run < 2; run++) {
        snprintf(out[run], sizeof out[run], "%s/threads%d", tmp, run + 1);
        mf_sequence_options options;
        small_run_options(&options); /* the defaults: refinement on, colours blended */
        options.track.threads = run + 1;
        options.measure_endpoints = 1;
        omp_set_num_threads(run + 1);
        mf_error err;
        if (mf_sequence_run(f.inputs, 3, &f.rest, f.labels, f.label_count, out[run], &options, &summary[run], &err) !=
            MF_OK)
            fail_msg("%s", err.message);
    }
    omp_set_num_threads(1);
    assert_int_equal(summary[0].output_count, 7);
    for (uint64_t k = 0; k < summary[0].output_count; k++) {
        char name[64], a[1200], b[1200];
        mf_sequence_frame_name(k, MF_MESH_FORMAT_PLY, name, sizeof name);
        snprintf(a, sizeof a, "%s/%s", out[0], name);
        snprintf(b, sizeof b, "%s/%s", out[1], name);
        assert_true(mf_test_same_file(a, b));
    }
    /* motion.json also holds each frame's tracking time: compare the poses. */
    mf_motion *motions[2];
    for (int run = 0; run < 2; run++)
        assert_int_equal(mf_motion_read(mf_test_join(out[run], "motion.json"), &motions[run], NULL), MF_OK);
    for (size_t i = 0; i < motions[0]->frame_count; i++)
        assert_memory_equal(&motions[0]->frames[i].pose, &motions[1]->frames[i].pose, sizeof(mf_pose));
    mf_motion_free(motions[0]);
    mf_motion_free(motions[1]);
    /* The mid-frames arrive on the next input: the s = 1 mesh is much nearer to it. */
    assert_true(summary[0].endpoint_chamfer_before > 0);
    assert_true(summary[0].endpoint_chamfer_after < 0.6 * summary[0].endpoint_chamfer_before);
    assert_true(summary[0].stage_ms[MF_STAGE_REFINE] > 0);
    /* Colours go linearly from t1's (s = 0) towards t2's: the change at
     * s = 2/3 is twice the change at s = 1/3, to rounding. */
    mf_mesh *input = read_output(out[0], 0), *third = read_output(out[0], 1), *two_thirds = read_output(out[0], 2);
    size_t changed = 0;
    for (size_t i = 0; i < 3 * (size_t)input->vertex_count; i++) {
        int first = third->colors[i] - input->colors[i], second = two_thirds->colors[i] - input->colors[i];
        assert_true(abs(second - 2 * first) <= 2);
        changed += first != 0;
    }
    assert_true(changed > input->vertex_count / 10);
    mf_mesh_free(input);
    mf_mesh_free(third);
    mf_mesh_free(two_thirds);
    free(f.labels);
}

static void test_run_with_fps_ratio_and_rig_only(void **state)
{
    (void)state;
    cesium_fixture f;
    memset(&f, 0, sizeof f);
    MF_TEST_SKIP_UNLESS(load_cesium(&f));
    const char *tmp = mf_test_make_tmpdir("sequence-fps");
    char out[1100];
    snprintf(out, sizeof out, "%s/out", tmp);
    mf_sequence_options options;
    small_run_options(&options);
    options.interpolate.mode = MF_INTERP_LINEAR;
    options.blend_voxels = 0;
    options.format = MF_MESH_FORMAT_OBJ;
    options.fps_in = 2;
    assert_int_equal(mf_rate_from_fps(2, 5, &options.rate, NULL), MF_OK);
    mf_sequence_summary summary;
    mf_error err;
    /* No labels: frame 0 is segmented from the rig's bones. */
    mf_status status = mf_sequence_run(f.inputs, 3, &f.rest, NULL, 0, out, &options, &summary, &err);
    if (status != MF_OK)
        fail_msg("%s", err.message);
    /* Times 0, 0.4, 0.8, 1.2, 1.6, 2.0 in input frames. */
    assert_int_equal(summary.output_count, 6);
    char name[64];
    mf_sequence_frame_name(5, MF_MESH_FORMAT_OBJ, name, sizeof name);
    mf_mesh *last = NULL, *source = NULL;
    assert_int_equal(mf_mesh_read(mf_test_join(out, name), &last, NULL, &err), MF_OK);
    assert_int_equal(mf_mesh_read(f.inputs[2], &source, NULL, &err), MF_OK);
    assert_int_equal(last->vertex_count, source->vertex_count);
    for (uint32_t i = 0; i < 3 * source->vertex_count; i++)
        assert_true(fabsf(last->positions[i] - source->positions[i]) <= 1e-6f * (1 + fabsf(source->positions[i])));
    mf_mesh_free(last);
    mf_mesh_free(source);
    free(f.labels);
}

static void test_run_stops_when_asked_and_refuses_bad_input(void **state)
{
    (void)state;
    cesium_fixture f;
    memset(&f, 0, sizeof f);
    MF_TEST_SKIP_UNLESS(load_cesium(&f));
    const char *tmp = mf_test_make_tmpdir("sequence-stop");
    char out[1100];
    snprintf(out, sizeof out, "%s/out", tmp);
    mf_sequence_options options;
    small_run_options(&options);
    progress_log log = {0, 0, 0, 2};
    options.progress = record_progress;
    options.progress_user = &log;
    mf_sequence_summary summary;
    mf_error err;
    mf_status status = mf_sequence_run(f.inputs, CESIUM_INPUTS, &f.rest, f.labels, f.label_count, out, &options,
                                       &summary, &err);
    assert_int_equal(status, MF_ERROR_INTERRUPTED);
    assert_int_equal(log.calls, 2);
    assert_int_equal(count_entries(out, "frame_"), summary.output_count);
    assert_int_equal(count_temporaries(out), 0);

    /* Labels for another mesh. */
    options.progress = NULL;
    options.force = 1;
    status = mf_sequence_run(f.inputs, 2, &f.rest, f.labels, f.label_count - 1, out, &options, &summary, &err);
    assert_int_equal(status, MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "frame_000.ply"));
    assert_false(summary.failed_writing);
    /* A missing frame is named. */
    const char *broken[2] = {f.inputs[0], "/nonexistent/frame.ply"};
    status = mf_sequence_run(broken, 2, &f.rest, f.labels, f.label_count, out, &options, &summary, &err);
    assert_int_equal(status, MF_ERROR_IO);
    assert_non_null(strstr(err.message, "/nonexistent/frame.ply"));
    assert_int_equal(mf_sequence_run(f.inputs, 0, &f.rest, NULL, 0, out, &options, &summary, &err),
                     MF_ERROR_INVALID);
    free(f.labels);
}

/* ------------------------------------- failures on a synthetic clip */

#define SYNTH_FRAMES 6

typedef struct synth_fixture {
    char dir[1024];
    char paths[SYNTH_FRAMES][1100];
    const char *inputs[SYNTH_FRAMES];
    mf_rig rest;
    uint8_t *labels;
    size_t label_count;
} synth_fixture;

static void make_synth(synth_fixture *f, const char *tag)
{
    memset(f, 0, sizeof *f);
    snprintf(f->dir, sizeof f->dir, "%s", mf_test_make_tmpdir(tag));
    /* What `midframe synth --motion walk --frames 6 --resolution 40` writes. */
    mf_synth_options synth_options;
    mf_synth_options_default(&synth_options);
    synth_options.motion = MF_SYNTH_MOTION_WALK;
    synth_options.frames = SYNTH_FRAMES;
    synth_options.resolution = 40;
    mf_synth *synth = NULL;
    assert_int_equal(mf_synth_create(&synth_options, &synth, NULL), MF_OK);
    char seq[1100];
    snprintf(seq, sizeof seq, "%s/seq", f->dir);
    assert_int_equal(mf_synth_write(synth, seq, NULL, NULL, NULL), MF_OK);
    mf_synth_free(synth);
    for (int i = 0; i < SYNTH_FRAMES; i++) {
        snprintf(f->paths[i], sizeof f->paths[i], "%s/seq/frame_%04d.ply", f->dir, i);
        f->inputs[i] = f->paths[i];
    }
    char path[1100];
    snprintf(path, sizeof path, "%s/seq/rig.json", f->dir);
    assert_int_equal(mf_rig_read(path, &f->rest, NULL), MF_OK);
    snprintf(path, sizeof path, "%s/seq/labels.txt", f->dir);
    assert_int_equal(mf_labels_read(path, &f->labels, &f->label_count, NULL), MF_OK);
}

static void synth_options(mf_sequence_options *options)
{
    mf_sequence_options_default(options);
    options->grid.resolution = 40;
    options->track.threads = 1;
}

static int file_exists(const char *path)
{
    struct stat info;
    return stat(path, &info) == 0;
}

/* The folder holds exactly output frames 0 .. count - 1, each readable, and
 * nothing else of ours: no motion.json, no temporary file. */
static void assert_complete_prefix(const char *dir, uint64_t count)
{
    assert_int_equal(count_entries(dir, "frame_"), count);
    assert_int_equal(count_temporaries(dir), 0);
    assert_false(file_exists(mf_test_join(dir, "motion.json")));
    for (uint64_t k = 0; k < count; k++)
        mf_mesh_free(read_output(dir, k));
}

typedef struct corrupt_plan {
    size_t after_inputs; /* corrupt once this many inputs are done */
    const char *victim;
} corrupt_plan;

static int corrupt_later_frame(void *user, const mf_sequence_progress *p)
{
    const corrupt_plan *plan = user;
    if (p->inputs_done == plan->after_inputs)
        mf_test_write_text(plan->victim, "ply\nformat binary_little_endian 1.0\nelement vertex 8\n");
    return 0;
}

static void test_run_frame_unreadable_mid_run_leaves_complete_outputs(void **state)
{
    (void)state;
    synth_fixture f;
    make_synth(&f, "sequence-midfail");
    char out[1100], pristine[1100];
    snprintf(out, sizeof out, "%s/out", f.dir);
    snprintf(pristine, sizeof pristine, "%s/pristine.ply", f.dir);
    mf_test_copy_file(f.inputs[4], pristine);
    mf_sequence_options options;
    synth_options(&options);
    /* The bounds pass has read frame 4; it breaks once two frames are tracked. */
    corrupt_plan plan = {2, f.inputs[4]};
    options.progress = corrupt_later_frame;
    options.progress_user = &plan;
    mf_sequence_summary summary;
    mf_error err;
    mf_status status = mf_sequence_run(f.inputs, SYNTH_FRAMES, &f.rest, f.labels, f.label_count, out, &options,
                                       &summary, &err);
    assert_int_equal(status, MF_ERROR_PARSE);
    assert_non_null(strstr(err.message, f.inputs[4]));
    assert_non_null(strstr(err.message, "line"));
    assert_false(summary.failed_writing);
    /* The pairs before frame 4, at 3x: 4 pairs would be 12; pair (3, 4) never came. */
    assert_int_equal(summary.output_count, 9);
    assert_complete_prefix(out, 9);

    /* A complete forced run, then a forced run that fails: the earlier run's
     * motion.json and its frames beyond the new run's go. */
    mf_test_copy_file(pristine, f.inputs[4]);
    options.force = 1;
    options.progress = NULL;
    status = mf_sequence_run(f.inputs, SYNTH_FRAMES, &f.rest, f.labels, f.label_count, out, &options, &summary,
                             &err);
    if (status != MF_OK)
        fail_msg("%s", err.message);
    assert_int_equal(summary.output_count, 3 * (SYNTH_FRAMES - 1) + 1);
    assert_true(file_exists(mf_test_join(out, "motion.json")));
    options.progress = corrupt_later_frame;
    status = mf_sequence_run(f.inputs, SYNTH_FRAMES, &f.rest, f.labels, f.label_count, out, &options, &summary,
                             &err);
    assert_int_equal(status, MF_ERROR_PARSE);
    assert_int_equal(summary.output_count, 9);
    assert_complete_prefix(out, 9);
    free(f.labels);
}

/* A run stopped after 4 inputs (checkpoints every 2: the last one after
 * input 1, since the stop comes before input 3's) and resumed writes the
 * files of an uninterrupted run, byte for byte; a resume with another
 * option, or of a complete run, is refused. */
static void test_run_resumes_from_its_checkpoint_byte_for_byte(void **state)
{
    (void)state;
    synth_fixture f;
    make_synth(&f, "sequence-resume");
    char full[1100], part[1100];
    snprintf(full, sizeof full, "%s/full", f.dir);
    snprintf(part, sizeof part, "%s/part", f.dir);
    mf_sequence_options options;
    synth_options(&options);
    options.checkpoint_every = 2;
    mf_sequence_summary summary;
    mf_error err;
    if (mf_sequence_run(f.inputs, SYNTH_FRAMES, &f.rest, f.labels, f.label_count, full, &options, &summary, &err) !=
        MF_OK)
        fail_msg("%s", err.message);
    uint64_t outputs = summary.output_count;
    progress_log log = {0, 0, 0, 4};
    options.progress = record_progress;
    options.progress_user = &log;
    assert_int_equal(mf_sequence_run(f.inputs, SYNTH_FRAMES, &f.rest, f.labels, f.label_count, part, &options,
                                     &summary, &err), MF_ERROR_INTERRUPTED);
    assert_true(file_exists(mf_test_join(part, ".midframe-checkpoint")));
    options.progress = NULL;
    options.resume = 1;
    options.interpolate.mode = MF_INTERP_LINEAR;
    assert_int_equal(mf_sequence_run(f.inputs, SYNTH_FRAMES, &f.rest, f.labels, f.label_count, part, &options,
                                     &summary, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "option.interp"));
    options.interpolate.mode = MF_INTERP_RIGID;
    if (mf_sequence_run(f.inputs, SYNTH_FRAMES, &f.rest, f.labels, f.label_count, part, &options, &summary, &err) !=
        MF_OK)
        fail_msg("%s", err.message);
    assert_int_equal(summary.resumed_inputs, 2);
    assert_int_equal(summary.output_count, outputs);
    assert_int_equal(count_entries(part, "frame_"), outputs);
    for (uint64_t k = 0; k < outputs; k++) {
        char name[64];
        mf_sequence_frame_name(k, MF_MESH_FORMAT_PLY, name, sizeof name);
        char a[1200];
        snprintf(a, sizeof a, "%s/%s", full, name);
        assert_true(mf_test_same_file(a, mf_test_join(part, name)));
    }
    char a[1200];
    snprintf(a, sizeof a, "%s/motion.json", full);
    assert_true(mf_test_same_file(a, mf_test_join(part, "motion.json")));
    assert_false(file_exists(mf_test_join(part, ".midframe-checkpoint")));
    assert_int_equal(count_temporaries(part), 0);
    assert_int_equal(mf_sequence_run(f.inputs, SYNTH_FRAMES, &f.rest, f.labels, f.label_count, part, &options,
                                     &summary, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "nothing to resume"));
    free(f.labels);
}

typedef struct cancel_counter {
    size_t polls;
    size_t stop_at; /* return non-zero from this poll on; 0: never */
} cancel_counter;

static int count_polls(void *user)
{
    cancel_counter *counter = user;
    counter->polls++;
    return counter->stop_at && counter->polls >= counter->stop_at;
}

static void test_run_cancel_poll_stops_between_steps(void **state)
{
    (void)state;
    synth_fixture f;
    make_synth(&f, "sequence-cancel");
    char out[1100];
    mf_sequence_options options;
    synth_options(&options);
    cancel_counter counter = {0, 0};
    options.cancel = count_polls;
    options.cancel_user = &counter;
    mf_sequence_summary summary;
    mf_error err;
    snprintf(out, sizeof out, "%s/full", f.dir);
    if (mf_sequence_run(f.inputs, SYNTH_FRAMES, &f.rest, f.labels, f.label_count, out, &options, &summary, &err) !=
        MF_OK)
        fail_msg("%s", err.message);
    /* Each frame of the bounds pass, 4 stages a frame, and each output frame. */
    assert_int_equal(counter.polls, SYNTH_FRAMES + 4 * SYNTH_FRAMES + summary.output_count);

    /* Stopped at the first poll: nothing read further, no folder made. */
    counter = (cancel_counter){0, 1};
    snprintf(out, sizeof out, "%s/first", f.dir);
    assert_int_equal(mf_sequence_run(f.inputs, SYNTH_FRAMES, &f.rest, f.labels, f.label_count, out, &options,
                                     &summary, &err),
                     MF_ERROR_INTERRUPTED);
    assert_int_equal(counter.polls, 1);
    assert_false(file_exists(out));
    assert_non_null(strstr(err.message, "stopped after 0 of 6 input frames"));

    /* Stopped half-way: the frames written so far are whole, the run ends at once. */
    size_t total = SYNTH_FRAMES + 4 * SYNTH_FRAMES + 16;
    counter = (cancel_counter){0, total / 2};
    snprintf(out, sizeof out, "%s/half", f.dir);
    assert_int_equal(mf_sequence_run(f.inputs, SYNTH_FRAMES, &f.rest, f.labels, f.label_count, out, &options,
                                     &summary, &err),
                     MF_ERROR_INTERRUPTED);
    assert_int_equal(counter.polls, total / 2);
    /* The polls come in a fixed order: 3 outputs before poll total / 2 (was: 1 to 15). */
    assert_int_equal(summary.output_count, 3);
    assert_complete_prefix(out, summary.output_count);
    /* ... and equal to the complete run's. */
    char full[1100];
    snprintf(full, sizeof full, "%s/full", f.dir);
    for (uint64_t k = 0; k < summary.output_count; k++) {
        char name[64], a[1200], b[1200];
        mf_sequence_frame_name(k, MF_MESH_FORMAT_PLY, name, sizeof name);
        snprintf(a, sizeof a, "%s/%s", out, name);
        snprintf(b, sizeof b, "%s/%s", full, name);
        assert_true(mf_test_same_file(a, b));
    }
    free(f.labels);
}

/* A frame in other units, and a frame without triangles, are refused by name. */
static void test_run_refuses_a_frame_in_other_units(void **state)
{
    (void)state;
    synth_fixture f;
    make_synth(&f, "sequence-units");
    mf_mesh *mesh = NULL;
    assert_int_equal(mf_mesh_read(f.inputs[3], &mesh, NULL, NULL), MF_OK);
    for (size_t i = 0; i < 3 * (size_t)mesh->vertex_count; i++)
        mesh->positions[i] *= 1000.0f;
    char millimetres[1100];
    snprintf(millimetres, sizeof millimetres, "%s/seq/frame_0003_mm.ply", f.dir);
    assert_int_equal(mf_mesh_write(millimetres, mesh, NULL, NULL), MF_OK);
    mf_mesh_free(mesh);
    f.inputs[3] = millimetres;
    char out[1100];
    snprintf(out, sizeof out, "%s/out", f.dir);
    mf_sequence_options options;
    synth_options(&options);
    mf_error err;
    mf_sequence_summary summary;
    assert_int_equal(mf_sequence_run(f.inputs, SYNTH_FRAMES, &f.rest, f.labels, f.label_count, out, &options,
                                     &summary, &err),
                     MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, millimetres));
    assert_non_null(strstr(err.message, "different units"));
    assert_false(file_exists(out));
    /* A frame of points without triangles is refused by name before anything runs. */
    char points_only[1100];
    snprintf(points_only, sizeof points_only, "%s/seq/points.off", f.dir);
    mf_test_write_text(points_only, "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n");
    f.inputs[3] = points_only;
    assert_int_equal(mf_sequence_run(f.inputs, SYNTH_FRAMES, &f.rest, f.labels, f.label_count, out, &options,
                                     &summary, &err),
                     MF_ERROR_INVALID);
    char expected[1200];
    snprintf(expected, sizeof expected, "%s: the frame has no triangles", points_only);
    if (!strstr(err.message, expected))
        fail_msg("message: %s", err.message);
    assert_false(file_exists(out));
    free(f.labels);
}

/* The run's defaults (the README's option table) and the paper's preset:
 * the tracking preset plus Eq. 3 (linear, constant speed), no joint blend,
 * no refinement, mesh t1's colours; every other field kept. */
static void test_defaults_and_the_paper_preset(void **state)
{
    (void)state;
    mf_sequence_options d;
    mf_sequence_options_default(&d);
    mf_rate three;
    mf_rate_from_factor(3, &three);
    assert_memory_equal(&d.rate, &three, sizeof three);
    assert_true(d.fps_in == 8.0);
    assert_int_equal(d.metric, MF_DISTANCE_L1);
    assert_int_equal(d.interpolate.mode, MF_INTERP_RIGID);
    assert_int_equal(d.interpolate.timing, MF_INTERP_TIMING_SMOOTH);
    assert_true(d.blend_voxels == 1.5);
    assert_int_equal(d.refine_mode, MF_REFINE_ON);
    assert_int_equal(d.color, MF_COLOR_BLEND);
    assert_int_equal(d.grid.resolution, 128);
    assert_int_equal(d.checkpoint_every, 8);
    assert_false(d.resume);
    assert_false(d.force);
    mf_track_options track;
    mf_track_options_default(&track);
    assert_memory_equal(&d.track, &track, sizeof track);
    mf_sequence_options paper = d;
    mf_sequence_options_paper(&paper);
    mf_track_options_paper(&track);
    assert_memory_equal(&paper.track, &track, sizeof track);
    assert_int_equal(paper.interpolate.mode, MF_INTERP_LINEAR);
    assert_int_equal(paper.interpolate.timing, MF_INTERP_TIMING_CONSTANT);
    assert_true(paper.blend_voxels == 0);
    assert_int_equal(paper.refine_mode, MF_REFINE_OFF);
    assert_int_equal(paper.color, MF_COLOR_KEEP);
    mf_sequence_options rest = paper;
    rest.track = d.track;
    rest.interpolate = d.interpolate;
    rest.blend_voxels = d.blend_voxels;
    rest.refine_mode = d.refine_mode;
    rest.color = d.color;
    assert_memory_equal(&rest, &d, sizeof d);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frame_names),
        cmocka_unit_test(test_output_folder_rules),
        cmocka_unit_test(test_run_writes_inputs_and_midframes),
        cmocka_unit_test(test_refined_run_is_thread_independent_and_blends_colours),
        cmocka_unit_test(test_run_with_fps_ratio_and_rig_only),
        cmocka_unit_test(test_run_stops_when_asked_and_refuses_bad_input),
        cmocka_unit_test(test_run_frame_unreadable_mid_run_leaves_complete_outputs),
        cmocka_unit_test(test_run_cancel_poll_stops_between_steps),
        cmocka_unit_test(test_run_resumes_from_its_checkpoint_byte_for_byte),
        cmocka_unit_test(test_run_refuses_a_frame_in_other_units),
        cmocka_unit_test(test_defaults_and_the_paper_preset),
    };
    return MF_TEST_RUN(tests);
}
