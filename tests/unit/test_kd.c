/* The kd-tree against brute force, the triangle test against Moller-
 * Trumbore in long double, and the watertightness proofs: millions of rays
 * from inside closed meshes (through their shared edges and vertices too)
 * and the thesis' worst case (sec. 1.9), a view perpendicular to a wall of
 * two triangles, must leak nothing. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "accel.h"
#include "bvh.h"
#include "bvh8.h"
#include "kd.h"
#include "tds.h"
#include "util.h"

/* Check's ck_assert marks its place on success too (_mark_point: a write
 * to the runner's file per assertion, about 4 us), which in the per-ray
 * loops cost more than the rays: the BVH8's perpendicular walls took 8.5
 * and 15 s of the release suite's 54 s for 2 and 4 million rays (0.12 s
 * and 0.26 s through the kd-trees, which asserted nothing per ray).
 * HOT_ASSERT checks the same and calls Check only when it fails. */
#define HOT_ASSERT(expr, ...)                                                                    \
    do {                                                                                         \
        if (!(expr))                                                                             \
            ck_abort_msg(__VA_ARGS__);                                                           \
    } while (0)

/* Under AddressSanitizer (make check's build/asan/unit) the suite runs a
 * quarter of the rays of the loops below: the sanitizers look for memory
 * errors and undefined behaviour, which every path through the traversal
 * shows with any ray that takes it, while the counts that make the
 * statistics (a leak in 1.2 million rays, every ray against brute force)
 * stay whole in the release and float builds, which make check runs too */
#if defined(__SANITIZE_ADDRESS__)
#define SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SANITIZED 1
#endif
#endif
#ifdef SANITIZED
#define RAYS(n) ((n) / 4)
#define SIDE(n) ((n) / 2) /* of a square of pixels: a quarter of the rays */
#else
#define RAYS(n) (n)
#define SIDE(n) (n)
#endif

/* grazing rays: the float build keeps an origin's tilt of 3 tan(a) above
 * y = 5 only down to about 1e-6 rad, and t's rounding error grows as
 * ulp(5) / a; the double build is held to 1e-6 down to 1e-15 rad */
#ifdef KD_FLOAT
#define GRAZE_MAX 6
#define GRAZE_TOL(a) (16 * 5 * FLT_EPSILON / (a))
#define TIE_TOL 1e-6 /* a few float ulps at t = 1 */
/* the BVH8's t is double in either build: against the float brute force,
 * the float brute force's error, as in T_UP */
#define BVH8_TIE_TOL 1e-3
#define VERTEX_TOL 1e-2 /* the float brute force's t at a vertex, seen nearly edge-on */
/* a ray aimed at a shared vertex meets a nearly edge-on triangle there
 * whose t, in float, is off by up to 2e-4 (TargetCameraAnim ray 376), and
 * near the origin t's error is absolute (test1.3ds ray 623, t = 9e-5) */
#define T_UP(t, u) ((t) + 1e-3 * ((t) + (u)))
#else
#define TIE_TOL 1e-12
#define BVH8_TIE_TOL TIE_TOL
#define VERTEX_TOL 1e-5
#define T_UP(t, u) ((t) * (1 + KD_EPS))
#define GRAZE_MAX 15
#define GRAZE_TOL(a) 0
#endif

/* the structures under test: the kd-trees of both builders (indices
 * 0 .. KD_BUILDERS - 1) and the BVH8, each through the record the scene
 * casts through (accel.h); the BVH8's every answer is also checked
 * against its scalar twin and its SSE kernel (the default being AVX2
 * where the processor has it), bit for bit */
enum { ACC_BVH8 = KD_BUILDERS, ACC_N };

typedef struct {
    int kind;
    accel a;
    const bvh8_tree *b4; /* the BVH8's tree, for its scalar twin; else NULL */
} acc;

static const char *acc_name(int kind)
{
    return kind == ACC_BVH8 ? "BVH8" : kind == KD_SAH ? "SAH" : "mid-split";
}

static acc *acc_build(const mx_vec3 *v, const uint32_t (*tri)[3], uint32_t n, int kind,
                      err_ctx *e)
{
    acc *a = calloc(1, sizeof *a);
    ck_assert_ptr_nonnull(a);
    a->kind = kind;
    ck_assert_int_eq(accel_build(&a->a, kind == ACC_BVH8 ? &accel_bvh8 : &accel_kd, v, tri, n,
                                 kind, e),
                     0);
    a->b4 = kind == ACC_BVH8 ? a->a.tree : NULL;
    return a;
}

static void acc_free(acc *a)
{
    accel_free(&a->a);
    free(a);
}

static geom_box acc_bounds(const acc *a)
{
    return accel_bounds(&a->a);
}

static int acc_intersect(const acc *a, mx_vec3 o, mx_vec3 d, double tmin, double tmax,
                         geom_hit *h, long *tests)
{
    geom_hit hs;
    int r = accel_intersect(&a->a, o, d, tmin, tmax, h, tests), rs;
    if (!a->b4)
        return r;
    rs = bvh8_intersect_scalar(a->b4, o, d, tmin, tmax, &hs, NULL);
    HOT_ASSERT(r == rs, "the default and scalar kernels differ: hit %d, %d", r, rs);
    if (r)
        HOT_ASSERT(h->t == hs.t && h->u == hs.u && h->v == hs.v && h->tri == hs.tri,
                   "the default and scalar kernels differ: t %.17g %.17g, tri %u %u", h->t, hs.t,
                   h->tri, hs.tri);
    rs = bvh8_intersect_sse(a->b4, o, d, tmin, tmax, &hs, NULL);
    HOT_ASSERT(r == rs,
               "the default (AVX2 where there is one) and SSE kernels differ: hit %d, %d", r, rs);
    if (r)
        HOT_ASSERT(h->t == hs.t && h->u == hs.u && h->v == hs.v && h->tri == hs.tri,
                   "the default and SSE kernels differ: t %.17g %.17g, tri %u %u", h->t, hs.t,
                   h->tri, hs.tri);
    return r;
}

static int acc_occluded(const acc *a, mx_vec3 o, mx_vec3 d, double tmin, double tmax, long *tests)
{
    int r = accel_occluded(&a->a, o, d, tmin, tmax, tests);
    if (a->b4)
        HOT_ASSERT(r == bvh8_occluded_scalar(a->b4, o, d, tmin, tmax, NULL) &&
                       r == bvh8_occluded_sse(a->b4, o, d, tmin, tmax, NULL),
                   "the default, SSE and scalar kernels differ: occluded %d", r);
    return r;
}

/* xorshift, local to the tests */
static double rnd(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return (double)(*s >> 11) / 9007199254740992.0;
}

static mx_vec3 rnd_dir(uint64_t *s)
{
    double z = 2 * rnd(s) - 1, a = 2 * MX_PI * rnd(s), r = sqrt(1 - z * z);
    return mx_v3(r * cos(a), r * sin(a), z);
}

static int brute(const mx_vec3 *v, const uint32_t (*tri)[3], uint32_t n, mx_vec3 o, mx_vec3 d,
                 double tmin, geom_hit *h)
{
    uint32_t i;
    int found = 0;
    double best = HUGE_VAL;
    for (i = 0; i < n; i++) {
        double t, u, w;
        if (kd_triangle(v[tri[i][0]], v[tri[i][1]], v[tri[i][2]], o, d, tmin, best, &t, &u, &w)) {
            best = t;
            h->t = t;
            h->tri = i;
            found = 1;
        }
    }
    return found;
}

/* ray i of a test over the triangles v, tri[0..n) in the box b: from an
 * origin in and around the box, in a random unit direction, or (every
 * fourth ray) the way to a vertex */
static void test_ray(geom_box b, const mx_vec3 *v, const uint32_t (*tri)[3], uint32_t n, int i,
                     uint64_t *seed, mx_vec3 *o, mx_vec3 *d)
{
    mx_vec3 c = mx_scale3(mx_add(b.lo, b.hi), 0.5), ext = mx_sub(b.hi, b.lo);
    *o = mx_add(c, mx_v3((rnd(seed) - 0.5) * 1.6 * ext.x, (rnd(seed) - 0.5) * 1.6 * ext.y,
                         (rnd(seed) - 0.5) * 1.6 * ext.z));
    *d = (i % 4 == 0) ? mx_sub(v[tri[(uint32_t)(rnd(seed) * n) % n][i % 3]], *o) : rnd_dir(seed);
}

/* returns how many rays aimed at vertices the BVH8 passes otherwise than
 * the double brute force.  sc: the scene's scale (1 for the scenes as
 * they are), by which half the random directions are multiplied, so that
 * those rays' t, the aimed rays' too, is of the scene's size over sc,
 * and the other half's of its size (the tolerances are relative to tu,
 * the t of a unit of the unscaled scene) */
static int compare_with_brute(const mx_vec3 *v, const uint32_t (*tri)[3], uint32_t n, int rays,
                              uint64_t seed, const char *what, int kb, double sc)
{
    err_ctx e;
    acc *t;
    int i, hits = 0, vertex_differs = 0;
    err_init(&e, NULL, NULL);
    t = acc_build(v, tri, n, kb, &e);
    ck_assert_ptr_nonnull(t);
    for (i = 0; i < rays; i++) {
        mx_vec3 o, d;
        double tu = (i & 1) ? sc : 1, tmin = 1e-12 * tu;
        geom_hit hk, hb = {0, 0, 0, 0};
        int a, bb;
        test_ray(acc_bounds(t), v, tri, n, i, &seed, &o, &d);
        if (i % 4 && !(i & 1))
            d = mx_scale3(d, sc);
        a = acc_intersect(t, o, d, tmin, HUGE_VAL, &hk, NULL);
        bb = brute(v, tri, n, o, d, tmin, &hb);
        if (t->b4 && i % 4 == 0 &&
            (a != bb || (a && fabs(hk.t - hb.t) > BVH8_TIE_TOL * (tu + hb.t)))) {
            /* the BVH8 decides in float which triangles a ray passes
             * through: a ray aimed exactly at a vertex may pass it on the
             * other side than in double (at a shared vertex it still hits
             * a neighbour: the leak tests).  Its own answer is then the
             * reference for the occlusion checks. */
            double near = a && (!bb || hk.t < hb.t) ? hk.t : hb.t;
            HOT_ASSERT(fabs(near - 1) < VERTEX_TOL,
                       "%s ray %d: BVH8 %d at %.17g, brute force %d at "
                       "%.17g, neither at the vertex",
                       what, i, a, a ? hk.t : 0, bb, bb ? hb.t : 0);
            vertex_differs++;
            bb = a;
            hb = hk;
        }
        HOT_ASSERT(a == bb, "%s ray %d: kd %d, brute force %d", what, i, a, bb);
        if (a) {
            /* equal up to rounding: at a shared vertex two triangles may
             * each claim the hit, with t a few ulps apart */
            HOT_ASSERT(fabs(hk.t - hb.t) <= (t->b4 ? BVH8_TIE_TOL : TIE_TOL) * (tu + hb.t),
                       "%s ray %d: t %.17g vs %.17g", what, i, hk.t, hb.t);
            if (t->b4) /* its t is double in either build: the occlusion checks' reference */
                hb = hk;
            hits++;
        }
        HOT_ASSERT(acc_occluded(t, o, d, tmin, HUGE_VAL, NULL) == bb,
                   "%s ray %d: occluded is not intersected (%d)", what, i, bb);
        if (bb) { /* nothing is nearer than the nearest hit */
            HOT_ASSERT(!acc_occluded(t, o, d, tmin, hb.t * (1 - KD_EPS), NULL),
                       "%s ray %d: occluded before the nearest hit at %.17g", what, i, hb.t);
            HOT_ASSERT(acc_occluded(t, o, d, tmin, T_UP(hb.t, tu), NULL),
                       "%s ray %d: nothing found up to %.17g", what, i, T_UP(hb.t, tu));
        }
    }
    ck_assert_msg(hits > rays / 20, "%s: too few hits (%d) to mean anything", what, hits);
    acc_free(t);
    return vertex_differs;
}

/* the structure over v times 2^k against the one over v: rays from the
 * same origins times 2^k, their directions times 2^k (t the same) or as
 * they are (t times 2^k), must get the same answers bit for bit, since a
 * power of two changes no rounding unless a number leaves the range of
 * float or double (which the structures' normalisation keeps it from) */
static void same_at_power_of_two(const mx_vec3 *v, uint32_t nv, const uint32_t (*tri)[3],
                                 uint32_t n, int rays, uint64_t seed, int kb, int k)
{
    double sc = ldexp(1.0, k);
    mx_vec3 *vs = malloc(sizeof *vs * nv);
    acc *t, *ts;
    err_ctx e;
    geom_box b, bs;
    uint32_t i;
    int r, hits = 0;
    ck_assert_ptr_nonnull(vs);
    for (i = 0; i < nv; i++)
        vs[i] = mx_scale3(v[i], sc);
    err_init(&e, NULL, NULL);
    t = acc_build(v, tri, n, kb, &e);
    ts = acc_build(vs, tri, n, kb, &e);
    b = acc_bounds(t);
    bs = acc_bounds(ts);
    ck_assert(bs.lo.x == b.lo.x * sc && bs.hi.z == b.hi.z * sc);
    for (r = 0; r < rays; r++) {
        mx_vec3 o, d, os, ds;
        double f = (r & 1) ? sc : 1;
        geom_hit h, hs;
        int a, as;
        test_ray(b, v, tri, n, r, &seed, &o, &d);
        os = mx_scale3(o, sc);
        ds = (r & 1) ? d : mx_scale3(d, sc);
        a = acc_intersect(t, o, d, 1e-12, HUGE_VAL, &h, NULL);
        as = acc_intersect(ts, os, ds, 1e-12 * f, HUGE_VAL, &hs, NULL);
        HOT_ASSERT(a == as &&
                       (!a || (hs.t == h.t * f && hs.u == h.u && hs.v == h.v && hs.tri == h.tri)),
                   "%s x 2^%d, ray %d: hit %d (triangle %u at %.17g), unscaled %d (%u at %.17g)",
                   acc_name(kb), k, r, as, as ? hs.tri : 0, as ? hs.t / f : 0, a, a ? h.tri : 0,
                   a ? h.t : 0);
        /* up to the hit as well (the hit itself may count there: t's rounding) */
        HOT_ASSERT(acc_occluded(ts, os, ds, 1e-12 * f, HUGE_VAL, NULL) == a &&
                       (!a || acc_occluded(ts, os, ds, 1e-12 * f, h.t * f, NULL) ==
                                  acc_occluded(t, o, d, 1e-12, h.t, NULL)),
                   "%s x 2^%d, ray %d: occluded differs from the unscaled", acc_name(kb), k, r);
        hits += a;
    }
    ck_assert_msg(hits > rays / 20, "x 2^%d: too few hits (%d) to mean anything", k, hits);
    acc_free(t);
    acc_free(ts);
    free(vs);
}

/* The BVH8 decides in float which triangles a ray passes through, brute
 * force (kd_triangle) in kd_real: a ray aimed exactly at a vertex (every
 * fourth ray of compare_with_brute) passes within rounding of every edge
 * that meets there, and the two may put it on different sides of them.
 * compare_with_brute lets that pass only for those rays and only where the
 * nearer of the two hits is the vertex itself (t = 1); any other
 * disagreement fails there.  How many of the aimed rays disagree is a
 * property of the float test, measured in the release build (the float
 * build, whose brute force is float too, stays within the same bounds):
 *   the soup                      609 of 5000 (12 %)
 *   the soup x 1e-18 .. 1e13       65 of  600 (11 %)
 *   the real files               3961 of 17250 (23 %: vertices shared by
 *                                 many faces, where more edges meet)
 * and held below VERTEX_DIFFERS_SOUP and VERTEX_DIFFERS_REAL of them, so
 * that a float test that lost its exactness at vertices (the double
 * recomputation of an edge function that comes out 0, the conservative
 * rounding of t, a leak through a shared vertex: each passes more aimed
 * rays otherwise, up to all of them) fails instead of printing a larger
 * number.  The margins take the quarter of the rays of the sanitized
 * builds (fewer rays, a noisier fraction) and the float build. */
#define VERTEX_DIFFERS_SOUP 0.2
#define VERTEX_DIFFERS_REAL 0.33

static void vertex_differs_bounded(const char *what, int kind, int differs, int aimed,
                                   double most)
{
    if (kind != ACC_BVH8) /* the kd-trees decide in kd_real, as brute force does */
        ck_assert_msg(differs == 0, "%s (%s): %d aimed rays differ from brute force", what,
                      acc_name(kind), differs);
    ck_assert_msg(aimed > 0 && differs <= most * aimed,
                  "%s (%s): %d of %d rays aimed exactly at vertices pass them otherwise than "
                  "brute force, more than %.0f %%",
                  what, acc_name(kind), differs, aimed, 100 * most);
}

/* the scale sweeps, over the range the reader accepts (coordinates of
 * magnitude up to 1e15, tds_read.c's MAX_COORD, and down to 1e-18 and
 * below; the soup reaches 16, the sphere 1): powers of ten, at which each
 * structure is held to brute force at that scale (the soup) or must leak
 * nothing (the sphere), and powers of two, at which it must give the
 * unscaled answers bit for bit */
static const double SOUP_POW10[] = {1e-18, 1e-9, 1e9, 1e13};
static const int SOUP_POW2[] = {-60, -30, 30, 45};
static const double SPHERE_SCALES[] = {1e-18, 0x1p-60, 1e-12, 1e-6, 1e6, 1e12, 0x1p49, 1e15};
#define NELEM(a) ((int)(sizeof(a) / sizeof(a)[0]))

START_TEST(random_soup_vs_brute_force)
{
    uint64_t s = 88172645463325252ull;
    int n = 3000, i, k, rays = RAYS(20000), vk = 0;
    mx_vec3 *v = malloc(sizeof *v * 3 * (size_t)n), *vs = malloc(sizeof *vs * 3 * (size_t)n);
    uint32_t(*tri)[3] = malloc(sizeof *tri * (size_t)n);
    for (i = 0; i < n; i++) {
        mx_vec3 c = mx_v3(rnd(&s) * 10, rnd(&s) * 10, rnd(&s) * 3);
        int j;
        for (j = 0; j < 3; j++) {
            v[3 * i + j] = mx_add(c, mx_scale3(rnd_dir(&s), rnd(&s) * (i % 50 == 0 ? 6 : 0.5)));
            tri[i][j] = (uint32_t)(3 * i + j);
        }
    }
    k = compare_with_brute(v, (const uint32_t(*)[3])tri, (uint32_t)n, rays, s, "soup", _i, 1);
    vertex_differs_bounded("soup", _i, k, rays / 4, VERTEX_DIFFERS_SOUP);
    /* issue 22: at 1e13 and 1e-18 the BVH8's float test overflowed and
     * underflowed (T grows as the cube of the size) and found nothing */
    for (k = 0; k < NELEM(SOUP_POW10); k++) {
        char what[64];
        for (i = 0; i < 3 * n; i++)
            vs[i] = mx_scale3(v[i], SOUP_POW10[k]);
        snprintf(what, sizeof what, "soup x %g", SOUP_POW10[k]);
        vk += compare_with_brute(vs, (const uint32_t(*)[3])tri, (uint32_t)n, RAYS(600), s + k,
                                 what, _i, SOUP_POW10[k]);
    }
    vertex_differs_bounded("soup x 1e-18 .. 1e13", _i, vk, NELEM(SOUP_POW10) * RAYS(600) / 4,
                           VERTEX_DIFFERS_SOUP);
    for (k = 0; k < NELEM(SOUP_POW2); k++)
        same_at_power_of_two(v, 3 * (uint32_t)n, (const uint32_t(*)[3])tri, (uint32_t)n,
                             RAYS(2000), s + 100 + k, _i, SOUP_POW2[k]);
    free(v);
    free(vs);
    free(tri);
}
END_TEST

START_TEST(real_scenes_vs_brute_force)
{
    const char *const *p;
    uint64_t s = 1234567;
    int differs = 0, aimed = 0;
    for (p = ut_real_files(); *p; p++) {
        tds_file *f;
        err_ctx e;
        int m;
        err_init(&e, NULL, NULL);
        ck_assert_int_eq(tds_load(*p, &f, &e), 0);
        for (m = 0; m < f->nmeshes; m++) {
            const tds_mesh *me = &f->meshes[m];
            mx_vec3 *v = malloc(sizeof *v * (me->nverts + 1));
            uint32_t(*tri)[3] = malloc(sizeof *tri * (me->nfaces + 1));
            uint32_t i;
            if (!me->nfaces) {
                free(v);
                free(tri);
                continue;
            }
            for (i = 0; i < me->nverts; i++)
                v[i] = mx_v3(me->verts[i][0], me->verts[i][1], me->verts[i][2]);
            for (i = 0; i < me->nfaces; i++)
                memcpy(tri[i], me->faces[i].v, sizeof tri[i]);
            differs += compare_with_brute(v, (const uint32_t(*)[3])tri, me->nfaces, RAYS(3000),
                                          s++, *p, _i, 1);
            aimed += RAYS(3000) / 4;
            free(v);
            free(tri);
        }
        tds_free(f);
    }
    vertex_differs_bounded("real files", _i, differs, aimed, VERTEX_DIFFERS_REAL);
}
END_TEST

/* the scales at which triangle_vs_moller_trumbore tests each triangle and
 * ray again, in turn (coordinates up to 3 times the scale) */
static const double MT_SCALES[] = {1e-18, 1e-9, 1e9, 3e14};

START_TEST(triangle_vs_moller_trumbore)
{
    uint64_t s = 99;
    int i, checked = 0, n = RAYS(100000);
    for (i = 0; i < n; i++) {
        mx_vec3 a = rnd_dir(&s), b = rnd_dir(&s), c = rnd_dir(&s), o = mx_scale3(rnd_dir(&s), 3);
        mx_vec3 d = mx_sub(mx_scale3(mx_add(a, mx_add(b, c)), 1.0 / 3), o);
        long double e1[3], e2[3], pv[3], tv[3], qv[3], det, u, v, t;
        double tt, uu, vv, sc = MT_SCALES[i % NELEM(MT_SCALES)];
        int hit, hs;
        d = mx_add(d, mx_scale3(rnd_dir(&s), 0.8 * rnd(&s)));
        e1[0] = (long double)b.x - a.x;
        e1[1] = (long double)b.y - a.y;
        e1[2] = (long double)b.z - a.z;
        e2[0] = (long double)c.x - a.x;
        e2[1] = (long double)c.y - a.y;
        e2[2] = (long double)c.z - a.z;
        pv[0] = d.y * e2[2] - d.z * e2[1];
        pv[1] = d.z * e2[0] - d.x * e2[2];
        pv[2] = d.x * e2[1] - d.y * e2[0];
        det = e1[0] * pv[0] + e1[1] * pv[1] + e1[2] * pv[2];
        tv[0] = (long double)o.x - a.x;
        tv[1] = (long double)o.y - a.y;
        tv[2] = (long double)o.z - a.z;
        u = (tv[0] * pv[0] + tv[1] * pv[1] + tv[2] * pv[2]) / det;
        qv[0] = tv[1] * e1[2] - tv[2] * e1[1];
        qv[1] = tv[2] * e1[0] - tv[0] * e1[2];
        qv[2] = tv[0] * e1[1] - tv[1] * e1[0];
        v = (d.x * qv[0] + d.y * qv[1] + d.z * qv[2]) / det;
        t = (e2[0] * qv[0] + e2[1] * qv[1] + e2[2] * qv[2]) / det;
        hit = kd_triangle(a, b, c, o, d, 1e-9, HUGE_VAL, &tt, &uu, &vv);
        /* away from the edges (where both are right to differ) they agree */
        if (u > 1e-6 && v > 1e-6 && u + v < 1 - 1e-6 && t > 1e-6 && fabsl(det) > 1e-6) {
            HOT_ASSERT(hit, "ray %d missed", i);
            HOT_ASSERT(fabsl(tt - t) <= KD_EPS * (1 + fabsl(t)), "ray %d: t %.17g vs %.17Lg", i,
                       tt, t);
            HOT_ASSERT(fabsl(uu - u) < KD_EPS / fminl(fabsl(det), 1) &&
                           fabsl(vv - v) < KD_EPS / fminl(fabsl(det), 1),
                       "ray %d: u %g vs %Lg, v %g vs %Lg, det %Lg", i, uu, u, vv, v, det);
            checked++;
        } else if (u < -1e-6 || v < -1e-6 || u + v > 1 + 1e-6 || t < -1e-6) {
            HOT_ASSERT(!hit, "ray %d hit outside", i);
        }
        /* the same triangle and ray scaled (issue 22: in the float build
         * the test over- and underflowed at 1e13 and 1e-18); the direction
         * as it was, so t scales too */
        hs = kd_triangle(mx_scale3(a, sc), mx_scale3(b, sc), mx_scale3(c, sc), mx_scale3(o, sc),
                         d, 1e-9 * sc, HUGE_VAL, &tt, &uu, &vv);
        if (u > 1e-6 && v > 1e-6 && u + v < 1 - 1e-6 && t > 1e-6 && fabsl(det) > 1e-6) {
            HOT_ASSERT(hs, "ray %d x %g missed", i, sc);
            HOT_ASSERT(fabsl(tt / sc - t) <= KD_EPS * (1 + fabsl(t)) &&
                           fabsl(uu - u) < KD_EPS / fminl(fabsl(det), 1) &&
                           fabsl(vv - v) < KD_EPS / fminl(fabsl(det), 1),
                       "ray %d x %g: t %.17g vs %.17Lg, u %g vs %Lg, v %g vs %Lg", i, sc, tt / sc,
                       t, uu, u, vv, v);
        } else if (u < -1e-6 || v < -1e-6 || u + v > 1 + 1e-6 || t < -1e-6) {
            HOT_ASSERT(!hs, "ray %d x %g hit outside", i, sc);
        }
    }
    ck_assert_int_gt(checked, n / 5);
}
END_TEST

/* a closed mesh: an octahedron subdivided `levels` times, vertices on the
 * unit sphere, shared by index (so neighbours share exact coordinates) */
static uint32_t sphere_mesh(int levels, mx_vec3 **vout, uint32_t (**tout)[3])
{
    static const double ov[6][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                    {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
    static const uint32_t of[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                      {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
    uint32_t nt = 8, nv = 6, l, i;
    uint32_t cap = 8u << (2 * levels);
    mx_vec3 *v = malloc(sizeof *v * (cap * 3 + 6));
    uint32_t(*t)[3] = malloc(sizeof *t * cap);
    for (i = 0; i < 6; i++)
        v[i] = mx_v3(ov[i][0], ov[i][1], ov[i][2]);
    memcpy(t, of, sizeof of);
    for (l = 0; l < (uint32_t)levels; l++) {
        uint32_t(*n)[3] = malloc(sizeof *n * nt * 4), k = 0;
        /* midpoints shared through a small search over new vertices */
        for (i = 0; i < nt; i++) {
            uint32_t m[3], j;
            for (j = 0; j < 3; j++) {
                uint32_t a = t[i][j], b = t[i][(j + 1) % 3], q;
                mx_vec3 mp = mx_norm(mx_scale3(mx_add(v[a], v[b]), 0.5));
                for (q = 6; q < nv; q++)
                    if (v[q].x == mp.x && v[q].y == mp.y && v[q].z == mp.z)
                        break;
                if (q == nv)
                    v[nv++] = mp;
                m[j] = q;
            }
            n[k][0] = t[i][0];
            n[k][1] = m[0];
            n[k][2] = m[2];
            k++;
            n[k][0] = m[0];
            n[k][1] = t[i][1];
            n[k][2] = m[1];
            k++;
            n[k][0] = m[2];
            n[k][1] = m[1];
            n[k][2] = t[i][2];
            k++;
            n[k][0] = m[0];
            n[k][1] = m[1];
            n[k][2] = m[2];
            k++;
        }
        free(t);
        t = n;
        nt = k;
    }
    *vout = v;
    *tout = t;
    return nt;
}

/* rays from `origins` random points inside the sphere v (of radius sc),
 * each with 2000 random unit directions and 3000 rays aimed exactly at
 * its shared vertices and along its shared edges: how many miss it */
static long leaks(const acc *t, const mx_vec3 *v, const uint32_t (*tri)[3], uint32_t nt,
                  double sc, int origins, uint64_t *s, long *rays)
{
    long misses = 0;
    int i, j;
    for (i = 0; i < origins; i++) {
        mx_vec3 o = mx_scale3(rnd_dir(s), 0.9 * rnd(s) * sc);
        /* random directions (t of the sphere's size times sc) */
        for (j = 0; j < 2000; j++) {
            geom_hit h;
            misses += !acc_intersect(t, o, rnd_dir(s), 1e-12 * sc, HUGE_VAL, &h, NULL);
        }
        /* exactly at shared vertices and along shared edges (t about 1) */
        for (j = 0; j < 3000; j++) {
            geom_hit h;
            uint32_t k = (uint32_t)(rnd(s) * nt) % nt;
            mx_vec3 a = v[tri[k][j % 3]], b = v[tri[k][(j + 1) % 3]];
            mx_vec3 target = (j & 1) ? a : mx_add(a, mx_scale3(mx_sub(b, a), rnd(s)));
            misses += !acc_intersect(t, o, mx_sub(target, o), 1e-12, HUGE_VAL, &h, NULL);
        }
        *rays += 5000;
    }
    return misses;
}

START_TEST(no_leaks_from_inside_closed_meshes)
{
    mx_vec3 *v, *vs;
    uint32_t(*tri)[3], nt, nv;
    acc *t;
    err_ctx e;
    uint64_t s = 4242;
    long misses = 0, rays = 0;
    int i, j, k;
    nt = sphere_mesh(5, &v, &tri); /* 8192 triangles */
    err_init(&e, NULL, NULL);
    t = acc_build(v, (const uint32_t(*)[3])tri, nt, _i, &e);
    ck_assert_ptr_nonnull(t);
    misses += leaks(t, v, (const uint32_t(*)[3])tri, nt, 1, RAYS(200), &s, &rays);
    /* from the centre exactly: rays through every vertex and edge midpoint */
    for (i = 0; i < (int)nt; i++)
        for (j = 0; j < 3; j++) {
            geom_hit h;
            mx_vec3 a = v[tri[i][j]], b = v[tri[i][(j + 1) % 3]];
            misses += !acc_intersect(t, mx_v3(0, 0, 0), a, 1e-12, HUGE_VAL, &h, NULL);
            misses += !acc_intersect(t, mx_v3(0, 0, 0), mx_add(a, b), 1e-12, HUGE_VAL, &h, NULL);
            rays += 2;
        }
    ck_assert_msg(misses == 0, "%ld of %ld rays leaked", misses, rays);
    ck_assert_int_gt(rays, RAYS(1000000));
    acc_free(t);
    free(v);
    free(tri);
    /* the sweep (issue 22: the BVH8 lost every triangle at 1e13 and
     * 1e-18), with the sphere's vertices, the origins and the aimed
     * directions scaled; a sphere of 2048 triangles (a tree per scale:
     * the builds cost as much as the rays) */
    nt = sphere_mesh(4, &v, &tri);
    vs = malloc(sizeof *vs * (3 * (size_t)nt + 6));
    ck_assert_ptr_nonnull(vs);
    for (i = 0, nv = 0; i < (int)nt; i++) /* the vertices in use */
        for (j = 0; j < 3; j++)
            nv = tri[i][j] + 1 > nv ? tri[i][j] + 1 : nv;
    for (k = 0; k < NELEM(SPHERE_SCALES); k++) {
        double sc = SPHERE_SCALES[k];
        long m, r = 0;
        for (i = 0; i < (int)nv; i++)
            vs[i] = mx_scale3(v[i], sc);
        t = acc_build(vs, (const uint32_t(*)[3])tri, nt, _i, &e);
        m = leaks(t, vs, (const uint32_t(*)[3])tri, nt, sc, RAYS(6), &s, &r);
        ck_assert_msg(m == 0, "x %g: %ld of %ld rays leaked", sc, m, r);
        acc_free(t);
    }
    free(vs);
    free(v);
    free(tri);
}
END_TEST

/* the square -1..1 (x, z) at y = 5 as two triangles sharing a diagonal */
static acc *wall(int kb)
{
    static const uint32_t tri[2][3] = {{0, 1, 2}, {0, 2, 3}};
    mx_vec3 v[4];
    err_ctx e;
    v[0] = mx_v3(-1, 5, -1);
    v[1] = mx_v3(1, 5, -1);
    v[2] = mx_v3(1, 5, 1);
    v[3] = mx_v3(-1, 5, 1);
    err_init(&e, NULL, NULL);
    return acc_build(v, tri, 2, kb, &e);
}

/* Moller & Trumbore (1997) in kd_real, the test the thesis used: edges
 * are not shared exactly, so a ray along a shared edge may miss both */
static int moller(const mx_vec3 *p, mx_vec3 o, mx_vec3 d)
{
    kd_real e1[3], e2[3], pv[3], tv[3], qv[3], det, u, v;
    e1[0] = (kd_real)p[1].x - (kd_real)p[0].x;
    e1[1] = (kd_real)p[1].y - (kd_real)p[0].y;
    e1[2] = (kd_real)p[1].z - (kd_real)p[0].z;
    e2[0] = (kd_real)p[2].x - (kd_real)p[0].x;
    e2[1] = (kd_real)p[2].y - (kd_real)p[0].y;
    e2[2] = (kd_real)p[2].z - (kd_real)p[0].z;
    pv[0] = (kd_real)d.y * e2[2] - (kd_real)d.z * e2[1];
    pv[1] = (kd_real)d.z * e2[0] - (kd_real)d.x * e2[2];
    pv[2] = (kd_real)d.x * e2[1] - (kd_real)d.y * e2[0];
    det = e1[0] * pv[0] + e1[1] * pv[1] + e1[2] * pv[2];
    if (det == 0)
        return 0;
    tv[0] = (kd_real)o.x - (kd_real)p[0].x;
    tv[1] = (kd_real)o.y - (kd_real)p[0].y;
    tv[2] = (kd_real)o.z - (kd_real)p[0].z;
    u = (tv[0] * pv[0] + tv[1] * pv[1] + tv[2] * pv[2]) / det;
    if (u < 0 || u > 1)
        return 0;
    qv[0] = tv[1] * e1[2] - tv[2] * e1[1];
    qv[1] = tv[2] * e1[0] - tv[0] * e1[2];
    qv[2] = tv[0] * e1[1] - tv[1] * e1[0];
    v = ((kd_real)d.x * qv[0] + (kd_real)d.y * qv[1] + (kd_real)d.z * qv[2]) / det;
    return v >= 0 && u + v <= 1;
}

START_TEST(perpendicular_wall_of_two_triangles)
{
    /* thesis sec. 1.9 / Fig. 1.12: the camera looks exactly perpendicular
     * at a square of two triangles; rays along the shared diagonal must
     * hit, in every one of 1024 x 1024 pixels (512 x 512 under ASan) */
    acc *t = wall(_i);
    long misses = 0, moller_misses = 0;
    const int side = SIDE(1024);
    int x, y, k;
    mx_vec3 sq[2][3];
    sq[0][0] = mx_v3(-1, 5, -1);
    sq[0][1] = mx_v3(1, 5, -1);
    sq[0][2] = sq[1][1] = mx_v3(1, 5, 1);
    sq[1][0] = sq[0][0];
    sq[1][2] = mx_v3(-1, 5, 1);
    for (y = 0; y < side; y++)
        for (x = 0; x < side; x++) {
            geom_hit h;
            double px = -1 + (x + 0.5) / (side / 2), pz = -1 + (y + 0.5) / (side / 2);
            /* every pixel, plus the diagonal itself */
            misses += !acc_intersect(t, mx_v3(px * 0.999, 0, pz * 0.999), mx_v3(0, 1, 0), 1e-12,
                                     HUGE_VAL, &h, NULL);
            misses += !acc_intersect(t, mx_v3(px * 0.999, 0, px * 0.999), mx_v3(0, 1, 0), 1e-12,
                                     HUGE_VAL, &h, NULL);
            /* the same diagonal rays through the thesis' test, for contrast */
            for (k = 0; k < 2; k++) {
                mx_vec3 o = mx_v3(px * 0.999, 0, (k ? px : pz) * 0.999);
                moller_misses += !moller(sq[0], o, mx_v3(0, 1, 0)) &&
                                 !moller(sq[1], o, mx_v3(0, 1, 0));
            }
        }
    printf("perpendicular wall (%s, %s): watertight test %ld, Moller-Trumbore %ld of %d rays "
           "missed\n",
           acc_name(_i), sizeof(kd_real) == sizeof(float) ? "float" : "double", misses,
           moller_misses, 2 * side * side);
    ck_assert_msg(misses == 0, "%ld pixels leaked", misses);
    acc_free(t);
}
END_TEST

START_TEST(perpendicular_wall_turned)
{
    /* the same worst case in general position, as a real camera sees it:
     * the wall turned by a few arbitrary rotations (so its corners are not
     * round numbers), a pinhole camera at the origin looking exactly along
     * its normal, one ray per pixel of 512 x 512 (256 x 256 under ASan)
     * and one through every point of the diagonal between them */
    static const uint32_t tri[2][3] = {{0, 1, 2}, {0, 2, 3}};
    const int side = SIDE(512);
    int r, x, y;
    long misses = 0, moller_misses = 0, rays = 0;
    for (r = 0; r < 8; r++) {
        mx_mat4 m = mx_from_quat(
            mx_qaxis_angle(mx_v3(1 + r, 2 - r, 0.5 * r + 0.3), 0.37 + 0.71 * r));
        mx_vec3 n = mx_dir(m, mx_v3(0, 1, 0)), e1 = mx_dir(m, mx_v3(1, 0, 0)),
                e2 = mx_dir(m, mx_v3(0, 0, 1)), c = mx_scale3(n, 5 + r), v[4], sq[2][3];
        err_ctx e;
        acc *t;
        v[0] = mx_sub(c, mx_add(e1, e2));
        v[1] = mx_add(c, mx_sub(e1, e2));
        v[2] = mx_add(c, mx_add(e1, e2));
        v[3] = mx_sub(c, mx_sub(e1, e2));
        sq[0][0] = sq[1][0] = v[0];
        sq[0][1] = v[1];
        sq[0][2] = sq[1][1] = v[2];
        sq[1][2] = v[3];
        err_init(&e, NULL, NULL);
        t = acc_build(v, tri, 2, _i, &e);
        for (y = 0; y < side; y++)
            for (x = 0; x < side; x++) {
                double a = 0.999 * (-1 + (x + 0.5) / (side / 2)),
                       b = 0.999 * (-1 + (y + 0.5) / (side / 2));
                mx_vec3 d[2];
                int k;
                geom_hit h;
                d[0] = mx_add(c, mx_add(mx_scale3(e1, a), mx_scale3(e2, b)));
                d[1] = mx_add(c, mx_add(mx_scale3(e1, a), mx_scale3(e2, a)));
                for (k = 0; k < 2; k++) {
                    misses += !acc_intersect(t, mx_v3(0, 0, 0), d[k], 1e-12, HUGE_VAL, &h, NULL);
                    moller_misses += !moller(sq[0], mx_v3(0, 0, 0), d[k]) &&
                                     !moller(sq[1], mx_v3(0, 0, 0), d[k]);
                    rays++;
                }
            }
        acc_free(t);
    }
    printf("perpendicular wall turned (%s, %s): watertight test %ld, Moller-Trumbore %ld of %ld "
           "rays missed\n",
           acc_name(_i), sizeof(kd_real) == sizeof(float) ? "float" : "double", misses,
           moller_misses, rays);
    ck_assert_msg(misses == 0, "%ld of %ld rays leaked", misses, rays);
}
END_TEST

START_TEST(degenerate_and_empty)
{
    mx_vec3 v[3];
    static const uint32_t tri[1][3] = {{0, 1, 2}};
    acc *t;
    err_ctx e;
    geom_hit h;
    v[0] = v[1] = v[2] = mx_v3(1, 2, 3);
    err_init(&e, NULL, NULL);
    t = acc_build(v, tri, 1, _i, &e);
    ck_assert(!acc_intersect(t, mx_v3(0, 0, 0), mx_v3(1, 2, 3), 0, HUGE_VAL, &h, NULL));
    acc_free(t);
    t = acc_build(v, tri, 0, _i, &e);
    ck_assert(!acc_intersect(t, mx_v3(0, 0, 0), mx_v3(1, 2, 3), 0, HUGE_VAL, &h, NULL));
    acc_free(t);
}
END_TEST

START_TEST(grazing_rays)
{
    /* A 2 x 2 square of two triangles in the plane y = 5.  Rays in its
     * plane (exactly grazing) must not report a hit with a NaN or a
     * distance off the square; rays that graze it at angles from 1e-1 down
     * to 1e-15 radians towards its centre must hit it at the right distance,
     * never at NaN; and rays along its edges (shared and outer) from
     * inside the plane are tested for the same. */
    acc *t = wall(_i);
    int i, k;
    for (i = 0; i < 200; i++) {
        double a = 2 * 3.14159265358979 * i / 200;
        geom_hit h;
        mx_vec3 o = mx_v3(3 * cos(a), 5, 3 * sin(a)), d = mx_norm(mx_sub(mx_v3(0, 5, 0), o));
        if (acc_intersect(t, o, d, 0, HUGE_VAL, &h, NULL))
            ck_assert_msg(isfinite(h.t) && h.t >= 0 && h.t < 10, "in-plane ray %d: t = %g", i,
                          h.t);
    }
    for (k = 1; k <= GRAZE_MAX; k++) {
        double ang = pow(10.0, -k);
        for (i = 0; i < 64; i++) {
            double a = 2 * 3.14159265358979 * i / 64, dist = 3;
            geom_hit h;
            /* start dist away in the plane, tilted by ang so as to meet y = 5 at the centre */
            mx_vec3 o = mx_v3(dist * cos(a), 5 + dist * tan(ang), dist * sin(a));
            mx_vec3 d = mx_norm(mx_sub(mx_v3(0, 5, 0), o));
            int hit = acc_intersect(t, o, d, 0, HUGE_VAL, &h, NULL);
            ck_assert_msg(hit, "graze %g rad, azimuth %d: missed", ang, i);
            ck_assert_msg(isfinite(h.t) && fabs(h.t - mx_len(mx_sub(mx_v3(0, 5, 0), o))) <
                                               1e-6 * dist + GRAZE_TOL(ang),
                          "graze %g rad, azimuth %d: t = %.17g, want %.17g", ang, i, h.t,
                          mx_len(mx_sub(mx_v3(0, 5, 0), o)));
        }
    }
    acc_free(t);
}
END_TEST

static int box_in(geom_box in, geom_box out)
{
    return in.lo.x >= out.lo.x && in.lo.y >= out.lo.y && in.lo.z >= out.lo.z &&
           in.hi.x <= out.hi.x && in.hi.y <= out.hi.y && in.hi.z <= out.hi.z;
}

/* bvh8_refit: a tree built over a soup and refitted to the soup with half
 * its triangles moved answers every ray as a tree built over the moved
 * soup does (the same hit, distance and triangle: the soup shares no
 * edges, so no two triangles tie); refitted back, as the first build did;
 * the measure without writing is the measure written; a refit to another
 * count is refused.  Shadow rays cast together from one origin
 * (bvh8_occluded_n, a zero direction among them) answer as each alone */
START_TEST(bvh8_refit_same_hits)
{
    uint64_t s = 4242;
    uint32_t n = 3000, i;
    int r, j, rays = RAYS(20000), hits = 0;
    mx_vec3 *v0 = malloc(sizeof *v0 * 3 * n), *v1 = malloc(sizeof *v1 * 3 * n);
    uint32_t(*tri)[3] = malloc(sizeof *tri * n);
    err_ctx e;
    bvh8_tree *a, *b, *c;
    double sah_dry, sah;
    err_init(&e, NULL, NULL);
    for (i = 0; i < n; i++) {
        mx_vec3 ctr = mx_v3(rnd(&s) * 10, rnd(&s) * 10, rnd(&s) * 3);
        for (j = 0; j < 3; j++) {
            v0[3 * i + j] = mx_add(ctr, mx_scale3(rnd_dir(&s), rnd(&s) * 0.5));
            v1[3 * i + j] = i < n / 2 ? mx_add(v0[3 * i + j], mx_v3(3, -1, 1)) : v0[3 * i + j];
            tri[i][j] = 3 * i + (uint32_t)j;
        }
    }
    a = bvh8_new(n, &e);
    b = bvh8_new(n, &e);
    c = bvh8_new(n, &e);
    ck_assert(a && b && c);
    bvh8_build(a, v0, (const uint32_t(*)[3])tri, NULL, n);
    bvh8_build(c, v0, (const uint32_t(*)[3])tri, NULL, n);
    bvh8_build(b, v1, (const uint32_t(*)[3])tri, NULL, n);
    ck_assert(bvh8_refit(a, v1, (const uint32_t(*)[3])tri, n - 1, 1) == -1);
    sah_dry = bvh8_refit(c, v1, (const uint32_t(*)[3])tri, n, 0);
    sah = bvh8_refit(a, v1, (const uint32_t(*)[3])tri, n, 1);
    ck_assert_msg(sah == sah_dry && sah > 0, "refit's measure %g, without writing %g", sah,
                  sah_dry);
    for (j = 0; j < 2; j++) {
        const bvh8_tree *fresh = j ? c : b;
        if (j) /* back where it was built: as the build over v0 (c, refitted by nothing) */
            bvh8_refit(a, v0, (const uint32_t(*)[3])tri, n, 1);
        for (r = 0; r < rays; r++) {
            mx_vec3 o = mx_v3(rnd(&s) * 16 - 3, rnd(&s) * 14 - 2, rnd(&s) * 6 - 1.5),
                    d = rnd_dir(&s);
            geom_hit ha, hb;
            int ka = bvh8_intersect(a, o, d, 0, HUGE_VAL, &ha, NULL),
                kb = bvh8_intersect(fresh, o, d, 0, HUGE_VAL, &hb, NULL);
            HOT_ASSERT(ka == kb && (!ka || (ha.t == hb.t && ha.tri == hb.tri)),
                       "%s, ray %d: refitted %d (t %.17g, tri %u), built %d (t %.17g, tri %u)",
                       j ? "back" : "moved", r, ka, ka ? ha.t : 0, ka ? ha.tri : 0, kb,
                       kb ? hb.t : 0, kb ? hb.tri : 0);
            HOT_ASSERT(bvh8_occluded(a, o, d, 0, 2, NULL) ==
                           bvh8_occluded(fresh, o, d, 0, 2, NULL),
                       "%s, ray %d: occluded differs", j ? "back" : "moved", r);
            { /* shadow rays from one origin together: each as alone */
                mx_vec3 ds[5];
                int q, bn[5], bs[5], nb;
                ds[0] = d;
                for (q = 1; q < 5; q++)
                    ds[q] = mx_scale3(rnd_dir(&s), q == 4 ? 0 : 1 + 3 * rnd(&s));
                nb = bvh8_occluded_n(a, o, ds, 5, 0, 1, bn, NULL);
                bvh8_occluded_n_scalar(a, o, ds, 5, 0, 1, bs, NULL);
                for (q = 0; q < 5; q++) {
                    HOT_ASSERT(
                        bn[q] == bvh8_occluded(a, o, ds[q], 0, 1, NULL) && bn[q] == bs[q],
                        "ray %d, direction %d of 5 from one origin: %d, alone %d, scalar %d", r,
                        q, bn[q], bvh8_occluded(a, o, ds[q], 0, 1, NULL), bs[q]);
                    nb -= bn[q];
                }
                HOT_ASSERT(nb == 0, "ray %d: bvh8_occluded_n's count is off by %d", r, nb);
            }
            hits += ka;
        }
    }
    ck_assert_msg(hits > rays / 4, "too few hits (%d of %d) to mean anything", hits, 2 * rays);
    bvh8_free(a);
    bvh8_free(b);
    bvh8_free(c);
    free(v0);
    free(v1);
    free(tri);
}
END_TEST

/* the top level's BVH: every item in exactly one leaf, every box inside
 * its parent's, for sizes 1 to 300 and boxes that coincide */
START_TEST(bvh_invariants)
{
    uint64_t s = 5;
    uint32_t n;
    for (n = 1; n <= 300; n += n < 10 ? 1 : 37) {
        geom_box *b = malloc(sizeof *b * n);
        uint32_t *items = malloc(sizeof *items * n), *seen = calloc(n, sizeof *seen), i, k;
        bvh_tree t;
        ck_assert_int_eq(bvh_alloc(&t, n), 0);
        for (i = 0; i < n; i++) {
            mx_vec3 c = i % 7 == 0 ? mx_v3(1, 1, 1) : mx_v3(rnd(&s) * 10, rnd(&s) * 10, rnd(&s));
            b[i].lo = mx_sub(c, mx_v3(rnd(&s), rnd(&s), rnd(&s)));
            b[i].hi = mx_add(c, mx_v3(rnd(&s), rnd(&s), rnd(&s)));
            items[i] = n - 1 - i;
        }
        bvh_build(&t, b, items, n);
        ck_assert_uint_le(t.nnodes, 2 * n - 1);
        for (k = 0; k < t.nnodes; k++) {
            const bvh_node *nd = &t.nodes[k];
            if (nd->n) {
                ck_assert_uint_le(nd->n, BVH_LEAF);
                for (i = 0; i < nd->n; i++) {
                    seen[t.idx[nd->a + i]]++;
                    ck_assert(box_in(b[t.idx[nd->a + i]], nd->box));
                }
            } else {
                ck_assert_uint_lt(nd->a + 1, t.nnodes);
                ck_assert(box_in(t.nodes[nd->a].box, nd->box));
                ck_assert(box_in(t.nodes[nd->a + 1].box, nd->box));
            }
        }
        for (i = 0; i < n; i++)
            ck_assert_msg(seen[i] == 1, "n %u: item %u in %u leaves", n, i, seen[i]);
        bvh_free(&t);
        free(b);
        free(items);
        free(seen);
    }
}
END_TEST

Suite *suite_kd(void)
{
    Suite *s = suite_create("kd");
    TCase *t = tcase_create("kd");
    tcase_set_timeout(t, 300);
    tcase_add_loop_test(t, random_soup_vs_brute_force, 0,
                        ACC_N); /* kd-trees of both builders, BVH8 */
    tcase_add_loop_test(t, real_scenes_vs_brute_force, 0,
                        ACC_N); /* kd-trees of both builders, BVH8 */
    tcase_add_test(t, triangle_vs_moller_trumbore);
    tcase_add_loop_test(t, no_leaks_from_inside_closed_meshes, 0,
                        ACC_N); /* kd-trees of both builders, BVH8 */
    tcase_add_loop_test(t, perpendicular_wall_of_two_triangles, 0,
                        ACC_N); /* kd-trees of both builders, BVH8 */
    tcase_add_loop_test(t, perpendicular_wall_turned, 0,
                        ACC_N);                             /* kd-trees of both builders, BVH8 */
    tcase_add_loop_test(t, degenerate_and_empty, 0, ACC_N); /* kd-trees of both builders, BVH8 */
    tcase_add_loop_test(t, grazing_rays, 0, ACC_N);         /* kd-trees of both builders, BVH8 */
    tcase_add_test(t, bvh_invariants);
    tcase_add_test(t, bvh8_refit_same_hits);
    suite_add_tcase(s, t);
    return s;
}
