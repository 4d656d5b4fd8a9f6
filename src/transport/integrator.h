/* integrator: the render modes, defined once (issue 16).
 *
 * Contract: integrator_get() is the one place that maps the render_mode
 * option to an integrator, as pbrt-v4's Integrator::Create: a descriptor
 * that says what the integrator needs (photon maps, first hits in the
 * global map, final gathering and its precomputed irradiance, passes of
 * one path or one pass of pixel_samples) and its radiance function.  The
 * frame scheduler, the photon window, --info, the leave-out analysis and
 * the driver ask the descriptor; nothing else reads that option.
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
 * generator (smp->r) */
typedef void (*integrator_radiance)(const integrator_ctx *x, mx_vec3 org, mx_vec3 dir,
                                    double out[3], surface_counters *c, sampler *smp);

typedef struct {
    int mode;            /* its value of the option (cfg.h's RM_*) */
    const char *name;    /* that value's name: R_MODE, --info, messages */
    int photon_maps;     /* traces a global and a caustic map per frame (and its window's) */
    int first_hits;      /* the global map keeps the photons' first hits */
    int gathers;         /* final gathering, glossy rays, precomputed irradiance */
    int paths;           /* a pass is one path per pixel, path_samples passes; 0: one pass
                           * of pixel_samples stratified samples */
    const char *no_maps; /* without photon maps: why (the leave-out analysis) */
    integrator_radiance radiance;
} integrator;

/* the integrator the options pick */
const integrator *integrator_get(const cfg_options *o);
void integrator_params_init(const integrator *ig, const cfg_options *o, int leave_out,
                            integrator_params *p);

/* "RM_MONTE_CARLO_FAST and RM_MONTE_CARLO": the names of the integrators
 * for which has() holds, for messages; empty when none */
void integrator_names(int (*has)(const integrator *ig), char *out, size_t n);
int integrator_has_maps(const integrator *ig);
int integrator_gathers(const integrator *ig);
int integrator_traces_paths(const integrator *ig);

/* Warns (e) about every option set away from its default that ig does not
 * read ("... does nothing in RM_DIRECT_LIGHT: ..."), or that does nothing
 * without a temporal filter or without bilateral weights. */
void integrator_idle_options(const integrator *ig, const cfg_options *o, err_ctx *e);

#endif
