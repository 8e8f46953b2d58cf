/* Tests for the sequence grid (grid.c). */
#include "test_support.h"
#include "volume/volume_internal.h"

#include <math.h>
#include <string.h>

static void test_resolution_fits_longest_side_with_margin(void **state)
{
    (void)state;
    const float lo[3] = {0, 0, 0}, hi[3] = {1, 2, 0.5f};
    mf_grid grid;
    assert_int_equal(mf_grid_fit(lo, hi, NULL, &grid, NULL), MF_OK);
    /* 128 along y, of which 2 x 8 margin: voxel size 2 / 112. */
    assert_int_equal(grid.dims[1], 128);
    assert_true(fabs(grid.voxel_size - 2.0 / 112) < 1e-15);
    assert_int_equal(grid.dims[0], 56 + 16);
    assert_int_equal(grid.dims[2], 28 + 16);
    assert_int_equal(mf_grid_voxel_count(&grid), (size_t)72 * 128 * 44);
    /* The box is centred: its centre maps to the middle of the voxel range. */
    const double centre[3] = {0.5, 1.0, 0.25};
    double v[3];
    mf_grid_world_to_voxel(&grid, centre, v);
    for (int a = 0; a < 3; a++)
        assert_true(fabs(v[a] - (grid.dims[a] - 1) / 2.0) < 1e-9);
    /* Every corner of the box lies at least the margin inside the grid. */
    const double corner[3] = {0, 0, 0};
    mf_grid_world_to_voxel(&grid, corner, v);
    for (int a = 0; a < 3; a++)
        assert_true(v[a] >= 8 - 0.5 - 1e-9);
}

static void test_world_voxel_round_trip_and_centres(void **state)
{
    (void)state;
    mf_grid grid = {{-1.0, 2.0, 0.5}, 0.25, {10, 20, 30}};
    const double voxel[3] = {3, 7, 11};
    double world[3], back[3];
    mf_grid_voxel_to_world(&grid, voxel, world);
    /* Centre of voxel i: origin + (i + 0.5) * s. */
    assert_true(world[0] == -1.0 + 3.5 * 0.25);
    assert_true(world[1] == 2.0 + 7.5 * 0.25);
    assert_true(world[2] == 0.5 + 11.5 * 0.25);
    mf_grid_world_to_voxel(&grid, world, back);
    for (int a = 0; a < 3; a++)
        assert_true(back[a] == voxel[a]);
    /* The grid's lower corner is at voxel coordinate -0.5. */
    mf_grid_world_to_voxel(&grid, grid.origin, back);
    for (int a = 0; a < 3; a++)
        assert_true(back[a] == -0.5);
}

static void test_voxel_size_and_margin_options(void **state)
{
    (void)state;
    const float lo[3] = {-1, -1, -1}, hi[3] = {1, 3, 1};
    mf_grid_options opt;
    mf_grid_options_default(&opt);
    opt.voxel_size = 0.5;
    opt.margin = 2;
    mf_grid grid;
    assert_int_equal(mf_grid_fit(lo, hi, &opt, &grid, NULL), MF_OK);
    assert_true(grid.voxel_size == 0.5);
    assert_int_equal(grid.dims[0], 4 + 4);
    assert_int_equal(grid.dims[1], 8 + 4);
    assert_int_equal(grid.dims[2], 4 + 4);
    /* A margin of 0: none. */
    opt.margin = 0;
    assert_int_equal(mf_grid_fit(lo, hi, &opt, &grid, NULL), MF_OK);
    assert_int_equal(grid.dims[1], 8);
    assert_true(fabs(grid.origin[1] - (-1.0)) < 1e-12);
    /* A single point needs a voxel size; with one it gets one voxel plus margins. */
    const float point[3] = {1, 1, 1};
    mf_error err;
    assert_int_equal(mf_grid_fit(point, point, NULL, &grid, &err), MF_ERROR_INVALID);
    opt.margin = 8;
    assert_int_equal(mf_grid_fit(point, point, &opt, &grid, NULL), MF_OK);
    assert_int_equal(grid.dims[0], 1 + 16);
    /* A zero struct is taken literally: resolution 0 is refused, not read as a default. */
    mf_grid_options zero = {0};
    assert_int_equal(mf_grid_fit(lo, hi, &zero, &grid, &err), MF_ERROR_INVALID);
}

static void test_rejects_bad_bounds_and_options(void **state)
{
    (void)state;
    mf_grid grid;
    mf_error err;
    const float lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
    float bad[3] = {1, NAN, 1};
    assert_int_equal(mf_grid_fit(lo, bad, NULL, &grid, &err), MF_ERROR_INVALID);
    bad[1] = INFINITY;
    assert_int_equal(mf_grid_fit(lo, bad, NULL, &grid, &err), MF_ERROR_INVALID);
    assert_int_equal(mf_grid_fit(hi, lo, NULL, &grid, &err), MF_ERROR_INVALID);
    mf_grid_options opt;
    mf_grid_options_default(&opt);
    opt.resolution = 16; /* no room inside two margins of 8 */
    assert_int_equal(mf_grid_fit(lo, hi, &opt, &grid, &err), MF_ERROR_INVALID);
    opt.resolution = 0;
    opt.voxel_size = -1;
    assert_int_equal(mf_grid_fit(lo, hi, &opt, &grid, &err), MF_ERROR_INVALID);
    opt.voxel_size = NAN;
    assert_int_equal(mf_grid_fit(lo, hi, &opt, &grid, &err), MF_ERROR_INVALID);
}

static void test_refuses_absurd_sizes_before_allocating(void **state)
{
    (void)state;
    mf_grid grid;
    mf_error err;
    const float lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
    mf_grid_options opt;
    mf_grid_options_default(&opt);
    /* 2000^3 voxels do not fit 32-bit indices. */
    opt.voxel_size = 1.0 / 2000;
    opt.max_memory = 1e15;
    assert_int_equal(mf_grid_fit(lo, hi, &opt, &grid, &err), MF_ERROR_LIMIT);
    /* More than 65536 along one axis. */
    opt.voxel_size = 1e-6;
    assert_int_equal(mf_grid_fit(lo, hi, &opt, &grid, &err), MF_ERROR_LIMIT);
    /* A memory limit: 256^3 needs well over 1 MiB; the message says how much. */
    mf_grid_options_default(&opt);
    opt.resolution = 256;
    opt.max_memory = 1 << 20;
    assert_int_equal(mf_grid_fit(lo, hi, &opt, &grid, &err), MF_ERROR_LIMIT);
    assert_non_null(strstr(err.message, "MiB"));
    /* The default limit (half the RAM) accepts it. */
    opt.max_memory = 0;
    assert_int_equal(mf_grid_fit(lo, hi, &opt, &grid, &err), MF_OK);
    assert_int_equal(grid.dims[0], 256);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_resolution_fits_longest_side_with_margin),
        cmocka_unit_test(test_world_voxel_round_trip_and_centres),
        cmocka_unit_test(test_voxel_size_and_margin_options),
        cmocka_unit_test(test_rejects_bad_bounds_and_options),
        cmocka_unit_test(test_refuses_absurd_sizes_before_allocating),
    };
    return MF_TEST_RUN(tests);
}
