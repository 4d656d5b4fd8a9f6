/* shade: light transport of the classic ray tracer, RM_DIRECT_LIGHT
 * (thesis ch. 1).
 *
 * Contract: sh_radiance() is a pure function of (scene, frame, ray) plus
 * the caller's counters and random state: the radiance arriving along the
 * ray, from the modified Phong model under point and spot lights with
 * shadow rays (eq. 1.6) and area lights with `shadow_ray_samples`
 * stratified shadow rays each (eq. 2.10), ideal mirror reflection (eq. 1.7) and refraction by Snell's
 * law with total internal reflection (eq. 1.8), recursing up to
 * `recursion` levels; emitters ('lom' materials) show their radiance M/pi
 * on their front side.  Secondary rays start off the surface by an offset
 * that scales with the hit point's magnitude and the scene's size.
 */
#ifndef SHADE_H
#define SHADE_H

#include "mx.h"
#include "rng.h"
#include "scene.h"

typedef struct {
    long rays;        /* every ray cast: camera, secondary, shadow */
    long shadow_rays;
    long tests;       /* ray-triangle tests */
} sh_counters;

void sh_radiance(const sc_scene *s, const sc_frame *fr, mx_vec3 org, mx_vec3 dir, int depth,
                 double out[3], sh_counters *c, rn_state *r);

/* The ray tree's cutoff (ray_weight_cutoff): a mirror or refraction
 * branch of factor k (kr or kt) from a ray of weight `weight` (1 for a
 * camera ray) gets the weight weight * max(k) in *child and is followed
 * (1) unless that falls below the cutoff; with the cutoff 0 every branch
 * with k > 0 is, up to `recursion` (the thesis).  A material with both kr
 * and kt would otherwise double its rays at every level. */
int sh_branch(const sc_scene *s, double weight, const double k[3], double *child);

/* the direct light at a hit (term 3.11): shadow rays to every point and
 * spot light (eq. 1.6) and shadow_ray_samples to every area light
 * (eq. 2.10); n and ngf face the viewer, wo points to it.  Adds to out. */
void sh_direct(const sc_scene *s, const sc_frame *fr, const sc_hit *h, mx_vec3 n, mx_vec3 ngf,
               mx_vec3 wo, const double kd[3], const double ks[3], double ns, double out[3],
               sh_counters *c, rn_state *r);

/* the building blocks, exposed for the analytic tests */
mx_vec3 sh_reflect(mx_vec3 d, mx_vec3 n);
/* refraction of unit d at unit n facing the incoming ray, eta = n_from /
 * n_to; returns 0 on total internal reflection */
int sh_refract(mx_vec3 d, mx_vec3 n, double eta, mx_vec3 *t);
/* the mirror direction of d at n, or at the geometric normal ngf (facing
 * the incoming ray) when the smoothed n would send it into the surface */
mx_vec3 sh_mirror(mx_vec3 d, mx_vec3 n, mx_vec3 ngf);
/* the refracted direction through a surface of index ri, hit on its front
 * or back: 1, or 0 with the mirror direction at total internal reflection */
int sh_transmit(mx_vec3 d, mx_vec3 n, mx_vec3 ngf, int front, double ri, mx_vec3 *t);
/* modified Phong BRDF value (eq. 1.4): kd/pi + ks (n+2)/(2 pi) cos^n alpha,
 * for unit wi (to the light), wo (to the viewer), normal nrm */
void sh_phong(const double kd[3], const double ks[3], double ns, mx_vec3 nrm, mx_vec3 wi,
              mx_vec3 wo, double f[3]);
/* orient a hit toward the ray of direction d: the geometric (*ngf) and
 * smoothed (*n) normals on the side the ray sees; returns 1 on the front */
int sh_facing(const sc_hit *h, mx_vec3 d, mx_vec3 *ngf, mx_vec3 *n);

/* Casts a ray from org along d (counted in c).  1 with *h on a hit; on a
 * miss 0, and bg gets what the ray sees there: the file's background
 * colour with `background 1` (when it has one), else black. */
int sh_cast(const sc_scene *s, const sc_frame *fr, mx_vec3 org, mx_vec3 d, sc_hit *h,
            double bg[3], sh_counters *c);
/* the offset of secondary rays at p */
double sh_offset(const sc_scene *s, mx_vec3 p);

#endif
