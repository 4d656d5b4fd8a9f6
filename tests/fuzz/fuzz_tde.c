/* fuzz_tde: libFuzzer harness of the .3de reader (tde.h).
 *
 * For every input it calls tde_parse() on the bytes as they are (no NUL
 * after them, so a read past the end shows under ASan).  Failed: no file
 * comes back and the error contract holds (fuzz.h), the message starting
 * with "fuzz.3de".  Parsed: no error recorded, and the file is sane: its
 * path is the name given; every light and material has a NUL-terminated,
 * non-empty name and a line number within the input's lines, in
 * increasing order; a light's colour and intensity are finite, not
 * negative, and their products at most TDE_EXITANCE_MAX; a material sets
 * only TDE_* bits, its kd/ks/kt/kr in [0, 1], ri finite and > 0, ns finite
 * and >= 0 where set.  Then tde_free().
 *
 * Build and run: make fuzz; tools/fuzz-all (doc/fuzzing.md).
 */
#define FUZZ_HARNESS "fuzz_tde"

#include <math.h>

#include "fuzz.h"
#include "tde.h"

#define FUZZ_NAME "fuzz.3de"

static void check_name(const char *name, int quoted, int line, int lines, int *last)
{
    if (memchr(name, 0, TDE_NAME_MAX) == NULL)
        fuzz_fail("material name not NUL-terminated", NULL);
    if (!name[0])
        fuzz_fail("empty material name", NULL);
    if (quoted != 0 && quoted != 1)
        fuzz_fail("quoted is neither 0 nor 1", name);
    if (line < 1 || line > lines || line < *last)
        fuzz_fail("line number outside the input or out of order", name);
    *last = line;
}

static void check_rgb01(const double v[3], const char *what, const char *name)
{
    int k;
    for (k = 0; k < 3; k++)
        if (!(v[k] >= 0 && v[k] <= 1))
            fuzz_fail(what, name);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    tde_file *f = (tde_file *)&f; /* a non-NULL value tde_parse must overwrite */
    err_ctx e;
    int i, k, lines = 1, last = 0;
    size_t j;
    err_init(&e, fuzz_warning, (void *)FUZZ_NAME);
    if (tde_parse((const char *)data, size, FUZZ_NAME, &f, &e) != 0) {
        if (f != NULL)
            fuzz_fail("tde_parse failed but returned a file", NULL);
        fuzz_check_failed(&e, FUZZ_NAME, ":");
        return 0;
    }
    if (f == NULL)
        fuzz_fail("tde_parse succeeded without a file", NULL);
    fuzz_check_ok(&e);
    for (j = 0; j < size; j++)
        lines += data[j] == '\n';
    if (strcmp(f->path, FUZZ_NAME))
        fuzz_fail("the file's path is not the name given", f->path);
    if (f->nlights < 0 || f->nmats < 0 || (f->nlights && !f->lights) || (f->nmats && !f->mats))
        fuzz_fail("bad counts of lights or materials", NULL);
    for (i = 0; i < f->nlights; i++) {
        const tde_light *l = &f->lights[i];
        check_name(l->material, l->quoted, l->line, lines, &last);
        if (!(isfinite(l->intensity) && l->intensity >= 0))
            fuzz_fail("light intensity not finite or negative", l->material);
        for (k = 0; k < 3; k++)
            if (!(isfinite(l->rgb[k]) && l->rgb[k] >= 0 &&
                  l->rgb[k] * l->intensity <= TDE_EXITANCE_MAX))
                fuzz_fail("light colour not finite, negative or beyond TDE_EXITANCE_MAX",
                          l->material);
    }
    last = 0;
    for (i = 0; i < f->nmats; i++) {
        const tde_material *m = &f->mats[i];
        check_name(m->material, m->quoted, m->line, lines, &last);
        if (m->set & ~(unsigned)(TDE_KD | TDE_KS | TDE_KT | TDE_KR | TDE_RI | TDE_NS))
            fuzz_fail("material sets unknown bits", m->material);
        if (m->set & TDE_KD)
            check_rgb01(m->kd, "kd outside [0, 1]", m->material);
        if (m->set & TDE_KS)
            check_rgb01(m->ks, "ks outside [0, 1]", m->material);
        if (m->set & TDE_KT)
            check_rgb01(m->kt, "kt outside [0, 1]", m->material);
        if (m->set & TDE_KR)
            check_rgb01(m->kr, "kr outside [0, 1]", m->material);
        if ((m->set & TDE_RI) && !(isfinite(m->ri) && m->ri > 0))
            fuzz_fail("ri not finite or not > 0", m->material);
        if ((m->set & TDE_NS) && !(isfinite(m->ns) && m->ns >= 0))
            fuzz_fail("ns not finite or negative", m->material);
    }
    tde_free(f);
    return 0;
}
