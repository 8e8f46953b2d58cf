/* Bucket grid for exact nearest-point queries (see point_buckets.h): points
 * sorted into cubic cells by a stable counting sort; a query visits shells
 * of cells around its own and stops once no unvisited cell can hold a
 * closer point. Ties go to the lowest point index, whatever the cell size or
 * the order of the visits, so every caller's answer depends on the points
 * alone. */
#include <assert.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "base/point_buckets.h"

/* About this many points per occupied cell (labelled grids). */
#define POINTS_PER_CELL 8.0
#define MAX_LABELLED_CELLS ((size_t)1 << 24)

void mf__point_buckets_free(mf__point_buckets *grid)
{
    if (!grid)
        return;
    free(grid->start);
    free(grid->order);
    free(grid->fill);
    free(grid->cell_labels);
    memset(grid, 0, sizeof *grid);
}

static int32_t cell_coordinate(const mf__point_buckets *grid, double coordinate, int axis)
{
    double c = floor((coordinate - grid->origin[axis]) / grid->cell_size);
    if (!(c >= 0))
        return 0;
    if (c >= grid->cells[axis])
        return grid->cells[axis] - 1;
    return (int32_t)c;
}

static size_t cell_index(const mf__point_buckets *grid, int32_t x, int32_t y, int32_t z)
{
    return mf__voxel_index(grid->cells, (size_t)x, (size_t)y, (size_t)z);
}

static size_t cell_of_point(const mf__point_buckets *grid, const double p[3])
{
    return cell_index(grid, cell_coordinate(grid, p[0], 0), cell_coordinate(grid, p[1], 1),
                      cell_coordinate(grid, p[2], 2));
}

static size_t cell_total(const mf__point_buckets *grid)
{
    return (size_t)grid->cells[0] * (size_t)grid->cells[1] * (size_t)grid->cells[2];
}

static mf_status reserve(mf__point_buckets *grid, size_t cell_count, size_t count, mf_error *err)
{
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
        mf__point_buckets_free(grid);
        return mf__error_set(err, MF_ERROR_NOMEM, "point grid: out of memory for %zu points", count);
    }
    return MF_OK;
}

/* Sorts the points into the cells already laid out (origin, cells, cell_size). */
static mf_status fill_cells(mf__point_buckets *grid, const double *points, size_t count, mf_error *err)
{
    size_t cell_count = cell_total(grid);
    mf_status status = reserve(grid, cell_count, count, err);
    if (status != MF_OK)
        return status;
    grid->points = points;
    grid->count = count;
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

mf_status mf__point_buckets_build(mf__point_buckets *grid, const int32_t dims[3], double cell_size,
                               const double *points, size_t count, mf_error *err)
{
    assert(grid && dims && cell_size > 0 && (points || count == 0));
    if (count >= UINT32_MAX)
        return mf__error_set(err, MF_ERROR_LIMIT, "point grid: %zu points are too many", count);
    for (int a = 0; a < 3; a++) {
        grid->origin[a] = -0.5;
        grid->cells[a] = (int32_t)ceil((double)dims[a] / cell_size);
        if (grid->cells[a] < 1)
            grid->cells[a] = 1;
    }
    grid->cell_size = cell_size;
    grid->labels = NULL;
    return fill_cells(grid, points, count, err);
}

/* Cells of edge `cell` over the box from lo to hi, at most MAX_LABELLED_CELLS. */
static void set_cells(mf__point_buckets *grid, const double lo[3], const double hi[3], double cell)
{
    for (;;) {
        size_t cells = 1;
        for (int a = 0; a < 3; a++) {
            grid->cells[a] = (int32_t)floor((hi[a] - lo[a]) / cell) + 1;
            cells *= (size_t)grid->cells[a];
        }
        if (cells <= MAX_LABELLED_CELLS)
            break;
        cell *= 1.5;
    }
    grid->cell_size = cell;
    memcpy(grid->origin, lo, sizeof grid->origin);
}

static size_t occupied_cells(const mf__point_buckets *grid)
{
    size_t occupied = 0, cells = cell_total(grid);
    for (size_t c = 0; c < cells; c++)
        occupied += grid->start[c + 1] > grid->start[c];
    return occupied;
}

static mf_status mark_cell_labels(mf__point_buckets *grid, const uint8_t *labels, mf_error *err)
{
    size_t cells = cell_total(grid);
    if (cells > grid->label_capacity) {
        free(grid->cell_labels);
        grid->cell_labels = malloc(cells * sizeof *grid->cell_labels);
        grid->label_capacity = grid->cell_labels ? cells : 0;
        if (!grid->cell_labels) {
            mf__point_buckets_free(grid);
            return mf__error_set(err, MF_ERROR_NOMEM, "point grid: out of memory for %zu cells", cells);
        }
    }
    for (size_t c = 0; c < cells; c++) {
        uint16_t bits = 0;
        for (uint32_t k = grid->start[c]; k < grid->start[c + 1]; k++)
            bits |= (uint16_t)(1u << labels[grid->order[k]]);
        grid->cell_labels[c] = bits;
    }
    grid->labels = labels;
    return MF_OK;
}

/* The cell size: first from the box as if the points filled it, then,
 * since a body fills a small part of its box (arms out, legs apart), once
 * more from the points per occupied cell actually found. */
mf_status mf__point_buckets_build_labelled(mf__point_buckets *grid, const double *points, const uint8_t *labels,
                                        size_t count, mf_error *err)
{
    assert(grid && points && labels && count > 0);
    if (count >= UINT32_MAX)
        return mf__error_set(err, MF_ERROR_LIMIT, "point grid: %zu points are too many", count);
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < count; i++) {
        for (int a = 0; a < 3; a++) {
            lo[a] = fmin(lo[a], points[3 * i + a]);
            hi[a] = fmax(hi[a], points[3 * i + a]);
        }
    }
    double longest = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
    if (!(longest > 0))
        longest = 1.0;
    double volume = 1;
    for (int a = 0; a < 3; a++)
        volume *= fmax(hi[a] - lo[a], longest * 1e-3);
    set_cells(grid, lo, hi, cbrt(POINTS_PER_CELL * volume / (double)count));
    mf_status status = fill_cells(grid, points, count, err);
    if (status != MF_OK)
        return status;
    double per_cell = (double)count / (double)occupied_cells(grid);
    if (per_cell > 2 * POINTS_PER_CELL) {
        set_cells(grid, lo, hi, grid->cell_size * cbrt(POINTS_PER_CELL / per_cell));
        if ((status = fill_cells(grid, points, count, err)) != MF_OK)
            return status;
    }
    return mark_cell_labels(grid, labels, err);
}

static void visit_cell(const mf__point_buckets *grid, size_t cell, const double p[3], uint32_t label_mask,
                       double *best, size_t *best_index)
{
    if (grid->labels && !(grid->cell_labels[cell] & label_mask))
        return;
    for (uint32_t k = grid->start[cell]; k < grid->start[cell + 1]; k++) {
        size_t i = grid->order[k];
        if (grid->labels && !(label_mask & (1u << grid->labels[i])))
            continue;
        const double *q = grid->points + 3 * i;
        double dx = q[0] - p[0], dy = q[1] - p[1], dz = q[2] - p[2];
        double d2 = dx * dx + dy * dy + dz * dz;
        if (d2 < *best || (d2 == *best && i < *best_index)) {
            *best = d2;
            *best_index = i;
        }
    }
}

/* How far p lies inside its own cell: every cell of ring r + 1 is at least
 * r * cell_size + margin away (zero on a clamped axis). */
static double home_margin(const mf__point_buckets *grid, const double p[3], const int32_t home[3])
{
    double margin = grid->cell_size;
    for (int a = 0; a < 3; a++) {
        double lo = home[a] * grid->cell_size + grid->origin[a], hi = lo + grid->cell_size;
        double inside = p[a] - lo < hi - p[a] ? p[a] - lo : hi - p[a];
        inside = inside > 0 ? inside : 0;
        margin = inside < margin ? inside : margin;
    }
    return margin;
}

/* Visits the cells of one ring (the shell at Chebyshev distance ring) around home. */
static void visit_ring(const mf__point_buckets *grid, const int32_t home[3], int32_t ring, const double p[3],
                       uint32_t label_mask, double *best, size_t *best_index)
{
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
                    visit_cell(grid, cell_index(grid, x, y, z), p, label_mask, best, best_index);
            }
        }
    }
}

static size_t nearest(const mf__point_buckets *grid, const double p[3], uint32_t label_mask, double max_distance,
                      double *out_distance2)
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
    double margin = home_margin(grid, p, home);
    double best = DBL_MAX;
    size_t best_index = SIZE_MAX;
    for (int32_t ring = 0; ring <= max_ring; ring++) {
        visit_ring(grid, home, ring, p, label_mask, &best, &best_index);
        /* Every cell of the next ring is at least ring cells away from p's
         * own along some axis (a p outside the grid, clamped into a border
         * cell, is only farther), so nothing closer remains. */
        double reach = (double)ring * grid->cell_size + margin;
        if (best_index != SIZE_MAX && best <= reach * reach)
            break;
        if (reach > max_distance)
            break;
    }
    if (best_index != SIZE_MAX && best > max_distance * max_distance)
        best_index = SIZE_MAX;
    if (out_distance2)
        *out_distance2 = best;
    return best_index;
}

size_t mf__point_buckets_nearest(const mf__point_buckets *grid, const double p[3], double *out_distance2)
{
    return nearest(grid, p, UINT32_MAX, INFINITY, out_distance2);
}

size_t mf__point_buckets_nearest_labelled(const mf__point_buckets *grid, const double p[3], uint32_t label_mask,
                                       double max_distance, double *out_distance2)
{
    assert(grid->labels);
    return nearest(grid, p, label_mask, max_distance, out_distance2);
}
