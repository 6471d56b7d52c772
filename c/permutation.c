/*
 * permutation.c - the PERM chunk (see permutation.h and docs/FORMAT.md,
 * "PERM").
 */
#include "permutation.h"

#include "rangecoder.h"

/* The indices not used yet, as a Fenwick tree of 0/1 flags. */
typedef struct unused_set {
    uint32_t n;
    uint32_t *tree; /* 1-based */
} unused_set;

static dmc_status unused_init(unused_set *s, const dmc_alloc *alloc, uint32_t n, dmc_error *err)
{
    uint32_t i;
    s->n = n;
    s->tree = dmc_alloc_array(alloc, (size_t)n + 1, sizeof *s->tree);
    if (!s->tree)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the vertex order");
    /* all flags 1: node k covers (k - lowbit(k), k] */
    s->tree[0] = 0;
    for (i = 1; i <= n; i++)
        s->tree[i] = i & (0u - i);
    return DMC_OK;
}

static void unused_take(unused_set *s, uint32_t i)
{
    uint32_t k;
    for (k = i + 1; k <= s->n; k += k & (0u - k))
        s->tree[k]--;
}

/* Unused indices in [0, i). */
static uint32_t unused_below(const unused_set *s, uint32_t i)
{
    uint32_t sum = 0;
    for (; i > 0; i -= i & (0u - i))
        sum += s->tree[i];
    return sum;
}

/* The unused index with `before` unused indices below it (before < the
 * number of unused indices). */
static uint32_t unused_select(const unused_set *s, uint32_t before)
{
    uint32_t pos = 0, step = 1;
    while (step * 2 <= s->n)
        step *= 2;
    for (; step; step /= 2)
        if (pos + step <= s->n && s->tree[pos + step] <= before) {
            pos += step;
            before -= s->tree[pos];
        }
    return pos;
}

dmc_status dmc_permutation_encode(const dmc_alloc *alloc, const uint32_t *new_to_old, uint32_t V,
                                  dmc_buf *out, dmc_error *err)
{
    dmc_rc_encoder rc;
    dmc_int_model m[3];
    unused_set s;
    uint32_t i, next = 0, ctx = 0; /* previous index + 1 */
    dmc_status st = unused_init(&s, alloc, V, err);
    if (st != DMC_OK)
        return st;
    dmc_int_model_init(&m[0]);
    dmc_int_model_init(&m[1]);
    dmc_int_model_init(&m[2]);
    dmc_rc_encoder_init(&rc, out);
    for (i = 0; i < V; i++) {
        uint32_t x = new_to_old[i];
        int64_t d = (int64_t)unused_below(&s, x) - (int64_t)unused_below(&s, next);
        dmc_rc_encode_int(&rc, &m[ctx], (int32_t)d);
        ctx = d == 0 ? 0 : (d > -4 && d < 4) ? 1 : 2;
        unused_take(&s, x);
        next = x + 1;
    }
    dmc_rc_encoder_finish(&rc);
    dmc_free(alloc, s.tree);
    return out->failed ? dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the vertex order") : DMC_OK;
}

dmc_status dmc_permutation_decode(const dmc_alloc *alloc, const uint8_t *data, size_t size, uint32_t V,
                                  uint32_t *original_index, dmc_error *err)
{
    dmc_rc_decoder rc;
    dmc_int_model m[3];
    unused_set s;
    uint32_t i, next = 0, ctx = 0;
    dmc_status st = unused_init(&s, alloc, V, err);
    if (st != DMC_OK)
        return st;
    dmc_int_model_init(&m[0]);
    dmc_int_model_init(&m[1]);
    dmc_int_model_init(&m[2]);
    dmc_rc_decoder_init(&rc, data, size);
    for (i = 0; i < V && !rc.error; i++) {
        /* the rank of the index among the unused ones */
        int32_t dr = dmc_rc_decode_int(&rc, &m[ctx]);
        int64_t r = (int64_t)unused_below(&s, next) + dr;
        ctx = dr == 0 ? 0 : (dr > -4 && dr < 4) ? 1 : 2;
        if (r < 0 || r >= (int64_t)(V - i)) {
            rc.error = 1;
            break;
        }
        original_index[i] = unused_select(&s, (uint32_t)r);
        unused_take(&s, original_index[i]);
        next = original_index[i] + 1;
    }
    dmc_free(alloc, s.tree);
    if (rc.error)
        return dmc_fail(err, DMC_ERROR_FORMAT, "PERM: not a permutation of the %u vertices", V);
    return DMC_OK;
}
