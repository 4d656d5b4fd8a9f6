#include "cfg.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "fio.h"

#define MODE_NAME(name, descriptor) #name,
static const char *const render_modes[] = {CFG_RENDER_MODES(MODE_NAME) "RM_AUTO", NULL};
#undef MODE_NAME
static const char *const caustic_refl[] = {"CR_MIRROR", "CR_BRDF", NULL};
static const char *const kernels[] = {"KERNEL_SIMPLE", "KERNEL_CONE", "KERNEL_GAUSS",
                                      "KERNEL_EPANECHNIKOV", NULL};
static const char *const tfilters[] = {"TEMPORAL_FILTER_NONE",         "TEMPORAL_FILTER_SIMPLE",
                                       "TEMPORAL_FILTER_CONE",         "TEMPORAL_FILTER_GAUSS",
                                       "TEMPORAL_FILTER_EPANECHNIKOV", NULL};
static const char *const bweights[] = {"squared", "linear", "one_minus_square", NULL};
static const char *const mappers[] = {"auto", "builtin", "pfstools", NULL};
/* output_format's names: img.h's formats, then "both" (FORMAT_BOTH) */
#define FORMAT_NAME(id, ext, write, read, read_pfs, pfs_in) ext,
static const char *const formats[] = {IMG_FORMATS(FORMAT_NAME) "both", NULL};
#undef FORMAT_NAME
static const char *const kdbuilders[] = {"sah", "midsplit", NULL};
static const char *const accels[] = {"bvh", "kdtree", "bvh_objects", NULL};
static const char *const samplers[] = {"sobol", "independent", NULL}; /* rng.h's SAMPLER_* */
static const char *const profiles[] = {"default", "thesis", NULL};
static const char *const operators[] = {"linear", "drago03", NULL};
static const char *const cameras[] = {"three_quarter", "front", NULL};
static const char *const rigs[] = {"studio", "camera", NULL};
static const char *const encodings[] = {"srgb", "linear", NULL};
static const char *const conservations[] = {"hue", "channel", NULL};
static const char *const highlights[] = {"3ds", "stored", NULL};
static const char *const backdrops[] = {"light", "sky", NULL};
static const char *const curves[] = {"sequence", "frame", NULL};
static const char *const adaptations[] = {"geometry", "all", NULL};
static const char *const outputs[] = {"srgb", "gamma", NULL};

#define OFF(f) offsetof(cfg_options, f)
#define BIG 2147483647.0

static const cfg_info table[] = {
    {"profile", CFG_ENUM, OFF(profile), "default", 0, 0, profiles,
     "default: what users of pbrt, Mitsuba or Cycles expect; thesis: every option whose "
     "default differs from the thesis' behaviour set back to it (put it first: options "
     "after it override it)",
     0, NULL},
    {CFG_MODE, CFG_ENUM, OFF(render_mode), "RM_AUTO", 0, 0, render_modes,
     "method of synthesis: direct light, photon maps (fast / with final gathering), path "
     "tracing, or RM_AUTO: a pilot at load measures what each light, indirect light, caustics "
     "and anti-aliasing add to the picture and renders with the cheapest mode that keeps what "
     "shows (doc/leaveout.md)",
     1, "RM_MONTE_CARLO_FAST"},
    {"res_x", CFG_INT, OFF(res_x), "512", 1, 65536, NULL, "horizontal resolution (pixels)", 1,
     NULL},
    {"res_y", CFG_INT, OFF(res_y), "512", 1, 65536, NULL, "vertical resolution (pixels)", 1,
     NULL},
    {"recursion", CFG_INT, OFF(recursion), "3", 0, 1000, NULL,
     "recursion depth for mirror reflection and refraction", 1, NULL},
    {"ray_weight_cutoff", CFG_REAL, OFF(ray_weight_cutoff), "1e-3", 0, 1, NULL,
     "a mirror or refraction ray whose weight (the product of the kr and kt factors along "
     "its branch, 1 for a camera ray) falls below this is not traced, so that kr and kt "
     "together do not double the rays at every level of recursion; 0: by depth alone",
     0, "0"},
    {"shadow_ray_samples", CFG_INT, OFF(shadow_ray_samples), "10", 1, 1000000, NULL,
     "shadow rays per area light (sec. 2.10)", 1, NULL},
    {"refraction_index", CFG_REAL, OFF(refraction_index), "1.5", 1e-3, 100, NULL,
     "default refraction index; a .3de 'ri' overrides it per material", 1, NULL},
    {"gamma_correction", CFG_REAL, OFF(gamma_correction), "2.2", 0.01, 100, NULL,
     "gamma used by tone mapping (-t) with output_encoding gamma", 1, NULL},
    {"caustic_reflection", CFG_ENUM, OFF(caustic_reflection), "CR_MIRROR", 0, 0, caustic_refl,
     "caustic photons at glossy surfaces: perfect mirror or BRDF sampling", 1, NULL},
    {"max_search_dist", CFG_REAL, OFF(max_search_dist), "100.0", 0, 1e30, NULL,
     "initial radius of the nearest-photon search", 1, NULL},
    {"search_cap", CFG_REAL, OFF(search_cap), "16", 0, 1e30, NULL,
     "a photon search reaches at most the disc that would hold search_cap times its photons "
     "at the map's mean density (over its photons' bounding box), as well as max_search_dist: "
     "a query where a map has no photon of its surface (a wall, for a caustic map on the "
     "floor) ends near it instead of visiting the whole map; 0: max_search_dist alone",
     0, "0"},
    {"edge_correction", CFG_INT, OFF(edge_correction), "1", 0, 1, NULL,
     "1: a photon estimate whose disc reaches past the edge of its surface (a wall's foot, "
     "a box's side) is divided by the kernel's weight on the photons' side of that edge, "
     "found from where they end: the k-nearest estimate's darkening of every edge and corner, "
     "its largest bias, which shrinks only as fast as the radius",
     0, "0"},
    {"max_photon_count", CFG_INT, OFF(max_photon_count), "20000", 0, BIG, NULL,
     "photons in the global map", 1, NULL},
    {"estimate_photon_count", CFG_INT, OFF(estimate_photon_count), "300", 1, BIG, NULL,
     "photons in one global-map estimate", 1, NULL},
    {"max_caustic_photon_count", CFG_INT, OFF(max_caustic_photon_count), "20000", 0, BIG, NULL,
     "photons in the caustic map", 1, NULL},
    {"estimate_caustic_photon_count", CFG_INT, OFF(estimate_caustic_photon_count), "50", 1, BIG,
     NULL, "photons in one caustic-map estimate", 1, NULL},
    {"final_gather_diffuse_samples", CFG_INT, OFF(final_gather_diffuse_samples), "6", 1, 10000,
     NULL, "final-gather samples per spherical coordinate (the square is used)", 1, NULL},
    {"final_gather_specular_samples", CFG_INT, OFF(final_gather_specular_samples), "32", 1,
     1000000, NULL, "BRDF-sampled rays for glossy reflection (sec. 3.4.2)", 1, NULL},
    {"kernel_type", CFG_ENUM, OFF(kernel_type), "KERNEL_EPANECHNIKOV", 0, 0, kernels,
     "spatial kernel of the radiance estimate (sec. 3.6)", 1, NULL},
    {"temporal_filter_type", CFG_ENUM, OFF(temporal_filter_type), "TEMPORAL_FILTER_NONE", 0, 0,
     tfilters, "temporal filter of photon-map estimates (sec. 3.7)", 1, NULL},
    {"temporal_filter_size", CFG_INT, OFF(temporal_filter_size), "7", 1, 1001, NULL,
     "largest number of frames in the temporal filter", 1, NULL},
    {"temporal_filter_alpha", CFG_REAL, OFF(temporal_filter_alpha), "0.33", 0, 1e30, NULL,
     "alpha of criterion 3.20 that stops the filter growing", 1, NULL},
    {"bilateral", CFG_INT, OFF(bilateral), "0", 0, 1, NULL,
     "1: bilateral temporal filter (sec. 3.7.3-3.7.4)", 1, NULL},
    {"light_power", CFG_REAL, OFF(light_power), "1000", 0, 1e30, NULL,
     "watts of an omni or spot light of colour 1 and multiplier 1", 0, NULL},
    {"pixel_samples", CFG_INT, OFF(pixel_samples), "4", 1, 1000000, NULL,
     "stratified samples per pixel for anti-aliasing (1: pixel centre), per pass: with "
     "passes above 1 (or --target-error) pass p's are points m n .. m n + n - 1, m = p / 2, "
     "of one of the pixel's two Sobol sequences (even and odd passes); RM_PATH_TRACING "
     "takes path_samples instead",
     0, "1"},
    {"passes", CFG_INT, OFF(passes), "1", 1, BIG, NULL,
     "passes of pixel_samples samples per pixel in RM_DIRECT_LIGHT, RM_MONTE_CARLO_FAST and "
     "RM_MONTE_CARLO, averaged; in the photon modes each pass traces its own photon maps and "
     "estimates from a smaller disc (progressive photon mapping, ppm_alpha), so that error "
     "and bias both fall with passes; --target-error adds passes until the frame's estimated "
     "error is below it (RM_PATH_TRACING: path_samples)",
     0, NULL},
    {"adaptive_sampling", CFG_INT, OFF(adaptive_sampling), "1", 0, 1, NULL,
     "with --target-error: 1, after 8 passes each pass samples only the 4x4-pixel cells where "
     "one more pass lowers the estimated error most (at least twice the mean cell's gain, and "
     "every cell at least every 8th pass): adaptive sampling; and where RM_AUTO renders "
     "RM_DIRECT_LIGHT in one pass a pixel takes all pixel_samples only where its centre "
     "differs from a neighbour's by 2 levels or more (adaptive anti-aliasing); 0: every pass "
     "samples every pixel, and every pixel_samples",
     0, NULL},
    {"ppm_alpha", CFG_REAL, OFF(ppm_alpha), "0.6667", 0.01, 1, NULL,
     "progressive photon mapping: the area of pass i+1's estimate disc is (i + alpha) / "
     "(i + 1) of pass i's (Knaus and Zwicker 2011); 1: every pass the thesis' k-nearest disc "
     "(averaged, the bias stays)",
     0, NULL},
    {"path_samples", CFG_INT, OFF(path_samples), "64", 1, BIG, NULL,
     "paths per pixel of RM_PATH_TRACING", 0, NULL},
    {"sampler", CFG_ENUM, OFF(sampler), "sobol", 0, 0, samplers,
     "the numbers of RM_PATH_TRACING's paths: sobol, a padded Owen-scrambled Sobol sequence "
     "per pixel (pbrt-v4's and Cycles' default; lower error at equal paths), or "
     "independent, uniform random numbers (the thesis)",
     0, "independent"},
    {"animate_seed", CFG_INT, OFF(animate_seed), "0", 0, 1, NULL,
     "0: every frame of an animation draws the same numbers for a pixel's samples (shadow rays, "
     "paths, gathering), as Cycles does unless its seed is animated, so that what does not move "
     "keeps a still pattern of noise instead of one that boils, and without a temporal filter "
     "every frame's photons are frame 0's numbers' (what does not move keeps its photons); 1: "
     "each frame its own (photons too; a temporal filter's window always takes each frame's own "
     "photons)",
     0, "1"},
    {"pt_mirror_nee", CFG_INT, OFF(pt_mirror_nee), "1", 0, 1, NULL,
     "1: RM_PATH_TRACING's next event at a diffuse or glossy point also reaches a light "
     "through its exact mirror image in one planar mirror (an object whose every face reflects "
     "and lies in one plane, unbent by smoothing): the mirror's caustic without fireflies, "
     "and point and spot lights seen through mirrors at all",
     0, "0"},
    {"pt_split", CFG_INT, OFF(pt_split), "0", 0, 64, NULL,
     "RM_PATH_TRACING: each path branches into this many at its first diffuse or glossy "
     "point, each branch with its own numbers and 1/pt_split of the weight (splitting, as in "
     "Cycles' branched path tracing): the camera ray and the first next event, shared, are "
     "paid once for several estimates of the indirect light; 0: chosen per frame (1-8) by a "
     "pilot that measures where the error is (from the default seed's and frame 0's numbers "
     "unless animate_seed is 1, so that every --seed and every frame choose alike and differ "
     "in their noise alone); 1: no splitting",
     0, "1"},
    {"background", CFG_INT, OFF(background), "0", 0, 1, NULL,
     "1: rays leaving the scene see the file's background colour, 0: black", 0, NULL},
    {"default_light", CFG_INT, OFF(default_light), "1", 0, 1, NULL,
     "1: a scene without any light gets one omni light at the camera, as in 3D Studio", 0, NULL},
    {"temporal_filter_back", CFG_INT, OFF(temporal_filter_back), "-1", -1, 500, NULL,
     "frames back in the temporal window (M); -1: (temporal_filter_size-1)/2", 0, NULL},
    {"temporal_filter_forward", CFG_INT, OFF(temporal_filter_forward), "-1", -1, 500, NULL,
     "frames forward in the temporal window (K); -1: (temporal_filter_size-1)/2", 0, NULL},
    {"bilateral_weight", CFG_ENUM, OFF(bilateral_weight), "squared", 0, 0, bweights,
     "bilateral weight: (1-d/dmax)^2, linear (eq. 3.21), 1-(d/dmax)^2 (eq. 3.23 as printed)", 0,
     NULL},
    {"temporal_filter_noise", CFG_REAL, OFF(temporal_filter_noise), "0", 0, 100, NULL,
     "z: frames whose estimates differ by less than z standard errors of photon noise pass "
     "eq. 3.20 and keep full bilateral weight; 0: the thesis' test",
     0, NULL},
    {"precompute_irradiance", CFG_INT, OFF(precompute_irradiance), "1", 0, 1, NULL,
     "1: final gathering looks up irradiance precomputed at every 4th global photon "
     "(Christensen 1999)",
     0, "0"},
    {"max_radiance", CFG_REAL, OFF(max_radiance), "0", 0, 1e30, NULL,
     "clamp of a path's radiance for previews (biased); 0: off, the unbiased default", 0, NULL},
    {"tone_mapper", CFG_ENUM, OFF(tone_mapper), "builtin", 0, 0, mappers,
     "-t: the built-in Drago 2003, or pfstools' pfstmo_drago03 as the thesis did (auto: when "
     "installed); pfstools maps each frame alone with a plain gamma",
     0, "auto"},
    {"output_format", CFG_ENUM, OFF(output_format), "hdr", 0, 0, formats,
     "frames as Radiance RGBE (.hdr), OpenEXR half float (.exr) or both; --format sets it", 0,
     NULL},
    {"kdtree_build", CFG_ENUM, OFF(kdtree_build), "sah", 0, 0, kdbuilders,
     "kd-tree builder: surface area heuristic (Wald & Havran 2006) or the thesis' mid-split "
     "(Algorithm 1)",
     0, NULL},
    {"accel", CFG_ENUM, OFF(accel), "bvh", 0, 0, accels,
     "ray casting: a float BVH of eight-wide nodes, tested four boxes (eight with AVX2) and "
     "four triangles at a time (watertight, distances in double), over the frame's world "
     "triangles up to 2097152 of them, refitted where objects move, else one per object; "
     "bvh_objects: one per object always; kdtree: the thesis' "
     "kd-trees (kdtree_build)",
     0, "kdtree"},
    {"default_camera", CFG_ENUM, OFF(default_camera), "three_quarter", 0, 0, cameras,
     "a file without a camera: a three-quarter view from above and to the side that frames "
     "the objects, their long axis across the image; front: the view along +y",
     0, "front"},
    {"camera_position", CFG_VEC3, OFF(camera_position), "none", -1e15, 1e15, NULL,
     "x,y,z: put the camera there (the file's, or the default one); none: as the file says", 0,
     NULL},
    {"camera_target", CFG_VEC3, OFF(camera_target), "none", -1e15, 1e15, NULL,
     "x,y,z: point the camera there; none: as the file says", 0, NULL},
    {"camera_fov", CFG_REAL, OFF(camera_fov), "0", 0, 179, NULL,
     "horizontal field of view in degrees; 0: as the file says (or camera_lens)", 0, NULL},
    {"camera_lens", CFG_REAL, OFF(camera_lens), "0", 0, 1e6, NULL,
     "lens in mm (field of view 2400/lens degrees); 0: as the file says", 0, NULL},
    {"camera_roll", CFG_REAL, OFF(camera_roll), "none", -1e6, 1e6, NULL,
     "bank of the camera in degrees; none: as the file says", 0, NULL},
    {"default_light_rig", CFG_ENUM, OFF(default_light_rig), "studio", 0, 0, rigs,
     "default_light of a file without lights: studio (a key light above and beside the "
     "camera, a fill light and a uniform sky) or camera (one omni light at the camera)",
     0, "camera"},
    {"environment", CFG_VEC3, OFF(environment), "0", 0, 1e30, NULL,
     "r,g,b: radiance of a uniform sky all round (W per m^2 and sr), lighting every mode", 0,
     NULL},
    {"environment_background", CFG_VEC3, OFF(environment_background), "none", 0, 1e30, NULL,
     "r,g,b: what camera rays that leave the scene see instead of the environment; none: "
     "the environment (or the file's background with background 1)",
     0, NULL},
    {"photon_aim", CFG_INT, OFF(photon_aim), "1", 0, 1, NULL,
     "1: omni and spot lights outside the scene's bounding sphere send photons only towards "
     "it (power per photon corrected), so open scenes fill their maps",
     0, "0"},
    {"color_encoding", CFG_ENUM, OFF(color_encoding), "srgb", 0, 0, encodings,
     ".3ds material and background colours and 8-bit textures are display-encoded: decoded "
     "to linear reflectance by the sRGB curve (IEC 61966-2-1), or used as stored (linear); "
     ".3de values, lights and HDR textures are linear either way",
     0, "linear"},
    {"energy_conservation", CFG_ENUM, OFF(energy_conservation), "hue", 0, 0, conservations,
     "where kd+ks+kt+kr exceeds 1: kd and ks (and kt, kr) scaled by one factor for all "
     "channels, keeping the hue, or each channel alone",
     0, "channel"},
    {"backdrop", CFG_ENUM, OFF(backdrop), "light", 0, 0, backdrops,
     "with the studio rig (a file without lights): camera rays that leave the scene see a light "
     "backdrop (radiance 0.8 x light_power / 1000, as a photographer's lit paper sweep) that "
     "sets the objects apart, or the rig's sky itself (a grey as light as the objects); the "
     "light is the same either way, and environment_background overrides both",
     0, "sky"},
    {"highlight_rule", CFG_ENUM, OFF(highlight_rule), "3ds", 0, 0, highlights,
     "a .3ds material with shininess 0 % or shininess strength 0 % has no highlight (ks 0), as "
     "assimp reads it (Gouraud shading) and viewers show it, or ks is the specular colour "
     "times the strength whatever the shininess (a .3de ks sets it either way)",
     0, "stored"},
    {"tone_curve", CFG_ENUM, OFF(tone_curve), "sequence", 0, 0, curves,
     "-t: one Drago curve for all frames of the directory (adaptation and maximum from all "
     "of them: no pumping), or one per frame",
     0, "frame"},
    {"tone_adaptation", CFG_ENUM, OFF(tone_adaptation), "geometry", 0, 0, adaptations,
     "-t: adaptation and maximum luminance from the pixels that are not background "
     "(R_BACKGROUND of the frame, else black), or from all pixels",
     0, "all"},
    {"tone_max_percentile", CFG_REAL, OFF(tone_max_percentile), "100", 50, 100, NULL,
     "-t: Drago's maximum luminance is this percentile of the pixels' luminance (100: the "
     "brightest pixel)",
     0, NULL},
    {"exposure", CFG_REAL, OFF(exposure), "0", -30, 30, NULL,
     "-t: stops; the display values after the tone curve are multiplied by 2^exposure", 0, NULL},
    {"tone_operator", CFG_ENUM, OFF(tone_operator), "linear", 0, 0, operators,
     "-t: linear, a photograph's exposure: radiance over the frame's white level (R_WHITE, "
     "an incident-light meter reading), clipped; or drago03, Drago's adaptive logarithmic "
     "curve, as the thesis",
     0, "drago03"},
    {"output_encoding", CFG_ENUM, OFF(output_encoding), "srgb", 0, 0, outputs,
     "-t: JPEG values encoded by the sRGB curve (IEC 61966-2-1), or by 1/gamma_correction", 0,
     "gamma"},
    {"jpeg_hold", CFG_REAL, OFF(jpeg_hold), "0.5", 0, 4, NULL,
     "-t: a JPEG coefficient keeps its value of the frame before while it lies within 1/2 + "
     "this many quantizer steps of it (hysteresis), so that a change far below a step flips "
     "no rounding from frame to frame; each coefficient errs by at most 1/2 + this many steps; "
     "0: plain rounding",
     0, "0"},
};

#define NOPT ((int)(sizeof table / sizeof table[0]))

const cfg_info *cfg_table(int *n)
{
    *n = NOPT;
    return table;
}

static const cfg_info *lookup(const char *key)
{
    int i;
    for (i = 0; i < NOPT; i++)
        if (!strcmp(table[i].name, key))
            return &table[i];
    return NULL;
}

/* parses into the option without touching it on error */
static int parse_value(cfg_options *o, const cfg_info *c, const char *v, const char *where,
                       err_ctx *e)
{
    char *end;
    void *slot = (char *)o + c->offset;
    if (c->type == CFG_ENUM) {
        int i;
        for (i = 0; c->names[i]; i++)
            if (!strcmp(c->names[i], v)) {
                *(int *)slot = i;
                return 0;
            }
        {
            char list[512] = "";
            for (i = 0; c->names[i]; i++) {
                if (i)
                    strncat(list, ", ", sizeof list - strlen(list) - 1);
                strncat(list, c->names[i], sizeof list - strlen(list) - 1);
            }
            return err_set(e, "%s: bad value '%s' for %s (one of: %s)", where, v, c->name, list);
        }
    }
    errno = 0;
    if (!strcmp(c->dflt, "none") && !strcmp(v, "none") &&
        (c->type == CFG_REAL || c->type == CFG_VEC3)) {
        double *d = slot;
        d[0] = NAN;
        if (c->type == CFG_VEC3)
            d[1] = d[2] = NAN;
        return 0;
    }
    if (c->type == CFG_VEC3) {
        double x[3];
        const char *p = v;
        int k, n = 0;
        for (k = 0; k < 3; k++) {
            errno = 0;
            x[k] = strtod(p, &end);
            if (end == p || errno || !isfinite(x[k]))
                break;
            n++;
            if (*end != ',' || k == 2)
                break;
            p = end + 1;
        }
        if (n == 1 && !*end)
            x[1] = x[2] = x[0]; /* one number: all three */
        else if (n != 3 || *end)
            return err_set(e, "%s: bad value '%s' for %s (x,y,z or one number%s)", where, v,
                           c->name, strcmp(c->dflt, "none") ? "" : ", or none");
        for (k = 0; k < 3; k++)
            if (x[k] < c->min || x[k] > c->max)
                return err_set(e, "%s: value %g for %s is outside [%g, %g]", where, x[k], c->name,
                               c->min, c->max);
        memcpy(slot, x, sizeof x);
        return 0;
    }
    if (c->type == CFG_INT) {
        long x = strtol(v, &end, 10);
        if (end == v || *end || errno)
            return err_set(e, "%s: bad value '%s' for %s (an integer is needed)", where, v,
                           c->name);
        if (x < c->min || x > c->max)
            return err_set(e, "%s: value %ld for %s is outside [%.0f, %.0f]", where, x, c->name,
                           c->min, c->max);
        *(int *)slot = (int)x;
    } else {
        double x = strtod(v, &end);
        if (end == v || *end || errno || !isfinite(x))
            return err_set(e, "%s: bad value '%s' for %s (a number is needed)", where, v,
                           c->name);
        if (x < c->min || x > c->max)
            return err_set(e, "%s: value %g for %s is outside [%g, %g]", where, x, c->name,
                           c->min, c->max);
        *(double *)slot = x;
    }
    return 0;
}

void cfg_defaults(cfg_options *o)
{
    int i;
    err_ctx e;
    memset(o, 0, sizeof *o);
    err_init(&e, NULL, NULL);
    for (i = 0; i < NOPT; i++)
        parse_value(o, &table[i], table[i].dflt, "defaults", &e);
}

const char *cfg_profile_value(const cfg_info *c, int profile)
{
    return profile == PROFILE_THESIS && c->thesis_dflt ? c->thesis_dflt : c->dflt;
}

/* `profile P`: every option that depends on it takes P's value */
static void apply_profile(cfg_options *o)
{
    int i;
    err_ctx e;
    err_init(&e, NULL, NULL);
    for (i = 0; i < NOPT; i++)
        if (table[i].thesis_dflt)
            parse_value(o, &table[i], cfg_profile_value(&table[i], o->profile), "profile", &e);
}

int cfg_is_default(const cfg_options *o, const char *name)
{
    const cfg_info *c = lookup(name);
    cfg_options d;
    err_ctx e;
    if (!c)
        return 0;
    err_init(&e, NULL, NULL);
    d = *o;
    parse_value(&d, c, cfg_profile_value(c, o->profile), "profile", &e);
    return !memcmp((const char *)&d + c->offset, (const char *)o + c->offset,
                   c->type == CFG_VEC3   ? 3 * sizeof(double)
                   : c->type == CFG_REAL ? sizeof(double)
                                         : sizeof(int));
}

int cfg_set(cfg_options *o, const char *key, const char *value, const char *where, err_ctx *e)
{
    const cfg_info *c = lookup(key);
    if (!c)
        return err_set(e, "%s: unknown option '%s' (./r --help lists them)", where, key);
    if (parse_value(o, c, value, where, e))
        return -1;
    if (c->offset == OFF(profile))
        apply_profile(o);
    return 0;
}

int cfg_set_arg(cfg_options *o, const char *arg, err_ctx *e)
{
    char key[128];
    const char *eq = strchr(arg, '=');
    size_t n;
    if (!eq || eq == arg)
        return err_set(e, "--set %s: expected key=value", arg);
    n = (size_t)(eq - arg);
    if (n >= sizeof key)
        return err_set(e, "--set %s: key too long", arg);
    memcpy(key, arg, n);
    key[n] = 0;
    return cfg_set(o, key, eq + 1, "--set", e);
}

/* one line of a .cfg file: its words, the comment cut */
static int cfg_line(cfg_options *o, char *p, const char *where, err_ctx *e)
{
    char *key, *val, *q;
    if ((q = strchr(p, '#')) != NULL)
        *q = 0;
    if (!(key = fio_words(p, &val)))
        return 0;
    if (!*val)
        return err_set(e, "%s: option '%s' has no value", where, key);
    if (strpbrk(val, " \t"))
        return err_set(e, "%s: option '%s' has more than one value ('%s')", where, key, val);
    return cfg_set(o, key, val, where, e);
}

int cfg_load(cfg_options *o, const char *path, int must_exist, err_ctx *e)
{
    unsigned char *d;
    size_t n, pos = 0, col = 0;
    int lineno = 0, rc = fio_read(path, !must_exist, &d, &n, e);
    if (rc)
        return rc; /* 1: none there; -1: e says why (a directory, a FIFO, ...) */
    /* Windows Notepad starts a UTF-8 file with a byte-order mark: not part
     * of the first option's name; UTF-16 (its "Unicode") is no text here */
    if (n >= 3 && d[0] == 0xEF && d[1] == 0xBB && d[2] == 0xBF)
        pos = 3;
    else if (n >= 2 && ((d[0] == 0xFF && d[1] == 0xFE) || (d[0] == 0xFE && d[1] == 0xFF)))
        rc = err_set(e, "%s: saved as UTF-16; save it as UTF-8 or ASCII", path);
    while (pos < n && rc == 0) {
        char line[4096], where[512];
        int bad = fio_line(d, n, &pos, line, sizeof line, &col);
        snprintf(where, sizeof where, "%s:%d", path, ++lineno);
        if (bad == FIO_NUL)
            rc = err_set(e, "%s: a NUL byte at column %zu (not a text file?)", where, col);
        else if (bad == FIO_LONG)
            rc = err_set(e, "%s: line longer than %zu characters", where, sizeof line - 2);
        else
            rc = cfg_line(o, line, where, e);
    }
    free(d);
    return rc ? -1 : 0;
}

void cfg_format(const cfg_options *o, int i, char *buf, size_t n)
{
    const cfg_info *c = &table[i];
    const void *slot = (const char *)o + c->offset;
    if (c->type == CFG_ENUM)
        snprintf(buf, n, "%s", c->names[*(const int *)slot]);
    else if (c->type == CFG_INT)
        snprintf(buf, n, "%d", *(const int *)slot);
    else if (isnan(*(const double *)slot))
        snprintf(buf, n, "none");
    else if (c->type == CFG_VEC3)
        snprintf(buf, n, "%.17g,%.17g,%.17g", ((const double *)slot)[0],
                 ((const double *)slot)[1], ((const double *)slot)[2]);
    else
        snprintf(buf, n, "%.17g", *(const double *)slot);
}

void cfg_write_defaults(FILE *out)
{
    int i;
    fprintf(out, "# default.cfg: every option of the renderer with its default value.\n"
                 "# Read from the current directory, then <scene>.cfg beside the .3ds file,\n"
                 "# then --set key=value on the command line (thesis sec. 4.2.2).\n");
    for (i = 0; i < NOPT; i++) {
        const cfg_info *c = &table[i];
        fprintf(out, "\n# %s%s", c->help, c->thesis ? "" : " [extension]");
        if (c->thesis_dflt)
            fprintf(out, "\n#   profile thesis: %s", c->thesis_dflt);
        if (c->type == CFG_ENUM) {
            int j;
            fprintf(out, "\n#   values:");
            for (j = 0; c->names[j]; j++)
                fprintf(out, " %s", c->names[j]);
        }
        fprintf(out, "\n%s %s\n", c->name, c->dflt);
    }
}

const char *cfg_enum_name(const char *option, int value)
{
    const cfg_info *c = lookup(option);
    int i;
    if (!c || c->type != CFG_ENUM || value < 0)
        return "?";
    for (i = 0; c->names[i]; i++)
        if (i == value)
            return c->names[i];
    return "?";
}
