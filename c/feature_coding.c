/*
 * feature_coding.c - see feature_coding.h. The values are coded basis
 * vector by basis vector: column j of the V vertex rows, then every anchor
 * row's values, column by column. A vertex row's value has one of
 * VERTEX_CONTEXTS models of its column, chosen by how large the values
 * around it already are: the mean magnitude of its mesh neighbours'
 * values decoded before it in the same column (the size of the Laplacian
 * coordinates and of the Coddyc residuals follows the local detail of the
 * surface), blended with the same vertex's value in the previous column
 * (a vertex that needed a large correction in one basis vector tends to
 * need one in the next). Anchor rows, raw features far apart on the mesh,
 * keep four shared models chosen by the previous anchor's value and the
 * previous column.
 */
#include "feature_coding.h"
#include "basis.h"

#define VERTEX_CONTEXTS 9
#define ANCHOR_CONTEXTS 4
#define MAGNITUDE_CAP 1024u

static uint32_t capped_magnitude(int32_t v, uint32_t cap)
{
    uint32_t m = v < 0 ? (uint32_t)0 - (uint32_t)v : (uint32_t)v;
    return m > cap ? cap : m;
}

/* Context of vertex row i, column j (FORMAT.md, "Features"): t = 20 times
 * (0.6 x the neighbours' mean magnitude + 0.4 x the previous column's), in
 * integers, against thresholds doubling from 10. */
static unsigned vertex_context(const int32_t *q, uint32_t B, const dmc_neighbours *nb, uint32_t i, uint32_t j)
{
    static const uint32_t threshold[VERTEX_CONTEXTS - 1] = {10, 20, 40, 80, 160, 320, 640, 1280};
    uint64_t sum = 0, t; /* a hostile mesh may give a vertex millions of neighbours */
    uint32_t count = 0, k;
    uint32_t previous = j > 0 ? capped_magnitude(q[(size_t)i * B + j - 1], MAGNITUDE_CAP) : 0;
    unsigned c = 0;
    for (k = nb->offsets[i]; k < nb->offsets[i + 1]; k++)
        if (nb->neighbours[k] < i) {
            sum += capped_magnitude(q[(size_t)nb->neighbours[k] * B + j], MAGNITUDE_CAP);
            count++;
        }
    t = count ? (12 * sum) / count + 8 * (uint64_t)previous : 20 * (uint64_t)previous;
    while (c < VERTEX_CONTEXTS - 1 && t >= threshold[c])
        c++;
    return c;
}

/* Context of anchor row i (>= V), column j. */
static unsigned anchor_context(const int32_t *q, uint32_t B, uint32_t V, uint32_t i, uint32_t j)
{
    uint32_t s = 0;
    if (i > V)
        s += capped_magnitude(q[(size_t)(i - 1) * B + j], 4);
    if (j > 0)
        s += capped_magnitude(q[(size_t)i * B + j - 1], 4);
    return s == 0 ? 0 : s <= 1 ? 1 : s <= 3 ? 2 : 3;
}

static void init_models(dmc_int_model *m, unsigned count)
{
    unsigned k;
    for (k = 0; k < count; k++)
        dmc_int_model_init(&m[k]);
}

dmc_status dmc_features_encode(const dmc_alloc *alloc, dmc_rc_encoder *rc, const int32_t *q,
                               uint32_t V, uint32_t N, uint32_t B, const dmc_neighbours *nb)
{
    dmc_int_model m[VERTEX_CONTEXTS], anchors[ANCHOR_CONTEXTS];
    uint32_t i, j;
    (void)alloc;
    init_models(anchors, ANCHOR_CONTEXTS);
    for (j = 0; j < B; j++) {
        init_models(m, VERTEX_CONTEXTS);
        for (i = 0; i < V; i++)
            dmc_rc_encode_int(rc, &m[vertex_context(q, B, nb, i, j)], q[(size_t)i * B + j]);
    }
    for (j = 0; j < B; j++)
        for (i = V; i < V + N; i++)
            dmc_rc_encode_int(rc, &anchors[anchor_context(q, B, V, i, j)], q[(size_t)i * B + j]);
    return DMC_OK;
}

void dmc_features_decode(const dmc_alloc *alloc, dmc_rc_decoder *rc, int32_t *q, uint32_t V,
                         uint32_t N, uint32_t B, const dmc_neighbours *nb)
{
    dmc_int_model m[VERTEX_CONTEXTS], anchors[ANCHOR_CONTEXTS];
    uint32_t i, j;
    (void)alloc;
    init_models(anchors, ANCHOR_CONTEXTS);
    for (j = 0; j < B && !rc->error; j++) {
        init_models(m, VERTEX_CONTEXTS);
        for (i = 0; i < V; i++)
            q[(size_t)i * B + j] = dmc_rc_decode_int(rc, &m[vertex_context(q, B, nb, i, j)]);
    }
    for (j = 0; j < B && !rc->error; j++)
        for (i = V; i < V + N; i++)
            q[(size_t)i * B + j] = dmc_rc_decode_int(rc, &anchors[anchor_context(q, B, V, i, j)]);
}

void dmc_step_exponents_encode(dmc_rc_encoder *rc, const int32_t *e, uint32_t V)
{
    dmc_int_model m;
    int32_t prev = 0;
    uint32_t v;
    dmc_int_model_init(&m);
    for (v = 0; v < V; v++) {
        dmc_rc_encode_int(rc, &m, e[v] - prev);
        prev = e[v];
    }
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
