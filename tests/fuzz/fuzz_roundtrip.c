/* Encoder and decoder together: the bytes describe a small animation
 * (counts, triangles, positions); encoding it twice must give the same
 * bytes, because the encoder is deterministic, and decoding must give back
 * the same counts. */
#include "fuzz.h"

#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    dmc_animation *a = NULL, *b = NULL;
    dmc_encoder_params p;
    dmc_error err = {0};
    uint8_t *one = NULL, *two = NULL;
    size_t n1 = 0, n2 = 0, i, pos = 6;
    uint32_t V, F, T, t, k;
    float *x;
    if (size < 6)
        return 0;
    V = 3 + data[0] % 40;
    F = 1 + data[1] % 12;
    T = 1 + data[2] % 60;
    dmc_encoder_params_default(&p);
    p.basis_count = data[3] % 10;
    p.k = (double)(data[4] % 16) - 4.0;
    p.keep_order = data[5] & 1;
    p.segment_frames = 1 + (data[5] >> 1) % 8;
    p.anchor_trials = 1 + (data[5] >> 5) % 3;
    /* bits 6-7 of data[4]: 0x80 Coddyc, 0xC0 FAMC (k its residuals' exponent) */
    p.mode = (data[4] & 0xC0) == 0xC0 ? DMC_MODE_FAMC : (data[4] & 0x80) ? DMC_MODE_CODDYC : DMC_MODE_LAPLACIAN;
    p.famc_residual = p.k;
    FUZZ_REQUIRE(dmc_animation_create(V, F, NULL, &a, &err) == DMC_OK);
    x = dmc_animation_positions(a);
    for (i = 0; i < (size_t)V * F * 3; i++) /* bytes as small coordinates, repeating */
        x[i] = (float)((int)data[(pos + i) % size] - 128) / 16.0f + (float)(i % 7) * 0.01f;
    {
        uint32_t *tris = malloc(3 * (size_t)T * sizeof *tris);
        for (t = 0; t < T; t++)
            for (k = 0; k < 3; k++)
                tris[3 * t + k] = data[(pos + 3 * t + k) % size] % V;
        FUZZ_REQUIRE(dmc_animation_set_triangles(a, tris, T, &err) == DMC_OK);
        free(tris);
    }
    if (dmc_encode(a, &p, NULL, &one, &n1, NULL, &err) == DMC_OK) {
        FUZZ_REQUIRE(dmc_encode(a, &p, NULL, &two, &n2, NULL, &err) == DMC_OK);
        FUZZ_REQUIRE(n1 == n2 && memcmp(one, two, n1) == 0);
        FUZZ_REQUIRE(dmc_decode(one, n1, NULL, &b, &err) == DMC_OK);
        FUZZ_REQUIRE(dmc_animation_vertex_count(b) == V && dmc_animation_frame_count(b) == F &&
                     dmc_animation_triangle_count(b) == T);
    }
    dmc_buffer_free(NULL, one);
    dmc_buffer_free(NULL, two);
    dmc_animation_destroy(a);
    dmc_animation_destroy(b);
    return 0;
}
