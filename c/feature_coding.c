/*
 * feature_coding.c - see feature_coding.h. The values are coded basis vector by basis
 * vector (column j of all V differential rows with model j), then every
 * anchor row's values, column by column, with the anchor model.
 */
#include "feature_coding.h"

dmc_status dmc_features_encode(const dmc_alloc *alloc, dmc_rc_encoder *rc, const int32_t *q,
                               uint32_t V, uint32_t N, uint32_t B)
{
    dmc_int_model m, anchors;
    uint32_t i, j;
    (void)alloc;
    dmc_int_model_init(&anchors);
    for (j = 0; j < B; j++) {
        dmc_int_model_init(&m);
        for (i = 0; i < V; i++)
            dmc_rc_encode_int(rc, &m, q[(size_t)i * B + j]);
    }
    for (j = 0; j < B; j++)
        for (i = V; i < V + N; i++)
            dmc_rc_encode_int(rc, &anchors, q[(size_t)i * B + j]);
    return DMC_OK;
}

void dmc_features_decode(const dmc_alloc *alloc, dmc_rc_decoder *rc, int32_t *q, uint32_t V,
                         uint32_t N, uint32_t B)
{
    dmc_int_model m, anchors;
    uint32_t i, j;
    (void)alloc;
    dmc_int_model_init(&anchors);
    for (j = 0; j < B && !rc->error; j++) {
        dmc_int_model_init(&m);
        for (i = 0; i < V; i++)
            q[(size_t)i * B + j] = dmc_rc_decode_int(rc, &m);
    }
    for (j = 0; j < B && !rc->error; j++)
        for (i = V; i < V + N; i++)
            q[(size_t)i * B + j] = dmc_rc_decode_int(rc, &anchors);
}
