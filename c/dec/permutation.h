/*
 * permutation.h - the PERM chunk: the input order of the decoder's vertices
 * (docs/FORMAT.md, "PERM").
 *
 * Each input index is coded as its rank among the indices not used yet,
 * as a difference from the rank of the previous index + 1: an order that
 * runs on (x = previous + 1, or the next unused one) costs one decision,
 * and the ranks shrink as the permutation fills in. Three integer models,
 * chosen by the previous difference (0, within 3, larger): orders run on in
 * stretches.
 */
#ifndef DMC_PERMUTATION_H
#define DMC_PERMUTATION_H

#include "buffer.h"

/* Appends the range-coded permutation new_to_old[0 .. V) (the input index
 * of each decoder-order vertex; must be a permutation of 0 .. V-1) to out.
 * Errors: DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_permutation_encode(const dmc_alloc *alloc, const uint32_t *new_to_old, uint32_t V,
                                  dmc_buf *out, dmc_error *err);

/* Decodes V input indices from data into original_index[V]. A stream that
 * does not give a permutation of 0 .. V-1 is DMC_ERROR_FORMAT; the caller
 * has checked V against size (FORMAT.md, "Limits"). */
dmc_status dmc_permutation_decode(const dmc_alloc *alloc, const uint8_t *data, size_t size, uint32_t V,
                                  uint32_t *original_index, dmc_error *err);

#endif
