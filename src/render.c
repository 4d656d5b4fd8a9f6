/* Scene assembly (materials, area lights, camera choice, the leave-out
 * analysis) and the --info report. */
#include "render.h"

#include <ctype.h>
#include <dirent.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "mc.h"
#include "meter.h"
#include "mx.h"
#include "photon.h"
#include "preview.h"
#include "pt.h"
#include "rng.h"
#include "scene.h"
#include "shade.h"
#include "tds.h"
#include "tf.h"

struct rd_scene {
    sc_scene sc;
};

/* ---- photon maps of the frames of a window --------------------------------- */

#define CACHE_SLOTS PH_WINDOW_MAX

struct rd_photon_cache {
    int n;
    int frame[CACHE_SLOTS];   /* the frame an entry serves */
    int source[CACHE_SLOTS];  /* the frame its maps were traced for */
    ph_maps *maps[CACHE_SLOTS]; /* entries of one light run share their maps */
    int memo_f[64], memo_g[64], memo_next, memo_count; /* light_run() answers, a ring */
};

rd_photon_cache *rd_cache_new(void) { return calloc(1, sizeof(rd_photon_cache)); }

/* entry i's maps, unless an entry in [from, n) other than i shares them */
static void drop(rd_photon_cache *c, int i, int from)
{
    int k;
    for (k = from; k < c->n; k++)
        if (k != i && c->maps[k] == c->maps[i])
            return;
    ph_release(c->maps[i]);
    free(c->maps[i]);
}

void rd_cache_free(rd_photon_cache *c)
{
    int i;
    if (!c)
        return;
    for (i = 0; i < c->n; i++)
        drop(c, i, i + 1);
    free(c);
}

/* light_run's answer for f into *g: 1 when remembered, else 0 */
static int memo_of(const rd_photon_cache *c, int f, int *g)
{
    int i;
    for (i = 0; i < c->memo_count; i++)
        if (c->memo_f[i] == f) {
            *g = c->memo_g[i];
            return 1;
        }
    return 0;
}

/* The earliest frame a still run through f may start at: the animation's
 * first frame, or the last multiple of RD_LIGHT_RUN_BLOCK at or before f
 * when that is later (runs are cut there), so that light_run looks back
 * at most RD_LIGHT_RUN_BLOCK frames whatever the segment (a segment of
 * INT_MIN..INT_MAX frames included) and its answer depends on f and the
 * scene alone, as a farm needs. */
static int run_floor(int first, int f)
{
    long long b = RD_LIGHT_RUN_BLOCK, k = (long long)f - (((long long)f % b) + b) % b;
    return k > first ? (int)k : first;
}

/* Leave-out: the first frame g <= f from which nothing that affects light
 * has moved up to f (within f's block, run_floor).  Frame f is then given
 * the maps traced for g, with g's seed, so that which maps a frame gets
 * does not depend on the frames rendered before it (a farm node renders
 * the same bits).  Equality is bitwise, hence transitive: the walk back
 * stops at a remembered frame.  0 with *out = g, or -1 when out of
 * memory (a status apart from the frame: g may be any int, -1 too). */
static int light_run(const rd_scene *s, rd_photon_cache *c, int f, int *out)
{
    int first, last, g, q, lo;
    sc_frame *a, *b;
    *out = f;
    if (!s->sc.leave_out)
        return 0;
    if (memo_of(c, f, out))
        return 0;
    tds_frames(s->sc.tds, &first, &last);
    lo = run_floor(first, f);
    a = sc_frame_new(&s->sc);
    b = sc_frame_new(&s->sc);
    if (!a || !b) {
        sc_frame_free(a);
        sc_frame_free(b);
        return -1;
    }
    sc_frame_set(&s->sc, a, f);
    for (g = f; g > lo; g = q) {
        int mg;
        q = g - 1;
        sc_frame_set(&s->sc, b, q);
        if (!sc_frame_same_light(&s->sc, a, b))
            break;
        if (memo_of(c, q, &mg)) {
            g = mg;
            break;
        }
    }
    sc_frame_free(a);
    sc_frame_free(b);
    c->memo_f[c->memo_next] = f;
    c->memo_g[c->memo_next] = g;
    c->memo_next = (c->memo_next + 1) % 64;
    if (c->memo_count < 64)
        c->memo_count++;
    *out = g;
    return 0;
}

/* DIR/photons_NNNN.phm, frame f's photon file */
static int photon_file(char *out, size_t n, const char *dir, int f, err_ctx *e)
{
    if (rd_frame_file(out, n, dir, "photons", f, ".phm"))
        return err_set(e, "%s: the path of frame %d's photon file is too long", dir, f);
    return 0;
}

/* the maps of frame f: from the cache, the photon files, or traced with the
 * scene as it stands at f */
static const ph_maps *maps_of(const rd_scene *s, rd_photon_cache *c, int f,
                              const rd_render_options *ro, rd_frame_stats *st, err_ctx *e)
{
    ph_maps *m = NULL;
    int i, bad, g = f;
    char pfile[4200];
    for (i = 0; i < c->n; i++)
        if (c->frame[i] == f)
            return c->maps[i];
    if (c->n == CACHE_SLOTS)
        return NULL;
    if (!(ro && ro->load_photons)) {
        if (light_run(s, c, f, &g)) {
            err_set(e, "out of memory");
            return NULL;
        }
        for (i = 0; i < c->n; i++)
            if (c->source[i] == g)
                m = c->maps[i];
    }
    if (m) { /* nothing that affects light moved since g: its maps serve */
        if (ro && ro->save_photons) {
            if (photon_file(pfile, sizeof pfile, ro->save_photons, f, e) ||
                ph_save(pfile, m, f, s->sc.opt.render_mode, e))
                return NULL;
        }
        c->frame[c->n] = f;
        c->source[c->n] = g;
        c->maps[c->n++] = m;
        return m;
    }
    m = calloc(1, sizeof *m);
    if (!m) {
        err_set(e, "out of memory");
        return NULL;
    }
    if (ro && ro->load_photons) {
        bad = photon_file(pfile, sizeof pfile, ro->load_photons, f, e) ||
              ph_load(pfile, m, f, s->sc.opt.render_mode, e);
    } else {
        sc_frame *fr = sc_frame_new(&s->sc);
        if (!fr) {
            free(m);
            err_set(e, "out of memory");
            return NULL;
        }
        sc_frame_set(&s->sc, fr, g);
        bad = ph_build(&s->sc, fr, ro ? ro->seed : 1, g, m, e);
        sc_frame_free(fr);
    }
    if (!bad && ro && ro->save_photons) {
        bad = photon_file(pfile, sizeof pfile, ro->save_photons, f, e) ||
              ph_save(pfile, m, f, s->sc.opt.render_mode, e);
    }
    if (bad) {
        ph_release(m);
        free(m);
        return NULL;
    }
    st->maps_traced++;
    st->photon_seconds += m->seconds;
    c->frame[c->n] = f;
    c->source[c->n] = g;
    c->maps[c->n++] = m;
    return m;
}

/* keep only the frames in [lo, hi], and the maps that serve lo */
static void cache_keep(const rd_scene *s, rd_photon_cache *c, int lo, int hi)
{
    int i, w = 0, g, kept_g = 0, known = light_run(s, c, lo, &g) == 0;
    ph_maps *gone[CACHE_SLOTS];
    int ngone = 0, k, in;
    for (i = 0; i < c->n; i++) {
        int keep = c->frame[i] >= lo && c->frame[i] <= hi;
        if (!keep && known && c->source[i] == g && !kept_g)
            keep = kept_g = 1; /* one entry outside is enough: they share the maps */
        if (keep) {
            c->frame[w] = c->frame[i];
            c->source[w] = c->source[i];
            c->maps[w++] = c->maps[i];
        } else {
            gone[ngone++] = c->maps[i];
        }
    }
    c->n = w;
    /* free what no kept entry shares, once */
    for (i = 0; i < ngone; i++) {
        for (in = 0, k = 0; k < c->n && !in; k++)
            in = c->maps[k] == gone[i];
        for (k = 0; k < i && !in; k++)
            in = gone[k] == gone[i];
        if (!in) {
            ph_release(gone[i]);
            free(gone[i]);
        }
    }
}

int rd_load(const char *path, const cfg_options *opt, const rd_load_options *lo, rd_scene **out,
            err_ctx *e)
{
    rd_scene *s = calloc(1, sizeof *s);
    *out = NULL;
    if (!s)
        return err_set(e, "%s: out of memory", path);
    if (sc_build(&s->sc, path, opt, lo ? lo->camera : NULL, lo ? lo->no_leave_out : 0, e)) {
        free(s);
        return -1;
    }
    *out = s;
    return 0;
}

void rd_base_name(const char *path, char *out, size_t n) { sc_base_name(path, out, n); }

int rd_frame_file(char *out, size_t n, const char *dir, const char *stem, int f,
                  const char *rest)
{
    long long v = f;
    int len = snprintf(out, n, "%s/%s_%s%04lld%s", dir, stem, v < 0 ? "-" : "", v < 0 ? -v : v,
                       rest);
    if (len < 0 || (size_t)len >= n) {
        if (n)
            out[0] = 0;
        return -1;
    }
    return 0;
}

void rd_sibling(const char *path, const char *ext, char *out, size_t n)
{
    sc_sibling(path, ext, out, n);
}

int rd_can_render(const rd_scene *s, err_ctx *e)
{
    (void)s;
    (void)e;
    return 0; /* every mode of the thesis, and the path tracer */
}

int rd_passes(const rd_scene *s)
{
    return s->sc.opt.render_mode == RM_PATH_TRACING ? s->sc.opt.path_samples : 1;
}

/* ---- rendering a frame ------------------------------------------------------- */

typedef struct {
    const sc_scene *s;
    const sc_frame *fr;
    int w, h;           /* the full frame */
    int y0, ny;         /* the rows rendered: y0 .. y0 + ny - 1 */
    double *acc;        /* radiance summed over the passes so far, ny rows */
    int frame, pass, npasses;
    unsigned long seed;
    pthread_mutex_t lock;
    int next_row, rows_done;
    sh_counters total;
    const rd_render_options *ro;
    const ph_window *win; /* photon modes */
} job;

static mx_vec3 camera_ray(const sc_camera *cam, int w, int h, double x, double y)
{
    /* the horizontal field of view spans the image's width; rows run from
     * the top (the up vector's side) down */
    double tx = tan(0.5 * cam->fov * MX_PI / 180.0);
    double ndx = (2 * x / w - 1) * tx, ndy = (1 - 2 * y / h) * tx * h / w;
    return mx_add(cam->forward, mx_add(mx_scale3(cam->right, ndx), mx_scale3(cam->up, ndy)));
}

/* pixel (x, y) for this pass: the average radiance over its area
 * (conventions: a box filter).  RM_DIRECT_LIGHT: `pixel_samples`
 * stratified samples in one pass (one: the pixel's centre).
 * RM_PATH_TRACING: one path per pass through a uniform point of the
 * pixel.  Each (frame, pixel, pass) has its own random stream. */
static void render_pixel(const job *j, int x, int y, sh_counters *c)
{
    const sc_scene *s = j->s;
    const sc_camera *cam = &j->fr->cam;
    rn_state r = rn_seed(j->seed, (uint64_t)(int64_t)j->frame, (uint64_t)y * j->w + x,
                         (uint64_t)j->pass);
    double sum[3] = {0, 0, 0}, L[3];
    int k, q, n;
    if (s->opt.render_mode == RM_PATH_TRACING) {
        double px = rn_uniform(&r), py = rn_uniform(&r);
        pt_radiance(s, j->fr, cam->position, camera_ray(cam, j->w, j->h, x + px, y + py), sum, c,
                    &r);
        n = 1;
    } else {
        /* the anti-aliasing jitter is the same in every frame (its stream
         * takes no frame: 2^40 is none), so that still edges do not shimmer over
         * an animation; the rest of the sample is the frame's own */
        rn_state rj = rn_seed(j->seed, 1ull << 40, (uint64_t)y * j->w + x, (uint64_t)j->pass);
        n = s->opt.pixel_samples;
        for (k = 0; k < n; k++) {
            double px = 0.5, py = 0.5;
            mx_vec3 d;
            if (n > 1) {
                double j1 = rn_uniform(&rj), j2 = rn_uniform(&rj);
                mc_stratum(k, n, j1, j2, &px, &py);
            }
            d = camera_ray(cam, j->w, j->h, x + px, y + py);
            if (j->win)
                ph_radiance(s, j->fr, j->win, cam->position, d, 0, L, c, &r);
            else
                sh_radiance(s, j->fr, cam->position, d, 0, L, c, &r);
            for (q = 0; q < 3; q++)
                sum[q] += L[q];
        }
    }
    for (q = 0; q < 3; q++)
        j->acc[((size_t)(y - j->y0) * j->w + x) * 3 + q] += sum[q] / n;
}

static void *worker(void *arg)
{
    job *j = arg;
    sh_counters c;
    memset(&c, 0, sizeof c);
    for (;;) {
        int y, x;
        if (j->ro && j->ro->cancel && *j->ro->cancel)
            break;
        pthread_mutex_lock(&j->lock);
        y = j->next_row++;
        pthread_mutex_unlock(&j->lock);
        if (y >= j->ny)
            break;
        for (x = 0; x < j->w; x++)
            render_pixel(j, x, j->y0 + y, &c);
        pthread_mutex_lock(&j->lock);
        j->rows_done++;
        if (j->ro && j->ro->progress)
            j->ro->progress(j->ro->user,
                            (j->pass + (double)j->rows_done / j->ny) / j->npasses);
        pthread_mutex_unlock(&j->lock);
    }
    pthread_mutex_lock(&j->lock);
    j->total.rays += c.rays;
    j->total.shadow_rays += c.shadow_rays;
    j->total.tests += c.tests;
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

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* the mean of the passes so far, as the image */
static void resolve(const job *j, img_rgb *out, int passes)
{
    size_t i, n = (size_t)j->w * j->ny * 3;
    for (i = 0; i < n; i++)
        out->px[i] = (float)(j->acc[i] / passes);
}

/* frame f's temporal window (sec. 3.7): M, K from the options (0, 0 without
 * a filter, or when only f's own maps are wanted), and the m frames back and
 * k forward it really takes, cut at the animation's ends */
static void frame_window(const rd_scene *s, int f, int own_only, int *M, int *K, int *m, int *k)
{
    int first, last;
    long long back, fwd; /* in long long: f may be any int, the segment INT_MIN..INT_MAX */
    *M = *K = 0;
    tds_frames(s->sc.tds, &first, &last);
    if (s->sc.opt.temporal_filter_type != TEMPORAL_FILTER_NONE && !own_only)
        tf_window(s->sc.opt.temporal_filter_size, s->sc.opt.temporal_filter_back,
                  s->sc.opt.temporal_filter_forward, M, K);
    back = (long long)f - first;
    fwd = (long long)last - f;
    *m = back >= *M ? *M : back > 0 ? (int)back : 0;
    *k = fwd >= *K ? *K : fwd > 0 ? (int)fwd : 0;
}

int rd_render_frame(const rd_scene *s, int frame, const rd_render_options *ro, img_rgb *out,
                    rd_frame_stats *st, void (*report)(void *user, int x, int y, const float *px),
                    void *user, err_ctx *e)
{
    job j;
    sc_frame *fr;
    pthread_t th[RD_THREADS_MAX];
    int n = rd_threads(ro ? ro->threads : 0), i;
    int passes = rd_passes(s), done = 0, y0 = 0, ny = s->sc.opt.res_y;
    double t0 = now();
    report_ctx rc;
    ph_window *win = NULL;
    rd_photon_cache *own_cache = NULL;
    memset(st, 0, sizeof *st);
    st->maps_source = frame;
    if (rd_can_render(s, e))
        return -1;
    if (ro && ro->rows_given) {
        if (ro->row_first < 0 || ro->row_last < ro->row_first || ro->row_last >= ny)
            return err_set(e, "rows %d:%d: the frame has rows 0 to %d", ro->row_first,
                           ro->row_last, ny - 1);
        y0 = ro->row_first;
        ny = ro->row_last - ro->row_first + 1;
    }
    if (img_alloc(out, s->sc.opt.res_x, ny))
        return err_set(e, "out of memory for a %dx%d image", s->sc.opt.res_x, ny);
    fr = sc_frame_new(&s->sc);
    memset(&j, 0, sizeof j);
    j.acc = calloc((size_t)out->w * out->h * 3, sizeof *j.acc); /* out->h = ny */
    if (!fr || !j.acc) {
        sc_frame_free(fr);
        free(j.acc);
        img_free(out);
        return err_set(e, "out of memory");
    }
    sc_frame_set(&s->sc, fr, frame);
    if (fr->pose->overflows)
        err_warn(e, "%s: frame %d: %d node transforms overflow (scales too large); those nodes "
                 "follow their parents only", s->sc.tds->path, frame, fr->pose->overflows);
    if (fr->pose->zero_scales)
        err_warn(e, "%s: frame %d: %d objects have a zero scale; they are rendered flat",
                 s->sc.tds->path, frame, fr->pose->zero_scales);
    if (fr->cam.fov_clamped)
        err_warn(e, "%s: frame %d: the camera's field of view is outside 0.1 to 179 degrees; "
                 "clamped to %g", s->sc.tds->path, frame, fr->cam.fov);
    if (fr->cam.at_target)
        err_warn(e, "%s: frame %d: the camera sits on its target; it looks along +y",
                 s->sc.tds->path, frame);
    if (!s->sc.leave_out && (s->sc.opt.render_mode == RM_DIRECT_LIGHT ||
                             s->sc.opt.render_mode == RM_PATH_TRACING)) {
        /* --no-leave-out: the photon maps these modes never read, built all
         * the same, so that what leaving them out saves can be measured */
        ph_maps unused;
        if (ph_build(&s->sc, fr, ro ? ro->seed : 1, frame, &unused, e)) {
            ph_release(&unused);
            sc_frame_free(fr);
            free(j.acc);
            img_free(out);
            return -1;
        }
        st->photon_seconds += unused.seconds;
        st->photons_global = (long)unused.global.n;
        st->photons_caustic = (long)unused.caustic.n;
        st->emitted_global = unused.emitted_global;
        st->emitted_caustic = unused.emitted_caustic;
        st->maps_traced++;
        ph_release(&unused);
    }
    if (s->sc.opt.render_mode == RM_MONTE_CARLO_FAST || s->sc.opt.render_mode == RM_MONTE_CARLO) {
        /* the window of frames whose maps filter this one's (sec. 3.7),
         * cut at the animation's ends; just this frame without a filter */
        int jj;
        const ph_maps *cur;
        rd_photon_cache *c = ro && ro->cache ? ro->cache : rd_cache_new();
        if (!c) {
            sc_frame_free(fr);
            free(j.acc);
            img_free(out);
            return err_set(e, "out of memory");
        }
        win = calloc(1, sizeof *win);
        if (!win) {
            if (c != (ro ? ro->cache : NULL))
                rd_cache_free(c);
            sc_frame_free(fr);
            free(j.acc);
            img_free(out);
            return err_set(e, "out of memory");
        }
        /* --photons-only traces (and saves) this frame's maps alone: a farm's
         * first step makes every frame's once, the second reads the windows */
        frame_window(s, frame, ro && ro->photons_only, &win->M, &win->K, &win->m, &win->k);
        cache_keep(s, c, frame - win->m, frame + win->k);
        for (jj = -win->m; jj <= win->k; jj++) {
            win->maps[jj + win->m] = maps_of(s, c, frame + jj, ro, st, e);
            if (!win->maps[jj + win->m]) {
                if (!e->failed)
                    err_set(e, "a temporal window of more than %d frames", CACHE_SLOTS);
                free(win);
                if (c != (ro ? ro->cache : NULL))
                    rd_cache_free(c);
                sc_frame_free(fr);
                free(j.acc);
                img_free(out);
                return -1;
            }
        }
        cur = win->maps[win->m];
        st->maps_source = frame;
        for (jj = 0; jj < c->n; jj++)
            if (c->frame[jj] == frame)
                st->maps_source = c->source[jj];
        j.win = win;
        own_cache = c != (ro ? ro->cache : NULL) ? c : NULL;
        st->photons_global = (long)cur->global.n;
        st->photons_caustic = (long)cur->caustic.n;
        st->emitted_global = cur->emitted_global;
        st->emitted_caustic = cur->emitted_caustic;
    }
    j.s = &s->sc;
    j.fr = fr;
    j.w = out->w;
    j.h = s->sc.opt.res_y;
    j.y0 = y0;
    j.ny = ny;
    j.frame = frame;
    j.npasses = passes;
    j.seed = ro ? ro->seed : 1;
    j.ro = ro;
    if (ro && ro->photons_only)
        passes = 0;
    pthread_mutex_init(&j.lock, NULL);
    if (passes > 0 && ro && ro->progress)
        ro->progress(ro->user, 0); /* the maps are made: the passes begin */
    for (j.pass = 0; j.pass < passes; j.pass++) {
        int started = 0;
        j.next_row = j.rows_done = 0;
        for (i = 1; i < n; i++)
            if (pthread_create(&th[i], NULL, worker, &j) == 0)
                started = i;
            else
                break;
        worker(&j); /* this thread works too */
        for (i = 1; i <= started; i++)
            pthread_join(th[i], NULL);
        if (ro && ro->cancel && *ro->cancel)
            break;
        done = j.pass + 1;
        if (ro && ro->on_pass) {
            resolve(&j, out, done);
            if (ro->on_pass(ro->pass_user, out, done, now() - t0))
                break;
        }
        if (ro && ro->time_budget > 0 && now() - t0 >= ro->time_budget)
            break;
    }
    pthread_mutex_destroy(&j.lock);
    if (ro && ro->cancel && *ro->cancel) {
        free(win);
        rd_cache_free(own_cache);
        free(j.acc);
        sc_frame_free(fr);
        img_free(out);
        return err_set(e, "interrupted");
    }
    if (done)
        resolve(&j, out, done);
    free(win);
    rd_cache_free(own_cache);
    free(j.acc);
    sc_frame_free(fr);
    rc.fn = report;
    rc.user = user;
    rc.im = out;
    st->nonfinite = img_check_finite(out, report_pixel, &rc);
    st->passes = done;
    st->rays = j.total.rays;
    st->shadow_rays = j.total.shadow_rays;
    st->tests = j.total.tests;
    st->seconds = now() - t0;
    return 0;
}

struct rd_preview {
    const rd_scene *s;
    pv_context *pv;
    sc_frame *fr;
};

rd_preview *rd_preview_open(const rd_scene *s, err_ctx *e)
{
    rd_preview *p = calloc(1, sizeof *p);
    if (!p) {
        err_set(e, "out of memory");
        return NULL;
    }
    p->s = s;
    p->fr = sc_frame_new(&s->sc);
    if (!p->fr) {
        free(p);
        err_set(e, "out of memory");
        return NULL;
    }
    p->pv = pv_open(&s->sc, s->sc.opt.res_x, s->sc.opt.res_y, e);
    if (!p->pv) {
        sc_frame_free(p->fr);
        free(p);
        return NULL;
    }
    return p;
}

int rd_preview_frame(rd_preview *p, int frame, unsigned char *rgb8, err_ctx *e)
{
    sc_frame_set(&p->s->sc, p->fr, frame);
    return pv_draw(p->pv, &p->s->sc, p->fr, rgb8, e);
}

void rd_preview_close(rd_preview *p)
{
    if (!p)
        return;
    pv_close(p->pv);
    sc_frame_free(p->fr);
    free(p);
}

int rd_compare(const img_rgb *im, const img_rgb *ref, rd_error *out)
{
    size_t i, n;
    double se = 0, rel = 0, lum = 0;
    if (im->w != ref->w || im->h != ref->h)
        return -1;
    n = (size_t)im->w * im->h;
    for (i = 0; i < n; i++) {
        const float *a = im->px + 3 * i, *b = ref->px + 3 * i;
        int c;
        double ya = 0.2126 * a[0] + 0.7152 * a[1] + 0.0722 * a[2];
        double yb = 0.2126 * b[0] + 0.7152 * b[1] + 0.0722 * b[2];
        for (c = 0; c < 3; c++) {
            double d = (double)a[c] - b[c];
            se += d * d;
            rel += d * d / ((double)b[c] * b[c] + 0.01);
        }
        lum += fabs(ya - yb) / (yb + 0.01);
    }
    out->rmse = sqrt(se / (3.0 * n));
    out->relmse = rel / (3.0 * n);
    out->lum_rel = lum / n;
    return 0;
}

void rd_free(rd_scene *s)
{
    if (!s)
        return;
    sc_release(&s->sc);
    free(s);
}

double rd_white(const rd_scene *s, int frame, unsigned long seed)
{
    sc_frame *fr = sc_frame_new(&s->sc);
    double w;
    if (!fr)
        return 0;
    sc_frame_set(&s->sc, fr, frame);
    w = mt_white(&s->sc, fr, seed, frame);
    sc_frame_free(fr);
    return w;
}

void rd_background(const rd_scene *s, int frame, double rgb[3])
{
    (void)frame;
    sc_background(&s->sc, rgb);
}

void rd_frames(const rd_scene *s, int *first, int *last) { tds_frames(s->sc.tds, first, last); }

int rd_photon_frames(const rd_scene *s, int a, int b, int *lo, int *hi)
{
    int M, K, m, k;
    if (s->sc.opt.render_mode != RM_MONTE_CARLO_FAST && s->sc.opt.render_mode != RM_MONTE_CARLO)
        return 0;
    /* the windows of rd_render_frame: f - m(f) and f + k(f) never fall as
     * f grows, so the first frame's window reaches lowest and the last's
     * highest (no walk over a range that may span every int) */
    frame_window(s, a, 0, &M, &K, &m, &k);
    *lo = a - m;
    frame_window(s, b, 0, &M, &K, &m, &k);
    *hi = b + k;
    return 1;
}

int rd_left_out(const rd_scene *s, int i, const char **what, const char **why)
{
    if (i >= 0 && i < s->sc.nleft) {
        *what = s->sc.left[i].what;
        *why = s->sc.left[i].why;
    }
    return s->sc.nleft;
}

/* ---- JSON -------------------------------------------------------------- */

static void js_str(FILE *o, const char *s)
{
    /* names in .3ds files are bytes, mostly Latin-1: escape the rest */
    fputc('"', o);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            fprintf(o, "\\%c", c);
        else if (c < 0x20 || c >= 0x7f)
            fprintf(o, "\\u%04x", c);
        else
            fputc(c, o);
    }
    fputc('"', o);
}

static void js_num(FILE *o, double v)
{
    if (!isfinite(v))
        fputs("null", o);
    else if (v == 0)
        fputs("0", o); /* no "-0" */
    else
        fprintf(o, "%.9g", v);
}

static void js_v3(FILE *o, const double *v)
{
    fputc('[', o);
    js_num(o, v[0]);
    fputc(',', o);
    js_num(o, v[1]);
    fputc(',', o);
    js_num(o, v[2]);
    fputc(']', o);
}

static void js_vec(FILE *o, mx_vec3 v)
{
    double a[3];
    a[0] = v.x;
    a[1] = v.y;
    a[2] = v.z;
    js_v3(o, a);
}

static void js_mat(FILE *o, mx_mat4 m)
{
    int i, j;
    fputc('[', o);
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++) {
            if (i || j)
                fputc(',', o);
            js_num(o, m.m[i][j]);
        }
    fputc(']', o);
}

static const tds_camera *cur_camera(const rd_scene *s)
{
    return s->sc.camera == TDS_NONE ? &s->sc.default_camera : &s->sc.tds->cameras[s->sc.camera];
}

/* frames whose light state equals the frame before theirs, so that they
 * reuse an earlier frame's maps (not those that start a block of
 * RD_LIGHT_RUN_BLOCK, which trace their own), among the first *scanned
 * frames after the first: at most STILL_SCAN, so that --info on a
 * segment of two billion frames stays quick */
#define STILL_SCAN 10000
static int still_frames(const rd_scene *s, long long *scanned, long long *total)
{
    int first, last, f, n = 0;
    long long i;
    sc_frame *a = sc_frame_new(&s->sc), *b = sc_frame_new(&s->sc), *t;
    if (!a || !b) {
        sc_frame_free(a);
        sc_frame_free(b);
        return -1;
    }
    tds_frames(s->sc.tds, &first, &last);
    *total = (long long)last - first;
    *scanned = *total < STILL_SCAN ? *total : STILL_SCAN;
    sc_frame_set(&s->sc, a, first);
    for (i = 1; i <= *scanned; i++) {
        f = (int)(first + i);
        sc_frame_set(&s->sc, b, f);
        n += run_floor(first, f) != f && sc_frame_same_light(&s->sc, a, b);
        t = a;
        a = b;
        b = t;
    }
    sc_frame_free(a);
    sc_frame_free(b);
    return n;
}

int rd_info_json(const rd_scene *s, FILE *o, int with_eval, int first, int last, err_ctx *e)
{
    const tds_file *f = s->sc.tds;
    int i, fr, ff, fl;
    long long fl64;
    tds_frames(f, &ff, &fl);
    fprintf(o, "{\"file\":");
    js_str(o, f->path);
    fprintf(o, ",\n\"frames\":[%d,%d],\n\"keyframer\":%s,\n\"current_frame\":", ff, fl,
            f->has_keyframer ? "true" : "false");
    js_num(o, f->has_current_frame ? f->current_frame : 0);
    fprintf(o, ",\n\"render_mode\":\"%s\",\n\"objects\":[", cfg_enum_name("render_mode",
                                                                         s->sc.opt.render_mode));
    for (i = 0; i < f->nmeshes; i++) {
        const tds_mesh *m = &f->meshes[i];
        char *seen = calloc((size_t)s->sc.nmats, 1);
        uint32_t fi;
        int k, firstm = 1;
        if (!seen)
            return err_set(e, "out of memory");
        fprintf(o, "%s\n {\"name\":", i ? "," : "");
        js_str(o, m->name);
        fprintf(o, ",\"vertices\":%u,\"faces\":%u,\"texture_coordinates\":%u,\"hidden\":%s,"
                   "\"materials\":[",
                m->nverts, m->nfaces, m->uv ? m->nverts : 0, m->hidden ? "true" : "false");
        for (fi = 0; fi < m->nfaces; fi++) {
            int mi = m->faces[fi].material;
            seen[mi == TDS_NONE ? s->sc.nmats - 1 : mi] = 1;
        }
        for (k = 0; k < s->sc.nmats; k++)
            if (seen[k]) {
                if (!firstm)
                    fputc(',', o);
                js_str(o, s->sc.mats[k].name);
                firstm = 0;
            }
        free(seen);
        fprintf(o, "],\"local_matrix\":");
        js_mat(o, m->local);
        fputc('}', o);
    }
    fprintf(o, "],\n\"cameras\":[");
    for (i = 0; i < f->ncameras; i++) {
        const tds_camera *c = &f->cameras[i];
        fprintf(o, "%s\n {\"name\":", i ? "," : "");
        js_str(o, c->name);
        fprintf(o, ",\"position\":");
        js_vec(o, c->position);
        fprintf(o, ",\"target\":");
        js_vec(o, c->target);
        fprintf(o, ",\"roll\":");
        js_num(o, c->roll);
        fprintf(o, ",\"lens\":");
        js_num(o, c->lens);
        fprintf(o, ",\"fov\":");
        js_num(o, 2400.0 / c->lens);
        fprintf(o, ",\"near\":");
        js_num(o, c->near_range);
        fprintf(o, ",\"far\":");
        js_num(o, c->far_range);
        fprintf(o, ",\"selected\":%s}", s->sc.camera == i ? "true" : "false");
    }
    fprintf(o, "],\n\"lights\":[");
    for (i = 0; i < f->nlights; i++) {
        const tds_light *l = &f->lights[i];
        double phi[3];
        int c;
        for (c = 0; c < 3; c++)
            phi[c] = l->color[c] * l->multiplier * s->sc.opt.light_power;
        fprintf(o, "%s\n {\"name\":", i ? "," : "");
        js_str(o, l->name);
        fprintf(o, ",\"type\":\"%s\",\"position\":", l->spot ? "spot" : "omni");
        js_vec(o, l->position);
        fprintf(o, ",\"color\":");
        js_v3(o, l->color);
        fprintf(o, ",\"multiplier\":");
        js_num(o, l->multiplier);
        fprintf(o, ",\"power\":");
        js_v3(o, phi);
        fprintf(o, ",\"off\":%s", l->off ? "true" : "false");
        if (l->spot) {
            fprintf(o, ",\"target\":");
            js_vec(o, l->target);
            fprintf(o, ",\"hotspot\":");
            js_num(o, l->hotspot);
            fprintf(o, ",\"falloff\":");
            js_num(o, l->falloff);
        }
        fputc('}', o);
    }
    /* the lights a file without lights gets (default_light), and the
     * environment, as the renderer will use them */
    fprintf(o, "],\n\"default_lights\":[");
    for (i = 0, fr = 0; i < s->sc.nlights; i++) {
        const sc_light *l = &s->sc.lights[i];
        static const char *const kind[] = {"", "camera", "key", "fill"};
        if (l->node_light != TDS_NONE)
            continue;
        fprintf(o, "%s\n {\"kind\":\"%s\"", fr++ ? "," : "", kind[l->rig]);
        if (l->rig != SC_RIG_CAMERA) {
            fprintf(o, ",\"position\":");
            js_vec(o, l->pos);
        }
        fprintf(o, ",\"power\":");
        js_v3(o, l->power);
        fputc('}', o);
    }
    fprintf(o, "],\n\"environment\":");
    {
        double env[3] = {0, 0, 0}, bg[3];
        if (s->sc.has_env)
            memcpy(env, s->sc.env, sizeof env);
        js_v3(o, env);
        sc_background(&s->sc, bg);
        fprintf(o, ",\n\"background\":");
        js_v3(o, bg);
    }
    fprintf(o, ",\n\"area_lights\":[");
    {
        int n = 0;
        for (i = 0; i < s->sc.nmats; i++)
            if (s->sc.mats[i].is_light) {
                fprintf(o, "%s\n {\"material\":", n++ ? "," : "");
                js_str(o, s->sc.mats[i].name);
                fprintf(o, ",\"exitance\":");
                js_v3(o, s->sc.mats[i].emit);
                fputc('}', o);
            }
    }
    fprintf(o, "],\n\"materials\":[");
    for (i = 0; i < f->nmaterials; i++) {
        const tds_material *t = &f->materials[i];
        const sc_material *m = &s->sc.mats[i];
        fprintf(o, "%s\n {\"name\":", i ? "," : "");
        js_str(o, t->name);
        fprintf(o, ",\"ambient\":");
        js_v3(o, t->ambient);
        fprintf(o, ",\"diffuse\":");
        js_v3(o, t->diffuse);
        fprintf(o, ",\"specular\":");
        js_v3(o, t->specular);
        fprintf(o, ",\"shininess\":");
        js_num(o, t->shininess);
        fprintf(o, ",\"shin_strength\":");
        js_num(o, t->shin_strength);
        fprintf(o, ",\"transparency\":");
        js_num(o, t->transparency);
        fprintf(o, ",\"self_illum\":");
        js_num(o, t->self_illum);
        fprintf(o, ",\"two_sided\":%s,\"texture\":", t->two_sided ? "true" : "false");
        if (t->tex1.present && t->tex1.file[0]) {
            fprintf(o, "{\"file\":");
            js_str(o, t->tex1.file);
            fprintf(o, ",\"found\":%s,\"amount\":", m->texture[0] ? "true" : "false");
            js_num(o, t->tex1.amount);
            fprintf(o, ",\"tiling\":%u,\"u_scale\":", t->tex1.tiling);
            js_num(o, t->tex1.u_scale);
            fprintf(o, ",\"v_scale\":");
            js_num(o, t->tex1.v_scale);
            fprintf(o, ",\"u_offset\":");
            js_num(o, t->tex1.u_offset);
            fprintf(o, ",\"v_offset\":");
            js_num(o, t->tex1.v_offset);
            fprintf(o, ",\"rotation\":");
            js_num(o, t->tex1.rotation);
            fputc('}', o);
        } else {
            fputs("null", o);
        }
        fprintf(o, ",\"reflection\":");
        js_num(o, t->refl.present ? t->refl.amount : 0);
        fprintf(o, ",\"kd\":");
        js_v3(o, m->kd);
        fprintf(o, ",\"ks\":");
        js_v3(o, m->ks);
        fprintf(o, ",\"kt\":");
        js_v3(o, m->kt);
        fprintf(o, ",\"kr\":");
        js_v3(o, m->kr);
        fprintf(o, ",\"ri\":");
        js_num(o, m->ri);
        fprintf(o, ",\"ns\":");
        js_num(o, m->ns);
        fputc('}', o);
    }
    fprintf(o, "],\n\"options\":{");
    {
        int nopt, k;
        const cfg_info *t = cfg_table(&nopt);
        for (k = 0; k < nopt; k++) {
            char v[96];
            cfg_format(&s->sc.opt, k, v, sizeof v);
            fprintf(o, "%s\"%s\":", k ? "," : "", t[k].name);
            if (t[k].type == CFG_ENUM)
                js_str(o, v);
            else if (!strcmp(v, "none"))
                fputs("null", o);
            else if (t[k].type == CFG_VEC3)
                js_v3(o, (const double *)((const char *)&s->sc.opt + t[k].offset));
            else
                fputs(v, o);
        }
    }
    fprintf(o, "},\n\"left_out\":[");
    for (i = 0; i < s->sc.nleft; i++) {
        fprintf(o, "%s\n {\"what\":", i ? "," : "");
        js_str(o, s->sc.left[i].what);
        fprintf(o, ",\"why\":");
        js_str(o, s->sc.left[i].why);
        fputc('}', o);
    }
    if (s->sc.leave_out &&
        (s->sc.opt.render_mode == RM_MONTE_CARLO_FAST || s->sc.opt.render_mode == RM_MONTE_CARLO)) {
        long long scanned, total;
        int n = still_frames(s, &scanned, &total);
        if (n < 0)
            return err_set(e, "out of memory");
        if (n > 0) {
            char why[300], part[120] = "";
            if (scanned < total)
                snprintf(part, sizeof part, " (the first %lld after the first frame were "
                         "examined, of %lld)", scanned, total);
            snprintf(why, sizeof why, "nothing that affects light moves into %d of the frames%s: "
                     "each reuses the maps of the frame where its still run starts", n, part);
            fprintf(o, "%s\n {\"what\":\"photon-map tracing\",\"why\":", i ? "," : "");
            js_str(o, why);
            fputc('}', o);
        }
    }
    fputc(']', o);
    if (with_eval) {
        tds_pose *p = tds_pose_new(f);
        if (!p)
            return err_set(e, "out of memory");
        fprintf(o, ",\n\"frames_eval\":[");
        for (fl64 = first; fl64 <= last; fl64++) { /* long long: last may be INT_MAX */
            fr = (int)fl64;
            const tds_camera *cam = cur_camera(s);
            tds_camera_state cs;
            tds_eval(f, fr, p);
            if (p->overflows)
                err_warn(e, "%s: frame %d: %d node transforms overflow (scales too large); "
                         "those nodes follow their parents only", f->path, fr, p->overflows);
            fprintf(o, "%s\n {\"frame\":%d,\"objects\":{", fr > first ? "," : "", fr);
            for (i = 0; i < f->nmeshes; i++) {
                fprintf(o, "%s\n  ", i ? "," : "");
                js_str(o, f->meshes[i].name);
                fputc(':', o);
                js_mat(o, p->file_to_world[i]);
            }
            /* instance nodes: further copies of a mesh */
            for (i = 0; i < f->nnodes; i++) {
                const tds_node *nd = &f->nodes[i];
                char key[2 * TDS_NAME_MAX + 2];
                mx_mat4 inv;
                if (nd->type != TDS_NODE_OBJECT || nd->mesh == TDS_NONE || nd->primary)
                    continue;
                snprintf(key, sizeof key, "%s.%s", nd->name, nd->instance);
                mx_inverse(f->meshes[nd->mesh].local, &inv);
                fprintf(o, ",\n  ");
                js_str(o, key);
                fputc(':', o);
                js_mat(o, mx_mul(p->node_object[i], inv));
            }
            fprintf(o, "},\"objects_bbox\":{");
            for (i = 0; i < f->nmeshes; i++) {
                const tds_mesh *m = &f->meshes[i];
                double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
                uint32_t v;
                for (v = 0; v < m->nverts; v++) {
                    mx_vec3 w = mx_point(p->file_to_world[i],
                                         mx_v3(m->verts[v][0], m->verts[v][1], m->verts[v][2]));
                    double a[3];
                    int c;
                    a[0] = w.x;
                    a[1] = w.y;
                    a[2] = w.z;
                    for (c = 0; c < 3; c++) {
                        if (v == 0 || a[c] < lo[c])
                            lo[c] = a[c];
                        if (v == 0 || a[c] > hi[c])
                            hi[c] = a[c];
                    }
                }
                fprintf(o, "%s\n  ", i ? "," : "");
                js_str(o, m->name);
                fputs(":[", o);
                js_v3(o, lo);
                fputc(',', o);
                js_v3(o, hi);
                fputc(']', o);
            }
            sc_camera_state(&s->sc, p, &cs);
            fprintf(o, "},\n  \"camera\":{\"name\":");
            js_str(o, cam->name);
            fprintf(o, ",\"position\":");
            js_vec(o, cs.position);
            fprintf(o, ",\"target\":");
            js_vec(o, cs.target);
            fprintf(o, ",\"fov\":");
            js_num(o, cs.fov);
            fprintf(o, ",\"roll\":");
            js_num(o, cs.roll);
            fprintf(o, "}}");
        }
        fputc(']', o);
        tds_pose_free(p);
    }
    fprintf(o, "}\n");
    return 0;
}

/* ---- queries for the driver ---------------------------------------------- */

int rd_threads(int requested)
{
    long n = requested > 0 ? requested : sysconf(_SC_NPROCESSORS_ONLN);
    if (n < 1)
        n = 1;
    return n > RD_THREADS_MAX ? RD_THREADS_MAX : (int)n;
}

const char *rd_camera_name(const rd_scene *s)
{
    return s->sc.camera == TDS_NONE ? NULL : s->sc.tds->cameras[s->sc.camera].name;
}
