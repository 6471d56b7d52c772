/*
 * container.c - see container.h.
 */
#include "container.h"

#include <math.h>

/* "DMC" and a byte that no text file starts with: 0x89 0x44 0x4D 0x43
 * (as PNG does), then the format version as two little-endian u16. */
const uint8_t dmc_signature[DMC_SIGNATURE_SIZE - 4] = {0x89, 'D', 'M', 'C'};

/* CRC-32 (ISO-HDLC, reflected 0xEDB88320) by a table made on the stack
 * for each call: 2048 shifts, a few microseconds once a chunk, where a
 * constant table would cost the web decoder 1.2 KB gzipped and a static
 * one filled on first use would be shared state. */
uint32_t dmc_crc32(uint32_t crc, const uint8_t *p, size_t n)
{
    uint32_t table[256], i, k;
    for (i = 0; i < 256; i++) {
        uint32_t c = i;
        for (k = 0; k < 8; k++)
            c = c & 1u ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        table[i] = c;
    }
    crc = ~crc;
    while (n--)
        crc = table[(crc ^ *p++) & 0xFFu] ^ (crc >> 8);
    return ~crc;
}

void dmc_write_signature(dmc_buf *out)
{
    dmc_buf_put(out, dmc_signature, sizeof dmc_signature);
    dmc_buf_byte(out, DMC_FORMAT_MAJOR);
    dmc_buf_byte(out, 0);
    dmc_buf_byte(out, DMC_FORMAT_MINOR);
    dmc_buf_byte(out, 0);
}

void dmc_write_chunk(dmc_buf *out, uint32_t tag, const uint8_t *payload, size_t size)
{
    uint8_t head[8];
    uint32_t crc;
    dmc_store_le32(head, tag);
    dmc_store_le32(head + 4, (uint32_t)size);
    crc = dmc_crc32(0, head, 8);
    crc = dmc_crc32(crc, payload, size);
    dmc_buf_put(out, head, 8);
    dmc_buf_put(out, payload, size);
    dmc_buf_u32(out, crc);
}

static void put64(uint8_t *p, uint64_t v)
{
    dmc_store_le32(p, (uint32_t)v);
    dmc_store_le32(p + 4, (uint32_t)(v >> 32));
}

static void putf64(uint8_t *p, double v)
{
    uint64_t bits;
    memcpy(&bits, &v, 8);
    put64(p, bits);
}

void dmc_header_serialise(const dmc_header *h, uint8_t *p)
{
    memset(p, 0, DMC_HEAD_SIZE);
    dmc_store_le32(p + 0, h->vertex_count);
    dmc_store_le32(p + 4, h->triangle_count);
    dmc_store_le32(p + 8, h->frame_count);
    dmc_store_le32(p + 12, h->segment_count);
    dmc_store_le32(p + 16, h->segment_frames);
    dmc_store_le32(p + 20, h->anchor_count);
    dmc_store_le32(p + 24, h->flags);
    dmc_store_le32(p + 28, h->mode);
    dmc_store_le32(p + 32, h->patch_vertices);
    dmc_store_le32(p + 36, h->reserved);
    putf64(p + 40, h->fps);
    putf64(p + 48, h->start_frame);
    putf64(p + 56, h->sampling);
    putf64(p + 64, h->average_edge_length);
}

dmc_status dmc_header_parse(const uint8_t *payload, size_t size, dmc_header *h, dmc_error *err)
{
    dmc_reader r;
    if (size != DMC_HEAD_SIZE)
        return dmc_fail(err, DMC_ERROR_FORMAT, "HEAD chunk of %zu bytes (must be %d)", size, DMC_HEAD_SIZE);
    dmc_reader_init(&r, payload, size);
    h->vertex_count = dmc_read_u32(&r);
    h->triangle_count = dmc_read_u32(&r);
    h->frame_count = dmc_read_u32(&r);
    h->segment_count = dmc_read_u32(&r);
    h->segment_frames = dmc_read_u32(&r);
    h->anchor_count = dmc_read_u32(&r);
    h->flags = dmc_read_u32(&r);
    h->mode = dmc_read_u32(&r);
    h->patch_vertices = dmc_read_u32(&r);
    h->reserved = dmc_read_u32(&r);
    h->fps = dmc_read_f64(&r);
    h->start_frame = dmc_read_f64(&r);
    h->sampling = dmc_read_f64(&r);
    h->average_edge_length = dmc_read_f64(&r);
    if (h->vertex_count == 0 || h->vertex_count > DMC_MAX_VERTICES)
        return dmc_fail(err, DMC_ERROR_FORMAT, "HEAD: vertex count %u outside 1..%u", h->vertex_count, DMC_MAX_VERTICES);
    if (h->frame_count == 0 || h->frame_count > DMC_MAX_FRAMES)
        return dmc_fail(err, DMC_ERROR_FORMAT, "HEAD: frame count %u outside 1..%u", h->frame_count, DMC_MAX_FRAMES);
    if (h->triangle_count > DMC_MAX_TRIANGLES)
        return dmc_fail(err, DMC_ERROR_FORMAT, "HEAD: triangle count %u above %u", h->triangle_count, DMC_MAX_TRIANGLES);
    if ((uint64_t)h->vertex_count * h->frame_count > DMC_MAX_POSITIONS)
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "HEAD: %u vertices x %u frames is too large", h->vertex_count, h->frame_count);
    if (h->segment_count == 0 || h->segment_count > h->frame_count)
        return dmc_fail(err, DMC_ERROR_FORMAT, "HEAD: segment count %u outside 1..%u", h->segment_count, h->frame_count);
    if (h->anchor_count == 0 || h->anchor_count > h->vertex_count)
        return dmc_fail(err, DMC_ERROR_FORMAT, "HEAD: anchor count %u outside 1..%u", h->anchor_count, h->vertex_count);
    if (h->reserved != 0)
        return dmc_fail(err, DMC_ERROR_FORMAT, "HEAD: reserved field at byte 36 is not zero");
    if (h->patch_vertices != 0 && (h->mode != 0 || h->patch_vertices < DMC_PATCH_MIN ||
                                   h->patch_vertices >= h->vertex_count))
        return dmc_fail(err, DMC_ERROR_FORMAT,
                        "HEAD: patch size %u must be 0, or in mode 0 at least %u and under the vertex count %u",
                        h->patch_vertices, DMC_PATCH_MIN, h->vertex_count);
    if (h->flags & ~DMC_FLAG_PERMUTATION)
        return dmc_fail(err, DMC_ERROR_FORMAT, "HEAD: reserved flag bits set (0x%x)", h->flags);
    if (h->mode > 2)
        return dmc_fail(err, DMC_ERROR_UNSUPPORTED, "HEAD: coding mode %u is not supported", h->mode);
    if (h->mode != 0 && h->anchor_count != 1)
        return dmc_fail(err, DMC_ERROR_FORMAT, "HEAD: coding mode %u has no anchors (anchor count must be 1)",
                        h->mode);
    if (!isfinite(h->fps) || !(h->fps > 0) || !isfinite(h->start_frame) || !isfinite(h->sampling) ||
        !(h->sampling > 0) || !isfinite(h->average_edge_length) || !(h->average_edge_length > 0))
        return dmc_fail(err, DMC_ERROR_FORMAT, "HEAD: timing or edge length not finite and positive");
    return DMC_OK;
}
