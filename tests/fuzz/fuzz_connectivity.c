/* The connectivity decoder alone: the first 4 bytes give the vertex and
 * triangle counts, the rest is the stream. */
#include "fuzz.h"

#include "connectivity.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    dmc_alloc alloc;
    dmc_error err = {0};
    uint32_t V, T, *tris;
    dmc_status st;
    if (size < 4)
        return 0;
    V = 1 + (((uint32_t)data[0] << 8) | data[1]) % 4096;
    T = (((uint32_t)data[2] << 8) | data[3]) % 8192;
    dmc_alloc_init(&alloc, &fuzz_allocator);
    st = dmc_connectivity_decode(&alloc, data + 4, size - 4, V, T, &tris, NULL, &err);
    FUZZ_REQUIRE(st == DMC_OK || st == DMC_ERROR_FORMAT || st == DMC_ERROR_OUT_OF_MEMORY);
    if (st == DMC_OK) {
        size_t i;
        for (i = 0; i < 3 * (size_t)T; i++)
            FUZZ_REQUIRE(tris[i] < V);
    }
    dmc_free(&alloc, tris);
    return 0;
}
