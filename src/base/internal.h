/* Internal helpers shared by the library's stages; not part of the public API. */
#ifndef MF_INTERNAL_H
#define MF_INTERNAL_H

#include <stdarg.h>
#include <stdio.h>

#include "midframe.h"

#if defined(__GNUC__)
#define MF_PRINTF(fmt, args) __attribute__((format(printf, fmt, args)))
#else
#define MF_PRINTF(fmt, args)
/* Grows the array *data of *capacity items of item_size bytes (doubling,
 * from 1024) until it holds needed items; *data may be NULL with capacity 0.
 * Returns 0, or 1 when out of memory or the size overflows (the array is
 * then unchanged). */
int mf__array_grow(void **data, size_t *capacity, size_t needed, size_t item_size);

#endif

/* Records status and a formatted message in err (when not NULL); returns status. */
mf_status mf__error_set(mf_error *err, mf_status status, const char *format, ...) MF_PRINTF(3, 4);

/* Reads a whole file into a malloc'd buffer with one extra NUL byte after it.
 * out_data: owned by the caller (free()). */
mf_status mf__file_read_all(const char *path, char **out_data, size_t *out_size, mf_error *err);

/* mf__file_read_all for a file of at most max_bytes: a larger one is refused
 * (MF_ERROR_LIMIT, naming what it should be and the limit) before anything
 * is allocated or read. */
mf_status mf__file_read_capped(const char *path, size_t max_bytes, const char *what, char **out_data,
                               size_t *out_size, mf_error *err);

/* A file written under a temporary name in the final folder and renamed into
 * place on commit, so an interrupted write never leaves a file that looks complete. */
typedef struct mf__atomic_file {
    FILE *file;
    char *final_path;
    char *temp_path;
} mf__atomic_file;

/* Opens the temporary file beside path for binary writing. */
mf_status mf__atomic_open(mf__atomic_file *af, const char *path, mf_error *err);

/* Flushes, closes and renames the temporary file to its final name.
 * On failure the temporary file is removed. Always releases af. */
mf_status mf__atomic_commit(mf__atomic_file *af, mf_error *err);

/* Closes and removes the temporary file; safe on a zeroed or released af. */
void mf__atomic_abort(mf__atomic_file *af);

/* 64-bit FNV-1a of size bytes: a fingerprint (host names, run identities),
 * not a defence against a chosen collision. */
uint64_t mf__hash_bytes(const void *data, size_t size);

/* This process's writer tag, "<pid>-<16 hex digits of the host name's hash>",
 * as the temporaries of mf__atomic_open carry it. Returns snprintf's length. */
int mf__process_tag(char *out, size_t size);

/* Non-zero unless no process with this pid exists on this host (a process
 * of another user counts as alive). */
int mf__process_alive(long pid);

/* A writer tag (length bytes, as mf__process_tag writes it): its process
 * ran on this host and is gone, runs on this host, ran on another host (whose
 * processes cannot be seen from here), or the text is no tag. */
enum { MF__WRITER_GONE = 0, MF__WRITER_ALIVE, MF__WRITER_ELSEWHERE, MF__WRITER_UNKNOWN };
int mf__writer_state(const char *tag, size_t length);

/* Non-zero when name is a temporary of mf__atomic_open whose writer ran on
 * this host and is gone; 0 for any other name, another host's temporary or
 * a live writer's. */
int mf__temp_owner_gone(const char *name);

/* The linear index of voxel (x, y, z) in a grid of dims[0] x dims[1] x
 * dims[2] voxels (or cells), x fastest: the one layout of every per-voxel
 * array. */
static inline size_t mf__voxel_index(const int32_t dims[3], size_t x, size_t y, size_t z)
{
    return x + (size_t)dims[0] * (y + (size_t)dims[1] * z);
}

/* The size of a parallel team asked for `threads` threads: threads when
 * positive, else the OpenMP default (omp_get_max_threads()). The library
 * passes it to num_threads clauses and never sets the process-wide count. */
int mf__thread_team(int threads);

/* Overflow-checked size arithmetic: returns 0 and sets *out on success. */
int mf__mul_size(size_t a, size_t b, size_t *out);

/* Grows the array *data of *capacity items of item_size bytes (doubling,
 * from 1024) until it holds needed items; *data may be NULL with capacity 0.
 * Returns 0, or 1 when out of memory or the size overflows (the array is
 * then unchanged). */
int mf__array_grow(void **data, size_t *capacity, size_t needed, size_t item_size);

#endif
