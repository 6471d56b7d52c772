/*
 * fuzz.h - shared by the fuzz targets (one per file, each defining
 * LLVMFuzzerTestOneInput) and the replay driver that runs their corpora as
 * an ordinary test. A target aborts only on a failure that must never
 * happen (a crash of its own accord would be found by the sanitizers).
 */
#ifndef DMC_FUZZ_H
#define DMC_FUZZ_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "dmc.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FUZZ_REQUIRE(cond)                                                              \
    do {                                                                                \
        if (!(cond)) {                                                                  \
            fprintf(stderr, "%s:%d: requirement failed: %s\n", __FILE__, __LINE__, #cond); \
            abort();                                                                    \
        }                                                                               \
    } while (0)

/* The statuses a decoder or reader may return on hostile bytes. */
static inline int fuzz_status_ok(dmc_status st)
{
    return st == DMC_OK || st == DMC_ERROR_FORMAT || st == DMC_ERROR_TRUNCATED ||
           st == DMC_ERROR_UNSUPPORTED || st == DMC_ERROR_TOO_LARGE || st == DMC_ERROR_BAD_DATA ||
           st == DMC_ERROR_OUT_OF_MEMORY;
}

/* Allocations above this many bytes in one request are refused by the fuzz
 * allocator, so that a claim the input cannot justify shows up as an
 * out-of-memory error instead of exhausting the machine. */
#define FUZZ_MAX_ALLOCATION ((size_t)256 << 20)

static inline void *fuzz_alloc(void *opaque, size_t size)
{
    (void)opaque;
    return size > FUZZ_MAX_ALLOCATION ? NULL : malloc(size);
}

static inline void fuzz_free(void *opaque, void *p)
{
    (void)opaque;
    free(p);
}

static const dmc_allocator fuzz_allocator = {fuzz_alloc, fuzz_free, NULL};

#endif
