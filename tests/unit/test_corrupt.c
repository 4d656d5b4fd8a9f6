/* Bad input: corrupted copies of the real files (truncations at many
 * offsets, flipped bytes, chunk lengths set past the end, zero and short
 * lengths) and hand-made damage (face indices out of range, NaN and huge
 * coordinates, counts that would need gigabytes, self-parented and cyclic
 * nodes).  Every case must end in either a usable scene or one error naming
 * the file and the byte offset; never a crash, hang, leak or read out of
 * bounds (the suite also runs under ASan+UBSan).  fuzzer_findings loads the
 * fuzzers' findings of every input format (tests/fuzz/crashes/). */
#include <dirent.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cfg.h"
#include "img.h"
#include "photon.h"
#include "tde.h"
#include "tds.h"
#include "tds_chunks.h"
#include "tex.h"
#include "util.h"

static int nwarn_seen;
static char last_warning[ERR_MSG_MAX];

static void on_warn(void *user, const char *msg)
{
    (void)user;
    nwarn_seen++;
    snprintf(last_warning, sizeof last_warning, "%s", msg);
}

/* loads; on success also evaluates the keyframer and the normals, so that
 * damage that slips through the reader is caught where it is used */
static int try_load(const unsigned char *d, size_t n, char *msg, size_t msgn)
{
    tds_file *f = NULL;
    err_ctx e;
    int rc;
    err_init(&e, on_warn, NULL);
    rc = tds_load_mem(d, n, "t.3ds", &f, &e);
    if (rc) {
        ck_assert_ptr_null(f);
        ck_assert_msg(strncmp(e.msg, "t.3ds: ", 7) == 0, "message without the file: '%s'", e.msg);
        if (msg)
            snprintf(msg, msgn, "%s", e.msg);
        return rc;
    }
    {
        tds_pose *p = tds_pose_new(f);
        int a, b, i;
        ck_assert_ptr_nonnull(p);
        tds_frames(f, &a, &b);
        tds_eval(f, a, p);
        tds_eval(f, 0.5 * (a + b) + 0.25, p);
        for (i = 0; i < f->nmeshes; i++) {
            int r, c;
            for (r = 0; r < 4; r++)
                for (c = 0; c < 4; c++)
                    ck_assert_msg(isfinite(p->object[i].m[r][c]) &&
                                      isfinite(p->file_to_world[i].m[r][c]),
                                  "non-finite matrix for mesh %s", f->meshes[i].name);
        }
        for (i = 0; i < f->nmeshes; i++) {
            mx_vec3 *nrm = malloc(sizeof *nrm * (3 * (size_t)f->meshes[i].nfaces + 1));
            ck_assert_int_ge(tds_mesh_normals(&f->meshes[i], nrm), 0);
            free(nrm);
        }
        tds_pose_free(p);
    }
    tds_free(f);
    return 0;
}

static void put32(unsigned char *d, size_t at, uint32_t v)
{
    d[at] = v & 0xFF;
    d[at + 1] = (v >> 8) & 0xFF;
    d[at + 2] = (v >> 16) & 0xFF;
    d[at + 3] = (v >> 24) & 0xFF;
}

START_TEST(truncations_fail_cleanly)
{
    const char *const *p;
    int cases = 0;
    for (p = ut_real_files(); *p; p++) {
        size_t n, cut, step;
        unsigned char *d = ut_read(*p, &n), *copy;
        ck_assert_ptr_nonnull(d);
        step = n / 1500 + 1;
        copy = malloc(n);
        for (cut = 0; cut < n; cut += step) {
            char msg[ERR_MSG_MAX];
            memcpy(copy, d, cut);
            /* as cut: the main chunk claims more than there is */
            ck_assert_msg(try_load(copy, cut, msg, sizeof msg) != 0, "%s cut at %zu loaded", *p,
                          cut);
            ck_assert_msg(strstr(msg, "byte ") != NULL, "%s", msg);
            /* with the main chunk's length patched to fit: inner chunks
             * are cut; must not crash */
            if (cut >= 6) {
                put32(copy, 2, (uint32_t)cut);
                try_load(copy, cut, NULL, 0);
            }
            cases++;
        }
        free(copy);
        free(d);
    }
    ck_assert_int_gt(cases, 3000);
}
END_TEST

START_TEST(flipped_bytes_do_not_crash)
{
    const char *const *p;
    static const unsigned char pattern[] = {0xFF, 0x00, 0x80, 0x7F};
    int cases = 0;
    for (p = ut_real_files(); *p; p++) {
        size_t n, i, step;
        unsigned char *d = ut_read(*p, &n), *copy = malloc(n);
        step = n / 700 + 1;
        for (i = 0; i < n; i += step) {
            unsigned k;
            for (k = 0; k < sizeof pattern; k++) {
                memcpy(copy, d, n);
                copy[i] = (k == 2) ? (unsigned char)(copy[i] ^ 0x80) : pattern[k];
                try_load(copy, n, NULL, 0);
                cases++;
            }
        }
        free(copy);
        free(d);
    }
    ck_assert_int_gt(cases, 10000);
}
END_TEST

/* the chunk headers of a file, found with a small walker of its own (the
 * containers and the bytes of data before their children) */
static long data_before_children(const unsigned char *d, size_t at, size_t end, unsigned id)
{
    size_t p = at + 6;
    switch (id) {
    case TDS_M3DMAGIC:
    case TDS_MDATA:
    case TDS_MAT_ENTRY:
    case TDS_N_TRI_OBJECT:
    case TDS_KFDATA:
    case TDS_AMBIENT_NODE_TAG:
    case TDS_OBJECT_NODE_TAG:
    case TDS_CAMERA_NODE_TAG:
    case TDS_TARGET_NODE_TAG:
    case TDS_LIGHT_NODE_TAG:
    case TDS_L_TARGET_NODE_TAG:
    case TDS_SPOTLIGHT_NODE_TAG:
    case TDS_MAT_TEXMAP:
    case TDS_MAT_REFLMAP:
    case TDS_MAT_AMBIENT:
    case TDS_MAT_DIFFUSE:
    case TDS_MAT_SPECULAR:
    case TDS_MAT_SHININESS:
    case TDS_MAT_SHIN2PCT:
    case TDS_MAT_TRANSPARENCY:
    case TDS_SOLID_BGND:
    case TDS_AMBIENT_LIGHT:
        return 0;
    case TDS_NAMED_OBJECT:
        while (p < end && d[p])
            p++;
        return (long)(p + 1 - (at + 6));
    case TDS_FACE_ARRAY:
        return p + 2 <= end ? 2 + 8L * (d[p] | (d[p + 1] << 8)) : -1;
    case TDS_N_DIRECT_LIGHT:
        return 12;
    case TDS_N_CAMERA:
        return 32;
    default:
        return -1;
    }
}

static int headers(const unsigned char *d, size_t from, size_t end, size_t *out,
                   size_t *parent_end, int n, int cap)
{
    size_t p = from;
    while (p + 6 <= end && n < cap) {
        unsigned id = (unsigned)(d[p] | (d[p + 1] << 8));
        size_t len = (size_t)d[p + 2] | ((size_t)d[p + 3] << 8) | ((size_t)d[p + 4] << 16) |
                     ((size_t)d[p + 5] << 24);
        long skip;
        if (len < 6 || len > end - p)
            break;
        out[n] = p;
        parent_end[n] = end;
        n++;
        skip = data_before_children(d, p, p + len, id);
        if (skip >= 0 && p + 6 + (size_t)skip <= p + len)
            n = headers(d, p + 6 + (size_t)skip, p + len, out, parent_end, n, cap);
        p += len;
    }
    return n;
}

START_TEST(bad_chunk_lengths)
{
    const char *const *p;
    int cases = 0;
    for (p = ut_real_files(); *p; p++) {
        size_t n, at[4000], pend[4000];
        unsigned char *d = ut_read(*p, &n), *copy = malloc(n);
        int k, nh = headers(d, 0, n, at, pend, 0, 4000);
        ck_assert_int_gt(nh, 10);
        for (k = 0; k < nh; k++) {
            char msg[ERR_MSG_MAX];
            static const uint32_t bad[] = {0, 5, 0xFFFFFFFFu};
            unsigned b;
            for (b = 0; b < 3; b++) {
                memcpy(copy, d, n);
                put32(copy, at[k] + 2,
                      bad[b] == 0xFFFFFFFFu ? (uint32_t)(pend[k] - at[k] + 1) : bad[b]);
                ck_assert_msg(try_load(copy, n, msg, sizeof msg) != 0,
                              "%s: chunk at byte %zu with length %u loaded", *p, at[k], bad[b]);
                ck_assert_msg(strstr(msg, "byte ") != NULL, "%s", msg);
                cases++;
            }
            /* a chunk that swallows its siblings up to its parent's end */
            memcpy(copy, d, n);
            put32(copy, at[k] + 2, (uint32_t)(pend[k] - at[k]));
            try_load(copy, n, NULL, 0);
            /* an empty chunk */
            memcpy(copy, d, n);
            put32(copy, at[k] + 2, 6);
            try_load(copy, n, NULL, 0);
        }
        free(copy);
        free(d);
    }
    ck_assert_int_gt(cases, 1000);
}
END_TEST

/* ---- hand-made damage on a small valid scene ---------------------------- */

static size_t find(const ut_buf *b, const unsigned char *pat, size_t n, int which)
{
    size_t i;
    for (i = 0; i + n <= b->n; i++)
        if (!memcmp(b->d + i, pat, n) && which-- == 0)
            return i;
    ck_abort_msg("pattern not found");
    return 0;
}

static void expect_error(const unsigned char *d, size_t n, const char *what)
{
    char msg[ERR_MSG_MAX];
    ck_assert_msg(try_load(d, n, msg, sizeof msg) != 0, "loaded despite: %s", what);
    ck_assert_msg(strstr(msg, what) != NULL, "message '%s' does not say '%s'", msg, what);
    ck_assert_msg(strstr(msg, "byte ") != NULL, "message '%s' has no byte offset", msg);
}

START_TEST(small_scene_loads)
{
    ut_buf b;
    tds_file *f;
    err_ctx e;
    tds_pose *p;
    ut_small_scene(&b);
    err_init(&e, on_warn, NULL);
    nwarn_seen = 0;
    ck_assert_int_eq(tds_load_mem(b.d, b.n, "t.3ds", &f, &e), 0);
    ck_assert_int_eq(nwarn_seen, 0);
    ck_assert_int_eq(f->nmeshes, 1);
    ck_assert_int_eq(f->meshes[0].faces[0].material, 0);
    ck_assert_uint_eq(f->meshes[0].faces[0].smoothing, 1);
    p = tds_pose_new(f);
    tds_eval(f, 5, p);
    /* position keys 0 and 10 with half-chord tangents: x(5) = 5 */
    ck_assert_double_gt(p->object[0].m[0][3], 4.999999);
    ck_assert_double_lt(p->object[0].m[0][3], 5.000001);
    tds_pose_free(p);
    tds_free(f);
    ut_free(&b);
}
END_TEST

START_TEST(face_index_out_of_range)
{
    ut_buf b;
    static const unsigned char face[] = {0, 0, 1, 0, 2, 0, 7, 0};
    size_t at;
    ut_small_scene(&b);
    at = find(&b, face, sizeof face, 0);
    b.d[at + 4] = 3; /* the mesh has vertices 0..2 */
    expect_error(b.d, b.n, "uses vertex 3");
    ut_free(&b);
}
END_TEST

START_TEST(non_finite_and_huge_coordinates)
{
    ut_buf b;
    static const unsigned char one[] = {0x00, 0x00, 0x80, 0x3F}; /* 1.0f */
    size_t at;
    ut_small_scene(&b);
    at = find(&b, one, 4, 0);
    memcpy(b.d + at, (const unsigned char[]){0x00, 0x00, 0xC0, 0x7F}, 4); /* NaN */
    expect_error(b.d, b.n, "not a finite number");
    memcpy(b.d + at, (const unsigned char[]){0x00, 0x00, 0x80, 0x7F}, 4); /* +inf */
    expect_error(b.d, b.n, "not a finite number");
    memcpy(b.d + at, (const unsigned char[]){0xCA, 0xF2, 0x49, 0x71}, 4); /* 1e30 */
    expect_error(b.d, b.n, "out of range");
    ut_free(&b);
}
END_TEST

START_TEST(counts_beyond_the_data)
{
    ut_buf b;
    static const unsigned char vhdr[] = {0x10, 0x41};
    static const unsigned char fhdr[] = {0x20, 0x41};
    static const unsigned char keys[] = {0x02, 0, 0, 0, 0, 0, 0, 0}; /* 2 keys, frame 0 */
    size_t at;
    ut_small_scene(&b);
    at = find(&b, vhdr, 2, 0);
    b.d[at + 6] = 0xFF;
    b.d[at + 7] = 0xFF; /* 65535 vertices in 36 bytes */
    expect_error(b.d, b.n, "vertex list runs past the end");
    ut_free(&b);
    ut_small_scene(&b);
    at = find(&b, fhdr, 2, 0);
    b.d[at + 6] = 0xFF;
    b.d[at + 7] = 0xFF;
    expect_error(b.d, b.n, "face list runs past the end");
    ut_free(&b);
    ut_small_scene(&b);
    at = find(&b, keys, sizeof keys, 0);
    put32(b.d, at, 0xFFFFFFF0u); /* would need 80 GB of keys */
    expect_error(b.d, b.n, "claims 4294967280 keys");
    ut_free(&b);
}
END_TEST

START_TEST(nodes_that_loop)
{
    ut_buf b;
    tds_file *f;
    err_ctx e;
    static const unsigned char parent[] = {0xFF, 0xFF, 0x20, 0xB0}; /* parent, pos track */
    size_t at;
    /* a node that is its own parent: lib3ds loops forever on it */
    ut_small_scene(&b);
    at = find(&b, parent, sizeof parent, 0);
    b.d[at] = 0;
    b.d[at + 1] = 0;
    err_init(&e, on_warn, NULL);
    nwarn_seen = 0;
    ck_assert_int_eq(tds_load_mem(b.d, b.n, "t.3ds", &f, &e), 0);
    ck_assert_int_eq(nwarn_seen, 1);
    ck_assert_ptr_nonnull(strstr(last_warning, "own parent"));
    ck_assert_int_eq(f->nodes[0].parent, TDS_NONE);
    tds_free(f);
    ut_free(&b);
}
END_TEST

static void two_node_cycle(ut_buf *b)
{
    int i;
    memset(b, 0, sizeof *b);
    ut_open(b, TDS_M3DMAGIC);
    ut_open(b, TDS_KFDATA);
    for (i = 0; i < 2; i++) {
        ut_open(b, TDS_OBJECT_NODE_TAG);
        ut_open(b, TDS_NODE_ID);
        ut_u16(b, (unsigned)i);
        ut_close(b);
        ut_open(b, TDS_NODE_HDR);
        ut_str(b, "$$$DUMMY");
        ut_u16(b, 0);
        ut_u16(b, 0);
        ut_u16(b, (unsigned)(1 - i));
        ut_close(b);
        ut_close(b);
    }
    ut_close(b);
    ut_close(b);
}

START_TEST(parent_cycle_is_broken)
{
    ut_buf b;
    tds_file *f;
    tds_pose *p;
    err_ctx e;
    two_node_cycle(&b);
    err_init(&e, on_warn, NULL);
    nwarn_seen = 0;
    ck_assert_int_eq(tds_load_mem(b.d, b.n, "t.3ds", &f, &e), 0);
    ck_assert_int_eq(nwarn_seen, 1);
    ck_assert_ptr_nonnull(strstr(last_warning, "own ancestor"));
    p = tds_pose_new(f);
    tds_eval(f, 0, p);
    tds_pose_free(p);
    tds_free(f);
    ut_free(&b);
}
END_TEST

START_TEST(zero_length_and_empty)
{
    ut_buf b;
    static const unsigned char faces[] = {0x20, 0x41};
    size_t at;
    ck_assert_int_ne(try_load((const unsigned char *)"", 0, NULL, 0), 0);
    expect_error((const unsigned char *)"MMx", 3, "too few");
    expect_error((const unsigned char *)"\x3d\x3d\x06\0\0\0", 6, "not a 3DS file");
    ut_small_scene(&b);
    at = find(&b, faces, 2, 0);
    put32(b.d, at + 2, 0); /* zero-length: lib3ds hangs here */
    expect_error(b.d, b.n, "less than its header");
    ut_free(&b);
}
END_TEST

START_TEST(local_damage_warns)
{
    ut_buf b;
    tds_file *f;
    err_ctx e;
    static const unsigned char grp[] = {'R', 'e', 'd', 0, 1, 0};
    size_t at;
    /* a face group naming a material the file lacks */
    ut_small_scene(&b);
    at = find(&b, grp, sizeof grp, 0);
    b.d[at] = 'X';
    err_init(&e, on_warn, NULL);
    nwarn_seen = 0;
    ck_assert_int_eq(tds_load_mem(b.d, b.n, "t.3ds", &f, &e), 0);
    ck_assert_int_eq(nwarn_seen, 1);
    ck_assert_ptr_nonnull(strstr(last_warning, "'Xed'"));
    ck_assert_int_eq(f->meshes[0].faces[0].material, TDS_NONE);
    tds_free(f);
    ut_free(&b);
    /* an unknown chunk, twice: one warning, and the scene loads */
    memset(&b, 0, sizeof b);
    ut_open(&b, TDS_M3DMAGIC);
    ut_open(&b, TDS_MDATA);
    ut_open(&b, 0x9999);
    ut_u32(&b, 1);
    ut_close(&b);
    ut_open(&b, 0x9999);
    ut_close(&b);
    ut_close(&b);
    ut_close(&b);
    nwarn_seen = 0;
    ck_assert_int_eq(tds_load_mem(b.d, b.n, "t.3ds", &f, &e), 0);
    ck_assert_int_eq(nwarn_seen, 1);
    ck_assert_ptr_nonnull(strstr(last_warning, "unknown chunk 0x9999"));
    tds_free(f);
    ut_free(&b);
}
END_TEST

START_TEST(coincident_keys)
{
    ut_buf b;
    tds_file *f;
    err_ctx e;
    static const unsigned char k10[] = {10, 0, 0, 0, 0, 0};
    size_t at;
    double v[3];
    /* both position keys at frame 0: the later one, (10,0,0), is used */
    ut_small_scene(&b);
    at = find(&b, k10, sizeof k10, 0);
    b.d[at] = 0;
    err_init(&e, on_warn, NULL);
    nwarn_seen = 0;
    ck_assert_int_eq(tds_load_mem(b.d, b.n, "t.3ds", &f, &e), 0);
    ck_assert_int_eq(nwarn_seen, 1);
    ck_assert_uint_eq(f->nodes[0].pos.nkeys, 1);
    ck_assert(tds_track_eval(&f->nodes[0].pos, 3, v));
    ck_assert_double_eq(v[0], 10);
    tds_free(f);
    ut_free(&b);
}
END_TEST

/* One triangle mesh "Tri", `stray` stray bytes at the end of its object
 * chunk, and a keyframer with the segment first..last and a node whose
 * track (TDS_POS_TRACK_TAG or TDS_HIDE_TRACK_TAG) holds nkeys keys in
 * reverse order (frame nkeys-1 first; positions x = frame; every third
 * hide key with a tension, to be read past), then one more key at frame 7
 * (x = -1): two keys at one frame, the later read. */
static void keys_scene(ut_buf *b, int stray, uint16_t track, uint32_t nkeys, int32_t first,
                       int32_t last)
{
    uint32_t i;
    int k;
    memset(b, 0, sizeof *b);
    ut_open(b, TDS_M3DMAGIC);
    ut_open(b, TDS_MDATA);
    ut_open(b, TDS_NAMED_OBJECT);
    ut_str(b, "Tri");
    ut_triangle(b, NULL);
    for (k = 0; k < stray; k++)
        ut_u8(b, 0);
    ut_close(b);
    ut_close(b);
    ut_open(b, TDS_KFDATA);
    ut_open(b, TDS_KFSEG);
    ut_u32(b, (uint32_t)first);
    ut_u32(b, (uint32_t)last);
    ut_close(b);
    ut_open(b, TDS_OBJECT_NODE_TAG);
    ut_node_header(b, "Tri");
    ut_open(b, track);
    ut_u16(b, 0);
    ut_u32(b, 0);
    ut_u32(b, 0);
    ut_u32(b, nkeys + 1);
    for (i = 0; i <= nkeys; i++) {
        uint32_t f = i < nkeys ? nkeys - 1 - i : 7;
        if (track == TDS_POS_TRACK_TAG) {
            ut_x_key(b, f, i < nkeys ? (float)f : -1.0f);
            continue;
        }
        ut_u32(b, f);
        ut_u16(b, i % 3 == 0 ? TDS_KEY_TENS : 0);
        if (i % 3 == 0)
            ut_f32(b, 0.5f);
    }
    ut_close(b);
    ut_close(b);
    ut_close(b);
    ut_close(b);
}

static void faults_scene(ut_buf *b, int stray, uint32_t nkeys, int32_t first, int32_t last)
{
    keys_scene(b, stray, TDS_POS_TRACK_TAG, nkeys, first, last);
}

/* issue 15: 100k keys in reverse order were sorted by insertion, 30 s;
 * a stable sort keeps "the later key read wins" at equal frames */
START_TEST(many_keys_sort_fast)
{
    ut_buf b;
    tds_file *f;
    err_ctx e;
    const tds_track *t;
    uint32_t i, n = 100000;
    clock_t c0;
    double secs;
    faults_scene(&b, 0, n, 0, 100);
    err_init(&e, on_warn, NULL);
    nwarn_seen = 0;
    c0 = clock();
    ck_assert_msg(tds_load_mem(b.d, b.n, "t.3ds", &f, &e) == 0, "%s", e.msg);
    secs = (double)(clock() - c0) / CLOCKS_PER_SEC;
    printf("100000 keys in reverse order: loaded in %.3f s of CPU\n", secs);
    ck_assert_msg(secs < 1.0, "100k reversed keys took %.2f s", secs);
    ck_assert_int_eq(nwarn_seen, 1); /* the two keys at frame 7 */
    t = &f->nodes[0].pos;
    ck_assert_uint_eq(t->nkeys, n);
    for (i = 0; i < n; i++) {
        ck_assert_double_eq(t->keys[i].frame, (double)i);
        ck_assert_double_eq(t->keys[i].v[0], i == 7 ? -1.0 : (double)i);
    }
    tds_free(f);
    ut_free(&b);
}
END_TEST

/* keys in an order that needs every cycle length, many to a frame: after
 * the sort, of each frame's keys the one read last is used (x = its place
 * in the file), as a stable sort and "the later wins" give */
START_TEST(keys_sorted_stably)
{
    ut_buf b;
    tds_file *f;
    err_ctx e;
    const tds_track *t;
    uint32_t i, n = 5000, frames = 997;
    memset(&b, 0, sizeof b);
    ut_open(&b, TDS_M3DMAGIC);
    ut_open(&b, TDS_MDATA);
    ut_open(&b, TDS_NAMED_OBJECT);
    ut_str(&b, "Tri");
    ut_triangle(&b, NULL);
    ut_close(&b);
    ut_close(&b);
    ut_open(&b, TDS_KFDATA);
    ut_open(&b, TDS_OBJECT_NODE_TAG);
    ut_node_header(&b, "Tri");
    ut_open(&b, TDS_POS_TRACK_TAG);
    ut_u16(&b, 0);
    ut_u32(&b, 0);
    ut_u32(&b, 0);
    ut_u32(&b, n);
    for (i = 0; i < n; i++)
        ut_x_key(&b, (i * 7919u) % frames, (float)i);
    ut_close(&b);
    ut_close(&b);
    ut_close(&b);
    ut_close(&b);
    err_init(&e, NULL, NULL);
    ck_assert_msg(tds_load_mem(b.d, b.n, "t.3ds", &f, &e) == 0, "%s", e.msg);
    t = &f->nodes[0].pos;
    ck_assert_uint_eq(t->nkeys, frames);
    for (i = 0; i < frames; i++) {
        uint32_t j, last = 0;
        for (j = 0; j < n; j++)
            if ((j * 7919u) % frames == i)
                last = j;
        ck_assert_double_eq(t->keys[i].frame, (double)i);
        ck_assert_msg(t->keys[i].v[0] == (double)last, "frame %u: key %g used, not %u", i,
                      t->keys[i].v[0], last);
    }
    tds_free(f);
    ut_free(&b);
}
END_TEST

/* issue 22: a hide key is its frame alone (4 bytes; a tds_key was 176,
 * 1.1 GB for 3 million hide keys): 100k keys in reverse order, spline
 * parameters read past, sorted, the two at frame 7 made one, and the
 * state toggling at each */
START_TEST(hide_keys_are_frames)
{
    ut_buf b;
    tds_file *f;
    err_ctx e;
    const tds_track *t;
    uint32_t i, n = 100000;
    keys_scene(&b, 0, TDS_HIDE_TRACK_TAG, n, 0, 100);
    err_init(&e, on_warn, NULL);
    nwarn_seen = 0;
    ck_assert_msg(tds_load_mem(b.d, b.n, "t.3ds", &f, &e) == 0, "%s", e.msg);
    ck_assert_int_eq(nwarn_seen, 1);
    ck_assert_msg(strstr(last_warning, "two keys at frame 7"), "%s", last_warning);
    t = &f->nodes[0].hide;
    ck_assert_ptr_null(t->keys);
    ck_assert_uint_eq(t->nkeys, n);
    for (i = 0; i < n; i++)
        ck_assert_int_eq(t->frames[i], (int32_t)i);
    ck_assert_int_eq(tds_track_eval_bool(t, -1), 0);
    ck_assert_int_eq(tds_track_eval_bool(t, 0), 1);
    ck_assert_int_eq(tds_track_eval_bool(t, 1.5), 0);
    ck_assert_int_eq(tds_track_eval_bool(t, 7), 0);
    ck_assert_int_eq(tds_track_eval_bool(t, 1e9), 0);
    tds_free(f);
    ut_free(&b);
}
END_TEST

/* issue 15: the object chunk is walked twice (the hidden flag first): its
 * stray bytes are one warning, not two */
START_TEST(stray_bytes_warned_once)
{
    ut_buf b;
    tds_file *f;
    err_ctx e;
    faults_scene(&b, 3, 1, 0, 0);
    err_init(&e, on_warn, NULL);
    nwarn_seen = 0;
    ck_assert_msg(tds_load_mem(b.d, b.n, "t.3ds", &f, &e) == 0, "%s", e.msg);
    ck_assert_msg(nwarn_seen == 1 && strstr(last_warning, "3 stray bytes"), "%d: %s", nwarn_seen,
                  last_warning);
    tds_free(f);
    ut_free(&b);
}
END_TEST

/* the segment may be any pair of ints: INT_MIN..INT_MAX is read as such */
START_TEST(segment_at_int_limits)
{
    ut_buf b;
    tds_file *f;
    err_ctx e;
    int a, z;
    faults_scene(&b, 0, 2, INT_MIN, INT_MAX);
    err_init(&e, NULL, NULL);
    ck_assert_msg(tds_load_mem(b.d, b.n, "t.3ds", &f, &e) == 0, "%s", e.msg);
    tds_frames(f, &a, &z);
    ck_assert_int_eq(a, INT_MIN);
    ck_assert_int_eq(z, INT_MAX);
    tds_free(f);
    ut_free(&b);
}
END_TEST

/* a finding's message names its file */
static void failed_naming(const err_ctx *e, const char *path)
{
    ck_assert_msg(e->failed && !strncmp(e->msg, path, strlen(path)) &&
                      e->msg[strlen(path)] == ':',
                  "%s: message without the file: '%s'", path, e->msg);
}

/* a photon map read from a file is the kd-tree the searches rely on, and
 * its estimates are finite, beside its photons and far from them */
static void check_photon_map(const pm_map *m)
{
    size_t i, c;
    int kernel, q, k;
    for (q = 0; m->n && q < 2; q++) {
        double x[3], nrm[3], E[3];
        pm_found f[8];
        for (k = 0; k < 3; k++)
            x[k] = q ? m->lo[k] - ((double)m->hi[k] - m->lo[k]) - 1 : m->ph[1].pos[k];
        pm_normal(m, &m->ph[1], nrm);
        for (kernel = PM_KERNEL_SIMPLE; kernel <= PM_KERNEL_EPANECHNIKOV; kernel++) {
            pm_irradiance(m, x, nrm, PHOTON_NORMAL_COS, 8, 1e300, kernel, f, E, NULL);
            for (k = 0; k < 3; k++)
                ck_assert_msg(isfinite(E[k]) && E[k] >= 0, "kernel %d: E %g", kernel, E[k]);
        }
    }
    for (i = 2; i <= m->n; i++)
        for (c = i; c > 1; c /= 2) {
            int ax = m->axis[c / 2];
            if (c % 2 == 0)
                ck_assert_float_le(m->ph[i].pos[ax], m->ph[c / 2].pos[ax]);
            else
                ck_assert_float_ge(m->ph[i].pos[ax], m->ph[c / 2].pos[ax]);
        }
}

/* one input the fuzzers found, by its extension (tests/fuzz/crashes/,
 * doc/fuzzing.md): it loads, with sane data, or fails naming the file */
static void load_finding(const char *path)
{
    const char *ext = strrchr(path, '.');
    err_ctx e;
    err_init(&e, NULL, NULL);
    ck_assert_ptr_nonnull(ext);
    if (!strcmp(ext, ".3ds")) {
        size_t len;
        unsigned char *data = ut_read(path, &len);
        ck_assert_ptr_nonnull(data);
        try_load(data, len, NULL, 0);
        free(data);
    } else if (!strcmp(ext, ".cfg")) {
        cfg_options o;
        cfg_defaults(&o);
        if (cfg_load(&o, path, 1, &e))
            failed_naming(&e, path);
    } else if (!strcmp(ext, ".3de")) {
        tde_file *f;
        if (tde_load(path, &f, &e))
            failed_naming(&e, path);
        tde_free(f);
    } else if (!strcmp(ext, ".phm")) {
        static const int modes[2] = {RM_MONTE_CARLO_FAST, RM_MONTE_CARLO};
        unsigned char head[PHOTON_HEADER];
        uint64_t digest = 0;
        FILE *fp = fopen(path, "rb");
        size_t got = fp ? fread(head, 1, sizeof head, fp) : 0;
        int i;
        if (fp)
            fclose(fp);
        photon_file_digest(head, got, &digest); /* the file's own: what follows is read */
        for (i = 0; i < 2; i++) {
            photon_maps maps;
            err_init(&e, NULL, NULL);
            if (photon_load(path, &maps, 0, modes[i], digest, &e)) {
                failed_naming(&e, path);
                continue;
            }
            ck_assert_msg(maps.emitted_global >= 0 && maps.emitted_caustic >= 0,
                          "%s: emitted %ld and %ld", path, maps.emitted_global,
                          maps.emitted_caustic);
            check_photon_map(&maps.global);
            check_photon_map(&maps.caustic);
            check_photon_map(&maps.irradiance);
            photon_release(&maps);
        }
    } else {
        /* images: as a texture, and .hdr/.exr also as a frame */
        tex_image t;
        size_t i;
        if (LOAD_TEXTURE(path, &t, &e)) {
            failed_naming(&e, path);
        } else {
            for (i = 0; t.hdr && i < (size_t)t.w * t.h * 3; i++)
                ck_assert_msg(isfinite(t.hdr[i]) && t.hdr[i] >= 0, "%s: texel %zu is %g", path,
                              i / 3, t.hdr[i]);
            tex_free(&t);
        }
        if (!strcmp(ext, ".hdr") || !strcmp(ext, ".exr")) {
            img_rgb im;
            img_meta m;
            err_init(&e, NULL, NULL);
            if ((!strcmp(ext, ".hdr") ? img_read_hdr : img_read_exr)(path, &im, &e))
                failed_naming(&e, path);
            img_free(&im);
            err_init(&e, NULL, NULL);
            if (img_read_meta(path, &m, &e))
                failed_naming(&e, path);
        }
    }
}

/* inputs the fuzzers found (tests/fuzz/crashes/, named by their format;
 * see doc/fuzzing.md): each must load or fail cleanly, within the time
 * limit */
START_TEST(fuzzer_findings)
{
    DIR *d = opendir("tests/fuzz/crashes");
    struct dirent *de;
    int n = 0;
    ck_assert_ptr_nonnull(d);
    while ((de = readdir(d)) != NULL) {
        static const char *const formats[] = {".3ds", ".cfg", ".3de", ".jpg", ".png",
                                              ".bmp", ".tga", ".hdr", ".exr", ".phm"};
        const char *ext = strrchr(de->d_name, '.');
        char path[1024];
        size_t k;
        for (k = 0; ext && k < sizeof formats / sizeof formats[0]; k++)
            if (!strcmp(ext, formats[k]))
                break;
        if (!ext || k == sizeof formats / sizeof formats[0])
            continue; /* the generators (.py) */
        snprintf(path, sizeof path, "tests/fuzz/crashes/%s", de->d_name);
        load_finding(path);
        n++;
    }
    closedir(d);
    ck_assert_int_ge(n, 1);
}
END_TEST

START_TEST(hostile_sizes_cost_bounded_time)
{
    /* a fan of 3000 faces around one vertex: the smooth normals there would
     * cost O(k^2); the vertex is shaded flat and counted instead */
    tds_mesh m;
    tds_face *faces = calloc(3000, sizeof *faces);
    float(*v)[3] = calloc(3002, sizeof *v);
    mx_vec3 *out = malloc(sizeof *out * 9000);
    int i;
    memset(&m, 0, sizeof m);
    for (i = 0; i < 3001; i++) {
        v[i + 1][0] = (float)cos(i * 0.002);
        v[i + 1][1] = (float)sin(i * 0.002);
        v[i + 1][2] = (float)(0.001 * i);
    }
    for (i = 0; i < 3000; i++) {
        faces[i].v[0] = 0;
        faces[i].v[1] = (uint32_t)i + 1;
        faces[i].v[2] = (uint32_t)i + 2;
        faces[i].smoothing = 1;
    }
    m.nverts = 3002;
    m.nfaces = 3000;
    m.verts = v;
    m.faces = faces;
    ck_assert_int_eq(tds_mesh_normals(&m, out), 1);
    for (i = 0; i < 9000; i++)
        ck_assert(isfinite(out[i].x) && isfinite(out[i].y) && isfinite(out[i].z));
    free(faces);
    free(v);
    free(out);
}
END_TEST

/* a frame's warning has a kind, its text without digits: the first of a
 * kind is passed on, the rest counted (with the frames they name); sixty
 * of one kind no longer hide a later one of another (ERR_WARN_SHOWN
 * counts what was passed on); warnings not about a frame (a file's
 * places) are each passed on */
START_TEST(warning_kinds_once)
{
    err_ctx e;
    int i;
    err_init(&e, on_warn, NULL);
    nwarn_seen = 0;
    for (i = 0; i < 60; i++)
        err_warn(&e, "frame %d: the map holds %d of its 500 photons", i, 3 * i);
    ck_assert_int_eq(nwarn_seen, 1);
    err_warn(&e, "texture 'wood.png' not found");
    ck_assert_msg(nwarn_seen == 2 && strstr(last_warning, "wood.png"), "%d: %s", nwarn_seen,
                  last_warning);
    err_warn(&e, "frame 59: the map holds 1 of its 500 photons");
    ck_assert_int_eq(nwarn_seen, 2);
    ck_assert_int_eq(e.nwarn, 62);
    ck_assert_int_eq(e.nkinds, 1);
    ck_assert_int_eq(e.kinds[0].count, 61);
    ck_assert_int_eq(e.kinds[0].frames, 60);
    ck_assert_str_eq(e.kinds[0].head, "frame 0: the map holds 0 of its 500 photons");
    /* past ERR_WARN_SHOWN kinds: one line saying so, then only counts */
    for (i = 0; i < ERR_WARN_SHOWN + 10; i++)
        err_warn(&e, "mesh '%c%c' has no faces", 'a' + i % 26, 'a' + i / 26);
    ck_assert_int_eq(nwarn_seen, ERR_WARN_SHOWN + 1);
    ck_assert_str_eq(last_warning, "further warnings are not shown");
}
END_TEST

Suite *suite_corrupt(void)
{
    Suite *s = suite_create("corrupt");
    TCase *t = tcase_create("real");
    TCase *h = tcase_create("hand");
    tcase_set_timeout(h, 60);
    tcase_set_timeout(t, 600);
    tcase_add_test(t, truncations_fail_cleanly);
    tcase_add_test(t, flipped_bytes_do_not_crash);
    tcase_add_test(t, bad_chunk_lengths);
    tcase_add_test(h, small_scene_loads);
    tcase_add_test(h, face_index_out_of_range);
    tcase_add_test(h, non_finite_and_huge_coordinates);
    tcase_add_test(h, counts_beyond_the_data);
    tcase_add_test(h, nodes_that_loop);
    tcase_add_test(h, parent_cycle_is_broken);
    tcase_add_test(h, zero_length_and_empty);
    tcase_add_test(h, local_damage_warns);
    tcase_add_test(h, coincident_keys);
    tcase_add_test(h, fuzzer_findings);
    tcase_add_test(h, many_keys_sort_fast);
    tcase_add_test(h, keys_sorted_stably);
    tcase_add_test(h, hide_keys_are_frames);
    tcase_add_test(h, stray_bytes_warned_once);
    tcase_add_test(h, warning_kinds_once);
    tcase_add_test(h, segment_at_int_limits);
    tcase_add_test(h, hostile_sizes_cost_bounded_time);
    suite_add_tcase(s, t);
    suite_add_tcase(s, h);
    return s;
}
