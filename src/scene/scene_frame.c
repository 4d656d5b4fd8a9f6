/* The per-frame pose (scene.h's scene_frame_*): the keyframer evaluated
 * at a frame into instances (M, M^-1, world bounds), camera, lights, area
 * lights and mirror planes, the two-level top level over the world boxes
 * and, for scene_scene.world, the frame's world-space BVH8.  Reads the
 * built scene only; the stage (stage.c) and the renderer call it. */
#include "scene.h"

#include "scene_parts.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- frames ---------------------------------------------------------------- */

/* rays: 0 for a frame whose pose, lights and camera are read but at which
 * no ray is cast (the photon-map cache's light comparison, --info, the
 * stage, the preview): it skips the world BVH8, rebuilt at every
 * scene_frame_set and the largest cost of a frame before its rays */
static scene_frame *frame_new(const scene_scene *s, int rays)
{
    int i;
    scene_frame *fr = calloc(1, sizeof *fr);
    if (!fr)
        return NULL;
    fr->pose = tds_pose_new(s->tds);
    fr->inst = calloc((size_t)(s->nplaces ? s->nplaces : 1), sizeof *fr->inst);
    fr->lights = calloc((size_t)(s->nlights ? s->nlights : 1), sizeof *fr->lights);
    fr->areas = calloc((size_t)(s->nareas ? s->nareas : 1), sizeof *fr->areas);
    fr->light_cdf = calloc((size_t)(s->nlights + s->nareas + 1), sizeof *fr->light_cdf);
    fr->boxes = calloc((size_t)(s->nplaces ? s->nplaces : 1), sizeof *fr->boxes);
    fr->live = calloc((size_t)(s->nplaces ? s->nplaces : 1), sizeof *fr->live);
    fr->mirrors = calloc((size_t)(s->nmirrors ? s->nmirrors : 1), sizeof *fr->mirrors);
    if (!fr->pose || !fr->inst || !fr->lights || !fr->areas || !fr->light_cdf || !fr->boxes ||
        !fr->live || !fr->mirrors || bvh_alloc(&fr->top, (uint32_t)s->nplaces)) {
        scene_frame_free(fr);
        return NULL;
    }
    if (s->world && rays) { /* room for every placement at once: scene_frame_set cannot fail */
        uint32_t nt = s->place_first[s->nplaces];
        err_ctx e;
        err_init(&e, NULL, NULL);
        fr->world = bvh8_new(nt, &e);
        fr->wv = malloc(sizeof *fr->wv * ((size_t)s->world_verts + 1));
        fr->wt = malloc(sizeof *fr->wt * ((size_t)nt + 1));
        fr->wid = malloc(sizeof *fr->wid * ((size_t)nt + 1));
        fr->wng = malloc(sizeof *fr->wng * ((size_t)nt + 1));
        fr->wm = calloc((size_t)s->nplaces + 1, sizeof *fr->wm);
        fr->wvis = calloc((size_t)s->nplaces + 1, sizeof *fr->wvis);
        fr->kpose = tds_pose_new(s->tds);
        fr->km = calloc((size_t)s->nplaces + 1, sizeof *fr->km);
        fr->em = calloc((size_t)s->nplaces + 1, sizeof *fr->em);
        fr->kvis = calloc((size_t)s->nplaces + 1, sizeof *fr->kvis);
        fr->evis = calloc((size_t)s->nplaces + 1, sizeof *fr->evis);
        fr->wkey = NAN;
        if (!fr->world || !fr->wv || !fr->wt || !fr->wid || !fr->wng || !fr->wm || !fr->wvis ||
            !fr->kpose || !fr->km || !fr->em || !fr->kvis || !fr->evis) {
            scene_frame_free(fr);
            return NULL;
        }
    }
    for (i = 0; i < s->nareas; i++) {
        uint32_t n = s->areas[i].ntris;
        scene_area_state *a = &fr->areas[i];
        a->ntris = n;
        a->v = malloc(sizeof *a->v * n);
        a->n = malloc(sizeof *a->n * n);
        a->cdf = malloc(sizeof *a->cdf * n);
        if (!a->v || !a->n || !a->cdf) {
            fr->nareas_alloc = i + 1;
            scene_frame_free(fr);
            return NULL;
        }
    }
    fr->nareas_alloc = s->nareas;
    return fr;
}

scene_frame *scene_frame_new(const scene_scene *s)
{
    return frame_new(s, 1);
}

scene_frame *scene_frame_new_pose(const scene_scene *s)
{
    return frame_new(s, 0);
}

void scene_frame_free(scene_frame *fr)
{
    int i;
    if (!fr)
        return;
    for (i = 0; fr->areas && i < fr->nareas_alloc; i++) {
        free(fr->areas[i].v);
        free(fr->areas[i].n);
        free(fr->areas[i].cdf);
    }
    tds_pose_free(fr->pose);
    bvh_free(&fr->top);
    bvh8_free(fr->world);
    free(fr->wv);
    free(fr->wt);
    free(fr->wid);
    free(fr->wng);
    free(fr->wm);
    free(fr->wvis);
    tds_pose_free(fr->kpose);
    free(fr->km);
    free(fr->em);
    free(fr->kvis);
    free(fr->evis);
    free(fr->boxes);
    free(fr->live);
    free(fr->inst);
    free(fr->lights);
    free(fr->areas);
    free(fr->light_cdf);
    free(fr->mirrors);
    free(fr);
}

static geom_box world_box(geom_box b, const mx_mat4 *m)
{
    geom_box w;
    int i;
    w.lo = mx_v3(HUGE_VAL, HUGE_VAL, HUGE_VAL);
    w.hi = mx_v3(-HUGE_VAL, -HUGE_VAL, -HUGE_VAL);
    for (i = 0; i < 8; i++) {
        mx_vec3 c = mx_point(*m, mx_v3(i & 1 ? b.hi.x : b.lo.x, i & 2 ? b.hi.y : b.lo.y,
                                       i & 4 ? b.hi.z : b.lo.z));
        w.lo = mx_v3(fmin(w.lo.x, c.x), fmin(w.lo.y, c.y), fmin(w.lo.z, c.z));
        w.hi = mx_v3(fmax(w.hi.x, c.x), fmax(w.hi.y, c.y), fmax(w.hi.z, c.z));
    }
    return w;
}

static void set_lights_cdf(const scene_scene *s, scene_frame *fr)
{
    int i, k;
    double total = 0;
    for (i = 0; i < s->nareas; i++) {
        const scene_area *ar = &s->areas[i];
        const scene_instance *in = &fr->inst[ar->obj];
        const scene_object *o = &s->objs[s->places[ar->obj].obj];
        scene_area_state *st = &fr->areas[i];
        uint32_t t;
        st->area = 0;
        for (t = 0; t < ar->ntris; t++) {
            const uint32_t *fv = o->otri[ar->tris[t]];
            mx_vec3 c;
            for (k = 0; k < 3; k++)
                st->v[t][k] = mx_point(in->ftw, scene_stored_vertex(o, fv[k]));
            c = mx_cross(mx_sub(st->v[t][1], st->v[t][0]), mx_sub(st->v[t][2], st->v[t][0]));
            st->area += 0.5 * mx_len(c);
            st->cdf[t] = st->area;
            st->n[t] = mx_norm(c); /* counter-clockwise: the front, where it emits */
        }
        st->visible = in->visible && st->area > 0;
        for (k = 0; k < 3; k++) {
            st->exitance[k] = s->mats[ar->mat].emit[k];
            st->power[k] = st->visible ? st->exitance[k] * st->area : 0;
        }
    }
    /* one light per next event, in proportion to its power (thesis sec.
     * 2.8: P*_i = P_i / p_i) */
    for (i = 0; i < s->nlights + s->nareas; i++) {
        const double *pw = i < s->nlights ? fr->lights[i].power : fr->areas[i - s->nlights].power;
        double w = (i < s->nlights && !s->lights[i].on) ? 0 : mx_avg3(pw);
        total += w > 0 ? w : 0;
        fr->light_cdf[i] = total;
    }
    fr->light_total = total;
}

int scene_frame_same_light(const scene_scene *s, const scene_frame *a, const scene_frame *b)
{
    int i;
    for (i = 0; i < s->nplaces; i++)
        if (a->inst[i].visible != b->inst[i].visible ||
            memcmp(&a->inst[i].m, &b->inst[i].m, sizeof a->inst[i].m))
            return 0;
    for (i = 0; i < s->nlights; i++) {
        const scene_light_state *p = &a->lights[i], *q = &b->lights[i];
        if (memcmp(&p->position, &q->position, sizeof p->position) ||
            memcmp(&p->axis, &q->axis, sizeof p->axis) || p->cos_hot != q->cos_hot ||
            p->cos_fall != q->cos_fall || memcmp(p->power, q->power, sizeof p->power))
            return 0;
    }
    for (i = 0; i < s->nareas; i++) {
        const scene_area_state *p = &a->areas[i], *q = &b->areas[i];
        if (p->visible != q->visible || p->ntris != q->ntris ||
            memcmp(p->power, q->power, sizeof p->power) ||
            memcmp(p->v, q->v, sizeof *p->v * p->ntris))
            return 0;
    }
    return 1;
}

/* placement i's matrix, its inverse and its visibility in pose (the
 * keyframer at frame): a singular matrix (a zero scale key: the object
 * has no extent) leaves it unseen and the inverse the identity */
static void place_at(const scene_scene *s, const tds_pose *pose, int i, double frame, mx_mat4 *m,
                     mx_mat4 *inv, int *visible)
{
    int ob = s->places[i].obj, node = s->places[i].node;
    const scene_object *o = &s->objs[ob];
    /* a singular M_local: the stored vertices are object space and stay */
    if (node == TDS_NONE) { /* the mesh's own node */
        *m = o->local_ok ? pose->object[o->mesh] : mx_identity();
        *visible = pose->visible[o->mesh];
    } else { /* an instance: the same mesh under another node */
        *m = o->local_ok ? pose->node_object[node] : mx_identity();
        *visible = !o->hidden && !tds_track_eval_bool(&s->tds->nodes[node].hide, frame);
    }
    if (!mx_inverse(*m, inv)) {
        *visible = 0;
        *inv = mx_identity();
    }
}

/* every placement's matrix and visibility at frame g, into m and vis */
static void places_at(const scene_scene *s, scene_frame *fr, double g, mx_mat4 *m, int *vis)
{
    int i;
    mx_mat4 inv;
    tds_eval(s->tds, g, fr->kpose);
    for (i = 0; i < s->nplaces; i++)
        place_at(s, fr->kpose, i, g, &m[i], &inv, &vis[i]);
}

/* the frame's own matrices and visibility (fr->inst) into em and evis */
static void own_places(const scene_scene *s, scene_frame *fr)
{
    int i;
    for (i = 0; i < s->nplaces; i++) {
        fr->em[i] = fr->inst[i].m;
        fr->evis[i] = fr->inst[i].visible;
    }
}

/* 1 when the frame's placements have the matrices m and visibility vis
 * (matrices only where visible), or (vis_only) that visibility */
static int same_places(const scene_scene *s, const scene_frame *fr, const mx_mat4 *m,
                       const int *vis, int vis_only)
{
    int i;
    for (i = 0; i < s->nplaces; i++)
        if (vis[i] != fr->inst[i].visible ||
            (!vis_only && vis[i] && memcmp(&m[i], &fr->inst[i].m, sizeof m[i])))
            return 0;
    return 1;
}

/* the visible placements' triangles in world space under matrices m (the
 * object-space vertices through M, so that t is the object-space t), into
 * wv, wt and wid, and (normals: m is the frame's own) each face's world
 * normal; returns their count */
static uint32_t world_fill(const scene_scene *s, scene_frame *fr, const mx_mat4 *m,
                           const int *vis, int normals)
{
    uint32_t nv = 0, nt = 0, k;
    int i;
    for (i = 0; i < s->nplaces; i++) {
        const scene_object *o = &s->objs[s->places[i].obj];
        uint32_t nf = s->place_first[i + 1] - s->place_first[i];
        if (!vis[i] || !nf)
            continue;
        for (k = 0; k < o->nov; k++)
            fr->wv[nv + k] = mx_point(m[i], o->ov[k]);
        for (k = 0; k < nf; k++) {
            fr->wt[nt + k][0] = o->otri[k][0] + nv;
            fr->wt[nt + k][1] = o->otri[k][1] + nv;
            fr->wt[nt + k][2] = o->otri[k][2] + nv;
            fr->wid[nt + k] = s->place_first[i] + k;
            if (normals) /* once per frame rather than once per hit */
                fr->wng[s->place_first[i] + k] = scene_face_normal(o, &fr->inst[i], k);
        }
        nv += o->nov;
        nt += nf;
    }
    return nt;
}

/* the tree as built over the triangles under m and vis, which wm and wvis
 * then hold */
static void world_plain(const scene_scene *s, scene_frame *fr, const mx_mat4 *m, const int *vis,
                        int normals)
{
    uint32_t nt = world_fill(s, fr, m, vis, normals);
    bvh8_build(fr->world, fr->wv, (const uint32_t(*)[3])fr->wt, fr->wid, nt);
    memcpy(fr->wm, m, sizeof *m * (size_t)s->nplaces);
    memcpy(fr->wvis, vis, sizeof *vis * (size_t)s->nplaces);
    fr->wplain = 1;
    fr->wvalid = 1;
}

/* the tree as built at the run's first frame k (km, kvis), unless it is
 * held already (wtopo), and its measure */
static void key_build(const scene_scene *s, scene_frame *fr, int normals)
{
    if (fr->wtopo)
        return;
    world_plain(s, fr, fr->km, fr->kvis, normals);
    fr->wtopo = 1;
    fr->wsah = bvh8_get_stats(fr->world).sah;
}

/* scene_scene.world: the frame's world tree.  Frame f's is a function of
 * f alone: k the first frame of f's run of SCENE_REFIT_FRAMES (counted
 * from the animation's first), e the run's last; where nothing moved
 * from k to f, the tree built over f's triangles; where the visible
 * placements are k's and a refit of k's tree to e's triangles measures
 * at most SCENE_REFIT_SAH times k's tree (the run's motion keeps the tree
 * good), k's tree refitted to f (a pass over the tree instead of a
 * build); else the tree built over f's triangles.  What the frame already
 * holds is kept or refitted where that gives the same tree. */
static void world_build(const scene_scene *s, scene_frame *fr)
{
    double f = floor(fr->frame),
           k = s->first_frame +
               floor((f - s->first_frame) / SCENE_REFIT_FRAMES) * SCENE_REFIT_FRAMES,
           e = k + SCENE_REFIT_FRAMES - 1 < s->last_frame ? k + SCENE_REFIT_FRAMES - 1
                                                          : s->last_frame;
    size_t np = (size_t)s->nplaces;
    uint32_t nt;
    int i, seen_as_k; /* the frame's visible placements are k's */
    if (e < k)
        e = k;
    if (!(fr->wkey == k)) { /* k's placements, and whether the tree held is k's build */
        places_at(s, fr, k, fr->km, fr->kvis);
        fr->wtopo = fr->wvalid && fr->wplain &&
                    !memcmp(fr->wvis, fr->kvis, sizeof *fr->kvis * np);
        for (i = 0; fr->wtopo && i < s->nplaces; i++)
            fr->wtopo = !fr->kvis[i] || !memcmp(&fr->wm[i], &fr->km[i], sizeof fr->km[i]);
        if (fr->wtopo)
            fr->wsah = bvh8_get_stats(fr->world).sah;
        fr->wkey = k;
        fr->wd = -1;
    }
    if (same_places(s, fr, fr->km, fr->kvis, 0)) { /* nothing moved since k: k's build */
        if (!fr->wtopo) {
            key_build(s, fr, 1);
        } else if (!fr->wplain) { /* refitted to another frame of the run: back to k's */
            nt = world_fill(s, fr, fr->km, fr->kvis, 1);
            if (bvh8_refit(fr->world, fr->wv, (const uint32_t(*)[3])fr->wt, nt, 1) < 0) {
                fr->wtopo = 0; /* not the build's triangles: built again */
                key_build(s, fr, 1);
                return;
            }
            memcpy(fr->wm, fr->km, sizeof *fr->km * np);
            memcpy(fr->wvis, fr->kvis, sizeof *fr->kvis * np);
            fr->wplain = 1;
        }
        return;
    }
    if (fr->wvalid && !fr->wplain && same_places(s, fr, fr->wm, fr->wvis, 0))
        return; /* k's tree, refitted to these placements already */
    seen_as_k = same_places(s, fr, fr->km, fr->kvis, 1);
    if (seen_as_k && fr->wd < 0) {
        /* k's tree refitted to e's placements: good enough for the run? */
        key_build(s, fr, 0);
        places_at(s, fr, e, fr->em, fr->evis);
        fr->wd = !memcmp(fr->evis, fr->kvis, sizeof *fr->kvis * np);
        if (fr->wd) { /* -1: a tree that cannot be refitted to them */
            double q;
            nt = world_fill(s, fr, fr->em, fr->evis, 0);
            q = bvh8_refit(fr->world, fr->wv, (const uint32_t(*)[3])fr->wt, nt, 0);
            fr->wd = q >= 0 && q <= SCENE_REFIT_SAH * fr->wsah;
        }
    }
    own_places(s, fr);             /* em and evis: the frame's own from here on */
    if (fr->wd > 0 && seen_as_k) { /* refit k's tree to f */
        key_build(s, fr, 0);
        nt = world_fill(s, fr, fr->em, fr->evis, 1);
        if (bvh8_refit(fr->world, fr->wv, (const uint32_t(*)[3])fr->wt, nt, 1) >= 0) {
            memcpy(fr->wm, fr->em, sizeof *fr->em * np);
            memcpy(fr->wvis, fr->evis, sizeof *fr->evis * np);
            fr->wplain = 0;
            fr->wvalid = 1;
            return;
        }
        fr->wvalid = 0; /* not refitted: f's own build below */
    }
    /* f's own build (others visible than at k, or the run moves too much) */
    if (!(fr->wvalid && fr->wplain && same_places(s, fr, fr->wm, fr->wvis, 0)))
        world_plain(s, fr, fr->em, fr->evis, 1);
    fr->wtopo = 0;
}

void scene_frame_set(const scene_scene *s, scene_frame *fr, double frame)
{
    const tds_file *f = s->tds;
    int i, c;
    fr->frame = frame;
    tds_eval(f, frame, fr->pose);
    for (i = 0; i < s->nplaces; i++) {
        scene_instance *in = &fr->inst[i];
        int ob = s->places[i].obj;
        const scene_object *o = &s->objs[ob];
        place_at(s, fr->pose, i, frame, &in->m, &in->minv, &in->visible);
        in->box = world_box(s->objs[ob].box, &in->m);
        {
            mx_mat4 ftw = in->m, fi;
            double det;
            if (o->local_ok)
                ftw = mx_mul(in->m, o->local_inv);
            det = ftw.m[0][0] * (ftw.m[1][1] * ftw.m[2][2] - ftw.m[1][2] * ftw.m[2][1]) -
                  ftw.m[0][1] * (ftw.m[1][0] * ftw.m[2][2] - ftw.m[1][2] * ftw.m[2][0]) +
                  ftw.m[0][2] * (ftw.m[1][0] * ftw.m[2][1] - ftw.m[1][1] * ftw.m[2][0]);
            in->fsign = det < 0 ? -1 : 1;
            if (!mx_inverse(ftw, &fi))
                fi = mx_identity();
            in->fnrm = mx_transpose(fi);
            in->ftw = ftw;
        }
    }
    /* the visible planar mirrors' world planes: the stored-space plane
     * through the placement's matrix (normals by its inverse transpose) */
    fr->nmirrors = 0;
    for (i = 0; i < s->nmirrors; i++) {
        const scene_instance *in = &fr->inst[s->mirrors[i]];
        const scene_object *o = &s->objs[s->places[s->mirrors[i]].obj];
        mx_vec3 n = mx_norm(mx_dir(in->fnrm, o->plane_n));
        scene_mirror_state *ms = &fr->mirrors[fr->nmirrors];
        if (!in->visible || !(mx_dot(n, n) > 0))
            continue;
        ms->place = s->mirrors[i];
        ms->p = mx_point(in->ftw, o->plane_p);
        ms->n = n;
        ms->box = in->box;
        fr->nmirrors++;
    }
    {
        /* the two-level structure's top: a BVH over the visible objects */
        uint32_t n = 0;
        for (i = 0; i < s->nplaces; i++) {
            fr->boxes[i] = fr->inst[i].box;
            if (fr->inst[i].visible)
                fr->live[n++] = (uint32_t)i;
        }
        bvh_build(&fr->top, fr->boxes, fr->live, n);
    }
    if (fr->world)
        world_build(s, fr);
    {
        tds_camera_state cs;
        mx_mat4 cf;
        scene_camera *sc = &fr->cam;
        scene_camera_state(s, fr->pose, frame, &cs);
        sc->position = cs.position;
        sc->target = cs.target;
        sc->fov = cs.fov;
        sc->roll = cs.roll;
        /* a field of view of 180 degrees or more (a lens under 13.3 mm)
         * has no pinhole image: it is clamped, and the renderer warns */
        sc->fov_clamped = !(sc->fov >= 0.1 && sc->fov <= 179);
        if (sc->fov_clamped)
            sc->fov = sc->fov > 179 ? 179 : 0.1;
        sc->at_target = mx_len(mx_sub(sc->target, sc->position)) == 0;
        cf = tds_camera_frame(sc->position, sc->target, sc->roll);
        sc->right = mx_v3(cf.m[0][0], cf.m[1][0], cf.m[2][0]);
        sc->up = mx_v3(cf.m[0][1], cf.m[1][1], cf.m[2][1]);
        sc->forward = mx_v3(-cf.m[0][2], -cf.m[1][2], -cf.m[2][2]);
    }
    for (i = 0; i < s->nlights; i++) {
        const tds_light_state *ls;
        const tds_light *l;
        scene_light_state *st = &fr->lights[i];
        if (s->lights[i].node_light == TDS_NONE) { /* a default light */
            st->position = s->lights[i].rig == SCENE_RIG_CAMERA ? fr->cam.position
                                                                : s->lights[i].pos;
            memcpy(st->power, s->lights[i].power, sizeof st->power);
            continue;
        }
        ls = &fr->pose->light[s->lights[i].node_light];
        l = &f->lights[s->lights[i].node_light];
        st->position = ls->position;
        st->axis = mx_norm(mx_sub(ls->target, ls->position));
        /* 3D Studio's hotspot and falloff are full cone angles in degrees */
        st->cos_hot = cos(0.5 * fmin(ls->hotspot, ls->falloff) * MX_PI / 180.0);
        st->cos_fall = cos(0.5 * ls->falloff * MX_PI / 180.0);
        for (c = 0; c < 3; c++) /* a colour track may overshoot its keys: clamped too */
            scene_light_channel(ls->color[c], l->multiplier, s->set.light_power, &st->power[c]);
    }
    set_lights_cdf(s, fr);
}

/* the following default camera's target at frame f: a Catmull-Rom spline
 * through the samples (the ends held) */
static mx_vec3 follow_at(const scene_scene *s, double f)
{
    const double *fk = s->follow_frame;
    const mx_vec3 *p = s->follow_target;
    int n = s->nfollow, k = 0;
    double u, u2, u3, w[4];
    mx_vec3 a, b, c, d;
    if (n == 1 || f <= fk[0])
        return p[0];
    if (f >= fk[n - 1])
        return p[n - 1];
    while (k + 2 < n && f >= fk[k + 1])
        k++;
    u = (f - fk[k]) / (fk[k + 1] - fk[k]);
    a = p[k > 0 ? k - 1 : 0];
    b = p[k];
    c = p[k + 1];
    d = p[k + 2 < n ? k + 2 : n - 1];
    u2 = u * u;
    u3 = u2 * u;
    w[0] = 0.5 * (-u3 + 2 * u2 - u);
    w[1] = 0.5 * (3 * u3 - 5 * u2 + 2);
    w[2] = 0.5 * (-3 * u3 + 4 * u2 + u);
    w[3] = 0.5 * (u3 - u2);
    return mx_add(mx_add(mx_scale3(a, w[0]), mx_scale3(b, w[1])),
                  mx_add(mx_scale3(c, w[2]), mx_scale3(d, w[3])));
}

void scene_camera_state(const scene_scene *s, const tds_pose *pose, double frame,
                        tds_camera_state *out)
{
    const scene_settings *o = &s->set;
    if (s->camera != TDS_NONE) {
        *out = pose->camera[s->camera];
    } else if (s->nfollow > 0) {
        out->target = follow_at(s, frame);
        out->position = mx_add(out->target, s->follow_offset);
        out->fov = 2400.0 / s->default_camera.lens;
        out->roll = s->default_camera.roll;
    } else {
        out->position = s->default_camera.position;
        out->target = s->default_camera.target;
        out->fov = 2400.0 / s->default_camera.lens;
        out->roll = s->default_camera.roll;
    }
    if (!isnan(o->camera_position[0]))
        out->position = mx_v3(o->camera_position[0], o->camera_position[1],
                              o->camera_position[2]);
    if (!isnan(o->camera_target[0]))
        out->target = mx_v3(o->camera_target[0], o->camera_target[1], o->camera_target[2]);
    if (o->camera_fov > 0)
        out->fov = o->camera_fov;
    else if (o->camera_lens > 0)
        out->fov = 2400.0 / o->camera_lens;
    if (!isnan(o->camera_roll))
        out->roll = o->camera_roll;
}

int scene_frame_sphere(const scene_frame *fr, mx_vec3 *centre, double *radius)
{
    geom_box b;
    if (!fr->top.nnodes)
        return 0;
    b = fr->top.nodes[0].box;
    *centre = mx_scale3(mx_add(b.lo, b.hi), 0.5);
    *radius = 0.5 * mx_len(mx_sub(b.hi, b.lo));
    return isfinite(*radius) && *radius > 0;
}
