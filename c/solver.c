/*
 * solver.c - CHOLMOD wrapper (see solver.h).
 */
#include "solver.h"

#include <suitesparse/cholmod.h>

struct dmc_solver {
    const dmc_alloc *alloc;
    const dmc_laplacian *lap;
    cholmod_common common;
    cholmod_factor *factor;
    uint32_t n;
};

dmc_status dmc_solver_create(const dmc_alloc *alloc, const dmc_laplacian *lap, dmc_solver **out,
                             dmc_error *err)
{
    uint32_t *colptr = NULL, *rowind = NULL, n = lap->vertex_count, i;
    double *values = NULL;
    cholmod_sparse *A = NULL;
    dmc_solver *s;
    dmc_status st;

    *out = NULL;
    s = dmc_alloc_zeroed(alloc, 1, sizeof *s);
    if (!s)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the solver");
    s->alloc = alloc;
    s->lap = lap;
    s->n = n;
    cholmod_start(&s->common);
    s->common.print = 0;
    st = dmc_laplacian_normal_matrix(alloc, lap, &colptr, &rowind, &values, err);
    if (st != DMC_OK)
        goto fail;
    if (colptr[n] > (uint32_t)INT32_MAX) {
        st = dmc_fail(err, DMC_ERROR_TOO_LARGE, "normal matrix too large for CHOLMOD's int indices");
        goto fail;
    }
    /* stype -1: the lower triangle is stored */
    A = cholmod_allocate_sparse(n, n, colptr[n], 1, 1, -1, CHOLMOD_REAL, &s->common);
    if (!A) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "CHOLMOD could not allocate the normal matrix");
        goto fail;
    }
    for (i = 0; i <= n; i++)
        ((int *)A->p)[i] = (int)colptr[i];
    for (i = 0; i < colptr[n]; i++) {
        ((int *)A->i)[i] = (int)rowind[i];
        ((double *)A->x)[i] = values[i];
    }
    s->factor = cholmod_analyze(A, &s->common);
    if (!s->factor || !cholmod_factorize(A, s->factor, &s->common) ||
        s->common.status != CHOLMOD_OK) {
        st = dmc_fail(err, DMC_ERROR_BAD_DATA, "CHOLMOD could not factor the normal matrix (status %d)",
                      s->common.status);
        goto fail;
    }
    cholmod_free_sparse(&A, &s->common);
    dmc_free(alloc, colptr);
    dmc_free(alloc, rowind);
    dmc_free(alloc, values);
    *out = s;
    return DMC_OK;
fail:
    cholmod_free_sparse(&A, &s->common);
    dmc_free(alloc, colptr);
    dmc_free(alloc, rowind);
    dmc_free(alloc, values);
    dmc_solver_destroy(s);
    return st;
}

dmc_status dmc_solver_reconstruct(dmc_solver *s, const double *y, uint32_t cols, double *x,
                                  dmc_error *err)
{
    uint32_t n = s->n, i, j;
    cholmod_dense *B, *X;
    double *rhs = dmc_alloc_array(s->alloc, (size_t)n * cols + 1, sizeof *rhs);
    if (!rhs)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the solve");
    dmc_laplacian_apply_transpose(s->lap, y, cols, rhs);
    B = cholmod_allocate_dense(n, cols, n, CHOLMOD_REAL, &s->common);
    if (!B) {
        dmc_free(s->alloc, rhs);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "CHOLMOD could not allocate %u right-hand sides", cols);
    }
    for (i = 0; i < n; i++)
        for (j = 0; j < cols; j++)
            ((double *)B->x)[i + (size_t)j * n] = rhs[(size_t)i * cols + j];
    dmc_free(s->alloc, rhs);
    X = cholmod_solve(CHOLMOD_A, s->factor, B, &s->common);
    cholmod_free_dense(&B, &s->common);
    if (!X)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "CHOLMOD solve failed");
    for (i = 0; i < n; i++)
        for (j = 0; j < cols; j++)
            x[(size_t)i * cols + j] = ((double *)X->x)[i + (size_t)j * n];
    cholmod_free_dense(&X, &s->common);
    return DMC_OK;
}

void dmc_solver_destroy(dmc_solver *s)
{
    if (!s)
        return;
    if (s->factor)
        cholmod_free_factor(&s->factor, &s->common);
    cholmod_finish(&s->common);
    dmc_free(s->alloc, s);
}
