/* ./r: the command-line driver.  It reads options and .cfg files, calls the
 * library behind render.h, prints what the library reports, and is the only
 * place that exits. */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cfg.h"
#include "clk.h"
#include "err.h"
#include "args.h"
#include "clash.h"
#include "outdir.h"
#include "progress.h"
#include "render.h"
#include "say.h"
#include "ldr.h"
#include "tm.h"

/* cfg.c writes jpeg_hold's limit as a number (the input layer sees no output header) */
typedef char jpeg_hold_limit_agrees[LDR_JPEG_HOLD_MAX == 4 ? 1 : -1];


/* tone_mapper's values are tm.h's modes (a negative array size, a compile
 * error, where they differ) */
typedef char tone_mapper_is_tm_mode[(int)TONE_MAPPER_AUTO == (int)TM_AUTO &&
                                            (int)TONE_MAPPER_BUILTIN == (int)TM_BUILTIN &&
                                            (int)TONE_MAPPER_PFSTOOLS == (int)TM_PFSTOOLS
                                        ? 1
                                        : -1];

/* The one mutable global: a signal handler can reach nothing else.  Set by
 * SIGINT and SIGTERM; the library polls it inside every long loop
 * (render_options.cancel) and abandons the frame, and the driver stops
 * after the frames already written. */
static volatile sig_atomic_t interrupted;

static void on_signal(int sig)
{
    interrupted = sig;
}

static void catch_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    /* once: a second Ctrl-C kills at once, whatever is under way */
    sa.sa_flags = SA_RESETHAND;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

static int file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}


typedef struct {
    FILE *csv;          /* --stats */
    const img_rgb *ref; /* --reference */
    int frame;
    int write_errno; /* a row could not be written (a full disk): the run stops after the frame */
} stats_ctx;

/* after each pass: a row of the error against the reference */
static int on_pass(void *user, const img_rgb *im, int passes, double seconds, double estimate)
{
    stats_ctx *c = user;
    render_error er;
    char est[32] = "";
    if (!c->csv)
        return 0;
    if (estimate >= 0)
        snprintf(est, sizeof est, "%.9g", estimate);
    if (c->ref && render_compare(im, c->ref, &er) == 0)
        fprintf(c->csv, "%d,%.6f,%d,%.9g,%.9g,%.9g,%s\n", c->frame, seconds, passes, er.rmse,
                er.relmse, er.lum_rel, est);
    else
        fprintf(c->csv, "%d,%.6f,%d,,,,%s\n", c->frame, seconds, passes, est);
    /* each row flushed, so that a run stopped midway keeps its rows; the
     * flush is where a full disk shows */
    if ((fflush(c->csv) || ferror(c->csv)) && !c->write_errno)
        c->write_errno = errno ? errno : EIO;
    return 0;
}

typedef struct {
    const char *reference, *stats, *load_photons;
    double time_budget, target_error;
    int error_image; /* --error-image */
    int res_x, res_y, pixel_samples;
    int resume;             /* --resume: frames already written are skipped */
    outdir_names names;     /* --rows, --format, --photons-only, --save-photons */
    const cfg_options *opt; /* the options after the .cfg files and --set */
    int verbose, quiet;     /* -v: the leave-out lines too; -q: warnings and errors only */
} run_opts;

/* path made absolute (the current directory before a relative one, its
 * "./" parts dropped), malloc'd; NULL when the directory is not known */
static char *absolute_path(const char *path)
{
    char cwd[4096], *out;
    size_t n;
    if (path[0] == '/') {
        cwd[0] = 0;
    } else if (!getcwd(cwd, sizeof cwd)) {
        return NULL;
    }
    while (path[0] == '.' && path[1] == '/')
        for (path += 2; *path == '/'; path++)
            ;
    n = strlen(cwd) + strlen(path) + 2;
    out = malloc(n);
    if (out)
        snprintf(out, n, "%s%s%s", cwd, cwd[0] && strcmp(cwd, "/") ? "/" : "", path);
    return out;
}

/* frames first..last: the animation's, or -f A:B's; with warn, a range
 * reaching outside the animation is said (it is rendered all the same) */
static void frame_range(const render_scene *s, int have_frames, int fa, int fb, int warn,
                        int *first, int *last, err_ctx *e)
{
    int a, b;
    render_frames(s, &a, &b);
    *first = have_frames ? fa : a;
    *last = have_frames ? fb : b;
    if (!warn || !have_frames)
        return;
    if (fb > b)
        err_warn(e,
                 "-f %d:%d goes past the animation's last frame, %d (it has frames %d to %d); "
                 "frames %d to %d are rendered all the same, the tracks holding their last keys "
                 "unless they loop",
                 fa, fb, b, a, b, fa > b ? fa : b + 1, fb);
    if (fa < a)
        err_warn(e,
                 "-f %d:%d starts before the animation's first frame, %d (it has frames %d to "
                 "%d); frames %d to %d are rendered all the same, the tracks holding their first "
                 "keys unless they loop",
                 fa, fb, a, a, b, fa, fb < a ? fb : a - 1);
}

/* what a frame carries (doc/manual.md, "Frame metadata"); R_SCENE and
 * R_BACKGROUND are read back by tone mapping */
static void frame_meta(img_meta *m, const render_scene *s, const char *scene_abs, int f,
                       const render_frame_stats *st, int threads, long seed)
{
    render_method method;
    double bg[3];
    render_method_of(s, &method);
    memset(m, 0, sizeof *m);
    img_meta_set(m, "SOFTWARE", "r %s", RENDER_VERSION);
    if (scene_abs)
        img_meta_set(m, "R_SCENE", "%s", scene_abs);
    img_meta_set(m, "R_FRAME", "%d", f);
    /* R_MODE, R_PROFILE, R_RESOLUTION, R_SEED, R_CAMERA, R_DIGEST */
    render_frame_settings(s, (unsigned long)seed, m);
    img_meta_set(m, "R_SAMPLES", "%d", st->samples);
    if (method.photon_maps)
        img_meta_set(m, "R_PHOTONS",
                     "global %ld stored, %ld emitted; caustic %ld stored, %ld "
                     "emitted",
                     st->photons_global, st->emitted_global, st->photons_caustic,
                     st->emitted_caustic);
    img_meta_set(m, "R_RENDER_SECONDS", "%.3f", st->seconds);
    img_meta_set(m, "R_PASSES", "%d", st->passes);
    if (st->estimate >= 0) /* the frame's own error estimate (render.h) */
        img_meta_set(m, "R_ERROR", "%.6g", st->estimate);
    img_meta_set(m, "R_THREADS", "%d", threads);
    render_background(s, f, bg);
    img_meta_set(m, "R_BACKGROUND", "%.9g %.9g %.9g", bg[0], bg[1], bg[2]);
    img_meta_set(m, "R_WHITE", "%.9g", st->white);
    img_meta_set(m, "R_WHITE_LIGHTS", "%.9g", st->white_lights);
}

/* the opening line: what this run renders, how and where */
static void say_start(const render_scene *s, const char *scene, const char *dir, int first,
                      int last, long long todo, long threads, const run_opts *rn)
{
    const cfg_options *o = rn->opt;
    render_method method;
    int n = render_threads((int)threads);
    long long count = (long long)last - first + 1;
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    char samples[64], thr[64], rows[64] = "", photons[200] = "", skipped[64] = "", how[400];
    render_method_of(s, &method);
    render_auto_line(s, how, sizeof how);
    if (method.paths)
        snprintf(samples, sizeof samples, "%d path%s per pixel", o->path_samples,
                 o->path_samples == 1 ? "" : "s");
    else
        snprintf(samples, sizeof samples, "%d sample%s per pixel", method.pixel_samples,
                 method.pixel_samples == 1 ? "" : "s");
    if (threads == 0 && n == cores)
        snprintf(thr, sizeof thr, "all %d cores", n);
    else
        snprintf(thr, sizeof thr, "%d thread%s", n, n == 1 ? "" : "s");
    if (rn->names.rows_given)
        snprintf(rows, sizeof rows, " (rows %d..%d)", rn->names.row_first, rn->names.row_last);
    if (method.photon_maps) {
        size_t at = (size_t)snprintf(photons, sizeof photons, ", photons %d global + %d caustic",
                                     method.max_global, method.max_caustic);
        /* an animation's photons: a temporal filter's window of each
         * frame's own, or frame 0's numbers in every frame (photon.h) */
        if (count > 1 && o->temporal_filter_type != TEMPORAL_FILTER_NONE)
            snprintf(photons + at, sizeof photons - at, ", each frame's own under %s (%d frames)",
                     cfg_enum_name("temporal_filter_type", o->temporal_filter_type),
                     o->temporal_filter_size);
        else if (count > 1 && method.coherent)
            snprintf(photons + at, sizeof photons - at, ", frame 0's numbers in every frame");
    }
    if (todo < count)
        snprintf(skipped, sizeof skipped, "; %lld written before", count - todo);
    fprintf(stderr,
            "render: %s, %s, %dx%d%s, %s%s, frames %d..%d (%lld%s), %s %s/, threads: %s\n", scene,
            how[0] ? how : method.name, o->res_x, o->res_y, rows, samples, photons, first, last,
            count, skipped, rn->names.photons_only ? "photon maps only, to" : "to",
            rn->names.photons_only ? rn->names.save_photons : dir, thr);
}

/* above this many frames --resume does not count the frames written
 * before (a stat per frame) for the opening line and the progress */
#define RESUME_COUNT_MAX 100000

/* what a run of frames opens before its first frame and closes after its
 * last (render_all) */
typedef struct {
    char dir[4096];            /* the frames' folder */
    size_t made, made_photons; /* the folders it made (make_dirs) */
    img_rgb ref;               /* --reference */
    stats_ctx sc;
} run_files;

/* the frames' folder and the photon folder made, the reference read and
 * the --stats file opened, every name the run writes checked to fit
 * first; 0, or 1 with the error said and nothing left behind */
static int open_run(const char *scene, const char *outdir, const run_opts *rn, run_files *rf,
                    err_ctx *e)
{
    char base[256], path[4200];
    if (outdir) {
        snprintf(rf->dir, sizeof rf->dir, "%s", outdir);
    } else {
        render_base_name(scene, base, sizeof base);
        snprintf(rf->dir, sizeof rf->dir, "%s", base); /* conventions: ./<base name>/ */
    }
    /* every name this run writes must fit, before anything is made */
    outdir_frame_path(path, sizeof path, "", INT_MIN, &rn->names, outdir_longest_ext());
    if (outdir_fits("-o", outdir ? outdir : base, path) ||
        (rn->names.save_photons &&
         outdir_fits("--save-photons", rn->names.save_photons, "/photons_-2147483648.phm")))
        return 1;
    if (rn->reference) {
        if (img_read_hdr(rn->reference, &rf->ref, e)) {
            say("error: ", e->msg);
            return 1;
        }
        rf->sc.ref = &rf->ref;
    }
    if (rf->sc.ref && (rf->sc.ref->w != rn->res_x || rf->sc.ref->h != rn->res_y)) {
        say_error("%s: the reference is %dx%d, the render %dx%d", rn->reference, rf->sc.ref->w,
                  rf->sc.ref->h, rn->res_x, rn->res_y);
        goto fail;
    }
    /* the folders, made and checked to take files before the first frame
     * renders */
    if (outdir_make("output directory", rf->dir, &rf->made) ||
        (rn->names.save_photons &&
         outdir_make("photon directory", rn->names.save_photons, &rf->made_photons))) {
        rf->made_photons = 0; /* outdir_make undid what it could */
        goto fail;
    }
    return 0;
fail:
    img_free(&rf->ref);
    outdir_undo(rf->dir, rf->made);
    outdir_undo(rn->names.save_photons, rf->made_photons);
    return 1;
}

/* the library's options for the run's frames */
static void frame_options(render_options *ro, const run_opts *rn, long threads, long seed,
                          progress *pg, stats_ctx *sc)
{
    memset(ro, 0, sizeof *ro);
    ro->threads = (int)threads;
    ro->seed = (unsigned long)seed;
    ro->progress = progress_update;
    ro->user = pg;
    /* the rows of --stats alone read each pass's image and estimate: without
     * it no pass resolves them */
    ro->on_pass = rn->stats ? on_pass : NULL;
    ro->pass_user = sc;
    ro->time_budget = rn->time_budget;
    ro->target_error = rn->target_error;
    ro->load_photons = rn->load_photons;
    ro->save_photons = rn->names.save_photons;
    ro->photons_only = rn->names.photons_only;
    ro->rows_given = rn->names.rows_given;
    ro->row_first = rn->names.row_first;
    ro->row_last = rn->names.row_last;
    ro->cancel = &interrupted;
}

/* the frame's files, as --format says; 0, or 1 with e set */
static int write_frame(const render_scene *s, const run_opts *rn, const char *dir,
                       const char *scene_abs, int f, const img_rgb *im, const img_rgb *err,
                       const render_frame_stats *st, long threads, long seed, err_ctx *e)
{
    char path[4200];
    img_meta meta;
    int fmt;
    frame_meta(&meta, s, scene_abs, f, st, render_threads((int)threads), seed);
    for (fmt = 0; fmt < IMG_FORMAT_COUNT; fmt++) {
        if (rn->names.format != FORMAT_BOTH && rn->names.format != fmt)
            continue;
        /* --error-image: first, so that the frame (what --resume looks
         * for) is written last */
        if (err && err->px) {
            outdir_file_path(path, sizeof path, dir, "error", f, &rn->names,
                             img_formats[fmt].ext);
            if (img_formats[fmt].write(path, err, &meta, e))
                return 1;
        }
        outdir_frame_path(path, sizeof path, dir, f, &rn->names, img_formats[fmt].ext);
        if (img_formats[fmt].write(path, im, &meta, e))
            return 1;
    }
    return 0;
}

/* RM_AUTO: what the pilot measured of each part, and what it kept */
static void say_auto(const render_scene *s)
{
    render_auto_part p;
    double sec = 0;
    int i, n = render_auto(s, -1, NULL, &sec);
    for (i = 0; i < n; i++) {
        char sites[96] = "";
        render_auto(s, i, &p, NULL);
        if (p.sites >= 0)
            snprintf(sites, sizeof sites, ", shows at %.0f %% of the caustic photons seen",
                     100 * p.sites);
        fprintf(stderr, "auto: %s: %.2f levels mean, %.1f at the 99th percentile%s: %s\n", p.what,
                p.mean, p.p99, sites, p.why);
    }
    if (n)
        fprintf(stderr, "auto: the pilot took %.3f s\n", sec);
}

/* -v: the leave-out analysis */
static void say_left_out(const render_scene *s)
{
    const char *what = NULL, *why = NULL;
    int i, n = render_left_out(s, 0, &what, &why);
    for (i = 0; i < n; i++) {
        render_left_out(s, i, &what, &why);
        fprintf(stderr, "left out: %s: %s\n", what, why);
    }
}

/* after the last frame: the interruption said, the --stats file closed,
 * the folders made undone on an error, the closing line; the run's
 * exit status from rc */
static int close_run(const run_opts *rn, run_files *rf, const progress *pg, long long written,
                     long long skipped, int rc)
{
    img_free(&rf->ref);
    if (interrupted) {
        fprintf(stderr,
                "%sinterrupted (%s): %lld frames written%s; the frame under way was not "
                "written; rerun with --resume to go on\n",
                pg && pg->tty ? "\n" : "", interrupted == SIGTERM ? "SIGTERM" : "SIGINT", written,
                skipped ? " (and some skipped as done)" : "");
        rc = 128 + interrupted;
    }
    if (rf->sc.csv && fclose(rf->sc.csv)) {
        say_error("%s: write error", rn->stats);
        rc = 1;
    }
    if (rc) {
        /* the folders this run made stay only if they hold something */
        outdir_undo(rf->dir, rf->made);
        outdir_undo(rn->names.save_photons, rf->made_photons);
    }
    if (!rc && !rn->quiet) {
        /* the closing line */
        char t[32];
        progress_hms(clk_now() - pg->start, t, sizeof t);
        fprintf(stderr, "done: %lld %s written%s in %.2f s (%s), in %s/\n", written,
                rn->names.photons_only ? "frames' photon maps"
                : written == 1         ? "frame"
                                       : "frames",
                skipped ? " (the others were there)" : "", clk_now() - pg->start, t,
                rn->names.photons_only ? rn->names.save_photons : rf->dir);
    }
    return rc;
}

static int render_all(render_scene *s, const char *scene, const char *outdir, int have_frames,
                      int fa, int fb, long threads, long seed, const run_opts *rn, err_ctx *e)
{
    run_files rf;
    char *scene_abs;
    int first, last, rc = 0;
    long long f, written = 0, skipped = 0, todo, count;
    progress pg;
    render_options ro;
    if (render_can_render(s, e)) {
        say("error: ", e->msg);
        return 1;
    }
    frame_range(s, have_frames, fa, fb, 1, &first, &last, e);
    count = (long long)last - first + 1;
    memset(&rf, 0, sizeof rf);
    if (open_run(scene, outdir, rn, &rf, e))
        return 1;
    todo = count;
    if (rn->resume && count <= RESUME_COUNT_MAX)
        for (todo = 0, f = first; f <= last; f++) {
            int done = outdir_frame_done(s, seed, rf.dir, (int)f, &rn->names, e);
            if (done < 0) { /* before the first frame: nothing of this run is left */
                outdir_say_mixed(e);
                return close_run(rn, &rf, NULL, 0, 0, 1);
            }
            todo += !done;
        }
    if (rn->stats) { /* opened last: a refused run leaves an earlier file as it was */
        rf.sc.csv = fopen(rn->stats, "w");
        if (!rf.sc.csv) {
            say_error("%s: cannot write: %s", rn->stats, strerror(errno));
            return close_run(rn, &rf, NULL, 0, 0, 1);
        }
        fprintf(rf.sc.csv,
                "frame,seconds,samples_per_pixel,rmse,relmse,lum_rel_err,estimated_relmse\n");
        if (fflush(rf.sc.csv) || ferror(rf.sc.csv)) {
            say_error("%s: cannot write: %s", rn->stats, strerror(errno ? errno : EIO));
            return close_run(rn, &rf, NULL, 0, 0, 1);
        }
    }
    memset(&pg, 0, sizeof pg);
    pg.count = todo;
    pg.tty = isatty(2);
    pg.quiet = rn->quiet;
    pg.start = clk_now();
    pg.e = e;
    frame_options(&ro, rn, threads, seed, &pg, &rf.sc);
    ro.cache = render_cache_new(); /* each frame's maps traced once per run */
    /* the frames say where their scene is (R_SCENE), within what img_meta holds */
    scene_abs = absolute_path(scene);
    if (scene_abs && strlen(scene_abs) >= sizeof((img_meta *)0)->item[0].value) {
        err_warn(e, "%s: the path is too long for the frames' metadata; they carry no R_SCENE",
                 scene_abs);
        free(scene_abs);
        scene_abs = NULL;
    }
    if (!ro.cache) {
        say_error("out of memory");
        rc = 1;
    } else if (!rn->quiet) {
        say_start(s, scene, rf.dir, first, last, todo, threads, rn);
        say_auto(s);
    }
    for (f = first; f <= last && !rc; f++) {
        img_rgb im, err;
        render_frame_stats st;
        int done;
        pg.frame = (int)f;
        pg.index = written;
        pg.frame_start = clk_now();
        pg.passes_start = 0;
        rf.sc.frame = (int)f;
        if (rn->resume &&
            (done = outdir_frame_done(s, seed, rf.dir, (int)f, &rn->names, e)) != 0) {
            if (done < 0) {
                outdir_say_mixed(e);
                rc = 1;
                break;
            }
            skipped++;
            if (!rn->quiet)
                fprintf(stderr, "frame %lld: already written, skipped (--resume)\n", f);
            continue;
        }
        if (interrupted)
            break;
        memset(&err, 0, sizeof err);
        ro.error_image = rn->error_image ? &err : NULL;
        if (render_frame(s, (int)f, &ro, &im, &st, progress_bad_pixel, &pg, e)) {
            if (interrupted)
                break;
            say(pg.tty ? "\nerror: " : "error: ", e->msg);
            rc = 1;
            break;
        }
        if (rn->names.photons_only) {
            if (!rn->quiet)
                fprintf(stderr,
                        "frame %lld: photon maps %.3f s (%ld global, %ld caustic photons) "
                        "written to %s\n",
                        f, st.photon_seconds, st.photons_global, st.photons_caustic,
                        rn->names.save_photons);
            img_free(&im);
            written++;
            pg.frames_time += clk_now() - pg.frame_start;
            continue;
        }
        rc = write_frame(s, rn, rf.dir, scene_abs, (int)f, &im, &err, &st, threads, seed, e);
        img_free(&im);
        img_free(&err);
        if (rc) {
            say(pg.tty ? "\nerror: " : "error: ", e->msg);
            break;
        }
        if (rf.sc.write_errno) { /* the frame is written; its --stats rows are not */
            say_error("%s%s: cannot write the rows of frame %lld: %s", pg.tty ? "\n" : "",
                      rn->stats, f, strerror(rf.sc.write_errno));
            rc = 1;
            break;
        }
        written++;
        pg.frames_time += clk_now() - pg.frame_start;
        if (rn->quiet)
            continue;
        progress_say_frame(&pg, f, &st);
        /* -v: the leave-out analysis, once, after the first frame (so that
         * a bad input stays one error line); frames say what they reuse */
        if (written == 1 && rn->verbose)
            say_left_out(s);
    }
    free(scene_abs);
    render_cache_free(ro.cache);
    return close_run(rn, &rf, &pg, written, skipped, rc);
}


/* -p: the OpenGL preview of frames first..last into DIR/preview/, PNG per
 * frame and one contact sheet */
static int preview_all(render_scene *s, const char *scene, const char *outdir, int have_frames,
                       int fa, int fb, int w, int h, int quiet, long every, err_ctx *e)
{
    char dir[4096], base[256], path[4200];
    int first, last, rc = 0;
    long long f, count, step;
    size_t made = 0;
    unsigned char *rgb8;
    ldr_sheet sh;
    render_preview *p = NULL;
    double t0 = clk_now();
    memset(&sh, 0, sizeof sh);
    frame_range(s, have_frames, fa, fb, 1, &first, &last, e);
    count = (long long)last - first + 1;
    step = ldr_sheet_step((long)count, every);
    render_base_name(scene, base, sizeof base);
    if (outdir_fits("-o", outdir ? outdir : base, "/preview/frame_-2147483648.png"))
        return 1;
    snprintf(dir, sizeof dir, "%s/preview", outdir ? outdir : base);
    rgb8 = malloc((size_t)w * h * 3);
    if (!rgb8) {
        say_error("out of memory");
        return 1;
    }
    if (outdir_make("preview directory", dir, &made)) {
        made = 0; /* outdir_make undid what it could */
        rc = 1;
        goto done;
    }
    p = render_preview_open(s, e);
    if (!p) {
        say("error: ", e->msg);
        rc = 1;
        goto done;
    }
    {
        /* too many frames for one sheet: the frames all the same */
        err_ctx se;
        err_init(&se, NULL, NULL);
        long long shown = (count + step - 1) / step;
        if (shown > 65500 /* rows of 8 thumbnails: past libjpeg's height anyway */ ||
            ldr_sheet_init(&sh, (int)shown, w, h, TM_SHEET_WIDTH, TM_SHEET_COLUMNS, &se) ||
            sh.h > 65500 /* libjpeg's limit */) {
            fprintf(stderr, "warning: no contact sheet: %s\n",
                    se.msg[0] ? se.msg : "it would be over 65500 pixels high");
            ldr_sheet_free(&sh);
            memset(&sh, 0, sizeof sh);
        }
    }
    for (f = first; f <= last && !rc && !interrupted; f++) {
        render_frame_file(path, sizeof path, dir, "frame", (int)f, ".png");
        if (render_preview_frame(p, (int)f, rgb8, e) || ldr_write_png(path, rgb8, w, h, e)) {
            say("error: ", e->msg);
            rc = 1;
        }
        if (sh.rgb && (f - first) % step == 0)
            ldr_sheet_put(&sh, (int)((f - first) / step), rgb8, w, h, (int)f);
    }
    if (!rc && !interrupted) {
        snprintf(path, sizeof path, "%s/sheet.jpg", dir);
        if (sh.rgb && ldr_write_jpeg(path, sh.rgb, sh.w, sh.h, TM_JPEG_QUALITY, e)) {
            say("error: ", e->msg);
            rc = 1;
        } else if (!quiet) {
            fprintf(stderr, "preview: frames %d to %d in %s (%.2f s, %.1f ms a frame)%s%s\n",
                    first, last, dir, clk_now() - t0, 1e3 * (clk_now() - t0) / (double)count,
                    sh.rgb ? ", contact sheet " : "", sh.rgb ? path : "");
        }
    }
    if (interrupted && !rc) {
        fprintf(stderr, "interrupted: preview stopped\n");
        rc = 128 + interrupted;
    }
done:
    if (rc)
        outdir_undo(dir, made);
    ldr_sheet_free(&sh);
    render_preview_close(p);
    free(rgb8);
    return rc;
}

/* scene's .cfg (none without a scene), then --set, over opt: -1, or the
 * exit status with the error said */
static int scene_cfg(const char *scene, const args_line *a, cfg_options *opt, err_ctx *e)
{
    char cfgpath[4096 + 8]; /* any path (-o refuses longer ones too) */
    int i;
    if (scene) {
        if (render_sibling(scene, ".cfg", cfgpath, sizeof cfgpath)) {
            err_record(e, "%s: the path is too long to name its .cfg", scene);
            say("error: ", e->msg);
            return 1;
        }
        if (cfg_load(opt, cfgpath, 0, e) < 0) {
            say("error: ", e->msg);
            return 1;
        }
    }
    for (i = 0; i < a->nsets; i++)
        if (cfg_set_arg(opt, a->sets[i], e)) {
            say("error: ", e->msg);
            return 2;
        }
    return -1;
}

/* the extensions no side output (--sheet, --stats) may have: frames'
 * (a frame's reader would take it for one) and the renderer's inputs' */
#define FRAME_EXT(id, ext, write, read, read_pfs, pfs_in) "." ext,
static const char *const input_or_frame_ext[] = {IMG_FORMATS(FRAME_EXT) ".3ds", ".3de", ".cfg",
                                                 ".phm", NULL};
#undef FRAME_EXT

/* does the side output `path` of option `what` clash with the run's files
 * (clash.h): the scene, its .3de and .cfg, default.cfg and the reference
 * as inputs, the frames of `frames` and the photon files of the photon
 * folders as the sequence?  1 with the error said */
static int side_output_clashes(const char *what, const char *path, const char *scene,
                               const char *reference, const char *frames,
                               const char *save_photons, const char *load_photons)
{
    char tde[4200] = "", cfg[4200] = "", why[4400];
    const char *inputs[7], *folders[4], *stems[4];
    int ni = 0, nf = 0;
    clash_run run;
    if (scene) {
        inputs[ni++] = scene;
        if (render_sibling(scene, ".3de", tde, sizeof tde) == 0)
            inputs[ni++] = tde;
        if (render_sibling(scene, ".cfg", cfg, sizeof cfg) == 0)
            inputs[ni++] = cfg;
    }
    inputs[ni++] = "default.cfg";
    if (reference)
        inputs[ni++] = reference;
    inputs[ni] = NULL;
    if (frames) {
        folders[nf] = frames;
        stems[nf++] = "frame_";
    }
    if (save_photons) {
        folders[nf] = save_photons;
        stems[nf++] = "photons_";
    }
    if (load_photons) {
        folders[nf] = load_photons;
        stems[nf++] = "photons_";
    }
    folders[nf] = stems[nf] = NULL;
    run.inputs = inputs;
    run.folders = folders;
    run.stems = stems;
    run.refused_ext = input_or_frame_ext;
    if (!clash_output(path, &run, why, sizeof why))
        return 0;
    say_error("%s %s: %s; it would be overwritten: name another file", what, path, why);
    return 1;
}

/* -t DIR (thesis sec. 4.1.2): ./r -t DIR [scene.3ds]; options from
 * default.cfg (in opt), the scene's .cfg (the scene named, else R_SCENE in
 * the first frame's header), then --set; the exit status */
static int tone_map(const args_line *a, cfg_options *opt, err_ctx *e)
{
    int n, rc;
    tm_params tp;
    char first[4200], from_frame[4200] = "";
    const char *tscene = a->scene;
    if (a->scene && !file_exists(a->scene)) {
        say_error("%s: no such scene file (-t DIR SCENE.3ds reads the .cfg "
                  "beside it)",
                  a->scene);
        return 1;
    }
    if (!a->scene) {
        err_ctx me;
        img_meta meta;
        const char *v;
        err_init(&me, NULL, NULL);
        /* a damaged or missing frame is tm_dir's to report */
        if (tm_first_frame(a->tonemap_dir, first, sizeof first, &me) == 0 &&
            img_read_meta(first, &meta, &me) == 0 && (v = img_meta_get(&meta, "R_SCENE"))) {
            snprintf(from_frame, sizeof from_frame, "%s", v);
            tscene = from_frame;
            if (!file_exists(tscene)) {
                fprintf(stderr,
                        "note: %s: the frames' scene %s is not there; its .cfg is "
                        "not read (name it: ./r -t DIR SCENE.3ds)\n",
                        first, tscene);
                tscene = NULL;
            }
        }
    }
    if ((rc = scene_cfg(tscene, a, opt, e)) >= 0)
        return rc;
    if (a->sheet &&
        side_output_clashes("--sheet", a->sheet, tscene, NULL, a->tonemap_dir, NULL, NULL))
        return 2;
    if (a->sheet && clash_tone_mapped(a->sheet, a->tonemap_dir)) {
        say_error("--sheet %s: the JPEG that -t writes for a frame in %s/; it would be "
                  "overwritten: choose another name",
                  a->sheet, a->tonemap_dir);
        return 2;
    }
    tm_params_thesis(&tp);
    tp.mode = opt->tone_mapper; /* TONE_MAPPER_* = TM_* (checked above) */
    tp.gamma = opt->gamma_correction;
    tp.exposure = opt->exposure;
    tp.srgb = opt->output_encoding == OUTPUT_ENCODING_SRGB;
    tp.per_frame = opt->tone_curve == TONE_CURVE_FRAME;
    tp.all_pixels = opt->tone_adaptation == TONE_ADAPT_ALL;
    tp.percentile = opt->tone_max_percentile;
    tp.linear = opt->tone_operator == TONE_OPERATOR_LINEAR;
    tp.sheet_every = a->sheet_every;
    tp.jpeg_hold = opt->jpeg_hold;
    n = tm_dir(a->tonemap_dir, &tp, a->sheet, e);
    if (n < 0 || e->failed) {
        /* a damaged frame: the others were converted all the same */
        say("error: ", e->msg);
        if (n > 0 && !a->quiet)
            fprintf(stderr, "%s: %d other frames tone-mapped to JPEG\n", a->tonemap_dir, n);
        return say_told(e, 1);
    }
    if (!a->quiet)
        fprintf(stderr, "%s: %d frames tone-mapped to JPEG (%s)\n", a->tonemap_dir, n,
                tp.linear ? (tp.per_frame ? "linear exposure by each frame's white level"
                                          : "linear exposure by the frames' white level")
                : opt->tone_mapper == TONE_MAPPER_BUILTIN ||
                        (opt->tone_mapper == TONE_MAPPER_AUTO && !tm_pfstools_available())
                    ? (tp.per_frame ? "built-in Drago 2003, a curve per frame"
                                    : "built-in Drago 2003, one curve for all frames")
                    : "pfstools: pfstmo_drago03, a curve per frame");
    return say_told(e, 0);
}

/* --join DIR: the exit status */
static int join(const args_line *a, err_ctx *e)
{
    int n;
    if (a->scene || a->tonemap_dir) {
        say_error("--join takes a directory of parts only");
        return 2;
    }
    n = render_join_rows(a->join_dir, e);
    if (n < 0) {
        say("error: ", e->msg);
        return say_told(e, 1);
    }
    if (!a->quiet)
        fprintf(stderr, "%s: %d frames joined from their rows\n", a->join_dir, n);
    return say_told(e, 0);
}

/* the scene's .cfg, --set and --format over opt: -1, or the exit status
 * with the error said */
static int scene_options(const args_line *a, cfg_options *opt, err_ctx *e)
{
    char format_set[64];
    int rc = scene_cfg(a->scene, a, opt, e);
    if (rc >= 0)
        return rc;
    if (a->format) {
        snprintf(format_set, sizeof format_set, "output_format=%s", a->format);
        if (cfg_set_arg(opt, format_set, e)) {
            say("error: ", e->msg);
            return 2;
        }
    }
    return -1;
}

/* the run's options, as the command line and opt give them */
static void run_opts_of(const args_line *a, const cfg_options *opt, run_opts *rn)
{
    memset(rn, 0, sizeof *rn);
    rn->reference = a->reference;
    rn->stats = a->stats;
    rn->load_photons = a->load_photons;
    rn->names.save_photons = a->save_photons;
    rn->names.photons_only = a->photons_only;
    rn->time_budget = a->time_budget;
    rn->target_error = a->target_error;
    rn->error_image = a->error_image;
    rn->resume = a->resume;
    rn->names.rows_given = a->rows_given;
    rn->names.row_first = a->row_first;
    rn->names.row_last = a->row_last;
    rn->verbose = a->verbose;
    rn->quiet = a->quiet;
    rn->res_x = opt->res_x;
    rn->res_y = opt->res_y;
    rn->names.height = opt->res_y;
    rn->pixel_samples = opt->pixel_samples;
    rn->names.format = opt->output_format;
    rn->opt = opt;
}

/* a render's --stats must not land on its inputs or its sequence, nor
 * its frames on the --reference they are compared with: 1 with the
 * error said */
static int output_clashes(const args_line *a)
{
    char base[256];
    const char *frames = a->outdir;
    if (!frames) {
        render_base_name(a->scene, base, sizeof base); /* conventions: ./<base name>/ */
        frames = base;
    }
    if (a->stats && side_output_clashes("--stats", a->stats, a->scene, a->reference, frames,
                                        a->save_photons, a->load_photons))
        return 1;
    if (a->reference && clash_in_sequence(a->reference, frames, "frame_")) {
        say_error("--reference %s: a frame of the sequence this run writes into %s/; it "
                  "would be overwritten: compare with a copy elsewhere",
                  a->reference, frames);
        return 1;
    }
    return 0;
}

/* frames, the preview or the photon maps of the loaded scene s (freed
 * here): the exit status */
static int run(render_scene *s, const args_line *a, const cfg_options *opt, err_ctx *e)
{
    int rc;
    render_method method;
    run_opts rn;
    run_opts_of(a, opt, &rn);
    if (rn.names.rows_given && rn.reference) {
        say_error("--reference compares whole frames; it does not go with "
                  "--rows");
        render_free(s);
        return 2;
    }
    if (rn.names.rows_given && rn.names.row_last >= opt->res_y) {
        say_error("--rows %d:%d: the frame has rows 0 to %d (res_y %d)", rn.names.row_first,
                  rn.names.row_last, opt->res_y - 1, opt->res_y);
        render_free(s);
        return 2;
    }
    if (!a->preview && output_clashes(a)) {
        render_free(s);
        return 2;
    }
    catch_signals();
    if (a->preview) {
        rc = preview_all(s, a->scene, a->outdir, a->have_frames, a->fa, a->fb, opt->res_x,
                         opt->res_y, rn.quiet, a->sheet_every, e);
        render_free(s);
        return say_told(e, rc);
    }
    render_idle_options(s, e);
    if (opt->max_radiance > 0)
        err_note(e, "max_radiance %g clamps path radiance: the image is biased",
                 opt->max_radiance);
    if (rn.names.photons_only && !rn.names.save_photons) {
        say_error("--photons-only needs --save-photons DIR");
        render_free(s);
        return 2;
    }
    render_method_of(s, &method);
    if (rn.names.photons_only && !method.photon_maps) {
        /* a farm script runs both steps whatever the mode */
        err_note(e, "%s reads no photon maps; --photons-only has nothing to do", method.name);
        render_free(s);
        return 0;
    }
    rc = render_all(s, a->scene, a->outdir, a->have_frames, a->fa, a->fb, a->threads, a->seed,
                    &rn, e);
    render_free(s);
    return say_told(e, rc);
}

/* --photon-frames and --info: the exit status */
static int report(render_scene *s, const args_line *a, err_ctx *e)
{
    int rc;
    if (a->photon_frames) {
        /* for farm scripts: "LO HI", the frames whose maps -f A:B reads;
         * nothing for modes without photon maps */
        int lo, hi, plo, phi;
        frame_range(s, a->have_frames, a->fa, a->fb, 0, &lo, &hi, e);
        if (render_photon_frames(s, lo, hi, &plo, &phi))
            printf("%d %d\n", plo, phi);
        render_free(s);
        return fflush(stdout) || ferror(stdout) ? 1 : 0;
    }
    render_idle_options(s, e);
    rc = render_info_json(s, stdout, a->have_frames, a->fa, a->fb, e);
    render_free(s);
    if (rc || fflush(stdout) || ferror(stdout)) {
        say("error: ", e->msg[0] ? e->msg : "cannot write the report");
        return say_told(e, 1);
    }
    return say_told(e, 0);
}

int main(int argc, char **argv)
{
    args_line a;
    cfg_options opt;
    err_ctx e;
    render_scene *s;
    render_load_options lo;
    int rc;

    err_init(&e, say_warning, NULL);
    e.note = say_note;
    /* past a file size limit (ulimit -f) a write fails with EFBIG and takes
     * the error path (one message, the temporary removed) instead of the
     * signal killing the process with a partial temporary left behind */
    signal(SIGXFSZ, SIG_IGN);
    rc = args_parse(argc, argv, &a);
    if (rc >= 0)
        return rc;
    if (a.quiet)
        e.note = NULL; /* warnings and errors only */
    cfg_defaults(&opt);
    if (cfg_load(&opt, "default.cfg", 0, &e) < 0) {
        say("error: ", e.msg);
        return 1;
    }
    if (a.join_dir)
        return join(&a, &e);
    if (a.tonemap_dir)
        return tone_map(&a, &opt, &e);
    if (a.sheet) {
        say_error("--sheet goes with -t DIR");
        return 2;
    }
    if (a.sheet_every && !a.preview) {
        say_error(
            "--sheet-every goes with -t DIR --sheet F.jpg or with -p (their contact sheets)");
        return 2;
    }
    if (!a.scene) {
        args_usage(stderr);
        return 2;
    }
    rc = scene_options(&a, &opt, &e);
    if (rc >= 0)
        return rc;
    memset(&lo, 0, sizeof lo);
    lo.camera = a.camera;
    lo.no_leave_out = a.no_leave_out;
    lo.target_error = a.target_error;
    lo.threads = (int)a.threads;
    lo.cancel = &interrupted;
    if (render_load(a.scene, &opt, &lo, &s, &e)) {
        say("error: ", e.msg);
        return 1;
    }
    if (a.photon_frames || a.info)
        return report(s, &a, &e);
    return run(s, &a, &opt, &e);
}
