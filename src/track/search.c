/* The searches of the tracker (Xu, Yamasaki and Aizawa, section 3): the
 * paper's gradient descent over a 5x5x5 window of Euler-angle steps (or of
 * one-voxel translations for the torso), the exhaustive rotation search it
 * is measured against, and the memo of candidate costs they share. See
 * track.c for the whole method.
 *
 * Candidates are evaluated in parallel; the minimum is chosen serially with
 * a fixed tie-break, so results never depend on the thread count. */
#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "base/mathx.h"
#include "track/track_internal.h"

/* ---------------------------------------------------------------------
 * Candidate memo.
 * ------------------------------------------------------------------- */

static uint64_t candidate_hash(const mf__candidate *c)
{
    uint64_t h = 1469598103934665603ull;
    for (int i = 0; i < 6; i++) {
        h ^= (uint16_t)c->k[i];
        h *= 1099511628211ull;
    }
    return h ^ (h >> 29);
}

static int candidate_equal(const mf__candidate *a, const mf__candidate *b)
{
    return memcmp(a->k, b->k, sizeof a->k) == 0;
}

static mf__memo_entry *memo_slot(const mf__candidate_memo *m, const mf__candidate *c)
{
    size_t mask = m->capacity - 1;
    for (size_t i = candidate_hash(c) & mask;; i = (i + 1) & mask) {
        mf__memo_entry *e = &m->slots[i];
        if (!e->used || candidate_equal(&e->key, c))
            return e;
    }
}

static mf_status memo_reserve(mf__candidate_memo *m, size_t extra, mf_error *err)
{
    size_t need = m->size + extra;
    if (m->capacity && need * 2 <= m->capacity)
        return MF_OK;
    size_t capacity = m->capacity ? m->capacity : 1024;
    while (need * 2 > capacity)
        capacity *= 2;
    mf__candidate_memo grown = {calloc(capacity, sizeof *grown.slots), capacity, 0};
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

void mf__memo_clear(mf__candidate_memo *m)
{
    if (m->slots)
        memset(m->slots, 0, m->capacity * sizeof *m->slots);
    m->size = 0;
}

/* ---------------------------------------------------------------------
 * Candidate evaluation.
 * ------------------------------------------------------------------- */

void mf__candidate_rotation(double step_radians, const mf__candidate *c, double out_q[4])
{
    mf_quat_from_euler_xyz(out_q, c->k[0] * step_radians, c->k[1] * step_radians, c->k[2] * step_radians);
}

static double evaluate_candidate(const mf__search *s, const mf__candidate *c, double bound)
{
    double q[4], r[9];
    mf__candidate_rotation(s->step_radians, c, q);
    mf_quat_to_matrix(q, r);
    const double t[3] = {c->k[3], c->k[4], c->k[5]};
    return mf__segment_cost(s->problem, r, t, bound);
}

/* Fills costs[i] for every listed candidate, evaluating (in parallel) only
 * those not in the memo. A candidate found to cost more than bound records
 * INFINITY: bound is always the cost of a candidate already in hand, and the
 * costs of the candidates kept in hand only decrease during a search, so
 * such a candidate can never be chosen later either. */
mf_status mf__search_evaluate(mf__search *s, const mf__candidate *list, size_t count, double bound, double *costs,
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
        mf__memo_entry *e = memo_slot(&s->memo, &list[i]);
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
    const mf__search *shared = s;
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

static int offset_norm(const mf__candidate *a, const mf__candidate *centre)
{
    int n = 0;
    for (int i = 0; i < 6; i++)
        n += abs(a->k[i] - centre->k[i]);
    return n;
}

/* Index of the best candidate: lowest cost, then closest to the centre
 * (which therefore wins every tie it is part of), then first listed. */
static size_t best_candidate(const mf__candidate *list, const double *costs, size_t count, const mf__candidate *centre)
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
mf_status mf__search_descend(mf__search *s, int first, int max_iterations, int limit, mf__candidate *centre,
                             int *out_moved, mf_error *err)
{
    mf__candidate window[WINDOW_SIZE];
    double costs[WINDOW_SIZE];
    *out_moved = 0;
    for (int iteration = 0; iteration < max_iterations; iteration++) {
        size_t n = 0;
        for (int dz = -WINDOW_RADIUS; dz <= WINDOW_RADIUS; dz++) {
            for (int dy = -WINDOW_RADIUS; dy <= WINDOW_RADIUS; dy++) {
                for (int dx = -WINDOW_RADIUS; dx <= WINDOW_RADIUS; dx++) {
                    mf__candidate c = *centre;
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
        mf_status status = mf__search_evaluate(s, centre, 1, INFINITY, &centre_cost, err);
        if (status == MF_OK)
            status = mf__search_evaluate(s, window, n, centre_cost, costs, err);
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
mf_status mf__search_full(mf__search *s, int range_steps, int stride, mf__candidate *centre, int *out_moved,
                          mf_error *err)
{
    int reach = range_steps / stride;
    size_t side = (size_t)(2 * reach + 1), count = side * side * side;
    mf__candidate *list = malloc(count * sizeof *list);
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
                mf__candidate c = *centre;
                c.k[0] = (int16_t)(x * stride);
                c.k[1] = (int16_t)(y * stride);
                c.k[2] = (int16_t)(z * stride);
                list[n++] = c;
            }
        }
    }
    double centre_cost;
    status = mf__search_evaluate(s, centre, 1, INFINITY, &centre_cost, err);
    if (status == MF_OK)
        status = mf__search_evaluate(s, list, n, centre_cost, costs, err);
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
mf_status mf__search_segment(mf_tracker *t, int segment, mf__candidate *out_best, double *out_cost, mf_error *err)
{
    mf__search *s = &t->search;
    const mf_track_options *o = &t->options;
    mf__candidate centre;
    memset(&centre, 0, sizeof centre);
    mf_status status = MF_OK;
    int range_steps = (int)floor(o->range_degrees / o->step_degrees + 1e-9);
    int rounds = segment == MF_SEGMENT_TORSO ? o->max_iterations : 1;
    for (int round = 0; round < rounds && status == MF_OK; round++) {
        int moved_translation = 0, moved_rotation = 0;
        if (segment == MF_SEGMENT_TORSO)
            status = mf__search_descend(s, 3, o->max_iterations, 0, &centre, &moved_translation, err);
        /* A full search re-run at the same translation would find the same rotation. */
        if (status != MF_OK || (o->search == MF_TRACK_SEARCH_FULL && round > 0 && !moved_translation))
            break;
        if (o->search == MF_TRACK_SEARCH_FULL)
            status = mf__search_full(s, range_steps, 1, &centre, &moved_rotation, err);
        else
            status = mf__search_descend(s, 0, o->max_iterations, range_steps, &centre, &moved_rotation, err);
        if (!moved_translation && !moved_rotation)
            break;
    }
    if (status != MF_OK)
        return status;
    *out_best = centre;
    return mf__search_evaluate(s, &centre, 1, INFINITY, out_cost, err);
}
