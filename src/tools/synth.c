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
 * - Kinematics: exactly the tracker's (body.c, Eq. 1 of the paper), 33 DOF;
 *   the motions and the start poses are in synth_motion.c: frame 0 is the
 *   start pose, and the motion plays from it.
 * - Clothing: more implicit pieces in the same smooth union, so the surface
 *   stays one closed mesh: a coat (thicker copies of the torso and arm
 *   pieces, fixed to their segments) or a dress (a capped cone, Quilez's
 *   exact distance, hanging from the pelvis along the thighs' mean direction
 *   of a moment earlier: cloth lags the legs). Clothing never changes the
 *   true joints, and never labels a vertex: the body part under it does.
 * - Surface: marching cubes (marching_cubes.c) on a grid of H / resolution
 *   cells, shifted by a random sub-cell offset per frame. Ambiguous faces
 *   are resolved by the asymptotic decider (Nielson and Hamann 1991), so the
 *   mesh is closed, manifold and consistently oriented.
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
#include "base/rng.h"
#include "driver/run_folder.h"
#include "tools/marching_cubes.h"
#include "tools/synth_internal.h"

/* ---------------------------------------------------------------- options */

#define DEFAULT_FRAMES 60
#define DEFAULT_FPS 30.0
#define DEFAULT_HEIGHT 1.7
#define DEFAULT_RESOLUTION 160
#define DEFAULT_AMPLITUDE 1.0
#define MAX_FRAMES 1000000
#define MAX_PRIMITIVES 32
/* The dress: a skirt from the hips (its top inside the pelvis) to below the
 * knees, wide enough at the hem for both legs in a stride; its axis follows
 * the thighs' mean direction a twentieth of the clip earlier (the lag of the
 * cloth). Fractions of the height. */
#define SKIRT_TOP_HEIGHT 0.560
#define SKIRT_LENGTH 0.340
#define SKIRT_TOP_RADIUS 0.075
#define SKIRT_HEM_RADIUS 0.220
#define SKIRT_LAG 0.05
/* The coat: this much thicker than the torso and the arms it covers. */
#define COAT_THICKNESS 0.025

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

typedef enum primitive_kind { PRIMITIVE_ROUND_CONE, PRIMITIVE_ELLIPSOID, PRIMITIVE_CAPPED_CONE } primitive_kind;

/* A piece of the body. Round cone: spheres of radius ra at a and rb at b and
 * the cone tangent to both. Capped cone (the skirt): the frustum between the
 * discs of radius ra at a and rb at b, flat ends. Ellipsoid: centre a,
 * semi-axes along the rows of axes_frame (unit world vectors). outfit: a
 * piece of clothing, part of the surface but never a vertex's label; covers:
 * the segments under it (bit s for segment s), the labels its surface takes. */
typedef struct primitive {
    primitive_kind kind;
    int segment;
    int outfit;
    unsigned covers;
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
    double (*skirt_axes)[3];             /* dress: per frame, the skirt's axis (world, unit); else NULL */
    double skirt_top[3];                 /* dress: the centre of the skirt's top, frame 0 */
    mf__marching_cubes *cubes;           /* the surface extractor's case tables */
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

/* The sizes the start poses aim with, written once here for build_body too. */
static void body_sizes(double H, double w, mf__synth_sizes *z)
{
    z->hand_reach = 0.040 * H;
    z->hand_half_width = 0.014 * H * w;
    z->thigh_radius_hip = 0.045 * H * w;
    z->thigh_radius_knee = 0.032 * H * w;
    z->ankle_radius = 0.020 * H * w;
    z->wrist_radius = 0.015 * H * w;
    z->pelvis_height = 0.540 * H;
    z->pelvis_half_width = 0.094 * H * w;
}

/* The standing construction pose: arms 20 deg out from the sides (average build), legs 3 deg
 * apart, facing +z, feet on y = 0. Fractions of the height H. */
static void build_body(double height, double thickness, mf_rig *rig, primitive *list, int *count,
                       mf__synth_sizes *z)
{
    const double H = height, w = thickness, head_w = sqrt(thickness);
    body_sizes(H, w, z);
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
    mf_v3_set(c, 0, z->pelvis_height, -0.005 * H);
    add_ellipsoid(list, count, MF_SEGMENT_TORSO, c, up, z->pelvis_half_width, 0.058 * H, 0.064 * H * w);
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
        add_round_cone(list, count, forearm, elbow, wrist, 0.021 * H * w, z->wrist_radius);
        double arm_dir[3];
        mf_v3_sub(arm_dir, wrist, elbow);
        mf_v3_normalize(arm_dir);
        /* The hand overlaps the wrist sphere so that it stays attached on coarse grids. */
        mf_v3_set(c, wrist[0] + z->hand_reach * arm_dir[0], wrist[1] + z->hand_reach * arm_dir[1], wrist[2]);
        add_ellipsoid(list, count, forearm, c, arm_dir, z->hand_half_width, 0.052 * H, 0.026 * H * w);
        add_round_cone(list, count, thigh, hip, knee, z->thigh_radius_hip, z->thigh_radius_knee);
        add_round_cone(list, count, shin, knee, ankle, z->thigh_radius_knee, z->ankle_radius);
        mf_v3_set(c, knee[0], knee[1] - 0.075 * H, knee[2] - 0.008 * H);
        add_ellipsoid(list, count, shin, c, up, 0.032 * H * w, 0.075 * H, 0.035 * H * w);
        mf_v3_set(c, ankle[0], 0.022 * H, ankle[2] - 0.025 * H);
        mf_v3_set(d, ankle[0], 0.014 * H, ankle[2] + 0.091 * H);
        add_round_cone(list, count, shin, c, d, 0.022 * H * w, 0.014 * H * w);
    }
}

/* The coat: the torso from the neck to a hem below the hips and the arms to
 * near the wrists, COAT_THICKNESS thicker (the sleeves taper to a cuff), each
 * piece fixed to the segment it covers. */
static void add_coat(double H, double w, const mf_rig *rig, primitive *list, int *count)
{
    const double up[3] = {0, 1, 0}, t = COAT_THICKNESS * H;
    double c[3], d[3];
    mf_v3_set(c, 0, 0.735 * H, 0);
    add_ellipsoid(list, count, MF_SEGMENT_TORSO, c, up, 0.096 * H * w + t, 0.090 * H, 0.066 * H * w + t);
    mf_v3_set(c, 0, 0.635 * H, -0.005 * H);
    add_ellipsoid(list, count, MF_SEGMENT_TORSO, c, up, 0.083 * H * w + t, 0.075 * H, 0.060 * H * w + t);
    mf_v3_set(c, 0, 0.525 * H, -0.005 * H);
    add_ellipsoid(list, count, MF_SEGMENT_TORSO, c, up, 0.094 * H * w + t, 0.065 * H, 0.064 * H * w + t);
    mf_v3_set(c, 0.095 * H, 0.805 * H, -0.005 * H);
    mf_v3_set(d, -0.095 * H, 0.805 * H, -0.005 * H);
    add_round_cone(list, count, MF_SEGMENT_TORSO, c, d, 0.034 * H * w + t, 0.034 * H * w + t);
    for (int side = 1; side >= -1; side -= 2) {
        int left = side > 0;
        const double *shoulder = rig->joints[left ? MF_JOINT_LEFT_SHOULDER : MF_JOINT_RIGHT_SHOULDER];
        const double *elbow = rig->joints[left ? MF_JOINT_LEFT_ELBOW : MF_JOINT_RIGHT_ELBOW];
        double cuff[3];
        mf_v3_lerp(cuff, elbow, rig->ends[left ? MF_END_LEFT_HAND : MF_END_RIGHT_HAND], 0.85);
        add_round_cone(list, count, left ? MF_SEGMENT_LEFT_UPPER_ARM : MF_SEGMENT_RIGHT_UPPER_ARM, shoulder, elbow,
                       0.027 * H * w + t, 0.021 * H * w + 0.8 * t);
        add_round_cone(list, count, left ? MF_SEGMENT_LEFT_FOREARM : MF_SEGMENT_RIGHT_FOREARM, elbow, cuff,
                       0.021 * H * w + 0.8 * t, 0.015 * H * w + 0.6 * t);
    }
    const unsigned arms = 1u << MF_SEGMENT_LEFT_UPPER_ARM | 1u << MF_SEGMENT_LEFT_FOREARM |
                          1u << MF_SEGMENT_RIGHT_UPPER_ARM | 1u << MF_SEGMENT_RIGHT_FOREARM;
    for (int i = *count - 8; i < *count; i++) {
        list[i].outfit = 1;
        list[i].covers = 1u << MF_SEGMENT_TORSO | arms;
    }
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

/* Exact distance to a capped cone (Quilez). */
static double capped_cone_distance(const primitive *p, const double q[3])
{
    double ba[3], pa[3];
    mf_v3_sub(ba, p->b, p->a);
    mf_v3_sub(pa, q, p->a);
    double rba = p->rb - p->ra, baba = mf_v3_dot(ba, ba), papa = mf_v3_dot(pa, pa);
    double paba = mf_v3_dot(pa, ba) / baba;
    double x = sqrt(fmax(papa - paba * paba * baba, 0));
    double cax = fmax(0, x - (paba < 0.5 ? p->ra : p->rb)), cay = fabs(paba - 0.5) - 0.5;
    double f = (rba * (x - p->ra) + paba * baba) / (rba * rba + baba);
    f = f < 0 ? 0 : f > 1 ? 1 : f;
    double cbx = x - p->ra - f * rba, cby = paba - f;
    double sign = cbx < 0 && cay < 0 ? -1 : 1;
    return sign * sqrt(fmin(cax * cax + cay * cay * baba, cbx * cbx + cby * cby * baba));
}

static double primitive_distance(const primitive *p, const double q[3])
{
    switch (p->kind) {
    case PRIMITIVE_ROUND_CONE: return round_cone_distance(p, q);
    case PRIMITIVE_CAPPED_CONE: return capped_cone_distance(p, q);
    default: return ellipsoid_distance(p, q);
    }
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
        if (p->kind != PRIMITIVE_ELLIPSOID) { /* a capped cone lies inside the round one */
            lo[i] = fmin(p->a[i] - p->ra, p->b[i] - p->rb);
            hi[i] = fmax(p->a[i] + p->ra, p->b[i] + p->rb);
        } else {
            double e = 0;
            for (int row = 0; row < 3; row++) {
                double reach = p->semi_axes[row] * p->axes_frame[3 * row + i];
                e += reach * reach;
            }
            e = sqrt(e);
            lo[i] = p->a[i] - e;
            hi[i] = p->a[i] + e;
        }
    }
}

static void enclose(primitive *p)
{
    if (p->kind != PRIMITIVE_ELLIPSOID) {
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

/* The skirt of a frame: its top carried by the torso, its axis the lagging one. */
static void pose_skirt(const mf_synth *synth, int frame, const segment_transforms *t, primitive *out)
{
    const double H = synth->options.height;
    memset(out, 0, sizeof *out);
    out->kind = PRIMITIVE_CAPPED_CONE;
    out->segment = MF_SEGMENT_TORSO;
    out->outfit = 1;
    out->covers = 1u << MF_SEGMENT_TORSO | 1u << MF_SEGMENT_LEFT_THIGH | 1u << MF_SEGMENT_LEFT_SHIN |
                  1u << MF_SEGMENT_RIGHT_THIGH | 1u << MF_SEGMENT_RIGHT_SHIN;
    transform_point(t->rotation[MF_SEGMENT_TORSO], t->translation[MF_SEGMENT_TORSO], synth->skirt_top, out->a);
    for (int a = 0; a < 3; a++)
        out->b[a] = out->a[a] + SKIRT_LENGTH * H * synth->skirt_axes[frame][a];
    out->ra = SKIRT_TOP_RADIUS * H * build_thickness[synth->options.build];
    out->rb = SKIRT_HEM_RADIUS * H * build_thickness[synth->options.build];
}

static void pose_body(const mf_synth *synth, int frame, posed_body *out)
{
    compute_transforms(&synth->rest_rig, &synth->poses[frame], &out->transforms);
    out->count = synth->primitive_count;
    for (int i = 0; i < out->count; i++) {
        const primitive *rest = &synth->rest_primitives[i];
        pose_primitive(rest, out->transforms.rotation[rest->segment], out->transforms.translation[rest->segment],
                       &out->primitives[i]);
    }
    if (synth->skirt_axes)
        pose_skirt(synth, frame, &out->transforms, &out->primitives[out->count++]);
    for (int i = 0; i < out->count; i++) {
        primitive_bounds(&out->primitives[i], out->lo[i], out->hi[i]);
        enclose(&out->primitives[i]);
    }
}

/* The label rule, fed one primitive's distance at a time: the segment of the
 * nearest primitive; where that is clothing, the nearest of the segments it
 * covers (the body part underneath: a skirt's surface is torso or leg, never
 * the hand beside it). */
typedef struct nearest_part {
    double nearest;                   /* of all primitives */
    const primitive *closest;
    double segment[MF_SEGMENT_COUNT]; /* per segment, of its body primitives */
} nearest_part;

static void nearest_begin(nearest_part *n)
{
    n->nearest = HUGE_VAL;
    n->closest = NULL;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        n->segment[s] = HUGE_VAL;
}

static void nearest_add(nearest_part *n, const primitive *p, double d)
{
    if (d < n->nearest) {
        n->nearest = d;
        n->closest = p;
    }
    if (!p->outfit && d < n->segment[p->segment])
        n->segment[p->segment] = d;
}

static int nearest_label(const nearest_part *n)
{
    if (!n->closest)
        return 0;
    if (!n->closest->outfit)
        return n->closest->segment;
    int best = MF_SEGMENT_TORSO;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        if ((n->closest->covers >> s & 1u) && n->segment[s] < n->segment[best])
            best = s;
    return best;
}

/* Field value at a point, and its label (nearest_label). */
static double body_field(const posed_body *body, double blend, const double q[3], int *out_segment)
{
    double value = HUGE_VAL;
    nearest_part n;
    nearest_begin(&n);
    for (int i = 0; i < body->count; i++) {
        double d = primitive_distance(&body->primitives[i], q);
        value = i == 0 ? d : smooth_min(value, d, blend);
        nearest_add(&n, &body->primitives[i], d);
    }
    if (out_segment)
        *out_segment = nearest_label(&n);
    return value;
}

/* ---------------------------------------------------------------- creation */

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
        .start_pose = MF_SYNTH_START_STAND,
        .outfit = MF_SYNTH_OUTFIT_NONE,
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
    if ((int)o.start_pose < 0 || o.start_pose >= MF_SYNTH_START_COUNT)
        return mf__error_set(err, MF_ERROR_INVALID, "synth: unknown start pose %d", (int)o.start_pose);
    if ((int)o.outfit < 0 || o.outfit >= MF_SYNTH_OUTFIT_COUNT)
        return mf__error_set(err, MF_ERROR_INVALID, "synth: unknown outfit %d", (int)o.outfit);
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

/* The pose of the clip at phase u relative to the construction pose: the
 * motion played from the start pose. Stand is the construction pose, so
 * there the motion is used as it is (the same numbers as before start poses
 * existed). */
static void clip_pose(const mf_synth_options *o, const mf__synth_global_pose *start, double u,
                      mf__synth_global_pose *out)
{
    if (o->start_pose == MF_SYNTH_START_STAND) {
        mf__synth_motion_evaluate(o->motion, u, o->amplitude, o->height, out);
        return;
    }
    mf__synth_global_pose motion;
    mf__synth_motion_evaluate(o->motion, u, o->amplitude, o->height, &motion);
    mf__synth_compose(start, &motion, out);
}

/* The skirt's axis in each frame: the mean direction of the two thighs
 * SKIRT_LAG of the clip earlier (looping for the periodic motions, held at
 * the start for the turn), in the world. */
static mf_status place_skirt(mf_synth *synth, const mf_rig *construction, const mf__synth_global_pose *start,
                             const segment_transforms *to_rest, mf_error *err)
{
    const mf_synth_options *o = &synth->options;
    synth->skirt_axes = malloc((size_t)o->frames * sizeof *synth->skirt_axes);
    if (!synth->skirt_axes)
        return mf__error_set(err, MF_ERROR_NOMEM, "synth: out of memory for %d frames", o->frames);
    double top[3] = {0, SKIRT_TOP_HEIGHT * o->height, -0.005 * o->height};
    transform_point(to_rest->rotation[MF_SEGMENT_TORSO], to_rest->translation[MF_SEGMENT_TORSO], top,
                    synth->skirt_top);
    for (int f = 0; f < o->frames; f++) {
        double u = mf__synth_clip_phase(o->motion, f, o->frames) - SKIRT_LAG;
        if (u < 0)
            u = o->motion == MF_SYNTH_MOTION_TURN ? 0 : u + 1;
        mf__synth_global_pose g;
        clip_pose(o, start, u, &g);
        double *axis = synth->skirt_axes[f];
        mf_v3_set(axis, 0, 0, 0);
        for (int thigh = MF_SEGMENT_LEFT_THIGH; thigh <= MF_SEGMENT_RIGHT_THIGH; thigh += 2) {
            double bone[3], turned[3];
            mf_v3_sub(bone, construction->joints[thigh + 1], construction->joints[thigh]);
            mf_quat_rotate(g.rotations[thigh], bone, turned);
            mf_v3_add(axis, axis, turned);
        }
        mf_v3_normalize(axis);
    }
    return MF_OK;
}

/* The construction pose, moved to the clip's first frame, is the rest
 * (frame 0); every frame's pose is relative to it. */
static mf_status place_body(mf_synth *synth, const mf_rig *construction, const primitive *parts, int count,
                            const mf__synth_global_pose *start, mf_error *err)
{
    const mf_synth_options *o = &synth->options;
    mf__synth_global_pose first, current;
    clip_pose(o, start, mf__synth_clip_phase(o->motion, 0, o->frames), &first);
    mf_pose first_pose;
    mf__synth_global_to_pose(&first, &first_pose);
    mf_pose_apply_rig(construction, &first_pose, &synth->rest_rig);
    segment_transforms to_rest;
    compute_transforms(construction, &first_pose, &to_rest);
    synth->primitive_count = count;
    for (int i = 0; i < count; i++)
        pose_primitive(&parts[i], to_rest.rotation[parts[i].segment], to_rest.translation[parts[i].segment],
                       &synth->rest_primitives[i]);
    build_patterns(synth);
    for (int f = 0; f < o->frames; f++) {
        clip_pose(o, start, mf__synth_clip_phase(o->motion, f, o->frames), &current);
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
    if (o->outfit == MF_SYNTH_OUTFIT_DRESS)
        return place_skirt(synth, construction, start, &to_rest, err);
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
    if (!synth->poses) {
        mf_synth_free(synth);
        return mf__error_set(err, MF_ERROR_NOMEM, "synth: out of memory for %d frames", o.frames);
    }
    status = mf__marching_cubes_create(&synth->cubes, err);
    if (status != MF_OK) {
        mf_synth_free(synth);
        return status;
    }

    mf_rig construction;
    primitive parts[MAX_PRIMITIVES];
    int count = 0;
    mf__synth_sizes sizes;
    build_body(o.height, build_thickness[o.build], &construction, parts, &count, &sizes);
    if (o.outfit == MF_SYNTH_OUTFIT_COAT)
        add_coat(o.height, build_thickness[o.build], &construction, parts, &count);
    mf__synth_global_pose start;
    mf__synth_start_evaluate(o.start_pose, &construction, &sizes, o.height, &start);
    status = place_body(synth, &construction, parts, count, &start, err);
    if (status != MF_OK) {
        mf_synth_free(synth);
        return status;
    }
    *out_synth = synth;
    return MF_OK;
}

void mf_synth_free(mf_synth *synth)
{
    if (!synth)
        return;
    free(synth->poses);
    free(synth->skirt_axes);
    mf__marching_cubes_free(synth->cubes);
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

/* ---------------------------------------------------------------- sampling */

#define FAR_OUTSIDE 1e30f

/* A grid around the posed body, shifted by a sub-cell offset drawn for this
 * frame from the seed, so frames never share sample points. */
static mf_status fit_grid(const mf_synth *synth, const posed_body *body, int frame, mf__sample_grid *grid,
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
        double offset = mf__rng_unit(&state);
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
static void sample_field(const mf_synth *synth, const posed_body *body, const mf__sample_grid *grid, float *field)
{
    const double h = grid->h, reach = 2 * h + synth->blend;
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
                float *row = field + mf__voxel_index(grid->dims, 0, (size_t)j, (size_t)k);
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

/* The hue of each outfit's cloth. */
static const double outfit_hues[MF_SYNTH_OUTFIT_COUNT] = {0, 330, 20};

/* Label by nearest_label; colour from the point's position in the label's
 * segment's frame-0 pose, in the cloth's hue where the nearest primitive is
 * clothing. */
static void color_vertices(const mf_synth *synth, const posed_body *body, mf_mesh *mesh, uint8_t *labels)
{
    const double period = 0.06 * synth->options.height;
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        const float *p = mesh->positions + 3 * v;
        double q[3] = {p[0], p[1], p[2]};
        nearest_part n;
        nearest_begin(&n);
        for (int i = 0; i < body->count; i++) {
            const primitive *prim = &body->primitives[i];
            /* A primitive whose enclosing sphere is farther than the nearest so far cannot be nearer,
             * on the body's surface. Clothing puts vertices farther out, where the ellipsoid's distance
             * is only a bound, and needs every segment's distance: there every primitive is measured,
             * as mf_synth_field does. */
            if (!synth->options.outfit && mf_v3_distance(q, prim->centre) - prim->radius > n.nearest)
                continue;
            nearest_add(&n, prim, primitive_distance(prim, q));
        }
        int segment = nearest_label(&n), cloth = n.closest && n.closest->outfit;
        const double *r = body->transforms.rotation[segment], *t = body->transforms.translation[segment];
        double local[3], rest[3];
        mf_v3_sub(local, q, t);
        for (int a = 0; a < 3; a++) /* R^T (q - t) */
            rest[a] = r[a] * local[0] + r[3 + a] * local[1] + r[6 + a] * local[2];
        pattern fabric = synth->patterns[segment];
        if (cloth)
            fabric.hue = outfit_hues[synth->options.outfit];
        pattern_color(&fabric, period, rest, mesh->colors + 3 * v);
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
    mf__sample_grid grid;
    mf_status status = fit_grid(synth, &body, frame, &grid, err);
    if (status != MF_OK)
        return status;
    float *field = malloc(grid.nodes * sizeof *field);
    mf_mesh *mesh = NULL;
    uint8_t *labels = NULL;
    if (!field) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "synth: frame %d: out of memory for a grid of %zu nodes",
                               frame, grid.nodes);
        goto cleanup;
    }
    sample_field(synth, &body, &grid, field);
    status = mf__marching_cubes_extract(synth->cubes, &grid, field, 1, &mesh, err);
    if (status != MF_OK)
        goto cleanup;
    if (out_labels) {
        labels = malloc(mesh->vertex_count ? mesh->vertex_count : 1);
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
    /* An earlier sequence here goes before the first new frame: its
     * joints.json (written last, it marks a complete set), then its frames,
     * so the folder never mixes two (a shorter one would leave frames). */
    if (status == MF_OK)
        status = mf__run_folder_remove(dir, "joints.json", err);
    if (status == MF_OK)
        status = mf__run_folder_clear(dir, 0, MF_MESH_FORMAT_PLY, err);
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

/* Placeholders until the poses and outfits are built. */
static const char *const pose_names[MF_SYNTH_START_COUNT] = {"stand",   "a-pose",   "t-pose", "thighs", "hips",
                                                             "crossed", "together", "step",   "crouch"};
static const char *const outfit_names[MF_SYNTH_OUTFIT_COUNT] = {"none", "dress", "coat"};

const char *mf_synth_start_pose_name(mf_synth_start_pose pose)
{
    assert((int)pose >= 0 && pose < MF_SYNTH_START_COUNT);
    return pose_names[pose];
}

int mf_synth_start_pose_from_name(const char *name)
{
    assert(name);
    for (int i = 0; i < MF_SYNTH_START_COUNT; i++)
        if (strcmp(name, pose_names[i]) == 0)
            return i;
    return -1;
}

const char *mf_synth_outfit_name(mf_synth_outfit outfit)
{
    assert((int)outfit >= 0 && outfit < MF_SYNTH_OUTFIT_COUNT);
    return outfit_names[outfit];
}

int mf_synth_outfit_from_name(const char *name)
{
    assert(name);
    for (int i = 0; i < MF_SYNTH_OUTFIT_COUNT; i++)
        if (strcmp(name, outfit_names[i]) == 0)
            return i;
    return -1;
}
