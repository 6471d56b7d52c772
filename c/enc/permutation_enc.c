/*
 * permutation_enc.c - the PERM chunk's encoder (see permutation.h and
 * docs/FORMAT.md, "PERM"; the walk and the decoder are c/dec/permutation.c).
 */
#include "permutation.h"

/* One scheme's payload into out (cleared first). */
static dmc_status encode_scheme(const dmc_alloc *alloc, uint32_t scheme, const uint32_t *new_to_old,
                                const uint32_t *predictors, uint32_t V, dmc_buf *out, dmc_error *err)
{
    dmc_rc_encoder rc;
    dmc_status st;
    out->size = 0;
    dmc_buf_byte(out, (uint8_t)scheme);
    dmc_rc_encoder_init(&rc, out);
    /* the walk reads order[] only when encoding */
    st = dmc_permutation_walk(alloc, &rc, NULL, scheme, predictors, V, (uint32_t *)new_to_old, err);
    dmc_rc_encoder_finish(&rc);
    if (st == DMC_OK && out->failed)
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the vertex order");
    return st;
}

dmc_status dmc_permutation_encode(const dmc_alloc *alloc, const uint32_t *new_to_old, const uint32_t *predictors,
                                  uint32_t V, dmc_buf *out, dmc_error *err)
{
    dmc_buf zero, one;
    dmc_status st;
    dmc_buf_init(&zero, alloc);
    dmc_buf_init(&one, alloc);
    st = encode_scheme(alloc, 0, new_to_old, NULL, V, &zero, err);
    if (st == DMC_OK && predictors)
        st = encode_scheme(alloc, 1, new_to_old, predictors, V, &one, err);
    if (st == DMC_OK) {
        const dmc_buf *best = predictors && one.size < zero.size ? &one : &zero;
        dmc_buf_put(out, best->data, best->size);
        if (out->failed)
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the vertex order");
    }
    dmc_buf_free(&zero);
    dmc_buf_free(&one);
    return st;
}
