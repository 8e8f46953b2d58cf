/* Tests for the 10-segment model and its forward kinematics (body.c). */
#include "test_support.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "base/mathx.h"
#include "model/model_internal.h"

static void assert_near3(const double a[3], const double b[3], double tolerance)
{
    double d = mf_v3_distance(a, b);
    if (!(d <= tolerance))
        fail_msg("(%.6f %.6f %.6f) vs (%.6f %.6f %.6f): %.3g > %.3g", a[0], a[1], a[2], b[0], b[1], b[2], d,
                 tolerance);
}

/* A T-pose-like rig, facing +z, left = +x, y up. */
static mf_rig make_rig(void)
{
    mf_rig rig;
    memset(&rig, 0, sizeof rig);
    const double joints[MF_JOINT_COUNT][3] = {
        {0, 1.0, 0},       {0, 1.45, 0},     {0.2, 1.4, 0},  {0.45, 1.4, 0},  {-0.2, 1.4, 0},
        {-0.45, 1.4, 0},   {0.1, 0.9, 0},    {0.1, 0.5, 0},  {-0.1, 0.9, 0},  {-0.1, 0.5, 0},
    };
    const double ends[MF_END_COUNT][3] = {
        {0, 1.7, 0}, {0.7, 1.4, 0}, {-0.7, 1.4, 0}, {0.1, 0.08, 0}, {-0.1, 0.08, 0},
    };
    memcpy(rig.joints, joints, sizeof joints);
    memcpy(rig.ends, ends, sizeof ends);
    memset(rig.has_end, 1, sizeof rig.has_end);
    return rig;
}

static void test_names_round_trip(void **state)
{
    (void)state;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        assert_int_equal(mf_segment_from_name(mf_segment_name(s)), s);
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        assert_int_equal(mf_joint_from_name(mf_joint_name(j)), j);
    for (int e = 0; e < MF_END_COUNT; e++)
        assert_int_equal(mf_end_from_name(mf_end_name(e)), e);
    assert_string_equal(mf_segment_name(MF_SEGMENT_LEFT_UPPER_ARM), "left_upper_arm");
    assert_string_equal(mf_joint_name(MF_JOINT_TORSO_CENTER), "torso_center");
    assert_string_equal(mf_end_name(MF_END_HEAD_TOP), "head_top");
    assert_int_equal(mf_segment_from_name("left_arm"), -1);
    assert_int_equal(mf_joint_from_name(""), -1);
    assert_int_equal(mf_end_from_name("Head_top"), -1);
}

static void test_tree_is_the_papers(void **state)
{
    (void)state;
    assert_int_equal(mf_segment_parent(MF_SEGMENT_TORSO), -1);
    const int limbs[4][2] = {
        {MF_SEGMENT_LEFT_UPPER_ARM, MF_SEGMENT_LEFT_FOREARM},
        {MF_SEGMENT_RIGHT_UPPER_ARM, MF_SEGMENT_RIGHT_FOREARM},
        {MF_SEGMENT_LEFT_THIGH, MF_SEGMENT_LEFT_SHIN},
        {MF_SEGMENT_RIGHT_THIGH, MF_SEGMENT_RIGHT_SHIN},
    };
    assert_int_equal(mf_segment_parent(MF_SEGMENT_HEAD), MF_SEGMENT_TORSO);
    for (int l = 0; l < 4; l++) {
        assert_int_equal(mf_segment_parent(limbs[l][0]), MF_SEGMENT_TORSO);
        assert_int_equal(mf_segment_parent(limbs[l][1]), limbs[l][0]);
    }
    /* Parents come first, so one pass in segment order visits a parent before its child. */
    for (int s = 1; s < MF_SEGMENT_COUNT; s++)
        assert_true(mf_segment_parent(s) < s);
    assert_int_equal(mf_end_segment(MF_END_HEAD_TOP), MF_SEGMENT_HEAD);
    assert_int_equal(mf_end_segment(MF_END_LEFT_HAND), MF_SEGMENT_LEFT_FOREARM);
    assert_int_equal(mf_end_segment(MF_END_RIGHT_HAND), MF_SEGMENT_RIGHT_FOREARM);
    assert_int_equal(mf_end_segment(MF_END_LEFT_FOOT), MF_SEGMENT_LEFT_SHIN);
    assert_int_equal(mf_end_segment(MF_END_RIGHT_FOOT), MF_SEGMENT_RIGHT_SHIN);
}

static void test_identity_pose_moves_nothing(void **state)
{
    (void)state;
    mf_rig rest = make_rig(), posed;
    mf_pose pose;
    mf_pose_set_identity(&pose);
    mf_pose_apply_rig(&rest, &pose, &posed);
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        assert_near3(posed.joints[j], rest.joints[j], 1e-15);
    for (int e = 0; e < MF_END_COUNT; e++)
        assert_near3(posed.ends[e], rest.ends[e], 1e-15);
    const double p[3] = {0.3, 0.2, -0.1};
    double q[3];
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        mf_pose_transform_point(&rest, &pose, s, p, q);
        assert_near3(q, p, 1e-15);
    }
}

static void test_torso_turns_about_its_centre_and_translates(void **state)
{
    (void)state;
    mf_rig rest = make_rig(), posed;
    mf_pose pose;
    mf_pose_set_identity(&pose);
    mf_quat_from_euler_xyz(pose.rotations[MF_SEGMENT_TORSO], 0, MF_PI / 2, 0);
    mf_v3_set(pose.translation, 0.1, 0.0, 0.5);
    mf_pose_apply_rig(&rest, &pose, &posed);
    const double centre[3] = {0.1, 1.0, 0.5};
    assert_near3(posed.joints[MF_JOINT_TORSO_CENTER], centre, 1e-12);
    /* Yaw by +90 deg about y takes +x (the left shoulder side) to -z. */
    const double shoulder[3] = {0.1, 1.4, 0.5 - 0.2};
    assert_near3(posed.joints[MF_JOINT_LEFT_SHOULDER], shoulder, 1e-12);
    /* The limbs keep their rest rotation, so the arm still points along +x from the moved shoulder. */
    const double hand[3] = {0.1 + 0.5, 1.4, 0.3};
    assert_near3(posed.ends[MF_END_LEFT_HAND], hand, 1e-12);
}

static void test_child_joint_is_carried_by_parent(void **state)
{
    (void)state;
    mf_rig rest = make_rig(), posed;
    mf_pose pose;
    mf_pose_set_identity(&pose);
    /* Left arm down: -90 deg about z takes +x to -y. Forearm forward: +x to +z (-90 deg about y). */
    mf_quat_from_euler_xyz(pose.rotations[MF_SEGMENT_LEFT_UPPER_ARM], 0, 0, -MF_PI / 2);
    mf_quat_from_euler_xyz(pose.rotations[MF_SEGMENT_LEFT_FOREARM], 0, -MF_PI / 2, 0);
    mf_pose_apply_rig(&rest, &pose, &posed);
    assert_near3(posed.joints[MF_JOINT_LEFT_SHOULDER], rest.joints[MF_JOINT_LEFT_SHOULDER], 1e-12);
    const double elbow[3] = {0.2, 1.4 - 0.25, 0};
    assert_near3(posed.joints[MF_JOINT_LEFT_ELBOW], elbow, 1e-12);
    const double hand[3] = {0.2, 1.15, 0.25};
    assert_near3(posed.ends[MF_END_LEFT_HAND], hand, 1e-12);
    /* The other limbs did not move. */
    assert_near3(posed.ends[MF_END_RIGHT_HAND], rest.ends[MF_END_RIGHT_HAND], 1e-15);
    assert_near3(posed.joints[MF_JOINT_LEFT_KNEE], rest.joints[MF_JOINT_LEFT_KNEE], 1e-15);
}

/* Eq. 1 written as a chain of relative rotations about the torso centre and
 * the joints must agree with the global-rotation form of body.c. */
static void test_global_rotations_match_the_relative_chain(void **state)
{
    (void)state;
    mf_rig rest = make_rig();
    double torso_rel[4], thigh_rel[4], shin_rel[4];
    mf_quat_from_euler_xyz(torso_rel, 0.3, -0.4, 0.2);
    mf_quat_from_euler_xyz(thigh_rel, -0.8, 0.1, 0.3);
    mf_quat_from_euler_xyz(shin_rel, 1.2, -0.2, 0.05);
    const double t[3] = {0.05, -0.02, 0.3};
    mf_pose pose;
    mf_pose_set_identity(&pose);
    memcpy(pose.rotations[MF_SEGMENT_TORSO], torso_rel, sizeof torso_rel);
    mf_quat_multiply(pose.rotations[MF_SEGMENT_LEFT_THIGH], torso_rel, thigh_rel);
    mf_quat_multiply(pose.rotations[MF_SEGMENT_LEFT_SHIN], pose.rotations[MF_SEGMENT_LEFT_THIGH], shin_rel);
    mf_v3_copy(pose.translation, t);

    const double *c = rest.joints[MF_JOINT_TORSO_CENTER], *hip = rest.joints[MF_JOINT_LEFT_HIP],
                 *knee = rest.joints[MF_JOINT_LEFT_KNEE];
    const double x[3] = {0.12, 0.3, 0.04}; /* a point of the shin */
    /* Innermost first: turn about the knee, then about the hip, then about the centre, then translate. */
    double p[3], d[3];
    mf_v3_sub(d, x, knee);
    mf_quat_rotate(shin_rel, d, d);
    mf_v3_add(p, knee, d);
    mf_v3_sub(d, p, hip);
    mf_quat_rotate(thigh_rel, d, d);
    mf_v3_add(p, hip, d);
    mf_v3_sub(d, p, c);
    mf_quat_rotate(torso_rel, d, d);
    mf_v3_add(p, c, d);
    mf_v3_add(p, p, t);

    double got[3];
    mf_pose_transform_point(&rest, &pose, MF_SEGMENT_LEFT_SHIN, x, got);
    assert_near3(got, p, 1e-12);

    double rotation[9], translation[3], via_matrix[3];
    mf_pose_segment_transform(&rest, &pose, MF_SEGMENT_LEFT_SHIN, rotation, translation);
    mf_mat3_apply(rotation, x, via_matrix);
    mf_v3_add(via_matrix, via_matrix, translation);
    assert_near3(via_matrix, p, 1e-12);
}

/* A motion file's 6-decimal quaternion is only nearly unit (the reader
 * allows 1e-3): the pose must turn by the rotation it stands for, not scale
 * the limbs by its length. */
static void test_nearly_unit_quaternions_only_rotate(void **state)
{
    (void)state;
    mf_rig rest = make_rig(), unit_posed, long_posed;
    mf_pose unit, lengthened;
    mf_pose_set_identity(&unit);
    const double z_axis[3] = {0, 0, 1}, x_axis[3] = {1, 0, 0};
    mf_quat_from_axis_angle(unit.rotations[MF_SEGMENT_TORSO], z_axis, 0.5);
    mf_quat_from_axis_angle(unit.rotations[MF_SEGMENT_LEFT_UPPER_ARM], x_axis, -0.7);
    mf_quat_from_axis_angle(unit.rotations[MF_SEGMENT_LEFT_FOREARM], z_axis, 1.1);
    lengthened = unit;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        for (int i = 0; i < 4; i++)
            lengthened.rotations[s][i] *= 1.0009;
    mf_pose_apply_rig(&rest, &unit, &unit_posed);
    mf_pose_apply_rig(&rest, &lengthened, &long_posed);
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        assert_true(mf_v3_distance(unit_posed.joints[j], long_posed.joints[j]) < 1e-12);
    for (int e = 0; e < MF_END_COUNT; e++)
        if (rest.has_end[e])
            assert_true(mf_v3_distance(unit_posed.ends[e], long_posed.ends[e]) < 1e-12);
}

static void test_ends_only_where_the_rest_rig_has_them(void **state)
{
    (void)state;
    mf_rig rest = make_rig(), posed;
    rest.has_end[MF_END_LEFT_FOOT] = 0;
    mf_pose pose;
    mf_pose_set_identity(&pose);
    mf_pose_apply_rig(&rest, &pose, &posed);
    assert_int_equal(posed.has_end[MF_END_LEFT_FOOT], 0);
    assert_int_equal(posed.has_end[MF_END_RIGHT_FOOT], 1);
}

/* The shared CesiumMan ground truth: its rotations are the bones' global
 * rotations, so forward kinematics from frame 0's rig must give its joints.
 * Hips, knees and ankles hang from the exactly rigid pelvis chain; the arm
 * chain starts at a shoulder that the bending spine moves (README: up to 34 mm),
 * and that offset must carry over unchanged to elbow and wrist. */
static void test_forward_kinematics_reproduces_cesiumman(void **state)
{
    (void)state;
    const char *found = mf_test_shared("cesiumman-walk/joints.json");
    MF_TEST_SKIP_UNLESS(found);
    char joints_path[2048], rig_path[2048];
    snprintf(joints_path, sizeof joints_path, "%s", found);
    snprintf(rig_path, sizeof rig_path, "%s", mf_test_shared("cesiumman-walk/rig.json"));
    mf_rig rest;
    mf_error err;
    assert_int_equal(mf_rig_read(rig_path, &rest, &err), MF_OK);
    mf_motion *motion = NULL;
    assert_int_equal(mf_motion_read(joints_path, &motion, &err), MF_OK);
    assert_int_equal(motion->frame_count, 48);
    const double rounding = 2e-5; /* 6-decimal quaternions times a lever of ~0.5 m */
    const int rigid_joints[] = {MF_JOINT_LEFT_HIP, MF_JOINT_RIGHT_HIP, MF_JOINT_LEFT_KNEE, MF_JOINT_RIGHT_KNEE};
    double worst_shoulder = 0, worst_neck = 0, worst_head_top = 0;
    for (size_t f = 0; f < motion->frame_count; f++) {
        const mf_motion_frame *frame = &motion->frames[f];
        mf_rig fk;
        mf_pose_apply_rig(&rest, &frame->pose, &fk);
        const mf_rig *truth = &frame->posed;
        assert_near3(fk.joints[MF_JOINT_TORSO_CENTER], truth->joints[MF_JOINT_TORSO_CENTER], 1e-9);
        for (size_t k = 0; k < sizeof rigid_joints / sizeof rigid_joints[0]; k++)
            assert_near3(fk.joints[rigid_joints[k]], truth->joints[rigid_joints[k]], rounding);
        assert_near3(fk.ends[MF_END_LEFT_FOOT], truth->ends[MF_END_LEFT_FOOT], rounding);
        assert_near3(fk.ends[MF_END_RIGHT_FOOT], truth->ends[MF_END_RIGHT_FOOT], rounding);
        const int shoulders[2] = {MF_JOINT_LEFT_SHOULDER, MF_JOINT_RIGHT_SHOULDER};
        const int elbows[2] = {MF_JOINT_LEFT_ELBOW, MF_JOINT_RIGHT_ELBOW};
        const int hands[2] = {MF_END_LEFT_HAND, MF_END_RIGHT_HAND};
        for (int side = 0; side < 2; side++) {
            double shoulder_offset[3], elbow_offset[3], hand_offset[3];
            mf_v3_sub(shoulder_offset, fk.joints[shoulders[side]], truth->joints[shoulders[side]]);
            mf_v3_sub(elbow_offset, fk.joints[elbows[side]], truth->joints[elbows[side]]);
            mf_v3_sub(hand_offset, fk.ends[hands[side]], truth->ends[hands[side]]);
            assert_near3(elbow_offset, shoulder_offset, rounding);
            assert_near3(hand_offset, shoulder_offset, rounding);
            worst_shoulder = fmax(worst_shoulder, mf_v3_length(shoulder_offset));
        }
        worst_neck = fmax(worst_neck, mf_v3_distance(fk.joints[MF_JOINT_NECK], truth->joints[MF_JOINT_NECK]));
        double head_offset[3], neck_offset[3];
        mf_v3_sub(head_offset, fk.ends[MF_END_HEAD_TOP], truth->ends[MF_END_HEAD_TOP]);
        mf_v3_sub(neck_offset, fk.joints[MF_JOINT_NECK], truth->joints[MF_JOINT_NECK]);
        mf_v3_sub(head_offset, head_offset, neck_offset);
        worst_head_top = fmax(worst_head_top, mf_v3_length(head_offset));
    }
    /* The README's figures for the spine and neck bend: 34 mm, 24 mm, 15 mm at most. */
    assert_true(worst_shoulder < 0.035);
    assert_true(worst_neck < 0.025);
    assert_true(worst_head_top < 0.016);
    assert_true(worst_shoulder > 0.005); /* the data really does bend, so the check above is not vacuous */
    mf_motion_free(motion);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_names_round_trip),
        cmocka_unit_test(test_tree_is_the_papers),
        cmocka_unit_test(test_identity_pose_moves_nothing),
        cmocka_unit_test(test_torso_turns_about_its_centre_and_translates),
        cmocka_unit_test(test_child_joint_is_carried_by_parent),
        cmocka_unit_test(test_global_rotations_match_the_relative_chain),
        cmocka_unit_test(test_nearly_unit_quaternions_only_rotate),
        cmocka_unit_test(test_ends_only_where_the_rest_rig_has_them),
        cmocka_unit_test(test_forward_kinematics_reproduces_cesiumman),
    };
    return MF_TEST_RUN(tests);
}
