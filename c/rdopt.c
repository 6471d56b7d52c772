/*
 * rdopt.c - rate-distortion optimisation by the principle of equal slopes
 * (Váša and Petřík 2011, section 3, eqs. 8-12): the encoder's continuous
 * parameters (k, QB and the basis count B) are adjusted together until the
 * slopes d(distortion)/d(rate) of all three parameter curves agree and the
 * target (a distortion, a rate or a slope) is met.
 *
 * Each iteration samples the current configuration and, for every
 * parameter, one step to either side; the slope of each parameter's RD curve
 * is taken as linear in the parameter (eq. 9) and rate and distortion as
 * linear in all of them (eq. 10); the common slope that meets the target
 * then fixes every parameter (eqs. 11-12). One "invocation" is an encode, a
 * decode and a metric evaluation; the metric is prepared once.
 */
#include "internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define PARAMS 3 /* k, QB, B */

typedef struct rd_point {
    double rate, distortion; /* bpfv, STED or KG */
} rd_point;

typedef struct rd_context {
    const dmc_animation *anim;
    dmc_metric *metric;
    uint32_t *order;           /* decoder order -> input order */
    dmc_rd_target target;
    dmc_encoder_params base;
    uint32_t invocations;
    float *reordered;
} rd_context;

static void to_params(const double *p, const dmc_encoder_params *base, dmc_encoder_params *out)
{
    *out = *base;
    out->qr = p[0];
    out->qb = p[1];
    out->basis_count = (uint32_t)(p[2] < 0 ? 0 : floor(p[2] + 0.5));
}

static dmc_status invoke(rd_context *c, const double *p, rd_point *out, dmc_error *err)
{
    dmc_encoder_params params;
    dmc_animation *decoded = NULL;
    uint8_t *bytes = NULL;
    size_t size = 0;
    dmc_metric_result r;
    dmc_status st;
    uint32_t V = c->anim->vertex_count, F = c->anim->frame_count, f, v;

    to_params(p, &c->base, &params);
    params.keep_order = 0;
    st = dmc_encode(c->anim, &params, NULL, &bytes, &size, NULL, err);
    if (st == DMC_OK)
        st = dmc_decode(bytes, size, NULL, &decoded, err);
    if (st == DMC_OK) {
        /* decoder order back to the input's, for the metric */
        const float *pos = dmc_animation_positions_const(decoded);
        for (f = 0; f < F; f++)
            for (v = 0; v < V; v++)
                memcpy(c->reordered + ((size_t)f * V + c->order[v]) * 3, pos + ((size_t)f * V + v) * 3,
                       3 * sizeof(float));
        st = dmc_metric_evaluate(c->metric, c->reordered, DMC_FLOAT32, &r, err);
    }
    if (st == DMC_OK) {
        out->rate = size * 8.0 / ((double)V * F);
        out->distortion = c->target.metric == DMC_RD_KG ? r.kg : r.sted;
    }
    dmc_animation_destroy(decoded);
    dmc_buffer_free(NULL, bytes);
    c->invocations++;
    return st;
}

static void clamp(double *p)
{
    if (p[0] < -8) p[0] = -8;
    if (p[0] > 16) p[0] = 16;
    if (p[1] < 6) p[1] = 6;
    if (p[1] > 22) p[1] = 22;
    if (p[2] < 1) p[2] = 1;
    if (p[2] > 400) p[2] = 400;
}

/* Prepares what every invocation needs once: the decoder's vertex order
 * and the metric of the original. */
static dmc_status context_open(rd_context *c, const dmc_animation *anim, const dmc_rd_target *target,
                               const dmc_encoder_params *params, dmc_error *err)
{
    dmc_sted_params sp;
    dmc_status st;
    memset(c, 0, sizeof *c);
    c->anim = anim;
    c->target = *target;
    c->base = *params;
    c->order = malloc((size_t)anim->vertex_count * sizeof *c->order);
    c->reordered = malloc((size_t)anim->vertex_count * anim->frame_count * 3 * sizeof *c->reordered);
    if (!c->order || !c->reordered)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the optimiser");
    st = dmc_vertex_order(anim, NULL, c->order, err);
    if (st != DMC_OK)
        return st;
    dmc_sted_params_default(&sp);
    sp.threads = 2;
    return dmc_metric_create(&sp, anim->vertex_count, anim->frame_count, anim->positions, DMC_FLOAT32,
                             anim->triangles, anim->triangle_count, NULL, &c->metric, err);
}

static void context_close(rd_context *c)
{
    dmc_metric_destroy(c->metric);
    free(c->order);
    free(c->reordered);
}

/* The rule both searches keep their answer by: the point meets the
 * constraint (within the tolerance) and is cheaper than the best so far
 * (lower rate, or lower distortion under a rate constraint). */
static void keep_if_better(const rd_context *c, const rd_point *pt, const double *p, rd_point *best,
                          double *best_p, int *have_best)
{
    const dmc_rd_target *t = &c->target;
    int rate = t->constraint == DMC_RD_RATE;
    int meets = (rate ? pt->rate : pt->distortion) <= t->value * (1 + t->tolerance);
    if (!meets || (*have_best && (rate ? pt->distortion >= best->distortion : pt->rate >= best->rate)))
        return;
    *best = *pt;
    memcpy(best_p, p, PARAMS * sizeof *p);
    *have_best = 1;
}

void dmc_rd_target_default(dmc_rd_target *t)
{
    t->metric = DMC_RD_STED;
    t->constraint = DMC_RD_DISTORTION;
    t->value = 0.02;
    t->max_iterations = 8;
    t->tolerance = 0.02;
    t->progress = NULL;
    t->progress_opaque = NULL;
}

dmc_status dmc_optimise(const dmc_animation *anim, const dmc_rd_target *target,
                        dmc_encoder_params *params, dmc_rd_result *result, dmc_error *err)
{
    rd_context c;
    dmc_status st;
    double p[PARAMS], step[PARAMS] = {0.5, 1.0, 0};
    rd_point cur = {0, 0}, best = {0, 0};
    double best_p[PARAMS] = {0, 0, 0};
    int have_best = 0;
    uint32_t it;

    if (!anim || !target || !params || !result)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_optimise: NULL argument");
    if (!(target->value > 0) || !isfinite(target->value))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_optimise: target %g must be positive", target->value);
    if (anim->triangle_count == 0)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "the animation has no triangles");
    memset(result, 0, sizeof *result);
    st = context_open(&c, anim, target, params, err);
    if (st != DMC_OK)
        goto done;

    p[0] = params->qr;
    p[1] = params->qb;
    p[2] = params->basis_count;
    clamp(p);
    for (it = 0; it < target->max_iterations; it++) {
        rd_point lo[PARAMS], hi[PARAMS];
        double a[PARAMS], b[PARAMS], dr[PARAMS], dd[PARAMS], lo_p[PARAMS], hi_p[PARAMS];
        double num, den, s, miss;
        int i;
        step[2] = p[2] * 0.15 > 2 ? floor(p[2] * 0.15 + 0.5) : 2;
        st = invoke(&c, p, &cur, err);
        if (st != DMC_OK)
            goto done;
        /* the best configuration that meets the constraint so far */
        miss = target->constraint == DMC_RD_RATE ? cur.rate / target->value - 1.0
                                                 : cur.distortion / target->value - 1.0;
        if (target->progress)
            target->progress(target->progress_opaque, it, cur.rate, cur.distortion, p[0], p[1], (uint32_t)floor(p[2] + 0.5));
        keep_if_better(&c, &cur, p, &best, best_p, &have_best);
        /* done when the target is met here and nothing cheaper was seen */
        if (fabs(miss) <= target->tolerance && it > 0 && have_best && best.rate == cur.rate &&
            best.distortion == cur.distortion)
            break;
        for (i = 0; i < PARAMS; i++) {
            double q[PARAMS];
            memcpy(q, p, sizeof q);
            q[i] = p[i] - step[i];
            clamp(q);
            lo_p[i] = q[i];
            st = invoke(&c, q, &lo[i], err);
            if (st != DMC_OK)
                goto done;
            memcpy(q, p, sizeof q);
            q[i] = p[i] + step[i];
            clamp(q);
            hi_p[i] = q[i];
            st = invoke(&c, q, &hi[i], err);
            if (st != DMC_OK)
                goto done;
        }
        /* eq. 9 and 10: each parameter's slope linear in it: p_i = a_i + b_i s */
        for (i = 0; i < PARAMS; i++) {
            double sl = (cur.distortion - lo[i].distortion) / (cur.rate - lo[i].rate);
            double sr = (hi[i].distortion - cur.distortion) / (hi[i].rate - cur.rate);
            double span = hi_p[i] - lo_p[i];
            dr[i] = span > 0 ? (hi[i].rate - lo[i].rate) / span : 0;
            dd[i] = span > 0 ? (hi[i].distortion - lo[i].distortion) / span : 0;
            if (!isfinite(sl) || !isfinite(sr) || fabs(sr - sl) < 1e-12 || span <= 0) {
                a[i] = p[i]; /* no usable curvature: hold this parameter */
                b[i] = 0;
            } else {
                b[i] = span / (2.0 * (sr - sl));
                a[i] = lo_p[i] - sl * b[i];
            }
        }
        /* eq. 11-12: the common slope s meeting the constraint */
        num = 0;
        den = 0;
        for (i = 0; i < PARAMS; i++) {
            double w = target->constraint == DMC_RD_RATE ? dr[i] : dd[i];
            num += w * (a[i] - p[i]);
            den += w * b[i];
        }
        if (target->constraint == DMC_RD_SLOPE) {
            s = target->value > 0 ? -target->value : target->value;
        } else {
            double want = target->constraint == DMC_RD_RATE ? target->value - cur.rate
                                                            : target->value - cur.distortion;
            s = fabs(den) > 1e-15 ? (want - num) / den : 0;
            if (fabs(den) <= 1e-15) { /* flat: move k alone along its curve */
                double w = target->constraint == DMC_RD_RATE ? dr[0] : dd[0];
                if (fabs(w) > 1e-15) {
                    a[0] = p[0] + want / w;
                    b[0] = 0;
                }
            }
        }
        for (i = 0; i < PARAMS; i++) {
            double np = a[i] + b[i] * s, lim = 1.5 * step[i];
            /* a trust region: the linear models hold near the samples only */
            if (np > p[i] + lim) np = p[i] + lim;
            if (np < p[i] - lim) np = p[i] - lim;
            if (!isfinite(np)) np = p[i];
            p[i] = np;
        }
        clamp(p);
    }
    if (!have_best) {
        /* nothing met the target within the iterations: report the last */
        best = cur;
        memcpy(best_p, p, sizeof p);
    }
    to_params(best_p, &c.base, params);
    result->rate = best.rate;
    result->distortion = best.distortion;
    result->invocations = c.invocations;
    result->met = have_best;
done:
    context_close(&c);
    return st;
}

dmc_status dmc_optimise_exhaustive(const dmc_animation *anim, const dmc_rd_target *target,
                                   dmc_encoder_params *params, dmc_rd_result *result, dmc_error *err)
{
    /* the grid: k around the start in steps of 0.5, QB and B on fixed
     * ladders; the cheapest point meeting the constraint wins (for a slope
     * constraint the grid answers nothing better than the optimiser) */
    static const double qbs[] = {8, 10, 12, 14};
    static const uint32_t bs[] = {16, 24, 32, 48, 64, 96};
    rd_context c;
    dmc_status st;
    double p[PARAMS], best_p[PARAMS] = {0, 0, 0};
    rd_point pt, best = {0, 0};
    int have_best = 0, ik, iq, ib;

    if (!anim || !target || !params || !result)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_optimise_exhaustive: NULL argument");
    if (!(target->value > 0) || !isfinite(target->value) || target->constraint == DMC_RD_SLOPE)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "dmc_optimise_exhaustive: needs a positive distortion or rate target");
    if (anim->triangle_count == 0)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "the animation has no triangles");
    memset(result, 0, sizeof *result);
    st = context_open(&c, anim, target, params, err);
    if (st != DMC_OK)
        goto done;
    for (ik = -4; ik <= 4; ik++)
        for (iq = 0; iq < (int)(sizeof qbs / sizeof *qbs); iq++)
            for (ib = 0; ib < (int)(sizeof bs / sizeof *bs); ib++) {
                p[0] = params->qr + 0.5 * ik;
                p[1] = qbs[iq];
                p[2] = bs[ib];
                st = invoke(&c, p, &pt, err);
                if (st != DMC_OK)
                    goto done;
                keep_if_better(&c, &pt, p, &best, best_p, &have_best);
            }
    if (have_best)
        to_params(best_p, &c.base, params);
    result->rate = best.rate;
    result->distortion = best.distortion;
    result->invocations = c.invocations;
    result->met = have_best;
done:
    context_close(&c);
    return st;
}
