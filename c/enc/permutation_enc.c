/*
 * permutation_enc.c - the PERM chunk's encoder (see permutation.h and
 * docs/FORMAT.md, "PERM"; the decoder is c/dec/permutation.c).
 */
#include "permutation.h"

#include "fenwick.h"
#include "rangecoder.h"

dmc_status dmc_permutation_encode(const dmc_alloc *alloc, const uint32_t *new_to_old, uint32_t V,
                                  dmc_buf *out, dmc_error *err)
{
    dmc_rc_encoder rc;
    dmc_int_model m[3];
    dmc_fenwick s; /* the indices not used yet */
    uint32_t i, next = 0, ctx = 0; /* previous index + 1 */
    dmc_status st = dmc_fenwick_init(&s, alloc, V, 1, "the vertex order", err);
    if (st != DMC_OK)
        return st;
    dmc_int_model_init(&m[0]);
    dmc_int_model_init(&m[1]);
    dmc_int_model_init(&m[2]);
    dmc_rc_encoder_init(&rc, out);
    for (i = 0; i < V; i++) {
        uint32_t x = new_to_old[i];
        int64_t d = (int64_t)dmc_fenwick_prefix(&s, x) - (int64_t)dmc_fenwick_prefix(&s, next);
        dmc_rc_encode_int(&rc, &m[ctx], (int32_t)d);
        ctx = d == 0 ? 0 : (d > -4 && d < 4) ? 1 : 2;
        dmc_fenwick_add(&s, x, 0);
        next = x + 1;
    }
    dmc_rc_encoder_finish(&rc);
    dmc_fenwick_free(&s, alloc);
    return out->failed ? dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the vertex order") : DMC_OK;
}
