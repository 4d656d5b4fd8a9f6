/* bsdf: the material model at a hit, the one place that knows its lobes
 * (thesis ch. 1-3): the modified Phong BRDF (eq. 1.4: a Lambertian
 * diffuse lobe kd / pi and a glossy lobe ks (n+2)/(2 pi) cos^n), the
 * ideal mirror (kr, eq. 1.7) and refraction by Snell's law with total
 * internal reflection (kt, eq. 1.8, no 1/eta^2: conventions).
 *
 * Contract: pure functions of their arguments, safe from many threads.
 * A bsdf record is the material at one point with its texture maps
 * applied (bsdf_at: scene_coefficients); integrators read a lobe only
 * through this header (evaluate, sample a direction, weigh a sample,
 * the Russian roulette between the lobes, the estimators' weights),
 * never the coefficients themselves (make check greps src/transport
 * for them).  Directions are unit vectors; d is the incoming ray's
 * direction, n the smoothed and ngf the geometric normal, both on the
 * side the ray sees (surface_facing), front 1 where it meets the
 * front side.
 */
#ifndef BSDF_H
#define BSDF_H

#include "mx.h"
#include "scene.h"

/* the lobes, in the order of their coefficients */
typedef enum {
    BSDF_DIFFUSE,  /* kd: Lambertian */
    BSDF_GLOSSY,   /* ks: the Phong lobe about the mirror direction */
    BSDF_MIRROR,   /* kr: the ideal mirror */
    BSDF_TRANSMIT, /* kt: refraction (a mirror at total internal reflection) */
    BSDF_LOBES,
    BSDF_ABSORBED = BSDF_LOBES /* bsdf_choose: no lobe, the path ends */
} bsdf_lobe;

typedef struct {
    double k[BSDF_LOBES][3]; /* each lobe's coefficient (after energy conservation) */
    double ns;               /* Phong exponent */
    double ri;               /* index of refraction */
} bsdf;

/* the material of h at its point: its texture map applied */
void bsdf_at(const scene_scene *s, const scene_hit *h, bsdf *b);
/* the material as it is, untextured (per-material questions: which
 * materials scatter specularly, the projection maps) */
void bsdf_of(const scene_material *m, bsdf *b);

/* 1 where lobe l reflects or transmits anything (its mean above 0) */
int bsdf_has(const bsdf *b, bsdf_lobe l);
/* diffuse or glossy: what light sampling and photon estimates see */
int bsdf_rough(const bsdf *b);
/* glossy, mirror or glass: what caustic photons follow (sec. 3.1.2) */
int bsdf_specular(const bsdf *b);
/* the coefficient of lobe l: for the ray tree's branch weights
 * (surface_specular), which weigh a whole ray by kr or kt */
const double *bsdf_coef(const bsdf *b, bsdf_lobe l);

/* ---- directions ------------------------------------------------------------ */

/* the mirror direction of d at n: d - 2 (n.d) n */
mx_vec3 bsdf_reflect(mx_vec3 d, mx_vec3 n);
/* refraction of unit d at unit n facing the incoming ray, eta = n_from /
 * n_to; returns 0 on total internal reflection */
int bsdf_refract(mx_vec3 d, mx_vec3 n, double eta, mx_vec3 *t);
/* the mirror direction of d at n, or at ngf when the smoothed n would
 * send it into the surface */
mx_vec3 bsdf_mirror(mx_vec3 d, mx_vec3 n, mx_vec3 ngf);
/* the refracted direction through a surface of index ri, hit on its
 * front or back: 1, or 0 with the mirror direction at total internal
 * reflection */
int bsdf_transmit(mx_vec3 d, mx_vec3 n, mx_vec3 ngf, int front, double ri, mx_vec3 *t);

/* ---- evaluation and sampling ---------------------------------------------- */

/* the BRDF's value f (eq. 1.4) kd/pi + ks (n+2)/(2 pi) cos^n alpha for
 * unit wi (to the light) and wo (to the viewer) at the normal n; the
 * ideal lobes are deltas and add nothing here */
void bsdf_eval(const bsdf *b, mx_vec3 n, mx_vec3 wi, mx_vec3 wo, double f[3]);
/* the density of the direction wi of bsdf_sample's lobe l (diffuse:
 * cos / pi; glossy: (n+1)/(2 pi) cos^n alpha about the mirror direction
 * of d); 0 for the ideal lobes, whose directions are deltas */
double bsdf_pdf(const bsdf *b, bsdf_lobe l, mx_vec3 d, mx_vec3 n, mx_vec3 wi);

/* a direction sampled in one lobe */
typedef struct {
    bsdf_lobe lobe;
    mx_vec3 wi; /* the new direction */
    double g;   /* f cos / (k pdf): 1, or (n+2)/(n+1) cos for the glossy lobe */
    int below;  /* 1: wi refracts through the surface (starts below it) */
} bsdf_dir;

/* bsdf_sample's flags: the glossy lobe as a perfect mirror (g 1; the
 * photon tracer's caustic_reflection mirror) */
#define BSDF_GLOSSY_AS_MIRROR 1

/* 1 where lobe l's direction takes two random numbers (u1, u2 of
 * bsdf_sample); the ideal lobes take none */
int bsdf_random(bsdf_lobe l, int flags);
/* a direction of lobe l for the incoming d (diffuse: cosine-distributed
 * about n; glossy: the Phong lobe about the mirror direction, mc_phong;
 * mirror and transmit: bsdf_mirror, bsdf_transmit) from u1, u2 in
 * [0, 1): 1, or 0 where a diffuse or glossy direction falls below the
 * surface (n or ngf; the lobe's lost part: the path ends) */
int bsdf_sample(const bsdf *b, bsdf_lobe l, mx_vec3 d, mx_vec3 n, mx_vec3 ngf, int front,
                double u1, double u2, int flags, bsdf_dir *out);

/* ---- the choice between the lobes ------------------------------------------ */

/* Russian roulette over the lobes (sec. 2.8, 3.1.3): each lobe with
 * probability p (its mean), walked in `order`; what is left over absorbs */
typedef struct {
    bsdf_lobe order[BSDF_LOBES];
    double p[BSDF_LOBES]; /* by lobe */
} bsdf_roulette;

/* the walk of every integrator's roulette: diffuse, transmit, mirror,
 * glossy (the photon tracer's since the thesis; the path tracer's before
 * issue 23 went diffuse, glossy, mirror, transmit: the same expectation) */
extern const bsdf_lobe bsdf_order[BSDF_LOBES];

/* the probabilities of b's lobes, walked in order; returns their sum */
double bsdf_roulette_init(bsdf_roulette *rr, const bsdf *b, const bsdf_lobe order[BSDF_LOBES]);
/* every probability over sum (> 0): a lobe always chosen, none absorbs */
void bsdf_roulette_normalise(bsdf_roulette *rr, double sum);
/* the lobe xi in [0, 1) falls in, or BSDF_ABSORBED past them all */
bsdf_lobe bsdf_choose(const bsdf_roulette *rr, double xi);
/* the weight of the sample s of the lobe rr chose: f cos / (pdf p), that
 * is k g / p, so that the choice stays unbiased */
void bsdf_weight(const bsdf *b, const bsdf_roulette *rr, const bsdf_dir *s, double w[3]);

/* ---- the estimators' weights ------------------------------------------------ */

/* lobe l's sample without a choice (each lobe sampled on its own):
 * w = k g */
void bsdf_scale(const bsdf *b, bsdf_lobe l, double g, double w[3]);
/* out += k L: what lobe l reflects of the radiance L along its direction */
void bsdf_add(const bsdf *b, bsdf_lobe l, const double L[3], double out[3]);
/* out += k sum / n: lobe l's estimate from n of its samples whose g L
 * add to sum */
void bsdf_add_mean(const bsdf *b, bsdf_lobe l, const double sum[3], int n, double out[3]);
/* out += kd / pi E: the diffuse lobe's radiance under irradiance E
 * (the photon estimates, eq. 3.8) */
void bsdf_add_irradiance(const bsdf *b, const double E[3], double out[3]);

#endif
