/* The frame scheduler (render.h's render_frame): the keyframer's pose, the
 * photon window when the integrator needs maps, then passes of rows over
 * threads, each pixel's samples by the integrator's radiance function.  It
 * never knows which integrator it drives (integrator.h). */
#include "render_scene.h"
#include "clk.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "mc.h"
#include "meter.h"

typedef struct {
    integrator_ctx x; /* scene, frame, parameters, photon window */
    const integrator *ig;
    int pixel_samples;
    int w, h;    /* the full frame */
    double tx;   /* tan(fov / 2): the camera's constant for the frame */
    int y0, ny;  /* the rows rendered: y0 .. y0 + ny - 1 */
    double *acc; /* radiance summed over the passes so far, ny rows */
    int frame, pass, npasses;
    unsigned long seed;
    pthread_mutex_t lock;
    int next_row, rows_done;
    surface_counters total;
    const render_options *ro;
} job;

static mx_vec3 camera_ray(const scene_camera *cam, double tx, int w, int h, double x, double y)
{
    /* the horizontal field of view spans the image's width (tx: the tangent
     * of its half, once per frame); rows run from the top (the up vector's
     * side) down */
    double ndx = (2 * x / w - 1) * tx, ndy = (1 - 2 * y / h) * tx * h / w;
    return mx_add(cam->forward, mx_add(mx_scale3(cam->right, ndx), mx_scale3(cam->up, ndy)));
}

/* pixel (x, y) for this pass: the average radiance over its area
 * (conventions: a box filter).  An integrator of paths: one path per pass
 * through a point of the pixel, the sampler's dimension 0 (a uniform one,
 * or the pixel's Sobol point number `pass`).  The others: `pixel_samples`
 * stratified samples in one pass (one: the pixel's centre).  Each (frame,
 * pixel, pass) has its own random stream. */
static void render_pixel(const job *j, int x, int y, surface_counters *c)
{
    const scene_camera *cam = &j->x.sf.fr->cam;
    sampler smp;
    double sum[3] = {0, 0, 0}, L[3];
    int k, q, n;
    sampler_start(&smp, j->ig->paths ? j->x.p->pt.sampler : SAMPLER_INDEPENDENT, j->seed,
                  (uint64_t)(int64_t)j->frame, (uint64_t)y * j->w + x, (uint64_t)j->pass);
    if (j->ig->paths) {
        double px, py;
        sampler_2d(&smp, 0, &px, &py);
        j->ig->radiance(&j->x, cam->position, camera_ray(cam, j->tx, j->w, j->h, x + px, y + py),
                        sum, c, &smp);
        n = 1;
    } else {
        /* the anti-aliasing jitter is the same in every frame (its stream
         * takes no frame: 2^40 is none), so that still edges do not shimmer
         * over an animation; the rest of the sample is the frame's own */
        rng_state rj = rng_seed(j->seed, 1ull << 40, (uint64_t)y * j->w + x, (uint64_t)j->pass);
        n = j->pixel_samples;
        for (k = 0; k < n && !surface_cancelled(&j->x.sf); k++) {
            double px = 0.5, py = 0.5;
            if (n > 1) {
                double j1 = rng_uniform(&rj), j2 = rng_uniform(&rj);
                mc_stratum(k, n, j1, j2, &px, &py);
            }
            j->ig->radiance(&j->x, cam->position,
                            camera_ray(cam, j->tx, j->w, j->h, x + px, y + py), L, c, &smp);
            for (q = 0; q < 3; q++)
                sum[q] += L[q];
        }
    }
    for (q = 0; q < 3; q++)
        j->acc[((size_t)(y - j->y0) * j->w + x) * 3 + q] += sum[q] / n;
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
                dir[a] = camera_ray(cam, tx, w, h, px + u, py + v);
            }
            pt_pilot_pixel(x, p, cam->position, dir, &smp, &pl, &c);
        }
    *cnt = c;
    return pt_pilot_split(&pl);
}

static int cancelled(const render_options *ro)
{
    return ro && ro->cancel && *ro->cancel;
}

static void *worker(void *arg)
{
    job *j = arg;
    surface_counters c;
    memset(&c, 0, sizeof c);
    for (;;) {
        int y, x;
        if (cancelled(j->ro))
            break;
        pthread_mutex_lock(&j->lock);
        y = j->next_row++;
        pthread_mutex_unlock(&j->lock);
        if (y >= j->ny)
            break;
        for (x = 0; x < j->w && !cancelled(j->ro); x++)
            render_pixel(j, x, j->y0 + y, &c);
        pthread_mutex_lock(&j->lock);
        j->rows_done++;
        if (j->ro && j->ro->progress)
            j->ro->progress(j->ro->user, (j->pass + (double)j->rows_done / j->ny) / j->npasses);
        pthread_mutex_unlock(&j->lock);
    }
    pthread_mutex_lock(&j->lock);
    j->total.rays += c.rays;
    j->total.shadow_rays += c.shadow_rays;
    j->total.tests += c.tests;
    j->total.tree_cuts += c.tree_cuts;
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

/* the mean of the passes so far, as the image */
static void resolve(const job *j, img_rgb *out, int passes)
{
    size_t i, n = (size_t)j->w * j->ny * 3;
    for (i = 0; i < n; i++)
        out->px[i] = (float)(j->acc[i] / passes);
}

void render_window(const render_scene *s, int f, int own_only, int *M, int *K, int *m, int *k)
{
    long long back, fwd; /* in long long: f may be any int, the segment INT_MIN..INT_MAX */
    *M = own_only ? 0 : s->par.photon.tf.M;
    *K = own_only ? 0 : s->par.photon.tf.K;
    back = (long long)f - s->sc.first_frame;
    fwd = (long long)s->sc.last_frame - f;
    *m = back >= *M ? *M : back > 0 ? (int)back : 0;
    *k = fwd >= *K ? *K : fwd > 0 ? (int)fwd : 0;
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

/* --no-leave-out with an integrator that reads no photon maps: the maps
 * built all the same, so that what leaving them out saves can be measured */
static int unused_maps(const render_scene *s, const scene_frame *fr, int frame,
                       const render_options *ro, render_frame_stats *st, err_ctx *e)
{
    photon_maps unused;
    if (photon_build(&s->sc, fr, &s->par.photon, ro ? ro->seed : 1, frame, ro ? ro->cancel : NULL,
                     &unused, e))
        return -1;
    st->photon_seconds += unused.seconds;
    st->photons_global = (long)unused.global.n;
    st->photons_caustic = (long)unused.caustic.n;
    st->emitted_global = unused.emitted_global;
    st->emitted_caustic = unused.emitted_caustic;
    st->maps_traced++;
    photon_release(&unused);
    return 0;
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
        j->next_row = j->rows_done = 0;
        for (i = 1; i < n; i++)
            if (pthread_create(&th[i], NULL, worker, j) == 0)
                started = i;
            else
                break;
        worker(j); /* this thread works too */
        for (i = 1; i <= started; i++)
            pthread_join(th[i], NULL);
        if (cancelled(ro))
            break;
        done = j->pass + 1;
        if (ro && ro->on_pass) {
            resolve(j, out, done);
            if (ro->on_pass(ro->pass_user, out, done, clk_now() - t0))
                break;
        }
        if (ro && ro->time_budget > 0 && clk_now() - t0 >= ro->time_budget)
            break;
    }
    pthread_mutex_destroy(&j->lock);
    return done;
}

int render_frame(const render_scene *s, int frame, const render_options *ro, img_rgb *out,
                 render_frame_stats *st,
                 void (*report)(void *user, int x, int y, const float *px), void *user,
                 err_ctx *e)
{
    job j;
    integrator_params par;
    /* the pilot's and the meter's rays count among the frame's */
    surface_counters pilot = {0, 0, 0, 0}, meter = {0, 0, 0, 0};
    scene_frame *fr = NULL;
    photon_window *win = NULL;
    render_cache *own_cache = NULL;
    int done, y0 = 0, ny = s->res_y;
    double t0 = clk_now();
    report_ctx rc;
    memset(st, 0, sizeof *st);
    memset(&j, 0, sizeof j);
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
    fr = scene_frame_new(&s->sc);
    j.acc = calloc((size_t)out->w * out->h * 3, sizeof *j.acc); /* out->h = ny */
    if (!fr || !j.acc) {
        err_record(e, "out of memory");
        goto fail;
    }
    scene_frame_set(&s->sc, fr, frame);
    pose_warnings(s, fr, frame, e);
    j.x.sf.s = &s->sc;
    j.x.sf.fr = fr;
    j.x.sf.p = &s->par.surface;
    j.x.sf.cancel = ro ? ro->cancel : NULL;
    /* the meter's reading (render_white) in this frame, not one of its own */
    st->white = meter_white(&j.x.sf, s->res_x, s->res_y, ro ? ro->seed : 1, frame, &meter);
    if (!s->leave_out && !s->ig->photon_maps && unused_maps(s, fr, frame, ro, st, e))
        goto fail;
    if (s->ig->photon_maps) {
        /* the window of frames whose maps filter this one's (sec. 3.7),
         * cut at the animation's ends; just this frame without a filter */
        render_cache *c = ro && ro->cache ? ro->cache : (own_cache = render_cache_new());
        win = calloc(1, sizeof *win);
        if (!c || !win) {
            err_record(e, "out of memory");
            goto fail;
        }
        if (render_cache_window(s, c, frame, fr, ro, win, st, e))
            goto fail;
    }
    par = s->par;
    if (s->ig->paths && par.pt.split == 0 && !(ro && ro->photons_only))
        par.pt.split = pilot_split(&j.x.sf, &par.pt, &fr->cam, s->res_x, s->res_y,
                                   ro ? ro->seed : 1, frame, render_passes(s), &pilot);
    st->split = !s->ig->paths ? 0 : par.pt.split > 0 ? par.pt.split : 1;
    j.x.p = &par;
    j.x.win = win;
    j.ig = s->ig;
    j.pixel_samples = s->pixel_samples;
    j.w = out->w;
    j.h = s->res_y;
    j.tx = tan(0.5 * fr->cam.fov * MX_PI / 180.0);
    j.y0 = y0;
    j.ny = ny;
    j.frame = frame;
    j.npasses = render_passes(s);
    j.seed = ro ? ro->seed : 1;
    j.ro = ro;
    done = run_passes(&j, ro && ro->photons_only ? 0 : j.npasses, t0, out);
    if (cancelled(ro)) {
        err_record(e, "interrupted");
        goto fail;
    }
    if (done)
        resolve(&j, out, done);
    free(win);
    render_cache_free(own_cache);
    free(j.acc);
    scene_frame_free(fr);
    rc.fn = report;
    rc.user = user;
    rc.im = out;
    st->nonfinite = img_check_finite(out, report_pixel, &rc);
    st->passes = done;
    st->samples = s->ig->paths ? done : done * s->pixel_samples;
    st->rays = j.total.rays + pilot.rays + meter.rays;
    st->shadow_rays = j.total.shadow_rays + pilot.shadow_rays + meter.shadow_rays;
    st->tests = j.total.tests + pilot.tests + meter.tests;
    if (j.total.tree_cuts)
        err_warn(e,
                 "frame %d: ray trees of more than %d rays (recursion %d, ray_weight_cutoff "
                 "%g): %ld of their branches cut, the lighter ones first",
                 frame, SURFACE_TREE_RAYS, s->par.surface.recursion, s->par.surface.cutoff,
                 j.total.tree_cuts);
    st->seconds = clk_now() - t0;
    return 0;
fail:
    free(win);
    render_cache_free(own_cache);
    free(j.acc);
    scene_frame_free(fr);
    img_free(out);
    return -1;
}
