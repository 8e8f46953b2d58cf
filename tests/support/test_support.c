/* Shared helpers for the test programs: temporary folders, files, shared data. */
#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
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

void mf_test_copy_file(const char *from, const char *to)
{
    FILE *in = fopen(from, "rb");
    if (!in)
        fail_msg("cannot read %s: %s", from, strerror(errno));
    FILE *out = fopen(to, "wb");
    if (!out)
        fail_msg("cannot write %s: %s", to, strerror(errno));
    char buffer[65536];
    size_t n;
    while ((n = fread(buffer, 1, sizeof buffer, in)) > 0)
        if (fwrite(buffer, 1, n, out) != n)
            fail_msg("short write to %s", to);
    fclose(in);
    if (fclose(out) != 0)
        fail_msg("cannot close %s", to);
}

int mf_test_same_file(const char *a, const char *b)
{
    FILE *fa = fopen(a, "rb"), *fb = fopen(b, "rb");
    int same = fa && fb;
    while (same) {
        int ca = fgetc(fa), cb = fgetc(fb);
        same = ca == cb;
        if (ca == EOF || cb == EOF)
            break;
    }
    if (fa)
        fclose(fa);
    if (fb)
        fclose(fb);
    return same;
}

int mf_test_is_file(const char *path)
{
    struct stat info;
    return stat(path, &info) == 0 && S_ISREG(info.st_mode);
}

size_t mf_test_count_entries(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        fail_msg("cannot read the folder %s: %s", dir, strerror(errno));
    size_t count = 0;
    struct dirent *entry;
    while ((entry = readdir(d)) != NULL)
        count += strcmp(entry->d_name, ".") != 0 && strcmp(entry->d_name, "..") != 0;
    closedir(d);
    return count;
}

/* Every entry of a is in b with the same content (one direction). */
static int tree_contained(const char *a, const char *b)
{
    DIR *d = opendir(a);
    if (!d)
        return 0;
    int same = 1;
    struct dirent *entry;
    while (same && (entry = readdir(d)) != NULL) {
        if (strcmp(entry->d_name, ".") == 0 || strcmp(entry->d_name, "..") == 0)
            continue;
        char pa[2048], pb[2048];
        snprintf(pa, sizeof pa, "%s/%s", a, entry->d_name);
        snprintf(pb, sizeof pb, "%s/%s", b, entry->d_name);
        struct stat sa, sb;
        if (stat(pa, &sa) != 0 || stat(pb, &sb) != 0 || S_ISDIR(sa.st_mode) != S_ISDIR(sb.st_mode))
            same = 0;
        else if (S_ISDIR(sa.st_mode))
            same = mf_test_same_tree(pa, pb);
        else
            same = mf_test_same_file(pa, pb);
    }
    closedir(d);
    return same;
}

int mf_test_same_tree(const char *a, const char *b)
{
    return tree_contained(a, b) && mf_test_count_entries(a) == mf_test_count_entries(b);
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

void mf_test_check_refusal(mf_status status, const mf_mesh *mesh, const mf_error *err, const char *name, int round)
{
    if (mesh)
        fail_msg("round %d: a refused read returned a mesh", round);
    if (status != MF_ERROR_PARSE && status != MF_ERROR_LIMIT && status != MF_ERROR_INVALID)
        fail_msg("round %d: status %d (%s)", round, (int)status, err->message);
    size_t length = strlen(name);
    if (strncmp(err->message, name, length) != 0 || strncmp(err->message + length, ": ", 2) != 0)
        fail_msg("round %d: the message does not name the file: \"%s\"", round, err->message);
    if (strlen(err->message) <= length + 4)
        fail_msg("round %d: the message says nothing: \"%s\"", round, err->message);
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
