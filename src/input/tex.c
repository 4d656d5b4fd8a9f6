#include "tex.h"

#include <ctype.h>
#include <math.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jpeglib.h>
#include <jerror.h>
#include <png.h>
#include <stb/stb_image.h>

#include "fio.h"
#include "img.h"
#include "jpg.h"

/* bytes for a message: "2575 MiB", "12.0 KiB" */
static const char *size_text(double bytes, char buf[32])
{
    if (bytes >= 1024.0 * 1024.0)
        snprintf(buf, 32, "%.0f MiB", bytes / (1024.0 * 1024.0));
    else
        snprintf(buf, 32, "%.1f KiB", bytes / 1024.0);
    return buf;
}

/* 0 when w x h texels of `bytes` each fit the budget, else -1 with e set
 * naming the file, its size and the budget (for the formats that are not
 * decoded smaller) */
static int within_budget(const char *path, double w, double h, int bytes, size_t budget,
                         err_ctx *e)
{
    char a[32], b[32];
    if (w * h * bytes <= (double)budget)
        return 0;
    return err_set(e,
                   "%s: %.0f x %.0f texels (%s) exceed the texture budget of %s (only JPEG "
                   "textures are decoded smaller: scale the file down)",
                   path, w, h, size_text(w * h * bytes, a), size_text((double)budget, b));
}

/* ---- JPEG ------------------------------------------------------------------ */

typedef struct {
    jpg_err j;     /* first (jpg.h): the error, or the first warning */
    int truncated; /* the data ended before the image */
    long warnings;
} jpeg_err;

/* libjpeg's level -1 messages are about the data, which it repairs or
 * fills in; levels 0 and up are its trace.  Data that ends before the
 * image does (the file cut: "Premature end of JPEG file"; a marker where
 * data should be: "premature end of data segment") leaves the rest of the
 * image grey: the texture is refused, as a cut PNG is, without decoding
 * the grey.  Other damage is counted, its first message kept for one
 * warning. */
static void jpeg_warning(j_common_ptr c, int level)
{
    jpeg_err *je = (jpeg_err *)c->err;
    if (level >= 0)
        return;
    if (c->err->msg_code == JWRN_JPEG_EOF || c->err->msg_code == JWRN_HIT_MARKER) {
        (*c->err->format_message)(c, je->j.msg);
        je->truncated = 1;
        longjmp(je->j.jump, 1);
    }
    if (je->warnings++ == 0)
        (*c->err->format_message)(c, je->j.msg);
}

/* the largest of libjpeg's scales m/8 (m = 8..1: its DCT scaling, no cost)
 * whose texels fit the budget; 0 when none does.  d's output size is the
 * chosen one's. */
static int jpeg_scale(struct jpeg_decompress_struct *d, size_t budget)
{
    int m;
    for (m = 8; m >= 1; m--) {
        d->scale_num = (unsigned)m;
        d->scale_denom = 8;
        jpeg_calc_output_dimensions(d);
        if ((double)d->output_width * d->output_height * 3 <= (double)budget)
            return m;
    }
    return 0;
}

/* The bytes libjpeg holds for a progressive (multi-scan) JPEG's DCT
 * coefficients: the whole image at full size (jdcoefct.c's virtual
 * arrays, a block of 64 JCOEFs per 8 x 8 of each component, rounded up
 * to its sampling factors), whatever size it is decoded at.  0 for a
 * baseline JPEG, which is decoded a row of blocks at a time. */
static double jpeg_coefficients(const struct jpeg_decompress_struct *d)
{
    double bytes = 0;
    int c;
    if (!jpeg_has_multiple_scans((j_decompress_ptr)d))
        return 0;
    for (c = 0; c < d->num_components; c++) {
        const jpeg_component_info *ci = &d->comp_info[c];
        double w = ci->h_samp_factor, h = ci->v_samp_factor;
        w *= ceil((double)ci->width_in_blocks / w);
        h *= ceil((double)ci->height_in_blocks / h);
        bytes += w * h * DCTSIZE2 * sizeof(JCOEF);
    }
    return bytes;
}

static int load_jpeg(const char *path, FILE *fp, size_t budget, tex_image *out, err_ctx *e)
{
    struct jpeg_decompress_struct d;
    jpeg_err je;
    unsigned char *volatile rgb = NULL;
    double full, coef;
    char a[32], b[32];
    int m;
    memset(&d, 0, sizeof d);
    memset(&je, 0, sizeof je);
    d.err = jpg_err_init(&je.j);
    je.j.mgr.emit_message = jpeg_warning;
    if (setjmp(je.j.jump)) {
        jpeg_destroy_decompress(&d);
        free(rgb);
        if (je.truncated)
            return err_set(e, "%s: truncated (libjpeg: %s); the rest of the image would be grey",
                           path, je.j.msg);
        return err_set(e, "%s: not a readable JPEG: %s", path, je.j.msg);
    }
    jpeg_create_decompress(&d);
    jpeg_stdio_src(&d, fp);
    jpeg_read_header(&d, TRUE);
    d.out_color_space = JCS_RGB;
    if (d.num_components < 1 || d.image_width == 0 || d.image_height == 0 ||
        d.image_width > 65535 || d.image_height > 65535) {
        jpeg_destroy_decompress(&d);
        return err_set(e, "%s: unsupported JPEG layout", path);
    }
    /* the size from the header, before anything is allocated; a
     * progressive JPEG's coefficients count first, since decoding it
     * smaller does not make them fewer */
    full = (double)d.image_width * d.image_height * 3;
    coef = jpeg_coefficients(&d);
    if (coef > (double)budget) {
        err_record(e,
                   "%s: a progressive JPEG of %u x %u texels, whose decoding holds %s of "
                   "coefficients, more than the texture budget of %s (save it as a baseline "
                   "JPEG to have it decoded smaller)",
                   path, d.image_width, d.image_height, size_text(coef, a),
                   size_text((double)budget, b));
        jpeg_destroy_decompress(&d);
        return -1;
    }
    m = jpeg_scale(&d, budget - (size_t)coef);
    if (m == 0) {
        err_record(e,
                   "%s: %u x %u texels (%s) exceed the texture budget of %s even at 1/8 of "
                   "their size",
                   path, d.image_width, d.image_height, size_text(full, a),
                   size_text((double)budget, b));
        jpeg_destroy_decompress(&d);
        return -1;
    }
    jpeg_start_decompress(&d);
    if (d.output_components != 3) {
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
    if (je.warnings)
        err_warn(e, "%s: damaged JPEG data (libjpeg: %s%s); the texture is used as decoded", path,
                 je.j.msg, je.warnings > 1 ? ", and more" : "");
    if (m < 8)
        err_warn(e,
                 "%s: %u x %u texels (%s) exceed the texture budget of %s: decoded at %d/8 of "
                 "their size, %u x %u",
                 path, d.image_width, d.image_height, size_text(full, a),
                 size_text((double)budget, b), m, d.output_width, d.output_height);
    out->w = (int)d.output_width;
    out->h = (int)d.output_height;
    out->rgb = rgb;
    jpeg_destroy_decompress(&d);
    return 0;
}

/* ---- PNG ------------------------------------------------------------------- */

static int load_png(const char *path, size_t budget, tex_image *out, err_ctx *e)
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
    if (within_budget(path, img.width, img.height, 3, budget, e)) {
        png_image_free(&img);
        return -1;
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
    /* libpng reads past damage it calls benign (a bad CRC in an ancillary
     * chunk, data after the image): said, and the texels used */
    if (img.warning_or_error & PNG_IMAGE_WARNING)
        err_warn(e, "%s: damaged PNG (libpng: %s); the texture is used as read", path,
                 img.message);
    out->w = (int)img.width;
    out->h = (int)img.height;
    out->rgb = buf;
    return 0;
}

/* ---- BMP, TGA ---------------------------------------------------------------- */

/* stb_image reads through these, so that a file that ends before its
 * image does is seen: stb fills the rest with zeros without a word, and
 * the reader is asked for bytes the file does not have */
typedef struct {
    FILE *fp;
    int ran_out;
} stb_src;

static int stb_read(void *user, char *data, int size)
{
    stb_src *s = user;
    size_t n = size > 0 ? fread(data, 1, (size_t)size, s->fp) : 0;
    if (n == 0 && size > 0)
        s->ran_out = 1;
    return (int)n;
}

static void stb_skip(void *user, int n)
{
    stb_src *s = user;
    if (fseek(s->fp, n, SEEK_CUR) != 0)
        s->ran_out = 1;
}

static int stb_eof(void *user)
{
    stb_src *s = user;
    /* an fseek past the end clears the end-of-file flag: what stb_read and
     * stb_skip saw counts too (else stb asks for ever, as the fuzzer found) */
    return s->ran_out || feof(s->fp) || ferror(s->fp);
}

static int load_stb(const char *path, FILE *fp, size_t budget, tex_image *out, err_ctx *e)
{
    stbi_io_callbacks io;
    stb_src src;
    int w, h, n;
    unsigned char *p;
    io.read = stb_read;
    io.skip = stb_skip;
    io.eof = stb_eof;
    src.fp = fp;
    src.ran_out = 0;
    if (!stbi_info_from_callbacks(&io, &src, &w, &h, &n) || w <= 0 || h <= 0 || w > 65535 ||
        h > 65535)
        return err_set(e, "%s: not a readable image (%s)", path,
                       stbi_failure_reason() ? stbi_failure_reason() : "unknown format");
    if (within_budget(path, w, h, 3, budget, e))
        return -1;
    rewind(fp);
    src.ran_out = 0;
    p = stbi_load_from_callbacks(&io, &src, &w, &h, &n, 3);
    if (!p)
        return err_set(e, "%s: not a readable image (%s)", path, stbi_failure_reason());
    if (src.ran_out) {
        stbi_image_free(p);
        return err_set(e, "%s: truncated (the file ends before its %d x %d pixels do)", path, w,
                       h);
    }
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

static int load_hdr(const char *path, int exr, size_t budget, tex_image *out, err_ctx *e)
{
    img_rgb im;
    int w, h, bad;
    /* the header's size first: float texels take 12 bytes each */
    if (img_read_size(path, &w, &h, e) != 0 || within_budget(path, w, h, 12, budget, e))
        return -1;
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

int tex_load(const char *path, int srgb, size_t budget, tex_image *out, err_ctx *e)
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
        rc = load_jpeg(path, fp, budget, out, e);
    else if (magic[0] == 0x89 && magic[1] == 'P' && magic[2] == 'N' && magic[3] == 'G')
        rc = load_png(path, budget, out, e);
    else if (got >= 4 && magic[0] == 0x76 && magic[1] == 0x2f && magic[2] == 0x31 &&
             magic[3] == 0x01)
        rc = load_hdr(path, 1, budget, out, e); /* OpenEXR's magic number */
    else if (got >= 6 && (!memcmp(magic, "#?RADIANCE", 10) || !memcmp(magic, "#?RGBE", 6)))
        rc = load_hdr(path, 0, budget, out, e);
    else
        rc = load_stb(path, fp, budget, out, e); /* BMP, TGA (and the rest stb reads) */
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

size_t tex_bytes(const tex_image *t)
{
    return (size_t)t->w * (size_t)t->h * 3 * (t->hdr ? sizeof *t->hdr : 1);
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
