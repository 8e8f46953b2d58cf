/* The motions of the synthetic body (synth.c): arms raised, a walk, a turn
 * on the spot and a dance, each a closed-form function of the clip's phase
 * giving every segment's global rotation and the torso translation relative
 * to the construction pose (the arms, for one, rise 120 degrees from the
 * sides). */
#include <assert.h>
#include <math.h>
#include <string.h>

#include "base/mathx.h"
#include "tools/synth_internal.h"

static void rotation_about(double out[4], int axis, double degrees)
{
    double a[3] = {0, 0, 0};
    a[axis] = 1;
    mf_quat_from_axis_angle(out, a, degrees * MF_PI / 180);
}

/* out = a * R(axis, degrees): a turn in the frame that a has already turned. */
static void then_turn(double out[4], const double a[4], int axis, double degrees)
{
    double r[4];
    rotation_about(r, axis, degrees);
    mf_quat_multiply(out, a, r);
}

enum { AXIS_X = 0, AXIS_Y = 1, AXIS_Z = 2 };

static double smoothstep(double u)
{
    return u * u * (3 - 2 * u);
}

static double squared(double x)
{
    return x * x;
}

/* Flexion (forward, about -x) of a limb that hangs from parent. */
static void limb(double out[4], const double parent[4], double flexion)
{
    then_turn(out, parent, AXIS_X, -flexion);
}

/* Knee flexion turns the shin backwards (about +x). */
static void knee(double out[4], const double thigh[4], double flexion)
{
    then_turn(out, thigh, AXIS_X, flexion);
}

/* Both arms from the sides to above the shoulders (120 deg) and back. */
static void motion_arms(double u, double A, double H, mf__synth_global_pose *g)
{
    (void)H;
    double s = 0.5 * (1 - cos(2 * MF_PI * u));
    double identity[4];
    mf_quat_identity(identity);
    memcpy(g->rotations[MF_SEGMENT_TORSO], identity, sizeof identity);
    then_turn(g->rotations[MF_SEGMENT_HEAD], identity, AXIS_X, -8 * A * s);
    then_turn(g->rotations[MF_SEGMENT_LEFT_UPPER_ARM], identity, AXIS_Z, 120 * A * s);
    then_turn(g->rotations[MF_SEGMENT_RIGHT_UPPER_ARM], identity, AXIS_Z, -120 * A * s);
    limb(g->rotations[MF_SEGMENT_LEFT_FOREARM], g->rotations[MF_SEGMENT_LEFT_UPPER_ARM], 25 * A * s);
    limb(g->rotations[MF_SEGMENT_RIGHT_FOREARM], g->rotations[MF_SEGMENT_RIGHT_UPPER_ARM], 25 * A * s);
    for (int seg = MF_SEGMENT_LEFT_THIGH; seg <= MF_SEGMENT_RIGHT_SHIN; seg++)
        memcpy(g->rotations[seg], identity, sizeof identity);
    mf_v3_set(g->translation, 0, 0, 0);
}

/* One gait cycle: hips +-30 deg, knees up to ~57 deg in swing, arms swing
 * against the legs, pelvis turns and bobs, the body travels forward. */
static void motion_walk(double u, double A, double H, mf__synth_global_pose *g)
{
    double phi = 2 * MF_PI * u, sn = sin(phi);
    double torso[4], identity[4];
    mf_quat_identity(identity);
    then_turn(torso, identity, AXIS_Y, -4 * A * sn);
    then_turn(g->rotations[MF_SEGMENT_TORSO], torso, AXIS_X, 3 * A);
    then_turn(g->rotations[MF_SEGMENT_HEAD], g->rotations[MF_SEGMENT_TORSO], AXIS_Y, 4 * A * sn);
    limb(g->rotations[MF_SEGMENT_LEFT_THIGH], torso, 30 * A * sn);
    limb(g->rotations[MF_SEGMENT_RIGHT_THIGH], torso, -30 * A * sn);
    knee(g->rotations[MF_SEGMENT_LEFT_SHIN], g->rotations[MF_SEGMENT_LEFT_THIGH],
         A * (3 + 27 * (1 + cos(phi + 0.3))));
    knee(g->rotations[MF_SEGMENT_RIGHT_SHIN], g->rotations[MF_SEGMENT_RIGHT_THIGH],
         A * (3 + 27 * (1 + cos(phi + MF_PI + 0.3))));
    limb(g->rotations[MF_SEGMENT_LEFT_UPPER_ARM], g->rotations[MF_SEGMENT_TORSO], -20 * A * sn);
    limb(g->rotations[MF_SEGMENT_RIGHT_UPPER_ARM], g->rotations[MF_SEGMENT_TORSO], 20 * A * sn);
    limb(g->rotations[MF_SEGMENT_LEFT_FOREARM], g->rotations[MF_SEGMENT_LEFT_UPPER_ARM], A * (15 - 10 * sn));
    limb(g->rotations[MF_SEGMENT_RIGHT_FOREARM], g->rotations[MF_SEGMENT_RIGHT_UPPER_ARM], A * (15 + 10 * sn));
    /* Two steps per cycle, each about as long as the swing of a leg. */
    double leg = 0.49 * H, stride = 2 * 2 * leg * sin(30 * A * MF_PI / 180) * 0.8;
    mf_v3_set(g->translation, -0.010 * H * A * cos(phi), 0.005 * H * A * (cos(2 * phi) - 1), stride * u);
}

/* A 90 deg turn of the torso with a forward bend, and a step of each leg. */
static void motion_turn(double u, double A, double H, mf__synth_global_pose *g)
{
    double yaw = 90 * A * smoothstep(u), bend = squared(sin(MF_PI * u));
    double step_left = u < 0.5 ? squared(sin(2 * MF_PI * u)) : 0;
    double step_right = u >= 0.5 ? squared(sin(2 * MF_PI * u)) : 0;
    double facing[4], identity[4];
    mf_quat_identity(identity);
    then_turn(facing, identity, AXIS_Y, yaw);
    then_turn(g->rotations[MF_SEGMENT_TORSO], facing, AXIS_X, 15 * A * bend);
    double head[4];
    then_turn(head, facing, AXIS_Y, 20 * A * bend);
    then_turn(g->rotations[MF_SEGMENT_HEAD], head, AXIS_X, -10 * A * bend);
    then_turn(g->rotations[MF_SEGMENT_LEFT_UPPER_ARM], g->rotations[MF_SEGMENT_TORSO], AXIS_Z, 15 * A * bend);
    then_turn(g->rotations[MF_SEGMENT_RIGHT_UPPER_ARM], g->rotations[MF_SEGMENT_TORSO], AXIS_Z, -15 * A * bend);
    limb(g->rotations[MF_SEGMENT_LEFT_FOREARM], g->rotations[MF_SEGMENT_LEFT_UPPER_ARM], 30 * A * bend);
    limb(g->rotations[MF_SEGMENT_RIGHT_FOREARM], g->rotations[MF_SEGMENT_RIGHT_UPPER_ARM], 30 * A * bend);
    /* The legs turn with the body but do not bend forward with the torso. */
    limb(g->rotations[MF_SEGMENT_LEFT_THIGH], facing, 30 * A * step_left);
    limb(g->rotations[MF_SEGMENT_RIGHT_THIGH], facing, 30 * A * step_right);
    knee(g->rotations[MF_SEGMENT_LEFT_SHIN], g->rotations[MF_SEGMENT_LEFT_THIGH], 45 * A * step_left);
    knee(g->rotations[MF_SEGMENT_RIGHT_SHIN], g->rotations[MF_SEGMENT_RIGHT_THIGH], 45 * A * step_right);
    mf_v3_set(g->translation, 0, -0.02 * H * A * bend, 0.10 * H * A * smoothstep(u));
}

/* Every segment at once: the torso twists, bends and sways; the arms reach
 * across the chest so that the elbows cross the midline in front of it; each
 * knee in turn comes up and across the body while the other leg gives. */
static void motion_dance(double u, double A, double H, mf__synth_global_pose *g)
{
    double phi = 2 * MF_PI * u;
    double arm_left = 0.5 * (1 - cos(phi)), arm_right = squared(sin(phi));
    double leg_left = u < 0.5 ? squared(sin(phi)) : 0, leg_right = u < 0.5 ? 0 : squared(sin(phi));
    double torso[4], identity[4], r[4];
    mf_quat_identity(identity);
    then_turn(torso, identity, AXIS_Y, 25 * A * sin(phi));
    then_turn(r, torso, AXIS_Z, 10 * A * sin(2 * phi));
    then_turn(g->rotations[MF_SEGMENT_TORSO], r, AXIS_X, 8 * A * arm_left);
    const double *t = g->rotations[MF_SEGMENT_TORSO];
    then_turn(r, t, AXIS_Y, -20 * A * sin(2 * phi));
    then_turn(g->rotations[MF_SEGMENT_HEAD], r, AXIS_X, 15 * A * sin(3 * phi));
    /* Arms: flexed forward, then swung across the body about the vertical. */
    then_turn(r, t, AXIS_Y, -60 * A * arm_left);
    limb(g->rotations[MF_SEGMENT_LEFT_UPPER_ARM], r, 80 * A * arm_left);
    then_turn(r, t, AXIS_Y, 60 * A * arm_right);
    limb(g->rotations[MF_SEGMENT_RIGHT_UPPER_ARM], r, 80 * A * arm_right);
    limb(g->rotations[MF_SEGMENT_LEFT_FOREARM], g->rotations[MF_SEGMENT_LEFT_UPPER_ARM], 75 * A * arm_left);
    limb(g->rotations[MF_SEGMENT_RIGHT_FOREARM], g->rotations[MF_SEGMENT_RIGHT_UPPER_ARM], 75 * A * arm_right);
    /* Legs: the raised thigh flexes and swings across; the standing knee gives a little. */
    then_turn(r, torso, AXIS_Y, -30 * A * leg_left);
    limb(g->rotations[MF_SEGMENT_LEFT_THIGH], r, A * (70 * leg_left + 10 * leg_right));
    knee(g->rotations[MF_SEGMENT_LEFT_SHIN], g->rotations[MF_SEGMENT_LEFT_THIGH], A * (90 * leg_left + 20 * leg_right));
    then_turn(r, torso, AXIS_Y, 30 * A * leg_right);
    limb(g->rotations[MF_SEGMENT_RIGHT_THIGH], r, A * (70 * leg_right + 10 * leg_left));
    knee(g->rotations[MF_SEGMENT_RIGHT_SHIN], g->rotations[MF_SEGMENT_RIGHT_THIGH], A * (90 * leg_right + 20 * leg_left));
    mf_v3_set(g->translation, 0.03 * H * A * sin(phi), -0.03 * H * A * (leg_left + leg_right),
              0.02 * H * A * sin(2 * phi));
}

void mf__synth_motion_evaluate(mf_synth_motion motion, double u, double A, double H, mf__synth_global_pose *g)
{
    switch (motion) {
    case MF_SYNTH_MOTION_ARMS: motion_arms(u, A, H, g); break;
    case MF_SYNTH_MOTION_WALK: motion_walk(u, A, H, g); break;
    case MF_SYNTH_MOTION_TURN: motion_turn(u, A, H, g); break;
    case MF_SYNTH_MOTION_DANCE: motion_dance(u, A, H, g); break;
    default: assert(0 && "unknown motion");
    }
}

/* The clip's phase at a frame: periodic motions loop (frame N would be frame
 * 0 again); the turn goes from start to end. */
double mf__synth_clip_phase(mf_synth_motion motion, int frame, int frames)
{
    if (motion == MF_SYNTH_MOTION_TURN)
        return frames > 1 ? (double)frame / (frames - 1) : 0;
    return (double)frame / frames;
}

void mf__synth_global_to_pose(const mf__synth_global_pose *g, mf_pose *pose)
{
    memcpy(pose->rotations, g->rotations, sizeof pose->rotations);
    mf_v3_copy(pose->translation, g->translation);
}

