/* say: the driver's lines on stderr (say.h). */
#include "say.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

/* the length of s's first words that fit in n characters (all of s if it fits) */
static int words(const char *s, int n)
{
    int len = (int)strlen(s), i;
    if (len <= n)
        return len;
    for (i = n; i > n / 2; i--)
        if (s[i] == ' ')
            return i;
    return n;
}

/* A kind of warning given more than once was shown once: one closing
 * line each says how often ("in 181 frames" where it names a frame), and
 * where warnings of more kinds than ERR_WARN_SHOWN were only counted, a
 * line says how many there were; returns rc */
int say_told(const err_ctx *e, int rc)
{
    int i, shown = 0;
    for (i = 0; i < e->nkinds; i++) {
        const err_kind *k = &e->kinds[i];
        const char *rest = k->head + 6; /* past "frame " */
        int frame = k->first_frame;
        char times[48] = "";
        if (k->count < 2)
            continue;
        shown++;
        while (*rest && *rest != ':' && *rest != ',')
            rest++;
        /* "frame 7: what" says what; "frame 7, whose ..." all of it */
        if (*rest == ':')
            for (rest++; *rest == ' ';)
                rest++;
        if (*rest == 0 || *rest == ',')
            rest = k->head;
        if (k->frames > 1 && k->count != k->frames)
            snprintf(times, sizeof times, ", %d times", k->count);
        if (k->frames > 1)
            fprintf(stderr,
                    "warning: in %d frames in all%s, said above for frame %d only: %.*s%s\n",
                    k->frames, times, frame, words(rest, 72), rest,
                    (int)strlen(rest) > 72 ? " ..." : "");
        else
            fprintf(stderr, "warning: %d times in all in frame %d, said above once: %.*s%s\n",
                    k->count, frame, words(rest, 72), rest, (int)strlen(rest) > 72 ? " ..." : "");
    }
    if (e->nshown > ERR_WARN_SHOWN)
        fprintf(stderr,
                "warning: %d warnings in all; of their kinds the first %d were shown, %d of "
                "them with a count above\n",
                e->nwarn, ERR_WARN_SHOWN, shown);
    return rc;
}

/* the length of the valid UTF-8 sequence at s, 0 when there is none */
static int utf8_len(const unsigned char *s)
{
    int n, i;
    if (s[0] >= 0xC2 && s[0] <= 0xDF)
        n = 2;
    else if (s[0] >= 0xE0 && s[0] <= 0xEF)
        n = 3;
    else if (s[0] >= 0xF0 && s[0] <= 0xF4)
        n = 4;
    else
        return 0;
    for (i = 1; i < n; i++)
        if (s[i] < 0x80 || s[i] > 0xBF)
            return 0;
    /* no overlong forms, no surrogates, nothing past U+10FFFF */
    if ((s[0] == 0xE0 && s[1] < 0xA0) || (s[0] == 0xED && s[1] > 0x9F) ||
        (s[0] == 0xF0 && s[1] < 0x90) || (s[0] == 0xF4 && s[1] > 0x8F))
        return 0;
    return n;
}

/* 1 for the UTF-8 of a character that shows nothing or reorders what
 * follows: zero-width spaces and joiners, line and paragraph separators,
 * bidirectional overrides and isolates (U+200B-U+200F, U+2028-U+202E,
 * U+2060-U+2064, U+2066-U+2069) and the byte-order mark U+FEFF (a .cfg
 * saved by Notepad and pasted into another: 'unknown option 'res_x''
 * naming what looks like a known one) */
static int invisible(const unsigned char *s)
{
    if (s[0] == 0xEF)
        return s[1] == 0xBB && s[2] == 0xBF;
    if (s[0] != 0xE2)
        return 0;
    if (s[1] == 0x80)
        return (s[2] >= 0x8B && s[2] <= 0x8F) || (s[2] >= 0xA8 && s[2] <= 0xAE);
    return s[1] == 0x81 && s[2] >= 0xA0 && s[2] <= 0xA9 && s[2] != 0xA5;
}

/* Messages carry names from the files (objects, materials, nodes) and
 * paths: bytes that are not printable ASCII or valid UTF-8 (control
 * characters, Latin-1, damage), and valid UTF-8 that shows nothing
 * (invisible()), are written as \xNN, so that no file can move the
 * cursor, clear the terminal, hide or reorder text or break a log's
 * encoding. */
static void put_escaped(FILE *o, const char *text)
{
    const unsigned char *s = (const unsigned char *)text;
    while (*s) {
        int n = *s >= 0x80 ? utf8_len(s) : 0;
        if (n == 3 && invisible(s))
            n = 0; /* each of its three bytes as \xNN */
        if (n) {
            fwrite(s, 1, (size_t)n, o);
            s += n;
        } else {
            if (*s < 0x20 || *s >= 0x7F)
                fprintf(o, "\\x%02x", *s);
            else
                fputc(*s, o);
            s++;
        }
    }
}

/* one line on stderr: lead, then the message escaped */
void say(const char *lead, const char *msg)
{
    fputs(lead, stderr);
    put_escaped(stderr, msg);
    fputc('\n', stderr);
}

void say_error(const char *fmt, ...)
{
    char buf[ERR_MSG_MAX + 4200];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    say("error: ", buf);
}

void say_warning(void *user, const char *msg)
{
    (void)user;
    say("warning: ", msg);
}

void say_note(void *user, const char *msg)
{
    (void)user;
    say("note: ", msg);
}
