/* Matrices and quaternions against values worked out by hand. */
#include <math.h>

#include "mx.h"
#include "util.h"

START_TEST(inverse_and_products)
{
    mx_mat4 a = mx_mul(mx_translate(mx_v3(1, 2, 3)),
                       mx_mul(mx_from_quat(mx_qaxis_angle(mx_v3(1, 1, 0), 0.7)),
                              mx_scaling(mx_v3(2, -3, 0.5)))),
            inv;
    ck_assert(mx_inverse(a, &inv));
    ck_assert_double_lt(mx_rel_diff(mx_mul(a, inv), mx_identity()), 1e-14);
    ck_assert(!mx_inverse(mx_scaling(mx_v3(1, 0, 1)), &inv));
    ck_assert_double_eq(mx_rel_diff(inv, mx_identity()), 0);
}
END_TEST

START_TEST(quaternion_rotation)
{
    /* 90 degrees about z takes x to y */
    mx_vec3 v = mx_dir(mx_from_quat(mx_qaxis_angle(mx_v3(0, 0, 5), MX_PI / 2)), mx_v3(1, 0, 0));
    mx_quat a = mx_qaxis_angle(mx_v3(0, 0, 1), 0.2), b = mx_qaxis_angle(mx_v3(0, 0, 1), 1.0);
    mx_quat h = mx_qslerp(a, b, 0.5), l = mx_qexp(mx_qln(b));
    ck_assert_double_eq_tol(v.x, 0, 1e-15);
    ck_assert_double_eq_tol(v.y, 1, 1e-15);
    ck_assert_double_eq_tol(v.z, 0, 1e-15);
    ck_assert_double_eq_tol(h.w, cos(0.3), 1e-14);
    ck_assert_double_eq_tol(h.z, sin(0.3), 1e-14);
    ck_assert_double_eq_tol(l.w, b.w, 1e-15);
    ck_assert_double_eq_tol(l.z, b.z, 1e-15);
    /* a zero axis is no rotation */
    h = mx_qaxis_angle(mx_v3(0, 0, 0), 1.0);
    ck_assert_double_eq(h.w, 1);
    ck_assert_double_eq(h.x, 0);
}
END_TEST

Suite *suite_mx(void)
{
    Suite *s = suite_create("mx");
    TCase *t = tcase_create("mx");
    tcase_add_test(t, inverse_and_products);
    tcase_add_test(t, quaternion_rotation);
    suite_add_tcase(s, t);
    return s;
}
