/* The pacing of mid-frames (Xu, Yamasaki and Aizawa, section 4, beyond the
 * paper's fixed halving):
 *
 * - The output rate (mf_rate): output frame k sits at fraction s between input
 *   frames floor(k * step) and the next, step = fps_in / fps_out as an exact
 *   fraction, so long sequences never drift.
 * - The pose at fraction s between two tracked poses, the path every vertex
 *   follows: MF_INTERP_TIMING_CONSTANT slerps each segment's global rotation
 *   (a limb's as swing of its bone and twist about it, see
 *   swing_twist_slerp) and lerps the torso translation;
 *   MF_INTERP_TIMING_SMOOTH runs a Catmull-Rom spline through the poses
 *   before and after as well, so the motion does not change speed at every
 *   input frame. Forward kinematics (body.c) then chains every joint through
 *   its parent, so bones keep their lengths. */
#include <assert.h>
#include <math.h>
#include <string.h>

#include "base/internal.h"
#include "base/mathx.h"

#define RATE_MAX_TERM ((uint64_t)1 << 31)
#define RATE_FPS_SCALE 1000000.0

static uint64_t gcd_u64(uint64_t a, uint64_t b)
{
    while (b) {
        uint64_t r = a % b;
        a = b;
        b = r;
    }
    return a;
}

void mf_rate_from_factor(uint32_t factor, mf_rate *out_rate)
{
    assert(factor >= 1 && out_rate);
    out_rate->step_num = 1;
    out_rate->step_den = factor;
}

mf_status mf_rate_from_fps(double fps_in, double fps_out, mf_rate *out_rate, mf_error *err)
{
    assert(out_rate);
    if (!(fps_in > 0 && fps_in <= 1000) || !(fps_out > 0 && fps_out <= 1000))
        return mf__error_set(err, MF_ERROR_INVALID, "frame rates must lie in (0, 1000], not %g -> %g",
                             fps_in, fps_out);
    uint64_t num = (uint64_t)llround(fps_in * RATE_FPS_SCALE);
    uint64_t den = (uint64_t)llround(fps_out * RATE_FPS_SCALE);
    if (num == 0 || den == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "frame rates below 1e-6 fps: %g -> %g", fps_in, fps_out);
    uint64_t g = gcd_u64(num, den);
    num /= g;
    den /= g;
    /* Keeps k * num within 64 bits in mf_rate_locate's split product. */
    while (num > RATE_MAX_TERM || den > RATE_MAX_TERM) {
        num = (num + 1) / 2;
        den = (den + 1) / 2;
    }
    out_rate->step_num = num;
    out_rate->step_den = den;
    return MF_OK;
}

/* floor(a * num / den) and its remainder, without overflowing 64 bits for
 * num, den <= 2^31: a * num = (q * den + r) * num. */
static uint64_t scaled_floor(uint64_t a, uint64_t num, uint64_t den, uint64_t *out_remainder)
{
    uint64_t q = a / den, r = a % den;
    uint64_t rn = r * num;
    if (out_remainder)
        *out_remainder = rn % den;
    return q * num + rn / den;
}

uint64_t mf_rate_output_count(const mf_rate *rate, uint64_t input_count)
{
    assert(rate && rate->step_num > 0 && rate->step_den > 0);
    if (input_count == 0)
        return 0;
    /* The last output k satisfies k * num / den <= input_count - 1. */
    return scaled_floor(input_count - 1, rate->step_den, rate->step_num, NULL) + 1;
}

void mf_rate_locate(const mf_rate *rate, uint64_t output_index, uint64_t *out_input,
                    double *out_fraction, int *out_is_input)
{
    assert(rate && rate->step_num > 0 && rate->step_den > 0);
    uint64_t remainder = 0;
    uint64_t input = scaled_floor(output_index, rate->step_num, rate->step_den, &remainder);
    if (out_input)
        *out_input = input;
    if (out_fraction)
        *out_fraction = (double)remainder / (double)rate->step_den;
    if (out_is_input)
        *out_is_input = remainder == 0;
}

/* The rest direction of a limb's bone: from its joint to its only child's
 * joint or to its end. 0 for the torso (several children) and for a
 * segment whose end the rig does not give. */
static int rest_bone(const mf_rig *rest, int segment, double out_direction[3])
{
    const double *joint = rest->joints[segment];
    const double *far = NULL;
    int children = 0;
    for (int child = 0; child < MF_SEGMENT_COUNT; child++) {
        if (mf_segment_parent(child) == segment) {
            far = rest->joints[child];
            children++;
        }
    }
    for (int end = 0; end < MF_END_COUNT; end++) {
        if (mf_end_segment(end) == segment && rest->has_end[end]) {
            far = rest->ends[end];
            children++;
        }
    }
    if (children != 1 || segment == MF_SEGMENT_TORSO)
        return 0;
    mf_v3_sub(out_direction, far, joint);
    return mf_v3_normalize(out_direction) > 0;
}

/* Rotation by fraction s of the way from qa to qb, split into swing and twist
 * about the bone: delta = qb qa^-1 = swing * twist, with twist about the
 * bone's direction at qa and swing turning that direction the shortest way.
 * Slerping each on its own moves the bone along the great circle from its
 * first to its last direction. This matters for tracked poses: a limb is
 * nearly a solid of revolution, so the tracker cannot see its twist and
 * picks any, and slerping the whole delta would then swing the limb off
 * the plane of its true motion midway, though both end poses are right. */
static void swing_twist_slerp(const double qa[4], const double qb[4], const double bone_rest[3], double fraction,
                              double out[4])
{
    double bone[3], inverse[4], delta[4];
    mf_quat_rotate(qa, bone_rest, bone);
    mf_quat_conjugate(inverse, qa);
    mf_quat_multiply(delta, qb, inverse);
    mf_quat_canonicalize(delta);
    const double along = delta[1] * bone[0] + delta[2] * bone[1] + delta[3] * bone[2];
    double twist[4] = {delta[0], along * bone[0], along * bone[1], along * bone[2]};
    if (twist[0] * twist[0] + along * along < 1e-24) {
        /* A half turn with no twist part: nothing to split. */
        mf_quat_identity(twist);
    }
    mf_quat_normalize(twist);
    double twist_inverse[4], swing[4];
    mf_quat_conjugate(twist_inverse, twist);
    mf_quat_multiply(swing, delta, twist_inverse);
    double identity[4], swing_s[4], twist_s[4], delta_s[4];
    mf_quat_identity(identity);
    mf_quat_slerp(swing_s, identity, swing, fraction);
    mf_quat_slerp(twist_s, identity, twist, fraction);
    mf_quat_multiply(delta_s, swing_s, twist_s);
    mf_quat_multiply(out, delta_s, qa);
    mf_quat_normalize(out);
}

/* Per segment: the torso's rotation slerped and its translation lerped; each
 * limb's rotation split into swing and twist about its bone, both slerped.
 * body.c's forward kinematics then places every joint from its parent, so
 * bones keep their lengths. */
void mf_pose_interpolate(const mf_rig *rest, const mf_pose *a, const mf_pose *b, double fraction, mf_pose *out)
{
    assert(rest && a && b && out && fraction >= 0 && fraction <= 1);
    mf_pose between;
    for (int i = 0; i < MF_SEGMENT_COUNT; i++) {
        double qa[4], qb[4], bone[3];
        memcpy(qa, a->rotations[i], sizeof qa);
        memcpy(qb, b->rotations[i], sizeof qb);
        mf_quat_normalize(qa);
        mf_quat_normalize(qb);
        if (rest_bone(rest, i, bone))
            swing_twist_slerp(qa, qb, bone, fraction, between.rotations[i]);
        else
            mf_quat_slerp(between.rotations[i], qa, qb, fraction);
    }
    mf_v3_lerp(between.translation, a->translation, b->translation, fraction);
    *out = between;
}

/* Uniform Catmull-Rom through p0 (at u = -1), 0 (u = 0), p2 (u = 1) and p3
 * (u = 2), evaluated at u in [0, 1]. */
static double catmull_rom(double p0, double p2, double p3, double u)
{
    double u2 = u * u, u3 = u2 * u;
    return 0.5 * ((p2 - p0) * u + (2 * p0 + 4 * p2 - p3) * u2 + (-p0 - 3 * p2 + p3) * u3);
}

/* delta = swing * twist, twist about the unit axis: swing's rotation vector
 * and twist's signed angle (radians, in [-pi, pi]). */
static void swing_twist_split(const double delta_in[4], const double axis[3], double out_swing[3],
                              double *out_twist)
{
    double delta[4] = {delta_in[0], delta_in[1], delta_in[2], delta_in[3]};
    mf_quat_canonicalize(delta);
    double along = delta[1] * axis[0] + delta[2] * axis[1] + delta[3] * axis[2];
    double twist[4] = {delta[0], along * axis[0], along * axis[1], along * axis[2]};
    if (twist[0] * twist[0] + along * along < 1e-24) {
        mf_quat_identity(twist);
        along = 0;
    }
    mf_quat_normalize(twist);
    *out_twist = 2.0 * atan2(along, delta[0]);
    double twist_inverse[4], swing[4];
    mf_quat_conjugate(twist_inverse, twist);
    mf_quat_multiply(swing, delta, twist_inverse);
    mf_quat_log(swing, out_swing);
}

/* The rotation at u of one segment on the spline through its rotations q[0]
 * (before, or NULL), q[1], q[2] and q[3] (after, or NULL), relative to q[1];
 * bone_rest: the limb's rest bone direction, or NULL (the torso). A missing
 * neighbour is replaced by the pair's own motion continued. */
static void smooth_rotation(const double *const q[4], const double *bone_rest, double u, double out[4])
{
    double axis[3] = {0, 0, 0}, inverse[4];
    if (bone_rest)
        mf_quat_rotate(q[1], bone_rest, axis);
    mf_quat_conjugate(inverse, q[1]);
    double vectors[4][4]; /* per input: 3 rotation-vector components and, for limbs, the twist angle */
    for (int k = 0; k < 4; k += k == 0 ? 2 : 1) {
        if (!q[k])
            continue;
        double delta[4];
        mf_quat_multiply(delta, q[k], inverse);
        mf_quat_normalize(delta);
        if (bone_rest) {
            swing_twist_split(delta, axis, vectors[k], &vectors[k][3]);
        } else {
            mf_quat_log(delta, vectors[k]);
            vectors[k][3] = 0;
        }
    }
    double at_u[4];
    for (int c = 0; c < 4; c++) {
        double p2 = vectors[2][c];
        double p0 = q[0] ? vectors[0][c] : -p2, p3 = q[3] ? vectors[3][c] : 2 * p2;
        at_u[c] = catmull_rom(p0, p2, p3, u);
    }
    double swing[4], twist[4] = {1, 0, 0, 0}, delta[4];
    mf_quat_exp(at_u, swing);
    if (bone_rest)
        mf_quat_from_axis_angle(twist, axis, at_u[3]);
    mf_quat_multiply(delta, swing, twist);
    mf_quat_multiply(out, delta, q[1]);
    mf_quat_normalize(out);
}

void mf_pose_interpolate_smooth(const mf_rig *rest, const mf_pose *before, const mf_pose *a, const mf_pose *b,
                                const mf_pose *after, double fraction, mf_pose *out)
{
    assert(rest && a && b && out && fraction >= 0 && fraction <= 1);
    if (!before && !after) {
        mf_pose_interpolate(rest, a, b, fraction, out);
        return;
    }
    if (fraction == 0 || fraction == 1) {
        *out = fraction == 0 ? *a : *b; /* exactly, though a round trip through log and exp would do */
        return;
    }
    mf_pose between;
    for (int i = 0; i < MF_SEGMENT_COUNT; i++) {
        double quats[4][4], bone[3];
        const mf_pose *poses[4] = {before, a, b, after};
        const double *q[4];
        for (int k = 0; k < 4; k++) {
            q[k] = NULL;
            if (!poses[k])
                continue;
            memcpy(quats[k], poses[k]->rotations[i], sizeof quats[k]);
            mf_quat_normalize(quats[k]);
            q[k] = quats[k];
        }
        smooth_rotation(q, rest_bone(rest, i, bone) ? bone : NULL, fraction, between.rotations[i]);
    }
    for (int c = 0; c < 3; c++) {
        double p2 = b->translation[c] - a->translation[c];
        double p0 = before ? before->translation[c] - a->translation[c] : -p2;
        double p3 = after ? after->translation[c] - a->translation[c] : 2 * p2;
        between.translation[c] = a->translation[c] + catmull_rom(p0, p2, p3, fraction);
    }
    *out = between;
}
