/* render_scene: the library's side of render.h, shared by its sources
 * (render.c: loading and queries, render_frame.c: the frame scheduler,
 * render_cache.c: the photon maps of a frame's window and its extent, render_info.c: the
 * --info report, render_join.c: --join).  Not for drivers.
 *
 * Contract: render_load() builds the scene, picks the integrator and
 * resolves its parameters once; everything after reads those, and the
 * options only to report them (--info, idle options).
 */
#ifndef RENDER_SCENE_H
#define RENDER_SCENE_H

#include <stdint.h>

#include "integrator.h"
#include "pilot.h"
#include "render.h"
#include "scene.h"

typedef struct {
    const char *what;
    char why[256];
} render_left;

#define RENDER_LEFT_MAX 16

struct render_scene {
    scene_scene sc;
    const integrator *ig;  /* the render mode */
    integrator_params par; /* its parameters, resolved at load */
    int res_x, res_y;      /* the frame */
    int pixel_samples, path_samples;
    int passes;   /* the passes of an integrator without paths (option passes) */
    int adaptive; /* option adaptive_sampling */
    /* RM_AUTO in RM_DIRECT_LIGHT keeping anti-aliasing, with
     * adaptive_sampling: a single pass's pixel_samples only where a
     * pixel's centre differs from its neighbours' (render_frame.c's
     * AA_LEVELS) */
    int adaptive_aa;
    int leave_out; /* 0 with --no-leave-out: do all the work */
    /* what the leave-out analysis skips for this scene and mode, and why */
    render_left left[RENDER_LEFT_MAX];
    int nleft;
    cfg_options opt; /* as loaded, for --info's report only */
    int is_auto;     /* render_mode RM_AUTO: `pilot` picked ig and its parts */
    pilot_choice pilot;
    /* render_digest's hashes before the seed: of what frames' pixels and
     * photon maps depend on (render_digest.c) */
    uint64_t digest_frame, digest_photons;
};

/* the two digests of s, loaded from `path` with opt and lo; 0, or -1 with
 * e set (an input file that cannot be read again) */
int render_digest_init(render_scene *s, const char *path, const cfg_options *opt,
                       const render_load_options *lo, err_ctx *e);
/* render_digest as a number (photon files hold it so) */
uint64_t render_digest_value(const render_scene *s, unsigned long seed, int photons);

/* frame f's temporal window (sec. 3.7): M, K the filter's extents (0, 0
 * without a filter, or own_only: when only f's own maps are wanted), and
 * the m frames back and k forward it really takes, cut at the animation's
 * ends */
void render_window(const render_scene *s, int f, int own_only, int *M, int *K, int *m, int *k);

/* The earliest frame a still run through f may start at (the leave-out of
 * photon tracing, doc/design.md): the animation's first frame, or the
 * last multiple of RENDER_LIGHT_RUN_BLOCK at or before f when that is
 * later. */
int render_run_floor(int first, int f);

/* Frame `frame`'s photon window, as integrator.h's integrator_frame_in
 * asks for it: the scheduler's state that render_cache_window reads. */
typedef struct {
    const render_scene *s;
    int frame;
    const scene_frame *own; /* the scene set at `frame` (its maps are traced in it rather
                             * than in a frame, and a world BVH, of their own) */
    const render_options *ro;
    render_cache *made; /* without ro->cache: one for this frame, made here (free it) */
    /* a progressive pass's maps (passes >= 1 are traced for the pass and
     * not cached): the window's, owned here until the next pass (free
     * them with render_cache_use_free) */
    photon_maps *pass_maps;
    int pass_n;
} render_cache_use;

/* The photon maps of the frame's window into *win (ro->cache's, or the
 * frame's own cache's; traced, loaded and saved as ro says), st's photon
 * counts and sources set; the cache keeps them for the next frames.
 * user: a render_cache_use.  0, or -1 with e set. */
int render_cache_window(void *user, const photon_params *pass, photon_window *win,
                        integrator_frame_stats *st, err_ctx *e);
/* frees what u made: its cache and its pass's maps */
void render_cache_use_free(render_cache_use *u);
/* the run's scene frame, held in c from one frame to the next so that a
 * world tree is kept where nothing moved and refitted where the frames'
 * run allows (scene_frame.c's world_build: the same tree as a fresh
 * frame's); made for sc on first use, NULL when out of memory; c frees it */
scene_frame *render_cache_frame(render_cache *c, const scene_scene *sc);

#endif
