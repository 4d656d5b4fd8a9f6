/* tm_dir: ./r -t DIR, a folder of frames tone-mapped to JPEG with one
 * curve and a contact sheet (tm.h). */
#include "tm.h"

#include "arr.h"

#include "ldr.h"

#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* a frame's format by its extension (img.h's table); a name of none is
 * read as the first format's, RGBE */
static const img_format *frame_format(const char *path)
{
    const img_format *f = img_format_of(path);
    return f ? f : &img_formats[0];
}

/* ------------------------------------------------------------------ */
/* a directory of frames */

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static void free_names(char **v, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        free(v[i]);
    free(v);
}

static int list_hdr(const char *dir, char ***names, size_t *count, err_ctx *e)
{
    DIR *d = opendir(dir);
    struct dirent *de;
    char **v = NULL;
    size_t n = 0, cap = 0, entries = 0;
    *names = NULL;
    *count = 0;
    if (!d)
        return err_set(e, "%s: %s", dir, strerror(errno));
    while ((de = readdir(d)) != NULL) {
        size_t l = strlen(de->d_name);
        char *path;
        struct stat st;
        if (!strcmp(de->d_name, ".") || !strcmp(de->d_name, ".."))
            continue;
        entries++;
        /* hidden names include the writers' temporaries; parts of frames
         * rendered with --rows wait for ./r --join */
        if (de->d_name[0] == '.' || !img_format_of(de->d_name) || strstr(de->d_name, ".rows_"))
            continue;
        path = malloc(strlen(dir) + l + 2);
        if (!path)
            break;
        sprintf(path, "%s/%s", dir, de->d_name);
        if (stat(path, &st) != 0 || !S_ISREG(st.st_mode)) {
            free(path);
            continue;
        }
        free(path);
        {
            char **nv = arr_grow(v, n + 1, &cap, sizeof *v, 64);
            if (!nv)
                break;
            v = nv;
        }
        v[n] = malloc(l + 1);
        if (!v[n])
            break;
        memcpy(v[n++], de->d_name, l + 1);
    }
    closedir(d);
    if (de) { /* left the loop early */
        free_names(v, n);
        return err_set(e, "%s: out of memory", dir);
    }
    if (n == 0) { /* said once (it said "no file ends in .hdr or .exr: no .hdr or .exr frames") */
        free(v);
        char list[64];
        img_format_list(list, sizeof list);
        if (!entries)
            return err_set(e,
                           "%s: empty directory, no frames to tone-map (./r -o %s scene.3ds "
                           "renders them there)",
                           dir, dir);
        return err_set(e, "%s: no file ends in %s (%zu other entr%s), so no frames to tone-map",
                       dir, list, entries, entries == 1 ? "y" : "ies");
    }
    qsort(v, n, sizeof *v, cmp_str);
    {
        /* a frame written in several formats is tone-mapped once, from the
         * name that sorts first (.exr before .hdr): names equal but for
         * their extension (every one a format's) follow one another */
        size_t i, k = 0;
        for (i = 0; i < n; i++) {
            size_t stem = (size_t)(strrchr(v[i], '.') - v[i]);
            if (k && strlen(v[k - 1]) > stem && v[k - 1][stem] == '.' &&
                !strncmp(v[k - 1], v[i], stem) && !strchr(v[k - 1] + stem + 1, '.')) {
                free(v[i]);
                continue;
            }
            v[k++] = v[i];
        }
        n = k;
    }
    *names = v;
    *count = n;
    return 0;
}

int tm_first_frame(const char *dir, char *path, size_t n, err_ctx *e)
{
    char **names;
    size_t count;
    if (list_hdr(dir, &names, &count, e) != 0)
        return -1;
    snprintf(path, n, "%s/%s", dir, names[0]);
    free_names(names, count);
    return 0;
}

static int read_frame(const char *path, img_rgb *im, err_ctx *e)
{
    /* the values pfsinrgbe reads, so that both paths see one image */
    return frame_format(path)->read_pfs(path, im, e);
}

/* the last background rounded, so that a sequence rounds it once */
typedef struct {
    char text[200];
    const img_format *fmt;
    int valid;
    float v[3];
} bg_cache;

/* The frame's background (R_BACKGROUND, black without it) as its file
 * rounds it: written as a 1 x 1 frame of the same format beside the
 * frames (a hidden temporary, removed again) and read back as the frame
 * itself is read, so that it equals the background pixels to the bit. */
static int frame_background(const char *dir, const char *path, bg_cache *c, float bg[3],
                            err_ctx *e)
{
    img_meta m;
    const char *t;
    double d[3];
    const img_format *fmt = frame_format(path);
    int rc;
    char *tmp;
    img_rgb one, back;
    bg[0] = bg[1] = bg[2] = 0;
    if (img_read_meta(path, &m, e) != 0)
        return -1;
    t = img_meta_get(&m, "R_BACKGROUND");
    if (!t || sscanf(t, "%lf %lf %lf", &d[0], &d[1], &d[2]) != 3 ||
        (d[0] == 0 && d[1] == 0 && d[2] == 0))
        return 0; /* black, which every format stores as it is */
    if (c->valid && c->fmt == fmt && !strcmp(c->text, t)) {
        memcpy(bg, c->v, sizeof c->v);
        return 0;
    }
    tmp = malloc(strlen(dir) + 64);
    if (!tmp || img_alloc(&one, 1, 1) != 0) {
        free(tmp);
        return err_set(e, "%s: out of memory", dir);
    }
    sprintf(tmp, "%s/.r_background.%ld.%s", dir, (long)getpid(), fmt->ext);
    one.px[0] = (float)d[0];
    one.px[1] = (float)d[1];
    one.px[2] = (float)d[2];
    rc = fmt->write(tmp, &one, NULL, e);
    if (rc == 0)
        rc = read_frame(tmp, &back, e);
    unlink(tmp);
    free(tmp);
    img_free(&one);
    if (rc != 0)
        return -1;
    memcpy(bg, back.px, 3 * sizeof *bg);
    img_free(&back);
    snprintf(c->text, sizeof c->text, "%s", t);
    c->fmt = fmt;
    c->valid = 1;
    memcpy(c->v, bg, sizeof c->v);
    return 0;
}

/* adds frame `path` (already read into im) to st, without its background
 * unless all_pixels */
static int frame_stats(const char *dir, const char *path, const img_rgb *im, const tm_params *p,
                       bg_cache *c, tm_stats *st, err_ctx *e)
{
    float bg[3];
    if (!p->all_pixels && frame_background(dir, path, c, bg, e) != 0)
        return -1;
    tm_stats_add(st, im, p->all_pixels ? NULL : bg);
    return 0;
}

/* the white level of a frame for the linear operator: its R_WHITE, else
 * the TM_WHITE_PERCENTILE percentile of the luminance p's statistics
 * count (the geometry's, by default); 0 when the frame is black.  With
 * lit not NULL, *lit is 0 where the meter's reading came from the sky
 * alone (R_WHITE_LIGHTS under TM_LIT_SHARE of R_WHITE), else 1. */
static int frame_white(const char *dir, const char *path, const img_rgb *im, const tm_params *p,
                       bg_cache *c, double *white, int *lit, err_ctx *e)
{
    img_meta m;
    const char *t;
    float lwa, lwmax;
    tm_stats *st;
    double wl;
    *white = 0;
    if (lit)
        *lit = 1;
    if (img_read_meta(path, &m, e) != 0)
        return -1;
    t = img_meta_get(&m, "R_WHITE");
    if (t && sscanf(t, "%lf", white) == 1 && *white > 0 && isfinite(*white)) {
        t = img_meta_get(&m, "R_WHITE_LIGHTS");
        if (lit && t && sscanf(t, "%lf", &wl) == 1 && !(wl >= TM_LIT_SHARE * *white))
            *lit = 0;
        return 0;
    }
    *white = 0;
    st = tm_stats_new();
    if (!st)
        return err_set(e, "%s: out of memory", path);
    if (frame_stats(dir, path, im, p, c, st, e) != 0) {
        tm_stats_free(st);
        return -1;
    }
    tm_stats_adapt(st, TM_WHITE_PERCENTILE, &lwa, &lwmax);
    tm_stats_free(st);
    *white = lwmax;
    return 0;
}

/* what pfstools cannot do, in one warning */
static void warn_pfstools(const char *dir, const tm_params *p, err_ctx *e)
{
    char list[256] = "";
    if (!p->per_frame)
        strcat(list, ", tone_curve sequence");
    if (!p->all_pixels)
        strcat(list, ", tone_adaptation geometry");
    if (p->percentile < 100)
        strcat(list, ", tone_max_percentile below 100");
    if (p->srgb)
        strcat(list, ", output_encoding srgb");
    if (*list)
        err_warn(e,
                 "%s: pfstools maps each frame alone, from all its pixels, with a plain "
                 "gamma: %s not honoured (tone_mapper builtin honours them)",
                 dir, list + 2);
}

static char *frame_name(const char *dir, const char *name, const char *ext)
{
    size_t l = strlen(name);
    char *out = malloc(strlen(dir) + l + 2);
    if (out)
        sprintf(out, "%s/%.*s%s", dir, (int)(ext ? l - 4 : l), name, ext ? ext : "");
    return out;
}

/* a frame that failed: the first failure's message is e's (fe was e);
 * a later one's (in fe, a spare context) a warning; returns 1 */
static int frame_failed(err_ctx *e, const err_ctx *fe)
{
    if (fe != e)
        err_warn(e, "%s", fe->msg);
    return 1;
}

/* tm_dir's parameters in range, and pfstools there when asked for; 0,
 * or -1 with e set */
static int check_params(const char *dir, const tm_params *p, err_ctx *e)
{
    if (p->mode != TM_AUTO && p->mode != TM_BUILTIN && p->mode != TM_PFSTOOLS)
        return err_set(e, "%s: tone mapping: unknown mode %d (0 auto, 1 built-in, 2 pfstools)",
                       dir, p->mode);
    if (!(p->gamma > 0) || !isfinite(p->gamma))
        return err_set(e, "%s: tone mapping: gamma %g must be positive", dir, p->gamma);
    if (!(p->bias > 0) || p->bias > 1 || !isfinite(p->exposure) || !(p->percentile > 0) ||
        p->percentile > 100)
        return err_set(e, "%s: tone mapping: bias %g, exposure %g or percentile %g out of range",
                       dir, p->bias, p->exposure, p->percentile);
    if (p->linear && p->mode == TM_PFSTOOLS)
        return err_set(e,
                       "%s: tone mapping: pfstools maps with Drago's operator only (set "
                       "tone_operator drago03, or tone_mapper builtin)",
                       dir);
    if (p->mode == TM_PFSTOOLS && !tm_pfstools_available())
        return err_set(e,
                       "%s: tone mapping: pfstools requested but not found on PATH (needs "
                       "pfsinrgbe, pfstmo_drago03, pfsgamma, pfsoutppm)",
                       dir);
    return 0;
}

/* frame im (file in) to 8 bits by the built-in operators into *rgb8
 * (malloc'd): with a curve per frame its statistics (or white) first,
 * else the sequence's *white or *lwa, *lwmax; 0, or -1 with fe set */
static int map_builtin(const char *dir, const char *in, const img_rgb *im, const tm_params *p,
                       bg_cache *bgc, tm_stats *st, double *white, float *lwa, float *lwmax,
                       unsigned char **rgb8, err_ctx *fe)
{
    int rc = 0;
    if (p->per_frame && p->linear) {
        rc = frame_white(dir, in, im, p, bgc, white, NULL, fe);
    } else if (p->per_frame) {
        tm_stats_clear(st);
        rc = frame_stats(dir, in, im, p, bgc, st, fe);
        tm_stats_adapt(st, p->percentile, lwa, lwmax);
    }
    if (rc == 0) {
        *rgb8 = malloc((size_t)im->w * (size_t)im->h * 3);
        if (*rgb8 && p->linear && !(*white > 0))
            memset(*rgb8, 0, (size_t)im->w * (size_t)im->h * 3); /* all black */
        else if (!*rgb8 || (p->linear ? tm_map_linear(im, *white, p, *rgb8)
                                      : tm_map(im, *lwa, *lwmax, p, *rgb8)) != 0)
            rc = err_set(fe, "%s: tone mapping: out of memory", in);
    }
    return rc;
}

/* the first pass of one curve for the sequence: every frame's statistics
 * into st, or (the linear operator) frame i's white into whites[i] (0:
 * none) and whether its meter saw the lights into lit[i]; the frames that
 * failed marked in bad and said in e (the first; the others counted); 1
 * when one failed */
static int sequence_stats(const char *dir, char **names, size_t n, const tm_params *p,
                          bg_cache *bgc, tm_stats *st, double *whites, char *lit, char *bad,
                          err_ctx *e)
{
    size_t i;
    int failed = 0, flag = 1;
    err_ctx spare;
    for (i = 0; i < n; i++) {
        char *in = frame_name(dir, names[i], NULL);
        img_rgb im;
        err_ctx *fe = failed ? &spare : e;
        if (!in) {
            failed = err_set(e, "%s: out of memory", dir);
            break;
        }
        err_init(&spare, NULL, NULL);
        memset(&im, 0, sizeof im);
        whites[i] = 0;
        lit[i] = 0;
        if (read_frame(in, &im, fe) != 0 ||
            (p->linear ? frame_white(dir, in, &im, p, bgc, &whites[i], &flag, fe)
                       : frame_stats(dir, in, &im, p, bgc, st, fe)) != 0)
            failed = bad[i] = frame_failed(e, fe);
        else
            lit[i] = (char)flag;
        img_free(&im);
        free(in);
    }
    return failed;
}

/* The sequence's white level at each of its n frames (the linear
 * operator, one curve), into out[i]: from the frames whose meter saw the
 * lights (a frame lit by the sky alone, TargetCameraAnim's frames 78-300,
 * would expose the whole sequence for its sky: its objects burnt white),
 * or all where none did.  Where those agree within TM_WHITE_AGREE (the
 * usual case), their median for every frame: one exposure.  Where they
 * differ by more, the exposure follows them slowly, as video tone mapping
 * keeps temporal coherency (Boitard et al. 2012): a Gaussian average of
 * log white over TM_ADAPT_FRAMES frames around each frame, so it moves
 * over about a second instead of jumping.  0 where no frame has a white. */
static void sequence_whites(const double *whites, const char *lit, size_t n, double *out,
                            double *tmp)
{
    size_t i, j, m = 0;
    int any_lit = 0;
    double lo = HUGE_VAL, hi = 0, med;
    for (i = 0; i < n; i++)
        any_lit |= whites[i] > 0 && lit[i];
    for (i = 0; i < n; i++)
        if (whites[i] > 0 && (lit[i] || !any_lit)) {
            tmp[m++] = whites[i];
            lo = fmin(lo, whites[i]);
            hi = fmax(hi, whites[i]);
        }
    for (i = 0; i < n; i++)
        out[i] = 0;
    if (!m)
        return;
    qsort(tmp, m, sizeof *tmp, arr_cmp_double);
    med = m % 2 ? tmp[m / 2] : 0.5 * (tmp[m / 2 - 1] + tmp[m / 2]);
    for (i = 0; i < n; i++) {
        double sw = 0, sl = 0;
        out[i] = med;
        if (hi <= TM_WHITE_AGREE * lo)
            continue;
        for (j = 0; j < n; j++)
            if (whites[j] > 0 && (lit[j] || !any_lit)) {
                double d = ((double)j - (double)i) / TM_ADAPT_FRAMES,
                       g = exp(-0.5 * d * d) + 1e-300;
                sw += g;
                sl += g * log(whites[j]);
            }
        out[i] = exp(sl / sw);
    }
}

int tm_dir(const char *dir, const tm_params *p, const char *sheet, err_ctx *e)
{
    char **names;
    size_t n, i, step;
    int use_pfs, done = 0, failed = 0;
    char *bad; /* frames that failed: skipped in the second pass */
    err_ctx spare;
    ldr_sheet sh;
    tm_stats *st;
    bg_cache bgc;
    float lwa = 1, lwmax = 0;
    double *whites, *seq = NULL, white = 0;
    char *lit = NULL;
    ldr_jpeg_hold *hold = NULL;
    memset(&sh, 0, sizeof sh);
    memset(&bgc, 0, sizeof bgc);
    if (check_params(dir, p, e))
        return -1;
    use_pfs = !p->linear &&
              (p->mode == TM_PFSTOOLS || (p->mode == TM_AUTO && tm_pfstools_available()));
    if (list_hdr(dir, &names, &n, e) != 0)
        return -1;
    step = (size_t)ldr_sheet_step((long)n, p->sheet_every);
    st = tm_stats_new();
    if (!st) {
        free_names(names, n);
        return err_set(e, "%s: out of memory", dir);
    }
    if (use_pfs)
        warn_pfstools(dir, p, e);
    whites = malloc(sizeof *whites * (n + 1));
    seq = malloc(sizeof *seq * 2 * (n + 1));
    lit = calloc(n + 1, 1);
    bad = calloc(n + 1, 1);
    if (p->jpeg_hold > 0)
        hold = ldr_jpeg_hold_new(p->jpeg_hold);
    if (!whites || !seq || !lit || !bad || (p->jpeg_hold > 0 && !hold)) {
        ldr_jpeg_hold_free(hold);
        free(whites);
        free(seq);
        free(lit);
        free(bad);
        tm_stats_free(st);
        free_names(names, n);
        return err_set(e, "%s: out of memory", dir);
    }
    /* one curve for the sequence: a first pass for the statistics (the
     * linear operator: every frame's white, then their median) */
    if (!use_pfs && !p->per_frame)
        failed = sequence_stats(dir, names, n, p, &bgc, st, whites, lit, bad, e);
    if (!use_pfs && !p->per_frame && !p->linear)
        tm_stats_adapt(st, p->percentile, &lwa, &lwmax);
    if (p->linear && !p->per_frame)
        sequence_whites(whites, lit, n, seq, seq + n + 1);
    for (i = 0; i < n; i++) {
        char *in, *out;
        img_rgb im;
        unsigned char *rgb8 = NULL;
        int w = 0, h = 0, rc = -1;
        err_ctx *fe = failed ? &spare : e;
        if (bad[i])
            continue; /* said in the first pass */
        in = frame_name(dir, names[i], NULL);
        out = frame_name(dir, names[i], ".jpg");
        if (!in || !out) {
            free(in);
            free(out);
            failed = err_set(e, "%s: out of memory", dir);
            break;
        }
        err_init(&spare, NULL, NULL);
        if (read_frame(in, &im, fe) == 0) {
            if (use_pfs) {
                rc = tm_pfstools(in, p->gamma, p->bias, p->exposure, &rgb8, &w, &h, fe);
                if (rc == 0 && (w != im.w || h != im.h))
                    rc = err_set(fe, "%s: tone mapping: pfstools gave %d x %d, not %d x %d", in,
                                 w, h, im.w, im.h);
            } else {
                if (p->linear && !p->per_frame)
                    white = seq[i];
                rc = map_builtin(dir, in, &im, p, &bgc, st, &white, &lwa, &lwmax, &rgb8, fe);
                w = im.w;
                h = im.h;
            }
            if (rc == 0)
                rc = ldr_write_jpeg_held(out, rgb8, w, h, TM_JPEG_QUALITY, hold, fe);
            /* the sheet takes the first frame's shape; others are resampled to it */
            if (rc == 0 && sheet && !sh.rgb)
                rc = ldr_sheet_init(&sh, (int)((n + step - 1) / step), w, h, TM_SHEET_WIDTH,
                                    TM_SHEET_COLUMNS, fe);
            if (rc == 0 && sheet && i % step == 0)
                ldr_sheet_put(&sh, (int)(i / step), rgb8, w, h, ldr_sheet_frame_number(names[i]));
            img_free(&im);
        }
        free(rgb8);
        free(in);
        free(out);
        if (rc != 0) {
            /* a damaged frame: the others are mapped all the same */
            failed = frame_failed(e, fe);
            continue;
        }
        done++;
    }
    ldr_jpeg_hold_free(hold);
    tm_stats_free(st);
    free(whites);
    free(seq);
    free(lit);
    free(bad);
    free_names(names, n);
    if (sh.rgb && sheet && ldr_write_jpeg(sheet, sh.rgb, sh.w, sh.h, TM_JPEG_QUALITY, e))
        failed = 1;
    ldr_sheet_free(&sh);
    return done;
}
