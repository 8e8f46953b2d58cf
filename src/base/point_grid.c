/* Bucket grid for nearest-point queries (see point_grid.h): points sorted
 * into cubic cells by a counting sort; a query visits shells of cells around
 * its own and stops once no unvisited cell can hold a closer point. */
#include <assert.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "base/point_grid.h"

void mf__point_grid_free(mf__point_grid *grid)
{
    if (!grid)
        return;
    free(grid->start);
    free(grid->order);
    free(grid->fill);
    memset(grid, 0, sizeof *grid);
}

static int32_t cell_coordinate(const mf__point_grid *grid, double coordinate, int axis)
{
    double c = floor((coordinate + 0.5) / grid->cell_size);
    if (!(c >= 0))
        return 0;
    if (c >= grid->cells[axis])
        return grid->cells[axis] - 1;
    return (int32_t)c;
}

static size_t cell_index(const mf__point_grid *grid, int32_t x, int32_t y, int32_t z)
{
    return mf__voxel_index(grid->cells, (size_t)x, (size_t)y, (size_t)z);
}

static size_t cell_of_point(const mf__point_grid *grid, const double p[3])
{
    return cell_index(grid, cell_coordinate(grid, p[0], 0), cell_coordinate(grid, p[1], 1),
                      cell_coordinate(grid, p[2], 2));
}

mf_status mf__point_grid_build(mf__point_grid *grid, const int32_t dims[3], double cell_size,
                               const double *points, size_t count, mf_error *err)
{
    assert(grid && dims && cell_size > 0 && (points || count == 0));
    if (count >= UINT32_MAX)
        return mf__error_set(err, MF_ERROR_LIMIT, "point grid: %zu points are too many", count);
    size_t cell_count = 1;
    for (int a = 0; a < 3; a++) {
        grid->cells[a] = (int32_t)ceil((double)dims[a] / cell_size);
        if (grid->cells[a] < 1)
            grid->cells[a] = 1;
        cell_count *= (size_t)grid->cells[a];
    }
    grid->cell_size = cell_size;
    grid->points = points;
    grid->count = count;
    if (cell_count + 1 > grid->cell_capacity) {
        free(grid->start);
        free(grid->fill);
        grid->start = malloc((cell_count + 1) * sizeof *grid->start);
        grid->fill = malloc((cell_count + 1) * sizeof *grid->fill);
        grid->cell_capacity = grid->start && grid->fill ? cell_count + 1 : 0;
    }
    if (count + 1 > grid->point_capacity) {
        free(grid->order);
        grid->order = malloc((count + 1) * sizeof *grid->order);
        grid->point_capacity = grid->order ? count + 1 : 0;
    }
    if (!grid->cell_capacity || !grid->point_capacity) {
        mf__point_grid_free(grid);
        return mf__error_set(err, MF_ERROR_NOMEM, "point grid: out of memory for %zu points", count);
    }
    memset(grid->start, 0, (cell_count + 1) * sizeof *grid->start);
    for (size_t i = 0; i < count; i++)
        grid->start[cell_of_point(grid, points + 3 * i) + 1]++;
    for (size_t c = 0; c < cell_count; c++)
        grid->start[c + 1] += grid->start[c];
    memcpy(grid->fill, grid->start, (cell_count + 1) * sizeof *grid->fill);
    for (size_t i = 0; i < count; i++)
        grid->order[grid->fill[cell_of_point(grid, points + 3 * i)]++] = (uint32_t)i;
    return MF_OK;
}

static void visit_cell(const mf__point_grid *grid, size_t cell, const double p[3], double *best,
                       size_t *best_index)
{
    for (uint32_t k = grid->start[cell]; k < grid->start[cell + 1]; k++) {
        size_t i = grid->order[k];
        const double *q = grid->points + 3 * i;
        double dx = q[0] - p[0], dy = q[1] - p[1], dz = q[2] - p[2];
        double d2 = dx * dx + dy * dy + dz * dz;
        if (d2 < *best || (d2 == *best && i < *best_index)) {
            *best = d2;
            *best_index = i;
        }
    }
}

size_t mf__point_grid_nearest(const mf__point_grid *grid, const double p[3], double *out_distance2)
{
    assert(grid && p);
    int32_t home[3];
    for (int a = 0; a < 3; a++)
        home[a] = cell_coordinate(grid, p[a], a);
    int32_t max_ring = grid->cells[0];
    if (grid->cells[1] > max_ring)
        max_ring = grid->cells[1];
    if (grid->cells[2] > max_ring)
        max_ring = grid->cells[2];
    /* How far p lies inside its own cell: every cell of ring r + 1 is at
     * least ring * cell_size + margin away (zero on a clamped axis). */
    double margin = grid->cell_size;
    for (int a = 0; a < 3; a++) {
        double lo = home[a] * grid->cell_size - 0.5, hi = lo + grid->cell_size;
        double inside = p[a] - lo < hi - p[a] ? p[a] - lo : hi - p[a];
        inside = inside > 0 ? inside : 0;
        margin = inside < margin ? inside : margin;
    }
    double best = DBL_MAX;
    size_t best_index = SIZE_MAX;
    for (int32_t ring = 0; ring <= max_ring; ring++) {
        for (int32_t dz = -ring; dz <= ring; dz++) {
            int32_t z = home[2] + dz;
            if (z < 0 || z >= grid->cells[2])
                continue;
            for (int32_t dy = -ring; dy <= ring; dy++) {
                int32_t y = home[1] + dy;
                if (y < 0 || y >= grid->cells[1])
                    continue;
                int whole_row = ring == 0 || abs(dz) == ring || abs(dy) == ring;
                int32_t stride = whole_row ? 1 : 2 * ring;
                for (int32_t dx = -ring; dx <= ring; dx += stride) {
                    int32_t x = home[0] + dx;
                    if (x >= 0 && x < grid->cells[0])
                        visit_cell(grid, cell_index(grid, x, y, z), p, &best, &best_index);
                }
            }
        }
        /* Every cell of the next ring is at least ring cells away from p's
         * own along some axis (a p outside the grid, clamped into a border
         * cell, is only farther), so nothing closer remains. */
        double reach = (double)ring * grid->cell_size + margin;
        if (best_index != SIZE_MAX && best <= reach * reach)
            break;
    }
    if (out_distance2)
        *out_distance2 = best;
    return best_index;
}
