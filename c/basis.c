/*
 * basis.c - mean and basis coding (see basis.h).
 *
 * Basis vectors are smooth in time, so each is coded as residuals of a
 * linear prediction along each axis' run of F samples from the samples
 * before it: none, the previous sample, linear extrapolation, or one of
 * five damped predictors between the last two (quantisation noise makes
 * plain extrapolation overshoot; the damped ones average it out), chosen per
 * vector by the encoder as the one with the smallest sum of log residual
 * magnitudes and sent in 3 bits. Predictions restart at each axis. The
 * residuals of all vectors share BASIS_CONTEXTS models, chosen by the size
 * of the residual before in the run: a vector's noise level persists along
 * it, and sharing saves every vector learning its statistics afresh.
 */
#include "basis.h"

#include <math.h>

int32_t dmc_quantise(double x, double step)
{
    double q = x / step;
    q = q < 0 ? -floor(-q + 0.5) : floor(q + 0.5);
    if (q > (double)DMC_RC_MAX_MAGNITUDE)
        q = (double)DMC_RC_MAX_MAGNITUDE;
    if (q < -(double)DMC_RC_MAX_MAGNITUDE)
        q = -(double)DMC_RC_MAX_MAGNITUDE;
    return (int32_t)q;
}

double dmc_step_scale(int32_t e)
{
    /* 2^(r / 4) for r = 0..3, correctly rounded */
    static const double quarter[4] = {1.0, 1.189207115002721, 1.4142135623730951, 1.681792830507429};
    int32_t octaves = e >= 0 ? e / 4 : -((-e + 3) / 4);
    double s = quarter[e - 4 * octaves];
    for (; octaves > 0; octaves--)
        s *= 2.0;
    for (; octaves < 0; octaves++)
        s *= 0.5;
    return s;
}

#define BASIS_ORDERS 8
#define BASIS_CONTEXTS 5

/* Coefficients (/ 8) on samples t-1, t-2, t-3 of predictors 3 .. 7. */
static const int64_t damped[BASIS_ORDERS - 3][3] = {
    {10, -2, 0}, {11, -2, -1}, {12, -4, 0}, {14, -6, 0}, {24, -24, 8}};

static int64_t floor_div8(int64_t n)
{
    return n >= 0 ? n / 8 : -((-n + 7) / 8);
}

/* Prediction of sample t of a run from the samples before it (FORMAT.md,
 * "Mean and basis"). Integer arithmetic in 64 bits; the result is clamped
 * like any coded value. */
static int64_t predict(const int32_t *run, uint32_t t, unsigned order)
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
static unsigned residual_context(int32_t previous)
{
    uint32_t m = previous < 0 ? (uint32_t)0 - (uint32_t)previous : (uint32_t)previous;
    return m == 0 ? 0 : m == 1 ? 1 : m <= 3 ? 2 : m <= 7 ? 3 : 4;
}

static int32_t residual_of(int32_t value, int64_t pred)
{
    int64_t r = (int64_t)value - pred;
    /* residuals of clamped values stay within 2^31 - 1 in magnitude */
    if (r > (int64_t)DMC_RC_MAX_MAGNITUDE)
        r = DMC_RC_MAX_MAGNITUDE;
    if (r < -(int64_t)DMC_RC_MAX_MAGNITUDE)
        r = -(int64_t)DMC_RC_MAX_MAGNITUDE;
    return (int32_t)r;
}

static unsigned best_order(const int32_t *q, uint32_t frames)
{
    unsigned order, best = 0;
    double best_cost = HUGE_VAL;
    for (order = 0; order < BASIS_ORDERS; order++) {
        double cost = 0;
        uint32_t a, t;
        for (a = 0; a < 3; a++)
            for (t = 0; t < frames; t++)
                cost += log2(1.0 + fabs((double)q[a * frames + t] - (double)predict(q + a * frames, t, order)));
        if (cost < best_cost) {
            best_cost = cost;
            best = order;
        }
    }
    return best;
}

/* Codes 3 runs of `frames` integers with the given prediction order. The
 * encoder's values are exactly representable after clamping, so the decoder
 * sees the same runs. */
static void encode_runs(dmc_rc_encoder *rc, dmc_int_model *m, unsigned contexts, int32_t *q, uint32_t frames,
                        unsigned order)
{
    uint32_t a, t;
    for (a = 0; a < 3; a++) {
        int32_t *run = q + (size_t)a * frames, before = 0;
        for (t = 0; t < frames; t++) {
            int32_t r = residual_of(run[t], predict(run, t, order));
            dmc_rc_encode_int(rc, &m[contexts > 1 ? residual_context(before) : 0], r);
            before = r;
            /* keep the value the decoder will rebuild */
            run[t] = (int32_t)(predict(run, t, order) + r);
        }
    }
}

static int decode_runs(dmc_rc_decoder *rc, dmc_int_model *m, unsigned contexts, int32_t *q, uint32_t frames,
                       unsigned order)
{
    uint32_t a, t;
    for (a = 0; a < 3; a++) {
        int32_t *run = q + (size_t)a * frames, before = 0;
        for (t = 0; t < frames; t++) {
            int32_t r = dmc_rc_decode_int(rc, &m[contexts > 1 ? residual_context(before) : 0]);
            int64_t v = predict(run, t, order) + r;
            before = r;
            if (v > (int64_t)DMC_RC_MAX_MAGNITUDE || v < -(int64_t)DMC_RC_MAX_MAGNITUDE) {
                rc->error = 1; /* the encoder never writes such a value */
                return 0;
            }
            run[t] = (int32_t)v;
        }
    }
    return 1;
}

void dmc_mean_encode(const dmc_alloc *alloc, dmc_rc_encoder *rc, const double *mean, uint32_t frames, double step,
                     double *mean_out)
{
    dmc_int_model m;
    uint32_t i, n = 3 * frames;
    int32_t *q = dmc_alloc_array(alloc, (size_t)n, sizeof *q);
    dmc_int_model_init(&m);
    if (!q) {
        rc->out->failed = 1;
        return;
    }
    for (i = 0; i < n; i++)
        q[i] = dmc_quantise(mean[i], step);
    encode_runs(rc, &m, 1, q, frames, 1);
    for (i = 0; i < n; i++)
        mean_out[i] = q[i] * step;
    dmc_free(alloc, q);
}

void dmc_basis_encode(const dmc_alloc *alloc, dmc_rc_encoder *rc, const double *basis, uint32_t frames, uint32_t count,
                      double base_step, const int32_t *exps, double *basis_out)
{
    uint32_t n = 3 * frames, i, j;
    int32_t *q = dmc_alloc_array(alloc, (size_t)n, sizeof *q), prev = 0;
    dmc_int_model em, m[BASIS_CONTEXTS];
    if (!q) {
        rc->out->failed = 1;
        return;
    }
    dmc_int_model_init(&em);
    for (i = 0; i < BASIS_CONTEXTS; i++)
        dmc_int_model_init(&m[i]);
    for (j = 0; j < count; j++) {
        unsigned order;
        const double *col = basis + (size_t)j * n;
        double step = exps ? base_step * dmc_step_scale(exps[j]) : base_step;
        for (i = 0; i < n; i++)
            q[i] = dmc_quantise(col[i], step);
        order = best_order(q, frames);
        dmc_rc_encode_direct(rc, order, 3);
        if (exps) {
            dmc_rc_encode_int(rc, &em, exps[j] - prev);
            prev = exps[j];
        }
        encode_runs(rc, m, BASIS_CONTEXTS, q, frames, order);
        for (i = 0; i < n; i++)
            basis_out[(size_t)j * n + i] = q[i] * step;
    }
    dmc_free(alloc, q);
}

void dmc_mean_decode(const dmc_alloc *alloc, dmc_rc_decoder *rc, uint32_t frames, double step, float *mean_out)
{
    dmc_int_model m;
    uint32_t i, n = 3 * frames;
    int32_t *q = dmc_alloc_array(alloc, (size_t)n, sizeof *q);
    if (!q) {
        rc->error = 2;
        return;
    }
    dmc_int_model_init(&m);
    if (decode_runs(rc, &m, 1, q, frames, 1))
        for (i = 0; i < n; i++)
            mean_out[i] = (float)(q[i] * step);
    dmc_free(alloc, q);
}

void dmc_basis_decode(const dmc_alloc *alloc, dmc_rc_decoder *rc, uint32_t frames, uint32_t count, double base_step,
                      int has_exps, float *basis_out)
{
    uint32_t n = 3 * frames, i, j;
    int32_t *q = dmc_alloc_array(alloc, (size_t)n, sizeof *q), e = 0;
    dmc_int_model em, m[BASIS_CONTEXTS];
    if (!q) {
        rc->error = 2;
        return;
    }
    dmc_int_model_init(&em);
    for (i = 0; i < BASIS_CONTEXTS; i++)
        dmc_int_model_init(&m[i]);
    for (j = 0; j < count && !rc->error; j++) {
        unsigned order = dmc_rc_decode_direct(rc, 3); /* every value is a predictor */
        double step = base_step;
        if (has_exps) {
            if (!dmc_step_exponent_next(e, dmc_rc_decode_int(rc, &em), &e)) {
                rc->error = 1;
                break;
            }
            step = base_step * dmc_step_scale(e);
        }
        if (!decode_runs(rc, m, BASIS_CONTEXTS, q, frames, order))
            break;
        for (i = 0; i < n; i++)
            basis_out[(size_t)i * count + j] = (float)(q[i] * step);
    }
    dmc_free(alloc, q);
}
