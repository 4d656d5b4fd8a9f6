/* mx: 3-vectors, 4x4 matrices and quaternions in double precision.
 *
 * Contract: matrices are row-major and act on column vectors
 * (p' = M p, thesis eq. 1.1-1.3).  Quaternions are (x, y, z, w) with
 * Hamilton products.  Every function is pure and allocation-free.
 */
#ifndef MX_H
#define MX_H

#define MX_PI 3.14159265358979323846

typedef struct { double x, y, z; } mx_vec3;
typedef struct { double m[4][4]; } mx_mat4;
typedef struct { double x, y, z, w; } mx_quat;

mx_vec3 mx_v3(double x, double y, double z);
mx_vec3 mx_add(mx_vec3 a, mx_vec3 b);
mx_vec3 mx_sub(mx_vec3 a, mx_vec3 b);
mx_vec3 mx_scale3(mx_vec3 a, double s);
double mx_dot(mx_vec3 a, mx_vec3 b);
mx_vec3 mx_cross(mx_vec3 a, mx_vec3 b);
double mx_len(mx_vec3 a);
/* a / |a|, or the zero vector when |a| is 0 */
mx_vec3 mx_norm(mx_vec3 a);

mx_mat4 mx_identity(void);
mx_mat4 mx_mul(mx_mat4 a, mx_mat4 b);
mx_mat4 mx_translate(mx_vec3 t);
mx_mat4 mx_scaling(mx_vec3 s);
mx_mat4 mx_from_quat(mx_quat q); /* rotation of a unit (or any non-zero) q */
mx_mat4 mx_transpose(mx_mat4 a);
/* Inverse of an affine matrix; returns 0 when it is singular (|det| of
 * the 3x3 part below 1e-300 or not finite), leaving *out the identity. */
int mx_inverse(mx_mat4 a, mx_mat4 *out);
mx_vec3 mx_point(mx_mat4 a, mx_vec3 p); /* eq. 1.1 */
mx_vec3 mx_dir(mx_mat4 a, mx_vec3 d);   /* eq. 1.2 */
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
mx_quat mx_qln(mx_quat a);   /* log of a unit quaternion (w = 0) */
mx_quat mx_qexp(mx_quat a);  /* exp of a pure quaternion */
mx_quat mx_qslerp(mx_quat a, mx_quat b, double t);
/* Shoemake's squad(a, p, q, b; t) */
mx_quat mx_qsquad(mx_quat a, mx_quat p, mx_quat q, mx_quat b, double t);

#endif
