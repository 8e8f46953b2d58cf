/* midframe run: the whole job. Tracks the body through the input frames and
 * writes the up-converted sequence (inputs and mid-frames) plus motion.json,
 * streaming through mf_sequence_run (with the endpoint refinement and colour
 * blending of refine.c by default; --refine off --color keep and the paper's
 * search and interpolation options give the paper's method); optionally a
 * contact sheet preview. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "options.h"

/* Everything the command line chose. */
typedef struct run_args {
    const char *rig_path, *labels_path, *output_dir, *preview_path;
    int factor;
    double fps_out;
    mf_sequence_options options;
    mf_autorig_options autorig; /* without --rig */
} run_args;

#define ARG(field) CLI_TARGET_COMMAND, offsetof(run_args, field)
#define SEQ(field) CLI_TARGET_SEQUENCE, offsetof(mf_sequence_options, field)

static const cli_option run_body[] = {
    {"rig", 'r', "FILE", CLI_STRING, ARG(rig_path), 0, 0, NULL, NULL, NULL,
     "frame 0's joints (midframe-rig/1), copied to\n"
     "OUTDIR/rig.json; default: found automatically from\n"
     "input 0 (see midframe rig), written to OUTDIR/rig.json\n"
     "with its preview OUTDIR/rig.png"},
    {"labels", 'l', "FILE", CLI_STRING, ARG(labels_path), 0, 0, NULL, NULL, NULL,
     "frame 0's segment per vertex; default: from the rig's bones"},
    CLI_OPTION_END,
};

static const cli_option run_timing[] = {
    {"factor", 'k', "K", CLI_INT, ARG(factor), 1, 1000, NULL, NULL, NULL,
     "K output frames per input frame (K-1 mid-frames a pair);\n"
     "default %s"},
    {"fps-in", 0, "A", CLI_DOUBLE, SEQ(fps_in), 1e-3, 1000, NULL, NULL, NULL,
     "input frame rate (also written to motion.json); default %s"},
    {"fps-out", 0, "B", CLI_DOUBLE, ARG(fps_out), 1e-3, 1000, NULL, NULL, NULL,
     "output frame rate: output frame k is at input time k*A/B;\n"
     "with --fps-in instead of --factor, any ratio (25 -> 60)"},
    CLI_OPTION_END,
};

static const cli_option run_midframes[] = {
    {"paper", 0, NULL, CLI_CUSTOM, CLI_TARGET_SEQUENCE, 0, 0, 0, NULL, NULL, cli_parse_sequence_paper,
     "the paper's method: --cost one-sided --voxels all\n"
     "--passes 1 --recover off --interp linear --blend 0\n"
     "--refine off --color keep (later options still apply)"},
    {"interp", 0, "MODE", CLI_CHOICE, SEQ(interpolate.mode), 0, 0, cli_interp_names, NULL, NULL,
     "rigid (slerp per segment, limbs keep their length) or\n"
     "linear (the paper's Eq. 3); default %s"},
    {"timing", 0, "MODE", CLI_CHOICE, SEQ(interpolate.timing), 0, 0, cli_timing_names, NULL, NULL,
     "smooth (rigid mid-frames follow a Catmull-Rom spline\n"
     "through the poses of the inputs around the pair) or\n"
     "constant (constant speed from t1 to t2); default %s"},
    {"blend", 0, "W", CLI_DOUBLE, SEQ(blend_voxels), 0, 100, NULL, NULL, NULL,
     "joint blend width in voxels; 0 = hard assignment (the\n"
     "paper's); default %s"},
    {"refine", 0, "on|off", CLI_CHOICE, SEQ(refine_mode), 0, 0, cli_refine_names, NULL, NULL,
     "non-rigid endpoint refinement: the fraction s of each\n"
     "vertex's offset to mesh t2's surface at s = 1 is added to\n"
     "the articulated motion, so mid-frames arrive on t2;\n"
     "off = the paper's; default %s"},
    {"refine-distance", 0, "V", CLI_DOUBLE, SEQ(refine_options.max_distance), 1e-3, 1000, NULL, NULL, NULL,
     "matches farther than V voxels are outliers; default %s"},
    {"refine-normal", 0, "C", CLI_DOUBLE, SEQ(refine_options.min_normal_dot), -1, 1, NULL, NULL, NULL,
     "matches whose normals' cosine is below C are outliers;\n"
     "-1 = no normal test; default %s"},
    {"refine-smooth", 0, "N", CLI_INT, SEQ(refine_options.smoothing_passes), 0, 1000, NULL, NULL, NULL,
     "Laplacian passes over the offsets per round (0 = none);\n"
     "default %s"},
    {"refine-iterations", 0, "N", CLI_INT, SEQ(refine_options.iterations), 1, 100, NULL, NULL, NULL,
     "match-and-smooth rounds; default %s"},
    {"color", 0, "MODE", CLI_CHOICE, SEQ(color), 0, 0, cli_color_names, NULL, NULL,
     "keep (mesh t1's colours, the paper's) or blend (towards\n"
     "mesh t2's colour under each vertex by s); default %s"},
    {"endpoint-stats", 0, NULL, CLI_FLAG, SEQ(measure_endpoints), 0, 0, NULL, NULL, NULL,
     "score each pair's s = 1 mesh against mesh t2 (Chamfer,\n"
     "without and with the refinement; -v per pair); slower"},
    CLI_OPTION_END,
};

static const cli_option run_outputs[] = {
    {"output", 'o', "DIR", CLI_STRING, ARG(output_dir), 0, 0, NULL, NULL, NULL,
     "output folder (created; must not hold an input), required"},
    {"format", 'f', "FORMAT", CLI_CHOICE, SEQ(format), 0, 0, cli_format_names, NULL, NULL,
     "ply (binary), obj or off; default %s"},
    {"force", 0, NULL, CLI_FLAG, SEQ(force), 0, 0, NULL, NULL, NULL,
     "replace an earlier run in DIR (its files go before the\n"
     "first new frame is written)"},
    {"resume", 0, NULL, CLI_FLAG, SEQ(resume), 0, 0, NULL, NULL, NULL,
     "continue the interrupted run in DIR from its last\n"
     "checkpoint (same inputs and options; the output equals an\n"
     "uninterrupted run's byte for byte)"},
    {"checkpoint-every", 0, "N", CLI_INT, SEQ(checkpoint_every), 0, 1000000, NULL, NULL, NULL,
     "write the resume checkpoint every N inputs (0 = never:\n"
     "a resume starts over); default %s"},
    {"max-output-frames", 0, "N", CLI_INT, SEQ(max_output_frames), 1, INT_MAX, NULL, NULL, NULL,
     "refuse a run that plans more output frames; default %s\n"
     "(a run also refuses outputs that would not fit on\n"
     "DIR's disk: input 0's written size x the output count)"},
    {"preview", 0, "FILE", CLI_STRING, ARG(preview_path), 0, 0, NULL, NULL, NULL,
     "also write a PNG contact sheet of the first two pairs"},
    {"quiet", 'q', NULL, CLI_CUSTOM, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, cli_parse_quiet,
     "print errors only (no progress bar)"},
    {"verbose", 'v', NULL, CLI_CUSTOM, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, cli_parse_verbose,
     "per-frame timing and diagnostics on stderr"},
    {"help", 'h', NULL, CLI_FLAG, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, NULL, "show this help and exit"},
    CLI_OPTION_END,
};

static const cli_option *const run_tables[] = {
    run_body, cli_autorig_options, run_timing, run_midframes, cli_grid_options, cli_track_options, run_outputs, NULL,
};
static const char *const run_sections[] = {"body",   "automatic rig (without --rig)", "timing", "mid-frames",
                                           "volume", "search",                        "output"};

/* The library's defaults, and the factor they mean. */
static void default_args(run_args *args)
{
    memset(args, 0, sizeof *args);
    mf_sequence_options_default(&args->options);
    mf_autorig_options_default(&args->autorig);
    const mf_rate *rate = &args->options.rate;
    args->factor = rate->step_num == 1 ? (int)rate->step_den : 0;
}

static cli_targets targets_of(run_args *args)
{
    mf_sequence_options *o = &args->options;
    return (cli_targets){{&o->grid, &o->metric, &o->track, o, args, &args->autorig}};
}

static void print_usage(FILE *out)
{
    run_args defaults;
    default_args(&defaults);
    cli_targets shown = targets_of(&defaults);
    fprintf(out,
            "usage: midframe run [--rig RIG] [OPTIONS] INPUT... -o OUTDIR\n"
            "\n"
            "Raises the frame rate of a time-varying mesh: tracks the 10-segment body model\n"
            "through the INPUT frames (files in time order, or one directory taken in\n"
            "natural order) and writes OUTDIR/frame_000000.ply ... (frames at input times\n"
            "are the inputs themselves, the others are mid-frames built from the earlier\n"
            "input of their pair), OUTDIR/motion.json (the tracked motion) and\n"
            "OUTDIR/rig.json (frame 0's rig: --rig, or the one found automatically, then\n"
            "drawn to OUTDIR/rig.png for a person to check).\n"
            "\n");
    for (size_t t = 0; run_tables[t]; t++) {
        fprintf(out, "%s:\n", run_sections[t]);
        cli_print_options(out, run_tables[t], &shown);
    }
    fprintf(out,
            "\n"
            "A run that stops early (a bad frame, a failed write, Ctrl-C, even SIGKILL) leaves\n"
            "its output frames so far, each complete, and no motion.json: motion.json is\n"
            "written last. OUTDIR/.midframe-run.json records the run (inputs, options, state)\n"
            "and OUTDIR/.midframe-checkpoint its state every few inputs: --resume continues\n"
            "it, --force replaces it; a folder never holds frames of two runs.\n"
            "SIGINT or SIGTERM stops the run after the step in progress (a second one at once).\n"
            "\n"
            "exit codes: 0 ok, 1 usage, 2 bad input, 3 output failure, 4 internal error,\n"
            "            130 interrupted (SIGINT), 143 terminated (SIGTERM)\n");
}

/* Timing, grid and threads, once every option is known. */
static int finish_options(run_args *args, const cli_parsed *parsed)
{
    mf_sequence_options *o = &args->options;
    int fps_out = cli_option_given(parsed, run_tables, "fps-out");
    if (cli_option_given(parsed, run_tables, "factor") && fps_out)
        return cli_usage_error("run", "give either --factor or --fps-out, not both");
    if (fps_out) {
        if (!cli_option_given(parsed, run_tables, "fps-in"))
            return cli_usage_error("run", "--fps-out needs --fps-in");
        mf_error err = {0};
        if (mf_rate_from_fps(o->fps_in, args->fps_out, &o->rate, &err) != MF_OK)
            return cli_usage_error("run", "%s", err.message);
    } else if (cli_option_given(parsed, run_tables, "factor")) {
        mf_rate_from_factor((uint32_t)args->factor, &o->rate);
    }
    int code = cli_finish_grid_options("run", parsed, run_tables, &o->grid);
    if (!code)
        code = cli_finish_track_options("run", run_tables, &o->grid, &o->track);
    if (code)
        return code;
    if (args->rig_path && (cli_option_given(parsed, run_tables, "up") || cli_option_given(parsed, run_tables, "facing")))
        return cli_usage_error("run", "--up and --facing steer the automatic rig: give them without --rig");
    if ((code = cli_finish_autorig_options("run", &args->autorig)) != 0)
        return code;
    if (!args->output_dir)
        return cli_usage_error("run", "-o OUTDIR is required");
    if (o->resume && o->force)
        return cli_usage_error("run", "give either --resume or --force, not both");
    if (o->resume && o->track.reanchor)
        return cli_usage_error("run", "--resume cannot continue a --reanchor run (its reference body is not "
                               "checkpointed); run it again with --force");
    return 0;
}

/* ------------------------------------------------------------ progress */

typedef struct progress_state {
    cli_progress bar;
    size_t crowded_frames; /* frames with a segment mostly inside another */
    const cli_autorig *autorig; /* without --rig: its preview is drawn at the first report */
    const char *rig_preview;    /* OUTDIR/rig.png */
    const char *rig_caption;    /* input 0 */
} progress_state;

/* The automatic rig's preview, once the folder is this run's (the first
 * report comes after input 0, past the run's clearing of an earlier one). A
 * preview that cannot be drawn costs the run nothing: a warning. */
static void draw_rig_preview(progress_state *state)
{
    mf_error err = {0};
    if (cli_autorig_write_preview(state->rig_preview, state->autorig, 0, state->rig_caption, &err)) {
        if (state->bar.enabled)
            fputs("\r\033[K", stderr);
        cli_warning("%s (the run goes on)", err.message);
    }
    state->autorig = NULL;
}

#define INSIDE_SHARE_WARNING 0.3

static int on_progress(void *user, const mf_sequence_progress *p)
{
    progress_state *state = user;
    if (state->autorig)
        draw_rig_preview(state);
    const mf_motion_frame *frame = p->frame;
    int crowded = 0;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        crowded |= frame->inside_share[s] > INSIDE_SHARE_WARNING;
    state->crowded_frames += (size_t)crowded;
    if (state->bar.enabled && (frame->fit.poor || (frame->fit.refit && cli_verbosity() >= 2)))
        fputs("\r\033[K", stderr);
    cli_report_fit(p->inputs_done - 1, p->path, &frame->fit);
    if (cli_verbosity() >= 2) {
        if (state->bar.enabled)
            fputs("\r\033[K", stderr);
        char line[512];
        int used = snprintf(line, sizeof line, "frame %zu/%zu %s:", p->inputs_done, p->input_count, p->path);
        double total = 0;
        for (int s = 0; s < MF_STAGE_COUNT; s++) {
            total += p->stage_ms[s];
            if (used > 0 && (size_t)used < sizeof line)
                used += snprintf(line + used, sizeof line - (size_t)used, " %s %.1f", mf_sequence_stage_name(s),
                                 p->stage_ms[s]);
        }
        cli_log(2, "%s ms (total %.1f ms, %llu evaluations, %llu/%llu frames written)", line, total,
                (unsigned long long)frame->evaluations, (unsigned long long)p->outputs_written,
                (unsigned long long)p->output_count);
        if (!isnan(p->endpoint_chamfer_before))
            cli_log(2, "  s = 1 against this frame: chamfer %.6g articulated, %.6g refined", p->endpoint_chamfer_before,
                    p->endpoint_chamfer_after);
        if (crowded) {
            for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
                if (frame->inside_share[s] > INSIDE_SHARE_WARNING)
                    cli_log(2, "  %s: %.0f%% of its voxels inside another segment (cost %.3f)", mf_segment_name(s),
                            100 * frame->inside_share[s], frame->cost[s]);
            }
        }
    }
    cli_progress_update(&state->bar, p->inputs_done, p->input_count);
    return 0;
}

/* ------------------------------------------------------------ signals */

/* The signal that asked the run to stop, or 0; set by the handler only. */
static volatile sig_atomic_t stop_signal;

static void on_stop_signal(int signo)
{
    stop_signal = signo;
}

static int run_cancelled(void *user)
{
    (void)user;
    return stop_signal != 0;
}

typedef struct saved_signals {
    struct sigaction interrupt, terminate;
} saved_signals;

/* SIGINT and SIGTERM set stop_signal, so the run ends between two steps and
 * no temporary file is left behind. SA_RESETHAND: a second signal acts at
 * once (the default action). A signal the caller ignores (SIGINT in a
 * script's background job) stays ignored. */
static void catch_stop_signals(saved_signals *saved)
{
    struct sigaction action;
    memset(&action, 0, sizeof action);
    action.sa_handler = on_stop_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART | SA_RESETHAND;
    stop_signal = 0;
    sigaction(SIGINT, NULL, &saved->interrupt);
    sigaction(SIGTERM, NULL, &saved->terminate);
    if (saved->interrupt.sa_handler != SIG_IGN)
        sigaction(SIGINT, &action, NULL);
    if (saved->terminate.sa_handler != SIG_IGN)
        sigaction(SIGTERM, &action, NULL);
}

static void restore_signals(const saved_signals *saved)
{
    sigaction(SIGINT, &saved->interrupt, NULL);
    sigaction(SIGTERM, &saved->terminate, NULL);
}

/* What is left after a run that stopped early; interrupted: by a signal,
 * so --resume can continue it (after a bad input it would meet it again). */
static void report_partial_run(const run_args *args, const mf_sequence_summary *summary, int interrupted)
{
    if (summary->output_count == 0) {
        cli_log(1, "midframe: no output frame was written");
        return;
    }
    char last[64];
    mf_sequence_frame_name(summary->output_count - 1, args->options.format, last, sizeof last);
    cli_log(1, "midframe: %s/ holds the %llu complete output frames up to %s; no motion.json (the run did not "
            "finish%s)", args->output_dir, (unsigned long long)summary->output_count, last,
            interrupted ? "; --resume continues it" : "");
}

/* One or two inputs: little or nothing is interpolated, which the summary
 * line alone would not show. */
static void report_short_run(const run_args *args, const mf_sequence_summary *summary)
{
    const mf_sequence_options *o = &args->options;
    if (summary->input_count == 1) {
        cli_log(1, "midframe: 1 input frame: nothing to interpolate (no pair); output frame 0 is the input "
                "itself");
    } else if (summary->input_count == 2) {
        int smooth = o->interpolate.timing == MF_INTERP_TIMING_SMOOTH && o->interpolate.mode == MF_INTERP_RIGID;
        uint64_t mids = 0;
        for (uint64_t k = 0; k < summary->output_count; k++) {
            uint64_t input;
            int is_input;
            mf_rate_locate(&o->rate, k, &input, NULL, &is_input);
            mids += !is_input;
        }
        cli_log(1, "midframe: 2 input frames: one pair, %llu mid-frames%s", (unsigned long long)mids,
                smooth ? "; the smooth timing needs the inputs around a pair, so they move at constant speed "
                         "(as --timing constant)"
                       : "");
    }
}

/* What a finished run did. */
static void report_run(const run_args *args, const mf_sequence_summary *summary, size_t crowded_frames)
{
    size_t input_count = summary->input_count;
    if (args->options.resume)
        cli_log(1, "resumed: %zu of %zu inputs from the checkpoint in %s", summary->resumed_inputs, input_count,
                args->output_dir);
    report_short_run(args, summary);
    if (crowded_frames)
        cli_warning("%zu of %zu frames have a segment with over %.0f%% of its voxels inside another one "
                    "(a limb captured by the torso?); see inside_share in %s/motion.json",
                    crowded_frames, input_count, 100 * INSIDE_SHARE_WARNING, args->output_dir);
    const mf_grid *window = &summary->grid.first;
    cli_log(1, "%zu input frames -> %llu output frames in %s (voxel %.4g, frame 0's window %dx%dx%d; %.2f s, "
            "%.3f s a frame)",
            input_count, (unsigned long long)summary->output_count, args->output_dir, summary->grid.lattice.voxel_size,
            window->dims[0], window->dims[1], window->dims[2], summary->total_ms / 1e3,
            summary->total_ms / 1e3 / (double)input_count);
    if (!isnan(summary->endpoint_chamfer_before))
        cli_log(1, "mid-frames at s = 1 against the next input: mean chamfer %.6g articulated, %.6g refined",
                summary->endpoint_chamfer_before, summary->endpoint_chamfer_after);
    if (cli_verbosity() >= 2) {
        for (int s = 0; s < MF_STAGE_COUNT; s++)
            cli_log(2, "  %-12s %9.1f ms", mf_sequence_stage_name(s), summary->stage_ms[s]);
    }
}

/* ------------------------------------------------------------- preview */

#define PREVIEW_PAIRS 2

/* Reads the outputs of the first pairs back and draws them, one pair a row. */
static int write_preview(const run_args *args, const mf_rig *rest, const mf_sequence_summary *summary)
{
    const mf_sequence_options *o = &args->options;
    size_t pairs = summary->input_count > 1 ? summary->input_count - 1 : 1;
    if (pairs > PREVIEW_PAIRS)
        pairs = PREVIEW_PAIRS;
    char path[4096];
    snprintf(path, sizeof path, "%s/motion.json", args->output_dir);
    mf_error err = {0};
    mf_motion *motion = NULL;
    if (mf_motion_read(path, &motion, &err) != MF_OK)
        return cli_fail_output(&err);
    enum { MAX_CELLS = 64 };
    mf_render_frame frames[MAX_CELLS];
    mf_mesh *meshes[MAX_CELLS];
    mf_rig skeletons[MAX_CELLS];
    size_t count = 0, columns = 0;
    int code = CLI_EXIT_OK;
    for (size_t pair = 0; pair < pairs && code == CLI_EXIT_OK; pair++) {
        size_t row = 0;
        for (uint64_t k = 0; k < summary->output_count && count < MAX_CELLS; k++) {
            uint64_t input;
            double s;
            int is_input;
            mf_rate_locate(&o->rate, k, &input, &s, &is_input);
            int in_pair = input == pair || (is_input && input == pair + 1 && summary->input_count > 1);
            if (!in_pair)
                continue;
            char name[64];
            mf_sequence_frame_name(k, o->format, name, sizeof name);
            snprintf(path, sizeof path, "%s/%s", args->output_dir, name);
            if (mf_mesh_read(path, &meshes[count], NULL, &err) != MF_OK) {
                code = cli_fail_output(&err);
                break;
            }
            const mf_pose *a = &motion->frames[input].pose;
            const mf_pose *b = input + 1 < motion->frame_count ? &motion->frames[input + 1].pose : a;
            mf_pose between;
            if (o->interpolate.timing == MF_INTERP_TIMING_SMOOTH && o->interpolate.mode == MF_INTERP_RIGID) {
                /* The skeleton on the mid-frames' own path. */
                const mf_pose *before = input > 0 ? &motion->frames[input - 1].pose : NULL;
                const mf_pose *after = input + 2 < motion->frame_count ? &motion->frames[input + 2].pose : NULL;
                mf_pose_interpolate_smooth(rest, before, a, b, after, s, &between);
            } else {
                mf_pose_interpolate(rest, a, b, s, &between);
            }
            mf_pose_apply_rig(rest, &between, &skeletons[count]);
            memset(&frames[count], 0, sizeof frames[count]);
            frames[count].mesh = meshes[count];
            frames[count].skeleton = &skeletons[count];
            frames[count].number = (int32_t)k;
            frames[count].kind = is_input ? MF_FRAME_KIND_INPUT : MF_FRAME_KIND_MID;
            count++;
            row++;
        }
        if (row > columns)
            columns = row;
    }
    if (code == CLI_EXIT_OK && count > 0) {
        mf_render_options render;
        mf_render_options_default(&render);
        render.columns = (int32_t)columns;
        if (mf_render_write_sheet(args->preview_path, frames, count, &render, &err) != MF_OK)
            code = cli_fail_output(&err);
        else
            cli_log(2, "preview: %s (%zu frames)", args->preview_path, count);
    }
    for (size_t i = 0; i < count; i++)
        mf_mesh_free(meshes[i]);
    mf_motion_free(motion);
    return code;
}

/* ------------------------------------------------------------- the rig */

#define AUTOMATIC " (automatic)"

static char *folder_file(const char *dir, const char *name)
{
    size_t length = strlen(dir) + strlen(name) + 2;
    char *path = malloc(length);
    if (path)
        snprintf(path, length, "%s/%s", dir, name);
    return path;
}

/* No person in input 0: what was found is drawn to OUTDIR/rig.png, unless
 * the folder holds a run (even one --force would replace: this run never
 * starts) or cannot be made. */
static void preview_failed_rig(const run_args *args, char **inputs, size_t input_count, const char *png,
                               const cli_autorig *rig)
{
    mf_error err = {0};
    const char *dir = args->output_dir;
    if (mf_sequence_check_output(dir, (const char *const *)inputs, input_count, 0, &err) != MF_OK) {
        cli_error("%s: the preview of what was found is not written there: %s", png, err.message);
        return;
    }
    if (mkdir(dir, 0755) != 0 && errno != EEXIST) {
        cli_error("%s: the preview of what was found is not written: cannot create %s: %s", png, dir,
                  strerror(errno));
        return;
    }
    if (cli_autorig_write_preview(png, rig, 1, inputs[0], &err) != CLI_EXIT_OK)
        cli_error("%s", err.message);
    else
        cli_log(1, "midframe: what was found is drawn in %s", png);
}

/* Without --rig: input 0's rig, found as 'midframe rig' finds it, said in
 * one line. */
static int rig_automatically(const run_args *args, char **inputs, size_t input_count, const char *json,
                             const char *png, cli_autorig *out)
{
    char name[4200];
    snprintf(name, sizeof name, "input 0 (%s)", inputs[0]);
    int code = cli_autorig_frame(inputs[0], name, &args->autorig,
                                 "give frame 0's joints with --rig FILE instead (midframe-rig/1: edit the one "
                                 "'midframe rig' writes, or write one by hand; see README, 'Rigging')",
                                 out);
    if (code == CLI_EXIT_INPUT && out->mesh)
        preview_failed_rig(args, inputs, input_count, png, out);
    if (code != CLI_EXIT_OK)
        return code;
    char line[1024];
    cli_autorig_describe(&out->result, line, sizeof line);
    cli_log(1, "midframe: no --rig: input 0 rigged automatically: %s; the rig goes to %s, its preview to %s", line,
            json, png);
    cli_autorig_list_points(2, &out->result);
    return CLI_EXIT_OK;
}

/* ------------------------------------------------------------- command */

int cmd_run(int argc, char **argv); /* called from main.c */

int cmd_run(int argc, char **argv)
{
    run_args args;
    default_args(&args);
    cli_targets targets = targets_of(&args);
    cli_parsed parsed;
    int code = cli_parse_options("run", argc, argv, run_tables, NULL, &targets, print_usage, &parsed);
    if (code || parsed.help)
        return code;
    code = finish_options(&args, &parsed);
    if (code)
        return code;
    int first = parsed.first_operand;
    if (first >= argc)
        return cli_usage_error("run", "no INPUT frames given");

    char **inputs = NULL;
    size_t input_count = 0;
    code = cli_collect_inputs(argc - first, argv + first, &inputs, &input_count);
    if (code)
        return code;
    mf_error err = {0};
    uint8_t *labels = NULL;
    size_t label_count = 0;
    cli_autorig autorig;
    memset(&autorig, 0, sizeof autorig);
    char *rig_json = folder_file(args.output_dir, "rig.json"), *rig_png = folder_file(args.output_dir, "rig.png");
    char *rig_name = rig_json ? malloc(strlen(rig_json) + sizeof AUTOMATIC) : NULL;
    if (!rig_json || !rig_png || !rig_name) {
        cli_error("out of memory");
        code = CLI_EXIT_INTERNAL;
        goto cleanup;
    }
    /* The plan as a whole (the output count of these inputs), before any file is read. */
    if (mf_sequence_options_check(&args.options, input_count, &err) != MF_OK) {
        code = cli_options_refused("run", run_tables, &err);
        goto cleanup;
    }
    mf_rig rest;
    if ((args.rig_path && mf_rig_read(args.rig_path, &rest, &err) != MF_OK) ||
        (args.labels_path && mf_labels_read(args.labels_path, &labels, &label_count, &err) != MF_OK)) {
        code = cli_fail_input(&err);
        goto cleanup;
    }
    /* Refuse a bad output folder before any work. */
    if (mf_sequence_check_output(args.output_dir, (const char *const *)inputs, input_count,
                                 args.options.force || args.options.resume, &err) != MF_OK) {
        code = cli_fail_output(&err);
        goto cleanup;
    }
    if (!args.rig_path) {
        code = rig_automatically(&args, inputs, input_count, rig_json, rig_png, &autorig);
        if (code != CLI_EXIT_OK)
            goto cleanup;
        rest = autorig.rig;
        sprintf(rig_name, "%s" AUTOMATIC, rig_json); /* messages name the rig's file */
    }
    progress_state progress = {{0}, 0, args.rig_path ? NULL : &autorig, rig_png, inputs[0]};
    cli_progress_begin(&progress.bar, "run");
    args.options.progress = on_progress;
    args.options.progress_user = &progress;
    args.options.cancel = run_cancelled;
    args.options.rig_name = args.rig_path ? args.rig_path : rig_name;
    args.options.labels_name = args.labels_path;
    saved_signals saved;
    catch_stop_signals(&saved);
    mf_sequence_summary summary;
    mf_status status = mf_sequence_run((const char *const *)inputs, input_count, &rest, labels, label_count,
                                       args.output_dir, &args.options, &summary, &err);
    restore_signals(&saved);
    cli_progress_end(&progress.bar);
    if (summary.grid.lattice.voxel_size > 0) /* the bounds pass finished */
        cli_report_grid(&summary.grid, (const char *const *)inputs);
    if (status != MF_OK && stop_signal) {
        cli_error("interrupted (%s)", stop_signal == SIGINT ? "SIGINT" : "SIGTERM");
        report_partial_run(&args, &summary, 1);
        code = 128 + stop_signal;
        goto cleanup;
    }
    if (status != MF_OK) {
        code = summary.failed_writing ? cli_fail_output(&err) : cli_fail_input(&err);
        report_partial_run(&args, &summary, 0);
        goto cleanup;
    }
    report_run(&args, &summary, progress.crowded_frames);
    if (args.preview_path)
        code = write_preview(&args, &rest, &summary);
cleanup:
    cli_autorig_release(&autorig);
    free(rig_name);
    free(rig_png);
    free(rig_json);
    free(labels);
    cli_free_paths(inputs, input_count);
    return code;
}
