/*
 * laplacian.h - the rectangular Tutte Laplacian L~ = [L; A] of a mesh
 * (paper eq. 14-16) and its normal matrix L~^T L~, shared by the encoder and
 * the decoder (docs/FORMAT.md, "Laplacian and anchors").
 */
#ifndef DMC_LAPLACIAN_H
#define DMC_LAPLACIAN_H

#include "internal.h"
#include "cholesky.h"

typedef struct dmc_laplacian {
    uint32_t vertex_count;
    uint32_t *offsets;    /* CSR of the distinct neighbours of each vertex, ascending */
    uint32_t *neighbours;
    uint32_t anchor_count;
    uint32_t *anchors;    /* anchor vertices, in the order of their rows */
    uint32_t component_count;
    const double *weights; /* per neighbour entry, rows summing to 1 (geometric.h);
                              NULL: Tutte's 1/deg. Not owned. */
    uint32_t patch_count;  /* 0: one solve; else the patches (patches.h) whose */
    uint32_t *patch;       /* V labels say how the normal equations are solved */
} dmc_laplacian;

/* Builds the neighbour lists from the triangles (self-loops of degenerate
 * triangles dropped; with patch_vertices P in 1 .. V - 1, the patches'
 * labels too: patches.h, FORMAT.md "Patches"), counts the components and takes the anchor_count
 * anchors (a copy; NULL with 0: the neighbours alone, for Coddyc's
 * contexts and for placing anchors). The anchors must ascend below
 * vertex_count and every component must hold one: DMC_ERROR_FORMAT
 * otherwise (the decoder's check of the ANCH chunk). */
dmc_status dmc_laplacian_build(const dmc_alloc *alloc, uint32_t vertex_count,
                               const uint32_t *triangles, uint32_t triangle_count, uint32_t patch_vertices,
                               const uint32_t *anchors, uint32_t anchor_count, dmc_laplacian *out,
                               dmc_error *err);

/* Counts the components (and so the minimum anchor count) without placing
 * anchors: for validating a header before the heavier build. */
void dmc_laplacian_free(const dmc_alloc *alloc, dmc_laplacian *lap);

/* y (V + N rows) = L~ x (V rows); both row-major with `cols` columns. */
void dmc_laplacian_apply(const dmc_laplacian *lap, const double *x, uint32_t cols, double *y);

/* x (V rows) = L~^T y (V + N rows); row-major with `cols` columns. */
void dmc_laplacian_apply_transpose(const dmc_laplacian *lap, const double *y, uint32_t cols,
                                   double *x);

/* The lower triangle of L~^T L~ in compressed sparse column form, rows
 * ascending in each column, diagonal included. Arrays from alloc. */
dmc_status dmc_laplacian_normal_matrix(const dmc_alloc *alloc, const dmc_laplacian *lap,
                                       uint32_t **colptr, uint32_t **rowind, double **values,
                                       dmc_error *err);

/* The factor of a Laplacian's normal matrix, the decoder's solver: one
 * portable Cholesky factor (cholesky.h), or with patches one per patch of
 * its own rows and columns, solved patch after patch (FORMAT.md
 * "Patches"). Read-only once made: solves may share it across threads. */
typedef struct dmc_lap_factor dmc_lap_factor;

/* Numeric factorisation of lap's normal matrix into f, an object that
 * dmc_laplacian_factor made (DMC_FACTOR_SYMBOLIC or NUMERIC) for a Laplacian of the same neighbours (the
 * pattern depends on them alone, so the ordering and the symbolic analysis
 * are reused: a weighted Laplacian per segment costs one numeric
 * factorisation). Errors as dmc_cholesky_numeric. */
dmc_status dmc_laplacian_refactor(const dmc_alloc *alloc, const dmc_laplacian *lap, dmc_lap_factor *f,
                                  dmc_error *err);

/* Columns [c0, c1) of the coded matrix q ((V + N) x B integers), row i
 * dequantised with steps[i], solved with f (the portable factor of lap's
 * normal matrix) into features (column j at j * V, floats): the decoder's
 * solve, which the encoder replays where it needs the decoder's exact
 * values (the geometric stage). With patches, patch p's rows take the
 * solution of the earlier patches' vertices they list as known. Errors:
 * DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_laplacian_solve_columns(const dmc_alloc *alloc, const dmc_laplacian *lap, dmc_lap_factor *f,
                                       const int32_t *q, uint32_t basis_count, uint32_t c0, uint32_t c1,
                                       const double *steps, float *features, dmc_error *err);

/* The sizes of f's factors, summed over the patches (n: the vertex count). */
void dmc_lap_factor_info(const dmc_lap_factor *f, dmc_cholesky_info *info);

/* Destroys f. Accepts NULL. */
void dmc_lap_factor_destroy(dmc_lap_factor *f);

/* label[v] = v's connected component (numbered in order of their lowest
 * vertex); queue: V entries of scratch. Returns the component count. */
uint32_t dmc_laplacian_components(const dmc_laplacian *lap, uint32_t *label, uint32_t *queue);

/* Limits that keep hostile meshes from costing unbounded memory (FORMAT.md,
 * "Limits"); the encoder refuses meshes beyond them, so every file it writes
 * decodes. E2 is the number of directed neighbour entries (offsets[V]). */
#define DMC_NORMAL_MAX_ENTRIES(V, E2) (16 * ((uint64_t)(V) + (uint64_t)(E2)) + ((uint64_t)1 << 20))
#define DMC_FACTOR_MAX_ENTRIES(nnz) (64 * (uint64_t)(nnz) + ((uint64_t)1 << 22))

/* FORMAT.md "Limits", rule 5: a SEGM that makes the decoder factor the
 * normal matrix (mode 0: the first with B > 0, and every one with geometry
 * columns) has at least flops / DMC_FACTOR_FLOPS_PER_BYTE - 16 coded bytes,
 * flops being the symbolic factor's sum of squared column counts
 * (dmc_cholesky_info.flops), so that decoding time follows the bytes.
 * Real segments carry 20-1000 times that; the encoder pads the few that
 * do not. */
#define DMC_FACTOR_FLOPS_PER_BYTE 65536u
#define DMC_FACTOR_BYTES(flops) ((flops) / DMC_FACTOR_FLOPS_PER_BYTE)

/* How far dmc_laplacian_factor goes. */
typedef enum dmc_factor_stage {
    DMC_FACTOR_CHECK,    /* the symbolic analysis's limits only: no object returned */
    DMC_FACTOR_SYMBOLIC, /* an analysed object, not factored (for dmc_laplacian_refactor) */
    DMC_FACTOR_NUMERIC   /* an analysed and factored object */
} dmc_factor_stage;

/* Builds the normal matrix and factors it with the portable Cholesky,
 * refusing meshes whose normal matrix or factor would exceed the limits
 * above (DMC_ERROR_TOO_LARGE, with the message saying which), as far as
 * `stage` says. */
dmc_status dmc_laplacian_factor(const dmc_alloc *alloc, const dmc_laplacian *lap, dmc_factor_stage stage,
                                dmc_lap_factor **out, dmc_error *err);

/* splitmix64: the generator the anchor placement draws from. */
uint64_t dmc_splitmix64(uint64_t *state);

#endif
