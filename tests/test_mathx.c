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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_quaternion_matches_matrix),
        cmocka_unit_test(test_euler_order_is_x_then_y_then_z),
        cmocka_unit_test(test_slerp_halfway_keeps_length_and_halves_angle),
        cmocka_unit_test(test_box_helper_is_closed_and_bounded),
    };
    return MF_TEST_RUN(tests);
}
