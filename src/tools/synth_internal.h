/* Internal to the library: the motions of the synthetic body
 * (synth_motion.c, for synth.c), and the functions of synth.c that are not in
 * the public API (used only by the tests and benches, which link the static
 * library). Not stable. */
#ifndef MF_SYNTH_INTERNAL_H
#define MF_SYNTH_INTERNAL_H

#include "midframe_tools.h"

/* A motion gives each segment's rotation and the torso translation relative
 * to the construction pose, as a function of the clip's phase. */
typedef struct mf__synth_global_pose {
    double rotations[MF_SEGMENT_COUNT][4];
    double translation[3];
} mf__synth_global_pose;

/* The pose of motion at phase u in [0, 1]: amplitude A (1 = the full
 * motion), body height H (metres). */
void mf__synth_motion_evaluate(mf_synth_motion motion, double u, double A, double H, mf__synth_global_pose *g);

/* The clip's phase at a frame: periodic motions loop (frame N would be frame
 * 0 again); the turn goes from start to end. */
double mf__synth_clip_phase(mf_synth_motion motion, int frame, int frames);

/* The body sizes the start poses aim with (synth.c's build_body fills them;
 * metres): the hand's centre beyond the wrist and its half width across the
 * palm, the thigh's radius at the hip and at the knee, the ankle's radius, the
 * forearm's at the wrist, and the pelvis (its centre's height, half width). */
typedef struct mf__synth_sizes {
    double hand_reach, hand_half_width;
    double thigh_radius_hip, thigh_radius_knee, ankle_radius, wrist_radius;
    double pelvis_height, pelvis_half_width;
} mf__synth_sizes;

/* The start pose, as rotations of each segment and the torso translation
 * relative to the construction pose (construction: its rig; H: the height).
 * Stand is the identity. */
void mf__synth_start_evaluate(mf_synth_start_pose pose, const mf_rig *construction, const mf__synth_sizes *sizes,
                              double H, mf__synth_global_pose *g);

/* A motion played from a start pose: each segment's motion rotation relative
 * to its parent (its local turn) applied in the start pose's frame, the
 * torso's motion turning the whole start pose about the world's axes, the
 * translations added. out may not alias start or motion. */
void mf__synth_compose(const mf__synth_global_pose *start, const mf__synth_global_pose *motion,
                       mf__synth_global_pose *out);

/* The same pose as an mf_pose (rotations and translation copied). */
void mf__synth_global_to_pose(const mf__synth_global_pose *g, mf_pose *pose);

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
