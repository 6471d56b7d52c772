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

/* positions: frame-major floats of the whole animation; the segment is
 * frames [first, first + frames). new_to_old maps coder order to input
 * order (may be NULL). basis_count is clamped to min(3F, V). */
dmc_status dmc_pca_compute(const dmc_alloc *alloc, const float *positions, uint32_t vertex_count,
                           uint32_t first, uint32_t frames, const uint32_t *new_to_old,
                           uint32_t basis_count, dmc_pca *out, double **centred_out,
                           dmc_error *err);

void dmc_pca_free(const dmc_alloc *alloc, dmc_pca *pca);

/* features (V x B, row-major) = least-squares coordinates of the centred
 * trajectories (V x 3F, column-major as returned by dmc_pca_compute) in the
 * given (dequantised) basis (3F x B, column-major). */
dmc_status dmc_pca_project(const dmc_alloc *alloc, const double *centred, uint32_t vertex_count,
                           uint32_t frames, const double *basis, uint32_t basis_count,
                           double *features, dmc_error *err);

#endif
