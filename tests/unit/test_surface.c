/* The surface layer against closed forms (surface.h): a diffuse plane under
 * an omni light (thesis eq. 1.4: L = kd/pi Phi cos(theta) / (4 pi r^2)), a
 * spot light's cone, a square area light (eq. 2.10), the ray tree's cutoff
 * and budget (surface_specular), and next events through planar mirrors
 * (surface_mirror_event, pt_mirror_nee). */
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

START_TEST(diffuse_plane_under_omni_light)
{
    ut_buf b;
    scene_scene s;
    scene_frame *fr;
    const char *path;
    double h = 7.0, x;
    /* the file's diffuse 0.5 as stored (color_encoding linear, the
     * thesis), and decoded by IEC 61966-2-1's formula (the default) */
    int srgb = _i;
    double kd = srgb ? pow((0.5 + 0.055) / 1.055, 2.4) : 0.5;
    sh_plane_scene(&b, h, 0);
    path = sh_write_tmp(&b, "plane.3ds");
    sh_build(&s, path, srgb ? "color_encoding=srgb" : "color_encoding=linear");
    fr = scene_frame_new(&s);
    scene_frame_set(&s, fr, 0);
    for (x = 0; x < 40; x += 3.7) {
        double L[3], r2 = x * x + h * h, cost = h / sqrt(r2), phi[3] = {1000, 500, 250};
        surface_counters c;
        rng_state rs = rng_seed(1, 0, 0, 0);
        int k;
        memset(&c, 0, sizeof c);
        /* looking at (x, 0.3, 0) from above, at a slant */
        sh_dl(NULL, &s, fr, mx_v3(x + 1, 0.3 - 2, 10), mx_v3(-1, 2, -10), L, &c, &rs);
        r2 += 0.09;
        cost = h / sqrt(r2);
        for (k = 0; k < 3; k++) {
            double want = kd / MX_PI * phi[k] * cost / (4 * MX_PI * r2);
            ck_assert_msg(fabs(L[k] - want) <= 1e-4 * want, "x=%g ch %d: %.9g vs %.9g", x, k,
                          L[k], want);
        }
    }
    /* seen from below, the plane's back is shaded as its own side, and
     * the light above does not reach it */
    {
        double L[3];
        surface_counters c;
        rng_state rs = rng_seed(1, 0, 0, 0);
        memset(&c, 0, sizeof c);
        sh_dl(NULL, &s, fr, mx_v3(1, 1, -10), mx_v3(0, 0, 1), L, &c, &rs);
        ck_assert_double_eq(L[0], 0);
        ck_assert_double_eq(L[1], 0);
        ck_assert_double_eq(L[2], 0);
    }
    scene_frame_free(fr);
    scene_release(&s);
    unlink(path);
    ut_free(&b);
}
END_TEST

START_TEST(spot_light_cone)
{
    ut_buf b;
    scene_scene s;
    scene_frame *fr;
    const char *path;
    double h = 10, L[3];
    surface_counters c;
    rng_state rs = rng_seed(1, 0, 0, 0);
    sh_plane_scene(&b, h, 1);
    path = sh_write_tmp(&b, "spot.3ds");
    /* the expected values take the file's diffuse 0.5 as stored */
    sh_build(&s, path, "color_encoding=linear");
    fr = scene_frame_new(&s);
    scene_frame_set(&s, fr, 0);
    memset(&c, 0, sizeof c);
    /* inside the hotspot (half angle 20 degrees): full omni value */
    sh_dl(NULL, &s, fr, mx_v3(2, 0, 5), mx_v3(0, 0, -1), L, &c, &rs);
    {
        double r2 = 4 + h * h, want = 0.5 / MX_PI * 1000 * (h / sqrt(r2)) / (4 * MX_PI * r2);
        ck_assert_msg(fabs(L[0] - want) <= 1e-6 * want, "%.12g vs %.12g", L[0], want);
    }
    /* outside the falloff (half angle 30 degrees): dark */
    sh_dl(NULL, &s, fr, mx_v3(6.5, 0, 5), mx_v3(0, 0, -1), L, &c, &rs);
    ck_assert_double_eq(L[0], 0);
    /* between: strictly between 0 and the omni value */
    sh_dl(NULL, &s, fr, mx_v3(4.5, 0, 5), mx_v3(0, 0, -1), L, &c, &rs);
    {
        double r2 = 4.5 * 4.5 + h * h,
               omni = 0.5 / MX_PI * 1000 * (h / sqrt(r2)) / (4 * MX_PI * r2);
        ck_assert_double_gt(L[0], 0);
        ck_assert_double_lt(L[0], omni);
    }
    scene_frame_free(fr);
    scene_release(&s);
    unlink(path);
    ut_free(&b);
}
END_TEST

/* issue 15: the ray tree's cutoff (ray_weight_cutoff).  Two facing
 * planes of kr 0.5: a ray between them bounces until `recursion`; with
 * the cutoff 1e-3 its branch stops once its weight 0.5^k falls below it
 * (k = 10), with 0 (profile thesis) it goes the whole depth, unless the
 * render is cancelled */
START_TEST(ray_weight_cutoff_bounds_the_tree)
{
    static const float lo[4][3] = {{-5e3f, -5e3f, 0},
                                   {5e3f, -5e3f, 0},
                                   {5e3f, 5e3f, 0},
                                   {-5e3f, 5e3f, 0}};
    static const float hi[4][3] = {{-5e3f, -5e3f, 1},
                                   {-5e3f, 5e3f, 1},
                                   {5e3f, 5e3f, 1},
                                   {5e3f, -5e3f, 1}};
    static const char *const cuts[] = {"ray_weight_cutoff=1e-3", "ray_weight_cutoff=0"};
    static const long want[] = {10, 1001};
    double k3[3] = {0.5, 0.25, 0.1}, w;
    ut_buf b;
    const char *path;
    char tde[300];
    FILE *fp;
    int i;
    memset(&b, 0, sizeof b);
    ut_open(&b, TDS_M3DMAGIC);
    ut_open(&b, TDS_MDATA);
    sh_material(&b, "Half");
    sh_quad(&b, lo, "Low", "Half");
    sh_quad(&b, hi, "High", "Half");
    ut_close(&b);
    ut_close(&b);
    path = sh_write_tmp(&b, "mirrors.3ds");
    snprintf(tde, sizeof tde, "%.*s.3de", (int)strlen(path) - 4, path);
    fp = fopen(tde, "w");
    ck_assert_ptr_nonnull(fp);
    fputs("mat Half\nkd 0 0 0\nks 0 0 0\nkr 0.5 0.5 0.5\n", fp);
    fclose(fp);
    for (i = 0; i < 2; i++) {
        scene_scene s;
        scene_frame *fr;
        cfg_options o;
        err_ctx e;
        surface_counters c;
        surface_params sp;
        rng_state rs = rng_seed(1, 0, 0, 0);
        double L[3];
        ut_options(&o);
        o.render_mode = RM_DIRECT_LIGHT;
        err_init(&e, NULL, NULL);
        ck_assert_int_eq(cfg_set_arg(&o, "recursion=1000", &e), 0);
        ck_assert_int_eq(cfg_set_arg(&o, cuts[i], &e), 0);
        ck_assert_msg(scene_build(&s, path, &o, NULL, 0, &e) == 0, "%s", e.msg);
        fr = scene_frame_new(&s);
        scene_frame_set(&s, fr, 0);
        memset(&c, 0, sizeof c);
        sh_dl(&o, &s, fr, mx_v3(0, 0, 0.5), mx_v3(0.01, 0.003, -1), L, &c, &rs);
        ck_assert_msg(c.rays == want[i], "%s: %ld rays, not %ld", cuts[i], c.rays, want[i]);
        /* the weight is the largest channel's product */
        surface_params_init(&sp, &o);
        ck_assert(surface_branch(&sp, 0.5, k3, &w) == (i == 1 || 0.25 >= 1e-3));
        ck_assert_double_eq_tol(w, 0.25, 1e-15);
        ck_assert_int_eq(surface_branch(&sp, 1e-3, k3, &w), i == 1);
        if (i == 1) {
            /* issue 22: once the render is cancelled the tree ends at
             * once, black (the frame is abandoned): 1001 rays become none */
            volatile sig_atomic_t cancel = 1;
            surface_ctx x;
            x.s = &s;
            x.fr = fr;
            x.p = &sp;
            x.cancel = &cancel;
            memset(&c, 0, sizeof c);
            shade_radiance(&x, mx_v3(0, 0, 0.5), mx_v3(0.01, 0.003, -1), L, &c, &rs);
            ck_assert_msg(c.rays == 0 && L[0] == 0 && L[1] == 0 && L[2] == 0, "%ld rays", c.rays);
        }
        scene_frame_free(fr);
        scene_release(&s);
    }
    unlink(tde);
    unlink(path);
    ut_free(&b);
}
END_TEST

/* issue 22: the ray tree's bound (SURFACE_TREE_RAYS).  A surface of kr
 * and kt that every branch meets again (a synthetic tree: each ray sees
 * radiance 1 and the surface): recursion 13 is the full binary tree,
 * 2^14 - 1 rays, to the bit; at 1000 the budget, split by the branches'
 * weights, keeps the full tree to depth 13 and the mirror side's one ray
 * more, and cuts the rest (the thesis' tree would be 2^1001 - 1 rays); a
 * light refraction branch (kt 0.1 beside kr 0.9) gets a tenth of it */
typedef struct {
    const surface_ctx *x;
    const surface_point *sp;
    surface_counters *c;
    long rays;
    long first; /* the rays of the camera ray's first branch (the refraction) */
} synthetic_tree;

static long synthetic_trace(void *user, mx_vec3 org, mx_vec3 dir, int depth, double weight,
                            long budget, double out[3])
{
    synthetic_tree *t = user;
    long used;
    (void)org;
    (void)dir;
    out[0] = out[1] = out[2] = 1;
    t->rays++;
    used = 1 + surface_specular(t->x, t->sp, depth, weight, budget - 1, synthetic_trace, t, t->c,
                                out);
    if (depth == 1 && t->first < 0)
        t->first = used;
    return used;
}

START_TEST(ray_tree_budget)
{
    static const int depth[] = {13, 1000, 1000};
    static const double kr[] = {0.4, 0.4, 0.9}, kt[] = {0.4, 0.4, 0.1};
    int i, k;
    for (i = 0; i < 3; i++) {
        scene_scene s;
        scene_material m;
        surface_point sp;
        surface_params p;
        surface_ctx x;
        surface_counters c;
        synthetic_tree t;
        double L[3], want = 0;
        long used;
        memset(&s, 0, sizeof s);
        memset(&m, 0, sizeof m);
        memset(&sp, 0, sizeof sp);
        memset(&c, 0, sizeof c);
        s.extent = 1;
        for (k = 0; k < 3; k++) {
            m.kr[k] = kr[i];
            m.kt[k] = kt[i];
        }
        m.ri = 1; /* straight through: every refraction is one */
        sp.m = &m;
        bsdf_of(&m, &sp.b); /* the material at the point, as surface_at sets it */
        sp.d = mx_v3(0, 0, -1);
        sp.wo = mx_v3(0, 0, 1);
        sp.n = sp.ngf = mx_v3(0, 0, 1);
        sp.front = 1;
        sp.above = mx_v3(0, 0, 1e-9);
        p.shadow_samples = 1;
        p.recursion = depth[i];
        p.cutoff = 0; /* profile thesis: by depth alone */
        x.s = &s;
        x.fr = NULL;
        x.p = &p;
        x.cancel = NULL;
        t.x = &x;
        t.sp = &sp;
        t.c = &c;
        t.rays = 0;
        t.first = -1;
        used = synthetic_trace(&t, sp.above, sp.d, 0, 1.0, SURFACE_TREE_RAYS, L);
        ck_assert_int_eq(used, t.rays);
        ck_assert_int_le(used, SURFACE_TREE_RAYS);
        if (i == 0) {
            for (k = 0; k <= 13; k++)
                want += pow(0.8, k);
            ck_assert_int_eq(used, 16383);
            ck_assert_int_eq(c.tree_cuts, 0);
        } else if (i == 1) {
            /* levels 0..13 whole, then one ray of 14 mirror reflections */
            for (k = 0; k <= 13; k++)
                want += pow(0.8, k);
            want += pow(0.4, 14);
            ck_assert_int_eq(used, 16384);
            ck_assert_int_eq(c.tree_cuts, 2 * 8192 + 1); /* the extra ray cuts its own two */
        }
        if (i < 2)
            ck_assert_msg(fabs(L[0] - want) < 1e-12 * want, "depth %d: %.15g, not %.15g",
                          depth[i], L[0], want);
        if (i == 2) {
            /* the refraction branch: 16383 x 0.1 rays at most, the
             * mirror's the rest */
            ck_assert_int_le(t.first, 1638);
            ck_assert_int_ge(t.first, 1500);
            ck_assert_int_ge(used, 16000);
            ck_assert_int_gt(c.tree_cuts, 0);
        }
    }
}
END_TEST

START_TEST(plane_under_square_light)
{
    static const float lv[4][3] = {{-1, -1, 3},
                                   {-1, 1, 3},
                                   {1, 1, 3},
                                   {1, -1, 3}}; /* faces down */
    static const float pv[4][3] = {{-50, -50, 0}, {50, -50, 0}, {50, 50, 0}, {-50, 50, 0}};
    mx_vec3 poly[4];
    ut_buf b;
    const char *path;
    scene_scene s;
    scene_frame *fr;
    cfg_options o;
    err_ctx e;
    int i, k;
    memset(&b, 0, sizeof b);
    ut_open(&b, TDS_M3DMAGIC);
    ut_open(&b, TDS_MDATA);
    sh_material(&b, "Grey");
    sh_material(&b, "Light");
    sh_quad(&b, pv, "Plane", "Grey");
    sh_quad(&b, lv, "Lamp", "Light");
    sh_camera(&b, 0, -5, 5, 0, 0, 0);
    ut_close(&b);
    ut_close(&b);
    path = sh_write_pair(&b, "square",
                         "lom Light 1 1 1 10\nmat Light\nkd 0 0 0\nmat Grey\nkd 0.5 0.5 0.5\n");
    for (i = 0; i < 4; i++)
        poly[i] = mx_v3(lv[i][0], lv[i][1], lv[i][2]);
    ut_options(&o);
    o.shadow_ray_samples = 4096;
    err_init(&e, NULL, NULL);
    ck_assert_msg(scene_build(&s, path, &o, NULL, 0, &e) == 0, "%s", e.msg);
    fr = scene_frame_new(&s);
    scene_frame_set(&s, fr, 0);
    for (k = 0; k < 5; k++) {
        mx_vec3 x = mx_v3(0.7 * k, 0.3 * k, 0);
        double want = 0.5 / MX_PI * sh_polygon_irradiance(poly, 4, x, mx_v3(0, 0, 1), 10), L[3],
               sum = 0, sum2 = 0, mean, se;
        surface_counters c;
        rng_state r = rng_seed(5, 0, (uint64_t)k, 0);
        int n = 20000;
        memset(&c, 0, sizeof c);
        /* RM_DIRECT_LIGHT: eq. 2.10 with 4096 stratified samples */
        sh_dl(&o, &s, fr, mx_add(x, mx_v3(0.2, 0.1, 1)), mx_v3(-0.2, -0.1, -1), L, &c, &r);
        ck_assert_msg(fabs(L[0] - want) < 0.005 * want, "direct at %d: %g vs %g", k, L[0], want);
        /* the path tracer: unbiased, within 4 standard errors */
        for (i = 0; i < n; i++) {
            sh_pt(&o, &s, fr, mx_add(x, mx_v3(0.2, 0.1, 1)), mx_v3(-0.2, -0.1, -1), L, &c, &r);
            sum += L[0];
            sum2 += L[0] * L[0];
        }
        mean = sum / n;
        se = sqrt((sum2 / n - mean * mean) / (n - 1));
        ck_assert_msg(fabs(mean - want) < 4 * se + 1e-12, "path tracer at %d: %g +- %g vs %g", k,
                      mean, se, want);
    }
    scene_frame_free(fr);
    scene_release(&s);
    sh_remove_pair(path);
    ut_free(&b);
}
END_TEST

/* ---- next events through planar mirrors (pt_mirror_nee) ---------------------- */

/* scene_build.c's planar mirrors: an object whose every face reflects, on one
 * plane, with smoothed normals on that plane's normal; its plane follows
 * its keyframer node from frame to frame */
START_TEST(planar_mirrors_are_found)
{
    /* on the plane x = z, smoothed (a flat group keeps its normals) */
    static const float flat[4][3] = {{0, 0, 0}, {0, 2, 0}, {1, 2, 1}, {1, 0, 1}};
    /* a corner lifted by 0.5 % of the size: folded */
    static const float bent[4][3] = {{0, 0, 5}, {2, 0, 5}, {2, 2, 5.01f}, {0, 2, 5}};
    static const float matte[4][3] = {{0, 0, 8}, {2, 0, 8}, {2, 2, 8}, {0, 2, 8}};
    /* a big face and a sliver whose far vertex is off the plane by less
     * than the plane's tolerance, but whose normal tilts by 8 degrees:
     * smoothed over both, every normal bends */
    static const float sliver[4][3] = {{20, 0, 0}, {30, 0, 0}, {20, 10, 0}, {25, 5.0001f, 1e-5f}};
    static const unsigned quadf[2][3] = {{0, 1, 2}, {0, 2, 3}},
                          sliverf[2][3] = {{0, 1, 2}, {1, 3, 2}};
    static const uint32_t one[2] = {1, 1};
    static const char *const mirror2[2] = {"Mirror", "Mirror"}, *const half[2] = {"Mirror",
                                                                                  "Grey"};
    ut_buf b;
    const char *path;
    scene_scene s;
    scene_frame *fr;
    cfg_options o;
    err_ctx e;
    int i, f;
    memset(&b, 0, sizeof b);
    ut_open(&b, TDS_M3DMAGIC);
    ut_open(&b, TDS_MDATA);
    sh_material(&b, "Mirror");
    sh_material(&b, "Grey");
    sh_mesh(&b, "Flat", 4, flat, 2, quadf, mirror2, one);
    sh_mesh(&b, "Bent", 4, bent, 2, quadf, mirror2, NULL);
    sh_mesh(&b, "Half", 4, matte, 2, quadf, half, NULL);
    sh_mesh(&b, "Sliver", 4, sliver, 2, sliverf, mirror2, one);
    sh_camera(&b, 0, -20, 5, 0, 0, 0);
    ut_close(&b);
    ut_moving_node(&b, "Flat"); /* by (10, 0, 0) from frame 0 to 10 */
    ut_close(&b);
    path = sh_write_pair(&b, "planar",
                         "mat Mirror\nkd 0 0 0\nkr 0.9 0.9 0.9\nmat Grey\nkd 0.5 0.5 0.5\n");
    ut_options(&o);
    err_init(&e, NULL, NULL);
    ck_assert_msg(scene_build(&s, path, &o, NULL, 0, &e) == 0, "%s", e.msg);
    for (i = 0; i < s.nobjs; i++)
        ck_assert_msg(s.objs[i].planar_mirror == !strcmp(s.objs[i].name, "Flat"),
                      "%s: planar_mirror %d", s.objs[i].name, s.objs[i].planar_mirror);
    ck_assert_int_eq(s.nmirrors, 1);
    ck_assert_str_eq(s.objs[s.places[s.mirrors[0]].obj].name, "Flat");
    fr = scene_frame_new(&s);
    for (f = 0; f <= 10; f += 5) {
        const scene_mirror_state *ms = &fr->mirrors[0];
        mx_vec3 corner = mx_v3(f, 0, 0), far = mx_v3(f + 1, 2, 1);
        scene_frame_set(&s, fr, f);
        ck_assert_int_eq(fr->nmirrors, 1);
        ck_assert_int_eq(ms->place, s.mirrors[0]);
        ck_assert_double_eq_tol(fabs(mx_dot(ms->n, mx_v3(1, 0, -1))), sqrt(2), 1e-12);
        ck_assert_double_eq_tol(mx_dot(mx_sub(corner, ms->p), ms->n), 0, 1e-9);
        ck_assert_double_eq_tol(mx_dot(mx_sub(far, ms->p), ms->n), 0, 1e-9);
        ck_assert_double_eq_tol(ms->box.lo.x, f, 1e-9);
        ck_assert_double_eq_tol(ms->box.hi.z, 1, 1e-9);
    }
    scene_frame_free(fr);
    scene_release(&s);
    sh_remove_pair(path);
    ut_free(&b);
}
END_TEST

/* a floor of three small diffuse patches (kd 0.5, 0.2 x 0.2) at z = 0,
 * x = 0, 7.46 and 12; a mirror (kr 0.8, 20 x 20) at z = 10 above them;
 * and either a light at (0, 0, 4) (an omni, or a spot aimed up at the
 * mirror) or an area light "Light" of exitance 10, 1 x 1 around
 * (3, 0, 4), facing up; with `under` a second mirror, 1 x 1 upright at
 * x = -30 far below the floor, which nothing above the floor's front can
 * reach and which sends what falls on it further down (so a next event
 * through it, chosen half the time, finds nothing and the other counts
 * twice; one parallel to the first would add images of images).
 * The patches are so small that the light they send each other through
 * the mirror is below 1e-4 of what they receive. */
static const double patch_x[3] = {0, 7.46, 12};

static const char *mirror_scene(ut_buf *b, int light, int under)
{
    static const float mv[4][3] = {{-10, -10, 10}, {-10, 10, 10}, {10, 10, 10}, {10, -10, 10}};
    static const float uv[4][3] = {{-30, -0.5f, -20.5f},
                                   {-30, 0.5f, -20.5f},
                                   {-30, 0.5f, -19.5f},
                                   {-30, -0.5f, -19.5f}};
    static const float lv[4][3] = {{2.5f, -0.5f, 4},
                                   {3.5f, -0.5f, 4},
                                   {3.5f, 0.5f, 4},
                                   {2.5f, 0.5f, 4}};
    static const float at[3] = {0, 0, 4}, up[3] = {0, 0, 10};
    static const char *const names[3] = {"P0", "P1", "P2"};
    int i;
    memset(b, 0, sizeof *b);
    ut_open(b, TDS_M3DMAGIC);
    ut_open(b, TDS_MDATA);
    sh_material(b, "Grey");
    sh_material(b, "Mirror");
    sh_material(b, "Light");
    for (i = 0; i < 3; i++) {
        float x = (float)patch_x[i];
        float v[4][3] = {{x - 0.1f, -0.1f, 0},
                         {x + 0.1f, -0.1f, 0},
                         {x + 0.1f, 0.1f, 0},
                         {x - 0.1f, 0.1f, 0}};
        sh_quad(b, (const float(*)[3])v, names[i], "Grey");
    }
    sh_quad(b, mv, "Mirror", "Mirror");
    if (under)
        sh_quad(b, uv, "Under", "Mirror");
    if (light == 2)
        sh_quad(b, lv, "Lamp", "Light");
    else
        sh_lamp(b, at, light ? up : NULL);
    sh_camera(b, 0, -20, 5, 0, 0, 5);
    ut_close(b);
    ut_close(b);
    return sh_write_pair(b, "mirror",
                         "lom Light 1 1 1 10\nmat Light\nkd 0 0 0\nmat Grey\nkd 0.5 0.5 0.5\n"
                         "mat Mirror\nkd 0 0 0\nkr 0.8 0.8 0.8\n");
}

/* what a point (omni, or a spot aimed up) at (0, 0, 4) gives a patch at
 * x through the mirror: a second light at its image (0, 0, 16), times kr,
 * in the spot's cone along the reflected way (conventions.md's smoothstep
 * in the cosine between the half angles 20 and 30 degrees) */
static double mirrored_point(mx_vec3 x, int spot, int k)
{
    static const double phi[3] = {1000, 500, 250};
    double h2 = x.x * x.x + x.y * x.y, r2 = h2 + 16 * 16, cosp = 16 / sqrt(r2), f = 1;
    if (spot) {
        /* the way meets the mirror at 0.375 x + (0, 0, 10): from the light
         * 0.375 x + (0, 0, 6), against the axis +z */
        double ca = 6 / sqrt(0.140625 * h2 + 36), cf = cos(MX_PI / 6), ch = cos(MX_PI / 9),
               u = (ca - cf) / (ch - cf);
        f = ca <= cf ? 0 : ca >= ch ? 1 : u * u * (3 - 2 * u);
    }
    return 0.5 / MX_PI * 0.8 * phi[k] / (4 * MX_PI) * cosp / r2 * f;
}

/* a point or spot light through a planar mirror, against that closed form:
 * pt_mirror_nee 1 finds it (every path the same: one light, one mirror,
 * both found by deterministic connections), 0 never does; the omni's own
 * direct light is there either way */
START_TEST(point_light_through_a_planar_mirror)
{
    int spot = _i, nee, i, k;
    ut_buf b;
    const char *path = mirror_scene(&b, spot, 0);
    scene_scene s;
    scene_frame *fr;
    cfg_options o;
    err_ctx e;
    ut_options(&o);
    err_init(&e, NULL, NULL);
    ck_assert_msg(scene_build(&s, path, &o, NULL, 0, &e) == 0, "%s", e.msg);
    fr = scene_frame_new(&s);
    scene_frame_set(&s, fr, 0);
    ck_assert_int_eq(fr->nmirrors, 1);
    for (nee = 0; nee < 2; nee++) {
        o.pt_mirror_nee = nee;
        for (i = 0; i < 3; i++) {
            double L[3], a = patch_x[i];
            surface_counters c;
            rng_state r = rng_seed(7, 0, (uint64_t)i, 0);
            mx_vec3 x = mx_v3(a + 0.03, 0.02, 0);
            double r2 = mx_dot(x, x) + 16;
            memset(&c, 0, sizeof c);
            sh_pt(&o, &s, fr, mx_add(x, mx_v3(0.1, 0.05, 1)), mx_v3(-0.1, -0.05, -1), L, &c, &r);
            for (k = 0; k < 3; k++) {
                static const double phi[3] = {1000, 500, 250};
                double direct = spot ? 0
                                     : 0.5 / MX_PI * phi[k] * (4 / sqrt(r2)) / (4 * MX_PI * r2);
                double want = direct + (nee ? mirrored_point(x, spot, k) : 0);
                ck_assert_msg(fabs(L[k] - want) <= 1e-4 * want + 1e-12 * phi[k],
                              "spot %d nee %d patch %d ch %d: %.9g vs %.9g", spot, nee, i, k,
                              L[k], want);
            }
            if (nee && spot && i == 1) /* the smoothstep's middle: a fair test of the cone */
                ck_assert_double_gt(L[0], 0.2 * mirrored_point(x, 0, 0));
            if (nee && spot && i == 2) /* outside the falloff: dark */
                ck_assert_double_eq(L[0], 0);
        }
    }
    scene_frame_free(fr);
    scene_release(&s);
    sh_remove_pair(path);
    ut_free(&b);
}
END_TEST

/* an area light seen only through a planar mirror (it faces up, away from
 * the patches): the path tracer with pt_mirror_nee 0 finds it when a
 * diffuse bounce meets the mirror and then the light, with 1 by its image
 * as well and then not again; both converge to the closed form of the
 * image (Lambert's polygon formula times kr), the next event with a
 * fraction of the noise although it picks the mirror under the floor, which
 * gives nothing, half the time */
START_TEST(area_light_through_a_planar_mirror)
{
    ut_buf b;
    const char *path = mirror_scene(&b, 2, 1);
    scene_scene s;
    scene_frame *fr;
    cfg_options o;
    err_ctx e;
    mx_vec3 image[4], x = mx_v3(0.03, 0.02, 0);
    double want, se_of[2];
    int nee, i;
    for (i = 0; i < 4; i++) /* (3 -+ 0.5, -+ 0.5, 4) mirrored in z = 10 */
        image[i] = mx_v3(i == 1 || i == 2 ? 3.5 : 2.5, i < 2 ? -0.5 : 0.5, 16);
    want = 0.5 / MX_PI * 0.8 * sh_polygon_irradiance(image, 4, x, mx_v3(0, 0, 1), 10);
    ut_options(&o);
    err_init(&e, NULL, NULL);
    ck_assert_msg(scene_build(&s, path, &o, NULL, 0, &e) == 0, "%s", e.msg);
    fr = scene_frame_new(&s);
    scene_frame_set(&s, fr, 0);
    ck_assert_int_eq(fr->nmirrors, 2);
    for (nee = 0; nee < 2; nee++) {
        double sum = 0, sum2 = 0, mean, L[3];
        surface_counters c;
        rng_state r = rng_seed(11, 0, (uint64_t)nee, 0);
        int n = 200000;
        o.pt_mirror_nee = nee;
        memset(&c, 0, sizeof c);
        for (i = 0; i < n; i++) {
            sh_pt(&o, &s, fr, mx_add(x, mx_v3(0.1, 0.05, 1)), mx_v3(-0.1, -0.05, -1), L, &c, &r);
            sum += L[0];
            sum2 += L[0] * L[0];
        }
        mean = sum / n;
        se_of[nee] = sqrt((sum2 / n - mean * mean) / (n - 1));
        ck_assert_msg(fabs(mean - want) < 4 * se_of[nee] + 1e-4 * want,
                      "pt_mirror_nee %d: %g +- %g vs %g", nee, mean, se_of[nee], want);
    }
    /* the point of it: the image is sampled, not found by chance */
    ck_assert_msg(se_of[1] < 0.1 * se_of[0], "standard errors %g (1) and %g (0)", se_of[1],
                  se_of[0]);
    scene_frame_free(fr);
    scene_release(&s);
    sh_remove_pair(path);
    ut_free(&b);
}
END_TEST

Suite *suite_surface(void)
{
    Suite *s = suite_create("surface");
    TCase *t = tcase_create("surface");
    tcase_set_timeout(t, 120);
    tcase_add_loop_test(t, diffuse_plane_under_omni_light, 0, 2);
    tcase_add_test(t, spot_light_cone);
    tcase_add_test(t, ray_weight_cutoff_bounds_the_tree);
    tcase_add_test(t, ray_tree_budget);
    tcase_add_test(t, plane_under_square_light);
    tcase_add_test(t, planar_mirrors_are_found);
    tcase_add_loop_test(t, point_light_through_a_planar_mirror, 0, 2);
    tcase_add_test(t, area_light_through_a_planar_mirror);
    suite_add_tcase(s, t);
    return s;
}
