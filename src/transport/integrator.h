/* integrator: the render modes, defined once (issues 16, 23).
 *
 * Contract: integrator_get() is the one place that maps the render_mode
 * option to an integrator, as pbrt-v4's Integrator::Create.  The table is
 * made from cfg.h's CFG_RENDER_MODES, one entry a mode, each a descriptor
 * defined in the integrator's own file (integrator_direct.c,
 * integrator_photon.c, integrator_pt.c): what the integrator needs (photon
 * maps, first hits in the global map, final gathering and its precomputed
 * irradiance, passes of one path or one pass of pixel_samples), the
 * option lists its parameters read, its radiance function and its
 * per-frame hooks.  prepare() does the frame's own work before the passes
 * (the path tracer's pilot, the photon maps of the frame's window) and
 * release() frees it; the frame scheduler calls them through
 * integrator_prepare()/integrator_release() and never knows which
 * integrator it drives.  --info, the leave-out analysis and the driver ask
 * the descriptor too; nothing else reads that option.
 * integrator_params_init() resolves every option an integrator reads once,
 * when the scene is loaded (the integrators' constructors,
 * *_params_init); hot code reads the parameters.  The table is read-only.
 */
#ifndef INTEGRATOR_H
#define INTEGRATOR_H

#include <stddef.h>

#include "cfg.h"
#include "err.h"
#include "photon.h"
#include "pt.h"
#include "surface.h"

typedef struct {
    surface_params surface; /* shadow rays, recursion, cutoff: every integrator */
    pt_params pt;           /* the path tracer's */
    photon_params photon;   /* the photon integrators' (tracing too, for --no-leave-out) */
} integrator_params;

/* what one camera sample of a frame reads */
typedef struct {
    surface_ctx sf; /* scene, frame, surface parameters */
    const integrator_params *p;
    const photon_window *win; /* integrators with photon maps: the window's maps */
} integrator_ctx;

/* the radiance along a camera ray from org along dir, into out; the path
 * tracer draws by dimension from the sampler, the others from its
 * generator (smp->r).  bias, when not NULL, gets the sample's own
 * estimate of its bias (the photon integrators', photon.h; 0 for the
 * unbiased ones), for the frame's error estimate */
typedef void (*integrator_radiance)(const integrator_ctx *x, mx_vec3 org, mx_vec3 dir,
                                    double out[3], double *bias, surface_counters *c,
                                    sampler *smp);

/* what a frame's preparation did, for render_frame_stats */
typedef struct {
    long photons_global, photons_caustic; /* photons stored */
    long emitted_global, emitted_caustic; /* ... and emitted for them */
    int maps_traced;                      /* maps traced or loaded for the frame (its window) */
    int maps_source;                      /* the frame its own maps were traced for */
    double photon_seconds;                /* tracing and balancing them */
    int split; /* an integrator of paths: its paths' branches; else 0 */
} integrator_frame_stats;

/* what the frame scheduler hands an integrator's prepare hook: the
 * services of the layer above (the photon maps' cache, render_cache.c)
 * come as a function, so that this layer includes nothing above it */
typedef struct {
    surface_ctx sf;             /* the scene set at the frame, cancel */
    const integrator_params *p; /* the scene's, as loaded */
    int w, h;                   /* the full frame */
    int frame, passes;
    unsigned long seed;
    /* the numbers a pilot draws (pt_split 0): --seed's and the frame's with
     * animate_seed 1, else the default seed's and frame 0's, so that every
     * seed and every frame of an animation choose as one (like the
     * anti-aliasing jitter): two seeds then differ in their noise alone, not
     * in how their paths split */
    unsigned long pilot_seed;
    int pilot_frame;
    int photons_only; /* --photons-only: the frame's photon maps alone, no pass follows */
    int threads;      /* the frame's threads, which trace the maps of --no-leave-out too */
    /* the maps of the frame's temporal window (sec. 3.7) for progressive
     * pass `pass` into *win: pass 0's from the cache or traced, loaded and
     * saved as the run says, st's photon counts and sources set; a later
     * pass's traced with that pass's photons (pass->pass), st's tracing
     * time added; 0, or -1 with e set */
    int (*window)(void *user, const photon_params *pass, photon_window *win,
                  integrator_frame_stats *st, err_ctx *e);
    void *user;
} integrator_frame_in;

/* one frame's state, from prepare to release */
typedef struct {
    integrator_params par; /* the frame's: the scene's, with what the frame chose */
    integrator_ctx x;      /* what the passes read (x.p is &par) */
    int sampler;           /* the passes' numbers: rng.h's SAMPLER_* */
    surface_counters rays; /* rays cast by the preparation (the pilot's) */
    integrator_frame_stats st;
    photon_window *win; /* integrators with photon maps: the window, owned */
} integrator_frame;

typedef struct {
    int mode;            /* its value of the option (cfg.h's RM_*) */
    const char *name;    /* that value's name: R_MODE, --info, messages */
    int photon_maps;     /* traces a global and a caustic map per frame (and its window's) */
    int first_hits;      /* the global map keeps the photons' first hits */
    int gathers;         /* final gathering, glossy rays, precomputed irradiance */
    int paths;           /* a pass is one path per pixel, path_samples passes; 0: one pass
                           * of pixel_samples stratified samples */
    const char *no_maps; /* without photon maps: why (the leave-out analysis) */
    /* the option lists it reads (NULL-terminated): the lists its
     * parameters' *_params_init declare (pt_keys, photon_keys, ...);
     * integrator_idle_options warns of the others */
    const char *const *const *reads;
    integrator_radiance radiance;
    /* the frame's own work after the scheduler's defaults are set in *f
     * (the scene's parameters, independent numbers, no window); NULL:
     * none.  0, or -1 with e set (release is called all the same) */
    int (*prepare)(const integrator_frame_in *in, integrator_frame *f, err_ctx *e);
    void (*release)(integrator_frame *f); /* NULL: nothing to free */
    /* before pass `pass` >= 1 of a frame of several passes (option
     * passes): what that pass reads anew (the photon integrators' maps
     * and discs, progressive photon mapping); NULL: the passes differ
     * by their random numbers alone.  0, or -1 with e set */
    int (*pass)(const integrator_frame_in *in, integrator_frame *f, int pass, err_ctx *e);
} integrator;

/* the descriptors, one per line of cfg.h's list, each defined in its
 * mode's file */
#define INTEGRATOR_DECLARE_(name, descriptor) extern const integrator descriptor;
CFG_RENDER_MODES(INTEGRATOR_DECLARE_)
#undef INTEGRATOR_DECLARE_
/* a descriptor's first two fields: its mode and that mode's name */
#define INTEGRATOR_MODE(m) m, #m

/* the option lists of the frame scheduler (render_frame.c): pixel_samples,
 * read for the integrators without paths */
extern const char *const integrator_pixel_keys[];

/* the integrator the options pick; NULL for a value that is no mode
 * (options not set through cfg) */
const integrator *integrator_get(const cfg_options *o);
void integrator_params_init(const integrator *ig, const cfg_options *o, int leave_out,
                            integrator_params *p);

/* Frame `in->frame`'s preparation into *f: without photon maps and with
 * --no-leave-out the maps traced all the same (so that what leaving them
 * out saves can be measured), then ig's prepare.  0, or -1 with e set;
 * integrator_release(ig, f) in either case. */
int integrator_prepare(const integrator *ig, const integrator_frame_in *in, integrator_frame *f,
                       err_ctx *e);
void integrator_release(const integrator *ig, integrator_frame *f);
/* ig's pass hook for pass `pass` >= 1 (nothing without one): 0, or -1
 * with e set */
int integrator_pass(const integrator *ig, const integrator_frame_in *in, integrator_frame *f,
                    int pass, err_ctx *e);

/* the direction through (x, y) of a w x h frame (pixels from the top
 * left) of camera cam, tx = tan(fov / 2): camera rays and the pilot's */
mx_vec3 integrator_camera_ray(const scene_camera *cam, double tx, int w, int h, double x,
                              double y);

/* "RM_MONTE_CARLO_FAST and RM_MONTE_CARLO": the names of the integrators
 * for which has() holds, for messages; empty when none */
void integrator_names(int (*has)(const integrator *ig), char *out, size_t n);
int integrator_gathers(const integrator *ig);

/* Warns (e) about every option set away from its default that ig does not
 * read ("... does nothing in RM_DIRECT_LIGHT: ..."), or that does nothing
 * without a temporal filter or without bilateral weights: the options of
 * the lists some integrator's descriptor reads and ig's does not. */
void integrator_idle_options(const integrator *ig, const cfg_options *o, err_ctx *e);
/* 1 when option `name` does nothing in ig with o (the cases
 * integrator_idle_options warns of, whatever its value): the settings
 * digest of frames leaves it out */
int integrator_option_idle(const integrator *ig, const cfg_options *o, const char *name);

#endif
