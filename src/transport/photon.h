/* photon: photon emission and tracing (thesis sec. 3.1.1-3.1.4,
 * src/photon.c), the photon files (src/photon_file.c) and the two
 * photon-map integrators, RM_MONTE_CARLO_FAST and RM_MONTE_CARLO
 * (sec. 3.4-3.5, src/photon_estimate.c).
 *
 * Contract: photon_build() traces the photons of one frame into a global and a
 * caustic map (pm.h), deterministically for a seed, for any thread count
 * (p->threads: every photon has its own random stream, threads trace
 * blocks of photons apart and the maps take their photons in the one
 * thread's order, photon.c's fill()); the maps are then read-only and
 * photon_radiance() may run from many threads.  Photons leave
 * lights in proportion to their power, each with P_total / n_emitted
 * (eq. 3.1): point lights uniformly over the sphere (a spot's cone scales
 * its power as in direct lighting), area lights from uniform points in
 * cosine-distributed directions.  Russian roulette on the channel-averaged
 * kd, kt and ks + kr chooses diffuse reflection, refraction, specular
 * reflection (mirror, or by the BRDF with caustic_reflection CR_BRDF) or
 * absorption, scaling the power per channel (sec. 3.1.3).  Photons are
 * stored on surfaces with kd > 0 before the roulette (sec. 3.1.4): paths
 * light - specular+ - diffuse in the caustic map, the others in the global
 * map; unless first_hits (RM_MONTE_CARLO) the global map leaves out first hits (direct
 * light comes from shadow rays).  No caustic photon is traced when no
 * surface has a specular or transparent part.
 */
#ifndef PHOTON_H
#define PHOTON_H

#include "cfg.h"
#include "pm.h"
#include "scene.h"
#include "surface.h"
#include "tf.h"

/* photons "of the same surface" as an estimate's point: normals within
 * 26 degrees (pm_locate's min_cos) */
#define PHOTON_NORMAL_COS 0.9

/* what the photon integrators read of the options, resolved once
 * (photon_params_init) */
typedef struct {
    /* tracing (sec. 3.1) */
    int max_global, max_caustic; /* max_photon_count, max_caustic_photon_count */
    int first_hits;              /* the global map keeps the photons' first hits */
    int aim;                     /* photon_aim */
    int caustic_brdf;            /* caustic_reflection CR_BRDF: glossy bounces by the lobe */
    int precompute;              /* irradiance precomputed for final gathering */
    int leave_out;               /* 0 with --no-leave-out: trace what no estimate reads */
    /* the parts of the radiance the estimates add (PHOTON_PART_*): all of
     * them but where RM_AUTO's pilot (render/pilot.h) left one out or
     * measures one alone */
    int parts;
    /* > 0: the most photons a map's fill emits (RM_AUTO's pilot, whose
     * open scenes must not emit 100 times their map); 0: 100 times the
     * map's photons and 10000 */
    long emit_cap;
    /* 1: a global map that at a fifth of emit_cap holds under a twentieth
     * of its photons (its rate would fill under a quarter) stops there:
     * the pilot asks only whether a map is sparse, and traces no more of
     * an open scene's photons than it needs to know */
    int sparse_stop;
    /* 1: every frame's photons from frame 0's numbers (animate_seed 0
     * without a temporal filter): what does not move keeps its photons,
     * and a still part of the picture its estimates, from frame to frame;
     * 0: each frame its own photons (animate_seed 1, and a temporal
     * filter, whose window's average of the same photons would add
     * nothing and whose noise test needs independent frames) */
    int coherent;
    /* estimates (sec. 3.2, 3.6) */
    int k_global, k_caustic; /* estimate_photon_count, estimate_caustic_photon_count */
    double max_d2;           /* max_search_dist squared */
    double search_cap;       /* search_cap: 0 none */
    int edge;                /* edge_correction (pm_irradiance_part) */
    int kernel;              /* kernel_type: pm.h's PM_KERNEL_* */
    /* final gathering (sec. 3.5, 3.4.2) */
    int gather_strata;  /* final_gather_diffuse_samples: strata per coordinate */
    int glossy_samples; /* final_gather_specular_samples */
    /* temporal filtering (sec. 3.7): tf.M, tf.K the window's extents, 0
     * without a filter (tf.type TEMPORAL_FILTER_NONE) */
    tf_params tf;
    /* progressive photon mapping (Knaus and Zwicker 2011): the pass of the
     * frame (0: the one-pass maps, the thesis') whose photons are traced,
     * and the part of the k-nearest disc's area its estimates keep */
    double alpha; /* ppm_alpha */
    int pass;
    double part;
    /* the threads photon_build traces on: 1 from photon_params_init, the
     * frame scheduler's count where it builds maps; no option and in no
     * digest, since the maps are the same for any count */
    int threads;
} photon_params;

/* photon_params.parts: direct light (term 3.11), the caustic map's
 * estimates, the global map's (directly or by gathering, term 3.13), and
 * what rays see of the lights and the sky themselves (emission, the
 * background) */
#define PHOTON_PART_DIRECT 1
#define PHOTON_PART_CAUSTIC 2
#define PHOTON_PART_GLOBAL 4
#define PHOTON_PART_SEEN 8
#define PHOTON_PARTS_ALL 15

/* Progressive photon mapping: a frame of `passes` passes traces fresh
 * maps for each (their own random streams: pass 0's maps are the one-pass
 * frame's), and the estimates of pass p keep photon_pass_part(alpha, p)
 * of the k-nearest disc's area: pass 0 the thesis' estimate, then KZ's
 * radius sequence relative to the density's own k-nearest radius, so that
 * the radius still adapts to the density (caustics stay sharp) while the
 * bias of the passes' mean falls to zero with its variance.
 * photon_params_pass() sets p's pass and part; photon_pass_k() gives the
 * k of the search and the part phi of its disc that realise part for an
 * estimate of k photons: k part photons while that is at least
 * PHOTON_PASS_KMIN (cheaper searches as passes go on), then the disc of
 * the PHOTON_PASS_KMIN nearest, cut down (phi < 1).  part 1: k, phi 1. */
#define PHOTON_PASS_KMIN 8

/* the squared reach of a search of k photons in map m: max_d2, or less
 * with search_cap (pm_mean_d2) */
double photon_search_d2(const photon_params *p, const pm_map *m, int k);
double photon_pass_part(double alpha, int pass);
void photon_params_pass(photon_params *p, int pass);
void photon_pass_k(int k, double part, int *kp, double *phi);

/* first_hits and gathers: what the integrator is (integrator.h) */
void photon_params_init(photon_params *p, const cfg_options *o, int first_hits, int gathers,
                        int leave_out);
/* the options photon_params_init reads (integrator.h's idle options):
 * those of the maps and their estimates, those that need a temporal
 * filter, the one that needs bilateral weights too, and final
 * gathering's.  photon_aim, read too, is not listed: every mode traces
 * maps with --no-leave-out, and no run warned of it before */
extern const char *const photon_keys[];
extern const char *const photon_filter_keys[];
extern const char *const photon_bilateral_keys[];
extern const char *const photon_gather_keys[];

typedef struct {
    pm_map global, caustic;
    pm_map irradiance; /* precompute_irradiance: E at every 4th global photon */
    int has_irradiance;
    long emitted_global, emitted_caustic; /* photons emitted for each map */
    double seconds;                       /* to trace and balance both */
    int has_caustic;                      /* a caustic map was traced */
} photon_maps;

/* 0, or -1 with e set: "out of memory tracing photons: ..." (the map, the
 * photons it holds and the count asked) as soon as a map, or a thread's
 * records of the photons it traced, cannot grow, and "interrupted" within
 * one photon's path on each thread (or PM_BALANCE_POLL photons balanced,
 * or one precomputed estimate) of *cancel becoming non-zero (cancel may
 * be NULL); maps then holds nothing */
int photon_build(const scene_scene *s, const scene_frame *fr, const photon_params *p,
                 unsigned long seed, int frame, const volatile sig_atomic_t *cancel,
                 photon_maps *maps, err_ctx *e);
void photon_release(photon_maps *maps);

/* the bytes the maps of `frames` frames (a temporal window) need at their
 * peak with p's counts, and the machine's memory (0: unknown), so that a
 * count the machine cannot hold is said before tracing (where memory is
 * overcommitted, malloc succeeds and the system kills the process later) */
double photon_memory(const photon_params *p, int frames);
double photon_memory_machine(void);

/* Photon map files (--save-photons / --load-photons; doc/manual.md):
 *   "R3DSPHM1" (8 bytes), u32 version 2, i32 frame, u32 render mode,
 *   u32 number of maps (3), u64 settings digest (render.h's
 *   render_digest for photon maps), then per map: u32 kind (0 global, 1
 *   caustic, 2 precomputed irradiance), u64 photons n, u64 photons
 *   emitted, n records of 28 bytes (pos[3], power[3] as float32, theta,
 *   phi, normal theta, normal phi as bytes) and n bytes of splitting axes,
 *   in heap order; all little-endian.  Written atomically (temporary
 *   name, then rename).  photon_load() checks every count against the
 *   file's size and refuses maps traced for another mode (the global map's
 *   contents differ between RM_MONTE_CARLO_FAST and RM_MONTE_CARLO), maps
 *   saved for another frame than `frame` (a file copied or renamed: its
 *   light is another frame's), maps of another settings digest than
 *   `digest` (another scene, lights, photon counts or seed), files of
 *   version 1 (which held no digest), photons whose power is negative,
 *   not finite or above PHOTON_POWER_MAX (damage: no tracing stores such
 *   a photon), and maps whose heap is not the kd-tree pm_locate searches
 *   (a photon on the wrong side of an ancestor's split: damage the
 *   searches would miss). */
#define PHOTON_POWER_MAX 1e36
#define PHOTON_FILE_VERSION 2
#define PHOTON_HEADER 32 /* bytes before the first map */
int photon_save(const char *path, const photon_maps *maps, int frame, int mode, uint64_t digest,
                err_ctx *e);
int photon_load(const char *path, photon_maps *maps, int frame, int mode, uint64_t digest,
                err_ctx *e);
/* the settings digest of a photon file's first bytes d[0..size): 0, or -1
 * when they are not the header of this version's files */
int photon_file_digest(const unsigned char *d, size_t size, uint64_t *digest);

/* The maps of the frames around the current one, for temporal filtering
 * (tf.h): maps[j + m] for j = -m..k; without filtering m = k = 0. */
#define PHOTON_WINDOW_MAX 1001
typedef struct {
    const photon_maps *maps[PHOTON_WINDOW_MAX];
    int m, k; /* frames there are back and forward */
} photon_window;

/* The radiance along a camera (or secondary) ray in the photon modes:
 * emission, direct light by shadow rays (term 3.11), caustics from the
 * caustic map and indirect light (term 3.13) from the global map directly
 * (photon_fast_radiance, RM_MONTE_CARLO_FAST) or by final gathering
 * (photon_gather_radiance, RM_MONTE_CARLO: final_gather_diffuse_samples^2
 * stratified cosine-distributed rays, each ending in a global-map
 * estimate), mirrors and refraction by recursion; gathering adds glossy
 * reflection by final_gather_specular_samples BRDF-sampled rays ending in
 * map estimates (sec. 3.4.2).  With a temporal filter every map estimate
 * is the filtered one over the window's frames (eq. 3.18-3.23), at the
 * gather rays' ends when gathering (the thesis' way 2, sec. 3.7.5). */
/* bias, when not NULL, gets the sample's bias as its map estimates'
 * disc halves measure it (pm_irradiance_part's Eh: PHOTON_BIAS_SCALE
 * times the excess of each estimate over its inner half's, weighted as
 * the estimate is in out; a temporally filtered estimate's is that of
 * its own frame's, precomputed irradiance's none): the frame's error
 * estimate (render/est.h) */
#define PHOTON_BIAS_SCALE 2.0
void photon_fast_radiance(const surface_ctx *x, const photon_params *p, const photon_window *win,
                          mx_vec3 org, mx_vec3 dir, double out[3], double *bias,
                          surface_counters *c, rng_state *r);
void photon_gather_radiance(const surface_ctx *x, const photon_params *p,
                            const photon_window *win, mx_vec3 org, mx_vec3 dir, double out[3],
                            double *bias, surface_counters *c, rng_state *r);

#endif
