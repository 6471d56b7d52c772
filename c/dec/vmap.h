/*
 * vmap.h - the optional vmap chunk (docs/FORMAT.md, "vmap"): the map from
 * the coded (welded) vertices back to an original vertex layout, such as
 * glTF's, with that layout's triangles and, optionally, its input order and
 * quantised TEXCOORD_0. Decoding is in the decoder's files (vmap.c);
 * writing is c/enc/vmap_enc.c (encoder side). Both share the corner model
 * (dmc_vmap_corners) so they cannot drift apart.
 */
#ifndef DMC_VMAP_H
#define DMC_VMAP_H

#include "rangecoder.h"

#define DMC_TAG_VMAP DMC_TAG('v', 'm', 'a', 'p')
#define DMC_VMAP_FIXED_SIZE 48
#define DMC_VMAP_TEXCOORDS 1u
#define DMC_VMAP_ORDER 2u
#define DMC_VMAP_MAX_UV_BITS 24

typedef struct dmc_vmap {
    uint32_t count;        /* output vertices G */
    int ordered;           /* in input order (DMC_VMAP_ORDER) */
    uint32_t *source;      /* G decoder-order vertices */
    uint32_t *triangles;   /* 3 T output vertices */
    float *texcoords;      /* 2 G, or NULL */
} dmc_vmap;

/* Parses a vmap payload for V decoded vertices and the decoder's T
 * triangles. Every value is checked; DMC_ERROR_FORMAT names the field. */
dmc_status dmc_vmap_decode(const dmc_alloc *alloc, const uint8_t *payload, size_t size, uint32_t V,
                           const uint32_t *triangles, uint32_t T, dmc_vmap *out, dmc_error *err);
void dmc_vmap_free(const dmc_alloc *alloc, dmc_vmap *map);

/* The corner models: per corner whose vertex already has output vertices,
 * "a new one?" by how many it has (1, 2, 3, more), then which existing one,
 * counted from the most recently used. */
typedef struct dmc_vmap_models {
    dmc_prob is_new[4];
    dmc_int_model which;
} dmc_vmap_models;
void dmc_vmap_models_init(dmc_vmap_models *m);

/* The per-vertex lists of output vertices, most recently used first:
 * head[w] (V entries, NONE = empty), next[g] (G entries), count[w]. */
typedef struct dmc_vmap_lists {
    uint32_t *head, *next, *count;
} dmc_vmap_lists;
#define DMC_VMAP_NONE UINT32_MAX
/* Returns the i-th output vertex of w's list and moves it to the front. */
uint32_t dmc_vmap_take(dmc_vmap_lists *l, uint32_t w, uint32_t i);
void dmc_vmap_push(dmc_vmap_lists *l, uint32_t w, uint32_t g);

/* Texture coordinate prediction (FORMAT.md, vmap step 5): for each output
 * vertex, from the output triangles alone, how its quantised UV is
 * predicted from earlier vertices': the previous vertex, a corner of its
 * first triangle, the midpoint of that triangle's other two corners, or the
 * parallelogram with the triangle across their edge. */
enum { DMC_UV_PREVIOUS = 0, DMC_UV_COPY = 1, DMC_UV_MIDPOINT = 2, DMC_UV_PARALLELOGRAM = 3 };
typedef struct dmc_uv_recipe {
    uint32_t a, b, c;
    uint32_t kind;
} dmc_uv_recipe;
dmc_status dmc_vmap_uv_recipes(const dmc_alloc *alloc, const uint32_t *triangles, uint32_t T, uint32_t G,
                               dmc_uv_recipe *out, dmc_error *err);
/* The prediction of vertex g's coordinate on axis (q: 2 per vertex, the
 * earlier ones filled); always within the range of the earlier values. */
int64_t dmc_vmap_uv_predict(const dmc_uv_recipe *r, const int64_t *q, uint32_t g, int axis, int64_t max);

/* Encoder side (c/enc/vmap_enc.c). dmc_vmap_check: the map's arrays
 * against the animation encoded (the welded one), before any work.
 * dmc_vmap_encode: the chunk's payload, from the plan's vertex order
 * (new_to_old) and CONN payload, appended to payload. */
dmc_status dmc_vmap_check(const dmc_animation *welded, const dmc_vertex_map_input *in, dmc_error *err);
dmc_status dmc_vmap_encode(const dmc_alloc *alloc, const dmc_animation *welded, const uint32_t *new_to_old,
                           const uint8_t *conn, size_t conn_size, const dmc_vertex_map_input *in, dmc_buf *payload,
                           dmc_error *err);

#endif
