/* fuzz_img: libFuzzer harness of the frame readers (img.h): img_read_hdr,
 * img_read_exr and img_read_meta, what -t, --join, --reference and
 * --resume read.
 *
 * For every input:
 *  1. The input is written to fuzz.exr in a private folder when it starts
 *     with OpenEXR's magic number, else to fuzz.hdr (the readers take a
 *     path; img_read_meta chooses by the name).
 *  2. The pixels: img_read_exr() or img_read_hdr().  Failed: the error
 *     contract (fuzz.h), the message starting with the path, and the image
 *     left empty.  Read: no error recorded, a size of 1 to IMG_MAX_DIM on
 *     each side, pixels there, and for .hdr every value finite and not
 *     negative (RGBE holds no other; OpenEXR may hold NaN and infinities,
 *     which the readers pass on: their callers check, img_check_finite);
 *     the sum of all the pixels is taken, so that every one is read.
 *  3. The metadata: img_read_meta().  Failed: the error contract, and the
 *     pixels must not have been read either (a file whose pixels are read
 *     has a readable header).  Read: at most IMG_META_MAX entries, each key
 *     a name of letters, digits and '_' of 1 to 31 characters, each value
 *     NUL-terminated printable ASCII of at most 199 bytes, no key twice,
 *     and img_meta_get() finds each.
 *
 * Build and run: make fuzz; tools/fuzz-all (doc/fuzzing.md).
 */
#define FUZZ_HARNESS "fuzz_img"

#include <math.h>

#include "fuzz.h"
#include "img.h"

static void check_pixels(const img_rgb *im, int exr)
{
    size_t i, n;
    double sum = 0;
    if (im->w < 1 || im->h < 1 || im->w > IMG_MAX_DIM || im->h > IMG_MAX_DIM || !im->px)
        fuzz_fail("image size outside 1..IMG_MAX_DIM or no pixels", NULL);
    n = (size_t)im->w * (size_t)im->h * 3;
    for (i = 0; i < n; i++) {
        if (!exr && !(isfinite(im->px[i]) && im->px[i] >= 0)) {
            char where[80];
            snprintf(where, sizeof where, "value %zu of %zu (%dx%d): %g", i, n, im->w, im->h,
                     (double)im->px[i]);
            fuzz_fail("RGBE pixel not finite or negative", where);
        }
        sum += im->px[i];
    }
    if (!exr && !isfinite(sum))
        fuzz_fail("RGBE pixels sum to a value that is not finite", NULL);
}

static void check_meta(const img_meta *m)
{
    int i, j;
    if (m->n < 0 || m->n > IMG_META_MAX)
        fuzz_fail("metadata count outside 0..IMG_META_MAX", NULL);
    for (i = 0; i < m->n; i++) {
        const char *k = m->item[i].key, *v = m->item[i].value, *p;
        if (!memchr(k, 0, sizeof m->item[i].key) || !k[0])
            fuzz_fail("metadata key empty or not NUL-terminated", NULL);
        for (p = k; *p; p++)
            if (!((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') ||
                  (*p >= '0' && *p <= '9') || *p == '_'))
                fuzz_fail("metadata key not a name", k);
        if (!memchr(v, 0, sizeof m->item[i].value))
            fuzz_fail("metadata value not NUL-terminated", k);
        for (p = v; *p; p++)
            if (*p < 0x20 || *p > 0x7e)
                fuzz_fail("metadata value not printable ASCII", k);
        for (j = 0; j < i; j++)
            if (!strcmp(m->item[j].key, k))
                fuzz_fail("metadata key twice", k);
        if (img_meta_get(m, k) != v)
            fuzz_fail("img_meta_get does not find the key", k);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    int exr = size >= 4 && data[0] == 0x76 && data[1] == 0x2f && data[2] == 0x31 &&
              data[3] == 0x01;
    const char *path = fuzz_write(exr ? "fuzz.exr" : "fuzz.hdr", data, size);
    img_rgb im;
    img_meta m;
    err_ctx e;
    int read;
    memset(&im, 0xA5, sizeof im); /* the readers must set what they leave */
    err_init(&e, fuzz_warning, (void *)path);
    read = (exr ? img_read_exr(path, &im, &e) : img_read_hdr(path, &im, &e)) == 0;
    if (!read) {
        fuzz_check_failed(&e, path, ": ");
        if (im.px || im.w || im.h)
            fuzz_fail("the reader failed but left an image", NULL);
    } else {
        fuzz_check_ok(&e);
        check_pixels(&im, exr);
        img_free(&im);
    }
    memset(&m, 0xA5, sizeof m);
    err_init(&e, fuzz_warning, (void *)path);
    if (img_read_meta(path, &m, &e) != 0) {
        fuzz_check_failed(&e, path, ": ");
        if (read)
            fuzz_fail("the pixels were read but img_read_meta failed", e.msg);
    } else {
        fuzz_check_ok(&e);
        check_meta(&m);
    }
    return 0;
}
