/*
 * feature_coding.c - see feature_coding.h. The values are coded basis
 * vector by basis vector: column j of the V differential rows, then every
 * anchor row's values, column by column. Each column has FEATURE_CONTEXTS
 * models, chosen by the magnitude of two values the decoder already has:
 * the previous vertex's in the same column (vertices come in traversal
 * order, so it is a neighbour) and the same vertex's in the previous
 * column (a vertex that needed a large correction in one basis vector
 * tends to need one in the next).
 */
#include "feature_coding.h"
#include "basis.h"

#define FEATURE_CONTEXTS 4

static unsigned magnitude(int32_t v)
{
    return v < 0 ? (unsigned)(-(int64_t)v > 4 ? 4 : -(int64_t)v) : (unsigned)(v > 4 ? 4 : v);
}

/* Context of value (i, j) of a q with B columns, rows from `first`. */
static unsigned context_of(const int32_t *q, uint32_t B, uint32_t first, uint32_t i, uint32_t j)
{
    unsigned s = 0;
    if (i > first)
        s += magnitude(q[(size_t)(i - 1) * B + j]);
    if (j > 0)
        s += magnitude(q[(size_t)i * B + j - 1]);
    return s == 0 ? 0 : s <= 1 ? 1 : s <= 3 ? 2 : 3;
}

static void init_models(dmc_int_model *m)
{
    int k;
    for (k = 0; k < FEATURE_CONTEXTS; k++)
        dmc_int_model_init(&m[k]);
}

dmc_status dmc_features_encode(const dmc_alloc *alloc, dmc_rc_encoder *rc, const int32_t *q,
                               uint32_t V, uint32_t N, uint32_t B)
{
    dmc_int_model m[FEATURE_CONTEXTS], anchors[FEATURE_CONTEXTS];
    uint32_t i, j;
    (void)alloc;
    init_models(anchors);
    for (j = 0; j < B; j++) {
        init_models(m);
        for (i = 0; i < V; i++)
            dmc_rc_encode_int(rc, &m[context_of(q, B, 0, i, j)], q[(size_t)i * B + j]);
    }
    for (j = 0; j < B; j++)
        for (i = V; i < V + N; i++)
            dmc_rc_encode_int(rc, &anchors[context_of(q, B, V, i, j)], q[(size_t)i * B + j]);
    return DMC_OK;
}

void dmc_features_decode(const dmc_alloc *alloc, dmc_rc_decoder *rc, int32_t *q, uint32_t V,
                         uint32_t N, uint32_t B)
{
    dmc_int_model m[FEATURE_CONTEXTS], anchors[FEATURE_CONTEXTS];
    uint32_t i, j;
    (void)alloc;
    init_models(anchors);
    for (j = 0; j < B && !rc->error; j++) {
        init_models(m);
        for (i = 0; i < V; i++)
            q[(size_t)i * B + j] = dmc_rc_decode_int(rc, &m[context_of(q, B, 0, i, j)]);
    }
    for (j = 0; j < B && !rc->error; j++)
        for (i = V; i < V + N; i++)
            q[(size_t)i * B + j] = dmc_rc_decode_int(rc, &anchors[context_of(q, B, V, i, j)]);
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
