/* Eight-wide float BVH: binned SAH build and refit, SSE traversal (AVX2
 * for the node test where the processor has it) with a scalar twin,
 * watertight float triangle test with double-precision distances (bvh8.h).
 * The traversal is written once, in bvh8_kernel.h, over a handful of
 * four-lane operations, and compiled three times: with SSE intrinsics,
 * with the same and an AVX node test, and with plain C loops that round
 * exactly as the intrinsics do. */
#include "bvh8.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#if defined(__SSE2__) && !defined(BVH8_NO_SSE)
#include <immintrin.h>
#define BVH8_SSE 1
#endif

#ifndef NB
#define NB 16 /* SAH bins per axis */
#endif
#define LEAF_MAX 4 /* a part of this many triangles is a leaf: one block of four lanes */
#ifndef LEAF_FULL
#define LEAF_FULL 8 /* ... and of this many when its node is full (two blocks) */
#endif
#define MEDIAN_DEPTH 40       /* below this depth, median splits: depth stays < 64 */
#define BVH8_STACK 512        /* > 7 pushes per level x 64 levels */
#define BVH8_LEAF 0x80000000u /* | (blocks - 1) << BVH8_NBSHIFT | first block */
#define BVH8_NBSHIFT 28
#define BVH8_INDEX 0x0FFFFFFFu
#define BVH8_EMPTY 0xFFFFFFFFu

/* a node has BVH8_W = 4 BVH8_G children: G groups of four boxes, each group
 * tested with one four-lane operation per plane.  8 by default: 4 and 16
 * (BVH8_G 1 and 4) were measured too, and 8 was best overall */
#ifndef BVH8_G
#define BVH8_G 2
#endif
#define BVH8_W (4 * BVH8_G)

/* a third kernel, with a node's eight boxes in one AVX operation, for
 * GCC and Clang on x86 (their target attribute and __builtin_cpu_supports) */
#if defined(BVH8_SSE) && BVH8_G == 2 && defined(__GNUC__) &&                                     \
    (defined(__x86_64__) || defined(__i386__)) && !defined(BVH8_NO_AVX2)
#define BVH8_AVX2 1
#endif

typedef struct {
    float b[2][3][BVH8_W];  /* [lo, hi][axis][child], relative to the tree's off: a
                              group's four lanes, or (AVX2) all eight, in one load */
    uint32_t child[BVH8_W]; /* inner node, a leaf's BVH8_LEAF | blocks, or BVH8_EMPTY */
#if BVH8_G == 1
    uint32_t pad[4]; /* 128 bytes: two cache lines */
#elif (BVH8_W * 4) % 64
    uint32_t pad[(64 - (BVH8_W * 4) % 64) / 4]; /* whole cache lines: 256 bytes for 8 */
#endif
} bvh8_node;

typedef struct {
    float v[3][3][4];  /* [vertex][axis][lane], relative to off */
    uint32_t id[4];    /* the caller's numbers */
    uint32_t first, n; /* lane k's double vertices are dv[first + k]; n lanes used */
    uint32_t pad[2];
} bvh8_block;

struct bvh8_tree {
    bvh8_node *nodes;
    bvh8_block *blocks;
    /* the triangles in leaf order, as given (double), and in row 3 each
     * one's unit normal (refine's cheap rejection) */
    double (*dv)[4][3];
    uint32_t nnodes, nblocks, ntris, cap;
    /* float coordinates are (v - off) * scale: off the centre of the
     * bounds, scale the power of two that brings their largest extent into
     * [0.5, 1), so that the float test's products (of degree up to 3 in
     * lengths) neither overflow nor underflow at any scale a scene may
     * have; a power of two changes no rounding, so an ordinary scene's
     * float tests decide as they would unscaled */
    double off[3], scale;
    float ext; /* largest extent of the bounds, scaled */
    geom_box box;
    /* leaf slot -> the triangle it holds, as bvh8_build numbered them
     * (bvh8_refit's; bvh8_make's trees drop it) */
    uint32_t *src;
    /* build scratch (bvh8_new's trees keep it for the next build) */
    geom_box *tb;
    double (*cen)[3];
    uint32_t *perm;
    long leaves, max_depth;
    double sah;
};

/* ---- shared by both kernels --------------------------------------------- */

/* a double that may exceed float's range, as a float (inf beyond it) */
static float to_f(double x)
{
    if (x >= FLT_MAX)
        return INFINITY;
    if (x <= -FLT_MAX)
        return -INFINITY;
    return (float)x;
}

static float round_down(double x)
{
    float f = to_f(x);
    if ((double)f > x)
        f = nextafterf(f, -INFINITY);
    return f;
}

static float round_up(double x)
{
    float f = to_f(x);
    if ((double)f < x)
        f = nextafterf(f, INFINITY);
    return f;
}

/* what the traversal needs of a ray, once per ray.  The float ray is the
 * tree's scaled one with its direction scaled again by a power of two,
 * so that its largest component lies in [1, 2): its parameter is then
 * t * tsc, a float of the same range whatever the lengths of the scene
 * and of the direction as given */
typedef struct {
    float o[3];           /* (origin - off) * scale, rounded to float: the ray the tests see */
    float inv[3];         /* 1 / direction (tiny components made +-1e-30: no 0 * inf) */
    int nx[3];            /* 1: the direction is negative, the near plane is the box's hi */
    int kx, ky, kz;       /* Woop et al.: kz the dominant axis, kx, ky in winding order */
    float sx, sy, sz;     /* their shear, in float */
    float tol;            /* slack of a float t in the pre-filter before the double one */
    double tsc;           /* the float ray's t over the caller's (a power of two) */
    double od[3], dd[3];  /* the double ray, for distances */
    double dsx, dsy, dsz; /* its shear, once some triangle needs it (dsz 0 until then) */
    double dlen;          /* |d| to within sqrt(3): its largest component */
    float big;            /* the largest |o| */
    double margin;        /* refine's rejection margin in t (see there) */
} bvh8_ray;

/* the part of ray_prep that depends on the origin alone: 0 for an origin
 * beyond float (the tree is of size 1 here: 1e30 of it away sees nothing
 * of it).  r->big is its largest float coordinate */
static int ray_prep_origin(const bvh8_tree *t, mx_vec3 org, bvh8_ray *r)
{
    double ox = (org.x - t->off[0]) * t->scale, oy = (org.y - t->off[1]) * t->scale,
           oz = (org.z - t->off[2]) * t->scale;
    float big;
    if (!(fabs(ox) < 1e30 && fabs(oy) < 1e30 && fabs(oz) < 1e30))
        return 0;
    r->od[0] = org.x;
    r->od[1] = org.y;
    r->od[2] = org.z;
    r->o[0] = (float)ox;
    r->o[1] = (float)oy;
    r->o[2] = (float)oz;
    big = fabsf(r->o[0]) > fabsf(r->o[1]) ? fabsf(r->o[0]) : fabsf(r->o[1]);
    r->big = big > fabsf(r->o[2]) ? big : fabsf(r->o[2]);
    return 1;
}

/* the rest, for direction dir from the origin ray_prep_origin set: 0 for a
 * direction not a number, infinite or zero */
static int ray_prep_dir(const bvh8_tree *t, mx_vec3 dir, bvh8_ray *r)
{
    double dm, ds;
    float df[3], ax, ay, az;
    int kz, e;
    if (!(fabs(dir.x) <= DBL_MAX && fabs(dir.y) <= DBL_MAX && fabs(dir.z) <= DBL_MAX))
        return 0;
    /* the direction's largest component dm = f 2^e, f in [0.5, 1): the
     * float ray's direction is dir 2^(1-e), its largest component 2f, and
     * its t the caller's times scale 2^(e-1) */
    dm = fabs(dir.x) > fabs(dir.y) ? fabs(dir.x) : fabs(dir.y);
    dm = dm > fabs(dir.z) ? dm : fabs(dir.z);
    e = geom_exponent(dm);
    if (!(e >= -GEOM_EXP_MAX && e <= GEOM_EXP_MAX)) /* a direction of zero */
        return 0;
    r->tsc = t->scale * geom_pow2(e - 1);
    ds = geom_pow2(1 - e);
    if (!(r->tsc > 0 && r->tsc <= DBL_MAX))
        return 0;
    r->dd[0] = dir.x;
    r->dd[1] = dir.y;
    r->dd[2] = dir.z;
    df[0] = (float)(dir.x * ds);
    df[1] = (float)(dir.y * ds);
    df[2] = (float)(dir.z * ds);
    ax = fabsf(df[0]);
    ay = fabsf(df[1]);
    az = fabsf(df[2]);
    /* Woop et al.'s axes of the float ray (geom.h) */
    geom_shear_axes(df[0], df[1], df[2], &r->kx, &r->ky, &r->kz);
    kz = r->kz;
    if (!(fabsf(df[kz]) > 0))
        return 0;
    /* 1 / d with tiny components made +-1e-30: no 0 * inf in the slabs */
    r->inv[0] = 1.0f / (ax < 1e-30f ? (df[0] < 0 ? -1e-30f : 1e-30f) : df[0]);
    r->inv[1] = 1.0f / (ay < 1e-30f ? (df[1] < 0 ? -1e-30f : 1e-30f) : df[1]);
    r->inv[2] = 1.0f / (az < 1e-30f ? (df[2] < 0 ? -1e-30f : 1e-30f) : df[2]);
    r->nx[0] = r->inv[0] < 0;
    r->nx[1] = r->inv[1] < 0;
    r->nx[2] = r->inv[2] < 0;
    /* one constant per ray, the same for every triangle: that is all the
     * watertightness needs of the shear */
    r->sz = r->inv[kz];
    r->sx = df[r->kx] * r->sz;
    r->sy = df[r->ky] * r->sz;
    /* float t errs by some ulps of the coordinates over |d| (far more only
     * for triangles seen edge-on, whose t may then be off by more) */
    r->tol = (r->big + t->ext) * fabsf(r->sz) * (1.0f / 65536);
    r->dlen = dm;
    /* 2^-36 / |d|, in the caller's t */
    r->margin = ((double)r->big + t->ext) * fabsf(r->sz) * (1.0 / 68719476736.0) / r->tsc;
    r->dsz = 0;
    return 1;
}

static int ray_prep(const bvh8_tree *t, mx_vec3 org, mx_vec3 dir, bvh8_ray *r)
{
    return ray_prep_origin(t, org, r) && ray_prep_dir(t, dir, r);
}

/* the first set bit of a non-zero mask */
#if defined(__GNUC__)
#define LOW_BIT(m) __builtin_ctz((unsigned)(m))
#else
static const unsigned char low_bit4[16] = {0, 0, 1, 0, 2, 0, 1, 0, 3, 0, 1, 0, 2, 0, 1, 0};
static int low_bit(unsigned m)
{
    int k = 0;
    while (!(m & 15))
        m >>= 4, k += 4;
    return k + low_bit4[m & 15];
}
#define LOW_BIT(m) low_bit(m)
#endif

/* the far limit of a box test with the nearest hit at t = best: never
 * below best, with the box tests' slack */
static float cull_of(double best)
{
    return best < FLT_MAX ? (float)best * (1.0f + 8 * FLT_EPSILON) : INFINITY;
}

/* the distance and barycentrics of a triangle the float test accepted,
 * from the double ray and vertices (Woop et al.'s formulas without their
 * sign test: which triangle was hit is the float test's to say); for an
 * occlusion ray (any) only whether its t lies within (tmin, tmax): its t,
 * u and w may then be rough */
static int refine(bvh8_ray *r, const double (*v)[3], double tmin, double tmax, int any, double *t,
                  double *u, double *w)
{
    const int kx = r->kx, ky = r->ky, kz = r->kz;
    const double *o = r->od;
    double U, V, W, e[3], det, T, inv;
    { /* Most candidates are the triangle the ray leaves (t about minus
       * the spawn offset) or the one it aims at (a light's, t = 1 beyond
       * tmax = 1 - KD_EPS): within the float test's slack, far outside
       * (tmin, tmax) in double.  The distance to the plane, t = n.(v0 - o)
       * / n.d, rejects them in six products; only where that t is beyond
       * the limits by far more than its rounding (the margin, 2^-36 of the
       * coordinates' scale along the ray, is 1e5 times double's rounding
       * and a hundredth of the spawn offset), and the ray is not near the
       * plane's direction (then the full test decides). */
        const double *nv = v[3];
        double den = nv[0] * r->dd[0] + nv[1] * r->dd[1] + nv[2] * r->dd[2];
        double num = nv[0] * (v[0][0] - o[0]) + nv[1] * (v[0][1] - o[1]) +
                     nv[2] * (v[0][2] - o[2]);
        double ad = fabs(den), m = r->margin;
        if (ad > 1e-3 * r->dlen) {
            double sn = den > 0 ? num : -num; /* t = sn / ad */
            if (sn <= (tmin - m) * ad || sn >= (tmax + m) * ad)
                return 0;
            /* an occlusion ray (any) asks only whether it is blocked: a
             * plane's t inside the limits by the same margin is inside for
             * the full test too, whose t differs from it by rounding only */
            if (any && sn > (tmin + m) * ad && sn < (tmax - m) * ad) {
                *t = sn / ad;
                *u = *w = 0;
                return 1;
            }
        }
    }
    if (r->dsz == 0) { /* the first triangle this ray needs measured */
        r->dsz = 1.0 / r->dd[kz];
        r->dsx = r->dd[kx] * r->dsz;
        r->dsy = r->dd[ky] * r->dsz;
    }
    geom_edges(v[0], v[1], v[2], o, kx, ky, kz, r->dsx, r->dsy, &U, &V, &W, e);
    det = U + V + W;
    T = r->dsz * (U * e[0] + V * e[1] + W * e[2]);
    /* tmin < T / det < tmax without dividing first (det 0: the double ray
     * lies in the triangle's plane) */
    if (det > 0 ? !(T > tmin * det && T < tmax * det) : !(T < tmin * det && T > tmax * det))
        return 0;
    inv = 1 / det;
    *t = T * inv;
    if (!(*t > tmin && *t < tmax)) /* the product's rounding */
        return 0;
    *u = V * inv;
    *w = W * inv;
    return 1;
}

/* an edge function recomputed in double (exact products of floats) when
 * float gave exactly 0, back in float with its sign kept */
static float edge_sign(float a, float b, float c, float d)
{
    double x = (double)a * b - (double)c * d;
    float f = (float)x;
    if (f == 0 && x != 0)
        f = x > 0 ? FLT_MIN : -FLT_MIN;
    return f;
}

/* ---- the kernels ----------------------------------------------------------- */

/* a pushed child's memory asked for before it is popped (node or leaf
 * block); nothing where the compiler has no prefetch */
#if defined(__GNUC__)
#define PREFETCH_REF(t, ref)                                                                     \
    do {                                                                                         \
        const char *pf_ = (ref)&BVH8_LEAF ? (const char *)&(t)->blocks[(ref)&BVH8_INDEX]         \
                                          : (const char *)&(t)->nodes[(ref)];                    \
        __builtin_prefetch(pf_);                                                                 \
        __builtin_prefetch(pf_ + 64);                                                            \
        __builtin_prefetch(pf_ + 128);                                                           \
        __builtin_prefetch(pf_ + 192);                                                           \
    } while (0)
#else
#define PREFETCH_REF(t, ref) ((void)0)
#endif

#ifdef BVH8_SSE
#define V4 __m128
#define M4 __m128
#define V_LOAD(p) _mm_loadu_ps(p)
#define V_STORE(p, a) _mm_storeu_ps(p, a)
#define V_SET1(x) _mm_set1_ps(x)
#define V_ADD(a, b) _mm_add_ps(a, b)
#define V_SUB(a, b) _mm_sub_ps(a, b)
#define V_MUL(a, b) _mm_mul_ps(a, b)
#define V_MIN(a, b) _mm_min_ps(a, b)
#define V_MAX(a, b) _mm_max_ps(a, b)
#define V_ABS(a) _mm_andnot_ps(_mm_set1_ps(-0.0f), a)
#define V_XORSIGN(a, s) _mm_xor_ps(a, _mm_and_ps(s, _mm_set1_ps(-0.0f)))
#define M_LE(a, b) _mm_cmple_ps(a, b)
#define M_LT(a, b) _mm_cmplt_ps(a, b)
#define M_GT(a, b) _mm_cmpgt_ps(a, b)
#define M_EQ(a, b) _mm_cmpeq_ps(a, b)
#define M_OR(a, b) _mm_or_ps(a, b)
#define M_AND(a, b) _mm_and_ps(a, b)
#define M_BITS(m) _mm_movemask_ps(m)
#define FN(x) x##_sse
#define KATTR
#include "bvh8_kernel.h"
#undef FN
#undef KATTR
#ifdef BVH8_AVX2
/* the same with the eight boxes of a node in one AVX operation per plane
 * (NODE8): lane for lane the same IEEE single operations, so the same
 * bits; compiled for AVX2 alone and called only where the processor has
 * it (bvh8_intersect) */
#define FN(x) x##_avx2
#define KATTR __attribute__((target("avx2")))
#define NODE8 1
#include "bvh8_kernel.h"
#undef NODE8
#undef KATTR
#undef FN
#endif
#undef V4
#undef M4
#undef V_LOAD
#undef V_STORE
#undef V_SET1
#undef V_ADD
#undef V_SUB
#undef V_MUL
#undef V_MIN
#undef V_MAX
#undef V_ABS
#undef V_XORSIGN
#undef M_LE
#undef M_LT
#undef M_GT
#undef M_EQ
#undef M_OR
#undef M_AND
#undef M_BITS
#endif

/* the portable twin: each operation lane by lane, as SSE rounds it (IEEE
 * single precision, min/max returning the second operand unless the
 * first compares strictly smaller/larger) */
typedef struct {
    float f[4];
} sv4;

static sv4 sv_load(const float *p)
{
    sv4 r;
    memcpy(r.f, p, sizeof r.f);
    return r;
}
static void sv_store(float *p, sv4 a)
{
    memcpy(p, a.f, sizeof a.f);
}
static sv4 sv_set1(float x)
{
    sv4 r;
    r.f[0] = r.f[1] = r.f[2] = r.f[3] = x;
    return r;
}
#define SV_OP(name, expr)                                                                        \
    static sv4 name(sv4 a, sv4 b)                                                                \
    {                                                                                            \
        sv4 r;                                                                                   \
        int k;                                                                                   \
        for (k = 0; k < 4; k++)                                                                  \
            r.f[k] = expr;                                                                       \
        return r;                                                                                \
    }
SV_OP(sv_add, a.f[k] + b.f[k])
SV_OP(sv_sub, a.f[k] - b.f[k])
SV_OP(sv_mul, a.f[k] * b.f[k])
SV_OP(sv_min, a.f[k] < b.f[k] ? a.f[k] : b.f[k])
SV_OP(sv_max, a.f[k] > b.f[k] ? a.f[k] : b.f[k])
SV_OP(sv_xorsign, signbit(b.f[k]) ? -a.f[k] : a.f[k])
static sv4 sv_abs(sv4 a)
{
    int k;
    for (k = 0; k < 4; k++)
        a.f[k] = fabsf(a.f[k]);
    return a;
}
#define SM_OP(name, expr)                                                                        \
    static unsigned name(sv4 a, sv4 b)                                                           \
    {                                                                                            \
        unsigned m = 0;                                                                          \
        int k;                                                                                   \
        for (k = 0; k < 4; k++)                                                                  \
            m |= (unsigned)(expr) << k;                                                          \
        return m;                                                                                \
    }
SM_OP(sm_le, a.f[k] <= b.f[k])
SM_OP(sm_lt, a.f[k] < b.f[k])
SM_OP(sm_gt, a.f[k] > b.f[k])
SM_OP(sm_eq, a.f[k] == b.f[k])

#define V4 sv4
#define M4 unsigned
#define V_LOAD(p) sv_load(p)
#define V_STORE(p, a) sv_store(p, a)
#define V_SET1(x) sv_set1(x)
#define V_ADD(a, b) sv_add(a, b)
#define V_SUB(a, b) sv_sub(a, b)
#define V_MUL(a, b) sv_mul(a, b)
#define V_MIN(a, b) sv_min(a, b)
#define V_MAX(a, b) sv_max(a, b)
#define V_ABS(a) sv_abs(a)
#define V_XORSIGN(a, s) sv_xorsign(a, s)
#define M_LE(a, b) sm_le(a, b)
#define M_LT(a, b) sm_lt(a, b)
#define M_GT(a, b) sm_gt(a, b)
#define M_EQ(a, b) sm_eq(a, b)
#define M_OR(a, b) ((a) | (b))
#define M_AND(a, b) ((a) & (b))
#define M_BITS(m) ((int)(m))
#define FN(x) x##_scalar
#define KATTR
#include "bvh8_kernel.h"
#undef KATTR
#undef FN

int bvh8_intersect_scalar(const bvh8_tree *t, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                          geom_hit *hit, long *tests)
{
    return traverse_scalar(t, org, dir, tmin, tmax, hit, 0, tests);
}

int bvh8_occluded_scalar(const bvh8_tree *t, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                         long *tests)
{
    geom_hit h;
    return traverse_scalar(t, org, dir, tmin, tmax, &h, 1, tests);
}

#ifdef BVH8_SSE
#define TRAVERSE traverse_sse
#define OCCLUDED_N occluded_n_sse
#else
#define TRAVERSE traverse_scalar
#define OCCLUDED_N occluded_n_scalar
#endif

/* AVX2 where the processor has it (a load and a test of what libgcc
 * found at start), else SSE, else the scalar twin: the same bits */
#ifdef BVH8_AVX2
#define HAS_AVX2() __builtin_cpu_supports("avx2")
#else
#define HAS_AVX2() 0
#define traverse_avx2 TRAVERSE
#define occluded_n_avx2 OCCLUDED_N
#endif

int bvh8_intersect(const bvh8_tree *t, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                   geom_hit *hit, long *tests)
{
    if (HAS_AVX2())
        return traverse_avx2(t, org, dir, tmin, tmax, hit, 0, tests);
    return TRAVERSE(t, org, dir, tmin, tmax, hit, 0, tests);
}

int bvh8_occluded(const bvh8_tree *t, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                  long *tests)
{
    geom_hit h;
    if (HAS_AVX2())
        return traverse_avx2(t, org, dir, tmin, tmax, &h, 1, tests);
    return TRAVERSE(t, org, dir, tmin, tmax, &h, 1, tests);
}

int bvh8_occluded_n(const bvh8_tree *t, mx_vec3 org, const mx_vec3 *dirs, int n, double tmin,
                    double tmax, int *blocked, long *tests)
{
    if (HAS_AVX2())
        return occluded_n_avx2(t, org, dirs, n, tmin, tmax, blocked, tests);
    return OCCLUDED_N(t, org, dirs, n, tmin, tmax, blocked, tests);
}

int bvh8_occluded_n_scalar(const bvh8_tree *t, mx_vec3 org, const mx_vec3 *dirs, int n,
                           double tmin, double tmax, int *blocked, long *tests)
{
    return occluded_n_scalar(t, org, dirs, n, tmin, tmax, blocked, tests);
}

int bvh8_intersect_sse(const bvh8_tree *t, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                       geom_hit *hit, long *tests)
{
    return TRAVERSE(t, org, dir, tmin, tmax, hit, 0, tests);
}

int bvh8_occluded_sse(const bvh8_tree *t, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                      long *tests)
{
    geom_hit h;
    return TRAVERSE(t, org, dir, tmin, tmax, &h, 1, tests);
}

/* ---- build ------------------------------------------------------------------ */

typedef struct {
    uint32_t b, e;      /* perm[b..e) */
    geom_box box, cbox; /* the triangles' bounds, their centroids' bounds */
} part;

typedef struct {
    bvh8_tree *t;
    const mx_vec3 *verts;
    const uint32_t (*tris)[3];
    const uint32_t *ids;
    double root_area;
} bctx;

static void part_bounds(const bvh8_tree *t, part *p)
{
    uint32_t i;
    p->box = p->cbox = geom_box_empty();
    for (i = p->b; i < p->e; i++) {
        const double *c = t->cen[t->perm[i]];
        p->box = geom_box_grow(p->box, t->tb[t->perm[i]]);
        p->cbox = geom_box_point(p->cbox, mx_v3(c[0], c[1], c[2]));
    }
}

static int bin_of(double c, double lo, double scale)
{
    int k = (int)((c - lo) * scale);
    return k < 0 ? 0 : k >= NB ? NB - 1 : k;
}

/* p into two non-empty halves: the best of the binned SAH's 3 x 15
 * planes, or (deep in the tree, or when every centroid coincides) the
 * median on the centroids' longest axis */
static void split(const bctx *c, const part *p, part *l, part *r, int median)
{
    bvh8_tree *t = c->t;
    uint32_t i, mid, n = p->e - p->b;
    int a, axis = -1, pos = 0;
    double scale[3], clo[3], best = HUGE_VAL;
    for (a = 0; a < 3; a++) {
        double ext = geom_axis(p->cbox.hi, a) - geom_axis(p->cbox.lo, a);
        clo[a] = geom_axis(p->cbox.lo, a);
        scale[a] = ext > 0 ? NB * (1 - 1e-12) / ext : 0;
    }
    if (!median) {
        uint32_t cnt[3][NB];
        geom_box bb[3][NB];
        int k;
        memset(cnt, 0, sizeof cnt);
        for (a = 0; a < 3; a++)
            for (k = 0; k < NB; k++)
                bb[a][k] = geom_box_empty();
        for (i = p->b; i < p->e; i++) {
            uint32_t x = t->perm[i];
            for (a = 0; a < 3; a++)
                if (scale[a] > 0) {
                    k = bin_of(t->cen[x][a], clo[a], scale[a]);
                    cnt[a][k]++;
                    bb[a][k] = geom_box_grow(bb[a][k], t->tb[x]);
                }
        }
        for (a = 0; a < 3; a++) {
            double rarea[NB];
            uint32_t rcnt[NB], nl = 0;
            geom_box acc;
            if (!(scale[a] > 0))
                continue;
            acc = geom_box_empty();
            rcnt[NB - 1] = 0;
            for (k = NB - 1; k > 0; k--) { /* the right side of plane k-1|k */
                acc = geom_box_grow(acc, bb[a][k]);
                rarea[k] = geom_box_area(acc);
                rcnt[k] = cnt[a][k] + (k < NB - 1 ? rcnt[k + 1] : 0);
            }
            acc = geom_box_empty();
            for (k = 0; k < NB - 1; k++) {
                double cost;
                acc = geom_box_grow(acc, bb[a][k]);
                nl += cnt[a][k];
                if (!nl || !rcnt[k + 1])
                    continue;
                cost = geom_box_area(acc) * nl + rarea[k + 1] * rcnt[k + 1];
                if (cost < best) {
                    best = cost;
                    axis = a;
                    pos = k;
                }
            }
        }
    }
    if (axis >= 0) {
        uint32_t j = p->e;
        i = p->b;
        while (i < j) {
            uint32_t x = t->perm[i];
            if (bin_of(t->cen[x][axis], clo[axis], scale[axis]) <= pos) {
                i++;
            } else {
                j--;
                t->perm[i] = t->perm[j];
                t->perm[j] = x;
            }
        }
        mid = i;
    } else {
        double ex = p->cbox.hi.x - p->cbox.lo.x, ey = p->cbox.hi.y - p->cbox.lo.y,
               ez = p->cbox.hi.z - p->cbox.lo.z;
        a = ex >= ey && ex >= ez ? 0 : ey >= ez ? 1 : 2;
        mid = p->b + n / 2;
        if (geom_axis(p->cbox.hi, a) > geom_axis(p->cbox.lo, a))
            geom_select(t->perm, p->b, p->e, mid, (const double(*)[3])t->cen, a);
    }
    r->b = mid; /* r first: l may be p */
    r->e = p->e;
    l->b = p->b;
    l->e = mid;
    part_bounds(t, l);
    part_bounds(t, r);
}

/* triangle tri (indices into verts) into lane k of block bl and leaf slot
 * slot: its double vertices and unit normal, and its float vertices in
 * the tree's frame; returns its box */
static geom_box put_tri(bvh8_tree *t, bvh8_block *bl, int k, uint32_t slot, const mx_vec3 *verts,
                        const uint32_t tri[3])
{
    double(*dv)[3] = t->dv[slot];
    geom_box b = geom_box_empty();
    mx_vec3 nrm;
    int j, a;
    for (j = 0; j < 3; j++) {
        mx_vec3 v = verts[tri[j]];
        b = geom_box_point(b, v);
        dv[j][0] = v.x;
        dv[j][1] = v.y;
        dv[j][2] = v.z;
        for (a = 0; a < 3; a++) /* to nearest: a shared vertex rounds alike everywhere */
            bl->v[j][a][k] = to_f((dv[j][a] - t->off[a]) * t->scale);
    }
    nrm = mx_cross(mx_v3(dv[1][0] - dv[0][0], dv[1][1] - dv[0][1], dv[1][2] - dv[0][2]),
                   mx_v3(dv[2][0] - dv[0][0], dv[2][1] - dv[0][1], dv[2][2] - dv[0][2]));
    nrm = mx_dot(nrm, nrm) > 0 ? mx_norm(nrm) : mx_v3(0, 0, 0); /* 0: never rejects */
    dv[3][0] = nrm.x;
    dv[3][1] = nrm.y;
    dv[3][2] = nrm.z;
    return b;
}

/* child k's float box in node nd from its double box: outwards, so that
 * the float box holds the double triangles */
static void put_box(const bvh8_tree *t, bvh8_node *nd, int k, geom_box box)
{
    int a;
    for (a = 0; a < 3; a++) {
        double lo = (geom_axis(box.lo, a) - t->off[a]) * t->scale,
               hi = (geom_axis(box.hi, a) - t->off[a]) * t->scale;
        nd->b[0][a][k] = round_down(lo - 1e-15 * fabs(lo));
        nd->b[1][a][k] = round_up(hi + 1e-15 * fabs(hi));
    }
}

/* the leaf over p: its triangles in blocks of four, in leaf order */
static uint32_t make_leaf(const bctx *c, const part *p)
{
    bvh8_tree *t = c->t;
    uint32_t i = p->b, first = t->nblocks, nb = 0;
    while (i < p->e) {
        bvh8_block *bl = &t->blocks[t->nblocks++];
        uint32_t k;
        memset(bl, 0, sizeof *bl);
        bl->first = t->ntris;
        bl->n = p->e - i < 4 ? p->e - i : 4;
        for (k = 0; k < bl->n; k++, i++) {
            uint32_t x = t->perm[i];
            t->src[t->ntris] = x;
            put_tri(t, bl, (int)k, t->ntris++, c->verts, c->tris[x]);
            bl->id[k] = c->ids ? c->ids[x] : x;
        }
        nb++;
    }
    t->leaves++;
    return BVH8_LEAF | (nb - 1) << BVH8_NBSHIFT | first;
}

static void build_node(const bctx *c, uint32_t node, const part *p, long depth)
{
    bvh8_tree *t = c->t;
    part ch[BVH8_W];
    uint32_t ref[BVH8_W];
    int nc = 1, k, a;
    ch[0] = *p;
    if (depth > t->max_depth)
        t->max_depth = depth;
    t->sah += geom_box_area(p->box) / c->root_area;
    while (nc < BVH8_W) { /* split the largest child that is not a leaf */
        int pick = -1;
        double pa = -1;
        for (k = 0; k < nc; k++)
            if (ch[k].e - ch[k].b > LEAF_MAX && geom_box_area(ch[k].box) > pa) {
                pa = geom_box_area(ch[k].box);
                pick = k;
            }
        if (pick < 0)
            break;
        split(c, &ch[pick], &ch[pick], &ch[nc], depth >= MEDIAN_DEPTH);
        nc++;
    }
    for (k = 0; k < BVH8_W; k++) {
        bvh8_node *nd = &t->nodes[node];
        float(*b)[3][BVH8_W] = nd->b;
        if (k >= nc) {
            for (a = 0; a < 3; a++) {
                b[0][a][k] = INFINITY;
                b[1][a][k] = -INFINITY;
            }
            nd->child[k] = BVH8_EMPTY;
            continue;
        }
        put_box(t, nd, k, ch[k].box);
        if (ch[k].e - ch[k].b <= (nc == BVH8_W ? LEAF_FULL : LEAF_MAX)) {
            t->sah += geom_box_area(ch[k].box) / c->root_area * (ch[k].e - ch[k].b);
            ref[k] = make_leaf(c, &ch[k]);
        } else {
            ref[k] = t->nnodes++;
        }
        nd->child[k] = ref[k];
    }
    for (k = 0; k < nc; k++)
        if (!(ref[k] & BVH8_LEAF))
            build_node(c, ref[k], &ch[k], depth + 1);
}

static void *alloc_aligned(size_t n)
{
    void *p = NULL;
    if (posix_memalign(&p, 64, n ? n : 64))
        return NULL;
    return p;
}

bvh8_tree *bvh8_new(uint32_t ntris, err_ctx *e)
{
    bvh8_tree *t = ntris < BVH8_INDEX ? calloc(1, sizeof *t) : NULL;
    size_t n = (size_t)ntris + 1;
    if (t) {
        t->cap = ntris;
        t->nodes = alloc_aligned(sizeof *t->nodes * n);
        t->blocks = alloc_aligned(sizeof *t->blocks * n);
        t->dv = malloc(sizeof *t->dv * n);
        t->tb = malloc(sizeof *t->tb * n);
        t->cen = malloc(sizeof *t->cen * n);
        t->perm = malloc(sizeof *t->perm * n);
        t->src = malloc(sizeof *t->src * n);
    }
    if (!t || !t->nodes || !t->blocks || !t->dv || !t->tb || !t->cen || !t->perm || !t->src) {
        bvh8_free(t);
        if (ntris >= BVH8_INDEX)
            err_record(e, "%u triangles are more than a BVH8 indexes (%u)", ntris,
                       (unsigned)BVH8_INDEX - 1);
        else
            err_record(e, "out of memory building a BVH of %u triangles", ntris);
        return NULL;
    }
    return t;
}

void bvh8_free(bvh8_tree *t)
{
    if (!t)
        return;
    free(t->nodes);
    free(t->blocks);
    free(t->dv);
    free(t->tb);
    free(t->cen);
    free(t->src);
    free(t->perm);
    free(t);
}

/* the tree's float frame for triangles within box: off its centre, scale
 * the power of two that brings its largest extent into [0.5, 1) */
static void frame_of(bvh8_tree *t, geom_box box)
{
    double ext = 0;
    int a, e;
    for (a = 0; a < 3; a++) {
        double lo = geom_axis(box.lo, a), hi = geom_axis(box.hi, a);
        t->off[a] = 0.5 * (lo + hi);
        ext = fmax(ext, hi - lo);
    }
    e = geom_exponent(ext); /* ext = f 2^e, f in [0.5, 1): scaled to f */
    t->scale = e >= -GEOM_EXP_MAX && e <= GEOM_EXP_MAX ? geom_pow2(-e) : 1;
    t->ext = to_f(ext * t->scale);
    t->box = box;
}

void bvh8_build(bvh8_tree *t, const mx_vec3 *verts, const uint32_t (*tris)[3],
                const uint32_t *ids, uint32_t n)
{
    bctx c;
    part root;
    uint32_t i;
    int j;
    t->nnodes = t->nblocks = t->ntris = 0;
    t->leaves = t->max_depth = 0;
    t->sah = 0;
    t->ext = 0;
    t->off[0] = t->off[1] = t->off[2] = 0;
    t->scale = 1;
    t->box.lo = t->box.hi = mx_v3(0, 0, 0);
    if (n > t->cap)
        n = t->cap; /* the caller's error; never past the room */
    if (!n)
        return;
    for (i = 0; i < n; i++) {
        geom_box b = geom_box_empty();
        for (j = 0; j < 3; j++)
            b = geom_box_point(b, verts[tris[i][j]]);
        t->tb[i] = b;
        t->cen[i][0] = 0.5 * (b.lo.x + b.hi.x);
        t->cen[i][1] = 0.5 * (b.lo.y + b.hi.y);
        t->cen[i][2] = 0.5 * (b.lo.z + b.hi.z);
        t->perm[i] = i;
    }
    root.b = 0;
    root.e = n;
    part_bounds(t, &root);
    frame_of(t, root.box);
    c.t = t;
    c.verts = verts;
    c.tris = tris;
    c.ids = ids;
    c.root_area = geom_box_area(root.box) > 0 ? geom_box_area(root.box) : 1;
    t->nnodes = 1;
    build_node(&c, 0, &root, 1);
}

/* ---- refit ------------------------------------------------------------------ */

/* the double box of the subtree at reference ref over verts, its
 * triangles and float boxes rewritten when write; *area sums what
 * bvh8_build's SAH measure sums, before its division by the root's area */
static geom_box refit_ref(bvh8_tree *t, const mx_vec3 *verts, const uint32_t (*tris)[3],
                          uint32_t ref, int write, double *area)
{
    geom_box box = geom_box_empty();
    int k;
    if (ref & BVH8_LEAF) {
        bvh8_block *bl = &t->blocks[ref & BVH8_INDEX], *end = bl + 1 + (ref >> BVH8_NBSHIFT & 7);
        uint32_t n = 0;
        for (; bl < end; bl++)
            for (k = 0; k < (int)bl->n; k++) {
                uint32_t slot = bl->first + (uint32_t)k;
                const uint32_t *tri = tris[t->src[slot]];
                if (write) {
                    box = geom_box_grow(box, put_tri(t, bl, k, slot, verts, tri));
                } else {
                    int j;
                    for (j = 0; j < 3; j++)
                        box = geom_box_point(box, verts[tri[j]]);
                }
                n++;
            }
        *area += geom_box_area(box) * n;
        return box;
    }
    for (k = 0; k < BVH8_W; k++) {
        uint32_t c = t->nodes[ref].child[k];
        geom_box cb;
        if (c == BVH8_EMPTY)
            continue;
        cb = refit_ref(t, verts, tris, c, write, area);
        if (write)
            put_box(t, &t->nodes[ref], k, cb);
        box = geom_box_grow(box, cb);
    }
    *area += geom_box_area(box);
    return box;
}

double bvh8_refit(bvh8_tree *t, const mx_vec3 *verts, const uint32_t (*tris)[3], uint32_t n,
                  int write)
{
    geom_box root = geom_box_empty();
    double area = 0, ra;
    uint32_t i;
    int j;
    if (!t->src || n != t->ntris || !n)
        return -1;
    for (i = 0; i < n; i++)
        for (j = 0; j < 3; j++)
            root = geom_box_point(root, verts[tris[i][j]]);
    if (write)
        frame_of(t, root);
    refit_ref(t, verts, tris, 0, write, &area);
    ra = geom_box_area(root) > 0 ? geom_box_area(root) : 1;
    if (write)
        t->sah = area / ra;
    return area / ra;
}

bvh8_tree *bvh8_make(const mx_vec3 *verts, const uint32_t (*tris)[3], uint32_t n, err_ctx *e)
{
    bvh8_tree *t = bvh8_new(n, e);
    bvh8_node *nodes;
    bvh8_block *blocks;
    if (!t)
        return NULL;
    bvh8_build(t, verts, tris, NULL, n);
    /* to what it uses: the room was for the worst case (leaves of one) */
    nodes = alloc_aligned(sizeof *nodes * (t->nnodes + 1));
    blocks = alloc_aligned(sizeof *blocks * (t->nblocks + 1));
    if (nodes && blocks) {
        memcpy(nodes, t->nodes, sizeof *nodes * t->nnodes);
        memcpy(blocks, t->blocks, sizeof *blocks * t->nblocks);
        free(t->nodes);
        free(t->blocks);
        t->nodes = nodes;
        t->blocks = blocks;
    } else {
        free(nodes);
        free(blocks);
    }
    free(t->tb);
    free(t->cen);
    free(t->perm);
    free(t->src);
    t->tb = NULL;
    t->cen = NULL;
    t->perm = NULL;
    t->src = NULL;
    t->cap = 0; /* no scratch left: not to be rebuilt */
    return t;
}

geom_box bvh8_bounds(const bvh8_tree *t)
{
    return t->box;
}

bvh8_stats bvh8_get_stats(const bvh8_tree *t)
{
    bvh8_stats s;
    s.nodes = t->nnodes;
    s.leaves = t->leaves;
    s.tris = t->ntris;
    s.max_depth = t->max_depth;
    s.sah = t->sah;
    return s;
}
