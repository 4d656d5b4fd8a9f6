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

#include "img.h"
#include "tex.h"
#include "util.h"

static const unsigned char px[2][3][3] = {{{255, 0, 0}, {0, 255, 0}, {0, 0, 255}},
                                          {{255, 255, 255}, {0, 0, 0}, {128, 64, 32}}};

static const char *tmp(const char *name)
{
    static char p[4][256];
    static int k;
    k = (k + 1) % 4;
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
        ck_assert_msg(tex_load(paths[i], 0, &t, &e) == 0, "%s", e.msg);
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
    ck_assert_int_eq(img_write_jpeg(p, rgb, 16, 16, 95, &e), 0);
    ck_assert_msg(tex_load(p, 0, &t, &e) == 0, "%s", e.msg);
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
    ck_assert_int_eq(tex_load(p, 0, &t, &e), -1);
    ck_assert_ptr_nonnull(strstr(e.msg, p));
    f = fopen(p, "wb");
    fwrite("\xFF\xD8\xFF\xE0garbage", 1, 11, f);
    fclose(f);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tex_load(p, 0, &t, &e), -1);
    f = fopen(p, "wb");
    fwrite("hello", 1, 5, f);
    fclose(f);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tex_load(p, 0, &t, &e), -1);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tex_load("/nonexistent.png", 0, &t, &e), -1);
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
    ck_assert_msg(tex_load(p, 1, &t, &e) == 0, "%s", e.msg);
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
    ck_assert_msg(tex_load(p, 0, &t, &e) == 0, "%s", e.msg);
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
        ck_assert_msg(tex_load(paths[f], 1, &t, &e) == 0, "%s", e.msg);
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
    tcase_add_test(t, hdr_texels_negative_or_nan_are_black);
    suite_add_tcase(s, t);
    return s;
}
