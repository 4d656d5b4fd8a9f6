/* Photon tracing and the photon-map modes (thesis ch. 3, after Jensen,
 * "Realistic Image Synthesis Using Photon Mapping", 2001). */
#include "photon.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "fio.h"
#include "mc.h"
#include "rng.h"
#include "tf.h"

#define MAX_BOUNCES 256  /* trapped photons (TIR in a sphere) end here */
#define NORMAL_COS 0.9   /* photons "of the same surface": normals within 26 degrees */
#define GATHER_DEPTH 4   /* mirrors and glass followed by a gather ray */
#define IRR_CANDIDATES 8 /* precomputed points looked at for the nearest on the surface */

static double avg3(const double v[3]) { return (v[0] + v[1] + v[2]) / 3; }

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static mx_vec3 uniform_sphere(double u1, double u2)
{
    double z = 1 - 2 * u1, r = sqrt(fmax(0, 1 - z * z)), a = 2 * MX_PI * u2;
    return mx_v3(r * cos(a), r * sin(a), z);
}

/* The environment as a photon source (pbrt-v4's UniformInfiniteLight::
 * SampleLe): a uniform direction d, from a uniform point of the disc of the
 * scene's bounding sphere facing it; the power it sends through the
 * sphere is 4 pi^2 R^2 L.  0 when there is none. */
static double env_power(const sc_scene *s, const sc_frame *fr, mx_vec3 *c, double *R)
{
    if (!s->has_env || !sc_frame_sphere(fr, c, R))
        return 0;
    return 4 * MX_PI * MX_PI * *R * *R * (s->env[0] + s->env[1] + s->env[2]) / 3;
}

static void emit_env(const sc_scene *s, mx_vec3 c, double R, double pick, rn_state *r,
                     mx_vec3 *org, mx_vec3 *dir, double power[3])
{
    mx_vec3 t1, t2;
    double u1 = rn_uniform(r), u2 = rn_uniform(r), rr = R * sqrt(rn_uniform(r)),
           a = 2 * MX_PI * rn_uniform(r);
    int k;
    *dir = mx_scale3(uniform_sphere(u1, u2), -1);
    mc_basis(*dir, &t1, &t2);
    *org = mx_add(mx_sub(c, mx_scale3(*dir, R)),
                  mx_add(mx_scale3(t1, rr * cos(a)), mx_scale3(t2, rr * sin(a))));
    for (k = 0; k < 3; k++)
        power[k] = 4 * MX_PI * MX_PI * R * R * s->env[k] / pick;
}

/* the light a photon leaves, chosen by power (sec. 3.1.1.2), the
 * environment among them: -1 for the environment (*pick its
 * probability), -2 when nothing emits.  Without an environment the
 * choice is the next-event estimation's own, sc_pick_light. */
static int pick_source(const sc_scene *s, const sc_frame *fr, rn_state *r, double *pick,
                       mx_vec3 *c, double *R)
{
    double pe = env_power(s, fr, c, R), u = rn_uniform(r), total;
    int lo;
    if (!(pe > 0)) {
        lo = sc_pick_light(s, fr, u, pick);
        return lo < 0 ? -2 : lo;
    }
    total = fr->light_total + pe;
    if (u * total >= fr->light_total || !(fr->light_total > 0)) {
        *pick = pe / total;
        return -1;
    }
    lo = sc_pick_light(s, fr, u * total / fr->light_total, pick);
    *pick *= fr->light_total / total;
    return lo;
}

/* a photon leaving a light chosen by power; its power is P_i / p_i, to be
 * divided by the number emitted (eq. 3.1, sec. 3.1.1.2).  With photon_aim
 * an omni or spot light outside the bounding sphere of the scene sends it
 * into the cone that holds the sphere, with power times the cone's part of
 * the sphere of directions, (1 - cos) / 2: the same expected light on
 * every surface, no photon wasted on the void. */
static int emit(const sc_scene *s, const sc_frame *fr, rn_state *r, mx_vec3 *org, mx_vec3 *dir,
                double power[3])
{
    double pick, R = 0;
    mx_vec3 sc = mx_v3(0, 0, 0);
    int lo = pick_source(s, fr, r, &pick, &sc, &R), k;
    if (lo == -2)
        return 0;
    if (lo == -1) {
        emit_env(s, sc, R, pick, r, org, dir, power);
        return 1;
    }
    if (lo < s->nlights) {
        const sc_light_state *l = &fr->lights[lo];
        double f, part = 1, D;
        mx_vec3 to;
        *org = l->position;
        if (s->opt.photon_aim && (R > 0 || sc_frame_sphere(fr, &sc, &R)) &&
            (D = mx_len(to = mx_sub(sc, l->position))) > 1.001 * R) {
            double cmax = sqrt(1 - (R / D) * (R / D));
            *dir = mc_cone(mx_scale3(to, 1 / D), cmax, rn_uniform(r), rn_uniform(r));
            part = 0.5 * (1 - cmax);
        } else {
            *dir = uniform_sphere(rn_uniform(r), rn_uniform(r));
        }
        /* a spot light sends the omni light's intensity inside its cone */
        f = sc_spot_factor(s, fr, lo, mx_scale3(*dir, -1));
        for (k = 0; k < 3; k++)
            power[k] = l->power[k] * f / pick * part;
    } else {
        const sc_area_state *a = &fr->areas[lo - s->nlights];
        mx_vec3 nl;
        double u1 = rn_uniform(r), u2 = rn_uniform(r);
        sc_area_point(a, u1, u2, org, &nl);
        /* cosine-distributed about the front normal (sec. 3.1.1.1) */
        *dir = mc_cosine(nl, rn_uniform(r), rn_uniform(r));
        *org = mx_add(*org, mx_scale3(nl, sh_offset(s, *org)));
        for (k = 0; k < 3; k++)
            power[k] = a->power[k] / pick;
    }
    return 1;
}

enum { FOR_GLOBAL, FOR_CAUSTIC };

/* ---- projection maps (sec. 3.1.2) -------------------------------------------- */

/* Directions of a point light: PZ x PP equal-area cells of the sphere
 * (z = cos theta and phi uniform); of an area light: PZ x PP cells of the
 * unit square of cosine-weighted directions (u1, u2).  A cell is set when
 * one of its sample rays (from random points, for area lights) meets a
 * specular or transparent surface first; the set is grown by one cell all
 * round so that objects between the samples are not lost.  Caustic photons
 * then leave only through set cells, with power times K1/K (eq. 3.2). */
#define PZ 64
#define PP 128
#define PSAMPLES 4

typedef struct {
    int nset;
    int *cells;  /* the set cells' indices */
} proj_map;

static int is_specular(const sc_material *m)
{
    return avg3(m->kt) > 0 || avg3(m->kr) > 0 || avg3(m->ks) > 0;
}

static mx_vec3 cell_dir(int light_is_area, mx_vec3 nl, int cell, double j1, double j2,
                        double *u1, double *u2)
{
    int iz = cell / PP, ip = cell % PP;
    *u1 = (iz + j1) / PZ;
    *u2 = (ip + j2) / PP;
    if (light_is_area)
        return mc_cosine(nl, *u1, *u2);
    return uniform_sphere(*u1, *u2);
}

static int build_proj(const sc_scene *s, const sc_frame *fr, int li, rn_state *r, proj_map *pm)
{
    unsigned char *set = calloc(PZ * PP, 1), *grown = calloc(PZ * PP, 1);
    int c, k, area = li >= s->nlights;
    pm->nset = 0;
    pm->cells = malloc(sizeof *pm->cells * PZ * PP);
    if (!set || !grown || !pm->cells) {
        free(set);
        free(grown);
        return -1;
    }
    for (c = 0; c < PZ * PP; c++)
        for (k = 0; k < PSAMPLES && !set[c]; k++) {
            mx_vec3 org, nl = mx_v3(0, 0, 1), d;
            double u1, u2;
            sc_hit h;
            if (area) {
                const sc_area_state *a = &fr->areas[li - s->nlights];
                sc_area_point(a, rn_uniform(r), rn_uniform(r), &org, &nl);
                org = mx_add(org, mx_scale3(nl, sh_offset(s, org)));
            } else {
                org = fr->lights[li].position;
            }
            d = cell_dir(area, nl, c, rn_uniform(r), rn_uniform(r), &u1, &u2);
            if (sc_intersect(s, fr, org, d, 0, HUGE_VAL, &h, NULL) && is_specular(&s->mats[h.mat]))
                set[c] = 1;
        }
    for (c = 0; c < PZ * PP; c++)
        if (set[c]) {
            int iz = c / PP, ip = c % PP, dz, dp;
            for (dz = -1; dz <= 1; dz++)
                for (dp = -1; dp <= 1; dp++) {
                    int z = iz + dz, q = (ip + dp + PP) % PP; /* phi wraps round */
                    if (z >= 0 && z < PZ)
                        grown[z * PP + q] = 1;
                }
        }
    for (c = 0; c < PZ * PP; c++)
        if (grown[c])
            pm->cells[pm->nset++] = c;
    free(set);
    free(grown);
    return 0;
}

/* a caustic photon: through a set cell of its light's projection map (the
 * environment has none: its photons go everywhere) */
static int emit_caustic(const sc_scene *s, const sc_frame *fr, const proj_map *maps, rn_state *r,
                        mx_vec3 *org, mx_vec3 *dir, double power[3])
{
    double pick, frac, u1, u2, R = 0;
    mx_vec3 sc;
    int lo = pick_source(s, fr, r, &pick, &sc, &R), k, cell;
    mx_vec3 nl = mx_v3(0, 0, 1);
    if (lo == -2)
        return 0;
    if (lo == -1) {
        emit_env(s, sc, R, pick, r, org, dir, power);
        return 1;
    }
    if (!maps[lo].nset) { /* this light reaches nothing specular: no caustic */
        power[0] = power[1] = power[2] = 0;
        return 1;
    }
    frac = (double)maps[lo].nset / (PZ * PP); /* K1 / K of eq. 3.2 */
    cell = maps[lo].cells[(int)(rn_uniform(r) * maps[lo].nset) % maps[lo].nset];
    if (lo < s->nlights) {
        const sc_light_state *l = &fr->lights[lo];
        double f;
        *org = l->position;
        *dir = cell_dir(0, nl, cell, rn_uniform(r), rn_uniform(r), &u1, &u2);
        f = sc_spot_factor(s, fr, lo, mx_scale3(*dir, -1));
        for (k = 0; k < 3; k++)
            power[k] = l->power[k] * f / pick * frac;
    } else {
        const sc_area_state *a = &fr->areas[lo - s->nlights];
        sc_area_point(a, rn_uniform(r), rn_uniform(r), org, &nl);
        *dir = cell_dir(1, nl, cell, rn_uniform(r), rn_uniform(r), &u1, &u2);
        *org = mx_add(*org, mx_scale3(nl, sh_offset(s, *org)));
        for (k = 0; k < 3; k++)
            power[k] = a->power[k] / pick * frac;
    }
    return 1;
}

/* one photon path (sec. 3.1.3-3.1.4) */
static void trace(const sc_scene *s, const sc_frame *fr, pm_map *map, int which, int first_hits,
                  long want, mx_vec3 org, mx_vec3 d, double power[3], rn_state *r)
{
    int depth, k, specular_only = 1;
    for (depth = 0; depth < MAX_BOUNCES; depth++) {
        sc_hit h;
        const sc_material *m;
        double kd[3], ks[3], pd, pt, pks, pkr, xi, w[3];
        mx_vec3 n, ngf, nd;
        int front;
        if (!sc_intersect(s, fr, org, d, 0, HUGE_VAL, &h, NULL))
            return;
        m = &s->mats[h.mat];
        front = sh_facing(&h, d, &ngf, &n);
        sc_coefficients(s, &h, kd, ks);
        pd = avg3(kd);
        if (pd > 0) {
            /* stored before the roulette, on diffuse surfaces only; the
             * direction kept is the one back towards where it came from */
            double pos[3], pw[3], back[3], nr[3];
            int caustic_path = specular_only && depth > 0;
            int store = which == FOR_CAUSTIC ? caustic_path
                                             : !caustic_path && (depth > 0 || first_hits);
            if (store && (long)map->n < want) { /* max_(caustic_)photon_count bound the map */
                pos[0] = h.p.x;
                pos[1] = h.p.y;
                pos[2] = h.p.z;
                back[0] = -d.x;
                back[1] = -d.y;
                back[2] = -d.z;
                nr[0] = ngf.x;
                nr[1] = ngf.y;
                nr[2] = ngf.z;
                memcpy(pw, power, sizeof pw);
                if (pm_store(map, pos, pw, back, nr))
                    return;
            }
            if (which == FOR_CAUSTIC && caustic_path)
                return; /* stored; what follows a diffuse hit is no caustic */
        } else if (which == FOR_CAUSTIC && !(avg3(m->kt) > 0 || avg3(m->kr) > 0 || avg3(ks) > 0)) {
            return;
        }
        /* Russian roulette on the averages (sec. 3.1.3) */
        pt = avg3(m->kt);
        pks = avg3(ks);
        pkr = avg3(m->kr);
        if (depth == 0 && which == FOR_GLOBAL && !first_hits && s->opt.photon_aim &&
            pd + pt + pks + pkr > 0) {
            /* RM_MONTE_CARLO_FAST keeps only photons that bounced: the
             * first bounce is never absorbed but its power scaled (the
             * branch weights below become k / (p / sum)), unbiased, and an
             * open scene's map fills sooner */
            double sum = pd + pt + pks + pkr;
            pd /= sum;
            pt /= sum;
            pks /= sum;
            pkr /= sum;
        }
        xi = rn_uniform(r);
        if (xi < pd) {
            if (which == FOR_CAUSTIC)
                return; /* a diffuse bounce ends a caustic path */
            nd = mc_cosine(n, rn_uniform(r), rn_uniform(r));
            if (mx_dot(nd, ngf) <= 0)
                return;
            for (k = 0; k < 3; k++)
                w[k] = kd[k] / pd;
            specular_only = 0;
            org = mx_add(h.p, mx_scale3(ngf, sh_offset(s, h.p)));
        } else if (xi < pd + pt) {
            org = sh_transmit(d, n, ngf, front, m->ri, &nd)
                      ? mx_sub(h.p, mx_scale3(ngf, sh_offset(s, h.p)))
                      : mx_add(h.p, mx_scale3(ngf, sh_offset(s, h.p)));
            for (k = 0; k < 3; k++)
                w[k] = m->kt[k] / pt;
        } else if (xi < pd + pt + pkr) {
            nd = sh_mirror(d, n, ngf);
            for (k = 0; k < 3; k++)
                w[k] = m->kr[k] / pkr;
            org = mx_add(h.p, mx_scale3(ngf, sh_offset(s, h.p)));
        } else if (xi < pd + pt + pkr + pks) {
            /* glossy: a perfect mirror (CR_MIRROR) or the Phong lobe
             * (CR_BRDF, weight f cos / pdf = ks (n+2)/(n+1) cos) */
            mx_vec3 axis = sh_reflect(d, n);
            double g = 1;
            if (s->opt.caustic_reflection == CR_BRDF) {
                nd = mc_phong(axis, m->ns, rn_uniform(r), rn_uniform(r));
                g = mx_dot(nd, n) * (m->ns + 2) / (m->ns + 1);
                if (mx_dot(nd, n) <= 0 || mx_dot(nd, ngf) <= 0)
                    return;
            } else {
                nd = sh_mirror(d, n, ngf);
            }
            for (k = 0; k < 3; k++)
                w[k] = ks[k] / pks * g;
            org = mx_add(h.p, mx_scale3(ngf, sh_offset(s, h.p)));
        } else {
            return; /* absorbed (already stored where diffuse) */
        }
        for (k = 0; k < 3; k++)
            power[k] *= w[k];
        d = nd;
    }
}

static int any_specular(const sc_scene *s)
{
    int i;
    for (i = 0; i < s->nmats; i++)
        if (s->mats[i].used &&
            (avg3(s->mats[i].kt) > 0 || avg3(s->mats[i].kr) > 0 || avg3(s->mats[i].ks) > 0))
            return 1;
    return 0;
}

/* photons are stored only where kd > 0 (sec. 3.1.4) */
static int any_diffuse(const sc_scene *s)
{
    int i;
    for (i = 0; i < s->nmats; i++)
        if (s->mats[i].used && (avg3(s->mats[i].kd) > 0 || tx_loaded(&s->mats[i].tex)))
            return 1;
    return 0;
}

static int fill(const sc_scene *s, const sc_frame *fr, pm_map *map, int which, int first_hits,
                long want, unsigned long seed, int frame, long *emitted)
{
    /* emit until the map holds `want` photons, or 100 times as many have
     * left the lights (an open scene keeps few) */
    long cap = 100 * want + 10000, i;
    proj_map *proj = NULL;
    int l, nl = s->nlights + s->nareas;
    long set = 0;
    if (which == FOR_CAUSTIC) {
        proj = calloc((size_t)nl + 1, sizeof *proj);
        if (!proj)
            return -1;
        for (l = 0; l < nl; l++) {
            rn_state r = rn_seed(seed, (uint64_t)(int64_t)frame, 0x51ED270B27ull, (uint64_t)l);
            if (build_proj(s, fr, l, &r, &proj[l])) {
                while (l >= 0)
                    free(proj[l--].cells);
                free(proj);
                return -1;
            }
            set += proj[l].nset;
        }
        if (!set && s->leave_out) /* no light reaches a specular surface: no caustic photon */
            cap = 0;
        if (!set && !s->leave_out) { /* --no-leave-out: emit them all the same */
            for (l = 0; l < nl; l++)
                free(proj[l].cells);
            free(proj);
            proj = NULL;
        }
    }
    for (i = 0; i < cap && (long)map->n < want; i++) {
        /* a tenth of the cap emitted and not a hundredth of the map kept:
         * the rest would not fill it either (a lone convex object keeps no
         * indirect photon); stop, and the map is warned about as short
         * (photon_aim's; the thesis emits to the cap) */
        if (s->opt.photon_aim && i == cap / 10 && (long)map->n * 100 < want)
            break;
        rn_state r = rn_seed(seed, (uint64_t)(int64_t)frame, 0x9E3779B97F4A7C15ull + (uint64_t)which,
                             (uint64_t)i);
        mx_vec3 org, d;
        double power[3];
        if (!(proj ? emit_caustic(s, fr, proj, &r, &org, &d, power)
                   : emit(s, fr, &r, &org, &d, power)))
            break;
        if (power[0] > 0 || power[1] > 0 || power[2] > 0)
            trace(s, fr, map, which, first_hits, want, org, d, power, &r);
    }
    if (proj) {
        for (l = 0; l < nl; l++)
            free(proj[l].cells);
        free(proj);
    }
    *emitted = i;
    /* eq. 3.1: each photon carries P / n_e */
    if (i > 0) {
        size_t k;
        for (k = 1; k <= map->n; k++) {
            map->ph[k].power[0] /= (float)i;
            map->ph[k].power[1] /= (float)i;
            map->ph[k].power[2] /= (float)i;
        }
    }
    return pm_balance(map);
}

/* Christensen, "Faster photon map global illumination" (JGT 1999): the
 * irradiance of both maps at every 4th global photon, looked up by final
 * gathering with one nearest-neighbour search instead of two k-searches */
static int precompute(const sc_scene *s, ph_maps *maps)
{
    size_t i;
    int k = pm_k(&maps->global, s->opt.estimate_photon_count);
    int kc = pm_k(&maps->caustic, s->opt.estimate_caustic_photon_count);
    int kmax = k > kc ? k : kc; /* scratch for k entries, at most a map's photons */
    double md = s->opt.max_search_dist;
    pm_found *f = malloc(sizeof *f * (size_t)kmax);
    if (!f)
        return -1;
    for (i = 1; i <= maps->global.n; i += 4) {
        const pm_photon *p = &maps->global.ph[i];
        double x[3], n[3], E[3], Ec[3];
        int c;
        for (c = 0; c < 3; c++)
            x[c] = p->pos[c];
        pm_normal(&maps->global, p, n);
        pm_irradiance(&maps->global, x, n, NORMAL_COS, k, md * md, s->opt.kernel_type, f, E, NULL);
        if (maps->caustic.n >= 2 &&
            pm_irradiance(&maps->caustic, x, n, NORMAL_COS, kc, md * md, s->opt.kernel_type, f,
                          Ec, NULL))
            for (c = 0; c < 3; c++)
                E[c] += Ec[c];
        /* stored with the normal as its direction, so that pm_irradiance's
         * side test keeps it */
        if (pm_store(&maps->irradiance, x, E, n, n)) {
            free(f);
            return -1;
        }
    }
    free(f);
    maps->has_irradiance = 1;
    return pm_balance(&maps->irradiance);
}

/* a map that ended far short of its target (the emission cap of fill()
 * reached): an open scene where little light comes back, or none reaches
 * what the map is for; the estimates then rest on fewer photons */
static void short_map(err_ctx *e, int frame, const char *which, size_t n, long want,
                      long emitted)
{
    if (want > 0 && (long)n < want / 2)
        err_warn(e, "frame %d: the %s photon map holds %zu of its %ld photons after %ld were "
                 "emitted (little light %s); its estimates rest on fewer photons", frame, which,
                 n, want, emitted,
                 which[0] == 'g' ? "comes back to the surfaces in this scene"
                                 : "reaches a diffuse surface through mirrors or glass");
}

int ph_build(const sc_scene *s, const sc_frame *fr, unsigned long seed, int frame, ph_maps *maps,
             err_ctx *e)
{
    double t0 = now();
    int first_hits = s->opt.render_mode == RM_MONTE_CARLO;
    int stored = any_diffuse(s) || !s->leave_out; /* leave-out: no surface keeps a photon */
    memset(maps, 0, sizeof *maps);
    pm_init(&maps->global);
    pm_init(&maps->caustic);
    if (stored && fill(s, fr, &maps->global, FOR_GLOBAL, first_hits, s->opt.max_photon_count,
                       seed, frame, &maps->emitted_global))
        return err_set(e, "out of memory tracing photons");
    if (!stored)
        pm_balance(&maps->global);
    maps->has_caustic = (any_specular(s) && stored) || !s->leave_out;
    if (maps->has_caustic &&
        fill(s, fr, &maps->caustic, FOR_CAUSTIC, 0, s->opt.max_caustic_photon_count, seed, frame,
             &maps->emitted_caustic))
        return err_set(e, "out of memory tracing photons");
    if (!maps->has_caustic)
        pm_balance(&maps->caustic);
    if (stored)
        short_map(e, frame, "global", maps->global.n, s->opt.max_photon_count,
                  maps->emitted_global);
    if (maps->has_caustic && maps->emitted_caustic > 0)
        short_map(e, frame, "caustic", maps->caustic.n, s->opt.max_caustic_photon_count,
                  maps->emitted_caustic);
    pm_init(&maps->irradiance);
    if (s->opt.precompute_irradiance && s->opt.render_mode == RM_MONTE_CARLO &&
        precompute(s, maps))
        return err_set(e, "out of memory precomputing irradiance");
    maps->seconds = now() - t0;
    return 0;
}

void ph_release(ph_maps *maps)
{
    pm_release(&maps->global);
    pm_release(&maps->caustic);
    pm_release(&maps->irradiance);
}

/* ---- radiance ---------------------------------------------------------------- */

enum { MAP_GLOBAL, MAP_CAUSTIC, MAP_IRRADIANCE };

/* the irradiance estimate of one map at p (eq. 3.8 with a kernel), or the
 * nearest precomputed irradiance */
static void irradiance(const sc_scene *s, const ph_maps *maps, int which, mx_vec3 p, mx_vec3 n,
                       double E[3], double *var)
{
    pm_found found[512], *f = found;
    const pm_map *map = which == MAP_GLOBAL ? &maps->global
                        : which == MAP_CAUSTIC ? &maps->caustic : &maps->irradiance;
    int k = which == MAP_GLOBAL ? s->opt.estimate_photon_count
            : which == MAP_CAUSTIC ? s->opt.estimate_caustic_photon_count : 1;
    double x[3], nn[3], md = s->opt.max_search_dist, r2;
    E[0] = E[1] = E[2] = 0;
    if (var)
        *var = 0;
    if (map->n < (which == MAP_IRRADIANCE ? 1u : 2u))
        return;
    x[0] = p.x;
    x[1] = p.y;
    x[2] = p.z;
    nn[0] = n.x;
    nn[1] = n.y;
    nn[2] = n.z;
    if (which == MAP_IRRADIANCE) {
        /* the nearest precomputed point on this surface: of the few
         * nearest, the nearest within PM_SLAB of its distance from the
         * tangent plane (pm_irradiance's disc), so that a point across a
         * thin wall or on a box above the floor never serves; where none
         * does, the maps' own estimate */
        int cnt = pm_locate(map, x, nn, NORMAL_COS, IRR_CANDIDATES, md * md, f, &r2), i;
        const pm_photon *best = NULL;
        double bd = HUGE_VAL;
        for (i = 0; i < cnt; i++) {
            const pm_photon *q = f[i].p;
            double off = (q->pos[0] - x[0]) * nn[0] + (q->pos[1] - x[1]) * nn[1] +
                         (q->pos[2] - x[2]) * nn[2];
            if (off * off <= PM_SLAB * PM_SLAB * f[i].d2 && f[i].d2 < bd) {
                bd = f[i].d2;
                best = q;
            }
        }
        if (!best) {
            double Ec[3], vc = 0;
            int c;
            irradiance(s, maps, MAP_GLOBAL, p, n, E, var);
            irradiance(s, maps, MAP_CAUSTIC, p, n, Ec, var ? &vc : NULL);
            for (c = 0; c < 3; c++)
                E[c] += Ec[c];
            if (var)
                *var += vc;
            return;
        }
        E[0] = best->power[0];
        E[1] = best->power[1];
        E[2] = best->power[2];
        /* stored without its variance: that of a uniform density */
        if (var)
            *var = (E[0] * E[0] + E[1] * E[1] + E[2] * E[2]) *
                   pm_relvar_uniform(s->opt.kernel_type, s->opt.estimate_photon_count);
        return;
    }
    k = pm_k(map, k); /* no more scratch than the map has photons */
    if (k > 512) {
        f = malloc(sizeof *f * (size_t)k);
        if (!f)
            return;
    }
    {
        double v[3];
        pm_irradiance(map, x, nn, NORMAL_COS, k, md * md, s->opt.kernel_type, f, E, var ? v : NULL);
        if (var)
            *var = v[0] + v[1] + v[2];
    }
    if (f != found)
        free(f);
}

/* kd/pi times the (temporally filtered) estimate of one kind of map */
static void estimate(const sc_scene *s, const ph_window *win, int which, mx_vec3 p, mx_vec3 n,
                     const double kd[3], double out[3])
{
    double E[3];
    int c;
    if (s->opt.temporal_filter_type == TEMPORAL_FILTER_NONE || win->m + win->k == 0) {
        irradiance(s, win->maps[win->m], which, p, n, E, NULL);
    } else {
        double L[PH_WINDOW_MAX][3], var[PH_WINDOW_MAX];
        int j, noise = s->opt.temporal_filter_noise > 0;
        tf_params tp;
        tp.type = s->opt.temporal_filter_type;
        tp.M = win->M;
        tp.K = win->K;
        tp.alpha = s->opt.temporal_filter_alpha;
        tp.bilateral = s->opt.bilateral;
        tp.bilateral_weight = s->opt.bilateral_weight;
        tp.noise = s->opt.temporal_filter_noise;
        for (j = -win->m; j <= win->k; j++)
            irradiance(s, win->maps[j + win->m], which, p, n, L[j + win->m],
                       noise ? &var[j + win->m] : NULL);
        tf_filter(&tp, win->m, win->k, (const double(*)[3])L, noise ? var : NULL, E, NULL, NULL);
    }
    for (c = 0; c < 3; c++)
        out[c] += kd[c] / MX_PI * E[c];
}

/* what a gather or glossy sample ray brings back: the maps' estimate at
 * the first diffuse surface it meets (through mirrors and glass), without
 * emission (direct light is the shadow rays' at the shading point) */
static void gather(const sc_scene *s, const sc_frame *fr, const ph_window *win, mx_vec3 org,
                   mx_vec3 d, int depth, double out[3], sh_counters *c)
{
    sc_hit h;
    const sc_material *m;
    const ph_maps *maps = win->maps[win->m];
    mx_vec3 n, ngf;
    double kd[3], ks[3], L[3];
    int front, k;
    out[0] = out[1] = out[2] = 0;
    if (!sh_cast(s, fr, org, d, &h, out, c)) {
        /* the sky straight through is direct light: the shadow rays' */
        if (s->has_env)
            out[0] = out[1] = out[2] = 0;
        return;
    }
    m = &s->mats[h.mat];
    front = sh_facing(&h, d, &ngf, &n);
    sc_coefficients(s, &h, kd, ks);
    if (avg3(kd) > 0) {
        if (maps->has_irradiance && maps->irradiance.n > 0) {
            estimate(s, win, MAP_IRRADIANCE, h.p, ngf, kd, out);
        } else {
            /* RM_MONTE_CARLO's global map holds first hits: all the light at h */
            estimate(s, win, MAP_GLOBAL, h.p, ngf, kd, out);
            estimate(s, win, MAP_CAUSTIC, h.p, ngf, kd, out);
        }
    }
    if (depth >= GATHER_DEPTH)
        return;
    if (avg3(m->kr) > 0) {
        mx_vec3 rd = sh_mirror(d, n, ngf);
        gather(s, fr, win, mx_add(h.p, mx_scale3(ngf, sh_offset(s, h.p))), rd, depth + 1, L, c);
        for (k = 0; k < 3; k++)
            out[k] += m->kr[k] * L[k];
    }
    if (avg3(m->kt) > 0) {
        mx_vec3 t, p;
        p = sh_transmit(d, n, ngf, front, m->ri, &t)
                ? mx_sub(h.p, mx_scale3(ngf, sh_offset(s, h.p)))
                : mx_add(h.p, mx_scale3(ngf, sh_offset(s, h.p)));
        gather(s, fr, win, p, t, depth + 1, L, c);
        for (k = 0; k < 3; k++)
            out[k] += m->kt[k] * L[k];
    }
}

/* ph_radiance with the weight of this ray's branch (sh_branch) */
static void radiance(const sc_scene *s, const sc_frame *fr, const ph_window *win, mx_vec3 org,
                     mx_vec3 dir, int depth, double weight, double out[3], sh_counters *c,
                     rn_state *r)
{
    sc_hit h;
    const sc_material *m;
    mx_vec3 d = mx_norm(dir), wo, n, ngf, p;
    double kd[3], ks[3], w;
    int front, k;
    out[0] = out[1] = out[2] = 0;
    if (!sh_cast(s, fr, org, d, &h, out, c))
        return;
    m = &s->mats[h.mat];
    wo = mx_scale3(d, -1);
    front = sh_facing(&h, d, &ngf, &n);
    p = mx_add(h.p, mx_scale3(ngf, sh_offset(s, h.p)));
    if (m->is_light && front)
        for (k = 0; k < 3; k++)
            out[k] += m->emit[k] / MX_PI;
    sc_coefficients(s, &h, kd, ks);
    if (avg3(kd) + avg3(ks) > 0)
        sh_direct(s, fr, &h, n, ngf, wo, kd, ks, m->ns, out, c, r); /* term 3.11 */
    if (avg3(kd) > 0) {
        /* term 3.13: caustics from their map ... */
        estimate(s, win, MAP_CAUSTIC, h.p, ngf, kd, out);
        if (s->opt.render_mode == RM_MONTE_CARLO_FAST) {
            /* ... indirect light straight from the global map */
            estimate(s, win, MAP_GLOBAL, h.p, ngf, kd, out);
        } else {
            /* ... or by final gathering (sec. 3.5): N^2 strata over
             * (cos^2 theta, phi) with cosine-distributed directions, so
             * the estimate is kd times the mean of what the rays bring */
            int g = s->opt.final_gather_diffuse_samples, j, total = g * g;
            double sum[3] = {0, 0, 0}, L[3];
            for (j = 0; j < total; j++) {
                double u1 = ((j % g) + rn_uniform(r)) / g, u2 = ((j / g) + rn_uniform(r)) / g;
                mx_vec3 gd = mc_cosine(n, u1, u2);
                if (mx_dot(gd, ngf) <= 0)
                    continue;
                gather(s, fr, win, p, gd, 0, L, c);
                for (k = 0; k < 3; k++)
                    sum[k] += L[k];
            }
            for (k = 0; k < 3; k++)
                out[k] += kd[k] * sum[k] / total;
        }
    }
    if (s->opt.render_mode == RM_MONTE_CARLO && avg3(ks) > 0) {
        /* term 3.12: glossy reflection of caustic and indirect light by
         * BRDF-sampled rays ending in map estimates (sec. 3.4.2); f cos /
         * pdf = ks (n+2)/(n+1) cos for the exact lobe sample */
        int j, total = s->opt.final_gather_specular_samples;
        double sum[3] = {0, 0, 0}, L[3];
        mx_vec3 axis = sh_reflect(d, n);
        for (j = 0; j < total; j++) {
            double u1, u2, cn;
            mx_vec3 gd;
            mc_stratum(j, total, rn_uniform(r), rn_uniform(r), &u1, &u2);
            gd = mc_phong(axis, m->ns, u1, u2);
            cn = mx_dot(gd, n);
            if (cn <= 0 || mx_dot(gd, ngf) <= 0)
                continue;
            gather(s, fr, win, p, gd, 0, L, c);
            for (k = 0; k < 3; k++)
                sum[k] += L[k] * cn;
        }
        for (k = 0; k < 3; k++)
            out[k] += ks[k] * (m->ns + 2) / (m->ns + 1) * sum[k] / total;
    }
    if (depth >= s->opt.recursion)
        return;
    {
        double kr[3], kt[3], L[3];
        int mirror, glass;
        memcpy(kr, m->kr, sizeof kr);
        memcpy(kt, m->kt, sizeof kt);
        mirror = avg3(kr) > 0;
        glass = avg3(kt) > 0;
        if (glass) {
            mx_vec3 t;
            if (sh_transmit(d, n, ngf, front, m->ri, &t)) {
                if (sh_branch(s, weight, kt, &w)) {
                    radiance(s, fr, win, mx_sub(h.p, mx_scale3(ngf, sh_offset(s, h.p))), t,
                             depth + 1, w, L, c, r);
                    for (k = 0; k < 3; k++)
                        out[k] += kt[k] * L[k];
                }
            } else {
                for (k = 0; k < 3; k++)
                    kr[k] += kt[k];
                mirror = 1;
            }
        }
        if (mirror && sh_branch(s, weight, kr, &w)) {
            mx_vec3 rd = sh_mirror(d, n, ngf);
            radiance(s, fr, win, p, rd, depth + 1, w, L, c, r);
            for (k = 0; k < 3; k++)
                out[k] += kr[k] * L[k];
        }
    }
}

void ph_radiance(const sc_scene *s, const sc_frame *fr, const ph_window *win, mx_vec3 org,
                 mx_vec3 dir, int depth, double out[3], sh_counters *c, rn_state *r)
{
    radiance(s, fr, win, org, dir, depth, 1.0, out, c, r);
}

/* ---- files -------------------------------------------------------------------- */

static void put_u32(unsigned char *b, uint32_t v)
{
    b[0] = v & 255;
    b[1] = (v >> 8) & 255;
    b[2] = (v >> 16) & 255;
    b[3] = (v >> 24) & 255;
}

static uint32_t get_u32(const unsigned char *b)
{
    return (uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24);
}

static void put_f32(unsigned char *b, float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    put_u32(b, u);
}

static float get_f32(const unsigned char *b)
{
    uint32_t u = get_u32(b);
    float f;
    memcpy(&f, &u, 4);
    return f;
}

static int write_map(FILE *fp, const pm_map *m, uint32_t kind, long emitted)
{
    unsigned char h[20], rec[28];
    size_t i;
    put_u32(h, kind);
    put_u32(h + 4, (uint32_t)(m->n & 0xFFFFFFFFu));
    put_u32(h + 8, (uint32_t)((uint64_t)m->n >> 32));
    put_u32(h + 12, (uint32_t)((uint64_t)emitted & 0xFFFFFFFFu));
    put_u32(h + 16, (uint32_t)((uint64_t)emitted >> 32));
    if (fwrite(h, 1, 20, fp) != 20)
        return -1;
    for (i = 1; i <= m->n; i++) {
        const pm_photon *p = &m->ph[i];
        int c;
        for (c = 0; c < 3; c++) {
            put_f32(rec + 4 * c, p->pos[c]);
            put_f32(rec + 12 + 4 * c, p->power[c]);
        }
        rec[24] = p->theta;
        rec[25] = p->phi;
        rec[26] = p->ntheta;
        rec[27] = p->nphi;
        if (fwrite(rec, 1, 28, fp) != 28)
            return -1;
    }
    if (m->n && fwrite(m->axis + 1, 1, m->n, fp) != m->n)
        return -1;
    return 0;
}

int ph_save(const char *path, const ph_maps *maps, int frame, int mode, err_ctx *e)
{
    char tmp[4200];
    unsigned char h[24];
    FILE *fp;
    const char *slash = strrchr(path, '/');
    int bad;
    snprintf(tmp, sizeof tmp, "%.*s.%s.tmp%ld", slash ? (int)(slash - path + 1) : 0, path,
             slash ? slash + 1 : path, (long)getpid());
    fp = fopen(tmp, "wb");
    if (!fp)
        return err_set(e, "%s: cannot write: %s", path, strerror(errno));
    memcpy(h, "R3DSPHM1", 8);
    put_u32(h + 8, 1);
    put_u32(h + 12, (uint32_t)frame);
    put_u32(h + 16, (uint32_t)mode);
    put_u32(h + 20, 3);
    bad = fwrite(h, 1, 24, fp) != 24 || write_map(fp, &maps->global, 0, maps->emitted_global) ||
          write_map(fp, &maps->caustic, 1, maps->emitted_caustic) ||
          write_map(fp, &maps->irradiance, 2, 0);
    if (fclose(fp) || bad || rename(tmp, path)) {
        remove(tmp);
        return err_set(e, "%s: cannot write: %s", path, strerror(errno ? errno : EIO));
    }
    return 0;
}

static int read_map(const unsigned char *d, size_t size, size_t *pos, pm_map *m, uint32_t want,
                    long *emitted, const char *path, err_ctx *e)
{
    uint64_t n;
    size_t i, at = *pos;
    if (size - at < 20)
        return err_set(e, "%s: byte %zu: the file ends inside a map header", path, at);
    if (get_u32(d + at) != want)
        return err_set(e, "%s: byte %zu: map of kind %u where kind %u belongs", path, at,
                       get_u32(d + at), want);
    n = get_u32(d + at + 4) | ((uint64_t)get_u32(d + at + 8) << 32);
    if (emitted)
        *emitted = (long)(get_u32(d + at + 12) | ((uint64_t)get_u32(d + at + 16) << 32));
    at += 20;
    if (n > (size - at) / 29)
        return err_set(e, "%s: byte %zu: the map claims %llu photons but the file holds at most "
                       "%zu", path, at - 20, (unsigned long long)n, (size - at) / 29);
    pm_init(m);
    m->ph = malloc(sizeof *m->ph * ((size_t)n + 1));
    m->axis = malloc((size_t)n + 1);
    if (!m->ph || !m->axis)
        return err_set(e, "%s: out of memory", path);
    m->n = (size_t)n;
    m->cap = (size_t)n + 1;
    for (i = 1; i <= m->n; i++, at += 28) {
        pm_photon *p = &m->ph[i];
        int c;
        for (c = 0; c < 3; c++) {
            p->pos[c] = get_f32(d + at + 4 * c);
            p->power[c] = get_f32(d + at + 12 + 4 * c);
            if (!isfinite(p->pos[c]) || !isfinite(p->power[c]))
                return err_set(e, "%s: byte %zu: photon %zu is not finite", path, at, i);
            /* a power no tracing stores: damage, which would give negative
             * or overflowing pixels */
            if (!(p->power[c] >= 0) || p->power[c] > PH_POWER_MAX)
                return err_set(e, "%s: byte %zu: photon %zu has the power %g (W), outside 0 "
                               "to %g", path, at + 12 + 4 * (size_t)c, i, p->power[c],
                               PH_POWER_MAX);
            if (p->pos[c] < m->lo[c])
                m->lo[c] = p->pos[c];
            if (p->pos[c] > m->hi[c])
                m->hi[c] = p->pos[c];
        }
        p->theta = d[at + 24];
        p->phi = d[at + 25];
        p->ntheta = d[at + 26];
        p->nphi = d[at + 27];
    }
    for (i = 1; i <= m->n; i++, at++) {
        if (d[at] > 2)
            return err_set(e, "%s: byte %zu: splitting axis %u", path, at, d[at]);
        m->axis[i] = d[at];
    }
    m->balanced = 1;
    *pos = at;
    return 0;
}

int ph_load(const char *path, ph_maps *maps, int frame, int mode, err_ctx *e)
{
    unsigned char *d;
    size_t size, pos = 24;
    int rc;
    memset(maps, 0, sizeof *maps);
    pm_init(&maps->global);
    pm_init(&maps->caustic);
    pm_init(&maps->irradiance);
    if (fio_read(path, 0, &d, &size, e))
        return -1;
    if (size < 24 || memcmp(d, "R3DSPHM1", 8) || get_u32(d + 8) != 1 || get_u32(d + 20) != 3) {
        free(d);
        return err_set(e, "%s: byte 0: not a photon map file of this renderer (version 1)", path);
    }
    if (get_u32(d + 16) != (uint32_t)mode) {
        rc = err_set(e, "%s: byte 16: the maps were traced for render_mode %s, not %s", path,
                     cfg_enum_name("render_mode", (int)get_u32(d + 16)),
                     cfg_enum_name("render_mode", mode));
        free(d);
        return rc;
    }
    if ((int32_t)get_u32(d + 12) != frame) {
        /* a file renamed or copied to another frame's name: its light is
         * another frame's, and the frame rendered from it would be wrong
         * without a word */
        rc = err_set(e, "%s: byte 12: the maps were traced for frame %d, not %d", path,
                     (int)(int32_t)get_u32(d + 12), frame);
        free(d);
        return rc;
    }
    rc = read_map(d, size, &pos, &maps->global, 0, &maps->emitted_global, path, e) ||
         read_map(d, size, &pos, &maps->caustic, 1, &maps->emitted_caustic, path, e) ||
         read_map(d, size, &pos, &maps->irradiance, 2, NULL, path, e);
    if (!rc && pos != size)
        rc = err_set(e, "%s: byte %zu: %zu bytes after the last map", path, pos,
                     size - pos);
    free(d);
    if (rc) {
        ph_release(maps);
        return -1;
    }
    maps->has_caustic = maps->caustic.n > 0;
    maps->has_irradiance = maps->irradiance.n > 0;
    return 0;
}
