/* File helpers: whole-file reads and atomic (temporary name + rename) writes. */
#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "base/internal.h"

mf_status mf__file_read_all(const char *path, char **out_data, size_t *out_size, mf_error *err)
{
    return mf__file_read_capped(path, SIZE_MAX, "file", out_data, out_size, err);
}

mf_status mf__file_read_capped(const char *path, size_t max_bytes, const char *what, char **out_data,
                               size_t *out_size, mf_error *err)
{
    *out_data = NULL;
    *out_size = 0;
    /* Opened without blocking, so that a named pipe (or a device) is refused
     * by the type check below instead of waiting forever for a writer. */
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0)
        return mf__error_set(err, MF_ERROR_IO, "%s: cannot open: %s", path, strerror(errno));
    struct stat info;
    if (fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) {
        close(fd);
        return mf__error_set(err, MF_ERROR_IO, "%s: not a regular file", path);
    }
    FILE *file = fdopen(fd, "rb");
    if (!file) {
        close(fd);
        return mf__error_set(err, MF_ERROR_IO, "%s: cannot open: %s", path, strerror(errno));
    }
    mf_status status = MF_OK;
    char *data = NULL;
    size_t size = (size_t)info.st_size;
    if ((uintmax_t)info.st_size > (uintmax_t)max_bytes) {
        status = mf__error_set(err, MF_ERROR_LIMIT, "%s: %.1f MiB, above the limit of %.1f MiB for a %s", path,
                               (double)info.st_size / 1048576.0, (double)max_bytes / 1048576.0, what);
        goto cleanup;
    }
    data = malloc(size + 1);
    if (!data) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "%s: cannot allocate %zu bytes", path, size);
        goto cleanup;
    }
    size_t got = size ? fread(data, 1, size, file) : 0;
    if (got != size) {
        status = mf__error_set(err, MF_ERROR_IO, "%s: read failed at byte %zu", path, got);
        goto cleanup;
    }
    data[size] = '\0';
    *out_data = data;
    *out_size = size;
    data = NULL;
cleanup:
    free(data);
    fclose(file);
    return status;
}

mf_status mf__atomic_open(mf__atomic_file *af, const char *path, mf_error *err)
{
    memset(af, 0, sizeof *af);
    size_t length = strlen(path);
    af->final_path = malloc(length + 1);
    af->temp_path = malloc(length + 16);
    if (!af->final_path || !af->temp_path) {
        mf__atomic_abort(af);
        return mf__error_set(err, MF_ERROR_NOMEM, "%s: out of memory", path);
    }
    memcpy(af->final_path, path, length + 1);
    /* A hidden name in the same folder keeps the rename atomic (same file system). */
    const char *slash = strrchr(path, '/');
    size_t dir_length = slash ? (size_t)(slash - path) + 1 : 0;
    memcpy(af->temp_path, path, dir_length);
    snprintf(af->temp_path + dir_length, length + 16 - dir_length, ".%s.XXXXXX", path + dir_length);
    int fd = mkstemp(af->temp_path);
    if (fd < 0) {
        mf_status status = mf__error_set(err, MF_ERROR_IO, "%s: cannot create: %s", path, strerror(errno));
        free(af->temp_path);
        af->temp_path = NULL;
        mf__atomic_abort(af);
        return status;
    }
    fchmod(fd, 0644);
    af->file = fdopen(fd, "wb");
    if (!af->file) {
        close(fd);
        mf__atomic_abort(af);
        return mf__error_set(err, MF_ERROR_IO, "%s: cannot open for writing", path);
    }
    return MF_OK;
}

mf_status mf__atomic_commit(mf__atomic_file *af, mf_error *err)
{
    mf_status status = MF_OK;
    int failed = ferror(af->file);
    failed |= fflush(af->file) != 0;
    int saved_errno = errno;
    failed |= fclose(af->file) != 0;
    af->file = NULL;
    if (failed) {
        status = mf__error_set(err, MF_ERROR_IO, "%s: write failed: %s", af->final_path,
                               strerror(saved_errno ? saved_errno : EIO));
    } else if (rename(af->temp_path, af->final_path) != 0) {
        status = mf__error_set(err, MF_ERROR_IO, "%s: cannot rename into place: %s",
                               af->final_path, strerror(errno));
    } else {
        free(af->temp_path);
        af->temp_path = NULL;
    }
    mf__atomic_abort(af);
    return status;
}

void mf__atomic_abort(mf__atomic_file *af)
{
    if (af->file)
        fclose(af->file);
    if (af->temp_path)
        remove(af->temp_path);
    free(af->temp_path);
    free(af->final_path);
    memset(af, 0, sizeof *af);
}
