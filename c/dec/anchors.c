/*
 * anchors.c - the ANCH list's decoder (see anchors.h; placement and the
 * encoder are in c/enc/anchors_enc.c).
 */
#include "anchors.h"
#include "rangecoder.h"

dmc_status dmc_anchors_decode(const uint8_t *p, size_t n, uint32_t V, uint32_t count, uint32_t *anchors,
                              dmc_error *err)
{
    dmc_rc_decoder rc;
    dmc_int_model m;
    uint64_t next = 0;
    uint32_t r;
    if (count > V)
        return dmc_fail(err, DMC_ERROR_FORMAT, "ANCH: %u anchors for %u vertices", count, V);
    dmc_int_model_init(&m);
    dmc_rc_decoder_init(&rc, p, n);
    for (r = 0; r < count && !rc.error; r++) {
        uint64_t a = next + dmc_rc_decode_uint(&rc, &m);
        if (a >= V)
            return dmc_fail(err, DMC_ERROR_FORMAT, "ANCH: anchor %u is vertex %llu, beyond the %u vertices", r,
                            (unsigned long long)a, V);
        anchors[r] = (uint32_t)a;
        next = a + 1;
    }
    if (rc.error)
        return dmc_fail(err, DMC_ERROR_FORMAT, "ANCH: the stream ends before its %u anchors", count);
    return DMC_OK;
}
