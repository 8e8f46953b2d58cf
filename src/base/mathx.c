/* Vector, matrix and quaternion helpers (see mathx.h for the conventions). */
#include <string.h>

#include "base/mathx.h"

double mf_v3_normalize(double v[3])
{
    double length = mf_v3_length(v);
    if (length > 0)
        mf_v3_scale(v, v, 1.0 / length);
    return length;
}

void mf_quat_identity(double q[4])
{
    q[0] = 1; q[1] = 0; q[2] = 0; q[3] = 0;
}

void mf_quat_multiply(double out[4], const double a[4], const double b[4])
{
    double w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    double x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    double y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    double z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    out[0] = w; out[1] = x; out[2] = y; out[3] = z;
}

void mf_quat_conjugate(double out[4], const double q[4])
{
    out[0] = q[0]; out[1] = -q[1]; out[2] = -q[2]; out[3] = -q[3];
}

void mf_quat_normalize(double q[4])
{
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (n > 0) {
        for (int i = 0; i < 4; i++)
            q[i] /= n;
    } else {
        mf_quat_identity(q);
    }
}

void mf_quat_rotate(const double q[4], const double v[3], double out[3])
{
    /* v' = v + 2w (u x v) + 2 u x (u x v), u = (x, y, z) */
    const double u[3] = {q[1], q[2], q[3]};
    double t[3], c[3];
    mf_v3_cross(t, u, v);
    mf_v3_scale(t, t, 2.0);
    mf_v3_cross(c, u, t);
    double r[3];
    for (int i = 0; i < 3; i++)
        r[i] = v[i] + q[0] * t[i] + c[i];
    mf_v3_copy(out, r);
}

void mf_quat_from_axis_angle(double out[4], const double axis[3], double radians)
{
    double a[3] = {axis[0], axis[1], axis[2]};
    if (mf_v3_normalize(a) == 0) {
        mf_quat_identity(out);
        return;
    }
    double s = sin(radians * 0.5);
    out[0] = cos(radians * 0.5);
    out[1] = a[0] * s; out[2] = a[1] * s; out[3] = a[2] * s;
}

void mf_quat_from_euler_xyz(double out[4], double rx, double ry, double rz)
{
    static const double x_axis[3] = {1, 0, 0}, y_axis[3] = {0, 1, 0}, z_axis[3] = {0, 0, 1};
    double qx[4], qy[4], qz[4], t[4];
    mf_quat_from_axis_angle(qx, x_axis, rx);
    mf_quat_from_axis_angle(qy, y_axis, ry);
    mf_quat_from_axis_angle(qz, z_axis, rz);
    mf_quat_multiply(t, qy, qx);
    mf_quat_multiply(out, qz, t);
}

void mf_quat_to_matrix(const double q[4], double m[9])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    m[0] = 1 - 2 * (y * y + z * z); m[1] = 2 * (x * y - w * z);     m[2] = 2 * (x * z + w * y);
    m[3] = 2 * (x * y + w * z);     m[4] = 1 - 2 * (x * x + z * z); m[5] = 2 * (y * z - w * x);
    m[6] = 2 * (x * z - w * y);     m[7] = 2 * (y * z + w * x);     m[8] = 1 - 2 * (x * x + y * y);
}

void mf_quat_from_matrix(double out[4], const double m[9])
{
    double trace = m[0] + m[4] + m[8];
    if (trace > 0) {
        double s = 2.0 * sqrt(trace + 1.0);
        out[0] = 0.25 * s;
        out[1] = (m[7] - m[5]) / s;
        out[2] = (m[2] - m[6]) / s;
        out[3] = (m[3] - m[1]) / s;
    } else if (m[0] > m[4] && m[0] > m[8]) {
        double s = 2.0 * sqrt(1.0 + m[0] - m[4] - m[8]);
        out[0] = (m[7] - m[5]) / s;
        out[1] = 0.25 * s;
        out[2] = (m[1] + m[3]) / s;
        out[3] = (m[2] + m[6]) / s;
    } else if (m[4] > m[8]) {
        double s = 2.0 * sqrt(1.0 + m[4] - m[0] - m[8]);
        out[0] = (m[2] - m[6]) / s;
        out[1] = (m[1] + m[3]) / s;
        out[2] = 0.25 * s;
        out[3] = (m[5] + m[7]) / s;
    } else {
        double s = 2.0 * sqrt(1.0 + m[8] - m[0] - m[4]);
        out[0] = (m[3] - m[1]) / s;
        out[1] = (m[2] + m[6]) / s;
        out[2] = (m[5] + m[7]) / s;
        out[3] = 0.25 * s;
    }
    mf_quat_normalize(out);
    mf_quat_canonicalize(out);
}

void mf_quat_slerp(double out[4], const double a[4], const double b[4], double t)
{
    double bb[4] = {b[0], b[1], b[2], b[3]};
    double cosine = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
    if (cosine < 0) {
        cosine = -cosine;
        for (int i = 0; i < 4; i++)
            bb[i] = -bb[i];
    }
    double wa, wb;
    if (cosine > 0.9999995) {
        wa = 1 - t;
        wb = t;
    } else {
        double angle = acos(cosine);
        double s = sin(angle);
        wa = sin((1 - t) * angle) / s;
        wb = sin(t * angle) / s;
    }
    for (int i = 0; i < 4; i++)
        out[i] = wa * a[i] + wb * bb[i];
    mf_quat_normalize(out);
}

double mf_quat_angle(const double q[4])
{
    double w = fabs(q[0]);
    double v = sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    return 2.0 * atan2(v, w);
}

void mf_quat_canonicalize(double q[4])
{
    if (q[0] < 0) {
        for (int i = 0; i < 4; i++)
            q[i] = -q[i];
    }
}

void mf_quat_log(const double q[4], double out[3])
{
    double sign = q[0] < 0 ? -1.0 : 1.0;
    double v = sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(v > 1e-300)) {
        mf_v3_set(out, 0, 0, 0);
        return;
    }
    double scale = sign * 2.0 * atan2(v, fabs(q[0])) / v;
    mf_v3_set(out, q[1] * scale, q[2] * scale, q[3] * scale);
}

void mf_quat_exp(const double r[3], double out[4])
{
    double angle = mf_v3_length(r);
    if (!(angle > 1e-300)) {
        mf_quat_identity(out);
        return;
    }
    double s = sin(0.5 * angle) / angle;
    out[0] = cos(0.5 * angle);
    out[1] = r[0] * s;
    out[2] = r[1] * s;
    out[3] = r[2] * s;
}

void mf_mat3_multiply(double out[9], const double a[9], const double b[9])
{
    double r[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
    memcpy(out, r, sizeof r);
}

void mf_mat3_apply(const double m[9], const double v[3], double out[3])
{
    double r[3];
    for (int i = 0; i < 3; i++)
        r[i] = m[3 * i] * v[0] + m[3 * i + 1] * v[1] + m[3 * i + 2] * v[2];
    mf_v3_copy(out, r);
}

void mf_mat3_transpose(double out[9], const double m[9])
{
    double r[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r[3 * j + i] = m[3 * i + j];
    memcpy(out, r, sizeof r);
}

/* One Jacobi rotation in the (p, q) plane that zeroes a[p][q]. */
static void jacobi_rotate(double a[9], double v[9], int p, int q)
{
    double theta = 0.5 * atan2(2 * a[3 * p + q], a[3 * q + q] - a[3 * p + p]);
    double c = cos(theta), s = sin(theta);
    for (int k = 0; k < 3; k++) {
        double kp = a[3 * k + p], kq = a[3 * k + q];
        a[3 * k + p] = c * kp - s * kq;
        a[3 * k + q] = s * kp + c * kq;
    }
    for (int k = 0; k < 3; k++) {
        double pk = a[3 * p + k], qk = a[3 * q + k];
        a[3 * p + k] = c * pk - s * qk;
        a[3 * q + k] = s * pk + c * qk;
    }
    for (int k = 0; k < 3; k++) {
        double kp = v[3 * k + p], kq = v[3 * k + q];
        v[3 * k + p] = c * kp - s * kq;
        v[3 * k + q] = s * kp + c * kq;
    }
}

void mf_mat3_symmetric_eigen(const double m[9], double values[3], double vectors[3][3])
{
    double a[9], v[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    memcpy(a, m, sizeof a);
    double scale = fabs(a[0]) + fabs(a[4]) + fabs(a[8]);
    for (int sweep = 0; sweep < 32; sweep++) {
        double off = fabs(a[1]) + fabs(a[2]) + fabs(a[5]);
        if (!(off > 1e-15 * scale))
            break;
        for (int p = 0; p < 2; p++)
            for (int q = p + 1; q < 3; q++)
                if (a[3 * p + q] != 0)
                    jacobi_rotate(a, v, p, q);
    }
    int order[3] = {0, 1, 2};
    for (int i = 0; i < 3; i++)
        for (int j = i + 1; j < 3; j++)
            if (a[4 * order[j]] > a[4 * order[i]]) {
                int t = order[i];
                order[i] = order[j];
                order[j] = t;
            }
    for (int i = 0; i < 3; i++) {
        values[i] = a[4 * order[i]];
        for (int k = 0; k < 3; k++)
            vectors[i][k] = v[3 * k + order[i]];
    }
}
