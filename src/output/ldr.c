/* ldr: 8-bit output files (ldr.h): JPEG, PNG, contact sheets. */
#include "ldr.h"

#include "fio.h"
#include "jpg.h"

#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <png.h>

/* ------------------------------------------------------------------ */
/* JPEG through libjpeg; its errors longjmp back here (jpg.h) */

typedef struct {
    struct jpeg_compress_struct c;
    jpg_err err;
} jpeg_job;

/* j is allocated by the caller so that nothing the longjmp returns to
 * lives in a local modified after setjmp */
static int jpeg_encode(jpeg_job *j, FILE *fp, const unsigned char *rgb, int w, int h, int quality)
{
    j->c.err = jpg_err_init(&j->err);
    if (setjmp(j->err.jump)) {
        jpeg_destroy_compress(&j->c);
        return -1;
    }
    jpeg_create_compress(&j->c);
    jpeg_stdio_dest(&j->c, fp);
    j->c.image_width = (JDIMENSION)w;
    j->c.image_height = (JDIMENSION)h;
    j->c.input_components = 3;
    j->c.in_color_space = JCS_RGB;
    jpeg_set_defaults(&j->c);
    jpeg_set_quality(&j->c, quality, TRUE);
    jpeg_start_compress(&j->c, TRUE);
    while (j->c.next_scanline < j->c.image_height) {
        JSAMPROW r = (JSAMPROW)(rgb + (size_t)j->c.next_scanline * (size_t)w * 3);
        jpeg_write_scanlines(&j->c, &r, 1);
    }
    jpeg_finish_compress(&j->c);
    jpeg_destroy_compress(&j->c);
    return 0;
}

int ldr_write_jpeg(const char *path, const unsigned char *rgb8, int w, int h, int quality,
                   err_ctx *e)
{
    fio_atomic af;
    jpeg_job *j;
    if (!rgb8 || w < 1 || h < 1 || w > 65500 || h > 65500)
        return err_set(e, "%s: write: bad JPEG size %d x %d", path, w, h);
    if (quality < 1 || quality > 100)
        return err_set(e, "%s: write: JPEG quality %d outside 1..100", path, quality);
    j = malloc(sizeof *j);
    if (!j)
        return err_set(e, "%s: write: out of memory", path);
    if (fio_atomic_open(&af, path, e) != 0) {
        free(j);
        return -1;
    }
    if (jpeg_encode(j, af.fp, rgb8, w, h, quality) != 0) {
        fio_atomic_abort(&af);
        err_record(e, "%s: JPEG: %s", path, j->err.msg);
        free(j);
        return -1;
    }
    free(j);
    return fio_atomic_commit(&af, path, e);
}

/* ------------------------------------------------------------------ */
/* PNG, through libpng's simplified API */

int ldr_write_png(const char *path, const unsigned char *rgb8, int w, int h, err_ctx *e)
{
    png_image pi;
    fio_atomic af;
    if (w < 1 || h < 1 || w > IMG_MAX_DIM || h > IMG_MAX_DIM)
        return err_set(e, "%s: write: bad image size %dx%d", path, w, h);
    if (fio_atomic_open(&af, path, e))
        return -1;
    memset(&pi, 0, sizeof pi);
    pi.version = PNG_IMAGE_VERSION;
    pi.width = (png_uint_32)w;
    pi.height = (png_uint_32)h;
    pi.format = PNG_FORMAT_RGB;
    if (!png_image_write_to_stdio(&pi, af.fp, 0, rgb8, 3 * w, NULL)) {
        err_record(e, "%s: write: %s", path, pi.message);
        png_image_free(&pi);
        fio_atomic_abort(&af);
        return -1;
    }
    return fio_atomic_commit(&af, path, e);
}

/* ---- contact sheets ------------------------------------------------------------ */

int ldr_sheet_init(ldr_sheet *sh, int n, int w, int h, int max_w, int max_cols, err_ctx *e)
{
    size_t bytes;
    memset(sh, 0, sizeof *sh);
    if (n < 1 || w < 1 || h < 1 || w > IMG_MAX_DIM || h > IMG_MAX_DIM || max_w < 1 ||
        max_cols < 1)
        return err_set(e, "contact sheet: bad size (%d frames of %d x %d)", n, w, h);
    sh->tw = w < max_w ? w : max_w;
    sh->th = (int)((double)h * sh->tw / w + 0.5);
    if (sh->th < 1)
        sh->th = 1;
    sh->cols = n < max_cols ? n : max_cols;
    sh->rows = (n + sh->cols - 1) / sh->cols;
    sh->w = sh->cols * sh->tw + (sh->cols + 1) * LDR_SHEET_GAP;
    sh->h = sh->rows * sh->th + (sh->rows + 1) * LDR_SHEET_GAP;
    if (sh->w > IMG_MAX_DIM || sh->h > IMG_MAX_DIM)
        return err_set(e, "contact sheet: %d frames make a sheet %d x %d, over %d", n, sh->w,
                       sh->h, IMG_MAX_DIM);
    bytes = (size_t)sh->w * (size_t)sh->h * 3;
    sh->rgb = malloc(bytes);
    if (!sh->rgb) {
        memset(sh, 0, sizeof *sh);
        return err_set(e, "contact sheet: out of memory");
    }
    memset(sh->rgb, 24, bytes);
    return 0;
}

long ldr_sheet_step(long n, long every)
{
    if (every > 0)
        return every;
    return n > LDR_SHEET_MAX ? (n + LDR_SHEET_MAX - 1) / LDR_SHEET_MAX : 1;
}

/* Frame numbers on the thumbnails: the digits of a 5 x 7 bitmap font
 * (bit 4 the leftmost column), white on a dark box so that they read on
 * light and dark frames alike.  In font units the box is 6n+1 x 9 for n
 * digits: a unit of margin, then each digit 5 wide and a unit apart. */
static const unsigned char digit_font[10][7] = {
    {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}, /* 0 */
    {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}, /* 1 */
    {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}, /* 2 */
    {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}, /* 3 */
    {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}, /* 4 */
    {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}, /* 5 */
    {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}, /* 6 */
    {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}, /* 7 */
    {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}, /* 8 */
    {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}, /* 9 */
};

/* font units to pixels: 2 on thumbnails of at least 64 x 64 */
static int label_scale(const ldr_sheet *sh)
{
    return sh->tw >= 64 && sh->th >= 64 ? 2 : 1;
}

int ldr_sheet_label_size(const ldr_sheet *sh, int label, int *w, int *h)
{
    char digits[16];
    int n, sc = label_scale(sh);
    *w = *h = 0;
    if (label < 0)
        return 0;
    n = snprintf(digits, sizeof digits, "%d", label);
    *w = (6 * n + 1) * sc;
    *h = 9 * sc;
    return 1;
}

/* the label into the thumbnail at (x0, y0), its top-left corner; clipped
 * to the thumbnail */
static void draw_label(ldr_sheet *sh, int x0, int y0, int label)
{
    char digits[16];
    int n, sc = label_scale(sh), bw, bh, x, y;
    if (!ldr_sheet_label_size(sh, label, &bw, &bh))
        return;
    n = snprintf(digits, sizeof digits, "%d", label);
    for (y = 0; y < bh && y < sh->th; y++)
        for (x = 0; x < bw && x < sh->tw; x++) {
            int u = x / sc - 1, v = y / sc - 1, ink = 0;
            if (u >= 0 && u / 6 < n && u % 6 < 5 && v >= 0 && v < 7)
                ink = digit_font[digits[u / 6] - '0'][v] >> (4 - u % 6) & 1;
            memset(sh->rgb + ((size_t)(y0 + y) * sh->w + (size_t)(x0 + x)) * 3,
                   ink ? LDR_SHEET_INK : LDR_SHEET_BOX, 3);
        }
}

int ldr_sheet_frame_number(const char *name)
{
    const char *b = strrchr(name, '/');
    char *end;
    long v;
    b = b ? b + 1 : name;
    if (strncmp(b, "frame_", 6) || b[6] < '0' || b[6] > '9')
        return -1;
    errno = 0;
    v = strtol(b + 6, &end, 10);
    return *end == '.' && !errno && v <= INT_MAX ? (int)v : -1;
}

void ldr_sheet_put(ldr_sheet *sh, int i, const unsigned char *rgb8, int w, int h, int label)
{
    int x0, y0, x, y;
    if (!sh->rgb || i < 0 || i >= sh->cols * sh->rows || w < 1 || h < 1)
        return;
    x0 = LDR_SHEET_GAP + (i % sh->cols) * (sh->tw + LDR_SHEET_GAP);
    y0 = LDR_SHEET_GAP + (i / sh->cols) * (sh->th + LDR_SHEET_GAP);
    for (y = 0; y < sh->th; y++) {
        /* the source rows [ya, yb) this thumbnail row covers, at least one */
        int ya = (int)((long long)y * h / sh->th), yb = (int)((long long)(y + 1) * h / sh->th);
        if (yb <= ya)
            yb = ya + 1;
        for (x = 0; x < sh->tw; x++) {
            int xa = (int)((long long)x * w / sh->tw),
                xb = (int)((long long)(x + 1) * w / sh->tw);
            unsigned long sum[3] = {0, 0, 0}, cnt = 0;
            int u, v, c;
            unsigned char *o = sh->rgb + ((size_t)(y0 + y) * sh->w + (size_t)(x0 + x)) * 3;
            if (xb <= xa)
                xb = xa + 1;
            for (v = ya; v < yb; v++)
                for (u = xa; u < xb; u++) {
                    const unsigned char *p = rgb8 + ((size_t)v * w + (size_t)u) * 3;
                    for (c = 0; c < 3; c++)
                        sum[c] += p[c];
                    cnt++;
                }
            for (c = 0; c < 3; c++)
                o[c] = (unsigned char)((sum[c] + cnt / 2) / cnt);
        }
    }
    draw_label(sh, x0, y0, label);
}

void ldr_sheet_free(ldr_sheet *sh)
{
    free(sh->rgb);
    memset(sh, 0, sizeof *sh);
}
