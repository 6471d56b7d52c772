/*
 * basis_enc.c - the mean and basis encoder (see c/dec/basis.c for the
 * method): quantisation, the predictor each vector codes best with, the
 * residuals.
 */
#include "basis_model.h"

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

void dmc_basis_encode_vector(const dmc_alloc *alloc, dmc_rc_encoder *rc, dmc_basis_models *m, const double *col,
                             uint32_t frames, double base_step, const int32_t *exp, double *out)
{
    uint32_t n = 3 * frames, i;
    int32_t *q = dmc_alloc_array(alloc, (size_t)n + 1, sizeof *q);
    double step = exp ? base_step * dmc_step_scale(*exp) : base_step;
    unsigned order;
    if (!q) {
        rc->out->failed = 1;
        return;
    }
    for (i = 0; i < n; i++)
        q[i] = dmc_quantise(col[i], step);
    order = best_order(q, frames);
    dmc_rc_encode_direct(rc, order, 3);
    if (exp) {
        dmc_rc_encode_int(rc, &m->exponent, *exp - m->last_exponent);
        m->last_exponent = *exp;
    }
    encode_runs(rc, m->residual, BASIS_CONTEXTS, q, frames, order);
    for (i = 0; i < n; i++)
        out[i] = q[i] * step;
    dmc_free(alloc, q);
}

void dmc_basis_encode(const dmc_alloc *alloc, dmc_rc_encoder *rc, const double *basis, uint32_t frames, uint32_t count,
                      double base_step, const int32_t *exps, double *basis_out)
{
    dmc_basis_models m;
    uint32_t j, n = 3 * frames;
    dmc_basis_models_init(&m);
    for (j = 0; j < count; j++)
        dmc_basis_encode_vector(alloc, rc, &m, basis + (size_t)j * n, frames, base_step, exps ? exps + j : NULL,
                                basis_out + (size_t)j * n);
}
