/* File helpers: whole-file reads and atomic (temporary name + rename)
 * writes. A temporary's name carries its writer (pid and a tag of the host),
 * so a later run can prove that a leftover temporary belongs to a process
 * that is gone, and remove it, without ever touching a live writer's. */
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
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

uint64_t mf__hash_bytes(const void *data, size_t size)
{
    const uint8_t *bytes = data;
    uint64_t hash = 14695981039346656037ull;
    for (size_t i = 0; i < size; i++)
        hash = (hash ^ bytes[i]) * 1099511628211ull;
    return hash;
}

/* The host name's hash: a fixed-length tag for temporary names. */
static uint64_t host_tag(void)
{
    char host[256] = "";
    if (gethostname(host, sizeof host - 1) != 0)
        host[0] = '\0';
    return mf__hash_bytes(host, strlen(host));
}

int mf__process_tag(char *out, size_t size)
{
    return snprintf(out, size, "%ld-%016llx", (long)getpid(), (unsigned long long)host_tag());
}

int mf__process_alive(long pid)
{
    return pid > 0 && (kill((pid_t)pid, 0) == 0 || errno != ESRCH);
}

int mf__writer_state(const char *tag, size_t length)
{
    /* "<pid>-<16 hex>" */
    size_t digits = strspn(tag, "0123456789");
    if (digits == 0 || digits > 18 || length != digits + 1 + 16 || tag[digits] != '-')
        return MF__WRITER_UNKNOWN;
    char hex[17];
    memcpy(hex, tag + digits + 1, 16);
    hex[16] = '\0';
    char *end;
    unsigned long long owner_host = strtoull(hex, &end, 16);
    if (*end != '\0' || strspn(hex, "0123456789abcdef") != 16)
        return MF__WRITER_UNKNOWN;
    if (owner_host != host_tag())
        return MF__WRITER_ELSEWHERE; /* its liveness cannot be checked from here */
    return mf__process_alive(strtol(tag, NULL, 10)) ? MF__WRITER_ALIVE : MF__WRITER_GONE;
}

int mf__temp_owner_gone(const char *name)
{
    /* ".<final name>.<pid>-<16 hex>.<6 mkstemp characters>" */
    size_t length = strlen(name);
    if (name[0] != '.' || length < 1 + 1 + 1 + 1 + 1 + 16 + 1 + 6 || name[length - 7] != '.')
        return 0;
    const char *tag_end = name + length - 7;
    const char *tag = tag_end - 17;
    while (tag > name + 1 && tag[-1] != '.')
        tag--;
    if (tag <= name + 2 || tag[-1] != '.')
        return 0;
    return mf__writer_state(tag, (size_t)(tag_end - tag)) == MF__WRITER_GONE;
}

mf_status mf__atomic_open(mf__atomic_file *af, const char *path, mf_error *err)
{
    memset(af, 0, sizeof *af);
    /* The rename would replace the node itself: a device (-o /dev/null as
     * root), a named pipe or a socket is never replaced by a regular file. */
    struct stat existing;
    if (lstat(path, &existing) == 0 && !S_ISREG(existing.st_mode) && !S_ISLNK(existing.st_mode))
        return mf__error_set(err, MF_ERROR_IO, "%s: exists and is not a regular file (a %s): it is not replaced",
                             path, S_ISDIR(existing.st_mode) ? "folder" : "device, pipe or socket");
    size_t length = strlen(path);
    char owner[64];
    mf__process_tag(owner, sizeof owner);
    size_t temp_size = length + strlen(owner) + 16;
    af->final_path = malloc(length + 1);
    af->temp_path = malloc(temp_size);
    if (!af->final_path || !af->temp_path) {
        mf__atomic_abort(af);
        return mf__error_set(err, MF_ERROR_NOMEM, "%s: out of memory", path);
    }
    memcpy(af->final_path, path, length + 1);
    /* A hidden name in the same folder keeps the rename atomic (same file system). */
    const char *slash = strrchr(path, '/');
    size_t dir_length = slash ? (size_t)(slash - path) + 1 : 0;
    memcpy(af->temp_path, path, dir_length);
    snprintf(af->temp_path + dir_length, temp_size - dir_length, ".%s.%s.XXXXXX", path + dir_length, owner);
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
