/* A bucket index over points in voxel coordinates for nearest-point queries,
 * shared by the first-frame segmentation and the tracker's per-frame
 * assignment of surface voxels to segments. Internal to the library. */
#ifndef MF_POINT_BUCKETS_H
#define MF_POINT_BUCKETS_H

#include <stddef.h>
#include <stdint.h>

#include "midframe.h"

typedef struct mf__point_buckets {
    int32_t cells[3];       /* cell counts per axis */
    double cell_size;       /* cell edge in voxels */
    uint32_t *start;        /* cells + 1 prefix sums into order */
    uint32_t *order;        /* point indices grouped by cell */
    const double *points;   /* 3 * count coordinates, borrowed */
    size_t count;
    uint32_t *fill;         /* scratch for the counting sort */
    size_t cell_capacity, point_capacity;
} mf__point_buckets;

/* Buckets count points (3 doubles each, voxel coordinates, borrowed: they
 * must outlive the buckets) over a volume of dims voxels; points outside the
 * volume go to its border cells. cell_size: > 0, in voxels.
 * buckets: zeroed, or built before (its arrays are reused). */
mf_status mf__point_buckets_build(mf__point_buckets *buckets, const int32_t dims[3], double cell_size,
                               const double *points, size_t count, mf_error *err);

/* Index of the point nearest to p (ties: the lower index), or SIZE_MAX when
 * the buckets hold no point. out_distance2: may be NULL; the squared distance. */
size_t mf__point_buckets_nearest(const mf__point_buckets *buckets, const double p[3], double *out_distance2);

/* Releases the buckets' arrays (not the points). buckets: may be zeroed. */
void mf__point_buckets_free(mf__point_buckets *buckets);

#endif
