/* progress: the driver's progress and frame lines (progress.h). */
#include "progress.h"

#include <math.h>
#include <stdio.h>

#include "clk.h"


void progress_hms(double s, char *buf, size_t n)
{
    long t = (long)(s + 0.5);
    snprintf(buf, n, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
}

/* The time the run still needs, from the work done: the frame under way
 * from its photon maps' time and the rate of its passes so far, the
 * frames after it at the mean time of those finished (or this one's).
 * 0 while nothing is known (no pass begun and no frame finished). */
static int remaining(const progress *p, double fraction, double t, double *rem)
{
    double ps = p->passes_start > 0 ? p->passes_start : p->frame_start, cur, each;
    if (fraction > 0)
        cur = (ps - p->frame_start) + (t - ps) / fraction;
    else if (p->index > 0)
        cur = p->frames_time / p->index;
    else
        return 0;
    each = p->index > 0 ? p->frames_time / p->index : cur;
    *rem = fmax(0, cur - (t - p->frame_start)) + each * (p->count - p->index - 1);
    return 1;
}

/* Progress: on a terminal one line, rewritten at most five times a
 * second; else (a log) a line each tenth of the run, frames x passes. */
void progress_update(void *user, double fraction)
{
    progress *p = user;
    double t = clk_now(), done = p->index + fraction, rem;
    char a[32], b[48];
    int tenth, known;
    if (fraction <= 0 && p->passes_start <= 0)
        p->passes_start = t; /* the passes begin */
    if (p->quiet || p->count < 1)
        return;
    progress_hms(t - p->start, a, sizeof a);
    known = remaining(p, fraction, t, &rem);
    if (known)
        progress_hms(rem, b, sizeof b);
    else
        snprintf(b, sizeof b, "not known yet");
    if (p->tty) {
        if (fraction < 1 && t - p->last_print < 0.2)
            return; /* a terminal line a fifth of a second is plenty */
        p->last_print = t;
        fprintf(stderr, "\rframe %lld of %lld (%d): %5.1f%%  elapsed %s  remaining %s ",
                p->index + 1, p->count, p->frame, 100.0 * fraction, a, b);
        fflush(stderr);
        return;
    }
    tenth = (int)(10 * done / p->count + 1e-9);
    if (tenth <= p->tenths)
        return;
    p->tenths = tenth;
    fprintf(stderr, "progress: %3.0f%% (frame %d, %lld of %lld), elapsed %s, remaining %s%s\n",
            100.0 * done / p->count, p->frame, p->index + 1, p->count, a, known ? "about " : "",
            b);
}

void progress_bad_pixel(void *user, int x, int y, const float *px)
{
    progress *p = user;
    if (p->tty && p->e->nshown <= ERR_WARN_SHOWN)
        fputc('\n', stderr); /* off the progress line */
    err_warn(p->e, "frame %d: pixel (%d, %d) is (%g, %g, %g); written as 0", p->frame, x, y,
             px[0], px[1], px[2]);
}

/* conventions: one line per frame, also when stderr is no terminal */
void progress_say_frame(const progress *pg, long long f, const render_frame_stats *st)
{
    fprintf(stderr,
            "%sframe %lld: %.3f s, %ld rays, %.0f rays/s, %ld shadow rays, %ld "
            "triangle tests, %d samples per pixel",
            pg->tty ? "\r" : "", f, st->seconds, st->rays,
            st->seconds > st->photon_seconds ? st->rays / (st->seconds - st->photon_seconds)
                                             : 0.0,
            st->shadow_rays, st->tests, st->samples);
    if (st->split > 1)
        fprintf(stderr, ", each path split %d ways at its first diffuse or glossy point",
                st->split);
    if (st->photon_seconds > 0 || st->maps_traced)
        fprintf(stderr,
                ", photon maps %.3f s (%ld global, %ld caustic photons; %ld and %ld "
                "emitted; %d frames' maps made)",
                st->photon_seconds, st->photons_global, st->photons_caustic, st->emitted_global,
                st->emitted_caustic, st->maps_traced);
    if (st->maps_source != f)
        fprintf(stderr,
                ", left out: tracing this frame's photon maps (nothing that affects "
                "light moved since frame %d, whose maps serve)",
                st->maps_source);
    if (st->estimate >= 0)
        fprintf(stderr, ", %d passes, estimated relMSE %.3g", st->passes, st->estimate);
    else if (st->passes > 0)
        fprintf(stderr, ", %d passes, error unknown (too few passes to estimate it)", st->passes);
    if (st->sampled < 1 && st->passes == 1)
        fprintf(stderr, ", adaptive anti-aliasing: %.0f%% of the pixels' samples",
                100 * st->sampled);
    else if (st->sampled < 1)
        fprintf(stderr, ", adaptive sampling: %.0f%% of the pixels' passes", 100 * st->sampled);
    if (st->target == 1)
        fprintf(stderr, ", --target-error reached");
    else if (st->target == 0)
        fprintf(stderr, ", --target-error NOT reached (the time budget or the passes ran out)");
    fprintf(stderr, "%s\n", st->nonfinite ? ", non-finite pixels replaced" : "");
}
