/* The .3ds chunk reader.  Layout: every chunk is a 16-bit id, a 32-bit
 * length that includes the 6-byte header, then data and sub-chunks
 * (little-endian).  Every read below is bounds-checked against the end of
 * the chunk that holds it; no count is trusted before the bytes it needs
 * have been seen to exist. */
#include "tds.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "arr.h"
#include "fio.h"
#include "tds_chunks.h"

#define MAX_DEPTH 24
/* a coordinate beyond this is taken as damage, not as geometry: it leaves
 * no room for the products that intersection needs in double */
#define MAX_COORD 1e15

typedef struct {
    const uint8_t *d;
    size_t size;
    const char *name;
    err_ctx *e;
    tds_file *f;
    uint8_t warned[8192]; /* one bit per chunk id: unknown id warned about */
    /* material names of face groups, resolved once the file is read */
    char (*gname)[TDS_NAME_MAX];
    int ngname;
    size_t capgname;
    size_t cap_mat, cap_mesh, cap_cam, cap_light, cap_node;
    int scanning; /* a first look over chunks that are read again: no warnings */
} rdr;

/* the ids of tds_chunks.h: read, or known to be skipped without a word */
static int is_known(uint16_t id)
{
    switch (id) {
#define KNOWN(name, value) case TDS_##name:
        TDS_CHUNKS(KNOWN)
#undef KNOWN
        return 1;
    default:
        return 0;
    }
}

static void skip_chunk(rdr *r, uint16_t id, size_t at)
{
    if (is_known(id) || (r->warned[id >> 3] & (1u << (id & 7))))
        return;
    r->warned[id >> 3] |= (uint8_t)(1u << (id & 7));
    err_warn(r->e, "%s: byte %zu: unknown chunk 0x%04X skipped", r->name, at, id);
}

/* ---- bounded primitive reads ---------------------------------------- */

static int need(rdr *r, size_t pos, size_t end, size_t n, const char *what)
{
    if (pos > end || end - pos < n)
        return err_set(r->e, "%s: byte %zu: %s runs past the end of its chunk (byte %zu)",
                       r->name, pos, what, end);
    return 0;
}

static uint16_t get16(const rdr *r, size_t p)
{
    return (uint16_t)(r->d[p] | (r->d[p + 1] << 8));
}

static uint32_t get32(const rdr *r, size_t p)
{
    return (uint32_t)r->d[p] | ((uint32_t)r->d[p + 1] << 8) | ((uint32_t)r->d[p + 2] << 16) |
           ((uint32_t)r->d[p + 3] << 24);
}

static float getf(const rdr *r, size_t p)
{
    uint32_t u = get32(r, p);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

static int rd16(rdr *r, size_t *pos, size_t end, uint16_t *v, const char *what)
{
    if (need(r, *pos, end, 2, what))
        return -1;
    *v = get16(r, *pos);
    *pos += 2;
    return 0;
}

static int rd32(rdr *r, size_t *pos, size_t end, uint32_t *v, const char *what)
{
    if (need(r, *pos, end, 4, what))
        return -1;
    *v = get32(r, *pos);
    *pos += 4;
    return 0;
}

/* a float that must be finite and of sane magnitude */
static int rdf(rdr *r, size_t *pos, size_t end, double *v, const char *what)
{
    float f;
    if (need(r, *pos, end, 4, what))
        return -1;
    f = getf(r, *pos);
    if (!isfinite(f) || fabs(f) > MAX_COORD)
        return err_set(r->e, "%s: byte %zu: %s is %s", r->name, *pos, what,
                       isfinite(f) ? "out of range" : "not a finite number");
    *v = f;
    *pos += 4;
    return 0;
}

static int rdvec(rdr *r, size_t *pos, size_t end, mx_vec3 *v, const char *what)
{
    double x, y, z;
    if (rdf(r, pos, end, &x, what) || rdf(r, pos, end, &y, what) || rdf(r, pos, end, &z, what))
        return -1;
    *v = mx_v3(x, y, z);
    return 0;
}

/* NUL-terminated string inside the chunk; longer names are cut to fit */
static int rdstr(rdr *r, size_t *pos, size_t end, char *out, size_t cap, const char *what)
{
    size_t p = *pos, n;
    while (p < end && r->d[p])
        p++;
    if (p >= end)
        return err_set(r->e, "%s: byte %zu: %s is not terminated inside its chunk", r->name, *pos,
                       what);
    n = p - *pos;
    if (n >= cap) {
        err_warn(r->e, "%s: byte %zu: %s longer than %zu characters, cut", r->name, *pos, what,
                 cap - 1);
        n = cap - 1;
    }
    memcpy(out, r->d + *pos, n);
    out[n] = 0;
    *pos = p + 1;
    return 0;
}

/* ---- chunk iteration --------------------------------------------------- */

typedef struct {
    uint16_t id;
    size_t at, body, end;
} chunk;

/* Next chunk in [*pos, end): 1 when one was found, 0 at the end, -1 on
 * damage.  Guarantees progress: a chunk is at least its 6-byte header. */
static int next_chunk(rdr *r, size_t *pos, size_t end, chunk *c)
{
    uint32_t len;
    if (*pos >= end)
        return 0;
    if (end - *pos < 6) {
        if (!r->scanning) /* the second walk over the same chunk warns */
            err_warn(r->e, "%s: byte %zu: %zu stray bytes before byte %zu ignored", r->name, *pos,
                     end - *pos, end);
        *pos = end;
        return 0;
    }
    c->id = get16(r, *pos);
    len = get32(r, *pos + 2);
    c->at = *pos;
    if (len < 6)
        return err_set(r->e, "%s: byte %zu: chunk 0x%04X has length %u, less than its header",
                       r->name, *pos, c->id, len);
    if (len > end - *pos) {
        if (end == r->size)
            return err_set(r->e,
                           "%s: byte %zu: chunk 0x%04X claims %u bytes but the file ends after "
                           "%zu (truncated file?)",
                           r->name, *pos, c->id, len, end - *pos);
        return err_set(r->e,
                       "%s: byte %zu: chunk 0x%04X claims %u bytes but its parent ends at byte "
                       "%zu",
                       r->name, *pos, c->id, len, end);
    }
    c->body = *pos + 6;
    c->end = *pos + len;
    *pos = c->end;
    return 1;
}

static int deep(rdr *r, const chunk *c, int depth)
{
    if (depth > MAX_DEPTH)
        return err_set(r->e, "%s: byte %zu: chunks nested deeper than %d levels", r->name, c->at,
                       MAX_DEPTH);
    return 0;
}

/* grow an array of `size`-byte elements to hold n+1 (arr_grow), the new
 * ones zeroed; returns NULL (and sets the error) when memory runs out */
static void *grow(rdr *r, void *arr, int n, size_t *cap, size_t size)
{
    size_t old = *cap;
    void *p = arr_grow(arr, (size_t)n + 1, cap, size, 8);
    if (!p) {
        err_record(r->e, "%s: out of memory", r->name);
        return NULL;
    }
    memset((char *)p + old * size, 0, (*cap - old) * size);
    return p;
}

/* ---- colours and percentages ---------------------------------------- */

/* A colour chunk's sub-chunks: the gamma-corrected (linear) forms 0x0012 and
 * 0x0013 win over 0x0011 and 0x0010 when both are present, as in lib3ds. */
static int read_color(rdr *r, const chunk *pc, int depth, double rgb[3])
{
    size_t pos = pc->body;
    chunk c;
    int k, have_lin = 0, found = 0;
    while ((k = next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t p = c.body;
        double v[3];
        int i;
        if (deep(r, &c, depth))
            return -1;
        switch (c.id) {
        case TDS_COLOR_F:
        case TDS_LIN_COLOR_F:
            for (i = 0; i < 3; i++)
                if (rdf(r, &p, c.end, &v[i], "colour component"))
                    return -1;
            break;
        case TDS_COLOR_24:
        case TDS_LIN_COLOR_24:
            if (need(r, p, c.end, 3, "24-bit colour"))
                return -1;
            for (i = 0; i < 3; i++)
                v[i] = r->d[p + i] / 255.0;
            break;
        default:
            skip_chunk(r, c.id, c.at);
            continue;
        }
        if (c.id == TDS_LIN_COLOR_24 || c.id == TDS_LIN_COLOR_F) {
            have_lin = 1;
        } else if (have_lin) {
            continue;
        }
        for (i = 0; i < 3; i++)
            rgb[i] = v[i];
        found = 1;
    }
    if (k < 0)
        return -1;
    if (!found)
        err_warn(r->e, "%s: byte %zu: colour chunk 0x%04X holds no colour", r->name, pc->at,
                 pc->id);
    return 0;
}

/* 0x0030 (int percent) or 0x0031 (float percent), returned as a fraction */
static int read_pct(rdr *r, const chunk *pc, int depth, double *out)
{
    size_t pos = pc->body;
    chunk c;
    int k;
    while ((k = next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t p = c.body;
        if (deep(r, &c, depth))
            return -1;
        if (c.id == TDS_INT_PERCENTAGE) {
            uint16_t v;
            if (rd16(r, &p, c.end, &v, "percentage"))
                return -1;
            *out = (int16_t)v / 100.0;
        } else if (c.id == TDS_FLOAT_PERCENTAGE) {
            double v;
            if (rdf(r, &p, c.end, &v, "percentage"))
                return -1;
            *out = v / 100.0;
        } else {
            skip_chunk(r, c.id, c.at);
        }
    }
    return k < 0 ? -1 : 0;
}

static int read_map(rdr *r, const chunk *pc, int depth, tds_map *m)
{
    size_t pos = pc->body;
    chunk c;
    int k;
    m->present = 1;
    m->amount = 1.0;
    m->u_scale = m->v_scale = 1.0;
    while ((k = next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t p = c.body;
        uint16_t w;
        if (deep(r, &c, depth))
            return -1;
        switch (c.id) {
        case TDS_INT_PERCENTAGE:
            if (rd16(r, &p, c.end, &w, "map amount"))
                return -1;
            m->amount = (int16_t)w / 100.0;
            break;
        case TDS_FLOAT_PERCENTAGE:
            if (rdf(r, &p, c.end, &m->amount, "map amount"))
                return -1;
            m->amount /= 100.0;
            break;
        case TDS_MAT_MAPNAME:
            if (rdstr(r, &p, c.end, m->file, sizeof m->file, "map file name"))
                return -1;
            break;
        case TDS_MAT_MAP_TILING:
            if (rd16(r, &p, c.end, &w, "map tiling"))
                return -1;
            m->tiling = w;
            break;
        case TDS_MAT_MAP_TEXBLUR:
            if (rdf(r, &p, c.end, &m->blur, "map blur"))
                return -1;
            break;
        case TDS_MAT_MAP_USCALE:
            if (rdf(r, &p, c.end, &m->u_scale, "map u scale"))
                return -1;
            break;
        case TDS_MAT_MAP_VSCALE:
            if (rdf(r, &p, c.end, &m->v_scale, "map v scale"))
                return -1;
            break;
        case TDS_MAT_MAP_UOFFSET:
            if (rdf(r, &p, c.end, &m->u_offset, "map u offset"))
                return -1;
            break;
        case TDS_MAT_MAP_VOFFSET:
            if (rdf(r, &p, c.end, &m->v_offset, "map v offset"))
                return -1;
            break;
        case TDS_MAT_MAP_ANG:
            if (rdf(r, &p, c.end, &m->rotation, "map rotation"))
                return -1;
            break;
        default:
            skip_chunk(r, c.id, c.at);
        }
    }
    return k < 0 ? -1 : 0;
}

/* ---- materials ---------------------------------------------------------- */

static int read_material(rdr *r, const chunk *pc, int depth)
{
    tds_file *f = r->f;
    tds_material *m;
    size_t pos = pc->body;
    chunk c;
    int k, have_selfpct = 0, selfflag = 0;
    void *p = grow(r, f->materials, f->nmaterials, &r->cap_mat, sizeof *f->materials);
    if (!p)
        return -1;
    f->materials = p;
    m = &f->materials[f->nmaterials++];
    memset(m, 0, sizeof *m);
    /* 3D Studio's defaults for a new material */
    m->ambient[0] = m->ambient[1] = m->ambient[2] = 0.588235;
    m->diffuse[0] = m->diffuse[1] = m->diffuse[2] = 0.588235;
    m->specular[0] = m->specular[1] = m->specular[2] = 0.898039;
    while ((k = next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t q = c.body;
        uint16_t w;
        if (deep(r, &c, depth))
            return -1;
        switch (c.id) {
        case TDS_MAT_NAME:
            if (rdstr(r, &q, c.end, m->name, sizeof m->name, "material name"))
                return -1;
            break;
        case TDS_MAT_AMBIENT:
            if (read_color(r, &c, depth + 1, m->ambient))
                return -1;
            break;
        case TDS_MAT_DIFFUSE:
            if (read_color(r, &c, depth + 1, m->diffuse))
                return -1;
            break;
        case TDS_MAT_SPECULAR:
            if (read_color(r, &c, depth + 1, m->specular))
                return -1;
            break;
        case TDS_MAT_SHININESS:
            if (read_pct(r, &c, depth + 1, &m->shininess))
                return -1;
            break;
        case TDS_MAT_SHIN2PCT:
            if (read_pct(r, &c, depth + 1, &m->shin_strength))
                return -1;
            break;
        case TDS_MAT_TRANSPARENCY:
            if (read_pct(r, &c, depth + 1, &m->transparency))
                return -1;
            break;
        case TDS_MAT_SELF_ILLUM:
            selfflag = 1;
            break;
        case TDS_MAT_SELF_ILPCT:
            if (read_pct(r, &c, depth + 1, &m->self_illum))
                return -1;
            have_selfpct = 1;
            break;
        case TDS_MAT_TWO_SIDE:
            m->two_sided = 1;
            break;
        case TDS_MAT_SHADING:
            if (rd16(r, &q, c.end, &w, "shading"))
                return -1;
            m->shading = w;
            break;
        case TDS_MAT_TEXMAP:
            if (read_map(r, &c, depth + 1, &m->tex1))
                return -1;
            break;
        case TDS_MAT_REFLMAP:
            if (read_map(r, &c, depth + 1, &m->refl))
                return -1;
            break;
        default:
            skip_chunk(r, c.id, c.at);
        }
    }
    if (k < 0)
        return -1;
    if (selfflag && !have_selfpct)
        m->self_illum = 1.0;
    if (!m->name[0])
        err_warn(r->e, "%s: byte %zu: material without a name", r->name, pc->at);
    return 0;
}

/* ---- meshes ------------------------------------------------------------- */

static int read_faces(rdr *r, const chunk *pc, int depth, tds_mesh *m)
{
    size_t pos = pc->body;
    uint16_t n;
    uint32_t i;
    chunk c;
    int k;
    if (m->faces)
        return err_set(r->e, "%s: byte %zu: mesh '%s' has a second face list", r->name, pc->at,
                       m->name);
    if (rd16(r, &pos, pc->end, &n, "face count"))
        return -1;
    if (need(r, pos, pc->end, (size_t)n * 8, "face list"))
        return -1;
    m->faces = calloc(n ? n : 1, sizeof *m->faces);
    if (!m->faces)
        return err_set(r->e, "%s: out of memory", r->name);
    m->nfaces = n;
    for (i = 0; i < n; i++, pos += 8) {
        tds_face *fc = &m->faces[i];
        int j;
        for (j = 0; j < 3; j++)
            fc->v[j] = get16(r, pos + 2 * (size_t)j);
        fc->flags = get16(r, pos + 6);
        fc->material = TDS_NONE;
        for (j = 0; j < 3; j++)
            if (fc->v[j] >= m->nverts)
                return err_set(r->e,
                               "%s: byte %zu: face %u of mesh '%s' uses vertex %u, but the mesh "
                               "has %u vertices",
                               r->name, pos, i, m->name, fc->v[j], m->nverts);
    }
    while ((k = next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t q = c.body;
        if (deep(r, &c, depth))
            return -1;
        if (c.id == TDS_MSH_MAT_GROUP) {
            char name[TDS_NAME_MAX];
            uint16_t cnt, fi;
            uint32_t j;
            void *p;
            if (rdstr(r, &q, c.end, name, sizeof name, "material group name") ||
                rd16(r, &q, c.end, &cnt, "material group count") ||
                need(r, q, c.end, (size_t)cnt * 2, "material group"))
                return -1;
            p = grow(r, r->gname, r->ngname, &r->capgname, sizeof *r->gname);
            if (!p)
                return -1;
            r->gname = p;
            memcpy(r->gname[r->ngname], name, sizeof name);
            for (j = 0; j < cnt; j++, q += 2) {
                fi = get16(r, q);
                if (fi >= n)
                    return err_set(r->e,
                                   "%s: byte %zu: material group '%s' of mesh '%s' names face "
                                   "%u, but the mesh has %u faces",
                                   r->name, q, name, m->name, fi, n);
                m->faces[fi].material = r->ngname;
            }
            r->ngname++;
        } else if (c.id == TDS_SMOOTH_GROUP) {
            if (need(r, q, c.end, (size_t)n * 4, "smoothing groups"))
                return -1;
            for (i = 0; i < n; i++, q += 4)
                m->faces[i].smoothing = get32(r, q);
        } else {
            skip_chunk(r, c.id, c.at);
        }
    }
    return k < 0 ? -1 : 0;
}

static int read_trimesh(rdr *r, const chunk *pc, int depth, const char *name, int hidden)
{
    tds_file *f = r->f;
    tds_mesh *m;
    size_t pos = pc->body;
    chunk c;
    int k;
    void *p = grow(r, f->meshes, f->nmeshes, &r->cap_mesh, sizeof *f->meshes);
    if (!p)
        return -1;
    f->meshes = p;
    m = &f->meshes[f->nmeshes++];
    memset(m, 0, sizeof *m);
    snprintf(m->name, sizeof m->name, "%s", name);
    m->local = mx_identity();
    m->hidden = hidden;
    m->color = -1;
    while ((k = next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t q = c.body;
        uint16_t n;
        uint32_t i;
        int j;
        if (deep(r, &c, depth))
            return -1;
        switch (c.id) {
        case TDS_POINT_ARRAY:
            if (m->verts)
                return err_set(r->e, "%s: byte %zu: mesh '%s' has a second vertex list", r->name,
                               c.at, m->name);
            if (m->faces)
                return err_set(r->e, "%s: byte %zu: mesh '%s' lists vertices after its faces",
                               r->name, c.at, m->name);
            if (rd16(r, &q, c.end, &n, "vertex count") ||
                need(r, q, c.end, (size_t)n * 12, "vertex list"))
                return -1;
            m->verts = calloc(n ? n : 1, sizeof *m->verts);
            if (!m->verts)
                return err_set(r->e, "%s: out of memory", r->name);
            m->nverts = n;
            for (i = 0; i < n; i++)
                for (j = 0; j < 3; j++) {
                    double v;
                    if (rdf(r, &q, c.end, &v, "vertex coordinate"))
                        return -1;
                    m->verts[i][j] = (float)v;
                }
            break;
        case TDS_FACE_ARRAY:
            if (read_faces(r, &c, depth + 1, m))
                return -1;
            break;
        case TDS_TEX_VERTS:
            if (rd16(r, &q, c.end, &n, "texture coordinate count") ||
                need(r, q, c.end, (size_t)n * 8, "texture coordinates"))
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
                    if (rdf(r, &q, c.end, &v, "texture coordinate"))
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
                    if (rdf(r, &q, c.end, &m->local.m[row][col], "mesh matrix element"))
                        return -1;
            m->has_local = 1;
            break;
        }
        case TDS_MESH_COLOR:
            if (need(r, q, c.end, 1, "mesh colour"))
                return -1;
            m->color = r->d[q];
            break;
        default:
            skip_chunk(r, c.id, c.at);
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

static int read_camera(rdr *r, const chunk *pc, int depth, const char *name, int hidden)
{
    tds_file *f = r->f;
    tds_camera *cam;
    size_t pos = pc->body;
    chunk c;
    int k;
    void *p = grow(r, f->cameras, f->ncameras, &r->cap_cam, sizeof *f->cameras);
    if (!p)
        return -1;
    f->cameras = p;
    cam = &f->cameras[f->ncameras++];
    memset(cam, 0, sizeof *cam);
    snprintf(cam->name, sizeof cam->name, "%s", name);
    cam->hidden = hidden;
    if (rdvec(r, &pos, pc->end, &cam->position, "camera position") ||
        rdvec(r, &pos, pc->end, &cam->target, "camera target") ||
        rdf(r, &pos, pc->end, &cam->roll, "camera bank") ||
        rdf(r, &pos, pc->end, &cam->lens, "camera lens"))
        return -1;
    if (!(cam->lens > 0)) {
        err_warn(r->e, "%s: byte %zu: camera '%s' has lens %g mm; 50 mm used", r->name, pc->at,
                 cam->name, cam->lens);
        cam->lens = 50;
    }
    while ((k = next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t q = c.body;
        if (deep(r, &c, depth))
            return -1;
        if (c.id == TDS_CAM_RANGES) {
            if (rdf(r, &q, c.end, &cam->near_range, "camera near range") ||
                rdf(r, &q, c.end, &cam->far_range, "camera far range"))
                return -1;
        } else {
            skip_chunk(r, c.id, c.at);
        }
    }
    return k < 0 ? -1 : 0;
}

static int read_light(rdr *r, const chunk *pc, int depth, const char *name)
{
    tds_file *f = r->f;
    tds_light *l;
    size_t pos = pc->body;
    chunk c;
    int k;
    void *p = grow(r, f->lights, f->nlights, &r->cap_light, sizeof *f->lights);
    if (!p)
        return -1;
    f->lights = p;
    l = &f->lights[f->nlights++];
    memset(l, 0, sizeof *l);
    snprintf(l->name, sizeof l->name, "%s", name);
    l->multiplier = 1.0;
    l->color[0] = l->color[1] = l->color[2] = 1.0;
    if (rdvec(r, &pos, pc->end, &l->position, "light position"))
        return -1;
    while ((k = next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t q = c.body;
        if (deep(r, &c, depth))
            return -1;
        switch (c.id) {
        case TDS_COLOR_F:
        case TDS_COLOR_24:
        case TDS_LIN_COLOR_24:
        case TDS_LIN_COLOR_F: {
            /* the light's colour is a bare colour chunk: read it as the only
             * child of a pseudo-parent spanning just this chunk */
            chunk wrap;
            wrap.id = pc->id;
            wrap.at = c.at;
            wrap.body = c.at;
            wrap.end = c.end;
            if (read_color(r, &wrap, depth + 1, l->color))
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
            if (rdf(r, &q, c.end, &l->multiplier, "light multiplier"))
                return -1;
            break;
        case TDS_DL_INNER_RANGE:
            if (rdf(r, &q, c.end, &l->inner_range, "light inner range"))
                return -1;
            break;
        case TDS_DL_OUTER_RANGE:
            if (rdf(r, &q, c.end, &l->outer_range, "light outer range"))
                return -1;
            break;
        case TDS_DL_SPOTLIGHT: {
            size_t sp;
            chunk s;
            int ks;
            l->spot = 1;
            if (rdvec(r, &q, c.end, &l->target, "spot target") ||
                rdf(r, &q, c.end, &l->hotspot, "spot hotspot") ||
                rdf(r, &q, c.end, &l->falloff, "spot falloff"))
                return -1;
            sp = q;
            while ((ks = next_chunk(r, &sp, c.end, &s)) > 0) {
                size_t t = s.body;
                if (deep(r, &s, depth + 1))
                    return -1;
                if (s.id == TDS_DL_SPOT_ROLL) {
                    if (rdf(r, &t, s.end, &l->roll, "spot roll"))
                        return -1;
                } else {
                    skip_chunk(r, s.id, s.at);
                }
            }
            if (ks < 0)
                return -1;
            break;
        }
        default:
            skip_chunk(r, c.id, c.at);
        }
    }
    return k < 0 ? -1 : 0;
}

static int read_object(rdr *r, const chunk *pc, int depth)
{
    char name[TDS_NAME_MAX];
    size_t pos = pc->body, first;
    chunk c;
    int k, hidden = 0;
    if (rdstr(r, &pos, pc->end, name, sizeof name, "object name"))
        return -1;
    first = pos;
    /* the hidden flag may follow the data it qualifies: look for it first
     * (quietly: what this walk meets, the next one says) */
    r->scanning = 1;
    while ((k = next_chunk(r, &pos, pc->end, &c)) > 0)
        if (c.id == TDS_OBJ_HIDDEN)
            hidden = 1;
    r->scanning = 0;
    if (k < 0)
        return -1;
    pos = first;
    while ((k = next_chunk(r, &pos, pc->end, &c)) > 0) {
        int rc = 0;
        if (deep(r, &c, depth))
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
            skip_chunk(r, c.id, c.at);
        }
        if (rc)
            return -1;
    }
    return k < 0 ? -1 : 0;
}

static int read_mdata(rdr *r, const chunk *pc, int depth)
{
    tds_file *f = r->f;
    size_t pos = pc->body;
    chunk c;
    int k;
    while ((k = next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t q = c.body;
        int rc = 0;
        if (deep(r, &c, depth))
            return -1;
        switch (c.id) {
        case TDS_MASTER_SCALE:
            rc = rdf(r, &q, c.end, &f->master_scale, "master scale");
            break;
        case TDS_AMBIENT_LIGHT:
            rc = read_color(r, &c, depth + 1, f->ambient);
            break;
        case TDS_SOLID_BGND:
            rc = read_color(r, &c, depth + 1, f->background);
            f->has_background = 1;
            break;
        case TDS_USE_SOLID_BGND:
            f->use_background = 1;
            break;
        case TDS_MAT_ENTRY:
            rc = read_material(r, &c, depth + 1);
            break;
        case TDS_NAMED_OBJECT:
            rc = read_object(r, &c, depth + 1);
            break;
        default:
            skip_chunk(r, c.id, c.at);
        }
        if (rc)
            return -1;
    }
    return k < 0 ? -1 : 0;
}

/* ---- keyframer ---------------------------------------------------------- */

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

static int cmp_i32(const void *a, const void *b)
{
    int32_t x = *(const int32_t *)a, y = *(const int32_t *)b;
    return x < y ? -1 : x > y;
}

#define SORTED UINT64_MAX /* an order entry whose key is in place */

/* keys[0..n) sorted by frame, stably (keys at one frame keep their file
 * order), in O(n log n) (hostile files hold 100k keys in reverse order):
 * through a table of (frame, index) pairs, 8 bytes a key rather than a
 * copy of the keys, along whose cycles the keys then move in place.
 * Nothing when they are in order already (every real file).  Frames are
 * the file's int32 frames.  0, or -1 when out of memory. */
static int sort_keys(tds_key *keys, uint32_t n)
{
    uint64_t *o;
    size_t i;
    for (i = 1; i < n && keys[i - 1].frame <= keys[i].frame; i++)
        ;
    if (i >= n)
        return 0;
    o = malloc(sizeof *o * n);
    if (!o)
        return -1;
    for (i = 0; i < n; i++) /* unique entries: qsort's order is the stable one */
        o[i] = (uint64_t)((int64_t)keys[i].frame + 2147483648LL) << 32 | i;
    qsort(o, n, sizeof *o, cmp_u64);
    for (i = 0; i < n; i++) { /* position j takes the key at o[j]'s index */
        size_t j = i, k;
        tds_key first;
        if (o[i] == SORTED)
            continue;
        first = keys[i];
        while ((k = (size_t)(o[j] & 0xFFFFFFFFu)) != i) {
            keys[j] = keys[k];
            o[j] = SORTED;
            j = k;
        }
        keys[j] = first;
        o[j] = SORTED;
    }
    free(o);
    return 0;
}

/* the warning for two keys at one frame (the later one is used) */
static void warn_same_frame(rdr *r, const chunk *c, const char *node, double frame)
{
    err_warn(r->e,
             "%s: byte %zu: track 0x%04X of node '%s' has two keys at frame %g; the later one "
             "is used",
             r->name, c->at, c->id, node, frame);
}

/* a hide track's keys: a frame each and nothing more (4 bytes, not a
 * tds_key's 176: a file of 3 million hide keys took 1.1 GB), sorted and
 * one per frame; a key's spline parameters are read past.  *pos is at the
 * first key. */
static int read_frames(rdr *r, const chunk *c, size_t pos, tds_track *t, uint32_t n,
                       const char *node)
{
    uint32_t i, w = 0;
    int sorted = 1;
    t->frames = malloc(sizeof *t->frames * (n ? n : 1));
    if (!t->frames)
        return err_set(r->e, "%s: out of memory", r->name);
    t->nkeys = n;
    for (i = 0; i < n; i++) {
        uint32_t fr;
        uint16_t kf;
        double skip;
        int b;
        if (rd32(r, &pos, c->end, &fr, "key frame") || rd16(r, &pos, c->end, &kf, "key flags"))
            return -1;
        t->frames[i] = (int32_t)fr;
        sorted &= i == 0 || t->frames[i - 1] <= t->frames[i];
        for (b = 0; b < 5; b++)
            if ((kf & (1u << b)) && rdf(r, &pos, c->end, &skip, "key spline parameter"))
                return -1;
    }
    if (!sorted) /* keys at one frame are alike: no order among them to keep */
        qsort(t->frames, n, sizeof *t->frames, cmp_i32);
    for (i = 0; i < n; i++) {
        if (w > 0 && t->frames[w - 1] == t->frames[i])
            warn_same_frame(r, c, node, t->frames[i]);
        else
            t->frames[w++] = t->frames[i];
    }
    t->nkeys = w;
    return 0;
}

static int read_track(rdr *r, const chunk *c, tds_track *t, tds_track_type type, const char *node)
{
    size_t pos = c->body, minkey;
    uint16_t flags;
    uint32_t n, i;
    int nv = type == TDS_TRACK_BOOL    ? 0
             : type == TDS_TRACK_FLOAT ? 1
             : type == TDS_TRACK_VEC3  ? 3
                                       : 4;
    if (t->keys || t->frames)
        return err_set(r->e, "%s: byte %zu: node '%s' has a second track 0x%04X", r->name, c->at,
                       node, c->id);
    t->type = type;
    if (rd16(r, &pos, c->end, &flags, "track flags") || need(r, pos, c->end, 8, "track header"))
        return -1;
    pos += 8;
    if (rd32(r, &pos, c->end, &n, "track key count"))
        return -1;
    minkey = 6 + 4 * (size_t)nv;
    if (n > (c->end - pos) / minkey)
        return err_set(r->e,
                       "%s: byte %zu: track 0x%04X of node '%s' claims %u keys but holds at most "
                       "%zu",
                       r->name, c->at, c->id, node, n, (c->end - pos) / minkey);
    t->flags = flags;
    if (type == TDS_TRACK_BOOL)
        return read_frames(r, c, pos, t, n, node);
    t->keys = calloc(n ? n : 1, sizeof *t->keys);
    if (!t->keys)
        return err_set(r->e, "%s: out of memory", r->name);
    t->nkeys = n;
    for (i = 0; i < n; i++) {
        tds_key *k = &t->keys[i];
        uint32_t fr;
        uint16_t kf;
        double *slots[5];
        int b, j;
        if (rd32(r, &pos, c->end, &fr, "key frame") || rd16(r, &pos, c->end, &kf, "key flags"))
            return -1;
        k->frame = (int32_t)fr;
        slots[0] = &k->tens;
        slots[1] = &k->cont;
        slots[2] = &k->bias;
        slots[3] = &k->ease_to;
        slots[4] = &k->ease_from;
        for (b = 0; b < 5; b++)
            if ((kf & (1u << b)) && rdf(r, &pos, c->end, slots[b], "key spline parameter"))
                return -1;
        if (type == TDS_TRACK_ROT) {
            /* stored as angle, then axis */
            if (rdf(r, &pos, c->end, &k->v[3], "rotation angle"))
                return -1;
            for (j = 0; j < 3; j++)
                if (rdf(r, &pos, c->end, &k->v[j], "rotation axis"))
                    return -1;
        } else {
            for (j = 0; j < nv; j++)
                if (rdf(r, &pos, c->end, &k->v[j], "key value"))
                    return -1;
        }
    }
    /* Rotation keys are increments in file order: make them absolute
     * before any reordering (conventions: q_k = q(axis_k, -angle_k) q_(k-1)). */
    if (type == TDS_TRACK_ROT) {
        mx_quat q = mx_q(0, 0, 0, 1);
        for (i = 0; i < n; i++) {
            mx_quat inc = mx_qaxis_angle(mx_v3(t->keys[i].v[0], t->keys[i].v[1], t->keys[i].v[2]),
                                         -t->keys[i].v[3]);
            q = mx_qnorm(mx_qmul(inc, q));
            t->keys[i].q = q;
        }
    }
    /* keys out of order are sorted; of keys at the same frame the last
     * one read wins, as a later edit would */
    if (sort_keys(t->keys, n))
        return err_set(r->e, "%s: out of memory", r->name);
    if (n > 1) {
        uint32_t w = 0;
        for (i = 0; i < n; i++) {
            if (w > 0 && t->keys[w - 1].frame == t->keys[i].frame) {
                warn_same_frame(r, c, node, t->keys[i].frame);
                t->keys[w - 1] = t->keys[i];
            } else {
                t->keys[w++] = t->keys[i];
            }
        }
        t->nkeys = w;
    }
    tds_track_setup(t);
    return 0;
}

static int read_node(rdr *r, const chunk *pc, int depth, tds_node_type type)
{
    tds_file *f = r->f;
    tds_node *nd;
    size_t pos = pc->body;
    chunk c;
    int k;
    void *p = grow(r, f->nodes, f->nnodes, &r->cap_node, sizeof *f->nodes);
    if (!p)
        return -1;
    f->nodes = p;
    nd = &f->nodes[f->nnodes];
    memset(nd, 0, sizeof *nd);
    nd->type = type;
    nd->id = f->nnodes++;
    nd->parent_id = -1;
    nd->parent = nd->mesh = nd->camera = nd->light = TDS_NONE;
    nd->pos.type = nd->scl.type = nd->col.type = TDS_TRACK_VEC3;
    nd->rot.type = TDS_TRACK_ROT;
    nd->fov.type = nd->roll.type = nd->hot.type = nd->fall.type = TDS_TRACK_FLOAT;
    nd->hide.type = TDS_TRACK_BOOL;
    while ((k = next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t q = c.body;
        uint16_t w = 0xFFFF;
        int rc = 0;
        if (deep(r, &c, depth))
            return -1;
        switch (c.id) {
        case TDS_NODE_ID:
            rc = rd16(r, &q, c.end, &w, "node id");
            if (!rc)
                nd->id = w;
            break;
        case TDS_NODE_HDR:
            rc = rdstr(r, &q, c.end, nd->name, sizeof nd->name, "node name") ||
                 rd16(r, &q, c.end, &nd->flags1, "node flags") ||
                 rd16(r, &q, c.end, &nd->flags2, "node flags") ||
                 rd16(r, &q, c.end, &w, "node parent");
            if (!rc)
                nd->parent_id = w == 0xFFFF ? -1 : w;
            break;
        case TDS_INSTANCE_NAME:
            rc = rdstr(r, &q, c.end, nd->instance, sizeof nd->instance, "instance name");
            break;
        case TDS_PIVOT:
            rc = rdvec(r, &q, c.end, &nd->pivot, "pivot");
            nd->has_pivot = 1;
            break;
        case TDS_POS_TRACK_TAG:
            rc = read_track(r, &c, &nd->pos, TDS_TRACK_VEC3, nd->name);
            break;
        case TDS_ROT_TRACK_TAG:
            if (type == TDS_NODE_OBJECT)
                rc = read_track(r, &c, &nd->rot, TDS_TRACK_ROT, nd->name);
            break;
        case TDS_SCL_TRACK_TAG:
            if (type == TDS_NODE_OBJECT)
                rc = read_track(r, &c, &nd->scl, TDS_TRACK_VEC3, nd->name);
            break;
        case TDS_FOV_TRACK_TAG:
            rc = read_track(r, &c, &nd->fov, TDS_TRACK_FLOAT, nd->name);
            break;
        case TDS_ROLL_TRACK_TAG:
            rc = read_track(r, &c, &nd->roll, TDS_TRACK_FLOAT, nd->name);
            break;
        case TDS_COL_TRACK_TAG:
            rc = read_track(r, &c, &nd->col, TDS_TRACK_VEC3, nd->name);
            break;
        case TDS_HOT_TRACK_TAG:
            rc = read_track(r, &c, &nd->hot, TDS_TRACK_FLOAT, nd->name);
            break;
        case TDS_FALL_TRACK_TAG:
            rc = read_track(r, &c, &nd->fall, TDS_TRACK_FLOAT, nd->name);
            break;
        case TDS_HIDE_TRACK_TAG:
            rc = read_track(r, &c, &nd->hide, TDS_TRACK_BOOL, nd->name);
            break;
        default:
            skip_chunk(r, c.id, c.at); /* morph tracks, bounding boxes, ... */
        }
        if (rc)
            return -1;
    }
    return k < 0 ? -1 : 0;
}

static int read_kfdata(rdr *r, const chunk *pc, int depth)
{
    tds_file *f = r->f;
    size_t pos = pc->body;
    chunk c;
    int k;
    f->has_keyframer = 1;
    while ((k = next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t q = c.body;
        uint16_t w;
        uint32_t a, b;
        char name[TDS_NAME_MAX];
        int rc = 0;
        if (deep(r, &c, depth))
            return -1;
        switch (c.id) {
        case TDS_KFHDR:
            rc = rd16(r, &q, c.end, &w, "keyframer revision") ||
                 rdstr(r, &q, c.end, name, sizeof name, "keyframer file name") ||
                 rd32(r, &q, c.end, &a, "animation length");
            if (!rc)
                f->anim_length = (int32_t)a;
            break;
        case TDS_KFSEG:
            rc = rd32(r, &q, c.end, &a, "segment start") || rd32(r, &q, c.end, &b, "segment end");
            if (!rc) {
                f->seg_first = (int32_t)a;
                f->seg_last = (int32_t)b;
                f->has_segment = 1;
            }
            break;
        case TDS_KFCURTIME:
            rc = rd32(r, &q, c.end, &a, "current time");
            if (!rc) {
                f->current_frame = (int32_t)a / 160.0; /* ticks of 1/160 frame */
                f->has_current_frame = 1;
            }
            break;
        case TDS_AMBIENT_NODE_TAG:
            rc = read_node(r, &c, depth + 1, TDS_NODE_AMBIENT);
            break;
        case TDS_OBJECT_NODE_TAG:
            rc = read_node(r, &c, depth + 1, TDS_NODE_OBJECT);
            break;
        case TDS_CAMERA_NODE_TAG:
            rc = read_node(r, &c, depth + 1, TDS_NODE_CAMERA);
            break;
        case TDS_TARGET_NODE_TAG:
            rc = read_node(r, &c, depth + 1, TDS_NODE_TARGET);
            break;
        case TDS_LIGHT_NODE_TAG:
            rc = read_node(r, &c, depth + 1, TDS_NODE_LIGHT);
            break;
        case TDS_L_TARGET_NODE_TAG:
            rc = read_node(r, &c, depth + 1, TDS_NODE_LIGHT_TARGET);
            break;
        case TDS_SPOTLIGHT_NODE_TAG:
            rc = read_node(r, &c, depth + 1, TDS_NODE_SPOT);
            break;
        default:
            skip_chunk(r, c.id, c.at);
        }
        if (rc)
            return -1;
    }
    return k < 0 ? -1 : 0;
}

/* ---- linking ------------------------------------------------------------ */

/* Names are looked up through a sorted index so that linking stays
 * O(n log n) however many objects and nodes a (hostile) file has. */
typedef struct {
    const char *name;
    int index;
} name_ref;

static int cmp_ref(const void *a, const void *b)
{
    const name_ref *x = a, *y = b;
    int c = strcmp(x->name, y->name);
    return c ? c : x->index - y->index; /* the first of equal names wins */
}

static name_ref *name_index(rdr *r, const void *arr, int n, size_t stride)
{
    name_ref *ix = malloc(sizeof *ix * (size_t)(n ? n : 1));
    int i;
    if (!ix) {
        err_record(r->e, "%s: out of memory", r->name);
        return NULL;
    }
    for (i = 0; i < n; i++) {
        ix[i].name = (const char *)arr + (size_t)i * stride;
        ix[i].index = i;
    }
    qsort(ix, (size_t)n, sizeof *ix, cmp_ref);
    return ix;
}

static int find_name(const name_ref *ix, int n, const char *name)
{
    int lo = 0, hi = n;
    while (lo < hi) { /* first entry >= name */
        int mid = (lo + hi) / 2;
        if (strcmp(ix[mid].name, name) < 0)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < n && !strcmp(ix[lo].name, name) ? ix[lo].index : TDS_NONE;
}

/* what keyframer node nd drives: its mesh (the first node of a mesh is
 * its primary), camera or light, by name */
static void link_node(rdr *r, tds_node *nd, const name_ref *imesh, const name_ref *icam,
                      const name_ref *ilight, char *has_primary)
{
    const tds_file *f = r->f;
    switch (nd->type) {
    case TDS_NODE_OBJECT:
        if (strcmp(nd->name, "$$$DUMMY") != 0) {
            nd->mesh = find_name(imesh, f->nmeshes, nd->name);
            if (nd->mesh != TDS_NONE) {
                nd->primary = !has_primary[nd->mesh];
                has_primary[nd->mesh] = 1;
            } else {
                err_warn(r->e,
                         "%s: keyframer node '%s' names no mesh; it only carries its "
                         "children",
                         r->name, nd->name);
            }
        }
        break;
    case TDS_NODE_CAMERA:
    case TDS_NODE_TARGET:
        nd->camera = find_name(icam, f->ncameras, nd->name);
        break;
    case TDS_NODE_LIGHT:
    case TDS_NODE_SPOT:
    case TDS_NODE_LIGHT_TARGET:
        nd->light = find_name(ilight, f->nlights, nd->name);
        break;
    default:
        break;
    }
}

/* the nodes' evaluation order into f->order, parents first, in O(n): walk
 * up from each node to a placed node or a root, then place the path top
 * down.  Meeting the path itself is a cycle (lib3ds loops forever on one):
 * it is cut where it closes, with a warning.  state (n, zeroed): 0 new, 1
 * on the path, 2 placed; path: n ints */
static void order_nodes(rdr *r, char *state, int *path)
{
    tds_file *f = r->f;
    int i, n = f->nnodes, done = 0;
    for (i = 0; i < n; i++) {
        int len = 0, a = i;
        while (a != TDS_NONE && state[a] == 0) {
            state[a] = 1;
            path[len++] = a;
            if (f->nodes[a].parent != TDS_NONE && state[f->nodes[a].parent] == 1) {
                err_warn(r->e, "%s: keyframer node '%s' is its own ancestor; treated as a root",
                         r->name, f->nodes[a].name);
                f->nodes[a].parent = TDS_NONE;
            }
            a = f->nodes[a].parent;
        }
        while (len > 0) {
            int b = path[--len];
            state[b] = 2;
            f->order[done++] = b;
        }
    }
}

static int link_scene(rdr *r)
{
    tds_file *f = r->f;
    int i, n = f->nnodes, rc = 0;
    char *state = NULL, *has_primary = NULL;
    int *by_id = NULL, *gmat = NULL, *path = NULL;
    name_ref *imat = name_index(r, f->materials, f->nmaterials, sizeof *f->materials);
    name_ref *imesh = name_index(r, f->meshes, f->nmeshes, sizeof *f->meshes);
    name_ref *icam = name_index(r, f->cameras, f->ncameras, sizeof *f->cameras);
    name_ref *ilight = name_index(r, f->lights, f->nlights, sizeof *f->lights);
    f->order = malloc(sizeof *f->order * (size_t)(n ? n : 1));
    state = calloc((size_t)(n ? n : 1), 1);
    path = malloc(sizeof *path * (size_t)(n ? n : 1));
    has_primary = calloc((size_t)(f->nmeshes ? f->nmeshes : 1), 1);
    by_id = malloc(sizeof *by_id * 65536);
    gmat = malloc(sizeof *gmat * (size_t)(r->ngname ? r->ngname : 1));
    if (!imat || !imesh || !icam || !ilight || !f->order || !state || !path || !has_primary ||
        !by_id || !gmat) {
        rc = err_set(r->e, "%s: out of memory", r->name);
        goto out;
    }
    /* face groups -> material indices, each group's name looked up once */
    for (i = 0; i < r->ngname; i++) {
        gmat[i] = find_name(imat, f->nmaterials, r->gname[i]);
        if (gmat[i] == TDS_NONE && r->gname[i][0])
            err_warn(r->e,
                     "%s: a mesh uses material '%s', which the file lacks; the default "
                     "material is used",
                     r->name, r->gname[i]);
    }
    for (i = 0; i < f->nmeshes; i++) {
        tds_mesh *m = &f->meshes[i];
        uint32_t fi;
        for (fi = 0; fi < m->nfaces; fi++)
            if (m->faces[fi].material != TDS_NONE)
                m->faces[fi].material = gmat[m->faces[fi].material];
    }
    /* nodes -> what they drive, and parents by id (the first node of an id) */
    for (i = 0; i < 65536; i++)
        by_id[i] = TDS_NONE;
    for (i = n - 1; i >= 0; i--)
        by_id[f->nodes[i].id & 0xFFFF] = i;
    for (i = 0; i < n; i++) {
        tds_node *nd = &f->nodes[i];
        link_node(r, nd, imesh, icam, ilight, has_primary);
        if (nd->parent_id >= 0 && nd->parent_id == nd->id) {
            err_warn(r->e, "%s: keyframer node '%s' is its own parent; treated as a root",
                     r->name, nd->name);
        } else if (nd->parent_id >= 0) {
            int j = by_id[nd->parent_id & 0xFFFF];
            if (j != TDS_NONE && j != i)
                nd->parent = j;
            else
                err_warn(r->e,
                         "%s: keyframer node '%s' has parent id %d, which no node has; "
                         "treated as a root",
                         r->name, nd->name, nd->parent_id);
        }
    }
    order_nodes(r, state, path);
    /* which nodes hang below a camera (their frames are settled after the
     * cameras' in tds_eval) */
    for (i = 0; i < n; i++) {
        tds_node *nd = &f->nodes[f->order[i]];
        nd->under_camera = nd->parent != TDS_NONE &&
                           (f->nodes[nd->parent].type == TDS_NODE_CAMERA ||
                            f->nodes[nd->parent].under_camera);
    }
out:
    free(imat);
    free(imesh);
    free(icam);
    free(ilight);
    free(state);
    free(path);
    free(has_primary);
    free(by_id);
    free(gmat);
    return rc;
}

/* ---- entry points ------------------------------------------------------- */

void tds_free(tds_file *f)
{
    int i;
    if (!f)
        return;
    for (i = 0; i < f->nmeshes; i++) {
        free(f->meshes[i].verts);
        free(f->meshes[i].uv);
        free(f->meshes[i].faces);
    }
    for (i = 0; i < f->nnodes; i++) {
        tds_node *n = &f->nodes[i];
        free(n->pos.keys);
        free(n->rot.keys);
        free(n->scl.keys);
        free(n->fov.keys);
        free(n->roll.keys);
        free(n->hide.frames);
        free(n->col.keys);
        free(n->hot.keys);
        free(n->fall.keys);
    }
    free(f->materials);
    free(f->meshes);
    free(f->cameras);
    free(f->lights);
    free(f->nodes);
    free(f->order);
    free(f);
}

int tds_load_mem(const void *data, size_t size, const char *name, tds_file **out, err_ctx *e)
{
    rdr *r;
    tds_file *f;
    size_t pos = 0;
    chunk c;
    int k, rc = 0, seen_main = 0;
    *out = NULL;
    if (size == 0)
        return err_set(e, "%s: byte 0: the file is empty", name);
    if (size < 6)
        return err_set(e, "%s: byte 0: the file has %zu bytes, too few for a 3DS chunk", name,
                       size);
    {
        const uint8_t *b = data;
        unsigned id = (unsigned)(b[0] | (b[1] << 8));
        if (id != TDS_M3DMAGIC)
            return err_set(e, "%s: byte 0: not a 3DS file (first chunk 0x%04X, expected 0x4D4D)",
                           name, id);
    }
    r = calloc(1, sizeof *r);
    f = calloc(1, sizeof *f);
    if (!r || !f) {
        free(r);
        free(f);
        return err_set(e, "%s: out of memory", name);
    }
    r->d = data;
    r->size = size;
    r->name = name;
    r->e = e;
    r->f = f;
    snprintf(f->path, sizeof f->path, "%s", name);
    f->master_scale = 1.0;
    while (rc == 0 && (k = next_chunk(r, &pos, size, &c)) > 0) {
        size_t p = c.body;
        chunk s;
        int ks;
        if (c.id != TDS_M3DMAGIC) {
            err_warn(e, "%s: byte %zu: data after the main chunk ignored", name, c.at);
            break;
        }
        seen_main = 1;
        while ((ks = next_chunk(r, &p, c.end, &s)) > 0) {
            if (s.id == TDS_MDATA)
                rc = read_mdata(r, &s, 2);
            else if (s.id == TDS_KFDATA)
                rc = read_kfdata(r, &s, 2);
            else
                skip_chunk(r, s.id, s.at);
            if (rc)
                break;
        }
        if (ks < 0)
            rc = -1;
    }
    if (rc == 0 && k < 0)
        rc = -1;
    if (rc == 0 && !seen_main)
        rc = err_set(e, "%s: byte 0: no main chunk", name);
    if (rc == 0)
        rc = link_scene(r);
    free(r->gname);
    free(r);
    if (rc) {
        tds_free(f);
        return -1;
    }
    *out = f;
    return 0;
}

int tds_load(const char *path, tds_file **out, err_ctx *e)
{
    uint8_t *buf;
    size_t n;
    int rc;
    *out = NULL;
    if (fio_read(path, 0, &buf, &n, e))
        return -1;
    rc = tds_load_mem(buf, n, path, out, e);
    free(buf);
    return rc;
}

void tds_frames(const tds_file *f, int *first, int *last)
{
    if (f->has_segment) {
        *first = f->seg_first;
        *last = f->seg_last;
    } else if (f->has_keyframer) {
        *first = 0;
        *last = f->anim_length > 0 ? f->anim_length : 0;
    } else {
        *first = *last = 0;
    }
    if (*last < *first)
        *last = *first;
}
