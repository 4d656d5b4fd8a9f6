/* img: image buffers, Radiance RGBE and OpenEXR files (img.h). */
#include "img.h"

#include "arr.h"
#include "fio.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>


/* ------------------------------------------------------------------ */
/* images */

int img_alloc(img_rgb *im, int w, int h)
{
    im->w = im->h = 0;
    im->px = NULL;
    if (w < 1 || h < 1 || w > IMG_MAX_DIM || h > IMG_MAX_DIM)
        return -1;
    im->px = calloc((size_t)w * (size_t)h * 3, sizeof *im->px);
    if (!im->px)
        return -1;
    im->w = w;
    im->h = h;
    return 0;
}

void img_free(img_rgb *im)
{
    free(im->px);
    im->px = NULL;
    im->w = im->h = 0;
}

int img_check_finite(img_rgb *im, void (*report)(void *user, int x, int y), void *user)
{
    int x, y, n = 0;
    for (y = 0; y < im->h; y++)
        for (x = 0; x < im->w; x++) {
            float *p = im->px + ((size_t)y * (size_t)im->w + (size_t)x) * 3;
            /* written so that NaN fails it: NaN compares false */
            if (isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2]) && p[0] >= 0 && p[1] >= 0 &&
                p[2] >= 0)
                continue;
            if (report)
                report(user, x, y);
            p[0] = p[1] = p[2] = 0;
            n++;
        }
    return n;
}

/* ------------------------------------------------------------------ */
/* RGBE (Ward, "Real pixels", Graphics Gems II, 1991; Radiance color.c) */

/* mantissa 255 with exponent 127, 255 * 2^119: the largest value the
 * format holds */
#define RGBE_MAX 0x1.fep126

static void rgbe_enc(const float *c, unsigned char out[4])
{
    double v[3], d;
    int i, ex;
    for (i = 0; i < 3; i++) {
        v[i] = c[i];
        if (!(v[i] > 0)) /* negative, zero and NaN */
            v[i] = 0;
        else if (v[i] > RGBE_MAX)
            v[i] = RGBE_MAX;
    }
    d = v[0] > v[1] ? v[0] : v[1];
    if (v[2] > d)
        d = v[2];
    if (d <= 1e-32) { /* Radiance's threshold: below it the pixel is black */
        out[0] = out[1] = out[2] = out[3] = 0;
        return;
    }
    /* Ward's setcolr: d * 2^-e is in [0.5, 1), so the largest mantissa is
     * in [128, 256); all are truncated, and decoding adds half a step */
    d = frexp(d, &ex) * 256.0 / d;
    for (i = 0; i < 3; i++) {
        double m = v[i] * d;
        out[i] = (unsigned char)(m >= 255.0 ? 255 : (int)m);
    }
    out[3] = (unsigned char)(ex + 128);
}

/* colr_color, (m + 0.5) 2^(e-136), with one change: a zero mantissa
 * decodes to 0, not half a step, so that black channels of coloured pixels
 * stay black.  With centred 0 the bucket's lower end m 2^(e-136), as
 * pfsinrgbe (rgbeio.cpp) computes it, exposure division included. */
static void rgbe_dec(const unsigned char *in, double exposure, int centred, float *c)
{
    int i;
    double f;
    if (in[3] == 0) {
        c[0] = c[1] = c[2] = 0;
        return;
    }
    f = ldexp(1.0, (int)in[3] - 136) / exposure;
    for (i = 0; i < 3; i++)
        c[i] = in[i] ? (float)((in[i] + (centred ? 0.5 : 0.0)) * f) : 0.0f;
}

/* New-style run-length encoding of one channel (n bytes, stride 4) as in
 * Radiance's fwritecolrs: runs of at least 4 equal bytes become
 * (128 + count, byte) with count <= 127, the rest literal blocks
 * (count <= 128, bytes).  Returns the bytes written to out. */
static size_t rle_channel(const unsigned char *v, int n, unsigned char *out)
{
    size_t o = 0;
    int j = 0;
    while (j < n) {
        int beg = j, cnt = 0;
        while (beg < n) {
            cnt = 1;
            while (cnt < 127 && beg + cnt < n && v[4 * (beg + cnt)] == v[4 * beg])
                cnt++;
            if (cnt >= 4)
                break;
            beg += cnt;
        }
        while (j < beg) {
            int k, lit = beg - j > 128 ? 128 : beg - j;
            out[o++] = (unsigned char)lit;
            for (k = 0; k < lit; k++)
                out[o++] = v[4 * (j + k)];
            j += lit;
        }
        if (beg < n) {
            out[o++] = (unsigned char)(128 + cnt);
            out[o++] = v[4 * beg];
            j = beg + cnt;
        }
    }
    return o;
}

/* ------------------------------------------------------------------ */
/* metadata */

static int meta_name(const char *k)
{
    size_t i, n = strlen(k);
    if (n == 0 || n > 31)
        return 0;
    for (i = 0; i < n; i++)
        if (!((k[i] >= 'A' && k[i] <= 'Z') || (k[i] >= 'a' && k[i] <= 'z') ||
              (k[i] >= '0' && k[i] <= '9') || k[i] == '_'))
            return 0;
    return 1;
}

void img_meta_set(img_meta *m, const char *key, const char *fmt, ...)
{
    va_list ap;
    int i;
    char *v;
    if (!meta_name(key))
        return;
    for (i = 0; i < m->n && strcmp(m->item[i].key, key); i++)
        ;
    if (i == IMG_META_MAX)
        return;
    snprintf(m->item[i].key, sizeof m->item[i].key, "%s", key);
    va_start(ap, fmt);
    vsnprintf(m->item[i].value, sizeof m->item[i].value, fmt, ap);
    va_end(ap);
    /* one header line each: nothing that would end it or confuse a reader */
    for (v = m->item[i].value; *v; v++)
        if ((unsigned char)*v < 32 || (unsigned char)*v > 126)
            *v = '?';
    if (i == m->n)
        m->n++;
}

const char *img_meta_get(const img_meta *m, const char *key)
{
    int i;
    for (i = 0; i < m->n; i++)
        if (!strcmp(m->item[i].key, key))
            return m->item[i].value;
    return NULL;
}

int img_write_hdr(const char *path, const img_rgb *im, err_ctx *e)
{
    return img_write_hdr_meta(path, im, NULL, e);
}

int img_write_hdr_meta(const char *path, const img_rgb *im, const img_meta *meta, err_ctx *e)
{
    fio_atomic af;
    unsigned char *row, *enc;
    int x, y, rle, bad = 0;
    size_t w;
    if (!im || !im->px || im->w < 1 || im->h < 1)
        return err_set(e, "%s: write: empty image", path);
    w = (size_t)im->w;
    rle = im->w >= 8 && im->w <= 32767; /* what the RLE header can say */
    row = malloc(w * 4);
    enc = malloc(w * 4 + 4 * (w / 128 + 2) + 4);
    if (!row || !enc) {
        free(row);
        free(enc);
        return err_set(e, "%s: write: out of memory", path);
    }
    if (fio_atomic_open(&af, path, e) != 0) {
        free(row);
        free(enc);
        return -1;
    }
    if (fprintf(af.fp, "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n") < 0)
        bad = 1;
    for (x = 0; meta && x < meta->n && !bad; x++)
        bad = fprintf(af.fp, "%s=%s\n", meta->item[x].key, meta->item[x].value) < 0;
    if (!bad && fprintf(af.fp, "\n-Y %d +X %d\n", im->h, im->w) < 0)
        bad = 1;
    for (y = 0; y < im->h && !bad; y++) {
        size_t n = 0;
        for (x = 0; x < im->w; x++)
            rgbe_enc(im->px + ((size_t)y * w + (size_t)x) * 3, row + 4 * (size_t)x);
        if (rle) {
            int ch;
            enc[n++] = 2;
            enc[n++] = 2;
            enc[n++] = (unsigned char)(im->w >> 8);
            enc[n++] = (unsigned char)(im->w & 255);
            for (ch = 0; ch < 4; ch++)
                n += rle_channel(row + ch, im->w, enc + n);
            bad = fwrite(enc, 1, n, af.fp) != n;
        } else {
            bad = fwrite(row, 4, w, af.fp) != w;
        }
    }
    free(row);
    free(enc);
    if (bad) {
        int err = errno;
        fio_atomic_abort(&af);
        return err_set(e, "%s: write: %s", path, strerror(err));
    }
    return fio_atomic_commit(&af, path, e);
}

/* ------------------------------------------------------------------ */
/* reading */

static int bad_at(err_ctx *e, const char *path, size_t off, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

static int bad_at(err_ctx *e, const char *path, size_t off, const char *fmt, ...)
{
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    return err_set(e, "%s: byte %lu: %s", path, (unsigned long)off, buf);
}

/* a decimal in [1, IMG_MAX_DIM], advancing *s; -1 if none */
static int parse_dim(const char **s)
{
    long v = 0;
    const char *p = *s;
    if (*p < '0' || *p > '9')
        return -1;
    while (*p >= '0' && *p <= '9') {
        v = v * 10 + (*p++ - '0');
        if (v > IMG_MAX_DIM)
            return -1;
    }
    *s = p;
    return v >= 1 ? (int)v : -1;
}

/* the header: returns the offset of the first scanline or -1 */
static long parse_header(const char *path, const unsigned char *d, size_t n, int *w, int *h,
                         double *exposure, err_ctx *e)
{
    size_t pos = 0, len;
    char line[256];
    const char *s;
    const unsigned char *nl;
    *exposure = 1;
    if (n < 2 || d[0] != '#' || d[1] != '?')
        return bad_at(e, path, 0, "not a Radiance picture (no '#?' at the start)");
    for (;;) {
        nl = memchr(d + pos, '\n', n - pos);
        if (!nl)
            return bad_at(e, path, pos, "header does not end (no blank line before the size)");
        len = (size_t)(nl - (d + pos));
        if (len == 0) {
            pos++;
            break;
        }
        if (len >= 7 && !memcmp(d + pos, "FORMAT=", 7)) {
            size_t l = len - 7;
            while (l > 0 && (d[pos + 7 + l - 1] == ' ' || d[pos + 7 + l - 1] == '\t' ||
                             d[pos + 7 + l - 1] == '\r'))
                l--;
            if (l != 15 || memcmp(d + pos + 7, "32-bit_rle_rgbe", 15))
                return bad_at(e, path, pos, "unsupported format '%.*s' (only 32-bit_rle_rgbe)",
                              (int)(l > 40 ? 40 : l), (const char *)d + pos + 7);
        } else if (len >= 9 && !memcmp(d + pos, "EXPOSURE=", 9)) {
            char *end;
            double v;
            size_t l = len - 9 < sizeof line - 1 ? len - 9 : sizeof line - 1;
            memcpy(line, d + pos + 9, l);
            line[l] = 0;
            v = strtod(line, &end);
            if (end == line || !(v > 0) || !isfinite(v))
                return bad_at(e, path, pos, "bad EXPOSURE value '%.40s'", line);
            *exposure *= v;
            if (!(*exposure > 1e-30 && *exposure < 1e30))
                return bad_at(e, path, pos, "EXPOSURE out of range");
        }
        pos += len + 1;
    }
    nl = memchr(d + pos, '\n', n - pos);
    if (!nl)
        return bad_at(e, path, pos, "missing image size line ('-Y H +X W')");
    len = (size_t)(nl - (d + pos));
    memcpy(line, d + pos, len < sizeof line ? len : sizeof line - 1);
    line[len < sizeof line ? len : sizeof line - 1] = 0;
    if (len > 0 && len < sizeof line && line[len - 1] == '\r')
        line[len - 1] = 0;
    s = line;
    if (strncmp(s, "-Y ", 3) == 0) {
        s += 3;
        while (*s == ' ')
            s++;
        *h = parse_dim(&s);
        while (*s == ' ')
            s++;
        if (*h > 0 && strncmp(s, "+X ", 3) == 0) {
            s += 3;
            while (*s == ' ')
                s++;
            *w = parse_dim(&s);
            while (*s == ' ')
                s++;
            if (*w > 0 && *s == 0 && len < sizeof line)
                return (long)(pos + len + 1);
        }
        return bad_at(e, path, pos,
                      "bad image size line '%.60s' (expected '-Y H +X W', 1 <= W, H <= %d)", line,
                      IMG_MAX_DIM);
    }
    if ((line[0] == '+' || line[0] == '-') && (line[1] == 'X' || line[1] == 'Y'))
        return bad_at(e, path, pos,
                      "orientation '%.60s' is not supported (only '-Y H +X W': rows from the "
                      "top, left to right)",
                      line);
    return bad_at(e, path, pos, "bad image size line '%.60s' (expected '-Y H +X W')", line);
}

/* the run-length encoded channels of scanline y (new-style: 2 2 len
 * and each channel by its runs) at d[*pos] into row; 0, or -1 with the
 * error said */
static int rle_line(const char *path, const unsigned char *d, size_t n, size_t *pos, int y, int w,
                    int h, unsigned char *row, err_ctx *e)
{
    int len = d[*pos + 2] << 8 | d[*pos + 3], ch, x;
    if (len != w) {
        bad_at(e, path, *pos, "scanline %d: its header says %d pixels, the width is %d", y, len,
               w);
        return -1;
    }
    *pos += 4;
    for (ch = 0; ch < 4; ch++) {
        x = 0;
        while (x < w) {
            size_t at = *pos;
            int code, cnt;
            if (*pos >= n)
                goto truncated;
            code = d[(*pos)++];
            if (code > 128) {
                cnt = code - 128;
                if (*pos >= n)
                    goto truncated;
                if (x + cnt > w) {
                    bad_at(e, path, at, "scanline %d: run of %d overflows the width %d", y, cnt,
                           w);
                    return -1;
                }
                while (cnt--)
                    row[4 * x++ + ch] = d[*pos];
                (*pos)++;
            } else {
                cnt = code;
                if (x + cnt > w) {
                    bad_at(e, path, at, "scanline %d: %d literal bytes overflow the width %d", y,
                           cnt, w);
                    return -1;
                }
                if (n - *pos < (size_t)cnt)
                    goto truncated;
                while (cnt--)
                    row[4 * x++ + ch] = d[(*pos)++];
            }
        }
    }
    return 0;
truncated:
    bad_at(e, path, n, "truncated in scanline %d of %d", y, h);
    return -1;
}

/* flat scanline y, with Radiance's old-style runs: (1,1,1,n) repeats the
 * previous pixel n times, consecutive ones n << 8, n << 16; 0, or -1 with
 * the error said */
static int flat_line(const char *path, const unsigned char *d, size_t n, size_t *pos, int y,
                     int w, int h, unsigned char *row, err_ctx *e)
{
    int shift = 0, x = 0;
    while (x < w) {
        if (n - *pos < 4) {
            bad_at(e, path, n, "truncated in scanline %d of %d", y, h);
            return -1;
        }
        if (d[*pos] == 1 && d[*pos + 1] == 1 && d[*pos + 2] == 1) {
            long cnt = (long)d[*pos + 3] << shift;
            if (x == 0) {
                bad_at(e, path, *pos, "scanline %d: run with no pixel before it", y);
                return -1;
            }
            if (shift > 16 || cnt > (long)(w - x)) {
                bad_at(e, path, *pos, "scanline %d: run of %ld overflows the width %d", y, cnt,
                       w);
                return -1;
            }
            for (; cnt > 0; cnt--, x++)
                memcpy(row + 4 * x, row + 4 * (x - 1), 4);
            shift += 8;
        } else {
            memcpy(row + 4 * x, d + *pos, 4);
            x++;
            shift = 0;
        }
        *pos += 4;
    }
    return 0;
}

static int read_hdr(const char *path, img_rgb *out, int centred, err_ctx *e)
{
    unsigned char *d, *row = NULL;
    size_t n, pos;
    long start;
    int w = 0, h = 0, x, y, pass;
    double exposure;
    out->w = out->h = 0;
    out->px = NULL;
    /* fio_read: a FIFO or device named as a frame or --reference fails
     * instead of blocking */
    if (fio_read(path, 0, &d, &n, e) != 0)
        return -1;
    start = parse_header(path, d, n, &w, &h, &exposure, e);
    if (start < 0)
        goto fail;
    pos = (size_t)start;
    /* every scanline takes 4 bytes at least, and no encoding packs more
     * than about 16 pixels per byte but old-style runs of runs: refuse
     * sizes the data cannot hold before allocating them */
    if ((double)h * 4 > (double)(n - pos) ||
        (double)w * (double)h > 64.0 * (double)(n - pos) + 4096.0) {
        bad_at(e, path, pos, "%d x %d pixels cannot be in the %lu bytes left (truncated?)", w, h,
               (unsigned long)(n - pos));
        goto fail;
    }
    row = malloc((size_t)w * 4);
    if (!row) {
        err_record(e, "%s: out of memory for %d x %d pixels", path, w, h);
        goto fail;
    }
    /* Two passes: every scanline is decoded into one row first, and only
     * a file whose scanlines are all there pays for its w x h pixels.  The
     * bound above lets 34 MB of run-length encoded lines claim 32767 x
     * 65536 pixels (25 GB of floats), of which one pass would fill 6 GB
     * before finding the data end. */
    for (pass = 0; pass < 2; pass++) {
        pos = (size_t)start;
        if (pass == 1 && img_alloc(out, w, h) != 0) {
            err_record(e, "%s: out of memory for %d x %d pixels", path, w, h);
            goto fail;
        }
        for (y = 0; y < h; y++) {
            int rle = w >= 8 && w <= 32767 && n - pos >= 4 && d[pos] == 2 && d[pos + 1] == 2 &&
                      !(d[pos + 2] & 0x80);
            if ((rle ? rle_line : flat_line)(path, d, n, &pos, y, w, h, row, e))
                goto fail;
            for (x = 0; pass == 1 && x < w; x++)
                rgbe_dec(row + 4 * x, exposure, centred, out->px + ((size_t)y * w + x) * 3);
        }
    }
    free(row);
    free(d);
    return 0;
fail:
    free(row);
    free(d);
    img_free(out);
    return -1;
}

int img_read_hdr(const char *path, img_rgb *out, err_ctx *e)
{
    return read_hdr(path, out, 1, e);
}

int img_read_hdr_floor(const char *path, img_rgb *out, err_ctx *e)
{
    return read_hdr(path, out, 0, e);
}

/* ------------------------------------------------------------------ */
/* OpenEXR, through its C API (OpenEXRCore).  Written to memory first
 * (the library seeks back to fill in the chunk offsets), then through the
 * same atomic temporary as every other frame. */

#include <openexr.h>

#define EXR_HALF_MAX 65504.0f /* the largest finite half */

typedef struct {
    unsigned char *data;
    size_t size, cap;
    int failed;
} exr_sink;

static int64_t sink_write(exr_const_context_t ctxt, void *user, const void *buf, uint64_t sz,
                          uint64_t offset, exr_stream_error_func_ptr_t error_cb)
{
    exr_sink *s = user;
    size_t end = (size_t)(offset + sz);
    (void)error_cb;
    (void)ctxt;
    if (end > s->cap) {
        /* zeroed: the library seeks back over gaps it fills later */
        size_t old = s->cap;
        unsigned char *p = arr_grow(s->data, end, &s->cap, 1, 4096);
        if (!p) {
            s->failed = 1;
            return -1;
        }
        memset(p + old, 0, s->cap - old);
        s->data = p;
    }
    memcpy(s->data + offset, buf, (size_t)sz);
    if (end > s->size)
        s->size = end;
    return (int64_t)sz;
}

static void exr_quiet(exr_const_context_t ctxt, exr_result_t code, const char *msg)
{
    (void)ctxt;
    (void)code;
    (void)msg; /* reported through the result code, with the file's name */
}

static int exr_fail(err_ctx *e, const char *path, const char *what, exr_result_t rv)
{
    return err_set(e, "%s: %s: %s", path, what, exr_get_default_error_message(rv));
}

int img_write_exr(const char *path, const img_rgb *im, err_ctx *e)
{
    return img_write_exr_meta(path, im, NULL, e);
}

/* im with meta's attributes encoded as OpenEXR into sink (memory); 0, or
 * -1 with e set (sink->data is the caller's to free either way) */
static int exr_encode(const char *path, const img_rgb *im, const img_meta *meta, exr_sink *sink,
                      err_ctx *e)
{
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    exr_context_t f = NULL;
    exr_encode_pipeline_t enc;
    exr_chunk_info_t ci;
    exr_result_t rv;
    int part, y, first = 1, c;
    int32_t lines;
    float *clamped;
    size_t i;
    memset(&enc, 0, sizeof enc);
    init.user_data = sink;
    init.write_fn = sink_write;
    init.error_handler_fn = exr_quiet;
    rv = exr_start_write(&f, path, EXR_WRITE_FILE_DIRECTLY, &init);
    if (rv != EXR_ERR_SUCCESS)
        return exr_fail(e, path, "write", rv);
    rv = exr_add_part(f, "rgb", EXR_STORAGE_SCANLINE, &part);
    if (!rv)
        rv = exr_initialize_required_attr_simple(f, part, im->w, im->h, EXR_COMPRESSION_ZIP);
    /* half floats: linear radiance, as the thesis' RGBE, in 16 bits per channel */
    if (!rv)
        rv = exr_add_channel(f, part, "R", EXR_PIXEL_HALF, EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
    if (!rv)
        rv = exr_add_channel(f, part, "G", EXR_PIXEL_HALF, EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
    if (!rv)
        rv = exr_add_channel(f, part, "B", EXR_PIXEL_HALF, EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
    if (!rv)
        rv = exr_set_version(f, part, 1);
    for (y = 0; !rv && meta && y < meta->n; y++)
        rv = exr_attr_set_string(f, part, meta->item[y].key, meta->item[y].value);
    if (!rv)
        rv = exr_write_header(f);
    if (!rv)
        rv = exr_get_scanlines_per_chunk(f, part, &lines);
    /* beyond half's largest value OpenEXR would store +Inf, which tone
     * mapping then draws black: clamped, as RGBE clamps to its range */
    clamped = malloc(sizeof *clamped * (size_t)im->w * im->h * 3);
    if (!clamped) {
        exr_finish(&f);
        return err_set(e, "%s: write: out of memory", path);
    }
    for (i = 0; i < (size_t)im->w * im->h * 3; i++)
        clamped[i] = im->px[i] > EXR_HALF_MAX ? EXR_HALF_MAX : im->px[i];
    for (y = 0; !rv && y < im->h; y += lines) {
        rv = exr_write_scanline_chunk_info(f, part, y, &ci);
        if (!rv)
            rv = first ? exr_encoding_initialize(f, part, &ci, &enc)
                       : exr_encoding_update(f, part, &ci, &enc);
        for (c = 0; !rv && c < enc.channel_count; c++) {
            /* the library sorts the channels by name: B, G, R */
            const char *n = enc.channels[c].channel_name;
            int k = n[0] == 'R' ? 0 : n[0] == 'G' ? 1 : 2;
            enc.channels[c].encode_from_ptr = (const uint8_t *)(clamped + (size_t)y * im->w * 3 +
                                                                k);
            enc.channels[c].user_pixel_stride = 3 * sizeof(float);
            enc.channels[c].user_line_stride = (int32_t)(3 * sizeof(float) * (size_t)im->w);
            enc.channels[c].user_data_type = EXR_PIXEL_FLOAT;
            enc.channels[c].user_bytes_per_element = sizeof(float);
        }
        if (!rv && first)
            rv = exr_encoding_choose_default_routines(f, part, &enc);
        first = 0;
        if (!rv)
            rv = exr_encoding_run(f, part, &enc);
    }
    if (!first)
        exr_encoding_destroy(f, &enc);
    free(clamped);
    if (rv != EXR_ERR_SUCCESS) {
        exr_finish(&f);
        return exr_fail(e, path, "write", rv);
    }
    rv = exr_finish(&f);
    if (rv != EXR_ERR_SUCCESS || sink->failed)
        return sink->failed ? err_set(e, "%s: write: out of memory", path)
                            : exr_fail(e, path, "write", rv);
    return 0;
}

int img_write_exr_meta(const char *path, const img_rgb *im, const img_meta *meta, err_ctx *e)
{
    exr_sink sink;
    fio_atomic af;
    int rc = -1;
    memset(&sink, 0, sizeof sink);
    if (exr_encode(path, im, meta, &sink, e) || fio_atomic_open(&af, path, e))
        goto out;
    if (fwrite(sink.data, 1, sink.size, af.fp) != sink.size) {
        int err = errno;
        fio_atomic_abort(&af);
        err_record(e, "%s: write: %s", path, strerror(err));
        goto out;
    }
    rc = fio_atomic_commit(&af, path, e);
out:
    free(sink.data);
    return rc;
}

/* the data window's width and height, 1 to IMG_MAX_DIM; 0, or -1 with e
 * set (in 64 bits: a window from INT_MIN to INT_MAX overflows an int) */
static int exr_window_size(const char *path, const exr_attr_box2i_t *dw, int *w, int *h,
                           err_ctx *e)
{
    int64_t dx = (int64_t)dw->max.x - dw->min.x + 1, dy = (int64_t)dw->max.y - dw->min.y + 1;
    if (dx < 1 || dx > IMG_MAX_DIM || dy < 1 || dy > IMG_MAX_DIM)
        return err_set(e, "%s: data window (%d, %d)-(%d, %d) is not 1 to %d pixels a side", path,
                       dw->min.x, dw->min.y, dw->max.x, dw->max.y, IMG_MAX_DIM);
    *w = (int)dx;
    *h = (int)dy;
    return 0;
}

/* the most an uncompressed chunk can be per byte of its compressed form,
 * with a margin: RLE (runs of at most 127 bytes in 2), zlib (deflate's
 * 1032:1, PXR24 after it 4:3 from 24-bit floats), B44 (a flat 4x4 block of
 * halves, 32 bytes, in 3); 0 where there is no such bound to check (PIZ's
 * run-length Huffman codes, DWA) */
static double exr_max_ratio(exr_compression_t c)
{
    switch (c) {
    case EXR_COMPRESSION_NONE:
        return 1;
    case EXR_COMPRESSION_RLE:
        return 128;
    case EXR_COMPRESSION_ZIPS:
    case EXR_COMPRESSION_ZIP:
    case EXR_COMPRESSION_PXR24:
        return 2048;
    case EXR_COMPRESSION_B44:
    case EXR_COMPRESSION_B44A:
        return 16;
    default:
        return 0;
    }
}

/* Before w x h pixels are allocated, the file must hold what they need:
 * each chunk an offset-table entry and a header (8 bytes each) at least;
 * then every chunk's header must be readable, its data inside the file,
 * and unpack to no more than its compression can give.  A 1.7 KB file
 * whose data window claims 65536 x 65536 pixels is refused here, at
 * once, instead of after allocating 48 GB.  0, or -1 with e set. */
static int exr_chunks_fit(exr_context_t f, const char *path, const exr_attr_box2i_t *dw,
                          int32_t lines, int w, int h, err_ctx *e)
{
    struct stat st;
    int32_t chunks = 0;
    exr_compression_t comp = EXR_COMPRESSION_NONE;
    exr_result_t rv;
    double ratio;
    uint64_t size;
    int64_t y;
    if (stat(path, &st) != 0)
        return err_set(e, "%s: %s", path, strerror(errno));
    size = (uint64_t)st.st_size;
    rv = exr_get_chunk_count(f, 0, &chunks);
    if (!rv)
        rv = exr_get_compression(f, 0, &comp);
    if (rv)
        return exr_fail(e, path, "header", rv);
    if (lines < 1 || chunks < 1 || (uint64_t)chunks * 16 > size)
        return err_set(e,
                       "%s: its data window of %d x %d pixels needs %d chunks, more than its "
                       "%llu bytes can hold (truncated or damaged)",
                       path, w, h, (int)chunks, (unsigned long long)size);
    ratio = exr_max_ratio(comp);
    for (y = dw->min.y; y <= dw->max.y; y += lines) {
        exr_chunk_info_t ci;
        rv = exr_read_scanline_chunk_info(f, 0, (int)y, &ci);
        if (rv)
            return err_set(e,
                           "%s: the chunk of line %lld is unreadable (%s; truncated or damaged)",
                           path, (long long)y, exr_get_default_error_message(rv));
        if (ci.data_offset > size || ci.packed_size > size - ci.data_offset)
            return err_set(e,
                           "%s: the chunk of line %lld runs past the end of the file (%llu "
                           "bytes at byte %llu of %llu; truncated?)",
                           path, (long long)y, (unsigned long long)ci.packed_size,
                           (unsigned long long)ci.data_offset, (unsigned long long)size);
        if (ratio > 0 && (double)ci.unpacked_size > ratio * (double)ci.packed_size + 64)
            return err_set(e,
                           "%s: the chunk of line %lld would unpack %llu bytes from %llu, more "
                           "than its compression can (damaged)",
                           path, (long long)y, (unsigned long long)ci.unpacked_size,
                           (unsigned long long)ci.packed_size);
    }
    return 0;
}

int img_read_exr(const char *path, img_rgb *out, err_ctx *e)
{
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    exr_context_t f = NULL;
    exr_decode_pipeline_t dec;
    exr_chunk_info_t ci;
    exr_attr_box2i_t dw;
    exr_storage_t st;
    const exr_attr_chlist_t *chl;
    exr_result_t rv;
    int first = 1, c, w, h, found[3] = {0, 0, 0};
    int64_t y; /* y += lines passes INT_MAX when the window ends there */
    int32_t lines;
    out->w = out->h = 0;
    out->px = NULL;
    memset(&dec, 0, sizeof dec);
    init.error_handler_fn = exr_quiet;
    rv = exr_start_read(&f, path, &init);
    if (rv != EXR_ERR_SUCCESS) {
        exr_finish(&f);
        return exr_fail(e, path, "not a readable OpenEXR file", rv);
    }
    rv = exr_get_storage(f, 0, &st);
    if (!rv && st != EXR_STORAGE_SCANLINE) {
        exr_finish(&f);
        return err_set(e, "%s: only scanline OpenEXR files are read (this one is tiled or deep)",
                       path);
    }
    if (!rv)
        rv = exr_get_data_window(f, 0, &dw);
    if (!rv)
        rv = exr_get_channels(f, 0, &chl);
    if (rv) {
        exr_finish(&f);
        return exr_fail(e, path, "header", rv);
    }
    for (c = 0; c < chl->num_channels; c++) {
        const char *n = chl->entries[c].name.str;
        if (!strcmp(n, "R") || !strcmp(n, "G") || !strcmp(n, "B"))
            found[n[0] == 'R' ? 0 : n[0] == 'G' ? 1 : 2] = 1;
    }
    if (!found[0] || !found[1] || !found[2]) {
        exr_finish(&f);
        return err_set(e, "%s: the first part has no R, G and B channels", path);
    }
    if (exr_window_size(path, &dw, &w, &h, e)) {
        exr_finish(&f);
        return -1;
    }
    rv = exr_get_scanlines_per_chunk(f, 0, &lines);
    if (rv) {
        exr_finish(&f);
        return exr_fail(e, path, "header", rv);
    }
    if (exr_chunks_fit(f, path, &dw, lines, w, h, e)) {
        exr_finish(&f);
        return -1;
    }
    if (img_alloc(out, w, h)) {
        exr_finish(&f);
        return err_set(e, "%s: out of memory for %d x %d pixels", path, w, h);
    }
    for (y = dw.min.y; !rv && y <= dw.max.y; y += lines) {
        rv = exr_read_scanline_chunk_info(f, 0, (int)y, &ci);
        if (!rv)
            rv = first ? exr_decoding_initialize(f, 0, &ci, &dec)
                       : exr_decoding_update(f, 0, &ci, &dec);
        for (c = 0; !rv && c < dec.channel_count; c++) {
            const char *n = dec.channels[c].channel_name;
            int k = !strcmp(n, "R") ? 0 : !strcmp(n, "G") ? 1 : !strcmp(n, "B") ? 2 : -1;
            if (k < 0) {
                dec.channels[c].decode_to_ptr = NULL; /* skipped */
                continue;
            }
            dec.channels[c].decode_to_ptr = (uint8_t *)(out->px +
                                                        (size_t)(ci.start_y - dw.min.y) * w * 3 +
                                                        k);
            dec.channels[c].user_pixel_stride = 3 * sizeof(float);
            dec.channels[c].user_line_stride = (int32_t)(3 * sizeof(float) * (size_t)w);
            dec.channels[c].user_data_type = EXR_PIXEL_FLOAT;
            dec.channels[c].user_bytes_per_element = sizeof(float);
        }
        if (!rv && first)
            rv = exr_decoding_choose_default_routines(f, 0, &dec);
        first = 0;
        if (!rv)
            rv = exr_decoding_run(f, 0, &dec);
    }
    if (!first)
        exr_decoding_destroy(f, &dec);
    exr_finish(&f);
    if (rv != EXR_ERR_SUCCESS) {
        img_free(out);
        return exr_fail(e, path, y <= dw.max.y ? "pixel data" : "read", rv);
    }
    return 0;
}

static int exr_meta(const char *path, img_meta *m, err_ctx *e)
{
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    exr_context_t f = NULL;
    exr_result_t rv;
    int32_t n = 0, i;
    init.error_handler_fn = exr_quiet;
    rv = exr_start_read(&f, path, &init);
    if (!rv)
        rv = exr_get_attribute_count(f, 0, &n);
    for (i = 0; !rv && i < n; i++) {
        const exr_attribute_t *a;
        rv = exr_get_attribute_by_index(f, 0, EXR_ATTR_LIST_FILE_ORDER, i, &a);
        if (!rv && a->type == EXR_ATTR_STRING && a->string && a->string->str)
            img_meta_set(m, a->name, "%.*s", (int)a->string->length, a->string->str);
    }
    exr_finish(&f);
    return rv ? exr_fail(e, path, "not a readable OpenEXR file", rv) : 0;
}

int img_read_size(const char *path, int *w, int *h, err_ctx *e)
{
    unsigned char magic[4] = {0, 0, 0, 0}, *d;
    size_t n;
    double exposure;
    long rc;
    FILE *fp;
    *w = *h = 0;
    if (fio_regular(path, 0, e))
        return -1;
    if (!(fp = fopen(path, "rb")))
        return err_set(e, "%s: %s", path, strerror(errno));
    n = fread(magic, 1, sizeof magic, fp);
    fclose(fp);
    if (n == 4 && magic[0] == 0x76 && magic[1] == 0x2f && magic[2] == 0x31 && magic[3] == 0x01) {
        /* OpenEXR: its header through OpenEXRCore, none of its chunks */
        exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
        exr_context_t f = NULL;
        exr_attr_box2i_t dw;
        exr_result_t rv;
        init.error_handler_fn = exr_quiet;
        rv = exr_start_read(&f, path, &init);
        if (!rv)
            rv = exr_get_data_window(f, 0, &dw);
        exr_finish(&f);
        if (rv)
            return exr_fail(e, path, "not a readable OpenEXR file", rv);
        return exr_window_size(path, &dw, w, h, e);
    }
    if (fio_read(path, 0, &d, &n, e) != 0)
        return -1;
    rc = parse_header(path, d, n, w, h, &exposure, e);
    free(d);
    return rc < 0 ? -1 : 0;
}

int img_read_meta(const char *path, img_meta *m, err_ctx *e)
{
    FILE *fp;
    char line[512];
    size_t l = strlen(path);
    int lineno = 0, tail = 0;
    memset(m, 0, sizeof *m);
    if (l > 4 && !strcmp(path + l - 4, ".exr"))
        return exr_meta(path, m, e);
    fp = fopen(path, "rb");
    if (!fp)
        return err_set(e, "%s: %s", path, strerror(errno));
    while (fgets(line, sizeof line, fp)) {
        char *eq = strchr(line, '='), *nl = strchr(line, '\n');
        if (lineno++ == 0 && strncmp(line, "#?", 2)) {
            fclose(fp);
            return bad_at(e, path, 0, "not a Radiance picture (no '#?' at the start)");
        }
        if (!nl || tail) { /* a longer line is nobody's metadata */
            tail = !nl;
            continue;
        }
        if (nl == line)
            break; /* the blank line that ends the header */
        *nl = 0;
        if (nl > line && nl[-1] == '\r')
            nl[-1] = 0;
        if (eq) {
            *eq = 0;
            img_meta_set(m, line, "%s", eq + 1);
        }
    }
    fclose(fp);
    return 0;
}

/* ------------------------------------------------------------------ */
/* the frame formats (img.h's IMG_FORMATS) */

const img_format img_formats[IMG_FORMAT_COUNT] = {
#define IMG_FORMAT_ROW(id, ext, write, read, read_pfs, pfs_in)                                   \
    {ext, write, read, read_pfs, pfs_in},
    IMG_FORMATS(IMG_FORMAT_ROW)
#undef IMG_FORMAT_ROW
};

const img_format *img_format_of(const char *name)
{
    const char *dot = strrchr(name, '.');
    int i;
    if (!dot)
        return NULL;
    for (i = 0; i < IMG_FORMAT_COUNT; i++)
        if (!strcmp(dot + 1, img_formats[i].ext))
            return &img_formats[i];
    return NULL;
}

void img_format_list(char *buf, size_t n)
{
    size_t used = 0;
    int i;
    if (n)
        buf[0] = 0;
    for (i = 0; i < IMG_FORMAT_COUNT && used < n; i++) {
        const char *sep = i == 0 ? "" : i == IMG_FORMAT_COUNT - 1 ? " or " : ", ";
        int k = snprintf(buf + used, n - used, "%s.%s", sep, img_formats[i].ext);
        if (k < 0)
            break;
        used += (size_t)k;
    }
}
