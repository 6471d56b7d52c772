/*
 * test_figures.c - the figures docs/BENCHMARKS.md ("The codec at three
 * settings") and README.md state for the shared sequences at fixed
 * parameters, and chickenCrossing in segments of 64 frames (the segment
 * split), pinned: the file's bytes exactly, its STED and KG to 1e-7.
 *
 * dmc_encode is deterministic for one BLAS build, CPU and BLAS thread
 * count (include/dmc.h); tests/run.sh sets OPENBLAS_NUM_THREADS=1, the
 * count these figures were measured with (tests/bench/bench_codec.sh sets
 * it too). A failure prints the measured figures beside the pinned ones.
 */
#include "testutil.h"

typedef struct figure {
    const char *sequence;
    uint32_t basis_count; /* 0: the default */
    double k, qb;         /* 0: the default */
    uint32_t segment_frames; /* 0: the default (one segment for these) */
    uint64_t bytes;
    double sted, kg;
} figure;

/* tests/bench/bench_codec.sh, OPENBLAS_NUM_THREADS=1 */
static const figure figures[] = {
    {"chickenCrossing", 32, 3, 0, 0, 60070, 0.031442587, 1.4424053},
    {"chickenCrossing", 0, 0, 0, 0, 91287, 0.014991615, 0.56538275},
    {"chickenCrossing", 64, 5, 13, 0, 130449, 0.0065939419, 0.23594821},
    {"pcow", 32, 3, 0, 0, 46320, 0.047059604, 1.109991},
    {"pcow", 0, 0, 0, 0, 75859, 0.032361267, 0.68058842},
    {"pcow", 64, 5, 13, 0, 116230, 0.02343942, 0.43671364},
    {"pdance", 32, 3, 0, 0, 56785, 0.018003456, 0.43997542},
    {"pdance", 0, 0, 0, 0, 85541, 0.0083775723, 0.25009172},
    {"pdance", 64, 5, 13, 0, 121148, 0.0043482285, 0.12519711},
    {"horse-gallop", 32, 3, 0, 0, 43571, 0.027433641, 0.44111734},
    {"horse-gallop", 0, 0, 0, 0, 66029, 0.015980773, 0.22441059},
    {"horse-gallop", 64, 5, 13, 0, 98595, 0.0090044558, 0.11550293},
    /* segments of at most 64 frames: 400 frames in 7 */
    {"chickenCrossing", 0, 0, 0, 64, 193914, 0.012111008, 0.46932342},
};

/* The pinned figures carry 8 significant digits. */
static int close_to(double measured, double pinned)
{
    return fabs(measured - pinned) <= 1e-7 * pinned;
}

static void check_figure(const figure *fig)
{
    dmc_animation *a = load_shared_sequence(fig->sequence), *b;
    dmc_encoder_params p;
    dmc_metric *m = NULL;
    dmc_metric_result r;
    dmc_error err = {0};
    size_t size = 0;
    uint8_t *bytes;
    dmc_encoder_params_default(&p);
    if (fig->basis_count)
        p.basis_count = fig->basis_count;
    if (fig->k != 0)
        p.k = fig->k;
    if (fig->qb != 0)
        p.qb = fig->qb;
    p.segment_frames = fig->segment_frames;
    bytes = encode_bytes(a, &p, &size);
    b = decode_in_input_order(a, bytes, size);
    assert_int_equal(dmc_metric_create(NULL, dmc_animation_vertex_count(a), dmc_animation_frame_count(a),
                                       dmc_animation_positions_const(a), DMC_FLOAT32, dmc_animation_triangles(a),
                                       dmc_animation_triangle_count(a), NULL, &m, &err),
                     DMC_OK);
    assert_int_equal(dmc_metric_evaluate(m, dmc_animation_positions_const(b), DMC_FLOAT32, &r, &err), DMC_OK);
    print_message("%s -b %u -k %g --qb %g --segment %u: %zu bytes, STED %.8g, KG %.8g (pinned %llu, %.8g, %.8g)\n",
                  fig->sequence, p.basis_count, p.k, p.qb, p.segment_frames, size, r.sted, r.kg,
                  (unsigned long long)fig->bytes, fig->sted, fig->kg);
    assert_int_equal(size, fig->bytes);
    assert_true(close_to(r.sted, fig->sted));
    assert_true(close_to(r.kg, fig->kg));
    dmc_metric_destroy(m);
    dmc_animation_destroy(b);
    dmc_animation_destroy(a);
    dmc_buffer_free(NULL, bytes);
}

static void test_chicken_crossing(void **state)
{
    size_t k;
    (void)state;
    for (k = 0; k < 3; k++)
        check_figure(&figures[k]);
}

static void test_pcow(void **state)
{
    size_t k;
    (void)state;
    for (k = 3; k < 6; k++)
        check_figure(&figures[k]);
}

static void test_pdance(void **state)
{
    size_t k;
    (void)state;
    for (k = 6; k < 9; k++)
        check_figure(&figures[k]);
}

static void test_horse_gallop(void **state)
{
    size_t k;
    (void)state;
    for (k = 9; k < 12; k++)
        check_figure(&figures[k]);
}

static void test_segments(void **state)
{
    (void)state;
    check_figure(&figures[12]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_chicken_crossing),
        cmocka_unit_test(test_pcow),
        cmocka_unit_test(test_pdance),
        cmocka_unit_test(test_horse_gallop),
        cmocka_unit_test(test_segments),
    };
    return cmocka_run_group_tests_name("figures", tests, NULL, NULL);
}
