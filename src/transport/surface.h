/* surface: what every integrator does where a ray meets a surface: facing,
 * the material at the hit, spawn points, shadow rays, light sampling and
 * the mirror-and-refraction step of the ray tree (thesis ch. 1-2).
 *
 * Contract: pure functions of their arguments plus the caller's counters
 * and random state, safe from many threads.  The material model (the
 * modified Phong BRDF, eq. 1.4, with ideal mirror reflection, eq. 1.7,
 * and refraction, eq. 1.8) is bsdf.h's: a surface_point carries its
 * record with the textures applied, and this layer reads the lobes only
 * through it.  Secondary rays start off the surface by an offset that scales with the
 * hit point's magnitude and the scene's size (surface_above/below).
 * Direct light is shadow rays to every point and spot light (eq. 1.6),
 * shadow_ray_samples stratified ones to every area light (eq. 2.10) and to
 * the environment (each part of the BRDF by its own samples); next-event
 * estimation picks one light in proportion to its power, directly or
 * through its exact image in a planar mirror (surface_mirror_event).  Parameters are
 * read from the options once (surface_params_init); hot code reads them,
 * never the options.
 */
#ifndef SURFACE_H
#define SURFACE_H

#include <signal.h>

#include "bsdf.h"
#include "cfg.h"
#include "mx.h"
#include "rng.h"
#include "scene.h"

typedef struct {
    long rays; /* every ray cast: camera, secondary, shadow */
    long shadow_rays;
    long tests;     /* ray-triangle tests */
    long tree_cuts; /* ray-tree branches cut for SURFACE_TREE_RAYS (surface_specular) */
} surface_counters;

/* The rays one camera ray's ray tree may cast (itself included): a
 * material with both kr and kt doubles the rays at every level, and
 * profile thesis (ray_weight_cutoff 0) follows them by depth alone, up to
 * recursion 1000.  2^14: a full binary tree of 13 levels fits, the
 * thesis' scenes never come near (at most 15 rays at recursion 3), and a
 * frame of such trees still ends (doc/manual.md, Recursion). */
#define SURFACE_TREE_RAYS 16384

typedef struct {
    int shadow_samples; /* shadow_ray_samples: per area light, per part of the environment */
    int recursion;      /* levels of mirror reflection and refraction */
    double cutoff;      /* ray_weight_cutoff */
    /* NULL, or one entry per light (the point lights, the area lights,
     * then the environment: surface_light_index): non-zero where direct
     * light casts no shadow ray to it, the lights RM_AUTO's pilot found
     * to add nothing the frame can show (render/pilot.h), or those it
     * measures apart */
    const unsigned char *light_off;
} surface_params;

/* the entry of light i of surface_params.light_off: point light i, area
 * light nlights + i, the environment nlights + nareas */
#define SURFACE_LIGHT_ENV(s) ((s)->nlights + (s)->nareas)

void surface_params_init(surface_params *p, const cfg_options *o);

/* what the functions below read: the scene, the frame, the parameters,
 * and the render's cancel flag (render_options.cancel; may be NULL): once
 * it is non-zero every ray cast through this layer misses and every
 * shadow ray is blocked, so that whatever an integrator is doing (a ray
 * tree, a million shadow samples, a gather) ends within a few rays; the
 * frame is abandoned, its pixels are not used */
typedef struct {
    const scene_scene *s;
    const scene_frame *fr;
    const surface_params *p;
    const volatile sig_atomic_t *cancel;
} surface_ctx;

/* 1 when the render was asked to stop (x->cancel set) */
static inline int surface_cancelled(const surface_ctx *x)
{
    return x->cancel && *x->cancel;
}

/* a hit as shading sees it (surface_at) */
typedef struct {
    const scene_material *m;
    mx_vec3 p;      /* the hit point */
    mx_vec3 d, wo;  /* the ray's unit direction, and -d: towards the viewer */
    mx_vec3 n, ngf; /* smoothed and geometric normals on the side the ray sees */
    int front;      /* the ray meets the front (counter-clockwise) side */
    bsdf b;         /* the material at the point, its texture applied (bsdf_at) */
    mx_vec3 above;  /* the point every ray leaves it from on the side seen */
    int glows;      /* self-illumination seen on this side (scene_glow) ... */
    double glow[3]; /* ... its radiance, which camera rays and mirrors show */
} surface_point;

/* h seen along the unit direction d */
void surface_at(const scene_scene *s, const scene_hit *h, mx_vec3 d, surface_point *sp);

/* Casts a ray from org along d (counted in c).  1 with *h on a hit; on a
 * miss 0, and bg gets what the ray sees there (scene_background); 0 with
 * bg black, casting nothing, once the render is cancelled. */
int surface_cast(const surface_ctx *x, mx_vec3 org, mx_vec3 d, scene_hit *h, double bg[3],
                 surface_counters *c);

/* the offset of secondary rays at p, and the points off the surface on
 * the side n points to (above) and the other (below) */
double surface_offset(const scene_scene *s, mx_vec3 p);
mx_vec3 surface_above(const scene_scene *s, mx_vec3 p, mx_vec3 n);
mx_vec3 surface_below(const scene_scene *s, mx_vec3 p, mx_vec3 n);

/* orient a hit toward the ray of direction d: the geometric (*ngf) and
 * smoothed (*n) normals on the side the ray sees; returns 1 on the front */
int surface_facing(const scene_hit *h, mx_vec3 d, mx_vec3 *ngf, mx_vec3 *n);

/* the direct light at sp (term 3.11): shadow rays to every point and spot
 * light (eq. 1.6), shadow_samples to every area light (eq. 2.10) and to
 * the environment; adds to out */
void surface_direct(const surface_ctx *x, const surface_point *sp, double out[3],
                    surface_counters *c, rng_state *r);

/* a point on a light chosen for next-event estimation */
typedef struct {
    mx_vec3 x;    /* the light's position, or the point on its surface */
    mx_vec3 n;    /* area lights: the front normal there */
    double le[3]; /* area: radiance M/pi; point: intensity Phi/(4 pi) (spot cone applied) */
    double pdf;   /* probability of the choice: times 1/area for area lights */
    int point;    /* 1: a point light (le is an intensity, no n) */
} surface_light_sample;

/* next-event estimation: chooses a light with probability proportional
 * to its power (u0) and a uniform point on it (u1, u2), as seen from p.
 * Returns 0 when the scene has no light with power. */
int surface_sample_light(const scene_scene *s, const scene_frame *fr, double u0, double u1,
                         double u2, mx_vec3 p, surface_light_sample *out);
/* one light chosen in proportion to its power (u[0]), a point on it
 * (u[1], u[2]), its BRDF-weighted light at sp times beta by a shadow ray,
 * added to out (the path tracer's next event) */
void surface_next_event(const surface_ctx *x, const surface_point *sp, const double beta[3],
                        const double u[3], double out[3], surface_counters *c);

/* next-event estimation through one planar mirror (scene_frame.mirrors):
 * a mirror chosen uniformly (u[0]; the estimate times their number), a
 * light and a point on it as surface_sample_light chooses them (u[1],
 * u[2], u[3]), reflected in the mirror's plane; where the way from sp to
 * that image meets the mirror first and the reflected way to the light is
 * clear, kr times the light's BRDF-weighted contribution from the image
 * (Le cos_l / |p - y'|^2: the mirror image of the light is exact through
 * a plane) times beta, added to out.  Two rays (counted in c: the one to
 * the mirror, and the shadow ray from it); none where the choices cannot
 * connect (the light behind the mirror's plane, the way missing its
 * box).  Paths that reach a light by one reflection on a planar mirror
 * after a diffuse or glossy vertex must then not count its emission. */
void surface_mirror_event(const surface_ctx *x, const surface_point *sp, const double beta[3],
                          const double u[4], double out[3], surface_counters *c);

/* The ray tree's cutoff (ray_weight_cutoff): a mirror or refraction
 * branch of factor k (kr or kt) from a ray of weight `weight` (1 for a
 * camera ray) gets the weight weight * max(k) in *child and is followed
 * (1) unless that falls below the cutoff; with the cutoff 0 every branch
 * with k > 0 is, up to `recursion` (the thesis).  A material with both kr
 * and kt would otherwise double its rays at every level. */
int surface_branch(const surface_params *p, double weight, const double k[3], double *child);

/* what the integrator sees along a mirror or refraction ray: its own
 * radiance from org along dir at that depth and weight (user: its state),
 * casting at most `budget` rays of the ray tree (>= 1: this one and its
 * branches); returns the rays it cast */
typedef long (*surface_trace)(void *user, mx_vec3 org, mx_vec3 dir, int depth, double weight,
                              long budget, double out[3]);
/* The specular step of the ray tree, below `recursion` levels: the
 * refracted ray (kt, eq. 1.8, no 1/eta^2), or at total internal
 * reflection kt added to the mirror's kr, and the mirror ray (kr, eq.
 * 1.7), each traced by `trace` where surface_branch lets it; adds to out.
 * The branches share `budget` rays (the tree below this point: a camera
 * ray's tree starts with SURFACE_TREE_RAYS), the refracted ray its part
 * in proportion to the two weights, the mirror ray what it leaves: a tree
 * that fits is the thesis' tree to the bit, and one that does not keeps
 * its heavier branches deeper; a branch left less than one ray is cut
 * (counted in c->tree_cuts).  Returns the rays cast below this point. */
long surface_specular(const surface_ctx *x, const surface_point *sp, int depth, double weight,
                      long budget, surface_trace trace, void *user, surface_counters *c,
                      double out[3]);

#endif
