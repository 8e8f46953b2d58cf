/* midframe run: the whole job. Tracks the body through the input frames and
 * writes the up-converted sequence (inputs and mid-frames) plus motion.json,
 * streaming through mf_sequence_run (with the endpoint refinement and colour
 * blending of refine.c by default; --refine off --color keep and the paper's
 * search and interpolation options give the paper's method); optionally a
 * contact sheet preview. */
#include <getopt.h>
#include <math.h>
#include <omp.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static void print_usage(FILE *out)
{
    fprintf(out,
            "usage: midframe run --rig RIG [OPTIONS] INPUT... -o OUTDIR\n"
            "\n"
            "Raises the frame rate of a time-varying mesh: tracks the 10-segment body model\n"
            "through the INPUT frames (files in time order, or one directory taken in\n"
            "natural order) and writes OUTDIR/frame_000000.ply ... (frames at input times\n"
            "are the inputs themselves, the others are mid-frames built from the earlier\n"
            "input of their pair) and OUTDIR/motion.json (the tracked motion).\n"
            "\n"
            "body:\n"
            "  -r, --rig FILE          frame 0's joints (midframe-rig/1), required\n"
            "  -l, --labels FILE       frame 0's segment per vertex; default: from the rig's bones\n"
            "timing:\n"
            "  -k, --factor K          K output frames per input frame (K-1 mid-frames a pair);\n"
            "                          default 3\n"
            "      --fps-in A          input frame rate (also written to motion.json); default 8\n"
            "      --fps-out B         output frame rate: output frame k is at input time k*A/B;\n"
            "                          with --fps-in instead of --factor, any ratio (25 -> 60)\n"
            "mid-frames:\n"
            "      --paper             the paper's method: --cost one-sided --voxels all\n"
            "                          --passes 1 --recover off --interp linear --blend 0\n"
            "                          --refine off --color keep (later options still apply)\n"
            "      --interp MODE       rigid (slerp per segment, limbs keep their length) or\n"
            "                          linear (the paper's Eq. 3); default rigid\n"
            "      --timing MODE       smooth (rigid mid-frames follow a Catmull-Rom spline\n"
            "                          through the poses of the inputs around the pair) or\n"
            "                          constant (constant speed from t1 to t2); default smooth\n"
            "      --blend W           joint blend width in voxels; 0 = hard assignment (the\n"
            "                          paper's); default 1.5\n"
            "      --refine on|off     non-rigid endpoint refinement: the fraction s of each\n"
            "                          vertex's offset to mesh t2's surface at s = 1 is added to\n"
            "                          the articulated motion, so mid-frames arrive on t2;\n"
            "                          off = the paper's; default on\n"
            "      --refine-distance V matches farther than V voxels are outliers; default 10\n"
            "      --refine-normal C   matches whose normals' cosine is below C are outliers;\n"
            "                          -1 = no normal test; default 0.3\n"
            "      --refine-smooth N   Laplacian passes over the offsets per round (0 = none);\n"
            "                          default 2\n"
            "      --refine-iterations N\n"
            "                          match-and-smooth rounds; default 6\n"
            "      --color MODE        keep (mesh t1's colours, the paper's) or blend (towards\n"
            "                          mesh t2's colour under each vertex by s); default blend\n"
            "      --endpoint-stats    score each pair's s = 1 mesh against mesh t2 (Chamfer,\n"
            "                          without and with the refinement; -v per pair); slower\n"
            "volume:\n"
            "      --resolution N      voxels along the longest side of the sequence box; default 128\n"
            "      --voxel-size S      voxel edge in mesh units (instead of --resolution)\n"
            "      --margin M          empty voxels around the box; default 8\n"
            "      --distance METRIC   l1 (the paper's 6-neighbour) or euclidean; default l1\n"
            "search:\n"
            "      --cost COST         two-sided or one-sided (the paper's); default two-sided\n"
            "      --reverse-weight W  weight of the two-sided mirror term; default 2\n"
            "      --cap C             mirror term cap in voxels; default 8\n"
            "      --sample MODE       nearest (the paper's) or trilinear; default nearest\n"
            "      --search MODE       gradient (the paper's) or full; default gradient\n"
            "      --step DEG          angle step of the search; default 2\n"
            "      --range DEG         half-width of the full search; default 30\n"
            "      --max-iterations N  window moves per descent; default 50\n"
            "      --voxels WHICH      reference voxels of the one-sided term: surface or all\n"
            "                          (the paper's); default surface\n"
            "      --passes N          sweeps over the body per frame (1 = the paper's); default 3\n"
            "      --recover T         lost-limb recovery: wide search for a limb whose cost per\n"
            "                          voxel exceeds T after the first sweep; off = never (the\n"
            "                          paper's); default 2\n"
            "      --recover-range DEG half-width of that search per Euler angle; default 90\n"
            "      --recover-step DEG  its angle step, a multiple of --step; default 16\n"
            "      --predict           start each frame from a constant-velocity guess\n"
            "      --threads N         OpenMP threads; default: the OpenMP default\n"
            "output:\n"
            "  -o, --output DIR        output folder (created; must not hold an input), required\n"
            "  -f, --format FORMAT     ply (binary), obj or off; default ply\n"
            "      --force             overwrite the files of an earlier run in DIR\n"
            "      --preview FILE      also write a PNG contact sheet of the first two pairs\n"
            "  -q, --quiet             print errors only (no progress bar)\n"
            "  -v, --verbose           per-frame timing and diagnostics on stderr\n"
            "  -h, --help              show this help and exit\n"
            "\n"
            "\n"
            "A run that stops early (a bad frame, a failed write, Ctrl-C) leaves its output\n"
            "frames so far, each complete, and no motion.json: motion.json is written last.\n"
            "SIGINT or SIGTERM stops the run after the step in progress (a second one at once).\n"
            "\n"
            "exit codes: 0 ok, 1 usage, 2 bad input, 3 output failure, 4 internal error,\n"
            "            130 interrupted (SIGINT), 143 terminated (SIGTERM)\n");
}

enum {
    OPT_FPS_IN = 256,
    OPT_FPS_OUT,
    OPT_INTERP,
    OPT_BLEND,
    OPT_RESOLUTION,
    OPT_VOXEL_SIZE,
    OPT_MARGIN,
    OPT_DISTANCE,
    OPT_COST,
    OPT_REVERSE_WEIGHT,
    OPT_CAP,
    OPT_SAMPLE,
    OPT_SEARCH,
    OPT_STEP,
    OPT_RANGE,
    OPT_MAX_ITERATIONS,
    OPT_PREDICT,
    OPT_THREADS,
    OPT_FORCE,
    OPT_PREVIEW,
    OPT_REFINE,
    OPT_REFINE_DISTANCE,
    OPT_REFINE_NORMAL,
    OPT_REFINE_SMOOTH,
    OPT_REFINE_ITERATIONS,
    OPT_COLOR,
    OPT_ENDPOINT_STATS,
    OPT_TIMING,
    OPT_VOXELS,
    OPT_PASSES,
    OPT_RECOVER,
    OPT_RECOVER_RANGE,
    OPT_RECOVER_STEP,
    OPT_PAPER
};

/* Everything the command line chose. */
typedef struct run_args {
    const char *rig_path, *labels_path, *output_dir, *preview_path;
    int factor;          /* 0: not given */
    double fps_in, fps_out;
    double blend;
    int blend_given;
    int threads;
    mf_sequence_options options;
} run_args;

/* Maps a word to a value from a table; non-zero when it is not there. */
static int pick(const char *text, const char *const *names, int count, int *out)
{
    for (int i = 0; i < count; i++) {
        if (strcmp(text, names[i]) == 0) {
            *out = i;
            return 0;
        }
    }
    return 1;
}

static int parse_choice(const char *option, const char *text, const char *const *names, int count, int *out)
{
    if (!pick(text, names, count, out))
        return 0;
    char expected[256] = "";
    for (int i = 0; i < count; i++) {
        strncat(expected, names[i], sizeof expected - strlen(expected) - 1);
        if (i + 1 < count)
            strncat(expected, i + 2 == count ? " or " : ", ", sizeof expected - strlen(expected) - 1);
    }
    cli_usage_error("run", "%s expects %s, not '%s'", option, expected, text);
    return 1;
}

static int parse_option(int c, const char *value, run_args *args)
{
    static const char *const interp_names[] = {"rigid", "linear"};
    static const char *const timing_names[] = {"smooth", "constant"};
    static const char *const voxels_names[] = {"surface", "all"};
    static const char *const distance_names[] = {"l1", "euclidean"};
    static const char *const cost_names[] = {"two-sided", "one-sided"};
    static const char *const sample_names[] = {"nearest", "trilinear"};
    static const char *const search_names[] = {"gradient", "full"};
    static const char *const format_names[] = {"ply", "obj", "off"};
    static const char *const switch_names[] = {"on", "off"};
    static const char *const color_names[] = {"keep", "blend"};
    static const mf_mesh_format formats[] = {MF_MESH_FORMAT_PLY, MF_MESH_FORMAT_OBJ, MF_MESH_FORMAT_OFF};
    mf_sequence_options *o = &args->options;
    int choice = 0;
    switch (c) {
    case 'r': args->rig_path = value; return 0;
    case 'l': args->labels_path = value; return 0;
    case 'o': args->output_dir = value; return 0;
    case 'k': return cli_parse_int("run", "--factor", value, 1, 1000, &args->factor);
    case 'f':
        if (parse_choice("--format", value, format_names, 3, &choice))
            return 1;
        o->format = formats[choice];
        return 0;
    case OPT_FPS_IN: return cli_parse_double("run", "--fps-in", value, 1e-3, 1000, &args->fps_in);
    case OPT_FPS_OUT: return cli_parse_double("run", "--fps-out", value, 1e-3, 1000, &args->fps_out);
    case OPT_INTERP:
        if (parse_choice("--interp", value, interp_names, 2, &choice))
            return 1;
        o->interpolate.mode = (mf_interp_mode)choice;
        return 0;
    case OPT_BLEND:
        args->blend_given = 1;
        return cli_parse_double("run", "--blend", value, 0, 100, &args->blend);
    case OPT_RESOLUTION: return cli_parse_int("run", "--resolution", value, 8, 4096, &o->grid.resolution);
    case OPT_VOXEL_SIZE: return cli_parse_double("run", "--voxel-size", value, 1e-9, 1e9, &o->grid.voxel_size);
    case OPT_MARGIN: {
        int margin = 0;
        if (cli_parse_int("run", "--margin", value, 0, 1000, &margin))
            return 1;
        o->grid.margin = margin == 0 ? -1 : margin; /* the library reads 0 as its default */
        return 0;
    }
    case OPT_DISTANCE:
        if (parse_choice("--distance", value, distance_names, 2, &choice))
            return 1;
        o->metric = (mf_distance_metric)choice;
        return 0;
    case OPT_COST:
        if (parse_choice("--cost", value, cost_names, 2, &choice))
            return 1;
        o->track.cost = (mf_track_cost)choice;
        return 0;
    case OPT_REVERSE_WEIGHT:
        return cli_parse_double("run", "--reverse-weight", value, 1e-6, 1000, &o->track.reverse_weight);
    case OPT_CAP: return cli_parse_double("run", "--cap", value, 1e-6, 1000, &o->track.cap);
    case OPT_SAMPLE:
        if (parse_choice("--sample", value, sample_names, 2, &choice))
            return 1;
        o->track.sample = (mf_track_sample)choice;
        return 0;
    case OPT_SEARCH:
        if (parse_choice("--search", value, search_names, 2, &choice))
            return 1;
        o->track.search = (mf_track_search)choice;
        return 0;
    case OPT_STEP: return cli_parse_double("run", "--step", value, 0.01, 45, &o->track.step_degrees);
    case OPT_RANGE: return cli_parse_double("run", "--range", value, 0.01, 180, &o->track.range_degrees);
    case OPT_MAX_ITERATIONS:
        return cli_parse_int("run", "--max-iterations", value, 1, 100000, &o->track.max_iterations);
    case OPT_PREDICT: o->track.predict = 1; return 0;
    case OPT_THREADS: return cli_parse_int("run", "--threads", value, 1, 1024, &args->threads);
    case OPT_FORCE: o->force = 1; return 0;
    case OPT_PREVIEW: args->preview_path = value; return 0;
    case OPT_REFINE:
        if (parse_choice("--refine", value, switch_names, 2, &choice))
            return 1;
        o->refine = choice == 0 ? MF_REFINE_ON : MF_REFINE_OFF;
        return 0;
    case OPT_REFINE_DISTANCE:
        return cli_parse_double("run", "--refine-distance", value, 1e-3, 1000, &o->refine_options.max_distance);
    case OPT_REFINE_NORMAL: {
        double cosine = 0;
        if (cli_parse_double("run", "--refine-normal", value, -1, 1, &cosine))
            return 1;
        /* The library reads 0 as its default and anything <= -1 as no test. */
        o->refine_options.min_normal_dot = cosine == 0 ? 1e-12 : cosine;
        return 0;
    }
    case OPT_REFINE_SMOOTH: {
        int passes = 0;
        if (cli_parse_int("run", "--refine-smooth", value, 0, 1000, &passes))
            return 1;
        o->refine_options.smoothing_passes = passes == 0 ? -1 : passes;
        return 0;
    }
    case OPT_REFINE_ITERATIONS:
        return cli_parse_int("run", "--refine-iterations", value, 1, 100, &o->refine_options.iterations);
    case OPT_COLOR:
        if (parse_choice("--color", value, color_names, 2, &choice))
            return 1;
        o->color = choice == 0 ? MF_COLOR_KEEP : MF_COLOR_BLEND;
        return 0;
    case OPT_ENDPOINT_STATS: o->measure_endpoints = 1; return 0;
    case OPT_PAPER:
        /* Xu, Yamasaki and Aizawa's settings; options after it still apply. */
        cli_set_paper_tracking(&o->track);
        o->interpolate.mode = MF_INTERP_LINEAR;
        o->interpolate.timing = MF_INTERP_TIMING_CONSTANT;
        args->blend_given = 1;
        args->blend = 0;
        o->refine = MF_REFINE_OFF;
        o->color = MF_COLOR_KEEP;
        return 0;
    case OPT_TIMING:
        if (parse_choice("--timing", value, timing_names, 2, &choice))
            return 1;
        o->interpolate.timing = (mf_interp_timing)choice;
        return 0;
    case OPT_VOXELS:
        if (parse_choice("--voxels", value, voxels_names, 2, &choice))
            return 1;
        o->track.voxels = (mf_track_voxels)choice;
        return 0;
    case OPT_PASSES: return cli_parse_int("run", "--passes", value, 1, 100, &o->track.passes);
    case OPT_RECOVER: return cli_parse_recover("run", value, &o->track.recover_threshold);
    case OPT_RECOVER_RANGE:
        return cli_parse_double("run", "--recover-range", value, 1, 180, &o->track.recover_range_degrees);
    case OPT_RECOVER_STEP:
        return cli_parse_double("run", "--recover-step", value, 0.01, 90, &o->track.recover_step_degrees);
    }
    return 1;
}

/* Timing, blend and threads, once every option is known. */
static int finish_options(run_args *args)
{
    mf_sequence_options *o = &args->options;
    if (args->factor && args->fps_out > 0)
        return cli_usage_error("run", "give either --factor or --fps-out, not both");
    if (args->fps_out > 0) {
        if (!(args->fps_in > 0))
            return cli_usage_error("run", "--fps-out needs --fps-in");
        mf_error err = {0};
        if (mf_timing_from_fps(args->fps_in, args->fps_out, &o->timing, &err) != MF_OK)
            return cli_usage_error("run", "%s", err.message);
    } else {
        mf_timing_from_factor(args->factor ? (uint32_t)args->factor : 3, &o->timing);
    }
    o->fps_in = args->fps_in;
    if (args->blend_given) {
        if (args->blend == 0)
            o->hard_assignment = 1;
        else
            o->blend_voxels = args->blend;
    }
    if (args->threads > 0) {
        omp_set_num_threads(args->threads);
        o->track.threads = args->threads;
    }
    if (!args->rig_path)
        return cli_usage_error("run", "--rig is required");
    if (!args->output_dir)
        return cli_usage_error("run", "-o OUTDIR is required");
    return 0;
}

/* ------------------------------------------------------------ progress */

typedef struct progress_state {
    cli_progress bar;
    size_t crowded_frames; /* frames with a segment mostly inside another */
} progress_state;

#define INSIDE_SHARE_WARNING 0.3

static int on_progress(void *user, const mf_sequence_progress *p)
{
    progress_state *state = user;
    const mf_motion_frame *frame = p->frame;
    int crowded = 0;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        crowded |= frame->inside_share[s] > INSIDE_SHARE_WARNING;
    state->crowded_frames += (size_t)crowded;
    if (cli_verbosity >= 2) {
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

/* What is left after a run that stopped early. */
static void report_partial_run(const run_args *args, const mf_sequence_summary *summary)
{
    if (summary->output_count == 0) {
        cli_log(1, "midframe: no output frame was written");
        return;
    }
    char last[64];
    mf_sequence_frame_name(summary->output_count - 1, args->options.format, last, sizeof last);
    cli_log(1, "midframe: %s/ holds the %llu complete output frames up to %s; no motion.json (the run did not "
            "finish)", args->output_dir, (unsigned long long)summary->output_count, last);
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
            mf_timing_locate(&o->timing, k, &input, &s, &is_input);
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

/* ------------------------------------------------------------- command */

int cmd_run(int argc, char **argv); /* called from main.c */

int cmd_run(int argc, char **argv)
{
    static const struct option long_options[] = {
        {"rig", required_argument, NULL, 'r'},
        {"labels", required_argument, NULL, 'l'},
        {"output", required_argument, NULL, 'o'},
        {"factor", required_argument, NULL, 'k'},
        {"fps-in", required_argument, NULL, OPT_FPS_IN},
        {"fps-out", required_argument, NULL, OPT_FPS_OUT},
        {"interp", required_argument, NULL, OPT_INTERP},
        {"blend", required_argument, NULL, OPT_BLEND},
        {"resolution", required_argument, NULL, OPT_RESOLUTION},
        {"voxel-size", required_argument, NULL, OPT_VOXEL_SIZE},
        {"margin", required_argument, NULL, OPT_MARGIN},
        {"distance", required_argument, NULL, OPT_DISTANCE},
        {"cost", required_argument, NULL, OPT_COST},
        {"reverse-weight", required_argument, NULL, OPT_REVERSE_WEIGHT},
        {"cap", required_argument, NULL, OPT_CAP},
        {"sample", required_argument, NULL, OPT_SAMPLE},
        {"search", required_argument, NULL, OPT_SEARCH},
        {"step", required_argument, NULL, OPT_STEP},
        {"range", required_argument, NULL, OPT_RANGE},
        {"max-iterations", required_argument, NULL, OPT_MAX_ITERATIONS},
        {"predict", no_argument, NULL, OPT_PREDICT},
        {"threads", required_argument, NULL, OPT_THREADS},
        {"format", required_argument, NULL, 'f'},
        {"force", no_argument, NULL, OPT_FORCE},
        {"preview", required_argument, NULL, OPT_PREVIEW},
        {"refine", required_argument, NULL, OPT_REFINE},
        {"refine-distance", required_argument, NULL, OPT_REFINE_DISTANCE},
        {"refine-normal", required_argument, NULL, OPT_REFINE_NORMAL},
        {"refine-smooth", required_argument, NULL, OPT_REFINE_SMOOTH},
        {"refine-iterations", required_argument, NULL, OPT_REFINE_ITERATIONS},
        {"color", required_argument, NULL, OPT_COLOR},
        {"endpoint-stats", no_argument, NULL, OPT_ENDPOINT_STATS},
        {"timing", required_argument, NULL, OPT_TIMING},
        {"paper", no_argument, NULL, OPT_PAPER},
        {"voxels", required_argument, NULL, OPT_VOXELS},
        {"passes", required_argument, NULL, OPT_PASSES},
        {"recover", required_argument, NULL, OPT_RECOVER},
        {"recover-range", required_argument, NULL, OPT_RECOVER_RANGE},
        {"recover-step", required_argument, NULL, OPT_RECOVER_STEP},
        {"quiet", no_argument, NULL, 'q'},
        {"verbose", no_argument, NULL, 'v'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    run_args args;
    memset(&args, 0, sizeof args);
    int c;
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":r:l:o:k:f:qvh", long_options, NULL)) != -1) {
        switch (c) {
        case 'q': cli_verbosity = 0; break;
        case 'v': cli_verbosity++; break;
        case 'h': print_usage(stdout); return CLI_EXIT_OK;
        case ':': return cli_usage_error("run", "option '%s' needs a value", argv[optind - 1]);
        case '?': return cli_usage_error("run", "unknown option '%s'", argv[optind - 1]);
        default:
            if (parse_option(c, optarg, &args))
                return CLI_EXIT_USAGE;
        }
    }
    int code = finish_options(&args);
    if (code)
        return code;
    if (optind >= argc)
        return cli_usage_error("run", "no INPUT frames given");

    char **inputs = NULL;
    size_t input_count = 0;
    code = cli_collect_inputs(argc - optind, argv + optind, &inputs, &input_count);
    if (code)
        return code;
    mf_error err = {0};
    mf_rig rest;
    uint8_t *labels = NULL;
    size_t label_count = 0;
    if (mf_rig_read(args.rig_path, &rest, &err) != MF_OK ||
        (args.labels_path && mf_labels_read(args.labels_path, &labels, &label_count, &err) != MF_OK)) {
        code = cli_fail_input(&err);
        goto cleanup;
    }
    /* Refuse a bad output folder before any work. */
    if (mf_sequence_check_output(args.output_dir, (const char *const *)inputs, input_count, args.options.force,
                                 &err) != MF_OK) {
        code = cli_fail_output(&err);
        goto cleanup;
    }
    progress_state progress = {{0}, 0};
    cli_progress_begin(&progress.bar, "run");
    args.options.progress = on_progress;
    args.options.progress_user = &progress;
    args.options.cancel = run_cancelled;
    saved_signals saved;
    catch_stop_signals(&saved);
    mf_sequence_summary summary;
    mf_status status = mf_sequence_run((const char *const *)inputs, input_count, &rest, labels, label_count,
                                       args.output_dir, &args.options, &summary, &err);
    restore_signals(&saved);
    cli_progress_end(&progress.bar);
    if (status != MF_OK && stop_signal) {
        cli_error("interrupted (%s)", stop_signal == SIGINT ? "SIGINT" : "SIGTERM");
        report_partial_run(&args, &summary);
        code = 128 + stop_signal;
        goto cleanup;
    }
    if (status != MF_OK) {
        code = summary.failed_writing ? cli_fail_output(&err) : cli_fail_input(&err);
        report_partial_run(&args, &summary);
        goto cleanup;
    }
    if (progress.crowded_frames)
        cli_warning("%zu of %zu frames have a segment with over %.0f%% of its voxels inside another one "
                    "(a limb captured by the torso?); see inside_share in %s/motion.json",
                    progress.crowded_frames, input_count, 100 * INSIDE_SHARE_WARNING, args.output_dir);
    cli_log(1, "%zu input frames -> %llu output frames in %s (grid %dx%dx%d, voxel %.4g; %.2f s, %.3f s a frame)",
            input_count, (unsigned long long)summary.output_count, args.output_dir, summary.grid.dims[0],
            summary.grid.dims[1], summary.grid.dims[2], summary.grid.voxel_size, summary.total_ms / 1e3,
            summary.total_ms / 1e3 / (double)input_count);
    if (!isnan(summary.endpoint_chamfer_before))
        cli_log(1, "mid-frames at s = 1 against the next input: mean chamfer %.6g articulated, %.6g refined",
                summary.endpoint_chamfer_before, summary.endpoint_chamfer_after);
    if (cli_verbosity >= 2) {
        for (int s = 0; s < MF_STAGE_COUNT; s++)
            cli_log(2, "  %-12s %9.1f ms", mf_sequence_stage_name(s), summary.stage_ms[s]);
    }
    if (args.preview_path)
        code = write_preview(&args, &rest, &summary);
cleanup:
    free(labels);
    cli_free_paths(inputs, input_count);
    return code;
}
