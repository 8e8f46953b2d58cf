/* OFF / COFF (Object File Format, Geomview) reader and writer.
 *
 * Layout: the keyword OFF or COFF, the counts "V F E" (on the keyword's line
 * or the next), then one vertex per line ("x y z", COFF adding "r g b" or
 * "r g b a") and one face per line ("n i0 .. i(n-1)"; anything after the
 * indices, such as a face colour, is ignored). '#' starts a comment. COFF
 * colours are integers 0..255 or floats 0..1: the whole file is taken as
 * 0..1 when some colour is written with a fraction or exponent and none
 * exceeds 1. Polygons are fan-triangulated. */
#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "io/mesh_formats.h"
#include "io/scan.h"
#include "model/triangle_list.h"

typedef struct off_line {
    const char *p, *end; /* content: leading blanks and any '#' comment removed */
    size_t number;       /* 1-based */
} off_line;

typedef struct off_reader {
    const char *name;
    mf_error *err;
    const char *next, *end; /* start of the next unread line; end of the data */
    size_t lines_read;
    off_line line;          /* the current record */
} off_reader;

/* Takes the next line with content as the current record; 0 at the end. */
static int next_record(off_reader *r)
{
    while (r->next < r->end) {
        const char *newline = memchr(r->next, '\n', (size_t)(r->end - r->next));
        const char *stop = newline ? newline : r->end;
        const char *hash = memchr(r->next, '#', (size_t)(stop - r->next));
        const char *content_end = hash ? hash : stop;
        const char *q = r->next;
        while (q < content_end && mf__is_space((unsigned char)*q))
            q++;
        r->next = newline ? newline + 1 : r->end;
        r->lines_read++;
        if (q < content_end) {
            r->line.p = q;
            r->line.end = content_end;
            r->line.number = r->lines_read;
            return 1;
        }
    }
    return 0;
}

static void skip_blanks(off_line *line)
{
    while (line->p < line->end && mf__is_space((unsigned char)*line->p))
        line->p++;
}

static int word_ends_at(const off_line *line, const char *stop)
{
    return stop == line->end || mf__is_space((unsigned char)*stop);
}

static mf_status fail_word(off_reader *r, const char *what)
{
    const char *p = r->line.p;
    int length = 0;
    while (p + length < r->line.end && length < 24 && !mf__is_space((unsigned char)p[length]))
        length++;
    if (length == 0)
        return mf__error_set(r->err, MF_ERROR_PARSE, "%s: line %zu: %s (found the end of the line)", r->name,
                             r->line.number, what);
    return mf__error_set(r->err, MF_ERROR_PARSE, "%s: line %zu: %s, found '%.*s'", r->name, r->line.number, what,
                         length, p);
}

static mf_status read_integer(off_reader *r, int64_t *out, const char *what)
{
    skip_blanks(&r->line);
    const char *stop = mf__scan_int64(r->line.p, r->line.end, out);
    if (!stop || !word_ends_at(&r->line, stop))
        return fail_word(r, what);
    r->line.p = stop;
    return MF_OK;
}

/* The counts "V F [E]" after the keyword, on its line or the next record. */
static mf_status read_counts(off_reader *r, uint64_t *out_vertices, uint64_t *out_faces)
{
    skip_blanks(&r->line);
    if (r->line.p == r->line.end && !next_record(r))
        return mf__error_set(r->err, MF_ERROR_PARSE, "%s: line %zu: the file ends before the vertex and face counts",
                             r->name, r->lines_read);
    int64_t counts[2];
    for (int i = 0; i < 2; i++) {
        mf_status status = read_integer(r, &counts[i], i == 0 ? "expected the vertex count" : "expected the face count");
        if (status != MF_OK)
            return status;
        if (counts[i] < 0)
            return mf__error_set(r->err, MF_ERROR_PARSE, "%s: line %zu: negative %s count %" PRId64, r->name,
                                 r->line.number, i == 0 ? "vertex" : "face", counts[i]);
    }
    *out_vertices = (uint64_t)counts[0];
    *out_faces = (uint64_t)counts[1];
    if (*out_vertices > UINT32_MAX)
        return mf__error_set(r->err, MF_ERROR_LIMIT, "%s: line %zu: %" PRIu64 " vertices (at most %u are supported)",
                             r->name, r->line.number, *out_vertices, UINT32_MAX);
    /* A vertex line takes at least 6 bytes ("0 0 0\n"), a face line 8. */
    uint64_t left = (uint64_t)(r->end - r->next) + 1;
    if (*out_faces > left / 8 || *out_vertices > left / 6 || *out_vertices * 6 + *out_faces * 8 > left)
        return mf__error_set(r->err, MF_ERROR_PARSE,
                             "%s: line %zu: %" PRIu64 " vertices and %" PRIu64
                             " faces declared, more than the %" PRIu64 " bytes left can hold",
                             r->name, r->line.number, *out_vertices, *out_faces, left - 1);
    return MF_OK;
}

/* Reads the vertices; colour values go to raw (3 per vertex) when not NULL. */
static mf_status read_vertices(off_reader *r, mf_mesh *mesh, float *raw, int *out_fractional, double *out_max)
{
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        if (!next_record(r))
            return mf__error_set(r->err, MF_ERROR_PARSE, "%s: line %zu: the file ends at vertex %u of %u", r->name,
                                 r->lines_read, v, mesh->vertex_count);
        for (int a = 0; a < 3; a++) {
            skip_blanks(&r->line);
            float value = 0;
            const char *stop = mf__scan_float(r->line.p, r->line.end, &value);
            if (!stop || !word_ends_at(&r->line, stop))
                return fail_word(r, "expected a vertex coordinate");
            if (!isfinite(value))
                return mf__error_set(r->err, MF_ERROR_PARSE, "%s: line %zu: vertex %u has a non-finite %c coordinate",
                                     r->name, r->line.number, v, "xyz"[a]);
            mesh->positions[3 * (size_t)v + (size_t)a] = value;
            r->line.p = stop;
        }
        if (!raw)
            continue;
        for (int k = 0; k < 3; k++) {
            skip_blanks(&r->line);
            const char *start = r->line.p;
            double value = 0;
            const char *stop = mf__scan_double(start, r->line.end, &value);
            if (!stop || !word_ends_at(&r->line, stop))
                return fail_word(r, "expected a colour value (COFF vertices are x y z r g b [a])");
            if (!(value >= 0 && value <= 255))
                return mf__error_set(r->err, MF_ERROR_PARSE, "%s: line %zu: vertex %u has colour value %g outside 0..255",
                                     r->name, r->line.number, v, value);
            for (const char *q = start; q < stop; q++)
                *out_fractional |= *q == '.' || *q == 'e' || *q == 'E';
            if (value > *out_max)
                *out_max = value;
            raw[3 * (size_t)v + (size_t)k] = (float)value;
            r->line.p = stop;
        }
    }
    return MF_OK;
}

static mf_status push_triangle(off_reader *r, mf__triangle_list *t, const uint32_t corner[3])
{
    mf_status status = mf__triangle_list_push(t, corner[0], corner[1], corner[2]);
    if (status == MF_ERROR_LIMIT)
        return mf__error_set(r->err, status, "%s: line %zu: more than %u triangles", r->name, r->line.number,
                             UINT32_MAX);
    if (status != MF_OK)
        return mf__error_set(r->err, status, "%s: out of memory for %zu triangles", r->name, t->count + 1);
    return MF_OK;
}

static mf_status read_faces(off_reader *r, uint64_t face_count, uint32_t vertex_count, mf__triangle_list *t)
{
    for (uint64_t f = 0; f < face_count; f++) {
        if (!next_record(r))
            return mf__error_set(r->err, MF_ERROR_PARSE, "%s: line %zu: the file ends at face %" PRIu64 " of %" PRIu64,
                                 r->name, r->lines_read, f, face_count);
        int64_t n = 0;
        mf_status status = read_integer(r, &n, "expected the number of vertices of a face");
        if (status != MF_OK)
            return status;
        if (n < 3)
            return mf__error_set(r->err, MF_ERROR_PARSE, "%s: line %zu: face %" PRIu64 " has %" PRId64
                                 " vertices (at least 3 needed)", r->name, r->line.number, f, n);
        uint32_t corner[3];
        for (int64_t k = 0; k < n; k++) {
            int64_t index = 0;
            if ((status = read_integer(r, &index, "expected a vertex index")) != MF_OK)
                return status;
            if (index < 0 || index >= (int64_t)vertex_count)
                return mf__error_set(r->err, MF_ERROR_PARSE, "%s: line %zu: face %" PRIu64 " has index %" PRId64
                                     " but the mesh has %u vertices", r->name, r->line.number, f, index, vertex_count);
            if (k == 0)
                corner[0] = (uint32_t)index;
            else if (k == 1)
                corner[2] = (uint32_t)index;
            else {
                corner[1] = corner[2];
                corner[2] = (uint32_t)index;
                if ((status = push_triangle(r, t, corner)) != MF_OK)
                    return status;
            }
        }
    }
    return MF_OK;
}

mf_status mf__off_read(const uint8_t *data, size_t size, const char *name, mf_mesh **out_mesh, mf_error *err)
{
    *out_mesh = NULL;
    off_reader r;
    memset(&r, 0, sizeof r);
    r.name = name;
    r.err = err;
    r.next = (const char *)data;
    r.end = (const char *)data + size;
    if (!next_record(&r))
        return mf__error_set(err, MF_ERROR_PARSE, "%s: empty file", name);
    int colored;
    const char *keyword_end = r.line.p;
    while (keyword_end < r.line.end && !mf__is_space((unsigned char)*keyword_end))
        keyword_end++;
    size_t keyword_length = (size_t)(keyword_end - r.line.p);
    if (keyword_length == 3 && memcmp(r.line.p, "OFF", 3) == 0)
        colored = 0;
    else if (keyword_length == 4 && memcmp(r.line.p, "COFF", 4) == 0)
        colored = 1;
    else
        return mf__error_set(err, MF_ERROR_PARSE, "%s: line %zu: not an OFF file (expected OFF or COFF)", name,
                             r.line.number);
    r.line.p = keyword_end;
    uint64_t vertex_count = 0, face_count = 0;
    mf_status status = read_counts(&r, &vertex_count, &face_count);
    if (status != MF_OK)
        return status;
    mf_mesh *mesh = NULL;
    float *raw = NULL;
    mf__triangle_list triangles = {NULL, 0, 0};
    if ((status = mf_mesh_create((uint32_t)vertex_count, 0, colored, &mesh, err)) != MF_OK)
        goto cleanup;
    if (colored && !(raw = malloc(((size_t)vertex_count * 3 + 1) * sizeof *raw))) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "%s: out of memory for %" PRIu64 " colours", name, vertex_count);
        goto cleanup;
    }
    int fractional = 0;
    double max_value = 0;
    if ((status = read_vertices(&r, mesh, raw, &fractional, &max_value)) != MF_OK)
        goto cleanup;
    if (colored) {
        double scale = fractional && max_value <= 1.0 ? 255.0 : 1.0;
        for (size_t i = 0; i < (size_t)vertex_count * 3; i++)
            mesh->colors[i] = (uint8_t)lrint(raw[i] * scale);
    }
    if ((status = read_faces(&r, face_count, mesh->vertex_count, &triangles)) != MF_OK)
        goto cleanup;
    mf__triangle_list_give(&triangles, mesh);
    *out_mesh = mesh;
    mesh = NULL;
cleanup:
    mf__triangle_list_free(&triangles);
    free(raw);
    mf_mesh_free(mesh);
    return status;
}

mf_status mf__off_write(FILE *file, const mf_mesh *mesh, const char *name, mf_error *err)
{
    (void)name;
    (void)err;
    fprintf(file, "%s\n# written by midframe %s\n%u %u 0\n", mesh->colors ? "COFF" : "OFF", mf_version_string(),
            mesh->vertex_count, mesh->triangle_count);
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        const float *p = mesh->positions + 3 * (size_t)v;
        if (mesh->colors) {
            const uint8_t *c = mesh->colors + 3 * (size_t)v;
            fprintf(file, "%.9g %.9g %.9g %u %u %u 255\n", p[0], p[1], p[2], c[0], c[1], c[2]);
        } else {
            fprintf(file, "%.9g %.9g %.9g\n", p[0], p[1], p[2]);
        }
    }
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        const uint32_t *tri = mesh->triangles + 3 * (size_t)t;
        fprintf(file, "3 %u %u %u\n", tri[0], tri[1], tri[2]);
    }
    return MF_OK;
}
