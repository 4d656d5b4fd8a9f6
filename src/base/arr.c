/* arr: arrays that grow by doubling (arr.h). */
#include "arr.h"

#include <stdint.h>
#include <stdlib.h>

void *arr_reserve(void *arr, size_t need, size_t *cap, size_t size)
{
    void *p;
    if (need <= *cap)
        return arr;
    if (size && need > SIZE_MAX / size)
        return NULL;
    p = realloc(arr, need * size);
    if (!p)
        return NULL;
    *cap = need;
    return p;
}

void *arr_grow(void *arr, size_t need, size_t *cap, size_t size, size_t first)
{
    size_t nc = *cap ? *cap : first ? first : 1;
    if (need <= *cap)
        return arr;
    while (nc < need) {
        if (nc > SIZE_MAX / 2)
            return NULL;
        nc *= 2;
    }
    return arr_reserve(arr, nc, cap, size);
}

int arr_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

double arr_select_double(double *a, size_t n, size_t k)
{
    /* Wirth's FIND (Algorithms + Data Structures = Programs, 1976): the
     * partition about a[k] keeps the k-th in a[l..r] */
    long l = 0, r = (long)n - 1, kk = (long)k;
    while (l < r) {
        double x = a[kk], t;
        long i = l, j = r;
        do {
            while (a[i] < x)
                i++;
            while (x < a[j])
                j--;
            if (i <= j) {
                t = a[i];
                a[i] = a[j];
                a[j] = t;
                i++;
                j--;
            }
        } while (i <= j);
        if (j < kk)
            l = i;
        if (kk < i)
            r = j;
    }
    return a[kk];
}
