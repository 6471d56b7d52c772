/*
 * feature_coding.h - coding of the quantised Laplacian feature matrix:
 * models per basis vector for the V differential rows and shared models for
 * the N anchor rows (paper figure 4), each split in four by the magnitude
 * of already-coded neighbouring values (docs/FORMAT.md).
 */
#ifndef DMC_FEATURE_CODING_H
#define DMC_FEATURE_CODING_H

#include "rangecoder.h"

/* q: (V + N) x B integers, row-major. */
dmc_status dmc_features_encode(const dmc_alloc *alloc, dmc_rc_encoder *rc, const int32_t *q,
                               uint32_t vertex_count, uint32_t anchor_count, uint32_t basis_count);
/* Errors through rc->error. */
void dmc_features_decode(const dmc_alloc *alloc, dmc_rc_decoder *rc, int32_t *q,
                         uint32_t vertex_count, uint32_t anchor_count, uint32_t basis_count);

#endif
