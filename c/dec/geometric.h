/*
 * geometric.h - Laplacian weights with linear precision, from a frame the
 * decoder has already rebuilt (docs/FORMAT.md, "Geometric weights"): the
 * second stage of a Laplacian segment codes its later basis vectors with
 * them.
 */
#ifndef DMC_GEOMETRIC_H
#define DMC_GEOMETRIC_H

#include "laplacian.h"

/* Weights for every entry of lap's neighbour lists (offsets[V] doubles,
 * from alloc, into *out): row i's reproduce i's position (positions: V x 3
 * floats, coder order) from its neighbours' in the tangent plane of the
 * area-weighted normal and sum to 1 (the closest such to a prior of
 * 1 / edge length^(prior / 4), prior 0..7), blended with Tutte's 1/deg by blend / 16 (at
 * least 4 / 16 in a component with a single anchor); rows with fewer than
 * three neighbours, a neighbour on top of the vertex, a degenerate frame
 * or a weight outside [-0.25, 1.25] keep Tutte's. tris: T triangles in coder
 * numbering. */
dmc_status dmc_geometric_weights(const dmc_alloc *alloc, const dmc_laplacian *lap, const uint32_t *tris,
                                 uint32_t T, const float *positions, uint32_t blend, uint32_t prior,
                                 double **out, dmc_error *err);

/* The segment's first frame as the decoder's positions would give it from
 * the first C basis vectors alone, in float, mean first then ascending j:
 * mean[a F], basis[(a F) B + j] (the decoder's layouts), features[j V + v];
 * frame: V x 3. */
void dmc_stage_frame(const float *mean, const float *basis, const float *features, uint32_t V, uint32_t F,
                     uint32_t B, uint32_t C, float *frame);

#endif
