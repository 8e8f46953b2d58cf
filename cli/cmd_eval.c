/* midframe eval: how close a run's frames are to the true frames, against
 * the repeat baseline (showing the nearest input frame instead). Distances
 * are mf_surface_compare's: symmetric Chamfer and 95th-percentile Hausdorff,
 * in mesh units. Frames are streamed: at most three surface indexes (this
 * frame's truth and result, and the input the baseline repeats) are held. */
#include <dirent.h>
#include <errno.h>
#include <jansson.h>
#include <limits.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "options.h"

#define FRAME_DIGITS 6
static const char *const frame_extensions[] = {".ply", ".obj", ".off"};
#define EXTENSION_COUNT (sizeof frame_extensions / sizeof frame_extensions[0])

static void print_usage(FILE *out)
{
    fprintf(out,
            "usage: midframe eval --step K --result OUTDIR [OPTIONS] TRUTH...\n"
            "\n"
            "Compares the frames of a run (OUTDIR/frame_000000.ply, ...; .obj and .off too)\n"
            "with the ground-truth frames at the output rate: output frame j with truth frame j.\n"
            "Truth frames at multiples of K were the run's inputs; the others are mid-frames,\n"
            "and only they enter the means. Each mid-frame is also scored for the repeat\n"
            "baseline: the nearest input frame in time (ties to the earlier one; frames after\n"
            "the last input repeat it).\n"
            "\n"
            "Distances, in mesh units, from area-weighted samples on each surface to the\n"
            "nearest point of the other surface's triangles (identical surfaces score 0):\n"
            "  chamfer      mean of the two directed mean distances\n"
            "  hausdorff95  larger of the two directed 95th percentiles\n"
            "  ratio        program / repeat; the overall ratio is of the means\n"
            "\n"
            "Prints a table on stdout and writes a JSON report.\n"
            "\n"
            "arguments:\n"
            "  TRUTH                 ground-truth frames: files, or one directory (natural order)\n"
            "\n"
            "options:\n"
            "  -k, --step K          every K-th frame was an input (required, 1 or more)\n"
            "  -r, --result OUTDIR   folder holding the run's frame_NNNNNN files (required)\n"
            "  -n, --samples N       samples on each surface (default 20000)\n"
            "  -s, --seed S          sampling seed (default 0)\n"
            "  -o, --output FILE     JSON report (default OUTDIR/eval.json)\n"
            "  -q, --quiet           no table, no progress; errors only\n"
            "  -v, --verbose         also per-frame timing on stderr\n"
            "  -h, --help            show this help and exit\n"
            "\n"
            "exit codes: 0 ok, 1 usage, 2 missing or unreadable frames, 3 report not written,\n"
            "4 internal error\n");
}

typedef struct eval_options {
    int step;
    const char *result_dir;
    const char *output_path;
    mf_metrics_options metrics;
} eval_options;

/* One frame's figures. */
typedef struct frame_score {
    int is_input;
    size_t repeat_of;
    mf_surface_distance program; /* a = result frame, b = truth frame */
    mf_surface_distance repeat;  /* a = repeated input, b = truth frame; zero for inputs */
} frame_score;

/* The input the repeat baseline shows at frame j: the nearest multiple of
 * step in time, ties to the earlier; past the last input, the last input. */
static size_t repeat_source(size_t frame, size_t step, size_t frame_count)
{
    size_t before = frame / step * step, after = before + step;
    if (after >= frame_count || frame - before <= after - frame)
        return before;
    return after;
}

static int path_exists(const char *path)
{
    struct stat info;
    return stat(path, &info) == 0;
}

static int same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

/* Index of a name "frame_NNNNNN.ext" with a mesh extension, or -1. */
static long frame_number(const char *name)
{
    if (strncmp(name, "frame_", 6) != 0 || mf_mesh_format_from_path(name) == MF_MESH_FORMAT_AUTO)
        return -1;
    const char *digits = name + 6, *dot = strrchr(name, '.');
    if (dot - digits < FRAME_DIGITS)
        return -1;
    long value = 0;
    for (const char *c = digits; c < dot; c++) {
        if (*c < '0' || *c > '9' || value > LONG_MAX / 10 - 1)
            return -1;
        value = 10 * value + (*c - '0');
    }
    return value;
}

/* Finds OUTDIR/frame_NNNNNN.{ply,obj,off} for every truth frame, and
 * refuses a result with frames the truth does not have. */
static int find_result_frames(const char *dir, size_t frame_count, char ***out_paths)
{
    DIR *d = opendir(dir);
    if (!d) {
        cli_error("%s: cannot open the result folder: %s", dir, strerror(errno));
        return CLI_EXIT_INPUT;
    }
    long highest = -1;
    char highest_name[256] = "";
    struct dirent *entry;
    while ((entry = readdir(d)) != NULL) {
        long number = frame_number(entry->d_name);
        if (number > highest) {
            highest = number;
            snprintf(highest_name, sizeof highest_name, "%s", entry->d_name);
        }
    }
    closedir(d);

    char **paths = calloc(frame_count + 1, sizeof *paths);
    if (!paths) {
        cli_error("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    size_t length = strlen(dir) + 32;
    for (size_t j = 0; j < frame_count; j++) {
        int found = 0;
        for (size_t e = 0; e < EXTENSION_COUNT; e++) {
            char *candidate = malloc(length);
            if (!candidate) {
                cli_free_paths(paths, frame_count);
                cli_error("out of memory");
                return CLI_EXIT_INTERNAL;
            }
            snprintf(candidate, length, "%s/frame_%0*zu%s", dir, FRAME_DIGITS, j, frame_extensions[e]);
            if (!path_exists(candidate)) {
                free(candidate);
                continue;
            }
            if (found) {
                cli_error("%s and %s: two result files for frame %zu; keep one", paths[j], candidate, j);
                free(candidate);
                cli_free_paths(paths, frame_count);
                return CLI_EXIT_INPUT;
            }
            paths[j] = candidate;
            found = 1;
        }
        if (!found) {
            cli_error("%s/frame_%0*zu.ply (or .obj, .off) is missing: %zu truth frames need result frames 0 to %zu",
                      dir, FRAME_DIGITS, j, frame_count, frame_count - 1);
            cli_free_paths(paths, frame_count);
            return CLI_EXIT_INPUT;
        }
    }
    if (highest >= (long)frame_count) {
        cli_error("%s/%s has no truth frame: the result goes up to frame %ld, the truth has %zu (0 to %zu)", dir,
                  highest_name, highest, frame_count, frame_count - 1);
        cli_free_paths(paths, frame_count);
        return CLI_EXIT_INPUT;
    }
    *out_paths = paths;
    return CLI_EXIT_OK;
}

/* Reads a mesh and indexes its surface; errors name the file. */
static int load_surface(const char *path, mf_surface_index **out_index)
{
    mf_error err = {0};
    mf_mesh *mesh = NULL;
    *out_index = NULL;
    if (mf_mesh_read(path, &mesh, NULL, &err) != MF_OK)
        return cli_fail_input(&err);
    mf_status status = mf_surface_index_build(mesh, out_index, &err);
    mf_mesh_free(mesh);
    if (status != MF_OK) {
        if (status == MF_ERROR_NOMEM || status == MF_ERROR_INTERNAL)
            return cli_fail_input(&err);
        cli_error("%s: %s", path, err.message);
        return CLI_EXIT_INPUT;
    }
    return CLI_EXIT_OK;
}

static int compare(const mf_surface_index *a, const mf_surface_index *b, const mf_metrics_options *metrics,
                   mf_surface_distance *out)
{
    mf_error err = {0};
    if (mf_surface_compare_indexed(a, b, metrics, out, &err) != MF_OK)
        return cli_fail_input(&err);
    return CLI_EXIT_OK;
}

/* The surface of one input frame, kept while the baseline may repeat it. */
typedef struct input_cache {
    mf_surface_index *index;
    size_t frame;
} input_cache;

static int cached_input(input_cache *cache, char **truth, size_t frame, const mf_surface_index **out)
{
    if (!cache->index || cache->frame != frame) {
        mf_surface_index_free(cache->index);
        cache->index = NULL;
        int code = load_surface(truth[frame], &cache->index);
        if (code != CLI_EXIT_OK)
            return code;
        cache->frame = frame;
    }
    *out = cache->index;
    return CLI_EXIT_OK;
}

/* Scores one frame: the result against the truth, and for a mid-frame the
 * repeated input too. An input frame's truth stays in the cache, since the
 * mid-frames after it repeat it; so every truth frame is read once. */
static int score_frame(const eval_options *opt, char **truth, char **result, size_t frame_count, size_t j,
                       input_cache *cache, frame_score *out)
{
    size_t step = (size_t)opt->step;
    mf_surface_index *owned_truth = NULL, *result_index = NULL;
    const mf_surface_index *truth_index = NULL;
    memset(out, 0, sizeof *out);
    out->is_input = j % step == 0;
    out->repeat_of = out->is_input ? j : repeat_source(j, step, frame_count);
    int code = CLI_EXIT_OK;
    if (out->is_input) {
        code = cached_input(cache, truth, j, &truth_index);
    } else {
        code = load_surface(truth[j], &owned_truth);
        truth_index = owned_truth;
    }
    if (code == CLI_EXIT_OK)
        code = load_surface(result[j], &result_index);
    if (code == CLI_EXIT_OK)
        code = compare(result_index, truth_index, &opt->metrics, &out->program);
    mf_surface_index_free(result_index);
    if (code == CLI_EXIT_OK && !out->is_input) {
        const mf_surface_index *repeated = NULL;
        code = cached_input(cache, truth, out->repeat_of, &repeated);
        if (code == CLI_EXIT_OK)
            code = compare(repeated, truth_index, &opt->metrics, &out->repeat);
    }
    mf_surface_index_free(owned_truth);
    return code;
}

/* ---------------------------------------------------------------------
 * Summary, table and report
 * ------------------------------------------------------------------- */

typedef struct eval_summary {
    size_t mid_count, input_count;
    double program_chamfer, repeat_chamfer;         /* means over mid-frames */
    double program_hausdorff95, repeat_hausdorff95; /* means over mid-frames */
    double program_chamfer_p95, repeat_chamfer_p95; /* nearest-rank 95th percentile over mid-frames */
    double program_chamfer_max, repeat_chamfer_max;
    double input_chamfer_max;                       /* the result at input times against the inputs */
} eval_summary;

static int summarize(const frame_score *scores, size_t count, eval_summary *out)
{
    memset(out, 0, sizeof *out);
    double *program = malloc((count + 1) * sizeof *program), *repeat = malloc((count + 1) * sizeof *repeat);
    if (!program || !repeat) {
        free(program);
        free(repeat);
        cli_error("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    for (size_t j = 0; j < count; j++) {
        const frame_score *s = &scores[j];
        if (s->is_input) {
            out->input_count++;
            out->input_chamfer_max = fmax(out->input_chamfer_max, s->program.chamfer);
            continue;
        }
        program[out->mid_count] = s->program.chamfer;
        repeat[out->mid_count] = s->repeat.chamfer;
        out->mid_count++;
        out->program_chamfer += s->program.chamfer;
        out->repeat_chamfer += s->repeat.chamfer;
        out->program_hausdorff95 += s->program.hausdorff95;
        out->repeat_hausdorff95 += s->repeat.hausdorff95;
        out->program_chamfer_max = fmax(out->program_chamfer_max, s->program.chamfer);
        out->repeat_chamfer_max = fmax(out->repeat_chamfer_max, s->repeat.chamfer);
    }
    if (out->mid_count) {
        double n = (double)out->mid_count;
        out->program_chamfer /= n;
        out->repeat_chamfer /= n;
        out->program_hausdorff95 /= n;
        out->repeat_hausdorff95 /= n;
        out->program_chamfer_p95 = mf_percentile(program, out->mid_count, 0.95);
        out->repeat_chamfer_p95 = mf_percentile(repeat, out->mid_count, 0.95);
    }
    free(program);
    free(repeat);
    return CLI_EXIT_OK;
}

/* program / repeat, or NaN when the baseline scores 0 (nothing moved). */
static double ratio(double program, double repeat)
{
    return repeat > 0 ? program / repeat : NAN;
}

static void print_number(double value)
{
    if (isnan(value))
        printf(" %11s", "-");
    else
        printf(" %11.6g", value);
}

static void print_table(const frame_score *scores, size_t count, const eval_summary *sum)
{
    printf("%6s %-5s %6s %11s %11s %11s %11s %11s %11s\n", "frame", "kind", "repeat", "chamfer", "rep_chamfer",
           "ratio", "hd95", "rep_hd95", "hd_ratio");
    for (size_t j = 0; j < count; j++) {
        const frame_score *s = &scores[j];
        printf("%6zu %-5s", j, s->is_input ? "input" : "mid");
        if (s->is_input)
            printf(" %6s", "-");
        else
            printf(" %6zu", s->repeat_of);
        print_number(s->program.chamfer);
        if (s->is_input) {
            printf(" %11s %11s", "-", "-");
            print_number(s->program.hausdorff95);
            printf(" %11s %11s\n", "-", "-");
            continue;
        }
        print_number(s->repeat.chamfer);
        print_number(ratio(s->program.chamfer, s->repeat.chamfer));
        print_number(s->program.hausdorff95);
        print_number(s->repeat.hausdorff95);
        print_number(ratio(s->program.hausdorff95, s->repeat.hausdorff95));
        printf("\n");
    }
    if (!sum->mid_count) {
        printf("no mid-frames (every frame is an input): nothing to average\n");
        return;
    }
    printf("%6s %-5s %6s", "mean", "mid", "");
    print_number(sum->program_chamfer);
    print_number(sum->repeat_chamfer);
    print_number(ratio(sum->program_chamfer, sum->repeat_chamfer));
    print_number(sum->program_hausdorff95);
    print_number(sum->repeat_hausdorff95);
    print_number(ratio(sum->program_hausdorff95, sum->repeat_hausdorff95));
    printf("\n%6s %-5s %6s", "p95", "mid", "");
    print_number(sum->program_chamfer_p95);
    print_number(sum->repeat_chamfer_p95);
    printf("\n\n%zu mid-frames, %zu input frames (largest input-frame chamfer %.6g)\n", sum->mid_count,
           sum->input_count, sum->input_chamfer_max);
    double overall = ratio(sum->program_chamfer, sum->repeat_chamfer);
    if (isnan(overall))
        printf("overall chamfer ratio program/repeat: - (the repeat baseline scores 0)\n");
    else
        printf("overall chamfer ratio program/repeat: %.4f\n", overall);
}

static json_t *json_number_or_null(double value)
{
    return isfinite(value) ? json_real(value) : json_null();
}

static json_t *directed_json(const mf_directed_distance *d)
{
    return json_pack("{s:o, s:o, s:o}", "mean", json_number_or_null(d->mean), "p95", json_number_or_null(d->p95),
                     "max", json_number_or_null(d->max));
}

/* a = the shown frame (result or repeated input), b = the truth frame. */
static json_t *distance_json(const mf_surface_distance *d)
{
    return json_pack("{s:o, s:o, s:o, s:o}", "chamfer", json_number_or_null(d->chamfer), "hausdorff95",
                     json_number_or_null(d->hausdorff95), "shown_to_truth", directed_json(&d->a_to_b),
                     "truth_to_shown", directed_json(&d->b_to_a));
}

static json_t *frame_json(size_t j, const frame_score *s, const char *truth, const char *result)
{
    json_t *frame = json_pack("{s:I, s:s, s:s, s:s, s:o}", "index", (json_int_t)j, "kind",
                              s->is_input ? "input" : "mid", "truth", truth, "result", result, "program",
                              distance_json(&s->program));
    if (!frame)
        return NULL;
    if (s->is_input) {
        json_object_set_new(frame, "repeat_of", json_null());
        json_object_set_new(frame, "repeat", json_null());
        json_object_set_new(frame, "ratio", json_null());
    } else {
        json_object_set_new(frame, "repeat_of", json_integer((json_int_t)s->repeat_of));
        json_object_set_new(frame, "repeat", distance_json(&s->repeat));
        json_object_set_new(frame, "ratio", json_number_or_null(ratio(s->program.chamfer, s->repeat.chamfer)));
    }
    return frame;
}

static json_t *summary_json(const eval_summary *sum)
{
    int any = sum->mid_count > 0;
    double none = NAN;
    return json_pack(
        "{s:I, s:I, s:{s:o, s:o, s:o, s:o}, s:{s:o, s:o, s:o, s:o}, s:o, s:o, s:o}", "mid_frames",
        (json_int_t)sum->mid_count, "input_frames", (json_int_t)sum->input_count, "program", "chamfer_mean",
        json_number_or_null(any ? sum->program_chamfer : none), "chamfer_p95",
        json_number_or_null(any ? sum->program_chamfer_p95 : none), "chamfer_max",
        json_number_or_null(any ? sum->program_chamfer_max : none), "hausdorff95_mean",
        json_number_or_null(any ? sum->program_hausdorff95 : none), "repeat", "chamfer_mean",
        json_number_or_null(any ? sum->repeat_chamfer : none), "chamfer_p95",
        json_number_or_null(any ? sum->repeat_chamfer_p95 : none), "chamfer_max",
        json_number_or_null(any ? sum->repeat_chamfer_max : none), "hausdorff95_mean",
        json_number_or_null(any ? sum->repeat_hausdorff95 : none), "ratio_chamfer",
        json_number_or_null(ratio(sum->program_chamfer, sum->repeat_chamfer)), "ratio_hausdorff95",
        json_number_or_null(ratio(sum->program_hausdorff95, sum->repeat_hausdorff95)), "input_chamfer_max",
        json_number_or_null(sum->input_chamfer_max));
}

static json_t *report_json(const eval_options *opt, char **truth, char **result, const frame_score *scores,
                           size_t count, const eval_summary *sum)
{
    json_t *frames = json_array();
    if (!frames)
        return NULL;
    for (size_t j = 0; j < count; j++)
        if (json_array_append_new(frames, frame_json(j, &scores[j], truth[j], result[j])) != 0) {
            json_decref(frames);
            return NULL;
        }
    return json_pack("{s:s, s:i, s:I, s:I, s:s, s:s, s:s, s:o, s:o}", "format", "midframe-eval/1", "step",
                     opt->step, "samples", (json_int_t)opt->metrics.samples, "seed",
                     (json_int_t)opt->metrics.seed, "result_dir", opt->result_dir, "chamfer",
                     "mean of the two directed mean point-to-surface distances (mesh units)", "hausdorff95",
                     "larger of the two directed nearest-rank 95th percentiles (mesh units)", "frames", frames,
                     "summary", summary_json(sum));
}

/* The report is written to a temporary file beside its final name, opened
 * before any frame is scored (an unwritable place fails at once), and
 * renamed into place when complete. */
typedef struct report_file {
    const char *path;
    char *temp_path;
    FILE *file;
} report_file;

static int report_open(report_file *rf, const char *path)
{
    size_t length = strlen(path) + 16;
    rf->path = path;
    rf->file = NULL;
    rf->temp_path = malloc(length);
    if (!rf->temp_path) {
        cli_error("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    snprintf(rf->temp_path, length, "%s.tmp.XXXXXX", path);
    struct stat existing; /* the rename would replace a device or pipe by a regular file */
    if (lstat(path, &existing) == 0 && !S_ISREG(existing.st_mode) && !S_ISLNK(existing.st_mode)) {
        cli_error("%s: exists and is not a regular file: it is not replaced", path);
        free(rf->temp_path);
        rf->temp_path = NULL;
        return CLI_EXIT_OUTPUT;
    }
    int fd = mkstemp(rf->temp_path);
    if (fd >= 0) {
        fchmod(fd, 0644); /* as every other output, not mkstemp's 0600 */
        rf->file = fdopen(fd, "wb");
    }
    if (!rf->file) {
        cli_error("%s: cannot create the report here: %s", path, strerror(errno));
        if (fd >= 0) {
            close(fd);
            unlink(rf->temp_path);
        }
        free(rf->temp_path);
        rf->temp_path = NULL;
        return CLI_EXIT_OUTPUT;
    }
    return CLI_EXIT_OK;
}

static void report_abort(report_file *rf)
{
    if (rf->file) {
        fclose(rf->file);
        unlink(rf->temp_path);
    }
    free(rf->temp_path);
    rf->file = NULL;
    rf->temp_path = NULL;
}

static int report_commit(report_file *rf, const char *text)
{
    int ok = fputs(text, rf->file) >= 0 && fputc('\n', rf->file) != EOF && fflush(rf->file) == 0 &&
             fsync(fileno(rf->file)) == 0;
    ok = fclose(rf->file) == 0 && ok;
    rf->file = NULL;
    if (ok && rename(rf->temp_path, rf->path) == 0) {
        free(rf->temp_path);
        rf->temp_path = NULL;
        return CLI_EXIT_OK;
    }
    cli_error("%s: cannot write the report: %s", rf->path, strerror(errno));
    unlink(rf->temp_path);
    free(rf->temp_path);
    rf->temp_path = NULL;
    return CLI_EXIT_OUTPUT;
}

static int write_report(const eval_options *opt, char **truth, char **result, const frame_score *scores,
                        size_t count, const eval_summary *sum, report_file *rf)
{
    json_t *report = report_json(opt, truth, result, scores, count, sum);
    char *text = report ? json_dumps(report, JSON_INDENT(2) | JSON_REAL_PRECISION(12)) : NULL;
    json_decref(report);
    if (!text) {
        cli_error("out of memory building the report");
        return CLI_EXIT_INTERNAL;
    }
    int code = report_commit(rf, text);
    free(text);
    return code;
}

/* ---------------------------------------------------------------------
 * The command
 * ------------------------------------------------------------------- */

static int parse_seed(const char *command, const cli_option *option, const char *text, void *field)
{
    (void)option;
    char *end = NULL;
    errno = 0;
    unsigned long long seed = strtoull(text, &end, 10);
    if (errno || end == text || *end || text[0] == '-')
        return cli_usage_error(command, "--seed expects a non-negative integer, not '%s'", text);
    *(uint64_t *)field = (uint64_t)seed;
    return 0;
}

static int parse_samples(const char *command, const cli_option *option, const char *text, void *field)
{
    int samples = 0;
    if (cli_parse_int(command, "--samples", text, (long)option->min, (long)option->max, &samples))
        return 1;
    *(uint32_t *)field = (uint32_t)samples;
    return 0;
}

#define OPT(field) CLI_TARGET_COMMAND, offsetof(eval_options, field)

/* The help is print_usage's; the table parses. */
static const cli_option eval_options_table[] = {
    {"step", 'k', "K", CLI_INT, OPT(step), 1, 1000000, NULL, NULL, NULL, NULL},
    {"result", 'r', "OUTDIR", CLI_STRING, OPT(result_dir), 0, 0, NULL, NULL, NULL, NULL},
    {"samples", 'n', "N", CLI_CUSTOM, OPT(metrics.samples), 1, 100000000, NULL, NULL, parse_samples, NULL},
    {"seed", 's', "S", CLI_CUSTOM, OPT(metrics.seed), 0, 0, NULL, NULL, parse_seed, NULL},
    {"output", 'o', "FILE", CLI_STRING, OPT(output_path), 0, 0, NULL, NULL, NULL, NULL},
    CLI_OPTION_END,
};

/* Returns 0, -1 after --help, or an exit code. */
static int parse_options(int argc, char **argv, eval_options *opt, int *out_first_input)
{
    static const cli_option *const tables[] = {eval_options_table, cli_common_options, NULL};
    mf_metrics_options_default(&opt->metrics);
    cli_targets targets = {{NULL, NULL, NULL, NULL, opt}};
    cli_parsed parsed;
    int code = cli_parse_options("eval", argc, argv, tables, NULL, &targets, print_usage, &parsed);
    if (code || parsed.help)
        return code ? code : -1;
    if (!opt->step)
        return cli_usage_error("eval", "--step K is required (every K-th truth frame was an input)");
    if (!opt->result_dir)
        return cli_usage_error("eval", "--result OUTDIR is required (the folder of the run's frames)");
    if (parsed.first_operand >= argc)
        return cli_usage_error("eval", "no truth frames given");
    *out_first_input = parsed.first_operand;
    return CLI_EXIT_OK;
}

/* The report must not replace a frame it was computed from. */
static int check_output_path(const char *output, char **truth, char **result, size_t count)
{
    for (size_t j = 0; j < count; j++)
        if (same_file(output, truth[j]) || same_file(output, result[j]))
            return cli_usage_error("eval", "the report %s would overwrite the input frame %s", output,
                                   same_file(output, truth[j]) ? truth[j] : result[j]);
    return CLI_EXIT_OK;
}

static int evaluate(const eval_options *opt, char **truth, char **result, size_t count, report_file *rf)
{
    frame_score *scores = calloc(count, sizeof *scores);
    if (!scores) {
        cli_error("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    input_cache cache = {NULL, 0};
    cli_progress progress;
    cli_progress_begin(&progress, "eval");
    int code = CLI_EXIT_OK;
    for (size_t j = 0; j < count && code == CLI_EXIT_OK; j++) {
        double start = cli_now_seconds();
        code = score_frame(opt, truth, result, count, j, &cache, &scores[j]);
        if (code == CLI_EXIT_OK)
            cli_log(2, "frame %zu (%s): chamfer %.6g, %.3f s", j, scores[j].is_input ? "input" : "mid",
                    scores[j].program.chamfer, cli_now_seconds() - start);
        cli_progress_update(&progress, j + 1, count);
    }
    cli_progress_end(&progress);
    mf_surface_index_free(cache.index);

    eval_summary sum;
    if (code == CLI_EXIT_OK)
        code = summarize(scores, count, &sum);
    if (code == CLI_EXIT_OK && cli_verbosity() >= 1) {
        print_table(scores, count, &sum);
        fflush(stdout);
    }
    if (code == CLI_EXIT_OK)
        code = write_report(opt, truth, result, scores, count, &sum, rf);
    if (code == CLI_EXIT_OK)
        cli_log(1, "wrote %s", opt->output_path);
    free(scores);
    return code;
}

int cmd_eval(int argc, char **argv); /* called from main.c */

int cmd_eval(int argc, char **argv)
{
    eval_options opt;
    memset(&opt, 0, sizeof opt);
    int first_input = 0;
    int code = parse_options(argc, argv, &opt, &first_input);
    if (code != CLI_EXIT_OK)
        return code < 0 ? CLI_EXIT_OK : code;

    char **truth = NULL, **result = NULL, *default_output = NULL;
    size_t count = 0;
    code = cli_collect_inputs(argc - first_input, argv + first_input, &truth, &count);
    if (code == CLI_EXIT_OK)
        code = find_result_frames(opt.result_dir, count, &result);
    if (code == CLI_EXIT_OK && !opt.output_path) {
        size_t length = strlen(opt.result_dir) + sizeof "/eval.json";
        default_output = malloc(length);
        if (!default_output) {
            cli_error("out of memory");
            code = CLI_EXIT_INTERNAL;
        } else {
            snprintf(default_output, length, "%s/eval.json", opt.result_dir);
            opt.output_path = default_output;
        }
    }
    if (code == CLI_EXIT_OK)
        code = check_output_path(opt.output_path, truth, result, count);
    report_file report = {NULL, NULL, NULL};
    if (code == CLI_EXIT_OK)
        code = report_open(&report, opt.output_path);
    if (code == CLI_EXIT_OK)
        code = evaluate(&opt, truth, result, count, &report);
    report_abort(&report);
    cli_free_paths(truth, count);
    cli_free_paths(result, count);
    free(default_output);
    return code;
}
