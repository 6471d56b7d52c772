/*
 * cholesky.c - sparse Cholesky factorisation P A P^T = L L^T (see
 * cholesky.h for the contract).
 *
 * Pipeline:
 *   1. check the lower-triangular CSC pattern, build the symmetric
 *      adjacency graph G (both triangles, no diagonal);
 *   2. approximate minimum degree ordering on G (rows of degree above
 *      max(16, 10 sqrt n) are "dense": left out and ordered last), or, when
 *      the options ask, nested dissection (nd.c) with AMD on its leaves;
 *   3. elimination tree, postorder, column counts (Gilbert, Ng, Peyton),
 *      a second postorder that visits children by increasing column count
 *      (so that the heaviest child comes last and can join its parent);
 *   4. fundamental supernodes, relaxed amalgamation (CHOLMOD's rule: merge
 *      a supernode into its parent when the result is small or has few
 *      explicit zeros), the row structure of every supernode;
 *   5. left-looking supernodal numeric factorisation: each supernode is
 *      assembled from A, updated by the supernodes below it that touch it
 *      (C = L_d L_d^T computed by a register-blocked kernel, scattered with
 *      a relative map), then factored in place (blocked left-looking dense
 *      Cholesky of its m x w panel);
 *   6. solves with row-major right-hand sides: every inner loop runs over
 *      the right-hand sides, four at a time.
 *
 * Determinism: everything is integer and sequential except the numeric
 * kernels, whose every output is a fixed sequence of IEEE operations
 * (x -= a * b in ascending k, no FMA: the build uses -ffp-contract=off),
 * whatever the compiler vectorises. No randomness, no qsort, no hashing
 * whose iteration order depends on addresses.
 */
#include "amd.h"
#include "cholesky.h"
#include "nd.h"

#include <float.h>
#include <math.h>
#include <string.h>

struct dmc_cholesky {
    dmc_alloc alloc;
    int32_t n;
    uint32_t nnz_a;
    int32_t ndense;
    uint32_t ordering;   /* the dmc_cholesky_ordering used: AMD or ND */
    uint32_t *perm;      /* perm[k]: original index of pivot k */
    uint32_t *pinv;      /* pinv[perm[k]] = k */
    /* lower triangle of P A P^T by columns: column j holds rows >= j */
    uint32_t *cp;        /* n + 1 */
    int32_t *ci;         /* nnz_a */
    uint32_t *src;       /* nnz_a: position of the entry in the caller's arrays */
    /* supernodes */
    int32_t nsuper;
    int32_t *super;      /* nsuper + 1: first column of each supernode */
    int32_t *col2super;  /* n */
    size_t *rowptr;      /* nsuper + 1: offsets into rows */
    int32_t *rows;       /* row indices of each supernode, its own columns first */
    size_t *valptr;      /* nsuper + 1: offsets into lx */
    double *lx;          /* column-major m x w block of each supernode */
    size_t maxcsize;     /* largest update block */
    size_t maxrows;      /* largest supernode row count */
    size_t maxpack;      /* largest packed panel: max (m + 3) / 4 * 4 * w */
    uint64_t nnz_l, flops;
    int factored;
};

/* ------------------------------------------------------------------------ */
/* Trees                                                                    */
/* ------------------------------------------------------------------------ */

/* Elimination tree of P A P^T (Liu's algorithm with path compression),
 * from the graph and the permutation. */
static void etree(int32_t n, const size_t *gp, const int32_t *gi, const int32_t *perm,
                  const int32_t *pinv, int32_t *parent, int32_t *ancestor)
{
    int32_t k;
    for (k = 0; k < n; k++) {
        int32_t v = perm[k];
        size_t p;
        parent[k] = -1;
        ancestor[k] = -1;
        for (p = gp[v]; p < gp[v + 1]; p++) {
            int32_t i = pinv[gi[p]];
            while (i != -1 && i < k) {
                int32_t inext = ancestor[i];
                ancestor[i] = k;
                if (inext == -1)
                    parent[i] = k;
                i = inext;
            }
        }
    }
}

/* Postorder of a forest: roots in index order, children in the order of
 * prio (a list of all nodes; NULL: index order). */
static void postorder(int32_t n, const int32_t *parent, const int32_t *prio, int32_t *post,
                      int32_t *head, int32_t *next, int32_t *stack)
{
    int32_t j, t, k = 0;
    for (j = 0; j < n; j++)
        head[j] = -1;
    for (t = n - 1; t >= 0; t--) {
        j = prio ? prio[t] : t;
        if (parent[j] != -1) {
            next[j] = head[parent[j]];
            head[parent[j]] = j;
        }
    }
    for (j = 0; j < n; j++) {
        int32_t top = 0;
        if (parent[j] != -1)
            continue;
        stack[0] = j;
        while (top >= 0) {
            int32_t p = stack[top], i = head[p];
            if (i == -1) {
                top--;
                post[k++] = p;
            } else {
                head[p] = next[i];
                stack[++top] = i;
            }
        }
    }
}

/* Relabels perm, parent (and counts, if given) by the postorder post;
 * inv and tmp are workspaces of n. */
static void apply_postorder(int32_t n, const int32_t *post, int32_t *perm, int32_t *parent,
                            int32_t *counts, int32_t *inv, int32_t *tmp)
{
    int32_t k;
    for (k = 0; k < n; k++)
        inv[post[k]] = k;
    for (k = 0; k < n; k++)
        tmp[k] = perm[post[k]];
    memcpy(perm, tmp, (size_t)n * sizeof *perm);
    for (k = 0; k < n; k++) {
        int32_t p = parent[post[k]];
        tmp[k] = p == -1 ? -1 : inv[p];
    }
    memcpy(parent, tmp, (size_t)n * sizeof *parent);
    if (counts) {
        for (k = 0; k < n; k++)
            tmp[k] = counts[post[k]];
        memcpy(counts, tmp, (size_t)n * sizeof *counts);
    }
}

/* Column counts of L (diagonal included) for a postordered tree, by the
 * row-subtree skeleton method of Gilbert, Ng and Peyton. */
static void col_counts(int32_t n, const int32_t *parent, const size_t *gp, const int32_t *gi,
                       const int32_t *perm, const int32_t *pinv, int32_t *colcount,
                       int32_t *first, int32_t *maxfirst, int32_t *prevleaf, int32_t *ancestor)
{
    int32_t j, k;
    for (k = 0; k < n; k++) {
        first[k] = -1;
        maxfirst[k] = -1;
        prevleaf[k] = -1;
        ancestor[k] = k;
    }
    for (k = 0; k < n; k++) {
        j = k;
        colcount[j] = first[j] == -1 ? 1 : 0;
        for (; j != -1 && first[j] == -1; j = parent[j])
            first[j] = k;
    }
    for (j = 0; j < n; j++) {
        int32_t v = perm[j];
        size_t p;
        if (parent[j] != -1)
            colcount[parent[j]]--;
        for (p = gp[v]; p < gp[v + 1]; p++) {
            int32_t i = pinv[gi[p]], jprev;
            if (i <= j || first[j] <= maxfirst[i])
                continue;
            maxfirst[i] = first[j];
            jprev = prevleaf[i];
            prevleaf[i] = j;
            colcount[j]++;
            if (jprev != -1) {
                int32_t q, sn, sp;
                for (q = jprev; q != ancestor[q]; q = ancestor[q])
                    ;
                for (sn = jprev; sn != q; sn = sp) {
                    sp = ancestor[sn];
                    ancestor[sn] = q;
                }
                colcount[q]--;
            }
        }
        if (parent[j] != -1)
            ancestor[j] = parent[j];
    }
    for (j = 0; j < n; j++)
        if (parent[j] != -1)
            colcount[parent[j]] += colcount[j];
}

/* ------------------------------------------------------------------------ */
/* Analysis                                                                 */
/* ------------------------------------------------------------------------ */

static dmc_status check_pattern(uint32_t n, const uint32_t *colptr, const uint32_t *rowind,
                                dmc_error *err)
{
    uint32_t j;
    if (colptr[0] != 0)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "cholesky: colptr[0] is %u, must be 0", colptr[0]);
    for (j = 0; j < n; j++)
        if (colptr[j + 1] < colptr[j])
            return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                            "cholesky: colptr decreases: colptr[%u] = %u > colptr[%u] = %u", j,
                            colptr[j], j + 1, colptr[j + 1]);
    if (colptr[n] > DMC_CHOLESKY_MAX_NNZ_A)
        return dmc_fail(err, DMC_ERROR_TOO_LARGE,
                        "cholesky: %u entries in the lower triangle, more than the limit %u",
                        colptr[n], DMC_CHOLESKY_MAX_NNZ_A);
    for (j = 0; j < n; j++) {
        uint32_t p, b = colptr[j], e = colptr[j + 1];
        for (p = b; p < e; p++)
            if (rowind[p] >= n)
                return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                                "cholesky: row index %u out of range (n = %u) in column %u, entry %u",
                                rowind[p], n, j, p);
        if (b == e || rowind[b] > j)
            return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                            "cholesky: column %u has no diagonal entry", j);
        if (rowind[b] < j)
            return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                            "cholesky: entry %u of column %u is in row %u, above the diagonal "
                            "(give the lower triangle only)",
                            b, j, rowind[b]);
        for (p = b + 1; p < e; p++)
            if (rowind[p] <= rowind[p - 1])
                return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                                "cholesky: rows of column %u are not strictly ascending "
                                "(entry %u: row %u after row %u)",
                                j, p, rowind[p], rowind[p - 1]);
    }
    return DMC_OK;
}

void dmc_cholesky_destroy(dmc_cholesky *chol)
{
    const dmc_alloc *al;
    if (!chol)
        return;
    al = &chol->alloc;
    dmc_free(al, chol->perm);
    dmc_free(al, chol->pinv);
    dmc_free(al, chol->cp);
    dmc_free(al, chol->ci);
    dmc_free(al, chol->src);
    dmc_free(al, chol->super);
    dmc_free(al, chol->col2super);
    dmc_free(al, chol->rowptr);
    dmc_free(al, chol->rows);
    dmc_free(al, chol->valptr);
    dmc_free(al, chol->lx);
    {
        dmc_alloc copy = chol->alloc;
        dmc_free(&copy, chol);
    }
}

/* relaxed amalgamation limits (CHOLMOD's nrelax); fixed, as the results
 * depend on them */
#define RELAX_N0 4
#define RELAX_N1 16
#define RELAX_N2 48

/* Fundamental supernodes, relaxed amalgamation, the row structure of every
 * supernode and the sizes the numeric phase needs. parent and colcount are
 * in the final (postordered) labels. */
static dmc_status build_supernodes(dmc_cholesky *ch, const int32_t *parent, const int32_t *colcount,
                                   dmc_error *err)
{
    const dmc_alloc *al = &ch->alloc;
    int32_t n = ch->n, j, s, nfs = 0, ns;
    int32_t *nchild = NULL, *fs_first = NULL, *fs_parent = NULL, *nscol = NULL, *snz = NULL;
    int32_t *fmap = NULL, *nrows = NULL, *sparent = NULL, *shead = NULL, *snext = NULL;
    int32_t *mark = NULL, *runs = NULL;
    uint64_t *zeros = NULL, total_rows = 0, total_vals = 0;
    uint8_t *merged = NULL;
    dmc_status status = DMC_ERROR_OUT_OF_MEMORY;

    ALLOC(nchild, n);
    ALLOC(fs_first, (size_t)n + 1);
    ALLOC(fmap, n);
    for (j = 0; j < n; j++)
        nchild[j] = 0;
    for (j = 0; j < n; j++)
        if (parent[j] != -1)
            nchild[parent[j]]++;
    for (j = 0; j < n; j++) {
        if (!(j > 0 && parent[j - 1] == j && colcount[j - 1] == colcount[j] + 1 && nchild[j] == 1))
            fs_first[nfs++] = j;
        fmap[j] = nfs - 1;
    }
    fs_first[nfs] = n;

    ALLOC(fs_parent, nfs);
    ALLOC(nscol, nfs);
    ALLOC(snz, nfs);
    ALLOC(zeros, nfs);
    ALLOC(merged, nfs);
    for (s = 0; s < nfs; s++) {
        int32_t last = fs_first[s + 1] - 1;
        fs_parent[s] = parent[last] == -1 ? -1 : fmap[parent[last]];
        nscol[s] = fs_first[s + 1] - fs_first[s];
        snz[s] = colcount[fs_first[s]];
        zeros[s] = 0;
        merged[s] = 0;
    }
    /* relaxed amalgamation (CHOLMOD's default rule: nrelax = 4, 16, 48 and
     * zrelax = 0.8, 0.1, 0.05), in exact integer arithmetic: zeros <= size,
     * so 20 * zeros cannot overflow while size < 2^59 (larger supernodes are
     * far beyond DMC_CHOLESKY_MAX_FACTOR_ENTRIES anyway: left unmerged) */
    for (s = nfs - 2; s >= 0; s--) {
        uint64_t ncol0, ncol1, nsc, lnz0, lnz1, newzeros, totzeros, totsize;
        int merge;
        if (fs_parent[s] != s + 1)
            continue;
        ncol0 = (uint64_t)nscol[s];
        ncol1 = (uint64_t)nscol[s + 1];
        nsc = ncol0 + ncol1;
        lnz0 = (uint64_t)snz[s];
        lnz1 = (uint64_t)snz[s + 1];
        newzeros = ncol0 * (lnz1 + ncol0 - lnz0);
        totzeros = zeros[s + 1] + newzeros;
        if (nsc <= RELAX_N0 || newzeros == 0) {
            merge = 1;
        } else {
            totsize = nsc * (nsc + 1) / 2 + nsc * (lnz1 - ncol1);
            merge = totsize < ((uint64_t)1 << 59) &&
                    ((nsc <= RELAX_N1 && 10 * totzeros < 8 * totsize) ||
                     (nsc <= RELAX_N2 && 10 * totzeros < totsize) || (20 * totzeros < totsize));
        }
        if (merge) {
            zeros[s] = totzeros;
            merged[s + 1] = 1;
            snz[s] = (int32_t)(lnz1 + ncol0);
            nscol[s] = (int32_t)nsc;
        }
    }
    ns = 0;
    for (s = 0; s < nfs; s++)
        if (!merged[s])
            ns++;
    ch->nsuper = ns;
    ALLOC(ch->super, (size_t)ns + 1);
    ALLOC(ch->col2super, n);
    ALLOC(ch->rowptr, (size_t)ns + 1);
    ALLOC(ch->valptr, (size_t)ns + 1);
    ALLOC(nrows, ns);
    {
        int32_t t = 0;
        for (s = 0; s < nfs; s++)
            if (!merged[s]) {
                ch->super[t] = fs_first[s];
                nrows[t] = snz[s];
                t++;
            }
        ch->super[ns] = n;
    }
    ch->rowptr[0] = 0;
    ch->valptr[0] = 0;
    ch->maxrows = 0;
    for (s = 0; s < ns; s++) {
        int32_t w = ch->super[s + 1] - ch->super[s];
        for (j = ch->super[s]; j < ch->super[s + 1]; j++)
            ch->col2super[j] = s;
        total_rows += (uint64_t)nrows[s];
        total_vals += (uint64_t)nrows[s] * (uint64_t)w;
        if (total_vals > DMC_CHOLESKY_MAX_FACTOR_ENTRIES) {
            status = dmc_fail(err, DMC_ERROR_TOO_LARGE,
                              "cholesky: the factor needs more than %llu entries (n = %d)",
                              (unsigned long long)DMC_CHOLESKY_MAX_FACTOR_ENTRIES, n);
            goto done;
        }
        ch->rowptr[s + 1] = (size_t)total_rows;
        ch->valptr[s + 1] = (size_t)total_vals;
        if ((size_t)nrows[s] > ch->maxrows)
            ch->maxrows = (size_t)nrows[s];
        if (((size_t)nrows[s] + 3) / 4 * 4 * (size_t)w > ch->maxpack)
            ch->maxpack = ((size_t)nrows[s] + 3) / 4 * 4 * (size_t)w;
    }
    ALLOC(ch->rows, total_rows);

    /* row structure: own columns, entries of A below them, rows of the
     * children below them */
    ALLOC(sparent, ns);
    ALLOC(shead, ns);
    ALLOC(snext, ns);
    ALLOC(mark, n);
    ALLOC(runs, ch->maxrows + 1);
    for (s = 0; s < ns; s++) {
        int32_t last = ch->super[s + 1] - 1;
        sparent[s] = parent[last] == -1 ? -1 : ch->col2super[parent[last]];
        shead[s] = -1;
    }
    for (s = ns - 1; s >= 0; s--)
        if (sparent[s] != -1) {
            snext[s] = shead[sparent[s]];
            shead[sparent[s]] = s;
        }
    for (j = 0; j < n; j++)
        mark[j] = -1;
    for (s = 0; s < ns; s++) {
        int32_t f = ch->super[s], l = ch->super[s + 1], c, big = -1;
        int32_t *r = ch->rows + ch->rowptr[s];
        size_t cnt = 0, m = (size_t)nrows[s], run1, bigsize = 0, a, b, o;
        for (j = f; j < l; j++) {
            r[cnt++] = j;
            mark[j] = s;
        }
        /* the largest child's rows below s, already sorted, come first */
        for (c = shead[s]; c != -1; c = snext[c]) {
            size_t sz = ch->rowptr[c + 1] - ch->rowptr[c] - (size_t)(ch->super[c + 1] - ch->super[c]);
            if (sz > bigsize) {
                bigsize = sz;
                big = c;
            }
        }
        if (big != -1) {
            size_t q = ch->rowptr[big] + (size_t)(ch->super[big + 1] - ch->super[big]);
            for (; q < ch->rowptr[big + 1]; q++) {
                int32_t i = ch->rows[q];
                if (i >= l) {
                    if (cnt >= m)
                        goto internal;
                    mark[i] = s;
                    r[cnt++] = i;
                }
            }
        }
        run1 = cnt;
        /* then whatever the other children and A add, unsorted */
        for (c = shead[s]; c != -1; c = snext[c]) {
            size_t q, qb = ch->rowptr[c] + (size_t)(ch->super[c + 1] - ch->super[c]);
            if (c == big)
                continue;
            for (q = qb; q < ch->rowptr[c + 1]; q++) {
                int32_t i = ch->rows[q];
                if (i >= l && mark[i] != s) {
                    if (cnt >= m)
                        goto internal;
                    mark[i] = s;
                    r[cnt++] = i;
                }
            }
        }
        for (j = f; j < l; j++) {
            uint32_t p;
            for (p = ch->cp[j]; p < ch->cp[j + 1]; p++) {
                int32_t i = ch->ci[p];
                if (i >= l && mark[i] != s) {
                    if (cnt >= m)
                        goto internal;
                    mark[i] = s;
                    r[cnt++] = i;
                }
            }
        }
        if (cnt != m)
            goto internal;
        /* sort the additions, merge them with the first run */
        if (cnt > run1) {
            dmc_sort_u32((uint32_t *)(r + run1), cnt - run1); /* rows are >= 0 */
            memcpy(runs, r + (l - f), (cnt - (size_t)(l - f)) * sizeof *runs);
            a = 0;
            b = run1 - (size_t)(l - f);
            o = (size_t)(l - f);
            while (a < run1 - (size_t)(l - f) && b < cnt - (size_t)(l - f))
                r[o++] = runs[a] < runs[b] ? runs[a++] : runs[b++];
            while (a < run1 - (size_t)(l - f))
                r[o++] = runs[a++];
            while (b < cnt - (size_t)(l - f))
                r[o++] = runs[b++];
        }
    }
    /* the largest update block C = L_d(rows >= f_s) L_d(rows in s)^T */
    ch->maxcsize = 0;
    for (s = 0; s < ns; s++) {
        const int32_t *r = ch->rows + ch->rowptr[s];
        size_t m = ch->rowptr[s + 1] - ch->rowptr[s], p = (size_t)(ch->super[s + 1] - ch->super[s]);
        while (p < m) {
            int32_t t = ch->col2super[r[p]], lt = ch->super[t + 1];
            size_t p2 = p;
            while (p2 < m && r[p2] < lt)
                p2++;
            if ((p2 - p) * (m - p) > ch->maxcsize)
                ch->maxcsize = (p2 - p) * (m - p);
            p = p2;
        }
    }
    status = DMC_OK;
    goto done;
internal:
    status = dmc_fail(err, DMC_ERROR_BAD_DATA, "cholesky: internal error in the supernode structure");
    goto done;
oom:
    /* %u, as analyze and the numeric phase write it: one string in the
     * wasm, and n >= 0 prints as with %d */
    status = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "cholesky: out of memory (n = %u)",
                      (unsigned)n);
done:
    dmc_free(al, nchild);
    dmc_free(al, fs_first);
    dmc_free(al, fs_parent);
    dmc_free(al, nscol);
    dmc_free(al, snz);
    dmc_free(al, fmap);
    dmc_free(al, nrows);
    dmc_free(al, sparent);
    dmc_free(al, shead);
    dmc_free(al, snext);
    dmc_free(al, mark);
    dmc_free(al, runs);
    dmc_free(al, zeros);
    dmc_free(al, merged);
    return status;
}

dmc_status dmc_cholesky_analyze(const dmc_alloc *alloc, uint32_t n, const uint32_t *colptr,
                                const uint32_t *rowind, dmc_cholesky **out, dmc_error *err)
{
    return dmc_cholesky_analyze_opts(alloc, n, colptr, rowind, NULL, out, err);
}

dmc_status dmc_cholesky_analyze_opts(const dmc_alloc *alloc, uint32_t n, const uint32_t *colptr,
                                     const uint32_t *rowind, const dmc_cholesky_options *opt,
                                     dmc_cholesky **out, dmc_error *err)
{
    dmc_alloc local;
    const dmc_alloc *al;
    dmc_cholesky *ch = NULL;
    dmc_status status;
    size_t *gp = NULL;
    int32_t *gi = NULL, *perm = NULL, *pinv = NULL, *parent = NULL, *colcount = NULL;
    int32_t *w1 = NULL, *w2 = NULL, *w3 = NULL, *w4 = NULL, *w5 = NULL;
    uint32_t *cpos = NULL;
    int32_t nn, k;

    if (!out)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "cholesky: out is NULL");
    *out = NULL;
    if (!colptr)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "cholesky: colptr is NULL");
    if (n > DMC_CHOLESKY_MAX_N)
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "cholesky: n = %u exceeds the limit %u", n,
                        DMC_CHOLESKY_MAX_N);
    if (!rowind && colptr[n] > 0)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "cholesky: rowind is NULL");
    status = check_pattern(n, colptr, rowind, err);
    if (status != DMC_OK)
        return status;
    if (alloc) {
        local = *alloc;
    } else {
        dmc_alloc_init(&local, NULL);
    }
    ch = dmc_alloc_zeroed(&local, 1, sizeof *ch);
    if (!ch)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "cholesky: out of memory (n = %u)", n);
    ch->alloc = local;
    al = &ch->alloc;
    nn = (int32_t)n;
    ch->n = nn;
    ch->nnz_a = colptr[n];

    ALLOC(ch->perm, (size_t)n + 1);
    ALLOC(ch->pinv, (size_t)n + 1);
    ALLOC(ch->cp, (size_t)n + 1);
    ALLOC(ch->ci, ch->nnz_a);
    ALLOC(ch->src, ch->nnz_a);

    /* 1. the adjacency graph of A (both triangles, no diagonal) */
    ALLOC(gp, (size_t)n + 1);
    {
        uint32_t j, p;
        size_t total;
        for (j = 0; j <= n; j++)
            gp[j] = 0;
        for (j = 0; j < n; j++)
            for (p = colptr[j] + 1; p < colptr[j + 1]; p++) {
                gp[rowind[p] + 1]++;
                gp[j + 1]++;
            }
        for (j = 0; j < n; j++)
            gp[j + 1] += gp[j];
        total = gp[n];
        ALLOC(gi, total);
        ALLOC(w1, (size_t)n + 1);
        for (j = 0; j < n; j++)
            w1[j] = 0;
        for (j = 0; j < n; j++)
            for (p = colptr[j] + 1; p < colptr[j + 1]; p++) {
                uint32_t r = rowind[p];
                gi[gp[r] + (size_t)w1[r]++] = (int32_t)j;
                gi[gp[j] + (size_t)w1[j]++] = (int32_t)r;
            }
    }

    /* 2. fill-reducing ordering */
    ALLOC(perm, (size_t)n + 1);
    ALLOC(pinv, (size_t)n + 1);
    ALLOC(parent, (size_t)n + 1);
    ALLOC(colcount, (size_t)n + 1);
    ALLOC(w2, (size_t)n + 1);
    ALLOC(w3, (size_t)n + 1);
    ALLOC(w4, (size_t)n + 1);
    ALLOC(w5, (size_t)n + 1);
    {
        dmc_cholesky_ordering ord = opt ? opt->ordering : DMC_CHOLESKY_ORDER_AMD;
        if (ord == DMC_CHOLESKY_ORDER_AUTO)
            ord = n >= (opt->nd_min_n ? opt->nd_min_n : DMC_CHOLESKY_ND_MIN_N)
                      ? DMC_CHOLESKY_ORDER_ND
                      : DMC_CHOLESKY_ORDER_AMD;
        if (ord == DMC_CHOLESKY_ORDER_ND) {
            int32_t leaf = opt->nd_leaf && opt->nd_leaf <= (uint32_t)INT32_MAX ? (int32_t)opt->nd_leaf : 0;
            status = dmc_nd_order(al, nn, gp, gi, leaf, perm, &ch->ndense);
        } else {
            ord = DMC_CHOLESKY_ORDER_AMD;
            status = dmc_amd_order(al, nn, gp, gi, perm, &ch->ndense);
        }
        ch->ordering = (uint32_t)ord;
    }
    if (status != DMC_OK)
        goto oom;

    /* 3. elimination tree, postorder, column counts, weighted postorder */
    for (k = 0; k < nn; k++)
        pinv[perm[k]] = k;
    etree(nn, gp, gi, perm, pinv, parent, w1);
    postorder(nn, parent, NULL, w1, w2, w3, w4);
    apply_postorder(nn, w1, perm, parent, NULL, w2, w3);
    for (k = 0; k < nn; k++)
        pinv[perm[k]] = k;
    col_counts(nn, parent, gp, gi, perm, pinv, colcount, w1, w2, w3, w4);
    {
        /* nodes by increasing column count (ties by index): counting sort */
        int32_t *cnt = w1, *prio = w2, c;
        for (c = 0; c <= nn; c++)
            cnt[c] = 0;
        for (k = 0; k < nn; k++)
            cnt[colcount[k]]++;
        {
            int32_t sum = 0;
            for (c = 0; c <= nn; c++) {
                int32_t t = cnt[c];
                cnt[c] = sum;
                sum += t;
            }
        }
        for (k = 0; k < nn; k++)
            prio[cnt[colcount[k]]++] = k;
        postorder(nn, parent, prio, w3, w1, w4, w5);
        apply_postorder(nn, w3, perm, parent, colcount, w1, w2);
    }
    for (k = 0; k < nn; k++) {
        ch->perm[k] = (uint32_t)perm[k];
        ch->pinv[perm[k]] = (uint32_t)k;
        ch->nnz_l += (uint64_t)colcount[k];
        ch->flops += (uint64_t)colcount[k] * (uint64_t)colcount[k];
    }

    /* 4. the lower triangle of P A P^T by columns, with the source map */
    ALLOC(cpos, (size_t)n + 1);
    {
        uint32_t j, p;
        for (j = 0; j <= n; j++)
            ch->cp[j] = 0;
        for (j = 0; j < n; j++)
            for (p = colptr[j]; p < colptr[j + 1]; p++) {
                uint32_t a = ch->pinv[rowind[p]], b = ch->pinv[j];
                ch->cp[(a < b ? a : b) + 1]++;
            }
        for (j = 0; j < n; j++)
            ch->cp[j + 1] += ch->cp[j];
        for (j = 0; j < n; j++)
            cpos[j] = ch->cp[j];
        for (j = 0; j < n; j++)
            for (p = colptr[j]; p < colptr[j + 1]; p++) {
                uint32_t a = ch->pinv[rowind[p]], b = ch->pinv[j];
                uint32_t col = a < b ? a : b, row = a < b ? b : a, q = cpos[col]++;
                ch->ci[q] = (int32_t)row;
                ch->src[q] = p;
            }
    }

    /* 5. supernodes */
    status = build_supernodes(ch, parent, colcount, err);
    if (status != DMC_OK)
        goto fail;
    status = DMC_OK;
    *out = ch;
    ch = NULL;
    goto done;
oom:
    status = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "cholesky: out of memory (n = %u)", n);
fail:
    dmc_cholesky_destroy(ch);
    ch = NULL;
done:
    /* the temporaries came from the object's allocator, a copy of `local` */
    dmc_free(&local, gp);
    dmc_free(&local, gi);
    dmc_free(&local, perm);
    dmc_free(&local, pinv);
    dmc_free(&local, parent);
    dmc_free(&local, colcount);
    dmc_free(&local, w1);
    dmc_free(&local, w2);
    dmc_free(&local, w3);
    dmc_free(&local, w4);
    dmc_free(&local, w5);
    dmc_free(&local, cpos);
    return status;
}

/* ------------------------------------------------------------------------ */
/* Dense kernels                                                            */
/* ------------------------------------------------------------------------ */

/* The micro-kernel below computes C[i + u*ldc] = (zero ? 0 : C[i + u*ldc])
 * - sum_k A[i + k*lda] * B[u + k*ldb] for a block of rows i and columns u,
 * each entry subtracting its products one by one in ascending k. Any
 * blocking of the loops around it therefore gives the same bits.
 *
 * It is the only one: every update (a descendant's, the panel's) packs its
 * operand first. Unpacked kernels (4 x 4, 4 x 1, 1 x 4 and 1 x 1) for the
 * updates of fewer than 8 columns and the panel's blocks of four computed
 * the same bits, a little faster natively (the factorisation of pdance
 * 6.2 against 6.8 ms, about 0.5% of its decode) and no faster in the wasm
 * decode, for 1.5-1.7 KB of the wasm (0.6-0.7 KB gzipped: docs/WASM.md,
 * "Smaller: issue 25"). */

/* Packed operands: strip s of a packed m x K matrix holds rows 4s..4s+3 as
 * P[(s*K + k)*4 + t] (rows past m are zero), so that the micro-kernel reads
 * both operands contiguously. */
static void pack_strips(size_t m, size_t K, const double *A, size_t lda, double *P)
{
    size_t s, k, t, ns = (m + 3) / 4;
    for (s = 0; s < ns; s++) {
        size_t rows = m - 4 * s < 4 ? m - 4 * s : 4;
        const double *a = A + 4 * s;
        double *p = P + s * K * 4;
        if (rows == 4) {
            for (k = 0; k < K; k++, a += lda, p += 4) {
                p[0] = a[0]; p[1] = a[1]; p[2] = a[2]; p[3] = a[3];
            }
        } else {
            for (k = 0; k < K; k++, a += lda, p += 4)
                for (t = 0; t < 4; t++)
                    p[t] = t < rows ? a[t] : 0.0;
        }
    }
}

/* The 4 x 4 micro-kernel on packed strips a and b; stores the mr x nc
 * top-left part of the block (the rest is padding). */
static void micro_packed(size_t K, const double *restrict a, const double *restrict b,
                         double *restrict c, size_t ldc, size_t mr, size_t nc, int zero)
{
    double x00, x01, x02, x03, x10, x11, x12, x13;
    double x20, x21, x22, x23, x30, x31, x32, x33;
    double t[16];
    size_t k, i, u;
    if (zero) {
        x00 = x01 = x02 = x03 = x10 = x11 = x12 = x13 = 0.0;
        x20 = x21 = x22 = x23 = x30 = x31 = x32 = x33 = 0.0;
    } else if (mr == 4 && nc == 4) {
        const double *c0 = c, *c1 = c + ldc, *c2 = c + 2 * ldc, *c3 = c + 3 * ldc;
        x00 = c0[0]; x01 = c0[1]; x02 = c0[2]; x03 = c0[3];
        x10 = c1[0]; x11 = c1[1]; x12 = c1[2]; x13 = c1[3];
        x20 = c2[0]; x21 = c2[1]; x22 = c2[2]; x23 = c2[3];
        x30 = c3[0]; x31 = c3[1]; x32 = c3[2]; x33 = c3[3];
    } else {
        for (u = 0; u < 4; u++)
            for (i = 0; i < 4; i++)
                t[u * 4 + i] = (i < mr && u < nc) ? c[i + u * ldc] : 0.0;
        x00 = t[0]; x01 = t[1]; x02 = t[2]; x03 = t[3];
        x10 = t[4]; x11 = t[5]; x12 = t[6]; x13 = t[7];
        x20 = t[8]; x21 = t[9]; x22 = t[10]; x23 = t[11];
        x30 = t[12]; x31 = t[13]; x32 = t[14]; x33 = t[15];
    }
    for (k = 0; k < K; k++, a += 4, b += 4) {
        double a0 = a[0], a1 = a[1], a2 = a[2], a3 = a[3];
        double b0 = b[0], b1 = b[1], b2 = b[2], b3 = b[3];
        x00 -= a0 * b0; x01 -= a1 * b0; x02 -= a2 * b0; x03 -= a3 * b0;
        x10 -= a0 * b1; x11 -= a1 * b1; x12 -= a2 * b1; x13 -= a3 * b1;
        x20 -= a0 * b2; x21 -= a1 * b2; x22 -= a2 * b2; x23 -= a3 * b2;
        x30 -= a0 * b3; x31 -= a1 * b3; x32 -= a2 * b3; x33 -= a3 * b3;
    }
    if (mr == 4 && nc == 4) {
        double *c0 = c, *c1 = c + ldc, *c2 = c + 2 * ldc, *c3 = c + 3 * ldc;
        c0[0] = x00; c0[1] = x01; c0[2] = x02; c0[3] = x03;
        c1[0] = x10; c1[1] = x11; c1[2] = x12; c1[3] = x13;
        c2[0] = x20; c2[1] = x21; c2[2] = x22; c2[3] = x23;
        c3[0] = x30; c3[1] = x31; c3[2] = x32; c3[3] = x33;
    } else {
        t[0] = x00; t[1] = x01; t[2] = x02; t[3] = x03;
        t[4] = x10; t[5] = x11; t[6] = x12; t[7] = x13;
        t[8] = x20; t[9] = x21; t[10] = x22; t[11] = x23;
        t[12] = x30; t[13] = x31; t[14] = x32; t[15] = x33;
        for (u = 0; u < nc; u++)
            for (i = 0; i < mr; i++)
                c[i + u * ldc] = t[u * 4 + i];
    }
}

/* C -= A A_n^T (C = -A A_n^T when zero), A packed (P, m rows) and A_n its
 * first n rows, for the lower block trapezoid of the m x n matrix C: the
 * 4 x 4 blocks (i, j) with j < i + 4 (entries above the diagonal of the
 * diagonal blocks are computed too, and never read). The update C = -L_d
 * L_d^T of a descendant, and the panel's. */
static void gemm_lower_packed(size_t m, size_t n, size_t K, const double *P, double *C,
                              size_t ldc, int zero)
{
    size_t i, j;
    for (i = 0; i < m; i += 4) {
        size_t mr = m - i < 4 ? m - i : 4, jend = i + 4 < n ? i + 4 : n;
        const double *a = P + i * K;
        for (j = 0; j < jend; j += 4)
            micro_packed(K, a, P + j * K, C + i + j * ldc, ldc, mr, jend - j < 4 ? jend - j : 4,
                         zero);
    }
}

/* y[r] -= x[r] * a for r < len */
static void axpy_sub(double *restrict y, const double *restrict x, double a, size_t len)
{
    size_t r;
    for (r = 0; r + 4 <= len; r += 4) {
        y[r] -= x[r] * a; y[r + 1] -= x[r + 1] * a;
        y[r + 2] -= x[r + 2] * a; y[r + 3] -= x[r + 3] * a;
    }
    for (; r < len; r++)
        y[r] -= x[r] * a;
}

static void scale(double *y, double a, size_t len)
{
    size_t r;
    for (r = 0; r + 4 <= len; r += 4) {
        y[r] *= a; y[r + 1] *= a; y[r + 2] *= a; y[r + 3] *= a;
    }
    for (; r < len; r++)
        y[r] *= a;
}

/* Dense Cholesky of an m x w panel (column-major, leading dimension m) whose
 * top w x w block is the diagonal block: left-looking by blocks of PANEL_NB
 * columns, each factored by blocks of four. Every entry receives its
 * updates in ascending column order. pack holds (m + 3) / 4 * 4 * w doubles.
 * Returns -1, or the local column whose pivot is not positive (then *pivot
 * is its value). */
#define PANEL_NB 32
static int32_t panel_factor(double *L, size_t m, int32_t w, double *pack, double *pivot)
{
    size_t cb, W = (size_t)w;
    for (cb = 0; cb < W; cb += PANEL_NB) {
        size_t bw = W - cb < PANEL_NB ? W - cb : PANEL_NB, sb;
        if (cb > 0) {
            pack_strips(m - cb, cb, L + cb, m, pack);
            gemm_lower_packed(m - cb, bw, cb, pack, L + cb + cb * m, m, 0);
        }
        for (sb = cb; sb < cb + bw; sb += 4) {
            size_t sw = cb + bw - sb < 4 ? cb + bw - sb : 4, u, u2;
            if (sb > cb) {
                pack_strips(m - sb, sb - cb, L + sb + cb * m, m, pack);
                gemm_lower_packed(m - sb, sw, sb - cb, pack, L + sb + sb * m, m, 0);
            }
            for (u = 0; u < sw; u++) {
                size_t c = sb + u;
                double *col = L + c * m, d;
                for (u2 = 0; u2 < u; u2++) {
                    const double *col2 = L + (sb + u2) * m;
                    axpy_sub(col + c, col2 + c, col2[c], m - c);
                }
                d = col[c];
                if (!(d > 0.0) || d > DBL_MAX) {
                    *pivot = d;
                    return (int32_t)c;
                }
                d = sqrt(d);
                col[c] = d;
                scale(col + c + 1, 1.0 / d, m - c - 1);
            }
        }
    }
    return -1;
}

/* ------------------------------------------------------------------------ */
/* Numeric factorisation                                                    */
/* ------------------------------------------------------------------------ */

dmc_status dmc_cholesky_numeric(dmc_cholesky *ch, const double *values, dmc_error *err)
{
    const dmc_alloc *al;
    int32_t *map = NULL, *head = NULL, *next = NULL, *rel = NULL;
    size_t *pos = NULL;
    double *cw = NULL, *pack = NULL;
    dmc_status status;
    int32_t s, ns;
    uint32_t p;

    if (!ch)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "cholesky: object is NULL");
    ch->factored = 0;
    if (!values && ch->nnz_a > 0)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "cholesky: values is NULL");
    for (p = 0; p < ch->nnz_a; p++)
        if (!isfinite(values[p]))
            return dmc_fail(err, DMC_ERROR_BAD_DATA, "cholesky: value %u is not finite (%g)", p,
                            values[p]);
    al = &ch->alloc;
    ns = ch->nsuper;
    if (!ch->lx)
        ALLOC(ch->lx, ch->valptr[ns]);
    ALLOC(map, (size_t)ch->n + 1);
    ALLOC(head, (size_t)ns + 1);
    ALLOC(next, (size_t)ns + 1);
    ALLOC(pos, (size_t)ns + 1);
    ALLOC(rel, ch->maxrows + 1);
    ALLOC(cw, ch->maxcsize + 1);
    ALLOC(pack, ch->maxpack + 1);
    for (s = 0; s < ns; s++)
        head[s] = -1;

    for (s = 0; s < ns; s++) {
        const int32_t f = ch->super[s], l = ch->super[s + 1];
        const int32_t *rs = ch->rows + ch->rowptr[s];
        const size_t ms = ch->rowptr[s + 1] - ch->rowptr[s];
        double *Ls = ch->lx + ch->valptr[s], pivot = 0.0;
        int32_t j, d, dnext, bad;
        size_t k;

        for (k = 0; k < ms; k++)
            map[rs[k]] = (int32_t)k;
        memset(Ls, 0, ms * (size_t)(l - f) * sizeof *Ls);
        for (j = f; j < l; j++) {
            double *col = Ls + (size_t)(j - f) * ms;
            uint32_t q;
            for (q = ch->cp[j]; q < ch->cp[j + 1]; q++)
                col[map[ch->ci[q]]] = values[ch->src[q]];
        }
        /* updates from the descendants that touch s */
        for (d = head[s]; d != -1; d = dnext) {
            const int32_t *rd = ch->rows + ch->rowptr[d];
            const size_t md = ch->rowptr[d + 1] - ch->rowptr[d];
            const size_t wd = (size_t)(ch->super[d + 1] - ch->super[d]);
            const double *Ld = ch->lx + ch->valptr[d];
            size_t p1 = pos[d], p2 = p1, n1, n2, ii, jj;
            dnext = next[d];
            while (p2 < md && rd[p2] < l)
                p2++;
            n1 = p2 - p1;
            n2 = md - p1;
            for (ii = 0; ii < n2; ii++)
                rel[ii] = map[rd[p1 + ii]];
            pack_strips(n2, wd, Ld + p1, md, pack);
            gemm_lower_packed(n2, n1, wd, pack, cw, n2, 1);
            for (jj = 0; jj < n1; jj++) {
                double *t = Ls + (size_t)(rd[p1 + jj] - f) * ms;
                const double *c = cw + jj * n2;
                for (ii = jj; ii < n2; ii++)
                    t[rel[ii]] += c[ii];
            }
            pos[d] = p2;
            if (p2 < md) {
                int32_t t = ch->col2super[rd[p2]];
                next[d] = head[t];
                head[t] = d;
            }
        }
        bad = panel_factor(Ls, ms, l - f, pack, &pivot);
        if (bad >= 0) {
            status = dmc_fail(err, DMC_ERROR_BAD_DATA,
                              "cholesky: the matrix is not positive definite: pivot %g at column "
                              "%u (step %d of the elimination)",
                              pivot, ch->perm[f + bad], f + bad);
            goto done;
        }
        if (ms > (size_t)(l - f)) {
            int32_t t = ch->col2super[rs[l - f]];
            pos[s] = (size_t)(l - f);
            next[s] = head[t];
            head[t] = s;
        }
    }
    ch->factored = 1;
    status = DMC_OK;
    goto done;
oom:
    status = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "cholesky: out of memory (n = %u)",
                      (unsigned)ch->n);
done:
    dmc_free(al, map);
    dmc_free(al, head);
    dmc_free(al, next);
    dmc_free(al, pos);
    dmc_free(al, rel);
    dmc_free(al, cw);
    dmc_free(al, pack);
    return status;
}

dmc_status dmc_cholesky_factor(const dmc_alloc *alloc, uint32_t n, const uint32_t *colptr,
                               const uint32_t *rowind, const double *values,
                               dmc_cholesky **out, dmc_error *err)
{
    dmc_cholesky *ch = NULL;
    dmc_status status;
    if (!out)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "cholesky: out is NULL");
    *out = NULL;
    if (!values && colptr && colptr[n] > 0)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "cholesky: values is NULL");
    status = dmc_cholesky_analyze(alloc, n, colptr, rowind, &ch, err);
    if (status != DMC_OK)
        return status;
    status = dmc_cholesky_numeric(ch, values, err);
    if (status != DMC_OK) {
        dmc_cholesky_destroy(ch);
        return status;
    }
    *out = ch;
    return DMC_OK;
}

/* ------------------------------------------------------------------------ */
/* Solves                                                                   */
/* ------------------------------------------------------------------------ */

/* x_t[j] -= sum_{k<K} l[t + k*ldl] * y[k*R + j] for four rows x_t, j < R */
static void rows_sub4(size_t R, size_t K, const double *restrict l, size_t ldl,
                      const double *restrict y, double *restrict x0, double *restrict x1,
                      double *restrict x2, double *restrict x3)
{
    size_t j, k;
    for (j = 0; j + 4 <= R; j += 4) {
        double a00 = x0[j], a01 = x0[j + 1], a02 = x0[j + 2], a03 = x0[j + 3];
        double a10 = x1[j], a11 = x1[j + 1], a12 = x1[j + 2], a13 = x1[j + 3];
        double a20 = x2[j], a21 = x2[j + 1], a22 = x2[j + 2], a23 = x2[j + 3];
        double a30 = x3[j], a31 = x3[j + 1], a32 = x3[j + 2], a33 = x3[j + 3];
        const double *lk = l, *yk = y + j;
        for (k = 0; k < K; k++, lk += ldl, yk += R) {
            double l0 = lk[0], l1 = lk[1], l2 = lk[2], l3 = lk[3];
            double y0 = yk[0], y1 = yk[1], y2 = yk[2], y3 = yk[3];
            a00 -= l0 * y0; a01 -= l0 * y1; a02 -= l0 * y2; a03 -= l0 * y3;
            a10 -= l1 * y0; a11 -= l1 * y1; a12 -= l1 * y2; a13 -= l1 * y3;
            a20 -= l2 * y0; a21 -= l2 * y1; a22 -= l2 * y2; a23 -= l2 * y3;
            a30 -= l3 * y0; a31 -= l3 * y1; a32 -= l3 * y2; a33 -= l3 * y3;
        }
        x0[j] = a00; x0[j + 1] = a01; x0[j + 2] = a02; x0[j + 3] = a03;
        x1[j] = a10; x1[j + 1] = a11; x1[j + 2] = a12; x1[j + 3] = a13;
        x2[j] = a20; x2[j + 1] = a21; x2[j + 2] = a22; x2[j + 3] = a23;
        x3[j] = a30; x3[j + 1] = a31; x3[j + 2] = a32; x3[j + 3] = a33;
    }
    for (; j < R; j++) {
        double a0 = x0[j], a1 = x1[j], a2 = x2[j], a3 = x3[j];
        const double *lk = l, *yk = y + j;
        for (k = 0; k < K; k++, lk += ldl, yk += R) {
            a0 -= lk[0] * yk[0]; a1 -= lk[1] * yk[0]; a2 -= lk[2] * yk[0]; a3 -= lk[3] * yk[0];
        }
        x0[j] = a0; x1[j] = a1; x2[j] = a2; x3[j] = a3;
    }
}

/* x[j] -= sum_{k<K} l[k*ldl] * y[k*R + j] for one row x */
static void row_sub1(size_t R, size_t K, const double *restrict l, size_t ldl,
                     const double *restrict y, double *restrict x)
{
    size_t j, k;
    for (j = 0; j + 4 <= R; j += 4) {
        double a0 = x[j], a1 = x[j + 1], a2 = x[j + 2], a3 = x[j + 3];
        const double *lk = l, *yk = y + j;
        for (k = 0; k < K; k++, lk += ldl, yk += R) {
            double l0 = lk[0];
            a0 -= l0 * yk[0]; a1 -= l0 * yk[1]; a2 -= l0 * yk[2]; a3 -= l0 * yk[3];
        }
        x[j] = a0; x[j + 1] = a1; x[j + 2] = a2; x[j + 3] = a3;
    }
    for (; j < R; j++) {
        double a0 = x[j];
        const double *lk = l, *yk = y + j;
        for (k = 0; k < K; k++, lk += ldl, yk += R)
            a0 -= lk[0] * yk[0];
        x[j] = a0;
    }
}

/* x_t[j] -= sum_{k in [k0, m)} l_t[k] * X[rows[k]*R + j] for four rows x_t
 * (columns l_t of L), j < R: the backward solve's gathers */
static void gather_sub4(size_t R, size_t k0, size_t m, const int32_t *rows, const double *l0,
                        const double *l1, const double *l2, const double *l3,
                        const double *X, double *x0, double *x1, double *x2, double *x3)
{
    size_t j, k;
    for (j = 0; j + 4 <= R; j += 4) {
        double a00 = x0[j], a01 = x0[j + 1], a02 = x0[j + 2], a03 = x0[j + 3];
        double a10 = x1[j], a11 = x1[j + 1], a12 = x1[j + 2], a13 = x1[j + 3];
        double a20 = x2[j], a21 = x2[j + 1], a22 = x2[j + 2], a23 = x2[j + 3];
        double a30 = x3[j], a31 = x3[j + 1], a32 = x3[j + 2], a33 = x3[j + 3];
        for (k = k0; k < m; k++) {
            const double *yk = X + (size_t)rows[k] * R + j;
            double y0 = yk[0], y1 = yk[1], y2 = yk[2], y3 = yk[3];
            double c0 = l0[k], c1 = l1[k], c2 = l2[k], c3 = l3[k];
            a00 -= c0 * y0; a01 -= c0 * y1; a02 -= c0 * y2; a03 -= c0 * y3;
            a10 -= c1 * y0; a11 -= c1 * y1; a12 -= c1 * y2; a13 -= c1 * y3;
            a20 -= c2 * y0; a21 -= c2 * y1; a22 -= c2 * y2; a23 -= c2 * y3;
            a30 -= c3 * y0; a31 -= c3 * y1; a32 -= c3 * y2; a33 -= c3 * y3;
        }
        x0[j] = a00; x0[j + 1] = a01; x0[j + 2] = a02; x0[j + 3] = a03;
        x1[j] = a10; x1[j + 1] = a11; x1[j + 2] = a12; x1[j + 3] = a13;
        x2[j] = a20; x2[j + 1] = a21; x2[j + 2] = a22; x2[j + 3] = a23;
        x3[j] = a30; x3[j + 1] = a31; x3[j + 2] = a32; x3[j + 3] = a33;
    }
    for (; j < R; j++) {
        double a0 = x0[j], a1 = x1[j], a2 = x2[j], a3 = x3[j];
        for (k = k0; k < m; k++) {
            double y0 = X[(size_t)rows[k] * R + j];
            a0 -= l0[k] * y0; a1 -= l1[k] * y0; a2 -= l2[k] * y0; a3 -= l3[k] * y0;
        }
        x0[j] = a0; x1[j] = a1; x2[j] = a2; x3[j] = a3;
    }
}

static void gather_sub1(size_t R, size_t k0, size_t m, const int32_t *rows, const double *l0,
                        const double *X, double *x0)
{
    size_t j, k;
    for (j = 0; j + 4 <= R; j += 4) {
        double a0 = x0[j], a1 = x0[j + 1], a2 = x0[j + 2], a3 = x0[j + 3];
        for (k = k0; k < m; k++) {
            const double *yk = X + (size_t)rows[k] * R + j;
            double c0 = l0[k];
            a0 -= c0 * yk[0]; a1 -= c0 * yk[1]; a2 -= c0 * yk[2]; a3 -= c0 * yk[3];
        }
        x0[j] = a0; x0[j + 1] = a1; x0[j + 2] = a2; x0[j + 3] = a3;
    }
    for (; j < R; j++) {
        double a0 = x0[j];
        for (k = k0; k < m; k++)
            a0 -= l0[k] * X[(size_t)rows[k] * R + j];
        x0[j] = a0;
    }
}

/* L Y = B, supernode by supernode */
static void solve_forward(const dmc_cholesky *ch, double *X, size_t R)
{
    int32_t s;
    for (s = 0; s < ch->nsuper; s++) {
        const size_t f = (size_t)ch->super[s], w = (size_t)ch->super[s + 1] - f;
        const size_t m = ch->rowptr[s + 1] - ch->rowptr[s];
        const int32_t *rows = ch->rows + ch->rowptr[s];
        const double *L = ch->lx + ch->valptr[s];
        double *Y = X + f * R;
        size_t c, k;
        /* the diagonal block, a row at a time: y_c = (b_c - sum_{k<c} L_ck
         * y_k) / L_cc, k ascending. Four rows at a time (rows_sub4 for k
         * below the block of four, then axpy_sub inside it) subtracted the
         * same products in the same order, so the same bits, and measured
         * no faster in the wasm decode, for 0.4 KB of the wasm (docs/WASM.md) */
        for (c = 0; c < w; c++) {
            double *yc = Y + c * R;
            row_sub1(R, c, L + c, m, Y, yc);
            scale(yc, 1.0 / L[c + c * m], R);
        }
        /* the rows below, four at a time */
        for (k = w; k + 4 <= m; k += 4)
            rows_sub4(R, w, L + k, m, Y, X + (size_t)rows[k] * R, X + (size_t)rows[k + 1] * R,
                      X + (size_t)rows[k + 2] * R, X + (size_t)rows[k + 3] * R);
        for (; k < m; k++)
            row_sub1(R, w, L + k, m, Y, X + (size_t)rows[k] * R);
    }
}

/* L^T X = Y, supernode by supernode from the last */
static void solve_backward(const dmc_cholesky *ch, double *X, size_t R)
{
    int32_t s;
    for (s = ch->nsuper - 1; s >= 0; s--) {
        const size_t f = (size_t)ch->super[s], w = (size_t)ch->super[s + 1] - f;
        const size_t m = ch->rowptr[s + 1] - ch->rowptr[s];
        const int32_t *rows = ch->rows + ch->rowptr[s];
        const double *L = ch->lx + ch->valptr[s];
        double *Y = X + f * R;
        size_t c = w;
        /* four columns at a time from the last: x_c -= sum_{k > c} L_kc x_k */
        while (c >= 4) {
            size_t c0 = c - 4, t, t2;
            const double *l[4];
            double *x[4];
            for (t = 0; t < 4; t++) {
                l[t] = L + (c0 + t) * m;
                x[t] = Y + (c0 + t) * R;
            }
            gather_sub4(R, c0 + 4, m, rows, l[0], l[1], l[2], l[3], X, x[0], x[1], x[2], x[3]);
            for (t = 4; t-- > 0;) {
                for (t2 = t + 1; t2 < 4; t2++)
                    axpy_sub(x[t], x[t2], l[t][c0 + t2], R);
                scale(x[t], 1.0 / l[t][c0 + t], R);
            }
            c = c0;
        }
        while (c > 0) {
            const double *l0;
            c--;
            l0 = L + c * m;
            gather_sub1(R, c + 1, m, rows, l0, X, Y + c * R);
            scale(Y + c * R, 1.0 / l0[c], R);
        }
    }
}

/* x_new[k] = x_old[q[k]] for rows of R doubles, in place by cycles */
static void permute_rows(double *x, size_t R, const uint32_t *q, int32_t n, uint8_t *mark,
                         double *tmp)
{
    int32_t s;
    memset(mark, 0, (size_t)n);
    for (s = 0; s < n; s++) {
        int32_t k = s;
        if (mark[s])
            continue;
        if ((int32_t)q[s] == s) {
            mark[s] = 1;
            continue;
        }
        memcpy(tmp, x + (size_t)s * R, R * sizeof *tmp);
        for (;;) {
            int32_t from = (int32_t)q[k];
            mark[k] = 1;
            if (from == s) {
                memcpy(x + (size_t)k * R, tmp, R * sizeof *tmp);
                break;
            }
            memcpy(x + (size_t)k * R, x + (size_t)from * R, R * sizeof *tmp);
            k = from;
        }
    }
}

dmc_status dmc_cholesky_solve(dmc_cholesky *ch, double *x, uint32_t nrhs, dmc_error *err)
{
    const dmc_alloc *al;
    uint8_t *mark = NULL;
    double *tmp = NULL;
    size_t total;
    if (!ch)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "cholesky: object is NULL");
    if (!ch->factored)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "cholesky: the matrix is not factored");
    if (ch->n == 0 || nrhs == 0)
        return DMC_OK;
    if (!x)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "cholesky: x is NULL");
    if (!dmc_mul_size((size_t)ch->n, (size_t)nrhs, &total) ||
        !dmc_mul_size(total, sizeof(double), &total))
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "cholesky: n = %d times nrhs = %u overflows",
                        ch->n, nrhs);
    al = &ch->alloc;
    mark = dmc_alloc_array(al, (size_t)ch->n, 1);
    tmp = dmc_alloc_array(al, nrhs, sizeof *tmp);
    if (!mark || !tmp) {
        dmc_free(al, mark);
        dmc_free(al, tmp);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "cholesky: out of memory (nrhs = %u)", nrhs);
    }
    permute_rows(x, nrhs, ch->perm, ch->n, mark, tmp);
    solve_forward(ch, x, nrhs);
    solve_backward(ch, x, nrhs);
    permute_rows(x, nrhs, ch->pinv, ch->n, mark, tmp);
    dmc_free(al, mark);
    dmc_free(al, tmp);
    return DMC_OK;
}

/* ------------------------------------------------------------------------ */
/* Accessors                                                                */
/* ------------------------------------------------------------------------ */

uint64_t dmc_cholesky_factor_nnz(const dmc_cholesky *chol)
{
    return chol ? chol->nnz_l : 0;
}

void dmc_cholesky_get_info(const dmc_cholesky *chol, dmc_cholesky_info *info)
{
    if (!info)
        return;
    memset(info, 0, sizeof *info);
    if (!chol)
        return;
    info->n = (uint32_t)chol->n;
    info->supernodes = (uint32_t)chol->nsuper;
    info->nnz_a = chol->nnz_a;
    info->nnz_l = chol->nnz_l;
    info->stored = chol->valptr ? (uint64_t)chol->valptr[chol->nsuper] : 0;
    info->flops = chol->flops;
    info->dense = (uint32_t)chol->ndense;
    info->ordering = chol->ordering;
}

const uint32_t *dmc_cholesky_permutation(const dmc_cholesky *chol)
{
    return chol ? chol->perm : NULL;
}
