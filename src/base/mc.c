#include "mc.h"

#include <math.h>

void mc_basis(mx_vec3 n, mx_vec3 *t1, mx_vec3 *t2)
{
    /* "Building an Orthonormal Basis, Revisited": branchless, no
     * cancellation near either pole */
    double s = n.z >= 0 ? 1.0 : -1.0, a = -1.0 / (s + n.z), b = n.x * n.y * a;
    *t1 = mx_v3(1 + s * n.x * n.x * a, s * b, -s * n.x);
    *t2 = mx_v3(b, s + n.y * n.y * a, -n.y);
}

void mc_sincos_turn(double u, double *s, double *c)
{
    /* Cephes' sin and cos polynomials (Moshier, relative error below
     * 2e-16 on |x| <= pi/4) after an exact reduction by octants: 8u is
     * exact, so is 8u - j, and x = (8u - j) pi/4 rounds once */
    static const double sp[6] = {1.58962301576546568060E-10, -2.50507477628578072866E-8,
                                 2.75573136213857245213E-6,  -1.98412698295895385996E-4,
                                 8.33333333332211858878E-3,  -1.66666666666666307295E-1};
    static const double cp[6] = {-1.13585365213876817300E-11, 2.08757008419747316778E-9,
                                 -2.75573141792967388112E-7,  2.48015872888517045348E-5,
                                 -1.38888888888730564116E-3,  4.16666666666665929218E-2};
    double v = 8 * u, x, z, ps, pc, sx, cx;
    int j = (int)v;
    j += j & 1; /* the nearest even octant: x within pi/4 of it */
    x = (v - j) * (MX_PI / 4);
    z = x * x;
    ps = ((((sp[0] * z + sp[1]) * z + sp[2]) * z + sp[3]) * z + sp[4]) * z + sp[5];
    pc = ((((cp[0] * z + cp[1]) * z + cp[2]) * z + cp[3]) * z + cp[4]) * z + cp[5];
    sx = x + x * z * ps;
    cx = 1 - 0.5 * z + z * z * pc;
    switch (j & 7) {
    case 0:
        *s = sx, *c = cx;
        break;
    case 2: /* x + pi/2 */
        *s = cx, *c = -sx;
        break;
    case 4: /* x + pi */
        *s = -sx, *c = -cx;
        break;
    default: /* 6: x + 3pi/2 */
        *s = -cx, *c = sx;
        break;
    }
}

/* the direction at cos(theta) = cost and phi = 2 pi u from axis n: unit
 * to rounding (the basis is orthonormal and sin^2 + cos^2 = 1), so not
 * normalised again */
static mx_vec3 around(mx_vec3 n, double cost, double u)
{
    mx_vec3 t1, t2;
    double s2 = 1 - cost * cost, sint = sqrt(s2 > 0 ? s2 : 0); /* not fmax: a call */
    double sp, cp;
    mc_basis(n, &t1, &t2);
    mc_sincos_turn(u, &sp, &cp);
    return mx_add(mx_add(mx_scale3(t1, sint * cp), mx_scale3(t2, sint * sp)), mx_scale3(n, cost));
}

mx_vec3 mc_cosine(mx_vec3 n, double u1, double u2)
{
    return around(n, sqrt(1 - u1), u2); /* cos = sqrt(1 - xi1) */
}

mx_vec3 mc_cone(mx_vec3 axis, double cos_max, double u1, double u2)
{
    return around(axis, 1 - u1 * (1 - cos_max), u2);
}

mx_vec3 mc_phong(mx_vec3 axis, double ns, double u1, double u2)
{
    /* P(cos alpha <= c) = c^(ns+1); inverted on 1 - u1 so that u1 = 0 is
     * the mirror direction; pow stays exact for ns up to 1e4 and beyond */
    return around(axis, pow(1 - u1, 1.0 / (ns + 1)), u2);
}

double mc_phong_pdf(mx_vec3 axis, double ns, mx_vec3 w)
{
    double c = mx_dot(axis, w);
    return c > 0 ? (ns + 1) / (2 * MX_PI) * pow(c, ns) : 0;
}

mx_vec3 mc_triangle(mx_vec3 a, mx_vec3 b, mx_vec3 c, double u1, double u2)
{
    double s = sqrt(u1);
    return mx_add(mx_scale3(a, 1 - s), mx_add(mx_scale3(b, s * (1 - u2)), mx_scale3(c, s * u2)));
}

void mc_stratum(int k, int n, double j1, double j2, double *u1, double *u2)
{
    /* sx * sy <= n equal cells get one sample each; the n - sx * sy samples
     * left over are uniform over the square.  Every sample is then an
     * unbiased estimate and so is their mean (a grid of ceil(sqrt(n))
     * columns would leave cells empty and bias the result). */
    mc_grid_sample(mc_grid_of(n), k, j1, j2, u1, u2);
}
