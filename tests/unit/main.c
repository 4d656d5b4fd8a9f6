/* Unit tests (Check).  Run from the repository root: the real scenes are
 * the project's scenes/assimp/3DS, plus those of a shared folder that the
 * project lacks (R_SHARED, default ../shared when it is there; util.c). */
#include <stdio.h>
#include <stdlib.h>

#include "util.h"

int main(void)
{
    int failed, run;
    SRunner *sr = srunner_create(suite_mx());
    srunner_add_suite(sr, suite_arr());
    srunner_add_suite(sr, suite_tds());
    srunner_add_suite(sr, suite_tracks());
    srunner_add_suite(sr, suite_corrupt());
    srunner_add_suite(sr, suite_cfg());
    srunner_add_suite(sr, suite_tde());
    srunner_add_suite(sr, suite_img());
    srunner_add_suite(sr, suite_kd());
    srunner_add_suite(sr, suite_surface());
    srunner_add_suite(sr, suite_bsdf());
    srunner_add_suite(sr, suite_pt());
    srunner_add_suite(sr, suite_photon());
    srunner_add_suite(sr, suite_mc());
    srunner_add_suite(sr, suite_tex());
    srunner_add_suite(sr, suite_pm());
    srunner_add_suite(sr, suite_tf());
    srunner_add_suite(sr, suite_fio());
    srunner_add_suite(sr, suite_integrator());
    srunner_run_all(sr, CK_NORMAL);
    failed = srunner_ntests_failed(sr);
    run = srunner_ntests_run(sr);
    srunner_free(sr);
    /* a misspelt CK_RUN_SUITE or CK_RUN_CASE (make unit SUITE=...) runs nothing */
    if (run == 0)
        fprintf(stderr, "no test ran: CK_RUN_SUITE/CK_RUN_CASE name no suite or case\n");
    return failed || run == 0 ? EXIT_FAILURE : EXIT_SUCCESS;
}
