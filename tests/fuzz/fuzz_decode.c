/* The whole decoder on arbitrary bytes: an error status or a well-formed
 * animation, never a crash. */
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    dmc_animation *a = NULL;
    dmc_error err = {0};
    dmc_status st = dmc_decode(data, size, &fuzz_allocator, &a, &err);
    FUZZ_REQUIRE(fuzz_status_ok(st));
    FUZZ_REQUIRE((st == DMC_OK) == (a != NULL));
    if (a) {
        FUZZ_REQUIRE(dmc_animation_vertex_count(a) > 0 && dmc_animation_frame_count(a) > 0);
        dmc_animation_destroy(a);
    }
    return 0;
}
