/* The incident-light meter of tone mapping (meter.h). */
#include "meter.h"

#include "arr.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "rng.h"

double meter_white(const surface_ctx *xs, int res_x, int res_y, int grid, unsigned long seed,
                   int frame, surface_counters *c, double *lights)
{
    const scene_scene *s = xs->s;
    const scene_camera *cam = &xs->fr->cam;
    double *q = malloc(sizeof *q * (size_t)grid * (size_t)grid * 2), *ql, tx, ty, white = 0;
    int gx, gy, n = 0, nl = SURFACE_LIGHT_ENV(s) + 1;
    surface_params p = *xs->p, pl;
    surface_ctx mx = *xs, *x = &mx, lx;
    /* without a sky the lights are the whole reading: no second pass */
    int apart = lights && s->has_env;
    unsigned char *sky_off = apart ? calloc((size_t)nl, 1) : NULL;
    if (lights)
        *lights = 0;
    if (!q || (apart && !sky_off)) {
        free(q);
        free(sky_off);
        return 0;
    }
    ql = q + (size_t)grid * grid;
    /* its own shadow rays, bounded: 2304 points x 100000 samples took 27 s */
    if (p.shadow_samples > METER_SAMPLES)
        p.shadow_samples = METER_SAMPLES;
    p.light_off = NULL; /* the exposure of every light, whatever RM_AUTO leaves out */
    mx.p = &p;
    pl = p; /* ... and of the lights without the sky */
    pl.light_off = sky_off;
    if (sky_off)
        sky_off[SURFACE_LIGHT_ENV(s)] = 1;
    lx = mx;
    lx.p = &pl;
    tx = tan(0.5 * cam->fov * MX_PI / 180.0);
    ty = tx * res_y / res_x;
    for (gy = 0; gy < grid && !surface_cancelled(x); gy++)
        for (gx = 0; gx < grid; gx++) {
            double ndx = (2 * (gx + 0.5) / grid - 1) * tx, ndy = (1 - 2 * (gy + 0.5) / grid) * ty;
            mx_vec3 d = mx_norm(mx_add(cam->forward, mx_add(mx_scale3(cam->right, ndx),
                                                            mx_scale3(cam->up, ndy))));
            double L[3] = {0, 0, 0}, bg[3];
            scene_hit h;
            surface_point sp;
            int k;
            /* its own stream: far from any pixel's (frame 2^41 + f) */
            rng_state r = rng_seed(seed, (1ull << 41) + (uint64_t)(int64_t)frame,
                                   (uint64_t)(gy * grid + gx), 0);
            if (!surface_cast(x, cam->position, d, &h, bg, c) || s->mats[h.mat].is_light)
                continue;
            surface_at(s, &h, d, &sp);
            {
                const double *kd = sp.b.k[BSDF_DIFFUSE], *ks = sp.b.k[BSDF_GLOSSY];
                if ((kd[0] + kd[1] + kd[2] + ks[0] + ks[1] + ks[2]) / 3 <= 0.05)
                    continue; /* a mirror, glass or black: no reading */
            }
            for (k = 0; k < 3; k++) { /* white paper there: kd 1, no highlight */
                sp.b.k[BSDF_DIFFUSE][k] = 1;
                sp.b.k[BSDF_GLOSSY][k] = 0;
            }
            sp.b.ns = 1;
            if (apart) { /* the same numbers, so the difference is the sky's */
                rng_state r2 = r;
                double Ll[3] = {0, 0, 0}; /* surface_direct adds to what it is given */
                surface_direct(&lx, &sp, Ll, c, &r2);
                ql[n] = 0.2126 * Ll[0] + 0.7152 * Ll[1] + 0.0722 * Ll[2];
            }
            surface_direct(x, &sp, L, c, &r);
            q[n++] = 0.2126 * L[0] + 0.7152 * L[1] + 0.0722 * L[2];
        }
    if (n > 0 && !surface_cancelled(x)) {
        int k = (int)floor(METER_PERCENTILE / 100 * (n - 1) + 0.5);
        qsort(q, (size_t)n, sizeof *q, arr_cmp_double);
        white = q[k];
        if (apart) {
            qsort(ql, (size_t)n, sizeof *ql, arr_cmp_double);
            *lights = ql[k];
        } else if (lights)
            *lights = white;
    }
    free(q);
    free(sky_off);
    return white;
}
