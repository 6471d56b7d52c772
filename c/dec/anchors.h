/*
 * anchors.h - where the Laplacian's anchors go (encoder) and the ANCH
 * chunk that lists them (docs/FORMAT.md, "ANCH").
 *
 * The anchors pin what the Laplacian coordinates lose: each component's
 * position, and the low-frequency error that accumulates far from any pin.
 * The encoder spreads them by farthest-point sampling over the mesh graph
 * (the accumulated error grows with the distance to the nearest anchor);
 * the file lists them, so a decoder needs no placement rule.
 */
#ifndef DMC_ANCHORS_H
#define DMC_ANCHORS_H

#include "buffer.h"
#include "laplacian.h"

/* The anchor count the encoder uses by default: one per component and
 * 1.25% of the vertices more. */
uint32_t dmc_anchors_default_count(uint32_t vertex_count, uint32_t component_count);

/* Places `requested` anchors (raised to the component count, at most V) on
 * the mesh of `mesh` (its neighbour lists and component count; its own
 * anchors are ignored): one per component, member number next() mod size of
 * its ascending members (splitmix64 from `seed`), then each next anchor at
 * the vertex farthest in edge hops from every anchor so far (on ties, the
 * one that reached that distance last). Writes the anchors ascending into *anchors_out (allocated
 * from alloc; the caller frees it) and their count into *count_out.
 * Errors: DMC_ERROR_OUT_OF_MEMORY; DMC_ERROR_INVALID_ARGUMENT when
 * requested > V. Deterministic; thread-safe on distinct outputs. */
dmc_status dmc_anchors_place(const dmc_alloc *alloc, const dmc_laplacian *mesh, uint32_t requested, uint64_t seed,
                             uint32_t **anchors_out, uint32_t *count_out, dmc_error *err);

/* The ANCH payload: N ascending anchors as a range-coded stream of gaps
 * (anchor r - anchor r-1 - 1, the first from -1). */
void dmc_anchors_encode(dmc_buf *out, const uint32_t *anchors, uint32_t count);

/* Reads N = count ascending anchors below V from the payload p (n bytes)
 * into anchors (count entries). Errors: DMC_ERROR_FORMAT (a count the
 * payload cannot hold, an anchor out of order or >= V, or a truncated
 * stream), with a message. Every component holding an anchor is checked
 * when the Laplacian is built (dmc_laplacian_build). */
dmc_status dmc_anchors_decode(const uint8_t *p, size_t n, uint32_t V, uint32_t count, uint32_t *anchors,
                              dmc_error *err);

#endif
