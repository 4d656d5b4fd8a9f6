/* RM_DIRECT_LIGHT's descriptor (integrator.h): the classic ray tracer of
 * thesis ch. 1 (shade.h), direct light, mirrors and glass; no frame work
 * of its own. */
#include "integrator.h"
#include "shade.h"

static void direct_light(const integrator_ctx *x, mx_vec3 org, mx_vec3 dir, double out[3],
                         double *bias, surface_counters *c, sampler *smp)
{
    if (bias) /* unbiased */
        bias[0] = bias[1] = bias[2] = 0;
    shade_radiance(&x->sf, org, dir, out, c, &smp->r);
}

static const char *const *const direct_reads[] = {integrator_pixel_keys, NULL};

const integrator integrator_direct = {
    INTEGRATOR_MODE(RM_DIRECT_LIGHT),
    0, /* photon_maps */
    0, /* first_hits */
    0, /* gathers */
    0, /* paths */
    "RM_DIRECT_LIGHT computes direct light only",
    direct_reads,
    direct_light,
    NULL, /* prepare */
    NULL, /* release */
    NULL, /* pass */
};
