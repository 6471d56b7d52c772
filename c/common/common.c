/*
 * common.c - status names, error messages and the allocator wrapper.
 */
#include "internal.h"

#include <stdlib.h>

#define DMC_STR2(x) #x
#define DMC_STR(x) DMC_STR2(x)

unsigned dmc_version(void)
{
    return DMC_VERSION_NUMBER;
}

const char *dmc_version_string(void)
{
    return DMC_STR(DMC_VERSION_MAJOR) "." DMC_STR(DMC_VERSION_MINOR) "." DMC_STR(DMC_VERSION_PATCH);
}

const char *dmc_status_string(dmc_status status)
{
    switch (status) {
    case DMC_OK: return "DMC_OK";
    case DMC_ERROR_INVALID_ARGUMENT: return "DMC_ERROR_INVALID_ARGUMENT";
    case DMC_ERROR_OUT_OF_MEMORY: return "DMC_ERROR_OUT_OF_MEMORY";
    case DMC_ERROR_IO: return "DMC_ERROR_IO";
    case DMC_ERROR_FORMAT: return "DMC_ERROR_FORMAT";
    case DMC_ERROR_TRUNCATED: return "DMC_ERROR_TRUNCATED";
    case DMC_ERROR_BAD_DATA: return "DMC_ERROR_BAD_DATA";
    case DMC_ERROR_MISMATCH: return "DMC_ERROR_MISMATCH";
    case DMC_ERROR_TOO_LARGE: return "DMC_ERROR_TOO_LARGE";
    case DMC_ERROR_UNSUPPORTED: return "DMC_ERROR_UNSUPPORTED";
    }
    return "DMC_ERROR_UNKNOWN";
}

dmc_status dmc_fail(dmc_error *err, dmc_status status, const char *fmt, ...)
{
    if (err) {
        va_list ap;
        err->status = status;
        va_start(ap, fmt);
        dmc_vformat(err->message, sizeof err->message, fmt, ap);
        va_end(ap);
    }
    return status;
}

static void *default_alloc(void *opaque, size_t size)
{
    (void)opaque;
    return malloc(size);
}

static void default_free(void *opaque, void *ptr)
{
    (void)opaque;
    free(ptr);
}

void dmc_alloc_init(dmc_alloc *alloc, const dmc_allocator *user)
{
    if (user && user->alloc && user->free) {
        alloc->a = *user;
    } else {
        alloc->a.alloc = default_alloc;
        alloc->a.free = default_free;
        alloc->a.opaque = NULL;
    }
}

int dmc_mul_size(size_t count, size_t size, size_t *out)
{
    if (size != 0 && count > SIZE_MAX / size)
        return 0;
    *out = count * size;
    return 1;
}

void *dmc_alloc_array(const dmc_alloc *alloc, size_t count, size_t size)
{
    size_t bytes;
    if (!dmc_mul_size(count, size, &bytes))
        return NULL;
    return alloc->a.alloc(alloc->a.opaque, bytes ? bytes : 1);
}

void *dmc_alloc_zeroed(const dmc_alloc *alloc, size_t count, size_t size)
{
    void *p = dmc_alloc_array(alloc, count, size);
    if (p)
        memset(p, 0, count * size);
    return p;
}

void dmc_free(const dmc_alloc *alloc, void *ptr)
{
    if (ptr)
        alloc->a.free(alloc->a.opaque, ptr);
}
