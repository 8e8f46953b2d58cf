/* Tests for the OBJ reader and writer (obj.c). */
#include "test_support.h"

#include <stdlib.h>
#include <string.h>

static mf_mesh *read_text(const char *text)
{
    mf_mesh *mesh = NULL;
    mf_error err = {0};
    /* An exact-size copy: the reader must not rely on a terminating NUL. */
    size_t size = strlen(text);
    char *copy = malloc(size + 1);
    memcpy(copy, text, size);
    mf_status status = mf_mesh_read_memory(copy, size, MF_MESH_FORMAT_OBJ, "test.obj", &mesh, NULL, &err);
    free(copy);
    if (status != MF_OK)
        fail_msg("%s", err.message);
    return mesh;
}

static void expect_failure(const char *text, mf_status status, const char *want)
{
    mf_mesh *mesh = NULL;
    mf_error err = {0};
    size_t size = strlen(text);
    char *copy = malloc(size + 1);
    memcpy(copy, text, size);
    mf_status got = mf_mesh_read_memory(copy, size, MF_MESH_FORMAT_OBJ, "bad.obj", &mesh, NULL, &err);
    free(copy);
    if (got == MF_OK)
        fail_msg("expected '%s' but the file was read", want);
    assert_null(mesh);
    if (!strstr(err.message, want) || strncmp(err.message, "bad.obj: ", 9) != 0)
        fail_msg("expected '%s', got '%s'", want, err.message);
    assert_int_equal(got, status);
}

static void test_corner_forms_and_negative_indices(void **state)
{
    (void)state;
    mf_mesh *mesh = read_text("# a comment\n"
                              "mtllib scene.mtl\n"
                              "o thing\n"
                              "v 0 0 0\n"
                              "v 1 0 0\n"
                              "v 1 1 0   # trailing comment\n"
                              "vt 0 0\nvt 1 0\nvt 1 1\n"
                              "vn 0 0 1\n"
                              "g group\nusemtl red\ns off\n"
                              "f 1 2 3\n"
                              "f 1/1 2/2 3/3\n"
                              "f 1//1 2//1 3//1\n"
                              "f 1/1/1 2/2/1 3/3/1\n"
                              "v 0 1 0\n"
                              "f -4 -2 -1\n"
                              "l 1 2\n"
                              "p 1\n");
    assert_int_equal(mesh->vertex_count, 4);
    assert_int_equal(mesh->triangle_count, 5);
    assert_null(mesh->colors);
    for (int t = 0; t < 4; t++) {
        assert_int_equal(mesh->triangles[3 * t], 0);
        assert_int_equal(mesh->triangles[3 * t + 1], 1);
        assert_int_equal(mesh->triangles[3 * t + 2], 2);
    }
    const uint32_t last[3] = {0, 2, 3};
    assert_memory_equal(mesh->triangles + 12, last, sizeof last);
    assert_true(mesh->positions[3 * 2 + 1] == 1.0f);
    mf_mesh_free(mesh);
}

static void test_polygons_are_fan_triangulated(void **state)
{
    (void)state;
    mf_mesh *mesh = read_text("v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\nf 1 2 3 4 5\nf 5 4 3 2\n");
    assert_int_equal(mesh->triangle_count, 5);
    const uint32_t expected[15] = {0, 1, 2, 0, 2, 3, 0, 3, 4, 4, 3, 2, 4, 2, 1};
    assert_memory_equal(mesh->triangles, expected, sizeof expected);
    mf_mesh_free(mesh);
}

static void test_vertex_colours_and_w(void **state)
{
    (void)state;
    mf_mesh *mesh = read_text("v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0.5 0.25 0.0392157\nf 1 2 3\n");
    assert_non_null(mesh->colors);
    const uint8_t expected[9] = {255, 0, 0, 0, 255, 0, 128, 64, 10};
    assert_memory_equal(mesh->colors, expected, sizeof expected);
    mf_mesh_free(mesh);
    /* Colours only when every vertex has them; a 4th number is w. */
    mesh = read_text("v 0 0 0 1 0 0\nv 1 0 0 1\nv 0 1 0\nf 1 2 3\n");
    assert_null(mesh->colors);
    assert_true(mesh->positions[3] == 1.0f);
    mf_mesh_free(mesh);
}

static void test_crlf_and_missing_final_newline(void **state)
{
    (void)state;
    mf_mesh *mesh = read_text("v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3");
    assert_int_equal(mesh->triangle_count, 1);
    assert_int_equal(mesh->triangles[2], 2);
    mf_mesh_free(mesh);
}

static void test_malformed_files(void **state)
{
    (void)state;
    const mf_status P = MF_ERROR_PARSE;
    expect_failure("v 0 0 0\n", P, "bad.obj: no faces");
    expect_failure("# nothing\n", P, "no faces");
    expect_failure("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", P, "line 4: face 0 has index 4 but the mesh has 3 vertices");
    expect_failure("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 0 1 2\n", P, "line 5: face 1 has index 0 (OBJ counts from 1)");
    expect_failure("v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n", P,
                   "line 3: face 0 has relative index -3 but only 2 vertices precede it");
    expect_failure("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\nf 1 2 3\n", P, "line 4: face 0 has 2 vertices (at least 3 needed)");
    expect_failure("v 0 0 0\nv 1 x 0\nv 0 1 0\nf 1 2 3\n", P, "line 2: expected a vertex coordinate, found 'x'");
    expect_failure("v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", P, "line 1: expected a vertex coordinate (found the end of the line)");
    expect_failure("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", P, "line 2: vertex 1 has a non-finite y coordinate");
    expect_failure("v 0 0 0\nv 1 0 inf\nv 0 1 0\nf 1 2 3\n", P, "line 2: vertex 1 has a non-finite z coordinate");
    expect_failure("v 0 0 0\nv 1 0 1e40\nv 0 1 0\nf 1 2 3\n", P, "non-finite z coordinate");
    expect_failure("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 a\n", P, "line 4: expected a vertex index, found 'a'");
    expect_failure("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3x\n", P, "line 4: expected a face corner like 7, 7/2, 7//3 or 7/2/3");
    expect_failure("v 0 0 0\nv 1 0 0\nv 0 1 0 0.5 q 1\nf 1 2 3\n", P, "line 3: expected a number, found 'q'");
    expect_failure("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n", P, "expected a vertex index");
}

static void test_corruptions_never_crash(void **state)
{
    (void)state;
    const char *valid = "v 0.5 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nv 1 1 1 1 1 1\nf 1/1 2/2 3/3\nf -1 -2 -3\n"
                        "f 1//2 3//2 4//2 2//2\n";
    size_t size = strlen(valid);
    uint32_t seed = 4242;
    int accepted = 0, refused = 0;
    for (int round = 0; round < 4000; round++) {
        char *copy = malloc(size);
        memcpy(copy, valid, size);
        size_t n = size;
        if (round % 5 == 0) {
            n = (size_t)round / 5 % size;
        } else {
            for (int k = 0; k < 1 + round % 3; k++) {
                seed = seed * 1664525u + 1013904223u;
                size_t at = (seed >> 8) % size;
                seed = seed * 1664525u + 1013904223u;
                copy[at] = "0123456789 -/.#\nvfe+x\0"[(seed >> 16) % 22];
            }
        }
        mf_mesh *mesh = NULL;
        mf_error err;
        memset(&err, 0, sizeof err);
        mf_status status = mf_mesh_read_memory(copy, n, MF_MESH_FORMAT_OBJ, "x.obj", &mesh, NULL, &err);
        if (status == MF_OK) {
            accepted++;
            assert_true(mesh->triangle_count > 0);
            for (size_t i = 0; i < 3 * (size_t)mesh->triangle_count; i++)
                assert_true(mesh->triangles[i] < mesh->vertex_count);
        } else {
            refused++;
            mf_test_check_refusal(status, mesh, &err, "x.obj", round);
        }
        mf_mesh_free(mesh);
        free(copy);
    }
    print_message("%d corruptions read, %d refused\n", accepted, refused);
    /* Every truncation below the last face and most byte changes are refused. */
    assert_true(refused > 2000 && accepted > 100);
}

static void test_writer_round_trip_with_colours(void **state)
{
    (void)state;
    const char *dir = mf_test_make_tmpdir("obj");
    const float lo[3] = {-0.1f, 0.2f, -3.3f}, hi[3] = {1e-7f, 12345.678f, 3.3f};
    mf_mesh *box = mf_test_make_box(lo, hi);
    mf_mesh *colored = NULL;
    assert_int_equal(mf_mesh_create(8, 12, 1, &colored, NULL), MF_OK);
    memcpy(colored->positions, box->positions, 24 * sizeof(float));
    memcpy(colored->triangles, box->triangles, 36 * sizeof(uint32_t));
    for (int i = 0; i < 24; i++)
        colored->colors[i] = (uint8_t)(i * 11);
    colored->colors[0] = 255;
    colored->colors[1] = 1;
    const char *path = mf_test_join(dir, "box.obj");
    mf_error err = {0};
    assert_int_equal(mf_mesh_write(path, colored, NULL, &err), MF_OK);
    mf_mesh *back = NULL;
    mf_mesh_format format;
    assert_int_equal(mf_mesh_read(path, &back, &format, &err), MF_OK);
    assert_int_equal(format, MF_MESH_FORMAT_OBJ);
    assert_memory_equal(back->positions, colored->positions, 24 * sizeof(float));
    assert_memory_equal(back->colors, colored->colors, 24);
    assert_memory_equal(back->triangles, colored->triangles, 36 * sizeof(uint32_t));
    mf_mesh_free(back);
    mf_mesh_free(colored);
    mf_mesh_free(box);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_corner_forms_and_negative_indices),
        cmocka_unit_test(test_polygons_are_fan_triangulated),
        cmocka_unit_test(test_vertex_colours_and_w),
        cmocka_unit_test(test_crlf_and_missing_final_newline),
        cmocka_unit_test(test_malformed_files),
        cmocka_unit_test(test_corruptions_never_crash),
        cmocka_unit_test(test_writer_round_trip_with_colours),
    };
    return MF_TEST_RUN(tests);
}
