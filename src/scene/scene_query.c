/* Ray queries at a posed frame (scene.h's scene_intersect, scene_occluded)
 * over the frame's world-space BVH8, or over the objects (thesis sec. 1.3:
 * the scene is a list of objects, each ray carried into object space by
 * M^-1, each object's own structure behind accel.h); and what light
 * transport asks of a hit or a frame besides: the background, the
 * coefficients at a hit, light and area-light sampling. */
#include "scene.h"

#include "mc.h"
#include "rng.h"
#include "scene_parts.h"

#include <math.h>
#include <string.h>

/* ---- rays ------------------------------------------------------------------- */

/* the top level of the two-level structures (accel kdtree, or bvh on large
 * scenes): the BVH's nodes nearest first, each object's own tree in object
 * space at its leaves */
#define TOP_STACK 64

/* placement i's world box against the ray; on a hit the ray in its object
 * space (eq. 1.1-1.2: t is the same there) and its object */
static const scene_object *object_ray(const scene_scene *s, const scene_frame *fr, int i,
                                      mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                                      mx_vec3 *o, mx_vec3 *d)
{
    const scene_instance *in = &fr->inst[i];
    double t0, t1;
    if (!geom_box_clip(in->box, org, dir, tmin, tmax, &t0, &t1))
        return NULL;
    *o = mx_point(in->minv, org);
    *d = mx_dir(in->minv, dir);
    return &s->objs[s->places[i].obj];
}

/* the nearest hit through the top level: its placement, or -1 */
static int two_level(const scene_scene *s, const scene_frame *fr, mx_vec3 org, mx_vec3 dir,
                     double tmin, double tmax, geom_hit *bh, long *tests)
{
    int best = -1, sp = 0;
    geom_hit kh;
    double t0, t1;
    uint32_t stack[TOP_STACK];
    double enter[TOP_STACK];
    const bvh_node *nd;
    if (!fr->top.nnodes || !geom_box_clip(fr->top.nodes[0].box, org, dir, tmin, tmax, &t0, &t1))
        return -1;
    stack[sp] = 0;
    enter[sp++] = t0;
    while (sp) {
        sp--;
        if (enter[sp] > tmax)
            continue; /* a nearer hit was found since it was pushed */
        nd = &fr->top.nodes[stack[sp]];
        if (nd->n) {
            uint32_t k;
            for (k = 0; k < nd->n; k++) {
                int i = (int)fr->top.idx[nd->a + k];
                mx_vec3 o, d;
                const scene_object *ob = object_ray(s, fr, i, org, dir, tmin, tmax, &o, &d);
                if (ob && accel_intersect(&ob->acc, o, d, tmin, tmax, &kh, tests)) {
                    tmax = kh.t;
                    *bh = kh;
                    best = i;
                }
            }
        } else {
            double ta0, ta1, tb0, tb1;
            int ha = geom_box_clip(fr->top.nodes[nd->a].box, org, dir, tmin, tmax, &ta0, &ta1);
            int hb = geom_box_clip(fr->top.nodes[nd->a + 1].box, org, dir, tmin, tmax, &tb0,
                                   &tb1);
            /* depth <= 2 log2(n) + 1 for the median split; pushes two a level */
            if (ha && hb) {
                int near_a = ta0 <= tb0;
                stack[sp] = near_a ? nd->a + 1 : nd->a;
                enter[sp++] = near_a ? tb0 : ta0;
                stack[sp] = near_a ? nd->a : nd->a + 1;
                enter[sp++] = near_a ? ta0 : tb0;
            } else if (ha || hb) {
                stack[sp] = ha ? nd->a : nd->a + 1;
                enter[sp++] = ha ? ta0 : tb0;
            }
        }
    }
    return best;
}

static double lum(const double c[3])
{
    return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
}

/* the share of the surface at a hit that is opaque: its opacity map's
 * luminance blended by its amount; 1 without one */
static double opacity(const scene_scene *s, const scene_hit *h)
{
    const scene_map *om = &s->mats[h->mat].maps[SCENE_MAP_OPACITY];
    double t[3];
    if (!h->has_uv || !tex_loaded(&om->tex))
        return 1;
    tex_sample(&om->tex, &om->map, h->uv[0], h->uv[1], t);
    return 1 - om->amount + om->amount * fmin(fmax(lum(t), 0), 1);
}

int scene_glow(const scene_scene *s, const scene_hit *h, const double kd[3], double out[3])
{
    const scene_material *m = &s->mats[h->mat];
    const scene_map *gm = &m->maps[SCENE_MAP_GLOW];
    double g = m->glow, t[3];
    int c;
    if (h->has_uv && tex_loaded(&gm->tex)) {
        tex_sample(&gm->tex, &gm->map, h->uv[0], h->uv[1], t);
        g = (1 - gm->amount) * g + gm->amount * fmin(fmax(lum(t), 0), 1);
    }
    if (!(g > 0))
        return 0;
    for (c = 0; c < 3; c++)
        out[c] = g * kd[c] * s->set.light_power / 1000;
    return 1;
}

/* the height of bump map b at (u, v): its texels' luminance */
static double height(const scene_map *b, double u, double v)
{
    double t[3];
    tex_sample(&b->tex, &b->map, u, v, t);
    return lum(t);
}

/* the shading normal ns tilted by bump map b (Blinn 1978, "Simulation of
 * wrinkled surfaces"): the height's gradient, by central differences one
 * texel apart, along the triangle's dp/du and dp/dv (world) in the plane
 * of ns; the height in units of a texel's size on the surface times
 * SCENE_BUMP_SLOPE and the map's amount.  ns unchanged where the
 * triangle's texture coordinates are degenerate or the tilt would turn it
 * away from ng. */
static mx_vec3 bumped(const scene_map *b, const scene_object *o, const scene_instance *in,
                      const uint32_t *fv, const double uv[2], mx_vec3 ns, mx_vec3 ng)
{
    const float *t0 = o->uv[fv[0]], *t1 = o->uv[fv[1]], *t2 = o->uv[fv[2]];
    mx_vec3 p0 = mx_v3(o->sv[fv[0]][0], o->sv[fv[0]][1], o->sv[fv[0]][2]);
    mx_vec3 e1 = mx_dir(in->ftw,
                        mx_sub(mx_v3(o->sv[fv[1]][0], o->sv[fv[1]][1], o->sv[fv[1]][2]), p0)),
            e2 = mx_dir(in->ftw,
                        mx_sub(mx_v3(o->sv[fv[2]][0], o->sv[fv[2]][1], o->sv[fv[2]][2]), p0)),
            dpdu, dpdv, n;
    double du1 = t1[0] - t0[0], dv1 = t1[1] - t0[1], du2 = t2[0] - t0[0], dv2 = t2[1] - t0[1];
    double det = du1 * dv2 - du2 * dv1, su = fabs(b->map.u_scale) * b->tex.w,
           sv = fabs(b->map.v_scale) * b->tex.h, hu, hv, lu, lv, k;
    if (!(fabs(det) > 1e-12) || !(su > 0) || !(sv > 0))
        return ns;
    dpdu = mx_scale3(mx_sub(mx_scale3(e1, dv2), mx_scale3(e2, dv1)), 1 / det);
    dpdv = mx_scale3(mx_sub(mx_scale3(e2, du1), mx_scale3(e1, du2)), 1 / det);
    dpdu = mx_sub(dpdu, mx_scale3(ns, mx_dot(dpdu, ns))); /* into ns' plane */
    dpdv = mx_sub(dpdv, mx_scale3(ns, mx_dot(dpdv, ns)));
    lu = mx_dot(dpdu, dpdu);
    lv = mx_dot(dpdv, dpdv);
    if (!(lu > 0) || !(lv > 0))
        return ns;
    /* dh/du, dh/dv per unit of texture coordinate */
    hu = (height(b, uv[0] + 1 / su, uv[1]) - height(b, uv[0] - 1 / su, uv[1])) * su / 2;
    hv = (height(b, uv[0], uv[1] + 1 / sv) - height(b, uv[0], uv[1] - 1 / sv)) * sv / 2;
    /* the height's world scale: a texel's size along u and v, averaged */
    k = b->amount * SCENE_BUMP_SLOPE * 0.5 * (sqrt(lu) / su + sqrt(lv) / sv);
    n = mx_norm(
        mx_sub(ns, mx_scale3(mx_add(mx_scale3(dpdu, hu / lu), mx_scale3(dpdv, hv / lv)), k)));
    return mx_dot(n, ng) > 0 && mx_dot(n, n) > 0 ? n : ns;
}

static int intersect_once(const scene_scene *s, const scene_frame *fr, mx_vec3 org, mx_vec3 dir,
                          double tmin, double tmax, scene_hit *hit, long *tests)
{
    int best;
    geom_hit bh = {0, 0, 0, 0};
    if (s->world) {
        if (!bvh8_intersect(fr->world, org, dir, tmin, tmax, &bh, tests))
            return 0;
        best = (int)s->place_of[bh.tri];
        bh.tri -= s->place_first[best];
    } else {
        best = two_level(s, fr, org, dir, tmin, tmax, &bh, tests);
        if (best < 0)
            return 0;
    }
    {
        const scene_object *o = &s->objs[s->places[best].obj];
        const scene_instance *in = &fr->inst[best];
        const uint32_t *fv = o->otri[bh.tri];
        double w0 = 1 - bh.u - bh.v;
        mx_vec3 n0 = o->normals[3 * bh.tri], n1 = o->normals[3 * bh.tri + 1],
                n2 = o->normals[3 * bh.tri + 2], ng, ns;
        hit->t = bh.t;
        hit->p = mx_add(org, mx_scale3(dir, bh.t));
        hit->u = bh.u;
        hit->v = bh.v;
        hit->obj = best;
        hit->tri = bh.tri;
        hit->mat = o->mat[bh.tri];
        ng = s->world ? fr->wng[s->place_first[best] + bh.tri] : scene_face_normal(o, in, bh.tri);
        /* eq. 1.11 in the conventions' form, then eq. 1.3 */
        ns = mx_add(mx_scale3(n0, w0), mx_add(mx_scale3(n1, bh.u), mx_scale3(n2, bh.v)));
        ns = mx_norm(mx_dir(in->fnrm, ns));
        /* ns is unit or 0: |ns| = 0 exactly when ns . ns = 0 */
        if (mx_dot(ns, ns) == 0 || mx_dot(ns, ng) < 0)
            ns = mx_dot(ns, ng) < 0 && mx_dot(ns, ns) > 0 ? mx_scale3(ns, -1) : ng;
        hit->ng = ng;
        hit->ns = ns;
        hit->has_uv = o->uv != NULL;
        if (o->uv) {
            hit->uv[0] = w0 * o->uv[fv[0]][0] + bh.u * o->uv[fv[1]][0] + bh.v * o->uv[fv[2]][0];
            hit->uv[1] = w0 * o->uv[fv[0]][1] + bh.u * o->uv[fv[1]][1] + bh.v * o->uv[fv[2]][1];
            if (tex_loaded(&s->mats[hit->mat].maps[SCENE_MAP_BUMP].tex))
                hit->ns = bumped(&s->mats[hit->mat].maps[SCENE_MAP_BUMP], o, in, fv, hit->uv, ns,
                                 ng);
        } else {
            hit->uv[0] = hit->uv[1] = 0;
        }
    }
    return 1;
}

/* a number in [0, 1) that is a pure function of the ray and the distance
 * (pbrt-v4's HashFloat(ray.o, ray.d) for alpha tests): every query of
 * the same ray makes the same choice at a cut-out, on any thread */
static double ray_hash(mx_vec3 org, mx_vec3 dir, double t)
{
    double v[7] = {org.x, org.y, org.z, dir.x, dir.y, dir.z, t};
    uint64_t b[7];
    rng_state r;
    int i;
    for (i = 0; i < 7; i++)
        memcpy(&b[i], &v[i], sizeof b[i]);
    /* rng_seed's splitmix64 chain over the bits: the origin, the direction
     * (rotated in, so that (x, y) and (y, x) differ) and the distance */
    r = rng_seed(b[0] ^ (b[3] << 21 | b[3] >> 43), b[1] ^ (b[4] << 21 | b[4] >> 43),
                 b[2] ^ (b[5] << 21 | b[5] >> 43), b[6]);
    return rng_uniform(&r);
}

/* the most cut-out layers a ray passes before the next hit counts */
#define CUTOUT_LAYERS 64

int scene_intersect(const scene_scene *s, const scene_frame *fr, mx_vec3 org, mx_vec3 dir,
                    double tmin, double tmax, scene_hit *hit, long *tests)
{
    int k;
    if (!intersect_once(s, fr, org, dir, tmin, tmax, hit, tests))
        return 0;
    /* an opacity map: the hit counts with probability its opacity (a
     * stochastic alpha test, pbrt-v4's), else the ray goes on beyond it;
     * camera rays, shadow rays, photons and paths alike, so no light is
     * counted twice through a hole */
    for (k = 0; s->cutouts && k < CUTOUT_LAYERS; k++) {
        double o = opacity(s, hit);
        if (o >= 1 || ray_hash(org, dir, hit->t) < o)
            return 1;
        if (!intersect_once(s, fr, org, dir, hit->t * (1 + 1e-9), tmax, hit, tests))
            return 0;
    }
    return 1;
}

int scene_occluded(const scene_scene *s, const scene_frame *fr, mx_vec3 org, mx_vec3 dir,
                   double tmin, double tmax, long *tests)
{
    int sp = 0;
    double t0, t1;
    uint32_t stack[TOP_STACK];
    if (s->cutouts) {
        scene_hit h;
        return scene_intersect(s, fr, org, dir, tmin, tmax, &h, tests);
    }
    if (s->world)
        return bvh8_occluded(fr->world, org, dir, tmin, tmax, tests);
    if (!fr->top.nnodes || !geom_box_clip(fr->top.nodes[0].box, org, dir, tmin, tmax, &t0, &t1))
        return 0;
    stack[sp++] = 0;
    while (sp) {
        const bvh_node *nd = &fr->top.nodes[stack[--sp]];
        if (nd->n) {
            uint32_t k;
            for (k = 0; k < nd->n; k++) {
                mx_vec3 o, d;
                const scene_object *ob = object_ray(s, fr, (int)fr->top.idx[nd->a + k], org, dir,
                                                    tmin, tmax, &o, &d);
                if (ob && accel_occluded(&ob->acc, o, d, tmin, tmax, tests))
                    return 1;
            }
        } else {
            if (geom_box_clip(fr->top.nodes[nd->a].box, org, dir, tmin, tmax, &t0, &t1))
                stack[sp++] = nd->a;
            if (geom_box_clip(fr->top.nodes[nd->a + 1].box, org, dir, tmin, tmax, &t0, &t1))
                stack[sp++] = nd->a + 1;
        }
    }
    return 0;
}

int scene_occluded_n(const scene_scene *s, const scene_frame *fr, mx_vec3 org,
                     const mx_vec3 *dirs, int n, double tmin, double tmax, int *blocked,
                     long *tests)
{
    int i, count = 0;
    if (s->world && !s->cutouts)
        return bvh8_occluded_n(fr->world, org, dirs, n, tmin, tmax, blocked, tests);
    for (i = 0; i < n; i++)
        count += blocked[i] = scene_occluded(s, fr, org, dirs[i], tmin, tmax, tests);
    return count;
}

void scene_background(const scene_scene *s, double bg[3])
{
    memcpy(bg, s->background, sizeof s->background);
}

void scene_environment(const scene_scene *s, double env[3])
{
    memcpy(env, s->sky, sizeof s->sky);
}

void scene_coefficients(const scene_scene *s, const scene_hit *h, double kd[3], double ks[3])
{
    const scene_material *m = &s->mats[h->mat];
    const scene_map *sm = &m->maps[SCENE_MAP_SPECULAR];
    double f[3], spec[3];
    int c, tex = h->has_uv && tex_loaded(&m->tex), mapped = h->has_uv && tex_loaded(&sm->tex);
    if (!tex && !mapped) {
        memcpy(kd, m->kd, sizeof m->kd);
        memcpy(ks, m->ks, sizeof m->ks);
        return;
    }
    /* thesis sec. 1.8: the texel (linear) becomes kd, then kd and ks are
     * scaled to satisfy eq. 1.5 (with kt and kr, eq. 1.9-1.10), by one
     * factor for all channels unless energy_conservation is channel; a
     * specular map's texel, blended with the specular colour by its
     * amount, becomes ks in the same way */
    if (tex)
        tex_sample(&m->tex, &m->map, h->uv[0], h->uv[1], kd);
    else
        memcpy(kd, m->kd, sizeof m->kd);
    if (mapped)
        tex_sample(&sm->tex, &sm->map, h->uv[0], h->uv[1], spec);
    for (c = 0; c < 3; c++) {
        double rest = 1 - m->kt[c] - m->kr[c], sum;
        ks[c] = mapped ? (1 - sm->amount) * m->ks_raw[c] + sm->amount * m->spec_gain * spec[c]
                       : m->ks_raw[c];
        sum = kd[c] + ks[c];
        f[c] = sum > rest && sum > 0 ? fmax(rest, 0) / sum : 1;
    }
    scene_one_factor(s, f);
    for (c = 0; c < 3; c++) {
        kd[c] *= f[c];
        ks[c] *= f[c];
    }
}

/* the first of n entries whose cumulative weight exceeds target (the last
 * when rounding puts target at or past the total) */
static size_t cdf_find(const double *cdf, size_t n, double target)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (cdf[mid] <= target)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo >= n && n > 0 ? n - 1 : lo;
}

void scene_area_point(const scene_area_state *a, double u1, double u2, mx_vec3 *x, mx_vec3 *n)
{
    double target = u1 * a->area, prev;
    size_t lo = cdf_find(a->cdf, a->ntris, target); /* the triangle */
    prev = lo ? a->cdf[lo - 1] : 0;
    /* u1 reused inside the triangle keeps the stratification */
    u1 = a->cdf[lo] > prev ? (target - prev) / (a->cdf[lo] - prev) : 0;
    if (!(u1 >= 0))
        u1 = 0;
    if (u1 > 1)
        u1 = 1;
    *x = mc_triangle(a->v[lo][0], a->v[lo][1], a->v[lo][2], u1, u2);
    *n = a->n[lo];
}

double scene_spot_factor(const scene_scene *s, const scene_frame *fr, int i, mx_vec3 wi)
{
    const scene_light_state *l = &fr->lights[i];
    double ca;
    if (!s->lights[i].spot)
        return 1;
    /* full inside the hotspot, none outside the falloff, smoothstep in the
     * cosine between */
    ca = -mx_dot(wi, l->axis);
    if (ca <= l->cos_fall)
        return 0;
    if (ca < l->cos_hot) {
        double t = (ca - l->cos_fall) / (l->cos_hot - l->cos_fall);
        return t * t * (3 - 2 * t);
    }
    return 1;
}

int scene_pick_light(const scene_scene *s, const scene_frame *fr, double u, double *prob)
{
    int n = s->nlights + s->nareas, lo;
    if (!(fr->light_total > 0) || n == 0)
        return -1;
    lo = (int)cdf_find(fr->light_cdf, (size_t)n, u * fr->light_total);
    *prob = (fr->light_cdf[lo] - (lo ? fr->light_cdf[lo - 1] : 0)) / fr->light_total;
    return lo;
}
