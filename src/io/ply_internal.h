/* The PLY header (Stanford polygon file format, Greg Turk 1994) as parsed by
 * ply_header.c for the body reader in ply.c. Internal to the library. */
#ifndef MF_PLY_INTERNAL_H
#define MF_PLY_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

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

/* True for the integer scalar types. */
int mf__ply_type_is_integer(ply_type type);

/* Parses the header at the start of data (size bytes, not NUL-terminated);
 * name appears in error messages. On success free with mf__ply_header_free. */
mf_status mf__ply_parse_header(const uint8_t *data, size_t size, const char *name, ply_header *header,
                               mf_error *err);

/* Frees the header's elements and zeroes it. */
void mf__ply_header_free(ply_header *header);

#endif
