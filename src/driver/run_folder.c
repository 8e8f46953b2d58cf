/* The output folder of `midframe run` (the streaming driver of the method of
 * Xu, Yamasaki and Aizawa, sequence.c): a folder holds one run only, whatever
 * stopped the last one.
 *  - The run marker (.midframe-run.json, written atomically before the first
 *    frame) records the run's identity (version, options, inputs by real
 *    path, size and modification time), its writer (pid and host tag) and
 *    its state; motion.json, written last, still marks a complete run.
 *  - The checkpoint (.midframe-checkpoint, native byte order, atomic) holds
 *    what the run carries between inputs and cannot recompute from the files:
 *    the tracker's state, the motion records so far (full precision: the
 *    smooth timing and the binding use them) and the output counter.
 *  - rig.json holds the rig the run used (so every run folder says which rig
 *    made it); rig.png, the preview of an automatic rig, is the caller's.
 *  - Clearing removes the earlier run's frames before this run writes its
 *    first one, and the temporaries of writers that are provably gone. */
#include <dirent.h>
#include <errno.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "base/internal.h"
#include "driver/run_folder.h"

#define MARKER_FORMAT "midframe-run/1"
#define CHECKPOINT_MAGIC "midframe-checkpoint/1\n"
#define BYTE_ORDER_MARK 0x01020304u

/* ------------------------------------------------------------ file names */

/* Is name an output frame, frame_<digits>.<ply|obj|off>? */
static int is_frame_name(const char *name, uint64_t *out_index)
{
    if (strncmp(name, "frame_", 6) != 0)
        return 0;
    const char *p = name + 6;
    uint64_t index = 0;
    int digits = 0;
    while (*p >= '0' && *p <= '9' && digits < 18) {
        index = index * 10 + (uint64_t)(*p - '0');
        p++;
        digits++;
    }
    if (digits == 0 || *p != '.')
        return 0;
    p++;
    if (strcmp(p, "ply") && strcmp(p, "obj") && strcmp(p, "off"))
        return 0;
    *out_index = index;
    return 1;
}

static char *join_path(const char *dir, const char *name)
{
    size_t length = strlen(dir) + strlen(name) + 2;
    char *path = malloc(length);
    if (path)
        snprintf(path, length, "%s/%s", dir, name);
    return path;
}

mf_status mf__run_folder_remove(const char *output_dir, const char *name, mf_error *err)
{
    char *path = join_path(output_dir, name);
    if (!path)
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory");
    mf_status status = MF_OK;
    if (remove(path) != 0 && errno != ENOENT)
        status = mf__error_set(err, MF_ERROR_IO, "%s: cannot remove the earlier run's file: %s", path,
                               strerror(errno));
    free(path);
    return status;
}

/* ------------------------------------------------------------ the rig */

/* Equal as a rig file holds them (mf_rig_round): a file of more decimals
 * is this rig too. */
static int same_rig(mf_rig a_copy, mf_rig b_copy)
{
    const mf_rig *a = &a_copy, *b = &b_copy;
    mf_rig_round(&a_copy);
    mf_rig_round(&b_copy);
    if (memcmp(a->joints, b->joints, sizeof a->joints) != 0 || memcmp(a->has_end, b->has_end, sizeof a->has_end))
        return 0;
    for (int e = 0; e < MF_END_COUNT; e++)
        if (a->has_end[e] && memcmp(a->ends[e], b->ends[e], sizeof a->ends[e]) != 0)
            return 0;
    return 1;
}

mf_status mf__run_folder_write_rig(const char *output_dir, const mf_rig *rest, int *out_wrote, mf_error *err)
{
    *out_wrote = 0;
    char *path = join_path(output_dir, MF__RIG_FILE_NAME);
    if (!path)
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory");
    mf_rig there;
    mf_status status = MF_OK;
    if (mf_rig_read(path, &there, NULL) != MF_OK || !same_rig(there, *rest)) {
        status = mf_rig_write(path, rest, err);
        *out_wrote = status == MF_OK;
    }
    free(path);
    return status;
}

/* ------------------------------------------------------------ the marker */

/* Reads the marker's head (state, writer); 0 when it is not one of ours. */
static int parse_marker_head(const char *text, mf__run_folder *out)
{
    if (strncmp(text, "{\"format\":\"" MARKER_FORMAT "\",", strlen("{\"format\":\"" MARKER_FORMAT "\",")) != 0)
        return 0;
    const char *state = strstr(text, "\"state\":\"");
    const char *writer = strstr(text, "\"writer\":\"");
    if (!state || !writer)
        return 0;
    state += strlen("\"state\":\"");
    size_t length = strcspn(state, "\"");
    if (length == 0 || length >= sizeof out->state)
        return 0;
    memcpy(out->state, state, length);
    out->state[length] = '\0';
    writer += strlen("\"writer\":\"");
    size_t writer_length = strcspn(writer, "\"");
    out->writer_pid = strtol(writer, NULL, 10);
    char own[64];
    int own_length = mf__process_tag(own, sizeof own);
    int own_process = writer_length == (size_t)own_length && strncmp(writer, own, writer_length) == 0;
    /* Only a writer provably alive on this host blocks the folder: one on
     * another host (a lost node) cannot be seen, and the caller chose to resume
     * or replace its run. */
    out->writer_alive = !own_process && strcmp(out->state, "running") == 0 &&
                        mf__writer_state(writer, writer_length) == MF__WRITER_ALIVE;
    return 1;
}

static void inspect_marker(const char *output_dir, mf__run_folder *out)
{
    char *path = join_path(output_dir, MF__MARKER_FILE_NAME);
    char *text = NULL;
    size_t size = 0;
    if (path && mf__file_read_all(path, &text, &size, NULL) == MF_OK)
        out->has_marker = parse_marker_head(text, out);
    free(text);
    free(path);
}

mf_status mf__run_folder_inspect(const char *output_dir, mf__run_folder *out, mf_error *err)
{
    memset(out, 0, sizeof *out);
    DIR *dir = opendir(output_dir);
    if (!dir)
        return mf__error_set(err, MF_ERROR_IO, "%s: cannot list the output folder: %s", output_dir,
                             strerror(errno));
    struct dirent *entry;
    while ((entry = readdir(dir)) != NULL) {
        uint64_t index;
        int is_motion = strcmp(entry->d_name, MF__MOTION_FILE_NAME) == 0;
        int is_frame = is_frame_name(entry->d_name, &index);
        out->has_motion |= is_motion;
        out->frames += (uint64_t)is_frame;
        if ((is_motion || is_frame) && !out->first_output[0])
            snprintf(out->first_output, sizeof out->first_output, "%.60s", entry->d_name);
    }
    closedir(dir);
    inspect_marker(output_dir, out);
    return MF_OK;
}

/* Appends text to a growing buffer; 0 when out of memory. */
static int append(char **buffer, size_t *length, size_t *capacity, const char *text)
{
    size_t add = strlen(text);
    if (mf__array_grow((void **)buffer, capacity, *length + add + 1, 1) != 0)
        return 0;
    memcpy(*buffer + *length, text, add + 1);
    *length += add;
    return 1;
}

/* "option.<name>=<value>\n" (%.17g: every int and double exactly). */
static void put_option(char *out, size_t size, size_t *used, const char *name, double value)
{
    if (*used < size)
        *used += (size_t)snprintf(out + *used, size - *used, "option.%s=%.17g\n", name, value);
}

/* The options that shape the output, one line each, named as the command
 * line names them (enums by their number). Threads, memory caps, callbacks
 * and the folder options (force, resume, checkpoints) change no byte of the
 * output, so they may differ in a resume. */
static void describe_options(const mf_sequence_options *o, char *out, size_t size)
{
    const mf_track_options *t = &o->track;
    const mf_refine_options *r = &o->refine_options;
    const struct {
        const char *name;
        double value;
    } options[] = {
        {"resolution", o->grid.resolution}, {"voxel-size", o->grid.voxel_size}, {"margin", o->grid.margin},
        {"outlier-ratio", o->grid.outlier_ratio}, {"directions", o->voxelize.directions},
        {"no-surface", o->voxelize.no_surface}, {"distance", o->metric}, {"cost", t->cost}, {"sample", t->sample},
        {"search", t->search}, {"voxels", t->voxels}, {"step", t->step_degrees}, {"range", t->range_degrees},
        {"reverse-weight", t->reverse_weight}, {"cap", t->cap}, {"predict", t->predict}, {"passes", t->passes},
        {"max-iterations", t->max_iterations}, {"recover", t->recover_threshold},
        {"recover-range", t->recover_range_degrees}, {"recover-step", t->recover_step_degrees},
        {"reanchor", t->reanchor}, {"refit", t->refit_ratio}, {"poor-fit", t->poor_fit_ratio}, {"rate-numerator", (double)o->rate.step_num},
        {"rate-denominator", (double)o->rate.step_den}, {"fps-in", o->fps_in}, {"interp", o->interpolate.mode},
        {"timing", o->interpolate.timing}, {"blend", o->blend_voxels}, {"refine", o->refine_mode},
        {"refine-distance", r->max_distance}, {"refine-normal", r->min_normal_dot},
        {"refine-smooth", r->smoothing_passes}, {"refine-iterations", r->iterations},
        {"refine-no-displacement", r->no_displacement}, {"refine-no-colors", r->no_colors}, {"color", o->color},
        {"endpoint-stats", o->measure_endpoints}, {"format", o->format},
    };
    size_t used = 0;
    out[0] = '\0';
    for (size_t i = 0; i < sizeof options / sizeof options[0]; i++)
        put_option(out, size, &used, options[i].name, options[i].value);
}

/* "input.<i>=<real path> <size> <mtime s.ns>" */
static mf_status describe_input(const char *input, size_t i, char *out, size_t size, mf_error *err)
{
    char real[PATH_MAX];
    struct stat info;
    if (!realpath(input, real) || stat(real, &info) != 0)
        return mf__error_set(err, MF_ERROR_IO, "%s: cannot examine the input: %s", input, strerror(errno));
    snprintf(out, size, "input.%zu=%s %lld %lld.%09ld\n", i, real, (long long)info.st_size,
             (long long)info.st_mtim.tv_sec, (long)info.st_mtim.tv_nsec);
    return MF_OK;
}

/* "rig=<hash>" and "labels=<count> <hash>": what the reference body is built
 * from, by content (the same rig from another file is the same run). */
static void describe_body(const mf_rig *rest, const uint8_t *labels, size_t label_count, char *out, size_t size)
{
    uint64_t rig = mf__hash_bytes(rest->joints, sizeof rest->joints) ^
                   (mf__hash_bytes(rest->ends, sizeof rest->ends) * 31) ^
                   (mf__hash_bytes(rest->has_end, sizeof rest->has_end) * 961);
    uint64_t labelled = labels ? mf__hash_bytes(labels, label_count) : 0;
    snprintf(out, size, "rig=%016llx\nlabels=%zu %016llx\n", (unsigned long long)rig, labels ? label_count : 0,
             (unsigned long long)labelled);
}

mf_status mf__run_identity_build(const char *const *inputs, size_t input_count, const mf_rig *rest,
                                 const uint8_t *labels, size_t label_count, const mf_sequence_options *options,
                                 char **out_text, mf_error *err)
{
    *out_text = NULL;
    char *text = NULL;
    size_t length = 0, capacity = 0;
    char line[PATH_MAX + 128];
    snprintf(line, sizeof line, "version=%s\ninputs=%zu\n", mf_version_string(), input_count);
    int ok = append(&text, &length, &capacity, line);
    describe_body(rest, labels, label_count, line, sizeof line);
    ok = ok && append(&text, &length, &capacity, line);
    char described[2048];
    describe_options(options, described, sizeof described);
    ok = ok && append(&text, &length, &capacity, described);
    mf_status status = MF_OK;
    for (size_t i = 0; ok && i < input_count && status == MF_OK; i++) {
        status = describe_input(inputs[i], i, line, sizeof line, err);
        ok = status != MF_OK || append(&text, &length, &capacity, line);
    }
    if (status == MF_OK && !ok)
        status = mf__error_set(err, MF_ERROR_NOMEM, "out of memory for the run's identity");
    if (status != MF_OK) {
        free(text);
        return status;
    }
    *out_text = text;
    return MF_OK;
}

/* One identity line as a JSON string (quotes, backslashes and control bytes escaped). */
static void put_json_line(FILE *file, const char *line, size_t length)
{
    fputc('"', file);
    for (size_t i = 0; i < length; i++) {
        unsigned char c = (unsigned char)line[i];
        if (c == '"' || c == '\\')
            fprintf(file, "\\%c", c);
        else if (c < 0x20)
            fprintf(file, "\\u%04x", c);
        else
            fputc(c, file);
    }
    fputc('"', file);
}

/* Opens output_dir/name for an atomic write. */
static mf_status open_in_folder(mf__atomic_file *af, const char *output_dir, const char *name, mf_error *err)
{
    char *path = join_path(output_dir, name);
    if (!path)
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory");
    mf_status status = mf__atomic_open(af, path, err);
    free(path);
    return status;
}

mf_status mf__run_marker_write(const char *output_dir, const char *identity, const char *state, mf_error *err)
{
    mf__atomic_file af;
    mf_status status = open_in_folder(&af, output_dir, MF__MARKER_FILE_NAME, err);
    if (status != MF_OK)
        return status;
    char writer[64], started[32];
    mf__process_tag(writer, sizeof writer);
    time_t now = time(NULL);
    struct tm utc;
    strftime(started, sizeof started, "%Y-%m-%dT%H:%M:%SZ", gmtime_r(&now, &utc));
    fprintf(af.file, "{\"format\":\"" MARKER_FORMAT "\",\"state\":\"%s\",\"writer\":\"%s\",\"started\":\"%s\",\n"
            "\"identity\":[\n", state, writer, started);
    for (const char *line = identity; *line;) {
        size_t length = strcspn(line, "\n");
        put_json_line(af.file, line, length);
        fputs(",\n", af.file);
        line += length + (line[length] == '\n');
    }
    fputs("\"end\"]}\n", af.file);
    return mf__atomic_commit(&af, err);
}

/* The marker's identity block, unescaped back to "key=value\n" lines.
 * out_text: owned by the caller. */
static mf_status read_marker_identity(const char *path, char **out_text, mf_error *err)
{
    *out_text = NULL;
    char *data = NULL;
    size_t size = 0;
    mf_status status = mf__file_read_all(path, &data, &size, err);
    if (status != MF_OK)
        return status;
    const char *p = strstr(data, "\n\"identity\":[\n");
    char *text = malloc(size + 1);
    if (!text || !p) {
        free(data);
        free(text);
        return text ? mf__error_set(err, MF_ERROR_PARSE, "%s: not a midframe run marker", path)
                    : mf__error_set(err, MF_ERROR_NOMEM, "out of memory");
    }
    size_t length = 0;
    for (p += strlen("\n\"identity\":[\n"); *p == '"' && strncmp(p, "\"end\"]}", 7) != 0;) {
        for (p++; *p && *p != '"'; p++) {
            unsigned code;
            if (*p == '\\' && p[1] == 'u' && sscanf(p + 2, "%4x", &code) == 1) {
                text[length++] = (char)code;
                p += 5;
            } else {
                text[length++] = *p == '\\' && p[1] ? *++p : *p;
            }
        }
        text[length++] = '\n';
        p += *p == '"';
        p += strspn(p, ",\n");
    }
    text[length] = '\0';
    free(data);
    *out_text = text;
    return MF_OK;
}

/* The value of key in "key=value\n" lines, its length in *out_length; NULL if absent. */
static const char *find_value(const char *text, const char *key, size_t key_length, size_t *out_length)
{
    for (const char *line = text; *line; line += strcspn(line, "\n") + (line[strcspn(line, "\n")] == '\n')) {
        if (strncmp(line, key, key_length) == 0 && line[key_length] == '=') {
            *out_length = strcspn(line + key_length + 1, "\n");
            return line + key_length + 1;
        }
    }
    return NULL;
}

/* Names the first differences between the marker's identity and this run's. */
static mf_status describe_mismatch(const char *output_dir, const char *found, const char *identity, mf_error *err)
{
    char message[MF_ERROR_MESSAGE_SIZE] = "";
    size_t used = 0;
    int shown = 0, more = 0;
    for (const char *line = identity; *line; line += strcspn(line, "\n") + 1) {
        size_t key_length = strcspn(line, "="), line_length = strcspn(line, "\n"), found_length = 0;
        const char *value = line + key_length + 1, *earlier = find_value(found, line, key_length, &found_length);
        size_t length = line_length - key_length - 1;
        if (earlier && found_length == length && memcmp(earlier, value, length) == 0)
            continue;
        if (shown++ == 3 || used >= sizeof message) {
            more++;
            continue;
        }
        used += (size_t)snprintf(message + used, sizeof message - used, "; %.*s: the run has '%.*s', now '%.*s'",
                                 (int)key_length, line, earlier ? (int)found_length : 4, earlier ? earlier : "none",
                                 (int)length, value);
    }
    if (!shown)
        return mf__error_set(err, MF_ERROR_INVALID, "%s: the run marker lists other inputs than these", output_dir);
    return mf__error_set(err, MF_ERROR_INVALID, "%s: cannot resume: the inputs or options differ from the run's%s%s",
                         output_dir, message, more ? " (and more)" : "");
}

mf_status mf__run_marker_match(const char *output_dir, const char *identity, mf_error *err)
{
    char *path = join_path(output_dir, MF__MARKER_FILE_NAME);
    if (!path)
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory");
    char *found = NULL;
    mf_status status = read_marker_identity(path, &found, err);
    free(path);
    if (status == MF_OK && strcmp(found, identity) != 0)
        status = describe_mismatch(output_dir, found, identity, err);
    free(found);
    return status;
}

/* ------------------------------------------------------------ clearing */

mf_status mf__run_folder_clear(const char *output_dir, uint64_t keep_count, mf_mesh_format keep_format,
                               mf_error *err)
{
    DIR *dir = opendir(output_dir);
    if (!dir)
        return mf__error_set(err, MF_ERROR_IO, "%s: cannot list the output folder: %s", output_dir,
                             strerror(errno));
    char keep_name[64];
    mf_sequence_frame_name(0, keep_format, keep_name, sizeof keep_name);
    const char *keep_extension = strrchr(keep_name, '.');
    mf_status status = MF_OK;
    struct dirent *entry;
    while (status == MF_OK && (entry = readdir(dir)) != NULL) {
        uint64_t index;
        const char *name = entry->d_name;
        int stale_frame = is_frame_name(name, &index) &&
                          (index >= keep_count || strcmp(strrchr(name, '.'), keep_extension) != 0);
        if (stale_frame || mf__temp_owner_gone(name))
            status = mf__run_folder_remove(output_dir, name, err);
    }
    closedir(dir);
    return status;
}

/* ------------------------------------------------------------ the checkpoint */

static void put_frame(FILE *file, const mf_motion_frame *f)
{
    fwrite(&f->index, sizeof f->index, 1, file);
    fwrite(&f->time, sizeof f->time, 1, file);
    fwrite(&f->pose, sizeof f->pose, 1, file); /* doubles only */
    fwrite(f->posed.joints, sizeof f->posed.joints, 1, file);
    fwrite(f->posed.ends, sizeof f->posed.ends, 1, file);
    fwrite(f->posed.has_end, sizeof f->posed.has_end, 1, file);
    fwrite(f->cost, sizeof f->cost, 1, file);
    fwrite(f->inside_share, sizeof f->inside_share, 1, file);
    fwrite(&f->evaluations, sizeof f->evaluations, 1, file);
    fwrite(&f->recovered, sizeof f->recovered, 1, file);
    fwrite(&f->fit.cost, sizeof(double), 1, file);
    fwrite(&f->fit.unexplained, sizeof(double), 1, file);
    fwrite(&f->fit.typical_cost, sizeof(double), 1, file);
    fwrite(&f->fit.typical_unexplained, sizeof(double), 1, file);
    fwrite(&f->fit.refit, sizeof(int), 1, file);
    fwrite(&f->fit.poor, sizeof(int), 1, file);
}

#define FRAME_BYTES                                                                                               \
    (sizeof(int32_t) + sizeof(double) + sizeof(mf_pose) + sizeof(double) * 3 * (MF_JOINT_COUNT + MF_END_COUNT) + \
     MF_END_COUNT + sizeof(double) * 2 * MF_SEGMENT_COUNT + sizeof(uint64_t) + sizeof(uint32_t) +            \
     4 * sizeof(double) + 2 * sizeof(int))
#define HEADER_BYTES (sizeof CHECKPOINT_MAGIC - 1 + sizeof(uint32_t) + 4 * sizeof(uint64_t) + 2 * sizeof(double) + \
                      2 * sizeof(mf_pose) + 2 * sizeof(uint64_t) + sizeof(double) * 2 * MF_FIT_HISTORY +     \
                      sizeof(uint64_t) + 3 * sizeof(double))

static void put_checkpoint(FILE *file, const mf__checkpoint *c)
{
    const uint32_t mark = BYTE_ORDER_MARK;
    const uint64_t frame_bytes = FRAME_BYTES;
    fputs(CHECKPOINT_MAGIC, file);
    fwrite(&mark, sizeof mark, 1, file);
    fwrite(&frame_bytes, sizeof frame_bytes, 1, file);
    fwrite(&c->identity_hash, sizeof c->identity_hash, 1, file);
    fwrite(&c->inputs_done, sizeof c->inputs_done, 1, file);
    fwrite(&c->next_output, sizeof c->next_output, 1, file);
    fwrite(&c->endpoint_sum_before, sizeof(double), 1, file);
    fwrite(&c->endpoint_sum_after, sizeof(double), 1, file);
    fwrite(&c->endpoint_pairs, sizeof c->endpoint_pairs, 1, file);
    fwrite(&c->tracker.pose, sizeof(mf_pose), 1, file);
    fwrite(&c->tracker.previous, sizeof(mf_pose), 1, file);
    fwrite(&c->tracker.frames_done, sizeof c->tracker.frames_done, 1, file);
    fwrite(c->tracker.fit_history, sizeof c->tracker.fit_history, 1, file);
    fwrite(&c->tracker.fit_count, sizeof c->tracker.fit_count, 1, file);
    fwrite(c->tracker.last_centre, sizeof c->tracker.last_centre, 1, file);
    for (uint64_t i = 0; i < c->inputs_done; i++)
        put_frame(file, &c->frames[i]);
}

/* The checkpoint's bytes, then their hash: a damaged checkpoint (a flipped
 * bit, a torn copy) is never taken for a good one. */
mf_status mf__checkpoint_write(const char *output_dir, const mf__checkpoint *c, mf_error *err)
{
    char *bytes = NULL;
    size_t size = 0;
    FILE *memory = open_memstream(&bytes, &size);
    if (!memory)
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory for the checkpoint");
    put_checkpoint(memory, c);
    if (fclose(memory) != 0) {
        free(bytes);
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory for the checkpoint");
    }
    const uint64_t hash = mf__hash_bytes(bytes, size);
    mf__atomic_file af;
    mf_status status = open_in_folder(&af, output_dir, MF__CHECKPOINT_FILE_NAME, err);
    if (status == MF_OK) {
        fwrite(bytes, 1, size, af.file);
        fwrite(&hash, sizeof hash, 1, af.file);
        status = mf__atomic_commit(&af, err);
    }
    free(bytes);
    return status;
}

/* Copies the next size bytes of the buffer at *cursor (bounds checked by the caller's size test). */
static void take(const char **cursor, void *out, size_t size)
{
    memcpy(out, *cursor, size);
    *cursor += size;
}

static void take_frame(const char **cursor, mf_motion_frame *f)
{
    take(cursor, &f->index, sizeof f->index);
    take(cursor, &f->time, sizeof f->time);
    take(cursor, &f->pose, sizeof f->pose);
    take(cursor, f->posed.joints, sizeof f->posed.joints);
    take(cursor, f->posed.ends, sizeof f->posed.ends);
    take(cursor, f->posed.has_end, sizeof f->posed.has_end);
    take(cursor, f->cost, sizeof f->cost);
    take(cursor, f->inside_share, sizeof f->inside_share);
    take(cursor, &f->evaluations, sizeof f->evaluations);
    take(cursor, &f->recovered, sizeof f->recovered);
    take(cursor, &f->fit.cost, sizeof(double));
    take(cursor, &f->fit.unexplained, sizeof(double));
    take(cursor, &f->fit.typical_cost, sizeof(double));
    take(cursor, &f->fit.typical_unexplained, sizeof(double));
    take(cursor, &f->fit.refit, sizeof(int));
    take(cursor, &f->fit.poor, sizeof(int));
}

/* Parses a checkpoint of size bytes; 0 when it is not a usable one. */
static int parse_checkpoint(const char *data, size_t size, uint64_t identity_hash, mf_motion *motion,
                            mf__checkpoint *out)
{
    uint64_t hash;
    if (size < sizeof hash)
        return 0;
    size -= sizeof hash;
    memcpy(&hash, data + size, sizeof hash);
    if (hash != mf__hash_bytes(data, size))
        return 0; /* damaged */
    size_t magic = sizeof CHECKPOINT_MAGIC - 1;
    if (size < HEADER_BYTES || memcmp(data, CHECKPOINT_MAGIC, magic) != 0)
        return 0;
    const char *cursor = data + magic;
    uint32_t mark;
    uint64_t frame_bytes;
    take(&cursor, &mark, sizeof mark);
    take(&cursor, &frame_bytes, sizeof frame_bytes);
    take(&cursor, &out->identity_hash, sizeof out->identity_hash);
    take(&cursor, &out->inputs_done, sizeof out->inputs_done);
    take(&cursor, &out->next_output, sizeof out->next_output);
    take(&cursor, &out->endpoint_sum_before, sizeof(double));
    take(&cursor, &out->endpoint_sum_after, sizeof(double));
    take(&cursor, &out->endpoint_pairs, sizeof out->endpoint_pairs);
    take(&cursor, &out->tracker.pose, sizeof(mf_pose));
    take(&cursor, &out->tracker.previous, sizeof(mf_pose));
    take(&cursor, &out->tracker.frames_done, sizeof out->tracker.frames_done);
    take(&cursor, out->tracker.fit_history, sizeof out->tracker.fit_history);
    take(&cursor, &out->tracker.fit_count, sizeof out->tracker.fit_count);
    take(&cursor, out->tracker.last_centre, sizeof out->tracker.last_centre);
    if (mark != BYTE_ORDER_MARK || frame_bytes != FRAME_BYTES || out->identity_hash != identity_hash ||
        out->inputs_done < 2 || out->inputs_done >= motion->frame_count ||
        size != HEADER_BYTES + out->inputs_done * FRAME_BYTES)
        return 0;
    for (uint64_t i = 0; i < out->inputs_done; i++) {
        take_frame(&cursor, &motion->frames[i]);
        motion->frames[i].milliseconds = NAN;
    }
    out->frames = motion->frames;
    return 1;
}

mf_status mf__checkpoint_read(const char *output_dir, uint64_t identity_hash, mf_motion *motion, mf__checkpoint *out,
                              int *out_found, mf_error *err)
{
    memset(out, 0, sizeof *out);
    *out_found = 0;
    char *path = join_path(output_dir, MF__CHECKPOINT_FILE_NAME);
    if (!path)
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory");
    struct stat info;
    char *data = NULL;
    size_t size = 0;
    mf_status status = MF_OK;
    if (stat(path, &info) == 0)
        status = mf__file_read_all(path, &data, &size, err);
    free(path);
    if (status == MF_OK && data)
        *out_found = parse_checkpoint(data, size, identity_hash, motion, out);
    free(data);
    return status;
}
