/* Benchmark of the surface metrics (metrics.c): a 20,000-sample symmetric
 * Chamfer / Hausdorff95 comparison between two geodesic spheres of about
 * 20k triangles each (one smooth, one bumpy and shifted), with one thread
 * and with all threads; plus the index build and, for scale, what a
 * brute-force nearest-triangle search would cost.
 * Usage: bench_metrics [SUBDIVISIONS] (default 32: 20 * 32^2 = 20480 triangles). */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "mathx.h"
#include "midframe.h"

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Each icosahedron face split into n*n triangles, projected to the sphere,
 * with radius 1 + bump * sin(5x) sin(4y) sin(3z) + an offset along x. */
static mf_mesh *make_sphere(int n, double bump, double offset)
{
    static const double ico[12][3] = {{-1, 1.618034, 0}, {1, 1.618034, 0}, {-1, -1.618034, 0},
                                      {1, -1.618034, 0}, {0, -1, 1.618034}, {0, 1, 1.618034},
                                      {0, -1, -1.618034}, {0, 1, -1.618034}, {1.618034, 0, -1},
                                      {1.618034, 0, 1}, {-1.618034, 0, -1}, {-1.618034, 0, 1}};
    static const int faces[20][3] = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11},
                                     {1, 5, 9}, {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                     {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8}, {3, 8, 9},
                                     {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
    uint32_t per_face = (uint32_t)((n + 1) * (n + 2) / 2);
    mf_mesh *mesh = NULL;
    if (mf_mesh_create(20 * per_face, 20 * (uint32_t)(n * n), 0, &mesh, NULL) != MF_OK)
        return NULL;
    uint32_t tri = 0;
    for (int f = 0; f < 20; f++) {
        uint32_t base = (uint32_t)f * per_face, vi = base;
        for (int i = 0; i <= n; i++)
            for (int j = 0; j <= n - i; j++) {
                double p[3];
                for (int k = 0; k < 3; k++) {
                    const double *a = ico[faces[f][0]], *b = ico[faces[f][1]], *c = ico[faces[f][2]];
                    p[k] = a[k] + (b[k] - a[k]) * i / n + (c[k] - a[k]) * j / n;
                }
                mf_v3_normalize(p);
                double r = 1 + bump * sin(5 * p[0]) * sin(4 * p[1]) * sin(3 * p[2]);
                mesh->positions[3 * vi + 0] = (float)(r * p[0] + offset);
                mesh->positions[3 * vi + 1] = (float)(r * p[1]);
                mesh->positions[3 * vi + 2] = (float)(r * p[2]);
                vi++;
            }
        for (int i = 0; i < n; i++) {
            uint32_t row = (uint32_t)(i * (n + 1) - i * (i - 1) / 2);
            uint32_t next = (uint32_t)((i + 1) * (n + 1) - (i + 1) * i / 2);
            for (int j = 0; j < n - i; j++) {
                uint32_t v00 = base + row + (uint32_t)j, v10 = base + next + (uint32_t)j;
                uint32_t *t = mesh->triangles + 3 * tri++;
                t[0] = v00, t[1] = v10, t[2] = v00 + 1;
                if (j < n - i - 1) {
                    t = mesh->triangles + 3 * tri++;
                    t[0] = v00 + 1, t[1] = v10, t[2] = v10 + 1;
                }
            }
        }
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

/* Seconds per nearest-point query by looping over every triangle. */
static double brute_force_query_seconds(const mf_mesh *mesh, int queries)
{
    double start = now_seconds(), sink = 0;
    for (int q = 0; q < queries; q++) {
        double p[3] = {sin(q * 1.3), cos(q * 0.7), sin(q * 2.1)}, best = INFINITY, closest[3];
        for (uint32_t t = 0; t < mesh->triangle_count; t++) {
            double c[3][3];
            for (int v = 0; v < 3; v++)
                for (int k = 0; k < 3; k++)
                    c[v][k] = mesh->positions[3 * mesh->triangles[3 * t + (uint32_t)v] + (uint32_t)k];
            best = fmin(best, mf_triangle_closest_point(p, c[0], c[1], c[2], closest, NULL));
        }
        sink += best;
    }
    double seconds = (now_seconds() - start) / queries;
    if (sink < 0)
        printf("impossible\n");
    return seconds;
}

int main(int argc, char **argv)
{
    int n = argc > 1 ? atoi(argv[1]) : 32;
    if (n < 1 || n > 400) {
        fprintf(stderr, "usage: bench_metrics [SUBDIVISIONS 1..400]\n");
        return 1;
    }
    mf_mesh *a = make_sphere(n, 0.0, 0.0), *b = make_sphere(n, 0.05, 0.02);
    if (!a || !b) {
        fprintf(stderr, "bench_metrics: out of memory\n");
        return 1;
    }
    int all = omp_get_num_procs();

    double start = now_seconds();
    mf_surface_index *index = NULL;
    const int builds = 5;
    for (int i = 0; i < builds; i++) {
        mf_surface_index_free(index);
        index = NULL;
        if (mf_surface_index_build(b, &index, NULL) != MF_OK)
            return 1;
    }
    double build_ms = 1e3 * (now_seconds() - start) / builds;
    mf_surface_index *index_a = NULL;
    if (mf_surface_index_build(a, &index_a, NULL) != MF_OK)
        return 1;

    mf_surface_distance one, many;
    double t1 = time_compare(a, b, 1, 3, &one);
    double tn = time_compare(a, b, all, 3, &many);
    double q1 = time_compare_indexed(index_a, index, 1, 5);
    double qn = time_compare_indexed(index_a, index, all, 5);
    double brute = brute_force_query_seconds(b, 50);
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
    printf("%-34s %8d %12.2f %14.0f\n", "brute force (estimated)", 1, 1e3 * brute * queries, 1.0 / brute);
    printf("\nspeed-up of %d threads over one: %.2fx (compare), %.2fx (queries); index over brute force: %.0fx\n",
           all, t1 / tn, q1 / qn, brute * queries / q1);
    mf_surface_index_free(index_a);
    mf_surface_index_free(index);
    mf_mesh_free(a);
    mf_mesh_free(b);
    return 0;
}
