/*
 * pca.c - trajectory PCA with LAPACK (see pca.h).
 *
 * The centred trajectory matrix A is V x 3F. Its principal directions are
 * the eigenvectors of A^T A (3F x 3F); when V < 3F the smaller Gram matrix
 * A A^T (V x V) is decomposed instead and its eigenvectors mapped back
 * through A^T. The Gram matrix is formed with BLAS dsyrk and the leading
 * eigenpairs found with LAPACK dsyevr.
 */
#include "pca.h"

#include <math.h>

/* Fortran BLAS/LAPACK, with the hidden string lengths gfortran passes. */
extern void dsyrk_(const char *uplo, const char *trans, const int *n, const int *k,
                   const double *alpha, const double *a, const int *lda, const double *beta,
                   double *c, const int *ldc, size_t, size_t);
extern void dsyevr_(const char *jobz, const char *range, const char *uplo, const int *n, double *a,
                    const int *lda, const double *vl, const double *vu, const int *il,
                    const int *iu, const double *abstol, int *m, double *w, double *z,
                    const int *ldz, int *isuppz, double *work, const int *lwork, int *iwork,
                    const int *liwork, int *info, size_t, size_t, size_t);
extern void dgemm_(const char *ta, const char *tb, const int *m, const int *n, const int *k,
                   const double *alpha, const double *a, const int *lda, const double *b,
                   const int *ldb, const double *beta, double *c, const int *ldc, size_t, size_t);
extern void dposv_(const char *uplo, const int *n, const int *nrhs, double *a, const int *lda,
                   double *b, const int *ldb, int *info, size_t);

void dmc_pca_free(const dmc_alloc *alloc, dmc_pca *pca)
{
    dmc_free(alloc, pca->mean);
    dmc_free(alloc, pca->basis);
    dmc_free(alloc, pca->eigenvalues);
    memset(pca, 0, sizeof *pca);
}

/* Leading `want` eigenpairs of the n x n symmetric matrix g (lower, column-
 * major; destroyed), descending, into vals[want] and vecs (n x want). */
static dmc_status leading_eigenpairs(const dmc_alloc *alloc, double *g, int n, int want,
                                     double *vals, double *vecs, dmc_error *err)
{
    int il = n - want + 1, iu = n, m = 0, info = 0, lwork = -1, liwork = -1, iwq = 0, j;
    double vl = 0, vu = 0, abstol = 0, wq = 0;
    double *w = dmc_alloc_array(alloc, (size_t)n, sizeof *w);
    double *z = dmc_alloc_array(alloc, (size_t)n * want, sizeof *z);
    int *isuppz = dmc_alloc_array(alloc, 2 * (size_t)want, sizeof *isuppz);
    double *work = NULL;
    int *iwork = NULL;
    dmc_status st = DMC_OK;

    if (!w || !z || !isuppz) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the PCA");
        goto done;
    }
    dsyevr_("V", "I", "L", &n, g, &n, &vl, &vu, &il, &iu, &abstol, &m, w, z, &n, isuppz, &wq,
            &lwork, &iwq, &liwork, &info, 1, 1, 1);
    lwork = (int)wq + 1;
    liwork = iwq + 1;
    work = dmc_alloc_array(alloc, (size_t)lwork, sizeof *work);
    iwork = dmc_alloc_array(alloc, (size_t)liwork, sizeof *iwork);
    if (!work || !iwork) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the PCA");
        goto done;
    }
    dsyevr_("V", "I", "L", &n, g, &n, &vl, &vu, &il, &iu, &abstol, &m, w, z, &n, isuppz, work,
            &lwork, iwork, &liwork, &info, 1, 1, 1);
    if (info != 0 || m != want) {
        st = dmc_fail(err, DMC_ERROR_BAD_DATA, "the eigen-decomposition failed (LAPACK dsyevr info %d)", info);
        goto done;
    }
    for (j = 0; j < want; j++) { /* ascending -> descending */
        vals[j] = w[want - 1 - j];
        memcpy(vecs + (size_t)j * n, z + (size_t)(want - 1 - j) * n, (size_t)n * sizeof(double));
    }
done:
    dmc_free(alloc, w);
    dmc_free(alloc, z);
    dmc_free(alloc, isuppz);
    dmc_free(alloc, work);
    dmc_free(alloc, iwork);
    return st;
}

/* Fixes each eigenvector's sign (largest-magnitude entry positive) so the
 * output does not depend on the LAPACK build's choices. */
static void normalise_signs(double *vecs, size_t n, uint32_t count)
{
    uint32_t j;
    size_t i;
    for (j = 0; j < count; j++) {
        double *v = vecs + j * n, big = 0.0;
        for (i = 0; i < n; i++)
            if (fabs(v[i]) > fabs(big))
                big = v[i];
        if (big < 0)
            for (i = 0; i < n; i++)
                v[i] = -v[i];
    }
}

dmc_status dmc_pca_compute(const dmc_alloc *alloc, const float *positions, uint32_t V,
                           uint32_t first, uint32_t F, const uint32_t *new_to_old,
                           uint32_t B, dmc_pca *pca, double **centred_out, dmc_error *err)
{
    const int n3 = (int)(3 * F), nv = (int)V;
    double *A = NULL, *g = NULL;
    uint32_t f, v, a, j;
    dmc_status st = DMC_OK;
    const double one = 1.0, zero = 0.0;

    memset(pca, 0, sizeof *pca);
    if (B > 3 * F)
        B = 3 * F;
    if (B > V)
        B = V;
    pca->vertex_count = V;
    pca->frame_count = F;
    pca->basis_count = B;
    pca->mean = dmc_alloc_zeroed(alloc, (size_t)n3, sizeof(double));
    pca->basis = dmc_alloc_array(alloc, (size_t)n3 * (B ? B : 1), sizeof(double));
    pca->eigenvalues = dmc_alloc_array(alloc, B ? B : 1, sizeof(double));
    A = dmc_alloc_array(alloc, (size_t)V * n3, sizeof(double));
    if (!pca->mean || !pca->basis || !pca->eigenvalues || !A) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the PCA of %u x %u", V, F);
        goto done;
    }
    /* A[v + V * (a F + f)] = position - mean, column-major V x 3F */
    for (f = 0; f < F; f++) {
        const float *frame = positions + (size_t)(first + f) * V * 3;
        for (v = 0; v < V; v++) {
            uint32_t src = new_to_old ? new_to_old[v] : v;
            for (a = 0; a < 3; a++)
                A[v + (size_t)V * (a * F + f)] = frame[3 * (size_t)src + a];
        }
    }
    for (j = 0; j < (uint32_t)n3; j++) {
        double s = 0.0, mean;
        double *col = A + (size_t)V * j;
        for (v = 0; v < V; v++)
            s += col[v];
        mean = s / V;
        pca->mean[j] = mean;
        for (v = 0; v < V; v++)
            col[v] -= mean;
    }
    if (B == 0)
        goto done;
    if (V >= 3 * F) {
        g = dmc_alloc_array(alloc, (size_t)n3 * n3, sizeof *g);
        if (!g) {
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the Gram matrix");
            goto done;
        }
        dsyrk_("L", "T", &n3, &nv, &one, A, &nv, &zero, g, &n3, 1, 1);
        st = leading_eigenpairs(alloc, g, n3, (int)B, pca->eigenvalues, pca->basis, err);
    } else {
        /* A A^T (V x V), eigenvectors u_j; basis_j = A^T u_j / |A^T u_j| */
        double *u = dmc_alloc_array(alloc, (size_t)V * B, sizeof *u);
        g = dmc_alloc_array(alloc, (size_t)V * V, sizeof *g);
        if (!g || !u) {
            dmc_free(alloc, u);
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the Gram matrix");
            goto done;
        }
        dsyrk_("L", "N", &nv, &n3, &one, A, &nv, &zero, g, &nv, 1, 1);
        st = leading_eigenpairs(alloc, g, nv, (int)B, pca->eigenvalues, u, err);
        if (st == DMC_OK) {
            int bb = (int)B;
            dgemm_("T", "N", &n3, &bb, &nv, &one, A, &nv, u, &nv, &zero, pca->basis, &n3, 1, 1);
            for (j = 0; j < B; j++) {
                double *col = pca->basis + (size_t)j * n3, s = 0.0;
                int i;
                for (i = 0; i < n3; i++)
                    s += col[i] * col[i];
                s = sqrt(s);
                if (s > 0)
                    for (i = 0; i < n3; i++)
                        col[i] /= s;
            }
        }
        dmc_free(alloc, u);
    }
    if (st == DMC_OK) {
        /* directions without variance carry nothing (and would make the
         * quantised basis singular): keep those with eigenvalue above
         * rounding level only */
        double top = pca->eigenvalues[0];
        while (B > 0 && !(pca->eigenvalues[B - 1] > 1e-14 * top && pca->eigenvalues[B - 1] > 0.0))
            B--;
        pca->basis_count = B;
        normalise_signs(pca->basis, (size_t)n3, B);
    }
done:
    dmc_free(alloc, g);
    if (st != DMC_OK) {
        dmc_free(alloc, A);
        dmc_pca_free(alloc, pca);
        *centred_out = NULL;
        return st;
    }
    *centred_out = A;
    return DMC_OK;
}

dmc_status dmc_pca_project(const dmc_alloc *alloc, const double *A, uint32_t V, uint32_t F,
                           const double *E, uint32_t B, double *features, dmc_error *err)
{
    /* C = A E (E^T E)^-1: with E^T E = G, solve G C^T = (A E)^T. */
    int n3 = (int)(3 * F), nv = (int)V, bb = (int)B, info = 0;
    const double one = 1.0, zero = 0.0;
    double *AE = dmc_alloc_array(alloc, (size_t)V * B + 1, sizeof *AE);
    double *G = dmc_alloc_array(alloc, (size_t)B * B + 1, sizeof *G);
    uint32_t v, j;
    if (!AE || !G) {
        dmc_free(alloc, AE);
        dmc_free(alloc, G);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the features");
    }
    if (B == 0) {
        dmc_free(alloc, AE);
        dmc_free(alloc, G);
        return DMC_OK;
    }
    /* AE^T: B x V column-major = (A E)^T; compute AE (V x B col-major) */
    dgemm_("N", "N", &nv, &bb, &n3, &one, A, &nv, E, &n3, &zero, AE, &nv, 1, 1);
    dgemm_("T", "N", &bb, &bb, &n3, &one, E, &n3, E, &n3, &zero, G, &bb, 1, 1);
    /* Solve G X = AE^T, X (B x V) col-major = features row-major V x B */
    for (v = 0; v < V; v++)
        for (j = 0; j < B; j++)
            features[(size_t)v * B + j] = AE[v + (size_t)V * j];
    dposv_("L", &bb, &nv, G, &bb, features, &bb, &info, 1);
    dmc_free(alloc, AE);
    dmc_free(alloc, G);
    if (info != 0)
        return dmc_fail(err, DMC_ERROR_BAD_DATA,
                        "the quantised basis is singular (LAPACK dposv info %d): use a larger --qb", info);
    return DMC_OK;
}
