/*
 * basis_model.h - what the mean and basis coder's two directions share
 * (c/dec/basis.c decodes, c/enc/basis_enc.c encodes): the predictors along
 * time and the residual contexts. Private to those two files.
 */
#ifndef DMC_BASIS_MODEL_H
#define DMC_BASIS_MODEL_H

#include "basis.h"

#define BASIS_ORDERS 8
#define BASIS_CONTEXTS DMC_BASIS_CONTEXTS

/* Coefficients (/ 8) on samples t-1, t-2, t-3 of predictors 3 .. 7. */
static const int64_t damped[BASIS_ORDERS - 3][3] = {
    {10, -2, 0}, {11, -2, -1}, {12, -4, 0}, {14, -6, 0}, {24, -24, 8}};

static inline int64_t floor_div8(int64_t n)
{
    return n >= 0 ? n / 8 : -((-n + 7) / 8);
}

/* Prediction of sample t of a run from the samples before it (FORMAT.md,
 * "Mean and basis"). Integer arithmetic in 64 bits; the result is clamped
 * like any coded value. */
static inline int64_t predict(const int32_t *run, uint32_t t, unsigned order)
{
    const int64_t *c;
    if (order == 0 || t == 0)
        return 0;
    if (order == 1 || t == 1)
        return run[t - 1];
    if (order == 2 || t == 2)
        return 2 * (int64_t)run[t - 1] - run[t - 2];
    c = damped[order - 3];
    return floor_div8(c[0] * run[t - 1] + c[1] * run[t - 2] + c[2] * run[t - 3] + 4);
}

/* The context of a residual: the size of the one before it in the run. */
static inline unsigned residual_context(int32_t previous)
{
    uint32_t m = previous < 0 ? (uint32_t)0 - (uint32_t)previous : (uint32_t)previous;
    return m == 0 ? 0 : m == 1 ? 1 : m <= 3 ? 2 : m <= 7 ? 3 : 4;
}

static inline int32_t residual_of(int32_t value, int64_t pred)
{
    int64_t r = (int64_t)value - pred;
    /* residuals of clamped values stay within 2^31 - 1 in magnitude */
    if (r > (int64_t)DMC_RC_MAX_MAGNITUDE)
        r = DMC_RC_MAX_MAGNITUDE;
    if (r < -(int64_t)DMC_RC_MAX_MAGNITUDE)
        r = -(int64_t)DMC_RC_MAX_MAGNITUDE;
    return (int32_t)r;
}
#endif
