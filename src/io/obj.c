/* Wavefront OBJ reader and writer (geometry only).
 *
 * Reads `v x y z [w]` and `v x y z r g b` (colours as floats 0..1, kept when
 * every vertex has them) and `f` with v, v/vt, v//vn or v/vt/vn corners,
 * 1-based or negative (relative) indices, polygons fan-triangulated; every
 * other statement (vt, vn, o, g, s, usemtl, mtllib, l, p, ...) is ignored.
 * A first pass counts vertices and triangles so that the arrays are
 * allocated once, in proportion to the lines actually present. */
#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "io/mesh_formats.h"
#include "io/scan.h"

typedef struct obj_line {
    const char *start, *end; /* without the newline and any '#' comment */
    size_t number;           /* 1-based */
} obj_line;

typedef struct obj_cursor {
    const char *p, *end;
    size_t line;
} obj_cursor;

/* Takes the next line; returns 0 at the end of the data. */
static int next_line(obj_cursor *c, obj_line *out)
{
    if (c->p >= c->end)
        return 0;
    const char *newline = memchr(c->p, '\n', (size_t)(c->end - c->p));
    const char *stop = newline ? newline : c->end;
    const char *hash = memchr(c->p, '#', (size_t)(stop - c->p));
    out->start = c->p;
    out->end = hash ? hash : stop;
    out->number = ++c->line;
    c->p = newline ? newline + 1 : c->end;
    return 1;
}

static const char *skip_blanks(const char *p, const char *end)
{
    while (p < end && mf__is_space((unsigned char)*p))
        p++;
    return p;
}

static const char *skip_word(const char *p, const char *end)
{
    while (p < end && !mf__is_space((unsigned char)*p))
        p++;
    return p;
}

/* The statement keyword of a line: 'v', 'f' or 0 for anything else. After
 * it, *rest points at the arguments. */
static char statement(const obj_line *line, const char **rest)
{
    const char *p = skip_blanks(line->start, line->end);
    const char *word_end = skip_word(p, line->end);
    *rest = word_end;
    if (word_end - p == 1 && (*p == 'v' || *p == 'f'))
        return *p;
    return 0;
}

static size_t count_words(const char *p, const char *end)
{
    size_t n = 0;
    for (p = skip_blanks(p, end); p < end; p = skip_blanks(skip_word(p, end), end))
        n++;
    return n;
}

typedef struct obj_counts {
    uint64_t vertices, colored_vertices, triangles;
} obj_counts;

static void count_statements(const char *data, size_t size, obj_counts *counts)
{
    memset(counts, 0, sizeof *counts);
    obj_cursor c = {data, data + size, 0};
    obj_line line;
    while (next_line(&c, &line)) {
        const char *rest;
        char kind = statement(&line, &rest);
        if (kind == 'v') {
            counts->vertices++;
            counts->colored_vertices += count_words(rest, line.end) >= 6;
        } else if (kind == 'f') {
            size_t corners = count_words(rest, line.end);
            counts->triangles += corners >= 3 ? corners - 2 : 0;
        }
    }
}

typedef struct obj_reader {
    const char *name;
    mf_error *err;
    mf_mesh *mesh;
    uint32_t vertices_read;
    uint64_t faces_read;
    size_t triangles_written;
} obj_reader;

static mf_status fail_at(obj_reader *r, const obj_line *line, const char *p, const char *what)
{
    const char *stop = skip_word(p, line->end);
    int length = (int)(stop - p > 24 ? 24 : stop - p);
    if (length == 0)
        return mf__error_set(r->err, MF_ERROR_PARSE, "%s: line %zu: %s (found the end of the line)", r->name,
                             line->number, what);
    return mf__error_set(r->err, MF_ERROR_PARSE, "%s: line %zu: %s, found '%.*s'", r->name, line->number, what,
                         length, p);
}

static mf_status read_vertex(obj_reader *r, const obj_line *line, const char *p)
{
    float position[3];
    double extra[4];
    size_t extras = 0;
    for (int a = 0; a < 3; a++) {
        p = skip_blanks(p, line->end);
        const char *stop = mf__scan_float(p, line->end, &position[a]);
        if (!stop || (stop < line->end && !mf__is_space((unsigned char)*stop)))
            return fail_at(r, line, p, "expected a vertex coordinate");
        if (!isfinite(position[a]))
            return mf__error_set(r->err, MF_ERROR_PARSE, "%s: line %zu: vertex %u has a non-finite %c coordinate",
                                 r->name, line->number, r->vertices_read, "xyz"[a]);
        p = stop;
    }
    for (p = skip_blanks(p, line->end); p < line->end && extras < 4; p = skip_blanks(p, line->end)) {
        const char *stop = mf__scan_double(p, line->end, &extra[extras]);
        if (!stop || (stop < line->end && !mf__is_space((unsigned char)*stop)))
            return fail_at(r, line, p, "expected a number");
        extras++;
        p = stop;
    }
    size_t v = r->vertices_read++;
    memcpy(r->mesh->positions + 3 * v, position, sizeof position);
    if (r->mesh->colors) {
        /* Counted in the first pass: every vertex has at least r g b here. */
        for (int k = 0; k < 3; k++)
            r->mesh->colors[3 * v + (size_t)k] = mf__color_from_unit(extras >= 3 ? extra[k] : 0.0);
    }
    return MF_OK;
}

/* One face corner "i", "i/j", "i//k" or "i/j/k": the vertex index, 0-based. */
static mf_status read_corner(obj_reader *r, const obj_line *line, const char **pp, uint32_t *out_index)
{
    const char *p = *pp;
    int64_t index = 0;
    const char *stop = mf__scan_int64(p, line->end, &index);
    if (!stop)
        return fail_at(r, line, p, "expected a vertex index");
    const char *word_end = skip_word(stop, line->end);
    for (const char *q = stop; q < word_end; q++) {
        if (!(*q == '/' || *q == '-' || (*q >= '0' && *q <= '9')))
            return fail_at(r, line, p, "expected a face corner like 7, 7/2, 7//3 or 7/2/3");
    }
    if (stop < word_end && *stop != '/')
        return fail_at(r, line, p, "expected a face corner like 7, 7/2, 7//3 or 7/2/3");
    const uint32_t total = r->mesh->vertex_count;
    int64_t resolved;
    if (index > 0) {
        resolved = index - 1;
        if ((uint64_t)resolved >= total)
            return mf__error_set(r->err, MF_ERROR_PARSE, "%s: line %zu: face %" PRIu64 " has index %" PRId64
                                 " but the mesh has %u vertices", r->name, line->number, r->faces_read, index, total);
    } else if (index < 0) {
        resolved = (int64_t)r->vertices_read + index;
        if (resolved < 0)
            return mf__error_set(r->err, MF_ERROR_PARSE, "%s: line %zu: face %" PRIu64 " has relative index %" PRId64
                                 " but only %u vertices precede it", r->name, line->number, r->faces_read, index,
                                 r->vertices_read);
    } else {
        return mf__error_set(r->err, MF_ERROR_PARSE, "%s: line %zu: face %" PRIu64 " has index 0 (OBJ counts from 1)",
                             r->name, line->number, r->faces_read);
    }
    *out_index = (uint32_t)resolved;
    *pp = word_end;
    return MF_OK;
}

static mf_status read_face(obj_reader *r, const obj_line *line, const char *p)
{
    uint32_t first = 0, previous = 0;
    size_t corners = 0;
    for (p = skip_blanks(p, line->end); p < line->end; p = skip_blanks(p, line->end)) {
        uint32_t index = 0;
        mf_status status = read_corner(r, line, &p, &index);
        if (status != MF_OK)
            return status;
        if (corners == 0)
            first = index;
        else if (corners >= 2) {
            uint32_t *t = r->mesh->triangles + 3 * r->triangles_written++;
            t[0] = first;
            t[1] = previous;
            t[2] = index;
        }
        previous = index;
        corners++;
    }
    if (corners < 3)
        return mf__error_set(r->err, MF_ERROR_PARSE, "%s: line %zu: face %" PRIu64 " has %zu vertices (at least 3 needed)",
                             r->name, line->number, r->faces_read, corners);
    r->faces_read++;
    return MF_OK;
}

mf_status mf__obj_read(const uint8_t *data, size_t size, const char *name, mf_mesh **out_mesh, mf_error *err)
{
    *out_mesh = NULL;
    const char *text = (const char *)data;
    obj_counts counts;
    count_statements(text, size, &counts);
    if (counts.vertices > UINT32_MAX)
        return mf__error_set(err, MF_ERROR_LIMIT, "%s: %" PRIu64 " vertices (at most %u are supported)", name,
                             counts.vertices, UINT32_MAX);
    if (counts.triangles > UINT32_MAX)
        return mf__error_set(err, MF_ERROR_LIMIT, "%s: %" PRIu64 " triangles (at most %u are supported)", name,
                             counts.triangles, UINT32_MAX);
    if (counts.triangles == 0)
        return mf__error_set(err, MF_ERROR_PARSE, "%s: no faces (an OBJ mesh needs 'f' lines)", name);
    int colors = counts.vertices > 0 && counts.colored_vertices == counts.vertices;
    obj_reader r = {name, err, NULL, 0, 0, 0};
    mf_status status = mf_mesh_create((uint32_t)counts.vertices, (uint32_t)counts.triangles, colors, &r.mesh, err);
    if (status != MF_OK)
        return status;
    obj_cursor c = {text, text + size, 0};
    obj_line line;
    while (status == MF_OK && next_line(&c, &line)) {
        const char *rest;
        char kind = statement(&line, &rest);
        if (kind == 'v')
            status = read_vertex(&r, &line, rest);
        else if (kind == 'f')
            status = read_face(&r, &line, rest);
    }
    if (status != MF_OK) {
        mf_mesh_free(r.mesh);
        return status;
    }
    *out_mesh = r.mesh;
    return MF_OK;
}

mf_status mf__obj_write(FILE *file, const mf_mesh *mesh, const char *name, mf_error *err)
{
    (void)name;
    (void)err;
    fprintf(file, "# written by midframe %s: %u vertices, %u triangles\n", mf_version_string(), mesh->vertex_count,
            mesh->triangle_count);
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        const float *p = mesh->positions + 3 * (size_t)v;
        if (mesh->colors) {
            /* Six digits bring every 0..255 channel back exactly. */
            const uint8_t *c = mesh->colors + 3 * (size_t)v;
            fprintf(file, "v %.9g %.9g %.9g %.6g %.6g %.6g\n", p[0], p[1], p[2], c[0] / 255.0, c[1] / 255.0,
                    c[2] / 255.0);
        } else {
            fprintf(file, "v %.9g %.9g %.9g\n", p[0], p[1], p[2]);
        }
    }
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        const uint32_t *tri = mesh->triangles + 3 * (size_t)t;
        fprintf(file, "f %" PRIu64 " %" PRIu64 " %" PRIu64 "\n", (uint64_t)tri[0] + 1, (uint64_t)tri[1] + 1,
                (uint64_t)tri[2] + 1);
    }
    return MF_OK;
}
