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
 * then fixes every parameter (eqs. 11-12). A parameter whose samples show
 * no diminishing returns (noise, a bend) has no usable slope model: it
 * takes a fixed step towards equal slopes instead, and the others meet
 * the target. The search ends when the target is met (within 2%) from
 * samples with equal slopes, when the proposals stop moving, or when
 * three centres in a row have not improved on the best one's rate
 * projected to the target along its k curve; a polish then moves k alone
 * (QB where its curve is the steeper, as for KG) from that best centre
 * until the target is met within its tolerance (0.5% by default), so that
 * answers compare at the same distortion. The steps are the search_*
 * functions below, in the order dmc_optimise calls them.
 * One "invocation" codes in memory, rebuilds the decoder's positions with
 * the decoder's own functions and evaluates the metric (prepared once).
 * The six samples around a point are coded with the geometry columns the
 * point's own invocation chose: choosing them codes every Laplacian
 * segment three times, and a step of a parameter rarely changes the
 * choice.
 */
#include "encoder.h"
#include "famc_chunk.h"
#include "dmc_metric.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

/* The parameters searched: k, QB and B in modes 0 and 1; in FAMC mode its
 * five step exponents (first frame, translations, transforms, weights,
 * residuals), the cluster threshold held. */
#define PARAMS 5 /* the most of any mode */
#define FAMC_PARAMS 5
#define FAMC_STEP 0.5 /* the FAMC exponents' sampling step, in octaves */
#define FAMC_RESIDUAL 4 /* the residuals' exponent among them */
#define MAX_BASIS 400 /* the largest B searched */
#define SLOPE_TOLERANCE 0.3 /* equal slopes: within 30% of each other */
/* The search over all three parameters stops within this (or the target's
 * tolerance if larger); then k or QB alone brings the answer within the
 * target's own tolerance, in at most POLISH_STEPS invocations. */
#define SEARCH_TOLERANCE 0.02
#define POLISH_STEPS 4
/* centres further than this factor from the target are not projected */
#define PROJECT_LIMIT 1.1
/* the search also ends when PATIENCE centres in a row have not lowered the
 * best projection by PATIENCE_GAIN (relative): the B curve is bumpy, and
 * the proposals can circle the optimum for the rest of the iterations */
#define PATIENCE 3
#define PATIENCE_GAIN 0.005

/* rate is what the search models: the file's bpfv without the PART
 * chunks' framing, whose count steps with B (a few tens of bytes a step,
 * enough to tip the slopes of B's curve); file_rate is the file's. */
typedef struct rd_point {
    double rate, distortion; /* bpfv without the PART framing, STED or KG */
    double file_rate;        /* the file's bpfv: what a rate constraint and the result count */
    double sted, kg;         /* both metrics, for reports */
} rd_point;

typedef struct rd_context {
    const dmc_animation *anim;
    dmc_metric *metric;
    int famc;                  /* FAMC mode: famc_evaluator, FAMC_PARAMS parameters */
    int n;                     /* parameters searched */
    dmc_encoder_evaluator *evaluator;
    dmc_famc_evaluator *famc_evaluator;
    dmc_rd_target target;
    dmc_encoder_params base;
    uint32_t invocations;
    dmc_alloc alloc;           /* the target's allocator */
    float *positions;          /* the decoded result of the last invocation */
} rd_context;

static void to_params(const double *p, const dmc_encoder_params *base, dmc_encoder_params *out)
{
    *out = *base;
    if (base->mode == DMC_MODE_FAMC) {
        /* as coded: the answer's params say what its file holds */
        out->famc_first = dmc_enc_famc_exponent(p[0]);
        out->famc_translation = dmc_enc_famc_exponent(p[1]);
        out->famc_transform = dmc_enc_famc_exponent(p[2]);
        out->famc_weight = dmc_enc_famc_exponent(p[3]);
        out->famc_residual = dmc_enc_famc_exponent(p[4]);
        return;
    }
    out->k = p[0];
    out->qb = p[1];
    out->basis_count = (uint32_t)(p[2] < 0 ? 0 : floor(p[2] + 0.5));
}

/* hold: a sample around the current point, coded with the geometry
 * columns the point's own invocation chose (see the evaluator) */
static dmc_status invoke(rd_context *c, const double *p, int hold, rd_point *out, dmc_error *err)
{
    dmc_encoder_params params;
    dmc_metric_result r;
    uint64_t bytes = 0;
    dmc_status st;
    uint32_t V = c->anim->vertex_count, F = c->anim->frame_count;

    to_params(p, &c->base, &params);
    if (c->famc)
        st = dmc_famc_evaluator_run(c->famc_evaluator, &params, &bytes, c->positions, err);
    else
        st = dmc_encoder_evaluator_run(c->evaluator, params.k, params.qb, params.basis_count, hold, &bytes,
                                       c->positions, err);
    if (st == DMC_OK)
        st = dmc_metric_evaluate(c->metric, c->positions, DMC_FLOAT32, &r, err);
    if (st == DMC_OK) {
        out->file_rate = bytes * 8.0 / ((double)V * F);
        out->rate = (bytes - (c->famc ? 0 : dmc_encoder_evaluator_part_framing(c->evaluator))) * 8.0 /
                    ((double)V * F);
        out->distortion = c->target.metric == DMC_RD_KG ? r.kg : r.sted;
        out->sted = r.sted;
        out->kg = r.kg;
    }
    c->invocations++;
    return st;
}

/* FAMC's exponents: a range wide enough for any target a user asks. */
static const double famc_lo[FAMC_PARAMS] = {-4, -4, -4, 0, -8}, famc_hi[FAMC_PARAMS] = {20, 24, 20, 16, 20};

static void clamp_famc(double *p)
{
    int i;
    for (i = 0; i < FAMC_PARAMS; i++) {
        if (p[i] < famc_lo[i]) p[i] = famc_lo[i];
        if (p[i] > famc_hi[i]) p[i] = famc_hi[i];
    }
}

static void clamp(const rd_context *c, double *p)
{
    if (c->famc) {
        clamp_famc(p);
        return;
    }
    if (p[0] < -8) p[0] = -8;
    if (p[0] > 16) p[0] = 16;
    if (p[1] < 6) p[1] = 6;
    if (p[1] > 22) p[1] = 22;
    if (p[2] < 1) p[2] = 1;
    if (p[2] > MAX_BASIS) p[2] = MAX_BASIS;
}

/* Prepares what every invocation needs once: the evaluator (connectivity,
 * anchors, PCA up to MAX_BASIS vectors, the factored normal matrix) and the
 * metric of the original. */
static dmc_status context_open(rd_context *c, const dmc_animation *anim, const dmc_rd_target *target,
                               const dmc_encoder_params *params, dmc_error *err)
{
    dmc_sted_params sp;
    dmc_status st;
    memset(c, 0, sizeof *c);
    c->anim = anim;
    c->target = *target;
    c->base = *params;
    /* KG weighs every vertex alike: per-vertex steps by edge length (and the
     * basis steps by what STED sees) would only spend bits */
    if (c->base.step_adapt == DMC_STEP_ADAPT_AUTO)
        c->base.step_adapt = target->metric == DMC_RD_KG ? 0.0 : 1.0;
    c->famc = params->mode == DMC_MODE_FAMC;
    c->n = c->famc ? FAMC_PARAMS : 3;
    dmc_alloc_init(&c->alloc, target->allocator);
    c->positions = dmc_alloc_array(&c->alloc, (size_t)anim->vertex_count * anim->frame_count * 3,
                                   sizeof *c->positions);
    if (!c->positions)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the optimiser");
    if (c->famc) {
        st = dmc_famc_evaluator_create(anim, &c->base, target->allocator, &c->famc_evaluator, err);
        if (st != DMC_OK)
            return st;
    } else {
        st = dmc_encoder_evaluator_create(anim, &c->base, MAX_BASIS, target->allocator, &c->evaluator, err);
        if (st != DMC_OK)
            return st;
        c->base.seed = dmc_encoder_evaluator_seed(c->evaluator);
        c->base.anchor_trials = 1; /* the evaluated anchors, reproduced by dmc_encode */
    }
    dmc_sted_params_default(&sp);
    sp.threads = target->threads > 1 ? target->threads : 1;
    return dmc_metric_create(&sp, anim->vertex_count, anim->frame_count, anim->positions, DMC_FLOAT32,
                             anim->triangles, anim->triangle_count, target->allocator, &c->metric, err);
}

static void context_close(rd_context *c)
{
    dmc_metric_destroy(c->metric);
    dmc_encoder_evaluator_destroy(c->evaluator);
    dmc_famc_evaluator_destroy(c->famc_evaluator);
    dmc_free(&c->alloc, c->positions);
}

/* What a distortion or rate constraint is on: the point's rate under a
 * rate constraint, else its distortion. */
static double constrained(const dmc_rd_target *t, const rd_point *pt)
{
    return t->constraint == DMC_RD_RATE ? pt->file_rate : pt->distortion;
}

/* The rule both searches keep their answer by: the point meets the
 * constraint (within the tolerance) and is cheaper than the best so far
 * (lower rate, or lower distortion under a rate constraint). */
static void keep_if_better(const rd_context *c, double tolerance, const rd_point *pt, const double *p,
                           rd_point *best, double *best_p, int *have_best)
{
    const dmc_rd_target *t = &c->target;
    int rate = t->constraint == DMC_RD_RATE;
    int meets = constrained(t, pt) <= t->value * (1 + tolerance);
    if (!meets || (*have_best && (rate ? pt->distortion >= best->distortion : pt->rate >= best->rate)))
        return;
    *best = *pt;
    memcpy(best_p, p, PARAMS * sizeof *p);
    *have_best = 1;
}

static void fill_result(dmc_rd_result *result, const rd_point *best, uint32_t invocations, int met)
{
    result->rate = best->file_rate;
    result->distortion = best->distortion;
    result->sted = best->sted;
    result->kg = best->kg;
    result->invocations = invocations;
    result->met = met;
}

void dmc_rd_target_default(dmc_rd_target *t)
{
    t->metric = DMC_RD_STED;
    t->constraint = DMC_RD_DISTORTION;
    t->value = 0.02;
    t->fixed = 0;
    t->max_iterations = 8;
    t->tolerance = 0.005;
    t->progress = NULL;
    t->progress_opaque = NULL;
    t->allocator = NULL;
    t->threads = 0;
}

/* Slope and parameter constraints have no target to meet: they are met
 * when the configuration stops moving. */
static int settled(const rd_context *c, const double *from, const double *to)
{
    int i;
    if (c->famc) {
        for (i = 0; i < FAMC_PARAMS; i++)
            if (!(fabs(to[i] - from[i]) < 0.05))
                return 0;
        return 1;
    }
    return fabs(to[0] - from[0]) < 0.05 && fabs(to[1] - from[1]) < 0.1 && fabs(to[2] - from[2]) < 1.5;
}

/* The free parameters' central slopes dd/dr agree within SLOPE_TOLERANCE
 * (relative), and all descend; parameters that change nothing where they
 * are do not count. */
static int slopes_agree(const double *dr, const double *dd, uint32_t fixed)
{
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    int i;
    for (i = 0; i < PARAMS; i++) {
        double sl;
        if (fixed & (1u << i))
            continue;
        if (dr[i] == 0 && dd[i] == 0)
            continue; /* no effect here (B at the frame count's limit, say) */
        if (!(dr[i] > 0) || !(dd[i] < 0))
            return 0;
        sl = -dd[i] / dr[i];
        if (sl < lo) lo = sl;
        if (sl > hi) hi = sl;
    }
    return hi <= lo * (1.0 + SLOPE_TOLERANCE);
}

static int count_bits(uint32_t x)
{
    int n = 0;
    for (; x; x &= x - 1)
        n++;
    return n;
}

/* ln(measure / target) of a point: the distortion, or the rate under a
 * rate constraint */
static double log_miss(const rd_context *c, const rd_point *pt)
{
    return log(constrained(&c->target, pt) / c->target.value);
}

/* The search's centres as candidates for the polish: each centre whose k
 * (or QB) was sampled on both sides has a local curve, ln(measure)
 * against the parameter (slope) and ln(rate) against ln(distortion)
 * (elasticity); along it the centre projects to a rate at the target
 * distortion (or a distortion at the target rate). The centre with the
 * lowest projection starts the polish. */
typedef struct rd_candidate {
    double p[PARAMS];
    rd_point at;
    int param;         /* the parameter the polish moves: 0 k, 1 QB */
    double slope;      /* d ln(measure) / d(that parameter) */
    double projected;  /* ln(rate) at the target distortion, or ln(distortion) at the target rate */
    int have;
} rd_candidate;

/* Fills slope and elasticity from a centre's two samples of one parameter
 * (k or QB) a span apart; 0 when they do not describe a usable curve
 * (rate and distortion that do not move the right way). */
static int param_curve(const rd_context *c, const rd_point *lo, const rd_point *hi, double span, double *slope,
                   double *elasticity)
{
    double lr = log(hi->rate / lo->rate), ld = log(hi->distortion / lo->distortion);
    if (!(span > 0) || !isfinite(lr) || !isfinite(ld) || !(lr > 0) || !(ld < 0))
        return 0;
    *elasticity = lr / ld; /* < 0 */
    *slope = (c->target.constraint == DMC_RD_RATE ? lr : ld) / span;
    return 1;
}

/* The centre's projection along a curve of that elasticity; 0 when it is
 * too far from the target to extrapolate. */
static int project(const rd_context *c, const rd_point *at, double elasticity, double *projected)
{
    double miss = log_miss(c, at);
    if (fabs(miss) > log(PROJECT_LIMIT))
        return 0;
    *projected = c->target.constraint == DMC_RD_RATE ? log(at->distortion) - miss / elasticity
                                                     : log(at->rate) - elasticity * miss;
    return isfinite(*projected);
}

/* Makes the centre the polish's start when it projects lower than the
 * candidate by PATIENCE_GAIN; counts in *stale the centres since the
 * first candidate that did not (or were too far from the target to
 * project). */
static void consider(const rd_context *c, const double *p, const rd_point *at, int param, double slope,
                     double elasticity, rd_candidate *cand, int *stale)
{
    double projected;
    if (!project(c, at, elasticity, &projected) ||
        (cand->have && projected >= cand->projected + log1p(-PATIENCE_GAIN))) {
        if (cand->have)
            (*stale)++;
        return;
    }
    memcpy(cand->p, p, sizeof cand->p);
    cand->at = *at;
    cand->param = param;
    cand->slope = slope;
    cand->projected = projected;
    cand->have = 1;
    *stale = 0;
}

/* The polish: from the best candidate, its parameter (k or QB) alone by
 * the secant rule on ln(measure) until the measure is within the target's tolerance of it,
 * at most POLISH_STEPS invocations, each a candidate answer (kept in fine
 * when it meets the target and is cheaper). The search's samples vary
 * three parameters over steps that change the measure by 10-30%, so where
 * it stops may be several per cent above or below the target; comparing
 * coders at the same distortion needs the answers nearer than that. */
static dmc_status polish(rd_context *c, const rd_candidate *from, rd_point *fine, double *fine_p, int *have_fine,
                         dmc_error *err)
{
    double tol = c->target.tolerance, p[PARAMS], k0, y0, slope = from->slope;
    int i, j = from->param;
    double reach = c->famc || j == 0 ? 0.5 : 1.0; /* at most one sample step at a time */
    memcpy(p, from->p, sizeof p);
    k0 = p[j];
    y0 = log_miss(c, &from->at);
    for (i = 0; i < POLISH_STEPS && fabs(y0) > log1p(tol); i++) {
        rd_point pt;
        double step = -y0 / slope, y;
        dmc_status st;
        if (step > reach) step = reach;
        if (step < -reach) step = -reach;
        p[j] = k0 + step;
        clamp(c, p);
        if (p[j] == k0)
            break; /* at the end of the parameter's range */
        st = invoke(c, p, 0, &pt, err);
        if (st != DMC_OK)
            return st;
        keep_if_better(c, tol, &pt, p, fine, fine_p, have_fine);
        y = log_miss(c, &pt);
        /* the secant through the last two points, where it has the curve's sign */
        if ((y - y0) / (p[j] - k0) * slope > 0)
            slope = (y - y0) / (p[j] - k0);
        k0 = p[j];
        y0 = y;
    }
    return DMC_OK;
}

/* ---- the search (dmc_optimise) as named steps ---- */

/* What the search keeps from one iteration to the next. */
typedef struct rd_search {
    rd_context c;
    const dmc_rd_target *target;
    uint32_t fixed;
    int fixed_index;          /* the parameter constraint's parameter, or -1 */
    int open_ended;           /* slope and parameter constraints: no value to meet */
    int polishes;             /* k or QB free: the polish can run */
    double search_tolerance;  /* where the search over all three stops */
    double p[PARAMS], step[PARAMS];
    rd_point cur, best, fine; /* the centre; the best answer (search tolerance); the best within the target's */
    double best_p[PARAMS], fine_p[PARAMS];
    int have_best, have_fine;
    int proposal_agreed;      /* the samples the current point came from had equal slopes */
    int proposal_settled;     /* or it is within a small move of them */
    int last_dir[PARAMS];     /* the direction of each parameter's last half step */
    rd_candidate cand;        /* the polish's start */
    double curve_slope, curve_elasticity; /* the last centre's curve of the polish's parameter */
    int have_curve, stale, curve_param;
    int polish_param[2];      /* the parameters the polish may move: k and QB, or
                                 FAMC's residual and transform exponents */
} rd_search;

/* One centre's samples and the models fitted to them. */
typedef struct rd_models {
    rd_point lo[PARAMS], hi[PARAMS];
    double lo_p[PARAMS], hi_p[PARAMS];
    double a[PARAMS], b[PARAMS];   /* eq. 9: p_i = a_i + b_i s */
    double dr[PARAMS], dd[PARAMS]; /* central rate and distortion per unit of p_i */
    double log_mid[PARAMS], log_at[PARAMS], log_rate[PARAMS]; /* log|slope| linear in p_i */
    int log_model[PARAMS], convex[PARAMS];
    double halfstep[PARAMS];
    int use_halfstep[PARAMS];
} rd_models;

static int is_held(const rd_search *S, int i)
{
    return (S->fixed & (1u << i)) && i != S->fixed_index;
}

/* Checks the target; fills the search's fixed fields. */
/* The searched parameters' bits (bit i: parameter i) of the target's
 * DMC_RD_FIX_* bits; in modes 0 and 1 the slots FAMC uses beyond B are
 * held (never sampled or moved). */
static uint32_t param_bits(int famc, uint32_t fixed)
{
    return famc ? (fixed / DMC_RD_FIX_FAMC_FIRST) & 31u : (fixed & 7u) | 0x18u;
}

static dmc_status search_check(rd_search *S, const dmc_animation *anim, const dmc_rd_target *target,
                               const dmc_encoder_params *params, dmc_error *err)
{
    int i, free_count = 0, famc = params->mode == DMC_MODE_FAMC;
    uint32_t fixed, known = famc ? DMC_RD_FIX_FAMC_ALL : DMC_RD_FIX_K | DMC_RD_FIX_QB | DMC_RD_FIX_BASIS;
    if (target->fixed & ~known)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_optimise: bits 0x%x in fixed are not parameters of "
                        "%s mode", (unsigned)(target->fixed & ~known), famc ? "FAMC" : "this");
    fixed = param_bits(famc, target->fixed);
    S->fixed_index = -1;
    if (target->constraint == DMC_RD_PARAMETER) {
        if (count_bits(target->fixed) != 1)
            return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                            "dmc_optimise: a parameter constraint needs exactly one fixed parameter, not %d",
                            count_bits(target->fixed));
        for (i = 0; i < PARAMS; i++)
            if (param_bits(famc, target->fixed) & ~param_bits(famc, 0) & (1u << i))
                S->fixed_index = i;
    } else if (target->constraint > DMC_RD_PARAMETER) {
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_optimise: unknown constraint %d", (int)target->constraint);
    } else if (!(target->value > 0) || !isfinite(target->value)) {
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_optimise: target %g must be positive", target->value);
    }
    if (target->constraint <= DMC_RD_RATE && (!(target->tolerance >= 0) || !isfinite(target->tolerance)))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_optimise: tolerance %g must be finite and not negative",
                        target->tolerance);
    for (i = 0; i < PARAMS; i++)
        free_count += !(fixed & (1u << i));
    if (free_count == 0)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_optimise: every parameter is fixed");
    if (anim->triangle_count == 0)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "the animation has no triangles");
    S->target = target;
    S->fixed = fixed;
    S->open_ended = target->constraint == DMC_RD_SLOPE || target->constraint == DMC_RD_PARAMETER;
    S->polish_param[0] = famc ? FAMC_RESIDUAL : 0; /* the residuals' exponent, or k */
    S->polish_param[1] = famc ? 2 : 1; /* the transforms', or QB */
    S->polishes = !(fixed & (1u << S->polish_param[0])) || !(fixed & (1u << S->polish_param[1]));
    S->search_tolerance = target->tolerance > SEARCH_TOLERANCE ? target->tolerance : SEARCH_TOLERANCE;
    return DMC_OK;
}

/* The centre's own invocation and what it says of the answer. Returns 1
 * when the search ends here: the models' proposal met the target, came
 * from samples with equal slopes and nothing cheaper was seen, or the
 * proposals have stopped moving (the best seen is then the answer). */
static dmc_status search_centre(rd_search *S, uint32_t it, double *miss, int *stop, dmc_error *err)
{
    const dmc_rd_target *t = S->target;
    dmc_status st;
    *stop = 0;
    *miss = 0;
    if (!S->c.famc)
        S->step[2] = S->p[2] * 0.15 > 2 ? floor(S->p[2] * 0.15 + 0.5) : 2;
    st = invoke(&S->c, S->p, 0, &S->cur, err);
    if (st != DMC_OK)
        return st;
    if (t->progress)
        t->progress(t->progress_opaque, it, S->cur.file_rate, S->cur.distortion,
                    S->c.famc ? S->p[4] : S->p[0], S->c.famc ? S->p[2] : S->p[1],
                    S->c.famc ? 0u : (uint32_t)floor(S->p[2] + 0.5));
    if (S->open_ended) {
        S->best = S->cur;
        memcpy(S->best_p, S->p, sizeof S->p);
        return DMC_OK;
    }
    *miss = constrained(t, &S->cur) / t->value - 1.0;
    keep_if_better(&S->c, S->search_tolerance, &S->cur, S->p, &S->best, S->best_p, &S->have_best);
    keep_if_better(&S->c, t->tolerance, &S->cur, S->p, &S->fine, S->fine_p, &S->have_fine);
    if (fabs(*miss) <= S->search_tolerance && it > 0 && S->have_best &&
        ((S->best.rate == S->cur.rate && S->best.distortion == S->cur.distortion && S->proposal_agreed) ||
         S->proposal_settled)) {
        if (S->polishes && S->have_curve) /* not sampled: the last curve stands for its own */
            consider(&S->c, S->p, &S->cur, S->curve_param, S->curve_slope, S->curve_elasticity, &S->cand,
                     &S->stale);
        *stop = 1;
    }
    return DMC_OK;
}

/* Each free parameter one step to either side of the centre, coded with
 * the centre's geometry columns (a held parameter is not sampled, unless
 * its slope is the target). */
static dmc_status search_sample(rd_search *S, rd_models *m, dmc_error *err)
{
    int i;
    for (i = 0; i < PARAMS; i++) {
        double q[PARAMS];
        dmc_status st;
        if (is_held(S, i)) {
            m->lo_p[i] = m->hi_p[i] = S->p[i];
            m->lo[i] = m->hi[i] = S->cur;
            continue;
        }
        memcpy(q, S->p, sizeof q);
        q[i] = S->p[i] - S->step[i];
        clamp(&S->c, q);
        m->lo_p[i] = q[i];
        st = invoke(&S->c, q, 1, &m->lo[i], err);
        if (st != DMC_OK)
            return st;
        memcpy(q, S->p, sizeof q);
        q[i] = S->p[i] + S->step[i];
        clamp(&S->c, q);
        m->hi_p[i] = q[i];
        st = invoke(&S->c, q, 1, &m->hi[i], err);
        if (st != DMC_OK)
            return st;
    }
    return DMC_OK;
}

/* The polish's curve at this centre: k's, or QB's where its curve moves
 * the measure more per sampling step (KG, which k hardly moves). */
static void search_polish_curve(rd_search *S, const rd_models *m)
{
    double sl[2], el[2];
    int ok[2], f;
    if (S->open_ended || !S->polishes)
        return;
    for (f = 0; f < 2; f++) {
        int j = S->polish_param[f];
        ok[f] = !(S->fixed & (1u << j)) &&
                param_curve(&S->c, &m->lo[j], &m->hi[j], m->hi_p[j] - m->lo_p[j], &sl[f], &el[f]);
    }
    f = ok[1] && (!ok[0] || fabs(sl[1] * S->step[S->polish_param[1]]) > fabs(sl[0] * S->step[S->polish_param[0]]))
            ? 1
            : 0;
    if (ok[f]) {
        S->have_curve = 1;
        S->curve_param = S->polish_param[f];
        S->curve_slope = sl[f];
        S->curve_elasticity = el[f];
        consider(&S->c, S->p, &S->cur, S->curve_param, S->curve_slope, S->curve_elasticity, &S->cand, &S->stale);
    }
}

/* Paper eqs. 9 and 10: each parameter's slope dD/dR linear in it,
 * p_i = a_i + b_i s, from its two one-sided slopes; for open-ended
 * constraints also log|slope| linear in it (slopes change by factors, and
 * the linear model overshoots where the curve flattens). Held parameters
 * stay where they are. */
static void search_fit(const rd_search *S, rd_models *m)
{
    const rd_point *cur = &S->cur;
    int i;
    for (i = 0; i < PARAMS; i++) {
        double sl = (cur->distortion - m->lo[i].distortion) / (cur->rate - m->lo[i].rate);
        double sr = (m->hi[i].distortion - cur->distortion) / (m->hi[i].rate - cur->rate);
        double span = m->hi_p[i] - m->lo_p[i];
        m->dr[i] = span > 0 ? (m->hi[i].rate - m->lo[i].rate) / span : 0;
        m->dd[i] = span > 0 ? (m->hi[i].distortion - m->lo[i].distortion) / span : 0;
        m->log_model[i] = 0;
        m->convex[i] = isfinite(sl) && isfinite(sr) && sl < 0 && sr < 0 && -sr < -sl;
        if (!isfinite(sl) || !isfinite(sr) || fabs(sr - sl) < 1e-12 || span <= 0) {
            m->a[i] = S->p[i]; /* no usable curvature: hold this parameter */
            m->b[i] = 0;
        } else {
            m->b[i] = span / (2.0 * (sr - sl));
            m->a[i] = m->lo_p[i] - sl * m->b[i];
            if (sl < 0 && sr < 0) {
                double ml = 0.5 * (m->lo_p[i] + S->p[i]), mr = 0.5 * (S->p[i] + m->hi_p[i]);
                m->log_mid[i] = ml;
                m->log_at[i] = log(-sl);
                m->log_rate[i] = (log(-sr) - log(-sl)) / (mr - ml);
                m->log_model[i] = isfinite(m->log_rate[i]) && fabs(m->log_rate[i]) > 1e-9;
            }
        }
    }
    for (i = 0; i < PARAMS; i++)
        if (is_held(S, i)) {
            m->a[i] = S->p[i];
            m->b[i] = 0;
            m->dr[i] = m->dd[i] = 0;
        }
}

/* Paper eqs. 11 and 12: the common slope s, per constraint kind: a slope
 * target is s itself; a parameter constraint takes the fixed parameter's
 * own curve there (no descending curve: everything stays); a distortion
 * or rate target the s whose models' moves meet it (flat models: the first
 * free parameter alone along its curve). */
static double search_common_slope(const rd_search *S, rd_models *m, double *num_out, double *den_out)
{
    const dmc_rd_target *t = S->target;
    double num = 0, den = 0, s;
    int i;
    for (i = 0; i < PARAMS; i++) {
        double w = t->constraint == DMC_RD_RATE ? m->dr[i] : m->dd[i];
        if (!m->convex[i] && !(S->fixed & (1u << i)))
            continue; /* no model (search_fallback) */
        num += w * (m->a[i] - S->p[i]);
        den += w * m->b[i];
    }
    if (t->constraint == DMC_RD_SLOPE) {
        s = t->value > 0 ? -t->value : t->value;
    } else if (t->constraint == DMC_RD_PARAMETER) {
        int f = S->fixed_index;
        s = m->dr[f] != 0 ? m->dd[f] / m->dr[f] : 0;
        if (!(s < 0) || !isfinite(s))
            for (i = 0; i < PARAMS; i++) {
                m->a[i] = S->p[i];
                m->b[i] = 0;
            }
    } else {
        double want = t->value - constrained(t, &S->cur);
        s = fabs(den) > 1e-15 ? (want - num) / den : 0;
        if (fabs(den) <= 1e-15) {
            /* the first free of k, QB, B (FAMC: residuals, transforms, first frame, ...) */
            static const int order[2][PARAMS] = {{0, 1, 2, 3, 4}, {4, 2, 0, 1, 3}};
            int f = order[S->c.famc][0], o;
            for (o = 0; o < PARAMS; o++)
                if (!(S->fixed & (1u << order[S->c.famc][o]))) {
                    f = order[S->c.famc][o];
                    break;
                }
            double w = t->constraint == DMC_RD_RATE ? m->dr[f] : m->dd[f];
            if (fabs(w) > 1e-15) {
                m->a[f] = S->p[f] + want / w;
                m->b[f] = 0;
                m->convex[f] = 1; /* this move stands (search_fallback) */
            }
        }
    }
    *num_out = num;
    *den_out = den;
    return s;
}

/* The fallback where a model does not hold: samples without diminishing
 * returns (noise, or a bend) give a parameter's slope model no meaning,
 * and its answer may point the wrong way: such a parameter moves half a
 * step towards equal slopes instead (more rate if its distortion falls
 * faster per bit than the common slope, less if slower or not at all;
 * further when it keeps going one way, or when its bits buy nothing; up
 * when that lowers rate and distortion both), and the others share what
 * is left of the target; without a descending common
 * slope it holds. Returns the common slope for the others. */
static double search_fallback(rd_search *S, rd_models *m, double s, double num, double den)
{
    const dmc_rd_target *t = S->target;
    double want = t->value - constrained(t, &S->cur);
    int i, any = 0;
    for (i = 0; i < PARAMS; i++) {
        double w = t->constraint == DMC_RD_RATE ? m->dr[i] : m->dd[i];
        m->halfstep[i] = 0;
        m->use_halfstep[i] = !(S->fixed & (1u << i)) && !m->convex[i];
        if (!m->use_halfstep[i]) {
            S->last_dir[i] = 0;
        } else if (m->dr[i] < 0 && m->dd[i] < 0) {
            /* more of it lowers both rate and distortion (FAMC's
             * transforms: finer ones predict better and leave the
             * residuals less to code): up at any slope */
            m->halfstep[i] = (S->last_dir[i] == 1 ? 1.5 : 0.5) * S->step[i];
            S->last_dir[i] = 1;
            want -= w * m->halfstep[i];
            any = 1;
        } else if (m->dr[i] > 0 && (s < 0 || !(m->dd[i] < 0))) {
            double own = m->dd[i] < 0 ? -m->dd[i] / m->dr[i] : 0.0;
            int dir = own > 0.0 && own > -s ? 1 : -1;
            double size = own == 0.0 || dir == S->last_dir[i] ? 1.5 : 0.5;
            m->halfstep[i] = dir * size * S->step[i];
            S->last_dir[i] = dir;
            want -= w * m->halfstep[i];
            any = 1;
        }
    }
    if (any && !S->open_ended && fabs(den) > 1e-15)
        s = (want - num) / den;
    return s;
}

/* The next centre: each free parameter at its model's value for s (or its
 * fallback step), within a trust region of 1.5 sampling steps, where the
 * linear models hold. */
static void search_propose(rd_search *S, const rd_models *m, double s)
{
    double before[PARAMS];
    int i;
    memcpy(before, S->p, sizeof before);
    for (i = 0; i < PARAMS; i++) {
        double np = m->a[i] + m->b[i] * s, lim = 1.5 * S->step[i];
        if (S->open_ended && m->log_model[i] && s < 0)
            np = m->log_mid[i] + (log(-s) - m->log_at[i]) / m->log_rate[i];
        if (S->fixed & (1u << i))
            continue; /* held (a parameter constraint holds its own too) */
        if (m->use_halfstep[i])
            np = S->p[i] + m->halfstep[i];
        if (np > S->p[i] + lim) np = S->p[i] + lim;
        if (np < S->p[i] - lim) np = S->p[i] - lim;
        if (!isfinite(np)) np = S->p[i];
        S->p[i] = np;
    }
    clamp(&S->c, S->p);
    S->proposal_settled = settled(&S->c, before, S->p);
}

/* The stop rule after a proposal: an open-ended search that settled; a
 * target met here by curves that already have equal slopes (the
 * optimality the principle asks for, at the first iteration too); or
 * PATIENCE centres in a row that did not improve the polish's start. */
static int search_stops(rd_search *S, const rd_models *m, double miss)
{
    if (S->open_ended && S->proposal_settled) {
        S->have_best = 1;
        return 1;
    }
    if (!S->open_ended && fabs(miss) <= S->search_tolerance && S->have_best && S->best.rate == S->cur.rate &&
        S->best.distortion == S->cur.distortion && slopes_agree(m->dr, m->dd, S->fixed))
        return 1;
    return !S->open_ended && S->stale >= PATIENCE;
}

/* The answer: the polish from the best candidate, then the cheapest point
 * within the target's tolerance, else the best within the search's, else
 * the last centre; returns whether the constraint is met. */
static dmc_status search_answer(rd_search *S, int *met, dmc_error *err)
{
    if (S->open_ended) {
        *met = S->have_best;
        return DMC_OK;
    }
    if (S->cand.have) {
        dmc_status st = polish(&S->c, &S->cand, &S->fine, S->fine_p, &S->have_fine, err);
        if (st != DMC_OK)
            return st;
        /* the cheapest point may lie more than two tolerances under the
         * target (FAMC's rate and STED are not monotone in its exponents:
         * a point can be both cheaper and better): polish from it too, so
         * that answers compare near the target */
        if (S->have_fine && log_miss(&S->c, &S->fine) < log1p(-2 * S->c.target.tolerance)) {
            rd_candidate from = S->cand;
            memcpy(from.p, S->fine_p, sizeof from.p);
            from.at = S->fine;
            st = polish(&S->c, &from, &S->fine, S->fine_p, &S->have_fine, err);
            if (st != DMC_OK)
                return st;
        }
    }
    if (S->have_fine) {
        S->best = S->fine;
        memcpy(S->best_p, S->fine_p, sizeof S->fine_p);
    } else if (!S->have_best) {
        /* nothing met the target within the iterations: report the last */
        S->best = S->cur;
        memcpy(S->best_p, S->p, sizeof S->p);
    }
    *met = S->have_fine;
    return DMC_OK;
}

/* One search from S->p to its answer in S->best_p; *met: the target met. */
static dmc_status search_run(rd_search *S, int *met, dmc_error *err)
{
    dmc_status st = DMC_OK;
    uint32_t it;
    clamp(&S->c, S->p);
    for (it = 0; it < S->target->max_iterations; it++) {
        rd_models m;
        double miss, s, num, den;
        int stop;
        st = search_centre(S, it, &miss, &stop, err);
        if (st != DMC_OK || stop)
            break;
        st = search_sample(S, &m, err);
        if (st != DMC_OK)
            break;
        search_polish_curve(S, &m);
        search_fit(S, &m);
        s = search_common_slope(S, &m, &num, &den);
        S->proposal_agreed = slopes_agree(m.dr, m.dd, S->fixed);
        s = search_fallback(S, &m, s, num, den);
        search_propose(S, &m, s);
        if (search_stops(S, &m, miss))
            break;
    }
    return st == DMC_OK ? search_answer(S, met, err) : st;
}

/* FAMC's residuals have two basins: off (the clusters' motion alone), and
 * fine enough to pay. Coarse residuals in between raise the rate and STED
 * both (independent errors per vertex roughen a smooth prediction), so no
 * local search crosses from one to the other. Whether an answer is in the
 * first: the residuals' coarsest exponent changes its rate by under 1%. */
static dmc_status famc_residuals_off(rd_search *S, int *off, dmc_error *err)
{
    double q[PARAMS];
    rd_point pt;
    dmc_status st;
    memcpy(q, S->best_p, sizeof q);
    q[FAMC_RESIDUAL] = famc_lo[FAMC_RESIDUAL];
    st = invoke(&S->c, q, 0, &pt, err);
    *off = st == DMC_OK && fabs(pt.file_rate - S->best.file_rate) < 0.01 * S->best.file_rate;
    return st;
}

/* The better of two searches' answers: one that meets the target, then
 * the cheaper (lower rate, or lower distortion under a rate constraint). */
static int second_is_better(const rd_search *A, int met_a, const rd_search *B, int met_b)
{
    if (met_a != met_b)
        return met_b;
    return A->target->constraint == DMC_RD_RATE ? B->best.distortion < A->best.distortion
                                                : B->best.rate < A->best.rate;
}

/* A FAMC search that started with coarse residuals and ended with them off
 * searches again from the default residuals' exponent, for the other
 * basin (a rate curve's points start from the one before, which at a low
 * rate has the residuals off); the better answer stands. */
static dmc_status famc_other_basin(rd_search *S, const rd_search *start, int *met, dmc_error *err)
{
    dmc_famc_params d;
    rd_search T;
    dmc_status st;
    int off = 0, met_t = 0;
    dmc_famc_params_default(&d);
    if (!S->c.famc || S->open_ended || (S->fixed & (1u << FAMC_RESIDUAL)) || !(start->p[FAMC_RESIDUAL] < d.q_residual))
        return DMC_OK;
    st = famc_residuals_off(S, &off, err);
    if (st != DMC_OK || !off)
        return st;
    T = *start;
    T.c = S->c; /* the same evaluator; the invocations go on counting */
    T.p[FAMC_RESIDUAL] = d.q_residual;
    st = search_run(&T, &met_t, err);
    S->c = T.c;
    if (st == DMC_OK && second_is_better(S, *met, &T, met_t)) {
        *S = T;
        *met = met_t;
    }
    return st;
}

dmc_status dmc_optimise(const dmc_animation *anim, const dmc_rd_target *target,
                        dmc_encoder_params *params, dmc_rd_result *result, dmc_error *err)
{
    rd_search S, start;
    dmc_status st;
    int met = 0;

    if (!anim || !target || !params || !result)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_optimise: NULL argument");
    memset(&S, 0, sizeof S);
    st = search_check(&S, anim, target, params, err);
    if (st != DMC_OK)
        return st;
    memset(result, 0, sizeof *result);
    st = context_open(&S.c, anim, target, params, err);
    if (st != DMC_OK)
        goto done;
    if (S.c.famc) {
        int i;
        for (i = 0; i < FAMC_PARAMS; i++)
            S.step[i] = FAMC_STEP;
        S.p[0] = params->famc_first;
        S.p[1] = params->famc_translation;
        S.p[2] = params->famc_transform;
        S.p[3] = params->famc_weight;
        S.p[4] = params->famc_residual;
    } else {
        S.step[0] = 0.5;
        S.step[1] = 1.0;
        S.p[0] = params->k;
        S.p[1] = params->qb;
        S.p[2] = params->basis_count;
    }
    start = S; /* search_run clamps */
    st = search_run(&S, &met, err);
    if (st == DMC_OK)
        st = famc_other_basin(&S, &start, &met, err);
    if (st == DMC_OK) {
        to_params(S.best_p, &S.c.base, params);
        fill_result(result, &S.best, S.c.invocations, met);
    }
done:
    context_close(&S.c);
    return st;
}

/* FAMC's grid: the residuals' exponent from the start - 2 to + 2 in steps
 * of 0.5, the transforms' and the first frame's one octave either side
 * (81 invocations); translations and weights stay at the start. */
static dmc_status famc_grid(rd_context *c, const dmc_encoder_params *params, rd_point *best, double *best_p,
                            int *have_best, dmc_error *err)
{
    double p[PARAMS] = {0};
    rd_point pt;
    int ir, it, i0;
    for (ir = -4; ir <= 4; ir++)
        for (it = -1; it <= 1; it++)
            for (i0 = -1; i0 <= 1; i0++) {
                dmc_status st;
                p[0] = params->famc_first + i0;
                p[1] = params->famc_translation;
                p[2] = params->famc_transform + it;
                p[3] = params->famc_weight;
                p[4] = params->famc_residual + 0.5 * ir;
                clamp(c, p);
                st = invoke(c, p, 0, &pt, err);
                if (st != DMC_OK)
                    return st;
                keep_if_better(c, c->target.tolerance, &pt, p, best, best_p, have_best);
            }
    return DMC_OK;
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
    double p[PARAMS] = {0}, best_p[PARAMS] = {0};
    rd_point pt, best = {0, 0, 0, 0, 0};
    int have_best = 0, ik, iq, ib;

    if (!anim || !target || !params || !result)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_optimise_exhaustive: NULL argument");
    if (!(target->value > 0) || !isfinite(target->value) ||
        (target->constraint != DMC_RD_DISTORTION && target->constraint != DMC_RD_RATE))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "dmc_optimise_exhaustive: needs a positive distortion or rate target");
    if (!(target->tolerance >= 0) || !isfinite(target->tolerance))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "dmc_optimise_exhaustive: tolerance %g must be finite and not negative", target->tolerance);
    if (anim->triangle_count == 0)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "the animation has no triangles");
    memset(result, 0, sizeof *result);
    st = context_open(&c, anim, target, params, err);
    if (st != DMC_OK)
        goto done;
    if (c.famc) {
        st = famc_grid(&c, params, &best, best_p, &have_best, err);
        if (st != DMC_OK)
            goto done;
    } else
    for (ik = -4; ik <= 4; ik++)
        for (iq = 0; iq < (int)(sizeof qbs / sizeof *qbs); iq++)
            for (ib = 0; ib < (int)(sizeof bs / sizeof *bs); ib++) {
                p[0] = params->k + 0.5 * ik;
                p[1] = qbs[iq];
                p[2] = bs[ib];
                st = invoke(&c, p, 0, &pt, err);
                if (st != DMC_OK)
                    goto done;
                keep_if_better(&c, target->tolerance, &pt, p, &best, best_p, &have_best);
            }
    if (have_best)
        to_params(best_p, &c.base, params);
    fill_result(result, &best, c.invocations, have_best);
done:
    context_close(&c);
    return st;
}
