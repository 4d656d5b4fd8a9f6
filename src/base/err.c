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

void err_warn(err_ctx *e, const char *fmt, ...)
{
    char buf[ERR_MSG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    e->nwarn++;
    if (!e->warn || e->nwarn > ERR_WARN_SHOWN + 1)
        return;
    /* a damaged file can warn thousands of times: the first ones tell */
    if (e->nwarn == ERR_WARN_SHOWN + 1)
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
