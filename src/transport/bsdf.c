/* The material model (bsdf.h): the lobes of the modified Phong BRDF, the
 * ideal mirror and refraction, their sampling and the roulette between
 * them (thesis sec. 1.4, 1.7-1.8, 2.8, 3.1.3). */
#include "bsdf.h"

#include <math.h>
#include <string.h>

#include "mc.h"

void bsdf_of(const scene_material *m, bsdf *b)
{
    memcpy(b->k[BSDF_DIFFUSE], m->kd, sizeof m->kd);
    memcpy(b->k[BSDF_GLOSSY], m->ks, sizeof m->ks);
    memcpy(b->k[BSDF_MIRROR], m->kr, sizeof m->kr);
    memcpy(b->k[BSDF_TRANSMIT], m->kt, sizeof m->kt);
    b->ns = m->ns;
    b->ri = m->ri;
}

void bsdf_at(const scene_scene *s, const scene_hit *h, bsdf *b)
{
    bsdf_of(&s->mats[h->mat], b);
    /* the texture map sets kd, and with it the energy-conserving ks
     * (sec. 1.8); a new map (specular, opacity) is applied here */
    scene_coefficients(s, h, b->k[BSDF_DIFFUSE], b->k[BSDF_GLOSSY]);
}

int bsdf_has(const bsdf *b, bsdf_lobe l)
{
    return mx_avg3(b->k[l]) > 0;
}

int bsdf_rough(const bsdf *b)
{
    return mx_avg3(b->k[BSDF_DIFFUSE]) + mx_avg3(b->k[BSDF_GLOSSY]) > 0;
}

int bsdf_specular(const bsdf *b)
{
    return bsdf_has(b, BSDF_TRANSMIT) || bsdf_has(b, BSDF_MIRROR) || bsdf_has(b, BSDF_GLOSSY);
}

const double *bsdf_coef(const bsdf *b, bsdf_lobe l)
{
    return b->k[l];
}

/* ---- directions ------------------------------------------------------------ */

mx_vec3 bsdf_reflect(mx_vec3 d, mx_vec3 n)
{
    return mx_sub(d, mx_scale3(n, 2 * mx_dot(n, d))); /* r = d - 2 (N.d) N */
}

int bsdf_refract(mx_vec3 d, mx_vec3 n, double eta, mx_vec3 *t)
{
    double ci = -mx_dot(n, d), k = 1 - eta * eta * (1 - ci * ci);
    if (k < 0)
        return 0; /* total internal reflection */
    *t = mx_norm(mx_add(mx_scale3(d, eta), mx_scale3(n, eta * ci - sqrt(k))));
    return 1;
}

mx_vec3 bsdf_mirror(mx_vec3 d, mx_vec3 n, mx_vec3 ngf)
{
    mx_vec3 r = bsdf_reflect(d, n);
    /* a smoothed normal may send it into the surface: then the flat one */
    return mx_dot(r, ngf) > 0 ? r : bsdf_reflect(d, ngf);
}

int bsdf_transmit(mx_vec3 d, mx_vec3 n, mx_vec3 ngf, int front, double ri, mx_vec3 *t)
{
    /* entering through the front: eta = 1 / ri; leaving: ri */
    if (bsdf_refract(d, n, front ? 1.0 / ri : ri, t) && mx_dot(*t, ngf) < 0)
        return 1;
    *t = bsdf_mirror(d, n, ngf); /* total internal reflection */
    return 0;
}

/* ---- evaluation and sampling ---------------------------------------------- */

void bsdf_eval(const bsdf *b, mx_vec3 n, mx_vec3 wi, mx_vec3 wo, double f[3])
{
    /* eq. 1.4: cos(Theta') between the mirror direction of the light and
     * the direction to the viewer */
    const double *kd = b->k[BSDF_DIFFUSE], *ks = b->k[BSDF_GLOSSY];
    double spec = 0, ns = b->ns;
    int c;
    /* no glossy part (the Lambertian walls of most scenes): no pow, the
     * same value, since ks * spec is 0 there */
    if (ks[0] != 0 || ks[1] != 0 || ks[2] != 0) {
        mx_vec3 r = mx_sub(mx_scale3(n, 2 * mx_dot(n, wi)), wi);
        double ca = mx_dot(r, wo);
        if (ca > 0)
            spec = (ns + 2) / (2 * MX_PI) * pow(ca, ns);
    }
    for (c = 0; c < 3; c++)
        f[c] = kd[c] * (1 / MX_PI) + ks[c] * spec; /* a constant product, not a division */
}

double bsdf_pdf(const bsdf *b, bsdf_lobe l, mx_vec3 d, mx_vec3 n, mx_vec3 wi)
{
    double c = mx_dot(n, wi);
    if (l == BSDF_DIFFUSE)
        return c > 0 ? c / MX_PI : 0;
    if (l == BSDF_GLOSSY)
        return mc_phong_pdf(bsdf_reflect(d, n), b->ns, wi);
    return 0;
}

int bsdf_random(bsdf_lobe l, int flags)
{
    return l == BSDF_DIFFUSE || (l == BSDF_GLOSSY && !(flags & BSDF_GLOSSY_AS_MIRROR));
}

int bsdf_sample(const bsdf *b, bsdf_lobe l, mx_vec3 d, mx_vec3 n, mx_vec3 ngf, int front,
                double u1, double u2, int flags, bsdf_dir *out)
{
    double c;
    out->lobe = l;
    out->g = 1;
    out->below = 0;
    switch (l) {
    case BSDF_DIFFUSE: /* p = cos / pi: f cos / p = kd */
        out->wi = mc_cosine(n, u1, u2);
        return mx_dot(out->wi, ngf) > 0; /* a smoothed normal pointed it into the surface */
    case BSDF_GLOSSY:
        if (flags & BSDF_GLOSSY_AS_MIRROR) {
            out->wi = bsdf_mirror(d, n, ngf);
            return 1;
        }
        /* ks (n+2)/(2pi) cos^n a cos / ((n+1)/(2pi) cos^n a) (mc_phong) */
        out->wi = mc_phong(bsdf_reflect(d, n), b->ns, u1, u2);
        c = mx_dot(out->wi, n);
        out->g = c * (b->ns + 2) / (b->ns + 1);
        /* below the surface: the lobe's lost part */
        return c > 0 && mx_dot(out->wi, ngf) > 0;
    case BSDF_MIRROR: /* eq. 1.7 */
        out->wi = bsdf_mirror(d, n, ngf);
        return 1;
    case BSDF_TRANSMIT: /* eq. 1.8; at total internal reflection the kt part is a mirror */
        out->below = bsdf_transmit(d, n, ngf, front, b->ri, &out->wi);
        return 1;
    default:
        return 0;
    }
}

/* ---- the choice between the lobes ------------------------------------------ */

const bsdf_lobe bsdf_order[BSDF_LOBES] = {BSDF_DIFFUSE, BSDF_TRANSMIT, BSDF_MIRROR, BSDF_GLOSSY};

double bsdf_roulette_init(bsdf_roulette *rr, const bsdf *b, const bsdf_lobe order[BSDF_LOBES])
{
    double sum = 0;
    int i;
    for (i = 0; i < BSDF_LOBES; i++) {
        rr->order[i] = order[i];
        rr->p[i] = mx_avg3(b->k[i]);
    }
    for (i = 0; i < BSDF_LOBES; i++)
        sum += rr->p[order[i]];
    return sum;
}

void bsdf_roulette_normalise(bsdf_roulette *rr, double sum)
{
    double is = 1 / sum; /* one division, not four */
    int i;
    for (i = 0; i < BSDF_LOBES; i++)
        rr->p[i] *= is;
}

bsdf_lobe bsdf_choose(const bsdf_roulette *rr, double xi)
{
    double c = 0;
    int i;
    for (i = 0; i < BSDF_LOBES; i++) {
        c += rr->p[rr->order[i]];
        if (xi < c)
            return rr->order[i];
    }
    return BSDF_ABSORBED;
}

void bsdf_weight(const bsdf *b, const bsdf_roulette *rr, const bsdf_dir *s, double w[3])
{
    const double *k = b->k[s->lobe];
    double f = s->g / rr->p[s->lobe]; /* one division, not three */
    int c;
    for (c = 0; c < 3; c++)
        w[c] = k[c] * f;
}

/* ---- the estimators' weights ------------------------------------------------ */

void bsdf_scale(const bsdf *b, bsdf_lobe l, double g, double w[3])
{
    int c;
    for (c = 0; c < 3; c++)
        w[c] = b->k[l][c] * g;
}

void bsdf_add(const bsdf *b, bsdf_lobe l, const double L[3], double out[3])
{
    int c;
    for (c = 0; c < 3; c++)
        out[c] += b->k[l][c] * L[c];
}

void bsdf_add_mean(const bsdf *b, bsdf_lobe l, const double sum[3], int n, double out[3])
{
    int c;
    for (c = 0; c < 3; c++)
        out[c] += b->k[l][c] * sum[c] / n;
}

void bsdf_add_irradiance(const bsdf *b, const double E[3], double out[3])
{
    int c;
    for (c = 0; c < 3; c++)
        out[c] += b->k[BSDF_DIFFUSE][c] / MX_PI * E[c];
}
