/* progress: the driver's progress lines on stderr while a run renders,
 * and its line per frame.
 *
 * Contract: progress_update is render_options.progress (the fraction of
 * the frame under way): on a terminal one line, rewritten at most five
 * times a second; else (a log) a line each tenth of the run, with the
 * elapsed and remaining time.  progress_bad_pixel is render_frame's
 * report of a non-finite pixel (a warning); progress_say_frame the line
 * each finished frame gets, also when stderr is no terminal.  The caller
 * fills and advances the struct. */
#ifndef PROGRESS_H
#define PROGRESS_H

#include <stddef.h>

#include "err.h"
#include "render.h"

typedef struct {
    int frame;              /* the frame under way */
    long long index, count; /* it is the index-th (from 0) of the count this run renders */
    int tty, quiet;
    double start;        /* of the whole run */
    double frame_start;  /* of the frame under way */
    double passes_start; /* when its passes began, after its photon maps; 0: not yet */
    double frames_time;  /* seconds of the frames finished */
    int tenths;          /* not a terminal: the last tenth of the run printed */
    double last_print;
    err_ctx *e; /* bad pixels are warnings, counted after ERR_WARN_SHOWN */
} progress;

/* s seconds as H:MM:SS */
void progress_hms(double s, char *buf, size_t n);
void progress_update(void *user, double fraction);
void progress_bad_pixel(void *user, int x, int y, const float *px);
void progress_say_frame(const progress *pg, long long f, const render_frame_stats *st);

#endif
