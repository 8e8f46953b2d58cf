/* Tests for the interpolation stage (interpolate.c): output timing, vertex
 * binding against brute force, rigid versus linear mid-frames, joint
 * blending, and thread-count independence. */
#include "test_support.h"

#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "base/mathx.h"
#include "interp/interp_internal.h"
#include "tools/synth_internal.h"

/* ------------------------------------------------------------ timing */

static void test_factor_timing_places_two_midframes_per_pair(void **state)
{
    (void)state;
    mf_rate rate;
    mf_rate_from_factor(3, &rate);
    assert_int_equal(mf_rate_output_count(&rate, 0), 0);
    assert_int_equal(mf_rate_output_count(&rate, 1), 1);
    assert_int_equal(mf_rate_output_count(&rate, 16), 46); /* 15 pairs x 3 + the last input */
    for (uint64_t k = 0; k < 46; k++) {
        uint64_t input;
        double s;
        int is_input;
        mf_rate_locate(&rate, k, &input, &s, &is_input);
        assert_int_equal(input, k / 3);
        assert_int_equal(is_input, k % 3 == 0);
        assert_true(fabs(s - (double)(k % 3) / 3.0) < 1e-15);
    }
    uint64_t last;
    double s_last;
    mf_rate_locate(&rate, 45, &last, &s_last, NULL);
    assert_int_equal(last, 15);
    assert_true(s_last == 0.0);
}

static void test_fps_timing_handles_any_ratio(void **state)
{
    (void)state;
    mf_rate rate;
    mf_error err;
    assert_int_equal(mf_rate_from_fps(25, 60, &rate, &err), MF_OK);
    assert_int_equal(rate.step_num, 5);
    assert_int_equal(rate.step_den, 12);
    /* One second of input (26 frames, times 0..25) gives 60 intervals at 60 fps. */
    assert_int_equal(mf_rate_output_count(&rate, 26), 61);
    size_t on_inputs = 0;
    for (uint64_t k = 0; k < 61; k++) {
        uint64_t input;
        double s;
        int is_input;
        mf_rate_locate(&rate, k, &input, &s, &is_input);
        double time = (double)k * 25.0 / 60.0;
        assert_true(fabs((double)input + s - time) < 1e-12);
        assert_true(s >= 0 && s < 1);
        assert_int_equal(is_input, s == 0.0);
        on_inputs += (size_t)is_input;
    }
    assert_int_equal(on_inputs, 6); /* k = 0, 12, 24, 36, 48, 60 */
    /* 30000/1001 fps in, 60 out: still a ratio, output ends at the last input. */
    assert_int_equal(mf_rate_from_fps(29.97, 59.94, &rate, &err), MF_OK);
    assert_int_equal(rate.step_num, 1);
    assert_int_equal(rate.step_den, 2);
    assert_int_equal(mf_rate_from_fps(0, 30, &rate, &err), MF_ERROR_INVALID);
    assert_int_equal(mf_rate_from_fps(30, -1, &rate, &err), MF_ERROR_INVALID);
    assert_int_equal(mf_rate_from_fps(NAN, 30, &rate, &err), MF_ERROR_INVALID);
    /* Down-conversion works too: 60 -> 25 keeps every 12/5-th frame. */
    assert_int_equal(mf_rate_from_fps(60, 25, &rate, &err), MF_OK);
    assert_int_equal(mf_rate_output_count(&rate, 61), 26);
}

static void test_timing_does_not_overflow_on_long_sequences(void **state)
{
    (void)state;
    mf_rate rate;
    assert_int_equal(mf_rate_from_fps(999.999999, 1000, &rate, NULL), MF_OK);
    uint64_t k = (uint64_t)4000000000u;
    uint64_t input;
    double s;
    mf_rate_locate(&rate, k, &input, &s, NULL);
    double time = (double)k * 999.999999 / 1000.0;
    assert_true(fabs((double)input + s - time) < 1e-3);
}

/* ------------------------------------------------------------ a body */

/* A rest rig with the left arm straight along +x from the shoulder. */
static void make_rig(mf_rig *rig)
{
    memset(rig, 0, sizeof *rig);
    const double joints[MF_JOINT_COUNT][3] = {
        {0, 0, 0},        /* torso_center */
        {0, 0.5, 0},      /* neck */
        {0.2, 0.45, 0},   /* left_shoulder */
        {0.5, 0.45, 0},   /* left_elbow */
        {-0.2, 0.45, 0},  /* right_shoulder */
        {-0.5, 0.45, 0},  /* right_elbow */
        {0.1, -0.1, 0},   /* left_hip */
        {0.1, -0.5, 0},   /* left_knee */
        {-0.1, -0.1, 0},  /* right_hip */
        {-0.1, -0.5, 0},  /* right_knee */
    };
    memcpy(rig->joints, joints, sizeof joints);
    const double hand[3] = {0.8, 0.45, 0};
    memcpy(rig->ends[MF_END_LEFT_HAND], hand, sizeof hand);
    rig->has_end[MF_END_LEFT_HAND] = 1;
}

/* Reference points filling the left arm (a square rod of half-width 0.06
 * along x from 0.1 to 0.82), spacing 0.01, labelled torso / upper arm /
 * forearm by the shoulder and elbow planes; as voxels would be. */
static size_t make_arm_reference(double **out_points, uint8_t **out_labels)
{
    const double step = 0.01;
    size_t capacity = 80 * 13 * 13, count = 0;
    double *points = malloc(3 * capacity * sizeof *points);
    uint8_t *labels = malloc(capacity);
    assert_non_null(points);
    assert_non_null(labels);
    for (int i = 0; i <= 72; i++) {
        for (int j = -6; j <= 6; j++) {
            for (int k = -6; k <= 6; k++) {
                double x = 0.1 + i * step;
                points[3 * count + 0] = x;
                points[3 * count + 1] = 0.45 + j * step;
                points[3 * count + 2] = k * step;
                labels[count] = x < 0.2 ? MF_SEGMENT_TORSO
                                : x < 0.5 ? MF_SEGMENT_LEFT_UPPER_ARM
                                          : MF_SEGMENT_LEFT_FOREARM;
                count++;
            }
        }
    }
    *out_points = points;
    *out_labels = labels;
    return count;
}

/* Vertices on the arm's surface: rings of 8 at radius 0.06 every 0.005 in x,
 * plus the axis end point (the "hand") as the last vertex. Triangles join
 * consecutive rings. */
#define RING 8
static mf_mesh *make_arm_mesh(void)
{
    const int rings = 121; /* x = 0.2 .. 0.8 */
    mf_mesh *mesh = NULL;
    assert_int_equal(mf_mesh_create(rings * RING + 1, (rings - 1) * RING * 2, 1, &mesh, NULL), MF_OK);
    for (int r = 0; r < rings; r++) {
        for (int a = 0; a < RING; a++) {
            float *p = mesh->positions + 3 * (r * RING + a);
            double angle = 2 * MF_PI * a / RING;
            p[0] = (float)(0.2 + 0.005 * r);
            p[1] = (float)(0.45 + 0.06 * cos(angle));
            p[2] = (float)(0.06 * sin(angle));
            uint8_t *c = mesh->colors + 3 * (r * RING + a);
            c[0] = (uint8_t)r;
            c[1] = (uint8_t)a;
            c[2] = 7;
        }
    }
    float *hand = mesh->positions + 3 * (rings * RING);
    hand[0] = 0.8f;
    hand[1] = 0.45f;
    hand[2] = 0.0f;
    memset(mesh->colors + 3 * (rings * RING), 200, 3);
    uint32_t t = 0;
    for (int r = 0; r + 1 < rings; r++) {
        for (int a = 0; a < RING; a++) {
            uint32_t v00 = (uint32_t)(r * RING + a), v01 = (uint32_t)(r * RING + (a + 1) % RING);
            uint32_t v10 = v00 + RING, v11 = v01 + RING;
            uint32_t *tri = mesh->triangles + 3 * t;
            tri[0] = v00; tri[1] = v10; tri[2] = v11;
            tri[3] = v00; tri[4] = v11; tri[5] = v01;
            t += 2;
        }
    }
    return mesh;
}

static mf_binding *bind_arm(const mf_mesh *mesh, double blend_width)
{
    double *points;
    uint8_t *labels;
    size_t count = make_arm_reference(&points, &labels);
    mf_binding_options options = {blend_width};
    mf_binding *binding = NULL;
    mf_error err;
    assert_int_equal(mf_binding_compute(mesh, points, labels, count, &options, &binding, &err), MF_OK);
    free(points);
    free(labels);
    return binding;
}

static double vertex_distance(const float *positions, uint32_t v, const double point[3])
{
    const double p[3] = {positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]};
    return mf_v3_distance(p, point);
}

/* ------------------------------------------------------------ tests */

static void test_rigid_keeps_a_turning_limb_long_and_linear_shortens_it(void **state)
{
    (void)state;
    mf_rig rig;
    make_rig(&rig);
    mf_mesh *mesh = make_arm_mesh();
    mf_binding *binding = bind_arm(mesh, 0.0);
    uint32_t hand = mesh->vertex_count - 1;
    assert_int_equal(binding->segments[hand], MF_SEGMENT_LEFT_FOREARM);

    mf_pose start, end;
    mf_pose_set_identity(&start);
    mf_pose_set_identity(&end);
    const double z_axis[3] = {0, 0, 1};
    mf_quat_from_axis_angle(end.rotations[MF_SEGMENT_LEFT_UPPER_ARM], z_axis, MF_PI / 2);
    mf_quat_from_axis_angle(end.rotations[MF_SEGMENT_LEFT_FOREARM], z_axis, MF_PI / 2);

    float *out = malloc(3 * mesh->vertex_count * sizeof *out);
    const double *shoulder = rig.joints[MF_JOINT_LEFT_SHOULDER];
    const double length = 0.6;
    mf_interpolate_options rigid = {.mode = MF_INTERP_RIGID}, linear = {.mode = MF_INTERP_LINEAR};

    /* End point: the arm points straight up, for both modes. */
    mf_interpolate_positions(mesh, binding, &rig, NULL, &start, &end, NULL, 1.0, &rigid, out);
    assert_true(fabs(out[3 * hand] - 0.2) < 1e-5 && fabs(out[3 * hand + 1] - 1.05) < 1e-5);

    for (int step = 1; step < 4; step++) {
        double s = step / 4.0;
        mf_interpolate_positions(mesh, binding, &rig, NULL, &start, &end, NULL, s, &rigid, out);
        double rigid_length = vertex_distance(out, hand, shoulder);
        assert_true(fabs(rigid_length / length - 1) < 0.02);
        mf_interpolate_positions(mesh, binding, &rig, NULL, &start, &end, NULL, s, &linear, out);
        double linear_length = vertex_distance(out, hand, shoulder);
        if (step == 2) /* the chord's midpoint of a quarter turn: cos(45 deg) */
            assert_true(fabs(linear_length / length - cos(MF_PI / 4)) < 0.01);
        assert_true(linear_length < rigid_length);
    }
    free(out);
    mf_binding_free(binding);
    mf_mesh_free(mesh);
}

/* A tracker cannot see a limb's twist about its own axis. With a 90 degree
 * swing plus an arbitrary 60 degree twist, the mid-frame's hand must still
 * lie on the great circle of the swing, halfway, and the arm's surface ring
 * must be turned by half the twist. */
static void test_rigid_swings_the_bone_along_the_great_circle_whatever_the_twist(void **state)
{
    (void)state;
    mf_rig rig;
    make_rig(&rig);
    mf_mesh *mesh = make_arm_mesh();
    mf_binding *binding = bind_arm(mesh, 0.0);
    uint32_t hand = mesh->vertex_count - 1;
    mf_pose start, end;
    mf_pose_set_identity(&start);
    mf_pose_set_identity(&end);
    const double z_axis[3] = {0, 0, 1}, x_axis[3] = {1, 0, 0};
    double swing[4], twist[4];
    mf_quat_from_axis_angle(swing, z_axis, MF_PI / 2);
    mf_quat_from_axis_angle(twist, x_axis, MF_PI / 3); /* about the rest bone, applied first */
    for (int s = MF_SEGMENT_LEFT_UPPER_ARM; s <= MF_SEGMENT_LEFT_FOREARM; s++)
        mf_quat_multiply(end.rotations[s], swing, twist);
    float *out = malloc(3 * mesh->vertex_count * sizeof *out);
    mf_interpolate_positions(mesh, binding, &rig, NULL, &start, &end, NULL, 0.5, NULL, out);
    const double *shoulder = rig.joints[MF_JOINT_LEFT_SHOULDER];
    double hand_direction[3] = {out[3 * hand] - shoulder[0], out[3 * hand + 1] - shoulder[1],
                                out[3 * hand + 2] - shoulder[2]};
    assert_true(fabs(mf_v3_normalize(hand_direction) - 0.6) < 1e-5);
    assert_true(fabs(hand_direction[0] - cos(MF_PI / 4)) < 1e-5);
    assert_true(fabs(hand_direction[1] - sin(MF_PI / 4)) < 1e-5);
    assert_true(fabs(hand_direction[2]) < 1e-5);
    /* The pose itself: the elbow on the great circle too. */
    mf_pose half;
    mf_rig posed;
    mf_pose_interpolate(&rig, &start, &end, 0.5, &half);
    mf_pose_apply_rig(&rig, &half, &posed);
    assert_true(fabs(posed.joints[MF_JOINT_LEFT_ELBOW][2]) < 1e-9);
    assert_true(fabs(posed.ends[MF_END_LEFT_HAND][2]) < 1e-9);
    /* Half of the twist: the upper arm turned by swing(45) * twist(30). */
    double expected[4], swing_half[4], twist_half[4];
    mf_quat_from_axis_angle(swing_half, z_axis, MF_PI / 4);
    mf_quat_from_axis_angle(twist_half, x_axis, MF_PI / 6);
    mf_quat_multiply(expected, swing_half, twist_half);
    double dot = 0;
    for (int i = 0; i < 4; i++)
        dot += expected[i] * half.rotations[MF_SEGMENT_LEFT_UPPER_ARM][i];
    assert_true(fabs(fabs(dot) - 1) < 1e-9);
    /* Out of the plane if the whole rotation were slerped instead. */
    double whole[4], identity[4], moved[3];
    const double bone[3] = {0.6, 0, 0};
    mf_quat_identity(identity);
    mf_quat_slerp(whole, identity, end.rotations[MF_SEGMENT_LEFT_UPPER_ARM], 0.5);
    mf_quat_rotate(whole, bone, moved);
    assert_true(fabs(moved[2]) > 0.05);
    free(out);
    mf_binding_free(binding);
    mf_mesh_free(mesh);
}

/* q and -q are one rotation: a torso turned by 10 deg but given as -q, and a
 * forearm likewise, turn by 5 deg at s = 1/2, as the same poses given as +q
 * do (the long way round would be 175 deg). */
static void test_pose_interpolate_turns_a_negated_rotation_the_short_way(void **state)
{
    (void)state;
    mf_rig rig;
    make_rig(&rig);
    const double y_axis[3] = {0, 1, 0}, z_axis[3] = {0, 0, 1};
    mf_pose start, positive, negative;
    mf_pose_set_identity(&start);
    mf_pose_set_identity(&positive);
    mf_quat_from_axis_angle(positive.rotations[MF_SEGMENT_TORSO], y_axis, 10 * MF_PI / 180);
    mf_quat_from_axis_angle(positive.rotations[MF_SEGMENT_LEFT_FOREARM], z_axis, 10 * MF_PI / 180);
    negative = positive;
    for (int i = 0; i < 4; i++) {
        negative.rotations[MF_SEGMENT_TORSO][i] = -positive.rotations[MF_SEGMENT_TORSO][i];
        negative.rotations[MF_SEGMENT_LEFT_FOREARM][i] = -positive.rotations[MF_SEGMENT_LEFT_FOREARM][i];
    }
    mf_pose half_positive, half_negative;
    mf_pose_interpolate(&rig, &start, &positive, 0.5, &half_positive);
    mf_pose_interpolate(&rig, &start, &negative, 0.5, &half_negative);
    const int segments[2] = {MF_SEGMENT_TORSO, MF_SEGMENT_LEFT_FOREARM};
    for (int k = 0; k < 2; k++) {
        const double *q = half_negative.rotations[segments[k]], *p = half_positive.rotations[segments[k]];
        double angle = 2 * acos(fmin(1.0, fabs(q[0]))) * 180 / MF_PI; /* of q or -q: the short way */
        double turned = 2 * atan2(sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]), q[0]) * 180 / MF_PI;
        print_message("%s at s = 1/2: %.6f deg (as -q), quaternion angle %.6f deg\n",
                      mf_segment_name(segments[k]), angle, turned);
        assert_true(fabs(angle - 5) < 1e-9);
        assert_true(fabs(fabs(turned) - 5) < 1e-9 || fabs(fabs(turned) - 355) < 1e-9);
        double dot = 0;
        for (int i = 0; i < 4; i++)
            dot += p[i] * q[i];
        assert_true(fabs(fabs(dot) - 1) < 1e-12);
    }
    /* The posed joints agree to rounding. */
    mf_rig posed_positive, posed_negative;
    mf_pose_apply_rig(&rig, &half_positive, &posed_positive);
    mf_pose_apply_rig(&rig, &half_negative, &posed_negative);
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        assert_true(mf_v3_distance(posed_positive.joints[j], posed_negative.joints[j]) < 1e-12);
    assert_true(mf_v3_distance(posed_positive.ends[MF_END_LEFT_HAND], posed_negative.ends[MF_END_LEFT_HAND]) < 1e-12);
}

/* The end-point correction: none at s = 0, all of it at s = 1 (x2 + d),
 * and in between the fraction s of it, turned with the limb on the arc
 * (s R(s) R(1)^-1 d) and straight on the chord (s d). */
static void test_correction_grows_with_s_and_turns_with_the_limb(void **state)
{
    (void)state;
    mf_rig rig;
    make_rig(&rig);
    mf_mesh *mesh = make_arm_mesh();
    mf_binding *binding = bind_arm(mesh, 0.02);
    mf_pose start, end;
    mf_pose_set_identity(&start);
    mf_pose_set_identity(&end);
    const double z_axis[3] = {0, 0, 1};
    mf_quat_from_axis_angle(end.rotations[MF_SEGMENT_LEFT_UPPER_ARM], z_axis, MF_PI / 2);
    mf_quat_from_axis_angle(end.rotations[MF_SEGMENT_LEFT_FOREARM], z_axis, MF_PI / 2);
    const size_t n = 3 * (size_t)mesh->vertex_count;
    float *plain = malloc(n * sizeof *plain), *refined = malloc(n * sizeof *refined);
    float *correction = malloc(n * sizeof *correction);
    assert_non_null(plain);
    assert_non_null(refined);
    assert_non_null(correction);
    /* At t2 the arm points up (+y): a 1 cm push along the bone, +y, for every vertex. */
    for (size_t v = 0; v < mesh->vertex_count; v++) {
        correction[3 * v] = 0.0f;
        correction[3 * v + 1] = 0.01f;
        correction[3 * v + 2] = 0.0f;
    }
    mf_interpolate_options rigid = {.mode = MF_INTERP_RIGID}, linear = {.mode = MF_INTERP_LINEAR};
    uint32_t hand = mesh->vertex_count - 1; /* a forearm vertex, far from any joint */
    assert_true(binding->partner_weights[hand] == 0.0f);
    for (int mode = 0; mode < 2; mode++) {
        const mf_interpolate_options *options = mode == 0 ? &rigid : &linear;
        for (int step = 0; step <= 4; step++) {
            double s = step / 4.0;
            mf_interpolate_positions(mesh, binding, &rig, NULL, &start, &end, NULL, s, options, plain);
            mf_interpolate_positions_refined(mesh, binding, &rig, NULL, &start, &end, NULL, s, options, NULL, refined);
            assert_memory_equal(plain, refined, n * sizeof *plain);
            mf_interpolate_positions_refined(mesh, binding, &rig, NULL, &start, &end, NULL, s, options, correction,
                                             refined);
            double added[3];
            for (int k = 0; k < 3; k++)
                added[k] = refined[3 * hand + k] - plain[3 * hand + k];
            /* On the arc the push follows the bone, turned 90 s degrees from +x at s;
             * on the chord it stays +y. */
            double angle = mode == 0 ? MF_PI / 2 * s : MF_PI / 2;
            double expected[3] = {0.01 * s * cos(angle), 0.01 * s * sin(angle), 0};
            for (int k = 0; k < 3; k++)
                assert_true(fabs(added[k] - expected[k]) < 1e-6);
        }
    }
    /* At s = 1 every vertex is x2 + d, blended vertices too. */
    mf_interpolate_positions(mesh, binding, &rig, NULL, &start, &end, NULL, 1.0, &rigid, plain);
    mf_interpolate_positions_refined(mesh, binding, &rig, NULL, &start, &end, NULL, 1.0, &rigid, correction, refined);
    for (size_t i = 0; i < n; i++)
        assert_true(fabsf(refined[i] - (plain[i] + correction[i])) < 1e-6f);
    free(plain);
    free(refined);
    free(correction);
    mf_binding_free(binding);
    mf_mesh_free(mesh);
}

static void test_midframe_keeps_triangles_colours_and_endpoints(void **state)
{
    (void)state;
    mf_rig rig;
    make_rig(&rig);
    mf_mesh *mesh = make_arm_mesh();
    mf_binding *binding = bind_arm(mesh, 0.02);
    mf_pose start, end;
    mf_pose_set_identity(&start);
    mf_pose_set_identity(&end);
    const double axis[3] = {0.3, 0.2, 1};
    mf_quat_from_axis_angle(start.rotations[MF_SEGMENT_LEFT_FOREARM], axis, 0.3);
    mf_quat_from_axis_angle(end.rotations[MF_SEGMENT_LEFT_FOREARM], axis, 1.2);
    mf_quat_from_axis_angle(end.rotations[MF_SEGMENT_TORSO], axis, 0.2);
    end.translation[0] = 0.1;
    for (int mode = 0; mode < 2; mode++) {
        mf_interpolate_options options = {.mode = (mf_interp_mode)mode};
        mf_mesh *at_start = NULL, *at_end = NULL, *rigid_end = NULL;
        mf_error err;
        assert_int_equal(
            mf_interpolate_mesh(mesh, binding, &rig, NULL, &start, &end, NULL, 0.0, &options, &at_start, &err), MF_OK);
        assert_int_equal(
            mf_interpolate_mesh(mesh, binding, &rig, NULL, &start, &end, NULL, 1.0, &options, &at_end, &err), MF_OK);
        mf_interpolate_options rigid = {.mode = MF_INTERP_RIGID};
        assert_int_equal(
            mf_interpolate_mesh(mesh, binding, &rig, NULL, &start, &end, NULL, 1.0, &rigid, &rigid_end, &err), MF_OK);
        assert_int_equal(at_start->vertex_count, mesh->vertex_count);
        assert_int_equal(at_start->triangle_count, mesh->triangle_count);
        assert_memory_equal(at_start->triangles, mesh->triangles, 3 * sizeof(uint32_t) * mesh->triangle_count);
        assert_memory_equal(at_start->colors, mesh->colors, 3 * (size_t)mesh->vertex_count);
        for (uint32_t i = 0; i < 3 * mesh->vertex_count; i++) {
            assert_true(fabsf(at_start->positions[i] - mesh->positions[i]) < 1e-6f);
            /* s = 1 is the mesh moved to t2, the same on the arc and the chord. */
            assert_true(fabsf(at_end->positions[i] - rigid_end->positions[i]) < 1e-6f);
        }
        mf_mesh_free(at_start);
        mf_mesh_free(at_end);
        mf_mesh_free(rigid_end);
    }
    mf_binding_free(binding);
    mf_mesh_free(mesh);
}

/* The largest ratio of an edge's length after and before the motion. */
/* Poses of a motion whose angles (about z for the upper arm, about x for the
 * torso) and torso translation follow angle(t) = a t + b t^2. */
static void accelerating_pose(double t, mf_pose *out)
{
    const double z_axis[3] = {0, 0, 1}, x_axis[3] = {1, 0, 0};
    double angle = 0.3 * t + 0.1 * t * t;
    mf_pose_set_identity(out);
    for (int s = MF_SEGMENT_LEFT_UPPER_ARM; s <= MF_SEGMENT_LEFT_FOREARM; s++)
        mf_quat_from_axis_angle(out->rotations[s], z_axis, angle);
    mf_quat_from_axis_angle(out->rotations[MF_SEGMENT_TORSO], x_axis, 0.5 * angle);
    for (int a = 0; a < 3; a++)
        out->translation[a] = (a + 1) * angle;
}

static double rotation_gap(const double a[4], const double b[4])
{
    double dot = fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]);
    return 2 * acos(dot < 1 ? dot : 1);
}

/* Catmull-Rom through the neighbouring inputs reproduces a motion that
 * speeds up (quadratic in time) exactly; the constant-speed path is off by
 * the acceleration. Both pass through the pair's own poses at 0 and 1. */
static void test_smooth_timing_follows_an_accelerating_motion(void **state)
{
    (void)state;
    mf_rig rig;
    make_rig(&rig);
    mf_pose before, a, b, after, truth, smooth, constant;
    accelerating_pose(-1, &before);
    accelerating_pose(0, &a);
    accelerating_pose(1, &b);
    accelerating_pose(2, &after);
    for (int k = 0; k <= 4; k++) {
        double s = k / 4.0;
        accelerating_pose(s, &truth);
        mf_pose_interpolate_smooth(&rig, &before, &a, &b, &after, s, &smooth);
        mf_pose_interpolate(&rig, &a, &b, s, &constant);
        for (int seg = 0; seg < MF_SEGMENT_COUNT; seg++)
            assert_true(rotation_gap(smooth.rotations[seg], truth.rotations[seg]) < 1e-9);
        for (int c = 0; c < 3; c++)
            assert_true(fabs(smooth.translation[c] - truth.translation[c]) < 1e-9);
        double off = rotation_gap(constant.rotations[MF_SEGMENT_LEFT_UPPER_ARM],
                                  truth.rotations[MF_SEGMENT_LEFT_UPPER_ARM]);
        if (k == 0 || k == 4)
            assert_true(off < 1e-9);
        else
            assert_true(off > 0.01); /* 0.1 s (1 - s) radians */
    }
}

/* Without neighbours the smooth path is the constant-speed one; with one
 * neighbour missing, that side keeps the pair's own speed. */
static void test_smooth_timing_without_neighbours_is_the_constant_path(void **state)
{
    (void)state;
    mf_rig rig;
    make_rig(&rig);
    mf_pose a, b, after, smooth, constant;
    accelerating_pose(0, &a);
    accelerating_pose(1, &b);
    accelerating_pose(2, &after);
    for (int k = 0; k <= 4; k++) {
        double s = k / 4.0;
        mf_pose_interpolate_smooth(&rig, NULL, &a, &b, NULL, s, &smooth);
        mf_pose_interpolate(&rig, &a, &b, s, &constant);
        assert_memory_equal(&smooth, &constant, sizeof smooth);
        /* After only: still exact at both ends, and between the constant path
         * and the accelerating truth. */
        mf_pose_interpolate_smooth(&rig, NULL, &a, &b, &after, s, &smooth);
        const int arm = MF_SEGMENT_LEFT_UPPER_ARM;
        mf_pose truth;
        accelerating_pose(s, &truth);
        double to_truth = rotation_gap(smooth.rotations[arm], truth.rotations[arm]);
        double to_constant = rotation_gap(constant.rotations[arm], truth.rotations[arm]);
        assert_true(to_truth <= to_constant + 1e-12);
        if (k == 0 || k == 4)
            assert_true(rotation_gap(smooth.rotations[arm], (k == 0 ? &a : &b)->rotations[arm]) < 1e-9);
    }
}

/* The mid-frame positions use the smooth path when the options carry the
 * neighbours, and end exactly on the pair's poses. */
static void test_smooth_timing_in_midframe_positions(void **state)
{
    (void)state;
    mf_rig rig;
    make_rig(&rig);
    mf_mesh *mesh = make_arm_mesh();
    mf_binding *binding = bind_arm(mesh, 0.0);
    mf_pose before, a, b, after;
    accelerating_pose(-1, &before);
    accelerating_pose(0, &a);
    accelerating_pose(1, &b);
    accelerating_pose(2, &after);
    size_t n = 3 * (size_t)mesh->vertex_count;
    float *smooth = malloc(n * sizeof *smooth), *constant = malloc(n * sizeof *constant);
    mf_interpolate_options with = {0};
    mf_interpolate_options without = {.timing = MF_INTERP_TIMING_CONSTANT};
    for (int k = 0; k <= 2; k++) {
        mf_interpolate_positions(mesh, binding, &rig, &before, &a, &b, &after, k / 2.0, &with, smooth);
        mf_interpolate_positions(mesh, binding, &rig, &before, &a, &b, &after, k / 2.0, &without, constant);
        double largest = 0;
        for (size_t i = 0; i < n; i++)
            largest = fmax(largest, fabs(smooth[i] - constant[i]));
        if (k == 1)
            assert_true(largest > 1e-3);
        else
            assert_true(largest < 1e-5);
    }
    free(smooth);
    free(constant);
    mf_binding_free(binding);
    mf_mesh_free(mesh);
}

static double largest_stretch(const mf_mesh *mesh, const float *positions)
{
    double largest = 0;
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        for (int e = 0; e < 3; e++) {
            uint32_t a = mesh->triangles[3 * t + e], b = mesh->triangles[3 * t + (e + 1) % 3];
            const double pa[3] = {positions[3 * a], positions[3 * a + 1], positions[3 * a + 2]};
            const double ra[3] = {mesh->positions[3 * a], mesh->positions[3 * a + 1], mesh->positions[3 * a + 2]};
            largest = fmax(largest, vertex_distance(positions, b, pa) / vertex_distance(mesh->positions, b, ra));
        }
    }
    return largest;
}

static void test_joint_blend_closes_the_tear_and_keeps_the_ring_round(void **state)
{
    (void)state;
    mf_rig rig;
    make_rig(&rig);
    mf_mesh *mesh = make_arm_mesh();
    mf_binding *hard = bind_arm(mesh, 0.0);
    mf_binding *blended = bind_arm(mesh, 0.04);
    /* Bend the elbow by 90 degrees: the forearm turns, the upper arm stays. */
    mf_pose start, end;
    mf_pose_set_identity(&start);
    mf_pose_set_identity(&end);
    const double z_axis[3] = {0, 0, 1};
    mf_quat_from_axis_angle(end.rotations[MF_SEGMENT_LEFT_FOREARM], z_axis, MF_PI / 2);
    float *out_hard = malloc(3 * mesh->vertex_count * sizeof(float));
    float *out_blended = malloc(3 * mesh->vertex_count * sizeof(float));
    mf_interpolate_positions(mesh, hard, &rig, NULL, &start, &end, NULL, 1.0, NULL, out_hard);
    mf_interpolate_positions(mesh, blended, &rig, NULL, &start, &end, NULL, 1.0, NULL, out_blended);
    /* Hard assignment tears the outside of the bend open: one ring of edges
     * spans the gap the forearm's turn opens; blending spreads the turn. */
    double hard_stretch = largest_stretch(mesh, out_hard);
    double blended_stretch = largest_stretch(mesh, out_blended);
    print_message("largest edge stretch: hard %.2f, blended %.2f\n", hard_stretch, blended_stretch);
    assert_true(hard_stretch > 5.0);
    assert_true(blended_stretch < 0.5 * hard_stretch);

    /* Both motions turn about the elbow, so dual-quaternion blending keeps
     * every blended vertex at its distance from the elbow (linear blending
     * would pull the boundary ring in by 1 - cos 45 deg = 29%). */
    const double *elbow = rig.joints[MF_JOINT_LEFT_ELBOW];
    size_t blended_count = 0, half_weights = 0;
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        if (blended->partner_weights[v] <= 0)
            continue;
        blended_count++;
        half_weights += blended->partner_weights[v] > 0.4f;
        assert_true(blended->partners[v] == MF_SEGMENT_LEFT_FOREARM ||
                    blended->partners[v] == MF_SEGMENT_LEFT_UPPER_ARM ||
                    blended->partners[v] == MF_SEGMENT_TORSO);
        double before = vertex_distance(mesh->positions, v, elbow);
        double after = vertex_distance(out_blended, v, elbow);
        if (blended->partners[v] != MF_SEGMENT_TORSO && blended->segments[v] != MF_SEGMENT_TORSO)
            assert_true(fabs(after / before - 1) < 1e-5);
    }
    assert_true(blended_count > 0);
    assert_true(half_weights > 0);
    free(out_hard);
    free(out_blended);
    mf_binding_free(hard);
    mf_binding_free(blended);
    mf_mesh_free(mesh);
}

/* The dual-quaternion blend's sign fix, probed: a forearm bent 90 deg at the
 * elbow, its rotation given once as q and once as -q, in the chord mode
 * (MF_INTERP_LINEAR, where a segment's motion keeps the sign the pose gave
 * it). The blended vertices at the elbow must land on the same points: DQS
 * blends the upper arm's identity with q or -q along the short way. */
static void test_joint_blend_is_the_same_for_q_and_minus_q(void **state)
{
    (void)state;
    mf_rig rig;
    make_rig(&rig);
    mf_mesh *mesh = make_arm_mesh();
    mf_binding *blended = bind_arm(mesh, 0.04);
    mf_pose start, positive, negative;
    mf_pose_set_identity(&start);
    mf_pose_set_identity(&positive);
    const double z_axis[3] = {0, 0, 1};
    mf_quat_from_axis_angle(positive.rotations[MF_SEGMENT_LEFT_FOREARM], z_axis, MF_PI / 2);
    negative = positive;
    for (int i = 0; i < 4; i++)
        negative.rotations[MF_SEGMENT_LEFT_FOREARM][i] = -positive.rotations[MF_SEGMENT_LEFT_FOREARM][i];
    mf_interpolate_options options;
    mf_interpolate_options_default(&options);
    options.mode = MF_INTERP_LINEAR;
    float *out_positive = malloc(3 * mesh->vertex_count * sizeof(float));
    float *out_negative = malloc(3 * mesh->vertex_count * sizeof(float));
    const double fractions[2] = {0.5, 1.0};
    for (int f = 0; f < 2; f++) {
        mf_interpolate_positions(mesh, blended, &rig, NULL, &start, &positive, NULL, fractions[f], &options, out_positive);
        mf_interpolate_positions(mesh, blended, &rig, NULL, &start, &negative, NULL, fractions[f], &options, out_negative);
        double worst = 0;
        size_t blended_count = 0;
        for (uint32_t v = 0; v < mesh->vertex_count; v++) {
            blended_count += blended->partner_weights[v] > 0;
            for (int a = 0; a < 3; a++)
                worst = fmax(worst, fabs((double)out_positive[3 * v + a] - (double)out_negative[3 * v + a]));
        }
        print_message("s = %.1f: %zu blended vertices, largest difference between q and -q %.3g\n", fractions[f],
                      blended_count, worst);
        assert_true(blended_count > 0);
        assert_true(worst < 1e-6);
    }
    free(out_positive);
    free(out_negative);
    mf_binding_free(blended);
    mf_mesh_free(mesh);
}

/* xorshift: a fixed pseudo-random stream for the brute-force comparison. */
static double next_random(uint64_t *state)
{
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    return (double)(*state >> 11) / 9007199254740992.0;
}

static void test_binding_matches_brute_force(void **state)
{
    (void)state;
    uint64_t seed = 0x9E3779B97F4A7C15ull;
    const size_t count = 3000;
    double *points = malloc(3 * count * sizeof *points);
    uint8_t *labels = malloc(count);
    for (size_t i = 0; i < count; i++) {
        /* Labels in slabs along x, so adjacent segments meet at planes. */
        for (int a = 0; a < 3; a++)
            points[3 * i + a] = next_random(&seed) * (a == 0 ? 2.0 : 0.5);
        labels[i] = (uint8_t)(points[3 * i] < 0.7 ? MF_SEGMENT_TORSO
                              : points[3 * i] < 1.4 ? MF_SEGMENT_LEFT_UPPER_ARM
                                                    : MF_SEGMENT_LEFT_FOREARM);
        if (i % 97 == 0)
            labels[i] = MF_SEGMENT_HEAD; /* scattered, far from any joint boundary */
    }
    mf_mesh *mesh = NULL;
    const uint32_t vertices = 2000;
    assert_int_equal(mf_mesh_create(vertices, 0, 0, &mesh, NULL), MF_OK);
    for (uint32_t v = 0; v < vertices; v++) {
        /* Some queries lie well outside the points' box. */
        mesh->positions[3 * v + 0] = (float)(next_random(&seed) * 3.0 - 0.5);
        mesh->positions[3 * v + 1] = (float)(next_random(&seed) * 1.5 - 0.5);
        mesh->positions[3 * v + 2] = (float)(next_random(&seed) * 1.5 - 0.5);
    }
    const double width = 0.08;
    mf_binding_options options = {width};
    mf_binding *binding = NULL;
    assert_int_equal(mf_binding_compute(mesh, points, labels, count, &options, &binding, NULL), MF_OK);
    for (uint32_t v = 0; v < vertices; v++) {
        const double q[3] = {mesh->positions[3 * v], mesh->positions[3 * v + 1], mesh->positions[3 * v + 2]};
        double best[MF_SEGMENT_COUNT];
        double nearest = INFINITY;
        int nearest_label = -1;
        for (int s = 0; s < MF_SEGMENT_COUNT; s++)
            best[s] = INFINITY;
        for (size_t i = 0; i < count; i++) {
            double d = mf_v3_distance(q, points + 3 * i);
            if (d < best[labels[i]])
                best[labels[i]] = d;
            if (d < nearest) {
                nearest = d;
                nearest_label = labels[i];
            }
        }
        assert_int_equal(binding->segments[v], nearest_label);
        /* The partner: the adjacent segment (parent or child) with the nearest point. */
        int partner = nearest_label;
        double partner_distance = INFINITY;
        for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
            int adjacent = mf_segment_parent(s) == nearest_label || mf_segment_parent(nearest_label) == s;
            if (adjacent && best[s] < partner_distance) {
                partner_distance = best[s];
                partner = s;
            }
        }
        double gap = partner_distance - nearest;
        if (gap < width) {
            double t = gap / width;
            double expected = 0.5 * (1 - t * t * (3 - 2 * t));
            assert_int_equal(binding->partners[v], partner);
            assert_true(fabs(binding->partner_weights[v] - expected) < 1e-6);
        } else {
            assert_int_equal(binding->partners[v], nearest_label);
            assert_true(binding->partner_weights[v] == 0.0f);
        }
    }
    mf_binding_free(binding);
    mf_mesh_free(mesh);
    free(points);
    free(labels);
}

static void test_binding_rejects_bad_reference(void **state)
{
    (void)state;
    const float lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
    mf_mesh *box = mf_test_make_box(lo, hi);
    mf_binding *binding = NULL;
    mf_error err;
    const double point[3] = {0.5, 0.5, 0.5};
    const uint8_t bad_label = 10, good_label = 0;
    assert_int_equal(mf_binding_compute(box, point, &good_label, 0, NULL, &binding, &err), MF_ERROR_INVALID);
    assert_null(binding);
    assert_int_equal(mf_binding_compute(box, point, &bad_label, 1, NULL, &binding, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "segment 10"));
    mf_binding_options negative = {-1};
    assert_int_equal(mf_binding_compute(box, point, &good_label, 1, &negative, &binding, &err), MF_ERROR_INVALID);
    /* One point: every vertex takes it. */
    assert_int_equal(mf_binding_compute(box, point, &good_label, 1, NULL, &binding, &err), MF_OK);
    for (uint32_t v = 0; v < box->vertex_count; v++)
        assert_int_equal(binding->segments[v], 0);
    mf_binding_free(binding);
    mf_binding_free(NULL);
    mf_mesh_free(box);
}

/* A synthetic frame large enough (over 16k vertices) for every parallel loop
 * to run threaded: one thread and two give the same bits. */
static void test_results_do_not_depend_on_thread_count(void **state)
{
    (void)state;
    mf_synth_options synth_options;
    mf_synth_options_default(&synth_options);
    synth_options.motion = MF_SYNTH_MOTION_DANCE;
    synth_options.frames = 10;
    mf_synth *synth = NULL;
    mf_error err;
    assert_int_equal(mf_synth_create(&synth_options, &synth, &err), MF_OK);
    mf_rig rest;
    mf_synth_rest_rig(synth, &rest);
    mf_pose start, end;
    mf_synth_pose(synth, 2, &start);
    mf_synth_pose(synth, 9, &end);
    mf_mesh *mesh = NULL;
    uint8_t *labels = NULL;
    assert_int_equal(mf_synth_frame(synth, 2, &mesh, &labels, &err), MF_OK);
    assert_true(mesh->vertex_count > 16384);
    double *points = malloc(3 * (size_t)mesh->vertex_count * sizeof *points);
    for (uint32_t i = 0; i < 3 * mesh->vertex_count; i++)
        points[i] = mesh->positions[i];
    float *results[2];
    mf_binding *bindings[2];
    int saved = omp_get_max_threads();
    for (int run = 0; run < 2; run++) {
        omp_set_num_threads(run + 1);
        mf_binding_options options = {0.03};
        assert_int_equal(mf_binding_compute(mesh, points, labels, mesh->vertex_count, &options, &bindings[run], &err),
                         MF_OK);
        results[run] = malloc(3 * mesh->vertex_count * sizeof(float));
        mf_interpolate_positions(mesh, bindings[run], &rest, NULL, &start, &end, NULL, 0.37, NULL, results[run]);
    }
    omp_set_num_threads(saved);
    assert_memory_equal(bindings[0]->partners, bindings[1]->partners, mesh->vertex_count);
    assert_memory_equal(bindings[0]->partner_weights, bindings[1]->partner_weights,
                        mesh->vertex_count * sizeof(float));
    assert_memory_equal(results[0], results[1], 3 * mesh->vertex_count * sizeof(float));
    for (int run = 0; run < 2; run++) {
        free(results[run]);
        mf_binding_free(bindings[run]);
    }
    free(points);
    free(labels);
    mf_mesh_free(mesh);
    mf_synth_free(synth);
}

/* Farthest vertex of a segment from a point: the reach of a limb. */
static double segment_reach(const float *positions, const uint8_t *labels, uint32_t count, int segment,
                            const double from[3])
{
    double reach = 0;
    for (uint32_t v = 0; v < count; v++) {
        if (labels[v] == segment)
            reach = fmax(reach, vertex_distance(positions, v, from));
    }
    return reach;
}

/* On a synthetic body swinging its arms up: between two frames where the
 * left upper arm turns by about 90 degrees, the rigid mid-frame keeps the
 * arm's reach from the shoulder, the linear one shortens it. The true poses
 * stand in for the tracked ones, so this measures interpolation alone. */
static void test_synthetic_arm_keeps_its_length_with_rigid(void **state)
{
    (void)state;
    mf_synth_options synth_options;
    mf_synth_options_default(&synth_options);
    synth_options.motion = MF_SYNTH_MOTION_ARMS;
    synth_options.frames = 25;
    synth_options.resolution = 64;
    mf_synth *synth = NULL;
    mf_error err;
    assert_int_equal(mf_synth_create(&synth_options, &synth, &err), MF_OK);
    mf_rig rest;
    mf_synth_rest_rig(synth, &rest);
    mf_pose first, pose;
    mf_synth_pose(synth, 0, &first);
    int best = -1;
    double best_gap = INFINITY;
    for (int frame = 1; frame < synth_options.frames; frame++) {
        mf_synth_pose(synth, frame, &pose);
        double inverse[4], delta[4];
        mf_quat_conjugate(inverse, first.rotations[MF_SEGMENT_LEFT_UPPER_ARM]);
        mf_quat_multiply(delta, pose.rotations[MF_SEGMENT_LEFT_UPPER_ARM], inverse);
        double gap = fabs(mf_quat_angle(delta) - MF_PI / 2);
        if (gap < best_gap) {
            best_gap = gap;
            best = frame;
        }
    }
    assert_true(best_gap < 10 * MF_PI / 180);
    mf_pose last;
    mf_synth_pose(synth, best, &last);

    mf_mesh *mesh = NULL;
    uint8_t *labels = NULL;
    assert_int_equal(mf_synth_frame(synth, 0, &mesh, &labels, &err), MF_OK);
    double *points = malloc(3 * (size_t)mesh->vertex_count * sizeof *points);
    for (uint32_t i = 0; i < 3 * mesh->vertex_count; i++)
        points[i] = mesh->positions[i];
    mf_binding_options bind_options = {0.0};
    mf_binding *binding = NULL;
    assert_int_equal(mf_binding_compute(mesh, points, labels, mesh->vertex_count, &bind_options, &binding, &err),
                     MF_OK);
    mf_rig posed;
    mf_pose_apply_rig(&rest, &first, &posed);
    double rest_reach = segment_reach(mesh->positions, labels, mesh->vertex_count, MF_SEGMENT_LEFT_FOREARM,
                                      posed.joints[MF_JOINT_LEFT_SHOULDER]);
    mf_pose half;
    mf_pose_interpolate(&rest, &first, &last, 0.5, &half);
    mf_pose_apply_rig(&rest, &half, &posed);
    float *out = malloc(3 * (size_t)mesh->vertex_count * sizeof *out);
    mf_interpolate_options rigid = {.mode = MF_INTERP_RIGID}, linear = {.mode = MF_INTERP_LINEAR};
    mf_interpolate_positions(mesh, binding, &rest, NULL, &first, &last, NULL, 0.5, &rigid, out);
    double rigid_reach = segment_reach(out, labels, mesh->vertex_count, MF_SEGMENT_LEFT_FOREARM,
                                       posed.joints[MF_JOINT_LEFT_SHOULDER]);
    mf_interpolate_positions(mesh, binding, &rest, NULL, &first, &last, NULL, 0.5, &linear, out);
    double linear_reach = segment_reach(out, labels, mesh->vertex_count, MF_SEGMENT_LEFT_FOREARM,
                                        posed.joints[MF_JOINT_LEFT_SHOULDER]);
    print_message("frames 0 -> %d: arm reach %.4f m; at s = 0.5 rigid %.4f (%.1f%%), linear %.4f (%.1f%%)\n", best,
                  rest_reach, rigid_reach, 100 * (rigid_reach / rest_reach - 1), linear_reach,
                  100 * (linear_reach / rest_reach - 1));
    assert_true(fabs(rigid_reach / rest_reach - 1) < 0.02);
    assert_true(linear_reach / rest_reach < 0.85);
    free(out);
    free(points);
    free(labels);
    mf_binding_free(binding);
    mf_mesh_free(mesh);
    mf_synth_free(synth);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_factor_timing_places_two_midframes_per_pair),
        cmocka_unit_test(test_fps_timing_handles_any_ratio),
        cmocka_unit_test(test_timing_does_not_overflow_on_long_sequences),
        cmocka_unit_test(test_rigid_keeps_a_turning_limb_long_and_linear_shortens_it),
        cmocka_unit_test(test_rigid_swings_the_bone_along_the_great_circle_whatever_the_twist),
        cmocka_unit_test(test_pose_interpolate_turns_a_negated_rotation_the_short_way),
        cmocka_unit_test(test_correction_grows_with_s_and_turns_with_the_limb),
        cmocka_unit_test(test_midframe_keeps_triangles_colours_and_endpoints),
        cmocka_unit_test(test_smooth_timing_follows_an_accelerating_motion),
        cmocka_unit_test(test_smooth_timing_without_neighbours_is_the_constant_path),
        cmocka_unit_test(test_smooth_timing_in_midframe_positions),
        cmocka_unit_test(test_joint_blend_closes_the_tear_and_keeps_the_ring_round),
        cmocka_unit_test(test_joint_blend_is_the_same_for_q_and_minus_q),
        cmocka_unit_test(test_binding_matches_brute_force),
        cmocka_unit_test(test_binding_rejects_bad_reference),
        cmocka_unit_test(test_results_do_not_depend_on_thread_count),
        cmocka_unit_test(test_synthetic_arm_keeps_its_length_with_rigid),
    };
    return MF_TEST_RUN(tests);
}
