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

static void write_png(const char *path)
{
    png_image im;
    memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    im.width = 3;
    im.height = 2;
    im.format = PNG_FORMAT_RGB;
    ck_assert(png_image_write_to_file(&im, path, 0, px, 0, NULL));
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
        tx_image t;
        err_ctx e;
        err_init(&e, NULL, NULL);
        ck_assert_msg(tx_load(paths[i], &t, &e) == 0, "%s", e.msg);
        ck_assert_int_eq(t.w, 3);
        ck_assert_int_eq(t.h, 2);
        for (y = 0; y < 2; y++)
            for (x = 0; x < 3; x++)
                for (c = 0; c < 3; c++)
                    ck_assert_msg(t.rgb[(y * 3 + x) * 3 + c] == px[y][x][c], "%s (%d,%d)", paths[i], x, y);
        tx_free(&t);
        unlink(paths[i]);
    }
}
END_TEST

START_TEST(jpeg_decodes)
{
    /* a flat 16x16 colour survives JPEG to a few levels */
    unsigned char *rgb = malloc(16 * 16 * 3);
    const char *p = tmp("t.jpg");
    tx_image t;
    err_ctx e;
    int i;
    for (i = 0; i < 256; i++) {
        rgb[3 * i] = 200;
        rgb[3 * i + 1] = 100;
        rgb[3 * i + 2] = 50;
    }
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(img_write_jpeg(p, rgb, 16, 16, 95, &e), 0);
    ck_assert_msg(tx_load(p, &t, &e) == 0, "%s", e.msg);
    ck_assert(t.w == 16 && t.h == 16);
    for (i = 0; i < 256; i++)
        ck_assert(abs(t.rgb[3 * i] - 200) <= 3 && abs(t.rgb[3 * i + 1] - 100) <= 3 &&
                  abs(t.rgb[3 * i + 2] - 50) <= 3);
    tx_free(&t);
    free(rgb);
    unlink(p);
}
END_TEST

START_TEST(bad_files)
{
    const char *p = tmp("bad.png");
    FILE *f = fopen(p, "wb");
    tx_image t;
    err_ctx e;
    fwrite("\x89PNG\r\n\x1a\n\0\0\0", 1, 11, f);
    fclose(f);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tx_load(p, &t, &e), -1);
    ck_assert_ptr_nonnull(strstr(e.msg, p));
    f = fopen(p, "wb");
    fwrite("\xFF\xD8\xFF\xE0garbage", 1, 11, f);
    fclose(f);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tx_load(p, &t, &e), -1);
    f = fopen(p, "wb");
    fwrite("hello", 1, 5, f);
    fclose(f);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tx_load(p, &t, &e), -1);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tx_load("/nonexistent.png", &t, &e), -1);
    unlink(p);
}
END_TEST

START_TEST(bilinear_and_tiling)
{
    tx_image t;
    tx_mapping m = {1, 1, 0, 0, 0};
    double c[3];
    t.w = 3;
    t.h = 2;
    t.rgb = (unsigned char *)px;
    /* texel centres: u = (x + 0.5)/3, v = 1 - (y + 0.5)/2 (v = 0 at the bottom) */
    tx_sample(&t, &m, 0.5 / 3, 0.75, c);
    ck_assert(fabs(c[0] - 1) < 1e-12 && c[1] == 0 && c[2] == 0);
    tx_sample(&t, &m, 2.5 / 3, 0.25, c);
    ck_assert(fabs(c[0] - 128 / 255.0) < 1e-12 && fabs(c[2] - 32 / 255.0) < 1e-12);
    /* halfway between red and green texels */
    tx_sample(&t, &m, 1.0 / 3, 0.75, c);
    ck_assert(fabs(c[0] - 0.5) < 1e-12 && fabs(c[1] - 0.5) < 1e-12);
    /* repeat: u + 1 is the same */
    tx_sample(&t, &m, 1 + 0.5 / 3, 0.75, c);
    ck_assert(fabs(c[0] - 1) < 1e-12);
    /* clamp (0x10, no tiling): far left stays the border texel */
    m.tiling = 0x10;
    tx_sample(&t, &m, -3, 0.75, c);
    ck_assert(fabs(c[0] - 1) < 1e-12 && c[1] == 0);
    /* mirror (0x2): just beyond the right edge mirrors the last column */
    m.tiling = 0x2;
    tx_sample(&t, &m, 1 + 0.5 / 3, 0.75, c);
    ck_assert(fabs(c[2] - 1) < 1e-12);
    /* scale and offset: u' = 2u + 0.5 */
    m.tiling = 0;
    m.u_scale = 2;
    m.u_offset = 0.5;
    tx_sample(&t, &m, (1.5 / 3 - 0.5) / 2, 0.75, c);
    ck_assert(fabs(c[1] - 1) < 1e-12);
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
    suite_add_tcase(s, t);
    return s;
}
