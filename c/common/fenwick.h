/*
 * fenwick.h - a Fenwick (binary indexed) tree of 0/1 flags over indices
 * 0 .. n-1: set or clear a flag, count the flags below an index, find the
 * index with a given number of flags below it, each in O(log n). The
 * connectivity coder ranks boundary vertices with it, the PERM coder the
 * indices not used yet. Header-only: both are decoder files.
 */
#ifndef DMC_FENWICK_H
#define DMC_FENWICK_H

#include "internal.h"

typedef struct dmc_fenwick {
    uint32_t n;
    uint32_t *tree; /* 1-based: node k covers (k - lowbit(k), k] */
} dmc_fenwick;

/* All flags clear (all_set 0) or all set (1). */
static inline dmc_status dmc_fenwick_init(dmc_fenwick *f, const dmc_alloc *alloc, uint32_t n, int all_set,
                                          const char *what, dmc_error *err)
{
    uint32_t i;
    f->n = n;
    f->tree = dmc_alloc_zeroed(alloc, (size_t)n + 1, sizeof *f->tree);
    if (!f->tree)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %s", what);
    for (i = 1; i <= n && all_set; i++)
        f->tree[i] = i & (0u - i);
    return DMC_OK;
}

/* Resizes f to n >= f->n indices (f->tree may be NULL: a first build) and
 * rebuilds it, in O(n), from flags[0 .. n-1] (each 0 or not 0), which must
 * be the flags f holds: a structure that grows keeps its flags beside the
 * tree. Node k covers (k - lowbit(k), k] whatever n is, so the tree is the
 * one a fresh dmc_fenwick_init of size n with those flags set would hold,
 * and select, which finds the same index for any n, gives the same
 * answers. On failure f is unchanged. */
static inline dmc_status dmc_fenwick_rebuild(dmc_fenwick *f, const dmc_alloc *alloc, uint32_t n,
                                             const unsigned char *flags, const char *what, dmc_error *err)
{
    uint32_t *t = dmc_alloc_array(alloc, (size_t)n + 1, sizeof *t);
    uint64_t k;
    if (!t)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %s", what);
    t[0] = 0;
    for (k = 1; k <= n; k++)
        t[k] = flags[k - 1] != 0;
    for (k = 1; k <= n; k++) {
        uint64_t parent = k + (k & (0u - k));
        if (parent <= n)
            t[parent] += t[k];
    }
    dmc_free(alloc, f->tree);
    f->tree = t;
    f->n = n;
    return DMC_OK;
}

static inline void dmc_fenwick_free(dmc_fenwick *f, const dmc_alloc *alloc)
{
    dmc_free(alloc, f->tree);
    f->tree = NULL;
}

/* Adds +1 (set) or -1 (clear) at index i; the caller keeps flags 0 or 1. */
static inline void dmc_fenwick_add(dmc_fenwick *f, uint32_t i, int set)
{
    uint32_t k;
    for (k = i + 1; k <= f->n; k += k & (0u - k))
        f->tree[k] += set ? 1u : (uint32_t)-1;
}

/* Flags set among indices [0, i). */
static inline uint32_t dmc_fenwick_prefix(const dmc_fenwick *f, uint32_t i)
{
    uint32_t sum = 0;
    for (; i > 0; i -= i & (0u - i))
        sum += f->tree[i];
    return sum;
}

/* The index of the set flag with `before` set flags below it (before <
 * the number of set flags). */
static inline uint32_t dmc_fenwick_select(const dmc_fenwick *f, uint32_t before)
{
    uint32_t pos = 0, step = 1;
    while (step * 2 <= f->n)
        step *= 2;
    for (; step; step /= 2)
        if (pos + step <= f->n && f->tree[pos + step] <= before) {
            pos += step;
            before -= f->tree[pos];
        }
    return pos;
}

#endif
