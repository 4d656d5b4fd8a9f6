#include "tex.h"

#include <ctype.h>
#include <math.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jpeglib.h>
#include <png.h>
#include <stb/stb_image.h>

/* ---- JPEG ------------------------------------------------------------------ */

typedef struct {
    struct jpeg_error_mgr mgr;
    jmp_buf jump;
    char msg[JMSG_LENGTH_MAX];
} jpeg_err;

static void jpeg_fail(j_common_ptr c)
{
    jpeg_err *je = (jpeg_err *)c->err;
    (*c->err->format_message)(c, je->msg);
    longjmp(je->jump, 1);
}

static void jpeg_quiet(j_common_ptr c, int level)
{
    (void)c;
    (void)level; /* libjpeg's warnings are not ours to print */
}

static int load_jpeg(const char *path, FILE *fp, tx_image *out, err_ctx *e)
{
    struct jpeg_decompress_struct d;
    jpeg_err je;
    unsigned char *volatile rgb = NULL;
    memset(&d, 0, sizeof d);
    d.err = jpeg_std_error(&je.mgr);
    je.mgr.error_exit = jpeg_fail;
    je.mgr.emit_message = jpeg_quiet;
    if (setjmp(je.jump)) {
        jpeg_destroy_decompress(&d);
        free(rgb);
        return err_set(e, "%s: not a readable JPEG: %s", path, je.msg);
    }
    jpeg_create_decompress(&d);
    jpeg_stdio_src(&d, fp);
    jpeg_read_header(&d, TRUE);
    d.out_color_space = JCS_RGB;
    jpeg_start_decompress(&d);
    if (d.output_components != 3 || d.output_width == 0 || d.output_height == 0 ||
        d.output_width > 65535 || d.output_height > 65535) {
        jpeg_destroy_decompress(&d);
        return err_set(e, "%s: unsupported JPEG layout", path);
    }
    rgb = malloc((size_t)d.output_width * d.output_height * 3);
    if (!rgb) {
        jpeg_destroy_decompress(&d);
        return err_set(e, "%s: out of memory", path);
    }
    while (d.output_scanline < d.output_height) {
        JSAMPROW row = rgb + (size_t)d.output_scanline * d.output_width * 3;
        jpeg_read_scanlines(&d, &row, 1);
    }
    jpeg_finish_decompress(&d);
    out->w = (int)d.output_width;
    out->h = (int)d.output_height;
    out->rgb = rgb;
    jpeg_destroy_decompress(&d);
    return 0;
}

/* ---- PNG ------------------------------------------------------------------- */

static int load_png(const char *path, tx_image *out, err_ctx *e)
{
    png_image img;
    unsigned char *buf;
    memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&img, path))
        return err_set(e, "%s: not a readable PNG: %s", path, img.message);
    if (img.width == 0 || img.height == 0 || img.width > 65535 || img.height > 65535) {
        png_image_free(&img);
        return err_set(e, "%s: unsupported PNG size %ux%u", path, img.width, img.height);
    }
    img.format = PNG_FORMAT_RGB;
    buf = malloc(PNG_IMAGE_SIZE(img));
    if (!buf) {
        png_image_free(&img);
        return err_set(e, "%s: out of memory", path);
    }
    if (!png_image_finish_read(&img, NULL, buf, 0, NULL)) {
        free(buf);
        return err_set(e, "%s: not a readable PNG: %s", path, img.message);
    }
    out->w = (int)img.width;
    out->h = (int)img.height;
    out->rgb = buf;
    return 0;
}

/* ---- BMP, TGA ---------------------------------------------------------------- */

static int load_stb(const char *path, tx_image *out, err_ctx *e)
{
    int w, h, n;
    unsigned char *p;
    if (!stbi_info(path, &w, &h, &n) || w <= 0 || h <= 0 || w > 65535 || h > 65535)
        return err_set(e, "%s: not a readable image (%s)", path,
                       stbi_failure_reason() ? stbi_failure_reason() : "unknown format");
    p = stbi_load(path, &w, &h, &n, 3);
    if (!p)
        return err_set(e, "%s: not a readable image (%s)", path, stbi_failure_reason());
    out->rgb = malloc((size_t)w * h * 3);
    if (!out->rgb) {
        stbi_image_free(p);
        return err_set(e, "%s: out of memory", path);
    }
    memcpy(out->rgb, p, (size_t)w * h * 3);
    stbi_image_free(p);
    out->w = w;
    out->h = h;
    return 0;
}

int tx_load(const char *path, tx_image *out, err_ctx *e)
{
    unsigned char magic[4] = {0, 0, 0, 0};
    FILE *fp = fopen(path, "rb");
    int rc;
    memset(out, 0, sizeof *out);
    if (!fp)
        return err_set(e, "%s: cannot open", path);
    if (fread(magic, 1, 4, fp) < 2) {
        fclose(fp);
        return err_set(e, "%s: too short for an image", path);
    }
    rewind(fp);
    /* by content, not by name: DOS names in .3ds files often lie */
    if (magic[0] == 0xFF && magic[1] == 0xD8)
        rc = load_jpeg(path, fp, out, e);
    else if (magic[0] == 0x89 && magic[1] == 'P' && magic[2] == 'N' && magic[3] == 'G')
        rc = load_png(path, out, e);
    else
        rc = load_stb(path, out, e); /* BMP, TGA (and the rest stb reads) */
    fclose(fp);
    return rc;
}

void tx_free(tx_image *t)
{
    free(t->rgb);
    t->rgb = NULL;
    t->w = t->h = 0;
}

static int wrap(int i, int n, unsigned tiling)
{
    if (tiling & 0x10) /* no tiling: the border texel repeats */
        return i < 0 ? 0 : i >= n ? n - 1 : i;
    if (tiling & 0x2) { /* mirrored tiling */
        int p = i % (2 * n);
        if (p < 0)
            p += 2 * n;
        return p < n ? p : 2 * n - 1 - p;
    }
    i %= n;
    return i < 0 ? i + n : i;
}

void tx_sample(const tx_image *t, const tx_mapping *m, double u, double v, double rgb[3])
{
    double x, y, fx, fy;
    int x0, y0, x1, y1, c;
    u = u * m->u_scale + m->u_offset;
    v = v * m->v_scale + m->v_offset;
    if (!isfinite(u) || !isfinite(v) || fabs(u) > 1e9 || fabs(v) > 1e9)
        u = v = 0;
    /* texel centres at half-integers; v = 0 at the bottom row */
    x = u * t->w - 0.5;
    y = (1.0 - v) * t->h - 0.5;
    x0 = (int)floor(x);
    y0 = (int)floor(y);
    fx = x - x0;
    fy = y - y0;
    x1 = wrap(x0 + 1, t->w, m->tiling);
    y1 = wrap(y0 + 1, t->h, m->tiling);
    x0 = wrap(x0, t->w, m->tiling);
    y0 = wrap(y0, t->h, m->tiling);
    for (c = 0; c < 3; c++) {
        double a = t->rgb[((size_t)y0 * t->w + x0) * 3 + c], b = t->rgb[((size_t)y0 * t->w + x1) * 3 + c];
        double d = t->rgb[((size_t)y1 * t->w + x0) * 3 + c], f = t->rgb[((size_t)y1 * t->w + x1) * 3 + c];
        rgb[c] = ((1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * d + fx * f)) / 255.0;
    }
}
