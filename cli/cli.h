/* Shared pieces of the midframe command-line program. */
#ifndef MF_CLI_H
#define MF_CLI_H

#include <stddef.h>
#include <stdio.h>

#include "midframe_tools.h"

/* Exit codes, the same for every command. */
enum {
    CLI_EXIT_OK = 0,
    CLI_EXIT_USAGE = 1,
    CLI_EXIT_INPUT = 2,
    CLI_EXIT_OUTPUT = 3,
    CLI_EXIT_INTERNAL = 4
};

/* The verbosity: -q gives 0, default 1, -v gives 2 (each -v adds one). */
int cli_verbosity(void);
void cli_set_verbosity(int level);

#if defined(__GNUC__)
#define CLI_PRINTF(fmt, args) __attribute__((format(printf, fmt, args)))
#else
#define CLI_PRINTF(fmt, args)
#endif

/* Prints "midframe: error: ..." on stderr. */
void cli_error(const char *format, ...) CLI_PRINTF(1, 2);
/* Prints "midframe: warning: ..." on stderr unless -q. */
void cli_warning(const char *format, ...) CLI_PRINTF(1, 2);
/* Prints a message on stderr when the verbosity is at least level. */
void cli_log(int level, const char *format, ...) CLI_PRINTF(2, 3);

/* Prints err's message as an error and returns the exit code for it:
 * CLI_EXIT_INPUT for problems with inputs, CLI_EXIT_INTERNAL for NOMEM/INTERNAL. */
int cli_fail_input(const mf_error *err);
/* The same for failures while writing outputs (CLI_EXIT_OUTPUT). */
int cli_fail_output(const mf_error *err);

/* After a tracked frame (run and track alike): the warning of a frame fit
 * far worse than the typical one (mf_frame_fit.poor), naming it; with -v,
 * the frames the torso re-search explained. */
void cli_report_fit(size_t index, const char *path, const mf_frame_fit *fit);

/* Prints "see 'midframe CMD --help'" after a usage error; returns CLI_EXIT_USAGE. */
int cli_usage_error(const char *command, const char *format, ...) CLI_PRINTF(2, 3);

/* Option value parsing; on failure print a usage error and return non-zero. */
int cli_parse_int(const char *command, const char *option, const char *text, long min, long max, int *out);
int cli_parse_double(const char *command, const char *option, const char *text, double min, double max,
                     double *out);

/* Expands the input arguments: either files, or exactly one directory whose
 * mesh files (.ply .obj .off) are taken in natural order (2.ply before 10.ply).
 * Refuses an input given twice. out_paths: malloc'd array of malloc'd strings,
 * freed with cli_free_paths. Returns 0 or an exit code after printing the error. */
int cli_collect_inputs(int count, char **args, char ***out_paths, size_t *out_count);
void cli_free_paths(char **paths, size_t count);

/* Natural-order comparison of two strings (digit runs compare as numbers). */
int cli_natural_compare(const char *a, const char *b);

/* A progress line on stderr, drawn only when stderr is a terminal and the
 * verbosity is not quiet, at most a few redraws a second. */
typedef struct cli_progress {
    int enabled;
    double start_seconds;
    double last_draw_seconds;
    const char *label;
} cli_progress;

void cli_progress_begin(cli_progress *progress, const char *label);
void cli_progress_update(cli_progress *progress, size_t done, size_t total);
void cli_progress_end(cli_progress *progress);

/* The sequence's grid for the user: at -v, the voxel size and frame 0's
 * window (and the largest); always (unless -q), a warning naming each frame
 * the fit found far from its neighbours. names: the frame paths. */
void cli_report_grid(const mf_sequence_grid *grid, const char *const *names);

/* Whether a and b name one file (the same path, or by device and inode). */
int cli_same_file(const char *a, const char *b);

/* The automatic rig of one frame (rigging.c), the one way rig, run and
 * track find it. */
typedef struct cli_autorig {
    mf_mesh *mesh;            /* the frame, once read */
    mf_autorig_result result; /* what mf_autorig found (as far as it got, on failure) */
    mf_rig rig;               /* result.rig as its rig.json holds it (mf_rig_round): the rig used */
} cli_autorig;

/* Reads the frame at path and rigs it. Returns 0, or prints the error
 * ("NAME: ..." and, when no person was found, the hint) and returns its
 * exit code (2 for the file or no person, 4 internal); out->mesh stays set
 * when the frame was read, for a preview of what was found. out: released
 * with cli_autorig_release whatever the result. */
int cli_autorig_frame(const char *path, const char *name, const mf_autorig_options *options, const char *hint,
                      cli_autorig *out);
void cli_autorig_release(cli_autorig *rig);

/* The one-line summary: "height H, up +y, facing +z (cue: feet)", then
 * "; cues disagree", "; headless" and "; unsure: JOINT, ..." where they apply. */
void cli_autorig_describe(const mf_autorig_result *result, char *out, size_t size);

/* At verbosity level: every joint and end with its coordinates. */
void cli_autorig_list_points(int level, const mf_autorig_result *result);

/* Draws the preview to path (mf_render_write_rig_preview; failed: no person
 * was found). Returns 0, or 3 (4 internal) with the message in err, which
 * the caller prints (an error, or for run a warning). */
int cli_autorig_write_preview(const char *path, const cli_autorig *rig, int failed, const char *caption,
                              mf_error *err);

/* Monotonic wall-clock seconds. */
double cli_now_seconds(void);

/* Subcommands: each parses its own options with getopt_long. */
typedef int (*cli_command_fn)(int argc, char **argv);

#endif
