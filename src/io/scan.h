/* Bounded, locale-free text scanning (scan.c) for the mesh readers and the
 * format sniffing of mesh_io.c. Not part of the public API. */
#ifndef MF_SCAN_H
#define MF_SCAN_H

#include <stddef.h>
#include <stdint.h>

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

/* 3 when data starts with a UTF-8 byte order mark (EF BB BF), else 0: every
 * text reader (mesh formats, labels, JSON) skips it, as editors on Windows
 * write one. */
size_t mf__utf8_bom_length(const void *data, size_t size);

/* n bytes at p as a C-like string for messages: printable ASCII as is, '"'
 * and '\\' escaped, every other byte as \xHH (a BOM or binary junk shows).
 * out: size bytes, always NUL-terminated (cut short when full). */
void mf__escape_bytes(const char *p, size_t n, char *out, size_t size);

#endif
