/* Scene assembly (materials, area lights, camera choice, the leave-out
 * analysis) and the --info report. */
#include "render.h"

#include <ctype.h>
#include <dirent.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mx.h"
#include "tde.h"
#include "tds.h"

#define LEFT_MAX 16

typedef struct {
    char name[TDS_NAME_MAX];
    double kd[3], ks[3], kt[3], kr[3], ri, ns;
    double emit[3];       /* radiant exitance of a 'lom' area light */
    int is_light;
    int two_sided;
    char texture[TDS_PATH_MAX]; /* resolved path, empty when none or missing */
    char texture_name[TDS_PATH_MAX];
    int used;             /* some face uses it */
} rd_material;

typedef struct {
    const char *what;
    char why[256];
} rd_left_out;

struct rd_scene {
    tds_file *tds;
    tde_file *tde;
    cfg_options opt;
    rd_material *mats;  /* tds->nmaterials entries, then the default material */
    int nmats;
    int camera;         /* index into tds->cameras, or TDS_NONE: default camera */
    tds_camera default_camera;
    rd_left_out left[LEFT_MAX];
    int nleft;
};

void rd_base_name(const char *path, char *out, size_t n)
{
    const char *b = strrchr(path, '/'), *dot;
    size_t len;
    b = b ? b + 1 : path;
    dot = strrchr(b, '.');
    len = dot && dot != b ? (size_t)(dot - b) : strlen(b);
    if (len >= n)
        len = n - 1;
    memcpy(out, b, len);
    out[len] = 0;
}

void rd_sibling(const char *path, const char *ext, char *out, size_t n)
{
    const char *b = strrchr(path, '/'), *dot;
    size_t len;
    b = b ? b + 1 : path;
    dot = strrchr(b, '.');
    len = dot && dot != b ? (size_t)(dot - path) : strlen(path);
    snprintf(out, n, "%.*s%s", (int)len, path, ext);
}

/* texture next to the .3ds, matched case-insensitively (3D Studio ran on
 * DOS: names in files rarely match the case on disk) */
static int find_texture(const char *scene, const char *name, char *out, size_t n)
{
    char dir[TDS_PATH_MAX * 4];
    const char *slash = strrchr(scene, '/'), *base = name;
    DIR *d;
    struct dirent *de;
    const char *s;
    /* only the file's own name counts: DOS paths in files point nowhere */
    for (s = name; *s; s++)
        if (*s == '/' || *s == '\\')
            base = s + 1;
    if (!*base)
        return 0;
    if (slash)
        snprintf(dir, sizeof dir, "%.*s", (int)(slash - scene), scene);
    else
        snprintf(dir, sizeof dir, ".");
    d = opendir(dir);
    if (!d)
        return 0;
    while ((de = readdir(d)) != NULL) {
        const char *a = de->d_name, *b = base;
        while (*a && *b && tolower((unsigned char)*a) == tolower((unsigned char)*b)) {
            a++;
            b++;
        }
        if (!*a && !*b) {
            if ((size_t)snprintf(out, n, "%s/%s", dir, de->d_name) >= n)
                break; /* a path too long to hold is as good as missing */
            closedir(d);
            return 1;
        }
    }
    closedir(d);
    return 0;
}

static void add_left(rd_scene *s, const char *what, const char *why)
{
    if (s->nleft < LEFT_MAX) {
        s->left[s->nleft].what = what;
        snprintf(s->left[s->nleft].why, sizeof s->left[s->nleft].why, "%s", why);
        s->nleft++;
    }
}

static void build_material(rd_scene *s, rd_material *m, const tds_material *t)
{
    int c;
    if (t) {
        snprintf(m->name, sizeof m->name, "%s", t->name);
        for (c = 0; c < 3; c++) {
            m->kd[c] = t->diffuse[c];
            m->ks[c] = t->specular[c] * t->shin_strength;
            m->kt[c] = t->transparency;
            m->kr[c] = t->refl.present ? t->refl.amount : 0.0;
        }
        m->ns = pow(2.0, t->shininess * 100.0 / 10.0); /* 0% -> 1, 100% -> 1024 */
        m->two_sided = t->two_sided;
        if (t->tex1.present && t->tex1.file[0])
            snprintf(m->texture_name, sizeof m->texture_name, "%s", t->tex1.file);
    } else {
        snprintf(m->name, sizeof m->name, "%s", "(default)");
        for (c = 0; c < 3; c++)
            m->kd[c] = 0.588235; /* 3D Studio's default grey */
        m->ns = 1;
    }
    m->ri = s->opt.refraction_index;
}

/* eq. 1.5, 1.9, 1.10: where kd + ks + kt + kr exceeds 1 on a channel, kd
 * and ks shrink so that the sum is 1 (kt + kr alone above 1 shrink too) */
static void conserve_energy(rd_material *m)
{
    int c;
    for (c = 0; c < 3; c++) {
        double tr = m->kt[c] + m->kr[c], dk = m->kd[c] + m->ks[c];
        if (tr > 1) {
            m->kt[c] /= tr;
            m->kr[c] /= tr;
            tr = 1;
        }
        if (dk + tr > 1 && dk > 0) {
            double f = (1 - tr) / dk;
            m->kd[c] *= f;
            m->ks[c] *= f;
        }
    }
}

static int find_mat(const rd_scene *s, const char *name)
{
    int i;
    for (i = 0; i < s->tds->nmaterials; i++)
        if (!strcmp(s->mats[i].name, name))
            return i;
    return TDS_NONE;
}

/* a camera that frames the bounding box of the file's vertices, seen from
 * the front (-y) and a little above, as 3D Studio's user view would */
static void frame_scene(rd_scene *s)
{
    const tds_file *f = s->tds;
    mx_vec3 lo = mx_v3(1e300, 1e300, 1e300), hi = mx_v3(-1e300, -1e300, -1e300), c, dir;
    double r;
    int i;
    uint32_t v;
    for (i = 0; i < f->nmeshes; i++)
        for (v = 0; v < f->meshes[i].nverts; v++) {
            const float *p = f->meshes[i].verts[v];
            lo = mx_v3(fmin(lo.x, p[0]), fmin(lo.y, p[1]), fmin(lo.z, p[2]));
            hi = mx_v3(fmax(hi.x, p[0]), fmax(hi.y, p[1]), fmax(hi.z, p[2]));
        }
    if (lo.x > hi.x)
        lo = hi = mx_v3(0, 0, 0);
    c = mx_scale3(mx_add(lo, hi), 0.5);
    r = 0.5 * mx_len(mx_sub(hi, lo));
    if (!(r > 0))
        r = 1;
    dir = mx_norm(mx_v3(0, -1, 0.35));
    memset(&s->default_camera, 0, sizeof s->default_camera);
    snprintf(s->default_camera.name, sizeof s->default_camera.name, "(default)");
    s->default_camera.lens = 50;                       /* 48 degrees */
    s->default_camera.target = c;
    s->default_camera.position = mx_add(c, mx_scale3(dir, 1.1 * r / tan(24.0 * MX_PI / 180)));
}

static void analyse(rd_scene *s)
{
    const cfg_options *o = &s->opt;
    int i, specular = 0, lights = 0, point = 0;
    for (i = 0; i < s->nmats; i++) {
        const rd_material *m = &s->mats[i];
        int c;
        if (!m->used)
            continue;
        for (c = 0; c < 3; c++)
            if (m->ks[c] > 0 || m->kr[c] > 0 || m->kt[c] > 0)
                specular = 1;
        if (m->is_light)
            lights = 1;
    }
    for (i = 0; i < s->tds->nlights; i++)
        if (!s->tds->lights[i].off)
            point = 1;
    if (o->render_mode == RM_DIRECT_LIGHT || o->render_mode == RM_PATH_TRACING) {
        add_left(s, "global photon map", o->render_mode == RM_DIRECT_LIGHT
                                             ? "RM_DIRECT_LIGHT computes direct light only"
                                             : "RM_PATH_TRACING uses no photon maps");
        add_left(s, "caustic photon map", o->render_mode == RM_DIRECT_LIGHT
                                              ? "RM_DIRECT_LIGHT computes direct light only"
                                              : "RM_PATH_TRACING uses no photon maps");
    } else if (!specular) {
        add_left(s, "caustic photon map",
                 "no surface the lights can reach is specular, mirroring or transparent");
    }
    if (o->render_mode != RM_MONTE_CARLO)
        add_left(s, "final gathering", "only RM_MONTE_CARLO gathers");
    if (!lights)
        add_left(s, "area-light sampling", "no 'lom' line names a material that a face uses");
    if (!point)
        add_left(s, "point-light shadow rays", "the scene has no omni or spot light that is on");
    for (i = 0; i < s->nmats; i++)
        if (s->mats[i].texture_name[0] && !s->mats[i].used) {
            add_left(s, "texture decoding", "some textured materials are used by no face");
            break;
        }
}

int rd_load(const char *path, const cfg_options *opt, const rd_load_options *lo, rd_scene **out,
            err_ctx *e)
{
    rd_scene *s;
    char tdepath[TDS_PATH_MAX + 8];
    int i, rc;
    *out = NULL;
    s = calloc(1, sizeof *s);
    if (!s)
        return err_set(e, "%s: out of memory", path);
    s->opt = *opt;
    if (tds_load(path, &s->tds, e)) {
        free(s);
        return -1;
    }
    rd_sibling(path, ".3de", tdepath, sizeof tdepath);
    rc = tde_load(tdepath, &s->tde, e);
    if (rc < 0) {
        rd_free(s);
        return -1;
    }
    s->nmats = s->tds->nmaterials + 1;
    s->mats = calloc((size_t)s->nmats, sizeof *s->mats);
    if (!s->mats) {
        rd_free(s);
        return err_set(e, "%s: out of memory", path);
    }
    for (i = 0; i < s->tds->nmaterials; i++)
        build_material(s, &s->mats[i], &s->tds->materials[i]);
    build_material(s, &s->mats[s->nmats - 1], NULL);
    if (s->tde) {
        for (i = 0; i < s->tde->nmats; i++) {
            const tde_material *t = &s->tde->mats[i];
            int m = find_mat(s, t->material);
            if (m == TDS_NONE) {
                err_warn(e, "%s:%d: material '%s' is not in %s; its 'mat' block is ignored",
                         tdepath, t->line, t->material, path);
                continue;
            }
            if (t->set & TDE_KD)
                memcpy(s->mats[m].kd, t->kd, sizeof t->kd);
            if (t->set & TDE_KS)
                memcpy(s->mats[m].ks, t->ks, sizeof t->ks);
            if (t->set & TDE_KT)
                memcpy(s->mats[m].kt, t->kt, sizeof t->kt);
            if (t->set & TDE_KR)
                memcpy(s->mats[m].kr, t->kr, sizeof t->kr);
            if (t->set & TDE_RI)
                s->mats[m].ri = t->ri;
            if (t->set & TDE_NS)
                s->mats[m].ns = t->ns;
        }
        for (i = 0; i < s->tde->nlights; i++) {
            const tde_light *l = &s->tde->lights[i];
            int m = find_mat(s, l->material), c;
            if (m == TDS_NONE) {
                err_warn(e, "%s:%d: material '%s' is not in %s; its 'lom' light is ignored",
                         tdepath, l->line, l->material, path);
                continue;
            }
            s->mats[m].is_light = 1;
            for (c = 0; c < 3; c++)
                s->mats[m].emit[c] = l->rgb[c] * l->intensity;
        }
    }
    for (i = 0; i < s->nmats; i++)
        conserve_energy(&s->mats[i]);
    for (i = 0; i < s->tds->nmeshes; i++) {
        const tds_mesh *m = &s->tds->meshes[i];
        uint32_t fi;
        mx_mat4 inv;
        for (fi = 0; fi < m->nfaces; fi++)
            s->mats[m->faces[fi].material == TDS_NONE ? s->nmats - 1 : m->faces[fi].material]
                .used = 1;
        if (!mx_inverse(m->local, &inv))
            err_warn(e, "%s: mesh '%s' has a singular local matrix; its vertices are used as "
                     "stored", path, m->name);
    }
    for (i = 0; i < s->nmats; i++) {
        rd_material *m = &s->mats[i];
        if (m->texture_name[0] && m->used &&
            !find_texture(path, m->texture_name, m->texture, sizeof m->texture))
            err_warn(e, "%s: texture '%s' of material '%s' not found beside the scene; its "
                     "diffuse colour is used", path, m->texture_name, m->name);
    }
    /* the camera */
    s->camera = s->tds->ncameras ? 0 : TDS_NONE;
    if (lo && lo->camera) {
        s->camera = TDS_NONE;
        for (i = 0; i < s->tds->ncameras; i++)
            if (!strcmp(s->tds->cameras[i].name, lo->camera)) {
                s->camera = i;
                break;
            }
        if (s->camera == TDS_NONE) {
            err_set(e, "%s: no camera named '%s' (the file has %d)", path, lo->camera,
                    s->tds->ncameras);
            rd_free(s);
            return -1;
        }
    }
    if (s->camera == TDS_NONE) {
        frame_scene(s);
        err_warn(e, "%s: no camera in the file; a default camera frames the scene", path);
    }
    if (!(lo && lo->no_leave_out))
        analyse(s);
    *out = s;
    return 0;
}

void rd_free(rd_scene *s)
{
    if (!s)
        return;
    tds_free(s->tds);
    tde_free(s->tde);
    free(s->mats);
    free(s);
}

void rd_frames(const rd_scene *s, int *first, int *last) { tds_frames(s->tds, first, last); }

/* ---- JSON -------------------------------------------------------------- */

static void js_str(FILE *o, const char *s)
{
    /* names in .3ds files are bytes, mostly Latin-1: escape the rest */
    fputc('"', o);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            fprintf(o, "\\%c", c);
        else if (c < 0x20 || c >= 0x7f)
            fprintf(o, "\\u%04x", c);
        else
            fputc(c, o);
    }
    fputc('"', o);
}

static void js_num(FILE *o, double v)
{
    if (!isfinite(v))
        fputs("null", o);
    else if (v == 0)
        fputs("0", o); /* no "-0" */
    else
        fprintf(o, "%.9g", v);
}

static void js_v3(FILE *o, const double *v)
{
    fputc('[', o);
    js_num(o, v[0]);
    fputc(',', o);
    js_num(o, v[1]);
    fputc(',', o);
    js_num(o, v[2]);
    fputc(']', o);
}

static void js_vec(FILE *o, mx_vec3 v)
{
    double a[3];
    a[0] = v.x;
    a[1] = v.y;
    a[2] = v.z;
    js_v3(o, a);
}

static void js_mat(FILE *o, mx_mat4 m)
{
    int i, j;
    fputc('[', o);
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++) {
            if (i || j)
                fputc(',', o);
            js_num(o, m.m[i][j]);
        }
    fputc(']', o);
}

static const tds_camera *cur_camera(const rd_scene *s)
{
    return s->camera == TDS_NONE ? &s->default_camera : &s->tds->cameras[s->camera];
}

int rd_info_json(const rd_scene *s, FILE *o, int with_eval, int first, int last, err_ctx *e)
{
    const tds_file *f = s->tds;
    int i, fr, ff, fl;
    tds_frames(f, &ff, &fl);
    fprintf(o, "{\"file\":");
    js_str(o, f->path);
    fprintf(o, ",\n\"frames\":[%d,%d],\n\"keyframer\":%s,\n\"current_frame\":", ff, fl,
            f->has_keyframer ? "true" : "false");
    js_num(o, f->has_current_frame ? f->current_frame : 0);
    fprintf(o, ",\n\"render_mode\":\"%s\",\n\"objects\":[", cfg_enum_name("render_mode",
                                                                         s->opt.render_mode));
    for (i = 0; i < f->nmeshes; i++) {
        const tds_mesh *m = &f->meshes[i];
        char *seen = calloc((size_t)s->nmats, 1);
        uint32_t fi;
        int k, firstm = 1;
        if (!seen)
            return err_set(e, "out of memory");
        fprintf(o, "%s\n {\"name\":", i ? "," : "");
        js_str(o, m->name);
        fprintf(o, ",\"vertices\":%u,\"faces\":%u,\"texture_coordinates\":%u,\"hidden\":%s,"
                   "\"materials\":[",
                m->nverts, m->nfaces, m->uv ? m->nverts : 0, m->hidden ? "true" : "false");
        for (fi = 0; fi < m->nfaces; fi++) {
            int mi = m->faces[fi].material;
            seen[mi == TDS_NONE ? s->nmats - 1 : mi] = 1;
        }
        for (k = 0; k < s->nmats; k++)
            if (seen[k]) {
                if (!firstm)
                    fputc(',', o);
                js_str(o, s->mats[k].name);
                firstm = 0;
            }
        free(seen);
        fprintf(o, "],\"local_matrix\":");
        js_mat(o, m->local);
        fputc('}', o);
    }
    fprintf(o, "],\n\"cameras\":[");
    for (i = 0; i < f->ncameras; i++) {
        const tds_camera *c = &f->cameras[i];
        fprintf(o, "%s\n {\"name\":", i ? "," : "");
        js_str(o, c->name);
        fprintf(o, ",\"position\":");
        js_vec(o, c->position);
        fprintf(o, ",\"target\":");
        js_vec(o, c->target);
        fprintf(o, ",\"roll\":");
        js_num(o, c->roll);
        fprintf(o, ",\"lens\":");
        js_num(o, c->lens);
        fprintf(o, ",\"fov\":");
        js_num(o, 2400.0 / c->lens);
        fprintf(o, ",\"near\":");
        js_num(o, c->near_range);
        fprintf(o, ",\"far\":");
        js_num(o, c->far_range);
        fprintf(o, ",\"selected\":%s}", s->camera == i ? "true" : "false");
    }
    fprintf(o, "],\n\"lights\":[");
    for (i = 0; i < f->nlights; i++) {
        const tds_light *l = &f->lights[i];
        double phi[3];
        int c;
        for (c = 0; c < 3; c++)
            phi[c] = l->color[c] * l->multiplier * s->opt.light_power;
        fprintf(o, "%s\n {\"name\":", i ? "," : "");
        js_str(o, l->name);
        fprintf(o, ",\"type\":\"%s\",\"position\":", l->spot ? "spot" : "omni");
        js_vec(o, l->position);
        fprintf(o, ",\"color\":");
        js_v3(o, l->color);
        fprintf(o, ",\"multiplier\":");
        js_num(o, l->multiplier);
        fprintf(o, ",\"power\":");
        js_v3(o, phi);
        fprintf(o, ",\"off\":%s", l->off ? "true" : "false");
        if (l->spot) {
            fprintf(o, ",\"target\":");
            js_vec(o, l->target);
            fprintf(o, ",\"hotspot\":");
            js_num(o, l->hotspot);
            fprintf(o, ",\"falloff\":");
            js_num(o, l->falloff);
        }
        fputc('}', o);
    }
    fprintf(o, "],\n\"area_lights\":[");
    {
        int n = 0;
        for (i = 0; i < s->nmats; i++)
            if (s->mats[i].is_light) {
                fprintf(o, "%s\n {\"material\":", n++ ? "," : "");
                js_str(o, s->mats[i].name);
                fprintf(o, ",\"exitance\":");
                js_v3(o, s->mats[i].emit);
                fputc('}', o);
            }
    }
    fprintf(o, "],\n\"materials\":[");
    for (i = 0; i < f->nmaterials; i++) {
        const tds_material *t = &f->materials[i];
        const rd_material *m = &s->mats[i];
        fprintf(o, "%s\n {\"name\":", i ? "," : "");
        js_str(o, t->name);
        fprintf(o, ",\"ambient\":");
        js_v3(o, t->ambient);
        fprintf(o, ",\"diffuse\":");
        js_v3(o, t->diffuse);
        fprintf(o, ",\"specular\":");
        js_v3(o, t->specular);
        fprintf(o, ",\"shininess\":");
        js_num(o, t->shininess);
        fprintf(o, ",\"shin_strength\":");
        js_num(o, t->shin_strength);
        fprintf(o, ",\"transparency\":");
        js_num(o, t->transparency);
        fprintf(o, ",\"self_illum\":");
        js_num(o, t->self_illum);
        fprintf(o, ",\"two_sided\":%s,\"texture\":", t->two_sided ? "true" : "false");
        if (t->tex1.present && t->tex1.file[0]) {
            fprintf(o, "{\"file\":");
            js_str(o, t->tex1.file);
            fprintf(o, ",\"found\":%s,\"amount\":", m->texture[0] ? "true" : "false");
            js_num(o, t->tex1.amount);
            fprintf(o, ",\"tiling\":%u,\"u_scale\":", t->tex1.tiling);
            js_num(o, t->tex1.u_scale);
            fprintf(o, ",\"v_scale\":");
            js_num(o, t->tex1.v_scale);
            fprintf(o, ",\"u_offset\":");
            js_num(o, t->tex1.u_offset);
            fprintf(o, ",\"v_offset\":");
            js_num(o, t->tex1.v_offset);
            fprintf(o, ",\"rotation\":");
            js_num(o, t->tex1.rotation);
            fputc('}', o);
        } else {
            fputs("null", o);
        }
        fprintf(o, ",\"reflection\":");
        js_num(o, t->refl.present ? t->refl.amount : 0);
        fprintf(o, ",\"kd\":");
        js_v3(o, m->kd);
        fprintf(o, ",\"ks\":");
        js_v3(o, m->ks);
        fprintf(o, ",\"kt\":");
        js_v3(o, m->kt);
        fprintf(o, ",\"kr\":");
        js_v3(o, m->kr);
        fprintf(o, ",\"ri\":");
        js_num(o, m->ri);
        fprintf(o, ",\"ns\":");
        js_num(o, m->ns);
        fputc('}', o);
    }
    fprintf(o, "],\n\"options\":{");
    {
        int nopt, k;
        const cfg_info *t = cfg_table(&nopt);
        for (k = 0; k < nopt; k++) {
            char v[64];
            cfg_format(&s->opt, k, v, sizeof v);
            fprintf(o, "%s\"%s\":", k ? "," : "", t[k].name);
            if (t[k].type == CFG_ENUM)
                js_str(o, v);
            else
                fputs(v, o);
        }
    }
    fprintf(o, "},\n\"left_out\":[");
    for (i = 0; i < s->nleft; i++) {
        fprintf(o, "%s\n {\"what\":", i ? "," : "");
        js_str(o, s->left[i].what);
        fprintf(o, ",\"why\":");
        js_str(o, s->left[i].why);
        fputc('}', o);
    }
    fputc(']', o);
    if (with_eval) {
        tds_pose *p = tds_pose_new(f);
        if (!p)
            return err_set(e, "out of memory");
        fprintf(o, ",\n\"frames_eval\":[");
        for (fr = first; fr <= last; fr++) {
            const tds_camera *cam = cur_camera(s);
            tds_camera_state cs;
            tds_eval(f, fr, p);
            if (p->overflows)
                err_warn(e, "%s: frame %d: %d node transforms overflow (scales too large); "
                         "those nodes follow their parents only", f->path, fr, p->overflows);
            fprintf(o, "%s\n {\"frame\":%d,\"objects\":{", fr > first ? "," : "", fr);
            for (i = 0; i < f->nmeshes; i++) {
                fprintf(o, "%s\n  ", i ? "," : "");
                js_str(o, f->meshes[i].name);
                fputc(':', o);
                js_mat(o, p->file_to_world[i]);
            }
            /* instance nodes: further copies of a mesh */
            for (i = 0; i < f->nnodes; i++) {
                const tds_node *nd = &f->nodes[i];
                char key[2 * TDS_NAME_MAX + 2];
                mx_mat4 inv;
                if (nd->type != TDS_NODE_OBJECT || nd->mesh == TDS_NONE || nd->primary)
                    continue;
                snprintf(key, sizeof key, "%s.%s", nd->name, nd->instance);
                mx_inverse(f->meshes[nd->mesh].local, &inv);
                fprintf(o, ",\n  ");
                js_str(o, key);
                fputc(':', o);
                js_mat(o, mx_mul(p->node_object[i], inv));
            }
            fprintf(o, "},\"objects_bbox\":{");
            for (i = 0; i < f->nmeshes; i++) {
                const tds_mesh *m = &f->meshes[i];
                double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
                uint32_t v;
                for (v = 0; v < m->nverts; v++) {
                    mx_vec3 w = mx_point(p->file_to_world[i],
                                         mx_v3(m->verts[v][0], m->verts[v][1], m->verts[v][2]));
                    double a[3];
                    int c;
                    a[0] = w.x;
                    a[1] = w.y;
                    a[2] = w.z;
                    for (c = 0; c < 3; c++) {
                        if (v == 0 || a[c] < lo[c])
                            lo[c] = a[c];
                        if (v == 0 || a[c] > hi[c])
                            hi[c] = a[c];
                    }
                }
                fprintf(o, "%s\n  ", i ? "," : "");
                js_str(o, m->name);
                fputs(":[", o);
                js_v3(o, lo);
                fputc(',', o);
                js_v3(o, hi);
                fputc(']', o);
            }
            if (s->camera != TDS_NONE) {
                cs = p->camera[s->camera];
            } else {
                cs.position = cam->position;
                cs.target = cam->target;
                cs.fov = 2400.0 / cam->lens;
                cs.roll = cam->roll;
            }
            fprintf(o, "},\n  \"camera\":{\"name\":");
            js_str(o, cam->name);
            fprintf(o, ",\"position\":");
            js_vec(o, cs.position);
            fprintf(o, ",\"target\":");
            js_vec(o, cs.target);
            fprintf(o, ",\"fov\":");
            js_num(o, cs.fov);
            fprintf(o, ",\"roll\":");
            js_num(o, cs.roll);
            fprintf(o, "}}");
        }
        fputc(']', o);
        tds_pose_free(p);
    }
    fprintf(o, "}\n");
    return 0;
}
