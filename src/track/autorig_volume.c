/* The volume the automatic rig reads the body from (autorig.c): frame 0
 * voxelized by parity counting (voxelize.c), its largest 26-connected part
 * (an extra object or loose fragments dropped), each voxel's depth (exact
 * Euclidean distance to the outside, distance.c on the complement), and
 * shortest paths through the solid by Dijkstra's algorithm on the
 * 26-neighbourhood: plain (geodesic distance, for the extremities: Katz and
 * Tal's and Xiao et al.'s farthest-point extremities of a shape) or weighted
 * by 1 / depth^2, which keeps a path on the limb's medial axis (the
 * distance-field-weighted centreline of Wan et al. and Bitter et al.).
 * Ties break by voxel index, so everything is deterministic. */
#include <assert.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "base/mathx.h"
#include "track/autorig_internal.h"

/* Voxels of empty margin around the body's box. */
#define MARGIN 2

void mf__autorig_volume_free(mf__autorig_volume *v)
{
    if (!v)
        return;
    free(v->inside);
    free(v->depth);
    free(v->voxels);
    memset(v, 0, sizeof *v);
}

static mf_status place_grid(const mf_mesh *mesh, int resolution, mf_grid *out, mf_error *err)
{
    float lo[3], hi[3];
    mf_mesh_compute_bounds(mesh, lo, hi);
    double side = 0;
    for (int a = 0; a < 3; a++) {
        if (!isfinite(lo[a]) || !isfinite(hi[a]))
            return mf__error_set(err, MF_ERROR_INVALID, "the mesh has non-finite vertices");
        side = fmax(side, (double)hi[a] - lo[a]);
    }
    if (!(side > 0))
        return mf__error_set(err, MF_ERROR_INVALID, "the mesh is a single point: no body to rig");
    out->voxel_size = side / resolution;
    for (int a = 0; a < 3; a++) {
        double extent = ((double)hi[a] - lo[a]) / out->voxel_size;
        out->dims[a] = (int32_t)ceil(extent) + 1 + 2 * MARGIN;
        /* Centre the box in the grid, so the volume does not favour a side. */
        double centre = 0.5 * ((double)lo[a] + hi[a]);
        out->origin[a] = centre - 0.5 * out->dims[a] * out->voxel_size;
    }
    return MF_OK;
}

static void neighbour_steps(const int32_t dims[3], ptrdiff_t offsets[26], float lengths[26], int8_t delta[26][3])
{
    int n = 0;
    for (int dz = -1; dz <= 1; dz++)
        for (int dy = -1; dy <= 1; dy++)
            for (int dx = -1; dx <= 1; dx++) {
                if (!dx && !dy && !dz)
                    continue;
                offsets[n] = dx + (ptrdiff_t)dims[0] * (dy + (ptrdiff_t)dims[1] * dz);
                lengths[n] = (float)sqrt((double)(dx * dx + dy * dy + dz * dz));
                delta[n][0] = (int8_t)dx;
                delta[n][1] = (int8_t)dy;
                delta[n][2] = (int8_t)dz;
                n++;
            }
}

/* Marks the largest 26-connected set of occupied voxels in keep (1) and
 * gives its size (0 when nothing is occupied). The margin keeps every
 * neighbour of an occupied voxel inside the grid. */
static mf_status keep_largest_part(const mf__autorig_volume *v, const uint8_t *occupancy, uint8_t *keep,
                                   uint32_t *queue, size_t *out_size, mf_error *err)
{
    size_t n = mf_grid_voxel_count(&v->grid), best = 0, best_seed = 0;
    int32_t *part = malloc(n * sizeof *part);
    if (!part)
        return mf__error_set(err, MF_ERROR_NOMEM, "automatic rig: out of memory for the body's parts");
    for (size_t i = 0; i < n; i++)
        part[i] = -1;
    int32_t parts = 0;
    for (size_t seed = 0; seed < n; seed++) {
        if (!occupancy[seed] || part[seed] >= 0)
            continue;
        size_t head = 0, tail = 0;
        queue[tail++] = (uint32_t)seed;
        part[seed] = parts;
        while (head < tail) {
            uint32_t at = queue[head++];
            for (int k = 0; k < 26; k++) {
                ptrdiff_t q = (ptrdiff_t)at + v->offsets[k];
                if (occupancy[q] && part[q] < 0) {
                    part[q] = parts;
                    queue[tail++] = (uint32_t)q;
                }
            }
        }
        if (tail > best) {
            best = tail;
            best_seed = seed;
        }
        parts++;
    }
    int32_t chosen = best ? part[best_seed] : -1;
    for (size_t i = 0; i < n; i++)
        keep[i] = part[i] == chosen && chosen >= 0;
    free(part);
    *out_size = best;
    return MF_OK;
}

static mf_status measure_depth(mf__autorig_volume *v, mf_error *err)
{
    size_t n = mf_grid_voxel_count(&v->grid);
    uint8_t *outside = malloc(n);
    if (!outside)
        return mf__error_set(err, MF_ERROR_NOMEM, "automatic rig: out of memory for the depth field");
    for (size_t i = 0; i < n; i++)
        outside[i] = !v->inside[i];
    mf_status s = mf_distance_compute_euclidean(outside, v->grid.dims, v->depth, err);
    free(outside);
    return s;
}

mf_status mf__autorig_volume_build(const mf_mesh *mesh, int resolution, mf__autorig_volume *v, mf_error *err)
{
    memset(v, 0, sizeof *v);
    mf_volume *solid = NULL;
    mf_status s = place_grid(mesh, resolution, &v->grid, err);
    if (s != MF_OK)
        return s;
    s = mf_volume_build(mesh, &v->grid, NULL, &solid, err);
    if (s != MF_OK)
        return s;
    size_t n = mf_grid_voxel_count(&v->grid);
    neighbour_steps(v->grid.dims, v->offsets, v->lengths, v->delta);
    v->inside = malloc(n);
    v->depth = malloc(n * sizeof *v->depth);
    v->voxels = malloc(n * sizeof *v->voxels);
    if (!v->inside || !v->depth || !v->voxels) {
        s = mf__error_set(err, MF_ERROR_NOMEM, "automatic rig: out of memory for a %d x %d x %d volume",
                          v->grid.dims[0], v->grid.dims[1], v->grid.dims[2]);
        goto cleanup;
    }
    s = keep_largest_part(v, solid->occupancy, v->inside, v->voxels, &v->count, err);
    if (s != MF_OK)
        goto cleanup;
    if (v->count == 0) {
        s = mf__error_set(err, MF_ERROR_INVALID, "the mesh encloses no volume: no body to rig");
        goto cleanup;
    }
    size_t listed = 0;
    for (size_t i = 0; i < n; i++)
        if (v->inside[i])
            v->voxels[listed++] = (uint32_t)i;
    s = measure_depth(v, err);
cleanup:
    mf_volume_free(solid);
    if (s != MF_OK)
        mf__autorig_volume_free(v);
    return s;
}

void mf__autorig_voxel_point(const mf__autorig_volume *v, uint32_t index, double out[3])
{
    uint32_t nx = (uint32_t)v->grid.dims[0], ny = (uint32_t)v->grid.dims[1];
    out[0] = (double)(index % nx);
    out[1] = (double)((index / nx) % ny);
    out[2] = (double)(index / (nx * ny));
}

/* ---------------------------------------------------------------- Dijkstra */

typedef struct heap_item {
    float key;
    uint32_t index;
} heap_item;

typedef struct heap {
    heap_item *items;
    size_t count, capacity;
} heap;

static int item_before(const heap_item *a, const heap_item *b)
{
    return a->key < b->key || (a->key == b->key && a->index < b->index);
}

static int heap_push(heap *h, float key, uint32_t index)
{
    if (h->count == h->capacity) {
        size_t capacity = h->capacity ? 2 * h->capacity : 4096;
        heap_item *items = realloc(h->items, capacity * sizeof *items);
        if (!items)
            return 0;
        h->items = items;
        h->capacity = capacity;
    }
    size_t i = h->count++;
    h->items[i] = (heap_item){key, index};
    while (i > 0) {
        size_t parent = (i - 1) / 2;
        if (!item_before(&h->items[i], &h->items[parent]))
            break;
        heap_item t = h->items[i];
        h->items[i] = h->items[parent];
        h->items[parent] = t;
        i = parent;
    }
    return 1;
}

static heap_item heap_pop(heap *h)
{
    heap_item top = h->items[0];
    h->items[0] = h->items[--h->count];
    size_t i = 0;
    for (;;) {
        size_t l = 2 * i + 1, r = l + 1, m = i;
        if (l < h->count && item_before(&h->items[l], &h->items[m]))
            m = l;
        if (r < h->count && item_before(&h->items[r], &h->items[m]))
            m = r;
        if (m == i)
            break;
        heap_item t = h->items[i];
        h->items[i] = h->items[m];
        h->items[m] = t;
        i = m;
    }
    return top;
}

static float step_cost(const mf__autorig_volume *v, uint32_t to, int k, int centred)
{
    if (!centred)
        return v->lengths[k];
    float d = v->depth[to];
    return v->lengths[k] / (d * d);
}

/* Shortest paths from seed through the body: dist must hold the current
 * distances (FLT_MAX where unknown; the caller sets it once), and is only
 * lowered, so calling again from another seed gives the distance to the
 * nearer seed. parent: NULL, or receives each voxel's predecessor (-1 at
 * a seed). */
mf_status mf__autorig_paths(const mf__autorig_volume *v, uint32_t seed, int centred, float *dist, int32_t *parent,
                            mf_error *err)
{
    heap h = {0};
    mf_status s = MF_OK;
    dist[seed] = 0;
    if (parent)
        parent[seed] = -1;
    if (!heap_push(&h, 0, seed))
        goto nomem;
    while (h.count) {
        heap_item at = heap_pop(&h);
        if (at.key > dist[at.index])
            continue;
        for (int k = 0; k < 26; k++) {
            uint32_t q = (uint32_t)((ptrdiff_t)at.index + v->offsets[k]);
            if (!v->inside[q])
                continue;
            float d = at.key + step_cost(v, q, k, centred);
            if (d < dist[q]) {
                dist[q] = d;
                if (parent)
                    parent[q] = (int32_t)at.index;
                if (!heap_push(&h, d, q))
                    goto nomem;
            }
        }
    }
    goto done;
nomem:
    s = mf__error_set(err, MF_ERROR_NOMEM, "automatic rig: out of memory for the shortest paths");
done:
    free(h.items);
    return s;
}
