/* Benchmark of the surface metrics (spatial.c, surface_compare.c): a 20,000-sample symmetric
 * Chamfer / Hausdorff95 comparison between two icospheres of about 20k
 * triangles each (one smooth, one bumpy and shifted), with one thread and
 * with all threads; the index build; nearest points within a radius from
 * the smooth sphere's vertices onto the bumpy one (what the refinement of
 * refine.c asks, vertex after vertex); and, for scale, what a brute-force
 * nearest-triangle search costs against the index on the same query
 * points. Times are the best of a few runs, on both sides of every ratio.
 * Usage: bench_metrics [SUBDIVISIONS] (default 5: 20 * 4^5 = 20480 triangles). */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "base/mathx.h"
#include "midframe.h"
#include "shapes.h"
#include "base/spatial_internal.h"

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* An icosphere (tests/support/shapes.c) of radius
 * 1 + bump * sin(5x) sin(4y) sin(3z), moved by offset along x. */
static mf_mesh *make_sphere(int subdivisions, double bump, double offset)
{
    const double centre[3] = {0, 0, 0};
    mf_mesh *mesh = mf_shape_ico_sphere(centre, 1.0, subdivisions);
    if (!mesh)
        return NULL;
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        float *p = mesh->positions + 3 * (size_t)v;
        double r = 1 + bump * sin(5 * p[0]) * sin(4 * p[1]) * sin(3 * p[2]);
        p[0] = (float)(r * p[0] + offset);
        p[1] = (float)(r * p[1]);
        p[2] = (float)(r * p[2]);
    }
    return mesh;
}

/* Best of a few runs of one comparison with the given thread count. */
static double time_compare(const mf_mesh *a, const mf_mesh *b, int threads, int repeats, mf_surface_distance *out)
{
    omp_set_num_threads(threads);
    double best = INFINITY;
    for (int r = 0; r < repeats; r++) {
        double start = now_seconds();
        mf_error err;
        if (mf_surface_compare(a, b, NULL, out, &err) != MF_OK) {
            fprintf(stderr, "bench_metrics: %s\n", err.message);
            exit(1);
        }
        best = fmin(best, now_seconds() - start);
    }
    return best;
}

/* The same with both indexes built beforehand: sampling and queries only. */
static double time_compare_indexed(const mf_surface_index *a, const mf_surface_index *b, int threads, int repeats)
{
    omp_set_num_threads(threads);
    double best = INFINITY;
    for (int r = 0; r < repeats; r++) {
        mf_surface_distance out;
        double start = now_seconds();
        if (mf_surface_compare_indexed(a, b, NULL, &out, NULL) != MF_OK)
            exit(1);
        best = fmin(best, now_seconds() - start);
    }
    return best;
}

/* Best seconds for nearest points within radius from every vertex of from, one thread. */
static double time_vertex_queries(const mf_mesh *from, const mf_surface_index *to, double radius, int repeats,
                                  uint32_t *out_found)
{
    omp_set_num_threads(1);
    double best = INFINITY;
    for (int r = 0; r < repeats; r++) {
        uint32_t found = 0;
        double start = now_seconds();
        for (uint32_t v = 0; v < from->vertex_count; v++) {
            const float *x = from->positions + 3 * (size_t)v;
            double p[3] = {x[0], x[1], x[2]};
            mf_surface_hit hit;
            found += (uint32_t)mf_surface_index_nearest(to, p, radius, &hit);
        }
        best = fmin(best, now_seconds() - start);
        *out_found = found;
    }
    return best;
}

/* Query point q of a fixed set, inside the spheres' box. */
static void fixed_query_point(int q, double out[3])
{
    out[0] = sin(q * 1.3);
    out[1] = cos(q * 0.7);
    out[2] = sin(q * 2.1);
}

/* Best of `repeats` runs (one thread) of nearest-point queries at the same
 * `count` fixed points, seconds per query: by looping over every triangle
 * of mesh (index NULL) or through the index. The same work and the same
 * statistic on both sides, so their ratio is the index's gain. */
static double time_fixed_queries(const mf_mesh *mesh, const mf_surface_index *index, int count, int repeats)
{
    omp_set_num_threads(1);
    double best_run = INFINITY, sink = 0;
    for (int r = 0; r < repeats; r++) {
        double start = now_seconds();
        for (int q = 0; q < count; q++) {
            double p[3], closest[3], nearest = INFINITY;
            fixed_query_point(q, p);
            if (index) {
                mf_surface_hit hit;
                if (mf_surface_index_nearest(index, p, INFINITY, &hit))
                    nearest = hit.distance;
            } else {
                for (uint32_t t = 0; t < mesh->triangle_count; t++) {
                    double c[3][3];
                    for (int v = 0; v < 3; v++)
                        for (int k = 0; k < 3; k++)
                            c[v][k] = mesh->positions[3 * mesh->triangles[3 * t + (uint32_t)v] + (uint32_t)k];
                    nearest = fmin(nearest, mf_triangle_closest_point(p, c[0], c[1], c[2], closest, NULL));
                }
            }
            sink += nearest;
        }
        best_run = fmin(best_run, now_seconds() - start);
    }
    if (sink < 0)
        printf("impossible\n");
    return best_run / count;
}

int main(int argc, char **argv)
{
    int n = argc > 1 ? atoi(argv[1]) : 5;
    if (n < 1 || n > 8) {
        fprintf(stderr, "usage: bench_metrics [SUBDIVISIONS 1..8]\n");
        return 1;
    }
    mf_mesh *a = make_sphere(n, 0.0, 0.0), *b = make_sphere(n, 0.05, 0.02);
    if (!a || !b) {
        fprintf(stderr, "bench_metrics: out of memory\n");
        return 1;
    }
    int all = omp_get_num_procs();

    mf_surface_index *index = NULL;
    double build_ms = INFINITY;
    for (int i = 0; i < 7; i++) {
        mf_surface_index_free(index);
        index = NULL;
        double start = now_seconds();
        if (mf_surface_index_build(b, &index, NULL) != MF_OK)
            return 1;
        build_ms = fmin(build_ms, 1e3 * (now_seconds() - start));
    }
    mf_surface_index *index_a = NULL;
    if (mf_surface_index_build(a, &index_a, NULL) != MF_OK)
        return 1;

    mf_surface_distance one, many;
    double t1 = time_compare(a, b, 1, 3, &one);
    double tn = time_compare(a, b, all, 3, &many);
    double q1 = time_compare_indexed(index_a, index, 1, 5);
    double qn = time_compare_indexed(index_a, index, all, 5);
    const double radius = 0.1; /* twice the bump: every vertex finds its nearest point */
    uint32_t near_found = 0;
    double near = time_vertex_queries(a, index, radius, 5, &near_found);
    const int fixed_queries = 50;
    double brute = time_fixed_queries(b, NULL, fixed_queries, 5);
    double indexed = time_fixed_queries(b, index, fixed_queries, 5);
    uint32_t queries = 2 * one.samples;

    printf("surface metrics: %u vs %u triangles, %u samples per surface (%u nearest-point queries)\n",
           a->triangle_count, b->triangle_count, one.samples, queries);
    printf("chamfer %.6f  hausdorff95 %.6f  (identical for 1 and %d threads: %s)\n", one.chamfer,
           one.hausdorff95, all, one.chamfer == many.chamfer && one.hausdorff95 == many.hausdorff95 ? "yes" : "NO");
    printf("\n%-34s %8s %12s %14s\n", "stage", "threads", "ms", "queries/s");
    printf("%-34s %8d %12.2f %14s\n", "index build (one mesh)", 1, build_ms, "-");
    printf("%-34s %8d %12.2f %14.0f\n", "compare (2 builds + queries)", 1, 1e3 * t1, queries / t1);
    printf("%-34s %8d %12.2f %14.0f\n", "compare (2 builds + queries)", all, 1e3 * tn, queries / tn);
    printf("%-34s %8d %12.2f %14.0f\n", "queries only (indexes prebuilt)", 1, 1e3 * q1, queries / q1);
    printf("%-34s %8d %12.2f %14.0f\n", "queries only (indexes prebuilt)", all, 1e3 * qn, queries / qn);
    printf("%-34s %8d %12.2f %14.0f\n", "vertex queries within 0.1 (one each)", 1, 1e3 * near,
           a->vertex_count / near);
    printf("%-34s %8d %12.2f %14.0f\n", "brute force (estimated)", 1, 1e3 * brute * queries, 1.0 / brute);
    printf("\nspeed-up of %d threads over one: %.2fx (compare), %.2fx (queries)\n", all, t1 / tn, q1 / qn);
    printf("index over brute force: %.0fx (the same %d query points, best of 5 runs each, one thread: %.2f us "
           "against %.0f us a query)\n",
           brute / indexed, fixed_queries, 1e6 * indexed, 1e6 * brute);
    printf("vertex queries: %u vertices, %u found within %.1f, %.3f us each\n", a->vertex_count, near_found, radius,
           1e6 * near / a->vertex_count);
    mf_surface_index_free(index_a);
    mf_surface_index_free(index);
    mf_mesh_free(a);
    mf_mesh_free(b);
    return 0;
}
