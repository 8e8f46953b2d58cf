/* The option tables shared by the commands, the enum names, and the one
 * parser and help printer that read every command's tables. */
#include <getopt.h>
#include <limits.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "options.h"

/* Choice fields are enums written through an int. */
_Static_assert(sizeof(mf_track_cost) == sizeof(int), "enums are int-sized");

const cli_choice cli_cost_names[] = {
    {"two-sided", MF_TRACK_COST_TWO_SIDED}, {"one-sided", MF_TRACK_COST_ONE_SIDED}, {NULL, 0}};
const cli_choice cli_sample_names[] = {
    {"nearest", MF_TRACK_SAMPLE_NEAREST}, {"trilinear", MF_TRACK_SAMPLE_TRILINEAR}, {NULL, 0}};
const cli_choice cli_search_names[] = {
    {"gradient", MF_TRACK_SEARCH_GRADIENT}, {"full", MF_TRACK_SEARCH_FULL}, {NULL, 0}};
const cli_choice cli_voxels_names[] = {
    {"surface", MF_TRACK_VOXELS_SURFACE}, {"all", MF_TRACK_VOXELS_ALL}, {NULL, 0}};
const cli_choice cli_distance_names[] = {
    {"l1", MF_DISTANCE_L1}, {"euclidean", MF_DISTANCE_EUCLIDEAN}, {NULL, 0}};
const cli_choice cli_interp_names[] = {{"rigid", MF_INTERP_RIGID}, {"linear", MF_INTERP_LINEAR}, {NULL, 0}};
const cli_choice cli_timing_names[] = {
    {"smooth", MF_INTERP_TIMING_SMOOTH}, {"constant", MF_INTERP_TIMING_CONSTANT}, {NULL, 0}};
const cli_choice cli_refine_names[] = {{"on", MF_REFINE_ON}, {"off", MF_REFINE_OFF}, {NULL, 0}};
const cli_choice cli_color_names[] = {{"keep", MF_COLOR_KEEP}, {"blend", MF_COLOR_BLEND}, {NULL, 0}};
const cli_choice cli_format_names[] = {
    {"ply", MF_MESH_FORMAT_PLY}, {"obj", MF_MESH_FORMAT_OBJ}, {"off", MF_MESH_FORMAT_OFF}, {NULL, 0}};

const cli_choice cli_mesh_format_names[] = {
    {"ply", MF_MESH_FORMAT_PLY},       {"ply-ascii", MF_MESH_FORMAT_PLY_ASCII},
    {"ply-be", MF_MESH_FORMAT_PLY_BIG_ENDIAN}, {"obj", MF_MESH_FORMAT_OBJ},
    {"off", MF_MESH_FORMAT_OFF},       {NULL, 0}};

/* -q, -v and -h with their usual help lines. */
const cli_option cli_common_options[] = {
    {"quiet", 'q', NULL, CLI_CUSTOM, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, cli_parse_quiet, "print errors only"},
    {"verbose", 'v', NULL, CLI_CUSTOM, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, cli_parse_verbose,
     "more messages on stderr"},
    {"help", 'h', NULL, CLI_FLAG, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, NULL, "show this help and exit"},
    CLI_OPTION_END,
};

const char *cli_choice_name(const cli_choice *choices, int value)
{
    for (size_t i = 0; choices[i].name; i++)
        if (choices[i].value == value)
            return choices[i].name;
    return "?";
}

int cli_parse_quiet(const char *command, const cli_option *option, const char *text, void *field)
{
    (void)command, (void)option, (void)text, (void)field;
    cli_set_verbosity(0);
    return 0;
}

int cli_parse_verbose(const char *command, const cli_option *option, const char *text, void *field)
{
    (void)command, (void)option, (void)text, (void)field;
    cli_set_verbosity(cli_verbosity() + 1);
    return 0;
}

/* --paper: the library's preset; options after it still apply. */
int cli_parse_track_paper(const char *command, const cli_option *option, const char *text, void *field)
{
    (void)command, (void)option, (void)text;
    mf_track_options_paper(field);
    return 0;
}

int cli_parse_sequence_paper(const char *command, const cli_option *option, const char *text, void *field)
{
    (void)command, (void)option, (void)text;
    mf_sequence_options_paper(field);
    return 0;
}

void cli_default_pipeline(mf_grid_options *grid, mf_distance_metric *metric, mf_track_options *track)
{
    mf_sequence_options defaults;
    mf_sequence_options_default(&defaults);
    *grid = defaults.grid;
    *metric = defaults.metric;
    *track = defaults.track;
}

/* --max-memory MIB: bytes in the grid options. */
static int parse_mebibytes(const char *command, const cli_option *option, const char *text, void *field)
{
    double mib = 0;
    if (cli_parse_double(command, "--max-memory", text, option->min, option->max, &mib))
        return 1;
    *(double *)field = mib * 1048576.0;
    return 0;
}

#define GRID(field) CLI_TARGET_GRID, offsetof(mf_grid_options, field)
#define TRACK(field) CLI_TARGET_TRACK, offsetof(mf_track_options, field)

const cli_option cli_grid_options[] = {
    {"resolution", 0, "N", CLI_INT, GRID(resolution), 2, 65536, NULL, NULL, NULL,
     "voxels along the longest side of a frame's own box,\n"
     "margin included (the median over the frames: the\n"
     "voxels follow the body, not its path); default %s"},
    {"voxel-size", 0, "S", CLI_DOUBLE, GRID(voxel_size), 1e-12, 1e12, NULL, NULL, NULL,
     "voxel edge in mesh units (instead of --resolution)"},
    {"margin", 0, "M", CLI_INT, GRID(margin), 0, 32767, NULL, NULL, NULL,
     "empty voxels around each frame's box on every side\n"
     "(each frame gets its own window of one lattice; under\n"
     "half of --resolution); default %s"},
    {"distance", 0, "METRIC", CLI_CHOICE, CLI_TARGET_METRIC, 0, 0, 0, cli_distance_names, NULL, NULL,
     "l1 (the paper's 6-neighbour path length) or\n"
     "euclidean; default %s"},
    {"max-memory", 0, "MIB", CLI_CUSTOM, GRID(max_memory), 1e-6, 1e12, NULL, NULL, parse_mebibytes,
     "MiB a frame may take: its window's volumes and (run,\n"
     "track) the tracker's arrays; more is refused before\n"
     "allocating (default: half of the machine's memory)"},
    CLI_OPTION_END,
};

#define AUTORIG(field) CLI_TARGET_AUTORIG, offsetof(mf_autorig_options, field)

const cli_option cli_autorig_options[] = {
    {"up", 0, "AXIS", CLI_AXIS, AUTORIG(up), 0, 0, NULL, NULL, NULL,
     "the body's up direction for the automatic rig: x, y,\n"
     "z (or +x ... -z), or auto (found from the body);\n"
     "default %s"},
    {"facing", 0, "AXIS", CLI_AXIS, AUTORIG(facing), 0, 0, NULL, NULL, NULL,
     "the direction the subject faces (its front), not\n"
     "along --up, or auto (from the feet, knees, elbows or\n"
     "face); default %s"},
    CLI_OPTION_END,
};

int cli_finish_autorig_options(const char *command, const mf_autorig_options *options)
{
    double up[3], facing[3];
    mf_axis_vector(options->up, up);
    mf_axis_vector(options->facing, facing);
    double along = up[0] * facing[0] + up[1] * facing[1] + up[2] * facing[2];
    if (along != 0)
        return cli_usage_error(command, "--up %s and --facing %s lie along one axis; the facing must be "
                               "perpendicular to up", mf_axis_name(options->up), mf_axis_name(options->facing));
    return 0;
}

/* --threads N: the tracker's threads, and the program's (cli_finish_track_options). */
const cli_option cli_track_options[] = {
    {"cost", 0, "COST", CLI_CHOICE, TRACK(cost), 0, 0, cli_cost_names, NULL, NULL,
     "two-sided or one-sided (the paper's);\n"
     "default %s"},
    {"reverse-weight", 0, "W", CLI_DOUBLE, TRACK(reverse_weight), 1e-6, 1e6, NULL, NULL, NULL,
     "weight of the two-sided cost's mirror term; default %s"},
    {"cap", 0, "C", CLI_DOUBLE, TRACK(cap), 1e-6, 1000, NULL, NULL, NULL,
     "cap of the mirror term in voxels; default %s"},
    {"sample", 0, "MODE", CLI_CHOICE, TRACK(sample), 0, 0, cli_sample_names, NULL, NULL,
     "nearest (the paper's) or trilinear distance lookup;\n"
     "default %s"},
    {"search", 0, "MODE", CLI_CHOICE, TRACK(search), 0, 0, cli_search_names, NULL, NULL,
     "gradient (the paper's 5x5x5 window descent) or full;\n"
     "default %s"},
    {"step", 0, "DEG", CLI_DOUBLE, TRACK(step_degrees), 0.01, 44.9, NULL, NULL, NULL,
     "rotation step of the search in degrees; default %s"},
    {"range", 0, "DEG", CLI_DOUBLE, TRACK(range_degrees), 0.01, 180, NULL, NULL, NULL,
     "half-width of the full search in degrees, and the\n"
     "most the gradient search turns a segment about each\n"
     "axis in one sweep; default %s"},
    {"max-iterations", 0, "N", CLI_INT, TRACK(max_iterations), 1, 100000, NULL, NULL, NULL,
     "window moves per descent; default %s"},
    {"voxels", 0, "WHICH", CLI_CHOICE, TRACK(voxels), 0, 0, cli_voxels_names, NULL, NULL,
     "reference voxels of the one-sided term: surface\n"
     "(frame 0's) or all (the paper's); default %s"},
    {"passes", 0, "N", CLI_INT, TRACK(passes), 1, 100, NULL, NULL, NULL,
     "sweeps over the body per frame (1 = the paper's); a\n"
     "later sweep re-assigns the surface voxels with the\n"
     "pose found so far; default %s"},
    {"recover", 0, "T", CLI_DOUBLE, TRACK(recover_threshold), 1e-6, 1e6, NULL, "off", NULL,
     "lost-limb recovery: a limb whose cost per voxel, with\n"
     "its children and the unexplained surface near it,\n"
     "exceeds T after the first sweep gets a wide search;\n"
     "off = never (the paper's); default %s"},
    {"recover-range", 0, "DEG", CLI_DOUBLE, TRACK(recover_range_degrees), 1, 180, NULL, NULL, NULL,
     "half-width of that search per Euler angle; default %s"},
    {"recover-step", 0, "DEG", CLI_DOUBLE, TRACK(recover_step_degrees), 0.02, 90, NULL, NULL, NULL,
     "its angle step, a multiple of --step, at most 50 steps\n"
     "each side; default %s"},
    {"refit", 0, "R", CLI_DOUBLE, TRACK(refit_ratio), 0, 1e6, NULL, "off", NULL,
     "torso re-search: a frame whose cost per voxel exceeds R\n"
     "times the typical one (the median of the frames\n"
     "before), or whose unexplained surface share exceeds R\n"
     "times the typical plus 5%, gets the recovery's wide\n"
     "search of the torso carrying the body, kept when it\n"
     "costs less; off = never (the paper's); default %s"},
    {"poor-fit", 0, "R", CLI_DOUBLE, TRACK(poor_fit_ratio), 0, 1e6, NULL, "off", NULL,
     "warn about (and mark \"poor\" in the motion) a frame\n"
     "still that far worse than the typical one at R;\n"
     "off = never; default %s"},
    {"reanchor", 0, NULL, CLI_FLAG, TRACK(reanchor), 0, 0, NULL, NULL, NULL,
     "after each frame, its own voxels (labelled by the\n"
     "nearest moved reference voxel) become the reference\n"
     "(default: frame 0's voxels throughout)"},
    {"predict", 0, NULL, CLI_FLAG, TRACK(predict), 0, 0, NULL, NULL, NULL,
     "start each frame from a constant-velocity guess\n"
     "(default: from the previous frame's pose)"},
    {"max-candidates", 0, "N", CLI_INT, TRACK(max_candidates), 1, INT_MAX, NULL, NULL, NULL,
     "most rotations one full or lost-limb search may list\n"
     "(about 100 bytes each); more is refused before the\n"
     "run; default %s"},
    {"threads", 0, "N", CLI_INT, TRACK(threads), 1, 1024, NULL, NULL, NULL,
     "OpenMP threads; default: the cores not busy with other\n"
     "processes when the program starts (OMP_NUM_THREADS,\n"
     "when set, instead)"},
    CLI_OPTION_END,
};

/* ------------------------------------------------------------ parsing */

enum { MAX_OPTIONS = 128, FIRST_LONG_VALUE = 256 };

/* The tables' options in one array, in order. */
static size_t flatten(const cli_option *const *tables, const cli_option **out)
{
    size_t count = 0;
    for (size_t t = 0; tables[t]; t++)
        for (const cli_option *o = tables[t]; o->name; o++) {
            if (count < MAX_OPTIONS)
                out[count] = o;
            count++;
        }
    return count;
}

static int parse_choice(const char *command, const cli_option *option, const char *text, int *out)
{
    char expected[256] = "";
    size_t count = 0;
    while (option->choices[count].name)
        count++;
    for (size_t i = 0; i < count; i++) {
        if (strcmp(text, option->choices[i].name) == 0) {
            *out = option->choices[i].value;
            return 0;
        }
        strncat(expected, option->choices[i].name, sizeof expected - strlen(expected) - 1);
        if (i + 1 < count)
            strncat(expected, i + 2 == count ? " or " : ", ", sizeof expected - strlen(expected) - 1);
    }
    cli_usage_error(command, "--%s expects %s, not '%s'", option->name, expected, text);
    return 1;
}

/* An axis by the library's names ("y", "+y", "-z", "auto"; any case). */
static int parse_axis(const char *command, const cli_option *option, const char *text, mf_axis *out)
{
    int axis = mf_axis_from_name(text);
    if (axis >= 0) {
        *out = (mf_axis)axis;
        return 0;
    }
    char expected[128] = "x, y, z";
    for (int a = MF_AXIS_POS_X; a <= MF_AXIS_NEG_Z; a++) {
        strncat(expected, ", ", sizeof expected - strlen(expected) - 1);
        strncat(expected, mf_axis_name((mf_axis)a), sizeof expected - strlen(expected) - 1);
    }
    cli_usage_error(command, "--%s expects %s or %s, not '%s'", option->name, expected,
                    mf_axis_name(MF_AXIS_AUTO), text);
    return 1;
}

static int parse_value(const char *command, const cli_option *option, const char *text, void *field)
{
    char flag[64];
    snprintf(flag, sizeof flag, "--%s", option->name);
    switch (option->kind) {
    case CLI_INT:
        return cli_parse_int(command, flag, text, (long)option->min, (long)option->max, field);
    case CLI_DOUBLE:
        if (option->off_word && strcmp(text, option->off_word) == 0) {
            *(double *)field = -1;
            return 0;
        }
        return cli_parse_double(command, flag, text, option->min, option->max, field);
    case CLI_CHOICE: return parse_choice(command, option, text, field);
    case CLI_FLAG: *(int *)field = 1; return 0;
    case CLI_STRING: *(const char **)field = text; return 0;
    case CLI_AXIS: return parse_axis(command, option, text, field);
    case CLI_CUSTOM: return option->parse(command, option, text, field);
    }
    return 1;
}

static int find_letter(const cli_option *const *all, size_t count, const cli_alias *aliases, int letter)
{
    for (size_t i = 0; i < count; i++)
        if (all[i]->letter == letter)
            return (int)i;
    for (size_t a = 0; aliases && aliases[a].letter; a++)
        if (aliases[a].letter == letter)
            for (size_t i = 0; i < count; i++)
                if (strcmp(all[i]->name, aliases[a].name) == 0)
                    return (int)i;
    return -1;
}

/* getopt_long's tables: long options, and ":" plus the short letters. */
static void build_getopt(const cli_option *const *all, size_t count, const cli_alias *aliases,
                         struct option *longs, char *shorts)
{
    size_t s = 0;
    shorts[s++] = ':';
    for (size_t i = 0; i < count; i++) {
        int has_arg = all[i]->value_name ? required_argument : no_argument;
        longs[i] = (struct option){all[i]->name, has_arg, NULL, (int)(FIRST_LONG_VALUE + i)};
        if (all[i]->letter) {
            shorts[s++] = all[i]->letter;
            if (has_arg == required_argument)
                shorts[s++] = ':';
        }
    }
    for (size_t a = 0; aliases && aliases[a].letter; a++) {
        shorts[s++] = aliases[a].letter;
        shorts[s++] = ':';
    }
    shorts[s] = '\0';
    longs[count] = (struct option){NULL, 0, NULL, 0};
}

int cli_parse_options(const char *command, int argc, char **argv, const cli_option *const *tables,
                      const cli_alias *aliases, const cli_targets *targets, void (*print_help)(FILE *out),
                      cli_parsed *out)
{
    const cli_option *all[MAX_OPTIONS];
    size_t count = flatten(tables, all);
    if (count > MAX_OPTIONS || count > sizeof out->given) {
        cli_error("internal: too many options for %s", command);
        return CLI_EXIT_INTERNAL;
    }
    struct option longs[MAX_OPTIONS + 1];
    char shorts[3 * MAX_OPTIONS + 2];
    build_getopt(all, count, aliases, longs, shorts);
    memset(out, 0, sizeof *out);
    opterr = 0;
    optind = 1;
    int c;
    while ((c = getopt_long(argc, argv, shorts, longs, NULL)) != -1) {
        if (c == ':')
            return cli_usage_error(command, "option '%s' needs a value", argv[optind - 1]);
        int i = c >= FIRST_LONG_VALUE ? c - FIRST_LONG_VALUE : c == '?' ? -1 : find_letter(all, count, aliases, c);
        if (i < 0)
            return cli_usage_error(command, "unknown option '%s'", argv[optind - 1]);
        const cli_option *option = all[i];
        out->given[i] = 1;
        if (strcmp(option->name, "help") == 0) {
            print_help(stdout);
            cli_print_repeats_note(stdout);
            out->help = 1;
            return 0;
        }
        void *field = (char *)targets->at[option->target] + option->offset;
        if (parse_value(command, option, optarg, field))
            return CLI_EXIT_USAGE;
    }
    out->first_operand = optind;
    cli_default_threads();
    return 0;
}

int cli_option_given(const cli_parsed *parsed, const cli_option *const *tables, const char *name)
{
    const cli_option *all[MAX_OPTIONS];
    size_t count = flatten(tables, all);
    for (size_t i = 0; i < count && i < MAX_OPTIONS; i++)
        if (strcmp(all[i]->name, name) == 0)
            return parsed->given[i];
    return 0;
}

/* The option of the tables that writes the library field `field` (its C
 * name): the field's name with '-' for '_', without a unit suffix
 * (step_degrees is --step, recover_threshold --recover, blend_voxels --blend). */
static const cli_option *option_of_field(const cli_option *const *tables, const char *field, size_t length)
{
    static const char *const suffixes[] = {"", "_degrees", "_threshold", "_voxels"};
    char name[64];
    if (length >= sizeof name)
        return NULL;
    for (size_t k = 0; k < sizeof suffixes / sizeof suffixes[0]; k++) {
        size_t cut = strlen(suffixes[k]);
        if (cut > length || strncmp(field + length - cut, suffixes[k], cut) != 0)
            continue;
        for (size_t i = 0; i < length - cut; i++)
            name[i] = field[i] == '_' ? '-' : field[i];
        name[length - cut] = '\0';
        for (size_t t = 0; tables[t]; t++)
            for (const cli_option *o = tables[t]; o->name; o++)
                if (o->target != CLI_TARGET_COMMAND && strcmp(o->name, name) == 0)
                    return o;
    }
    return NULL;
}

/* The library's message with each `field` replaced by its option (--step),
 * or by the field's name where no option sets it. */
static void name_options(const char *message, const cli_option *const *tables, char *out, size_t size)
{
    size_t used = 0;
    for (const char *p = message; *p && used + 1 < size; p++) {
        const char *close = *p == '`' ? strchr(p + 1, '`') : NULL;
        if (!close) {
            out[used++] = *p;
            continue;
        }
        const cli_option *option = option_of_field(tables, p + 1, (size_t)(close - p - 1));
        int n = option ? snprintf(out + used, size - used, "--%s", option->name)
                       : snprintf(out + used, size - used, "%.*s", (int)(close - p - 1), p + 1);
        used += n > 0 ? (size_t)n : 0;
        if (used >= size)
            used = size - 1;
        p = close;
    }
    out[used] = '\0';
}

int cli_options_refused(const char *command, const cli_option *const *tables, const mf_error *err)
{
    char message[2 * MF_ERROR_MESSAGE_SIZE];
    name_options(err->message, tables, message, sizeof message);
    return cli_usage_error(command, "%s", message);
}

int cli_finish_grid_options(const char *command, const cli_parsed *parsed, const cli_option *const *tables,
                            const mf_grid_options *grid)
{
    if (cli_option_given(parsed, tables, "resolution") && cli_option_given(parsed, tables, "voxel-size"))
        return cli_usage_error(command, "give --resolution or --voxel-size, not both");
    mf_error err = {0};
    if (mf_grid_options_check(grid, &err) != MF_OK)
        return cli_options_refused(command, tables, &err);
    return 0;
}

int cli_finish_track_options(const char *command, const cli_option *const *tables, const mf_grid_options *grid,
                             mf_track_options *track)
{
    mf_error err = {0};
    track->max_memory = grid->max_memory; /* --max-memory: a frame's volumes and the tracker together */
    if (mf_track_options_check(track, &err) != MF_OK)
        return cli_options_refused(command, tables, &err);
    if (track->threads > 0)
        omp_set_num_threads(track->threads);
    return 0;
}

/* Runnable tasks right now, from /proc/loadavg's "running/total" field (it
 * counts the reader itself); -1 when it cannot be read. */
static int running_tasks(void)
{
    FILE *file = fopen("/proc/loadavg", "r");
    if (!file)
        return -1;
    double load[3];
    int running = -1, total = 0;
    if (fscanf(file, "%lf %lf %lf %d/%d", &load[0], &load[1], &load[2], &running, &total) != 5)
        running = -1;
    fclose(file);
    return running;
}

void cli_default_threads(void)
{
    if (getenv("OMP_NUM_THREADS"))
        return; /* the user's choice */
    int cores = omp_get_num_procs(); /* the affinity mask's */
    /* The fewest busy tasks over a few samples: a process that keeps a core
     * busy is runnable in each, a short-lived one is not. */
    int busy = -1;
    for (int i = 0; i < 5; i++) {
        int running = running_tasks();
        if (running >= 1 && (busy < 0 || running - 1 < busy))
            busy = running - 1;
        struct timespec pause = {0, 1000000};
        nanosleep(&pause, NULL);
    }
    if (busy < 0)
        return;
    int team = cores - busy < 1 ? 1 : cores - busy;
    omp_set_num_threads(team);
    cli_log(2, "midframe: default OpenMP team: %d thread%s (%d cores, %d busy with other processes)", team,
            team == 1 ? "" : "s", cores, busy);
}

void cli_print_repeats_note(FILE *out)
{
    fprintf(out, "\nAn option given more than once takes its last value (getopt's convention).\n");
}

/* ------------------------------------------------------------- help */

/* The default of an option as its help shows it. */
static void format_default(const cli_option *option, const cli_targets *defaults, char *out, size_t size)
{
    const void *field = (const char *)defaults->at[option->target] + option->offset;
    switch (option->kind) {
    case CLI_INT: snprintf(out, size, "%d", *(const int *)field); break;
    case CLI_DOUBLE:
        if (option->off_word && *(const double *)field < 0)
            snprintf(out, size, "%s", option->off_word);
        else
            snprintf(out, size, "%g", *(const double *)field);
        break;
    case CLI_CHOICE: snprintf(out, size, "%s", cli_choice_name(option->choices, *(const int *)field)); break;
    case CLI_AXIS: snprintf(out, size, "%s", mf_axis_name(*(const mf_axis *)field)); break;
    default: snprintf(out, size, "?"); break;
    }
}

enum { HELP_COLUMN = 26 };

static void print_option(FILE *out, const cli_option *option, const cli_targets *defaults)
{
    char flags[64];
    int used = option->letter ? snprintf(flags, sizeof flags, "  -%c, --%s", option->letter, option->name)
                              : snprintf(flags, sizeof flags, "      --%s", option->name);
    if (option->value_name && used > 0 && (size_t)used < sizeof flags)
        used += snprintf(flags + used, sizeof flags - (size_t)used, " %s", option->value_name);
    fputs(flags, out);
    if (used >= HELP_COLUMN - 1) {
        fputc('\n', out);
        used = 0;
    }
    char value[64] = "";
    if (strstr(option->help, "%s"))
        format_default(option, defaults, value, sizeof value);
    const char *line = option->help;
    while (*line) {
        const char *end = strchr(line, '\n');
        size_t length = end ? (size_t)(end - line) : strlen(line);
        fprintf(out, "%*s", HELP_COLUMN - used, "");
        for (size_t k = 0; k < length; k++) {
            if (line[k] == '%' && k + 1 < length && line[k + 1] == 's') {
                fputs(value, out);
                k++;
            } else {
                fputc(line[k], out);
            }
        }
        fputc('\n', out);
        used = 0;
        line += length + (end ? 1 : 0);
    }
}

void cli_print_options(FILE *out, const cli_option *table, const cli_targets *defaults)
{
    for (const cli_option *o = table; o->name; o++)
        if (o->help)
            print_option(out, o, defaults);
}
