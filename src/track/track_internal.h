/* The tracker's internals, shared by its files: the cost function
 * (track_cost.c), the searches (search.c), the frame loop (track.c), the
 * moved reference (reference.c), recovery (recover.c), re-anchoring
 * (reanchor.c) and the diagnostics (diagnostics.c). Internal to the library. */
#ifndef MF_TRACK_INTERNAL_H
#define MF_TRACK_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "midframe.h"
#include "base/point_buckets.h"
#include "volume/sample.h"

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
    mf__field_view frame;          /* the current frame's distance field (its window; beyond it,
                                    * mf__field_sample_window's rule) */
    int64_t frame_top[3];          /* frame.dims - 1 */
    int trilinear;                 /* sample trilinearly instead of nearest */
    /* The mirror term (two-sided cost only; surface_count 0 switches it off). */
    size_t surface_count;
    const double *relative_surface; /* 3 * surface_count: frame surface voxel - joint */
    mf__field_view box;             /* distance to the segment at the search start */
    double box_offset[3];           /* joint - box origin (voxels) */
    double reverse_weight;
    double cap;
} mf__segment_problem;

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
 * problem: relative_points, point_count and joint set. metric: the frame's.
 * threads: the team size of its parallel loops (0: the OpenMP default). */
mf_status mf__segment_box_build(mf__segment_box *box, mf__segment_problem *problem, mf_distance_metric metric,
                                const mf__segment_shape *shape, int threads, mf_error *err);

void mf__segment_box_free(mf__segment_box *box);

/* Cost per voxel of moving the segment by rotation (about the start joint,
 * row-major) and translation: the mean frame distance at the moved
 * reference voxels, plus reverse_weight times the mean capped distance of
 * the segment's frame surface voxels to the moved segment. Returns INFINITY
 * as soon as the cost is known to exceed bound (INFINITY: always exact). */
double mf__segment_cost(const mf__segment_problem *problem, const double rotation[9], const double translation[3],
                        double bound);

/* ---------------------------------------------------------------------
 * The tracker (track.c and the files beside it).
 * ------------------------------------------------------------------- */

#define WINDOW_RADIUS 2 /* the paper's 5x5x5 window */
#define WINDOW_SIZE ((2 * WINDOW_RADIUS + 1) * (2 * WINDOW_RADIUS + 1) * (2 * WINDOW_RADIUS + 1))
#define ASSIGNMENT_CELL 2.0 /* voxels per bucket cell of the surface assignment */
/* Frame surface voxels farther than this (in voxels) from every moved
 * reference voxel are explained by no segment: where a lost limb really is. */
#define UNEXPLAINED_GAP 2.5
/* The typical fit: the median over the last FIT_HISTORY frames (frame 0 not
 * counted), once there are FIT_MIN_HISTORY of them. */
#define FIT_HISTORY MF_FIT_HISTORY
#define FIT_MIN_HISTORY 3

/* Levels of the tree: the torso, the segments hanging from it, their children. */
static const int mf__segment_level[MF_SEGMENT_COUNT] = {0, 1, 1, 2, 1, 2, 1, 2, 1, 2};
#define LEVEL_COUNT 3

/* A candidate motion: Euler-angle offsets (in steps) and a translation (in
 * voxels), both relative to the segment's pose at the start of its search. */
typedef struct mf__candidate {
    int16_t k[6];
} mf__candidate;

typedef struct mf__memo_entry {
    mf__candidate key;
    uint8_t used;
    double cost;
} mf__memo_entry;

/* Costs already evaluated in this segment search: overlapping windows never
 * pay twice for the same candidate. */
typedef struct mf__candidate_memo {
    mf__memo_entry *slots;
    size_t capacity; /* a power of two */
    size_t size;
} mf__candidate_memo;

typedef struct mf__search {
    const mf__segment_problem *problem;
    double step_radians;
    int threads;
    mf__candidate_memo memo;
    uint64_t evaluations;
    mf__candidate *pending;
    double *pending_cost;
    size_t pending_capacity;
} mf__search;

struct mf_tracker {
    const mf_reference_body *body; /* the caller's, or (re-anchoring) own_body */
    mf_reference_body *own_body;   /* the latest frame's voxels as the reference, or NULL */
    size_t point_capacity;         /* reference voxels the per-voxel arrays below can hold */
    mf_track_options options; /* defaults resolved */
    mf_rig rest;              /* the rest rig in voxel coordinates */
    mf_pose pose;             /* current estimate; translation in voxels */
    mf_pose previous;         /* the frame before, for --predict */
    size_t frames_done;
    double body_size;         /* diagonal of frame 0's reference voxels' box (voxels) */
    double last_centre[3];    /* centre of the last frame's occupied box, body window voxels */
    uint32_t recovered;       /* bit s: segment s moved by the wide search, this frame */
    double fit_history[FIT_HISTORY][2]; /* cost and unexplained share of recent frames, a ring */
    size_t fit_count;                   /* frames remembered in all */
    double *moved;            /* 3 * point_count: reference voxels under the current pose */
    double *relative;         /* 3 * point_count: moved voxel - joint of the segment searched */
    /* The frame's surface voxels grouped by the segment of their nearest moved voxel. */
    size_t surface_capacity;
    uint32_t *surface_order;
    uint8_t *surface_label;
    float *surface_gap2_found; /* per surface voxel as listed: squared distance to the nearest moved voxel */
    float *surface_gap2;       /* the same, grouped like surface_order */
    double *relative_surface;
    size_t surface_start[MF_SEGMENT_COUNT + 1];
    mf__segment_box box;
    mf__point_buckets buckets; /* the moved reference voxels, for the assignment */
    uint16_t *segment_mask; /* one bit per segment per voxel, for the inside share */
    uint8_t *rest_labels;   /* per voxel: the segment of frame 0's voxel there, 255 outside the body */
    uint32_t *point_order;  /* reference voxels by segment, frame-0 surface first, then far from the joint first */
    size_t surface_points[MF_SEGMENT_COUNT]; /* how many of each segment's voxels are on frame 0's surface */
    mf__search search;
};

/* search.c */

/* Empties the memo (a new segment search). */
void mf__memo_clear(mf__candidate_memo *m);

/* The rotation of a candidate, as a quaternion. */
void mf__candidate_rotation(double step_radians, const mf__candidate *c, double out_q[4]);

/* Fills costs[i] for every listed candidate, evaluating (in parallel) only
 * those not in the memo; a candidate costing more than bound records INFINITY. */
mf_status mf__search_evaluate(mf__search *s, const mf__candidate *list, size_t count, double bound, double *costs,
                              mf_error *err);

/* The paper's descent over the 5x5x5 window of coordinates first..first+2
 * (0: rotation, 3: translation); limit > 0 keeps them within +-limit steps. */
mf_status mf__search_descend(mf__search *s, int first, int max_iterations, int limit, mf__candidate *centre,
                             int *out_moved, mf_error *err);

/* Every rotation offset within +-range_steps that is a multiple of stride. */
mf_status mf__search_full(mf__search *s, int range_steps, int stride, mf__candidate *centre, int *out_moved,
                          mf_error *err);

/* Searches one segment around its current pose (t->search.problem set). */
mf_status mf__search_segment(mf_tracker *t, int segment, mf__candidate *out_best, double *out_cost, mf_error *err);

/* reference.c */

/* Paints the reference voxels into t->rest_labels (the last one wins a voxel). */
void mf__tracker_paint_rest_labels(mf_tracker *t);

/* Orders each segment's voxels surface first, far from the joint first. */
mf_status mf__tracker_order_points(mf_tracker *t);

/* Moves every reference voxel by the current pose (into t->moved). */
void mf__tracker_move_reference(mf_tracker *t);

/* The coordinates of a voxel given by its linear index. */
void mf__voxel_coordinates(const mf_grid *grid, uint32_t index, double out[3]);

/* Gives each frame surface voxel the segment of its nearest moved reference voxel. */
mf_status mf__tracker_assign_surface(mf_tracker *t, const mf_volume *volume, mf_error *err);

/* 1 when segment is ancestor or hangs below it. */
int mf__segment_is_descendant(int segment, int ancestor);

/* Sets up the cost of one segment at the current pose (with_children: the
 * segment and the children it carries, with the unexplained frame surface). */
mf_status mf__tracker_prepare_problem(mf_tracker *t, int segment, int with_children, const mf_volume *volume,
                                      const mf_distance_field *field, mf__segment_problem *p, mf_error *err);

/* Applies a segment's correction to it and to everything it carries. */
void mf__tracker_apply_candidate(mf_tracker *t, int segment, const mf__candidate *c);

/* recover.c */

/* The wide search of the limbs the first sweep lost, parents before children. */
mf_status mf__tracker_recover_lost_segments(mf_tracker *t, const mf_volume *volume, const mf_distance_field *field,
                                            mf_error *err);

/* The torso re-search of a frame far worse than the typical one: the whole
 * body, scored as one, over the recovery lattice about torso_center, then
 * the descent from the best; applied when it costs less. */
mf_status mf__tracker_research_torso(mf_tracker *t, const mf_volume *volume, const mf_distance_field *field,
                                     mf_error *err);

/* fit.c */

/* The frame's fit after its sweeps (mf_frame_fit): the segments' costs per
 * voxel (costs, from their last searches) weighted by their voxels, and the
 * unexplained share of the frame's surface at the pose found. */
mf_status mf__tracker_measure_fit(mf_tracker *t, const mf_volume *volume, const double costs[MF_SEGMENT_COUNT],
                                  double *out_cost, double *out_unexplained, mf_error *err);

/* The typical fit of the frames remembered (NaN with too few). */
void mf__tracker_typical_fit(const mf_tracker *t, double *out_cost, double *out_unexplained);

/* Remembers a tracked frame's fit for the typical one. */
void mf__tracker_remember_fit(mf_tracker *t, double cost, double unexplained);

/* Whether a fit is far worse than its typical one: its cost above ratio
 * times the typical cost, or its unexplained share above ratio times the
 * typical share plus 0.05. Never without a typical fit or for a negative ratio. */
int mf__fit_is_far_worse(const mf_frame_fit *fit, double ratio);

/* reanchor.c */

/* Makes the frame's occupied voxels the reference for the next frame. */
mf_status mf__tracker_reanchor(mf_tracker *t, const mf_volume *volume, mf_error *err);

/* diagnostics.c */

/* Share of each segment's moved voxels inside another segment's moved region. */
void mf__tracker_measure_inside_share(mf_tracker *t, double out_share[MF_SEGMENT_COUNT]);

/* Holds the segments with no frame voxel at the pose found at the last
 * frame's motion, and marks their cost NaN. */
void mf__tracker_hold_lost_segments(mf_tracker *t, const mf_volume *volume, const mf_pose *last,
                                    double cost[MF_SEGMENT_COUNT]);

#endif
