/* tex: texture images (thesis sec. 1.8) and the sRGB transfer curve.
 *
 * Contract: tex_load() decodes JPEG (libjpeg), PNG (libpng), BMP and TGA
 * (stb_image) into 8-bit RGB, and Radiance .hdr (img_read_hdr) and
 * OpenEXR (img_read_exr) into linear float RGB; a bad or unsupported file
 * is an error naming it, never a crash, and so is one whose data ends
 * before its image does; a texture larger than its budget is decoded
 * smaller (JPEG) or refused before its texels are allocated.  8-bit texels are display-encoded:
 * with `srgb` they are decoded to linear reflectance by the IEC 61966-2-1
 * curve (a 256-entry table) before filtering; without it they are used as
 * stored, value / 255, as the thesis does.  HDR texels are linear as they
 * are.  tex_sample() is pure: bilinear filtering of the linear texels, with
 * the map's u/v scale and offset and 3D Studio's tiling flags (repeat,
 * mirror, or no tiling = clamp).  v = 0 is the bottom row of the image.
 */
#ifndef TEX_H
#define TEX_H

#include <stddef.h>

#include "err.h"

typedef struct {
    int w, h;
    unsigned char *rgb; /* 8-bit texels, 3*w*h, row 0 = top; NULL for an HDR texture */
    float *hdr;         /* linear texels of an .hdr / .exr texture, 3*w*h, or NULL */
    int srgb;           /* 1: rgb is sRGB-encoded and decoded through lut */
    double lut[256];    /* with srgb: byte -> linear value */
} tex_image;

typedef struct {
    double u_scale, v_scale, u_offset, v_offset;
    unsigned tiling; /* 0xA351 flags: 0x2 mirror, 0x10 no tiling */
} tex_mapping;

/* Texture memory: a texture's texels take TEX_BUDGET bytes at most (256
 * MiB: 8-bit RGB of 9459 x 9459, float RGB of 4729 x 4729), a scene's
 * TEX_SCENE_BUDGET together (1 GiB; the caller passes what is left).
 * The size is read from the header before anything is allocated; a JPEG
 * above the budget is decoded smaller by libjpeg's scaling (m/8, the
 * largest that fits; no extra cost) with one warning naming the file, its
 * size and the scale; other formats above it are refused. */
#define TEX_BUDGET ((size_t)256 << 20)
#define TEX_SCENE_BUDGET ((size_t)1 << 30)

/* srgb: 1 decodes 8-bit texels with the sRGB curve (color_encoding srgb),
 * 0 takes them as value / 255; budget: bytes the texels may take.  Damage
 * a decoder repairs is a warning through e (the texture used); data that
 * ends before the image (a cut JPEG, PNG, BMP or TGA) is an error, as the
 * rest would be grey or black. */
int tex_load(const char *path, int srgb, size_t budget, tex_image *out, err_ctx *e);
/* the bytes t's texels take */
size_t tex_bytes(const tex_image *t);
void tex_free(tex_image *t);
/* 1 when t holds texels (8-bit or HDR) */
int tex_loaded(const tex_image *t);
void tex_sample(const tex_image *t, const tex_mapping *m, double u, double v, double rgb[3]);

/* IEC 61966-2-1 (sRGB) transfer curve, the piecewise one: a display value
 * c in [0, 1] is linear c / 12.92 up to 0.04045 and ((c + 0.055) / 1.055)^2.4
 * above; the encoding is its inverse (12.92 l up to 0.0031308, then
 * 1.055 l^(1/2.4) - 0.055).  Values outside [0, 1] follow the same
 * formulas (negatives: the linear part). */
double tex_srgb_decode(double c);
double tex_srgb_encode(double l);

#endif
