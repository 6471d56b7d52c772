/* The mdd reader on arbitrary bytes. */
#include "fuzz.h"
#include "dmc_io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    dmc_animation *a = NULL;
    dmc_error err = {0};
    dmc_status st = dmc_read_mdd_memory(data, size, "fuzz.mdd", &fuzz_allocator, &a, &err);
    FUZZ_REQUIRE(fuzz_status_ok(st));
    FUZZ_REQUIRE((st == DMC_OK) == (a != NULL));
    if (a) {
        FUZZ_REQUIRE(dmc_animation_check_finite(a, &err) == DMC_OK);
        dmc_animation_destroy(a);
    }
    return 0;
}
