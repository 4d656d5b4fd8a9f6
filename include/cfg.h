/* cfg: the animation-synthesis options of thesis sec. 4.2.2 (.cfg files).
 *
 * Contract: cfg_defaults() gives every option its thesis default; files are
 * lines "<command> <value>" ('#' starts a comment), read in the order
 * default.cfg (current directory), <scene>.cfg (beside the .3ds), then
 * --set key=value.  An unknown key or a bad value is an error naming the
 * file and line.  Options beyond the thesis keep its style and never change
 * the result of a thesis option.  `profile thesis` sets every option
 * whose default differs from the thesis' behaviour back to the thesis'
 * value; options read after it override it.
 */
#ifndef CFG_H
#define CFG_H

#include <stdio.h>

#include "err.h"
#include "img.h"

/* the option that picks the integrator (integrator.h), and its values.
 * CFG_RENDER_MODES(X) is the one list of the modes: X(name, descriptor)
 * for each, in the option's order, as tds_chunks.h names the chunk ids.
 * It makes the enum below (RM_DIRECT_LIGHT = 0, ...), the names cfg.c
 * parses and prints, ./r --list-modes, and integrator.c's table, where
 * `descriptor` is the integrator's record (integrator.h, defined in its
 * own file): a mode and its table entry are one line, and a mode whose
 * integrator is missing does not link. */
#define CFG_MODE "render_mode"
/* clang-format off */
#define CFG_RENDER_MODES(X) \
    X(RM_DIRECT_LIGHT,     integrator_direct)        /* thesis ch. 1 */ \
    X(RM_MONTE_CARLO_FAST, integrator_photon_fast)   /* sec. 3.4 */ \
    X(RM_MONTE_CARLO,      integrator_photon_gather) /* sec. 3.5 */ \
    X(RM_PATH_TRACING,     integrator_pt)            /* sec. 2.8 */
/* clang-format on */
#define CFG_MODE_ENUM_(name, descriptor) name,
enum { CFG_RENDER_MODES(CFG_MODE_ENUM_) CFG_NMODES };
#undef CFG_MODE_ENUM_
/* the value after the integrators': no integrator of its own, but the
 * one (and the parts of its light) that a pilot of the scene picks at
 * load (render/pilot.h, issue 25): the default */
enum { RM_AUTO = CFG_NMODES };
enum { CR_MIRROR, CR_BRDF };
enum { KERNEL_SIMPLE, KERNEL_CONE, KERNEL_GAUSS, KERNEL_EPANECHNIKOV }; /* pm.h's PM_KERNEL_* */
enum {
    TEMPORAL_FILTER_NONE,
    TEMPORAL_FILTER_SIMPLE,
    TEMPORAL_FILTER_CONE,
    TEMPORAL_FILTER_GAUSS,
    TEMPORAL_FILTER_EPANECHNIKOV
};
enum { BILATERAL_SQUARED, BILATERAL_LINEAR, BILATERAL_ONE_MINUS_SQUARE };
enum {
    TONE_MAPPER_AUTO,
    TONE_MAPPER_BUILTIN,
    TONE_MAPPER_PFSTOOLS
}; /* tm.h's TM_* (main.c checks) */
/* output_format: a row of img.h's IMG_FORMATS (IMG_FORMAT_HDR, ...) or every one */
enum { FORMAT_BOTH = IMG_FORMAT_COUNT };
enum { KDTREE_SAH, KDTREE_MIDSPLIT }; /* kdtree_build: kd.h's KD_SAH, KD_MIDSPLIT */
enum { ACCEL_BVH, ACCEL_KDTREE, ACCEL_BVH_OBJECTS };         /* accel */
enum { PROFILE_DEFAULT, PROFILE_THESIS };                    /* profile */
enum { DEFAULT_CAMERA_THREE_QUARTER, DEFAULT_CAMERA_FRONT }; /* default_camera */
enum { LIGHT_RIG_STUDIO, LIGHT_RIG_CAMERA };                 /* default_light_rig */
enum { COLOR_ENCODING_SRGB, COLOR_ENCODING_LINEAR };         /* color_encoding */
enum { ENERGY_HUE, ENERGY_CHANNEL };                         /* energy_conservation */
enum { HIGHLIGHT_3DS, HIGHLIGHT_STORED };                    /* highlight_rule */
enum { BACKDROP_LIGHT, BACKDROP_SKY };                       /* backdrop */
enum { TONE_CURVE_SEQUENCE, TONE_CURVE_FRAME };              /* tone_curve */
enum { TONE_ADAPT_GEOMETRY, TONE_ADAPT_ALL };                /* tone_adaptation */
enum { OUTPUT_ENCODING_SRGB, OUTPUT_ENCODING_GAMMA };        /* output_encoding */
enum { TONE_OPERATOR_LINEAR, TONE_OPERATOR_DRAGO03 };        /* tone_operator */

typedef struct {
    /* `profile`: PROFILE_DEFAULT gives what users of pbrt, Mitsuba or
     * Cycles expect (linear colour, anti-aliasing, ...); PROFILE_THESIS
     * restores the thesis' behaviour at once (cfg_info.thesis_dflt) */
    int profile;
    /* thesis sec. 4.2.2 */
    int render_mode;
    int res_x, res_y;
    int recursion;
    double ray_weight_cutoff; /* mirror/refraction branches below this weight are not traced */
    int shadow_ray_samples;
    double refraction_index;
    double gamma_correction;
    int caustic_reflection;
    double max_search_dist;
    int max_photon_count, estimate_photon_count;
    int max_caustic_photon_count, estimate_caustic_photon_count;
    int final_gather_diffuse_samples, final_gather_specular_samples;
    int kernel_type;
    int temporal_filter_type, temporal_filter_size;
    double temporal_filter_alpha;
    int bilateral;
    /* doc/conventions.md */
    double light_power;
    int pixel_samples;
    int path_samples;
    int passes;            /* passes of pixel_samples: RM_DIRECT_LIGHT and the photon modes */
    double ppm_alpha;      /* progressive photon mapping's radius reduction */
    int adaptive_sampling; /* with --target-error: passes skip pixels whose error is low */
    double search_cap;     /* photon searches' reach in mean-density radii^2; 0: none */
    int edge_correction;   /* photon estimates corrected where their disc passes an edge */
    int sampler;           /* rng.h's SAMPLER_*: RM_PATH_TRACING's numbers */
    int animate_seed;      /* 1: a pixel's sample numbers differ from frame to frame */
    int pt_mirror_nee;     /* 1: RM_PATH_TRACING's next events also through planar mirrors */
    int pt_split;          /* RM_PATH_TRACING's branches at a path's first rough vertex */
    int background;
    int default_light;
    int temporal_filter_back, temporal_filter_forward; /* -1: from temporal_filter_size */
    int bilateral_weight;
    double temporal_filter_noise; /* z of tf_params.noise */
    int tone_mapper;
    double max_radiance; /* 0: no clamp */
    int precompute_irradiance;
    int output_format; /* IMG_FORMAT_* or FORMAT_BOTH: frames as RGBE, OpenEXR or both */
    int kdtree_build;  /* KDTREE_*: the objects' kd-tree builder */
    int accel;         /* ACCEL_*: what rays are cast against (bvh8.h, or kd.h's trees) */
    /* files without a camera or a light (doc/conventions.md), and a camera
     * placed from the options: vectors and camera_roll are NaN when unset
     * ("none"), camera_fov and camera_lens 0 */
    int default_camera; /* DEFAULT_CAMERA_* */
    double camera_position[3], camera_target[3];
    double camera_fov, camera_lens, camera_roll;
    int default_light_rig; /* LIGHT_RIG_* */
    /* a uniform environment: emission of every direction no surface
     * blocks (W m^-2 sr^-1), lighting every mode, and what camera rays
     * that leave the scene see instead of it (NaN: the environment) */
    double environment[3];
    double environment_background[3];
    int photon_aim; /* 1: point lights emit only towards the scene's bounding sphere */
    /* colour and tone mapping (issue 14) */
    int color_encoding;      /* COLOR_ENCODING_*: how .3ds colours and 8-bit textures are read */
    int energy_conservation; /* ENERGY_*: one factor for all channels, or each alone */
    int highlight_rule;      /* HIGHLIGHT_*: shininess or strength 0 means no highlight */
    int backdrop;            /* BACKDROP_*: what the studio rig's camera rays see */
    int tone_curve;          /* TONE_CURVE_*: -t's curve from all frames, or per frame */
    int tone_adaptation;     /* TONE_ADAPT_*: statistics from the geometry, or all pixels */
    double tone_max_percentile; /* -t's maximum luminance: this percentile (100: the maximum) */
    double exposure;            /* stops, after the tone curve */
    int output_encoding;        /* OUTPUT_ENCODING_*: sRGB curve, or 1/gamma_correction */
    int tone_operator;          /* TONE_OPERATOR_*: a light meter's exposure, or Drago 2003 */
    double jpeg_hold;           /* -t: JPEG quantization held by this many steps (0: none) */
} cfg_options;

/* CFG_VEC3: three doubles written "x,y,z" (one number: all three); an
 * option whose default is "none" also takes "none", stored as NaN (for
 * CFG_REAL and CFG_VEC3) */
typedef enum { CFG_INT, CFG_REAL, CFG_ENUM, CFG_VEC3 } cfg_type;

typedef struct {
    const char *name;
    cfg_type type;
    size_t offset;
    const char *dflt;         /* as written in a .cfg file */
    double min, max;          /* CFG_INT / CFG_REAL */
    const char *const *names; /* CFG_ENUM: NULL-terminated, value = index */
    const char *help;
    int thesis; /* 1: thesis option, 0: extension */
    /* the value under `profile thesis` where it differs from dflt, else
     * NULL; setting `profile` sets every such option to its profile's
     * value, and options read after it override that */
    const char *thesis_dflt;
} cfg_info;

/* every option at its default (profile default) */
void cfg_defaults(cfg_options *o);
/* the value option `i` of the table takes under `profile` (as written) */
const char *cfg_profile_value(const cfg_info *c, int profile);
/* 1 when option `name` holds its current profile's value */
int cfg_is_default(const cfg_options *o, const char *name);
const cfg_info *cfg_table(int *n);
/* `where` names the place in messages ("scene.cfg:12", "--set") */
int cfg_set(cfg_options *o, const char *key, const char *value, const char *where, err_ctx *e);
/* Reads a .cfg file.  Returns 0 when read, 1 when it does not exist (and
 * must_exist is 0), -1 on error. */
int cfg_load(cfg_options *o, const char *path, int must_exist, err_ctx *e);
/* "key=value" from the command line */
int cfg_set_arg(cfg_options *o, const char *arg, err_ctx *e);
/* the value of option `i` of the table, as a .cfg file would write it */
void cfg_format(const cfg_options *o, int i, char *buf, size_t n);
/* writes a complete default.cfg with one comment per option */
void cfg_write_defaults(FILE *out);
const char *cfg_enum_name(const char *option, int value);

#endif
