/* Textures: the same 3x2 image written as PNG (libpng), BMP and TGA (bytes
 * laid out here by hand from the formats' specifications) and JPEG
 * (lossy: compared loosely) must decode to the same texels; bilinear
 * sampling and 3DS tiling against values worked out by hand; damaged files
 * fail with a message. */
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <jpeglib.h>

#include "img.h"
#include "ldr.h"
#include "tex.h"
#include "util.h"

static const unsigned char px[2][3][3] = {{{255, 0, 0}, {0, 255, 0}, {0, 0, 255}},
                                          {{255, 255, 255}, {0, 0, 0}, {128, 64, 32}}};

/* a scratch path; the last 16 stay valid (a test names up to 6) */
static const char *tmp(const char *name)
{
    static char p[16][256];
    static int k;
    k = (k + 1) % 16;
    snprintf(p[k], sizeof p[k], "/tmp/r_tex_%d_%s", (int)getpid(), name);
    return p[k];
}

static void put16(FILE *f, unsigned v)
{
    fputc(v & 255, f);
    fputc((v >> 8) & 255, f);
}

static void put32(FILE *f, unsigned long v)
{
    put16(f, (unsigned)(v & 0xFFFF));
    put16(f, (unsigned)(v >> 16));
}

static void write_bmp(const char *path)
{
    /* BITMAPFILEHEADER + BITMAPINFOHEADER, 24 bpp, rows bottom-up, BGR,
     * each row padded to 4 bytes */
    FILE *f = fopen(path, "wb");
    int y, x, row = (3 * 3 + 3) & ~3;
    fputc('B', f);
    fputc('M', f);
    put32(f, 54 + (unsigned long)row * 2);
    put32(f, 0);
    put32(f, 54);
    put32(f, 40);
    put32(f, 3);
    put32(f, 2);
    put16(f, 1);
    put16(f, 24);
    put32(f, 0);
    put32(f, (unsigned long)row * 2);
    put32(f, 2835);
    put32(f, 2835);
    put32(f, 0);
    put32(f, 0);
    for (y = 1; y >= 0; y--) {
        for (x = 0; x < 3; x++) {
            fputc(px[y][x][2], f);
            fputc(px[y][x][1], f);
            fputc(px[y][x][0], f);
        }
        for (x = 9; x < row; x++)
            fputc(0, f);
    }
    fclose(f);
}

static void write_tga(const char *path)
{
    /* uncompressed true-colour (type 2), 24 bpp, origin top-left (bit 5 of
     * the descriptor), BGR */
    FILE *f = fopen(path, "wb");
    int y, x;
    fputc(0, f);
    fputc(0, f);
    fputc(2, f);
    put16(f, 0);
    put16(f, 0);
    fputc(0, f);
    put16(f, 0);
    put16(f, 0);
    put16(f, 3);
    put16(f, 2);
    fputc(24, f);
    fputc(0x20, f);
    for (y = 0; y < 2; y++)
        for (x = 0; x < 3; x++) {
            fputc(px[y][x][2], f);
            fputc(px[y][x][1], f);
            fputc(px[y][x][0], f);
        }
    fclose(f);
}

static void write_png_rgb(const char *path, unsigned w, unsigned h, const void *rgb)
{
    png_image im;
    memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    im.width = w;
    im.height = h;
    im.format = PNG_FORMAT_RGB;
    ck_assert(png_image_write_to_file(&im, path, 0, rgb, 0, NULL));
}

static void write_png(const char *path)
{
    write_png_rgb(path, 3, 2, px);
}

START_TEST(formats_decode_alike)
{
    const char *paths[3];
    int i, y, x, c;
    paths[0] = tmp("t.png");
    paths[1] = tmp("t.bmp");
    paths[2] = tmp("t.tga");
    write_png(paths[0]);
    write_bmp(paths[1]);
    write_tga(paths[2]);
    for (i = 0; i < 3; i++) {
        tex_image t;
        err_ctx e;
        err_init(&e, NULL, NULL);
        ck_assert_msg(tex_load(paths[i], 0, TEX_BUDGET, &t, &e) == 0, "%s", e.msg);
        ck_assert_int_eq(t.w, 3);
        ck_assert_int_eq(t.h, 2);
        for (y = 0; y < 2; y++)
            for (x = 0; x < 3; x++)
                for (c = 0; c < 3; c++)
                    ck_assert_msg(t.rgb[(y * 3 + x) * 3 + c] == px[y][x][c], "%s (%d,%d)",
                                  paths[i], x, y);
        tex_free(&t);
        unlink(paths[i]);
    }
}
END_TEST

START_TEST(jpeg_decodes)
{
    /* a flat 16x16 colour survives JPEG to a few levels */
    unsigned char *rgb = malloc(16 * 16 * 3);
    const char *p = tmp("t.jpg");
    tex_image t;
    err_ctx e;
    int i;
    for (i = 0; i < 256; i++) {
        rgb[3 * i] = 200;
        rgb[3 * i + 1] = 100;
        rgb[3 * i + 2] = 50;
    }
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(ldr_write_jpeg(p, rgb, 16, 16, 95, &e), 0);
    ck_assert_msg(tex_load(p, 0, TEX_BUDGET, &t, &e) == 0, "%s", e.msg);
    ck_assert_int_eq(t.w, 16);
    ck_assert_int_eq(t.h, 16);
    for (i = 0; i < 256; i++) {
        ck_assert_int_le(abs(t.rgb[3 * i] - 200), 3);
        ck_assert_int_le(abs(t.rgb[3 * i + 1] - 100), 3);
        ck_assert_int_le(abs(t.rgb[3 * i + 2] - 50), 3);
    }
    tex_free(&t);
    free(rgb);
    unlink(p);
}
END_TEST

START_TEST(bad_files)
{
    const char *p = tmp("bad.png");
    FILE *f = fopen(p, "wb");
    tex_image t;
    err_ctx e;
    fwrite("\x89PNG\r\n\x1a\n\0\0\0", 1, 11, f);
    fclose(f);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tex_load(p, 0, TEX_BUDGET, &t, &e), -1);
    ck_assert_ptr_nonnull(strstr(e.msg, p));
    f = fopen(p, "wb");
    fwrite("\xFF\xD8\xFF\xE0garbage", 1, 11, f);
    fclose(f);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tex_load(p, 0, TEX_BUDGET, &t, &e), -1);
    f = fopen(p, "wb");
    fwrite("hello", 1, 5, f);
    fclose(f);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tex_load(p, 0, TEX_BUDGET, &t, &e), -1);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tex_load("/nonexistent.png", 0, TEX_BUDGET, &t, &e), -1);
    unlink(p);
}
END_TEST

START_TEST(bilinear_and_tiling)
{
    tex_image t;
    tex_mapping m = {1, 1, 0, 0, 0};
    double c[3];
    memset(&t, 0, sizeof t);
    t.w = 3;
    t.h = 2;
    t.rgb = (unsigned char *)px;
    /* texel centres: u = (x + 0.5)/3, v = 1 - (y + 0.5)/2 (v = 0 at the bottom) */
    tex_sample(&t, &m, 0.5 / 3, 0.75, c);
    ck_assert_double_eq_tol(c[0], 1, 1e-12);
    ck_assert_double_eq(c[1], 0);
    ck_assert_double_eq(c[2], 0);
    tex_sample(&t, &m, 2.5 / 3, 0.25, c);
    ck_assert_double_eq_tol(c[0], 128 / 255.0, 1e-12);
    ck_assert_double_eq_tol(c[2], 32 / 255.0, 1e-12);
    /* halfway between red and green texels */
    tex_sample(&t, &m, 1.0 / 3, 0.75, c);
    ck_assert_double_eq_tol(c[0], 0.5, 1e-12);
    ck_assert_double_eq_tol(c[1], 0.5, 1e-12);
    /* repeat: u + 1 is the same */
    tex_sample(&t, &m, 1 + 0.5 / 3, 0.75, c);
    ck_assert_double_eq_tol(c[0], 1, 1e-12);
    /* clamp (0x10, no tiling): far left stays the border texel */
    m.tiling = 0x10;
    tex_sample(&t, &m, -3, 0.75, c);
    ck_assert_double_eq_tol(c[0], 1, 1e-12);
    ck_assert_double_eq(c[1], 0);
    /* mirror (0x2): just beyond the right edge mirrors the last column */
    m.tiling = 0x2;
    tex_sample(&t, &m, 1 + 0.5 / 3, 0.75, c);
    ck_assert_double_eq_tol(c[2], 1, 1e-12);
    /* scale and offset: u' = 2u + 0.5 */
    m.tiling = 0;
    m.u_scale = 2;
    m.u_offset = 0.5;
    tex_sample(&t, &m, (1.5 / 3 - 0.5) / 2, 0.75, c);
    ck_assert_double_eq_tol(c[1], 1, 1e-12);
}
END_TEST

/* coordinates within tex_sample's limit of 1e9 whose texel index is not an
 * int (u x width beyond 2^31: fuzz_tex, doc/fuzzing.md) are sampled as at
 * u = v = 0, as coordinates beyond the limit are; the float-to-int
 * conversion was undefined (UBSan) and gave INT_MIN on x86, and weights of
 * about 1e9 */
START_TEST(huge_coordinates_sampled_as_the_origin)
{
    static const double uv[][2] = {{9e8, 0.5}, {-9e8, 0.5}, {0.5, 9e8}, {0.5, -9e8}, {9e8, 9e8}};
    static const unsigned tilings[] = {0, 0x2, 0x10};
    unsigned char texels[27];
    tex_image t;
    tex_mapping m = {1, 1, 0, 0, 0};
    double c[3], o[3];
    unsigned i, j;
    int k;
    for (k = 0; k < 27; k++)
        texels[k] = (unsigned char)(9 * k + 7);
    memset(&t, 0, sizeof t);
    t.w = t.h = 3; /* u or v of 9e8: a texel index of 2.7e9 */
    t.rgb = texels;
    for (j = 0; j < sizeof tilings / sizeof tilings[0]; j++) {
        m.tiling = tilings[j];
        tex_sample(&t, &m, 0, 0, o);
        for (i = 0; i < sizeof uv / sizeof uv[0]; i++) {
            tex_sample(&t, &m, uv[i][0], uv[i][1], c);
            for (k = 0; k < 3; k++)
                ck_assert_msg(c[k] == o[k], "tiling %#x, u %g, v %g: channel %d is %g, not %g",
                              tilings[j], uv[i][0], uv[i][1], k, c[k], o[k]);
        }
    }
    /* the same through the map's scale: u' = 1e9 u */
    m.tiling = 0;
    m.u_scale = 1e9;
    tex_sample(&t, &m, 0, 0, o);
    tex_sample(&t, &m, 0.9, 0.5, c);
    ck_assert(c[0] == o[0] && c[1] == o[1] && c[2] == o[2]);
}
END_TEST

static int tex_warnings;
static char tex_warning[ERR_MSG_MAX];

static void on_tex_warning(void *user, const char *msg)
{
    (void)user;
    tex_warnings++;
    snprintf(tex_warning, sizeof tex_warning, "%s", msg);
}

/* an OpenEXR texture's negative and NaN texels are black, with one warning
 * naming the file (fuzz_tex, doc/fuzzing.md: they became kd as they were,
 * a negative reflectance, and NaN through the energy rule) */
START_TEST(hdr_texels_negative_or_nan_are_black)
{
    static const float v[3][3] = {{-1, 0.5f, 0.25f}, {0.5f, 1, 2}, {1, NAN, 1}};
    const char *p = tmp("bad_texels.exr");
    img_rgb im;
    tex_image t;
    err_ctx e;
    int x, k;
    ck_assert_int_eq(img_alloc(&im, 3, 1), 0);
    memcpy(im.px, v, sizeof v);
    err_init(&e, NULL, NULL);
    ck_assert_msg(img_write_exr(p, &im, &e) == 0, "%s", e.msg);
    img_free(&im);
    tex_warnings = 0;
    err_init(&e, on_tex_warning, NULL);
    ck_assert_msg(LOAD_TEXTURE(p, &t, &e) == 0, "%s", e.msg);
    ck_assert(t.hdr && t.w == 3 && t.h == 1);
    for (x = 0; x < 3; x++)
        for (k = 0; k < 3; k++)
            ck_assert_msg(t.hdr[3 * x + k] == (x == 1 ? v[x][k] : 0), "texel %d channel %d: %g",
                          x, k, t.hdr[3 * x + k]);
    ck_assert_int_eq(tex_warnings, 1);
    ck_assert_msg(!strncmp(tex_warning, p, strlen(p)) && strstr(tex_warning, "2 texels"), "%s",
                  tex_warning);
    tex_free(&t);
    unlink(p);
}
END_TEST

/* IEC 61966-2-1's transfer function, written out here from the standard:
 * the piecewise curve, not a bare power */
static double iec_decode(double c)
{
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

START_TEST(srgb_curve)
{
    static const double cs[] = {0, 0.001, 0.02, 0.04045, 0.0405, 0.1, 0.2, 0.5, 0.735, 0.9, 1};
    size_t i;
    for (i = 0; i < sizeof cs / sizeof cs[0]; i++) {
        double l = iec_decode(cs[i]);
        ck_assert_double_eq_tol(tex_srgb_decode(cs[i]), l, 1e-12);
        /* the inverse; the standard's two pieces meet only to 1e-7, at
         * 0.0031308 on one side and 0.04045 / 12.92 on the other */
        ck_assert_double_eq_tol(tex_srgb_encode(l), cs[i], 1e-6);
    }
    /* values from the standard's tables: mid-grey 0.5 is 21.4 % reflectance,
     * the breakpoint 0.04045 is 0.0031308 */
    ck_assert_double_eq_tol(tex_srgb_decode(0.5), 0.214041140, 1e-9);
    ck_assert_double_eq_tol(tex_srgb_decode(0.04045), 0.0031308050, 1e-9);
    ck_assert_double_eq_tol(tex_srgb_encode(0.0031308), 0.04044994, 1e-8);
    ck_assert_double_eq_tol(tex_srgb_decode(128 / 255.0), 0.215860500, 1e-9);
    /* the linear toe: a bare 2.2 power would give 0.02^2.2 = 1.8e-4 */
    ck_assert_double_eq_tol(tex_srgb_decode(0.02), 0.02 / 12.92, 1e-15);
    ck_assert_double_ne_tol(tex_srgb_decode(0.02), pow(0.02, 2.2), 1e-3);
}
END_TEST

/* a PNG of known bytes decodes to the standard's linear values with
 * srgb, to byte / 255 without; bilinear filtering averages the decoded
 * texels (light adds linearly), not the bytes */
START_TEST(srgb_texture_decoding)
{
    static const unsigned char b[1][2][3] = {{{0, 10, 128}, {255, 200, 30}}};
    const char *p = tmp("srgb.png");
    tex_image t;
    tex_mapping m = {1, 1, 0, 0, 0x10};
    err_ctx e;
    double c[3];
    int k, x;
    write_png_rgb(p, 2, 1, b);
    err_init(&e, NULL, NULL);
    ck_assert_msg(tex_load(p, 1, TEX_BUDGET, &t, &e) == 0, "%s", e.msg);
    ck_assert(t.rgb && !t.hdr && t.srgb);
    for (x = 0; x < 2; x++) {
        tex_sample(&t, &m, (x + 0.5) / 2, 0.5, c);
        for (k = 0; k < 3; k++)
            ck_assert_double_eq_tol(c[k], iec_decode(b[0][x][k] / 255.0), 1e-12);
    }
    tex_sample(&t, &m, 0.5, 0.5, c); /* halfway between the two texels */
    for (k = 0; k < 3; k++)
        ck_assert_double_eq_tol(
            c[k], 0.5 * (iec_decode(b[0][0][k] / 255.0) + iec_decode(b[0][1][k] / 255.0)), 1e-12);
    tex_free(&t);
    /* color_encoding linear: the bytes as they are, as the thesis */
    ck_assert_msg(tex_load(p, 0, TEX_BUDGET, &t, &e) == 0, "%s", e.msg);
    ck_assert(!t.srgb);
    tex_sample(&t, &m, 0.5, 0.5, c);
    for (k = 0; k < 3; k++)
        ck_assert_double_eq_tol(c[k], 0.5 * (b[0][0][k] + b[0][1][k]) / 255.0, 1e-12);
    tex_free(&t);
    unlink(p);
}
END_TEST

/* .hdr and .exr textures are linear: read as the image readers read them,
 * values above 1 kept, never put through the sRGB curve */
START_TEST(hdr_textures)
{
    static const float v[2][3] = {{0.25f, 2.0f, 8.5f}, {0.0f, 0.5f, 0.125f}};
    const char *paths[2];
    int f, x, k;
    paths[0] = tmp("t.hdr");
    paths[1] = tmp("t.exr");
    for (f = 0; f < 2; f++) {
        img_rgb im;
        tex_image t;
        tex_mapping m = {1, 1, 0, 0, 0x10};
        err_ctx e;
        double c[3];
        err_init(&e, NULL, NULL);
        ck_assert_int_eq(img_alloc(&im, 2, 1), 0);
        memcpy(im.px, v, sizeof v);
        ck_assert_msg((f ? img_write_exr(paths[f], &im, &e) : img_write_hdr(paths[f], &im, &e)) ==
                          0,
                      "%s", e.msg);
        img_free(&im);
        ck_assert_msg(tex_load(paths[f], 1, TEX_BUDGET, &t, &e) == 0, "%s", e.msg);
        ck_assert(t.hdr);
        ck_assert(!t.rgb);
        ck_assert(tex_loaded(&t));
        ck_assert_int_eq(t.w, 2);
        ck_assert_int_eq(t.h, 1);
        for (x = 0; x < 2; x++) {
            tex_sample(&t, &m, (x + 0.5) / 2, 0.5, c);
            for (k = 0; k < 3; k++) {
                /* EXR's halves hold these exactly; RGBE within its step
                 * (2^-8 of the pixel's largest channel, decoded centred) */
                double tol = f ? 0 : v[x][0] + v[x][1] + v[x][2] > 8 ? 8.5 / 128 : 0.5 / 128;
                ck_assert_msg(fabs(c[k] - v[x][k]) <= tol, "%s texel %d ch %d: %g vs %g",
                              paths[f], x, k, c[k], v[x][k]);
            }
        }
        tex_free(&t);
        ck_assert(!tex_loaded(&t));
        unlink(paths[f]);
    }
}
END_TEST

/* warnings a load gave: how many, and the last */
typedef struct {
    int n;
    char last[ERR_MSG_MAX];
} warnings;

static void on_warning(void *user, const char *msg)
{
    warnings *w = user;
    w->n++;
    snprintf(w->last, sizeof w->last, "%s", msg);
}

/* tex_load with `budget`, its warnings into *w; 0 or -1, e.msg set */
static int load_within(const char *path, size_t budget, tex_image *t, err_ctx *e, warnings *w)
{
    memset(w, 0, sizeof *w);
    err_init(e, on_warning, w);
    return tex_load(path, 1, budget, t, e);
}

static unsigned char *ut_image(int w, int h, int noise)
{
    unsigned char *rgb = malloc((size_t)w * h * 3);
    unsigned s = 12345;
    int i;
    for (i = 0; i < w * h; i++) {
        s = s * 1103515245u + 12345u;
        rgb[3 * i] = noise ? (unsigned char)(s >> 16) : 200;
        rgb[3 * i + 1] = noise ? (unsigned char)(s >> 8) : 100;
        rgb[3 * i + 2] = noise ? (unsigned char)(s >> 24) : 50;
    }
    return rgb;
}

/* issue 22: a texture's size is read from its header and held to the
 * budget before its texels are allocated: a JPEG is decoded at the
 * largest m/8 of its size that fits, with one warning naming the file,
 * its size, the budget and what was done; other formats are refused with
 * that message */
START_TEST(texture_budget)
{
    unsigned char *rgb = ut_image(64, 64, 0);
    const char *j = tmp("b.jpg"), *p = tmp("b.png"), *bmp = tmp("b.bmp"), *tga = tmp("b.tga");
    const char *hdr = tmp("b.hdr"), *exr = tmp("b.exr");
    tex_image t;
    err_ctx e;
    warnings w;
    img_rgb im;
    char want[512];
    int i;
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(ldr_write_jpeg(j, rgb, 64, 64, 95, &e), 0);
    write_png_rgb(p, 64, 64, rgb);
    /* 64 x 64 x 3 = 12288 bytes: the whole size fits exactly, no word */
    ck_assert_msg(load_within(j, 12288, &t, &e, &w) == 0, "%s", e.msg);
    ck_assert(t.w == 64 && t.h == 64 && w.n == 0);
    tex_free(&t);
    /* 4/8 would be 32 x 32 x 3 = 3072 bytes: 3/8, 24 x 24, is the largest */
    ck_assert_msg(load_within(j, 3000, &t, &e, &w) == 0, "%s", e.msg);
    ck_assert_int_eq(t.w, 24);
    ck_assert_int_eq(t.h, 24);
    snprintf(want, sizeof want,
             "%s: 64 x 64 texels (12.0 KiB) exceed the texture budget of 2.9 KiB: decoded at "
             "3/8 of their size, 24 x 24",
             j);
    ck_assert_int_eq(w.n, 1);
    ck_assert_str_eq(w.last, want);
    ck_assert_uint_eq(tex_bytes(&t), 24 * 24 * 3);
    for (i = 0; i < 24 * 24; i++) /* the flat colour, scaled by libjpeg's DCT */
        ck_assert(abs(t.rgb[3 * i] - 200) <= 3 && abs(t.rgb[3 * i + 1] - 100) <= 3 &&
                  abs(t.rgb[3 * i + 2] - 50) <= 3);
    tex_free(&t);
    /* 1/8 is 8 x 8 x 3 = 192 bytes */
    ck_assert_int_eq(load_within(j, 191, &t, &e, &w), -1);
    ck_assert_ptr_null(t.rgb);
    ck_assert_msg(strstr(e.msg, j) == e.msg && strstr(e.msg, "even at 1/8 of their size"), "%s",
                  e.msg);
    /* the others are not decoded smaller: refused from their headers */
    ck_assert_int_eq(load_within(p, 10000, &t, &e, &w), -1);
    snprintf(want, sizeof want,
             "%s: 64 x 64 texels (12.0 KiB) exceed the texture budget of 9.8 KiB (only JPEG "
             "textures are decoded smaller: scale the file down)",
             p);
    ck_assert_str_eq(e.msg, want);
    write_bmp(bmp);
    write_tga(tga);
    ck_assert_int_eq(load_within(bmp, 17, &t, &e, &w), -1); /* 3 x 2 x 3 = 18 */
    ck_assert_ptr_nonnull(strstr(e.msg, "3 x 2 texels"));
    ck_assert_int_eq(load_within(tga, 17, &t, &e, &w), -1);
    ck_assert_ptr_nonnull(strstr(e.msg, "3 x 2 texels"));
    ck_assert_int_eq(load_within(tga, 18, &t, &e, &w), 0);
    tex_free(&t);
    /* float texels: 12 bytes each, 2 x 1 of them 24 */
    ck_assert_int_eq(img_alloc(&im, 2, 1), 0);
    ck_assert_int_eq(img_write_hdr(hdr, &im, &e), 0);
    ck_assert_int_eq(img_write_exr(exr, &im, &e), 0);
    img_free(&im);
    for (i = 0; i < 2; i++) {
        const char *f = i ? exr : hdr;
        ck_assert_int_eq(load_within(f, 23, &t, &e, &w), -1);
        ck_assert_msg(strstr(e.msg, "2 x 1 texels (0.0 KiB) exceed the texture budget"), "%s",
                      e.msg);
        ck_assert_msg(load_within(f, 24, &t, &e, &w) == 0, "%s", e.msg);
        ck_assert_uint_eq(tex_bytes(&t), 24);
        tex_free(&t);
    }
    unlink(j);
    unlink(p);
    unlink(bmp);
    unlink(tga);
    unlink(hdr);
    unlink(exr);
    free(rgb);
}
END_TEST

static int load_limited(void *path, char *msg, size_t n)
{
    tex_image t;
    err_ctx e;
    int rc;
    err_init(&e, NULL, NULL);
    rc = tex_load(path, 1, TEX_BUDGET, &t, &e);
    snprintf(msg, n, "%s", e.msg);
    if (rc == 0)
        tex_free(&t);
    return rc;
}

/* file bytes: the whole of path, `cut` bytes fewer, `extra` inserted at
 * `at` (at == 0: none) */
static void rewrite(const char *path, const char *to, size_t cut, size_t at, const void *extra,
                    size_t nextra)
{
    size_t n;
    unsigned char *d = ut_read(path, &n);
    FILE *f = fopen(to, "wb");
    ck_assert(d && f && cut < n);
    if (at) {
        fwrite(d, 1, at, f);
        fwrite(extra, 1, nextra, f);
        fwrite(d + at, 1, n - cut - at, f);
    } else {
        fwrite(d, 1, n - cut, f);
    }
    fclose(f);
    free(d);
}

/* issue 22: libjpeg's warnings were discarded, so a JPEG cut in half was
 * used half grey, and one whose header claims 30000 x 30000 took 2.7 GB
 * of grey; data that ends before the image is now refused at the first
 * such warning (also a BMP or TGA that stb_image would fill with black),
 * and damage a decoder repairs (bytes before a marker, a bad CRC in a PNG
 * text chunk) is a warning naming the file, the texture used */
/* a progressive JPEG of w x h noise (libjpeg's simple progression) */
static void write_progressive_jpeg(const char *path, int w, int h, const unsigned char *rgb)
{
    struct jpeg_compress_struct c;
    struct jpeg_error_mgr err;
    FILE *fp = fopen(path, "wb");
    int y;
    ck_assert_ptr_nonnull(fp);
    c.err = jpeg_std_error(&err);
    jpeg_create_compress(&c);
    jpeg_stdio_dest(&c, fp);
    c.image_width = (JDIMENSION)w;
    c.image_height = (JDIMENSION)h;
    c.input_components = 3;
    c.in_color_space = JCS_RGB;
    jpeg_set_defaults(&c);
    jpeg_simple_progression(&c);
    jpeg_start_compress(&c, TRUE);
    for (y = 0; y < h; y++) {
        JSAMPROW row = (JSAMPROW)(rgb + (size_t)y * w * 3);
        jpeg_write_scanlines(&c, &row, 1);
    }
    jpeg_finish_compress(&c);
    jpeg_destroy_compress(&c);
    fclose(fp);
}

/* review of issue 22: libjpeg holds a progressive JPEG's coefficients
 * at full size whatever size it decodes to (a 20000 x 20000 file of
 * 2.3 MB took 1.3 GB "decoded at 3/8"): they count in the budget, and a
 * file whose coefficients exceed it is refused before decoding */
START_TEST(progressive_jpeg_budget)
{
    unsigned char *rgb = ut_image(64, 64, 1);
    const char *j = tmp("p.jpg");
    tex_image t;
    err_ctx e;
    warnings w;
    write_progressive_jpeg(j, 64, 64, rgb);
    /* 4:2:0: 64 luma blocks and 16 of each chroma, 128 bytes each: 12288
     * bytes of coefficients, beside 12288 of texels at full size */
    ck_assert_msg(load_within(j, 24576, &t, &e, &w) == 0, "%s", e.msg);
    ck_assert(t.w == 64 && t.h == 64 && w.n == 0);
    tex_free(&t);
    /* what the coefficients leave: 3000 bytes, 3/8 of the size */
    ck_assert_msg(load_within(j, 12288 + 3000, &t, &e, &w) == 0, "%s", e.msg);
    ck_assert(t.w == 24 && t.h == 24 && w.n == 1);
    tex_free(&t);
    ck_assert_int_eq(load_within(j, 12287, &t, &e, &w), -1);
    ck_assert_ptr_null(t.rgb);
    ck_assert_msg(strstr(e.msg, j) == e.msg &&
                      strstr(e.msg, "a progressive JPEG of 64 x 64 texels, whose decoding holds "
                                    "12.0 KiB of coefficients, more than the texture budget"),
                  "%s", e.msg);
    free(rgb);
    unlink(j);
}
END_TEST

START_TEST(damaged_textures_said)
{
    unsigned char *rgb = ut_image(64, 64, 1);
    const char *j = tmp("d.jpg"), *bad = tmp("d_bad.jpg"), *p = tmp("d.png");
    const char *badp = tmp("d_bad.png"), *bmp = tmp("d.bmp"), *tga = tmp("d.tga");
    tex_image t;
    err_ctx e;
    warnings w;
    char msg[1024];
    size_t n, i;
    unsigned char *d;
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(ldr_write_jpeg(j, rgb, 64, 64, 90, &e), 0);
    d = ut_read(j, &n);
    /* cut in half */
    rewrite(j, bad, n / 2, 0, NULL, 0);
    ck_assert_int_eq(load_within(bad, TEX_BUDGET, &t, &e, &w), -1);
    ck_assert_msg(strstr(e.msg, bad) == e.msg &&
                      strstr(e.msg, "truncated (libjpeg: Premature end of JPEG file)"),
                  "%s", e.msg);
    /* stray bytes before the end marker (more than the decoder reads
     * ahead): skipped, said, the texture used */
    memset(msg, 0, sizeof msg);
    rewrite(j, bad, 0, n - 2, msg, 64);
    ck_assert_msg(load_within(bad, TEX_BUDGET, &t, &e, &w) == 0, "%s", e.msg);
    ck_assert_int_eq(w.n, 1);
    ck_assert_msg(strstr(w.last, bad) == w.last &&
                      strstr(w.last, "damaged JPEG data (libjpeg: Corrupt JPEG data: ") &&
                      strstr(w.last, "extraneous bytes before marker 0xd9)"),
                  "%s", w.last);
    tex_free(&t);
    /* the frame header's height and width patched to 30000 x 30000 */
    for (i = 0; i + 9 < n && !(d[i] == 0xFF && d[i + 1] == 0xC0); i++)
        ;
    ck_assert_uint_lt(i + 9, n);
    d[i + 5] = d[i + 7] = 30000 >> 8;
    d[i + 6] = d[i + 8] = 30000 & 255;
    {
        FILE *f = fopen(bad, "wb");
        fwrite(d, 1, n, f);
        fclose(f);
    }
    ck_assert_int_eq(load_within(bad, TEX_BUDGET, &t, &e, &w), -1);
    ck_assert_msg(strstr(e.msg, "truncated (libjpeg: Corrupt JPEG data: premature end of data "
                                "segment)"),
                  "%s", e.msg);
    if (!ut_asan()) { /* the grey would need 2.7 GB */
        ck_assert_int_eq(ut_limited((size_t)1 << 30, load_limited, (void *)bad, msg, sizeof msg),
                         -1);
        ck_assert_msg(strstr(msg, "truncated"), "under 1 GB: %s", msg);
    }
    free(d);
    /* PNG: cut (libpng's error), and a text chunk with a bad CRC (its warning) */
    write_png_rgb(p, 64, 64, rgb);
    d = ut_read(p, &n);
    rewrite(p, badp, n / 2, 0, NULL, 0);
    ck_assert_int_eq(load_within(badp, TEX_BUDGET, &t, &e, &w), -1);
    ck_assert_ptr_nonnull(strstr(e.msg, badp));
    rewrite(p, badp, 0, 33, "\0\0\0\4gAMA\0\0\xb1\x8f\0\0\0\0", 16);
    ck_assert_msg(load_within(badp, TEX_BUDGET, &t, &e, &w) == 0, "%s", e.msg);
    ck_assert_int_eq(w.n, 1);
    ck_assert_msg(strstr(w.last, badp) == w.last && strstr(w.last, "damaged PNG (libpng: ") &&
                      strstr(w.last, "CRC"),
                  "%s", w.last);
    tex_free(&t);
    free(d);
    /* BMP and TGA without their last pixel */
    write_bmp(bmp);
    write_tga(tga);
    rewrite(bmp, bad, 6, 0, NULL, 0);
    ck_assert_int_eq(load_within(bad, TEX_BUDGET, &t, &e, &w), -1);
    ck_assert_msg(strstr(e.msg, "truncated (the file ends before its 3 x 2 pixels do)"), "%s",
                  e.msg);
    rewrite(tga, bad, 3, 0, NULL, 0);
    ck_assert_int_eq(load_within(bad, TEX_BUDGET, &t, &e, &w), -1);
    ck_assert_msg(strstr(e.msg, "truncated (the file ends before its 3 x 2 pixels do)"), "%s",
                  e.msg);
    ck_assert_msg(load_within(tga, TEX_BUDGET, &t, &e, &w) == 0 && w.n == 0, "%s", e.msg);
    tex_free(&t);
    unlink(j);
    unlink(bad);
    unlink(p);
    unlink(badp);
    unlink(bmp);
    unlink(tga);
    free(rgb);
}
END_TEST

Suite *suite_tex(void)
{
    Suite *s = suite_create("tex");
    TCase *t = tcase_create("tex");
    tcase_add_test(t, formats_decode_alike);
    tcase_add_test(t, jpeg_decodes);
    tcase_add_test(t, bad_files);
    tcase_add_test(t, bilinear_and_tiling);
    tcase_add_test(t, huge_coordinates_sampled_as_the_origin);
    tcase_add_test(t, srgb_curve);
    tcase_add_test(t, srgb_texture_decoding);
    tcase_add_test(t, hdr_textures);
    tcase_add_test(t, texture_budget);
    tcase_add_test(t, progressive_jpeg_budget);
    tcase_add_test(t, damaged_textures_said);
    tcase_add_test(t, hdr_texels_negative_or_nan_are_black);
    suite_add_tcase(s, t);
    return s;
}
