/* render: the renderer as a library; the public header of the drivers.
 *
 * Contract: rd_load() assembles a scene from a .3ds file, the .3de file
 * beside it (optional) and the options (already read from the .cfg files
 * by the driver); it never prints or exits, it reports through the error
 * context.  A loaded scene is read-only: every later call takes it const.
 * Data flows one way: scene input -> acceleration -> light transport ->
 * image output.
 */
#ifndef RENDER_H
#define RENDER_H

#include <stdio.h>

#include "cfg.h"
#include "err.h"

typedef struct rd_scene rd_scene;

typedef struct {
    const char *camera;   /* --camera NAME, or NULL for the first camera */
    int no_leave_out;     /* --no-leave-out */
} rd_load_options;

int rd_load(const char *path, const cfg_options *opt, const rd_load_options *lo, rd_scene **out,
            err_ctx *e);
void rd_free(rd_scene *s);

/* inclusive frame range of the animation (conventions.md) */
void rd_frames(const rd_scene *s, int *first, int *last);

/* --info: the scene as JSON (conventions.md); with_eval adds frames_eval
 * for frames first..last.  Returns 0, or -1 when out of memory. */
int rd_info_json(const rd_scene *s, FILE *out, int with_eval, int first, int last, err_ctx *e);

/* a file's base name without directory and extension ("a/b/scene.3ds" ->
 * "scene"), and the path with another extension ("a/b/scene.cfg") */
void rd_base_name(const char *path, char *out, size_t n);
void rd_sibling(const char *path, const char *ext, char *out, size_t n);

#endif
