/* tm_pfs: tone mapping through pfstools' programs, piped (tm.h). */
#include "tm.h"

#include "arr.h"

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
    const img_format *fmt;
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
    fmt = img_format_of(hdr_path); /* a name of no format is read as RGBE */
    progs[0] = (fmt ? fmt : &img_formats[0])->pfs_in;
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
