/* Shared pieces of the rig, labels and motion fuzz targets. */
#ifndef MF_FUZZ_JSON_H
#define MF_FUZZ_JSON_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "midframe.h"

static inline void fuzz_require(int condition, const char *what)
{
    if (!condition) {
        fprintf(stderr, "fuzz: broken promise: %s\n", what);
        abort();
    }
}

/* A failing read must say why, under the status it returned. */
static inline void fuzz_check_failure(mf_status status, const mf_error *err)
{
    fuzz_require(status > MF_OK && status <= MF_ERROR_INTERNAL, "a known status");
    fuzz_require(status != MF_ERROR_INTERNAL, "no internal error on any input");
    fuzz_require(err->status == status && err->message[0] != '\0', "a failure explains itself");
}

static inline void fuzz_check_rig(const mf_rig *rig)
{
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        for (int a = 0; a < 3; a++)
            fuzz_require(isfinite(rig->joints[j][a]), "finite joints");
    for (int e = 0; e < MF_END_COUNT; e++) {
        fuzz_require(rig->has_end[e] <= 1, "has_end is 0 or 1");
        for (int a = 0; a < 3 && rig->has_end[e]; a++)
            fuzz_require(isfinite(rig->ends[e][a]), "finite ends");
    }
}

#endif
