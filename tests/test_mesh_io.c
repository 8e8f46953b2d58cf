/* Tests for mesh file dispatch (mesh_io.c): round trips between every pair of
 * formats, format detection, atomic writes and the shared CesiumMan frames
 * (the `info` and `convert` commands: tests/cli/info_convert.sh). */
#include "test_support.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "io/mesh_formats.h"
#include "io/scan.h"

static const mf_mesh_format all_formats[] = {MF_MESH_FORMAT_PLY, MF_MESH_FORMAT_PLY_ASCII,
                                             MF_MESH_FORMAT_PLY_BIG_ENDIAN, MF_MESH_FORMAT_OBJ, MF_MESH_FORMAT_OFF};
static const char *const format_files[] = {"m.ply", "m_ascii.ply", "m_be.ply", "m.obj", "m.off"};
enum { FORMAT_COUNT = 5 };

/* A closed, coloured mesh with awkward coordinates: a box whose corners are
 * perturbed to random float bit patterns of moderate size. */
static mf_mesh *make_test_mesh(int with_colors, uint32_t seed)
{
    const float lo[3] = {-1, -2, -3}, hi[3] = {1, 2, 3};
    mf_mesh *box = mf_test_make_box(lo, hi);
    mf_mesh *mesh = NULL;
    assert_int_equal(mf_mesh_create(8, 12, with_colors, &mesh, NULL), MF_OK);
    for (int i = 0; i < 24; i++) {
        seed = seed * 1664525u + 1013904223u;
        mesh->positions[i] = box->positions[i] * (1.0f + (float)(seed >> 8) / 16777216.0f * 1e-3f) +
                             (float)((int)(seed % 1000) - 500) * 1.234567e-9f;
        if (with_colors)
            mesh->colors[i] = (uint8_t)(seed >> 24);
    }
    memcpy(mesh->triangles, box->triangles, 36 * sizeof(uint32_t));
    mf_mesh_free(box);
    return mesh;
}

static void assert_same_mesh(const mf_mesh *a, const mf_mesh *b, const char *what)
{
    if (a->vertex_count != b->vertex_count || a->triangle_count != b->triangle_count)
        fail_msg("%s: sizes differ", what);
    if (memcmp(a->positions, b->positions, 3 * (size_t)a->vertex_count * sizeof(float)) != 0)
        fail_msg("%s: positions differ", what);
    if (memcmp(a->triangles, b->triangles, 3 * (size_t)a->triangle_count * sizeof(uint32_t)) != 0)
        fail_msg("%s: triangles differ", what);
    if ((a->colors == NULL) != (b->colors == NULL))
        fail_msg("%s: colours present in one only", what);
    if (a->colors && memcmp(a->colors, b->colors, 3 * (size_t)a->vertex_count) != 0)
        fail_msg("%s: colours differ", what);
}

static mf_mesh *write_and_read(const char *dir, const mf_mesh *mesh, int format_index)
{
    const char *path = mf_test_join(dir, format_files[format_index]);
    mf_mesh_write_options options = {all_formats[format_index]};
    mf_error err = {0};
    if (mf_mesh_write(path, mesh, &options, &err) != MF_OK)
        fail_msg("%s", err.message);
    mf_mesh *back = NULL;
    mf_mesh_format found = MF_MESH_FORMAT_AUTO;
    if (mf_mesh_read(path, &back, &found, &err) != MF_OK)
        fail_msg("%s", err.message);
    if (found != all_formats[format_index])
        fail_msg("%s read as %s", path, mf_mesh_format_name(found));
    return back;
}

static void test_every_format_pair_round_trips(void **state)
{
    (void)state;
    const char *dir = mf_test_make_tmpdir("io_pairs");
    for (int colors = 0; colors <= 1; colors++) {
        mf_mesh *mesh = make_test_mesh(colors, 7u + (uint32_t)colors);
        for (int from = 0; from < FORMAT_COUNT; from++) {
            mf_mesh *first = write_and_read(dir, mesh, from);
            for (int to = 0; to < FORMAT_COUNT; to++) {
                mf_mesh *second = write_and_read(dir, first, to);
                char what[128];
                snprintf(what, sizeof what, "%s -> %s (%s colours)", mf_mesh_format_name(all_formats[from]),
                         mf_mesh_format_name(all_formats[to]), colors ? "with" : "without");
                /* Text formats print %.9g, which brings every float back exactly. */
                assert_same_mesh(mesh, second, what);
                mf_mesh_free(second);
            }
            mf_mesh_free(first);
        }
        mf_mesh_free(mesh);
    }
}

static void test_format_names_and_extensions(void **state)
{
    (void)state;
    assert_int_equal(mf_mesh_format_from_path("a/b.PLY"), MF_MESH_FORMAT_PLY);
    assert_int_equal(mf_mesh_format_from_path("x.obj"), MF_MESH_FORMAT_OBJ);
    assert_int_equal(mf_mesh_format_from_path("x.Off"), MF_MESH_FORMAT_OFF);
    assert_int_equal(mf_mesh_format_from_path("dir.ply/file"), MF_MESH_FORMAT_AUTO);
    assert_int_equal(mf_mesh_format_from_path("noext"), MF_MESH_FORMAT_AUTO);
    assert_string_equal(mf_mesh_format_name(MF_MESH_FORMAT_PLY_ASCII), "ply ascii");
}

static void test_content_decides_over_extension(void **state)
{
    (void)state;
    const char *dir = mf_test_make_tmpdir("io_sniff");
    mf_mesh *mesh = make_test_mesh(1, 3);
    mf_error err = {0};
    /* PLY content in a .obj file and OFF content in a .ply file. */
    mf_mesh_write_options ply = {MF_MESH_FORMAT_PLY}, off = {MF_MESH_FORMAT_OFF}, obj = {MF_MESH_FORMAT_OBJ};
    const char *cases[][2] = {{"really_ply.obj", "ply"}, {"really_off.ply", "off"}, {"obj.mesh", "obj"},
                              {"ply.data", "ply"}};
    const mf_mesh_write_options *options[] = {&ply, &off, &obj, &ply};
    const mf_mesh_format expected[] = {MF_MESH_FORMAT_PLY, MF_MESH_FORMAT_OFF, MF_MESH_FORMAT_OBJ, MF_MESH_FORMAT_PLY};
    for (int i = 0; i < 4; i++) {
        const char *path = mf_test_join(dir, cases[i][0]);
        assert_int_equal(mf_mesh_write(path, mesh, options[i], &err), MF_OK);
        mf_mesh *back = NULL;
        mf_mesh_format found;
        if (mf_mesh_read(path, &back, &found, &err) != MF_OK)
            fail_msg("%s", err.message);
        assert_int_equal(found, expected[i]);
        assert_same_mesh(mesh, back, cases[i][0]);
        mf_mesh_free(back);
    }
    /* Unrecognisable content with an unknown extension. */
    const char *junk = mf_test_join(dir, "junk.bin");
    mf_test_write_text(junk, "hello world\n");
    mf_mesh *back = NULL;
    assert_int_equal(mf_mesh_read(junk, &back, NULL, &err), MF_ERROR_PARSE);
    assert_non_null(strstr(err.message, "junk.bin: unknown mesh format"));
    assert_null(back);
    mf_mesh_free(mesh);
}

static void test_missing_and_empty_files(void **state)
{
    (void)state;
    const char *dir = mf_test_make_tmpdir("io_missing");
    mf_mesh *mesh = NULL;
    mf_error err = {0};
    const char *missing = mf_test_join(dir, "nope.ply");
    assert_int_equal(mf_mesh_read(missing, &mesh, NULL, &err), MF_ERROR_IO);
    assert_non_null(strstr(err.message, "nope.ply: cannot open"));
    const char *empty_names[] = {"empty.ply", "empty.obj", "empty.off"};
    for (int i = 0; i < 3; i++) {
        const char *path = mf_test_join(dir, empty_names[i]);
        mf_test_write_text(path, "");
        assert_int_equal(mf_mesh_read(path, &mesh, NULL, &err), MF_ERROR_PARSE);
        assert_non_null(strstr(err.message, "empty file"));
        assert_non_null(strstr(err.message, empty_names[i]));
    }
    assert_int_equal(mf_mesh_read_memory("", 0, MF_MESH_FORMAT_AUTO, "mem", &mesh, NULL, &err), MF_ERROR_PARSE);
    assert_string_equal(err.message, "mem: empty file");
    assert_int_equal(mf_mesh_read(dir, &mesh, NULL, &err), MF_ERROR_IO);
}

static void test_writes_are_atomic_and_checked(void **state)
{
    (void)state;
    const char *dir = mf_test_make_tmpdir("io_atomic");
    mf_mesh *mesh = make_test_mesh(0, 11);
    mf_error err = {0};
    const char *path = mf_test_join(dir, "out.ply");
    mf_test_write_text(path, "old content");
    assert_int_equal(mf_mesh_write(path, mesh, NULL, &err), MF_OK);
    assert_int_equal((int)mf_test_count_entries(dir), 1); /* no temporary file left behind */

    /* A bad mesh is refused and the old file stays as it was. */
    mesh->triangles[5] = 99;
    assert_int_equal(mf_mesh_write(path, mesh, NULL, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "triangle 1 has index 99 but the mesh has 8 vertices"));
    mesh->triangles[5] = 1;
    mf_mesh *back = NULL;
    assert_int_equal(mf_mesh_read(path, &back, NULL, &err), MF_OK);
    mf_mesh_free(back);
    assert_int_equal((int)mf_test_count_entries(dir), 1);

    assert_int_equal(mf_mesh_write(mf_test_join(dir, "out.xyz"), mesh, NULL, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "cannot tell the mesh format"));
    mf_mesh_write_options ascii = {MF_MESH_FORMAT_PLY_ASCII};
    assert_int_equal(mf_mesh_write(mf_test_join(dir, "out.xyz"), mesh, &ascii, &err), MF_OK);
    assert_int_equal(mf_mesh_write(mf_test_join(dir, "no/such/dir.ply"), mesh, NULL, &err), MF_ERROR_IO);
    assert_int_equal((int)mf_test_count_entries(dir), 2);
    mf_mesh_free(mesh);
}

static void test_cesiumman_frames(void **state)
{
    (void)state;
    const char *frames = mf_test_shared("cesiumman-walk/frames/frame_000.ply");
    MF_TEST_SKIP_UNLESS(frames != NULL);
    for (int i = 0; i < 48; i++) {
        char relative[128];
        snprintf(relative, sizeof relative, "cesiumman-walk/frames/frame_%03d.ply", i);
        const char *path = mf_test_shared(relative);
        assert_non_null(path);
        mf_mesh *mesh = NULL;
        mf_mesh_format format;
        mf_error err = {0};
        if (mf_mesh_read(path, &mesh, &format, &err) != MF_OK)
            fail_msg("%s", err.message);
        assert_int_equal(format, MF_MESH_FORMAT_PLY);
        assert_int_equal(mesh->vertex_count, 2338);
        assert_int_equal(mesh->triangle_count, 4672);
        assert_non_null(mesh->colors);
        mf_mesh_stats stats;
        assert_int_equal(mf_mesh_compute_stats(mesh, &stats, &err), MF_OK);
        assert_true(stats.is_closed);
        assert_int_equal(stats.boundary_edge_count, 0);
        assert_int_equal(stats.nonmanifold_edge_count, 0);
        assert_int_equal(stats.misoriented_edge_count, 0);
        assert_int_equal(stats.edge_count, 7008);
        assert_int_equal(stats.component_count, 1);
        assert_int_equal(stats.degenerate_triangle_count, 0);
        float lo[3], hi[3];
        mf_mesh_compute_bounds(mesh, lo, hi);
        /* The README's box over all frames. */
        assert_true(lo[0] > -0.342f && lo[1] > -0.027f && lo[2] > -0.509f);
        assert_true(hi[0] < 0.248f && hi[1] < 1.521f && hi[2] < 0.480f);
        mf_mesh_free(mesh);
    }
}


/* The text readers' number scanner must agree exactly with strtof/strtod. */
static void check_scan(const char *text)
{
    const char *end = text + strlen(text);
    float f = 0;
    double d = 0;
    const char *stop_f = mf__scan_float(text, end, &f);
    const char *stop_d = mf__scan_double(text, end, &d);
    char *ref_end = NULL;
    float ref_f = strtof(text, &ref_end);
    double ref_d = strtod(text, NULL);
    if (stop_f != end || stop_d != end || ref_end != end)
        fail_msg("'%s' not scanned whole", text);
    if (memcmp(&f, &ref_f, sizeof f) != 0 && !(f != f && ref_f != ref_f))
        fail_msg("'%s': float %.9g, strtof %.9g", text, f, ref_f);
    if (memcmp(&d, &ref_d, sizeof d) != 0 && !(d != d && ref_d != ref_d))
        fail_msg("'%s': double %.17g, strtod %.17g", text, d, ref_d);
}

static void test_number_scanning_is_exact(void **state)
{
    (void)state;
    static const char *const fixed[] = {
        "0", "-0", "+1", "1.", ".5", "-.5e-3", "1e22", "1e23", "123456789012345678901234567890", "16777217",
        "16777217.000000001", "16777217.0000000000000000000001", "3.4028235e38", "3.4028236e38", "1e-45", "7e-46",
        "1.17549435e-38", "0.000000000000000000000000000000000000000000001", "9007199254740993", "2.5e-400",
        "nan", "-inf", "Infinity", "0.1", "0.30000001192092896", "1E+5", "1e0005",
    };
    for (size_t i = 0; i < sizeof fixed / sizeof fixed[0]; i++)
        check_scan(fixed[i]);
    static const char *const formats[] = {"%.9g", "%.6g", "%.17g", "%.3e", "%.12f", "%.1f", "%.20g"};
    uint32_t seed = 2024;
    char text[128];
    for (int i = 0; i < 20000; i++) {
        seed = seed * 1664525u + 1013904223u;
        uint32_t bits = seed;
        float value;
        memcpy(&value, &bits, 4);
        if (value != value || value - value != 0)
            continue;
        snprintf(text, sizeof text, formats[i % 7], (double)value);
        check_scan(text);
    }
    const char *bad[] = {"", "-", "+", ".", "e5", "-e", "x1", "nap"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        float f;
        assert_null(mf__scan_float(bad[i], bad[i] + strlen(bad[i]), &f));
    }
    /* The scanner stops at the end it is given, even inside a number. */
    float f = 0;
    const char *digits = "12345";
    assert_ptr_equal(mf__scan_float(digits, digits + 3, &f), digits + 3);
    assert_true(f == 123.0f);
    int64_t n = 0;
    const char *big = "9223372036854775808";
    assert_null(mf__scan_int64(big, big + strlen(big), &n));
    const char *low = "-9223372036854775808";
    assert_ptr_equal(mf__scan_int64(low, low + strlen(low), &n), low + strlen(low));
    assert_true(n == INT64_MIN);
}

/* The info and convert commands are tested in tests/cli/info_convert.sh. */

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_format_pair_round_trips),
        cmocka_unit_test(test_format_names_and_extensions),
        cmocka_unit_test(test_number_scanning_is_exact),
        cmocka_unit_test(test_content_decides_over_extension),
        cmocka_unit_test(test_missing_and_empty_files),
        cmocka_unit_test(test_writes_are_atomic_and_checked),
        cmocka_unit_test(test_cesiumman_frames),
    };
    return MF_TEST_RUN(tests);
}
