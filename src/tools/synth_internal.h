/* Functions of synth.c that are not in the public API (they are used
 * only by the tests and benches, which link the static library): here so that
 * the public headers stay the pipeline a program needs. Not stable. */
#ifndef MF_SYNTH_INTERNAL_H
#define MF_SYNTH_INTERNAL_H

#include "midframe_tools.h"

/* Frame 0's joints and all five ends (the rig.json that is written). */
void mf_synth_rest_rig(const mf_synth *synth, mf_rig *out_rig);

/* The true pose of a frame, relative to frame 0 (frame 0 is the identity).
 * frame: 0 <= frame < frame count. */
void mf_synth_pose(const mf_synth *synth, int frame, mf_pose *out_pose);

/* The implicit function of a frame at a point (metres): negative inside the
 * body, about the distance to the surface nearby.
 * out_segment: may be NULL; receives the segment that dominates there. */
double mf_synth_field(const mf_synth *synth, int frame, const double point[3], int *out_segment);

/* Extracts one frame's surface: a closed, consistently oriented (counter-
 * clockwise seen from outside) manifold with per-vertex colours (a checker
 * per segment, fixed to the segment). On coarse grids (below ~64 cells) a
 * thin part, or the blend between two nearly touching limbs, may come out as
 * a separate small closed component.
 * out_mesh: owned by the caller. out_labels: may be NULL; receives one
 * segment index per vertex (malloc'd, the caller frees it). */
mf_status mf_synth_frame(const mf_synth *synth, int frame, mf_mesh **out_mesh, uint8_t **out_labels,
                         mf_error *err);

/* The ground truth of every frame as a midframe-joints/1 motion.
 * out_motion: owned by the caller (mf_motion_free). */
mf_status mf_synth_truth(const mf_synth *synth, mf_motion **out_motion, mf_error *err);

#endif
