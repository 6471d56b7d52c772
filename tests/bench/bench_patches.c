/*
 * bench_patches - the decoder's solver with and without patches (FORMAT.md
 * "Patches", c/dec/lap_factor.c) on pdance and its midpoint subdivisions:
 * the Tutte Laplacian with the encoder's default anchors (one per
 * component and V / 80 more, placed from seed 1), factored and solved for
 * 48 right-hand sides (the default basis), one thread. Prints nnz(L), the
 * factor's flops, and the factor and solve times, in total and per vertex,
 * for one solve and for patches of 4096, 16384 (dmcenc's default) and
 * 65536 vertices. The vertices are in the OBJ's order (a decoder's order
 * comes from CONN and gives other patches of the same sizes).
 *
 *   bench_patches [SHARED_DATA_DIR [MAX_LEVEL]]  (default ../shared/data 2)
 */
#define _POSIX_C_SOURCE 200809L
#include "dmc.h"
#include "dmc_io.h"
#include "anchors.h"
#include "laplacian.h"
#include "subdivision.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define COLUMNS 48

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void check(dmc_status st, const dmc_error *err)
{
    if (st != DMC_OK) {
        fprintf(stderr, "bench_patches: %s\n", err->message);
        exit(1);
    }
}

static void bench(uint32_t V, const uint32_t *tri, uint32_t T, uint32_t P, const uint32_t *anchors, uint32_t N)
{
    dmc_alloc al;
    dmc_error err = {0};
    dmc_laplacian lap;
    dmc_lap_factor *f = NULL;
    dmc_cholesky_info info;
    int32_t *q = malloc(((size_t)V + N) * COLUMNS * sizeof *q);
    double *steps = malloc(((size_t)V + N) * sizeof *steps), t0, t1, t2;
    float *x = malloc((size_t)V * COLUMNS * sizeof *x);
    uint64_t seed = 3;
    size_t i;
    if (!q || !steps || !x) {
        fprintf(stderr, "bench_patches: out of memory\n");
        exit(1);
    }
    dmc_alloc_init(&al, NULL);
    for (i = 0; i < ((size_t)V + N) * COLUMNS; i++)
        q[i] = (int32_t)(dmc_splitmix64(&seed) % 9) - 4;
    for (i = 0; i < (size_t)V + N; i++)
        steps[i] = 1e-3;
    check(dmc_laplacian_build(&al, V, tri, T, P < V ? P : 0, anchors, N, &lap, &err), &err);
    t0 = now();
    check(dmc_laplacian_factor(&al, &lap, DMC_FACTOR_NUMERIC, &f, &err), &err);
    t1 = now();
    check(dmc_laplacian_solve_columns(&al, &lap, f, q, COLUMNS, 0, COLUMNS, steps, x, &err), &err);
    t2 = now();
    dmc_lap_factor_info(f, &info);
    if (P < V)
        printf("| %u | %u |", V, P);
    else
        printf("| %u | none |", V);
    printf(" %u | %llu | %.1f | %.3g | %.0f / %.0f | %.2f / %.2f |\n", lap.patch_count, (unsigned long long)info.nnz_l, (double)info.nnz_l / V, (double)info.flops, (t1 - t0) * 1e3, (t2 - t1) * 1e3, (t1 - t0) * 1e6 / V, (t2 - t1) * 1e6 / V);
    dmc_lap_factor_destroy(f);
    dmc_laplacian_free(&al, &lap);
    free(q);
    free(steps);
    free(x);
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : "../shared/data";
    uint32_t max_level = argc > 2 ? (uint32_t)atoi(argv[2]) : 2, level, k;
    static const uint32_t sizes[4] = {UINT32_MAX, 4096, 16384, 65536};
    char path[4096];
    dmc_animation *a = NULL;
    dmc_error err = {0};
    uint32_t V, T, *tri;
    snprintf(path, sizeof path, "%s/seq/pdance.obj", dir);
    check(dmc_read_animation(path, DMC_FORMAT_OBJ, NULL, &a, &err), &err);
    V = dmc_animation_vertex_count(a);
    T = dmc_animation_triangle_count(a);
    tri = subdivision_alloc((size_t)T * 3 * sizeof *tri);
    memcpy(tri, dmc_animation_triangles(a), (size_t)T * 3 * sizeof *tri);
    dmc_animation_destroy(a);
    printf("| vertices | patch size | patches | nnz(L) | per vertex | flops | factor / solve ms | per vertex us |\n");
    printf("|---|---|---|---|---|---|---|---|\n");
    for (level = 0; level <= max_level; level++) {
        dmc_alloc al;
        dmc_laplacian mesh;
        uint32_t *anchors = NULL, N = 0;
        if (level) {
            uint64_t *edges;
            uint32_t E, *nt = subdivide_triangles(tri, T, V, &edges, &E);
            free(edges);
            free(tri);
            tri = nt;
            V += E;
            T *= 4;
        }
        dmc_alloc_init(&al, NULL);
        for (k = 0; k < 4; k++) {
            /* the anchors the encoder would place on this patching */
            check(dmc_laplacian_build(&al, V, tri, T, sizes[k] < V ? sizes[k] : 0, NULL, 0, &mesh, &err), &err);
            check(dmc_anchors_place(&al, &mesh, dmc_anchors_default_count(V, mesh.component_count), 1, &anchors, &N,
                                    &err), &err);
            dmc_laplacian_free(&al, &mesh);
            if (k == 0 || sizes[k] < V)
                bench(V, tri, T, sizes[k], anchors, N);
            dmc_free(&al, anchors);
        }
    }
    free(tri);
    return 0;
}
