/* PLY (Stanford polygon file format, Greg Turk 1994) reader:
 * ascii, binary_little_endian and binary_big_endian encodings.
 *
 * The reader keeps x/y/z (any scalar type), red/green/blue or
 * diffuse_red/green/blue (integers 0..255 or floats 0..1) of the "vertex"
 * element and the vertex_indices / vertex_index list of the "face" element;
 * every other property and element is skipped. Polygons are fan-triangulated.
 * Declared counts are checked against the bytes left before anything is
 * allocated, so no input makes it allocate much more than its own size.
 * The header is parsed in ply_header.c, the writer is ply_write.c. */
#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "io/ply_internal.h"

static const size_t ply_type_size[] = {0, 1, 1, 2, 2, 4, 4, 4, 8};

/* Reading state shared by the element readers. */
typedef struct ply_reader {
    const char *name;
    const uint8_t *data;
    size_t size;
    size_t pos;    /* next byte of the body */
    size_t line;   /* ascii: line of pos (1-based) */
    int swap;      /* binary: the file's byte order differs from the machine's */
    ply_encoding encoding;
    mf_error *err;
    uint32_t vertex_count;
    mf_mesh *mesh;
    uint32_t *triangles;
    size_t triangle_count, triangle_capacity;
} ply_reader;

static int host_is_little_endian(void)
{
    const uint16_t one = 1;
    uint8_t first;
    memcpy(&first, &one, 1);
    return first == 1;
}

/* ---------------------------------------------------------------------
 * Body: shared
 * ------------------------------------------------------------------- */

/* "name: byte 1234" for binary files, "name: line 14" for ascii ones. */
static mf_status reader_fail(ply_reader *r, mf_status status, size_t at, const char *format, ...)
    MF_PRINTF(4, 5);

static mf_status reader_fail(ply_reader *r, mf_status status, size_t at, const char *format, ...)
{
    char what[MF_ERROR_MESSAGE_SIZE];
    va_list args;
    va_start(args, format);
    vsnprintf(what, sizeof what, format, args);
    va_end(args);
    if (r->encoding == PLY_ASCII)
        return mf__error_set(r->err, status, "%s: line %zu: %s", r->name, at, what);
    return mf__error_set(r->err, status, "%s: byte %zu: %s", r->name, at, what);
}

static mf_status push_triangle(ply_reader *r, uint32_t a, uint32_t b, uint32_t c, size_t at)
{
    if (r->triangle_count == r->triangle_capacity) {
        if (r->triangle_count >= UINT32_MAX)
            return reader_fail(r, MF_ERROR_LIMIT, at, "more than %u triangles", UINT32_MAX);
        size_t capacity = r->triangle_capacity < 1024 ? 1024 : r->triangle_capacity * 2;
        if (capacity > UINT32_MAX)
            capacity = UINT32_MAX;
        uint32_t *grown = realloc(r->triangles, capacity * 3 * sizeof *grown);
        if (!grown)
            return reader_fail(r, MF_ERROR_NOMEM, at, "out of memory for %zu triangles", capacity);
        r->triangles = grown;
        r->triangle_capacity = capacity;
    }
    uint32_t *t = r->triangles + 3 * r->triangle_count++;
    t[0] = a;
    t[1] = b;
    t[2] = c;
    return MF_OK;
}

/* The smallest number of bytes (binary) or words (ascii) a record can take:
 * lists count as empty, except a face's index list, which needs 3 items. */
static size_t minimum_record(const ply_element *element, int binary)
{
    size_t total = 0;
    for (size_t i = 0; i < element->property_count; i++) {
        const ply_property *p = &element->properties[i];
        if (p->count_type == PLY_NONE)
            total += binary ? ply_type_size[p->type] : 1;
        else
            total += (binary ? ply_type_size[p->count_type] : 1) +
                     (p->role == ROLE_INDICES ? 3 * (binary ? ply_type_size[p->type] : 1) : 0);
    }
    return total;
}

static int element_is_fixed_size(const ply_element *element)
{
    for (size_t i = 0; i < element->property_count; i++) {
        if (element->properties[i].count_type != PLY_NONE)
            return 0;
    }
    return 1;
}

/* Refuses counts that the rest of the file cannot hold, before allocating. */
static mf_status check_count_fits(ply_reader *r, const ply_element *element)
{
    size_t left = r->size - r->pos;
    size_t minimum = minimum_record(element, r->encoding != PLY_ASCII);
    if (minimum == 0 || element->count == 0)
        return MF_OK;
    /* In ascii every word but the last needs a separator after it. */
    uint64_t capacity = r->encoding == PLY_ASCII ? ((uint64_t)left + 1) / (2 * (uint64_t)minimum)
                                                 : (uint64_t)left / minimum;
    if (element->count > capacity)
        return mf__error_set(r->err, MF_ERROR_PARSE,
                             "%s: line %d: element %s declares %" PRIu64 " records but only %zu bytes are left, "
                             "enough for at most %" PRIu64,
                             r->name, element->header_line, element->name, element->count, left, capacity);
    return MF_OK;
}

/* ---------------------------------------------------------------------
 * Body: binary
 * ------------------------------------------------------------------- */

static uint64_t load_bits(const uint8_t *p, size_t size, int swap)
{
    uint8_t bytes[8];
    if (swap) {
        for (size_t i = 0; i < size; i++)
            bytes[i] = p[size - 1 - i];
    } else {
        memcpy(bytes, p, size);
    }
    switch (size) {
    case 1: return bytes[0];
    case 2: {
        uint16_t v;
        memcpy(&v, bytes, 2);
        return v;
    }
    case 4: {
        uint32_t v;
        memcpy(&v, bytes, 4);
        return v;
    }
    default: {
        uint64_t v;
        memcpy(&v, bytes, 8);
        return v;
    }
    }
}

static double load_double(const uint8_t *p, ply_type type, int swap)
{
    uint64_t bits = load_bits(p, ply_type_size[type], swap);
    switch (type) {
    case PLY_CHAR: return (int8_t)(uint8_t)bits;
    case PLY_UCHAR: return (uint8_t)bits;
    case PLY_SHORT: return (int16_t)(uint16_t)bits;
    case PLY_USHORT: return (uint16_t)bits;
    case PLY_INT: return (int32_t)(uint32_t)bits;
    case PLY_UINT: return (uint32_t)bits;
    case PLY_FLOAT: {
        uint32_t b32 = (uint32_t)bits;
        float f;
        memcpy(&f, &b32, 4);
        return f;
    }
    case PLY_DOUBLE: {
        double d;
        memcpy(&d, &bits, 8);
        return d;
    }
    case PLY_NONE: break;
    }
    return 0;
}

/* Integer types only (checked in the header). */
static int64_t load_integer(const uint8_t *p, ply_type type, int swap)
{
    uint64_t bits = load_bits(p, ply_type_size[type], swap);
    switch (type) {
    case PLY_CHAR: return (int8_t)(uint8_t)bits;
    case PLY_SHORT: return (int16_t)(uint16_t)bits;
    case PLY_INT: return (int32_t)(uint32_t)bits;
    default: return (int64_t)bits;
    }
}

static uint8_t color_from_value(double value, ply_type type)
{
    if (type == PLY_FLOAT || type == PLY_DOUBLE)
        return mf__color_from_unit(value);
    if (!(value > 0))
        return 0;
    return value >= 255 ? 255 : (uint8_t)value;
}

static mf_status store_vertex_value(ply_reader *r, uint32_t v, ply_role role, ply_type type, double value,
                                    size_t at)
{
    if (role <= ROLE_Z) {
        float f = (float)value;
        if (!isfinite(f))
            return reader_fail(r, MF_ERROR_PARSE, at, "vertex %u has a non-finite %c coordinate (%g)", v,
                               "xyz"[role - ROLE_X], value);
        r->mesh->positions[3 * (size_t)v + (size_t)(role - ROLE_X)] = f;
    } else if (r->mesh->colors) {
        r->mesh->colors[3 * (size_t)v + (size_t)(role - ROLE_RED)] = color_from_value(value, type);
    }
    return MF_OK;
}

static mf_status read_binary_vertices(ply_reader *r, const ply_element *element)
{
    const int swap = r->swap;
    const size_t properties = element->property_count;
    const int fixed = element_is_fixed_size(element);
    for (uint32_t v = 0; v < r->vertex_count; v++) {
        const uint8_t *p = r->data + r->pos;
        const uint8_t *end = r->data + r->size;
        for (size_t i = 0; i < properties; i++) {
            const ply_property *prop = &element->properties[i];
            if (prop->count_type != PLY_NONE) {
                size_t count_size = ply_type_size[prop->count_type];
                if ((size_t)(end - p) < count_size)
                    return reader_fail(r, MF_ERROR_PARSE, (size_t)(p - r->data), "truncated in vertex %u", v);
                int64_t n = load_integer(p, prop->count_type, swap);
                p += count_size;
                if (n < 0 || (uint64_t)n > (size_t)(end - p) / ply_type_size[prop->type])
                    return reader_fail(r, MF_ERROR_PARSE, (size_t)(p - r->data),
                                       "vertex %u has a list of %" PRId64 " items that the file cannot hold", v, n);
                p += (size_t)n * ply_type_size[prop->type];
                continue;
            }
            size_t size = ply_type_size[prop->type];
            if (!fixed && (size_t)(end - p) < size)
                return reader_fail(r, MF_ERROR_PARSE, (size_t)(p - r->data), "truncated in vertex %u", v);
            if (prop->role != ROLE_SKIP) {
                mf_status status = store_vertex_value(r, v, prop->role, prop->type, load_double(p, prop->type, swap),
                                                      (size_t)(p - r->data));
                if (status != MF_OK)
                    return status;
            }
            p += size;
        }
        r->pos = (size_t)(p - r->data);
    }
    return MF_OK;
}

/* Validates one face index; at is the place for the message. */
static mf_status check_index(ply_reader *r, uint64_t face, int64_t index, size_t at)
{
    if (index < 0 || (uint64_t)index >= r->vertex_count)
        return reader_fail(r, MF_ERROR_PARSE, at, "face %" PRIu64 " has index %" PRId64 " but the mesh has %u vertices",
                           face, index, r->vertex_count);
    return MF_OK;
}

static mf_status read_binary_faces(ply_reader *r, const ply_element *element)
{
    const int swap = r->swap;
    const size_t properties = element->property_count;
    mf_status status = MF_OK;
    for (uint64_t f = 0; f < element->count; f++) {
        const uint8_t *p = r->data + r->pos;
        const uint8_t *end = r->data + r->size;
        for (size_t i = 0; i < properties; i++) {
            const ply_property *prop = &element->properties[i];
            const size_t item_size = ply_type_size[prop->type];
            if (prop->count_type == PLY_NONE) {
                if ((size_t)(end - p) < item_size)
                    return reader_fail(r, MF_ERROR_PARSE, (size_t)(p - r->data), "truncated in face %" PRIu64, f);
                p += item_size;
                continue;
            }
            size_t count_size = ply_type_size[prop->count_type];
            if ((size_t)(end - p) < count_size)
                return reader_fail(r, MF_ERROR_PARSE, (size_t)(p - r->data), "truncated in face %" PRIu64, f);
            size_t count_at = (size_t)(p - r->data);
            int64_t n = load_integer(p, prop->count_type, swap);
            p += count_size;
            if (n < 0 || (uint64_t)n > (size_t)(end - p) / item_size)
                return reader_fail(r, MF_ERROR_PARSE, count_at,
                                   "face %" PRIu64 " has a list of %" PRId64 " items that the file cannot hold", f, n);
            if (prop->role != ROLE_INDICES) {
                p += (size_t)n * item_size;
                continue;
            }
            if (n < 3)
                return reader_fail(r, MF_ERROR_PARSE, count_at, "face %" PRIu64 " has %" PRId64 " vertices (at least 3 needed)",
                                   f, n);
            int64_t first = 0, previous = 0;
            for (int64_t k = 0; k < n; k++) {
                int64_t index = load_integer(p, prop->type, swap);
                status = check_index(r, f, index, (size_t)(p - r->data));
                if (status != MF_OK)
                    return status;
                if (k == 0)
                    first = index;
                else if (k >= 2 &&
                         (status = push_triangle(r, (uint32_t)first, (uint32_t)previous, (uint32_t)index,
                                                 (size_t)(p - r->data))) != MF_OK)
                    return status;
                previous = index;
                p += item_size;
            }
        }
        r->pos = (size_t)(p - r->data);
    }
    return MF_OK;
}

static mf_status skip_binary_element(ply_reader *r, const ply_element *element)
{
    if (element_is_fixed_size(element)) {
        /* check_count_fits has made sure this fits. */
        r->pos += (size_t)element->count * minimum_record(element, 1);
        return MF_OK;
    }
    for (uint64_t e = 0; e < element->count; e++) {
        for (size_t i = 0; i < element->property_count; i++) {
            const ply_property *prop = &element->properties[i];
            size_t left = r->size - r->pos;
            if (prop->count_type == PLY_NONE) {
                if (left < ply_type_size[prop->type])
                    return reader_fail(r, MF_ERROR_PARSE, r->pos, "truncated in %s %" PRIu64, element->name, e);
                r->pos += ply_type_size[prop->type];
                continue;
            }
            size_t count_size = ply_type_size[prop->count_type];
            if (left < count_size)
                return reader_fail(r, MF_ERROR_PARSE, r->pos, "truncated in %s %" PRIu64, element->name, e);
            int64_t n = load_integer(r->data + r->pos, prop->count_type, r->swap);
            left -= count_size;
            if (n < 0 || (uint64_t)n > left / ply_type_size[prop->type])
                return reader_fail(r, MF_ERROR_PARSE, r->pos,
                                   "%s %" PRIu64 " has a list of %" PRId64 " items that the file cannot hold",
                                   element->name, e, n);
            r->pos += count_size + (size_t)n * ply_type_size[prop->type];
        }
    }
    return MF_OK;
}

/* ---------------------------------------------------------------------
 * Body: ascii
 * ------------------------------------------------------------------- */

/* Moves to the next word, counting lines; returns 0 at the end of the data. */
static int next_word(ply_reader *r)
{
    const uint8_t *p = r->data + r->pos;
    const uint8_t *end = r->data + r->size;
    while (p < end && mf__is_space(*p)) {
        if (*p == '\n')
            r->line++;
        p++;
    }
    r->pos = (size_t)(p - r->data);
    return p < end;
}

static void skip_word(ply_reader *r)
{
    while (r->pos < r->size && !mf__is_space(r->data[r->pos]))
        r->pos++;
}

static int at_word_end(const ply_reader *r, const char *stop)
{
    const char *end = (const char *)r->data + r->size;
    return stop == end || mf__is_space((unsigned char)*stop);
}

/* Reads one ascii number of the given type; what names it for messages. */
static mf_status ascii_number(ply_reader *r, ply_type type, int as_float, double *out_value, int64_t *out_integer,
                              const char *what, uint64_t record)
{
    if (!next_word(r))
        return reader_fail(r, MF_ERROR_PARSE, r->line, "the file ends in %s %" PRIu64, what, record);
    const char *p = (const char *)r->data + r->pos;
    const char *end = (const char *)r->data + r->size;
    const char *stop;
    if (mf__ply_type_is_integer(type) && out_integer) {
        stop = mf__scan_int64(p, end, out_integer);
    } else if (as_float) {
        float f = 0;
        stop = mf__scan_float(p, end, &f);
        *out_value = f;
    } else {
        stop = mf__scan_double(p, end, out_value);
    }
    if (!stop || !at_word_end(r, stop)) {
        int length = 0;
        while (p + length < end && length < 24 && !mf__is_space((unsigned char)p[length]))
            length++;
        return reader_fail(r, MF_ERROR_PARSE, r->line, "bad number '%.*s' in %s %" PRIu64, length, p, what, record);
    }
    r->pos = (size_t)((const uint8_t *)stop - r->data);
    return MF_OK;
}

static mf_status ascii_list_count(ply_reader *r, const ply_property *prop, const char *what, uint64_t record,
                                  int64_t *out_count)
{
    mf_status status = ascii_number(r, prop->count_type, 0, NULL, out_count, what, record);
    if (status != MF_OK)
        return status;
    /* Each item takes at least two bytes, which bounds what a count may claim. */
    if (*out_count < 0 || (uint64_t)*out_count > (r->size - r->pos + 1) / 2)
        return reader_fail(r, MF_ERROR_PARSE, r->line,
                           "%s %" PRIu64 " has a list of %" PRId64 " items that the file cannot hold", what, record,
                           *out_count);
    return MF_OK;
}

static mf_status skip_ascii_words(ply_reader *r, int64_t n, const char *what, uint64_t record)
{
    for (int64_t k = 0; k < n; k++) {
        if (!next_word(r))
            return reader_fail(r, MF_ERROR_PARSE, r->line, "the file ends in %s %" PRIu64, what, record);
        skip_word(r);
    }
    return MF_OK;
}

static mf_status read_ascii_vertices(ply_reader *r, const ply_element *element)
{
    mf_status status = MF_OK;
    for (uint32_t v = 0; v < r->vertex_count; v++) {
        for (size_t i = 0; i < element->property_count; i++) {
            const ply_property *prop = &element->properties[i];
            if (prop->count_type != PLY_NONE) {
                int64_t n = 0;
                if ((status = ascii_list_count(r, prop, "vertex", v, &n)) != MF_OK ||
                    (status = skip_ascii_words(r, n, "vertex", v)) != MF_OK)
                    return status;
                continue;
            }
            if (prop->role == ROLE_SKIP) {
                if ((status = skip_ascii_words(r, 1, "vertex", v)) != MF_OK)
                    return status;
                continue;
            }
            double value = 0;
            int64_t integer = 0;
            int is_position = prop->role <= ROLE_Z;
            status = ascii_number(r, prop->type, is_position, &value, mf__ply_type_is_integer(prop->type) ? &integer : NULL,
                                  "vertex", v);
            if (status != MF_OK)
                return status;
            if (mf__ply_type_is_integer(prop->type))
                value = (double)integer;
            if ((status = store_vertex_value(r, v, prop->role, prop->type, value, r->line)) != MF_OK)
                return status;
        }
    }
    return MF_OK;
}

static mf_status read_ascii_faces(ply_reader *r, const ply_element *element)
{
    mf_status status = MF_OK;
    for (uint64_t f = 0; f < element->count; f++) {
        for (size_t i = 0; i < element->property_count; i++) {
            const ply_property *prop = &element->properties[i];
            if (prop->count_type == PLY_NONE) {
                if ((status = skip_ascii_words(r, 1, "face", f)) != MF_OK)
                    return status;
                continue;
            }
            int64_t n = 0;
            if ((status = ascii_list_count(r, prop, "face", f, &n)) != MF_OK)
                return status;
            if (prop->role != ROLE_INDICES) {
                if ((status = skip_ascii_words(r, n, "face", f)) != MF_OK)
                    return status;
                continue;
            }
            if (n < 3)
                return reader_fail(r, MF_ERROR_PARSE, r->line, "face %" PRIu64 " has %" PRId64 " vertices (at least 3 needed)",
                                   f, n);
            int64_t first = 0, previous = 0;
            for (int64_t k = 0; k < n; k++) {
                int64_t index = 0;
                if ((status = ascii_number(r, prop->type, 0, NULL, &index, "face", f)) != MF_OK ||
                    (status = check_index(r, f, index, r->line)) != MF_OK)
                    return status;
                if (k == 0)
                    first = index;
                else if (k >= 2 &&
                         (status = push_triangle(r, (uint32_t)first, (uint32_t)previous, (uint32_t)index, r->line)) !=
                             MF_OK)
                    return status;
                previous = index;
            }
        }
    }
    return MF_OK;
}

static mf_status skip_ascii_element(ply_reader *r, const ply_element *element)
{
    mf_status status = MF_OK;
    for (uint64_t e = 0; e < element->count && element->property_count; e++) {
        for (size_t i = 0; i < element->property_count; i++) {
            const ply_property *prop = &element->properties[i];
            int64_t n = 1;
            if (prop->count_type != PLY_NONE && (status = ascii_list_count(r, prop, element->name, e, &n)) != MF_OK)
                return status;
            if ((status = skip_ascii_words(r, n, element->name, e)) != MF_OK)
                return status;
        }
    }
    return MF_OK;
}

/* ---------------------------------------------------------------------
 * Reader entry point
 * ------------------------------------------------------------------- */

static int has_role(const ply_element *element, ply_role role)
{
    for (size_t i = 0; i < element->property_count; i++) {
        if (element->properties[i].role == role)
            return 1;
    }
    return 0;
}

static mf_status read_body(ply_reader *r, const ply_header *header)
{
    mf_status status = MF_OK;
    for (size_t e = 0; e < header->element_count && status == MF_OK; e++) {
        const ply_element *element = &header->elements[e];
        if ((status = check_count_fits(r, element)) != MF_OK)
            return status;
        int is_vertex = strcmp(element->name, "vertex") == 0;
        int is_face = strcmp(element->name, "face") == 0;
        if (is_vertex) {
            int colors = has_role(element, ROLE_RED) && has_role(element, ROLE_GREEN) && has_role(element, ROLE_BLUE);
            if ((status = mf_mesh_create(r->vertex_count, 0, colors, &r->mesh, r->err)) != MF_OK)
                return status;
        }
        if (is_face && element->count > 0) {
            /* Every face is at least a triangle; check_count_fits bounds the count by the file size. */
            size_t capacity = element->count > UINT32_MAX ? UINT32_MAX : (size_t)element->count;
            r->triangles = malloc(capacity * 3 * sizeof *r->triangles);
            if (!r->triangles)
                return mf__error_set(r->err, MF_ERROR_NOMEM, "%s: out of memory for %zu triangles", r->name, capacity);
            r->triangle_capacity = capacity;
        }
        if (r->encoding == PLY_ASCII)
            status = is_vertex ? read_ascii_vertices(r, element)
                     : is_face ? read_ascii_faces(r, element)
                               : skip_ascii_element(r, element);
        else
            status = is_vertex ? read_binary_vertices(r, element)
                     : is_face ? read_binary_faces(r, element)
                               : skip_binary_element(r, element);
    }
    return status;
}

mf_status mf__ply_read(const uint8_t *data, size_t size, const char *name, mf_mesh **out_mesh,
                       mf_mesh_format *out_format, mf_error *err)
{
    *out_mesh = NULL;
    ply_header header;
    mf_status status = mf__ply_parse_header(data, size, name, &header, err);
    if (status != MF_OK) {
        mf__ply_header_free(&header);
        return status;
    }
    ply_reader r;
    memset(&r, 0, sizeof r);
    r.name = name;
    r.data = data;
    r.size = size;
    r.pos = header.body_offset;
    r.encoding = header.encoding;
    r.err = err;
    r.swap = header.encoding != PLY_ASCII && (header.encoding == PLY_LITTLE_ENDIAN) != host_is_little_endian();
    for (size_t e = 0; e < header.element_count; e++) {
        if (strcmp(header.elements[e].name, "vertex") == 0)
            r.vertex_count = (uint32_t)header.elements[e].count;
    }
    /* Lines count from the header's end_header line. */
    r.line = 1;
    for (size_t i = 0; i < header.body_offset; i++)
        r.line += data[i] == '\n';
    status = read_body(&r, &header);
    if (status == MF_OK) {
        free(r.mesh->triangles);
        if (r.triangle_count == 0) {
            free(r.triangles);
            r.triangles = malloc(sizeof *r.triangles);
            if (!r.triangles)
                status = mf__error_set(err, MF_ERROR_NOMEM, "%s: out of memory", name);
        }
        r.mesh->triangles = r.triangles;
        r.mesh->triangle_count = (uint32_t)r.triangle_count;
        r.triangles = NULL;
    }
    if (status == MF_OK) {
        *out_mesh = r.mesh;
        r.mesh = NULL;
        if (out_format)
            *out_format = header.encoding == PLY_ASCII           ? MF_MESH_FORMAT_PLY_ASCII
                          : header.encoding == PLY_BIG_ENDIAN    ? MF_MESH_FORMAT_PLY_BIG_ENDIAN
                                                                 : MF_MESH_FORMAT_PLY;
    }
    free(r.triangles);
    mf_mesh_free(r.mesh);
    mf__ply_header_free(&header);
    return status;
}
