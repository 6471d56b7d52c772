/*
 * buffer.c - growable output buffer and bounds-checked input reader.
 */
#include "buffer.h"

void dmc_buf_init(dmc_buf *b, const dmc_alloc *alloc)
{
    memset(b, 0, sizeof *b);
    b->alloc = alloc;
}

void dmc_buf_free(dmc_buf *b)
{
    dmc_free(b->alloc, b->data);
    b->data = NULL;
    b->size = b->capacity = 0;
}

int dmc_buf_reserve(dmc_buf *b, size_t extra)
{
    size_t need, cap;
    uint8_t *grown;
    if (b->failed)
        return 0;
    if (extra <= b->capacity - b->size)
        return 1;
    if (extra > SIZE_MAX - b->size) {
        b->failed = 1;
        return 0;
    }
    need = b->size + extra;
    cap = b->capacity ? b->capacity : 256;
    while (cap < need)
        cap = cap > SIZE_MAX / 2 ? need : cap * 2;
    grown = dmc_alloc_array(b->alloc, cap, 1);
    if (!grown) {
        b->failed = 1;
        return 0;
    }
    if (b->size)
        memcpy(grown, b->data, b->size);
    dmc_free(b->alloc, b->data);
    b->data = grown;
    b->capacity = cap;
    return 1;
}

void dmc_buf_put(dmc_buf *b, const void *bytes, size_t n)
{
    if (n && dmc_buf_reserve(b, n)) {
        memcpy(b->data + b->size, bytes, n);
        b->size += n;
    }
}

void dmc_buf_byte(dmc_buf *b, uint8_t v)
{
    if (dmc_buf_reserve(b, 1))
        b->data[b->size++] = v;
}

void dmc_buf_u32(dmc_buf *b, uint32_t v)
{
    uint8_t w[4];
    dmc_store_le32(w, v);
    dmc_buf_put(b, w, 4);
}

void dmc_buf_u64(dmc_buf *b, uint64_t v)
{
    dmc_buf_u32(b, (uint32_t)v);
    dmc_buf_u32(b, (uint32_t)(v >> 32));
}

void dmc_buf_f64(dmc_buf *b, double v)
{
    uint64_t bits;
    memcpy(&bits, &v, 8);
    dmc_buf_u64(b, bits);
}

void dmc_reader_init(dmc_reader *r, const uint8_t *data, size_t size)
{
    r->p = data;
    r->end = data + size;
    r->overrun = 0;
}

size_t dmc_reader_left(const dmc_reader *r)
{
    return (size_t)(r->end - r->p);
}

uint8_t dmc_read_u8(dmc_reader *r)
{
    if (r->p >= r->end) {
        r->overrun = 1;
        return 0;
    }
    return *r->p++;
}

uint32_t dmc_read_u32(dmc_reader *r)
{
    uint32_t v;
    if (dmc_reader_left(r) < 4) {
        r->overrun = 1;
        r->p = r->end;
        return 0;
    }
    v = dmc_load_le32(r->p);
    r->p += 4;
    return v;
}

uint64_t dmc_read_u64(dmc_reader *r)
{
    uint64_t lo = dmc_read_u32(r);
    return lo | ((uint64_t)dmc_read_u32(r) << 32);
}

double dmc_read_f64(dmc_reader *r)
{
    uint64_t bits = dmc_read_u64(r);
    double v;
    memcpy(&v, &bits, 8);
    return v;
}
