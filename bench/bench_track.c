/* Benchmark of the motion estimation (track.c): per frame pair at 128 voxels
 * on the CesiumMan walk (every frame and every 3rd) and on synthetic walk
 * and arms sequences, milliseconds and cost evaluations of gradient and full
 * search with both costs and the other options, single thread, and the
 * joint errors against the ground truth (per frame and per joint for the
 * default configuration).
 *
 *   bench_track [--quick] [--data DIR]
 *
 * DIR is the shared data folder (default: ../shared/data beside the
 * repository, or $MF_SHARED_DATA). The full search runs on the first 4
 * frames only (it is about 100 times slower); --quick shortens everything.
 * "paper" rows: one-sided cost over every reference voxel, one sweep per
 * frame (the descent stays bounded by +-range, unlike the paper's). */
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "bench_data.h"
#include "track_fixture.h"

typedef struct bench_config {
    const char *name;
    mf_track_cost cost;
    mf_track_search search;
    mf_track_voxels voxels;
    int passes;
    int predict;
    mf_track_sample sample;
    int euclidean;
    int no_recovery; /* the lost-limb wide search off */
} bench_config;

#define TWO MF_TRACK_COST_TWO_SIDED
#define ONE MF_TRACK_COST_ONE_SIDED
#define GRADIENT MF_TRACK_SEARCH_GRADIENT
#define FULL MF_TRACK_SEARCH_FULL
#define SURFACE MF_TRACK_VOXELS_SURFACE
#define ALL MF_TRACK_VOXELS_ALL
#define NEAREST MF_TRACK_SAMPLE_NEAREST
#define TRILINEAR MF_TRACK_SAMPLE_TRILINEAR

static const bench_config configs[] = {
    {"gradient two-sided (default)", TWO, GRADIENT, SURFACE, 0, 0, NEAREST, 0, 0},
    {"gradient two-sided, all voxels", TWO, GRADIENT, ALL, 0, 0, NEAREST, 0, 0},
    {"gradient two-sided, 1 pass", TWO, GRADIENT, SURFACE, 1, 0, NEAREST, 0, 0},
    {"gradient two-sided, 2 passes", TWO, GRADIENT, SURFACE, 2, 0, NEAREST, 0, 0},
    {"gradient two-sided, no recovery", TWO, GRADIENT, SURFACE, 0, 0, NEAREST, 0, 1},
    {"gradient two-sided, --predict", TWO, GRADIENT, SURFACE, 0, 1, NEAREST, 0, 0},
    {"gradient two-sided, trilinear", TWO, GRADIENT, SURFACE, 0, 0, TRILINEAR, 0, 0},
    {"gradient two-sided, euclidean", TWO, GRADIENT, SURFACE, 0, 0, NEAREST, 1, 0},
    {"gradient one-sided", ONE, GRADIENT, SURFACE, 0, 0, NEAREST, 0, 0},
    {"gradient one-sided, paper", ONE, GRADIENT, ALL, 1, 0, NEAREST, 0, 0},
    {"full two-sided", TWO, FULL, SURFACE, 0, 0, NEAREST, 0, 0},
    {"full one-sided, paper", ONE, FULL, ALL, 1, 0, NEAREST, 0, 0},
};
#define CONFIG_COUNT (sizeof configs / sizeof configs[0])

static void print_per_joint(const char *title, const fixture_score *s)
{
    printf("\n%s: error per joint over frames 1.. (voxels)\n", title);
    printf("  %-16s %8s %8s\n", "joint", "mean", "max");
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        printf("  %-16s %8.3f %8.3f\n", mf_joint_name(j), s->summary.joint_mean[j], s->summary.joint_max[j]);
    for (int e = 0; e < MF_END_COUNT; e++)
        printf("  %-16s %8.3f %8.3f\n", mf_end_name(e), s->summary.end_mean[e], s->summary.end_max[e]);
    printf("  %-16s %8.3f %8.3f\n", "all joints", s->summary.mean, s->summary.max);
    printf("  %-16s %8.3f %8.3f\n", "all ends", s->summary.end_mean_all, s->summary.end_max_all);
}

static void print_per_frame(const fixture *f, const mf_motion *motion, const mf_joint_error *errors)
{
    printf("  %5s %5s %8s %8s %-16s %8s %7s %6s\n", "frame", "truth", "mean", "max", "worst", "ends", "evals", "ms");
    for (size_t i = 0; i < motion->frame_count; i++) {
        mf_joint_error_summary one;
        mf_joint_error_summarize(errors, i + 1, i, &one);
        printf("  %5zu %5zu %8.3f %8.3f %-16s %8.3f %7llu %6.1f\n", i, i * f->truth_step, one.mean, one.max,
               mf_joint_name(one.max_joint), one.end_mean_all, (unsigned long long)motion->frames[i].evaluations,
               motion->frames[i].milliseconds);
    }
}

/* Runs the configurations on one sequence; frames_full limits the full searches. */
static int bench_sequence(const char *title, fixture *f, size_t frames_full, int per_joint, int per_frame)
{
    printf("\n== %s: %zu frames (truth step %zu), grid %d x %d x %d, voxel %.4g, %zu reference voxels\n", title,
           f->count, f->truth_step, f->grid.dims[0], f->grid.dims[1], f->grid.dims[2], f->grid.voxel_size,
           f->volumes[0]->occupied_count);
    printf("%-31s %6s %9s %9s %8s %8s %8s %10s %9s\n", "configuration", "frames", "mean_vox", "max_vox", "ends_vox",
           "frame1", "last", "evals/fr", "ms/frame");
    size_t all = f->count;
    mf_joint_error *errors = calloc(all, sizeof *errors);
    if (!errors)
        return 1;
    for (size_t c = 0; c < CONFIG_COUNT; c++) {
        mf_track_options options;
        mf_track_options_default(&options);
        options.cost = configs[c].cost;
        options.search = configs[c].search;
        options.passes = configs[c].passes;
        options.recover_threshold = configs[c].no_recovery ? -1 : 0;
        options.predict = configs[c].predict;
        options.sample = configs[c].sample;
        options.voxels = configs[c].voxels;
        options.threads = 1;
        f->count = configs[c].search == MF_TRACK_SEARCH_FULL && frames_full < all ? frames_full : all;
        mf_motion *motion = NULL;
        mf_error err;
        fixture_score score;
        if (fixture_track_on(f, &options, 0, configs[c].euclidean, &motion, &err) != MF_OK ||
            fixture_score_motion(f, motion, errors, &score, &err) != MF_OK) {
            fprintf(stderr, "bench_track: %s: %s\n", configs[c].name, err.message);
            f->count = all;
            free(errors);
            return 1;
        }
        printf("%-31s %6zu %9.3f %9.3f %8.3f %8.3f %8.3f %10.0f %9.1f\n", configs[c].name, f->count,
               score.summary.mean, score.summary.max, score.summary.end_mean_all, score.first_frame_mean,
               score.last_frame_mean, score.evaluations_per_frame, score.ms_per_frame);
        fflush(stdout);
        if (c == 0 && per_frame)
            print_per_frame(f, motion, errors);
        if (c == 0 && per_joint)
            print_per_joint(configs[c].name, &score);
        mf_motion_free(motion);
        f->count = all;
    }
    free(errors);
    return 0;
}

int main(int argc, char **argv)
{
    int quick = 0;
    const char *data = bench_default_data_dir();
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--quick") == 0)
            quick = 1;
        else if (strcmp(argv[i], "--data") == 0 && i + 1 < argc)
            data = argv[++i];
        else {
            fprintf(stderr, "usage: bench_track [--quick] [--data DIR]\n");
            return 1;
        }
    }
    /* Single thread everywhere, voxelization included. */
    omp_set_num_threads(1);
    printf("bench_track: motion estimation at 128 voxels, single thread; errors in voxels of the grid\n");
    char dir[4096];
    snprintf(dir, sizeof dir, "%s/cesiumman-walk", data);
    struct stat info;
    int status = 0;
    if (stat(dir, &info) == 0) {
        size_t steps[2] = {1, 3};
        for (int k = 0; k < 2 && status == 0; k++) {
            fixture f;
            mf_error err;
            if (fixture_load_cesiumman(dir, steps[k], 128, MF_DISTANCE_L1, &f, &err) != MF_OK) {
                fprintf(stderr, "bench_track: %s\n", err.message);
                return 1;
            }
            if (fixture_add_euclidean(&f, &err) != MF_OK) {
                fprintf(stderr, "bench_track: %s\n", err.message);
                return 1;
            }
            if (quick)
                f.count = f.count > 8 ? 8 : f.count; /* the rest are freed below */
            size_t kept = (f.truth->frame_count + steps[k] - 1) / steps[k];
            char title[128];
            snprintf(title, sizeof title, "CesiumMan walk, %s", steps[k] == 1 ? "every frame" : "every 3rd frame");
            status = bench_sequence(title, &f, quick ? 2 : 4, 1, 1);
            f.count = kept;
            fixture_free(&f);
        }
    } else {
        printf("\n(%s not found: CesiumMan skipped)\n", dir);
    }
    static const mf_synth_motion motions[] = {MF_SYNTH_MOTION_WALK, MF_SYNTH_MOTION_ARMS};
    for (int m = 0; m < 2 && status == 0; m++) {
        for (size_t step = 1; step <= 3 && status == 0; step += 2) {
            fixture f;
            mf_error err;
            int clip = quick ? 12 : 30;
            if (fixture_make_synth(motions[m], clip, 30.0, step, 128, MF_DISTANCE_L1, &f, &err) != MF_OK ||
                fixture_add_euclidean(&f, &err) != MF_OK) {
                fprintf(stderr, "bench_track: %s\n", err.message);
                return 1;
            }
            char title[128];
            snprintf(title, sizeof title, "synthetic %s, %d frames at 30 fps, %s",
                     mf_synth_motion_name(motions[m]), clip, step == 1 ? "every frame" : "every 3rd frame");
            status = bench_sequence(title, &f, quick ? 2 : 4, m == 0 && step == 1, 0);
            fixture_free(&f);
        }
    }
    return status;
}
