/* render: the renderer as a library; the public header of the drivers.
 *
 * Contract: render_load() assembles a scene from a .3ds file, the .3de file
 * beside it (optional) and the options (already read from the .cfg files
 * by the driver); it never prints or exits, it reports through the error
 * context.  A loaded scene is read-only: every later call takes it const.
 * Data flows one way: scene input -> acceleration -> light transport ->
 * image output.
 */
#ifndef RENDER_H
#define RENDER_H

#include <signal.h>
#include <stdio.h>

#include "cfg.h"
#include "err.h"
#include "img.h"

/* the program's version: ./r --version, --help and every frame's SOFTWARE */
#define RENDER_VERSION "0.14.0"

typedef struct render_scene render_scene;

typedef struct {
    const char *camera; /* --camera NAME, or NULL for the first camera */
    int no_leave_out;   /* --no-leave-out (RM_AUTO: every part, RM_MONTE_CARLO_FAST) */
    /* RM_AUTO's pilot (render_auto): the frames' --target-error (0 none),
     * the threads that trace its photons (0: all cores; the choice is
     * the same for any), and the cancel flag it polls (may be NULL) */
    double target_error;
    int threads;
    const volatile sig_atomic_t *cancel;
} render_load_options;

/* With render_mode RM_AUTO the pilot (src/render/pilot.h) runs here and
 * the scene renders with the mode and parts it picks (render_auto). */
int render_load(const char *path, const cfg_options *opt, const render_load_options *lo,
                render_scene **out, err_ctx *e);

/* RM_AUTO's report: 0 for another mode; else the number of parts, and
 * part i's name, what it changes alone (8-bit levels: mean and 99th
 * percentile; sites: the share of caustic sites where it shows, -1 for
 * none), whether it is kept and why.  *seconds (may be NULL) the pilot's
 * time.  i out of range: only the count. */
typedef struct {
    const char *what, *why;
    double mean, p99, sites;
    int kept;
} render_auto_part;
int render_auto(const render_scene *s, int i, render_auto_part *out, double *seconds);
/* "RM_AUTO: RM_DIRECT_LIGHT (direct light (2 of 3 lights), anti-aliasing)"
 * for the opening line and R_MODE's note; empty for another mode */
void render_auto_line(const render_scene *s, char *out, size_t n);
void render_free(render_scene *s);

/* Photon maps kept between the frames of one run, so that temporal
 * filtering traces (or loads) each frame's maps once per animation, not
 * once per window; only the current window stays in memory. */
typedef struct render_cache render_cache;
render_cache *render_cache_new(void);
void render_cache_free(render_cache *c);

typedef struct {
    int threads;        /* 0: all cores; render_threads() says how many run */
    unsigned long seed; /* results depend on it, not on the thread count */
    /* called from worker threads, serialised, with the finished fraction of
     * the frame (over all its passes); called with 0 once when the passes
     * begin, after the photon maps, so that a driver can tell the two
     * apart in its estimates; may be NULL (the driver prints progress) */
    void (*progress)(void *user, double fraction);
    void *user;
    /* called after each pass with the image so far (the mean of `passes`
     * passes), the seconds since the frame began and the frame's error
     * estimate (relMSE, render_frame_stats.estimate; -1: too few passes
     * yet); returning non-zero stops the frame there.  May be NULL. */
    int (*on_pass)(void *user, const img_rgb *image, int passes, double seconds, double estimate);
    void *pass_user;
    double time_budget; /* > 0: no pass starts after this many seconds */
    /* > 0: passes (up to RENDER_TARGET_PASSES) until the frame's estimated
     * relMSE is at most this, decided on a probe of the whole frame's
     * pixels that every --rows part renders, so that parts stop together */
    double target_error;
    /* not NULL: receives each pixel's estimated relMSE, grey (allocated
     * here like *out; img_free it), zero where the estimate is unknown */
    img_rgb *error_image;
    /* photon modes: read each frame's maps from DIR/photons_NNNN.phm
     * instead of tracing them, and/or write them there; photons_only
     * traces this frame's maps alone (not its temporal window) and stops
     * after writing them (no image: *out stays empty) */
    const char *load_photons, *save_photons;
    int photons_only;
    render_cache *cache; /* may be NULL: the window's maps are then made for this frame */
    /* rows row_first..row_last (inclusive, 0 = top) only, when rows_given:
     * *out is then res_x x (row_last - row_first + 1), with exactly the
     * pixels of those rows of the full frame (each pixel's random stream
     * depends on its place in the full frame), so parts join bit for bit */
    int rows_given, row_first, row_last;
    /* polled wherever long work runs: per pixel and per sample, per ray
     * of a ray tree and per shadow ray, per pilot pixel and meter row, per
     * photon traced, while balancing and per precomputed estimate; when it
     * becomes non-zero the frame is abandoned within a fraction of a
     * second (render_frame fails with "interrupted"); may be NULL */
    const volatile sig_atomic_t *cancel;
} render_options;

typedef struct {
    double seconds;         /* wall time of the frame */
    long rays, shadow_rays; /* rays cast, shadow rays among them */
    long tests;             /* ray-triangle tests */
    int nonfinite;          /* pixels that were NaN or Inf and were replaced */
    int passes;             /* passes done */
    int samples;            /* samples per pixel: the passes of an integrator of paths, else
                               * passes x pixel_samples */
    long photons_global, photons_caustic; /* photon modes: photons stored */
    long emitted_global, emitted_caustic; /* ... and emitted for them */
    int maps_traced;       /* photon maps traced or loaded for this frame (window) */
    int maps_source;       /* the frame this frame's maps were traced for: an earlier
                               * one when nothing that affects light moved since (leave-out) */
    double photon_seconds; /* photon modes: tracing and balancing the maps */
    double white;          /* render_white's reading of the frame, measured in it */
    double white_lights;   /* the same from the lights without the sky (meter.h) */
    int split; /* RM_PATH_TRACING: its paths' branches (pt_split, or chosen); else 0 */
    /* the frame's own error estimate, without a reference: relMSE as
     * render_compare weighs it, from the spread of its passes and, for
     * progressive photon mapping, the trend of their bias (est.h); -1
     * when the passes are too few (1; 2-3 photon-map passes) */
    double estimate;
    int target; /* --target-error: 1 reached, 0 not (budget or passes ran out); -1 none */
    /* adaptive sampling (option adaptive_sampling, with --target-error):
     * the share of passes x pixels sampled; 1 without it */
    double sampled;
} render_frame_stats;

/* Renders frame `frame` into *out (allocated here; img_free it).  Pixels
 * that come out NaN or infinite are reported through report(user, x, y)
 * before being replaced by 0, and counted.  0, or -1 with e set. */
int render_frame(const render_scene *s, int frame, const render_options *ro, img_rgb *out,
                 render_frame_stats *st,
                 void (*report)(void *user, int x, int y, const float *px), void *user,
                 err_ctx *e);

/* The OpenGL preview (-p, thesis sec. 4.1.3): res_x x res_y frames drawn
 * off screen through OSMesa with the materials' colours, textures, lights
 * and the ray tracer's own camera (preview.h).  rgb8 holds res_x * res_y
 * * 3 bytes, row 0 at the top.  One preview per thread. */
typedef struct render_preview render_preview;
render_preview *render_preview_open(const render_scene *s, err_ctx *e);
int render_preview_frame(render_preview *p, int frame, unsigned char *rgb8, err_ctx *e);
void render_preview_close(render_preview *p);

/* the selected render mode can be rendered by this build; else e says why */
int render_can_render(const render_scene *s, err_ctx *e);
#define RENDER_TARGET_PASSES (1 << 20)

/* passes of a full frame: path_samples for an integrator of paths
 * (RM_PATH_TRACING), else 1 */
int render_passes(const render_scene *s);

/* the method of synthesis (the integrator) the scene was loaded for */
typedef struct {
    const char *name; /* the option's value: "RM_MONTE_CARLO" */
    int photon_maps;  /* it traces photon maps: --photons-only, R_PHOTONS */
    int paths;        /* a sample is a path, one per pass (path_samples); else
                           * pixel_samples samples in one pass */
    /* what it renders with (RM_AUTO's choice applied): pixel_samples and
     * the photon maps' photons */
    int pixel_samples, max_global, max_caustic;
    int coherent; /* an animation's photons are frame 0's numbers in every frame */
} render_method;
void render_method_of(const render_scene *s, render_method *out);

/* warns (e) about the options set away from their defaults that do
 * nothing with this scene's integrator (or without a temporal filter, or
 * without bilateral weights) */
void render_idle_options(const render_scene *s, err_ctx *e);

/* error of an image against a reference of the same size: RMSE over
 * pixels and channels, relMSE = mean of (x-ref)^2 / (ref^2 + 0.01), and the
 * mean relative error of luminance |Y - Yref| / (Yref + 0.01) with
 * Y = 0.2126 R + 0.7152 G + 0.0722 B.  0, or -1 when the sizes differ. */
typedef struct {
    double rmse, relmse, lum_rel;
} render_error;
int render_compare(const img_rgb *im, const img_rgb *ref, render_error *out);

/* what the leave-out analysis skips for this scene and mode, and why:
 * entry i (0-based) into *what and *why; returns the number of entries
 * (0 with --no-leave-out).  The per-frame reuse of photon maps is said by
 * render_frame_stats.maps_source instead. */
int render_left_out(const render_scene *s, int i, const char **what, const char **why);

/* Leave-out of photon tracing (doc/design.md): a frame in which nothing
 * that affects light moved since an earlier one reuses that frame's
 * maps, but runs of such frames are cut at the multiples of this block
 * (frames ..., -1000, 0, 1000, 2000, ...), which trace their own: the
 * walk back to a run's start is bounded, and which maps a frame gets
 * depends on its number and the scene alone. */
#define RENDER_LIGHT_RUN_BLOCK 1000

/* photon modes: the frames lo..hi whose maps a render of frames a..b reads
 * (their temporal windows, cut at the animation's ends as
 * render_frame cuts them); returns 1, or 0 (lo, hi untouched) for the
 * modes without photon maps.  A farm traces these with --photons-only. */
int render_photon_frames(const render_scene *s, int a, int b, int *lo, int *hi);

/* The settings digest: 16 hex digits of a 64-bit hash of everything the
 * frames of this scene and seed depend on (photons 0), or its photon maps
 * (photons 1): the bytes of the .3ds, its .3de and its loaded textures
 * (not their names: a copy elsewhere keeps it), --camera, --no-leave-out,
 * the seed and every option but tone mapping's and the output format (and,
 * for photon maps, but those of pixel sampling, the path tracer, final
 * gathering, the temporal filter and shadow rays).  Frames record it as
 * R_DIGEST and photon files hold it, so that --resume, --join and
 * --load-photons refuse what other settings made. */
#define RENDER_DIGEST_HEX 17
void render_digest(const render_scene *s, unsigned long seed, int photons,
                   char out[RENDER_DIGEST_HEX]);
/* the settings a frame records that this run's must equal for --resume
 * to keep it and --join to join it: R_MODE, R_PROFILE, R_RESOLUTION,
 * R_SEED, R_CAMERA and R_DIGEST, set in *m (the driver adds the rest) */
void render_frame_settings(const render_scene *s, unsigned long seed, img_meta *m);
/* which of those keys `have` holds otherwise than `want` (a key want lacks
 * is not compared), as "R_MODE A, this run's B; ..." in out: 1, or 0 when
 * they agree; the digest is named only when no other key differs */
int render_settings_differ(const img_meta *want, const img_meta *have, char *out, size_t n);
/* --resume: is the frame (or part) file at path this run's?  1: there and
 * made with render_frame_settings(s, seed); 0: not there (or damaged: a
 * warning, and it is rendered again); -1: made with other settings, e says
 * which */
int render_frame_match(const render_scene *s, unsigned long seed, const char *path, err_ctx *e);
/* the same for a frame's photon file (--photons-only --resume) */
int render_photons_match(const render_scene *s, unsigned long seed, const char *path, err_ctx *e);

/* the radiance a camera ray that leaves the scene sees at `frame` (black
 * unless a background or an environment is set); frames record it so
 * that tone mapping can tell the background from the geometry */
void render_background(const render_scene *s, int frame, double rgb[3]);

/* the worker threads render_frame runs for render_options.threads =
 * requested: every core online for 0, at most RENDER_THREADS_MAX */
#define RENDER_THREADS_MAX 256
int render_threads(int requested);

/* the name of the camera the frames are seen through, or NULL for the
 * default camera of a file without one */
const char *render_camera_name(const render_scene *s);

/* the radiance at which a white surface where frame `frame` is well lit
 * looks white: an incident-light meter reading (meter.h), the same for
 * every --rows part; 0 when the camera sees no diffuse surface.  Frames
 * record it (R_WHITE) and the default tone mapping exposes by it. */
double render_white(const render_scene *s, int frame, unsigned long seed);

/* inclusive frame range of the animation (doc/conventions.md) */
void render_frames(const render_scene *s, int *first, int *last);

/* --info: the scene as JSON (doc/conventions.md); with_eval adds frames_eval
 * for frames first..last.  Returns 0, or -1 when out of memory. */
int render_info_json(const render_scene *s, FILE *out, int with_eval, int first, int last,
                     err_ctx *e);

/* ./r --join DIR: joins every frame's parts DIR/frame_NNNN.rows_A-B_of_H.hdr
 * (or .exr), written by --rows A:B, into DIR/frame_NNNN.hdr (.exr) and
 * removes the parts.  The parts of a frame must cover its H rows exactly,
 * once each; else nothing of that frame is written, its parts stay, e
 * says (for the first such frame) which rows are missing or doubled, and
 * the other frames are joined all the same.  Returns the number of frames
 * joined (a frame in both formats once), or -1 when any could not be. */
int render_join_rows(const char *dir, err_ctx *e);

/* the file of frame f: DIR/STEM_NNNN.REST (rest holds the dot and what
 * follows, "frame" and ".hdr" make DIR/frame_0012.hdr), N the frame
 * number zero-padded to 4 digits; a negative frame has its sign before
 * the digits (frame_-0001.hdr), so that names still sort by number within
 * each sign.  0, or -1 when the name does not fit in n bytes (out then
 * holds no name). */
int render_frame_file(char *out, size_t n, const char *dir, const char *stem, int f,
                      const char *rest);

/* a file's base name without directory and extension ("a/b/scene.3ds" ->
 * "scene"), and the path with another extension ("a/b/scene.cfg") */
void render_base_name(const char *path, char *out, size_t n);
int render_sibling(const char *path, const char *ext, char *out, size_t n); /* -1: too long */

#endif
