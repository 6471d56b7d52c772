/*
 * vmap.h - the optional vmap chunk (docs/FORMAT.md, "vmap"): the map from
 * the coded (welded) vertices back to an original vertex layout, such as
 * glTF's, with that layout's triangles and, optionally, quantised
 * TEXCOORD_0. Decoding is in the decoder's files (vmap.c); writing is
 * vmap_encode.c (encoder side).
 */
#ifndef DMC_VMAP_H
#define DMC_VMAP_H

#include "rangecoder.h"

#define DMC_TAG_VMAP DMC_TAG('v', 'm', 'a', 'p')
#define DMC_VMAP_FIXED_SIZE 48
#define DMC_VMAP_TEXCOORDS 1u
#define DMC_VMAP_MAX_UV_BITS 24

typedef struct dmc_vmap {
    uint32_t count;        /* output vertices G */
    uint32_t *source;      /* G decoder-order vertices */
    uint32_t *triangles;   /* 3 T output vertices */
    float *texcoords;      /* 2 G, or NULL */
} dmc_vmap;

/* Parses a vmap payload for V decoded vertices and the decoder's T
 * triangles. Every value is checked; DMC_ERROR_FORMAT names the field. */
dmc_status dmc_vmap_decode(const dmc_alloc *alloc, const uint8_t *payload, size_t size, uint32_t V,
                           const uint32_t *triangles, uint32_t T, dmc_vmap *out, dmc_error *err);
void dmc_vmap_free(const dmc_alloc *alloc, dmc_vmap *map);

/* For each output vertex g, its rank among the output vertices with the
 * same source (in increasing g), and for each decoder vertex the first
 * index of its output vertices in `members` (offsets: V + 1 entries,
 * members: G entries sorted by source then g). Shared by both directions. */
void dmc_vmap_members(const uint32_t *source, uint32_t G, uint32_t V, uint32_t *offsets, uint32_t *members);

#endif
