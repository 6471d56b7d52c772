/*
 * internal.h - helpers shared by the library's own files: allocation through
 * the caller's allocator with overflow checks, error reporting, byte order.
 * Nothing here is part of the public interface.
 */
#ifndef DMC_INTERNAL_H
#define DMC_INTERNAL_H

#include "dmc.h"

#include <stdarg.h>
#include <stdint.h>
#include <string.h>

#if defined(__GNUC__)
#define DMC_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define DMC_PRINTF(a, b)
#endif

/* A status no public function returns: an encoder trial whose candidate
 * is rejected (and which the caller replaces by the next), kept apart from
 * DMC_ERROR_BAD_DATA so that genuine errors are never swallowed. */
#define DMC_STATUS_REJECTED ((dmc_status)0x100)

/* Records status and a formatted message in err (if non-NULL) and returns
 * status, so error paths read `return dmc_fail(err, DMC_ERROR_X, "...", ...);` */
dmc_status dmc_fail(dmc_error *err, dmc_status status, const char *fmt, ...) DMC_PRINTF(3, 4);

/* vsnprintf and snprintf of the library's own (format.c): the same bytes as
 * glibc's for flags - + space # 0, width, precision, * and the conversions
 * d i u o x X c s p % f F e E g G (floats exact, no libm), on every platform,
 * and no libc printf in the wasm decoder. Always NUL-terminates when size > 0;
 * returns the length the whole output would have. */
int dmc_vformat(char *out, size_t size, const char *fmt, va_list ap);
int dmc_format(char *out, size_t size, const char *fmt, ...) DMC_PRINTF(3, 4);

/* Copies src into out (size bytes), truncating and NUL-terminating as
 * snprintf(out, size, "%s", src) does; returns strlen(src). out and src
 * may overlap. */
size_t dmc_copy_string(char *out, size_t size, const char *src);

/* The allocator every object keeps: the caller's or malloc/free. */
typedef struct dmc_alloc {
    dmc_allocator a;
} dmc_alloc;

void dmc_alloc_init(dmc_alloc *alloc, const dmc_allocator *user);

/* Allocates count * size bytes, refusing products that overflow size_t and
 * zero-size requests (which return a distinct 1-byte block so that NULL
 * always means failure). */
void *dmc_alloc_array(const dmc_alloc *alloc, size_t count, size_t size);
void *dmc_alloc_zeroed(const dmc_alloc *alloc, size_t count, size_t size);
void dmc_free(const dmc_alloc *alloc, void *ptr);

/* Sorts n values ascending (sort.c): small index lists of the decoder. */
void dmc_sort_u32(uint32_t *x, size_t n);

/* count * size without overflow: returns 0 and leaves *out alone on overflow. */
int dmc_mul_size(size_t count, size_t size, size_t *out);

/* Explicit byte order, no pointer casts (unaligned-safe). */
static inline uint32_t dmc_load_le32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
static inline uint32_t dmc_load_be32(const uint8_t *p)
{
    return (uint32_t)p[3] | ((uint32_t)p[2] << 8) | ((uint32_t)p[1] << 16) | ((uint32_t)p[0] << 24);
}
static inline void dmc_store_le32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); p[2] = (uint8_t)(v >> 16); p[3] = (uint8_t)(v >> 24);
}
static inline void dmc_store_be32(uint8_t *p, uint32_t v)
{
    p[3] = (uint8_t)v; p[2] = (uint8_t)(v >> 8); p[1] = (uint8_t)(v >> 16); p[0] = (uint8_t)(v >> 24);
}
static inline float dmc_bits_to_float(uint32_t bits)
{
    float f;
    memcpy(&f, &bits, sizeof f);
    return f;
}
static inline uint32_t dmc_float_to_bits(float f)
{
    uint32_t bits;
    memcpy(&bits, &f, sizeof bits);
    return bits;
}

/* The animation object (public as an opaque handle). */
struct dmc_animation {
    dmc_alloc alloc;
    uint32_t vertex_count;
    uint32_t frame_count;
    uint32_t triangle_count;
    float *positions;     /* frame_count * vertex_count * 3 */
    uint32_t *triangles;  /* triangle_count * 3, or NULL */
    dmc_timing timing;
};

/* Validates the counts of an animation about to be created: non-zero, within
 * the DMC_MAX_* limits. `what` names the input in the message. */
dmc_status dmc_check_counts(uint32_t vertex_count, uint32_t frame_count,
                            const char *what, dmc_error *err);

#endif /* DMC_INTERNAL_H */
