/* The render modes' descriptors (integrator.h): the one table, made from
 * cfg.h's list, the parameters resolved from the options once, the
 * frame's preparation around the integrator's hooks, and the options each
 * integrator leaves idle.  The descriptors themselves are in
 * integrator_direct.c, integrator_photon.c and integrator_pt.c. */
#include "integrator.h"

#include <stdio.h>
#include <string.h>

/* the table, one entry a mode at its value: a mode of the list whose
 * descriptor nobody defines does not link, an entry is never missing */
#define INTEGRATOR_ROW(name, descriptor) &descriptor,
static const integrator *const table[] = {CFG_RENDER_MODES(INTEGRATOR_ROW)};
#undef INTEGRATOR_ROW
#define NTABLE ((int)(sizeof table / sizeof table[0]))
/* the list makes the enum and the table alike: one entry per value */
typedef char integrator_table_size[NTABLE == CFG_NMODES ? 1 : -1];

const char *const integrator_pixel_keys[] = {"pixel_samples", "passes", NULL};

const integrator *integrator_get(const cfg_options *o)
{
    /* cfg_set takes only the option's names, so the value is an index of
     * the list; options made otherwise get no mode, never another one */
    return o->render_mode >= 0 && o->render_mode < NTABLE ? table[o->render_mode] : NULL;
}

void integrator_params_init(const integrator *ig, const cfg_options *o, int leave_out,
                            integrator_params *p)
{
    memset(p, 0, sizeof *p);
    surface_params_init(&p->surface, o);
    pt_params_init(&p->pt, o);
    photon_params_init(&p->photon, o, ig->first_hits, ig->gathers, leave_out);
}

mx_vec3 integrator_camera_ray(const scene_camera *cam, double tx, int w, int h, double x,
                              double y)
{
    /* the horizontal field of view spans the image's width (tx: the tangent
     * of its half, once per frame); rows run from the top (the up vector's
     * side) down */
    double ndx = (2 * x / w - 1) * tx, ndy = (1 - 2 * y / h) * tx * h / w;
    return mx_add(cam->forward, mx_add(mx_scale3(cam->right, ndx), mx_scale3(cam->up, ndy)));
}

/* --no-leave-out with an integrator that reads no photon maps: the maps
 * built all the same, so that what leaving them out saves can be measured */
static int unused_maps(const integrator_frame_in *in, integrator_frame_stats *st, err_ctx *e)
{
    photon_maps unused;
    photon_params p = in->p->photon;
    p.threads = in->threads > 1 ? in->threads : 1;
    if (photon_build(in->sf.s, in->sf.fr, &p, in->seed, in->frame, in->sf.cancel, &unused, e))
        return -1;
    st->photon_seconds += unused.seconds;
    st->photons_global = (long)unused.global.n;
    st->photons_caustic = (long)unused.caustic.n;
    st->emitted_global = unused.emitted_global;
    st->emitted_caustic = unused.emitted_caustic;
    st->maps_traced++;
    photon_release(&unused);
    return 0;
}

int integrator_prepare(const integrator *ig, const integrator_frame_in *in, integrator_frame *f,
                       err_ctx *e)
{
    memset(f, 0, sizeof *f);
    f->par = *in->p;
    f->x.sf = in->sf;
    f->x.p = &f->par;
    f->sampler = SAMPLER_INDEPENDENT;
    f->st.maps_source = in->frame;
    if (!in->p->photon.leave_out && !ig->photon_maps && unused_maps(in, &f->st, e))
        return -1;
    return ig->prepare ? ig->prepare(in, f, e) : 0;
}

void integrator_release(const integrator *ig, integrator_frame *f)
{
    if (ig->release)
        ig->release(f);
}

int integrator_pass(const integrator *ig, const integrator_frame_in *in, integrator_frame *f,
                    int pass, err_ctx *e)
{
    return ig->pass ? ig->pass(in, f, pass, e) : 0;
}

int integrator_gathers(const integrator *ig)
{
    return ig->gathers;
}

/* 1 when ig's descriptor reads the option list `keys` */
static int reads_list(const integrator *ig, const char *const *keys)
{
    int i;
    for (i = 0; ig->reads && ig->reads[i]; i++)
        if (ig->reads[i] == keys)
            return 1;
    return 0;
}

/* the names of the integrators for which has(table[i]) or, without has,
 * whose descriptor reads `keys`, joined for a message */
static void names_of(int (*has)(const integrator *ig), const char *const *keys, char *out,
                     size_t n)
{
    int i, k = 0, count = 0;
    size_t len = 0;
    for (i = 0; i < NTABLE; i++)
        count += has ? has(table[i]) != 0 : reads_list(table[i], keys);
    if (n)
        out[0] = 0;
    for (i = 0; i < NTABLE && len < n; i++)
        if (has ? has(table[i]) : reads_list(table[i], keys)) {
            k++;
            len += (size_t)snprintf(out + len, n - len, "%s%s",
                                    k == 1       ? ""
                                    : k == count ? " and "
                                                 : ", ",
                                    table[i]->name);
        }
}

void integrator_names(int (*has)(const integrator *ig), char *out, size_t n)
{
    names_of(has, NULL, out, n);
}

/* How the idle options are explained, and in which order they are
 * reported: by the option list that holds them (declared beside the
 * *_params_init that reads it), `names` the integrators whose descriptors
 * read that list.  needs_filter: the list's options do something only
 * with a temporal filter (2: with bilateral 1 too).  One option set away
 * from its default where it does nothing is a warning, for such a
 * setting usually means the user expects an effect. */
static const struct {
    const char *const *keys;
    const char *why; /* a format of `names` (which it may leave out) */
    int needs_filter;
} lists[] = {
    {integrator_pixel_keys,
     "it renders path_samples paths per pixel, each through a point of the pixel by its "
     "sampler",
     0},
    {pt_keys, "only %s traces paths; this mode takes pixel_samples", 0},
    {photon_keys, "only %s use photon maps", 0},
    {photon_filter_keys, "only %s use photon maps", 1},
    {photon_bilateral_keys, "only %s use photon maps", 2},
    {photon_gather_keys, "only %s gathers", 0},
};

#define NLISTS ((int)(sizeof lists / sizeof lists[0]))

/* the warnings for the options of list `keys`, explained by why */
static void idle_list(const integrator *ig, const cfg_options *o, const char *const *keys,
                      const char *why_format, int needs_filter, err_ctx *e)
{
    int j, k, n, read = reads_list(ig, keys);
    const cfg_info *t = cfg_table(&n);
    char names[200], why[300];
    names_of(NULL, keys, names, sizeof names);
    snprintf(why, sizeof why, why_format, names);
    for (j = 0; keys[j]; j++) {
        char v[64];
        for (k = 0; k < n && strcmp(t[k].name, keys[j]); k++)
            ;
        if (k == n || cfg_is_default(o, t[k].name))
            continue;
        cfg_format(o, k, v, sizeof v);
        if (!read)
            err_warn(e, "%s %s does nothing in %s: %s", t[k].name, v, ig->name, why);
        else if (needs_filter && o->temporal_filter_type == TEMPORAL_FILTER_NONE)
            err_warn(e, "%s %s does nothing with temporal_filter_type TEMPORAL_FILTER_NONE",
                     t[k].name, v);
        else if (needs_filter == 2 && !o->bilateral)
            err_warn(e, "%s %s does nothing with bilateral 0", t[k].name, v);
    }
}

/* 1 when list `keys` is lists[]'s, or an earlier descriptor's than
 * table[d]'s entry r */
static int seen_list(const char *const *keys, int d, int r)
{
    int i, q;
    for (i = 0; i < NLISTS; i++)
        if (lists[i].keys == keys)
            return 1;
    for (i = 0; i <= d; i++)
        for (q = 0; table[i]->reads && table[i]->reads[q] && (i < d || q < r); q++)
            if (table[i]->reads[q] == keys)
                return 1;
    return 0;
}

/* 1 when `name` is in list `keys` */
static int in_list(const char *const *keys, const char *name)
{
    int j;
    for (j = 0; keys[j]; j++)
        if (!strcmp(keys[j], name))
            return 1;
    return 0;
}

int integrator_option_idle(const integrator *ig, const cfg_options *o, const char *name)
{
    int i, q;
    for (i = 0; i < NLISTS; i++)
        if (in_list(lists[i].keys, name))
            return !reads_list(ig, lists[i].keys) ||
                   (lists[i].needs_filter && o->temporal_filter_type == TEMPORAL_FILTER_NONE) ||
                   (lists[i].needs_filter == 2 && !o->bilateral);
    for (i = 0; i < NTABLE; i++)
        for (q = 0; table[i]->reads && table[i]->reads[q]; q++)
            if (in_list(table[i]->reads[q], name))
                return !reads_list(ig, table[i]->reads[q]);
    return 0; /* read by every integrator, or by the layers under them */
}

void integrator_idle_options(const integrator *ig, const cfg_options *o, err_ctx *e)
{
    int i, q;
    for (i = 0; i < NLISTS; i++)
        idle_list(ig, o, lists[i].keys, lists[i].why, lists[i].needs_filter, e);
    /* a list no row above explains (a new integrator's): after them */
    for (i = 0; i < NTABLE; i++)
        for (q = 0; table[i]->reads && table[i]->reads[q]; q++)
            if (!seen_list(table[i]->reads[q], i, q))
                idle_list(ig, o, table[i]->reads[q], "only %s read it", 0, e);
}
