/*
 * io_pc2.c - Point Cache 2 (.pc2) reader and writer.
 *
 * Layout, little endian: char[12] "POINTCACHE2\0", int32 version (1),
 * int32 vertex count, float32 start frame, float32 sampling, int32 frame
 * count; then frames x vertices x 3 float32.
 */
#include "io.h"
#include "dmc_io.h"

#include <math.h>

#define PC2_HEADER_SIZE 32
static const char pc2_magic[12] = "POINTCACHE2";

dmc_status dmc_read_pc2_memory(const uint8_t *data, size_t size, const char *name,
                               const dmc_allocator *allocator, dmc_animation **out,
                               dmc_error *err)
{
    int32_t version, vertices, frames;
    float start, sampling;
    uint64_t expected;
    dmc_animation *anim;
    dmc_timing timing;
    dmc_status st;

    if (!name)
        name = "PC2 input";
    if (!out || (!data && size))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_read_pc2_memory: NULL argument");
    *out = NULL;
    if (size < PC2_HEADER_SIZE)
        return dmc_fail(err, DMC_ERROR_TRUNCATED, "%s: %zu bytes, shorter than the 32-byte PC2 header",
                        name, size);
    if (memcmp(data, pc2_magic, sizeof pc2_magic) != 0)
        return dmc_fail(err, DMC_ERROR_FORMAT, "%s: not a PC2 file (no POINTCACHE2 signature)", name);
    version = (int32_t)dmc_load_le32(data + 12);
    vertices = (int32_t)dmc_load_le32(data + 16);
    start = dmc_bits_to_float(dmc_load_le32(data + 20));
    sampling = dmc_bits_to_float(dmc_load_le32(data + 24));
    frames = (int32_t)dmc_load_le32(data + 28);
    if (version != 1)
        return dmc_fail(err, DMC_ERROR_UNSUPPORTED, "%s: PC2 version %d (only version 1 exists)",
                        name, (int)version);
    if (vertices < 0 || frames < 0)
        return dmc_fail(err, DMC_ERROR_FORMAT, "%s: negative count in header (%d vertices, %d frames)",
                        name, (int)vertices, (int)frames);
    st = dmc_check_counts((uint32_t)vertices, (uint32_t)frames, name, err);
    if (st != DMC_OK)
        return st;
    if (!isfinite(start) || !isfinite(sampling) || sampling <= 0.0f)
        return dmc_fail(err, DMC_ERROR_BAD_DATA,
                        "%s: start frame %g and sampling %g must be finite, sampling > 0",
                        name, (double)start, (double)sampling);
    expected = PC2_HEADER_SIZE + (uint64_t)vertices * (uint64_t)frames * 12u;
    if ((uint64_t)size < expected)
        return dmc_fail(err, DMC_ERROR_TRUNCATED,
                        "%s: truncated: %d vertices x %d frames need %llu bytes, the file has %zu",
                        name, (int)vertices, (int)frames, (unsigned long long)expected, size);
    if ((uint64_t)size > expected)
        return dmc_fail(err, DMC_ERROR_FORMAT,
                        "%s: %llu bytes after the last frame (header says %d vertices x %d frames)",
                        name, (unsigned long long)((uint64_t)size - expected), (int)vertices, (int)frames);

    st = dmc_animation_create((uint32_t)vertices, (uint32_t)frames, allocator, &anim, err);
    if (st != DMC_OK)
        return st;
    st = dmc_decode_positions(anim->positions, data + PC2_HEADER_SIZE,
                              (size_t)vertices * (size_t)frames * 3, dmc_load_le32,
                              (uint32_t)vertices, name, err);
    if (st != DMC_OK) {
        dmc_animation_destroy(anim);
        return st;
    }
    timing = anim->timing;
    timing.start_frame = start;
    timing.sampling = sampling;
    anim->timing = timing;
    *out = anim;
    return DMC_OK;
}

void dmc_pc2_write_header(dmc_out *out, uint32_t vertex_count, uint32_t frame_count, dmc_timing timing)
{
    uint8_t header[PC2_HEADER_SIZE];
    memcpy(header, pc2_magic, sizeof pc2_magic);
    dmc_store_le32(header + 12, 1);
    dmc_store_le32(header + 16, vertex_count);
    dmc_store_le32(header + 20, dmc_float_to_bits((float)timing.start_frame));
    dmc_store_le32(header + 24, dmc_float_to_bits((float)timing.sampling));
    dmc_store_le32(header + 28, frame_count);
    dmc_out_write(out, header, sizeof header);
}
