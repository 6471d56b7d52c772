/*
 * quantise.c - the encoder's quantisers (paper section 4): Coddyc's closed
 * loop along the traversal, the Laplacian coordinates' rounding with the
 * dead zone towards the coder's prediction and noise shaping, the solve
 * that rebuilds the decoder's features, and the geometric stage (the first
 * columns coded with Tutte weights, the others with weights of linear
 * precision) with its automatic choice of columns and prior.
 */
#include "basis.h"
#include "geometric.h"
#include "plan.h"

#include <math.h>
#include <string.h>

/* the geometric stage is kept only if its feature error stays within this
 * factor of the Tutte weights' (a weakly anchored component can drift) */
#define GEOMETRY_GUARD 4.0
/* The quantisers' dead zone towards the coder's prediction, in steps: a
 * tenth of a step of extra error for a cheaper value (round_column). */
#define DEAD_ZONE 0.1
/* The feature error's weight when geometry-column candidates are compared
 * on bits: STED moves by about a third of the error's relative change
 * (measured in docs/BENCHMARKS.md). */
#define GEOMETRY_AUTO_ERROR_WEIGHT (1.0 / 3.0)

/* The mesh neighbours in coder order, as the feature coder takes them. */
dmc_neighbours dmc_enc_coder_neighbours(const encoder_state *e)
{
    dmc_neighbours nb;
    nb.offsets = e->neighbours->offsets;
    nb.neighbours = e->neighbours->neighbours;
    return nb;
}

/* The dead zone: k, or the value one step nearer to the coder's prediction
 * pred when t (the unrounded value, in steps) is within DEAD_ZONE of a step
 * beyond rounding's half step from it (the smaller difference costs fewer
 * bits). */
static int32_t towards_prediction(int32_t k, int64_t pred, double t)
{
    int32_t nearer = k > pred ? k - 1 : k < pred ? k + 1 : k;
    return nearer != k && fabs(t - nearer) < 0.5 + DEAD_ZONE ? nearer : k;
}

/* One column of Coddyc's residuals: each vertex's feature predicted by the
 * parallelogram rule from already decoded ones (paper eq. 7), the residual
 * quantised and the decoder's value used for later predictions (closed
 * loop); tree roots and unused vertices are predicted by the vertex before
 * them. With a weight (>= 0), the same dead zone towards the feature
 * coder's prediction of the residual as the Laplacian's (round_column). */
static void coddyc_column(const encoder_state *e, const segment_work *w, const double *steps, int32_t *q,
                          double *rec, uint32_t j, int weight)
{
    uint32_t V = e->anim->vertex_count, B = w->basis_count, v;
    dmc_neighbours nb = dmc_enc_coder_neighbours(e);
    for (v = 0; v < V; v++) {
        double step = steps[v];
        double pred = dmc_parallelogram_prediction(rec, e->predictors + 3 * (size_t)v, v, j, B);
        double t = (w->features[(size_t)v * B + j] - pred) / step;
        int32_t k = dmc_quantise(w->features[(size_t)v * B + j] - pred, step);
        if (weight >= 0)
            k = towards_prediction(k, dmc_features_prediction(q, B, &nb, v, j, (unsigned)weight), t);
        q[(size_t)v * B + j] = k;
        rec[(size_t)v * B + j] = pred + k * step;
    }
}

/* Coddyc's residuals, column by column: once plainly to learn the feature
 * coder's prediction weight, then again with the dead zone (coddyc_column). */
dmc_status dmc_enc_coddyc_quantise(const encoder_state *e, const segment_work *w, int32_t **q_out,
                                   double **rec_out, dmc_error *err)
{
    uint32_t V = e->anim->vertex_count, B = w->basis_count, j, v;
    double *rec = dmc_alloc_array(e->alloc, (size_t)V * B + 1, sizeof *rec);
    int32_t *q = dmc_alloc_array(e->alloc, (size_t)V * B + 1, sizeof *q);
    double *steps = dmc_alloc_array(e->alloc, (size_t)V + 1, sizeof *steps);
    dmc_neighbours nb = dmc_enc_coder_neighbours(e);
    if (!rec || !q || !steps) {
        dmc_free(e->alloc, rec);
        dmc_free(e->alloc, q);
        dmc_free(e->alloc, steps);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the Coddyc residuals");
    }
    for (v = 0; v < V; v++)
        steps[v] = dmc_enc_row_step(NULL, w, V, v);
    for (j = 0; j < B; j++) {
        coddyc_column(e, w, steps, q, rec, j, -1);
        coddyc_column(e, w, steps, q, rec, j, (int)dmc_features_weight(q, B, &nb, V, j));
    }
    dmc_free(e->alloc, steps);
    if (rec_out)
        *rec_out = rec;
    else
        dmc_free(e->alloc, rec);
    *q_out = q;
    return DMC_OK;
}

/* One column's vertex rows rounded in coder order: y and q hold that
 * column alone, V entries each (a column of the V x B arrays is B entries
 * apart, and on a big mesh the neighbours' updates then miss the cache at
 * every step). With noise shaping, the share S of each rounding error is taken off the
 * targets of the vertex's neighbours not yet rounded: plain rounding
 * leaves independent errors that the solve turns into a smooth field whose
 * strain varies from vertex to vertex; with neighbouring errors partly
 * cancelling, STED falls about 12% for 3-4% more rate. With a weight
 * (>= 0), a dead zone towards the feature coder's prediction: a value one
 * step nearer to it is taken when its error stays within DEAD_ZONE of a
 * step more than rounding's (the smaller difference costs fewer bits).
 * Changes y. */
void dmc_enc_round_column(const encoder_state *e, const dmc_laplacian *lap, const double *steps,
                          const double *parts, double *y, int32_t *q, int weight)
{
    uint32_t V = e->anim->vertex_count, v, k;
    dmc_neighbours nb = dmc_enc_coder_neighbours(e);
    for (v = 0; v < V; v++) {
        double error;
        q[v] = dmc_quantise(y[v], steps[v]);
        if (weight >= 0)
            q[v] = towards_prediction(q[v], dmc_features_prediction(q, 1, &nb, v, 0, (unsigned)weight),
                                      y[v] / steps[v]);
        error = q[v] * steps[v] - y[v];
        for (k = lap->offsets[v]; k < lap->offsets[v + 1]; k++)
            if (parts[k] != 0.0)
                y[lap->neighbours[k]] -= parts[k] * error;
    }
}

/* Each vertex row's step, and the share of its rounding error that each
 * of its later neighbours takes (parts, one per neighbour entry of lap, 0
 * for the earlier ones): the same for every column. Of noise_shaping,
 * each takes a part in proportion to its weight in the row (Tutte's:
 * equal parts; geometric weights favour the near neighbours, whose errors
 * the solve couples most; negative weights take none). steps has V + N
 * entries. */
static void row_quantisers(const encoder_state *e, const dmc_laplacian *lap, const segment_work *w, double *steps,
                           double *parts)
{
    uint32_t V = e->anim->vertex_count, N = lap->anchor_count, v, k;
    double share = e->params->noise_shaping;
    for (v = 0; v < V + N; v++)
        steps[v] = dmc_enc_row_step(lap, w, V, v);
    for (v = 0; v < V; v++) {
        double total = 0.0;
        for (k = lap->offsets[v]; k < lap->offsets[v + 1]; k++) {
            double wk = lap->weights ? (lap->weights[k] > 0.0 ? lap->weights[k] : 0.0) : 1.0;
            parts[k] = lap->neighbours[k] > v ? wk : 0.0;
            total += parts[k];
        }
        for (k = lap->offsets[v]; k < lap->offsets[v + 1]; k++)
            parts[k] = share != 0.0 && total > 0.0 ? share * parts[k] / total : 0.0;
    }
}

/* quantise_columns' work: column c0 + i, with worker scratch of its own
 * (three columns of V). */
typedef struct column_job {
    const encoder_state *e;
    const dmc_laplacian *lap;
    const double *steps, *parts;
    double *y;
    int32_t *q;
    uint32_t B, c0;
    int dead_zone;
    double *scratch[DMC_ENC_MAX_THREADS]; /* target, column: 2 (V + 1) doubles */
    int32_t *qscratch[DMC_ENC_MAX_THREADS]; /* V + 1 */
} column_job;

static void quantise_column(void *ctx, uint32_t i, uint32_t worker)
{
    const column_job *job = ctx;
    const encoder_state *e = job->e;
    uint32_t V = e->anim->vertex_count, B = job->B, j = job->c0 + i, v;
    double *target = job->scratch[worker], *column = target + (size_t)V + 1, *y = job->y;
    int32_t *qcolumn = job->qscratch[worker], *q = job->q;
    dmc_neighbours nb = dmc_enc_coder_neighbours(e);
    for (v = 0; v < V; v++)
        column[v] = y[(size_t)v * B + j];
    if (job->dead_zone)
        memcpy(target, column, (size_t)V * sizeof *target);
    dmc_enc_round_column(e, job->lap, job->steps, job->parts, column, qcolumn, -1);
    if (job->dead_zone) {
        memcpy(column, target, (size_t)V * sizeof *column);
        dmc_enc_round_column(e, job->lap, job->steps, job->parts, column, qcolumn,
                             (int)dmc_features_weight(qcolumn, 1, &nb, V, 0));
    }
    for (v = 0; v < V; v++) {
        q[(size_t)v * B + j] = qcolumn[v];
        y[(size_t)v * B + j] = column[v];
    }
}

/* The encoder's threads for `count` independent pieces of work. */
static uint32_t worker_count(const encoder_state *e, uint32_t count)
{
    uint32_t T = e->params->threads;
    if (T < 1)
        T = 1;
    if (T > DMC_ENC_MAX_THREADS)
        T = DMC_ENC_MAX_THREADS;
    return T < count ? T : count ? count : 1;
}

/* Columns c0..c1 of the coordinates y ((V + N) x B) rounded into q: each
 * column's vertex rows once plainly, to learn the prediction weight the
 * feature coder will choose, then again from the same targets with the
 * dead zone towards that prediction (round_column), unless dead_zone is 0;
 * anchor rows plainly. y's vertex rows are used as scratch. The columns
 * are independent: each is one task of the encoder's threads. */
static dmc_status quantise_columns(const encoder_state *e, const dmc_laplacian *lap, const segment_work *w,
                                   double *y, int32_t *q, uint32_t c0, uint32_t c1, int dead_zone, dmc_error *err)
{
    uint32_t V = e->anim->vertex_count, N = lap->anchor_count, B = w->basis_count, v, j, t;
    uint32_t T = worker_count(e, c1 > c0 ? c1 - c0 : 0);
    double *steps = dmc_alloc_array(e->alloc, (size_t)V + N + 1, sizeof *steps);
    double *parts = dmc_alloc_array(e->alloc, (size_t)lap->offsets[V] + 1, sizeof *parts);
    column_job job;
    int failed = !steps || !parts;
    memset(&job, 0, sizeof job);
    for (t = 0; t < T; t++) {
        job.scratch[t] = dmc_alloc_array(e->alloc, 2 * ((size_t)V + 1), sizeof(double));
        job.qscratch[t] = dmc_alloc_array(e->alloc, (size_t)V + 1, sizeof(int32_t));
        failed |= !job.scratch[t] || !job.qscratch[t];
    }
    if (!failed) {
        row_quantisers(e, lap, w, steps, parts);
        job.e = e;
        job.lap = lap;
        job.steps = steps;
        job.parts = parts;
        job.y = y;
        job.q = q;
        job.B = B;
        job.c0 = c0;
        job.dead_zone = dead_zone;
        dmc_enc_parallel(T, c1 > c0 ? c1 - c0 : 0, quantise_column, &job);
        for (v = V; v < V + N; v++)
            for (j = c0; j < c1; j++)
                q[(size_t)v * B + j] = dmc_quantise(y[(size_t)v * B + j], steps[v]);
    }
    for (t = 0; t < T; t++) {
        dmc_free(e->alloc, job.scratch[t]);
        dmc_free(e->alloc, job.qscratch[t]);
    }
    dmc_free(e->alloc, steps);
    dmc_free(e->alloc, parts);
    if (failed)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the quantiser");
    return DMC_OK;
}

/* The quantised Laplacian coordinates of the features: (V + N) x B. */
dmc_status dmc_enc_segment_quantise(const encoder_state *e, const dmc_laplacian *lap,
                                    const segment_work *w, int32_t **q_out, dmc_error *err)
{
    uint32_t V = e->anim->vertex_count, N = lap->anchor_count, B = w->basis_count;
    size_t n = ((size_t)V + N) * B;
    double *y = dmc_alloc_array(e->alloc, n + 1, sizeof *y);
    int32_t *q = dmc_alloc_array(e->alloc, n + 1, sizeof *q);
    if (!y || !q) {
        dmc_free(e->alloc, y);
        dmc_free(e->alloc, q);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the Laplacian coordinates");
    }
    if (B > 0) {
        dmc_status st;
        dmc_laplacian_apply(lap, w->features, B, y);
        st = quantise_columns(e, lap, w, y, q, 0, B, 1, err);
        if (st != DMC_OK) {
            dmc_free(e->alloc, y);
            dmc_free(e->alloc, q);
            return st;
        }
    }
    dmc_free(e->alloc, y);
    *q_out = q;
    return DMC_OK;
}

/* dmc_enc_decoder_solve's work: the columns of part i of `parts` (the
 * solve of a column does not depend on the columns solved with it). */
typedef struct solve_job {
    const encoder_state *e;
    const dmc_laplacian *lap;
    dmc_lap_factor *chol;
    const int32_t *q;
    const double *steps;
    float *features;
    uint32_t B, c0, n, parts;
    dmc_status *status; /* parts */
    dmc_error *err;     /* parts */
} solve_job;

static void solve_part(void *ctx, uint32_t i, uint32_t worker)
{
    solve_job *job = ctx;
    uint32_t a = job->c0 + (uint32_t)((uint64_t)job->n * i / job->parts);
    uint32_t b = job->c0 + (uint32_t)((uint64_t)job->n * (i + 1) / job->parts);
    (void)worker;
    job->status[i] = dmc_laplacian_solve_columns(job->e->alloc, job->lap, job->chol, job->q, job->B, a, b,
                                                 job->steps, job->features, &job->err[i]);
}

/* The most columns one solve takes at once: its right-hand sides and
 * solutions are 16 (2 V + N) bytes a column (at 452k vertices and 45
 * columns, 330 MB in one piece). At 113k vertices and one thread, 16
 * columns a part encode as fast as all 48 at once (8: 15% slower). */
#define SOLVE_COLUMNS 16u

/* Columns [c0, c1) of q solved exactly as the decoder solves them (its
 * portable factor chol of lap's normal matrix) into features (column j at
 * j * V, floats), in parts of at most SOLVE_COLUMNS columns, as many a
 * thread, up to `threads` at once (concurrent solves on one factor are
 * safe: cholesky.h). */
dmc_status dmc_enc_decoder_solve(const encoder_state *e, const dmc_laplacian *lap, dmc_lap_factor *chol,
                                 const segment_work *w, const int32_t *q, uint32_t c0, uint32_t c1,
                                 float *features, dmc_error *err)
{
    uint32_t V = e->anim->vertex_count, N = lap->anchor_count, i, n = c1 > c0 ? c1 - c0 : 0;
    uint32_t T = worker_count(e, n), parts = (n + SOLVE_COLUMNS - 1) / SOLVE_COLUMNS;
    double *steps = dmc_alloc_array(e->alloc, (size_t)V + N + 1, sizeof *steps);
    dmc_status st = DMC_OK;
    if (!steps)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for a feature solve");
    for (i = 0; i < V + N; i++)
        steps[i] = dmc_enc_row_step(lap, w, V, i);
    parts = (parts + T - 1) / T * T; /* a whole number of parts a thread */
    if (parts <= 1)
        st = dmc_laplacian_solve_columns(e->alloc, lap, chol, q, w->basis_count, c0, c1, steps, features, err);
    else {
        solve_job *job = dmc_alloc_zeroed(e->alloc, 1, sizeof *job);
        dmc_status *status = dmc_alloc_array(e->alloc, parts, sizeof *status);
        dmc_error *errors = dmc_alloc_zeroed(e->alloc, parts, sizeof *errors);
        if (!job || !status || !errors)
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for a feature solve");
        else {
            job->e = e;
            job->lap = lap;
            job->chol = chol;
            job->q = q;
            job->steps = steps;
            job->features = features;
            job->B = w->basis_count;
            job->c0 = c0;
            job->n = n;
            job->parts = parts;
            job->status = status;
            job->err = errors;
            dmc_enc_parallel(T, parts, solve_part, job);
            for (i = 0; i < parts && st == DMC_OK; i++) /* the first part's error */
                if (status[i] != DMC_OK) {
                    st = status[i];
                    if (err)
                        *err = errors[i];
                }
        }
        dmc_free(e->alloc, job);
        dmc_free(e->alloc, status);
        dmc_free(e->alloc, errors);
    }
    dmc_free(e->alloc, steps);
    return st;
}

/* Squared errors of columns j0 .. j1-1 of the decoder's features (column
 * j at j * V) against the segment's into errors[j - j0]: each column's sum
 * over the vertices in order, taken a vertex row at a time for up to
 * ERROR_GROUP columns (the segment's features are rows of B: a column at
 * a time would touch a cache line for every entry). */
#define ERROR_GROUP 64u
static void column_errors(const segment_work *w, const float *features, uint32_t V, uint32_t j0, uint32_t j1,
                          double *errors)
{
    uint32_t B = w->basis_count, v, j, g0, g1;
    for (g0 = j0; g0 < j1; g0 = g1) {
        double *sum = errors + (g0 - j0);
        g1 = j1 - g0 < ERROR_GROUP ? j1 : g0 + ERROR_GROUP;
        for (j = g0; j < g1; j++)
            sum[j - g0] = 0.0;
        for (v = 0; v < V; v++) {
            const double *row = w->features + (size_t)v * B;
            for (j = g0; j < g1; j++) {
                double d = (double)features[(size_t)j * V + v] - row[j];
                sum[j - g0] += d * d;
            }
        }
    }
}

/* Their sum over columns C .. B-1, in column order. */
static double feature_error(const segment_work *w, const float *features, uint32_t V, uint32_t C)
{
    uint32_t B = w->basis_count, j, j0, j1;
    double sum = 0.0, errors[ERROR_GROUP];
    for (j0 = C; j0 < B; j0 = j1) {
        j1 = B - j0 < ERROR_GROUP ? B : j0 + ERROR_GROUP;
        column_errors(w, features, V, j0, j1, errors);
        for (j = j0; j < j1; j++)
            sum += errors[j - j0];
    }
    return sum;
}

/* The guard's reference: columns C .. B-1 with Tutte weights, rounded
 * plainly (only errors are compared) and solved as the decoder would; the
 * squared feature error of each column into errors[j] (when not NULL) and
 * their sum into *total. */
static dmc_status tutte_errors(const encoder_state *e, const segment_work *w, uint32_t C, double *errors,
                               double *total, dmc_error *err)
{
    const dmc_alloc *alloc = e->alloc;
    uint32_t V = e->anim->vertex_count, N = e->lap->anchor_count, B = w->basis_count, j;
    size_t n = ((size_t)V + N) * B;
    double *y = dmc_alloc_array(alloc, n + 1, sizeof *y);
    int32_t *qt = dmc_alloc_array(alloc, n + 1, sizeof *qt);
    float *ft = dmc_alloc_array(alloc, (size_t)V * B + 1, sizeof *ft);
    dmc_status st = DMC_OK;
    *total = 0.0;
    if (!y || !qt || !ft)
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the geometric stage");
    if (st == DMC_OK) {
        dmc_laplacian_apply(e->lap, w->features, B, y);
        st = quantise_columns(e, e->lap, w, y, qt, C, B, 0, err);
    }
    dmc_free(alloc, y); /* not needed by the solve */
    y = NULL;
    if (st == DMC_OK)
        st = dmc_enc_decoder_solve(e, e->lap, e->tutte, w, qt, C, B, ft, err);
    if (st == DMC_OK && errors) {
        column_errors(w, ft, V, C, B, errors + C);
        for (j = C; j < B; j++)
            *total += errors[j];
    } else if (st == DMC_OK)
        *total = feature_error(w, ft, V, C);
    dmc_free(alloc, y);
    dmc_free(alloc, qt);
    dmc_free(alloc, ft);
    return st;
}

/* The candidates' first stage: columns 0 .. count-1 quantised with Tutte
 * weights (with the dead zone) and solved as the decoder would, once for
 * every candidate (a column's rounding and solve do not depend on the
 * columns taken with it, so candidate C's are the first C of these). */
typedef struct tutte_columns {
    uint32_t count;
    int32_t *q;      /* (V + N) x count */
    float *features; /* column j at j * V */
} tutte_columns;

static void tutte_columns_free(const dmc_alloc *alloc, tutte_columns *tc)
{
    dmc_free(alloc, tc->q);
    dmc_free(alloc, tc->features);
    memset(tc, 0, sizeof *tc);
}

/* q and features serve as scratch ((V + N) x B and V x B, the candidates'
 * arrays, which they overwrite). */
static dmc_status tutte_columns_solve(const encoder_state *e, const segment_work *w, uint32_t count, int32_t *q,
                                      float *features, tutte_columns *tc, dmc_error *err)
{
    const dmc_alloc *alloc = e->alloc;
    uint32_t V = e->anim->vertex_count, N = e->lap->anchor_count, B = w->basis_count, j;
    size_t rows = (size_t)V + N, i;
    double *y = dmc_alloc_array(alloc, rows * B + 1, sizeof *y);
    dmc_status st;
    memset(tc, 0, sizeof *tc);
    tc->count = count;
    tc->q = dmc_alloc_array(alloc, rows * count + 1, sizeof *tc->q);
    tc->features = dmc_alloc_array(alloc, (size_t)V * count + 1, sizeof *tc->features);
    if (!y || !tc->q || !tc->features) {
        dmc_free(alloc, y);
        tutte_columns_free(alloc, tc);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the geometric stage");
    }
    dmc_laplacian_apply(e->lap, w->features, B, y);
    st = quantise_columns(e, e->lap, w, y, q, 0, count, 1, err);
    dmc_free(alloc, y); /* not held over the solve */
    if (st == DMC_OK)
        st = dmc_enc_decoder_solve(e, e->lap, e->tutte, w, q, 0, count, features, err);
    if (st != DMC_OK) {
        tutte_columns_free(alloc, tc);
        return st;
    }
    for (i = 0; i < rows; i++)
        for (j = 0; j < count; j++)
            tc->q[i * count + j] = q[i * B + j];
    memcpy(tc->features, features, (size_t)V * count * sizeof *tc->features);
    return DMC_OK;
}

/* Candidate C's first stage (C <= tc->count) into q ((V + N) x B) and
 * features (V x B, column j at j * V). */
static void tutte_columns_take(const tutte_columns *tc, uint32_t V, uint32_t N, uint32_t B, uint32_t C, int32_t *q,
                               float *features)
{
    size_t i;
    uint32_t j;
    for (i = 0; i < (size_t)V + N; i++)
        for (j = 0; j < C; j++)
            q[i * B + j] = tc->q[i * tc->count + j];
    memcpy(features, tc->features, (size_t)V * C * sizeof *features);
}

/* The factor the geometric weights are factored into: the plan's own for
 * them, or, where nothing needs Tutte's factor after this segment's
 * geometric stage (e->tutte_last_use), Tutte's itself, so that one numeric
 * factor is held rather than two (the same pattern and analysis: the same
 * bits). */
static dmc_lap_factor *geometric_factor(const encoder_state *e)
{
    return e->tutte_last_use ? e->tutte : e->geometric;
}

/* Two-stage Laplacian coding (FORMAT.md, "Geometric weights"): the first C
 * basis vectors with the Tutte Laplacian; the segment's first frame rebuilt
 * from them as the decoder will; the rest with weights of linear precision
 * on that frame (the first stage's columns from tc, solved once for every
 * candidate), refactored into `factor` (Tutte's pattern). Fills q
 * ((V + N) x B) and, when `features` is not NULL,
 * the decoder's features (V x B floats, column j at j * V). With
 * tutte_column_error (each column's squared feature error with Tutte's
 * weights), the guard: the candidate fails when its error is more than
 * GEOMETRY_GUARD times theirs; NULL: no guard (the optimiser's held
 * samples, whose centre passed it). Returns DMC_STATUS_REJECTED when the
 * geometric normal matrix does not factor or the guard trips (the caller
 * tries the next candidate, or codes the segment with Tutte weights
 * alone); any other error is the caller's to report. */
static dmc_status geometric_quantise(const encoder_state *e, const segment_work *w, const segment_coded *c,
                                     const tutte_columns *tc, uint32_t C, uint32_t prior, dmc_lap_factor *factor,
                                     const double *tutte_column_error, int32_t *q, float *features, dmc_error *err)
{
    const dmc_alloc *alloc = e->alloc;
    uint32_t V = e->anim->vertex_count, N = e->lap->anchor_count, B = w->basis_count, F = w->frames, a, j;
    size_t n = ((size_t)V + N) * B;
    double *y = NULL, *weights = NULL;
    float *own = features ? NULL : dmc_alloc_array(alloc, (size_t)V * B + 1, sizeof *own);
    float *feat = features ? features : own, *frame = dmc_alloc_array(alloc, (size_t)V * 3 + 1, sizeof *frame);
    float *basis0 = dmc_alloc_array(alloc, (size_t)3 * B + 1, sizeof *basis0), mean0[3];
    dmc_laplacian geo;
    dmc_status st = DMC_OK;
    if (!feat || !frame || !basis0) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the geometric stage");
        goto done;
    }
    tutte_columns_take(tc, V, N, B, C, q, feat);
    /* the decoder's floats of frame 0: mean[a F] and basis[(a F) B + j] */
    for (a = 0; a < 3; a++) {
        mean0[a] = (float)c->mean_q[(size_t)a * F];
        for (j = 0; j < B; j++)
            basis0[(size_t)a * B + j] = (float)c->basis_q[(size_t)j * 3 * F + (size_t)a * F];
    }
    dmc_stage_frame(mean0, basis0, feat, V, 1, B, C, frame);
    st = dmc_geometric_weights(alloc, e->lap, e->tris, e->anim->triangle_count, frame, GEOMETRY_BLEND, prior,
                               &weights, err);
    if (st != DMC_OK)
        goto done;
    geo = *e->lap;
    geo.weights = weights;
    /* the decoder factors this matrix: it must be positive definite (and
     * finite); if it is not, this candidate's stage frame is unusable */
    st = dmc_laplacian_refactor(alloc, &geo, factor, err);
    if (st == DMC_ERROR_BAD_DATA)
        st = DMC_STATUS_REJECTED;
    if (st != DMC_OK)
        goto done;
    y = dmc_alloc_array(alloc, n + 1, sizeof *y);
    if (!y) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the geometric stage");
        goto done;
    }
    dmc_laplacian_apply(&geo, w->features, B, y);
    st = quantise_columns(e, &geo, w, y, q, C, B, 1, err);
    dmc_free(alloc, y); /* nor over the solve */
    y = NULL;
    if (st == DMC_OK)
        st = dmc_enc_decoder_solve(e, &geo, factor, w, q, C, B, feat, err);
    if (st == DMC_OK && tutte_column_error) {
        /* the guard: the same columns with Tutte weights */
        double geo_error = feature_error(w, feat, V, C), tutte_error = 0.0;
        for (j = C; j < B; j++)
            tutte_error += tutte_column_error[j];
        if (geo_error > GEOMETRY_GUARD * tutte_error)
            st = DMC_STATUS_REJECTED;
    }
done:
    dmc_free(alloc, weights);
    dmc_free(alloc, y);
    dmc_free(alloc, own);
    dmc_free(alloc, frame);
    dmc_free(alloc, basis0);
    return st;
}

/* The geometry columns of a segment of B basis vectors (0: Tutte alone;
 * DMC_GEOMETRY_COLUMNS_AUTO: chosen per segment). */
uint32_t dmc_enc_geometry_columns(const encoder_state *e, uint32_t B)
{
    uint32_t C = e->params->geometry_columns, fewest = C == DMC_GEOMETRY_COLUMNS_AUTO ? GEOMETRY_AUTO_FIRST : C;
    return e->predictors || !e->tutte || fewest >= B ? 0 : C;
}

/* The bits the feature coder spends on q (a scratch encode). */
static double feature_bits(const encoder_state *e, const segment_work *w, const int32_t *q, dmc_status *st,
                           dmc_error *err)
{
    dmc_buf scratch;
    dmc_rc_encoder rc;
    dmc_neighbours nb = dmc_enc_coder_neighbours(e);
    double bits;
    dmc_buf_init(&scratch, e->alloc);
    dmc_rc_encoder_init(&rc, &scratch);
    dmc_features_encode(e->alloc, &rc, q, e->anim->vertex_count, e->lap->anchor_count, w->basis_count, &nb);
    dmc_rc_encoder_finish(&rc);
    bits = 8.0 * (double)scratch.size;
    if (scratch.failed)
        *st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the geometry columns' trial");
    dmc_buf_free(&scratch);
    return bits;
}

/* The geometric stage's choice: the stage-1 frame's fidelity grows with
 * every column it takes, but those columns lose the geometric weights; and
 * a stronger prior gives smaller coordinates but a less well conditioned
 * solve. Each candidate is coded in full and the one with the lowest
 * bits + w n / (2 ln 2) ln(D) wins: D the squared error of the decoder's
 * features, n the number of coded values (at a rate-distortion balance, a
 * bit per value buys a factor of 4 in D) and w = GEOMETRY_AUTO_ERROR_WEIGHT,
 * because STED follows only part of a change in D between candidates (its
 * own measure of edges, and the basis and truncation errors that both
 * share). The candidates: at C = first, each of the prior_count priors;
 * then C = first + 1 .. last with the prior that won. With guard, each
 * candidate must also pass the guard (geometric_quantise). Leaves the
 * winner's q and features in c and returns its C and prior; C = 0 when no
 * candidate's geometric matrix factors (Tutte alone). */
/* One candidate of the choice, coded with arrays of its own. */
typedef struct geo_candidate {
    uint32_t C, prior;
    int32_t *q;        /* (V + N) x B */
    float *features;   /* V x B, column j at j * V */
    double J;          /* its cost (dmc_enc_geometric_choose) */
    dmc_status st;     /* DMC_STATUS_REJECTED: it falls back */
    dmc_error err;
} geo_candidate;

/* Codes candidate g, refactoring `factor`, and takes its cost. */
static dmc_status candidate_cost(const encoder_state *e, const segment_work *w, const segment_coded *c,
                                 const tutte_columns *tc, const double *tutte_column_error, dmc_lap_factor *factor,
                                 geo_candidate *g, dmc_error *err)
{
    uint32_t V = e->anim->vertex_count;
    double values = (double)V * w->basis_count;
    dmc_status st = geometric_quantise(e, w, c, tc, g->C, g->prior, factor, tutte_column_error, g->q, g->features,
                                       err);
    if (st == DMC_OK)
        g->J = feature_bits(e, w, g->q, &st, err) + GEOMETRY_AUTO_ERROR_WEIGHT * values / (2.0 * log(2.0)) *
                                                        log(feature_error(w, g->features, V, 0) + 1e-300);
    return st;
}

/* The first C's candidates (one per prior) at once: each on e's threads
 * shared out, the first into `shared` (the factor a single candidate
 * would take), the others into factors of their own, analysed in the
 * task (the same pattern and ordering: the same bits). Candidates are
 * independent; only the choice between them, made after, is in order. */
typedef struct candidates_job {
    encoder_state e;
    dmc_encoder_params params;
    const segment_work *w;
    const segment_coded *c;
    const tutte_columns *tc;
    const double *tutte_column_error;
    dmc_lap_factor *shared;
    geo_candidate *cand;
} candidates_job;

static void candidate_task(void *ctx, uint32_t i, uint32_t worker)
{
    candidates_job *job = ctx;
    geo_candidate *g = &job->cand[i];
    dmc_lap_factor *own = NULL;
    (void)worker;
    g->st = i == 0 ? DMC_OK : dmc_laplacian_factor(job->e.alloc, job->e.lap, DMC_FACTOR_SYMBOLIC, &own, &g->err);
    if (g->st == DMC_OK)
        g->st = candidate_cost(&job->e, job->w, job->c, job->tc, job->tutte_column_error, i == 0 ? job->shared : own,
                               g, &g->err);
    dmc_lap_factor_destroy(own);
}

/* The winner so far takes c's arrays' place (the loser's arrays, c's
 * old ones, take the next candidate); c->features only when wanted. */
static void keep_winner(segment_coded *c, geo_candidate *g)
{
    int32_t *tq = c->q;
    c->q = g->q;
    g->q = tq;
    if (c->features) {
        float *tf = c->features;
        c->features = g->features;
        g->features = tf;
    }
}

/* Runs candidates cand[0 .. count) on `threads` (their arrays allocated
 * but the first's), into their st and J. */
static dmc_status candidates_at_once(const encoder_state *e, const segment_work *w, const segment_coded *c,
                                     const tutte_columns *tc, const double *tutte_column_error, uint32_t threads,
                                     geo_candidate *cand, uint32_t count, dmc_error *err)
{
    const dmc_alloc *alloc = e->alloc;
    uint32_t V = e->anim->vertex_count, N = e->lap->anchor_count, B = w->basis_count, k;
    candidates_job *job = dmc_alloc_zeroed(alloc, 1, sizeof *job);
    int failed = !job;
    for (k = 1; k < count; k++) {
        cand[k].q = dmc_alloc_array(alloc, ((size_t)V + N) * B + 1, sizeof *cand[k].q);
        cand[k].features = dmc_alloc_array(alloc, (size_t)V * B + 1, sizeof *cand[k].features);
        failed |= !cand[k].q || !cand[k].features;
    }
    if (failed) {
        dmc_free(alloc, job);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the geometry columns' trial");
    }
    job->e = *e;
    job->params = *e->params;
    job->params.threads = threads < count ? 1 : threads / count;
    job->e.params = &job->params;
    job->w = w;
    job->c = c;
    job->tc = tc;
    job->tutte_column_error = tutte_column_error;
    job->shared = geometric_factor(e);
    job->cand = cand;
    dmc_enc_parallel(threads, count, candidate_task, job);
    dmc_free(alloc, job);
    return DMC_OK;
}

/* At most this many priors are tried at once (their factors held together). */
#define GEOMETRY_MAX_PRIORS 8u

dmc_status dmc_enc_geometric_choose(const encoder_state *e, const segment_work *w, uint32_t first, uint32_t last,
                                    const uint32_t *priors, uint32_t prior_count, int guard, segment_coded *c,
                                    uint32_t *C_out, uint32_t *prior_out, dmc_error *err)
{
    const dmc_alloc *alloc = e->alloc;
    uint32_t V = e->anim->vertex_count, N = e->lap->anchor_count, B = w->basis_count, C, k, count;
    uint32_t best_prior = priors[0], threads = worker_count(e, prior_count);
    size_t n = ((size_t)V + N) * B;
    double best = HUGE_VAL;
    double *tutte_column_error = dmc_alloc_array(alloc, (size_t)B + 1, sizeof *tutte_column_error), total;
    const double *guard_error = guard ? tutte_column_error : NULL;
    geo_candidate cand[GEOMETRY_MAX_PRIORS];
    tutte_columns tc;
    dmc_status st = DMC_OK;
    *C_out = 0;
    *prior_out = 0;
    memset(&tc, 0, sizeof tc);
    memset(cand, 0, sizeof cand);
    cand[0].q = dmc_alloc_array(alloc, n + 1, sizeof *cand[0].q);
    cand[0].features = dmc_alloc_array(alloc, (size_t)V * B + 1, sizeof *cand[0].features);
    if (!cand[0].q || !cand[0].features || !tutte_column_error)
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the geometry columns' trial");
    if (st == DMC_OK && guard) /* the guard's reference, once for every candidate */
        st = tutte_errors(e, w, first, tutte_column_error, &total, err);
    /* every solve with Tutte's factor before the first geometric refactor */
    if (st == DMC_OK && first < B)
        st = tutte_columns_solve(e, w, last < B ? last : B - 1, cand[0].q, cand[0].features, &tc, err);
    /* the candidates: at C = first, one per prior (at once on more than
     * one thread); then C = first + 1 .. last with the prior that won;
     * the first lowest cost in this order wins */
    for (C = first; st == DMC_OK && C <= last && C < B; C++) {
        count = C == first ? prior_count : 1u;
        if (count > GEOMETRY_MAX_PRIORS)
            count = GEOMETRY_MAX_PRIORS;
        for (k = 0; k < count; k++) {
            cand[k].C = C;
            cand[k].prior = C > first ? best_prior : priors[k];
        }
        if (count > 1 && threads > 1)
            st = candidates_at_once(e, w, c, &tc, guard_error, threads, cand, count, err);
        for (k = 0; st == DMC_OK && k < count; k++) {
            geo_candidate *g = &cand[k];
            if (count > 1 && threads > 1) {
                st = g->st;
                if (st != DMC_OK && st != DMC_STATUS_REJECTED && err)
                    *err = g->err;
            } else {
                g->q = cand[0].q; /* one after the other, in the first's arrays */
                g->features = cand[0].features;
                st = candidate_cost(e, w, c, &tc, guard_error, geometric_factor(e), g, err);
                cand[0].q = g->q;
                cand[0].features = g->features;
            }
            if (st == DMC_STATUS_REJECTED) { /* this candidate falls back: try the next */
                st = DMC_OK;
                continue;
            }
            if (st == DMC_OK && g->J < best) {
                best = g->J;
                *C_out = C;
                *prior_out = best_prior = g->prior;
                keep_winner(c, g);
                if (!(count > 1 && threads > 1)) {
                    cand[0].q = g->q;
                    cand[0].features = g->features;
                }
            }
        }
        for (k = 1; k < count; k++) { /* the first's arrays take the next candidates */
            if (count > 1 && threads > 1) {
                dmc_free(alloc, cand[k].q);
                dmc_free(alloc, cand[k].features);
            }
            cand[k].q = NULL;
            cand[k].features = NULL;
        }
    }
    tutte_columns_free(alloc, &tc);
    dmc_free(alloc, cand[0].q);
    dmc_free(alloc, cand[0].features);
    dmc_free(alloc, tutte_column_error);
    return st;
}
