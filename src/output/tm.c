#include "tm.h"

#include "arr.h"

#include "ldr.h"
#include "tex.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

extern char **environ; /* the environment the pfstools programs inherit */

/* ------------------------------------------------------------------ */
/* the built-in operator
 *
 * pfstools carries colour as CIE XYZ between its programs (pfs library,
 * colorspace.cpp, whose 7-digit sRGB/D65 matrices are used here):
 * pfsinrgbe turns the file's RGB into XYZ; pfstmo_drago03 maps Y to the
 * display value L and multiplies X, Y, Z by L / Y (so chromaticity is
 * kept); pfsgamma goes back to RGB, clips negatives, raises R, G, B to
 * 1/gamma and returns to XYZ; pfsoutppm goes to RGB once more and writes
 * (int) clamp(255 v, 0, 255), a truncation.  Every step is done in float,
 * as there, so that the two paths agree to the last bit on most pixels. */

static const float rgb2xyz[3][3] = {{0.412424f, 0.357579f, 0.180464f},
                                    {0.212656f, 0.715158f, 0.072186f},
                                    {0.019332f, 0.119193f, 0.950444f}};
static const float xyz2rgb[3][3] = {{3.240708f, -1.537259f, -0.498570f},
                                    {-0.969257f, 1.875995f, 0.041555f},
                                    {0.055636f, -0.203996f, 1.057069f}};

static void mul3(const float m[3][3], float v[3])
{
    float a = v[0], b = v[1], c = v[2];
    v[0] = m[0][0] * a + m[0][1] * b + m[0][2] * c;
    v[1] = m[1][0] * a + m[1][1] * b + m[1][2] * c;
    v[2] = m[2][0] * a + m[2][1] * b + m[2][2] * c;
}

static float clean(float v)
{
    return isfinite(v) && v > 0 ? v : 0.0f;
}

void tm_params_thesis(tm_params *p)
{
    memset(p, 0, sizeof *p);
    p->mode = TM_AUTO;
    p->gamma = 2.2;
    p->bias = TM_DRAGO_BIAS;
    p->per_frame = 1;
    p->all_pixels = 1;
    p->percentile = 100;
}

/* the luminance histogram: log2 Y from TM_LOG_LO in 1/TM_BINS_PER_STOP
 * stops, over float's whole range */
#define TM_BINS_PER_STOP 64
#define TM_LOG_LO (-160)
#define TM_NBINS (300 * TM_BINS_PER_STOP)

struct tm_stats {
    double log_sum; /* of log(Y + 1e-4): each frame's float sum, added in double */
    double count;   /* pixels counted */
    double zeros;   /* of them black (Y <= 0) */
    float max;
    double hist[TM_NBINS];
};

tm_stats *tm_stats_new(void)
{
    return calloc(1, sizeof(tm_stats));
}

void tm_stats_free(tm_stats *st)
{
    free(st);
}

void tm_stats_clear(tm_stats *st)
{
    memset(st, 0, sizeof *st);
}

/* pixel i's CIE XYZ as pfsinrgbe gives it */
static void pixel_xyz(const img_rgb *in, size_t i, float v[3])
{
    v[0] = clean(in->px[3 * i]);
    v[1] = clean(in->px[3 * i + 1]);
    v[2] = clean(in->px[3 * i + 2]);
    mul3(rgb2xyz, v);
}

static int is_bg(const float *px, const float *bg)
{
    return bg && px[0] == bg[0] && px[1] == bg[1] && px[2] == bg[2];
}

long tm_stats_add(tm_stats *st, const img_rgb *in, const float *bg)
{
    size_t i, n = (size_t)in->w * (size_t)in->h, counted = 0;
    float av = 0.0f;
    if (bg) { /* a frame that is all background counts all its pixels */
        for (i = 0; i < n && is_bg(in->px + 3 * i, bg); i++)
            ;
        if (i == n)
            bg = NULL;
    }
    /* world adaptation (calculateLuminance): log-average with an offset of
     * 1e-4 so that black pixels count, summed in float as pfstmo does;
     * maximum from 0 */
    for (i = 0; i < n; i++) {
        float v[3];
        if (is_bg(in->px + 3 * i, bg))
            continue;
        pixel_xyz(in, i, v);
        av = (float)((double)av + log((double)v[1] + 1e-4));
        st->max = v[1] > st->max ? v[1] : st->max;
        if (v[1] > 0) {
            double b = floor((log2((double)v[1]) - TM_LOG_LO) * TM_BINS_PER_STOP);
            st->hist[b < 0 ? 0 : b >= TM_NBINS ? TM_NBINS - 1 : (size_t)b] += 1;
        } else {
            st->zeros += 1;
        }
        counted++;
    }
    st->log_sum += av;
    st->count += (double)counted;
    return (long)counted;
}

/* the luminance below which `percentile` % of the counted pixels lie,
 * from the histogram (log-linear inside a bin), never above the maximum;
 * the maximum itself for 100 or where the rank falls on black */
static float percentile_luminance(const tm_stats *st, double percentile)
{
    /* the nearest rank, kept from rounding up past a whole count */
    double target = percentile / 100 * st->count * (1 - 1e-12), cum = st->zeros;
    size_t b;
    if (!(percentile < 100) || cum >= target)
        return st->max;
    for (b = 0; b < TM_NBINS; b++) {
        if (st->hist[b] > 0 && cum + st->hist[b] >= target) {
            double frac = (target - cum) / st->hist[b];
            float v = (float)exp2(((double)b + frac) / TM_BINS_PER_STOP + TM_LOG_LO);
            return v < st->max ? v : st->max;
        }
        cum += st->hist[b];
    }
    return st->max;
}

void tm_stats_adapt(const tm_stats *st, double percentile, float *lwa, float *lwmax)
{
    /* for one frame exactly pfstmo's expf(sum / n) in float */
    *lwa = st->count > 0 ? expf((float)st->log_sum / (float)st->count) : 1.0f;
    *lwmax = percentile_luminance(st, percentile);
}

int tm_map(const img_rgb *in, float lwa, float lwmax, const tm_params *p, unsigned char *out_rgb8)
{
    const float LOG05 = -0.693147f; /* pfstmo's log(0.5) */
    size_t i, n;
    float maxl, divider, biasp, inv_g, mul;
    if (!in || !in->px || in->w < 1 || in->h < 1 || !out_rgb8 || !p || !(p->gamma > 0) ||
        !isfinite(p->gamma) || !(p->bias > 0) || p->bias > 1 || !isfinite(p->exposure) ||
        !(lwa > 0) || !isfinite(lwa) || !(lwmax >= 0) || !isfinite(lwmax))
        return -1;
    n = (size_t)in->w * (size_t)in->h;
    /* Drago eq. 4: L = log(Yw + 1) / log10(Lwmax + 1)
     *                  / log(2 + 8 (Yw / Lwmax)^(log b / log 0.5)),
     * Yw and Lwmax relative to the adaptation luminance; Ldmax = 100 cd/m2
     * makes the factor Ldmax / 100 of the paper 1 */
    maxl = lwmax / lwa;
    divider = log10f(maxl + 1.0f);
    biasp = logf((float)p->bias) / LOG05;
    inv_g = 1 / (float)p->gamma;
    /* the exposure scales the display values after the curve: Drago's
     * operator is nearly invariant to scaling its input (its statistics
     * scale with it), so before it an exposure would do almost nothing */
    mul = (float)exp2(p->exposure);
    for (i = 0; i < n; i++) {
        unsigned char *o = out_rgb8 + 3 * i;
        float v[3], yw, interpol, l, scale;
        int k;
        pixel_xyz(in, i, v);
        if (!(v[1] > 0) || !(maxl > 0)) { /* pfstools gets 0/0 here, and writes 0 */
            o[0] = o[1] = o[2] = 0;
            continue;
        }
        yw = v[1] / lwa;
        interpol = logf(2.0f + powf(yw / maxl, biasp) * 8.0f);
        l = (logf(yw + 1.0f) / interpol) / divider;
        /* colour kept: X, Y, Z times L / Y */
        scale = l / v[1];
        v[0] *= scale;
        v[1] *= scale;
        v[2] *= scale;
        mul3(xyz2rgb, v);
        if (p->srgb) {
            for (k = 0; k < 3; k++) {
                double d = (v[k] < 0 ? 0.0f : v[k]) * mul;
                d = tex_srgb_encode(d > 1 ? 1 : d);
                o[k] = (unsigned char)(int)(255 * d + 0.5);
            }
            continue;
        }
        /* pfsgamma -g gamma -m mul: negatives to 0, (mul R)^(1/gamma), ... */
        for (k = 0; k < 3; k++)
            v[k] = powf((v[k] < 0 ? 0.0f : v[k]) * mul, inv_g);
        mul3(rgb2xyz, v);
        /* pfsoutppm */
        mul3(xyz2rgb, v);
        for (k = 0; k < 3; k++) {
            float t = v[k] * 255.0f;
            o[k] = (unsigned char)(t > 0 ? (t < 255.0f ? (int)t : 255) : 0);
        }
    }
    return 0;
}

int tm_map_linear(const img_rgb *in, double white, const tm_params *p, unsigned char *out_rgb8)
{
    size_t i, n;
    double mul;
    if (!in || !in->px || in->w < 1 || in->h < 1 || !out_rgb8 || !p || !(p->gamma > 0) ||
        !isfinite(p->gamma) || !isfinite(p->exposure) || !(white > 0) || !isfinite(white))
        return -1;
    n = (size_t)in->w * (size_t)in->h;
    mul = exp2(p->exposure) / white;
    for (i = 0; i < 3 * n; i++) {
        float v = in->px[i];
        double d = (isfinite(v) && v > 0 ? v : 0) * mul;
        d = d > 1 ? 1 : d;
        if (p->srgb) {
            out_rgb8[i] = (unsigned char)(int)(255 * tex_srgb_encode(d) + 0.5);
        } else {
            double t = 255 * pow(d, 1 / p->gamma);
            out_rgb8[i] = (unsigned char)(t < 255 ? (int)t : 255);
        }
    }
    return 0;
}

int tm_drago03(const img_rgb *in, double gamma, double bias, unsigned char *out_rgb8)
{
    tm_params p;
    tm_stats *st;
    float lwa, lwmax;
    int rc;
    if (!in || !in->px || in->w < 1 || in->h < 1)
        return -1;
    tm_params_thesis(&p);
    p.gamma = gamma;
    p.bias = bias;
    st = tm_stats_new();
    if (!st)
        return -1;
    tm_stats_add(st, in, NULL);
    tm_stats_adapt(st, 100, &lwa, &lwmax);
    rc = tm_map(in, lwa, lwmax, &p, out_rgb8);
    tm_stats_free(st);
    return rc;
}

/* ------------------------------------------------------------------ */
/* the pfstools pipeline */

static const char *const pfs_progs[4] = {"pfsinrgbe", "pfstmo_drago03", "pfsgamma", "pfsoutppm"};

static int on_path(const char *prog)
{
    const char *p = getenv("PATH");
    if (!p || !*p)
        p = "/usr/bin:/bin";
    while (1) {
        const char *c = strchr(p, ':');
        size_t len = c ? (size_t)(c - p) : strlen(p);
        char buf[4096];
        struct stat st;
        if (len + strlen(prog) + 2 < sizeof buf) {
            if (len == 0) /* an empty PATH entry is the current directory */
                snprintf(buf, sizeof buf, "./%s", prog);
            else
                snprintf(buf, sizeof buf, "%.*s/%s", (int)len, p, prog);
            if (stat(buf, &st) == 0 && S_ISREG(st.st_mode) && access(buf, X_OK) == 0)
                return 1;
        }
        if (!c)
            return 0;
        p = c + 1;
    }
}

int tm_pfstools_available(void)
{
    int i;
    for (i = 0; i < 4; i++)
        if (!on_path(pfs_progs[i]))
            return 0;
    return 1;
}

/* fd moved to 3 or above with close-on-exec set: the children must not
 * inherit the pipe ends meant for their neighbours (or they never see EOF),
 * and dup2 onto 0, 1, 2 must never be a no-op that leaves the flag set */
static int high_fd(int fd)
{
    int nfd;
    if (fd < 0)
        return -1;
    nfd = fcntl(fd, F_DUPFD_CLOEXEC, 3);
    close(fd);
    return nfd;
}

static int spawn1(pid_t *pid, char *const argv[], int in, int out, int err)
{
    posix_spawn_file_actions_t fa;
    int rc = posix_spawn_file_actions_init(&fa);
    if (rc)
        return rc;
    rc = posix_spawn_file_actions_adddup2(&fa, in, 0);
    if (!rc)
        rc = posix_spawn_file_actions_adddup2(&fa, out, 1);
    if (!rc)
        rc = posix_spawn_file_actions_adddup2(&fa, err, 2);
    if (!rc)
        rc = posix_spawnp(pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    return rc;
}

/* first non-empty line of what the programs wrote on stderr */
static void first_line(FILE *fp, char *buf, size_t n)
{
    size_t got, i, s = 0;
    buf[0] = 0;
    if (!fp || fseek(fp, 0, SEEK_SET) != 0)
        return;
    got = fread(buf, 1, n - 1, fp);
    buf[got] = 0;
    while (s < got && (buf[s] == '\n' || buf[s] == '\r' || buf[s] == ' '))
        s++;
    for (i = s; i < got && buf[i] != '\n'; i++)
        ;
    buf[i] = 0;
    memmove(buf, buf + s, i - s + 1);
}

static int skip_ws(const unsigned char *d, size_t n, size_t *p)
{
    while (*p < n) {
        if (d[*p] == '#') {
            while (*p < n && d[*p] != '\n')
                (*p)++;
        } else if (d[*p] == ' ' || d[*p] == '\t' || d[*p] == '\n' || d[*p] == '\r') {
            (*p)++;
        } else {
            return 0;
        }
    }
    return -1;
}

static long ppm_num(const unsigned char *d, size_t n, size_t *p)
{
    long v = 0;
    if (skip_ws(d, n, p) != 0 || d[*p] < '0' || d[*p] > '9')
        return -1;
    while (*p < n && d[*p] >= '0' && d[*p] <= '9') {
        v = v * 10 + (d[*p] - '0');
        if (v > 1 << 20)
            return -1;
        (*p)++;
    }
    return v;
}

/* binary PPM (P6) as pfsoutppm writes it, any maxval */
static int parse_ppm(const unsigned char *d, size_t n, unsigned char **rgb8, int *w, int *h)
{
    size_t p = 2, i, cnt;
    long pw, ph, mv;
    unsigned char *o;
    if (n < 2 || d[0] != 'P' || d[1] != '6')
        return -1;
    pw = ppm_num(d, n, &p);
    ph = ppm_num(d, n, &p);
    mv = ppm_num(d, n, &p);
    if (pw < 1 || ph < 1 || pw > IMG_MAX_DIM || ph > IMG_MAX_DIM || mv < 1 || mv > 65535 ||
        p >= n)
        return -1;
    p++; /* the single white space after maxval */
    cnt = (size_t)pw * (size_t)ph * 3;
    if (n - p < cnt * (mv > 255 ? 2 : 1))
        return -1;
    o = malloc(cnt);
    if (!o)
        return -1;
    for (i = 0; i < cnt; i++) {
        long v = mv > 255 ? (long)d[p + 2 * i] << 8 | d[p + 2 * i + 1] : (long)d[p + i];
        o[i] = (unsigned char)(mv == 255 ? v : (v * 255 + mv / 2) / mv);
    }
    *rgb8 = o;
    *w = (int)pw;
    *h = (int)ph;
    return 0;
}

/* a frame's format by its extension (img.h's table); a name of none is
 * read as the first format's, RGBE */
static const img_format *frame_format(const char *path)
{
    const img_format *f = img_format_of(path);
    return f ? f : &img_formats[0];
}

/* what fd gives until its end into *buf (malloc'd, *len bytes; *buf may
 * be set on an error too); 0, or -1 with e set */
static int read_all(int fd, unsigned char **buf, size_t *len, const char *hdr_path, err_ctx *e)
{
    size_t cap = 0;
    for (;;) {
        ssize_t got;
        if (*len == cap) {
            unsigned char *nb = cap > (1u << 30)
                                    ? NULL
                                    : arr_grow(*buf, cap + 1, &cap, 1, (size_t)1 << 16);
            if (!nb)
                return err_set(e, "%s: tone mapping: out of memory", hdr_path);
            *buf = nb;
        }
        got = read(fd, *buf + *len, cap - *len);
        if (got < 0 && errno == EINTR)
            continue;
        if (got < 0)
            return err_set(e, "%s: tone mapping: read: %s", hdr_path, strerror(errno));
        if (got == 0)
            return 0;
        *len += (size_t)got;
    }
}

/* waits for the n programs started; 1 when one of them failed, the first
 * failure said in e (with the first line the programs wrote to errf), or
 * not when e has an error already; else 0 */
static int wait_all(const pid_t *pid, int n, const char *const *progs, FILE *errf,
                    const char *hdr_path, err_ctx *e)
{
    int i, failed = -1, status[4];
    char msg[300];
    for (i = 0; i < n; i++) {
        status[i] = 0;
        while (waitpid(pid[i], &status[i], 0) < 0 && errno == EINTR)
            ;
        if (failed < 0 && !(WIFEXITED(status[i]) && WEXITSTATUS(status[i]) == 0))
            failed = i;
    }
    if (failed < 0)
        return 0;
    if (e->failed)
        return 1;
    first_line(errf, msg, sizeof msg);
    if (WIFSIGNALED(status[failed]))
        err_record(e, "%s: tone mapping: %s killed by signal %d%s%s", hdr_path, progs[failed],
                   WTERMSIG(status[failed]), *msg ? ": " : "", msg);
    else
        err_record(e, "%s: tone mapping: %s failed (status %d)%s%s", hdr_path, progs[failed],
                   WEXITSTATUS(status[failed]), *msg ? ": " : "", msg);
    return 1;
}

int tm_pfstools(const char *hdr_path, double gamma, double bias, double exposure,
                unsigned char **rgb8, int *w, int *h, err_ctx *e)
{
    char p0[16], p1[16], p2[16], p3[16], stdin_name[] = "/dev/stdin", dash[] = "-", bopt[] = "-b",
                                         gopt[] = "-g", mopt[] = "-m", dopt[] = "--bit-depth",
                                         eight[] = "8", bval[64], gval[64], mval[64];
    char *av0[3], *av1[4], *av2[6], *av3[5];
    char *const *argv[4];
    const char *progs[4];
    int fds[5], i, started = 0, rc = 0;
    pid_t pid[4];
    FILE *errf = NULL;
    int errfd = -1;
    unsigned char *buf = NULL;
    size_t len = 0;
    *rgb8 = NULL;
    *w = *h = 0;
    if (!(gamma > 0) || !isfinite(gamma) || !(bias > 0) || bias > 1 || !isfinite(exposure))
        return err_set(e, "%s: tone mapping: bad gamma %g, bias %g or exposure %g", hdr_path,
                       gamma, bias, exposure);
    for (i = 0; i < 4; i++)
        progs[i] = pfs_progs[i];
    /* the format's pfstools reader; for OpenEXR /dev/stdin is the file, seekable */
    progs[0] = frame_format(hdr_path)->pfs_in;
    strcpy(p0, progs[0]);
    strcpy(p1, pfs_progs[1]);
    strcpy(p2, pfs_progs[2]);
    strcpy(p3, pfs_progs[3]);
    /* %.9g carries a float exactly: the programs read (float)strtod */
    snprintf(bval, sizeof bval, "%.9g", (double)(float)bias);
    snprintf(gval, sizeof gval, "%.9g", (double)(float)gamma);
    /* the exposure after the curve: pfsgamma multiplies before its gamma */
    snprintf(mval, sizeof mval, "%.9g", (double)(float)exp2(exposure));
    /* pfsinrgbe reads "-" until EOF and fails when no second frame comes;
     * /dev/stdin is one file, read once */
    av0[0] = p0, av0[1] = stdin_name, av0[2] = NULL;
    av1[0] = p1, av1[1] = bopt, av1[2] = bval, av1[3] = NULL;
    av2[0] = p2, av2[1] = gopt, av2[2] = gval, av2[3] = mopt, av2[4] = mval, av2[5] = NULL;
    av3[0] = p3, av3[1] = dash, av3[2] = dopt, av3[3] = eight, av3[4] = NULL;
    argv[0] = av0, argv[1] = av1, argv[2] = av2, argv[3] = av3;
    for (i = 0; i < 5; i++)
        fds[i] = -1;

    /* fds[0] the frame, fds[1..3] the read ends between the programs,
     * fds[4] what we read */
    fds[0] = high_fd(open(hdr_path, O_RDONLY | O_CLOEXEC));
    if (fds[0] < 0)
        return err_set(e, "%s: %s", hdr_path, strerror(errno));
    errf = tmpfile();
    if (errf)
        errfd = high_fd(dup(fileno(errf)));
    if (errfd < 0) {
        rc = err_set(e, "%s: tone mapping: no temporary file for messages: %s", hdr_path,
                     strerror(errno));
        goto done;
    }
    for (i = 0; i < 4; i++) {
        int pp[2], wr, sp;
        if (pipe(pp) != 0) {
            rc = err_set(e, "%s: tone mapping: pipe: %s", hdr_path, strerror(errno));
            goto done;
        }
        fds[i + 1] = high_fd(pp[0]);
        wr = high_fd(pp[1]);
        if (fds[i + 1] < 0 || wr < 0) {
            if (wr >= 0)
                close(wr);
            rc = err_set(e, "%s: tone mapping: pipe: %s", hdr_path, strerror(errno));
            goto done;
        }
        sp = spawn1(&pid[i], argv[i], fds[i], wr, errfd);
        close(wr);
        /* the child has its copy; ours would keep the next one from EOF */
        close(fds[i]);
        fds[i] = -1;
        if (sp != 0) {
            rc = err_set(e, "%s: tone mapping: cannot start %s: %s", hdr_path, progs[i],
                         strerror(sp));
            goto done;
        }
        started++;
    }
    rc = read_all(fds[4], &buf, &len, hdr_path, e);
done:
    for (i = 0; i < 5; i++)
        if (fds[i] >= 0)
            close(fds[i]);
    if (errfd >= 0)
        close(errfd);
    if (wait_all(pid, started, progs, errf, hdr_path, e) && rc == 0)
        rc = -1;
    if (rc == 0 && parse_ppm(buf, len, rgb8, w, h) != 0)
        rc = err_set(e, "%s: tone mapping: pfsoutppm wrote no valid PPM image", hdr_path);
    if (errf)
        fclose(errf);
    free(buf);
    return rc;
}

/* ------------------------------------------------------------------ */
/* a directory of frames */

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static void free_names(char **v, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        free(v[i]);
    free(v);
}

static int list_hdr(const char *dir, char ***names, size_t *count, err_ctx *e)
{
    DIR *d = opendir(dir);
    struct dirent *de;
    char **v = NULL;
    size_t n = 0, cap = 0, entries = 0;
    *names = NULL;
    *count = 0;
    if (!d)
        return err_set(e, "%s: %s", dir, strerror(errno));
    while ((de = readdir(d)) != NULL) {
        size_t l = strlen(de->d_name);
        char *path;
        struct stat st;
        if (!strcmp(de->d_name, ".") || !strcmp(de->d_name, ".."))
            continue;
        entries++;
        /* hidden names include the writers' temporaries; parts of frames
         * rendered with --rows wait for ./r --join */
        if (de->d_name[0] == '.' || !img_format_of(de->d_name) || strstr(de->d_name, ".rows_"))
            continue;
        path = malloc(strlen(dir) + l + 2);
        if (!path)
            break;
        sprintf(path, "%s/%s", dir, de->d_name);
        if (stat(path, &st) != 0 || !S_ISREG(st.st_mode)) {
            free(path);
            continue;
        }
        free(path);
        {
            char **nv = arr_grow(v, n + 1, &cap, sizeof *v, 64);
            if (!nv)
                break;
            v = nv;
        }
        v[n] = malloc(l + 1);
        if (!v[n])
            break;
        memcpy(v[n++], de->d_name, l + 1);
    }
    closedir(d);
    if (de) { /* left the loop early */
        free_names(v, n);
        return err_set(e, "%s: out of memory", dir);
    }
    if (n == 0) {
        free(v);
        char list[64], why[96];
        img_format_list(list, sizeof list);
        snprintf(why, sizeof why, "no file ends in %s", list);
        return err_set(e, "%s: %s: no %s frames to tone-map", dir,
                       entries ? why : "empty directory", list);
    }
    qsort(v, n, sizeof *v, cmp_str);
    {
        /* a frame written in several formats is tone-mapped once, from the
         * name that sorts first (.exr before .hdr): names equal but for
         * their extension (every one a format's) follow one another */
        size_t i, k = 0;
        for (i = 0; i < n; i++) {
            size_t stem = (size_t)(strrchr(v[i], '.') - v[i]);
            if (k && strlen(v[k - 1]) > stem && v[k - 1][stem] == '.' &&
                !strncmp(v[k - 1], v[i], stem) && !strchr(v[k - 1] + stem + 1, '.')) {
                free(v[i]);
                continue;
            }
            v[k++] = v[i];
        }
        n = k;
    }
    *names = v;
    *count = n;
    return 0;
}

int tm_first_frame(const char *dir, char *path, size_t n, err_ctx *e)
{
    char **names;
    size_t count;
    if (list_hdr(dir, &names, &count, e) != 0)
        return -1;
    snprintf(path, n, "%s/%s", dir, names[0]);
    free_names(names, count);
    return 0;
}

static int read_frame(const char *path, img_rgb *im, err_ctx *e)
{
    /* the values pfsinrgbe reads, so that both paths see one image */
    return frame_format(path)->read_pfs(path, im, e);
}

/* the last background rounded, so that a sequence rounds it once */
typedef struct {
    char text[200];
    const img_format *fmt;
    int valid;
    float v[3];
} bg_cache;

/* The frame's background (R_BACKGROUND, black without it) as its file
 * rounds it: written as a 1 x 1 frame of the same format beside the
 * frames (a hidden temporary, removed again) and read back as the frame
 * itself is read, so that it equals the background pixels to the bit. */
static int frame_background(const char *dir, const char *path, bg_cache *c, float bg[3],
                            err_ctx *e)
{
    img_meta m;
    const char *t;
    double d[3];
    const img_format *fmt = frame_format(path);
    int rc;
    char *tmp;
    img_rgb one, back;
    bg[0] = bg[1] = bg[2] = 0;
    if (img_read_meta(path, &m, e) != 0)
        return -1;
    t = img_meta_get(&m, "R_BACKGROUND");
    if (!t || sscanf(t, "%lf %lf %lf", &d[0], &d[1], &d[2]) != 3 ||
        (d[0] == 0 && d[1] == 0 && d[2] == 0))
        return 0; /* black, which every format stores as it is */
    if (c->valid && c->fmt == fmt && !strcmp(c->text, t)) {
        memcpy(bg, c->v, sizeof c->v);
        return 0;
    }
    tmp = malloc(strlen(dir) + 64);
    if (!tmp || img_alloc(&one, 1, 1) != 0) {
        free(tmp);
        return err_set(e, "%s: out of memory", dir);
    }
    sprintf(tmp, "%s/.r_background.%ld.%s", dir, (long)getpid(), fmt->ext);
    one.px[0] = (float)d[0];
    one.px[1] = (float)d[1];
    one.px[2] = (float)d[2];
    rc = fmt->write(tmp, &one, NULL, e);
    if (rc == 0)
        rc = read_frame(tmp, &back, e);
    unlink(tmp);
    free(tmp);
    img_free(&one);
    if (rc != 0)
        return -1;
    memcpy(bg, back.px, 3 * sizeof *bg);
    img_free(&back);
    snprintf(c->text, sizeof c->text, "%s", t);
    c->fmt = fmt;
    c->valid = 1;
    memcpy(c->v, bg, sizeof c->v);
    return 0;
}

/* adds frame `path` (already read into im) to st, without its background
 * unless all_pixels */
static int frame_stats(const char *dir, const char *path, const img_rgb *im, const tm_params *p,
                       bg_cache *c, tm_stats *st, err_ctx *e)
{
    float bg[3];
    if (!p->all_pixels && frame_background(dir, path, c, bg, e) != 0)
        return -1;
    tm_stats_add(st, im, p->all_pixels ? NULL : bg);
    return 0;
}

/* the white level of a frame for the linear operator: its R_WHITE, else
 * the TM_WHITE_PERCENTILE percentile of the luminance p's statistics
 * count (the geometry's, by default); 0 when the frame is black */
static int frame_white(const char *dir, const char *path, const img_rgb *im, const tm_params *p,
                       bg_cache *c, double *white, err_ctx *e)
{
    img_meta m;
    const char *t;
    float lwa, lwmax;
    tm_stats *st;
    *white = 0;
    if (img_read_meta(path, &m, e) != 0)
        return -1;
    t = img_meta_get(&m, "R_WHITE");
    if (t && sscanf(t, "%lf", white) == 1 && *white > 0 && isfinite(*white))
        return 0;
    *white = 0;
    st = tm_stats_new();
    if (!st)
        return err_set(e, "%s: out of memory", path);
    if (frame_stats(dir, path, im, p, c, st, e) != 0) {
        tm_stats_free(st);
        return -1;
    }
    tm_stats_adapt(st, TM_WHITE_PERCENTILE, &lwa, &lwmax);
    tm_stats_free(st);
    *white = lwmax;
    return 0;
}

/* what pfstools cannot do, in one warning */
static void warn_pfstools(const char *dir, const tm_params *p, err_ctx *e)
{
    char list[256] = "";
    if (!p->per_frame)
        strcat(list, ", tone_curve sequence");
    if (!p->all_pixels)
        strcat(list, ", tone_adaptation geometry");
    if (p->percentile < 100)
        strcat(list, ", tone_max_percentile below 100");
    if (p->srgb)
        strcat(list, ", output_encoding srgb");
    if (*list)
        err_warn(e,
                 "%s: pfstools maps each frame alone, from all its pixels, with a plain "
                 "gamma: %s not honoured (tone_mapper builtin honours them)",
                 dir, list + 2);
}

static char *frame_name(const char *dir, const char *name, const char *ext)
{
    size_t l = strlen(name);
    char *out = malloc(strlen(dir) + l + 2);
    if (out)
        sprintf(out, "%s/%.*s%s", dir, (int)(ext ? l - 4 : l), name, ext ? ext : "");
    return out;
}

/* a frame that failed: the first failure's message is e's (fe was e);
 * a later one's (in fe, a spare context) a warning; returns 1 */
static int frame_failed(err_ctx *e, const err_ctx *fe)
{
    if (fe != e)
        err_warn(e, "%s", fe->msg);
    return 1;
}

/* tm_dir's parameters in range, and pfstools there when asked for; 0,
 * or -1 with e set */
static int check_params(const char *dir, const tm_params *p, err_ctx *e)
{
    if (p->mode != TM_AUTO && p->mode != TM_BUILTIN && p->mode != TM_PFSTOOLS)
        return err_set(e, "%s: tone mapping: unknown mode %d (0 auto, 1 built-in, 2 pfstools)",
                       dir, p->mode);
    if (!(p->gamma > 0) || !isfinite(p->gamma))
        return err_set(e, "%s: tone mapping: gamma %g must be positive", dir, p->gamma);
    if (!(p->bias > 0) || p->bias > 1 || !isfinite(p->exposure) || !(p->percentile > 0) ||
        p->percentile > 100)
        return err_set(e, "%s: tone mapping: bias %g, exposure %g or percentile %g out of range",
                       dir, p->bias, p->exposure, p->percentile);
    if (p->linear && p->mode == TM_PFSTOOLS)
        return err_set(e,
                       "%s: tone mapping: pfstools maps with Drago's operator only (set "
                       "tone_operator drago03, or tone_mapper builtin)",
                       dir);
    if (p->mode == TM_PFSTOOLS && !tm_pfstools_available())
        return err_set(e,
                       "%s: tone mapping: pfstools requested but not found on PATH (needs "
                       "pfsinrgbe, pfstmo_drago03, pfsgamma, pfsoutppm)",
                       dir);
    return 0;
}

/* frame im (file in) to 8 bits by the built-in operators into *rgb8
 * (malloc'd): with a curve per frame its statistics (or white) first,
 * else the sequence's *white or *lwa, *lwmax; 0, or -1 with fe set */
static int map_builtin(const char *dir, const char *in, const img_rgb *im, const tm_params *p,
                       bg_cache *bgc, tm_stats *st, double *white, float *lwa, float *lwmax,
                       unsigned char **rgb8, err_ctx *fe)
{
    int rc = 0;
    if (p->per_frame && p->linear) {
        rc = frame_white(dir, in, im, p, bgc, white, fe);
    } else if (p->per_frame) {
        tm_stats_clear(st);
        rc = frame_stats(dir, in, im, p, bgc, st, fe);
        tm_stats_adapt(st, p->percentile, lwa, lwmax);
    }
    if (rc == 0) {
        *rgb8 = malloc((size_t)im->w * (size_t)im->h * 3);
        if (*rgb8 && p->linear && !(*white > 0))
            memset(*rgb8, 0, (size_t)im->w * (size_t)im->h * 3); /* all black */
        else if (!*rgb8 || (p->linear ? tm_map_linear(im, *white, p, *rgb8)
                                      : tm_map(im, *lwa, *lwmax, p, *rgb8)) != 0)
            rc = err_set(fe, "%s: tone mapping: out of memory", in);
    }
    return rc;
}

/* the first pass of one curve for the sequence: every frame's statistics
 * into st, or (the linear operator) its white into whites[*nwhite]; the
 * frames that failed marked in bad and said in e (the first; the others
 * counted); 1 when one failed */
static int sequence_stats(const char *dir, char **names, size_t n, const tm_params *p,
                          bg_cache *bgc, tm_stats *st, double *whites, size_t *nwhite, char *bad,
                          err_ctx *e)
{
    size_t i;
    int failed = 0;
    err_ctx spare;
    for (i = 0; i < n; i++) {
        char *in = frame_name(dir, names[i], NULL);
        img_rgb im;
        err_ctx *fe = failed ? &spare : e;
        if (!in) {
            failed = err_set(e, "%s: out of memory", dir);
            break;
        }
        err_init(&spare, NULL, NULL);
        memset(&im, 0, sizeof im);
        if (read_frame(in, &im, fe) != 0 ||
            (p->linear ? frame_white(dir, in, &im, p, bgc, &whites[*nwhite], fe)
                       : frame_stats(dir, in, &im, p, bgc, st, fe)) != 0)
            failed = bad[i] = frame_failed(e, fe);
        else if (p->linear && whites[*nwhite] > 0)
            (*nwhite)++;
        img_free(&im);
        free(in);
    }
    return failed;
}

int tm_dir(const char *dir, const tm_params *p, const char *sheet, err_ctx *e)
{
    char **names;
    size_t n, i;
    int use_pfs, done = 0, failed = 0;
    char *bad; /* frames that failed: skipped in the second pass */
    err_ctx spare;
    ldr_sheet sh;
    tm_stats *st;
    bg_cache bgc;
    float lwa = 1, lwmax = 0;
    double *whites, white = 0;
    size_t nwhite = 0;
    memset(&sh, 0, sizeof sh);
    memset(&bgc, 0, sizeof bgc);
    if (check_params(dir, p, e))
        return -1;
    use_pfs = !p->linear &&
              (p->mode == TM_PFSTOOLS || (p->mode == TM_AUTO && tm_pfstools_available()));
    if (list_hdr(dir, &names, &n, e) != 0)
        return -1;
    st = tm_stats_new();
    if (!st) {
        free_names(names, n);
        return err_set(e, "%s: out of memory", dir);
    }
    if (use_pfs)
        warn_pfstools(dir, p, e);
    whites = malloc(sizeof *whites * (n + 1));
    bad = calloc(n + 1, 1);
    if (!whites || !bad) {
        free(whites);
        free(bad);
        tm_stats_free(st);
        free_names(names, n);
        return err_set(e, "%s: out of memory", dir);
    }
    /* one curve for the sequence: a first pass for the statistics (the
     * linear operator: every frame's white, then their median) */
    if (!use_pfs && !p->per_frame)
        failed = sequence_stats(dir, names, n, p, &bgc, st, whites, &nwhite, bad, e);
    if (!use_pfs && !p->per_frame && !p->linear)
        tm_stats_adapt(st, p->percentile, &lwa, &lwmax);
    if (p->linear && nwhite > 0) {
        qsort(whites, nwhite, sizeof *whites, arr_cmp_double);
        white = nwhite % 2 ? whites[nwhite / 2]
                           : 0.5 * (whites[nwhite / 2 - 1] + whites[nwhite / 2]);
    }
    for (i = 0; i < n; i++) {
        char *in, *out;
        img_rgb im;
        unsigned char *rgb8 = NULL;
        int w = 0, h = 0, rc = -1;
        err_ctx *fe = failed ? &spare : e;
        if (bad[i])
            continue; /* said in the first pass */
        in = frame_name(dir, names[i], NULL);
        out = frame_name(dir, names[i], ".jpg");
        if (!in || !out) {
            free(in);
            free(out);
            failed = err_set(e, "%s: out of memory", dir);
            break;
        }
        err_init(&spare, NULL, NULL);
        if (read_frame(in, &im, fe) == 0) {
            if (use_pfs) {
                rc = tm_pfstools(in, p->gamma, p->bias, p->exposure, &rgb8, &w, &h, fe);
                if (rc == 0 && (w != im.w || h != im.h))
                    rc = err_set(fe, "%s: tone mapping: pfstools gave %d x %d, not %d x %d", in,
                                 w, h, im.w, im.h);
            } else {
                rc = map_builtin(dir, in, &im, p, &bgc, st, &white, &lwa, &lwmax, &rgb8, fe);
                w = im.w;
                h = im.h;
            }
            if (rc == 0)
                rc = ldr_write_jpeg(out, rgb8, w, h, TM_JPEG_QUALITY, fe);
            /* the sheet takes the first frame's shape; others are resampled to it */
            if (rc == 0 && sheet && !sh.rgb)
                rc = ldr_sheet_init(&sh, (int)n, w, h, TM_SHEET_WIDTH, TM_SHEET_COLUMNS, fe);
            if (rc == 0 && sheet)
                ldr_sheet_put(&sh, (int)i, rgb8, w, h, ldr_sheet_frame_number(names[i]));
            img_free(&im);
        }
        free(rgb8);
        free(in);
        free(out);
        if (rc != 0) {
            /* a damaged frame: the others are mapped all the same */
            failed = frame_failed(e, fe);
            continue;
        }
        done++;
    }
    tm_stats_free(st);
    free(whites);
    free(bad);
    free_names(names, n);
    if (sh.rgb && sheet && ldr_write_jpeg(sheet, sh.rgb, sh.w, sh.h, TM_JPEG_QUALITY, e))
        failed = 1;
    ldr_sheet_free(&sh);
    return done;
}
