/* img_exr: img.h's OpenEXR files (OpenEXRCore's C API), and the two
 * questions img.c's format-blind readers ask of an .exr.
 *
 * Contract: as img.h's: every problem one err_set() naming the file,
 * nothing printed; the OpenEXR library's own messages are silenced. */
#ifndef IMG_EXR_H
#define IMG_EXR_H

#include "img.h"

/* the data window's width and height, no pixel read (img_read_size) */
int img_exr_size(const char *path, int *w, int *h, err_ctx *e);
/* every string attribute of the first part into *m (img_read_meta) */
int img_exr_meta(const char *path, img_meta *m, err_ctx *e);

#endif
