/* The frame scheduler (render.h's render_frame): the keyframer's pose, the
 * integrator's own work for the frame (integrator_prepare: a pilot, the
 * photon maps of a window, from render_cache.c when it asks), then passes
 * of rows over threads, each pixel's samples by the integrator's radiance
 * function.  It never knows which integrator it drives (integrator.h):
 * it reads the descriptor's capabilities alone. */
#include "render_scene.h"
#include "clk.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "est.h"
#include "mc.h"
#include "meter.h"
#include "pilot.h"

/* --target-error decides from every PROBE-th pixel of every PROBE-th row
 * of the whole frame, so that each --rows part (which renders those
 * pixels of the rows outside its own too) stops after the same pass as a
 * whole render */
#define PROBE 4

/* Adaptive sampling (adaptive_sampling, with --target-error), decided
 * where every --rows part can decide it alike: per probe cell (the
 * PROBE x PROBE pixels whose top left is a probe pixel), from pixels that
 * every part renders.  The target is the frame's mean relMSE, so a threshold on each
 * pixel's error (Cycles') is not the aim: the mean of e_c = s_c^2 / n_c
 * over cells for a given number of samples is least when n_c grows as
 * s_c, which is where one more pass gains every cell alike, e_c / n_c.
 * So after ADAPT_MIN passes a pass samples the cells whose gain (the
 * largest of the ADAPT_REACH cells around, so that light that one pixel
 * has not yet seen, a caustic's rare paths, keeps its neighbours going)
 * is at least ADAPT_PART times the mean cell's, and every cell that has
 * had fewer than 1 / ADAPT_FLOOR of the passes (a cell whose light no
 * sample has found yet).  A cell's gain is its decision pixel's, the one
 * at (2, 2) in it, which --rows parts render like the probe: not the
 * probe pixel's, which decides when the frame stops, since a cell chosen
 * on its own estimate keeps that estimate's noise (measured on the bundled
 * area-lit box, 128x128, target 0.003: cells decided on their own probe
 * pixel made the probe read the target at a true relMSE of 0.021; on
 * their neighbours' probe pixels, the probe read 1.6 times the frame's).
 * The path tracer's passes are decided in pairs (est.h: the halves stay
 * equal), and a pixel's samples are its own cell's Sobol points 0, 1, ...
 * in order. */
#define ADAPT_PART 2.0
#define ADAPT_REACH 1
#define ADAPT_MIN 8
#define ADAPT_FLOOR 8
#define DECIDE 2 /* the decision pixel's place in its cell */
/* Adaptive anti-aliasing (RM_AUTO, one pass): a first sweep renders
 * every pixel's centre (and the rows above and below the part: a --rows
 * part decides as the whole frame does); a pixel whose centre differs
 * from none of its 8 neighbours' by this many 8-bit levels or more keeps
 * its centre (the value a one-sample frame gives it), the others take
 * their pixel_samples as without it (the same numbers: the same bits).
 * Tried first: a pixel's two opposite corners deciding alone missed the
 * edges along the other diagonal (24 levels at the 99th percentile). */
#define AA_LEVELS 2.0

/* est.h's sums of a set of pixels, 3 per pixel: s0 the passes' values
 * (the radiance), s2 their squares, h the even passes' (halves), b1 and
 * b2 the passes' bias estimates and their squares (biased); NULL where
 * the frame keeps none */
typedef struct {
    double *s0, *s2, *h, *b1, *b2;
} sums;

typedef struct {
    integrator_ctx x; /* scene, frame, parameters, photon window */
    const integrator *ig;
    int sampler; /* rng.h's SAMPLER_*: the integrator's for the frame */
    int pixel_samples;
    /* > 0: adaptive anti-aliasing (render_scene.adaptive_aa) in a single
     * pass, radiance to display value (2^exposure / the meter's white) */
    double aa_scale;
    long aa_taken;    /* ... the samples it took, all threads (under lock) */
    int aa_sweep;     /* 1: the sweep of centres runs */
    float *aa_centre; /* rows y0 - 1 .. y0 + ny: each pixel's centre, its radiance
                       * and (photon modes) its bias estimate, 6 floats */
    int w, h;         /* the full frame */
    double tx;        /* tan(fov / 2): the camera's constant for the frame */
    int y0, ny;       /* the rows rendered: y0 .. y0 + ny - 1 */
    sums own;         /* acc's (as own.s0) and the others of est.h, ny rows */
    est_passes ep;
    /* the probe (PROBE): its pixels' sums, pw x ph, and the rows outside
     * y0 .. y0 + ny - 1 that hold some (rendered for the probe alone) */
    sums probe;
    int pw, ph, nextra, *extra;
    sums decide; /* adaptive sampling: the cells' decision pixels' sums, pw x ph */
    /* adaptive sampling (ADAPT_PART): per probe cell, the passes it has
     * had and whether this pass samples it; NULL: none */
    int *cell_n;
    unsigned char *cell_on;
    double *cell_e; /* scratch: each cell's decision pixel's estimate */
    int frame, pass, npasses;
    uint64_t sample_frame;     /* the frame the pixels' numbers are drawn for: frame with
                            * animate_seed 1, else 0 (the same in every frame) */
    unsigned long jitter_seed; /* the anti-aliasing jitter's seed: --seed with
                                * animate_seed 1, else the default seed 1 */
    unsigned long seed;
    pthread_mutex_t lock;
    int next_row, rows_done;
    surface_counters total;
    const render_options *ro;
    /* what a pass after the first asks of the integrator (integrator_pass) */
    const integrator_frame_in *in;
    integrator_frame *f;
    err_ctx *e;
    int failed;  /* a pass's preparation failed (e says why) */
    int reached; /* the target error was reached */
} job;

/* value v of pass `pass`, and its bias estimate b, into s at i */
static void sums_add(const sums *s, size_t i, double v, double b, int pass)
{
    s->s0[i] += v;
    s->s2[i] += v * v;
    if (s->h && pass % 2 == 0)
        s->h[i] += v;
    if (s->b1) {
        s->b1[i] += b;
        s->b2[i] += b * b;
    }
}

/* the probe cell of pixel (x, y) */
static size_t cell_of(const job *j, int x, int y)
{
    return (size_t)(y / PROBE) * j->pw + x / PROBE;
}

/* the centre of pixel (x, y) as adaptive anti-aliasing's sweep stores it
 * (aa_centre: 6 floats, radiance then bias) */
static float *centre_of(const job *j, int x, int y)
{
    return j->aa_centre + ((size_t)(y - (j->y0 - 1)) * j->w + x) * 6;
}

/* the sweep's sample at pixel (x, y)'s centre, on a stream of its own
 * (pass 2^39), so that the pixels that take every sample draw the
 * numbers they draw without adaptive anti-aliasing */
static void centre_pixel(const job *j, int x, int y, surface_counters *c)
{
    const scene_camera *cam = &j->x.sf.fr->cam;
    sampler smp;
    double L[3], B[3] = {0, 0, 0};
    float *to = centre_of(j, x, y);
    int q;
    sampler_start(&smp, j->sampler, j->seed, j->sample_frame, (uint64_t)y * j->w + x, 1ull << 39);
    j->ig->radiance(&j->x, cam->position,
                    integrator_camera_ray(cam, j->tx, j->w, j->h, x + 0.5, y + 0.5), L,
                    j->ep.biased ? B : NULL, c, &smp);
    for (q = 0; q < 3; q++) {
        to[q] = (float)L[q];
        to[3 + q] = (float)B[q];
    }
}

/* 1 when pixel (x, y)'s centre differs from no neighbour's centre by
 * AA_LEVELS or more: it keeps its centre */
static int flat(const job *j, int x, int y)
{
    const float *c0 = centre_of(j, x, y);
    double a[3] = {c0[0], c0[1], c0[2]};
    int dx, dy;
    for (dy = -1; dy <= 1; dy++)
        for (dx = -1; dx <= 1; dx++) {
            int xn = x + dx, yn = y + dy;
            if ((dx || dy) && xn >= 0 && xn < j->w && yn >= 0 && yn < j->h) {
                const float *cn = centre_of(j, xn, yn);
                double b[3] = {cn[0], cn[1], cn[2]};
                if (pilot_levels(a, b, j->aa_scale) >= AA_LEVELS)
                    return 0;
            }
        }
    return 1;
}

/* pixel (x, y) for this pass: the average radiance over its area
 * (conventions: a box filter).  An integrator of paths: one path per pass
 * through a point of the pixel, the sampler's dimension 0 (a uniform one,
 * or the pixel's Sobol point number `pass`).  The others: `pixel_samples`
 * samples a pass, stratified in a single pass (one: the pixel's centre),
 * the points of two Sobol sequences over many passes (below).  Each
 * (pixel, pass) has its own random stream, the same in every frame
 * (animate_seed 0; with 1 each frame its own).  Returns the samples
 * taken (adaptive anti-aliasing: 1 where the pixel keeps its centre). */
static int render_pixel(const job *j, int x, int y, surface_counters *c)
{
    const scene_camera *cam = &j->x.sf.fr->cam;
    sampler smp;
    double sum[3] = {0, 0, 0}, L[3], bsum[3] = {0, 0, 0}, B[3];
    double *bias = j->ep.biased ? B : NULL;
    int k, q, n;
    /* a path's number: the pixel's own count of passes (adaptive
     * sampling: its cell's), so that its Sobol points come in order */
    int own = j->cell_n ? j->cell_n[cell_of(j, x, y)] : j->pass;
    int pass = j->ig->paths ? own : j->pass;
    if (j->ep.halves) /* two independent Sobol sequences, even and odd passes (est.h) */
        sampler_start(&smp, j->sampler, j->seed, j->sample_frame,
                      ((uint64_t)y * j->w + x) ^ ((uint64_t)(pass & 1) << 63),
                      (uint64_t)(pass >> 1));
    else
        sampler_start(&smp, j->sampler, j->seed, j->sample_frame, (uint64_t)y * j->w + x,
                      (uint64_t)pass);
    if (j->ig->paths) {
        double px, py;
        sampler_2d(&smp, 0, &px, &py);
        j->ig->radiance(&j->x, cam->position,
                        integrator_camera_ray(cam, j->tx, j->w, j->h, x + px, y + py), sum, bias,
                        c, &smp);
        if (bias)
            memcpy(bsum, B, sizeof bsum);
        n = 1;
    } else if (j->aa_scale > 0 && flat(j, x, y)) { /* adaptive anti-aliasing */
        const float *cv = centre_of(j, x, y);
        for (q = 0; q < 3; q++) {
            sum[q] = cv[q];
            bsum[q] = cv[3 + q];
        }
        n = 1;
    } else {
        /* the anti-aliasing jitter is the same in every frame (its stream
         * takes no frame: 2^40 is none), so that still edges do not shimmer
         * over an animation, and with animate_seed 0 for every --seed (the
         * default seed 1's): a pixel's sample positions are a fixed
         * pattern and --seed varies the noise, so that two seeds' renders
         * of a moving edge alias alike and their difference is noise alone
         * (tools/flicker.py); animate_seed 1 (profile thesis) draws it from
         * --seed.  The rest of the sample is the seed's and the frame's */
        rng_state rj = rng_seed(j->jitter_seed, 1ull << 40, (uint64_t)y * j->w + x,
                                (uint64_t)j->pass);
        n = j->pixel_samples;
        for (k = 0; k < n && !surface_cancelled(&j->x.sf); k++) {
            double px = 0.5, py = 0.5;
            /* (the sampler counts a pixel's points in 32 bits: past that,
             * stratified jitter) */
            if (j->npasses > 1 && ((uint64_t)(own >> 1) * n + k) >> 32 == 0) {
                /* passes: pass p's samples are the points m n .. m n + n - 1,
                 * m = p / 2, of one of the pixel's two scrambled Sobol
                 * sequences (a (0,2)-sequence, rng.h), the even passes' or
                 * the odd ones' (est.h's halves: the passes are not
                 * independent), so that the passes together stratify the
                 * pixel ever finer and their mean converges to its average
                 * (the box filter) faster than independent strata: edges
                 * against a light, measured on the mirror box
                 * (doc/progressive.md); p counts the pixel's own passes
                 * (adaptive sampling: its cell's) */
                sampler ps;
                sampler_start(&ps, SAMPLER_SOBOL, j->jitter_seed, 1ull << 40,
                              ((uint64_t)y * j->w + x) ^ ((uint64_t)(own & 1) << 63),
                              (uint64_t)(own >> 1) * n + k);
                sampler_2d(&ps, 0, &px, &py);
            } else if (n > 1 || j->npasses > 1) {
                /* one pass: stratified (one sample: the centre, the thesis') */
                double j1 = rng_uniform(&rj), j2 = rng_uniform(&rj);
                mc_stratum(k, n, j1, j2, &px, &py);
            }
            j->ig->radiance(&j->x, cam->position,
                            integrator_camera_ray(cam, j->tx, j->w, j->h, x + px, y + py), L,
                            bias, c, &smp);
            for (q = 0; q < 3; q++) {
                sum[q] += L[q];
                if (bias)
                    bsum[q] += B[q];
            }
        }
    }
    for (q = 0; q < 3; q++) {
        double v = sum[q] / n, b = bsum[q] / n;
        if (y >= j->y0 && y < j->y0 + j->ny)
            sums_add(&j->own, ((size_t)(y - j->y0) * j->w + x) * 3 + q, v, b, own);
        if (j->probe.s0 && x % PROBE == 0 && y % PROBE == 0)
            sums_add(&j->probe, ((size_t)(y / PROBE) * j->pw + x / PROBE) * 3 + q, v, b, own);
        if (j->decide.s0 && x % PROBE == DECIDE && y % PROBE == DECIDE)
            sums_add(&j->decide, cell_of(j, x, y) * 3 + q, v, b, own);
    }
    return n;
}

/* 1 when pixel (x, y) is sampled in this pass */
static int sampled(const job *j, int x, int y)
{
    return !j->cell_n || j->cell_on[cell_of(j, x, y)];
}

/* the passes pixel (x, y) has had */
static int passes_of(const job *j, int x, int y)
{
    return j->cell_n ? j->cell_n[cell_of(j, x, y)] : j->ep.n;
}

static int cancelled(const render_options *ro)
{
    return ro && ro->cancel && *ro->cancel;
}

/* the k-th of n rows to render: a stride through them (coprime to n, near
 * n / phi), so that the rows done at any time are spread over the frame
 * and the share done is the share of the work (top to bottom, a frame
 * whose sky is fast said "20 % done, 0:00:00 remaining" of a 37 s
 * frame); any order renders the same pixels */
static int row_order(int k, int n)
{
    long step = (long)(n * 0.6180339887) | 1, a, b, t;
    for (;; step += 2) { /* the first odd stride from there coprime to n */
        for (a = step, b = n; b; t = a % b, a = b, b = t)
            ;
        if (a == 1 || n < 3)
            break;
    }
    return (int)(((long)k * step) % n);
}

static void *worker(void *arg)
{
    job *j = arg;
    surface_counters c;
    long taken = 0;
    memset(&c, 0, sizeof c);
    for (;;) {
        int y, x;
        if (cancelled(j->ro))
            break;
        pthread_mutex_lock(&j->lock);
        y = j->next_row++;
        pthread_mutex_unlock(&j->lock);
        if (j->aa_sweep) { /* adaptive anti-aliasing's centres: rows y0 - 1 .. y0 + ny */
            int ys = j->y0 - 1 + y;
            if (y >= j->ny + 2)
                break;
            for (x = 0; ys >= 0 && ys < j->h && x < j->w && !cancelled(j->ro); x++)
                centre_pixel(j, x, ys, &c);
            continue;
        }
        if (y >= j->ny + j->nextra)
            break;
        if (y >= j->ny) { /* a probe (or decision) row of another part's */
            int ye = j->extra[y - j->ny];
            for (x = ye % PROBE; x < j->w && !cancelled(j->ro); x += PROBE)
                if (sampled(j, x, ye))
                    render_pixel(j, x, ye, &c);
        } else {
            y = row_order(y, j->ny);
            for (x = 0; x < j->w && !cancelled(j->ro); x++)
                if (sampled(j, x, j->y0 + y))
                    taken += render_pixel(j, x, j->y0 + y, &c);
        }
        pthread_mutex_lock(&j->lock);
        j->rows_done++;
        if (j->ro && j->ro->progress)
            j->ro->progress(j->ro->user,
                            (j->pass + (double)j->rows_done / (j->ny + j->nextra)) / j->npasses);
        pthread_mutex_unlock(&j->lock);
    }
    pthread_mutex_lock(&j->lock);
    j->total.rays += c.rays;
    j->total.shadow_rays += c.shadow_rays;
    j->total.tests += c.tests;
    j->total.tree_cuts += c.tree_cuts;
    j->aa_taken += taken;
    pthread_mutex_unlock(&j->lock);
    return NULL;
}

typedef struct {
    void (*fn)(void *user, int x, int y, const float *px);
    void *user;
    const img_rgb *im;
} report_ctx;

static void report_pixel(void *user, int x, int y)
{
    report_ctx *r = user;
    if (r->fn)
        r->fn(r->user, x, y, r->im->px + ((size_t)y * r->im->w + x) * 3);
}

/* the mean of each pixel's passes so far, as the image */
static void resolve(const job *j, img_rgb *out)
{
    int x, y, q;
    for (y = 0; y < j->ny; y++)
        for (x = 0; x < j->w; x++) {
            size_t i = ((size_t)y * j->w + x) * 3;
            int n = passes_of(j, x, j->y0 + y);
            for (q = 0; q < 3; q++)
                out->px[i + q] = (float)(j->own.s0[i + q] / n);
        }
}

enum { OWN, PROBED, DECIDED };

/* the error estimate (est.h) of the rendered rows' sums (OWN), the
 * probe's or the decision pixels' (per cell), each pixel over its own
 * passes: relMSE, or -1 when the passes are too few; err, when not NULL,
 * gets each pixel's (the mean over its channels, its bias^2 clamped at
 * 0; a cell without a decision pixel, at the frame's edge, -1) */
static double estimate(const job *j, int which, double *err)
{
    const sums *s = which == OWN ? &j->own : which == PROBED ? &j->probe : &j->decide;
    int probe = which != OWN, w = probe ? j->pw : j->w, h = probe ? j->ph : j->ny, x, y, q;
    double noise = 0, bias = 0;
    est_passes ep = j->ep;
    if (!est_known(&ep))
        return -1;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            double pn = 0, pb = 0;
            size_t i = (size_t)y * w + x;
            ep.n = probe ? passes_of(j, x * PROBE, y * PROBE) : passes_of(j, x, j->y0 + y);
            for (q = 0; q < 3; q++) {
                double a, b;
                size_t k = i * 3 + q;
                est_value(&ep, s->s0[k], s->s2[k], s->h ? s->h[k] : 0, s->b1 ? s->b1[k] : 0,
                          s->b2 ? s->b2[k] : 0, &a, &b);
                pn += a;
                pb += b;
            }
            noise += pn;
            bias += pb;
            if (err)
                err[i] = which == DECIDED &&
                                 (x * PROBE + DECIDE >= j->w || y * PROBE + DECIDE >= j->h)
                             ? -1
                             : (pn + (pb > 0 ? pb : 0)) / 3;
        }
    return (noise + (bias > 0 ? bias : 0)) / (3.0 * (double)w * h);
}

/* the rendered rows' estimate */
static double frame_estimate(const job *j, double *err)
{
    return estimate(j, OWN, err);
}

/* adaptive sampling (ADAPT_PART): which cells the pass after pass `done`
 * samples (its counts up to date) */
static void adapt(job *j, int done)
{
    size_t c, cells = (size_t)j->pw * j->ph;
    int x, y, dx, dy;
    double mean = 0;
    size_t known = 0;
    if (done < ADAPT_MIN || (j->ep.halves && done % 2) || estimate(j, DECIDED, j->cell_e) < 0)
        return;
    for (c = 0; c < cells; c++) /* each decision pixel's gain of one more pass */
        if (j->cell_e[c] >= 0) {
            mean += j->cell_e[c] /= j->cell_n[c];
            known++;
        }
    mean /= known ? (double)known : 1;
    for (y = 0; y < j->ph; y++)
        for (x = 0; x < j->pw; x++) {
            double g = 0;
            c = (size_t)y * j->pw + x;
            for (dy = -ADAPT_REACH; dy <= ADAPT_REACH; dy++)
                for (dx = -ADAPT_REACH; dx <= ADAPT_REACH; dx++) {
                    int u = x + dx, v = y + dy;
                    if (u >= 0 && v >= 0 && u < j->pw && v < j->ph &&
                        j->cell_e[(size_t)v * j->pw + u] > g)
                        g = j->cell_e[(size_t)v * j->pw + u];
                }
            j->cell_on[c] = g >= ADAPT_PART * mean || j->cell_n[c] * ADAPT_FLOOR < done;
        }
}

/* what is odd about frame f's pose, as warnings */
static void pose_warnings(const render_scene *s, const scene_frame *fr, int frame, err_ctx *e)
{
    const char *path = s->sc.tds->path;
    if (fr->pose->overflows)
        err_warn(e,
                 "%s: frame %d: %d node transforms overflow (scales too large); those nodes "
                 "follow their parents only",
                 path, frame, fr->pose->overflows);
    if (fr->pose->zero_scales)
        err_warn(e, "%s: frame %d: %d objects have a zero scale; they are rendered flat", path,
                 frame, fr->pose->zero_scales);
    if (fr->cam.fov_clamped)
        err_warn(e,
                 "%s: frame %d: the camera's field of view is outside 0.1 to 179 degrees; "
                 "clamped to %g",
                 path, frame, fr->cam.fov);
    if (fr->cam.at_target)
        err_warn(e, "%s: frame %d: the camera sits on its target; it looks along +y", path,
                 frame);
}

/* the passes over the rows, each on every thread; the passes done */
static int run_passes(job *j, int passes, double t0, img_rgb *out)
{
    const render_options *ro = j->ro;
    pthread_t th[RENDER_THREADS_MAX];
    int n = render_threads(ro ? ro->threads : 0), i, done = 0;
    pthread_mutex_init(&j->lock, NULL);
    if (passes > 0 && ro && ro->progress)
        ro->progress(ro->user, 0); /* the maps are made: the passes begin */
    for (j->pass = 0; j->pass < passes; j->pass++) {
        int started = 0;
        if (j->pass > 0 && integrator_pass(j->ig, j->in, j->f, j->pass, j->e)) {
            j->failed = 1;
            break;
        }
        for (j->aa_sweep = j->pass == 0 && j->aa_scale > 0; j->aa_sweep >= 0; j->aa_sweep--) {
            started = 0;
            j->next_row = j->rows_done = 0;
            for (i = 1; i < n; i++)
                if (pthread_create(&th[i], NULL, worker, j) == 0)
                    started = i;
                else
                    break;
            worker(j); /* this thread works too */
            for (i = 1; i <= started; i++)
                pthread_join(th[i], NULL);
        }
        j->aa_sweep = 0;
        if (cancelled(ro))
            break;
        done = j->pass + 1;
        j->ep.n = done;
        if (j->cell_n) {
            size_t c;
            for (c = 0; c < (size_t)j->pw * j->ph; c++)
                j->cell_n[c] += j->cell_on[c];
        }
        if (ro && ro->on_pass) {
            resolve(j, out);
            if (ro->on_pass(ro->pass_user, out, done, clk_now() - t0, frame_estimate(j, NULL)))
                break;
        }
        if (ro && ro->target_error > 0) {
            double pe = estimate(j, PROBED, NULL);
            if (pe >= 0 && pe <= ro->target_error) {
                j->reached = 1;
                break;
            }
            if (j->cell_n)
                adapt(j, done);
        }
        if (ro && ro->time_budget > 0 && clk_now() - t0 >= ro->time_budget)
            break;
    }
    pthread_mutex_destroy(&j->lock);
    return done;
}

/* est.h's sums of n values: 0, or -1 when out of memory */
static int sums_alloc(sums *s, size_t n, const est_passes *ep)
{
    s->s0 = calloc(n, sizeof *s->s0);
    s->s2 = calloc(n, sizeof *s->s2);
    s->h = ep->halves ? calloc(n, sizeof *s->h) : NULL;
    s->b1 = ep->biased ? calloc(n, sizeof *s->b1) : NULL;
    s->b2 = ep->biased ? calloc(n, sizeof *s->b2) : NULL;
    return !s->s0 || !s->s2 || (ep->halves && !s->h) || (ep->biased && (!s->b1 || !s->b2)) ? -1
                                                                                           : 0;
}

static void sums_free(sums *s)
{
    free(s->s0);
    free(s->s2);
    free(s->h);
    free(s->b1);
    free(s->b2);
}

/* the frame's sums, and the probe's with --target-error (and adaptive
 * sampling's cells): 0, or -1 when out of memory */
static int job_sums(job *j, const render_options *ro, int adaptive)
{
    int y, k = 0;
    if (sums_alloc(&j->own, (size_t)j->w * j->ny * 3, &j->ep))
        return -1;
    if (!(ro && ro->target_error > 0))
        return 0;
    j->pw = (j->w + PROBE - 1) / PROBE;
    j->ph = (j->h + PROBE - 1) / PROBE;
    j->extra = malloc(sizeof *j->extra * (size_t)j->ph * 2);
    if (sums_alloc(&j->probe, (size_t)j->pw * j->ph * 3, &j->ep) || !j->extra)
        return -1;
    if (adaptive) {
        j->cell_n = calloc((size_t)j->pw * j->ph, sizeof *j->cell_n);
        j->cell_on = malloc((size_t)j->pw * j->ph);
        j->cell_e = malloc(sizeof *j->cell_e * (size_t)j->pw * j->ph);
        if (!j->cell_n || !j->cell_on || !j->cell_e ||
            sums_alloc(&j->decide, (size_t)j->pw * j->ph * 3, &j->ep))
            return -1;
        memset(j->cell_on, 1, (size_t)j->pw * j->ph);
    }
    for (y = 0; y < j->h; y++)
        if ((y % PROBE == 0 || (adaptive && y % PROBE == DECIDE)) &&
            (y < j->y0 || y >= j->y0 + j->ny))
            j->extra[k++] = y;
    j->nextra = k;
    return 0;
}

static void job_free(job *j)
{
    sums_free(&j->own);
    sums_free(&j->probe);
    sums_free(&j->decide);
    free(j->extra);
    free(j->cell_n);
    free(j->cell_on);
    free(j->cell_e);
    free(j->aa_centre);
}

/* what the frame's preparation did, into st */
static void stats_of(const integrator_frame_stats *p, render_frame_stats *st)
{
    st->photons_global = p->photons_global;
    st->photons_caustic = p->photons_caustic;
    st->emitted_global = p->emitted_global;
    st->emitted_caustic = p->emitted_caustic;
    st->maps_traced = p->maps_traced;
    st->maps_source = p->maps_source;
    st->photon_seconds = p->photon_seconds;
    st->split = p->split;
}

int render_frame(const render_scene *s, int frame, const render_options *ro, img_rgb *out,
                 render_frame_stats *st,
                 void (*report)(void *user, int x, int y, const float *px), void *user,
                 err_ctx *e)
{
    job j;
    integrator_frame_in in;
    integrator_frame f;
    render_cache_use use;
    /* the meter's and the preparation's rays count among the frame's */
    surface_counters meter = {0, 0, 0, 0};
    scene_frame *fr = NULL;
    int done, y0 = 0, ny = s->res_y, ok;
    double t0 = clk_now();
    report_ctx rc;
    memset(st, 0, sizeof *st);
    memset(&j, 0, sizeof j);
    memset(&f, 0, sizeof f);
    memset(&use, 0, sizeof use);
    st->maps_source = frame;
    if (render_can_render(s, e))
        return -1;
    if (ro && ro->rows_given) {
        if (ro->row_first < 0 || ro->row_last < ro->row_first || ro->row_last >= ny)
            return err_set(e, "rows %d:%d: the frame has rows 0 to %d", ro->row_first,
                           ro->row_last, ny - 1);
        y0 = ro->row_first;
        ny = ro->row_last - ro->row_first + 1;
    }
    if (img_alloc(out, s->res_x, ny))
        return err_set(e, "out of memory for a %dx%d image", s->res_x, ny);
    fr = ro && ro->cache ? render_cache_frame(ro->cache, &s->sc) : scene_frame_new(&s->sc);
    if (!fr) {
        err_record(e, "out of memory");
        img_free(out);
        return -1;
    }
    scene_frame_set(&s->sc, fr, frame);
    pose_warnings(s, fr, frame, e);
    memset(&in, 0, sizeof in);
    in.sf.s = &s->sc;
    in.sf.fr = fr;
    in.sf.p = &s->par.surface;
    in.sf.cancel = ro ? ro->cancel : NULL;
    in.p = &s->par;
    in.w = s->res_x;
    in.h = s->res_y;
    in.frame = frame;
    in.passes = render_passes(s);
    in.seed = ro ? ro->seed : 1;
    in.pilot_seed = s->opt.animate_seed ? in.seed : 1;
    in.pilot_frame = s->opt.animate_seed ? frame : 0;
    in.photons_only = ro && ro->photons_only;
    in.threads = render_threads(ro ? ro->threads : 0);
    use.s = s;
    use.frame = frame;
    use.own = fr;
    use.ro = ro;
    in.window = render_cache_window;
    in.user = &use;
    /* the meter's reading (render_white) in this frame, not one of its own */
    st->white = meter_white(&in.sf, s->res_x, s->res_y, METER_GRID, in.seed, frame, &meter,
                            &st->white_lights);
    ok = integrator_prepare(s->ig, &in, &f, e) == 0;
    done = 0;
    if (ok) {
        j.x = f.x;
        j.ig = s->ig;
        j.sampler = f.sampler;
        j.pixel_samples = s->pixel_samples;
        j.aa_scale = s->adaptive_aa && render_passes(s) == 1 && !(ro && ro->target_error > 0) &&
                             st->white > 0
                         ? pow(2, s->opt.exposure) / st->white
                         : 0;
        if (j.aa_scale > 0 &&
            !(j.aa_centre = malloc(sizeof *j.aa_centre * 6 * (size_t)out->w * (ny + 2)))) {
            err_record(e, "out of memory");
            ok = 0;
        }
        j.w = out->w;
        j.h = s->res_y;
        j.tx = tan(0.5 * fr->cam.fov * MX_PI / 180.0);
        j.y0 = y0;
        j.ny = ny;
        j.frame = frame;
        /* the pilot's rule: animate_seed 0 draws every frame's numbers as frame 0's */
        j.sample_frame = (uint64_t)(int64_t)in.pilot_frame;
        /* --target-error: passes until the estimate says so, or the budget */
        j.npasses = ro && ro->target_error > 0 ? RENDER_TARGET_PASSES : render_passes(s);
        j.seed = in.seed;
        j.jitter_seed = in.pilot_seed; /* one jitter for every --seed, as one pilot */
        j.ro = ro;
        j.in = &in;
        j.f = &f;
        j.e = e;
        /* halves: the Sobol passes, the path tracer's paths or the pixel
         * positions of passes (render_pixel) */
        j.ep.halves = s->ig->paths ? j.sampler == SAMPLER_SOBOL : j.npasses > 1;
        j.ep.biased = s->ig->photon_maps;
        if (job_sums(&j, ro, s->adaptive)) {
            err_record(e, "out of memory");
            ok = 0;
        }
    }
    if (ok) {
        done = run_passes(&j, ro && ro->photons_only ? 0 : j.npasses, t0, out);
        if (j.failed)
            ok = 0;
        else if (cancelled(ro)) {
            err_record(e, "interrupted");
            ok = 0;
        }
    }
    stats_of(&f.st, st); /* the passes' maps too */
    st->estimate = -1;
    st->target = ro && ro->target_error > 0 ? j.reached : -1;
    if (ok && done) {
        resolve(&j, out);
        size_t i, n = (size_t)out->w * out->h;
        double *err = ro && ro->error_image ? malloc(sizeof *err * n) : NULL;
        if (err && !img_alloc(ro->error_image, out->w, out->h)) {
            st->estimate = frame_estimate(&j, err);
            for (i = 0; i < n * 3; i++) /* grey: each pixel's relMSE */
                ro->error_image->px[i] = st->estimate < 0 ? 0 : (float)err[i / 3];
            free(err);
        } else if (ro && ro->error_image) {
            free(err);
            err_record(e, "out of memory");
            ok = 0;
        } else {
            st->estimate = frame_estimate(&j, NULL);
        }
    }
    st->sampled = 1;
    if (j.aa_scale > 0 && done) /* adaptive anti-aliasing: the samples taken */
        st->sampled = (double)j.aa_taken / ((double)j.w * j.ny * s->pixel_samples);
    if (j.cell_n && done) { /* adaptive sampling: the pixels' passes taken */
        double taken = 0;
        int x, y;
        for (y = 0; y < j.ny; y++)
            for (x = 0; x < j.w; x++)
                taken += passes_of(&j, x, j.y0 + y);
        st->sampled = taken / ((double)done * j.w * j.ny);
    }
    integrator_release(s->ig, &f);
    render_cache_use_free(&use);
    job_free(&j);
    if (!(ro && ro->cache))
        scene_frame_free(fr);
    if (!ok) {
        if (ro && ro->error_image)
            img_free(ro->error_image);
        img_free(out);
        return -1;
    }
    rc.fn = report;
    rc.user = user;
    rc.im = out;
    st->nonfinite = img_check_finite(out, report_pixel, &rc);
    st->passes = done;
    st->samples = s->ig->paths ? done : done * s->pixel_samples;
    st->rays = j.total.rays + f.rays.rays + meter.rays;
    st->shadow_rays = j.total.shadow_rays + f.rays.shadow_rays + meter.shadow_rays;
    st->tests = j.total.tests + f.rays.tests + meter.tests;
    if (j.total.tree_cuts)
        err_warn(e,
                 "frame %d: ray trees of more than %d rays (recursion %d, ray_weight_cutoff "
                 "%g): %ld of their branches cut, the lighter ones first",
                 frame, SURFACE_TREE_RAYS, s->par.surface.recursion, s->par.surface.cutoff,
                 j.total.tree_cuts);
    st->seconds = clk_now() - t0;
    return 0;
}
