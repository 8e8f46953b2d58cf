/* Functions of mesh.c and body.c that are not in the public API (they are used
 * only by the tests and benches, which link the static library): here so that
 * the public headers stay the pipeline a program needs. Not stable. */
#ifndef MF_MODEL_INTERNAL_H
#define MF_MODEL_INTERNAL_H

#include "midframe.h"

/* Makes a deep copy of a mesh.
 * mesh: not NULL. out_copy: receives the copy, owned by the caller. */
mf_status mf_mesh_copy(const mf_mesh *mesh, mf_mesh **out_copy, mf_error *err);

/* Index for a name, or -1 when the name is unknown. name: not NULL. */
int mf_segment_from_name(const char *name);
int mf_joint_from_name(const char *name);
int mf_end_from_name(const char *name);

/* Forward kinematics (the paper's Eq. 1): moves a rest-pose point that belongs
 * to a segment. The torso turns about torso_center and translates; each other
 * segment turns about its joint, which its parent carries.
 * rest: the frame-0 rig. pose: not NULL. point/out_point may alias. */
void mf_pose_transform_point(const mf_rig *rest, const mf_pose *pose, int segment,
                             const double point[3], double out_point[3]);

#endif
