/*
 * subdivision.h - midpoint subdivision of a triangle list, for the benches
 * that measure big meshes (bench_cholesky, bench_metric, subdivide): every
 * triangle into four, one new vertex per distinct edge. Header-only: each
 * bench is one program of its own.
 */
#ifndef DMC_BENCH_SUBDIVISION_H
#define DMC_BENCH_SUBDIVISION_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int subdivision_cmp_u64(const void *p, const void *q)
{
    uint64_t a = *(const uint64_t *)p, b = *(const uint64_t *)q;
    return a < b ? -1 : a > b;
}

static void *subdivision_alloc(size_t n)
{
    void *p = malloc(n ? n : 1);
    if (!p) {
        fprintf(stderr, "out of memory (%zu bytes) subdividing a mesh\n", n);
        exit(1);
    }
    return p;
}

/* The T triangles over V vertices subdivided: returns the 4 T new
 * triangles (malloc'd) and sets *edges_out to the E distinct edges,
 * sorted, each (a << 32 | b) with a < b (malloc'd): edge i's midpoint is
 * the new vertex V + i. */
static uint32_t *subdivide_triangles(const uint32_t *tri, uint32_t T, uint32_t V, uint64_t **edges_out,
                                     uint32_t *E_out)
{
    uint64_t *keys = subdivision_alloc((size_t)T * 3 * sizeof *keys);
    uint64_t *edges = subdivision_alloc((size_t)T * 3 * sizeof *edges);
    uint32_t *nt = subdivision_alloc((size_t)T * 12 * sizeof *nt), i, k, E = 0;
    for (i = 0; i < T; i++)
        for (k = 0; k < 3; k++) {
            uint32_t a = tri[3 * i + k], b = tri[3 * i + (k + 1) % 3];
            keys[3 * i + k] = a < b ? ((uint64_t)a << 32) | b : ((uint64_t)b << 32) | a;
        }
    memcpy(edges, keys, (size_t)T * 3 * sizeof *edges);
    qsort(edges, (size_t)T * 3, sizeof *edges, subdivision_cmp_u64);
    for (i = 0; i < 3 * T; i++)
        if (E == 0 || edges[i] != edges[E - 1])
            edges[E++] = edges[i];
    for (i = 0; i < T; i++) {
        uint32_t m[3], c[3];
        for (k = 0; k < 3; k++) {
            uint64_t *hit = bsearch(&keys[3 * i + k], edges, E, sizeof *edges, subdivision_cmp_u64);
            m[k] = V + (uint32_t)(hit - edges);
            c[k] = tri[3 * i + k];
        }
        {
            uint32_t quad[12] = {c[0], m[0], m[2], m[0], c[1], m[1], m[2], m[1], c[2], m[0], m[1], m[2]};
            memcpy(nt + 12 * (size_t)i, quad, sizeof quad);
        }
    }
    free(keys);
    *edges_out = edges;
    *E_out = E;
    return nt;
}

#endif
