/* The photon-map integrators' descriptors (integrator.h), RM_MONTE_CARLO_FAST
 * (sec. 3.4: the global map read directly) and RM_MONTE_CARLO (sec. 3.5:
 * final gathering into a global map of first hits too), and their frame
 * work: the maps of the frame's temporal window (sec. 3.7), cut at the
 * animation's ends, just this frame's without a filter, from the
 * scheduler's cache (render_cache.c: traced, loaded or saved once per
 * run, shared by the frames of a still run). */
#include <stdlib.h>

#include "integrator.h"

static void photons_fast(const integrator_ctx *x, mx_vec3 org, mx_vec3 dir, double out[3],
                         double *bias, surface_counters *c, sampler *smp)
{
    photon_fast_radiance(&x->sf, &x->p->photon, x->win, org, dir, out, bias, c, &smp->r);
}

static void photons_gather(const integrator_ctx *x, mx_vec3 org, mx_vec3 dir, double out[3],
                           double *bias, surface_counters *c, sampler *smp)
{
    photon_gather_radiance(&x->sf, &x->p->photon, x->win, org, dir, out, bias, c, &smp->r);
}

static int photons_prepare(const integrator_frame_in *in, integrator_frame *f, err_ctx *e)
{
    f->win = calloc(1, sizeof *f->win);
    if (!f->win) {
        err_record(e, "out of memory");
        return -1;
    }
    f->x.win = f->win;
    return in->window(in->user, &f->par.photon, f->win, &f->st, e);
}

/* progressive photon mapping (photon.h): pass p's own maps of the window,
 * and its smaller disc */
static int photons_pass(const integrator_frame_in *in, integrator_frame *f, int pass, err_ctx *e)
{
    photon_params_pass(&f->par.photon, pass);
    /* no precomputed irradiance after pass 0: stored at photons, it counts
     * each point's own photon, K(0), which biases it by about 2 / (k - 1)
     * (+0.7 % at the thesis' 300, +12 % at a late pass's 17), and it would
     * be reused by no other frame */
    f->par.photon.precompute = 0;
    return in->window(in->user, &f->par.photon, f->win, &f->st, e);
}

static void photons_release(integrator_frame *f)
{
    free(f->win); /* the maps are the cache's */
    f->win = NULL;
    f->x.win = NULL;
}

static const char *const *const fast_reads[] = {integrator_pixel_keys, photon_keys,
                                                photon_filter_keys, photon_bilateral_keys, NULL};
static const char *const *const gather_reads[] = {integrator_pixel_keys, photon_keys,
                                                  photon_filter_keys,    photon_bilateral_keys,
                                                  photon_gather_keys,    NULL};

const integrator integrator_photon_fast = {
    INTEGRATOR_MODE(RM_MONTE_CARLO_FAST),
    1, /* photon_maps */
    0, /* first_hits */
    0, /* gathers */
    0, /* paths */
    NULL,
    fast_reads,
    photons_fast,
    photons_prepare,
    photons_release,
    photons_pass,
};

const integrator integrator_photon_gather = {
    INTEGRATOR_MODE(RM_MONTE_CARLO),
    1, /* photon_maps */
    1, /* first_hits */
    1, /* gathers */
    0, /* paths */
    NULL,
    gather_reads,
    photons_gather,
    photons_prepare,
    photons_release,
    photons_pass,
};
