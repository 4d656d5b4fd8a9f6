/* Unit tests (Check).  Run from the repository root: the real scenes are
 * the project's scenes/assimp/3DS, plus those of a shared folder that the
 * project lacks (R_SHARED, default ../shared when it is there; util.c). */
#include <stdlib.h>

#include "util.h"

int main(void)
{
    int failed;
    SRunner *sr = srunner_create(suite_mx());
    srunner_add_suite(sr, suite_tds());
    srunner_add_suite(sr, suite_tracks());
    srunner_add_suite(sr, suite_corrupt());
    srunner_add_suite(sr, suite_cfg());
    srunner_add_suite(sr, suite_tde());
    srunner_add_suite(sr, suite_img());
    srunner_add_suite(sr, suite_kd());
    srunner_add_suite(sr, suite_shade());
    srunner_add_suite(sr, suite_tex());
    srunner_add_suite(sr, suite_pm());
    srunner_add_suite(sr, suite_tf());
    srunner_add_suite(sr, suite_fio());
    srunner_run_all(sr, CK_NORMAL);
    failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
