/* The motions of the synthetic body (synth.c): arms raised, a walk, a turn
 * on the spot and a dance, each a closed-form function of the clip's phase
 * giving every segment's global rotation and the torso translation relative
 * to the construction pose (the arms, for one, rise 120 degrees from the
 * sides); and the start poses (frame 0's pose: A, T, arms on the thighs, hands
 * on hips, arms crossed, legs together, a step, a crouch), with the rule that
 * plays a motion from one: the motion's turn of each segment relative to its
 * parent is applied in the start pose's frame, as a joint's angles are in a
 * skeleton's forward kinematics. */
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


/* ---------------------------------------------------------------- start poses
 *
 * A start pose is given like a motion: each segment's rotation and the torso
 * translation relative to the construction pose. Limbs are aimed at target
 * directions (the smallest turn from the construction bone); where a hand
 * must touch the body, the target comes from the body's sizes, so that the
 * hand's surface overlaps the other part by a fraction of the hand's width
 * whatever the build; the arm of the hands-on-hips pose is a two-bone chain
 * solved in the frontal plane (law of cosines), elbow out. */

/* The smallest turn taking unit vector from to unit vector to. */
static void turn_between(double out[4], const double from[3], const double to[3])
{
    double axis[3];
    mf_v3_cross(axis, from, to);
    double s = mf_v3_length(axis), c = mf_v3_dot(from, to);
    if (s < 1e-12) {
        mf_quat_identity(out); /* the limbs here never turn by 180 deg */
        return;
    }
    mf_v3_scale(axis, axis, 1 / s);
    mf_quat_from_axis_angle(out, axis, atan2(s, c));
}

/* The construction rig's points of one limb: root (shoulder, hip), middle
 * (elbow, knee) and end (wrist, ankle). */
typedef struct limb_points {
    int upper, lower;
    double root[3], middle[3], end[3];
    double upper_length, lower_length;
} limb_points;

static limb_points limb_of(const mf_rig *rig, int arm, int side)
{
    limb_points p;
    p.upper = arm ? (side > 0 ? MF_SEGMENT_LEFT_UPPER_ARM : MF_SEGMENT_RIGHT_UPPER_ARM)
                  : (side > 0 ? MF_SEGMENT_LEFT_THIGH : MF_SEGMENT_RIGHT_THIGH);
    p.lower = p.upper + 1; /* forearm after upper arm, shin after thigh; joint j pivots segment j */
    int end = arm ? (side > 0 ? MF_END_LEFT_HAND : MF_END_RIGHT_HAND) : (side > 0 ? MF_END_LEFT_FOOT : MF_END_RIGHT_FOOT);
    mf_v3_copy(p.root, rig->joints[p.upper]);
    mf_v3_copy(p.middle, rig->joints[p.lower]);
    mf_v3_copy(p.end, rig->ends[end]);
    p.upper_length = mf_v3_distance(p.root, p.middle);
    p.lower_length = mf_v3_distance(p.middle, p.end);
    return p;
}

/* Turns both bones of a limb so that they point along the unit directions
 * upper_dir and lower_dir. */
static void aim_limb(const limb_points *p, const double upper_dir[3], const double lower_dir[3],
                     mf__synth_global_pose *g)
{
    double rest[3];
    mf_v3_sub(rest, p->middle, p->root);
    mf_v3_normalize(rest);
    turn_between(g->rotations[p->upper], rest, upper_dir);
    mf_v3_sub(rest, p->end, p->middle);
    mf_v3_normalize(rest);
    turn_between(g->rotations[p->lower], rest, lower_dir);
}

/* A straight arm in the frontal plane, degrees out from hanging down. */
static void arm_out(const limb_points *p, int side, double degrees, mf__synth_global_pose *g)
{
    double a = degrees * MF_PI / 180, d[3] = {side * sin(a), -cos(a), 0};
    aim_limb(p, d, d, g);
}

/* Arms straight down, the hand's flat side pressed on the outside of the
 * thigh: the angle that puts the hand's centre at the thigh's surface plus
 * the hand's half width less an overlap of 40 % of it (two passes: the
 * thigh's width depends on the height the hand reaches). */
static double thigh_touching_angle(const mf_rig *rig, const mf__synth_sizes *z, int side)
{
    limb_points arm = limb_of(rig, 1, side), leg = limb_of(rig, 0, side);
    double reach = arm.upper_length + arm.lower_length + z->hand_reach, angle = 0;
    for (int pass = 0; pass < 2; pass++) {
        double hand_y = arm.root[1] - reach * cos(angle);
        double t = (leg.root[1] - hand_y) / (leg.root[1] - leg.middle[1]);
        double axis_x = side * (leg.root[0] + t * (leg.middle[0] - leg.root[0]));
        double radius = z->thigh_radius_hip + t * (z->thigh_radius_knee - z->thigh_radius_hip);
        double target = axis_x + radius + 0.6 * z->hand_half_width;
        angle = asin((target - side * arm.root[0]) / reach);
    }
    return angle * 180 / MF_PI;
}

/* Hands on the hips: the hand's centre just outside the widest part of the
 * pelvis (overlapping it by 40 % of the hand's half width), the elbow out
 * to the side, so arm and torso close a loop. */
static void hands_on_hips(const mf_rig *rig, const mf__synth_sizes *z, double H, int side, mf__synth_global_pose *g)
{
    limb_points arm = limb_of(rig, 1, side);
    double hand[3] = {side * (z->pelvis_half_width + 0.6 * z->hand_half_width), z->pelvis_height + 0.02 * H,
                      arm.root[2]};
    double l1 = arm.upper_length, l2 = arm.lower_length + z->hand_reach, u[3];
    mf_v3_sub(u, hand, arm.root);
    double d = mf_v3_normalize(u);
    double c = (l1 * l1 + d * d - l2 * l2) / (2 * l1 * d);
    double gamma = acos(c > 1 ? 1 : c < -1 ? -1 : c);
    /* The perpendicular in the frontal plane that points away from the body. */
    double n[3] = {-u[1], u[0], 0};
    if (side * n[0] < 0)
        mf_v3_scale(n, n, -1);
    double upper_dir[3], elbow[3], lower_dir[3];
    for (int a = 0; a < 3; a++)
        upper_dir[a] = cos(gamma) * u[a] + sin(gamma) * n[a];
    for (int a = 0; a < 3; a++)
        elbow[a] = arm.root[a] + l1 * upper_dir[a];
    mf_v3_sub(lower_dir, hand, elbow);
    mf_v3_normalize(lower_dir);
    aim_limb(&arm, upper_dir, lower_dir, g);
}

/* Forearms crossed in front of the chest, the left one in front: the elbows
 * forward and down, each forearm rising across the midline, where the two
 * pass each other at a distance of their radii less an overlap, so that
 * they touch. */
static void arms_crossed(const mf_rig *rig, const mf__synth_sizes *z, int side, mf__synth_global_pose *g)
{
    limb_points arm = limb_of(rig, 1, side);
    double upper_dir[3] = {side * 0.02, -0.13, 0.17}, lower_dir[3] = {-side * 0.90, 0.22, 0.05};
    mf_v3_normalize(upper_dir);
    mf_v3_normalize(lower_dir);
    /* Where the forearm crosses x = 0, and its offset in depth there. */
    double elbow_x = side * (arm.root[0] + arm.upper_length * upper_dir[0]);
    double t = elbow_x / fabs(lower_dir[0]);
    double separation = 1.1 * z->wrist_radius - 0.25 * z->wrist_radius;
    double lower[3];
    mf_v3_scale(lower, lower_dir, t);
    lower[2] += side * separation;
    mf_v3_normalize(lower);
    aim_limb(&arm, upper_dir, lower, g);
}

/* Legs together: each thigh turned in until the two meet from half way
 * down (the thigh's surface at half its length reaches the midline, less a
 * small overlap), then each shin so that the ankles touch too. The thighs
 * are cones that taper from the hip, so the crotch keeps a narrow slit above
 * the contact, which the smooth union fills where it is under its width. */
static void legs_together(const mf_rig *rig, const mf__synth_sizes *z, int side, mf__synth_global_pose *g)
{
    limb_points leg = limb_of(rig, 0, side);
    const double contact = 0.5, overlap = 0.25 * z->ankle_radius;
    double radius = z->thigh_radius_hip + contact * (z->thigh_radius_knee - z->thigh_radius_hip);
    double s = (side * leg.root[0] - radius + overlap) / (contact * leg.upper_length);
    double upper_dir[3] = {-side * s, -sqrt(1 - s * s), 0};
    double knee_x = side * leg.root[0] - leg.upper_length * s;
    double e = (knee_x - (z->ankle_radius - overlap)) / leg.lower_length;
    double lower_dir[3] = {-side * e, -sqrt(1 - e * e), 0};
    aim_limb(&leg, upper_dir, lower_dir, g);
}

/* Lowers the body so that the lower ankle keeps its construction height
 * (the feet stay on the ground). */
static void keep_feet_down(const mf_rig *construction, mf__synth_global_pose *g)
{
    mf_pose pose;
    mf_rig posed;
    mf__synth_global_to_pose(g, &pose);
    mf_pose_apply_rig(construction, &pose, &posed);
    double rise = HUGE_VAL;
    for (int e = MF_END_LEFT_FOOT; e <= MF_END_RIGHT_FOOT; e++)
        rise = fmin(rise, posed.ends[e][1] - construction->ends[e][1]);
    g->translation[1] -= rise;
}

/* A stride: the left thigh 25 deg forward, the right 20 deg back, each knee
 * bent 10 deg; the arms swing against the legs. */
static void step_pose(mf__synth_global_pose *g)
{
    double identity[4];
    mf_quat_identity(identity);
    limb(g->rotations[MF_SEGMENT_LEFT_THIGH], identity, 25);
    knee(g->rotations[MF_SEGMENT_LEFT_SHIN], g->rotations[MF_SEGMENT_LEFT_THIGH], 10);
    limb(g->rotations[MF_SEGMENT_RIGHT_THIGH], identity, -20);
    knee(g->rotations[MF_SEGMENT_RIGHT_SHIN], g->rotations[MF_SEGMENT_RIGHT_THIGH], 10);
    limb(g->rotations[MF_SEGMENT_LEFT_UPPER_ARM], identity, -15);
    limb(g->rotations[MF_SEGMENT_LEFT_FOREARM], g->rotations[MF_SEGMENT_LEFT_UPPER_ARM], 10);
    limb(g->rotations[MF_SEGMENT_RIGHT_UPPER_ARM], identity, 15);
    limb(g->rotations[MF_SEGMENT_RIGHT_FOREARM], g->rotations[MF_SEGMENT_RIGHT_UPPER_ARM], 15);
}

/* A crouch: the torso leans 30 deg forward, the thighs flex 65 deg, the
 * knees bend 75 deg (the shins lean back 10 deg, so the feet stay nearly
 * flat: the foot is part of the shin), the arms reach forward. */
static void crouch_pose(mf__synth_global_pose *g)
{
    double identity[4];
    mf_quat_identity(identity);
    then_turn(g->rotations[MF_SEGMENT_TORSO], identity, AXIS_X, 30);
    then_turn(g->rotations[MF_SEGMENT_HEAD], identity, AXIS_X, 15);
    for (int side = 0; side < 2; side++) {
        int thigh = side ? MF_SEGMENT_RIGHT_THIGH : MF_SEGMENT_LEFT_THIGH;
        int upper = side ? MF_SEGMENT_RIGHT_UPPER_ARM : MF_SEGMENT_LEFT_UPPER_ARM;
        limb(g->rotations[thigh], identity, 65);
        knee(g->rotations[thigh + 1], g->rotations[thigh], 75);
        limb(g->rotations[upper], identity, 40);
        limb(g->rotations[upper + 1], g->rotations[upper], 20);
    }
}

void mf__synth_start_evaluate(mf_synth_start_pose pose, const mf_rig *construction, const mf__synth_sizes *sizes,
                              double H, mf__synth_global_pose *g)
{
    assert(construction && sizes && g);
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        mf_quat_identity(g->rotations[s]);
    mf_v3_set(g->translation, 0, 0, 0);
    for (int side = 1; side >= -1; side -= 2) {
        limb_points arm = limb_of(construction, 1, side);
        switch (pose) {
        case MF_SYNTH_START_STAND: break;
        case MF_SYNTH_START_A: arm_out(&arm, side, 45, g); break;
        case MF_SYNTH_START_T: arm_out(&arm, side, 90, g); break;
        case MF_SYNTH_START_THIGHS: arm_out(&arm, side, thigh_touching_angle(construction, sizes, side), g); break;
        case MF_SYNTH_START_HIPS: hands_on_hips(construction, sizes, H, side, g); break;
        case MF_SYNTH_START_CROSSED: arms_crossed(construction, sizes, side, g); break;
        case MF_SYNTH_START_TOGETHER: legs_together(construction, sizes, side, g); break;
        case MF_SYNTH_START_STEP:
        case MF_SYNTH_START_CROUCH: break; /* both sides at once, below */
        default: assert(0 && "unknown start pose");
        }
    }
    if (pose == MF_SYNTH_START_STEP)
        step_pose(g);
    if (pose == MF_SYNTH_START_CROUCH)
        crouch_pose(g);
    keep_feet_down(construction, g);
}

void mf__synth_compose(const mf__synth_global_pose *start, const mf__synth_global_pose *motion,
                       mf__synth_global_pose *out)
{
    assert(start && motion && out && out != start && out != motion);
    mf_quat_multiply(out->rotations[MF_SEGMENT_TORSO], motion->rotations[MF_SEGMENT_TORSO],
                     start->rotations[MF_SEGMENT_TORSO]);
    /* Parents come before their children in the segment order. */
    for (int s = 1; s < MF_SEGMENT_COUNT; s++) {
        int p = mf_segment_parent(s);
        double inverse[4], start_local[4], motion_local[4], local[4];
        mf_quat_conjugate(inverse, start->rotations[p]);
        mf_quat_multiply(start_local, inverse, start->rotations[s]);
        mf_quat_conjugate(inverse, motion->rotations[p]);
        mf_quat_multiply(motion_local, inverse, motion->rotations[s]);
        /* The motion's turn first, in the construction frame (a flexion stays a flexion of the
         * posed limb), then the start pose's. */
        mf_quat_multiply(local, start_local, motion_local);
        mf_quat_multiply(out->rotations[s], out->rotations[p], local);
        mf_quat_normalize(out->rotations[s]);
    }
    mf_v3_add(out->translation, motion->translation, start->translation);
}
