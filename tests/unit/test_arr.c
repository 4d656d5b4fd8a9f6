/* arr: the k-th smallest by arr_select_double against a full qsort, on
 * arrays with ties, runs and reversed order (the pilot's 99th percentile
 * reads it instead of a sort). */
#include <stdlib.h>

#include "arr.h"
#include "rng.h"
#include "util.h"

START_TEST(select_matches_sort)
{
    enum { N = 257 };
    double a[N], sorted[N], work[N];
    rng_state r = rng_seed(7, 0, 0, 0);
    int kind, n, k, i;
    for (kind = 0; kind < 4; kind++)
        for (n = 1; n <= N; n += n < 8 ? 1 : 31) {
            for (i = 0; i < n; i++)
                a[i] = kind == 0   ? rng_uniform(&r)
                       : kind == 1 ? (double)(int)(4 * rng_uniform(&r)) /* ties */
                       : kind == 2 ? (double)i                          /* sorted */
                                   : (double)(n - i);                   /* reversed */
            for (i = 0; i < n; i++)
                sorted[i] = a[i];
            qsort(sorted, (size_t)n, sizeof *sorted, arr_cmp_double);
            for (k = 0; k < n; k++) {
                for (i = 0; i < n; i++)
                    work[i] = a[i];
                ck_assert_double_eq(arr_select_double(work, (size_t)n, (size_t)k), sorted[k]);
            }
        }
}
END_TEST

Suite *suite_arr(void)
{
    Suite *s = suite_create("arr");
    TCase *t = tcase_create("arr");
    tcase_add_test(t, select_matches_sort);
    suite_add_tcase(s, t);
    return s;
}
