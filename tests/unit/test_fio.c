/* Whole input files (fio.h): a regular file read whole and NUL-ended; a
 * directory, a FIFO or a missing file refused with what it is, at once
 * (issue 15: a directory read as "out of memory for 9223372036854775807
 * bytes", a FIFO blocked forever); the readers that use it say so too. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cfg.h"
#include "fio.h"
#include "tde.h"
#include "tds.h"
#include "util.h"

/* /tmp/r_fio_PID_NAME, holding n bytes of data when data is not NULL */
static const char *tmp_path(const char *name, const char *data, size_t n)
{
    static char path[256];
    snprintf(path, sizeof path, "/tmp/r_fio_%d_%s", (int)getpid(), name);
    if (data) {
        FILE *fp = fopen(path, "wb");
        ck_assert_ptr_nonnull(fp);
        ck_assert_uint_eq(fwrite(data, 1, n, fp), n);
        fclose(fp);
    }
    return path;
}

START_TEST(regular_files_read_whole)
{
    unsigned char *d;
    size_t n;
    err_ctx e;
    const char *p = tmp_path("f.txt", "ab\0cd", 5);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(fio_read(p, 0, &d, &n, &e), 0);
    ck_assert_uint_eq(n, 5);
    ck_assert(memcmp(d, "ab\0cd", 6) == 0); /* and the NUL after them */
    free(d);
    unlink(p);
    ck_assert_int_eq(fio_read(p, 1, &d, &n, &e), 1);
    ck_assert_ptr_null(d);
    ck_assert_int_eq(e.failed, 0);
    ck_assert_int_eq(fio_read(p, 0, &d, &n, &e), -1);
    ck_assert_msg(strstr(e.msg, p) && strstr(e.msg, "No such file"), "%s", e.msg);
}
END_TEST

START_TEST(directories_and_fifos_refused)
{
    unsigned char *d;
    size_t n;
    err_ctx e;
    const char *dir = tmp_path("dir.3ds", NULL, 0);
    char fifo[300];
    tds_file *f;
    tde_file *t;
    cfg_options o;
    ck_assert_int_eq(mkdir(dir, 0700), 0);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(fio_read(dir, 0, &d, &n, &e), -1);
    ck_assert_msg(strstr(e.msg, "is a directory, not a file"), "%s", e.msg);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tds_load(dir, &f, &e), -1);
    ck_assert_msg(strstr(e.msg, "is a directory") && !strstr(e.msg, "memory"), "%s", e.msg);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tde_load(dir, &t, &e), -1);
    ck_assert_msg(strstr(e.msg, "is a directory") && !strstr(e.msg, "memory"), "%s", e.msg);
    err_init(&e, NULL, NULL);
    cfg_defaults(&o);
    ck_assert_int_eq(cfg_load(&o, dir, 0, &e), -1);
    ck_assert_msg(strstr(e.msg, "is a directory"), "%s", e.msg);
    rmdir(dir);
    snprintf(fifo, sizeof fifo, "%s", tmp_path("fifo.3ds", NULL, 0));
    ck_assert_int_eq(mkfifo(fifo, 0600), 0);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(tds_load(fifo, &f, &e), -1); /* returns: no writer is waited for */
    ck_assert_msg(strstr(e.msg, "FIFO"), "%s", e.msg);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(fio_regular(fifo, 0, &e), -1);
    ck_assert_msg(strstr(e.msg, "FIFO"), "%s", e.msg);
    unlink(fifo);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(fio_regular(fifo, 1, &e), 1);
}
END_TEST

START_TEST(nul_byte_in_cfg)
{
    cfg_options o;
    err_ctx e;
    const char *p = tmp_path("nul.cfg", "res_x 64\nres_y 3\0002\n", 19);
    cfg_defaults(&o);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(cfg_load(&o, p, 1, &e), -1);
    ck_assert_msg(strstr(e.msg, ":2: a NUL byte at column 8"), "%s", e.msg);
    ck_assert_int_eq(o.res_x, 64);
    unlink(p);
}
END_TEST

Suite *suite_fio(void)
{
    Suite *s = suite_create("fio");
    TCase *t = tcase_create("fio");
    tcase_set_timeout(t, 20);
    tcase_add_test(t, regular_files_read_whole);
    tcase_add_test(t, directories_and_fifos_refused);
    tcase_add_test(t, nul_byte_in_cfg);
    suite_add_tcase(s, t);
    return s;
}
