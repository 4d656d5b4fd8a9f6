/* Options: the thesis defaults (sec. 4.2.2 table, typed in here from the
 * thesis, not from the code), cfg/default.cfg matching them, errors that
 * name file and line, and the order default.cfg < scene.cfg < --set. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cfg.h"
#include "util.h"

START_TEST(thesis_defaults)
{
    cfg_options o;
    err_ctx e;
    err_init(&e, NULL, NULL);
    cfg_defaults(&o);
    ck_assert_int_eq(cfg_set(&o, "profile", "thesis", "test", &e), 0);
    ck_assert_int_eq(o.render_mode, RM_MONTE_CARLO_FAST);
    ck_assert_int_eq(o.res_x, 512);
    ck_assert_int_eq(o.res_y, 512);
    ck_assert_int_eq(o.recursion, 3);
    ck_assert_int_eq(o.shadow_ray_samples, 10);
    ck_assert_double_eq(o.refraction_index, 1.5);
    ck_assert_double_eq(o.gamma_correction, 2.2);
    ck_assert_int_eq(o.caustic_reflection, CR_MIRROR);
    ck_assert_double_eq(o.max_search_dist, 100.0);
    ck_assert_int_eq(o.max_photon_count, 20000);
    ck_assert_int_eq(o.estimate_photon_count, 300);
    ck_assert_int_eq(o.max_caustic_photon_count, 20000);
    ck_assert_int_eq(o.estimate_caustic_photon_count, 50);
    ck_assert_int_eq(o.final_gather_diffuse_samples, 6);
    ck_assert_int_eq(o.final_gather_specular_samples, 32);
    ck_assert_int_eq(o.kernel_type, KERNEL_EPANECHNIKOV);
    ck_assert_int_eq(o.temporal_filter_type, TEMPORAL_FILTER_NONE);
    ck_assert_int_eq(o.temporal_filter_size, 7);
    ck_assert_double_eq(o.temporal_filter_alpha, 0.33);
    ck_assert_int_eq(o.bilateral, 0);
    /* doc/conventions.md */
    ck_assert_double_eq(o.light_power, 1000);
    ck_assert_int_eq(o.pixel_samples, 1);
    ck_assert_int_eq(o.background, 0);
    ck_assert_int_eq(o.precompute_irradiance, 0);
}
END_TEST

START_TEST(profile_order)
{
    /* `profile` sets the options that depend on it; what comes after it
     * overrides it, what came before it is overridden */
    cfg_options o, d;
    err_ctx e;
    const cfg_info *t;
    int n, i, differ = 0;
    err_init(&e, NULL, NULL);
    cfg_defaults(&d);
    ck_assert_int_eq(d.profile, PROFILE_DEFAULT);
    ck_assert_int_eq(d.precompute_irradiance, 1);
    o = d;
    ck_assert_int_eq(cfg_set(&o, "precompute_irradiance", "1", "test", &e), 0);
    ck_assert_int_eq(cfg_set(&o, "profile", "thesis", "test", &e), 0);
    ck_assert_int_eq(o.precompute_irradiance, 0);
    ck_assert(cfg_is_default(&o, "precompute_irradiance"));
    ck_assert_int_eq(cfg_set(&o, "precompute_irradiance", "1", "test", &e), 0);
    ck_assert_int_eq(o.precompute_irradiance, 1);
    ck_assert(!cfg_is_default(&o, "precompute_irradiance"));
    /* back to the default profile: exactly the defaults again */
    ck_assert_int_eq(cfg_set(&o, "profile", "default", "test", &e), 0);
    ck_assert(memcmp(&o, &d, sizeof o) == 0);
    /* every option that depends on the profile has a thesis value that
     * parses and differs from its default */
    t = cfg_table(&n);
    for (i = 0; i < n; i++)
        if (t[i].thesis_dflt) {
            ck_assert_msg(strcmp(t[i].thesis_dflt, t[i].dflt) != 0, "%s", t[i].name);
            ck_assert_int_eq(cfg_set(&o, t[i].name, t[i].thesis_dflt, "test", &e), 0);
            ck_assert(!cfg_is_default(&o, t[i].name));
            differ++;
        }
    ck_assert_int_gt(differ, 0);
}
END_TEST

static const char *tmpfile_with(const char *name, const char *text)
{
    static char path[256];
    FILE *fp;
    snprintf(path, sizeof path, "/tmp/r_cfg_%d_%s", (int)getpid(), name);
    fp = fopen(path, "w");
    ck_assert_ptr_nonnull(fp);
    fputs(text, fp);
    fclose(fp);
    return path;
}

START_TEST(default_cfg_lists_every_option)
{
    /* the shipped cfg/default.cfg sets every option to its default */
    cfg_options a, b;
    err_ctx e;
    const cfg_info *t;
    int n, i;
    FILE *fp = fopen("cfg/default.cfg", "r");
    char line[1024], *text = calloc(1, 1 << 16);
    ck_assert_ptr_nonnull(fp);
    while (fgets(line, sizeof line, fp))
        strcat(text, line);
    fclose(fp);
    t = cfg_table(&n);
    for (i = 0; i < n; i++) {
        char needle[128];
        snprintf(needle, sizeof needle, "\n%s %s\n", t[i].name, t[i].dflt);
        ck_assert_msg(strstr(text, needle) != NULL, "cfg/default.cfg lacks '%s %s'", t[i].name,
                      t[i].dflt);
    }
    free(text);
    cfg_defaults(&a);
    memset(&b, 0x5a, sizeof b);
    cfg_defaults(&b);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(cfg_load(&b, "cfg/default.cfg", 1, &e), 0);
    ck_assert(memcmp(&a, &b, sizeof a) == 0);
}
END_TEST

/* issue 15: the ray tree's cutoff is an extension; profile thesis keeps
 * the recursion by depth alone */
START_TEST(ray_weight_cutoff_profiles)
{
    cfg_options o;
    err_ctx e;
    cfg_defaults(&o);
    ck_assert_double_eq_tol(o.ray_weight_cutoff, 1e-3, 1e-18);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(cfg_set(&o, "profile", "thesis", "t", &e), 0);
    ck_assert_double_eq(o.ray_weight_cutoff, 0);
    ck_assert_int_eq(cfg_set(&o, "ray_weight_cutoff", "2", "t", &e), -1);
}
END_TEST

START_TEST(errors_name_file_and_line)
{
    cfg_options o;
    err_ctx e;
    const char *p;
    cfg_defaults(&o);
    err_init(&e, NULL, NULL);
    p = tmpfile_with("a.cfg", "# comment\nres_x 64\n\nres_y  32   # trailing\nbogus 1\n");
    ck_assert_int_eq(cfg_load(&o, p, 1, &e), -1);
    ck_assert_ptr_nonnull(strstr(e.msg, ":5: unknown option 'bogus'"));
    ck_assert_int_eq(o.res_x, 64);
    ck_assert_int_eq(o.res_y, 32);
    err_init(&e, NULL, NULL);
    p = tmpfile_with("b.cfg", "render_mode RM_FAST\n");
    ck_assert_int_eq(cfg_load(&o, p, 1, &e), -1);
    ck_assert_ptr_nonnull(strstr(e.msg, ":1: bad value 'RM_FAST' for render_mode"));
    err_init(&e, NULL, NULL);
    p = tmpfile_with("c.cfg", "res_x 12x\n");
    ck_assert_int_eq(cfg_load(&o, p, 1, &e), -1);
    ck_assert_ptr_nonnull(strstr(e.msg, ":1: bad value '12x'"));
    err_init(&e, NULL, NULL);
    p = tmpfile_with("d.cfg", "res_x 0\n");
    ck_assert_int_eq(cfg_load(&o, p, 1, &e), -1);
    ck_assert_ptr_nonnull(strstr(e.msg, "outside"));
    err_init(&e, NULL, NULL);
    p = tmpfile_with("e.cfg", "gamma_correction\n");
    ck_assert_int_eq(cfg_load(&o, p, 1, &e), -1);
    ck_assert_ptr_nonnull(strstr(e.msg, ":1: option 'gamma_correction' has no value"));
    err_init(&e, NULL, NULL);
    p = tmpfile_with("f.cfg", "max_search_dist nan\n");
    ck_assert_int_eq(cfg_load(&o, p, 1, &e), -1);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(cfg_load(&o, "/nonexistent/x.cfg", 0, &e), 1);
    ck_assert_int_eq(cfg_load(&o, "/nonexistent/x.cfg", 1, &e), -1);
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(cfg_set_arg(&o, "kernel_type=KERNEL_CONE", &e), 0);
    ck_assert_int_eq(o.kernel_type, KERNEL_CONE);
    ck_assert_int_eq(cfg_set_arg(&o, "kernel_type", &e), -1);
}
END_TEST

START_TEST(byte_order_mark)
{
    /* issue 22: Windows Notepad starts a UTF-8 file with EF BB BF; without
     * skipping it the first option was "\xEF\xBB\xBFres_x", unknown */
    cfg_options o;
    err_ctx e;
    const char *p;
    cfg_defaults(&o);
    err_init(&e, NULL, NULL);
    p = tmpfile_with("bom.cfg", "\xEF\xBB\xBFres_x 64\r\nres_y 32\r\n");
    ck_assert_msg(cfg_load(&o, p, 1, &e) == 0, "%s", e.msg);
    ck_assert_int_eq(o.res_x, 64);
    ck_assert_int_eq(o.res_y, 32);
    unlink(p);
    /* only at the start: one further down is still a wrong name */
    err_init(&e, NULL, NULL);
    p = tmpfile_with("bom2.cfg", "res_x 64\n\xEF\xBB\xBFres_y 32\n");
    ck_assert_int_eq(cfg_load(&o, p, 1, &e), -1);
    ck_assert_ptr_nonnull(strstr(e.msg, ":2: unknown option"));
    unlink(p);
    /* UTF-16 (Notepad's "Unicode") is said as such, not as a NUL byte */
    err_init(&e, NULL, NULL);
    p = tmpfile_with("u16.cfg", "\xFF\xFEr");
    ck_assert_int_eq(cfg_load(&o, p, 1, &e), -1);
    ck_assert_msg(strstr(e.msg, "u16.cfg: saved as UTF-16"), "%s", e.msg);
    unlink(p);
}
END_TEST

Suite *suite_cfg(void)
{
    Suite *s = suite_create("cfg");
    TCase *t = tcase_create("cfg");
    tcase_add_test(t, thesis_defaults);
    tcase_add_test(t, default_cfg_lists_every_option);
    tcase_add_test(t, profile_order);
    tcase_add_test(t, errors_name_file_and_line);
    tcase_add_test(t, ray_weight_cutoff_profiles);
    tcase_add_test(t, byte_order_mark);
    suite_add_tcase(s, t);
    return s;
}
