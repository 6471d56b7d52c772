/*
 * feature_coding_enc.c - the feature encoder (see c/dec/feature_coding.c
 * for the model): each column's prediction weight, chosen by the code
 * lengths it would give, then the residuals.
 */
#include "feature_coding_model.h"

/* 8 log2(1 + m), piecewise linear between powers of two (integers only):
 * close to the residual's code length. */
static unsigned code_length(uint64_t m)
{
    uint64_t x = m + 1;
    unsigned n = 0;
    while ((x >> n) > 1)
        n++;
    return 8 * n + (unsigned)((n >= 3 ? x >> (n - 3) : x << (3 - n)) & 7u);
}

/* The encoder's choice of column j's prediction weight: the one whose
 * residuals have the smallest sum of code lengths, among those whose
 * residuals all stay codable. */
unsigned dmc_features_weight(const int32_t *q, uint32_t B, const dmc_neighbours *nb, uint32_t V, uint32_t j)
{
    uint64_t cost[PREDICTION_WEIGHTS] = {0};
    int usable[PREDICTION_WEIGHTS];
    unsigned w, best = 0;
    uint32_t i;
    for (w = 0; w < PREDICTION_WEIGHTS; w++)
        usable[w] = 1;
    for (i = 0; i < V; i++) {
        neighbour_sums s;
        int64_t x = q[(size_t)i * B + j];
        gather(q, B, nb, i, j, &s);
        for (w = 0; w < PREDICTION_WEIGHTS; w++) {
            int64_t r = x - vertex_prediction(&s, w);
            if (r > (int64_t)DMC_RC_MAX_MAGNITUDE || r < -(int64_t)DMC_RC_MAX_MAGNITUDE)
                usable[w] = 0;
            cost[w] += code_length(r < 0 ? (uint64_t)-r : (uint64_t)r);
        }
    }
    for (w = 1; w < PREDICTION_WEIGHTS; w++)
        if (usable[w] && cost[w] < cost[best])
            best = w;
    return best;
}

int64_t dmc_features_prediction(const int32_t *q, uint32_t B, const dmc_neighbours *nb, uint32_t i, uint32_t j,
                                unsigned weight)
{
    neighbour_sums s;
    gather(q, B, nb, i, j, &s);
    return vertex_prediction(&s, weight);
}

void dmc_features_encode_column(dmc_rc_encoder *rc, dmc_feature_coder *c, const int32_t *q, uint32_t stride,
                                uint32_t j, const dmc_neighbours *nb)
{
    dmc_int_model m[VERTEX_CONTEXTS];
    uint32_t V = c->vertex_count, i, r;
    unsigned weight = dmc_features_weight(q, stride, nb, V, j);
    init_models(m, VERTEX_CONTEXTS);
    dmc_rc_encode_direct(rc, weight, 3);
    for (i = 0; i < V; i++) {
        neighbour_sums s;
        gather(q, stride, nb, i, j, &s);
        dmc_rc_encode_int(rc, &m[vertex_context(&s, c->activity[i])],
                          (int32_t)(q[(size_t)i * stride + j] - vertex_prediction(&s, weight)));
    }
    for (r = 0; r < c->anchor_count; r++)
        dmc_rc_encode_int(rc, &c->anchors[coder_anchor_context(c, q, stride, j, r)], q[(size_t)(V + r) * stride + j]);
    coder_next_column(c, q, stride, j);
}

dmc_status dmc_features_encode(const dmc_alloc *alloc, dmc_rc_encoder *rc, const int32_t *q, uint32_t V, uint32_t N,
                               uint32_t B, const dmc_neighbours *nb)
{
    dmc_feature_coder c;
    uint32_t j;
    if (dmc_feature_coder_init(alloc, &c, V, N, NULL) != DMC_OK) {
        rc->out->failed = 1;
        return DMC_ERROR_OUT_OF_MEMORY;
    }
    for (j = 0; j < B; j++)
        dmc_features_encode_column(rc, &c, q, B, j, nb);
    dmc_feature_coder_free(alloc, &c);
    return DMC_OK;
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
