/*
 * buffer.h - a growable byte buffer for the encoder, through the object's
 * allocator. A failed allocation sets `failed` and later writes are dropped,
 * so callers check once at the end.
 */
#ifndef DMC_BUFFER_H
#define DMC_BUFFER_H

#include "internal.h"

typedef struct dmc_buf {
    const dmc_alloc *alloc;
    uint8_t *data;
    size_t size, capacity;
    int failed;
} dmc_buf;

void dmc_buf_init(dmc_buf *b, const dmc_alloc *alloc);
void dmc_buf_free(dmc_buf *b);
int dmc_buf_reserve(dmc_buf *b, size_t extra);
void dmc_buf_put(dmc_buf *b, const void *bytes, size_t n);
void dmc_buf_byte(dmc_buf *b, uint8_t v);
void dmc_buf_u32(dmc_buf *b, uint32_t v);   /* little endian */
void dmc_buf_u64(dmc_buf *b, uint64_t v);   /* little endian */
void dmc_buf_f64(dmc_buf *b, double v);     /* IEEE 754 binary64, little endian */

/* Bounds-checked little-endian reader over untrusted bytes: a read past the
 * end sets `overrun` and yields zeros, so parsers check once per chunk. */
typedef struct dmc_reader {
    const uint8_t *p, *end;
    int overrun;
} dmc_reader;

void dmc_reader_init(dmc_reader *r, const uint8_t *data, size_t size);
uint8_t dmc_read_u8(dmc_reader *r);
uint32_t dmc_read_u32(dmc_reader *r);
uint64_t dmc_read_u64(dmc_reader *r);
double dmc_read_f64(dmc_reader *r);
size_t dmc_reader_left(const dmc_reader *r);

#endif
