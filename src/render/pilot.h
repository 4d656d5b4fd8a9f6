/* pilot: RM_AUTO's choice of what to render (issue 25: leave out what the
 * picture does not need, measured).
 *
 * Contract: pilot_choose() renders, at a few frames of the animation (its
 * first, and for an animation its middle and last: the same frames for
 * every -f range), a pilot of up to PILOT_GRID x PILOT_GRID pixel centres
 * on a grid over the whole frame (an animation's frames each a grid of a
 * third of those pixels, shifted apart), each pixel's parts apart with the
 * same numbers: the direct light of each light (point lights, area lights,
 * the environment: surface_params.light_off), indirect light from a global
 * photon map and caustics from a caustic map (photon_params.parts: maps of
 * a twentieth of the frame's photons, a quarter of its k), and what
 * pixel_samples' anti-aliasing adds (the stratified mean against the
 * pixel's centre, in direct light).  It measures each in 8-bit levels of
 * the default tone curve at the frame's meter reading (meter.h, the
 * white R_WHITE gives: value = radiance x 2^exposure / white through the
 * sRGB curve), and leaves parts out, those that show least for what they
 * cost first (a photon map costing PILOT_MAP_COST, anti-aliasing half its
 * samples, a light 1), while what the left
 * out parts change together stays at most PILOT_MEAN_LEVELS on average and
 * PILOT_P99_LEVELS at the 99th percentile (with a target error: while the
 * relMSE they make is at most half of it).  Caustics are also judged where
 * the caustic photons are (a small caustic falls between the grid's
 * pixels): at up to PILOT_SITES photons of the map that the camera sees,
 * the caustic must add less than PILOT_P99_LEVELS at all but
 * PILOT_SITE_SHARE of them.  A part is kept when any frame keeps it.  What
 * stays picks the mode: RM_MONTE_CARLO_FAST where caustics show (the
 * global map traced with no photons where indirect light does not),
 * RM_PATH_TRACING where indirect light shows and caustics do not (its
 * paths sample every light and the whole pixel), RM_DIRECT_LIGHT where
 * neither does.
 *
 * A pure function of the scene, the options and the target: its numbers
 * come from a fixed stream of their own (not --seed), its photon maps are
 * the same on any thread count, its pixels each from numbers of their own
 * on any number of threads (pilot.c: the same results as one): every
 * farm node, -f range and thread count makes the same choice.
 */
#ifndef PILOT_H
#define PILOT_H

#include <signal.h>

#include "cfg.h"
#include "err.h"
#include "scene.h"

#define PILOT_GRID 32
#define PILOT_FRAMES 3
#define PILOT_MEAN_LEVELS 0.5
#define PILOT_P99_LEVELS 8.0
#define PILOT_SITES 256
#define PILOT_SMOOTH_LEVELS 2.0
/* a photon map's cost, in frames of direct light at one sample (pilot.c) */
#define PILOT_MAP_COST 10.0
#define PILOT_GATHER 4 /* gather rays per coordinate where the global map is sparse */
/* the pilot's maps up to this many photons are built side by side, on one
 * thread each; larger ones one frame at a time, on every thread (pilot.c) */
#define PILOT_SMALL_MAP 16384
/* the pilot's exposure meter: 16 x 16 points, a ninth of a frame's,
 * for a scale of levels (the white moves a few per cent) */
#define PILOT_METER_GRID 16
#define PILOT_SITE_SHARE 0.1
/* lights measured one by one; a scene of more keeps them all */
#define PILOT_LIGHTS_MAX 64
#define PILOT_PARTS_MAX (PILOT_LIGHTS_MAX + 3)

enum { PILOT_LIGHT, PILOT_INDIRECT, PILOT_CAUSTIC, PILOT_AA };

typedef struct {
    int kind;  /* PILOT_* */
    int light; /* PILOT_LIGHT: its entry of surface_params.light_off */
    char what[160];
    double mean, p99; /* levels it changes alone: mean and 99th percentile (the
                       * largest over the pilot's frames) */
    double sites;     /* PILOT_CAUSTIC: the share of caustic sites where it shows, -1: none */
    int kept;
    char why[160];
} pilot_part;

typedef struct {
    int mode;                 /* RM_DIRECT_LIGHT, RM_MONTE_CARLO_FAST or RM_PATH_TRACING */
    int global, caustic;      /* the photon maps kept */
    int aa;                   /* 1: pixel_samples kept; 0: one sample, the pixel's centre */
    unsigned char *light_off; /* surface_params.light_off's entries (malloc'ed), or NULL */
    int nlight_off;           /* lights left out */
    pilot_part parts[PILOT_PARTS_MAX];
    int nparts;
    int frames[PILOT_FRAMES], nframes;
    int pixels;       /* pilot pixels per frame */
    double mean, p99; /* what everything left out changes together (the worst frame's) */
    /* the share of the pilot's pixels that anti-aliasing changes by less
     * than PILOT_SMOOTH_LEVELS (the least over its frames): where adaptive
     * anti-aliasing (render_frame.c) pays */
    double smooth;
    double seconds; /* the pilot's wall time */
} pilot_choice;

/* The choice for scene s with options o (their render_mode is not read);
 * target > 0: the frame's error target (--target-error); threads: the
 * photon tracing's (the result does not depend on it); cancel may be
 * NULL.  0, or -1 with e set (out of memory, interrupted); pilot_free in
 * either case. */
int pilot_choose(const scene_scene *s, const cfg_options *o, double target, int threads,
                 const volatile sig_atomic_t *cancel, pilot_choice *out, err_ctx *e);
void pilot_free(pilot_choice *c);

/* the largest channel's difference of radiances a and b in 8-bit levels of
 * the default tone curve at display scale `scale` (2^exposure / white):
 * the pilot's measure, and adaptive anti-aliasing's (render_frame.c) */
double pilot_levels(const double a[3], const double b[3], double scale);

/* "direct light, indirect light (global map), anti-aliasing": the parts
 * c keeps, for the opening line */
void pilot_kept(const pilot_choice *c, char *out, size_t n);

#endif
