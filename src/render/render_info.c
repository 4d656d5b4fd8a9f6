/* --info (render.h's render_info_json): the file as the reader found it
 * and the scene as the renderer will use it, as JSON (doc/manual.md).  The
 * one place after loading that reads the file's own structures: it
 * reports the file. */
#include "render_scene.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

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

static const tds_camera *cur_camera(const render_scene *s)
{
    return s->sc.camera == TDS_NONE ? &s->sc.default_camera : &s->sc.tds->cameras[s->sc.camera];
}

/* frames whose light state equals the frame before theirs, so that they
 * reuse an earlier frame's maps (not those that start a block of
 * RENDER_LIGHT_RUN_BLOCK, which trace their own), among the first *scanned
 * frames after the first: at most STILL_SCAN, so that --info on a
 * segment of two billion frames stays quick */
#define STILL_SCAN 10000
static int still_frames(const render_scene *s, long long *scanned, long long *total)
{
    int first = s->sc.first_frame, last = s->sc.last_frame, f, n = 0;
    long long i;
    scene_frame *a = scene_frame_new_pose(&s->sc), *b = scene_frame_new_pose(&s->sc), *t;
    if (!a || !b) {
        scene_frame_free(a);
        scene_frame_free(b);
        return -1;
    }
    *total = (long long)last - first;
    *scanned = *total < STILL_SCAN ? *total : STILL_SCAN;
    scene_frame_set(&s->sc, a, first);
    for (i = 1; i <= *scanned; i++) {
        f = (int)(first + i);
        scene_frame_set(&s->sc, b, f);
        n += render_run_floor(first, f) != f && scene_frame_same_light(&s->sc, a, b);
        t = a;
        a = b;
        b = t;
    }
    scene_frame_free(a);
    scene_frame_free(b);
    return n;
}

/* the file's meshes: counts, the materials their faces use, local matrices */
static int info_objects(const render_scene *s, FILE *o, err_ctx *e)
{
    const tds_file *f = s->sc.tds;
    int i;
    for (i = 0; i < f->nmeshes; i++) {
        const tds_mesh *m = &f->meshes[i];
        char *seen = calloc((size_t)s->sc.nmats, 1);
        uint32_t fi;
        int k, firstm = 1;
        if (!seen)
            return err_set(e, "out of memory");
        fprintf(o, "%s\n {\"name\":", i ? "," : "");
        js_str(o, m->name);
        fprintf(o,
                ",\"vertices\":%u,\"faces\":%u,\"texture_coordinates\":%u,\"hidden\":%s,"
                "\"materials\":[",
                m->nverts, m->nfaces, m->uv ? m->nverts : 0, m->hidden ? "true" : "false");
        for (fi = 0; fi < m->nfaces; fi++) {
            int mi = m->faces[fi].material;
            seen[mi == TDS_NONE ? s->sc.nmats - 1 : mi] = 1;
        }
        for (k = 0; k < s->sc.nmats; k++)
            if (seen[k]) {
                if (!firstm)
                    fputc(',', o);
                js_str(o, s->sc.mats[k].name);
                firstm = 0;
            }
        free(seen);
        fprintf(o, "],\"local_matrix\":");
        js_mat(o, m->local);
        fputc('}', o);
    }
    return 0;
}

static void info_cameras(const render_scene *s, FILE *o)
{
    const tds_file *f = s->sc.tds;
    int i;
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
        fprintf(o, ",\"selected\":%s}", s->sc.camera == i ? "true" : "false");
    }
}

/* the file's lights, then the lights a file without lights gets
 * (default_light), as the renderer will use them */
static void info_lights(const render_scene *s, FILE *o)
{
    const tds_file *f = s->sc.tds;
    int i, n;
    for (i = 0; i < f->nlights; i++) {
        const tds_light *l = &f->lights[i];
        double phi[3];
        int c;
        for (c = 0; c < 3; c++)
            phi[c] = l->color[c] * l->multiplier * s->sc.set.light_power;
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
    fprintf(o, "],\n\"default_lights\":[");
    for (i = 0, n = 0; i < s->sc.nlights; i++) {
        const scene_light *l = &s->sc.lights[i];
        static const char *const kind[] = {"", "camera", "key", "fill"};
        if (l->node_light != TDS_NONE)
            continue;
        fprintf(o, "%s\n {\"kind\":\"%s\"", n++ ? "," : "", kind[l->rig]);
        if (l->rig != SCENE_RIG_CAMERA) {
            fprintf(o, ",\"position\":");
            js_vec(o, l->pos);
        }
        fprintf(o, ",\"power\":");
        js_v3(o, l->power);
        fputc('}', o);
    }
}

/* the environment, the background and the area lights */
static void info_emitters(const render_scene *s, FILE *o)
{
    double env[3] = {0, 0, 0}, bg[3];
    int i, n = 0;
    if (s->sc.has_env)
        memcpy(env, s->sc.env, sizeof env);
    js_v3(o, env);
    scene_background(&s->sc, bg);
    fprintf(o, ",\n\"background\":");
    js_v3(o, bg);
    fprintf(o, ",\n\"area_lights\":[");
    for (i = 0; i < s->sc.nmats; i++)
        if (s->sc.mats[i].is_light) {
            fprintf(o, "%s\n {\"material\":", n++ ? "," : "");
            js_str(o, s->sc.mats[i].name);
            fprintf(o, ",\"exitance\":");
            js_v3(o, s->sc.mats[i].emit);
            fputc('}', o);
        }
}

static void info_texture(const tds_map *t, int found, FILE *o)
{
    if (!t->present || !t->file[0]) {
        fputs("null", o);
        return;
    }
    fprintf(o, "{\"file\":");
    js_str(o, t->file);
    fprintf(o, ",\"found\":%s,\"amount\":", found ? "true" : "false");
    js_num(o, t->amount);
    fprintf(o, ",\"tiling\":%u,\"u_scale\":", t->tiling);
    js_num(o, t->u_scale);
    fprintf(o, ",\"v_scale\":");
    js_num(o, t->v_scale);
    fprintf(o, ",\"u_offset\":");
    js_num(o, t->u_offset);
    fprintf(o, ",\"v_offset\":");
    js_num(o, t->v_offset);
    fprintf(o, ",\"rotation\":");
    js_num(o, t->rotation);
    fputc('}', o);
}

/* the file's materials and what the renderer made of them */
static void info_materials(const render_scene *s, FILE *o)
{
    const tds_file *f = s->sc.tds;
    int i;
    for (i = 0; i < f->nmaterials; i++) {
        const tds_material *t = &f->materials[i];
        const scene_material *m = &s->sc.mats[i];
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
        info_texture(&t->tex1, m->texture[0] != 0, o);
        /* the other maps: the renderer's (found: decoded) and those it
         * has no place for (found false, named in a warning) */
        fprintf(o, ",\"maps\":{\"specular\":");
        info_texture(&t->spec, m->maps[SCENE_MAP_SPECULAR].path[0] != 0, o);
        fprintf(o, ",\"opacity\":");
        info_texture(&t->opac, m->maps[SCENE_MAP_OPACITY].path[0] != 0, o);
        fprintf(o, ",\"bump\":");
        info_texture(&t->bump, m->maps[SCENE_MAP_BUMP].path[0] != 0, o);
        fprintf(o, ",\"second_texture\":");
        info_texture(&t->tex2, 0, o);
        fprintf(o, ",\"shininess\":");
        info_texture(&t->shin, 0, o);
        fprintf(o, ",\"self_illumination\":");
        info_texture(&t->selfi, m->maps[SCENE_MAP_GLOW].path[0] != 0, o);
        fprintf(o, ",\"masks\":%d}", t->masks);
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
}

static void info_options(const render_scene *s, FILE *o)
{
    int nopt, k;
    const cfg_info *t = cfg_table(&nopt);
    for (k = 0; k < nopt; k++) {
        char v[96];
        cfg_format(&s->opt, k, v, sizeof v);
        fprintf(o, "%s\"%s\":", k ? "," : "", t[k].name);
        if (t[k].type == CFG_ENUM)
            js_str(o, v);
        else if (!strcmp(v, "none"))
            fputs("null", o);
        else if (t[k].type == CFG_VEC3)
            js_v3(o, (const double *)((const char *)&s->opt + t[k].offset));
        else
            fputs(v, o);
    }
}

/* the leave-out analysis, and the frames that reuse an earlier frame's
 * photon maps */
static int info_left_out(const render_scene *s, FILE *o, err_ctx *e)
{
    int i;
    for (i = 0; i < s->nleft; i++) {
        fprintf(o, "%s\n {\"what\":", i ? "," : "");
        js_str(o, s->left[i].what);
        fprintf(o, ",\"why\":");
        js_str(o, s->left[i].why);
        fputc('}', o);
    }
    if (s->leave_out && s->ig->photon_maps) {
        long long scanned, total;
        int n = still_frames(s, &scanned, &total);
        if (n < 0)
            return err_set(e, "out of memory");
        if (n > 0) {
            char why[300], part[120] = "";
            if (scanned < total)
                snprintf(part, sizeof part,
                         " (the first %lld after the first frame were "
                         "examined, of %lld)",
                         scanned, total);
            snprintf(why, sizeof why,
                     "nothing that affects light moves into %d of the frames%s: "
                     "each reuses the maps of the frame where its still run starts",
                     n, part);
            fprintf(o, "%s\n {\"what\":\"photon-map tracing\",\"why\":", i ? "," : "");
            js_str(o, why);
            fputc('}', o);
        }
    }
    return 0;
}

/* frame fr's world matrices (instances too), world boxes and camera */
static void info_frame(const render_scene *s, FILE *o, const tds_pose *p, int fr, int first)
{
    const tds_file *f = s->sc.tds;
    const tds_camera *cam = cur_camera(s);
    tds_camera_state cs;
    int i;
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
    scene_camera_state(&s->sc, p, fr, &cs);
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
    /* the default camera that follows what moves (stage.c) */
    fprintf(o, ",\"follows_objects\":%s}}",
            s->sc.camera == TDS_NONE && s->sc.nfollow > 0 ? "true" : "false");
}

static int info_frames(const render_scene *s, FILE *o, int first, int last, err_ctx *e)
{
    const tds_file *f = s->sc.tds;
    tds_pose *p = tds_pose_new(f);
    long long fl64;
    if (!p)
        return err_set(e, "out of memory");
    fprintf(o, ",\n\"frames_eval\":[");
    for (fl64 = first; fl64 <= last; fl64++) { /* long long: last may be INT_MAX */
        int fr = (int)fl64;
        tds_eval(f, fr, p);
        if (p->overflows)
            err_warn(e,
                     "%s: frame %d: %d node transforms overflow (scales too large); "
                     "those nodes follow their parents only",
                     f->path, fr, p->overflows);
        info_frame(s, o, p, fr, first);
    }
    fputc(']', o);
    tds_pose_free(p);
    return 0;
}

/* RM_AUTO: the pilot's measure of each part and what it kept (null for
 * another mode) */
static void info_auto(const render_scene *s, FILE *o)
{
    render_auto_part p;
    double sec = 0;
    int i, n = render_auto(s, -1, NULL, &sec);
    if (!n) {
        fprintf(o, "null");
        return;
    }
    fprintf(o, "{\"mode\":\"%s\",\"pilot_seconds\":", s->ig->name);
    js_num(o, sec);
    fprintf(o, ",\"smooth_share\":");
    js_num(o, s->pilot.smooth);
    fprintf(o, ",\"adaptive_anti_aliasing\":%s", s->adaptive_aa ? "true" : "false");
    fprintf(o, ",\"parts\":[");
    for (i = 0; i < n; i++) {
        render_auto(s, i, &p, NULL);
        fprintf(o, "%s\n {\"what\":", i ? "," : "");
        js_str(o, p.what);
        fprintf(o, ",\"mean_levels\":");
        js_num(o, p.mean);
        fprintf(o, ",\"p99_levels\":");
        js_num(o, p.p99);
        fprintf(o, ",\"caustic_sites\":");
        js_num(o, p.sites);
        fprintf(o, ",\"kept\":%s,\"why\":", p.kept ? "true" : "false");
        js_str(o, p.why);
        fputc('}', o);
    }
    fprintf(o, "]}");
}

int render_info_json(const render_scene *s, FILE *o, int with_eval, int first, int last,
                     err_ctx *e)
{
    const tds_file *f = s->sc.tds;
    fprintf(o, "{\"file\":");
    js_str(o, f->path);
    fprintf(o, ",\n\"frames\":[%d,%d],\n\"keyframer\":%s,\n\"current_frame\":", s->sc.first_frame,
            s->sc.last_frame, f->has_keyframer ? "true" : "false");
    js_num(o, f->has_current_frame ? f->current_frame : 0);
    fprintf(o, ",\n\"%s\":\"%s\",\n\"auto\":", CFG_MODE, s->ig->name);
    info_auto(s, o);
    fprintf(o, ",\n\"objects\":[");
    if (info_objects(s, o, e))
        return -1;
    fprintf(o, "],\n\"cameras\":[");
    info_cameras(s, o);
    fprintf(o, "],\n\"lights\":[");
    info_lights(s, o);
    fprintf(o, "],\n\"environment\":");
    info_emitters(s, o);
    fprintf(o, "],\n\"materials\":[");
    info_materials(s, o);
    fprintf(o, "],\n\"options\":{");
    info_options(s, o);
    fprintf(o, "},\n\"left_out\":[");
    if (info_left_out(s, o, e))
        return -1;
    fputc(']', o);
    if (with_eval && info_frames(s, o, first, last, e))
        return -1;
    fprintf(o, "}\n");
    return 0;
}
