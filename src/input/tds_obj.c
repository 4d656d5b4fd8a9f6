/* The .3ds reader's object chunks (tds_rd.h): meshes, cameras, lights,
 * the MDATA block that holds them. */
#include "tds_rd.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- meshes ------------------------------------------------------------- */

static int read_faces(tds_rdr *r, const tds_chunk *pc, int depth, tds_mesh *m)
{
    size_t pos = pc->body;
    uint16_t n;
    uint32_t i;
    tds_chunk c;
    int k;
    if (m->faces)
        return err_set(r->e, "%s: byte %zu: mesh '%s' has a second face list", r->name, pc->at,
                       m->name);
    if (tds_rd16(r, &pos, pc->end, &n, "face count"))
        return -1;
    if (tds_need(r, pos, pc->end, (size_t)n * 8, "face list"))
        return -1;
    m->faces = calloc(n ? n : 1, sizeof *m->faces);
    if (!m->faces)
        return err_set(r->e, "%s: out of memory", r->name);
    m->nfaces = n;
    for (i = 0; i < n; i++, pos += 8) {
        tds_face *fc = &m->faces[i];
        int j;
        for (j = 0; j < 3; j++)
            fc->v[j] = tds_get16(r, pos + 2 * (size_t)j);
        fc->flags = tds_get16(r, pos + 6);
        fc->material = TDS_NONE;
        for (j = 0; j < 3; j++)
            if (fc->v[j] >= m->nverts)
                return err_set(r->e,
                               "%s: byte %zu: face %u of mesh '%s' uses vertex %u, but the mesh "
                               "has %u vertices",
                               r->name, pos, i, m->name, fc->v[j], m->nverts);
    }
    while ((k = tds_next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t q = c.body;
        if (tds_deep(r, &c, depth))
            return -1;
        if (c.id == TDS_MSH_MAT_GROUP) {
            char name[TDS_NAME_MAX];
            uint16_t cnt, fi;
            uint32_t j;
            void *p;
            if (tds_rdstr(r, &q, c.end, name, sizeof name, "material group name") ||
                tds_rd16(r, &q, c.end, &cnt, "material group count") ||
                tds_need(r, q, c.end, (size_t)cnt * 2, "material group"))
                return -1;
            p = tds_grow(r, r->gname, r->ngname, &r->capgname, sizeof *r->gname);
            if (!p)
                return -1;
            r->gname = p;
            memcpy(r->gname[r->ngname], name, sizeof name);
            for (j = 0; j < cnt; j++, q += 2) {
                fi = tds_get16(r, q);
                if (fi >= n)
                    return err_set(r->e,
                                   "%s: byte %zu: material group '%s' of mesh '%s' names face "
                                   "%u, but the mesh has %u faces",
                                   r->name, q, name, m->name, fi, n);
                m->faces[fi].material = r->ngname;
            }
            r->ngname++;
        } else if (c.id == TDS_SMOOTH_GROUP) {
            if (tds_need(r, q, c.end, (size_t)n * 4, "smoothing groups"))
                return -1;
            for (i = 0; i < n; i++, q += 4)
                m->faces[i].smoothing = tds_get32(r, q);
        } else {
            tds_skip_chunk(r, c.id, c.at);
        }
    }
    return k < 0 ? -1 : 0;
}

static int read_trimesh(tds_rdr *r, const tds_chunk *pc, int depth, const char *name, int hidden)
{
    tds_file *f = r->f;
    tds_mesh *m;
    size_t pos = pc->body;
    tds_chunk c;
    int k;
    void *p = tds_grow(r, f->meshes, f->nmeshes, &r->cap_mesh, sizeof *f->meshes);
    if (!p)
        return -1;
    f->meshes = p;
    m = &f->meshes[f->nmeshes++];
    memset(m, 0, sizeof *m);
    snprintf(m->name, sizeof m->name, "%s", name);
    m->local = mx_identity();
    m->hidden = hidden;
    m->color = -1;
    while ((k = tds_next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t q = c.body;
        uint16_t n;
        uint32_t i;
        int j;
        if (tds_deep(r, &c, depth))
            return -1;
        switch (c.id) {
        case TDS_POINT_ARRAY:
            if (m->verts)
                return err_set(r->e, "%s: byte %zu: mesh '%s' has a second vertex list", r->name,
                               c.at, m->name);
            if (m->faces)
                return err_set(r->e, "%s: byte %zu: mesh '%s' lists vertices after its faces",
                               r->name, c.at, m->name);
            if (tds_rd16(r, &q, c.end, &n, "vertex count") ||
                tds_need(r, q, c.end, (size_t)n * 12, "vertex list"))
                return -1;
            m->verts = calloc(n ? n : 1, sizeof *m->verts);
            if (!m->verts)
                return err_set(r->e, "%s: out of memory", r->name);
            m->nverts = n;
            for (i = 0; i < n; i++)
                for (j = 0; j < 3; j++) {
                    double v;
                    if (tds_rdf(r, &q, c.end, &v, "vertex coordinate"))
                        return -1;
                    m->verts[i][j] = (float)v;
                }
            break;
        case TDS_FACE_ARRAY:
            if (read_faces(r, &c, depth + 1, m))
                return -1;
            break;
        case TDS_TEX_VERTS:
            if (tds_rd16(r, &q, c.end, &n, "texture coordinate count") ||
                tds_need(r, q, c.end, (size_t)n * 8, "texture coordinates"))
                return -1;
            if (n != m->nverts) {
                err_warn(r->e,
                         "%s: byte %zu: mesh '%s' has %u texture coordinates for %u vertices; "
                         "ignored",
                         r->name, c.at, m->name, n, m->nverts);
                break;
            }
            free(m->uv);
            m->uv = calloc(n ? n : 1, sizeof *m->uv);
            if (!m->uv)
                return err_set(r->e, "%s: out of memory", r->name);
            for (i = 0; i < n; i++)
                for (j = 0; j < 2; j++) {
                    double v;
                    if (tds_rdf(r, &q, c.end, &v, "texture coordinate"))
                        return -1;
                    m->uv[i][j] = (float)v;
                }
            break;
        case TDS_MESH_MATRIX: {
            /* four columns of three floats: x, y, z axes and the origin */
            int col, row;
            m->local = mx_identity();
            for (col = 0; col < 4; col++)
                for (row = 0; row < 3; row++)
                    if (tds_rdf(r, &q, c.end, &m->local.m[row][col], "mesh matrix element"))
                        return -1;
            m->has_local = 1;
            break;
        }
        case TDS_MESH_COLOR:
            if (tds_need(r, q, c.end, 1, "mesh colour"))
                return -1;
            m->color = r->d[q];
            break;
        default:
            tds_skip_chunk(r, c.id, c.at);
        }
    }
    if (k < 0)
        return -1;
    if (m->nfaces && !m->verts)
        return err_set(r->e, "%s: byte %zu: mesh '%s' has faces but no vertices", r->name, pc->at,
                       m->name);
    return 0;
}

/* ---- cameras and lights ------------------------------------------------- */

static int read_camera(tds_rdr *r, const tds_chunk *pc, int depth, const char *name, int hidden)
{
    tds_file *f = r->f;
    tds_camera *cam;
    size_t pos = pc->body;
    tds_chunk c;
    int k;
    void *p = tds_grow(r, f->cameras, f->ncameras, &r->cap_cam, sizeof *f->cameras);
    if (!p)
        return -1;
    f->cameras = p;
    cam = &f->cameras[f->ncameras++];
    memset(cam, 0, sizeof *cam);
    snprintf(cam->name, sizeof cam->name, "%s", name);
    cam->hidden = hidden;
    if (tds_rdvec(r, &pos, pc->end, &cam->position, "camera position") ||
        tds_rdvec(r, &pos, pc->end, &cam->target, "camera target") ||
        tds_rdf(r, &pos, pc->end, &cam->roll, "camera bank") ||
        tds_rdf(r, &pos, pc->end, &cam->lens, "camera lens"))
        return -1;
    if (!(cam->lens > 0)) {
        err_warn(r->e, "%s: byte %zu: camera '%s' has lens %g mm; 50 mm used", r->name, pc->at,
                 cam->name, cam->lens);
        cam->lens = 50;
    }
    while ((k = tds_next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t q = c.body;
        if (tds_deep(r, &c, depth))
            return -1;
        if (c.id == TDS_CAM_RANGES) {
            if (tds_rdf(r, &q, c.end, &cam->near_range, "camera near range") ||
                tds_rdf(r, &q, c.end, &cam->far_range, "camera far range"))
                return -1;
        } else {
            tds_skip_chunk(r, c.id, c.at);
        }
    }
    return k < 0 ? -1 : 0;
}

static int read_light(tds_rdr *r, const tds_chunk *pc, int depth, const char *name)
{
    tds_file *f = r->f;
    tds_light *l;
    size_t pos = pc->body;
    tds_chunk c;
    int k;
    void *p = tds_grow(r, f->lights, f->nlights, &r->cap_light, sizeof *f->lights);
    if (!p)
        return -1;
    f->lights = p;
    l = &f->lights[f->nlights++];
    memset(l, 0, sizeof *l);
    snprintf(l->name, sizeof l->name, "%s", name);
    l->multiplier = 1.0;
    l->color[0] = l->color[1] = l->color[2] = 1.0;
    if (tds_rdvec(r, &pos, pc->end, &l->position, "light position"))
        return -1;
    while ((k = tds_next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t q = c.body;
        if (tds_deep(r, &c, depth))
            return -1;
        switch (c.id) {
        case TDS_COLOR_F:
        case TDS_COLOR_24:
        case TDS_LIN_COLOR_24:
        case TDS_LIN_COLOR_F: {
            /* the light's colour is a bare colour chunk: read it as the only
             * child of a pseudo-parent spanning just this tds_chunk */
            tds_chunk wrap;
            wrap.id = pc->id;
            wrap.at = c.at;
            wrap.body = c.at;
            wrap.end = c.end;
            if (tds_read_color(r, &wrap, depth + 1, l->color))
                return -1;
            break;
        }
        case TDS_DL_OFF:
            l->off = 1;
            break;
        case TDS_DL_ATTENUATE:
            l->attenuate = 1;
            break;
        case TDS_DL_MULTIPLIER:
            if (tds_rdf(r, &q, c.end, &l->multiplier, "light multiplier"))
                return -1;
            break;
        case TDS_DL_INNER_RANGE:
            if (tds_rdf(r, &q, c.end, &l->inner_range, "light inner range"))
                return -1;
            break;
        case TDS_DL_OUTER_RANGE:
            if (tds_rdf(r, &q, c.end, &l->outer_range, "light outer range"))
                return -1;
            break;
        case TDS_DL_SPOTLIGHT: {
            size_t sp;
            tds_chunk s;
            int ks;
            l->spot = 1;
            if (tds_rdvec(r, &q, c.end, &l->target, "spot target") ||
                tds_rdf(r, &q, c.end, &l->hotspot, "spot hotspot") ||
                tds_rdf(r, &q, c.end, &l->falloff, "spot falloff"))
                return -1;
            sp = q;
            while ((ks = tds_next_chunk(r, &sp, c.end, &s)) > 0) {
                size_t t = s.body;
                if (tds_deep(r, &s, depth + 1))
                    return -1;
                if (s.id == TDS_DL_SPOT_ROLL) {
                    if (tds_rdf(r, &t, s.end, &l->roll, "spot roll"))
                        return -1;
                } else {
                    tds_skip_chunk(r, s.id, s.at);
                }
            }
            if (ks < 0)
                return -1;
            break;
        }
        default:
            tds_skip_chunk(r, c.id, c.at);
        }
    }
    return k < 0 ? -1 : 0;
}

static int read_object(tds_rdr *r, const tds_chunk *pc, int depth)
{
    char name[TDS_NAME_MAX];
    size_t pos = pc->body, first;
    tds_chunk c;
    int k, hidden = 0;
    if (tds_rdstr(r, &pos, pc->end, name, sizeof name, "object name"))
        return -1;
    first = pos;
    /* the hidden flag may follow the data it qualifies: look for it first
     * (quietly: what this walk meets, the next one says) */
    r->scanning = 1;
    while ((k = tds_next_chunk(r, &pos, pc->end, &c)) > 0)
        if (c.id == TDS_OBJ_HIDDEN)
            hidden = 1;
    r->scanning = 0;
    if (k < 0)
        return -1;
    pos = first;
    while ((k = tds_next_chunk(r, &pos, pc->end, &c)) > 0) {
        int rc = 0;
        if (tds_deep(r, &c, depth))
            return -1;
        switch (c.id) {
        case TDS_N_TRI_OBJECT:
            rc = read_trimesh(r, &c, depth + 1, name, hidden);
            break;
        case TDS_N_CAMERA:
            rc = read_camera(r, &c, depth + 1, name, hidden);
            break;
        case TDS_N_DIRECT_LIGHT:
            rc = read_light(r, &c, depth + 1, name);
            break;
        case TDS_OBJ_HIDDEN:
            break;
        default:
            tds_skip_chunk(r, c.id, c.at);
        }
        if (rc)
            return -1;
    }
    return k < 0 ? -1 : 0;
}

int tds_read_mdata(tds_rdr *r, const tds_chunk *pc, int depth)
{
    tds_file *f = r->f;
    size_t pos = pc->body;
    tds_chunk c;
    int k;
    while ((k = tds_next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t q = c.body;
        int rc = 0;
        if (tds_deep(r, &c, depth))
            return -1;
        switch (c.id) {
        case TDS_MASTER_SCALE:
            rc = tds_rdf(r, &q, c.end, &f->master_scale, "master scale");
            break;
        case TDS_AMBIENT_LIGHT:
            rc = tds_read_color(r, &c, depth + 1, f->ambient);
            break;
        case TDS_SOLID_BGND:
            rc = tds_read_color(r, &c, depth + 1, f->background);
            f->has_background = 1;
            break;
        case TDS_USE_SOLID_BGND:
            f->use_background = 1;
            break;
        case TDS_MAT_ENTRY:
            rc = tds_read_material(r, &c, depth + 1);
            break;
        case TDS_NAMED_OBJECT:
            rc = read_object(r, &c, depth + 1);
            break;
        default:
            tds_skip_chunk(r, c.id, c.at);
        }
        if (rc)
            return -1;
    }
    return k < 0 ? -1 : 0;
}
