/*
 * basis.h - quantisation and coding of a segment's mean trajectory and PCA
 * basis along time (docs/FORMAT.md, "SEGM chunk").
 */
#ifndef DMC_BASIS_H
#define DMC_BASIS_H

#include "rangecoder.h"

/* Residual contexts of the basis coder (FORMAT.md, "SEGM"). */
#define DMC_BASIS_CONTEXTS 5

/* The basis coder's state across one segment's vectors, which may arrive
 * in several chunks (SEGM, then PART): the models all vectors share and
 * the last vector's step exponent. */
typedef struct dmc_basis_models {
    dmc_int_model exponent, residual[DMC_BASIS_CONTEXTS];
    int32_t last_exponent;
} dmc_basis_models;

void dmc_basis_models_init(dmc_basis_models *m);

/* Encoder. mean: 3F values; writes the dequantised mean to mean_out. */
void dmc_mean_encode(const dmc_alloc *alloc, dmc_rc_encoder *rc, const double *mean, uint32_t frames, double step,
                     double *mean_out);
/* basis: 3F x B column-major (column j = basis vector j); vector j's step
 * is step x 2^(exps[j] / 4) (exps NULL: step for all, no exponents coded).
 * Writes the dequantised basis, same layout, to basis_out. */
void dmc_basis_encode(const dmc_alloc *alloc, dmc_rc_encoder *rc, const double *basis, uint32_t frames, uint32_t count,
                      double step, const int32_t *exps, double *basis_out);
/* One vector of that (3F values), with the step x 2^(*exp / 4) (exp NULL:
 * no exponent coded); the dequantised vector to out (3F). Sets
 * rc->out->failed when out of memory. */
void dmc_basis_encode_vector(const dmc_alloc *alloc, dmc_rc_encoder *rc, dmc_basis_models *m, const double *vector,
                             uint32_t frames, double step, const int32_t *exp, double *out);

/* Decoder. mean_out: 3F floats. Errors are reported through rc->error
 * (1: corrupt, 2: out of memory). */
void dmc_mean_decode(const dmc_alloc *alloc, dmc_rc_decoder *rc, uint32_t frames, double step, float *mean_out);
/* The next basis vector: value a F + f (axis a, frame f) to out[(a F + f)
 * stride] as a float; scratch holds 3F integers. */
void dmc_basis_decode_vector(dmc_rc_decoder *rc, dmc_basis_models *m, uint32_t frames, double step, int has_exps,
                             int32_t *scratch, float *out, size_t stride);

/* Quantises x with the step, rounding half away from zero, clamped to the
 * range the entropy coder accepts. */
int32_t dmc_quantise(double x, double step);

/* Per-vertex step exponents (FORMAT.md, "SEGM chunk"): a vertex's feature
 * step is the segment's step times 2^(e / 4), |e| <= DMC_STEP_EXP_MAX. */
#define DMC_STEP_EXP_MAX 24
/* 2^(e / 4), exactly the same double on every platform (a table and
 * multiplications by 2 or 1/2; no libm). */
double dmc_step_scale(int32_t e);

/* Step exponents are coded as differences from the previous one. The
 * decoder's next exponent from prev and a decoded difference d; 0 when d or
 * the result breaks the bounds above (|d| <= 2 max, |e| <= max). */
static inline int dmc_step_exponent_next(int32_t prev, int32_t d, int32_t *next)
{
    if (d > 2 * DMC_STEP_EXP_MAX || d < -2 * DMC_STEP_EXP_MAX || prev + d > DMC_STEP_EXP_MAX ||
        prev + d < -DMC_STEP_EXP_MAX)
        return 0;
    *next = prev + d;
    return 1;
}

#endif
