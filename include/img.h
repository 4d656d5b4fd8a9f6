/* img: linear RGB images, Radiance RGBE (.hdr) and OpenEXR (.exr) files
 * (8-bit output, JPEG, PNG and contact sheets, is ldr.h's, in src/output).
 *
 * Contract: an img_rgb holds linear radiance, 3 floats (R, G, B) per pixel,
 * row 0 at the top.  Files are written to a temporary name in the target's
 * directory and renamed over the target only once complete (fio_atomic), so
 * a killed process never leaves a truncated file; the temporary is removed
 * on any error.  These stay in src/base, below the render layer, because
 * the library itself writes and reads frames (render_join_rows, the
 * photon window's cache check reads their metadata, tm reads them).  Readers never trust the file: every problem is one err_set()
 * naming the file and the byte offset ("f.hdr: byte 123: problem").
 * Nothing here prints or aborts.
 */
#ifndef IMG_H
#define IMG_H

#include <stddef.h>

#include "err.h"

typedef struct {
    int w, h;
    float *px; /* w * h * 3, row-major from the top */
} img_rgb;

/* Largest width or height accepted by img_alloc and the reader. */
#define IMG_MAX_DIM 65536

/* Zeroed w x h image; 0, or -1 (im left empty) for a bad size or no memory. */
int img_alloc(img_rgb *im, int w, int h);
/* Frees the pixels and empties im; safe on an empty image. */
void img_free(img_rgb *im);

/* Metadata a frame carries: NAME=value lines in a .hdr header (after
 * FORMAT=, before the blank line; Radiance readers skip lines they do not
 * know) and string attributes of an EXR header.  Names are letters,
 * digits and '_' (at most 31), values printable ASCII without newlines
 * (others are replaced by '?'; at most 199 bytes). */
#define IMG_META_MAX 32
typedef struct {
    int n;
    struct {
        char key[32];
        char value[200];
    } item[IMG_META_MAX];
} img_meta;
/* sets (or replaces) key; ignored when full or the key is not a name */
void img_meta_set(img_meta *m, const char *key, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* the value of key, or NULL */
const char *img_meta_get(const img_meta *m, const char *key);
/* Reads only the header of a .hdr or .exr file (by its extension) into
 * *m: every NAME=value line, or every string attribute.  0, or -1 with e
 * set. */
int img_read_meta(const char *path, img_meta *m, err_ctx *e);

/* Radiance RGBE: "#?RADIANCE", "FORMAT=32-bit_rle_rgbe", blank line,
 * "-Y H +X W", then scanlines top first, new-style run-length encoded for
 * widths 8..32767 and flat otherwise.  Encoding is Ward's (Radiance
 * setcolr): shared exponent from frexp of the largest channel, mantissas
 * truncated.  Negative and NaN channels are stored as 0, values beyond the
 * format's range (about 1.7e38) as its largest value; call
 * img_check_finite() first to hear about them.  0, or -1 with e set. */
int img_write_hdr(const char *path, const img_rgb *im, err_ctx *e);
/* the same with metadata lines (meta may be NULL) */
int img_write_hdr_meta(const char *path, const img_rgb *im, const img_meta *meta, err_ctx *e);

/* Reads new-style RLE and flat (including old-style run) RGBE with the
 * "-Y H +X W" orientation; EXPOSURE= lines are divided out.  Decoding is
 * Radiance's colr_color ((m + 0.5) 2^(e-136), the centre of the bucket),
 * except that a zero mantissa stays exactly 0 (black channels stay black).
 * On success *out owns the pixels (img_free); on error it is left empty. */
int img_read_hdr(const char *path, img_rgb *out, err_ctx *e);

/* The same, decoding m 2^(e-136), the lower end of each bucket, as
 * pfsinrgbe (and stb_image, Walter's rgbe.c) do: what the pfstools
 * pipeline sees, used by the built-in tone mapper to give its result.
 * The round trip then loses up to a whole step (2^-7 of the largest
 * channel) instead of half of one. */
int img_read_hdr_floor(const char *path, img_rgb *out, err_ctx *e);

/* OpenEXR through its C API (OpenEXRCore): one scanline part, channels
 * R, G, B as half floats (ZIP), data window 0..w-1 x 0..h-1, row 0 at the
 * top; written atomically like the .hdr files.  Values beyond half's range
 * are stored as its largest value, 65504 (OpenEXR would make them
 * infinite), as RGBE clamps to its own; call img_check_finite() first for
 * NaN and negative values.  0, or -1 with e set. */
int img_write_exr(const char *path, const img_rgb *im, err_ctx *e);
/* the same with metadata as string attributes (meta may be NULL) */
int img_write_exr_meta(const char *path, const img_rgb *im, const img_meta *meta, err_ctx *e);
/* The width and height a Radiance (.hdr) or OpenEXR file's header gives
 * (told apart by content), its pixels neither read nor allocated, so that
 * a caller can refuse a size before it pays for it (textures).  0, or -1
 * with e set. */
int img_read_size(const char *path, int *w, int *h, err_ctx *e);
/* Reads the first part of a scanline OpenEXR file with R, G and B channels
 * (half, float or uint; others are skipped) into *out, the data window's
 * top row first.  0, or -1 with e set naming the file (out left empty). */
int img_read_exr(const char *path, img_rgb *out, err_ctx *e);

/* Counts the pixels with a NaN, infinite or negative channel, calls
 * report(user, x, y) for each (before changing it, so that the caller can
 * print its values; report may be NULL) and replaces the whole pixel by 0.
 * Returns the count. */
int img_check_finite(img_rgb *im, void (*report)(void *user, int x, int y), void *user);

/* The frame formats, one row each: X(ID, ext, writer with metadata,
 * reader, the reader of the values pfstools sees, pfstools' reader
 * program).  The driver writes (--format) and --resume checks, --join
 * reads and writes, -t reads and tone-maps, and the option's names
 * ("hdr", "exr", "both") are made from this list alone; a new format is
 * one row here (and its functions).  The rows' order is the option's
 * values, IMG_FORMAT_HDR = 0, ..., and the order frames are written in. */
#define IMG_FORMATS(X)                                                                           \
    X(HDR, "hdr", img_write_hdr_meta, img_read_hdr, img_read_hdr_floor, "pfsinrgbe")             \
    X(EXR, "exr", img_write_exr_meta, img_read_exr, img_read_exr, "pfsinexr")

enum {
#define IMG_FORMAT_ID(id, ext, write, read, read_pfs, pfs_in) IMG_FORMAT_##id,
    IMG_FORMATS(IMG_FORMAT_ID)
#undef IMG_FORMAT_ID
        IMG_FORMAT_COUNT
};

typedef struct {
    const char *ext; /* without the dot: "hdr" */
    int (*write)(const char *path, const img_rgb *im, const img_meta *meta, err_ctx *e);
    int (*read)(const char *path, img_rgb *out, err_ctx *e);
    /* what pfstools' reader (pfs_in) gives: the built-in tone mapper reads
     * this so that both of its paths see one image */
    int (*read_pfs)(const char *path, img_rgb *out, err_ctx *e);
    const char *pfs_in;
} img_format;

extern const img_format img_formats[IMG_FORMAT_COUNT];

/* the format of a file name by its extension (".hdr"), or NULL */
const img_format *img_format_of(const char *name);
/* the extensions as a list for messages, ".hdr or .exr", into buf */
void img_format_list(char *buf, size_t n);

#endif
