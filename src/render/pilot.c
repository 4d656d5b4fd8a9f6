/* RM_AUTO's pilot (pilot.h): what each part of the light adds to the
 * picture, measured at a grid of pixel centres, and the parts left out. */
#include "pilot.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "arr.h"
#include "bsdf.h"
#include "clk.h"
#include "integrator.h"
#include "mc.h"
#include "meter.h"
#include "render.h"
#include "tex.h"

/* the pilot's numbers: a stream of their own (pass 2^42), seed 0 */
#define PILOT_STREAM (1ull << 42)

/* one pilot frame's images, a row of 3 channels per pixel and part */
typedef struct {
    int npx;       /* pixels */
    int nlights;   /* light_off's entries */
    double *full;  /* the full radiance, one sample at the centre */
    double *part;  /* per candidate part: its linear radiance (PILOT_AA: the
                        * stratified mean's excess over the centre's) */
    int aa_part;   /* the anti-aliasing part's index */
    double *aa;    /* per pixel: the levels anti-aliasing changes */
    double *lv;    /* per pixel: full's 3 channels' levels, at scale */
    double scale;  /* radiance to display value: 2^exposure / white */
    double sites;  /* the caustic sites' share where the caustic shows; -1: none */
    double smooth; /* the share of pixels anti-aliasing changes by under PILOT_SMOOTH_LEVELS */
} frame_parts;

/* 8-bit level of radiance v (display value v x scale through the sRGB
 * curve, clipped as tm_map_linear clips) */
static double level(double v, double scale)
{
    double d = v * scale;
    if (!(d > 0))
        return 0;
    return d >= 1 ? 255 : 255 * tex_srgb_encode(d);
}

double pilot_levels(const double a[3], const double b[3], double scale)
{
    double m = 0;
    int k;
    for (k = 0; k < 3; k++) {
        double d = fabs(level(a[k], scale) - level(b[k], scale));
        if (d > m)
            m = d;
    }
    return m;
}

/* the largest channel's change in levels when `drop` is taken from `full` */
static double change(const double full[3], const double drop[3], double scale)
{
    double rest[3] = {full[0] - drop[0], full[1] - drop[1], full[2] - drop[2]};
    return pilot_levels(full, rest, scale);
}

/* change()'s value from full's levels lv (level(full[k], scale)), known
 * already: the choice weighs each pixel a dozen times or more */
static double change_at(const double lv[3], const double full[3], const double drop[3],
                        double scale)
{
    double m = 0;
    int k;
    for (k = 0; k < 3; k++) {
        double d = drop[k] == 0 ? 0 : fabs(lv[k] - level(full[k] - drop[k], scale));
        if (d > m)
            m = d;
    }
    return m;
}

static void light_name(const scene_scene *s, int i, char *out, size_t n)
{
    static const char *const rig[] = {"", "the default light at the camera",
                                      "the studio key light", "the studio fill light"};
    if (i < s->nlights) {
        const scene_light *l = &s->lights[i];
        if (l->node_light >= 0 && s->tds && l->node_light < s->tds->nlights)
            snprintf(out, n, "direct light from %s '%s'", l->spot ? "spot" : "omni",
                     s->tds->lights[l->node_light].name);
        else
            snprintf(out, n, "direct light from %s",
                     l->rig > 0 && l->rig < 4 ? rig[l->rig] : "the default light");
    } else if (i < s->nlights + s->nareas)
        snprintf(out, n, "direct light from the area light of material '%s'",
                 s->mats[s->areas[i - s->nlights].mat].name);
    else
        snprintf(out, n, "direct light from the sky (environment)");
}

/* the candidate parts of scene s, in a fixed order: the lights, then
 * indirect light, caustics, anti-aliasing */
static int list_parts(const scene_scene *s, pilot_choice *c, int measured)
{
    int i, n = 0;
    for (i = 0; measured && i < s->nlights + s->nareas + 1; i++) {
        if ((i < s->nlights && !s->lights[i].on) || (i == SURFACE_LIGHT_ENV(s) && !s->has_env))
            continue;
        c->parts[n].kind = PILOT_LIGHT;
        c->parts[n].light = i;
        light_name(s, i, c->parts[n].what, sizeof c->parts[n].what);
        n++;
    }
    c->parts[n].kind = PILOT_INDIRECT;
    snprintf(c->parts[n++].what, sizeof c->parts[0].what, "indirect light (global photon map)");
    c->parts[n].kind = PILOT_CAUSTIC;
    snprintf(c->parts[n++].what, sizeof c->parts[0].what, "caustics (caustic photon map)");
    c->parts[n].kind = PILOT_AA;
    snprintf(c->parts[n++].what, sizeof c->parts[0].what, "anti-aliasing (pixel_samples)");
    for (i = 0; i < n; i++) {
        c->parts[i].sites = -1;
        c->parts[i].mean = c->parts[i].p99 = 0;
    }
    return n;
}

/* the radiance along one camera ray with the parts `parts` and, where
 * `only` >= 0, the direct light of that light alone */
static void trace_part(const surface_ctx *x0, const photon_params *pp0, const photon_window *win,
                       unsigned char *off, int nlights, int parts, int only, mx_vec3 org,
                       mx_vec3 d, const rng_state *r0, double out[3], surface_counters *c)
{
    surface_params sp = *x0->p;
    photon_params pp = *pp0;
    surface_ctx x = *x0;
    rng_state r = *r0;
    if (only >= 0) {
        memset(off, 1, (size_t)nlights);
        off[only] = 0;
        sp.light_off = off;
    }
    x.p = &sp;
    pp.parts = parts;
    photon_fast_radiance(&x, &pp, win, org, d, out, NULL, c, &r);
}

/* One bounce of indirect light where a camera ray first meets a diffuse
 * surface: PILOT_GATHER^2 stratified cosine-distributed rays, each
 * bringing the direct light (one shadow sample per area light) of the
 * rough point it meets, times kd (term 3.13's first bounce).  For a map
 * the emission cap left sparse (an open scene keeps a few photons in
 * ten thousand), whose estimates would average a bright patch away. */
static void gather_indirect(const surface_ctx *x0, mx_vec3 org, mx_vec3 d, const rng_state *r0,
                            double out[3], surface_counters *c)
{
    surface_params sp1 = *x0->p;
    surface_ctx x = *x0;
    rng_state r = *r0;
    scene_hit h;
    surface_point sp;
    double bg[3], sum[3] = {0, 0, 0};
    int j, k, g = PILOT_GATHER;
    sp1.shadow_samples = 1;
    x.p = &sp1;
    out[0] = out[1] = out[2] = 0;
    if (!surface_cast(&x, org, d, &h, bg, c))
        return;
    surface_at(x.s, &h, d, &sp);
    if (!bsdf_has(&sp.b, BSDF_DIFFUSE))
        return;
    for (j = 0; j < g * g && !surface_cancelled(&x); j++) {
        double u1 = ((j % g) + rng_uniform(&r)) / g, u2 = ((j / g) + rng_uniform(&r)) / g;
        double L[3] = {0, 0, 0};
        bsdf_dir sd;
        scene_hit h2;
        surface_point s2;
        if (!bsdf_sample(&sp.b, BSDF_DIFFUSE, sp.d, sp.n, sp.ngf, sp.front, u1, u2, 0, &sd) ||
            !surface_cast(&x, sp.above, sd.wi, &h2, bg, c)) /* the sky: direct light's */
            continue;
        surface_at(x.s, &h2, sd.wi, &s2);
        if (bsdf_rough(&s2.b))
            surface_direct(&x, &s2, L, c, &r);
        for (k = 0; k < 3; k++)
            sum[k] += L[k];
    }
    bsdf_add_mean(&sp.b, BSDF_DIFFUSE, sum, g * g, out);
}

/* the share of the caustic map's photons the camera sees at which the
 * caustic adds PILOT_P99_LEVELS or more; -1 when the camera sees none */
static double caustic_sites(const surface_ctx *x, const photon_params *pp,
                            const photon_window *win, const pm_map *m, double scale,
                            surface_counters *c)
{
    const scene_camera *cam = &x->fr->cam;
    double tx = tan(0.5 * cam->fov * MX_PI / 180.0);
    double ty = tx * x->s->set.res_y / x->s->set.res_x;
    int j, seen = 0, shows = 0, n = m->n < PILOT_SITES ? (int)m->n : PILOT_SITES;
    for (j = 0; j < n && !surface_cancelled(x); j++) {
        const pm_photon *ph = &m->ph[1 + (size_t)((double)j * m->n / n)];
        mx_vec3 p = mx_v3(ph->pos[0], ph->pos[1], ph->pos[2]), v = mx_sub(p, cam->position);
        double z = mx_dot(v, cam->forward), full[3], caustic[3];
        rng_state r = rng_seed(0, PILOT_STREAM + 1, (uint64_t)j, 0);
        if (!(z > 0) || fabs(mx_dot(v, cam->right) / z) > tx || fabs(mx_dot(v, cam->up) / z) > ty)
            continue;
        c->rays++;
        if (scene_occluded(x->s, x->fr, cam->position, v, 0, 1 - 1e-3, &c->tests))
            continue;
        seen++;
        trace_part(x, pp, win, NULL, 0, PHOTON_PARTS_ALL, -1, cam->position, mx_norm(v), &r, full,
                   c);
        trace_part(x, pp, win, NULL, 0, PHOTON_PART_CAUSTIC, -1, cam->position, mx_norm(v), &r,
                   caustic, c);
        shows += change(full, caustic, scale) >= PILOT_P99_LEVELS;
    }
    return seen ? (double)shows / seen : -1;
}

/* one pilot frame's state between its stages */
typedef struct {
    int frame;
    double shift; /* the grid's offset, in cells */
    scene_frame *fr;
    surface_params sp;
    photon_params pp;
    photon_maps maps;
    photon_window *win;
    surface_ctx x;
    int built, sparse;
    double white, tx;
    err_ctx err;
    int failed;
} frame_state;

/* the pilot's frames on up to `threads` threads, as one list of tasks
 * taken in order, frame by frame: its photon maps and meter reading, the
 * rows of its grid (once its maps are built), its scale and caustic sites
 * (once its rows are done), which then frees its maps.  Maps larger than
 * PILOT_SMALL_MAP wait for the frame before to be done, so that one
 * frame's maps are held at a time, as with one thread: the memory a
 * pilot needs does not grow with the threads (small ones, the default's
 * 1000 photons, are built side by side).  A task writes only its own
 * frame's or row's results from its own numbers, so the results are
 * those of one thread. */
typedef struct {
    const scene_scene *s;
    const cfg_options *o;
    const volatile sig_atomic_t *cancel;
    const pilot_choice *c;
    frame_parts *fps;
    frame_state *st;
    int nf, g, threads, serial, ntasks, next;
    int maps_done[PILOT_FRAMES], rows_done[PILOT_FRAMES], scale_done[PILOT_FRAMES];
    pthread_mutex_t lock;
    pthread_cond_t done; /* a task ended */
} pilot_job;

/* a pilot map's photons for a frame's n: a twentieth, or all n where a
 * twentieth would be 250 or fewer */
static int pilot_photons(int n)
{
    return n / 20 > 250 ? n / 20 : n;
}

/* 1 when the pilot's maps are small (PILOT_SMALL_MAP photons or fewer):
 * its frames' maps may then be held at once */
static int small_maps(const cfg_options *o)
{
    return pilot_photons(o->max_photon_count) <= PILOT_SMALL_MAP &&
           pilot_photons(o->max_caustic_photon_count) <= PILOT_SMALL_MAP;
}

/* frame f's photon maps (a twentieth of the photons, a quarter of the k:
 * blurrier, as noisy; an open scene emits five times its map at most, its
 * indirect light then what the few photons kept say: little) and white */
static void frame_maps(pilot_job *j, int f, int threads)
{
    frame_state *t = &j->st[f];
    const cfg_options *o = j->o;
    photon_params *pp = &t->pp;
    surface_counters cnt = {0, 0, 0, 0};
    err_ctx quiet;
    err_init(&quiet, NULL, NULL);
    t->fr = scene_frame_new(j->s);
    t->win = calloc(1, sizeof *t->win);
    if (!t->fr || !t->win) {
        err_record(&t->err, "out of memory");
        t->failed = 1;
        return;
    }
    scene_frame_set(j->s, t->fr, t->frame);
    surface_params_init(&t->sp, o);
    t->x.s = j->s;
    t->x.fr = t->fr;
    t->x.p = &t->sp;
    t->x.cancel = j->cancel;
    photon_params_init(pp, o, 0, 0, 1);
    pp->tf.type = TEMPORAL_FILTER_NONE;
    pp->max_global = pilot_photons(o->max_photon_count);
    pp->max_caustic = pilot_photons(o->max_caustic_photon_count);
    pp->emit_cap = 5L * (pp->max_global > pp->max_caustic ? pp->max_global : pp->max_caustic) +
                   2000;
    pp->sparse_stop = 1;
    /* a small map on one thread: its blocks are too small to pay for
     * starting threads (the same maps on any count) */
    pp->threads = small_maps(o) ? 1 : threads;
    pp->coherent = 0; /* the pilot's frames are independent samples */
    pp->k_global = pp->k_global / 4 > 8 ? pp->k_global / 4 : pp->k_global;
    pp->k_caustic = pp->k_caustic / 4 > 8 ? pp->k_caustic / 4 : pp->k_caustic;
    if (photon_build(j->s, t->fr, pp, 0, t->frame, j->cancel, &t->maps, &quiet)) {
        err_record(&t->err, "RM_AUTO's pilot at frame %d: %s", t->frame, quiet.msg);
        t->failed = 1;
        return;
    }
    t->built = 1;
    /* a global map the emission cap left at less than half its photons
     * (an open scene): indirect light by gathering instead; a sparse
     * caustic map's estimates of an eighth of its photons, noisier
     * rather than blurred over the scene */
    t->sparse = t->maps.global.n * 2 < (size_t)pp->max_global;
    if (pp->k_caustic > (int)(t->maps.caustic.n / 8))
        pp->k_caustic = t->maps.caustic.n / 8 > 4 ? (int)(t->maps.caustic.n / 8) : 4;
    t->win->maps[0] = &t->maps;
    t->white = meter_white(&t->x, o->res_x, o->res_y, PILOT_METER_GRID, 0, t->frame, &cnt, NULL);
    t->tx = tan(0.5 * t->fr->cam.fov * MX_PI / 180.0);
}

/* row jy of frame f's grid: each pixel's parts apart; off: scratch for
 * light_off */
static void frame_row(pilot_job *j, int f, int jy, unsigned char *off)
{
    frame_state *t = &j->st[f];
    frame_parts *fp = &j->fps[f];
    const cfg_options *o = j->o;
    const pilot_choice *c = j->c;
    const surface_ctx *x = &t->x;
    const photon_params *pp = &t->pp;
    const scene_camera *cam = &t->fr->cam;
    surface_counters cnt = {0, 0, 0, 0};
    int i, q, g = j->g, w = o->res_x, h = o->res_y;
    for (i = 0; i < g && !surface_cancelled(x); i++) {
        int px = (int)((i + t->shift) * w / g), py = (int)((jy + t->shift) * h / g),
            n = jy * g + i, k;
        rng_state r = rng_seed(0, PILOT_STREAM, (uint64_t)n, (uint64_t)(int64_t)t->frame);
        mx_vec3 d = integrator_camera_ray(cam, t->tx, w, h, px + 0.5, py + 0.5);
        double one[3], mean[3] = {0, 0, 0};
        double *full = fp->full + 3 * n;
        if (!t->sparse)
            trace_part(x, pp, t->win, off, fp->nlights, PHOTON_PARTS_ALL, -1, cam->position, d,
                       &r, full, &cnt);
        for (q = 0; q < c->nparts; q++) {
            const pilot_part *pt = &c->parts[q];
            double *to = fp->part + 3 * ((size_t)q * fp->npx + n);
            if (pt->kind == PILOT_LIGHT)
                trace_part(x, pp, t->win, off, fp->nlights, PHOTON_PART_DIRECT, pt->light,
                           cam->position, d, &r, to, &cnt);
            else if (pt->kind == PILOT_INDIRECT && t->sparse)
                gather_indirect(x, cam->position, d, &r, to, &cnt);
            else if (pt->kind == PILOT_INDIRECT)
                trace_part(x, pp, t->win, off, fp->nlights, PHOTON_PART_GLOBAL, -1, cam->position,
                           d, &r, to, &cnt);
            else if (pt->kind == PILOT_CAUSTIC)
                trace_part(x, pp, t->win, off, fp->nlights, PHOTON_PART_CAUSTIC, -1,
                           cam->position, d, &r, to, &cnt);
        }
        /* anti-aliasing: pixel_samples stratified samples of direct
         * light (as one pass of the frame draws them) against the centre */
        trace_part(x, pp, t->win, off, fp->nlights, PHOTON_PART_DIRECT | PHOTON_PART_SEEN, -1,
                   cam->position, d, &r, one, &cnt);
        for (k = 0; k < o->pixel_samples && o->pixel_samples > 1; k++) {
            double u1, u2, L[3];
            rng_state rk = rng_seed(0, PILOT_STREAM + 2, (uint64_t)n, (uint64_t)k);
            mc_stratum(k, o->pixel_samples, rng_uniform(&rk), rng_uniform(&rk), &u1, &u2);
            trace_part(x, pp, t->win, off, fp->nlights, PHOTON_PART_DIRECT | PHOTON_PART_SEEN, -1,
                       cam->position, integrator_camera_ray(cam, t->tx, w, h, px + u1, py + u2),
                       &rk, L, &cnt);
            for (q = 0; q < 3; q++)
                mean[q] += L[q] / o->pixel_samples;
        }
        /* a sparse map's frame: the full radiance is the centre's and the
         * parts beyond direct light as measured (indirect light by
         * gathering, not the few photons' estimates) */
        for (q = 0; t->sparse && q < 3; q++)
            full[q] = one[q];
        for (k = 0; t->sparse && k < c->nparts; k++)
            if (c->parts[k].kind == PILOT_INDIRECT || c->parts[k].kind == PILOT_CAUSTIC)
                for (q = 0; q < 3; q++)
                    full[q] += fp->part[3 * ((size_t)k * fp->npx + n) + q];
        /* what anti-aliasing adds, in radiance until the scale is known */
        for (q = 0; q < 3; q++)
            fp->part[3 * ((size_t)fp->aa_part * fp->npx + n) + q] = o->pixel_samples > 1
                                                                        ? mean[q] - one[q]
                                                                        : 0;
    }
}

/* what frame state t holds: its maps, window and scene frame */
static void frame_release(frame_state *t)
{
    if (t->built)
        photon_release(&t->maps);
    t->built = 0;
    free(t->win);
    t->win = NULL;
    scene_frame_free(t->fr);
    t->fr = NULL;
}

/* frame f's scale of levels, anti-aliasing's change and caustic sites */
static void frame_scale(pilot_job *j, int f)
{
    frame_state *t = &j->st[f];
    frame_parts *fp = &j->fps[f];
    surface_counters cnt = {0, 0, 0, 0};
    double white = t->white;
    int i, q;
    /* a frame the meter cannot read (only sky, only mirrors): white at
     * the 99th percentile of the pilot's luminance, as tm does then */
    if (!(white > 0)) {
        double *lum = malloc(sizeof *lum * (size_t)fp->npx);
        if (!lum) {
            err_record(&t->err, "out of memory");
            t->failed = 1;
            return;
        }
        for (i = 0; i < fp->npx; i++)
            lum[i] = 0.2126 * fp->full[3 * i] + 0.7152 * fp->full[3 * i + 1] +
                     0.0722 * fp->full[3 * i + 2];
        white = arr_select_double(lum, (size_t)fp->npx,
                                  (size_t)floor(0.99 * (fp->npx - 1) + 0.5));
        free(lum);
    }
    fp->scale = white > 0 ? pow(2, j->o->exposure) / white : 0;
    for (i = 0; i < 3 * fp->npx; i++)
        fp->lv[i] = level(fp->full[i], fp->scale);
    for (i = 0; i < fp->npx; i++) { /* anti-aliasing's change in levels, now */
        double *a = fp->part + 3 * ((size_t)fp->aa_part * fp->npx + i), neg[3];
        for (q = 0; q < 3; q++)
            neg[q] = -a[q];
        fp->aa[i] = change_at(fp->lv + 3 * i, fp->full + 3 * i, neg, fp->scale);
        fp->smooth += fp->aa[i] < PILOT_SMOOTH_LEVELS;
    }
    fp->smooth /= fp->npx;
    fp->sites = t->maps.caustic.n
                    ? caustic_sites(&t->x, &t->pp, t->win, &t->maps.caustic, fp->scale, &cnt)
                    : -1;
    frame_release(t);
}

/* a thread of the job, with its own scratch for light_off */
typedef struct {
    pilot_job *j;
    unsigned char *off;
} pilot_hand;

enum { TASK_MAPS, TASK_ROW, TASK_SCALE };

/* task number `task`'s kind, frame and row: frame by frame (maps, rows,
 * scale) where the maps are built one frame at a time, else every
 * frame's maps first, then all rows, then the scales, so that small maps
 * are built side by side */
static void task_of(const pilot_job *j, int task, int *kind, int *f, int *row)
{
    int g = j->g, nf = j->nf, r;
    if (j->serial) {
        *f = task / (g + 2);
        r = task % (g + 2);
        *kind = r == 0 ? TASK_MAPS : r <= g ? TASK_ROW : TASK_SCALE;
        *row = r - 1;
    } else if (task < nf) {
        *kind = TASK_MAPS;
        *f = task;
    } else if (task < nf + nf * g) {
        *kind = TASK_ROW;
        *f = (task - nf) / g;
        *row = (task - nf) % g;
    } else {
        *kind = TASK_SCALE;
        *f = task - nf - nf * g;
    }
}

static void *pilot_worker(void *arg)
{
    pilot_job *j = ((pilot_hand *)arg)->j;
    unsigned char *off = ((pilot_hand *)arg)->off;
    for (;;) {
        int task, kind = TASK_MAPS, f = 0, row = 0;
        pthread_mutex_lock(&j->lock);
        task = j->next < j->ntasks ? j->next++ : -1;
        if (task >= 0)
            task_of(j, task, &kind, &f, &row);
        /* what the task needs (always an earlier task: no deadlock): the
         * frame before done (serial maps), its frame's maps, its rows */
        while (task >= 0 && (kind == TASK_MAPS  ? j->serial && f > 0 && !j->scale_done[f - 1]
                             : kind == TASK_ROW ? !j->maps_done[f]
                                                : j->rows_done[f] < j->g))
            pthread_cond_wait(&j->done, &j->lock);
        pthread_mutex_unlock(&j->lock);
        if (task < 0)
            break;
        if (kind == TASK_MAPS)
            frame_maps(j, f, j->threads);
        else if (j->st[f].failed || (j->cancel && *j->cancel))
            ; /* a frame without maps, or a stopped pilot: nothing more of it */
        else if (kind == TASK_ROW)
            frame_row(j, f, row, off);
        else
            frame_scale(j, f);
        pthread_mutex_lock(&j->lock);
        if (kind == TASK_MAPS)
            j->maps_done[f] = 1;
        else if (kind == TASK_ROW)
            j->rows_done[f]++;
        else
            j->scale_done[f] = 1;
        pthread_cond_broadcast(&j->done);
        pthread_mutex_unlock(&j->lock);
    }
    return NULL;
}

/* renders the pilot of frames st[0..nf-1] into fps: 0, or -1 with the
 * first failed frame's error in e */
static int pilot_frames(const scene_scene *s, const cfg_options *o, int threads,
                        const volatile sig_atomic_t *cancel, const pilot_choice *c,
                        frame_parts *fps, frame_state *st, int nf, int g, err_ctx *e)
{
    pthread_t th[RENDER_THREADS_MAX];
    pilot_hand hands[RENDER_THREADS_MAX];
    pilot_job j;
    int f, k, started = 0, rc = 0;
    memset(&j, 0, sizeof j);
    j.s = s;
    j.o = o;
    j.cancel = cancel;
    j.c = c;
    j.fps = fps;
    j.st = st;
    j.nf = nf;
    j.g = g;
    j.ntasks = nf * (g + 2);
    if (threads > RENDER_THREADS_MAX)
        threads = RENDER_THREADS_MAX;
    if (threads < 1)
        threads = 1;
    j.threads = threads;
    j.serial = !small_maps(o);
    for (k = 0; k < threads; k++) {
        hands[k].j = &j;
        hands[k].off = calloc((size_t)fps[0].nlights, 1);
        if (!hands[k].off) {
            while (k > 0)
                free(hands[--k].off);
            err_record(e, "out of memory");
            return -1;
        }
    }
    pthread_mutex_init(&j.lock, NULL);
    pthread_cond_init(&j.done, NULL);
    for (k = 1; k < threads; k++) /* fewer where one cannot start: the same results */
        if (pthread_create(&th[k], NULL, pilot_worker, &hands[k]) == 0)
            started = k;
        else
            break;
    pilot_worker(&hands[0]);
    for (k = 1; k <= started; k++)
        pthread_join(th[k], NULL);
    pthread_cond_destroy(&j.done);
    pthread_mutex_destroy(&j.lock);
    for (k = 0; k < threads; k++)
        free(hands[k].off);
    for (f = 0; f < nf && !rc; f++)
        if (st[f].failed) {
            err_record(e, "%s", st[f].err.msg);
            rc = -1;
        }
    if (!rc && cancel && *cancel) {
        err_record(e, "interrupted");
        rc = -1;
    }
    return rc;
}

/* what leaving out the parts with drop[q] set changes in frame fp: the
 * mean and 99th percentile of the pixels' levels, and the relMSE (as
 * render_compare weighs it) */
static void dropped(const frame_parts *fp, const pilot_choice *c, const int *drop, double *tmp,
                    double *mean, double *p99, double *rel)
{
    int i, q, k;
    double sum = 0, rs = 0;
    for (i = 0; i < fp->npx; i++) {
        double d[3] = {0, 0, 0}, v = 0;
        const double *f = fp->full + 3 * i;
        for (q = 0; q < c->nparts; q++)
            if (drop[q] && c->parts[q].kind != PILOT_AA)
                for (k = 0; k < 3; k++)
                    d[k] += fp->part[3 * ((size_t)q * fp->npx + i) + k];
        v = change_at(fp->lv + 3 * i, f, d, fp->scale);
        for (q = 0; q < c->nparts; q++)
            if (drop[q] && c->parts[q].kind == PILOT_AA) {
                /* aliasing and the parts' light are independent errors */
                v = sqrt(v * v + fp->aa[i] * fp->aa[i]);
                for (k = 0; k < 3; k++)
                    d[k] += fabs(fp->part[3 * ((size_t)q * fp->npx + i) + k]);
            }
        for (k = 0; k < 3; k++)
            rs += d[k] * d[k] / (f[k] * f[k] + 0.01);
        tmp[i] = v;
        sum += v;
    }
    *mean = sum / fp->npx;
    *p99 = arr_select_double(tmp, (size_t)fp->npx, (size_t)floor(0.99 * (fp->npx - 1) + 0.5));
    *rel = rs / (3.0 * fp->npx);
}

/* 1 when leaving out `drop` keeps every frame within what it can show */
static int fits(const frame_parts *fps, int nf, const pilot_choice *c, const int *drop,
                double target, double *tmp, double *worst_mean, double *worst_p99)
{
    int f, ok = 1;
    *worst_mean = *worst_p99 = 0;
    for (f = 0; f < nf; f++) {
        double m, p, rel;
        dropped(&fps[f], c, drop, tmp, &m, &p, &rel);
        if (m > *worst_mean)
            *worst_mean = m;
        if (p > *worst_p99)
            *worst_p99 = p;
        if (target > 0 ? rel > 0.5 * target : m > PILOT_MEAN_LEVELS || p > PILOT_P99_LEVELS)
            ok = 0;
    }
    return ok;
}

/* what part pt costs a frame, in frames of direct light at one sample:
 * measured on the bundled files at 160x160 (doc/leaveout.md's table), a
 * photon map's tracing and estimates make RM_MONTE_CARLO_FAST 7-11 times
 * RM_DIRECT_LIGHT's time, four samples 1.5-2 times one; a light, its
 * shadow rays.  Fixed numbers and not the pilot's clock, so that the
 * choice stays the same on every machine. */
static double cost(const pilot_part *pt, int pixel_samples)
{
    if (pt->kind == PILOT_INDIRECT || pt->kind == PILOT_CAUSTIC)
        return PILOT_MAP_COST;
    if (pt->kind == PILOT_AA)
        return pixel_samples > 2 ? pixel_samples / 2.0 : 1;
    return 1;
}

static void choose(const scene_scene *s, frame_parts *fps, int nf, double target, double *tmp,
                   int pixel_samples, pilot_choice *c)
{
    int drop[PILOT_PARTS_MAX], order[PILOT_PARTS_MAX], q, a, f;
    memset(drop, 0, sizeof drop);
    /* each part alone, over the frames */
    for (q = 0; q < c->nparts; q++) {
        int only[PILOT_PARTS_MAX];
        double m, p;
        memset(only, 0, sizeof only);
        only[q] = 1;
        fits(fps, nf, c, only, target, tmp, &m, &p);
        c->parts[q].mean = m;
        c->parts[q].p99 = p;
        if (c->parts[q].kind == PILOT_CAUSTIC)
            for (f = 0; f < nf; f++)
                if (fps[f].sites > c->parts[q].sites)
                    c->parts[q].sites = fps[f].sites;
        order[q] = q;
    }
    /* least shown per unit of cost first (by mean over cost, then p99;
     * ties by the list's order) */
    for (q = 1; q < c->nparts; q++)
        for (a = q; a > 0; a--) {
            const pilot_part *x = &c->parts[order[a - 1]], *y = &c->parts[order[a]];
            double vx = x->mean / cost(x, pixel_samples), vy = y->mean / cost(y, pixel_samples);
            if (vx > vy || (vx == vy && x->p99 > y->p99)) {
                int t = order[a];
                order[a] = order[a - 1];
                order[a - 1] = t;
            } else
                break;
        }
    for (a = 0; a < c->nparts; a++) {
        pilot_part *pt = &c->parts[order[a]];
        double m, p;
        if (pt->kind == PILOT_CAUSTIC && pt->sites >= PILOT_SITE_SHARE) {
            pt->kept = 1;
            snprintf(pt->why, sizeof pt->why,
                     "kept: it adds %.0f levels or more at %.0f %% of the caustic photons the "
                     "camera sees",
                     PILOT_P99_LEVELS, 100 * pt->sites);
            continue;
        }
        drop[order[a]] = 1;
        if (fits(fps, nf, c, drop, target, tmp, &m, &p)) {
            pt->kept = 0;
            snprintf(pt->why, sizeof pt->why,
                     "left out (with the parts before it: %.2f levels "
                     "mean, %.1f at the 99th percentile)",
                     m, p);
        } else {
            drop[order[a]] = 0;
            pt->kept = 1;
            snprintf(pt->why, sizeof pt->why,
                     "kept (left out with the parts before it: %.2f levels mean, %.1f at the "
                     "99th percentile)",
                     m, p);
        }
    }
    fits(fps, nf, c, drop, target, tmp, &c->mean, &c->p99);
    c->global = c->caustic = 0;
    c->aa = 0;
    c->nlight_off = 0;
    for (q = 0; q < c->nparts; q++) {
        const pilot_part *pt = &c->parts[q];
        if (pt->kind == PILOT_INDIRECT)
            c->global = pt->kept;
        else if (pt->kind == PILOT_CAUSTIC)
            c->caustic = pt->kept;
        else if (pt->kind == PILOT_AA)
            c->aa = pt->kept;
        else if (!pt->kept && c->light_off) {
            c->light_off[pt->light] = 1;
            c->nlight_off++;
        }
    }
    /* indirect light without caustics: the path tracer, which on every
     * such bundled file reached a third to a quarter of the photon map's
     * relMSE in the same time or less (doc/leaveout.md); caustics keep
     * the photon maps, which reach them where paths rarely do */
    c->mode = c->caustic ? RM_MONTE_CARLO_FAST : c->global ? RM_PATH_TRACING : RM_DIRECT_LIGHT;
    if (c->mode == RM_PATH_TRACING) { /* its paths sample every light, and the pixel */
        for (q = 0; q < c->nparts; q++) {
            pilot_part *pt = &c->parts[q];
            if (pt->kind == PILOT_LIGHT || pt->kind == PILOT_AA) {
                if (!pt->kept)
                    snprintf(pt->why, sizeof pt->why,
                             "could be left out (%.2f levels mean, %.1f at the 99th percentile "
                             "alone), but RM_PATH_TRACING's paths %s all the same",
                             pt->mean, pt->p99,
                             pt->kind == PILOT_AA ? "spread over the pixel"
                                                  : "sample every light");
                pt->kept = 1;
            }
        }
        memset(c->light_off, 0, (size_t)(s->nlights + s->nareas + 1));
        c->nlight_off = 0;
        c->aa = 1;
    }
}

int pilot_choose(const scene_scene *s, const cfg_options *o, double target, int threads,
                 const volatile sig_atomic_t *cancel, pilot_choice *out, err_ctx *e)
{
    frame_parts fps[PILOT_FRAMES];
    frame_state st[PILOT_FRAMES];
    double t0 = clk_now(), *tmp = NULL;
    int f, g = PILOT_GRID, nl = s->nlights + s->nareas + 1, rc = -1;
    memset(out, 0, sizeof *out);
    memset(fps, 0, sizeof fps);
    memset(st, 0, sizeof st);
    /* at most a 64th of the frame's pixels */
    while (g > 8 && (double)g * g * 64 > (double)o->res_x * o->res_y)
        g--;
    out->frames[0] = s->first_frame;
    out->nframes = 1;
    if (s->last_frame > s->first_frame) {
        out->frames[1] = s->first_frame + (s->last_frame - s->first_frame) / 2;
        out->frames[2] = s->last_frame;
        out->nframes = out->frames[1] > s->first_frame ? 3 : 2;
        if (out->nframes == 2)
            out->frames[1] = s->last_frame;
    }
    /* an animation's frames share the grid's pixels: each a grid of a
     * third of them, shifted by a third of a cell, so that the pilot of
     * a sequence costs about what a still's does */
    if (out->nframes > 1)
        g = (int)floor(g / sqrt((double)out->nframes) + 0.5) > 8
                ? (int)floor(g / sqrt((double)out->nframes) + 0.5)
                : 8;
    out->pixels = g * g;
    out->light_off = calloc((size_t)nl, 1);
    tmp = malloc(sizeof *tmp * (size_t)out->pixels);
    if (!out->light_off || !tmp) {
        err_record(e, "out of memory");
        goto done;
    }
    out->nparts = list_parts(s, out, nl <= PILOT_LIGHTS_MAX + 1);
    for (f = 0; f < out->nframes; f++) {
        frame_parts *fp = &fps[f];
        fp->npx = out->pixels;
        fp->nlights = nl;
        fp->full = malloc(sizeof *fp->full * 3 * (size_t)fp->npx);
        fp->aa_part = out->nparts - 1; /* list_parts puts it last */
        fp->part = malloc(sizeof *fp->part * 3 * (size_t)fp->npx * (size_t)out->nparts);
        fp->aa = malloc(sizeof *fp->aa * (size_t)fp->npx);
        fp->lv = malloc(sizeof *fp->lv * 3 * (size_t)fp->npx);
        if (!fp->full || !fp->part || !fp->aa || !fp->lv) {
            err_record(e, "out of memory");
            goto done;
        }
        st[f].frame = out->frames[f];
        st[f].shift = (f + 0.5) / out->nframes;
        err_init(&st[f].err, NULL, NULL);
    }
    if (pilot_frames(s, o, threads, cancel, out, fps, st, out->nframes, g, e))
        goto done;
    choose(s, fps, out->nframes, target, tmp, o->pixel_samples, out);
    out->smooth = 1;
    for (f = 0; f < out->nframes; f++)
        if (fps[f].smooth < out->smooth)
            out->smooth = fps[f].smooth;
    rc = 0;
done:
    for (f = 0; f < PILOT_FRAMES; f++) {
        free(fps[f].full);
        free(fps[f].part);
        free(fps[f].aa);
        free(fps[f].lv);
        frame_release(&st[f]); /* a frame whose scale did not run */
    }
    free(tmp);
    out->seconds = clk_now() - t0;
    return rc;
}

void pilot_free(pilot_choice *c)
{
    free(c->light_off);
    c->light_off = NULL;
}

void pilot_kept(const pilot_choice *c, char *out, size_t n)
{
    size_t len = 0;
    int q, lights = 0, all = 0;
    if (n)
        out[0] = 0;
    for (q = 0; q < c->nparts; q++)
        if (c->parts[q].kind == PILOT_LIGHT) {
            all++;
            lights += c->parts[q].kept;
        }
    if (all)
        len += (size_t)snprintf(out + len, n - len, "direct light (%d of %d lights)", lights,
                                all);
    else
        len += (size_t)snprintf(out + len, n - len, "direct light");
    if (len < n && c->global)
        len += (size_t)snprintf(out + len, n - len, ", indirect light");
    if (len < n && c->caustic)
        len += (size_t)snprintf(out + len, n - len, ", caustics");
    if (len < n && c->aa)
        snprintf(out + len, n - len, ", anti-aliasing");
}
