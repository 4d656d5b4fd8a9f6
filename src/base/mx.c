#include "mx.h"

#include <math.h>

mx_mat4 mx_identity(void)
{
    mx_mat4 r;
    int i, j;
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++)
            r.m[i][j] = i == j;
    return r;
}

mx_mat4 mx_mul(mx_mat4 a, mx_mat4 b)
{
    mx_mat4 r;
    int i, j, k;
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++) {
            double s = 0;
            for (k = 0; k < 4; k++)
                s += a.m[i][k] * b.m[k][j];
            r.m[i][j] = s;
        }
    return r;
}

mx_mat4 mx_translate(mx_vec3 t)
{
    mx_mat4 r = mx_identity();
    r.m[0][3] = t.x;
    r.m[1][3] = t.y;
    r.m[2][3] = t.z;
    return r;
}

mx_mat4 mx_scaling(mx_vec3 s)
{
    mx_mat4 r = mx_identity();
    r.m[0][0] = s.x;
    r.m[1][1] = s.y;
    r.m[2][2] = s.z;
    return r;
}

mx_mat4 mx_from_quat(mx_quat q)
{
    mx_mat4 r = mx_identity();
    double l = mx_qdot(q, q), s = l > 0 ? 2.0 / l : 0.0;
    double xs = q.x * s, ys = q.y * s, zs = q.z * s;
    double wx = q.w * xs, wy = q.w * ys, wz = q.w * zs;
    double xx = q.x * xs, xy = q.x * ys, xz = q.x * zs;
    double yy = q.y * ys, yz = q.y * zs, zz = q.z * zs;
    r.m[0][0] = 1 - (yy + zz);
    r.m[0][1] = xy - wz;
    r.m[0][2] = xz + wy;
    r.m[1][0] = xy + wz;
    r.m[1][1] = 1 - (xx + zz);
    r.m[1][2] = yz - wx;
    r.m[2][0] = xz - wy;
    r.m[2][1] = yz + wx;
    r.m[2][2] = 1 - (xx + yy);
    return r;
}

mx_mat4 mx_transpose(mx_mat4 a)
{
    mx_mat4 r;
    int i, j;
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++)
            r.m[i][j] = a.m[j][i];
    return r;
}

int mx_inverse(mx_mat4 a, mx_mat4 *out)
{
    /* affine: inverse of the 3x3 block by cofactors, then -A^-1 t */
    double(*m)[4] = a.m;
    double c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    double c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    double c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    double det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    mx_mat4 r = mx_identity();
    int i;
    if (!(fabs(det) > 1e-300) || !isfinite(det)) {
        *out = r;
        return 0;
    }
    r.m[0][0] = c00 / det;
    r.m[0][1] = (m[0][2] * m[2][1] - m[0][1] * m[2][2]) / det;
    r.m[0][2] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) / det;
    r.m[1][0] = c01 / det;
    r.m[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) / det;
    r.m[1][2] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) / det;
    r.m[2][0] = c02 / det;
    r.m[2][1] = (m[0][1] * m[2][0] - m[0][0] * m[2][1]) / det;
    r.m[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) / det;
    for (i = 0; i < 3; i++)
        r.m[i][3] = -(r.m[i][0] * m[0][3] + r.m[i][1] * m[1][3] + r.m[i][2] * m[2][3]);
    *out = r;
    return 1;
}

double mx_rel_diff(mx_mat4 a, mx_mat4 b)
{
    double worst = 0;
    int i, j;
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++) {
            double d = fabs(a.m[i][j] - b.m[i][j]) / fmax(1.0, fabs(b.m[i][j]));
            if (!(d <= worst))
                worst = d; /* NaN propagates as the worst case */
        }
    return worst;
}

mx_quat mx_q(double x, double y, double z, double w)
{
    mx_quat q;
    q.x = x;
    q.y = y;
    q.z = z;
    q.w = w;
    return q;
}

mx_quat mx_qmul(mx_quat a, mx_quat b)
{
    return mx_q(a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
                a.w * b.y + a.y * b.w + a.z * b.x - a.x * b.z,
                a.w * b.z + a.z * b.w + a.x * b.y - a.y * b.x,
                a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z);
}

mx_quat mx_qconj(mx_quat a)
{
    return mx_q(-a.x, -a.y, -a.z, a.w);
}

mx_quat mx_qinv(mx_quat a)
{
    double l = mx_qdot(a, a);
    mx_quat c = mx_qconj(a);
    if (!(l > 0))
        return mx_q(0, 0, 0, 1);
    return mx_q(c.x / l, c.y / l, c.z / l, c.w / l);
}

double mx_qdot(mx_quat a, mx_quat b)
{
    return a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w;
}

mx_quat mx_qnorm(mx_quat a)
{
    double l = sqrt(mx_qdot(a, a));
    if (!(l > 0))
        return mx_q(0, 0, 0, 1);
    return mx_q(a.x / l, a.y / l, a.z / l, a.w / l);
}

mx_quat mx_qaxis_angle(mx_vec3 axis, double angle)
{
    double l = mx_len(axis), s;
    if (!(l > 1e-12))
        return mx_q(0, 0, 0, 1);
    s = sin(0.5 * angle) / l;
    return mx_q(axis.x * s, axis.y * s, axis.z * s, cos(0.5 * angle));
}

mx_quat mx_qln(mx_quat a)
{
    double s = sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
    double om = atan2(s, a.w), t = s > 1e-15 ? om / s : 1.0;
    return mx_q(a.x * t, a.y * t, a.z * t, 0);
}

mx_quat mx_qexp(mx_quat a)
{
    double om = sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
    double t = om > 1e-15 ? sin(om) / om : 1.0;
    return mx_q(a.x * t, a.y * t, a.z * t, cos(om));
}

mx_quat mx_qslerp(mx_quat a, mx_quat b, double t)
{
    /* no sign flip here: squad relies on the caller's choice of
     * hemisphere, as in Shoemake's formulation */
    double c = mx_qdot(a, b), om, s, ka, kb;
    if (c > 1)
        c = 1;
    if (c < -1)
        c = -1;
    om = acos(c);
    s = sin(om);
    if (fabs(s) < 1e-9) {
        ka = 1 - t;
        kb = t;
    } else {
        ka = sin((1 - t) * om) / s;
        kb = sin(t * om) / s;
    }
    return mx_q(ka * a.x + kb * b.x, ka * a.y + kb * b.y, ka * a.z + kb * b.z,
                ka * a.w + kb * b.w);
}

mx_quat mx_qsquad(mx_quat a, mx_quat p, mx_quat q, mx_quat b, double t)
{
    mx_quat ab = mx_qslerp(a, b, t), pq = mx_qslerp(p, q, t);
    return mx_qslerp(ab, pq, 2 * t * (1 - t));
}
