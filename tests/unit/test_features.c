/*
 * test_features.c - the feature matrix coder (c/dec/feature_coding.c): exact
 * round trips, the per-column prediction weight the encoder chooses (a
 * smooth column takes one, a noise-like one none), extreme values the
 * prediction must not push out of range, and a hostile stream whose
 * prediction would leave the codable range.
 */
#include "testutil.h"

#include "feature_coding.h"
#include "laplacian.h" /* dmc_splitmix64 */

static dmc_alloc al; /* the library's default allocator, set up in main */

/* The 4-neighbour lists of an n x n grid (CSR, in row-major vertex order). */
typedef struct grid {
    uint32_t V, *offsets, *neighbours;
} grid;

static grid make_grid(uint32_t n)
{
    grid g;
    uint32_t x, y, k = 0;
    g.V = n * n;
    g.offsets = malloc(((size_t)g.V + 1) * sizeof *g.offsets);
    g.neighbours = malloc((size_t)g.V * 4 * sizeof *g.neighbours);
    assert_true(g.offsets && g.neighbours);
    for (y = 0; y < n; y++)
        for (x = 0; x < n; x++) {
            g.offsets[y * n + x] = k;
            if (y > 0) g.neighbours[k++] = (y - 1) * n + x;
            if (x > 0) g.neighbours[k++] = y * n + x - 1;
            if (x + 1 < n) g.neighbours[k++] = y * n + x + 1;
            if (y + 1 < n) g.neighbours[k++] = (y + 1) * n + x;
        }
    g.offsets[g.V] = k;
    return g;
}

static void free_grid(grid *g)
{
    free(g->offsets);
    free(g->neighbours);
}

/* Codes q (V x B, no anchors), decodes it and checks every value; returns
 * the prediction weight the stream gives column 0 (its first 3 bits). */
static unsigned round_trip(const grid *g, const int32_t *q, uint32_t B)
{
    dmc_buf out;
    dmc_rc_encoder enc;
    dmc_rc_decoder dec;
    dmc_neighbours nb;
    int32_t *back = calloc((size_t)g->V * B, sizeof *back);
    unsigned weight;
    size_t i;
    assert_non_null(back);
    nb.offsets = g->offsets;
    nb.neighbours = g->neighbours;
    dmc_buf_init(&out, &al);
    dmc_rc_encoder_init(&enc, &out);
    assert_int_equal(dmc_features_encode(&al, &enc, q, g->V, 0, B, &nb), DMC_OK);
    dmc_rc_encoder_finish(&enc);
    assert_false(out.failed);
    dmc_rc_decoder_init(&dec, out.data, out.size);
    dmc_features_decode(&al, &dec, back, g->V, 0, B, &nb);
    assert_int_equal(dec.error, 0);
    for (i = 0; i < (size_t)g->V * B; i++)
        assert_int_equal(back[i], q[i]);
    dmc_rc_decoder_init(&dec, out.data, out.size);
    weight = dmc_rc_decode_direct(&dec, 3);
    dmc_buf_free(&out);
    free(back);
    return weight;
}

/* A smooth column (a slowly varying curvature, like a Laplacian coordinate
 * of a smooth field) is predicted from its neighbours; white noise is not. */
static void test_weight_follows_the_column(void **state)
{
    grid g = make_grid(40);
    int32_t *q = malloc((size_t)g.V * 2 * sizeof *q);
    uint64_t seed = 3;
    uint32_t v;
    (void)state;
    assert_non_null(q);
    for (v = 0; v < g.V; v++) {
        double x = (double)(v % 40) / 40.0, y = (double)(v / 40) / 40.0;
        int32_t noise = (int32_t)(dmc_splitmix64(&seed) % 7) - 3;
        q[2 * v] = (int32_t)(60.0 * (x * x - y + 0.5 * x * y)) + noise / 3; /* smooth, a little noise */
        q[2 * v + 1] = (int32_t)(dmc_splitmix64(&seed) % 41) - 20;          /* white */
    }
    assert_true(round_trip(&g, q, 2) >= 4);
    /* the white column first: it takes no prediction */
    for (v = 0; v < g.V; v++) {
        int32_t t = q[2 * v];
        q[2 * v] = q[2 * v + 1];
        q[2 * v + 1] = t;
    }
    assert_int_equal(round_trip(&g, q, 2), 0);
    free(q);
    free_grid(&g);
}

/* Values at the ends of the codable range, alternating in sign, where any
 * prediction would leave it: the encoder must fall back, not corrupt. */
static void test_extreme_values(void **state)
{
    grid g = make_grid(6);
    int32_t *q = malloc((size_t)g.V * 3 * sizeof *q);
    uint32_t v;
    (void)state;
    assert_non_null(q);
    for (v = 0; v < g.V; v++) {
        int32_t sign = ((v % 6) + (v / 6)) % 2 ? -1 : 1;
        q[3 * v] = sign * (int32_t)DMC_RC_MAX_MAGNITUDE;
        q[3 * v + 1] = (int32_t)DMC_RC_MAX_MAGNITUDE - (int32_t)v; /* smooth and huge */
        q[3 * v + 2] = -(int32_t)DMC_RC_MAX_MAGNITUDE;
    }
    round_trip(&g, q, 3);
    free(q);
    free_grid(&g);
}

/* A hand-made stream: weight 7/8, vertex 0 at the largest magnitude and its
 * neighbour, vertex 1, a residual of the same size: their sum is beyond what
 * an encoder writes and the decoder must flag it. */
static void test_hostile_prediction(void **state)
{
    grid g = make_grid(2);
    dmc_buf out;
    dmc_rc_encoder enc;
    dmc_rc_decoder dec;
    dmc_int_model m[9];
    dmc_neighbours nb;
    int32_t back[4];
    unsigned k;
    (void)state;
    for (k = 0; k < 9; k++)
        dmc_int_model_init(&m[k]);
    dmc_buf_init(&out, &al);
    dmc_rc_encoder_init(&enc, &out);
    dmc_rc_encode_direct(&enc, 7, 3);
    /* vertex 0: no neighbours before it, no activity: context 0; vertex 1:
     * one neighbour at the magnitude cap: context 8 */
    dmc_rc_encode_int(&enc, &m[0], (int32_t)DMC_RC_MAX_MAGNITUDE);
    dmc_rc_encode_int(&enc, &m[8], (int32_t)DMC_RC_MAX_MAGNITUDE);
    dmc_rc_encode_int(&enc, &m[8], 0);
    dmc_rc_encode_int(&enc, &m[8], 0);
    dmc_rc_encoder_finish(&enc);
    nb.offsets = g.offsets;
    nb.neighbours = g.neighbours;
    dmc_rc_decoder_init(&dec, out.data, out.size);
    dmc_features_decode(&al, &dec, back, g.V, 0, 1, &nb);
    assert_int_equal(dec.error, 1);
    assert_int_equal(back[0], (int32_t)DMC_RC_MAX_MAGNITUDE);
    dmc_buf_free(&out);
    free_grid(&g);
}

int main(void)
{
    dmc_alloc_init(&al, NULL);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_weight_follows_the_column),
        cmocka_unit_test(test_extreme_values),
        cmocka_unit_test(test_hostile_prediction),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
