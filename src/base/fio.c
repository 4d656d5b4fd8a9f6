/* fio: reading whole input files without blocking, writing output files
 * atomically (fio.h). */
#include "fio.h"

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* what a file that is not a regular one is, for the message */
static const char *kind(mode_t m)
{
    if (S_ISDIR(m))
        return "a directory";
    if (S_ISFIFO(m))
        return "a FIFO (named pipe)";
    if (S_ISSOCK(m))
        return "a socket";
    if (S_ISCHR(m) || S_ISBLK(m))
        return "a device";
    return "not a regular file";
}

static int not_regular(const char *path, mode_t m, err_ctx *e)
{
    return err_set(e, "%s: is %s, not a file", path, kind(m));
}

int fio_regular(const char *path, int missing_ok, err_ctx *e)
{
    struct stat st;
    if (stat(path, &st) != 0) {
        if (errno == ENOENT && missing_ok)
            return 1;
        return err_set(e, "%s: %s", path, strerror(errno));
    }
    return S_ISREG(st.st_mode) ? 0 : not_regular(path, st.st_mode, e);
}

int fio_read(const char *path, int missing_ok, unsigned char **buf, size_t *n, err_ctx *e)
{
    struct stat st;
    unsigned char *b = NULL;
    size_t got = 0, size;
    int fd;
    *buf = NULL;
    *n = 0;
    /* O_NONBLOCK: opening a FIFO for reading would wait for a writer */
    fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        if (errno == ENOENT && missing_ok)
            return 1;
        return err_set(e, "%s: %s", path, strerror(errno));
    }
    if (fstat(fd, &st) != 0) {
        err_record(e, "%s: cannot read: %s", path, strerror(errno));
        goto fail;
    }
    if (!S_ISREG(st.st_mode)) {
        not_regular(path, st.st_mode, e);
        goto fail;
    }
    if ((unsigned long long)st.st_size >= (size_t)-1) {
        err_record(e, "%s: too large to read (%lld bytes)", path, (long long)st.st_size);
        goto fail;
    }
    size = (size_t)st.st_size;
    b = malloc(size + 1);
    if (!b) {
        err_record(e, "%s: out of memory for its %zu bytes", path, size);
        goto fail;
    }
    while (got < size) {
        ssize_t r = read(fd, b + got, size - got);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0) {
            err_record(e, "%s: read error: %s", path, strerror(errno));
            goto fail;
        }
        if (r == 0) {
            err_record(e, "%s: the file shrank while being read (%zu of %zu bytes)", path, got,
                       size);
            goto fail;
        }
        got += (size_t)r;
    }
    close(fd);
    b[size] = 0;
    *buf = b;
    *n = size;
    return 0;
fail:
    free(b);
    close(fd);
    return -1;
}

int fio_line(const unsigned char *d, size_t n, size_t *pos, char *line, size_t cap, size_t *col)
{
    size_t len = 0;
    int rc = 0;
    for (; *pos < n && d[*pos] != '\n'; ++*pos) {
        if (rc)
            continue; /* the rest of a bad line */
        if (d[*pos] == 0) {
            *col = len + 1;
            rc = FIO_NUL;
        } else if (len >= cap - 2) {
            rc = FIO_LONG;
        } else {
            line[len++] = (char)d[*pos];
        }
    }
    ++*pos;
    line[len] = 0;
    return rc;
}

char *fio_words(char *p, char **rest)
{
    char *key, *q;
    while (isspace((unsigned char)*p))
        p++;
    q = p + strlen(p);
    while (q > p && isspace((unsigned char)q[-1]))
        *--q = 0;
    if (!*p)
        return NULL;
    key = p;
    while (*p && !isspace((unsigned char)*p))
        p++;
    if (*p)
        *p++ = 0;
    while (isspace((unsigned char)*p))
        p++;
    *rest = p;
    return key;
}

/* ------------------------------------------------------------------ */
/* atomic files: a temporary beside the target, renamed when complete.
 * The temporary is created with O_EXCL under a name no other writer uses
 * (pid and attempt number), with mode 0666 so that the umask applies as
 * for any new file (mkstemp would leave every frame 0600). */

int fio_atomic_open(fio_atomic *af, const char *path, err_ctx *e)
{
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    size_t dirlen = (size_t)(base - path), n;
    int i, fd = -1;
    af->tmp = NULL;
    af->fp = NULL;
    if (!*base)
        return err_set(e, "%s: write: not a file name", path);
    n = strlen(path) + 64;
    af->tmp = malloc(n);
    if (!af->tmp)
        return err_set(e, "%s: write: out of memory", path);
    for (i = 0; i < 1000 && fd < 0; i++) {
        snprintf(af->tmp, n, "%.*s.%s.%ld-%d.tmp", (int)dirlen, path, base, (long)getpid(), i);
        fd = open(af->tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd < 0 && errno != EEXIST)
            break;
    }
    if (fd < 0) {
        int err = errno;
        free(af->tmp);
        af->tmp = NULL;
        return err_set(e, "%s: write: cannot create a temporary file beside it: %s", path,
                       strerror(err));
    }
    af->fp = fdopen(fd, "wb");
    if (!af->fp) {
        int err = errno;
        close(fd);
        unlink(af->tmp);
        free(af->tmp);
        af->tmp = NULL;
        return err_set(e, "%s: write: %s", path, strerror(err));
    }
    return 0;
}

void fio_atomic_abort(fio_atomic *af)
{
    if (af->fp)
        fclose(af->fp);
    if (af->tmp) {
        unlink(af->tmp);
        free(af->tmp);
    }
    af->fp = NULL;
    af->tmp = NULL;
}

/* fsync before the rename: the rename must not reach the disk before the
 * data does, or a crash could still leave an empty frame. */
int fio_atomic_commit(fio_atomic *af, const char *path, err_ctx *e)
{
    int bad = fflush(af->fp) != 0 || ferror(af->fp) || fsync(fileno(af->fp)) != 0;
    int err = errno;
    if (fclose(af->fp) != 0 && !bad) {
        bad = 1;
        err = errno;
    }
    af->fp = NULL;
    if (!bad && rename(af->tmp, path) != 0) {
        bad = 1;
        err = errno;
    }
    if (bad) {
        fio_atomic_abort(af);
        return err_set(e, "%s: write: %s", path, strerror(err));
    }
    free(af->tmp);
    af->tmp = NULL;
    return 0;
}
