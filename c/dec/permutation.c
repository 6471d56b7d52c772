/*
 * permutation.c - the PERM chunk (see permutation.h and docs/FORMAT.md,
 * "PERM"): the walk both directions share, and the decoder.
 */
#include "permutation.h"

#include "connectivity.h"
#include "fenwick.h"

/* Scheme 1's guesses for vertex i, in order, without repeats, in range and
 * unused: next, then from the parallelogram's input indices. */
static uint32_t candidates(const uint32_t *order, const uint32_t *pred, uint32_t i, uint32_t next, uint32_t V,
                           const unsigned char *used, uint32_t *c)
{
    int64_t g[DMC_PERM_CANDIDATES];
    uint32_t n = 0, k, d;
    g[0] = next;
    if (pred[3 * (size_t)i] != DMC_NO_VERTEX) {
        int64_t A = order[pred[3 * (size_t)i]], B = order[pred[3 * (size_t)i + 1]], C = order[pred[3 * (size_t)i + 2]];
        g[1] = A + B - C;
        g[2] = A + 1;
        g[3] = B + 1;
        g[4] = A - 1;
        g[5] = B - 1;
        g[6] = 2 * A - C;
        g[7] = 2 * B - C;
    } else {
        for (k = 1; k < DMC_PERM_CANDIDATES; k++)
            g[k] = -1;
    }
    for (k = 0; k < DMC_PERM_CANDIDATES; k++) {
        int dup = 0;
        if (g[k] < 0 || g[k] >= V || used[g[k]])
            continue;
        for (d = 0; d < n; d++)
            dup |= c[d] == (uint32_t)g[k];
        if (!dup)
            c[n++] = (uint32_t)g[k];
    }
    return n;
}

dmc_status dmc_permutation_walk(const dmc_alloc *alloc, dmc_rc_encoder *enc, dmc_rc_decoder *dec, uint32_t scheme,
                                const uint32_t *predictors, uint32_t V, uint32_t *order, dmc_error *err)
{
    dmc_int_model m[3];
    dmc_prob flag[DMC_PERM_CANDIDATES][3];
    dmc_fenwick s = {0, NULL}; /* the indices not used yet */
    unsigned char *used = scheme ? dmc_alloc_zeroed(alloc, (size_t)V + 1, 1) : NULL;
    uint32_t i, next = 0, ctx = 0, slot = 0, k, c[DMC_PERM_CANDIDATES];
    int bad = 0;
    dmc_status st = scheme && !used ? dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the vertex order")
                                    : dmc_fenwick_init(&s, alloc, V, 1, "the vertex order", err);
    if (st != DMC_OK) {
        dmc_free(alloc, used);
        return st;
    }
    for (k = 0; k < 3; k++)
        dmc_int_model_init(&m[k]);
    for (k = 0; k < DMC_PERM_CANDIDATES; k++)
        flag[k][0] = flag[k][1] = flag[k][2] = DMC_PROB_INIT;
    for (i = 0; i < V && !bad && !(dec && dec->error); i++) {
        uint32_t n = scheme ? candidates(order, predictors, i, next, V, used, c) : 0, x = 0;
        int hit = -1;
        /* the guesses, one flag each (context: where the last vertex was found) */
        for (k = 0; k < n && hit < 0; k++) {
            unsigned b = enc ? order[i] == c[k] : 0;
            if (enc)
                DMC_RC_ENCODE_BIT(enc, &flag[k][slot], b);
            else
                b = dmc_rc_decode_bit(dec, &flag[k][slot]);
            if (b)
                hit = (int)k;
        }
        if (hit >= 0) {
            x = c[hit];
            slot = hit < 2 ? (uint32_t)hit : 2;
        } else {
            /* the rank among the unused indices, from next's */
            int64_t base = dmc_fenwick_prefix(&s, next), r;
            int32_t dr;
            if (enc) {
                dr = (int32_t)((int64_t)dmc_fenwick_prefix(&s, order[i]) - base);
                DMC_RC_ENCODE_INT(enc, &m[ctx], dr);
            } else {
                dr = dmc_rc_decode_int(dec, &m[ctx]);
            }
            ctx = dr == 0 ? 0 : (dr > -4 && dr < 4) ? 1 : 2;
            slot = 2;
            r = base + dr;
            if (r < 0 || r >= (int64_t)(V - i)) {
                bad = 1;
                break;
            }
            x = enc ? order[i] : dmc_fenwick_select(&s, (uint32_t)r);
            /* a decoded rank that lands on a guess already refused: the encoder never writes it */
            for (k = 0; k < n && dec; k++)
                bad |= c[k] == x;
        }
        if (!enc)
            order[i] = x;
        dmc_fenwick_add(&s, x, 0);
        if (used)
            used[x] = 1;
        next = x + 1;
    }
    dmc_fenwick_free(&s, alloc);
    dmc_free(alloc, used);
    if (bad || (dec && dec->error))
        return dmc_fail(err, DMC_ERROR_FORMAT, "PERM: not a permutation of the %u vertices", V);
    return DMC_OK;
}

dmc_status dmc_permutation_decode(const dmc_alloc *alloc, const uint8_t *data, size_t size, uint32_t V,
                                  const uint32_t *predictors, uint32_t *original_index, dmc_error *err)
{
    dmc_rc_decoder rc;
    if (size < 1 || data[0] > 1)
        return dmc_fail(err, DMC_ERROR_FORMAT, "PERM: scheme %d (this decoder reads 0 and 1)", size ? data[0] : -1);
    if (data[0] == 1 && !predictors)
        return dmc_fail(err, DMC_ERROR_FORMAT, "PERM: scheme 1 without CONN's parallelograms");
    dmc_rc_decoder_init(&rc, data + 1, size - 1);
    return dmc_permutation_walk(alloc, NULL, &rc, data[0], predictors, V, original_index, err);
}
