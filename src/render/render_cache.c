/* The photon-map cache (render.h's render_cache): the maps of the frames
 * of a temporal window, traced, loaded or saved once per run, shared by the
 * frames of a still run (the leave-out of photon tracing, doc/design.md). */
#include "render_scene.h"

#include <stdlib.h>
#include <string.h>

#define CACHE_SLOTS PHOTON_WINDOW_MAX

struct render_cache {
    int n;
    int frame[CACHE_SLOTS];         /* the frame an entry serves */
    int source[CACHE_SLOTS];        /* the frame its maps were traced for */
    photon_maps *maps[CACHE_SLOTS]; /* entries of one light run share their maps */
    int memo_f[64], memo_g[64], memo_next, memo_count; /* light_run() answers, a ring */
    int memory_said; /* the maps' memory against the machine's, said once per cache */
    /* the frames' scene, held from frame to frame (render_cache_frame) */
    scene_frame *fr;
    const scene_scene *fr_of;
};

render_cache *render_cache_new(void)
{
    return calloc(1, sizeof(render_cache));
}

scene_frame *render_cache_frame(render_cache *c, const scene_scene *sc)
{
    if (c->fr && c->fr_of != sc) {
        scene_frame_free(c->fr);
        c->fr = NULL;
    }
    if (!c->fr) {
        c->fr = scene_frame_new(sc);
        c->fr_of = sc;
    }
    return c->fr;
}

/* entry i's maps, unless an entry in [from, n) other than i shares them */
static void drop(render_cache *c, int i, int from)
{
    int k;
    for (k = from; k < c->n; k++)
        if (k != i && c->maps[k] == c->maps[i])
            return;
    photon_release(c->maps[i]);
    free(c->maps[i]);
}

void render_cache_free(render_cache *c)
{
    int i;
    if (!c)
        return;
    for (i = 0; i < c->n; i++)
        drop(c, i, i + 1);
    scene_frame_free(c->fr);
    free(c);
}

/* light_run's answer for f into *g: 1 when remembered, else 0 */
static int memo_of(const render_cache *c, int f, int *g)
{
    int i;
    for (i = 0; i < c->memo_count; i++)
        if (c->memo_f[i] == f) {
            *g = c->memo_g[i];
            return 1;
        }
    return 0;
}

/* Runs are cut at the multiples of RENDER_LIGHT_RUN_BLOCK, so that
 * light_run looks back at most RENDER_LIGHT_RUN_BLOCK frames whatever the
 * segment (a segment of INT_MIN..INT_MAX frames included) and its answer
 * depends on f and the scene alone, as a farm needs. */
int render_run_floor(int first, int f)
{
    long long b = RENDER_LIGHT_RUN_BLOCK, k = (long long)f - (((long long)f % b) + b) % b;
    return k > first ? (int)k : first;
}

/* Leave-out: the first frame g <= f from which nothing that affects light
 * has moved up to f (within f's block, run_floor).  Frame f is then given
 * the maps traced for g, with g's seed, so that which maps a frame gets
 * does not depend on the frames rendered before it (a farm node renders
 * the same bits).  Equality is bitwise, hence transitive: the walk back
 * stops at a remembered frame.  0 with *out = g, or -1 when out of
 * memory (a status apart from the frame: g may be any int, -1 too). */
static int light_run(const render_scene *s, render_cache *c, int f, int *out)
{
    int first, g, q, lo;
    scene_frame *a, *b;
    *out = f;
    if (!s->leave_out)
        return 0;
    if (memo_of(c, f, out))
        return 0;
    first = s->sc.first_frame;
    lo = render_run_floor(first, f);
    a = scene_frame_new_pose(&s->sc);
    b = scene_frame_new_pose(&s->sc);
    if (!a || !b) {
        scene_frame_free(a);
        scene_frame_free(b);
        return -1;
    }
    scene_frame_set(&s->sc, a, f);
    for (g = f; g > lo; g = q) {
        int mg;
        q = g - 1;
        scene_frame_set(&s->sc, b, q);
        if (!scene_frame_same_light(&s->sc, a, b))
            break;
        if (memo_of(c, q, &mg)) {
            g = mg;
            break;
        }
    }
    scene_frame_free(a);
    scene_frame_free(b);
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
    if (render_frame_file(out, n, dir, "photons", f, ".phm"))
        return err_set(e, "%s: the path of frame %d's photon file is too long", dir, f);
    return 0;
}

/* warnings of frame g's maps traced for frame f: said as frame f's */
typedef struct {
    err_ctx *e;
    int f, g;
} for_frame;

static void warn_for(void *user, const char *msg)
{
    const for_frame *w = user;
    const char *what = msg;
    /* "frame 180: the global photon map ..." while -f 500 renders */
    if (strncmp(msg, "frame ", 6) == 0 && strchr(msg, ':'))
        for (what = strchr(msg, ':') + 1; *what == ' ';)
            what++;
    err_warn(w->e,
             "frame %d, whose photon maps are frame %d's (nothing that affects light "
             "moves between them): %s",
             w->f, w->g, what);
}

/* frame g's maps of p, traced on the run's threads (photon.h: the same
 * maps for any count) in `own` when g is the frame being rendered (own_f:
 * its own geometry), else in the scene set at g; 0, or -1 with e set */
static int build(const render_scene *s, const scene_frame *own, int own_f, const photon_params *p,
                 const render_options *ro, int g, photon_maps *m, err_ctx *e)
{
    photon_params on = *p;
    scene_frame *fr = NULL;
    for_frame wf;
    err_ctx w;
    int bad;
    wf.e = e;
    wf.f = own_f;
    wf.g = g;
    err_init(&w, warn_for, &wf);
    on.threads = render_threads(ro ? ro->threads : 0);
    if (!(own && g == own_f)) {
        if (!(fr = scene_frame_new(&s->sc)))
            return err_set(e, "out of memory");
        scene_frame_set(&s->sc, fr, g);
    }
    /* traced for another frame (the first of its still run): its warnings
     * name the frame being rendered */
    bad = photon_build(&s->sc, fr ? fr : own, &on, ro ? ro->seed : 1, g, ro ? ro->cancel : NULL,
                       m, own && g != own_f ? &w : e);
    if (bad && own && g != own_f)
        err_record(e, "%s", w.msg);
    scene_frame_free(fr);
    return bad;
}

/* the maps of frame f: from the cache, the photon files, or traced with the
 * scene as it stands at f */
static const photon_maps *maps_of(const render_scene *s, render_cache *c, int f,
                                  const scene_frame *own, int own_f, const render_options *ro,
                                  integrator_frame_stats *st, err_ctx *e)
{
    photon_maps *m = NULL;
    int i, bad, g = f;
    char pfile[4200];
    uint64_t digest;
    for (i = 0; i < c->n; i++)
        if (c->frame[i] == f)
            return c->maps[i];
    digest = render_digest_value(s, ro ? ro->seed : 1, 1);
    if (c->n == CACHE_SLOTS)
        return NULL;
    if (!(ro && ro->load_photons)) {
        if (light_run(s, c, f, &g)) {
            err_record(e, "out of memory");
            return NULL;
        }
        for (i = 0; i < c->n; i++)
            if (c->source[i] == g)
                m = c->maps[i];
    }
    if (m) { /* nothing that affects light moved since g: its maps serve */
        if (ro && ro->save_photons) {
            if (photon_file(pfile, sizeof pfile, ro->save_photons, f, e) ||
                photon_save(pfile, m, f, s->ig->mode, digest, e))
                return NULL;
        }
        c->frame[c->n] = f;
        c->source[c->n] = g;
        c->maps[c->n++] = m;
        return m;
    }
    m = calloc(1, sizeof *m);
    if (!m) {
        err_record(e, "out of memory");
        return NULL;
    }
    if (ro && ro->load_photons) {
        bad = photon_file(pfile, sizeof pfile, ro->load_photons, f, e) ||
              photon_load(pfile, m, f, s->ig->mode, digest, e);
    } else {
        bad = build(s, own, own_f, &s->par.photon, ro, g, m, e);
    }
    if (!bad && ro && ro->save_photons) {
        bad = photon_file(pfile, sizeof pfile, ro->save_photons, f, e) ||
              photon_save(pfile, m, f, s->ig->mode, digest, e);
    }
    if (bad) {
        photon_release(m);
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
static void cache_keep(const render_scene *s, render_cache *c, int lo, int hi)
{
    int i, w = 0, g, kept_g = 0, known = light_run(s, c, lo, &g) == 0;
    photon_maps *gone[CACHE_SLOTS];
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
            photon_release(gone[i]);
            free(gone[i]);
        }
    }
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

static void pass_maps_free(render_cache_use *u)
{
    int i;
    for (i = 0; i < u->pass_n; i++)
        photon_release(&u->pass_maps[i]);
    free(u->pass_maps);
    u->pass_maps = NULL;
    u->pass_n = 0;
}

void render_cache_use_free(render_cache_use *u)
{
    pass_maps_free(u);
    render_cache_free(u->made);
    u->made = NULL;
}

/* Progressive pass pp->pass >= 1: the window's maps traced for the pass,
 * each for the frame whose light it has (light_run: a still run's frames
 * get the same photons, as in pass 0), not cached (a window of passes
 * would hold passes x frames maps) nor saved (a photon file holds a
 * frame's pass 0, the one-pass maps; doc/photonmaps.md) */
static int pass_window(render_cache_use *u, render_cache *c, const photon_params *pp,
                       photon_window *win, integrator_frame_stats *st, err_ctx *e)
{
    const render_scene *s = u->s;
    const render_options *ro = u->ro;
    int j, n = win->m + win->k + 1;
    pass_maps_free(u);
    u->pass_maps = calloc((size_t)n, sizeof *u->pass_maps);
    if (!u->pass_maps)
        return err_set(e, "out of memory");
    for (j = -win->m; j <= win->k; j++) {
        int f = u->frame + j, g = f, bad;
        photon_maps *m = &u->pass_maps[j + win->m];
        if (light_run(s, c, f, &g))
            return err_set(e, "out of memory");
        bad = build(s, u->own, u->frame, pp, ro, g, m, e);
        if (bad)
            return -1;
        u->pass_n = j + win->m + 1;
        st->maps_traced++;
        st->photon_seconds += m->seconds;
        win->maps[j + win->m] = m;
    }
    return 0;
}

int render_cache_window(void *user, const photon_params *pass, photon_window *win,
                        integrator_frame_stats *st, err_ctx *e)
{
    render_cache_use *u = user;
    const render_scene *s = u->s;
    const render_options *ro = u->ro;
    int frame = u->frame;
    const scene_frame *own = u->own;
    render_cache *c = ro && ro->cache ? ro->cache
                      : u->made       ? u->made
                                      : (u->made = render_cache_new());
    const photon_maps *cur;
    int j, M, K;
    if (!c) {
        err_record(e, "out of memory");
        return -1;
    }
    /* --photons-only traces (and saves) this frame's maps alone: a farm's
     * first step makes every frame's once, the second reads the windows */
    render_window(s, frame, ro && ro->photons_only, &M, &K, &win->m, &win->k);
    if (!c->memory_said && !(ro && ro->load_photons)) {
        /* before any photon is traced: where memory is overcommitted the
         * maps' allocation succeeds and the system kills the process
         * later, without a word */
        double need = photon_memory(&s->par.photon, M + K + 1), have = photon_memory_machine();
        c->memory_said = 1;
        if (have > 0 && need > have)
            err_warn(e,
                     "max_photon_count %d and max_caustic_photon_count %d: the photon maps "
                     "need about %.3g GB%s, more than this machine's %.3g GB of memory",
                     s->par.photon.max_global, s->par.photon.max_caustic, 1e-9 * need,
                     M + K > 0 ? " (a temporal window's)" : "", 1e-9 * have);
    }
    if (pass->pass > 0)
        return pass_window(u, c, pass, win, st, e);
    cache_keep(s, c, frame - win->m, frame + win->k);
    for (j = -win->m; j <= win->k; j++) {
        win->maps[j + win->m] = maps_of(s, c, frame + j, own, frame, ro, st, e);
        if (!win->maps[j + win->m]) {
            if (!e->failed)
                err_record(e, "a temporal window of more than %d frames", CACHE_SLOTS);
            return -1;
        }
    }
    cur = win->maps[win->m];
    st->maps_source = frame;
    for (j = 0; j < c->n; j++)
        if (c->frame[j] == frame)
            st->maps_source = c->source[j];
    st->photons_global = (long)cur->global.n;
    st->photons_caustic = (long)cur->caustic.n;
    st->emitted_global = cur->emitted_global;
    st->emitted_caustic = cur->emitted_caustic;
    return 0;
}
