/* Vertex binding (Xu, Yamasaki and Aizawa, section 4): every vertex of mesh
 * t1 takes the segment of its nearest reference point (the reference body
 * deformed to t1), found through a uniform grid of the points.
 *
 * Joint blending (beyond the paper): a vertex near the boundary between its
 * segment and an adjacent one also records that partner segment and a
 * smoothstep weight that reaches 1/2 on the boundary, which interpolate.c
 * blends with dual quaternions, so triangles across a joint neither tear
 * nor fold. */
#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "base/mathx.h"

/* ------------------------------------------------ nearest reference point */

/* Reference points bucketed in a uniform grid (compressed rows: the points
 * of cell c are sorted[cell_start[c] .. cell_start[c + 1])). */
typedef struct point_buckets {
    double origin[3];
    double cell_size;
    int32_t dims[3];
    uint32_t *cell_start;
    uint16_t *cell_labels; /* per cell: bit s set when it holds a point of segment s */
    double *points; /* 3 per point, in cell order */
    uint8_t *labels;
} point_buckets;

static void point_buckets_release(point_buckets *grid)
{
    free(grid->cell_start);
    free(grid->cell_labels);
    free(grid->points);
    free(grid->labels);
    memset(grid, 0, sizeof *grid);
}

/* About this many points per occupied cell. */
#define POINTS_PER_CELL 8.0
#define MAX_GRID_CELLS ((size_t)1 << 24)

/* Cells of edge `cell` over the box from lo, at most MAX_GRID_CELLS of them. */
static void set_cells(point_buckets *grid, const double lo[3], const double hi[3], double cell)
{
    for (;;) {
        size_t cells = 1;
        for (int a = 0; a < 3; a++) {
            grid->dims[a] = (int32_t)floor((hi[a] - lo[a]) / cell) + 1;
            cells *= (size_t)grid->dims[a];
        }
        if (cells <= MAX_GRID_CELLS)
            break;
        cell *= 1.5;
    }
    grid->cell_size = cell;
    memcpy(grid->origin, lo, sizeof grid->origin);
}

static size_t cell_total(const point_buckets *grid)
{
    return (size_t)grid->dims[0] * (size_t)grid->dims[1] * (size_t)grid->dims[2];
}

static int32_t cell_coordinate(const point_buckets *grid, const double p[3], int axis)
{
    double c = floor((p[axis] - grid->origin[axis]) / grid->cell_size);
    if (c < 0)
        return 0;
    if (c > grid->dims[axis] - 1)
        return grid->dims[axis] - 1;
    return (int32_t)c;
}

static size_t cell_index(const point_buckets *grid, int32_t x, int32_t y, int32_t z)
{
    return (size_t)x + (size_t)grid->dims[0] * ((size_t)y + (size_t)grid->dims[1] * (size_t)z);
}

/* Counts the points of every cell into cell_start[c + 1] (cell_start zeroed,
 * cells + 1 entries) and records each point's cell; returns the number of
 * occupied cells. */
static size_t count_cells(point_buckets *grid, const double *points, size_t count, uint32_t *cell_of)
{
    size_t occupied = 0;
    for (size_t i = 0; i < count; i++) {
        const double *p = points + 3 * i;
        size_t c = cell_index(grid, cell_coordinate(grid, p, 0), cell_coordinate(grid, p, 1),
                              cell_coordinate(grid, p, 2));
        cell_of[i] = (uint32_t)c;
        occupied += grid->cell_start[c + 1]++ == 0;
    }
    return occupied;
}

static mf_status grid_out_of_memory(point_buckets *grid, uint32_t *cell_of, size_t count, mf_error *err)
{
    free(cell_of);
    point_buckets_release(grid);
    return mf__error_set(err, MF_ERROR_NOMEM, "out of memory for a grid of %zu reference points", count);
}

/* The cell size: first from the box as if the points filled it, then,
 * since a body fills a small part of its box (arms out, legs apart), once
 * more from the points per occupied cell actually found. */
static mf_status point_buckets_build(point_buckets *grid, const double *points, const uint8_t *labels,
                                  size_t count, mf_error *err)
{
    memset(grid, 0, sizeof *grid);
    if (count > UINT32_MAX)
        return mf__error_set(err, MF_ERROR_LIMIT, "too many reference points (%zu)", count);
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < count; i++) {
        for (int a = 0; a < 3; a++) {
            double v = points[3 * i + a];
            if (!isfinite(v))
                return mf__error_set(err, MF_ERROR_INVALID, "reference point %zu is not finite", i);
            lo[a] = fmin(lo[a], v);
            hi[a] = fmax(hi[a], v);
        }
    }
    double longest = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
    if (!(longest > 0))
        longest = 1.0;
    double volume = 1;
    for (int a = 0; a < 3; a++)
        volume *= fmax(hi[a] - lo[a], longest * 1e-3);
    set_cells(grid, lo, hi, cbrt(POINTS_PER_CELL * volume / (double)count));
    uint32_t *cell_of = malloc(count * sizeof *cell_of);
    grid->cell_start = calloc(cell_total(grid) + 1, sizeof *grid->cell_start);
    if (!cell_of || !grid->cell_start)
        return grid_out_of_memory(grid, cell_of, count, err);
    size_t occupied = count_cells(grid, points, count, cell_of);
    double per_cell = (double)count / (double)occupied;
    if (per_cell > 2 * POINTS_PER_CELL) {
        free(grid->cell_start);
        set_cells(grid, lo, hi, grid->cell_size * cbrt(POINTS_PER_CELL / per_cell));
        grid->cell_start = calloc(cell_total(grid) + 1, sizeof *grid->cell_start);
        if (!grid->cell_start)
            return grid_out_of_memory(grid, cell_of, count, err);
        count_cells(grid, points, count, cell_of);
    }
    size_t cells = cell_total(grid);
    for (size_t c = 0; c < cells; c++)
        grid->cell_start[c + 1] += grid->cell_start[c];
    /* Counting sort, stable, so the search order and ties are deterministic. */
    uint32_t *fill = malloc(cells * sizeof *fill);
    grid->points = malloc(3 * count * sizeof *grid->points);
    grid->labels = malloc(count);
    grid->cell_labels = calloc(cells, sizeof *grid->cell_labels);
    if (!fill || !grid->points || !grid->labels || !grid->cell_labels) {
        free(fill);
        return grid_out_of_memory(grid, cell_of, count, err);
    }
    memcpy(fill, grid->cell_start, cells * sizeof *fill);
    for (size_t i = 0; i < count; i++) {
        uint32_t slot = fill[cell_of[i]]++;
        memcpy(grid->points + 3 * (size_t)slot, points + 3 * i, 3 * sizeof(double));
        grid->labels[slot] = labels[i];
        grid->cell_labels[cell_of[i]] |= (uint16_t)(1u << labels[i]);
    }
    free(fill);
    free(cell_of);
    return MF_OK;
}

typedef struct nearest_hit {
    int found;
    uint8_t label;
    double distance_squared;
} nearest_hit;

static void scan_cell(const point_buckets *grid, size_t cell, const double q[3], uint32_t label_mask,
                      nearest_hit *best)
{
    if (!(grid->cell_labels[cell] & label_mask))
        return;
    for (uint32_t i = grid->cell_start[cell]; i < grid->cell_start[cell + 1]; i++) {
        if (!(label_mask & (1u << grid->labels[i])))
            continue;
        const double *p = grid->points + 3 * (size_t)i;
        double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
        double d2 = dx * dx + dy * dy + dz * dz;
        if (!best->found || d2 < best->distance_squared) {
            best->found = 1;
            best->distance_squared = d2;
            best->label = grid->labels[i];
        }
    }
}

/* How far from q the nearest point outside the searched box of cells
 * [centre - r, centre + r] can be: the distance to the box's nearest face,
 * leaving out faces at the grid's border (nothing lies beyond them);
 * INFINITY once the box covers the whole grid. */
static double unsearched_distance(const point_buckets *grid, const double q[3], const int32_t centre[3], int32_t r)
{
    double bound = INFINITY;
    for (int a = 0; a < 3; a++) {
        if (centre[a] - r > 0)
            bound = fmin(bound, q[a] - (grid->origin[a] + (double)(centre[a] - r) * grid->cell_size));
        if (centre[a] + r < grid->dims[a] - 1)
            bound = fmin(bound, grid->origin[a] + (double)(centre[a] + r + 1) * grid->cell_size - q[a]);
    }
    return bound;
}

/* Nearest point whose label is in label_mask and no farther than max_distance
 * (INFINITY: no limit): rings of cells around the query's cell, until no
 * point outside the searched box can be closer than the best one found. */
static nearest_hit point_buckets_nearest(const point_buckets *grid, const double q[3], uint32_t label_mask,
                                      double max_distance)
{
    nearest_hit best = {0, 0, INFINITY};
    int32_t centre[3];
    for (int a = 0; a < 3; a++)
        centre[a] = cell_coordinate(grid, q, a);
    for (int32_t r = 0;; r++) {
        int32_t lo[3], hi[3];
        for (int a = 0; a < 3; a++) {
            lo[a] = centre[a] - r < 0 ? 0 : centre[a] - r;
            hi[a] = centre[a] + r > grid->dims[a] - 1 ? grid->dims[a] - 1 : centre[a] + r;
        }
        for (int32_t z = lo[2]; z <= hi[2]; z++) {
            int z_edge = z == centre[2] - r || z == centre[2] + r;
            for (int32_t y = lo[1]; y <= hi[1]; y++) {
                int y_edge = y == centre[1] - r || y == centre[1] + r;
                if (z_edge || y_edge) {
                    for (int32_t x = lo[0]; x <= hi[0]; x++)
                        scan_cell(grid, cell_index(grid, x, y, z), q, label_mask, &best);
                } else {
                    /* Inside the ring's shell only the two x faces are new. */
                    if (centre[0] - r >= 0)
                        scan_cell(grid, cell_index(grid, centre[0] - r, y, z), q, label_mask, &best);
                    if (r > 0 && centre[0] + r <= grid->dims[0] - 1)
                        scan_cell(grid, cell_index(grid, centre[0] + r, y, z), q, label_mask, &best);
                }
            }
        }
        double reach = unsearched_distance(grid, q, centre, r);
        if (reach == INFINITY || reach > max_distance)
            break;
        if (best.found && best.distance_squared <= reach * reach)
            break;
    }
    if (best.found && best.distance_squared > max_distance * max_distance)
        best.found = 0;
    return best;
}

/* ------------------------------------------------------------- binding */

/* Segments that share a joint with a segment: its parent and its children. */
static uint32_t adjacent_mask(int segment)
{
    uint32_t mask = 0;
    int parent = mf_segment_parent(segment);
    if (parent >= 0)
        mask |= 1u << parent;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        if (mf_segment_parent(s) == segment)
            mask |= 1u << s;
    }
    return mask;
}

static double smoothstep(double t)
{
    if (t <= 0)
        return 0;
    if (t >= 1)
        return 1;
    return t * t * (3 - 2 * t);
}

void mf_binding_free(mf_binding *binding)
{
    if (!binding)
        return;
    free(binding->segments);
    free(binding->partners);
    free(binding->partner_weights);
    free(binding);
}

static mf_status binding_allocate(uint32_t vertex_count, mf_binding **out_binding, mf_error *err)
{
    mf_binding *binding = calloc(1, sizeof *binding);
    if (binding) {
        binding->vertex_count = vertex_count;
        binding->segments = malloc((size_t)vertex_count + 1);
        binding->partners = malloc((size_t)vertex_count + 1);
        binding->partner_weights = malloc(((size_t)vertex_count + 1) * sizeof(float));
    }
    if (!binding || !binding->segments || !binding->partners || !binding->partner_weights) {
        mf_binding_free(binding);
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory binding %u vertices", vertex_count);
    }
    *out_binding = binding;
    return MF_OK;
}

/* The boundary between two labelled solids, seen from a point on the side of
 * segment a: its distance to b's points minus its distance to a's points. For
 * dense point sets such as voxels this is the distance to the boundary (the
 * nearest a point lies under the vertex, the nearest b point across the
 * boundary), and it is 0 on the boundary from either side, so the weights of
 * the two sides meet at 1/2 there. */
static void bind_vertex(const point_buckets *grid, const double q[3], double blend_width, uint8_t *out_segment,
                        uint8_t *out_partner, float *out_weight)
{
    nearest_hit own = point_buckets_nearest(grid, q, 0xFFFFFFFFu, INFINITY);
    assert(own.found);
    *out_segment = own.label;
    *out_partner = own.label;
    *out_weight = 0;
    if (!(blend_width > 0))
        return;
    double own_distance = sqrt(own.distance_squared);
    nearest_hit other = point_buckets_nearest(grid, q, adjacent_mask(own.label), own_distance + blend_width);
    if (!other.found)
        return;
    double to_boundary = sqrt(other.distance_squared) - own_distance;
    if (to_boundary >= blend_width)
        return;
    *out_partner = other.label;
    *out_weight = (float)(0.5 * (1.0 - smoothstep(to_boundary / blend_width)));
}

void mf_binding_options_default(mf_binding_options *out_options)
{
    memset(out_options, 0, sizeof *out_options);
    out_options->blend_width = 0.0; /* hard assignment, the paper's */
}

mf_status mf_binding_compute(const mf_mesh *mesh, const double *points, const uint8_t *labels,
                             size_t point_count, const mf_binding_options *options,
                             mf_binding **out_binding, mf_error *err)
{
    assert(mesh && out_binding && (point_count == 0 || (points && labels)));
    *out_binding = NULL;
    mf_binding_options defaults;
    if (!options) {
        mf_binding_options_default(&defaults);
        options = &defaults;
    }
    double blend_width = options->blend_width;
    if (point_count == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "no reference points to bind the mesh to");
    if (!(blend_width >= 0) || !isfinite(blend_width))
        return mf__error_set(err, MF_ERROR_INVALID, "blend width must be finite and >= 0, not %g", blend_width);
    for (size_t i = 0; i < point_count; i++) {
        if (labels[i] >= MF_SEGMENT_COUNT)
            return mf__error_set(err, MF_ERROR_INVALID, "reference point %zu has segment %u (expected 0..%d)", i,
                                 labels[i], MF_SEGMENT_COUNT - 1);
    }
    point_buckets grid;
    mf_status status = point_buckets_build(&grid, points, labels, point_count, err);
    if (status != MF_OK)
        return status;
    mf_binding *binding = NULL;
    status = binding_allocate(mesh->vertex_count, &binding, err);
    if (status != MF_OK) {
        point_buckets_release(&grid);
        return status;
    }
    const long long vertex_count = (long long)mesh->vertex_count;
    /* Small meshes bind faster than a team of threads starts. */
#pragma omp parallel for schedule(dynamic, 256) if (vertex_count > 2048)
    for (long long v = 0; v < vertex_count; v++) {
        const float *p = mesh->positions + 3 * v;
        const double q[3] = {p[0], p[1], p[2]};
        bind_vertex(&grid, q, blend_width, &binding->segments[v], &binding->partners[v],
                    &binding->partner_weights[v]);
    }
    point_buckets_release(&grid);
    *out_binding = binding;
    return MF_OK;
}
