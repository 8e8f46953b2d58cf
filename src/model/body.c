/* The 10-segment articulated human model of Xu, Yamasaki and Aizawa,
 * "Frame Rate Up-conversion in Time-Varying Mesh by Motion Information":
 * the segment table and tree, and forward kinematics by the paper's Eq. 1.
 *
 * Convention: a pose holds each segment's GLOBAL rotation relative to the
 * rest (frame-0) rig. The torso moves as x' = J0 + t + R0 (x - J0) about
 * torso_center J0; a child segment i with rest joint Ji turns about its
 * joint, which its parent carries: Ji' = T_parent(Ji), x' = Ji' + Ri (x - Ji).
 * Composing global rotations this way is Eq. 1's chain of relative rotations
 * about the torso centre and each joint in turn, written out per segment. */
#include <assert.h>
#include <string.h>

#include "base/internal.h"
#include "base/mathx.h"
#include "model/model_internal.h"

static const char *const segment_names[MF_SEGMENT_COUNT] = {
    "torso",          "head",          "left_upper_arm", "left_forearm", "right_upper_arm",
    "right_forearm",  "left_thigh",    "left_shin",      "right_thigh",  "right_shin",
};

static const char *const joint_names[MF_JOINT_COUNT] = {
    "torso_center",   "neck",          "left_shoulder",  "left_elbow",   "right_shoulder",
    "right_elbow",    "left_hip",      "left_knee",      "right_hip",    "right_knee",
};

static const char *const end_names[MF_END_COUNT] = {
    "head_top", "left_hand", "right_hand", "left_foot", "right_foot",
};

static const int segment_parents[MF_SEGMENT_COUNT] = {
    -1,                        /* torso: the root */
    MF_SEGMENT_TORSO,          /* head */
    MF_SEGMENT_TORSO,          /* left_upper_arm */
    MF_SEGMENT_LEFT_UPPER_ARM, /* left_forearm */
    MF_SEGMENT_TORSO,          /* right_upper_arm */
    MF_SEGMENT_RIGHT_UPPER_ARM,/* right_forearm */
    MF_SEGMENT_TORSO,          /* left_thigh */
    MF_SEGMENT_LEFT_THIGH,     /* left_shin */
    MF_SEGMENT_TORSO,          /* right_thigh */
    MF_SEGMENT_RIGHT_THIGH,    /* right_shin */
};

static const int end_segments[MF_END_COUNT] = {
    MF_SEGMENT_HEAD, MF_SEGMENT_LEFT_FOREARM, MF_SEGMENT_RIGHT_FOREARM,
    MF_SEGMENT_LEFT_SHIN, MF_SEGMENT_RIGHT_SHIN,
};

static int find_name(const char *const *names, int count, const char *name)
{
    assert(name);
    for (int i = 0; i < count; i++) {
        if (strcmp(names[i], name) == 0)
            return i;
    }
    return -1;
}

const char *mf_segment_name(int segment)
{
    assert(segment >= 0 && segment < MF_SEGMENT_COUNT);
    return segment_names[segment];
}

const char *mf_joint_name(int joint)
{
    assert(joint >= 0 && joint < MF_JOINT_COUNT);
    return joint_names[joint];
}

const char *mf_end_name(int end)
{
    assert(end >= 0 && end < MF_END_COUNT);
    return end_names[end];
}

int mf_segment_from_name(const char *name)
{
    return find_name(segment_names, MF_SEGMENT_COUNT, name);
}

int mf_joint_from_name(const char *name)
{
    return find_name(joint_names, MF_JOINT_COUNT, name);
}

int mf_end_from_name(const char *name)
{
    return find_name(end_names, MF_END_COUNT, name);
}

int mf_segment_parent(int segment)
{
    assert(segment >= 0 && segment < MF_SEGMENT_COUNT);
    return segment_parents[segment];
}

int mf_end_segment(int end)
{
    assert(end >= 0 && end < MF_END_COUNT);
    return end_segments[end];
}

void mf_pose_set_identity(mf_pose *pose)
{
    assert(pose);
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        mf_quat_identity(pose->rotations[s]);
    mf_v3_set(pose->translation, 0, 0, 0);
}

/* Rotation matrix of a segment; a file's 6-decimal quaternion is only nearly
 * unit, so it is normalised here rather than trusted. */
static void segment_rotation(const mf_pose *pose, int segment, double out_rotation[9])
{
    double q[4];
    memcpy(q, pose->rotations[segment], sizeof q);
    mf_quat_normalize(q);
    mf_quat_to_matrix(q, out_rotation);
}

void mf_pose_segment_transform(const mf_rig *rest, const mf_pose *pose, int segment,
                               double out_rotation[9], double out_translation[3])
{
    assert(rest && pose && segment >= 0 && segment < MF_SEGMENT_COUNT);
    const double *joint = rest->joints[segment]; /* joint j is the pivot of segment j */
    double moved_joint[3];
    int parent = segment_parents[segment];
    if (parent < 0) {
        mf_v3_add(moved_joint, joint, pose->translation);
    } else {
        double parent_rotation[9], parent_translation[3];
        mf_pose_segment_transform(rest, pose, parent, parent_rotation, parent_translation);
        mf_mat3_apply(parent_rotation, joint, moved_joint);
        mf_v3_add(moved_joint, moved_joint, parent_translation);
    }
    double turned_joint[3];
    segment_rotation(pose, segment, out_rotation);
    mf_mat3_apply(out_rotation, joint, turned_joint);
    mf_v3_sub(out_translation, moved_joint, turned_joint);
}

void mf_pose_transform_point(const mf_rig *rest, const mf_pose *pose, int segment,
                             const double point[3], double out_point[3])
{
    double rotation[9], translation[3], moved[3];
    mf_pose_segment_transform(rest, pose, segment, rotation, translation);
    mf_mat3_apply(rotation, point, moved);
    mf_v3_add(out_point, moved, translation);
}

void mf_pose_apply_rig(const mf_rig *rest, const mf_pose *pose, mf_rig *out_posed)
{
    assert(rest && pose && out_posed);
    double rotations[MF_SEGMENT_COUNT][9], translations[MF_SEGMENT_COUNT][3];
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        mf_pose_segment_transform(rest, pose, s, rotations[s], translations[s]);
    mf_rig posed;
    memset(&posed, 0, sizeof posed);
    for (int j = 0; j < MF_JOINT_COUNT; j++) {
        /* A joint is carried by the parent of the segment it pivots. */
        int carrier = segment_parents[j] < 0 ? 0 : segment_parents[j];
        mf_mat3_apply(rotations[carrier], rest->joints[j], posed.joints[j]);
        mf_v3_add(posed.joints[j], posed.joints[j], translations[carrier]);
    }
    for (int e = 0; e < MF_END_COUNT; e++) {
        posed.has_end[e] = rest->has_end[e];
        if (!rest->has_end[e])
            continue;
        int carrier = end_segments[e];
        mf_mat3_apply(rotations[carrier], rest->ends[e], posed.ends[e]);
        mf_v3_add(posed.ends[e], posed.ends[e], translations[carrier]);
    }
    *out_posed = posed;
}
