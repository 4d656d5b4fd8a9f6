/* RM_DIRECT_LIGHT: Whitted-style recursion over the modified Phong model
 * (thesis sec. 1.4-1.6). */
#include "shade.h"

#include <math.h>
#include <string.h>

#include "mc.h"

mx_vec3 sh_reflect(mx_vec3 d, mx_vec3 n)
{
    return mx_sub(d, mx_scale3(n, 2 * mx_dot(n, d))); /* r = d - 2 (N.d) N */
}

int sh_refract(mx_vec3 d, mx_vec3 n, double eta, mx_vec3 *t)
{
    double ci = -mx_dot(n, d), k = 1 - eta * eta * (1 - ci * ci);
    if (k < 0)
        return 0; /* total internal reflection */
    *t = mx_norm(mx_add(mx_scale3(d, eta), mx_scale3(n, eta * ci - sqrt(k))));
    return 1;
}

mx_vec3 sh_mirror(mx_vec3 d, mx_vec3 n, mx_vec3 ngf)
{
    mx_vec3 r = sh_reflect(d, n);
    /* a smoothed normal may send it into the surface: then the flat one */
    return mx_dot(r, ngf) > 0 ? r : sh_reflect(d, ngf);
}

int sh_transmit(mx_vec3 d, mx_vec3 n, mx_vec3 ngf, int front, double ri, mx_vec3 *t)
{
    /* entering through the front: eta = 1 / ri; leaving: ri */
    if (sh_refract(d, n, front ? 1.0 / ri : ri, t) && mx_dot(*t, ngf) < 0)
        return 1;
    *t = sh_mirror(d, n, ngf); /* total internal reflection */
    return 0;
}

void sh_phong(const double kd[3], const double ks[3], double ns, mx_vec3 nrm, mx_vec3 wi,
              mx_vec3 wo, double f[3])
{
    /* eq. 1.4: cos(Theta') between the mirror direction of the light and
     * the direction to the viewer */
    mx_vec3 r = mx_sub(mx_scale3(nrm, 2 * mx_dot(nrm, wi)), wi);
    double ca = mx_dot(r, wo), spec = 0;
    int c;
    if (ca > 0)
        spec = (ns + 2) / (2 * MX_PI) * pow(ca, ns);
    for (c = 0; c < 3; c++)
        f[c] = kd[c] / MX_PI + ks[c] * spec;
}

int sh_facing(const sc_hit *h, mx_vec3 d, mx_vec3 *ngf, mx_vec3 *n)
{
    /* shade the side the ray sees */
    int front = mx_dot(h->ng, d) < 0;
    *ngf = front ? h->ng : mx_scale3(h->ng, -1);
    *n = front ? h->ns : mx_scale3(h->ns, -1);
    return front;
}

int sh_cast(const sc_scene *s, const sc_frame *fr, mx_vec3 org, mx_vec3 d, sc_hit *h,
            double bg[3], sh_counters *c)
{
    c->rays++;
    if (sc_intersect(s, fr, org, d, 0, HUGE_VAL, h, &c->tests))
        return 1;
    sc_background(s, bg);
    return 0;
}

double sh_offset(const sc_scene *s, mx_vec3 p)
{
    /* relative to the point's magnitude (the rounding of a hit point grows
     * with it) and to the scene's size: scenes scaled by 1e-4 or 1e5, or
     * moved far from the origin, keep the same clearance */
    double m = fmax(fabs(p.x), fmax(fabs(p.y), fabs(p.z)));
    return KD_EPS * (m + s->extent);
}

static void direct_point_lights(const sc_scene *s, const sc_frame *fr, const sc_hit *h,
                                mx_vec3 n, mx_vec3 ngf, mx_vec3 wo, const double kd[3],
                                const double ks[3], double ns, double out[3], sh_counters *c)
{
    int i, k;
    mx_vec3 p = mx_add(h->p, mx_scale3(ngf, sh_offset(s, h->p)));
    for (i = 0; i < s->nlights; i++) {
        const sc_light_state *l = &fr->lights[i];
        mx_vec3 L = mx_sub(l->position, p), wi;
        double r2 = mx_dot(L, L), cosn, spot, f[3];
        if (!s->lights[i].on || !(r2 > 0))
            continue;
        wi = mx_scale3(L, 1 / sqrt(r2));
        cosn = mx_dot(n, wi);
        /* light behind the shading normal, or behind the surface itself */
        if (cosn <= 0 || mx_dot(ngf, wi) <= 0)
            continue;
        spot = sc_spot_factor(s, fr, i, wi);
        if (spot <= 0)
            continue;
        c->rays++;
        c->shadow_rays++;
        /* V(x, j) of eq. 1.6: anything between the point and the light */
        if (sc_occluded(s, fr, p, L, 0, 1 - KD_EPS, &c->tests))
            continue;
        sh_phong(kd, ks, ns, n, wi, wo, f);
        for (k = 0; k < 3; k++) /* eq. 1.4: cos(Theta) Phi / (4 pi r^2) */
            out[k] += f[k] * cosn * l->power[k] / (4 * MX_PI * r2) * spot;
    }
}

/* eq. 2.10 with p(x') = 1/A: (A/M) sum f_r V Le cos(theta) cos(theta') / r^2
 * over M = shadow_ray_samples stratified points of each area light */
static void direct_area_lights(const sc_scene *s, const sc_frame *fr, const sc_hit *h, mx_vec3 n,
                               mx_vec3 ngf, mx_vec3 wo, const double kd[3], const double ks[3],
                               double ns, double out[3], sh_counters *c, rn_state *r)
{
    int i, j, k, m = s->opt.shadow_ray_samples;
    mx_vec3 p = mx_add(h->p, mx_scale3(ngf, sh_offset(s, h->p)));
    for (i = 0; i < s->nareas; i++) {
        const sc_area_state *a = &fr->areas[i];
        double sum[3] = {0, 0, 0};
        if (!a->visible)
            continue;
        for (j = 0; j < m; j++) {
            double u1, u2, j1 = rn_uniform(r), j2 = rn_uniform(r), r2, cosn, cosl, f[3];
            mx_vec3 x, nl, d, wi;
            mc_stratum(j, m, j1, j2, &u1, &u2);
            sc_area_point(a, u1, u2, &x, &nl);
            d = mx_sub(x, p);
            r2 = mx_dot(d, d);
            if (!(r2 > 0))
                continue;
            wi = mx_scale3(d, 1 / sqrt(r2));
            cosn = mx_dot(n, wi);
            cosl = -mx_dot(nl, wi); /* emits from its front only */
            if (cosn <= 0 || cosl <= 0 || mx_dot(ngf, wi) <= 0)
                continue;
            c->rays++;
            c->shadow_rays++;
            if (sc_occluded(s, fr, p, d, 0, 1 - KD_EPS, &c->tests))
                continue;
            sh_phong(kd, ks, ns, n, wi, wo, f);
            for (k = 0; k < 3; k++)
                sum[k] += f[k] * a->exitance[k] / MX_PI * cosn * cosl / r2;
        }
        for (k = 0; k < 3; k++)
            out[k] += a->area / m * sum[k];
    }
}

/* a uniform environment (sc_scene.env), each part of the BRDF sampled by
 * its own shadow_ray_samples stratified directions that nothing blocks:
 * the diffuse part by cosine-distributed ones (p = cos / pi: each adds
 * kd L), the glossy part by the Phong lobe (each adds ks (n+2)/(n+1)
 * cos L, as the path tracer's lobe sample); a cosine sample alone would
 * find a narrow highlight only by chance */
static void direct_environment(const sc_scene *s, const sc_frame *fr, const sc_hit *h,
                               mx_vec3 n, mx_vec3 ngf, mx_vec3 wo, const double kd[3],
                               const double ks[3], double ns, double out[3], sh_counters *c,
                               rn_state *r)
{
    int j, k, part, m = s->opt.shadow_ray_samples;
    mx_vec3 p = mx_add(h->p, mx_scale3(ngf, sh_offset(s, h->p)));
    mx_vec3 axis = sh_reflect(mx_scale3(wo, -1), n);
    double sum[3] = {0, 0, 0};
    for (part = 0; part < 2; part++) {
        const double *k3 = part ? ks : kd;
        if (!(k3[0] > 0 || k3[1] > 0 || k3[2] > 0))
            continue;
        for (j = 0; j < m; j++) {
            double u1, u2, j1 = rn_uniform(r), j2 = rn_uniform(r), w = 1;
            mx_vec3 wi;
            mc_stratum(j, m, j1, j2, &u1, &u2);
            if (part) {
                wi = mc_phong(axis, ns, u1, u2);
                w = mx_dot(wi, n) * (ns + 2) / (ns + 1);
            } else {
                wi = mc_cosine(n, u1, u2);
            }
            if (mx_dot(ngf, wi) <= 0 || mx_dot(n, wi) <= 0)
                continue;
            c->rays++;
            c->shadow_rays++;
            if (sc_occluded(s, fr, p, wi, 0, HUGE_VAL, &c->tests))
                continue;
            for (k = 0; k < 3; k++)
                sum[k] += k3[k] * w;
        }
    }
    for (k = 0; k < 3; k++)
        out[k] += s->env[k] * sum[k] / m;
}

void sh_direct(const sc_scene *s, const sc_frame *fr, const sc_hit *h, mx_vec3 n, mx_vec3 ngf,
               mx_vec3 wo, const double kd[3], const double ks[3], double ns, double out[3],
               sh_counters *c, rn_state *r)
{
    direct_point_lights(s, fr, h, n, ngf, wo, kd, ks, ns, out, c);
    direct_area_lights(s, fr, h, n, ngf, wo, kd, ks, ns, out, c, r);
    if (s->has_env)
        direct_environment(s, fr, h, n, ngf, wo, kd, ks, ns, out, c, r);
}

int sh_branch(const sc_scene *s, double weight, const double k[3], double *child)
{
    double m = fmax(k[0], fmax(k[1], k[2]));
    *child = weight * m;
    /* ray_weight_cutoff 0 (profile thesis): the thesis' recursion by depth alone */
    return m > 0 && !(*child < s->opt.ray_weight_cutoff);
}

/* sh_radiance with the weight of this ray's branch of the ray tree: the
 * product of the kr and kt factors (their largest channel) along it */
static void trace(const sc_scene *s, const sc_frame *fr, mx_vec3 org, mx_vec3 dir, int depth,
                  double weight, double out[3], sh_counters *c, rn_state *r)
{
    sc_hit h;
    const sc_material *m;
    mx_vec3 d = mx_norm(dir), wo, n, ngf;
    double kd[3], ks[3], w;
    int front, k;
    out[0] = out[1] = out[2] = 0;
    if (!sh_cast(s, fr, org, d, &h, out, c))
        return;
    m = &s->mats[h.mat];
    wo = mx_scale3(d, -1);
    front = sh_facing(&h, d, &ngf, &n);
    if (m->is_light && front)
        for (k = 0; k < 3; k++)
            out[k] += m->emit[k] / MX_PI; /* Lambertian emitter: Le = M / pi */
    sc_coefficients(s, &h, kd, ks);
    if (kd[0] + kd[1] + kd[2] + ks[0] + ks[1] + ks[2] > 0)
        sh_direct(s, fr, &h, n, ngf, wo, kd, ks, m->ns, out, c, r);
    if (depth >= s->opt.recursion)
        return;
    {
        double kr[3], kt[3];
        int mirror, glass;
        memcpy(kr, m->kr, sizeof kr);
        memcpy(kt, m->kt, sizeof kt);
        mirror = kr[0] > 0 || kr[1] > 0 || kr[2] > 0;
        glass = kt[0] > 0 || kt[1] > 0 || kt[2] > 0;
        if (glass) {
            double L[3];
            mx_vec3 t;
            if (sh_transmit(d, n, ngf, front, m->ri, &t)) {
                mx_vec3 p = mx_sub(h.p, mx_scale3(ngf, sh_offset(s, h.p)));
                if (sh_branch(s, weight, kt, &w)) {
                    trace(s, fr, p, t, depth + 1, w, L, c, r);
                    for (k = 0; k < 3; k++) /* eq. 1.8, no 1/eta^2 (conventions) */
                        out[k] += kt[k] * L[k];
                }
            } else {
                /* total internal reflection: the kt part is a mirror */
                for (k = 0; k < 3; k++)
                    kr[k] += kt[k];
                mirror = 1;
            }
        }
        if (mirror && sh_branch(s, weight, kr, &w)) {
            mx_vec3 rd = sh_mirror(d, n, ngf), p = mx_add(h.p, mx_scale3(ngf, sh_offset(s, h.p)));
            double L[3];
            trace(s, fr, p, rd, depth + 1, w, L, c, r);
            for (k = 0; k < 3; k++) /* eq. 1.7 */
                out[k] += kr[k] * L[k];
        }
    }
}

void sh_radiance(const sc_scene *s, const sc_frame *fr, mx_vec3 org, mx_vec3 dir, int depth,
                 double out[3], sh_counters *c, rn_state *r)
{
    trace(s, fr, org, dir, depth, 1.0, out, c, r);
}
