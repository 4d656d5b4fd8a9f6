/* fuzz_cfg: libFuzzer harness of the .cfg reader and of --set (cfg.h).
 *
 * For every input:
 *  1. The input is written to fuzz.cfg in a private folder (cfg_load takes
 *     a path) and read by cfg_load(o, path, 1, e) over cfg_defaults().
 *     Failed: the error contract (fuzz.h), the message starting with the
 *     path.  Read: no error recorded, and every option holds a value its
 *     table allows (check_options below).
 *  2. Every line of the input (up to 64 of them, each at most 4095 bytes)
 *     is given to cfg_set_arg() as --set key=value would be, one after the
 *     other on one set of options: a refused one must fail with a message
 *     that starts with "--set", and leave the options as they were; after
 *     all of them every option again holds a value its table allows.
 *  3. Round trip: each option's value as cfg_format() writes it is read
 *     back by cfg_set() into a copy, which must then equal the options to
 *     the bit (what --print-defaults and the frames' metadata rely on).
 *
 * Build and run: make fuzz; tools/fuzz-all (doc/fuzzing.md).
 */
#define FUZZ_HARNESS "fuzz_cfg"

#include <math.h>

#include "cfg.h"
#include "fuzz.h"

#define MAX_LINES 64

static size_t option_size(const cfg_info *c)
{
    return c->type == CFG_VEC3   ? 3 * sizeof(double)
           : c->type == CFG_REAL ? sizeof(double)
                                 : sizeof(int);
}

/* every option within what its table entry allows */
static void check_options(const cfg_options *o, const char *when)
{
    int n, i, k;
    const cfg_info *t = cfg_table(&n);
    char what[200];
    for (i = 0; i < n; i++) {
        const cfg_info *c = &t[i];
        const void *slot = (const char *)o + c->offset;
        snprintf(what, sizeof what, "%s: option %s", when, c->name);
        if (c->type == CFG_ENUM) {
            int v = *(const int *)slot, m = 0;
            while (c->names[m])
                m++;
            if (v < 0 || v >= m)
                fuzz_fail("enum value outside its names", what);
        } else if (c->type == CFG_INT) {
            int v = *(const int *)slot;
            if (v < c->min || v > c->max)
                fuzz_fail("integer outside [min, max]", what);
        } else {
            const double *d = slot;
            int none = !strcmp(c->dflt, "none");
            for (k = 0; k < (c->type == CFG_VEC3 ? 3 : 1); k++) {
                if (isnan(d[k]) && none)
                    continue;
                if (!isfinite(d[k]) || d[k] < c->min || d[k] > c->max)
                    fuzz_fail("number not finite or outside [min, max]", what);
            }
        }
    }
}

/* cfg_format's text of every option, read back, gives the same bits */
static void check_round_trip(const cfg_options *o)
{
    int n, i, profile = -1;
    const cfg_info *t = cfg_table(&n);
    cfg_options copy;
    char buf[256];
    err_ctx e;
    cfg_defaults(&copy);
    /* profile first: setting it resets the options that depend on it */
    for (i = 0; i < n; i++)
        if (!strcmp(t[i].name, "profile"))
            profile = i;
    for (i = -1; i < n; i++) {
        int j = i < 0 ? profile : i;
        if (j < 0 || (i >= 0 && i == profile))
            continue;
        cfg_format(o, j, buf, sizeof buf);
        err_init(&e, NULL, NULL);
        if (cfg_set(&copy, t[j].name, buf, "round trip", &e))
            fuzz_fail("cfg_format's text not read back", e.msg);
    }
    for (i = 0; i < n; i++)
        if (memcmp((const char *)&copy + t[i].offset, (const char *)o + t[i].offset,
                   option_size(&t[i])))
            fuzz_fail("cfg_format's text read back differs", t[i].name);
}

static void set_lines(const uint8_t *data, size_t size)
{
    cfg_options o, before;
    size_t pos = 0;
    int lines = 0;
    char arg[4096];
    cfg_defaults(&o);
    while (pos < size && lines++ < MAX_LINES) {
        const uint8_t *nl = memchr(data + pos, '\n', size - pos);
        size_t len = nl ? (size_t)(nl - (data + pos)) : size - pos;
        err_ctx e;
        if (len < sizeof arg && !memchr(data + pos, 0, len)) {
            memcpy(arg, data + pos, len);
            arg[len] = 0;
            before = o;
            err_init(&e, fuzz_warning, (void *)"--set");
            if (cfg_set_arg(&o, arg, &e)) {
                fuzz_check_failed(&e, "--set", "");
                if (memcmp(&before, &o, sizeof o))
                    fuzz_fail("a refused --set changed the options", arg);
            } else {
                fuzz_check_ok(&e);
            }
        }
        pos += len + 1;
    }
    check_options(&o, "after --set");
    check_round_trip(&o);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_write("fuzz.cfg", data, size);
    cfg_options o;
    err_ctx e;
    int rc;
    cfg_defaults(&o);
    err_init(&e, fuzz_warning, (void *)path);
    rc = cfg_load(&o, path, 1, &e);
    if (rc == 1)
        fuzz_fail("cfg_load says the file it was given does not exist", NULL);
    if (rc != 0) {
        if (rc != -1)
            fuzz_fail("cfg_load returned neither 0, 1 nor -1", NULL);
        fuzz_check_failed(&e, path, ":");
    } else {
        fuzz_check_ok(&e);
        check_options(&o, "after cfg_load");
        check_round_trip(&o);
    }
    set_lines(data, size);
    return 0;
}
