/*
 * bench_cholesky - the library's sparse Cholesky (c/dec/cholesky.c) against
 * CHOLMOD (default settings: cholmod_analyze + cholmod_factorize +
 * cholmod_solve) on the decoder's matrices: M = L^T L + A^T A for the Tutte
 * Laplacian L of a shared mesh and anchors A (1% of the vertices picked by
 * xorshift from a fixed seed, plus one per connected component). Meshes:
 * chickenCrossing, pcow, pdance, horse-gallop, and pdance midpoint-subdivided
 * once and twice (MAX_LEVEL 3: three times too, 452k vertices). Times are
 * the best of 5 (of 1 above 200k vertices); the solve has 100 right-hand
 * sides. Also checks that both solutions agree and that ours is
 * reproducible bit for bit. Run by `make bench`.
 *
 * Each matrix is ordered twice by the library: AMD (its default) and
 * nested dissection (c/dec/nd.c, leaves of ND_LEAF vertices to AMD); the
 * "hybrid" columns say which of the two DMC_CHOLESKY_ORDER_AUTO picks
 * (ND from DMC_CHOLESKY_ND_MIN_N vertices) and its total.
 *
 *   bench_cholesky [SHARED_DATA_DIR [MAX_LEVEL [ND_LEAF]]]  (default ../shared/data 2, nd.h's leaf)
 */
#define _POSIX_C_SOURCE 200809L
#include "dmc.h"
#include "cholesky.h"
#include "dmc_io.h"
#include "subdivision.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <suitesparse/cholmod.h>

#define NRHS 100
#define REPS 5

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void *xmalloc(size_t n)
{
    void *p = malloc(n ? n : 1);
    if (!p) {
        fprintf(stderr, "bench_cholesky: out of memory\n");
        exit(1);
    }
    return p;
}

static int cmp_u32(const void *p, const void *q)
{
    uint32_t a = *(const uint32_t *)p, b = *(const uint32_t *)q;
    return a < b ? -1 : a > b;
}

/* Midpoint subdivision of the connectivity: every triangle into four. */
static void subdivide(uint32_t *V, uint32_t **tri, uint32_t *T)
{
    uint64_t *edges;
    uint32_t E, *nt = subdivide_triangles(*tri, *T, *V, &edges, &E);
    free(edges);
    free(*tri);
    *tri = nt;
    *V += E;
    *T *= 4;
}

/* Closed neighbourhoods (sorted, distinct, the vertex itself included). */
static void neighbourhoods(uint32_t V, const uint32_t *tri, uint32_t T, uint32_t **ptr_out,
                           uint32_t **idx_out)
{
    uint32_t *cnt = calloc((size_t)V + 1, sizeof *cnt), *pos = xmalloc((size_t)V * sizeof *pos);
    uint32_t *idx, *np = xmalloc(((size_t)V + 1) * sizeof *np), i, k, v, w = 0;
    if (!cnt)
        exit(1);
    for (i = 0; i < T; i++)
        for (k = 0; k < 3; k++)
            cnt[tri[3 * i + k] + 1] += 2;
    for (v = 0; v < V; v++)
        cnt[v + 1] += cnt[v] + 1;
    idx = xmalloc((size_t)cnt[V] * sizeof *idx);
    for (v = 0; v < V; v++) {
        pos[v] = cnt[v];
        idx[pos[v]++] = v;
    }
    for (i = 0; i < T; i++)
        for (k = 0; k < 3; k++) {
            uint32_t a = tri[3 * i + k];
            idx[pos[a]++] = tri[3 * i + (k + 1) % 3];
            idx[pos[a]++] = tri[3 * i + (k + 2) % 3];
        }
    np[0] = 0;
    for (v = 0; v < V; v++) {
        uint32_t last = UINT32_MAX;
        qsort(idx + cnt[v], cnt[v + 1] - cnt[v], sizeof *idx, cmp_u32);
        for (k = cnt[v]; k < cnt[v + 1]; k++)
            if (idx[k] != last)
                idx[w++] = last = idx[k];
        np[v + 1] = w;
    }
    free(cnt);
    free(pos);
    *ptr_out = np;
    *idx_out = idx;
}

typedef struct matrix {
    uint32_t n, *cp, *ri;
    double *val;
} matrix;

/* M = L^T L + A^T A, lower triangle by columns. */
static matrix normal_matrix(uint32_t V, const uint32_t *tri, uint32_t T)
{
    uint32_t *np, *ni, v, k, q, i;
    unsigned char *anchor = calloc(V, 1);
    double *lv;
    matrix M;
    if (!anchor)
        exit(1);
    neighbourhoods(V, tri, T, &np, &ni);
    lv = xmalloc((size_t)np[V] * sizeof *lv);
    for (v = 0; v < V; v++) {
        uint32_t deg = np[v + 1] - np[v] - 1;
        for (k = np[v]; k < np[v + 1]; k++)
            lv[k] = ni[k] == v ? 1.0 : -1.0 / deg;
    }
    {
        uint32_t N = V / 100 ? V / 100 : 1, got = 0;
        uint64_t s = 88172645463325252ull;
        while (got < N) {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            v = (uint32_t)(s % V);
            if (!anchor[v]) {
                anchor[v] = 1;
                got++;
            }
        }
    }
    {
        uint32_t *comp = xmalloc((size_t)V * sizeof *comp), *stack = xmalloc((size_t)V * sizeof *stack);
        for (v = 0; v < V; v++)
            comp[v] = UINT32_MAX;
        for (v = 0; v < V; v++) {
            uint32_t top = 0, has = 0;
            if (comp[v] != UINT32_MAX)
                continue;
            comp[v] = v;
            stack[top++] = v;
            while (top) {
                uint32_t u = stack[--top];
                has |= anchor[u];
                for (k = np[u]; k < np[u + 1]; k++)
                    if (comp[ni[k]] == UINT32_MAX) {
                        comp[ni[k]] = v;
                        stack[top++] = ni[k];
                    }
            }
            if (!has)
                anchor[v] = 1;
        }
        free(comp);
        free(stack);
    }
    {
        double *work = calloc(V, sizeof *work);
        uint32_t *mark = xmalloc((size_t)V * sizeof *mark), *list = xmalloc((size_t)V * sizeof *list);
        size_t cap = (size_t)np[V] * 4, nz = 0;
        if (!work)
            exit(1);
        M.n = V;
        M.cp = xmalloc(((size_t)V + 1) * sizeof *M.cp);
        M.ri = xmalloc(cap * sizeof *M.ri);
        M.val = xmalloc(cap * sizeof *M.val);
        for (v = 0; v < V; v++)
            mark[v] = UINT32_MAX;
        M.cp[0] = 0;
        for (v = 0; v < V; v++) {
            uint32_t cnt = 0;
            for (k = np[v]; k < np[v + 1]; k++) {
                uint32_t r = ni[k], p;
                double lrv = 0;
                for (p = np[r]; p < np[r + 1]; p++)
                    if (ni[p] == v) {
                        lrv = lv[p];
                        break;
                    }
                for (q = np[r]; q < np[r + 1]; q++) {
                    uint32_t c = ni[q];
                    if (c < v)
                        continue;
                    if (mark[c] != v) {
                        mark[c] = v;
                        work[c] = 0;
                        list[cnt++] = c;
                    }
                    work[c] += lrv * lv[q];
                }
            }
            if (anchor[v])
                work[v] += 1.0;
            qsort(list, cnt, sizeof *list, cmp_u32);
            if (nz + cnt > cap) {
                cap = 2 * (nz + cnt);
                M.ri = realloc(M.ri, cap * sizeof *M.ri);
                M.val = realloc(M.val, cap * sizeof *M.val);
                if (!M.ri || !M.val)
                    exit(1);
            }
            for (i = 0; i < cnt; i++) {
                M.ri[nz] = list[i];
                M.val[nz] = work[list[i]];
                nz++;
            }
            M.cp[v + 1] = (uint32_t)nz;
        }
        free(work);
        free(mark);
        free(list);
    }
    free(np);
    free(ni);
    free(lv);
    free(anchor);
    return M;
}

/* ||M X - B||_F / ||B||_F for row-major X and B */
static double residual(const matrix *M, const double *X, const double *B, uint32_t R)
{
    size_t total = (size_t)M->n * R, i;
    double *Y = calloc(total, sizeof *Y), num = 0, den = 0;
    uint32_t j, p, k;
    if (!Y)
        exit(1);
    for (j = 0; j < M->n; j++)
        for (p = M->cp[j]; p < M->cp[j + 1]; p++) {
            uint32_t r = M->ri[p];
            double a = M->val[p];
            for (k = 0; k < R; k++)
                Y[(size_t)r * R + k] += a * X[(size_t)j * R + k];
            if (r != j)
                for (k = 0; k < R; k++)
                    Y[(size_t)j * R + k] += a * X[(size_t)r * R + k];
        }
    for (i = 0; i < total; i++) {
        num += (Y[i] - B[i]) * (Y[i] - B[i]);
        den += B[i] * B[i];
    }
    free(Y);
    return sqrt(num / den);
}

typedef struct dmc_run {
    double sym, num, sol;
    dmc_cholesky_info info;
    int same;
} dmc_run;

/* Analyse, factor and solve with the library's Cholesky, best of reps;
 * X0 gets the first solution, run->same says whether every repetition
 * gave the same bits. */
static dmc_run run_dmc(const char *name, const matrix *M, const dmc_cholesky_options *opt,
                       const double *B, double *X, double *X0, int reps)
{
    size_t total = (size_t)M->n * NRHS;
    dmc_run r;
    int rep;
    r.sym = r.num = r.sol = 1e9;
    r.same = 1;
    memset(&r.info, 0, sizeof r.info);
    for (rep = 0; rep < reps; rep++) {
        dmc_cholesky *ch = NULL;
        dmc_error err = {0};
        double t0, t1, t2, t3;
        memcpy(X, B, total * sizeof *X);
        t0 = now();
        if (dmc_cholesky_analyze_opts(NULL, M->n, M->cp, M->ri, opt, &ch, &err) != DMC_OK)
            goto dmc_fail;
        t1 = now();
        if (dmc_cholesky_numeric(ch, M->val, &err) != DMC_OK)
            goto dmc_fail;
        t2 = now();
        if (dmc_cholesky_solve(ch, X, NRHS, &err) != DMC_OK)
            goto dmc_fail;
        t3 = now();
        if (t1 - t0 < r.sym) r.sym = t1 - t0;
        if (t2 - t1 < r.num) r.num = t2 - t1;
        if (t3 - t2 < r.sol) r.sol = t3 - t2;
        dmc_cholesky_get_info(ch, &r.info);
        dmc_cholesky_destroy(ch);
        if (rep == 0)
            memcpy(X0, X, total * sizeof *X);
        else if (memcmp(X0, X, total * sizeof *X) != 0)
            r.same = 0;
        continue;
    dmc_fail:
        fprintf(stderr, "bench_cholesky: %s: %s\n", name, err.message);
        exit(1);
    }
    return r;
}

static double rel_diff(const double *a, const double *b, size_t total)
{
    double diff = 0, norm = 0;
    size_t i;
    for (i = 0; i < total; i++) {
        diff += (a[i] - b[i]) * (a[i] - b[i]);
        norm += a[i] * a[i];
    }
    return sqrt(diff / norm);
}

static uint32_t nd_leaf = 0; /* 0: the library's default */

static void bench(const char *name, uint32_t V, const uint32_t *tri, uint32_t T)
{
    matrix M = normal_matrix(V, tri, T);
    size_t total = (size_t)V * NRHS, i;
    double *B = xmalloc(total * sizeof *B), *X = xmalloc(total * sizeof *X);
    double *X0 = xmalloc(total * sizeof *X0), *X1 = xmalloc(total * sizeof *X1);
    double c_sym = 1e9, c_num = 1e9, c_sol = 1e9;
    double diff = 0, norm = 0, res, res_nd, nd_diff;
    dmc_cholesky_options amd_opt = {DMC_CHOLESKY_ORDER_AMD, 0, 0}, nd_opt = {DMC_CHOLESKY_ORDER_ND, 0, 0};
    dmc_run amd, nd;
    long c_lnz = 0;
    int rep, ordering = -1, reps = V > 200000 ? 1 : REPS;
    uint32_t j;

    for (i = 0; i < total; i++)
        B[i] = sin(0.37 * (double)i + 0.11 * (double)(i % NRHS));
    nd_opt.nd_leaf = nd_leaf;

    /* dmc: AMD (the default), then nested dissection */
    amd = run_dmc(name, &M, &amd_opt, B, X, X0, reps);
    nd = run_dmc(name, &M, &nd_opt, B, X, X1, reps);
    res_nd = residual(&M, X1, B, NRHS);
    nd_diff = rel_diff(X0, X1, total);
    free(X1);
    res = residual(&M, X0, B, NRHS);

    /* CHOLMOD, default settings */
    {
        cholmod_common c;
        cholmod_sparse *A;
        cholmod_dense *Bc;
        cholmod_start(&c);
        A = cholmod_allocate_sparse(V, V, M.cp[V], 1, 1, -1, CHOLMOD_REAL, &c);
        Bc = cholmod_allocate_dense(V, NRHS, V, CHOLMOD_REAL, &c);
        if (!A || !Bc) {
            fprintf(stderr, "bench_cholesky: CHOLMOD allocation failed\n");
            exit(1);
        }
        for (j = 0; j <= V; j++)
            ((int *)A->p)[j] = (int)M.cp[j];
        for (i = 0; i < M.cp[V]; i++) {
            ((int *)A->i)[i] = (int)M.ri[i];
            ((double *)A->x)[i] = M.val[i];
        }
        for (j = 0; j < NRHS; j++)
            for (i = 0; i < V; i++)
                ((double *)Bc->x)[(size_t)j * V + i] = B[i * NRHS + j];
        for (rep = 0; rep < reps; rep++) {
            cholmod_factor *L;
            cholmod_dense *Xc;
            double t0, t1, t2, t3;
            t0 = now();
            L = cholmod_analyze(A, &c);
            t1 = now();
            cholmod_factorize(A, L, &c);
            t2 = now();
            Xc = cholmod_solve(CHOLMOD_A, L, Bc, &c);
            t3 = now();
            if (!L || !Xc || c.status != CHOLMOD_OK) {
                fprintf(stderr, "bench_cholesky: CHOLMOD failed (status %d)\n", c.status);
                exit(1);
            }
            if (t1 - t0 < c_sym) c_sym = t1 - t0;
            if (t2 - t1 < c_num) c_num = t2 - t1;
            if (t3 - t2 < c_sol) c_sol = t3 - t2;
            c_lnz = (long)c.lnz;
            ordering = c.method[c.selected].ordering;
            if (rep == 0)
                for (j = 0; j < NRHS; j++)
                    for (i = 0; i < V; i++) {
                        double a = ((double *)Xc->x)[(size_t)j * V + i], b = X0[i * NRHS + j];
                        diff += (a - b) * (a - b);
                        norm += a * a;
                    }
            cholmod_free_factor(&L, &c);
            cholmod_free_dense(&Xc, &c);
        }
        cholmod_free_sparse(&A, &c);
        cholmod_free_dense(&Bc, &c);
        cholmod_finish(&c);
    }
    {
        double ta = amd.sym + amd.num + amd.sol, tn = nd.sym + nd.num + nd.sol;
        double tc = c_sym + c_num + c_sol;
        int hyb = V >= DMC_CHOLESKY_ND_MIN_N; /* what DMC_CHOLESKY_ORDER_AUTO picks */
        printf("%-18s %6u %8u %9llu %9llu %9ld | %6.1f %7.1f %7.1f %7.1f | %6.1f %7.1f %7.1f %7.1f | "
               "%6.1f %7.1f %7.1f %7.1f | %5.2f %5.2f | %-3s %7.1f | %.1e %.1e %.1e %.1e %s%s\n",
               name, V, M.cp[V], (unsigned long long)amd.info.nnz_l,
               (unsigned long long)nd.info.nnz_l, c_lnz, amd.sym * 1e3, amd.num * 1e3,
               amd.sol * 1e3, ta * 1e3, nd.sym * 1e3, nd.num * 1e3, nd.sol * 1e3, tn * 1e3,
               c_sym * 1e3, c_num * 1e3, c_sol * 1e3, tc * 1e3, ta / tc, tn / tc, hyb ? "ND" : "AMD",
               (hyb ? tn : ta) * 1e3, res, res_nd,
               nd_diff, sqrt(diff / norm), amd.same && nd.same ? "same" : "DIFFER",
               ordering == CHOLMOD_AMD ? "" : ordering == CHOLMOD_METIS ? " (cholmod: metis)" : " (cholmod: other)");
    }
    fflush(stdout);
    free(B);
    free(X);
    free(X0);
    free(M.cp);
    free(M.ri);
    free(M.val);
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : "../shared/data";
    size_t max_level = argc > 2 ? (size_t)atoi(argv[2]) : 2;
    if (argc > 3)
        nd_leaf = (uint32_t)atoi(argv[3]);
    const char *names[] = {"chickenCrossing", "pcow", "pdance", "horse-gallop"};
    size_t k;
    printf("== sparse Cholesky (c/dec/cholesky.c) vs CHOLMOD: M = L^T L + A^T A of the Tutte Laplacian, "
           "solve with %d right-hand sides, best of %d, ms ==\n", NRHS, REPS);
    printf("%-18s %6s %8s %9s %9s %9s | %-31s | %-31s | %-31s | %-11s | %-11s | %s\n", "", "", "",
           "nnz(L)", "nnz(L)", "nnz(L)", "dmc_cholesky, AMD (default)", "dmc_cholesky, nested dissection",
           "CHOLMOD", "vs CHOLMOD", "hybrid", "");
    printf("%-18s %6s %8s %9s %9s %9s | %6s %7s %7s %7s | %6s %7s %7s %7s | %6s %7s %7s %7s | %5s %5s | %-3s %7s | %s\n",
           "matrix", "n", "nnz(A)", "AMD", "ND", "cholmod", "order", "factor", "solve", "total",
           "order", "factor", "solve", "total", "anlyz", "factor", "solve", "total", "AMD", "ND", "use",
           "total", "residual AMD, ND, rel. diff ND-AMD, CHOLMOD-AMD, reproducible");
    for (k = 0; k < 4 + max_level; k++) {
        char path[4096];
        dmc_animation *a = NULL;
        dmc_error err = {0};
        uint32_t V, T, *tri, level, levels = k >= 4 ? (uint32_t)(k - 3) : 0;
        char label[64];
        snprintf(path, sizeof path, "%s/seq/%s.obj", dir, k >= 4 ? "pdance" : names[k]);
        if (dmc_read_animation(path, DMC_FORMAT_OBJ, NULL, &a, &err) != DMC_OK) {
            fprintf(stderr, "bench_cholesky: %s\n", err.message);
            return 1;
        }
        V = dmc_animation_vertex_count(a);
        T = dmc_animation_triangle_count(a);
        tri = xmalloc((size_t)T * 3 * sizeof *tri);
        memcpy(tri, dmc_animation_triangles(a), (size_t)T * 3 * sizeof *tri);
        dmc_animation_destroy(a);
        for (level = 0; level < levels; level++)
            subdivide(&V, &tri, &T);
        if (levels)
            snprintf(label, sizeof label, "pdance/sub%u", levels);
        else
            snprintf(label, sizeof label, "%s", names[k]);
        bench(label, V, tri, T);
        free(tri);
    }
    return 0;
}
