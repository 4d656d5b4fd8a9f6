/* The path tracer (pt.h) against closed forms: white furnaces, a white
 * Phong sphere, the direct light alone where only that exists, the pilot's
 * choice of pt_split, and the image's independence of the thread count. */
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

START_TEST(threads_do_not_change_the_image)
{
    char path[1200];
    cfg_options o;
    err_ctx e;
    render_scene *s;
    render_load_options lo;
    render_options ro;
    render_frame_stats st;
    img_rgb a, b2, c;
    snprintf(path, sizeof path, "%s", ut_real_file("test1.3ds"));
    ut_options(&o);
    /* loop 1: the path tracer with its default sampler (sobol), whose
     * scrambles take (seed, frame, pixel) and the pass, never the thread */
    o.render_mode = _i ? RM_PATH_TRACING : RM_DIRECT_LIGHT;
    o.res_x = 61;
    o.res_y = 37;
    o.pixel_samples = 3;
    o.path_samples = 3;
    err_init(&e, NULL, NULL);
    memset(&lo, 0, sizeof lo);
    ck_assert_int_eq(render_load(path, &o, &lo, &s, &e), 0);
    memset(&ro, 0, sizeof ro);
    ro.seed = 7;
    ro.threads = 1;
    ck_assert_int_eq(render_frame(s, 40, &ro, &a, &st, NULL, NULL, &e), 0);
    ro.threads = 3;
    ck_assert_int_eq(render_frame(s, 40, &ro, &b2, &st, NULL, NULL, &e), 0);
    ck_assert(memcmp(a.px, b2.px, sizeof *a.px * 3 * 61 * 37) == 0);
    ro.seed = 8; /* the sky's noise follows the seed (the thesis profile: the jitter) */
    ck_assert_int_eq(render_frame(s, 40, &ro, &c, &st, NULL, NULL, &e), 0);
    ck_assert(memcmp(a.px, c.px, sizeof *a.px * 3 * 61 * 37) != 0);
    ck_assert_int_gt(st.rays, 61 * 37 * 3);
    img_free(&a);
    img_free(&b2);
    img_free(&c);
    render_free(s);
}
END_TEST

/* ---- Monte Carlo: closed forms the path tracer must meet -------------------- */

START_TEST(white_furnace)
{
    /* a closed diffuse enclosure of albedo a emitting Le everywhere: the
     * radiance is Le / (1 - a) (Le = M / pi = 1 here, a = 0.5 -> 2); with
     * pt_split chosen by the pilot (0), none (1) and four branches */
    static const int splits[] = {0, 1, 4};
    ut_buf b;
    const char *path;
    cfg_options o;
    err_ctx e;
    render_scene *s;
    render_options ro;
    render_frame_stats st;
    img_rgb im;
    double mean, se;
    memset(&b, 0, sizeof b);
    ut_open(&b, TDS_M3DMAGIC);
    ut_open(&b, TDS_MDATA);
    sh_material(&b, "Wall");
    sh_inward_cube(&b, "Wall");
    sh_camera(&b, 0.1f, -0.2f, 0.05f, 0.5f, 0.7f, 0.3f);
    ut_close(&b);
    ut_close(&b);
    path = sh_write_pair(&b, "furnace",
                         "lom Wall 1 1 1 3.14159265358979\nmat Wall\nkd 0.5 0.5 0.5\nks 0 0 0\n");
    ut_options(&o);
    o.render_mode = RM_PATH_TRACING;
    o.res_x = o.res_y = 24;
    o.path_samples = 64;
    o.pt_split = splits[_i];
    err_init(&e, NULL, NULL);
    ck_assert_msg(render_load(path, &o, NULL, &s, &e) == 0, "%s", e.msg);
    memset(&ro, 0, sizeof ro);
    ro.seed = 3;
    ck_assert_int_eq(render_frame(s, 0, &ro, &im, &st, NULL, NULL, &e), 0);
    ck_assert_int_eq(st.split >= 1 && (!splits[_i] || st.split == splits[_i]), 1);
    sh_image_mean(&im, &mean, &se);
    /* se below 0.03, not 0.02: the next event's 1/r^2 on the cube's own
     * walls near its edges has a heavy tail, so that se itself scatters
     * with the random numbers (the independent sampler of profile thesis:
     * 0.008-0.021 over seeds 3-7 at the same mean); a 5 % error in the
     * mean is still more than three times 0.03 */
    ck_assert_msg(fabs(mean - 2.0) < 4 * se && se < 0.03,
                  "furnace, pt_split %d (%d): %g +- %g, want 2", splits[_i], st.split, mean, se);
    img_free(&im);
    render_free(s);
    sh_remove_pair(path);
    ut_free(&b);
}
END_TEST

/* mc_sincos_turn, the samplers' polynomial sin and cos of 2 pi u, against
 * libm over [0, 1] (every octant, its ends and the points either side) */
/* pt_split 0's choice from the pilot's numbers: the whole k least in
 * (v_first + v_branch / k) (cost_first + k cost_branch), near the
 * closed form sqrt(v_branch cost_first / (v_first cost_branch)) */
START_TEST(split_choice_minimises_error_times_cost)
{
    pt_pilot pl;
    struct {
        double vf, vb, cf, cb;
        int want;
    } c[] = {
        {1, 4, 1, 1, 2},         /* sqrt(4) */
        {1, 16, 1, 1, 4},        /* sqrt(16) */
        {1, 16, 1, 4, 2},        /* dearer branches: sqrt(4) */
        {1, 1, 1, 1, 1},         /* sqrt(1) */
        {1, 1000, 1, 1, 8},      /* sqrt(1000) = 31.6, capped at PT_SPLIT_MAX */
        {0, 1, 1, 1, 8},         /* the first part does not vary: as many as allowed */
        {-0.1, 1, 1, 1, 8},      /* nor does it where the pilot's estimate falls below 0 */
        {1, 0, 1, 1, 1},         /* the branches do not differ */
        {1, 4, 1, 0, 1},         /* no path reached a rough vertex */
        {2, 3 * 3 * 2, 1, 1, 3}, /* sqrt(9) */
    };
    size_t i;
    for (i = 0; i < sizeof c / sizeof c[0]; i++) {
        memset(&pl, 0, sizeof pl);
        pl.v_first = c[i].vf;
        pl.v_branch = c[i].vb;
        pl.cost_first = c[i].cf;
        pl.cost_branch = c[i].cb;
        ck_assert_msg(pt_pilot_split(&pl) == c[i].want, "case %zu: %d, want %d", i,
                      pt_pilot_split(&pl), c[i].want);
    }
}
END_TEST

START_TEST(white_phong_sphere_conserves_energy)
{
    /* a sphere with kd + ks = 1 inside an enclosure that only emits
     * (Le = 1, albedo 0): it can reflect at most what it receives */
    ut_buf b;
    const char *path;
    scene_scene s;
    scene_frame *fr;
    cfg_options o;
    err_ctx e;
    rng_state r = rng_seed(9, 0, 0, 0);
    surface_counters c;
    double sum = 0, sum2 = 0, mean, se, L[3];
    int i, n = 40000, hits = 0;
    static const float sv[6][3] = {{0.3f, 0, 0},  {-0.3f, 0, 0}, {0, 0.3f, 0},
                                   {0, -0.3f, 0}, {0, 0, 0.3f},  {0, 0, -0.3f}};
    static const unsigned sf[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                      {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
    memset(&b, 0, sizeof b);
    ut_open(&b, TDS_M3DMAGIC);
    ut_open(&b, TDS_MDATA);
    sh_material(&b, "Wall");
    sh_material(&b, "White");
    sh_inward_cube(&b, "Wall");
    ut_open(&b, TDS_NAMED_OBJECT); /* an octahedron: flat facets, every normal direction */
    ut_str(&b, "Ball");
    ut_open(&b, TDS_N_TRI_OBJECT);
    ut_open(&b, TDS_POINT_ARRAY);
    ut_u16(&b, 6);
    for (i = 0; i < 6; i++) {
        ut_f32(&b, sv[i][0]);
        ut_f32(&b, sv[i][1]);
        ut_f32(&b, sv[i][2]);
    }
    ut_close(&b);
    ut_open(&b, TDS_FACE_ARRAY);
    ut_u16(&b, 8);
    for (i = 0; i < 8; i++) {
        ut_u16(&b, sf[i][0]);
        ut_u16(&b, sf[i][1]);
        ut_u16(&b, sf[i][2]);
        ut_u16(&b, 0);
    }
    ut_open(&b, TDS_MSH_MAT_GROUP);
    ut_str(&b, "White");
    ut_u16(&b, 8);
    for (i = 0; i < 8; i++)
        ut_u16(&b, (unsigned)i);
    ut_close(&b);
    ut_close(&b);
    ut_close(&b);
    ut_close(&b);
    sh_camera(&b, 0, -0.9f, 0, 0, 0, 0);
    ut_close(&b);
    ut_close(&b);
    path = sh_write_pair(&b, "energy",
                         "lom Wall 1 1 1 3.14159265358979\nmat Wall\nkd 0 0 0\n"
                         "mat White\nkd 0.5 0.5 0.5\nks 0.5 0.5 0.5\nns 20\n");
    ut_options(&o);
    err_init(&e, NULL, NULL);
    ck_assert_msg(scene_build(&s, path, &o, NULL, 0, &e) == 0, "%s", e.msg);
    fr = scene_frame_new(&s);
    scene_frame_set(&s, fr, 0);
    memset(&c, 0, sizeof c);
    for (i = 0; i < n; i++) {
        /* rays from the camera at the ball, over its visible facets */
        mx_vec3 d = mx_sub(mx_v3(0.2 * (rng_uniform(&r) - 0.5), 0, 0.2 * (rng_uniform(&r) - 0.5)),
                           mx_v3(0, -0.9, 0));
        scene_hit h;
        if (!scene_intersect(&s, fr, mx_v3(0, -0.9, 0), d, 0, HUGE_VAL, &h, NULL) ||
            s.mats[h.mat].is_light)
            continue;
        sh_pt(&o, &s, fr, mx_v3(0, -0.9, 0), d, L, &c, &r);
        sum += L[0];
        sum2 += L[0] * L[0];
        hits++;
    }
    mean = sum / hits;
    se = sqrt((sum2 / hits - mean * mean) / (hits - 1));
    ck_assert_int_gt(hits, n / 2);
    ck_assert_msg(mean <= 1 + 4 * se, "reflects %g +- %g of 1", mean, se);
    ck_assert_msg(mean > 0.7, "reflects only %g", mean); /* and not nothing */
    scene_frame_free(fr);
    scene_release(&s);
    sh_remove_pair(path);
    ut_free(&b);
}
END_TEST

START_TEST(path_tracer_equals_direct_light_where_only_that_exists)
{
    /* one omni light over a plane that sees nothing else: no indirect
     * light, one light chosen with probability 1, so every path sample is
     * the direct-light value itself */
    ut_buf b;
    scene_scene s;
    scene_frame *fr;
    const char *path;
    double x;
    sh_plane_scene(&b, 6.0, 0);
    path = sh_write_tmp(&b, "ptdl.3ds");
    sh_build(&s, path, NULL);
    fr = scene_frame_new(&s);
    scene_frame_set(&s, fr, 0);
    for (x = 0; x < 30; x += 2.9) {
        double a[3], p[3];
        surface_counters c;
        rng_state r = rng_seed(1, 0, 0, 0);
        int k;
        memset(&c, 0, sizeof c);
        sh_dl(NULL, &s, fr, mx_v3(x + 1, 2, 10), mx_v3(-1, -2, -10), a, &c, &r);
        sh_pt(NULL, &s, fr, mx_v3(x + 1, 2, 10), mx_v3(-1, -2, -10), p, &c, &r);
        for (k = 0; k < 3; k++)
            ck_assert_msg(fabs(a[k] - p[k]) <= 1e-12 * a[k] && a[k] > 0, "%g: %g vs %g", x, a[k],
                          p[k]);
    }
    scene_frame_free(fr);
    scene_release(&s);
    unlink(path);
    ut_free(&b);
}
END_TEST

Suite *suite_pt(void)
{
    Suite *s = suite_create("pt");
    TCase *t = tcase_create("pt");
    tcase_set_timeout(t, 120);
    tcase_add_loop_test(t, threads_do_not_change_the_image, 0, 2);
    tcase_add_loop_test(t, white_furnace, 0, 3);
    tcase_add_test(t, split_choice_minimises_error_times_cost);
    tcase_add_test(t, white_phong_sphere_conserves_energy);
    tcase_add_test(t, path_tracer_equals_direct_light_where_only_that_exists);
    suite_add_tcase(s, t);
    return s;
}
