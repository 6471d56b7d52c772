/*
 * rangecoder.c - see rangecoder.h.
 */
#include "rangecoder.h"

#define TOP (1u << 24)

void dmc_int_model_init(dmc_int_model *m)
{
    int i;
    m->zero = DMC_PROB_INIT;
    m->sign = DMC_PROB_INIT;
    for (i = 0; i < DMC_EG_MAX_PREFIX; i++) {
        m->prefix[i] = DMC_PROB_INIT;
        m->suffix_top[i] = DMC_PROB_INIT;
    }
}

/* ---- encoder ---------------------------------------------------------------- */

void dmc_rc_encoder_init(dmc_rc_encoder *e, dmc_buf *out)
{
    e->out = out;
    e->low = 0;
    e->range = 0xFFFFFFFFu;
    e->cache = 0;
    e->cache_size = 1;
}

static void shift_low(dmc_rc_encoder *e)
{
    if ((uint32_t)e->low < 0xFF000000u || (e->low >> 32) != 0) {
        uint8_t carry = (uint8_t)(e->low >> 32);
        uint8_t temp = e->cache;
        do {
            dmc_buf_byte(e->out, (uint8_t)(temp + carry));
            temp = 0xFF;
        } while (--e->cache_size != 0);
        e->cache = (uint8_t)(e->low >> 24);
    }
    e->cache_size++;
    e->low = (e->low & 0x00FFFFFFu) << 8;
}

void dmc_rc_encode_bit(dmc_rc_encoder *e, dmc_prob *p, unsigned bit)
{
    uint32_t bound = (e->range >> DMC_PROB_BITS) * *p;
    if (!bit) {
        e->range = bound;
        *p = (dmc_prob)(*p + (((1u << DMC_PROB_BITS) - *p) >> DMC_PROB_SHIFT));
    } else {
        e->low += bound;
        e->range -= bound;
        *p = (dmc_prob)(*p - (*p >> DMC_PROB_SHIFT));
    }
    while (e->range < TOP) {
        e->range <<= 8;
        shift_low(e);
    }
}

void dmc_rc_encode_direct(dmc_rc_encoder *e, uint32_t value, unsigned bits)
{
    while (bits--) {
        e->range >>= 1;
        if ((value >> bits) & 1u)
            e->low += e->range;
        while (e->range < TOP) {
            e->range <<= 8;
            shift_low(e);
        }
    }
}

void dmc_rc_encoder_finish(dmc_rc_encoder *e)
{
    int i;
    for (i = 0; i < 5; i++)
        shift_low(e);
}

/* v >= 0 as exp-Golomb of v: zero flag, then n = floor(log2(v)) as unary,
 * then the n bits below v's leading one (the top one context-coded). */
static void encode_magnitude(dmc_rc_encoder *e, dmc_int_model *m, uint32_t v)
{
    unsigned n = 0, i;
    while ((v >> n) > 1)
        n++;
    for (i = 0; i < n; i++)
        dmc_rc_encode_bit(e, &m->prefix[i], 1);
    if (n < DMC_EG_MAX_PREFIX - 1)
        dmc_rc_encode_bit(e, &m->prefix[n], 0);
    if (n > 0) {
        dmc_rc_encode_bit(e, &m->suffix_top[n], (v >> (n - 1)) & 1u);
        if (n > 1)
            dmc_rc_encode_direct(e, v & ((1u << (n - 1)) - 1u), n - 1);
    }
}

void dmc_rc_encode_uint(dmc_rc_encoder *e, dmc_int_model *m, uint32_t v)
{
    dmc_rc_encode_bit(e, &m->zero, v != 0);
    if (v)
        encode_magnitude(e, m, v);
}

void dmc_rc_encode_int(dmc_rc_encoder *e, dmc_int_model *m, int32_t v)
{
    dmc_rc_encode_bit(e, &m->zero, v != 0);
    if (v) {
        dmc_rc_encode_bit(e, &m->sign, v < 0);
        encode_magnitude(e, m, v < 0 ? (uint32_t)0 - (uint32_t)v : (uint32_t)v);
    }
}

/* ---- decoder ---------------------------------------------------------------- */

static uint8_t next_byte(dmc_rc_decoder *d)
{
    if (d->p >= d->end) {
        d->error = 1;
        return 0;
    }
    return *d->p++;
}

void dmc_rc_decoder_init(dmc_rc_decoder *d, const uint8_t *data, size_t size)
{
    int i;
    d->p = data;
    d->end = data + size;
    d->range = 0xFFFFFFFFu;
    d->code = 0;
    d->error = 0;
    for (i = 0; i < 5; i++)
        d->code = (d->code << 8) | next_byte(d);
}

unsigned dmc_rc_decode_bit(dmc_rc_decoder *d, dmc_prob *p)
{
    uint32_t bound = (d->range >> DMC_PROB_BITS) * *p;
    unsigned bit;
    if (d->code < bound) {
        d->range = bound;
        *p = (dmc_prob)(*p + (((1u << DMC_PROB_BITS) - *p) >> DMC_PROB_SHIFT));
        bit = 0;
    } else {
        d->code -= bound;
        d->range -= bound;
        *p = (dmc_prob)(*p - (*p >> DMC_PROB_SHIFT));
        bit = 1;
    }
    while (d->range < TOP) {
        d->range <<= 8;
        d->code = (d->code << 8) | next_byte(d);
    }
    return bit;
}

uint32_t dmc_rc_decode_direct(dmc_rc_decoder *d, unsigned bits)
{
    uint32_t v = 0;
    while (bits--) {
        d->range >>= 1;
        if (d->code >= d->range) {
            d->code -= d->range;
            v = (v << 1) | 1u;
        } else {
            v <<= 1;
        }
        while (d->range < TOP) {
            d->range <<= 8;
            d->code = (d->code << 8) | next_byte(d);
        }
    }
    return v;
}

static uint32_t decode_magnitude(dmc_rc_decoder *d, dmc_int_model *m)
{
    unsigned n = 0;
    uint32_t v;
    while (n < DMC_EG_MAX_PREFIX - 1 && dmc_rc_decode_bit(d, &m->prefix[n]))
        n++;
    if (n >= DMC_EG_MAX_PREFIX - 1) {
        d->error = 1; /* no value this long is ever written */
        return 0;
    }
    if (n == 0)
        return 1;
    v = 2u | dmc_rc_decode_bit(d, &m->suffix_top[n]);
    if (n > 1)
        v = (v << (n - 1)) | dmc_rc_decode_direct(d, n - 1);
    return v;
}

uint32_t dmc_rc_decode_uint(dmc_rc_decoder *d, dmc_int_model *m)
{
    if (!dmc_rc_decode_bit(d, &m->zero))
        return 0;
    return decode_magnitude(d, m);
}

int32_t dmc_rc_decode_int(dmc_rc_decoder *d, dmc_int_model *m)
{
    unsigned neg;
    uint32_t mag;
    if (!dmc_rc_decode_bit(d, &m->zero))
        return 0;
    neg = dmc_rc_decode_bit(d, &m->sign);
    mag = decode_magnitude(d, m);
    if (mag > 0x7FFFFFFFu) {
        d->error = 1;
        return 0;
    }
    return neg ? -(int32_t)mag : (int32_t)mag;
}
