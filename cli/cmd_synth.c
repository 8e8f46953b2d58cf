/* midframe synth: writes a synthetic time-varying mesh with its ground truth. */
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "options.h"

static void print_usage(FILE *out)
{
    fprintf(out,
            "usage: midframe synth [OPTIONS] -o DIR\n"
            "\n"
            "Writes a synthetic time-varying mesh of a moving human into DIR: every frame\n"
            "extracted on its own (marching cubes on a randomly shifted grid), so frames\n"
            "share no vertices, with exact ground truth:\n"
            "  frame_0000.ply ...  binary little-endian PLY, float xyz, uchar rgb\n"
            "  rig.json            frame 0's joints and segment ends (midframe-rig/1)\n"
            "  labels.txt          frame 0's segment index per vertex (0 torso ... 9 right_shin)\n"
            "  joints.json         joints, ends and rotations of every frame (midframe-joints/1)\n"
            "Metres, y up, the subject faces +z, its left is +x.\n"
            "\n"
            "options:\n"
            "  -o, --output DIR        output folder, created when missing (required)\n"
            "  -m, --motion NAME       arms, walk, turn or dance (default: arms)\n"
            "                            arms:  both arms from the sides up by 120 deg and back\n"
            "                            walk:  one gait cycle, legs +-30 deg, arm swing, travel\n"
            "                            turn:  torso yaw of 90 deg with a bend and a step\n"
            "                            dance: every segment at once, limbs crossing in front\n"
            "  -n, --frames N          frames; the motion plays once over them (default: 60)\n"
            "      --fps F             frames per second written to joints.json (default: 30)\n"
            "      --height M          body height in metres (default: 1.7)\n"
            "  -p, --pose NAME         frame 0's pose; the motion plays from it (default: stand)\n"
            "                            stand:    arms 20 deg out, legs slightly apart\n"
            "                            a-pose:   arms 45 deg out;  t-pose: arms level\n"
            "                            thighs:   arms straight down, hands on the thighs\n"
            "                            hips:     hands on the hips, elbows out\n"
            "                            crossed:  forearms crossed in front of the chest\n"
            "                            together: legs together, touching\n"
            "                            step:     a stride, one thigh forward, one back\n"
            "                            crouch:   hips and knees bent, torso leaning forward\n"
            "      --outfit NAME       none, dress or coat (default: none); part of the\n"
            "                          surface, the true joints are the body's\n"
            "                            dress: a skirt from the hips to below the knees\n"
            "                            coat:  a loose jacket over the torso and arms\n"
            "      --build NAME        slim, average or broad (default: average)\n"
            "      --amplitude A       scales every angle and the travel, 0.01..2 (default: 1)\n"
            "      --resolution N      grid cells along the height (default: 160)\n"
            "      --seed S            seed of the per-frame grid offsets (default: 0)\n"
            "      --threads N         frames made in parallel (default: the cores not busy\n"
            "                          with other processes; the files do not depend on it)\n"
            "  -q, --quiet             print errors only\n"
            "  -v, --verbose           print a line per frame\n"
            "  -h, --help              show this help and exit\n"
            "\n"
            "exit codes: 0 ok, 1 usage, 3 output failure, 4 internal error\n");
}

typedef struct progress_state {
    cli_progress bar;
    const char *dir;
} progress_state;

static int report_frame(void *user, size_t done, size_t total)
{
    progress_state *state = user;
    cli_log(2, "wrote %s/frame_%04zu.ply (%zu of %zu)", state->dir, done - 1, done, total);
    cli_progress_update(&state->bar, done, total);
    return 0;
}

static int parse_seed(const char *text, uint64_t *out)
{
    char *end = NULL;
    if (!*text || *text == '-')
        return 1;
    unsigned long long value = strtoull(text, &end, 0);
    if (*end != '\0')
        return 1;
    *out = (uint64_t)value;
    return 0;
}

/* An earlier sequence in the folder is replaced (mf_synth_write removes its
 * frames first): said, since its files go. */
static void warn_about_earlier_sequence(const char *dir)
{
    char path[4096];
    struct stat info;
    snprintf(path, sizeof path, "%s/frame_0000.ply", dir);
    if (stat(path, &info) == 0)
        cli_warning("%s: the earlier sequence there is replaced (its frames are removed first)", dir);
}

int cmd_synth(int argc, char **argv); /* called from main.c */

/* Everything the command line asked for. */
typedef struct synth_args {
    const char *dir;
    int threads;
    mf_synth_options synth;
} synth_args;

static int parse_motion(const char *command, const cli_option *option, const char *text, void *field)
{
    (void)option;
    int value = mf_synth_motion_from_name(text);
    if (value < 0)
        return cli_usage_error(command, "unknown motion '%s' (arms, walk, turn, dance)", text);
    *(mf_synth_motion *)field = (mf_synth_motion)value;
    return 0;
}

static int parse_pose(const char *command, const cli_option *option, const char *text, void *field)
{
    (void)option;
    int value = mf_synth_start_pose_from_name(text);
    if (value < 0)
        return cli_usage_error(command,
                               "unknown pose '%s' (stand, a-pose, t-pose, thighs, hips, crossed, together, step, "
                               "crouch)", text);
    *(mf_synth_start_pose *)field = (mf_synth_start_pose)value;
    return 0;
}

static int parse_outfit(const char *command, const cli_option *option, const char *text, void *field)
{
    (void)option;
    int value = mf_synth_outfit_from_name(text);
    if (value < 0)
        return cli_usage_error(command, "unknown outfit '%s' (none, dress, coat)", text);
    *(mf_synth_outfit *)field = (mf_synth_outfit)value;
    return 0;
}

static int parse_build(const char *command, const cli_option *option, const char *text, void *field)
{
    (void)option;
    int value = mf_synth_build_from_name(text);
    if (value < 0)
        return cli_usage_error(command, "unknown build '%s' (slim, average, broad)", text);
    *(mf_synth_build *)field = (mf_synth_build)value;
    return 0;
}

static int parse_seed_option(const char *command, const cli_option *option, const char *text, void *field)
{
    (void)option;
    if (parse_seed(text, field))
        return cli_usage_error(command, "--seed expects a non-negative integer, not '%s'", text);
    return 0;
}

#define ARG(field) CLI_TARGET_COMMAND, offsetof(synth_args, field)

/* The help is print_usage's; the table parses. */
static const cli_option synth_options[] = {
    {"output", 'o', "DIR", CLI_STRING, ARG(dir), 0, 0, NULL, NULL, NULL, NULL},
    {"motion", 'm', "NAME", CLI_CUSTOM, ARG(synth.motion), 0, 0, NULL, NULL, parse_motion, NULL},
    {"frames", 'n', "N", CLI_INT, ARG(synth.frames), 1, 1000000, NULL, NULL, NULL, NULL},
    {"fps", 0, "F", CLI_DOUBLE, ARG(synth.fps), 0.001, 1e6, NULL, NULL, NULL, NULL},
    {"height", 0, "M", CLI_DOUBLE, ARG(synth.height), 0.01, 1000, NULL, NULL, NULL, NULL},
    {"pose", 'p', "NAME", CLI_CUSTOM, ARG(synth.start_pose), 0, 0, NULL, NULL, parse_pose, NULL},
    {"outfit", 0, "NAME", CLI_CUSTOM, ARG(synth.outfit), 0, 0, NULL, NULL, parse_outfit, NULL},
    {"build", 0, "NAME", CLI_CUSTOM, ARG(synth.build), 0, 0, NULL, NULL, parse_build, NULL},
    {"amplitude", 0, "A", CLI_DOUBLE, ARG(synth.amplitude), 0.01, 2, NULL, NULL, NULL, NULL},
    {"resolution", 0, "N", CLI_INT, ARG(synth.resolution), 8, 2048, NULL, NULL, NULL, NULL},
    {"seed", 0, "S", CLI_CUSTOM, ARG(synth.seed), 0, 0, NULL, NULL, parse_seed_option, NULL},
    {"threads", 0, "N", CLI_INT, ARG(threads), 1, 1024, NULL, NULL, NULL, NULL},
    {"quiet", 'q', NULL, CLI_CUSTOM, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, cli_parse_quiet, NULL},
    {"verbose", 'v', NULL, CLI_CUSTOM, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, cli_parse_verbose, NULL},
    {"help", 'h', NULL, CLI_FLAG, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, NULL, NULL},
    CLI_OPTION_END,
};

int cmd_synth(int argc, char **argv)
{
    static const cli_option *const tables[] = {synth_options, NULL};
    synth_args args;
    memset(&args, 0, sizeof args);
    mf_synth_options_default(&args.synth);
    cli_targets targets = {{NULL, NULL, NULL, NULL, &args}};
    cli_parsed parsed;
    int code = cli_parse_options("synth", argc, argv, tables, NULL, &targets, print_usage, &parsed);
    if (code || parsed.help)
        return code;
    if (parsed.first_operand < argc)
        return cli_usage_error("synth", "unexpected argument '%s'", argv[parsed.first_operand]);
    const char *dir = args.dir;
    mf_synth_options so = args.synth;
    if (!dir)
        return cli_usage_error("synth", "no output folder (-o DIR)");
    if (args.threads > 0)
        omp_set_num_threads(args.threads);

    mf_error err = {0};
    mf_synth *synth = NULL;
    if (mf_synth_create(&so, &synth, &err) != MF_OK) {
        return err.status == MF_ERROR_INVALID ? cli_usage_error("synth", "%s", err.message)
                                              : cli_fail_output(&err);
    }
    mf_synth_get_options(synth, &so);
    warn_about_earlier_sequence(dir);
    progress_state state = {.dir = dir};
    cli_progress_begin(&state.bar, "synth");
    double start = cli_now_seconds();
    mf_status status = mf_synth_write(synth, dir, report_frame, &state, &err);
    cli_progress_end(&state.bar);
    mf_synth_free(synth);
    if (status != MF_OK)
        return cli_fail_output(&err);
    cli_log(1, "wrote %d frames (%s from %s, outfit %s, %s build, %.2f m, %d cells along the height) to %s in %.2f s",
            so.frames, mf_synth_motion_name(so.motion), mf_synth_start_pose_name(so.start_pose),
            mf_synth_outfit_name(so.outfit), mf_synth_build_name(so.build), so.height, so.resolution, dir,
            cli_now_seconds() - start);
    return CLI_EXIT_OK;
}
