/* The .3ds reader's keyframer chunks (tds_rd.h): the KFDATA block, its
 * nodes and their tracks, keys sorted stably in O(n log n). */
#include "tds_rd.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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
static void warn_same_frame(tds_rdr *r, const tds_chunk *c, const char *node, double frame)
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
static int read_frames(tds_rdr *r, const tds_chunk *c, size_t pos, tds_track *t, uint32_t n,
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
        if (tds_rd32(r, &pos, c->end, &fr, "key frame") ||
            tds_rd16(r, &pos, c->end, &kf, "key flags"))
            return -1;
        t->frames[i] = (int32_t)fr;
        sorted &= i == 0 || t->frames[i - 1] <= t->frames[i];
        for (b = 0; b < 5; b++)
            if ((kf & (1u << b)) && tds_rdf(r, &pos, c->end, &skip, "key spline parameter"))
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

static int read_track(tds_rdr *r, const tds_chunk *c, tds_track *t, tds_track_type type,
                      const char *node)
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
    if (tds_rd16(r, &pos, c->end, &flags, "track flags") ||
        tds_need(r, pos, c->end, 8, "track header"))
        return -1;
    pos += 8;
    if (tds_rd32(r, &pos, c->end, &n, "track key count"))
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
        if (tds_rd32(r, &pos, c->end, &fr, "key frame") ||
            tds_rd16(r, &pos, c->end, &kf, "key flags"))
            return -1;
        k->frame = (int32_t)fr;
        slots[0] = &k->tens;
        slots[1] = &k->cont;
        slots[2] = &k->bias;
        slots[3] = &k->ease_to;
        slots[4] = &k->ease_from;
        for (b = 0; b < 5; b++)
            if ((kf & (1u << b)) && tds_rdf(r, &pos, c->end, slots[b], "key spline parameter"))
                return -1;
        if (type == TDS_TRACK_ROT) {
            /* stored as angle, then axis */
            if (tds_rdf(r, &pos, c->end, &k->v[3], "rotation angle"))
                return -1;
            for (j = 0; j < 3; j++)
                if (tds_rdf(r, &pos, c->end, &k->v[j], "rotation axis"))
                    return -1;
        } else {
            for (j = 0; j < nv; j++)
                if (tds_rdf(r, &pos, c->end, &k->v[j], "key value"))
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

static int read_node(tds_rdr *r, const tds_chunk *pc, int depth, tds_node_type type)
{
    tds_file *f = r->f;
    tds_node *nd;
    size_t pos = pc->body;
    tds_chunk c;
    int k;
    void *p = tds_grow(r, f->nodes, f->nnodes, &r->cap_node, sizeof *f->nodes);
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
    while ((k = tds_next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t q = c.body;
        uint16_t w = 0xFFFF;
        int rc = 0;
        if (tds_deep(r, &c, depth))
            return -1;
        switch (c.id) {
        case TDS_NODE_ID:
            rc = tds_rd16(r, &q, c.end, &w, "node id");
            if (!rc)
                nd->id = w;
            break;
        case TDS_NODE_HDR:
            rc = tds_rdstr(r, &q, c.end, nd->name, sizeof nd->name, "node name") ||
                 tds_rd16(r, &q, c.end, &nd->flags1, "node flags") ||
                 tds_rd16(r, &q, c.end, &nd->flags2, "node flags") ||
                 tds_rd16(r, &q, c.end, &w, "node parent");
            if (!rc)
                nd->parent_id = w == 0xFFFF ? -1 : w;
            break;
        case TDS_INSTANCE_NAME:
            rc = tds_rdstr(r, &q, c.end, nd->instance, sizeof nd->instance, "instance name");
            break;
        case TDS_PIVOT:
            rc = tds_rdvec(r, &q, c.end, &nd->pivot, "pivot");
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
            tds_skip_chunk(r, c.id, c.at); /* morph tracks, bounding boxes, ... */
        }
        if (rc)
            return -1;
    }
    return k < 0 ? -1 : 0;
}

int tds_read_kfdata(tds_rdr *r, const tds_chunk *pc, int depth)
{
    tds_file *f = r->f;
    size_t pos = pc->body;
    tds_chunk c;
    int k;
    f->has_keyframer = 1;
    while ((k = tds_next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t q = c.body;
        uint16_t w;
        uint32_t a, b;
        char name[TDS_NAME_MAX];
        int rc = 0;
        if (tds_deep(r, &c, depth))
            return -1;
        switch (c.id) {
        case TDS_KFHDR:
            rc = tds_rd16(r, &q, c.end, &w, "keyframer revision") ||
                 tds_rdstr(r, &q, c.end, name, sizeof name, "keyframer file name") ||
                 tds_rd32(r, &q, c.end, &a, "animation length");
            if (!rc)
                f->anim_length = (int32_t)a;
            break;
        case TDS_KFSEG:
            rc = tds_rd32(r, &q, c.end, &a, "segment start") ||
                 tds_rd32(r, &q, c.end, &b, "segment end");
            if (!rc) {
                f->seg_first = (int32_t)a;
                f->seg_last = (int32_t)b;
                f->has_segment = 1;
            }
            break;
        case TDS_KFCURTIME:
            rc = tds_rd32(r, &q, c.end, &a, "current time");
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
            tds_skip_chunk(r, c.id, c.at);
        }
        if (rc)
            return -1;
    }
    return k < 0 ? -1 : 0;
}
