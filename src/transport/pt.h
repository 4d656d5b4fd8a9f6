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
 * vertex of any kind on.  No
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
} pt_params;

void pt_params_init(pt_params *p, const cfg_options *o);

void pt_radiance(const surface_ctx *x, const pt_params *p, mx_vec3 org, mx_vec3 dir,
                 double out[3], surface_counters *c, sampler *smp);

#endif
