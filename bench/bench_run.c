/* Benchmark of the whole job (mf_sequence_run, as `midframe run` does it),
 * every 3rd frame in, 3x out:
 *  1. quality: mean symmetric Chamfer distance of the mid-frames to the
 *     held-out true frames against the repeat baseline (the nearest input),
 *     scored as `midframe eval` scores them (mf_surface_compare, 20,000
 *     samples, seed 0), for the settings the paper and midframe differ in;
 *  2. speed: end-to-end seconds per input frame (bounds pass, read,
 *     voxelize, distance, track, bind, refine, interpolate, write) at 128^3
 *     and 256^3, one thread and two, wall and CPU time, with the per-stage
 *     split, the default against --refine off --color keep (issue 9: the
 *     refinement adds at most 50%); then the refine stage split into the
 *     index build and the rest.
 * Data: ../shared/data/cesiumman-walk (skipped when absent) and a synthetic
 * sequence made here with mf_synth (arms for quality, about 20k vertices
 * a frame for speed).
 * Usage: bench_run [--quality | --speed] [--grid N] [--threads N] [--repeats N] [CESIUMMAN_DIR]
 *   --grid N     speed at this resolution only (default 128 and 256)
 *   --threads N  speed with this many threads only (default 1 and 2)
 *   --repeats N  speed: the fastest of N runs (default 2)
 * (CESIUMMAN_DIR: default ../shared/data/cesiumman-walk, relative to the
 * working folder). */
#include <dirent.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "bench_folder.h"
#include "midframe_tools.h"

#define STEP 3
#define MAX_FRAMES 64
#define MAX_SETS 3

typedef struct dataset {
    const char *name;
    char *truth[MAX_FRAMES]; /* every frame; inputs are truth[0], truth[3], ... */
    size_t truth_count;
    const char *inputs[MAX_FRAMES];
    size_t input_count;
    mf_rig rest;
    uint8_t *labels;
    size_t label_count;
    uint32_t vertices; /* of frame 0 */
} dataset;

static void dataset_release(dataset *d)
{
    for (size_t i = 0; i < d->truth_count; i++)
        free(d->truth[i]);
    free(d->labels);
    memset(d, 0, sizeof *d);
}

static char *join(const char *dir, const char *name)
{
    size_t length = strlen(dir) + strlen(name) + 2;
    char *path = malloc(length);
    if (path)
        snprintf(path, length, "%s/%s", dir, name);
    return path;
}

/* Frames named by pattern (with one %d) in dir, frame 0 up to count. */
static int dataset_open(dataset *d, const char *name, const char *dir, const char *frames_pattern, size_t count)
{
    memset(d, 0, sizeof *d);
    d->name = name;
    mf_error err;
    char *rig = join(dir, "rig.json"), *labels = join(dir, "labels.txt");
    int ok = rig && labels && mf_rig_read(rig, &d->rest, &err) == MF_OK &&
             mf_labels_read(labels, &d->labels, &d->label_count, &err) == MF_OK;
    free(rig);
    free(labels);
    if (!ok)
        return 0;
    for (size_t i = 0; i < count && i < MAX_FRAMES; i++) {
        char file[128];
        snprintf(file, sizeof file, frames_pattern, (int)i);
        d->truth[i] = join(dir, file);
        struct stat info;
        if (!d->truth[i] || stat(d->truth[i], &info) != 0) {
            free(d->truth[i]);
            break;
        }
        d->truth_count = i + 1;
    }
    /* Inputs every STEP-th frame, and the truth ends at the last input. */
    d->input_count = (d->truth_count + STEP - 1) / STEP;
    for (size_t i = 0; i < d->input_count; i++)
        d->inputs[i] = d->truth[STEP * i];
    d->truth_count = STEP * (d->input_count - 1) + 1;
    mf_mesh *first = NULL;
    if (d->input_count < 2 || mf_mesh_read(d->inputs[0], &first, NULL, &err) != MF_OK) {
        dataset_release(d);
        return 0;
    }
    d->vertices = first->vertex_count;
    mf_mesh_free(first);
    return 1;
}

static int run_sequence(const dataset *d, const mf_sequence_options *options, const char *out,
                        mf_sequence_summary *summary)
{
    mf_error err;
    bench_remove_folder(out);
    if (mf_sequence_run(d->inputs, d->input_count, &d->rest, d->labels, d->label_count, out, options, summary,
                        &err) != MF_OK) {
        fprintf(stderr, "bench_run: %s: %s\n", d->name, err.message);
        return 0;
    }
    return 1;
}

/* Mean Chamfer of the mid-frames and of the repeat baseline, as `midframe eval`. */
static int score(const dataset *d, const char *out, double *out_program, double *out_repeat)
{
    mf_metrics_options metrics = {20000, 0};
    double program = 0, repeat = 0;
    size_t mids = 0;
    for (size_t j = 0; j < d->truth_count; j++) {
        if (j % STEP == 0)
            continue;
        char name[64];
        mf_sequence_frame_name(j, MF_MESH_FORMAT_PLY, name, sizeof name);
        char *path = join(out, name);
        size_t nearest = (j + STEP / 2) / STEP * STEP; /* ties (even steps) go to the earlier input */
        if ((j % STEP) * 2 == STEP)
            nearest = j / STEP * STEP;
        mf_mesh *result = NULL, *truth = NULL, *repeated = NULL;
        mf_surface_index *result_index = NULL, *truth_index = NULL, *repeated_index = NULL;
        mf_surface_distance a, b;
        mf_error err;
        /* mf_surface_compare's figures, with the truth's index built once for both. */
        int ok = path && mf_mesh_read(path, &result, NULL, &err) == MF_OK &&
                 mf_mesh_read(d->truth[j], &truth, NULL, &err) == MF_OK &&
                 mf_mesh_read(d->truth[nearest], &repeated, NULL, &err) == MF_OK &&
                 mf_surface_index_build(result, &result_index, &err) == MF_OK &&
                 mf_surface_index_build(truth, &truth_index, &err) == MF_OK &&
                 mf_surface_index_build(repeated, &repeated_index, &err) == MF_OK &&
                 mf_surface_compare_indexed(result_index, truth_index, &metrics, &a, &err) == MF_OK &&
                 mf_surface_compare_indexed(repeated_index, truth_index, &metrics, &b, &err) == MF_OK;
        free(path);
        mf_surface_index_free(result_index);
        mf_surface_index_free(truth_index);
        mf_surface_index_free(repeated_index);
        mf_mesh_free(result);
        mf_mesh_free(truth);
        mf_mesh_free(repeated);
        if (!ok) {
            fprintf(stderr, "bench_run: scoring %s frame %zu: %s\n", d->name, j, err.message);
            return 0;
        }
        program += a.chamfer;
        repeat += b.chamfer;
        mids++;
    }
    *out_program = program / (double)mids;
    *out_repeat = repeat / (double)mids;
    return 1;
}

typedef struct setting {
    const char *name;
    mf_interp_mode interp;
    mf_track_cost cost;
    int hard;
    mf_refine_mode refine_mode;
} setting;

static void quality_table(const dataset *sets, size_t set_count, const char *work)
{
    static const setting settings[] = {
        {"default (rigid, two-sided, blend 1.5, refine)", MF_INTERP_RIGID, MF_TRACK_COST_TWO_SIDED, 0,
         MF_REFINE_ON},
        {"--refine off", MF_INTERP_RIGID, MF_TRACK_COST_TWO_SIDED, 0, MF_REFINE_OFF},
        {"--interp linear", MF_INTERP_LINEAR, MF_TRACK_COST_TWO_SIDED, 0, MF_REFINE_ON},
        {"--cost one-sided", MF_INTERP_RIGID, MF_TRACK_COST_ONE_SIDED, 0, MF_REFINE_ON},
        {"--blend 0", MF_INTERP_RIGID, MF_TRACK_COST_TWO_SIDED, 1, MF_REFINE_ON},
        {"paper (linear, one-sided, blend 0, no refine)", MF_INTERP_LINEAR, MF_TRACK_COST_ONE_SIDED, 1,
         MF_REFINE_OFF},
    };
    char *out = join(work, "quality");
    printf("quality: 1 frame in %d as input, mean Chamfer of the mid-frames (mesh units), 128^3, L1 distance\n", STEP);
    printf("%-14s %-46s %12s %12s %8s\n", "sequence", "setting", "program", "repeat", "ratio");
    for (size_t s = 0; s < set_count; s++) {
        for (size_t k = 0; k < sizeof settings / sizeof settings[0]; k++) {
            mf_sequence_options options;
            memset(&options, 0, sizeof options);
            options.interpolate.mode = settings[k].interp;
            options.track.cost = settings[k].cost;
            if (settings[k].hard)
                options.blend_voxels = 0;
            options.refine_mode = settings[k].refine_mode;
            mf_sequence_summary summary;
            double program, repeat;
            if (!run_sequence(&sets[s], &options, out, &summary) || !score(&sets[s], out, &program, &repeat))
                continue;
            printf("%-14s %-46s %12.6f %12.6f %8.3f\n", sets[s].name, settings[k].name, program, repeat,
                   program / repeat);
            fflush(stdout);
        }
    }
    bench_remove_folder(out);
    free(out);
    printf("\n");
}

/* What the speed table measures. */
typedef struct speed_plan {
    int resolutions[2];
    int resolution_count;
    int threads[2];
    int thread_count;
    int repeats;
} speed_plan;

static double cpu_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The fastest of several runs of each mode, the two modes taking turns so
 * that a busy machine (other users, clock changes) disturbs both alike:
 * best[mode] is the run of least wall time, cpu[mode] the least process CPU
 * time (seconds; with one thread the work itself, whatever else runs). */
static int best_of(const dataset *d, const mf_sequence_options options[2], const char *out, int repeats,
                   mf_sequence_summary best[2], double cpu[2])
{
    for (int attempt = 0; attempt < repeats; attempt++) {
        for (int mode = 0; mode < 2; mode++) {
            mf_sequence_summary summary;
            double start = cpu_seconds();
            if (!run_sequence(d, &options[mode], out, &summary))
                return 0;
            double used = cpu_seconds() - start;
            if (attempt == 0 || summary.total_ms < best[mode].total_ms)
                best[mode] = summary;
            if (attempt == 0 || used < cpu[mode])
                cpu[mode] = used;
        }
    }
    return 1;
}

/* The index build of the refine stage alone: mf_surface_index_build on
 * every pair's t2 (the fastest of three each), ms per input frame as the
 * stages are; 0 when a frame does not read. */
static double index_build_ms(const dataset *d)
{
    double total = 0;
    for (size_t i = 1; i < d->input_count; i++) {
        mf_mesh *mesh = NULL;
        mf_error err;
        if (mf_mesh_read(d->inputs[i], &mesh, NULL, &err) != MF_OK)
            return 0;
        double best = INFINITY;
        for (int attempt = 0; attempt < 3; attempt++) {
            mf_surface_index *index = NULL;
            double start = cpu_seconds();
            mf_status status = mf_surface_index_build(mesh, &index, &err);
            double used = cpu_seconds() - start;
            mf_surface_index_free(index);
            if (status != MF_OK)
                break;
            best = used < best ? used : best;
        }
        mf_mesh_free(mesh);
        total += best;
    }
    return 1e3 * total / (double)d->input_count;
}

static void speed_table(const dataset *sets, size_t set_count, const char *work, const speed_plan *plan)
{
    const int *resolutions = plan->resolutions, *threads = plan->threads;
    char *out = join(work, "speed");
    double refine_stage_ms[MAX_SETS] = {0}; /* per input frame, default mode */
    printf("speed: end-to-end seconds per input frame (1 frame in %d as input, 3x out; the fastest of %d runs, the\n"
           "two modes taking turns); 'cpu' = process CPU seconds per input frame (the least of the runs);\n"
           "'articulated' = --refine off --color keep; 'added' = default over articulated - 1, by wall time and\n"
           "by CPU time; 'refine +' = the refine stage (refinement and colour matching) over the rest of the\n"
           "same run's time; stages in ms per input frame\n",
           STEP, plan->repeats);
    printf("%-14s %8s %5s %7s %-12s %8s %8s %7s %7s %9s", "sequence", "vertices", "grid", "threads", "mode", "s/frame",
           "cpu", "added", "(cpu)", "refine +");
    for (int stage = 0; stage < MF_STAGE_COUNT; stage++)
        printf(" %11s", mf_sequence_stage_name((mf_sequence_stage)stage));
    printf("\n");
    for (size_t s = 0; s < set_count; s++) {
        for (int r = 0; r < plan->resolution_count; r++) {
            for (int t = 0; t < plan->thread_count; t++) {
                omp_set_num_threads(threads[t]);
                mf_sequence_options options[2];
                for (size_t i_ = 0; i_ < sizeof options / sizeof options[0]; i_++)
                    mf_sequence_options_default(&options[i_]);
                for (int mode = 0; mode < 2; mode++) {
                    options[mode].grid.resolution = resolutions[r];
                    options[mode].track.threads = threads[t];
                }
                options[0].refine_mode = MF_REFINE_OFF;
                options[0].color = MF_COLOR_KEEP;
                mf_sequence_summary summary[2];
                double cpu[2] = {0, 0};
                memset(summary, 0, sizeof summary);
                if (!best_of(&sets[s], options, out, plan->repeats, summary, cpu))
                    continue;
                for (int mode = 0; mode < 2; mode++) {
                    double frames = (double)summary[mode].input_count;
                    printf("%-14s %8u %5d %7d %-12s %8.3f %8.3f", sets[s].name, sets[s].vertices, resolutions[r],
                           threads[t], mode == 0 ? "articulated" : "default", summary[mode].total_ms / 1e3 / frames,
                           cpu[mode] / frames);
                    double refine_ms = summary[mode].stage_ms[MF_STAGE_REFINE];
                    if (mode == 0)
                        printf(" %7s %7s %9s", "", "", "");
                    else
                        printf(" %6.0f%% %6.0f%% %8.0f%%", 100 * (summary[1].total_ms / summary[0].total_ms - 1),
                               100 * (cpu[1] / cpu[0] - 1), 100 * refine_ms / (summary[mode].total_ms - refine_ms));
                    for (int stage = 0; stage < MF_STAGE_COUNT; stage++)
                        printf(" %11.1f", summary[mode].stage_ms[stage] / frames);
                    printf("\n");
                    fflush(stdout);
                }
                refine_stage_ms[s] = summary[1].stage_ms[MF_STAGE_REFINE] / (double)summary[1].input_count;
            }
        }
    }
    bench_remove_folder(out);
    free(out);
    printf("(the bounds pass is the rest of s/frame: it reads every frame once more)\n\n");
    printf("refine stage, ms per input frame (one thread; of the last row of each sequence above):\n");
    printf("%-14s %12s %12s %12s\n", "sequence", "refine", "index build", "the rest");
    omp_set_num_threads(1);
    for (size_t s = 0; s < set_count; s++) {
        double build = index_build_ms(&sets[s]);
        printf("%-14s %12.1f %12.1f %12.1f\n", sets[s].name, refine_stage_ms[s], build, refine_stage_ms[s] - build);
    }
    printf("(the rest: t1 moved to s = 1, the matches -- the first round's exact nearest-point queries are most of\n"
           "it -- the smoothing and the colours; the index build timed on its own, CPU time, fastest of three)\n\n");
}

static int make_synth(const char *dir, mf_synth_motion motion, int resolution, int frames)
{
    mf_synth_options options;
    mf_synth_options_default(&options);
    options.motion = motion;
    options.frames = frames;
    options.resolution = resolution;
    mf_synth *synth = NULL;
    mf_error err;
    int ok = mf_synth_create(&options, &synth, &err) == MF_OK && mf_synth_write(synth, dir, NULL, NULL, &err) == MF_OK;
    if (!ok)
        fprintf(stderr, "bench_run: synth: %s\n", err.message);
    mf_synth_free(synth);
    return ok;
}

int main(int argc, char **argv)
{
    int quality = 1, speed = 1;
    const char *cesium_dir = "../shared/data/cesiumman-walk";
    speed_plan plan = {{128, 256}, 2, {1, 2}, 2, 2};
    for (int i = 1; i < argc; i++) {
        int value = i + 1 < argc ? atoi(argv[i + 1]) : 0;
        if (strcmp(argv[i], "--quality") == 0)
            speed = 0;
        else if (strcmp(argv[i], "--speed") == 0)
            quality = 0;
        else if (strcmp(argv[i], "--grid") == 0 && value >= 16) {
            plan.resolutions[0] = value;
            plan.resolution_count = 1;
            i++;
        } else if (strcmp(argv[i], "--threads") == 0 && value >= 1) {
            plan.threads[0] = value;
            plan.thread_count = 1;
            i++;
        } else if (strcmp(argv[i], "--repeats") == 0 && value >= 1) {
            plan.repeats = value;
            i++;
        } else if (argv[i][0] == '-') {
            fprintf(stderr, "usage: bench_run [--quality | --speed] [--grid N] [--threads N] [--repeats N] "
                            "[CESIUMMAN_DIR]\n");
            return 1;
        } else
            cesium_dir = argv[i];
    }
    char work[] = "/tmp/mf-bench-run-XXXXXX";
    if (!mkdtemp(work)) {
        perror("bench_run: mkdtemp");
        return 1;
    }
    char *arms_dir = join(work, "arms"), *synth_dir = join(work, "synth20k");
    dataset sets[MAX_SETS];
    size_t quality_count = 0, speed_count = 0;
    dataset cesium, arms, synth20k;
    int have_cesium = dataset_open(&cesium, "cesiumman", cesium_dir, "frames/frame_%03d.ply", 46);
    if (!have_cesium)
        printf("(no CesiumMan data at %s: its rows are skipped)\n\n", cesium_dir);
    /* 46 frames: 16 inputs, like CesiumMan's 0, 3, ..., 45. */
    int have_arms = make_synth(arms_dir, MF_SYNTH_MOTION_ARMS, 0, 46) &&
                    dataset_open(&arms, "synth arms", arms_dir, "frame_%04d.ply", 46);
    if (quality) {
        if (have_cesium)
            sets[quality_count++] = cesium;
        if (have_arms)
            sets[quality_count++] = arms;
        quality_table(sets, quality_count, work);
    }
    if (speed) {
        /* The walk at the default resolution: about 20k vertices a frame. */
        int have_synth = make_synth(synth_dir, MF_SYNTH_MOTION_WALK, 0, 46) &&
                         dataset_open(&synth20k, "synth walk", synth_dir, "frame_%04d.ply", 46);
        if (have_cesium)
            sets[speed_count++] = cesium;
        if (have_synth)
            sets[speed_count++] = synth20k;
        speed_table(sets, speed_count, work, &plan);
        if (have_synth)
            dataset_release(&synth20k);
    }
    if (have_cesium)
        dataset_release(&cesium);
    if (have_arms)
        dataset_release(&arms);
    bench_remove_folder(arms_dir);
    bench_remove_folder(synth_dir);
    rmdir(work);
    free(arms_dir);
    free(synth_dir);
    return 0;
}
