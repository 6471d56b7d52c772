/*
 * nd.h - nested-dissection ordering for the decoder's Cholesky: multilevel
 * vertex-separator bisection (heavy-edge coarsening, BFS level-structure
 * separators, Fiduccia-Mattheyses-like refinement), leaves ordered by
 * approximate minimum degree (amd.h).
 */
#ifndef DMC_ND_H
#define DMC_ND_H

#include "internal.h"

/* Subgraphs of at most this many vertices are ordered by AMD. */
#define DMC_ND_LEAF_DEFAULT 256

/* Orders the graph (gp, gi) of n vertices with the convention of
 * dmc_amd_order (CSC-like adjacency, symmetric, no self loops): perm[k] is
 * the k-th pivot. Dense rows (degree above max(16, 10 sqrt n)) are left
 * out and ordered last, *ndense_out says how many. Each connected
 * component is dissected on its own; a part's separator follows the part.
 * leaf: subgraphs of at most leaf vertices are ordered by dmc_amd_order
 * (<= 0: DMC_ND_LEAF_DEFAULT). Integer only, deterministic (ties by vertex
 * index, no randomness), no recursion; memory O(n + gp[n]). Returns DMC_OK
 * or DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_nd_order(const dmc_alloc *al, int32_t n, const size_t *gp, const int32_t *gi,
                        int32_t leaf, int32_t *perm, int32_t *ndense_out);

#endif
