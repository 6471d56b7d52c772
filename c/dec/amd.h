/*
 * amd.h - approximate minimum degree ordering (Amestoy, Davis and Duff,
 * SIAM J. Matrix Anal. Appl. 17(4), 1996) for the decoder's Cholesky.
 */
#ifndef DMC_AMD_H
#define DMC_AMD_H

#include "internal.h"

/* Orders the graph (gp, gi) of n vertices (CSC-like adjacency, symmetric,
 * no self loops): perm[k] is the k-th pivot. Rows of degree above
 * max(16, 10 sqrt n) are "dense": left out and ordered last, and
 * *ndense_out says how many. Deterministic (no address-dependent order).
 * Returns DMC_OK or DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_amd_order(const dmc_alloc *al, int32_t n, const size_t *gp, const int32_t *gi,
                         int32_t *perm, int32_t *ndense_out);

#endif
