/* The motions of the synthetic body (synth_motion.c), for synth.c.
 * Internal to the library. */
#ifndef MF_SYNTH_INTERNAL_H
#define MF_SYNTH_INTERNAL_H

#include "midframe.h"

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

/* The same pose as an mf_pose (rotations and translation copied). */
void mf__synth_global_to_pose(const mf__synth_global_pose *g, mf_pose *pose);

#endif
