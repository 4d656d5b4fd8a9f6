/* Median-split BVH over a frame's object boxes (a handful to thousands of
 * objects: the split quality matters far less than the objects' own
 * kd-trees, which the SAH builds). */
#include "bvh.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int bvh_alloc(bvh_tree *t, uint32_t n)
{
    memset(t, 0, sizeof *t);
    t->nodes = malloc(sizeof *t->nodes * (2 * (size_t)n + 1));
    t->idx = malloc(sizeof *t->idx * ((size_t)n + 1));
    t->cen = malloc(sizeof *t->cen * ((size_t)n + 1));
    if (!t->nodes || !t->idx || !t->cen) {
        bvh_free(t);
        return -1;
    }
    t->cap = n;
    return 0;
}

void bvh_free(bvh_tree *t)
{
    free(t->nodes);
    free(t->idx);
    free(t->cen);
    memset(t, 0, sizeof *t);
}

static geom_box join(geom_box a, geom_box b)
{
    geom_box r;
    r.lo = mx_v3(fmin(a.lo.x, b.lo.x), fmin(a.lo.y, b.lo.y), fmin(a.lo.z, b.lo.z));
    r.hi = mx_v3(fmax(a.hi.x, b.hi.x), fmax(a.hi.y, b.hi.y), fmax(a.hi.z, b.hi.z));
    return r;
}

static void build(bvh_tree *t, uint32_t node, uint32_t lo, uint32_t hi, const geom_box *boxes)
{
    bvh_node *nd = &t->nodes[node];
    const double(*cen)[3] = (const double(*)[3])t->cen;
    geom_box b = boxes[t->idx[lo]], c;
    uint32_t i, mid;
    int axis;
    double ex, ey, ez;
    const double *q = cen[t->idx[lo]];
    c.lo = c.hi = mx_v3(q[0], q[1], q[2]);
    for (i = lo; i < hi; i++) {
        geom_box p;
        q = cen[t->idx[i]];
        b = join(b, boxes[t->idx[i]]);
        p.lo = p.hi = mx_v3(q[0], q[1], q[2]);
        c = join(c, p);
    }
    nd->box = b;
    if (hi - lo <= BVH_LEAF) {
        nd->a = lo;
        nd->n = hi - lo;
        return;
    }
    ex = c.hi.x - c.lo.x;
    ey = c.hi.y - c.lo.y;
    ez = c.hi.z - c.lo.z;
    axis = ex >= ey && ex >= ez ? 0 : ey >= ez ? 1 : 2;
    mid = lo + (hi - lo) / 2;
    geom_select(t->idx, lo, hi, mid, cen, axis);
    nd->n = 0;
    nd->a = t->nnodes;
    t->nnodes += 2;
    build(t, nd->a, lo, mid, boxes);
    build(t, t->nodes[node].a + 1, mid, hi, boxes);
}

void bvh_build(bvh_tree *t, const geom_box *boxes, const uint32_t *items, uint32_t n)
{
    uint32_t i;
    t->nnodes = 0;
    if (!n)
        return;
    memcpy(t->idx, items, sizeof *items * n);
    /* the split's key, once per box: twice its centre (the sum of lo and
     * hi; a median needs no halving) */
    for (i = 0; i < n; i++) {
        const geom_box *x = &boxes[items[i]];
        t->cen[items[i]][0] = x->lo.x + x->hi.x;
        t->cen[items[i]][1] = x->lo.y + x->hi.y;
        t->cen[items[i]][2] = x->lo.z + x->hi.z;
    }
    t->nnodes = 1;
    build(t, 0, 0, n, boxes);
}
