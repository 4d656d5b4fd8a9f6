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
#include "err.h"
#include "render.h"
#include "tm.h"

#define MAX_SETS 256

/* The one mutable global: a signal handler can reach nothing else.  Set by
 * SIGINT and SIGTERM; the library polls it between rows and abandons the
 * frame, and the driver stops after the frames already written. */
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
    /* once: a second Ctrl-C kills at once (photon tracing does not poll) */
    sa.sa_flags = SA_RESETHAND;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

/* the warnings past ERR_WARN_SHOWN were counted only: one closing line
 * says how many there were (err_warn said "further warnings are not
 * shown" at the first of them); returns rc */
static int told(const err_ctx *e, int rc)
{
    if (e->nwarn > ERR_WARN_SHOWN)
        fprintf(stderr, "warning: %d warnings in all, of which the first %d were shown\n",
                e->nwarn, ERR_WARN_SHOWN);
    return rc;
}

static int file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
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

/* Messages carry names from the files (objects, materials, nodes) and
 * paths: bytes that are not printable ASCII or valid UTF-8 (control
 * characters, Latin-1, damage) are written as \xNN, so that no file can
 * move the cursor, clear the terminal or break a log's encoding. */
static void put_escaped(FILE *o, const char *text)
{
    const unsigned char *s = (const unsigned char *)text;
    while (*s) {
        int n = *s >= 0x80 ? utf8_len(s) : 0;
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
static void say(const char *lead, const char *msg)
{
    fputs(lead, stderr);
    put_escaped(stderr, msg);
    fputc('\n', stderr);
}

#if defined(__GNUC__)
__attribute__((format(printf, 1, 2)))
#endif
static void say_error(const char *fmt, ...)
{
    char buf[ERR_MSG_MAX + 4200];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    say("error: ", buf);
}

static void print_warning(void *user, const char *msg)
{
    (void)user;
    say("warning: ", msg);
}

static void print_note(void *user, const char *msg)
{
    (void)user;
    say("note: ", msg);
}

typedef struct {
    FILE *csv;             /* --stats */
    const img_rgb *ref;    /* --reference */
    int frame;
} stats_ctx;

/* after each pass: a row of the error against the reference */
static int on_pass(void *user, const img_rgb *im, int passes, double seconds)
{
    stats_ctx *c = user;
    rd_error er;
    if (!c->csv)
        return 0;
    if (c->ref && rd_compare(im, c->ref, &er) == 0)
        fprintf(c->csv, "%d,%.6f,%d,%.9g,%.9g,%.9g\n", c->frame, seconds, passes, er.rmse,
                er.relmse, er.lum_rel);
    else
        fprintf(c->csv, "%d,%.6f,%d,,,\n", c->frame, seconds, passes);
    fflush(c->csv);
    return 0;
}

typedef struct {
    int frame;            /* the frame under way */
    long long index, count; /* it is the index-th (from 0) of the count this run renders */
    int tty, quiet;
    double start;         /* of the whole run */
    double frame_start;   /* of the frame under way */
    double passes_start;  /* when its passes began, after its photon maps; 0: not yet */
    double frames_time;   /* seconds of the frames finished */
    int tenths;           /* not a terminal: the last tenth of the run printed */
    double last_print;
    err_ctx *e;           /* bad pixels are warnings, counted after ERR_WARN_SHOWN */
} progress;

static double wall(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static void hms(double s, char *buf, size_t n)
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
static void on_progress(void *user, double fraction)
{
    progress *p = user;
    double t = wall(), done = p->index + fraction, rem;
    char a[32], b[48];
    int tenth, known;
    if (fraction <= 0 && p->passes_start <= 0)
        p->passes_start = t; /* the passes begin */
    if (p->quiet || p->count < 1)
        return;
    hms(t - p->start, a, sizeof a);
    known = remaining(p, fraction, t, &rem);
    if (known)
        hms(rem, b, sizeof b);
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

static void on_bad_pixel(void *user, int x, int y, const float *px)
{
    progress *p = user;
    if (p->tty && p->e->nwarn <= ERR_WARN_SHOWN)
        fputc('\n', stderr); /* off the progress line */
    err_warn(p->e, "frame %d: pixel (%d, %d) is (%g, %g, %g); written as 0", p->frame, x, y,
             px[0], px[1], px[2]);
}

/* mkdir -p; *made gets the length of the first folder it made (0: it
 * made none), for undo_dirs */
static int make_dirs(const char *path, size_t *made)
{
    char buf[4096];
    size_t i, n = strlen(path);
    *made = 0;
    if (n >= sizeof buf) {
        errno = ENAMETOOLONG;
        return -1;
    }
    memcpy(buf, path, n + 1);
    for (i = 1; i <= n; i++)
        if (buf[i] == '/' || buf[i] == 0) {
            char c = buf[i];
            buf[i] = 0;
            if (mkdir(buf, 0777) == 0) {
                if (!*made)
                    *made = i;
            } else if (errno != EEXIST) {
                return -1;
            }
            buf[i] = c;
        }
    return 0;
}

/* after an error: the folders of path that make_dirs made (made > 0)
 * are removed again, deepest first, as long as they are empty */
static void undo_dirs(const char *path, size_t made)
{
    char buf[4096];
    char *slash;
    if (!path || !made || strlen(path) >= sizeof buf)
        return;
    snprintf(buf, sizeof buf, "%s", path);
    while (strlen(buf) >= made && rmdir(buf) == 0 && (slash = strrchr(buf, '/')) != NULL)
        *slash = 0;
}

/* dir takes files: a probe made and removed (access() says yes to root
 * on a read-only file system or a folder like /sys) */
static int dir_writable(const char *dir)
{
    char probe[4200];
    int fd, tries;
    for (tries = 0; tries < 2; tries++) {
        snprintf(probe, sizeof probe, "%s/.r-probe.%ld", dir, (long)getpid());
        fd = open(probe, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
        if (fd >= 0) {
            close(fd);
            unlink(probe);
            return 0;
        }
        if (errno != EEXIST)
            return -1;
        unlink(probe); /* a probe a killed run with this pid left */
    }
    return -1;
}

/* the longest path a run writes into dir: dir + longest (a frame name of
 * the longest number, "/frame_-2147483648...") and its temporary's
 * ".NAME.PID-999.tmp"; 0 when it fits in PATH_CHARS, else 1 with the error
 * said, before anything is made */
#define PATH_CHARS 4095
#define TMP_CHARS 18
static int path_fits(const char *option, const char *dir, const char *longest)
{
    size_t n = strlen(dir), need = n + strlen(longest) + TMP_CHARS;
    if (need <= PATH_CHARS)
        return 0;
    say_error("%s: a path of %zu characters: the files it would hold (%s) would pass the %d "
              "characters a path may have", option, n, longest, PATH_CHARS);
    return 1;
}

typedef struct {
    const char *reference, *stats, *load_photons, *save_photons;
    int photons_only;
    double time_budget;
    int res_x, res_y, pixel_samples;
    int format;           /* FORMAT_* */
    int resume;           /* --resume: frames already written are skipped */
    int rows_given, row_first, row_last; /* --rows A:B */
    const cfg_options *opt; /* the options after the .cfg files and --set */
    int verbose, quiet;     /* -v: the leave-out lines too; -q: warnings and errors only */
} run_opts;

/* where frame f (or its rows part) goes: DIR/frame_NNNN.EXT, or
 * DIR/frame_NNNN.rows_A-B_of_H.EXT for --rows A:B of a frame H rows high
 * (rd_frame_file: frame -1 is frame_-0001) */
static void frame_path(char *out, size_t n, const char *dir, int f, const run_opts *rn,
                       const char *ext)
{
    char rest[96];
    if (rn->rows_given)
        snprintf(rest, sizeof rest, ".rows_%d-%d_of_%d.%s", rn->row_first, rn->row_last,
                 rn->res_y, ext);
    else
        snprintf(rest, sizeof rest, ".%s", ext);
    rd_frame_file(out, n, dir, "frame", f, rest);
}

/* --resume: every file this run would write for frame f is there already
 * (frames are renamed into place only when complete, so an existing one
 * is whole) */
static int frame_done(const char *dir, int f, const run_opts *rn)
{
    char path[4200];
    if (rn->rows_given) { /* a part is done too once ./r --join made the frame of it */
        run_opts whole = *rn;
        whole.rows_given = 0;
        if (frame_done(dir, f, &whole))
            return 1;
    }
    if (rn->photons_only) {
        rd_frame_file(path, sizeof path, rn->save_photons, "photons", f, ".phm");
        return file_exists(path);
    }
    if (rn->format != FORMAT_EXR) {
        frame_path(path, sizeof path, dir, f, rn, "hdr");
        if (!file_exists(path))
            return 0;
    }
    if (rn->format != FORMAT_HDR) {
        frame_path(path, sizeof path, dir, f, rn, "exr");
        if (!file_exists(path))
            return 0;
    }
    return 1;
}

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
static void frame_range(const rd_scene *s, int have_frames, int fa, int fb, int warn,
                        int *first, int *last, err_ctx *e)
{
    int a, b;
    rd_frames(s, &a, &b);
    *first = have_frames ? fa : a;
    *last = have_frames ? fb : b;
    if (!warn || !have_frames)
        return;
    if (fb > b)
        err_warn(e, "-f %d:%d goes past the animation's last frame, %d (it has frames %d to %d); "
                 "frames %d to %d are rendered all the same, the tracks holding their last keys "
                 "unless they loop", fa, fb, b, a, b, fa > b ? fa : b + 1, fb);
    if (fa < a)
        err_warn(e, "-f %d:%d starts before the animation's first frame, %d (it has frames %d to "
                 "%d); frames %d to %d are rendered all the same, the tracks holding their first "
                 "keys unless they loop", fa, fb, a, a, b, fa, fb < a ? fb : a - 1);
}

/* samples per pixel a frame got: its paths in RM_PATH_TRACING (fewer than
 * path_samples after --time-budget), else pixel_samples */
static int frame_samples(const run_opts *rn, const rd_frame_stats *st)
{
    return rn->opt->render_mode == RM_PATH_TRACING ? st->passes : st->passes * rn->pixel_samples;
}

static int photon_mode(const cfg_options *o)
{
    return o->render_mode == RM_MONTE_CARLO_FAST || o->render_mode == RM_MONTE_CARLO;
}

/* what a frame carries (doc/manual.md, "Frame metadata"); R_SCENE and
 * R_BACKGROUND are read back by tone mapping */
static void frame_meta(img_meta *m, const rd_scene *s, const run_opts *rn, const char *scene_abs,
                       int f, const rd_frame_stats *st, int threads, long seed)
{
    const cfg_options *o = rn->opt;
    const char *cam = rd_camera_name(s);
    double bg[3];
    memset(m, 0, sizeof *m);
    img_meta_set(m, "SOFTWARE", "r %s", RD_VERSION);
    if (scene_abs)
        img_meta_set(m, "R_SCENE", "%s", scene_abs);
    img_meta_set(m, "R_FRAME", "%d", f);
    img_meta_set(m, "R_MODE", "%s", cfg_enum_name("render_mode", o->render_mode));
    img_meta_set(m, "R_PROFILE", "%s", cfg_enum_name("profile", o->profile));
    img_meta_set(m, "R_RESOLUTION", "%dx%d", o->res_x, o->res_y);
    img_meta_set(m, "R_SAMPLES", "%d", frame_samples(rn, st));
    if (photon_mode(o))
        img_meta_set(m, "R_PHOTONS", "global %ld stored, %ld emitted; caustic %ld stored, %ld "
                     "emitted", st->photons_global, st->emitted_global, st->photons_caustic,
                     st->emitted_caustic);
    img_meta_set(m, "R_SEED", "%ld", seed);
    img_meta_set(m, "R_RENDER_SECONDS", "%.3f", st->seconds);
    img_meta_set(m, "R_THREADS", "%d", threads);
    img_meta_set(m, "R_CAMERA", "%s", cam ? cam : "(default)");
    rd_background(s, f, bg);
    img_meta_set(m, "R_BACKGROUND", "%.9g %.9g %.9g", bg[0], bg[1], bg[2]);
    img_meta_set(m, "R_WHITE", "%.9g", rd_white(s, f, (unsigned long)seed));
}

/* the opening line: what this run renders, how and where */
static void say_start(const char *scene, const char *dir, int first, int last, long long todo,
                      long threads, const run_opts *rn)
{
    const cfg_options *o = rn->opt;
    int n = rd_threads((int)threads);
    long long count = (long long)last - first + 1;
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    char samples[64], thr[64], rows[64] = "", photons[96] = "", skipped[64] = "";
    if (o->render_mode == RM_PATH_TRACING)
        snprintf(samples, sizeof samples, "%d path%s per pixel", o->path_samples,
                 o->path_samples == 1 ? "" : "s");
    else
        snprintf(samples, sizeof samples, "%d sample%s per pixel", o->pixel_samples,
                 o->pixel_samples == 1 ? "" : "s");
    if (threads == 0 && n == cores)
        snprintf(thr, sizeof thr, "all %d cores", n);
    else
        snprintf(thr, sizeof thr, "%d thread%s", n, n == 1 ? "" : "s");
    if (rn->rows_given)
        snprintf(rows, sizeof rows, " (rows %d..%d)", rn->row_first, rn->row_last);
    if (photon_mode(o))
        snprintf(photons, sizeof photons, ", photons %d global + %d caustic", o->max_photon_count,
                 o->max_caustic_photon_count);
    if (todo < count)
        snprintf(skipped, sizeof skipped, "; %lld written before", count - todo);
    fprintf(stderr, "render: %s, %s, %dx%d%s, %s%s, frames %d..%d (%lld%s), %s %s/, threads: %s\n",
            scene, cfg_enum_name("render_mode", o->render_mode), o->res_x, o->res_y, rows,
            samples, photons, first, last, count, skipped,
            rn->photons_only ? "photon maps only, to" : "to",
            rn->photons_only ? rn->save_photons : dir, thr);
}

/* the folder `dir` for a run's files: made (mkdir -p) and checked to take
 * files before anything renders; *made as make_dirs sets it.  0, or 1
 * with the error said */
static int out_dir(const char *what, const char *dir, size_t *made)
{
    if (make_dirs(dir, made)) {
        say_error("%s: cannot create the %s: %s", dir, what, strerror(errno));
        return 1;
    }
    if (dir_writable(dir)) {
        say_error("%s: cannot write into the %s: %s", dir, what, strerror(errno));
        undo_dirs(dir, *made);
        return 1;
    }
    return 0;
}

/* above this many frames --resume does not count the frames written
 * before (a stat per frame) for the opening line and the progress */
#define RESUME_COUNT_MAX 100000

static int render_all(rd_scene *s, const char *scene, const char *outdir, int have_frames, int fa,
                      int fb, long threads, long seed, const run_opts *rn, err_ctx *e)
{
    img_rgb ref;
    stats_ctx sc;
    char dir[4096], base[256], path[4200], *scene_abs;
    int first, last, rc = 0;
    long long f, written = 0, skipped = 0, todo, count;
    size_t made = 0, made_photons = 0;
    progress pg;
    rd_render_options ro;
    if (rd_can_render(s, e)) {
        say("error: ", e->msg);
        return 1;
    }
    frame_range(s, have_frames, fa, fb, 1, &first, &last, e);
    count = (long long)last - first + 1;

    if (outdir) {
        snprintf(dir, sizeof dir, "%s", outdir);
    } else {
        rd_base_name(scene, base, sizeof base);
        snprintf(dir, sizeof dir, "%s", base); /* conventions: ./<base name>/ */
    }
    /* every name this run writes must fit, before anything is made */
    frame_path(path, sizeof path, "", INT_MIN, rn, "hdr");
    if (path_fits("-o", outdir ? outdir : base, path) ||
        (rn->save_photons && path_fits("--save-photons", rn->save_photons, "/photons_-2147483648.phm")))
        return 1;
    memset(&sc, 0, sizeof sc);
    memset(&ref, 0, sizeof ref);
    if (rn->reference) {
        if (img_read_hdr(rn->reference, &ref, e)) {
            say("error: ", e->msg);
            return 1;
        }
        sc.ref = &ref;
    }
    if (sc.ref && (sc.ref->w != rn->res_x || sc.ref->h != rn->res_y)) {
        say_error("%s: the reference is %dx%d, the render %dx%d", rn->reference, sc.ref->w,
                  sc.ref->h, rn->res_x, rn->res_y);
        img_free(&ref);
        return 1;
    }
    /* the folders, made and checked to take files before the first frame
     * renders */
    if (out_dir("output directory", dir, &made) ||
        (rn->save_photons && out_dir("photon directory", rn->save_photons, &made_photons))) {
        undo_dirs(dir, made);
        img_free(&ref);
        return 1;
    }
    if (rn->stats) {
        sc.csv = fopen(rn->stats, "w");
        if (!sc.csv) {
            say_error("%s: cannot write: %s", rn->stats, strerror(errno));
            img_free(&ref);
            undo_dirs(dir, made);
            undo_dirs(rn->save_photons, made_photons);
            return 1;
        }
        fprintf(sc.csv, "frame,seconds,samples_per_pixel,rmse,relmse,lum_rel_err\n");
    }
    todo = count;
    if (rn->resume && count <= RESUME_COUNT_MAX)
        for (todo = 0, f = first; f <= last; f++)
            todo += !frame_done(dir, (int)f, rn);
    memset(&pg, 0, sizeof pg);
    pg.count = todo;
    pg.tty = isatty(2);
    pg.quiet = rn->quiet;
    pg.start = wall();
    pg.e = e;
    memset(&ro, 0, sizeof ro);
    ro.threads = (int)threads;
    ro.seed = (unsigned long)seed;
    ro.progress = on_progress;
    ro.user = &pg;
    ro.on_pass = on_pass;
    ro.pass_user = &sc;
    ro.time_budget = rn->time_budget;
    ro.load_photons = rn->load_photons;
    ro.save_photons = rn->save_photons;
    ro.photons_only = rn->photons_only;
    ro.rows_given = rn->rows_given;
    ro.row_first = rn->row_first;
    ro.row_last = rn->row_last;
    ro.cancel = &interrupted;
    ro.cache = rd_cache_new(); /* each frame's maps traced once per run */
    /* the frames say where their scene is (R_SCENE), within what img_meta holds */
    scene_abs = absolute_path(scene);
    if (scene_abs && strlen(scene_abs) >= sizeof ((img_meta *)0)->item[0].value) {
        err_warn(e, "%s: the path is too long for the frames' metadata; they carry no R_SCENE",
                 scene_abs);
        free(scene_abs);
        scene_abs = NULL;
    }
    if (!ro.cache) {
        say_error("out of memory");
        rc = 1;
    } else if (!rn->quiet) {
        say_start(scene, dir, first, last, todo, threads, rn);
    }
    for (f = first; f <= last && !rc; f++) {
        img_rgb im;
        img_meta meta;
        rd_frame_stats st;
        pg.frame = (int)f;
        pg.index = written;
        pg.frame_start = wall();
        pg.passes_start = 0;
        sc.frame = (int)f;
        if (rn->resume && frame_done(dir, (int)f, rn)) {
            skipped++;
            if (!rn->quiet)
                fprintf(stderr, "frame %lld: already written, skipped (--resume)\n", f);
            continue;
        }
        if (interrupted)
            break;
        if (rd_render_frame(s, (int)f, &ro, &im, &st, on_bad_pixel, &pg, e)) {
            if (interrupted)
                break;
            say(pg.tty ? "\nerror: " : "error: ", e->msg);
            rc = 1;
            break;
        }
        if (rn->photons_only) {
            if (!rn->quiet)
                fprintf(stderr, "frame %lld: photon maps %.3f s (%ld global, %ld caustic photons) "
                                "written to %s\n", f, st.photon_seconds, st.photons_global,
                        st.photons_caustic, rn->save_photons);
            img_free(&im);
            written++;
            pg.frames_time += wall() - pg.frame_start;
            continue;
        }
        frame_meta(&meta, s, rn, scene_abs, (int)f, &st, rd_threads((int)threads), seed);
        if (rn->format != FORMAT_EXR) {
            frame_path(path, sizeof path, dir, (int)f, rn, "hdr");
            if (img_write_hdr_meta(path, &im, &meta, e))
                rc = 1;
        }
        if (!rc && rn->format != FORMAT_HDR) {
            frame_path(path, sizeof path, dir, (int)f, rn, "exr");
            if (img_write_exr_meta(path, &im, &meta, e))
                rc = 1;
        }
        img_free(&im);
        if (rc) {
            say(pg.tty ? "\nerror: " : "error: ", e->msg);
            break;
        }
        written++;
        pg.frames_time += wall() - pg.frame_start;
        if (rn->quiet)
            continue;
        /* conventions: one line per frame, also when stderr is no terminal */
        fprintf(stderr, "%sframe %lld: %.3f s, %ld rays, %.0f rays/s, %ld shadow rays, %ld "
                        "triangle tests, %d samples per pixel",
                pg.tty ? "\r" : "", f, st.seconds, st.rays,
                st.seconds > st.photon_seconds ? st.rays / (st.seconds - st.photon_seconds) : 0.0,
                st.shadow_rays, st.tests, frame_samples(rn, &st));
        if (st.photon_seconds > 0 || st.maps_traced)
            fprintf(stderr, ", photon maps %.3f s (%ld global, %ld caustic photons; %ld and %ld "
                            "emitted; %d frames' maps made)",
                    st.photon_seconds, st.photons_global, st.photons_caustic, st.emitted_global,
                    st.emitted_caustic, st.maps_traced);
        if (st.maps_source != f)
            fprintf(stderr, ", left out: tracing this frame's photon maps (nothing that affects "
                            "light moved since frame %d, whose maps serve)", st.maps_source);
        fprintf(stderr, "%s\n", st.nonfinite ? ", non-finite pixels replaced" : "");
        if (written == 1 && rn->verbose) {
            /* -v: the leave-out analysis, once, after the first frame (so
             * that a bad input stays one error line); frames say what they
             * reuse */
            const char *what = NULL, *why = NULL;
            int i, n = rd_left_out(s, 0, &what, &why);
            for (i = 0; i < n; i++) {
                rd_left_out(s, i, &what, &why);
                fprintf(stderr, "left out: %s: %s\n", what, why);
            }
        }
    }
    img_free(&ref);
    free(scene_abs);
    rd_cache_free(ro.cache);
    if (interrupted) {
        fprintf(stderr, "%sinterrupted (%s): %lld frames written%s; the frame under way was not "
                        "written; rerun with --resume to go on\n",
                pg.tty ? "\n" : "", interrupted == SIGTERM ? "SIGTERM" : "SIGINT", written,
                skipped ? " (and some skipped as done)" : "");
        rc = 128 + interrupted;
    }
    if (sc.csv && fclose(sc.csv)) {
        say_error("%s: write error", rn->stats);
        rc = 1;
    }
    if (rc) {
        /* the folders this run made stay only if they hold something */
        undo_dirs(dir, made);
        undo_dirs(rn->save_photons, made_photons);
    }
    if (!rc && !rn->quiet) {
        /* the closing line */
        char t[32];
        hms(wall() - pg.start, t, sizeof t);
        fprintf(stderr, "done: %lld %s written%s in %.2f s (%s), in %s/\n", written,
                rn->photons_only ? "frames' photon maps" : written == 1 ? "frame" : "frames",
                skipped ? " (the others were there)" : "", wall() - pg.start, t,
                rn->photons_only ? rn->save_photons : dir);
    }
    return rc;
}

/* -p: the OpenGL preview of frames first..last into DIR/preview/, PNG per
 * frame and one contact sheet */
static int preview_all(rd_scene *s, const char *scene, const char *outdir, int have_frames,
                       int fa, int fb, int w, int h, int quiet, err_ctx *e)
{
    char dir[4096], base[256], path[4200];
    int first, last, rc = 0;
    long long f, count;
    size_t made = 0;
    unsigned char *rgb8;
    img_sheet sh;
    rd_preview *p;
    double t0 = wall();
    memset(&sh, 0, sizeof sh);
    frame_range(s, have_frames, fa, fb, 1, &first, &last, e);
    count = (long long)last - first + 1;
    rd_base_name(scene, base, sizeof base);
    if (path_fits("-o", outdir ? outdir : base, "/preview/frame_-2147483648.png"))
        return 1;
    snprintf(dir, sizeof dir, "%s/preview", outdir ? outdir : base);
    rgb8 = malloc((size_t)w * h * 3);
    if (!rgb8) {
        say_error("out of memory");
        return 1;
    }
    if (out_dir("preview directory", dir, &made)) {
        free(rgb8);
        return 1;
    }
    p = rd_preview_open(s, e);
    if (!p) {
        say("error: ", e->msg);
        undo_dirs(dir, made);
        free(rgb8);
        return 1;
    }
    {
        /* too many frames for one sheet: the frames all the same */
        err_ctx se;
        err_init(&se, NULL, NULL);
        if (count > 65500 /* rows of 8 thumbnails: past libjpeg's height anyway */ ||
            img_sheet_init(&sh, (int)count, w, h, TM_SHEET_WIDTH, TM_SHEET_COLUMNS, &se) ||
            sh.h > 65500 /* libjpeg's limit */) {
            fprintf(stderr, "warning: no contact sheet: %s\n",
                    se.msg[0] ? se.msg : "it would be over 65500 pixels high");
            img_sheet_free(&sh);
            memset(&sh, 0, sizeof sh);
        }
    }
    for (f = first; f <= last && !rc && !interrupted; f++) {
        rd_frame_file(path, sizeof path, dir, "frame", (int)f, ".png");
        if (rd_preview_frame(p, (int)f, rgb8, e) || img_write_png(path, rgb8, w, h, e)) {
            say("error: ", e->msg);
            rc = 1;
        }
        if (sh.rgb)
            img_sheet_put(&sh, (int)(f - first), rgb8, w, h, (int)f);
    }
    if (!rc && !interrupted) {
        snprintf(path, sizeof path, "%s/sheet.jpg", dir);
        if (sh.rgb && img_write_jpeg(path, sh.rgb, sh.w, sh.h, TM_JPEG_QUALITY, e)) {
            say("error: ", e->msg);
            rc = 1;
        } else if (!quiet) {
            fprintf(stderr, "preview: frames %d to %d in %s (%.2f s, %.1f ms a frame)%s%s\n",
                    first, last, dir, wall() - t0, 1e3 * (wall() - t0) / (double)count,
                    sh.rgb ? ", contact sheet " : "", sh.rgb ? path : "");
        }
    }
    if (interrupted && !rc) {
        fprintf(stderr, "interrupted: preview stopped\n");
        rc = 128 + interrupted;
    }
    if (rc)
        undo_dirs(dir, made);
    img_sheet_free(&sh);
    rd_preview_close(p);
    free(rgb8);
    return rc;
}

/* Options that matter in some modes only (bits 1 << RM_*), and when
 * needs_filter, only with a temporal filter (needs_filter 2: with
 * bilateral 1 too): one set away from its default where it does nothing is
 * a warning, for such a setting usually means the user expects an effect. */
#define IN_DL (1u << RM_DIRECT_LIGHT)
#define IN_FAST (1u << RM_MONTE_CARLO_FAST)
#define IN_MC (1u << RM_MONTE_CARLO)
#define IN_PT (1u << RM_PATH_TRACING)
#define PHOTONS_WHY "only RM_MONTE_CARLO_FAST and RM_MONTE_CARLO use photon maps"
#define PHOTON_OPTION(name, needs_filter) {name, IN_FAST | IN_MC, needs_filter, PHOTONS_WHY}
static const struct {
    const char *name;
    unsigned modes;
    int needs_filter;
    const char *why;
} option_modes[] = {
    {"pixel_samples", IN_DL | IN_FAST | IN_MC, 0,
     "it renders path_samples paths per pixel, each through a random point of the pixel"},
    {"path_samples", IN_PT, 0, "only RM_PATH_TRACING traces paths; this mode takes pixel_samples"},
    PHOTON_OPTION("max_photon_count", 0),
    PHOTON_OPTION("estimate_photon_count", 0),
    PHOTON_OPTION("max_caustic_photon_count", 0),
    PHOTON_OPTION("estimate_caustic_photon_count", 0),
    PHOTON_OPTION("kernel_type", 0),
    PHOTON_OPTION("max_search_dist", 0),
    PHOTON_OPTION("caustic_reflection", 0),
    PHOTON_OPTION("temporal_filter_type", 0),
    PHOTON_OPTION("temporal_filter_size", 1),
    PHOTON_OPTION("temporal_filter_alpha", 1),
    PHOTON_OPTION("temporal_filter_back", 1),
    PHOTON_OPTION("temporal_filter_forward", 1),
    PHOTON_OPTION("temporal_filter_noise", 1),
    PHOTON_OPTION("bilateral", 1),
    PHOTON_OPTION("bilateral_weight", 2),
    {"final_gather_diffuse_samples", IN_MC, 0, "only RM_MONTE_CARLO gathers"},
    {"final_gather_specular_samples", IN_MC, 0, "only RM_MONTE_CARLO gathers"},
    {"precompute_irradiance", IN_MC, 0, "only RM_MONTE_CARLO gathers"},
};

static void warn_idle_options(const cfg_options *o, err_ctx *e)
{
    int i, k, n;
    const cfg_info *t = cfg_table(&n);
    const char *mode = cfg_enum_name("render_mode", o->render_mode);
    for (i = 0; i < (int)(sizeof option_modes / sizeof option_modes[0]); i++) {
        char v[64];
        for (k = 0; k < n && strcmp(t[k].name, option_modes[i].name); k++)
            ;
        if (k == n || cfg_is_default(o, t[k].name))
            continue;
        cfg_format(o, k, v, sizeof v);
        if (!(option_modes[i].modes & (1u << o->render_mode)))
            err_warn(e, "%s %s does nothing in %s: %s", t[k].name, v, mode, option_modes[i].why);
        else if (option_modes[i].needs_filter && o->temporal_filter_type == TEMPORAL_FILTER_NONE)
            err_warn(e, "%s %s does nothing with temporal_filter_type TEMPORAL_FILTER_NONE",
                     t[k].name, v);
        else if (option_modes[i].needs_filter == 2 && !o->bilateral)
            err_warn(e, "%s %s does nothing with bilateral 0", t[k].name, v);
    }
}

#define HELP_WIDTH 80

/* lead, then text from column indent (on the next line when lead reaches
 * it), wrapped at spaces so that no line passes HELP_WIDTH */
static void wrap(FILE *o, const char *lead, int indent, const char *text)
{
    int col = (int)strlen(lead);
    fputs(lead, o);
    if (col >= indent) {
        fputc('\n', o);
        col = 0;
    }
    while (*text) {
        const char *w;
        int n;
        while (*text == ' ')
            text++;
        for (w = text; *text && *text != ' '; text++)
            ;
        n = (int)(text - w);
        if (!n)
            break;
        if (col > indent && col + 1 + n > HELP_WIDTH) {
            fputc('\n', o);
            col = 0;
        }
        if (col < indent) {
            fprintf(o, "%*s", indent - col, "");
            col = indent;
        } else {
            fputc(' ', o);
            col++;
        }
        fwrite(w, 1, (size_t)n, o);
        col += n;
    }
    fputc('\n', o);
}

static const char *const option_help[][2] = {
    {"--help", "this text"},
    {"--version", "the program's name and version"},
    {"-v, --verbose", "also say what this scene lets the renderer leave out"},
    {"-q, --quiet", "warnings and errors only (drops the frame lines too)"},
    {"--info", "print the scene as JSON on stdout, render nothing"},
    {"-f A:B", "frames A to B inclusive (default: all); -f A is A:A"},
    {"--set key=value", "a .cfg option, after default.cfg and <scene>.cfg"},
    {"-o DIR", "write the frames into DIR instead of ./<scene>/"},
    {"-p", "OpenGL preview: <scene>/preview/*.png, sheet.jpg"},
    {"-t DIR", "tone-map DIR/*.hdr and DIR/*.exr to JPEG (no scene)"},
    {"--sheet F.jpg", "with -t: a contact sheet too, frames numbered"},
    {"--join DIR", "join the --rows parts in DIR into whole frames"},
    {"--camera NAME", "use the camera NAME (default: the first in the file)"},
    {"--threads N", "worker threads (default, and 0: all cores)"},
    {"--seed N", "random seed (default 1)"},
    {"--no-leave-out", "do all work even where the scene cannot use it"},
    {"--reference FILE.hdr", "compare each pass with this converged image"},
    {"--stats FILE.csv", "a row per pass: seconds, samples, RMSE, relMSE, ..."},
    {"--time-budget SECONDS", "start no pass after this; the last finished is written"},
    {"--save-photons DIR", "photon modes: each frame's maps to DIR/photons_NNNN.phm"},
    {"--load-photons DIR", "photon modes: read the maps there instead of tracing"},
    {"--photons-only", "with --save-photons: write the maps, render no image"},
    {"--format hdr|exr|both", "frames as Radiance RGBE, OpenEXR half float, or both"},
    {"--resume", "skip the frames already written (an interrupted render)"},
    {"--rows A:B", "render rows A to B only, to frame_NNNN.rows_A-B_of_H.*"},
    {"--photon-frames", "print LO HI: the frames whose photon maps -f A:B reads"},
    {"--print-defaults", "write a default.cfg with every option to stdout"},
};

static void usage(FILE *o)
{
    const cfg_info *t;
    int i, n;
    char lead[96], help[1024];
    fprintf(o,
            "r %s: photorealistic rendering of 3D Studio (.3ds) animations\n"
            "\n"
            "usage: ./r [options] scene.3ds        render every frame: scene/frame_NNNN.hdr\n"
            "       ./r --info [-f A:B] scene.3ds  print the scene as JSON, render nothing\n"
            "       ./r -p [-f A:B] scene.3ds      OpenGL preview into scene/preview/\n"
            "       ./r -t DIR [--sheet F.jpg]     tone-map DIR/*.hdr and *.exr to JPEG\n"
            "       ./r --join DIR                 join the parts written by --rows\n"
            "\n"
            "options:\n",
            RD_VERSION);
    for (i = 0; i < (int)(sizeof option_help / sizeof option_help[0]); i++) {
        snprintf(lead, sizeof lead, "  %-22s", option_help[i][0]);
        wrap(o, lead, 25, option_help[i][1]);
    }
    fprintf(o, "\n.cfg options, with their defaults (default.cfg in the current directory, "
               "then\n<scene>.cfg beside the .3ds file, then --set; thesis sec. 4.2.2):\n");
    t = cfg_table(&n);
    for (i = 0; i < n; i++) {
        size_t len = (size_t)snprintf(help, sizeof help, "%s", t[i].help);
        if (t[i].type == CFG_ENUM) {
            int j;
            for (j = 0; t[i].names[j] && len < sizeof help; j++)
                len += (size_t)snprintf(help + len, sizeof help - len, "%s%s",
                                        j ? ", " : "; one of ", t[i].names[j]);
        }
        snprintf(lead, sizeof lead, "  %-30s %s", t[i].name, t[i].dflt);
        wrap(o, lead, 6, help);
    }
}

static int parse_int(const char *s, long lo, long hi, long *out)
{
    char *end;
    long v;
    errno = 0;
    v = strtol(s, &end, 10);
    if (end == s || *end || errno || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

static int parse_frames(const char *s, int *a, int *b)
{
    char buf[64];
    const char *colon = strchr(s, ':');
    long x, y;
    if (strlen(s) >= sizeof buf)
        return -1;
    /* any int: every loop over frames runs in long long (no f <= last overflow) */
    if (!colon) {
        if (parse_int(s, INT_MIN, INT_MAX, &x))
            return -1;
        *a = *b = (int)x;
        return 0;
    }
    memcpy(buf, s, (size_t)(colon - s));
    buf[colon - s] = 0;
    if (parse_int(buf, INT_MIN, INT_MAX, &x) || parse_int(colon + 1, INT_MIN, INT_MAX, &y) ||
        y < x)
        return -1;
    *a = (int)x;
    *b = (int)y;
    return 0;
}

int main(int argc, char **argv)
{
    const char *scene = NULL, *sets[MAX_SETS], *camera = NULL, *outdir = NULL;
    const char *tonemap_dir = NULL, *sheet = NULL, *format = NULL, *join_dir = NULL;
    char format_set[64];
    run_opts rn;
    int nsets = 0, info = 0, photon_frames = 0, preview = 0, have_frames = 0, fa = 0, fb = 0, i, no_leave_out = 0;
    long threads = 0, seed = 1;
    cfg_options opt;
    err_ctx e;
    rd_scene *s;
    rd_load_options lo;
    char cfgpath[1024];

    err_init(&e, print_warning, NULL);
    e.note = print_note;
    memset(&rn, 0, sizeof rn);
    /* past a file size limit (ulimit -f) a write fails with EFBIG and takes
     * the error path (one message, the temporary removed) instead of the
     * signal killing the process with a partial temporary left behind */
    signal(SIGXFSZ, SIG_IGN);
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return fflush(stdout) || ferror(stdout) ? 1 : 0;
        } else if (!strcmp(a, "--version")) {
            printf("r %s\n", RD_VERSION);
            return fflush(stdout) || ferror(stdout) ? 1 : 0;
        } else if (!strcmp(a, "-v") || !strcmp(a, "--verbose")) {
            rn.verbose = 1;
        } else if (!strcmp(a, "-q") || !strcmp(a, "--quiet")) {
            rn.quiet = 1;
        } else if (!strcmp(a, "--print-defaults")) {
            cfg_write_defaults(stdout);
            return 0;
        } else if (!strcmp(a, "--info")) {
            info = 1;
        } else if (!strcmp(a, "--no-leave-out")) {
            no_leave_out = 1;
        } else if (!strcmp(a, "--photons-only")) {
            rn.photons_only = 1;
        } else if (!strcmp(a, "--resume")) {
            rn.resume = 1;
        } else if (!strcmp(a, "-p") || !strcmp(a, "--preview")) {
            preview = 1;
        } else if (!strcmp(a, "--photon-frames")) {
            photon_frames = 1;
        } else if (!strcmp(a, "-f") || !strcmp(a, "--set") || !strcmp(a, "-o") ||
                   !strcmp(a, "--camera") || !strcmp(a, "--threads") || !strcmp(a, "--seed") ||
                   !strcmp(a, "-t") || !strcmp(a, "--reference") || !strcmp(a, "--stats") ||
                   !strcmp(a, "--time-budget") || !strcmp(a, "--save-photons") ||
                   !strcmp(a, "--load-photons") || !strcmp(a, "--sheet") ||
                   !strcmp(a, "--format") || !strcmp(a, "--rows") || !strcmp(a, "--join")) {
            const char *v;
            if (i + 1 >= argc) {
                say_error("option %s needs a value (./r --help)", a);
                return 2;
            }
            v = argv[++i];
            if (!*v && strcmp(a, "--set") && strcmp(a, "--camera")) {
                /* -o "" would write into the root folder ("" + "/frame_0000.hdr") */
                say_error("option %s has an empty value (./r --help)", a);
                return 2;
            }
            if (!strcmp(a, "-f")) {
                if (parse_frames(v, &fa, &fb)) {
                    say_error("-f %s: expected A:B with integers A <= B", v);
                    return 2;
                }
                have_frames = 1;
            } else if (!strcmp(a, "--set")) {
                if (nsets == MAX_SETS) {
                    say_error("more than %d --set options", MAX_SETS);
                    return 2;
                }
                sets[nsets++] = v;
            } else if (!strcmp(a, "--camera")) {
                camera = v;
            } else if (!strcmp(a, "--threads")) {
                if (parse_int(v, 0, 4096, &threads)) {
                    say_error("--threads %s: expected a number from 0 to 4096", v);
                    return 2;
                }
            } else if (!strcmp(a, "--seed")) {
                if (parse_int(v, 0, LONG_MAX, &seed)) {
                    say_error("--seed %s: expected a non-negative integer", v);
                    return 2;
                }
            } else if (!strcmp(a, "--save-photons")) {
                rn.save_photons = v;
            } else if (!strcmp(a, "--load-photons")) {
                rn.load_photons = v;
            } else if (!strcmp(a, "--reference")) {
                rn.reference = v;
            } else if (!strcmp(a, "--stats")) {
                rn.stats = v;
            } else if (!strcmp(a, "--time-budget")) {
                char *end;
                rn.time_budget = strtod(v, &end);
                if (end == v || *end || !(rn.time_budget > 0) || rn.time_budget > 1e9) {
                    say_error("--time-budget %s: expected seconds > 0", v);
                    return 2;
                }
            } else if (!strcmp(a, "-o")) {
                outdir = v;
            } else if (!strcmp(a, "-t")) {
                tonemap_dir = v;
            } else if (!strcmp(a, "--sheet")) {
                sheet = v;
            } else if (!strcmp(a, "--format")) {
                if (strcmp(v, "hdr") && strcmp(v, "exr") && strcmp(v, "both")) {
                    say_error("--format %s: expected hdr, exr or both", v);
                    return 2;
                }
                format = v;
            } else if (!strcmp(a, "--rows")) {
                if (parse_frames(v, &rn.row_first, &rn.row_last) || rn.row_first < 0) {
                    say_error("--rows %s: expected A:B with integers 0 <= A <= B",
                            v);
                    return 2;
                }
                rn.rows_given = 1;
            } else if (!strcmp(a, "--join")) {
                join_dir = v;
            }
        } else if (a[0] == '-' && a[1]) {
            say_error("unknown option '%s' (./r --help lists them)", a);
            return 2;
        } else if (scene) {
            say_error("more than one scene given ('%s' and '%s')", scene, a);
            return 2;
        } else {
            scene = a;
        }
    }
    if (rn.verbose && rn.quiet) {
        say_error("-v and -q do not go together");
        return 2;
    }
    if (rn.quiet)
        e.note = NULL; /* warnings and errors only */
    cfg_defaults(&opt);
    if (cfg_load(&opt, "default.cfg", 0, &e) < 0) {
        say("error: ", e.msg);
        return 1;
    }
    if (join_dir) {
        int n;
        if (scene || tonemap_dir) {
            say_error("--join takes a directory of parts only");
            return 2;
        }
        n = rd_join_rows(join_dir, &e);
        if (n < 0) {
            say("error: ", e.msg);
            return told(&e, 1);
        }
        if (!rn.quiet)
            fprintf(stderr, "%s: %d frames joined from their rows\n", join_dir, n);
        return told(&e, 0);
    }
    if (tonemap_dir) {
        /* thesis sec. 4.1.2: ./r -t DIR [scene.3ds]; options from
         * default.cfg, the scene's .cfg (the scene named, else R_SCENE in
         * the first frame's header), then --set */
        int n;
        tm_params tp;
        char first[4200], from_frame[4200] = "";
        const char *tscene = scene;
        if (scene && !file_exists(scene)) {
            say_error("%s: no such scene file (-t DIR SCENE.3ds reads the .cfg "
                            "beside it)", scene);
            return 1;
        }
        if (!scene) {
            err_ctx me;
            img_meta meta;
            const char *v;
            err_init(&me, NULL, NULL);
            /* a damaged or missing frame is tm_dir's to report */
            if (tm_first_frame(tonemap_dir, first, sizeof first, &me) == 0 &&
                img_read_meta(first, &meta, &me) == 0 && (v = img_meta_get(&meta, "R_SCENE"))) {
                snprintf(from_frame, sizeof from_frame, "%s", v);
                tscene = from_frame;
                if (!file_exists(tscene)) {
                    fprintf(stderr, "note: %s: the frames' scene %s is not there; its .cfg is "
                                    "not read (name it: ./r -t DIR SCENE.3ds)\n", first, tscene);
                    tscene = NULL;
                }
            }
        }
        if (tscene) {
            rd_sibling(tscene, ".cfg", cfgpath, sizeof cfgpath);
            if (cfg_load(&opt, cfgpath, 0, &e) < 0) {
                say("error: ", e.msg);
                return 1;
            }
        }
        for (i = 0; i < nsets; i++)
            if (cfg_set_arg(&opt, sets[i], &e)) {
                say("error: ", e.msg);
                return 2;
            }
        tm_params_thesis(&tp);
        tp.mode = opt.tone_mapper; /* TONE_MAPPER_* = TM_* */
        tp.gamma = opt.gamma_correction;
        tp.exposure = opt.exposure;
        tp.srgb = opt.output_encoding == OUTPUT_ENCODING_SRGB;
        tp.per_frame = opt.tone_curve == TONE_CURVE_FRAME;
        tp.all_pixels = opt.tone_adaptation == TONE_ADAPT_ALL;
        tp.percentile = opt.tone_max_percentile;
        tp.linear = opt.tone_operator == TONE_OPERATOR_LINEAR;
        n = tm_dir(tonemap_dir, &tp, sheet, &e);
        if (n < 0 || e.failed) {
            /* a damaged frame: the others were converted all the same */
            say("error: ", e.msg);
            if (n > 0 && !rn.quiet)
                fprintf(stderr, "%s: %d other frames tone-mapped to JPEG\n", tonemap_dir, n);
            return told(&e, 1);
        }
        if (!rn.quiet)
            fprintf(stderr, "%s: %d frames tone-mapped to JPEG (%s)\n", tonemap_dir, n,
                tp.linear ? (tp.per_frame ? "linear exposure by each frame's white level"
                                          : "linear exposure by the frames' white level")
                : opt.tone_mapper == TONE_MAPPER_BUILTIN ||
                        (opt.tone_mapper == TONE_MAPPER_AUTO && !tm_pfstools_available())
                    ? (tp.per_frame ? "built-in Drago 2003, a curve per frame"
                                    : "built-in Drago 2003, one curve for all frames")
                    : "pfstools: pfstmo_drago03, a curve per frame");
        return told(&e, 0);
    }
    if (sheet) {
        say_error("--sheet goes with -t DIR");
        return 2;
    }
    if (!scene) {
        usage(stderr);
        return 2;
    }
    rd_sibling(scene, ".cfg", cfgpath, sizeof cfgpath);
    if (cfg_load(&opt, cfgpath, 0, &e) < 0) {
        say("error: ", e.msg);
        return 1;
    }
    for (i = 0; i < nsets; i++)
        if (cfg_set_arg(&opt, sets[i], &e)) {
            say("error: ", e.msg);
            return 2;
        }
    if (format) {
        snprintf(format_set, sizeof format_set, "output_format=%s", format);
        if (cfg_set_arg(&opt, format_set, &e)) {
            say("error: ", e.msg);
            return 2;
        }
    }

    memset(&lo, 0, sizeof lo);
    lo.camera = camera;
    lo.no_leave_out = no_leave_out;
    if (rd_load(scene, &opt, &lo, &s, &e)) {
        say("error: ", e.msg);
        return 1;
    }
    if (photon_frames) {
        /* for farm scripts: "LO HI", the frames whose maps -f A:B reads;
         * nothing for modes without photon maps */
        int a, b, plo, phi;
        frame_range(s, have_frames, fa, fb, 0, &a, &b, &e);
        if (rd_photon_frames(s, a, b, &plo, &phi))
            printf("%d %d\n", plo, phi);
        rd_free(s);
        return fflush(stdout) || ferror(stdout) ? 1 : 0;
    }
    if (info) {
        int rc;
        warn_idle_options(&opt, &e);
        rc = rd_info_json(s, stdout, have_frames, fa, fb, &e);
        rd_free(s);
        if (rc || fflush(stdout) || ferror(stdout)) {
            say("error: ", e.msg[0] ? e.msg : "cannot write the report");
            return told(&e, 1);
        }
        return told(&e, 0);
    }
    {
        int rc;
        rn.res_x = opt.res_x;
        rn.res_y = opt.res_y;
        rn.pixel_samples = opt.pixel_samples;
        rn.format = opt.output_format;
        rn.opt = &opt;
        if (rn.rows_given && rn.reference) {
            say_error("--reference compares whole frames; it does not go with "
                            "--rows");
            rd_free(s);
            return 2;
        }
        if (rn.rows_given && rn.row_last >= opt.res_y) {
            say_error("--rows %d:%d: the frame has rows 0 to %d (res_y %d)",
                    rn.row_first, rn.row_last, opt.res_y - 1, opt.res_y);
            rd_free(s);
            return 2;
        }
        catch_signals();
        if (preview) {
            rc = preview_all(s, scene, outdir, have_frames, fa, fb, opt.res_x, opt.res_y,
                             rn.quiet, &e);
            rd_free(s);
            return told(&e, rc);
        }
        warn_idle_options(&opt, &e);
        if (opt.max_radiance > 0)
            err_note(&e, "max_radiance %g clamps path radiance: the image is biased",
                     opt.max_radiance);
        if (rn.photons_only && !rn.save_photons) {
            say_error("--photons-only needs --save-photons DIR");
            rd_free(s);
            return 2;
        }
        if (rn.photons_only && opt.render_mode != RM_MONTE_CARLO_FAST &&
            opt.render_mode != RM_MONTE_CARLO) {
            /* a farm script runs both steps whatever the mode */
            err_note(&e, "%s reads no photon maps; --photons-only has nothing to do",
                     cfg_enum_name("render_mode", opt.render_mode));
            rd_free(s);
            return 0;
        }
        rc = render_all(s, scene, outdir, have_frames, fa, fb, threads, seed, &rn, &e);
        rd_free(s);
        return told(&e, rc);
    }
}
