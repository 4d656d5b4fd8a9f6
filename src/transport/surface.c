/* The surface layer (surface.h): the material at a hit (bsdf.h), spawn
 * points, shadow rays, light sampling and the specular step of the ray tree that
 * every integrator shares (thesis sec. 1.4-1.7, 2.8-2.10). */
#include "surface.h"

#include <math.h>
#include <string.h>

#include "mc.h"

void surface_params_init(surface_params *p, const cfg_options *o)
{
    p->shadow_samples = o->shadow_ray_samples;
    p->recursion = o->recursion;
    p->cutoff = o->ray_weight_cutoff;
    p->light_off = NULL;
}

/* 1 when direct light leaves light i out (surface_params.light_off) */
static int light_off(const surface_ctx *x, int i)
{
    return x->p->light_off && x->p->light_off[i];
}

/* ---- the hit ----------------------------------------------------------------- */

int surface_facing(const scene_hit *h, mx_vec3 d, mx_vec3 *ngf, mx_vec3 *n)
{
    /* shade the side the ray sees */
    int front = mx_dot(h->ng, d) < 0;
    *ngf = front ? h->ng : mx_scale3(h->ng, -1);
    *n = front ? h->ns : mx_scale3(h->ns, -1);
    return front;
}

void surface_at(const scene_scene *s, const scene_hit *h, mx_vec3 d, surface_point *sp)
{
    sp->m = &s->mats[h->mat];
    sp->p = h->p;
    sp->d = d;
    sp->wo = mx_scale3(d, -1);
    sp->front = surface_facing(h, d, &sp->ngf, &sp->n);
    bsdf_at(s, h, &sp->b);
    sp->above = surface_above(s, h->p, sp->ngf);
    sp->glows = (sp->front || sp->m->two_sided) &&
                scene_glow(s, h, bsdf_coef(&sp->b, BSDF_DIFFUSE), sp->glow);
}

/* ---- rays off the surface ------------------------------------------------- */

int surface_cast(const surface_ctx *x, mx_vec3 org, mx_vec3 d, scene_hit *h, double bg[3],
                 surface_counters *c)
{
    if (surface_cancelled(x)) { /* every path ends here: the frame is abandoned */
        bg[0] = bg[1] = bg[2] = 0;
        return 0;
    }
    c->rays++;
    if (scene_intersect(x->s, x->fr, org, d, 0, HUGE_VAL, h, &c->tests))
        return 1;
    scene_background(x->s, bg);
    return 0;
}

double surface_offset(const scene_scene *s, mx_vec3 p)
{
    /* relative to the point's magnitude (the rounding of a hit point grows
     * with it) and to the scene's size: scenes scaled by 1e-4 or 1e5, or
     * moved far from the origin, keep the same clearance */
    double ax = fabs(p.x), ay = fabs(p.y), az = fabs(p.z);
    double m = ax > ay ? (ax > az ? ax : az) : (ay > az ? ay : az); /* not fmax: a call */
    return KD_EPS * (m + s->extent);
}

mx_vec3 surface_above(const scene_scene *s, mx_vec3 p, mx_vec3 n)
{
    return mx_add(p, mx_scale3(n, surface_offset(s, p)));
}

mx_vec3 surface_below(const scene_scene *s, mx_vec3 p, mx_vec3 n)
{
    return mx_sub(p, mx_scale3(n, surface_offset(s, p)));
}

/* ---- direct light ----------------------------------------------------------- */

/* the way from p to a point y of a light: 0 when y is p or lies behind
 * the shading or the geometric normal, else 1 with d = y - p, its squared
 * length, the unit wi and the cosine at the shading normal */
static int towards(mx_vec3 p, mx_vec3 y, const surface_point *sp, mx_vec3 *d, double *r2,
                   mx_vec3 *wi, double *cosn)
{
    *d = mx_sub(y, p);
    *r2 = mx_dot(*d, *d);
    if (!(*r2 > 0))
        return 0;
    *wi = mx_scale3(*d, 1 / sqrt(*r2));
    *cosn = mx_dot(sp->n, *wi);
    /* light behind the shading normal, or behind the surface itself */
    return !(*cosn <= 0 || mx_dot(sp->ngf, *wi) <= 0);
}

/* V(x, j) of eq. 1.6, a counted shadow ray from p to p + d: 0 when
 * anything lies between, else 1 with the BRDF f at sp for wi */
static int unblocked(const surface_ctx *x, mx_vec3 p, mx_vec3 d, mx_vec3 wi,
                     const surface_point *sp, double f[3], surface_counters *c)
{
    if (surface_cancelled(x))
        return 0;
    c->rays++;
    c->shadow_rays++;
    if (scene_occluded(x->s, x->fr, p, d, 0, 1 - KD_EPS, &c->tests))
        return 0;
    bsdf_eval(&sp->b, sp->n, wi, sp->wo, f);
    return 1;
}

static void point_lights(const surface_ctx *x, const surface_point *sp, double out[3],
                         surface_counters *c)
{
    const scene_scene *s = x->s;
    int i, k;
    mx_vec3 p = sp->above;
    for (i = 0; i < s->nlights; i++) {
        const scene_light_state *l = &x->fr->lights[i];
        mx_vec3 L, wi;
        double r2, cosn, spot, f[3];
        if (!s->lights[i].on || light_off(x, i) ||
            !towards(p, l->position, sp, &L, &r2, &wi, &cosn))
            continue;
        spot = scene_spot_factor(s, x->fr, i, wi);
        if (spot <= 0 || !unblocked(x, p, L, wi, sp, f, c))
            continue;
        for (k = 0; k < 3; k++) /* eq. 1.4: cos(Theta) Phi / (4 pi r^2) */
            out[k] += f[k] * cosn * l->power[k] / (4 * MX_PI * r2) * spot;
    }
}

/* eq. 2.10 with p(x') = 1/A: (A/M) sum f_r V Le cos(theta) cos(theta') / r^2
 * over M = shadow_samples stratified points of each area light.  The
 * points and ways are set up AREA_BATCH at a time and then their shadow
 * rays cast: the set-ups (square roots and a division each) do not wait
 * on one another, so the processor overlaps them.  The numbers drawn,
 * the rays and the order of the sum are those of one loop over j. */
#define AREA_BATCH 16

static void area_lights(const surface_ctx *x, const surface_point *sp, double out[3],
                        surface_counters *c, rng_state *r)
{
    const scene_scene *s = x->s;
    int i, j0, b, k, m = x->p->shadow_samples;
    mc_grid g = mc_grid_of(m);
    mx_vec3 p = sp->above;
    for (i = 0; i < s->nareas; i++) {
        const scene_area_state *a = &x->fr->areas[i];
        double sum[3] = {0, 0, 0}, le[3];
        if (!a->visible || light_off(x, s->nlights + i))
            continue;
        for (k = 0; k < 3; k++) /* Le = M / pi, once a light */
            le[k] = a->exitance[k] / MX_PI;
        for (j0 = 0; j0 < m && !surface_cancelled(x); j0 += AREA_BATCH) {
            int nb = m - j0 < AREA_BATCH ? m - j0 : AREA_BATCH, nr, blocked[AREA_BATCH];
            mx_vec3 d[AREA_BATCH], wi[AREA_BATCH], ray[AREA_BATCH];
            double r2[AREA_BATCH], cosn[AREA_BATCH], cosl[AREA_BATCH];
            for (b = 0; b < nb; b++) {
                double u1, u2, j1 = rng_uniform(r), j2 = rng_uniform(r);
                mx_vec3 y, nl;
                mc_grid_sample(g, j0 + b, j1, j2, &u1, &u2);
                scene_area_point(a, u1, u2, &y, &nl);
                /* cosl 0: no ray (the point behind the surface, or the
                 * light turned away: it emits from its front only) */
                cosl[b] = towards(p, y, sp, &d[b], &r2[b], &wi[b], &cosn[b]) ? -mx_dot(nl, wi[b])
                                                                             : 0;
            }
            /* the batch's shadow rays, all from p: cast together */
            for (b = nr = 0; b < nb; b++)
                if (cosl[b] > 0)
                    ray[nr++] = d[b];
            if (surface_cancelled(x))
                break;
            c->rays += nr;
            c->shadow_rays += nr;
            scene_occluded_n(x->s, x->fr, p, ray, nr, 0, 1 - KD_EPS, blocked, &c->tests);
            for (b = nr = 0; b < nb; b++) {
                double f[3], gterm;
                if (cosl[b] <= 0 || blocked[nr++])
                    continue;
                bsdf_eval(&sp->b, sp->n, wi[b], sp->wo, f);
                gterm = cosn[b] * cosl[b] / r2[b]; /* one division a sample, not six */
                for (k = 0; k < 3; k++)
                    sum[k] += f[k] * le[k] * gterm;
            }
        }
        for (k = 0; k < 3; k++)
            out[k] += a->area / m * sum[k];
    }
}

/* a uniform environment (scene_scene.env), each part of the BRDF sampled
 * by its own shadow_samples stratified directions that nothing blocks:
 * the diffuse part by cosine-distributed ones (p = cos / pi: each adds
 * kd L), the glossy part by the Phong lobe (each adds ks (n+2)/(n+1)
 * cos L, as the path tracer's lobe sample); a cosine sample alone would
 * find a narrow highlight only by chance */
static void environment(const surface_ctx *x, const surface_point *sp, double out[3],
                        surface_counters *c, rng_state *r)
{
    int j, k, part, m = x->p->shadow_samples;
    mx_vec3 p = sp->above, n = sp->n;
    double sum[3] = {0, 0, 0};
    for (part = 0; part < 2; part++) {
        bsdf_lobe l = part ? BSDF_GLOSSY : BSDF_DIFFUSE;
        if (!bsdf_has(&sp->b, l))
            continue;
        for (j = 0; j < m && !surface_cancelled(x); j++) {
            double u1, u2, j1 = rng_uniform(r), j2 = rng_uniform(r), w[3];
            bsdf_dir sd;
            mc_stratum(j, m, j1, j2, &u1, &u2);
            if (!bsdf_sample(&sp->b, l, sp->d, n, sp->ngf, sp->front, u1, u2, 0, &sd) ||
                mx_dot(n, sd.wi) <= 0)
                continue;
            c->rays++;
            c->shadow_rays++;
            if (scene_occluded(x->s, x->fr, p, sd.wi, 0, HUGE_VAL, &c->tests))
                continue;
            bsdf_scale(&sp->b, l, sd.g, w); /* each adds k g: kd, or ks (n+2)/(n+1) cos */
            for (k = 0; k < 3; k++)
                sum[k] += w[k];
        }
    }
    for (k = 0; k < 3; k++)
        out[k] += x->s->env[k] * sum[k] / m;
}

void surface_direct(const surface_ctx *x, const surface_point *sp, double out[3],
                    surface_counters *c, rng_state *r)
{
    point_lights(x, sp, out, c);
    area_lights(x, sp, out, c, r);
    if (x->s->has_env && !light_off(x, SURFACE_LIGHT_ENV(x->s)))
        environment(x, sp, out, c, r);
}

int surface_sample_light(const scene_scene *s, const scene_frame *fr, double u0, double u1,
                         double u2, mx_vec3 p, surface_light_sample *out)
{
    int lo = scene_pick_light(s, fr, u0, &out->pdf), k;
    if (lo < 0)
        return 0;
    if (lo < s->nlights) {
        const scene_light_state *l = &fr->lights[lo];
        mx_vec3 wi = mx_norm(mx_sub(l->position, p));
        double f = scene_spot_factor(s, fr, lo, wi);
        out->point = 1;
        out->x = l->position;
        out->n = mx_v3(0, 0, 0);
        for (k = 0; k < 3; k++)
            out->le[k] = l->power[k] / (4 * MX_PI) * f; /* I = Phi / (4 pi) */
        return 1;
    }
    {
        const scene_area_state *a = &fr->areas[lo - s->nlights];
        out->point = 0;
        scene_area_point(a, u1, u2, &out->x, &out->n);
        out->pdf /= a->area;
        for (k = 0; k < 3; k++)
            out->le[k] = a->exitance[k] * (1 / MX_PI); /* Lambertian: Le = M / pi */
    }
    return 1;
}

/* the geometry term of light sample ls reached along the unit direction
 * wl (at the light) from a point at squared distance r2 whose shading
 * cosine is cosn, over the sample's density: 0 when an area light turns
 * its back (it emits from its front only) */
static int light_term(const surface_light_sample *ls, mx_vec3 wl, double cosn, double r2,
                      double *g)
{
    double cosl;
    if (ls->point) {
        *g = cosn / (r2 * ls->pdf); /* I cos / r^2, over the choice's probability */
        return 1;
    }
    cosl = -mx_dot(ls->n, wl);
    if (cosl <= 0)
        return 0;
    *g = cosn * cosl / (r2 * ls->pdf); /* eq. 2.9, over the point's density */
    return 1;
}

void surface_next_event(const surface_ctx *x, const surface_point *sp, const double beta[3],
                        const double u[3], double out[3], surface_counters *c)
{
    surface_light_sample ls;
    double r2, cosn, g, f[3];
    mx_vec3 p = sp->above, d, wi;
    int k;
    if (!surface_sample_light(x->s, x->fr, u[0], u[1], u[2], p, &ls) || !(ls.pdf > 0) ||
        !towards(p, ls.x, sp, &d, &r2, &wi, &cosn))
        return;
    if (!light_term(&ls, wi, cosn, r2, &g))
        return;
    if ((ls.le[0] <= 0 && ls.le[1] <= 0 && ls.le[2] <= 0) || !unblocked(x, p, d, wi, sp, f, c))
        return;
    for (k = 0; k < 3; k++)
        out[k] += beta[k] * f[k] * ls.le[k] * g;
}

/* 1 when q lies in b widened by tol on every side */
static int in_box(geom_box b, mx_vec3 q, double tol)
{
    return q.x >= b.lo.x - tol && q.x <= b.hi.x + tol && q.y >= b.lo.y - tol &&
           q.y <= b.hi.y + tol && q.z >= b.lo.z - tol && q.z <= b.hi.z + tol;
}

void surface_mirror_event(const surface_ctx *x, const surface_point *sp, const double beta[3],
                          const double u[4], double out[3], surface_counters *c)
{
    const scene_scene *s = x->s;
    const scene_frame *fr = x->fr;
    const scene_mirror_state *ms;
    const double *kr;
    bsdf mb;
    surface_light_sample ls;
    scene_hit h;
    mx_vec3 p = sp->above, pi, yi, q, d, wi, wr, ngf, nn, mo;
    double hp, hy, frac, r2, cosn, g, tc, tol, f[3];
    int i, k, n = fr->nmirrors;
    if (n <= 0 || surface_cancelled(x))
        return;
    i = (int)(u[0] * n);
    ms = &fr->mirrors[i < n ? i : n - 1];
    /* p's height over the plane, and its mirror image: seen from the
     * image, the light lies along the reflected way m -> y, which is what
     * a spot light's cone takes (surface_sample_light) */
    hp = mx_dot(mx_sub(p, ms->p), ms->n);
    pi = mx_sub(p, mx_scale3(ms->n, 2 * hp));
    if (hp == 0 || !surface_sample_light(s, fr, u[1], u[2], u[3], pi, &ls) || !(ls.pdf > 0) ||
        (ls.le[0] <= 0 && ls.le[1] <= 0 && ls.le[2] <= 0))
        return;
    /* the light on p's side of the plane, its image y' on the other; the
     * way p -> y' crosses the plane at q, which must lie on the mirror */
    hy = mx_dot(mx_sub(ls.x, ms->p), ms->n);
    if (!(hp * hy > 0))
        return;
    yi = mx_sub(ls.x, mx_scale3(ms->n, 2 * hy));
    frac = hp / (hp + hy);
    q = mx_add(p, mx_scale3(mx_sub(yi, p), frac));
    tol = 1e-6 * mx_len(mx_sub(ms->box.hi, ms->box.lo)) + surface_offset(s, q);
    if (!in_box(ms->box, q, tol) || !towards(p, yi, sp, &d, &r2, &wi, &cosn))
        return;
    /* eq. 2.9 through the image: |p - y'|^2, and the light's cosine
     * along the reflected way m -> y */
    wr = bsdf_reflect(wi, ms->n);
    if (!light_term(&ls, wr, cosn, r2, &g))
        return;
    /* the first thing on the way must be this mirror, before the plane
     * (the faces lie on it within scene_build.c's tolerance) */
    tc = frac * sqrt(r2);
    c->rays++;
    if (!scene_intersect(s, fr, p, wi, 0, tc * (1 + 1e-4) + 4 * tol, &h, &c->tests) ||
        h.obj != ms->place)
        return;
    bsdf_of(&s->mats[h.mat], &mb); /* a mirror's kr: planar mirrors are untextured */
    kr = bsdf_coef(&mb, BSDF_MIRROR);
    /* then nothing between the mirror (off it on p's side) and the light */
    surface_facing(&h, wi, &ngf, &nn);
    mo = surface_above(s, h.p, ngf);
    c->rays++;
    c->shadow_rays++;
    if (scene_occluded(s, fr, mo, mx_sub(ls.x, mo), 0, 1 - KD_EPS, &c->tests))
        return;
    bsdf_eval(&sp->b, sp->n, wi, sp->wo, f);
    for (k = 0; k < 3; k++)
        out[k] += beta[k] * f[k] * kr[k] * ls.le[k] * g * n;
}

/* ---- the ray tree ------------------------------------------------------------- */

int surface_branch(const surface_params *p, double weight, const double k[3], double *child)
{
    double m = fmax(k[0], fmax(k[1], k[2]));
    *child = weight * m;
    /* ray_weight_cutoff 0 (profile thesis): the thesis' recursion by depth alone */
    return m > 0 && !(*child < p->cutoff);
}

long surface_specular(const surface_ctx *x, const surface_point *sp, int depth, double weight,
                      long budget, surface_trace trace, void *user, surface_counters *c,
                      double out[3])
{
    double kr[3], kt[3], L[3], wt = 0, wr = 0;
    bsdf_dir t;
    int mirror, glass, refract = 0, k;
    long used = 0, share;
    if (depth >= x->p->recursion)
        return 0;
    memcpy(kr, bsdf_coef(&sp->b, BSDF_MIRROR), sizeof kr);
    memcpy(kt, bsdf_coef(&sp->b, BSDF_TRANSMIT), sizeof kt);
    mirror = kr[0] > 0 || kr[1] > 0 || kr[2] > 0;
    glass = kt[0] > 0 || kt[1] > 0 || kt[2] > 0;
    if (glass) {
        bsdf_sample(&sp->b, BSDF_TRANSMIT, sp->d, sp->n, sp->ngf, sp->front, 0, 0, 0, &t);
        if (t.below) {
            refract = surface_branch(x->p, weight, kt, &wt);
        } else {
            /* total internal reflection: the kt part is a mirror */
            for (k = 0; k < 3; k++)
                kr[k] += kt[k];
            mirror = 1;
        }
    }
    mirror = mirror && surface_branch(x->p, weight, kr, &wr);
    if (refract) {
        /* r levels below: the two subtrees cast at most 2^(r+1) - 2 rays
         * together; where that fits, all the budget (no branch below can be
         * cut: a tree of recursion 12 or less always fits); else its part
         * by weight, all of it without a mirror ray (half where both weights
         * underflowed to 0), the mirror ray keeping what it leaves */
        int r = x->p->recursion - depth;
        share = !mirror || (r < 24 && (2L << r) - 2 <= budget) ? budget
                : wt + wr > 0                                  ? (long)(budget * (wt / (wt + wr)))
                                                               : budget / 2;
        if (share >= 1) {
            used += trace(user, surface_below(x->s, sp->p, sp->ngf), t.wi, depth + 1, wt, share,
                          L);
            for (k = 0; k < 3; k++) /* eq. 1.8, no 1/eta^2 (conventions) */
                out[k] += kt[k] * L[k];
        } else {
            c->tree_cuts++;
        }
    }
    if (mirror) {
        if (budget - used >= 1) {
            used += trace(user, sp->above, bsdf_mirror(sp->d, sp->n, sp->ngf), depth + 1, wr,
                          budget - used, L);
            for (k = 0; k < 3; k++) /* eq. 1.7 */
                out[k] += kr[k] * L[k];
        } else {
            c->tree_cuts++;
        }
    }
    return used;
}
