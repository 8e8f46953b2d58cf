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

/* A frame's window: the lattice voxels its box touches plus the margin,
 * its origin a whole number of voxels from the lattice origin. */
static void expect_on_lattice(const mf_lattice *lattice, const mf_grid *window)
{
    assert_true(window->voxel_size == lattice->voxel_size);
    for (int a = 0; a < 3; a++) {
        double n = (window->origin[a] - lattice->origin[a]) / lattice->voxel_size;
        assert_true(fabs(n - round(n)) < 1e-9);
    }
}

static void window_of_box(const mf_lattice *lattice, const float lo[3], const float hi[3], mf_status expected,
                          mf_grid *out, mf_error *err)
{
    mf_mesh *box = mf_test_make_box(lo, hi);
    assert_int_equal(mf_grid_window(lattice, box, out, err), expected);
    mf_mesh_free(box);
}

static void test_window_is_the_box_plus_margin_on_the_lattice(void **state)
{
    (void)state;
    const mf_lattice lattice = {{0.05, -0.1, 0.2}, 0.1, 2, 0};
    mf_grid window;
    mf_error err;
    /* x: 0.31 .. 0.52 touches voxels 2 .. 4 (corners 0.25 .. 0.55), plus 2 a side;
     * y: -0.1 .. 0.2 exactly on lattice planes: voxels 0 .. 2, no extra one;
     * z: flat at 0.26: one voxel inside the margins. */
    const float lo[3] = {0.31f, -0.1f, 0.26f}, hi[3] = {0.52f, 0.2f, 0.26f};
    window_of_box(&lattice, lo, hi, MF_OK, &window, &err);
    expect_on_lattice(&lattice, &window);
    assert_int_equal(window.dims[0], 3 + 4);
    assert_int_equal(window.dims[1], 3 + 4);
    assert_int_equal(window.dims[2], 1 + 4);
    assert_true(fabs(window.origin[0] - 0.05) < 1e-12); /* voxel 2 - margin 2 */
    assert_true(fabs(window.origin[1] - (-0.3)) < 1e-12);
    assert_true(fabs(window.origin[2] - 0.0) < 1e-12);
    /* The box lies the margin inside the window on every side. */
    const double corner_lo[3] = {lo[0], lo[1], lo[2]}, corner_hi[3] = {hi[0], hi[1], hi[2]};
    double v[3], w[3];
    mf_grid_world_to_voxel(&window, corner_lo, v);
    mf_grid_world_to_voxel(&window, corner_hi, w);
    for (int a = 0; a < 3; a++) {
        assert_true(v[a] >= 2 - 0.5 - 1e-6);
        assert_true(w[a] <= window.dims[a] - 2 - 0.5 + 1e-6);
    }
    /* The same box moved by whole voxels: the same dims, the origin moved with it. */
    const float lo2[3] = {lo[0] + 0.7f, lo[1] - 0.3f, lo[2] + 1.0f}, hi2[3] = {hi[0] + 0.7f, hi[1] - 0.3f, hi[2] + 1.0f};
    mf_grid moved;
    window_of_box(&lattice, lo2, hi2, MF_OK, &moved, &err);
    expect_on_lattice(&lattice, &moved);
    const double steps[3] = {7, -3, 10};
    for (int a = 0; a < 3; a++) {
        assert_int_equal(moved.dims[a], window.dims[a]);
        assert_true(fabs(moved.origin[a] - window.origin[a] - steps[a] * 0.1) < 1e-6);
    }
    /* A margin of 0 is no margin. */
    mf_lattice bare = lattice;
    bare.margin = 0;
    window_of_box(&bare, lo, hi, MF_OK, &window, &err);
    assert_int_equal(window.dims[0], 3);
    assert_int_equal(window.dims[2], 1);
}

static void test_window_refusals(void **state)
{
    (void)state;
    mf_lattice lattice = {{0, 0, 0}, 0.01, 8, 1 << 20};
    mf_grid window;
    mf_error err;
    const float lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
    /* 116^3 voxels need more than 1 MiB. */
    window_of_box(&lattice, lo, hi, MF_ERROR_LIMIT, &window, &err);
    assert_non_null(strstr(err.message, "116 x 116 x 116 voxels would need up to"));
    /* Over 2^31 voxels from the origin. */
    lattice.max_memory = 0;
    const float far_lo[3] = {3e7f, 0, 0}, far_hi[3] = {3e7f + 0.1f, 0.1f, 0.1f};
    window_of_box(&lattice, far_lo, far_hi, MF_ERROR_LIMIT, &window, &err);
    assert_non_null(strstr(err.message, "from the lattice origin"));
    /* A bad lattice, an empty mesh. */
    lattice.voxel_size = 0;
    window_of_box(&lattice, lo, hi, MF_ERROR_INVALID, &window, &err);
    lattice.voxel_size = 0.1;
    mf_mesh *empty = NULL;
    assert_int_equal(mf_mesh_create(0, 0, 0, &empty, &err), MF_OK);
    assert_int_equal(mf_grid_window(&lattice, empty, &window, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "no vertices"));
    mf_mesh_free(empty);
}

/* The voxel size follows the body: the median of the frames' own sizes, so
 * a far frame or a long path changes neither it nor the windows' size. */
static void test_voxel_size_is_the_median_frame_size(void **state)
{
    (void)state;
    float lo[15], hi[15];
    const float sizes[5] = {1.0f, 1.2f, 1.1f, 0.9f, 1.3f};
    for (int i = 0; i < 5; i++)
        for (int a = 0; a < 3; a++) {
            lo[3 * i + a] = 40.0f * (float)i * (a == 0); /* 40 units a frame along x */
            hi[3 * i + a] = lo[3 * i + a] + sizes[i] * (a == 1 ? 2.0f : 1.0f);
        }
    mf_grid_options opt;
    mf_grid_options_default(&opt);
    mf_sequence_grid fit;
    mf_error err;
    assert_int_equal(mf_grid_fit_frames(lo, hi, 5, NULL, &opt, &fit, &err), MF_OK);
    assert_true(fabs(fit.lattice.voxel_size - 2.2 / 112) < 1e-6); /* the median 1.1, 2.2 tall */
    assert_true(fit.largest[1] <= 128 * 1.3 / 1.1 + 1);
    assert_int_equal(fit.far_count, 0); /* steady motion, however fast */
    /* An explicit voxel size wins. */
    opt.voxel_size = 0.05;
    assert_int_equal(mf_grid_fit_frames(lo, hi, 5, NULL, &opt, &fit, &err), MF_OK);
    assert_true(fit.lattice.voxel_size == 0.05);
    /* A frame whose window exceeds the memory limit is named. */
    opt.voxel_size = 0;
    opt.max_memory = 2e6;
    assert_int_equal(mf_grid_fit_frames(lo, hi, 5, NULL, &opt, &fit, &err), MF_ERROR_LIMIT);
    assert_non_null(strstr(err.message, "frame "));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_resolution_fits_longest_side_with_margin),
        cmocka_unit_test(test_world_voxel_round_trip_and_centres),
        cmocka_unit_test(test_voxel_size_and_margin_options),
        cmocka_unit_test(test_rejects_bad_bounds_and_options),
        cmocka_unit_test(test_refuses_absurd_sizes_before_allocating),
        cmocka_unit_test(test_window_is_the_box_plus_margin_on_the_lattice),
        cmocka_unit_test(test_window_refusals),
        cmocka_unit_test(test_voxel_size_is_the_median_frame_size),
    };
    return MF_TEST_RUN(tests);
}
