/* Photon emission, tracing and the maps of a frame (thesis sec. 3.1, after
 * Jensen, "Realistic Image Synthesis Using Photon Mapping", 2001), and the
 * photon integrators' parameters (photon.h). */
#include "photon.h"
#include "clk.h"

#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "arr.h"
#include "mc.h"
#include "rng.h"

#define MAX_BOUNCES 256 /* trapped photons (TIR in a sphere) end here */
/* the streams of a progressive pass's photons: pass 0's are the one-pass
 * maps' own */
#define PASS_STREAM(pass) ((uint64_t)(pass) << 40)

/* kernel_type's values are pm.h's kernels (a negative array size, a
 * compile error, where they differ) */
typedef char
    kernel_type_is_pm_kernel[(int)KERNEL_SIMPLE == (int)PM_KERNEL_SIMPLE &&
                                     (int)KERNEL_CONE == (int)PM_KERNEL_CONE &&
                                     (int)KERNEL_GAUSS == (int)PM_KERNEL_GAUSS &&
                                     (int)KERNEL_EPANECHNIKOV == (int)PM_KERNEL_EPANECHNIKOV
                                 ? 1
                                 : -1];

void photon_params_init(photon_params *p, const cfg_options *o, int first_hits, int gathers,
                        int leave_out)
{
    memset(p, 0, sizeof *p);
    p->max_global = o->max_photon_count;
    p->max_caustic = o->max_caustic_photon_count;
    p->first_hits = first_hits;
    p->aim = o->photon_aim;
    p->caustic_brdf = o->caustic_reflection == CR_BRDF;
    p->precompute = o->precompute_irradiance && gathers;
    p->leave_out = leave_out;
    p->parts = PHOTON_PARTS_ALL;
    p->k_global = o->estimate_photon_count;
    p->k_caustic = o->estimate_caustic_photon_count;
    p->max_d2 = o->max_search_dist * o->max_search_dist;
    p->search_cap = o->search_cap;
    p->edge = o->edge_correction;
    p->kernel = o->kernel_type;
    p->gather_strata = o->final_gather_diffuse_samples;
    p->glossy_samples = o->final_gather_specular_samples;
    p->tf.type = o->temporal_filter_type;
    if (p->tf.type != TEMPORAL_FILTER_NONE)
        tf_window(o->temporal_filter_size, o->temporal_filter_back, o->temporal_filter_forward,
                  &p->tf.M, &p->tf.K);
    p->tf.alpha = o->temporal_filter_alpha;
    p->tf.bilateral = o->bilateral;
    p->tf.bilateral_weight = o->bilateral_weight;
    p->tf.noise = o->temporal_filter_noise;
    p->coherent = !o->animate_seed && p->tf.type == TEMPORAL_FILTER_NONE;
    p->alpha = o->ppm_alpha;
    p->part = 1;
    p->threads = 1;
}

/* Knaus and Zwicker 2011, eq. 20: r_{i+1}^2 = r_i^2 (i + alpha) / (i + 1),
 * i from 1; pass p (from 0) is their i = p + 1 */
double photon_pass_part(double alpha, int pass)
{
    double part = 1;
    int i;
    for (i = 1; i <= pass; i++)
        part *= (i + alpha) / (i + 1);
    return part;
}

double photon_search_d2(const photon_params *p, const pm_map *m, int k)
{
    double cap = p->search_cap > 0 ? p->search_cap * pm_mean_d2(m, k) : HUGE_VAL;
    return cap < p->max_d2 ? cap : p->max_d2;
}

void photon_params_pass(photon_params *p, int pass)
{
    p->pass = pass;
    p->part = photon_pass_part(p->alpha, pass);
}

void photon_pass_k(int k, double part, int *kp, double *phi)
{
    double want = k * part;
    int lo = k < PHOTON_PASS_KMIN ? k : PHOTON_PASS_KMIN;
    if (part >= 1) {
        *kp = k;
        *phi = 1;
        return;
    }
    *kp = want < lo ? lo : (int)ceil(want);
    *phi = want / *kp;
}

const char *const photon_keys[] = {"max_photon_count",
                                   "estimate_photon_count",
                                   "max_caustic_photon_count",
                                   "estimate_caustic_photon_count",
                                   "kernel_type",
                                   "max_search_dist",
                                   "caustic_reflection",
                                   "temporal_filter_type",
                                   "ppm_alpha",
                                   "search_cap",
                                   "edge_correction",
                                   NULL};
const char *const photon_filter_keys[] = {"temporal_filter_size",
                                          "temporal_filter_alpha",
                                          "temporal_filter_back",
                                          "temporal_filter_forward",
                                          "temporal_filter_noise",
                                          "bilateral",
                                          NULL};
const char *const photon_bilateral_keys[] = {"bilateral_weight", NULL};
const char *const photon_gather_keys[] = {"final_gather_diffuse_samples",
                                          "final_gather_specular_samples",
                                          "precompute_irradiance", NULL};

static mx_vec3 uniform_sphere(double u1, double u2)
{
    double z = 1 - 2 * u1, r = sqrt(fmax(0, 1 - z * z)), a = 2 * MX_PI * u2;
    return mx_v3(r * cos(a), r * sin(a), z);
}

/* The environment as a photon source (pbrt-v4's UniformInfiniteLight::
 * SampleLe): a uniform direction d, from a uniform point of the disc of the
 * scene's bounding sphere facing it; the power it sends through the
 * sphere is 4 pi^2 R^2 L.  0 when there is none. */
static double env_power(const scene_scene *s, const scene_frame *fr, mx_vec3 *c, double *R)
{
    if (!s->has_env || !scene_frame_sphere(fr, c, R))
        return 0;
    return 4 * MX_PI * MX_PI * *R * *R * (s->env[0] + s->env[1] + s->env[2]) / 3;
}

static void emit_env(const scene_scene *s, mx_vec3 c, double R, double pick, rng_state *r,
                     mx_vec3 *org, mx_vec3 *dir, double power[3])
{
    mx_vec3 t1, t2;
    double u1 = rng_uniform(r), u2 = rng_uniform(r), rr = R * sqrt(rng_uniform(r)),
           a = 2 * MX_PI * rng_uniform(r);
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
 * choice is the next-event estimation's own, scene_pick_light. */
static int pick_source(const scene_scene *s, const scene_frame *fr, rng_state *r, double *pick,
                       mx_vec3 *c, double *R)
{
    double pe = env_power(s, fr, c, R), u = rng_uniform(r), total;
    int lo;
    if (!(pe > 0)) {
        lo = scene_pick_light(s, fr, u, pick);
        return lo < 0 ? -2 : lo;
    }
    total = fr->light_total + pe;
    if (u * total >= fr->light_total || !(fr->light_total > 0)) {
        *pick = pe / total;
        return -1;
    }
    lo = scene_pick_light(s, fr, u * total / fr->light_total, pick);
    *pick *= fr->light_total / total;
    return lo;
}

/* a photon leaving a light chosen by power; its power is P_i / p_i, to be
 * divided by the number emitted (eq. 3.1, sec. 3.1.1.2).  With photon_aim
 * an omni or spot light outside the bounding sphere of the scene sends it
 * into the cone that holds the sphere, with power times the cone's part of
 * the sphere of directions, (1 - cos) / 2: the same expected light on
 * every surface, no photon wasted on the void. */
static int emit(const scene_scene *s, const scene_frame *fr, const photon_params *pp,
                rng_state *r, mx_vec3 *org, mx_vec3 *dir, double power[3])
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
        const scene_light_state *l = &fr->lights[lo];
        double f, part = 1, D;
        mx_vec3 to;
        *org = l->position;
        if (pp->aim && (R > 0 || scene_frame_sphere(fr, &sc, &R)) &&
            (D = mx_len(to = mx_sub(sc, l->position))) > 1.001 * R) {
            double cmax = sqrt(1 - (R / D) * (R / D));
            *dir = mc_cone(mx_scale3(to, 1 / D), cmax, rng_uniform(r), rng_uniform(r));
            part = 0.5 * (1 - cmax);
        } else {
            *dir = uniform_sphere(rng_uniform(r), rng_uniform(r));
        }
        /* a spot light sends the omni light's intensity inside its cone */
        f = scene_spot_factor(s, fr, lo, mx_scale3(*dir, -1));
        for (k = 0; k < 3; k++)
            power[k] = l->power[k] * f / pick * part;
    } else {
        const scene_area_state *a = &fr->areas[lo - s->nlights];
        mx_vec3 nl;
        double u1 = rng_uniform(r), u2 = rng_uniform(r);
        scene_area_point(a, u1, u2, org, &nl);
        /* cosine-distributed about the front normal (sec. 3.1.1.1) */
        *dir = mc_cosine(nl, rng_uniform(r), rng_uniform(r));
        *org = surface_above(s, *org, nl);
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
    int *cells; /* the set cells' indices */
} proj_map;

static int is_specular(const scene_material *m)
{
    bsdf b;
    bsdf_of(m, &b);
    return bsdf_specular(&b);
}

static mx_vec3 cell_dir(int light_is_area, mx_vec3 nl, int cell, double j1, double j2, double *u1,
                        double *u2)
{
    int iz = cell / PP, ip = cell % PP;
    *u1 = (iz + j1) / PZ;
    *u2 = (ip + j2) / PP;
    if (light_is_area)
        return mc_cosine(nl, *u1, *u2);
    return uniform_sphere(*u1, *u2);
}

static int build_proj(const scene_scene *s, const scene_frame *fr, int li, rng_state *r,
                      proj_map *pm)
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
            scene_hit h;
            if (area) {
                const scene_area_state *a = &fr->areas[li - s->nlights];
                scene_area_point(a, rng_uniform(r), rng_uniform(r), &org, &nl);
                org = surface_above(s, org, nl);
            } else {
                org = fr->lights[li].position;
            }
            d = cell_dir(area, nl, c, rng_uniform(r), rng_uniform(r), &u1, &u2);
            if (scene_intersect(s, fr, org, d, 0, HUGE_VAL, &h, NULL) &&
                is_specular(&s->mats[h.mat]))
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
static int emit_caustic(const scene_scene *s, const scene_frame *fr, const proj_map *maps,
                        rng_state *r, mx_vec3 *org, mx_vec3 *dir, double power[3])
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
    cell = maps[lo].cells[(int)(rng_uniform(r) * maps[lo].nset) % maps[lo].nset];
    if (lo < s->nlights) {
        const scene_light_state *l = &fr->lights[lo];
        double f;
        *org = l->position;
        *dir = cell_dir(0, nl, cell, rng_uniform(r), rng_uniform(r), &u1, &u2);
        f = scene_spot_factor(s, fr, lo, mx_scale3(*dir, -1));
        for (k = 0; k < 3; k++)
            power[k] = l->power[k] * f / pick * frac;
    } else {
        const scene_area_state *a = &fr->areas[lo - s->nlights];
        scene_area_point(a, rng_uniform(r), rng_uniform(r), org, &nl);
        *dir = cell_dir(1, nl, cell, rng_uniform(r), rng_uniform(r), &u1, &u2);
        *org = surface_above(s, *org, nl);
        for (k = 0; k < 3; k++)
            power[k] = a->power[k] / pick * frac;
    }
    return 1;
}

/* the records of the photon paths one thread traces, in the order traced,
 * kept from one block of photons to the next (fill()) */
typedef struct {
    pm_photon *rec;
    size_t n, cap;
} trail;

/* one photon path (sec. 3.1.3-3.1.4): every photon it stores goes to out,
 * the map's bound left to fill() (storing draws no random number, so the
 * path is the same however full the map is); 0, or -1 when out cannot
 * grow */
static int trace(const scene_scene *s, const scene_frame *fr, const photon_params *pp, trail *out,
                 int which, int first_hits, mx_vec3 org, mx_vec3 d, double power[3], rng_state *r)
{
    int depth, k, specular_only = 1;
    for (depth = 0; depth < MAX_BOUNCES; depth++) {
        scene_hit h;
        bsdf b;
        bsdf_roulette rr;
        bsdf_lobe l;
        bsdf_dir sd;
        double sum, u1 = 0, u2 = 0, w[3];
        mx_vec3 n, ngf;
        int front;
        if (!scene_intersect(s, fr, org, d, 0, HUGE_VAL, &h, NULL))
            return 0;
        front = surface_facing(&h, d, &ngf, &n);
        bsdf_at(s, &h, &b);
        if (bsdf_has(&b, BSDF_DIFFUSE)) {
            /* stored before the roulette, on diffuse surfaces only; the
             * direction kept is the one back towards where it came from */
            double pos[3], back[3], nr[3];
            int caustic_path = specular_only && depth > 0;
            int store = which == FOR_CAUSTIC ? caustic_path
                                             : !caustic_path && (depth > 0 || first_hits);
            if (store) {
                pm_photon *np = arr_grow(out->rec, out->n + 1, &out->cap, sizeof *np, 1024);
                if (!np)
                    return -1;
                out->rec = np;
                pos[0] = h.p.x;
                pos[1] = h.p.y;
                pos[2] = h.p.z;
                back[0] = -d.x;
                back[1] = -d.y;
                back[2] = -d.z;
                nr[0] = ngf.x;
                nr[1] = ngf.y;
                nr[2] = ngf.z;
                pm_record(pos, power, back, nr, &out->rec[out->n++]);
            }
            if (which == FOR_CAUSTIC && caustic_path)
                return 0; /* stored; what follows a diffuse hit is no caustic */
        } else if (which == FOR_CAUSTIC && !bsdf_specular(&b)) {
            return 0;
        }
        /* Russian roulette on the averages (sec. 3.1.3) */
        sum = bsdf_roulette_init(&rr, &b, bsdf_order);
        if (depth == 0 && which == FOR_GLOBAL && !first_hits && pp->aim && sum > 0)
            /* RM_MONTE_CARLO_FAST keeps only photons that bounced: the
             * first bounce is never absorbed but its power scaled (the
             * branch weights become k / (p / sum)), unbiased, and an
             * open scene's map fills sooner */
            bsdf_roulette_normalise(&rr, sum);
        l = bsdf_choose(&rr, rng_uniform(r));
        if (l == BSDF_ABSORBED || (l == BSDF_DIFFUSE && which == FOR_CAUSTIC))
            return 0; /* absorbed (already stored where diffuse); a diffuse bounce ends a
                         caustic path */
        /* glossy: a perfect mirror (CR_MIRROR) or the Phong lobe (CR_BRDF) */
        if (bsdf_random(l, pp->caustic_brdf ? 0 : BSDF_GLOSSY_AS_MIRROR)) {
            /* u2 first: the tracer once drew them as the arguments of one
             * call, which the compiler evaluated right to left (an order C
             * leaves open); drawn in that order, the photons stay the same */
            u2 = rng_uniform(r);
            u1 = rng_uniform(r);
        }
        if (!bsdf_sample(&b, l, d, n, ngf, front, u1, u2,
                         pp->caustic_brdf ? 0 : BSDF_GLOSSY_AS_MIRROR, &sd))
            return 0;
        if (l == BSDF_DIFFUSE)
            specular_only = 0;
        org = sd.below ? surface_below(s, h.p, ngf) : surface_above(s, h.p, ngf);
        bsdf_weight(&b, &rr, &sd, w);
        for (k = 0; k < 3; k++)
            power[k] *= w[k];
        d = sd.wi;
    }
    return 0;
}

static int any_specular(const scene_scene *s)
{
    int i;
    for (i = 0; i < s->nmats; i++)
        if (s->mats[i].used && is_specular(&s->mats[i]))
            return 1;
    return 0;
}

/* photons are stored only where kd > 0 (sec. 3.1.4) */
static int any_diffuse(const scene_scene *s)
{
    int i;
    for (i = 0; i < s->nmats; i++) {
        bsdf b;
        bsdf_of(&s->mats[i], &b);
        if (s->mats[i].used && (bsdf_has(&b, BSDF_DIFFUSE) || tex_loaded(&s->mats[i].tex)))
            return 1;
    }
    return 0;
}

/* what fill() and precompute() end with */
enum { FILLED, NO_MEMORY, NO_BALANCE, STOPPED };

static int stopped(const volatile sig_atomic_t *cancel)
{
    return cancel && *cancel;
}

/* pm_balance_until's end as fill()'s */
static int balanced(pm_map *map, const volatile sig_atomic_t *cancel)
{
    int r = pm_balance_until(map, cancel);
    return r == 0 ? FILLED : r == -2 ? STOPPED : NO_BALANCE;
}

/* ---- tracing in blocks, on several threads ------------------------------------ */

/* fill() traces photons in blocks of photon indices: a block's paths on
 * every thread at once (CHUNK indices taken at a time), each thread's
 * records in its own trail, and then this thread stores them in photon
 * order under the sequential loop's own rules (the map's bound, the cap,
 * photon_aim's early stop), dropping what the rest of the block traced.
 * Every photon has its own random stream and a path reads nothing but the
 * scene, so the maps are the same for any thread count and any block size.
 * A block is what the map still needs at the rate so far, within
 * BLOCK_MIN..BLOCK_MAX (more with many threads): a small map traces few
 * photons in vain, a large one seldom waits on a block's last chunks. */
#define CHUNK 32
#define BLOCK_MIN 256
#define BLOCK_MAX 16384

/* what the threads of a fill read, and its block's shared state */
typedef struct {
    const scene_scene *s;
    const scene_frame *fr;
    const photon_params *pp;
    const proj_map *proj; /* caustic photons: the projection maps (read-only) */
    int which, first_hits, frame;
    unsigned long seed;
    const volatile sig_atomic_t *cancel;
    long base, end;       /* the block: photon indices base..end-1 */
    pthread_mutex_t lock; /* guards next and quit */
    long next;            /* the first index of the chunk to take next */
    int quit;             /* a thread ended the block early (cancel, memory) */
    int *stores;          /* per photon of the block: the records it stores, -1 when
                             nothing emits (emit() 0, where the sequential loop ends) */
    int *chunk_hand;      /* per chunk of the block: the thread that traced it */
    size_t *chunk_from;   /* ... and where its records begin in that thread's trail */
} crew;

typedef struct {
    crew *c;
    int id;
    trail t;
    int end; /* FILLED, STOPPED or NO_MEMORY */
} hand;

/* one thread's part of a block: chunks until there are none; its records
 * go to its own trail, the map is not touched */
static void *work(void *arg)
{
    hand *h = arg;
    crew *c = h->c;
    for (;;) {
        long first, last, i, q;
        pthread_mutex_lock(&c->lock);
        first = c->next;
        last = c->quit || first >= c->end ? first
               : c->end - first > CHUNK   ? first + CHUNK
                                          : c->end;
        c->next = last;
        pthread_mutex_unlock(&c->lock);
        if (last == first)
            return NULL;
        q = (first - c->base) / CHUNK;
        c->chunk_hand[q] = h->id;
        c->chunk_from[q] = h->t.n;
        for (i = first; i < last; i++) {
            size_t from = h->t.n;
            mx_vec3 org, d;
            double power[3];
            rng_state r;
            if (stopped(c->cancel)) { /* one photon costs at most MAX_BOUNCES rays */
                h->end = STOPPED;
                break;
            }
            r = rng_seed(c->seed, c->pp->coherent ? 0 : (uint64_t)(int64_t)c->frame,
                         0x9E3779B97F4A7C15ull + (uint64_t)c->which + PASS_STREAM(c->pp->pass),
                         (uint64_t)i);
            if (!(c->proj ? emit_caustic(c->s, c->fr, c->proj, &r, &org, &d, power)
                          : emit(c->s, c->fr, c->pp, &r, &org, &d, power))) {
                c->stores[i - c->base] = -1;
                continue;
            }
            if ((power[0] > 0 || power[1] > 0 || power[2] > 0) &&
                trace(c->s, c->fr, c->pp, &h->t, c->which, c->first_hits, org, d, power, &r)) {
                h->end = NO_MEMORY;
                break;
            }
            c->stores[i - c->base] = (int)(h->t.n - from);
        }
        if (h->end != FILLED) {
            pthread_mutex_lock(&c->lock);
            c->quit = 1;
            pthread_mutex_unlock(&c->lock);
            return NULL;
        }
    }
}

/* photons base..end-1 traced on up to n threads (this one hands[0]):
 * FILLED, or what a thread ended with */
static int trace_block(crew *c, hand *hands, pthread_t *th, int n, long base, long end)
{
    int k, started = 0, r = FILLED;
    long chunks = (end - base + CHUNK - 1) / CHUNK;
    if (n > chunks)
        n = (int)chunks;
    c->base = base;
    c->end = end;
    c->next = base;
    c->quit = 0;
    for (k = 0; k < n; k++) {
        hands[k].t.n = 0;
        hands[k].end = FILLED;
    }
    for (k = 1; k < n; k++) /* fewer threads where one cannot start: the same photons */
        if (pthread_create(&th[k], NULL, work, &hands[k]) == 0)
            started = k;
        else
            break;
    work(&hands[0]);
    for (k = 1; k <= started; k++)
        pthread_join(th[k], NULL);
    for (k = 0; k <= started; k++)
        if (hands[k].end != FILLED)
            r = hands[k].end;
    return r;
}

/* the photons of the next block: those the map still needs at the rate so
 * far and an eighth more; while none is kept, as many again as emitted so
 * far (an open scene's map, which photon_aim's stop at a tenth of the cap
 * ends, then traces a few blocks' photons and not the whole cap's) */
static long block_size(long emitted, size_t stored, long want, long lo, long hi)
{
    double need;
    if (!stored)
        return emitted < lo ? lo : emitted > hi ? hi : emitted;
    need = 1.125 * (double)(want - (long)stored) * (double)emitted / (double)stored;
    return need < lo ? lo : need > hi ? hi : (long)need;
}

/* 1 when a fill stops before photon i: a tenth of the cap emitted and
 * not a hundredth of the map kept, the rest would not fill it either (a
 * lone convex object keeps no indirect photon; photon_aim's stop, the
 * thesis emits to the cap); or, for the pilot (sparse_stop), a fifth of
 * the cap emitted and not a twentieth of the global map kept.  The map is
 * then warned about as short. */
static int early_stop(const photon_params *pp, int which, long i, long cap, size_t stored,
                      long want)
{
    return (pp->aim && i == cap / 10 && (long)stored * 100 < want) ||
           (pp->sparse_stop && which == FOR_GLOBAL && i == cap / 5 && (long)stored * 20 < want);
}

/* the next index after i at which early_stop may end a fill (cap: none):
 * a block ends there, so that no photon past a stop is traced */
static long next_stop(const photon_params *pp, int which, long i, long cap)
{
    long at = cap;
    if (pp->aim && i < cap / 10)
        at = cap / 10;
    if (pp->sparse_stop && which == FOR_GLOBAL && i < cap / 5 && cap / 5 < at)
        at = cap / 5;
    return at;
}

static int fill(const scene_scene *s, const scene_frame *fr, const photon_params *pp, pm_map *map,
                int which, int first_hits, long want, unsigned long seed, int frame,
                const volatile sig_atomic_t *cancel, long *emitted)
{
    /* emit until the map holds `want` photons, or 100 times as many have
     * left the lights (an open scene keeps few); in double, since
     * 100 * 2^31 overflows a 32-bit long */
    double capd = pp->emit_cap > 0 ? (double)pp->emit_cap : 100.0 * want + 10000;
    long cap = capd < (double)LONG_MAX ? (long)capd : LONG_MAX, i = 0;
    proj_map *proj = NULL;
    int l, nl = s->nlights + s->nareas, end = FILLED, w,
           threads = pp->threads > 1 ? pp->threads : 1;
    /* a block has a chunk for every thread at least, room for 16 each at most */
    long lo = BLOCK_MIN > CHUNK * threads ? BLOCK_MIN : CHUNK * threads,
         hi = BLOCK_MAX > 16 * CHUNK * threads ? BLOCK_MAX : 16 * CHUNK * threads;
    long set = 0;
    crew c;
    hand *hands = NULL;
    pthread_t *th = NULL;
    *emitted = 0;
    memset(&c, 0, sizeof c);
    if (which == FOR_CAUSTIC) {
        proj = calloc((size_t)nl + 1, sizeof *proj);
        if (!proj)
            return NO_MEMORY;
        for (l = 0; l < nl; l++) {
            rng_state r = rng_seed(seed, pp->coherent ? 0 : (uint64_t)(int64_t)frame,
                                   0x51ED270B27ull + PASS_STREAM(pp->pass), (uint64_t)l);
            if (stopped(cancel) || build_proj(s, fr, l, &r, &proj[l])) {
                end = stopped(cancel) ? STOPPED : NO_MEMORY;
                while (l >= 0)
                    free(proj[l--].cells);
                free(proj);
                return end;
            }
            set += proj[l].nset;
        }
        if (!set && pp->leave_out) /* no light reaches a specular surface: no caustic photon */
            cap = 0;
        if (!set && !pp->leave_out) { /* --no-leave-out: emit them all the same */
            for (l = 0; l < nl; l++)
                free(proj[l].cells);
            free(proj);
            proj = NULL;
        }
    }
    /* the whole map's room first: a count that memory cannot hold fails
     * here, at once, and not after tracing most of it (issue 22) */
    if (cap > 0 && want > 0 && pm_reserve(map, (size_t)want))
        end = NO_MEMORY;
    /* the blocks' room, once for the fill */
    if (end == FILLED && cap > 0 && want > 0) {
        c.stores = malloc(sizeof *c.stores * (size_t)hi);
        c.chunk_hand = malloc(sizeof *c.chunk_hand * (size_t)(hi / CHUNK + 1));
        c.chunk_from = malloc(sizeof *c.chunk_from * (size_t)(hi / CHUNK + 1));
        hands = calloc((size_t)threads, sizeof *hands);
        th = malloc(sizeof *th * (size_t)threads);
        if (!c.stores || !c.chunk_hand || !c.chunk_from || !hands || !th)
            end = NO_MEMORY;
    }
    c.s = s;
    c.fr = fr;
    c.pp = pp;
    c.proj = proj;
    c.which = which;
    c.first_hits = first_hits;
    c.frame = frame;
    c.seed = seed;
    c.cancel = cancel;
    pthread_mutex_init(&c.lock, NULL);
    for (w = 0; hands && w < threads; w++) {
        hands[w].c = &c;
        hands[w].id = w;
    }
    while (end == FILLED && i < cap && (long)map->n < want) {
        long size = block_size(i, map->n, want, lo, hi), stop = next_stop(pp, which, i, cap),
             last = stop - i > size ? i + size : stop;
        const trail *t = NULL;
        size_t at = 0;
        int ended = 0;
        if (stopped(cancel)) {
            end = STOPPED;
            break;
        }
        if (early_stop(pp, which, i, cap, map->n, want))
            break;
        if ((end = trace_block(&c, hands, th, threads, i, last)) != FILLED)
            break;
        /* the sequential loop over the block, storing what it traced */
        for (; i < last && (long)map->n < want; i++) {
            long j = i - c.base, room = want - (long)map->n;
            int n = c.stores[j], m;
            if (n < 0) { /* no light could emit it */
                ended = 1;
                break;
            }
            if (j % CHUNK == 0) {
                t = &hands[c.chunk_hand[j / CHUNK]].t;
                at = c.chunk_from[j / CHUNK];
            }
            /* a path that would pass max_(caustic_)photon_count stores
             * only the photons the map has room for */
            for (m = 0; m < n && m < room; m++)
                if (pm_store_record(map, &t->rec[at + (size_t)m])) {
                    end = NO_MEMORY; /* the map cannot grow: stop at once */
                    break;
                }
            if (end != FILLED)
                break;
            at += (size_t)n;
        }
        if (ended)
            break;
    }
    pthread_mutex_destroy(&c.lock);
    for (w = 0; hands && w < threads; w++)
        free(hands[w].t.rec);
    free(hands);
    free(th);
    free(c.stores);
    free(c.chunk_hand);
    free(c.chunk_from);
    if (proj) {
        for (l = 0; l < nl; l++)
            free(proj[l].cells);
        free(proj);
    }
    *emitted = i;
    if (end != FILLED)
        return end;
    /* eq. 3.1: each photon carries P / n_e */
    if (i > 0) {
        size_t k;
        for (k = 1; k <= map->n; k++) {
            map->ph[k].power[0] /= (float)i;
            map->ph[k].power[1] /= (float)i;
            map->ph[k].power[2] /= (float)i;
        }
    }
    return balanced(map, cancel);
}

/* Christensen, "Faster photon map global illumination" (JGT 1999): the
 * irradiance of both maps at every 4th global photon, looked up by final
 * gathering with one nearest-neighbour search instead of two k-searches */
static int precompute(const photon_params *pp, photon_maps *maps,
                      const volatile sig_atomic_t *cancel)
{
    size_t i;
    int k, kc;
    double phi, phic, dg, dc;
    photon_pass_k(pp->k_global, pp->part, &k, &phi);
    photon_pass_k(pp->k_caustic, pp->part, &kc, &phic);
    k = pm_k(&maps->global, k);
    kc = pm_k(&maps->caustic, kc);
    dg = photon_search_d2(pp, &maps->global, pp->k_global);
    dc = photon_search_d2(pp, &maps->caustic, pp->k_caustic);
    int kmax = k > kc ? k : kc; /* scratch for k entries, at most a map's photons */
    pm_found *f = malloc(sizeof *f * (size_t)kmax);
    if (!f || pm_reserve(&maps->irradiance, maps->global.n / 4 + 1)) {
        free(f);
        return NO_MEMORY;
    }
    for (i = 1; i <= maps->global.n; i += 4) {
        const pm_photon *p = &maps->global.ph[i];
        double x[3], n[3], E[3], Ec[3];
        int c;
        if (stopped(cancel)) { /* a search of up to k photons each */
            free(f);
            return STOPPED;
        }
        for (c = 0; c < 3; c++)
            x[c] = p->pos[c];
        pm_normal(&maps->global, p, n);
        pm_disc dglob = {phi, pp->edge}, dcaus = {phic, pp->edge};
        pm_irradiance_part(&maps->global, x, n, PHOTON_NORMAL_COS, k, dg, pp->kernel, &dglob, f,
                           E, NULL, NULL);
        if (maps->caustic.n >= 2 &&
            pm_irradiance_part(&maps->caustic, x, n, PHOTON_NORMAL_COS, kc, dc, pp->kernel,
                               &dcaus, f, Ec, NULL, NULL))
            for (c = 0; c < 3; c++)
                E[c] += Ec[c];
        /* stored with the normal as its direction, so that pm_irradiance's
         * side test keeps it */
        if (pm_store(&maps->irradiance, x, E, n, n)) {
            free(f);
            return NO_MEMORY;
        }
    }
    free(f);
    maps->has_irradiance = 1;
    return balanced(&maps->irradiance, cancel);
}

/* a map that ended far short of its target (the emission cap of fill()
 * reached): an open scene where little light comes back, or none reaches
 * what the map is for; the estimates then rest on fewer photons */
static void short_map(const scene_scene *s, err_ctx *e, int frame, const char *which, size_t n,
                      long want, long emitted)
{
    int i, clear = 0; /* a mirror or glass some face uses */
    for (i = 0; i < s->nmats; i++) {
        bsdf b;
        bsdf_of(&s->mats[i], &b);
        clear |= s->mats[i].used && (bsdf_has(&b, BSDF_MIRROR) || bsdf_has(&b, BSDF_TRANSMIT));
    }
    if (want > 0 && (long)n < want / 2)
        err_warn(e,
                 "frame %d: the %s photon map holds %zu of its %ld photons after %ld were "
                 "emitted (little light %s); its estimates rest on fewer photons (render_mode "
                 "RM_AUTO measures whether the picture needs the map)",
                 frame, which, n, want, emitted,
                 which[0] == 'g' ? "comes back to the surfaces in this scene"
                 : clear         ? "reaches a diffuse surface through mirrors or glass"
                                 : "reaches a diffuse surface off the glossy (ks) surfaces, "
                                   "which caustics reflect as mirrors");
}

/* what a fill or a precomputation that did not end told e: -1 */
static int failed(err_ctx *e, int end, int frame, const char *which, const pm_map *map, long want,
                  const char *option)
{
    if (end == STOPPED)
        return err_set(e, "interrupted");
    if (end == NO_BALANCE)
        return err_set(e, "out of memory balancing frame %d's %s photon map of %zu photons",
                       frame, which, map->n);
    return err_set(e,
                   "out of memory tracing photons: frame %d's %s photon map holds %zu of its "
                   "%ld photons (%s; %.2g GB for the map alone)",
                   frame, which, map->n, want, option, 1e-9 * sizeof(pm_photon) * (double)want);
}

int photon_build(const scene_scene *s, const scene_frame *fr, const photon_params *pp,
                 unsigned long seed, int frame, const volatile sig_atomic_t *cancel,
                 photon_maps *maps, err_ctx *e)
{
    double t0 = clk_now();
    int stored = any_diffuse(s) || !pp->leave_out; /* leave-out: no surface keeps a photon */
    int end;
    memset(maps, 0, sizeof *maps);
    pm_init(&maps->global);
    pm_init(&maps->caustic);
    pm_init(&maps->irradiance);
    if (stored && (end = fill(s, fr, pp, &maps->global, FOR_GLOBAL, pp->first_hits,
                              pp->max_global, seed, frame, cancel, &maps->emitted_global))) {
        failed(e, end, frame, "global", &maps->global, pp->max_global, "max_photon_count");
        goto fail;
    }
    if (!stored)
        pm_balance(&maps->global);
    maps->has_caustic = (any_specular(s) && stored) || !pp->leave_out;
    if (maps->has_caustic &&
        (end = fill(s, fr, pp, &maps->caustic, FOR_CAUSTIC, 0, pp->max_caustic, seed, frame,
                    cancel, &maps->emitted_caustic))) {
        failed(e, end, frame, "caustic", &maps->caustic, pp->max_caustic,
               "max_caustic_photon_count");
        goto fail;
    }
    if (!maps->has_caustic)
        pm_balance(&maps->caustic);
    if (stored)
        short_map(s, e, frame, "global", maps->global.n, pp->max_global, maps->emitted_global);
    if (maps->has_caustic && maps->emitted_caustic > 0)
        short_map(s, e, frame, "caustic", maps->caustic.n, pp->max_caustic,
                  maps->emitted_caustic);
    if (pp->precompute && (end = precompute(pp, maps, cancel))) {
        if (end == STOPPED)
            err_record(e, "interrupted");
        else
            err_record(e, "out of memory precomputing irradiance");
        goto fail;
    }
    maps->seconds = clk_now() - t0;
    return 0;
fail:
    photon_release(maps);
    return -1;
}

double photon_memory(const photon_params *pp, int frames)
{
    /* the maps of `frames` frames kept balanced (a 28-byte record and an
     * axis byte each, a quarter more with precomputed irradiance), and
     * while one more is balanced its reservation, the copy and a pointer
     * per photon */
    double g = pp->max_global, c = pp->max_caustic, big = g > c ? g : c,
           rec = (double)sizeof(pm_photon);
    return frames * (rec + 1) * (g * (pp->precompute ? 1.25 : 1) + c) +
           big * (2 * rec + sizeof(pm_photon *));
}

double photon_memory_machine(void)
{
#ifdef _SC_PHYS_PAGES
    long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGESIZE);
    if (pages > 0 && size > 0)
        return (double)pages * size;
#endif
    return 0;
}

void photon_release(photon_maps *maps)
{
    pm_release(&maps->global);
    pm_release(&maps->caustic);
    pm_release(&maps->irradiance);
}
