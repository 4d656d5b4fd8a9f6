/* Photon map storage, balancing and nearest-neighbour search after Jensen,
 * "Realistic Image Synthesis Using Photon Mapping" (2001), ch. 6, which the
 * thesis follows (sec. 3.1.5). */
#include "pm.h"

#include "arr.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846

void pm_init(pm_map *m)
{
    int i;
    memset(m, 0, sizeof *m);
    for (i = 0; i < 256; i++) {
        /* the centre of each of the 256 bins */
        double t = (i + 0.5) * (PI / 256), p = (i + 0.5) * (2 * PI / 256);
        m->cos_theta[i] = cos(t);
        m->sin_theta[i] = sin(t);
        m->cos_phi[i] = cos(p);
        m->sin_phi[i] = sin(p);
    }
    m->lo[0] = m->lo[1] = m->lo[2] = HUGE_VALF;
    m->hi[0] = m->hi[1] = m->hi[2] = -HUGE_VALF;
}

void pm_release(pm_map *m)
{
    free(m->ph);
    free(m->axis);
    m->ph = NULL;
    m->axis = NULL;
    m->n = m->cap = 0;
}

static void compress(const double d[3], unsigned char *theta, unsigned char *phi)
{
    double t = acos(fmax(-1.0, fmin(1.0, d[2]))) * (256 / PI);
    double p = atan2(d[1], d[0]);
    if (p < 0)
        p += 2 * PI;
    p *= 256 / (2 * PI);
    *theta = (unsigned char)(t >= 255 ? 255 : t);
    *phi = (unsigned char)((int)p & 255);
}

/* the map's records as slots 0..need-1 (slot 0 stays free for the
 * 1-based heap), exactly (pm_reserve) or by doubling from 1024 (pm_store);
 * -1 when out of memory or the records overflow a size_t */
static int grow(pm_map *m, size_t need, int doubling)
{
    pm_photon *np = doubling ? arr_grow(m->ph, need, &m->cap, sizeof *np, 1024)
                             : arr_reserve(m->ph, need, &m->cap, sizeof *np);
    if (!np)
        return -1;
    m->ph = np;
    return 0;
}

int pm_reserve(pm_map *m, size_t n)
{
    return n >= SIZE_MAX ? -1 : grow(m, n + 1, 0);
}

void pm_record(const double pos[3], const double power[3], const double dir[3],
               const double nrm[3], pm_photon *p)
{
    int i;
    for (i = 0; i < 3; i++) {
        p->pos[i] = (float)pos[i];
        p->power[i] = (float)power[i];
    }
    compress(dir, &p->theta, &p->phi);
    compress(nrm, &p->ntheta, &p->nphi);
}

int pm_store_record(pm_map *m, const pm_photon *rec)
{
    pm_photon *p;
    int i;
    if (m->n + 1 >= SIZE_MAX || grow(m, m->n + 2, 1))
        return -1;
    p = &m->ph[++m->n];
    *p = *rec;
    for (i = 0; i < 3; i++) {
        if (p->pos[i] < m->lo[i])
            m->lo[i] = p->pos[i];
        if (p->pos[i] > m->hi[i])
            m->hi[i] = p->pos[i];
    }
    m->balanced = 0;
    return 0;
}

int pm_store(pm_map *m, const double pos[3], const double power[3], const double dir[3],
             const double nrm[3])
{
    pm_photon rec;
    pm_record(pos, power, dir, nrm, &rec);
    return pm_store_record(m, &rec);
}

void pm_direction(const pm_map *m, const pm_photon *p, double d[3])
{
    d[0] = m->sin_theta[p->theta] * m->cos_phi[p->phi];
    d[1] = m->sin_theta[p->theta] * m->sin_phi[p->phi];
    d[2] = m->cos_theta[p->theta];
}

void pm_normal(const pm_map *m, const pm_photon *p, double n[3])
{
    n[0] = m->sin_theta[p->ntheta] * m->cos_phi[p->nphi];
    n[1] = m->sin_theta[p->ntheta] * m->sin_phi[p->nphi];
    n[2] = m->cos_theta[p->ntheta];
}

/* ---- balancing (Algorithm 5) --------------------------------------------- */

/* partial sort of a[lo..hi] (pointers) so that a[k] holds the element of
 * rank k on `axis` (Hoare's selection), in place */
static void select_k(pm_photon **a, size_t lo, size_t hi, size_t k, int axis)
{
    while (hi > lo) {
        float pivot = a[(lo + hi) / 2]->pos[axis];
        size_t i = lo, j = hi;
        for (;;) {
            while (a[i]->pos[axis] < pivot)
                i++;
            while (a[j]->pos[axis] > pivot)
                j--;
            if (i >= j)
                break;
            {
                pm_photon *t = a[i];
                a[i] = a[j];
                a[j] = t;
            }
            i++;
            j--;
        }
        if (k <= j)
            hi = j;
        else
            lo = j + 1;
    }
}

typedef struct {
    pm_photon **src;
    pm_photon *dst;
    unsigned char *axis;
    const volatile sig_atomic_t *stop;
    size_t since; /* photons placed since stop was last looked at */
    int stopped;
} balancer;

static void balance_segment(balancer *b, size_t index, size_t start, size_t end,
                            const float lo[3], const float hi[3])
{
    /* left-balanced median: the left subtree is a complete tree, so the
     * heap has no gaps (Jensen, sec. 6.3) */
    size_t n = end - start + 1, median = 1, i;
    int axis = 0;
    float l2[3], h1[3];
    /* a segment costs its size (the selection): look at stop that often */
    b->since += n;
    if (b->since >= PM_BALANCE_POLL) {
        b->since = 0;
        b->stopped |= b->stop && *b->stop;
    }
    if (b->stopped)
        return;
    while (4 * median <= n)
        median += median;
    if (3 * median <= n)
        median = median + median + start - 1;
    else
        median = end - median + 1;
    /* split along the box's largest extent (the first of equal ones: a
     * strict test against both others once picked x whenever y and z tied,
     * and a cube's photons were cut along x alone, 10x slower to search) */
    if (hi[1] - lo[1] > hi[axis] - lo[axis])
        axis = 1;
    if (hi[2] - lo[2] > hi[axis] - lo[axis])
        axis = 2;
    select_k(b->src, start, end, median, axis);
    b->dst[index] = *b->src[median];
    b->axis[index] = (unsigned char)axis;
    for (i = 0; i < 3; i++) {
        l2[i] = lo[i];
        h1[i] = hi[i];
    }
    h1[axis] = b->dst[index].pos[axis];
    l2[axis] = b->dst[index].pos[axis];
    if (median > start)
        balance_segment(b, 2 * index, start, median - 1, lo, h1);
    if (median < end)
        balance_segment(b, 2 * index + 1, median + 1, end, l2, hi);
}

int pm_balance(pm_map *m)
{
    return pm_balance_until(m, NULL);
}

int pm_balance_until(pm_map *m, const volatile sig_atomic_t *stop)
{
    balancer b;
    size_t i;
    if (m->balanced)
        return 0;
    if (m->n == 0) {
        /* no photon: nothing of a reservation is kept */
        pm_release(m);
        m->balanced = 1;
        return 0;
    }
    if (m->n >= SIZE_MAX / sizeof *b.dst) /* (n + 1) records fit in a size_t */
        return -1;
    b.src = malloc(sizeof *b.src * (m->n + 1));
    b.dst = malloc(sizeof *b.dst * (m->n + 1));
    b.axis = calloc(m->n + 1, 1);
    if (!b.src || !b.dst || !b.axis) {
        free(b.src);
        free(b.dst);
        free(b.axis);
        return -1;
    }
    b.stop = stop;
    b.since = 0;
    b.stopped = 0;
    for (i = 1; i <= m->n; i++)
        b.src[i] = &m->ph[i];
    balance_segment(&b, 1, 1, m->n, m->lo, m->hi);
    free(b.src);
    if (b.stopped) { /* the selection moved pointers only: ph is as it was */
        free(b.dst);
        free(b.axis);
        return -2;
    }
    free(m->ph);
    free(m->axis);
    m->ph = b.dst;
    m->axis = b.axis;
    m->cap = m->n + 1;
    m->balanced = 1;
    return 0;
}

/* ---- search (Algorithm 6) ------------------------------------------------- */

typedef struct {
    const pm_map *m;
    double x[3];
    const double *nrm;
    double min_cos;
    int k, count;
    double d2; /* current search radius, squared */
    pm_found *heap;
} query;

static void heap_push(query *q, const pm_photon *p, float d2)
{
    /* a max-heap on distance: the farthest photon at the root */
    pm_found *h = q->heap;
    int i;
    if (q->count < q->k) {
        i = q->count++;
        while (i > 0 && h[(i - 1) / 2].d2 < d2) {
            h[i] = h[(i - 1) / 2];
            i = (i - 1) / 2;
        }
        h[i].p = p;
        h[i].d2 = d2;
        if (q->count == q->k) /* full: the radius shrinks to the farthest */
            q->d2 = h[0].d2;
        return;
    }
    /* replace the farthest, sift down */
    i = 0;
    for (;;) {
        int c = 2 * i + 1;
        if (c >= q->count)
            break;
        if (c + 1 < q->count && h[c + 1].d2 > h[c].d2)
            c++;
        if (h[c].d2 <= d2)
            break;
        h[i] = h[c];
        i = c;
    }
    h[i].p = p;
    h[i].d2 = d2;
    q->d2 = h[0].d2;
}

/* Algorithm 6 with the incremental distance of Arya & Mount (1993): rd is
 * the squared distance from x to the cell of node p, built up one axis at
 * a time (off[] holds the per-axis offsets that make it up), so a far child
 * is skipped when its whole cell, not just its splitting plane, lies beyond
 * the current radius.  It only skips subtrees none of whose photons could
 * enter the heap, so the photons found, and the order they are found in,
 * are those of the plane test alone. */
static void locate(query *q, size_t p, double rd, double off[3])
{
    const pm_map *m = q->m;
    const pm_photon *ph = &m->ph[p];
    double d2;
    if (2 * p <= m->n) { /* a node with children (the left one at least) */
        int ax = m->axis[p];
        double dist = q->x[ax] - ph->pos[ax];
        size_t nearc = dist < 0 ? 2 * p : 2 * p + 1, farc = dist < 0 ? 2 * p + 1 : 2 * p;
        double far_rd = rd - off[ax] * off[ax] + dist * dist;
        if (nearc <= m->n)
            locate(q, nearc, rd, off);
        if (farc <= m->n && dist * dist < q->d2 && far_rd < q->d2) {
            double save = off[ax];
            off[ax] = dist;
            locate(q, farc, far_rd, off);
            off[ax] = save;
        }
    }
    {
        double dx = ph->pos[0] - q->x[0], dy = ph->pos[1] - q->x[1], dz = ph->pos[2] - q->x[2];
        d2 = dx * dx + dy * dy + dz * dz;
    }
    if (d2 < q->d2) {
        if (q->nrm) { /* only photons of this surface (sec. 3.2) */
            double n[3];
            pm_normal(m, ph, n);
            if (n[0] * q->nrm[0] + n[1] * q->nrm[1] + n[2] * q->nrm[2] < q->min_cos)
                return;
        }
        heap_push(q, ph, (float)d2);
    }
}

int pm_k(const pm_map *m, int k)
{
    if ((size_t)(k > 0 ? k : 1) > m->n)
        return m->n > 0 ? (int)m->n : 1;
    return k > 0 ? k : 1;
}

int pm_locate(const pm_map *m, const double x[3], const double *nrm, double min_cos, int k,
              double max_d2, pm_found *found, double *r2)
{
    query q;
    int i;
    *r2 = 0;
    if (!m->balanced || m->n == 0 || k <= 0)
        return 0;
    q.m = m;
    for (i = 0; i < 3; i++)
        q.x[i] = x[i];
    q.nrm = nrm;
    q.min_cos = min_cos;
    q.k = pm_k(m, k); /* the heap never holds more than the map */
    q.count = 0;
    q.d2 = max_d2;
    q.heap = found;
    {
        double off[3] = {0, 0, 0};
        locate(&q, 1, 0, off);
    }
    if (q.count)
        *r2 = found[0].d2;
    return q.count;
}

/* ---- the radiance estimate (sec. 3.2, 3.6) --------------------------------- */

double pm_kernel(int kernel, double d2, double r2)
{
    double a = 1.0 / (PI * r2);
    /* an infinite radius (squared distances are floats: photons 1.9e19
     * apart, reachable with max_search_dist up to 1e30) holds no density;
     * d2 / r2 was inf / inf, NaN */
    if (!(r2 > 0) || !(r2 < HUGE_VAL) || d2 > r2)
        return 0;
    switch (kernel) {
    case PM_KERNEL_CONE:
        return 3 * a * (1 - sqrt(d2 / r2));
    case PM_KERNEL_GAUSS:
        return 2 * a / (1 - exp(-2.0)) * exp(-2 * d2 / r2);
    case PM_KERNEL_EPANECHNIKOV:
        return 2 * a * (1 - d2 / r2);
    default:
        return a;
    }
}

int pm_irradiance(const pm_map *m, const double x[3], const double n[3], double min_cos, int k,
                  double max_d2, int kernel, pm_found *scratch, double E[3], double *var)
{
    pm_disc d = {1.0, 0};
    return pm_irradiance_part(m, x, n, min_cos, k, max_d2, kernel, &d, scratch, E, var, NULL);
}

/* the part of a kernel's weight on the unit disc beyond the chord at
 * distance a from its centre: the simple kernel's is the cap's area over
 * pi; Epanechnikov's (2/pi)(1 - d^2) integrates to (8 / 3pi) times
 * int_a^1 (1 - y^2)^(3/2) dy; the cone and Gauss kernels take
 * Epanechnikov's, which like theirs weighs the rim little */
double pm_cap_weight(int kernel, double a)
{
    double s;
    if (a >= 1)
        return 0;
    if (a < 0)
        a = 0;
    s = sqrt(1 - a * a);
    if (kernel == PM_KERNEL_SIMPLE)
        return (acos(a) - a * s) / PI;
    return 8 / (3 * PI) * (3 * PI / 16 - (a * s * s * s / 4 + 0.375 * (a * s + asin(a))));
}

/* Where the disc reaches past the edge of the photons' surface (a wall
 * meeting the floor, the box's side), the photons fill only the part
 * inside, and the estimate falls short by the kernel's weight outside it:
 * the bias that does not shrink with r^2 but with r, the largest of a
 * photon map's near walls.  The used photons' centroid (in the tangent
 * plane) points away from such an edge; when it lies beyond what their
 * scatter explains (|c|^2 above EDGE_Z2 times E|c|^2 = r^2 / 2N of a
 * full disc), edges are put where the photons end: behind the centroid (along
 * -u) and across it (along +-v, v = n x u: the other wall of a corner);
 * nothing lies beyond an edge, while a density that only slopes fills
 * the disc to its rim.  The kernel's weight on the photons' side is then
 * taken as the product of the three chords' (exact for one edge and for a
 * right-angled corner at the centre); 1: no edge found. */
/* the photons an edge needs, and the centroid's offset that tells it from
 * their scatter: |c|^2 above EDGE_Z2 times its mean for a full disc (the
 * chance that scatter alone passes is e^-EDGE_Z2) */
#define EDGE_MIN 24
#define EDGE_Z2 6.0

static double edge_weight(int kernel, const double (*o)[3], int cnt, double r2, const double n[3],
                          double *wh)
{
    double c[3] = {0, 0, 0}, c2, u[3], v[3], lo = HUGE_VAL, vlo = HUGE_VAL, vhi = -HUGE_VAL, r;
    int i, q;
    *wh = 1;
    if (cnt < EDGE_MIN)
        return 1;
    for (i = 0; i < cnt; i++)
        for (q = 0; q < 3; q++)
            c[q] += o[i][q] / cnt;
    c2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    if (!(c2 > EDGE_Z2 * r2 / (2.0 * cnt)))
        return 1;
    for (q = 0; q < 3; q++)
        u[q] = c[q] / sqrt(c2);
    v[0] = n[1] * u[2] - n[2] * u[1];
    v[1] = n[2] * u[0] - n[0] * u[2];
    v[2] = n[0] * u[1] - n[1] * u[0];
    for (i = 0; i < cnt; i++) {
        double t = o[i][0] * u[0] + o[i][1] * u[1] + o[i][2] * u[2],
               s = o[i][0] * v[0] + o[i][1] * v[1] + o[i][2] * v[2];
        lo = t < lo ? t : lo;
        vlo = s < vlo ? s : vlo;
        vhi = s > vhi ? s : vhi;
    }
    r = sqrt(r2);
    if (-lo < 0 || vhi < 0 || -vlo < 0) /* the centre outside the photons' side */
        return 1;
    {
        /* cnt photons end short of an edge by about the kept area over cnt
         * times the chord (the band no photon fell in): the edge lies that
         * much farther out than the last photon */
        double a = -lo / r, ch = sqrt(1 - (a < 1 ? a * a : 1)), h = sqrt(2.0);
        if (ch > 0)
            a += PI * (1 - pm_cap_weight(PM_KERNEL_SIMPLE, a)) / (2.0 * cnt * ch);
        /* the inner half's disc (the bias estimate's) meets the same edges
         * at sqrt 2 times the relative distance: found from all the
         * photons, not from the half's own (too few of them, EDGE_MIN,
         * as a progressive pass's disc shrinks, and the half then went
         * uncorrected while the whole was: a bias estimate at every edge
         * that grew with the passes, measured on the three boxes) */
        *wh = (1 - pm_cap_weight(kernel, a * h)) * (1 - pm_cap_weight(kernel, vhi / r * h)) *
              (1 - pm_cap_weight(kernel, -vlo / r * h));
        return (1 - pm_cap_weight(kernel, a)) * (1 - pm_cap_weight(kernel, vhi / r)) *
               (1 - pm_cap_weight(kernel, -vlo / r));
    }
}

int pm_irradiance_part(const pm_map *m, const double x[3], const double n[3], double min_cos,
                       int k, double max_d2, int kernel, const pm_disc *disc, pm_found *scratch,
                       double E[3], double *var, double Eh[3])
{
    double part = disc->part;
    int edge = disc->edge;
    double r2, (*off3)[3] = NULL, stack[256][3];
    int cnt = pm_locate(m, x, n, min_cos, k, max_d2, scratch, &r2), i, used = 0;
    E[0] = E[1] = E[2] = 0;
    if (var)
        var[0] = var[1] = var[2] = 0;
    if (Eh)
        Eh[0] = Eh[1] = Eh[2] = 0;
    if (cnt < 2)
        return 0;
    /* the disc of the estimate: the k-nearest radius, or the part of its
     * area that a progressive pass keeps (given r, the other photons lie
     * uniformly in the disc, so those within sqrt(part) r estimate the
     * same density) */
    if (part < 1)
        r2 *= part;
    /* the used photons' offsets in the tangent plane, for the edge (the
     * scratch entries' order is kept: it is their heap) */
    if (edge)
        off3 = cnt <= 256 ? stack : malloc(sizeof *off3 * (size_t)cnt);
    if (!off3)
        edge = 0;
    /* scratch[0] is the farthest: it sets r and is left out */
    for (i = 1; i < cnt; i++) {
        const pm_photon *p = scratch[i].p;
        double d[3], w, off;
        if (part < 1 && scratch[i].d2 > r2)
            continue;
        pm_direction(m, p, d);
        if (d[0] * n[0] + d[1] * n[1] + d[2] * n[2] <= 0)
            continue;
        /* the sphere flattened to a disc (Jensen 2001, sec. 7.2): a photon
         * farther than PM_SLAB r from the tangent plane lies on another
         * surface, the other side of a thin wall or a floor below */
        off = (p->pos[0] - x[0]) * n[0] + (p->pos[1] - x[1]) * n[1] + (p->pos[2] - x[2]) * n[2];
        if (off * off > PM_SLAB * PM_SLAB * r2)
            continue;
        w = pm_kernel(kernel, scratch[i].d2, r2);
        E[0] += p->power[0] * w;
        E[1] += p->power[1] * w;
        E[2] += p->power[2] * w;
        if (edge) {
            double v[3] = {p->pos[0] - x[0], p->pos[1] - x[1], p->pos[2] - x[2]};
            int q;
            for (q = 0; q < 3; q++)
                off3[used][q] = v[q] - off * n[q];
        }
        if (Eh && scratch[i].d2 <= 0.5 * r2) {
            double wh = pm_kernel(kernel, scratch[i].d2, 0.5 * r2);
            Eh[0] += p->power[0] * wh;
            Eh[1] += p->power[1] * wh;
            Eh[2] += p->power[2] * wh;
        }
        if (var) {
            /* each photon's contribution squared: the variance of a sum of
             * Poisson-scattered contributions */
            var[0] += (p->power[0] * w) * (p->power[0] * w);
            var[1] += (p->power[1] * w) * (p->power[1] * w);
            var[2] += (p->power[2] * w) * (p->power[2] * w);
        }
        used++;
    }
    if (edge) {
        double wh, w = edge_weight(kernel, (const double(*)[3])off3, used, r2, n, &wh);
        for (i = 0; i < 3; i++) {
            E[i] /= w;
            if (Eh)
                Eh[i] /= wh;
            if (var)
                var[i] /= w * w;
        }
        if (off3 != stack)
            free(off3);
    }
    return used;
}

double pm_mean_d2(const pm_map *m, int k)
{
    double dx = (double)m->hi[0] - m->lo[0], dy = (double)m->hi[1] - m->lo[1],
           dz = (double)m->hi[2] - m->lo[2], area = 2 * (dx * dy + dy * dz + dz * dx);
    if (m->n == 0 || !(area > 0))
        return HUGE_VAL;
    return k * area / (PI * (double)m->n);
}

double pm_relvar_uniform(int kernel, int k)
{
    double c;
    switch (kernel) {
    case PM_KERNEL_CONE:
        c = 1.5;
        break;
    case PM_KERNEL_GAUSS:
        c = (1 - exp(-4.0)) / ((1 - exp(-2.0)) * (1 - exp(-2.0)));
        break;
    case PM_KERNEL_EPANECHNIKOV:
        c = 4.0 / 3;
        break;
    default:
        c = 1;
    }
    return k > 1 ? c / (k - 1) : c;
}
