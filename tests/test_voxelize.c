/* Tests for parity-count voxelization (voxelize.c). */
#include "test_support.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/mathx.h"
#include "shapes.h"
#include "volume/volume_internal.h"

/* A grid whose voxel coordinates equal world coordinates: origin -0.5, size 1. */
static mf_grid unit_grid(int n)
{
    mf_grid grid = {{-0.5, -0.5, -0.5}, 1.0, {n, n, n}};
    return grid;
}

static mf_grid fitted_grid(const mf_mesh *mesh, int resolution)
{
    float lo[3], hi[3];
    mf_mesh_compute_bounds(mesh, lo, hi);
    mf_grid_options opt;
    mf_grid_options_default(&opt);
    opt.resolution = resolution;
    mf_grid grid;
    assert_int_equal(mf_grid_fit(lo, hi, &opt, &grid, NULL), MF_OK);
    return grid;
}

static mf_volume *voxelize(const mf_mesh *mesh, const mf_grid *grid, int directions, int no_surface)
{
    mf_voxelize_options opt;
    mf_voxelize_options_default(&opt);
    if (directions) /* 0 here: the default */
        opt.directions = directions;
    opt.no_surface = no_surface;
    mf_volume *vol = NULL;
    mf_error err;
    mf_status status = mf_volume_build(mesh, grid, &opt, &vol, &err);
    if (status != MF_OK)
        print_error("mf_volume_build: %s\n", err.message);
    assert_int_equal(status, MF_OK);
    return vol;
}

static double inside_volume(const mf_volume *vol)
{
    double s = vol->grid.voxel_size;
    return (double)vol->inside_count * s * s * s;
}

/* Checks the lists against the occupancy grid by brute force. */
static void check_lists(const mf_volume *vol)
{
    const int32_t *d = vol->grid.dims;
    size_t occupied = 0, surface = 0;
    for (int k = 0; k < d[2]; k++)
        for (int j = 0; j < d[1]; j++)
            for (int i = 0; i < d[0]; i++) {
                size_t idx = (size_t)i + (size_t)d[0] * ((size_t)j + (size_t)d[1] * (size_t)k);
                assert_true(vol->occupancy[idx] <= 1);
                if (!vol->occupancy[idx])
                    continue;
                assert_true(occupied < vol->occupied_count);
                assert_int_equal(vol->occupied[occupied++], idx);
                int border = i == 0 || j == 0 || k == 0 || i == d[0] - 1 || j == d[1] - 1 || k == d[2] - 1;
                int open = border || !vol->occupancy[idx - 1] || !vol->occupancy[idx + 1] ||
                           !vol->occupancy[idx - d[0]] || !vol->occupancy[idx + d[0]] ||
                           !vol->occupancy[idx - (size_t)d[0] * d[1]] || !vol->occupancy[idx + (size_t)d[0] * d[1]];
                if (open) {
                    assert_true(surface < vol->surface_count);
                    assert_int_equal(vol->surface[surface++], idx);
                }
            }
    assert_int_equal(occupied, vol->occupied_count);
    assert_int_equal(surface, vol->surface_count);
    assert_true(vol->inside_count <= vol->occupied_count);
}

static int occupied_at(const mf_volume *vol, int i, int j, int k)
{
    const int32_t *d = vol->grid.dims;
    return vol->occupancy[(size_t)i + (size_t)d[0] * ((size_t)j + (size_t)d[1] * (size_t)k)];
}

/* Number of 6-connected components of the occupied voxels. */
static size_t count_components(const mf_volume *vol)
{
    const int32_t *d = vol->grid.dims;
    size_t total = mf_grid_voxel_count(&vol->grid), components = 0;
    uint8_t *seen = calloc(total, 1);
    uint32_t *stack = malloc((vol->occupied_count + 1) * sizeof *stack);
    assert_non_null(seen);
    assert_non_null(stack);
    for (size_t n = 0; n < vol->occupied_count; n++) {
        uint32_t start = vol->occupied[n];
        if (seen[start])
            continue;
        components++;
        size_t top = 0;
        stack[top++] = start;
        seen[start] = 1;
        while (top) {
            uint32_t v = stack[--top];
            int i = (int)(v % (uint32_t)d[0]), j = (int)(v / (uint32_t)d[0] % (uint32_t)d[1]);
            int k = (int)(v / ((uint32_t)d[0] * (uint32_t)d[1]));
            const int step[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
            for (int m = 0; m < 6; m++) {
                int a = i + step[m][0], b = j + step[m][1], c = k + step[m][2];
                if (a < 0 || b < 0 || c < 0 || a >= d[0] || b >= d[1] || c >= d[2])
                    continue;
                uint32_t w = (uint32_t)a + (uint32_t)d[0] * ((uint32_t)b + (uint32_t)d[1] * (uint32_t)c);
                if (vol->occupancy[w] && !seen[w]) {
                    seen[w] = 1;
                    stack[top++] = w;
                }
            }
        }
    }
    free(seen);
    free(stack);
    return components;
}

/* Faces on voxel-centre planes: the tie rule keeps centres c with 2 < c <= 10
 * in every direction (8^3), and the surface voxels add the face layers (9^3). */
static void test_cube_on_centre_planes_is_exact(void **state)
{
    (void)state;
    const double lo[3] = {2, 2, 2}, hi[3] = {10, 10, 10};
    mf_grid grid = unit_grid(14);
    for (int divisions = 1; divisions <= 8; divisions *= 2) {
        /* divisions 8: every mesh edge and vertex lies on a ray */
        mf_mesh *cube = mf_shape_box(lo, hi, divisions);
        for (int directions = 1; directions <= 3; directions++) {
            mf_volume *vol = voxelize(cube, &grid, directions, 1);
            assert_int_equal(vol->inside_count, 512);
            assert_int_equal(vol->occupied_count, 512);
            for (int k = 0; k < 14; k++)
                for (int j = 0; j < 14; j++)
                    for (int i = 0; i < 14; i++) {
                        int expect = i > 2 && i <= 10 && j > 2 && j <= 10 && k > 2 && k <= 10;
                        assert_int_equal(occupied_at(vol, i, j, k), expect);
                    }
            check_lists(vol);
            mf_volume_free(vol);
        }
        mf_volume *vol = voxelize(cube, &grid, 0, 0);
        assert_int_equal(vol->inside_count, 512);
        assert_int_equal(vol->occupied_count, 729);
        for (int k = 0; k < 14; k++)
            for (int j = 0; j < 14; j++)
                for (int i = 0; i < 14; i++) {
                    int expect = i >= 2 && i <= 10 && j >= 2 && j <= 10 && k >= 2 && k <= 10;
                    assert_int_equal(occupied_at(vol, i, j, k), expect);
                }
        check_lists(vol);
        assert_int_equal(vol->surface_count, 729 - 7 * 7 * 7);
        mf_volume_free(vol);
        mf_mesh_free(cube);
    }
}


/* Two boxes sharing part of a face, all on voxel-centre planes: the shared
 * face is crossed twice (leave one box, enter the other) and the union stays
 * solid; exact count 6^3 + 4^3 for every choice of directions. */
static void test_touching_boxes_on_lattice_are_exact(void **state)
{
    (void)state;
    const double alo[3] = {2, 2, 2}, ahi[3] = {8, 8, 8}, blo[3] = {8, 3, 3}, bhi[3] = {12, 7, 7};
    mf_mesh *a = mf_shape_box(alo, ahi, 3), *b = mf_shape_box(blo, bhi, 4);
    mf_mesh *both = mf_shape_merge(a, b);
    mf_grid grid = unit_grid(16);
    for (int directions = 1; directions <= 3; directions++) {
        mf_volume *vol = voxelize(both, &grid, directions, 1);
        assert_int_equal(vol->inside_count, 216 + 64);
        for (int k = 0; k < 16; k++)
            for (int j = 0; j < 16; j++)
                for (int i = 0; i < 16; i++) {
                    int in_a = i > 2 && i <= 8 && j > 2 && j <= 8 && k > 2 && k <= 8;
                    int in_b = i > 8 && i <= 12 && j > 3 && j <= 7 && k > 3 && k <= 7;
                    assert_int_equal(occupied_at(vol, i, j, k), in_a || in_b);
                }
        mf_volume_free(vol);
    }
    mf_mesh_free(a);
    mf_mesh_free(b);
    mf_mesh_free(both);
}

static mf_mesh *octahedron(double c, double r)
{
    mf_mesh *m = NULL;
    assert_int_equal(mf_mesh_create(6, 8, 0, &m, NULL), MF_OK);
    for (int v = 0; v < 6; v++)
        for (int a = 0; a < 3; a++)
            m->positions[3 * v + a] = (float)(c + (a == v / 2 ? (v % 2 ? -r : r) : 0));
    for (int t = 0; t < 8; t++) {
        uint32_t x = t & 1, y = 2 + ((t >> 1) & 1), z = 4 + ((t >> 2) & 1);
        /* (+x, +y, +z) is counter-clockwise from outside; each minus flips it */
        int flip = (int)(x + (y - 2) + (z - 4)) % 2;
        m->triangles[3 * t] = x;
        m->triangles[3 * t + 1] = flip ? z : y;
        m->triangles[3 * t + 2] = flip ? y : z;
    }
    assert_true(mf_shape_signed_volume(m) > 0);
    return m;
}

/* Every edge and vertex of this octahedron lies on rays: a ray counted twice
 * or missed would flip a whole column. Only voxels exactly on the faces
 * depend on the tie rule. */
static void test_rays_through_edges_and_vertices_count_once(void **state)
{
    (void)state;
    const int c = 10, r = 7;
    mf_mesh *m = octahedron(c, r);
    mf_grid grid = unit_grid(21);
    for (int directions = 1; directions <= 3; directions++) {
        mf_volume *vol = voxelize(m, &grid, directions, 1);
        for (int k = 0; k < 21; k++)
            for (int j = 0; j < 21; j++)
                for (int i = 0; i < 21; i++) {
                    int l1 = abs(i - c) + abs(j - c) + abs(k - c);
                    if (l1 < r)
                        assert_int_equal(occupied_at(vol, i, j, k), 1);
                    else if (l1 > r)
                        assert_int_equal(occupied_at(vol, i, j, k), 0);
                }
        mf_volume_free(vol);
    }
    mf_mesh_free(m);
}

typedef struct solid_case {
    const char *name;
    mf_mesh *mesh;
    double volume;       /* analytic */
    double tolerance[3]; /* relative, at 32^3, 64^3, 128^3 */
} solid_case;

/* Inside volume against the analytic value. Tolerances (relative):
 *   resolution     32     64    128
 *   sphere         4%     1%     1%
 *   torus         15%     3%     1%   (the tube is 3.7 voxels across at 32)
 *   cube           1%     1%     1%   (faces on voxel boundaries: exact up to rounding)
 *   two boxes     35%     6%     1%   (the small box is 14 voxels long at 64) */
static void test_analytic_solids_have_their_volume(void **state)
{
    (void)state;
    const double centre[3] = {0.13, -0.21, 0.37};
    const double cube_lo[3] = {-0.6, -0.2, 0.1}, cube_hi[3] = {0.6, 1.0, 1.3};
    const double a_lo[3] = {0, 0, 0}, a_hi[3] = {1, 1, 1}, b_lo[3] = {1, 0.2, 0.13}, b_hi[3] = {1.6, 0.8, 0.77};
    mf_mesh *a = mf_shape_box(a_lo, a_hi, 3), *b = mf_shape_box(b_lo, b_hi, 2);
    solid_case cases[] = {
        {"ico sphere", mf_shape_ico_sphere(centre, 0.8, 5), 4.0 / 3.0 * MF_PI * 0.8 * 0.8 * 0.8, {0.04, 0.01, 0.01}},
        {"uv sphere", mf_shape_uv_sphere(centre, 1.3, 128, 64), 4.0 / 3.0 * MF_PI * 1.3 * 1.3 * 1.3,
         {0.04, 0.01, 0.01}},
        {"torus", mf_shape_torus(centre, 1.0, 0.3, 192, 96), 2 * MF_PI * MF_PI * 1.0 * 0.3 * 0.3, {0.15, 0.03, 0.01}},
        {"cube", mf_shape_box(cube_lo, cube_hi, 2), 1.2 * 1.2 * 1.2, {0.01, 0.01, 0.01}},
        {"two touching boxes", mf_shape_merge(a, b), 1.0 + 0.6 * 0.6 * 0.64, {0.35, 0.06, 0.01}},
    };
    mf_mesh_free(a);
    mf_mesh_free(b);
    const int resolutions[3] = {32, 64, 128};
    for (size_t n = 0; n < sizeof cases / sizeof cases[0]; n++) {
        assert_non_null(cases[n].mesh);
        assert_true(mf_shape_signed_volume(cases[n].mesh) > 0);
        for (int r = 0; r < 3; r++) {
            mf_grid grid = fitted_grid(cases[n].mesh, resolutions[r]);
            mf_volume *vol = voxelize(cases[n].mesh, &grid, 0, 0);
            double error = inside_volume(vol) / cases[n].volume - 1;
            print_message("%-20s %3d^3: inside volume error %+.3f%%\n", cases[n].name, resolutions[r], 100 * error);
            assert_true(fabs(error) <= cases[n].tolerance[r]);
            /* The surface voxels only add to the solid. */
            assert_true(vol->occupied_count > vol->inside_count);
            if (r == 1)
                check_lists(vol);
            assert_int_equal(count_components(vol), 1);
            mf_volume_free(vol);
        }
        mf_mesh_free(cases[n].mesh);
    }
}

/* A cube in a general orientation (no face on any lattice plane). */
static void test_rotated_cube_keeps_its_volume(void **state)
{
    (void)state;
    const double lo[3] = {-0.5, -0.5, -0.5}, hi[3] = {0.5, 0.5, 0.5};
    mf_mesh *cube = mf_shape_box(lo, hi, 4);
    double q[4], m[9];
    mf_quat_from_euler_xyz(q, 0.4, -0.7, 1.1);
    mf_quat_to_matrix(q, m);
    for (uint32_t i = 0; i < cube->vertex_count; i++) {
        double p[3] = {cube->positions[3 * i], cube->positions[3 * i + 1], cube->positions[3 * i + 2]}, out[3];
        mf_mat3_apply(m, p, out);
        for (int a = 0; a < 3; a++)
            cube->positions[3 * i + a] = (float)out[a];
    }
    mf_grid grid = fitted_grid(cube, 128);
    mf_volume *vol = voxelize(cube, &grid, 0, 0);
    double error = inside_volume(vol) / mf_shape_signed_volume(cube) - 1;
    print_message("rotated cube 128^3: inside volume error %+.3f%%\n", 100 * error);
    assert_true(fabs(error) < 0.01);
    mf_volume_free(vol);
    mf_mesh_free(cube);
}

/* The triangle of a sphere around the origin that lies farthest along +x. */
static uint32_t triangle_facing_x(const mf_mesh *sphere)
{
    uint32_t facing_x = 0;
    double best = -1;
    for (uint32_t t = 0; t < sphere->triangle_count; t++) {
        double x = 0;
        for (int c = 0; c < 3; c++)
            x += sphere->positions[3 * sphere->triangles[3 * t + c]];
        if (x > best) {
            best = x;
            facing_x = t;
        }
    }
    return facing_x;
}

/* One triangle missing: the rays through the hole see an odd count and vote
 * nothing, the other two directions keep the voxels inside. */
static void test_hole_is_voted_solid(void **state)
{
    (void)state;
    const double centre[3] = {0, 0, 0};
    mf_mesh *sphere = mf_shape_ico_sphere(centre, 1.0, 2); /* 320 triangles: a big hole */
    uint32_t facing_x = triangle_facing_x(sphere);
    mf_mesh *holed = mf_shape_remove_triangle(sphere, facing_x);
    mf_grid grid = fitted_grid(sphere, 64);
    mf_volume *closed = voxelize(sphere, &grid, 0, 1);
    mf_volume *x_only = voxelize(holed, &grid, 1, 1); /* rays along x only: a tunnel */
    mf_volume *voted = voxelize(holed, &grid, 0, 1);
    print_message("closed %zu, holed with x rays only %zu, holed with 3 directions %zu\n", closed->inside_count,
                  x_only->inside_count, voted->inside_count);
    assert_true(x_only->inside_count < closed->inside_count * 0.99);
    assert_true(voted->inside_count >= closed->inside_count * 0.999);
    assert_true(voted->inside_count <= closed->inside_count);
    /* The voxel in the middle of the tunnel behind the hole is inside. */
    double behind[3] = {0, 0, 0}, voxel[3];
    for (int c = 0; c < 3; c++)
        for (int a = 1; a < 3; a++)
            behind[a] += sphere->positions[3 * sphere->triangles[3 * facing_x + c] + a] / 3.0;
    mf_grid_world_to_voxel(&grid, behind, voxel);
    int ci = (int)lround(voxel[0]), cj = (int)lround(voxel[1]), ck = (int)lround(voxel[2]);
    assert_int_equal(occupied_at(voted, ci, cj, ck), 1);
    assert_int_equal(occupied_at(x_only, ci, cj, ck), 0);
    /* With x and y rays, there only y says inside: a tie is not a majority. */
    mf_volume *two = voxelize(holed, &grid, 2, 1);
    mf_volume *closed_two = voxelize(sphere, &grid, 2, 1);
    assert_int_equal(occupied_at(two, ci, cj, ck), 0);
    assert_int_equal(occupied_at(closed_two, ci, cj, ck), 1);
    assert_true(two->inside_count < closed_two->inside_count);
    mf_volume_free(two);
    mf_volume_free(closed_two);
    mf_volume_free(closed);
    mf_volume_free(x_only);
    mf_volume_free(voted);
    mf_mesh_free(sphere);
    mf_mesh_free(holed);
}

/* A ball inside a sphere with a hole facing +x, on the axis of the tunnel:
 * a ray along x through the hole crosses the far wall once and the ball
 * twice, 3 crossings. An odd count says the ray leaked, so it votes nothing;
 * pairing its first two crossings instead would fill the tunnel between the
 * far wall and the ball. With 3 directions the other two keep the tunnel
 * solid and the ball a cavity (nested shells of one orientation). */
static void test_ray_with_three_crossings_votes_nothing(void **state)
{
    (void)state;
    const double centre[3] = {0, 0, 0};
    mf_mesh *sphere = mf_shape_ico_sphere(centre, 1.0, 2);
    uint32_t facing_x = triangle_facing_x(sphere);
    double axis[3] = {0, 0, 0}; /* (0, y, z) of the hole's centre */
    for (int c = 0; c < 3; c++)
        for (int a = 1; a < 3; a++)
            axis[a] += sphere->positions[3 * sphere->triangles[3 * facing_x + c] + a] / 3.0;
    mf_mesh *holed = mf_shape_remove_triangle(sphere, facing_x);
    mf_mesh *ball = mf_shape_ico_sphere(axis, 0.3, 2);
    mf_mesh *nested = mf_shape_merge(holed, ball);
    mf_grid grid = fitted_grid(sphere, 64);
    mf_volume *x_only = voxelize(nested, &grid, 1, 1);
    mf_volume *voted = voxelize(nested, &grid, 0, 1);
    mf_volume *holed_x_only = voxelize(holed, &grid, 1, 1);
    print_message("holed sphere and ball: x rays only %zu inside, 3 directions %zu; holed sphere alone, x rays %zu\n",
                  x_only->inside_count, voted->inside_count, holed_x_only->inside_count);
    /* Between the far wall (x = -1) and the ball (x = -0.3), on the axis. */
    const double probes[3][3] = {{-0.6, axis[1], axis[2]}, {-0.8, axis[1], axis[2]}, {-0.45, axis[1], axis[2]}};
    for (int p = 0; p < 3; p++) {
        double voxel[3];
        mf_grid_world_to_voxel(&grid, probes[p], voxel);
        int ci = (int)lround(voxel[0]), cj = (int)lround(voxel[1]), ck = (int)lround(voxel[2]);
        assert_int_equal(occupied_at(x_only, ci, cj, ck), 0);
        assert_int_equal(occupied_at(holed_x_only, ci, cj, ck), 0);
        assert_int_equal(occupied_at(voted, ci, cj, ck), 1);
    }
    /* The ball's inside is a cavity along every direction. */
    double voxel[3];
    mf_grid_world_to_voxel(&grid, axis, voxel);
    assert_int_equal(occupied_at(voted, (int)lround(voxel[0]), (int)lround(voxel[1]), (int)lround(voxel[2])), 0);
    /* With x rays only, the ball's cavity is all that the ball changes off the tunnel. */
    assert_true(x_only->inside_count < holed_x_only->inside_count);
    mf_volume_free(x_only);
    mf_volume_free(voted);
    mf_volume_free(holed_x_only);
    mf_mesh_free(sphere);
    mf_mesh_free(holed);
    mf_mesh_free(ball);
    mf_mesh_free(nested);
}

/* Every triangle twice (own vertex copies, rotated corners): coincident
 * crossings of one orientation count once, so the solid is unchanged. */
static void test_duplicated_shell_is_solid(void **state)
{
    (void)state;
    const double centre[3] = {0.1, 0.2, 0.3};
    mf_mesh *sphere = mf_shape_uv_sphere(centre, 1.0, 48, 24);
    mf_mesh *doubled = mf_shape_duplicate_shell(sphere);
    mf_grid grid = fitted_grid(sphere, 64);
    mf_volume *once = voxelize(sphere, &grid, 0, 0), *twice = voxelize(doubled, &grid, 0, 0);
    print_message("inside %zu, occupied %zu\n", once->inside_count, once->occupied_count);
    assert_true(once->inside_count > 40000);
    assert_int_equal(twice->inside_count, once->inside_count);
    assert_int_equal(twice->occupied_count, once->occupied_count);
    assert_memory_equal(twice->occupancy, once->occupancy, mf_grid_voxel_count(&grid));
    mf_volume_free(once);
    mf_volume_free(twice);
    mf_mesh_free(sphere);
    mf_mesh_free(doubled);
}

/* Distance from p to triangle abc (closest point by regions, Ericson,
 * "Real-Time Collision Detection", 5.1.5). */
static double point_triangle_distance(const double p[3], const double a[3], const double b[3], const double c[3])
{
    double ab[3], ac[3], ap[3], bp[3], cp[3], q[3];
    mf_v3_sub(ab, b, a);
    mf_v3_sub(ac, c, a);
    mf_v3_sub(ap, p, a);
    double d1 = mf_v3_dot(ab, ap), d2 = mf_v3_dot(ac, ap);
    if (d1 <= 0 && d2 <= 0)
        return mf_v3_distance(p, a);
    mf_v3_sub(bp, p, b);
    double d3 = mf_v3_dot(ab, bp), d4 = mf_v3_dot(ac, bp);
    if (d3 >= 0 && d4 <= d3)
        return mf_v3_distance(p, b);
    double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        mf_v3_lerp(q, a, b, d1 / (d1 - d3));
        return mf_v3_distance(p, q);
    }
    mf_v3_sub(cp, p, c);
    double d5 = mf_v3_dot(ab, cp), d6 = mf_v3_dot(ac, cp);
    if (d6 >= 0 && d5 <= d6)
        return mf_v3_distance(p, c);
    double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        mf_v3_lerp(q, a, c, d2 / (d2 - d6));
        return mf_v3_distance(p, q);
    }
    double va = d3 * d6 - d5 * d4;
    if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
        mf_v3_lerp(q, b, c, (d4 - d3) / ((d4 - d3) + (d5 - d6)));
        return mf_v3_distance(p, q);
    }
    double denom = 1.0 / (va + vb + vc), v = vb * denom, w = vc * denom;
    for (int k = 0; k < 3; k++)
        q[k] = a[k] + ab[k] * v + ac[k] * w;
    return mf_v3_distance(p, q);
}

/* An open, flat, tilted sheet: every ray crosses it once at most, so nothing
 * is inside, only surface voxels. On a wavy sheet the surface voxels cover it
 * exactly: every voxel a sample of it lies in, and only voxels within half a
 * voxel diagonal of it. */
static void test_open_sheet_gives_surface_voxels_only(void **state)
{
    (void)state;
    const double corner[3] = {1.3, 2.1, 3.7}, eu[3] = {9.1, 2.3, 1.9}, ev[3] = {-1.7, 8.2, 3.1};
    mf_mesh *flat = mf_shape_sheet(corner, eu, ev, 5, 0.0);
    mf_grid grid = unit_grid(16);
    mf_volume *bare = voxelize(flat, &grid, 0, 1);
    assert_int_equal(bare->occupied_count, 0);
    mf_volume *flat_vol = voxelize(flat, &grid, 0, 0);
    assert_int_equal(flat_vol->inside_count, 0);
    assert_true(flat_vol->occupied_count > 100);
    check_lists(flat_vol);
    assert_int_equal(count_components(flat_vol), 1);
    mf_volume_free(flat_vol);
    mf_mesh_free(flat);
    /* A wavy one: its surface voxels, checked against samples and distances. */
    mf_mesh *sheet = mf_shape_sheet(corner, eu, ev, 6, 1.5);
    mf_volume *vol = voxelize(sheet, &grid, 0, 0);
    assert_int_equal(count_components(vol), 1);
    uint8_t *sampled = calloc(mf_grid_voxel_count(&grid), 1);
    for (uint32_t t = 0; t < sheet->triangle_count; t++) {
        double p[3][3];
        for (int c = 0; c < 3; c++)
            for (int a = 0; a < 3; a++)
                p[c][a] = sheet->positions[3 * sheet->triangles[3 * t + c] + a];
        const int n = 40;
        for (int i = 0; i <= n; i++)
            for (int j = 0; i + j <= n; j++) {
                double u = (double)i / n, v = (double)j / n, w = 1 - u - v, idx[3];
                for (int a = 0; a < 3; a++)
                    idx[a] = floor(u * p[0][a] + v * p[1][a] + w * p[2][a] + 0.5);
                size_t linear = (size_t)idx[0] + 16 * ((size_t)idx[1] + 16 * (size_t)idx[2]);
                sampled[linear] = 1;
                assert_int_equal(vol->occupancy[linear], 1);
            }
    }
    /* Each occupied voxel is close to the sheet (the box touches a triangle). */
    for (size_t n = 0; n < vol->occupied_count; n++) {
        uint32_t v = vol->occupied[n];
        double centre[3] = {v % 16, v / 16 % 16, v / 256};
        double nearest = INFINITY;
        for (uint32_t t = 0; t < sheet->triangle_count; t++) {
            double p[3][3];
            for (int c = 0; c < 3; c++)
                for (int a = 0; a < 3; a++)
                    p[c][a] = sheet->positions[3 * sheet->triangles[3 * t + c] + a];
            nearest = fmin(nearest, point_triangle_distance(centre, p[0], p[1], p[2]));
        }
        assert_true(nearest <= sqrt(3.0) / 2 + 1e-6);
    }
    free(sampled);
    mf_volume_free(bare);
    mf_volume_free(vol);
    mf_mesh_free(sheet);
}

/* A rod a fifth of a voxel thick, diagonal through the grid: missed by the
 * rays, kept whole by the surface voxels. */
static void test_thin_parts_are_kept(void **state)
{
    (void)state;
    const double lo[3] = {-0.1, -0.1, 0}, hi[3] = {0.1, 0.1, 14}, offset[3] = {3.3, 9.3, 3.3};
    mf_mesh *rod = mf_shape_box(lo, hi, 1);
    double q[4], m[9];
    mf_quat_from_euler_xyz(q, 0.5, 0.3, 0.2);
    mf_quat_to_matrix(q, m);
    for (uint32_t i = 0; i < rod->vertex_count; i++) {
        double p[3] = {rod->positions[3 * i], rod->positions[3 * i + 1], rod->positions[3 * i + 2]}, out[3];
        mf_mat3_apply(m, p, out);
        for (int a = 0; a < 3; a++)
            rod->positions[3 * i + a] = (float)(out[a] + offset[a]);
    }
    mf_grid grid = unit_grid(20);
    mf_volume *vol = voxelize(rod, &grid, 0, 0);
    assert_true(vol->inside_count <= 2);
    assert_true(vol->occupied_count >= 14);
    assert_int_equal(count_components(vol), 1);
    /* Both ends are in it. */
    const double ends[2][3] = {{0, 0, 0}, {0, 0, 14}};
    for (int e = 0; e < 2; e++) {
        double out[3];
        mf_mat3_apply(m, ends[e], out);
        assert_int_equal(occupied_at(vol, (int)lround(out[0] + offset[0]), (int)lround(out[1] + offset[1]),
                                     (int)lround(out[2] + offset[2])),
                         1);
    }
    mf_volume_free(vol);
    mf_mesh_free(rod);
}

static void test_rejects_bad_input(void **state)
{
    (void)state;
    const double lo[3] = {1, 1, 1}, hi[3] = {5, 5, 5};
    mf_mesh *box = mf_shape_box(lo, hi, 1);
    mf_grid grid = unit_grid(8);
    mf_volume *vol = (mf_volume *)&grid; /* must be reset to NULL on failure */
    mf_error err;
    mf_voxelize_options opt;
    mf_voxelize_options_default(&opt);
    opt.directions = 4;
    assert_int_equal(mf_volume_build(box, &grid, &opt, &vol, &err), MF_ERROR_INVALID);
    assert_null(vol);
    box->triangles[5] = box->vertex_count;
    assert_int_equal(mf_volume_build(box, &grid, NULL, &vol, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "triangle 1"));
    box->triangles[5] = 0;
    box->positions[4] = NAN;
    assert_int_equal(mf_volume_build(box, &grid, NULL, &vol, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "vertex 1"));
    box->positions[4] = 1e9f;
    assert_int_equal(mf_volume_build(box, &grid, NULL, &vol, &err), MF_ERROR_INVALID);
    box->positions[4] = 1;
    mf_grid bad = grid;
    bad.dims[1] = 0;
    assert_int_equal(mf_volume_build(box, &bad, NULL, &vol, &err), MF_ERROR_LIMIT);
    bad = grid;
    bad.voxel_size = 0;
    assert_int_equal(mf_volume_build(box, &bad, NULL, &vol, &err), MF_ERROR_INVALID);
    /* A mesh partly outside the grid is clipped, not refused. */
    const double big_lo[3] = {-3, 2, 2}, big_hi[3] = {4, 40, 4};
    mf_mesh *big = mf_shape_box(big_lo, big_hi, 1);
    assert_int_equal(mf_volume_build(big, &grid, NULL, &vol, &err), MF_OK);
    /* x in (-3, 4] -> 0..4, y (2, 40] -> 3..7, z (2, 4] -> 3..4 */
    assert_true(vol->inside_count == 5 * 5 * 2);
    mf_volume_free(vol);
    mf_mesh_free(big);
    mf_mesh_free(box);
    mf_volume_free(NULL);
}

/* The shared CesiumMan walk: every frame one 6-connected solid, the volume
 * steady (the README gives 0.0506 to 0.0518 m^3 by signed volume). */
static void test_cesiumman_frames_are_solid_and_stable(void **state)
{
    (void)state;
    const char *dir = mf_test_shared("cesiumman-walk/frames");
    MF_TEST_SKIP_UNLESS(dir != NULL);
    enum { FRAMES = 48 };
    char path[2200];
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    mf_mesh *meshes[FRAMES];
    for (int f = 0; f < FRAMES; f++) {
        snprintf(path, sizeof path, "%s/frame_%03d.ply", dir, f);
        mf_error err;
        assert_int_equal(mf_mesh_read(path, &meshes[f], NULL, &err), MF_OK);
        float mlo[3], mhi[3];
        mf_mesh_compute_bounds(meshes[f], mlo, mhi);
        for (int a = 0; a < 3; a++) {
            lo[a] = fminf(lo[a], mlo[a]);
            hi[a] = fmaxf(hi[a], mhi[a]);
        }
    }
    mf_grid grid;
    assert_int_equal(mf_grid_fit(lo, hi, NULL, &grid, NULL), MF_OK);
    double volumes[FRAMES], mean = 0;
    for (int f = 0; f < FRAMES; f++) {
        mf_volume *vol = voxelize(meshes[f], &grid, 0, 0);
        assert_int_equal(count_components(vol), 1);
        volumes[f] = inside_volume(vol);
        mean += volumes[f] / FRAMES;
        mf_volume_free(vol);
        mf_mesh_free(meshes[f]);
    }
    double lowest = INFINITY, highest = 0;
    for (int f = 0; f < FRAMES; f++) {
        lowest = fmin(lowest, volumes[f]);
        highest = fmax(highest, volumes[f]);
        assert_true(fabs(volumes[f] / mean - 1) < 0.03);
    }
    print_message("cesiumman at 128: inside volume %.5f .. %.5f m^3 (mean %.5f)\n", lowest, highest, mean);
    assert_true(mean > 0.0506 * 0.97 && mean < 0.0518 * 1.03);
}

/* The voxelize command is tested in tests/cli/voxelize.sh. */

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cube_on_centre_planes_is_exact),
        cmocka_unit_test(test_touching_boxes_on_lattice_are_exact),
        cmocka_unit_test(test_rays_through_edges_and_vertices_count_once),
        cmocka_unit_test(test_analytic_solids_have_their_volume),
        cmocka_unit_test(test_rotated_cube_keeps_its_volume),
        cmocka_unit_test(test_hole_is_voted_solid),
        cmocka_unit_test(test_ray_with_three_crossings_votes_nothing),
        cmocka_unit_test(test_duplicated_shell_is_solid),
        cmocka_unit_test(test_open_sheet_gives_surface_voxels_only),
        cmocka_unit_test(test_thin_parts_are_kept),
        cmocka_unit_test(test_rejects_bad_input),
        cmocka_unit_test(test_cesiumman_frames_are_solid_and_stable),
    };
    return MF_TEST_RUN(tests);
}
