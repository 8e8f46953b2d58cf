/* Tests for the OFF / COFF reader and writer (off.c). */
#include "test_support.h"

#include <stdlib.h>
#include <string.h>

static mf_status read_text(const char *text, const char *name, mf_mesh **out, mf_error *err)
{
    size_t size = strlen(text);
    char *copy = malloc(size + 1);
    memcpy(copy, text, size);
    mf_status status = mf_mesh_read_memory(copy, size, MF_MESH_FORMAT_AUTO, name, out, NULL, err);
    free(copy);
    return status;
}

static mf_mesh *read_ok(const char *text)
{
    mf_mesh *mesh = NULL;
    mf_error err = {0};
    if (read_text(text, "test.off", &mesh, &err) != MF_OK)
        fail_msg("%s", err.message);
    return mesh;
}

static void expect_failure(const char *text, mf_status status, const char *want)
{
    mf_mesh *mesh = NULL;
    mf_error err = {0};
    mf_status got = read_text(text, "bad.off", &mesh, &err);
    if (got == MF_OK)
        fail_msg("expected '%s' but the file was read", want);
    assert_null(mesh);
    if (!strstr(err.message, want) || strncmp(err.message, "bad.off: ", 9) != 0)
        fail_msg("expected '%s', got '%s'", want, err.message);
    assert_int_equal(got, status);
}

static void test_plain_off_with_comments_and_polygons(void **state)
{
    (void)state;
    mf_mesh *mesh = read_ok("# leading comment\nOFF\n# counts next\n5 2 0\n"
                            "0 0 0\n1 0 0\n1 1 0   # comment\n\n0 1 0\n0.5 0.5 1\n"
                            "4 0 1 2 3\n3 0 1 4 255 0 0\n");
    assert_int_equal(mesh->vertex_count, 5);
    assert_int_equal(mesh->triangle_count, 3);
    assert_null(mesh->colors);
    const uint32_t expected[9] = {0, 1, 2, 0, 2, 3, 0, 1, 4};
    assert_memory_equal(mesh->triangles, expected, sizeof expected);
    assert_true(mesh->positions[14] == 1.0f && mesh->positions[12] == 0.5f);
    mf_mesh_free(mesh);
}

static void test_counts_on_the_keyword_line(void **state)
{
    (void)state;
    mf_mesh *mesh = read_ok("OFF 3 1 3\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2");
    assert_int_equal(mesh->triangle_count, 1);
    mf_mesh_free(mesh);
}

static void test_coff_colour_variants(void **state)
{
    (void)state;
    const uint8_t expected[9] = {255, 0, 0, 0, 128, 0, 10, 20, 30};
    /* 0..255 integers, with alpha. */
    mf_mesh *mesh = read_ok("COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 128 0 255\n0 1 0 10 20 30 255\n3 0 1 2\n");
    assert_non_null(mesh->colors);
    assert_memory_equal(mesh->colors, expected, 9);
    mf_mesh_free(mesh);
    /* 0..255 without alpha. */
    mesh = read_ok("COFF\n3 1 0\n0 0 0 255 0 0\n1 0 0 0 128 0\n0 1 0 10 20 30\n3 0 1 2\n");
    assert_memory_equal(mesh->colors, expected, 9);
    mf_mesh_free(mesh);
    /* 0..1 floats, with and without alpha. */
    mesh = read_ok("COFF\n3 1 0\n0 0 0 1.0 0 0 1\n1 0 0 0 0.50196 0 1\n0 1 0 0.0392157 0.0784314 0.117647 1\n3 0 1 2\n");
    assert_memory_equal(mesh->colors, expected, 9);
    mf_mesh_free(mesh);
    mesh = read_ok("COFF\n3 1 0\n0 0 0 1 0 0\n1 0 0 0 0.50196 0\n0 1 0 0.0392157 0.0784314 0.117647\n3 0 1 2\n");
    assert_memory_equal(mesh->colors, expected, 9);
    mf_mesh_free(mesh);
}

static void test_point_cloud_off(void **state)
{
    (void)state;
    mf_mesh *mesh = read_ok("OFF\n2 0 0\n1 2 3\n4 5 6\n");
    assert_int_equal(mesh->vertex_count, 2);
    assert_int_equal(mesh->triangle_count, 0);
    mf_mesh_free(mesh);
}

static void test_malformed_files(void **state)
{
    (void)state;
    const mf_status P = MF_ERROR_PARSE;
    expect_failure("OFF\n", P, "the file ends before the vertex and face counts");
    expect_failure("OFF\n3\n", P, "line 2: expected the face count (found the end of the line)");
    expect_failure("OFF\n-3 1 0\n", P, "line 2: negative vertex count -3");
    expect_failure("OFF\n3 -1 0\n", P, "line 2: negative face count -1");
    expect_failure("OFF\nthree 1 0\n", P, "line 2: expected the vertex count, found 'three'");
    expect_failure("OFF\n3 2147483647 0\n0 0 0\n", P, "faces declared, more than the");
    expect_failure("OFF\n5000000000 1 0\n", MF_ERROR_LIMIT, "5000000000 vertices (at most 4294967295");
    expect_failure("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", P, "bad.off: line 6: face 0 has index 3 but the mesh has 3 vertices");
    expect_failure("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", P, "line 6: face 0 has index -1");
    expect_failure("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1     \n", P, "line 6: face 0 has 2 vertices (at least 3 needed)");
    expect_failure("OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", P, "line 4: vertex 1 has a non-finite y coordinate");
    expect_failure("OFF\n3 1 0\n0 0 0\n1 0    \n0 1 0\n3 0 1 2\n", P, "line 4: expected a vertex coordinate (found the end");
    expect_failure("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1    \n", P, "line 6: expected a vertex index (found the end");
    expect_failure("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n\n\n\n\n\n\n\n\n", P, "the file ends at face 1 of 2");
    expect_failure("OFF\n3 1 0\n0 0 0\n1 0 0\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n", P, "the file ends at vertex 2 of 3");
    expect_failure("COFF\n3 1 0\n0 0 0 1 0\n1 0 0 0 1 0\n0 1 0 0 0 1\n3 0 1 2\n", P,
                   "line 3: expected a colour value (COFF vertices are x y z r g b [a])");
    expect_failure("COFF\n3 1 0\n0 0 0 1 0 300\n1 0 0 0 1 0\n0 1 0 0 0 1\n3 0 1 2\n", P,
                   "line 3: vertex 0 has colour value 300 outside 0..255");
    /* OFFX is not OFF: with an .off hint the reader says so. */
    mf_mesh *mesh = NULL;
    mf_error err = {0};
    const char *text = "OFFX\n3 1 0\n";
    assert_int_equal(mf_mesh_read_memory(text, strlen(text), MF_MESH_FORMAT_OFF, "bad.off", &mesh, NULL, &err), P);
    assert_non_null(strstr(err.message, "bad.off: line 1: not an OFF file (expected OFF or COFF)"));
}

static void test_corruptions_never_crash(void **state)
{
    (void)state;
    const char *valid = "COFF\n4 3 0\n0 0 0 1 0 0 1\n1 0 0 0 1 0 1\n0 1 0 0 0 1 1\n1 1 1 1 1 1 1\n"
                        "3 0 1 2\n4 0 1 3 2\n3 3 2 1\n";
    size_t size = strlen(valid);
    uint32_t seed = 31337;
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
                copy[at] = "0123456789 -.#\nOFCe+\0"[(seed >> 16) % 21];
            }
        }
        mf_mesh *mesh = NULL;
        mf_error err;
        memset(&err, 0, sizeof err);
        mf_status status = mf_mesh_read_memory(copy, n, MF_MESH_FORMAT_OFF, "x.off", &mesh, NULL, &err);
        if (status == MF_OK) {
            accepted++;
            assert_true(mesh->vertex_count <= 4); /* a corrupted count may only shrink it */
            for (size_t i = 0; i < 3 * (size_t)mesh->triangle_count; i++)
                assert_true(mesh->triangles[i] < mesh->vertex_count);
        } else {
            refused++;
            mf_test_check_refusal(status, mesh, &err, "x.off", round);
        }
        mf_mesh_free(mesh);
        free(copy);
    }
    print_message("%d corruptions read, %d refused\n", accepted, refused);
    /* Every truncation below the last face and most byte changes are refused. */
    assert_true(refused > 2000 && accepted > 100);
}

static void test_writer_round_trip(void **state)
{
    (void)state;
    const char *dir = mf_test_make_tmpdir("off");
    const float lo[3] = {-0.123456789f, 1e-30f, -7.0f}, hi[3] = {3.14159274f, 2.0e20f, 0.1f};
    mf_mesh *box = mf_test_make_box(lo, hi);
    const char *path = mf_test_join(dir, "box.off");
    mf_error err = {0};
    assert_int_equal(mf_mesh_write(path, box, NULL, &err), MF_OK);
    mf_mesh *back = NULL;
    assert_int_equal(mf_mesh_read(path, &back, NULL, &err), MF_OK);
    assert_null(back->colors);
    assert_memory_equal(back->positions, box->positions, 24 * sizeof(float));
    assert_memory_equal(back->triangles, box->triangles, 36 * sizeof(uint32_t));
    mf_mesh_free(back);
    mf_mesh_free(box);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_plain_off_with_comments_and_polygons),
        cmocka_unit_test(test_counts_on_the_keyword_line),
        cmocka_unit_test(test_coff_colour_variants),
        cmocka_unit_test(test_point_cloud_off),
        cmocka_unit_test(test_malformed_files),
        cmocka_unit_test(test_corruptions_never_crash),
        cmocka_unit_test(test_writer_round_trip),
    };
    return MF_TEST_RUN(tests);
}
