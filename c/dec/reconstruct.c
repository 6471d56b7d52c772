/*
 * reconstruct.c - see reconstruct.h.
 */
#include "reconstruct.h"
#include "feature_coding.h"

/* Vertices per block of the frame sum: the running sums stay in cache. */
#define BLOCK 256

void dmc_coddyc_features(const uint32_t *predictors, const int32_t *q, const double *steps, uint32_t V,
                         uint32_t B, double *rec, float *features)
{
    uint32_t v, j;
    for (v = 0; v < V; v++) {
        const uint32_t *p = predictors + 3 * (size_t)v;
        for (j = 0; j < B; j++) {
            /* the parallelogram's vertices are older than v (numbered first) */
            double x = dmc_parallelogram_prediction(rec, p, v, j, B) + q[(size_t)v * B + j] * steps[v];
            rec[(size_t)v * B + j] = x;
            features[(size_t)j * V + v] = (float)x;
        }
    }
}

void dmc_segment_frame(const float *mean, const float *basis, const float *features, uint32_t V, uint32_t F,
                       uint32_t B, uint32_t stride, uint32_t t, const uint32_t *map, float *out)
{
    uint32_t v0, a, j;
    for (v0 = 0; v0 < V; v0 += BLOCK) {
        float acc[3][BLOCK];
        uint32_t n = V - v0 < BLOCK ? V - v0 : BLOCK, k;
        for (a = 0; a < 3; a++) {
            const float *row = basis + ((size_t)a * F + t) * stride;
            float m = mean[(size_t)a * F + t];
            for (k = 0; k < n; k++)
                acc[a][k] = m;
            /* four basis vectors per pass: the same additions in the same
             * order, with a quarter of the running sums' loads and stores */
            for (j = 0; j + 4 <= B; j += 4) {
                const float *f0 = features + (size_t)j * V + v0, *f1 = f0 + V, *f2 = f1 + V, *f3 = f2 + V;
                float w0 = row[j], w1 = row[j + 1], w2 = row[j + 2], w3 = row[j + 3];
                for (k = 0; k < n; k++) {
                    float p = acc[a][k];
                    p = p + f0[k] * w0;
                    p = p + f1[k] * w1;
                    p = p + f2[k] * w2;
                    p = p + f3[k] * w3;
                    acc[a][k] = p;
                }
            }
            for (; j < B; j++) {
                const float *fj = features + (size_t)j * V + v0;
                float w = row[j];
                for (k = 0; k < n; k++)
                    acc[a][k] += fj[k] * w;
            }
        }
        for (k = 0; k < n; k++) {
            uint32_t dst = map ? map[v0 + k] : v0 + k;
            out[3 * (size_t)dst] = acc[0][k];
            out[3 * (size_t)dst + 1] = acc[1][k];
            out[3 * (size_t)dst + 2] = acc[2][k];
        }
    }
}
