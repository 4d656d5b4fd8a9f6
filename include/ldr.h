/* ldr: 8-bit output files: JPEG (libjpeg), PNG (libpng) and contact
 * sheets of thumbnails.
 *
 * Contract: pixels are w x h 8-bit RGB, row 0 at the top, already tone
 * mapped (tm.h) or drawn (the preview); files are written atomically like
 * every frame (fio_atomic: a temporary beside the target, renamed when
 * complete, removed on any error).  Every problem is one err_set() naming
 * the file; nothing here prints or aborts.  This is the output layer: the
 * library below it (src/render) never writes 8-bit files.
 */
#ifndef LDR_H
#define LDR_H

#include "err.h"
#include "img.h"

/* Baseline JPEG of w x h 8-bit RGB (row 0 at the top), quality 1..100,
 * written atomically like the .hdr files.  0, or -1 with e set. */
int ldr_write_jpeg(const char *path, const unsigned char *rgb8, int w, int h, int quality,
                   err_ctx *e);

/* The JPEGs of a sequence, written in order, with their quantization
 * held from frame to frame: a DCT coefficient keeps the quantized value it
 * had in the frame before while it lies within 1/2 + hold quantizer steps
 * of it (hysteresis; plain rounding is 1/2), so that a change far below a
 * step (noise that barely moves, a still pattern under a moving light)
 * flips no rounding and leaves the block's bits as they were, while a real
 * change passes as soon as it exceeds the hold.  Each coefficient then errs
 * by at most 1/2 + hold steps instead of 1/2.  The first frame, and one of
 * another size or quality, is ldr_write_jpeg's JPEG bit for bit (its
 * coefficients kept for the next); the others are requantized from a pass
 * at quality 100, within an eighth of a level of the DCT.
 * ldr_jpeg_hold_new: hold in (0, LDR_JPEG_HOLD_MAX], NULL for another
 * value or no memory.  ldr_write_jpeg_held with hd NULL is ldr_write_jpeg;
 * a failed frame is forgotten (the next is quantized plainly).  0, or -1
 * with e set. */
#define LDR_JPEG_HOLD_MAX 4
typedef struct ldr_jpeg_hold ldr_jpeg_hold;
ldr_jpeg_hold *ldr_jpeg_hold_new(double hold);
void ldr_jpeg_hold_free(ldr_jpeg_hold *hd);
int ldr_write_jpeg_held(const char *path, const unsigned char *rgb8, int w, int h, int quality,
                        ldr_jpeg_hold *hd, err_ctx *e);

/* PNG of w x h 8-bit RGB (row 0 at the top), through libpng, written
 * atomically.  0, or -1 with e set. */
int ldr_write_png(const char *path, const unsigned char *rgb8, int w, int h, err_ctx *e);

/* A contact sheet: frames shrunk to thumbnails in a grid of `cols`
 * columns, in order, row by row, LDR_SHEET_GAP dark pixels between them. */
#define LDR_SHEET_GAP 2
typedef struct {
    int cols, rows, tw, th; /* grid and thumbnail size */
    int w, h;               /* the sheet's size */
    unsigned char *rgb;     /* w * h * 3 */
} ldr_sheet;

/* A sheet for n frames of w x h: thumbnails at most max_w wide (never
 * enlarged), up to max_cols columns.  0, or -1 with e set (bad sizes, no
 * memory; sh left empty). */
int ldr_sheet_init(ldr_sheet *sh, int n, int w, int h, int max_w, int max_cols, err_ctx *e);
/* Which of n frames a sheet shows: every step-th (the first, then every
 * step-th after it), step = `every` when > 0, else the least that leaves
 * at most LDR_SHEET_MAX (a 301-frame sheet was 1298 x 6158 pixels). */
#define LDR_SHEET_MAX 64
long ldr_sheet_step(long n, long every);
/* Shrinks frame i (w x h 8-bit RGB, any size: it is resampled to the
 * thumbnail) by averaging the source pixels each thumbnail pixel covers,
 * and writes `label`, its frame number, into the thumbnail's top-left
 * corner: digits of a small bitmap font in LDR_SHEET_INK on a box of
 * LDR_SHEET_BOX (legible on light and dark frames), clipped to the
 * thumbnail.  A negative label draws none. */
#define LDR_SHEET_INK 255
#define LDR_SHEET_BOX 20
void ldr_sheet_put(ldr_sheet *sh, int i, const unsigned char *rgb8, int w, int h, int label);
/* the size of label's box on this sheet's thumbnails (before clipping);
 * returns 0 (and 0 x 0) for a negative label, else 1 */
int ldr_sheet_label_size(const ldr_sheet *sh, int label, int *w, int *h);
/* the frame number in a file name "frame_NNNN.<anything>" (any directory
 * before it), or -1 */
int ldr_sheet_frame_number(const char *name);
void ldr_sheet_free(ldr_sheet *sh);

#endif
