/* The .3ds chunk reader's core (tds_rd.h): primitive reads, chunk
 * iteration, linking, the entry points.  Layout: every chunk is a 16-bit id, a 32-bit
 * length that includes the 6-byte header, then data and sub-chunks
 * (little-endian).  Every read below is bounds-checked against the end of
 * the chunk that holds it; no count is trusted before the bytes it needs
 * have been seen to exist. */
#include "tds_rd.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "arr.h"
#include "fio.h"

#define MAX_DEPTH 24
/* a coordinate beyond this is taken as damage, not as geometry: it leaves
 * no room for the products that intersection needs in double */
#define MAX_COORD 1e15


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

void tds_skip_chunk(tds_rdr *r, uint16_t id, size_t at)
{
    if (is_known(id) || (r->warned[id >> 3] & (1u << (id & 7))))
        return;
    r->warned[id >> 3] |= (uint8_t)(1u << (id & 7));
    err_warn(r->e, "%s: byte %zu: unknown chunk 0x%04X skipped", r->name, at, id);
}

/* ---- bounded primitive reads ---------------------------------------- */

int tds_need(tds_rdr *r, size_t pos, size_t end, size_t n, const char *what)
{
    if (pos > end || end - pos < n)
        return err_set(r->e, "%s: byte %zu: %s runs past the end of its chunk (byte %zu)",
                       r->name, pos, what, end);
    return 0;
}

uint16_t tds_get16(const tds_rdr *r, size_t p)
{
    return (uint16_t)(r->d[p] | (r->d[p + 1] << 8));
}

uint32_t tds_get32(const tds_rdr *r, size_t p)
{
    return (uint32_t)r->d[p] | ((uint32_t)r->d[p + 1] << 8) | ((uint32_t)r->d[p + 2] << 16) |
           ((uint32_t)r->d[p + 3] << 24);
}

static float getf(const tds_rdr *r, size_t p)
{
    uint32_t u = tds_get32(r, p);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

int tds_rd16(tds_rdr *r, size_t *pos, size_t end, uint16_t *v, const char *what)
{
    if (tds_need(r, *pos, end, 2, what))
        return -1;
    *v = tds_get16(r, *pos);
    *pos += 2;
    return 0;
}

int tds_rd32(tds_rdr *r, size_t *pos, size_t end, uint32_t *v, const char *what)
{
    if (tds_need(r, *pos, end, 4, what))
        return -1;
    *v = tds_get32(r, *pos);
    *pos += 4;
    return 0;
}

/* a float that must be finite and of sane magnitude */
int tds_rdf(tds_rdr *r, size_t *pos, size_t end, double *v, const char *what)
{
    float f;
    if (tds_need(r, *pos, end, 4, what))
        return -1;
    f = getf(r, *pos);
    if (!isfinite(f) || fabs(f) > MAX_COORD)
        return err_set(r->e, "%s: byte %zu: %s is %s", r->name, *pos, what,
                       isfinite(f) ? "out of range" : "not a finite number");
    *v = f;
    *pos += 4;
    return 0;
}

int tds_rdvec(tds_rdr *r, size_t *pos, size_t end, mx_vec3 *v, const char *what)
{
    double x, y, z;
    if (tds_rdf(r, pos, end, &x, what) || tds_rdf(r, pos, end, &y, what) ||
        tds_rdf(r, pos, end, &z, what))
        return -1;
    *v = mx_v3(x, y, z);
    return 0;
}

/* NUL-terminated string inside the chunk; longer names are cut to fit */
int tds_rdstr(tds_rdr *r, size_t *pos, size_t end, char *out, size_t cap, const char *what)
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

/* Next chunk in [*pos, end): 1 when one was found, 0 at the end, -1 on
 * damage.  Guarantees progress: a chunk is at least its 6-byte header. */
int tds_next_chunk(tds_rdr *r, size_t *pos, size_t end, tds_chunk *c)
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
    c->id = tds_get16(r, *pos);
    len = tds_get32(r, *pos + 2);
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

int tds_deep(tds_rdr *r, const tds_chunk *c, int depth)
{
    if (depth > MAX_DEPTH)
        return err_set(r->e, "%s: byte %zu: chunks nested deeper than %d levels", r->name, c->at,
                       MAX_DEPTH);
    return 0;
}

/* grow an array of `size`-byte elements to hold n+1 (arr_grow), the new
 * ones zeroed; returns NULL (and sets the error) when memory runs out */
void *tds_grow(tds_rdr *r, void *arr, int n, size_t *cap, size_t size)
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

static name_ref *name_index(tds_rdr *r, const void *arr, int n, size_t stride)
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
static void link_node(tds_rdr *r, tds_node *nd, const name_ref *imesh, const name_ref *icam,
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
static void order_nodes(tds_rdr *r, char *state, int *path)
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

static int link_scene(tds_rdr *r)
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
    tds_rdr *r;
    tds_file *f;
    size_t pos = 0;
    tds_chunk c;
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
    while (rc == 0 && (k = tds_next_chunk(r, &pos, size, &c)) > 0) {
        size_t p = c.body;
        tds_chunk s;
        int ks;
        if (c.id != TDS_M3DMAGIC) {
            err_warn(e, "%s: byte %zu: data after the main chunk ignored", name, c.at);
            break;
        }
        seen_main = 1;
        while ((ks = tds_next_chunk(r, &p, c.end, &s)) > 0) {
            if (s.id == TDS_MDATA)
                rc = tds_read_mdata(r, &s, 2);
            else if (s.id == TDS_KFDATA)
                rc = tds_read_kfdata(r, &s, 2);
            else
                tds_skip_chunk(r, s.id, s.at);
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
