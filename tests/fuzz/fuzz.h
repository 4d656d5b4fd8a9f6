/* fuzz.h: what the libFuzzer harnesses of tests/fuzz/ share (doc/fuzzing.md).
 *
 * A harness defines FUZZ_HARNESS (its name, for messages) before including
 * this.  A violated check prints one line "NAME: check failed: ..." to
 * stderr and traps, so that libFuzzer reports it as a crash and saves the
 * input.  Loaders that take only a path get the input written to a file of
 * a private temporary folder (mkdtemp under $TMPDIR, else /dev/shm, else
 * /tmp), made once per process and removed at exit; a harness that dies
 * leaves it behind (tools/fuzz-all points $TMPDIR into its own folder).
 * A file in memory: rewriting one on this machine's ext4 made fuzz_cfg 5x
 * slower (250 against 1200 executions a second, the process mostly
 * waiting: 1.8 s of CPU in 11.9 s; ext4 flushes a file truncated and
 * written again when it is closed, auto_da_alloc).
 *
 * The error contract of err.h checked for every loader: a failed load
 * leaves a NUL-terminated, non-empty message that starts with the file's
 * name and ": "; a successful one records no error; every warning is
 * non-empty and names the file too (but err_warn's "further warnings are
 * not shown").
 */
#ifndef FUZZ_H
#define FUZZ_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "err.h"

#ifndef FUZZ_HARNESS
#error "define FUZZ_HARNESS before including fuzz.h"
#endif

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static inline void fuzz_fail(const char *what, const char *detail)
{
    fprintf(stderr, FUZZ_HARNESS ": check failed: %s%s%s\n", what, detail ? ": " : "",
            detail ? detail : "");
    __builtin_trap();
}

/* a failed load: the message says what and starts with `name` and `sep`
 * (": " after a file's name) */
static inline void fuzz_check_failed(const err_ctx *e, const char *name, const char *sep)
{
    size_t l = strlen(name);
    if (memchr(e->msg, 0, sizeof e->msg) == NULL)
        fuzz_fail("error message not NUL-terminated", NULL);
    if (!e->failed)
        fuzz_fail("the load failed without err_set", e->msg);
    if (e->msg[0] == 0)
        fuzz_fail("the load failed with an empty message", NULL);
    if (strncmp(e->msg, name, l) != 0 || strncmp(e->msg + l, sep, strlen(sep)) != 0)
        fuzz_fail("error message does not start with the file's name", e->msg);
}

/* a successful load: nothing recorded */
static inline void fuzz_check_ok(const err_ctx *e)
{
    if (e->failed || e->msg[0])
        fuzz_fail("the load succeeded but recorded an error", e->msg);
}

/* warnings (err_init(&e, fuzz_warning, (void *)name)): each names the file,
 * but for err_warn's own line after ERR_WARN_SHOWN of them */
static inline void fuzz_warning(void *user, const char *msg)
{
    const char *name = user;
    if (!msg || !msg[0])
        fuzz_fail("empty warning", NULL);
    if (!strstr(msg, name) && strcmp(msg, "further warnings are not shown"))
        fuzz_fail("warning does not name the file", msg);
}

/* ---- the private temporary folder ---------------------------------------- */

#define FUZZ_FILES 8
typedef struct {
    char dir[512];
    char path[FUZZ_FILES][600];
    int n;
} fuzz_tmp;

static inline fuzz_tmp *fuzz_tmp_state(void)
{
    static fuzz_tmp t;
    return &t;
}

static inline void fuzz_tmp_remove(void)
{
    fuzz_tmp *t = fuzz_tmp_state();
    int i;
    for (i = 0; i < t->n; i++)
        unlink(t->path[i]);
    if (t->dir[0])
        rmdir(t->dir);
}

/* the path of file `name` in the private folder (made on the first call) */
static inline const char *fuzz_path(const char *name)
{
    fuzz_tmp *t = fuzz_tmp_state();
    int i;
    if (!t->dir[0]) {
        const char *base = getenv("TMPDIR");
        if (!base || !base[0])
            base = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
        snprintf(t->dir, sizeof t->dir, "%s/" FUZZ_HARNESS ".XXXXXX", base);
        if (!mkdtemp(t->dir)) {
            perror(t->dir);
            abort();
        }
        atexit(fuzz_tmp_remove);
    }
    for (i = 0; i < t->n; i++)
        if (!strcmp(strrchr(t->path[i], '/') + 1, name))
            return t->path[i];
    if (t->n == FUZZ_FILES)
        abort(); /* the harness's own mistake: too many names */
    snprintf(t->path[t->n], sizeof t->path[0], "%s/%s", t->dir, name);
    return t->path[t->n++];
}

/* the input as the file `name` of the private folder; its path */
static inline const char *fuzz_write(const char *name, const uint8_t *data, size_t size)
{
    const char *path = fuzz_path(name);
    FILE *fp = fopen(path, "wb");
    if (!fp || (size && fwrite(data, 1, size, fp) != size) || fclose(fp)) {
        perror(path); /* the machine's trouble, not a finding: stop */
        abort();
    }
    return path;
}

#endif
