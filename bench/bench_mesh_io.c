/* Mesh file speed: writes a coloured 1M-triangle torus in every format to a
 * temporary folder, then reads each file back (best of 5 runs) and
 * prints format x size x read/write time x MB/s. Figures only, no pass/fail.
 * usage: bench_mesh_io [TRIANGLES] (default 1000000) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "midframe.h"

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CPU time of this process: on a busy shared machine it shows the reader's
 * own cost where wall-clock time also counts waiting for a core. */
static double cpu_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* A torus of rings x sides quads, two triangles each, with varied colours. */
static mf_mesh *make_torus(uint32_t rings, uint32_t sides)
{
    mf_mesh *mesh = NULL;
    mf_error err;
    if (mf_mesh_create(rings * sides, 2 * rings * sides, 1, &mesh, &err) != MF_OK) {
        fprintf(stderr, "%s\n", err.message);
        exit(1);
    }
    const double two_pi = 6.283185307179586;
    for (uint32_t i = 0; i < rings; i++) {
        for (uint32_t j = 0; j < sides; j++) {
            size_t v = (size_t)i * sides + j;
            double u = two_pi * i / rings, w = two_pi * j / sides;
            mesh->positions[3 * v + 0] = (float)((1.0 + 0.3 * cos(w)) * cos(u));
            mesh->positions[3 * v + 1] = (float)((1.0 + 0.3 * cos(w)) * sin(u));
            mesh->positions[3 * v + 2] = (float)(0.3 * sin(w));
            mesh->colors[3 * v + 0] = (uint8_t)(i * 7);
            mesh->colors[3 * v + 1] = (uint8_t)(j * 13);
            mesh->colors[3 * v + 2] = (uint8_t)(i + j);
            uint32_t a = i * sides + j, b = ((i + 1) % rings) * sides + j;
            uint32_t c = ((i + 1) % rings) * sides + (j + 1) % sides, d = i * sides + (j + 1) % sides;
            uint32_t *t = mesh->triangles + 6 * v;
            t[0] = a, t[1] = b, t[2] = c;
            t[3] = a, t[4] = c, t[5] = d;
        }
    }
    return mesh;
}

int main(int argc, char **argv)
{
    long triangles = argc > 1 ? atol(argv[1]) : 1000000;
    if (triangles < 8)
        triangles = 8;
    uint32_t sides = (uint32_t)sqrt((double)triangles / 8.0);
    if (sides < 2)
        sides = 2;
    uint32_t rings = (uint32_t)(triangles / (2 * (long)sides));
    mf_mesh *mesh = make_torus(rings, sides);

    char dir[] = "/tmp/bench_mesh_io-XXXXXX";
    if (!mkdtemp(dir)) {
        perror("mkdtemp");
        return 1;
    }
    static const struct {
        const char *label, *file;
        mf_mesh_format format;
    } cases[] = {
        {"ply binary LE", "mesh.ply", MF_MESH_FORMAT_PLY},
        {"ply binary BE", "mesh_be.ply", MF_MESH_FORMAT_PLY_BIG_ENDIAN},
        {"ply ascii", "mesh_ascii.ply", MF_MESH_FORMAT_PLY_ASCII},
        {"obj", "mesh.obj", MF_MESH_FORMAT_OBJ},
        {"off (coff)", "mesh.off", MF_MESH_FORMAT_OFF},
    };
    printf("mesh: %u vertices, %u triangles, with colours; files in %s\n", mesh->vertex_count,
           mesh->triangle_count, dir);
    printf("%-14s %9s %9s %9s %10s %12s %13s %9s\n", "format", "size MB", "write ms", "read ms", "read MB/s",
           "read cpu ms", "read cpu MB/s", "stats ms");
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        char path[512];
        snprintf(path, sizeof path, "%s/%s", dir, cases[k].file);
        mf_error err;
        mf_mesh_write_options options = {cases[k].format};
        double t0 = now_seconds();
        if (mf_mesh_write(path, mesh, &options, &err) != MF_OK) {
            fprintf(stderr, "%s\n", err.message);
            return 1;
        }
        double write_ms = 1e3 * (now_seconds() - t0);
        struct stat info;
        stat(path, &info);
        double megabytes = (double)info.st_size / 1e6;
        double best = 1e30, best_cpu = 1e30;
        double stats_ms = 0;
        for (int run = 0; run < 5; run++) {
            mf_mesh *back = NULL;
            double c0 = cpu_seconds();
            t0 = now_seconds();
            if (mf_mesh_read(path, &back, NULL, &err) != MF_OK) {
                fprintf(stderr, "%s\n", err.message);
                return 1;
            }
            double seconds = now_seconds() - t0;
            double cpu = cpu_seconds() - c0;
            if (seconds < best)
                best = seconds;
            if (cpu < best_cpu)
                best_cpu = cpu;
            if (run == 0 && k == 0) {
                mf_mesh_stats stats;
                t0 = now_seconds();
                mf_mesh_compute_stats(back, &stats, &err);
                stats_ms = 1e3 * (now_seconds() - t0);
            }
            mf_mesh_free(back);
        }
        printf("%-14s %9.1f %9.1f %9.1f %10.0f %12.1f %13.0f", cases[k].label, megabytes, write_ms, 1e3 * best,
               megabytes / best, 1e3 * best_cpu, megabytes / best_cpu);
        if (k == 0)
            printf(" %9.1f", stats_ms);
        printf("\n");
        remove(path);
    }
    rmdir(dir);
    mf_mesh_free(mesh);
    return 0;
}
