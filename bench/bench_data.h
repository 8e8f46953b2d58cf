/* Where the benchmarks find the shared test data (bench_track.c, bench_rig.c):
 * $MF_SHARED_DATA when set, else $MF_SHARED_DATA_DIR (the tests' variable),
 * else ../shared/data beside the repository. */
#ifndef MF_BENCH_DATA_H
#define MF_BENCH_DATA_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The default data folder; a static buffer, valid for the whole program. */
static inline const char *bench_default_data_dir(void)
{
    const char *names[2] = {"MF_SHARED_DATA", "MF_SHARED_DATA_DIR"};
    for (int i = 0; i < 2; i++) {
        const char *env = getenv(names[i]);
        if (env && *env)
            return env;
    }
    /* bench/bench_data.h -> <repository>/../shared/data */
    static char path[4096];
    snprintf(path, sizeof path, "%s", __FILE__);
    char *slash = strrchr(path, '/');
    if (!slash)
        return "../shared/data";
    *slash = '\0';
    strncat(path, "/../../shared/data", sizeof path - strlen(path) - 1);
    return path;
}

#endif
