#include "pt.h"

#include <math.h>
#include <string.h>

#include "mc.h"

/* diffuse or glossy bounces before the roulette may end a path: the
 * first vertices carry most of the image, and ending them early only adds
 * variance.  Mirror and glass vertices do not count: a path through a
 * glass sphere (two refractions) reaches the diffuse vertices behind it
 * with the same three bounces before the roulette as one that did not.
 * After RR_ANY vertices of any kind it may end all the same, so that
 * paths between two dim mirrors do not run to MAX_DEPTH. */
#define RR_START 3
#define RR_ANY 8
/* A hard cap on path length: a ray caught by total internal reflection in
 * a glass sphere, or between two perfect mirrors, keeps its weight forever.
 * Paths this long carry nothing measurable in any real scene; the cap is
 * the one, documented, source of bias. */
#define MAX_DEPTH 256

void pt_params_init(pt_params *p, const cfg_options *o)
{
    p->max_radiance = o->max_radiance;
    p->sampler = o->sampler;
    p->mirror_nee = o->pt_mirror_nee;
    p->split = o->pt_split;
}

const char *const pt_keys[] = {"path_samples", "sampler", "pt_mirror_nee", "pt_split", NULL};

/* the sampler's dimensions: 0 is the point in the pixel (render_frame.c),
 * then four a vertex: the light's choice with the component's (and the
 * roulette's) as one 2D point, the point on the light, (unused), the
 * direction */
#define DIM(depth, k) (1 + 4 * (depth) + (k))
/* the next event through a planar mirror's numbers: dimensions of their
 * own, far above DIM's (at most 1 + 4 * MAX_DEPTH), since the Sobol
 * sampler hashes each number's dimension: the others' numbers, and a
 * scene without planar mirrors, keep their bits.  0 the mirror's choice
 * with the light's (one 2D point), 2 the point on the light. */
#define MDIM(depth, k) ((1 << 20) + 4 * (depth) + (k))

/* a path between two vertices: where its ray starts and goes, its weight,
 * and what the emission and roulette rules need of the vertices before */
typedef struct {
    mx_vec3 org, d;
    double beta[3];
    int depth;
    int count_emission, rough; /* rough: diffuse and glossy bounces so far */
    /* after_rough: the last vertex was diffuse or glossy; by_mirror: this
     * ray left a planar mirror straight after one (the mirror's next event
     * there covered the light it may meet) */
    int after_rough, by_mirror;
} path_state;

/* the vertex sp (hit h) scatters the path st by the component xi chooses:
 * its next ray and weight; 0 where the path ends there */
static int scatter(const surface_ctx *x, path_state *st, const scene_hit *h,
                   const surface_point *sp, double xi, sampler *smp, int mirrors)
{
    bsdf_roulette rr;
    bsdf_lobe l;
    bsdf_dir sd;
    double sum, u1 = 0, u2 = 0, w[3];
    int k, depth = st->depth;
    /* Russian roulette on the channel averages (sec. 2.8); the chosen
     * branch is divided by its probability, so it stays unbiased */
    sum = bsdf_roulette_init(&rr, &sp->b, bsdf_order);
    if (!(sum > 0))
        return 0;
    if ((st->rough < RR_START && depth < RR_ANY) || sum > 1) /* no termination yet: normalise */
        bsdf_roulette_normalise(&rr, sum);
    l = bsdf_choose(&rr, xi);
    if (l == BSDF_ABSORBED)
        return 0;
    if (bsdf_random(l, 0))
        sampler_2d(smp, DIM(depth, 3), &u1, &u2);
    if (!bsdf_sample(&sp->b, l, st->d, sp->n, sp->ngf, sp->front, u1, u2, 0, &sd))
        return 0; /* below the surface */
    bsdf_weight(&sp->b, &rr, &sd, w);
    switch (l) {
    case BSDF_DIFFUSE:
    case BSDF_GLOSSY:
        st->count_emission = st->by_mirror = 0;
        st->after_rough = 1;
        st->rough++;
        st->org = sp->above;
        break;
    case BSDF_MIRROR:
        st->count_emission = 1;
        /* one reflection on a planar mirror straight after a rough
         * vertex: that vertex's mirror next event weighed this branch
         * by kr itself (the expectation of kr / pr taken with
         * probability pr), so a light met next is not counted again;
         * after two or more mirror or glass vertices, or a curved
         * mirror, it is, as without pt_mirror_nee */
        st->by_mirror = mirrors && st->after_rough &&
                        x->s->objs[x->s->places[h->obj].obj].planar_mirror;
        st->after_rough = 0;
        st->org = sp->above;
        break;
    default: /* transmit (no 1/eta^2: conventions); at total internal reflection a mirror */
        st->org = sd.below ? surface_below(x->s, h->p, sp->ngf) : sp->above;
        st->count_emission = 1;
        st->by_mirror = st->after_rough = 0;
        break;
    }
    for (k = 0; k < 3; k++)
        st->beta[k] *= w[k];
    if (st->beta[0] <= 0 && st->beta[1] <= 0 && st->beta[2] <= 0)
        return 0;
    st->d = sd.wi;
    st->depth++;
    return 1;
}

/* what the pilot (pt_pilot_pixel) takes of a path split in two: each
 * branch's radiance at the full weight, and the rays cast before them */
typedef struct {
    double r[2][3];
    long rays_before;
} branch_rec;

/* the path st to its end, its radiance added to out; split > 1: it
 * branches into split paths at its first diffuse or glossy vertex, after
 * that vertex's next events (pt_split); rec (split 2): the branches into
 * rec->r rather than out */
static void trace(const surface_ctx *x, const pt_params *p, path_state *st, double out[3],
                  surface_counters *c, sampler *smp, int split, branch_rec *rec)
{
    int k, mirrors = p->mirror_nee && x->fr->nmirrors > 0;
    while (st->depth < MAX_DEPTH) {
        scene_hit h;
        surface_point sp;
        const scene_material *m;
        double xi, bg[3], u[3];
        int rough;
        if (!surface_cast(x, st->org, st->d, &h, bg, c)) {
            /* camera rays and those after mirrors and glass see the
             * background; after a diffuse or glossy bounce, the sky (no
             * next event samples it) */
            if (!st->count_emission)
                scene_environment(x->s, bg);
            for (k = 0; k < 3; k++)
                out[k] += st->beta[k] * bg[k];
            return;
        }
        surface_at(x->s, &h, st->d, &sp);
        m = sp.m;
        /* emission: only where next-event estimation could not reach it
         * (camera rays and after mirror or refraction, but not after one
         * planar mirror straight after a rough vertex: by_mirror) */
        if (m->is_light && sp.front && st->count_emission && !st->by_mirror)
            for (k = 0; k < 3; k++)
                out[k] += st->beta[k] * m->emit[k] * (1 / MX_PI);
        /* self-illumination where the camera sees it, directly or through
         * mirrors and glass: it lights nothing (as in the photon modes) */
        for (k = 0; sp.glows && st->count_emission && k < 3; k++)
            out[k] += st->beta[k] * sp.glow[k];
        /* the light's choice and the component's as one 2D point:
         * stratified together, and one sampler call fewer */
        sampler_2d(smp, DIM(st->depth, 0), &u[0], &xi);
        rough = bsdf_rough(&sp.b);
        if (rough) {
            sampler_2d(smp, DIM(st->depth, 1), &u[1], &u[2]);
            surface_next_event(x, &sp, st->beta, u, out, c);
            if (mirrors) {
                double um[4];
                /* the mirror's choice and the light's as one 2D point */
                sampler_2d(smp, MDIM(st->depth, 0), &um[0], &um[1]);
                sampler_2d(smp, MDIM(st->depth, 2), &um[2], &um[3]);
                surface_mirror_event(x, &sp, st->beta, um, out, c);
            }
        }
        if (split > 1 && rough) {
            /* branch b takes the pixel's sample index * split + b from
             * here on: the split x N branches of the pixel's N paths are
             * one stratified set of the sequence in each dimension */
            uint32_t base = smp->index * (uint32_t)split;
            int b;
            if (rec)
                rec->rays_before = c->rays;
            for (b = 0; b < split; b++) {
                path_state sb = *st;
                double v;
                sampler_branch(smp, base + (uint32_t)b);
                sampler_2d(smp, DIM(st->depth, 0), &v, &xi);
                if (!rec)
                    for (k = 0; k < 3; k++)
                        sb.beta[k] *= 1.0 / split;
                if (scatter(x, &sb, &h, &sp, xi, smp, mirrors))
                    trace(x, p, &sb, rec ? rec->r[b] : out, c, smp, 1, NULL);
            }
            return;
        }
        if (!scatter(x, st, &h, &sp, xi, smp, mirrors))
            return;
    }
}

static path_state camera_path(mx_vec3 org, mx_vec3 dir)
{
    path_state st;
    st.org = org;
    st.d = mx_norm(dir);
    st.beta[0] = st.beta[1] = st.beta[2] = 1;
    st.depth = 0;
    st.count_emission = 1;
    st.rough = st.after_rough = st.by_mirror = 0;
    return st;
}

void pt_radiance(const surface_ctx *x, const pt_params *p, mx_vec3 org, mx_vec3 dir,
                 double out[3], surface_counters *c, sampler *smp)
{
    path_state st = camera_path(org, dir);
    int k;
    out[0] = out[1] = out[2] = 0;
    trace(x, p, &st, out, c, smp, p->split > 0 ? p->split : 1, NULL);
    if (p->max_radiance > 0) /* the optional preview clamp, off by default */
        for (k = 0; k < 3; k++)
            if (out[k] > p->max_radiance)
                out[k] = p->max_radiance;
}

/* ---- pt_split 0: the number of branches from a pilot ---------------------- */

void pt_pilot_pixel(const surface_ctx *x, const pt_params *p, mx_vec3 org, const mx_vec3 dir[2],
                    sampler *smp, pt_pilot *pl, surface_counters *c)
{
    double prim[2], br[2][2], y[2], q[4], w, vr = 0, vp;
    int a, b, i, j;
    for (a = 0; a < 2; a++) {
        path_state st = camera_path(org, dir[a]);
        branch_rec rec;
        double out[3] = {0, 0, 0};
        long r0 = c->rays;
        memset(&rec, 0, sizeof rec);
        rec.rays_before = -1;
        trace(x, p, &st, out, c, smp, 2, &rec);
        prim[a] = mx_avg3(out);
        for (b = 0; b < 2; b++)
            br[a][b] = mx_avg3(rec.r[b]);
        if (rec.rays_before >= 0) { /* it split: the rays before, and half those after */
            pl->cost_first += (double)(rec.rays_before - r0);
            pl->cost_branch += 0.5 * (double)(c->rays - rec.rays_before);
        } else {
            pl->cost_first += (double)(c->rays - r0);
        }
        y[a] = prim[a] + 0.5 * (br[a][0] + br[a][1]);
        vr += 0.25 * (br[a][0] - br[a][1]) * (br[a][0] - br[a][1]);
        q[2 * a] = prim[a] + br[a][0];
        q[2 * a + 1] = prim[a] + br[a][1];
    }
    /* relMSE's weight (render_compare's (x - ref)^2 / (ref^2 + 0.01)) by
     * the median of the pixel's four one-branch estimates, not their mean:
     * a branch's firefly is the variance being measured, and must not make
     * its own pixel's weight small (with the mean, the glass box's caustic
     * through the sphere weighed 30 times less, and the pilot chose 2
     * where 8 is best) */
    for (i = 1; i < 4; i++)
        for (j = i; j > 0 && q[j - 1] > q[j]; j--) {
            double t = q[j];
            q[j] = q[j - 1];
            q[j - 1] = t;
        }
    w = 0.5 * (q[1] + q[2]);
    w = 1 / (w * w + 0.01);
    /* (y0 - y1)^2 / 2 estimates the variance of a path of two branches,
     * v_first + v_branch / 2; the branches' differences v_branch */
    vp = 0.5 * (y[0] - y[1]) * (y[0] - y[1]) - 0.5 * vr;
    pl->v_first += w * vp;
    pl->v_branch += w * vr;
    pl->pixels++;
}

int pt_pilot_split(const pt_pilot *pl)
{
    double best = HUGE_VAL;
    int k, kbest = 1;
    if (!(pl->cost_branch > 0) || !(pl->v_branch > 0))
        return 1; /* nothing to split, or the branches do not differ */
    /* the variance of a path of k branches is v_first + v_branch / k at a
     * cost of cost_first + k cost_branch: their product is least near
     * k = sqrt(v_branch cost_first / (v_first cost_branch)), the classic
     * optimum of splitting (as in Arvo and Kirk 1990, "Particle transport
     * and image synthesis"); the whole number with the least product
     * (v_first may come out 0 or below: then as many as allowed) */
    for (k = 1; k <= PT_SPLIT_MAX; k++) {
        double f = (pl->v_first + pl->v_branch / k) * (pl->cost_first + k * pl->cost_branch);
        if (f < best) {
            best = f;
            kbest = k;
        }
    }
    return kbest;
}
