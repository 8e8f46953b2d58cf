/* Tests for the L1 and Euclidean distance fields (distance.c). */
#include "test_support.h"

#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "shapes.h"
#include "volume/volume_internal.h"

/* Deterministic pseudo-random numbers (xorshift). */
static uint32_t next_random(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return (uint32_t)(*s >> 16);
}

static void brute_force(const uint8_t *occ, const int32_t d[3], double *l1, double *eu)
{
    size_t n = (size_t)d[0] * d[1] * d[2];
    for (size_t p = 0; p < n; p++) {
        int pi = (int)(p % d[0]), pj = (int)(p / d[0] % d[1]), pk = (int)(p / ((size_t)d[0] * d[1]));
        double best1 = INFINITY, best2 = INFINITY;
        for (size_t q = 0; q < n; q++) {
            if (!occ[q])
                continue;
            int qi = (int)(q % d[0]), qj = (int)(q / d[0] % d[1]), qk = (int)(q / ((size_t)d[0] * d[1]));
            double a = abs(pi - qi), b = abs(pj - qj), c = abs(pk - qk);
            best1 = fmin(best1, a + b + c);
            best2 = fmin(best2, a * a + b * b + c * c);
        }
        l1[p] = isinf(best1) ? 65535 : best1;
        eu[p] = isinf(best2) ? 65535 : sqrt(best2);
    }
}

static void test_fields_equal_brute_force_on_random_volumes(void **state)
{
    (void)state;
    uint64_t seed = 0x9E3779B97F4A7C15ull;
    for (int round = 0; round < 40; round++) {
        int32_t d[3] = {1 + (int32_t)(next_random(&seed) % 13), 1 + (int32_t)(next_random(&seed) % 11),
                        1 + (int32_t)(next_random(&seed) % 9)};
        size_t n = (size_t)d[0] * d[1] * d[2];
        uint8_t *occ = calloc(n, 1);
        uint16_t *l1 = malloc(n * sizeof *l1);
        float *eu = malloc(n * sizeof *eu);
        double *want1 = malloc(n * sizeof *want1), *want2 = malloc(n * sizeof *want2);
        /* From empty to dense: 0, 1, a few, many occupied voxels. */
        uint32_t density = (uint32_t)(round % 5) * (round % 5) * 3;
        for (size_t i = 0; i < n; i++)
            occ[i] = (uint8_t)(next_random(&seed) % 100 < density);
        if (round % 5 == 1)
            occ[next_random(&seed) % n] = 1;
        mf_distance_compute_l1(occ, d, l1);
        assert_int_equal(mf_distance_compute_euclidean(occ, d, eu, NULL), MF_OK);
        brute_force(occ, d, want1, want2);
        for (size_t i = 0; i < n; i++) {
            assert_int_equal(l1[i], (uint16_t)want1[i]);
            assert_true(fabs(eu[i] - want2[i]) <= 1e-6 * want2[i]);
        }
        free(occ);
        free(l1);
        free(eu);
        free(want1);
        free(want2);
    }
}

static mf_volume *box_volume(void)
{
    /* Box [4, 8]^3 on a 16^3 grid whose voxel coordinates are world coordinates:
     * with the surface voxels, voxels 4..8 are occupied on every axis. */
    mf_grid grid = {{-0.5, -0.5, -0.5}, 1.0, {16, 16, 16}};
    const double lo[3] = {4, 4, 4}, hi[3] = {8, 8, 8};
    mf_mesh *box = mf_shape_box(lo, hi, 1);
    mf_volume *vol = NULL;
    assert_int_equal(mf_volume_build(box, &grid, NULL, &vol, NULL), MF_OK);
    mf_mesh_free(box);
    assert_int_equal(vol->occupied_count, 125);
    return vol;
}

static void test_build_on_a_box_matches_brute_force(void **state)
{
    (void)state;
    mf_volume *vol = box_volume();
    size_t n = mf_grid_voxel_count(&vol->grid);
    double *want1 = malloc(n * sizeof *want1), *want2 = malloc(n * sizeof *want2);
    brute_force(vol->occupancy, vol->grid.dims, want1, want2);
    mf_distance_field *l1 = NULL, *eu = NULL;
    assert_int_equal(mf_distance_build(vol, MF_DISTANCE_L1, &l1, NULL), MF_OK);
    assert_int_equal(mf_distance_build(vol, MF_DISTANCE_EUCLIDEAN, &eu, NULL), MF_OK);
    assert_non_null(l1->l1);
    assert_null(l1->euclidean);
    assert_non_null(eu->euclidean);
    assert_null(eu->l1);
    assert_true(l1->grid.voxel_size == vol->grid.voxel_size);
    for (size_t i = 0; i < n; i++) {
        assert_int_equal(l1->l1[i], (uint16_t)want1[i]);
        assert_true(fabs(eu->euclidean[i] - want2[i]) <= 1e-6 * want2[i]);
        if (vol->occupancy[i])
            assert_int_equal(l1->l1[i], 0);
    }
    /* Corner voxel (0,0,0) to (4,4,4). */
    assert_int_equal(l1->l1[0], 12);
    assert_true(fabs(eu->euclidean[0] - sqrt(48.0)) < 1e-6);
    free(want1);
    free(want2);
    mf_distance_free(l1);
    mf_distance_free(eu);
    mf_volume_free(vol);
}

static void test_samplers(void **state)
{
    (void)state;
    mf_volume *vol = box_volume();
    mf_distance_field *f = NULL;
    assert_int_equal(mf_distance_build(vol, MF_DISTANCE_L1, &f, NULL), MF_OK);
    /* Along the row j = k = 6 the distance is 4 - i for i < 4. */
    const double at0[3] = {0.4, 6, 6}, at_half[3] = {0.5, 6, 6}, below[3] = {-0.25, 6, 6};
    const double outside[3] = {-0.6, 6, 6}, far_face[3] = {15.5, 6, 6}, beyond[3] = {15.6, 6, 6};
    const double nan_point[3] = {NAN, 6, 6}, mid[3] = {1.25, 5.5, 6};
    const double last_centre[3] = {15, 6, 6}, near_far_face[3] = {15.4, 6, 6};
    assert_true(mf_distance_sample_nearest(f, at0, -1) == 4);
    assert_true(mf_distance_sample_nearest(f, below, -1) == 4);
    assert_true(mf_distance_sample_nearest(f, at_half, -1) == 3); /* rounds half up */
    assert_true(mf_distance_sample_trilinear(f, at_half, -1) == 3.5);
    /* Trilinear is defined between voxel centres only: [0, dims - 1]. */
    assert_true(mf_distance_sample_trilinear(f, below, -1) == -1);
    assert_true(mf_distance_sample_nearest(f, outside, -1) == -1);
    assert_true(mf_distance_sample_trilinear(f, outside, -1) == -1);
    assert_true(mf_distance_sample_trilinear(f, last_centre, -1) == 7);
    assert_true(mf_distance_sample_nearest(f, near_far_face, -1) == 7);
    /* The far face belongs to the voxel beyond the grid: [-0.5, dims - 0.5). */
    assert_true(mf_distance_sample_nearest(f, far_face, -1) == -1);
    assert_true(mf_distance_sample_trilinear(f, far_face, -1) == -1);
    assert_true(mf_distance_sample_nearest(f, beyond, -1) == -1);
    assert_true(mf_distance_sample_nearest(f, nan_point, -7) == -7);
    assert_true(mf_distance_sample_trilinear(f, nan_point, -7) == -7);
    /* (1.25, 5.5, 6): x from 3 to 2 by 0.25, y constant in 5..6. */
    assert_true(fabs(mf_distance_sample_trilinear(f, mid, -1) - 2.75) < 1e-12);
    mf_distance_free(f);
    mf_volume_free(vol);
}

static void test_empty_volume_saturates(void **state)
{
    (void)state;
    mf_grid grid = {{0, 0, 0}, 0.1, {5, 4, 3}};
    mf_mesh *none = NULL;
    assert_int_equal(mf_mesh_create(0, 0, 0, &none, NULL), MF_OK);
    mf_volume *vol = NULL;
    assert_int_equal(mf_volume_build(none, &grid, NULL, &vol, NULL), MF_OK);
    assert_int_equal(vol->occupied_count, 0);
    mf_distance_field *l1 = NULL, *eu = NULL;
    assert_int_equal(mf_distance_build(vol, MF_DISTANCE_L1, &l1, NULL), MF_OK);
    assert_int_equal(mf_distance_build(vol, MF_DISTANCE_EUCLIDEAN, &eu, NULL), MF_OK);
    for (size_t i = 0; i < 60; i++) {
        assert_int_equal(l1->l1[i], 65535);
        assert_true(eu->euclidean[i] == 65535.0f);
    }
    mf_distance_free(l1);
    mf_distance_free(eu);
    mf_volume_free(vol);
    mf_mesh_free(none);
}

/* The passes run in parallel over rows, planes and column blocks: the result
 * must not depend on the number of threads. */
static void test_fields_do_not_depend_on_thread_count(void **state)
{
    (void)state;
    const int32_t d[3] = {70, 45, 33};
    size_t n = (size_t)d[0] * d[1] * d[2];
    uint8_t *occ = calloc(n, 1);
    uint64_t seed = 12345;
    for (size_t i = 0; i < n; i++)
        occ[i] = (uint8_t)(next_random(&seed) % 1000 < 3);
    uint16_t *l1[2];
    float *eu[2];
    int saved = omp_get_max_threads();
    for (int run = 0; run < 2; run++) {
        omp_set_num_threads(run == 0 ? 1 : 4);
        l1[run] = malloc(n * sizeof *l1[run]);
        eu[run] = malloc(n * sizeof *eu[run]);
        mf_distance_compute_l1(occ, d, l1[run]);
        assert_int_equal(mf_distance_compute_euclidean(occ, d, eu[run], NULL), MF_OK);
    }
    omp_set_num_threads(saved);
    assert_memory_equal(l1[0], l1[1], n * sizeof *l1[0]);
    assert_memory_equal(eu[0], eu[1], n * sizeof *eu[0]);
    for (int run = 0; run < 2; run++) {
        free(l1[run]);
        free(eu[run]);
    }
    free(occ);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fields_equal_brute_force_on_random_volumes),
        cmocka_unit_test(test_build_on_a_box_matches_brute_force),
        cmocka_unit_test(test_samplers),
        cmocka_unit_test(test_empty_volume_saturates),
        cmocka_unit_test(test_fields_do_not_depend_on_thread_count),
    };
    return MF_TEST_RUN(tests);
}
