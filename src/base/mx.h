/* mx: 3-vectors, 4x4 matrices and quaternions in double precision.
 *
 * Contract: matrices are row-major and act on column vectors
 * (p' = M p, thesis eq. 1.1-1.3).  Quaternions are (x, y, z, w) with
 * Hamilton products.  Every function is pure and allocation-free.
 */
#ifndef MX_H
#define MX_H

#include <math.h>

#define MX_PI 3.14159265358979323846

typedef struct {
    double x, y, z;
} mx_vec3;
typedef struct {
    double m[4][4];
} mx_mat4;
typedef struct {
    double x, y, z, w;
} mx_quat;

/* the vector operations are static inline: they sit in every ray's inner
 * loops (issue 17's profile had them as real calls at 13 % of a frame) */
static inline mx_vec3 mx_v3(double x, double y, double z)
{
    mx_vec3 v;
    v.x = x;
    v.y = y;
    v.z = z;
    return v;
}
static inline mx_vec3 mx_add(mx_vec3 a, mx_vec3 b)
{
    return mx_v3(a.x + b.x, a.y + b.y, a.z + b.z);
}
static inline mx_vec3 mx_sub(mx_vec3 a, mx_vec3 b)
{
    return mx_v3(a.x - b.x, a.y - b.y, a.z - b.z);
}
static inline mx_vec3 mx_scale3(mx_vec3 a, double s)
{
    return mx_v3(a.x * s, a.y * s, a.z * s);
}
static inline double mx_dot(mx_vec3 a, mx_vec3 b)
{
    return a.x * b.x + a.y * b.y + a.z * b.z;
}
static inline mx_vec3 mx_cross(mx_vec3 a, mx_vec3 b)
{
    return mx_v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static inline double mx_len(mx_vec3 a)
{
    return sqrt(mx_dot(a, a));
}
/* a / |a|, or the zero vector when |a| is 0 */
static inline mx_vec3 mx_norm(mx_vec3 a)
{
    double l = mx_len(a);
    return l > 0 ? mx_scale3(a, 1.0 / l) : mx_v3(0, 0, 0);
}

mx_mat4 mx_identity(void);
mx_mat4 mx_mul(mx_mat4 a, mx_mat4 b);
mx_mat4 mx_translate(mx_vec3 t);
mx_mat4 mx_scaling(mx_vec3 s);
mx_mat4 mx_from_quat(mx_quat q); /* rotation of a unit (or any non-zero) q */
mx_mat4 mx_transpose(mx_mat4 a);
/* Inverse of an affine matrix; returns 0 when it is singular (|det| of
 * the 3x3 part below 1e-300 or not finite), leaving *out the identity. */
int mx_inverse(mx_mat4 a, mx_mat4 *out);
/* the mean of a colour's three channels: the roulette's probability of a
 * lobe (sec. 2.8, 3.1.3), a radiance's grey value */
static inline double mx_avg3(const double v[3])
{
    return (v[0] + v[1] + v[2]) / 3;
}
static inline mx_vec3 mx_point(mx_mat4 a, mx_vec3 p) /* eq. 1.1 */
{
    return mx_v3(a.m[0][0] * p.x + a.m[0][1] * p.y + a.m[0][2] * p.z + a.m[0][3],
                 a.m[1][0] * p.x + a.m[1][1] * p.y + a.m[1][2] * p.z + a.m[1][3],
                 a.m[2][0] * p.x + a.m[2][1] * p.y + a.m[2][2] * p.z + a.m[2][3]);
}
static inline mx_vec3 mx_dir(mx_mat4 a, mx_vec3 d) /* eq. 1.2 */
{
    return mx_v3(a.m[0][0] * d.x + a.m[0][1] * d.y + a.m[0][2] * d.z,
                 a.m[1][0] * d.x + a.m[1][1] * d.y + a.m[1][2] * d.z,
                 a.m[2][0] * d.x + a.m[2][1] * d.y + a.m[2][2] * d.z);
}
/* largest |a_ij - b_ij| / max(1, |b_ij|) over all entries */
double mx_rel_diff(mx_mat4 a, mx_mat4 b);

mx_quat mx_q(double x, double y, double z, double w);
mx_quat mx_qmul(mx_quat a, mx_quat b);
mx_quat mx_qconj(mx_quat a);
mx_quat mx_qinv(mx_quat a);
double mx_qdot(mx_quat a, mx_quat b);
mx_quat mx_qnorm(mx_quat a);
/* rotation by `angle` radians about `axis`; identity for a zero axis */
mx_quat mx_qaxis_angle(mx_vec3 axis, double angle);
mx_quat mx_qln(mx_quat a);  /* log of a unit quaternion (w = 0) */
mx_quat mx_qexp(mx_quat a); /* exp of a pure quaternion */
mx_quat mx_qslerp(mx_quat a, mx_quat b, double t);
/* Shoemake's squad(a, p, q, b; t) */
mx_quat mx_qsquad(mx_quat a, mx_quat p, mx_quat q, mx_quat b, double t);

#endif
