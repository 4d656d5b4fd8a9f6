#include "tde.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "arr.h"
#include "fio.h"

void tde_free(tde_file *f)
{
    if (!f)
        return;
    free(f->lights);
    free(f->mats);
    free(f);
}

/* n numbers from the words of s, nothing else allowed */
static int numbers(const char *s, double *out, int n)
{
    int i;
    for (i = 0; i < n; i++) {
        char *end;
        errno = 0;
        out[i] = strtod(s, &end);
        if (end == s || errno || !isfinite(out[i]))
            return -1;
        s = end;
        if (*s && !isspace((unsigned char)*s))
            return -1;
    }
    while (isspace((unsigned char)*s))
        s++;
    return *s ? -1 : 0;
}

static int coefficient(const char *where, const char *key, const char *rest, double out[3],
                       err_ctx *e)
{
    int i;
    if (numbers(rest, out, 3))
        return err_set(e, "%s: '%s' needs three numbers R G B", where, key);
    for (i = 0; i < 3; i++)
        if (out[i] < 0 || out[i] > 1)
            return err_set(e, "%s: '%s' component %g is outside [0, 1] (thesis eq. 1.5-1.10)",
                           where, key, out[i]);
    return 0;
}

static void copy_name(char *dst, const char *src, size_t len)
{
    if (len >= TDE_NAME_MAX)
        len = TDE_NAME_MAX - 1;
    memcpy(dst, src, len);
    dst[len] = 0;
}

/* The comment of a line: the first '#', but after the closing quote of a
 * quoted 'lom' or 'mat' name, which may hold '#'; NULL when none. */
static char *comment(char *line)
{
    char *p = line, *k;
    while (isspace((unsigned char)*p))
        p++;
    k = p;
    while (*p && !isspace((unsigned char)*p))
        p++;
    if (p - k == 3 && (!strncmp(k, "lom", 3) || !strncmp(k, "mat", 3))) {
        while (isspace((unsigned char)*p))
            p++;
        if (*p == '"' && (k = strchr(p + 1, '"')) != NULL)
            return strchr(k + 1, '#');
    }
    return strchr(line, '#');
}

/* The quoted name that starts at s (*s == '"') into dst; *after points past
 * the closing quote.  0, or -1 with e set. */
static int quoted_name(const char *where, const char *s, char *dst, char **after, err_ctx *e)
{
    const char *end = strchr(s + 1, '"');
    if (!end)
        return err_set(e, "%s: the quoted material name has no closing '\"'", where);
    if (end == s + 1)
        return err_set(e, "%s: empty material name \"\"", where);
    copy_name(dst, s + 1, (size_t)(end - s - 1));
    *after = (char *)end + 1;
    return 0;
}

/* "lom <material> <R> <G> <B> <intensity>" (rest: after the keyword) into
 * a new light of f; 0, or -1 with e set */
static int parse_lom(tde_file *f, const char *name, const char *where, int lineno, char *rest,
                     size_t *cap, err_ctx *e)
{
    /* the last four words are numbers, the name is all before them (or
     * the quoted name is) */
    char *w[4], qname[TDE_NAME_MAX], *q = NULL;
    int k = 0, quoted = *rest == '"';
    tde_light *l;
    double v[4];
    if (quoted) {
        if (quoted_name(where, rest, qname, &w[3], e))
            return -1;
    } else {
        q = rest + strlen(rest);
        while (k < 4 && q > rest) {
            while (q > rest && !isspace((unsigned char)q[-1]))
                q--;
            w[k++] = q;
            while (q > rest && isspace((unsigned char)q[-1]))
                q--;
        }
        if (k < 4 || q == rest)
            return err_set(e, "%s: expected 'lom <material> <R> <G> <B> <intensity>'", where);
    }
    {
        void *np = arr_grow(f->lights, (size_t)f->nlights + 1, cap, sizeof *f->lights, 4);
        if (!np)
            return err_set(e, "%s: out of memory", name);
        f->lights = np;
    }
    l = &f->lights[f->nlights];
    memset(l, 0, sizeof *l);
    if (numbers(w[3], v, 4))
        return err_set(e, "%s: 'lom' needs numbers R G B intensity after the name", where);
    memcpy(l->rgb, v, sizeof l->rgb);
    l->intensity = v[3];
    if (l->rgb[0] < 0 || l->rgb[1] < 0 || l->rgb[2] < 0 || l->intensity < 0)
        return err_set(e, "%s: 'lom' colour and intensity must not be negative", where);
    for (k = 0; k < 3; k++)
        if (!(l->rgb[k] * l->intensity <= TDE_EXITANCE_MAX))
            return err_set(e,
                           "%s: 'lom' exitance %g x %g = %g W per unit area is beyond %g "
                           "(pixels and photons would overflow)",
                           where, l->rgb[k], l->intensity, l->rgb[k] * l->intensity,
                           TDE_EXITANCE_MAX);
    if (quoted)
        memcpy(l->material, qname, sizeof qname);
    else
        copy_name(l->material, rest, (size_t)(q - rest));
    l->quoted = quoted;
    l->line = lineno;
    f->nlights++;
    return 0;
}

/* "mat <material>" into a new material block of f, *cur; 0, or -1 with e
 * set */
static int parse_mat(tde_file *f, const char *name, const char *where, int lineno, char *rest,
                     size_t *cap, tde_material **cur, err_ctx *e)
{
    if (!*rest)
        return err_set(e, "%s: 'mat' needs a material name", where);
    {
        void *np = arr_grow(f->mats, (size_t)f->nmats + 1, cap, sizeof *f->mats, 4);
        if (!np)
            return err_set(e, "%s: out of memory", name);
        f->mats = np;
    }
    *cur = &f->mats[f->nmats++];
    memset(*cur, 0, sizeof **cur);
    (*cur)->line = lineno;
    if (*rest == '"') {
        char *after;
        if (quoted_name(where, rest, (*cur)->material, &after, e))
            return -1;
        if (*after)
            return err_set(e, "%s: text after the quoted material name", where);
        (*cur)->quoted = 1;
    } else {
        copy_name((*cur)->material, rest, strlen(rest));
    }
    return 0;
}

/* one of kd, ks, kt, kr, ri, ns (key) of the material block cur; 0, or
 * -1 with e set */
static int parse_value(tde_material *cur, const char *where, const char *key, char *rest,
                       err_ctx *e)
{
    int rc;
    if (!cur)
        return err_set(e, "%s: '%s' outside a 'mat' block", where, key);
    if (key[0] == 'k') {
        double *dst = key[1] == 'd'   ? cur->kd
                      : key[1] == 's' ? cur->ks
                      : key[1] == 't' ? cur->kt
                                      : cur->kr;
        unsigned bit = key[1] == 'd'   ? TDE_KD
                       : key[1] == 's' ? TDE_KS
                       : key[1] == 't' ? TDE_KT
                                       : TDE_KR;
        rc = coefficient(where, key, rest, dst, e);
        cur->set |= bit;
    } else if (key[0] == 'r') {
        rc = numbers(rest, &cur->ri, 1) || !(cur->ri > 0)
                 ? err_set(e, "%s: 'ri' needs one refraction index > 0", where)
                 : 0;
        cur->set |= TDE_RI;
    } else {
        rc = numbers(rest, &cur->ns, 1) || cur->ns < 0
                 ? err_set(e, "%s: 'ns' needs one Phong exponent >= 0", where)
                 : 0;
        cur->set |= TDE_NS;
    }
    return rc ? -1 : 0;
}

int tde_parse(const char *text, size_t n, const char *name, tde_file **out, err_ctx *e)
{
    tde_file *f = calloc(1, sizeof *f);
    tde_material *cur = NULL;
    size_t pos = 0;
    int lineno = 0;
    size_t caplight = 0, capmat = 0;
    *out = NULL;
    if (!f)
        return err_set(e, "%s: out of memory", name);
    snprintf(f->path, sizeof f->path, "%s", name);
    /* a UTF-8 byte-order mark (Windows Notepad) is not part of the first
     * keyword; UTF-16 is no text here */
    if (n >= 3 && !memcmp(text, "\xEF\xBB\xBF", 3)) {
        pos = 3;
    } else if (n >= 2 && (!memcmp(text, "\xFF\xFE", 2) || !memcmp(text, "\xFE\xFF", 2))) {
        err_record(e, "%s: saved as UTF-16; save it as UTF-8 or ASCII", name);
        goto fail;
    }
    while (pos < n) {
        char line[1024], where[300], *key, *rest, *q;
        size_t col = 0;
        int bad = fio_line((const unsigned char *)text, n, &pos, line, sizeof line, &col);
        lineno++;
        if (bad) {
            if (bad == FIO_LONG)
                err_record(e, "%s:%d: line too long", name, lineno);
            else
                err_record(e, "%s:%d: NUL byte in a text file", name, lineno);
            goto fail;
        }
        snprintf(where, sizeof where, "%s:%d", name, lineno);
        if ((q = comment(line)) != NULL)
            *q = 0;
        if (!(key = fio_words(line, &rest)))
            continue;
        if (!strcmp(key, "lom")) {
            if (parse_lom(f, name, where, lineno, rest, &caplight, e))
                goto fail;
            cur = NULL;
        } else if (!strcmp(key, "mat")) {
            if (parse_mat(f, name, where, lineno, rest, &capmat, &cur, e))
                goto fail;
        } else if (!strcmp(key, "kd") || !strcmp(key, "ks") || !strcmp(key, "kt") ||
                   !strcmp(key, "kr") || !strcmp(key, "ri") || !strcmp(key, "ns")) {
            if (parse_value(cur, where, key, rest, e))
                goto fail;
        } else {
            err_record(e, "%s: unknown keyword '%s' (expected lom, mat, kd, ks, kt, kr, ri, ns)",
                       where, key);
            goto fail;
        }
    }
    *out = f;
    return 0;
fail:
    tde_free(f);
    return -1;
}

int tde_load(const char *path, tde_file **out, err_ctx *e)
{
    unsigned char *buf;
    size_t n;
    int rc;
    *out = NULL;
    rc = fio_read(path, 1, &buf, &n, e);
    if (rc)
        return rc; /* 1: there is none */
    rc = tde_parse((const char *)buf, n, path, out, e);
    free(buf);
    return rc;
}
