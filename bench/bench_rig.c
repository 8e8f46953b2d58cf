/* Benchmark of the automatic rig (track/autorig.c, mf_autorig; issue 15): the
 * joints and ends it finds against the true rig, per point (the 10 joints and
 * the 5 ends), in voxels of the sequence's 128^3 lattice -- the voxel size
 * mf_grid_fit_frames gives for every frame's box of the whole sequence at
 * resolution 128 and the default margin; a scaled copy uses that size times
 * the scale, a rotated one the same size, so the target is the same in every
 * orientation and unit. Data sets:
 *   - cesiumman: CesiumMan walk (DATA/cesiumman-walk, truth joints.json),
 *     frame 0 and every one of its 48 frames;
 *   - arms, walk, turn, dance: each `midframe synth` motion (default options,
 *     60 frames), frames 0, 15, 30 and 45 (truth mf_synth_truth);
 *   - pose:NAME (the 9 start poses) and outfit:dress, outfit:coat: frame 0 of
 *     the default synth motion with that option;
 * each upright, under 24 seeded uniform random rotations (a unit quaternion
 * from three uniforms: K. Shoemake, "Uniform random rotations", Graphics
 * Gems III, 1992) each with a random translation of up to 5 box diagonals per
 * axis, and scaled by 0.001 and 1000 (upright); then the speed on pjump-72 and
 * basketball-10 frame 0. One thread (omp_set_num_threads(1), here only).
 * Targets (issue 15): mean over the 15 points <= 1.5 voxels, max <= 4.
 * A swap: the rig's mean error with its left and right exchanged is lower
 * than as given (counted apart; the error as given is the one reported).
 * Markdown tables; figures only, nothing here passes or fails on them.
 *
 *   bench_rig [--quick] [--data DIR] [--case NAME] [--rotations N] [--jobs N] [--csv FILE]
 *   bench_rig --write-rig MESH OUT.json [--preview PNG]
 *   bench_rig --rotate-seq IN_DIR OUT_DIR [--rotation z-up|oblique]
 *
 * --quick: frame 0 of every data set, 4 rotations (the first 4 of the 24), and
 * the synthetic sequences' voxel sizes from frames extracted at resolution 64
 * (within 0.1% of the full ones: 0.0152063 against 0.015214 for arms; the size
 * is printed). --case: one data set (cesiumman, arms, walk,
 * turn, dance, pose:NAME or NAME, outfit:NAME or NAME, poses, outfits, synth,
 * speed). --rotations: the first N of the 24 (0 to 24). --jobs: N rigs at a
 * time, each on one thread (default 1; the errors do not change, the ms/rig
 * are then under load; the speed section always runs alone). --csv: one row
 * per rig and point. --write-rig: mf_autorig on one mesh, written as
 * midframe-rig/1 (exit 2 when no person is found), and with --preview its
 * preview (mf_render_write_rig_preview; also when no person is found).
 * --rotate-seq: every .ply of IN_DIR rotated by one fixed rotation (z-up: +90
 * degrees about x, so y-up becomes z-up; oblique: the bench's first random
 * rotation) and moved by (0.5, -1, 2), written as binary PLY to OUT_DIR under
 * the same names (for bench/rig_e2e.sh). DIR defaults to ../shared/data beside
 * the repository, or $MF_SHARED_DATA. */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "base/mathx.h"
#include "base/rng.h"
#include "bench_data.h"
#include "midframe_tools.h"
#include "model/model_internal.h"
#include "tools/synth_internal.h"

#define POINTS (MF_JOINT_COUNT + MF_END_COUNT)
#define ROTATIONS 24
#define QUICK_ROTATIONS 4
#define ROTATION_SEED 15u
#define QUICK_BOX_RESOLUTION 64
#define MAX_DATASETS 24
#define MAX_PICKS 4
#define TARGET_MEAN 1.5
#define TARGET_MAX 4.0

typedef enum variant { UPRIGHT = 0, ROTATED, SCALED, VARIANT_COUNT } variant;
static const char *const variant_names[VARIANT_COUNT] = {"upright", "rotated", "scaled"};
static const double scales[2] = {0.001, 1000.0};

/* Short column names of the per-joint tables, in point order (joints, then ends). */
static const char *const short_names[POINTS] = {"pelv", "neck", "lsho", "lelb", "rsho", "relb", "lhip", "lkne",
                                                "rhip", "rkne", "head", "lwri", "rwri", "lank", "rank"};

/* out = scale * (m * p) + t. */
typedef struct transform {
    double m[9];
    double scale;
    double t[3];
} transform;

/* One rig of one case. */
typedef struct record {
    int dataset, frame;
    variant kind;
    int index;            /* the rotation (0..23) or the scale (0, 1) */
    mf_status status;
    char *message;        /* failures only (malloc'd) */
    double error[POINTS]; /* voxels; NaN where the truth has no such end */
    double mean, max, swapped_mean;
    int worst;            /* the point of max */
    double ms;
    mf_facing_cue cue;
    int disagree, headless;
} record;

typedef struct dataset {
    char name[32];
    double voxel;    /* mesh units, upright */
    int frames;      /* frames of the sequence */
    int rigged;      /* frames rigged */
} dataset;

typedef struct bench {
    int quick, rotation_count, jobs;
    const char *data, *only;
    transform rotations[ROTATIONS]; /* translations in box diagonals */
    dataset sets[MAX_DATASETS];
    int set_count;
    record *records;
    size_t count, capacity;
} bench;

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return 1e3 * (double)ts.tv_sec + 1e-6 * (double)ts.tv_nsec;
}

static const char *point_name(int p)
{
    return p < MF_JOINT_COUNT ? mf_joint_name(p) : mf_end_name(p - MF_JOINT_COUNT);
}

static const double *rig_point(const mf_rig *rig, int p)
{
    return p < MF_JOINT_COUNT ? rig->joints[p] : rig->ends[p - MF_JOINT_COUNT];
}

static int rig_has_point(const mf_rig *rig, int p)
{
    return p < MF_JOINT_COUNT || rig->has_end[p - MF_JOINT_COUNT];
}

static void die(const char *what, const mf_error *err)
{
    fprintf(stderr, "bench_rig: %s: %s\n", what, err ? err->message : strerror(errno));
    exit(1);
}

/* ---- Transforms ----------------------------------------------------------------------------- */

/* The bench's rotations: Shoemake's uniform quaternion from three uniforms of
 * one fixed stream, and a translation uniform in [-5, 5] per axis (box
 * diagonals), so every run and every case sees the same 24. */
static void make_rotations(transform out[ROTATIONS])
{
    uint64_t state = ROTATION_SEED;
    for (int r = 0; r < ROTATIONS; r++) {
        double u1 = mf__rng_unit(&state), u2 = mf__rng_unit(&state), u3 = mf__rng_unit(&state);
        double a = sqrt(1 - u1), b = sqrt(u1), tau = 2 * M_PI;
        double q[4] = {b * cos(tau * u3), a * sin(tau * u2), a * cos(tau * u2), b * sin(tau * u3)};
        mf_quat_normalize(q);
        mf_quat_to_matrix(q, out[r].m);
        out[r].scale = 1;
        for (int k = 0; k < 3; k++)
            out[r].t[k] = 5 * (2 * mf__rng_unit(&state) - 1);
    }
}

static void transform_identity(transform *x, double scale)
{
    memset(x, 0, sizeof *x);
    x->m[0] = x->m[4] = x->m[8] = 1;
    x->scale = scale;
}

static void transform_point(const transform *x, const double p[3], double out[3])
{
    double r[3];
    mf_mat3_apply(x->m, p, r);
    for (int k = 0; k < 3; k++)
        out[k] = x->scale * r[k] + x->t[k];
}

static mf_status transform_mesh(const mf_mesh *mesh, const transform *x, mf_mesh **out, mf_error *err)
{
    mf_status status = mf_mesh_copy(mesh, out, err);
    if (status != MF_OK)
        return status;
    for (uint32_t i = 0; i < mesh->vertex_count; i++) {
        float *v = (*out)->positions + 3 * (size_t)i;
        double p[3] = {v[0], v[1], v[2]}, q[3];
        transform_point(x, p, q);
        for (int k = 0; k < 3; k++)
            v[k] = (float)q[k];
    }
    return MF_OK;
}

static void transform_rig(const mf_rig *rig, const transform *x, mf_rig *out)
{
    *out = *rig;
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        transform_point(x, rig->joints[j], out->joints[j]);
    for (int e = 0; e < MF_END_COUNT; e++)
        transform_point(x, rig->ends[e], out->ends[e]);
}

static double box_diagonal(const mf_mesh *mesh)
{
    float lo[3], hi[3];
    mf_mesh_compute_bounds(mesh, lo, hi);
    double d[3] = {(double)hi[0] - lo[0], (double)hi[1] - lo[1], (double)hi[2] - lo[2]};
    return mf_v3_length(d);
}

/* ---- Scoring -------------------------------------------------------------------------------- */

/* The rig with the subject's left and right exchanged (joints and ends). */
static void swap_sides(const mf_rig *rig, mf_rig *out)
{
    static const int joint_pairs[4][2] = {{MF_JOINT_LEFT_SHOULDER, MF_JOINT_RIGHT_SHOULDER},
                                          {MF_JOINT_LEFT_ELBOW, MF_JOINT_RIGHT_ELBOW},
                                          {MF_JOINT_LEFT_HIP, MF_JOINT_RIGHT_HIP},
                                          {MF_JOINT_LEFT_KNEE, MF_JOINT_RIGHT_KNEE}};
    static const int end_pairs[2][2] = {{MF_END_LEFT_HAND, MF_END_RIGHT_HAND}, {MF_END_LEFT_FOOT, MF_END_RIGHT_FOOT}};
    *out = *rig;
    for (int i = 0; i < 4; i++) {
        mf_v3_copy(out->joints[joint_pairs[i][0]], rig->joints[joint_pairs[i][1]]);
        mf_v3_copy(out->joints[joint_pairs[i][1]], rig->joints[joint_pairs[i][0]]);
    }
    for (int i = 0; i < 2; i++) {
        int a = end_pairs[i][0], b = end_pairs[i][1];
        mf_v3_copy(out->ends[a], rig->ends[b]);
        mf_v3_copy(out->ends[b], rig->ends[a]);
        out->has_end[a] = rig->has_end[b];
        out->has_end[b] = rig->has_end[a];
    }
}

/* Errors of found against truth in voxels (NaN where either lacks the point);
 * returns their mean, with the largest and its point. */
static double rig_errors(const mf_rig *found, const mf_rig *truth, double voxel, double error[POINTS],
                         double *out_max, int *out_worst)
{
    double sum = 0, max = -1;
    int n = 0;
    for (int p = 0; p < POINTS; p++) {
        error[p] = NAN;
        if (!rig_has_point(found, p) || !rig_has_point(truth, p))
            continue;
        error[p] = mf_v3_distance(rig_point(found, p), rig_point(truth, p)) / voxel;
        sum += error[p];
        n++;
        if (error[p] > max) {
            max = error[p];
            *out_worst = p;
        }
    }
    *out_max = max;
    return n ? sum / n : NAN;
}

static void score_record(record *r, const mf_rig *found, const mf_rig *truth, double voxel)
{
    double swapped[POINTS], swapped_max;
    int swapped_worst = 0;
    mf_rig exchanged;
    r->worst = 0;
    r->mean = rig_errors(found, truth, voxel, r->error, &r->max, &r->worst);
    swap_sides(found, &exchanged);
    r->swapped_mean = rig_errors(&exchanged, truth, voxel, swapped, &swapped_max, &swapped_worst);
}

static int is_swap(const record *r)
{
    return r->status == MF_OK && r->swapped_mean < r->mean;
}

static int meets_target(const record *r)
{
    return r->status == MF_OK && r->mean <= TARGET_MEAN && r->max <= TARGET_MAX;
}

/* The scoring on known answers: the truth itself scores 0 and no swap, the
 * truth with its pelvis moved by 0.5 (one voxel of 0.5) scores exactly 1 at
 * the pelvis and 1/15 on average, the truth with its sides exchanged is a
 * swap. Run before every bench, so the tables never come from a broken
 * harness. */
static void check_scoring(void)
{
    mf_rig truth, swapped;
    memset(&truth, 0, sizeof truth);
    for (int p = 0; p < POINTS; p++) {
        double *q = p < MF_JOINT_COUNT ? truth.joints[p] : truth.ends[p - MF_JOINT_COUNT];
        mf_v3_set(q, p % 2 ? 0.2 * p : -0.1 * p, 0.1 * p, 0.01 * p * p);
    }
    memset(truth.has_end, 1, sizeof truth.has_end);
    swap_sides(&truth, &swapped);
    mf_rig moved = truth;
    moved.joints[MF_JOINT_TORSO_CENTER][0] += 0.3;
    moved.joints[MF_JOINT_TORSO_CENTER][1] += 0.4;
    record same = {.status = MF_OK}, off = {.status = MF_OK}, other = {.status = MF_OK};
    score_record(&same, &truth, &truth, 0.5);
    score_record(&off, &moved, &truth, 0.5);
    score_record(&other, &swapped, &truth, 0.5);
    int off_right = fabs(off.max - 1) < 1e-9 && off.worst == MF_JOINT_TORSO_CENTER && fabs(off.mean - 1.0 / 15) < 1e-9;
    if (same.mean != 0 || same.max != 0 || is_swap(&same) || !off_right || is_swap(&off) || !is_swap(&other)) {
        fprintf(stderr, "bench_rig: the scoring fails its own check\n");
        exit(4);
    }
}

/* ---- Running the rig ------------------------------------------------------------------------ */

static record *add_record(bench *b)
{
    if (b->count == b->capacity) {
        size_t capacity = b->capacity ? 2 * b->capacity : 256;
        record *grown = realloc(b->records, capacity * sizeof *grown);
        if (!grown)
            die("records", NULL);
        b->records = grown;
        b->capacity = capacity;
    }
    record *r = &b->records[b->count++];
    memset(r, 0, sizeof *r);
    return r;
}

/* Runs the rig on one mesh and scores it into r (labelled by the caller). */
static void rig_one(record *r, const mf_mesh *mesh, const mf_rig *truth, double voxel)
{
    mf_autorig_result result;
    mf_error err;
    memset(&result, 0, sizeof result);
    double start = now_ms();
    r->status = mf_autorig(mesh, NULL, &result, &err);
    r->ms = now_ms() - start;
    if (r->status != MF_OK) {
        r->message = strdup(err.message);
        for (int p = 0; p < POINTS; p++)
            r->error[p] = NAN;
        r->mean = r->max = r->swapped_mean = NAN;
        return;
    }
    r->cue = result.facing_cue;
    r->disagree = result.cues_disagree != 0;
    r->headless = result.headless != 0;
    score_record(r, &result.rig, truth, voxel);
}

/* Variant i of a case: 0 upright, then the rotations, then the scales. */
static void case_variant(const bench *b, int i, double diagonal, record *r, transform *x)
{
    r->kind = i == 0 ? UPRIGHT : i <= b->rotation_count ? ROTATED : SCALED;
    r->index = r->kind == ROTATED ? i - 1 : r->kind == SCALED ? i - 1 - b->rotation_count : 0;
    if (r->kind == ROTATED) {
        *x = b->rotations[r->index];
        mf_v3_scale(x->t, x->t, diagonal);
    } else {
        transform_identity(x, r->kind == SCALED ? scales[r->index] : 1.0);
    }
}

/* One mesh and its true rig: upright, under the rotations, under the scales;
 * b->jobs rigs at a time (each on one thread), each into its own record, so
 * the records do not depend on the number of jobs. */
static void rig_case(bench *b, int set, int frame, const mf_mesh *mesh, const mf_rig *truth)
{
    double voxel = b->sets[set].voxel, diagonal = box_diagonal(mesh);
    int n = 1 + b->rotation_count + 2;
    size_t base = b->count;
    for (int i = 0; i < n; i++) {
        record *r = add_record(b);
        r->dataset = set;
        r->frame = frame;
    }
    record *records = b->records + base;
#pragma omp parallel for num_threads(b->jobs) schedule(dynamic)
    for (int i = 0; i < n; i++) {
        transform x;
        case_variant(b, i, diagonal, &records[i], &x);
        mf_mesh *moved = NULL;
        mf_error err;
        if (transform_mesh(mesh, &x, &moved, &err) != MF_OK)
            die("transform", &err);
        mf_rig moved_truth;
        transform_rig(truth, &x, &moved_truth);
        rig_one(&records[i], moved, &moved_truth, voxel * x.scale);
        mf_mesh_free(moved);
    }
}

/* The voxel size of a sequence's 128^3 lattice, from its frames' boxes. */
static double sequence_voxel(const float *lo, const float *hi, size_t count)
{
    mf_grid_options options;
    mf_grid_options_default(&options);
    options.resolution = 128;
    mf_sequence_grid grid;
    mf_error err;
    if (mf_grid_fit_frames(lo, hi, count, NULL, &options, &grid, &err) != MF_OK)
        die("the sequence's lattice", &err);
    return grid.lattice.voxel_size;
}

static int add_dataset(bench *b, const char *name, double voxel, int frames, int rigged)
{
    if (b->set_count == MAX_DATASETS) {
        fprintf(stderr, "bench_rig: more than %d data sets\n", MAX_DATASETS);
        exit(4);
    }
    dataset *d = &b->sets[b->set_count];
    snprintf(d->name, sizeof d->name, "%s", name);
    d->voxel = voxel;
    d->frames = frames;
    d->rigged = rigged;
    return b->set_count++;
}

/* Whether --case asks for this data set: its name, its name after the colon
 * (pose:t-pose -> t-pose), or its group. */
static int selected(const bench *b, const char *group, const char *name)
{
    if (!b->only)
        return 1;
    const char *colon = strchr(name, ':');
    return strcmp(b->only, name) == 0 || strcmp(b->only, group) == 0 || (colon && strcmp(b->only, colon + 1) == 0);
}

static void report_dataset(const bench *b, int set, size_t first_record, double start_ms, const char *note)
{
    const dataset *d = &b->sets[set];
    printf("- %s: %d of %d frames rigged, voxel %.6g (128^3 lattice of the %d frames%s), %zu rigs in %.1f s\n",
           d->name, d->rigged, d->frames, d->voxel, d->frames, note, b->count - first_record,
           (now_ms() - start_ms) / 1e3);
    fflush(stdout);
}

/* ---- Data sets ------------------------------------------------------------------------------ */

static void bench_cesiumman(bench *b)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/cesiumman-walk/joints.json", b->data);
    struct stat info;
    if (stat(path, &info) != 0) {
        printf("- cesiumman: skipped (%s not found)\n", path);
        return;
    }
    double start = now_ms();
    size_t first = b->count;
    mf_motion *truth = NULL;
    mf_error err;
    if (mf_motion_read(path, &truth, &err) != MF_OK)
        die("cesiumman", &err);
    size_t n = truth->frame_count, rigged = b->quick ? 1 : n;
    mf_mesh **meshes = calloc(n, sizeof *meshes);
    float *lo = malloc(3 * n * sizeof *lo), *hi = malloc(3 * n * sizeof *hi);
    if (!meshes || !lo || !hi)
        die("cesiumman", NULL);
    for (size_t i = 0; i < n; i++) {
        snprintf(path, sizeof path, "%s/cesiumman-walk/frames/frame_%03zu.ply", b->data, i);
        if (mf_mesh_read(path, &meshes[i], NULL, &err) != MF_OK)
            die("cesiumman", &err);
        mf_mesh_compute_bounds(meshes[i], lo + 3 * i, hi + 3 * i);
    }
    int set = add_dataset(b, "cesiumman", sequence_voxel(lo, hi, n), (int)n, (int)rigged);
    for (size_t i = 0; i < rigged; i++)
        rig_case(b, set, (int)i, meshes[i], &truth->frames[i].posed);
    report_dataset(b, set, first, start, "");
    for (size_t i = 0; i < n; i++)
        mf_mesh_free(meshes[i]);
    free(meshes);
    free(lo);
    free(hi);
    mf_motion_free(truth);
}

/* Every frame's box of a synthetic sequence; keeps the frames in picks
 * (made at the options' own resolution). In --quick the boxes come from a
 * copy at QUICK_BOX_RESOLUTION and the picks are made apart. */
static void synth_boxes(const bench *b, const mf_synth_options *options, const int *picks, int pick_count,
                        float *lo, float *hi, mf_mesh **kept)
{
    mf_synth_options box_options = *options;
    if (b->quick)
        box_options.resolution = QUICK_BOX_RESOLUTION;
    mf_synth *synth = NULL, *box_synth = NULL;
    mf_error err;
    if (mf_synth_create(options, &synth, &err) != MF_OK || mf_synth_create(&box_options, &box_synth, &err) != MF_OK)
        die("synth", &err);
    for (int f = 0; f < options->frames; f++) {
        mf_mesh *mesh = NULL;
        if (mf_synth_frame(box_synth, f, &mesh, NULL, &err) != MF_OK)
            die("synth", &err);
        mf_mesh_compute_bounds(mesh, lo + 3 * f, hi + 3 * f);
        int keep = -1;
        for (int k = 0; k < pick_count; k++)
            keep = picks[k] == f ? k : keep;
        if (keep >= 0 && !b->quick)
            kept[keep] = mesh;
        else
            mf_mesh_free(mesh);
    }
    for (int k = 0; b->quick && k < pick_count; k++)
        if (mf_synth_frame(synth, picks[k], &kept[k], NULL, &err) != MF_OK)
            die("synth", &err);
    mf_synth_free(box_synth);
    mf_synth_free(synth);
}

/* One synthetic sequence: frame 0, and with `later` frames N/4, N/2, 3N/4. */
static void bench_synth_sequence(bench *b, const char *name, const mf_synth_options *options, int later)
{
    double start = now_ms();
    size_t first = b->count;
    int n = options->frames, picks[MAX_PICKS] = {0, n / 4, n / 2, 3 * n / 4};
    int pick_count = later && !b->quick ? MAX_PICKS : 1;
    mf_mesh *kept[MAX_PICKS] = {NULL};
    float *lo = malloc(3 * (size_t)n * sizeof *lo), *hi = malloc(3 * (size_t)n * sizeof *hi);
    if (!lo || !hi)
        die(name, NULL);
    synth_boxes(b, options, picks, pick_count, lo, hi, kept);
    mf_synth *synth = NULL;
    mf_motion *truth = NULL;
    mf_error err;
    if (mf_synth_create(options, &synth, &err) != MF_OK || mf_synth_truth(synth, &truth, &err) != MF_OK)
        die(name, &err);
    int set = add_dataset(b, name, sequence_voxel(lo, hi, (size_t)n), n, pick_count);
    for (int k = 0; k < pick_count; k++) {
        rig_case(b, set, picks[k], kept[k], &truth->frames[picks[k]].posed);
        mf_mesh_free(kept[k]);
    }
    report_dataset(b, set, first, start, b->quick ? ", extracted at resolution 64" : "");
    mf_motion_free(truth);
    mf_synth_free(synth);
    free(lo);
    free(hi);
}

static void bench_synth(bench *b)
{
    for (int m = 0; m < MF_SYNTH_MOTION_COUNT; m++) {
        const char *name = mf_synth_motion_name((mf_synth_motion)m);
        if (!selected(b, "synth", name))
            continue;
        mf_synth_options options;
        mf_synth_options_default(&options);
        options.motion = (mf_synth_motion)m;
        bench_synth_sequence(b, name, &options, 1);
    }
    for (int p = 0; p < MF_SYNTH_START_COUNT; p++) {
        char name[32];
        snprintf(name, sizeof name, "pose:%s", mf_synth_start_pose_name((mf_synth_start_pose)p));
        if (!selected(b, "poses", name) && !selected(b, "synth", name))
            continue;
        mf_synth_options options;
        mf_synth_options_default(&options);
        options.start_pose = (mf_synth_start_pose)p;
        bench_synth_sequence(b, name, &options, 0);
    }
    static const mf_synth_outfit outfits[2] = {MF_SYNTH_OUTFIT_DRESS, MF_SYNTH_OUTFIT_COAT};
    for (int o = 0; o < 2; o++) {
        char name[32];
        snprintf(name, sizeof name, "outfit:%s", mf_synth_outfit_name(outfits[o]));
        if (!selected(b, "outfits", name) && !selected(b, "synth", name))
            continue;
        mf_synth_options options;
        mf_synth_options_default(&options);
        options.outfit = outfits[o];
        bench_synth_sequence(b, name, &options, 0);
    }
}

/* ---- Tables --------------------------------------------------------------------------------- */

/* What a group of records (one data set, some frames, some variants) adds up to. */
typedef struct group {
    int rigs, failures, meets, swaps, scored;
    double mean_sum, max, ms_sum;
    const record *worst; /* the record of max */
    double point_sum[POINTS], point_max[POINTS];
    int point_n[POINTS];
    int cues[MF_FACING_CUE_FACE + 1], disagree, headless;
} group;

/* Adds the records of a data set to g. frames: 0 frame 0 only, 1 every
 * rigged frame; kind: a variant, or -1 for all. */
static void summarize_into(const bench *b, int set, int frames, int kind, group *g)
{
    for (size_t i = 0; i < b->count; i++) {
        const record *r = &b->records[i];
        if (r->dataset != set || (frames == 0 && r->frame != 0) || (kind >= 0 && (int)r->kind != kind))
            continue;
        g->rigs++;
        g->ms_sum += r->ms;
        if (r->status != MF_OK) {
            g->failures++;
            continue;
        }
        g->scored++;
        g->meets += meets_target(r);
        g->swaps += is_swap(r);
        g->mean_sum += r->mean;
        if (!g->worst || r->max > g->max) {
            g->max = r->max;
            g->worst = r;
        }
        for (int p = 0; p < POINTS; p++) {
            if (isnan(r->error[p]))
                continue;
            g->point_sum[p] += r->error[p];
            g->point_max[p] = fmax(g->point_max[p], r->error[p]);
            g->point_n[p]++;
        }
        g->cues[r->cue]++;
        g->disagree += r->disagree;
        g->headless += r->headless;
    }
}

static void summarize(const bench *b, int set, int frames, int kind, group *g)
{
    memset(g, 0, sizeof *g);
    summarize_into(b, set, frames, kind, g);
}

/* "f12 rot 7", "f0 x1000", "f0" */
static void case_name(const record *r, char *out, size_t size)
{
    if (r->kind == ROTATED)
        snprintf(out, size, "f%d rot %d", r->frame, r->index);
    else if (r->kind == SCALED)
        snprintf(out, size, "f%d x%g", r->frame, scales[r->index]);
    else
        snprintf(out, size, "f%d", r->frame);
}

static void print_summary_row(const bench *b, int d, int frames, int kind)
{
    group g;
    summarize(b, d, frames, kind, &g);
    if (g.rigs == 0)
        return;
    char frames_text[24], worst[64] = "-", mean[16] = "-", max[16] = "-";
    if (frames == 0)
        snprintf(frames_text, sizeof frames_text, "0");
    else
        snprintf(frames_text, sizeof frames_text, "%d of %d", b->sets[d].rigged, b->sets[d].frames);
    if (g.scored) {
        char where[32];
        case_name(g.worst, where, sizeof where);
        snprintf(worst, sizeof worst, "%s (%s)", point_name(g.worst->worst), where);
        snprintf(mean, sizeof mean, "%.2f", g.mean_sum / g.scored);
        snprintf(max, sizeof max, "%.2f", g.max);
    }
    char orientation[24];
    if (kind == ROTATED)
        snprintf(orientation, sizeof orientation, "%d rotations", b->rotation_count);
    else
        snprintf(orientation, sizeof orientation, "%s", kind == SCALED ? "x0.001, x1000" : "upright");
    printf("| %-16s | %-8s | %-13s | %5d | %6s | %6s | %-30s | %6.1f | %5d | %5d | %8.1f |\n", b->sets[d].name,
           frames_text, orientation, g.rigs, mean, max, worst, 100.0 * g.meets / g.rigs, g.swaps, g.failures,
           g.ms_sum / g.rigs);
}

static void print_summary(const bench *b)
{
    printf("\n### Joint error against the truth (voxels of the sequence's 128^3 lattice)\n\n");
    printf("mean: over the rigs of the rig's mean over the 15 points; max: the largest point error; "
           "meets: mean <= %.1f and max <= %.0f (a failure does not); swaps: left/right exchanged fits better.\n\n",
           TARGET_MEAN, TARGET_MAX);
    printf("| %-16s | %-8s | %-13s | %5s | %6s | %6s | %-30s | %6s | %5s | %5s | %8s |\n", "data set", "frames",
           "orientation", "rigs", "mean", "max", "worst point (case)", "meets%", "swaps", "fails", "ms/rig");
    printf("|------------------|----------|---------------|------:|-------:|-------:|--------------------------------|"
           "-------:|------:|------:|---------:|\n");
    for (int d = 0; d < b->set_count; d++)
        for (int frames = 0; frames <= (b->sets[d].rigged > 1); frames++)
            for (int kind = 0; kind < VARIANT_COUNT; kind++)
                print_summary_row(b, d, frames, kind);
}

static int find_set(const bench *b, const char *name)
{
    for (int d = 0; d < b->set_count; d++)
        if (strcmp(b->sets[d].name, name) == 0)
            return d;
    return -1;
}

/* One line of the targets table: met when every rig of the group meets the
 * per-rig target (or, with mean_limit > 0, when the group's mean is within it). */
static void print_target(const char *what, const group *g, double mean_limit)
{
    double mean = g->scored ? g->mean_sum / g->scored : NAN;
    int met = mean_limit > 0 ? g->failures == 0 && mean <= mean_limit : g->meets == g->rigs;
    printf("| %-58s | %5d | %7d | %5d | %6.2f | %6.2f | %5d | %-4s |\n", what, g->rigs, g->meets, g->failures, mean,
           g->scored ? g->max : NAN, g->swaps, met ? "yes" : "NO");
}

/* The accuracy targets, each on the rigs it speaks of. */
static void print_targets(const bench *b)
{
    printf("\n### Targets (issue 15)\n\n| %-58s | %5s | %7s | %5s | %6s | %6s | %5s | %-4s |\n", "target", "rigs",
           "meeting", "fails", "mean", "max", "swaps", "met");
    printf("|------------------------------------------------------------|------:|--------:|------:|-------:|-------:|"
           "------:|------|\n");
    group g;
    char what[96];
    static const char *const motions[] = {"cesiumman", "arms", "walk", "turn", "dance"};
    for (int m = 0; m < 5; m++) {
        int d = find_set(b, motions[m]);
        if (d < 0)
            continue;
        summarize(b, d, 0, -1, &g);
        snprintf(what, sizeof what, "%s frame 0, all orientations (mean<=%.1f, max<=%.0f)", motions[m],
                 TARGET_MEAN, TARGET_MAX);
        print_target(what, &g, 0);
    }
    int d = find_set(b, "cesiumman");
    if (d >= 0 && b->sets[d].rigged > 1) {
        summarize(b, d, 1, UPRIGHT, &g);
        snprintf(what, sizeof what, "cesiumman all %d frames, upright (mean <= 2)", b->sets[d].rigged);
        print_target(what, &g, 2.0);
        summarize(b, d, 1, -1, &g);
        snprintf(what, sizeof what, "cesiumman all %d frames, all orientations (mean <= 2)", b->sets[d].rigged);
        print_target(what, &g, 2.0);
    }
    memset(&g, 0, sizeof g);
    for (int k = 0; k < b->set_count; k++)
        if (strchr(b->sets[k].name, ':'))
            summarize_into(b, k, 0, -1, &g);
    if (g.rigs)
        print_target("poses, outfits frame 0, all orientations (same limits)", &g, 0);
    if (d >= 0) {
        summarize(b, d, 1, -1, &g);
        printf("| %-58s | %5d | %7s | %5d | %6s | %6s | %5d | %-4s |\n", "cesiumman: no left/right swap", g.rigs, "-",
               g.failures, "-", "-", g.swaps, g.swaps == 0 ? "yes" : "NO");
    }
    printf("\nmeeting: rigs with mean <= %.1f and max <= %.0f voxels; mean, max: over the rigs of the line.\n",
           TARGET_MEAN, TARGET_MAX);
}

/* Mean (which 0) or max (which 1) per point over every case of each data set. */
static void print_point_table(const bench *b, int which)
{
    printf("\n### %s error per point over every case of a data set (voxels)\n\n| %-16s |", which ? "Max" : "Mean",
           "data set");
    for (int p = 0; p < POINTS; p++)
        printf(" %5s |", short_names[p]);
    printf("\n|------------------|");
    for (int p = 0; p < POINTS; p++)
        printf("------:|");
    printf("\n");
    for (int d = 0; d < b->set_count; d++) {
        group g;
        summarize(b, d, 1, -1, &g);
        printf("| %-16s |", b->sets[d].name);
        for (int p = 0; p < POINTS; p++) {
            if (g.point_n[p] == 0)
                printf(" %5s |", "-");
            else
                printf(" %5.2f |", which ? g.point_max[p] : g.point_sum[p] / g.point_n[p]);
        }
        printf("\n");
    }
}

static void print_points(const bench *b)
{
    print_point_table(b, 0);
    print_point_table(b, 1);
    printf("\n");
    for (int p = 0; p < POINTS; p++)
        printf("%s%s = %s", p ? ", " : "Columns: ", short_names[p], point_name(p));
    printf(".\n");
}

static void print_cues(const bench *b)
{
    printf("\n### Facing cue chosen (rigs found)\n\n| %-16s | %5s |", "data set", "rigs");
    for (int c = 0; c <= MF_FACING_CUE_FACE; c++)
        printf(" %6s |", mf_facing_cue_name((mf_facing_cue)c));
    printf(" %8s | %8s |\n|------------------|------:|", "disagree", "headless");
    for (int c = 0; c <= MF_FACING_CUE_FACE; c++)
        printf("-------:|");
    printf("---------:|---------:|\n");
    for (int d = 0; d < b->set_count; d++) {
        group g;
        summarize(b, d, 1, -1, &g);
        printf("| %-16s | %5d |", b->sets[d].name, g.scored);
        for (int c = 0; c <= MF_FACING_CUE_FACE; c++)
            printf(" %6d |", g.cues[c]);
        printf(" %8d | %8d |\n", g.disagree, g.headless);
    }
}

/* The distinct failure messages of each data set, with their counts and first case. */
static void print_failures(const bench *b)
{
    int any = 0;
    for (size_t i = 0; i < b->count; i++) {
        const record *r = &b->records[i], *earlier = NULL;
        if (r->status == MF_OK)
            continue;
        for (size_t k = 0; k < i && !earlier; k++)
            if (b->records[k].status != MF_OK && b->records[k].dataset == r->dataset &&
                strcmp(b->records[k].message, r->message) == 0)
                earlier = &b->records[k];
        if (earlier)
            continue;
        int count = 0;
        for (size_t k = i; k < b->count; k++)
            count += b->records[k].status != MF_OK && b->records[k].dataset == r->dataset &&
                     strcmp(b->records[k].message, r->message) == 0;
        char where[32];
        case_name(r, where, sizeof where);
        printf("%s- %s, %d rig%s (first %s): %s\n", any ? "" : "\n### Failures\n\n", b->sets[r->dataset].name, count,
               count == 1 ? "" : "s", where, r->message);
        any = 1;
    }
}

static void write_csv(const bench *b, const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f)
        die(path, NULL);
    fprintf(f, "dataset,frame,orientation,index,point,error_voxels,swapped_mean_voxels,status,cue,ms\n");
    for (size_t i = 0; i < b->count; i++) {
        const record *r = &b->records[i];
        for (int p = 0; p < POINTS; p++)
            fprintf(f, "%s,%d,%s,%d,%s,%.6g,%.6g,%s,%s,%.3f\n", b->sets[r->dataset].name, r->frame, variant_names[r->kind],
                    r->index, point_name(p), r->error[p], r->swapped_mean, r->status == MF_OK ? "ok" : "failed",
                    r->status == MF_OK ? mf_facing_cue_name(r->cue) : "-", r->ms);
    }
    if (fclose(f) != 0)
        die(path, NULL);
    printf("\n(per-point errors of every rig written to %s)\n", path);
}

/* ---- Speed on the real captures ------------------------------------------------------------- */

static void speed_one(const bench *b, const char *set)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/%s/frames/frame_000.ply", b->data, set);
    struct stat info;
    if (stat(path, &info) != 0) {
        printf("| %-14s | skipped: %s not found |\n", set, path);
        return;
    }
    mf_mesh *mesh = NULL;
    mf_error err;
    if (mf_mesh_read(path, &mesh, NULL, &err) != MF_OK)
        die(set, &err);
    int repeats = b->quick ? 1 : 3;
    double best = HUGE_VAL;
    mf_autorig_result result;
    mf_status status = MF_OK;
    for (int k = 0; k < repeats; k++) {
        double start = now_ms();
        status = mf_autorig(mesh, NULL, &result, &err);
        best = fmin(best, now_ms() - start);
    }
    if (status != MF_OK)
        printf("| %-14s | %9u | %8.1f | failed: %s |\n", set, mesh->triangle_count, best, err.message);
    else
        printf("| %-14s | %9u | %8.1f | ok | %6.3f %6.3f %6.3f | %-6s | %8.4g | %8d | %11d |\n", set,
               mesh->triangle_count, best, result.up[0], result.up[1], result.up[2],
               mf_facing_cue_name(result.facing_cue), result.height, result.headless, result.extremity_count);
    mf_mesh_free(mesh);
}

static void bench_speed(const bench *b)
{
    printf("\n### Speed on real captures (frame 0, one thread, best of %d; target <= 1000 ms a rig at 40k "
           "triangles)\n\n", b->quick ? 1 : 3);
    printf("| %-14s | %9s | %8s | status | %-20s | %-6s | %8s | %8s | %11s |\n", "data set", "triangles", "ms/rig",
           "up found", "cue", "height", "headless", "extremities");
    printf("|----------------|----------:|---------:|--------|----------------------|--------|---------:|---------:|"
           "------------:|\n");
    static const char *const sets[2] = {"pjump-72", "basketball-10"};
    for (int i = 0; i < 2; i++)
        if (selected(b, "speed", sets[i]))
            speed_one(b, sets[i]);
}

/* ---- The modes for rig_e2e.sh --------------------------------------------------------------- */

/* The preview of a rig (also of a failed search), when preview_path is set. */
static int write_preview(const char *preview_path, const char *mesh_path, const mf_mesh *mesh,
                         const mf_autorig_result *result, int failed)
{
    if (!preview_path)
        return 0;
    mf_rig_preview preview = {.mesh = mesh, .result = result, .failed = failed, .caption = mesh_path};
    mf_error err;
    if (mf_render_write_rig_preview(preview_path, &preview, &err) != MF_OK) {
        fprintf(stderr, "bench_rig: %s\n", err.message);
        return 3;
    }
    return 0;
}

static int write_rig(const char *mesh_path, const char *out_path, const char *preview_path)
{
    mf_mesh *mesh = NULL;
    mf_autorig_result result;
    mf_error err;
    if (mf_mesh_read(mesh_path, &mesh, NULL, &err) != MF_OK) {
        fprintf(stderr, "bench_rig: %s\n", err.message);
        return 2;
    }
    memset(&result, 0, sizeof result);
    double start = now_ms();
    mf_status status = mf_autorig(mesh, NULL, &result, &err);
    double ms = now_ms() - start;
    int rc = write_preview(preview_path, mesh_path, mesh, &result, status != MF_OK);
    mf_mesh_free(mesh);
    if (status != MF_OK) {
        fprintf(stderr, "bench_rig: %s: %s\n", mesh_path, err.message);
        return 2;
    }
    if (mf_rig_write(out_path, &result.rig, &err) != MF_OK) {
        fprintf(stderr, "bench_rig: %s\n", err.message);
        return 3;
    }
    fprintf(stderr, "bench_rig: %s: rig of height %.4g, up (%.3f, %.3f, %.3f), facing cue %s%s%s, %.0f ms -> %s\n",
            mesh_path, result.height, result.up[0], result.up[1], result.up[2],
            mf_facing_cue_name(result.facing_cue), result.cues_disagree ? " (cues disagree)" : "",
            result.headless ? ", headless" : "", ms, out_path);
    return rc;
}

static int is_ply(const struct dirent *entry)
{
    size_t n = strlen(entry->d_name);
    return n > 4 && entry->d_name[0] != '.' && strcmp(entry->d_name + n - 4, ".ply") == 0;
}

static int rotate_sequence(const char *in_dir, const char *out_dir, const char *rotation)
{
    transform x;
    transform_identity(&x, 1);
    if (strcmp(rotation, "z-up") == 0) {
        double m[9] = {1, 0, 0, 0, 0, -1, 0, 1, 0}; /* +90 degrees about x: y -> z */
        memcpy(x.m, m, sizeof m);
    } else if (strcmp(rotation, "oblique") == 0) {
        transform all[ROTATIONS];
        make_rotations(all);
        memcpy(x.m, all[0].m, sizeof x.m);
    } else {
        fprintf(stderr, "bench_rig: --rotation must be z-up or oblique (got %s)\n", rotation);
        return 1;
    }
    mf_v3_set(x.t, 0.5, -1.0, 2.0);
    struct dirent **entries = NULL;
    int n = scandir(in_dir, &entries, is_ply, alphasort);
    if (n <= 0 || (mkdir(out_dir, 0755) != 0 && errno != EEXIST)) {
        fprintf(stderr, "bench_rig: %s: %s\n", n <= 0 ? in_dir : out_dir, n == 0 ? "no .ply files" : strerror(errno));
        return 2;
    }
    int rc = 0;
    for (int i = 0; i < n; i++) {
        char in[4200], out[4200];
        snprintf(in, sizeof in, "%s/%s", in_dir, entries[i]->d_name);
        snprintf(out, sizeof out, "%s/%s", out_dir, entries[i]->d_name);
        mf_mesh *mesh = NULL, *moved = NULL;
        mf_error err;
        if (rc == 0 && (mf_mesh_read(in, &mesh, NULL, &err) != MF_OK || transform_mesh(mesh, &x, &moved, &err) != MF_OK ||
                        mf_mesh_write(out, moved, NULL, &err) != MF_OK)) {
            fprintf(stderr, "bench_rig: %s\n", err.message);
            rc = 2;
        }
        mf_mesh_free(mesh);
        mf_mesh_free(moved);
        free(entries[i]);
    }
    free(entries);
    return rc;
}

/* ---- Main ----------------------------------------------------------------------------------- */

static void usage(void)
{
    fprintf(stderr, "usage: bench_rig [--quick] [--data DIR] [--case NAME] [--rotations N] [--jobs N] [--csv FILE]\n"
                    "       bench_rig --write-rig MESH OUT.json [--preview PNG]\n"
                    "       bench_rig --rotate-seq IN_DIR OUT_DIR [--rotation z-up|oblique]\n");
    exit(1);
}

/* Whether --case names a data set or a group (missing data is skipped, not refused). */
static int known_case(const char *name)
{
    static const char *const fixed[] = {"cesiumman", "poses", "outfits", "synth", "speed", "pjump-72", "basketball-10"};
    for (size_t i = 0; i < sizeof fixed / sizeof fixed[0]; i++)
        if (strcmp(name, fixed[i]) == 0)
            return 1;
    if (mf_synth_motion_from_name(name) >= 0)
        return 1;
    const char *pose = strncmp(name, "pose:", 5) == 0 ? name + 5 : name;
    const char *outfit = strncmp(name, "outfit:", 7) == 0 ? name + 7 : name;
    return mf_synth_start_pose_from_name(pose) >= 0 || mf_synth_outfit_from_name(outfit) > MF_SYNTH_OUTFIT_NONE;
}

static void print_results(const bench *b, const char *csv)
{
    print_targets(b);
    print_summary(b);
    print_points(b);
    print_cues(b);
    print_failures(b);
    if (csv)
        write_csv(b, csv);
}

int main(int argc, char **argv)
{
    bench b = {.data = bench_default_data_dir(), .rotation_count = -1, .jobs = 1};
    const char *csv = NULL, *rotation = "z-up";
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--write-rig") == 0 && i + 2 < argc)
            return write_rig(argv[i + 1], argv[i + 2],
                             i + 4 < argc && strcmp(argv[i + 3], "--preview") == 0 ? argv[i + 4] : NULL);
        if (strcmp(argv[i], "--rotate-seq") == 0 && i + 2 < argc) {
            if (i + 4 < argc && strcmp(argv[i + 3], "--rotation") == 0)
                rotation = argv[i + 4];
            return rotate_sequence(argv[i + 1], argv[i + 2], rotation);
        }
        if (strcmp(argv[i], "--quick") == 0)
            b.quick = 1;
        else if (strcmp(argv[i], "--data") == 0 && i + 1 < argc)
            b.data = argv[++i];
        else if (strcmp(argv[i], "--case") == 0 && i + 1 < argc)
            b.only = argv[++i];
        else if (strcmp(argv[i], "--csv") == 0 && i + 1 < argc)
            csv = argv[++i];
        else if (strcmp(argv[i], "--rotations") == 0 && i + 1 < argc)
            b.rotation_count = atoi(argv[++i]);
        else if (strcmp(argv[i], "--jobs") == 0 && i + 1 < argc)
            b.jobs = atoi(argv[++i]);
        else
            usage();
    }
    if (b.rotation_count < 0)
        b.rotation_count = b.quick ? QUICK_ROTATIONS : ROTATIONS;
    if (b.rotation_count > ROTATIONS || b.jobs < 1 || b.jobs > 64)
        usage();
    if (b.only && !known_case(b.only)) {
        fprintf(stderr, "bench_rig: no data set %s (cesiumman, arms, walk, turn, dance, pose:NAME, outfit:NAME, "
                        "poses, outfits, synth, speed, pjump-72, basketball-10)\n", b.only);
        return 1;
    }
    check_scoring();
    omp_set_num_threads(1);
    make_rotations(b.rotations);
    double start = now_ms();
    printf("## bench_rig: the automatic rig against the truth (%s, %d rotations, one thread a rig, %d at a time, "
           "data %s)\n\n", b.quick ? "quick" : "full", b.rotation_count, b.jobs, b.data);
    if (selected(&b, "cesiumman", "cesiumman"))
        bench_cesiumman(&b);
    bench_synth(&b);
    int speed = selected(&b, "speed", "pjump-72") || selected(&b, "speed", "basketball-10");
    if (b.count)
        print_results(&b, csv);
    if (speed)
        bench_speed(&b);
    printf("\n%zu rigs in %.1f s\n", b.count, (now_ms() - start) / 1e3);
    for (size_t i = 0; i < b.count; i++)
        free(b.records[i].message);
    free(b.records);
    return 0;
}
