/*
 * amd.h - approximate minimum degree ordering (Amestoy, Davis and Duff,
 * SIAM J. Matrix Anal. Appl. 17(4), 1996) for the decoder's Cholesky.
 */
#ifndef DMC_AMD_H
#define DMC_AMD_H

#include "internal.h"

/* For the ordering's and the factorisation's many arrays (amd.c,
 * cholesky.c): allocates count elements of ptr from the allocator `al` in
 * scope, or jumps to the function's `oom` label. */
#define ALLOC(ptr, count)                                                    \
    do {                                                                     \
        (ptr) = dmc_alloc_array(al, (size_t)(count), sizeof *(ptr));         \
        if (!(ptr))                                                          \
            goto oom;                                                        \
    } while (0)

/* Orders the graph (gp, gi) of n vertices (CSC-like adjacency, symmetric,
 * no self loops): perm[k] is the k-th pivot. Rows of degree above
 * max(16, 10 sqrt n) are "dense": left out and ordered last, and
 * *ndense_out says how many. Deterministic (no address-dependent order).
 * Returns DMC_OK or DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_amd_order(const dmc_alloc *al, int32_t n, const size_t *gp, const int32_t *gi,
                         int32_t *perm, int32_t *ndense_out);

/* The same for vertices 0..ninner-1 (perm gets ninner entries) of a graph
 * whose vertices ninner..n-1 are a halo: ordered after them by the caller
 * (separators of a nested dissection), they count in the degrees but are
 * never pivots. Only inner rows can be dense. */
dmc_status dmc_amd_order_halo(const dmc_alloc *al, int32_t n, int32_t ninner, const size_t *gp,
                              const int32_t *gi, int32_t *perm, int32_t *ndense_out);

#endif
