/*
 * famc_stream.h - FAMC mode's coded stream (issue 21): a fixed header and
 * one range-coded stream (c/common/rangecoder.h) carrying a
 * dmc_famc_symbols (c/dec/famc.h) exactly; the connectivity is not in it
 * (dmc codes it in CONN and hands the decoder the triangles and the
 * parallelogram predictors before FAMC data).
 *
 * Layout (all little-endian; docs/FORMAT.md will hold the normative text):
 *
 *   offset size  field
 *   0      1     version, 1
 *   1      1     flags: bit 0 the first frame is predicted by the
 *                parallelograms of CONN, bit 1 contexts and cluster
 *                candidates use the mesh's neighbours; other bits 0
 *   2      2     reserved, 0
 *   4      4     V, vertices
 *   8      4     F, frames (1..DMC_FAMC_MAX_FRAMES)
 *   12     4     K, clusters (1..V)
 *   16     4     E, weight list entries (V..16 V)
 *   20     8     l, the length unit (binary64, finite, > 0)
 *   28     8     r, the linear parts' divisor (binary64, finite, > 0)
 *   36     2     e_first       step_first       = l 2^(-e/256)  (int16, in
 *                                256ths of an octave: see
 *                                dmc_famc_step_code_apply)
 *   38     2     e_translation step_translation = l 2^(-e/256)
 *   40     2     e_transform   step_offset      = l 2^(-e/256), step_linear = step_offset / r
 *   42     2     e_weight      step_weight      = 2^(-e/256)
 *   44     2     e_residual    step_residual    = l 2^(-e/256)
 *   46     2     reserved, 0
 *   48     c     the range-coded symbols (c/common/rangecoder.h), then any
 *                bytes (the encoder pads with zeros so that the values
 *                claimed are paid for; a decoder ignores them)
 *
 * Limits (FORMAT.md rule 1): the values claimed, 3 V + 3 F + 12 F K +
 * 2 E - V + 3 F V, are at most DMC_FAMC_VALUES_PER_BYTE (c + 16); nothing
 * is allocated before that holds.
 *
 * The coded symbols, in this order (the binarisation and the contexts
 * are those of famc_stream.c, one walk shared by both directions):
 *   1. the first frame, vertex by vertex, axis by axis: the difference
 *      from the integer prediction (parallelogram q[a] + q[b] - q[c] when
 *      flag bit 0 and the vertex's three name earlier vertices, else the
 *      previous vertex, else 0); context: the differences of its context
 *      neighbours (below) on that axis and of its previous axis;
 *   2. the translations' DCT coefficients, frequency by frequency;
 *   3. every vertex's own cluster (a hit among its earlier neighbours'
 *      clusters by votes, else "the next cluster not seen yet": clusters
 *      are numbered by their lowest vertex, else ceil(log2 K) bypass
 *      bits), then per vertex the count of its other clusters, each an
 *      index into its neighbours' clusters by votes (the first 32 met;
 *      explicit past them) followed by its weight;
 *   4. the transforms' DCT coefficients in the array's order, each as the
 *      difference from its cluster's parent's (the earlier cluster
 *      sharing the most mesh edges with it): a linear entry is predicted
 *      by the parent's symbol, an offset by the parent's map moved to the
 *      cluster's centroid, round((b_p + L_p (o_c - o_p)) / step_offset)
 *      in doubles in a fixed order; context: kind, parent or not, band,
 *      the differences at the two lower frequencies, of the entries of
 *      the same kind before it and of the parent's;
 *   5. the residuals' DCT coefficients in the array's order, with flag
 *      bit 1 each as the difference from half the mean of its context
 *      neighbours' at the same frequency and axis (rounded, halves away
 *      from 0); context: the band, the series' two lower frequencies and,
 *      at the same frequency, the context neighbours' and the vertex's
 *      previous axis.
 * A vertex's context neighbours are its (up to 8) latest earlier mesh
 * neighbours with flag bit 1, else its parallelogram's vertices, else the
 * previous vertex. Every integer is a zero flag, a sign, the unary
 * exponent floor(log2 |v|) and the mantissa (two bits adaptive, the rest
 * bypass), on adaptive binary contexts (two-speed estimates).
 *
 * Determinism: integer arithmetic apart from the steps (exact powers of
 * two, one division) and the offsets' prediction (+ - * / in a fixed
 * order, no FMA: famc.h); no libm; native and WebAssembly decode the same
 * symbols.
 */
#ifndef DMC_FAMC_STREAM_H
#define DMC_FAMC_STREAM_H

#include "famc.h"
#include "rangecoder.h"

#define DMC_FAMC_STREAM_VERSION 1u
#define DMC_FAMC_HEADER_BYTES 48u
#define DMC_FAMC_VALUES_PER_BYTE 2048u
#define DMC_FAMC_FLAG_PARALLELOGRAM 1u
#define DMC_FAMC_FLAG_NEIGHBOURS 2u

/* How the steps are written: step = l 2^(-e/256) (the weights' 2^(-e/256))
 * for the int16 exponents in 256ths of an octave (fine enough for an
 * optimiser to land on a target), step_linear = step_offset /
 * linear_divisor. */
typedef struct dmc_famc_step_code {
    double length;         /* l: finite, > 0 */
    double linear_divisor; /* r: finite, > 0 */
    int16_t first, translation, transform, weight, residual;
} dmc_famc_step_code;

/* The six steps of s from code: with e = 256 q + r (0 <= r < 256), the
 * length times h_j = 2^(-2^j/256) (by square roots from sqrt(1/2)) for
 * each set bit j of r, ascending (a rounding each; exact for r = 0), then
 * q exact halvings (or -q doublings), and one division for step_linear;
 * the same on every platform. Checks nothing:
 * dmc_famc_check refuses steps that are not finite and positive. */
void dmc_famc_step_code_apply(const dmc_famc_step_code *code, dmc_famc_symbols *s);

/* What the decoder knows of the mesh before FAMC data, in decoder vertex
 * order (borrowed). vertex_count: V of the mesh (a stream of another V
 * is refused); triangles: triangle_count * 3 indices (NULL when 0);
 * predictors: 3 V parallelogram vertices (c/dec/connectivity.h) or NULL.
 * The encoder must be given the same as the decoder will be. */
typedef struct dmc_famc_mesh {
    uint32_t vertex_count;
    const uint32_t *triangles;
    uint32_t triangle_count;
    const uint32_t *predictors;
} dmc_famc_mesh;

/* Decoded symbols: owned arrays, viewed by `symbols`. */
typedef struct dmc_famc_decoded {
    dmc_alloc alloc;
    dmc_famc_symbols symbols;
    int32_t *first, *translation, *transform, *weight, *residual;
    uint32_t *weight_offsets, *weight_cluster;
} dmc_famc_decoded;

/* Decodes data (size bytes: header and coded stream; untrusted) into
 * symbols. mesh may be NULL (no triangles, no predictors); a stream whose
 * flags need what mesh lacks is refused. The header's counts are checked
 * against the bytes before anything is allocated; time is linear in the
 * bytes and the mesh. On success the symbols pass dmc_famc_check and
 * every dequantised symbol is a finite float. Errors: DMC_ERROR_FORMAT
 * (the message names the field), DMC_ERROR_TOO_LARGE (sizes),
 * DMC_ERROR_INVALID_ARGUMENT (NULL data or out, a triangle index >= V),
 * DMC_ERROR_OUT_OF_MEMORY; a stream of another V than the mesh's, or with
 * flags needing what the mesh lacks, is DMC_ERROR_FORMAT;
 * *out is NULL on error. */
dmc_status dmc_famc_stream_decode(const uint8_t *data, size_t size, const dmc_famc_mesh *mesh,
                                  const dmc_allocator *allocator, dmc_famc_decoded **out, dmc_error *err);

/* Frees a decoded result; accepts NULL. */
void dmc_famc_decoded_destroy(dmc_famc_decoded *d);

/* ---- shared by famc_stream.c and c/enc/famc_code.c --------------------------------- */

/* The header's fields. */
typedef struct dmc_famc_header {
    uint32_t flags, vertex_count, frame_count, cluster_count, entry_count;
    dmc_famc_step_code steps;
} dmc_famc_header;

/* Writes the DMC_FAMC_HEADER_BYTES of h. */
void dmc_famc_header_write(const dmc_famc_header *h, uint8_t *out);

/* The values a stream of header h claims (Limits rule 1). */
uint64_t dmc_famc_claimed_values(const dmc_famc_header *h);

/* The reconstruction's inverse DCTs cost S F^2 multiply-adds for the
 * S = 3 + 12 K + 3 V series of length F, and their table 8 F^2 bytes:
 * a stream pays for them as rule 5 has factorisations paid for, at most
 * DMC_FAMC_WORK_PER_BYTE multiply-adds and DMC_FAMC_TABLE_PER_BYTE
 * table entries a coded byte (c + 16 bytes paying, as for the values),
 * so that neither the time nor the memory per byte of a short stream
 * claiming many frames exceeds a real one's. */
#define DMC_FAMC_WORK_PER_BYTE 65536u
#define DMC_FAMC_TABLE_PER_BYTE 64u

/* The fewest coded bytes (after the header) a stream of header h needs:
 * its values, its inverse DCTs' work and their table paid for. */
uint64_t dmc_famc_min_coded_bytes(const dmc_famc_header *h);

/* One direction of the range coder (encode: `enc` non-NULL, `dec` NULL). */
typedef struct dmc_famc_coder {
    dmc_rc_encoder *enc;
    dmc_rc_decoder *dec;
} dmc_famc_coder;

/* Where each array's coded part ends in the encoder's output (bytes from
 * the start of the coded stream; the range coder's carry delay makes each
 * boundary exact to a few bytes, the total exact). */
enum { DMC_FAMC_PART_FIRST, DMC_FAMC_PART_TRANSLATION, DMC_FAMC_PART_CLUSTERS, DMC_FAMC_PART_TRANSFORM,
       DMC_FAMC_PART_RESIDUAL, DMC_FAMC_PARTS };

/* Codes the symbol arrays of s in stream order (above) in the direction
 * of c, with the header h (counts, flags) and the mesh. Encoding reads
 * the arrays of s; decoding writes them (the arrays must then be allocated
 * to the header's sizes, weight_offsets V + 1, weight_cluster E, weight
 * E - V, and are cast from const: the decoder owns them). part_end (may
 * be NULL) receives the encoder's output size after each part. Errors
 * (decoding): DMC_ERROR_FORMAT naming the field; DMC_ERROR_OUT_OF_MEMORY,
 * DMC_ERROR_INVALID_ARGUMENT (encoding a value the stream cannot hold). */
dmc_status dmc_famc_walk(dmc_famc_coder *c, const dmc_alloc *alloc, const dmc_famc_header *h,
                         const dmc_famc_mesh *mesh, dmc_famc_symbols *s, size_t part_end[DMC_FAMC_PARTS],
                         dmc_error *err);

#endif /* DMC_FAMC_STREAM_H */
