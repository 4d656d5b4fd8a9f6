/* Image output and tone mapping.  Truths used: the RGBE format's own
 * definition (Ward's encoding: a shared exponent from the largest channel,
 * 8-bit truncated mantissas), files written byte by byte here, pfstools as
 * an independent reader (pfsinrgbe | pfsoutpfm) and as the reference tone
 * mapper (pfsin... | pfstmo_drago03 | pfsgamma | pfsoutppm), libjpeg as
 * the JPEG reader; for OpenEXR, half's definition and pfsinexr. */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <jpeglib.h>

#include "img.h"
#include "ldr.h"
#include "tm.h"
#include "util.h"

/* ------------------------------------------------------------------ */
/* helpers */

typedef struct {
    unsigned long long s;
} rng;

static double rnd(rng *r)
{
    r->s ^= r->s << 13;
    r->s ^= r->s >> 7;
    r->s ^= r->s << 17;
    return (double)(r->s >> 11) / 9007199254740992.0;
}

static void tmpdir(char *buf, size_t n)
{
    snprintf(buf, n, "/tmp/r_img_XXXXXX");
    ck_assert_ptr_nonnull(mkdtemp(buf));
}

static void rm_rf(const char *path)
{
    DIR *d = opendir(path);
    struct dirent *de;
    if (!d) {
        unlink(path);
        return;
    }
    while ((de = readdir(d)) != NULL) {
        char p[2048];
        if (!strcmp(de->d_name, ".") || !strcmp(de->d_name, ".."))
            continue;
        snprintf(p, sizeof p, "%s/%s", path, de->d_name);
        rm_rf(p);
    }
    closedir(d);
    rmdir(path);
}

/* the names in dir, sorted, joined by spaces */
static void listing(const char *dir, char *out, size_t n)
{
    char names[64][256];
    int k = 0, i, j;
    DIR *d = opendir(dir);
    struct dirent *de;
    out[0] = 0;
    if (!d)
        return;
    while ((de = readdir(d)) != NULL && k < 64)
        if (strcmp(de->d_name, ".") && strcmp(de->d_name, ".."))
            snprintf(names[k++], sizeof names[0], "%s", de->d_name);
    closedir(d);
    for (i = 1; i < k; i++)
        for (j = i; j > 0 && strcmp(names[j - 1], names[j]) > 0; j--) {
            char t[256];
            memcpy(t, names[j], sizeof t);
            memcpy(names[j], names[j - 1], sizeof t);
            memcpy(names[j - 1], t, sizeof t);
        }
    for (i = 0; i < k; i++) {
        if (i)
            strncat(out, " ", n - strlen(out) - 1);
        strncat(out, names[i], n - strlen(out) - 1);
    }
}

static void write_bytes(const char *path, const void *d, size_t n)
{
    FILE *fp = fopen(path, "wb");
    ck_assert_ptr_nonnull(fp);
    ck_assert_uint_eq(fwrite(d, 1, n, fp), n);
    fclose(fp);
}

static int have_pfstools(const char *test)
{
    if (tm_pfstools_available())
        return 1;
    printf("SKIP %s: pfstools (pfsinrgbe, pfstmo_drago03, pfsgamma, pfsoutppm) not on PATH\n",
           test);
    return 0;
}

/* tm_dir with the thesis' pipeline (a curve per frame from all pixels, a
 * plain gamma): what the two paths must agree on */
static int tm_dir_thesis(const char *dir, double gamma, int mode, const char *sheet, err_ctx *e)
{
    tm_params p;
    tm_params_thesis(&p);
    p.gamma = gamma;
    p.mode = mode;
    return tm_dir(dir, &p, sheet, e);
}

/* a PFM (little-endian, rows from the bottom as netpbm and pfstools 2.2
 * have it) from a pipe; RGB into im */
static int read_pfm(FILE *fp, img_rgb *im)
{
    char id[3] = {0};
    int w, h, x, y, c;
    float scale;
    if (fscanf(fp, "%2s %d %d %f", id, &w, &h, &scale) != 4 || strcmp(id, "PF") || scale >= 0)
        return -1;
    if (fgetc(fp) != '\n' || img_alloc(im, w, h) != 0)
        return -1;
    for (y = h - 1; y >= 0; y--)
        for (x = 0; x < w; x++)
            for (c = 0; c < 3; c++) {
                unsigned char b[4];
                unsigned u;
                float f;
                if (fread(b, 1, 4, fp) != 4)
                    return -1;
                u = (unsigned)b[0] | (unsigned)b[1] << 8 | (unsigned)b[2] << 16 |
                    (unsigned)b[3] << 24;
                memcpy(&f, &u, 4);
                im->px[((size_t)y * (size_t)w + (size_t)x) * 3 + (size_t)c] = f;
            }
    return 0;
}

static void write_pfm(const char *path, const img_rgb *im)
{
    FILE *fp = fopen(path, "wb");
    int x, y, c;
    ck_assert_ptr_nonnull(fp);
    fprintf(fp, "PF\n%d %d\n-1.0\n", im->w, im->h);
    for (y = im->h - 1; y >= 0; y--)
        for (x = 0; x < im->w; x++)
            for (c = 0; c < 3; c++) {
                float f = im->px[((size_t)y * (size_t)im->w + (size_t)x) * 3 + (size_t)c];
                unsigned u;
                unsigned char b[4];
                memcpy(&u, &f, 4);
                b[0] = (unsigned char)(u & 255);
                b[1] = (unsigned char)(u >> 8 & 255);
                b[2] = (unsigned char)(u >> 16 & 255);
                b[3] = (unsigned char)(u >> 24);
                fwrite(b, 1, 4, fp);
            }
    fclose(fp);
}

/* binary PPM from a pipe */
static unsigned char *read_ppm(FILE *fp, int *w, int *h)
{
    char id[3] = {0};
    int mv;
    unsigned char *d;
    size_t n;
    if (fscanf(fp, "%2s %d %d %d", id, w, h, &mv) != 4 || strcmp(id, "P6") || mv != 255)
        return NULL;
    fgetc(fp);
    n = (size_t)*w * (size_t)*h * 3;
    d = malloc(n);
    if (d && fread(d, 1, n, fp) != n) {
        free(d);
        d = NULL;
    }
    return d;
}

static unsigned char *read_jpeg(const char *path, int *w, int *h)
{
    struct jpeg_decompress_struct c;
    struct jpeg_error_mgr err;
    unsigned char *d;
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return NULL;
    c.err = jpeg_std_error(&err);
    jpeg_create_decompress(&c);
    jpeg_stdio_src(&c, fp);
    jpeg_read_header(&c, TRUE);
    c.out_color_space = JCS_RGB;
    jpeg_start_decompress(&c);
    *w = (int)c.output_width;
    *h = (int)c.output_height;
    d = malloc((size_t)*w * (size_t)*h * 3);
    while (c.output_scanline < c.output_height) {
        JSAMPROW r = d + (size_t)c.output_scanline * (size_t)*w * 3;
        jpeg_read_scanlines(&c, &r, 1);
    }
    jpeg_finish_decompress(&c);
    jpeg_destroy_decompress(&c);
    fclose(fp);
    return d;
}

static void diff8(const unsigned char *a, const unsigned char *b, size_t n, double *mean,
                  int *max)
{
    size_t i;
    double s = 0;
    *max = 0;
    for (i = 0; i < n; i++) {
        int d = abs((int)a[i] - (int)b[i]);
        s += d;
        if (d > *max)
            *max = d;
    }
    *mean = s / (double)n;
}

/* random radiance: magnitudes over 16 decades, zero pixels and channels,
 * channels far below the largest one (they flush to 0), runs of equal
 * pixels so that the encoder writes runs */
static void random_image(img_rgb *im, int w, int h, rng *r)
{
    size_t i, n;
    ck_assert_int_eq(img_alloc(im, w, h), 0);
    n = (size_t)w * (size_t)h;
    for (i = 0; i < n; i++) {
        float *p = im->px + 3 * i;
        double u = rnd(r), mag = pow(10.0, -8 + 16 * rnd(r));
        int c;
        if (u < 0.05)
            continue; /* black */
        /* every third row one long run: runs of 127 and the rest */
        if ((u < 0.25 || (i / (size_t)w) % 3 == 2) && i % (size_t)w > 0) {
            memcpy(p, p - 3, 3 * sizeof *p);
            continue;
        }
        for (c = 0; c < 3; c++) {
            double v = rnd(r);
            p[c] = (float)(v < 0.1 ? 0 : v < 0.2 ? mag * 1e-4 * v : mag * v);
        }
    }
}

/* the round trip against the format's definition: with M the largest
 * channel and 2^E = step the size of one mantissa unit (M in
 * [128, 256) steps), a channel c >= step comes back within half a step
 * (Ward's centring), one below a step comes back 0, a zero stays 0 */
static void check_roundtrip(const img_rgb *a, const img_rgb *b, int centred)
{
    size_t i, n = (size_t)a->w * (size_t)a->h;
    ck_assert_int_eq(b->w, a->w);
    ck_assert_int_eq(b->h, a->h);
    for (i = 0; i < n; i++) {
        const float *p = a->px + 3 * i, *q = b->px + 3 * i;
        double m = p[0] > p[1] ? p[0] : p[1], step;
        int c, ex;
        if (p[2] > m)
            m = p[2];
        if (m <= 1e-32) {
            ck_assert_double_eq(q[0], 0);
            ck_assert_double_eq(q[1], 0);
            ck_assert_double_eq(q[2], 0);
            continue;
        }
        frexp(m, &ex);
        step = ldexp(1.0, ex - 8);
        for (c = 0; c < 3; c++) {
            double o = p[c], d = q[c];
            if (o == 0) {
                ck_assert_msg(d == 0, "pixel %lu: zero became %g", (unsigned long)i, d);
            } else if (o < step * (1 - 1e-9)) {
                ck_assert_msg(d == 0, "pixel %lu: %g below one step %g became %g",
                              (unsigned long)i, o, step, d);
            } else if (o >= step * (1 + 1e-9)) {
                double err = fabs(d - o);
                if (centred) {
                    ck_assert_msg(err <= 0.5 * step * (1 + 1e-6),
                                  "pixel %lu ch %d: %.9g -> %.9g (step %g)", (unsigned long)i, c,
                                  o, d, step);
                    /* relative to the pixel's largest channel, and to the
                     * channel itself where its mantissa is >= 128 (the
                     * largest channel's binade) */
                    ck_assert_double_le(err, ldexp(m, -8));
                    if (o >= 128 * step)
                        ck_assert_msg(err <= ldexp(o, -8), "%.9g -> %.9g", o, d);
                } else {
                    ck_assert_msg(d <= o && o - d < step * (1 + 1e-6),
                                  "pixel %lu ch %d: %.9g -> %.9g (step %g)", (unsigned long)i, c,
                                  o, d, step);
                }
            }
        }
    }
}

static void roundtrip_widths(const int *widths, int nw)
{
    char dir[64], path[128];
    rng r = {88172645463325252ULL};
    int k;
    tmpdir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/a.hdr", dir);
    for (k = 0; k < nw; k++) {
        img_rgb a, b;
        err_ctx e;
        int h = widths[k] > 4000 ? 2 : 7;
        err_init(&e, NULL, NULL);
        random_image(&a, widths[k], h, &r);
        ck_assert_msg(img_write_hdr(path, &a, &e) == 0, "%s", e.msg);
        ck_assert_msg(img_read_hdr(path, &b, &e) == 0, "%s", e.msg);
        check_roundtrip(&a, &b, 1);
        img_free(&b);
        ck_assert_msg(img_read_hdr_floor(path, &b, &e) == 0, "%s", e.msg);
        check_roundtrip(&a, &b, 0);
        img_free(&a);
        img_free(&b);
    }
    rm_rf(dir);
}

/* ------------------------------------------------------------------ */
/* RGBE */

START_TEST(roundtrip_rle_widths)
{
    static const int w[] = {8, 9, 31, 127, 128, 129, 255, 256, 300, 1000, 32767};
    roundtrip_widths(w, (int)(sizeof w / sizeof w[0]));
}
END_TEST

START_TEST(roundtrip_flat_widths)
{
    static const int w[] = {1, 2, 3, 7, 32768, 33001};
    roundtrip_widths(w, (int)(sizeof w / sizeof w[0]));
}
END_TEST

START_TEST(file_layout)
{
    char dir[64], path[128];
    img_rgb a;
    err_ctx e;
    unsigned char *d;
    size_t n, hl;
    int x;
    static const char head10[] = "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 10\n";
    static const char head5[] = "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 5\n";
    /* 10 pixels of 1.0: frexp(1) = 0.5 * 2^1, so mantissa 0.5 * 256 = 128,
     * exponent 1 + 128; every channel is one run of 10 */
    static const unsigned char rle10[] = {2,        2,   0,        10,  128 + 10, 128,
                                          128 + 10, 128, 128 + 10, 128, 128 + 10, 129};
    /* 5 pixels (0.75, 0.25, 0): 0.75 = 0.75 * 2^0 -> 192, 64, 0, e 128 */
    static const unsigned char flat5[] = {192, 64, 0, 128};
    err_init(&e, NULL, NULL);
    tmpdir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/a.hdr", dir);

    ck_assert_int_eq(img_alloc(&a, 10, 1), 0);
    for (x = 0; x < 30; x++)
        a.px[x] = 1.0f;
    ck_assert_msg(img_write_hdr(path, &a, &e) == 0, "%s", e.msg);
    img_free(&a);
    d = ut_read(path, &n);
    hl = strlen(head10);
    ck_assert_uint_eq(n, hl + sizeof rle10);
    ck_assert(memcmp(d, head10, hl) == 0);
    ck_assert(memcmp(d + hl, rle10, sizeof rle10) == 0);
    free(d);

    ck_assert_int_eq(img_alloc(&a, 5, 1), 0);
    for (x = 0; x < 5; x++) {
        a.px[3 * x] = 0.75f;
        a.px[3 * x + 1] = 0.25f;
    }
    ck_assert_msg(img_write_hdr(path, &a, &e) == 0, "%s", e.msg);
    img_free(&a);
    d = ut_read(path, &n);
    hl = strlen(head5);
    ck_assert_uint_eq(n, hl + 5 * 4);
    ck_assert(memcmp(d, head5, hl) == 0);
    for (x = 0; x < 5; x++)
        ck_assert(memcmp(d + hl + 4 * x, flat5, 4) == 0);
    free(d);

    /* 300 equal pixels (0.75, 0.25, 0): each channel runs of 127, 127, 46 */
    ck_assert_int_eq(img_alloc(&a, 300, 1), 0);
    for (x = 0; x < 300; x++) {
        a.px[3 * x] = 0.75f;
        a.px[3 * x + 1] = 0.25f;
    }
    ck_assert_msg(img_write_hdr(path, &a, &e) == 0, "%s", e.msg);
    img_free(&a);
    d = ut_read(path, &n);
    hl = strlen("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 300\n");
    ck_assert_uint_eq(n, hl + 4 + 4 * 6);
    ck_assert_int_eq(d[hl], 2);
    ck_assert_int_eq(d[hl + 1], 2);
    ck_assert_int_eq(d[hl + 2], 1);
    ck_assert_int_eq(d[hl + 3], 300 - 256);
    for (x = 0; x < 4; x++) {
        static const unsigned char v[4] = {192, 64, 0, 128};
        const unsigned char *c = d + hl + 4 + 6 * x;
        ck_assert_int_eq(c[0], 255);
        ck_assert_int_eq(c[1], v[x]);
        ck_assert_int_eq(c[2], 255);
        ck_assert_int_eq(c[3], v[x]);
        ck_assert_int_eq(c[4], 128 + 46);
        ck_assert_int_eq(c[5], v[x]);
    }
    free(d);
    hl = strlen(head5);

    /* out of range: negative and NaN store 0, huge values the largest
     * code, 1e-33 (below Radiance's 1e-32) a black pixel */
    ck_assert_int_eq(img_alloc(&a, 5, 1), 0);
    a.px[0] = -1;
    a.px[1] = (float)NAN;
    a.px[2] = 2;
    a.px[3] = 3e38f;
    a.px[4] = (float)INFINITY;
    a.px[6] = 1e-33f;
    ck_assert_msg(img_write_hdr(path, &a, &e) == 0, "%s", e.msg);
    img_free(&a);
    d = ut_read(path, &n);
    for (int byte = 0; byte < 12; byte++) {
        static const unsigned char want[12] = {0, 0, 128, 130, 255, 255, 0, 255, 0, 0, 0, 0};
        ck_assert_msg(d[hl + byte] == want[byte], "byte %d: %d, want %d", byte, d[hl + byte],
                      want[byte]);
    }
    free(d);
    rm_rf(dir);
}
END_TEST

/* files made byte by byte; values by hand from Ward's definition
 * (m + 0.5) 2^(e - 136), and m 2^(e - 136) for the floor reader */
START_TEST(hand_made_files)
{
    char dir[64], path[128];
    unsigned char f[256];
    size_t n;
    img_rgb im;
    err_ctx e;
    int x;
    const char *h1 = "#?RADIANCE\n# made by hand\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 8\n";
    const char *h2 = "#?RGBE\nEXPOSURE=2\n\n-Y 1 +X 3\n";
    err_init(&e, NULL, NULL);
    tmpdir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/h.hdr", dir);

    /* RLE, 8 wide, two rows.  Row 0: R a run of 8 x 200; G literals
     * 0..7; B a run of 4 x 10 then literals 17..20; E a run of 8 x 130
     * (step 2^-6).  Row 1: R, G, B runs of 0, E literals 0 0 0 0 and a
     * run of 4 x 131 (the first four pixels are black, exponent 0) */
    n = strlen(h1);
    memcpy(f, h1, n);
    {
        static const unsigned char rows[] = {2,       2,       0,       8, 128 + 8, 200, 8,
                                             0,       1,       2,       3, 4,       5,   6,
                                             7,       128 + 4, 10,      4, 17,      18,  19,
                                             20,      128 + 8, 130,     2, 2,       0,   8,
                                             128 + 8, 0,       128 + 8, 0, 128 + 8, 0,   4,
                                             0,       0,       0,       0, 128 + 4, 131};
        memcpy(f + n, rows, sizeof rows);
        n += sizeof rows;
    }
    write_bytes(path, f, n);
    ck_assert_msg(img_read_hdr(path, &im, &e) == 0, "%s", e.msg);
    ck_assert_int_eq(im.w, 8);
    ck_assert_int_eq(im.h, 2);
    for (x = 0; x < 8; x++) {
        const float *p = im.px + 3 * x, *q = im.px + 24 + 3 * x;
        ck_assert_double_eq(p[0], 200.5f / 64);
        ck_assert(p[1] == (x == 0 ? 0.0f : ((float)x + 0.5f) / 64));
        ck_assert(p[2] == (x < 4 ? 10.5f / 64 : ((float)(17 + x - 4) + 0.5f) / 64));
        ck_assert_double_eq(q[0], 0);
        ck_assert_double_eq(q[1], 0);
        ck_assert_double_eq(q[2], 0);
    }
    img_free(&im);
    ck_assert_msg(img_read_hdr_floor(path, &im, &e) == 0, "%s", e.msg);
    ck_assert_double_eq(im.px[0], 200.0f / 64);
    ck_assert_double_eq(im.px[4], 1.0f / 64);
    ck_assert_double_eq(im.px[5], 10.0f / 64);
    img_free(&im);

    /* flat, 3 wide, with an old-style run (1,1,1,2) repeating pixel 0
     * twice; EXPOSURE=2 halves the values */
    n = strlen(h2);
    memcpy(f, h2, n);
    {
        static const unsigned char px[] = {128, 64, 0, 129, 1, 1, 1, 2};
        memcpy(f + n, px, sizeof px);
        n += sizeof px;
    }
    write_bytes(path, f, n);
    ck_assert_msg(img_read_hdr(path, &im, &e) == 0, "%s", e.msg);
    ck_assert_int_eq(im.w, 3);
    for (x = 0; x < 3; x++) {
        ck_assert_double_eq(im.px[3 * x], 128.5f / 128 / 2);
        ck_assert_double_eq(im.px[3 * x + 1], 64.5f / 128 / 2);
        ck_assert_double_eq(im.px[3 * x + 2], 0);
    }
    img_free(&im);
    rm_rf(dir);
}
END_TEST

typedef struct {
    const char *name;
    const char *head;
    unsigned char data[48];
    size_t ndata;
    const char *expect; /* in the message */
    long at;            /* byte offset in the message: -1 for the data start */
} bad_file;

START_TEST(damaged_files_fail_cleanly)
{
    static const bad_file cases[] = {
        {"empty", "", {0}, 0, "no '#?'", 0},
        {"text", "hello\n", {0}, 0, "no '#?'", 0},
        {"no blank", "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n", {0}, 0, "header does not end", 34},
        {"xyze",
         "#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 1 +X 1\n",
         {1, 2, 3, 4},
         4,
         "unsupported format",
         11},
        {"flipped", "#?RADIANCE\n\n+Y 1 +X 1\n", {1, 2, 3, 4}, 4, "orientation", 12},
        {"transposed", "#?RADIANCE\n\n-X 1 +Y 1\n", {1, 2, 3, 4}, 4, "orientation", 12},
        {"zero size", "#?RADIANCE\n\n-Y 0 +X 1\n", {0}, 0, "bad image size", 12},
        {"huge size", "#?RADIANCE\n\n-Y 99999999 +X 1\n", {0}, 0, "bad image size", 12},
        {"no size", "#?RADIANCE\n\n", {0}, 0, "missing image size", 12},
        {"exposure", "#?RADIANCE\nEXPOSURE=-1\n\n-Y 1 +X 1\n", {1, 2, 3, 4}, 4, "EXPOSURE", 11},
        {"too big", "#?RADIANCE\n\n-Y 10000 +X 10000\n", {1, 2, 3, 4}, 4, "cannot be in", -1},
        {"truncated flat",
         "#?RADIANCE\n\n-Y 2 +X 2\n",
         {1, 2, 3, 4, 5, 6, 7, 8, 9, 9},
         10,
         "truncated in scanline 1",
         -2},
        {"run overflow",
         "#?RADIANCE\n\n-Y 1 +X 8\n",
         {2, 2, 0, 8, 128 + 9, 7},
         6,
         "run of 9 overflows the width 8",
         -1 - 4},
        {"literal overflow",
         "#?RADIANCE\n\n-Y 1 +X 8\n",
         {2, 2, 0, 8, 128 + 8, 7, 9, 1, 2, 3, 4, 5, 6, 7, 8, 9},
         16,
         "9 literal bytes overflow",
         -1 - 6},
        {"second run overflow",
         "#?RADIANCE\n\n-Y 1 +X 8\n",
         {2, 2, 0, 8, 128 + 5, 7, 128 + 4, 7},
         8,
         "run of 4 overflows",
         -1 - 6},
        {"length mismatch",
         "#?RADIANCE\n\n-Y 1 +X 8\n",
         {2, 2, 0, 9, 128 + 8, 7},
         6,
         "header says 9 pixels",
         -1},
        {"truncated rle",
         "#?RADIANCE\n\n-Y 1 +X 8\n",
         {2, 2, 0, 8, 128 + 8, 7, 128 + 8},
         7,
         "truncated",
         -2},
        {"old run first",
         "#?RADIANCE\n\n-Y 1 +X 2\n",
         {1, 1, 1, 2, 0, 0, 0, 0},
         8,
         "no pixel before it",
         -1},
        {"old run overflow",
         "#?RADIANCE\n\n-Y 1 +X 2\n",
         {9, 9, 9, 9, 1, 1, 1, 2},
         8,
         "run of 2 overflows",
         -1 - 4},
    };
    char dir[64], path[128];
    size_t k;
    tmpdir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/bad.hdr", dir);
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        const bad_file *c = cases + k;
        unsigned char buf[256];
        size_t hl = strlen(c->head), n = hl + c->ndata;
        long at = c->at == -2 ? (long)n : c->at < 0 ? (long)hl - (c->at + 1) : c->at;
        char want[160];
        img_rgb im = {1, 1, NULL};
        err_ctx e;
        err_init(&e, NULL, NULL);
        memcpy(buf, c->head, hl);
        memcpy(buf + hl, c->data, c->ndata);
        write_bytes(path, buf, n);
        ck_assert_msg(img_read_hdr(path, &im, &e) == -1, "%s: accepted", c->name);
        ck_assert_ptr_null(im.px);
        ck_assert_int_eq(im.w, 0);
        snprintf(want, sizeof want, "%s: byte %ld: ", path, at);
        ck_assert_msg(strncmp(e.msg, want, strlen(want)) == 0, "%s: '%s', wanted '%s...'",
                      c->name, e.msg, want);
        ck_assert_msg(strstr(e.msg, c->expect) != NULL, "%s: '%s'", c->name, e.msg);
    }
    {
        img_rgb im;
        err_ctx e;
        err_init(&e, NULL, NULL);
        snprintf(path, sizeof path, "%s/missing.hdr", dir);
        ck_assert_int_eq(img_read_hdr(path, &im, &e), -1);
        ck_assert_ptr_nonnull(strstr(e.msg, "missing.hdr: No such file"));
    }
    rm_rf(dir);
}
END_TEST

typedef int (*img_reader)(const char *, img_rgb *, err_ctx *);
typedef int (*img_writer)(const char *, const img_rgb *, err_ctx *);

/* a random w x h image written with wr into a fresh directory, then its
 * prefixes (every `stride`-th, 0: ever sparser; `at_byte`: the message
 * must name the byte) and `nflips` damaged copies read with rd: an error
 * naming the file, or (for flips in the data) an image; never a crash
 * (the ASan build checks the reads) */
static void damage(const char *ext, img_writer wr, img_reader rd, int w, int h, size_t stride,
                   int at_byte, int nflips, rng *r)
{
    char dir[64], path[128], bad[128];
    size_t n, k;
    unsigned char *d, *c;
    img_rgb b;
    err_ctx e;
    int i;
    err_init(&e, NULL, NULL);
    tmpdir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/a.%s", dir, ext);
    snprintf(bad, sizeof bad, "%s/b.%s", dir, ext);
    random_image(&b, w, h, r);
    ck_assert_msg(wr(path, &b, &e) == 0, "%s", e.msg);
    img_free(&b);
    d = ut_read(path, &n);
    for (k = 0; k < n; k += stride ? stride : 1 + k / 16) {
        write_bytes(bad, d, k);
        err_init(&e, NULL, NULL);
        ck_assert_msg(rd(bad, &b, &e) == -1, "prefix %lu accepted", (unsigned long)k);
        ck_assert_ptr_null(b.px);
        ck_assert_msg(strncmp(e.msg, bad, strlen(bad)) == 0 &&
                          (!at_byte || strstr(e.msg, ": byte ")),
                      "%s", e.msg);
    }
    c = malloc(n);
    for (i = 0; i < nflips; i++) {
        int j, flips = 1 + (int)(rnd(r) * 4);
        memcpy(c, d, n);
        for (j = 0; j < flips; j++)
            c[(size_t)(rnd(r) * (double)n)] = (unsigned char)(rnd(r) * 256);
        write_bytes(bad, c, n);
        err_init(&e, NULL, NULL);
        if (rd(bad, &b, &e) == 0)
            img_free(&b);
        else
            ck_assert_msg(strncmp(e.msg, bad, strlen(bad)) == 0, "%s", e.msg);
    }
    free(c);
    free(d);
    rm_rf(dir);
}

/* every prefix of a real file and thousands of damaged copies */
START_TEST(truncations_and_flips)
{
    rng r = {12345};
    damage("hdr", img_write_hdr, img_read_hdr, 40, 6, 1, 1, 3000, &r);
}
END_TEST

/* an independent reader: `prog` F | pfsoutpfm -, which must give w x h */
static void pfs_read(const char *prog, const char *path, int w, int h, img_rgb *out)
{
    char cmd[300];
    FILE *fp;
    snprintf(cmd, sizeof cmd, "%s '%s' | pfsoutpfm -", prog, path);
    fp = popen(cmd, "r");
    ck_assert_ptr_nonnull(fp);
    ck_assert_int_eq(read_pfm(fp, out), 0);
    ck_assert_int_eq(pclose(fp), 0);
    ck_assert_int_eq(out->w, w);
    ck_assert_int_eq(out->h, h);
}

/* pfsinrgbe reads our files as we do: pfsinrgbe F | pfsoutpfm - gives the
 * floats of img_read_hdr_floor (pfsinrgbe decodes m 2^(e-136)) up to its
 * RGB -> XYZ -> RGB round trip in float, and every value lies in the
 * bucket of the original, so the bytes are right independently of our
 * reader; img_read_hdr is half a step above for non-zero mantissas */
START_TEST(pfsinrgbe_reads_our_files)
{
    static const int widths[] = {77, 5};
    char dir[64], path[128];
    rng r = {987654321};
    int k;
    if (!have_pfstools("pfsinrgbe_reads_our_files"))
        return;
    tmpdir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/a.hdr", dir);
    for (k = 0; k < 2; k++) {
        img_rgb a, ours, fl, pfs;
        err_ctx e;
        size_t i, n;
        err_init(&e, NULL, NULL);
        random_image(&a, widths[k], 13, &r);
        ck_assert_msg(img_write_hdr(path, &a, &e) == 0, "%s", e.msg);
        ck_assert_msg(img_read_hdr(path, &ours, &e) == 0, "%s", e.msg);
        ck_assert_msg(img_read_hdr_floor(path, &fl, &e) == 0, "%s", e.msg);
        pfs_read("pfsinrgbe", path, a.w, a.h, &pfs);
        n = (size_t)a.w * (size_t)a.h;
        for (i = 0; i < n; i++) {
            const float *o = a.px + 3 * i, *p = pfs.px + 3 * i, *q = ours.px + 3 * i,
                        *f = fl.px + 3 * i;
            double m = o[0] > o[1] ? o[0] : o[1], step, tol;
            int c, ex;
            if (o[2] > m)
                m = o[2];
            frexp(m, &ex);
            step = ldexp(1.0, ex - 8);
            tol = 1e-5 * m + 1e-38;
            for (c = 0; c < 3; c++) {
                ck_assert_msg(fabs(p[c] - f[c]) <= tol, "pixel %lu: pfs %.9g, ours %.9g",
                              (unsigned long)i, p[c], f[c]);
                if (m > 1e-32) {
                    ck_assert_double_le(p[c], o[c] + tol);
                    ck_assert_double_lt(o[c], p[c] + step + tol);
                    ck_assert_msg(fabs(q[c] - (f[c] > 0 ? f[c] + 0.5 * step : 0.0)) <= 1e-7 * m,
                                  "pixel %lu: %.9g vs %.9g", (unsigned long)i, q[c],
                                  f[c] > 0 ? f[c] + 0.5 * step : 0.0);
                }
            }
        }
        img_free(&a);
        img_free(&ours);
        img_free(&fl);
        img_free(&pfs);
    }
    rm_rf(dir);
}
END_TEST

/* metadata: written, read back by us, by pfsinrgbe (which must still
 * read the picture) and by OpenEXR's own reader for EXR */
START_TEST(metadata_roundtrip)
{
    char dir[64], path[128];
    rng r = {77};
    int k;
    tmpdir(dir, sizeof dir);
    for (k = 0; k < 2; k++) {
        img_rgb a, b;
        img_meta m, got;
        err_ctx e;
        err_init(&e, NULL, NULL);
        memset(&m, 0, sizeof m);
        random_image(&a, 20, 7, &r);
        img_meta_set(&m, "SOFTWARE", "r test %d", 1);
        img_meta_set(&m, "R_FRAME", "%d", 12);
        img_meta_set(&m, "R_NOTE", "line\nbreak\x01");
        img_meta_set(&m, "R_FRAME", "%d", 13); /* replaces */
        img_meta_set(&m, "bad key", "x");      /* not a name: ignored */
        ck_assert_int_eq(m.n, 3);
        snprintf(path, sizeof path, "%s/a.%s", dir, k ? "exr" : "hdr");
        ck_assert_msg((k ? img_write_exr_meta(path, &a, &m, &e)
                         : img_write_hdr_meta(path, &a, &m, &e)) == 0,
                      "%s", e.msg);
        ck_assert_msg(img_read_meta(path, &got, &e) == 0, "%s", e.msg);
        ck_assert_str_eq(img_meta_get(&got, "SOFTWARE"), "r test 1");
        ck_assert_str_eq(img_meta_get(&got, "R_FRAME"), "13");
        ck_assert_str_eq(img_meta_get(&got, "R_NOTE"), "line?break?");
        ck_assert_ptr_null(img_meta_get(&got, "bad key"));
        /* the pixels are untouched by the header */
        ck_assert_msg((k ? img_read_exr(path, &b, &e) : img_read_hdr(path, &b, &e)) == 0, "%s",
                      e.msg);
        ck_assert_int_eq(b.w, a.w);
        ck_assert_int_eq(b.h, a.h);
        if (!k && have_pfstools("metadata_roundtrip")) {
            img_rgb pfs;
            pfs_read("pfsinrgbe", path, a.w, a.h, &pfs);
            img_free(&pfs);
        }
        img_free(&a);
        img_free(&b);
    }
    rm_rf(dir);
}
END_TEST

static void note_pixel(void *user, int x, int y)
{
    int *log = user;
    log[2 * log[0] + 1] = x;
    log[2 * log[0] + 2] = y;
    log[0]++;
}

/* ------------------------------------------------------------------ */
/* OpenEXR */

/* the nearest half of v: what OpenEXR stores (round to nearest even),
 * computed here from half's definition: 10 mantissa bits, exponents
 * -14..15, subnormals in steps of 2^-24; img_write_exr clamps what lies
 * beyond the largest, 65504 */
static double to_half(double v)
{
    double a = fabs(v), step, q;
    int ex;
    if (a >= 65504)
        return v < 0 ? -65504 : 65504;
    frexp(a, &ex); /* a = f 2^ex, f in [0.5, 1) */
    step = ex - 1 < -14 ? ldexp(1.0, -24) : ldexp(1.0, ex - 11);
    q = nearbyint(a / step) * step;
    return v < 0 ? -q : q;
}

START_TEST(exr_roundtrip)
{
    static const int sizes[][2] = {{77, 13}, {1, 1}, {5, 40}};
    char dir[64], path[128];
    rng r = {4242};
    int k;
    tmpdir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/a.exr", dir);
    for (k = 0; k < 3; k++) {
        img_rgb a, b;
        err_ctx e;
        size_t i, n;
        err_init(&e, NULL, NULL);
        random_image(&a, sizes[k][0], sizes[k][1], &r);
        n = (size_t)a.w * (size_t)a.h;
        for (i = 0; i < 3 * n; i++) /* within half's range, some beyond it */
            a.px[i] = (float)(a.px[i] > 1e-10 ? fmod(a.px[i] * 1e4, 70000.0) : a.px[i]);
        ck_assert_msg(img_write_exr(path, &a, &e) == 0, "%s", e.msg);
        ck_assert_msg(img_read_exr(path, &b, &e) == 0, "%s", e.msg);
        ck_assert_int_eq(b.w, a.w);
        ck_assert_int_eq(b.h, a.h);
        for (i = 0; i < 3 * n; i++)
            ck_assert_msg(b.px[i] == (float)to_half(a.px[i]),
                          "value %lu: %.9g stored as %.9g, half "
                          "%.9g",
                          (unsigned long)i, a.px[i], b.px[i], to_half(a.px[i]));
        if (tm_pfstools_available() && system("command -v pfsinexr >/dev/null 2>&1") == 0) {
            /* pfstools' reader (OpenEXR's C++ library) sees the same values,
             * up to its RGB -> XYZ -> RGB round trip in float */
            img_rgb p;
            pfs_read("pfsinexr", path, a.w, a.h, &p);
            for (i = 0; i < n; i++) {
                const float *x = b.px + 3 * i, *y = p.px + 3 * i;
                double m = fmax(x[0], fmax(x[1], x[2]));
                int c;
                if (!isfinite(m))
                    continue;
                for (c = 0; c < 3; c++)
                    ck_assert_msg(fabs(x[c] - y[c]) <= 1e-5 * m + 1e-30,
                                  "pixel %lu: ours %.9g, pfsinexr %.9g", (unsigned long)i, x[c],
                                  y[c]);
            }
            img_free(&p);
        }
        img_free(&a);
        img_free(&b);
    }
    rm_rf(dir);
}
END_TEST

START_TEST(exr_damaged_files_fail_cleanly)
{
    img_rgb b;
    err_ctx e;
    rng r = {777};
    damage("exr", img_write_exr, img_read_exr, 40, 20, 0, 0, 1000, &r);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(img_read_exr("/nonexistent/missing.exr", &b, &e), -1);
    ck_assert_msg(strstr(e.msg, "missing.exr") != NULL, "%s", e.msg);
}
END_TEST

/* a reader on a file, for ut_limited */
typedef struct {
    img_reader rd;
    const char *path;
} limited_read;

static int read_limited(void *arg, char *msg, size_t n)
{
    const limited_read *l = arg;
    img_rgb b;
    err_ctx e;
    int rc;
    err_init(&e, NULL, NULL);
    rc = l->rd(l->path, &b, &e);
    snprintf(msg, n, "%s", e.msg);
    if (rc == 0)
        img_free(&b);
    return rc;
}

/* rd refuses path with a message that names it and holds `why`, also in
 * a child limited to 1 GB of address space, where allocating what the
 * file claims would fail instead (release build only: ASan's shadow takes
 * terabytes of address space) */
static void refused_before_allocating(img_reader rd, const char *path, const char *why)
{
    img_rgb b;
    err_ctx e;
    char msg[1024];
    limited_read l;
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(rd(path, &b, &e), -1);
    ck_assert_ptr_null(b.px);
    ck_assert_msg(strstr(e.msg, path) == e.msg && strstr(e.msg, why), "%s", e.msg);
    if (ut_asan())
        return;
    l.rd = rd;
    l.path = path;
    ck_assert_int_eq(ut_limited((size_t)1 << 30, read_limited, &l, msg, sizeof msg), -1);
    ck_assert_msg(strstr(msg, why), "under 1 GB: %s", msg);
}

/* issue 22: the size line was held only to 4 bytes a line and 64 pixels a
 * byte, so 4 MB of run-length encoded lines (16 pixels a byte) could
 * claim 32767 x 8192 pixels (3.2 GB of floats) and have 0.8 GB of them
 * filled before the data ended; every line is now decoded once before the
 * pixels are allocated: refused naming the line, also in a child limited
 * to 1 GB of address space (release build only), where the allocation
 * failed before */
START_TEST(hdr_lines_checked_before_allocating)
{
    char dir[64], path[128];
    const int w = 32767, lines = 2021;
    unsigned char line[2076], *p = line;
    FILE *fp;
    int c, k;
    tmpdir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/claim.hdr", dir);
    /* one RLE line: 2 2 and the width, then per channel 258 runs of 127
     * and one of 1 */
    *p++ = 2;
    *p++ = 2;
    *p++ = (unsigned char)(w >> 8);
    *p++ = (unsigned char)(w & 255);
    for (c = 0; c < 4; c++) {
        for (k = 0; k < 258; k++) {
            *p++ = 128 + 127;
            *p++ = (unsigned char)(c == 3 ? 128 : 100);
        }
        *p++ = 128 + 1;
        *p++ = (unsigned char)(c == 3 ? 128 : 100);
    }
    ck_assert_uint_eq((size_t)(p - line), sizeof line);
    fp = fopen(path, "wb");
    ck_assert_ptr_nonnull(fp);
    fprintf(fp, "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 8192 +X %d\n", w);
    for (k = 0; k < lines; k++)
        fwrite(line, 1, sizeof line, fp);
    fclose(fp);
    refused_before_allocating(img_read_hdr, path, "truncated in scanline 2021 of 8192");
    rm_rf(dir);
}
END_TEST

/* a 16 x 16 EXR (ZIP: one chunk of 16 lines) into path, its data and
 * display windows' corner (15, 15) replaced by (x1, y1) and `pad` zero
 * bytes appended: a file that claims more pixels than it holds */
static void claiming_exr(const char *path, int x1, int y1, size_t pad)
{
    img_rgb a;
    err_ctx e;
    unsigned char *d, box[16], want[16];
    size_t n, i, found = 0;
    const int32_t from[4] = {0, 0, 15, 15};
    int32_t to[4] = {0, 0, 0, 0};
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(img_alloc(&a, 16, 16), 0);
    ck_assert_msg(img_write_exr(path, &a, &e) == 0, "%s", e.msg);
    img_free(&a);
    d = ut_read(path, &n);
    to[2] = x1;
    to[3] = y1;
    memcpy(want, from, sizeof want); /* little-endian, as the file */
    memcpy(box, to, sizeof box);
    for (i = 0; i + 16 <= n; i++)
        if (!memcmp(d + i, want, 16)) {
            memcpy(d + i, box, 16);
            found++;
        }
    ck_assert_uint_eq(found, 2);
    d = realloc(d, n + pad);
    memset(d + n, 0, pad);
    write_bytes(path, d, n + pad);
    free(d);
}

/* issue 22: a 1.7 KB EXR whose data window claims 65536 x 65536 pixels
 * was allocated in full (48 GB) before the chunks were read; now the
 * chunks the window needs are checked against the file first: refused at
 * once, naming the file and why, in a child limited to 1 GB of address
 * space too (release build only: ASan's shadow needs terabytes); and a
 * window of more chunks than the file holds, one wider than its chunk can
 * unpack to, one wider than IMG_MAX_DIM */
START_TEST(exr_claims_checked_before_allocating)
{
    char dir[64], path[128];
    img_rgb b;
    err_ctx e;
    tmpdir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/huge.exr", dir);
    claiming_exr(path, 65535, 65535, 1000);
    refused_before_allocating(img_read_exr, path,
                              "65536 x 65536 pixels needs 4096 chunks, more than its");
    /* enough bytes for the chunk table's size, but not its chunks */
    claiming_exr(path, 15, 65535, 70000);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(img_read_exr(path, &b, &e), -1);
    ck_assert_msg(strstr(e.msg, "the chunk of line") && strstr(e.msg, "truncated or damaged"),
                  "%s", e.msg);
    /* one chunk of 16 lines 65536 wide: 6 MB of halves from its 300 bytes */
    claiming_exr(path, 65535, 15, 0);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(img_read_exr(path, &b, &e), -1);
    ck_assert_msg(strstr(e.msg, "the chunk of line 0 would unpack 6291456 bytes from"), "%s",
                  e.msg);
    /* wider than any image here (OpenEXR itself refuses windows near INT_MAX) */
    claiming_exr(path, 70000, 15, 0);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(img_read_exr(path, &b, &e), -1);
    ck_assert_msg(strstr(e.msg, "is not 1 to 65536 pixels a side"), "%s", e.msg);
    rm_rf(dir);
}
END_TEST

START_TEST(check_finite)
{
    img_rgb im;
    int log[32] = {0}, i;
    ck_assert_int_eq(img_alloc(&im, 4, 2), 0);
    for (i = 0; i < 24; i++)
        im.px[i] = 0.5f;
    im.px[3 * 1 + 0] = (float)NAN;
    im.px[3 * 2 + 1] = (float)INFINITY;
    im.px[3 * 3 + 2] = -(float)INFINITY;
    im.px[3 * 5 + 0] = -1e-20f;
    im.px[3 * 6 + 1] = -0.0f; /* not negative */
    ck_assert_int_eq(img_check_finite(&im, note_pixel, log), 4);
    ck_assert_int_eq(log[0], 4);
    ck_assert_int_eq(log[1], 1);
    ck_assert_int_eq(log[2], 0);
    ck_assert_int_eq(log[3], 2);
    ck_assert_int_eq(log[4], 0);
    ck_assert_int_eq(log[5], 3);
    ck_assert_int_eq(log[6], 0);
    ck_assert_int_eq(log[7], 1);
    ck_assert_int_eq(log[8], 1);
    for (i = 0; i < 8; i++) {
        float *p = im.px + 3 * i;
        if (i == 1 || i == 2 || i == 3 || i == 5) {
            ck_assert_double_eq(p[0], 0);
            ck_assert_double_eq(p[1], 0);
            ck_assert_double_eq(p[2], 0);
        } else {
            ck_assert_double_eq(p[0], 0.5f);
            ck_assert_double_eq(p[2], 0.5f);
        }
    }
    ck_assert_int_eq(img_check_finite(&im, NULL, NULL), 0);
    img_free(&im);
    ck_assert_ptr_null(im.px);
    img_free(&im);
    ck_assert_int_eq(img_alloc(&im, 0, 5), -1);
    ck_assert_int_eq(img_alloc(&im, 5, IMG_MAX_DIM + 1), -1);
}
END_TEST

/* ------------------------------------------------------------------ */
/* atomic writes, JPEG */

START_TEST(atomic_writes)
{
    char dir[64], path[160], list[512];
    img_rgb a;
    err_ctx e;
    unsigned char rgb[12 * 8 * 3];
    int i;
    err_init(&e, NULL, NULL);
    tmpdir(dir, sizeof dir);
    ck_assert_int_eq(img_alloc(&a, 12, 8), 0);
    for (i = 0; i < 12 * 8 * 3; i++) {
        a.px[i] = (float)i;
        rgb[i] = (unsigned char)i;
    }
    snprintf(path, sizeof path, "%s/frame_0001.hdr", dir);
    ck_assert_msg(img_write_hdr(path, &a, &e) == 0, "%s", e.msg);
    ck_assert_msg(img_write_hdr(path, &a, &e) == 0, "%s", e.msg); /* over an old one */
    snprintf(path, sizeof path, "%s/frame_0001.jpg", dir);
    ck_assert_msg(ldr_write_jpeg(path, rgb, 12, 8, 90, &e) == 0, "%s", e.msg);
    listing(dir, list, sizeof list);
    ck_assert_str_eq(list, "frame_0001.hdr frame_0001.jpg");

    /* a directory that does not exist: an error naming the file, nothing
     * written anywhere */
    snprintf(path, sizeof path, "%s/no/such/frame_0001.hdr", dir);
    ck_assert_int_eq(img_write_hdr(path, &a, &e), -1);
    ck_assert_msg(strncmp(e.msg, path, strlen(path)) == 0 && strstr(e.msg, "No such file"), "%s",
                  e.msg);
    err_init(&e, NULL, NULL);
    snprintf(path, sizeof path, "%s/no/frame_0001.jpg", dir);
    ck_assert_int_eq(ldr_write_jpeg(path, rgb, 12, 8, 90, &e), -1);
    ck_assert_msg(strncmp(e.msg, path, strlen(path)) == 0, "%s", e.msg);
    /* the rename fails (a directory has the name): the temporary goes */
    snprintf(path, sizeof path, "%s/d.hdr", dir);
    ck_assert_int_eq(mkdir(path, 0777), 0);
    snprintf(path, sizeof path, "%s/d.hdr/x", dir);
    write_bytes(path, "x", 1);
    snprintf(path, sizeof path, "%s/d.hdr", dir);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(img_write_hdr(path, &a, &e), -1);
    ck_assert_msg(strncmp(e.msg, path, strlen(path)) == 0, "%s", e.msg);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(ldr_write_jpeg(path, rgb, 12, 8, 90, &e), -1);
    listing(dir, list, sizeof list);
    ck_assert_str_eq(list, "d.hdr frame_0001.hdr frame_0001.jpg");
    /* bad arguments */
    snprintf(path, sizeof path, "%s/q.jpg", dir);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(ldr_write_jpeg(path, rgb, 12, 8, 101, &e), -1);
    ck_assert_ptr_nonnull(strstr(e.msg, "quality"));
    snprintf(path, sizeof path, "%s/", dir);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(img_write_hdr(path, &a, &e), -1);
    listing(dir, list, sizeof list);
    ck_assert_str_eq(list, "d.hdr frame_0001.hdr frame_0001.jpg");
    img_free(&a);
    rm_rf(dir);
}
END_TEST

START_TEST(jpeg_reads_back)
{
    char dir[64], path[128];
    unsigned char rgb[64 * 48 * 3], *back;
    err_ctx e;
    int x, y, w, h, mx;
    double mean;
    err_init(&e, NULL, NULL);
    tmpdir(dir, sizeof dir);
    for (y = 0; y < 48; y++)
        for (x = 0; x < 64; x++) {
            unsigned char *p = rgb + 3 * (y * 64 + x);
            p[0] = (unsigned char)(4 * x);
            p[1] = (unsigned char)(5 * y);
            p[2] = (unsigned char)(y < 24 ? 200 : 30); /* top half bright */
        }
    snprintf(path, sizeof path, "%s/g.jpg", dir);
    ck_assert_msg(ldr_write_jpeg(path, rgb, 64, 48, 95, &e) == 0, "%s", e.msg);
    back = read_jpeg(path, &w, &h);
    ck_assert_ptr_nonnull(back);
    ck_assert_int_eq(w, 64);
    ck_assert_int_eq(h, 48);
    diff8(rgb, back, sizeof rgb, &mean, &mx);
    ck_assert_msg(mean < 2 && mx < 80, "mean %g max %d", mean, mx);
    free(back);
    rm_rf(dir);
}
END_TEST

/* A sequence's quantization held (ldr_write_jpeg_held): frame b is frame a
 * with one pixel in twenty one level up (noise that barely moves) and
 * one 16 x 16 square 40 levels up (a real change).  Outside the square's
 * blocks the held JPEG of b must decode as a's did, nearly everywhere,
 * where plain coding flips roundings; inside, the change must pass; and
 * each frame stays as near its input as plain coding's bound. */
START_TEST(jpeg_hold_keeps_still_blocks)
{
    enum { W = 64, H = 48 };
    char dir[64], path[4][128];
    unsigned char a[W * H * 3], b[W * H * 3], *d[4];
    err_ctx e;
    rng r = {2468};
    ldr_jpeg_hold *hd;
    int x, y, k, w, h, mx, moved[2] = {0, 0};
    double mean, in_sq[2] = {0, 0}, want = 0;
    err_init(&e, NULL, NULL);
    tmpdir(dir, sizeof dir);
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++)
            for (k = 0; k < 3; k++) {
                size_t i = 3 * ((size_t)y * W + (size_t)x) + (size_t)k;
                int v = 30 + x + y + 20 * k + (int)(15 * sin(0.7 * x + 0.3 * y));
                int sq = x >= 32 && x < 48 && y >= 16 && y < 32;
                a[i] = (unsigned char)v;
                b[i] = (unsigned char)(v + (rnd(&r) < 0.05) + 40 * sq);
                if (sq && k == 1)
                    want += (double)b[i] - a[i];
            }
    want /= 256;
    for (k = 0; k < 4; k++)
        snprintf(path[k], sizeof path[k], "%s/%d.jpg", dir, k);
    hd = ldr_jpeg_hold_new(0.5);
    ck_assert_ptr_nonnull(hd);
    ck_assert_msg(ldr_write_jpeg(path[0], a, W, H, 95, &e) == 0, "%s", e.msg);
    ck_assert_msg(ldr_write_jpeg(path[1], b, W, H, 95, &e) == 0, "%s", e.msg);
    ck_assert_msg(ldr_write_jpeg_held(path[2], a, W, H, 95, hd, &e) == 0, "%s", e.msg);
    ck_assert_msg(ldr_write_jpeg_held(path[3], b, W, H, 95, hd, &e) == 0, "%s", e.msg);
    for (k = 0; k < 4; k++) {
        d[k] = read_jpeg(path[k], &w, &h);
        ck_assert_ptr_nonnull(d[k]);
        ck_assert(w == W && h == H);
        diff8(k % 2 ? b : a, d[k], sizeof a, &mean, &mx);
        ck_assert_msg(mean < (k < 2 ? 2.0 : 2.5) && mx < 40, "frame %d: mean %g max %d", k, mean,
                      mx);
    }
    /* the first held frame is the plain one's, bit for bit */
    diff8(d[0], d[2], sizeof a, &mean, &mx);
    ck_assert_msg(mean < 0.2 && mx <= 3, "mean %g max %d", mean, mx);
    {
        size_t n0, n2;
        unsigned char *f0 = ut_read(path[0], &n0), *f2 = ut_read(path[2], &n2);
        ck_assert_msg(f0 && f2 && n0 == n2 && !memcmp(f0, f2, n0),
                      "the first held JPEG is not ldr_write_jpeg's");
        free(f0);
        free(f2);
    }
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++) {
            /* the square's 16 x 16 macroblock and the chroma that reaches past it */
            int near = x >= 24 && x < 56 && y >= 8 && y < 40;
            int sq = x >= 32 && x < 48 && y >= 16 && y < 32;
            size_t i = 3 * ((size_t)y * W + (size_t)x);
            for (k = 0; k < 2; k++) {
                const unsigned char *p = d[2 * k], *q = d[2 * k + 1];
                if (!near)
                    moved[k] += p[i] != q[i] || p[i + 1] != q[i + 1] || p[i + 2] != q[i + 2];
                if (sq)
                    in_sq[k] += ((double)q[i + 1] - p[i + 1]) / 256;
            }
        }
    ck_assert_msg(moved[0] > 300, "plain coding moved only %d still pixels", moved[0]);
    ck_assert_msg(moved[1] * 10 < moved[0], "held: %d still pixels moved, plain %d", moved[1],
                  moved[0]);
    ck_assert_msg(fabs(in_sq[1] - want) < 3 && fabs(in_sq[0] - want) < 3,
                  "the square rose %g (held), %g (plain), by %g", in_sq[1], in_sq[0], want);
    for (k = 0; k < 4; k++)
        free(d[k]);
    /* another size is coded plainly, a failed write forgets the frame */
    ck_assert_msg(ldr_write_jpeg_held(path[0], a, 32, 32, 95, hd, &e) == 0, "%s", e.msg);
    snprintf(path[1], sizeof path[1], "%s/no/such.jpg", dir);
    ck_assert_int_eq(ldr_write_jpeg_held(path[1], a, 32, 32, 95, hd, &e), -1);
    ck_assert_msg(strncmp(e.msg, path[1], strlen(path[1])) == 0, "%s", e.msg);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(ldr_write_jpeg_held(path[0], a, 32, 32, 101, hd, &e), -1);
    ck_assert_ptr_nonnull(strstr(e.msg, "quality"));
    ldr_jpeg_hold_free(hd);
    ck_assert_ptr_null(ldr_jpeg_hold_new(0));
    ck_assert_ptr_null(ldr_jpeg_hold_new(-1));
    ck_assert_ptr_null(ldr_jpeg_hold_new(LDR_JPEG_HOLD_MAX + 1));
    ck_assert_ptr_null(ldr_jpeg_hold_new(NAN));
    rm_rf(dir);
}
END_TEST

/* ------------------------------------------------------------------ */
/* tone mapping against pfstools */

/* 0: a gradient over 5 decades (1e-2 .. 1e3, left to right, grey);
 * 1: a small bright spot (5000) on a dim textured background;
 * 2: a coloured image (each channel its own ramp, a pure red corner);
 * 3: coloured noise over 6 decades */
static void synthetic(img_rgb *im, int kind)
{
    int x, y, w = 97, h = 61;
    ck_assert_int_eq(img_alloc(im, w, h), 0);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            float *p = im->px + 3 * (y * w + x);
            if (kind == 0) {
                p[0] = p[1] = p[2] = (float)pow(10.0, -2 + 5.0 * x / (w - 1));
            } else if (kind == 1) {
                double dx = x - 40, dy = y - 30, v = 0.05 + 0.02 * sin(x * 0.3) * cos(y * 0.2);
                if (dx * dx + dy * dy < 9)
                    v = 5000;
                p[0] = (float)v;
                p[1] = (float)(0.9 * v);
                p[2] = (float)(0.8 * v);
            } else if (kind == 3) {
                /* noise: independent channels over 6 decades, some black */
                unsigned long long q = (unsigned long long)(y * w + x + 1) *
                                       0x9E3779B97F4A7C15ULL;
                int c;
                for (c = 0; c < 3; c++) {
                    q ^= q >> 29;
                    q *= 0xBF58476D1CE4E5B9ULL;
                    q ^= q >> 32;
                    p[c] = (q & 15) == 0 ? 0.0f
                                         : (float)pow(10.0, -3 + 6.0 * (double)(q >> 11) /
                                                                     9007199254740992.0);
                }
            } else {
                p[0] = (float)pow(10.0, -1 + 3.0 * x / w);
                p[1] = (float)(0.5 * (1 + sin(y * 0.2)));
                p[2] = (float)(0.3 * pow(10.0, 2.0 * y / h - 1));
                if (x < 10 && y < 10)
                    p[1] = p[2] = 0; /* pure red */
            }
        }
}

static const char *const synth_name[4] = {"gradient", "spot", "colour", "noise"};

/* the built-in operator on one frame with its own statistics (p's pixels
 * and percentile) */
static void map_one(const img_rgb *im, const tm_params *p, unsigned char *out)
{
    tm_stats *st = tm_stats_new();
    float lwa, lwmax;
    ck_assert_ptr_nonnull(st);
    tm_stats_add(st, im, NULL);
    tm_stats_adapt(st, p->percentile, &lwa, &lwmax);
    ck_assert_int_eq(tm_map(im, lwa, lwmax, p, out), 0);
    tm_stats_free(st);
}

/* the operator alone: the same floats through a PFM file into
 * pfsinpfm | pfstmo_drago03 | pfsgamma | pfsoutppm, against tm_drago03 */
START_TEST(drago03_matches_pfstmo)
{
    static const double params[][2] = {{2.2, 0.85}, {1.8, 0.85}, {2.2, 0.7}};
    char dir[64], path[128], cmd[400];
    int kind, k;
    if (!have_pfstools("drago03_matches_pfstmo"))
        return;
    tmpdir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/a.pfm", dir);
    for (kind = 0; kind < 4; kind++) {
        img_rgb im;
        synthetic(&im, kind);
        write_pfm(path, &im);
        for (k = 0; k < 3; k++) {
            unsigned char *ref, *ours = malloc((size_t)im.w * im.h * 3);
            int w, h, mx;
            double mean;
            FILE *fp;
            snprintf(cmd, sizeof cmd,
                     "pfsinpfm '%s' | pfstmo_drago03 -b %g | pfsgamma -g %g | pfsoutppm -", path,
                     params[k][1], params[k][0]);
            fp = popen(cmd, "r");
            ck_assert_ptr_nonnull(fp);
            ref = read_ppm(fp, &w, &h);
            ck_assert_int_eq(pclose(fp), 0);
            ck_assert_ptr_nonnull(ref);
            ck_assert_int_eq(w, im.w);
            ck_assert_int_eq(h, im.h);
            ck_assert_int_eq(tm_drago03(&im, params[k][0], params[k][1], ours), 0);
            diff8(ours, ref, (size_t)w * h * 3, &mean, &mx);
            printf("drago03 built-in vs pfstmo (same floats), %s, gamma %g, bias %g: mean %.4f "
                   "max %d\n",
                   synth_name[kind], params[k][0], params[k][1], mean, mx);
            ck_assert_msg(mean <= 0.05 && mx <= 1, "%s: mean %g max %d", synth_name[kind], mean,
                          mx);
            free(ref);
            free(ours);
        }
        img_free(&im);
    }
    rm_rf(dir);
}
END_TEST

/* the two paths of tm_dir on our .hdr files, before JPEG: tm_pfstools
 * against tm_drago03 on img_read_hdr_floor */
START_TEST(tm_paths_agree_on_hdr)
{
    char dir[64], path[128];
    int kind;
    if (!have_pfstools("tm_paths_agree_on_hdr"))
        return;
    tmpdir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/a.hdr", dir);
    for (kind = 0; kind < 4; kind++) {
        img_rgb im, rd;
        err_ctx e;
        unsigned char *ref, *ours;
        int w, h, mx;
        double mean;
        err_init(&e, NULL, NULL);
        synthetic(&im, kind);
        ck_assert_msg(img_write_hdr(path, &im, &e) == 0, "%s", e.msg);
        ck_assert_msg(img_read_hdr_floor(path, &rd, &e) == 0, "%s", e.msg);
        ck_assert_msg(tm_pfstools(path, 2.2, TM_DRAGO_BIAS, 0, &ref, &w, &h, &e) == 0, "%s",
                      e.msg);
        ck_assert_int_eq(w, im.w);
        ck_assert_int_eq(h, im.h);
        ours = malloc((size_t)w * h * 3);
        ck_assert_int_eq(tm_drago03(&rd, 2.2, TM_DRAGO_BIAS, ours), 0);
        diff8(ours, ref, (size_t)w * h * 3, &mean, &mx);
        printf("tm_dir paths (built-in vs pfstools) on .hdr, %s: mean %.4f max %d\n",
               synth_name[kind], mean, mx);
        ck_assert_msg(mean <= 0.05 && mx <= 1, "%s: mean %g max %d", synth_name[kind], mean, mx);
        /* sanity of the result itself: the brightest pixel maps to the top */
        if (kind == 1)
            ck_assert_int_ge(ours[3 * (30 * w + 40)], 250);
        {
            /* an exposure after the curve: pfsgamma -m 2^exposure against
             * the built-in operator's */
            static const double exps[2] = {1.5, -1};
            int k;
            for (k = 0; k < 2; k++) {
                tm_params p;
                unsigned char *pe;
                int w2, h2;
                tm_params_thesis(&p);
                p.exposure = exps[k];
                ck_assert_msg(tm_pfstools(path, 2.2, TM_DRAGO_BIAS, p.exposure, &pe, &w2, &h2,
                                          &e) == 0,
                              "%s", e.msg);
                map_one(&rd, &p, ours);
                diff8(ours, pe, (size_t)w * h * 3, &mean, &mx);
                printf("tm_dir paths (built-in vs pfstools) on .hdr, %s, exposure %g: mean %.4f "
                       "max %d\n",
                       synth_name[kind], p.exposure, mean, mx);
                ck_assert_msg(mean <= 0.05 && mx <= 1, "%s exposure %g: mean %g max %d",
                              synth_name[kind], p.exposure, mean, mx);
                free(pe);
            }
        }
        free(ref);
        free(ours);
        img_free(&im);
        img_free(&rd);
    }
    rm_rf(dir);
}
END_TEST

START_TEST(tm_drago03_arguments)
{
    img_rgb im;
    unsigned char out[3 * 4];
    int i;
    ck_assert_int_eq(img_alloc(&im, 2, 2), 0);
    for (i = 0; i < 12; i++)
        im.px[i] = 1;
    im.px[3] = (float)NAN; /* counts as 0 */
    im.px[6] = im.px[7] = im.px[8] = 0;
    ck_assert_int_eq(tm_drago03(&im, 2.2, 0.85, out), 0);
    ck_assert_int_eq(out[6], 0);
    ck_assert_int_eq(out[7], 0);
    ck_assert_int_eq(out[8], 0);
    ck_assert_int_eq(out[3], 0);
    ck_assert_int_gt(out[4], 0);
    ck_assert_int_eq(tm_drago03(&im, 0, 0.85, out), -1);
    ck_assert_int_eq(tm_drago03(&im, 2.2, 0, out), -1);
    ck_assert_int_eq(tm_drago03(&im, 2.2, 1.5, out), -1);
    ck_assert_int_eq(tm_drago03(&im, 2.2, 0.85, NULL), -1);
    img_free(&im);
}
END_TEST

static void make_frames(const char *dir, int n)
{
    int k;
    for (k = 0; k < n; k++) {
        char path[512];
        img_rgb im;
        err_ctx e;
        err_init(&e, NULL, NULL);
        synthetic(&im, k % 3);
        snprintf(path, sizeof path, "%s/frame_%04d.hdr", dir, k + 1);
        ck_assert_msg(img_write_hdr(path, &im, &e) == 0, "%s", e.msg);
        img_free(&im);
    }
}

/* Drago's eq. 4 written out in double for a grey pixel of luminance y,
 * adaptation lwa and maximum lwmax (bias 0.85, Ldmax 100): the display
 * value before exposure and encoding */
static double drago_grey(double y, double lwa, double lwmax)
{
    double yw = y / lwa, lmax = lwmax / lwa;
    return log(yw + 1) / log(2 + 8 * pow(yw / lmax, log(0.85) / log(0.5))) / log10(lmax + 1);
}

static double iec_encode(double l) /* IEC 61966-2-1 */
{
    return l <= 0.0031308 ? 12.92 * l : 1.055 * pow(l, 1 / 2.4) - 0.055;
}

/* a grey ramp over four decades, w x 1 */
static void grey_ramp(img_rgb *im, int w, double lo, double decades)
{
    int x;
    ck_assert_int_eq(img_alloc(im, w, 1), 0);
    for (x = 0; x < w; x++)
        im->px[3 * x] = im->px[3 * x + 1] = im->px[3 * x + 2] =
            (float)(lo * pow(10.0, decades * x / (w - 1)));
}

/* srgb against gamma output, both against Drago's formula in double:
 * gamma truncates 255 L^(1/gamma) as pfsoutppm does, srgb rounds
 * 255 encode(L) */
START_TEST(tm_srgb_and_gamma_output)
{
    img_rgb im;
    tm_params p;
    unsigned char g[3 * 64], sr[3 * 64];
    double lsum = 0, lwa, lwmax = 0;
    int x, diff = 0;
    grey_ramp(&im, 64, 0.01, 4);
    for (x = 0; x < 64; x++) { /* the statistics, in double (pfs' Y row sums to 1) */
        double y = im.px[3 * x] * (0.212656 + 0.715158 + 0.072186);
        lsum += log(y + 1e-4);
        lwmax = y > lwmax ? y : lwmax;
    }
    lwa = exp(lsum / 64);
    tm_params_thesis(&p);
    map_one(&im, &p, g);
    p.srgb = 1;
    map_one(&im, &p, sr);
    for (x = 0; x < 64; x++) {
        double y = im.px[3 * x] * (0.212656 + 0.715158 + 0.072186), l = drago_grey(y, lwa, lwmax);
        int wg = (int)(255 * pow(l, 1 / 2.2)), ws = (int)floor(255 * iec_encode(l) + 0.5), c;
        for (c = 0; c < 3; c++) {
            ck_assert_msg(abs(g[3 * x + c] - wg) <= 1, "gamma x=%d: %d vs %d", x, g[3 * x + c],
                          wg);
            ck_assert_msg(abs(sr[3 * x + c] - ws) <= 1, "srgb x=%d: %d vs %d", x, sr[3 * x + c],
                          ws);
        }
        diff += g[3 * x] != sr[3 * x];
    }
    ck_assert_int_gt(diff, 32); /* the two encodings do differ */
    img_free(&im);
}
END_TEST

/* exposure acts on the display-linear values: with a gamma of 1, +1 stop
 * doubles every byte below the top (to the truncation), -1 halves it */
START_TEST(tm_exposure_doubles_display_values)
{
    img_rgb im;
    tm_params p;
    unsigned char b0[3 * 64], b1[3 * 64], bm[3 * 64], s0[3 * 64], s1[3 * 64];
    int i, checked = 0;
    grey_ramp(&im, 64, 0.01, 4);
    tm_params_thesis(&p);
    p.gamma = 1;
    map_one(&im, &p, b0);
    p.exposure = 1;
    map_one(&im, &p, b1);
    p.exposure = -1;
    map_one(&im, &p, bm);
    for (i = 0; i < 3 * 64; i++) {
        if (b0[i] < 127) {
            ck_assert_msg(abs(b1[i] - 2 * b0[i]) <= 2, "+1 stop: %d -> %d", b0[i], b1[i]);
            checked++;
        } else {
            ck_assert_int_ge(b1[i], 253);
        }
        ck_assert_msg(abs(2 * bm[i] - b0[i]) <= 2, "-1 stop: %d -> %d", b0[i], bm[i]);
    }
    ck_assert_int_gt(checked, 60);
    /* with the sRGB encoding too, decoded back to display-linear values */
    p.gamma = 2.2;
    p.srgb = 1;
    p.exposure = 0;
    map_one(&im, &p, s0);
    p.exposure = 1;
    map_one(&im, &p, s1);
    for (i = 0; i < 3 * 64; i++) {
        double l0 = pow((s0[i] / 255.0 + 0.055) / 1.055, 2.4),
               l1 = pow((s1[i] / 255.0 + 0.055) / 1.055, 2.4);
        if (s0[i] > 40 && l0 < 0.45)
            ck_assert_msg(fabs(l1 / l0 - 2) < 0.1, "srgb +1 stop: %d -> %d, ratio %g", s0[i],
                          s1[i], l1 / l0);
    }
    img_free(&im);
}
END_TEST

/* one curve for a sequence: the statistics of two frames of different
 * content together, so that one HDR value gives one byte in both (a
 * curve per frame gives two); the log-average and maximum are those of
 * all pixels of both, and a percentile below 100 ignores a firefly */
START_TEST(tm_sequence_curve)
{
    img_rgb a, b;
    tm_stats *st = tm_stats_new();
    tm_params p;
    unsigned char oa[3 * 64], ob[3 * 64];
    float lwa, lwmax;
    double lsum = 0;
    int x, n = 0, same_frame = 0; /* same_frame: bytes a curve per frame changes */
    grey_ramp(&a, 64, 0.01, 2);   /* 0.01 .. 1 */
    grey_ramp(&b, 64, 0.01, 4);   /* 0.01 .. 100: the first half is a's */
    tm_params_thesis(&p);
    p.per_frame = 0;
    ck_assert_int_eq(tm_stats_add(st, &a, NULL), 64);
    ck_assert_int_eq(tm_stats_add(st, &b, NULL), 64);
    tm_stats_adapt(st, 100, &lwa, &lwmax);
    for (x = 0; x < 64; x++) {
        lsum += log(a.px[3 * x + 1] * (0.212656 + 0.715158 + 0.072186) + 1e-4) +
                log(b.px[3 * x + 1] * (0.212656 + 0.715158 + 0.072186) + 1e-4);
        n += 2;
    }
    ck_assert_double_eq_tol(lwa, exp(lsum / n), 1e-5 * exp(lsum / n));
    ck_assert_double_eq_tol(lwmax, 100.0, 1e-3);
    ck_assert_int_eq(tm_map(&a, lwa, lwmax, &p, oa), 0);
    ck_assert_int_eq(tm_map(&b, lwa, lwmax, &p, ob), 0);
    /* a's pixel 2x is b's pixel x (the same float): one value, one byte */
    for (x = 0; x < 32; x++) {
        ck_assert_double_eq(a.px[3 * 2 * x], b.px[3 * x]);
        ck_assert_int_eq(oa[3 * 2 * x], ob[3 * x]);
    }
    /* ... which curves of their own give different bytes */
    map_one(&a, &p, oa);
    map_one(&b, &p, ob);
    for (x = 0; x < 32; x++)
        same_frame += oa[3 * 2 * x] != ob[3 * x];
    ck_assert_int_gt(same_frame, 16);
    /* percentiles: one firefly of 1e6 among 999 pixels of 1 */
    {
        img_rgb f;
        int i;
        ck_assert_int_eq(img_alloc(&f, 1000, 1), 0);
        for (i = 0; i < 3000; i++)
            f.px[i] = 1;
        f.px[3 * 500] = f.px[3 * 500 + 1] = f.px[3 * 500 + 2] = 1e6f;
        tm_stats_clear(st);
        tm_stats_add(st, &f, NULL);
        tm_stats_adapt(st, 100, &lwa, &lwmax);
        ck_assert_double_eq_tol(lwmax, 1e6, 1);
        tm_stats_adapt(st, 99.9, &lwa, &lwmax);
        ck_assert_double_eq_tol(lwmax, 1.0, 0.011); /* within a bin, 1/64 stop */
        img_free(&f);
    }
    tm_stats_free(st);
    img_free(&a);
    img_free(&b);
}
END_TEST

/* background exclusion: a frame's pixels that equal its R_BACKGROUND (as
 * the file rounds it) do not count, so the same geometry on a larger
 * background maps to the same bytes; with all pixels it does not; a frame
 * that is all background counts all its pixels */
START_TEST(tm_background_excluded)
{
    static const char *const ext[2] = {"hdr", "exr"};
    char dir[64], path[256];
    int f;
    for (f = 0; f < 2; f++) {
        img_rgb small, big;
        img_meta m;
        err_ctx e;
        tm_params p;
        unsigned char *js, *jb;
        int x, y, w, h, all;
        tmpdir(dir, sizeof dir);
        memset(&m, 0, sizeof m);
        /* 0.3 0.2 0.1: not a value RGBE or half holds exactly */
        img_meta_set(&m, "R_BACKGROUND", "%.9g %.9g %.9g", 0.3, 0.2, 0.1);
        synthetic(&small, 2); /* 97 x 61 of geometry */
        ck_assert_int_eq(img_alloc(&big, 200, 120), 0);
        for (y = 0; y < 120; y++)
            for (x = 0; x < 200; x++) {
                float *q = big.px + 3 * (y * 200 + x);
                if (x < 97 && y < 61)
                    memcpy(q, small.px + 3 * (y * 97 + x), 3 * sizeof *q);
                else
                    q[0] = 0.3f, q[1] = 0.2f, q[2] = 0.1f;
            }
        err_init(&e, NULL, NULL);
        snprintf(path, sizeof path, "%s/a_small.%s", dir, ext[f]);
        ck_assert_msg((f ? img_write_exr_meta(path, &small, &m, &e)
                         : img_write_hdr_meta(path, &small, &m, &e)) == 0,
                      "%s", e.msg);
        snprintf(path, sizeof path, "%s/b_big.%s", dir, ext[f]);
        ck_assert_msg((f ? img_write_exr_meta(path, &big, &m, &e)
                         : img_write_hdr_meta(path, &big, &m, &e)) == 0,
                      "%s", e.msg);
        for (all = 0; all < 2; all++) {
            int differ = 0;
            tm_params_thesis(&p);
            p.mode = TM_BUILTIN;
            p.all_pixels = all;
            ck_assert_msg(tm_dir(dir, &p, NULL, &e) == 2, "%s", e.msg);
            snprintf(path, sizeof path, "%s/a_small.jpg", dir);
            js = read_jpeg(path, &w, &h);
            snprintf(path, sizeof path, "%s/b_big.jpg", dir);
            jb = read_jpeg(path, &w, &h);
            ck_assert(js && jb);
            /* away from the corner where the JPEG blocks hold background */
            for (y = 0; y < 48; y++)
                for (x = 0; x < 88; x++) {
                    int c;
                    for (c = 0; c < 3; c++) {
                        int d = abs(js[3 * (y * 97 + x) + c] - jb[3 * (y * 200 + x) + c]);
                        if (!all)
                            ck_assert_msg(d <= 2, "%s (%d,%d): %d", ext[f], x, y, d);
                        differ += d > 4;
                    }
                }
            if (all)
                ck_assert_msg(differ > 1000, "%s: all pixels, %d differ", ext[f], differ);
            free(js);
            free(jb);
        }
        {
            /* an all-background frame counts all its pixels */
            tm_stats *st = tm_stats_new();
            img_rgb bg;
            float b3[3] = {0.3f, 0.2f, 0.1f};
            ck_assert_int_eq(img_alloc(&bg, 4, 4), 0);
            for (x = 0; x < 16; x++)
                memcpy(bg.px + 3 * x, b3, sizeof b3);
            ck_assert_int_eq(tm_stats_add(st, &bg, b3), 16);
            ck_assert_int_eq(tm_stats_add(st, &big, b3), 97 * 61);
            tm_stats_free(st);
            img_free(&bg);
        }
        img_free(&small);
        img_free(&big);
        rm_rf(dir);
    }
}
END_TEST

/* tm_dir with one curve for all frames: three frames of different content
 * sharing a flat patch map the patch to the same bytes; a curve per frame
 * does not */
START_TEST(tm_dir_sequence)
{
    char dir[64], path[256];
    int k, per, x, y;
    tmpdir(dir, sizeof dir);
    for (k = 0; k < 3; k++) {
        img_rgb im;
        err_ctx e;
        err_init(&e, NULL, NULL);
        synthetic(&im, k);
        for (y = 0; y < 32; y++) /* the shared patch: 32 x 32, aligned to JPEG blocks */
            for (x = 0; x < 32; x++) {
                float *q = im.px + 3 * (y * 97 + x);
                q[0] = 0.4f, q[1] = 0.3f, q[2] = 0.2f;
            }
        snprintf(path, sizeof path, "%s/frame_%04d.hdr", dir, k);
        ck_assert_msg(img_write_hdr(path, &im, &e) == 0, "%s", e.msg);
        img_free(&im);
    }
    for (per = 0; per < 2; per++) {
        tm_params p;
        err_ctx e;
        unsigned char *j[3];
        int w, h, differ = 0;
        err_init(&e, NULL, NULL);
        tm_params_thesis(&p);
        p.mode = TM_BUILTIN;
        p.per_frame = per;
        p.srgb = 1;
        ck_assert_msg(tm_dir(dir, &p, NULL, &e) == 3, "%s", e.msg);
        for (k = 0; k < 3; k++) {
            snprintf(path, sizeof path, "%s/frame_%04d.jpg", dir, k);
            j[k] = read_jpeg(path, &w, &h);
            ck_assert_ptr_nonnull(j[k]);
        }
        for (y = 4; y < 28; y++)
            for (x = 4; x < 28; x++)
                for (k = 1; k < 3; k++) {
                    int d = abs(j[k][3 * (y * 97 + x)] - j[0][3 * (y * 97 + x)]);
                    if (!per)
                        ck_assert_msg(d == 0, "frame %d (%d,%d): %d", k, x, y, d);
                    differ += d > 2;
                }
        if (per)
            ck_assert_int_gt(differ, 100);
        for (k = 0; k < 3; k++)
            free(j[k]);
    }
    rm_rf(dir);
}
END_TEST

/* pfstools cannot map a sequence, exclude the background, take a
 * percentile or encode by sRGB: asked to, it says so once and maps */
static void count_warning(void *user, const char *msg)
{
    int *n = user;
    (*n)++;
    ck_assert_ptr_nonnull(strstr(msg, "tone_curve sequence"));
    ck_assert_ptr_nonnull(strstr(msg, "output_encoding srgb"));
}

START_TEST(tm_pfstools_warns_once)
{
    char dir[64];
    tm_params p;
    err_ctx e;
    int warned = 0;
    if (!have_pfstools("tm_pfstools_warns_once"))
        return;
    tmpdir(dir, sizeof dir);
    make_frames(dir, 3);
    err_init(&e, count_warning, &warned);
    tm_params_thesis(&p);
    p.mode = TM_PFSTOOLS;
    p.per_frame = 0;
    p.srgb = 1;
    ck_assert_msg(tm_dir(dir, &p, NULL, &e) == 3, "%s", e.msg);
    ck_assert_int_eq(warned, 1);
    rm_rf(dir);
}
END_TEST

START_TEST(tm_dir_both_paths)
{
    char base[64], dir[256], path[512], list[1024];
    unsigned char *pfs[3];
    err_ctx e;
    int k, w = 0, h = 0, w2, h2, mx;
    double mean;
    if (!have_pfstools("tm_dir_both_paths"))
        return;
    tmpdir(base, sizeof base);
    /* spaces, quotes, a dollar, a percent sign (pfs' frame patterns) and
     * a leading dash: nothing is parsed by a shell or by pfstools */
    snprintf(dir, sizeof dir, "%s/-my 'frames' \"x\" $HOME %%d", base);
    ck_assert_int_eq(mkdir(dir, 0777), 0);
    make_frames(dir, 3);
    snprintf(path, sizeof path, "%s/notes.txt", dir);
    write_bytes(path, "x", 1);
    snprintf(path, sizeof path, "%s/.hidden.hdr", dir);
    write_bytes(path, "x", 1);

    err_init(&e, NULL, NULL);
    ck_assert_msg(tm_dir_thesis(dir, 2.2, TM_PFSTOOLS, NULL, &e) == 3, "%s", e.msg);
    listing(dir, list, sizeof list);
    ck_assert_str_eq(list, ".hidden.hdr frame_0001.hdr frame_0001.jpg frame_0002.hdr "
                           "frame_0002.jpg frame_0003.hdr frame_0003.jpg notes.txt");
    for (k = 0; k < 3; k++) {
        snprintf(path, sizeof path, "%s/frame_%04d.jpg", dir, k + 1);
        pfs[k] = read_jpeg(path, &w, &h);
        ck_assert_ptr_nonnull(pfs[k]);
        ck_assert_int_eq(w, 97);
        ck_assert_int_eq(h, 61);
    }
    err_init(&e, NULL, NULL);
    ck_assert_msg(tm_dir_thesis(dir, 2.2, TM_BUILTIN, NULL, &e) == 3, "%s", e.msg);
    for (k = 0; k < 3; k++) {
        unsigned char *builtin;
        snprintf(path, sizeof path, "%s/frame_%04d.jpg", dir, k + 1);
        builtin = read_jpeg(path, &w2, &h2);
        ck_assert_ptr_nonnull(builtin);
        ck_assert_int_eq(w2, 97);
        ck_assert_int_eq(h2, 61);
        diff8(pfs[k], builtin, (size_t)w * h * 3, &mean, &mx);
        ck_assert_msg(mean <= 0.1 && mx <= 4, "frame %d: JPEGs differ: mean %g max %d", k + 1,
                      mean, mx);
        free(pfs[k]);
        free(builtin);
    }
    err_init(&e, NULL, NULL);
    ck_assert_msg(tm_dir_thesis(dir, 2.2, TM_AUTO, NULL, &e) == 3, "%s", e.msg);
    listing(dir, list, sizeof list);
    ck_assert_str_eq(list, ".hidden.hdr frame_0001.hdr frame_0001.jpg frame_0002.hdr "
                           "frame_0002.jpg frame_0003.hdr frame_0003.jpg notes.txt");
    rm_rf(base);
}
END_TEST

START_TEST(tm_dir_errors)
{
    char dir[64], path[256];
    err_ctx e;
    char *old_path = getenv("PATH") ? strdup(getenv("PATH")) : NULL;
    unsigned char *d;
    size_t n;
    tmpdir(dir, sizeof dir);

    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tm_dir_thesis(dir, 2.2, TM_BUILTIN, NULL, &e), -1);
    ck_assert_msg(strstr(e.msg, dir) && strstr(e.msg, "empty directory"), "%s", e.msg);
    snprintf(path, sizeof path, "%s/a.txt", dir);
    write_bytes(path, "x", 1);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tm_dir_thesis(dir, 2.2, TM_AUTO, NULL, &e), -1);
    ck_assert_msg(strstr(e.msg, "no file ends in .hdr"), "%s", e.msg);
    snprintf(path, sizeof path, "%s/none", dir);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tm_dir_thesis(path, 2.2, TM_AUTO, NULL, &e), -1);
    ck_assert_msg(strstr(e.msg, "none: No such file"), "%s", e.msg);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tm_dir_thesis(dir, 2.2, 3, NULL, &e), -1);
    ck_assert_ptr_nonnull(strstr(e.msg, "unknown mode"));
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tm_dir_thesis(dir, -1, TM_BUILTIN, NULL, &e), -1);

    /* a damaged frame among good ones: one message naming it, either path */
    make_frames(dir, 2);
    snprintf(path, sizeof path, "%s/frame_0002.hdr", dir);
    d = ut_read(path, &n);
    write_bytes(path, d, n / 2);
    free(d);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tm_dir_thesis(dir, 2.2, TM_BUILTIN, NULL, &e), 1); /* frame 1 all the same */
    ck_assert_int_eq(e.failed, 1);
    ck_assert_msg(strncmp(e.msg, path, strlen(path)) == 0 && strstr(e.msg, "truncated"), "%s",
                  e.msg);
    {
        /* the damaged frame first: the frame after it is converted all the
         * same, in both the per-frame and the sequence pipelines */
        char first[256], jpg[256], swap[256];
        int seq;
        snprintf(swap, sizeof swap, "%s/swap", dir);
        snprintf(first, sizeof first, "%s/frame_0001.hdr", dir);
        snprintf(jpg, sizeof jpg, "%s/frame_0002.jpg", dir);
        rename(path, swap);
        rename(first, path);
        rename(swap, first);
        for (seq = 0; seq < 2; seq++) {
            tm_params p;
            remove(jpg);
            tm_params_thesis(&p);
            p.mode = TM_BUILTIN;
            p.per_frame = !seq;
            err_init(&e, NULL, NULL);
            ck_assert_int_eq(tm_dir(dir, &p, NULL, &e), 1);
            ck_assert_msg(e.failed && strncmp(e.msg, first, strlen(first)) == 0, "%s", e.msg);
            ck_assert_msg(access(jpg, F_OK) == 0, "frame 2 converted after the damaged frame 1");
        }
        rename(first, swap);
        rename(path, first);
        rename(swap, path);
    }
    if (tm_pfstools_available()) {
        err_init(&e, NULL, NULL);
        ck_assert_int_eq(tm_dir_thesis(dir, 2.2, TM_PFSTOOLS, NULL, &e), 1);
        ck_assert_msg(e.failed && strncmp(e.msg, path, strlen(path)) == 0, "%s", e.msg);
        /* tm_pfstools alone on a bad file: pfsinrgbe's own complaint */
        {
            unsigned char *rgb;
            int w, h;
            write_bytes(path, "not a picture\n", 14);
            err_init(&e, NULL, NULL);
            ck_assert_int_eq(tm_pfstools(path, 2.2, 0.85, 0, &rgb, &w, &h, &e), -1);
            ck_assert_msg(strstr(e.msg, "pfsinrgbe failed") != NULL, "%s", e.msg);
            ck_assert_ptr_null(rgb);
        }
    }
    /* no pfstools on PATH: forced pfstools fails, auto falls back */
    remove(path);
    setenv("PATH", "/nonexistent", 1);
    ck_assert_int_eq(tm_pfstools_available(), 0);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tm_dir_thesis(dir, 2.2, TM_PFSTOOLS, NULL, &e), -1);
    ck_assert_msg(strstr(e.msg, "not found on PATH") != NULL, "%s", e.msg);
    err_init(&e, NULL, NULL);
    ck_assert_msg(tm_dir_thesis(dir, 2.2, TM_AUTO, NULL, &e) == 1, "%s", e.msg);
    if (old_path)
        setenv("PATH", old_path, 1);
    else
        unsetenv("PATH");
    free(old_path);
    rm_rf(dir);
}
END_TEST

START_TEST(contact_sheet)
{
    /* thumbnails are area averages placed row by row with gaps between;
     * tm_dir writes the sheet of all frames */
    ldr_sheet sh;
    err_ctx e;
    unsigned char src[8 * 4 * 3], big[160 * 80 * 3], *jpg;
    char base[64], path[512];
    int i, x, y, c, w, h;
    rng r = {7};
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(ldr_sheet_init(&sh, 3, 8, 4, 4, 2, &e), 0);
    ck_assert_int_eq(sh.tw, 4);
    ck_assert_int_eq(sh.th, 2);
    ck_assert_int_eq(sh.cols, 2);
    ck_assert_int_eq(sh.rows, 2);
    ck_assert_int_eq(sh.w, 2 * 4 + 3 * LDR_SHEET_GAP);
    ck_assert_int_eq(sh.h, 2 * 2 + 3 * LDR_SHEET_GAP);
    for (i = 0; i < 3; i++) {
        for (y = 0; y < 4; y++)
            for (x = 0; x < 8; x++)
                for (c = 0; c < 3; c++) /* left half dark, right half bright */
                    src[(y * 8 + x) * 3 + c] = (unsigned char)(x < 4 ? 10 * (i + 1) + c
                                                                     : 250 - c);
        ldr_sheet_put(&sh, i, src, 8, 4, -1);
    }
    for (i = 0; i < 4; i++)
        for (y = 0; y < 2; y++)
            for (x = 0; x < 4; x++) {
                int X = LDR_SHEET_GAP + (i % 2) * (4 + LDR_SHEET_GAP) + x;
                int Y = LDR_SHEET_GAP + (i / 2) * (2 + LDR_SHEET_GAP) + y;
                const unsigned char *p = sh.rgb + ((size_t)Y * sh.w + X) * 3;
                for (c = 0; c < 3; c++)
                    ck_assert_int_eq(p[c], i == 3 ? 24 : x < 2 ? 10 * (i + 1) + c : 250 - c);
            }
    ck_assert_int_eq(sh.rgb[0], 24); /* a gap */
    /* 160 x 80 into 40 x 20: each thumbnail pixel is its 4 x 4 block's mean */
    for (i = 0; i < (int)sizeof big; i++)
        big[i] = (unsigned char)(rnd(&r) * 256);
    ldr_sheet_put(&sh, 0, big, 160, 80, -1); /* resampled to the 4 x 2 cell: 40 x 40 blocks */
    for (y = 0; y < 2; y++)
        for (x = 0; x < 4; x++)
            for (c = 0; c < 3; c++) {
                unsigned long sum = 0;
                int u, v;
                for (v = 0; v < 40; v++)
                    for (u = 0; u < 40; u++)
                        sum += big[((y * 40 + v) * 160 + x * 40 + u) * 3 + c];
                ck_assert_int_eq(
                    sh.rgb[((size_t)(LDR_SHEET_GAP + y) * sh.w + LDR_SHEET_GAP + x) * 3 + c],
                    (sum + 800) / 1600);
            }
    ldr_sheet_free(&sh);
    ck_assert_int_eq(ldr_sheet_init(&sh, 0, 8, 4, 4, 2, &e), -1);
    ck_assert_int_eq(ldr_sheet_init(&sh, 2, 0, 4, 4, 2, &e), -1);
    ck_assert_ptr_null(sh.rgb);
    /* through tm_dir: three 97 x 61 frames side by side */
    tmpdir(base, sizeof base);
    make_frames(base, 3);
    snprintf(path, sizeof path, "%s/sheet.jpg", base);
    err_init(&e, NULL, NULL);
    ck_assert_msg(tm_dir_thesis(base, 2.2, TM_BUILTIN, path, &e) == 3, "%s", e.msg);
    jpg = read_jpeg(path, &w, &h);
    ck_assert_ptr_nonnull(jpg);
    ck_assert_int_eq(w, 3 * 97 + 4 * LDR_SHEET_GAP);
    ck_assert_int_eq(h, 61 + 2 * LDR_SHEET_GAP);
    free(jpg);
    rm_rf(base);
}
END_TEST

/* the thumbnail i of sh as a w x h copy */
static void thumb_of(const ldr_sheet *sh, int i, unsigned char *out)
{
    int x0 = LDR_SHEET_GAP + (i % sh->cols) * (sh->tw + LDR_SHEET_GAP);
    int y0 = LDR_SHEET_GAP + (i / sh->cols) * (sh->th + LDR_SHEET_GAP), y;
    for (y = 0; y < sh->th; y++)
        memcpy(out + (size_t)y * sh->tw * 3, sh->rgb + ((size_t)(y0 + y) * sh->w + x0) * 3,
               (size_t)sh->tw * 3);
}

START_TEST(sheet_labels)
{
    /* frame numbers drawn into a thumbnail's top-left corner: white digits
     * on a dark box, readable on white and black frames, each digit its
     * own shape, nothing outside the box touched, clipped to small
     * thumbnails; none for a negative label */
    static const int sizes[][2] = {{40, 30}, {160, 120}};
    ldr_sheet sh;
    err_ctx e;
    unsigned char *src, *plain, *lab, bits[10][24 * 18];
    int k, i, d, x, y, bw, bh, lit, dark;
    err_init(&e, NULL, NULL);
    for (k = 0; k < 2; k++) {
        int w = sizes[k][0], h = sizes[k][1], bg;
        size_t n = (size_t)w * h * 3;
        src = malloc(n);
        plain = malloc(n);
        lab = malloc(n);
        ck_assert(src && plain && lab);
        ck_assert_int_eq(ldr_sheet_init(&sh, 2, w, h, w, 2, &e), 0);
        ck_assert_int_eq(ldr_sheet_label_size(&sh, -1, &bw, &bh), 0);
        ck_assert_int_eq(bw, 0);
        ck_assert_int_eq(bh, 0);
        ck_assert_int_eq(ldr_sheet_label_size(&sh, 7, &bw, &bh), 1);
        ck_assert_int_gt(bw, 0);
        ck_assert_int_gt(bh, 0);
        ck_assert_int_lt(bw, w / 2);
        ck_assert_int_lt(bh, h / 2);
        ck_assert_int_eq(ldr_sheet_label_size(&sh, 1234, &x, &y), 1);
        ck_assert_int_gt(x, bw);
        ck_assert_int_eq(y, bh);     /* more digits, a wider box */
        for (bg = 0; bg < 3; bg++) { /* black, mid grey, white frames */
            memset(src, bg * 127 + (bg == 2), n);
            ldr_sheet_put(&sh, 0, src, w, h, -1);
            ldr_sheet_put(&sh, 1, src, w, h, 1234);
            thumb_of(&sh, 0, plain);
            thumb_of(&sh, 1, lab);
            ldr_sheet_label_size(&sh, 1234, &bw, &bh);
            lit = dark = 0;
            for (y = 0; y < h; y++)
                for (x = 0; x < w; x++) {
                    const unsigned char *a = plain + ((size_t)y * w + x) * 3;
                    const unsigned char *b = lab + ((size_t)y * w + x) * 3;
                    if (x >= bw || y >= bh) {
                        ck_assert_msg(!memcmp(a, b, 3), "(%d, %d) outside the label changed", x,
                                      y);
                        continue;
                    }
                    ck_assert_int_eq(b[0], b[1]);
                    ck_assert_int_eq(b[1], b[2]);
                    ck_assert(b[0] == LDR_SHEET_INK || b[0] == LDR_SHEET_BOX);
                    lit += b[0] == LDR_SHEET_INK;
                    dark += b[0] == LDR_SHEET_BOX;
                }
            /* ink and box both there, whatever the frame, and far apart */
            ck_assert_int_gt(lit, 4 * 4);
            ck_assert_int_gt(dark, lit);
            ck_assert_int_ge(LDR_SHEET_INK - LDR_SHEET_BOX, 200);
        }
        /* each digit a shape of its own */
        ldr_sheet_label_size(&sh, 0, &bw, &bh);
        ck_assert_int_le(bw * bh, (int)sizeof bits[0]);
        for (d = 0; d < 10; d++) {
            ldr_sheet_put(&sh, 1, src, w, h, d);
            thumb_of(&sh, 1, lab);
            for (y = 0; y < bh; y++)
                for (x = 0; x < bw; x++)
                    bits[d][y * bw + x] = lab[((size_t)y * w + x) * 3] == LDR_SHEET_INK;
            for (i = 0; i < d; i++)
                ck_assert_msg(memcmp(bits[i], bits[d], (size_t)(bw * bh)),
                              "digits %d and %d look "
                              "the same",
                              i, d);
        }
        ldr_sheet_free(&sh);
        free(src);
        free(plain);
        free(lab);
    }
    /* a thumbnail smaller than the label: clipped (ASan checks the bounds) */
    {
        unsigned char tiny[3 * 2 * 3];
        memset(tiny, 128, sizeof tiny);
        ck_assert_int_eq(ldr_sheet_init(&sh, 3, 3, 2, 3, 3, &e), 0);
        for (i = 0; i < 3; i++)
            ldr_sheet_put(&sh, i, tiny, 3, 2, 123456789);
        ck_assert_int_eq(sh.rgb[0], 24); /* the gap stays */
        ldr_sheet_free(&sh);
    }
    /* the frame number of a file name */
    ck_assert_int_eq(ldr_sheet_frame_number("frame_0042.hdr"), 42);
    ck_assert_int_eq(ldr_sheet_frame_number("dir/frame_0003.exr"), 3);
    ck_assert_int_eq(ldr_sheet_frame_number("frame_12345.hdr"), 12345);
    ck_assert_int_eq(ldr_sheet_frame_number("a.hdr"), -1);
    ck_assert_int_eq(ldr_sheet_frame_number("frame_x.hdr"), -1);
    ck_assert_int_eq(ldr_sheet_frame_number("frame_-001.hdr"), -1);
    ck_assert_int_eq(ldr_sheet_frame_number("frame_0001"), -1);
}
END_TEST

Suite *suite_img(void)
{
    Suite *s = suite_create("img");
    TCase *r = tcase_create("rgbe");
    TCase *t = tcase_create("tonemap");
    tcase_set_timeout(r, 120);
    tcase_set_timeout(t, 120);
    tcase_add_test(r, roundtrip_rle_widths);
    tcase_add_test(r, roundtrip_flat_widths);
    tcase_add_test(r, file_layout);
    tcase_add_test(r, hand_made_files);
    tcase_add_test(r, damaged_files_fail_cleanly);
    tcase_add_test(r, truncations_and_flips);
    tcase_add_test(r, hdr_lines_checked_before_allocating);
    tcase_add_test(r, pfsinrgbe_reads_our_files);
    tcase_add_test(r, metadata_roundtrip);
    tcase_add_test(r, check_finite);
    tcase_add_test(r, atomic_writes);
    tcase_add_test(r, jpeg_reads_back);
    tcase_add_test(r, jpeg_hold_keeps_still_blocks);
    tcase_add_test(t, drago03_matches_pfstmo);
    tcase_add_test(t, tm_paths_agree_on_hdr);
    tcase_add_test(t, tm_drago03_arguments);
    tcase_add_test(t, tm_dir_both_paths);
    tcase_add_test(t, tm_dir_errors);
    tcase_add_test(t, tm_srgb_and_gamma_output);
    tcase_add_test(t, tm_exposure_doubles_display_values);
    tcase_add_test(t, tm_sequence_curve);
    tcase_add_test(t, tm_background_excluded);
    tcase_add_test(t, tm_dir_sequence);
    tcase_add_test(t, tm_pfstools_warns_once);
    tcase_add_test(t, contact_sheet);
    tcase_add_test(t, sheet_labels);
    tcase_add_test(t, exr_roundtrip);
    tcase_add_test(t, exr_damaged_files_fail_cleanly);
    tcase_add_test(t, exr_claims_checked_before_allocating);
    suite_add_tcase(s, r);
    suite_add_tcase(s, t);
    return s;
}
