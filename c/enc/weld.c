/*
 * weld.c - dmc_weld: vertices equal in every frame become one.
 *
 * Exporters split a vertex wherever its UV or normal differs (glTF keeps one
 * index per attribute tuple); the codec needs the surface those copies
 * belong to, or the Laplacian sees cracks along every seam. Equality is
 * bit for bit (after -0 == 0), so welding never moves a vertex.
 */
#include "internal.h"
#include "dmc_io.h"

#include <stdlib.h>

static uint32_t bits(float x)
{
    return x == 0.0f ? 0u : dmc_float_to_bits(x); /* -0 and +0 weld */
}

/* A hash of the whole trajectory of vertex v (positions of every frame). */
static uint64_t trajectory_hash(const float *pos, uint32_t V, uint32_t F, uint32_t v)
{
    uint64_t h = 1469598103934665603ull;
    uint32_t f, a;
    for (f = 0; f < F; f++)
        for (a = 0; a < 3; a++) {
            h ^= bits(pos[((size_t)f * V + v) * 3 + a]);
            h *= 1099511628211ull;
            h ^= h >> 29;
        }
    return h;
}

static int same_trajectory(const float *pos, uint32_t V, uint32_t F, uint32_t u, uint32_t v)
{
    uint32_t f, a;
    for (f = 0; f < F; f++)
        for (a = 0; a < 3; a++)
            if (bits(pos[((size_t)f * V + u) * 3 + a]) != bits(pos[((size_t)f * V + v) * 3 + a]))
                return 0;
    return 1;
}

dmc_status dmc_weld(const dmc_animation *in, const dmc_allocator *allocator, dmc_animation **welded,
                    uint32_t *map, dmc_error *err)
{
    dmc_alloc alloc;
    uint32_t V, F, W = 0, v, f;
    size_t cap, mask, i;
    uint64_t *hashes = NULL;
    uint32_t *table = NULL, *first = NULL, *tris = NULL;
    dmc_animation *out = NULL;
    dmc_status st = DMC_OK;
    if (!welded)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_weld: welded is NULL");
    *welded = NULL;
    if (!in || !map)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_weld: NULL argument");
    dmc_alloc_init(&alloc, allocator);
    V = in->vertex_count;
    F = in->frame_count;
    for (cap = 16; cap < 2 * (size_t)V; cap *= 2)
        ;
    mask = cap - 1;
    hashes = dmc_alloc_array(&alloc, V, sizeof *hashes);
    table = dmc_alloc_array(&alloc, cap, sizeof *table);   /* open addressing: welded index + 1, 0 = empty */
    first = dmc_alloc_array(&alloc, V, sizeof *first);     /* first input vertex of each welded one */
    if (!hashes || !table || !first) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for welding %u vertices", V);
        goto done;
    }
    memset(table, 0, cap * sizeof *table);
    for (v = 0; v < V; v++) {
        uint64_t h = trajectory_hash(in->positions, V, F, v);
        hashes[v] = h;
        for (i = (size_t)h & mask;; i = (i + 1) & mask) {
            uint32_t w = table[i];
            if (w == 0) {
                table[i] = ++W;
                first[W - 1] = v;
                map[v] = W - 1;
                break;
            }
            if (hashes[first[w - 1]] == h && same_trajectory(in->positions, V, F, first[w - 1], v)) {
                map[v] = w - 1;
                break;
            }
        }
    }
    st = dmc_animation_create(W, F, allocator, &out, err);
    if (st != DMC_OK)
        goto done;
    for (f = 0; f < F; f++)
        for (v = 0; v < W; v++)
            memcpy(out->positions + ((size_t)f * W + v) * 3, in->positions + ((size_t)f * V + first[v]) * 3,
                   3 * sizeof(float));
    if (in->triangle_count) {
        size_t n = (size_t)in->triangle_count * 3;
        tris = dmc_alloc_array(&alloc, n, sizeof *tris);
        if (!tris) {
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %u triangles", in->triangle_count);
            goto done;
        }
        for (i = 0; i < n; i++)
            tris[i] = map[in->triangles[i]];
        st = dmc_animation_set_triangles(out, tris, in->triangle_count, err);
    }
    if (st == DMC_OK)
        st = dmc_animation_set_timing(out, in->timing, err);
done:
    dmc_free(&alloc, hashes);
    dmc_free(&alloc, table);
    dmc_free(&alloc, first);
    dmc_free(&alloc, tris);
    if (st != DMC_OK) {
        dmc_animation_destroy(out);
        return st;
    }
    *welded = out;
    return DMC_OK;
}
