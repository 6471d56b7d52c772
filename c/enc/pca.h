/*
 * pca.h - trajectory-space PCA of one segment (encoder only; LAPACK).
 */
#ifndef DMC_PCA_H
#define DMC_PCA_H

#include "internal.h"

/* The segment's trajectories: vertex v's trajectory is the 3F vector
 * (x over the F frames, then y, then z). The PCA finds the mean trajectory
 * and the `basis_count` leading eigenvectors of the centred trajectories'
 * covariance. */
typedef struct dmc_pca {
    uint32_t vertex_count, frame_count, basis_count;
    double *mean;   /* 3F */
    double *basis;  /* 3F x B, column j = eigenvector j (descending), column-major */
    double *eigenvalues; /* B, descending */
} dmc_pca;

/* The segment's trajectories as PCA input: positions are frame-major
 * floats of the whole animation, the segment is frames [first, first +
 * frames), new_to_old maps coder order to input order (may be NULL). */
typedef struct dmc_pca_input {
    const float *positions;
    uint32_t vertex_count, first, frames;
    const uint32_t *new_to_old;
    uint32_t gram_block; /* vertices a block of the Gram matrix's sum; 0: automatic (below) */
} dmc_pca_input;

/* basis_count is clamped to min(3F, V). The centred trajectory matrix
 * (V x 3F doubles, 24 bytes per vertex and frame) lives only during the
 * call: dmc_pca_project rebuilds it from the floats and the mean, block by
 * block, with the same doubles. Where it would take more than
 * DMC_PCA_WHOLE_BYTES (and V >= 3F), the Gram matrix is summed over blocks
 * of DMC_PCA_GRAM_BLOCK vertices instead, one block of centred doubles at
 * a time (other sums: other bits than one dsyrk, still deterministic). */
#define DMC_PCA_WHOLE_BYTES ((uint64_t)1 << 30)
#define DMC_PCA_GRAM_BLOCK 65536u
dmc_status dmc_pca_compute(const dmc_alloc *alloc, const dmc_pca_input *in, uint32_t basis_count, dmc_pca *out,
                           dmc_error *err);

void dmc_pca_free(const dmc_alloc *alloc, dmc_pca *pca);

/* features (V x B, row-major) = least-squares coordinates of the centred
 * trajectories (the input less pca->mean) in the given (dequantised) basis
 * (3F x B, column-major). The trajectories are centred in blocks of
 * DMC_PCA_BLOCK vertices, each projected on its own (up to `threads`
 * threads, the caller's included; the same bits for any count: a block's
 * rows are the same products over the same 3F terms). */
#define DMC_PCA_BLOCK 1024u
dmc_status dmc_pca_project(const dmc_alloc *alloc, const dmc_pca_input *in, const dmc_pca *pca,
                           const double *basis, uint32_t basis_count, uint32_t threads, double *features,
                           dmc_error *err);

/* The encoder's threads (pca.c): runs task(ctx, i, worker) once for every
 * i < count on up to `threads` threads (the caller's is worker 0, the
 * others 1 .. threads - 1; which worker runs which i varies from run to
 * run, so a task must write only outputs of its own i, and per-worker
 * scratch only as scratch). Returns when every task has run. With
 * DMC_NO_THREADS, or a thread that does not start, the caller runs them. */
typedef void (*dmc_enc_task)(void *ctx, uint32_t i, uint32_t worker);
#define DMC_ENC_MAX_THREADS 64u
void dmc_enc_parallel(uint32_t threads, uint32_t count, dmc_enc_task task, void *ctx);

#endif
