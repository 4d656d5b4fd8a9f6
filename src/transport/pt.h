/* pt: the path tracer, RM_PATH_TRACING (thesis sec. 2.8, Algorithm 3) --
 * the reference every faster mode is measured against.
 *
 * Contract: pt_radiance() returns one unbiased sample of the radiance along
 * the ray for the material model of this renderer (modified Phong,
 * eq. 2.1, plus ideal mirror and refraction): next-event estimation to one
 * light chosen in proportion to its power, BRDF-sampled continuation with
 * the component (diffuse, glossy, mirror, refraction) chosen by Russian
 * roulette on the channel-averaged coefficients (sec. 2.8), emission
 * counted only where next-event estimation could not have found it (with
 * pt_mirror_nee also one through the image of a light in a planar mirror,
 * surface_mirror_event, so that a light seen after a rough vertex and
 * one reflection on such a mirror is not counted again), and
 * path termination by the same roulette after three diffuse or glossy
 * bounces (mirror and glass vertices not counted), or from the ninth
 * vertex of any kind on.  With split k > 1 (pt_split) the path goes on
 * from its first diffuse or glossy vertex, after that vertex's next
 * events, as k branches of weight 1/k, branch b taking the sampler's
 * sample index * k + b from there on (sampler_branch).  No
 * clamping unless max_radiance > 0.  Pure apart from the counters and the
 * caller's random state.
 */
#ifndef PT_H
#define PT_H

#include "cfg.h"
#include "mx.h"
#include "rng.h"
#include "surface.h"

typedef struct {
    double max_radiance; /* > 0: a path's radiance is clamped there (biased); 0: not */
    int sampler;         /* rng.h's SAMPLER_*: the numbers of the paths */
    int mirror_nee;      /* pt_mirror_nee: next events through planar mirrors too */
    int split;           /* pt_split: branches at a path's first diffuse or glossy vertex */
} pt_params;

void pt_params_init(pt_params *p, const cfg_options *o);
/* the options this integrator reads (integrator.h's idle options): those
 * of pt_params_init and path_samples, the scheduler's passes of an
 * integrator of paths.  max_radiance, read too, is not listed: the
 * driver notes its clamp in every mode, and a warning beside that note
 * would change those runs' messages (left for a change of its own) */
extern const char *const pt_keys[];

void pt_radiance(const surface_ctx *x, const pt_params *p, mx_vec3 org, mx_vec3 dir,
                 double out[3], surface_counters *c, sampler *smp);

/* pt_split 0 (automatic): a pilot of a few pixels, each two paths split in
 * two, measures the relMSE-weighted variance of a path's part before its
 * first rough vertex (v_first) and of a branch after it (v_branch), and
 * their costs in rays; pt_pilot_split is then the number of branches
 * (1 .. PT_SPLIT_MAX) whose error x cost is least.  The pilot is the same
 * whatever the thread count when it is run in one order. */
#define PT_SPLIT_MAX 8
typedef struct {
    double v_first, v_branch;       /* summed over the pixels, weighted as relMSE */
    double cost_first, cost_branch; /* rays, summed over the paths */
    long pixels;
} pt_pilot;

/* one pixel of the pilot: the paths from org along dir[0], dir[1] with
 * smp's numbers (independent ones: the pilot measures variance) */
void pt_pilot_pixel(const surface_ctx *x, const pt_params *p, mx_vec3 org, const mx_vec3 dir[2],
                    sampler *smp, pt_pilot *pl, surface_counters *c);
int pt_pilot_split(const pt_pilot *pl);

#endif
