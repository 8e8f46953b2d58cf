/* Internal interface between the mesh file dispatcher (mesh_io.c) and the
 * format readers/writers (ply.c, obj.c, off.c), plus the bounded, locale-free
 * text scanning they share. Not part of the public API. */
#ifndef MF_MESH_FORMATS_H
#define MF_MESH_FORMATS_H

#include <stdint.h>
#include <stdio.h>

#include "base/internal.h"

/* Readers parse size bytes at data (not NUL-terminated; never read past
 * data + size). name appears in error messages. On success *out_mesh is a new
 * mesh owned by the caller and *out_format the exact format found. */
mf_status mf__ply_read(const uint8_t *data, size_t size, const char *name, mf_mesh **out_mesh,
                       mf_mesh_format *out_format, mf_error *err);
mf_status mf__obj_read(const uint8_t *data, size_t size, const char *name, mf_mesh **out_mesh,
                       mf_error *err);
mf_status mf__off_read(const uint8_t *data, size_t size, const char *name, mf_mesh **out_mesh,
                       mf_error *err);

/* Writers emit the whole file to an open stream; name is used in messages.
 * Stream errors are detected by the caller's mf__atomic_commit. */
mf_status mf__ply_write(FILE *file, const mf_mesh *mesh, mf_mesh_format format, const char *name,
                        mf_error *err);
mf_status mf__obj_write(FILE *file, const mf_mesh *mesh, const char *name, mf_error *err);
mf_status mf__off_write(FILE *file, const mf_mesh *mesh, const char *name, mf_error *err);

/* True for the ASCII white-space characters " \t\n\v\f\r". */
static inline int mf__is_space(int c)
{
    return c == ' ' || (c >= '\t' && c <= '\r');
}

/* Number scanners over [p, end). Each returns the position after the number,
 * or NULL when no number starts at p. They never look at or past end, never
 * depend on the locale and do not check what follows the number.
 * mf__scan_float/double round correctly (an exact fast path for short
 * decimals, strtof/strtod on a bounded copy otherwise); "nan"/"inf" are
 * accepted so that callers can reject them with a precise message. */
const char *mf__scan_float(const char *p, const char *end, float *out);
const char *mf__scan_double(const char *p, const char *end, double *out);
/* Decimal integer with optional sign; NULL also when it overflows int64. */
const char *mf__scan_int64(const char *p, const char *end, int64_t *out);

/* A colour channel from a 0..1 float: rounded to 0..255, NaN as 0. */
uint8_t mf__color_from_unit(double value);

/* Bytes from the start of the first line that is not blank or a '#' comment,
 * used to recognise formats by content. Returns size when there is none. */
size_t mf__skip_comment_lines(const uint8_t *data, size_t size);

#endif
