/* Functions of interpolate.c that are not in the public API (they are used
 * only by the tests and benches, which link the static library): here so that
 * the public headers stay the pipeline a program needs. Not stable. */
#ifndef MF_INTERP_INTERNAL_H
#define MF_INTERP_INTERNAL_H

#include "midframe.h"

/* A mid-frame: mesh t1's triangles and colours at the interpolated positions.
 * Arguments as for mf_interpolate_positions. out_mesh: owned by the caller. */
mf_status mf_interpolate_mesh(const mf_mesh *mesh_t1, const mf_binding *binding, const mf_rig *rest,
                              const mf_pose *pose_before, const mf_pose *pose_t1, const mf_pose *pose_t2,
                              const mf_pose *pose_after, double fraction, const mf_interpolate_options *options,
                              mf_mesh **out_mesh, mf_error *err);

#endif
