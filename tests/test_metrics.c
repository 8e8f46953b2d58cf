/* Tests for the surface metrics (spatial.c, surface_compare.c): closest point on a triangle,
 * the nearest-surface index against brute force, sampling, Chamfer and
 * Hausdorff95 against analytic values, determinism across thread counts. */
#include "test_support.h"

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/mathx.h"
#include "shapes.h"
#include "model/model_internal.h"
#include "base/spatial_internal.h"

/* A small generator of our own so the tests do not depend on rand(). */
static uint64_t rng_state = 0x1234567ull;

static double uniform(double lo, double hi)
{
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return lo + (hi - lo) * (double)(z >> 11) * 0x1.0p-53;
}

static void random_point(double out[3], double extent)
{
    for (int k = 0; k < 3; k++)
        out[k] = uniform(-extent, extent);
}

/* An independent reference: project onto the plane; if the projection is
 * inside the triangle it is the answer, else the nearest of the three edges. */
static double segment_distance2(const double p[3], const double a[3], const double b[3])
{
    double ab[3], ap[3], q[3];
    mf_v3_sub(ab, b, a);
    mf_v3_sub(ap, p, a);
    double l2 = mf_v3_dot(ab, ab);
    double t = l2 > 0 ? mf_v3_dot(ap, ab) / l2 : 0;
    t = fmax(0, fmin(1, t));
    for (int k = 0; k < 3; k++)
        q[k] = a[k] + t * ab[k] - p[k];
    return mf_v3_dot(q, q);
}

static double reference_distance2(const double p[3], const double a[3], const double b[3], const double c[3])
{
    double ab[3], ac[3], ap[3], n[3];
    mf_v3_sub(ab, b, a);
    mf_v3_sub(ac, c, a);
    mf_v3_sub(ap, p, a);
    mf_v3_cross(n, ab, ac);
    double n2 = mf_v3_dot(n, n);
    if (n2 > 1e-20 * mf_v3_dot(ab, ab) * mf_v3_dot(ac, ac)) {
        /* Solve ap = u ab + v ac + h n in the plane by the Gram system. */
        double d00 = mf_v3_dot(ab, ab), d01 = mf_v3_dot(ab, ac), d11 = mf_v3_dot(ac, ac);
        double e0 = mf_v3_dot(ap, ab), e1 = mf_v3_dot(ap, ac);
        double det = d00 * d11 - d01 * d01;
        double u = (d11 * e0 - d01 * e1) / det, v = (d00 * e1 - d01 * e0) / det;
        if (u >= 0 && v >= 0 && u + v <= 1) {
            double h = mf_v3_dot(ap, n);
            return h * h / n2;
        }
    }
    double best = segment_distance2(p, a, b);
    best = fmin(best, segment_distance2(p, b, c));
    best = fmin(best, segment_distance2(p, c, a));
    return best;
}

static void random_triangle(double a[3], double b[3], double c[3])
{
    random_point(a, 2);
    random_point(b, 2);
    random_point(c, 2);
}

static void check_closest(const double p[3], const double a[3], const double b[3], const double c[3],
                          const double *expected)
{
    double q[3], w[3];
    double d2 = mf_triangle_closest_point(p, a, b, c, q, w);
    double ref = reference_distance2(p, a, b, c);
    /* The reported distance is the distance to the reported point. */
    double diff[3];
    mf_v3_sub(diff, p, q);
    assert_true(fabs(d2 - mf_v3_dot(diff, diff)) <= 1e-12 * (1 + d2));
    assert_true(fabs(sqrt(d2) - sqrt(ref)) <= 1e-9);
    /* The point lies on the triangle: valid barycentric weights that rebuild it. */
    assert_true(w[0] >= -1e-12 && w[1] >= -1e-12 && w[2] >= -1e-12);
    assert_true(fabs(w[0] + w[1] + w[2] - 1) < 1e-12);
    for (int k = 0; k < 3; k++)
        assert_true(fabs(w[0] * a[k] + w[1] * b[k] + w[2] * c[k] - q[k]) < 1e-9);
    if (expected)
        for (int k = 0; k < 3; k++)
            assert_true(fabs(q[k] - expected[k]) < 1e-9);
}

/* For each of the seven Voronoi regions of a triangle, points built to lie
 * in it must find the region's feature: the vertex, the foot on the edge, or
 * the foot on the face. */
static void test_closest_point_in_every_voronoi_region(void **state)
{
    (void)state;
    for (int trial = 0; trial < 2000; trial++) {
        double v[3][3], n[3], e[3][3];
        random_triangle(v[0], v[1], v[2]);
        for (int i = 0; i < 3; i++)
            mf_v3_sub(e[i], v[(i + 1) % 3], v[i]);
        mf_v3_cross(n, e[0], e[1]);
        if (mf_v3_normalize(n) < 1e-3)
            continue;
        for (int i = 0; i < 3; i++) {
            /* Vertex i: a direction with non-positive dot on both edges leaving it. */
            double out1[3], out2[3], dir[3], p[3];
            mf_v3_copy(out1, e[i]);
            mf_v3_scale(out2, e[(i + 2) % 3], -1.0);
            mf_v3_normalize(out1);
            mf_v3_normalize(out2);
            double s = uniform(0.01, 3), h = uniform(-2, 2), mix = uniform(0.05, 0.95);
            double side[3];
            for (int k = 0; k < 3; k++)
                side[k] = -(mix * out1[k] + (1 - mix) * out2[k]);
            mf_v3_normalize(side);
            for (int k = 0; k < 3; k++) {
                dir[k] = s * side[k] + h * n[k];
                p[k] = v[i][k] + dir[k];
            }
            if (mf_v3_dot(dir, out1) <= 0 && mf_v3_dot(dir, out2) <= 0)
                check_closest(p, v[0], v[1], v[2], v[i]);

            /* Edge i (v[i] to v[i+1]): foot at t, pushed outward in the plane. */
            double outward[3], foot[3];
            mf_v3_cross(outward, e[i], n);
            mf_v3_normalize(outward);
            double t = uniform(0.02, 0.98), away = uniform(0.01, 2);
            for (int k = 0; k < 3; k++) {
                foot[k] = v[i][k] + t * e[i][k];
                p[k] = foot[k] + away * outward[k] + h * n[k];
            }
            /* outward points away from the third vertex for counter-clockwise order. */
            double to_third[3];
            mf_v3_sub(to_third, v[(i + 2) % 3], foot);
            assert_true(mf_v3_dot(to_third, outward) < 0);
            check_closest(p, v[0], v[1], v[2], foot);
        }
        /* Face: an interior point lifted along the normal. */
        double w0 = uniform(0.01, 1), w1 = uniform(0.01, 1), w2 = uniform(0.01, 1), sum = w0 + w1 + w2;
        double inside[3], p[3], h = uniform(-3, 3);
        for (int k = 0; k < 3; k++) {
            inside[k] = (w0 * v[0][k] + w1 * v[1][k] + w2 * v[2][k]) / sum;
            p[k] = inside[k] + h * n[k];
        }
        check_closest(p, v[0], v[1], v[2], inside);
    }
}

static void test_closest_point_matches_reference_on_random_points(void **state)
{
    (void)state;
    for (int trial = 0; trial < 20000; trial++) {
        double a[3], b[3], c[3], p[3];
        random_triangle(a, b, c);
        random_point(p, 4);
        check_closest(p, a, b, c, NULL);
    }
    /* Degenerate triangles: collinear, two equal corners, all equal, a sliver. */
    for (int trial = 0; trial < 2000; trial++) {
        double a[3], b[3], c[3], p[3];
        random_point(a, 2);
        random_point(b, 2);
        random_point(p, 4);
        int kind = trial % 4;
        for (int k = 0; k < 3; k++) {
            if (kind == 0)
                c[k] = a[k] + 1.7 * (b[k] - a[k]);
            else if (kind == 1)
                c[k] = b[k];
            else if (kind == 2)
                c[k] = b[k] = a[k];
            else
                c[k] = a[k] + 0.4 * (b[k] - a[k]) + (k == 0 ? 1e-9 : 0);
        }
        check_closest(p, a, b, c, NULL);
    }
}

/* A triangle soup of random triangles, some degenerate. */
static mf_mesh *make_random_mesh(uint32_t triangles, double extent, double size)
{
    mf_mesh *mesh = NULL;
    assert_int_equal(mf_mesh_create(3 * triangles, triangles, 0, &mesh, NULL), MF_OK);
    for (uint32_t t = 0; t < triangles; t++) {
        double centre[3];
        random_point(centre, extent);
        for (int v = 0; v < 3; v++)
            for (int k = 0; k < 3; k++)
                mesh->positions[9 * t + 3 * (uint32_t)v + (uint32_t)k] =
                    (float)(centre[k] + (t % 17 == 0 && v == 2 ? 0 : uniform(-size, size)));
        if (t % 17 == 0) /* make the last corner equal the first: a zero-area triangle */
            memcpy(mesh->positions + 9 * t + 6, mesh->positions + 9 * t, 3 * sizeof(float));
        for (int v = 0; v < 3; v++)
            mesh->triangles[3 * t + (uint32_t)v] = 3 * t + (uint32_t)v;
    }
    return mesh;
}

/* An icosphere (tests/support/shapes.c): 20 * 4^subdivisions triangles. */
static mf_mesh *make_sphere(double radius, const double centre[3], int subdivisions)
{
    mf_mesh *mesh = mf_shape_ico_sphere(centre, radius, subdivisions);
    assert_non_null(mesh);
    return mesh;
}

static double brute_nearest(const mf_mesh *mesh, const double p[3], uint32_t *out_triangle)
{
    double best = INFINITY;
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        double c[3][3], q[3];
        for (int v = 0; v < 3; v++)
            for (int k = 0; k < 3; k++)
                c[v][k] = mesh->positions[3 * mesh->triangles[3 * t + (uint32_t)v] + (uint32_t)k];
        double d2 = mf_triangle_closest_point(p, c[0], c[1], c[2], q, NULL);
        if (d2 < best) {
            best = d2;
            *out_triangle = t;
        }
    }
    return sqrt(best);
}

static void check_index_against_brute_force(const mf_mesh *mesh, int queries, double extent)
{
    mf_surface_index *index = NULL;
    mf_error err;
    assert_int_equal(mf_surface_index_build(mesh, &index, &err), MF_OK);
    double *on_surface = malloc(3 * (size_t)queries * sizeof *on_surface);
    assert_non_null(on_surface);
    mf_surface_index_sample(index, (uint32_t)queries, 99, on_surface);
    for (int q = 0; q < queries; q++) {
        double p[3];
        if (q % 3 == 0)
            random_point(p, extent);           /* among the triangles */
        else if (q % 3 == 1)
            random_point(p, 4 * extent);       /* mostly outside the mesh's box */
        else
            mf_v3_copy(p, on_surface + 3 * q); /* on the surface itself */
        uint32_t brute_triangle = 0;
        double brute = brute_nearest(mesh, p, &brute_triangle);
        mf_surface_hit hit;
        assert_int_equal(mf_surface_index_nearest(index, p, INFINITY, &hit), 1);
        assert_true(hit.distance == brute);
        assert_int_equal(hit.triangle, brute_triangle);
        assert_true(fabs(mf_v3_distance(p, hit.point) - hit.distance) <= 1e-12 * (1 + hit.distance));
        /* A limit just above the distance finds the same; one at it finds nothing. */
        mf_surface_hit limited;
        assert_int_equal(mf_surface_index_nearest(index, p, brute * 1.000001 + 1e-12, &limited), 1);
        assert_true(limited.distance == brute && limited.triangle == brute_triangle);
        assert_int_equal(mf_surface_index_nearest(index, p, brute * (1 - 1e-9), &limited), 0);
    }
    free(on_surface);
    mf_surface_index_free(index);
}

static void test_index_nearest_equals_brute_force(void **state)
{
    (void)state;
    mf_mesh *soup = make_random_mesh(700, 1.0, 0.3);
    check_index_against_brute_force(soup, 1500, 1.0);
    mf_mesh_free(soup);
    mf_mesh *tiny = make_random_mesh(3, 1.0, 0.5);
    check_index_against_brute_force(tiny, 200, 1.0);
    mf_mesh_free(tiny);
    const double centre[3] = {0.5, -0.25, 2};
    mf_mesh *sphere = make_sphere(1.5, centre, 3);
    check_index_against_brute_force(sphere, 1500, 2.0);
    mf_mesh_free(sphere);
    /* Far from the origin, where rounding in the box and plane tests is largest. */
    const double far_centre[3] = {1e4, -2e4, 5e3};
    mf_mesh *far_sphere = make_sphere(1.0, far_centre, 3);
    check_index_against_brute_force(far_sphere, 600, 3e4);
    mf_mesh_free(far_sphere);
}

/* Triangles whose centroids all coincide (their Morton codes tie, so the
 * tree splits by position in the sort), and triangles ever closer to the
 * origin by halves (the codes differ in one bit after another: a deep,
 * lopsided tree). */
static mf_mesh *make_star(uint32_t triangles)
{
    mf_mesh *mesh = NULL;
    assert_int_equal(mf_mesh_create(3 * triangles, triangles, 0, &mesh, NULL), MF_OK);
    for (uint32_t t = 0; t < triangles; t++) {
        double angle = 2 * 3.14159265358979 * t / triangles, tilt = 0.3 * sin(3.0 * t);
        double u[3] = {cos(angle), sin(angle), tilt}, w[3] = {-sin(angle) * 0.4, cos(angle) * 0.4, 0.5};
        /* Corners c + u, c + w, c - u - w: centroid c = 0 for every triangle (up to rounding). */
        for (int k = 0; k < 3; k++) {
            mesh->positions[9 * t + (uint32_t)k] = (float)u[k];
            mesh->positions[9 * t + 3 + (uint32_t)k] = (float)w[k];
            mesh->positions[9 * t + 6 + (uint32_t)k] = (float)(-u[k] - w[k]);
        }
        for (uint32_t v = 0; v < 3; v++)
            mesh->triangles[3 * t + v] = 3 * t + v;
    }
    return mesh;
}

static mf_mesh *make_halving_strip(uint32_t triangles)
{
    mf_mesh *mesh = NULL;
    assert_int_equal(mf_mesh_create(3 * triangles, triangles, 0, &mesh, NULL), MF_OK);
    for (uint32_t t = 0; t < triangles; t++) {
        double x = ldexp(1.0, -(int)t), size = 0.3 * x;
        const double corner[3][3] = {{x, 0, 0}, {x + size, 0, 0.1 * size}, {x, size, 0}};
        for (uint32_t v = 0; v < 3; v++) {
            for (int k = 0; k < 3; k++)
                mesh->positions[9 * t + 3 * v + (uint32_t)k] = (float)corner[v][k];
            mesh->triangles[3 * t + v] = 3 * t + v;
        }
    }
    return mesh;
}

static void test_index_nearest_on_awkward_layouts(void **state)
{
    (void)state;
    /* One, two and five triangles: a root with a single leaf or a few. */
    for (uint32_t triangles = 1; triangles <= 5; triangles += triangles < 2 ? 1 : 3) {
        mf_mesh *few = make_random_mesh(triangles, 1.0, 0.5);
        if (triangles == 1)
            few->positions[8] += 0.5f; /* keep the lone triangle's area (make_random_mesh flattens triangle 0) */
        check_index_against_brute_force(few, 300, 1.0);
        mf_mesh_free(few);
    }
    mf_mesh *star = make_star(400);
    check_index_against_brute_force(star, 800, 1.5);
    mf_mesh_free(star);
    mf_mesh *strip = make_halving_strip(120);
    check_index_against_brute_force(strip, 800, 1.0);
    mf_mesh_free(strip);
    /* Copies of one triangle: every distance ties, the lowest index wins. */
    mf_mesh *one = make_random_mesh(1, 1.0, 0.5), *copies = NULL;
    one->positions[8] += 0.5f;
    assert_int_equal(mf_mesh_create(3, 64, 0, &copies, NULL), MF_OK);
    memcpy(copies->positions, one->positions, 9 * sizeof(float));
    for (uint32_t t = 0; t < 64; t++)
        for (uint32_t v = 0; v < 3; v++)
            copies->triangles[3 * t + v] = (v + t) % 3; /* the same corners, starting elsewhere */
    check_index_against_brute_force(copies, 200, 1.0);
    mf_mesh_free(one);
    mf_mesh_free(copies);
}

/* A point that is not finite is near nothing (and the search ends). */
static void test_index_nearest_of_a_point_that_is_not_finite(void **state)
{
    (void)state;
    mf_mesh *soup = make_random_mesh(50, 1.0, 0.3);
    mf_surface_index *index = NULL;
    assert_int_equal(mf_surface_index_build(soup, &index, NULL), MF_OK);
    const double points[3][3] = {{NAN, 0, 0}, {0, INFINITY, 0}, {0, 0, -INFINITY}};
    for (int i = 0; i < 3; i++) {
        mf_surface_hit hit;
        assert_int_equal(mf_surface_index_nearest(index, points[i], INFINITY, &hit), 0);
        assert_int_equal(mf_surface_index_nearest(index, points[i], 1.0, &hit), 0);
    }
    mf_surface_index_free(index);
    mf_mesh_free(soup);
}

/* The index's copy answers for one triangle exactly as the mesh does. */
static void test_index_projects_onto_one_triangle_like_the_mesh(void **state)
{
    (void)state;
    mf_mesh *soup = make_random_mesh(300, 1.0, 0.3);
    /* Slivers among them: a corner a hair off the opposite edge. */
    for (uint32_t t = 5; t < 300; t += 23)
        for (int k = 0; k < 3; k++)
            soup->positions[9 * t + 6 + (uint32_t)k] =
                0.5f * (soup->positions[9 * t + (uint32_t)k] + soup->positions[9 * t + 3 + (uint32_t)k]) +
                (k == 0 ? 1e-6f : 0.0f);
    mf_surface_index *index = NULL;
    assert_int_equal(mf_surface_index_build(soup, &index, NULL), MF_OK);
    int slivers = 0;
    for (uint32_t t = 0; t < soup->triangle_count; t++) {
        double c[3][3];
        for (int v = 0; v < 3; v++)
            for (int k = 0; k < 3; k++)
                c[v][k] = soup->positions[3 * soup->triangles[3 * t + (uint32_t)v] + (uint32_t)k];
        for (int q = 0; q < 5; q++) {
            double p[3], expected_point[3], expected_bary[3];
            random_point(p, 1.5);
            double d2 = mf_triangle_closest_point(p, c[0], c[1], c[2], expected_point, expected_bary);
            mf_surface_hit hit;
            mf_surface_index_project(index, t, p, &hit);
            assert_int_equal(hit.triangle, t);
            assert_true(hit.distance == sqrt(d2));
            assert_memory_equal(hit.point, expected_point, sizeof expected_point);
            assert_memory_equal(hit.barycentric, expected_bary, sizeof expected_bary);
        }
        /* The normal: the normalised cross product, or none for a sliver. */
        double ab[3], ac[3], n[3], normal[3];
        mf_v3_sub(ab, c[1], c[0]);
        mf_v3_sub(ac, c[2], c[0]);
        mf_v3_cross(n, ab, ac);
        int sliver = mf_v3_dot(n, n) <= 1e-10 * mf_v3_dot(ab, ab) * mf_v3_dot(ac, ac);
        int has = mf_surface_index_triangle_normal(index, t, normal);
        assert_int_equal(has, !sliver);
        if (sliver) {
            assert_true(normal[0] == 0 && normal[1] == 0 && normal[2] == 0);
            slivers++;
        } else {
            mf_v3_normalize(n);
            assert_memory_equal(normal, n, sizeof n);
        }
    }
    assert_true(slivers > 18); /* make_random_mesh's 18 flat ones, and some of the thin ones made here */
    mf_surface_index_free(index);
    mf_mesh_free(soup);
}

static void test_samples_lie_on_the_surface_and_follow_area(void **state)
{
    (void)state;
    /* Two triangles of area 0.5 and 1.5, far apart on the x axis. */
    mf_mesh *mesh = NULL;
    assert_int_equal(mf_mesh_create(6, 2, 0, &mesh, NULL), MF_OK);
    const float p[18] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 10, 0, 0, 13, 0, 0, 10, 1, 0};
    memcpy(mesh->positions, p, sizeof p);
    for (uint32_t i = 0; i < 6; i++)
        mesh->triangles[i] = i;
    mf_surface_index *index = NULL;
    assert_int_equal(mf_surface_index_build(mesh, &index, NULL), MF_OK);
    assert_true(fabs(mf_surface_index_area(index) - 2.0) < 1e-12);
    enum { COUNT = 40000 };
    double *points = malloc(3 * COUNT * sizeof *points), *again = malloc(3 * COUNT * sizeof *again);
    assert_non_null(points);
    assert_non_null(again);
    mf_surface_index_sample(index, COUNT, 5, points);
    mf_surface_index_sample(index, COUNT, 5, again);
    assert_memory_equal(points, again, 3 * COUNT * sizeof *points);
    int on_second = 0;
    double mean_y_first = 0;
    int first = 0;
    for (int i = 0; i < COUNT; i++) {
        const double *q = points + 3 * i;
        assert_true(q[2] == 0 && q[1] >= 0 && q[1] <= 1);
        if (q[0] >= 10) {
            on_second++;
            assert_true((q[0] - 10) / 3 + q[1] <= 1 + 1e-12);
        } else {
            first++;
            mean_y_first += q[1];
            assert_true(q[0] >= 0 && q[0] + q[1] <= 1 + 1e-12);
        }
    }
    /* 3/4 of the area is on the second triangle; 4 sigma is about 0.009. */
    assert_true(fabs((double)on_second / COUNT - 0.75) < 0.01);
    /* Uniform on a triangle: the mean is the centroid (y = 1/3). */
    assert_true(fabs(mean_y_first / first - 1.0 / 3.0) < 0.01);
    free(points);
    free(again);
    mf_surface_index_free(index);
    mf_mesh_free(mesh);
}

static void test_chamfer_of_a_mesh_with_itself_is_zero(void **state)
{
    (void)state;
    const double centre[3] = {3, 1, -2};
    mf_mesh *sphere = make_sphere(2.0, centre, 3);
    mf_surface_distance d;
    mf_error err;
    assert_int_equal(mf_surface_compare(sphere, sphere, NULL, &d, &err), MF_OK);
    assert_int_equal(d.samples, 20000);
    assert_true(d.chamfer <= 1e-9 * 2.0);
    assert_true(d.hausdorff95 <= 1e-9 * 2.0);
    assert_true(d.a_to_b.max <= 1e-9 * 2.0 && d.b_to_a.max <= 1e-9 * 2.0);
    /* The same surface with the triangles in another order and another corner first. */
    mf_mesh *shuffled = NULL;
    assert_int_equal(mf_mesh_copy(sphere, &shuffled, NULL), MF_OK);
    uint32_t n = shuffled->triangle_count;
    for (uint32_t t = 0; t < n; t++) {
        uint32_t s = (uint32_t)(uniform(0, 1) * n) % n;
        for (int k = 0; k < 3; k++) {
            uint32_t tmp = shuffled->triangles[3 * t + (uint32_t)k];
            shuffled->triangles[3 * t + (uint32_t)k] = shuffled->triangles[3 * s + (uint32_t)k];
            shuffled->triangles[3 * s + (uint32_t)k] = tmp;
        }
        uint32_t *tri = shuffled->triangles + 3 * t, first = tri[0];
        tri[0] = tri[1], tri[1] = tri[2], tri[2] = first;
    }
    assert_int_equal(mf_surface_compare(sphere, shuffled, NULL, &d, &err), MF_OK);
    assert_true(d.chamfer <= 1e-9 * 2.0 && d.hausdorff95 <= 1e-9 * 2.0);
    mf_mesh_free(shuffled);
    mf_mesh_free(sphere);
}

static mf_mesh *make_square(double z, double size)
{
    mf_mesh *mesh = NULL;
    assert_int_equal(mf_mesh_create(4, 2, 0, &mesh, NULL), MF_OK);
    const float p[12] = {0, 0, (float)z, (float)size, 0, (float)z, (float)size, (float)size, (float)z,
                         0, (float)size, (float)z};
    const uint32_t t[6] = {0, 1, 2, 0, 2, 3};
    memcpy(mesh->positions, p, sizeof p);
    memcpy(mesh->triangles, t, sizeof t);
    return mesh;
}

static void test_parallel_squares_are_their_offset_apart(void **state)
{
    (void)state;
    mf_mesh *low = make_square(0.0, 2.0), *high = make_square(0.375, 2.0);
    mf_metrics_options options = {5000, 7};
    mf_surface_distance d;
    assert_int_equal(mf_surface_compare(low, high, &options, &d, NULL), MF_OK);
    assert_int_equal(d.samples, 5000);
    assert_true(fabs(d.chamfer - 0.375) < 1e-12);
    assert_true(fabs(d.hausdorff95 - 0.375) < 1e-12);
    assert_true(fabs(d.a_to_b.mean - 0.375) < 1e-12 && fabs(d.b_to_a.max - 0.375) < 1e-12);
    mf_metrics_options defaults;
    mf_metrics_options_default(&defaults);
    assert_true(defaults.samples == 20000 && defaults.seed == 0);
    options.samples = 0; /* 0 means 0: nothing to compare, rejected */
    assert_int_equal(mf_surface_compare(low, high, &options, &d, NULL), MF_ERROR_INVALID);
    mf_mesh_free(low);
    mf_mesh_free(high);
}

static int compare_doubles(const void *x, const void *y)
{
    double a = *(const double *)x, b = *(const double *)y;
    return (a > b) - (a < b);
}

/* The directed figures are those of the seeded samples: the mean of their
 * distances, their nearest-rank 95th percentile (the ceil(0.95 n)-th
 * smallest) and their max, computed here from the same samples by sorting.
 * A tilted square over a flat one: every sample at its own distance. */
static void test_directed_figures_are_the_samples_mean_p95_and_max(void **state)
{
    (void)state;
    mf_mesh *flat = make_square(0.0, 2.0), *tilted = make_square(0.1, 2.0);
    for (int v = 0; v < 4; v++)
        tilted->positions[3 * v + 2] += 0.2f * tilted->positions[3 * v]; /* z = 0.1 + 0.2 x */
    const uint32_t samples[3] = {20, 101, 4000};
    for (int k = 0; k < 3; k++) {
        mf_metrics_options options = {samples[k], 11};
        mf_surface_distance d;
        assert_int_equal(mf_surface_compare(flat, tilted, &options, &d, NULL), MF_OK);
        mf_surface_index *from = NULL, *to = NULL;
        assert_int_equal(mf_surface_index_build(flat, &from, NULL), MF_OK);
        assert_int_equal(mf_surface_index_build(tilted, &to, NULL), MF_OK);
        double *points = malloc(3 * samples[k] * sizeof *points), *distances = malloc(samples[k] * sizeof *distances);
        assert_non_null(points);
        assert_non_null(distances);
        mf_surface_index_sample(from, samples[k], 11, points);
        double sum = 0;
        for (uint32_t i = 0; i < samples[k]; i++) {
            mf_surface_hit hit;
            assert_true(mf_surface_index_nearest(to, points + 3 * i, INFINITY, &hit));
            distances[i] = hit.distance;
            sum += hit.distance;
        }
        qsort(distances, samples[k], sizeof *distances, compare_doubles);
        size_t rank = (size_t)ceil(0.95 * samples[k]);
        print_message("%u samples: mean %.9f p95 %.9f max %.9f\n", samples[k], d.a_to_b.mean, d.a_to_b.p95,
                      d.a_to_b.max);
        assert_true(fabs(d.a_to_b.mean - sum / samples[k]) < 1e-12);
        assert_true(d.a_to_b.p95 == distances[rank - 1]);
        assert_true(d.a_to_b.max == distances[samples[k] - 1]);
        assert_true(d.a_to_b.p95 != distances[rank] || distances[rank] == distances[rank - 1]);
        free(points);
        free(distances);
        mf_surface_index_free(from);
        mf_surface_index_free(to);
    }
    mf_mesh_free(flat);
    mf_mesh_free(tilted);
}

static void test_concentric_spheres_are_the_radius_difference_apart(void **state)
{
    (void)state;
    const double centre[3] = {-1, 2, 0.5};
    /* 20480 faces: they sit at most about 2e-4 of the radius inside the sphere. */
    mf_mesh *inner = make_sphere(1.0, centre, 5), *outer = make_sphere(1.25, centre, 5);
    mf_surface_distance d;
    assert_int_equal(mf_surface_compare(inner, outer, NULL, &d, NULL), MF_OK);
    assert_true(fabs(d.chamfer - 0.25) < 1e-3);
    assert_true(fabs(d.a_to_b.mean - 0.25) < 1e-3 && fabs(d.b_to_a.mean - 0.25) < 1e-3);
    assert_true(fabs(d.hausdorff95 - 0.25) < 1e-3);
    mf_mesh_free(inner);
    mf_mesh_free(outer);
}

/* Mean distance from a face of the box [-1-d, 1+d]^3 to the box [-1, 1]^3:
 * the face's centre 2x2 is d away; its strips and corners lie farther,
 * sqrt(d^2 + s^2 (+ t^2)). Integrated with the midpoint rule. */
static double outer_face_mean_distance(double d)
{
    const int steps = 2000;
    double h = d / steps, strip = 0, corner = 0;
    for (int i = 0; i < steps; i++) {
        double s = (i + 0.5) * h;
        strip += sqrt(d * d + s * s) * h;
        for (int j = 0; j < steps; j++) {
            double t = (j + 0.5) * h;
            corner += sqrt(d * d + s * s + t * t) * h * h;
        }
    }
    double side = 2 + 2 * d;
    return (4.0 * d + 4.0 * 2.0 * strip + 4.0 * corner) / (side * side);
}

static void test_concentric_boxes_match_the_analytic_means(void **state)
{
    (void)state;
    const float inner_lo[3] = {-1, -1, -1}, inner_hi[3] = {1, 1, 1};
    const float outer_lo[3] = {-1.2f, -1.2f, -1.2f}, outer_hi[3] = {1.2f, 1.2f, 1.2f};
    mf_mesh *inner = mf_test_make_box(inner_lo, inner_hi), *outer = mf_test_make_box(outer_lo, outer_hi);
    mf_metrics_options options = {100000, 3};
    mf_surface_distance dist;
    assert_int_equal(mf_surface_compare(inner, outer, &options, &dist, NULL), MF_OK);
    double df = (double)1.2f - 1.0; /* the offset as the float mesh has it */
    /* Every point of the inner box is exactly d from the outer box. */
    assert_true(fabs(dist.a_to_b.mean - df) < 1e-6);
    assert_true(fabs(dist.a_to_b.max - df) < 1e-6);
    double expected = outer_face_mean_distance(df);
    /* The spread is small (standard deviation about 0.023 for a mean of 0.21),
     * so 100k samples give a standard error of about 3.5e-4 relative. */
    assert_true(fabs(dist.b_to_a.mean - expected) < 2e-3 * expected);
    assert_true(dist.b_to_a.max <= df * sqrt(3.0) + 1e-6);
    assert_true(fabs(dist.chamfer - 0.5 * (df + expected)) < 2e-3 * expected);
    mf_mesh_free(inner);
    mf_mesh_free(outer);
}

static void test_results_do_not_depend_on_the_thread_count(void **state)
{
    (void)state;
    const double c1[3] = {0, 0, 0}, c2[3] = {0.1, -0.05, 0.02};
    mf_mesh *a = make_sphere(1.0, c1, 3), *b = make_random_mesh(600, 1.0, 0.2);
    mf_mesh *c = make_sphere(0.9, c2, 3);
    mf_metrics_options options = {8000, 42};
    mf_surface_distance one, two, again, other_seed;
    int saved = omp_get_max_threads();
    omp_set_num_threads(1);
    assert_int_equal(mf_surface_compare(a, b, &options, &one, NULL), MF_OK);
    omp_set_num_threads(2);
    assert_int_equal(mf_surface_compare(a, b, &options, &two, NULL), MF_OK);
    assert_int_equal(mf_surface_compare(a, b, &options, &again, NULL), MF_OK);
    assert_memory_equal(&one, &two, sizeof one);
    assert_memory_equal(&one, &again, sizeof one);
    omp_set_num_threads(1);
    assert_int_equal(mf_surface_compare(a, c, &options, &one, NULL), MF_OK);
    omp_set_num_threads(2);
    assert_int_equal(mf_surface_compare(a, c, &options, &two, NULL), MF_OK);
    assert_memory_equal(&one, &two, sizeof one);
    omp_set_num_threads(saved);
    /* Another seed draws other samples: close, but not the same figures. */
    options.seed = 43;
    assert_int_equal(mf_surface_compare(a, c, &options, &other_seed, NULL), MF_OK);
    assert_true(other_seed.chamfer != one.chamfer);
    assert_true(fabs(other_seed.chamfer - one.chamfer) < 0.05 * one.chamfer);
    /* Swapping the meshes swaps the directions (and their seeds). */
    mf_surface_distance swapped;
    options.seed = 42;
    assert_int_equal(mf_surface_compare(c, a, &options, &swapped, NULL), MF_OK);
    assert_true(fabs(swapped.chamfer - one.chamfer) < 0.05 * one.chamfer);
    mf_mesh_free(a);
    mf_mesh_free(b);
    mf_mesh_free(c);
}

/* A real captured-like surface: the index agrees with brute force, and a
 * walking figure's consecutive frames are apart but close. */
static void test_cesiumman_frames(void **state)
{
    (void)state;
    const char *path0 = mf_test_shared("cesiumman-walk/frames/frame_000.ply");
    MF_TEST_SKIP_UNLESS(path0 != NULL);
    char first[2048];
    snprintf(first, sizeof first, "%s", path0);
    const char *path1 = mf_test_shared("cesiumman-walk/frames/frame_001.ply");
    MF_TEST_SKIP_UNLESS(path1 != NULL);
    mf_mesh *a = NULL, *b = NULL;
    mf_error err;
    assert_int_equal(mf_mesh_read(first, &a, NULL, &err), MF_OK);
    assert_int_equal(mf_mesh_read(path1, &b, NULL, &err), MF_OK);
    check_index_against_brute_force(b, 300, 1.0);
    mf_metrics_options options = {5000, 1};
    mf_surface_distance self, next;
    assert_int_equal(mf_surface_compare(a, a, &options, &self, &err), MF_OK);
    assert_int_equal(mf_surface_compare(a, b, &options, &next, &err), MF_OK);
    assert_true(self.chamfer < 1e-9);
    /* The figure is about 1.45 units tall; frames 1/24 s apart differ by a few thousandths. */
    print_message("frames 0 and 1: chamfer %.6f, hausdorff95 %.6f, means %.6f / %.6f\n", next.chamfer,
                  next.hausdorff95, next.a_to_b.mean, next.b_to_a.mean);
    /* Seeded samples: the figures are exact for a method; 2% leaves room for
     * summation order, not for another estimator (measured 0.002711, 0.009307). */
    assert_true(fabs(next.chamfer / 0.002711 - 1) < 0.02);
    assert_true(fabs(next.hausdorff95 / 0.009307 - 1) < 0.02);
    assert_true(fabs(next.chamfer - 0.5 * (next.a_to_b.mean + next.b_to_a.mean)) < 1e-15);
    assert_true(next.hausdorff95 >= next.a_to_b.mean && next.hausdorff95 >= next.b_to_a.mean);
    mf_mesh_free(a);
    mf_mesh_free(b);
}

static void test_bad_meshes_are_refused(void **state)
{
    (void)state;
    mf_mesh *mesh = NULL;
    mf_surface_index *index = NULL;
    mf_error err;
    assert_int_equal(mf_mesh_create(3, 1, 0, &mesh, NULL), MF_OK);
    const float flat[9] = {0, 0, 0, 1, 1, 1, 2, 2, 2};
    memcpy(mesh->positions, flat, sizeof flat);
    mesh->triangles[0] = 0, mesh->triangles[1] = 1, mesh->triangles[2] = 2;
    assert_int_equal(mf_surface_index_build(mesh, &index, &err), MF_ERROR_INVALID);
    assert_null(index);
    assert_non_null(strstr(err.message, "no area"));
    mesh->triangles[2] = 3;
    assert_int_equal(mf_surface_index_build(mesh, &index, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "triangle 0 uses vertex 3"));
    mesh->triangles[2] = 2;
    mesh->positions[4] = NAN;
    assert_int_equal(mf_surface_index_build(mesh, &index, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "vertex 1"));
    mf_mesh_free(mesh);
    assert_int_equal(mf_mesh_create(0, 0, 0, &mesh, NULL), MF_OK);
    mf_surface_distance d;
    assert_int_equal(mf_surface_compare(mesh, mesh, NULL, &d, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "no triangles"));
    mf_mesh_free(mesh);
    mf_surface_index_free(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_closest_point_in_every_voronoi_region),
        cmocka_unit_test(test_closest_point_matches_reference_on_random_points),
        cmocka_unit_test(test_index_nearest_equals_brute_force),
        cmocka_unit_test(test_index_nearest_on_awkward_layouts),
        cmocka_unit_test(test_index_nearest_of_a_point_that_is_not_finite),
        cmocka_unit_test(test_index_projects_onto_one_triangle_like_the_mesh),
        cmocka_unit_test(test_samples_lie_on_the_surface_and_follow_area),
        cmocka_unit_test(test_chamfer_of_a_mesh_with_itself_is_zero),
        cmocka_unit_test(test_parallel_squares_are_their_offset_apart),
        cmocka_unit_test(test_directed_figures_are_the_samples_mean_p95_and_max),
        cmocka_unit_test(test_concentric_spheres_are_the_radius_difference_apart),
        cmocka_unit_test(test_concentric_boxes_match_the_analytic_means),
        cmocka_unit_test(test_results_do_not_depend_on_the_thread_count),
        cmocka_unit_test(test_cesiumman_frames),
        cmocka_unit_test(test_bad_meshes_are_refused),
    };
    return MF_TEST_RUN(tests);
}
