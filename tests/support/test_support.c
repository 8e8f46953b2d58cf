/* Shared helpers for the test programs: temporary folders, files, the CLI, shared data. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "test_support.h"

const char *mf_test_make_tmpdir(const char *tag)
{
    static char path[1024];
    const char *base = getenv("MF_TEST_TMP");
    if (!base || !*base)
        base = "/tmp";
    mkdir(base, 0755);
    snprintf(path, sizeof path, "%s/%s-%ld-XXXXXX", base, tag, (long)getpid());
    if (!mkdtemp(path))
        fail_msg("mkdtemp %s: %s", path, strerror(errno));
    return path;
}

const char *mf_test_join(const char *dir, const char *name)
{
    static char slots[4][1024];
    static int next = 0;
    char *out = slots[next];
    next = (next + 1) % 4;
    snprintf(out, sizeof slots[0], "%s/%s", dir, name);
    return out;
}

void mf_test_write_file(const char *path, const void *data, size_t size)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        fail_msg("cannot write %s: %s", path, strerror(errno));
    if (size && fwrite(data, 1, size, f) != size)
        fail_msg("short write to %s", path);
    fclose(f);
}

void mf_test_write_text(const char *path, const char *text)
{
    mf_test_write_file(path, text, strlen(text));
}

int mf_test_system(const char *format, ...)
{
    char command[8192];
    va_list args;
    va_start(args, format);
    vsnprintf(command, sizeof command, format, args);
    va_end(args);
    int status = system(command);
    if (status == -1 || !WIFEXITED(status))
        return -1;
    return WEXITSTATUS(status);
}

const char *mf_test_cli(void)
{
    return MF_CLI_PATH;
}

const char *mf_test_shared_dir(void)
{
    const char *dir = getenv("MF_SHARED_DATA_DIR");
    return dir && *dir ? dir : MF_SHARED_DATA_DIR;
}

const char *mf_test_shared(const char *relative)
{
    static char path[2048];
    snprintf(path, sizeof path, "%s/%s", mf_test_shared_dir(), relative);
    struct stat info;
    return stat(path, &info) == 0 ? path : NULL;
}

/* Tests run one after another in one process: a plain counter is enough. */
static int skipped_tests = 0;

void mf_test_note_skip(const char *what)
{
    const char *required = getenv("MF_REQUIRE_SHARED_DATA");
    if (required && strcmp(required, "1") == 0)
        fail_msg("MF_REQUIRE_SHARED_DATA=1 but %s does not hold (is %s there?)", what, mf_test_shared_dir());
    print_message("skipped: %s\n", what);
    skipped_tests++;
}

int mf_test_exit_status(int failed)
{
    if (failed)
        return 1; /* not the count: 77 failures must not read as a skip */
    return skipped_tests ? MF_TEST_SKIP_CODE : 0;
}

mf_mesh *mf_test_make_box(const float min[3], const float max[3])
{
    static const uint32_t faces[12][3] = {
        {0, 2, 1}, {0, 3, 2}, /* z = min, facing -z */
        {4, 5, 6}, {4, 6, 7}, /* z = max, facing +z */
        {0, 1, 5}, {0, 5, 4}, /* y = min */
        {3, 7, 6}, {3, 6, 2}, /* y = max */
        {0, 4, 7}, {0, 7, 3}, /* x = min */
        {1, 2, 6}, {1, 6, 5}, /* x = max */
    };
    mf_mesh *mesh = NULL;
    if (mf_mesh_create(8, 12, 0, &mesh, NULL) != MF_OK)
        fail_msg("mf_mesh_create failed");
    for (int v = 0; v < 8; v++) {
        mesh->positions[3 * v + 0] = (v & 1) ^ ((v >> 1) & 1) ? max[0] : min[0];
        mesh->positions[3 * v + 1] = (v & 2) ? max[1] : min[1];
        mesh->positions[3 * v + 2] = (v & 4) ? max[2] : min[2];
    }
    memcpy(mesh->triangles, faces, sizeof faces);
    return mesh;
}
