/* stage: the camera and the lights a file that brings none gets
 * (doc/conventions.md "Camera", "Lights and units"; issue 14).
 *
 * Contract: stage_frame_camera() sets s->default_camera from the objects as
 * the keyframer places them over the animation: a three-quarter view from
 * above and to the side (as 3D Studio's and Blender's default perspective
 * views), the long horizontal axis of the objects across the image, what
 * they sweep over the animation filling STAGE_FILL of the image in its
 * tighter direction, or where that leaves the first frame's objects
 * under STAGE_FILL_FIRST, a camera that follows them (scene_scene's
 * nfollow: each sampled frame's objects framed alone to STAGE_FILL_ALONE
 * at one distance for all)
 * (`default_camera front`: the thesis' view along +y that frames the
 * bounding sphere).  stage_place_rig() puts the studio rig's key and fill
 * lights, fixed in the world, relative to the camera at the animation's
 * first frame.  Both run once, in scene_build, after the objects exist; they
 * only read the scene and write the fields named.
 */
#ifndef STAGE_H
#define STAGE_H

#include "scene.h"

/* part of the image's tighter direction that what the objects sweep over
 * the animation fills; when the first frame then fills less than
 * STAGE_FILL_FIRST, the first frame alone is framed to STAGE_FILL_ALONE */
#define STAGE_FILL 0.88
#define STAGE_FILL_FIRST 0.75
#define STAGE_FILL_ALONE 0.8
/* the default camera's lens: 50 mm, a horizontal field of view of 48 degrees */
#define STAGE_LENS 50.0

/* The studio rig, relative to the irradiance E_key = pi * light_power /
 * 1000 that the key light gives where the camera looks (so that a white
 * Lambertian surface facing it has radiance light_power / 1000): the fill
 * gives STAGE_FILL_RATIO of it, and the sky (unless `environment` is set) has
 * radiance STAGE_SKY_RATIO * light_power / 1000 from every direction. */
#define STAGE_FILL_RATIO 0.3
#define STAGE_SKY_RATIO 0.2
/* what camera rays that leave the scene see with the rig (backdrop light):
 * radiance STAGE_BACKDROP * light_power / 1000, a light paper sweep lit
 * apart (it lights nothing), against which the assimp files' edges show
 * 43-139 levels of contrast where the sky's grey gave 6-71 (doc/manual.md,
 * "Files without a camera or lights") */
#define STAGE_BACKDROP 0.8

int stage_frame_camera(scene_scene *s, err_ctx *e);
void stage_place_rig(scene_scene *s, const scene_frame *first);

#endif
