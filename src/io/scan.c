/* The bounded, locale-free text scanning shared by the mesh readers (ply.c,
 * ply_header.c, obj.c, off.c) and the format sniffing of mesh_io.c: decimal
 * numbers are scanned once, converted exactly by a fast path when the digits
 * and the power of ten are both exact in a double (Clinger 1990) and by
 * strtod/strtof on a bounded copy otherwise. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/scan.h"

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


size_t mf__utf8_bom_length(const void *data, size_t size)
{
    const uint8_t *b = data;
    return size >= 3 && b[0] == 0xEF && b[1] == 0xBB && b[2] == 0xBF ? 3 : 0;
}

void mf__escape_bytes(const char *p, size_t n, char *out, size_t size)
{
    size_t used = 0;
    for (size_t i = 0; i < n && used + 5 <= size; i++) {
        unsigned char c = (unsigned char)p[i];
        if (c == '"' || c == '\\') {
            out[used++] = '\\';
            out[used++] = (char)c;
        } else if (c >= 0x20 && c < 0x7F) {
            out[used++] = (char)c;
        } else {
            used += (size_t)snprintf(out + used, size - used, "\\x%02X", c);
        }
    }
    out[used] = '\0'; /* used + 5 <= size held before each byte */
}
