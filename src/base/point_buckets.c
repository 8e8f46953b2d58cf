/* Bucket index for nearest-point queries (see point_buckets.h): points sorted
 * into cubic cells by a counting sort; a query visits shells of cells around
 * its own and stops once no unvisited cell can hold a closer point. */
#include <assert.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "base/point_buckets.h"

void mf__point_buckets_free(mf__point_buckets *buckets)
{
    if (!buckets)
        return;
    free(buckets->start);
    free(buckets->order);
    free(buckets->fill);
    memset(buckets, 0, sizeof *buckets);
}

static int32_t cell_coordinate(const mf__point_buckets *buckets, double coordinate, int axis)
{
    double c = floor((coordinate + 0.5) / buckets->cell_size);
    if (!(c >= 0))
        return 0;
    if (c >= buckets->cells[axis])
        return buckets->cells[axis] - 1;
    return (int32_t)c;
}

static size_t cell_index(const mf__point_buckets *buckets, int32_t x, int32_t y, int32_t z)
{
    return (size_t)x + (size_t)buckets->cells[0] * ((size_t)y + (size_t)buckets->cells[1] * (size_t)z);
}

static size_t cell_of_point(const mf__point_buckets *buckets, const double p[3])
{
    return cell_index(buckets, cell_coordinate(buckets, p[0], 0), cell_coordinate(buckets, p[1], 1),
                      cell_coordinate(buckets, p[2], 2));
}

mf_status mf__point_buckets_build(mf__point_buckets *buckets, const int32_t dims[3], double cell_size,
                               const double *points, size_t count, mf_error *err)
{
    assert(buckets && dims && cell_size > 0 && (points || count == 0));
    if (count >= UINT32_MAX)
        return mf__error_set(err, MF_ERROR_LIMIT, "point buckets: %zu points are too many", count);
    size_t cell_count = 1;
    for (int a = 0; a < 3; a++) {
        buckets->cells[a] = (int32_t)ceil((double)dims[a] / cell_size);
        if (buckets->cells[a] < 1)
            buckets->cells[a] = 1;
        cell_count *= (size_t)buckets->cells[a];
    }
    buckets->cell_size = cell_size;
    buckets->points = points;
    buckets->count = count;
    if (cell_count + 1 > buckets->cell_capacity) {
        free(buckets->start);
        free(buckets->fill);
        buckets->start = malloc((cell_count + 1) * sizeof *buckets->start);
        buckets->fill = malloc((cell_count + 1) * sizeof *buckets->fill);
        buckets->cell_capacity = buckets->start && buckets->fill ? cell_count + 1 : 0;
    }
    if (count + 1 > buckets->point_capacity) {
        free(buckets->order);
        buckets->order = malloc((count + 1) * sizeof *buckets->order);
        buckets->point_capacity = buckets->order ? count + 1 : 0;
    }
    if (!buckets->cell_capacity || !buckets->point_capacity) {
        mf__point_buckets_free(buckets);
        return mf__error_set(err, MF_ERROR_NOMEM, "point buckets: out of memory for %zu points", count);
    }
    memset(buckets->start, 0, (cell_count + 1) * sizeof *buckets->start);
    for (size_t i = 0; i < count; i++)
        buckets->start[cell_of_point(buckets, points + 3 * i) + 1]++;
    for (size_t c = 0; c < cell_count; c++)
        buckets->start[c + 1] += buckets->start[c];
    memcpy(buckets->fill, buckets->start, (cell_count + 1) * sizeof *buckets->fill);
    for (size_t i = 0; i < count; i++)
        buckets->order[buckets->fill[cell_of_point(buckets, points + 3 * i)]++] = (uint32_t)i;
    return MF_OK;
}

static void visit_cell(const mf__point_buckets *buckets, size_t cell, const double p[3], double *best,
                       size_t *best_index)
{
    for (uint32_t k = buckets->start[cell]; k < buckets->start[cell + 1]; k++) {
        size_t i = buckets->order[k];
        const double *q = buckets->points + 3 * i;
        double dx = q[0] - p[0], dy = q[1] - p[1], dz = q[2] - p[2];
        double d2 = dx * dx + dy * dy + dz * dz;
        if (d2 < *best || (d2 == *best && i < *best_index)) {
            *best = d2;
            *best_index = i;
        }
    }
}

size_t mf__point_buckets_nearest(const mf__point_buckets *buckets, const double p[3], double *out_distance2)
{
    assert(buckets && p);
    int32_t home[3];
    for (int a = 0; a < 3; a++)
        home[a] = cell_coordinate(buckets, p[a], a);
    int32_t max_ring = buckets->cells[0];
    if (buckets->cells[1] > max_ring)
        max_ring = buckets->cells[1];
    if (buckets->cells[2] > max_ring)
        max_ring = buckets->cells[2];
    /* How far p lies inside its own cell: every cell of ring r + 1 is at
     * least ring * cell_size + margin away (zero on a clamped axis). */
    double margin = buckets->cell_size;
    for (int a = 0; a < 3; a++) {
        double lo = home[a] * buckets->cell_size - 0.5, hi = lo + buckets->cell_size;
        double inside = p[a] - lo < hi - p[a] ? p[a] - lo : hi - p[a];
        inside = inside > 0 ? inside : 0;
        margin = inside < margin ? inside : margin;
    }
    double best = DBL_MAX;
    size_t best_index = SIZE_MAX;
    for (int32_t ring = 0; ring <= max_ring; ring++) {
        for (int32_t dz = -ring; dz <= ring; dz++) {
            int32_t z = home[2] + dz;
            if (z < 0 || z >= buckets->cells[2])
                continue;
            for (int32_t dy = -ring; dy <= ring; dy++) {
                int32_t y = home[1] + dy;
                if (y < 0 || y >= buckets->cells[1])
                    continue;
                int whole_row = ring == 0 || abs(dz) == ring || abs(dy) == ring;
                int32_t stride = whole_row ? 1 : 2 * ring;
                for (int32_t dx = -ring; dx <= ring; dx += stride) {
                    int32_t x = home[0] + dx;
                    if (x >= 0 && x < buckets->cells[0])
                        visit_cell(buckets, cell_index(buckets, x, y, z), p, &best, &best_index);
                }
            }
        }
        /* Every cell of the next ring is at least ring cells away from p's
         * own along some axis (a p outside the buckets, clamped into a border
         * cell, is only farther), so nothing closer remains. */
        double reach = (double)ring * buckets->cell_size + margin;
        if (best_index != SIZE_MAX && best <= reach * reach)
            break;
    }
    if (out_distance2)
        *out_distance2 = best;
    return best_index;
}
