/*
 * io_mdd.c - MDD (NewTek Motion Designer) reader and writer.
 *
 * Layout, big endian: int32 frame count F, int32 vertex count V, F float32
 * times in seconds, then F x V x 3 float32. Blender's exporter writes one
 * extra frame (the rest pose) before the animated ones without counting it
 * in F; a file whose size fits F + 1 frames exactly is read as that, and the
 * rest frame is skipped.
 */
#include "io.h"
#include "dmc_io.h"

#include <math.h>

dmc_status dmc_read_mdd_memory(const uint8_t *data, size_t size, const char *name,
                               const dmc_allocator *allocator, dmc_animation **out,
                               dmc_error *err)
{
    int32_t frames, vertices;
    uint64_t header, frame_bytes, expected;
    size_t skip = 0;
    dmc_animation *anim;
    dmc_status st;

    if (!name)
        name = "MDD input";
    if (!out || (!data && size))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_read_mdd_memory: NULL argument");
    *out = NULL;
    if (size < 8)
        return dmc_fail(err, DMC_ERROR_TRUNCATED, "%s: %zu bytes, shorter than the 8-byte MDD header",
                        name, size);
    frames = (int32_t)dmc_load_be32(data);
    vertices = (int32_t)dmc_load_be32(data + 4);
    if (vertices < 0 || frames < 0)
        return dmc_fail(err, DMC_ERROR_FORMAT,
                        "%s: negative count in MDD header (%d frames, %d vertices)", name,
                        (int)frames, (int)vertices);
    st = dmc_check_counts((uint32_t)vertices, (uint32_t)frames, name, err);
    if (st != DMC_OK)
        return st;
    header = 8 + 4 * (uint64_t)frames;
    frame_bytes = 12 * (uint64_t)vertices;
    expected = header + frame_bytes * (uint64_t)frames;
    if ((uint64_t)size == expected + frame_bytes) {
        skip = (size_t)frame_bytes; /* Blender's rest frame */
    } else if ((uint64_t)size < expected) {
        return dmc_fail(err, DMC_ERROR_TRUNCATED,
                        "%s: truncated: %d frames x %d vertices need %llu bytes, the file has %zu",
                        name, (int)frames, (int)vertices, (unsigned long long)expected, size);
    } else if ((uint64_t)size != expected) {
        return dmc_fail(err, DMC_ERROR_FORMAT,
                        "%s: %zu bytes fit neither %d nor %d frames of %d vertices (not an MDD file?)",
                        name, size, (int)frames, (int)frames + 1, (int)vertices);
    }

    st = dmc_animation_create((uint32_t)vertices, (uint32_t)frames, allocator, &anim, err);
    if (st != DMC_OK)
        return st;
    st = dmc_decode_positions(anim->positions, data + header + skip,
                              (size_t)vertices * (size_t)frames * 3, dmc_load_be32,
                              (uint32_t)vertices, name, err);
    if (st != DMC_OK) {
        dmc_animation_destroy(anim);
        return st;
    }
    if (frames >= 2) {
        /* Times are seconds; a positive, finite first step gives the fps. */
        double t0 = dmc_bits_to_float(dmc_load_be32(data + 8));
        double t1 = dmc_bits_to_float(dmc_load_be32(data + 12));
        double step = t1 - t0;
        if (isfinite(t0) && isfinite(step) && step > 0.0 && isfinite(1.0 / step)) {
            anim->timing.fps = 1.0 / step;
            anim->timing.start_frame = t0 / step;
        }
    }
    *out = anim;
    return DMC_OK;
}

void dmc_mdd_write_header(dmc_out *out, uint32_t vertex_count, uint32_t frame_count, dmc_timing timing)
{
    uint8_t word[4];
    uint32_t f;
    dmc_store_be32(word, frame_count);
    dmc_out_write(out, word, 4);
    dmc_store_be32(word, vertex_count);
    dmc_out_write(out, word, 4);
    for (f = 0; f < frame_count; f++) {
        double t = (timing.start_frame + f * timing.sampling) / timing.fps;
        dmc_store_be32(word, dmc_float_to_bits((float)t));
        dmc_out_write(out, word, 4);
    }
}
