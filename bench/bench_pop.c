/* The pop at the inputs (issue 9): when the up-converted sequence switches
 * from the last mid-frame of a pair to the next real frame, the jump should
 * be no larger than the step between two consecutive mid-frames. Measured
 * as the Chamfer distance (mf_surface_compare, seed 0) between consecutive
 * output frames j and j + 1, averaged by kind:
 *   into input  j a mid-frame, j + 1 an input (the switch to the real t2)
 *   mid step    j and j + 1 mid-frames
 *   out of input  j an input, j + 1 a mid-frame
 * With the truth frames, also the colour error of the mid-frames: the mean
 * RGB distance (0..441) between each vertex's colour and the truth's
 * colour at the nearest point of its surface (barycentric).
 *
 * Usage:
 *   bench_pop [CESIUMMAN_DIR]
 *       runs mf_sequence_run on CesiumMan every 3rd frame (defaults, and
 *       with the refinement off) and prints both figures for each.
 *   bench_pop --step K [--samples N] RESULT_DIR [TRUTH...]
 *       measures an existing run (frame_NNNNNN.ply); prints "name value"
 *       lines: into_input, mid_step, out_of_input, jump_ratio and, with
 *       TRUTH (the frames at output rate), color_error. */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "bench_folder.h"
#include "midframe.h"

#define DEFAULT_SAMPLES 20000
#define MAX_FRAMES 4096

typedef struct pop_figures {
    double into_input, mid_step, out_of_input; /* mean Chamfer of consecutive frames */
    double color_error;                        /* NaN without truth or colours */
} pop_figures;

static mf_mesh *read_frame(const char *dir, size_t j)
{
    char name[64], path[4096];
    mf_sequence_frame_name(j, MF_MESH_FORMAT_PLY, name, sizeof name);
    snprintf(path, sizeof path, "%s/%s", dir, name);
    mf_mesh *mesh = NULL;
    mf_error err;
    if (mf_mesh_read(path, &mesh, NULL, &err) != MF_OK)
        return NULL;
    return mesh;
}

static size_t count_frames(const char *dir)
{
    size_t count = 0;
    for (;;) {
        char name[64], path[4096];
        mf_sequence_frame_name(count, MF_MESH_FORMAT_PLY, name, sizeof name);
        snprintf(path, sizeof path, "%s/%s", dir, name);
        struct stat info;
        if (stat(path, &info) != 0 || count >= MAX_FRAMES)
            return count;
        count++;
    }
}

/* Mean RGB distance between the mesh's vertex colours and the truth's
 * colour at each vertex's nearest truth surface point. */
static double color_error(const mf_mesh *mesh, const mf_mesh *truth)
{
    if (!mesh->colors || !truth->colors)
        return NAN;
    mf_surface_index *index = NULL;
    if (mf_surface_index_build(truth, &index, NULL) != MF_OK)
        return NAN;
    double sum = 0;
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        const double p[3] = {mesh->positions[3 * v], mesh->positions[3 * v + 1], mesh->positions[3 * v + 2]};
        mf_surface_hit hit;
        mf_surface_index_nearest(index, p, INFINITY, &hit);
        const uint32_t *tri = truth->triangles + 3 * (size_t)hit.triangle;
        double d2 = 0;
        for (int k = 0; k < 3; k++) {
            double c = 0;
            for (int corner = 0; corner < 3; corner++)
                c += hit.barycentric[corner] * truth->colors[3 * (size_t)tri[corner] + k];
            double diff = c - mesh->colors[3 * (size_t)v + k];
            d2 += diff * diff;
        }
        sum += sqrt(d2);
    }
    mf_surface_index_free(index);
    return sum / (double)mesh->vertex_count;
}

static int measure(const char *dir, size_t step, uint32_t samples, char **truth, size_t truth_count,
                   pop_figures *out)
{
    size_t count = count_frames(dir);
    if (count < 2) {
        fprintf(stderr, "bench_pop: %s: fewer than 2 frames\n", dir);
        return 0;
    }
    mf_metrics_options metrics = {samples, 0};
    double sum[3] = {0, 0, 0}, color_sum = 0;
    size_t n[3] = {0, 0, 0}, color_n = 0;
    mf_mesh *previous = read_frame(dir, 0);
    for (size_t j = 0; j + 1 < count && previous; j++) {
        mf_mesh *next = read_frame(dir, j + 1);
        if (!next)
            break;
        int kind = (j + 1) % step == 0 ? 0 : j % step == 0 ? 2 : 1;
        mf_surface_distance d;
        mf_error err;
        if (mf_surface_compare(previous, next, &metrics, &d, &err) != MF_OK) {
            fprintf(stderr, "bench_pop: frames %zu and %zu: %s\n", j, j + 1, err.message);
            mf_mesh_free(next);
            break;
        }
        sum[kind] += d.chamfer;
        n[kind]++;
        if (j % step != 0 && j < truth_count) {
            mf_mesh *t = NULL;
            if (mf_mesh_read(truth[j], &t, NULL, &err) == MF_OK) {
                double e = color_error(previous, t);
                if (!isnan(e)) {
                    color_sum += e;
                    color_n++;
                }
            }
            mf_mesh_free(t);
        }
        mf_mesh_free(previous);
        previous = next;
    }
    mf_mesh_free(previous);
    out->into_input = n[0] ? sum[0] / (double)n[0] : NAN;
    out->mid_step = n[1] ? sum[1] / (double)n[1] : NAN;
    out->out_of_input = n[2] ? sum[2] / (double)n[2] : NAN;
    out->color_error = color_n ? color_sum / (double)color_n : NAN;
    return n[0] + n[1] + n[2] == count - 1;
}

/* ------------------------------------------------ the self-contained run */

static int cesium_table(const char *data)
{
    char rig_path[4096], labels_path[4096], *truth[46], *inputs[16];
    snprintf(rig_path, sizeof rig_path, "%s/rig.json", data);
    snprintf(labels_path, sizeof labels_path, "%s/labels.txt", data);
    mf_rig rest;
    uint8_t *labels = NULL;
    size_t label_count = 0;
    mf_error err;
    if (mf_rig_read(rig_path, &rest, &err) != MF_OK ||
        mf_labels_read(labels_path, &labels, &label_count, &err) != MF_OK) {
        printf("(no CesiumMan data at %s: nothing to measure)\n", data);
        return 0;
    }
    for (size_t i = 0; i < 46; i++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/frames/frame_%03zu.ply", data, i);
        truth[i] = strdup(path);
        if (i % 3 == 0)
            inputs[i / 3] = truth[i];
    }
    char work[] = "/tmp/mf-bench-pop-XXXXXX";
    if (!mkdtemp(work)) {
        perror("bench_pop: mkdtemp");
        return 1;
    }
    char out[4200];
    snprintf(out, sizeof out, "%s/run", work);
    printf("pop at the inputs: CesiumMan every 3rd frame in, mean Chamfer between consecutive output frames\n");
    printf("%-28s %12s %12s %12s %8s %12s\n", "setting", "into_input", "mid_step", "out_of_input", "jump/mid",
           "color_error");
    static const struct {
        const char *name;
        mf_refine_mode refine_mode;
        mf_color_mode color;
    } settings[] = {
        {"default (refine, blend)", MF_REFINE_ON, MF_COLOR_BLEND},
        {"--refine off", MF_REFINE_OFF, MF_COLOR_BLEND},
        {"--color keep", MF_REFINE_ON, MF_COLOR_KEEP},
    };
    for (size_t k = 0; k < sizeof settings / sizeof settings[0]; k++) {
        mf_sequence_options options;
        mf_sequence_options_default(&options);
        options.refine_mode = settings[k].refine_mode;
        options.color = settings[k].color;
        bench_remove_folder(out);
        pop_figures f;
        if (mf_sequence_run((const char *const *)inputs, 16, &rest, labels, label_count, out, &options, NULL, &err) !=
            MF_OK) {
            fprintf(stderr, "bench_pop: %s\n", err.message);
            continue;
        }
        if (!measure(out, 3, DEFAULT_SAMPLES, truth, 46, &f))
            continue;
        printf("%-28s %12.6f %12.6f %12.6f %8.3f %12.3f\n", settings[k].name, f.into_input, f.mid_step,
               f.out_of_input, f.into_input / f.mid_step, f.color_error);
        fflush(stdout);
    }
    bench_remove_folder(out);
    rmdir(work);
    for (size_t i = 0; i < 46; i++)
        free(truth[i]);
    free(labels);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "--step") == 0) {
        if (argc < 4)
            goto usage;
        long step = strtol(argv[2], NULL, 10);
        int next = 3;
        long samples = DEFAULT_SAMPLES;
        if (strcmp(argv[next], "--samples") == 0 && argc > next + 2) {
            samples = strtol(argv[next + 1], NULL, 10);
            next += 2;
        }
        if (step < 1 || samples < 1 || next >= argc)
            goto usage;
        pop_figures f;
        if (!measure(argv[next], (size_t)step, (uint32_t)samples, argv + next + 1, (size_t)(argc - next - 1), &f))
            return 1;
        printf("into_input %.9g\nmid_step %.9g\nout_of_input %.9g\njump_ratio %.9g\ncolor_error %.9g\n", f.into_input,
               f.mid_step, f.out_of_input, f.into_input / f.mid_step, f.color_error);
        return 0;
    }
    if (argc > 2)
        goto usage;
    return cesium_table(argc == 2 ? argv[1] : "../shared/data/cesiumman-walk");
usage:
    fprintf(stderr, "usage: bench_pop [CESIUMMAN_DIR]\n"
                    "       bench_pop --step K [--samples N] RESULT_DIR [TRUTH...]\n");
    return 1;
}
