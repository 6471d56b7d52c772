/*
 * test_famc_mode.c - FAMC as a .dmc coding mode (format 4.0, HEAD mode 2):
 * dmc_encode and the decoder agree with the FAMC encoder's closed loop,
 * parameters are checked and rounded as the stream holds them, the segment
 * view carries positions, and dmc_optimise meets targets over FAMC's five
 * exponents.
 */
#include "testutil.h"

#include "famc_chunk.h"

#include <math.h>

/* chickenCrossing's first `frames` frames. */
static dmc_animation *chicken_cut(uint32_t frames)
{
    dmc_animation *a = load_shared_sequence("chickenCrossing"), *cut = NULL;
    dmc_error err = {0};
    uint32_t V = dmc_animation_vertex_count(a);
    assert_int_equal(dmc_animation_create(V, frames, NULL, &cut, &err), DMC_OK);
    memcpy(dmc_animation_positions(cut), dmc_animation_positions_const(a), (size_t)V * frames * 3 * sizeof(float));
    assert_int_equal(dmc_animation_take_connectivity(cut, a, &err), DMC_OK);
    dmc_animation_destroy(a);
    return cut;
}

static void famc_params(dmc_encoder_params *p)
{
    dmc_encoder_params_default(p);
    p->mode = DMC_MODE_FAMC;
    p->keep_order = 1;
    p->segment_frames = 30;
}

/* The decoder's positions are the evaluator's (the encoder's closed loop)
 * bit for bit, its byte count the file's; the view holds positions. */
static void test_encode_decode(void **state)
{
    dmc_animation *a = chicken_cut(60), *b = NULL;
    dmc_encoder_params p;
    dmc_famc_evaluator *ev = NULL;
    dmc_encode_stats stats;
    dmc_decoder *d = NULL;
    dmc_event e;
    dmc_error err = {0};
    uint8_t *bytes = NULL, *again = NULL;
    size_t n = 0, n2 = 0, frame = (size_t)dmc_animation_vertex_count(a) * 3;
    uint64_t counted = 0;
    float *loop;
    uint32_t segments = 0;
    (void)state;
    famc_params(&p);
    assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &n, &stats, &err), DMC_OK);
    assert_int_equal(dmc_encode(a, &p, NULL, &again, &n2, NULL, &err), DMC_OK);
    assert_int_equal(n, n2);
    assert_memory_equal(bytes, again, n);
    print_message("chickenCrossing 60 frames, FAMC defaults: %zu bytes, %u clusters\n", n, stats.cluster_count);
    assert_int_equal(stats.segment_count, 2);
    /* the FAMC encoder uses no BLAS and no threads: its bytes are pinned */
    assert_int_equal(n, 28532);
    assert_int_equal(stats.cluster_count, 42);
    assert_int_equal(stats.anchor_bytes, 0);
    assert_int_equal(stats.total_bytes, n);

    loop = malloc(frame * 60 * sizeof *loop);
    assert_int_equal(dmc_famc_evaluator_create(a, &p, NULL, &ev, &err), DMC_OK);
    assert_int_equal(dmc_famc_evaluator_run(ev, &p, &counted, loop, &err), DMC_OK);
    assert_int_equal(counted, n);
    dmc_famc_evaluator_destroy(ev);
    assert_int_equal(dmc_decode(bytes, n, NULL, &b, &err), DMC_OK); /* input order: the file keeps it */
    assert_memory_equal(dmc_animation_positions_const(b), loop, frame * 60 * sizeof *loop);

    /* the streaming decoder's view */
    assert_int_equal(dmc_decoder_create(NULL, &d, &err), DMC_OK);
    assert_int_equal(dmc_decoder_push(d, bytes, n, &err), DMC_OK);
    dmc_decoder_finish(d);
    for (;;) {
        assert_int_equal(dmc_decoder_next(d, &e, &err), DMC_OK);
        if (e.type == DMC_EVENT_END)
            break;
        assert_int_not_equal(e.type, DMC_EVENT_PREVIEW); /* FAMC segments arrive whole */
        if (e.type == DMC_EVENT_HEADER) {
            dmc_stream_info info;
            assert_int_equal(dmc_decoder_info(d, &info), DMC_OK);
            assert_int_equal(info.mode, DMC_MODE_FAMC);
            assert_int_equal(info.anchor_count, 1);
        } else if (e.type == DMC_EVENT_SEGMENT) {
            dmc_segment_view v;
            float *f = malloc(frame * sizeof *f);
            assert_int_equal(dmc_decoder_segment(d, e.segment, &v), DMC_OK);
            assert_non_null(v.positions);
            assert_null(v.mean);
            assert_int_equal(v.basis_count, 0);
            assert_int_equal(v.frame_count, 30);
            assert_int_equal(dmc_decoder_frame_positions(d, v.first_frame + 7, 0, f, &err), DMC_OK);
            assert_memory_equal(f, v.positions + 7 * frame, frame * sizeof *f);
            free(f);
            segments++;
        }
    }
    assert_int_equal(segments, 2);
    dmc_decoder_destroy(d);
    free(loop);
    dmc_animation_destroy(b);
    dmc_buffer_free(NULL, bytes);
    dmc_buffer_free(NULL, again);
    dmc_animation_destroy(a);
}

/* Exponents are coded in whole 256ths: 4.001 is 4, 4 + 1/256 is not. */
static void test_exponent_units(void **state)
{
    dmc_animation *a = chicken_cut(20);
    dmc_encoder_params p;
    uint8_t *x = NULL, *y = NULL, *z = NULL;
    size_t nx, ny, nz;
    (void)state;
    famc_params(&p);
    x = encode_bytes(a, &p, &nx);
    p.famc_residual = 4.001;
    y = encode_bytes(a, &p, &ny);
    p.famc_residual = 4.00390625;
    z = encode_bytes(a, &p, &nz);
    assert_int_equal(nx, ny);
    assert_memory_equal(x, y, nx);
    assert_true(nz > nx); /* a finer step: more bytes */
    assert_rel_close(dmc_enc_famc_exponent(4.001), 4.0, 0);
    assert_rel_close(dmc_enc_famc_exponent(-1.501953125), -1.5, 0); /* halves up */
    dmc_buffer_free(NULL, x);
    dmc_buffer_free(NULL, y);
    dmc_buffer_free(NULL, z);
    dmc_animation_destroy(a);
}

static void test_bad_params(void **state)
{
    dmc_animation *a = chicken_cut(10), *tiny = NULL;
    dmc_encoder_params p;
    dmc_error err = {0};
    uint8_t *out = NULL;
    size_t n = 0;
    uint32_t tri[3] = {0, 1, 2};
    (void)state;
    famc_params(&p);
    p.famc_residual = 65;
    assert_int_equal(dmc_encode(a, &p, NULL, &out, &n, NULL, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_string_equal(err.message, "FAMC residual exponent 65: must be within -64..64");
    famc_params(&p);
    p.famc_threshold = -1;
    assert_int_equal(dmc_encode(a, &p, NULL, &out, &n, NULL, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "threshold"));
    famc_params(&p);
    p.famc_first = NAN;
    assert_int_equal(dmc_encode(a, &p, NULL, &out, &n, NULL, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "first-frame"));
    /* one triangle over 4097 frames in one segment: past the DCT's limit */
    famc_params(&p);
    p.segment_frames = 4097;
    assert_int_equal(dmc_animation_create(3, 4097, NULL, &tiny, &err), DMC_OK);
    assert_int_equal(dmc_animation_set_triangles(tiny, tri, 1, &err), DMC_OK);
    assert_int_equal(dmc_encode(tiny, &p, NULL, &out, &n, NULL, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_string_equal(err.message, "FAMC segments of 4097 frames: at most 4096");
    assert_null(out);
    dmc_animation_destroy(tiny);
    dmc_animation_destroy(a);
}

/* The optimiser over FAMC's exponents: the answer meets STED 0.02 within
 * the tolerance, and encoding it gives the reported rate and STED. */
/* The STED of a configuration's decode, and its rate in *rate. */
static double sted_of(const dmc_animation *a, const dmc_encoder_params *p, double *rate)
{
    uint32_t F = dmc_animation_frame_count(a);
    dmc_animation *b;
    dmc_metric *m = NULL;
    dmc_metric_result mr;
    dmc_error err = {0};
    uint8_t *bytes = NULL;
    size_t n = 0;
    assert_int_equal(dmc_encode(a, p, NULL, &bytes, &n, NULL, &err), DMC_OK);
    *rate = n * 8.0 / ((double)F * dmc_animation_vertex_count(a));
    b = decode_in_input_order(a, bytes, n);
    assert_int_equal(dmc_metric_create(NULL, dmc_animation_vertex_count(a), F, dmc_animation_positions_const(a),
                                       DMC_FLOAT32, dmc_animation_triangles(a), dmc_animation_triangle_count(a), NULL,
                                       &m, &err), DMC_OK);
    assert_int_equal(dmc_metric_evaluate(m, dmc_animation_positions_const(b), DMC_FLOAT32, &mr, &err), DMC_OK);
    dmc_metric_destroy(m);
    dmc_animation_destroy(b);
    dmc_buffer_free(NULL, bytes);
    return mr.sted;
}

static void test_optimise_sted(void **state)
{
    dmc_animation *a = chicken_cut(60);
    dmc_encoder_params p;
    dmc_rd_target t;
    dmc_rd_result r;
    dmc_error err = {0};
    double rate, sted;
    (void)state;
    famc_params(&p);
    p.keep_order = 0;
    dmc_rd_target_default(&t);
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_OK);
    print_message("STED 0.02: %.5f bpfv, STED %.6f, %u invocations, exponents %g %g %g %g %g\n", r.rate,
                  r.sted, r.invocations, p.famc_first, p.famc_translation, p.famc_transform, p.famc_weight,
                  p.famc_residual);
    assert_true(r.met);
    assert_true(r.sted <= 0.02 * 1.005 && r.sted >= 0.02 * 0.99); /* within 1% */
    assert_rel_close(p.famc_residual * 256, floor(p.famc_residual * 256), 0); /* as coded */
    sted = sted_of(a, &p, &rate);
    assert_rel_close(rate, r.rate, 1e-12);
    assert_rel_close(sted, r.sted, 1e-12);
    dmc_animation_destroy(a);
}

/* Fixed bits name the mode's own parameters; a parameter constraint on one
 * FAMC exponent holds it. */
static void test_fixed_bits(void **state)
{
    dmc_animation *a = chicken_cut(20);
    dmc_encoder_params p;
    dmc_rd_target t;
    dmc_rd_result r;
    dmc_error err = {0};
    (void)state;
    famc_params(&p);
    dmc_rd_target_default(&t);
    t.fixed = DMC_RD_FIX_K;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "FAMC mode"));
    p.mode = DMC_MODE_LAPLACIAN;
    t.fixed = DMC_RD_FIX_FAMC_RESIDUAL;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_ERROR_INVALID_ARGUMENT);
    famc_params(&p);
    p.famc_residual = 3.5;
    t.constraint = DMC_RD_PARAMETER;
    t.fixed = DMC_RD_FIX_FAMC_RESIDUAL;
    t.max_iterations = 3;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_OK);
    assert_rel_close(p.famc_residual, 3.5, 0);
    dmc_animation_destroy(a);
}

/* A rate target and a slope constraint in FAMC mode: each answer encodes
 * to the rate it reports; the rate target is met within the tolerance. */
static void test_rate_and_slope(void **state)
{
    dmc_animation *a = chicken_cut(20);
    dmc_encoder_params p;
    dmc_rd_target t;
    dmc_rd_result r;
    dmc_error err = {0};
    uint8_t *bytes;
    size_t n;
    int c;
    (void)state;
    for (c = 0; c < 2; c++) {
        famc_params(&p);
        p.keep_order = 0;
        dmc_rd_target_default(&t);
        t.constraint = c ? DMC_RD_SLOPE : DMC_RD_RATE;
        t.value = c ? 0.01 : 1.5;
        t.max_iterations = c ? 4 : 8;
        assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_OK);
        print_message("%s: %.5f bpfv, STED %.6f, %u invocations, met %d\n", c ? "slope 0.01" : "1.5 bpfv", r.rate, r.sted,
                      r.invocations, r.met);
        if (!c) {
            assert_true(r.met);
            assert_true(r.rate <= 1.5 * 1.005 && r.rate >= 1.5 * 0.99);
        }
        bytes = encode_bytes(a, &p, &n);
        assert_rel_close(n * 8.0 / (20.0 * dmc_animation_vertex_count(a)), r.rate, 1e-12);
        dmc_buffer_free(NULL, bytes);
    }
    dmc_animation_destroy(a);
}

/* A rate search that starts with the residuals off (a rate curve's point
 * after a low one) finds the other basin: coarse residuals raise rate and
 * STED both, so the search from the start alone stays where it is, and
 * dmc_optimise searches again from the default residual exponent. */
static void test_other_basin(void **state)
{
    dmc_animation *a = chicken_cut(20);
    dmc_encoder_params p, off;
    dmc_rd_target t;
    dmc_rd_result r;
    dmc_error err = {0};
    double rate, sted;
    (void)state;
    famc_params(&p);
    p.keep_order = 0;
    p.famc_residual = -3;
    dmc_rd_target_default(&t);
    t.constraint = DMC_RD_RATE;
    t.value = 2.0;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_OK);
    print_message("2 bpfv from residuals at -3: %.5f bpfv, STED %.6f, %u invocations, residual exponent %g\n", r.rate,
                  r.sted, r.invocations, p.famc_residual);
    assert_true(r.met);
    assert_true(p.famc_residual > 0);
    /* the answer beats its own configuration with the residuals off */
    off = p;
    off.famc_residual = -8;
    sted = sted_of(a, &off, &rate);
    print_message("the same with residuals off: %.5f bpfv, STED %.6f\n", rate, sted);
    assert_true(r.sted < sted);
    dmc_animation_destroy(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_encode_decode),
        cmocka_unit_test(test_exponent_units),
        cmocka_unit_test(test_bad_params),
        cmocka_unit_test(test_optimise_sted),
        cmocka_unit_test(test_fixed_bits),
        cmocka_unit_test(test_rate_and_slope),
        cmocka_unit_test(test_other_basin),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
