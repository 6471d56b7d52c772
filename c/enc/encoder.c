/*
 * encoder.c - the .dmc encoder: connectivity, then per segment the PCA of
 * the trajectories, the quantised basis, and the Laplacian-coded features
 * (paper section 4; docs/FORMAT.md).
 */
#include "basis.h"
#include "connectivity.h"
#include "permutation.h"
#include "container.h"
#include "anchors.h"
#include "vmap.h"
#include "plan.h"
#include "famc_chunk.h"

#include <math.h>

#define DEFAULT_SEGMENT_FRAMES 400
/* the last candidate of the automatic geometry columns (plan.h) */
#define GEOMETRY_AUTO_LAST 4u
/* The priors of the geometric weights tried, as exponents of 1 / length in
 * quarters (geometric.h): 1 / sqrt(length) and 1 / length^1.25. No single
 * prior is best on every shared sequence, and the two bracket the best one
 * of each (the sweep is in docs/BENCHMARKS.md, "Anchors, weights, steps
 * and basis"). */
static const uint32_t geometry_priors[] = {2u, 5u};

void dmc_encoder_params_default(dmc_encoder_params *p)
{
    if (!p)
        return;
    p->basis_count = 48;
    p->k = 4.0;
    p->qb = 12.0;
    p->anchor_count = 0;
    p->segment_frames = 0;
    p->seed = 1;
    p->keep_order = 0;
    p->anchor_trials = 4;
    p->mode = DMC_MODE_LAPLACIAN;
    p->step_adapt = DMC_STEP_ADAPT_AUTO;
    p->basis_adapt = 1.0;
    p->noise_shaping = 0.5;
    p->geometry_columns = DMC_GEOMETRY_COLUMNS_AUTO;
    {
        /* FAMC's defaults are its encoder's (famc_fit.c) */
        dmc_famc_params f;
        dmc_famc_params_default(&f);
        p->famc_first = f.q_first;
        p->famc_translation = f.q_translation;
        p->famc_transform = f.q_transform;
        p->famc_weight = f.q_weight;
        p->famc_residual = f.q_residual;
        p->famc_threshold = f.threshold;
    }
    p->vertex_map = NULL;
    p->part_values = 0;
    p->threads = 0;
    p->patch_vertices = 0;
}

void dmc_buffer_free(const dmc_allocator *allocator, void *buffer)
{
    dmc_alloc alloc;
    dmc_alloc_init(&alloc, allocator);
    dmc_free(&alloc, buffer);
}

dmc_status dmc_vertex_order(const dmc_animation *anim, const dmc_allocator *allocator,
                            uint32_t *new_to_old, dmc_error *err)
{
    dmc_alloc alloc;
    dmc_buf scratch;
    dmc_status st;
    if (!anim || !new_to_old)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_vertex_order: NULL argument");
    dmc_alloc_init(&alloc, allocator);
    dmc_buf_init(&scratch, &alloc);
    st = dmc_connectivity_encode(&alloc, anim->vertex_count, anim->triangles, anim->triangle_count,
                                 &scratch, new_to_old, NULL, err);
    dmc_buf_free(&scratch);
    return st;
}

/* FAMC's exponents: a step of l 2^-q within 2^-64 .. 2^64 of l keeps
 * every product of the reconstruction finite. */
static dmc_status check_famc_params(const dmc_encoder_params *p, dmc_error *err)
{
    const double q[5] = {p->famc_first, p->famc_translation, p->famc_transform, p->famc_weight, p->famc_residual};
    static const char *const names[5] = {"first-frame", "translation", "transform", "weight", "residual"};
    int i;
    for (i = 0; i < 5; i++)
        if (!isfinite(q[i]) || q[i] < -64.0 || q[i] > 64.0)
            return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "FAMC %s exponent %g: must be within -64..64", names[i],
                            q[i]);
    if (!isfinite(p->famc_threshold) || p->famc_threshold < 0.0)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "FAMC cluster threshold %g: must be finite and >= 0",
                        p->famc_threshold);
    return DMC_OK;
}

dmc_status dmc_enc_check_params(const dmc_encoder_params *p, dmc_error *err)
{
    if (!isfinite(p->k) || p->k < -30.0 || p->k > 30.0)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "feature quantisation k = %g: must be within -30..30", p->k);
    if (!isfinite(p->qb) || p->qb < 2.0 || p->qb > 28.0)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "basis quantisation QB = %g: must be within 2..28", p->qb);
    if (p->mode != DMC_MODE_LAPLACIAN && p->mode != DMC_MODE_CODDYC && p->mode != DMC_MODE_FAMC)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "coding mode %d: must be 0 (Laplacian), 1 (Coddyc) or 2 (FAMC)",
                        (int)p->mode);
    if (p->mode == DMC_MODE_FAMC) {
        dmc_status st = check_famc_params(p, err);
        if (st != DMC_OK)
            return st;
    }
    if (!isfinite(p->basis_adapt) || p->basis_adapt < 0.0 || p->basis_adapt > 2.0)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "basis step adaptation %g: must be within 0..2", p->basis_adapt);
    if (p->geometry_columns > DMC_SEGM_GEOMETRY_MASK && p->geometry_columns != DMC_GEOMETRY_COLUMNS_AUTO)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "geometry columns %u: must be within 0..%u or DMC_GEOMETRY_COLUMNS_AUTO",
                        p->geometry_columns, DMC_SEGM_GEOMETRY_MASK);
    if (!isfinite(p->noise_shaping) || p->noise_shaping < 0.0 || p->noise_shaping > 1.0)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "noise shaping %g: must be within 0..1", p->noise_shaping);
    if (p->step_adapt != DMC_STEP_ADAPT_AUTO && (!isfinite(p->step_adapt) || p->step_adapt < 0.0 || p->step_adapt > 2.0))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "step adaptation %g: must be within 0..2 or DMC_STEP_ADAPT_AUTO", p->step_adapt);
    if (p->basis_count > 65535)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "%u basis vectors: at most 65535", p->basis_count);
    if (p->patch_vertices != 0 && p->patch_vertices < DMC_PATCH_MIN)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "patches of %u vertices: 0 (automatic) or at least %u",
                        p->patch_vertices, DMC_PATCH_MIN);
    return DMC_OK;
}

/* The automatic settings as dmc_encode takes them (dmc_optimise resolves
 * DMC_STEP_ADAPT_AUTO by its metric before). */
void dmc_enc_resolve_params(dmc_encoder_params *p)
{
    if (p->step_adapt == DMC_STEP_ADAPT_AUTO)
        p->step_adapt = 1.0;
}

/* What dmc_encode and the evaluator refuse before any work. */
dmc_status dmc_enc_check_input(const dmc_animation *anim, const dmc_encoder_params *params, dmc_error *err)
{
    dmc_status st = dmc_enc_check_params(params, err);
    if (st != DMC_OK)
        return st;
    if (anim->triangle_count == 0)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "the animation has no triangles (a point cache needs --mesh)");
    st = dmc_animation_check_finite(anim, err);
    if (st == DMC_OK && params->vertex_map)
        st = dmc_vmap_check(anim, params->vertex_map, err);
    return st;
}

/* Average length of the mesh's distinct edges over all frames (the l of the
 * quantisation step), in input vertex numbering. */
static double average_edge_length(const dmc_animation *anim, const dmc_laplacian *lap,
                                  const uint32_t *new_to_old)
{
    uint32_t V = anim->vertex_count, F = anim->frame_count, f, i, j;
    double sum = 0.0;
    uint64_t count = 0;
    for (f = 0; f < F; f++) {
        const float *p = anim->positions + (size_t)f * V * 3;
        for (i = 0; i < V; i++)
            for (j = lap->offsets[i]; j < lap->offsets[i + 1]; j++) {
                uint32_t n = lap->neighbours[j];
                const float *a, *b;
                double dx, dy, dz;
                if (n < i && !(lap->patch && lap->patch[n] != lap->patch[i]))
                    continue; /* each edge once: a row lists a neighbour in an earlier patch alone */
                a = p + 3 * (size_t)new_to_old[i];
                b = p + 3 * (size_t)new_to_old[n];
                dx = (double)a[0] - b[0];
                dy = (double)a[1] - b[1];
                dz = (double)a[2] - b[2];
                sum += sqrt(dx * dx + dy * dy + dz * dz);
                count++;
            }
    }
    return count ? sum / (double)count : 0.0;
}

/* A length scale for meshes whose edges all have length 0. */
static double bounding_diagonal(const dmc_animation *anim)
{
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}, s = 0;
    size_t i, n = (size_t)anim->vertex_count * anim->frame_count * 3;
    for (i = 0; i < n; i++) {
        if (anim->positions[i] < lo[i % 3]) lo[i % 3] = anim->positions[i];
        if (anim->positions[i] > hi[i % 3]) hi[i % 3] = anim->positions[i];
    }
    for (i = 0; i < 3; i++)
        s += (hi[i] - lo[i]) * (hi[i] - lo[i]);
    return sqrt(s);
}


void dmc_enc_segment_coded_free(const dmc_alloc *alloc, segment_coded *c)
{
    dmc_free(alloc, c->q);
    dmc_free(alloc, c->rec);
    dmc_free(alloc, c->features);
    dmc_free(alloc, c->mean_q);
    dmc_free(alloc, c->basis_q);
    memset(c, 0, sizeof *c);
}

void dmc_enc_segment_free(const dmc_alloc *alloc, segment_work *w)
{
    dmc_pca_free(alloc, &w->pca);
    dmc_free(alloc, w->features);
    dmc_free(alloc, w->step_exp);
    dmc_free(alloc, w->basis_exp);
    dmc_free(alloc, w->basis_lambda_exp);
    memset(w, 0, sizeof *w);
}

/* Per-vertex step exponents: STED's spatial part measures each edge's
 * change relative to its length, so a vertex whose edges are short needs a
 * proportionally finer step, and one with long edges can take a coarser one
 * (the error that minimises the sum of relative errors at a given rate is
 * proportional to the length): x = 4 gamma log2(l_v / l), l_v the vertex's
 * mean incident edge length over the segment's frames. The field x is then
 * smoothed (STEP_SMOOTHING rounds, each vertex taking the mean of itself
 * and its neighbours) and rounded to even exponents (half octaves): a
 * Laplacian coordinate's rounding spreads over a region, whose edges set
 * the step it deserves, and a smooth coarse field costs fewer bits. On the
 * shared sequences at STED 0.02 this saves 0.2-3% of the Laplacian rate
 * and up to 2% of Coddyc's. */
#define STEP_SMOOTHING 16
#define STEP_GRID 2
/* segment_step_exponents' work, by blocks of STEP_BLOCK vertices: the
 * mean incident edge lengths (stage 0), one smoothing round (x into next),
 * or the rounding (x into w->step_exp). Each vertex's sums take the same
 * terms in the same order (frame by frame, then neighbour by neighbour),
 * whichever block, thread or order: the same bits for any count. */
#define STEP_BLOCK 2048u
typedef struct step_job {
    const encoder_state *e;
    segment_work *w;
    double *x, *next;
    int stage; /* 0: lengths, 1: a smoothing round, 2: the rounding */
} step_job;

static void step_block(void *ctx, uint32_t i, uint32_t worker)
{
    const step_job *job = ctx;
    const encoder_state *e = job->e;
    const segment_work *w = job->w;
    const dmc_laplacian *nb = e->neighbours;
    uint32_t V = e->anim->vertex_count, v0 = i * STEP_BLOCK, v1 = V - v0 < STEP_BLOCK ? V : v0 + STEP_BLOCK;
    uint32_t v, f, k;
    double *x = job->x, *next = job->next, gamma = e->params->step_adapt;
    (void)worker;
    if (job->stage == 0) {
        /* frame by frame over the block (a frame's positions stay in the
         * cache), each vertex's sum in x */
        for (v = v0; v < v1; v++)
            x[v] = 0.0;
        for (f = w->first; f < w->first + w->frames; f++) {
            const float *pos = e->anim->positions + (size_t)f * V * 3;
            for (v = v0; v < v1; v++) {
                const float *a = pos + (size_t)e->new_to_old[v] * 3;
                double sum = x[v];
                for (k = nb->offsets[v]; k < nb->offsets[v + 1]; k++) {
                    const float *b = pos + (size_t)e->new_to_old[nb->neighbours[k]] * 3;
                    double dx = (double)a[0] - b[0], dy = (double)a[1] - b[1], dz = (double)a[2] - b[2];
                    sum += sqrt(dx * dx + dy * dy + dz * dz);
                }
                x[v] = sum;
            }
        }
        for (v = v0; v < v1; v++) {
            uint32_t deg = nb->offsets[v + 1] - nb->offsets[v];
            double sum = x[v];
            x[v] = deg > 0 && sum > 0.0 ? 4.0 * gamma * log2(sum / ((double)deg * w->frames) / e->edge_length)
                                        : 0.0;
        }
    } else if (job->stage == 1) {
        for (v = v0; v < v1; v++) {
            double s = x[v];
            for (k = nb->offsets[v]; k < nb->offsets[v + 1]; k++)
                s += x[nb->neighbours[k]];
            next[v] = s / (double)(nb->offsets[v + 1] - nb->offsets[v] + 1);
        }
    } else {
        for (v = v0; v < v1; v++) {
            double r = STEP_GRID * floor(x[v] / STEP_GRID + 0.5);
            if (r > DMC_STEP_EXP_MAX) r = DMC_STEP_EXP_MAX;
            if (r < -DMC_STEP_EXP_MAX) r = -DMC_STEP_EXP_MAX;
            job->w->step_exp[v] = (int32_t)r;
        }
    }
}

static dmc_status segment_step_exponents(const encoder_state *e, segment_work *w, dmc_error *err)
{
    uint32_t V = e->anim->vertex_count, round, blocks = (V + STEP_BLOCK - 1) / STEP_BLOCK;
    double gamma = e->params->step_adapt;
    double *x = dmc_alloc_array(e->alloc, (size_t)V + 1, sizeof *x);
    double *next = dmc_alloc_array(e->alloc, (size_t)V + 1, sizeof *next);
    step_job job;
    w->step_exp = dmc_alloc_array(e->alloc, (size_t)V + 1, sizeof *w->step_exp);
    if (!x || !next || !w->step_exp) {
        dmc_free(e->alloc, x);
        dmc_free(e->alloc, next);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the step exponents");
    }
    job.e = e;
    job.w = w;
    job.x = x;
    job.next = next;
    job.stage = 0;
    dmc_enc_parallel(e->params->threads, blocks, step_block, &job);
    for (round = 0; round < STEP_SMOOTHING && gamma != 0.0; round++) {
        job.stage = 1;
        dmc_enc_parallel(e->params->threads, blocks, step_block, &job);
        job.x = job.next;
        job.next = x;
        x = job.x;
        next = job.next;
    }
    job.stage = 2;
    dmc_enc_parallel(e->params->threads, blocks, step_block, &job);
    dmc_free(e->alloc, x);
    dmc_free(e->alloc, next);
    return DMC_OK;
}

/* What the distortion sees of basis vector j's quantisation error, which
 * reaches the positions multiplied by the features of j. With vertex steps
 * (a STED encode) STED's spatial part measures edge changes relative to the
 * edge's length: the weight is sum over the edges of (x_j(a) - x_j(b))^2 /
 * l^2 (x_j the unquantised features, l the edge's length in the segment's
 * first frame); later vectors carry rougher features, which STED sees more
 * of than their size says. With one step (KG) it is the features' RMS
 * size, sqrt(lambda_j) (lambda the eigenvalues: the position error's
 * own weight would be lambda_j, but KG's searches do better with the
 * flatter allocation). */
static dmc_pca_input segment_input(const encoder_state *e, const segment_work *w)
{
    dmc_pca_input in;
    in.positions = e->anim->positions;
    in.vertex_count = e->anim->vertex_count;
    in.first = w->first;
    in.frames = w->frames;
    in.new_to_old = e->new_to_old;
    in.gram_block = 0;
    return in;
}

static dmc_status basis_weights(const encoder_state *e, const segment_work *w, double *weight, dmc_error *err)
{
    dmc_pca_input in = segment_input(e, w);
    uint32_t V = e->anim->vertex_count, B = w->pca.basis_count, v, k, j;
    const dmc_laplacian *nb = e->neighbours;
    const float *pos = e->anim->positions + (size_t)w->first * V * 3;
    double *x;
    dmc_status st;
    if (!(e->params->step_adapt > 0.0) || B == 0) {
        for (j = 0; j < B; j++)
            weight[j] = sqrt(w->pca.eigenvalues[j] > 0.0 ? w->pca.eigenvalues[j] : 0.0);
        return DMC_OK;
    }
    x = dmc_alloc_array(e->alloc, (size_t)V * B, sizeof *x);
    if (!x)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the basis step exponents");
    st = dmc_pca_project(e->alloc, &in, &w->pca, w->pca.basis, B, e->params->threads, x, err);
    for (j = 0; j < B; j++)
        weight[j] = 0.0;
    for (v = 0; st == DMC_OK && v < V; v++)
        for (k = nb->offsets[v]; k < nb->offsets[v + 1]; k++) {
            uint32_t u = nb->neighbours[k];
            const float *a = pos + (size_t)e->new_to_old[v] * 3, *b = pos + (size_t)e->new_to_old[u] * 3;
            const double *xv = x + (size_t)v * B, *xu = x + (size_t)u * B;
            double dx, dy, dz, l2;
            if (u <= v)
                continue; /* each edge once */
            dx = (double)a[0] - b[0];
            dy = (double)a[1] - b[1];
            dz = (double)a[2] - b[2];
            l2 = dx * dx + dy * dy + dz * dz;
            if (!(l2 > 0.0))
                continue; /* a collapsed edge has no relative change */
            for (j = 0; j < B; j++)
                weight[j] += (xv[j] - xu[j]) * (xv[j] - xu[j]) / l2;
        }
    dmc_free(e->alloc, x);
    return st;
}

/* Per-basis-vector step exponents: with W_j what the distortion sees of
 * vector j's error (basis_weights), the steps that minimise it for the
 * bits spent grow as 1 / sqrt(W_j): the vector the distortion sees most
 * takes the finest step, e_j = round(4 beta log2 sqrt(W_max / W_j)).
 * (Against the eigenvalues for STED too, beta 0.5, the edge weights at
 * beta 1 code 0.1-1.8% smaller at STED 0.02: BENCHMARKS.) */
static dmc_status segment_basis_exponents(const encoder_state *e, segment_work *w, dmc_error *err)
{
    uint32_t B = w->pca.basis_count, j;
    double beta = e->params->basis_adapt, top = 0.0, *weight;
    dmc_status st;
    w->basis_lambda_exp = dmc_alloc_array(e->alloc, (size_t)B + 1, sizeof *w->basis_lambda_exp);
    w->basis_exp = dmc_alloc_array(e->alloc, (size_t)B + 1, sizeof *w->basis_exp);
    weight = dmc_alloc_array(e->alloc, (size_t)B + 1, sizeof *weight);
    if (!w->basis_lambda_exp || !w->basis_exp || !weight) {
        dmc_free(e->alloc, weight);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the basis step exponents");
    }
    st = basis_weights(e, w, weight, err);
    for (j = 0; j < B; j++)
        if (weight[j] > top)
            top = weight[j];
    for (j = 0; st == DMC_OK && j < B; j++) {
        double x = top > 0.0 && weight[j] > 0.0 ? 2.0 * beta * log2(top / weight[j]) : DMC_STEP_EXP_MAX;
        if (x > DMC_STEP_EXP_MAX) x = DMC_STEP_EXP_MAX;
        if (x < 0.0) x = 0.0;
        w->basis_lambda_exp[j] = (int32_t)floor(x + 0.5);
    }
    dmc_free(e->alloc, weight);
    return st;
}

/* The coded exponents: no vector's step may pass half the RMS size of its
 * entries (a unit vector of 3F entries: 1 / (2 sqrt(3F))), or it would be
 * quantised away and the basis become singular. */
static void cap_basis_exponents(segment_work *w)
{
    uint32_t j;
    double limit = 0.5 / sqrt(3.0 * w->frames), x = 4.0 * log2(limit / w->basis_step);
    int32_t cap = x < 0.0 ? 0 : x > DMC_STEP_EXP_MAX ? DMC_STEP_EXP_MAX : (int32_t)floor(x);
    for (j = 0; j < w->pca.basis_count; j++)
        w->basis_exp[j] = w->basis_lambda_exp[j] < cap ? w->basis_lambda_exp[j] : cap;
}

/* The segment's PCA with up to `basis_count` vectors, and its step
 * exponents. */
dmc_status dmc_enc_segment_pca(const encoder_state *e, uint32_t first, uint32_t frames, uint32_t basis_count,
                               segment_work *w, dmc_error *err)
{
    dmc_pca_input in;
    dmc_status st;
    memset(w, 0, sizeof *w);
    w->first = first;
    w->frames = frames;
    in = segment_input(e, w);
    st = dmc_pca_compute(e->alloc, &in, basis_count, &w->pca, err);
    if (st == DMC_OK && e->params->step_adapt > 0.0)
        st = segment_step_exponents(e, w, err);
    if (st == DMC_OK && e->params->basis_adapt > 0.0)
        st = segment_basis_exponents(e, w, err);
    return st;
}

/* The step of row `row` of the coded matrix: vertex rows first, then the
 * anchors' rows (anchor k is vertex lap->anchors[k]). */
double dmc_enc_row_step(const dmc_laplacian *lap, const segment_work *w, uint32_t V, size_t row)
{
    if (!w->step_exp)
        return w->feature_step;
    return w->feature_step * dmc_step_scale(w->step_exp[row < V ? row : lap->anchors[row - V]]);
}

/* The steps and the features for e's quantisers and basis count (at most
 * the PCA's), from the segment's PCA. */
dmc_status dmc_enc_segment_project(const encoder_state *e, segment_work *w, dmc_error *err)
{
    const dmc_alloc *alloc = e->alloc;
    uint32_t V = e->anim->vertex_count, B, frames = w->frames;
    double *basis_q = NULL;
    dmc_buf scratch;
    dmc_rc_encoder rc;
    dmc_status st = DMC_OK;

    w->feature_step = e->edge_length / pow(2.0, e->k);
    /* The mean moves every vertex of a frame together, which STED's spatial
     * part does not see; it is cheap (3F values), so it gets a finer step. */
    w->mean_step = w->feature_step / 8.0;
    w->basis_step = pow(2.0, -e->qb);
    B = w->basis_count = e->basis_count < w->pca.basis_count ? e->basis_count : w->pca.basis_count;
    if (w->basis_exp)
        cap_basis_exponents(w);
    dmc_free(alloc, w->features);
    basis_q = dmc_alloc_array(alloc, (size_t)3 * frames * B + 1, sizeof *basis_q);
    w->features = dmc_alloc_array(alloc, (size_t)V * B + 1, sizeof *w->features);
    if (!basis_q || !w->features) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for a segment of %u frames", frames);
        goto done;
    }
    /* the dequantised basis, exactly as segment_write will code it */
    dmc_buf_init(&scratch, alloc);
    dmc_rc_encoder_init(&rc, &scratch);
    dmc_basis_encode(alloc, &rc, w->pca.basis, frames, B, w->basis_step, w->basis_exp, basis_q);
    if (scratch.failed) {
        dmc_buf_free(&scratch);
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the basis");
        goto done;
    }
    dmc_buf_free(&scratch);
    if (B > 0) {
        /* features against the dequantised basis, so its error is not paid twice */
        dmc_pca_input in = segment_input(e, w);
        st = dmc_pca_project(alloc, &in, &w->pca, basis_q, B, e->params->threads, w->features, err);
    }
done:
    dmc_free(alloc, basis_q);
    return st;
}

static dmc_status segment_prepare(const encoder_state *e, uint32_t first, uint32_t frames,
                                  segment_work *w, dmc_error *err)
{
    dmc_status st = dmc_enc_segment_pca(e, first, frames, e->basis_count, w, err);
    if (st == DMC_OK)
        st = dmc_enc_segment_project(e, w, err);
    if (st != DMC_OK)
        dmc_enc_segment_free(e->alloc, w);
    return st;
}

/* Where a segment's chunks close (FORMAT.md, "PART"): the SEGM chunk
 * after its first basis vector, so that a decoder shows the segment early;
 * then PART chunks of at least part_values coded values (each basis vector
 * brings 3F + V + N) and a quarter of the values before them, so that a
 * segment of n values has about log(n / part_values) / log(1.25) chunks
 * (each costs 12 bytes of framing, 8 of fields and about 4 of coder flush:
 * 0.2-0.35% of the shared sequences' files). The rule counts values, not
 * bytes, so where the chunks close depends on V, F and B alone: the rate
 * stays a smooth function of k and QB for the optimiser. A segment of
 * fewer than 2 part_values values stays in one chunk. A chunk whose
 * arrival makes the decoder factor stays open until the segment's bytes
 * pay for it (rule 5). */
#define PART_VALUES 16384u /* dmc_encoder_params.part_values' default: about 4 KB at the defaults */
#define PART_GROWTH 4u

typedef struct segment_chunks {
    dmc_buf *out;         /* the finished chunks */
    dmc_buf payload;      /* the chunk being written */
    dmc_rc_encoder rc;
    uint32_t tag, first;  /* its tag and first basis vector */
    size_t count_at;      /* where its basis vector count goes */
    uint64_t before;      /* the segment's coded bytes before it */
    uint64_t need;        /* coded bytes the segment needs by its end, 0: none (rule 5) */
    uint64_t part_values; /* the least values of a PART; UINT64_MAX: one chunk */
    uint64_t per_vector;  /* values each basis vector brings */
} segment_chunks;

static uint64_t chunk_coded(const segment_chunks *k)
{
    return k->payload.size - (k->tag == DMC_TAG_SEGM ? DMC_SEGM_FIXED_SIZE : DMC_PART_FIXED_SIZE);
}

/* Ends the chunk being written with `count` basis vectors, padded (with
 * zero bytes after the coded stream, which decoders do not read) to `pay`
 * coded bytes for the segment so far. */
static void chunk_close(segment_chunks *k, uint32_t count, uint64_t pay)
{
    dmc_rc_encoder_finish(&k->rc);
    while (k->before + chunk_coded(k) + 16 < pay && !k->payload.failed)
        dmc_buf_byte(&k->payload, 0);
    if (!k->payload.failed)
        dmc_store_le32(k->payload.data + k->count_at, count);
    k->before += chunk_coded(k);
    dmc_write_chunk(k->out, k->tag, k->payload.data, k->payload.size);
    if (k->payload.failed)
        k->out->failed = 1;
}

static void part_open(segment_chunks *k, uint32_t first)
{
    k->payload.size = 0;
    k->tag = DMC_TAG_PART;
    k->first = first;
    dmc_buf_u32(&k->payload, first);
    k->count_at = k->payload.size;
    dmc_buf_u32(&k->payload, 0);
    dmc_rc_encoder_init(&k->rc, &k->payload);
}

/* Whether to close the chunk after basis vector j (the chunk holds
 * k->first .. j): `factors` says the chunk makes the decoder factor. */
static int chunk_full(const segment_chunks *k, uint32_t j, int factors)
{
    uint64_t values = (j + 1 - (uint64_t)k->first) * k->per_vector, so_far = (j + 1) * k->per_vector;
    if (k->part_values == UINT64_MAX || (factors && k->before + chunk_coded(k) + 16 < k->need))
        return 0;
    if (k->tag == DMC_TAG_SEGM)
        return 1;
    return values >= k->part_values && values * PART_GROWTH >= so_far;
}

/* Appends the segment's chunks (SEGM, then PART) to `out`; with `coded`,
 * also hands back what the decoder will rebuild from (see segment_coded).
 * factor_bytes: the coded bytes a factorisation needs (rule 5); *factored:
 * whether an earlier segment paid for the Tutte factor. */
static dmc_status segment_write(const encoder_state *e, const segment_work *w, dmc_buf *out,
                                uint64_t *mean_basis_bytes, segment_coded *coded, uint64_t factor_bytes,
                                int *factored, dmc_error *err)
{
    const dmc_alloc *alloc = e->alloc;
    uint32_t V = e->anim->vertex_count, N = e->lap ? e->lap->anchor_count : 0, B = w->basis_count;
    uint32_t C = dmc_enc_geometry_columns(e, B), flags, j, n = 3 * w->frames;
    segment_coded c = {0};
    int held = C == DMC_GEOMETRY_COLUMNS_AUTO && w->hold_columns, tutte = 0;
    uint32_t prior = 0;
    segment_chunks k;
    dmc_basis_models bm;
    dmc_feature_coder fc;
    double *vector = NULL;
    dmc_status st = DMC_OK;
    size_t flags_at, mark;

    memset(&k, 0, sizeof k);
    memset(&fc, 0, sizeof fc);
    k.out = out;
    k.part_values = e->params->part_values == DMC_PART_VALUES_NONE ? UINT64_MAX
                    : e->params->part_values ? e->params->part_values : PART_VALUES;
    dmc_buf_init(&k.payload, alloc);
    c.basis_q = dmc_alloc_array(alloc, (size_t)n * B + 1, sizeof *c.basis_q);
    c.mean_q = dmc_alloc_array(alloc, (size_t)n, sizeof *c.mean_q);
    vector = dmc_alloc_array(alloc, (size_t)n + 1, sizeof *vector);
    if (C > 0) {
        c.q = dmc_alloc_array(alloc, ((size_t)V + N) * B + 1, sizeof *c.q);
        if (coded)
            c.features = dmc_alloc_array(alloc, (size_t)V * B + 1, sizeof *c.features);
    }
    if (!c.basis_q || !c.mean_q || !vector || (C > 0 && (!c.q || (coded && !c.features)))) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for a segment");
        goto done;
    }
    if (e->predictors)
        N = 0; /* no anchor rows */
    k.per_vector = 3 * (uint64_t)w->frames + V + N;
    if ((uint64_t)B * k.per_vector < 2 * k.part_values)
        k.part_values = UINT64_MAX; /* too small to be worth a preview */
    k.tag = DMC_TAG_SEGM;
    dmc_buf_u32(&k.payload, w->first);
    dmc_buf_u32(&k.payload, w->frames);
    dmc_buf_u32(&k.payload, B);
    flags_at = k.payload.size;
    dmc_buf_u32(&k.payload, 0); /* the flags, once the coding is known */
    dmc_buf_f64(&k.payload, w->mean_step);
    dmc_buf_f64(&k.payload, w->basis_step);
    dmc_buf_f64(&k.payload, w->feature_step);
    k.count_at = k.payload.size;
    dmc_buf_u32(&k.payload, 0);
    dmc_rc_encoder_init(&k.rc, &k.payload);
    mark = k.payload.size;
    dmc_mean_encode(alloc, &k.rc, w->pca.mean, w->frames, w->mean_step, c.mean_q);
    *mean_basis_bytes += k.payload.size - mark;
    {
        /* the dequantised basis first: the geometric stage needs the
         * decoder's mean and basis, so the features are quantised after
         * them, though each vector is coded with its features below */
        dmc_buf scratch;
        dmc_rc_encoder src;
        dmc_buf_init(&scratch, alloc);
        dmc_rc_encoder_init(&src, &scratch);
        dmc_basis_encode(alloc, &src, w->pca.basis, w->frames, B, w->basis_step, w->basis_exp, c.basis_q);
        if (scratch.failed)
            k.payload.failed = 1;
        dmc_buf_free(&scratch);
    }
    if (held)
        C = w->held_columns < B ? w->held_columns : 0;
    if (C == 0 && c.q) {
        /* a held run whose segment took no geometry columns: Tutte's
         * quantisation below fills the features */
        dmc_free(alloc, c.q);
        dmc_free(alloc, c.features);
        c.q = NULL;
        c.features = NULL;
    }
    if (C > 0) { /* (none of the candidates factoring leaves Tutte alone) */
        uint32_t first = C == DMC_GEOMETRY_COLUMNS_AUTO ? GEOMETRY_AUTO_FIRST : C;
        uint32_t last = C == DMC_GEOMETRY_COLUMNS_AUTO ? GEOMETRY_AUTO_LAST : C;
        st = held ? dmc_enc_geometric_choose(e, w, first, last, &w->held_prior, 1, 0, &c, &C, &prior, err)
                  : dmc_enc_geometric_choose(e, w, first, last, geometry_priors,
                                             (uint32_t)(sizeof geometry_priors / sizeof *geometry_priors), 1, &c, &C,
                                             &prior, err);
        if (st == DMC_OK && C == 0) {
            dmc_free(alloc, c.q);
            dmc_free(alloc, c.features);
            c.q = NULL;
            c.features = NULL;
        }
    }
    if (st == DMC_OK && !c.q)
        st = e->predictors ? dmc_enc_coddyc_quantise(e, w, &c.q, coded ? &c.rec : NULL, err)
                           : dmc_enc_segment_quantise(e, e->lap, w, &c.q, err);
    if (st == DMC_OK)
        st = dmc_feature_coder_init(alloc, &fc, V, N, err);
    if (st != DMC_OK)
        goto done;
    flags = (w->step_exp ? DMC_SEGM_VERTEX_STEPS : 0) | (w->basis_exp ? DMC_SEGM_BASIS_STEPS : 0) |
            (C > 0 ? (C << DMC_SEGM_GEOMETRY_SHIFT) | (GEOMETRY_BLEND << DMC_SEGM_BLEND_SHIFT) |
                         (prior << DMC_SEGM_PRIOR_SHIFT)
                   : 0);
    if (!k.payload.failed)
        dmc_store_le32(k.payload.data + flags_at, flags);
    c.geometry_columns = C;
    c.geometry_prior = C > 0 ? prior : 0;
    if (w->step_exp)
        dmc_step_exponents_encode(&k.rc, w->step_exp, V);
    /* rule 5: the first segment with basis vectors factors the Tutte
     * normal matrix in its SEGM chunk; geometry columns factor again in the
     * chunk with vector C */
    tutte = e->lap && !e->predictors && B > 0 && !*factored;
    if (tutte)
        *factored = 1;
    k.need = e->predictors ? 0 : factor_bytes;
    dmc_basis_models_init(&bm);
    {
        dmc_neighbours nb = dmc_enc_coder_neighbours(e);
        for (j = 0; j < B; j++) {
            int factors;
            mark = k.payload.size;
            dmc_basis_encode_vector(alloc, &k.rc, &bm, w->pca.basis + (size_t)j * n, w->frames, w->basis_step,
                                    w->basis_exp ? w->basis_exp + j : NULL, vector);
            *mean_basis_bytes += k.payload.size - mark;
            dmc_features_encode_column(&k.rc, &fc, c.q, B, j, &nb);
            factors = (k.tag == DMC_TAG_SEGM && tutte) || (C > 0 && k.first <= C && C <= j);
            if (j + 1 < B && chunk_full(&k, j, factors)) {
                chunk_close(&k, j + 1 - k.first, 0);
                part_open(&k, j + 1);
            }
        }
        chunk_close(&k, B - k.first,
                    (k.tag == DMC_TAG_SEGM && tutte) || (C > 0 && k.first <= C) ? k.need : 0);
    }
    if (out->failed)
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the output");
done:
    dmc_free(alloc, vector);
    dmc_feature_coder_free(alloc, &fc);
    dmc_buf_free(&k.payload);
    if (st == DMC_OK && coded) {
        *coded = c;
        return DMC_OK;
    }
    dmc_enc_segment_coded_free(alloc, &c);
    return st;
}

/* Squared error of the features the decoder rebuilds with this anchor
 * placement (the decoder's own factor and solve, docs/ARCHITECTURE.md
 * "Solvers"). Lower is better; it is what the
 * position error follows, since the basis is nearly orthonormal. The
 * factor comes first, so that the quantiser's arrays and the solution
 * are not held over the factorisation's own scratch (a trial's peak is
 * the factor and (V + N) x B doubles and integers). With keep, the factor
 * is handed back there rather than destroyed (it is the decoder's factor
 * of lap's Tutte normal matrix: the plan's, should lap be chosen). */
static dmc_status placement_error(const encoder_state *e, const dmc_laplacian *lap,
                                  const segment_work *w, double *error, dmc_lap_factor **keep, dmc_error *err)
{
    uint32_t V = e->anim->vertex_count, B = w->basis_count, v, j;
    int32_t *q = NULL;
    float *x = NULL;
    double sum = 0.0;
    dmc_lap_factor *chol = NULL;
    dmc_status st = dmc_laplacian_factor(e->alloc, lap, DMC_FACTOR_NUMERIC, &chol, err);
    if (st == DMC_OK)
        st = dmc_enc_segment_quantise(e, lap, w, &q, err);
    if (st != DMC_OK)
        goto done;
    x = dmc_alloc_array(e->alloc, (size_t)V * B + 1, sizeof *x);
    if (!x) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for anchor placement");
        goto done;
    }
    st = dmc_enc_decoder_solve(e, lap, chol, w, q, 0, B, x, err);
    if (st == DMC_OK)
        for (v = 0; v < V; v++)
            for (j = 0; j < B; j++) {
                double d = (double)x[(size_t)j * V + v] - w->features[(size_t)v * B + j];
                sum += d * d;
            }
    *error = sum;
    if (st == DMC_OK && keep) {
        *keep = chol;
        chol = NULL;
    }
done:
    dmc_lap_factor_destroy(chol);
    dmc_free(e->alloc, q);
    dmc_free(e->alloc, x);
    return st;
}

/* Places anchors from a seed (anchors.c) and builds the Laplacian on them. */
static dmc_status placed_laplacian(const encoder_state *e, const uint32_t *tris, uint32_t T, uint32_t anchors,
                                   uint64_t seed, dmc_laplacian *lap, dmc_error *err)
{
    uint32_t *list = NULL, count = 0;
    dmc_status st = dmc_anchors_place(e->alloc, e->neighbours, anchors, seed, &list, &count, err);
    memset(lap, 0, sizeof *lap); /* freeable whatever fails */
    if (st == DMC_OK)
        st = dmc_laplacian_build(e->alloc, e->anim->vertex_count, tris, T, e->patch_vertices, list, count, lap,
                                 err);
    dmc_free(e->alloc, list);
    return st;
}

/* choose_anchors' work: trial first + i places the anchors from seed0 +
 * first + i and measures the placement (each trial's arrays are its own;
 * e's threads are the trial's share); with factors, it keeps its factor
 * there. */
typedef struct anchor_trials_job {
    encoder_state e;
    dmc_encoder_params params;
    const uint32_t *tris;
    uint32_t T, anchors;
    const segment_work *w;
    uint64_t seed0;
    double *error;
    dmc_status *status;
    dmc_error *err;
    dmc_laplacian *laps; /* each trial's, kept for the one chosen */
    dmc_lap_factor **factors; /* each trial's factor, or NULL: not kept */
    uint32_t first;
} anchor_trials_job;

static void anchor_trial(void *ctx, uint32_t i, uint32_t worker)
{
    anchor_trials_job *job = ctx;
    dmc_laplacian *trial;
    (void)worker;
    i += job->first;
    trial = &job->laps[i];
    job->error[i] = 0.0;
    job->status[i] = placed_laplacian(&job->e, job->tris, job->T, job->anchors, job->seed0 + i, trial, &job->err[i]);
    if (job->status[i] == DMC_OK)
        job->status[i] = placement_error(&job->e, trial, job->w, &job->error[i],
                                         job->factors ? &job->factors[i] : NULL, &job->err[i]);
}

/* The end of a round of trials [t0, t1): the first error in seed order,
 * else the best so far (the first best in seed order, as one after the
 * other) into *best and *chosen. The factors kept (job->factors) are
 * destroyed but the chosen one's, and that one too unless `carry`. */
static dmc_status trials_round_end(anchor_trials_job *job, uint32_t t0, uint32_t t1, int carry, double *best,
                                   uint32_t *chosen, dmc_error *err)
{
    dmc_status st = DMC_OK;
    uint32_t t;
    for (t = t0; t < t1 && st == DMC_OK; t++) {
        if (job->status[t] != DMC_OK) {
            st = job->status[t];
            if (err)
                *err = job->err[t];
        } else if (job->error[t] < *best) {
            *best = job->error[t];
            *chosen = t;
        }
    }
    for (t = 0; job->factors && t < t1; t++)
        if (st != DMC_OK || t != *chosen || !carry) {
            dmc_lap_factor_destroy(job->factors[t]);
            job->factors[t] = NULL;
        }
    return st;
}

/* Tries anchor_trials seeds (seed, seed + 1, ...; each picks the first
 * anchor of every component, the farthest points follow) on the first
 * segment and keeps the placement whose reconstruction is closest. The
 * seed reproduces it (the optimiser's final encode). The trials are
 * independent: they run in rounds of up to `threads` at once (each with
 * its own arrays and factor, and threads / concurrent trials threads of
 * its own), and the first best in seed order wins, as one after the
 * other; its Laplacian is the one returned (the trials' Laplacians, some
 * 30 bytes a vertex each, are kept until the choice). With factor_out,
 * the chosen trial's factor (the decoder's, of the returned Laplacian's
 * normal matrix) is handed back there when it was kept, else NULL: only
 * the last round's are kept, so that no more factors are held at once
 * than the concurrent trials' (a factor carried from an earlier round
 * would add one: 0.8 GB at 452k vertices). */
static dmc_status choose_anchors(encoder_state *e, const uint32_t *tris, uint32_t T, uint32_t anchors,
                                 const segment_work *w, dmc_laplacian *lap, uint64_t *seed_out,
                                 dmc_lap_factor **factor_out, dmc_error *err)
{
    uint32_t trials = e->params->anchor_trials ? e->params->anchor_trials : 1, t, t0, t1, chosen = 0;
    uint32_t threads = e->params->threads, concurrent;
    uint64_t best_seed = e->params->seed;
    double best = HUGE_VAL;
    dmc_status st = DMC_OK;
    if (factor_out)
        *factor_out = NULL;
    if (w->basis_count == 0)
        trials = 1;
    if (threads < 1)
        threads = 1;
    if (threads > DMC_ENC_MAX_THREADS)
        threads = DMC_ENC_MAX_THREADS;
    concurrent = threads < trials ? threads : trials;
    if (trials > 1) {
        anchor_trials_job *job = dmc_alloc_zeroed(e->alloc, 1, sizeof *job);
        double *error = dmc_alloc_array(e->alloc, trials, sizeof *error);
        dmc_status *status = dmc_alloc_array(e->alloc, trials, sizeof *status);
        dmc_error *errors = dmc_alloc_zeroed(e->alloc, trials, sizeof *errors);
        dmc_laplacian *laps = dmc_alloc_zeroed(e->alloc, trials, sizeof *laps);
        dmc_lap_factor **factors = factor_out ? dmc_alloc_zeroed(e->alloc, trials, sizeof *factors) : NULL;
        if (!job || !error || !status || !errors || !laps || (factor_out && !factors))
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the anchor trials");
        else {
            job->e = *e;
            job->params = *e->params;
            job->params.threads = threads / concurrent;
            job->e.params = &job->params;
            job->tris = tris;
            job->T = T;
            job->anchors = anchors;
            job->w = w;
            job->seed0 = e->params->seed;
            job->error = error;
            job->status = status;
            job->err = errors;
            job->laps = laps;
            job->factors = factors;
            for (t0 = 0; t0 < trials && st == DMC_OK; t0 = t1) {
                t1 = trials - t0 < concurrent ? trials : t0 + concurrent;
                job->first = t0;
                dmc_enc_parallel(concurrent, t1 - t0, anchor_trial, job);
                st = trials_round_end(job, t0, t1, t1 == trials, &best, &chosen, err);
            }
            best_seed = e->params->seed + chosen;
        }
        for (t = 0; laps && t < trials; t++)
            if (st != DMC_OK || t != chosen)
                dmc_laplacian_free(e->alloc, &laps[t]);
        if (st == DMC_OK) { /* the trial's placement, from best_seed */
            *seed_out = best_seed;
            *lap = laps[chosen];
            if (factors) {
                *factor_out = factors[chosen];
                factors[chosen] = NULL;
            }
        }
        for (t = 0; factors && t < trials; t++) /* none but after an error */
            dmc_lap_factor_destroy(factors[t]);
        dmc_free(e->alloc, factors);
        dmc_free(e->alloc, laps);
        dmc_free(e->alloc, job);
        dmc_free(e->alloc, error);
        dmc_free(e->alloc, status);
        dmc_free(e->alloc, errors);
        return st;
    }
    *seed_out = best_seed;
    return placed_laplacian(e, tris, T, anchors, best_seed, lap, err);
}


void dmc_enc_plan_close(encoder_plan *p)
{
    dmc_enc_segment_free(&p->alloc, &p->first);
    dmc_lap_factor_destroy(p->tutte);
    dmc_lap_factor_destroy(p->geometric);
    dmc_laplacian_free(&p->alloc, &p->lap);
    dmc_laplacian_free(&p->alloc, &p->neighbours);
    dmc_free(&p->alloc, p->new_to_old);
    dmc_free(&p->alloc, p->tris);
    dmc_free(&p->alloc, p->predictors);
    dmc_buf_free(&p->conn);
}

/* Vertices that no triangle uses cost the range coder nothing, and a
 * regular or repeated mesh can code many triangles a byte, so the chunk is
 * padded (the decoder ignores bytes after the coded stream) until its
 * length pays for both: a decoder checks that before it allocates for them
 * (FORMAT.md, "Limits", rule 1). */
static void pad_connectivity(dmc_buf *conn, const uint32_t *tris, uint32_t T, uint32_t V)
{
    uint32_t used = 0, i;
    uint64_t need, for_triangles;
    for (i = 0; i < 3 * T; i++)
        if (tris[i] + 1 > used)
            used = tris[i] + 1;
    need = dmc_conn_bytes_needed(V - used, DMC_CONN_UNUSED_PER_BYTE);
    for_triangles = dmc_conn_bytes_needed(T, DMC_CONN_TRIANGLES_PER_BYTE);
    if (for_triangles > need)
        need = for_triangles;
    while ((uint64_t)conn->size < need)
        dmc_buf_byte(conn, 0);
}

/* The geometric stage's own factor object (Tutte's pattern analysed
 * again), which each segment refactors with its weights, for plans that
 * need Tutte's factor after a geometric stage (the segments before the
 * last; the evaluator's every run). */
dmc_status dmc_enc_plan_geometric(encoder_plan *p, dmc_error *err)
{
    dmc_status st = DMC_OK;
    if (p->tutte && !p->geometric)
        st = dmc_laplacian_factor(&p->alloc, &p->lap, DMC_FACTOR_SYMBOLIC, &p->geometric, err);
    p->e.geometric = p->geometric;
    return st;
}

/* The patch size in force (HEAD.patch_vertices): params' where it cuts the
 * mesh, in Laplacian mode; automatic, DMC_PATCH_VERTICES_AUTO on meshes of
 * more than two such patches, whose factor would otherwise fill in. */
static uint32_t patch_size(const dmc_encoder_params *params, uint32_t V)
{
    uint32_t P = params->patch_vertices ? params->patch_vertices : DMC_PATCH_VERTICES_AUTO;
    if (params->mode != DMC_MODE_LAPLACIAN || P >= V || (!params->patch_vertices && V / 2 < P))
        return 0;
    return P;
}

/* pca_basis: how many PCA vectors segment 0 keeps (at least params'). */
dmc_status dmc_enc_plan_open(encoder_plan *p, const dmc_animation *anim, const dmc_encoder_params *params,
                             const dmc_allocator *allocator, uint32_t pca_basis, dmc_error *err)
{
    uint32_t V = anim->vertex_count, T = anim->triangle_count, F = anim->frame_count, i, anchors;
    uint32_t *old_to_new = NULL;
    int parallelograms;
    encoder_state *e = &p->e;
    dmc_status st;

    memset(p, 0, sizeof *p);
    dmc_alloc_init(&p->alloc, allocator);
    dmc_buf_init(&p->conn, &p->alloc);
    p->new_to_old = dmc_alloc_array(&p->alloc, V, sizeof *p->new_to_old);
    old_to_new = dmc_alloc_array(&p->alloc, V, sizeof *old_to_new);
    p->tris = dmc_alloc_array(&p->alloc, (size_t)T * 3, sizeof *p->tris);
    /* the parallelograms: modes 1 and 2 predict with them, PERM's scheme 1 guesses from them */
    parallelograms = params->mode != DMC_MODE_LAPLACIAN || params->keep_order;
    if (parallelograms)
        p->predictors = dmc_alloc_array(&p->alloc, (size_t)V * 3, sizeof *p->predictors);
    if (!p->new_to_old || !old_to_new || !p->tris || (parallelograms && !p->predictors)) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %u vertices", V);
        goto done;
    }

    /* connectivity first: it fixes the decoder's vertex order */
    st = dmc_connectivity_encode(&p->alloc, V, anim->triangles, T, &p->conn, p->new_to_old, p->predictors, err);
    if (st != DMC_OK)
        goto done;
    for (i = 0; i < V; i++)
        old_to_new[p->new_to_old[i]] = i;
    for (i = 0; i < 3 * T; i++)
        p->tris[i] = old_to_new[anim->triangles[i]];
    pad_connectivity(&p->conn, p->tris, T, V);
    if (p->conn.failed) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the connectivity");
        goto done;
    }
    /* the neighbours (not the anchors) give the edge length */
    e->patch_vertices = patch_size(params, V);
    st = dmc_laplacian_build(&p->alloc, V, p->tris, T, e->patch_vertices, NULL, 0, &p->neighbours, err);
    if (st != DMC_OK)
        goto done;
    anchors = params->anchor_count ? params->anchor_count
                                   : dmc_anchors_default_count(V, p->neighbours.component_count);
    if (anchors > V)
        anchors = V;
    e->alloc = &p->alloc;
    e->anim = anim;
    e->params = params;
    e->new_to_old = p->new_to_old;
    e->k = params->k;
    e->qb = params->qb;
    e->basis_count = params->basis_count;
    e->neighbours = &p->neighbours;
    e->tris = p->tris;
    e->edge_length = average_edge_length(anim, &p->neighbours, p->new_to_old);
    if (!(e->edge_length > 0.0))
        e->edge_length = bounding_diagonal(anim);
    if (!(e->edge_length > 0.0))
        e->edge_length = 1.0;

    p->segment_frames = params->segment_frames ? params->segment_frames : DEFAULT_SEGMENT_FRAMES;
    if (p->segment_frames > F)
        p->segment_frames = F;
    p->segment_count = (F + p->segment_frames - 1) / p->segment_frames;
    p->segment_frames = (F + p->segment_count - 1) / p->segment_count; /* equal lengths within one frame */
    if (params->mode == DMC_MODE_FAMC) {
        /* FAMC codes each segment from its positions: no PCA, no anchors */
        e->predictors = p->predictors;
        if (p->segment_frames > DMC_FAMC_MAX_FRAMES)
            st = dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "FAMC segments of %u frames: at most %u",
                          p->segment_frames, DMC_FAMC_MAX_FRAMES);
        goto done;
    }

    st = dmc_enc_segment_pca(e, 0, (uint32_t)((uint64_t)F / p->segment_count),
                             pca_basis > params->basis_count ? pca_basis : params->basis_count, &p->first, err);
    if (st == DMC_OK)
        st = dmc_enc_segment_project(e, &p->first, err);
    if (st != DMC_OK)
        goto done;
    if (params->mode == DMC_MODE_CODDYC) {
        e->predictors = p->predictors; /* no Laplacian, no anchors, no solve */
        p->seed = 0;
    } else {
        /* refuse what the decoder would refuse: the same limits, checked
         * with the decoder's own symbolic factorisation */
        dmc_lap_factor *none = NULL;
        /* the geometric stage solves its first columns as the decoder does,
         * so it needs the decoder's factor (the chosen trial's, when it was
         * kept); without it, the same symbolic check */
        st = choose_anchors(e, p->tris, T, anchors, &p->first, &p->lap, &p->seed,
                            params->geometry_columns > 0 ? &p->tutte : NULL, err);
        if (st != DMC_OK)
            goto done;
        e->lap = &p->lap;
        if (params->geometry_columns > 0) {
            if (!p->tutte)
                st = dmc_laplacian_factor(&p->alloc, &p->lap, DMC_FACTOR_NUMERIC, &p->tutte, err);
            e->tutte = p->tutte;
            /* a single segment's geometric stage refactors Tutte's own
             * (dmc_encode: tutte_last_use) */
            if (st == DMC_OK && p->segment_count > 1)
                st = dmc_enc_plan_geometric(p, err);
        } else {
            st = dmc_laplacian_factor(&p->alloc, &p->lap, DMC_FACTOR_SYMBOLIC, &none, err);
        }
        if (st == DMC_OK) {
            dmc_cholesky_info info;
            dmc_lap_factor_info(p->tutte ? p->tutte : none, &info);
            p->factor_flops = info.flops;
        }
        dmc_lap_factor_destroy(none);
    }
done:
    dmc_free(&p->alloc, old_to_new);
    if (st != DMC_OK)
        dmc_enc_plan_close(p);
    return st;
}

/* Frames of segment i: equal lengths within one frame. */
void dmc_enc_plan_segment(const encoder_plan *p, uint32_t i, uint32_t *first, uint32_t *frames)
{
    uint32_t F = p->e.anim->frame_count;
    *first = (uint32_t)((uint64_t)F * i / p->segment_count);
    *frames = (uint32_t)((uint64_t)F * (i + 1) / p->segment_count) - *first;
}

/* The signature, HEAD, CONN and (with keep_order) PERM chunks. */
/* The vmap chunk goes right after HEAD, so that a streaming decoder has it
 * when CONN completes the header. */
static dmc_status plan_write_vertex_map(const encoder_plan *p, const dmc_vertex_map_input *vm, dmc_buf *file,
                                        dmc_error *err)
{
    dmc_buf payload;
    dmc_status st;
    dmc_buf_init(&payload, &p->alloc);
    st = dmc_vmap_encode(&p->alloc, p->e.anim, p->new_to_old, p->conn.data, p->conn.size, vm, &payload, err);
    if (st == DMC_OK)
        dmc_write_chunk(file, DMC_TAG_VMAP, payload.data, payload.size);
    dmc_buf_free(&payload);
    return st;
}

dmc_status dmc_enc_plan_write_prefix(const encoder_plan *p, int keep_order, const dmc_vertex_map_input *vm,
                                     dmc_buf *file, dmc_encode_stats *s, dmc_error *err)
{
    const dmc_animation *anim = p->e.anim;
    uint8_t head[DMC_HEAD_SIZE];
    dmc_header h;
    dmc_buf perm;

    memset(&h, 0, sizeof h);
    h.vertex_count = anim->vertex_count;
    h.triangle_count = anim->triangle_count;
    h.frame_count = anim->frame_count;
    h.segment_count = p->segment_count;
    h.segment_frames = p->segment_frames;
    h.anchor_count = p->e.params->mode != DMC_MODE_LAPLACIAN ? 1 : p->lap.anchor_count;
    h.flags = keep_order ? DMC_FLAG_PERMUTATION : 0;
    h.mode = (uint32_t)p->e.params->mode;
    h.patch_vertices = p->e.patch_vertices;
    h.fps = anim->timing.fps;
    h.start_frame = anim->timing.start_frame;
    h.sampling = anim->timing.sampling;
    h.average_edge_length = p->e.edge_length;
    dmc_header_serialise(&h, head);
    dmc_write_signature(file);
    dmc_write_chunk(file, DMC_TAG_HEAD, head, sizeof head);
    s->header_bytes = file->size;
    if (vm) {
        dmc_status st = plan_write_vertex_map(p, vm, file, err);
        if (st != DMC_OK)
            return st;
    }
    s->vertex_map_bytes = file->size - s->header_bytes;
    dmc_write_chunk(file, DMC_TAG_CONN, p->conn.data, p->conn.size);
    s->connectivity_bytes = file->size - s->header_bytes - s->vertex_map_bytes;
    if (keep_order) {
        size_t before = file->size;
        dmc_status st;
        dmc_buf_init(&perm, &p->alloc);
        st = dmc_permutation_encode(&p->alloc, p->new_to_old, p->predictors, anim->vertex_count, &perm, err);
        if (st == DMC_OK)
            dmc_write_chunk(file, DMC_TAG_PERM, perm.data, perm.size);
        if (perm.failed)
            file->failed = 1;
        dmc_buf_free(&perm);
        s->permutation_bytes = file->size - before;
        if (st != DMC_OK)
            return st;
    }
    if (p->e.params->mode == DMC_MODE_LAPLACIAN) {
        size_t before = file->size;
        dmc_buf list;
        dmc_buf_init(&list, &p->alloc);
        dmc_anchors_encode(&list, p->lap.anchors, p->lap.anchor_count);
        dmc_write_chunk(file, DMC_TAG_ANCH, list.data, list.size);
        if (list.failed)
            file->failed = 1;
        dmc_buf_free(&list);
        s->anchor_bytes = file->size - before;
    }
    return DMC_OK;
}

/* Appends segment w's chunks. */
dmc_status dmc_enc_plan_write_segment(const encoder_plan *p, const segment_work *w, uint32_t index,
                                      int *factored, dmc_buf *file, dmc_buf *chunk, dmc_encode_stats *s,
                                      segment_coded *coded, dmc_error *err)
{
    size_t before = file->size;
    dmc_status st;
    chunk->size = 0;
    st = segment_write(&p->e, w, chunk, &s->mean_basis_bytes, coded, DMC_FACTOR_BYTES(p->factor_flops), factored,
                       err);
    if (st != DMC_OK)
        return st;
    if (chunk->size > DMC_MAX_CHUNK_PAYLOAD) {
        if (coded)
            dmc_enc_segment_coded_free(&p->alloc, coded);
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "segment %u codes to more than 1 GiB: use shorter segments", index);
    }
    dmc_buf_put(file, chunk->data, chunk->size);
    s->segment_bytes += file->size - before;
    if (index == 0)
        s->basis_count = w->basis_count;
    return DMC_OK;
}

dmc_status dmc_encode(const dmc_animation *anim, const dmc_encoder_params *params,
                      const dmc_allocator *allocator, uint8_t **out, size_t *out_size,
                      dmc_encode_stats *stats, dmc_error *err)
{
    dmc_encoder_params resolved;
    dmc_encode_stats s;
    dmc_buf file, chunk;
    encoder_plan plan;
    segment_work work;
    uint32_t i, first, frames;
    dmc_status st;
    int factored = 0;

    if (!out || !out_size)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_encode: out is NULL");
    *out = NULL;
    *out_size = 0;
    if (!anim)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_encode: animation is NULL");
    if (params)
        resolved = *params;
    else
        dmc_encoder_params_default(&resolved);
    dmc_enc_resolve_params(&resolved);
    params = &resolved;
    st = dmc_enc_check_input(anim, params, err);
    if (st != DMC_OK)
        return st;

    st = dmc_enc_plan_open(&plan, anim, params, allocator, params->basis_count, err);
    if (st != DMC_OK)
        return st;
    memset(&s, 0, sizeof s);
    memset(&work, 0, sizeof work);
    dmc_buf_init(&file, &plan.alloc);
    dmc_buf_init(&chunk, &plan.alloc);
    st = dmc_enc_plan_write_prefix(&plan, params->keep_order, params->vertex_map, &file, &s, err);
    if (params->mode == DMC_MODE_FAMC) {
        dmc_famc_params fp;
        dmc_enc_famc_params(params, &fp);
        for (i = 0; i < plan.segment_count && st == DMC_OK; i++)
            st = dmc_enc_famc_write_segment(&plan, &fp, i, &file, &chunk, &s, NULL, err);
        i = plan.segment_count; /* no PCA segments */
    } else if (st == DMC_OK) {
        /* segment 0 was prepared by the plan, for the anchor placement; the
         * last segment's geometric stage may spend Tutte's factor */
        plan.e.tutte_last_use = plan.segment_count == 1;
        st = dmc_enc_plan_write_segment(&plan, &plan.first, 0, &factored, &file, &chunk, &s, NULL, err);
        i = 1;
    }
    for (; i < plan.segment_count && st == DMC_OK; i++) {
        dmc_enc_plan_segment(&plan, i, &first, &frames);
        dmc_enc_segment_free(&plan.alloc, &work);
        st = segment_prepare(&plan.e, first, frames, &work, err);
        plan.e.tutte_last_use = i + 1 == plan.segment_count;
        if (st == DMC_OK)
            st = dmc_enc_plan_write_segment(&plan, &work, i, &factored, &file, &chunk, &s, NULL, err);
    }
    if (st == DMC_OK && (file.failed || chunk.failed))
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the output");
    dmc_enc_segment_free(&plan.alloc, &work);
    dmc_buf_free(&chunk);
    if (st != DMC_OK) {
        dmc_buf_free(&file);
        dmc_enc_plan_close(&plan);
        return st;
    }
    s.total_bytes = file.size;
    s.segment_count = plan.segment_count;
    s.anchor_count = params->mode != DMC_MODE_LAPLACIAN ? 0 : plan.lap.anchor_count;
    s.average_edge_length = plan.e.edge_length;
    dmc_enc_plan_close(&plan);
    if (stats)
        *stats = s;
    *out = file.data;
    *out_size = file.size;
    return DMC_OK;
}
