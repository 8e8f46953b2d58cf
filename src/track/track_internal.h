/* The tracker's cost function (track_cost.c), shared with its searches
 * (track.c). Internal to the library. */
#ifndef MF_TRACK_INTERNAL_H
#define MF_TRACK_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "midframe.h"

/* A read-only view of a distance grid stored as uint16 (L1) or float. */
typedef struct mf__field_view {
    const uint16_t *l1;
    const float *euclidean;
    int32_t dims[3];
} mf__field_view;

/* Scratch for a segment's own distance field (the mirror term's box). */
typedef struct mf__segment_box {
    uint8_t *occupancy;
    uint16_t *l1;
    float *euclidean;
    size_t capacity; /* voxels allocated in each array */
} mf__segment_box;

/* Everything a cost evaluation of one segment needs; set up once per
 * segment search, read concurrently by candidate evaluations. */
typedef struct mf__segment_problem {
    size_t point_count;
    const double *relative_points; /* 3 * point_count: moved reference voxel - joint at the search start */
    double joint[3];               /* the segment's joint at the search start (voxels) */
    mf__field_view frame;          /* the current frame's distance field */
    double outside_cost;           /* distance charged outside the frame's grid */
    int trilinear;                 /* sample trilinearly instead of nearest */
    /* The mirror term (two-sided cost only; surface_count 0 switches it off). */
    size_t surface_count;
    const double *relative_surface; /* 3 * surface_count: frame surface voxel - joint */
    mf__field_view box;             /* distance to the segment at the search start */
    double box_offset[3];           /* joint - box origin (voxels) */
    double reverse_weight;
    double cap;
} mf__segment_problem;

/* A view of a frame's distance field. */
void mf__field_view_of(const mf_distance_field *field, mf__field_view *out_view);

/* Where the rest voxels of a segment (and of the children searched with it)
 * are and how each member is moved at the start of the search:
 * moved = rotations[i] * rest + translations[i] (row-major). */
typedef struct mf__segment_shape {
    const uint8_t *rest_labels; /* per voxel of the grid: segment of the rest voxel, 255 outside the body */
    int32_t dims[3];
    int member_count; /* 1, or more for a segment searched with the children it carries */
    int segments[MF_SEGMENT_COUNT];
    double rotations[MF_SEGMENT_COUNT][9];
    double translations[MF_SEGMENT_COUNT][3];
} mf__segment_shape;

/* Builds the distance field of the segment's start position in a box
 * around it, padded by more than cap, and points problem->box at it.
 * problem: relative_points, point_count and joint set. metric: the frame's. */
mf_status mf__segment_box_build(mf__segment_box *box, mf__segment_problem *problem,
                                mf_distance_metric metric, const mf__segment_shape *shape, mf_error *err);

void mf__segment_box_free(mf__segment_box *box);

/* Cost per voxel of moving the segment by rotation (about the start joint,
 * row-major) and translation: the mean frame distance at the moved
 * reference voxels, plus reverse_weight times the mean capped distance of
 * the segment's frame surface voxels to the moved segment. Returns INFINITY
 * as soon as the cost is known to exceed bound (INFINITY: always exact). */
double mf__segment_cost(const mf__segment_problem *problem, const double rotation[9],
                        const double translation[3], double bound);

#endif
