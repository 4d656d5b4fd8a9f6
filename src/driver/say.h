/* say: the driver's messages on stderr, one line each.
 *
 * Contract: every line is its lead ("error: ", "warning: ", ...) and the
 * message with the bytes that are not printable ASCII or valid UTF-8
 * written as \xNN (names and paths from files cannot move the cursor or
 * break a log's encoding).  Driver-only: the library reports through
 * err.h and never prints.
 */
#ifndef SAY_H
#define SAY_H

#include "err.h"

/* one line on stderr: lead, then the message escaped */
void say(const char *lead, const char *msg);
/* "error: " and the formatted message */
#if defined(__GNUC__)
__attribute__((format(printf, 1, 2)))
#endif
void say_error(const char *fmt, ...);
/* err_ctx's callbacks: "warning: ..." and "note: ..." */
void say_warning(void *user, const char *msg);
void say_note(void *user, const char *msg);
/* the warnings past ERR_WARN_SHOWN were counted only: one closing line
 * says how many there were; returns rc */
int say_told(const err_ctx *e, int rc);

#endif
