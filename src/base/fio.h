/* fio: whole input files read into memory, and output files written
 * atomically.
 *
 * Contract: fio_read() opens the file without blocking (O_NONBLOCK), so a
 * FIFO or a device named as input never hangs the program, and refuses
 * anything that is not a regular file (a directory, a FIFO, a socket, a
 * device) with a message that says what it is; a regular file is read
 * whole into a buffer one byte longer than the file, holding a NUL after
 * its bytes.  Messages name the file ("scene.3ds: is a directory, not a
 * file").  Like every loader it never prints. */
#ifndef FIO_H
#define FIO_H

#include <stddef.h>
#include <stdio.h>

#include "err.h"

/* *buf (malloc'd; free it) and *n, the file's bytes.  0; 1 when the file
 * does not exist and missing_ok (nothing allocated, e untouched); -1 with
 * e set. */
int fio_read(const char *path, int missing_ok, unsigned char **buf, size_t *n, err_ctx *e);

/* 0 when path is a regular file (or does not exist and missing_ok, which
 * returns 1), else -1 with e saying what it is; for readers that open the
 * file themselves (textures) */
int fio_regular(const char *path, int missing_ok, err_ctx *e);

/* Text files (.cfg, .3de), line by line from the bytes fio_read gave:
 * the line at *pos (without its '\n', *pos moved past it) into line,
 * NUL-ended.  0; FIO_NUL when the line holds a NUL byte (*col its column,
 * from 1), FIO_LONG when it is longer than cap - 2 characters. */
enum { FIO_NUL = 1, FIO_LONG = 2 };
int fio_line(const unsigned char *d, size_t n, size_t *pos, char *line, size_t cap, size_t *col);

/* A line's first word and the rest: blanks before and after both are
 * dropped (in place), *rest is the text after the word; NULL for a blank
 * line. */
char *fio_words(char *line, char **rest);

/* A file being written: fp is open on tmp until commit or abort. */
typedef struct {
    char *tmp;
    FILE *fp;
} fio_atomic;
/* Creates the temporary for path (O_EXCL, under a name of the pid and an
 * attempt number, mode 0666 less the umask).  0, or -1 with e set (af
 * left empty). */
int fio_atomic_open(fio_atomic *af, const char *path, err_ctx *e);
/* Closes and removes the temporary; safe on an empty or committed af. */
void fio_atomic_abort(fio_atomic *af);
/* Flushes, fsyncs and renames the temporary over path.  0, or -1 with e
 * set (the temporary removed). */
int fio_atomic_commit(fio_atomic *af, const char *path, err_ctx *e);

#endif
