/* The incident-light meter of tone mapping (meter.h). */
#include "meter.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "rng.h"
#include "shade.h"

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

double meter_white(const scene_scene *s, const scene_frame *fr, unsigned long seed, int frame)
{
    const scene_camera *cam = &fr->cam;
    double *q = malloc(sizeof *q * METER_GRID * METER_GRID), tx, ty, white = 0;
    static const double one[3] = {1, 1, 1}, none[3] = {0, 0, 0};
    int gx, gy, n = 0;
    surface_counters c;
    if (!q)
        return 0;
    memset(&c, 0, sizeof c);
    tx = tan(0.5 * cam->fov * MX_PI / 180.0);
    ty = tx * s->opt.res_y / s->opt.res_x;
    for (gy = 0; gy < METER_GRID; gy++)
        for (gx = 0; gx < METER_GRID; gx++) {
            double ndx = (2 * (gx + 0.5) / METER_GRID - 1) * tx, ndy = (1 - 2 * (gy + 0.5) / METER_GRID) * ty;
            mx_vec3 d = mx_norm(mx_add(cam->forward, mx_add(mx_scale3(cam->right, ndx),
                                                            mx_scale3(cam->up, ndy)))),
                    n_s, ngf;
            double kd[3], ks[3], L[3] = {0, 0, 0}, bg[3];
            scene_hit h;
            /* its own stream: far from any pixel's (frame 2^41 + f) */
            rng_state r = rng_seed(seed, (1ull << 41) + (uint64_t)(int64_t)frame,
                                 (uint64_t)(gy * METER_GRID + gx), 0);
            if (!surface_cast(s, fr, cam->position, d, &h, bg, &c) || s->mats[h.mat].is_light)
                continue;
            scene_coefficients(s, &h, kd, ks);
            if ((kd[0] + kd[1] + kd[2] + ks[0] + ks[1] + ks[2]) / 3 <= 0.05)
                continue; /* a mirror, glass or black: no reading */
            surface_facing(&h, d, &ngf, &n_s);
            surface_direct(s, fr, &h, n_s, ngf, mx_scale3(d, -1), one, none, 1, L, &c, &r);
            q[n++] = 0.2126 * L[0] + 0.7152 * L[1] + 0.0722 * L[2];
        }
    if (n > 0) {
        int k = (int)floor(METER_PERCENTILE / 100 * (n - 1) + 0.5);
        qsort(q, (size_t)n, sizeof *q, cmp_double);
        white = q[k];
    }
    free(q);
    return white;
}
