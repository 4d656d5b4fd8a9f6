/* err: error status and warnings for every loader.
 *
 * Contract: a loader never aborts and never prints.  It reports the first
 * fatal problem with err_set() (one line: "file: place: problem") and
 * returns a non-zero status; local damage it can repair is reported with
 * err_warn() and loading goes on.  Warnings go to the callback the driver
 * installed (or are only counted when there is none).  Only drivers print.
 */
#ifndef ERR_H
#define ERR_H

#include <stddef.h>

#define ERR_MSG_MAX 1024
#define ERR_WARN_SHOWN 50 /* kinds of warning passed on; the rest are only counted */
/* A warning about a frame ("frame 7: ...") has a kind: its text without
 * its digits ("frame 7: the global photon map holds 0 ..." and "frame 8:
 * ..." are one kind, as are a frame's bad pixels): the first of a kind is
 * passed on, the others only counted in its entry, so that a driver can
 * close with one line a kind ("... in 181 frames").  Other warnings (a
 * file's places: "scene.3de:3: ...") are each their own.  Up to
 * ERR_KINDS kinds are told apart, each remembered by its first
 * ERR_HEAD_MAX - 1 characters; past them every warning is passed on. */
#define ERR_KINDS 32
#define ERR_HEAD_MAX 120

typedef void (*err_warn_fn)(void *user, const char *msg);

typedef struct {
    unsigned long key; /* a hash of the text without digits */
    int count;         /* warnings of this kind, the first included */
    int frames;        /* of the frames they name, how many (a change of frame counts) */
    int first_frame, last_frame;
    char head[ERR_HEAD_MAX];
} err_kind;

typedef struct err_ctx {
    char msg[ERR_MSG_MAX]; /* first fatal error, empty when none */
    int failed;            /* non-zero once err_set was called */
    err_warn_fn warn;      /* NULL: warnings are counted only */
    err_warn_fn note;      /* facts worth telling that are not problems; NULL: dropped */
    void *user;
    int nwarn;  /* warnings issued so far */
    int nshown; /* of them passed on (a kind's first, up to ERR_WARN_SHOWN) */
    err_kind kinds[ERR_KINDS];
    int nkinds;
} err_ctx;

/* A context whose warnings go to fn(user, msg). */
void err_init(err_ctx *e, err_warn_fn fn, void *user);

#if defined(__GNUC__)
#define ERR_PRINTF __attribute__((format(printf, 2, 3)))
#else
#define ERR_PRINTF
#endif

/* Record a fatal error; only the first one is kept.  err_set records and
 * is -1, so that callers can write `return err_set(e, ...)`: a macro, so
 * that the compiler sees the -1 at every call (a function in another file
 * could return 0 for all it knows, and gcc -O3 then warns that outputs a
 * failed reader leaves unset may be used).  As a statement: err_record. */
void err_record(err_ctx *e, const char *fmt, ...) ERR_PRINTF;
#define err_set(...) (err_record(__VA_ARGS__), -1)

/* local damage that was repaired, or anything the user should fix */
void err_warn(err_ctx *e, const char *fmt, ...) ERR_PRINTF;

/* something the user should know that is no problem (a default camera
 * chosen, a default light added) */
void err_note(err_ctx *e, const char *fmt, ...) ERR_PRINTF;

#endif
