/* The keyframer: Kochanek-Bartels splines (Kochanek & Bartels 1984, in the
 * form of the 3D Studio R4 SDK that lib3ds also follows), 3D Studio's ease
 * curve, quaternion squad for rotations, and the node hierarchy.
 *
 * Where this differs from lib3ds (doc/conventions.md): end keys get half-chord
 * tangents (the missing neighbour is taken as a copy of the end key, so the
 * TCB formula sees a zero chord on that side); ease-to/ease-from reshape the
 * segment parameter; a child of a camera hangs from the camera's frame.
 * Like lib3ds, rotations take the short way between keys. */
#include "tds.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define TWO_PI 6.283185307179586

static int track_mode(const tds_track *t)
{
    return (int)(t->flags & 3u);
}

/* TCB weights of key c between neighbours (frames fp_, fn_ away).  With a
 * missing side the time adjustment is off (both factors 1). */
static void tcb_weights(const tds_key *c, double dprev, double dnext, int both, double *ksm,
                        double *ksp, double *kdm, double *kdp)
{
    double fp = 1, fn = 1, tm, cm, cp, bm, bp;
    if (both) {
        double dt = 0.5 * (dprev + dnext), ac = fabs(c->cont);
        fp = dprev / dt;
        fn = dnext / dt;
        fp = fp + ac - ac * fp; /* continuity softens the time adjustment */
        fn = fn + ac - ac * fn;
    }
    cm = 1 - c->cont;
    tm = 0.5 * (1 - c->tens);
    cp = 2 - cm;
    bm = 1 - c->bias;
    bp = 2 - bm;
    *ksm = tm * cm * bp * fp;
    *ksp = tm * cp * bm * fp;
    *kdm = tm * cp * bp * fn;
    *kdp = tm * cm * bm * fn;
}

/* neighbour of key i on side dir (-1/+1), with the frame distance;
 * NULL at an open end.  A looping track wraps around, its first and last
 * key standing for the same moment. */
static const tds_key *neighbour(const tds_track *t, uint32_t i, int dir, double *dist)
{
    uint32_t n = t->nkeys;
    double period = t->keys[n - 1].frame - t->keys[0].frame;
    if (dir < 0) {
        if (i > 0) {
            *dist = t->keys[i].frame - t->keys[i - 1].frame;
            return &t->keys[i - 1];
        }
        if (track_mode(t) == TDS_TRACK_LOOP && n > 2 && period > 0) {
            *dist = t->keys[n - 1].frame - t->keys[n - 2].frame;
            return &t->keys[n - 2];
        }
    } else {
        if (i + 1 < n) {
            *dist = t->keys[i + 1].frame - t->keys[i].frame;
            return &t->keys[i + 1];
        }
        if (track_mode(t) == TDS_TRACK_LOOP && n > 2 && period > 0) {
            *dist = t->keys[1].frame - t->keys[0].frame;
            return &t->keys[1];
        }
    }
    return NULL;
}

/* log of the rotation from a to b, taking the short way */
static mx_quat ln_dif(mx_quat a, mx_quat b)
{
    if (mx_qdot(a, b) < 0)
        b = mx_q(-b.x, -b.y, -b.z, -b.w);
    return mx_qln(mx_qmul(mx_qinv(a), b));
}

void tds_track_setup(tds_track *t)
{
    uint32_t i, n = t->nkeys;
    int nv = t->type == TDS_TRACK_FLOAT ? 1 : 3;
    if (t->type == TDS_TRACK_BOOL)
        return; /* frames only: no tangents */
    for (i = 0; i < n; i++) {
        tds_key *c = &t->keys[i];
        const tds_key *p, *q;
        double dp = 0, dn = 0, ksm, ksp, kdm, kdp;
        int j;
        memset(c->ds, 0, sizeof c->ds);
        memset(c->dd, 0, sizeof c->dd);
        if (n < 2) {
            if (t->type == TDS_TRACK_ROT) {
                c->ds[0] = c->dd[0] = c->q.x;
                c->ds[1] = c->dd[1] = c->q.y;
                c->ds[2] = c->dd[2] = c->q.z;
                c->ds[3] = c->dd[3] = c->q.w;
            }
            continue;
        }
        p = neighbour(t, i, -1, &dp);
        q = neighbour(t, i, +1, &dn);
        tcb_weights(c, dp, dn, p && q, &ksm, &ksp, &kdm, &kdp);
        if (t->type != TDS_TRACK_ROT) {
            for (j = 0; j < nv; j++) {
                /* the chord on a missing side is zero: half-chord end keys */
                double dm = 0, dpl = 0;
                if (p)
                    dm = c->v[j] - p->v[j];
                if (q)
                    dpl = q->v[j] - c->v[j];
                if (p && i == 0) /* wrapped: key n-1 equals key 0 */
                    dm = t->keys[n - 1].v[j] - p->v[j];
                if (q && i == n - 1)
                    dpl = q->v[j] - t->keys[0].v[j];
                c->ds[j] = ksm * dm + ksp * dpl;
                c->dd[j] = kdm * dm + kdp * dpl;
            }
        } else {
            /* tangents in the log space of the orientations (lib3ds form) */
            mx_quat qm = mx_q(0, 0, 0, 0), qn = mx_q(0, 0, 0, 0), a, b, ea, eb;
            mx_quat cq = c->q;
            if (p)
                qm = ln_dif(p->q, i == 0 ? t->keys[n - 1].q : cq);
            if (q)
                qn = ln_dif(i == n - 1 ? t->keys[0].q : cq, q->q);
            a = mx_q(0.5 * (kdm * qm.x + (kdp - 1) * qn.x), 0.5 * (kdm * qm.y + (kdp - 1) * qn.y),
                     0.5 * (kdm * qm.z + (kdp - 1) * qn.z), 0);
            b = mx_q(0.5 * ((1 - ksm) * qm.x - ksp * qn.x), 0.5 * ((1 - ksm) * qm.y - ksp * qn.y),
                     0.5 * ((1 - ksm) * qm.z - ksp * qn.z), 0);
            ea = mx_qmul(cq, mx_qexp(a));
            eb = mx_qmul(cq, mx_qexp(b));
            c->dd[0] = ea.x;
            c->dd[1] = ea.y;
            c->dd[2] = ea.z;
            c->dd[3] = ea.w;
            c->ds[0] = eb.x;
            c->ds[1] = eb.y;
            c->ds[2] = eb.z;
            c->ds[3] = eb.w;
        }
    }
}

double tds_ease(double u, double ease_from, double ease_to)
{
    /* 3D Studio's ease: parabolic acceleration over the first `ease_from`
     * of the segment and deceleration over the last `ease_to`, constant
     * speed between; the two are scaled down when they sum past 1 */
    double a = ease_from, b = ease_to, s = a + b, k;
    if (!(s > 0))
        return u;
    if (s > 1) {
        a /= s;
        b /= s;
    }
    k = 1.0 / (2.0 - a - b);
    if (u < a)
        return k / a * u * u;
    if (u < 1.0 - b || !(b > 0))
        return k * (2.0 * u - a);
    u = 1.0 - u;
    return 1.0 - k / b * u * u;
}

/* segment holding frame t: key index k with keys[k].frame <= t < keys[k+1]
 * and the eased parameter; returns -1 when t is at or before the first key,
 * -2 at or after the last (the caller holds the end value) */
static long locate(const tds_track *t, double frame, double *u)
{
    uint32_t n = t->nkeys, lo = 0, hi;
    double first = t->keys[0].frame, last = t->keys[n - 1].frame, period = last - first;
    if ((track_mode(t) == TDS_TRACK_REPEAT || track_mode(t) == TDS_TRACK_LOOP) && period > 0 &&
        (frame < first || frame > last)) {
        frame = first + fmod(frame - first, period);
        if (frame < first)
            frame += period;
    }
    if (!(frame > first))
        return -1;
    if (frame >= last)
        return -2;
    hi = n - 1;
    while (hi - lo > 1) {
        uint32_t mid = (lo + hi) / 2;
        if (t->keys[mid].frame <= frame)
            lo = mid;
        else
            hi = mid;
    }
    *u = (frame - t->keys[lo].frame) / (t->keys[lo + 1].frame - t->keys[lo].frame);
    *u = tds_ease(*u, t->keys[lo].ease_from, t->keys[lo + 1].ease_to);
    return (long)lo;
}

int tds_track_eval(const tds_track *t, double frame, double out[3])
{
    long k;
    double u = 0;
    int j, nv = t->type == TDS_TRACK_FLOAT ? 1 : 3;
    if (t->nkeys == 0)
        return 0;
    k = t->nkeys == 1 ? -1 : locate(t, frame, &u);
    if (k < 0) {
        const tds_key *e = k == -1 ? &t->keys[0] : &t->keys[t->nkeys - 1];
        for (j = 0; j < nv; j++)
            out[j] = e->v[j];
        return 1;
    }
    {
        const tds_key *a = &t->keys[k], *b = &t->keys[k + 1];
        double u2 = u * u, u3 = u2 * u;
        double h00 = 2 * u3 - 3 * u2 + 1, h01 = -2 * u3 + 3 * u2;
        double h10 = u3 - 2 * u2 + u, h11 = u3 - u2;
        for (j = 0; j < nv; j++)
            out[j] = h00 * a->v[j] + h01 * b->v[j] + h10 * a->dd[j] + h11 * b->ds[j];
    }
    return 1;
}

mx_quat tds_track_eval_rot(const tds_track *t, double frame)
{
    long k;
    double u = 0;
    const tds_key *a, *b;
    if (t->nkeys == 0)
        return mx_q(0, 0, 0, 1);
    k = t->nkeys == 1 ? -1 : locate(t, frame, &u);
    if (k == -1)
        return t->keys[0].q;
    if (k == -2)
        return t->keys[t->nkeys - 1].q;
    a = &t->keys[k];
    b = &t->keys[k + 1];
    /* Orientations are interpolated the short way round: exporters write
     * small steps as increments of nearly a full turn (RotatingCube.3DS
     * has 6.229 rad about -z for 0.054 rad about +z), so an increment's
     * angle does not tell the direction of travel. */
    {
        mx_quat bq = b->q, bs = mx_q(b->ds[0], b->ds[1], b->ds[2], b->ds[3]);
        mx_quat ad = mx_q(a->dd[0], a->dd[1], a->dd[2], a->dd[3]);
        if (mx_qdot(a->q, bq) < 0) {
            bq = mx_q(-bq.x, -bq.y, -bq.z, -bq.w);
            bs = mx_q(-bs.x, -bs.y, -bs.z, -bs.w);
        }
        return mx_qnorm(mx_qsquad(a->q, ad, bs, bq, u));
    }
}

int tds_track_eval_bool(const tds_track *t, double frame)
{
    /* each key toggles the state, starting from "off": the parity of the
     * number of keys at or before the frame, found by bisection */
    uint32_t lo = 0, hi = t->nkeys;
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2;
        if (t->frames[mid] <= frame)
            lo = mid + 1;
        else
            hi = mid;
    }
    return (int)(lo & 1u);
}

mx_mat4 tds_camera_frame(mx_vec3 pos, mx_vec3 target, double roll_deg)
{
    mx_vec3 y = mx_norm(mx_sub(target, pos)), up, x, z;
    mx_mat4 m = mx_identity();
    double r = roll_deg * MX_PI / 180.0, c = cos(r), s = sin(r);
    mx_vec3 right, upr;
    if (mx_len(y) == 0) /* on its target: look along +y, as 3D Studio's front view */
        y = mx_v3(0, 1, 0);
    if (y.x != 0 || y.y != 0)
        up = mx_v3(0, 0, 1);
    else
        up = mx_v3(-1, 0, 0); /* looking straight along z (lib3ds' choice) */
    x = mx_norm(mx_cross(y, up));
    z = mx_norm(mx_cross(x, y));
    /* positive bank tilts the up vector towards the image's left */
    right = mx_add(mx_scale3(x, c), mx_scale3(z, s));
    upr = mx_sub(mx_scale3(z, c), mx_scale3(x, s));
    m.m[0][0] = right.x;
    m.m[1][0] = right.y;
    m.m[2][0] = right.z;
    m.m[0][1] = upr.x;
    m.m[1][1] = upr.y;
    m.m[2][1] = upr.z;
    m.m[0][2] = -y.x;
    m.m[1][2] = -y.y;
    m.m[2][2] = -y.z;
    m.m[0][3] = pos.x;
    m.m[1][3] = pos.y;
    m.m[2][3] = pos.z;
    return m;
}

/* ---- poses ------------------------------------------------------------- */

tds_pose *tds_pose_new(const tds_file *f)
{
    tds_pose *p = calloc(1, sizeof *p);
    size_t nn = (size_t)(f->nnodes ? f->nnodes : 1), nm = (size_t)(f->nmeshes ? f->nmeshes : 1);
    size_t nc = (size_t)(f->ncameras ? f->ncameras : 1),
           nl = (size_t)(f->nlights ? f->nlights : 1);
    if (!p)
        return NULL;
    p->nnodes = f->nnodes;
    p->nmeshes = f->nmeshes;
    p->ncameras = f->ncameras;
    p->nlights = f->nlights;
    p->node = calloc(nn, sizeof *p->node);
    p->node_object = calloc(nn, sizeof *p->node_object);
    p->object = calloc(nm, sizeof *p->object);
    p->file_to_world = calloc(nm, sizeof *p->file_to_world);
    p->visible = calloc(nm, sizeof *p->visible);
    p->camera = calloc(nc, sizeof *p->camera);
    p->light = calloc(nl, sizeof *p->light);
    if (!p->node || !p->node_object || !p->object || !p->file_to_world || !p->visible ||
        !p->camera || !p->light) {
        tds_pose_free(p);
        return NULL;
    }
    return p;
}

void tds_pose_free(tds_pose *p)
{
    if (!p)
        return;
    free(p->node);
    free(p->node_object);
    free(p->object);
    free(p->file_to_world);
    free(p->visible);
    free(p->camera);
    free(p->light);
    free(p);
}

static mx_vec3 track_vec(const tds_track *t, double frame, mx_vec3 dflt)
{
    double v[3];
    if (!tds_track_eval(t, frame, v))
        return dflt;
    return mx_v3(v[0], v[1], v[2]);
}

static double track_float(const tds_track *t, double frame, double dflt)
{
    double v[3];
    if (!tds_track_eval(t, frame, v))
        return dflt;
    return v[0];
}

static int finite_mat(const mx_mat4 *m)
{
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 4; j++)
            if (!isfinite(m->m[i][j]))
                return 0;
    return 1;
}

/* N = N_parent T(pos) R(rot) S(scale).  A product that overflows (a chain
 * of large scales in a hostile file) is not used: the node then moves with
 * its parent only, and the pose counts it. */
static mx_mat4 object_node(const tds_node *nd, double frame, mx_mat4 parent, int *bad, int *flat)
{
    mx_vec3 pos = track_vec(&nd->pos, frame, mx_v3(0, 0, 0));
    mx_vec3 scl = track_vec(&nd->scl, frame, mx_v3(1, 1, 1));
    mx_quat rot = tds_track_eval_rot(&nd->rot, frame);
    mx_mat4 m;
    double big = fmax(fabs(scl.x), fmax(fabs(scl.y), fabs(scl.z))), tiny;
    /* A zero scale key flattens the object (a box into a square) or
     * shrinks it to a point; the matrix would be singular and the object
     * could not be intersected in its own space.  Such a component is
     * kept a hair above zero instead: the object stays flat, its matrix
     * invertible.  The pose counts it. */
    tiny = 1e-9 * (big > 0 ? big : 1);
    if (fabs(scl.x) < tiny || fabs(scl.y) < tiny || fabs(scl.z) < tiny) {
        (*flat)++;
        scl = mx_v3(fabs(scl.x) < tiny ? (scl.x < 0 ? -tiny : tiny) : scl.x,
                    fabs(scl.y) < tiny ? (scl.y < 0 ? -tiny : tiny) : scl.y,
                    fabs(scl.z) < tiny ? (scl.z < 0 ? -tiny : tiny) : scl.z);
    }
    m = mx_mul(parent, mx_mul(mx_translate(pos), mx_mul(mx_from_quat(rot), mx_scaling(scl))));
    if (!finite_mat(&m)) {
        (*bad)++;
        return parent;
    }
    return m;
}

static mx_mat4 with_pivot(mx_mat4 n, mx_vec3 pivot, int *bad)
{
    mx_mat4 o = mx_mul(n, mx_translate(mx_scale3(pivot, -1.0)));
    if (!finite_mat(&o)) {
        (*bad)++;
        return n;
    }
    return o;
}

static mx_vec3 place(mx_mat4 parent, mx_vec3 pos, int *bad)
{
    mx_vec3 w = mx_point(parent, pos);
    if (!isfinite(w.x) || !isfinite(w.y) || !isfinite(w.z)) {
        (*bad)++;
        return pos;
    }
    return w;
}

/* one node at one frame, its parent already evaluated */
static void eval_node(const tds_file *f, tds_pose *p, int idx, double frame)
{
    const tds_node *nd = &f->nodes[idx];
    mx_mat4 parent = nd->parent == TDS_NONE ? mx_identity() : p->node[nd->parent];
    mx_vec3 pos;
    switch (nd->type) {
    case TDS_NODE_OBJECT:
        p->node[idx] = object_node(nd, frame, parent, &p->overflows, &p->zero_scales);
        p->node_object[idx] = with_pivot(p->node[idx], nd->pivot, &p->overflows);
        if (nd->mesh != TDS_NONE && nd->primary) {
            const tds_mesh *m = &f->meshes[nd->mesh];
            mx_mat4 inv;
            p->object[nd->mesh] = p->node_object[idx];
            mx_inverse(m->local, &inv); /* singular M_local: identity (render_load warns) */
            p->file_to_world[nd->mesh] = mx_mul(p->object[nd->mesh], inv);
            if (!finite_mat(&p->file_to_world[nd->mesh])) {
                p->overflows++;
                p->file_to_world[nd->mesh] = mx_identity();
            }
            p->visible[nd->mesh] = !m->hidden && !tds_track_eval_bool(&nd->hide, frame);
        }
        return;
    case TDS_NODE_CAMERA:
        /* the frame itself needs the target: tds_eval sets it afterwards */
        if (nd->camera == TDS_NONE) {
            p->node[idx] = parent;
            return;
        }
        pos = place(parent, track_vec(&nd->pos, frame, f->cameras[nd->camera].position),
                    &p->overflows);
        p->camera[nd->camera].position = pos;
        p->camera[nd->camera].fov = track_float(&nd->fov, frame,
                                                2400.0 / f->cameras[nd->camera].lens);
        p->camera[nd->camera].roll = track_float(&nd->roll, frame, f->cameras[nd->camera].roll);
        p->node[idx] = mx_translate(pos);
        return;
    case TDS_NODE_TARGET:
        pos = place(parent,
                    track_vec(&nd->pos, frame,
                              nd->camera != TDS_NONE ? f->cameras[nd->camera].target
                                                     : mx_v3(0, 0, 0)),
                    &p->overflows);
        if (nd->camera != TDS_NONE)
            p->camera[nd->camera].target = pos;
        p->node[idx] = mx_translate(pos);
        return;
    case TDS_NODE_LIGHT:
    case TDS_NODE_SPOT:
        pos = place(parent,
                    track_vec(&nd->pos, frame,
                              nd->light != TDS_NONE ? f->lights[nd->light].position
                                                    : mx_v3(0, 0, 0)),
                    &p->overflows);
        if (nd->light != TDS_NONE) {
            tds_light_state *ls = &p->light[nd->light];
            double c[3];
            ls->position = pos;
            if (tds_track_eval(&nd->col, frame, c))
                memcpy(ls->color, c, sizeof c);
            ls->hotspot = track_float(&nd->hot, frame, f->lights[nd->light].hotspot);
            ls->falloff = track_float(&nd->fall, frame, f->lights[nd->light].falloff);
        }
        p->node[idx] = mx_translate(pos);
        return;
    case TDS_NODE_LIGHT_TARGET:
        pos = place(parent,
                    track_vec(&nd->pos, frame,
                              nd->light != TDS_NONE ? f->lights[nd->light].target
                                                    : mx_v3(0, 0, 0)),
                    &p->overflows);
        if (nd->light != TDS_NONE)
            p->light[nd->light].target = pos;
        p->node[idx] = mx_translate(pos);
        return;
    default:
        p->node[idx] = parent;
    }
}

void tds_eval(const tds_file *f, double frame, tds_pose *p)
{
    int i, cameras = 0;
    p->overflows = 0;
    p->zero_scales = 0;
    /* defaults: the file's own pose */
    for (i = 0; i < f->nmeshes; i++) {
        p->object[i] = f->meshes[i].local;
        p->file_to_world[i] = mx_identity();
        p->visible[i] = !f->meshes[i].hidden;
    }
    for (i = 0; i < f->ncameras; i++) {
        const tds_camera *c = &f->cameras[i];
        p->camera[i].position = c->position;
        p->camera[i].target = c->target;
        p->camera[i].fov = 2400.0 / c->lens; /* lib3ds' rule */
        p->camera[i].roll = c->roll;
    }
    for (i = 0; i < f->nlights; i++) {
        const tds_light *l = &f->lights[i];
        p->light[i].position = l->position;
        p->light[i].target = l->target;
        memcpy(p->light[i].color, l->color, sizeof l->color);
        p->light[i].hotspot = l->hotspot;
        p->light[i].falloff = l->falloff;
    }
    if (!f->order)
        return;
    for (i = 0; i < f->nnodes; i++)
        eval_node(f, p, f->order[i], frame);
    /* A camera's frame needs its target, known only now; then what hangs
     * below a camera is evaluated again under the camera's full frame
     * (lib3ds gives such children the camera's position only).  `order`
     * puts ancestors first, so one more pass settles them. */
    for (i = 0; i < f->nnodes; i++) {
        const tds_node *nd = &f->nodes[i];
        if (nd->type == TDS_NODE_CAMERA && nd->camera != TDS_NONE) {
            const tds_camera_state *cs = &p->camera[nd->camera];
            p->node[i] = tds_camera_frame(cs->position, cs->target, cs->roll);
            cameras = 1;
        }
    }
    if (!cameras)
        return;
    for (i = 0; i < f->nnodes; i++) {
        int idx = f->order[i];
        if (f->nodes[idx].under_camera && f->nodes[idx].type != TDS_NODE_CAMERA)
            eval_node(f, p, idx, frame);
    }
}

/* ---- smoothing groups ---------------------------------------------------- */

int tds_mesh_normals(const tds_mesh *m, mx_vec3 *out)
{
    /* For each vertex, the faces around it; at each face corner the normal
     * is the normalised sum of the distinct unit face normals of the faces
     * at that vertex sharing a smoothing bit with this face. */
    uint32_t i, j, nv = m->nverts, nf = m->nfaces;
    uint32_t *start = calloc((size_t)nv + 1, sizeof *start);
    char *flat_seen = calloc((size_t)nv + 1, 1);
    int nflat = 0;
    uint32_t *list = malloc(sizeof *list * ((size_t)nf * 3 + 1));
    mx_vec3 *fn = malloc(sizeof *fn * ((size_t)nf + 1));
    if (!start || !list || !fn || !flat_seen) {
        free(flat_seen);
        free(start);
        free(list);
        free(fn);
        return -1;
    }
    for (i = 0; i < nf; i++) {
        const tds_face *f = &m->faces[i];
        mx_vec3 a = mx_v3(m->verts[f->v[0]][0], m->verts[f->v[0]][1], m->verts[f->v[0]][2]);
        mx_vec3 b = mx_v3(m->verts[f->v[1]][0], m->verts[f->v[1]][1], m->verts[f->v[1]][2]);
        mx_vec3 c = mx_v3(m->verts[f->v[2]][0], m->verts[f->v[2]][1], m->verts[f->v[2]][2]);
        fn[i] = mx_norm(mx_cross(mx_sub(b, a), mx_sub(c, a)));
        for (j = 0; j < 3; j++)
            start[f->v[j] + 1]++;
    }
    for (i = 0; i < nv; i++)
        start[i + 1] += start[i];
    {
        uint32_t *fill = calloc((size_t)nv + 1, sizeof *fill);
        if (!fill) {
            free(flat_seen);
            free(start);
            free(list);
            free(fn);
            return -1;
        }
        for (i = 0; i < nf; i++)
            for (j = 0; j < 3; j++) {
                uint32_t v = m->faces[i].v[j];
                list[start[v] + fill[v]++] = i;
            }
        free(fill);
    }
    for (i = 0; i < nf; i++) {
        const tds_face *f = &m->faces[i];
        for (j = 0; j < 3; j++) {
            mx_vec3 sum = mx_v3(0, 0, 0), counted[TDS_SMOOTH_DISTINCT];
            uint32_t v = f->v[j], a;
            int nc = 0, c;
            if (!f->smoothing) {
                out[3 * i + j] = fn[i];
                continue;
            }
            if (start[v + 1] - start[v] > TDS_SMOOTH_MAX_FACES) {
                /* bounded work on hostile input: such a vertex is flat */
                out[3 * i + j] = fn[i];
                if (!flat_seen[v]) {
                    flat_seen[v] = 1;
                    nflat++;
                }
                continue;
            }
            /* faces from the last to the first, as lib3ds walks its
             * prepended lists: of near-parallel normals the last face's is
             * the one kept; each distinct normal counts once, "distinct"
             * meaning not within 1e-5 of parallel to one counted */
            for (a = start[v + 1]; a-- > start[v];) {
                uint32_t g = list[a];
                int dup = 0;
                if (!(m->faces[g].smoothing & f->smoothing))
                    continue;
                for (c = 0; c < nc && !dup; c++)
                    dup = fabs(mx_dot(counted[c], fn[g]) - 1.0) < 1e-5;
                if (dup)
                    continue;
                sum = mx_add(sum, fn[g]);
                if (nc < TDS_SMOOTH_DISTINCT)
                    counted[nc++] = fn[g];
            }
            sum = mx_norm(sum);
            out[3 * i + j] = mx_len(sum) > 0 ? sum : fn[i];
        }
    }
    free(flat_seen);
    free(start);
    free(list);
    free(fn);
    return nflat;
}
