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
#include <string.h>
#ifndef DMC_NO_THREADS
#include <pthread.h>
#endif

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

/* Vertices a block of the Gram matrix's sum (V >= 3F): V for one dsyrk. */
static uint32_t gram_block(const dmc_pca_input *in)
{
    uint32_t V = in->vertex_count;
    if (in->gram_block)
        return in->gram_block < V ? in->gram_block : V;
    return (uint64_t)V * 3 * in->frames * sizeof(double) <= DMC_PCA_WHOLE_BYTES ? V : DMC_PCA_GRAM_BLOCK;
}

/* Centred trajectories of vertices [v0, v0 + n) into A (n x 3F, column
 * major): the whole matrix's doubles, with mean from column_means. */
static void centred_block(const dmc_pca_input *in, const double *mean, uint32_t v0, uint32_t n, double *A)
{
    uint32_t F = in->frames, V = in->vertex_count, f, v, a;
    for (f = 0; f < F; f++) {
        const float *frame = in->positions + (size_t)(in->first + f) * V * 3;
        for (v = 0; v < n; v++) {
            uint32_t src = in->new_to_old ? in->new_to_old[v0 + v] : v0 + v;
            for (a = 0; a < 3; a++)
                A[v + (size_t)n * (a * F + f)] = (double)frame[3 * (size_t)src + a] - mean[a * F + f];
        }
    }
}

/* Each column's mean, summed in vertex order as over the whole matrix. */
static void column_means(const dmc_pca_input *in, double *mean)
{
    uint32_t F = in->frames, V = in->vertex_count, f, v, a;
    for (f = 0; f < F; f++) {
        const float *frame = in->positions + (size_t)(in->first + f) * V * 3;
        for (a = 0; a < 3; a++) {
            double s = 0.0;
            for (v = 0; v < V; v++)
                s += frame[3 * (size_t)(in->new_to_old ? in->new_to_old[v] : v) + a];
            mean[a * F + f] = s / V;
        }
    }
}

/* g (3F x 3F, lower) = A^T A summed over blocks of `block` vertices (one
 * dsyrk of the whole A with block V). */
static dmc_status blocked_gram(const dmc_alloc *alloc, const dmc_pca_input *in, const double *mean, uint32_t block,
                               double *g, dmc_error *err)
{
    const int n3 = (int)(3 * in->frames);
    const double one = 1.0, zero = 0.0;
    double *A = dmc_alloc_array(alloc, (size_t)block * n3, sizeof *A);
    uint32_t v0;
    if (!A)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the PCA's blocks of %u vertices", block);
    for (v0 = 0; v0 < in->vertex_count; v0 += block) {
        int nb = (int)(in->vertex_count - v0 < block ? in->vertex_count - v0 : block);
        centred_block(in, mean, v0, (uint32_t)nb, A);
        dsyrk_("L", "T", &n3, &nb, &one, A, &nb, v0 ? &one : &zero, g, &n3, 1, 1);
    }
    dmc_free(alloc, A);
    return DMC_OK;
}

dmc_status dmc_pca_compute(const dmc_alloc *alloc, const dmc_pca_input *in, uint32_t B, dmc_pca *pca,
                           dmc_error *err)
{
    const uint32_t V = in->vertex_count, F = in->frames;
    const int n3 = (int)(3 * F), nv = (int)V;
    double *A = NULL, *g = NULL;
    uint32_t j;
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
    if (!pca->mean || !pca->basis || !pca->eigenvalues) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the PCA of %u x %u", V, F);
        goto done;
    }
    column_means(in, pca->mean);
    if (B == 0)
        goto done;
    if (V >= 3 * F) {
        /* A^T A (3F x 3F), in one dsyrk or, big, over blocks of vertices */
        g = dmc_alloc_array(alloc, (size_t)n3 * n3, sizeof *g);
        if (!g) {
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the Gram matrix");
            goto done;
        }
        st = blocked_gram(alloc, in, pca->mean, gram_block(in), g, err);
        if (st == DMC_OK)
            st = leading_eigenpairs(alloc, g, n3, (int)B, pca->eigenvalues, pca->basis, err);
    } else {
        /* A A^T (V x V), eigenvectors u_j; basis_j = A^T u_j / |A^T u_j| */
        double *u = dmc_alloc_array(alloc, (size_t)V * B, sizeof *u);
        A = dmc_alloc_array(alloc, (size_t)V * n3, sizeof *A);
        g = dmc_alloc_array(alloc, (size_t)V * V, sizeof *g);
        if (!g || !u || !A) {
            dmc_free(alloc, u);
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the Gram matrix");
            goto done;
        }
        centred_block(in, pca->mean, 0, V, A);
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
    dmc_free(alloc, A);
    if (st != DMC_OK)
        dmc_pca_free(alloc, pca);
    return st;
}

/* dmc_pca_project's work: block i's rows of A E, A rebuilt by
 * centred_block as dmc_pca_compute built it. */
typedef struct project_job {
    const dmc_pca_input *in;
    const double *mean, *E;
    int n3, nv, bb;
    double *AE;
    double *scratch[DMC_ENC_MAX_THREADS]; /* DMC_PCA_BLOCK x 3F, one a worker */
} project_job;

static void project_block(void *ctx, uint32_t i, uint32_t worker)
{
    const project_job *job = ctx;
    const dmc_pca_input *in = job->in;
    const uint32_t V = in->vertex_count, v0 = i * DMC_PCA_BLOCK;
    const uint32_t R = V - v0 < DMC_PCA_BLOCK ? V - v0 : DMC_PCA_BLOCK;
    const double one = 1.0, zero = 0.0;
    double *A = job->scratch[worker];
    int rows = (int)R;
    centred_block(in, job->mean, v0, R, A);
    dgemm_("N", "N", &rows, &job->bb, &job->n3, &one, A, &rows, job->E, &job->n3, &zero, job->AE + v0, &job->nv, 1,
           1);
}

dmc_status dmc_pca_project(const dmc_alloc *alloc, const dmc_pca_input *in, const dmc_pca *pca, const double *E,
                           uint32_t B, uint32_t threads, double *features, dmc_error *err)
{
    /* C = A E (E^T E)^-1: with E^T E = G, solve G C^T = (A E)^T. */
    const uint32_t V = in->vertex_count, F = in->frames, blocks = (V + DMC_PCA_BLOCK - 1) / DMC_PCA_BLOCK;
    int n3 = (int)(3 * F), nv = (int)V, bb = (int)B, info = 0;
    const double one = 1.0, zero = 0.0;
    double *AE, *G;
    project_job job;
    uint32_t v, j, t;
    dmc_status st = DMC_OK;
    if (B == 0)
        return DMC_OK;
    if (threads < 1)
        threads = 1;
    if (threads > blocks)
        threads = blocks;
    if (threads > DMC_ENC_MAX_THREADS)
        threads = DMC_ENC_MAX_THREADS;
    memset(&job, 0, sizeof job);
    AE = dmc_alloc_array(alloc, (size_t)V * B + 1, sizeof *AE);
    G = dmc_alloc_array(alloc, (size_t)B * B + 1, sizeof *G);
    for (t = 0; t < threads; t++)
        job.scratch[t] = dmc_alloc_array(alloc, (size_t)DMC_PCA_BLOCK * n3 + 1, sizeof(double));
    for (t = 0; t < threads; t++)
        if (!job.scratch[t])
            st = DMC_ERROR_OUT_OF_MEMORY;
    if (!AE || !G || st != DMC_OK) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the features");
        goto done;
    }
    job.in = in;
    job.mean = pca->mean;
    job.E = E;
    job.n3 = n3;
    job.nv = nv;
    job.bb = bb;
    job.AE = AE;
    /* AE (V x B col-major) = A E, a block of rows at a time */
    dmc_enc_parallel(threads, blocks, project_block, &job);
    dgemm_("T", "N", &bb, &bb, &n3, &one, E, &n3, E, &n3, &zero, G, &bb, 1, 1);
    /* Solve G X = AE^T, X (B x V) col-major = features row-major V x B */
    for (v = 0; v < V; v++)
        for (j = 0; j < B; j++)
            features[(size_t)v * B + j] = AE[v + (size_t)V * j];
    dposv_("L", &bb, &nv, G, &bb, features, &bb, &info, 1);
    if (info != 0)
        st = dmc_fail(err, DMC_ERROR_BAD_DATA,
                      "the quantised basis is singular (LAPACK dposv info %d): use a larger --qb", info);
done:
    for (t = 0; t < threads; t++)
        dmc_free(alloc, job.scratch[t]);
    dmc_free(alloc, AE);
    dmc_free(alloc, G);
    return st;
}

/* ---- the encoder's threads ---- */

typedef struct parallel_pool {
    dmc_enc_task task;
    void *ctx;
    uint32_t count, next;
#ifndef DMC_NO_THREADS
    pthread_mutex_t lock;
#endif
} parallel_pool;

typedef struct parallel_worker {
    parallel_pool *pool;
    uint32_t id;
} parallel_worker;

/* The next index to run, or count: handed out in order (under the lock
 * when workers share the pool). */
static uint32_t pool_take(parallel_pool *p, int locked)
{
    uint32_t i;
#ifndef DMC_NO_THREADS
    if (locked)
        pthread_mutex_lock(&p->lock);
#else
    (void)locked;
#endif
    i = p->next < p->count ? p->next++ : p->count;
#ifndef DMC_NO_THREADS
    if (locked)
        pthread_mutex_unlock(&p->lock);
#endif
    return i;
}

#ifndef DMC_NO_THREADS
static void *pool_run(void *arg)
{
    parallel_worker *w = arg;
    uint32_t i;
    while ((i = pool_take(w->pool, 1)) < w->pool->count)
        w->pool->task(w->pool->ctx, i, w->id);
    return NULL;
}
#endif

void dmc_enc_parallel(uint32_t threads, uint32_t count, dmc_enc_task task, void *ctx)
{
    parallel_pool pool;
    uint32_t i;
    pool.task = task;
    pool.ctx = ctx;
    pool.count = count;
    pool.next = 0;
    if (threads > DMC_ENC_MAX_THREADS)
        threads = DMC_ENC_MAX_THREADS;
    if (threads > count)
        threads = count;
#ifndef DMC_NO_THREADS
    if (threads > 1 && pthread_mutex_init(&pool.lock, NULL) == 0) {
        pthread_t tid[DMC_ENC_MAX_THREADS];
        parallel_worker workers[DMC_ENC_MAX_THREADS];
        int started[DMC_ENC_MAX_THREADS];
        uint32_t t;
        for (t = 0; t < threads; t++) {
            workers[t].pool = &pool;
            workers[t].id = t;
        }
        for (t = 1; t < threads; t++)
            started[t] = pthread_create(&tid[t], NULL, pool_run, &workers[t]) == 0;
        pool_run(&workers[0]); /* the caller's share: all that no thread took */
        for (t = 1; t < threads; t++)
            if (started[t])
                pthread_join(tid[t], NULL);
        pthread_mutex_destroy(&pool.lock);
        return;
    }
#endif
    while ((i = pool_take(&pool, 0)) < count)
        task(ctx, i, 0);
}
