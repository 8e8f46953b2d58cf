/* Tests for the base layer's shared algorithms, each the one copy of what
 * several stages used to write themselves: the point buckets (point_buckets.c)
 * against brute force, with labels, masks and distance bounds; the radix
 * sort (radix_sort.c) against a stable reference; the triangle list
 * (model/triangle_list.c); the generator (rng.c). */
#include "test_support.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/point_buckets.h"
#include "base/radix_sort.h"
#include "base/rng.h"
#include "model/triangle_list.h"

/* Index of the nearest point with a label in mask within max_distance
 * (ties: the lowest index), by brute force; SIZE_MAX when none. */
static size_t brute_nearest(const double *points, const uint8_t *labels, size_t count, const double q[3],
                            uint32_t mask, double max_distance)
{
    size_t best = SIZE_MAX;
    double best2 = INFINITY;
    for (size_t i = 0; i < count; i++) {
        if (labels && !(mask & (1u << labels[i])))
            continue;
        const double *p = points + 3 * i;
        double d2 = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]);
        if (d2 < best2) {
            best2 = d2;
            best = i;
        }
    }
    return best != SIZE_MAX && best2 <= max_distance * max_distance ? best : SIZE_MAX;
}

/* Points on a coarse lattice (many exact ties) with random labels. */
static void lattice_points(uint64_t *state, double *points, uint8_t *labels, size_t count)
{
    for (size_t i = 0; i < count; i++) {
        for (int a = 0; a < 3; a++)
            points[3 * i + a] = floor(mf__rng_unit(state) * 12) * 0.5;
        labels[i] = (uint8_t)(mf__rng_unit(state) * 10);
    }
}

static void test_labelled_grid_equals_brute_force(void **state)
{
    (void)state;
    enum { COUNT = 3000, QUERIES = 2000 };
    uint64_t rng = 42;
    double *points = malloc(3 * COUNT * sizeof *points);
    uint8_t *labels = malloc(COUNT);
    assert_non_null(points);
    assert_non_null(labels);
    lattice_points(&rng, points, labels, COUNT);
    mf__point_buckets grid = {0};
    assert_int_equal(mf__point_buckets_build_labelled(&grid, points, labels, COUNT, NULL), MF_OK);
    for (int k = 0; k < QUERIES; k++) {
        /* Queries inside, on and beyond the points' box, on lattice points too. */
        double q[3];
        for (int a = 0; a < 3; a++)
            q[a] = k % 3 == 0 ? floor(mf__rng_unit(&rng) * 12) * 0.5 : mf__rng_unit(&rng) * 8 - 1;
        uint32_t mask = k % 2 ? 0xFFFFFFFFu : (uint32_t)(mf__rng_unit(&rng) * 1024);
        double max_distance = k % 4 == 1 ? mf__rng_unit(&rng) * 2 : INFINITY;
        double d2;
        size_t got = mf__point_buckets_nearest_labelled(&grid, q, mask, max_distance, &d2);
        assert_int_equal(got, brute_nearest(points, labels, COUNT, q, mask, max_distance));
        if (mask == 0xFFFFFFFFu && max_distance == INFINITY)
            assert_int_equal(mf__point_buckets_nearest(&grid, q, NULL), got);
    }
    mf__point_buckets_free(&grid);
    free(points);
    free(labels);
}

static void test_voxel_grid_equals_brute_force(void **state)
{
    (void)state;
    enum { COUNT = 2000, QUERIES = 1000 };
    uint64_t rng = 7;
    const int32_t dims[3] = {20, 14, 9};
    double *points = malloc(3 * COUNT * sizeof *points);
    assert_non_null(points);
    for (size_t i = 0; i < 3 * COUNT; i++)
        points[i] = floor(mf__rng_unit(&rng) * 24) - 2; /* some outside the volume */
    mf__point_buckets grid = {0};
    assert_int_equal(mf__point_buckets_build(&grid, dims, 2.0, points, COUNT, NULL), MF_OK);
    for (int k = 0; k < QUERIES; k++) {
        const double q[3] = {mf__rng_unit(&rng) * 24 - 2, mf__rng_unit(&rng) * 18 - 2, mf__rng_unit(&rng) * 12 - 2};
        assert_int_equal(mf__point_buckets_nearest(&grid, q, NULL), brute_nearest(points, NULL, COUNT, q, 0, INFINITY));
    }
    mf__point_buckets_free(&grid);
    free(points);
}

static int compare_by_code(const void *a, const void *b)
{
    const uint64_t *x = a, *y = b; /* pairs (code, original position): stable by the position */
    if (x[0] != y[0])
        return x[0] < y[0] ? -1 : 1;
    return x[1] < y[1] ? -1 : (x[1] > y[1]);
}

/* Sorts COUNT generated codes and checks them against a stable qsort.
 * skewed: most codes share each byte's value, but not all, so every pass
 * must still run (a pass may be skipped only when every code shares it). */
static void check_radix_sort(int skewed)
{
    enum { COUNT = 5000 };
    uint64_t rng = 99;
    uint64_t *codes = malloc(COUNT * sizeof *codes), *scratch_codes = malloc(COUNT * sizeof *scratch_codes);
    uint32_t *ids = malloc(COUNT * sizeof *ids), *scratch_ids = malloc(COUNT * sizeof *scratch_ids);
    uint64_t *reference = malloc(2 * COUNT * sizeof *reference);
    assert_true(codes && scratch_codes && ids && scratch_ids && reference);
    for (size_t i = 0; i < COUNT; i++) {
        /* Few distinct codes spread over every byte: many ties, every pass used. */
        codes[i] = mf__splitmix64_next(&rng) & 0xFF000000FF00FF07ull;
        if (skewed && mf__rng_unit(&rng) < 0.8)
            codes[i] &= 0xFF00000000000000ull; /* bytes 0 and 3 are 0 for most codes */
        ids[i] = (uint32_t)i;
        reference[2 * i] = codes[i];
        reference[2 * i + 1] = i;
    }
    qsort(reference, COUNT, 2 * sizeof *reference, compare_by_code);
    mf__radix_sort(codes, ids, COUNT, scratch_codes, scratch_ids);
    for (size_t i = 0; i < COUNT; i++) {
        assert_true(codes[i] == reference[2 * i]);
        assert_int_equal(ids[i], reference[2 * i + 1]);
    }
    mf__radix_sort(codes, ids, 0, scratch_codes, scratch_ids); /* nothing to sort, nothing read */
    free(codes);
    free(scratch_codes);
    free(ids);
    free(scratch_ids);
    free(reference);
}

static void test_radix_sort_is_stable(void **state)
{
    (void)state;
    check_radix_sort(0);
    check_radix_sort(1);
}

static void test_triangle_list_grows_and_gives_its_triangles(void **state)
{
    (void)state;
    mf__triangle_list list = {0};
    for (uint32_t t = 0; t < 5000; t++)
        assert_int_equal(mf__triangle_list_push(&list, t, t + 1, t + 2), MF_OK);
    mf_mesh *mesh = NULL;
    assert_int_equal(mf_mesh_create(5002, 0, 0, &mesh, NULL), MF_OK);
    mf__triangle_list_give(&list, mesh);
    assert_int_equal(mesh->triangle_count, 5000);
    assert_null(list.indices);
    assert_int_equal(mesh->triangles[3 * 4999 + 2], 5001);
    mf__triangle_list empty = {0};
    assert_int_equal(mf__triangle_list_reserve(&empty, 10), MF_OK);
    assert_int_equal(empty.capacity, 10);
    mf__triangle_list_give(&empty, mesh); /* empty: the mesh keeps its triangles */
    assert_int_equal(mesh->triangle_count, 5000);
    mf__triangle_list_free(&empty);
    mf_mesh_free(mesh);
}

static void test_rng_streams_repeat_and_stay_in_range(void **state)
{
    (void)state;
    uint64_t a = 1, b = 1;
    for (int i = 0; i < 1000; i++) {
        double u = mf__rng_unit(&a);
        assert_true(u >= 0 && u < 1);
        assert_true(u == mf__rng_unit(&b));
    }
    uint64_t zero = 0; /* splitmix64's first output from state 0 */
    assert_true(mf__splitmix64_next(&zero) == 0xE220A8397B1DCDAFull);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_labelled_grid_equals_brute_force),
        cmocka_unit_test(test_voxel_grid_equals_brute_force),
        cmocka_unit_test(test_radix_sort_is_stable),
        cmocka_unit_test(test_triangle_list_grows_and_gives_its_triangles),
        cmocka_unit_test(test_rng_streams_repeat_and_stay_in_range),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
