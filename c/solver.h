/*
 * solver.h - the encoder's sparse solver: CHOLMOD (SuiteSparse), for the
 * repeated Laplacian normal-matrix solves of anchor placement and, later,
 * the rate-distortion search. The decoder never uses it (it has its own
 * portable Cholesky, cholesky.h), so the files it writes do not depend on
 * CHOLMOD's rounding.
 */
#ifndef DMC_SOLVER_H
#define DMC_SOLVER_H

#include "laplacian.h"

typedef struct dmc_solver dmc_solver;

/* Factors L~^T L~ of the Laplacian. */
dmc_status dmc_solver_create(const dmc_alloc *alloc, const dmc_laplacian *lap, dmc_solver **out,
                             dmc_error *err);
/* x (V x cols, row-major) = (L~^T L~)^-1 L~^T y, y (V + N) x cols row-major. */
dmc_status dmc_solver_reconstruct(dmc_solver *s, const double *y, uint32_t cols, double *x,
                                  dmc_error *err);
void dmc_solver_destroy(dmc_solver *s);

#endif
