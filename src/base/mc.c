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

static mx_vec3 around(mx_vec3 n, double cost, double phi)
{
    mx_vec3 t1, t2;
    double sint = sqrt(fmax(0.0, 1 - cost * cost));
    mc_basis(n, &t1, &t2);
    return mx_norm(mx_add(mx_add(mx_scale3(t1, sint * cos(phi)), mx_scale3(t2, sint * sin(phi))),
                          mx_scale3(n, cost)));
}

mx_vec3 mc_cosine(mx_vec3 n, double u1, double u2)
{
    return around(n, sqrt(1 - u1), 2 * MX_PI * u2); /* cos = sqrt(1 - xi1) */
}

mx_vec3 mc_cone(mx_vec3 axis, double cos_max, double u1, double u2)
{
    return around(axis, 1 - u1 * (1 - cos_max), 2 * MX_PI * u2);
}

mx_vec3 mc_phong(mx_vec3 axis, double ns, double u1, double u2)
{
    /* P(cos alpha <= c) = c^(ns+1); inverted on 1 - u1 so that u1 = 0 is
     * the mirror direction; pow stays exact for ns up to 1e4 and beyond */
    return around(axis, pow(1 - u1, 1.0 / (ns + 1)), 2 * MX_PI * u2);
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
    int sx = (int)floor(sqrt((double)n)), sy;
    if (sx < 1)
        sx = 1;
    sy = n / sx;
    if (k >= sx * sy) {
        *u1 = j1;
        *u2 = j2;
        return;
    }
    *u1 = ((k % sx) + j1) / sx;
    *u2 = ((k / sx) + j2) / sy;
}
