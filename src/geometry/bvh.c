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
    if (!t->nodes || !t->idx) {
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
    memset(t, 0, sizeof *t);
}

static double centre(const kd_box *b, int axis)
{
    return axis == 0 ? b->lo.x + b->hi.x : axis == 1 ? b->lo.y + b->hi.y : b->lo.z + b->hi.z;
}

static kd_box join(kd_box a, kd_box b)
{
    kd_box r;
    r.lo = mx_v3(fmin(a.lo.x, b.lo.x), fmin(a.lo.y, b.lo.y), fmin(a.lo.z, b.lo.z));
    r.hi = mx_v3(fmax(a.hi.x, b.hi.x), fmax(a.hi.y, b.hi.y), fmax(a.hi.z, b.hi.z));
    return r;
}

/* quickselect with a three-way partition (Dijkstra's Dutch flag), so that
 * boxes sharing a centre (instances in one place) cost no more than
 * others: idx[lo..hi) reordered so that idx[k] has the k-th centre on axis,
 * none after it smaller, none before it larger */
static void select_k(uint32_t *idx, uint32_t lo, uint32_t hi, uint32_t k, const kd_box *boxes,
                     int axis)
{
    while (hi - lo > 1) {
        double pv = centre(&boxes[idx[lo + (hi - lo) / 2]], axis);
        long lt = lo, gt = (long)hi - 1, i = lo;
        uint32_t s;
        while (i <= gt) {
            double c = centre(&boxes[idx[i]], axis);
            if (c < pv) {
                s = idx[lt], idx[lt] = idx[i], idx[i] = s;
                lt++, i++;
            } else if (c > pv) {
                s = idx[gt], idx[gt] = idx[i], idx[i] = s;
                gt--;
            } else {
                i++;
            }
        }
        /* [lo, lt) below the pivot, [lt, gt] equal to it, (gt, hi) above */
        if ((long)k < lt)
            hi = (uint32_t)lt;
        else if ((long)k > gt)
            lo = (uint32_t)(gt + 1);
        else
            return;
    }
}

static void build(bvh_tree *t, uint32_t node, uint32_t lo, uint32_t hi, const kd_box *boxes)
{
    bvh_node *nd = &t->nodes[node];
    kd_box b = boxes[t->idx[lo]], c;
    uint32_t i, mid;
    int axis;
    double ex, ey, ez;
    c.lo = c.hi = mx_v3(centre(&b, 0), centre(&b, 1), centre(&b, 2));
    for (i = lo; i < hi; i++) {
        const kd_box *x = &boxes[t->idx[i]];
        kd_box p;
        b = join(b, *x);
        p.lo = p.hi = mx_v3(centre(x, 0), centre(x, 1), centre(x, 2));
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
    select_k(t->idx, lo, hi, mid, boxes, axis);
    nd->n = 0;
    nd->a = t->nnodes;
    t->nnodes += 2;
    build(t, nd->a, lo, mid, boxes);
    build(t, t->nodes[node].a + 1, mid, hi, boxes);
}

void bvh_build(bvh_tree *t, const kd_box *boxes, const uint32_t *items, uint32_t n)
{
    t->nnodes = 0;
    if (!n)
        return;
    memcpy(t->idx, items, sizeof *items * n);
    t->nnodes = 1;
    build(t, 0, 0, n, boxes);
}
