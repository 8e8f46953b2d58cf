/* Replays the fuzzing seed corpus, tests/corpus/<kind>/, through the
 * matching reader, with or without clang: every file must be read without a
 * crash (the sanitizer build catches memory errors), a file named ok-* must
 * be accepted and keep the reader's promises, and a file named broken-* must
 * be refused with a status and a message naming it -- never a silent
 * success. Reading from memory and from the path must agree. Every crash or
 * hang the fuzzers find is added here as a file, so it stays fixed. */
#include "test_support.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef enum corpus_kind { KIND_PLY, KIND_OBJ, KIND_OFF, KIND_RIG, KIND_LABELS, KIND_MOTION } corpus_kind;

static const char *const kind_folder[] = {"ply", "obj", "off", "rig", "labels", "motion"};

static int compare_names(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The file names of a corpus folder, sorted; returns the count. */
static size_t list_folder(const char *dir, char ***out_names)
{
    DIR *d = opendir(dir);
    if (!d)
        fail_msg("cannot open the corpus folder %s", dir);
    char **names = NULL;
    size_t count = 0;
    struct dirent *entry;
    while ((entry = readdir(d)) != NULL) {
        if (entry->d_name[0] == '.')
            continue;
        names = realloc(names, (count + 1) * sizeof *names);
        assert_non_null(names);
        names[count] = strdup(entry->d_name);
        assert_non_null(names[count]);
        count++;
    }
    closedir(d);
    qsort(names, count, sizeof *names, compare_names);
    *out_names = names;
    return count;
}

static char *read_whole(const char *path, size_t *out_size)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        fail_msg("cannot read %s", path);
    char *data = NULL;
    size_t size = 0, capacity = 0;
    for (;;) {
        if (size == capacity) {
            capacity = capacity ? 2 * capacity : 4096;
            data = realloc(data, capacity);
            assert_non_null(data);
        }
        size_t got = fread(data + size, 1, capacity - size, f);
        size += got;
        if (got == 0)
            break;
    }
    fclose(f);
    *out_size = size;
    return data;
}

static void check_mesh(const char *name, const mf_mesh *mesh)
{
    for (size_t i = 0; i < 3 * (size_t)mesh->vertex_count; i++)
        if (!isfinite(mesh->positions[i]))
            fail_msg("%s: a non-finite position was accepted", name);
    for (size_t i = 0; i < 3 * (size_t)mesh->triangle_count; i++)
        if (mesh->triangles[i] >= mesh->vertex_count)
            fail_msg("%s: index %u out of range (%u vertices)", name, mesh->triangles[i], mesh->vertex_count);
}

static void check_rig(const char *name, const mf_rig *rig)
{
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        for (int a = 0; a < 3; a++)
            if (!isfinite(rig->joints[j][a]))
                fail_msg("%s: joint %s is not finite", name, mf_joint_name(j));
}

/* Reads one corpus file from memory and from its path; returns the status. */
static mf_status read_corpus_file(corpus_kind kind, const char *path, const char *name, mf_error *err)
{
    size_t size = 0;
    char *data = read_whole(path, &size);
    mf_status status = MF_OK, path_status = MF_OK;
    mf_error path_err;
    switch (kind) {
    case KIND_PLY:
    case KIND_OBJ:
    case KIND_OFF: {
        static const mf_mesh_format formats[] = {MF_MESH_FORMAT_PLY, MF_MESH_FORMAT_OBJ, MF_MESH_FORMAT_OFF};
        mf_mesh *mesh = NULL, *again = NULL;
        status = mf_mesh_read_memory(data, size, formats[kind], path, &mesh, NULL, err);
        if (status == MF_OK)
            check_mesh(name, mesh);
        else
            assert_null(mesh);
        path_status = mf_mesh_read(path, &again, NULL, &path_err);
        if (status == MF_OK && path_status == MF_OK) {
            assert_int_equal(mesh->vertex_count, again->vertex_count);
            assert_int_equal(mesh->triangle_count, again->triangle_count);
        }
        mf_mesh_free(mesh);
        mf_mesh_free(again);
        break;
    }
    case KIND_RIG: {
        mf_rig rig, again;
        status = mf_rig_read_memory(data, size, path, &rig, err);
        if (status == MF_OK)
            check_rig(name, &rig);
        path_status = mf_rig_read(path, &again, &path_err);
        if (status == MF_OK && path_status == MF_OK)
            assert_memory_equal(&rig, &again, sizeof rig);
        break;
    }
    case KIND_LABELS: {
        uint8_t *labels = NULL, *again = NULL;
        size_t count = 0, again_count = 0;
        status = mf_labels_read_memory(data, size, path, &labels, &count, err);
        for (size_t i = 0; status == MF_OK && i < count; i++)
            assert_true(labels[i] < MF_SEGMENT_COUNT);
        path_status = mf_labels_read(path, &again, &again_count, &path_err);
        if (status == MF_OK && path_status == MF_OK) {
            assert_int_equal(count, again_count);
            assert_memory_equal(labels, again, count);
        }
        free(labels);
        free(again);
        break;
    }
    case KIND_MOTION: {
        mf_motion *motion = NULL, *again = NULL;
        status = mf_motion_read_memory(data, size, path, &motion, err);
        for (size_t i = 0; status == MF_OK && i < motion->frame_count; i++) {
            check_rig(name, &motion->frames[i].posed);
            assert_true(isfinite(motion->frames[i].time));
        }
        path_status = mf_motion_read(path, &again, &path_err);
        if (status == MF_OK && path_status == MF_OK)
            assert_int_equal(motion->frame_count, again->frame_count);
        mf_motion_free(motion);
        mf_motion_free(again);
        break;
    }
    }
    free(data);
    if (path_status != status)
        fail_msg("%s: read from memory gives \"%s\" but from the path \"%s\" (%s)", name, mf_status_string(status),
                 mf_status_string(path_status), path_status != MF_OK ? path_err.message : err->message);
    return status;
}

static int starts_with(const char *text, const char *prefix)
{
    return strncmp(text, prefix, strlen(prefix)) == 0;
}

static void replay_kind(corpus_kind kind)
{
    char dir[2048];
    snprintf(dir, sizeof dir, "%s/tests/corpus/%s", MF_TEST_SOURCE_DIR, kind_folder[kind]);
    char **names = NULL;
    size_t count = list_folder(dir, &names);
    size_t ok = 0, broken = 0;
    for (size_t i = 0; i < count; i++) {
        const char *name = names[i];
        const char *path = mf_test_join(dir, name);
        mf_error err;
        memset(&err, 0, sizeof err);
        mf_status status = read_corpus_file(kind, path, name, &err);
        if (starts_with(name, "ok-")) {
            if (status != MF_OK)
                fail_msg("%s/%s: refused: %s", kind_folder[kind], name, err.message);
            ok++;
        } else if (starts_with(name, "broken-")) {
            if (status == MF_OK)
                fail_msg("%s/%s: a broken file was accepted", kind_folder[kind], name);
            if (status == MF_ERROR_INTERNAL || err.status != status || !strstr(err.message, name))
                fail_msg("%s/%s: status %s, message \"%s\" (expected a failure naming the file)", kind_folder[kind],
                         name, mf_status_string(status), err.message);
            broken++;
        } else {
            fail_msg("%s/%s: corpus files are named ok-* or broken-*", kind_folder[kind], name);
        }
        free(names[i]);
    }
    free(names);
    print_message("%s: %zu accepted, %zu refused as they should be\n", kind_folder[kind], ok, broken);
    assert_true(ok >= 2 && broken >= 2);
}

static void test_corpus_ply(void **state)
{
    (void)state;
    replay_kind(KIND_PLY);
}

static void test_corpus_obj(void **state)
{
    (void)state;
    replay_kind(KIND_OBJ);
}

static void test_corpus_off(void **state)
{
    (void)state;
    replay_kind(KIND_OFF);
}

static void test_corpus_rig(void **state)
{
    (void)state;
    replay_kind(KIND_RIG);
}

static void test_corpus_labels(void **state)
{
    (void)state;
    replay_kind(KIND_LABELS);
}

static void test_corpus_motion(void **state)
{
    (void)state;
    replay_kind(KIND_MOTION);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_corpus_ply),    cmocka_unit_test(test_corpus_obj),
        cmocka_unit_test(test_corpus_off),    cmocka_unit_test(test_corpus_rig),
        cmocka_unit_test(test_corpus_labels), cmocka_unit_test(test_corpus_motion),
    };
    return MF_TEST_RUN(tests);
}
