/* tex: texture images (thesis sec. 1.8).
 *
 * Contract: tx_load() decodes JPEG (libjpeg), PNG (libpng), BMP and TGA
 * (stb_image) into 8-bit RGB; a bad or unsupported file is an error naming
 * it, never a crash.  tx_sample() is pure: bilinear filtering of the texel
 * values scaled to [0, 1] as the thesis does (no gamma decoding), with the
 * map's u/v scale and offset and 3D Studio's tiling flags (repeat, mirror,
 * or no tiling = clamp).  v = 0 is the bottom row of the image.
 */
#ifndef TEX_H
#define TEX_H

#include "err.h"

typedef struct {
    int w, h;
    unsigned char *rgb; /* 3*w*h, row 0 = top */
} tx_image;

typedef struct {
    double u_scale, v_scale, u_offset, v_offset;
    unsigned tiling; /* 0xA351 flags: 0x2 mirror, 0x10 no tiling */
} tx_mapping;

int tx_load(const char *path, tx_image *out, err_ctx *e);
void tx_free(tx_image *t);
void tx_sample(const tx_image *t, const tx_mapping *m, double u, double v, double rgb[3]);

#endif
