/* The material model (bsdf.h): Snell's law and total internal reflection,
 * the Phong lobe's peak, energy conservation of textured materials, and
 * the lobes' sampling against their own evaluation: each sample's weight
 * is f cos / (pdf p), each lobe's density integrates to 1, no material
 * reflects more than it receives, and the roulette picks each lobe with
 * the probability it claims. */
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bsdf.h"
#include "mc.h"
#include "rng.h"
#include "pt.h"
#include "render.h"
#include "scene.h"
#include "shade.h"
#include "shading.h"
#include "tds_chunks.h"
#include "util.h"

/* a walk other than bsdf_order's: the roulette must keep its
 * probabilities in any */
static const bsdf_lobe other_order[BSDF_LOBES] = {BSDF_DIFFUSE, BSDF_GLOSSY, BSDF_MIRROR,
                                                  BSDF_TRANSMIT};

/* a grey material of those coefficients, Phong exponent ns, index 1.5 */
static bsdf material_of(double kd, double ks, double kr, double kt, double ns)
{
    bsdf b;
    int c;
    for (c = 0; c < 3; c++) {
        b.k[BSDF_DIFFUSE][c] = kd;
        b.k[BSDF_GLOSSY][c] = ks;
        b.k[BSDF_MIRROR][c] = kr;
        b.k[BSDF_TRANSMIT][c] = kt;
    }
    b.ns = ns;
    b.ri = 1.5;
    return b;
}

/* a random material with kd + ks + kr + kt <= 1 in each channel (the
 * scene's energy conservation, eq. 1.5, 1.9-1.10), Phong exponent 0..100 */
static bsdf random_material(rng_state *r)
{
    bsdf b;
    int c, l;
    for (c = 0; c < 3; c++) {
        double u[BSDF_LOBES], sum = 0, scale = rng_uniform(r);
        for (l = 0; l < BSDF_LOBES; l++)
            sum += u[l] = rng_uniform(r) < 0.3 ? 0 : rng_uniform(r);
        for (l = 0; l < BSDF_LOBES; l++)
            b.k[l][c] = sum > 0 ? u[l] / sum * scale : 0;
    }
    b.ns = 100 * rng_uniform(r) * rng_uniform(r);
    b.ri = 1 + rng_uniform(r);
    return b;
}

/* a random incoming direction towards the surface z = 0 from above */
static mx_vec3 random_incoming(rng_state *r)
{
    double z = -0.05 - 0.95 * rng_uniform(r), a = 2 * MX_PI * rng_uniform(r);
    double s = sqrt(1 - z * z);
    return mx_v3(s * cos(a), s * sin(a), z);
}

/* b with every lobe but l set to 0 */
static bsdf only(const bsdf *b, bsdf_lobe l)
{
    bsdf o = *b;
    int i, c;
    for (i = 0; i < BSDF_LOBES; i++)
        for (c = 0; c < 3; c++)
            if (i != (int)l)
                o.k[i][c] = 0;
    return o;
}

START_TEST(snell_and_total_internal_reflection)
{
    mx_vec3 n = mx_v3(0, 0, 1), t;
    double a = 30 * MX_PI / 180;
    mx_vec3 d = mx_v3(sin(a), 0, -cos(a));
    /* into glass: sin(theta_t) = sin(30) / 1.5 */
    ck_assert(bsdf_refract(d, n, 1 / 1.5, &t));
    ck_assert_double_eq_tol(t.x, 0.5 / 1.5, 1e-15);
    ck_assert_double_lt(t.z, 0);
    ck_assert_double_eq_tol(mx_len(t), 1, 1e-15);
    /* out of glass at 45 degrees: beyond the critical angle asin(1/1.5) */
    a = 45 * MX_PI / 180;
    d = mx_v3(sin(a), 0, -cos(a));
    ck_assert(!bsdf_refract(d, n, 1.5, &t));
    /* just below the critical angle it still refracts, nearly grazing */
    a = asin(1 / 1.5) - 1e-6;
    d = mx_v3(sin(a), 0, -cos(a));
    ck_assert(bsdf_refract(d, n, 1.5, &t));
    ck_assert_double_gt(t.x, 0.999);
    /* index 1: straight through */
    ck_assert(bsdf_refract(d, n, 1.0, &t));
    ck_assert_double_lt(mx_len(mx_sub(t, d)), 1e-15);
    /* mirror: r = d - 2 (n.d) n */
    t = bsdf_reflect(d, n);
    ck_assert_double_eq_tol(t.x, d.x, 1e-15);
    ck_assert_double_eq_tol(t.z, -d.z, 1e-15);
}
END_TEST

START_TEST(phong_lobe)
{
    bsdf b = material_of(0.2, 0.5, 0, 0, 64);
    double f[3];
    mx_vec3 n = mx_v3(0, 0, 1), wi = mx_norm(mx_v3(1, 0, 1)), wo = mx_norm(mx_v3(-1, 0, 1));
    bsdf_eval(&b, n, wi, wo, f); /* at the mirror direction: cos = 1 */
    ck_assert_double_eq_tol(f[0], 0.2 / MX_PI + 0.5 * 66 / (2 * MX_PI), 1e-12);
    wo = mx_norm(mx_v3(1, 0, 1)); /* back towards the light: cos = 0 */
    bsdf_eval(&b, n, wi, wo, f);
    ck_assert_double_eq_tol(f[0], 0.2 / MX_PI, 1e-12);
}
END_TEST

/* a material with float diffuse and specular colours, shininess strength
 * in percent and, when tex is not NULL, texture map 1 */
static void material_spec(ut_buf *b, const char *name, const float kd[3], const float ks[3],
                          int strength, const char *tex)
{
    int k;
    ut_open(b, TDS_MAT_ENTRY);
    ut_open(b, TDS_MAT_NAME);
    ut_str(b, name);
    ut_close(b);
    ut_open(b, TDS_MAT_DIFFUSE);
    ut_open(b, TDS_COLOR_F);
    for (k = 0; k < 3; k++)
        ut_f32(b, kd[k]);
    ut_close(b);
    ut_close(b);
    ut_open(b, TDS_MAT_SPECULAR);
    ut_open(b, TDS_COLOR_F);
    for (k = 0; k < 3; k++)
        ut_f32(b, ks[k]);
    ut_close(b);
    ut_close(b);
    ut_open(b, TDS_MAT_SHIN2PCT);
    ut_open(b, TDS_INT_PERCENTAGE);
    ut_u16(b, (unsigned)strength);
    ut_close(b);
    ut_close(b);
    /* a shininess: at 0 % the material would have no highlight (highlight_rule 3ds) */
    ut_open(b, TDS_MAT_SHININESS);
    ut_open(b, TDS_INT_PERCENTAGE);
    ut_u16(b, 50);
    ut_close(b);
    ut_close(b);
    if (tex) {
        ut_open(b, TDS_MAT_TEXMAP);
        ut_open(b, TDS_MAT_MAPNAME);
        ut_str(b, tex);
        ut_close(b);
        ut_close(b);
    }
    ut_close(b);
}

static int mat_index(const scene_scene *s, const char *name)
{
    int i;
    for (i = 0; i < s->nmats; i++)
        if (!strcmp(s->mats[i].name, name))
            return i;
    ck_abort_msg("no material %s", name);
    return -1;
}

static double srgb(double c) /* IEC 61966-2-1, from the standard */
{
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

/* Energy conservation (conventions.md, "Materials"): pyramob's case, a
 * gold diffuse colour with a grey specular one whose sum exceeds 1.  By
 * default kd and ks are scaled by one factor, so the specular colour stays
 * grey and the diffuse keeps its hue, and a coloured kt + kr above 1 is
 * divided by its largest channel; `profile thesis` scales each channel
 * alone (the grey turns blue).  The textured path (scene_coefficients) does
 * the same with the texel as kd. */
START_TEST(energy_conservation_keeps_hue)
{
    static const float v1[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    static const float v2[4][3] = {{2, 0, 0}, {3, 0, 0}, {3, 1, 0}, {2, 1, 0}};
    static const float v3[4][3] = {{4, 0, 0}, {5, 0, 0}, {5, 1, 0}, {4, 1, 0}};
    static const float gold[3] = {1.0f, 0.766f, 0.336f}, grey[3] = {0.44f, 0.44f, 0.44f};
    static const float white[3] = {1, 1, 1}, half[3] = {0.5f, 0.5f, 0.5f};
    static const unsigned char yellow[3] = {255, 255, 0};
    char texname[64], texpath[128];
    const char *path;
    ut_buf b;
    png_image im;
    int thesis, k;
    snprintf(texname, sizeof texname, "r_mc_%d_yellow.png", (int)getpid());
    snprintf(texpath, sizeof texpath, "/tmp/%s", texname);
    memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    im.width = im.height = 1;
    im.format = PNG_FORMAT_RGB;
    ck_assert(png_image_write_to_file(&im, texpath, 0, yellow, 0, NULL));
    memset(&b, 0, sizeof b);
    ut_open(&b, TDS_M3DMAGIC);
    ut_open(&b, TDS_MDATA);
    material_spec(&b, "Gold", gold, grey, 100, NULL);
    material_spec(&b, "Glass", white, white, 0, NULL);
    material_spec(&b, "Tex", white, half, 100, texname);
    sh_quad(&b, v1, "A", "Gold");
    sh_quad(&b, v2, "B", "Glass");
    sh_quad(&b, v3, "C", "Tex");
    sh_camera(&b, 0, -5, 5, 2, 0, 0);
    ut_close(&b);
    ut_close(&b);
    path = sh_write_pair(&b, "energy_hue",
                         "mat Glass\nkd 0 0 0\nks 0 0 0\nkt 0.9 0.5 0.2\nkr 0.5 0.5 0.5\n");
    for (thesis = 0; thesis < 2; thesis++) {
        scene_scene s;
        cfg_options o;
        err_ctx e;
        const scene_material *g, *gl;
        double kd0[3], ks0[3], f, kd[3], ks[3];
        scene_hit h;
        cfg_defaults(&o); /* both profiles here, whatever R_PROFILE says */
        err_init(&e, NULL, NULL);
        if (thesis)
            ck_assert_int_eq(cfg_set(&o, "profile", "thesis", "test", &e), 0);
        ck_assert_msg(scene_build(&s, path, &o, NULL, 0, &e) == 0, "%s", e.msg);
        g = &s.mats[mat_index(&s, "Gold")];
        gl = &s.mats[mat_index(&s, "Glass")];
        for (k = 0; k < 3; k++) { /* the colours as read, before conservation */
            kd0[k] = thesis ? gold[k] : srgb(gold[k]);
            ks0[k] = thesis ? grey[k] : srgb(grey[k]);
        }
        ck_assert_double_gt(kd0[0] + ks0[0], 1); /* the case: red exceeds 1 */
        if (!thesis) {
            f = (1 - 0) / (kd0[0] + ks0[0]); /* red needs the most */
            for (k = 0; k < 3; k++) {
                ck_assert_double_eq_tol(g->kd[k], kd0[k] * f, 1e-12);
                ck_assert_double_eq_tol(g->ks[k], ks0[k] * f, 1e-12);
            }
            ck_assert_double_eq(g->ks[0], g->ks[1]);
            ck_assert_double_eq(g->ks[1], g->ks[2]); /* grey stays grey */
            for (k = 0; k < 3; k++) { /* kt + kr = 1.4 at most: all divided by 1.4 */
                ck_assert_double_eq_tol(gl->kt[k],
                                        (k == 0   ? 0.9
                                         : k == 1 ? 0.5
                                                  : 0.2) /
                                            1.4,
                                        1e-12);
                ck_assert_double_eq_tol(gl->kr[k], 0.5 / 1.4, 1e-12);
            }
        } else {
            for (k = 0; k < 3; k++) { /* each channel alone: to 1 where it exceeded */
                double sum = kd0[k] + ks0[k], fk = sum > 1 ? 1 / sum : 1;
                ck_assert_double_eq_tol(g->kd[k], kd0[k] * fk, 1e-12);
                ck_assert_double_eq_tol(g->ks[k], ks0[k] * fk, 1e-12);
            }
            ck_assert_double_gt(g->ks[2], g->ks[0] + 0.05); /* the grey turns blue */
            ck_assert_double_eq_tol(gl->kt[0], 0.9 / 1.4, 1e-12);
            ck_assert_double_eq_tol(gl->kr[0], 0.5 / 1.4, 1e-12);
            ck_assert_double_eq(gl->kt[1], 0.5);
            ck_assert_double_eq(gl->kt[2], 0.2);
            ck_assert_double_eq(gl->kr[1], 0.5);
        }
        /* a texel (1, 1, 0) as kd under a grey ks 0.5 (decoded by default) */
        memset(&h, 0, sizeof h);
        h.mat = mat_index(&s, "Tex");
        h.has_uv = 1;
        h.uv[0] = h.uv[1] = 0.5;
        ck_assert(tex_loaded(&s.mats[h.mat].tex));
        scene_coefficients(&s, &h, kd, ks);
        {
            double ksd = thesis ? 0.5 : srgb(0.5), fr = 1 / (1 + ksd);
            ck_assert_double_eq_tol(kd[0], fr, 1e-12);
            ck_assert_double_eq_tol(kd[1], fr, 1e-12);
            ck_assert_double_eq_tol(kd[2], 0, 1e-12);
            ck_assert_double_eq_tol(ks[0], ksd * fr, 1e-12);
            ck_assert_double_eq_tol(ks[2], thesis ? ksd : ksd * fr, 1e-12);
        }
        scene_release(&s);
    }
    sh_remove_pair(path);
    unlink(texpath);
    ut_free(&b);
}
END_TEST

/* the sampled lobe's weight is its f cos / (pdf p): bsdf_weight against
 * bsdf_eval and bsdf_pdf of that lobe alone, for random materials and
 * incoming directions, both walks, normalised or not */
START_TEST(sample_weight_is_eval_cos_over_pdf)
{
    rng_state r = rng_seed(23, 1, 0, 0);
    mx_vec3 n = mx_v3(0, 0, 1);
    int i, checked = 0;
    for (i = 0; i < 20000; i++) {
        bsdf b = random_material(&r);
        mx_vec3 d = random_incoming(&r);
        bsdf_roulette rr;
        double sum = bsdf_roulette_init(&rr, &b, i & 1 ? bsdf_order : other_order), w[3];
        bsdf_lobe l;
        bsdf_dir sd;
        int c;
        if (i & 2 && sum > 0)
            bsdf_roulette_normalise(&rr, sum);
        l = bsdf_choose(&rr, rng_uniform(&r));
        if (l == BSDF_ABSORBED ||
            !bsdf_sample(&b, l, d, n, n, 1, rng_uniform(&r), rng_uniform(&r), 0, &sd))
            continue;
        ck_assert_int_eq(sd.lobe, l);
        bsdf_weight(&b, &rr, &sd, w);
        if (l == BSDF_DIFFUSE || l == BSDF_GLOSSY) {
            bsdf bl = only(&b, l);
            double f[3], cs = mx_dot(sd.wi, n), pdf = bsdf_pdf(&b, l, d, n, sd.wi);
            ck_assert(cs > 0 && pdf > 0);
            bsdf_eval(&bl, n, sd.wi, mx_scale3(d, -1), f);
            for (c = 0; c < 3; c++)
                ck_assert_double_eq_tol(w[c], f[c] * cs / (pdf * rr.p[l]),
                                        1e-9 * (1 + fabs(w[c])));
        } else { /* the ideal lobes: k / p, along the mirror or refracted direction */
            for (c = 0; c < 3; c++)
                ck_assert_double_eq_tol(w[c], b.k[l][c] / rr.p[l], 1e-12 * (1 + fabs(w[c])));
            if (l == BSDF_MIRROR || !sd.below)
                ck_assert(mx_len(mx_sub(sd.wi, bsdf_reflect(d, n))) < 1e-12);
            else
                ck_assert(mx_dot(sd.wi, n) < 0);
        }
        checked++;
    }
    ck_assert_int_gt(checked, 10000);
}
END_TEST

/* each rough lobe's density integrates to 1: over the sphere by uniform
 * directions (the glossy lobe's part below the surface included: the
 * sampler's lost part), within six standard errors */
START_TEST(lobe_density_integrates_to_one)
{
    static const double exps[] = {0, 1, 4, 12};
    rng_state r = rng_seed(23, 2, 0, 0);
    mx_vec3 n = mx_v3(0, 0, 1);
    int e, lobe, i, N = 400000;
    for (lobe = BSDF_DIFFUSE; lobe <= BSDF_GLOSSY; lobe++)
        for (e = 0; e < 4; e++) {
            bsdf b = material_of(0.3, 0.3, 0, 0, exps[e]);
            mx_vec3 d = random_incoming(&r);
            double s = 0, s2 = 0, mean, se;
            for (i = 0; i < N; i++) {
                double z = 1 - 2 * rng_uniform(&r), a = 2 * MX_PI * rng_uniform(&r);
                double q = sqrt(fmax(0, 1 - z * z));
                double v = 4 * MX_PI *
                           bsdf_pdf(&b, (bsdf_lobe)lobe, d, n, mx_v3(q * cos(a), q * sin(a), z));
                s += v;
                s2 += v * v;
            }
            mean = s / N;
            se = sqrt(fmax(0, s2 / N - mean * mean) / N);
            ck_assert_msg(fabs(mean - 1) < 6 * se + 1e-3, "lobe %d, ns %g: integral %g +- %g",
                          lobe, exps[e], mean, se);
            ck_assert(se < 0.02); /* the bound above means something */
        }
}
END_TEST

/* energy conservation: where kd + ks + kr + kt <= 1, the expected weight
 * of one roulette step (the directional albedo) is at most 1, and at
 * least kd + kr + kt (only the glossy lobe loses a part, below the
 * surface), in every channel, within five standard errors */
START_TEST(albedo_at_most_one)
{
    rng_state r = rng_seed(23, 3, 0, 0);
    mx_vec3 n = mx_v3(0, 0, 1);
    int m, i, c, N = 20000;
    for (m = 0; m < 40; m++) {
        bsdf b = random_material(&r);
        mx_vec3 d = random_incoming(&r);
        double s[3] = {0, 0, 0}, s2[3] = {0, 0, 0};
        for (i = 0; i < N; i++) {
            bsdf_roulette rr;
            bsdf_dir sd;
            bsdf_lobe l;
            double w[3] = {0, 0, 0};
            bsdf_roulette_init(&rr, &b, other_order);
            l = bsdf_choose(&rr, rng_uniform(&r));
            if (l != BSDF_ABSORBED &&
                bsdf_sample(&b, l, d, n, n, 1, rng_uniform(&r), rng_uniform(&r), 0, &sd))
                bsdf_weight(&b, &rr, &sd, w);
            for (c = 0; c < 3; c++) {
                s[c] += w[c];
                s2[c] += w[c] * w[c];
            }
        }
        for (c = 0; c < 3; c++) {
            double mean = s[c] / N, se = sqrt(fmax(0, s2[c] / N - mean * mean) / N);
            double lo = b.k[BSDF_DIFFUSE][c] + b.k[BSDF_MIRROR][c] + b.k[BSDF_TRANSMIT][c];
            double hi = lo + b.k[BSDF_GLOSSY][c];
            ck_assert(hi <= 1 + 1e-12);
            ck_assert_msg(mean <= hi + 5 * se + 1e-12 && mean >= lo - 5 * se - 1e-12,
                          "material %d channel %d: albedo %g +- %g outside [%g, %g]", m, c, mean,
                          se, lo, hi);
        }
    }
}
END_TEST

/* the roulette picks each lobe with the probability it claims (rr.p, the
 * channel means), absorbs with what is left, and after normalising never
 * absorbs; in either walk order, within five binomial standard errors */
START_TEST(roulette_picks_with_claimed_probabilities)
{
    rng_state r = rng_seed(23, 4, 0, 0);
    int m, i, l, N = 100000;
    for (m = 0; m < 8; m++) {
        bsdf b = random_material(&r);
        bsdf_roulette rr;
        int count[BSDF_LOBES + 1] = {0}, norm = m & 1;
        double sum = bsdf_roulette_init(&rr, &b, m & 2 ? bsdf_order : other_order), left;
        for (l = 0; l < BSDF_LOBES; l++)
            ck_assert_double_eq_tol(rr.p[l], mx_avg3(b.k[l]), 1e-15);
        if (norm && sum > 0)
            bsdf_roulette_normalise(&rr, sum);
        for (i = 0; i < N; i++)
            count[bsdf_choose(&rr, rng_uniform(&r))]++;
        left = 1;
        for (l = 0; l < BSDF_LOBES; l++) {
            double f = (double)count[l] / N, se = sqrt(rr.p[l] * (1 - rr.p[l]) / N);
            ck_assert_msg(fabs(f - rr.p[l]) <= 5 * se + 1e-12, "lobe %d: %g, claimed %g", l, f,
                          rr.p[l]);
            left -= rr.p[l];
        }
        if (norm && sum > 0)
            ck_assert_int_eq(count[BSDF_ABSORBED], 0);
        else
            ck_assert(fabs((double)count[BSDF_ABSORBED] / N - left) <=
                      5 * sqrt(fmax(left * (1 - left), 0) / N) + 1e-12);
    }
}
END_TEST

Suite *suite_bsdf(void)
{
    Suite *s = suite_create("bsdf");
    TCase *t = tcase_create("bsdf");
    tcase_set_timeout(t, 120);
    tcase_add_test(t, energy_conservation_keeps_hue);
    tcase_add_test(t, snell_and_total_internal_reflection);
    tcase_add_test(t, phong_lobe);
    tcase_add_test(t, sample_weight_is_eval_cos_over_pdf);
    tcase_add_test(t, lobe_density_integrates_to_one);
    tcase_add_test(t, albedo_at_most_one);
    tcase_add_test(t, roulette_picks_with_claimed_probabilities);
    suite_add_tcase(s, t);
    return s;
}
