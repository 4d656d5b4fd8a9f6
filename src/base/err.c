#include "err.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

void err_init(err_ctx *e, err_warn_fn fn, void *user)
{
    memset(e, 0, sizeof *e);
    e->warn = fn;
    e->user = user;
}

void err_record(err_ctx *e, const char *fmt, ...)
{
    va_list ap;
    if (e->failed)
        return; /* the first error is the one the user must see */
    va_start(ap, fmt);
    vsnprintf(e->msg, sizeof e->msg, fmt, ap);
    va_end(ap);
    e->failed = 1;
}

/* FNV-1a over the text's characters that are not digits */
static unsigned long kind_key(const char *s)
{
    unsigned long h = 2166136261ul;
    for (; *s; s++)
        if (*s < '0' || *s > '9')
            h = (h ^ (unsigned char)*s) * 16777619ul;
    return h;
}

/* 1 when a warning of buf's kind was seen before (it is counted there);
 * 0 for a new kind (remembered while there is room) or a warning that is
 * not about a frame */
static int seen_kind(err_ctx *e, const char *buf)
{
    unsigned long key;
    int i, frame;
    if (sscanf(buf, "frame %d", &frame) != 1 || strncmp(buf, "frame ", 6))
        return 0;
    key = kind_key(buf);
    for (i = 0; i < e->nkinds; i++)
        if (e->kinds[i].key == key) {
            err_kind *k = &e->kinds[i];
            k->count++;
            k->frames += frame != k->last_frame;
            k->last_frame = frame;
            return 1;
        }
    if (e->nkinds < ERR_KINDS) {
        err_kind *k = &e->kinds[e->nkinds++];
        k->key = key;
        k->count = k->frames = 1;
        k->first_frame = k->last_frame = frame;
        snprintf(k->head, sizeof k->head, "%.*s", (int)sizeof k->head - 1, buf);
    }
    return 0;
}

void err_warn(err_ctx *e, const char *fmt, ...)
{
    char buf[ERR_MSG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    e->nwarn++;
    /* one kind said once (every frame of an open scene warned of its
     * empty photon map, and hid every later warning of another kind) */
    if (seen_kind(e, buf) || !e->warn || e->nshown > ERR_WARN_SHOWN)
        return;
    /* a damaged file can warn of many things: the first ones tell */
    e->nshown++;
    if (e->nshown == ERR_WARN_SHOWN + 1)
        e->warn(e->user, "further warnings are not shown");
    else
        e->warn(e->user, buf);
}

void err_note(err_ctx *e, const char *fmt, ...)
{
    char buf[ERR_MSG_MAX];
    va_list ap;
    if (!e->note)
        return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    e->note(e->user, buf);
}
