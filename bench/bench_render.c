/* Benchmark of the software renderer (render.c): one frame of a coloured
 * bumpy sphere of about 5k, 20k and 80k triangles, rendered at 256, 512 and
 * 1024 pixels square with 1x1 and 2x2 supersampling (CPU time of one thread,
 * median and best of 15 runs); then the wall time of a 16-frame contact
 * sheet with one thread and with all.
 * Usage: bench_render [MESH.ply] (a real mesh replaces the spheres when given). */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "midframe_tools.h"

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CPU seconds of the calling thread: on a shared machine, unlike wall time,
 * not inflated by the time other programs hold the core. */
static double thread_cpu_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* A latitude-longitude sphere of 2 * rings * segments triangles (minus the
 * poles' degenerate halves), radius 1 + 0.1 sin(6 lat) sin(5 lon), coloured by position. */
static mf_mesh *make_sphere(int rings, int segments)
{
    uint32_t vertices = (uint32_t)((rings + 1) * (segments + 1));
    uint32_t triangles = (uint32_t)(2 * rings * segments);
    mf_mesh *mesh = NULL;
    if (mf_mesh_create(vertices, triangles, 1, &mesh, NULL) != MF_OK)
        return NULL;
    const double pi = 3.14159265358979323846;
    for (int i = 0; i <= rings; i++) {
        for (int j = 0; j <= segments; j++) {
            double lat = pi * i / rings - pi / 2, lon = 2 * pi * j / segments;
            double r = 1 + 0.1 * sin(6 * lat) * sin(5 * lon);
            size_t v = (size_t)i * (size_t)(segments + 1) + (size_t)j;
            double p[3] = {r * cos(lat) * cos(lon), r * sin(lat), r * cos(lat) * sin(lon)};
            for (int k = 0; k < 3; k++) {
                mesh->positions[3 * v + k] = (float)p[k];
                mesh->colors[3 * v + k] = (uint8_t)(127.5 + 127.5 * p[k] / 1.1);
            }
        }
    }
    uint32_t t = 0;
    for (int i = 0; i < rings; i++) {
        for (int j = 0; j < segments; j++) {
            uint32_t a = (uint32_t)(i * (segments + 1) + j), b = a + 1, c = a + (uint32_t)(segments + 1), d = c + 1;
            uint32_t *tri = mesh->triangles + 6 * (size_t)t;
            tri[0] = a, tri[1] = c, tri[2] = b;
            tri[3] = b, tri[4] = c, tri[5] = d;
            t++;
        }
    }
    return mesh;
}

enum { RUNS = 15 };

static int compare_doubles(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* CPU milliseconds of rendering one frame on one thread: the median and
 * the best of runs. */
static double time_frame(const mf_mesh *mesh, int size, int supersample, int runs, double *out_best)
{
    mf_render_frame frame = {.mesh = mesh};
    mf_render_options options;
    mf_render_options_default(&options);
    options.width = options.height = size;
    options.supersample = supersample;
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    mf_render_extend_bounds(&frame, lo, hi);
    mf_render_camera camera;
    if (mf_render_fit_camera(lo, hi, &options, &camera, NULL) != MF_OK)
        return NAN;
    double times[32];
    for (int r = 0; r < runs; r++) {
        mf_image *image = NULL;
        double start = thread_cpu_seconds();
        mf_status status = mf_render_image(&frame, &camera, &options, &image, NULL);
        times[r] = 1e3 * (thread_cpu_seconds() - start);
        mf_image_free(image);
        if (status != MF_OK)
            return NAN;
    }
    qsort(times, (size_t)runs, sizeof times[0], compare_doubles);
    *out_best = times[0];
    return times[runs / 2];
}

static double time_sheet(const mf_mesh *mesh, int frames, int threads)
{
    mf_render_frame list[16];
    for (int i = 0; i < frames; i++)
        list[i] = (mf_render_frame){.mesh = mesh, .number = i, .kind = i % 3 ? MF_FRAME_KIND_MID : MF_FRAME_KIND_INPUT};
    mf_render_options options;
    mf_render_options_default(&options);
    omp_set_num_threads(threads);
    mf_image *sheet = NULL;
    double start = now_seconds();
    mf_status status = mf_render_sheet(list, (size_t)frames, &options, &sheet, NULL);
    double ms = 1e3 * (now_seconds() - start);
    mf_image_free(sheet);
    return status == MF_OK ? ms : NAN;
}

int main(int argc, char **argv)
{
    mf_mesh *meshes[3] = {NULL, NULL, NULL};
    int mesh_count = 0;
    if (argc > 1) {
        mf_error err;
        if (mf_mesh_read(argv[1], &meshes[0], NULL, &err) != MF_OK) {
            fprintf(stderr, "bench_render: %s\n", err.message);
            return 2;
        }
        mesh_count = 1;
    } else {
        static const int sizes[3][2] = {{50, 50}, {100, 100}, {200, 200}}; /* 5k, 20k, 80k triangles */
        for (int i = 0; i < 3; i++)
            meshes[mesh_count++] = make_sphere(sizes[i][0], sizes[i][1]);
    }
    int max_threads = omp_get_max_threads();
    omp_set_num_threads(1);
    /* One large frame first: glibc then keeps the sample buffers on its heap
     * instead of mapping fresh pages for each frame, as in a long run. */
    double unused;
    time_frame(meshes[0], 1024, 2, 1, &unused);
    printf("one frame, one thread, CPU milliseconds (median and best of %d runs)\n", RUNS);
    printf("%10s %8s %8s %10s %10s %10s %10s\n", "triangles", "vertices", "pixels", "1x1 med", "1x1 best",
           "2x2 med", "2x2 best");
    for (int m = 0; m < mesh_count; m++) {
        if (!meshes[m])
            return 4;
        static const int pixels[3] = {256, 512, 1024};
        for (int p = 0; p < 3; p++) {
            double best1, best2;
            double median1 = time_frame(meshes[m], pixels[p], 1, RUNS, &best1);
            double median2 = time_frame(meshes[m], pixels[p], 2, RUNS, &best2);
            printf("%10u %8u %8d %10.2f %10.2f %10.2f %10.2f\n", meshes[m]->triangle_count, meshes[m]->vertex_count,
                   pixels[p], median1, best1, median2, best2);
        }
    }
    const mf_mesh *sheet_mesh = meshes[mesh_count > 1 ? 1 : 0];
    printf("\n16-frame contact sheet of %u-triangle frames, 256x256 cells, 2x2, wall time\n",
           sheet_mesh->triangle_count);
    printf("%8s %12s\n", "threads", "ms");
    printf("%8d %12.1f\n", 1, time_sheet(sheet_mesh, 16, 1));
    if (max_threads > 1)
        printf("%8d %12.1f\n", max_threads, time_sheet(sheet_mesh, 16, max_threads));
    for (int m = 0; m < mesh_count; m++)
        mf_mesh_free(meshes[m]);
    return 0;
}
