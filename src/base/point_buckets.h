/* A bucket grid over points for exact nearest-point queries, the one used by
 * the first-frame segmentation, the tracker's per-frame assignment of surface
 * voxels to segments and re-anchoring (voxel coordinates), and the vertex
 * binding (mesh coordinates, labelled points). Internal to the library. */
#ifndef MF_POINT_BUCKETS_H
#define MF_POINT_BUCKETS_H

#include <stddef.h>
#include <stdint.h>

#include "midframe.h"

typedef struct mf__point_buckets {
    double origin[3];       /* the low corner of cell (0, 0, 0) */
    int32_t cells[3];       /* cell counts per axis */
    double cell_size;       /* cell edge */
    uint32_t *start;        /* cells + 1 prefix sums into order */
    uint32_t *order;        /* point indices grouped by cell, ascending within a cell */
    const double *points;   /* 3 * count coordinates, borrowed */
    const uint8_t *labels;  /* per point, borrowed, or NULL (mf__point_buckets_build_labelled only) */
    uint16_t *cell_labels;  /* per cell: bit l set when it holds a point labelled l (labels only) */
    size_t count;
    uint32_t *fill;         /* scratch for the counting sort */
    size_t cell_capacity, point_capacity, label_capacity;
} mf__point_buckets;

/* Buckets count points (3 doubles each, voxel coordinates, borrowed: they
 * must outlive the grid) over a volume of dims voxels (cells start at voxel
 * coordinate -0.5); points outside the volume go to its border cells.
 * cell_size: > 0, in voxels. grid: zeroed, or built before (its arrays are
 * reused). */
mf_status mf__point_buckets_build(mf__point_buckets *grid, const int32_t dims[3], double cell_size,
                               const double *points, size_t count, mf_error *err);

/* Buckets count labelled points (finite coordinates; labels below 16; both
 * borrowed) over their own bounding box, with cells sized for about 8 points
 * per occupied cell. count: > 0. grid: zeroed, or built before. */
mf_status mf__point_buckets_build_labelled(mf__point_buckets *grid, const double *points, const uint8_t *labels,
                                        size_t count, mf_error *err);

/* Index of the point nearest to p (ties: the lower index), or SIZE_MAX when
 * the grid holds no point. out_distance2: may be NULL; the squared distance. */
size_t mf__point_buckets_nearest(const mf__point_buckets *grid, const double p[3], double *out_distance2);

/* The same among the points whose label's bit is set in label_mask (a grid
 * built with labels), and no farther than max_distance (INFINITY: no limit):
 * SIZE_MAX when there is none. */
size_t mf__point_buckets_nearest_labelled(const mf__point_buckets *grid, const double p[3], uint32_t label_mask,
                                       double max_distance, double *out_distance2);

/* Releases the grid's arrays (not the points). grid: may be zeroed. */
void mf__point_buckets_free(mf__point_buckets *grid);

#endif
