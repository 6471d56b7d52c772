/*
 * connectivity.h - the connectivity coder: an Edgebreaker-like traversal of
 * the triangles across shared edges, with copies of repeated parts
 * (docs/FORMAT.md, "CONN chunk").
 *
 * The coder renumbers vertices in order of first appearance; that order is
 * the decoder's vertex order.
 */
#ifndef DMC_CONNECTIVITY_H
#define DMC_CONNECTIVITY_H

#include "buffer.h"

/* The traversal's parallelogram for each vertex, in decoder numbering:
 * vertex v entered as the apex of a triangle (a, b, v) whose parent has the
 * third vertex c gets (a, b, c), a vertex of a copied tree its original's,
 * moved; other vertices (tree roots, vertices no triangle uses) get (NONE,
 * NONE, NONE). Coddyc mode predicts from it. */
#define DMC_NO_VERTEX UINT32_MAX

/* FORMAT.md "Limits", rule 1: a CONN chunk of n bytes may claim at most
 * DMC_CONN_TRIANGLES_PER_BYTE (n + 16) triangles and leave at most
 * DMC_CONN_UNUSED_PER_BYTE (n + 16) vertices that no triangle uses, so
 * that the decoder's state (at most about 300 bytes a decoded triangle)
 * and the per-vertex tables are paid for by the chunk: an unused vertex
 * is a component of its own whose values can cost next to nothing, and
 * it costs a decoder about 150 bytes, so it pays a byte (format 3.0; 2.0
 * allowed 8 a byte). Honest meshes code 7-26 triangles a byte; the
 * encoder pads the chunk with zero bytes after its coded stream where a
 * mesh codes tighter or leaves vertices unused. */
#define DMC_CONN_TRIANGLES_PER_BYTE 64u
#define DMC_CONN_UNUSED_PER_BYTE 1u

/* The fewest CONN bytes n with per_byte (n + 16) >= count: what rule 1
 * asks for count triangles or unused vertices. The decoder refuses a
 * shorter chunk; the encoder pads to it. */
static inline uint64_t dmc_conn_bytes_needed(uint64_t count, uint32_t per_byte)
{
    uint64_t n = (count + per_byte - 1) / per_byte;
    return n > 16 ? n - 16 : 0;
}

/* Encodes triangle_count triangles over vertex_count vertices, appended
 * to out (range-coded bytes, then zero bytes if a stream of copies is too
 * short to pay for its triangles: docs/FORMAT.md, "Limits"). Writes new_to_old[vertex_count]: the original index
 * of each decoder-order vertex (vertices no triangle uses come last, in
 * original order), and, if predictors is not NULL, 3 * vertex_count
 * parallelogram vertices (above). Errors: DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_connectivity_encode(const dmc_alloc *alloc, uint32_t vertex_count,
                                   const uint32_t *triangles, uint32_t triangle_count,
                                   dmc_buf *out, uint32_t *new_to_old, uint32_t *predictors,
                                   dmc_error *err);

/* Decodes triangle_count triangles (decoder vertex order) from data. On
 * success *triangles_out holds 3 * triangle_count + 1 entries and, if
 * predictors_out is not NULL, *predictors_out the 3 * vertex_count
 * parallelograms (above); both are allocated through alloc and the caller
 * frees them (NULL on error). Rule 1 of FORMAT.md "Limits" is checked
 * here: the chunk of `size` bytes pays for the triangles claimed and for
 * the vertices no triangle uses. Hostile input gives DMC_ERROR_FORMAT,
 * never a read outside data or a loop longer than triangle_count steps.
 * Everything allocated, the output arrays included, grows with the
 * triangles and vertices decoded so far (tables of 1024 entries,
 * doubling), never with the counts claimed: at most about 300 t + 60 v
 * bytes + 200 KB of state for t triangles and v vertices, plus 12 t for
 * the triangles and 12 v for the parallelograms (FORMAT.md, "Limits");
 * only the unused vertices' parallelograms are added at the end, once
 * they are paid for. Errors: DMC_ERROR_FORMAT, DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_connectivity_decode(const dmc_alloc *alloc, const uint8_t *data, size_t size,
                                   uint32_t vertex_count, uint32_t triangle_count,
                                   uint32_t **triangles_out, uint32_t **predictors_out, dmc_error *err);

#endif
