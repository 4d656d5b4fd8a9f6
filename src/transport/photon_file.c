/* Photon map files (photon.h: the format; --save-photons, --load-photons). */
#include "photon.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fio.h"

static void put_u32(unsigned char *b, uint32_t v)
{
    b[0] = v & 255;
    b[1] = (v >> 8) & 255;
    b[2] = (v >> 16) & 255;
    b[3] = (v >> 24) & 255;
}

static uint32_t get_u32(const unsigned char *b)
{
    return (uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) |
           ((uint32_t)b[3] << 24);
}

static void put_f32(unsigned char *b, float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    put_u32(b, u);
}

static float get_f32(const unsigned char *b)
{
    uint32_t u = get_u32(b);
    float f;
    memcpy(&f, &u, 4);
    return f;
}

static int write_map(FILE *fp, const pm_map *m, uint32_t kind, long emitted)
{
    unsigned char h[20], rec[28];
    size_t i;
    put_u32(h, kind);
    put_u32(h + 4, (uint32_t)(m->n & 0xFFFFFFFFu));
    put_u32(h + 8, (uint32_t)((uint64_t)m->n >> 32));
    put_u32(h + 12, (uint32_t)((uint64_t)emitted & 0xFFFFFFFFu));
    put_u32(h + 16, (uint32_t)((uint64_t)emitted >> 32));
    if (fwrite(h, 1, 20, fp) != 20)
        return -1;
    for (i = 1; i <= m->n; i++) {
        const pm_photon *p = &m->ph[i];
        int c;
        for (c = 0; c < 3; c++) {
            put_f32(rec + 4 * c, p->pos[c]);
            put_f32(rec + 12 + 4 * c, p->power[c]);
        }
        rec[24] = p->theta;
        rec[25] = p->phi;
        rec[26] = p->ntheta;
        rec[27] = p->nphi;
        if (fwrite(rec, 1, 28, fp) != 28)
            return -1;
    }
    if (m->n && fwrite(m->axis + 1, 1, m->n, fp) != m->n)
        return -1;
    return 0;
}

int photon_save(const char *path, const photon_maps *maps, int frame, int mode, uint64_t digest,
                err_ctx *e)
{
    char tmp[4200];
    unsigned char h[PHOTON_HEADER];
    FILE *fp;
    const char *slash = strrchr(path, '/');
    int bad;
    snprintf(tmp, sizeof tmp, "%.*s.%s.tmp%ld", slash ? (int)(slash - path + 1) : 0, path,
             slash ? slash + 1 : path, (long)getpid());
    fp = fopen(tmp, "wb");
    if (!fp)
        return err_set(e, "%s: cannot write: %s", path, strerror(errno));
    memcpy(h, "R3DSPHM1", 8);
    put_u32(h + 8, PHOTON_FILE_VERSION);
    put_u32(h + 12, (uint32_t)frame);
    put_u32(h + 16, (uint32_t)mode);
    put_u32(h + 20, 3);
    put_u32(h + 24, (uint32_t)(digest & 0xFFFFFFFFu));
    put_u32(h + 28, (uint32_t)(digest >> 32));
    bad = fwrite(h, 1, PHOTON_HEADER, fp) != PHOTON_HEADER ||
          write_map(fp, &maps->global, 0, maps->emitted_global) ||
          write_map(fp, &maps->caustic, 1, maps->emitted_caustic) ||
          write_map(fp, &maps->irradiance, 2, 0);
    if (fclose(fp) || bad || rename(tmp, path)) {
        remove(tmp);
        return err_set(e, "%s: cannot write: %s", path, strerror(errno ? errno : EIO));
    }
    return 0;
}

/* A photon of node p's subtree outside the cell lo..hi that its ancestors'
 * splits leave it (lo_by, hi_by: the ancestors that set each bound), or 0,
 * *parent getting the ancestor whose split it crosses: the heap is the
 * kd-tree pm_locate searches, and a photon moved by damage across a split
 * would be missed by the searches it belongs to without a word.  Each node
 * once, depth first: a million photons load in 0.055 s against 0.047 s
 * unchecked (the best of 30 loads; walking every photon's ancestors took
 * 2.4x the unchecked time). */
static size_t misplaced(const pm_map *m, size_t p, const float lo[3], const float hi[3],
                        const size_t lo_by[3], const size_t hi_by[3], size_t *parent)
{
    const float *x = m->ph[p].pos;
    float l2[3], h2[3];
    size_t lb2[3], hb2[3], bad;
    int k, ax = m->axis[p];
    for (k = 0; k < 3; k++)
        if (x[k] < lo[k] || x[k] > hi[k]) {
            *parent = x[k] < lo[k] ? lo_by[k] : hi_by[k];
            return p;
        }
    for (k = 0; k < 3; k++) {
        l2[k] = lo[k];
        h2[k] = hi[k];
        lb2[k] = lo_by[k];
        hb2[k] = hi_by[k];
    }
    h2[ax] = l2[ax] = x[ax];
    hb2[ax] = lb2[ax] = p;
    if (2 * p <= m->n && (bad = misplaced(m, 2 * p, lo, h2, lo_by, hb2, parent)) != 0)
        return bad;
    if (2 * p + 1 <= m->n && (bad = misplaced(m, 2 * p + 1, l2, hi, lb2, hi_by, parent)) != 0)
        return bad;
    return 0;
}

static int read_map(const unsigned char *d, size_t size, size_t *pos, pm_map *m, uint32_t want,
                    long *emitted, const char *path, err_ctx *e)
{
    static const float everywhere[2][3] = {{-HUGE_VALF, -HUGE_VALF, -HUGE_VALF},
                                           {HUGE_VALF, HUGE_VALF, HUGE_VALF}};
    static const size_t none[3] = {0, 0, 0};
    uint64_t n;
    size_t i, up, rec, at = *pos;
    if (size - at < 20)
        return err_set(e, "%s: byte %zu: the file ends inside a map header", path, at);
    if (get_u32(d + at) != want)
        return err_set(e, "%s: byte %zu: map of kind %u where kind %u belongs", path, at,
                       get_u32(d + at), want);
    n = get_u32(d + at + 4) | ((uint64_t)get_u32(d + at + 8) << 32);
    if (emitted) {
        uint64_t u = get_u32(d + at + 12) | ((uint64_t)get_u32(d + at + 16) << 32);
        /* a count no run emits (it counts in a long): damage, which would
         * be reported as a negative count */
        if (u > LONG_MAX)
            return err_set(e, "%s: byte %zu: the map claims %llu photons emitted", path, at + 12,
                           (unsigned long long)u);
        *emitted = (long)u;
    }
    at += 20;
    if (n > (size - at) / 29)
        return err_set(e,
                       "%s: byte %zu: the map claims %llu photons but the file holds at most "
                       "%zu",
                       path, at - 20, (unsigned long long)n, (size - at) / 29);
    pm_init(m);
    m->ph = malloc(sizeof *m->ph * ((size_t)n + 1));
    m->axis = malloc((size_t)n + 1);
    if (!m->ph || !m->axis)
        return err_set(e, "%s: out of memory", path);
    m->n = (size_t)n;
    m->cap = (size_t)n + 1;
    rec = at;
    for (i = 1; i <= m->n; i++, at += 28) {
        pm_photon *p = &m->ph[i];
        int c;
        for (c = 0; c < 3; c++) {
            p->pos[c] = get_f32(d + at + 4 * c);
            p->power[c] = get_f32(d + at + 12 + 4 * c);
            if (!isfinite(p->pos[c]) || !isfinite(p->power[c]))
                return err_set(e, "%s: byte %zu: photon %zu is not finite", path, at, i);
            /* a power no tracing stores: damage, which would give negative
             * or overflowing pixels */
            if (!(p->power[c] >= 0) || p->power[c] > PHOTON_POWER_MAX)
                return err_set(e,
                               "%s: byte %zu: photon %zu has the power %g (W), outside 0 "
                               "to %g",
                               path, at + 12 + 4 * (size_t)c, i, p->power[c], PHOTON_POWER_MAX);
            if (p->pos[c] < m->lo[c])
                m->lo[c] = p->pos[c];
            if (p->pos[c] > m->hi[c])
                m->hi[c] = p->pos[c];
        }
        p->theta = d[at + 24];
        p->phi = d[at + 25];
        p->ntheta = d[at + 26];
        p->nphi = d[at + 27];
    }
    for (i = 1; i <= m->n; i++, at++) {
        if (d[at] > 2)
            return err_set(e, "%s: byte %zu: splitting axis %u", path, at, d[at]);
        m->axis[i] = d[at];
    }
    if (m->n && (i = misplaced(m, 1, everywhere[0], everywhere[1], none, none, &up)) != 0)
        return err_set(e,
                       "%s: byte %zu: photon %zu lies on the wrong side of photon %zu's split "
                       "(the map's kd-tree is damaged)",
                       path, rec + 28 * (i - 1), i, up);
    m->balanced = 1;
    *pos = at;
    return 0;
}

int photon_file_digest(const unsigned char *d, size_t size, uint64_t *digest)
{
    if (size < PHOTON_HEADER || memcmp(d, "R3DSPHM1", 8) || get_u32(d + 8) != PHOTON_FILE_VERSION)
        return -1;
    *digest = get_u32(d + 24) | ((uint64_t)get_u32(d + 28) << 32);
    return 0;
}

int photon_load(const char *path, photon_maps *maps, int frame, int mode, uint64_t digest,
                err_ctx *e)
{
    unsigned char *d;
    size_t size, pos = PHOTON_HEADER;
    uint64_t had;
    memset(maps, 0, sizeof *maps);
    pm_init(&maps->global);
    pm_init(&maps->caustic);
    pm_init(&maps->irradiance);
    if (fio_read(path, 0, &d, &size, e))
        return -1;
    if (size >= 12 && !memcmp(d, "R3DSPHM1", 8) && get_u32(d + 8) < PHOTON_FILE_VERSION) {
        err_record(e,
                   "%s: byte 8: photon file version %u, written by an earlier r without the "
                   "settings it was traced with; trace the maps again (--photons-only)",
                   path, get_u32(d + 8));
        goto fail;
    }
    if (photon_file_digest(d, size, &had) || get_u32(d + 20) != 3) {
        err_record(e, "%s: byte 0: not a photon map file of this renderer (version %d)", path,
                   PHOTON_FILE_VERSION);
        goto fail;
    }
    if (get_u32(d + 16) != (uint32_t)mode) {
        err_record(e, "%s: byte 16: the maps were traced for %s %s, not %s", path, CFG_MODE,
                   cfg_enum_name(CFG_MODE, (int)get_u32(d + 16)), cfg_enum_name(CFG_MODE, mode));
        goto fail;
    }
    if ((int32_t)get_u32(d + 12) != frame) {
        /* a file renamed or copied to another frame's name: its light is
         * another frame's, and the frame rendered from it would be wrong
         * without a word */
        err_record(e, "%s: byte 12: the maps were traced for frame %d, not %d", path,
                   (int)(int32_t)get_u32(d + 12), frame);
        goto fail;
    }
    if (had != digest) {
        /* another scene, other lights, other photon counts or another
         * seed: the frame would be lit by another render's light */
        err_record(e,
                   "%s: byte 24: the maps were traced with other settings (settings digest "
                   "%016llx, this run's %016llx: another scene, .3de, texture, seed or photon "
                   "option); trace them again (--photons-only) or render with the settings "
                   "that traced them",
                   path, (unsigned long long)had, (unsigned long long)digest);
        goto fail;
    }
    if (read_map(d, size, &pos, &maps->global, 0, &maps->emitted_global, path, e) ||
        read_map(d, size, &pos, &maps->caustic, 1, &maps->emitted_caustic, path, e) ||
        read_map(d, size, &pos, &maps->irradiance, 2, NULL, path, e))
        goto fail;
    if (pos != size) {
        err_record(e, "%s: byte %zu: %zu bytes after the last map", path, pos, size - pos);
        goto fail;
    }
    free(d);
    maps->has_caustic = maps->caustic.n > 0;
    maps->has_irradiance = maps->irradiance.n > 0;
    return 0;
fail:
    free(d); /* photon_release frees what the maps hold (nothing yet, or what was read) */
    photon_release(maps);
    return -1;
}
