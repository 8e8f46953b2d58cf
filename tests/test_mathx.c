/* Tests for the quaternion and matrix helpers (mathx.c). */
#include "test_support.h"

#include <math.h>

#include "base/mathx.h"

static void test_quaternion_matches_matrix(void **state)
{
    (void)state;
    double q[4], m[9], v[3] = {0.3, -1.2, 2.0}, a[3], b[3];
    mf_quat_from_euler_xyz(q, 0.4, -0.7, 1.1);
    mf_quat_to_matrix(q, m);
    mf_quat_rotate(q, v, a);
    mf_mat3_apply(m, v, b);
    for (int i = 0; i < 3; i++)
        assert_true(fabs(a[i] - b[i]) < 1e-12);
    double back[4];
    mf_quat_from_matrix(back, m);
    mf_quat_canonicalize(q);
    for (int i = 0; i < 4; i++)
        assert_true(fabs(back[i] - q[i]) < 1e-12);
}

static void test_euler_order_is_x_then_y_then_z(void **state)
{
    (void)state;
    double q[4], v[3] = {0, 1, 0}, out[3];
    /* x by 90 deg takes +y to +z; then z by 90 deg leaves +z alone. */
    mf_quat_from_euler_xyz(q, MF_PI / 2, 0, MF_PI / 2);
    mf_quat_rotate(q, v, out);
    assert_true(fabs(out[0]) < 1e-12 && fabs(out[1]) < 1e-12 && fabs(out[2] - 1) < 1e-12);
}

static void test_slerp_halfway_keeps_length_and_halves_angle(void **state)
{
    (void)state;
    double identity[4], q[4], half[4];
    const double axis[3] = {0, 0, 1};
    mf_quat_identity(identity);
    mf_quat_from_axis_angle(q, axis, MF_PI / 2);
    mf_quat_slerp(half, identity, q, 0.5);
    assert_true(fabs(mf_quat_angle(half) - MF_PI / 4) < 1e-12);
    double v[3] = {1, 0, 0}, out[3];
    mf_quat_rotate(half, v, out);
    assert_true(fabs(mf_v3_length(out) - 1) < 1e-12);
}

/* q and -q are one rotation: slerp towards -q(10 deg) turns the short way,
 * 5 deg at s = 1/2 (the long way round would be 175 deg). */
static void test_slerp_takes_the_short_way_to_a_negated_quaternion(void **state)
{
    (void)state;
    const double axis[3] = {0.3, 1, -0.2};
    double identity[4], q[4], negated[4], half[4], expected[4];
    mf_quat_identity(identity);
    mf_quat_from_axis_angle(q, axis, 10 * MF_PI / 180);
    for (int i = 0; i < 4; i++)
        negated[i] = -q[i];
    mf_quat_slerp(half, identity, negated, 0.5);
    mf_quat_from_axis_angle(expected, axis, 5 * MF_PI / 180);
    double v[3] = {1, 0.5, -2}, got[3], want[3];
    mf_quat_rotate(half, v, got);
    mf_quat_rotate(expected, v, want);
    for (int i = 0; i < 3; i++)
        assert_true(fabs(got[i] - want[i]) < 1e-12);
    /* And near the end: 9 of the 10 degrees at s = 0.9. */
    mf_quat_slerp(half, identity, negated, 0.9);
    mf_quat_from_axis_angle(expected, axis, 9 * MF_PI / 180);
    mf_quat_rotate(half, v, got);
    mf_quat_rotate(expected, v, want);
    for (int i = 0; i < 3; i++)
        assert_true(fabs(got[i] - want[i]) < 1e-12);
}

/* Slerp at 1/3 of a 120 deg turn is a 40 deg turn, not a blend of the ends
 * (the linear fallback is only for nearly equal rotations). */
static void test_slerp_is_exact_at_a_third_of_a_wide_turn(void **state)
{
    (void)state;
    const double axis[3] = {0, 0, 1};
    double identity[4], q[4], third[4], expected[4];
    mf_quat_identity(identity);
    mf_quat_from_axis_angle(q, axis, 2 * MF_PI / 3);
    mf_quat_slerp(third, identity, q, 1.0 / 3);
    mf_quat_from_axis_angle(expected, axis, 2 * MF_PI / 9);
    for (int i = 0; i < 4; i++)
        assert_true(fabs(third[i] - expected[i]) < 1e-12);
    /* Two rotations 20 deg apart: still the exact angle at s = 1/4, to 1e-9. */
    mf_quat_from_axis_angle(q, axis, MF_PI / 9);
    mf_quat_slerp(third, identity, q, 0.25);
    assert_true(fabs(mf_quat_angle(third) - MF_PI / 36) < 1e-9);
}

static void test_box_helper_is_closed_and_bounded(void **state)
{
    (void)state;
    const float lo[3] = {-1, -2, -3}, hi[3] = {1, 2, 3};
    mf_mesh *box = mf_test_make_box(lo, hi);
    float bmin[3], bmax[3];
    mf_mesh_compute_bounds(box, bmin, bmax);
    for (int a = 0; a < 3; a++) {
        assert_true(bmin[a] == lo[a]);
        assert_true(bmax[a] == hi[a]);
    }
    /* Signed volume by the divergence theorem: positive for outward faces. */
    double volume = 0;
    for (uint32_t t = 0; t < box->triangle_count; t++) {
        const float *p0 = box->positions + 3 * box->triangles[3 * t];
        const float *p1 = box->positions + 3 * box->triangles[3 * t + 1];
        const float *p2 = box->positions + 3 * box->triangles[3 * t + 2];
        volume += (p0[0] * (p1[1] * p2[2] - p1[2] * p2[1]) - p0[1] * (p1[0] * p2[2] - p1[2] * p2[0]) +
                   p0[2] * (p1[0] * p2[1] - p1[1] * p2[0])) / 6.0;
    }
    assert_true(fabs(volume - 2 * 4 * 6) < 1e-4);
    mf_mesh_free(box);
    mf_mesh_free(NULL);
}

/* A symmetric matrix built as R diag(5, 2, -1) R^T gives back its values,
 * descending, and R's columns (up to sign) as unit eigenvectors. */
static void test_symmetric_eigen_recovers_the_axes(void **state)
{
    (void)state;
    double q[4], r[9], rt[9], d[9] = {5, 0, 0, 0, 2, 0, 0, 0, -1}, rd[9], m[9];
    mf_quat_from_euler_xyz(q, 0.3, -1.1, 2.0);
    mf_quat_to_matrix(q, r);
    mf_mat3_transpose(rt, r);
    mf_mat3_multiply(rd, r, d);
    mf_mat3_multiply(m, rd, rt);
    double values[3], vectors[3][3];
    mf_mat3_symmetric_eigen(m, values, vectors);
    const double expected[3] = {5, 2, -1};
    for (int i = 0; i < 3; i++) {
        assert_true(fabs(values[i] - expected[i]) < 1e-9);
        double column[3] = {r[i], r[3 + i], r[6 + i]};
        assert_true(fabs(fabs(mf_v3_dot(column, vectors[i])) - 1) < 1e-9);
    }
    /* Already diagonal, out of order. */
    const double diagonal[9] = {1, 0, 0, 0, 3, 0, 0, 0, 2};
    mf_mat3_symmetric_eigen(diagonal, values, vectors);
    assert_true(values[0] == 3 && values[1] == 2 && values[2] == 1);
    assert_true(fabs(vectors[0][1]) == 1 && fabs(vectors[1][2]) == 1 && fabs(vectors[2][0]) == 1);
}

static void test_percentile_is_nearest_rank(void **state)
{
    (void)state;
    double values[20];
    for (int i = 0; i < 20; i++)
        values[i] = (double)((i * 7) % 20); /* 0..19, shuffled */
    assert_true(mf_percentile(values, 20, 0.95) == 18.0); /* rank ceil(19) = 19 */
    assert_true(values[0] == 0.0 && values[19] == 19.0); /* sorted in place */
    assert_true(mf_percentile(values, 20, 1.0) == 19.0);
    assert_true(mf_percentile(values, 20, 0.0) == 0.0);
    double one = 4.5;
    assert_true(mf_percentile(&one, 1, 0.95) == 4.5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_quaternion_matches_matrix),
        cmocka_unit_test(test_euler_order_is_x_then_y_then_z),
        cmocka_unit_test(test_slerp_halfway_keeps_length_and_halves_angle),
        cmocka_unit_test(test_slerp_takes_the_short_way_to_a_negated_quaternion),
        cmocka_unit_test(test_slerp_is_exact_at_a_third_of_a_wide_turn),
        cmocka_unit_test(test_box_helper_is_closed_and_bounded),
        cmocka_unit_test(test_percentile_is_nearest_rank),
        cmocka_unit_test(test_symmetric_eigen_recovers_the_axes),
    };
    return MF_TEST_RUN(tests);
}
