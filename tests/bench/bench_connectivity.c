/*
 * bench_connectivity - bits per vertex, encode and decode time of the
 * connectivity coder on the shared meshes, and what --keep-order costs.
 *
 *   bench_connectivity [SHARED_DATA_DIR]    (default ../shared/data)
 */
#define _POSIX_C_SOURCE 200809L
#include "connectivity.h"
#include "dmc_io.h"

#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : "../shared/data";
    const char *names[] = {"chickenCrossing", "pcow", "pdance", "horse-gallop"};
    size_t k;
    printf("| mesh | V | T | bytes | bits/vertex | encode ms | decode ms | --keep-order bytes (bits/vertex) |\n");
    printf("|---|---|---|---|---|---|---|---|\n");
    for (k = 0; k < 4; k++) {
        char path[1024];
        dmc_animation *a = NULL;
        dmc_error err = {0};
        dmc_alloc alloc;
        uint32_t V, T, *order, *tris;
        double best_enc = 1e9, best_dec = 1e9;
        size_t bytes = 0;
        int rep;
        uint8_t *file = NULL;
        size_t file_size = 0;
        dmc_encoder_params p;
        dmc_encode_stats s;
        snprintf(path, sizeof path, "%s/seq/%s.obj", dir, names[k]);
        if (dmc_read_animation(path, DMC_FORMAT_OBJ, NULL, &a, &err) != DMC_OK) {
            fprintf(stderr, "bench_connectivity: %s\n", err.message);
            return 1;
        }
        dmc_alloc_init(&alloc, NULL);
        V = dmc_animation_vertex_count(a);
        T = dmc_animation_triangle_count(a);
        order = malloc(V * sizeof *order);
        for (rep = 0; rep < 5; rep++) {
            dmc_buf buf;
            double t0, t1, t2;
            dmc_buf_init(&buf, &alloc);
            t0 = now();
            dmc_connectivity_encode(&alloc, V, dmc_animation_triangles(a), T, &buf, order, NULL, &err);
            t1 = now();
            if (dmc_connectivity_decode(&alloc, buf.data, buf.size, V, T, &tris, NULL, &err) != DMC_OK) {
                fprintf(stderr, "bench_connectivity: %s\n", err.message);
                return 1;
            }
            t2 = now();
            dmc_free(&alloc, tris);
            if (t1 - t0 < best_enc) best_enc = t1 - t0;
            if (t2 - t1 < best_dec) best_dec = t2 - t1;
            bytes = buf.size;
            dmc_buf_free(&buf);
        }
        /* the PERM chunk's size, from a one-frame encode with keep_order */
        dmc_encoder_params_default(&p);
        p.keep_order = 1;
        p.basis_count = 0;
        dmc_encode(a, &p, NULL, &file, &file_size, &s, &err);
        printf("| %s | %u | %u | %zu | %.2f | %.2f | %.2f | %llu (%.2f) |\n", names[k], V, T, bytes, bytes * 8.0 / V,
               best_enc * 1e3, best_dec * 1e3, (unsigned long long)s.permutation_bytes, s.permutation_bytes * 8.0 / V);
        dmc_buffer_free(NULL, file);
        free(order);
        dmc_animation_destroy(a);
    }
    return 0;
}
