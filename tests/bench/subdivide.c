/*
 * subdivide - big test inputs for issue 23 ("Scale"): a point cache and its
 * mesh midpoint-subdivided L times (every triangle into four, each new
 * vertex at its edge's midpoint in every frame), plus a tiny fixed noise so
 * that the new vertices are not exactly predictable from the old ones (as
 * a real dense mesh's are not): each new vertex of level l moves by a
 * pseudo-random offset of at most 1e-3 of its edge's length in frame 0,
 * the same offset in every frame (a fixed xorshift seed: the same files on
 * every run). pdance (7,061 vertices) gives 28,238, 112,946 and 451,778.
 *
 *   subdivide IN.pc2 IN.obj LEVELS OUT.pc2 OUT.obj
 *
 * The positions stay in float, frame by frame; memory is the output's size
 * (12 V F bytes) plus the edge tables.
 */
#define _POSIX_C_SOURCE 200809L
#include "dmc.h"
#include "dmc_io.h"
#include "subdivision.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static uint64_t rng = 0x9e3779b97f4a7c15ull;

static double uniform(void) /* in [-1, 1) */
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (double)(rng >> 11) / 4503599627370496.0 - 1.0;
}

/* One level: the distinct edges (sorted), each a new vertex; the new
 * triangles; the new positions of every frame. */
static void level(uint32_t *V, uint32_t F, uint32_t **tri, uint32_t *T, float **pos)
{
    uint32_t nT = *T, i, k, E, f, V0 = *V, V1;
    uint64_t *edges;
    uint32_t *nt = subdivide_triangles(*tri, nT, V0, &edges, &E);
    float *np, *p = *pos;
    double *offset;
    V1 = V0 + E;
    /* the noise: fixed per new vertex, scaled by its edge in frame 0 */
    offset = subdivision_alloc((size_t)E * 3 * sizeof *offset);
    for (i = 0; i < E; i++) {
        uint32_t a = (uint32_t)(edges[i] >> 32), b = (uint32_t)edges[i];
        double d2 = 0;
        for (k = 0; k < 3; k++) {
            double d = (double)p[3 * (size_t)a + k] - p[3 * (size_t)b + k];
            d2 += d * d;
        }
        for (k = 0; k < 3; k++)
            offset[3 * (size_t)i + k] = 1e-3 * sqrt(d2) * uniform();
    }
    np = subdivision_alloc((size_t)V1 * F * 3 * sizeof *np);
    for (f = 0; f < F; f++) {
        const float *src = p + (size_t)f * V0 * 3;
        float *dst = np + (size_t)f * V1 * 3;
        memcpy(dst, src, (size_t)V0 * 3 * sizeof *dst);
        for (i = 0; i < E; i++) {
            uint32_t a = (uint32_t)(edges[i] >> 32), b = (uint32_t)edges[i];
            for (k = 0; k < 3; k++)
                dst[3 * ((size_t)V0 + i) + k] =
                    (float)(0.5 * ((double)src[3 * (size_t)a + k] + src[3 * (size_t)b + k]) + offset[3 * (size_t)i + k]);
        }
    }
    free(offset);
    free(edges);
    free(*tri);
    free(*pos);
    *tri = nt;
    *pos = np;
    *V = V1;
    *T = 4 * nT;
}

int main(int argc, char **argv)
{
    dmc_error err = {0};
    dmc_animation *anim = NULL, *mesh = NULL, *out = NULL;
    uint32_t V, F, T, L, l, *tri;
    float *pos;
    if (argc != 6) {
        fprintf(stderr, "usage: subdivide IN.pc2 IN.obj LEVELS OUT.pc2 OUT.obj\n");
        return 2;
    }
    L = (uint32_t)atoi(argv[3]);
    if (dmc_read_animation(argv[1], DMC_FORMAT_UNKNOWN, NULL, &anim, &err) != DMC_OK ||
        dmc_read_animation(argv[2], DMC_FORMAT_OBJ, NULL, &mesh, &err) != DMC_OK) {
        fprintf(stderr, "subdivide: %s\n", err.message);
        return 1;
    }
    V = dmc_animation_vertex_count(anim);
    F = dmc_animation_frame_count(anim);
    T = dmc_animation_triangle_count(mesh);
    if (dmc_animation_vertex_count(mesh) != V) {
        fprintf(stderr, "subdivide: the mesh has %u vertices, the point cache %u\n",
                dmc_animation_vertex_count(mesh), V);
        return 1;
    }
    tri = subdivision_alloc((size_t)T * 3 * sizeof *tri);
    memcpy(tri, dmc_animation_triangles(mesh), (size_t)T * 3 * sizeof *tri);
    pos = subdivision_alloc((size_t)V * F * 3 * sizeof *pos);
    memcpy(pos, dmc_animation_positions(anim), (size_t)V * F * 3 * sizeof *pos);
    for (l = 0; l < L; l++)
        level(&V, F, &tri, &T, &pos);
    if (dmc_animation_create(V, F, NULL, &out, &err) != DMC_OK ||
        dmc_animation_set_triangles(out, tri, T, &err) != DMC_OK ||
        dmc_animation_set_timing(out, dmc_animation_timing(anim), &err) != DMC_OK) {
        fprintf(stderr, "subdivide: %s\n", err.message);
        return 1;
    }
    memcpy(dmc_animation_positions(out), pos, (size_t)V * F * 3 * sizeof *pos);
    free(pos);
    free(tri);
    if (dmc_write_animation(argv[4], DMC_FORMAT_PC2, out, &err) != DMC_OK ||
        dmc_write_animation(argv[5], DMC_FORMAT_OBJ, out, &err) != DMC_OK) {
        fprintf(stderr, "subdivide: %s\n", err.message);
        return 1;
    }
    printf("%s: %u vertices, %u triangles, %u frames\n", argv[4], V, T, F);
    dmc_animation_destroy(out);
    dmc_animation_destroy(mesh);
    dmc_animation_destroy(anim);
    return 0;
}
