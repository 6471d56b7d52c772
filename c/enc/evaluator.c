/*
 * evaluator.c - the optimiser's compressor invocation (encoder.h): a plan
 * kept for every run, every segment's PCA up to the largest B, and per run
 * the segments coded in memory and the decoder's positions rebuilt with
 * the decoder's own functions.
 */
#include "encoder.h"
#include "reconstruct.h"
#include "plan.h"
#include "container.h"

#include <math.h>
#include <string.h>

struct dmc_encoder_evaluator {
    dmc_encoder_params params; /* the plan's e.params points here */
    encoder_plan plan;
    segment_work *segments;    /* every segment's PCA, kept */
    dmc_lap_factor *tutte;       /* the decoder's factor of the Tutte normal matrix,
                                  where the plan has none (no geometry columns) */
    uint64_t prefix_bytes;
    dmc_buf file, chunk;       /* scratch, reused */
    float *features;           /* V x B, the decoder's features of one segment */
    int chosen;                /* a run has chosen every segment's geometry columns */
    uint64_t part_framing;     /* the last run's PART chunks' framing bytes */
};

/* What splitting a segment into chunks costs beside its coded values, per
 * PART: 12 bytes of framing, 8 of fields and the 5 of a range coder's end
 * (FORMAT.md, "PART"). */
#define PART_FRAMING 25u

static uint64_t part_framing(const dmc_buf *chunks)
{
    uint64_t n = 0;
    size_t at = 0;
    while (at + 12 <= chunks->size) {
        if (dmc_load_le32(chunks->data + at) == DMC_TAG_PART)
            n += PART_FRAMING;
        at += 12 + (size_t)dmc_load_le32(chunks->data + at + 4);
    }
    return n;
}

uint64_t dmc_encoder_evaluator_part_framing(const dmc_encoder_evaluator *ev)
{
    return ev->part_framing;
}

void dmc_encoder_evaluator_destroy(dmc_encoder_evaluator *ev)
{
    uint32_t i;
    dmc_alloc alloc;
    if (!ev)
        return;
    alloc = ev->plan.alloc;
    if (ev->segments) {
        for (i = 0; i < ev->plan.segment_count; i++)
            dmc_enc_segment_free(&alloc, &ev->segments[i]);
        dmc_free(&alloc, ev->segments);
    }
    dmc_lap_factor_destroy(ev->tutte);
    dmc_buf_free(&ev->file);
    dmc_buf_free(&ev->chunk);
    dmc_free(&alloc, ev->features);
    dmc_enc_plan_close(&ev->plan);
    dmc_free(&alloc, ev);
}

dmc_status dmc_encoder_evaluator_create(const dmc_animation *anim, const dmc_encoder_params *params,
                                        uint32_t max_basis, const dmc_allocator *allocator,
                                        dmc_encoder_evaluator **out, dmc_error *err)
{
    dmc_alloc alloc;
    dmc_encoder_evaluator *ev;
    dmc_encode_stats s;
    dmc_status st;
    uint32_t i, first, frames;

    *out = NULL;
    st = dmc_enc_check_input(anim, params, err);
    if (st != DMC_OK)
        return st;
    dmc_alloc_init(&alloc, allocator);
    ev = dmc_alloc_zeroed(&alloc, 1, sizeof *ev);
    if (!ev)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the evaluator");
    ev->params = *params;
    dmc_enc_resolve_params(&ev->params);
    st = dmc_enc_plan_open(&ev->plan, anim, &ev->params, allocator, max_basis, err);
    if (st != DMC_OK) {
        dmc_free(&alloc, ev);
        return st;
    }
    st = dmc_enc_plan_geometric(&ev->plan, err); /* every run needs Tutte's factor after the geometric stage */
    if (st != DMC_OK) {
        dmc_enc_plan_close(&ev->plan);
        dmc_free(&alloc, ev);
        return st;
    }
    dmc_buf_init(&ev->file, &ev->plan.alloc);
    dmc_buf_init(&ev->chunk, &ev->plan.alloc);
    ev->segments = dmc_alloc_zeroed(&ev->plan.alloc, ev->plan.segment_count, sizeof *ev->segments);
    if (!ev->segments) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the evaluator");
        goto fail;
    }
    ev->segments[0] = ev->plan.first; /* moved: the evaluator owns it now */
    memset(&ev->plan.first, 0, sizeof ev->plan.first);
    for (i = 1; i < ev->plan.segment_count; i++) {
        dmc_enc_plan_segment(&ev->plan, i, &first, &frames);
        st = dmc_enc_segment_pca(&ev->plan.e, first, frames, max_basis, &ev->segments[i], err);
        if (st != DMC_OK)
            goto fail;
    }
    if (!ev->plan.e.predictors && !ev->plan.tutte) {
        st = dmc_laplacian_factor(&ev->plan.alloc, &ev->plan.lap, DMC_FACTOR_NUMERIC, &ev->tutte, err);
        if (st != DMC_OK)
            goto fail;
    }
    memset(&s, 0, sizeof s);
    /* the stored order does not depend on k, QB or B: counted once, so that
     * a rate target holds for the file dmc_encode writes */
    st = dmc_enc_plan_write_prefix(&ev->plan, params->keep_order, NULL, &ev->file, &s, err);
    if (st != DMC_OK)
        goto fail;
    if (ev->file.failed) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the evaluator");
        goto fail;
    }
    ev->prefix_bytes = ev->file.size;
    *out = ev;
    return DMC_OK;
fail:
    dmc_encoder_evaluator_destroy(ev);
    return st;
}

uint64_t dmc_encoder_evaluator_seed(const dmc_encoder_evaluator *ev)
{
    return ev->plan.seed;
}

/* The decoder's features of one coded segment, as floats, V x B with
 * basis vector j's column at j * V (the decoder's layout), computed by
 * the decoder's own functions: its solver on the Tutte Laplacian, or its
 * Coddyc reconstruction (reconstruct.h); the geometric stage's features
 * already are the decoder's. */
static dmc_status evaluator_features(dmc_encoder_evaluator *ev, const segment_work *w,
                                     const segment_coded *c, dmc_error *err)
{
    const encoder_state *e = &ev->plan.e;
    uint32_t V = e->anim->vertex_count, B = w->basis_count, v;
    double *steps = NULL, *rec = NULL;
    dmc_status st = DMC_OK;
    if (c->features) { /* the geometric stage solved them as the decoder does */
        memcpy(ev->features, c->features, (size_t)V * B * sizeof *ev->features);
        return DMC_OK;
    }
    if (!ev->plan.e.predictors)
        return B > 0 ? dmc_enc_decoder_solve(e, &ev->plan.lap, ev->plan.tutte ? ev->plan.tutte : ev->tutte, w, c->q, 0,
                                             B, ev->features, err)
                     : DMC_OK;
    steps = dmc_alloc_array(&ev->plan.alloc, (size_t)V + 1, sizeof *steps);
    rec = dmc_alloc_array(&ev->plan.alloc, (size_t)V * B + 1, sizeof *rec);
    if (!steps || !rec)
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the evaluator's features");
    else {
        for (v = 0; v < V; v++)
            steps[v] = dmc_enc_row_step(NULL, w, V, v);
        dmc_coddyc_features(ev->plan.e.predictors, c->q, steps, V, B, rec, ev->features);
    }
    dmc_free(&ev->plan.alloc, steps);
    dmc_free(&ev->plan.alloc, rec);
    return st;
}

/* Positions of the segment's frames in input vertex order, by the
 * decoder's own frame sum (dmc_segment_frame) on the decoder's floats. */
static dmc_status evaluator_positions(dmc_encoder_evaluator *ev, const segment_work *w,
                                      const segment_coded *c, float *positions, dmc_error *err)
{
    uint32_t V = ev->plan.e.anim->vertex_count, B = w->basis_count, F = w->frames, t, a, j;
    float *mean = dmc_alloc_array(&ev->plan.alloc, (size_t)3 * F, sizeof *mean);
    float *basis = dmc_alloc_array(&ev->plan.alloc, (size_t)3 * F * B + 1, sizeof *basis);
    if (!mean || !basis) {
        dmc_free(&ev->plan.alloc, mean);
        dmc_free(&ev->plan.alloc, basis);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the evaluator");
    }
    /* the decoder's layout: mean[a F + t], basis[(a F + t) B + j] */
    for (a = 0; a < 3; a++)
        for (t = 0; t < F; t++) {
            mean[(size_t)a * F + t] = (float)c->mean_q[(size_t)a * F + t];
            for (j = 0; j < B; j++)
                basis[((size_t)a * F + t) * B + j] = (float)c->basis_q[(size_t)j * 3 * F + (size_t)a * F + t];
        }
    for (t = 0; t < F; t++)
        dmc_segment_frame(mean, basis, ev->features, V, F, B, B, t, ev->plan.new_to_old,
                          positions + (size_t)(w->first + t) * V * 3);
    dmc_free(&ev->plan.alloc, mean);
    dmc_free(&ev->plan.alloc, basis);
    return DMC_OK;
}

static dmc_status run_once(dmc_encoder_evaluator *ev, double k, double qb, uint32_t basis_count, int hold_geometry,
                           uint64_t *bytes, float *positions, dmc_error *err)
{
    encoder_state *e = &ev->plan.e;
    uint32_t V = e->anim->vertex_count, i;
    dmc_encode_stats s;
    dmc_status st = DMC_OK;
    int factored = 0;

    e->k = k;
    e->qb = qb;
    e->basis_count = basis_count;
    ev->params.k = k;
    ev->params.qb = qb;
    ev->params.basis_count = basis_count;
    st = dmc_enc_check_params(&ev->params, err);
    if (st != DMC_OK)
        return st;
    memset(&s, 0, sizeof s);
    *bytes = ev->prefix_bytes;
    ev->part_framing = 0;
    for (i = 0; i < ev->plan.segment_count && st == DMC_OK; i++) {
        segment_work *w = &ev->segments[i];
        segment_coded c = {0};
        st = dmc_enc_segment_project(e, w, err);
        if (st != DMC_OK)
            break;
        ev->file.size = 0;
        w->hold_columns = hold_geometry && ev->chosen;
        st = dmc_enc_plan_write_segment(&ev->plan, w, i, &factored, &ev->file, &ev->chunk, &s, &c, err);
        if (st != DMC_OK)
            break;
        if (!w->hold_columns) {
            w->held_columns = c.geometry_columns;
            w->held_prior = c.geometry_prior;
        }
        if (ev->file.failed || ev->chunk.failed) {
            dmc_enc_segment_coded_free(&ev->plan.alloc, &c);
            return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the evaluator");
        }
        *bytes += ev->file.size;
        ev->part_framing += part_framing(&ev->file);
        if (positions) {
            dmc_free(&ev->plan.alloc, ev->features);
            ev->features = dmc_alloc_array(&ev->plan.alloc, (size_t)V * w->basis_count + 1, sizeof *ev->features);
            st = ev->features ? evaluator_features(ev, w, &c, err)
                              : dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the evaluator");
            if (st == DMC_OK)
                st = evaluator_positions(ev, w, &c, positions, err);
        }
        dmc_enc_segment_coded_free(&ev->plan.alloc, &c);
    }
    if (st == DMC_OK && !hold_geometry)
        ev->chosen = 1;
    return st;
}

static int all_finite(const float *x, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return 0;
    return 1;
}

/* A held run skips the guard against a geometric stage that drifts (on a
 * weakly anchored component, at coarse quantisers): where its positions
 * left float's range, the run is repeated choosing the columns again, with
 * the guard, as dmc_encode would code them. */
dmc_status dmc_encoder_evaluator_run(dmc_encoder_evaluator *ev, double k, double qb, uint32_t basis_count,
                                     int hold_geometry, uint64_t *bytes, float *positions, dmc_error *err)
{
    const dmc_animation *anim = ev->plan.e.anim;
    dmc_status st = run_once(ev, k, qb, basis_count, hold_geometry, bytes, positions, err);
    if (st == DMC_OK && hold_geometry && positions &&
        !all_finite(positions, (size_t)anim->vertex_count * anim->frame_count * 3))
        st = run_once(ev, k, qb, basis_count, 0, bytes, positions, err);
    return st;
}
