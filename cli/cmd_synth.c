/* midframe synth: writes a synthetic time-varying mesh with its ground truth. */
#include <getopt.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"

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
            "      --build NAME        slim, average or broad (default: average)\n"
            "      --amplitude A       scales every angle and the travel, 0.01..2 (default: 1)\n"
            "      --resolution N      grid cells along the height (default: 160)\n"
            "      --seed S            seed of the per-frame grid offsets (default: 0)\n"
            "      --threads N         frames made in parallel (default: all cores; the files\n"
            "                          do not depend on it)\n"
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

/* A frame file numbered past the new sequence would look like part of it. */
static void warn_about_stale_frames(const char *dir, int frames)
{
    char path[4096];
    struct stat info;
    snprintf(path, sizeof path, "%s/frame_%04d.ply", dir, frames);
    if (stat(path, &info) == 0)
        cli_warning("%s is left from an earlier, longer sequence", path);
}

int cmd_synth(int argc, char **argv); /* called from main.c */

int cmd_synth(int argc, char **argv)
{
    enum { OPT_FPS = 256, OPT_HEIGHT, OPT_BUILD, OPT_AMPLITUDE, OPT_RESOLUTION, OPT_SEED, OPT_THREADS };
    static const struct option options[] = {
        {"output", required_argument, NULL, 'o'},
        {"motion", required_argument, NULL, 'm'},
        {"frames", required_argument, NULL, 'n'},
        {"fps", required_argument, NULL, OPT_FPS},
        {"height", required_argument, NULL, OPT_HEIGHT},
        {"build", required_argument, NULL, OPT_BUILD},
        {"amplitude", required_argument, NULL, OPT_AMPLITUDE},
        {"resolution", required_argument, NULL, OPT_RESOLUTION},
        {"seed", required_argument, NULL, OPT_SEED},
        {"threads", required_argument, NULL, OPT_THREADS},
        {"quiet", no_argument, NULL, 'q'},
        {"verbose", no_argument, NULL, 'v'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    mf_synth_options so;
    mf_synth_options_default(&so);
    const char *dir = NULL;
    int threads = 0, c;
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":o:m:n:qvh", options, NULL)) != -1) {
        int value;
        switch (c) {
        case 'o': dir = optarg; break;
        case 'm':
            value = mf_synth_motion_from_name(optarg);
            if (value < 0)
                return cli_usage_error("synth", "unknown motion '%s' (arms, walk, turn, dance)", optarg);
            so.motion = (mf_synth_motion)value;
            break;
        case 'n':
            if (cli_parse_int("synth", "--frames", optarg, 1, 1000000, &so.frames))
                return CLI_EXIT_USAGE;
            break;
        case OPT_FPS:
            if (cli_parse_double("synth", "--fps", optarg, 0.001, 1e6, &so.fps))
                return CLI_EXIT_USAGE;
            break;
        case OPT_HEIGHT:
            if (cli_parse_double("synth", "--height", optarg, 0.01, 1000, &so.height))
                return CLI_EXIT_USAGE;
            break;
        case OPT_BUILD:
            value = mf_synth_build_from_name(optarg);
            if (value < 0)
                return cli_usage_error("synth", "unknown build '%s' (slim, average, broad)", optarg);
            so.build = (mf_synth_build)value;
            break;
        case OPT_AMPLITUDE:
            if (cli_parse_double("synth", "--amplitude", optarg, 0.01, 2, &so.amplitude))
                return CLI_EXIT_USAGE;
            break;
        case OPT_RESOLUTION:
            if (cli_parse_int("synth", "--resolution", optarg, 8, 2048, &so.resolution))
                return CLI_EXIT_USAGE;
            break;
        case OPT_SEED:
            if (parse_seed(optarg, &so.seed))
                return cli_usage_error("synth", "--seed expects a non-negative integer, not '%s'", optarg);
            break;
        case OPT_THREADS:
            if (cli_parse_int("synth", "--threads", optarg, 1, 1024, &threads))
                return CLI_EXIT_USAGE;
            break;
        case 'q': cli_verbosity = 0; break;
        case 'v': cli_verbosity++; break;
        case 'h': print_usage(stdout); return CLI_EXIT_OK;
        case ':': return cli_usage_error("synth", "option '%s' needs a value", argv[optind - 1]);
        default: return cli_usage_error("synth", "unknown option '%s'", argv[optind - 1]);
        }
    }
    if (optind < argc)
        return cli_usage_error("synth", "unexpected argument '%s'", argv[optind]);
    if (!dir)
        return cli_usage_error("synth", "no output folder (-o DIR)");
    if (threads > 0)
        omp_set_num_threads(threads);

    mf_error err = {0};
    mf_synth *synth = NULL;
    if (mf_synth_create(&so, &synth, &err) != MF_OK) {
        int code = err.status == MF_ERROR_INVALID ? cli_usage_error("synth", "%s", err.message)
                                                  : cli_fail_output(&err);
        return code;
    }
    mf_synth_get_options(synth, &so);
    warn_about_stale_frames(dir, so.frames);
    progress_state state = {.dir = dir};
    cli_progress_begin(&state.bar, "synth");
    double start = cli_now_seconds();
    mf_status status = mf_synth_write(synth, dir, report_frame, &state, &err);
    cli_progress_end(&state.bar);
    mf_synth_free(synth);
    if (status != MF_OK)
        return cli_fail_output(&err);
    cli_log(1, "wrote %d frames (%s, %s build, %.2f m, %d cells along the height) to %s in %.2f s", so.frames,
            mf_synth_motion_name(so.motion), mf_synth_build_name(so.build), so.height, so.resolution, dir,
            cli_now_seconds() - start);
    return CLI_EXIT_OK;
}
