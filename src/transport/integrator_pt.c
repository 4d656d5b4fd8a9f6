/* RM_PATH_TRACING's descriptor (integrator.h): the path tracer of thesis
 * sec. 2.8 (pt.h), path_samples passes of one path per pixel by its
 * sampler, and its frame work: with pt_split 0 the pilot that picks the
 * frame's branches. */
#include <math.h>
#include <string.h>

#include "integrator.h"

static void path_tracing(const integrator_ctx *x, mx_vec3 org, mx_vec3 dir, double out[3],
                         double *bias, surface_counters *c, sampler *smp)
{
    if (bias) /* unbiased */
        bias[0] = bias[1] = bias[2] = 0;
    pt_radiance(&x->sf, &x->p->pt, org, dir, out, c, smp);
}

/* pt_split 0: the branches of this frame's paths, from a pilot of up to
 * 32 x 32 pixels on a grid over the whole frame (the same on every farm
 * node, whatever rows it renders), each pixel's two paths drawing
 * independent numbers from a stream of their own (pass 2^41), at most
 * about 1/32 of the frame's paths (a pilot path costs about three); in
 * one thread, so the same whatever the thread count */
static int pilot_split(const surface_ctx *x, const pt_params *p, const scene_camera *cam, int w,
                       int h, unsigned long seed, int frame, int paths, surface_counters *cnt)
{
    pt_pilot pl;
    surface_counters c;
    double tx = tan(0.5 * cam->fov * MX_PI / 180.0), want = (double)w * h * paths / 64;
    int g = 32, i, jy, a;
    while (g > 4 && (double)g * g > want)
        g--;
    memset(&pl, 0, sizeof pl);
    memset(&c, 0, sizeof c);
    for (jy = 0; jy < g && !surface_cancelled(x); jy++)
        for (i = 0; i < g; i++) {
            int px = (int)((i + 0.5) * w / g), py = (int)((jy + 0.5) * h / g);
            sampler smp;
            mx_vec3 dir[2];
            sampler_start(&smp, SAMPLER_INDEPENDENT, seed, (uint64_t)(int64_t)frame,
                          (uint64_t)py * w + px, 1ull << 41);
            for (a = 0; a < 2; a++) {
                double u = rng_uniform(&smp.r), v = rng_uniform(&smp.r);
                dir[a] = integrator_camera_ray(cam, tx, w, h, px + u, py + v);
            }
            pt_pilot_pixel(x, p, cam->position, dir, &smp, &pl, &c);
        }
    *cnt = c;
    return pt_pilot_split(&pl);
}

static int paths_prepare(const integrator_frame_in *in, integrator_frame *f, err_ctx *e)
{
    (void)e;
    f->sampler = f->par.pt.sampler;
    if (f->par.pt.split == 0 && !in->photons_only)
        f->par.pt.split = pilot_split(&f->x.sf, &f->par.pt, &in->sf.fr->cam, in->w, in->h,
                                      in->pilot_seed, in->pilot_frame, in->passes, &f->rays);
    f->st.split = f->par.pt.split > 0 ? f->par.pt.split : 1;
    return 0;
}

static const char *const *const pt_reads[] = {pt_keys, NULL};

const integrator integrator_pt = {
    INTEGRATOR_MODE(RM_PATH_TRACING),
    0, /* photon_maps */
    0, /* first_hits */
    0, /* gathers */
    1, /* paths */
    "RM_PATH_TRACING uses no photon maps",
    pt_reads,
    path_tracing,
    paths_prepare,
    NULL, /* release */
    NULL, /* pass */
};
