/*
 * encoder.h - the encoder's internals that the optimiser (rdopt.c) uses.
 *
 * An evaluator makes one "compressor invocation" cheap: everything that k,
 * QB and B do not change is done once (connectivity, the anchor placement,
 * each segment's PCA up to the largest B, the factored normal matrix), and
 * each run codes the segments in memory, counts the bytes the file would
 * have, and rebuilds the positions the decoder would output with the
 * decoder's own functions (its Cholesky, reconstruct.h): a decode's bits,
 * without a file or a decode.
 */
#ifndef DMC_ENCODER_H
#define DMC_ENCODER_H

#include "internal.h"

typedef struct dmc_encoder_evaluator dmc_encoder_evaluator;

/* params: everything but k, QB and B is fixed for the evaluator's life
 * (keep_order only adds its PERM chunk's fixed bytes); the anchors are placed
 * once, with params' own k, QB and B. max_basis: the largest B a run may
 * ask for (larger requests are clamped to it). allocator: all of the
 * evaluator's memory (NULL: malloc/free). Not
 * thread-safe. */
dmc_status dmc_encoder_evaluator_create(const dmc_animation *anim, const dmc_encoder_params *params,
                                        uint32_t max_basis, const dmc_allocator *allocator,
                                        dmc_encoder_evaluator **out, dmc_error *err);
/* bytes: the size dmc_encode would give with these k, QB and B and the
 * evaluator's anchor seed (with anchor_trials 1). positions (may be NULL):
 * F x V x 3 floats in input vertex order, what the decoder would output.
 * hold_geometry: with automatic geometry columns, code every segment with
 * the columns and the prior it took in the last run without hold_geometry
 * (fewer columns if B is now too small for them), without trying every
 * candidate and without the guard against a drifting geometric stage
 * (which the choosing run passed): a held Laplacian run codes the
 * features once instead of four times. The bytes are then those of
 * dmc_encode with those columns and prior fixed, unless the guard would
 * have tripped. Without a previous run, or with fixed columns, it has no
 * effect. */
dmc_status dmc_encoder_evaluator_run(dmc_encoder_evaluator *ev, double k, double qb, uint32_t basis_count,
                                     int hold_geometry, uint64_t *bytes, float *positions, dmc_error *err);
/* The bytes of the last run's file that the PART chunks' framing takes
 * (25 a PART: framing, fields and the coded stream's end): the optimiser
 * searches on the rate without them, which the chunk count would otherwise
 * make a step function of B. */
uint64_t dmc_encoder_evaluator_part_framing(const dmc_encoder_evaluator *ev);
/* The anchor seed the evaluator placed its anchors with: encode with it and
 * anchor_trials = 1 to get the evaluated file. */
uint64_t dmc_encoder_evaluator_seed(const dmc_encoder_evaluator *ev);
void dmc_encoder_evaluator_destroy(dmc_encoder_evaluator *ev);

#endif
