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
 * the measured difference.  Nothing here prints; errors go to err_ctx.
 */
#ifndef TM_H
#define TM_H

#include "err.h"
#include "img.h"

#define TM_DRAGO_BIAS 0.85 /* pfstmo_drago03's default, the paper's choice */
#define TM_JPEG_QUALITY 95

enum { TM_AUTO = 0, TM_BUILTIN = 1, TM_PFSTOOLS = 2 };

/* Drago's operator with bias in (0, 1], then gamma correction (> 0) of
 * R, G, B and truncation to 0..255, as pfstmo_drago03 | pfsgamma -g gamma
 * | pfsoutppm do.  out_rgb8 holds in->w * in->h * 3 bytes, row 0 at the top.
 * NaN, infinite and negative channels count as 0.  0, or -1 for bad
 * arguments. */
int tm_drago03(const img_rgb *in, double gamma, double bias, unsigned char *out_rgb8);

/* 1 when pfsinrgbe, pfstmo_drago03, pfsgamma and pfsoutppm are all on PATH. */
int tm_pfstools_available(void);

/* Runs the external pipeline above on one .hdr file; on success *rgb8
 * (malloc'ed, caller frees) holds *w x *h pixels of 8-bit RGB.  0, or -1
 * with e set (a program missing or failing: its name and first stderr
 * line). */
int tm_pfstools(const char *hdr_path, double gamma, double bias, unsigned char **rgb8, int *w,
                int *h, err_ctx *e);

/* For every regular file DIR/NAME.hdr or DIR/NAME.exr (sorted by name;
 * hidden files and --rows parts skipped; a frame in both formats once,
 * from its .exr, read by img_read_exr and pfstools' pfsinexr), writes
 * DIR/NAME.jpg (atomically).  mode: TM_AUTO uses pfstools
 * when tm_pfstools_available(), else the built-in operator; TM_BUILTIN and
 * TM_PFSTOOLS force one (the latter fails when a program is missing).
 * Every .hdr file is first read by img_read_hdr_floor (the values
 * pfsinrgbe reads), so a damaged one stops the run with one message naming
 * it whichever path is used, and the built-in path maps the same image.  Returns the
 * number of files converted, or -1 with e set (also for a directory
 * without .hdr files).  With sheet not NULL, a contact sheet of all the
 * frames (img_sheet) is written there too, once all JPEGs are. */
int tm_dir(const char *dir, double gamma, int mode, const char *sheet, err_ctx *e);

/* the contact sheet tm_dir writes to `sheet` (when not NULL) after the
 * JPEGs: every frame in name order, at most this wide, this many a row */
#define TM_SHEET_WIDTH 160
#define TM_SHEET_COLUMNS 8

#endif
