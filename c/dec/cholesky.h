/*
 * cholesky.h - sparse Cholesky factorisation of symmetric positive definite
 * matrices, P A P^T = L L^T, for the decoder's Laplacian normal-matrix
 * solves. Internal, not part of the public interface.
 *
 * Portable C99 with bit-identical results on every platform (native and
 * WebAssembly): the ordering is integer-only and deterministic (no
 * randomness, no dependence on qsort or hash-table iteration order), the
 * numeric work is done in a fixed operation order without BLAS, threads or
 * libm (sqrt excepted), and the build forbids FMA contraction. The same
 * inputs therefore give the same bits everywhere.
 *
 * Algorithms (see c/dec/cholesky.c for details):
 *   - approximate minimum degree ordering (Amestoy, Davis and Duff's AMD,
 *     with aggressive absorption and dense-row postponement), written anew;
 *     or, on request (dmc_cholesky_analyze_opts), nested dissection
 *     (c/dec/nd.c: multilevel vertex separators, AMD on the leaves);
 *   - elimination tree, postorder (children by increasing column count),
 *     column counts (Gilbert, Ng and Peyton);
 *   - fundamental supernodes merged into relaxed supernodes;
 *   - left-looking supernodal numeric factorisation with register-blocked
 *     dense kernels;
 *   - supernodal forward and backward solves that process all right-hand
 *     sides in their innermost loop.
 *
 * Limits: n <= DMC_CHOLESKY_MAX_N, nnz(lower triangle of A) <=
 * DMC_CHOLESKY_MAX_NNZ_A, and the factor's supernodal storage (nnz(L) plus
 * the explicit zeros of relaxed supernodes and the unused upper triangles of
 * their diagonal blocks) <= DMC_CHOLESKY_MAX_FACTOR_ENTRIES, i.e. 16 GiB of
 * doubles. Larger problems give DMC_ERROR_TOO_LARGE before the factor is
 * allocated.
 *
 * Memory: every allocation goes through the allocator given to
 * dmc_cholesky_analyze / dmc_cholesky_factor (NULL: malloc/free), which
 * must outlive the object.
 *
 * Threads: an object may be used by one thread at a time.
 * dmc_cholesky_solve allocates its own O(n + nrhs) scratch per call and
 * does not modify the object, so concurrent solves on one factored object
 * are safe; analyse/numeric/destroy are not.
 */
#ifndef DMC_CHOLESKY_H
#define DMC_CHOLESKY_H

#include "internal.h"

#include <stdint.h>

#define DMC_CHOLESKY_MAX_N ((uint32_t)1 << 30)
#define DMC_CHOLESKY_MAX_NNZ_A ((uint32_t)1 << 30)
#define DMC_CHOLESKY_MAX_FACTOR_ENTRIES ((uint64_t)1 << 31)

typedef struct dmc_cholesky dmc_cholesky;

/* Figures about a factorisation, for benchmarks and tests. */
typedef struct dmc_cholesky_info {
    uint32_t n;            /* order of the matrix */
    uint32_t supernodes;   /* number of (relaxed) supernodes */
    uint64_t nnz_a;        /* entries of the lower triangle of A, diagonal included */
    uint64_t nnz_l;        /* entries of L, diagonal included (no explicit zeros) */
    uint64_t stored;       /* doubles stored for L (supernodal blocks) */
    uint64_t flops;        /* sum over columns of colcount^2: about the factor's flops */
    uint32_t dense;        /* rows postponed to the end of the ordering as dense */
    uint32_t ordering;     /* the dmc_cholesky_ordering used: AMD or ND */
} dmc_cholesky_info;

/* Fill-reducing orderings. AMD is the default, the one every decoder of the
 * current format uses: another ordering gives other rounding, hence other
 * decoded bits, and other info.flops, which the decoder's and encoder's
 * factor-cost checks read. Values other than these mean AMD. */
typedef enum dmc_cholesky_ordering {
    DMC_CHOLESKY_ORDER_AMD = 0,  /* approximate minimum degree (amd.h) */
    DMC_CHOLESKY_ORDER_ND = 1,   /* nested dissection, AMD on its leaves (nd.h) */
    DMC_CHOLESKY_ORDER_AUTO = 2  /* ND from nd_min_n vertices up, AMD below */
} dmc_cholesky_ordering;

/* AUTO's default size from which nested dissection is used: on the
 * subdivided pdance meshes ND's ordering costs more than its factor and
 * solve save below about 200k vertices (bench_cholesky). */
#define DMC_CHOLESKY_ND_MIN_N 200000u

typedef struct dmc_cholesky_options {
    dmc_cholesky_ordering ordering;
    uint32_t nd_leaf;  /* ND: parts of at most this many vertices go to AMD (0: nd.h's default) */
    uint32_t nd_min_n; /* AUTO: ND for n >= nd_min_n (0: DMC_CHOLESKY_ND_MIN_N) */
} dmc_cholesky_options;

/* Factors the n x n SPD matrix given by its LOWER triangle in compressed
 * sparse column form: colptr[n+1] (colptr[0] = 0, non-decreasing), rowind[nnz]
 * with nnz = colptr[n], rows strictly ascending within each column, every
 * row >= its column and < n, the diagonal present (it is then the first
 * entry of its column), and values[nnz] finite. n = 0 is accepted (an empty
 * system). Computes a fill-reducing ordering, the symbolic factorisation and
 * the numeric factor P A P^T = L L^T. The arrays are not retained.
 * Errors: DMC_ERROR_INVALID_ARGUMENT (NULL pointer, bad structure: the message
 * names the column and entry), DMC_ERROR_BAD_DATA (a value is not finite, or
 * the matrix is not positive definite: the message names the original column
 * whose pivot was not positive), DMC_ERROR_TOO_LARGE (beyond the limits
 * above), DMC_ERROR_OUT_OF_MEMORY. On error *out is NULL and nothing is
 * leaked. */
dmc_status dmc_cholesky_factor(const dmc_alloc *alloc, uint32_t n, const uint32_t *colptr,
                               const uint32_t *rowind, const double *values,
                               dmc_cholesky **out, dmc_error *err);

/* The symbolic part only: ordering, elimination tree, supernodes and the
 * structure of L, for the pattern (colptr, rowind), checked as above. The
 * object can then be factored (and refactored) with dmc_cholesky_numeric
 * for any values with that pattern. */
dmc_status dmc_cholesky_analyze(const dmc_alloc *alloc, uint32_t n, const uint32_t *colptr,
                                const uint32_t *rowind, dmc_cholesky **out, dmc_error *err);

/* dmc_cholesky_analyze with a choice of ordering; opt NULL: the defaults
 * (AMD), exactly dmc_cholesky_analyze. */
dmc_status dmc_cholesky_analyze_opts(const dmc_alloc *alloc, uint32_t n, const uint32_t *colptr,
                                     const uint32_t *rowind, const dmc_cholesky_options *opt,
                                     dmc_cholesky **out, dmc_error *err);

/* Numeric factorisation of values[nnz], laid out as the pattern given to
 * dmc_cholesky_analyze. Errors: DMC_ERROR_INVALID_ARGUMENT, DMC_ERROR_BAD_DATA
 * (non-finite value, not positive definite), DMC_ERROR_OUT_OF_MEMORY; the
 * object then holds no factor (solves are refused) until a numeric
 * factorisation succeeds. */
dmc_status dmc_cholesky_numeric(dmc_cholesky *chol, const double *values, dmc_error *err);

/* Solves A X = B in place for nrhs right-hand sides stored row-major:
 * x[i * nrhs + j] is row i of column j. Allocates O(n + nrhs) scratch per
 * call through the object's allocator and leaves the object unchanged.
 * Errors: DMC_ERROR_INVALID_ARGUMENT (NULL, not factored), DMC_ERROR_TOO_LARGE
 * (n * nrhs overflows), DMC_ERROR_OUT_OF_MEMORY; x is unchanged on error. */
dmc_status dmc_cholesky_solve(dmc_cholesky *chol, double *x, uint32_t nrhs, dmc_error *err);

/* nnz(L), diagonal included; 0 for NULL. */
uint64_t dmc_cholesky_factor_nnz(const dmc_cholesky *chol);

/* The figures above; zeroed for NULL. */
void dmc_cholesky_get_info(const dmc_cholesky *chol, dmc_cholesky_info *info);

/* The fill-reducing permutation: perm[k] is the original index of the k-th
 * pivot (n entries, owned by the object). NULL for NULL. */
const uint32_t *dmc_cholesky_permutation(const dmc_cholesky *chol);

/* Destroys the object. Accepts NULL. */
void dmc_cholesky_destroy(dmc_cholesky *chol);

#endif /* DMC_CHOLESKY_H */
