/*
 * dmcmetric - STED, KG and vertex errors between two animations.
 */
#include "cliutil.h"
#include "dmc_metric.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void usage(FILE *to)
{
    fputs("usage: dmcmetric ORIGINAL DISTORTED [--mesh M.obj] [--json]\n"
          "                 [--width N] [--dt X] [--window N] [--c X] [--threads N]\n"
          "\n"
          "Compares two animations of the same vertices and frames and prints\n"
          "STED (with its spatial and temporal parts), KG, and the largest and\n"
          "RMS vertex error relative to the diameter D of the original's frame 0.\n"
          "Inputs: .pc2, .mdd, .obj, a directory of OBJs or a pattern frame_%04d.obj.\n"
          "\n"
          "  --mesh M.obj   connectivity for point caches (else taken from an OBJ input)\n"
          "  --json         one JSON object on stdout, for scripts\n"
          "  --width N      STED neighbourhood width (default 1)\n"
          "  --dt X         STED temporal step (default 0.0003)\n"
          "  --window N     STED temporal window half-width (default 5)\n"
          "  --c X          STED temporal weight (default 9.144e-05)\n"
          "  --threads N    worker threads (default 2); results do not depend on it\n"
          "  -h, --help     this help; --version: the version\n"
          "\n"
          "Exit codes: 0 ok, 1 bad data (unreadable or mismatched inputs), 2 bad usage.\n",
          to);
}

static int bad_usage(const char *what, const char *arg)
{
    return cli_usage_error("dmcmetric", "%s%s%s", what, arg ? ": " : "", arg ? arg : "");
}

static int compare_doubles(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The median relative change of the triangles' edge lengths from the
 * original's frame 0 to the distorted's: near 0 for any faithful decode,
 * near or above 1 when the two sides list their vertices in different
 * orders (a file decoded without the input's order, say). -1 without
 * memory or edges. */
static double median_edge_change(const dmc_animation *orig, const dmc_animation *dist, const uint32_t *tris,
                                 uint32_t T)
{
    const float *a = dmc_animation_positions_const(orig), *b = dmc_animation_positions_const(dist);
    double *change = malloc((size_t)3 * T * sizeof *change), median;
    size_t n = 0, t;
    if (!change)
        return -1;
    for (t = 0; t < (size_t)T * 3; t++) {
        uint32_t u = tris[t], v = tris[t - t % 3 + (t % 3 + 1) % 3];
        double la = 0, lb = 0;
        int k;
        for (k = 0; k < 3; k++) {
            double da = (double)a[3 * (size_t)u + k] - a[3 * (size_t)v + k];
            double db = (double)b[3 * (size_t)u + k] - b[3 * (size_t)v + k];
            la += da * da;
            lb += db * db;
        }
        if (la > 0)
            change[n++] = fabs(sqrt(lb) - sqrt(la)) / sqrt(la);
    }
    if (n == 0) {
        free(change);
        return -1;
    }
    qsort(change, n, sizeof *change, compare_doubles);
    median = change[n / 2];
    free(change);
    return median;
}

int main(int argc, char **argv)
{
    const char *inputs[2] = {NULL, NULL}, *mesh_path = NULL;
    int json = 0, n_inputs = 0, i, rc = EXIT_BAD_DATA;
    dmc_sted_params params;
    dmc_animation *orig = NULL, *dist = NULL;
    const dmc_animation *topo;
    dmc_metric *metric = NULL;
    dmc_metric_result r;
    dmc_error err = {0};

    dmc_sted_params_default(&params);
    params.threads = 2;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return EXIT_OK;
        } else if (!strcmp(a, "--version")) {
            return cli_version("dmcmetric");
        } else if (!strcmp(a, "--json")) {
            json = 1;
        } else if (!strcmp(a, "--mesh")) {
            if (!v)
                return bad_usage("--mesh needs a file", NULL);
            mesh_path = v;
            i++;
        } else if (!strcmp(a, "--width")) {
            if (!cli_parse_u32(v, 1, 64, &params.width))
                return bad_usage("--width needs an integer 1..64", v);
            i++;
        } else if (!strcmp(a, "--window")) {
            if (!cli_parse_u32(v, 1, 4096, &params.window))
                return bad_usage("--window needs an integer 1..4096", v);
            i++;
        } else if (!strcmp(a, "--threads")) {
            if (!cli_parse_u32(v, 1, 64, &params.threads))
                return bad_usage("--threads needs an integer 1..64", v);
            i++;
        } else if (!strcmp(a, "--dt")) {
            if (!cli_parse_double(v, &params.dt) || !(params.dt > 0))
                return bad_usage("--dt needs a number > 0", v);
            i++;
        } else if (!strcmp(a, "--c")) {
            if (!cli_parse_double(v, &params.c) || params.c < 0)
                return bad_usage("--c needs a number >= 0", v);
            i++;
        } else if (a[0] == '-' && a[1]) {
            return bad_usage("unknown option", a);
        } else if (n_inputs < 2) {
            inputs[n_inputs++] = a;
        } else {
            return bad_usage("more than two inputs", a);
        }
    }
    if (n_inputs != 2)
        return bad_usage("need ORIGINAL and DISTORTED", NULL);

    if (cli_load("dmcmetric", inputs[0], mesh_path, &orig) != DMC_OK ||
        cli_load("dmcmetric", inputs[1], NULL, &dist) != DMC_OK)
        goto done;
    if (dmc_animation_vertex_count(orig) != dmc_animation_vertex_count(dist) ||
        dmc_animation_frame_count(orig) != dmc_animation_frame_count(dist)) {
        fprintf(stderr, "dmcmetric: %s has %u vertices x %u frames but %s has %u x %u\n", inputs[0],
                dmc_animation_vertex_count(orig), dmc_animation_frame_count(orig), inputs[1],
                dmc_animation_vertex_count(dist), dmc_animation_frame_count(dist));
        goto done;
    }
    topo = dmc_animation_triangle_count(orig) ? orig : dist;
    if (!dmc_animation_triangle_count(topo)) {
        fprintf(stderr, "dmcmetric: neither input has triangles; give the connectivity with --mesh M.obj\n");
        rc = EXIT_USAGE;
        goto done;
    }
    if (dmc_metric_create(&params, dmc_animation_vertex_count(orig), dmc_animation_frame_count(orig),
                          dmc_animation_positions_const(orig), DMC_FLOAT32,
                          dmc_animation_triangles(topo), dmc_animation_triangle_count(topo), NULL,
                          &metric, &err) != DMC_OK ||
        dmc_metric_evaluate(metric, dmc_animation_positions_const(dist), DMC_FLOAT32, &r, &err) != DMC_OK) {
        fprintf(stderr, "dmcmetric: %s\n", err.message);
        goto done;
    }
    {
        /* STED of inputs whose vertices do not correspond is a number,
         * not a measurement: say so (exit status unchanged) */
        double change = median_edge_change(orig, dist, dmc_animation_triangles(topo), dmc_animation_triangle_count(topo));
        if (change > 0.5)
            fprintf(stderr,
                    "dmcmetric: warning: the vertices of %s do not seem to correspond to those of %s (frame 0's "
                    "edges change by %.0f%% in the median); was it decoded from a file without the input's vertex "
                    "order (dmcenc --keep-order)?\n",
                    inputs[1], inputs[0], 100 * change);
    }
    if (json) {
        printf("{\"sted\": %.17g, \"sted_spat\": %.17g, \"sted_temp\": %.17g, \"kg\": %.17g, "
               "\"max_error\": %.17g, \"rms_error\": %.17g, \"diameter\": %.17g, "
               "\"vertices\": %u, \"frames\": %u}\n",
               r.sted, r.sted_spat, r.sted_temp, r.kg, r.max_error, r.rms_error, r.diameter,
               dmc_animation_vertex_count(orig), dmc_animation_frame_count(orig));
    } else {
        printf("STED        %.12g\n", r.sted);
        printf("STED_spat   %.12g\n", r.sted_spat);
        printf("STED_temp   %.12g\n", r.sted_temp);
        printf("KG          %.12g\n", r.kg);
        printf("max_error   %.12g   (of the diameter D)\n", r.max_error);
        printf("rms_error   %.12g   (of the diameter D)\n", r.rms_error);
        printf("D           %.12g\n", r.diameter);
        printf("vertices %u, frames %u\n", dmc_animation_vertex_count(orig),
               dmc_animation_frame_count(orig));
    }
    rc = EXIT_OK;
done:
    dmc_metric_destroy(metric);
    dmc_animation_destroy(orig);
    dmc_animation_destroy(dist);
    return rc;
}
