/* img_exr: OpenEXR frames and textures (img.h, img_exr.h). */
#include "img_exr.h"

#include "arr.h"
#include "fio.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* ------------------------------------------------------------------ */
/* OpenEXR, through its C API (OpenEXRCore).  Written to memory first
 * (the library seeks back to fill in the chunk offsets), then through the
 * same atomic temporary as every other frame. */

#include <openexr.h>

#define EXR_HALF_MAX 65504.0f /* the largest finite half */

typedef struct {
    unsigned char *data;
    size_t size, cap;
    int failed;
} exr_sink;

static int64_t sink_write(exr_const_context_t ctxt, void *user, const void *buf, uint64_t sz,
                          uint64_t offset, exr_stream_error_func_ptr_t error_cb)
{
    exr_sink *s = user;
    size_t end = (size_t)(offset + sz);
    (void)error_cb;
    (void)ctxt;
    if (end > s->cap) {
        /* zeroed: the library seeks back over gaps it fills later */
        size_t old = s->cap;
        unsigned char *p = arr_grow(s->data, end, &s->cap, 1, 4096);
        if (!p) {
            s->failed = 1;
            return -1;
        }
        memset(p + old, 0, s->cap - old);
        s->data = p;
    }
    memcpy(s->data + offset, buf, (size_t)sz);
    if (end > s->size)
        s->size = end;
    return (int64_t)sz;
}

static void exr_quiet(exr_const_context_t ctxt, exr_result_t code, const char *msg)
{
    (void)ctxt;
    (void)code;
    (void)msg; /* reported through the result code, with the file's name */
}

static int exr_fail(err_ctx *e, const char *path, const char *what, exr_result_t rv)
{
    return err_set(e, "%s: %s: %s", path, what, exr_get_default_error_message(rv));
}

int img_write_exr(const char *path, const img_rgb *im, err_ctx *e)
{
    return img_write_exr_meta(path, im, NULL, e);
}

/* im with meta's attributes encoded as OpenEXR into sink (memory); 0, or
 * -1 with e set (sink->data is the caller's to free either way) */
static int exr_encode(const char *path, const img_rgb *im, const img_meta *meta, exr_sink *sink,
                      err_ctx *e)
{
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    exr_context_t f = NULL;
    exr_encode_pipeline_t enc;
    exr_chunk_info_t ci;
    exr_result_t rv;
    int part, y, first = 1, c;
    int32_t lines;
    float *clamped;
    size_t i;
    memset(&enc, 0, sizeof enc);
    init.user_data = sink;
    init.write_fn = sink_write;
    init.error_handler_fn = exr_quiet;
    rv = exr_start_write(&f, path, EXR_WRITE_FILE_DIRECTLY, &init);
    if (rv != EXR_ERR_SUCCESS)
        return exr_fail(e, path, "write", rv);
    rv = exr_add_part(f, "rgb", EXR_STORAGE_SCANLINE, &part);
    if (!rv)
        rv = exr_initialize_required_attr_simple(f, part, im->w, im->h, EXR_COMPRESSION_ZIP);
    /* half floats: linear radiance, as the thesis' RGBE, in 16 bits per channel */
    if (!rv)
        rv = exr_add_channel(f, part, "R", EXR_PIXEL_HALF, EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
    if (!rv)
        rv = exr_add_channel(f, part, "G", EXR_PIXEL_HALF, EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
    if (!rv)
        rv = exr_add_channel(f, part, "B", EXR_PIXEL_HALF, EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
    if (!rv)
        rv = exr_set_version(f, part, 1);
    for (y = 0; !rv && meta && y < meta->n; y++)
        rv = exr_attr_set_string(f, part, meta->item[y].key, meta->item[y].value);
    if (!rv)
        rv = exr_write_header(f);
    if (!rv)
        rv = exr_get_scanlines_per_chunk(f, part, &lines);
    /* beyond half's largest value OpenEXR would store +Inf, which tone
     * mapping then draws black: clamped, as RGBE clamps to its range */
    clamped = malloc(sizeof *clamped * (size_t)im->w * im->h * 3);
    if (!clamped) {
        exr_finish(&f);
        return err_set(e, "%s: write: out of memory", path);
    }
    for (i = 0; i < (size_t)im->w * im->h * 3; i++)
        clamped[i] = im->px[i] > EXR_HALF_MAX ? EXR_HALF_MAX : im->px[i];
    for (y = 0; !rv && y < im->h; y += lines) {
        rv = exr_write_scanline_chunk_info(f, part, y, &ci);
        if (!rv)
            rv = first ? exr_encoding_initialize(f, part, &ci, &enc)
                       : exr_encoding_update(f, part, &ci, &enc);
        for (c = 0; !rv && c < enc.channel_count; c++) {
            /* the library sorts the channels by name: B, G, R */
            const char *n = enc.channels[c].channel_name;
            int k = n[0] == 'R' ? 0 : n[0] == 'G' ? 1 : 2;
            enc.channels[c].encode_from_ptr = (const uint8_t *)(clamped + (size_t)y * im->w * 3 +
                                                                k);
            enc.channels[c].user_pixel_stride = 3 * sizeof(float);
            enc.channels[c].user_line_stride = (int32_t)(3 * sizeof(float) * (size_t)im->w);
            enc.channels[c].user_data_type = EXR_PIXEL_FLOAT;
            enc.channels[c].user_bytes_per_element = sizeof(float);
        }
        if (!rv && first)
            rv = exr_encoding_choose_default_routines(f, part, &enc);
        first = 0;
        if (!rv)
            rv = exr_encoding_run(f, part, &enc);
    }
    if (!first)
        exr_encoding_destroy(f, &enc);
    free(clamped);
    if (rv != EXR_ERR_SUCCESS) {
        exr_finish(&f);
        return exr_fail(e, path, "write", rv);
    }
    rv = exr_finish(&f);
    if (rv != EXR_ERR_SUCCESS || sink->failed)
        return sink->failed ? err_set(e, "%s: write: out of memory", path)
                            : exr_fail(e, path, "write", rv);
    return 0;
}

int img_write_exr_meta(const char *path, const img_rgb *im, const img_meta *meta, err_ctx *e)
{
    exr_sink sink;
    fio_atomic af;
    int rc = -1;
    memset(&sink, 0, sizeof sink);
    if (exr_encode(path, im, meta, &sink, e) || fio_atomic_open(&af, path, e))
        goto out;
    if (fwrite(sink.data, 1, sink.size, af.fp) != sink.size) {
        int err = errno;
        fio_atomic_abort(&af);
        err_record(e, "%s: write: %s", path, strerror(err));
        goto out;
    }
    rc = fio_atomic_commit(&af, path, e);
out:
    free(sink.data);
    return rc;
}

/* the data window's width and height, 1 to IMG_MAX_DIM; 0, or -1 with e
 * set (in 64 bits: a window from INT_MIN to INT_MAX overflows an int) */
static int exr_window_size(const char *path, const exr_attr_box2i_t *dw, int *w, int *h,
                           err_ctx *e)
{
    int64_t dx = (int64_t)dw->max.x - dw->min.x + 1, dy = (int64_t)dw->max.y - dw->min.y + 1;
    if (dx < 1 || dx > IMG_MAX_DIM || dy < 1 || dy > IMG_MAX_DIM)
        return err_set(e, "%s: data window (%d, %d)-(%d, %d) is not 1 to %d pixels a side", path,
                       dw->min.x, dw->min.y, dw->max.x, dw->max.y, IMG_MAX_DIM);
    *w = (int)dx;
    *h = (int)dy;
    return 0;
}

/* the most an uncompressed chunk can be per byte of its compressed form,
 * with a margin: RLE (runs of at most 127 bytes in 2), zlib (deflate's
 * 1032:1, PXR24 after it 4:3 from 24-bit floats), B44 (a flat 4x4 block of
 * halves, 32 bytes, in 3); 0 where there is no such bound to check (PIZ's
 * run-length Huffman codes, DWA) */
static double exr_max_ratio(exr_compression_t c)
{
    switch (c) {
    case EXR_COMPRESSION_NONE:
        return 1;
    case EXR_COMPRESSION_RLE:
        return 128;
    case EXR_COMPRESSION_ZIPS:
    case EXR_COMPRESSION_ZIP:
    case EXR_COMPRESSION_PXR24:
        return 2048;
    case EXR_COMPRESSION_B44:
    case EXR_COMPRESSION_B44A:
        return 16;
    default:
        return 0;
    }
}

/* Before w x h pixels are allocated, the file must hold what they need:
 * each chunk an offset-table entry and a header (8 bytes each) at least;
 * then every chunk's header must be readable, its data inside the file,
 * and unpack to no more than its compression can give.  A 1.7 KB file
 * whose data window claims 65536 x 65536 pixels is refused here, at
 * once, instead of after allocating 48 GB.  0, or -1 with e set. */
static int exr_chunks_fit(exr_context_t f, const char *path, const exr_attr_box2i_t *dw,
                          int32_t lines, int w, int h, err_ctx *e)
{
    struct stat st;
    int32_t chunks = 0;
    exr_compression_t comp = EXR_COMPRESSION_NONE;
    exr_result_t rv;
    double ratio;
    uint64_t size;
    int64_t y;
    if (stat(path, &st) != 0)
        return err_set(e, "%s: %s", path, strerror(errno));
    size = (uint64_t)st.st_size;
    rv = exr_get_chunk_count(f, 0, &chunks);
    if (!rv)
        rv = exr_get_compression(f, 0, &comp);
    if (rv)
        return exr_fail(e, path, "header", rv);
    if (lines < 1 || chunks < 1 || (uint64_t)chunks * 16 > size)
        return err_set(e,
                       "%s: its data window of %d x %d pixels needs %d chunks, more than its "
                       "%llu bytes can hold (truncated or damaged)",
                       path, w, h, (int)chunks, (unsigned long long)size);
    ratio = exr_max_ratio(comp);
    for (y = dw->min.y; y <= dw->max.y; y += lines) {
        exr_chunk_info_t ci;
        rv = exr_read_scanline_chunk_info(f, 0, (int)y, &ci);
        if (rv)
            return err_set(e,
                           "%s: the chunk of line %lld is unreadable (%s; truncated or damaged)",
                           path, (long long)y, exr_get_default_error_message(rv));
        if (ci.data_offset > size || ci.packed_size > size - ci.data_offset)
            return err_set(e,
                           "%s: the chunk of line %lld runs past the end of the file (%llu "
                           "bytes at byte %llu of %llu; truncated?)",
                           path, (long long)y, (unsigned long long)ci.packed_size,
                           (unsigned long long)ci.data_offset, (unsigned long long)size);
        if (ratio > 0 && (double)ci.unpacked_size > ratio * (double)ci.packed_size + 64)
            return err_set(e,
                           "%s: the chunk of line %lld would unpack %llu bytes from %llu, more "
                           "than its compression can (damaged)",
                           path, (long long)y, (unsigned long long)ci.unpacked_size,
                           (unsigned long long)ci.packed_size);
    }
    return 0;
}

int img_read_exr(const char *path, img_rgb *out, err_ctx *e)
{
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    exr_context_t f = NULL;
    exr_decode_pipeline_t dec;
    exr_chunk_info_t ci;
    exr_attr_box2i_t dw;
    exr_storage_t st;
    const exr_attr_chlist_t *chl;
    exr_result_t rv;
    int first = 1, c, w, h, found[3] = {0, 0, 0};
    int64_t y; /* y += lines passes INT_MAX when the window ends there */
    int32_t lines;
    out->w = out->h = 0;
    out->px = NULL;
    memset(&dec, 0, sizeof dec);
    init.error_handler_fn = exr_quiet;
    rv = exr_start_read(&f, path, &init);
    if (rv != EXR_ERR_SUCCESS) {
        exr_finish(&f);
        return exr_fail(e, path, "not a readable OpenEXR file", rv);
    }
    rv = exr_get_storage(f, 0, &st);
    if (!rv && st != EXR_STORAGE_SCANLINE) {
        exr_finish(&f);
        return err_set(e, "%s: only scanline OpenEXR files are read (this one is tiled or deep)",
                       path);
    }
    if (!rv)
        rv = exr_get_data_window(f, 0, &dw);
    if (!rv)
        rv = exr_get_channels(f, 0, &chl);
    if (rv) {
        exr_finish(&f);
        return exr_fail(e, path, "header", rv);
    }
    for (c = 0; c < chl->num_channels; c++) {
        const char *n = chl->entries[c].name.str;
        if (!strcmp(n, "R") || !strcmp(n, "G") || !strcmp(n, "B"))
            found[n[0] == 'R' ? 0 : n[0] == 'G' ? 1 : 2] = 1;
    }
    if (!found[0] || !found[1] || !found[2]) {
        exr_finish(&f);
        return err_set(e, "%s: the first part has no R, G and B channels", path);
    }
    if (exr_window_size(path, &dw, &w, &h, e)) {
        exr_finish(&f);
        return -1;
    }
    rv = exr_get_scanlines_per_chunk(f, 0, &lines);
    if (rv) {
        exr_finish(&f);
        return exr_fail(e, path, "header", rv);
    }
    if (exr_chunks_fit(f, path, &dw, lines, w, h, e)) {
        exr_finish(&f);
        return -1;
    }
    if (img_alloc(out, w, h)) {
        exr_finish(&f);
        return err_set(e, "%s: out of memory for %d x %d pixels", path, w, h);
    }
    for (y = dw.min.y; !rv && y <= dw.max.y; y += lines) {
        rv = exr_read_scanline_chunk_info(f, 0, (int)y, &ci);
        if (!rv)
            rv = first ? exr_decoding_initialize(f, 0, &ci, &dec)
                       : exr_decoding_update(f, 0, &ci, &dec);
        for (c = 0; !rv && c < dec.channel_count; c++) {
            const char *n = dec.channels[c].channel_name;
            int k = !strcmp(n, "R") ? 0 : !strcmp(n, "G") ? 1 : !strcmp(n, "B") ? 2 : -1;
            if (k < 0) {
                dec.channels[c].decode_to_ptr = NULL; /* skipped */
                continue;
            }
            dec.channels[c].decode_to_ptr = (uint8_t *)(out->px +
                                                        (size_t)(ci.start_y - dw.min.y) * w * 3 +
                                                        k);
            dec.channels[c].user_pixel_stride = 3 * sizeof(float);
            dec.channels[c].user_line_stride = (int32_t)(3 * sizeof(float) * (size_t)w);
            dec.channels[c].user_data_type = EXR_PIXEL_FLOAT;
            dec.channels[c].user_bytes_per_element = sizeof(float);
        }
        if (!rv && first)
            rv = exr_decoding_choose_default_routines(f, 0, &dec);
        first = 0;
        if (!rv)
            rv = exr_decoding_run(f, 0, &dec);
    }
    if (!first)
        exr_decoding_destroy(f, &dec);
    exr_finish(&f);
    if (rv != EXR_ERR_SUCCESS) {
        img_free(out);
        return exr_fail(e, path, y <= dw.max.y ? "pixel data" : "read", rv);
    }
    return 0;
}

int img_exr_meta(const char *path, img_meta *m, err_ctx *e)
{
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    exr_context_t f = NULL;
    exr_result_t rv;
    int32_t n = 0, i;
    init.error_handler_fn = exr_quiet;
    rv = exr_start_read(&f, path, &init);
    if (!rv)
        rv = exr_get_attribute_count(f, 0, &n);
    for (i = 0; !rv && i < n; i++) {
        const exr_attribute_t *a;
        rv = exr_get_attribute_by_index(f, 0, EXR_ATTR_LIST_FILE_ORDER, i, &a);
        if (!rv && a->type == EXR_ATTR_STRING && a->string && a->string->str)
            img_meta_set(m, a->name, "%.*s", (int)a->string->length, a->string->str);
    }
    exr_finish(&f);
    return rv ? exr_fail(e, path, "not a readable OpenEXR file", rv) : 0;
}


int img_exr_size(const char *path, int *w, int *h, err_ctx *e)
{
    /* its header through OpenEXRCore, none of its chunks */
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    exr_context_t f = NULL;
    exr_attr_box2i_t dw;
    exr_result_t rv;
    init.error_handler_fn = exr_quiet;
    rv = exr_start_read(&f, path, &init);
    if (!rv)
        rv = exr_get_data_window(f, 0, &dw);
    exr_finish(&f);
    if (rv)
        return exr_fail(e, path, "not a readable OpenEXR file", rv);
    return exr_window_size(path, &dw, w, h, e);
}
