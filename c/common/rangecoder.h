/*
 * rangecoder.h - adaptive binary range coder with exp-Golomb binarisation.
 *
 * The coder is the carry-propagating range coder of LZMA (32-bit range,
 * 64-bit low, byte-wise output) with 12-bit probabilities adapted by 1/16 of
 * the error after every bit. Integers are binarised as exp-Golomb codes whose
 * bits each have their own adaptive context (docs/FORMAT.md, "Entropy
 * coding"). Everything is integer arithmetic, so the WebAssembly decoder
 * gives the same results as the native one.
 */
#ifndef DMC_RANGECODER_H
#define DMC_RANGECODER_H

#include "buffer.h"

#define DMC_PROB_BITS 12
#define DMC_PROB_INIT (1u << (DMC_PROB_BITS - 1))
#define DMC_PROB_SHIFT 4
#define DMC_EG_MAX_PREFIX 32

typedef uint16_t dmc_prob;

/* Adaptive exp-Golomb model of signed or unsigned integers. */
typedef struct dmc_int_model {
    dmc_prob zero;                          /* value == 0 ? */
    dmc_prob sign;                          /* value < 0 ? (signed only) */
    dmc_prob prefix[DMC_EG_MAX_PREFIX];     /* unary length of |v| - 1 + 1 */
    dmc_prob suffix_top[DMC_EG_MAX_PREFIX]; /* the suffix's most significant bit */
} dmc_int_model;

void dmc_int_model_init(dmc_int_model *m);

typedef struct dmc_rc_encoder {
    dmc_buf *out;
    uint64_t low;
    uint32_t range;
    uint8_t cache;
    uint64_t cache_size;
} dmc_rc_encoder;

void dmc_rc_encoder_init(dmc_rc_encoder *e, dmc_buf *out);
void dmc_rc_encode_bit(dmc_rc_encoder *e, dmc_prob *p, unsigned bit);
void dmc_rc_encode_direct(dmc_rc_encoder *e, uint32_t value, unsigned bits);
/* Values must satisfy |v| < 2^30 (DMC_RC_MAX_MAGNITUDE); callers clamp. */
#define DMC_RC_MAX_MAGNITUDE ((1u << 30) - 1u)
void dmc_rc_encode_uint(dmc_rc_encoder *e, dmc_int_model *m, uint32_t v);
void dmc_rc_encode_int(dmc_rc_encoder *e, dmc_int_model *m, int32_t v);
void dmc_rc_encoder_finish(dmc_rc_encoder *e);

typedef struct dmc_rc_decoder {
    const uint8_t *p, *end;
    uint32_t range, code;
    int error; /* read past the end, or a code longer than allowed */
} dmc_rc_decoder;

void dmc_rc_decoder_init(dmc_rc_decoder *d, const uint8_t *data, size_t size);
unsigned dmc_rc_decode_bit(dmc_rc_decoder *d, dmc_prob *p);
uint32_t dmc_rc_decode_direct(dmc_rc_decoder *d, unsigned bits);
uint32_t dmc_rc_decode_uint(dmc_rc_decoder *d, dmc_int_model *m);
int32_t dmc_rc_decode_int(dmc_rc_decoder *d, dmc_int_model *m);

/* Decoder files whose one walk serves both directions (permutation.c,
 * famc_stream.c) call the encoder through these: a decode-only build
 * (-DDMC_DECODE_ONLY: the WebAssembly modules, whose walks never encode)
 * then links no encoder. */
#ifdef DMC_DECODE_ONLY
#define DMC_RC_ENCODE_BIT(e, p, bit) ((void)(e), (void)(p), (void)(bit))
#define DMC_RC_ENCODE_DIRECT(e, v, bits) ((void)(e), (void)(v), (void)(bits))
#define DMC_RC_ENCODE_INT(e, m, v) ((void)(e), (void)(m), (void)(v))
#else
#define DMC_RC_ENCODE_BIT dmc_rc_encode_bit
#define DMC_RC_ENCODE_DIRECT dmc_rc_encode_direct
#define DMC_RC_ENCODE_INT dmc_rc_encode_int
#endif

#endif
