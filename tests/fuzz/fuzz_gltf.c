/* The glTF reader (tinygltf plus the bridge's accessor checks) and the
 * baker on arbitrary bytes: an error status or a finite animation; the
 * clip-listing reader (DMC_GLTF_CLIPS_ONLY, the JSON alone) likewise, and
 * the warnings of both are strings. */
#include "fuzz.h"
#include "dmc_io.h"

#include <string.h>

static void check_handle(const dmc_gltf *g)
{
    uint32_t i;
    for (i = 0; i < dmc_gltf_warning_count(g); i++)
        FUZZ_REQUIRE(dmc_gltf_warning(g, i) != NULL && strlen(dmc_gltf_warning(g, i)) < 1000);
    FUZZ_REQUIRE(dmc_gltf_warning(g, i) == NULL);
    for (i = 0; i < dmc_gltf_clip_count(g); i++)
        FUZZ_REQUIRE(dmc_gltf_clip_name(g, i) != NULL && !(dmc_gltf_clip_start(g, i) > dmc_gltf_clip_end(g, i)));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    dmc_gltf *g = NULL;
    dmc_error err = {0};
    dmc_status st = dmc_gltf_create_from_memory(data, size, NULL, "fuzz.gltf", &fuzz_allocator, &g, &err);
    FUZZ_REQUIRE(fuzz_status_ok(st));
    FUZZ_REQUIRE((st == DMC_OK) == (g != NULL));
    if (g)
        check_handle(g);
    if (g && dmc_gltf_clip_count(g) > 0 &&
        (dmc_gltf_clip_end(g, 0) - dmc_gltf_clip_start(g, 0)) * 10.0 < 200.0) {
        dmc_animation *a = NULL;
        st = dmc_gltf_bake(g, 0, 10.0, &fuzz_allocator, &a, &err);
        FUZZ_REQUIRE(fuzz_status_ok(st));
        if (a) {
            FUZZ_REQUIRE(dmc_animation_vertex_count(a) == dmc_gltf_vertex_count(g));
            FUZZ_REQUIRE(dmc_animation_check_finite(a, &err) == DMC_OK);
            dmc_animation_destroy(a);
        }
    }
    dmc_gltf_destroy(g);
    g = NULL;
    st = dmc_gltf_create_from_memory_with_flags(data, size, NULL, "fuzz.gltf", DMC_GLTF_CLIPS_ONLY, &fuzz_allocator, &g, &err);
    FUZZ_REQUIRE(fuzz_status_ok(st));
    FUZZ_REQUIRE((st == DMC_OK) == (g != NULL));
    if (g) {
        check_handle(g);
        FUZZ_REQUIRE(dmc_gltf_vertex_count(g) == 0);
    }
    dmc_gltf_destroy(g);
    return 0;
}
