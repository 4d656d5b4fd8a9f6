/* The library's entry (render.h): loading a scene for an integrator, the
 * leave-out analysis, the preview, and the small queries a driver makes.
 * The frame scheduler is render_frame.c, the photon-map cache
 * render_cache.c, --info render_info.c, --join render_join.c. */
#include "render_scene.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "meter.h"
#include "preview.h"

/* the share of smooth pixels (pilot_choice.smooth) from which adaptive
 * anti-aliasing pays */
#define AUTO_SMOOTH 0.8

static void add_left(render_scene *s, const char *what, const char *why)
{
    if (s->nleft < RENDER_LEFT_MAX) {
        s->left[s->nleft].what = what;
        snprintf(s->left[s->nleft].why, sizeof s->left[s->nleft].why, "%s", why);
        s->nleft++;
    }
}

/* the leave-out analysis: what this scene and integrator let the renderer
 * skip, and why */
static void analyse(render_scene *r)
{
    const scene_scene *s = &r->sc;
    const integrator *ig = r->ig;
    char gatherers[200], why[sizeof r->left[0].why];
    int i, specular = 0, lights = 0, point = 0, diffuse = 0;
    for (i = 0; i < s->nmats; i++) {
        const scene_material *m = &s->mats[i];
        int c;
        if (!m->used)
            continue;
        diffuse |= m->kd[0] > 0 || m->kd[1] > 0 || m->kd[2] > 0 || tex_loaded(&m->tex);
        for (c = 0; c < 3; c++)
            if (m->ks[c] > 0 || m->kr[c] > 0 || m->kt[c] > 0)
                specular = 1;
        if (m->is_light)
            lights = 1;
    }
    for (i = 0; i < s->nlights; i++) /* the omni and spot lights that are on, or the default */
        if (s->lights[i].on)
            point = 1;
    if (!ig->photon_maps) {
        add_left(r, "global photon map", ig->no_maps);
        add_left(r, "caustic photon map", ig->no_maps);
    } else if (!diffuse) {
        add_left(r, "global photon map", "no surface is diffuse: photons are kept nowhere");
        add_left(r, "caustic photon map", "no surface is diffuse: photons are kept nowhere");
    } else if (!specular) {
        add_left(r, "caustic photon map",
                 "no surface the lights can reach is specular, mirroring or transparent");
    }
    integrator_names(integrator_gathers, gatherers, sizeof gatherers);
    snprintf(why, sizeof why, "only %s gathers", gatherers);
    if (!ig->gathers)
        add_left(r, "final gathering", why);
    if (!lights)
        add_left(r, "area-light sampling", "no 'lom' line names a material that a face uses");
    if (!point)
        add_left(r, "point-light shadow rays", "the scene has no omni or spot light that is on");
    for (i = 0; i < s->nmats; i++)
        if (s->mats[i].texture_name[0] && !s->mats[i].used) {
            add_left(r, "texture decoding", "some textured materials are used by no face");
            break;
        }
    /* the two-level structures keep each object's tree over the animation;
     * the world BVH8 (scene_scene.world) is rebuilt in every frame where
     * something moved, so nothing of it is left out */
    if (s->last_frame > s->first_frame && s->nobjs > 0 && !s->world)
        add_left(r, s->set.accel == ACCEL_KDTREE ? "kd-tree rebuilds" : "BVH8 rebuilds",
                 "objects move rigidly: each mesh's tree is built "
                 "once in object space and rays are carried into it (eq. 1.3)");
    if (ig->gathers)
        add_left(r, "final gathering the camera cannot see",
                 "gathering starts only at diffuse points that camera rays reach through "
                 "mirrors and glass");
}

/* RM_AUTO: the pilot's choice (pilot.h) as the options and parameters
 * of the mode it picks, into *eff and s; --no-leave-out: every part, in
 * RM_MONTE_CARLO_FAST */
static int choose_auto(render_scene *s, const cfg_options *opt, const render_load_options *lo,
                       cfg_options *eff, err_ctx *e)
{
    pilot_choice *c = &s->pilot;
    *eff = *opt;
    s->is_auto = 1;
    if (lo && lo->no_leave_out) {
        memset(c, 0, sizeof *c);
        c->mode = RM_MONTE_CARLO_FAST;
        c->global = c->caustic = c->aa = 1;
    } else if (pilot_choose(&s->sc, opt, lo ? lo->target_error : 0,
                            render_threads(lo ? lo->threads : 0), lo ? lo->cancel : NULL, c, e))
        return -1;
    eff->render_mode = c->mode;
    if (!c->aa)
        eff->pixel_samples = 1;
    if (c->mode == RM_MONTE_CARLO_FAST) { /* the map left out traces no photon */
        if (!c->global)
            eff->max_photon_count = 0;
        if (!c->caustic)
            eff->max_caustic_photon_count = 0;
    }
    return 0;
}

int render_load(const char *path, const cfg_options *opt, const render_load_options *lo,
                render_scene **out, err_ctx *e)
{
    render_scene *s = calloc(1, sizeof *s);
    int no_leave_out = lo ? lo->no_leave_out : 0;
    cfg_options eff = *opt;
    *out = NULL;
    if (!s)
        return err_set(e, "%s: out of memory", path);
    s->ig = eff.render_mode == RM_AUTO ? NULL : integrator_get(&eff);
    if (!s->ig && eff.render_mode != RM_AUTO) { /* options not made by cfg_set */
        free(s);
        return err_set(e, "%s %d is no mode (./r --list-modes)", CFG_MODE, opt->render_mode);
    }
    if (scene_build(&s->sc, path, opt, lo ? lo->camera : NULL, no_leave_out, e)) {
        free(s);
        return -1;
    }
    if (eff.render_mode == RM_AUTO) {
        if (choose_auto(s, opt, lo, &eff, e)) {
            pilot_free(&s->pilot);
            scene_release(&s->sc);
            free(s);
            return -1;
        }
        s->ig = integrator_get(&eff);
    }
    s->leave_out = !no_leave_out;
    integrator_params_init(s->ig, &eff, s->leave_out, &s->par);
    if (s->is_auto) {
        if (s->pilot.nlight_off)
            s->par.surface.light_off = s->pilot.light_off;
        if (!s->pilot.global)
            s->par.photon.parts &= ~PHOTON_PART_GLOBAL;
        if (!s->pilot.caustic)
            s->par.photon.parts &= ~PHOTON_PART_CAUSTIC;
    }
    s->res_x = eff.res_x;
    s->res_y = eff.res_y;
    s->pixel_samples = eff.pixel_samples;
    s->path_samples = opt->path_samples;
    s->passes = opt->passes;
    s->adaptive = opt->adaptive_sampling;
    /* adaptive anti-aliasing's sweep of centres costs a sample a pixel:
     * only in RM_DIRECT_LIGHT (in the photon modes a centre costs a
     * photon-map sample and their estimates' noise sets most pixels apart:
     * the boxes took 1.3 times uniform's time for its error), and where the
     * pilot finds at least AUTO_SMOOTH of the pixels smooth (test1.3ds at
     * 0.55 took 1.2 times uniform's time for its error,
     * cube_with_specular_texture 1.05 at 0.76, cube_with_diffuse_texture
     * 0.8 at 0.97) */
    s->adaptive_aa = s->is_auto && s->pilot.aa && s->ig->mode == RM_DIRECT_LIGHT &&
                     opt->adaptive_sampling && s->pixel_samples > 2 && !no_leave_out &&
                     s->pilot.smooth >= AUTO_SMOOTH;
    s->opt = *opt;
    if (render_digest_init(s, path, opt, lo, e)) {
        render_free(s);
        return -1;
    }
    if (s->leave_out)
        analyse(s);
    *out = s;
    return 0;
}
void render_base_name(const char *path, char *out, size_t n)
{
    scene_base_name(path, out, n);
}

int render_frame_file(char *out, size_t n, const char *dir, const char *stem, int f,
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

int render_sibling(const char *path, const char *ext, char *out, size_t n)
{
    return scene_sibling(path, ext, out, n);
}

int render_can_render(const render_scene *s, err_ctx *e)
{
    (void)s;
    (void)e;
    return 0; /* every mode of the thesis, and the path tracer */
}

int render_passes(const render_scene *s)
{
    return s->ig->paths ? s->path_samples : s->passes;
}

void render_method_of(const render_scene *s, render_method *out)
{
    out->name = s->ig->name;
    out->photon_maps = s->ig->photon_maps;
    out->paths = s->ig->paths;
    out->pixel_samples = s->pixel_samples;
    out->max_global = s->par.photon.max_global;
    out->max_caustic = s->par.photon.max_caustic;
    out->coherent = s->par.photon.coherent;
}

void render_idle_options(const render_scene *s, err_ctx *e)
{
    integrator_idle_options(s->ig, &s->opt, e);
}

struct render_preview {
    const render_scene *s;
    preview_context *pv;
    scene_frame *fr;
};

render_preview *render_preview_open(const render_scene *s, err_ctx *e)
{
    render_preview *p = calloc(1, sizeof *p);
    if (!p) {
        err_record(e, "out of memory");
        return NULL;
    }
    p->s = s;
    p->fr = scene_frame_new_pose(&s->sc);
    if (!p->fr) {
        err_record(e, "out of memory");
        goto fail;
    }
    p->pv = preview_open(&s->sc, s->res_x, s->res_y, e);
    if (!p->pv)
        goto fail;
    return p;
fail:
    scene_frame_free(p->fr);
    free(p);
    return NULL;
}

int render_preview_frame(render_preview *p, int frame, unsigned char *rgb8, err_ctx *e)
{
    scene_frame_set(&p->s->sc, p->fr, frame);
    return preview_draw(p->pv, &p->s->sc, p->fr, rgb8, e);
}

void render_preview_close(render_preview *p)
{
    if (!p)
        return;
    preview_close(p->pv);
    scene_frame_free(p->fr);
    free(p);
}

int render_compare(const img_rgb *im, const img_rgb *ref, render_error *out)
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

void render_free(render_scene *s)
{
    if (!s)
        return;
    pilot_free(&s->pilot);
    scene_release(&s->sc);
    free(s);
}

double render_white(const render_scene *s, int frame, unsigned long seed)
{
    scene_frame *fr = scene_frame_new(&s->sc);
    surface_ctx x;
    surface_counters c = {0, 0, 0, 0};
    double w;
    if (!fr)
        return 0;
    scene_frame_set(&s->sc, fr, frame);
    x.s = &s->sc;
    x.fr = fr;
    x.p = &s->par.surface;
    x.cancel = NULL;
    w = meter_white(&x, s->res_x, s->res_y, METER_GRID, seed, frame, &c, NULL);
    scene_frame_free(fr);
    return w;
}

void render_background(const render_scene *s, int frame, double rgb[3])
{
    (void)frame;
    scene_background(&s->sc, rgb);
}

void render_frames(const render_scene *s, int *first, int *last)
{
    *first = s->sc.first_frame;
    *last = s->sc.last_frame;
}

int render_photon_frames(const render_scene *s, int a, int b, int *lo, int *hi)
{
    int M, K, m, k;
    if (!s->ig->photon_maps)
        return 0;
    /* the windows of render_frame: f - m(f) and f + k(f) never fall as
     * f grows, so the first frame's window reaches lowest and the last's
     * highest (no walk over a range that may span every int) */
    render_window(s, a, 0, &M, &K, &m, &k);
    *lo = a - m;
    render_window(s, b, 0, &M, &K, &m, &k);
    *hi = b + k;
    return 1;
}

int render_left_out(const render_scene *s, int i, const char **what, const char **why)
{
    if (i >= 0 && i < s->nleft) {
        *what = s->left[i].what;
        *why = s->left[i].why;
    }
    return s->nleft;
}

int render_threads(int requested)
{
    long n = requested > 0 ? requested : sysconf(_SC_NPROCESSORS_ONLN);
    if (n < 1)
        n = 1;
    return n > RENDER_THREADS_MAX ? RENDER_THREADS_MAX : (int)n;
}

const char *render_camera_name(const render_scene *s)
{
    return s->sc.camera == TDS_NONE ? NULL : s->sc.tds->cameras[s->sc.camera].name;
}

int render_auto(const render_scene *s, int i, render_auto_part *out, double *seconds)
{
    const pilot_choice *c = &s->pilot;
    if (!s->is_auto)
        return 0;
    if (seconds)
        *seconds = c->seconds;
    if (i >= 0 && i < c->nparts && out) {
        out->what = c->parts[i].what;
        out->why = c->parts[i].why;
        out->mean = c->parts[i].mean;
        out->p99 = c->parts[i].p99;
        out->sites = c->parts[i].sites;
        out->kept = c->parts[i].kept;
    }
    return c->nparts;
}

void render_auto_line(const render_scene *s, char *out, size_t n)
{
    char kept[300];
    if (n)
        out[0] = 0;
    if (!s->is_auto)
        return;
    pilot_kept(&s->pilot, kept, sizeof kept);
    snprintf(out, n, "RM_AUTO: %s (%s)", s->ig->name, kept);
}
