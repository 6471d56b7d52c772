/*
 * distort - makes distorted copies of an animation for tests and demos.
 *
 *   distort IN OUT --sine A [--frames N]   the deterministic distortion of
 *       docs/METRICS.md's check values: X + A*D*(sin(1.7v+0.3f),
 *       cos(2.3v+0.1f), sin(0.7v-0.2f)), D the diameter of frame 0
 *   distort IN OUT --quantise BITS [--frames N]  positions rounded to a
 *       uniform grid of 2^BITS steps over the bounding box of all frames
 *   distort IN OUT --copy [--frames N]     an unchanged copy (of the first
 *       N frames)
 *
 * The output format follows OUT's extension. Exit 0 ok, 1 bad data, 2 usage.
 */
#include "dmc.h"
#include "dmc_io.h"
#include "diameter.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int usage(void)
{
    fputs("usage: distort IN OUT (--sine A | --quantise BITS | --copy) [--frames N]\n", stderr);
    return 2;
}

static double frame0_diameter(const dmc_animation *a)
{
    uint32_t V = dmc_animation_vertex_count(a), i;
    const float *p = dmc_animation_positions_const(a);
    double *pts = malloc((size_t)V * 3 * sizeof *pts), d = 0.0;
    if (!pts)
        return 0.0;
    for (i = 0; i < 3 * V; i++)
        pts[i] = p[i];
    dmc_point_diameter(pts, V, NULL, &d, NULL);
    free(pts);
    return d;
}

int main(int argc, char **argv)
{
    dmc_animation *in = NULL, *out = NULL;
    dmc_error err = {0};
    double amp = 0.0;
    int bits = 0, copy = 0, i;
    long frames = -1;
    uint32_t V, F, f, v;

    if (argc < 5)
        return usage();
    for (i = 3; i < argc; i++) {
        if (!strcmp(argv[i], "--sine") && i + 1 < argc)
            amp = atof(argv[++i]);
        else if (!strcmp(argv[i], "--quantise") && i + 1 < argc)
            bits = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--copy"))
            copy = 1;
        else if (!strcmp(argv[i], "--frames") && i + 1 < argc)
            frames = atol(argv[++i]);
        else
            return usage();
    }
    if ((amp != 0.0) + (bits != 0) + copy != 1 || bits < 0 || bits > 24)
        return usage();
    if (dmc_read_animation(argv[1], DMC_FORMAT_UNKNOWN, NULL, &in, &err) != DMC_OK) {
        fprintf(stderr, "distort: %s\n", err.message);
        return 1;
    }
    V = dmc_animation_vertex_count(in);
    F = dmc_animation_frame_count(in);
    if (frames > 0 && (uint32_t)frames < F)
        F = (uint32_t)frames;
    if (dmc_animation_create(V, F, NULL, &out, &err) != DMC_OK ||
        dmc_animation_set_triangles(out, dmc_animation_triangles(in), dmc_animation_triangle_count(in),
                                    &err) != DMC_OK ||
        dmc_animation_set_timing(out, dmc_animation_timing(in), &err) != DMC_OK) {
        fprintf(stderr, "distort: %s\n", err.message);
        return 1;
    }
    {
        const float *x = dmc_animation_positions_const(in);
        float *y = dmc_animation_positions(out);
        size_t n = (size_t)V * F * 3, k;
        if (copy) {
            memcpy(y, x, n * sizeof *y);
        } else if (amp != 0.0) {
            double ad = amp * frame0_diameter(in);
            for (f = 0; f < F; f++)
                for (v = 0; v < V; v++) {
                    size_t b = ((size_t)f * V + v) * 3;
                    y[b] = (float)(x[b] + ad * sin(1.7 * v + 0.3 * f));
                    y[b + 1] = (float)(x[b + 1] + ad * cos(2.3 * v + 0.1 * f));
                    y[b + 2] = (float)(x[b + 2] + ad * sin(0.7 * v - 0.2 * f));
                }
        } else {
            double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
            double steps = ldexp(1.0, bits) - 1.0;
            for (k = 0; k < n; k++) {
                if (x[k] < lo[k % 3]) lo[k % 3] = x[k];
                if (x[k] > hi[k % 3]) hi[k % 3] = x[k];
            }
            for (k = 0; k < n; k++) {
                double range = hi[k % 3] - lo[k % 3];
                double q = range > 0 ? floor((x[k] - lo[k % 3]) / range * steps + 0.5) : 0.0;
                y[k] = (float)(lo[k % 3] + (range > 0 ? q / steps * range : 0.0));
            }
        }
    }
    if (dmc_write_animation(argv[2], DMC_FORMAT_UNKNOWN, out, &err) != DMC_OK) {
        fprintf(stderr, "distort: %s\n", err.message);
        return 1;
    }
    dmc_animation_destroy(in);
    dmc_animation_destroy(out);
    return 0;
}
