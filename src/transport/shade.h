/* shade: light transport of the classic ray tracer, RM_DIRECT_LIGHT
 * (thesis ch. 1).
 *
 * Contract: shade_radiance() is a pure function of (scene, frame, ray) plus
 * the caller's counters and random state: the radiance arriving along the
 * ray, from the modified Phong model under point and spot lights with
 * shadow rays (eq. 1.6) and area lights with `shadow_ray_samples`
 * stratified shadow rays each (eq. 2.10), ideal mirror reflection (eq. 1.7)
 * and refraction by Snell's law with total internal reflection (eq. 1.8),
 * recursing up to `recursion` levels (surface.h does each of these);
 * emitters ('lom' materials) show their radiance M/pi on their front side.
 */
#ifndef SHADE_H
#define SHADE_H

#include "mx.h"
#include "rng.h"
#include "surface.h"

void shade_radiance(const surface_ctx *x, mx_vec3 org, mx_vec3 dir, double out[3],
                    surface_counters *c, rng_state *r);

#endif
