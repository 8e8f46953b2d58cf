/* midframe track: estimates the 10-segment model's pose in every frame of a
 * sequence (segmentation of frame 0 from a rig and optional labels, then the
 * motion search frame after frame) and writes midframe-motion/1; with
 * --truth it prints the joint position errors against ground truth. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "options.h"

int cmd_track(int argc, char **argv); /* called from main.c */

#define INSIDE_SHARE_WARNING 0.3
#define JOINT_OFF_BODY_WARNING 2.0 /* voxels */

typedef struct track_args {
    const char *rig_path;     /* NULL: the automatic rig of frame 0 */
    const char *rig_name;     /* the rig in messages */
    char *rig_output;         /* beside the motion: the rig it was tracked with */
    const char *labels_path;
    const char *output_path;
    const char *truth_path;
    int truth_step; /* 0: from --fps and the truth's fps, else 1 */
    double fps;     /* 0: the truth's fps / step, else 30 */
    mf_grid_options grid;
    mf_distance_metric metric;
    mf_track_options track;
    mf_autorig_options autorig;
    char **frames;
    size_t frame_count;
} track_args;

#define ARG(field) CLI_TARGET_COMMAND, offsetof(track_args, field)

static const cli_option track_inputs[] = {
    {"rig", 'r', "FILE", CLI_STRING, ARG(rig_path), 0, 0, NULL, NULL, NULL,
     "frame 0's joints and ends (midframe-rig/1); default:\n"
     "found automatically from frame 0 (see midframe rig);\n"
     "either way written beside MOTION (motion.json:\n"
     "motion.rig.json)"},
    {"labels", 'l', "FILE", CLI_STRING, ARG(labels_path), 0, 0, NULL, NULL, NULL,
     "frame 0's segment per vertex (one 0..9 a line);\n"
     "default: label voxels by the nearest bone of RIG"},
    {"output", 'o', "FILE", CLI_STRING, ARG(output_path), 0, 0, NULL, NULL, NULL,
     "the motion file to write (optional with --truth)"},
    CLI_OPTION_END,
};

static const cli_option track_paper[] = {
    {"paper", 0, NULL, CLI_CUSTOM, CLI_TARGET_TRACK, 0, 0, 0, NULL, NULL, cli_parse_track_paper,
     "the paper's search: --cost one-sided --voxels all\n"
     "--passes 1 --recover off (later options still apply)"},
    CLI_OPTION_END,
};

static const cli_option track_outputs[] = {
    {"fps", 0, "F", CLI_DOUBLE, ARG(fps), 1e-3, 1e6, NULL, NULL, NULL,
     "frame rate written to MOTION (default: the truth's\n"
     "fps / truth step, else 30)"},
    {"truth", 0, "FILE", CLI_STRING, ARG(truth_path), 0, 0, NULL, NULL, NULL,
     "ground truth (midframe-joints/1): print the mean and\n"
     "max joint error per frame and per joint"},
    {"truth-step", 0, "K", CLI_INT, ARG(truth_step), 1, 1000000, NULL, NULL, NULL,
     "frame i is truth frame i*K (default: truth fps / --fps\n"
     "when --fps is given, else 1)"},
    {"quiet", 'q', NULL, CLI_CUSTOM, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, cli_parse_quiet,
     "print errors only"},
    {"verbose", 'v', NULL, CLI_CUSTOM, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, cli_parse_verbose,
     "per-frame and per-segment diagnostics on stderr"},
    {"help", 'h', NULL, CLI_FLAG, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, NULL, "show this help and exit"},
    CLI_OPTION_END,
};

static const cli_option *const track_tables[] = {
    track_inputs, cli_autorig_options, cli_grid_options, track_paper, cli_track_options, track_outputs, NULL,
};

static void print_usage(FILE *out)
{
    track_args defaults;
    memset(&defaults, 0, sizeof defaults);
    cli_default_pipeline(&defaults.grid, &defaults.metric, &defaults.track);
    mf_autorig_options_default(&defaults.autorig);
    cli_targets shown = {{&defaults.grid, &defaults.metric, &defaults.track, NULL, &defaults, &defaults.autorig}};
    fprintf(out,
            "usage: midframe track [--rig RIG] [OPTIONS] FRAME... -o MOTION\n"
            "\n"
            "Tracks the 10-segment human model through the frames (mesh files, or one\n"
            "directory of them taken in natural order) and writes its pose in every frame\n"
            "to MOTION (midframe-motion/1: joints, ends and rotations relative to frame 0,\n"
            "with per-segment cost, inside share, evaluations and ms per frame).\n"
            "Frame 0 is segmented by --labels, or by the nearest bone of RIG without them;\n"
            "without --rig, RIG is found from frame 0 as 'midframe rig' finds it. The rig\n"
            "used goes beside MOTION (motion.json: motion.rig.json).\n"
            "A frame far off the others in size or place (other units?) is refused by name;\n"
            "a segment none of whose voxels lies on a frame's body is held at its last\n"
            "motion, with a warning.\n"
            "\n"
            "options:\n");
    for (size_t t = 0; track_tables[t]; t++)
        cli_print_options(out, track_tables[t], &shown);
    fprintf(out, "\n"
                 "exit codes: 0 ok, 1 usage, 2 bad input, 3 MOTION cannot be written, 4 internal\n");
}

static int parse_args(int argc, char **argv, track_args *a, int *done)
{
    cli_default_pipeline(&a->grid, &a->metric, &a->track);
    mf_autorig_options_default(&a->autorig);
    cli_targets targets = {{&a->grid, &a->metric, &a->track, NULL, a, &a->autorig}};
    cli_parsed parsed;
    int code = cli_parse_options("track", argc, argv, track_tables, NULL, &targets, print_usage, &parsed);
    *done = parsed.help;
    if (code != CLI_EXIT_OK || parsed.help)
        return code;
    if (a->rig_path && (cli_option_given(&parsed, track_tables, "up") || cli_option_given(&parsed, track_tables, "facing")))
        return cli_usage_error("track", "--up and --facing steer the automatic rig: give them without --rig");
    if ((code = cli_finish_autorig_options("track", &a->autorig)) != CLI_EXIT_OK)
        return code;
    if (!a->output_path && !a->truth_path)
        return cli_usage_error("track", "-o MOTION is required (it may be left out with --truth)");
    if ((code = cli_finish_grid_options("track", &parsed, track_tables, &a->grid)) != CLI_EXIT_OK ||
        (code = cli_finish_track_options("track", track_tables, &a->grid, &a->track)) != CLI_EXIT_OK)
        return code;
    if (parsed.first_operand >= argc)
        return cli_usage_error("track", "no frames given");
    return cli_collect_inputs(argc - parsed.first_operand, argv + parsed.first_operand, &a->frames,
                              &a->frame_count);
}

/* The input that output would overwrite, or NULL (the rig given may be the
 * rig written beside the motion: it is then left as it is). */
static const char *overwritten_input(const track_args *a, const char *output, int rig_allowed)
{
    const char *others[] = {rig_allowed ? NULL : a->rig_path, a->labels_path, a->truth_path};
    for (size_t i = 0; i < 3; i++) {
        if (others[i] && cli_same_file(output, others[i]))
            return others[i];
    }
    for (size_t i = 0; i < a->frame_count; i++) {
        if (cli_same_file(output, a->frames[i]))
            return a->frames[i];
    }
    return NULL;
}

/* -o motion.json: motion.rig.json beside it (any other name: NAME.rig.json). */
static char *rig_beside(const char *motion)
{
    size_t length = strlen(motion);
    size_t stem = length >= 5 && strcmp(motion + length - 5, ".json") == 0 ? length - 5 : length;
    char *path = malloc(stem + sizeof ".rig.json");
    if (path) {
        memcpy(path, motion, stem);
        memcpy(path + stem, ".rig.json", sizeof ".rig.json");
    }
    return path;
}

/* The outputs over no input; the rig's name beside the motion. */
static int check_outputs(track_args *a)
{
    if (!a->output_path)
        return CLI_EXIT_OK;
    if (overwritten_input(a, a->output_path, 0))
        return cli_usage_error("track", "-o %s is one of the inputs; refusing to overwrite it", a->output_path);
    a->rig_output = rig_beside(a->output_path);
    if (!a->rig_output) {
        cli_error("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    const char *input = overwritten_input(a, a->rig_output, 1);
    if (input)
        return cli_usage_error("track", "the rig beside -o %s would be written over the input %s; choose another "
                               "-o", a->output_path, input);
    return CLI_EXIT_OK;
}

/* Frame 0's rig: --rig, or found from frame 0 (said in one line). */
static int find_rig(track_args *a, mf_rig *out_rig)
{
    mf_error err = {0};
    if (a->rig_path) {
        a->rig_name = a->rig_path;
        if (mf_rig_read(a->rig_path, out_rig, &err) != MF_OK)
            return cli_fail_input(&err);
        return CLI_EXIT_OK;
    }
    cli_autorig rig;
    char name[4200];
    snprintf(name, sizeof name, "frame 0 (%s)", a->frames[0]);
    int code = cli_autorig_frame(a->frames[0], name, &a->autorig,
                                 "give frame 0's joints with --rig FILE instead (midframe-rig/1: edit the one "
                                 "'midframe rig' writes, or write one by hand; see README, 'Rigging')",
                                 &rig);
    if (code == CLI_EXIT_OK) {
        char line[1024];
        cli_autorig_describe(&rig.result, line, sizeof line);
        cli_log(1, "midframe: no --rig: frame 0 rigged automatically: %s%s%s", line,
                a->rig_output ? "; the rig goes to " : "", a->rig_output ? a->rig_output : "");
        cli_autorig_list_points(2, &rig.result);
        *out_rig = rig.rig;
        a->rig_name = "the automatic rig of frame 0";
    }
    cli_autorig_release(&rig);
    return code;
}

/* The rig beside the motion, then the motion (last: both there means the
 * track finished); a motion that cannot be written takes its rig along. */
static int write_outputs(const track_args *a, const mf_rig *rig, const mf_motion *motion)
{
    mf_error err = {0};
    int wrote_rig = !a->rig_path || !cli_same_file(a->rig_path, a->rig_output);
    if (wrote_rig && mf_rig_write(a->rig_output, rig, &err) != MF_OK)
        return cli_fail_output(&err);
    if (mf_motion_write(a->output_path, motion, &err) != MF_OK) {
        if (wrote_rig)
            remove(a->rig_output);
        return cli_fail_output(&err);
    }
    cli_log(2, "wrote %s (%zu frames) and its rig %s", a->output_path, motion->frame_count, a->rig_output);
    return CLI_EXIT_OK;
}

static int draw_bounds_progress(void *user, size_t done, size_t total)
{
    cli_progress_update(user, done, total);
    return 0;
}

/* The lattice of the sequence (mf_grid_fit_sequence: a frame in other units
 * is refused by name, one far off the others is warned about). */
static int fit_grid(const track_args *a, mf_sequence_grid *out_grid)
{
    cli_progress progress;
    cli_progress_begin(&progress, "bounds");
    mf_error err = {0};
    mf_status status = mf_grid_fit_sequence((const char *const *)a->frames, a->frame_count, &a->grid,
                                            draw_bounds_progress, &progress, out_grid, &err);
    cli_progress_end(&progress);
    if (status != MF_OK)
        return cli_fail_input(&err);
    cli_report_grid(out_grid, (const char *const *)a->frames);
    return CLI_EXIT_OK;
}

/* Builds the reference body from frame 0 (its mesh, volume and the rig);
 * the library's message names the frame, the labels and the rig. */
static int build_reference(const track_args *a, const mf_rig *rig, const mf_mesh *mesh0,
                           const mf_volume *volume0, mf_reference_body **out_body)
{
    mf_error err = {0};
    uint8_t *labels = NULL;
    size_t count = 0;
    if (a->labels_path && mf_labels_read(a->labels_path, &labels, &count, &err) != MF_OK)
        return cli_fail_input(&err);
    mf_reference_source source = {volume0, mesh0, rig, labels, count, a->frames[0], a->rig_name, a->labels_path};
    mf_status status = mf_reference_build(&source, out_body, &err);
    free(labels);
    if (status != MF_OK)
        return cli_fail_input(&err);
    /* Without labels the segmentation is a guess from the rig: show it. */
    int level = a->labels_path ? 2 : 1;
    cli_log(level, "frame 0: %zu reference voxels (%s):", (*out_body)->point_count,
            a->labels_path ? "labels" : "nearest bone");
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        cli_log(level, "  %-16s %8zu voxels", mf_segment_name(s), mf_reference_segment_count(*out_body, s));
    return CLI_EXIT_OK;
}

/* A joint well off frame 0's body pivots its segment about empty space:
 * usually a rig of another pose, size or units than the frames. */
static void warn_joints_off_body(const track_args *a, const mf_rig *rig, const mf_distance_field *field0)
{
    for (int j = 0; j < MF_JOINT_COUNT; j++) {
        double voxel[3];
        mf_grid_world_to_voxel(&field0->grid, rig->joints[j], voxel);
        double distance = mf_distance_sample_nearest(field0, voxel, INFINITY);
        if (distance > JOINT_OFF_BODY_WARNING && isfinite(distance))
            cli_warning("%s: joint %s at (%g, %g, %g) lies %.0f voxels outside the body of %s", a->rig_name,
                        mf_joint_name(j), rig->joints[j][0], rig->joints[j][1], rig->joints[j][2], distance,
                        a->frames[0]);
    }
}

static void report_frame(const track_args *a, size_t i, const mf_motion_frame *f)
{
    cli_report_fit(i, a->frames[i], &f->fit);
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        if (i > 0 && isnan(f->cost[s]))
            cli_warning("%s: frame %zu: segment %s lost all its voxels (none lies on the frame's body); "
                        "held at its last motion",
                        a->frames[i], i, mf_segment_name(s));
        if (f->inside_share[s] > INSIDE_SHARE_WARNING)
            cli_warning("frame %zu: %.0f%% of %s lies inside another segment (lost track?)", i,
                        100 * f->inside_share[s], mf_segment_name(s));
    }
    if (cli_verbosity() < 2)
        return;
    cli_log(2, "frame %zu: %llu evaluations, %.1f ms", i, (unsigned long long)f->evaluations, f->milliseconds);
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        if (f->recovered >> s & 1u)
            cli_log(2, "  %s: recovered by the wide search", mf_segment_name(s));
    }
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        cli_log(2, "  %-16s cost %.4f per voxel, inside share %.3f", mf_segment_name(s), f->cost[s],
                f->inside_share[s]);
}

/* Frame 0: checks the rig against the body, builds the reference body and
 * the tracker. */
static int start_tracking(const track_args *a, const mf_rig *rig, const mf_mesh *mesh0, const mf_volume *volume0,
                          const mf_distance_field *field0, mf_reference_body **out_body, mf_tracker **out_tracker)
{
    warn_joints_off_body(a, rig, field0);
    int code = build_reference(a, rig, mesh0, volume0, out_body);
    if (code != CLI_EXIT_OK)
        return code;
    mf_error err = {0};
    if (mf_tracker_create(*out_body, &a->track, out_tracker, &err) != MF_OK)
        return cli_fail_input(&err);
    return CLI_EXIT_OK;
}

/* Streams the frames: read, voxelize, distance, track, free. */
static int track_frames(const track_args *a, const mf_lattice *lattice, const mf_rig *rig, mf_motion *motion)
{
    mf_reference_body *body = NULL;
    mf_tracker *tracker = NULL;
    int code = CLI_EXIT_OK;
    cli_progress progress;
    cli_progress_begin(&progress, "track");
    for (size_t i = 0; i < a->frame_count && code == CLI_EXIT_OK; i++) {
        mf_error err = {0};
        mf_mesh *mesh = NULL;
        mf_volume *volume = NULL;
        mf_distance_field *field = NULL;
        mf_grid window;
        if (mf_mesh_read(a->frames[i], &mesh, NULL, &err) != MF_OK ||
            mf_grid_window(lattice, mesh, &window, &err) != MF_OK ||
            mf_volume_build(mesh, &window, NULL, &volume, &err) != MF_OK ||
            mf_distance_build(volume, a->metric, &field, &err) != MF_OK) {
            code = cli_fail_input(&err);
        } else if (i == 0 && (code = start_tracking(a, rig, mesh, volume, field, &body, &tracker)) != CLI_EXIT_OK) {
            /* reported */
        } else if (mf_tracker_track_frame(tracker, volume, field, &motion->frames[i], &err) != MF_OK) {
            cli_error("%s: %s", a->frames[i], err.message);
            code = err.status == MF_ERROR_NOMEM || err.status == MF_ERROR_INTERNAL ? CLI_EXIT_INTERNAL
                                                                                    : CLI_EXIT_INPUT;
        } else {
            motion->frames[i].index = (int32_t)i;
            motion->frames[i].time = (double)i / motion->fps;
            report_frame(a, i, &motion->frames[i]);
        }
        mf_distance_free(field);
        mf_volume_free(volume);
        mf_mesh_free(mesh);
        cli_progress_update(&progress, i + 1, a->frame_count);
    }
    cli_progress_end(&progress);
    mf_tracker_free(tracker);
    mf_reference_free(body);
    return code;
}

/* Frame i of the input is truth frame i * step. */
static int resolve_truth_step(track_args *a, const mf_motion *truth)
{
    if (a->truth_step == 0 && a->fps > 0) {
        double ratio = truth->fps / a->fps;
        long k = lround(ratio);
        if (k < 1 || fabs(ratio - (double)k) > 1e-6 * ratio) {
            cli_error("%s: its %g fps is not a whole multiple of --fps %g; give --truth-step", a->truth_path,
                      truth->fps, a->fps);
            return CLI_EXIT_USAGE;
        }
        a->truth_step = (int)k;
    }
    if (a->truth_step == 0)
        a->truth_step = 1;
    if (!(a->fps > 0))
        a->fps = truth->fps / a->truth_step;
    if ((a->frame_count - 1) * (size_t)a->truth_step >= truth->frame_count) {
        cli_error("%s: %zu frames at step %d need %zu truth frames, the file has %zu", a->truth_path,
                  a->frame_count, a->truth_step, (a->frame_count - 1) * (size_t)a->truth_step + 1,
                  truth->frame_count);
        return CLI_EXIT_INPUT;
    }
    return CLI_EXIT_OK;
}

static void print_error_row(const char *name, double mean, double max, double voxel)
{
    if (isnan(mean))
        return;
    printf("%-16s %9.3f %9.3f %12.5f %12.5f\n", name, mean / voxel, max / voxel, mean, max);
}

static int print_truth_report(const track_args *a, const mf_motion *motion, const mf_motion *truth,
                              const mf_lattice *lattice)
{
    mf_joint_error *errors = calloc(motion->frame_count, sizeof *errors);
    if (!errors) {
        cli_error("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    mf_error err = {0};
    if (mf_motion_compare_joints(motion, truth, (size_t)a->truth_step, errors, &err) != MF_OK) {
        free(errors);
        cli_error("%s: %s", a->truth_path, err.message);
        return CLI_EXIT_INPUT;
    }
    double voxel = lattice->voxel_size;
    printf("joint position error against %s (truth step %d; voxel = %g mesh units)\n", a->truth_path,
           a->truth_step, voxel);
    printf("%-6s %-6s %9s %9s %12s %12s %-16s %9s\n", "frame", "truth", "mean_vox", "max_vox", "mean_mesh",
           "max_mesh", "worst", "ends_vox");
    for (size_t i = 0; i < motion->frame_count; i++) {
        mf_joint_error_summary one;
        mf_joint_error_summarize(errors, i + 1, i, &one);
        printf("%-6zu %-6zu %9.3f %9.3f %12.5f %12.5f %-16s %9.3f\n", i, i * (size_t)a->truth_step,
               one.mean / voxel, one.max / voxel, one.mean, one.max, mf_joint_name(one.max_joint),
               one.end_mean_all / voxel);
    }
    mf_joint_error_summary all;
    mf_joint_error_summarize(errors, motion->frame_count, 1, &all);
    printf("\nper joint over frames 1..%zu:\n", motion->frame_count - 1);
    printf("%-16s %9s %9s %12s %12s\n", "joint", "mean_vox", "max_vox", "mean_mesh", "max_mesh");
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        print_error_row(mf_joint_name(j), all.joint_mean[j], all.joint_max[j], voxel);
    for (int e = 0; e < MF_END_COUNT; e++)
        print_error_row(mf_end_name(e), all.end_mean[e], all.end_max[e], voxel);
    print_error_row("all joints", all.mean, all.max, voxel);
    print_error_row("all ends", all.end_mean_all, all.end_max_all, voxel);
    free(errors);
    return CLI_EXIT_OK;
}

int cmd_track(int argc, char **argv)
{
    track_args a;
    memset(&a, 0, sizeof a);
    int done = 0;
    int code = parse_args(argc, argv, &a, &done);
    if (code != CLI_EXIT_OK || done)
        return code;
    mf_motion *truth = NULL, *motion = NULL;
    mf_error err = {0};
    mf_rig rig;
    mf_sequence_grid grid;
    if ((code = check_outputs(&a)) != CLI_EXIT_OK || (code = find_rig(&a, &rig)) != CLI_EXIT_OK)
        goto cleanup;
    if (a.truth_path) {
        if (mf_motion_read(a.truth_path, &truth, &err) != MF_OK) {
            code = cli_fail_input(&err);
            goto cleanup;
        }
        if ((code = resolve_truth_step(&a, truth)) != CLI_EXIT_OK)
            goto cleanup;
    }
    if (!(a.fps > 0))
        a.fps = 30;
    if ((code = fit_grid(&a, &grid)) != CLI_EXIT_OK)
        goto cleanup;
    if (mf_motion_create(a.frame_count, &motion, &err) != MF_OK) {
        code = cli_fail_input(&err);
        goto cleanup;
    }
    motion->kind = MF_MOTION_TRACKED;
    motion->fps = a.fps;
    if ((code = track_frames(&a, &grid.lattice, &rig, motion)) != CLI_EXIT_OK)
        goto cleanup;
    if (a.output_path && (code = write_outputs(&a, &rig, motion)) != CLI_EXIT_OK)
        goto cleanup;
    if (a.frame_count == 1)
        cli_log(1, "midframe: 1 frame: only the reference pose (frame 0's, the identity); nothing was tracked "
                "and nothing is interpolated");
    else if (a.frame_count == 2)
        cli_log(1, "midframe: 2 frames: one motion tracked (frame 0 to 1); too few for the smooth timing of "
                "'midframe run', whose mid-frames would move at constant speed");
    if (truth)
        code = print_truth_report(&a, motion, truth, &grid.lattice);
cleanup:
    mf_motion_free(motion);
    mf_motion_free(truth);
    cli_free_paths(a.frames, a.frame_count);
    free(a.rig_output);
    return code;
}
