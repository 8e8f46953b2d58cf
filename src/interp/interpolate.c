/* Mid-frames from tracked motion: section 4 of Xu, Yamasaki and Aizawa,
 * "Frame Rate Up-conversion in Time-Varying Mesh by Motion Information".
 *
 * - Vertex binding (binding.c): every vertex of mesh t1 takes the segment of
 *   its nearest reference point (the reference body deformed to t1).
 * - Motion of segment i from t1 to t2: T_i(t2) o T_i(t1)^-1, with T_i the
 *   forward kinematics of Eq. 1 (body.c).
 * - MF_INTERP_LINEAR is the paper's Eq. 3, x(s) = (1 - s) x1 + s x2.
 *   MF_INTERP_RIGID (default) builds the intermediate pose instead: each
 *   segment's global rotation is slerped (a limb's as swing of its bone and
 *   twist about it, see swing_twist_slerp), the torso translation lerped,
 *   and forward kinematics chains every joint through its parent, so a
 *   turning limb follows its arc and keeps its length (the chord of a 90
 *   degree turn is 29% shorter at s = 0.5). The pose paths and the
 *   frame-rate ratio are in timing.c.
 * - End-point correction (beyond the paper, refine.c computes it): the
 *   fraction s of a vertex's offset d at t2 is added at s, turned on the
 *   rigid path by R(s) R(1)^-1 (the vertex's blended rotation at s against
 *   its rotation at t2) so the offset stays fixed to the limb; on the chord
 *   it is s d, i.e. Eq. 3 towards the corrected end point x2 + d.
 * - Joint blending (beyond the paper): a vertex near the boundary between its
 *   segment and an adjacent one blends the two motions with a smoothstep
 *   weight that reaches 1/2 on the boundary, so triangles across a joint
 *   neither tear nor fold.
 *
 * Why dual-quaternion skinning (Kavan et al. 2008) rather than linear blend
 * skinning for the joint blend: the blended vertices are not only those next
 * to the joint centre but the whole ring of the limb's cross-section at the
 * boundary (a radius of several voxels), and between two tracked frames an
 * elbow or knee may bend by 90 degrees or the forearm twist about its axis.
 * Both transforms map the joint to the same place, so their relative motion
 * is a rotation about the joint; LBS averages the two rotated positions on
 * the chord and pulls the ring towards the joint by 1 - cos(theta / 2)
 * (29% at 90 degrees; a twist collapses it: the candy wrapper). DQS blends
 * the rotations themselves, so the ring keeps its distance from the joint.
 * With only two transforms per vertex DQS costs a few more multiplications
 * and needs no care for antipodal quaternions beyond one sign test. */
#include <assert.h>
#include <math.h>
#include <string.h>

#include "base/internal.h"
#include "base/mathx.h"
#include "interp/interp_internal.h"

/* A rigid motion as a unit dual quaternion: real part the rotation q, dual
 * part (1/2) t q, so blending and normalising gives Kavan's DQS. */
typedef struct dual_quat {
    double real[4];
    double dual[4];
} dual_quat;

/* A rigid motion as rotation quaternion, matrix and translation. */
typedef struct rigid_motion {
    double rotation[4];
    double matrix[9];
    double translation[3];
    dual_quat dq;
} rigid_motion;

static void dual_quat_from_motion(const double rotation[4], const double translation[3], dual_quat *out)
{
    const double t[4] = {0, translation[0], translation[1], translation[2]};
    memcpy(out->real, rotation, sizeof out->real);
    mf_quat_multiply(out->dual, t, rotation);
    for (int i = 0; i < 4; i++)
        out->dual[i] *= 0.5;
}

/* Applies a blend w_a A + w_b B of two unit dual quaternions to a point. */
static void dual_quat_blend_apply(const dual_quat *a, double weight_a, const dual_quat *b, double weight_b,
                                  const double point[3], double out[3])
{
    double dot = a->real[0] * b->real[0] + a->real[1] * b->real[1] + a->real[2] * b->real[2] +
                 a->real[3] * b->real[3];
    if (dot < 0)
        weight_b = -weight_b; /* q and -q are the same rotation: blend along the short way */
    double real[4], dual[4];
    for (int i = 0; i < 4; i++) {
        real[i] = weight_a * a->real[i] + weight_b * b->real[i];
        dual[i] = weight_a * a->dual[i] + weight_b * b->dual[i];
    }
    double norm = sqrt(real[0] * real[0] + real[1] * real[1] + real[2] * real[2] + real[3] * real[3]);
    assert(norm > 0); /* weights are at most 1/2 apart from 1/2, so never opposite */
    for (int i = 0; i < 4; i++) {
        real[i] /= norm;
        dual[i] /= norm;
    }
    /* translation = 2 dual conj(real) (vector part) */
    double conj[4], t[4];
    mf_quat_conjugate(conj, real);
    mf_quat_multiply(t, dual, conj);
    double rotated[3];
    mf_quat_rotate(real, point, rotated);
    for (int i = 0; i < 3; i++)
        out[i] = rotated[i] + 2.0 * t[i + 1];
}

/* The motion taking segment `segment` from pose `from` to pose `to`:
 * T(to) o T(from)^-1. */
static void segment_motion(const mf_rig *rest, const mf_pose *from, const mf_pose *to, int segment,
                           rigid_motion *out)
{
    double r_from[9], t_from[3], r_to[9], t_to[3];
    mf_pose_segment_transform(rest, from, segment, r_from, t_from);
    mf_pose_segment_transform(rest, to, segment, r_to, t_to);
    double q_from[4], q_to[4], q_from_inverse[4];
    memcpy(q_from, from->rotations[segment], sizeof q_from);
    memcpy(q_to, to->rotations[segment], sizeof q_to);
    mf_quat_normalize(q_from);
    mf_quat_normalize(q_to);
    mf_quat_conjugate(q_from_inverse, q_from);
    mf_quat_multiply(out->rotation, q_to, q_from_inverse);
    mf_quat_normalize(out->rotation);
    double r_from_t[9], moved_origin[3];
    mf_mat3_transpose(r_from_t, r_from);
    mf_mat3_multiply(out->matrix, r_to, r_from_t);
    mf_mat3_apply(out->matrix, t_from, moved_origin);
    mf_v3_sub(out->translation, t_to, moved_origin);
    dual_quat_from_motion(out->rotation, out->translation, &out->dq);
}

static void move_vertex(const rigid_motion motions[MF_SEGMENT_COUNT], int segment, int partner,
                        double partner_weight, const double point[3], double out[3])
{
    if (partner_weight <= 0 || partner == segment) {
        const rigid_motion *m = &motions[segment];
        mf_mat3_apply(m->matrix, point, out);
        mf_v3_add(out, out, m->translation);
        return;
    }
    dual_quat_blend_apply(&motions[segment].dq, 1.0 - partner_weight, &motions[partner].dq, partner_weight, point,
                          out);
}

/* The rotation part of a vertex's (blended) motion, as DQS blends it. */
static void vertex_rotation(const rigid_motion motions[MF_SEGMENT_COUNT], int segment, int partner,
                            double partner_weight, double out[4])
{
    const double *a = motions[segment].rotation;
    if (partner_weight <= 0 || partner == segment) {
        memcpy(out, a, 4 * sizeof *out);
        return;
    }
    const double *b = motions[partner].rotation;
    double dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
    double weight_b = dot < 0 ? -partner_weight : partner_weight;
    for (int i = 0; i < 4; i++)
        out[i] = (1.0 - partner_weight) * a[i] + weight_b * b[i];
    mf_quat_normalize(out);
}

/* Each segment's motion from pose_t1 to the pose at fraction s, or (chord)
 * all the way to pose_t2. */
static void segment_motions(const mf_rig *rest, const mf_pose *const poses[4], double fraction,
                            const mf_interpolate_options *options, mf_interp_mode mode,
                            rigid_motion out[MF_SEGMENT_COUNT])
{
    const mf_pose *pose_t1 = poses[1], *pose_t2 = poses[2];
    if (mode == MF_INTERP_RIGID) {
        mf_pose between;
        if (options && options->timing == MF_INTERP_TIMING_SMOOTH)
            mf_pose_interpolate_smooth(rest, poses[0], pose_t1, pose_t2, poses[3], fraction, &between);
        else
            mf_pose_interpolate(rest, pose_t1, pose_t2, fraction, &between);
        for (int i = 0; i < MF_SEGMENT_COUNT; i++)
            segment_motion(rest, pose_t1, &between, i, &out[i]);
    } else {
        for (int i = 0; i < MF_SEGMENT_COUNT; i++)
            segment_motion(rest, pose_t1, pose_t2, i, &out[i]);
    }
}

/* The share of a vertex's end-point correction reached at fraction s: on
 * the arc it turns with the vertex, from its orientation at t2 (where it
 * was measured) to the one at s. */
static void add_correction(const rigid_motion at_s[MF_SEGMENT_COUNT], const rigid_motion at_end[MF_SEGMENT_COUNT],
                           int segment, int partner, double partner_weight, double fraction, int turn,
                           const float displacement[3], double inout[3])
{
    double d[3] = {displacement[0], displacement[1], displacement[2]};
    if (turn) {
        double q_s[4], q_end[4], q_end_inverse[4], relative[4], turned[3];
        vertex_rotation(at_s, segment, partner, partner_weight, q_s);
        vertex_rotation(at_end, segment, partner, partner_weight, q_end);
        mf_quat_conjugate(q_end_inverse, q_end);
        mf_quat_multiply(relative, q_s, q_end_inverse);
        mf_quat_rotate(relative, d, turned);
        mf_v3_copy(d, turned);
    }
    for (int a = 0; a < 3; a++)
        inout[a] += fraction * d[a];
}

void mf_interpolate_options_default(mf_interpolate_options *out_options)
{
    memset(out_options, 0, sizeof *out_options);
    out_options->mode = MF_INTERP_RIGID;
    out_options->timing = MF_INTERP_TIMING_SMOOTH;
}

void mf_interpolate_positions(const mf_mesh *mesh_t1, const mf_binding *binding, const mf_rig *rest,
                              const mf_pose *pose_before, const mf_pose *pose_t1, const mf_pose *pose_t2,
                              const mf_pose *pose_after, double fraction, const mf_interpolate_options *options,
                              float *out_positions)
{
    mf_interpolate_positions_refined(mesh_t1, binding, rest, pose_before, pose_t1, pose_t2, pose_after, fraction,
                                     options, NULL, out_positions);
}

void mf_interpolate_positions_refined(const mf_mesh *mesh_t1, const mf_binding *binding, const mf_rig *rest,
                                      const mf_pose *pose_before, const mf_pose *pose_t1, const mf_pose *pose_t2,
                                      const mf_pose *pose_after, double fraction,
                                      const mf_interpolate_options *options, const float *displacements,
                                      float *out_positions)
{
    assert(mesh_t1 && binding && rest && pose_t1 && pose_t2 && out_positions);
    assert(binding->vertex_count == mesh_t1->vertex_count);
    assert(fraction >= 0 && fraction <= 1);
    mf_interpolate_options defaults;
    if (!options) {
        mf_interpolate_options_default(&defaults);
        options = &defaults;
    }
    mf_interp_mode mode = options->mode;
    rigid_motion motions[MF_SEGMENT_COUNT], at_end[MF_SEGMENT_COUNT];
    memset(at_end, 0, sizeof at_end);
    const mf_pose *const poses[4] = {pose_before, pose_t1, pose_t2, pose_after};
    segment_motions(rest, poses, fraction, options, mode, motions);
    const int turn = displacements && mode == MF_INTERP_RIGID;
    if (turn)
        segment_motions(rest, poses, 1.0, options, MF_INTERP_LINEAR, at_end);
    const long long vertex_count = (long long)mesh_t1->vertex_count;
    /* A few hundred nanoseconds a vertex: threads pay off on large meshes only. */
#pragma omp parallel for schedule(static) if (vertex_count > 16384)
    for (long long v = 0; v < vertex_count; v++) {
        const float *p = mesh_t1->positions + 3 * v;
        const double x1[3] = {p[0], p[1], p[2]};
        int segment = binding->segments[v], partner = binding->partners[v];
        double weight = binding->partner_weights[v];
        double moved[3];
        move_vertex(motions, segment, partner, weight, x1, moved);
        if (mode != MF_INTERP_RIGID)
            mf_v3_lerp(moved, x1, moved, fraction);
        if (displacements)
            add_correction(motions, at_end, segment, partner, weight, fraction, turn, displacements + 3 * v, moved);
        for (int a = 0; a < 3; a++)
            out_positions[3 * v + a] = (float)moved[a];
    }
}

mf_status mf_interpolate_mesh(const mf_mesh *mesh_t1, const mf_binding *binding, const mf_rig *rest,
                              const mf_pose *pose_before, const mf_pose *pose_t1, const mf_pose *pose_t2,
                              const mf_pose *pose_after, double fraction, const mf_interpolate_options *options,
                              mf_mesh **out_mesh, mf_error *err)
{
    assert(mesh_t1 && out_mesh);
    *out_mesh = NULL;
    mf_mesh *mesh = NULL;
    mf_status status = mf_mesh_create(mesh_t1->vertex_count, mesh_t1->triangle_count, mesh_t1->colors != NULL,
                                      &mesh, err);
    if (status != MF_OK)
        return status;
    memcpy(mesh->triangles, mesh_t1->triangles, (size_t)mesh_t1->triangle_count * 3 * sizeof(uint32_t));
    if (mesh_t1->colors)
        memcpy(mesh->colors, mesh_t1->colors, (size_t)mesh_t1->vertex_count * 3);
    mf_interpolate_positions(mesh_t1, binding, rest, pose_before, pose_t1, pose_t2, pose_after, fraction, options,
                             mesh->positions);
    *out_mesh = mesh;
    return MF_OK;
}
