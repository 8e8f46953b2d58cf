/* Scratch folders of the benchmarks that run `midframe run` end to end
 * (bench_pop.c, bench_run.c). */
#ifndef MF_BENCH_FOLDER_H
#define MF_BENCH_FOLDER_H

#include <dirent.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

/* Removes a flat folder (its files, then itself); quietly does nothing when
 * it is not there. */
static inline void bench_remove_folder(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return;
    struct dirent *entry;
    while ((entry = readdir(d)) != NULL) {
        if (strcmp(entry->d_name, ".") == 0 || strcmp(entry->d_name, "..") == 0)
            continue;
        char path[4096];
        if (snprintf(path, sizeof path, "%s/%s", dir, entry->d_name) < (int)sizeof path)
            remove(path);
    }
    closedir(d);
    rmdir(dir);
}

#endif
