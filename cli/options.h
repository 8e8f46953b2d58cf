/* Option tables of the command-line program. An option is declared once, in
 * a table: its name, value, range, where the value goes and its help text;
 * the parser (getopt_long) and the help printer both read the table, and a
 * help line shows the default taken from the library's default options. The
 * grid and tracking tables are shared, so `run`, `track` and `voxelize`
 * accept the same values for them and print the same help lines. */
#ifndef MF_CLI_OPTIONS_H
#define MF_CLI_OPTIONS_H

#include <stddef.h>
#include <stdio.h>

#include "midframe.h"

/* The structs an option can write into; a command points each at its own. */
typedef enum cli_target {
    CLI_TARGET_GRID = 0, /* mf_grid_options */
    CLI_TARGET_METRIC,   /* mf_distance_metric */
    CLI_TARGET_TRACK,    /* mf_track_options */
    CLI_TARGET_SEQUENCE, /* mf_sequence_options */
    CLI_TARGET_COMMAND,  /* the command's own arguments */
    CLI_TARGET_AUTORIG,  /* mf_autorig_options */
    CLI_TARGET_COUNT
} cli_target;

typedef enum cli_kind {
    CLI_INT,    /* int field, min..max */
    CLI_DOUBLE, /* double field, min..max; off_word (if any) stores -1 */
    CLI_CHOICE, /* enum field, one of choices */
    CLI_FLAG,   /* int field set to 1 */
    CLI_STRING, /* const char * field, the argument itself */
    CLI_AXIS,   /* mf_axis field, by mf_axis_from_name */
    CLI_CUSTOM  /* parse() does it */
} cli_kind;

/* One name of an enum value; tables end with {NULL, 0}. */
typedef struct cli_choice {
    const char *name;
    int value;
} cli_choice;

typedef struct cli_option cli_option;

/* Parses text (NULL for an option without a value) into field; returns 0, or
 * prints a usage error and returns non-zero. */
typedef int (*cli_parse_fn)(const char *command, const cli_option *option, const char *text, void *field);

struct cli_option {
    const char *name;       /* long name, without "--" */
    char letter;            /* short name, or 0 */
    const char *value_name; /* "N", "DEG", ...; NULL: the option takes no value */
    cli_kind kind;
    cli_target target;
    size_t offset;          /* of the field in the target */
    double min, max;        /* CLI_INT, CLI_DOUBLE */
    const cli_choice *choices;
    const char *off_word;   /* CLI_DOUBLE: this word means -1 ("off") */
    cli_parse_fn parse;     /* CLI_CUSTOM */
    const char *help;       /* lines split by '\n'; a "%s" shows the default */
};

/* Tables end with an entry whose name is NULL. */
#define CLI_OPTION_END {NULL, 0, NULL, CLI_FLAG, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, NULL, NULL}

/* The names of the enum values, one table per enum. */
int cli_parse_quiet(const char *command, const cli_option *option, const char *text, void *field);
int cli_parse_verbose(const char *command, const cli_option *option, const char *text, void *field);
extern const cli_choice cli_cost_names[];
extern const cli_choice cli_sample_names[];
extern const cli_choice cli_search_names[];
extern const cli_choice cli_voxels_names[];
extern const cli_choice cli_distance_names[];
extern const cli_choice cli_interp_names[];
extern const cli_choice cli_timing_names[];
extern const cli_choice cli_refine_names[];
extern const cli_choice cli_color_names[];
extern const cli_choice cli_format_names[];      /* run's output frames: ply, obj, off */
extern const cli_choice cli_mesh_format_names[]; /* every format mf_mesh_write writes */

/* The name of value in choices ("?" when it is not there). */
const char *cli_choice_name(const cli_choice *choices, int value);

/* The grid and volume options (run, track, voxelize) and the tracking
 * options (run, track). */
extern const cli_option cli_grid_options[];
extern const cli_option cli_track_options[];
/* The automatic rig's --up and --facing (rig, run, track). */
extern const cli_option cli_autorig_options[];
/* -q, -v, -h ("print errors only", "more messages on stderr"). */
extern const cli_option cli_common_options[];

/* Where a command's options go, and the defaults shown in its help: the
 * same structs filled by the library's mf_*_options_default. */
typedef struct cli_targets {
    void *at[CLI_TARGET_COUNT];
} cli_targets;

/* What cli_parse_options saw. */
typedef struct cli_parsed {
    int help;               /* -h or --help was given: the caller prints its help */
    int first_operand;      /* argv index of the first operand */
    unsigned char given[128]; /* given[i]: the i-th option of the tables (in order) was given */
} cli_parsed;

/* A short letter that stands for a long option of the tables (voxelize's
 * -r for --resolution); lists end with {0, NULL}. */
typedef struct cli_alias {
    char letter;
    const char *name;
} cli_alias;

/* Parses argv with getopt_long over tables (a NULL-terminated list) into
 * targets. An option named "help" calls print_help(stdout) and stops with
 * out->help set. Returns 0, or a usage exit code after printing the error. */
int cli_parse_options(const char *command, int argc, char **argv, const cli_option *const *tables,
                      const cli_alias *aliases, const cli_targets *targets, void (*print_help)(FILE *out),
                      cli_parsed *out);

/* Parsers for CLI_CUSTOM options: -q (verbosity 0), -v (one more),
 * --paper on an mf_track_options or an mf_sequence_options field. */
int cli_parse_quiet(const char *command, const cli_option *option, const char *text, void *field);
int cli_parse_verbose(const char *command, const cli_option *option, const char *text, void *field);
int cli_parse_track_paper(const char *command, const cli_option *option, const char *text, void *field);
int cli_parse_sequence_paper(const char *command, const cli_option *option, const char *text, void *field);

/* The library's defaults of the grid, the distance metric and the tracking
 * (those of mf_sequence_options_default). */
void cli_default_pipeline(mf_grid_options *grid, mf_distance_metric *metric, mf_track_options *track);

/* Whether the option named name was given. */
int cli_option_given(const cli_parsed *parsed, const cli_option *const *tables, const char *name);

/* Prints a table's help lines, defaults read from defaults. */
void cli_print_options(FILE *out, const cli_option *table, const cli_targets *defaults);

/* The grid/volume and tracking checks once every option is known: not both
 * --resolution and --voxel-size, then mf_grid_options_check; for tracking
 * mf_track_options_check, then --threads sets the OpenMP thread count of the
 * program (every stage); the tracker's memory limit is the grid's
 * (--max-memory bounds a frame's volumes and the tracker together). Returns 0 or a usage exit code (the library's
 * message with the options named). */
int cli_finish_grid_options(const char *command, const cli_parsed *parsed, const cli_option *const *tables,
                            const mf_grid_options *grid);
int cli_finish_track_options(const char *command, const cli_option *const *tables, const mf_grid_options *grid,
                             mf_track_options *track);

/* The automatic rig's options once every option is known: --up and
 * --facing not along one axis. Returns 0 or a usage exit code. */
int cli_finish_autorig_options(const char *command, const mf_autorig_options *options);

/* Prints a library check's refusal (err) as a usage error, each `field` of
 * its message named as the option of tables that sets it; returns
 * CLI_EXIT_USAGE. */
int cli_options_refused(const char *command, const cli_option *const *tables, const mf_error *err);

/* The program's default OpenMP team (cli_parse_options, once the options are
 * parsed; --threads then overrides it): the cores of
 * its affinity mask less those other runnable processes keep busy now, at
 * least 1; OMP_NUM_THREADS, when set, is left to OpenMP. Spinning workers on
 * a core that another process keeps busy made the default slower than one
 * thread (bench/threads_load.sh). */
void cli_default_threads(void);

/* The note every command's --help ends with: a repeated option takes its
 * last value. cli_parse_options prints it after the command's help. */
void cli_print_repeats_note(FILE *out);

#endif
