/* Synthetic time-varying meshes with exact ground truth, for the method of
 * Xu, Yamasaki and Aizawa, "Frame Rate Up-conversion in Time-Varying Mesh by
 * Motion Information": a moving human whose frames are extracted one by one,
 * as in a capture studio, so consecutive frames share no vertices.
 *
 * - Body: an implicit solid, the smooth union (polynomial smooth minimum,
 *   Quilez) of tapered capsules ("round cones") and ellipsoids, ~20 in all,
 *   each fixed to one of the model's 10 segments. Proportions are fractions
 *   of the height after Drillis and Contini / Winter's anthropometric table
 *   (shoulder 0.818 H, elbow 0.630 H, wrist 0.485 H, hip 0.530 H, knee
 *   0.285 H, ankle 0.039 H, biacromial width 0.259 H, foot 0.152 H). Limb
 *   pieces meet in spheres centred on the joints, so a bent limb stays closed.
 * - Kinematics: exactly the tracker's (body.c, Eq. 1 of the paper), 33 DOF.
 * - Surface: marching cubes on a grid of H / resolution cells, shifted by a
 *   random sub-cell offset per frame. Ambiguous faces are resolved by the
 *   asymptotic decider (Nielson and Hamann 1991) computed from the face's own
 *   four values, and each cell's polygons are traced face by face, so both
 *   cells that share a face cut it the same way and the mesh is closed,
 *   manifold and consistently oriented. Polygons whose fan would put an edge
 *   on a cell face get a centre vertex instead.
 * - Colour: a per-segment checker of stripes along the bone and sectors around
 *   it, computed at the vertex's position in its segment's frame-0 pose, so it
 *   moves with the body. */
#include <assert.h>
#include <errno.h>
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "base/internal.h"
#include "base/mathx.h"
#include "tools/synth_internal.h"

/* ---------------------------------------------------------------- options */

#define DEFAULT_FRAMES 60
#define DEFAULT_FPS 30.0
#define DEFAULT_HEIGHT 1.7
#define DEFAULT_RESOLUTION 160
#define DEFAULT_AMPLITUDE 1.0
#define MAX_FRAMES 1000000
#define MAX_PRIMITIVES 32

static const char *const motion_names[MF_SYNTH_MOTION_COUNT] = {"arms", "walk", "turn", "dance"};
static const char *const build_names[MF_SYNTH_BUILD_COUNT] = {"average", "slim", "broad"};
/* Radius factor of each build; lengths stay those of the height. */
static const double build_thickness[MF_SYNTH_BUILD_COUNT] = {1.0, 0.85, 1.18};

const char *mf_synth_motion_name(mf_synth_motion motion)
{
    assert((int)motion >= 0 && motion < MF_SYNTH_MOTION_COUNT);
    return motion_names[motion];
}

int mf_synth_motion_from_name(const char *name)
{
    assert(name);
    for (int i = 0; i < MF_SYNTH_MOTION_COUNT; i++)
        if (strcmp(name, motion_names[i]) == 0)
            return i;
    return -1;
}

const char *mf_synth_build_name(mf_synth_build build)
{
    assert((int)build >= 0 && build < MF_SYNTH_BUILD_COUNT);
    return build_names[build];
}

int mf_synth_build_from_name(const char *name)
{
    assert(name);
    for (int i = 0; i < MF_SYNTH_BUILD_COUNT; i++)
        if (strcmp(name, build_names[i]) == 0)
            return i;
    return -1;
}

/* ---------------------------------------------------------------- the body */

typedef enum primitive_kind { PRIMITIVE_ROUND_CONE, PRIMITIVE_ELLIPSOID } primitive_kind;

/* A piece of the body. Round cone: spheres of radius ra at a and rb at b and
 * the cone tangent to both. Ellipsoid: centre a, semi-axes along the rows of
 * axes_frame (unit world vectors). */
typedef struct primitive {
    primitive_kind kind;
    int segment;
    double a[3], b[3];
    double ra, rb;
    double semi_axes[3], inverse_semi_axes[3];
    double axes_frame[9];
    double centre[3], radius;       /* a sphere that holds the primitive */
} primitive;

/* A segment's colour pattern, in its frame-0 pose. */
typedef struct pattern {
    double origin[3];
    double axis[3], u[3], v[3];
    double hue;
} pattern;

struct mf_synth {
    mf_synth_options options;
    double cell;                         /* grid spacing, metres */
    double blend;                        /* smooth-union width, metres */
    mf_rig rest_rig;                     /* frame 0 */
    int primitive_count;
    primitive rest_primitives[MAX_PRIMITIVES]; /* frame 0 */
    pattern patterns[MF_SEGMENT_COUNT];
    mf_pose *poses;                      /* per frame, relative to frame 0 */
    struct cell_case *cases;             /* marching-cubes cases, see build_case */
    uint8_t ambiguous_faces[256];        /* bit f: face f's inside corners are diagonal */
    uint8_t edge_base[12], edge_axis[12]; /* as in cube_geometry */
};

static void add_round_cone(primitive *list, int *count, int segment, const double a[3], const double b[3],
                           double ra, double rb)
{
    assert(*count < MAX_PRIMITIVES);
    primitive *p = &list[(*count)++];
    memset(p, 0, sizeof *p);
    p->kind = PRIMITIVE_ROUND_CONE;
    p->segment = segment;
    mf_v3_copy(p->a, a);
    mf_v3_copy(p->b, b);
    p->ra = ra;
    p->rb = rb;
}

/* An ellipsoid whose second axis runs along direction up (unit) and whose
 * third axis is as close to +z as that allows. */
static void add_ellipsoid(primitive *list, int *count, int segment, const double centre[3], const double up[3],
                          double sx, double sy, double sz)
{
    assert(*count < MAX_PRIMITIVES);
    primitive *p = &list[(*count)++];
    memset(p, 0, sizeof *p);
    p->kind = PRIMITIVE_ELLIPSOID;
    p->segment = segment;
    mf_v3_copy(p->a, centre);
    double y[3], x[3], z[3] = {0, 0, 1};
    mf_v3_copy(y, up);
    mf_v3_normalize(y);
    mf_v3_cross(x, y, z);
    mf_v3_normalize(x);
    mf_v3_cross(z, x, y);
    for (int i = 0; i < 3; i++) {
        p->axes_frame[i] = x[i];
        p->axes_frame[3 + i] = y[i];
        p->axes_frame[6 + i] = z[i];
    }
    p->semi_axes[0] = sx;
    p->semi_axes[1] = sy;
    p->semi_axes[2] = sz;
    for (int i = 0; i < 3; i++)
        p->inverse_semi_axes[i] = 1 / p->semi_axes[i];
}

/* point + length * (sin a, -cos a, 0): a limb hanging from point, turned
 * outwards by a radians in the frontal plane (side = +1 left, -1 right). */
static void hang(double out[3], const double point[3], double length, double angle, int side)
{
    mf_v3_set(out, point[0] + side * length * sin(angle), point[1] - length * cos(angle), point[2]);
}

/* The standing construction pose: arms 20 deg out from the sides (average build), legs 3 deg
 * apart, facing +z, feet on y = 0. Fractions of the height H. */
static void build_body(double height, double thickness, mf_rig *rig, primitive *list, int *count)
{
    const double H = height, w = thickness, head_w = sqrt(thickness);
    /* Broader arms hang farther out so that they stay clear of a broader chest. */
    const double arm_out = (20 + 40 * (thickness - 1)) * MF_PI / 180, leg_out = 3 * MF_PI / 180;
    memset(rig, 0, sizeof *rig);
    *count = 0;
    mf_v3_set(rig->joints[MF_JOINT_TORSO_CENTER], 0, 0.560 * H, -0.005 * H);
    mf_v3_set(rig->joints[MF_JOINT_NECK], 0, 0.835 * H, -0.010 * H);
    mf_v3_set(rig->ends[MF_END_HEAD_TOP], 0, 0.994 * H, 0.006 * H);
    for (int side = 1; side >= -1; side -= 2) {
        int left = side > 0;
        int shoulder = left ? MF_JOINT_LEFT_SHOULDER : MF_JOINT_RIGHT_SHOULDER;
        int elbow = left ? MF_JOINT_LEFT_ELBOW : MF_JOINT_RIGHT_ELBOW;
        int hand = left ? MF_END_LEFT_HAND : MF_END_RIGHT_HAND;
        int hip = left ? MF_JOINT_LEFT_HIP : MF_JOINT_RIGHT_HIP;
        int knee = left ? MF_JOINT_LEFT_KNEE : MF_JOINT_RIGHT_KNEE;
        int foot = left ? MF_END_LEFT_FOOT : MF_END_RIGHT_FOOT;
        mf_v3_set(rig->joints[shoulder], side * 0.110 * H, 0.810 * H, -0.005 * H);
        hang(rig->joints[elbow], rig->joints[shoulder], 0.186 * H, arm_out, side);
        hang(rig->ends[hand], rig->joints[elbow], 0.146 * H, arm_out, side);
        mf_v3_set(rig->joints[hip], side * 0.056 * H, 0.525 * H, 0);
        hang(rig->joints[knee], rig->joints[hip], 0.245 * H, leg_out, side);
        mf_v3_set(rig->ends[foot], rig->joints[knee][0], 0.039 * H, rig->joints[knee][2]);
    }
    memset(rig->has_end, 1, sizeof rig->has_end);

    /* Torso: pelvis, abdomen, chest and the shoulder girdle. */
    const double up[3] = {0, 1, 0};
    double c[3], d[3];
    mf_v3_set(c, 0, 0.540 * H, -0.005 * H);
    add_ellipsoid(list, count, MF_SEGMENT_TORSO, c, up, 0.094 * H * w, 0.058 * H, 0.064 * H * w);
    mf_v3_set(c, 0, 0.635 * H, -0.005 * H);
    add_ellipsoid(list, count, MF_SEGMENT_TORSO, c, up, 0.083 * H * w, 0.075 * H, 0.060 * H * w);
    mf_v3_set(c, 0, 0.735 * H, 0);
    add_ellipsoid(list, count, MF_SEGMENT_TORSO, c, up, 0.096 * H * w, 0.085 * H, 0.066 * H * w);
    mf_v3_set(c, 0.095 * H, 0.805 * H, -0.005 * H);
    mf_v3_set(d, -0.095 * H, 0.805 * H, -0.005 * H);
    add_round_cone(list, count, MF_SEGMENT_TORSO, c, d, 0.034 * H * w, 0.034 * H * w);
    /* Head: neck and skull. */
    mf_v3_set(d, 0, 0.885 * H, 0);
    add_round_cone(list, count, MF_SEGMENT_HEAD, rig->joints[MF_JOINT_NECK], d, 0.030 * H * head_w,
                   0.028 * H * head_w);
    mf_v3_set(c, 0, 0.935 * H, 0.008 * H);
    add_ellipsoid(list, count, MF_SEGMENT_HEAD, c, up, 0.055 * H * head_w, 0.066 * H, 0.068 * H * head_w);
    for (int side = 1; side >= -1; side -= 2) {
        int left = side > 0;
        const double *shoulder = rig->joints[left ? MF_JOINT_LEFT_SHOULDER : MF_JOINT_RIGHT_SHOULDER];
        const double *elbow = rig->joints[left ? MF_JOINT_LEFT_ELBOW : MF_JOINT_RIGHT_ELBOW];
        const double *wrist = rig->ends[left ? MF_END_LEFT_HAND : MF_END_RIGHT_HAND];
        const double *hip = rig->joints[left ? MF_JOINT_LEFT_HIP : MF_JOINT_RIGHT_HIP];
        const double *knee = rig->joints[left ? MF_JOINT_LEFT_KNEE : MF_JOINT_RIGHT_KNEE];
        const double *ankle = rig->ends[left ? MF_END_LEFT_FOOT : MF_END_RIGHT_FOOT];
        int upper = left ? MF_SEGMENT_LEFT_UPPER_ARM : MF_SEGMENT_RIGHT_UPPER_ARM;
        int forearm = left ? MF_SEGMENT_LEFT_FOREARM : MF_SEGMENT_RIGHT_FOREARM;
        int thigh = left ? MF_SEGMENT_LEFT_THIGH : MF_SEGMENT_RIGHT_THIGH;
        int shin = left ? MF_SEGMENT_LEFT_SHIN : MF_SEGMENT_RIGHT_SHIN;
        add_round_cone(list, count, upper, shoulder, elbow, 0.027 * H * w, 0.021 * H * w);
        add_round_cone(list, count, forearm, elbow, wrist, 0.021 * H * w, 0.015 * H * w);
        double arm_dir[3];
        mf_v3_sub(arm_dir, wrist, elbow);
        mf_v3_normalize(arm_dir);
        /* The hand overlaps the wrist sphere so that it stays attached on coarse grids. */
        mf_v3_set(c, wrist[0] + 0.040 * H * arm_dir[0], wrist[1] + 0.040 * H * arm_dir[1], wrist[2]);
        add_ellipsoid(list, count, forearm, c, arm_dir, 0.014 * H * w, 0.052 * H, 0.026 * H * w);
        add_round_cone(list, count, thigh, hip, knee, 0.045 * H * w, 0.032 * H * w);
        add_round_cone(list, count, shin, knee, ankle, 0.032 * H * w, 0.020 * H * w);
        mf_v3_set(c, knee[0], knee[1] - 0.075 * H, knee[2] - 0.008 * H);
        add_ellipsoid(list, count, shin, c, up, 0.032 * H * w, 0.075 * H, 0.035 * H * w);
        mf_v3_set(c, ankle[0], 0.022 * H, ankle[2] - 0.025 * H);
        mf_v3_set(d, ankle[0], 0.014 * H, ankle[2] + 0.091 * H);
        add_round_cone(list, count, shin, c, d, 0.022 * H * w, 0.014 * H * w);
    }
}

/* ---------------------------------------------------------------- motions */

/* A motion gives each segment's rotation and the torso translation relative
 * to the construction pose, as a function of the clip's phase. */
typedef struct global_pose {
    double rotations[MF_SEGMENT_COUNT][4];
    double translation[3];
} global_pose;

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
static void motion_arms(double u, double A, double H, global_pose *g)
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
static void motion_walk(double u, double A, double H, global_pose *g)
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
static void motion_turn(double u, double A, double H, global_pose *g)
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
static void motion_dance(double u, double A, double H, global_pose *g)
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

static void evaluate_motion(mf_synth_motion motion, double u, double A, double H, global_pose *g)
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
static double clip_phase(mf_synth_motion motion, int frame, int frames)
{
    if (motion == MF_SYNTH_MOTION_TURN)
        return frames > 1 ? (double)frame / (frames - 1) : 0;
    return (double)frame / frames;
}

static void to_pose(const global_pose *g, mf_pose *pose)
{
    memcpy(pose->rotations, g->rotations, sizeof pose->rotations);
    mf_v3_copy(pose->translation, g->translation);
}

/* ---------------------------------------------------------------- posing */

static void transform_point(const double rotation[9], const double translation[3], const double p[3],
                            double out[3])
{
    double r[3];
    mf_mat3_apply(rotation, p, r);
    mf_v3_add(out, r, translation);
}

static void pose_primitive(const primitive *rest, const double rotation[9], const double translation[3],
                           primitive *out)
{
    *out = *rest;
    transform_point(rotation, translation, rest->a, out->a);
    transform_point(rotation, translation, rest->b, out->b);
    /* Rows are world vectors: turn each one. */
    for (int row = 0; row < 3; row++)
        mf_mat3_apply(rotation, rest->axes_frame + 3 * row, out->axes_frame + 3 * row);
}

typedef struct segment_transforms {
    double rotation[MF_SEGMENT_COUNT][9];
    double translation[MF_SEGMENT_COUNT][3];
} segment_transforms;

static void compute_transforms(const mf_rig *rest, const mf_pose *pose, segment_transforms *out)
{
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        mf_pose_segment_transform(rest, pose, s, out->rotation[s], out->translation[s]);
}

/* ---------------------------------------------------------------- the field */

/* Exact distance to a round cone (Quilez). */
static double round_cone_distance(const primitive *p, const double q[3])
{
    double ba[3], pa[3];
    mf_v3_sub(ba, p->b, p->a);
    mf_v3_sub(pa, q, p->a);
    double l2 = mf_v3_dot(ba, ba), rr = p->ra - p->rb, a2 = l2 - rr * rr, il2 = 1.0 / l2;
    double y = mf_v3_dot(pa, ba), z = y - l2;
    double w[3] = {pa[0] * l2 - ba[0] * y, pa[1] * l2 - ba[1] * y, pa[2] * l2 - ba[2] * y};
    double x2 = mf_v3_dot(w, w), y2 = y * y * l2, z2 = z * z * l2;
    double k = (rr > 0 ? 1 : rr < 0 ? -1 : 0) * rr * rr * x2;
    if ((z > 0 ? 1 : z < 0 ? -1 : 0) * a2 * z2 > k)
        return sqrt(x2 + z2) * il2 - p->rb;
    if ((y > 0 ? 1 : y < 0 ? -1 : 0) * a2 * y2 < k)
        return sqrt(x2 + y2) * il2 - p->ra;
    return (sqrt(x2 * a2 * il2) + y * rr) * il2 - p->ra;
}

/* Ellipsoid distance bound (Quilez): exact on the surface, close near it. */
static double ellipsoid_distance(const primitive *p, const double q[3])
{
    const double *m = p->axes_frame;
    double d[3] = {q[0] - p->a[0], q[1] - p->a[1], q[2] - p->a[2]};
    double k0 = 0, k1 = 0;
    for (int i = 0; i < 3; i++) {
        double scaled = (m[3 * i] * d[0] + m[3 * i + 1] * d[1] + m[3 * i + 2] * d[2]) * p->inverse_semi_axes[i];
        k0 += scaled * scaled;
        scaled *= p->inverse_semi_axes[i];
        k1 += scaled * scaled;
    }
    k0 = sqrt(k0);
    k1 = sqrt(k1);
    if (k1 < 1e-12)
        return -fmin(p->semi_axes[0], fmin(p->semi_axes[1], p->semi_axes[2]));
    return k0 * (k0 - 1.0) / k1;
}

static double primitive_distance(const primitive *p, const double q[3])
{
    return p->kind == PRIMITIVE_ROUND_CONE ? round_cone_distance(p, q) : ellipsoid_distance(p, q);
}

/* Polynomial smooth minimum of width k: equals min(a, b) when |a - b| >= k. */
static double smooth_min(double a, double b, double k)
{
    double h = k - fabs(a - b);
    if (h <= 0)
        return a < b ? a : b;
    h /= k;
    return (a < b ? a : b) - h * h * k * 0.25;
}

static void primitive_bounds(const primitive *p, double lo[3], double hi[3])
{
    for (int i = 0; i < 3; i++) {
        if (p->kind == PRIMITIVE_ROUND_CONE) {
            lo[i] = fmin(p->a[i] - p->ra, p->b[i] - p->rb);
            hi[i] = fmax(p->a[i] + p->ra, p->b[i] + p->rb);
        } else {
            double e = 0;
            for (int row = 0; row < 3; row++)
                e += squared(p->semi_axes[row] * p->axes_frame[3 * row + i]);
            e = sqrt(e);
            lo[i] = p->a[i] - e;
            hi[i] = p->a[i] + e;
        }
    }
}

static void enclose(primitive *p)
{
    if (p->kind == PRIMITIVE_ROUND_CONE) {
        mf_v3_lerp(p->centre, p->a, p->b, 0.5);
        p->radius = 0.5 * mf_v3_distance(p->a, p->b) + fmax(p->ra, p->rb);
    } else {
        mf_v3_copy(p->centre, p->a);
        p->radius = fmax(p->semi_axes[0], fmax(p->semi_axes[1], p->semi_axes[2]));
    }
}

/* The body in one frame. */
typedef struct posed_body {
    segment_transforms transforms;
    int count;
    primitive primitives[MAX_PRIMITIVES];
    double lo[MAX_PRIMITIVES][3], hi[MAX_PRIMITIVES][3];
} posed_body;

static void pose_body(const mf_synth *synth, int frame, posed_body *out)
{
    compute_transforms(&synth->rest_rig, &synth->poses[frame], &out->transforms);
    out->count = synth->primitive_count;
    for (int i = 0; i < out->count; i++) {
        const primitive *rest = &synth->rest_primitives[i];
        pose_primitive(rest, out->transforms.rotation[rest->segment], out->transforms.translation[rest->segment],
                       &out->primitives[i]);
        primitive_bounds(&out->primitives[i], out->lo[i], out->hi[i]);
        enclose(&out->primitives[i]);
    }
}

/* Field value at a point, and the segment of its nearest primitive. */
static double body_field(const posed_body *body, double blend, const double q[3], int *out_segment)
{
    double value = HUGE_VAL, nearest = HUGE_VAL;
    int segment = 0;
    for (int i = 0; i < body->count; i++) {
        double d = primitive_distance(&body->primitives[i], q);
        value = i == 0 ? d : smooth_min(value, d, blend);
        if (d < nearest) {
            nearest = d;
            segment = body->primitives[i].segment;
        }
    }
    if (out_segment)
        *out_segment = segment;
    return value;
}

/* ---------------------------------------------------------------- marching cubes cases */

/* Cell corner c sits at offset (c & 1, (c >> 1) & 1, (c >> 2) & 1). Edge e
 * runs from corner edge_base[e] along axis edge_axis[e]. Face f = 2 * axis + side. */
typedef struct cube_geometry {
    uint8_t edge_base[12], edge_axis[12];
    uint8_t edge_of[8][8];          /* edge joining two corners, 255 if none */
    uint8_t face_corners[6][4];     /* counter-clockwise seen from outside the cell */
    uint8_t face_edges[6][4];       /* face_edges[f][i] joins face_corners[f][i] and [i + 1] */
    uint8_t edges_share_face[12][12];
} cube_geometry;

#define NO_APEX 255
#define MAX_LOOPS 4

typedef struct cell_case {
    uint8_t loop_count;
    uint8_t loop_length[MAX_LOOPS];
    uint8_t loop_edges[MAX_LOOPS][12];
    uint8_t loop_apex[MAX_LOOPS];   /* fan apex, or NO_APEX: fan around a new centre vertex */
    uint8_t either_diagonal;        /* bit l: loop l is a quad whose both diagonals are safe */
} cell_case;

#define CASE_COUNT (256 * 64)

static void build_cube_geometry(cube_geometry *g)
{
    memset(g, 0, sizeof *g);
    memset(g->edge_of, 255, sizeof g->edge_of);
    int e = 0;
    for (int axis = 0; axis < 3; axis++) {
        for (int c = 0; c < 8; c++) {
            if (c & (1 << axis))
                continue;
            g->edge_base[e] = (uint8_t)c;
            g->edge_axis[e] = (uint8_t)axis;
            g->edge_of[c][c | (1 << axis)] = g->edge_of[c | (1 << axis)][c] = (uint8_t)e;
            e++;
        }
    }
    for (int axis = 0; axis < 3; axis++) {
        int u = (axis + 1) % 3, v = (axis + 2) % 3;
        for (int side = 0; side < 2; side++) {
            int f = 2 * axis + side, base = side << axis;
            /* (u, v, axis) is right-handed, so this order is counter-clockwise seen from +axis. */
            int order[4] = {base, base | 1 << u, base | 1 << u | 1 << v, base | 1 << v};
            for (int i = 0; i < 4; i++)
                g->face_corners[f][i] = (uint8_t)(side ? order[i] : order[(4 - i) % 4]);
            for (int i = 0; i < 4; i++)
                g->face_edges[f][i] = g->edge_of[g->face_corners[f][i]][g->face_corners[f][(i + 1) % 4]];
        }
    }
    for (int f = 0; f < 6; f++)
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++)
                g->edges_share_face[g->face_edges[f][i]][g->face_edges[f][j]] = 1;
}

/* Traces one cell's surface polygons for a sign configuration (bit c: corner c
 * inside) and, for each face whose inside corners are diagonal, whether they
 * are connected across the face (bit f of connected). On every face a cut
 * runs from an edge where the walk (counter-clockwise seen from outside) enters
 * the inside to one where it leaves; so the two cells of a face traverse its
 * cuts in opposite directions and loops come out counter-clockwise seen from
 * the outside of the body. */
static void build_case(const cube_geometry *g, int config, int connected, cell_case *out)
{
    uint8_t next[12];
    memset(next, 255, sizeof next);
    memset(out, 0, sizeof *out);
    for (int f = 0; f < 6; f++) {
        int inside[4], kind[4], crossings = 0; /* kind: 1 enters, 2 leaves, 0 none */
        for (int i = 0; i < 4; i++)
            inside[i] = (config >> g->face_corners[f][i]) & 1;
        for (int i = 0; i < 4; i++) {
            int a = inside[i], b = inside[(i + 1) % 4];
            kind[i] = a == b ? 0 : b ? 1 : 2;
            crossings += kind[i] != 0;
        }
        for (int i = 0; i < 4; i++) {
            if (kind[i] != 1)
                continue;
            int partner = -1;
            if (crossings == 2) {
                for (int j = 0; j < 4; j++)
                    if (kind[j] == 2)
                        partner = j;
            } else {
                /* Separate inside corners: the cut ends on the next edge; joined: on the previous. */
                partner = (connected >> f) & 1 ? (i + 3) % 4 : (i + 1) % 4;
            }
            assert(partner >= 0 && kind[partner] == 2);
            next[g->face_edges[f][i]] = g->face_edges[f][partner];
        }
    }
    uint8_t visited[12] = {0};
    for (int start = 0; start < 12; start++) {
        if (next[start] == 255 || visited[start])
            continue;
        assert(out->loop_count < MAX_LOOPS);
        int l = out->loop_count++, n = 0;
        for (int e = start; !visited[e]; e = next[e]) {
            assert(next[e] != 255);
            visited[e] = 1;
            out->loop_edges[l][n++] = (uint8_t)e;
        }
        out->loop_length[l] = (uint8_t)n;
        /* A fan diagonal between two edges of one face could be a diagonal of the
         * neighbouring cell too (an edge of four triangles): avoid those. */
        out->loop_apex[l] = NO_APEX;
        int safe_apexes = 0;
        for (int apex = 0; apex < n; apex++) {
            int safe = 1;
            for (int j = 2; j < n - 1 && safe; j++)
                safe = !g->edges_share_face[out->loop_edges[l][apex]][out->loop_edges[l][(apex + j) % n]];
            if (safe && out->loop_apex[l] == NO_APEX)
                out->loop_apex[l] = (uint8_t)apex;
            safe_apexes += safe && apex < 2;
        }
        if (n == 4 && safe_apexes == 2)
            out->either_diagonal |= (uint8_t)(1 << l);
    }
}

/* ---------------------------------------------------------------- creation */

static uint64_t splitmix64(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double uniform01(uint64_t *state)
{
    return (double)(splitmix64(state) >> 11) * (1.0 / 9007199254740992.0);
}

static const double segment_hues[MF_SEGMENT_COUNT] = {
    215, 48, 0, 28, 125, 165, 275, 310, 85, 190,
};

static void build_patterns(mf_synth *synth)
{
    const mf_rig *rig = &synth->rest_rig;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        pattern *p = &synth->patterns[s];
        const double *from = rig->joints[s], *to = NULL;
        for (int c = 1; c < MF_SEGMENT_COUNT && !to; c++)
            if (mf_segment_parent(c) == s && s != MF_SEGMENT_TORSO)
                to = rig->joints[c];
        for (int e = 0; e < MF_END_COUNT && !to; e++)
            if (mf_end_segment(e) == s)
                to = rig->ends[e];
        if (s == MF_SEGMENT_TORSO)
            to = rig->joints[MF_JOINT_NECK];
        assert(to);
        mf_v3_copy(p->origin, from);
        mf_v3_sub(p->axis, to, from);
        mf_v3_normalize(p->axis);
        const double z[3] = {0, 0, 1}, x[3] = {1, 0, 0};
        mf_v3_cross(p->u, p->axis, fabs(p->axis[2]) < 0.9 ? z : x);
        mf_v3_normalize(p->u);
        mf_v3_cross(p->v, p->axis, p->u);
        p->hue = segment_hues[s];
    }
}

void mf_synth_options_default(mf_synth_options *options)
{
    assert(options);
    *options = (mf_synth_options){
        .motion = MF_SYNTH_MOTION_ARMS,
        .frames = DEFAULT_FRAMES,
        .fps = DEFAULT_FPS,
        .height = DEFAULT_HEIGHT,
        .build = MF_SYNTH_BUILD_AVERAGE,
        .amplitude = DEFAULT_AMPLITUDE,
        .resolution = DEFAULT_RESOLUTION,
        .seed = 0,
    };
}

/* Copies the options (the defaults for NULL), or explains what is wrong. */
static mf_status resolve_options(const mf_synth_options *given, mf_synth_options *out, mf_error *err)
{
    mf_synth_options o;
    if (given)
        o = *given;
    else
        mf_synth_options_default(&o);
    if ((int)o.motion < 0 || o.motion >= MF_SYNTH_MOTION_COUNT)
        return mf__error_set(err, MF_ERROR_INVALID, "synth: unknown motion %d", (int)o.motion);
    if ((int)o.build < 0 || o.build >= MF_SYNTH_BUILD_COUNT)
        return mf__error_set(err, MF_ERROR_INVALID, "synth: unknown build %d", (int)o.build);
    if (o.frames < 1 || o.frames > MAX_FRAMES)
        return mf__error_set(err, MF_ERROR_INVALID, "synth: frames must be 1..%d (got %d)", MAX_FRAMES, o.frames);
    if (!(o.fps > 0) || !isfinite(o.fps))
        return mf__error_set(err, MF_ERROR_INVALID, "synth: fps must be positive (got %g)", o.fps);
    if (!(o.height > 0) || !isfinite(o.height))
        return mf__error_set(err, MF_ERROR_INVALID, "synth: height must be positive (got %g)", o.height);
    if (!(fabs(o.amplitude) <= 2))
        return mf__error_set(err, MF_ERROR_INVALID, "synth: amplitude must be within -2..2 (got %g)",
                             o.amplitude);
    if (o.resolution < 8 || o.resolution > 2048)
        return mf__error_set(err, MF_ERROR_INVALID, "synth: resolution must be 8..2048 (got %d)", o.resolution);
    *out = o;
    return MF_OK;
}

mf_status mf_synth_create(const mf_synth_options *options, mf_synth **out_synth, mf_error *err)
{
    assert(out_synth);
    *out_synth = NULL;
    mf_synth_options o;
    mf_status status = resolve_options(options, &o, err);
    if (status != MF_OK)
        return status;
    mf_synth *synth = calloc(1, sizeof *synth);
    if (!synth)
        return mf__error_set(err, MF_ERROR_NOMEM, "synth: out of memory");
    synth->options = o;
    synth->cell = o.height / o.resolution;
    synth->blend = 0.010 * o.height;
    synth->poses = calloc((size_t)o.frames, sizeof *synth->poses);
    synth->cases = malloc(CASE_COUNT * sizeof *synth->cases);
    if (!synth->poses || !synth->cases) {
        mf_synth_free(synth);
        return mf__error_set(err, MF_ERROR_NOMEM, "synth: out of memory for %d frames", o.frames);
    }
    cube_geometry cube;
    build_cube_geometry(&cube);
    for (int key = 0; key < CASE_COUNT; key++)
        build_case(&cube, key & 255, key >> 8, &synth->cases[key]);
    memcpy(synth->edge_base, cube.edge_base, sizeof cube.edge_base);
    memcpy(synth->edge_axis, cube.edge_axis, sizeof cube.edge_axis);
    for (int config = 0; config < 256; config++) {
        for (int f = 0; f < 6; f++) {
            int in[4];
            for (int i = 0; i < 4; i++)
                in[i] = (config >> cube.face_corners[f][i]) & 1;
            if (in[0] == in[2] && in[1] == in[3] && in[0] != in[1])
                synth->ambiguous_faces[config] |= (uint8_t)(1 << f);
        }
    }

    /* The construction pose, moved to the motion's first frame, is the rest (frame 0). */
    mf_rig construction;
    primitive parts[MAX_PRIMITIVES];
    int count = 0;
    build_body(o.height, build_thickness[o.build], &construction, parts, &count);
    global_pose first, current;
    evaluate_motion(o.motion, clip_phase(o.motion, 0, o.frames), o.amplitude, o.height, &first);
    mf_pose first_pose;
    to_pose(&first, &first_pose);
    mf_pose_apply_rig(&construction, &first_pose, &synth->rest_rig);
    segment_transforms to_rest;
    compute_transforms(&construction, &first_pose, &to_rest);
    synth->primitive_count = count;
    for (int i = 0; i < count; i++)
        pose_primitive(&parts[i], to_rest.rotation[parts[i].segment], to_rest.translation[parts[i].segment],
                       &synth->rest_primitives[i]);
    build_patterns(synth);
    for (int f = 0; f < o.frames; f++) {
        evaluate_motion(o.motion, clip_phase(o.motion, f, o.frames), o.amplitude, o.height, &current);
        mf_pose *pose = &synth->poses[f];
        for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
            double inverse_first[4];
            mf_quat_conjugate(inverse_first, first.rotations[s]);
            mf_quat_multiply(pose->rotations[s], current.rotations[s], inverse_first);
            mf_quat_normalize(pose->rotations[s]);
            mf_quat_canonicalize(pose->rotations[s]);
        }
        mf_v3_sub(pose->translation, current.translation, first.translation);
    }
    *out_synth = synth;
    return MF_OK;
}

void mf_synth_free(mf_synth *synth)
{
    if (!synth)
        return;
    free(synth->poses);
    free(synth->cases);
    free(synth);
}

void mf_synth_get_options(const mf_synth *synth, mf_synth_options *out_options)
{
    assert(synth && out_options);
    *out_options = synth->options;
}

void mf_synth_rest_rig(const mf_synth *synth, mf_rig *out_rig)
{
    assert(synth && out_rig);
    *out_rig = synth->rest_rig;
}

void mf_synth_pose(const mf_synth *synth, int frame, mf_pose *out_pose)
{
    assert(synth && out_pose && frame >= 0 && frame < synth->options.frames);
    *out_pose = synth->poses[frame];
}

double mf_synth_field(const mf_synth *synth, int frame, const double point[3], int *out_segment)
{
    assert(synth && point && frame >= 0 && frame < synth->options.frames);
    posed_body body;
    pose_body(synth, frame, &body);
    return body_field(&body, synth->blend, point, out_segment);
}

/* ---------------------------------------------------------------- extraction */

typedef struct vertex_buffer {
    float *positions;
    size_t count, capacity;
} vertex_buffer;

typedef struct triangle_buffer {
    uint32_t *indices;
    size_t count, capacity;
} triangle_buffer;

static int grow(void **data, size_t *capacity, size_t needed, size_t item_size)
{
    if (needed <= *capacity)
        return 0;
    size_t next = *capacity ? *capacity : 4096;
    while (next < needed)
        next *= 2;
    size_t bytes;
    if (mf__mul_size(next, item_size, &bytes))
        return 1;
    void *grown = realloc(*data, bytes);
    if (!grown)
        return 1;
    *data = grown;
    *capacity = next;
    return 0;
}

static int push_vertex(vertex_buffer *b, double x, double y, double z, uint32_t *out_index)
{
    if (b->count >= UINT32_MAX || grow((void **)&b->positions, &b->capacity, b->count + 1, 3 * sizeof(float)))
        return 1;
    float *p = b->positions + 3 * b->count;
    p[0] = (float)x;
    p[1] = (float)y;
    p[2] = (float)z;
    *out_index = (uint32_t)b->count++;
    return 0;
}

static int push_triangle(triangle_buffer *b, uint32_t a, uint32_t c, uint32_t d)
{
    if (b->count >= UINT32_MAX || grow((void **)&b->indices, &b->capacity, b->count + 1, 3 * sizeof(uint32_t)))
        return 1;
    uint32_t *t = b->indices + 3 * b->count++;
    t[0] = a;
    t[1] = c;
    t[2] = d;
    return 0;
}

/* One frame's sampling grid: node (i, j, k) at origin + h * (i, j, k). */
typedef struct sample_grid {
    double origin[3];
    double h;
    int32_t dims[3];
    size_t nodes;
} sample_grid;

#define FAR_OUTSIDE 1e30f

/* A grid around the posed body, shifted by a sub-cell offset drawn for this
 * frame from the seed, so frames never share sample points. */
static mf_status fit_grid(const mf_synth *synth, const posed_body *body, int frame, sample_grid *grid,
                          mf_error *err)
{
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (int i = 0; i < body->count; i++)
        for (int a = 0; a < 3; a++) {
            lo[a] = fmin(lo[a], body->lo[i][a]);
            hi[a] = fmax(hi[a], body->hi[i][a]);
        }
    uint64_t state = synth->options.seed ^ (0xD1B54A32D192ED03ull * (uint64_t)(frame + 1));
    const double h = synth->cell, margin = 2 * h;
    grid->h = h;
    grid->nodes = 1;
    for (int a = 0; a < 3; a++) {
        double offset = uniform01(&state);
        double first = floor((lo[a] - margin) / h - offset) + offset;
        grid->origin[a] = first * h;
        double span = ceil((hi[a] + margin - grid->origin[a]) / h) + 1;
        if (!(span < 65536))
            return mf__error_set(err, MF_ERROR_LIMIT, "synth: frame %d: grid too large", frame);
        grid->dims[a] = (int32_t)span;
        if (mf__mul_size(grid->nodes, (size_t)grid->dims[a], &grid->nodes))
            return mf__error_set(err, MF_ERROR_LIMIT, "synth: frame %d: grid too large", frame);
    }
    if (grid->nodes > (size_t)INT32_MAX / 3)
        return mf__error_set(err, MF_ERROR_LIMIT, "synth: frame %d: grid of %zu nodes is too large", frame,
                             grid->nodes);
    return MF_OK;
}

/* Samples the smooth union. A primitive is evaluated only within its box
 * grown by two cells plus the blend width: farther away it cannot change the
 * sign of a node or the value at a node next to the surface. */
static void sample_field(const mf_synth *synth, const posed_body *body, const sample_grid *grid, float *field)
{
    const double h = grid->h, reach = 2 * h + synth->blend;
    const int32_t nx = grid->dims[0], ny = grid->dims[1];
    for (size_t n = 0; n < grid->nodes; n++)
        field[n] = FAR_OUTSIDE;
    for (int p = 0; p < body->count; p++) {
        int32_t from[3], to[3];
        for (int a = 0; a < 3; a++) {
            double a0 = ceil((body->lo[p][a] - reach - grid->origin[a]) / h);
            double a1 = floor((body->hi[p][a] + reach - grid->origin[a]) / h);
            from[a] = (int32_t)fmax(a0, 0);
            to[a] = (int32_t)fmin(a1, grid->dims[a] - 1);
        }
        const primitive *prim = &body->primitives[p];
        for (int32_t k = from[2]; k <= to[2]; k++) {
            for (int32_t j = from[1]; j <= to[1]; j++) {
                float *row = field + (size_t)nx * ((size_t)j + (size_t)ny * (size_t)k);
                double q[3] = {0, grid->origin[1] + h * j, grid->origin[2] + h * k};
                double dy = q[1] - prim->centre[1], dz = q[2] - prim->centre[2], ryz = dy * dy + dz * dz;
                for (int32_t i = from[0]; i <= to[0]; i++) {
                    double value = row[i];
                    /* Deep inside already: the node stays inside and no crossing is near. */
                    if (value < -reach)
                        continue;
                    q[0] = grid->origin[0] + h * i;
                    /* Outside the enclosing sphere by more than value + blend: no effect. */
                    double outside = value + synth->blend + prim->radius, dx = q[0] - prim->centre[0];
                    if (outside > 0 && dx * dx + ryz > outside * outside)
                        continue;
                    row[i] = (float)smooth_min(value, primitive_distance(prim, q), synth->blend);
                }
            }
        }
    }
}

/* Asymptotic decider: are the two inside corners of an ambiguous face joined
 * across it? Evaluated from the face's corners in grid order, so both cells
 * sharing the face decide alike. */
static int face_joins_inside(const float corner_values[8], int face)
{
    int axis = face / 2, side = face % 2, u = (axis + 1) % 3, v = (axis + 2) % 3;
    int c00 = side << axis;
    double f00 = corner_values[c00], f10 = corner_values[c00 | 1 << u];
    double f11 = corner_values[c00 | 1 << u | 1 << v], f01 = corner_values[c00 | 1 << v];
    double numerator = f00 * f11 - f10 * f01, denominator = f00 + f11 - f10 - f01;
    /* The bilinear saddle value numerator / denominator is negative: inside. */
    return denominator > 0 ? numerator < 0 : numerator > 0;
}

static double squared_distance(const float *a, const float *b)
{
    double s = 0;
    for (int i = 0; i < 3; i++)
        s += squared((double)a[i] - (double)b[i]);
    return s;
}

static int emit_loop(const cell_case *c, int l, const uint32_t *loop, vertex_buffer *vertices,
                     triangle_buffer *triangles)
{
    int n = c->loop_length[l], apex = c->loop_apex[l];
    if ((c->either_diagonal >> l) & 1) {
        const float *p = vertices->positions;
        double d02 = squared_distance(p + 3 * loop[0], p + 3 * loop[2]);
        double d13 = squared_distance(p + 3 * loop[1], p + 3 * loop[3]);
        apex = d13 < d02 ? 1 : 0;
    }
    if (apex != NO_APEX) {
        for (int m = 0; m + 2 < n; m++)
            if (push_triangle(triangles, loop[apex], loop[(apex + 1 + m) % n], loop[(apex + 2 + m) % n]))
                return 1;
        return 0;
    }
    double centre[3] = {0, 0, 0};
    for (int m = 0; m < n; m++)
        for (int b = 0; b < 3; b++)
            centre[b] += vertices->positions[3 * loop[m] + b] / n;
    uint32_t middle;
    if (push_vertex(vertices, centre[0], centre[1], centre[2], &middle))
        return 1;
    for (int m = 0; m < n; m++)
        if (push_triangle(triangles, middle, loop[m], loop[(m + 1) % n]))
            return 1;
    return 0;
}

/* Per row of nodes (j, k): bit 0 some node inside, bit 1 some node outside. */
enum { ROW_INSIDE = 1, ROW_OUTSIDE = 2 };

static void classify_rows(const sample_grid *grid, const float *field, uint8_t *rows)
{
    const int32_t nx = grid->dims[0];
    size_t row_count = (size_t)grid->dims[1] * (size_t)grid->dims[2];
    for (size_t r = 0; r < row_count; r++) {
        const float *row = field + r * (size_t)nx;
        int inside = 0, outside = 0;
        for (int32_t i = 0; i < nx; i++) {
            inside |= row[i] < 0;
            outside |= !(row[i] < 0);
        }
        rows[r] = (uint8_t)((inside ? ROW_INSIDE : 0) | (outside ? ROW_OUTSIDE : 0));
    }
}

/* No sign change can lie between rows whose nodes are all on one same side. */
static int rows_uniform(uint8_t a, uint8_t b)
{
    return a == b && a != (ROW_INSIDE | ROW_OUTSIDE);
}

/* The working state of one frame's surface extraction, slab by slab: edge
 * vertex numbers are kept only for the two node layers of the current slab. */
typedef struct extraction {
    const mf_synth *synth;
    const sample_grid *grid;
    const float *field;
    const uint8_t *rows;
    int32_t *layer_edges[2];  /* per node of a layer: vertex of its +x and +y edges */
    int32_t *z_edges;         /* per node of the lower layer: vertex of its +z edge */
    vertex_buffer vertices;
    triangle_buffer triangles;
} extraction;

static int add_crossing(extraction *x, size_t node, size_t neighbour, const int32_t index[3], int axis,
                        int32_t *slot)
{
    const sample_grid *grid = x->grid;
    float f0 = x->field[node], f1 = x->field[neighbour];
    if ((f0 < 0) == (f1 < 0))
        return 0;
    double t = (double)f0 / ((double)f0 - (double)f1);
    t = fmin(fmax(t, 0.001), 0.999); /* keeps every triangle non-degenerate */
    double p[3];
    for (int b = 0; b < 3; b++)
        p[b] = grid->origin[b] + grid->h * (index[b] + (b == axis ? t : 0));
    uint32_t v;
    if (push_vertex(&x->vertices, p[0], p[1], p[2], &v))
        return 1;
    *slot = (int32_t)v;
    return 0;
}

/* Crossings on the +x and +y edges of node layer k. */
static int place_layer_vertices(extraction *x, int32_t k, int32_t *layer)
{
    const int32_t nx = x->grid->dims[0], ny = x->grid->dims[1];
    for (int32_t j = 0; j < ny; j++) {
        size_t r = (size_t)j + (size_t)ny * (size_t)k;
        int x_edges = !rows_uniform(x->rows[r], x->rows[r]);
        int y_edges = j + 1 < ny && !rows_uniform(x->rows[r], x->rows[r + 1]);
        for (int32_t i = 0; i < nx && (x_edges || y_edges); i++) {
            size_t n = (size_t)i + (size_t)nx * r;
            const int32_t index[3] = {i, j, k};
            int32_t *slot = layer + 2 * ((size_t)i + (size_t)nx * (size_t)j);
            if (x_edges && i + 1 < nx && add_crossing(x, n, n + 1, index, 0, &slot[0]))
                return 1;
            if (y_edges && add_crossing(x, n, n + (size_t)nx, index, 1, &slot[1]))
                return 1;
        }
    }
    return 0;
}

/* Crossings on the +z edges from node layer k to k + 1. */
static int place_z_vertices(extraction *x, int32_t k)
{
    const int32_t nx = x->grid->dims[0], ny = x->grid->dims[1];
    const size_t layer = (size_t)nx * (size_t)ny;
    for (int32_t j = 0; j < ny; j++) {
        size_t r = (size_t)j + (size_t)ny * (size_t)k;
        if (rows_uniform(x->rows[r], x->rows[r + (size_t)ny]))
            continue;
        for (int32_t i = 0; i < nx; i++) {
            size_t n = (size_t)i + (size_t)nx * r;
            const int32_t index[3] = {i, j, k};
            if (add_crossing(x, n, n + layer, index, 2, &x->z_edges[(size_t)i + (size_t)nx * (size_t)j]))
                return 1;
        }
    }
    return 0;
}

/* The vertex on edge e of cell (i, j) of the current slab. */
static uint32_t cell_edge_vertex(const extraction *x, int32_t i, int32_t j, int e, int32_t *const layers[2])
{
    int c = x->synth->edge_base[e], axis = x->synth->edge_axis[e];
    size_t node = (size_t)(i + (c & 1)) + (size_t)x->grid->dims[0] * (size_t)(j + ((c >> 1) & 1));
    if (axis == 2)
        return (uint32_t)x->z_edges[node];
    return (uint32_t)layers[(c >> 2) & 1][2 * node + (size_t)axis];
}

/* Triangles of the cells between node layers k and k + 1. */
static int polygonize_slab(extraction *x, int32_t k, int32_t *const layers[2])
{
    const mf_synth *synth = x->synth;
    const int32_t nx = x->grid->dims[0], ny = x->grid->dims[1];
    const size_t sy = (size_t)nx, sz = (size_t)nx * (size_t)ny;
    size_t corner_offset[8];
    for (int c = 0; c < 8; c++)
        corner_offset[c] = (size_t)(c & 1) + sy * (size_t)((c >> 1) & 1) + sz * (size_t)((c >> 2) & 1);
    for (int32_t j = 0; j + 1 < ny; j++) {
        size_t r = (size_t)j + (size_t)ny * (size_t)k;
        const uint8_t *rows = x->rows;
        if (rows_uniform(rows[r], rows[r + 1]) && rows_uniform(rows[r], rows[r + (size_t)ny]) &&
            rows_uniform(rows[r], rows[r + (size_t)ny + 1]))
            continue;
        for (int32_t i = 0; i + 1 < nx; i++) {
            size_t n = (size_t)i + sy * r;
            float values[8];
            int config = 0;
            for (int c = 0; c < 8; c++) {
                values[c] = x->field[n + corner_offset[c]];
                config |= (values[c] < 0) << c;
            }
            if (config == 0 || config == 255)
                continue;
            int joined = 0, ambiguous = synth->ambiguous_faces[config];
            for (int f = 0; ambiguous && f < 6; f++)
                if (((ambiguous >> f) & 1) && face_joins_inside(values, f))
                    joined |= 1 << f;
            const cell_case *c = &synth->cases[config | joined << 8];
            for (int l = 0; l < c->loop_count; l++) {
                uint32_t loop[12];
                for (int m = 0; m < c->loop_length[l]; m++)
                    loop[m] = cell_edge_vertex(x, i, j, c->loop_edges[l][m], layers);
                if (emit_loop(c, l, loop, &x->vertices, &x->triangles))
                    return 1;
            }
        }
    }
    return 0;
}

/* Marching cubes over the whole grid, one slab of cells at a time. */
static mf_status extract_surface(extraction *x, mf_error *err)
{
    const int32_t nz = x->grid->dims[2];
    int32_t *layers[2] = {x->layer_edges[0], x->layer_edges[1]};
    if (place_layer_vertices(x, 0, layers[0]))
        return mf__error_set(err, MF_ERROR_NOMEM, "synth: out of memory for vertices");
    for (int32_t k = 0; k + 1 < nz; k++) {
        if (place_layer_vertices(x, k + 1, layers[1]) || place_z_vertices(x, k) || polygonize_slab(x, k, layers))
            return mf__error_set(err, MF_ERROR_NOMEM, "synth: out of memory for the surface");
        int32_t *done = layers[0];
        layers[0] = layers[1];
        layers[1] = done;
    }
    return MF_OK;
}

static void hsv_to_rgb(double hue, double saturation, double value, uint8_t out[3])
{
    double c = value * saturation, hp = fmod(hue, 360.0) / 60.0;
    double x = c * (1 - fabs(fmod(hp, 2.0) - 1)), rgb[3] = {0, 0, 0};
    int sector = (int)hp;
    switch (sector) {
    case 0: rgb[0] = c; rgb[1] = x; break;
    case 1: rgb[0] = x; rgb[1] = c; break;
    case 2: rgb[1] = c; rgb[2] = x; break;
    case 3: rgb[1] = x; rgb[2] = c; break;
    case 4: rgb[0] = x; rgb[2] = c; break;
    default: rgb[0] = c; rgb[2] = x; break;
    }
    for (int i = 0; i < 3; i++)
        out[i] = (uint8_t)lround(255 * (rgb[i] + value - c));
}

/* Stripes along the bone, quarters around it, in the segment's hue. */
static void pattern_color(const pattern *p, double period, const double rest_point[3], uint8_t out[3])
{
    double d[3];
    mf_v3_sub(d, rest_point, p->origin);
    int band = (int)floor(mf_v3_dot(d, p->axis) / period);
    double angle = atan2(mf_v3_dot(d, p->v), mf_v3_dot(d, p->u));
    int sector = (int)floor((angle / (2 * MF_PI) + 0.5) * 4);
    if (sector > 3)
        sector = 3;
    int light = ((band + sector) & 1) != 0;
    hsv_to_rgb(p->hue, light ? 0.45 : 0.85, light ? 0.95 : 0.6, out);
}

/* Label = segment of the nearest primitive; colour from the point's position
 * in that segment's frame-0 pose. */
static void color_vertices(const mf_synth *synth, const posed_body *body, mf_mesh *mesh, uint8_t *labels)
{
    const double period = 0.06 * synth->options.height;
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        const float *p = mesh->positions + 3 * v;
        double q[3] = {p[0], p[1], p[2]}, nearest = HUGE_VAL;
        int segment = 0;
        for (int i = 0; i < body->count; i++) {
            const primitive *prim = &body->primitives[i];
            /* A primitive whose enclosing sphere is farther than the nearest so far cannot be nearer. */
            if (mf_v3_distance(q, prim->centre) - prim->radius > nearest)
                continue;
            double d = primitive_distance(prim, q);
            if (d < nearest) {
                nearest = d;
                segment = prim->segment;
            }
        }
        const double *r = body->transforms.rotation[segment], *t = body->transforms.translation[segment];
        double local[3], rest[3];
        mf_v3_sub(local, q, t);
        for (int a = 0; a < 3; a++) /* R^T (q - t) */
            rest[a] = r[a] * local[0] + r[3 + a] * local[1] + r[6 + a] * local[2];
        pattern_color(&synth->patterns[segment], period, rest, mesh->colors + 3 * v);
        if (labels)
            labels[v] = (uint8_t)segment;
    }
}

mf_status mf_synth_frame(const mf_synth *synth, int frame, mf_mesh **out_mesh, uint8_t **out_labels,
                         mf_error *err)
{
    assert(synth && out_mesh && frame >= 0 && frame < synth->options.frames);
    *out_mesh = NULL;
    if (out_labels)
        *out_labels = NULL;
    posed_body body;
    pose_body(synth, frame, &body);
    sample_grid grid;
    mf_status status = fit_grid(synth, &body, frame, &grid, err);
    if (status != MF_OK)
        return status;
    const size_t layer = (size_t)grid.dims[0] * (size_t)grid.dims[1];
    const size_t row_count = (size_t)grid.dims[1] * (size_t)grid.dims[2];
    extraction x;
    memset(&x, 0, sizeof x);
    x.synth = synth;
    x.grid = &grid;
    float *field = malloc(grid.nodes * sizeof *field);
    uint8_t *rows = malloc(row_count);
    x.layer_edges[0] = malloc(2 * layer * sizeof(int32_t));
    x.layer_edges[1] = malloc(2 * layer * sizeof(int32_t));
    x.z_edges = malloc(layer * sizeof(int32_t));
    mf_mesh *mesh = NULL;
    uint8_t *labels = NULL;
    if (!field || !rows || !x.layer_edges[0] || !x.layer_edges[1] || !x.z_edges) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "synth: frame %d: out of memory for a grid of %zu nodes",
                               frame, grid.nodes);
        goto cleanup;
    }
    sample_field(synth, &body, &grid, field);
    classify_rows(&grid, field, rows);
    x.field = field;
    x.rows = rows;
    status = extract_surface(&x, err);
    if (status != MF_OK)
        goto cleanup;
    status = mf_mesh_create((uint32_t)x.vertices.count, (uint32_t)x.triangles.count, 1, &mesh, err);
    if (status != MF_OK)
        goto cleanup;
    if (x.vertices.count)
        memcpy(mesh->positions, x.vertices.positions, 3 * x.vertices.count * sizeof(float));
    if (x.triangles.count)
        memcpy(mesh->triangles, x.triangles.indices, 3 * x.triangles.count * sizeof(uint32_t));
    if (out_labels) {
        labels = malloc(x.vertices.count ? x.vertices.count : 1);
        if (!labels) {
            status = mf__error_set(err, MF_ERROR_NOMEM, "synth: frame %d: out of memory for labels", frame);
            goto cleanup;
        }
    }
    color_vertices(synth, &body, mesh, labels);
    *out_mesh = mesh;
    mesh = NULL;
    if (out_labels) {
        *out_labels = labels;
        labels = NULL;
    }
cleanup:
    mf_mesh_free(mesh);
    free(labels);
    free(x.vertices.positions);
    free(x.triangles.indices);
    free(x.layer_edges[0]);
    free(x.layer_edges[1]);
    free(x.z_edges);
    free(rows);
    free(field);
    return status;
}

/* ---------------------------------------------------------------- ground truth and files */

mf_status mf_synth_truth(const mf_synth *synth, mf_motion **out_motion, mf_error *err)
{
    assert(synth && out_motion);
    mf_motion *motion = NULL;
    mf_status status = mf_motion_create((size_t)synth->options.frames, &motion, err);
    if (status != MF_OK)
        return status;
    motion->kind = MF_MOTION_JOINTS;
    motion->fps = synth->options.fps;
    for (int f = 0; f < synth->options.frames; f++) {
        mf_motion_frame *record = &motion->frames[f];
        record->index = f;
        record->time = f / synth->options.fps;
        record->pose = synth->poses[f];
        mf_pose_apply_rig(&synth->rest_rig, &record->pose, &record->posed);
    }
    *out_motion = motion;
    return MF_OK;
}

static mf_status make_directory(const char *dir, mf_error *err)
{
    struct stat info;
    if (stat(dir, &info) == 0) {
        if (!S_ISDIR(info.st_mode))
            return mf__error_set(err, MF_ERROR_IO, "%s: exists and is not a directory", dir);
        return MF_OK;
    }
    if (mkdir(dir, 0755) != 0 && errno != EEXIST)
        return mf__error_set(err, MF_ERROR_IO, "%s: cannot create directory: %s", dir, strerror(errno));
    return MF_OK;
}

static mf_status join_path(char *out, size_t size, const char *dir, const char *name, mf_error *err)
{
    int length = snprintf(out, size, "%s/%s", dir, name);
    if (length < 0 || (size_t)length >= size)
        return mf__error_set(err, MF_ERROR_INVALID, "%s: path too long", dir);
    return MF_OK;
}

typedef struct made_frame {
    mf_mesh *mesh;
    uint8_t *labels;
    mf_status status;
    mf_error error;
} made_frame;

mf_status mf_synth_write(const mf_synth *synth, const char *dir, mf_synth_progress_fn progress, void *user,
                         mf_error *err)
{
    assert(synth && dir);
    const int frames = synth->options.frames;
    char path[4096];
    mf_motion *truth = NULL;
    made_frame *batch = NULL;
    mf_status status = make_directory(dir, err);
    if (status != MF_OK)
        return status;
    int batch_size = omp_get_max_threads();
    if (batch_size < 1)
        batch_size = 1;
    batch = calloc((size_t)batch_size, sizeof *batch);
    if (!batch)
        return mf__error_set(err, MF_ERROR_NOMEM, "synth: out of memory");
    status = mf_synth_truth(synth, &truth, err);
    for (int first = 0; status == MF_OK && first < frames; first += batch_size) {
        int count = frames - first < batch_size ? frames - first : batch_size;
        /* Frames are independent; each thread makes whole frames, so the
         * files are the same for any number of threads. */
#pragma omp parallel for schedule(dynamic, 1)
        for (int b = 0; b < count; b++) {
            int frame = first + b;
            batch[b].status = mf_synth_frame(synth, frame, &batch[b].mesh, frame == 0 ? &batch[b].labels : NULL,
                                             &batch[b].error);
        }
        for (int b = 0; b < count; b++) {
            int frame = first + b;
            char name[32];
            if (status == MF_OK && batch[b].status != MF_OK)
                status = mf__error_set(err, batch[b].status, "%s", batch[b].error.message);
            if (status == MF_OK) {
                snprintf(name, sizeof name, "frame_%04d.ply", frame);
                status = join_path(path, sizeof path, dir, name, err);
            }
            if (status == MF_OK)
                status = mf_mesh_write(path, batch[b].mesh, NULL, err);
            if (status == MF_OK && batch[b].labels) {
                status = join_path(path, sizeof path, dir, "labels.txt", err);
                if (status == MF_OK)
                    status = mf_labels_write(path, batch[b].labels, batch[b].mesh->vertex_count, err);
            }
            mf_mesh_free(batch[b].mesh);
            free(batch[b].labels);
            batch[b].mesh = NULL;
            batch[b].labels = NULL;
            if (status == MF_OK && progress && progress(user, (size_t)frame + 1, (size_t)frames))
                status = mf__error_set(err, MF_ERROR_INTERRUPTED, "synth: stopped after frame %d", frame);
        }
    }
    if (status == MF_OK)
        status = join_path(path, sizeof path, dir, "rig.json", err);
    if (status == MF_OK)
        status = mf_rig_write(path, &synth->rest_rig, err);
    if (status == MF_OK)
        status = join_path(path, sizeof path, dir, "joints.json", err);
    if (status == MF_OK)
        status = mf_motion_write(path, truth, err);
    mf_motion_free(truth);
    free(batch);
    return status;
}
