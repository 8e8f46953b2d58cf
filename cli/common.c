/* Error printing, option parsing, input collection and progress for the CLI. */
#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"

/* The program's one piece of state: -q and -v set it while the options are
 * parsed, the printing functions read it. */
static int verbosity = 1;

int cli_verbosity(void)
{
    return verbosity;
}

void cli_set_verbosity(int level)
{
    verbosity = level;
}

static void print_prefixed(const char *prefix, const char *format, va_list args)
{
    fprintf(stderr, "midframe: %s", prefix);
    vfprintf(stderr, format, args);
    fputc('\n', stderr);
}

void cli_error(const char *format, ...)
{
    va_list args;
    va_start(args, format);
    print_prefixed("error: ", format, args);
    va_end(args);
}

void cli_warning(const char *format, ...)
{
    if (cli_verbosity() < 1)
        return;
    va_list args;
    va_start(args, format);
    print_prefixed("warning: ", format, args);
    va_end(args);
}

void cli_log(int level, const char *format, ...)
{
    if (cli_verbosity() < level)
        return;
    va_list args;
    va_start(args, format);
    vfprintf(stderr, format, args);
    va_end(args);
    fputc('\n', stderr);
}

static int fail_with(const mf_error *err, int code)
{
    cli_error("%s", err->message[0] ? err->message : mf_status_string(err->status));
    if (err->status == MF_ERROR_NOMEM || err->status == MF_ERROR_INTERNAL)
        return CLI_EXIT_INTERNAL;
    return code;
}

int cli_fail_input(const mf_error *err)
{
    return fail_with(err, CLI_EXIT_INPUT);
}

int cli_fail_output(const mf_error *err)
{
    return fail_with(err, CLI_EXIT_OUTPUT);
}

void cli_report_fit(size_t index, const char *path, const mf_frame_fit *fit)
{
    if (fit->refit)
        cli_log(2, "frame %zu (%s): the torso re-search explained it (fit cost %.3g per voxel against a typical "
                "%.3g)", index, path, fit->cost, fit->typical_cost);
    if (fit->poor)
        cli_warning("frame %zu (%s): fit cost %.3g per voxel against a typical %.3g, %.1f%% of its surface "
                    "unexplained against a typical %.1f%% (a second body, or a motion the tracker did not follow?)",
                    index, path, fit->cost, fit->typical_cost, 100 * fit->unexplained, 100 * fit->typical_unexplained);
}

int cli_usage_error(const char *command, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    print_prefixed("error: ", format, args);
    va_end(args);
    fprintf(stderr, "see 'midframe %s --help'\n", command);
    return CLI_EXIT_USAGE;
}

int cli_parse_int(const char *command, const char *option, const char *text, long min, long max, int *out)
{
    char *end = NULL;
    errno = 0;
    long value = strtol(text, &end, 10);
    if (errno || end == text || *end != '\0' || value < min || value > max) {
        cli_usage_error(command, "%s expects an integer from %ld to %ld, not '%s'", option, min, max, text);
        return 1;
    }
    *out = (int)value;
    return 0;
}

int cli_parse_double(const char *command, const char *option, const char *text, double min, double max,
                     double *out)
{
    char *end = NULL;
    errno = 0;
    double value = strtod(text, &end);
    if (errno || end == text || *end != '\0' || !isfinite(value) || value < min || value > max) {
        cli_usage_error(command, "%s expects a number from %g to %g, not '%s'", option, min, max, text);
        return 1;
    }
    *out = value;
    return 0;
}


int cli_natural_compare(const char *a, const char *b)
{
    while (*a && *b) {
        if (isdigit((unsigned char)*a) && isdigit((unsigned char)*b)) {
            while (*a == '0')
                a++;
            while (*b == '0')
                b++;
            size_t da = 0, db = 0;
            while (isdigit((unsigned char)a[da]))
                da++;
            while (isdigit((unsigned char)b[db]))
                db++;
            if (da != db)
                return da < db ? -1 : 1;
            int c = strncmp(a, b, da);
            if (c)
                return c;
            a += da;
            b += db;
        } else {
            if (*a != *b)
                return (unsigned char)*a < (unsigned char)*b ? -1 : 1;
            a++;
            b++;
        }
    }
    return (unsigned char)*a - (unsigned char)*b;
}

static int compare_paths(const void *a, const void *b)
{
    return cli_natural_compare(*(char *const *)a, *(char *const *)b);
}

void cli_free_paths(char **paths, size_t count)
{
    if (!paths)
        return;
    for (size_t i = 0; i < count; i++)
        free(paths[i]);
    free(paths);
}

static int is_directory(const char *path)
{
    struct stat info;
    return stat(path, &info) == 0 && S_ISDIR(info.st_mode);
}

/* One input for the duplicate checks: its file, its stem, its place. */
typedef struct input_key {
    dev_t dev;
    ino_t ino;
    int found;            /* stat succeeded */
    const char *path;
    size_t stem_length;   /* the path without its extension */
    size_t index;
} input_key;

static int compare_files(const void *a, const void *b)
{
    const input_key *x = a, *y = b;
    if (x->found != y->found)
        return x->found < y->found ? -1 : 1;
    if (x->dev != y->dev)
        return x->dev < y->dev ? -1 : 1;
    if (x->ino != y->ino)
        return x->ino < y->ino ? -1 : 1;
    return x->index < y->index ? -1 : x->index > y->index;
}

static int stem_order(const input_key *x, const input_key *y)
{
    size_t n = x->stem_length < y->stem_length ? x->stem_length : y->stem_length;
    int c = strncmp(x->path, y->path, n);
    if (c || x->stem_length == y->stem_length)
        return c;
    return x->stem_length < y->stem_length ? -1 : 1;
}

static int compare_stems(const void *a, const void *b)
{
    const input_key *x = a, *y = b;
    int c = stem_order(x, y);
    return c ? c : x->index < y->index ? -1 : x->index > y->index;
}

/* Refuses two inputs that are one file (by device and inode: the same name
 * twice, a hard or symbolic link) and, in a folder (by_stem), one frame in
 * two formats (frame_000.ply beside frame_000.obj): either would be taken as
 * an extra frame. Sorted, so a folder of many frames is checked in n log n. */
static int refuse_duplicates(char **paths, size_t count, int by_stem)
{
    input_key *keys = calloc(count + 1, sizeof *keys);
    if (!keys) {
        cli_error("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    for (size_t i = 0; i < count; i++) {
        struct stat info;
        keys[i].found = stat(paths[i], &info) == 0;
        keys[i].dev = keys[i].found ? info.st_dev : 0;
        keys[i].ino = keys[i].found ? info.st_ino : 0;
        keys[i].path = paths[i];
        const char *dot = strrchr(paths[i], '.'), *slash = strrchr(paths[i], '/');
        keys[i].stem_length = dot && (!slash || dot > slash) ? (size_t)(dot - paths[i]) : strlen(paths[i]);
        keys[i].index = i;
    }
    int code = CLI_EXIT_OK;
    qsort(keys, count, sizeof *keys, compare_files);
    for (size_t i = 1; i < count && code == CLI_EXIT_OK; i++) {
        if (keys[i].found && keys[i - 1].found && keys[i].dev == keys[i - 1].dev && keys[i].ino == keys[i - 1].ino) {
            if (by_stem)
                cli_error("%s: the same file as %s (a link?); a folder's frames must be distinct files",
                          keys[i].path, keys[i - 1].path);
            else
                cli_error("%s: input given twice (also as %s)", keys[i].path, keys[i - 1].path);
            code = CLI_EXIT_INPUT;
        }
    }
    if (by_stem && code == CLI_EXIT_OK) {
        qsort(keys, count, sizeof *keys, compare_stems);
        for (size_t i = 1; i < count && code == CLI_EXIT_OK; i++) {
            if (stem_order(&keys[i], &keys[i - 1]) == 0) {
                cli_error("%s and %s: the same frame in two formats; keep one of them in the folder",
                          keys[i - 1].path, keys[i].path);
                code = CLI_EXIT_INPUT;
            }
        }
    }
    free(keys);
    return code;
}

static int list_mesh_directory(const char *dir, char ***out_paths, size_t *out_count)
{
    DIR *d = opendir(dir);
    if (!d) {
        cli_error("%s: cannot open directory: %s", dir, strerror(errno));
        return CLI_EXIT_INPUT;
    }
    char **paths = NULL;
    size_t count = 0, capacity = 0;
    int code = CLI_EXIT_OK;
    struct dirent *entry;
    while ((entry = readdir(d)) != NULL) {
        if (entry->d_name[0] == '.' || mf_mesh_format_from_path(entry->d_name) == MF_MESH_FORMAT_AUTO)
            continue;
        if (count == capacity) {
            capacity = capacity ? 2 * capacity : 64;
            char **grown = realloc(paths, capacity * sizeof *paths);
            if (!grown) {
                code = CLI_EXIT_INTERNAL;
                break;
            }
            paths = grown;
        }
        size_t length = strlen(dir) + strlen(entry->d_name) + 2;
        paths[count] = malloc(length);
        if (!paths[count]) {
            code = CLI_EXIT_INTERNAL;
            break;
        }
        snprintf(paths[count], length, "%s/%s", dir, entry->d_name);
        count++;
    }
    closedir(d);
    if (code == CLI_EXIT_OK && count == 0) {
        cli_error("%s: no mesh files (.ply, .obj, .off) in this directory", dir);
        code = CLI_EXIT_INPUT;
    }
    if (code != CLI_EXIT_OK) {
        if (code == CLI_EXIT_INTERNAL)
            cli_error("out of memory listing %s", dir);
        cli_free_paths(paths, count);
        return code;
    }
    qsort(paths, count, sizeof *paths, compare_paths);
    code = refuse_duplicates(paths, count, 1);
    if (code != CLI_EXIT_OK) {
        cli_free_paths(paths, count);
        return code;
    }
    *out_paths = paths;
    *out_count = count;
    return CLI_EXIT_OK;
}

int cli_collect_inputs(int count, char **args, char ***out_paths, size_t *out_count)
{
    *out_paths = NULL;
    *out_count = 0;
    if (count == 1 && is_directory(args[0]))
        return list_mesh_directory(args[0], out_paths, out_count);
    char **paths = calloc((size_t)count + 1, sizeof *paths);
    if (!paths) {
        cli_error("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    for (int i = 0; i < count; i++) {
        if (is_directory(args[i])) {
            cli_error("%s: is a directory (give one directory alone, or files)", args[i]);
            cli_free_paths(paths, (size_t)i);
            return CLI_EXIT_INPUT;
        }
        paths[i] = strdup(args[i]);
        if (!paths[i]) {
            cli_free_paths(paths, (size_t)i);
            cli_error("out of memory");
            return CLI_EXIT_INTERNAL;
        }
    }
    /* The same file twice (by name or through another path) is almost surely a mistake. */
    int code = refuse_duplicates(paths, (size_t)count, 0);
    if (code != CLI_EXIT_OK) {
        cli_free_paths(paths, (size_t)count);
        return code;
    }
    *out_paths = paths;
    *out_count = (size_t)count;
    return CLI_EXIT_OK;
}

double cli_now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void cli_progress_begin(cli_progress *progress, const char *label)
{
    progress->enabled = cli_verbosity() >= 1 && isatty(STDERR_FILENO);
    progress->start_seconds = cli_now_seconds();
    progress->last_draw_seconds = -1.0;
    progress->label = label;
}

void cli_progress_update(cli_progress *progress, size_t done, size_t total)
{
    if (!progress->enabled)
        return;
    double now = cli_now_seconds();
    if (done < total && progress->last_draw_seconds >= 0 && now - progress->last_draw_seconds < 0.25)
        return;
    progress->last_draw_seconds = now;
    double elapsed = now - progress->start_seconds;
    double rate = elapsed > 0 ? (double)done / elapsed : 0.0;
    double left = rate > 0 ? (double)(total - done) / rate : 0.0;
    int width = 30;
    int filled = total ? (int)((double)width * (double)done / (double)total) : width;
    char bar[64];
    for (int i = 0; i < width; i++)
        bar[i] = i < filled ? '#' : '.';
    bar[width] = '\0';
    fprintf(stderr, "\r%s [%s] %zu/%zu  %.1f frames/s  %.0f s left ", progress->label, bar, done, total, rate,
            left);
    fflush(stderr);
}

void cli_progress_end(cli_progress *progress)
{
    if (progress->enabled && progress->last_draw_seconds >= 0) {
        fputs("\r\033[K", stderr);
        fflush(stderr);
    }
}

void cli_report_grid(const mf_sequence_grid *grid, const char *const *names)
{
    const mf_grid *first = &grid->first;
    cli_log(2, "grid: voxel %.6g (body size %.4g); frame 0's window %d x %d x %d voxels at (%.6g, %.6g, %.6g), "
            "the largest %d x %d x %d (%.1f MiB)",
            grid->lattice.voxel_size, grid->body_size, first->dims[0], first->dims[1], first->dims[2],
            first->origin[0], first->origin[1], first->origin[2], grid->largest[0], grid->largest[1],
            grid->largest[2], grid->window_bytes / 1048576.0);
    size_t listed = grid->far_count < MF_GRID_FAR_LISTED ? grid->far_count : MF_GRID_FAR_LISTED;
    for (size_t k = 0; k < listed; k++)
        cli_warning("%s (frame %zu): its box lies %.1f body sizes from its neighbours' (moved by mistake, or "
                    "another coordinate system?); it gets its own window and costs only itself",
                    names[grid->far_frames[k]], grid->far_frames[k], grid->far_jumps[k]);
    if (grid->far_count > listed)
        cli_warning("%zu more frames lie far from their neighbours", grid->far_count - listed);
}
