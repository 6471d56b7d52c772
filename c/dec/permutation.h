/*
 * permutation.h - the PERM chunk: the input order of the decoder's vertices
 * (docs/FORMAT.md, "PERM").
 *
 * A scheme byte, then one range-coded stream. Scheme 0 codes each input
 * index as its rank among the indices not used yet, as a difference from
 * the rank of the previous index + 1: an order that runs on costs one
 * decision, and the ranks shrink as the permutation fills in; three
 * integer models, chosen by the previous difference (0, within 3, larger).
 * Scheme 1 first tries up to DMC_PERM_CANDIDATES guesses, each one
 * adaptive flag: the previous index + 1, then from the vertex's CONN
 * parallelogram (a, b, c) the input indices A + B - C, A + 1, B + 1,
 * A - 1, B - 1, 2A - C and 2B - C (an input that numbers its vertices
 * along rows or strips of the mesh continues them), and falls back to
 * scheme 0's difference when none hits. The encoder writes the smaller.
 * One walk (dmc_permutation_walk) serves both directions.
 */
#ifndef DMC_PERMUTATION_H
#define DMC_PERMUTATION_H

#include "buffer.h"
#include "rangecoder.h"

#define DMC_PERM_CANDIDATES 8

/* Appends the PERM payload of new_to_old[0 .. V) (the input index of each
 * decoder-order vertex; a permutation of 0 .. V-1): the scheme that codes
 * it smaller (scheme 1 needs predictors, the 3 V parallelogram vertices of
 * CONN, c/dec/connectivity.h; NULL: scheme 0). Errors:
 * DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_permutation_encode(const dmc_alloc *alloc, const uint32_t *new_to_old, const uint32_t *predictors,
                                  uint32_t V, dmc_buf *out, dmc_error *err);

/* Decodes V input indices from a PERM payload into original_index[V]
 * (predictors: as the encoder's, NULL when CONN gave none). A payload that
 * does not give a permutation of 0 .. V-1, an unknown scheme or scheme 1
 * without predictors is DMC_ERROR_FORMAT; the caller has checked V against
 * size (FORMAT.md, "Limits"). */
dmc_status dmc_permutation_decode(const dmc_alloc *alloc, const uint8_t *data, size_t size, uint32_t V,
                                  const uint32_t *predictors, uint32_t *original_index, dmc_error *err);

/* One direction of the coder: encode when enc is non-NULL (order[] read),
 * else decode (order[] written). Scheme 0 or 1 (with predictors). Returns
 * DMC_OK, DMC_ERROR_FORMAT (decoding: not a permutation) or
 * DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_permutation_walk(const dmc_alloc *alloc, dmc_rc_encoder *enc, dmc_rc_decoder *dec, uint32_t scheme,
                                const uint32_t *predictors, uint32_t V, uint32_t *order, dmc_error *err);

#endif
