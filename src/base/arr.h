/* arr: arrays that grow as they fill, and the comparison qsort needs for
 * doubles.
 *
 * Contract: arr points to *cap elements of size bytes (NULL when *cap is
 * 0).  Both calls return the array, perhaps moved, with *cap raised so
 * that it holds at least `need` elements, or NULL when memory runs out or
 * need * size overflows a size_t: arr and *cap are then untouched and arr
 * is still the caller's to free.  New elements are not written (a large
 * array's pages stay uncommitted until used; a caller that needs zeros
 * clears them).  No message: the caller names what it was growing. */
#ifndef ARR_H
#define ARR_H

#include <stddef.h>

/* Grows by doubling, from `first` elements when *cap is 0, so that n
 * appends cost O(n) in all. */
void *arr_grow(void *arr, size_t need, size_t *cap, size_t size, size_t first);
/* Grows to exactly `need` elements (a count known in advance). */
void *arr_reserve(void *arr, size_t need, size_t *cap, size_t size);

/* qsort's comparison of two doubles, ascending (no NaN expected) */
int arr_cmp_double(const void *a, const void *b);

/* The k-th smallest of a[0..n-1] (k < n, no NaN): the value qsort with
 * arr_cmp_double would leave at a[k], found in O(n) (Hoare's FIND); a is
 * reordered. */
double arr_select_double(double *a, size_t n, size_t k);

#endif
