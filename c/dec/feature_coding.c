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

void dmc_features_decode(const dmc_alloc *alloc, dmc_rc_decoder *rc, int32_t *q, uint32_t V,
                         uint32_t N, uint32_t B, const dmc_neighbours *nb)
{
    dmc_int_model m[VERTEX_CONTEXTS], anchors[ANCHOR_CONTEXTS];
    uint32_t i, j, *activity = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *activity);
    if (!activity) {
        rc->error = 2;
        return;
    }
    memset(activity, 0, ((size_t)V + 1) * sizeof *activity);
    init_models(anchors, ANCHOR_CONTEXTS);
    for (j = 0; j < B && !rc->error; j++) {
        unsigned weight = dmc_rc_decode_direct(rc, 3);
        init_models(m, VERTEX_CONTEXTS);
        for (i = 0; i < V && !rc->error; i++) {
            neighbour_sums s;
            int64_t x;
            gather(q, B, nb, i, j, &s);
            x = dmc_rc_decode_int(rc, &m[vertex_context(&s, activity[i])]) + vertex_prediction(&s, weight);
            if (x > (int64_t)DMC_RC_MAX_MAGNITUDE || x < -(int64_t)DMC_RC_MAX_MAGNITUDE)
                rc->error = 1; /* the encoder never writes such a value */
            q[(size_t)i * B + j] = (int32_t)x;
        }
        update_activity(activity, q, V, B, j);
    }
    dmc_free(alloc, activity);
    for (j = 0; j < B && !rc->error; j++)
        for (i = V; i < V + N; i++)
            q[(size_t)i * B + j] = dmc_rc_decode_int(rc, &anchors[anchor_context(q, B, V, i, j)]);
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
