/* The PLY header (Stanford polygon file format, Greg Turk 1994): format
 * line, elements and their properties, with the roles the reader (ply.c)
 * gives to the vertex and face properties it keeps. */
#include <inttypes.h>
#include <stdlib.h>
#include <string.h>

#include "io/ply_internal.h"

void mf__ply_header_free(ply_header *header)
{
    for (size_t i = 0; i < header->element_count; i++)
        free(header->elements[i].properties);
    free(header->elements);
    memset(header, 0, sizeof *header);
}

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

int mf__ply_type_is_integer(ply_type type)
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
        if (!mf__ply_type_is_integer(property.count_type))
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
        if (!mf__ply_type_is_integer(property.type))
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

mf_status mf__ply_parse_header(const uint8_t *data, size_t size, const char *name, ply_header *header, mf_error *err)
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
