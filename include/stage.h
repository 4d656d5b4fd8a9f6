/* stage: the camera and the lights a file that brings none gets
 * (doc/conventions.md "Camera", "Lights and units"; issue 14).
 *
 * Contract: st_frame_camera() sets s->default_camera from the objects as
 * the keyframer places them over the animation: a three-quarter view from
 * above and to the side (as 3D Studio's and Blender's default perspective
 * views), the long horizontal axis of the objects across the image, what
 * they sweep over the animation filling ST_FILL of the image in its
 * tighter direction (or their first frame, ST_FILL_ALONE)
 * (`default_camera front`: the thesis' view along +y that frames the
 * bounding sphere).  st_place_rig() puts the studio rig's key and fill
 * lights, fixed in the world, relative to the camera at the animation's
 * first frame.  Both run once, in sc_build, after the objects exist; they
 * only read the scene and write the fields named.
 */
#ifndef STAGE_H
#define STAGE_H

#include "scene.h"

/* part of the image's tighter direction that what the objects sweep over
 * the animation fills; when the first frame then fills less than
 * ST_FILL_FIRST, the first frame alone is framed to ST_FILL_ALONE */
#define ST_FILL 0.88
#define ST_FILL_FIRST 0.75
#define ST_FILL_ALONE 0.8
/* the default camera's lens: 50 mm, a horizontal field of view of 48 degrees */
#define ST_LENS 50.0

/* The studio rig, relative to the irradiance E_key = pi * light_power /
 * 1000 that the key light gives where the camera looks (so that a white
 * Lambertian surface facing it has radiance light_power / 1000): the fill
 * gives ST_FILL_RATIO of it, and the sky (unless `environment` is set) has
 * radiance ST_SKY_RATIO * light_power / 1000 from every direction. */
#define ST_FILL_RATIO 0.3
#define ST_SKY_RATIO 0.2

int st_frame_camera(sc_scene *s, err_ctx *e);
void st_place_rig(sc_scene *s, const sc_frame *first);

#endif
