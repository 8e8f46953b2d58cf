/* PLY (Stanford polygon file format, Greg Turk 1994) reader and writer:
 * ascii, binary_little_endian and binary_big_endian encodings.
 *
 * The reader keeps x/y/z (any scalar type), red/green/blue or
 * diffuse_red/green/blue (integers 0..255 or floats 0..1) of the "vertex"
 * element and the vertex_indices / vertex_index list of the "face" element;
 * every other property and element is skipped. Polygons are fan-triangulated.
 * Declared counts are checked against the bytes left before anything is
 * allocated, so no input makes it allocate much more than its own size. */
#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "io/mesh_formats.h"

typedef enum ply_type {
    PLY_NONE = 0,
    PLY_CHAR,
    PLY_UCHAR,
    PLY_SHORT,
    PLY_USHORT,
    PLY_INT,
    PLY_UINT,
    PLY_FLOAT,
    PLY_DOUBLE
} ply_type;

static const size_t ply_type_size[] = {0, 1, 1, 2, 2, 4, 4, 4, 8};

typedef enum ply_encoding { PLY_ASCII, PLY_LITTLE_ENDIAN, PLY_BIG_ENDIAN } ply_encoding;

/* What the reader does with a property. */
typedef enum ply_role {
    ROLE_SKIP = 0,
    ROLE_X,
    ROLE_Y,
    ROLE_Z,
    ROLE_RED,
    ROLE_GREEN,
    ROLE_BLUE,
    ROLE_INDICES
} ply_role;

#define PLY_NAME_SIZE 64

typedef struct ply_property {
    ply_type type;       /* scalar type, or the type of a list's items */
    ply_type count_type; /* PLY_NONE for scalars */
    ply_role role;
} ply_property;

typedef struct ply_element {
    char name[PLY_NAME_SIZE];
    uint64_t count;
    ply_property *properties;
    size_t property_count, property_capacity;
    int header_line;
} ply_element;

typedef struct ply_header {
    ply_encoding encoding;
    ply_element *elements;
    size_t element_count, element_capacity;
    size_t body_offset; /* first byte after end_header's line */
} ply_header;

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

static void header_free(ply_header *header)
{
    for (size_t i = 0; i < header->element_count; i++)
        free(header->elements[i].properties);
    free(header->elements);
    memset(header, 0, sizeof *header);
}

static int host_is_little_endian(void)
{
    const uint16_t one = 1;
    uint8_t first;
    memcpy(&first, &one, 1);
    return first == 1;
}

/* ---------------------------------------------------------------------
 * Header
 * ------------------------------------------------------------------- */

static ply_type type_from_name(const char *name)
{
    static const struct {
        const char *name;
        ply_type type;
    } names[] = {
        {"char", PLY_CHAR},     {"int8", PLY_CHAR},      {"uchar", PLY_UCHAR},   {"uint8", PLY_UCHAR},
        {"short", PLY_SHORT},   {"int16", PLY_SHORT},    {"ushort", PLY_USHORT}, {"uint16", PLY_USHORT},
        {"int", PLY_INT},       {"int32", PLY_INT},      {"uint", PLY_UINT},     {"uint32", PLY_UINT},
        {"float", PLY_FLOAT},   {"float32", PLY_FLOAT},  {"double", PLY_DOUBLE}, {"float64", PLY_DOUBLE},
    };
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        if (strcmp(name, names[i].name) == 0)
            return names[i].type;
    }
    return PLY_NONE;
}

static int type_is_integer(ply_type type)
{
    return type != PLY_NONE && type != PLY_FLOAT && type != PLY_DOUBLE;
}

/* Splits a header line (NUL-terminated copy) into at most max words. */
static size_t split_words(char *line, char **words, size_t max)
{
    size_t n = 0;
    char *p = line;
    while (*p) {
        while (*p && mf__is_space((unsigned char)*p))
            p++;
        if (!*p)
            break;
        if (n == max)
            return max + 1;
        words[n++] = p;
        while (*p && !mf__is_space((unsigned char)*p))
            p++;
        if (*p)
            *p++ = '\0';
    }
    return n;
}

static ply_role vertex_role(const char *name)
{
    if (strcmp(name, "x") == 0)
        return ROLE_X;
    if (strcmp(name, "y") == 0)
        return ROLE_Y;
    if (strcmp(name, "z") == 0)
        return ROLE_Z;
    if (strcmp(name, "red") == 0 || strcmp(name, "diffuse_red") == 0)
        return ROLE_RED;
    if (strcmp(name, "green") == 0 || strcmp(name, "diffuse_green") == 0)
        return ROLE_GREEN;
    if (strcmp(name, "blue") == 0 || strcmp(name, "diffuse_blue") == 0)
        return ROLE_BLUE;
    return ROLE_SKIP;
}

static mf_status add_property(ply_header *header, const ply_property *property, const char *name, int line,
                              mf_error *err)
{
    ply_element *element = &header->elements[header->element_count - 1];
    if (element->property_count == element->property_capacity) {
        size_t capacity = element->property_capacity ? 2 * element->property_capacity : 8;
        ply_property *grown = realloc(element->properties, capacity * sizeof *grown);
        if (!grown)
            return mf__error_set(err, MF_ERROR_NOMEM, "%s: line %d: out of memory", name, line);
        element->properties = grown;
        element->property_capacity = capacity;
    }
    element->properties[element->property_count++] = *property;
    return MF_OK;
}

static mf_status parse_element_line(ply_header *header, char **words, size_t n, const char *name, int line,
                                    mf_error *err)
{
    if (n != 3)
        return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: expected 'element NAME COUNT'", name, line);
    const char *count_text = words[2];
    if (count_text[0] == '-')
        return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: element %s has a negative count %s", name, line,
                             words[1], count_text);
    int64_t count = 0;
    const char *stop = mf__scan_int64(count_text, count_text + strlen(count_text), &count);
    if (!stop || *stop != '\0')
        return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: element %s has a bad count '%s'", name, line,
                             words[1], count_text);
    if (header->element_count == header->element_capacity) {
        size_t capacity = header->element_capacity ? 2 * header->element_capacity : 4;
        ply_element *grown = realloc(header->elements, capacity * sizeof *grown);
        if (!grown)
            return mf__error_set(err, MF_ERROR_NOMEM, "%s: line %d: out of memory", name, line);
        header->elements = grown;
        header->element_capacity = capacity;
    }
    ply_element *element = &header->elements[header->element_count++];
    memset(element, 0, sizeof *element);
    if (strlen(words[1]) < PLY_NAME_SIZE)
        strcpy(element->name, words[1]);
    element->count = (uint64_t)count;
    element->header_line = line;
    return MF_OK;
}

static mf_status parse_property_line(ply_header *header, char **words, size_t n, const char *name, int line,
                                     mf_error *err)
{
    if (header->element_count == 0)
        return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: property before any element", name, line);
    const ply_element *element = &header->elements[header->element_count - 1];
    ply_property property = {PLY_NONE, PLY_NONE, ROLE_SKIP};
    const char *property_name;
    if (n >= 2 && strcmp(words[1], "list") == 0) {
        if (n != 5)
            return mf__error_set(err, MF_ERROR_PARSE,
                                 "%s: line %d: expected 'property list COUNT_TYPE ITEM_TYPE NAME'", name, line);
        property.count_type = type_from_name(words[2]);
        property.type = type_from_name(words[3]);
        property_name = words[4];
        if (!type_is_integer(property.count_type))
            return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: list %s has count type '%s' (not an integer type)",
                                 name, line, property_name, words[2]);
        if (property.type == PLY_NONE)
            return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: unknown property type '%s'", name, line,
                                 words[3]);
    } else {
        if (n != 3)
            return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: expected 'property TYPE NAME'", name, line);
        property.type = type_from_name(words[1]);
        property_name = words[2];
        if (property.type == PLY_NONE)
            return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: unknown property type '%s'", name, line,
                                 words[1]);
    }
    int is_list = property.count_type != PLY_NONE;
    if (strcmp(element->name, "vertex") == 0) {
        property.role = vertex_role(property_name);
        if (property.role != ROLE_SKIP && is_list) {
            if (property.role <= ROLE_Z)
                return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: vertex property %s is a list", name, line,
                                     property_name);
            property.role = ROLE_SKIP;
        }
    } else if (strcmp(element->name, "face") == 0 &&
               (strcmp(property_name, "vertex_indices") == 0 || strcmp(property_name, "vertex_index") == 0)) {
        if (!is_list)
            return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: face property %s is not a list", name, line,
                                 property_name);
        if (!type_is_integer(property.type))
            return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: face indices of type '%s' (not an integer type)",
                                 name, line, words[3]);
        property.role = ROLE_INDICES;
        for (size_t i = 0; i < element->property_count; i++) {
            if (element->properties[i].role == ROLE_INDICES)
                property.role = ROLE_SKIP; /* the first index list wins */
        }
    }
    for (size_t i = 0; property.role != ROLE_SKIP && property.role != ROLE_INDICES && i < element->property_count;
         i++) {
        if (element->properties[i].role == property.role)
            return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: vertex property %s given twice", name, line,
                                 property_name);
    }
    return add_property(header, &property, name, line, err);
}

static mf_status parse_format_line(ply_header *header, char **words, size_t n, const char *name, int line,
                                   mf_error *err)
{
    if (n != 3)
        return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: expected 'format ENCODING 1.0'", name, line);
    if (strcmp(words[1], "ascii") == 0)
        header->encoding = PLY_ASCII;
    else if (strcmp(words[1], "binary_little_endian") == 0)
        header->encoding = PLY_LITTLE_ENDIAN;
    else if (strcmp(words[1], "binary_big_endian") == 0)
        header->encoding = PLY_BIG_ENDIAN;
    else
        return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: unknown PLY encoding '%s'", name, line, words[1]);
    if (strcmp(words[2], "1.0") != 0 && strcmp(words[2], "1") != 0)
        return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: unsupported PLY version %s (only 1.0)", name, line,
                             words[2]);
    return MF_OK;
}

/* Checks what the reader needs from the declared elements. */
static mf_status check_header(const ply_header *header, const char *name, mf_error *err)
{
    const ply_element *vertex = NULL;
    const ply_element *face = NULL;
    for (size_t i = 0; i < header->element_count; i++) {
        const ply_element *element = &header->elements[i];
        const ply_element **slot = strcmp(element->name, "vertex") == 0 ? &vertex
                                   : strcmp(element->name, "face") == 0 ? &face
                                                                        : NULL;
        if (!slot)
            continue;
        if (*slot)
            return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: second '%s' element", name, element->header_line,
                                 element->name);
        *slot = element;
    }
    if (!vertex)
        return mf__error_set(err, MF_ERROR_PARSE, "%s: no vertex element in the header", name);
    int has[ROLE_INDICES + 1] = {0};
    for (size_t i = 0; i < vertex->property_count; i++)
        has[vertex->properties[i].role] = 1;
    if (!has[ROLE_X] || !has[ROLE_Y] || !has[ROLE_Z])
        return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: the vertex element lacks x, y or z", name,
                             vertex->header_line);
    if (vertex->count > UINT32_MAX)
        return mf__error_set(err, MF_ERROR_LIMIT, "%s: line %d: %" PRIu64 " vertices (at most %u are supported)",
                             name, vertex->header_line, vertex->count, UINT32_MAX);
    if (face && face->count > 0) {
        int has_indices = 0;
        for (size_t i = 0; i < face->property_count; i++)
            has_indices |= face->properties[i].role == ROLE_INDICES;
        if (!has_indices)
            return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: the face element has no vertex_indices list",
                                 name, face->header_line);
    }
    return MF_OK;
}

static mf_status parse_header(const uint8_t *data, size_t size, const char *name, ply_header *header,
                              mf_error *err)
{
    memset(header, 0, sizeof *header);
    size_t pos = 0;
    int line = 0, have_format = 0;
    char buffer[1024];
    char *words[8];
    for (;;) {
        line++;
        const uint8_t *newline = pos < size ? memchr(data + pos, '\n', size - pos) : NULL;
        if (!newline)
            return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: the header has no end_header line", name, line);
        size_t length = (size_t)(newline - (data + pos));
        const uint8_t *text = data + pos;
        pos += length + 1;
        if (length && text[length - 1] == '\r')
            length--;
        if (line == 1) {
            if (length != 3 || memcmp(text, "ply", 3) != 0)
                return mf__error_set(err, MF_ERROR_PARSE, "%s: line 1: not a PLY file (no 'ply' magic)", name);
            continue;
        }
        if (length >= 7 && memcmp(text, "comment", 7) == 0 && (length == 7 || mf__is_space(text[7])))
            continue;
        if (length >= 8 && memcmp(text, "obj_info", 8) == 0 && (length == 8 || mf__is_space(text[8])))
            continue;
        if (length >= sizeof buffer)
            return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: header line too long", name, line);
        if (memchr(text, '\0', length))
            return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: NUL byte in the header", name, line);
        memcpy(buffer, text, length);
        buffer[length] = '\0';
        size_t n = split_words(buffer, words, 6);
        if (n == 0)
            continue;
        if (n > 6)
            return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: too many words", name, line);
        mf_status status = MF_OK;
        if (strcmp(words[0], "end_header") == 0) {
            if (!have_format)
                return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: end_header before the format line", name,
                                     line);
            header->body_offset = pos;
            return check_header(header, name, err);
        } else if (strcmp(words[0], "format") == 0) {
            if (have_format)
                return mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: second format line", name, line);
            have_format = 1;
            status = parse_format_line(header, words, n, name, line, err);
        } else if (strcmp(words[0], "element") == 0) {
            status = parse_element_line(header, words, n, name, line, err);
        } else if (strcmp(words[0], "property") == 0) {
            status = parse_property_line(header, words, n, name, line, err);
        } else {
            status = mf__error_set(err, MF_ERROR_PARSE, "%s: line %d: unknown header keyword '%s'", name, line,
                                   words[0]);
        }
        if (status != MF_OK)
            return status;
    }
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
    if (type_is_integer(type) && out_integer) {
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
            status = ascii_number(r, prop->type, is_position, &value, type_is_integer(prop->type) ? &integer : NULL,
                                  "vertex", v);
            if (status != MF_OK)
                return status;
            if (type_is_integer(prop->type))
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
    mf_status status = parse_header(data, size, name, &header, err);
    if (status != MF_OK) {
        header_free(&header);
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
    header_free(&header);
    return status;
}

/* ---------------------------------------------------------------------
 * Writer
 * ------------------------------------------------------------------- */

static void store_u32(uint8_t *p, uint32_t v, int big_endian)
{
    for (int i = 0; i < 4; i++)
        p[big_endian ? 3 - i : i] = (uint8_t)(v >> (8 * i));
}

static void store_float(uint8_t *p, float f, int big_endian)
{
    uint32_t bits;
    memcpy(&bits, &f, 4);
    store_u32(p, bits, big_endian);
}

static void write_header(FILE *file, const mf_mesh *mesh, const char *encoding)
{
    fprintf(file, "ply\nformat %s 1.0\ncomment written by midframe %s\n", encoding, mf_version_string());
    fprintf(file, "element vertex %u\nproperty float x\nproperty float y\nproperty float z\n", mesh->vertex_count);
    if (mesh->colors)
        fputs("property uchar red\nproperty uchar green\nproperty uchar blue\n", file);
    /* A point cloud (no triangles) gets no face element at all. */
    if (mesh->triangle_count)
        fprintf(file, "element face %u\nproperty list uchar %s vertex_indices\n", mesh->triangle_count,
                mesh->vertex_count > INT32_MAX ? "uint" : "int");
    fputs("end_header\n", file);
}

static void write_binary_body(FILE *file, const mf_mesh *mesh, int big_endian)
{
    enum { CHUNK = 4096 };
    uint8_t buffer[CHUNK * 15];
    size_t used = 0;
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        const float *p = mesh->positions + 3 * (size_t)v;
        uint8_t *out = buffer + used;
        store_float(out, p[0], big_endian);
        store_float(out + 4, p[1], big_endian);
        store_float(out + 8, p[2], big_endian);
        used += 12;
        if (mesh->colors) {
            memcpy(buffer + used, mesh->colors + 3 * (size_t)v, 3);
            used += 3;
        }
        if (used > sizeof buffer - 15) {
            fwrite(buffer, 1, used, file);
            used = 0;
        }
    }
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        const uint32_t *tri = mesh->triangles + 3 * (size_t)t;
        uint8_t *out = buffer + used;
        out[0] = 3;
        store_u32(out + 1, tri[0], big_endian);
        store_u32(out + 5, tri[1], big_endian);
        store_u32(out + 9, tri[2], big_endian);
        used += 13;
        if (used > sizeof buffer - 15) {
            fwrite(buffer, 1, used, file);
            used = 0;
        }
    }
    if (used)
        fwrite(buffer, 1, used, file);
}

static void write_ascii_body(FILE *file, const mf_mesh *mesh)
{
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        const float *p = mesh->positions + 3 * (size_t)v;
        /* %.9g round-trips every float exactly. */
        if (mesh->colors) {
            const uint8_t *c = mesh->colors + 3 * (size_t)v;
            fprintf(file, "%.9g %.9g %.9g %u %u %u\n", p[0], p[1], p[2], c[0], c[1], c[2]);
        } else {
            fprintf(file, "%.9g %.9g %.9g\n", p[0], p[1], p[2]);
        }
    }
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        const uint32_t *tri = mesh->triangles + 3 * (size_t)t;
        fprintf(file, "3 %u %u %u\n", tri[0], tri[1], tri[2]);
    }
}

mf_status mf__ply_write(FILE *file, const mf_mesh *mesh, mf_mesh_format format, const char *name, mf_error *err)
{
    (void)name;
    (void)err;
    if (format == MF_MESH_FORMAT_PLY_ASCII) {
        write_header(file, mesh, "ascii");
        write_ascii_body(file, mesh);
    } else {
        int big_endian = format == MF_MESH_FORMAT_PLY_BIG_ENDIAN;
        write_header(file, mesh, big_endian ? "binary_big_endian" : "binary_little_endian");
        write_binary_body(file, mesh, big_endian);
    }
    return MF_OK;
}
