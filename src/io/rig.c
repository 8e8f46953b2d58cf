/* Rig, labels and motion files of the 10-segment model (body.c): the
 * formats midframe-rig/1, midframe-joints/1 and midframe-motion/1 shared with
 * ../shared/data/cesiumman-walk/README.md, and the labels file of the
 * user's manual first-frame segmentation (Xu, Yamasaki and Aizawa, section 3).
 * JSON is parsed with jansson, which gives line and column of syntax errors;
 * files are written by hand with 6 decimals, one frame per line, like the
 * shared files, through a temporary name that is renamed into place. */
#include <assert.h>
#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "base/internal.h"
#include "base/mathx.h"
#include "io/scan.h"

#define RIG_FORMAT "midframe-rig/1"
#define JOINTS_FORMAT "midframe-joints/1"
#define MOTION_FORMAT "midframe-motion/1"

/* The largest files read, checked before reading or parsing: jansson holds
 * about 20 times a JSON text's size. A rig is about 1 kB; a motion or joints
 * file about 1.8 kB a frame, so 512 MiB is some 290,000 frames (2.7 hours
 * at 30 fps) and at most about 11 GB while parsed. */
#define RIG_MAX_BYTES ((size_t)1 << 20)
#define MOTION_MAX_BYTES ((size_t)512 << 20)

/* ---------------------------------------------------------------- reading */

/* Where a value sits, for messages: "joints.json: frame 3: rotations". */
typedef struct json_place {
    const char *path;
    char where[96]; /* "" or "frame 3: " */
} json_place;

/* Parses a whole JSON text of at most max_bytes (what: the kind of file);
 * jansson reports the line and column of a syntax error. A leading UTF-8
 * byte order mark is skipped: jansson refuses one. */
static mf_status load_json(const void *data, size_t size, size_t max_bytes, const char *what, const char *name,
                           json_t **out_root, mf_error *err)
{
    *out_root = NULL;
    if (size > max_bytes)
        return mf__error_set(err, MF_ERROR_LIMIT, "%s: %.1f MiB, above the limit of %.1f MiB for a %s", name,
                             (double)size / 1048576.0, (double)max_bytes / 1048576.0, what);
    size_t bom = mf__utf8_bom_length(data, size);
    json_error_t jerr;
    *out_root = json_loadb((const char *)data + bom, size - bom, JSON_REJECT_DUPLICATES, &jerr);
    if (*out_root)
        return MF_OK;
    return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d, column %d: %s", name, jerr.line, jerr.column,
                         jerr.text);
}

static mf_status check_object(const json_place *place, const json_t *value, const char *what,
                              mf_error *err)
{
    if (!value)
        return mf__error_set(err, MF_ERROR_PARSE, "%s: %smissing \"%s\"", place->path, place->where, what);
    if (!json_is_object(value))
        return mf__error_set(err, MF_ERROR_PARSE, "%s: %s\"%s\" is not an object", place->path,
                             place->where, what);
    return MF_OK;
}

/* Reads a finite number; kind names the value in messages ("joint", "end", ...). */
static mf_status read_number(const json_place *place, const json_t *value, const char *kind,
                             const char *name, double *out, mf_error *err)
{
    if (!value)
        return mf__error_set(err, MF_ERROR_PARSE, "%s: %smissing %s \"%s\"", place->path, place->where,
                             kind, name);
    if (!json_is_number(value) || !isfinite(json_number_value(value)))
        return mf__error_set(err, MF_ERROR_PARSE, "%s: %s%s \"%s\" is not a finite number", place->path,
                             place->where, kind, name);
    *out = json_number_value(value);
    return MF_OK;
}

/* Reads an array of exactly count finite numbers. */
static mf_status read_vector(const json_place *place, const json_t *value, const char *kind,
                             const char *name, size_t count, double *out, mf_error *err)
{
    if (!value)
        return mf__error_set(err, MF_ERROR_PARSE, "%s: %smissing %s \"%s\"", place->path, place->where,
                             kind, name);
    if (!json_is_array(value) || json_array_size(value) != count)
        return mf__error_set(err, MF_ERROR_PARSE, "%s: %s%s \"%s\" is not an array of %zu numbers",
                             place->path, place->where, kind, name, count);
    for (size_t i = 0; i < count; i++) {
        const json_t *item = json_array_get(value, i);
        if (!json_is_number(item) || !isfinite(json_number_value(item)))
            return mf__error_set(err, MF_ERROR_PARSE, "%s: %s%s \"%s\" is not an array of %zu numbers",
                                 place->path, place->where, kind, name, count);
        out[i] = json_number_value(item);
    }
    return MF_OK;
}

static mf_status check_format(const json_place *place, const json_t *root, const char *const *accepted,
                              int accepted_count, int *out_which, mf_error *err)
{
    if (!json_is_object(root))
        return mf__error_set(err, MF_ERROR_PARSE, "%s: the top level is not an object", place->path);
    const char *format = json_string_value(json_object_get(root, "format"));
    if (!format)
        return mf__error_set(err, MF_ERROR_PARSE, "%s: missing string \"format\" (expected \"%s\")",
                             place->path, accepted[0]);
    for (int i = 0; i < accepted_count; i++) {
        if (strcmp(format, accepted[i]) == 0) {
            *out_which = i;
            return MF_OK;
        }
    }
    return mf__error_set(err, MF_ERROR_PARSE, "%s: unsupported format \"%s\" (expected \"%s\")",
                         place->path, format, accepted[0]);
}

/* Reads the "joints" (all required) and "ends" (optional) of a rig or a frame. */
static mf_status read_rig_object(const json_place *place, const json_t *parent, mf_rig *out_rig,
                                 mf_error *err)
{
    memset(out_rig, 0, sizeof *out_rig);
    const json_t *joints = json_object_get(parent, "joints");
    mf_status status = check_object(place, joints, "joints", err);
    if (status != MF_OK)
        return status;
    for (int j = 0; j < MF_JOINT_COUNT; j++) {
        const char *name = mf_joint_name(j);
        status = read_vector(place, json_object_get(joints, name), "joint", name, 3, out_rig->joints[j], err);
        if (status != MF_OK)
            return status;
    }
    const json_t *ends = json_object_get(parent, "ends");
    if (!ends || json_is_null(ends))
        return MF_OK;
    status = check_object(place, ends, "ends", err);
    if (status != MF_OK)
        return status;
    for (int e = 0; e < MF_END_COUNT; e++) {
        const char *name = mf_end_name(e);
        const json_t *value = json_object_get(ends, name);
        if (!value)
            continue;
        status = read_vector(place, value, "end", name, 3, out_rig->ends[e], err);
        if (status != MF_OK)
            return status;
        out_rig->has_end[e] = 1;
    }
    return MF_OK;
}

mf_status mf_rig_read_memory(const void *data, size_t size, const char *name, mf_rig *out_rig, mf_error *err)
{
    assert((data || size == 0) && out_rig);
    if (!name)
        name = "(memory)";
    json_t *root = NULL;
    mf_status status = load_json(data, size, RIG_MAX_BYTES, "rig file", name, &root, err);
    if (status != MF_OK)
        return status;
    json_place place = {name, ""};
    static const char *const formats[] = {RIG_FORMAT};
    int which = 0;
    status = check_format(&place, root, formats, 1, &which, err);
    if (status == MF_OK)
        status = read_rig_object(&place, root, out_rig, err);
    json_decref(root);
    return status;
}

mf_status mf_rig_read(const char *path, mf_rig *out_rig, mf_error *err)
{
    assert(path && out_rig);
    char *text = NULL;
    size_t size = 0;
    mf_status status = mf__file_read_capped(path, RIG_MAX_BYTES, "rig file", &text, &size, err);
    if (status == MF_OK)
        status = mf_rig_read_memory(text, size, path, out_rig, err);
    free(text);
    return status;
}

/* Reads the per-segment diagnostics object (cost or inside_share); absent
 * entries and null stay NaN. */
static mf_status read_segment_values(const json_place *place, const json_t *frame, const char *key,
                                     double out[MF_SEGMENT_COUNT], mf_error *err)
{
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        out[s] = NAN;
    const json_t *object = json_object_get(frame, key);
    if (!object || json_is_null(object))
        return MF_OK;
    mf_status status = check_object(place, object, key, err);
    if (status != MF_OK)
        return status;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        const json_t *value = json_object_get(object, mf_segment_name(s));
        if (!value || json_is_null(value))
            continue;
        status = read_number(place, value, key, mf_segment_name(s), &out[s], err);
        if (status != MF_OK)
            return status;
    }
    return MF_OK;
}

/* A number, or null / absent as NaN. */
static mf_status read_optional_number(const json_place *place, const json_t *object, const char *key, double *out,
                                      mf_error *err)
{
    const json_t *value = json_object_get(object, key);
    *out = NAN;
    if (!value || json_is_null(value))
        return MF_OK;
    return read_number(place, value, "fit", key, out, err);
}

static mf_status read_flag(const json_place *place, const json_t *object, const char *key, int *out, mf_error *err)
{
    const json_t *value = json_object_get(object, key);
    *out = 0;
    if (!value)
        return MF_OK;
    if (!json_is_boolean(value))
        return mf__error_set(err, MF_ERROR_PARSE, "%s: %sfit \"%s\" is not true or false", place->path, place->where,
                             key);
    *out = json_is_true(value);
    return MF_OK;
}

/* The frame's fit (mf_frame_fit); files written before it have none (NaN, 0). */
static mf_status read_fit(const json_place *place, const json_t *fit, mf_frame_fit *out, mf_error *err)
{
    memset(out, 0, sizeof *out);
    out->cost = out->unexplained = out->typical_cost = out->typical_unexplained = NAN;
    if (!fit || json_is_null(fit))
        return MF_OK;
    mf_status status = check_object(place, fit, "fit", err);
    if (status == MF_OK)
        status = read_optional_number(place, fit, "cost", &out->cost, err);
    if (status == MF_OK)
        status = read_optional_number(place, fit, "unexplained", &out->unexplained, err);
    if (status == MF_OK)
        status = read_optional_number(place, fit, "typical_cost", &out->typical_cost, err);
    if (status == MF_OK)
        status = read_optional_number(place, fit, "typical_unexplained", &out->typical_unexplained, err);
    if (status == MF_OK)
        status = read_flag(place, fit, "refit", &out->refit, err);
    if (status == MF_OK)
        status = read_flag(place, fit, "poor", &out->poor, err);
    return status;
}

static mf_status read_motion_frame(const json_place *place, const json_t *frame, size_t position,
                                   double fps, mf_motion_frame *out, mf_error *err)
{
    if (!json_is_object(frame))
        return mf__error_set(err, MF_ERROR_PARSE, "%s: %snot an object", place->path, place->where);
    mf_status status = read_rig_object(place, frame, &out->posed, err);
    if (status != MF_OK)
        return status;
    const json_t *rotations = json_object_get(frame, "rotations");
    status = check_object(place, rotations, "rotations", err);
    if (status != MF_OK)
        return status;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        const char *name = mf_segment_name(s);
        double *q = out->pose.rotations[s];
        status = read_vector(place, json_object_get(rotations, name), "rotation", name, 4, q, err);
        if (status != MF_OK)
            return status;
        double norm = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        if (fabs(norm - 1) > 1e-3)
            return mf__error_set(err, MF_ERROR_INVALID, "%s: %srotation \"%s\" is not a unit quaternion "
                                 "(length %.6f)", place->path, place->where, name, norm);
    }
    const json_t *index = json_object_get(frame, "index");
    if (index && (!json_is_integer(index) || json_integer_value(index) < 0 ||
                  json_integer_value(index) > INT32_MAX))
        return mf__error_set(err, MF_ERROR_PARSE, "%s: %s\"index\" is not an integer in 0..2147483647",
                             place->path, place->where);
    out->index = index ? (int32_t)json_integer_value(index) : (int32_t)position;
    const json_t *time = json_object_get(frame, "t");
    if (time) {
        status = read_number(place, time, "value", "t", &out->time, err);
        if (status != MF_OK)
            return status;
    } else {
        out->time = fps > 0 ? out->index / fps : 0;
        if (!isfinite(out->time)) /* a huge index over a tiny fps */
            return mf__error_set(err, MF_ERROR_INVALID, "%s: %sindex %" PRId32 " / fps %g is not a finite time",
                                 place->path, place->where, out->index, fps);
    }
    /* Without an explicit translation it is torso_center's offset from frame 0, set by the caller. */
    const json_t *translation = json_object_get(frame, "translation");
    if (translation) {
        status = read_vector(place, translation, "value", "translation", 3, out->pose.translation, err);
        if (status != MF_OK)
            return status;
    }
    status = read_segment_values(place, frame, "cost", out->cost, err);
    if (status == MF_OK)
        status = read_segment_values(place, frame, "inside_share", out->inside_share, err);
    if (status != MF_OK)
        return status;
    status = read_fit(place, json_object_get(frame, "fit"), &out->fit, err);
    if (status != MF_OK)
        return status;
    const json_t *evaluations = json_object_get(frame, "evaluations");
    if (evaluations && (!json_is_integer(evaluations) || json_integer_value(evaluations) < 0))
        return mf__error_set(err, MF_ERROR_PARSE, "%s: %s\"evaluations\" is not a non-negative integer",
                             place->path, place->where);
    out->evaluations = evaluations ? (uint64_t)json_integer_value(evaluations) : 0;
    out->milliseconds = NAN;
    const json_t *ms = json_object_get(frame, "ms");
    if (ms && !json_is_null(ms))
        return read_number(place, ms, "value", "ms", &out->milliseconds, err);
    return MF_OK;
}

mf_status mf_motion_read_memory(const void *data, size_t size, const char *name, mf_motion **out_motion,
                                mf_error *err)
{
    assert((data || size == 0) && out_motion);
    *out_motion = NULL;
    if (!name)
        name = "(memory)";
    json_t *root = NULL;
    mf_motion *motion = NULL;
    mf_status status = load_json(data, size, MOTION_MAX_BYTES, "motion or joints file", name, &root, err);
    if (status != MF_OK)
        return status;
    json_place place = {name, ""};
    static const char *const formats[] = {JOINTS_FORMAT, MOTION_FORMAT};
    int which = 0;
    status = check_format(&place, root, formats, 2, &which, err);
    if (status != MF_OK)
        goto cleanup;
    double fps = 0;
    status = read_number(&place, json_object_get(root, "fps"), "value", "fps", &fps, err);
    if (status != MF_OK)
        goto cleanup;
    if (!(fps > 0)) {
        status = mf__error_set(err, MF_ERROR_INVALID, "%s: \"fps\" must be positive (got %g)", name, fps);
        goto cleanup;
    }
    const json_t *frames = json_object_get(root, "frames");
    if (!json_is_array(frames) || json_array_size(frames) == 0) {
        status = mf__error_set(err, MF_ERROR_PARSE, "%s: \"frames\" is %s", name,
                               frames ? "not a non-empty array" : "missing");
        goto cleanup;
    }
    status = mf_motion_create(json_array_size(frames), &motion, err);
    if (status != MF_OK)
        goto cleanup;
    motion->kind = which == 0 ? MF_MOTION_JOINTS : MF_MOTION_TRACKED;
    motion->fps = fps;
    for (size_t i = 0; i < motion->frame_count; i++) {
        const json_t *frame = json_array_get(frames, i);
        mf_motion_frame *record = &motion->frames[i];
        snprintf(place.where, sizeof place.where, "frame %zu: ", i);
        status = read_motion_frame(&place, frame, i, fps, record, err);
        if (status != MF_OK)
            goto cleanup;
        if (!json_object_get(frame, "translation")) {
            double *t = record->pose.translation;
            mf_v3_sub(t, record->posed.joints[MF_JOINT_TORSO_CENTER],
                      motion->frames[0].posed.joints[MF_JOINT_TORSO_CENTER]);
            if (!(isfinite(t[0]) && isfinite(t[1]) && isfinite(t[2]))) { /* two finite values 1e308 apart */
                status = mf__error_set(err, MF_ERROR_INVALID, "%s: frame %zu: torso_center is too far from frame "
                                       "0's for a finite translation", name, i);
                goto cleanup;
            }
        }
    }
    *out_motion = motion;
    motion = NULL;
cleanup:
    mf_motion_free(motion);
    json_decref(root);
    return status;
}

mf_status mf_motion_read(const char *path, mf_motion **out_motion, mf_error *err)
{
    assert(path && out_motion);
    *out_motion = NULL;
    char *text = NULL;
    size_t size = 0;
    mf_status status = mf__file_read_capped(path, MOTION_MAX_BYTES, "motion or joints file", &text, &size, err);
    if (status == MF_OK)
        status = mf_motion_read_memory(text, size, path, out_motion, err);
    free(text);
    return status;
}

mf_status mf_labels_read_memory(const void *data, size_t size, const char *name, uint8_t **out_labels,
                                size_t *out_count, mf_error *err)
{
    assert((data || size == 0) && out_labels && out_count);
    *out_labels = NULL;
    *out_count = 0;
    if (!name)
        name = "(memory)";
    const char *text = size ? data : ""; /* no arithmetic on a NULL pointer */
    mf_status status = MF_OK;
    /* At most one label per newline plus a last unterminated line. */
    size_t capacity = 1;
    for (size_t i = 0; i < size; i++)
        capacity += text[i] == '\n';
    uint8_t *labels = malloc(capacity);
    if (!labels) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "%s: out of memory for %zu labels", name, capacity);
        goto cleanup;
    }
    size_t count = 0, line = 1;
    const char *cursor = text + mf__utf8_bom_length(text, size), *end = text + size;
    while (cursor < end) {
        const char *line_end = memchr(cursor, '\n', (size_t)(end - cursor));
        if (!line_end)
            line_end = end;
        const char *a = cursor, *b = line_end;
        while (a < b && (*a == ' ' || *a == '\t'))
            a++;
        while (b > a && (b[-1] == ' ' || b[-1] == '\t' || b[-1] == '\r'))
            b--;
        int is_last_line = line_end == end || line_end + 1 == end;
        if (a == b && is_last_line)
            break;
        if (b - a != 1 || *a < '0' || *a > '9') {
            char shown[4 * 40 + 8];
            mf__escape_bytes(a, (size_t)((b - a) > 40 ? 40 : (b - a)), shown, sizeof shown);
            status = mf__error_set(err, MF_ERROR_PARSE,
                                   "%s: line %zu (byte %zu): expected one segment index 0..9, got \"%s\"%s", name,
                                   line, (size_t)(cursor - text), shown, a == b ? " (an empty line)" : "");
            goto cleanup;
        }
        labels[count++] = (uint8_t)(*a - '0');
        cursor = line_end + 1;
        line++;
    }
    if (count == 0) {
        status = mf__error_set(err, MF_ERROR_PARSE, "%s: no labels", name);
        goto cleanup;
    }
    *out_labels = labels;
    *out_count = count;
    labels = NULL;
cleanup:
    free(labels);
    return status;
}

mf_status mf_labels_read(const char *path, uint8_t **out_labels, size_t *out_count, mf_error *err)
{
    assert(path && out_labels && out_count);
    *out_labels = NULL;
    *out_count = 0;
    char *text = NULL;
    size_t size = 0;
    mf_status status = mf__file_read_all(path, &text, &size, err);
    if (status == MF_OK)
        status = mf_labels_read_memory(text, size, path, out_labels, out_count, err);
    free(text);
    return status;
}

/* ---------------------------------------------------------------- writing */

/* A rig or motion number as the files hold it: 6 decimals like the shared
 * files, never "-0.000000". */
static void format_number(double value, char text[48])
{
    if (fabs(value) < 5e-7)
        value = 0;
    snprintf(text, 48, "%.6f", value);
}

static void put_number(FILE *file, double value)
{
    char text[48];
    format_number(value, text);
    fputs(text, file);
}

/* The value a file gives back for value: its text, read again. */
static double as_written(double value)
{
    char text[48];
    format_number(value, text);
    return strtod(text, NULL);
}

void mf_rig_round(mf_rig *rig)
{
    assert(rig);
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        for (int k = 0; k < 3; k++)
            rig->joints[j][k] = as_written(rig->joints[j][k]);
    for (int e = 0; e < MF_END_COUNT; e++)
        for (int k = 0; k < 3; k++)
            rig->ends[e][k] = rig->has_end[e] ? as_written(rig->ends[e][k]) : 0.0;
}

static void put_vector(FILE *file, const double *values, int count)
{
    fputc('[', file);
    for (int i = 0; i < count; i++) {
        if (i)
            fputc(',', file);
        put_number(file, values[i]);
    }
    fputc(']', file);
}

/* A number that reads back exactly, as short as possible ("24", "29.97"). */
static void put_exact(FILE *file, double value)
{
    char text[40];
    snprintf(text, sizeof text, "%.15g", value);
    if (strtod(text, NULL) != value)
        snprintf(text, sizeof text, "%.17g", value);
    fputs(text, file);
}

static void put_rig_body(FILE *file, const mf_rig *rig)
{
    fputs("\"joints\":{", file);
    for (int j = 0; j < MF_JOINT_COUNT; j++) {
        fprintf(file, "%s\"%s\":", j ? "," : "", mf_joint_name(j));
        put_vector(file, rig->joints[j], 3);
    }
    fputs("},\"ends\":{", file);
    int first = 1;
    for (int e = 0; e < MF_END_COUNT; e++) {
        if (!rig->has_end[e])
            continue;
        fprintf(file, "%s\"%s\":", first ? "" : ",", mf_end_name(e));
        put_vector(file, rig->ends[e], 3);
        first = 0;
    }
    fputc('}', file);
}

mf_status mf_rig_write(const char *path, const mf_rig *rig, mf_error *err)
{
    assert(path && rig);
    mf__atomic_file af;
    mf_status status = mf__atomic_open(&af, path, err);
    if (status != MF_OK)
        return status;
    fputs("{\"format\":\"" RIG_FORMAT "\",", af.file);
    put_rig_body(af.file, rig);
    fputs("}\n", af.file);
    return mf__atomic_commit(&af, err);
}

mf_status mf_labels_write(const char *path, const uint8_t *labels, size_t count, mf_error *err)
{
    assert(path && (labels || count == 0));
    for (size_t i = 0; i < count; i++)
        assert(labels[i] < MF_SEGMENT_COUNT);
    mf__atomic_file af;
    mf_status status = mf__atomic_open(&af, path, err);
    if (status != MF_OK)
        return status;
    for (size_t i = 0; i < count; i++) {
        fputc('0' + labels[i], af.file);
        fputc('\n', af.file);
    }
    return mf__atomic_commit(&af, err);
}

static void put_segment_values(FILE *file, const char *key, const double values[MF_SEGMENT_COUNT])
{
    fprintf(file, ",\"%s\":{", key);
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        fprintf(file, "%s\"%s\":", s ? "," : "", mf_segment_name(s));
        if (isfinite(values[s]))
            put_number(file, values[s]);
        else
            fputs("null", file);
    }
    fputc('}', file);
}

static void put_number_or_null(FILE *file, const char *key, double value)
{
    fprintf(file, "\"%s\":", key);
    if (isfinite(value))
        put_number(file, value);
    else
        fputs("null", file);
}

/* The frame's fit (mf_frame_fit), as "fit":{...}; absent when never measured. */
static void put_fit(FILE *file, const mf_frame_fit *fit)
{
    if (!isfinite(fit->cost))
        return;
    fputs(",\"fit\":{", file);
    put_number_or_null(file, "cost", fit->cost);
    fputc(',', file);
    put_number_or_null(file, "unexplained", fit->unexplained);
    fputc(',', file);
    put_number_or_null(file, "typical_cost", fit->typical_cost);
    fputc(',', file);
    put_number_or_null(file, "typical_unexplained", fit->typical_unexplained);
    fprintf(file, ",\"refit\":%s,\"poor\":%s}", fit->refit ? "true" : "false", fit->poor ? "true" : "false");
}

static void put_motion_frame(FILE *file, mf_motion_kind kind, const mf_motion_frame *frame)
{
    fputc('{', file);
    if (kind == MF_MOTION_TRACKED)
        fprintf(file, "\"index\":%" PRId32 ",", frame->index);
    fputs("\"t\":", file);
    put_number(file, frame->time);
    fputc(',', file);
    put_rig_body(file, &frame->posed);
    fputs(",\"rotations\":{", file);
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        double q[4];
        memcpy(q, frame->pose.rotations[s], sizeof q);
        mf_quat_canonicalize(q);
        fprintf(file, "%s\"%s\":", s ? "," : "", mf_segment_name(s));
        put_vector(file, q, 4);
    }
    fputc('}', file);
    if (kind == MF_MOTION_TRACKED) {
        fputs(",\"translation\":", file);
        put_vector(file, frame->pose.translation, 3);
        put_segment_values(file, "cost", frame->cost);
        put_segment_values(file, "inside_share", frame->inside_share);
        put_fit(file, &frame->fit);
        fprintf(file, ",\"evaluations\":%" PRIu64 ",\"ms\":", frame->evaluations);
        if (isfinite(frame->milliseconds))
            fprintf(file, "%.3f", frame->milliseconds);
        else
            fputs("null", file);
    }
    fputc('}', file);
}

mf_status mf_motion_write(const char *path, const mf_motion *motion, mf_error *err)
{
    assert(path && motion && (motion->frames || motion->frame_count == 0));
    mf__atomic_file af;
    mf_status status = mf__atomic_open(&af, path, err);
    if (status != MF_OK)
        return status;
    FILE *file = af.file;
    fprintf(file, "{\"format\":\"%s\",\"fps\":",
            motion->kind == MF_MOTION_TRACKED ? MOTION_FORMAT : JOINTS_FORMAT);
    put_exact(file, motion->fps);
    fputs(",\"frames\":[\n", file);
    for (size_t i = 0; i < motion->frame_count; i++) {
        put_motion_frame(file, motion->kind, &motion->frames[i]);
        fputs(i + 1 < motion->frame_count ? ",\n" : "\n", file);
    }
    fputs("]}\n", file);
    return mf__atomic_commit(&af, err);
}

/* ---------------------------------------------------------------- objects */

mf_status mf_motion_create(size_t frame_count, mf_motion **out_motion, mf_error *err)
{
    assert(out_motion);
    *out_motion = NULL;
    mf_motion *motion = calloc(1, sizeof *motion);
    mf_motion_frame *frames = frame_count ? calloc(frame_count, sizeof *frames) : NULL;
    if (!motion || (frame_count && !frames)) {
        free(motion);
        free(frames);
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory for a motion of %zu frames", frame_count);
    }
    for (size_t i = 0; i < frame_count; i++) {
        mf_motion_frame *frame = &frames[i];
        frame->index = (int32_t)i;
        mf_pose_set_identity(&frame->pose);
        for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
            frame->cost[s] = NAN;
            frame->inside_share[s] = NAN;
        }
        frame->milliseconds = NAN;
        frame->fit.cost = frame->fit.unexplained = NAN;
        frame->fit.typical_cost = frame->fit.typical_unexplained = NAN;
    }
    motion->kind = MF_MOTION_JOINTS;
    motion->frame_count = frame_count;
    motion->frames = frames;
    *out_motion = motion;
    return MF_OK;
}

void mf_motion_free(mf_motion *motion)
{
    if (!motion)
        return;
    free(motion->frames);
    free(motion);
}
