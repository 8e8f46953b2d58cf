/* Re-anchoring, an extension of Xu, Yamasaki and Aizawa's propagated
 * reference (mf_track_options.reanchor): the frame's own occupied voxels,
 * carried back to rest coordinates, become the reference for the next
 * frame. */
#include <stdlib.h>
#include <string.h>

#include "base/point_buckets.h"
#include "base/internal.h"
#include "base/mathx.h"
#include "track/track_internal.h"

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
mf_status mf__tracker_reanchor(mf_tracker *t, const mf_volume *volume, mf_error *err)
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
    mf__tracker_move_reference(t);
    status = mf__point_buckets_build(&t->buckets, volume->grid.dims, ASSIGNMENT_CELL, t->moved, b->point_count, err);
    if (status != MF_OK)
        goto cleanup;
    double inverse[MF_SEGMENT_COUNT][9], shift[MF_SEGMENT_COUNT][3];
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        double r[9];
        mf_pose_segment_transform(&t->rest, &t->pose, s, r, shift[s]);
        mf_mat3_transpose(inverse[s], r);
    }
    ptrdiff_t count = (ptrdiff_t)n;
    const mf__point_buckets *buckets = &t->buckets;
#pragma omp parallel for num_threads(t->options.threads) schedule(dynamic, 256)
    for (ptrdiff_t k = 0; k < count; k++) {
        double v[3], u[3], rest[3];
        mf__voxel_coordinates(&volume->grid, volume->occupied[k], v);
        uint8_t label = b->labels[mf__point_buckets_nearest(buckets, v, NULL)];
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
    mf__tracker_paint_rest_labels(t);
    fill_rest_label_holes(t);
    if (mf__tracker_order_points(t) != MF_OK)
        status = mf__error_set(err, MF_ERROR_NOMEM, "tracking: out of memory re-anchoring %zu voxels", n);
cleanup:
    mf_reference_free(next);
    free(points);
    free(found);
    return status;
}
