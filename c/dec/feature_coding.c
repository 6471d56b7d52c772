/*
 * feature_coding.c - see feature_coding.h. The values are coded basis
 * vector by basis vector: column j of the V vertex rows, then every anchor
 * row's values, column by column.
 *
 * A vertex row's value is coded as its difference from a prediction: a
 * weight (0 to 7/8, chosen by the encoder per column and sent in 3 bits)
 * times the mean of its mesh neighbours' values decoded before it in the
 * same column. Laplacian coordinates of a smooth field follow its
 * curvature, which varies slowly over the surface; the noise-like columns
 * of the later basis vectors, and Coddyc's residuals, mostly take weight 0.
 *
 * The difference has one of VERTEX_CONTEXTS models of its column, chosen
 * by how large the values around it already are: the mean magnitude of
 * those neighbours' values (the size of the Laplacian coordinates and of
 * the Coddyc residuals follows the local detail of the surface) plus the
 * vertex's activity, a decaying mean of its own magnitudes in the columns
 * before (a vertex that needed large values in the basis vectors so far
 * tends to need them in the next). Anchor rows, raw features far apart on
 * the mesh, keep four shared models chosen by the previous anchor's value
 * and the previous column.
 */
#include "feature_coding_model.h"

#include <string.h>

dmc_status dmc_feature_coder_init(const dmc_alloc *alloc, dmc_feature_coder *c, uint32_t V, uint32_t N,
                                  dmc_error *err)
{
    memset(c, 0, sizeof *c);
    c->activity = dmc_alloc_zeroed(alloc, (size_t)V + 1, sizeof *c->activity);
    c->last_anchors = dmc_alloc_zeroed(alloc, (size_t)N + 1, sizeof *c->last_anchors);
    if (!c->activity || !c->last_anchors) {
        dmc_feature_coder_free(alloc, c);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the feature coder (%u rows)", V + N);
    }
    init_models(c->anchors, ANCHOR_CONTEXTS);
    c->vertex_count = V;
    c->anchor_count = N;
    return DMC_OK;
}

void dmc_feature_coder_free(const dmc_alloc *alloc, dmc_feature_coder *c)
{
    dmc_free(alloc, c->activity);
    dmc_free(alloc, c->last_anchors);
    c->activity = NULL;
    c->last_anchors = NULL;
}

void dmc_features_decode_column(dmc_rc_decoder *rc, dmc_feature_coder *c, int32_t *q, uint32_t stride, uint32_t j,
                                const dmc_neighbours *nb)
{
    dmc_int_model m[VERTEX_CONTEXTS];
    uint32_t V = c->vertex_count, i, r;
    unsigned weight = dmc_rc_decode_direct(rc, 3);
    init_models(m, VERTEX_CONTEXTS);
    for (i = 0; i < V && !rc->error; i++) {
        neighbour_sums s;
        int64_t x;
        gather(q, stride, nb, i, j, &s);
        x = dmc_rc_decode_int(rc, &m[vertex_context(&s, c->activity[i])]) + vertex_prediction(&s, weight);
        if (x > (int64_t)DMC_RC_MAX_MAGNITUDE || x < -(int64_t)DMC_RC_MAX_MAGNITUDE)
            rc->error = 1; /* the encoder never writes such a value */
        q[(size_t)i * stride + j] = (int32_t)x;
    }
    for (r = 0; r < c->anchor_count && !rc->error; r++)
        q[(size_t)(V + r) * stride + j] = dmc_rc_decode_int(rc, &c->anchors[coder_anchor_context(c, q, stride, j, r)]);
    if (!rc->error)
        coder_next_column(c, q, stride, j);
}

void dmc_features_decode(const dmc_alloc *alloc, dmc_rc_decoder *rc, int32_t *q, uint32_t V, uint32_t N, uint32_t B,
                         const dmc_neighbours *nb)
{
    dmc_feature_coder c;
    uint32_t j;
    if (dmc_feature_coder_init(alloc, &c, V, N, NULL) != DMC_OK) {
        rc->error = 2;
        return;
    }
    for (j = 0; j < B && !rc->error; j++)
        dmc_features_decode_column(rc, &c, q, B, j, nb);
    dmc_feature_coder_free(alloc, &c);
}

void dmc_step_exponents_decode(dmc_rc_decoder *rc, int32_t *e, uint32_t V)
{
    dmc_int_model m;
    int32_t prev = 0;
    uint32_t v;
    dmc_int_model_init(&m);
    for (v = 0; v < V && !rc->error; v++) {
        if (!dmc_step_exponent_next(prev, dmc_rc_decode_int(rc, &m), &prev)) {
            rc->error = 1;
            return;
        }
        e[v] = prev;
    }
}
