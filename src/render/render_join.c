/* ./r --join DIR: the parts of frames rendered with --rows A:B (on
 * several machines, say) joined into whole frames.  Each part holds exactly
 * its rows of the full frame (render.h), so the joined frame is the same
 * bits as one rendered whole. */
#include "render.h"

#include "arr.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef struct {
    int frame, a, b, h;
    int fmt; /* its format: a row of img_formats */
    char name[256];
} part;

static int cmp_part(const void *pa, const void *pb)
{
    const part *x = pa, *y = pb;
    if (x->frame != y->frame)
        return x->frame < y->frame ? -1 : 1;
    if (x->fmt != y->fmt)
        return x->fmt - y->fmt;
    return x->a < y->a ? -1 : x->a > y->a;
}

/* a decimal number at *s (a '-' first when sign_ok), *s moved past it:
 * 0, 1 when it is out of int's range, -1 when there is none */
static int number(const char **s, int sign_ok, int *out)
{
    const char *p = *s;
    char *end;
    long long v;
    if (!(isdigit((unsigned char)p[0]) ||
          (sign_ok && p[0] == '-' && isdigit((unsigned char)p[1]))))
        return -1;
    errno = 0;
    v = strtoll(p, &end, 10);
    *s = end;
    if (errno == ERANGE || v < INT_MIN || v > INT_MAX)
        return 1;
    *out = (int)v;
    return 0;
}

/* the literal `lit` at *s, *s moved past it */
static int literal(const char **s, const char *lit)
{
    size_t n = strlen(lit);
    if (strncmp(*s, lit, n))
        return 0;
    *s += n;
    return 1;
}

/* "frame_0003.rows_0-127_of_512.hdr" (the frame may be negative:
 * frame_-0003) -> its numbers: 1; 0 when not a part; -1 for a part's name
 * whose numbers do not fit an int (not a part this renderer wrote: never
 * joined under another number, never removed) */
static int parse_part(const char *name, part *p)
{
    const char *s = name;
    int r[4], i, big = 0, rc;
    int *slot[4];
    const img_format *f;
    static const char *const before[4] = {"frame_", ".rows_", "-", "_of_"};
    slot[0] = &p->frame;
    slot[1] = &p->a;
    slot[2] = &p->b;
    slot[3] = &p->h;
    if (strlen(name) >= sizeof p->name || name[0] == '.')
        return 0;
    for (i = 0; i < 4; i++) {
        if (!literal(&s, before[i]) || (rc = number(&s, i == 0, &r[i])) < 0)
            return 0;
        big |= rc;
        if (!rc)
            *slot[i] = r[i];
    }
    if (s[0] != '.' || strchr(s + 1, '.') || !(f = img_format_of(s)))
        return 0;
    if (big)
        return -1;
    p->fmt = (int)(f - img_formats);
    strcpy(p->name, name);
    return 1;
}

/* The joined frame carries its first part's metadata (the settings it
 * was rendered with: SOFTWARE and the R_ names, not the format's own
 * header lines and attributes, which the writer makes), but
 * R_RENDER_SECONDS summed over the parts and R_ERROR their mean by rows
 * (the estimate is a mean over pixels).  Parts whose settings differ do
 * not make one render's frame: refused (-1, e naming the key), the parts
 * kept.  The settings digest holds the scene's bytes, the lights and
 * every option, so R_SCENE (a path, which differs between machines that
 * mount the scene elsewhere) is not compared; a part without a digest (an
 * earlier r's) cannot be told apart and is refused too. */
static int join_meta(img_meta *whole, const img_meta *m, int first, double *seconds,
                     const char *path, const char *first_path, err_ctx *e)
{
    static const char *const same[] = {
        "R_MODE",       "R_PROFILE", "R_SAMPLES", "R_PASSES",       "R_SEED",
        "R_RESOLUTION", "R_CAMERA",  "R_WHITE",   "R_WHITE_LIGHTS", "R_BACKGROUND",
        "R_DIGEST",     NULL}; /* the digest last:
                                                                            * the others say
                                                                            * what differs */
    const char *t = img_meta_get(m, "R_RENDER_SECONDS");
    int k;
    if (!img_meta_get(m, "R_DIGEST"))
        return err_set(e,
                       "%s: no settings digest (R_DIGEST: rendered by an earlier r), so it "
                       "cannot be told from a part of another render; not joined",
                       path);
    for (k = 0; first && k < m->n; k++)
        if (!strcmp(m->item[k].key, "SOFTWARE") || !strncmp(m->item[k].key, "R_", 2))
            img_meta_set(whole, m->item[k].key, "%s", m->item[k].value);
    for (k = 0; !first && same[k]; k++) {
        const char *a = img_meta_get(whole, same[k]), *b = img_meta_get(m, same[k]);
        if ((a || b) && (!a || !b || strcmp(a, b)))
            return err_set(e,
                           "%s: %s %s, but %s's is %s: the parts are of two renders; the "
                           "frame is not joined and its parts are kept (remove the other "
                           "render's and render their rows again)",
                           path, same[k], b ? b : "(none)", first_path, a ? a : "(none)");
    }
    if (t && *seconds >= 0)
        *seconds += atof(t);
    else
        *seconds = -1; /* a part without it: no sum */
    return 0;
}

/* parts[0..n) of one frame and format, sorted by first row: must tile
 * rows 0..h-1 exactly, all of one width */
static int join_one(const char *dir, const part *ps, int n, err_ctx *e)
{
    img_rgb whole, im;
    img_meta meta, m;
    char path[4400];
    int i, next = 0, rc = 0;
    double seconds = 0, error = 0; /* R_ERROR: the parts' by their rows; < 0: unknown */
    const img_format *fmt = &img_formats[ps[0].fmt];
    const char *ext = fmt->ext;
    char dot_ext[16];
    memset(&whole, 0, sizeof whole);
    memset(&im, 0, sizeof im);
    memset(&meta, 0, sizeof meta);
    for (i = 0; i < n; i++) {
        if (ps[i].h != ps[0].h)
            return err_set(e, "%s/%s: of %d rows, but %s is of %d", dir, ps[i].name, ps[i].h,
                           ps[0].name, ps[0].h);
        if (ps[i].b < ps[i].a)
            return err_set(e, "%s/%s: no rows", dir, ps[i].name);
        if (ps[i].b >= ps[i].h)
            return err_set(e, "%s/%s: rows %d-%d, but the frame has rows 0-%d", dir, ps[i].name,
                           ps[i].a, ps[i].b, ps[i].h - 1);
        if (ps[i].a > next)
            return err_set(e, "%s: frame %d (.%s): rows %d-%d are missing", dir, ps[i].frame, ext,
                           next, ps[i].a - 1);
        if (ps[i].a < next)
            return err_set(e, "%s: frame %d (.%s): rows %d-%d are in two parts", dir, ps[i].frame,
                           ext, ps[i].a, (ps[i].b < next ? ps[i].b : next - 1));
        next = ps[i].b + 1;
    }
    /* the last part must reach the last row too */
    if (next < ps[0].h)
        return err_set(e, "%s: frame %d (.%s): rows %d-%d are missing", dir, ps[0].frame, ext,
                       next, ps[0].h - 1);
    /* the settings first, all parts', before any pixel is read */
    for (i = 0; i < n; i++) {
        char first_path[4400];
        snprintf(path, sizeof path, "%s/%s", dir, ps[i].name);
        snprintf(first_path, sizeof first_path, "%s/%s", dir, ps[0].name);
        if (img_read_meta(path, &m, e) ||
            join_meta(&meta, &m, i == 0, &seconds, path, first_path, e))
            return -1;
        /* the frame's estimate: a mean over its pixels, so the parts' by rows */
        if (img_meta_get(&m, "R_ERROR") && error >= 0)
            error += atof(img_meta_get(&m, "R_ERROR")) * (ps[i].b - ps[i].a + 1) / ps[0].h;
        else
            error = -1;
    }
    for (i = 0; i < n && !rc; i++) {
        snprintf(path, sizeof path, "%s/%s", dir, ps[i].name);
        if (fmt->read(path, &im, e)) {
            img_free(&im);
            rc = -1;
            break;
        }
        if (im.h != ps[i].b - ps[i].a + 1 || (whole.px && im.w != whole.w)) {
            rc = err_set(e, "%s: %dx%d, but its name says %d rows%s", path, im.w, im.h,
                         ps[i].b - ps[i].a + 1, whole.px ? " of the first part's width" : "");
        } else if (!whole.px && img_alloc(&whole, im.w, ps[0].h)) {
            rc = err_set(e, "%s: out of memory", path);
        } else {
            memcpy(whole.px + (size_t)ps[i].a * whole.w * 3, im.px,
                   sizeof *im.px * (size_t)im.w * im.h * 3);
        }
        img_free(&im);
    }
    if (!rc) {
        snprintf(dot_ext, sizeof dot_ext, ".%s", ext);
        render_frame_file(path, sizeof path, dir, "frame", ps[0].frame, dot_ext);
        if (seconds >= 0 && img_meta_get(&meta, "R_RENDER_SECONDS"))
            img_meta_set(&meta, "R_RENDER_SECONDS", "%.3f", seconds);
        if (error >= 0)
            img_meta_set(&meta, "R_ERROR", "%.6g", error);
        rc = fmt->write(path, &whole, &meta, e);
    }
    img_free(&whole);
    for (i = 0; i < n && !rc; i++) { /* the frame is whole: its parts go */
        snprintf(path, sizeof path, "%s/%s", dir, ps[i].name);
        unlink(path);
    }
    return rc;
}

int render_join_rows(const char *dir, err_ctx *e)
{
    DIR *d = opendir(dir);
    struct dirent *de;
    part *ps = NULL;
    int n = 0, i, j, frames = 0, failed = 0, last = 0;
    size_t cap = 0;
    err_ctx spare;
    err_init(&spare, NULL, NULL);
    if (!d)
        return err_set(e, "%s: cannot open the directory", dir);
    while ((de = readdir(d)) != NULL) {
        part p;
        int kind = parse_part(de->d_name, &p);
        if (kind < 0)
            err_warn(e,
                     "%s/%s: a frame or row number outside %d to %d; skipped (neither "
                     "joined nor removed)",
                     dir, de->d_name, INT_MIN, INT_MAX);
        if (kind <= 0)
            continue;
        {
            part *q = arr_grow(ps, (size_t)n + 1, &cap, sizeof *ps, 64);
            if (!q) {
                closedir(d);
                free(ps);
                return err_set(e, "%s: out of memory", dir);
            }
            ps = q;
        }
        ps[n++] = p;
    }
    closedir(d);
    if (!n) {
        char list[64];
        free(ps);
        img_format_list(list, sizeof list);
        return err_set(e, "%s: no parts (frame_NNNN.rows_A-B_of_H%s) to join", dir, list);
    }
    qsort(ps, (size_t)n, sizeof *ps, cmp_part);
    for (i = 0; i < n; i = j) {
        for (j = i + 1; j < n && ps[j].frame == ps[i].frame && ps[j].fmt == ps[i].fmt; j++)
            ;
        /* a frame that cannot be joined keeps its parts and the first
         * message; the others are joined all the same */
        if (join_one(dir, ps + i, j - i, failed ? &spare : e)) {
            failed = 1;
        } else if (!frames || last != ps[i].frame) { /* a frame in both formats once */
            frames++;
            last = ps[i].frame;
        }
    }
    free(ps);
    return failed ? -1 : frames;
}
