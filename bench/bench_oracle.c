/* The correspondence oracle for CesiumMan (issue 9): the frames of
 * ../shared/data/cesiumman-walk share one vertex order, so the held-out
 * frames can be approximated by linear interpolation of the true vertex
 * correspondence, x(s) = (1 - s) x_t1 + s x_t2 -- the best that straight
 * lines between exactly known points can do. midframe itself never uses the
 * correspondence (a real time-varying mesh has none); this program is the
 * yardstick it is measured against.
 *
 * Usage:
 *   bench_oracle [CESIUMMAN_DIR]
 *       prints the oracle's mean and 95th-percentile Chamfer distance of the
 *       mid-frames and its ratio to the repeat baseline, every 3rd and every
 *       6th frame in, scored as `midframe eval` scores them (20,000 samples,
 *       seed 0); default ../shared/data/cesiumman-walk.
 *   bench_oracle --step K -o OUTDIR FRAME...
 *       writes OUTDIR/frame_000000.ply ... for `midframe eval --step K`:
 *       FRAME[0], FRAME[K], ... are the inputs, written as they are; every
 *       other output frame j is the linear blend of its two inputs. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "midframe.h"

#define SAMPLES 20000
#define CESIUM_FRAMES 46 /* frames 0..45: every 3rd ends on 45; every 6th uses 0..42 */

static int usage(void)
{
    fprintf(stderr, "usage: bench_oracle [CESIUMMAN_DIR]\n"
                    "       bench_oracle --step K -o OUTDIR FRAME...\n");
    return 1;
}

/* Output frame j of the oracle: the input itself on an input, else the
 * blend of the inputs around it. frames: the truth paths; step: K. */
static int oracle_frame(char **frames, size_t j, size_t step, mf_mesh **out_mesh)
{
    mf_error err;
    size_t before = j / step * step, after = before + step;
    mf_mesh *a = NULL, *b = NULL;
    *out_mesh = NULL;
    if (mf_mesh_read(frames[before], &a, NULL, &err) != MF_OK) {
        fprintf(stderr, "bench_oracle: %s\n", err.message);
        return 0;
    }
    if (j == before) {
        *out_mesh = a;
        return 1;
    }
    if (mf_mesh_read(frames[after], &b, NULL, &err) != MF_OK) {
        fprintf(stderr, "bench_oracle: %s\n", err.message);
        mf_mesh_free(a);
        return 0;
    }
    if (a->vertex_count != b->vertex_count) {
        fprintf(stderr, "bench_oracle: %s and %s do not share a vertex order (%u and %u vertices)\n", frames[before],
                frames[after], a->vertex_count, b->vertex_count);
        mf_mesh_free(a);
        mf_mesh_free(b);
        return 0;
    }
    double s = (double)(j - before) / (double)step;
    for (size_t i = 0; i < 3 * (size_t)a->vertex_count; i++)
        a->positions[i] = (float)((1.0 - s) * a->positions[i] + s * b->positions[i]);
    mf_mesh_free(b);
    *out_mesh = a;
    return 1;
}

static int write_oracle(size_t step, const char *out_dir, char **frames, size_t count)
{
    if (count < step + 1) {
        fprintf(stderr, "bench_oracle: %zu frames: need at least %zu for --step %zu\n", count, step + 1, step);
        return 1;
    }
    size_t last = (count - 1) / step * step;
    mkdir(out_dir, 0755);
    for (size_t j = 0; j <= last; j++) {
        mf_mesh *mesh = NULL;
        if (!oracle_frame(frames, j, step, &mesh))
            return 1;
        char path[4096], name[64];
        mf_sequence_frame_name(j, MF_MESH_FORMAT_PLY, name, sizeof name);
        snprintf(path, sizeof path, "%s/%s", out_dir, name);
        mf_error err;
        mf_status status = mf_mesh_write(path, mesh, NULL, &err);
        mf_mesh_free(mesh);
        if (status != MF_OK) {
            fprintf(stderr, "bench_oracle: %s\n", err.message);
            return 1;
        }
    }
    return 0;
}

static double chamfer(const mf_mesh *a, const mf_mesh *b)
{
    mf_metrics_options metrics = {SAMPLES, 0};
    mf_surface_distance d;
    mf_error err;
    if (mf_surface_compare(a, b, &metrics, &d, &err) != MF_OK) {
        fprintf(stderr, "bench_oracle: %s\n", err.message);
        return NAN;
    }
    return d.chamfer;
}

/* One row of the table: mid-frames of truth frames 0..last at step. */
static void score_step(char **frames, size_t count, size_t step)
{
    size_t last = (count - 1) / step * step;
    double *oracle = calloc(last + 1, sizeof *oracle), *repeat = calloc(last + 1, sizeof *repeat);
    double oracle_sum = 0, repeat_sum = 0;
    size_t mids = 0;
    for (size_t j = 0; j <= last && oracle && repeat; j++) {
        if (j % step == 0)
            continue;
        size_t before = j / step * step, after = before + step;
        size_t nearest = j - before <= after - j ? before : after;
        mf_mesh *blend = NULL, *truth = NULL, *repeated = NULL;
        mf_error err;
        if (!oracle_frame(frames, j, step, &blend) || mf_mesh_read(frames[j], &truth, NULL, &err) != MF_OK ||
            mf_mesh_read(frames[nearest], &repeated, NULL, &err) != MF_OK) {
            mf_mesh_free(blend);
            mf_mesh_free(truth);
            free(oracle);
            free(repeat);
            return;
        }
        oracle[mids] = chamfer(blend, truth);
        repeat[mids] = chamfer(repeated, truth);
        oracle_sum += oracle[mids];
        repeat_sum += repeat[mids];
        mids++;
        mf_mesh_free(blend);
        mf_mesh_free(truth);
        mf_mesh_free(repeated);
    }
    if (mids) {
        double o = oracle_sum / (double)mids, r = repeat_sum / (double)mids;
        printf("%-10s %5zu %6zu %12.6f %12.6f %12.6f %12.6f %8.3f\n", "cesiumman", step, mids, o,
               mf_percentile(oracle, mids, 0.95), r, mf_percentile(repeat, mids, 0.95), o / r);
    }
    free(oracle);
    free(repeat);
}

static int print_table(const char *dir)
{
    char *frames[CESIUM_FRAMES];
    size_t count = 0;
    for (size_t i = 0; i < CESIUM_FRAMES; i++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/frames/frame_%03zu.ply", dir, i);
        struct stat info;
        if (stat(path, &info) != 0)
            break;
        frames[count++] = strdup(path);
    }
    if (count < CESIUM_FRAMES) {
        printf("(no CesiumMan frames at %s: nothing to measure)\n", dir);
        for (size_t i = 0; i < count; i++)
            free(frames[i]);
        return 0;
    }
    printf("correspondence oracle: linear interpolation of the true vertex correspondence,\n"
           "mean / p95 Chamfer of the mid-frames (mesh units, %d samples, seed 0) and ratio to repeat\n",
           SAMPLES);
    printf("%-10s %5s %6s %12s %12s %12s %12s %8s\n", "sequence", "step", "mids", "oracle", "oracle_p95", "repeat",
           "repeat_p95", "ratio");
    score_step(frames, 46, 3);
    score_step(frames, 43, 6);
    for (size_t i = 0; i < count; i++)
        free(frames[i]);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "--step") == 0) {
        if (argc < 6 || strcmp(argv[3], "-o") != 0)
            return usage();
        long step = strtol(argv[2], NULL, 10);
        if (step < 1)
            return usage();
        return write_oracle((size_t)step, argv[4], argv + 5, (size_t)(argc - 5));
    }
    if (argc > 2)
        return usage();
    return print_table(argc == 2 ? argv[1] : "../shared/data/cesiumman-walk");
}
