/* The settings digest (render.h's render_digest): a hash of what a frame's
 * pixels, or a frame's photon maps, depend on, so that --resume, --join,
 * --load-photons and --photons-only --resume can tell a file made by this
 * run's settings from one made by other settings, on any machine. */
#include "render_scene.h"

#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fio.h"

/* The options that change no pixel of a frame file: tone mapping (-t
 * reads them, the renderer does not) and the files' format (which file
 * is there is looked at by name). */
static const char *const frame_free[] = {"gamma_correction",
                                         "tone_mapper",
                                         "output_format",
                                         "tone_curve",
                                         "tone_adaptation",
                                         "exposure",
                                         "tone_max_percentile",
                                         "output_encoding",
                                         "tone_operator",
                                         "jpeg_hold",
                                         NULL};

/* ... and, beside those, the options that change no photon of a frame's
 * maps: how camera rays sample a pixel, the path tracer, final gathering,
 * the temporal filter (a map file holds its own frame's maps, whatever
 * window reads it), what camera rays see when they leave the scene, and
 * shadow rays (photons cast none), and the camera rays' recursion and
 * weight cutoff (photon paths end at MAX_BOUNCES and by roulette).
 * Everything else counts.  Tested: changing any of these leaves the
 * photon files' bytes as they are (tests/cli/test_hostile.py). */
static const char *const photon_free[] = {"pixel_samples",
                                          "passes",
                                          "ppm_alpha",
                                          "adaptive_sampling",
                                          "path_samples",
                                          "sampler",
                                          "pt_mirror_nee",
                                          "pt_split",
                                          "max_radiance",
                                          "background",
                                          "environment_background",
                                          "shadow_ray_samples",
                                          "final_gather_diffuse_samples",
                                          "final_gather_specular_samples",
                                          "temporal_filter_type",
                                          "temporal_filter_size",
                                          "temporal_filter_alpha",
                                          "temporal_filter_back",
                                          "temporal_filter_forward",
                                          "temporal_filter_noise",
                                          "bilateral",
                                          "bilateral_weight",
                                          "recursion",
                                          "ray_weight_cutoff",
                                          NULL};

/* ... and, unless irradiance is precomputed (and stored with the maps),
 * the density estimate's options: the photons are the same for any
 * estimate read from them, and tuning the estimate is why maps are kept */
static const char *const estimate_options[] = {"estimate_photon_count",
                                               "estimate_caustic_photon_count", "kernel_type",
                                               "max_search_dist", NULL};

/* The camera reaches the photons only through the lights a file without
 * lights gets (the omni at the camera, the studio rig placed from it):
 * with its own lights, neither the camera (--camera, the camera_*
 * options) nor the resolution (whose aspect frames a default camera)
 * changes a photon, and maps traced once serve renders of any size. */
static const char *const camera_options[] = {"res_x",           "res_y",         "default_camera",
                                             "camera_position", "camera_target", "camera_fov",
                                             "camera_lens",     "camera_roll",   NULL};

static int listed(const char *const *list, const char *name)
{
    for (; *list; list++)
        if (!strcmp(*list, name))
            return 1;
    return 0;
}

/* 64-bit FNV-1a (Fowler, Noll, Vo): not a defence against forgery, which
 * the digest is not for, but a change of any byte changes it */
#define FNV_OFFSET 0xcbf29ce484222325ull
#define FNV_PRIME 0x100000001b3ull

static uint64_t fnv(uint64_t h, const void *data, size_t n)
{
    const unsigned char *p = data;
    size_t i;
    for (i = 0; i < n; i++)
        h = (h ^ p[i]) * FNV_PRIME;
    return h;
}

/* a NUL-ended record: "name\0" keeps "ab"+"c" from "a"+"bc" */
static uint64_t fnv_str(uint64_t h, const char *s)
{
    return fnv(h, s, strlen(s) + 1);
}

/* a file's bytes, tagged with its role (not its name: a scene copied to
 * another machine or folder keeps its digest); a file that is not there
 * is hashed as missing, one that cannot be read is an error */
static int fnv_file(uint64_t *h, const char *role, const char *path, err_ctx *e)
{
    unsigned char *d = NULL;
    size_t n = 0;
    int rc = fio_read(path, 1, &d, &n, e);
    char len[32];
    if (rc < 0)
        return -1;
    *h = fnv_str(*h, role);
    if (rc == 1) {
        *h = fnv_str(*h, "(none)");
        return 0;
    }
    snprintf(len, sizeof len, "%zu", n);
    *h = fnv(fnv_str(*h, len), d, n);
    free(d);
    return 0;
}

int render_digest_init(render_scene *s, const char *path, const cfg_options *opt,
                       const render_load_options *lo, err_ctx *e)
{
    uint64_t h = FNV_OFFSET, c;
    const char *cam;
    char tde[4200], value[256];
    const cfg_info *t;
    int i, n, lit_from_camera = 0;
    /* the inputs: the scene, its .3de, the textures the materials loaded */
    if (fnv_file(&h, "3ds", path, e))
        return -1;
    if (render_sibling(path, ".3de", tde, sizeof tde) == 0 && fnv_file(&h, "3de", tde, e))
        return -1;
    for (i = 0; i < s->sc.nmats; i++)
        if (tex_loaded(&s->sc.mats[i].tex) && fnv_file(&h, "texture", s->sc.mats[i].texture, e))
            return -1;
    for (i = 0; i < s->sc.nlights; i++)
        lit_from_camera |= s->sc.lights[i].rig != SCENE_RIG_NONE;
    h = fnv_str(h, lo && lo->no_leave_out ? "no_leave_out" : "leave_out");
    if (s->is_auto) { /* RM_AUTO: what its pilot chose (it read --target-error too) */
        char how[400];
        render_auto_line(s, how, sizeof how);
        h = fnv_str(h, how);
        for (i = 0; s->pilot.light_off && i < s->sc.nlights + s->sc.nareas + 1; i++)
            h = fnv_str(h, s->pilot.light_off[i] ? "off" : "on");
    }
    /* the camera: the photons' digest takes it where the lights follow it;
     * the one chosen, so that --camera naming the first is no other */
    cam = render_camera_name(s);
    c = fnv_str(fnv_str(FNV_OFFSET, "camera"), cam ? cam : "(default)");
    s->digest_photons = lit_from_camera ? fnv(h, &c, sizeof c) : h;
    h = fnv(h, &c, sizeof c);
    /* the options: the photons' digest leaves out those that change no
     * photon, the frames' those that change no pixel (tone mapping's and
     * those the mode does not read) */
    t = cfg_table(&n);
    for (i = 0; i < n; i++) {
        if (listed(frame_free, t[i].name))
            continue;
        cfg_format(opt, i, value, sizeof value);
        if (!listed(photon_free, t[i].name) &&
            (lit_from_camera || !listed(camera_options, t[i].name)) &&
            (s->par.photon.precompute || !listed(estimate_options, t[i].name)))
            s->digest_photons = fnv_str(fnv_str(s->digest_photons, t[i].name), value);
        /* an option that does nothing in this mode changes no pixel:
         * --resume with max_photon_count set in RM_DIRECT_LIGHT (which
         * warns that it does nothing) takes the frames made without it */
        if (!integrator_option_idle(s->ig, opt, t[i].name))
            h = fnv_str(fnv_str(h, t[i].name), value);
    }
    s->digest_frame = h;
    return 0;
}

uint64_t render_digest_value(const render_scene *s, unsigned long seed, int photons)
{
    char sd[32];
    uint64_t h = photons ? s->digest_photons : s->digest_frame;
    snprintf(sd, sizeof sd, "%lu", seed);
    return fnv_str(fnv_str(h, "seed"), sd);
}

void render_digest(const render_scene *s, unsigned long seed, int photons,
                   char out[RENDER_DIGEST_HEX])
{
    snprintf(out, RENDER_DIGEST_HEX, "%016llx",
             (unsigned long long)render_digest_value(s, seed, photons));
}

void render_frame_settings(const render_scene *s, unsigned long seed, img_meta *m)
{
    const char *cam = render_camera_name(s);
    char digest[RENDER_DIGEST_HEX];
    render_digest(s, seed, 0, digest);
    img_meta_set(m, "R_MODE", "%s", s->ig->name);
    if (s->is_auto) { /* the mode RM_AUTO chose, and the parts it kept */
        char how[400];
        render_auto_line(s, how, sizeof how);
        img_meta_set(m, "R_AUTO", "%s", how + strlen("RM_AUTO: "));
    }
    img_meta_set(m, "R_PROFILE", "%s", cfg_enum_name("profile", s->opt.profile));
    img_meta_set(m, "R_RESOLUTION", "%dx%d", s->res_x, s->res_y);
    img_meta_set(m, "R_SEED", "%lu", seed);
    img_meta_set(m, "R_CAMERA", "%s", cam ? cam : "(default)");
    img_meta_set(m, "R_DIGEST", "%s", digest);
}

/* the keys of a frame's metadata that name its settings, the digest last
 * (it says that something differs; the others say what) */
static const char *const settings_keys[] = {"R_MODE", "R_PROFILE", "R_RESOLUTION",
                                            "R_SEED", "R_CAMERA",  "R_DIGEST",
                                            NULL};

int render_settings_differ(const img_meta *want, const img_meta *have, char *out, size_t n)
{
    int k, differ = 0;
    size_t len = 0;
    if (n)
        out[0] = 0;
    for (k = 0; settings_keys[k]; k++) {
        const char *a = img_meta_get(want, settings_keys[k]);
        const char *b = img_meta_get(have, settings_keys[k]);
        if (!a || (b && !strcmp(a, b)))
            continue;
        /* the digest alone only when nothing named differs */
        if (!strcmp(settings_keys[k], "R_DIGEST") && differ && b)
            break;
        if (len < n)
            len += (size_t)snprintf(out + len, n - len, "%s%s %s, this run's %s",
                                    differ ? "; " : "", settings_keys[k], b ? b : "(none)", a);
        differ = 1;
    }
    return differ;
}

int render_frame_match(const render_scene *s, unsigned long seed, const char *path, err_ctx *e)
{
    img_meta want, have;
    char why[1024];
    err_ctx quiet;
    struct stat st;
    if (stat(path, &st) || !S_ISREG(st.st_mode))
        return 0;
    err_init(&quiet, NULL, NULL);
    if (img_read_meta(path, &have, &quiet)) {
        err_warn(e, "%s: damaged (%s); rendered again", path, quiet.msg);
        return 0;
    }
    memset(&want, 0, sizeof want);
    render_frame_settings(s, seed, &want);
    if (!render_settings_differ(&want, &have, why, sizeof why))
        return 1;
    return err_set(e, "%s: rendered with other settings (%s)", path, why);
}

int render_photons_match(const render_scene *s, unsigned long seed, const char *path, err_ctx *e)
{
    unsigned char head[PHOTON_HEADER];
    uint64_t had, want = render_digest_value(s, seed, 1);
    size_t got;
    struct stat st;
    FILE *fp;
    if (stat(path, &st) || !S_ISREG(st.st_mode))
        return 0;
    fp = fopen(path, "rb");
    if (!fp)
        return err_set(e, "%s: cannot read: %s", path, strerror(errno));
    got = fread(head, 1, sizeof head, fp);
    fclose(fp);
    if (photon_file_digest(head, got, &had)) {
        err_warn(e, "%s: not a photon file of this version; traced again", path);
        return 0;
    }
    if (had == want)
        return 1;
    return err_set(e,
                   "%s: traced with other settings (settings digest %016llx, this run's "
                   "%016llx: another scene, .3de, texture, seed or photon option)",
                   path, (unsigned long long)had, (unsigned long long)want);
}
