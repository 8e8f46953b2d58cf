/* Motion estimation of the 10-segment model, frame after frame (Xu,
 * Yamasaki and Aizawa, section 3): each frame starts from the previous
 * frame's pose, the torso is searched first (translation and rotation
 * alternately), then every segment parent before child, so only the
 * current segment's motion is unknown when its cost is evaluated.
 *
 * Searches (the paper's and its baseline):
 *  - gradient: full search of a 5x5x5 window of Euler-angle steps around a
 *    centre; the centre moves to the window's minimum until it is the
 *    minimum itself. The torso alternates that with a 5x5x5 window of
 *    one-voxel translations until neither moves.
 *  - full: every Euler-angle offset within +-range at the same step.
 * Candidate rotations are R_delta * R_current with R_delta =
 * mf_quat_from_euler_xyz(offset * step) about the segment's current joint
 * in world axes; poses are stored as quaternions. A segment's correction
 * carries its descendants along rigidly (the paper's relative rotations),
 * so a child's search starts where its parent put it.
 *
 * Extensions of the paper, each measured in bench/bench_track.c:
 *  - the two-sided cost (track_cost.c); the frame's surface voxels are
 *    given to segments by their nearest moved reference voxel before each
 *    level of the tree (torso; head, upper limbs; lower limbs);
 *  - passes: the whole sweep runs again from the pose found, with the
 *    surface voxels re-assigned (with large motions the first sweep places
 *    the torso while the limbs still sit where they were);
 *  - the descent's rotations stay within the full search's +-range box;
 *  - by default only frame 0's surface voxels pay the one-sided term
 *    (interior ones pay only once a segment has moved by their depth):
 *    as accurate, and a third of the work.
 * Bounded evaluations (track_cost.c) give up on a candidate as soon as it
 * costs more than the window's centre, which changes no result.
 *
 * The reference voxels are never moved in place: each frame applies the
 * current pose to the rest (frame-0) positions, which is the paper's
 * propagated reference without ever rounding it to the grid.
 *
 * Candidates are independent, so they are evaluated in parallel; the
 * minimum is chosen serially with a fixed tie-break, and every cost is
 * summed in one fixed order, so results never depend on the thread count. */
#include <assert.h>
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "base/internal.h"
#include "base/mathx.h"
#include "base/point_grid.h"
#include "track/track_internal.h"

#define DEFAULT_STEP_DEGREES 2.0
#define DEFAULT_RANGE_DEGREES 30.0
#define DEFAULT_REVERSE_WEIGHT 2.0
#define DEFAULT_CAP 8.0
#define DEFAULT_MAX_ITERATIONS 50
#define DEFAULT_PASSES 3
#define DEFAULT_RECOVER_THRESHOLD 2.0
#define DEFAULT_RECOVER_RANGE_DEGREES 90.0
#define DEFAULT_RECOVER_STEP_DEGREES 16.0
#define WINDOW_RADIUS 2 /* the paper's 5x5x5 window */
#define WINDOW_SIZE ((2 * WINDOW_RADIUS + 1) * (2 * WINDOW_RADIUS + 1) * (2 * WINDOW_RADIUS + 1))
#define ASSIGNMENT_CELL 2.0 /* voxels per bucket cell of the surface assignment */

/* Levels of the tree: the torso, the segments hanging from it, their children. */
static const int segment_level[MF_SEGMENT_COUNT] = {0, 1, 1, 2, 1, 2, 1, 2, 1, 2};
#define LEVEL_COUNT 3

/* A candidate motion: Euler-angle offsets (in steps) and a translation (in
 * voxels), both relative to the segment's pose at the start of its search. */
typedef struct candidate {
    int16_t k[6];
} candidate;

typedef struct memo_entry {
    candidate key;
    uint8_t used;
    double cost;
} memo_entry;

/* Costs already evaluated in this segment search: overlapping windows never
 * pay twice for the same candidate. */
typedef struct memo {
    memo_entry *slots;
    size_t capacity; /* a power of two */
    size_t size;
} memo;

typedef struct search {
    const mf__segment_problem *problem;
    double step_radians;
    int threads;
    memo memo;
    uint64_t evaluations;
    candidate *pending;
    double *pending_cost;
    size_t pending_capacity;
} search;

struct mf_tracker {
    const mf_reference_body *body; /* the caller's, or (re-anchoring) own_body */
    mf_reference_body *own_body;   /* the latest frame's voxels as the reference, or NULL */
    size_t point_capacity;         /* reference voxels the per-voxel arrays below can hold */
    mf_track_options options; /* defaults resolved */
    mf_rig rest;              /* the rest rig in voxel coordinates */
    mf_pose pose;             /* current estimate; translation in voxels */
    mf_pose previous;         /* the frame before, for --predict */
    size_t frames_done;
    uint32_t recovered;       /* bit s: segment s moved by the wide search, this frame */
    double *moved;            /* 3 * point_count: reference voxels under the current pose */
    double *relative;         /* 3 * point_count: moved voxel - joint of the segment searched */
    /* The frame's surface voxels grouped by the segment of their nearest moved voxel. */
    size_t surface_capacity;
    uint32_t *surface_order;
    uint8_t *surface_label;
    float *surface_gap2_found; /* per surface voxel as listed: squared distance to the nearest moved voxel */
    float *surface_gap2;       /* the same, grouped like surface_order */
    double *relative_surface;
    size_t surface_start[MF_SEGMENT_COUNT + 1];
    mf__segment_box box;
    mf__point_grid buckets; /* the moved reference voxels, for the assignment */
    uint16_t *segment_mask; /* one bit per segment per voxel, for the inside share */
    uint8_t *rest_labels;   /* per voxel: the segment of frame 0's voxel there, 255 outside the body */
    uint32_t *point_order;  /* reference voxels by segment, frame-0 surface first, then far from the joint first */
    size_t surface_points[MF_SEGMENT_COUNT]; /* how many of each segment's voxels are on frame 0's surface */
    search search;
};

/* ---------------------------------------------------------------------
 * Candidate memo.
 * ------------------------------------------------------------------- */

static uint64_t candidate_hash(const candidate *c)
{
    uint64_t h = 1469598103934665603ull;
    for (int i = 0; i < 6; i++) {
        h ^= (uint16_t)c->k[i];
        h *= 1099511628211ull;
    }
    return h ^ (h >> 29);
}

static int candidate_equal(const candidate *a, const candidate *b)
{
    return memcmp(a->k, b->k, sizeof a->k) == 0;
}

static memo_entry *memo_slot(const memo *m, const candidate *c)
{
    size_t mask = m->capacity - 1;
    for (size_t i = candidate_hash(c) & mask;; i = (i + 1) & mask) {
        memo_entry *e = &m->slots[i];
        if (!e->used || candidate_equal(&e->key, c))
            return e;
    }
}

static mf_status memo_reserve(memo *m, size_t extra, mf_error *err)
{
    size_t need = m->size + extra;
    if (m->capacity && need * 2 <= m->capacity)
        return MF_OK;
    size_t capacity = m->capacity ? m->capacity : 1024;
    while (need * 2 > capacity)
        capacity *= 2;
    memo grown = {calloc(capacity, sizeof *grown.slots), capacity, 0};
    if (!grown.slots)
        return mf__error_set(err, MF_ERROR_NOMEM, "tracking: out of memory for %zu candidates", capacity);
    for (size_t i = 0; i < m->capacity; i++) {
        if (m->slots[i].used) {
            *memo_slot(&grown, &m->slots[i].key) = m->slots[i];
            grown.size++;
        }
    }
    free(m->slots);
    *m = grown;
    return MF_OK;
}

static void memo_clear(memo *m)
{
    if (m->slots)
        memset(m->slots, 0, m->capacity * sizeof *m->slots);
    m->size = 0;
}

/* ---------------------------------------------------------------------
 * Candidate evaluation.
 * ------------------------------------------------------------------- */

static void candidate_rotation(double step_radians, const candidate *c, double out_q[4])
{
    mf_quat_from_euler_xyz(out_q, c->k[0] * step_radians, c->k[1] * step_radians, c->k[2] * step_radians);
}

static double evaluate_candidate(const search *s, const candidate *c, double bound)
{
    double q[4], r[9];
    candidate_rotation(s->step_radians, c, q);
    mf_quat_to_matrix(q, r);
    const double t[3] = {c->k[3], c->k[4], c->k[5]};
    return mf__segment_cost(s->problem, r, t, bound);
}

/* Fills costs[i] for every listed candidate, evaluating (in parallel) only
 * those not in the memo. A candidate found to cost more than bound records
 * INFINITY: bound is always the cost of a candidate already in hand, and the
 * costs of the candidates kept in hand only decrease during a search, so
 * such a candidate can never be chosen later either. */
static mf_status evaluate_list(search *s, const candidate *list, size_t count, double bound, double *costs,
                               mf_error *err)
{
    mf_status status = memo_reserve(&s->memo, count, err);
    if (status != MF_OK)
        return status;
    if (count > s->pending_capacity) {
        free(s->pending);
        free(s->pending_cost);
        s->pending = malloc(count * sizeof *s->pending);
        s->pending_cost = malloc(count * sizeof *s->pending_cost);
        s->pending_capacity = count;
        if (!s->pending || !s->pending_cost) {
            s->pending_capacity = 0;
            return mf__error_set(err, MF_ERROR_NOMEM, "tracking: out of memory for %zu candidates", count);
        }
    }
    size_t pending = 0;
    for (size_t i = 0; i < count; i++) {
        memo_entry *e = memo_slot(&s->memo, &list[i]);
        if (e->used)
            continue;
        /* Reserve the slot now so a candidate listed twice is evaluated once. */
        e->used = 1;
        e->key = list[i];
        e->cost = NAN;
        s->memo.size++;
        s->pending[pending++] = list[i];
    }
    ptrdiff_t n = (ptrdiff_t)pending;
    const search *shared = s;
#pragma omp parallel for num_threads(s->threads) schedule(dynamic, 1) if (n > 1)
    for (ptrdiff_t i = 0; i < n; i++)
        shared->pending_cost[i] = evaluate_candidate(shared, &shared->pending[i], bound);
    for (size_t i = 0; i < pending; i++)
        memo_slot(&s->memo, &s->pending[i])->cost = s->pending_cost[i];
    s->evaluations += pending;
    for (size_t i = 0; i < count; i++)
        costs[i] = memo_slot(&s->memo, &list[i])->cost;
    return MF_OK;
}

static int offset_norm(const candidate *a, const candidate *centre)
{
    int n = 0;
    for (int i = 0; i < 6; i++)
        n += abs(a->k[i] - centre->k[i]);
    return n;
}

/* Index of the best candidate: lowest cost, then closest to the centre
 * (which therefore wins every tie it is part of), then first listed. */
static size_t best_candidate(const candidate *list, const double *costs, size_t count, const candidate *centre)
{
    size_t best = 0;
    int best_norm = offset_norm(&list[0], centre);
    for (size_t i = 1; i < count; i++) {
        int norm = offset_norm(&list[i], centre);
        if (costs[i] < costs[best] || (costs[i] == costs[best] && norm < best_norm)) {
            best = i;
            best_norm = norm;
        }
    }
    return best;
}

/* The paper's descent: search the 5x5x5 window of the three coordinates
 * starting at `first` (0: rotation, 3: translation) around the centre, move
 * to its minimum, repeat until the centre is the minimum. limit > 0 keeps
 * every coordinate within +-limit steps of the start (the rotations stay in
 * the full search's box, so a limb that has lost its frame voxels cannot
 * swing round into its neighbour within one frame). */
static mf_status descend(search *s, int first, int max_iterations, int limit, candidate *centre, int *out_moved,
                         mf_error *err)
{
    candidate window[WINDOW_SIZE];
    double costs[WINDOW_SIZE];
    *out_moved = 0;
    for (int iteration = 0; iteration < max_iterations; iteration++) {
        size_t n = 0;
        for (int dz = -WINDOW_RADIUS; dz <= WINDOW_RADIUS; dz++) {
            for (int dy = -WINDOW_RADIUS; dy <= WINDOW_RADIUS; dy++) {
                for (int dx = -WINDOW_RADIUS; dx <= WINDOW_RADIUS; dx++) {
                    candidate c = *centre;
                    c.k[first] = (int16_t)(c.k[first] + dx);
                    c.k[first + 1] = (int16_t)(c.k[first + 1] + dy);
                    c.k[first + 2] = (int16_t)(c.k[first + 2] + dz);
                    if (limit > 0 && (abs(c.k[first]) > limit || abs(c.k[first + 1]) > limit ||
                                      abs(c.k[first + 2]) > limit))
                        continue;
                    window[n++] = c;
                }
            }
        }
        double centre_cost;
        mf_status status = evaluate_list(s, centre, 1, INFINITY, &centre_cost, err);
        if (status == MF_OK)
            status = evaluate_list(s, window, n, centre_cost, costs, err);
        if (status != MF_OK)
            return status;
        size_t best = best_candidate(window, costs, n, centre);
        if (candidate_equal(&window[best], centre))
            break;
        *centre = window[best];
        *out_moved = 1;
        for (int i = 0; i < 6; i++) {
            if (abs(centre->k[i]) > INT16_MAX - 2 * WINDOW_RADIUS)
                return mf__error_set(err, MF_ERROR_INTERNAL, "tracking: search left its range");
        }
    }
    return MF_OK;
}

/* Exhaustive rotation search: every offset within +-range_steps around the
 * segment's start rotation that is a multiple of stride steps, at the
 * centre's translation. */
static mf_status search_full(search *s, int range_steps, int stride, candidate *centre, int *out_moved,
                             mf_error *err)
{
    int reach = range_steps / stride;
    size_t side = (size_t)(2 * reach + 1), count = side * side * side;
    candidate *list = malloc(count * sizeof *list);
    double *costs = malloc(count * sizeof *costs);
    mf_status status = MF_OK;
    if (!list || !costs) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "tracking: out of memory for %zu candidates", count);
        goto cleanup;
    }
    size_t n = 0;
    for (int z = -reach; z <= reach; z++) {
        for (int y = -reach; y <= reach; y++) {
            for (int x = -reach; x <= reach; x++) {
                candidate c = *centre;
                c.k[0] = (int16_t)(x * stride);
                c.k[1] = (int16_t)(y * stride);
                c.k[2] = (int16_t)(z * stride);
                list[n++] = c;
            }
        }
    }
    double centre_cost;
    status = evaluate_list(s, centre, 1, INFINITY, &centre_cost, err);
    if (status == MF_OK)
        status = evaluate_list(s, list, n, centre_cost, costs, err);
    if (status != MF_OK)
        goto cleanup;
    size_t best = best_candidate(list, costs, n, centre);
    *out_moved = !candidate_equal(&list[best], centre);
    *centre = list[best];
cleanup:
    free(list);
    free(costs);
    return status;
}

/* Searches one segment around its current pose (candidates relative to it,
 * one cost function throughout, so the descent always ends): the torso
 * alternates its translation and rotation windows until neither moves; the
 * other segments search their rotation once. */
static mf_status search_segment(mf_tracker *t, int segment, candidate *out_best, double *out_cost, mf_error *err)
{
    search *s = &t->search;
    const mf_track_options *o = &t->options;
    candidate centre;
    memset(&centre, 0, sizeof centre);
    mf_status status = MF_OK;
    int range_steps = (int)floor(o->range_degrees / o->step_degrees + 1e-9);
    int rounds = segment == MF_SEGMENT_TORSO ? o->max_iterations : 1;
    for (int round = 0; round < rounds && status == MF_OK; round++) {
        int moved_translation = 0, moved_rotation = 0;
        if (segment == MF_SEGMENT_TORSO)
            status = descend(s, 3, o->max_iterations, 0, &centre, &moved_translation, err);
        /* A full search re-run at the same translation would find the same rotation. */
        if (status != MF_OK || (o->search == MF_TRACK_SEARCH_FULL && round > 0 && !moved_translation))
            break;
        if (o->search == MF_TRACK_SEARCH_FULL)
            status = search_full(s, range_steps, 1, &centre, &moved_rotation, err);
        else
            status = descend(s, 0, o->max_iterations, range_steps, &centre, &moved_rotation, err);
        if (!moved_translation && !moved_rotation)
            break;
    }
    if (status != MF_OK)
        return status;
    *out_best = centre;
    return evaluate_list(s, &centre, 1, INFINITY, out_cost, err);
}

/* ---------------------------------------------------------------------
 * The tracker.
 * ------------------------------------------------------------------- */

static double elapsed_ms(const struct timespec *since)
{
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return 1e3 * (double)(now.tv_sec - since->tv_sec) + 1e-6 * (double)(now.tv_nsec - since->tv_nsec);
}

static void resolve_options(const mf_track_options *in, mf_track_options *out)
{
    mf_track_options o;
    memset(&o, 0, sizeof o);
    if (in)
        o = *in;
    if (!(o.step_degrees > 0))
        o.step_degrees = DEFAULT_STEP_DEGREES;
    if (!(o.range_degrees > 0))
        o.range_degrees = DEFAULT_RANGE_DEGREES;
    if (!(o.reverse_weight > 0))
        o.reverse_weight = DEFAULT_REVERSE_WEIGHT;
    if (!(o.cap > 0))
        o.cap = DEFAULT_CAP;
    if (o.passes <= 0)
        o.passes = DEFAULT_PASSES;
    if (o.max_iterations <= 0)
        o.max_iterations = DEFAULT_MAX_ITERATIONS;
    if (o.recover_threshold == 0 || isnan(o.recover_threshold))
        o.recover_threshold = DEFAULT_RECOVER_THRESHOLD;
    if (!(o.recover_range_degrees > 0))
        o.recover_range_degrees = DEFAULT_RECOVER_RANGE_DEGREES;
    if (!(o.recover_step_degrees > 0))
        o.recover_step_degrees = DEFAULT_RECOVER_STEP_DEGREES;
    if (o.threads <= 0)
        o.threads = omp_get_max_threads();
    *out = o;
}

void mf_tracker_free(mf_tracker *tracker)
{
    if (!tracker)
        return;
    free(tracker->moved);
    free(tracker->relative);
    free(tracker->surface_order);
    free(tracker->surface_label);
    free(tracker->surface_gap2_found);
    free(tracker->surface_gap2);
    free(tracker->relative_surface);
    free(tracker->segment_mask);
    free(tracker->rest_labels);
    free(tracker->point_order);
    mf_reference_free(tracker->own_body);
    mf__segment_box_free(&tracker->box);
    mf__point_grid_free(&tracker->buckets);
    free(tracker->search.memo.slots);
    free(tracker->search.pending);
    free(tracker->search.pending_cost);
    free(tracker);
}

typedef struct point_key {
    uint32_t index;
    uint32_t interior;  /* 0 on frame 0's surface */
    double distance2;   /* from the segment's joint */
} point_key;

static int compare_point_keys(const void *a, const void *b)
{
    const point_key *x = a, *y = b;
    if (x->interior != y->interior)
        return x->interior < y->interior ? -1 : 1;
    if (x->distance2 != y->distance2)
        return x->distance2 > y->distance2 ? -1 : 1;
    return x->index < y->index ? -1 : (x->index > y->index);
}

/* The rest voxel nearest to p, or -1 outside the grid. */
static int64_t rest_voxel_of(const mf_grid *grid, const float p[3], int32_t out[3])
{
    for (int a = 0; a < 3; a++) {
        float c = p[a] + 0.5f;
        if (!(c >= 0 && c < (float)grid->dims[a]))
            return -1;
        out[a] = (int32_t)c;
    }
    return (int64_t)out[0] + (int64_t)grid->dims[0] * ((int64_t)out[1] + (int64_t)grid->dims[1] * out[2]);
}

/* Paints the reference voxels into rest_labels, each at its nearest voxel
 * (a voxel reached by several keeps the last). */
static void paint_rest_labels(mf_tracker *t)
{
    const mf_reference_body *b = t->body;
    memset(t->rest_labels, 0xff, mf_grid_voxel_count(&b->grid));
    for (size_t i = 0; i < b->point_count; i++) {
        int32_t c[3];
        int64_t v = rest_voxel_of(&b->grid, b->points + 3 * i, c);
        if (v >= 0)
            t->rest_labels[v] = b->labels[i];
    }
}

static int rest_voxel_on_surface(const mf_tracker *t, const float p[3])
{
    const int32_t *d = t->body->grid.dims;
    int32_t c[3];
    if (rest_voxel_of(&t->body->grid, p, c) < 0)
        return 1;
    int32_t x = c[0], y = c[1], z = c[2];
    if (x == 0 || y == 0 || z == 0 || x + 1 == d[0] || y + 1 == d[1] || z + 1 == d[2])
        return 1;
    size_t v = (size_t)x + (size_t)d[0] * ((size_t)y + (size_t)d[1] * (size_t)z);
    size_t sy = (size_t)d[0], sz = sy * (size_t)d[1];
    return t->rest_labels[v - 1] == 0xff || t->rest_labels[v + 1] == 0xff || t->rest_labels[v - sy] == 0xff ||
           t->rest_labels[v + sy] == 0xff || t->rest_labels[v - sz] == 0xff || t->rest_labels[v + sz] == 0xff;
}

/* Orders each segment's voxels so that a candidate's cost grows fastest:
 * the surface (where the cost is paid) first, far from the joint (where a
 * turn moves voxels most) first. The order is fixed, so sums stay
 * deterministic; a bounded evaluation then gives up early. */
static mf_status order_points(mf_tracker *t)
{
    const mf_reference_body *b = t->body;
    point_key *keys = malloc((b->point_count + 1) * sizeof *keys);
    if (!keys)
        return MF_ERROR_NOMEM;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        size_t lo = b->segment_start[s], hi = b->segment_start[s + 1];
        t->surface_points[s] = 0;
        for (size_t i = lo; i < hi; i++) {
            const float *p = b->points + 3 * i;
            const double q[3] = {p[0], p[1], p[2]};
            double d[3];
            mf_v3_sub(d, q, t->rest.joints[s]);
            keys[i].index = (uint32_t)i;
            keys[i].interior = !rest_voxel_on_surface(t, p);
            keys[i].distance2 = mf_v3_dot(d, d);
            t->surface_points[s] += !keys[i].interior;
        }
        qsort(keys + lo, hi - lo, sizeof *keys, compare_point_keys);
    }
    for (size_t i = 0; i < b->point_count; i++)
        t->point_order[i] = keys[i].index;
    free(keys);
    return MF_OK;
}

mf_status mf_tracker_create(const mf_reference_body *body, const mf_track_options *options,
                            mf_tracker **out_tracker, mf_error *err)
{
    assert(body && out_tracker);
    *out_tracker = NULL;
    mf_tracker *t = calloc(1, sizeof *t);
    if (!t)
        return mf__error_set(err, MF_ERROR_NOMEM, "tracking: out of memory");
    t->body = body;
    resolve_options(options, &t->options);
    if (t->options.range_degrees / t->options.step_degrees > 1000 ||
        t->options.step_degrees * (2 * WINDOW_RADIUS) >= 180) {
        mf_status status = mf__error_set(err, MF_ERROR_INVALID, "tracking: step %g and range %g degrees are unusable",
                                         t->options.step_degrees, t->options.range_degrees);
        mf_tracker_free(t);
        return status;
    }
    double stride = t->options.recover_step_degrees / t->options.step_degrees;
    double recover_side = 2 * floor(t->options.recover_range_degrees / t->options.recover_step_degrees) + 1;
    if (t->options.recover_threshold >= 0 &&
        (fabs(stride - round(stride)) > 1e-6 * stride || stride < 1 || recover_side > 101 ||
         t->options.recover_range_degrees / t->options.step_degrees > 1000)) {
        mf_status status = mf__error_set(err, MF_ERROR_INVALID,
                                         "tracking: recovery step %g degrees is not a multiple of step %g, "
                                         "or range %g degrees needs over 101 steps",
                                         t->options.recover_step_degrees, t->options.step_degrees,
                                         t->options.recover_range_degrees);
        mf_tracker_free(t);
        return status;
    }
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        mf_grid_world_to_voxel(&body->grid, body->rest.joints[j], t->rest.joints[j]);
    for (int e = 0; e < MF_END_COUNT; e++) {
        t->rest.has_end[e] = body->rest.has_end[e];
        mf_grid_world_to_voxel(&body->grid, body->rest.ends[e], t->rest.ends[e]);
    }
    mf_pose_set_identity(&t->pose);
    t->previous = t->pose;
    t->moved = malloc((body->point_count + 1) * 3 * sizeof *t->moved);
    t->relative = malloc((body->point_count + 1) * 3 * sizeof *t->relative); /* a segment with its children */
    size_t voxels = mf_grid_voxel_count(&body->grid);
    t->segment_mask = calloc(voxels, sizeof *t->segment_mask);
    t->rest_labels = malloc(voxels);
    t->point_order = malloc((body->point_count + 1) * sizeof *t->point_order);
    t->point_capacity = body->point_count;
    if (!t->moved || !t->relative || !t->segment_mask || !t->rest_labels || !t->point_order) {
        mf_tracker_free(t);
        return mf__error_set(err, MF_ERROR_NOMEM, "tracking: out of memory for %zu reference voxels",
                             body->point_count);
    }
    paint_rest_labels(t);
    if (order_points(t) != MF_OK) {
        mf_tracker_free(t);
        return mf__error_set(err, MF_ERROR_NOMEM, "tracking: out of memory for %zu reference voxels",
                             body->point_count);
    }
    t->search.threads = t->options.threads;
    t->search.step_radians = t->options.step_degrees * MF_PI / 180.0;
    *out_tracker = t;
    return MF_OK;
}

/* Moves every reference voxel by the current pose. */
static void move_reference(mf_tracker *t)
{
    const mf_reference_body *b = t->body;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        double r[9], tr[3];
        mf_pose_segment_transform(&t->rest, &t->pose, s, r, tr);
        /* Serial: a few microseconds of work, less than a parallel region costs. */
        size_t lo = b->segment_start[s], hi = b->segment_start[s + 1];
        for (size_t i = lo; i < hi; i++) {
            const double p[3] = {b->points[3 * i], b->points[3 * i + 1], b->points[3 * i + 2]};
            mf_mat3_apply(r, p, t->moved + 3 * i);
            mf_v3_add(t->moved + 3 * i, t->moved + 3 * i, tr);
        }
    }
}

static void voxel_coordinates(const mf_grid *grid, uint32_t index, double out[3])
{
    uint32_t nx = (uint32_t)grid->dims[0], ny = (uint32_t)grid->dims[1];
    out[0] = (double)(index % nx);
    out[1] = (double)((index / nx) % ny);
    out[2] = (double)(index / (nx * ny));
}

/* Gives each surface voxel of the frame the segment of its nearest moved
 * reference voxel, and groups the surface voxels by segment. */
static mf_status assign_surface(mf_tracker *t, const mf_volume *volume, mf_error *err)
{
    size_t n = volume->surface_count;
    if (n > t->surface_capacity) {
        free(t->surface_order);
        free(t->surface_label);
        free(t->surface_gap2_found);
        free(t->surface_gap2);
        free(t->relative_surface);
        t->surface_order = malloc(n * sizeof *t->surface_order);
        t->surface_label = malloc(n);
        t->surface_gap2_found = malloc(n * sizeof *t->surface_gap2_found);
        t->surface_gap2 = malloc(n * sizeof *t->surface_gap2);
        t->relative_surface = malloc(n * 3 * sizeof *t->relative_surface);
        t->surface_capacity = n;
        if (!t->surface_order || !t->surface_label || !t->surface_gap2_found || !t->surface_gap2 ||
            !t->relative_surface) {
            t->surface_capacity = 0;
            return mf__error_set(err, MF_ERROR_NOMEM, "tracking: out of memory for %zu surface voxels", n);
        }
    }
    move_reference(t);
    mf__point_grid *buckets = &t->buckets;
    mf_status status = mf__point_grid_build(buckets, volume->grid.dims, ASSIGNMENT_CELL, t->moved,
                                            t->body->point_count, err);
    if (status != MF_OK)
        return status;
    const uint8_t *labels = t->body->labels;
    ptrdiff_t count = (ptrdiff_t)n;
#pragma omp parallel for num_threads(t->options.threads) schedule(dynamic, 256)
    for (ptrdiff_t k = 0; k < count; k++) {
        double v[3];
        voxel_coordinates(&volume->grid, volume->surface[k], v);
        double gap2;
        t->surface_label[k] = labels[mf__point_grid_nearest(buckets, v, &gap2)];
        t->surface_gap2_found[k] = (float)gap2;
    }
    size_t next[MF_SEGMENT_COUNT], counts[MF_SEGMENT_COUNT] = {0};
    for (size_t k = 0; k < n; k++)
        counts[t->surface_label[k]]++;
    t->surface_start[0] = 0;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        t->surface_start[s + 1] = t->surface_start[s] + counts[s];
        next[s] = t->surface_start[s];
    }
    for (size_t k = 0; k < n; k++) {
        size_t slot = next[t->surface_label[k]]++;
        t->surface_order[slot] = volume->surface[k];
        t->surface_gap2[slot] = t->surface_gap2_found[k];
    }
    return MF_OK;
}

static int is_descendant(int segment, int ancestor)
{
    for (int s = segment; s >= 0; s = mf_segment_parent(s)) {
        if (s == ancestor)
            return 1;
    }
    return 0;
}

/* Frame surface voxels farther than this (in voxels) from every moved
 * reference voxel are explained by no segment: where a lost limb really is. */
#define UNEXPLAINED_GAP 2.5

/* Fills the single-voxel holes that carrying a rotated lattice back to rest
 * coordinates leaves in rest_labels: an empty voxel with at least five
 * labelled 6-neighbours takes the first one's segment. */
static void fill_rest_label_holes(mf_tracker *t)
{
    const mf_grid *g = &t->body->grid;
    const ptrdiff_t sy = g->dims[0], sz = (ptrdiff_t)g->dims[0] * g->dims[1];
    const ptrdiff_t offsets[6] = {-1, 1, -sy, sy, -sz, sz};
    for (int32_t z = 1; z + 1 < g->dims[2]; z++) {
        for (int32_t y = 1; y + 1 < g->dims[1]; y++) {
            for (int32_t x = 1; x + 1 < g->dims[0]; x++) {
                ptrdiff_t v = x + sy * y + sz * z;
                if (t->rest_labels[v] != 0xff)
                    continue;
                int labelled = 0;
                uint8_t first = 0xff;
                for (int k = 0; k < 6; k++) {
                    uint8_t l = t->rest_labels[v + offsets[k]];
                    if (l < MF_SEGMENT_COUNT) {
                        labelled++;
                        first = first == 0xff ? l : first;
                    }
                }
                if (labelled >= 5)
                    t->rest_labels[v] = (uint8_t)(0x80 | first); /* filled: not a neighbour for later fills */
            }
        }
    }
    size_t voxels = mf_grid_voxel_count(g);
    for (size_t v = 0; v < voxels; v++) {
        if (t->rest_labels[v] != 0xff)
            t->rest_labels[v] &= 0x7f;
    }
}

static mf_status reserve_points(mf_tracker *t, size_t count, mf_error *err)
{
    if (count <= t->point_capacity)
        return MF_OK;
    free(t->moved);
    free(t->relative);
    free(t->point_order);
    t->moved = malloc((count + 1) * 3 * sizeof *t->moved);
    t->relative = malloc((count + 1) * 3 * sizeof *t->relative);
    t->point_order = malloc((count + 1) * sizeof *t->point_order);
    t->point_capacity = count;
    if (!t->moved || !t->relative || !t->point_order) {
        t->point_capacity = 0;
        return mf__error_set(err, MF_ERROR_NOMEM, "tracking: out of memory for %zu reference voxels", count);
    }
    return MF_OK;
}

/* Re-anchoring: the frame's own occupied voxels become the reference for the
 * next frame. Each takes the segment of its nearest moved reference voxel
 * and is carried back to rest coordinates by the inverse of that segment's
 * motion, so poses stay relative to frame 0 and the joints stay put. */
static mf_status reanchor(mf_tracker *t, const mf_volume *volume, mf_error *err)
{
    const mf_reference_body *b = t->body;
    size_t n = volume->occupied_count;
    mf_reference_body *next = calloc(1, sizeof *next);
    float *points = malloc((n + 1) * 3 * sizeof *points);
    uint8_t *found = malloc(n + 1);
    mf_status status = MF_OK;
    if (!next || !points || !found) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "tracking: out of memory re-anchoring %zu voxels", n);
        goto cleanup;
    }
    move_reference(t);
    status = mf__point_grid_build(&t->buckets, volume->grid.dims, ASSIGNMENT_CELL, t->moved, b->point_count, err);
    if (status != MF_OK)
        goto cleanup;
    double inverse[MF_SEGMENT_COUNT][9], shift[MF_SEGMENT_COUNT][3];
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        double r[9];
        mf_pose_segment_transform(&t->rest, &t->pose, s, r, shift[s]);
        mf_mat3_transpose(inverse[s], r);
    }
    ptrdiff_t count = (ptrdiff_t)n;
    const mf__point_grid *buckets = &t->buckets;
#pragma omp parallel for num_threads(t->options.threads) schedule(dynamic, 256)
    for (ptrdiff_t k = 0; k < count; k++) {
        double v[3], u[3], rest[3];
        voxel_coordinates(&volume->grid, volume->occupied[k], v);
        uint8_t label = b->labels[mf__point_grid_nearest(buckets, v, NULL)];
        mf_v3_sub(u, v, shift[label]);
        mf_mat3_apply(inverse[label], u, rest);
        found[k] = label;
        for (int a = 0; a < 3; a++)
            points[3 * k + a] = (float)rest[a];
    }
    size_t counts[MF_SEGMENT_COUNT] = {0}, fill[MF_SEGMENT_COUNT];
    for (size_t k = 0; k < n; k++)
        counts[found[k]]++;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        if (counts[s] == 0)
            goto cleanup; /* a segment would vanish: keep the reference as it is */
    }
    next->grid = b->grid;
    next->rest = b->rest;
    next->point_count = n;
    next->points = malloc((n + 1) * 3 * sizeof *next->points);
    next->labels = malloc(n + 1);
    status = reserve_points(t, n, err);
    if (status == MF_OK && (!next->points || !next->labels))
        status = mf__error_set(err, MF_ERROR_NOMEM, "tracking: out of memory re-anchoring %zu voxels", n);
    if (status != MF_OK)
        goto cleanup;
    next->segment_start[0] = 0;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        next->segment_start[s + 1] = next->segment_start[s] + counts[s];
        fill[s] = next->segment_start[s];
    }
    for (size_t k = 0; k < n; k++) {
        size_t slot = fill[found[k]]++;
        memcpy(next->points + 3 * slot, points + 3 * k, 3 * sizeof *points);
        next->labels[slot] = found[k];
    }
    mf_reference_free(t->own_body);
    t->own_body = next;
    t->body = next;
    next = NULL;
    paint_rest_labels(t);
    fill_rest_label_holes(t);
    if (order_points(t) != MF_OK)
        status = mf__error_set(err, MF_ERROR_NOMEM, "tracking: out of memory re-anchoring %zu voxels", n);
cleanup:
    mf_reference_free(next);
    free(points);
    free(found);
    return status;
}

/* Sets up the cost of one segment at the current pose. with_children: the
 * segment and the children it carries are scored together (the wide search
 * of a lost limb), and the frame surface voxels that no segment explains
 * within the chain's reach join its mirror term. */
static mf_status prepare_problem(mf_tracker *t, int segment, int with_children, const mf_volume *volume,
                                 const mf_distance_field *field, mf__segment_problem *p, mf_error *err)
{
    const mf_reference_body *b = t->body;
    memset(p, 0, sizeof *p);
    mf__segment_shape shape;
    shape.rest_labels = t->rest_labels;
    memcpy(shape.dims, b->grid.dims, sizeof shape.dims);
    shape.member_count = 0;
    for (int s = segment; s < MF_SEGMENT_COUNT; s++) {
        if (s == segment || (with_children && is_descendant(s, segment)))
            shape.segments[shape.member_count++] = s;
    }
    double tr0[3];
    mf_pose_segment_transform(&t->rest, &t->pose, segment, shape.rotations[0], tr0);
    mf_mat3_apply(shape.rotations[0], t->rest.joints[segment], p->joint);
    mf_v3_add(p->joint, p->joint, tr0);
    double reach2 = 0;
    size_t n = 0;
    for (int m = 0; m < shape.member_count; m++) {
        int member = shape.segments[m];
        double *r = shape.rotations[m], *tr = shape.translations[m];
        mf_pose_segment_transform(&t->rest, &t->pose, member, r, tr);
        size_t lo = b->segment_start[member], count = b->segment_start[member + 1] - lo;
        /* Interior voxels pay only once the segment has moved by their depth;
         * the surface carries the fit (and a cost per voxel comparable with the
         * mirror term's, which is over surface voxels too). */
        if (t->options.voxels == MF_TRACK_VOXELS_SURFACE && t->surface_points[member] > 0)
            count = t->surface_points[member];
        for (size_t i = 0; i < count; i++, n++) {
            const float *q = b->points + 3 * (size_t)t->point_order[lo + i];
            const double point[3] = {q[0], q[1], q[2]};
            double *out = t->relative + 3 * n;
            mf_mat3_apply(r, point, out);
            for (int a = 0; a < 3; a++)
                out[a] += tr[a] - p->joint[a];
            double d2 = mf_v3_dot(out, out);
            reach2 = d2 > reach2 ? d2 : reach2;
        }
    }
    p->point_count = n;
    p->relative_points = t->relative;
    mf__field_view_of(field, &p->frame);
    /* Leaving the grid costs more than any distance inside it could (a
     * whole number, so the L1 sums stay integers). */
    p->outside_cost = (double)field->grid.dims[0] + field->grid.dims[1] + field->grid.dims[2];
    p->trilinear = t->options.sample == MF_TRACK_SAMPLE_TRILINEAR;
    p->reverse_weight = t->options.reverse_weight;
    p->cap = t->options.cap;
    if (t->options.cost != MF_TRACK_COST_TWO_SIDED)
        return MF_OK;
    size_t m = 0;
    for (int i = 0; i < shape.member_count; i++) {
        int member = shape.segments[i];
        for (size_t k = t->surface_start[member]; k < t->surface_start[member + 1]; k++) {
            double v[3];
            voxel_coordinates(&volume->grid, t->surface_order[k], v);
            mf_v3_sub(t->relative_surface + 3 * m++, v, p->joint);
        }
    }
    if (with_children) {
        double reach = sqrt(reach2) + UNEXPLAINED_GAP;
        uint16_t members = 0;
        for (int i = 0; i < shape.member_count; i++)
            members |= (uint16_t)(1u << shape.segments[i]);
        for (int other = 0; other < MF_SEGMENT_COUNT; other++) {
            if ((members >> other) & 1u)
                continue;
            for (size_t k = t->surface_start[other]; k < t->surface_start[other + 1]; k++) {
                if (!(t->surface_gap2[k] > UNEXPLAINED_GAP * UNEXPLAINED_GAP))
                    continue;
                double v[3], d[3];
                voxel_coordinates(&volume->grid, t->surface_order[k], v);
                mf_v3_sub(d, v, p->joint);
                if (mf_v3_dot(d, d) <= reach * reach)
                    memcpy(t->relative_surface + 3 * m++, d, sizeof d);
            }
        }
    }
    p->surface_count = m;
    p->relative_surface = t->relative_surface;
    if (m == 0)
        return MF_OK;
    return mf__segment_box_build(&t->box, p, field->metric, &shape, err);
}

/* Applies a segment's correction to it and to everything it carries. */
static void apply_candidate(mf_tracker *t, int segment, const candidate *c)
{
    double q[4];
    candidate_rotation(t->search.step_radians, c, q);
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        if (!is_descendant(s, segment))
            continue;
        double turned[4];
        mf_quat_multiply(turned, q, t->pose.rotations[s]);
        mf_quat_normalize(turned);
        mf_quat_canonicalize(turned);
        memcpy(t->pose.rotations[s], turned, sizeof turned);
    }
    if (segment == MF_SEGMENT_TORSO) {
        for (int a = 0; a < 3; a++)
            t->pose.translation[a] += c->k[3 + a];
    }
}

/* Constant velocity: the last frame-to-frame motion repeated once more. */
static void predict_pose(const mf_pose *current, const mf_pose *previous, mf_pose *out)
{
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        double back[4], step[4], next[4];
        mf_quat_conjugate(back, previous->rotations[s]);
        mf_quat_multiply(step, current->rotations[s], back);
        mf_quat_multiply(next, step, current->rotations[s]);
        mf_quat_normalize(next);
        mf_quat_canonicalize(next);
        memcpy(out->rotations[s], next, sizeof next);
    }
    for (int a = 0; a < 3; a++)
        out->translation[a] = 2 * current->translation[a] - previous->translation[a];
}

/* Segments other than `own` whose moved voxels fill voxel v and its six
 * neighbours: v is then inside their region, not just touching it. */
static uint16_t interior_others(const uint16_t *mask, const mf_grid *g, size_t v, uint16_t own)
{
    size_t x = v % (size_t)g->dims[0], y = (v / (size_t)g->dims[0]) % (size_t)g->dims[1];
    size_t z = v / ((size_t)g->dims[0] * (size_t)g->dims[1]);
    size_t sy = (size_t)g->dims[0], sz = sy * (size_t)g->dims[1];
    if (x == 0 || y == 0 || z == 0 || x + 1 >= (size_t)g->dims[0] || y + 1 >= (size_t)g->dims[1] ||
        z + 1 >= (size_t)g->dims[2])
        return 0;
    uint16_t others = (uint16_t)(mask[v] & ~own);
    others &= mask[v - 1] & mask[v + 1] & mask[v - sy] & mask[v + sy] & mask[v - sz] & mask[v + sz];
    return others;
}

/* Share of each segment's moved voxels that land inside another segment's
 * moved region (in it with all six neighbours): near 0 for a body in one
 * piece, whose segments only touch at the joints, near 1 for a limb the
 * torso has swallowed. */
static void measure_inside_share(mf_tracker *t, double out_share[MF_SEGMENT_COUNT])
{
    const mf_reference_body *b = t->body;
    const mf_grid *g = &b->grid;
    move_reference(t);
    size_t n = b->point_count;
    size_t inside[MF_SEGMENT_COUNT] = {0};
    for (int pass = 0; pass < 3; pass++) {
        for (size_t i = 0; i < n; i++) {
            const double *p = t->moved + 3 * i;
            double x = p[0] + 0.5, y = p[1] + 0.5, z = p[2] + 0.5;
            if (!(x >= 0 && y >= 0 && z >= 0 && x < g->dims[0] && y < g->dims[1] && z < g->dims[2]))
                continue;
            size_t v = (size_t)x + (size_t)g->dims[0] * ((size_t)y + (size_t)g->dims[1] * (size_t)z);
            uint16_t own = (uint16_t)(1u << b->labels[i]);
            if (pass == 0)
                t->segment_mask[v] |= own;
            else if (pass == 1)
                inside[b->labels[i]] += interior_others(t->segment_mask, g, v, own) != 0;
            else
                t->segment_mask[v] = 0; /* leave the mask clear for the next frame */
        }
    }
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        out_share[s] = (double)inside[s] / (double)mf_reference_segment_count(b, s);
}

/* Moved voxels of a segment that land on an occupied voxel of the frame. */
static size_t segment_voxels_found(const mf_tracker *t, const mf_volume *volume, int segment)
{
    const mf_reference_body *b = t->body;
    const mf_grid *g = &volume->grid;
    size_t found = 0;
    for (size_t i = b->segment_start[segment]; i < b->segment_start[segment + 1]; i++) {
        const double *p = t->moved + 3 * i;
        double x = p[0] + 0.5, y = p[1] + 0.5, z = p[2] + 0.5;
        if (!(x >= 0 && y >= 0 && z >= 0 && x < g->dims[0] && y < g->dims[1] && z < g->dims[2]))
            continue;
        size_t v = (size_t)x + (size_t)g->dims[0] * ((size_t)y + (size_t)g->dims[1] * (size_t)z);
        found += volume->occupancy[v] != 0;
    }
    return found;
}

/* A segment none of whose voxels the frame holds at the pose found (it left
 * the grid, or that part is missing from the frame) has nothing to fit: its
 * search result is noise. Holds it at the previous frame's motion and marks
 * its cost NaN, so the caller can warn. */
static void hold_lost_segments(mf_tracker *t, const mf_volume *volume, const mf_pose *last,
                               double cost[MF_SEGMENT_COUNT])
{
    move_reference(t);
    int lost[MF_SEGMENT_COUNT];
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        lost[s] = segment_voxels_found(t, volume, s) == 0;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        if (!lost[s])
            continue;
        memcpy(t->pose.rotations[s], last->rotations[s], sizeof t->pose.rotations[s]);
        if (s == MF_SEGMENT_TORSO)
            memcpy(t->pose.translation, last->translation, sizeof t->pose.translation);
        cost[s] = NAN;
    }
}

static int same_grid(const mf_grid *a, const mf_grid *b)
{
    for (int i = 0; i < 3; i++) {
        if (a->dims[i] != b->dims[i] || a->origin[i] != b->origin[i])
            return 0;
    }
    return a->voxel_size == b->voxel_size;
}

/* The wide search of a lost limb (mf_track_options.recover_threshold): the
 * segment is scored with the children it carries and with the frame surface
 * that no segment explains within its reach, so a limb the local search
 * settled inside another part sees where the frame's limb really is. */
static mf_status recover_segment(mf_tracker *t, int segment, const mf_volume *volume,
                                 const mf_distance_field *field, mf_error *err)
{
    const mf_track_options *o = &t->options;
    mf__segment_problem problem;
    mf_status status = prepare_problem(t, segment, 1, volume, field, &problem, err);
    if (status != MF_OK || problem.surface_count == 0)
        return status;
    search *s = &t->search;
    s->problem = &problem;
    memo_clear(&s->memo);
    candidate centre, best;
    memset(&centre, 0, sizeof centre);
    double centre_cost, best_cost;
    status = evaluate_list(s, &centre, 1, INFINITY, &centre_cost, err);
    if (status != MF_OK || !(centre_cost > o->recover_threshold))
        goto done;
    int stride = (int)lround(o->recover_step_degrees / o->step_degrees);
    int range_steps = (int)floor(o->recover_range_degrees / o->step_degrees + 1e-9);
    int moved = 0;
    best = centre;
    status = search_full(s, range_steps, stride, &best, &moved, err);
    if (status == MF_OK && moved)
        status = descend(s, 0, o->max_iterations, range_steps + stride, &best, &moved, err);
    if (status == MF_OK)
        status = evaluate_list(s, &best, 1, INFINITY, &best_cost, err);
    if (status == MF_OK && best_cost < centre_cost) {
        apply_candidate(t, segment, &best);
        t->recovered |= 1u << segment;
    }
done:
    s->problem = NULL;
    return status;
}

/* Searches one segment (frame 0 is only scored) and moves the pose there. */
static mf_status track_segment(mf_tracker *t, int segment, const mf_volume *volume, const mf_distance_field *field,
                               double *out_cost, mf_error *err)
{
    mf__segment_problem problem;
    mf_status status = prepare_problem(t, segment, 0, volume, field, &problem, err);
    if (status != MF_OK)
        return status;
    t->search.problem = &problem;
    memo_clear(&t->search.memo);
    candidate best;
    memset(&best, 0, sizeof best);
    if (t->frames_done == 0)
        status = evaluate_list(&t->search, &best, 1, INFINITY, out_cost, err);
    else
        status = search_segment(t, segment, &best, out_cost, err);
    t->search.problem = NULL;
    if (status == MF_OK)
        apply_candidate(t, segment, &best);
    return status;
}

/* After the first sweep, with every segment at its local fit, limbs the
 * sweep lost get the wide search, parents before children (the frame's
 * surface re-assigned before each level, so "unexplained" is measured
 * against the pose found so far). */
static mf_status recover_lost_segments(mf_tracker *t, const mf_volume *volume, const mf_distance_field *field,
                                       mf_error *err)
{
    for (int level = 1; level < LEVEL_COUNT; level++) {
        mf_status status = assign_surface(t, volume, err);
        for (int s = 0; s < MF_SEGMENT_COUNT && status == MF_OK; s++) {
            if (segment_level[s] == level)
                status = recover_segment(t, s, volume, field, err);
        }
        if (status != MF_OK)
            return status;
    }
    return MF_OK;
}

static mf_status track_frame(mf_tracker *t, const mf_volume *volume, const mf_distance_field *field,
                             mf_motion_frame *out_frame, mf_error *err)
{
    if (!same_grid(&volume->grid, &t->body->grid) || !same_grid(&field->grid, &t->body->grid))
        return mf__error_set(err, MF_ERROR_INVALID,
                             "tracking: frame %zu is not on the reference body's grid", t->frames_done);
    if (volume->occupied_count == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "tracking: frame %zu has no occupied voxel", t->frames_done);
    struct timespec started;
    clock_gettime(CLOCK_MONOTONIC, &started);
    mf_pose last = t->pose;
    if (t->options.predict && t->frames_done >= 2)
        predict_pose(&t->pose, &t->previous, &t->pose);
    t->search.evaluations = 0;
    t->recovered = 0;
    double costs[MF_SEGMENT_COUNT];
    mf_status status = MF_OK;
    for (int level = 0; level < LEVEL_COUNT * t->options.passes; level++) {
        if (t->options.cost == MF_TRACK_COST_TWO_SIDED) {
            status = assign_surface(t, volume, err);
            if (status != MF_OK)
                return status;
        }
        for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
            if (segment_level[s] != level % LEVEL_COUNT)
                continue;
            status = track_segment(t, s, volume, field, &costs[s], err);
            if (status != MF_OK)
                return status;
        }
        if (level == LEVEL_COUNT - 1 && t->frames_done > 0 && t->options.recover_threshold >= 0 &&
            t->options.cost == MF_TRACK_COST_TWO_SIDED) {
            status = recover_lost_segments(t, volume, field, err);
            if (status != MF_OK)
                return status;
        }
    }
    memset(out_frame, 0, sizeof *out_frame);
    memcpy(out_frame->cost, costs, sizeof costs);
    if (t->frames_done > 0)
        hold_lost_segments(t, volume, &last, out_frame->cost);
    measure_inside_share(t, out_frame->inside_share);
    out_frame->pose = t->pose;
    mf_v3_scale(out_frame->pose.translation, t->pose.translation, t->body->grid.voxel_size);
    mf_pose_apply_rig(&t->body->rest, &out_frame->pose, &out_frame->posed);
    out_frame->evaluations = t->search.evaluations;
    out_frame->recovered = t->recovered;
    if (t->options.reanchor && t->frames_done > 0) {
        mf_status status_reanchor = reanchor(t, volume, err);
        if (status_reanchor != MF_OK)
            return status_reanchor;
    }
    t->previous = last;
    t->frames_done++;
    out_frame->milliseconds = elapsed_ms(&started);
    return MF_OK;
}

mf_status mf_tracker_track_frame(mf_tracker *tracker, const mf_volume *volume,
                                 const mf_distance_field *field, mf_motion_frame *out_frame,
                                 mf_error *err)
{
    assert(tracker && volume && field && out_frame);
    /* The distance transforms of the segment boxes run the library's own
     * parallel loops: give them the tracker's thread count too, and restore
     * the caller's setting afterwards. */
    int caller_threads = omp_get_max_threads();
    omp_set_num_threads(tracker->options.threads);
    mf_status status = track_frame(tracker, volume, field, out_frame, err);
    omp_set_num_threads(caller_threads);
    return status;
}
