/* The photon-map integrators, RM_MONTE_CARLO_FAST and RM_MONTE_CARLO
 * (thesis sec. 3.2-3.7): irradiance estimates of the maps, temporally
 * filtered over the window's frames, final gathering, and the ray tree
 * above them (photon.h). */
#include "photon.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mc.h"

#define GATHER_DEPTH 4   /* mirrors and glass followed by a gather ray */
#define IRR_CANDIDATES 8 /* precomputed points looked at for the nearest on the surface */

/* what every ray of one camera sample reads: the surface layer's context,
 * the parameters, the maps, gathering or not (the two integrators), and
 * the caller's counters and random state */
typedef struct {
    const surface_ctx *x;
    const photon_params *p;
    const photon_window *win;
    int gathering;
    surface_counters *c;
    rng_state *r;
    /* the error estimate's bias channel (photon.h): NULL, or where the
     * sample's estimates add bw times their bias */
    double *bias;
    double *bw; /* 3 */
} tracer;

/* bw times lobe l's coefficients over n, the old bw into save: the weight
 * of what a gather or specular ray brings back */
static void bw_push(const tracer *t, const bsdf *b, bsdf_lobe l, double n, double save[3])
{
    const double *k = bsdf_coef(b, l);
    int c;
    for (c = 0; c < 3; c++) {
        save[c] = t->bw[c];
        t->bw[c] *= k[c] / n;
    }
}

static void bw_pop(const tracer *t, const double save[3])
{
    memcpy(t->bw, save, sizeof save[0] * 3);
}

enum { MAP_GLOBAL, MAP_CAUSTIC, MAP_IRRADIANCE };

/* the irradiance estimate of one map at p (eq. 3.8 with a kernel), or the
 * nearest precomputed irradiance */
static void irradiance(const photon_params *pp, const photon_maps *maps, int which, mx_vec3 p,
                       mx_vec3 n, double E[3], double *var, double *Eh)
{
    pm_found found[512], *f = found;
    const pm_map *map = which == MAP_GLOBAL    ? &maps->global
                        : which == MAP_CAUSTIC ? &maps->caustic
                                               : &maps->irradiance;
    int k = which == MAP_GLOBAL ? pp->k_global : which == MAP_CAUSTIC ? pp->k_caustic : 1;
    double x[3], nn[3], r2;
    E[0] = E[1] = E[2] = 0;
    if (var)
        *var = 0;
    if (Eh)
        Eh[0] = Eh[1] = Eh[2] = 0;
    if (map->n < (which == MAP_IRRADIANCE ? 1u : 2u))
        return;
    x[0] = p.x;
    x[1] = p.y;
    x[2] = p.z;
    nn[0] = n.x;
    nn[1] = n.y;
    nn[2] = n.z;
    if (which == MAP_IRRADIANCE) {
        /* the nearest precomputed point on this surface: of the few
         * nearest, the nearest within PM_SLAB of its distance from the
         * tangent plane (pm_irradiance's disc), so that a point across a
         * thin wall or on a box above the floor never serves; where none
         * does, the maps' own estimate */
        int cnt = pm_locate(map, x, nn, PHOTON_NORMAL_COS, IRR_CANDIDATES,
                            photon_search_d2(pp, map, IRR_CANDIDATES), f, &r2),
            i;
        const pm_photon *best = NULL;
        double bd = HUGE_VAL;
        for (i = 0; i < cnt; i++) {
            const pm_photon *q = f[i].p;
            double off = (q->pos[0] - x[0]) * nn[0] + (q->pos[1] - x[1]) * nn[1] +
                         (q->pos[2] - x[2]) * nn[2];
            if (off * off <= PM_SLAB * PM_SLAB * f[i].d2 && f[i].d2 < bd) {
                bd = f[i].d2;
                best = q;
            }
        }
        if (!best) {
            double Ec[3], vc = 0, Ehc[3];
            int c;
            irradiance(pp, maps, MAP_GLOBAL, p, n, E, var, Eh);
            irradiance(pp, maps, MAP_CAUSTIC, p, n, Ec, var ? &vc : NULL, Eh ? Ehc : NULL);
            for (c = 0; c < 3; c++) {
                E[c] += Ec[c];
                if (Eh)
                    Eh[c] += Ehc[c];
            }
            if (var)
                *var += vc;
            return;
        }
        E[0] = best->power[0];
        E[1] = best->power[1];
        E[2] = best->power[2];
        if (Eh) /* stored without it: taken as unbiased */
            memcpy(Eh, E, sizeof E[0] * 3);
        /* stored without its variance: that of a uniform density */
        if (var)
            *var = (E[0] * E[0] + E[1] * E[1] + E[2] * E[2]) *
                   pm_relvar_uniform(pp->kernel, pp->k_global);
        return;
    }
    double phi = 1;
    int k0 = k;
    photon_pass_k(k, pp->part, &k, &phi); /* a progressive pass's disc */
    k = pm_k(map, k);                     /* no more scratch than the map has photons */
    if (k > 512) {
        f = malloc(sizeof *f * (size_t)k);
        if (!f)
            return;
    }
    {
        double v[3];
        pm_disc disc = {phi, pp->edge};
        pm_irradiance_part(map, x, nn, PHOTON_NORMAL_COS, k, photon_search_d2(pp, map, k0),
                           pp->kernel, &disc, f, E, var ? v : NULL, Eh);
        if (var)
            *var = v[0] + v[1] + v[2];
    }
    if (f != found)
        free(f);
}

/* kd/pi times the (temporally filtered) estimate of one kind of map: the
 * diffuse lobe of b under that irradiance */
static void estimate(const tracer *t, int which, mx_vec3 p, mx_vec3 n, const bsdf *b,
                     double out[3])
{
    const photon_params *pp = t->p;
    const photon_window *win = t->win;
    double E[3], Eh[3], D[3], B[3] = {0, 0, 0};
    int c;
    if (pp->tf.type == TEMPORAL_FILTER_NONE || win->m + win->k == 0) {
        irradiance(pp, win->maps[win->m], which, p, n, E, NULL, t->bias ? Eh : NULL);
        for (c = 0; c < 3 && t->bias; c++)
            D[c] = E[c] - Eh[c];
    } else {
        double L[PHOTON_WINDOW_MAX][3], var[PHOTON_WINDOW_MAX];
        int j, noise = pp->tf.noise > 0;
        for (j = -win->m; j <= win->k; j++)
            irradiance(pp, win->maps[j + win->m], which, p, n, L[j + win->m],
                       noise ? &var[j + win->m] : NULL, j == 0 && t->bias ? Eh : NULL);
        for (c = 0; c < 3 && t->bias; c++) /* the spatial bias of this frame's estimate */
            D[c] = L[win->m][c] - Eh[c];
        tf_filter(&pp->tf, win->m, win->k, (const double(*)[3])L, noise ? var : NULL, E, NULL,
                  NULL);
    }
    bsdf_add_irradiance(b, E, out);
    if (t->bias) {
        /* the estimate's bias from the disc's halves: for a density smooth
         * over the disc the bias grows as r^2 (Jensen 2001, sec. 7.1), so
         * the full disc's is twice its excess over the inner half's */
        bsdf_add_irradiance(b, D, B);
        for (c = 0; c < 3; c++)
            t->bias[c] += PHOTON_BIAS_SCALE * t->bw[c] * B[c];
    }
}

/* what a gather or glossy sample ray brings back: the maps' estimate at
 * the first diffuse surface it meets (through mirrors and glass), without
 * emission (direct light is the shadow rays' at the shading point) */
static void gather(const tracer *t, mx_vec3 org, mx_vec3 d, int depth, double out[3])
{
    const scene_scene *s = t->x->s;
    const photon_maps *maps = t->win->maps[t->win->m];
    scene_hit h;
    surface_point sp;
    double L[3], save[3];
    out[0] = out[1] = out[2] = 0;
    if (!surface_cast(t->x, org, d, &h, out, t->c)) {
        /* the sky straight through is direct light: the shadow rays' */
        if (s->has_env)
            out[0] = out[1] = out[2] = 0;
        return;
    }
    surface_at(s, &h, d, &sp);
    if (bsdf_has(&sp.b, BSDF_DIFFUSE)) {
        if (maps->has_irradiance && maps->irradiance.n > 0) {
            estimate(t, MAP_IRRADIANCE, h.p, sp.ngf, &sp.b, out);
        } else {
            /* RM_MONTE_CARLO's global map holds first hits: all the light at h */
            estimate(t, MAP_GLOBAL, h.p, sp.ngf, &sp.b, out);
            estimate(t, MAP_CAUSTIC, h.p, sp.ngf, &sp.b, out);
        }
    }
    if (depth >= GATHER_DEPTH)
        return;
    /* unlike the ray tree's (surface_specular), at total internal
     * reflection the kt part goes along the mirror ray of its own */
    if (bsdf_has(&sp.b, BSDF_MIRROR)) {
        bsdf_dir sd;
        bsdf_sample(&sp.b, BSDF_MIRROR, d, sp.n, sp.ngf, sp.front, 0, 0, 0, &sd);
        if (t->bias)
            bw_push(t, &sp.b, BSDF_MIRROR, 1, save);
        gather(t, sp.above, sd.wi, depth + 1, L);
        if (t->bias)
            bw_pop(t, save);
        bsdf_add(&sp.b, BSDF_MIRROR, L, out);
    }
    if (bsdf_has(&sp.b, BSDF_TRANSMIT)) {
        bsdf_dir sd;
        bsdf_sample(&sp.b, BSDF_TRANSMIT, d, sp.n, sp.ngf, sp.front, 0, 0, 0, &sd);
        if (t->bias)
            bw_push(t, &sp.b, BSDF_TRANSMIT, 1, save);
        gather(t, sd.below ? surface_below(s, h.p, sp.ngf) : sp.above, sd.wi, depth + 1, L);
        if (t->bias)
            bw_pop(t, save);
        bsdf_add(&sp.b, BSDF_TRANSMIT, L, out);
    }
}

/* term 3.13 by final gathering (sec. 3.5): N^2 strata over (cos^2 theta,
 * phi) with cosine-distributed directions, so the estimate is kd times
 * the mean of what the rays bring */
static void final_gather(const tracer *t, const surface_point *sp, mx_vec3 p, double out[3])
{
    int g = t->p->gather_strata, j, k, total = g * g;
    double sum[3] = {0, 0, 0}, L[3], save[3];
    if (t->bias)
        bw_push(t, &sp->b, BSDF_DIFFUSE, total, save);
    for (j = 0; j < total && !surface_cancelled(t->x); j++) {
        double u1 = ((j % g) + rng_uniform(t->r)) / g, u2 = ((j / g) + rng_uniform(t->r)) / g;
        bsdf_dir sd;
        if (!bsdf_sample(&sp->b, BSDF_DIFFUSE, sp->d, sp->n, sp->ngf, sp->front, u1, u2, 0, &sd))
            continue;
        gather(t, p, sd.wi, 0, L);
        for (k = 0; k < 3; k++) /* g = 1 */
            sum[k] += L[k];
    }
    if (t->bias)
        bw_pop(t, save);
    bsdf_add_mean(&sp->b, BSDF_DIFFUSE, sum, total, out);
}

/* term 3.12: glossy reflection of caustic and indirect light by
 * BRDF-sampled rays ending in map estimates (sec. 3.4.2); f cos / pdf =
 * ks (n+2)/(n+1) cos for the exact lobe sample */
static void glossy(const tracer *t, const surface_point *sp, mx_vec3 p, double out[3])
{
    int j, k, total = t->p->glossy_samples;
    double sum[3] = {0, 0, 0}, L[3], save[3];
    for (j = 0; j < total && !surface_cancelled(t->x); j++) {
        double u1, u2;
        bsdf_dir sd;
        mc_stratum(j, total, rng_uniform(t->r), rng_uniform(t->r), &u1, &u2);
        if (!bsdf_sample(&sp->b, BSDF_GLOSSY, sp->d, sp->n, sp->ngf, sp->front, u1, u2, 0, &sd))
            continue;
        if (t->bias)
            bw_push(t, &sp->b, BSDF_GLOSSY, total / sd.g, save);
        gather(t, p, sd.wi, 0, L);
        if (t->bias)
            bw_pop(t, save);
        for (k = 0; k < 3; k++)
            sum[k] += L[k] * sd.g;
    }
    bsdf_add_mean(&sp->b, BSDF_GLOSSY, sum, total, out);
}

/* the radiance along a ray of the ray tree at depth, of weight `weight`
 * (surface_branch); the rays of the tree it casts, within budget
 * (surface_trace) */
static long radiance(void *user, mx_vec3 org, mx_vec3 dir, int depth, double weight, long budget,
                     double out[3])
{
    const tracer *t = user;
    const scene_scene *s = t->x->s;
    scene_hit h;
    surface_point sp;
    mx_vec3 d = mx_norm(dir), p;
    int k, parts = t->p->parts;
    out[0] = out[1] = out[2] = 0;
    if (t->bias) /* this ray's part of the sample (surface_branch's weight) */
        t->bw[0] = t->bw[1] = t->bw[2] = weight;
    if (!surface_cast(t->x, org, d, &h, out, t->c)) {
        if (!(parts & PHOTON_PART_SEEN))
            out[0] = out[1] = out[2] = 0;
        return 1;
    }
    surface_at(s, &h, d, &sp);
    p = sp.above;
    if (sp.m->is_light && sp.front && (parts & PHOTON_PART_SEEN))
        for (k = 0; k < 3; k++)
            out[k] += sp.m->emit[k] / MX_PI;
    for (k = 0; sp.glows && (parts & PHOTON_PART_SEEN) && k < 3; k++) /* self-illumination */
        out[k] += sp.glow[k];
    if (bsdf_rough(&sp.b) && (parts & PHOTON_PART_DIRECT))
        surface_direct(t->x, &sp, out, t->c, t->r); /* term 3.11 */
    if (bsdf_has(&sp.b, BSDF_DIFFUSE)) {
        /* term 3.13: caustics from their map ... */
        if (parts & PHOTON_PART_CAUSTIC)
            estimate(t, MAP_CAUSTIC, h.p, sp.ngf, &sp.b, out);
        /* ... indirect light straight from the global map, or by final
         * gathering */
        if ((parts & PHOTON_PART_GLOBAL) && !t->gathering)
            estimate(t, MAP_GLOBAL, h.p, sp.ngf, &sp.b, out);
        else if (parts & PHOTON_PART_GLOBAL)
            final_gather(t, &sp, p, out);
    }
    if (t->gathering && bsdf_has(&sp.b, BSDF_GLOSSY) && (parts & PHOTON_PART_GLOBAL))
        glossy(t, &sp, p, out);
    return 1 + surface_specular(t->x, &sp, depth, weight, budget - 1, radiance, user, t->c, out);
}

static void trace(const surface_ctx *x, const photon_params *p, const photon_window *win,
                  int gathering, mx_vec3 org, mx_vec3 dir, double out[3], double *bias,
                  surface_counters *c, rng_state *r)
{
    tracer t;
    double bw[3] = {1, 1, 1};
    t.bias = bias;
    t.bw = bw;
    if (bias)
        bias[0] = bias[1] = bias[2] = 0;
    t.x = x;
    t.p = p;
    t.win = win;
    t.gathering = gathering;
    t.c = c;
    t.r = r;
    radiance(&t, org, dir, 0, 1.0, SURFACE_TREE_RAYS, out);
}

void photon_fast_radiance(const surface_ctx *x, const photon_params *p, const photon_window *win,
                          mx_vec3 org, mx_vec3 dir, double out[3], double *bias,
                          surface_counters *c, rng_state *r)
{
    trace(x, p, win, 0, org, dir, out, bias, c, r);
}

void photon_gather_radiance(const surface_ctx *x, const photon_params *p,
                            const photon_window *win, mx_vec3 org, mx_vec3 dir, double out[3],
                            double *bias, surface_counters *c, rng_state *r)
{
    trace(x, p, win, 1, org, dir, out, bias, c, r);
}
