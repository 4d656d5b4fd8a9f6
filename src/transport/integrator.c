/* The render modes' descriptors (integrator.h): the one table, the
 * parameters resolved from the options once, and the options each
 * integrator leaves idle. */
#include "integrator.h"

#include <stdio.h>
#include <string.h>

#include "shade.h"

static void direct_light(const integrator_ctx *x, mx_vec3 org, mx_vec3 dir, double out[3],
                         surface_counters *c, sampler *smp)
{
    shade_radiance(&x->sf, org, dir, out, c, &smp->r);
}

static void photons_fast(const integrator_ctx *x, mx_vec3 org, mx_vec3 dir, double out[3],
                         surface_counters *c, sampler *smp)
{
    photon_fast_radiance(&x->sf, &x->p->photon, x->win, org, dir, out, c, &smp->r);
}

static void photons_gather(const integrator_ctx *x, mx_vec3 org, mx_vec3 dir, double out[3],
                           surface_counters *c, sampler *smp)
{
    photon_gather_radiance(&x->sf, &x->p->photon, x->win, org, dir, out, c, &smp->r);
}

static void path_tracing(const integrator_ctx *x, mx_vec3 org, mx_vec3 dir, double out[3],
                         surface_counters *c, sampler *smp)
{
    pt_radiance(&x->sf, &x->p->pt, org, dir, out, c, smp);
}

#define MODE(m) m, #m
static const integrator table[] = {
    /* thesis ch. 1: direct light, mirrors and glass */
    {MODE(RM_DIRECT_LIGHT), 0, 0, 0, 0, "RM_DIRECT_LIGHT computes direct light only",
     direct_light},
    /* sec. 3.4: the global map read directly */
    {MODE(RM_MONTE_CARLO_FAST), 1, 0, 0, 0, NULL, photons_fast},
    /* sec. 3.5: final gathering into a global map of first hits too */
    {MODE(RM_MONTE_CARLO), 1, 1, 1, 0, NULL, photons_gather},
    /* sec. 2.8: the reference */
    {MODE(RM_PATH_TRACING), 0, 0, 0, 1, "RM_PATH_TRACING uses no photon maps", path_tracing},
};
#define NTABLE ((int)(sizeof table / sizeof table[0]))

const integrator *integrator_get(const cfg_options *o)
{
    int i;
    for (i = 0; i < NTABLE - 1 && table[i].mode != o->render_mode; i++)
        ;
    return &table[i]; /* cfg_set takes only the option's names: each has its entry */
}

void integrator_params_init(const integrator *ig, const cfg_options *o, int leave_out,
                            integrator_params *p)
{
    memset(p, 0, sizeof *p);
    surface_params_init(&p->surface, o);
    pt_params_init(&p->pt, o);
    photon_params_init(&p->photon, o, ig->first_hits, ig->gathers, leave_out);
}

int integrator_has_maps(const integrator *ig)
{
    return ig->photon_maps;
}
int integrator_gathers(const integrator *ig)
{
    return ig->gathers;
}
int integrator_traces_paths(const integrator *ig)
{
    return ig->paths;
}
static int integrator_takes_pixel_samples(const integrator *ig)
{
    return !ig->paths;
}

void integrator_names(int (*has)(const integrator *ig), char *out, size_t n)
{
    int i, k = 0, count = 0;
    size_t len = 0;
    for (i = 0; i < NTABLE; i++)
        count += has(&table[i]) != 0;
    if (n)
        out[0] = 0;
    for (i = 0; i < NTABLE && len < n; i++)
        if (has(&table[i])) {
            k++;
            len += (size_t)snprintf(out + len, n - len, "%s%s",
                                    k == 1       ? ""
                                    : k == count ? " and "
                                                 : ", ",
                                    table[i].name);
        }
}

/* The options only some integrators read, by what reads them, and when
 * needs_filter only with a temporal filter (needs_filter 2: with bilateral
 * 1 too): one set away from its default where it does nothing is a
 * warning, for such a setting usually means the user expects an effect. */
enum { FOR_SAMPLES, FOR_PATHS, FOR_MAPS, FOR_GATHERING };
static const struct {
    const char *name;
    int reader; /* FOR_*: what reads it */
    int needs_filter;
} idle[] = {
    {"pixel_samples", FOR_SAMPLES, 0},
    {"path_samples", FOR_PATHS, 0},
    {"sampler", FOR_PATHS, 0},
    {"pt_mirror_nee", FOR_PATHS, 0},
    {"pt_split", FOR_PATHS, 0},
    {"max_photon_count", FOR_MAPS, 0},
    {"estimate_photon_count", FOR_MAPS, 0},
    {"max_caustic_photon_count", FOR_MAPS, 0},
    {"estimate_caustic_photon_count", FOR_MAPS, 0},
    {"kernel_type", FOR_MAPS, 0},
    {"max_search_dist", FOR_MAPS, 0},
    {"caustic_reflection", FOR_MAPS, 0},
    {"temporal_filter_type", FOR_MAPS, 0},
    {"temporal_filter_size", FOR_MAPS, 1},
    {"temporal_filter_alpha", FOR_MAPS, 1},
    {"temporal_filter_back", FOR_MAPS, 1},
    {"temporal_filter_forward", FOR_MAPS, 1},
    {"temporal_filter_noise", FOR_MAPS, 1},
    {"bilateral", FOR_MAPS, 1},
    {"bilateral_weight", FOR_MAPS, 2},
    {"final_gather_diffuse_samples", FOR_GATHERING, 0},
    {"final_gather_specular_samples", FOR_GATHERING, 0},
    {"precompute_irradiance", FOR_GATHERING, 0},
};

/* 1 when the readers of kind `reader` include ig; why they are */
static int reads(int reader, const integrator *ig, char *why, size_t n)
{
    static int (*const has[])(const integrator *) = {integrator_takes_pixel_samples,
                                                     integrator_traces_paths, integrator_has_maps,
                                                     integrator_gathers};
    char names[200];
    integrator_names(has[reader], names, sizeof names);
    if (reader == FOR_SAMPLES)
        snprintf(why, n,
                 "it renders path_samples paths per pixel, each through a point of the "
                 "pixel by its sampler");
    else if (reader == FOR_PATHS)
        snprintf(why, n, "only %s traces paths; this mode takes pixel_samples", names);
    else if (reader == FOR_MAPS)
        snprintf(why, n, "only %s use photon maps", names);
    else
        snprintf(why, n, "only %s gathers", names);
    return has[reader](ig);
}

void integrator_idle_options(const integrator *ig, const cfg_options *o, err_ctx *e)
{
    int i, k, n;
    const cfg_info *t = cfg_table(&n);
    for (i = 0; i < (int)(sizeof idle / sizeof idle[0]); i++) {
        char v[64], why[300];
        for (k = 0; k < n && strcmp(t[k].name, idle[i].name); k++)
            ;
        if (k == n || cfg_is_default(o, t[k].name))
            continue;
        cfg_format(o, k, v, sizeof v);
        if (!reads(idle[i].reader, ig, why, sizeof why))
            err_warn(e, "%s %s does nothing in %s: %s", t[k].name, v, ig->name, why);
        else if (idle[i].needs_filter && o->temporal_filter_type == TEMPORAL_FILTER_NONE)
            err_warn(e, "%s %s does nothing with temporal_filter_type TEMPORAL_FILTER_NONE",
                     t[k].name, v);
        else if (idle[i].needs_filter == 2 && !o->bilateral)
            err_warn(e, "%s %s does nothing with bilateral 0", t[k].name, v);
    }
}
