/* The streaming decoder fed in chunk sizes taken from the input's first
 * bytes: the events come in order and end as the one-shot decode does. */
#include "fuzz.h"

#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    dmc_decoder *d = NULL;
    dmc_error err = {0};
    dmc_status st = DMC_OK, whole;
    dmc_animation *a = NULL;
    size_t pos = 4, step_index = 0;
    int header = 0, ended = 0;
    uint32_t segments = 0;
    if (size < 4)
        return 0;
    whole = dmc_decode(data + 4, size - 4, &fuzz_allocator, &a, &err);
    dmc_animation_destroy(a);
    FUZZ_REQUIRE(dmc_decoder_create(&fuzz_allocator, &d, &err) == DMC_OK);
    while (st == DMC_OK && !ended) {
        dmc_event ev;
        st = dmc_decoder_next(d, &ev, &err);
        if (st != DMC_OK)
            break;
        if (ev.type == DMC_EVENT_NEED_DATA) {
            size_t n = 1 + data[step_index++ % 4] % 64;
            if (pos >= size) {
                dmc_decoder_finish(d);
                continue;
            }
            if (n > size - pos)
                n = size - pos;
            st = dmc_decoder_push(d, data + pos, n, &err);
            pos += n;
        } else if (ev.type == DMC_EVENT_HEADER) {
            FUZZ_REQUIRE(!header);
            header = 1;
        } else if (ev.type == DMC_EVENT_SEGMENT || ev.type == DMC_EVENT_PREVIEW) {
            /* a preview: part of the segment's basis vectors, which stay */
            int preview = ev.type == DMC_EVENT_PREVIEW;
            float frame[3 * 64];
            dmc_stream_info info;
            dmc_segment_view view;
            FUZZ_REQUIRE(header && ev.segment == segments);
            FUZZ_REQUIRE(dmc_decoder_info(d, &info) == DMC_OK);
            FUZZ_REQUIRE(dmc_decoder_segment(d, ev.segment, &view) == DMC_OK);
            if (preview)
                FUZZ_REQUIRE(view.basis_count > 0 && view.basis_count < view.basis_total);
            if (info.vertex_count <= 64)
                FUZZ_REQUIRE(dmc_decoder_frame_positions(d, view.first_frame, 1, frame, &err) == DMC_OK);
            if (!preview) {
                dmc_decoder_release_segment(d, ev.segment);
                segments++;
            }
        } else {
            ended = 1;
        }
    }
    FUZZ_REQUIRE(fuzz_status_ok(st));
    /* the same verdict as the one-shot decode */
    FUZZ_REQUIRE((st == DMC_OK) == (whole == DMC_OK));
    dmc_decoder_destroy(d);
    return 0;
}
