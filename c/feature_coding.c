/*
 * feature_coding.c - see feature_coding.h. The values are coded basis
 * vector by basis vector: column j of the V vertex rows, then every anchor
 * row's values, column by column.
 *
 * A vertex row's value is coded as its difference from a prediction: a
 * weight (0 to 7/8, chosen by the encoder per column and sent in 3 bits)
 * times the mean of its mesh neighbours' values decoded before it in the
 * same column. Laplacian coordinates of a smooth field follow its
 * curvature, which varies slowly over the surface; the noise-like columns
 * of the later basis vectors, and Coddyc's residuals, mostly take weight 0.
 *
 * The difference has one of VERTEX_CONTEXTS models of its column, chosen
 * by how large the values around it already are: the mean magnitude of
 * those neighbours' values (the size of the Laplacian coordinates and of
 * the Coddyc residuals follows the local detail of the surface) plus the
 * vertex's activity, a decaying mean of its own magnitudes in the columns
 * before (a vertex that needed large values in the basis vectors so far
 * tends to need them in the next). Anchor rows, raw features far apart on
 * the mesh, keep four shared models chosen by the previous anchor's value
 * and the previous column.
 */
#include "feature_coding.h"
#include "basis.h"

#include <string.h>

#define VERTEX_CONTEXTS 9
#define ANCHOR_CONTEXTS 4
#define MAGNITUDE_CAP 1024u
#define PREDICTION_WEIGHTS 8 /* weights 0, 1/8, ..., 7/8: 3 bits per column */

static uint32_t capped_magnitude(int32_t v, uint32_t cap)
{
    uint32_t m = v < 0 ? (uint32_t)0 - (uint32_t)v : (uint32_t)v;
    return m > cap ? cap : m;
}

/* What a vertex row's neighbours decoded before it in its column say
 * (FORMAT.md, "Features"): the sum of their capped magnitudes (for the
 * context), the sum of their values (for the prediction) and their count.
 * 64-bit sums: a hostile mesh may give a vertex millions of neighbours. */
typedef struct neighbour_sums {
    uint64_t magnitude;
    int64_t value;
    uint32_t count;
} neighbour_sums;

static void gather(const int32_t *q, uint32_t B, const dmc_neighbours *nb, uint32_t i, uint32_t j,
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
static unsigned vertex_context(const neighbour_sums *s, uint32_t activity)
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
static void update_activity(uint32_t *activity, const int32_t *q, uint32_t V, uint32_t B, uint32_t j)
{
    uint32_t i;
    for (i = 0; i < V; i++)
        activity[i] = (4 * activity[i] + 16 * capped_magnitude(q[(size_t)i * B + j], MAGNITUDE_CAP) + 2) / 5;
}

static int64_t floor_div(int64_t n, int64_t d)
{
    return n >= 0 ? n / d : -((-n + d - 1) / d);
}

/* The prediction of a vertex row's value from its neighbours decoded
 * before it: weight/8 of their mean, rounded once, exact in integers.
 * Laplacian coordinates of a smooth field follow its curvature, which
 * varies slowly over the surface; noise-like columns take weight 0. */
static int64_t vertex_prediction(const neighbour_sums *s, unsigned weight)
{
    /* round(weight/8 x value/count), half up: V <= 2^26 bounds the count,
     * so |value| < 2^56 and nothing overflows */
    if (!s->count || !weight)
        return 0;
    return floor_div(2 * (int64_t)weight * s->value + 8 * (int64_t)s->count, 16 * (int64_t)s->count);
}

/* 8 log2(1 + m), piecewise linear between powers of two (integers only):
 * close to the residual's code length. */
static unsigned code_length(uint64_t m)
{
    uint64_t x = m + 1;
    unsigned n = 0;
    while ((x >> n) > 1)
        n++;
    return 8 * n + (unsigned)((n >= 3 ? x >> (n - 3) : x << (3 - n)) & 7u);
}

/* The encoder's choice of column j's prediction weight: the one whose
 * residuals have the smallest sum of code lengths, among those whose
 * residuals all stay codable. */
unsigned dmc_features_weight(const int32_t *q, uint32_t B, const dmc_neighbours *nb, uint32_t V, uint32_t j)
{
    uint64_t cost[PREDICTION_WEIGHTS] = {0};
    int usable[PREDICTION_WEIGHTS];
    unsigned w, best = 0;
    uint32_t i;
    for (w = 0; w < PREDICTION_WEIGHTS; w++)
        usable[w] = 1;
    for (i = 0; i < V; i++) {
        neighbour_sums s;
        int64_t x = q[(size_t)i * B + j];
        gather(q, B, nb, i, j, &s);
        for (w = 0; w < PREDICTION_WEIGHTS; w++) {
            int64_t r = x - vertex_prediction(&s, w);
            if (r > (int64_t)DMC_RC_MAX_MAGNITUDE || r < -(int64_t)DMC_RC_MAX_MAGNITUDE)
                usable[w] = 0;
            cost[w] += code_length(r < 0 ? (uint64_t)-r : (uint64_t)r);
        }
    }
    for (w = 1; w < PREDICTION_WEIGHTS; w++)
        if (usable[w] && cost[w] < cost[best])
            best = w;
    return best;
}

int64_t dmc_features_prediction(const int32_t *q, uint32_t B, const dmc_neighbours *nb, uint32_t i, uint32_t j,
                                unsigned weight)
{
    neighbour_sums s;
    gather(q, B, nb, i, j, &s);
    return vertex_prediction(&s, weight);
}

/* Context of anchor row i (>= V), column j. */
static unsigned anchor_context(const int32_t *q, uint32_t B, uint32_t V, uint32_t i, uint32_t j)
{
    uint32_t s = 0;
    if (i > V)
        s += capped_magnitude(q[(size_t)(i - 1) * B + j], 4);
    if (j > 0)
        s += capped_magnitude(q[(size_t)i * B + j - 1], 4);
    return s == 0 ? 0 : s <= 1 ? 1 : s <= 3 ? 2 : 3;
}

static void init_models(dmc_int_model *m, unsigned count)
{
    unsigned k;
    for (k = 0; k < count; k++)
        dmc_int_model_init(&m[k]);
}

dmc_status dmc_features_encode(const dmc_alloc *alloc, dmc_rc_encoder *rc, const int32_t *q,
                               uint32_t V, uint32_t N, uint32_t B, const dmc_neighbours *nb)
{
    dmc_int_model m[VERTEX_CONTEXTS], anchors[ANCHOR_CONTEXTS];
    uint32_t i, j, *activity = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *activity);
    if (!activity) {
        rc->out->failed = 1;
        return DMC_ERROR_OUT_OF_MEMORY;
    }
    memset(activity, 0, ((size_t)V + 1) * sizeof *activity);
    init_models(anchors, ANCHOR_CONTEXTS);
    for (j = 0; j < B; j++) {
        unsigned weight = dmc_features_weight(q, B, nb, V, j);
        init_models(m, VERTEX_CONTEXTS);
        dmc_rc_encode_direct(rc, weight, 3);
        for (i = 0; i < V; i++) {
            neighbour_sums s;
            gather(q, B, nb, i, j, &s);
            dmc_rc_encode_int(rc, &m[vertex_context(&s, activity[i])],
                              (int32_t)(q[(size_t)i * B + j] - vertex_prediction(&s, weight)));
        }
        update_activity(activity, q, V, B, j);
    }
    dmc_free(alloc, activity);
    for (j = 0; j < B; j++)
        for (i = V; i < V + N; i++)
            dmc_rc_encode_int(rc, &anchors[anchor_context(q, B, V, i, j)], q[(size_t)i * B + j]);
    return DMC_OK;
}

void dmc_features_decode(const dmc_alloc *alloc, dmc_rc_decoder *rc, int32_t *q, uint32_t V,
                         uint32_t N, uint32_t B, const dmc_neighbours *nb)
{
    dmc_int_model m[VERTEX_CONTEXTS], anchors[ANCHOR_CONTEXTS];
    uint32_t i, j, *activity = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *activity);
    if (!activity) {
        rc->error = 2;
        return;
    }
    memset(activity, 0, ((size_t)V + 1) * sizeof *activity);
    init_models(anchors, ANCHOR_CONTEXTS);
    for (j = 0; j < B && !rc->error; j++) {
        unsigned weight = dmc_rc_decode_direct(rc, 3);
        init_models(m, VERTEX_CONTEXTS);
        for (i = 0; i < V && !rc->error; i++) {
            neighbour_sums s;
            int64_t x;
            gather(q, B, nb, i, j, &s);
            x = dmc_rc_decode_int(rc, &m[vertex_context(&s, activity[i])]) + vertex_prediction(&s, weight);
            if (x > (int64_t)DMC_RC_MAX_MAGNITUDE || x < -(int64_t)DMC_RC_MAX_MAGNITUDE)
                rc->error = 1; /* the encoder never writes such a value */
            q[(size_t)i * B + j] = (int32_t)x;
        }
        update_activity(activity, q, V, B, j);
    }
    dmc_free(alloc, activity);
    for (j = 0; j < B && !rc->error; j++)
        for (i = V; i < V + N; i++)
            q[(size_t)i * B + j] = dmc_rc_decode_int(rc, &anchors[anchor_context(q, B, V, i, j)]);
}

void dmc_step_exponents_encode(dmc_rc_encoder *rc, const int32_t *e, uint32_t V)
{
    dmc_int_model m;
    int32_t prev = 0;
    uint32_t v;
    dmc_int_model_init(&m);
    for (v = 0; v < V; v++) {
        dmc_rc_encode_int(rc, &m, e[v] - prev);
        prev = e[v];
    }
}

void dmc_step_exponents_decode(dmc_rc_decoder *rc, int32_t *e, uint32_t V)
{
    dmc_int_model m;
    int32_t prev = 0;
    uint32_t v;
    dmc_int_model_init(&m);
    for (v = 0; v < V && !rc->error; v++) {
        if (!dmc_step_exponent_next(prev, dmc_rc_decode_int(rc, &m), &prev)) {
            rc->error = 1;
            return;
        }
        e[v] = prev;
    }
}
