/* The .3de reader: names with spaces, optional coefficient lines, errors
 * with line numbers. */
#include <string.h>

#include "tde.h"
#include "util.h"

static tde_file *parse(const char *text, err_ctx *e)
{
    tde_file *f = NULL;
    err_init(e, NULL, NULL);
    tde_parse(text, strlen(text), "s.3de", &f, e);
    return f;
}

START_TEST(lights_and_materials)
{
    err_ctx e;
    tde_file *f =
        parse("# area lights\nlom Light 1 0.5 0.25 100\nlom  Big Lamp 01   1 1 1 2.5\n"
              "mat Glass\nkt 1 1 1\nri 1.5\nmat Chrome Ball\nkr 0.9 0.9 0.9\nkd 0 0 0\nns 64\n",
              &e);
    ck_assert_msg(f != NULL, "%s", e.msg);
    ck_assert_int_eq(f->nlights, 2);
    ck_assert_str_eq(f->lights[0].material, "Light");
    ck_assert_double_eq(f->lights[0].rgb[1], 0.5);
    ck_assert_double_eq(f->lights[0].intensity, 100);
    ck_assert_str_eq(f->lights[1].material, "Big Lamp 01");
    ck_assert_double_eq(f->lights[1].intensity, 2.5);
    ck_assert_int_eq(f->lights[1].line, 3);
    ck_assert_int_eq(f->nmats, 2);
    ck_assert_str_eq(f->mats[0].material, "Glass");
    ck_assert_uint_eq(f->mats[0].set, TDE_KT | TDE_RI);
    ck_assert_double_eq(f->mats[0].ri, 1.5);
    ck_assert_str_eq(f->mats[1].material, "Chrome Ball");
    ck_assert_uint_eq(f->mats[1].set, TDE_KR | TDE_KD | TDE_NS);
    ck_assert_double_eq(f->mats[1].ns, 64);
    ck_assert_int_eq(f->mats[1].line, 7);
    tde_free(f);
}
END_TEST

START_TEST(quoted_names)
{
    /* pyramob.3DS's only material is "Gold " (a trailing space): quotes
     * keep the spaces, and a '#' inside them; the flag tells the scene to
     * match exactly */
    err_ctx e;
    tde_file *f = parse("lom \"Gold \" 1 1 1 80 # lamp\nlom Gold 1 1 1 2\n"
                        "mat \" Gold #1\"   # comment\nkd 0.1 0.2 0.3\nmat Gold\nks 0 0 0\n",
                        &e);
    ck_assert_msg(f != NULL, "%s", e.msg);
    ck_assert_int_eq(f->nlights, 2);
    ck_assert_str_eq(f->lights[0].material, "Gold ");
    ck_assert_int_eq(f->lights[0].quoted, 1);
    ck_assert_double_eq(f->lights[0].intensity, 80);
    ck_assert_double_eq(f->lights[0].rgb[2], 1);
    ck_assert_str_eq(f->lights[1].material, "Gold");
    ck_assert_int_eq(f->lights[1].quoted, 0);
    ck_assert_int_eq(f->nmats, 2);
    ck_assert_str_eq(f->mats[0].material, " Gold #1");
    ck_assert_int_eq(f->mats[0].quoted, 1);
    ck_assert_uint_eq(f->mats[0].set, TDE_KD);
    ck_assert_str_eq(f->mats[1].material, "Gold");
    ck_assert_int_eq(f->mats[1].quoted, 0);
    tde_free(f);
    ck_assert_ptr_null(parse("mat \"Gold \n", &e));
    ck_assert_ptr_nonnull(strstr(e.msg, "s.3de:1: the quoted material name has no closing"));
    ck_assert_ptr_null(parse("mat \"Gold\" x\n", &e));
    ck_assert_ptr_nonnull(strstr(e.msg, "text after the quoted material name"));
    ck_assert_ptr_null(parse("lom \"\" 1 1 1 1\n", &e));
    ck_assert_ptr_nonnull(strstr(e.msg, "empty material name"));
    ck_assert_ptr_null(parse("lom \"Gold \" 1 1 1\n", &e));
    ck_assert_ptr_nonnull(strstr(e.msg, "'lom' needs numbers"));
}
END_TEST

START_TEST(bad_lines)
{
    err_ctx e;
    ck_assert_ptr_null(parse("lom Light 1 1 100\n", &e));
    ck_assert_ptr_nonnull(strstr(e.msg, "s.3de:1:"));
    ck_assert_ptr_null(parse("mat A\nkd 1 1\n", &e));
    ck_assert_ptr_nonnull(strstr(e.msg, "s.3de:2: 'kd' needs three numbers"));
    ck_assert_ptr_null(parse("mat A\nkt 1 2 1\n", &e));
    ck_assert_ptr_nonnull(strstr(e.msg, "outside [0, 1]"));
    ck_assert_ptr_null(parse("kd 1 1 1\n", &e));
    ck_assert_ptr_nonnull(strstr(e.msg, "outside a 'mat' block"));
    ck_assert_ptr_null(parse("\n\nlamp x 1 1 1 1\n", &e));
    ck_assert_ptr_nonnull(strstr(e.msg, "s.3de:3: unknown keyword 'lamp'"));
    ck_assert_ptr_null(parse("mat A\nri 0\n", &e));
    ck_assert_ptr_null(parse("lom L 1 1 1 -5\n", &e));
    ck_assert_ptr_null(parse("mat\n", &e));
    /* issue 15: an exitance that overflows pixels and photons */
    ck_assert_ptr_null(parse("\nlom Red 1 1 1 1e300\n", &e));
    ck_assert_msg(strstr(e.msg, "s.3de:2: 'lom' exitance") && strstr(e.msg, "1e+300"), "%s",
                  e.msg);
    ck_assert_ptr_null(parse("lom Red 1e20 1 1 1e20\n", &e));
    ck_assert_ptr_nonnull(strstr(e.msg, "beyond 1e+30"));
    {
        tde_file *f = parse("lom Red 1 1 1 1e29\n", &e);
        ck_assert_msg(f != NULL, "%s", e.msg);
        tde_free(f);
    }
}
END_TEST

START_TEST(byte_order_mark)
{
    /* issue 22: a UTF-8 byte-order mark (Windows Notepad) before the first
     * keyword is skipped; UTF-16 is named as such */
    err_ctx e;
    tde_file *f = parse("\xEF\xBB\xBFlom Light 1 1 1 100\r\n", &e);
    ck_assert_msg(f != NULL, "%s", e.msg);
    ck_assert_int_eq(f->nlights, 1);
    ck_assert_str_eq(f->lights[0].material, "Light");
    tde_free(f);
    ck_assert_ptr_null(parse("lom Light 1 1 1 100\n\xEF\xBB\xBFlom B 1 1 1 1\n", &e));
    ck_assert_ptr_nonnull(strstr(e.msg, "s.3de:2: unknown keyword"));
    ck_assert_ptr_null(parse("\xFF\xFEl", &e));
    ck_assert_msg(strstr(e.msg, "s.3de: saved as UTF-16"), "%s", e.msg);
}
END_TEST

Suite *suite_tde(void)
{
    Suite *s = suite_create("tde");
    TCase *t = tcase_create("tde");
    tcase_add_test(t, lights_and_materials);
    tcase_add_test(t, quoted_names);
    tcase_add_test(t, bad_lines);
    tcase_add_test(t, byte_order_mark);
    suite_add_tcase(s, t);
    return s;
}
