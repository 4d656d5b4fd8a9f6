/* meter: the exposure a frame asks for, as a photographer's incident-light
 * meter reads it (issue 14: pictures that look like photographs).
 *
 * Contract: meter_white() casts grid x grid camera rays (METER_GRID for a
 * frame's exposure) through the
 * whole frame (pixel centres of a coarse grid: the same for any --rows
 * part) and, at each that meets a surface that reflects more than a
 * mirror or glass does (kd + ks > 0.05 on average, no emitter), computes
 * the radiance a white Lambertian surface there would have from direct light (every light, area light and the
 * environment, with shadow rays: surface_direct with kd = 1).  It returns the
 * METER_PERCENTILE percentile of those values: the radiance at which white
 * paper where the frame is well lit would look white.  0 when no ray meets
 * such a surface.  Pure function of (scene, frame, seed); the default tone
 * mapping divides by it (R_WHITE).
 */
#ifndef METER_H
#define METER_H

#include "surface.h"

#define METER_GRID 48
#define METER_PERCENTILE 90.0
/* shadow_ray_samples up to this are the meter's too (the default 10: the
 * readings of issue 14 to the bit); above, this many (4 x 4 strata) */
#define METER_SAMPLES 16

/* x: the scene, the frame, the shadow rays' parameters and the cancel
 * flag (0 is returned once it is set); res_x x res_y the image whose
 * field of view the grid spans; the rays cast are added to *c.  With
 * lights not NULL, *lights is the same percentile of the points' direct
 * light from the lights alone, the environment (the sky) left out: about
 * the reading where the frame is lit by its lights, 0 where the points
 * it sees are lit by the sky only (tone mapping then does not expose a
 * sequence for them). */
double meter_white(const surface_ctx *x, int res_x, int res_y, int grid, unsigned long seed,
                   int frame, surface_counters *c, double *lights);

#endif
