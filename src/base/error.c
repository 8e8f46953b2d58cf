/* Error reporting: mf_status values and the place-carrying mf_error message. */
#include <stdio.h>
#include <string.h>

#include <omp.h>

#include "base/internal.h"

const char *mf_status_string(mf_status status)
{
    switch (status) {
    case MF_OK: return "ok";
    case MF_ERROR_IO: return "i/o error";
    case MF_ERROR_PARSE: return "parse error";
    case MF_ERROR_NOMEM: return "out of memory";
    case MF_ERROR_INVALID: return "invalid input";
    case MF_ERROR_LIMIT: return "limit exceeded";
    case MF_ERROR_INTERRUPTED: return "interrupted";
    case MF_ERROR_INTERNAL: return "internal error";
    }
    return "unknown status";
}

const char *mf_version_string(void)
{
    return MF_VERSION_STRING;
}

mf_status mf__error_set(mf_error *err, mf_status status, const char *format, ...)
{
    if (err) {
        va_list args;
        va_start(args, format);
        err->status = status;
        vsnprintf(err->message, sizeof err->message, format, args);
        va_end(args);
    }
    return status;
}

int mf__thread_team(int threads)
{
    return threads > 0 ? threads : omp_get_max_threads();
}

int mf__mul_size(size_t a, size_t b, size_t *out)
{
    if (a != 0 && b > SIZE_MAX / a)
        return 1;
    *out = a * b;
    return 0;
}
