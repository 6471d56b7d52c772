/*
 * test_cholesky.c - the sparse Cholesky factorisation (c/dec/cholesky.c):
 * small matrices against a dense reference, random sparse SPD matrices and
 * a mesh's Laplacian normal matrix by their residuals, the structure of L
 * against a naive symbolic elimination, refused inputs, determinism, and
 * allocation failures.
 */
#include "testutil.h"

#include "cholesky.h"

/* ---- helpers ----------------------------------------------------------------- */

typedef struct csc {
    uint32_t n, *cp, *ri;
    double *val;
} csc;

static void csc_free(csc *A)
{
    free(A->cp);
    free(A->ri);
    free(A->val);
    memset(A, 0, sizeof *A);
}

/* The lower triangle of a dense symmetric n x n matrix (row-major), zeros
 * dropped except on the diagonal. */
static csc from_dense(uint32_t n, const double *D)
{
    csc A;
    uint32_t i, j, nz = 0;
    A.n = n;
    A.cp = malloc(((size_t)n + 1) * sizeof *A.cp);
    A.ri = malloc(((size_t)n * n + 1) * sizeof *A.ri);
    A.val = malloc(((size_t)n * n + 1) * sizeof *A.val);
    assert_true(A.cp && A.ri && A.val);
    A.cp[0] = 0;
    for (j = 0; j < n; j++) {
        for (i = j; i < n; i++)
            if (i == j || D[(size_t)i * n + j] != 0.0) {
                A.ri[nz] = i;
                A.val[nz] = D[(size_t)i * n + j];
                nz++;
            }
        A.cp[j + 1] = nz;
    }
    return A;
}

static uint64_t rng_state = 88172645463325252ull;

static uint64_t xorshift(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return rng_state;
}

static double uniform(void) /* [0, 1) */
{
    return (double)(xorshift() >> 11) / 9007199254740992.0;
}

/* A random symmetric, strictly diagonally dominant (hence SPD) matrix with
 * about `per_col` off-diagonal entries per column, as a dense array. */
static double *random_spd_dense(uint32_t n, double per_col)
{
    double *D = calloc((size_t)n * n, sizeof *D);
    uint32_t i, j;
    assert_non_null(D);
    for (j = 0; j < n; j++)
        for (i = j + 1; i < n; i++)
            if (uniform() * (double)n < per_col) {
                double v = 2.0 * uniform() - 1.0;
                D[(size_t)i * n + j] = D[(size_t)j * n + i] = v;
            }
    for (i = 0; i < n; i++) {
        double s = 0.0;
        for (j = 0; j < n; j++)
            if (j != i)
                s += fabs(D[(size_t)i * n + j]);
        D[(size_t)i * n + i] = s + 0.5 + uniform();
    }
    return D;
}

/* The same, built directly in sparse form (for sizes where dense is too big):
 * each column j gets `per_col` random rows among the `window` below it, plus
 * a band of `band` subdiagonals. (Uniformly random long-range entries would
 * make expander graphs whose factors are nearly dense.) */
static csc random_spd_sparse(uint32_t n, uint32_t per_col, uint32_t band, uint32_t window)
{
    csc A;
    uint32_t j, k, nz = 0, cap = n * (per_col + band + 1) + 1;
    double *rowsum = calloc(n, sizeof *rowsum);
    uint32_t *tmp = malloc(((size_t)per_col + band + 1) * sizeof *tmp);
    A.n = n;
    A.cp = malloc(((size_t)n + 1) * sizeof *A.cp);
    A.ri = malloc((size_t)cap * sizeof *A.ri);
    A.val = malloc((size_t)cap * sizeof *A.val);
    assert_true(rowsum && tmp && A.cp && A.ri && A.val);
    A.cp[0] = 0;
    for (j = 0; j < n; j++) {
        uint32_t cnt = 0, a, b;
        for (k = 1; k <= band && j + k < n; k++)
            tmp[cnt++] = j + k;
        for (k = 0; k < per_col && j + 1 < n; k++) {
            uint32_t span = n - j - 1 < window ? n - j - 1 : window;
            tmp[cnt++] = j + 1 + (uint32_t)(xorshift() % span);
        }
        /* sort, dedupe */
        for (a = 1; a < cnt; a++)
            for (b = a; b > 0 && tmp[b - 1] > tmp[b]; b--) {
                uint32_t t = tmp[b];
                tmp[b] = tmp[b - 1];
                tmp[b - 1] = t;
            }
        A.ri[nz] = j;
        A.val[nz] = 0.0; /* diagonal filled below */
        nz++;
        for (a = 0; a < cnt; a++) {
            double v;
            if (a > 0 && tmp[a] == tmp[a - 1])
                continue;
            v = 2.0 * uniform() - 1.0;
            A.ri[nz] = tmp[a];
            A.val[nz] = v;
            rowsum[j] += fabs(v);
            rowsum[tmp[a]] += fabs(v);
            nz++;
        }
        A.cp[j + 1] = nz;
    }
    for (j = 0; j < n; j++)
        A.val[A.cp[j]] = rowsum[j] + 0.5 + uniform();
    free(rowsum);
    free(tmp);
    return A;
}

/* y = A x for row-major x, y with R columns (A given by its lower triangle) */
static void multiply(const csc *A, const double *x, double *y, uint32_t R)
{
    uint32_t j, p, k;
    memset(y, 0, (size_t)A->n * R * sizeof *y);
    for (j = 0; j < A->n; j++)
        for (p = A->cp[j]; p < A->cp[j + 1]; p++) {
            uint32_t i = A->ri[p];
            double a = A->val[p];
            for (k = 0; k < R; k++)
                y[(size_t)i * R + k] += a * x[(size_t)j * R + k];
            if (i != j)
                for (k = 0; k < R; k++)
                    y[(size_t)j * R + k] += a * x[(size_t)i * R + k];
        }
}

/* ||A X - B|| / (||A|| ||X|| + ||B||), Frobenius norms */
static double relative_residual(const csc *A, const double *X, const double *B, uint32_t R)
{
    size_t total = (size_t)A->n * R, i;
    double *Y = malloc((total + 1) * sizeof *Y), r = 0, nx = 0, nb = 0, na = 0;
    uint32_t p, j;
    assert_non_null(Y);
    multiply(A, X, Y, R);
    for (i = 0; i < total; i++) {
        r += (Y[i] - B[i]) * (Y[i] - B[i]);
        nx += X[i] * X[i];
        nb += B[i] * B[i];
    }
    for (j = 0; j < A->n; j++)
        for (p = A->cp[j]; p < A->cp[j + 1]; p++)
            na += (A->ri[p] == j ? 1.0 : 2.0) * A->val[p] * A->val[p];
    free(Y);
    return sqrt(r) / (sqrt(na) * sqrt(nx) + sqrt(nb));
}

static double *random_rhs(uint32_t n, uint32_t R)
{
    size_t total = (size_t)n * R, i;
    double *B = malloc((total + 1) * sizeof *B);
    assert_non_null(B);
    for (i = 0; i < total; i++)
        B[i] = 2.0 * uniform() - 1.0;
    return B;
}

/* Factors A, solves A X = B for R right-hand sides, returns X (malloc'ed). */
static double *factor_solve(const csc *A, const double *B, uint32_t R, dmc_cholesky **keep)
{
    dmc_cholesky *ch = NULL;
    dmc_error err = {0};
    size_t total = (size_t)A->n * R;
    double *X = malloc((total + 1) * sizeof *X);
    assert_non_null(X);
    memcpy(X, B, total * sizeof *X);
    if (dmc_cholesky_factor(NULL, A->n, A->cp, A->ri, A->val, &ch, &err) != DMC_OK)
        fail_msg("factor: %s", err.message);
    assert_non_null(ch);
    if (dmc_cholesky_solve(ch, X, R, &err) != DMC_OK)
        fail_msg("solve: %s", err.message);
    if (keep)
        *keep = ch;
    else
        dmc_cholesky_destroy(ch);
    return X;
}

/* Dense Cholesky solve, the reference: returns X for the dense matrix D. */
static double *dense_solve(uint32_t n, const double *D, const double *B, uint32_t R)
{
    double *L = malloc(((size_t)n * n + 1) * sizeof *L), *X = malloc(((size_t)n * R + 1) * sizeof *X);
    uint32_t i, j, k, r;
    assert_true(L && X);
    memcpy(L, D, (size_t)n * n * sizeof *L);
    for (j = 0; j < n; j++) {
        double d = L[(size_t)j * n + j];
        for (k = 0; k < j; k++)
            d -= L[(size_t)j * n + k] * L[(size_t)j * n + k];
        assert_true(d > 0);
        d = sqrt(d);
        L[(size_t)j * n + j] = d;
        for (i = j + 1; i < n; i++) {
            double s = L[(size_t)i * n + j];
            for (k = 0; k < j; k++)
                s -= L[(size_t)i * n + k] * L[(size_t)j * n + k];
            L[(size_t)i * n + j] = s / d;
        }
    }
    for (r = 0; r < R; r++) {
        for (i = 0; i < n; i++) {
            double s = B[(size_t)i * R + r];
            for (k = 0; k < i; k++)
                s -= L[(size_t)i * n + k] * X[(size_t)k * R + r];
            X[(size_t)i * R + r] = s / L[(size_t)i * n + i];
        }
        for (i = n; i-- > 0;) {
            double s = X[(size_t)i * R + r];
            for (k = i + 1; k < n; k++)
                s -= L[(size_t)k * n + i] * X[(size_t)k * R + r];
            X[(size_t)i * R + r] = s / L[(size_t)i * n + i];
        }
    }
    free(L);
    return X;
}

/* nnz(L) of P A P^T by naive symbolic elimination on a dense boolean matrix */
static uint64_t naive_nnz_l(const csc *A, const uint32_t *perm)
{
    uint32_t n = A->n, i, j, k, p;
    uint32_t *pinv = malloc(((size_t)n + 1) * sizeof *pinv);
    unsigned char *S = calloc((size_t)n * n + 1, 1);
    uint64_t count = 0;
    assert_true(pinv && S);
    for (k = 0; k < n; k++)
        pinv[perm[k]] = k;
    for (j = 0; j < n; j++)
        for (p = A->cp[j]; p < A->cp[j + 1]; p++) {
            uint32_t a = pinv[A->ri[p]], b = pinv[j];
            S[(size_t)(a > b ? a : b) * n + (a > b ? b : a)] = 1;
        }
    for (k = 0; k < n; k++)
        for (i = k + 1; i < n; i++)
            if (S[(size_t)i * n + k])
                for (j = k + 1; j <= i; j++)
                    if (S[(size_t)j * n + k])
                        S[(size_t)i * n + j] = 1;
    for (i = 0; i < n; i++)
        for (j = 0; j <= i; j++)
            count += S[(size_t)i * n + j];
    free(pinv);
    free(S);
    return count;
}

static void assert_permutation(const uint32_t *perm, uint32_t n)
{
    unsigned char *seen = calloc((size_t)n + 1, 1);
    uint32_t k;
    assert_non_null(seen);
    for (k = 0; k < n; k++) {
        assert_true(perm[k] < n);
        assert_false(seen[perm[k]]);
        seen[perm[k]] = 1;
    }
    free(seen);
}

/* Checks a dense SPD matrix against the dense reference, for a few nrhs. */
static void check_against_dense(uint32_t n, const double *D)
{
    static const uint32_t nrhs[] = {1, 3, 4, 7, 9};
    csc A = from_dense(n, D);
    size_t t;
    for (t = 0; t < sizeof nrhs / sizeof nrhs[0]; t++) {
        uint32_t R = nrhs[t];
        double *B = random_rhs(n, R), *ref = dense_solve(n, D, B, R), *X;
        dmc_cholesky *ch = NULL;
        size_t i;
        double scale = 0;
        X = factor_solve(&A, B, R, &ch);
        for (i = 0; i < (size_t)n * R; i++)
            if (fabs(ref[i]) > scale)
                scale = fabs(ref[i]);
        for (i = 0; i < (size_t)n * R; i++)
            if (!(fabs(X[i] - ref[i]) <= 1e-12 * scale))
                fail_msg("n=%u nrhs=%u entry %zu: got %.17g, want %.17g", n, R, i, X[i], ref[i]);
        assert_permutation(dmc_cholesky_permutation(ch), n);
        assert_int_equal(dmc_cholesky_factor_nnz(ch), naive_nnz_l(&A, dmc_cholesky_permutation(ch)));
        dmc_cholesky_destroy(ch);
        free(B);
        free(ref);
        free(X);
    }
    csc_free(&A);
}

/* ---- small hand-made matrices --------------------------------------------------- */

static void test_small_dense_reference(void **state)
{
    (void)state;
    {
        double D[1] = {4.0};
        check_against_dense(1, D);
    }
    {
        double D[4] = {4.0, 1.0, 1.0, 3.0};
        check_against_dense(2, D);
    }
    {
        /* tridiagonal */
        double D[25] = {2, -1, 0, 0, 0, -1, 2, -1, 0, 0, 0, -1, 2, -1, 0, 0, 0, -1, 2, -1, 0, 0, 0, -1, 2};
        check_against_dense(5, D);
    }
    {
        /* diagonal */
        double D[9] = {1, 0, 0, 0, 2, 0, 0, 0, 3};
        check_against_dense(3, D);
    }
    {
        /* full: the Hilbert-like matrix 1/(i+j+1) + n on the diagonal */
        double D[64];
        uint32_t i, j;
        for (i = 0; i < 8; i++)
            for (j = 0; j < 8; j++)
                D[i * 8 + j] = 1.0 / (double)(i + j + 1) + (i == j ? 8.0 : 0.0);
        check_against_dense(8, D);
    }
    {
        /* an arrow: vertex 0 coupled to all 149 others (a "dense" row for the
         * ordering: degree > 10 sqrt(n), postponed to the end) plus a path */
        uint32_t n = 150, i;
        double *D = calloc((size_t)n * n, sizeof *D);
        assert_non_null(D);
        for (i = 1; i < n; i++) {
            D[i * n] = D[i] = -0.5;
            if (i + 1 < n)
                D[i * n + i + 1] = D[(i + 1) * n + i] = -0.25;
        }
        for (i = 0; i < n; i++)
            D[i * n + i] = i == 0 ? 100.0 : 2.0;
        check_against_dense(n, D);
        {
            csc A = from_dense(n, D);
            dmc_cholesky *ch = NULL;
            dmc_cholesky_info info;
            assert_int_equal(dmc_cholesky_factor(NULL, n, A.cp, A.ri, A.val, &ch, NULL), DMC_OK);
            dmc_cholesky_get_info(ch, &info);
            assert_int_equal(info.dense, 1);
            assert_int_equal(dmc_cholesky_permutation(ch)[n - 1], 0);
            dmc_cholesky_destroy(ch);
            csc_free(&A);
        }
        free(D);
    }
}

static void test_random_dense_reference(void **state)
{
    static const uint32_t sizes[] = {2, 5, 13, 30, 64, 120, 200};
    static const double density[] = {0.5, 2.0, 6.0, 1e9};
    size_t s, d;
    (void)state;
    for (s = 0; s < sizeof sizes / sizeof sizes[0]; s++)
        for (d = 0; d < sizeof density / sizeof density[0]; d++) {
            double *D = random_spd_dense(sizes[s], density[d]);
            check_against_dense(sizes[s], D);
            free(D);
        }
}

/* ---- larger random matrices: residuals ----------------------------------------- */

static void test_random_sparse_residual(void **state)
{
    static const struct {
        uint32_t n, per_col, band, window, nrhs;
    } cases[] = {
        {1, 0, 0, 1, 1},         {10, 1, 1, 10, 2},      {100, 2, 0, 100, 5},
        {1000, 3, 1, 1000, 1},   {1000, 0, 2, 1, 100},   {3000, 2, 3, 300, 13},
        {50000, 2, 1, 60, 4},    {20000, 6, 0, 200, 3},  {100000, 3, 0, 30, 1},
    };
    size_t c;
    (void)state;
    for (c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        csc A = random_spd_sparse(cases[c].n, cases[c].per_col, cases[c].band, cases[c].window);
        double *B = random_rhs(A.n, cases[c].nrhs);
        dmc_cholesky *ch = NULL;
        double *X = factor_solve(&A, B, cases[c].nrhs, &ch);
        double r = relative_residual(&A, X, B, cases[c].nrhs);
        print_message("n=%u nnz(A)=%u nnz(L)=%llu nrhs=%u: relative residual %.2e\n", A.n,
                      A.cp[A.n], (unsigned long long)dmc_cholesky_factor_nnz(ch), cases[c].nrhs, r);
        dmc_cholesky_destroy(ch);
        assert_true(r < 1e-14);
        free(B);
        free(X);
        csc_free(&A);
    }
}

/* ---- the decoder's matrix: L^T L + A^T A for a shared mesh ------------------- */

static int cmp_u32(const void *p, const void *q)
{
    uint32_t a = *(const uint32_t *)p, b = *(const uint32_t *)q;
    return a < b ? -1 : a > b;
}

/* The normal matrix of the Tutte Laplacian with 1% anchors (plus one per
 * connected component), lower triangle. */
static csc laplacian_normal_matrix(uint32_t V, const uint32_t *tri, uint32_t T)
{
    uint32_t *cnt = calloc((size_t)V + 1, sizeof *cnt), *nb, *np, i, k, v, w = 0;
    unsigned char *anchor = calloc(V, 1);
    double *lv, *work = calloc(V, sizeof *work);
    uint32_t *mark = malloc((size_t)V * sizeof *mark), *list = malloc((size_t)V * sizeof *list);
    csc M;
    size_t cap, nz = 0;
    assert_true(cnt && anchor && work && mark && list);
    /* closed neighbourhoods, sorted */
    for (i = 0; i < T; i++)
        for (k = 0; k < 3; k++)
            cnt[tri[3 * i + k] + 1] += 2;
    for (v = 0; v < V; v++)
        cnt[v + 1] += cnt[v] + 1;
    nb = malloc((size_t)cnt[V] * sizeof *nb);
    np = malloc(((size_t)V + 1) * sizeof *np);
    assert_true(nb && np);
    for (v = 0; v < V; v++)
        mark[v] = cnt[v];
    for (v = 0; v < V; v++)
        nb[mark[v]++] = v;
    for (i = 0; i < T; i++)
        for (k = 0; k < 3; k++) {
            uint32_t a = tri[3 * i + k];
            nb[mark[a]++] = tri[3 * i + (k + 1) % 3];
            nb[mark[a]++] = tri[3 * i + (k + 2) % 3];
        }
    np[0] = 0;
    for (v = 0; v < V; v++) {
        uint32_t last = UINT32_MAX;
        qsort(nb + cnt[v], cnt[v + 1] - cnt[v], sizeof *nb, cmp_u32);
        for (k = cnt[v]; k < cnt[v + 1]; k++)
            if (nb[k] != last)
                nb[w++] = last = nb[k];
        np[v + 1] = w;
    }
    lv = malloc(((size_t)w + 1) * sizeof *lv);
    assert_non_null(lv);
    for (v = 0; v < V; v++)
        for (k = np[v]; k < np[v + 1]; k++)
            lv[k] = nb[k] == v ? 1.0 : -1.0 / (double)(np[v + 1] - np[v] - 1);
    /* anchors: 1% by xorshift, then one per component that has none */
    {
        uint32_t N = V / 100 ? V / 100 : 1, got = 0;
        uint64_t s = 88172645463325252ull;
        while (got < N) {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            if (!anchor[s % V]) {
                anchor[s % V] = 1;
                got++;
            }
        }
        for (v = 0; v < V; v++)
            mark[v] = UINT32_MAX;
        for (v = 0; v < V; v++) {
            uint32_t top = 0, has = 0;
            if (mark[v] != UINT32_MAX)
                continue;
            mark[v] = v;
            list[top++] = v;
            while (top) {
                uint32_t u = list[--top];
                has |= anchor[u];
                for (k = np[u]; k < np[u + 1]; k++)
                    if (mark[nb[k]] == UINT32_MAX) {
                        mark[nb[k]] = v;
                        list[top++] = nb[k];
                    }
            }
            if (!has)
                anchor[v] = 1;
        }
    }
    /* column v of M: sum over rows r of L touching v of L_rv L_rc, c >= v */
    cap = (size_t)w * 4 + 1;
    M.n = V;
    M.cp = malloc(((size_t)V + 1) * sizeof *M.cp);
    M.ri = malloc(cap * sizeof *M.ri);
    M.val = malloc(cap * sizeof *M.val);
    assert_true(M.cp && M.ri && M.val);
    for (v = 0; v < V; v++)
        mark[v] = UINT32_MAX;
    M.cp[0] = 0;
    for (v = 0; v < V; v++) {
        uint32_t n = 0, q;
        for (k = np[v]; k < np[v + 1]; k++) {
            uint32_t r = nb[k], p;
            double lrv = 0;
            for (p = np[r]; p < np[r + 1]; p++)
                if (nb[p] == v)
                    lrv = lv[p];
            for (q = np[r]; q < np[r + 1]; q++) {
                uint32_t c = nb[q];
                if (c < v)
                    continue;
                if (mark[c] != v) {
                    mark[c] = v;
                    work[c] = 0;
                    list[n++] = c;
                }
                work[c] += lrv * lv[q];
            }
        }
        if (anchor[v])
            work[v] += 1.0;
        qsort(list, n, sizeof *list, cmp_u32);
        if (nz + n > cap) {
            cap = 2 * (nz + n);
            M.ri = realloc(M.ri, cap * sizeof *M.ri);
            M.val = realloc(M.val, cap * sizeof *M.val);
            assert_true(M.ri && M.val);
        }
        for (i = 0; i < n; i++) {
            M.ri[nz] = list[i];
            M.val[nz] = work[list[i]];
            nz++;
        }
        M.cp[v + 1] = (uint32_t)nz;
    }
    free(cnt);
    free(anchor);
    free(work);
    free(mark);
    free(list);
    free(nb);
    free(np);
    free(lv);
    return M;
}

static void test_mesh_laplacian(void **state)
{
    char path[4096];
    dmc_animation *a = NULL;
    dmc_error err = {0};
    dmc_cholesky *ch = NULL;
    dmc_cholesky_info info;
    uint32_t R = 100;
    csc M;
    double *B, *X, r;
    (void)state;
    shared_path(path, sizeof path, "seq/pdance.obj");
    assert_int_equal(dmc_read_animation(path, DMC_FORMAT_OBJ, NULL, &a, &err), DMC_OK);
    M = laplacian_normal_matrix(dmc_animation_vertex_count(a), dmc_animation_triangles(a),
                                dmc_animation_triangle_count(a));
    dmc_animation_destroy(a);
    B = random_rhs(M.n, R);
    X = factor_solve(&M, B, R, &ch);
    r = relative_residual(&M, X, B, R);
    dmc_cholesky_get_info(ch, &info);
    print_message("pdance: n=%u nnz(A)=%u nnz(L)=%llu supernodes=%u: relative residual %.2e\n",
                  M.n, M.cp[M.n], (unsigned long long)info.nnz_l, info.supernodes, r);
    assert_int_equal(info.n, M.n);
    assert_true(info.nnz_l >= M.cp[M.n] && info.stored >= info.nnz_l);
    assert_true(info.nnz_l < 20 * (uint64_t)M.cp[M.n]); /* a fill-reducing ordering */
    assert_true(r < 1e-14);
    dmc_cholesky_destroy(ch);
    free(B);
    free(X);
    csc_free(&M);
}

/* ---- refused inputs -------------------------------------------------------------- */

static void test_not_positive_definite(void **state)
{
    dmc_cholesky *ch = (dmc_cholesky *)&ch; /* must be reset to NULL */
    dmc_error err = {0};
    (void)state;
    {
        /* [[1 2] [2 1]]: eigenvalues 3 and -1 */
        uint32_t cp[3] = {0, 2, 3}, ri[3] = {0, 1, 1};
        double v[3] = {1, 2, 1};
        assert_int_equal(dmc_cholesky_factor(NULL, 2, cp, ri, v, &ch, &err), DMC_ERROR_BAD_DATA);
        assert_null(ch);
        assert_int_equal(err.status, DMC_ERROR_BAD_DATA);
        assert_non_null(strstr(err.message, "not positive definite"));
        assert_non_null(strstr(err.message, "column"));
    }
    {
        /* a negative diagonal entry in a tridiagonal matrix: column 3 */
        uint32_t n = 6, cp[7], ri[11], j, nz = 0;
        double v[11];
        for (j = 0; j < n; j++) {
            cp[j] = nz;
            ri[nz] = j;
            v[nz++] = j == 3 ? -1.0 : 4.0;
            if (j + 1 < n) {
                ri[nz] = j + 1;
                v[nz++] = -1.0;
            }
        }
        cp[n] = nz;
        err.message[0] = 0;
        assert_int_equal(dmc_cholesky_factor(NULL, n, cp, ri, v, &ch, &err), DMC_ERROR_BAD_DATA);
        assert_null(ch);
        print_message("%s\n", err.message);
        assert_non_null(strstr(err.message, "column 3"));
        /* zero pivot */
        v[cp[3]] = 0.0;
        assert_int_equal(dmc_cholesky_factor(NULL, n, cp, ri, v, &ch, &err), DMC_ERROR_BAD_DATA);
        /* not finite */
        v[cp[3]] = NAN;
        assert_int_equal(dmc_cholesky_factor(NULL, n, cp, ri, v, &ch, &err), DMC_ERROR_BAD_DATA);
        assert_non_null(strstr(err.message, "not finite"));
        v[cp[3]] = 4.0;
        v[1] = INFINITY;
        assert_int_equal(dmc_cholesky_factor(NULL, n, cp, ri, v, &ch, &err), DMC_ERROR_BAD_DATA);
        v[1] = -1.0;
        assert_int_equal(dmc_cholesky_factor(NULL, n, cp, ri, v, &ch, &err), DMC_OK);
        dmc_cholesky_destroy(ch);
    }
    {
        /* positive diagonal, indefinite: the Laplacian of a triangle minus a bit */
        double D[9] = {1, -1, -1, -1, 1, -1, -1, -1, 1};
        csc A = from_dense(3, D);
        assert_int_equal(dmc_cholesky_factor(NULL, 3, A.cp, A.ri, A.val, &ch, &err),
                         DMC_ERROR_BAD_DATA);
        assert_null(ch);
        csc_free(&A);
    }
}

static void expect_invalid(uint32_t n, const uint32_t *cp, const uint32_t *ri, const char *what)
{
    double v[64];
    dmc_cholesky *ch = (dmc_cholesky *)&ch;
    dmc_error err = {0};
    size_t i;
    for (i = 0; i < 64; i++)
        v[i] = 10.0;
    assert_int_equal(dmc_cholesky_factor(NULL, n, cp, ri, v, &ch, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_null(ch);
    assert_int_equal(err.status, DMC_ERROR_INVALID_ARGUMENT);
    if (!strstr(err.message, what))
        fail_msg("message \"%s\" does not mention \"%s\"", err.message, what);
    ch = (dmc_cholesky *)&ch;
    assert_int_equal(dmc_cholesky_analyze(NULL, n, cp, ri, &ch, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_null(ch);
}

static void test_malformed_structure(void **state)
{
    (void)state;
    {
        /* the valid base: 3 x 3 with (1,0), (2,1) */
        uint32_t cp[4] = {0, 2, 4, 5}, ri[5] = {0, 1, 1, 2, 2};
        double v[5] = {4, -1, 4, -1, 4};
        dmc_cholesky *ch = NULL;
        assert_int_equal(dmc_cholesky_factor(NULL, 3, cp, ri, v, &ch, NULL), DMC_OK);
        dmc_cholesky_destroy(ch);
    }
    {
        uint32_t cp[4] = {0, 3, 4, 5}, ri[5] = {0, 2, 1, 1, 2}; /* unsorted rows */
        expect_invalid(3, cp, ri, "ascending");
    }
    {
        uint32_t cp[4] = {0, 3, 4, 5}, ri[5] = {0, 1, 1, 1, 2}; /* duplicate row */
        expect_invalid(3, cp, ri, "ascending");
    }
    {
        uint32_t cp[4] = {0, 1, 3, 5}, ri[5] = {0, 0, 1, 1, 2}; /* row < column */
        expect_invalid(3, cp, ri, "above the diagonal");
    }
    {
        uint32_t cp[4] = {0, 2, 1, 5}, ri[5] = {0, 1, 1, 2, 2}; /* colptr decreasing */
        expect_invalid(3, cp, ri, "colptr");
    }
    {
        uint32_t cp[4] = {1, 2, 4, 5}, ri[5] = {0, 1, 1, 2, 2}; /* colptr[0] != 0 */
        expect_invalid(3, cp, ri, "colptr[0]");
    }
    {
        uint32_t cp[4] = {0, 2, 4, 5}, ri[5] = {0, 7, 1, 2, 2}; /* out of range */
        expect_invalid(3, cp, ri, "out of range");
    }
    {
        uint32_t cp[4] = {0, 2, 3, 4}, ri[4] = {0, 1, 2, 2}; /* column 1 lacks its diagonal */
        expect_invalid(3, cp, ri, "diagonal");
    }
    {
        uint32_t cp[4] = {0, 2, 2, 3}, ri[3] = {0, 1, 2}; /* empty column */
        expect_invalid(3, cp, ri, "diagonal");
    }
    {
        dmc_cholesky *ch = NULL;
        dmc_error err = {0};
        uint32_t cp[2] = {0, 1}, ri[1] = {0};
        double v[1] = {4.0}, x[2] = {1.0, 2.0};
        assert_int_equal(dmc_cholesky_factor(NULL, 1, cp, ri, v, NULL, &err), DMC_ERROR_INVALID_ARGUMENT);
        assert_int_equal(dmc_cholesky_factor(NULL, 1, NULL, ri, v, &ch, &err), DMC_ERROR_INVALID_ARGUMENT);
        assert_int_equal(dmc_cholesky_factor(NULL, 1, cp, NULL, v, &ch, &err), DMC_ERROR_INVALID_ARGUMENT);
        assert_int_equal(dmc_cholesky_factor(NULL, 1, cp, ri, NULL, &ch, &err), DMC_ERROR_INVALID_ARGUMENT);
        assert_int_equal(dmc_cholesky_factor(NULL, DMC_CHOLESKY_MAX_N + 1, cp, ri, v, &ch, &err),
                         DMC_ERROR_TOO_LARGE);
        assert_null(ch);
        /* solve before a numeric factorisation, NULLs */
        assert_int_equal(dmc_cholesky_analyze(NULL, 1, cp, ri, &ch, &err), DMC_OK);
        assert_int_equal(dmc_cholesky_solve(ch, x, 2, &err), DMC_ERROR_INVALID_ARGUMENT);
        assert_int_equal(dmc_cholesky_numeric(ch, v, &err), DMC_OK);
        assert_int_equal(dmc_cholesky_solve(ch, NULL, 2, &err), DMC_ERROR_INVALID_ARGUMENT);
        assert_int_equal(dmc_cholesky_solve(NULL, x, 2, &err), DMC_ERROR_INVALID_ARGUMENT);
        assert_int_equal(dmc_cholesky_solve(ch, x, 2, &err), DMC_OK);
        assert_true(x[0] == 0.25 && x[1] == 0.5);
        assert_int_equal(dmc_cholesky_solve(ch, x, 0, &err), DMC_OK);
        dmc_cholesky_destroy(ch);
        dmc_cholesky_destroy(NULL);
        assert_int_equal(dmc_cholesky_factor_nnz(NULL), 0);
        assert_null(dmc_cholesky_permutation(NULL));
    }
    {
        /* n = 0: an empty system */
        dmc_cholesky *ch = NULL;
        uint32_t cp[1] = {0};
        assert_int_equal(dmc_cholesky_factor(NULL, 0, cp, NULL, NULL, &ch, NULL), DMC_OK);
        assert_non_null(ch);
        assert_int_equal(dmc_cholesky_factor_nnz(ch), 0);
        assert_int_equal(dmc_cholesky_solve(ch, NULL, 5, NULL), DMC_OK);
        dmc_cholesky_destroy(ch);
    }
}

/* ---- forests, limits ------------------------------------------------------------- */

/* An allocator that counts, and fails the fail_at-th request (0: never). */
typedef struct counting {
    int attempts, allocs, frees, fail_at;
} counting;

static void *count_alloc(void *op, size_t n)
{
    counting *c = op;
    if (++c->attempts == c->fail_at)
        return NULL;
    c->allocs++;
    return malloc(n);
}

static void count_free(void *op, void *p)
{
    counting *c = op;
    if (p)
        c->frees++;
    free(p);
}

static void test_components(void **state)
{
    /* three random blocks and isolated vertices, interleaved: a forest */
    uint32_t n = 150, i, j;
    double *D = calloc((size_t)n * n, sizeof *D);
    (void)state;
    assert_non_null(D);
    for (i = 0; i < n; i++)
        for (j = 0; j < i; j++)
            if (i % 4 == j % 4 && i % 4 != 3 && uniform() < 0.1)
                D[(size_t)i * n + j] = D[(size_t)j * n + i] = 2.0 * uniform() - 1.0;
    for (i = 0; i < n; i++) {
        double sum = 0.0;
        for (j = 0; j < n; j++)
            if (j != i)
                sum += fabs(D[(size_t)i * n + j]);
        D[(size_t)i * n + i] = sum + 1.0;
    }
    check_against_dense(n, D);
    free(D);
}

static void test_too_large(void **state)
{
    /* an expander-like graph (3 random long-range neighbours per column):
     * a small input whose factor would exceed DMC_CHOLESKY_MAX_FACTOR_ENTRIES,
     * refused by the symbolic phase before the factor is allocated */
    csc A = random_spd_sparse(200000, 3, 0, 200000);
    counting c = {0, 0, 0, 0};
    dmc_allocator user = {count_alloc, count_free, &c};
    dmc_alloc al;
    dmc_cholesky *ch = (dmc_cholesky *)&ch;
    dmc_error err = {0};
    (void)state;
    dmc_alloc_init(&al, &user);
    assert_int_equal(dmc_cholesky_factor(&al, A.n, A.cp, A.ri, A.val, &ch, &err),
                     DMC_ERROR_TOO_LARGE);
    assert_null(ch);
    print_message("%s\n", err.message);
    assert_int_equal(c.allocs, c.frees);
    csc_free(&A);
}

/* ---- determinism, refactorisation ---------------------------------------------- */

static void test_determinism(void **state)
{
    csc A = random_spd_sparse(4000, 3, 2, 100);
    uint32_t R = 11, j;
    double *B = random_rhs(A.n, R), *X1, *X2, *x1 = malloc((size_t)A.n * sizeof *x1);
    dmc_cholesky *c1 = NULL, *c2 = NULL;
    dmc_error err = {0};
    size_t i;
    (void)state;
    assert_non_null(x1);
    X1 = factor_solve(&A, B, R, &c1);
    X2 = factor_solve(&A, B, R, &c2);
    assert_memory_equal(X1, X2, (size_t)A.n * R * sizeof *X1);
    assert_memory_equal(dmc_cholesky_permutation(c1), dmc_cholesky_permutation(c2),
                        (size_t)A.n * sizeof(uint32_t));
    /* every column of a multi-column solve is bit-identical to a solve of
     * that column alone: the summation order does not depend on nrhs */
    for (j = 0; j < R; j++) {
        for (i = 0; i < A.n; i++)
            x1[i] = B[i * R + j];
        assert_int_equal(dmc_cholesky_solve(c1, x1, 1, &err), DMC_OK);
        for (i = 0; i < A.n; i++)
            if (memcmp(&x1[i], &X1[i * R + j], sizeof x1[i]) != 0)
                fail_msg("column %u row %zu: %.17g alone, %.17g among %u", j, i, x1[i], X1[i * R + j], R);
    }
    /* refactoring with new values (same pattern) equals a fresh factorisation */
    {
        double *X3, *X4 = malloc((size_t)A.n * R * sizeof *X4);
        dmc_cholesky *c3 = NULL;
        uint32_t p;
        assert_non_null(X4);
        for (p = 0; p < A.cp[A.n]; p++)
            A.val[p] *= 1.5;
        for (j = 0; j < A.n; j++)
            A.val[A.cp[j]] *= 2.0; /* still diagonally dominant */
        X3 = factor_solve(&A, B, R, &c3);
        assert_int_equal(dmc_cholesky_numeric(c1, A.val, &err), DMC_OK);
        memcpy(X4, B, (size_t)A.n * R * sizeof *X4);
        assert_int_equal(dmc_cholesky_solve(c1, X4, R, &err), DMC_OK);
        assert_memory_equal(X3, X4, (size_t)A.n * R * sizeof *X3);
        /* a failed refactorisation leaves the object unfactored */
        A.val[A.cp[17]] = -1.0;
        assert_int_equal(dmc_cholesky_numeric(c1, A.val, &err), DMC_ERROR_BAD_DATA);
        assert_int_equal(dmc_cholesky_solve(c1, X4, R, &err), DMC_ERROR_INVALID_ARGUMENT);
        dmc_cholesky_destroy(c3);
        free(X3);
        free(X4);
    }
    dmc_cholesky_destroy(c1);
    dmc_cholesky_destroy(c2);
    free(B);
    free(X1);
    free(X2);
    free(x1);
    csc_free(&A);
}

/* ---- allocation failures -------------------------------------------------------- */

static void test_out_of_memory(void **state)
{
    csc A = random_spd_sparse(300, 3, 1, 300);
    double *B = random_rhs(A.n, 5), *ref, *X = malloc((size_t)A.n * 5 * sizeof *X);
    int k, ok = 0, oom = 0;
    (void)state;
    assert_non_null(X);
    ref = factor_solve(&A, B, 5, NULL);
    for (k = 1; k < 200 && !ok; k++) {
        counting c = {0, 0, 0, k};
        dmc_allocator user = {count_alloc, count_free, &c};
        dmc_alloc al;
        dmc_cholesky *ch = (dmc_cholesky *)&ch;
        dmc_error err = {0};
        dmc_status st;
        dmc_alloc_init(&al, &user);
        st = dmc_cholesky_factor(&al, A.n, A.cp, A.ri, A.val, &ch, &err);
        if (st == DMC_OK) {
            memcpy(X, B, (size_t)A.n * 5 * sizeof *X);
            st = dmc_cholesky_solve(ch, X, 5, &err);
            if (st == DMC_OK) {
                assert_memory_equal(X, ref, (size_t)A.n * 5 * sizeof *X);
                ok = 1;
            } else {
                /* x is untouched on error */
                assert_memory_equal(X, B, (size_t)A.n * 5 * sizeof *X);
            }
            dmc_cholesky_destroy(ch);
        } else {
            assert_null(ch);
        }
        if (st != DMC_OK) {
            assert_int_equal(st, DMC_ERROR_OUT_OF_MEMORY);
            assert_int_equal(err.status, DMC_ERROR_OUT_OF_MEMORY);
            oom++;
        }
        assert_int_equal(c.allocs, c.frees); /* nothing leaked on any path */
    }
    print_message("%d allocation failures handled\n", oom);
    assert_true(ok && oom > 10);
    free(B);
    free(ref);
    free(X);
    csc_free(&A);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_small_dense_reference),
        cmocka_unit_test(test_random_dense_reference),
        cmocka_unit_test(test_random_sparse_residual),
        cmocka_unit_test(test_mesh_laplacian),
        cmocka_unit_test(test_not_positive_definite),
        cmocka_unit_test(test_malformed_structure),
        cmocka_unit_test(test_components),
        cmocka_unit_test(test_too_large),
        cmocka_unit_test(test_determinism),
        cmocka_unit_test(test_out_of_memory),
    };
    return cmocka_run_group_tests_name("cholesky", tests, NULL, NULL);
}
