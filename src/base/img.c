/* img: image buffers, Radiance RGBE files, the readers that tell the
 * formats apart and the formats' table (img.h); OpenEXR is img_exr.c. */
#include "img.h"

#include "fio.h"
#include "img_exr.h"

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
    if (n == 4 && magic[0] == 0x76 && magic[1] == 0x2f && magic[2] == 0x31 && magic[3] == 0x01)
        return img_exr_size(path, w, h, e); /* OpenEXR */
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
        return img_exr_meta(path, m, e);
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
