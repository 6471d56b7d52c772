/*
 * sort.c - dmc_sort_u32 (internal.h): the decoder's one sort of small
 * index lists (a vertex's neighbours, a supernode's rows). Insertion for
 * short lists, heapsort for long ones: n log n at worst, no recursion, and
 * the same result everywhere (the values are sorted, so equal keys are
 * indistinguishable and stability does not matter).
 */
#include "internal.h"

void dmc_sort_u32(uint32_t *x, size_t n)
{
    size_t i, start, end, root, child;
    uint32_t t;
    if (n <= 24) {
        for (i = 1; i < n; i++) {
            size_t k = i;
            t = x[i];
            while (k > 0 && x[k - 1] > t) {
                x[k] = x[k - 1];
                k--;
            }
            x[k] = t;
        }
        return;
    }
    for (start = n / 2; start-- > 0;) {
        for (root = start; (child = 2 * root + 1) < n; root = child) {
            if (child + 1 < n && x[child] < x[child + 1])
                child++;
            if (x[root] >= x[child])
                break;
            t = x[root], x[root] = x[child], x[child] = t;
        }
    }
    for (end = n - 1; end > 0; end--) {
        t = x[0], x[0] = x[end], x[end] = t;
        for (root = 0; (child = 2 * root + 1) < end; root = child) {
            if (child + 1 < end && x[child] < x[child + 1])
                child++;
            if (x[root] >= x[child])
                break;
            t = x[root], x[root] = x[child], x[child] = t;
        }
    }
}
