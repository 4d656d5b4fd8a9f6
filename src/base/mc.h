/* mc: Monte Carlo sampling primitives (thesis sec. 2.5-2.10).
 *
 * Contract: pure functions of their arguments and uniform numbers u1, u2
 * in [0, 1); directions are unit vectors.  Densities are per unit solid
 * angle (directions) or per unit area (points).
 */
#ifndef MC_H
#define MC_H

#include <math.h>

#include "mx.h"

/* an orthonormal basis t1, t2 around unit n (Duff et al., JCGT 2017) */
void mc_basis(mx_vec3 n, mx_vec3 *t1, mx_vec3 *t2);

/* sin and cos of 2 pi u for u in [0, 1], within 1e-15 of libm's (a
 * polynomial: no call, no general argument reduction) */
void mc_sincos_turn(double u, double *s, double *c);

/* cosine-weighted direction about n: p = cos(theta) / pi (sec. 2.8) */
mx_vec3 mc_cosine(mx_vec3 n, double u1, double u2);

/* uniform direction in the cone of directions within acos(cos_max) of
 * axis: p = 1 / (2 pi (1 - cos_max)) */
mx_vec3 mc_cone(mx_vec3 axis, double cos_max, double u1, double u2);

/* the modified Phong lobe about axis (the mirror direction), exactly for
 * any exponent ns >= 0: cos(alpha) = u1^(1/(ns+1)), phi = 2 pi u2, so that
 * p = (ns+1)/(2 pi) cos^ns(alpha) (the sin Jacobian of eq. 2.8's note
 * included; no table, unlike the thesis' n = 64 only) */
mx_vec3 mc_phong(mx_vec3 axis, double ns, double u1, double u2);
double mc_phong_pdf(mx_vec3 axis, double ns, mx_vec3 w);

/* uniform point on triangle abc (sec. 2.10's note) */
mx_vec3 mc_triangle(mx_vec3 a, mx_vec3 b, mx_vec3 c, double u1, double u2);

/* sample k of n over the unit square, stratified: the first sx*sy samples
 * (sx = floor(sqrt(n)), sy = floor(n/sx)) one per cell of a grid, jittered
 * by (j1, j2) in [0, 1); the rest uniform.  Unbiased for every n. */
void mc_stratum(int k, int n, double j1, double j2, double *u1, double *u2);

/* mc_stratum's grid for n samples, worked out once for a loop over k
 * (its sqrt and division are not repeated per sample): mc_grid_sample(
 * mc_grid_of(n), k, ...) gives mc_stratum(k, n, ...)'s u1, u2 to the bit */
typedef struct {
    int sx, sy;
} mc_grid;

static inline mc_grid mc_grid_of(int n)
{
    mc_grid g;
    g.sx = (int)floor(sqrt((double)n));
    if (g.sx < 1)
        g.sx = 1;
    g.sy = n / g.sx;
    return g;
}

static inline void mc_grid_sample(mc_grid g, int k, double j1, double j2, double *u1, double *u2)
{
    if (k >= g.sx * g.sy) {
        *u1 = j1;
        *u2 = j2;
        return;
    }
    *u1 = ((k % g.sx) + j1) / g.sx;
    *u2 = ((k / g.sx) + j2) / g.sy;
}

#endif
