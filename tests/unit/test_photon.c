/* The photon integrators (photon.h) against a closed form: the white
 * furnace in both photon modes. */
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bsdf.h"
#include "mc.h"
#include "pt.h"
#include "render.h"
#include "scene.h"
#include "shade.h"
#include "shading.h"
#include "tds_chunks.h"
#include "util.h"

START_TEST(white_furnace_photon_modes)
{
    /* the same furnace, photon modes: direct light from shadow rays and
     * indirect from the global map (directly, or by final gathering) must
     * add up to Le / (1 - a) = 2 as well, within the estimate's bias */
    ut_buf b;
    const char *path;
    cfg_options o;
    err_ctx e;
    render_scene *s;
    render_options ro;
    render_frame_stats st;
    img_rgb im;
    double mean, se;
    int mode;
    memset(&b, 0, sizeof b);
    ut_open(&b, TDS_M3DMAGIC);
    ut_open(&b, TDS_MDATA);
    sh_material(&b, "Wall");
    sh_inward_cube(&b, "Wall");
    sh_camera(&b, 0.1f, -0.2f, 0.05f, 0.5f, 0.7f, 0.3f);
    ut_close(&b);
    ut_close(&b);
    path = sh_write_pair(&b, "furnace_pm",
                         "lom Wall 1 1 1 3.14159265358979\nmat Wall\nkd 0.5 0.5 0.5\nks 0 0 0\n");
    for (mode = RM_MONTE_CARLO_FAST; mode <= RM_MONTE_CARLO; mode++) {
        ut_options(&o);
        o.render_mode = mode;
        o.res_x = o.res_y = 16;
        o.shadow_ray_samples = 64;
        o.max_photon_count = 50000;
        o.final_gather_diffuse_samples = 8;
        err_init(&e, NULL, NULL);
        ck_assert_msg(render_load(path, &o, NULL, &s, &e) == 0, "%s", e.msg);
        memset(&ro, 0, sizeof ro);
        ro.seed = 4;
        ck_assert_int_eq(render_frame(s, 0, &ro, &im, &st, NULL, NULL, &e), 0);
        ck_assert_int_eq(st.photons_global, 50000); /* max_photon_count bounds the map */
        ck_assert_int_eq(st.photons_caustic, 0);    /* no specular surface: none traced */
        sh_image_mean(&im, &mean, &se);
        ck_assert_msg(fabs(mean - 2.0) < 0.06, "mode %d: furnace %g, want 2", mode, mean);
        img_free(&im);
        render_free(s);
    }
    sh_remove_pair(path);
    ut_free(&b);
}
END_TEST

Suite *suite_photon(void)
{
    Suite *s = suite_create("photon");
    TCase *t = tcase_create("photon");
    tcase_set_timeout(t, 120);
    tcase_add_test(t, white_furnace_photon_modes);
    suite_add_tcase(s, t);
    return s;
}
