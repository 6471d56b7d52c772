/*
 * container.h - the .dmc container: signature, chunk framing with CRC-32,
 * and the HEAD chunk (docs/FORMAT.md).
 */
#ifndef DMC_CONTAINER_H
#define DMC_CONTAINER_H

#include "buffer.h"

#define DMC_SIGNATURE_SIZE 8
#define DMC_FORMAT_MAJOR DMC_FORMAT_VERSION_MAJOR
#define DMC_FORMAT_MINOR DMC_FORMAT_VERSION_MINOR
#define DMC_CHUNK_OVERHEAD 12            /* tag, length, CRC */
#define DMC_MAX_CHUNK_PAYLOAD (1u << 30) /* 1 GiB */
#define DMC_HEAD_SIZE 72
#define DMC_SEGM_FIXED_SIZE 44
#define DMC_PART_FIXED_SIZE 8
#define DMC_FAMC_FIXED_SIZE 4 /* first_frame; the FAMC stream follows */
/* SEGM flags: per-vertex step exponents precede the features */
#define DMC_SEGM_VERTEX_STEPS 1u
/* SEGM flags: each basis vector has a step exponent */
#define DMC_SEGM_BASIS_STEPS 2u
/* bits 8-15: geometry columns C (mode 0; 0 = Tutte weights for every
 * basis vector); bits 16-19: the geometric weights' blend with Tutte's, in
 * sixteenths; bits 20-22: the exponent of their prior 1 / length^(p / 4)
 * (FORMAT.md, "Geometric weights") */
#define DMC_SEGM_GEOMETRY_SHIFT 8
#define DMC_SEGM_GEOMETRY_MASK 0xFFu
#define DMC_SEGM_BLEND_SHIFT 16
#define DMC_SEGM_BLEND_MASK 0xFu
#define DMC_SEGM_PRIOR_SHIFT 20
#define DMC_SEGM_PRIOR_MASK 0x7u
#define DMC_SEGM_KNOWN_FLAGS (DMC_SEGM_VERTEX_STEPS | DMC_SEGM_BASIS_STEPS | \
                              (DMC_SEGM_GEOMETRY_MASK << DMC_SEGM_GEOMETRY_SHIFT) | \
                              (DMC_SEGM_BLEND_MASK << DMC_SEGM_BLEND_SHIFT) | \
                              (DMC_SEGM_PRIOR_MASK << DMC_SEGM_PRIOR_SHIFT))

#define DMC_TAG(a, b, c, d) ((uint32_t)(a) | ((uint32_t)(b) << 8) | ((uint32_t)(c) << 16) | ((uint32_t)(d) << 24))
#define DMC_TAG_HEAD DMC_TAG('H', 'E', 'A', 'D')
#define DMC_TAG_CONN DMC_TAG('C', 'O', 'N', 'N')
#define DMC_TAG_PERM DMC_TAG('P', 'E', 'R', 'M')
#define DMC_TAG_ANCH DMC_TAG('A', 'N', 'C', 'H')
#define DMC_TAG_PART DMC_TAG('P', 'A', 'R', 'T')
#define DMC_TAG_SEGM DMC_TAG('S', 'E', 'G', 'M')
#define DMC_TAG_FAMC DMC_TAG('F', 'A', 'M', 'C')

#define DMC_FLAG_PERMUTATION 1u

/* The smallest patch size (HEAD.patch_vertices) a file may ask for: below
 * it the anchors, one per patch at least, cost more than the factor saves. */
#define DMC_PATCH_MIN 256u

extern const uint8_t dmc_signature[DMC_SIGNATURE_SIZE - 4];

uint32_t dmc_crc32(uint32_t crc, const uint8_t *data, size_t size);

typedef struct dmc_header {
    uint32_t vertex_count, triangle_count, frame_count, segment_count;
    uint32_t segment_frames, anchor_count, flags, mode;
    uint32_t patch_vertices; /* mode 0: the Laplacian's patch size P (patches.h); 0: one Laplacian */
    uint32_t reserved;       /* 0 */
    double fps, start_frame, sampling;
    double average_edge_length;
} dmc_header;

void dmc_write_signature(dmc_buf *out);
/* Appends a chunk: tag, payload length, payload, CRC-32 of the three. */
void dmc_write_chunk(dmc_buf *out, uint32_t tag, const uint8_t *payload, size_t size);
void dmc_header_serialise(const dmc_header *h, uint8_t *payload); /* DMC_HEAD_SIZE bytes */
/* Parses and validates a HEAD payload. */
dmc_status dmc_header_parse(const uint8_t *payload, size_t size, dmc_header *h, dmc_error *err);

#endif
