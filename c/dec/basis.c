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
#include "basis_model.h"

#include <math.h>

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

void dmc_basis_models_init(dmc_basis_models *m)
{
    unsigned i;
    dmc_int_model_init(&m->exponent);
    for (i = 0; i < BASIS_CONTEXTS; i++)
        dmc_int_model_init(&m->residual[i]);
    m->last_exponent = 0;
}

void dmc_basis_decode_vector(dmc_rc_decoder *rc, dmc_basis_models *m, uint32_t frames, double base_step, int has_exps,
                             int32_t *q, float *out, size_t stride)
{
    uint32_t n = 3 * frames, i;
    unsigned order = dmc_rc_decode_direct(rc, 3); /* every value is a predictor */
    double step = base_step;
    if (has_exps) {
        if (!dmc_step_exponent_next(m->last_exponent, dmc_rc_decode_int(rc, &m->exponent), &m->last_exponent)) {
            rc->error = 1;
            return;
        }
        step = base_step * dmc_step_scale(m->last_exponent);
    }
    if (!decode_runs(rc, m->residual, BASIS_CONTEXTS, q, frames, order))
        return;
    for (i = 0; i < n; i++)
        out[(size_t)i * stride] = (float)(q[i] * step);
}
