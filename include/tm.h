/* tm: tone mapping of rendered frames to JPEG (thesis sec. 4.1.2).
 *
 * Contract: the operator is Drago et al. 2003, "Adaptive logarithmic
 * mapping for displaying high contrast scenes" (Eurographics), computed
 * either by the thesis' external pipeline
 *     pfsinrgbe /dev/stdin < F.hdr | pfstmo_drago03 -b BIAS | pfsgamma -g GAMMA
 *                         | pfsoutppm - --bit-depth 8
 * (pfstools / pfstmo; programs started without a shell, the frame given on
 * standard input, so no file name is ever parsed by anything) or by the
 * built-in tm_drago03(), which repeats that pipeline's arithmetic (its
 * luminance, log-average world adaptation, XYZ colour handling, gamma and
 * truncation to 8 bits) in the same float operations; doc/tonemap.md has
 * the measured difference.  Beyond the thesis, the built-in path takes
 * its statistics from the whole sequence and from the pixels that see
 * geometry, applies an exposure and encodes by the sRGB curve
 * (tm_params; doc/tonemap.md says why), or, the default, maps linearly
 * by the exposure a light meter gives (tm_params.linear).  A sequence's
 * JPEGs hold their quantization from frame to frame (tm_params.jpeg_hold,
 * ldr_write_jpeg_held), so that what barely changes keeps its bits.
 * Nothing here prints; errors and
 * warnings go to err_ctx.
 */
#ifndef TM_H
#define TM_H

#include <stddef.h>

#include "err.h"
#include "img.h"

#define TM_DRAGO_BIAS 0.85 /* pfstmo_drago03's default, the paper's choice */
#define TM_JPEG_QUALITY 95

enum { TM_AUTO = 0, TM_BUILTIN = 1, TM_PFSTOOLS = 2 };

/* How tm_dir maps a directory of frames.  The thesis' pipeline is mode
 * TM_AUTO, per_frame 1, all_pixels 1, percentile 100, exposure 0, srgb 0
 * (tm_params_thesis); the built-in operator also does the rest. */
typedef struct {
    int mode;          /* TM_AUTO (pfstools when installed), TM_BUILTIN, TM_PFSTOOLS */
    double gamma;      /* > 0: output 1/gamma (srgb 0), and pfsgamma -g */
    double bias;       /* Drago's bias, (0, 1] */
    double exposure;   /* stops: display values times 2^exposure after the curve */
    int srgb;          /* 1: output by the sRGB curve (IEC 61966-2-1), 0: by 1/gamma */
    int per_frame;     /* 1: adaptation and maximum per frame; 0: from all frames */
    int all_pixels;    /* 1: from all pixels; 0: not from the background (R_BACKGROUND) */
    double percentile; /* the maximum luminance is this percentile, (0, 100]; 100: the maximum */
    /* 1: not Drago's curve but a photograph's exposure: display value =
     * radiance x 2^exposure / white, clipped at 1, where white is the
     * frame's R_WHITE (an incident-light meter reading, meter.h; the
     * median of the frames' with one curve for the sequence), or for a
     * frame without it the TM_WHITE_PERCENTILE percentile of its
     * (geometry's) luminance */
    int linear;
    long sheet_every; /* the contact sheet shows every n-th frame (ldr_sheet_step; 0: auto) */
    /* a sequence's JPEGs (tm_dir) with their quantization held from frame
     * to frame by this many quantizer steps (ldr_write_jpeg_held; 0: plain) */
    double jpeg_hold;
} tm_params;

#define TM_WHITE_PERCENTILE 99.0
/* One curve for a sequence (tm_dir, the linear operator): frames whose
 * meter reading from the lights alone (R_WHITE_LIGHTS) is under
 * TM_LIT_SHARE of R_WHITE were lit by the sky only and do not set the
 * exposure; where the others' whites agree within TM_WHITE_AGREE, their
 * median for all, else the exposure follows them over a Gaussian of
 * TM_ADAPT_FRAMES frames (sigma). */
#define TM_LIT_SHARE 0.25
#define TM_WHITE_AGREE 2.0
#define TM_ADAPT_FRAMES 12.0

/* Linear exposure of one frame: every channel times mul / white, clipped
 * to [0, 1], then the output encoding of p (sRGB curve rounded, or
 * 1/gamma truncated as pfsoutppm).  0, or -1 for bad arguments. */
int tm_map_linear(const img_rgb *in, double white, const tm_params *p, unsigned char *out_rgb8);

void tm_params_thesis(tm_params *p);

/* Luminance statistics of one or more frames, accumulated without keeping
 * the frames: the log-sum of Y + 1e-4 (each frame summed in float, as
 * pfstmo_drago03 does, then the frames in double), the pixel count, the
 * maximum and a histogram of log2 Y in 1/64 stops for percentiles. */
typedef struct tm_stats tm_stats;
tm_stats *tm_stats_new(void);
void tm_stats_free(tm_stats *st);
void tm_stats_clear(tm_stats *st);
/* adds im's pixels; with bg not NULL only those whose R, G, B are not
 * exactly bg (the background as the file stores it), unless that leaves
 * none: then all of them.  Returns the number of pixels counted. */
long tm_stats_add(tm_stats *st, const img_rgb *im, const float *bg);
/* Drago's world adaptation (log-average) and maximum luminance from st:
 * the maximum is the percentile-th percentile of the luminance (100: the
 * largest value; a percentile that lands on black gives the largest
 * value too) */
void tm_stats_adapt(const tm_stats *st, double percentile, float *lwa, float *lwmax);

/* Drago's operator with adaptation lwa and maximum lwmax, bias in (0, 1],
 * then exposure, then the output encoding of p (gamma: pfsgamma -g gamma
 * -m 2^exposure | pfsoutppm, truncating; srgb: the sRGB curve, rounded).
 * out_rgb8 holds in->w * in->h * 3 bytes.  NaN, infinite and negative
 * channels count as 0.  0, or -1 for bad arguments. */
int tm_map(const img_rgb *in, float lwa, float lwmax, const tm_params *p,
           unsigned char *out_rgb8);

/* Drago's operator on one frame with its own statistics over all pixels,
 * then gamma correction (> 0) of R, G, B and truncation to 0..255, as
 * pfstmo_drago03 | pfsgamma -g gamma | pfsoutppm do (the thesis).  0, or
 * -1 for bad arguments. */
int tm_drago03(const img_rgb *in, double gamma, double bias, unsigned char *out_rgb8);

/* 1 when pfsinrgbe, pfstmo_drago03, pfsgamma and pfsoutppm are all on PATH. */
int tm_pfstools_available(void);

/* Runs the external pipeline above on one .hdr file, with pfsgamma -m
 * 2^exposure; on success *rgb8 (malloc'ed, caller frees) holds *w x *h
 * pixels of 8-bit RGB.  0, or -1 with e set (a program missing or
 * failing: its name and first stderr line). */
int tm_pfstools(const char *hdr_path, double gamma, double bias, double exposure,
                unsigned char **rgb8, int *w, int *h, err_ctx *e);

/* For every regular file DIR/NAME.hdr or DIR/NAME.exr (sorted by name;
 * hidden files and --rows parts skipped; a frame in both formats once,
 * from its .exr, read by img_read_exr and pfstools' pfsinexr), writes
 * DIR/NAME.jpg (atomically).  p->mode: TM_AUTO uses pfstools when
 * tm_pfstools_available(), else the built-in operator; TM_BUILTIN and
 * TM_PFSTOOLS force one (the latter fails when a program is missing).
 * pfstools maps each frame alone, from all its pixels, with a plain gamma
 * (exposure through pfsgamma -m): options it cannot honour are named in
 * one warning.  With per_frame 0 the built-in operator reads every frame
 * twice, once for the statistics of the whole sequence and once to map
 * it; no two frames are held at once.  Every .hdr file is first read by
 * img_read_hdr_floor (the values pfsinrgbe reads), and the built-in path
 * maps the same image.  A damaged frame is skipped and the others are
 * converted all the same (as --join goes on past a frame it cannot
 * join): e->failed is then set, e->msg names the first such frame
 * whichever path is used, and later ones are warnings.  Returns the
 * number of files converted, or -1 with e set when nothing could be tried
 * (a directory without frames, bad parameters, pfstools missing).  With
 * sheet not NULL, a contact sheet of the frames (every p->sheet_every-th:
 * ldr_sheet_step) is written there too, once all JPEGs are (a skipped
 * frame's place blank). */
int tm_dir(const char *dir, const tm_params *p, const char *sheet, err_ctx *e);

/* the first frame tm_dir would map, as DIR/NAME: 0, or -1 with e set */
int tm_first_frame(const char *dir, char *path, size_t n, err_ctx *e);

/* the contact sheet tm_dir writes to `sheet` (when not NULL) after the
 * JPEGs: every frame in name order, at most this wide, this many a row */
#define TM_SHEET_WIDTH 160
#define TM_SHEET_COLUMNS 8

#endif
