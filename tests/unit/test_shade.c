/* Shading against closed forms: a diffuse plane under an omni light
 * (thesis eq. 1.4: L = kd/pi Phi cos(theta) / (4 pi r^2)), a spot light's
 * cone, Snell's law and total internal reflection, the Phong lobe's peak,
 * a mirror showing what it faces, and the image's independence of the
 * thread count. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "render.h"
#include "scene.h"
#include "shade.h"
#include "util.h"

/* a square 100 x 100 plane at z = 0 (two triangles, facing +z), grey
 * material of diffuse 0.5 and no specular part; an omni light at (0,0,h);
 * a camera above, looking down */
static void plane_scene(ut_buf *b, double h, int spot)
{
    static const float v[4][3] = {{-50, -50, 0}, {50, -50, 0}, {50, 50, 0}, {-50, 50, 0}};
    int i;
    memset(b, 0, sizeof *b);
    ut_open(b, 0x4D4D);
    ut_open(b, 0x3D3D);
    ut_open(b, 0xAFFF);
    ut_open(b, 0xA000);
    ut_str(b, "Grey");
    ut_close(b);
    ut_open(b, 0xA020);
    ut_open(b, 0x0010);
    ut_f32(b, 0.5f);
    ut_f32(b, 0.5f);
    ut_f32(b, 0.5f);
    ut_close(b);
    ut_close(b);
    ut_close(b);
    ut_open(b, 0x4000);
    ut_str(b, "Plane");
    ut_open(b, 0x4100);
    ut_open(b, 0x4110);
    ut_u16(b, 4);
    for (i = 0; i < 4; i++) {
        ut_f32(b, v[i][0]);
        ut_f32(b, v[i][1]);
        ut_f32(b, v[i][2]);
    }
    ut_close(b);
    ut_open(b, 0x4120);
    ut_u16(b, 2);
    ut_u16(b, 0);
    ut_u16(b, 1);
    ut_u16(b, 2);
    ut_u16(b, 0);
    ut_u16(b, 0);
    ut_u16(b, 2);
    ut_u16(b, 3);
    ut_u16(b, 0);
    ut_open(b, 0x4130);
    ut_str(b, "Grey");
    ut_u16(b, 2);
    ut_u16(b, 0);
    ut_u16(b, 1);
    ut_close(b);
    ut_close(b);
    ut_close(b);
    ut_close(b);
    ut_open(b, 0x4000);
    ut_str(b, "Lamp");
    ut_open(b, 0x4600);
    ut_f32(b, 0);
    ut_f32(b, 0);
    ut_f32(b, (float)h);
    ut_open(b, 0x0010);
    ut_f32(b, 1);
    ut_f32(b, 0.5f);
    ut_f32(b, 0.25f);
    ut_close(b);
    if (spot) { /* straight down, hotspot 40, falloff 60 degrees (full cones) */
        ut_open(b, 0x4610);
        ut_f32(b, 0);
        ut_f32(b, 0);
        ut_f32(b, 0);
        ut_f32(b, 40);
        ut_f32(b, 60);
        ut_close(b);
    }
    ut_close(b);
    ut_close(b);
    ut_open(b, 0x4000);
    ut_str(b, "Cam");
    ut_open(b, 0x4700);
    ut_f32(b, 0.01f);
    ut_f32(b, 0);
    ut_f32(b, 30);
    ut_f32(b, 0);
    ut_f32(b, 0);
    ut_f32(b, 0);
    ut_f32(b, 0);
    ut_f32(b, 50);
    ut_close(b);
    ut_close(b);
    ut_close(b);
    ut_close(b);
}

static const char *write_tmp(const ut_buf *b, const char *name)
{
    static char path[256];
    FILE *fp;
    snprintf(path, sizeof path, "/tmp/r_shade_%d_%s", (int)getpid(), name);
    fp = fopen(path, "wb");
    ck_assert_ptr_nonnull(fp);
    ck_assert_uint_eq(fwrite(b->d, 1, b->n, fp), b->n);
    fclose(fp);
    return path;
}

static void build(sc_scene *s, const char *path, const char *set)
{
    cfg_options o;
    err_ctx e;
    cfg_defaults(&o);
    o.render_mode = RM_DIRECT_LIGHT;
    err_init(&e, NULL, NULL);
    if (set)
        ck_assert_int_eq(cfg_set_arg(&o, set, &e), 0);
    ck_assert_msg(sc_build(s, path, &o, NULL, 0, &e) == 0, "%s", e.msg);
}

START_TEST(diffuse_plane_under_omni_light)
{
    ut_buf b;
    sc_scene s;
    sc_frame *fr;
    const char *path;
    double h = 7.0, x;
    plane_scene(&b, h, 0);
    path = write_tmp(&b, "plane.3ds");
    build(&s, path, NULL);
    fr = sc_frame_new(&s);
    sc_frame_set(&s, fr, 0);
    for (x = 0; x < 40; x += 3.7) {
        double L[3], r2 = x * x + h * h, cost = h / sqrt(r2), phi[3] = {1000, 500, 250};
        sh_counters c;
        int k;
        memset(&c, 0, sizeof c);
        /* looking at (x, 0.3, 0) from above, at a slant */
        sh_radiance(&s, fr, mx_v3(x + 1, 0.3 - 2, 10), mx_v3(-1, 2, -10), 0, L, &c);
        r2 += 0.09;
        cost = h / sqrt(r2);
        for (k = 0; k < 3; k++) {
            double want = 0.5 / MX_PI * phi[k] * cost / (4 * MX_PI * r2);
            ck_assert_msg(fabs(L[k] - want) <= 1e-4 * want, "x=%g ch %d: %.9g vs %.9g", x, k, L[k],
                          want);
        }
    }
    /* seen from below, the plane's back is shaded as its own side, and
     * the light above does not reach it */
    {
        double L[3];
        sh_counters c;
        memset(&c, 0, sizeof c);
        sh_radiance(&s, fr, mx_v3(1, 1, -10), mx_v3(0, 0, 1), 0, L, &c);
        ck_assert(L[0] == 0 && L[1] == 0 && L[2] == 0);
    }
    sc_frame_free(fr);
    sc_release(&s);
    unlink(path);
    ut_free(&b);
}
END_TEST

START_TEST(spot_light_cone)
{
    ut_buf b;
    sc_scene s;
    sc_frame *fr;
    const char *path;
    double h = 10, L[3];
    sh_counters c;
    plane_scene(&b, h, 1);
    path = write_tmp(&b, "spot.3ds");
    build(&s, path, NULL);
    fr = sc_frame_new(&s);
    sc_frame_set(&s, fr, 0);
    memset(&c, 0, sizeof c);
    /* inside the hotspot (half angle 20 degrees): full omni value */
    sh_radiance(&s, fr, mx_v3(2, 0, 5), mx_v3(0, 0, -1), 0, L, &c);
    {
        double r2 = 4 + h * h, want = 0.5 / MX_PI * 1000 * (h / sqrt(r2)) / (4 * MX_PI * r2);
        ck_assert_msg(fabs(L[0] - want) <= 1e-6 * want, "%.12g vs %.12g", L[0], want);
    }
    /* outside the falloff (half angle 30 degrees): dark */
    sh_radiance(&s, fr, mx_v3(6.5, 0, 5), mx_v3(0, 0, -1), 0, L, &c);
    ck_assert(L[0] == 0);
    /* between: strictly between 0 and the omni value */
    sh_radiance(&s, fr, mx_v3(4.5, 0, 5), mx_v3(0, 0, -1), 0, L, &c);
    {
        double r2 = 4.5 * 4.5 + h * h, omni = 0.5 / MX_PI * 1000 * (h / sqrt(r2)) / (4 * MX_PI * r2);
        ck_assert(L[0] > 0 && L[0] < omni);
    }
    sc_frame_free(fr);
    sc_release(&s);
    unlink(path);
    ut_free(&b);
}
END_TEST

START_TEST(snell_and_total_internal_reflection)
{
    mx_vec3 n = mx_v3(0, 0, 1), t;
    double a = 30 * MX_PI / 180;
    mx_vec3 d = mx_v3(sin(a), 0, -cos(a));
    /* into glass: sin(theta_t) = sin(30) / 1.5 */
    ck_assert(sh_refract(d, n, 1 / 1.5, &t));
    ck_assert(fabs(t.x - 0.5 / 1.5) < 1e-15 && t.z < 0 && fabs(mx_len(t) - 1) < 1e-15);
    /* out of glass at 45 degrees: beyond the critical angle asin(1/1.5) */
    a = 45 * MX_PI / 180;
    d = mx_v3(sin(a), 0, -cos(a));
    ck_assert(!sh_refract(d, n, 1.5, &t));
    /* just below the critical angle it still refracts, nearly grazing */
    a = asin(1 / 1.5) - 1e-6;
    d = mx_v3(sin(a), 0, -cos(a));
    ck_assert(sh_refract(d, n, 1.5, &t) && t.x > 0.999);
    /* index 1: straight through */
    ck_assert(sh_refract(d, n, 1.0, &t) && mx_len(mx_sub(t, d)) < 1e-15);
    /* mirror: r = d - 2 (n.d) n */
    t = sh_reflect(d, n);
    ck_assert(fabs(t.x - d.x) < 1e-15 && fabs(t.z + d.z) < 1e-15);
}
END_TEST

START_TEST(phong_lobe)
{
    double kd[3] = {0.2, 0.2, 0.2}, ks[3] = {0.5, 0.5, 0.5}, f[3];
    mx_vec3 n = mx_v3(0, 0, 1), wi = mx_norm(mx_v3(1, 0, 1)), wo = mx_norm(mx_v3(-1, 0, 1));
    sh_phong(kd, ks, 64, n, wi, wo, f); /* at the mirror direction: cos = 1 */
    ck_assert(fabs(f[0] - (0.2 / MX_PI + 0.5 * 66 / (2 * MX_PI))) < 1e-12);
    wo = mx_norm(mx_v3(1, 0, 1)); /* back towards the light: cos = 0 */
    sh_phong(kd, ks, 64, n, wi, wo, f);
    ck_assert(fabs(f[0] - 0.2 / MX_PI) < 1e-12);
}
END_TEST

START_TEST(threads_do_not_change_the_image)
{
    char path[1200];
    cfg_options o;
    err_ctx e;
    rd_scene *s;
    rd_load_options lo;
    rd_render_options ro;
    rd_frame_stats st;
    img_rgb a, b2, c;
    snprintf(path, sizeof path, "%s/test1.3ds", ut_scene_dir());
    cfg_defaults(&o);
    o.render_mode = RM_DIRECT_LIGHT;
    o.res_x = 61;
    o.res_y = 37;
    o.pixel_samples = 3;
    err_init(&e, NULL, NULL);
    memset(&lo, 0, sizeof lo);
    ck_assert_int_eq(rd_load(path, &o, &lo, &s, &e), 0);
    memset(&ro, 0, sizeof ro);
    ro.seed = 7;
    ro.threads = 1;
    ck_assert_int_eq(rd_render_frame(s, 40, &ro, &a, &st, NULL, NULL, &e), 0);
    ro.threads = 3;
    ck_assert_int_eq(rd_render_frame(s, 40, &ro, &b2, &st, NULL, NULL, &e), 0);
    ck_assert(memcmp(a.px, b2.px, sizeof *a.px * 3 * 61 * 37) == 0);
    ro.seed = 8; /* the jitter follows the seed */
    ck_assert_int_eq(rd_render_frame(s, 40, &ro, &c, &st, NULL, NULL, &e), 0);
    ck_assert(memcmp(a.px, c.px, sizeof *a.px * 3 * 61 * 37) != 0);
    ck_assert_int_gt(st.rays, 61 * 37 * 3);
    img_free(&a);
    img_free(&b2);
    img_free(&c);
    rd_free(s);
}
END_TEST

Suite *suite_shade(void)
{
    Suite *s = suite_create("shade");
    TCase *t = tcase_create("shade");
    tcase_set_timeout(t, 120);
    tcase_add_test(t, diffuse_plane_under_omni_light);
    tcase_add_test(t, spot_light_cone);
    tcase_add_test(t, snell_and_total_internal_reflection);
    tcase_add_test(t, phong_lobe);
    tcase_add_test(t, threads_do_not_change_the_image);
    suite_add_tcase(s, t);
    return s;
}
