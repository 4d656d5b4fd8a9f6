/* jpg: libjpeg's error handling as the library's: an error longjmps back
 * to the caller with libjpeg's message instead of exit(), and nothing is
 * printed.
 *
 * Contract: jpg_err_init(je) returns the error manager to put in a
 * compress or decompress struct's err field; the caller then does
 * setjmp(je->jump) before any libjpeg call, destroys the struct when it
 * returns non-zero and reports je->msg.  Warnings go nowhere unless the
 * caller sets je->mgr.emit_message (the texture reader counts them).  The
 * jpg_err must outlive the libjpeg struct and not be a local modified
 * after setjmp; mgr comes first, so a callback can cast c->err to the
 * jpg_err (or to a struct that begins with one). */
#ifndef JPG_H
#define JPG_H

#include <setjmp.h>
#include <stdio.h>

#include <jpeglib.h>

typedef struct {
    struct jpeg_error_mgr mgr; /* first: see above */
    jmp_buf jump;
    char msg[JMSG_LENGTH_MAX];
} jpg_err;

struct jpeg_error_mgr *jpg_err_init(jpg_err *je);

#endif
