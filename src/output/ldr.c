/* ldr: 8-bit output files (ldr.h): JPEG, PNG, contact sheets. */
#include "ldr.h"

#include "fio.h"
#include "jpg.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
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

/* rgb through c (created, its destination set) at quality */
static void compress_rgb(struct jpeg_compress_struct *c, const unsigned char *rgb, int w, int h,
                         int quality)
{
    c->image_width = (JDIMENSION)w;
    c->image_height = (JDIMENSION)h;
    c->input_components = 3;
    c->in_color_space = JCS_RGB;
    jpeg_set_defaults(c);
    jpeg_set_quality(c, quality, TRUE);
    jpeg_start_compress(c, TRUE);
    while (c->next_scanline < c->image_height) {
        JSAMPROW r = (JSAMPROW)(rgb + (size_t)c->next_scanline * (size_t)w * 3);
        jpeg_write_scanlines(c, &r, 1);
    }
    jpeg_finish_compress(c);
}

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
    compress_rgb(&j->c, rgb, w, h, quality);
    jpeg_destroy_compress(&j->c);
    return 0;
}

static int jpeg_args(const char *path, const unsigned char *rgb8, int w, int h, int quality,
                     err_ctx *e)
{
    if (!rgb8 || w < 1 || h < 1 || w > 65500 || h > 65500)
        return err_set(e, "%s: write: bad JPEG size %d x %d", path, w, h);
    if (quality < 1 || quality > 100)
        return err_set(e, "%s: write: JPEG quality %d outside 1..100", path, quality);
    return 0;
}

/* the file committed, or (rc not 0) removed with the encoder's message */
static int jpeg_close(fio_atomic *af, int rc, const char *msg, const char *path, err_ctx *e)
{
    if (rc != 0) {
        fio_atomic_abort(af);
        err_record(e, "%s: JPEG: %s", path, msg);
        return -1;
    }
    return fio_atomic_commit(af, path, e);
}

int ldr_write_jpeg(const char *path, const unsigned char *rgb8, int w, int h, int quality,
                   err_ctx *e)
{
    fio_atomic af;
    jpeg_job *j;
    int rc;
    if (jpeg_args(path, rgb8, w, h, quality, e))
        return -1;
    j = malloc(sizeof *j);
    if (!j)
        return err_set(e, "%s: write: out of memory", path);
    if (fio_atomic_open(&af, path, e) != 0) {
        free(j);
        return -1;
    }
    rc = jpeg_close(&af, jpeg_encode(j, af.fp, rgb8, w, h, quality), j->err.msg, path, e);
    free(j);
    return rc;
}

/* ------------------------------------------------------------------ */
/* JPEG of a sequence with its quantization held from frame to frame.
 * libjpeg does the colour conversion, the subsampling and the DCT: a first
 * pass at quality 100 (every quantizer step 1) into memory, read back as
 * coefficients (jpeg_read_coefficients), gives each block's DCT to within
 * an eighth of a level; those are quantized here by quality's tables, each
 * against the same coefficient of the frame before, and written by
 * jpeg_write_coefficients (the lossless path of jpegtran). */

struct ldr_jpeg_hold {
    double hold;       /* in quantizer steps, > 0 */
    int w, h, quality; /* of the frame held; w 0: none yet */
    size_t n[MAX_COMPONENTS];
    JCOEF *k[MAX_COMPONENTS]; /* its quantized coefficients, component by component */
};

ldr_jpeg_hold *ldr_jpeg_hold_new(double hold)
{
    ldr_jpeg_hold *hd;
    if (!(hold > 0 && hold <= LDR_JPEG_HOLD_MAX))
        return NULL;
    hd = calloc(1, sizeof *hd);
    if (hd)
        hd->hold = hold;
    return hd;
}

static void hold_forget(ldr_jpeg_hold *hd)
{
    int c;
    for (c = 0; c < MAX_COMPONENTS; c++) {
        free(hd->k[c]);
        hd->k[c] = NULL;
        hd->n[c] = 0;
    }
    hd->w = 0;
}

void ldr_jpeg_hold_free(ldr_jpeg_hold *hd)
{
    if (hd) {
        hold_forget(hd);
        free(hd);
    }
}

/* both libjpeg structs in one job, allocated (nothing the longjmp returns
 * to lives in a local modified after setjmp); zeroed, so that destroying
 * one never created is a no-op */
typedef struct {
    struct jpeg_compress_struct c;
    struct jpeg_decompress_struct d;
    jpg_err err;
    unsigned char *own, *mem; /* the first pass's buffer (libjpeg's own if it outgrew ours) */
    unsigned long size;
    int again; /* the frame is held against the one before */
} held_job;

/* the coefficients of component ci (in steps of quantizer qs) quantized by
 * qd, each kept as the frame before had it (in prev) while it lies within
 * 1/2 + hold steps of the value, and stored into prev */
static void requantize(held_job *j, jvirt_barray_ptr arr, int ci, const UINT16 *qs,
                       const UINT16 *qd, JCOEF *prev, double hold)
{
    const jpeg_component_info *cp = j->d.comp_info + ci;
    JDIMENSION row, b;
    size_t i = 0;
    int k;
    for (row = 0; row < cp->height_in_blocks; row++) {
        JBLOCKARRAY buf = (*j->d.mem->access_virt_barray)((j_common_ptr)&j->d, arr, row, 1, TRUE);
        for (b = 0; b < cp->width_in_blocks; b++, i += DCTSIZE2) {
            JCOEF *blk = buf[0][b];
            for (k = 0; k < DCTSIZE2; k++) {
                double r = (double)blk[k] * qs[k] / qd[k];
                JCOEF q = (JCOEF)(r < 0 ? -(long)(0.5 - r) : (long)(r + 0.5));
                if (fabs(r - prev[i + (size_t)k]) <= 0.5 + hold)
                    q = prev[i + (size_t)k];
                blk[k] = q;
                prev[i + (size_t)k] = q;
            }
        }
    }
}

/* the frame's coefficients into hd (allocated for its components), as
 * its JPEG holds them */
static void hold_keep(held_job *j, jvirt_barray_ptr *coef, ldr_jpeg_hold *hd)
{
    int ci;
    for (ci = 0; ci < j->d.num_components; ci++) {
        const jpeg_component_info *cp = j->d.comp_info + ci;
        JDIMENSION row, b;
        size_t i = 0;
        hd->n[ci] = (size_t)cp->width_in_blocks * cp->height_in_blocks * DCTSIZE2;
        hd->k[ci] = malloc(hd->n[ci] * sizeof *hd->k[ci]);
        if (!hd->k[ci]) {
            snprintf(j->err.msg, sizeof j->err.msg, "out of memory");
            longjmp(j->err.jump, 1);
        }
        for (row = 0; row < cp->height_in_blocks; row++) {
            JBLOCKARRAY buf = (*j->d.mem->access_virt_barray)((j_common_ptr)&j->d, coef[ci], row,
                                                              1, FALSE);
            for (b = 0; b < cp->width_in_blocks; b++, i += DCTSIZE2)
                memcpy(hd->k[ci] + i, buf[0][b], DCTSIZE2 * sizeof(JCOEF));
        }
    }
}

/* the frame coded plainly (the first of a sequence, or one of another
 * size or quality: the bits ldr_write_jpeg writes, its coefficients kept),
 * or from a pass at quality 100 requantized against the frame before */
static int held_encode(held_job *j, FILE *fp, const unsigned char *rgb, int w, int h, int quality,
                       ldr_jpeg_hold *hd)
{
    jvirt_barray_ptr *coef;
    int ci;
    j->again = hd->w == w && hd->h == h && hd->quality == quality;
    j->c.err = jpg_err_init(&j->err);
    j->d.err = &j->err.mgr;
    if (setjmp(j->err.jump)) {
        jpeg_destroy_compress(&j->c);
        jpeg_destroy_decompress(&j->d);
        hold_forget(hd);
        return -1;
    }
    jpeg_create_compress(&j->c);
    j->mem = j->own;
    jpeg_mem_dest(&j->c, &j->mem, &j->size);
    compress_rgb(&j->c, rgb, w, h, j->again ? 100 : quality);
    jpeg_destroy_compress(&j->c);
    jpeg_create_decompress(&j->d);
    jpeg_mem_src(&j->d, j->mem, j->size);
    jpeg_read_header(&j->d, TRUE);
    coef = jpeg_read_coefficients(&j->d);
    if (j->d.num_components > MAX_COMPONENTS) {
        snprintf(j->err.msg, sizeof j->err.msg, "%d components", j->d.num_components);
        longjmp(j->err.jump, 1);
    }
    for (ci = 0; j->again && ci < j->d.num_components; ci++)
        j->again = hd->n[ci] == (size_t)j->d.comp_info[ci].width_in_blocks *
                                    j->d.comp_info[ci].height_in_blocks * DCTSIZE2;
    if (!j->again) {
        hold_forget(hd);
        hold_keep(j, coef, hd);
        if (fwrite(j->mem, 1, j->size, fp) != j->size) {
            snprintf(j->err.msg, sizeof j->err.msg, "%s", strerror(errno));
            longjmp(j->err.jump, 1);
        }
    } else {
        jpeg_create_compress(&j->c);
        jpeg_stdio_dest(&j->c, fp);
        jpeg_copy_critical_parameters(&j->d, &j->c);
        jpeg_set_quality(&j->c, quality, TRUE);
        for (ci = 0; ci < j->d.num_components; ci++)
            requantize(j, coef[ci], ci, j->d.comp_info[ci].quant_table->quantval,
                       j->c.quant_tbl_ptrs[j->c.comp_info[ci].quant_tbl_no]->quantval, hd->k[ci],
                       hd->hold);
        jpeg_write_coefficients(&j->c, coef);
        jpeg_finish_compress(&j->c);
    }
    hd->w = w;
    hd->h = h;
    hd->quality = quality;
    jpeg_finish_decompress(&j->d);
    jpeg_destroy_compress(&j->c);
    jpeg_destroy_decompress(&j->d);
    return 0;
}

int ldr_write_jpeg_held(const char *path, const unsigned char *rgb8, int w, int h, int quality,
                        ldr_jpeg_hold *hd, err_ctx *e)
{
    fio_atomic af;
    held_job *j;
    int rc;
    if (!hd)
        return ldr_write_jpeg(path, rgb8, w, h, quality, e);
    if (jpeg_args(path, rgb8, w, h, quality, e))
        return -1;
    j = calloc(1, sizeof *j);
    /* room for the pass at quality 100 (1.2 bytes a pixel on tf_caustic's
     * frames); a frame that needs more, libjpeg grows a buffer of its own for */
    if (j)
        j->size = 4 * (unsigned long)w * (unsigned long)h + 65536;
    if (j && !(j->own = malloc(j->size))) {
        free(j);
        j = NULL;
    }
    if (!j)
        return err_set(e, "%s: write: out of memory", path);
    if (fio_atomic_open(&af, path, e) != 0) {
        free(j->own);
        free(j);
        return -1;
    }
    rc = held_encode(j, af.fp, rgb8, w, h, quality, hd);
    if (j->mem != j->own)
        free(j->mem);
    free(j->own);
    rc = jpeg_close(&af, rc, j->err.msg, path, e);
    free(j);
    return rc;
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
