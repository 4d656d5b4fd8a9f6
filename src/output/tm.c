/* tm: the built-in Drago 2003 operator, its statistics over a sequence
 * and the linear operator (tm.h); the pfstools pipeline is tm_pfs.c, a
 * folder of frames tm_dir.c. */
#include "tm.h"

#include "tex.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ */
/* the built-in operator
 *
 * pfstools carries colour as CIE XYZ between its programs (pfs library,
 * colorspace.cpp, whose 7-digit sRGB/D65 matrices are used here):
 * pfsinrgbe turns the file's RGB into XYZ; pfstmo_drago03 maps Y to the
 * display value L and multiplies X, Y, Z by L / Y (so chromaticity is
 * kept); pfsgamma goes back to RGB, clips negatives, raises R, G, B to
 * 1/gamma and returns to XYZ; pfsoutppm goes to RGB once more and writes
 * (int) clamp(255 v, 0, 255), a truncation.  Every step is done in float,
 * as there, so that the two paths agree to the last bit on most pixels. */

static const float rgb2xyz[3][3] = {{0.412424f, 0.357579f, 0.180464f},
                                    {0.212656f, 0.715158f, 0.072186f},
                                    {0.019332f, 0.119193f, 0.950444f}};
static const float xyz2rgb[3][3] = {{3.240708f, -1.537259f, -0.498570f},
                                    {-0.969257f, 1.875995f, 0.041555f},
                                    {0.055636f, -0.203996f, 1.057069f}};

static void mul3(const float m[3][3], float v[3])
{
    float a = v[0], b = v[1], c = v[2];
    v[0] = m[0][0] * a + m[0][1] * b + m[0][2] * c;
    v[1] = m[1][0] * a + m[1][1] * b + m[1][2] * c;
    v[2] = m[2][0] * a + m[2][1] * b + m[2][2] * c;
}

static float clean(float v)
{
    return isfinite(v) && v > 0 ? v : 0.0f;
}

void tm_params_thesis(tm_params *p)
{
    memset(p, 0, sizeof *p);
    p->mode = TM_AUTO;
    p->gamma = 2.2;
    p->bias = TM_DRAGO_BIAS;
    p->per_frame = 1;
    p->all_pixels = 1;
    p->percentile = 100;
}

/* the luminance histogram: log2 Y from TM_LOG_LO in 1/TM_BINS_PER_STOP
 * stops, over float's whole range */
#define TM_BINS_PER_STOP 64
#define TM_LOG_LO (-160)
#define TM_NBINS (300 * TM_BINS_PER_STOP)

struct tm_stats {
    double log_sum; /* of log(Y + 1e-4): each frame's float sum, added in double */
    double count;   /* pixels counted */
    double zeros;   /* of them black (Y <= 0) */
    float max;
    double hist[TM_NBINS];
};

tm_stats *tm_stats_new(void)
{
    return calloc(1, sizeof(tm_stats));
}

void tm_stats_free(tm_stats *st)
{
    free(st);
}

void tm_stats_clear(tm_stats *st)
{
    memset(st, 0, sizeof *st);
}

/* pixel i's CIE XYZ as pfsinrgbe gives it */
static void pixel_xyz(const img_rgb *in, size_t i, float v[3])
{
    v[0] = clean(in->px[3 * i]);
    v[1] = clean(in->px[3 * i + 1]);
    v[2] = clean(in->px[3 * i + 2]);
    mul3(rgb2xyz, v);
}

static int is_bg(const float *px, const float *bg)
{
    return bg && px[0] == bg[0] && px[1] == bg[1] && px[2] == bg[2];
}

long tm_stats_add(tm_stats *st, const img_rgb *in, const float *bg)
{
    size_t i, n = (size_t)in->w * (size_t)in->h, counted = 0;
    float av = 0.0f;
    if (bg) { /* a frame that is all background counts all its pixels */
        for (i = 0; i < n && is_bg(in->px + 3 * i, bg); i++)
            ;
        if (i == n)
            bg = NULL;
    }
    /* world adaptation (calculateLuminance): log-average with an offset of
     * 1e-4 so that black pixels count, summed in float as pfstmo does;
     * maximum from 0 */
    for (i = 0; i < n; i++) {
        float v[3];
        if (is_bg(in->px + 3 * i, bg))
            continue;
        pixel_xyz(in, i, v);
        av = (float)((double)av + log((double)v[1] + 1e-4));
        st->max = v[1] > st->max ? v[1] : st->max;
        if (v[1] > 0) {
            double b = floor((log2((double)v[1]) - TM_LOG_LO) * TM_BINS_PER_STOP);
            st->hist[b < 0 ? 0 : b >= TM_NBINS ? TM_NBINS - 1 : (size_t)b] += 1;
        } else {
            st->zeros += 1;
        }
        counted++;
    }
    st->log_sum += av;
    st->count += (double)counted;
    return (long)counted;
}

/* the luminance below which `percentile` % of the counted pixels lie,
 * from the histogram (log-linear inside a bin), never above the maximum;
 * the maximum itself for 100 or where the rank falls on black */
static float percentile_luminance(const tm_stats *st, double percentile)
{
    /* the nearest rank, kept from rounding up past a whole count */
    double target = percentile / 100 * st->count * (1 - 1e-12), cum = st->zeros;
    size_t b;
    if (!(percentile < 100) || cum >= target)
        return st->max;
    for (b = 0; b < TM_NBINS; b++) {
        if (st->hist[b] > 0 && cum + st->hist[b] >= target) {
            double frac = (target - cum) / st->hist[b];
            float v = (float)exp2(((double)b + frac) / TM_BINS_PER_STOP + TM_LOG_LO);
            return v < st->max ? v : st->max;
        }
        cum += st->hist[b];
    }
    return st->max;
}

void tm_stats_adapt(const tm_stats *st, double percentile, float *lwa, float *lwmax)
{
    /* for one frame exactly pfstmo's expf(sum / n) in float */
    *lwa = st->count > 0 ? expf((float)st->log_sum / (float)st->count) : 1.0f;
    *lwmax = percentile_luminance(st, percentile);
}

int tm_map(const img_rgb *in, float lwa, float lwmax, const tm_params *p, unsigned char *out_rgb8)
{
    const float LOG05 = -0.693147f; /* pfstmo's log(0.5) */
    size_t i, n;
    float maxl, divider, biasp, inv_g, mul;
    if (!in || !in->px || in->w < 1 || in->h < 1 || !out_rgb8 || !p || !(p->gamma > 0) ||
        !isfinite(p->gamma) || !(p->bias > 0) || p->bias > 1 || !isfinite(p->exposure) ||
        !(lwa > 0) || !isfinite(lwa) || !(lwmax >= 0) || !isfinite(lwmax))
        return -1;
    n = (size_t)in->w * (size_t)in->h;
    /* Drago eq. 4: L = log(Yw + 1) / log10(Lwmax + 1)
     *                  / log(2 + 8 (Yw / Lwmax)^(log b / log 0.5)),
     * Yw and Lwmax relative to the adaptation luminance; Ldmax = 100 cd/m2
     * makes the factor Ldmax / 100 of the paper 1 */
    maxl = lwmax / lwa;
    divider = log10f(maxl + 1.0f);
    biasp = logf((float)p->bias) / LOG05;
    inv_g = 1 / (float)p->gamma;
    /* the exposure scales the display values after the curve: Drago's
     * operator is nearly invariant to scaling its input (its statistics
     * scale with it), so before it an exposure would do almost nothing */
    mul = (float)exp2(p->exposure);
    for (i = 0; i < n; i++) {
        unsigned char *o = out_rgb8 + 3 * i;
        float v[3], yw, interpol, l, scale;
        int k;
        pixel_xyz(in, i, v);
        if (!(v[1] > 0) || !(maxl > 0)) { /* pfstools gets 0/0 here, and writes 0 */
            o[0] = o[1] = o[2] = 0;
            continue;
        }
        yw = v[1] / lwa;
        interpol = logf(2.0f + powf(yw / maxl, biasp) * 8.0f);
        l = (logf(yw + 1.0f) / interpol) / divider;
        /* colour kept: X, Y, Z times L / Y */
        scale = l / v[1];
        v[0] *= scale;
        v[1] *= scale;
        v[2] *= scale;
        mul3(xyz2rgb, v);
        if (p->srgb) {
            for (k = 0; k < 3; k++) {
                double d = (v[k] < 0 ? 0.0f : v[k]) * mul;
                d = tex_srgb_encode(d > 1 ? 1 : d);
                o[k] = (unsigned char)(int)(255 * d + 0.5);
            }
            continue;
        }
        /* pfsgamma -g gamma -m mul: negatives to 0, (mul R)^(1/gamma), ... */
        for (k = 0; k < 3; k++)
            v[k] = powf((v[k] < 0 ? 0.0f : v[k]) * mul, inv_g);
        mul3(rgb2xyz, v);
        /* pfsoutppm */
        mul3(xyz2rgb, v);
        for (k = 0; k < 3; k++) {
            float t = v[k] * 255.0f;
            o[k] = (unsigned char)(t > 0 ? (t < 255.0f ? (int)t : 255) : 0);
        }
    }
    return 0;
}

int tm_map_linear(const img_rgb *in, double white, const tm_params *p, unsigned char *out_rgb8)
{
    size_t i, n;
    double mul;
    if (!in || !in->px || in->w < 1 || in->h < 1 || !out_rgb8 || !p || !(p->gamma > 0) ||
        !isfinite(p->gamma) || !isfinite(p->exposure) || !(white > 0) || !isfinite(white))
        return -1;
    n = (size_t)in->w * (size_t)in->h;
    mul = exp2(p->exposure) / white;
    for (i = 0; i < 3 * n; i++) {
        float v = in->px[i];
        double d = (isfinite(v) && v > 0 ? v : 0) * mul;
        d = d > 1 ? 1 : d;
        if (p->srgb) {
            out_rgb8[i] = (unsigned char)(int)(255 * tex_srgb_encode(d) + 0.5);
        } else {
            double t = 255 * pow(d, 1 / p->gamma);
            out_rgb8[i] = (unsigned char)(t < 255 ? (int)t : 255);
        }
    }
    return 0;
}

int tm_drago03(const img_rgb *in, double gamma, double bias, unsigned char *out_rgb8)
{
    tm_params p;
    tm_stats *st;
    float lwa, lwmax;
    int rc;
    if (!in || !in->px || in->w < 1 || in->h < 1)
        return -1;
    tm_params_thesis(&p);
    p.gamma = gamma;
    p.bias = bias;
    st = tm_stats_new();
    if (!st)
        return -1;
    tm_stats_add(st, in, NULL);
    tm_stats_adapt(st, 100, &lwa, &lwmax);
    rc = tm_map(in, lwa, lwmax, &p, out_rgb8);
    tm_stats_free(st);
    return rc;
}
