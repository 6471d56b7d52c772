/*
 * bench_metric - speed of the metric (STED + KG on pdance against a distorted
 * copy) and of the exact diameter on large point sets. Run by `make bench`.
 *
 *   bench_metric [SHARED_DATA_DIR]    (default ../shared/data)
 */
#define _POSIX_C_SOURCE 200809L
#include "dmc.h"
#include "subdivision.h"
#include "dmc_io.h"
#include "dmc_metric.h"
#include "diameter.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static dmc_animation *load(const char *dir, const char *name)
{
    char pc2[1024], obj[1024];
    dmc_animation *a = NULL, *m = NULL;
    dmc_error err = {0};
    snprintf(pc2, sizeof pc2, "%s/seq/%s.pc2", dir, name);
    snprintf(obj, sizeof obj, "%s/seq/%s.obj", dir, name);
    if (dmc_read_animation(pc2, DMC_FORMAT_UNKNOWN, NULL, &a, &err) ||
        dmc_read_animation(obj, DMC_FORMAT_UNKNOWN, NULL, &m, &err) ||
        dmc_animation_take_connectivity(a, m, &err)) {
        fprintf(stderr, "bench_metric: %s\n", err.message);
        exit(1);
    }
    dmc_animation_destroy(m);
    return a;
}

static void bench_sted(dmc_animation *a, const char *name)
{
    uint32_t V = dmc_animation_vertex_count(a), F = dmc_animation_frame_count(a), f, v, t;
    const float *x = dmc_animation_positions_const(a);
    float *y = malloc((size_t)V * F * 3 * sizeof *y);
    for (f = 0; f < F; f++)
        for (v = 0; v < V; v++) {
            size_t b = ((size_t)f * V + v) * 3;
            y[b] = x[b] + 1e-3f * (float)sin(1.7 * v + 0.3 * f);
            y[b + 1] = x[b + 1] + 1e-3f * (float)cos(2.3 * v + 0.1 * f);
            y[b + 2] = x[b + 2] + 1e-3f * (float)sin(0.7 * v - 0.2 * f);
        }
    for (t = 1; t <= 2; t++) {
        double best_create = 1e9, best_eval = 1e9;
        dmc_metric_result r;
        int rep;
        for (rep = 0; rep < 5; rep++) {
            dmc_sted_params p;
            dmc_metric *m = NULL;
            dmc_error err = {0};
            double t0, t1, t2;
            dmc_sted_params_default(&p);
            p.threads = t;
            t0 = now();
            if (dmc_metric_create(&p, V, F, x, DMC_FLOAT32, dmc_animation_triangles(a),
                                  dmc_animation_triangle_count(a), NULL, &m, &err) != DMC_OK) {
                fprintf(stderr, "bench_metric: %s\n", err.message);
                exit(1);
            }
            t1 = now();
            dmc_metric_evaluate(m, y, DMC_FLOAT32, &r, &err);
            t2 = now();
            if (t1 - t0 < best_create) best_create = t1 - t0;
            if (t2 - t1 < best_eval) best_eval = t2 - t1;
            dmc_metric_destroy(m);
        }
        printf("metric  %-16s %5u x %3u  threads %u: create %6.1f ms, evaluate %6.1f ms (STED %.6g, KG %.6g)\n",
               name, V, F, t, best_create * 1e3, best_eval * 1e3, r.sted, r.kg);
    }
    free(y);
}

/* Midpoint subdivision of frame 0: every triangle into four. */
static double *subdivide(const double *pts, uint32_t V, const uint32_t *tri, uint32_t T,
                         uint32_t *V_out, uint32_t **tri_out, uint32_t *T_out)
{
    uint64_t *edges;
    uint32_t E, i, k, *nt = subdivide_triangles(tri, T, V, &edges, &E);
    double *out = malloc(((size_t)V + E) * 3 * sizeof *out);
    memcpy(out, pts, (size_t)V * 3 * sizeof *out);
    for (i = 0; i < E; i++) {
        uint32_t a = (uint32_t)(edges[i] >> 32), b = (uint32_t)edges[i];
        for (k = 0; k < 3; k++)
            out[3 * ((size_t)V + i) + k] = 0.5 * (pts[3 * a + k] + pts[3 * b + k]);
    }
    free(edges);
    *V_out = V + E;
    *tri_out = nt;
    *T_out = 4 * T;
    return out;
}

static void time_diameter(const char *what, const double *pts, uint32_t n)
{
    double best = 1e9, d = 0;
    int rep;
    for (rep = 0; rep < 5; rep++) {
        double t0 = now();
        dmc_point_diameter(pts, n, NULL, &d, NULL);
        if (now() - t0 < best)
            best = now() - t0;
    }
    printf("diameter %-34s %7u points: %7.2f ms (D = %.9g)\n", what, n, best * 1e3, d);
}

static void bench_diameter(dmc_animation *a)
{
    uint32_t V = dmc_animation_vertex_count(a), T = dmc_animation_triangle_count(a), i, level;
    const uint32_t *tri = dmc_animation_triangles(a);
    uint32_t *cur_tri = malloc((size_t)T * 3 * sizeof *cur_tri);
    double *pts = malloc((size_t)V * 3 * sizeof *pts);
    for (i = 0; i < 3 * V; i++)
        pts[i] = dmc_animation_positions_const(a)[i];
    memcpy(cur_tri, tri, (size_t)T * 3 * sizeof *cur_tri);
    time_diameter("pdance frame 0", pts, V);
    for (level = 1; level <= 2; level++) {
        uint32_t nV, nT, *nt;
        double *np = subdivide(pts, V, cur_tri, T, &nV, &nt, &nT);
        char label[64];
        free(pts);
        free(cur_tri);
        pts = np;
        cur_tri = nt;
        V = nV;
        T = nT;
        snprintf(label, sizeof label, "pdance frame 0, subdivided x%u", level);
        time_diameter(label, pts, V);
    }
    free(pts);
    free(cur_tri);
    {
        /* worst case for pruning: every point on a sphere */
        uint32_t n = 100000;
        double *s = malloc((size_t)n * 3 * sizeof *s);
        uint64_t state = 88172645463325252ull;
        for (i = 0; i < n; i++) {
            double u, w, z, r;
            state ^= state << 13; state ^= state >> 7; state ^= state << 17;
            u = (double)(state >> 11) / 9007199254740992.0;
            state ^= state << 13; state ^= state >> 7; state ^= state << 17;
            w = (double)(state >> 11) / 9007199254740992.0;
            z = 2 * u - 1;
            r = sqrt(1 - z * z);
            s[3 * i] = r * cos(6.283185307179586 * w);
            s[3 * i + 1] = r * sin(6.283185307179586 * w);
            s[3 * i + 2] = z;
        }
        time_diameter("random points on a sphere", s, n);
        free(s);
    }
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : "../shared/data";
    const char *names[] = {"chickenCrossing", "pdance"};
    size_t k;
    for (k = 0; k < 2; k++) {
        dmc_animation *a = load(dir, names[k]);
        bench_sted(a, names[k]);
        if (k == 1)
            bench_diameter(a);
        dmc_animation_destroy(a);
    }
    return 0;
}
