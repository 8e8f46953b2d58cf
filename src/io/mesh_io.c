/* Mesh file dispatch: the format is chosen by the extension and checked by
 * the content (PLY and OFF carry a magic word, OBJ does not); writes go to a
 * temporary file that is renamed into place. Also the bounded, locale-free
 * number scanning shared by the text readers (ply.c, obj.c, off.c). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "io/mesh_formats.h"

mf_mesh_format mf_mesh_format_from_path(const char *path)
{
    const char *dot = strrchr(path, '.');
    const char *slash = strrchr(path, '/');
    if (!dot || (slash && dot < slash))
        return MF_MESH_FORMAT_AUTO;
    if (strcasecmp(dot, ".ply") == 0)
        return MF_MESH_FORMAT_PLY;
    if (strcasecmp(dot, ".obj") == 0)
        return MF_MESH_FORMAT_OBJ;
    if (strcasecmp(dot, ".off") == 0)
        return MF_MESH_FORMAT_OFF;
    return MF_MESH_FORMAT_AUTO;
}

const char *mf_mesh_format_name(mf_mesh_format format)
{
    switch (format) {
    case MF_MESH_FORMAT_AUTO: return "auto";
    case MF_MESH_FORMAT_PLY: return "ply binary_little_endian";
    case MF_MESH_FORMAT_PLY_ASCII: return "ply ascii";
    case MF_MESH_FORMAT_PLY_BIG_ENDIAN: return "ply binary_big_endian";
    case MF_MESH_FORMAT_OBJ: return "obj";
    case MF_MESH_FORMAT_OFF: return "off";
    }
    return "unknown";
}

/* ---------------------------------------------------------------------
 * Number scanning
 * ------------------------------------------------------------------- */

/* Powers of ten that are exact in a double (10^22 < 2^53 * 2^22). */
static const double exact_powers_of_ten[23] = {
    1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
    1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
};

/* The pieces of a decimal number, as written. */
typedef struct decimal_scan {
    const char *start, *stop; /* the characters making up the number */
    int negative;
    uint64_t mantissa;        /* first 19 significant digits */
    int64_t exponent10;       /* value = mantissa * 10^exponent10 when !truncated */
    int truncated;            /* more than 19 significant digits */
    int special;              /* nan or inf spelled out */
} decimal_scan;

static int match_word(const char *p, const char *end, const char *word)
{
    size_t n = strlen(word);
    if ((size_t)(end - p) < n)
        return 0;
    return strncasecmp(p, word, n) == 0;
}

static const char *scan_decimal(const char *p, const char *end, decimal_scan *d)
{
    memset(d, 0, sizeof *d);
    d->start = p;
    if (p < end && (*p == '+' || *p == '-')) {
        d->negative = *p == '-';
        p++;
    }
    if (p < end && (*p == 'n' || *p == 'N' || *p == 'i' || *p == 'I')) {
        size_t n = match_word(p, end, "infinity") ? 8 : match_word(p, end, "inf") ? 3
                                                          : match_word(p, end, "nan") ? 3 : 0;
        if (!n)
            return NULL;
        d->special = 1;
        d->stop = p + n;
        return d->stop;
    }
    int digits = 0, significant = 0;
    int64_t dropped = 0; /* integer digits beyond the 19 kept */
    while (p < end && *p >= '0' && *p <= '9') {
        digits++;
        if (significant < 19) {
            if (d->mantissa || *p != '0') {
                d->mantissa = d->mantissa * 10 + (uint64_t)(*p - '0');
                significant++;
            }
        } else {
            dropped++;
            if (*p != '0')
                d->truncated = 1;
        }
        p++;
    }
    int64_t fraction_digits = 0;
    if (p < end && *p == '.') {
        p++;
        while (p < end && *p >= '0' && *p <= '9') {
            digits++;
            if (significant < 19) {
                if (d->mantissa || *p != '0') {
                    d->mantissa = d->mantissa * 10 + (uint64_t)(*p - '0');
                    significant++;
                }
                fraction_digits++;
            } else if (*p != '0') {
                d->truncated = 1;
            }
            p++;
        }
    }
    if (!digits)
        return NULL;
    int64_t exponent = 0;
    if (p < end && (*p == 'e' || *p == 'E')) {
        const char *q = p + 1;
        int exp_negative = 0;
        if (q < end && (*q == '+' || *q == '-')) {
            exp_negative = *q == '-';
            q++;
        }
        if (q < end && *q >= '0' && *q <= '9') {
            while (q < end && *q >= '0' && *q <= '9') {
                if (exponent < 100000)
                    exponent = exponent * 10 + (*q - '0');
                q++;
            }
            if (exp_negative)
                exponent = -exponent;
            p = q;
        }
    }
    d->exponent10 = exponent + dropped - fraction_digits;
    d->stop = p;
    return p;
}

/* Exact when the mantissa and the power of ten are exact doubles: then one
 * IEEE multiplication or division rounds correctly. */
static int decimal_fast_double(const decimal_scan *d, double *out)
{
    if (d->special || d->truncated || d->mantissa > (UINT64_C(1) << 53))
        return 0;
    double m = (double)d->mantissa;
    if (d->mantissa == 0)
        *out = 0.0;
    else if (d->exponent10 >= 0 && d->exponent10 <= 22)
        *out = m * exact_powers_of_ten[d->exponent10];
    else if (d->exponent10 < 0 && d->exponent10 >= -22)
        *out = m / exact_powers_of_ten[-d->exponent10];
    else
        return 0;
    if (d->negative)
        *out = -*out;
    return 1;
}

/* A bounded, NUL-terminated copy for the C library's converters. */
static int copy_token(const decimal_scan *d, char *buffer, size_t capacity)
{
    size_t n = (size_t)(d->stop - d->start);
    if (n >= capacity)
        return 0;
    memcpy(buffer, d->start, n);
    buffer[n] = '\0';
    return 1;
}

const char *mf__scan_double(const char *p, const char *end, double *out)
{
    decimal_scan d;
    if (!scan_decimal(p, end, &d))
        return NULL;
    if (decimal_fast_double(&d, out))
        return d.stop;
    char buffer[512];
    if (!copy_token(&d, buffer, sizeof buffer))
        return NULL;
    char *stop = NULL;
    *out = strtod(buffer, &stop);
    if (stop != buffer + (d.stop - d.start))
        return NULL;
    return d.stop;
}

const char *mf__scan_float(const char *p, const char *end, float *out)
{
    decimal_scan d;
    if (!scan_decimal(p, end, &d))
        return NULL;
    double exact;
    if (decimal_fast_double(&d, &exact)) {
        /* Rounding the correctly rounded double to float again is right
         * unless the double sits exactly halfway between two floats. */
        float f = (float)exact;
        if (!isfinite(f) || (double)f == exact) {
            *out = f;
            return d.stop;
        }
        float neighbour = nextafterf(f, exact > (double)f ? INFINITY : -INFINITY);
        if (((double)f + (double)neighbour) * 0.5 != exact) {
            *out = f;
            return d.stop;
        }
    }
    char buffer[512];
    if (!copy_token(&d, buffer, sizeof buffer))
        return NULL;
    char *stop = NULL;
    *out = strtof(buffer, &stop);
    if (stop != buffer + (d.stop - d.start))
        return NULL;
    return d.stop;
}

const char *mf__scan_int64(const char *p, const char *end, int64_t *out)
{
    int negative = 0;
    if (p < end && (*p == '+' || *p == '-')) {
        negative = *p == '-';
        p++;
    }
    if (p >= end || *p < '0' || *p > '9')
        return NULL;
    uint64_t value = 0;
    const uint64_t limit = negative ? (uint64_t)INT64_MAX + 1 : (uint64_t)INT64_MAX;
    while (p < end && *p >= '0' && *p <= '9') {
        uint64_t digit = (uint64_t)(*p - '0');
        if (value > (limit - digit) / 10)
            return NULL;
        value = value * 10 + digit;
        p++;
    }
    *out = negative ? (value == (uint64_t)INT64_MAX + 1 ? INT64_MIN : -(int64_t)value) : (int64_t)value;
    return p;
}

uint8_t mf__color_from_unit(double value)
{
    if (!(value > 0))
        return 0;
    if (value >= 1)
        return 255;
    return (uint8_t)lrint(value * 255.0);
}

size_t mf__skip_comment_lines(const uint8_t *data, size_t size)
{
    size_t i = 0;
    while (i < size) {
        size_t line = i;
        while (i < size && (data[i] == ' ' || data[i] == '\t' || data[i] == '\r'))
            i++;
        if (i < size && data[i] != '\n' && data[i] != '#')
            return line;
        while (i < size && data[i] != '\n')
            i++;
        if (i < size)
            i++;
    }
    return size;
}

/* ---------------------------------------------------------------------
 * Dispatch
 * ------------------------------------------------------------------- */

static int starts_with_word(const uint8_t *data, size_t size, const char *word)
{
    size_t n = strlen(word);
    return size >= n && memcmp(data, word, n) == 0 && (size == n || mf__is_space(data[n]));
}

/* The format the content announces, or AUTO when it carries no magic word. */
static mf_mesh_format sniff_format(const uint8_t *data, size_t size)
{
    if (size >= 3 && memcmp(data, "ply", 3) == 0 && (size == 3 || data[3] == '\n' || data[3] == '\r'))
        return MF_MESH_FORMAT_PLY;
    size_t first = mf__skip_comment_lines(data, size);
    const uint8_t *p = data + first;
    size_t left = size - first;
    while (left && (*p == ' ' || *p == '\t')) {
        p++;
        left--;
    }
    if (starts_with_word(p, left, "OFF") || starts_with_word(p, left, "COFF"))
        return MF_MESH_FORMAT_OFF;
    return MF_MESH_FORMAT_AUTO;
}

/* Whether the first statement is one that only OBJ files start with. */
static int looks_like_obj(const uint8_t *data, size_t size)
{
    static const char *const statements[] = {"v", "vt", "vn", "vp", "f", "o", "g", "s", "mtllib", "usemtl"};
    size_t first = mf__skip_comment_lines(data, size);
    const uint8_t *p = data + first;
    size_t left = size - first;
    while (left && (*p == ' ' || *p == '\t')) {
        p++;
        left--;
    }
    for (size_t i = 0; i < sizeof statements / sizeof statements[0]; i++) {
        if (starts_with_word(p, left, statements[i]))
            return 1;
    }
    return 0;
}

static int is_ply_format(mf_mesh_format format)
{
    return format == MF_MESH_FORMAT_PLY || format == MF_MESH_FORMAT_PLY_ASCII ||
           format == MF_MESH_FORMAT_PLY_BIG_ENDIAN;
}

/* Reads with a format already decided (never AUTO). */
static mf_status read_as(const uint8_t *data, size_t size, mf_mesh_format format, const char *name,
                         mf_mesh **out_mesh, mf_mesh_format *out_format, mf_error *err)
{
    mf_mesh_format found = format;
    mf_status status;
    if (is_ply_format(format))
        status = mf__ply_read(data, size, name, out_mesh, &found, err);
    else if (format == MF_MESH_FORMAT_OBJ)
        status = mf__obj_read(data, size, name, out_mesh, err);
    else if (format == MF_MESH_FORMAT_OFF)
        status = mf__off_read(data, size, name, out_mesh, err);
    else
        return mf__error_set(err, MF_ERROR_INVALID, "%s: unknown mesh format", name);
    if (status == MF_OK && out_format)
        *out_format = found;
    return status;
}

/* The format to read: the content's magic word wins over the hint (an
 * extension or the caller's choice); OBJ has none, so the hint decides. */
static mf_status choose_format(const uint8_t *data, size_t size, mf_mesh_format hint, const char *name,
                               mf_mesh_format *out, mf_error *err)
{
    mf_mesh_format sniffed = sniff_format(data, size);
    if (sniffed != MF_MESH_FORMAT_AUTO)
        *out = sniffed; /* any PLY encoding: the reader reports which one it found */
    else if (hint != MF_MESH_FORMAT_AUTO)
        *out = hint;
    else if (looks_like_obj(data, size))
        *out = MF_MESH_FORMAT_OBJ;
    else
        return mf__error_set(err, MF_ERROR_PARSE,
                             "%s: unknown mesh format (not PLY, OBJ or OFF content; use .ply, .obj or .off)",
                             name);
    return MF_OK;
}

mf_status mf_mesh_read_memory(const void *data, size_t size, mf_mesh_format format, const char *name,
                              mf_mesh **out_mesh, mf_mesh_format *out_format, mf_error *err)
{
    *out_mesh = NULL;
    if (!name)
        name = "(memory)";
    if (size == 0)
        return mf__error_set(err, MF_ERROR_PARSE, "%s: empty file", name);
    mf_mesh_format chosen = format;
    if (format == MF_MESH_FORMAT_AUTO) {
        mf_status status = choose_format(data, size, MF_MESH_FORMAT_AUTO, name, &chosen, err);
        if (status != MF_OK)
            return status;
    }
    return read_as(data, size, chosen, name, out_mesh, out_format, err);
}

mf_status mf_mesh_read(const char *path, mf_mesh **out_mesh, mf_mesh_format *out_format, mf_error *err)
{
    *out_mesh = NULL;
    char *data = NULL;
    size_t size = 0;
    mf_status status = mf__file_read_all(path, &data, &size, err);
    if (status != MF_OK)
        return status;
    mf_mesh_format chosen = MF_MESH_FORMAT_AUTO;
    if (size == 0)
        status = mf__error_set(err, MF_ERROR_PARSE, "%s: empty file", path);
    else
        status = choose_format((const uint8_t *)data, size, mf_mesh_format_from_path(path), path, &chosen, err);
    if (status == MF_OK)
        status = read_as((const uint8_t *)data, size, chosen, path, out_mesh, out_format, err);
    free(data);
    return status;
}

/* Writers index the arrays blindly, so a broken mesh is refused up front. */
static mf_status check_mesh(const mf_mesh *mesh, const char *path, mf_error *err)
{
    if (mesh->vertex_count && !mesh->positions)
        return mf__error_set(err, MF_ERROR_INVALID, "%s: mesh has vertices but no positions", path);
    if (mesh->triangle_count && !mesh->triangles)
        return mf__error_set(err, MF_ERROR_INVALID, "%s: mesh has triangles but no index array", path);
    const size_t n = (size_t)mesh->triangle_count * 3;
    for (size_t i = 0; i < n; i++) {
        if (mesh->triangles[i] >= mesh->vertex_count)
            return mf__error_set(err, MF_ERROR_INVALID,
                                 "%s: triangle %zu has index %u but the mesh has %u vertices", path, i / 3,
                                 mesh->triangles[i], mesh->vertex_count);
    }
    return MF_OK;
}

void mf_mesh_write_options_default(mf_mesh_write_options *out_options)
{
    memset(out_options, 0, sizeof *out_options);
    out_options->format = MF_MESH_FORMAT_AUTO;
}

mf_status mf_mesh_write(const char *path, const mf_mesh *mesh, const mf_mesh_write_options *options,
                        mf_error *err)
{
    mf_mesh_format format = options ? options->format : MF_MESH_FORMAT_AUTO;
    if (format == MF_MESH_FORMAT_AUTO)
        format = mf_mesh_format_from_path(path);
    if (format == MF_MESH_FORMAT_AUTO)
        return mf__error_set(err, MF_ERROR_INVALID,
                             "%s: cannot tell the mesh format from the extension (use .ply, .obj or .off)", path);
    mf_status status = check_mesh(mesh, path, err);
    if (status != MF_OK)
        return status;
    mf__atomic_file af;
    status = mf__atomic_open(&af, path, err);
    if (status != MF_OK)
        return status;
    if (is_ply_format(format))
        status = mf__ply_write(af.file, mesh, format, path, err);
    else if (format == MF_MESH_FORMAT_OBJ)
        status = mf__obj_write(af.file, mesh, path, err);
    else
        status = mf__off_write(af.file, mesh, path, err);
    if (status != MF_OK) {
        mf__atomic_abort(&af);
        return status;
    }
    return mf__atomic_commit(&af, err);
}
