/* geom: what every acceleration structure shares (accel.h puts them behind
 * one record): the axis-aligned box, the hit record, the power-of-two
 * scaling of coordinates, the ray-box clip, the box helpers of the builds,
 * the quickselect of the median splits, and the watertight ray-triangle
 * test's common part (Woop, Benthin & Wald 2013).
 *
 * Contract: pure functions of their arguments; nothing here allocates.
 * A geom_hit's t is the parameter along the direction as given (not
 * normalised), so that hits in different structures compare by t; u, v
 * are the barycentric weights of vertices 1 and 2.
 *
 * The watertight test: the ray is sheared so that it runs along +z
 * (geom_shear_axes picks the dominant axis kz and the other two in winding
 * order); a triangle's 2D edge functions U, V, W (geom_edges, geom_edges_f
 * in float for the float build's kd-tree) are then exact negatives of each
 * other across a shared edge, so that no ray slips between two triangles
 * (thesis sec. 1.9 saw leaks with Moller's test).  What the structures do
 * with U, V, W differs and is theirs: kd.c divides out t in its kd_real,
 * the BVH8's four-lane float kernel (bvh8_kernel.h) decides which triangles
 * are hit and bvh8.c's refine measures t, u, v in double (see bvh8.h).
 */
#ifndef GEOM_H
#define GEOM_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "mx.h"

typedef struct {
    mx_vec3 lo, hi;
} geom_box;

typedef struct {
    double t;    /* ray parameter of the hit */
    double u, v; /* barycentric weights of vertices 1 and 2: hit = (1-u-v) A + u B + v C */
    uint32_t tri;
} geom_hit;

/* the powers of two of the scaling (kd.h's "Scale"): geom_exponent(m) is
 * e with m = f 2^e, f in [0.5, 1) (frexp's), for m positive and finite,
 * else a number beyond +-GEOM_EXP_MAX; geom_pow2(e) is 2^e for |e| <=
 * GEOM_EXP_MAX.  From the bits of IEEE 754 doubles rather than through
 * frexp and ldexp: they sit in every ray's preparation */
#define GEOM_EXP_MAX 1000
static inline int geom_exponent(double m)
{
    uint64_t b;
    int e;
    if (!(m > 0 && m <= 1.7976931348623157e308))
        return 2 * GEOM_EXP_MAX;
    memcpy(&b, &m, sizeof b);
    e = (int)(b >> 52 & 0x7ff);
    if (!e) /* subnormal */
        frexp(m, &e);
    else
        e -= 1022;
    return e;
}

static inline double geom_pow2(int e)
{
    uint64_t b = (uint64_t)(e + 1023) << 52;
    double x;
    memcpy(&x, &b, sizeof x);
    return x;
}

/* component a (0, 1, 2: x, y, z) of v */
static inline double geom_axis(mx_vec3 v, int a)
{
    return a == 0 ? v.x : a == 1 ? v.y : v.z;
}

/* the empty box (lo +inf, hi -inf), which any box or point grows */
static inline geom_box geom_box_empty(void)
{
    geom_box b;
    b.lo = mx_v3(HUGE_VAL, HUGE_VAL, HUGE_VAL);
    b.hi = mx_v3(-HUGE_VAL, -HUGE_VAL, -HUGE_VAL);
    return b;
}

/* b grown by x; comparisons rather than fmin/fmax: calls, in the builds'
 * innermost loops */
static inline geom_box geom_box_grow(geom_box b, geom_box x)
{
    b.lo = mx_v3(x.lo.x < b.lo.x ? x.lo.x : b.lo.x, x.lo.y < b.lo.y ? x.lo.y : b.lo.y,
                 x.lo.z < b.lo.z ? x.lo.z : b.lo.z);
    b.hi = mx_v3(x.hi.x > b.hi.x ? x.hi.x : b.hi.x, x.hi.y > b.hi.y ? x.hi.y : b.hi.y,
                 x.hi.z > b.hi.z ? x.hi.z : b.hi.z);
    return b;
}

static inline geom_box geom_box_point(geom_box b, mx_vec3 p)
{
    geom_box x;
    x.lo = x.hi = p;
    return geom_box_grow(b, x);
}

/* half the surface area (the SAH's measure; 0 for the empty box) */
static inline double geom_box_area(geom_box b)
{
    double dx = b.hi.x - b.lo.x, dy = b.hi.y - b.lo.y, dz = b.hi.z - b.lo.z;
    return dx < 0 ? 0 : dx * dy + dy * dz + dz * dx;
}

/* ray against box: the parameter interval inside it, clipped to (tmin,
 * tmax) and widened by a few ulps; 0 when the ray misses it */
int geom_box_clip(geom_box b, mx_vec3 org, mx_vec3 dir, double tmin, double tmax, double *t0,
                  double *t1);

/* idx[lo..hi) reordered so that idx[k] has the k-th key[idx[.]][axis], none
 * after it smaller, none before it larger: quickselect with a three-way
 * partition (Dijkstra's Dutch flag), so that equal keys (instances in one
 * place, triangles with one centroid) cost nothing extra */
void geom_select(uint32_t *idx, uint32_t lo, uint32_t hi, uint32_t k, const double (*key)[3],
                 int axis);

/* Woop et al.'s ray axes for direction (dx, dy, dz): kz the axis of the
 * largest |component| (ties to the later axis), kx, ky the other two,
 * swapped where the direction along kz is negative so that the triangles
 * keep their winding.  kz from the three comparisons as bits 0-2, a table
 * rather than branches, for a ray's random direction */
static inline void geom_shear_axes(double dx, double dy, double dz, int *kx, int *ky, int *kz)
{
    static const unsigned char kz_of[8] = {2, 2, 2, 0, 1, 2, 1, 0};
    double ax = fabs(dx), ay = fabs(dy), az = fabs(dz);
    int x, y, neg;
    *kz = kz_of[(ax > ay) | (ax > az) << 1 | (ay > az) << 2];
    neg = (*kz == 0 ? dx : *kz == 1 ? dy : dz) < 0;
    x = (*kz + 1) % 3;
    y = (x + 1) % 3;
    *kx = neg ? y : x;
    *ky = neg ? x : y;
}

/* the three edge functions of triangle (a, b, c) seen along the sheared
 * ray from o (Woop et al. sec. 3): the vertices relative to o, sheared by
 * sx, sy along kz; e[0..2] the vertices' kz distances akz, bkz, ckz, which
 * the distance t needs too.  One body for double and for float (the float
 * build's kd-tree computes as the thesis did, in single precision) */
#define GEOM_EDGES(name, real)                                                                   \
    static inline void name(const real a[3], const real b[3], const real c[3], const real o[3],  \
                            int kx, int ky, int kz, real sx, real sy, real *U, real *V, real *W, \
                            real e[3])                                                           \
    {                                                                                            \
        real akz = a[kz] - o[kz], bkz = b[kz] - o[kz], ckz = c[kz] - o[kz];                      \
        real ax = (a[kx] - o[kx]) - sx * akz, ay = (a[ky] - o[ky]) - sy * akz;                   \
        real bx = (b[kx] - o[kx]) - sx * bkz, by = (b[ky] - o[ky]) - sy * bkz;                   \
        real cx = (c[kx] - o[kx]) - sx * ckz, cy = (c[ky] - o[ky]) - sy * ckz;                   \
        *U = cx * by - cy * bx;                                                                  \
        *V = ax * cy - ay * cx;                                                                  \
        *W = bx * ay - by * ax;                                                                  \
        e[0] = akz;                                                                              \
        e[1] = bkz;                                                                              \
        e[2] = ckz;                                                                              \
    }
GEOM_EDGES(geom_edges, double)
GEOM_EDGES(geom_edges_f, float)
#undef GEOM_EDGES

#endif
