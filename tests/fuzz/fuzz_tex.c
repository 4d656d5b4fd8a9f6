/* fuzz_tex: libFuzzer harness of the texture loader (tex.h): JPEG, PNG,
 * BMP, TGA (and whatever else stb_image takes), Radiance .hdr and OpenEXR.
 *
 * For every input:
 *  1. The input is written to a file of a private folder (tex_load takes a
 *     path) named after what its first bytes are (fuzz.jpg, .png, .exr,
 *     .hdr, .bmp, else fuzz.tga), so that the name fits even where a loader
 *     would look at it; tex_load() itself chooses by the bytes.
 *  2. tex_load(path, 1, &t, &e).  Failed: the error contract (fuzz.h),
 *     the message starting with the path, and t left empty (tex_loaded 0,
 *     no texels).  Loaded: no error recorded, tex_loaded(), a size of 1 to
 *     65535 on each side, exactly one of 8-bit and HDR texels, an 8-bit
 *     texture's sRGB table rising from 0 to 1, and every HDR texel finite
 *     and not negative (a texel becomes kd: a NaN, an infinity or a
 *     negative value would reach the pixels).
 *  3. tex_sample() at 9 (u, v) under 4 mappings (the identity; scaled,
 *     offset and mirrored; no tiling with a scale of 1e6; a scale of 1e12
 *     beyond tex_sample's range), for an 8-bit texture both decoded by its
 *     sRGB table and as stored: every value finite and not negative, and
 *     at most 1 for 8-bit texels.  Then tex_free().
 *
 * Build and run: make fuzz; tools/fuzz-all (doc/fuzzing.md).
 */
#define FUZZ_HARNESS "fuzz_tex"

#include <math.h>

#include "fuzz.h"
#include "tex.h"

/* tex_load(srgb 1), with the largest texture tex.h allows where it has a
 * budget argument (TEX_BUDGET) */
#ifdef TEX_BUDGET
#define LOAD_TEXTURE(path, t, e) tex_load(path, 1, TEX_BUDGET, t, e)
#else
#define LOAD_TEXTURE(path, t, e) tex_load(path, 1, t, e)
#endif

static const char *name_for(const uint8_t *d, size_t n)
{
    if (n >= 2 && d[0] == 0xFF && d[1] == 0xD8)
        return "fuzz.jpg";
    if (n >= 4 && d[0] == 0x89 && d[1] == 'P' && d[2] == 'N' && d[3] == 'G')
        return "fuzz.png";
    if (n >= 4 && d[0] == 0x76 && d[1] == 0x2f && d[2] == 0x31 && d[3] == 0x01)
        return "fuzz.exr";
    if (n >= 2 && d[0] == '#' && d[1] == '?')
        return "fuzz.hdr";
    if (n >= 2 && d[0] == 'B' && d[1] == 'M')
        return "fuzz.bmp";
    return "fuzz.tga";
}

static void check_texels(const tex_image *t)
{
    size_t i, n = (size_t)t->w * (size_t)t->h * 3;
    if (t->w < 1 || t->h < 1 || t->w > 65535 || t->h > 65535)
        fuzz_fail("texture size outside 1..65535", NULL);
    if (!t->rgb == !t->hdr)
        fuzz_fail("not exactly one of 8-bit and HDR texels", NULL);
    if (t->rgb) {
        if (t->srgb != 1)
            fuzz_fail("tex_load(srgb 1) gave an 8-bit texture without its sRGB table", NULL);
        if (t->lut[0] != 0 || fabs(t->lut[255] - 1) > 1e-12)
            fuzz_fail("the sRGB table does not run from 0 to 1", NULL);
        for (i = 1; i < 256; i++)
            if (!(t->lut[i] > t->lut[i - 1]))
                fuzz_fail("the sRGB table does not rise", NULL);
        return;
    }
    for (i = 0; i < n; i++)
        if (!(isfinite(t->hdr[i]) && t->hdr[i] >= 0)) {
            char where[80];
            snprintf(where, sizeof where, "texel %zu of %zu (%dx%d): %g", i / 3, n / 3, t->w,
                     t->h, (double)t->hdr[i]);
            fuzz_fail("HDR texel not finite or negative", where);
        }
}

static void check_samples(const tex_image *t)
{
    static const tex_mapping maps[] = {{1, 1, 0, 0, 0},
                                       {-3.5, 2.25, 0.1, -7.3, 0x2},
                                       {1e6, 1e6, 0.5, 0.5, 0x10},
                                       {1e12, -1e12, 0, 0, 0}};
    static const double uv[][2] = {{0, 0},        {1, 1},      {0.5, 0.5},
                                   {-0.25, 1.75}, {1e-9, 1},   {0.999999, 0.000001},
                                   {-1e9, 1e9},   {0.3, -2.7}, {12.5, 0.5}};
    size_t m, i;
    int c;
    for (m = 0; m < sizeof maps / sizeof maps[0]; m++)
        for (i = 0; i < sizeof uv / sizeof uv[0]; i++) {
            double rgb[3] = {-1, -1, -1};
            tex_sample(t, &maps[m], uv[i][0], uv[i][1], rgb);
            for (c = 0; c < 3; c++)
                if (!(isfinite(rgb[c]) && rgb[c] >= 0 && (t->hdr || rgb[c] <= 1 + 1e-12))) {
                    char where[120];
                    snprintf(where, sizeof where, "mapping %zu, u %g v %g: channel %d is %g", m,
                             uv[i][0], uv[i][1], c, rgb[c]);
                    fuzz_fail("tex_sample gave a value outside the texels' range", where);
                }
        }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_write(name_for(data, size), data, size);
    tex_image t;
    err_ctx e;
    memset(&t, 0xA5, sizeof t); /* tex_load must set every field it leaves */
    err_init(&e, fuzz_warning, (void *)path);
    if (LOAD_TEXTURE(path, &t, &e) != 0) {
        fuzz_check_failed(&e, path, ": ");
        if (tex_loaded(&t) || t.rgb || t.hdr)
            fuzz_fail("tex_load failed but left texels", NULL);
        return 0;
    }
    fuzz_check_ok(&e);
    if (!tex_loaded(&t))
        fuzz_fail("tex_load succeeded without texels", NULL);
    check_texels(&t);
    check_samples(&t);
    if (t.rgb) {
        t.srgb = 0; /* as stored, value / 255 (color_encoding linear, the thesis) */
        check_samples(&t);
    }
    tex_free(&t);
    return 0;
}
