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

#include "fio.h"
#include "img.h"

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

static int load_jpeg(const char *path, FILE *fp, tex_image *out, err_ctx *e)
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

static int load_png(const char *path, tex_image *out, err_ctx *e)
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

static int load_stb(const char *path, tex_image *out, err_ctx *e)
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

/* ---- HDR: Radiance RGBE and OpenEXR, linear --------------------------------- */

static int load_hdr(const char *path, int exr, tex_image *out, err_ctx *e)
{
    img_rgb im;
    int bad;
    if ((exr ? img_read_exr(path, &im, e) : img_read_hdr(path, &im, e)) != 0)
        return -1;
    if (im.w > 65535 || im.h > 65535) {
        img_free(&im);
        return err_set(e, "%s: unsupported texture size %dx%d", path, im.w, im.h);
    }
    /* OpenEXR holds NaN, infinities and negative values; as kd they would
     * reach the pixels (a negative reflectance, NaN through the energy
     * rule): such texels are black, as bad pixels of a frame are */
    bad = img_check_finite(&im, NULL, NULL);
    if (bad)
        err_warn(e, "%s: %d texels negative or not finite; they are black", path, bad);
    out->w = im.w;
    out->h = im.h;
    out->hdr = im.px; /* ours now: freed by tex_free */
    return 0;
}

double tex_srgb_decode(double c)
{
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

double tex_srgb_encode(double l)
{
    return l <= 0.0031308 ? 12.92 * l : 1.055 * pow(l, 1 / 2.4) - 0.055;
}

int tex_load(const char *path, int srgb, tex_image *out, err_ctx *e)
{
    unsigned char magic[10] = {0};
    FILE *fp;
    size_t got;
    int rc, i;
    memset(out, 0, sizeof *out);
    if (fio_regular(path, 0, e)) /* a directory or a FIFO: no open that waits */
        return -1;
    fp = fopen(path, "rb");
    if (!fp)
        return err_set(e, "%s: cannot open", path);
    got = fread(magic, 1, sizeof magic, fp);
    if (got < 2) {
        fclose(fp);
        return err_set(e, "%s: too short for an image", path);
    }
    rewind(fp);
    /* by content, not by name: DOS names in .3ds files often lie */
    if (magic[0] == 0xFF && magic[1] == 0xD8)
        rc = load_jpeg(path, fp, out, e);
    else if (magic[0] == 0x89 && magic[1] == 'P' && magic[2] == 'N' && magic[3] == 'G')
        rc = load_png(path, out, e);
    else if (got >= 4 && magic[0] == 0x76 && magic[1] == 0x2f && magic[2] == 0x31 &&
             magic[3] == 0x01)
        rc = load_hdr(path, 1, out, e); /* OpenEXR's magic number */
    else if (got >= 6 && (!memcmp(magic, "#?RADIANCE", 10) || !memcmp(magic, "#?RGBE", 6)))
        rc = load_hdr(path, 0, out, e);
    else
        rc = load_stb(path, out, e); /* BMP, TGA (and the rest stb reads) */
    fclose(fp);
    if (rc == 0 && out->rgb && srgb) {
        out->srgb = 1;
        for (i = 0; i < 256; i++)
            out->lut[i] = tex_srgb_decode(i / 255.0);
    }
    return rc;
}

void tex_free(tex_image *t)
{
    free(t->rgb);
    free(t->hdr);
    t->rgb = NULL;
    t->hdr = NULL;
    t->w = t->h = 0;
}

int tex_loaded(const tex_image *t)
{
    return (t->rgb || t->hdr) && t->w > 0 && t->h > 0;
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

void tex_sample(const tex_image *t, const tex_mapping *m, double u, double v, double rgb[3])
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
    if (fabs(x) > 2e9 || fabs(y) > 2e9) {
        /* a texel index beyond int (u = 1e9 on a texture 3 wide): as at
         * u = v = 0, like the coordinates beyond 1e9 above */
        x = -0.5;
        y = t->h - 0.5;
    }
    x0 = (int)floor(x);
    y0 = (int)floor(y);
    fx = x - x0;
    fy = y - y0;
    x1 = wrap(x0 + 1, t->w, m->tiling);
    y1 = wrap(y0 + 1, t->h, m->tiling);
    x0 = wrap(x0, t->w, m->tiling);
    y0 = wrap(y0, t->h, m->tiling);
    {
        size_t i[4];
        i[0] = ((size_t)y0 * t->w + x0) * 3;
        i[1] = ((size_t)y0 * t->w + x1) * 3;
        i[2] = ((size_t)y1 * t->w + x0) * 3;
        i[3] = ((size_t)y1 * t->w + x1) * 3;
        for (c = 0; c < 3; c++) {
            double q[4];
            int k;
            for (k = 0; k < 4; k++) /* HDR texels are linear; sRGB ones decoded before
                                     * filtering, since light adds linearly */
                q[k] = t->hdr    ? t->hdr[i[k] + c]
                       : t->srgb ? t->lut[t->rgb[i[k] + c]]
                                 : t->rgb[i[k] + c];
            rgb[c] = (1 - fy) * ((1 - fx) * q[0] + fx * q[1]) +
                     fy * ((1 - fx) * q[2] + fx * q[3]);
            if (!t->hdr && !t->srgb)
                rgb[c] /= 255.0; /* the thesis: texel / 255, as before, to the bit */
        }
    }
}
