/* pv: the OpenGL preview of an animation (thesis sec. 4.1.3), drawn off
 * screen through OSMesa.
 *
 * Contract: preview_open() makes an off-screen w x h OpenGL context and uploads
 * the scene's textures once; preview_draw() draws one frame (scene_frame_set
 * already evaluated) with the materials' diffuse colours, textures, the
 * lights as OpenGL lights (area lights as one light at their centre, their
 * faces glowing) and exactly the ray tracer's camera: the projection puts
 * pixel (x, y)'s centre on the ray that render.c casts through it, so a
 * silhouette lands on the same pixels as in a ray-traced frame.  Output is
 * 8-bit RGB, row 0 at the top.  One context per thread; nothing prints.
 */
#ifndef PREVIEW_H
#define PREVIEW_H

#include "err.h"
#include "scene.h"

typedef struct preview_context preview_context;

preview_context *preview_open(const scene_scene *s, int w, int h, err_ctx *e);
/* rgb8: w * h * 3 bytes.  0, or -1 with e set. */
int preview_draw(preview_context *p, const scene_scene *s, const scene_frame *fr,
                 unsigned char *rgb8, err_ctx *e);
void preview_close(preview_context *p);

#endif
