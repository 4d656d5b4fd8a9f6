/* Scene building (scene.h's scene_build, scene_release): materials
 * (doc/conventions.md "Materials"), textures, lights, objects with their
 * acceleration structures (accel.h, chosen once per object), the
 * placements, area lights and planar mirrors, the leave-out analysis, and
 * the stage's default camera and lights (stage.h, which poses frames
 * through scene_frame.c: nothing there calls back here). */
#include "scene.h"

#include "scene_parts.h"
#include "stage.h"

#include <ctype.h>
#include <dirent.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void scene_base_name(const char *path, char *out, size_t n)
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

int scene_sibling(const char *path, const char *ext, char *out, size_t n)
{
    const char *b = strrchr(path, '/'), *dot;
    size_t len;
    b = b ? b + 1 : path;
    dot = strrchr(b, '.');
    len = dot && dot != b ? (size_t)(dot - path) : strlen(path);
    /* cut short, it would name another file, and a missing .3de or .cfg
     * is no error: the scene would render without its settings, silently */
    if (len + strlen(ext) >= n || len > INT_MAX)
        return -1;
    snprintf(out, n, "%.*s%s", (int)len, path, ext);
    return 0;
}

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
/* a .3ds colour (display-encoded) as linear reflectance: the sRGB curve
 * with color_encoding srgb, the value as stored with linear (the thesis) */
static double file_colour(const scene_scene *s, double c)
{
    return s->set.color_encoding == COLOR_ENCODING_SRGB ? tex_srgb_decode(c) : c;
}
/* a map chunk's placement of its bitmap */
static void map_of(const tds_map *t, tex_mapping *m)
{
    m->u_scale = t->u_scale;
    m->v_scale = t->v_scale;
    m->u_offset = t->u_offset;
    m->v_offset = t->v_offset;
    m->tiling = t->tiling;
}
static void build_material(scene_scene *s, scene_material *m, const tds_material *t)
{
    int c;
    if (t) {
        snprintf(m->name, sizeof m->name, "%s", t->name);
        /* no highlight at shininess 0 (the exponent would be 1: a grey
         * sheen over the whole surface) or strength 0, as viewers show
         * such a material: assimp's 3DSConverter.cpp turns a Phong
         * material with either at 0 into Gouraud shading, which has no
         * specular term.  mar_rifle.3ds (shininess 0, strength 100 %) is
         * then olive, not white-grey */
        int dull = s->set.highlight_rule == HIGHLIGHT_3DS &&
                   (t->shininess <= 0 || t->shin_strength <= 0);
        for (c = 0; c < 3; c++) {
            m->kd[c] = file_colour(s, t->diffuse[c]);
            m->ks[c] = dull ? 0 : file_colour(s, t->specular[c]) * t->shin_strength;
            m->kt[c] = t->transparency;
            m->kr[c] = t->refl.present ? t->refl.amount : 0.0;
        }
        m->ns = pow(2.0, t->shininess * 100.0 / 10.0); /* 0% -> 1, 100% -> 1024 */
        m->two_sided = t->two_sided;
        if (t->tex1.present && t->tex1.file[0]) {
            snprintf(m->texture_name, sizeof m->texture_name, "%s", t->tex1.file);
            map_of(&t->tex1, &m->map);
        }
        m->spec_gain = dull ? 0 : t->shin_strength;
        m->glow = t->self_illum > 0 ? fmin(t->self_illum, 1) : 0;
        {
            const tds_map *from[SCENE_NMAPS] = {&t->spec, &t->opac, &t->bump, &t->selfi};
            for (c = 0; c < SCENE_NMAPS; c++)
                if (from[c]->present && from[c]->file[0]) {
                    snprintf(m->maps[c].name, sizeof m->maps[c].name, "%s", from[c]->file);
                    map_of(from[c], &m->maps[c].map);
                    m->maps[c].amount = from[c]->amount;
                }
        }
    } else {
        snprintf(m->name, sizeof m->name, "%s", "(default)");
        for (c = 0; c < 3; c++) /* 3D Studio's default grey, 150/255 as it shows it */
            m->kd[c] = file_colour(s, 0.588235);
        m->ns = 1;
    }
    m->ri = s->set.refraction_index;
}
static void conserve_energy(const scene_scene *s, scene_material *m)
{
    double tr[3], f[3], top;
    int c, hue = s->set.energy_conservation == ENERGY_HUE;
    /* first kt + kr alone (eq. 1.9-1.10): divided by their sum where it
     * exceeds 1, or with hue all channels by the largest sum */
    for (c = 0; c < 3; c++)
        tr[c] = m->kt[c] + m->kr[c];
    top = fmax(tr[0], fmax(tr[1], tr[2]));
    for (c = 0; c < 3; c++) {
        double d = hue ? top : tr[c];
        if (d > 1) {
            m->kt[c] /= d;
            m->kr[c] /= d;
            tr[c] = hue ? m->kt[c] + m->kr[c] : 1; /* the thesis' arithmetic, to the bit */
        }
    }
    /* then kd and ks into what is left (eq. 1.5) */
    for (c = 0; c < 3; c++) {
        double dk = m->kd[c] + m->ks[c];
        f[c] = dk + tr[c] > 1 && dk > 0 ? (1 - tr[c]) / dk : 1;
    }
    scene_one_factor(s, f);
    for (c = 0; c < 3; c++) {
        m->kd[c] *= f[c];
        m->ks[c] *= f[c];
    }
}
/* a and b equal once leading and trailing spaces are ignored */
static int same_trimmed(const char *a, const char *b)
{
    size_t na, nb;
    while (*a == ' ')
        a++;
    while (*b == ' ')
        b++;
    na = strlen(a);
    nb = strlen(b);
    while (na && a[na - 1] == ' ')
        na--;
    while (nb && b[nb - 1] == ' ')
        nb--;
    return na == nb && !memcmp(a, b, na);
}

/* The material a .3de line names: the exact name; for an unquoted name
 * (the reader trims its line) also the one material whose name differs
 * only by leading or trailing spaces (pyramob.3DS's "Gold "). */
static int find_mat(const scene_scene *s, const char *name, int quoted)
{
    int i, found = TDS_NONE, n = 0;
    for (i = 0; i < s->tds->nmaterials; i++)
        if (!strcmp(s->mats[i].name, name))
            return i;
    for (i = 0; i < s->tds->nmaterials && !quoted; i++)
        if (same_trimmed(s->mats[i].name, name)) {
            found = i;
            n++;
        }
    return n == 1 ? found : TDS_NONE;
}

/* a .3de line names a material the file lacks: the warning lists the
 * file's names, quoted so that spaces show (at most 8, then how many more) */
static void warn_no_mat(const scene_scene *s, const char *tdepath, int line, const char *name,
                        const char *what, err_ctx *e)
{
    char names[640];
    int i, n = s->tds->nmaterials, shown = n > 8 ? 8 : n;
    size_t len = (size_t)snprintf(names, sizeof names, n ? "its materials:" : "it has none");
    for (i = 0; i < shown && len < sizeof names; i++)
        len += (size_t)snprintf(names + len, sizeof names - len, "%s \"%s\"", i ? "," : "",
                                s->mats[i].name);
    if (n > shown && len < sizeof names)
        snprintf(names + len, sizeof names - len, " and %d more", n - shown);
    err_warn(e, "%s:%d: material '%s' is not in %s (%s); %s is ignored", tdepath, line, name,
             s->tds->path, names, what);
}
/* kdtree_build's values are kd.h's builders (a negative array size, a
 * compile error, where they differ) */
typedef char kdtree_build_is_kd_builder
    [(int)KDTREE_SAH == (int)KD_SAH && (int)KDTREE_MIDSPLIT == (int)KD_MIDSPLIT ? 1 : -1];

/* object-space triangles, normals and kd-trees, once per mesh */
static int build_objects(scene_scene *s, err_ctx *e)
{
    const tds_file *f = s->tds;
    int i;
    mx_vec3 lo = mx_v3(HUGE_VAL, HUGE_VAL, HUGE_VAL), hi = mx_v3(-HUGE_VAL, -HUGE_VAL, -HUGE_VAL);
    s->objs = calloc((size_t)(f->nmeshes ? f->nmeshes : 1), sizeof *s->objs);
    if (!s->objs)
        return err_set(e, "%s: out of memory", f->path);
    for (i = 0; i < f->nmeshes; i++) {
        uint32_t k;
        for (k = 0; k < f->meshes[i].nverts; k++) {
            const float *p = f->meshes[i].verts[k];
            lo = mx_v3(fmin(lo.x, p[0]), fmin(lo.y, p[1]), fmin(lo.z, p[2]));
            hi = mx_v3(fmax(hi.x, p[0]), fmax(hi.y, p[1]), fmax(hi.z, p[2]));
        }
    }
    s->extent = lo.x <= hi.x ? mx_len(mx_sub(hi, lo)) : 0;
    for (i = 0; i < f->nmeshes; i++) {
        const tds_mesh *m = &f->meshes[i];
        scene_object *o = &s->objs[s->nobjs];
        mx_mat4 inv = mx_identity();
        mx_vec3 *v, *fnrm;
        uint32_t(*tri)[3], k;
        int flat;
        o->mesh = i;
        o->name = m->name;
        o->nverts = m->nverts;
        o->nfaces = m->nfaces;
        o->hidden = m->hidden;
        /* object space = inverse(M_local) * stored vertices; a singular
         * M_local leaves the stored vertices as they are (warned above) */
        o->local_ok = mx_inverse(m->local, &inv);
        if (!o->local_ok)
            inv = mx_identity();
        o->local_inv = inv;
        o->sv = malloc(sizeof *o->sv * (m->nverts + 1));
        if (o->sv)
            memcpy(o->sv, m->verts, sizeof *o->sv * m->nverts);
        if (m->uv) {
            o->uv = malloc(sizeof *o->uv * (m->nverts + 1));
            if (o->uv)
                memcpy(o->uv, m->uv, sizeof *o->uv * m->nverts);
        }
        v = malloc(sizeof *v * (m->nverts + 1));
        tri = malloc(sizeof *tri * (m->nfaces + 1));
        fnrm = malloc(sizeof *fnrm * (3 * (size_t)m->nfaces + 1));
        o->normals = malloc(sizeof *o->normals * (3 * (size_t)m->nfaces + 1));
        o->mat = malloc(sizeof *o->mat * (m->nfaces + 1));
        if (!v || !tri || !fnrm || !o->normals || !o->mat || !o->sv || (m->uv && !o->uv)) {
            free(v);
            free(tri);
            free(fnrm);
            s->nobjs++; /* so that scene_release frees the rest */
            return err_set(e, "%s: out of memory", f->path);
        }
        for (k = 0; k < m->nverts; k++)
            v[k] = mx_point(inv, mx_v3(m->verts[k][0], m->verts[k][1], m->verts[k][2]));
        for (k = 0; k < m->nfaces; k++) {
            memcpy(tri[k], m->faces[k].v, sizeof tri[k]);
            o->mat[k] = m->faces[k].material == TDS_NONE ? s->nmats - 1 : m->faces[k].material;
        }
        flat = tds_mesh_normals(m, fnrm);
        if (flat < 0) {
            free(v);
            free(tri);
            free(fnrm);
            s->nobjs++;
            return err_set(e, "%s: out of memory", f->path);
        }
        if (flat > 0)
            err_warn(e,
                     "%s: mesh '%s': %d vertices shared by more than %d faces are shaded "
                     "flat",
                     f->path, m->name, flat, TDS_SMOOTH_MAX_FACES);
        /* normals stay in the stored space: scene_frame_set carries them to
         * the world with (file -> world)^-T (eq. 1.3) */
        memcpy(o->normals, fnrm, sizeof *fnrm * 3 * m->nfaces);
        free(fnrm);
        /* kept: world-space BVHs are built from them (build_trees) */
        o->ov = v;
        o->nov = m->nverts;
        o->otri = tri;
        o->box.lo = o->box.hi = mx_v3(0, 0, 0);
        for (k = 0; k < m->nfaces; k++) {
            int j;
            for (j = 0; j < 3; j++) {
                mx_vec3 p = v[tri[k][j]];
                if (k == 0 && j == 0)
                    o->box.lo = o->box.hi = p;
                o->box.lo = mx_v3(fmin(o->box.lo.x, p.x), fmin(o->box.lo.y, p.y),
                                  fmin(o->box.lo.z, p.z));
                o->box.hi = mx_v3(fmax(o->box.hi.x, p.x), fmax(o->box.hi.y, p.y),
                                  fmax(o->box.hi.z, p.z));
            }
        }
        s->nobjs++;
        if (s->set.accel == ACCEL_KDTREE) {
            if (accel_build(&o->acc, &accel_kd, v, (const uint32_t(*)[3])tri, m->nfaces,
                            s->set.kdtree_build, e))
                return -1;
            /* the bounds of the tree's stored (in the float build rounded)
             * vertices */
            o->box = accel_bounds(&o->acc);
        }
    }
    return 0;
}

/* planar mirrors (scene_object.planar_mirror).  The plane's tolerance is
 * relative to the object's size plus its distance from the origin: the
 * stored vertices are floats, rounded at 6e-8 of their magnitude, so a flat
 * mirror far from the origin still passes and a bent one (a corner of
 * 1e-6 of its size) does not.  A smoothed normal may tilt by 1.4e-4 rad
 * (1 - |cos| at most 1e-8): more, and the path tracer's mirror ray (which
 * follows the smoothed normal) leaves where the mirror image does not. */
#define MIRROR_PLANE_TOL 1e-6
#define MIRROR_NORMAL_TOL 1e-8

static int planar_mirror(const scene_scene *s, scene_object *o)
{
    uint32_t k;
    int j;
    double best = 0, big = 0, tol;
    mx_vec3 n = mx_v3(0, 0, 0), p0 = n, lo = mx_v3(HUGE_VAL, HUGE_VAL, HUGE_VAL),
            hi = mx_scale3(lo, -1);
    for (k = 0; k < o->nfaces; k++) {
        const double *kr = s->mats[o->mat[k]].kr;
        mx_vec3 a = scene_stored_vertex(o, o->otri[k][0]),
                b = scene_stored_vertex(o, o->otri[k][1]),
                c = scene_stored_vertex(o, o->otri[k][2]),
                cr = mx_cross(mx_sub(b, a), mx_sub(c, a));
        double ar = mx_len(cr);
        if (!(kr[0] > 0 || kr[1] > 0 || kr[2] > 0))
            return 0;
        if (ar > best) { /* the largest face's normal: the least rounded */
            best = ar;
            n = mx_scale3(cr, 1 / ar);
            p0 = a;
        }
        for (j = 0; j < 3; j++) {
            mx_vec3 v = j ? (j == 1 ? b : c) : a;
            lo = mx_v3(fmin(lo.x, v.x), fmin(lo.y, v.y), fmin(lo.z, v.z));
            hi = mx_v3(fmax(hi.x, v.x), fmax(hi.y, v.y), fmax(hi.z, v.z));
            big = fmax(big, fmax(fabs(v.x), fmax(fabs(v.y), fabs(v.z))));
        }
    }
    if (!(best > 0))
        return 0;
    tol = MIRROR_PLANE_TOL * (mx_len(mx_sub(hi, lo)) + big);
    for (k = 0; k < o->nfaces; k++)
        for (j = 0; j < 3; j++) {
            /* either side: scene_intersect turns the smoothed normal to
             * the face's front, and a mirror reflects on both sides */
            double cn = fabs(mx_dot(o->normals[3 * k + (uint32_t)j], n));
            if (fabs(mx_dot(mx_sub(scene_stored_vertex(o, o->otri[k][j]), p0), n)) > tol ||
                !(1 - cn <= MIRROR_NORMAL_TOL))
                return 0;
        }
    o->plane_p = p0;
    o->plane_n = n;
    return 1;
}

static int build_mirrors(scene_scene *s, err_ctx *e)
{
    int i;
    for (i = 0; i < s->nobjs; i++)
        s->objs[i].planar_mirror = planar_mirror(s, &s->objs[i]);
    s->mirrors = malloc(sizeof *s->mirrors * ((size_t)s->nplaces + 1));
    if (!s->mirrors)
        return err_set(e, "%s: out of memory", s->tds->path);
    for (i = 0; i < s->nplaces; i++)
        if (s->objs[s->places[i].obj].planar_mirror)
            s->mirrors[s->nmirrors++] = i;
    return 0;
}

/* accel bvh: one world-space BVH8 per frame when the placements hold at
 * most SCENE_WORLD_MAX triangles (scene_frame_set), else (and for accel
 * bvh_objects) one BVH8 per object, built here once, under the per-frame
 * BVH over the placements */
static int build_trees(scene_scene *s, err_ctx *e)
{
    int i;
    uint32_t nt = 0, nv = 0;
    s->place_first = malloc(sizeof *s->place_first * ((size_t)s->nplaces + 1));
    if (!s->place_first)
        return err_set(e, "%s: out of memory", s->tds->path);
    for (i = 0; i < s->nplaces; i++) {
        const scene_object *o = &s->objs[s->places[i].obj];
        uint32_t f = o->nfaces;
        s->place_first[i] = nt;
        if (f > SCENE_WORLD_MAX - nt || o->nov > UINT32_MAX - nv) {
            nt = SCENE_WORLD_MAX + 1;
            break;
        }
        nt += f;
        nv += o->nov;
    }
    if (s->set.accel == ACCEL_KDTREE)
        return 0;
    if (s->set.accel == ACCEL_BVH && nt <= SCENE_WORLD_MAX) {
        uint32_t k;
        s->place_first[s->nplaces] = nt;
        s->world_verts = nv;
        s->world = 1;
        s->place_of = malloc(sizeof *s->place_of * ((size_t)nt + 1));
        if (!s->place_of)
            return err_set(e, "%s: out of memory", s->tds->path);
        for (i = 0; i < s->nplaces; i++)
            for (k = s->place_first[i]; k < s->place_first[i + 1]; k++)
                s->place_of[k] = (uint32_t)i;
        return 0;
    }
    for (i = 0; i < s->nobjs; i++) {
        scene_object *o = &s->objs[i];
        err_ctx be; /* bvh8's message names neither the file nor the object */
        err_init(&be, NULL, NULL);
        if (accel_build(&o->acc, &accel_bvh8, o->ov, (const uint32_t(*)[3])o->otri, o->nfaces, 0,
                        &be))
            return err_set(e, "%s: object '%s': %s", s->tds->path, o->name, be.msg);
    }
    return 0;
}

/* every object once at its primary node, then once per instance node */
static int build_places(scene_scene *s, err_ctx *e)
{
    const tds_file *f = s->tds;
    int i;
    s->places = malloc(sizeof *s->places * (size_t)(s->nobjs + f->nnodes + 1));
    if (!s->places)
        return err_set(e, "%s: out of memory", f->path);
    for (i = 0; i < s->nobjs; i++) {
        s->places[s->nplaces].obj = i;
        s->places[s->nplaces++].node = TDS_NONE;
    }
    for (i = 0; i < f->nnodes; i++) {
        const tds_node *nd = &f->nodes[i];
        if (nd->type == TDS_NODE_OBJECT && nd->mesh != TDS_NONE && !nd->primary) {
            s->places[s->nplaces].obj = nd->mesh; /* objects are indexed like meshes */
            s->places[s->nplaces++].node = i;
        }
    }
    return 0;
}

static int build_areas(scene_scene *s, err_ctx *e)
{
    int pl;
    for (pl = 0; pl < s->nplaces; pl++) {
        int i = s->places[pl].obj;
        const scene_object *m = &s->objs[i];
        int mat;
        for (mat = 0; mat < s->nmats; mat++) {
            uint32_t k, n = 0;
            scene_area *a;
            void *p;
            if (!s->mats[mat].is_light)
                continue;
            for (k = 0; k < m->nfaces; k++)
                n += s->objs[i].mat[k] == mat;
            if (!n)
                continue;
            p = realloc(s->areas, sizeof *s->areas * (size_t)(s->nareas + 1));
            if (!p)
                return err_set(e, "%s: out of memory", s->tds->path);
            s->areas = p;
            a = &s->areas[s->nareas];
            a->obj = pl;
            a->mat = mat;
            a->ntris = 0;
            a->tris = malloc(sizeof *a->tris * n);
            if (!a->tris)
                return err_set(e, "%s: out of memory", s->tds->path);
            s->nareas++;
            for (k = 0; k < m->nfaces; k++)
                if (s->objs[i].mat[k] == mat)
                    a->tris[a->ntris++] = k;
        }
    }
    return 0;
}

/* the file's light i emits what it says, in its colour and every key of
 * its colour tracks; else one warning */
static void check_light(const scene_scene *s, int i, err_ctx *e)
{
    const tds_file *f = s->tds;
    const tds_light *l = &f->lights[i];
    double v;
    int c, n, bad = 0;
    uint32_t k;
    for (c = 0; c < 3; c++)
        bad |= scene_light_channel(l->color[c], l->multiplier, s->set.light_power, &v);
    for (n = 0; n < f->nnodes; n++)
        if (f->nodes[n].light == i && f->nodes[n].type != TDS_NODE_LIGHT_TARGET)
            for (k = 0; k < f->nodes[n].col.nkeys; k++)
                for (c = 0; c < 3; c++)
                    bad |= scene_light_channel(f->nodes[n].col.keys[k].v[c], l->multiplier,
                                               s->set.light_power, &v);
    if (bad)
        err_warn(e,
                 "%s: light '%s': colour %g %g %g x multiplier %g x light_power %g gives a "
                 "power outside 0 to %g W; it is clamped there (a negative part emits nothing)",
                 f->path, l->name, l->color[0], l->color[1], l->color[2], l->multiplier,
                 s->set.light_power, SCENE_EMIT_MAX);
}

static int build_lights(scene_scene *s, err_ctx *e)
{
    const tds_file *f = s->tds;
    int i, c, on = 0;
    /* two more than the file's, for the default lights */
    s->lights = calloc((size_t)f->nlights + 2, sizeof *s->lights);
    if (!s->lights)
        return err_set(e, "%s: out of memory", f->path);
    for (i = 0; i < f->nlights; i++) {
        const tds_light *l = &f->lights[i];
        scene_light *sl = &s->lights[s->nlights++];
        sl->node_light = i;
        sl->on = !l->off; /* conventions: lights flagged off are ignored */
        sl->spot = l->spot;
        for (c = 0; c < 3; c++)
            scene_light_channel(l->color[c], l->multiplier, s->set.light_power, &sl->power[c]);
        check_light(s, i, e);
        on += sl->on;
    }
    for (i = 0; i < s->nmats; i++)
        on += s->mats[i].is_light && s->mats[i].used;
    /* 3D Studio lights a scene without lights by default; so does this
     * renderer (default_light 1): one white omni light at the camera (the
     * thesis, default_light_rig camera), or a studio rig (stage.h) */
    if (!on && s->set.default_light) {
        int studio = s->set.default_light_rig == LIGHT_RIG_STUDIO;
        int k, n = studio ? 2 : 1;
        for (k = 0; k < n; k++) {
            scene_light *sl = &s->lights[s->nlights++];
            memset(sl, 0, sizeof *sl);
            sl->on = 1;
            sl->node_light = TDS_NONE;
            sl->rig = !studio ? SCENE_RIG_CAMERA : k == 0 ? SCENE_RIG_KEY : SCENE_RIG_FILL;
            for (c = 0; c < 3; c++) /* the rig's are set by stage_place_rig */
                sl->power[c] = s->set.light_power;
        }
        if (studio && !s->has_env) {
            s->has_env = 1;
            for (c = 0; c < 3; c++)
                s->env[c] = STAGE_SKY_RATIO * s->set.light_power / 1000;
            /* what camera rays see beyond the objects: a light backdrop,
             * not the sky's grey, which left the objects grey on grey
             * (Granate's top 94 on 94); environment_background wins */
            if (!s->has_env_bg && s->set.backdrop == BACKDROP_LIGHT) {
                s->has_env_bg = 1;
                for (c = 0; c < 3; c++)
                    s->env_bg[c] = STAGE_BACKDROP * s->set.light_power / 1000;
            }
        }
        if (studio)
            err_note(e,
                     "%s: no light in the scene; a studio rig is used: a key light above "
                     "the camera and to its left, a fill light on its right and a uniform "
                     "sky (default_light_rig camera: one light at the camera; default_light "
                     "0: none)",
                     f->path);
        else
            err_note(e,
                     "%s: no light in the scene; a default light at the camera is used "
                     "(default_light 0 turns it off)",
                     f->path);
    }
    return 0;
}

static void settings_init(scene_settings *t, const cfg_options *o)
{
    t->light_power = o->light_power;
    t->color_encoding = o->color_encoding;
    t->energy_conservation = o->energy_conservation;
    t->highlight_rule = o->highlight_rule;
    t->backdrop = o->backdrop;
    t->refraction_index = o->refraction_index;
    t->background = o->background;
    t->default_light = o->default_light;
    t->default_light_rig = o->default_light_rig;
    t->default_camera = o->default_camera;
    memcpy(t->camera_position, o->camera_position, sizeof t->camera_position);
    memcpy(t->camera_target, o->camera_target, sizeof t->camera_target);
    t->camera_fov = o->camera_fov;
    t->camera_lens = o->camera_lens;
    t->camera_roll = o->camera_roll;
    t->kdtree_build = o->kdtree_build;
    t->accel = o->accel;
    t->res_x = o->res_x;
    t->res_y = o->res_y;
}

/* what scene_background and scene_environment give, once the lights (and
 * with them the studio rig's sky) are known */
static void resolve_background(scene_scene *s)
{
    int c, file = s->set.background && s->tds->has_background;
    for (c = 0; c < 3; c++) {
        /* the file's colour: a .3ds colour, display-encoded like the materials' */
        double fc = file ? file_colour(s, s->tds->background[c]) : 0;
        s->background[c] = s->has_env_bg ? s->env_bg[c] : file ? fc : s->has_env ? s->env[c] : 0;
        s->sky[c] = s->has_env ? s->env[c] : fc;
    }
}

/* the .3de file's materials and 'lom' lights over the .3ds file's */
static void apply_tde(scene_scene *s, const char *tdepath, err_ctx *e)
{
    int i;
    for (i = 0; i < s->tde->nmats; i++) {
        const tde_material *t = &s->tde->mats[i];
        int m = find_mat(s, t->material, t->quoted);
        if (m == TDS_NONE) {
            warn_no_mat(s, tdepath, t->line, t->material, "its 'mat' block", e);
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
        int m = find_mat(s, l->material, l->quoted), c;
        if (m == TDS_NONE) {
            warn_no_mat(s, tdepath, l->line, l->material, "its 'lom' light", e);
            continue;
        }
        s->mats[m].is_light = 1;
        for (c = 0; c < 3; c++)
            s->mats[m].emit[c] = l->rgb[c] * l->intensity;
    }
}

/* which materials some face uses; meshes whose local matrix is singular
 * said */
static void mark_used(scene_scene *s, const char *path, err_ctx *e)
{
    int i;
    for (i = 0; i < s->tds->nmeshes; i++) {
        const tds_mesh *m = &s->tds->meshes[i];
        uint32_t fi;
        mx_mat4 inv;
        for (fi = 0; fi < m->nfaces; fi++)
            s->mats[m->faces[fi].material == TDS_NONE ? s->nmats - 1 : m->faces[fi].material]
                .used = 1;
        if (!mx_inverse(m->local, &inv))
            err_warn(e,
                     "%s: mesh '%s' has a singular local matrix; its vertices are used as "
                     "stored",
                     path, m->name);
    }
}

/* a texture loader's warning (decoded smaller, damaged data) passed on */
static void texture_warning(void *user, const char *msg)
{
    err_warn(user, "%s", msg);
}

/* material i's specular, opacity and bump maps (of a material some face
 * uses) decoded within what is left of TEX_SCENE_BUDGET after `used`;
 * the specular map is a colour (as color_encoding says), the others are
 * data (texel / 255); the maps the renderer has no use for named once.
 * Returns the bytes taken. */
static size_t load_maps(scene_scene *s, int i, const char *path, size_t used, err_ctx *e)
{
    static const char *const what[SCENE_NMAPS] = {"specular", "opacity", "bump",
                                                  "self-illumination"};
    static const char *const lost[SCENE_NMAPS] = {"specular colour", "opacity", "bump",
                                                  "self-illumination"};
    scene_material *m = &s->mats[i];
    const tds_material *t = i < s->tds->nmaterials ? &s->tds->materials[i] : NULL;
    size_t took = 0;
    int k;
    if (!m->used)
        return 0;
    for (k = 0; k < SCENE_NMAPS; k++) {
        scene_map *mp = &m->maps[k];
        size_t left = TEX_SCENE_BUDGET - used - took;
        err_ctx w;
        err_init(&w, texture_warning, e);
        if (!mp->name[0])
            continue;
        if (!find_texture(path, mp->name, mp->path, sizeof mp->path)) {
            err_warn(e,
                     "%s: %s map '%s' of material '%s' not found beside the scene; its %s is "
                     "the material's",
                     path, what[k], mp->name, m->name, lost[k]);
        } else if (tex_load(mp->path,
                            k == SCENE_MAP_SPECULAR &&
                                s->set.color_encoding == COLOR_ENCODING_SRGB,
                            left < TEX_BUDGET ? left : TEX_BUDGET, &mp->tex, &w)) {
            err_warn(e, "%s: %s map of material '%s' unusable (%s); its %s is the material's",
                     path, what[k], m->name, w.msg, lost[k]);
            mp->path[0] = 0;
        }
        took += tex_bytes(&mp->tex);
        if (k == SCENE_MAP_OPACITY && tex_loaded(&mp->tex))
            s->cutouts = 1;
    }
    if (t) { /* what the model has no place for */
        const tds_map *un[2] = {&t->tex2, &t->shin};
        static const char *const name[2] = {"second texture", "shininess"};
        for (k = 0; k < 2; k++)
            if (un[k]->present && un[k]->file[0])
                err_warn(e,
                         "%s: material '%s': its %s map '%s' is not used (the renderer "
                         "has no place for it; the material's own values are)",
                         path, m->name, name[k], un[k]->file);
        if (t->masks)
            err_warn(e,
                     "%s: material '%s': its %d mask map%s not used (every map shows "
                     "everywhere)",
                     path, m->name, t->masks, t->masks == 1 ? " is" : "s are");
    }
    return took;
}

/* the textures of the materials some face uses (all with no_leave_out)
 * decoded, within TEX_SCENE_BUDGET together; one unusable or not found is
 * a warning */
static void load_textures(scene_scene *s, const char *path, int no_leave_out, err_ctx *e)
{
    int i;
    size_t used = 0;
    for (i = 0; i < s->nmats; i++) {
        scene_material *m = &s->mats[i];
        size_t left = TEX_SCENE_BUDGET - used;
        err_ctx w;
        err_init(&w, texture_warning, e);
        if (!m->texture_name[0] || (!m->used && !no_leave_out))
            continue; /* no face shows it: not decoded at all */
        if (!find_texture(path, m->texture_name, m->texture, sizeof m->texture)) {
            err_warn(e,
                     "%s: texture '%s' of material '%s' not found beside the scene; its "
                     "diffuse colour is used",
                     path, m->texture_name, m->name);
        } else if (tex_load(m->texture, s->set.color_encoding == COLOR_ENCODING_SRGB,
                            left < TEX_BUDGET ? left : TEX_BUDGET, &m->tex, &w)) {
            err_warn(e, "%s: texture of material '%s' unusable (%s); its diffuse colour is used",
                     path, m->name, w.msg);
            m->texture[0] = 0;
        }
        used += tex_bytes(&m->tex);
    }
    for (i = 0; i < s->nmats; i++)
        used += load_maps(s, i, path, used, e);
}

/* the file's camera named `camera` (NULL: its first, or none: the default
 * camera); 0, or -1 with e set */
static int pick_camera(scene_scene *s, const char *path, const char *camera, err_ctx *e)
{
    int i;
    /* the camera */
    s->camera = s->tds->ncameras ? 0 : TDS_NONE;
    if (camera) {
        s->camera = TDS_NONE;
        for (i = 0; i < s->tds->ncameras; i++)
            if (!strcmp(s->tds->cameras[i].name, camera)) {
                s->camera = i;
                break;
            }
        if (s->camera == TDS_NONE) {
            char names[512] = "";
            for (i = 0; i < s->tds->ncameras && strlen(names) < 400; i++)
                snprintf(names + strlen(names), sizeof names - strlen(names), "%s'%s'",
                         i ? ", " : "", s->tds->cameras[i].name);
            if (i < s->tds->ncameras)
                snprintf(names + strlen(names), sizeof names - strlen(names), ", ...");
            err_record(e, "%s: no camera named '%s' (the file has %s%s)", path, camera,
                       s->tds->ncameras ? "" : "none", names);
            return -1;
        }
    }
    return 0;
}

/* a studio rig's key and fill placed by the first frame's pose; 0, or
 * -1 with e set */
static int place_rig(scene_scene *s, const char *path, err_ctx *e)
{
    int i;
    for (i = 0; i < s->nlights; i++)
        if (s->lights[i].rig == SCENE_RIG_KEY || s->lights[i].rig == SCENE_RIG_FILL) {
            scene_frame *fr = scene_frame_new_pose(s);
            int first, last;
            if (!fr)
                return err_set(e, "%s: out of memory", path);
            tds_frames(s->tds, &first, &last);
            scene_frame_set(s, fr, first);
            stage_place_rig(s, fr);
            scene_frame_free(fr);
            break;
        }
    return 0;
}

int scene_build(scene_scene *s, const char *path, const cfg_options *opt, const char *camera,
                int no_leave_out, err_ctx *e)
{
    char tdepath[SCENE_SIBLING_MAX];
    int i, rc;
    memset(s, 0, sizeof *s);
    settings_init(&s->set, opt);
    for (i = 0; i < 3; i++) {
        s->env[i] = opt->environment[i];
        s->env_bg[i] = opt->environment_background[i];
    }
    if (tds_load(path, &s->tds, e))
        return -1;
    tds_frames(s->tds, &s->first_frame, &s->last_frame);
    if (scene_sibling(path, ".3de", tdepath, sizeof tdepath)) {
        err_record(e, "%s: the path is too long to name its .3de", path);
        goto fail;
    }
    rc = tde_load(tdepath, &s->tde, e);
    if (rc < 0)
        goto fail;
    s->nmats = s->tds->nmaterials + 1;
    s->mats = calloc((size_t)s->nmats, sizeof *s->mats);
    if (!s->mats) {
        err_record(e, "%s: out of memory", path);
        goto fail;
    }
    for (i = 0; i < s->tds->nmaterials; i++)
        build_material(s, &s->mats[i], &s->tds->materials[i]);
    build_material(s, &s->mats[s->nmats - 1], NULL);
    if (s->tde)
        apply_tde(s, tdepath, e);
    for (i = 0; i < s->nmats; i++) {
        memcpy(s->mats[i].ks_raw, s->mats[i].ks, sizeof s->mats[i].ks);
        conserve_energy(s, &s->mats[i]);
    }
    mark_used(s, path, e);
    load_textures(s, path, no_leave_out, e);
    if (pick_camera(s, path, camera, e))
        goto fail;
    s->has_env = s->env[0] > 0 || s->env[1] > 0 || s->env[2] > 0;
    s->has_env_bg = !isnan(s->env_bg[0]);
    /* a provisional default camera, so that frames can be set while the
     * real one is framed on the objects */
    snprintf(s->default_camera.name, sizeof s->default_camera.name, "(default)");
    s->default_camera.lens = STAGE_LENS;
    s->default_camera.position = mx_v3(0, -1, 0);
    if (build_objects(s, e) || build_places(s, e) || build_trees(s, e) || build_areas(s, e) ||
        build_lights(s, e) || build_mirrors(s, e))
        goto fail;
    if (s->camera == TDS_NONE) {
        if (stage_frame_camera(s, e))
            goto fail;
        err_note(e, "%s: no camera in the file; a default camera frames the scene", path);
    }
    if (place_rig(s, path, e))
        goto fail;
    resolve_background(s);
    return 0;
fail:
    scene_release(s);
    return -1;
}


void scene_release(scene_scene *s)
{
    int i;
    for (i = 0; i < s->nobjs; i++) {
        accel_free(&s->objs[i].acc);
        free(s->objs[i].ov);
        free(s->objs[i].otri);
        free(s->objs[i].sv);
        free(s->objs[i].uv);
        free(s->objs[i].normals);
        free(s->objs[i].mat);
    }
    for (i = 0; i < s->nmats; i++) {
        int k;
        tex_free(&s->mats[i].tex);
        for (k = 0; k < SCENE_NMAPS; k++)
            tex_free(&s->mats[i].maps[k].tex);
    }
    for (i = 0; i < s->nareas; i++)
        free(s->areas[i].tris);
    free(s->areas);
    free(s->follow_frame);
    free(s->follow_target);
    free(s->place_first);
    free(s->place_of);
    free(s->mirrors);
    free(s->places);
    free(s->objs);
    free(s->lights);
    free(s->mats);
    tds_free(s->tds);
    tde_free(s->tde);
    memset(s, 0, sizeof *s);
}
