/* Tests for the mesh model (mesh.c): allocation, copies, bounds and the edge
 * statistics behind `midframe info`. */
#include "test_support.h"
#include "model/model_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const float unit_lo[3] = {0, 0, 0}, unit_hi[3] = {1, 1, 1};

static mf_mesh_stats stats_of(const mf_mesh *mesh)
{
    mf_mesh_stats stats;
    mf_error err = {0};
    if (mf_mesh_compute_stats(mesh, &stats, &err) != MF_OK)
        fail_msg("%s", err.message);
    return stats;
}

/* A mesh with the box's vertices plus extra ones and a chosen triangle list. */
static mf_mesh *box_with_triangles(uint32_t extra_vertices, const uint32_t *triangles, uint32_t count)
{
    mf_mesh *box = mf_test_make_box(unit_lo, unit_hi);
    mf_mesh *mesh = NULL;
    assert_int_equal(mf_mesh_create(8 + extra_vertices, count, 0, &mesh, NULL), MF_OK);
    memcpy(mesh->positions, box->positions, 24 * sizeof(float));
    for (uint32_t v = 8; v < 8 + extra_vertices; v++) {
        mesh->positions[3 * v] = 2.0f + (float)v;
        mesh->positions[3 * v + 1] = 0.5f;
        mesh->positions[3 * v + 2] = 0.5f;
    }
    memcpy(mesh->triangles, triangles, 3 * (size_t)count * sizeof(uint32_t));
    mf_mesh_free(box);
    return mesh;
}

static void test_closed_cube(void **state)
{
    (void)state;
    mf_mesh *box = mf_test_make_box(unit_lo, unit_hi);
    mf_mesh_stats s = stats_of(box);
    assert_int_equal(s.edge_count, 18);
    assert_int_equal(s.boundary_edge_count, 0);
    assert_int_equal(s.nonmanifold_edge_count, 0);
    assert_int_equal(s.misoriented_edge_count, 0);
    assert_int_equal(s.degenerate_triangle_count, 0);
    assert_int_equal(s.component_count, 1);
    assert_true(s.is_closed);
    mf_mesh_free(box);
}

static void test_open_box_has_a_boundary_loop(void **state)
{
    (void)state;
    mf_mesh *box = mf_test_make_box(unit_lo, unit_hi);
    /* Drop the two z = max triangles (the 3rd and 4th). */
    uint32_t kept[30];
    memcpy(kept, box->triangles, 6 * sizeof(uint32_t));
    memcpy(kept + 6, box->triangles + 12, 24 * sizeof(uint32_t));
    mf_mesh *open = box_with_triangles(0, kept, 10);
    mf_mesh_stats s = stats_of(open);
    assert_int_equal(s.edge_count, 17);
    assert_int_equal(s.boundary_edge_count, 4);
    assert_int_equal(s.nonmanifold_edge_count, 0);
    assert_int_equal(s.misoriented_edge_count, 0);
    assert_int_equal(s.component_count, 1);
    assert_false(s.is_closed);
    mf_mesh_free(open);
    mf_mesh_free(box);
}

static void test_fin_on_an_edge_is_non_manifold(void **state)
{
    (void)state;
    mf_mesh *box = mf_test_make_box(unit_lo, unit_hi);
    uint32_t triangles[39];
    memcpy(triangles, box->triangles, 36 * sizeof(uint32_t));
    /* A third triangle on the cube edge 0-1, sticking out to vertex 8. */
    triangles[36] = 0;
    triangles[37] = 1;
    triangles[38] = 8;
    mf_mesh *fin = box_with_triangles(1, triangles, 13);
    mf_mesh_stats s = stats_of(fin);
    assert_int_equal(s.edge_count, 20);
    assert_int_equal(s.nonmanifold_edge_count, 1);
    assert_int_equal(s.boundary_edge_count, 2);
    assert_int_equal(s.component_count, 1);
    assert_false(s.is_closed);
    mf_mesh_free(fin);
    mf_mesh_free(box);
}

static void test_flipped_triangle_is_misoriented_but_closed(void **state)
{
    (void)state;
    mf_mesh *box = mf_test_make_box(unit_lo, unit_hi);
    uint32_t t = box->triangles[1];
    box->triangles[1] = box->triangles[2];
    box->triangles[2] = t;
    mf_mesh_stats s = stats_of(box);
    assert_int_equal(s.misoriented_edge_count, 3);
    assert_int_equal(s.boundary_edge_count, 0);
    assert_true(s.is_closed);
    mf_mesh_free(box);
}

static void test_degenerate_triangles_are_counted_apart(void **state)
{
    (void)state;
    mf_mesh *box = mf_test_make_box(unit_lo, unit_hi);
    uint32_t triangles[42];
    memcpy(triangles, box->triangles, 36 * sizeof(uint32_t));
    const uint32_t degenerate[6] = {0, 0, 1, 5, 5, 5};
    memcpy(triangles + 36, degenerate, sizeof degenerate);
    mf_mesh *mesh = box_with_triangles(0, triangles, 14);
    mf_mesh_stats s = stats_of(mesh);
    assert_int_equal(s.degenerate_triangle_count, 2);
    assert_int_equal(s.edge_count, 18);
    assert_int_equal(s.boundary_edge_count, 0);
    assert_true(s.is_closed);
    mf_mesh_free(mesh);
    mf_mesh_free(box);
}

static void test_components_ignore_unused_vertices(void **state)
{
    (void)state;
    mf_mesh *box = mf_test_make_box(unit_lo, unit_hi);
    /* Two boxes' worth of triangles: the second uses vertices 8..15; vertex 16 is unused. */
    uint32_t triangles[72];
    memcpy(triangles, box->triangles, 36 * sizeof(uint32_t));
    for (int i = 0; i < 36; i++)
        triangles[36 + i] = box->triangles[i] + 8;
    mf_mesh *two = box_with_triangles(9, triangles, 24);
    mf_mesh_stats s = stats_of(two);
    assert_int_equal(s.component_count, 2);
    assert_int_equal(s.edge_count, 36);
    assert_true(s.is_closed);
    mf_mesh_free(two);
    mf_mesh_free(box);
}

static void test_empty_mesh_and_bad_indices(void **state)
{
    (void)state;
    mf_mesh *empty = NULL;
    assert_int_equal(mf_mesh_create(0, 0, 0, &empty, NULL), MF_OK);
    mf_mesh_stats s = stats_of(empty);
    assert_int_equal(s.edge_count, 0);
    assert_int_equal(s.component_count, 0);
    assert_false(s.is_closed);
    float lo[3], hi[3];
    mf_mesh_compute_bounds(empty, lo, hi);
    assert_true(isinf(lo[0]) && lo[0] > 0 && isinf(hi[2]) && hi[2] < 0);
    mf_mesh_free(empty);

    mf_mesh *box = mf_test_make_box(unit_lo, unit_hi);
    box->triangles[7] = 8;
    mf_error err = {0};
    assert_int_equal(mf_mesh_compute_stats(box, &s, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "triangle 2 has index 8 but the mesh has 8 vertices"));
    mf_mesh_free(box);
}

static int compare_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* Large random meshes exercise every radix pass; the reference sorts with qsort. */
static void test_random_mesh_matches_a_reference_count(void **state)
{
    (void)state;
    const uint32_t vertices = 300000, triangles = 60000;
    mf_mesh *mesh = NULL;
    assert_int_equal(mf_mesh_create(vertices, triangles, 0, &mesh, NULL), MF_OK);
    memset(mesh->positions, 0, (size_t)vertices * 3 * sizeof(float));
    uint32_t seed = 99;
    for (uint32_t i = 0; i < 3 * triangles; i++) {
        seed = seed * 1664525u + 1013904223u;
        /* Mostly a small pool so that edges repeat, some spread over all vertices. */
        mesh->triangles[i] = (i % 7 == 0) ? (seed >> 4) % vertices : 70000 + (seed >> 8) % 300;
    }
    mf_mesh_stats s = stats_of(mesh);

    uint64_t *keys = malloc(3 * (size_t)triangles * sizeof *keys);
    size_t n = 0;
    uint64_t degenerate = 0;
    for (uint32_t t = 0; t < triangles; t++) {
        const uint32_t *tri = mesh->triangles + 3 * t;
        if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) {
            degenerate++;
            continue;
        }
        for (int k = 0; k < 3; k++) {
            uint64_t a = tri[k], b = tri[(k + 1) % 3];
            /* Low bit: direction, so equal edges stay adjacent after sorting. */
            keys[n++] = ((a < b ? a : b) << 33) | ((a < b ? b : a) << 1) | (a < b);
        }
    }
    qsort(keys, n, sizeof *keys, compare_u64);
    uint64_t edges = 0, boundary = 0, nonmanifold = 0, misoriented = 0;
    for (size_t i = 0; i < n;) {
        size_t j = i + 1;
        while (j < n && keys[j] >> 1 == keys[i] >> 1)
            j++;
        edges++;
        boundary += j - i == 1;
        nonmanifold += j - i >= 3;
        misoriented += j - i == 2 && (keys[i] & 1) == (keys[i + 1] & 1);
        i = j;
    }
    assert_int_equal(s.edge_count, edges);
    assert_int_equal(s.boundary_edge_count, boundary);
    assert_int_equal(s.nonmanifold_edge_count, nonmanifold);
    assert_int_equal(s.misoriented_edge_count, misoriented);
    assert_int_equal(s.degenerate_triangle_count, degenerate);
    assert_true(nonmanifold > 0 && boundary > 0);
    free(keys);
    mf_mesh_free(mesh);
}

static void test_copy_is_deep(void **state)
{
    (void)state;
    mf_mesh *box = mf_test_make_box(unit_lo, unit_hi);
    mf_mesh *copy = NULL;
    assert_int_equal(mf_mesh_copy(box, &copy, NULL), MF_OK);
    assert_ptr_not_equal(copy->positions, box->positions);
    assert_memory_equal(copy->positions, box->positions, 24 * sizeof(float));
    assert_memory_equal(copy->triangles, box->triangles, 36 * sizeof(uint32_t));
    assert_null(copy->colors);
    mf_mesh_free(copy);
    mf_mesh_free(box);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_closed_cube),
        cmocka_unit_test(test_open_box_has_a_boundary_loop),
        cmocka_unit_test(test_fin_on_an_edge_is_non_manifold),
        cmocka_unit_test(test_flipped_triangle_is_misoriented_but_closed),
        cmocka_unit_test(test_degenerate_triangles_are_counted_apart),
        cmocka_unit_test(test_components_ignore_unused_vertices),
        cmocka_unit_test(test_empty_mesh_and_bad_indices),
        cmocka_unit_test(test_random_mesh_matches_a_reference_count),
        cmocka_unit_test(test_copy_is_deep),
    };
    return MF_TEST_RUN(tests);
}
