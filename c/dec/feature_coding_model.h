/*
 * feature_coding_model.h - what the feature coder's two directions share
 * (c/dec/feature_coding.c decodes, c/enc/feature_coding_enc.c encodes): the
 * neighbour sums, the contexts and the prediction. Private to those files.
 */
#ifndef DMC_FEATURE_CODING_MODEL_H
#define DMC_FEATURE_CODING_MODEL_H

#include "feature_coding.h"
#include "basis.h"

#include <string.h>

#define VERTEX_CONTEXTS 9
#define ANCHOR_CONTEXTS DMC_ANCHOR_CONTEXTS
#define MAGNITUDE_CAP 1024u
#define PREDICTION_WEIGHTS 8 /* weights 0, 1/8, ..., 7/8: 3 bits per column */

/* What a vertex row's neighbours decoded before it in its column say
 * (FORMAT.md, "Features"): the sum of their capped magnitudes (for the
 * context), the sum of their values (for the prediction) and their count.
 * 64-bit sums: a hostile mesh may give a vertex millions of neighbours. */
typedef struct neighbour_sums {
    uint64_t magnitude;
    int64_t value;
    uint32_t count;
} neighbour_sums;

static inline uint32_t capped_magnitude(int32_t v, uint32_t cap)
{
    uint32_t m = v < 0 ? (uint32_t)0 - (uint32_t)v : (uint32_t)v;
    return m > cap ? cap : m;
}

static inline void gather(const int32_t *q, uint32_t B, const dmc_neighbours *nb, uint32_t i, uint32_t j,
                   neighbour_sums *s)
{
    uint32_t k;
    s->magnitude = 0;
    s->value = 0;
    s->count = 0;
    for (k = nb->offsets[i]; k < nb->offsets[i + 1]; k++)
        if (nb->neighbours[k] < i) {
            int32_t x = q[(size_t)nb->neighbours[k] * B + j];
            s->magnitude += capped_magnitude(x, MAGNITUDE_CAP);
            s->value += x;
            s->count++;
        }
}

/* Context of vertex row i: t = 12 x the neighbours' mean magnitude + the
 * vertex's activity (16 x a decaying mean of its magnitudes in the columns
 * before), in integers, against thresholds doubling from 10. */
static inline unsigned vertex_context(const neighbour_sums *s, uint32_t activity)
{
    static const uint32_t threshold[VERTEX_CONTEXTS - 1] = {10, 20, 40, 80, 160, 320, 640, 1280};
    uint64_t t = s->count ? (12 * s->magnitude) / s->count + activity : (20 * (uint64_t)activity) / 16;
    unsigned c = 0;
    while (c < VERTEX_CONTEXTS - 1 && t >= threshold[c])
        c++;
    return c;
}

/* A vertex's activity after column j: 16 x its magnitudes, each column
 * weighing 1/5 and the columns before it 4/5 of their weight (a vertex
 * that needed large values in the basis vectors so far tends to need
 * them in the next). At most 16 x 1024. */
static inline void update_activity(uint32_t *activity, const int32_t *q, uint32_t V, uint32_t B, uint32_t j)
{
    uint32_t i;
    for (i = 0; i < V; i++)
        activity[i] = (4 * activity[i] + 16 * capped_magnitude(q[(size_t)i * B + j], MAGNITUDE_CAP) + 2) / 5;
}

static inline int64_t floor_div(int64_t n, int64_t d)
{
    return n >= 0 ? n / d : -((-n + d - 1) / d);
}

/* The prediction of a vertex row's value from its neighbours decoded
 * before it: weight/8 of their mean, rounded once, exact in integers.
 * Laplacian coordinates of a smooth field follow its curvature, which
 * varies slowly over the surface; noise-like columns take weight 0. */
static inline int64_t vertex_prediction(const neighbour_sums *s, unsigned weight)
{
    /* round(weight/8 x value/count), half up: V <= 2^26 bounds the count,
     * so |value| < 2^56 and nothing overflows */
    if (!s->count || !weight)
        return 0;
    return floor_div(2 * (int64_t)weight * s->value + 8 * (int64_t)s->count, 16 * (int64_t)s->count);
}

/* Context of anchor row i (>= V) from the anchor row before it in its
 * column (`above`, absent for the first) and its own value in the column
 * before (`left`, absent for column 0). */
static inline unsigned anchor_context(int has_above, int32_t above, int has_left, int32_t left)
{
    uint32_t s = 0;
    if (has_above)
        s += capped_magnitude(above, 4);
    if (has_left)
        s += capped_magnitude(left, 4);
    return s == 0 ? 0 : s <= 1 ? 1 : s <= 3 ? 2 : 3;
}

/* The context of anchor row V + r of the coder's column, whose rows
 * before r are in q (stride, column j); updates nothing. */
static inline unsigned coder_anchor_context(const dmc_feature_coder *c, const int32_t *q, uint32_t stride,
                                            uint32_t j, uint32_t r)
{
    uint32_t V = c->vertex_count;
    return anchor_context(r > 0, r > 0 ? q[(size_t)(V + r - 1) * stride + j] : 0, c->column > 0,
                          c->column > 0 ? c->last_anchors[r] : 0);
}

/* After a column: the activities and the anchor rows' values move on. */
static inline void coder_next_column(dmc_feature_coder *c, const int32_t *q, uint32_t stride, uint32_t j)
{
    uint32_t r, V = c->vertex_count;
    update_activity(c->activity, q, V, stride, j);
    for (r = 0; r < c->anchor_count; r++)
        c->last_anchors[r] = q[(size_t)(V + r) * stride + j];
    c->column++;
}

static inline void init_models(dmc_int_model *m, unsigned count)
{
    unsigned k;
    for (k = 0; k < count; k++)
        dmc_int_model_init(&m[k]);
}
#endif
