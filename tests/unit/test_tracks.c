/* Synthetic tracks whose values are derived by hand (no real file uses
 * tension, continuity, bias, ease or loop flags).  The Hermite basis at
 * u = 1/2 is (1/2, 1/2, 1/8, -1/8) and at u = 1/4 it is
 * (0.84375, 0.15625, 0.140625, -0.046875) for (p0, p1, out-tangent of p0,
 * in-tangent of p1).  Tangents follow doc/conventions.md: Kochanek-Bartels with
 * half-chord end keys. */
#include <math.h>
#include <string.h>

#include "tds.h"
#include "util.h"

#define EPS 1e-12

static tds_key key(double frame, double v)
{
    tds_key k;
    memset(&k, 0, sizeof k);
    k.frame = frame;
    k.v[0] = v;
    return k;
}

static double eval1(tds_track *t, double frame)
{
    double out[3] = {0, 0, 0};
    ck_assert(tds_track_eval(t, frame, out));
    return out[0];
}

static tds_track track(tds_key *k, uint32_t n, unsigned flags)
{
    tds_track t;
    t.type = TDS_TRACK_FLOAT;
    t.flags = flags;
    t.nkeys = n;
    t.keys = k;
    tds_track_setup(&t);
    return t;
}

START_TEST(two_keys_half_chord)
{
    tds_key k[2];
    tds_track t;
    k[0] = key(0, 0);
    k[1] = key(10, 10);
    t = track(k, 2, 0);
    /* tangents 5 and 5 (half the chord 10); lib3ds' full chord would be
     * linear, 2.5 at u = 1/4 */
    ck_assert_double_eq_tol(k[0].dd[0], 5, EPS);
    ck_assert_double_eq_tol(k[1].ds[0], 5, EPS);
    ck_assert_double_eq_tol(eval1(&t, 5), 5, EPS);
    ck_assert_double_eq_tol(eval1(&t, 2.5), 10 * 0.15625 + 5 * 0.140625 - 5 * 0.046875, EPS);
    ck_assert_double_eq_tol(eval1(&t, 2.5), 2.03125, EPS);
    /* before the first and after the last key the end values hold */
    ck_assert_double_eq_tol(eval1(&t, -7), 0, EPS);
    ck_assert_double_eq_tol(eval1(&t, 99), 10, EPS);
    ck_assert_double_eq_tol(eval1(&t, 10), 10, EPS);
}
END_TEST

START_TEST(tension_one_flattens)
{
    tds_key k[2];
    tds_track t;
    k[0] = key(0, 0);
    k[1] = key(10, 10);
    k[0].tens = k[1].tens = 1;
    t = track(k, 2, 0);
    ck_assert_double_eq_tol(eval1(&t, 2.5), 1.5625, EPS); /* 10 h01(1/4) */
}
END_TEST

START_TEST(catmull_rom_interior)
{
    /* 0, 10, 0 at frames 0, 10, 20: the middle tangent is
     * 0.5*10 + 0.5*(-10) = 0, the last key's in-tangent -5 */
    tds_key k[3];
    tds_track t;
    k[0] = key(0, 0);
    k[1] = key(10, 10);
    k[2] = key(20, 0);
    t = track(k, 3, 0);
    ck_assert_double_eq_tol(k[1].dd[0], 0, EPS);
    ck_assert_double_eq_tol(k[1].ds[0], 0, EPS);
    ck_assert_double_eq_tol(eval1(&t, 15), 5.625, EPS); /* 10/2 + (-5)(-1/8) */
}
END_TEST

START_TEST(bias_and_continuity)
{
    tds_key k[3];
    tds_track t;
    /* bias 0.5: ksm = kdm = 0.75, ksp = kdp = 0.25; chords 10 and 20 */
    k[0] = key(0, 0);
    k[1] = key(10, 10);
    k[2] = key(20, 30);
    k[1].bias = 0.5;
    t = track(k, 3, 0);
    ck_assert_double_eq_tol(k[1].dd[0], 12.5, EPS);
    ck_assert_double_eq_tol(k[1].ds[0], 12.5, EPS);
    ck_assert_double_eq_tol(eval1(&t, 5), 4.0625, EPS); /* 5 + 5/8 - 12.5/8 */
    /* continuity 0.5: ksm = 0.25, ksp = 0.75, kdm = 0.75, kdp = 0.25 */
    k[0] = key(0, 0);
    k[1] = key(10, 10);
    k[2] = key(20, 30);
    k[1].cont = 0.5;
    t = track(k, 3, 0);
    ck_assert_double_eq_tol(k[1].ds[0], 17.5, EPS);
    ck_assert_double_eq_tol(k[1].dd[0], 12.5, EPS);
    ck_assert_double_eq_tol(eval1(&t, 15), 20.3125, EPS); /* 20 + 12.5/8 - 10/8 */
}
END_TEST

START_TEST(uneven_spacing)
{
    /* keys 10 and 30 frames apart: fp = 0.5, fn = 1.5, so the interior
     * in-tangent is 0.25*10 + 0.25*30 = 10 and the out-tangent 30 */
    tds_key k[3];
    tds_track t;
    k[0] = key(0, 0);
    k[1] = key(10, 10);
    k[2] = key(40, 40);
    t = track(k, 3, 0);
    ck_assert_double_eq_tol(k[1].ds[0], 10, EPS);
    ck_assert_double_eq_tol(k[1].dd[0], 30, EPS);
    ck_assert_double_eq_tol(eval1(&t, 5), 4.375, EPS); /* 5 + 5/8 - 10/8 */
}
END_TEST

START_TEST(ease_curve)
{
    ck_assert_double_eq_tol(tds_ease(0.3, 0, 0), 0.3, EPS);
    ck_assert_double_eq_tol(tds_ease(0.25, 0.5, 0.5), 0.125, EPS); /* (1/0.5) u^2 */
    ck_assert_double_eq_tol(tds_ease(0.5, 0.5, 0.5), 0.5, EPS);
    ck_assert_double_eq_tol(tds_ease(0.75, 0.5, 0.5), 0.875, EPS);
    /* ease from 0.3 only: k = 1/1.7 */
    ck_assert_double_eq_tol(tds_ease(0.2, 0.3, 0), 0.04 / 0.51, EPS);
    ck_assert_double_eq_tol(tds_ease(0.6, 0.3, 0), 0.9 / 1.7, EPS);
    ck_assert_double_eq_tol(tds_ease(1.0, 0.3, 0), 1.0, EPS);
    /* a sum above 1 is scaled: 0.8 + 0.8 acts as 0.5 + 0.5 */
    ck_assert_double_eq_tol(tds_ease(0.25, 0.8, 0.8), 0.125, EPS);
}
END_TEST

START_TEST(ease_in_track)
{
    /* ease_from of the first key and ease_to of the second, both 0.5, with
     * flat tangents: u = 1/4 -> u' = 1/8 -> 10 h01(1/8) */
    tds_key k[2];
    tds_track t;
    k[0] = key(0, 0);
    k[1] = key(10, 10);
    k[0].tens = k[1].tens = 1;
    k[0].ease_from = 0.5;
    k[1].ease_to = 0.5;
    t = track(k, 2, 0);
    ck_assert_double_eq_tol(eval1(&t, 2.5), 10 * (-2.0 / 512 + 3.0 / 64), EPS);
    /* the ease belongs to the segment: ease_to on the first key does nothing */
    k[0].ease_from = 0;
    k[1].ease_to = 0;
    k[0].ease_to = 0.9;
    t = track(k, 2, 0);
    ck_assert_double_eq_tol(eval1(&t, 2.5), 1.5625, EPS);
}
END_TEST

START_TEST(repeat_and_loop)
{
    tds_key k[3];
    tds_track t;
    k[0] = key(0, 0);
    k[1] = key(10, 10);
    t = track(k, 2, TDS_TRACK_REPEAT);
    ck_assert_double_eq_tol(eval1(&t, 15), eval1(&t, 5), EPS);
    ck_assert_double_eq_tol(eval1(&t, 22.5), 2.03125, EPS);
    ck_assert_double_eq_tol(eval1(&t, -7.5), 2.03125, EPS);
    t = track(k, 2, TDS_TRACK_SINGLE);
    ck_assert_double_eq_tol(eval1(&t, 15), 10, EPS);
    /* a loop 0, 10, 0 closes the curve: all tangents are zero */
    k[0] = key(0, 0);
    k[1] = key(10, 10);
    k[2] = key(20, 0);
    t = track(k, 3, TDS_TRACK_LOOP);
    ck_assert_double_eq_tol(k[0].dd[0], 0, EPS);
    ck_assert_double_eq_tol(k[2].ds[0], 0, EPS);
    ck_assert_double_eq_tol(k[1].dd[0], 0, EPS);
    ck_assert_double_eq_tol(eval1(&t, 2.5), 1.5625, EPS);
    ck_assert_double_eq_tol(eval1(&t, 22.5), 1.5625, EPS);
    /* without the loop flag the end keys keep half chords */
    t = track(k, 3, 0);
    ck_assert_double_eq_tol(k[0].dd[0], 5, EPS);
}
END_TEST

static tds_track rot_track(tds_key *k, uint32_t n)
{
    tds_track t;
    mx_quat q = mx_q(0, 0, 0, 1);
    uint32_t i;
    t.type = TDS_TRACK_ROT;
    t.flags = 0;
    t.nkeys = n;
    t.keys = k;
    for (i = 0; i < n; i++) { /* the reader's rule: increments, angle negated */
        q = mx_qmul(mx_qaxis_angle(mx_v3(k[i].v[0], k[i].v[1], k[i].v[2]), -k[i].v[3]), q);
        k[i].q = q;
    }
    tds_track_setup(&t);
    return t;
}

static double angle_z(mx_quat q)
{
    mx_vec3 x = mx_dir(mx_from_quat(q), mx_v3(1, 0, 0));
    return atan2(x.y, x.x);
}

START_TEST(rotation_keys)
{
    /* identity, then an increment of 90 degrees about z at frame 10: the
     * file's angle is negated, so x turns to -y; about one axis squad
     * follows the Hermite curve of the angle with half-chord tangents */
    tds_key k[3];
    tds_track t;
    memset(k, 0, sizeof k);
    k[0].v[2] = 1;
    k[1].frame = 10;
    k[1].v[2] = 1;
    k[1].v[3] = MX_PI / 2;
    t = rot_track(k, 2);
    ck_assert_double_eq_tol(angle_z(tds_track_eval_rot(&t, 10)), -MX_PI / 2, 1e-12);
    ck_assert_double_eq_tol(angle_z(tds_track_eval_rot(&t, 5)), -MX_PI / 4, 1e-12);
    ck_assert_double_eq_tol(angle_z(tds_track_eval_rot(&t, 2.5)), -0.203125 * MX_PI / 2, 1e-12);
    ck_assert_double_eq_tol(angle_z(tds_track_eval_rot(&t, 50)), -MX_PI / 2, 1e-12);
    /* two 45 degree increments equal one 90 degree key at the end */
    memset(k, 0, sizeof k);
    k[0].v[2] = 1;
    k[1].frame = 5;
    k[1].v[2] = 1;
    k[1].v[3] = MX_PI / 4;
    k[2].frame = 10;
    k[2].v[2] = 1;
    k[2].v[3] = MX_PI / 4;
    t = rot_track(k, 3);
    ck_assert_double_eq_tol(angle_z(tds_track_eval_rot(&t, 10)), -MX_PI / 2, 1e-12);
    ck_assert_double_eq_tol(angle_z(tds_track_eval_rot(&t, 5)), -MX_PI / 4, 1e-12);
}
END_TEST

START_TEST(rotation_short_way)
{
    /* an increment of 2 pi - 0.054 about -z is the same orientation as
     * 0.054 about +z, and is reached the short way (RotatingCube.3DS
     * writes such keys between keys of 0.054 about +z) */
    tds_key k[2];
    tds_track t;
    memset(k, 0, sizeof k);
    k[0].v[2] = 1;
    k[1].frame = 10;
    k[1].v[2] = -1;
    k[1].v[3] = 2 * MX_PI - 0.054;
    t = rot_track(k, 2);
    ck_assert_double_eq_tol(angle_z(tds_track_eval_rot(&t, 10)), -0.054, 1e-12);
    ck_assert_double_eq_tol(angle_z(tds_track_eval_rot(&t, 5)), -0.027, 1e-12);
    /* identical successive orientations stay put, no NaN */
    memset(k, 0, sizeof k);
    k[0].v[2] = 1;
    k[0].v[3] = 0.3;
    k[1].frame = 10;
    k[1].v[2] = 1;
    t = rot_track(k, 2);
    ck_assert_double_eq_tol(angle_z(tds_track_eval_rot(&t, 3.3)), -0.3, 1e-12);
}
END_TEST

START_TEST(rotation_half_turns)
{
    /* steps of exactly 180 degrees about z (q_k . q_k-1 = 0: neither way is
     * shorter): every in-between frame gives a unit quaternion, an
     * orthonormal matrix without NaN, turning by 180 degrees a step; two half turns
     * come back to the start */
    tds_key k[3];
    tds_track t;
    double f;
    memset(k, 0, sizeof k);
    k[0].v[2] = 1;
    k[1].frame = 10;
    k[1].v[2] = 1;
    k[1].v[3] = MX_PI;
    k[2].frame = 20;
    k[2].v[2] = 1;
    k[2].v[3] = MX_PI;
    t = rot_track(k, 3);
    for (f = 0; f <= 20; f += 0.25) {
        mx_quat q = tds_track_eval_rot(&t, f);
        mx_mat4 m = mx_from_quat(q);
        mx_vec3 x = mx_dir(m, mx_v3(1, 0, 0)), z = mx_dir(m, mx_v3(0, 0, 1));
        double n = q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z;
        ck_assert_msg(isfinite(n) && fabs(n - 1) < 1e-12, "frame %g: |q|^2 = %g", f, n);
        ck_assert_msg(fabs(mx_len(x) - 1) < 1e-12 && fabs(z.z - 1) < 1e-12,
                      "frame %g: the axis z stays, x stays unit", f);
    }
    ck_assert_double_eq_tol(fabs(angle_z(tds_track_eval_rot(&t, 10))), MX_PI, 1e-9);
    /* the Hermite curve of the angle: half-chord end tangent pi/2 at frame
     * 0, pi at frame 10, so at frame 5 pi/2 + (pi/2 - pi)/8 */
    ck_assert_double_eq_tol(fabs(angle_z(tds_track_eval_rot(&t, 5))), MX_PI / 2 - MX_PI / 16,
                            1e-9);
    ck_assert_double_eq_tol(angle_z(tds_track_eval_rot(&t, 20)), 0, 1e-9);
}
END_TEST

START_TEST(hide_track)
{
    /* each key toggles, from "shown": the state at f is the parity of the
     * keys at or before f, for every count of keys (the bisection's ends) */
    int32_t k[7] = {-3, 5, 8, 9, 20, 21, 40};
    tds_track t;
    uint32_t n, i;
    memset(&t, 0, sizeof t);
    t.type = TDS_TRACK_BOOL;
    t.frames = k;
    for (n = 0; n <= 7; n++) {
        double f;
        t.nkeys = n;
        for (f = -5; f <= 45; f += 0.5) {
            int s = 0;
            for (i = 0; i < n && k[i] <= f; i++)
                s = !s;
            ck_assert_msg(tds_track_eval_bool(&t, f) == s, "%u keys, frame %g", n, f);
        }
    }
    t.nkeys = 3;
    ck_assert_int_eq(tds_track_eval_bool(&t, 4), 1);
    ck_assert_int_eq(tds_track_eval_bool(&t, 5), 0);
    ck_assert_int_eq(tds_track_eval_bool(&t, 7.9), 0);
    ck_assert_int_eq(tds_track_eval_bool(&t, 8), 1);
    ck_assert_int_eq(tds_track_eval_bool(&t, NAN), 0);
}
END_TEST

START_TEST(camera_frame_roll)
{
    /* looking along +y from the origin: right = +x, up = +z; a bank of 90
     * degrees tilts up towards the image's left (-x) */
    mx_mat4 m = tds_camera_frame(mx_v3(0, 0, 0), mx_v3(0, 5, 0), 0);
    mx_vec3 r = mx_dir(m, mx_v3(1, 0, 0)), u = mx_dir(m, mx_v3(0, 1, 0)),
            b = mx_dir(m, mx_v3(0, 0, 1));
    ck_assert_double_lt(mx_len(mx_sub(r, mx_v3(1, 0, 0))), 1e-12);
    ck_assert_double_lt(mx_len(mx_sub(u, mx_v3(0, 0, 1))), 1e-12);
    ck_assert_double_lt(mx_len(mx_sub(b, mx_v3(0, -1, 0))), 1e-12);
    m = tds_camera_frame(mx_v3(1, 2, 3), mx_v3(1, 7, 3), 90);
    u = mx_dir(m, mx_v3(0, 1, 0));
    ck_assert_double_lt(mx_len(mx_sub(u, mx_v3(-1, 0, 0))), 1e-12);
    ck_assert_double_lt(mx_len(mx_sub(mx_point(m, mx_v3(0, 0, 0)), mx_v3(1, 2, 3))), 1e-12);
}
END_TEST

Suite *suite_tracks(void)
{
    Suite *s = suite_create("tracks");
    TCase *t = tcase_create("hand");
    tcase_add_test(t, two_keys_half_chord);
    tcase_add_test(t, tension_one_flattens);
    tcase_add_test(t, catmull_rom_interior);
    tcase_add_test(t, bias_and_continuity);
    tcase_add_test(t, uneven_spacing);
    tcase_add_test(t, ease_curve);
    tcase_add_test(t, ease_in_track);
    tcase_add_test(t, repeat_and_loop);
    tcase_add_test(t, rotation_keys);
    tcase_add_test(t, rotation_short_way);
    tcase_add_test(t, rotation_half_turns);
    tcase_add_test(t, hide_track);
    tcase_add_test(t, camera_frame_roll);
    suite_add_tcase(s, t);
    return s;
}
