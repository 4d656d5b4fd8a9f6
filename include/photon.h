/* photon: photon emission and tracing (thesis sec. 3.1.1-3.1.4) and the
 * two photon-map render modes, RM_MONTE_CARLO_FAST and RM_MONTE_CARLO
 * (sec. 3.4-3.5).
 *
 * Contract: ph_build() traces the photons of one frame into a global and a
 * caustic map (pm.h), deterministically for a seed; the maps are then
 * read-only and ph_radiance() may run from many threads.  Photons leave
 * lights in proportion to their power, each with P_total / n_emitted
 * (eq. 3.1): point lights uniformly over the sphere (a spot's cone scales
 * its power as in direct lighting), area lights from uniform points in
 * cosine-distributed directions.  Russian roulette on the channel-averaged
 * kd, kt and ks + kr chooses diffuse reflection, refraction, specular
 * reflection (mirror, or by the BRDF with caustic_reflection CR_BRDF) or
 * absorption, scaling the power per channel (sec. 3.1.3).  Photons are
 * stored on surfaces with kd > 0 before the roulette (sec. 3.1.4): paths
 * light - specular+ - diffuse in the caustic map, the others in the global
 * map; in RM_MONTE_CARLO_FAST the global map leaves out first hits (direct
 * light comes from shadow rays).  No caustic photon is traced when no
 * surface has a specular or transparent part.
 */
#ifndef PHOTON_H
#define PHOTON_H

#include "pm.h"
#include "scene.h"
#include "shade.h"

typedef struct {
    pm_map global, caustic;
    pm_map irradiance;    /* precompute_irradiance: E at every 4th global photon */
    int has_irradiance;
    long emitted_global, emitted_caustic; /* photons emitted for each map */
    double seconds;                       /* to trace and balance both */
    int has_caustic;                      /* a caustic map was traced */
} ph_maps;

int ph_build(const sc_scene *s, const sc_frame *fr, unsigned long seed, int frame, ph_maps *maps,
             err_ctx *e);
void ph_release(ph_maps *maps);

/* Photon map files (--save-photons / --load-photons; doc/manual.md):
 *   "R3DSPHM1" (8 bytes), u32 version 1, i32 frame, u32 render mode,
 *   u32 number of maps (3), then per map: u32 kind (0 global, 1 caustic,
 *   2 precomputed irradiance), u64 photons n, u64 photons emitted,
 *   n records of 28 bytes (pos[3], power[3] as float32, theta, phi,
 *   normal theta, normal phi as bytes) and n bytes of splitting axes, in
 *   heap order; all little-endian.  Written atomically (temporary name,
 *   then rename).  ph_load() checks every count against the file's size
 *   and refuses maps traced for another mode (the global map's contents
 *   differ between RM_MONTE_CARLO_FAST and RM_MONTE_CARLO), maps saved for
 *   another frame than `frame` (a file copied or renamed: its light is
 *   another frame's), and photons whose power is negative, not finite or
 *   above PH_POWER_MAX (damage: no tracing stores such a photon). */
#define PH_POWER_MAX 1e36
int ph_save(const char *path, const ph_maps *maps, int frame, int mode, err_ctx *e);
int ph_load(const char *path, ph_maps *maps, int frame, int mode, err_ctx *e);

/* The maps of the frames around the current one, for temporal filtering
 * (tf.h): maps[j + m] for j = -m..k; without filtering m = k = 0. */
#define PH_WINDOW_MAX 1001
typedef struct {
    const ph_maps *maps[PH_WINDOW_MAX];
    int m, k;             /* frames there are back and forward */
    int M, K;             /* the window's maximum extents */
} ph_window;

/* The radiance along a camera (or secondary) ray in the photon modes:
 * emission, direct light by shadow rays (term 3.11), caustics from the
 * caustic map and indirect light (term 3.13) from the global map directly
 * (RM_MONTE_CARLO_FAST) or by final gathering (RM_MONTE_CARLO:
 * final_gather_diffuse_samples^2 stratified cosine-distributed rays, each
 * ending in a global-map estimate), mirrors and refraction by recursion;
 * RM_MONTE_CARLO adds glossy reflection by final_gather_specular_samples
 * BRDF-sampled rays ending in map estimates (sec. 3.4.2).  With a
 * temporal filter every map estimate is the filtered one over the window's
 * frames (eq. 3.18-3.23), at the gather rays' ends in RM_MONTE_CARLO (the
 * thesis' way 2, sec. 3.7.5). */
void ph_radiance(const sc_scene *s, const sc_frame *fr, const ph_window *win, mx_vec3 org,
                 mx_vec3 dir, int depth, double out[3], sh_counters *c, rn_state *r);

#endif
