/*
 * permutation.c - the PERM chunk (see permutation.h and docs/FORMAT.md,
 * "PERM").
 */
#include "permutation.h"

#include "fenwick.h"
#include "rangecoder.h"

dmc_status dmc_permutation_decode(const dmc_alloc *alloc, const uint8_t *data, size_t size, uint32_t V,
                                  uint32_t *original_index, dmc_error *err)
{
    dmc_rc_decoder rc;
    dmc_int_model m[3];
    dmc_fenwick s; /* the indices not used yet */
    uint32_t i, next = 0, ctx = 0;
    dmc_status st = dmc_fenwick_init(&s, alloc, V, 1, "the vertex order", err);
    if (st != DMC_OK)
        return st;
    dmc_int_model_init(&m[0]);
    dmc_int_model_init(&m[1]);
    dmc_int_model_init(&m[2]);
    dmc_rc_decoder_init(&rc, data, size);
    for (i = 0; i < V && !rc.error; i++) {
        /* the rank of the index among the unused ones */
        int32_t dr = dmc_rc_decode_int(&rc, &m[ctx]);
        int64_t r = (int64_t)dmc_fenwick_prefix(&s, next) + dr;
        ctx = dr == 0 ? 0 : (dr > -4 && dr < 4) ? 1 : 2;
        if (r < 0 || r >= (int64_t)(V - i)) {
            rc.error = 1;
            break;
        }
        original_index[i] = dmc_fenwick_select(&s, (uint32_t)r);
        dmc_fenwick_add(&s, original_index[i], 0);
        next = original_index[i] + 1;
    }
    dmc_fenwick_free(&s, alloc);
    if (rc.error)
        return dmc_fail(err, DMC_ERROR_FORMAT, "PERM: not a permutation of the %u vertices", V);
    return DMC_OK;
}
