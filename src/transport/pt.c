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

static double avg3(const double v[3])
{
    return (v[0] + v[1] + v[2]) / 3;
}

void pt_params_init(pt_params *p, const cfg_options *o)
{
    p->max_radiance = o->max_radiance;
    p->sampler = o->sampler;
    p->mirror_nee = o->pt_mirror_nee;
}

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

void pt_radiance(const surface_ctx *x, const pt_params *p, mx_vec3 org, mx_vec3 dir,
                 double out[3], surface_counters *c, sampler *smp)
{
    double beta[3] = {1, 1, 1};
    int depth, k, count_emission = 1, rough = 0; /* rough: diffuse and glossy bounces so far */
    /* after_rough: the last vertex was diffuse or glossy; by_mirror: this
     * ray left a planar mirror straight after one (the mirror's next event
     * there covered the light it may meet) */
    int after_rough = 0, by_mirror = 0;
    int mirrors = p->mirror_nee && x->fr->nmirrors > 0;
    mx_vec3 d = mx_norm(dir);
    out[0] = out[1] = out[2] = 0;
    for (depth = 0; depth < MAX_DEPTH; depth++) {
        scene_hit h;
        surface_point sp;
        const scene_material *m;
        mx_vec3 n, ngf, p_out, nd;
        double kt[3], kr[3], pd, ps, pr, ptr, sum, xi, u1, u2, w[3], bg[3], u[3];
        const double *kd = sp.kd, *ks = sp.ks;
        if (!surface_cast(x, org, d, &h, bg, c)) {
            /* camera rays and those after mirrors and glass see the
             * background; after a diffuse or glossy bounce, the sky (no
             * next event samples it) */
            if (!count_emission)
                scene_environment(x->s, bg);
            for (k = 0; k < 3; k++)
                out[k] += beta[k] * bg[k];
            break;
        }
        surface_at(x->s, &h, d, &sp);
        m = sp.m;
        n = sp.n;
        ngf = sp.ngf;
        /* emission: only where next-event estimation could not reach it
         * (camera rays and after mirror or refraction, but not after one
         * planar mirror straight after a rough vertex: by_mirror) */
        if (m->is_light && sp.front && count_emission && !by_mirror)
            for (k = 0; k < 3; k++)
                out[k] += beta[k] * m->emit[k] * (1 / MX_PI);
        memcpy(kt, m->kt, sizeof kt);
        memcpy(kr, m->kr, sizeof kr);
        p_out = sp.above;
        /* the light's choice and the component's as one 2D point:
         * stratified together, and one sampler call fewer */
        sampler_2d(smp, DIM(depth, 0), &u[0], &xi);
        if (avg3(kd) + avg3(ks) > 0) {
            sampler_2d(smp, DIM(depth, 1), &u[1], &u[2]);
            surface_next_event(x, &sp, beta, u, out, c);
            if (mirrors) {
                double um[4];
                /* the mirror's choice and the light's as one 2D point */
                sampler_2d(smp, MDIM(depth, 0), &um[0], &um[1]);
                sampler_2d(smp, MDIM(depth, 2), &um[2], &um[3]);
                surface_mirror_event(x, &sp, beta, um, out, c);
            }
        }
        /* Russian roulette on the channel averages (sec. 2.8); the chosen
         * branch is divided by its probability, so it stays unbiased */
        pd = avg3(kd);
        ps = avg3(ks);
        pr = avg3(kr);
        ptr = avg3(kt);
        sum = pd + ps + pr + ptr;
        if (!(sum > 0))
            break;
        if ((rough < RR_START && depth < RR_ANY) || sum > 1) { /* no termination yet: normalise */
            double is = 1 / sum;                               /* one division, not four */
            pd *= is;
            ps *= is;
            pr *= is;
            ptr *= is;
        }
        if (xi < pd) {
            sampler_2d(smp, DIM(depth, 3), &u1, &u2);
            nd = mc_cosine(n, u1, u2);
            if (mx_dot(nd, ngf) <= 0)
                break; /* a smoothed normal pointed it into the surface */
            double ip = 1 / pd;
            for (k = 0; k < 3; k++) /* kd/pi cos / (cos/pi) = kd */
                w[k] = kd[k] * ip;
            count_emission = by_mirror = 0;
            after_rough = 1;
            rough++;
            org = p_out;
        } else if (xi < pd + ps) {
            mx_vec3 axis = surface_reflect(d, n);
            double cn;
            sampler_2d(smp, DIM(depth, 3), &u1, &u2);
            nd = mc_phong(axis, m->ns, u1, u2);
            cn = mx_dot(nd, n);
            if (cn <= 0 || mx_dot(nd, ngf) <= 0)
                break; /* below the surface: the lobe's lost part */
            /* ks (n+2)/(2pi) cos^n a cos / ((n+1)/(2pi) cos^n a) */
            double g = (m->ns + 2) / (m->ns + 1) * cn / ps;
            for (k = 0; k < 3; k++)
                w[k] = ks[k] * g;
            count_emission = by_mirror = 0;
            after_rough = 1;
            rough++;
            org = p_out;
        } else if (xi < pd + ps + pr) {
            nd = surface_mirror(d, n, ngf);
            for (k = 0; k < 3; k++)
                w[k] = kr[k] * (1 / pr);
            count_emission = 1;
            /* one reflection on a planar mirror straight after a rough
             * vertex: that vertex's mirror next event weighed this branch
             * by kr itself (the expectation of kr / pr taken with
             * probability pr), so a light met next is not counted again;
             * after two or more mirror or glass vertices, or a curved
             * mirror, it is, as without pt_mirror_nee */
            by_mirror = mirrors && after_rough &&
                        x->s->objs[x->s->places[h.obj].obj].planar_mirror;
            after_rough = 0;
            org = p_out;
        } else if (xi < pd + ps + pr + ptr) {
            /* at total internal reflection the kt part is a mirror */
            org = surface_transmit(d, n, ngf, sp.front, m->ri, &nd)
                      ? surface_below(x->s, h.p, ngf)
                      : p_out;
            for (k = 0; k < 3; k++) /* no 1/eta^2 (conventions) */
                w[k] = kt[k] * (1 / ptr);
            count_emission = 1;
            by_mirror = after_rough = 0;
        } else {
            break; /* absorbed */
        }
        for (k = 0; k < 3; k++)
            beta[k] *= w[k];
        if (beta[0] <= 0 && beta[1] <= 0 && beta[2] <= 0)
            break;
        d = nd;
    }
    if (p->max_radiance > 0) /* the optional preview clamp, off by default */
        for (k = 0; k < 3; k++)
            if (out[k] > p->max_radiance)
                out[k] = p->max_radiance;
}
