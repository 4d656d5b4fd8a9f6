#include "pt.h"

#include <math.h>
#include <string.h>

#include "mc.h"

/* bounces before the roulette may end a path: the first vertices carry
 * most of the image, and ending them early only adds variance */
#define RR_START 3
/* A hard cap on path length: a ray caught by total internal reflection in
 * a glass sphere, or between two perfect mirrors, keeps its weight forever.
 * Paths this long carry nothing measurable in any real scene; the cap is
 * the one, documented, source of bias. */
#define MAX_DEPTH 256

static double avg3(const double v[3]) { return (v[0] + v[1] + v[2]) / 3; }

/* one light, chosen by power, for the non-delta part of the BRDF */
static void next_event(const scene_scene *s, const scene_frame *fr, mx_vec3 p, mx_vec3 n, mx_vec3 ngf,
                       mx_vec3 wo, const double kd[3], const double ks[3], double ns,
                       const double beta[3], double out[3], surface_counters *c, rng_state *r)
{
    surface_light_sample ls;
    double u0 = rng_uniform(r), u1 = rng_uniform(r), u2 = rng_uniform(r), r2, cosn, g, f[3];
    mx_vec3 d, wi;
    int k;
    if (!surface_sample_light(s, fr, u0, u1, u2, p, &ls))
        return;
    d = mx_sub(ls.x, p);
    r2 = mx_dot(d, d);
    if (!(r2 > 0) || !(ls.pdf > 0))
        return;
    wi = mx_scale3(d, 1 / sqrt(r2));
    cosn = mx_dot(n, wi);
    if (cosn <= 0 || mx_dot(ngf, wi) <= 0)
        return;
    if (ls.point) {
        g = cosn / r2; /* I cos / r^2 */
    } else {
        double cosl = -mx_dot(ls.n, wi); /* the emitter's front only */
        if (cosl <= 0)
            return;
        g = cosn * cosl / r2; /* eq. 2.9 */
    }
    if (ls.le[0] <= 0 && ls.le[1] <= 0 && ls.le[2] <= 0)
        return;
    c->rays++;
    c->shadow_rays++;
    if (scene_occluded(s, fr, p, d, 0, 1 - KD_EPS, &c->tests))
        return;
    surface_phong(kd, ks, ns, n, wi, wo, f);
    for (k = 0; k < 3; k++)
        out[k] += beta[k] * f[k] * ls.le[k] * g / ls.pdf;
}

void pt_radiance(const scene_scene *s, const scene_frame *fr, mx_vec3 org, mx_vec3 dir, double out[3],
                 surface_counters *c, rng_state *r)
{
    double beta[3] = {1, 1, 1};
    int depth, k, count_emission = 1;
    mx_vec3 d = mx_norm(dir);
    out[0] = out[1] = out[2] = 0;
    for (depth = 0; depth < MAX_DEPTH; depth++) {
        scene_hit h;
        const scene_material *m;
        mx_vec3 wo, n, ngf, p_out, p_in, nd;
        double kd[3], ks[3], kt[3], kr[3], pd, ps, pr, ptr, sum, xi, w[3], bg[3];
        int front;
        if (!surface_cast(s, fr, org, d, &h, bg, c)) {
            /* camera rays and those after mirrors and glass see the
             * background; after a diffuse or glossy bounce, the sky (no
             * next event samples it) */
            if (!count_emission)
                scene_environment(s, bg);
            for (k = 0; k < 3; k++)
                out[k] += beta[k] * bg[k];
            break;
        }
        m = &s->mats[h.mat];
        wo = mx_scale3(d, -1);
        front = surface_facing(&h, d, &ngf, &n);
        /* emission: only where next-event estimation could not reach it
         * (camera rays and after mirror or refraction) */
        if (m->is_light && front && count_emission)
            for (k = 0; k < 3; k++)
                out[k] += beta[k] * m->emit[k] / MX_PI;
        scene_coefficients(s, &h, kd, ks);
        memcpy(kt, m->kt, sizeof kt);
        memcpy(kr, m->kr, sizeof kr);
        p_out = mx_add(h.p, mx_scale3(ngf, surface_offset(s, h.p)));
        p_in = mx_sub(h.p, mx_scale3(ngf, surface_offset(s, h.p)));
        if (avg3(kd) + avg3(ks) > 0)
            next_event(s, fr, p_out, n, ngf, wo, kd, ks, m->ns, beta, out, c, r);
        /* Russian roulette on the channel averages (sec. 2.8); the chosen
         * branch is divided by its probability, so it stays unbiased */
        pd = avg3(kd);
        ps = avg3(ks);
        pr = avg3(kr);
        ptr = avg3(kt);
        sum = pd + ps + pr + ptr;
        if (!(sum > 0))
            break;
        if (depth < RR_START || sum > 1) { /* no termination yet: normalise */
            pd /= sum;
            ps /= sum;
            pr /= sum;
            ptr /= sum;
        }
        xi = rng_uniform(r);
        if (xi < pd) {
            nd = mc_cosine(n, rng_uniform(r), rng_uniform(r));
            if (mx_dot(nd, ngf) <= 0)
                break; /* a smoothed normal pointed it into the surface */
            for (k = 0; k < 3; k++) /* kd/pi cos / (cos/pi) = kd */
                w[k] = kd[k] / pd;
            count_emission = 0;
            org = p_out;
        } else if (xi < pd + ps) {
            mx_vec3 axis = surface_reflect(d, n);
            double u1 = rng_uniform(r), u2 = rng_uniform(r), cn;
            nd = mc_phong(axis, m->ns, u1, u2);
            cn = mx_dot(nd, n);
            if (cn <= 0 || mx_dot(nd, ngf) <= 0)
                break; /* below the surface: the lobe's lost part */
            /* ks (n+2)/(2pi) cos^n a cos / ((n+1)/(2pi) cos^n a) */
            for (k = 0; k < 3; k++)
                w[k] = ks[k] * (m->ns + 2) / (m->ns + 1) * cn / ps;
            count_emission = 0;
            org = p_out;
        } else if (xi < pd + ps + pr) {
            nd = surface_mirror(d, n, ngf);
            for (k = 0; k < 3; k++)
                w[k] = kr[k] / pr;
            count_emission = 1;
            org = p_out;
        } else if (xi < pd + ps + pr + ptr) {
            /* at total internal reflection the kt part is a mirror */
            org = surface_transmit(d, n, ngf, front, m->ri, &nd) ? p_in : p_out;
            for (k = 0; k < 3; k++) /* no 1/eta^2 (conventions) */
                w[k] = kt[k] / ptr;
            count_emission = 1;
        } else {
            break; /* absorbed */
        }
        for (k = 0; k < 3; k++)
            beta[k] *= w[k];
        if (beta[0] <= 0 && beta[1] <= 0 && beta[2] <= 0)
            break;
        d = nd;
    }
    if (s->opt.max_radiance > 0) /* the optional preview clamp, off by default */
        for (k = 0; k < 3; k++)
            if (out[k] > s->opt.max_radiance)
                out[k] = s->opt.max_radiance;
}
