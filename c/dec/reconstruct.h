/*
 * reconstruct.h - what a segment's coded values become: the features of a
 * Coddyc segment, and the positions of a frame from the mean, the basis and
 * the features. The decoder and the encoder's evaluator both call these, so
 * the positions the optimiser measures are the decoder's bits by
 * construction (the Laplacian solves share dmc_laplacian_solve_columns,
 * dmc_stage_frame and dmc_geometric_weights the same way).
 */
#ifndef DMC_RECONSTRUCT_H
#define DMC_RECONSTRUCT_H

#include "internal.h"

/* Mode 1: each vertex's features are its parallelogram's prediction (from
 * vertices before it) plus its residual q (V x B, row-major) times its
 * row's step (steps, V entries); features get column j at j * V (floats),
 * rec (V x B doubles, the caller's scratch) the running reconstruction. */
void dmc_coddyc_features(const uint32_t *predictors, const int32_t *q, const double *steps, uint32_t V,
                         uint32_t B, double *rec, float *features);

/* Frame t of a segment of F frames from its first B basis vectors:
 * out[3 map[i] + a] (map NULL: out[3 i + a]) = mean[a F + t] + sum over
 * ascending j < B of features[j V + i] * basis[(a F + t) stride + j], in
 * float, the order docs/FORMAT.md specifies. */
void dmc_segment_frame(const float *mean, const float *basis, const float *features, uint32_t V, uint32_t F,
                       uint32_t B, uint32_t stride, uint32_t t, const uint32_t *map, float *out);

#endif
