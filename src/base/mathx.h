/* Small double-precision vector, matrix and quaternion helpers shared by
 * the body model, the tracker, interpolation, synthesis and rendering.
 * Quaternions are [w, x, y, z], unit length, and rotate by q v q*.
 * Matrices are row-major 3x3 (m[3*row + col]). */
#ifndef MF_MATHX_H
#define MF_MATHX_H

#include <math.h>

#define MF_PI 3.14159265358979323846

static inline void mf_v3_set(double out[3], double x, double y, double z) { out[0] = x; out[1] = y; out[2] = z; }
static inline void mf_v3_copy(double out[3], const double a[3]) { out[0] = a[0]; out[1] = a[1]; out[2] = a[2]; }
static inline void mf_v3_add(double out[3], const double a[3], const double b[3]) { out[0] = a[0] + b[0]; out[1] = a[1] + b[1]; out[2] = a[2] + b[2]; }
static inline void mf_v3_sub(double out[3], const double a[3], const double b[3]) { out[0] = a[0] - b[0]; out[1] = a[1] - b[1]; out[2] = a[2] - b[2]; }
static inline void mf_v3_scale(double out[3], const double a[3], double s) { out[0] = a[0] * s; out[1] = a[1] * s; out[2] = a[2] * s; }
static inline double mf_v3_dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static inline double mf_v3_length(const double a[3]) { return sqrt(mf_v3_dot(a, a)); }
static inline double mf_v3_distance(const double a[3], const double b[3])
{
    double d[3];
    mf_v3_sub(d, a, b);
    return mf_v3_length(d);
}
static inline void mf_v3_cross(double out[3], const double a[3], const double b[3])
{
    double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
    out[0] = x; out[1] = y; out[2] = z;
}
static inline void mf_v3_lerp(double out[3], const double a[3], const double b[3], double t)
{
    for (int i = 0; i < 3; i++)
        out[i] = a[i] + (b[i] - a[i]) * t;
}
/* Returns the length before normalising; leaves a zero vector as it is. */
double mf_v3_normalize(double v[3]);

void mf_quat_identity(double q[4]);
void mf_quat_multiply(double out[4], const double a[4], const double b[4]); /* a then... out = a * b (b applied first) */
void mf_quat_conjugate(double out[4], const double q[4]);
void mf_quat_normalize(double q[4]);
void mf_quat_rotate(const double q[4], const double v[3], double out[3]);
void mf_quat_from_axis_angle(double out[4], const double axis[3], double radians);
/* Rotation by angles (radians) about the fixed x, then y, then z axes: R = Rz * Ry * Rx. */
void mf_quat_from_euler_xyz(double out[4], double rx, double ry, double rz);
void mf_quat_to_matrix(const double q[4], double m[9]);
void mf_quat_from_matrix(double out[4], const double m[9]);
/* Shortest-arc spherical interpolation; t in [0, 1]. */
void mf_quat_slerp(double out[4], const double a[4], const double b[4], double t);
/* Rotation angle of q in radians, in [0, pi]. */
double mf_quat_angle(const double q[4]);
/* Makes w >= 0 (the same rotation). */
void mf_quat_canonicalize(double q[4]);
/* Rotation vector (axis times angle in radians, angle in [0, pi]) of unit q. */
void mf_quat_log(const double q[4], double out[3]);
/* Unit quaternion of rotation vector r (inverse of mf_quat_log). */
void mf_quat_exp(const double r[3], double out[4]);

void mf_mat3_multiply(double out[9], const double a[9], const double b[9]);
void mf_mat3_apply(const double m[9], const double v[3], double out[3]);
void mf_mat3_transpose(double out[9], const double m[9]);
/* Eigen-decomposition of a symmetric 3x3 matrix (row-major) by cyclic Jacobi
 * rotations: values descending, vectors[i] the unit eigenvector of values[i]. */
void mf_mat3_symmetric_eigen(const double m[9], double values[3], double vectors[3][3]);

#endif
