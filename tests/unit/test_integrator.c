/* The integrator table (integrator.h): one descriptor per mode of cfg.h's
 * list, at its value and with its name, and option lists that name
 * options cfg knows, each read by some integrator, none listed twice. */
#include <string.h>

#include "integrator.h"
#include "util.h"

/* cfg's names of the render_mode option's values */
static const char *const *mode_names(void)
{
    int i, n;
    const cfg_info *t = cfg_table(&n);
    for (i = 0; i < n && strcmp(t[i].name, CFG_MODE); i++)
        ;
    ck_assert_int_lt(i, n);
    return t[i].names;
}

START_TEST(one_descriptor_per_mode)
{
    const char *const *names = mode_names();
    cfg_options o;
    int m;
    cfg_defaults(&o);
    for (m = 0; names[m] && m < CFG_NMODES; m++) {
        const integrator *ig;
        o.render_mode = m;
        ig = integrator_get(&o);
        ck_assert_int_eq(ig->mode, m);
        ck_assert_str_eq(ig->name, names[m]);
        ck_assert(ig->radiance != NULL);
        ck_assert_ptr_nonnull(ig->reads);
    }
    ck_assert_int_eq(m, CFG_NMODES);
    /* then RM_AUTO, the last value, which is no integrator (the pilot
     * picks one at load, render.c) */
    ck_assert_str_eq(names[RM_AUTO], "RM_AUTO");
    ck_assert_ptr_null(names[RM_AUTO + 1]);
    o.render_mode = RM_AUTO;
    ck_assert_ptr_null(integrator_get(&o));
    /* a value past the list is no mode, not the last one */
    o.render_mode = RM_AUTO + 1;
    ck_assert_ptr_null(integrator_get(&o));
    o.render_mode = -1;
    ck_assert_ptr_null(integrator_get(&o));
}
END_TEST

START_TEST(option_lists_name_options)
{
    cfg_options o;
    int m, r, k, n, q, seen = 0;
    const char *listed[64];
    const cfg_info *t = cfg_table(&n);
    cfg_defaults(&o);
    for (m = 0; m < CFG_NMODES; m++) {
        const integrator *ig;
        o.render_mode = m;
        ig = integrator_get(&o);
        for (r = 0; ig->reads[r]; r++)
            for (k = 0; ig->reads[r][k]; k++) {
                const char *key = ig->reads[r][k];
                int i, again = 0;
                for (i = 0; i < n && strcmp(t[i].name, key); i++)
                    ;
                ck_assert_msg(i < n, "%s reads '%s', which is no option", ig->name, key);
                /* a list read by several integrators is met once per reader:
                 * the same pointer; the same name in another list is not */
                for (q = 0; q < seen; q++)
                    if (listed[q] == key)
                        again = 1;
                    else
                        ck_assert_msg(strcmp(listed[q], key), "'%s' is in two lists", key);
                if (!again && seen < 64)
                    listed[seen++] = key;
            }
    }
    ck_assert_int_gt(seen, 0);
}
END_TEST

Suite *suite_integrator(void)
{
    Suite *s = suite_create("integrator");
    TCase *t = tcase_create("integrator");
    tcase_add_test(t, one_descriptor_per_mode);
    tcase_add_test(t, option_lists_name_options);
    suite_add_tcase(s, t);
    return s;
}
