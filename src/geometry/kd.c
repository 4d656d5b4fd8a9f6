/* kd-tree build (Algorithm 1, mid-split) and traversal (Algorithm 2 with
 * the correction of doc/thesis.md: a hit in the near child counts only if it
 * lies inside that child's cell, else the far child is searched too). */
#include "kd.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define LEAF_SIZE 4
#define STACK_MAX 64 /* > the depth limit of 48: one push per level */
#define AXIS_LEAF 3u
/* relative slack of the traversal's plane tests: a few ulps of kd_real */
#ifdef KD_FLOAT
#define TRAV_EPS 5e-7f
#else
#define TRAV_EPS 1e-12
#endif
/* geom.h's edge functions in kd_real */
#ifdef KD_FLOAT
#define KD_EDGES geom_edges_f
#else
#define KD_EDGES geom_edges
#endif

/* 16 bytes in the double build (four to a cache line), 12 in float */
typedef struct {
    kd_real split;
    uint32_t a; /* inner: first of two adjacent children; leaf: first ref */
    uint32_t n; /* (refs << 2) | axis: 0, 1, 2, or AXIS_LEAF with the leaf's ref count */
} kd_node;

#define NODE_AXIS(nd) ((nd)->n & 3u)
#define NODE_REFS(nd) ((nd)->n >> 2)
#define MAX_LEAF_REFS (1u << 30)

typedef struct {
    kd_real v[3][3];
} kd_tri;

struct kd_tree {
    kd_node *nodes;
    uint32_t nnodes, capnodes;
    uint32_t *refs;
    uint32_t nrefs, caprefs;
    uint32_t *orig; /* triangle i of tris is the caller's orig[i] (leaf order, see reorder) */
    /* the triangles and planes are the caller's coordinates times 2^sexp,
     * the power of two that brings the largest coordinate into [0.5, 1):
     * the triangle test's products (of degree up to 3 in lengths) then
     * neither overflow nor underflow in float whatever the scene's size,
     * and a power of two changes no rounding, so that a tree of an
     * ordinary scene answers as unscaled */
    kd_tri *tris;
    int sexp;
    uint32_t ntris;
    geom_box box; /* in the caller's coordinates */
    int max_depth;
    kd_stats stats;
};

static void to_real(mx_vec3 p, double scale, kd_real r[3])
{
    r[0] = (kd_real)(p.x * scale);
    r[1] = (kd_real)(p.y * scale);
    r[2] = (kd_real)(p.z * scale);
}

/* -e for the largest |coordinate| m = f 2^e, f in [0.5, 1): the exponent
 * of the scale; 0 for m 0 (or not finite: nothing to scale) */
static int scale_exp(double m)
{
    int e = geom_exponent(m);
    return e >= -GEOM_EXP_MAX && e <= GEOM_EXP_MAX ? -e : 0;
}

static double max_abs(mx_vec3 v, double m)
{
    m = fabs(v.x) > m ? fabs(v.x) : m;
    m = fabs(v.y) > m ? fabs(v.y) : m;
    return fabs(v.z) > m ? fabs(v.z) : m;
}

/* what the ray-triangle test sees of a ray in a space scaled by 2^sexp:
 * the origin scaled, the direction by the power of two 2^(1-e) that
 * brings its largest component into [1, 2), so that its parameter is the
 * caller's times *tsc = 2^(sexp+e-1) (and *itsc its inverse), a number
 * of t's own range in float; 0 for a direction of zero, not a number or
 * infinite */
static inline int ray_to_real(mx_vec3 org, mx_vec3 dir, int sexp, kd_real o[3], kd_real d[3],
                              double *tsc, double *itsc)
{
    int e = geom_exponent(max_abs(dir, 0)), te = sexp + e - 1;
    if (!(e >= -GEOM_EXP_MAX && e <= GEOM_EXP_MAX && te >= -GEOM_EXP_MAX && te <= GEOM_EXP_MAX))
        return 0;
    *tsc = geom_pow2(te);
    *itsc = geom_pow2(-te);
    to_real(org, geom_pow2(sexp), o);
    to_real(dir, geom_pow2(1 - e), d);
    return 1;
}

/* ---- build ---------------------------------------------------------------- */

typedef struct {
    kd_tree *t;
    geom_box *tbox; /* per triangle bounds */
    uint32_t ref_budget;
    err_ctx *e;
    int failed;
} builder;

static uint32_t new_nodes(builder *b, uint32_t k)
{
    kd_tree *t = b->t;
    if (t->nnodes + k > t->capnodes) {
        uint32_t cap = t->capnodes * 2 + k + 16;
        kd_node *p = realloc(t->nodes, sizeof *p * cap);
        if (!p) {
            b->failed = 1;
            return 0;
        }
        t->nodes = p;
        t->capnodes = cap;
    }
    t->nnodes += k;
    return t->nnodes - k;
}

static void make_leaf(builder *b, uint32_t node, const uint32_t *ids, uint32_t n, int depth)
{
    kd_tree *t = b->t;
    if (t->nrefs + n > t->caprefs) {
        uint32_t cap = t->caprefs * 2 + n + 16;
        uint32_t *p = realloc(t->refs, sizeof *p * cap);
        if (!p) {
            b->failed = 1;
            return;
        }
        t->refs = p;
        t->caprefs = cap;
    }
    if (n >= MAX_LEAF_REFS) {
        b->failed = 1;
        return;
    }
    if (n)
        memcpy(t->refs + t->nrefs, ids, sizeof *ids * n);
    t->nodes[node].a = t->nrefs;
    t->nodes[node].n = (n << 2) | AXIS_LEAF;
    t->nodes[node].split = 0;
    t->nrefs += n;
    t->stats.leaves++;
    if (!n)
        t->stats.empty_leaves++;
    if (depth > t->stats.max_depth)
        t->stats.max_depth = depth;
}

/* budget: the references this subtree may make; shared among children in
 * proportion to their triangles, so that a deep first branch cannot starve
 * the rest of the tree into huge leaves */
static void build(builder *b, uint32_t node, geom_box box, uint32_t *ids, uint32_t n, int depth,
                  int stuck, double budget)
{
    kd_tree *t = b->t;
    int axis = depth % 3; /* the thesis' cycle x -> y -> z */
    double mid;
    uint32_t *left, *right, nl = 0, nr = 0, i, child;
    geom_box lb = box, rb = box;
    if (b->failed)
        return;
    if (n <= LEAF_SIZE || depth >= t->max_depth || stuck >= 3 || budget < 2.0 * n ||
        t->nrefs + 2 * n > b->ref_budget) {
        make_leaf(b, node, ids, n, depth);
        return;
    }
    /* rounded to the stored precision first: the triangles are sorted by
     * the plane that traversal will use */
    mid = (kd_real)(0.5 * (geom_axis(box.lo, axis) + geom_axis(box.hi, axis)));
    left = malloc(sizeof *left * (n + 1));
    right = malloc(sizeof *right * (n + 1));
    if (!left || !right) {
        free(left);
        free(right);
        b->failed = 1;
        return;
    }
    /* triangles straddling the plane go to both sides (Algorithm 1) */
    for (i = 0; i < n; i++) {
        const geom_box *tb = &b->tbox[ids[i]];
        if (geom_axis(tb->lo, axis) <= mid)
            left[nl++] = ids[i];
        if (geom_axis(tb->hi, axis) >= mid)
            right[nr++] = ids[i];
    }
    if (axis == 0) {
        lb.hi.x = mid;
        rb.lo.x = mid;
    } else if (axis == 1) {
        lb.hi.y = mid;
        rb.lo.y = mid;
    } else {
        lb.hi.z = mid;
        rb.lo.z = mid;
    }
    child = new_nodes(b, 2);
    if (b->failed) {
        free(left);
        free(right);
        return;
    }
    t->nodes[node].split = (kd_real)mid;
    t->nodes[node].a = child;
    t->nodes[node].n = (uint32_t)axis;
    /* no progress on this axis (every triangle on both sides): the next
     * axes may still separate them, but not forever */
    stuck = (nl == n && nr == n) ? stuck + 1 : 0;
    build(b, child, lb, left, nl, depth + 1, stuck, budget * nl / (nl + nr));
    free(left);
    build(b, child + 1, rb, right, nr, depth + 1, stuck, budget * nr / (nl + nr));
    free(right);
}


/* ---- SAH build (Wald & Havran 2006, "On building fast kd-trees for ray
 * tracing, and on doing that in O(N log N)") ---------------------------------
 * Each axis keeps its triangles' bound events sorted once, at the root; a
 * node's best plane is one sweep over its three lists, and the children's
 * lists are the parent's filtered in order, so no level sorts again.
 * Triangles are not clipped to the cells (the paper's "perfect splits"):
 * a straddling triangle keeps its whole bounds, and candidate planes
 * outside the cell are skipped. */

#define SAH_KT 15.0   /* traversal step vs. */
#define SAH_KI 20.0   /* ray-triangle test, the paper's costs */
#define SAH_EMPTY 0.8 /* bonus for cutting off empty space */

enum { EV_END = 0, EV_PLANAR = 1, EV_START = 2 }; /* order at equal positions */

typedef struct {
    double pos;
    uint32_t tri;
    uint32_t type;
} sah_event;

static int cmp_event(const void *pa, const void *pb)
{
    const sah_event *a = pa, *b = pb;
    if (a->pos != b->pos)
        return a->pos < b->pos ? -1 : 1;
    if (a->type != b->type)
        return a->type < b->type ? -1 : 1;
    return a->tri < b->tri ? -1 : a->tri > b->tri;
}

static double box_lo(geom_box b, int a)
{
    return geom_axis(b.lo, a);
}
static double box_hi(geom_box b, int a)
{
    return geom_axis(b.hi, a);
}

static void box_cut(geom_box box, int axis, double p, geom_box *l, geom_box *r)
{
    *l = *r = box;
    if (axis == 0) {
        l->hi.x = p;
        r->lo.x = p;
    } else if (axis == 1) {
        l->hi.y = p;
        r->lo.y = p;
    } else {
        l->hi.z = p;
        r->lo.z = p;
    }
}

/* SAH cost of cutting `box` at p on axis with nl, nr (and np in the plane,
 * given to the cheaper side); *planar_left says where they went */
static double sah_cost(geom_box box, int axis, double p, uint32_t nl, uint32_t nr, uint32_t np,
                       int *planar_left)
{
    geom_box l, r;
    double a = geom_box_area(box), pl, pr, cl, cr;
    box_cut(box, axis, p, &l, &r);
    if (!(a > 0))
        return HUGE_VAL;
    pl = geom_box_area(l) / a;
    pr = geom_box_area(r) / a;
    cl = SAH_KT + SAH_KI * (pl * (nl + np) + pr * nr);
    if (nl + np == 0 || nr == 0)
        cl *= SAH_EMPTY;
    cr = SAH_KT + SAH_KI * (pl * nl + pr * (nr + np));
    if (nl == 0 || nr + np == 0)
        cr *= SAH_EMPTY;
    *planar_left = cl <= cr;
    return cl <= cr ? cl : cr;
}

typedef struct {
    sah_event *ev[3];
    uint32_t n[3];
} sah_lists;

/* the sweep: best plane over the three axes, or -1 when a leaf is cheaper */
static int sah_find(geom_box box, const sah_lists *L, uint32_t ntris, double *split,
                    int *planar_left, double *cost)
{
    int axis, best = -1;
    *cost = SAH_KI * ntris; /* a leaf */
    for (axis = 0; axis < 3; axis++) {
        const sah_event *E = L->ev[axis];
        uint32_t i = 0, n = L->n[axis], nl = 0, np = 0, nr = ntris;
        double lo = box_lo(box, axis), hi = box_hi(box, axis);
        while (i < n) {
            double p = E[i].pos;
            uint32_t ends = 0, planes = 0, starts = 0;
            int pleft = 1;
            double c;
            while (i < n && E[i].pos == p && E[i].type == EV_END)
                ends++, i++;
            while (i < n && E[i].pos == p && E[i].type == EV_PLANAR)
                planes++, i++;
            while (i < n && E[i].pos == p && E[i].type == EV_START)
                starts++, i++;
            np = planes;
            nr -= planes + ends;
            if (p > lo && p < hi) {
                c = sah_cost(box, axis, p, nl, nr, np, &pleft);
                if (c < *cost) {
                    *cost = c;
                    *split = p;
                    *planar_left = pleft;
                    best = axis;
                }
            }
            nl += starts + planes;
            np = 0;
        }
    }
    return best;
}

enum { SIDE_BOTH = 0, SIDE_LEFT = 1, SIDE_RIGHT = 2 };

static void build_sah(builder *b, uint32_t node, geom_box box, sah_lists *L, uint32_t ntris,
                      unsigned char *side, int depth)
{
    kd_tree *t = b->t;
    double split = 0, cost;
    int planar_left = 1, axis, k;
    uint32_t i, child;
    sah_lists left, right;
    if (b->failed)
        return;
    axis = depth >= t->max_depth || ntris <= 1
               ? -1
               : sah_find(box, L, ntris, &split, &planar_left, &cost);
    if (axis < 0 || t->nrefs + 2 * ntris > b->ref_budget) {
        uint32_t *ids = malloc(sizeof *ids * (ntris ? ntris : 1)), m = 0;
        if (!ids) {
            b->failed = 1;
            return;
        }
        /* every triangle of the cell has a start or planar event on x */
        for (i = 0; i < L->n[0]; i++)
            if (L->ev[0][i].type != EV_END)
                ids[m++] = L->ev[0][i].tri;
        make_leaf(b, node, ids, m, depth);
        free(ids);
        return;
    }
    /* which side each triangle goes to (Wald & Havran, Algorithm 5) */
    for (i = 0; i < L->n[axis]; i++)
        side[L->ev[axis][i].tri] = SIDE_BOTH;
    for (i = 0; i < L->n[axis]; i++) {
        const sah_event *ev = &L->ev[axis][i];
        if (ev->type == EV_END && ev->pos <= split)
            side[ev->tri] = SIDE_LEFT;
        else if (ev->type == EV_START && ev->pos >= split)
            side[ev->tri] = SIDE_RIGHT;
        else if (ev->type == EV_PLANAR) {
            if (ev->pos < split || (ev->pos == split && planar_left))
                side[ev->tri] = SIDE_LEFT;
            else
                side[ev->tri] = SIDE_RIGHT;
        }
    }
    memset(&left, 0, sizeof left);
    memset(&right, 0, sizeof right);
    for (k = 0; k < 3; k++) {
        uint32_t nl = 0, nr = 0;
        left.ev[k] = malloc(sizeof *left.ev[k] * (L->n[k] ? L->n[k] : 1));
        right.ev[k] = malloc(sizeof *right.ev[k] * (L->n[k] ? L->n[k] : 1));
        if (!left.ev[k] || !right.ev[k]) {
            b->failed = 1;
            break;
        }
        /* filtering keeps the order: no sort below the root */
        for (i = 0; i < L->n[k]; i++) {
            const sah_event *ev = &L->ev[k][i];
            unsigned char sd = side[ev->tri];
            if (sd != SIDE_RIGHT)
                left.ev[k][nl++] = *ev;
            if (sd != SIDE_LEFT)
                right.ev[k][nr++] = *ev;
        }
        left.n[k] = nl;
        right.n[k] = nr;
    }
    child = b->failed ? 0 : new_nodes(b, 2);
    if (!b->failed) {
        uint32_t cl = 0, cr = 0;
        geom_box lb, rb;
        for (i = 0; i < L->n[0]; i++) /* counts, from the x events' starts */
            if (L->ev[0][i].type != EV_END) {
                unsigned char sd = side[L->ev[0][i].tri];
                cl += sd != SIDE_RIGHT;
                cr += sd != SIDE_LEFT;
            }
        t->nodes[node].split = (kd_real)split;
        t->nodes[node].a = child;
        t->nodes[node].n = (uint32_t)axis;
        box_cut(box, axis, split, &lb, &rb);
        /* the children's lists are built; the parent's can go */
        for (k = 0; k < 3; k++) {
            free(L->ev[k]);
            L->ev[k] = NULL;
        }
        build_sah(b, child, lb, &left, cl, side, depth + 1);
        build_sah(b, child + 1, rb, &right, cr, side, depth + 1);
    }
    for (k = 0; k < 3; k++) {
        free(left.ev[k]);
        free(right.ev[k]);
    }
}

/* the root's sorted event lists from the triangles' bounds */
static int sah_root(builder *b, uint32_t ntris, sah_lists *L)
{
    int k;
    uint32_t i;
    memset(L, 0, sizeof *L);
    for (k = 0; k < 3; k++) {
        uint32_t n = 0;
        L->ev[k] = malloc(sizeof *L->ev[k] * (2 * (size_t)ntris + 1));
        if (!L->ev[k])
            return -1;
        for (i = 0; i < ntris; i++) {
            double lo = box_lo(b->tbox[i], k), hi = box_hi(b->tbox[i], k);
            if (lo == hi) {
                L->ev[k][n].pos = lo;
                L->ev[k][n].tri = i;
                L->ev[k][n++].type = EV_PLANAR;
            } else {
                L->ev[k][n].pos = lo;
                L->ev[k][n].tri = i;
                L->ev[k][n++].type = EV_START;
                L->ev[k][n].pos = hi;
                L->ev[k][n].tri = i;
                L->ev[k][n++].type = EV_END;
            }
        }
        qsort(L->ev[k], n, sizeof *L->ev[k], cmp_event); /* once: O(N log N) */
        L->n[k] = n;
    }
    return 0;
}

/* the triangles renumbered in the order the leaves first reference them
 * (depth first), so that a leaf's triangles, and its neighbours', lie
 * together in memory; hits report the caller's numbers through orig */
static int reorder(kd_tree *t)
{
    uint32_t *at = malloc(sizeof *at * (t->ntris ? t->ntris : 1)), i, m = 0;
    kd_tri *nt = malloc(sizeof *nt * (t->ntris ? t->ntris : 1));
    t->orig = malloc(sizeof *t->orig * (t->ntris ? t->ntris : 1));
    if (!at || !nt || !t->orig) {
        free(at);
        free(nt);
        return -1;
    }
    for (i = 0; i < t->ntris; i++)
        at[i] = UINT32_MAX;
    for (i = 0; i < t->nrefs; i++) {
        uint32_t k = t->refs[i];
        if (at[k] == UINT32_MAX) {
            at[k] = m;
            nt[m] = t->tris[k];
            t->orig[m++] = k;
        }
        t->refs[i] = at[k];
    }
    for (i = 0; i < t->ntris; i++) /* in no leaf (none so far): kept all the same */
        if (at[i] == UINT32_MAX) {
            nt[m] = t->tris[i];
            t->orig[m++] = i;
        }
    free(t->tris);
    t->tris = nt;
    free(at);
    return 0;
}

kd_tree *kd_build(const mx_vec3 *verts, const uint32_t (*tris)[3], uint32_t ntris, kd_builder kb,
                  err_ctx *e)
{
    kd_tree *t = calloc(1, sizeof *t);
    builder b;
    uint32_t i, *ids;
    geom_box sbox; /* the bounds in the tree's scaled coordinates */
    double m = 0, scale;
    memset(&b, 0, sizeof b);
    if (!t)
        goto oom;
    t->tris = malloc(sizeof *t->tris * (ntris ? ntris : 1));
    b.tbox = malloc(sizeof *b.tbox * (ntris ? ntris : 1));
    ids = malloc(sizeof *ids * (ntris ? ntris : 1));
    if (!t->tris || !b.tbox || !ids) {
        free(b.tbox);
        free(ids);
        goto oom;
    }
    t->ntris = ntris;
    for (i = 0; i < ntris; i++)
        m = max_abs(verts[tris[i][2]], max_abs(verts[tris[i][1]], max_abs(verts[tris[i][0]], m)));
    t->sexp = scale_exp(m);
    scale = geom_pow2(t->sexp);
    sbox.lo = mx_v3(HUGE_VAL, HUGE_VAL, HUGE_VAL);
    sbox.hi = mx_v3(-HUGE_VAL, -HUGE_VAL, -HUGE_VAL);
    for (i = 0; i < ntris; i++) {
        int j;
        geom_box tb;
        to_real(verts[tris[i][0]], scale, t->tris[i].v[0]);
        tb.lo = tb.hi = mx_v3(t->tris[i].v[0][0], t->tris[i].v[0][1], t->tris[i].v[0][2]);
        for (j = 0; j < 3; j++) {
            mx_vec3 v = verts[tris[i][j]];
            to_real(v, scale, t->tris[i].v[j]);
            /* bounds of the stored (possibly rounded) vertices */
            v = mx_v3(t->tris[i].v[j][0], t->tris[i].v[j][1], t->tris[i].v[j][2]);
            tb.lo = mx_v3(fmin(tb.lo.x, v.x), fmin(tb.lo.y, v.y), fmin(tb.lo.z, v.z));
            tb.hi = mx_v3(fmax(tb.hi.x, v.x), fmax(tb.hi.y, v.y), fmax(tb.hi.z, v.z));
        }
        b.tbox[i] = tb;
        sbox.lo = mx_v3(fmin(sbox.lo.x, tb.lo.x), fmin(sbox.lo.y, tb.lo.y),
                        fmin(sbox.lo.z, tb.lo.z));
        sbox.hi = mx_v3(fmax(sbox.hi.x, tb.hi.x), fmax(sbox.hi.y, tb.hi.y),
                        fmax(sbox.hi.z, tb.hi.z));
        ids[i] = i;
    }
    if (!ntris)
        sbox.lo = sbox.hi = mx_v3(0, 0, 0);
    /* the caller's units (exactly: a power of two) */
    t->box.lo = mx_scale3(sbox.lo, geom_pow2(-t->sexp));
    t->box.hi = mx_scale3(sbox.hi, geom_pow2(-t->sexp));
    /* depth limit as in pbrt: 8 + 1.3 log2 N */
    t->max_depth = (int)(8 + 1.3 * log2((double)(ntris ? ntris : 1)));
    if (t->max_depth > 48)
        t->max_depth = 48;
    b.t = t;
    b.e = e;
    b.ref_budget = ntris > 400000000u ? 0xFFFFFFF0u : 10 * ntris + 1000000u;
    new_nodes(&b, 1);
    if (!b.failed && kb == KD_SAH) {
        sah_lists L;
        unsigned char *side = malloc(ntris ? ntris : 1);
        memset(&L, 0, sizeof L);
        if (!side || sah_root(&b, ntris, &L))
            b.failed = 1;
        else
            build_sah(&b, 0, sbox, &L, ntris, side, 0);
        for (i = 0; i < 3; i++)
            free(L.ev[i]);
        free(side);
    } else if (!b.failed) {
        build(&b, 0, sbox, ids, ntris, 0, 0, b.ref_budget);
    }
    free(ids);
    free(b.tbox);
    if (b.failed || reorder(t))
        goto oom;
    t->stats.nodes = t->nnodes;
    t->stats.refs = t->nrefs;
    return t;
oom:
    kd_free(t);
    err_record(e, "out of memory building a kd-tree of %u triangles", ntris);
    return NULL;
}

void kd_free(kd_tree *t)
{
    if (!t)
        return;
    free(t->nodes);
    free(t->refs);
    free(t->tris);
    free(t->orig);
    free(t);
}

geom_box kd_bounds(const kd_tree *t)
{
    return t->box;
}
kd_stats kd_get_stats(const kd_tree *t)
{
    return t->stats;
}

/* ---- intersection ----------------------------------------------------------- */

/* what the watertight test needs of a ray, computed once per ray rather
 * than once per triangle: the dominant axis kz, the other two in winding
 * order, and the shear constants (Woop et al., sec. 3) */
typedef struct {
    kd_real o[3];
    int kx, ky, kz;
    kd_real sx, sy, sz;
} ray_pre;

static inline int ray_prepare(const kd_real o[3], const kd_real d[3], ray_pre *r)
{
    int kx, ky, kz;
    geom_shear_axes(d[0], d[1], d[2], &kx, &ky, &kz);
    if (d[kz] == 0)
        return 0; /* a zero direction */
    r->kx = kx;
    r->ky = ky;
    r->kz = kz;
    r->sx = d[kx] / d[kz];
    r->sy = d[ky] / d[kz];
    r->sz = (kd_real)1 / d[kz];
    r->o[0] = o[0];
    r->o[1] = o[1];
    r->o[2] = o[2];
    return 1;
}

/* Woop, Benthin, Wald, "Watertight ray/triangle intersection", JCGT 2(1),
 * 2013: geom.h's edge functions of the sheared triangle, the inside test
 * on their signs, and t = T / det within (tmin, tmax).  All in kd_real, so
 * the float build computes it as the thesis did, in single precision. */
static int tri_test(const kd_real a[3], const kd_real b[3], const kd_real c[3], const ray_pre *r,
                    kd_real tmin, kd_real tmax, kd_real *t, kd_real *u, kd_real *v)
{
    kd_real U, V, W, det, az, bz, cz, T, e[3];
    KD_EDGES(a, b, c, r->o, r->kx, r->ky, r->kz, r->sx, r->sy, &U, &V, &W, e);
    if ((U < 0 || V < 0 || W < 0) && (U > 0 || V > 0 || W > 0))
        return 0;
    det = U + V + W;
    if (det == 0)
        return 0;
    az = r->sz * e[0];
    bz = r->sz * e[1];
    cz = r->sz * e[2];
    T = U * az + V * bz + W * cz;
    /* t = T / det must lie in (tmin, tmax); compared without dividing */
    if (det > 0) {
        if (!(T > tmin * det && T < tmax * det))
            return 0;
    } else {
        if (!(T < tmin * det && T > tmax * det))
            return 0;
    }
    *t = T / det;
    *u = V / det;
    *v = W / det;
    return 1;
}

int kd_triangle(mx_vec3 a, mx_vec3 b, mx_vec3 c, mx_vec3 org, mx_vec3 dir, double tmin,
                double tmax, double *t, double *u, double *v)
{
    kd_real ra[3], rb[3], rc[3], o[3], d[3], rt, ru, rv;
    ray_pre rp;
    /* scaled as a tree of this one triangle would be */
    int sexp = scale_exp(max_abs(a, max_abs(b, max_abs(c, 0))));
    double scale = geom_pow2(sexp), tsc, itsc;
    to_real(a, scale, ra);
    to_real(b, scale, rb);
    to_real(c, scale, rc);
    if (!ray_to_real(org, dir, sexp, o, d, &tsc, &itsc) || !ray_prepare(o, d, &rp) ||
        !tri_test(ra, rb, rc, &rp, (kd_real)(tmin * tsc), (kd_real)(tmax * tsc), &rt, &ru, &rv))
        return 0;
    *t = rt * itsc;
    *u = ru;
    *v = rv;
    return 1;
}

typedef struct {
    uint32_t node;
    kd_real t0, t1;
} frame;

static int traverse(const kd_tree *t, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                    geom_hit *hit, int any, long *tests)
{
    frame stack[STACK_MAX];
    int sp = 0, found = 0;
    kd_real o[3], d[3], inv[3], best, rmin, t0, t1;
    double c0, c1, tsc, itsc;
    ray_pre rp;
    int i;
    uint32_t node = 0;
    long ntests = 0;
    if (!t->ntris || !geom_box_clip(t->box, org, dir, tmin, tmax, &c0, &c1) ||
        !ray_to_real(org, dir, t->sexp, o, d, &tsc, &itsc) || !ray_prepare(o, d, &rp))
        return 0;
    /* the ray's parameters in the tree's scaled space */
    best = (kd_real)(tmax * tsc);
    rmin = (kd_real)(tmin * tsc);
    t0 = (kd_real)(c0 * tsc);
    t1 = (kd_real)(c1 * tsc);
    for (i = 0; i < 3; i++) /* plane distances by multiplication */
        inv[i] = d[i] != 0 ? (kd_real)1 / d[i] : 0;
    for (;;) {
        const kd_node *nd = &t->nodes[node];
        while (NODE_AXIS(nd) != AXIS_LEAF) {
            uint32_t ax = NODE_AXIS(nd), nearc, farc;
            kd_real ts, slack;
            int below = o[ax] < nd->split || (o[ax] == nd->split && d[ax] <= 0);
            nearc = nd->a + (below ? 0u : 1u);
            farc = nd->a + (below ? 1u : 0u);
            if (d[ax] == 0) {
                /* parallel to the plane: only the side the ray is on, or
                 * both when it lies in the plane */
                if (o[ax] == nd->split) {
                    stack[sp].node = farc;
                    stack[sp].t0 = t0;
                    stack[sp].t1 = t1;
                    sp++;
                }
                nd = &t->nodes[nearc];
                continue;
            }
            ts = (nd->split - o[ax]) * inv[ax];
            /* within a few ulps of the cell's ends both children are
             * visited: a ray aimed at a vertex where two SAH planes meet
             * crosses both at one t, and rounding must not order the two
             * crossings so that the cell holding the hit is skipped */
            slack = TRAV_EPS * t1;
            if (ts > t1 + slack || ts <= 0) {
                nd = &t->nodes[nearc];
            } else if (ts < t0 - slack) {
                nd = &t->nodes[farc];
            } else {
                /* at most one push per level: depth <= 48 < STACK_MAX */
                stack[sp].node = farc;
                stack[sp].t0 = ts - slack;
                stack[sp].t1 = t1;
                sp++;
                t1 = ts + slack < t1 ? ts + slack : t1;
                nd = &t->nodes[nearc];
            }
        }
        {
            uint32_t r, nr = NODE_REFS(nd);
            for (r = 0; r < nr; r++) {
                uint32_t k = t->refs[nd->a + r];
                const kd_tri *tr = &t->tris[k];
                kd_real th, u, v;
                ntests++;
                if (tri_test(tr->v[0], tr->v[1], tr->v[2], &rp, rmin, best, &th, &u, &v)) {
                    found = 1;
                    best = th;
                    if (any)
                        goto done;
                    hit->t = th * itsc;
                    hit->u = u;
                    hit->v = v;
                    hit->tri = t->orig[k];
                }
            }
        }
        /* a hit inside this cell ends the search; one beyond it (a
         * triangle that straddles the plane) may still be beaten */
        if (found && best <= t1)
            goto done;
        do {
            if (sp == 0)
                goto done;
            sp--;
            node = stack[sp].node;
            t0 = stack[sp].t0;
            t1 = stack[sp].t1;
        } while (t0 > best);
    }
done:
    if (tests)
        *tests += ntests;
    return found;
}

int kd_intersect(const kd_tree *t, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                 geom_hit *hit, long *tests)
{
    return traverse(t, org, dir, tmin, tmax, hit, 0, tests);
}

int kd_occluded(const kd_tree *t, mx_vec3 org, mx_vec3 dir, double tmin, double tmax, long *tests)
{
    geom_hit h;
    return traverse(t, org, dir, tmin, tmax, &h, 1, tests);
}
