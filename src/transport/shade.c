/* RM_DIRECT_LIGHT: Whitted-style recursion over the modified Phong model
 * (thesis sec. 1.4-1.6). */
#include "shade.h"

#include <math.h>

typedef struct {
    const surface_ctx *x;
    surface_counters *c;
    rng_state *r;
} tracer;

/* the radiance along a ray of the ray tree at depth, of weight `weight`:
 * the product of the kr and kt factors (their largest channel) along it;
 * the rays it casts, within budget (surface_trace) */
static long trace(void *user, mx_vec3 org, mx_vec3 dir, int depth, double weight, long budget,
                  double out[3])
{
    tracer *t = user;
    scene_hit h;
    surface_point sp;
    mx_vec3 d = mx_norm(dir);
    int k;
    out[0] = out[1] = out[2] = 0;
    if (!surface_cast(t->x, org, d, &h, out, t->c))
        return 1;
    surface_at(t->x->s, &h, d, &sp);
    if (sp.m->is_light && sp.front)
        for (k = 0; k < 3; k++)
            out[k] += sp.m->emit[k] / MX_PI; /* Lambertian emitter: Le = M / pi */
    for (k = 0; sp.glows && k < 3; k++)      /* self-illumination: seen, it lights nothing */
        out[k] += sp.glow[k];
    if (bsdf_rough(&sp.b))
        surface_direct(t->x, &sp, out, t->c, t->r);
    return 1 + surface_specular(t->x, &sp, depth, weight, budget - 1, trace, t, t->c, out);
}

void shade_radiance(const surface_ctx *x, mx_vec3 org, mx_vec3 dir, double out[3],
                    surface_counters *c, rng_state *r)
{
    tracer t;
    t.x = x;
    t.c = c;
    t.r = r;
    trace(&t, org, dir, 0, 1.0, SURFACE_TREE_RAYS, out);
}
