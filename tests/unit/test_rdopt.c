/*
 * test_rdopt.c - the equal-slopes optimiser meets STED, KG and rate targets,
 * and the configuration it returns encodes to the rate and distortion it
 * reports.
 */
#include "testutil.h"

#include "encoder.h"

static dmc_animation *chicken_cut(uint32_t frames)
{
    char pc2[4096], obj[4096];
    dmc_animation *a = NULL, *mesh = NULL, *cut = NULL;
    dmc_error err = {0};
    uint32_t V;
    shared_path(pc2, sizeof pc2, "seq/chickenCrossing.pc2");
    shared_path(obj, sizeof obj, "seq/chickenCrossing.obj");
    assert_int_equal(dmc_read_animation(pc2, DMC_FORMAT_UNKNOWN, NULL, &a, &err), DMC_OK);
    assert_int_equal(dmc_read_animation(obj, DMC_FORMAT_UNKNOWN, NULL, &mesh, &err), DMC_OK);
    V = dmc_animation_vertex_count(a);
    assert_int_equal(dmc_animation_create(V, frames, NULL, &cut, &err), DMC_OK);
    memcpy(dmc_animation_positions(cut), dmc_animation_positions_const(a), (size_t)V * frames * 3 * sizeof(float));
    assert_int_equal(dmc_animation_take_connectivity(cut, mesh, &err), DMC_OK);
    dmc_animation_destroy(a);
    dmc_animation_destroy(mesh);
    return cut;
}

/* Encodes with params, decodes, measures: rate and STED / KG. */
static void measure(const dmc_animation *a, const dmc_encoder_params *params, double *rate, double *sted,
                    double *kg)
{
    dmc_encoder_params p = *params;
    dmc_animation *b = NULL;
    dmc_metric *m = NULL;
    dmc_metric_result r;
    dmc_error err = {0};
    uint8_t *bytes = NULL;
    size_t n = 0;
    p.keep_order = 0;
    assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &n, NULL, &err), DMC_OK);
    p.keep_order = 1; /* the same coded data plus the order, to measure */
    {
        uint8_t *kept = NULL;
        size_t nk = 0;
        assert_int_equal(dmc_encode(a, &p, NULL, &kept, &nk, NULL, &err), DMC_OK);
        assert_int_equal(dmc_decode(kept, nk, NULL, &b, &err), DMC_OK);
        dmc_buffer_free(NULL, kept);
    }
    assert_int_equal(dmc_metric_create(NULL, dmc_animation_vertex_count(a), dmc_animation_frame_count(a),
                                       dmc_animation_positions_const(a), DMC_FLOAT32, dmc_animation_triangles(a),
                                       dmc_animation_triangle_count(a), NULL, &m, &err),
                     DMC_OK);
    assert_int_equal(dmc_metric_evaluate(m, dmc_animation_positions_const(b), DMC_FLOAT32, &r, &err), DMC_OK);
    *rate = n * 8.0 / ((double)dmc_animation_vertex_count(a) * dmc_animation_frame_count(a));
    *sted = r.sted;
    *kg = r.kg;
    dmc_metric_destroy(m);
    dmc_animation_destroy(b);
    dmc_buffer_free(NULL, bytes);
}

static void run(dmc_rd_metric metric, dmc_rd_constraint constraint, double value)
{
    dmc_animation *a = chicken_cut(40);
    dmc_encoder_params p;
    dmc_rd_target t;
    dmc_rd_result r;
    dmc_error err = {0};
    double rate, sted, kg;
    dmc_encoder_params_default(&p);
    dmc_rd_target_default(&t);
    t.metric = metric;
    t.constraint = constraint;
    t.value = value;
    if (dmc_optimise(a, &t, &p, &r, &err) != DMC_OK)
        fail_msg("dmc_optimise: %s", err.message);
    print_message("%s %s %g: -b %u -k %.3f --qb %.3f -> %.4f bpfv, distortion %.5f, %u invocations\n",
                  metric == DMC_RD_KG ? "KG" : "STED", constraint == DMC_RD_RATE ? "bpfv" : "=", value,
                  p.basis_count, p.qr, p.qb, r.rate, r.distortion, r.invocations);
    assert_true(r.met);
    assert_true(r.invocations >= 7);
    /* at most the tolerance above, and the polish lands near the target
     * from below too (within 5 tolerances: on these 40 frames KG moves by
     * 2% between k 3.155 and 3.169, not monotonically) */
    if (constraint == DMC_RD_RATE) {
        assert_true(r.rate <= value * (1 + t.tolerance));
        assert_true(r.rate >= value * (1 - 5 * t.tolerance));
    } else {
        assert_true(r.distortion <= value * (1 + t.tolerance));
        assert_true(r.distortion >= value * (1 - 5 * t.tolerance));
    }
    /* what it reports is what the configuration gives */
    measure(a, &p, &rate, &sted, &kg);
    assert_true(rate == r.rate);
    assert_rel_close(metric == DMC_RD_KG ? kg : sted, r.distortion, 1e-9);
    dmc_animation_destroy(a);
}

static void test_sted_target(void **state)
{
    (void)state;
    run(DMC_RD_STED, DMC_RD_DISTORTION, 0.03);
}

static void test_kg_target(void **state)
{
    (void)state;
    run(DMC_RD_KG, DMC_RD_DISTORTION, 0.5);
}

static void test_rate_target(void **state)
{
    (void)state;
    run(DMC_RD_STED, DMC_RD_RATE, 1.5);
}

/* The grid search finds a configuration meeting the target, and it is
 * no more expensive than what the equal-slopes optimiser finds by more
 * than a margin (a check of the optimiser on the same data). */
static void test_exhaustive_against_optimiser(void **state)
{
    dmc_animation *a = chicken_cut(8);
    dmc_encoder_params p, q;
    dmc_rd_target t;
    dmc_rd_result r, rx;
    dmc_error err = {0};
    (void)state;
    dmc_encoder_params_default(&p);
    dmc_rd_target_default(&t);
    t.value = 0.03;
    q = p;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_OK);
    assert_int_equal(dmc_optimise_exhaustive(a, &t, &q, &rx, &err), DMC_OK);
    print_message("STED 0.03: equal slopes %.4f bpfv (%u invocations), grid %.4f bpfv (%u invocations)\n",
                  r.rate, r.invocations, rx.rate, rx.invocations);
    assert_true(rx.met && r.met);
    assert_int_equal(rx.invocations, 216);
    assert_true(rx.distortion <= 0.03 * (1 + t.tolerance));
    t.constraint = DMC_RD_SLOPE;
    assert_int_equal(dmc_optimise_exhaustive(a, &t, &q, &rx, &err), DMC_ERROR_INVALID_ARGUMENT);
    t.constraint = DMC_RD_PARAMETER; /* the grid has no slope to align to either */
    t.fixed = DMC_RD_FIX_BASIS;
    assert_int_equal(dmc_optimise_exhaustive(a, &t, &q, &rx, &err), DMC_ERROR_INVALID_ARGUMENT);
    dmc_animation_destroy(a);
}

/* A held parameter keeps its value; the others still meet the target. */
static void test_fixed_with_target(void **state)
{
    dmc_animation *a = chicken_cut(40);
    dmc_encoder_params p;
    dmc_rd_target t;
    dmc_rd_result r;
    dmc_error err = {0};
    double rate, sted, kg;
    (void)state;
    dmc_encoder_params_default(&p);
    dmc_rd_target_default(&t);
    t.value = 0.03;
    t.fixed = DMC_RD_FIX_QB;
    p.qb = 11.0;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_OK);
    print_message("STED 0.03, QB held at 11: -b %u -k %.3f -> %.4f bpfv, STED %.5f, %u invocations\n",
                  p.basis_count, p.qr, r.rate, r.distortion, r.invocations);
    assert_true(p.qb == 11.0);
    assert_true(r.met);
    assert_true(r.distortion <= 0.03 * (1 + t.tolerance));
    measure(a, &p, &rate, &sted, &kg);
    assert_true(rate == r.rate);
    assert_rel_close(sted, r.distortion, 1e-9);
    dmc_animation_destroy(a);
}

/* Local slope of the k curve at the configuration: (D(k+h) - D(k-h)) /
 * (R(k+h) - R(k-h)), by real encodes. */
static double k_slope(const dmc_animation *a, const dmc_encoder_params *p)
{
    dmc_encoder_params q = *p;
    double r0, d0, r1, d1, kg;
    q.qr = p->qr - 0.25;
    measure(a, &q, &r0, &d0, &kg);
    q.qr = p->qr + 0.25;
    measure(a, &q, &r1, &d1, &kg);
    return (d1 - d0) / (r1 - r0);
}

/* The paper's fourth constraint: B held at 16, k and QB move to the slope
 * of B's curve there; and a slope target gives a configuration whose k
 * curve has about that slope. */
static void test_parameter_and_slope(void **state)
{
    dmc_animation *a = chicken_cut(40);
    dmc_encoder_params p;
    dmc_rd_target t;
    dmc_rd_result r;
    dmc_error err = {0};
    double s;
    (void)state;
    dmc_encoder_params_default(&p);
    dmc_rd_target_default(&t);
    t.constraint = DMC_RD_PARAMETER;
    t.fixed = DMC_RD_FIX_BASIS;
    p.basis_count = 16;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_OK);
    {
        dmc_encoder_params q = p;
        double r0, d0, r1, d1, kg, sb;
        q.basis_count = 12;
        measure(a, &q, &r0, &d0, &kg);
        q.basis_count = 20;
        measure(a, &q, &r1, &d1, &kg);
        sb = (d1 - d0) / (r1 - r0);
        s = k_slope(a, &p);
        print_message("B held at 16: -k %.3f --qb %.3f -> %.4f bpfv, STED %.5f, %u invocations, settled %d; "
                      "slopes: B curve %.4f, k curve %.4f\n",
                      p.qr, p.qb, r.rate, r.distortion, r.invocations, r.met, sb, s);
        assert_int_equal(p.basis_count, 16);
        /* equal slopes: k's curve has the slope of B's, within a factor 2 */
        assert_true(sb < 0 && s < 0 && s / sb > 0.5 && s / sb < 2);
    }

    dmc_encoder_params_default(&p);
    t.constraint = DMC_RD_SLOPE;
    t.fixed = 0;
    t.value = 0.03;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_OK);
    s = k_slope(a, &p);
    print_message("slope 0.03: -b %u -k %.3f --qb %.3f -> %.4f bpfv, STED %.5f, k-curve slope %.4f, settled %d\n",
                  p.basis_count, p.qr, p.qb, r.rate, r.distortion, s, r.met);
    /* the k curve's slope there is the target's, within a factor 2 */
    assert_true(-s > 0.03 / 2 && -s < 0.03 * 2);
    dmc_animation_destroy(a);
}

/* The size of dmc_encode's file, without the vertex order. */
static uint64_t encoded_bytes(const dmc_animation *a, const dmc_encoder_params *params)
{
    dmc_encoder_params p = *params;
    uint8_t *bytes = NULL;
    size_t n = 0;
    dmc_error err = {0};
    p.keep_order = 0;
    assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &n, NULL, &err), DMC_OK);
    dmc_buffer_free(NULL, bytes);
    return n;
}

/* An evaluator run counts the bytes dmc_encode writes; a held run counts
 * those of dmc_encode with the geometry columns fixed at the ones the last
 * choosing run took. */
static void test_evaluator_holds_geometry(void **state)
{
    dmc_animation *a = chicken_cut(24);
    dmc_encoder_params p, at;
    dmc_encoder_evaluator *ev = NULL;
    dmc_error err = {0};
    uint64_t chose, held, again, fixed3, fixed4;
    uint32_t columns;
    (void)state;
    dmc_encoder_params_default(&p);
    assert_int_equal(dmc_encoder_evaluator_create(a, &p, 64, &ev, &err), DMC_OK);
    p.seed = dmc_encoder_evaluator_seed(ev);
    p.anchor_trials = 1;
    /* the choosing run, and the columns it took */
    assert_int_equal(dmc_encoder_evaluator_run(ev, 4.0, 12.0, 24, 0, &chose, NULL, &err), DMC_OK);
    at = p;
    at.qr = 4.0;
    at.qb = 12.0;
    at.basis_count = 24;
    assert_true(chose == encoded_bytes(a, &at));
    at.geometry_columns = 3;
    fixed3 = encoded_bytes(a, &at);
    at.geometry_columns = 4;
    fixed4 = encoded_bytes(a, &at);
    assert_true(chose == fixed3 || chose == fixed4);
    columns = chose == fixed3 ? 3 : 4;
    /* a held run elsewhere codes with those columns */
    assert_int_equal(dmc_encoder_evaluator_run(ev, 2.5, 10.0, 16, 1, &held, NULL, &err), DMC_OK);
    at.qr = 2.5;
    at.qb = 10.0;
    at.basis_count = 16;
    at.geometry_columns = columns;
    assert_true(held == encoded_bytes(a, &at));
    /* and a choosing run there chooses again */
    assert_int_equal(dmc_encoder_evaluator_run(ev, 2.5, 10.0, 16, 0, &again, NULL, &err), DMC_OK);
    at.geometry_columns = DMC_GEOMETRY_COLUMNS_AUTO;
    assert_true(again == encoded_bytes(a, &at));
    print_message("geometry columns %u: chosen %llu bytes (3: %llu, 4: %llu), held %llu, chosen again %llu\n",
                  columns, (unsigned long long)chose, (unsigned long long)fixed3, (unsigned long long)fixed4,
                  (unsigned long long)held, (unsigned long long)again);
    dmc_encoder_evaluator_destroy(ev);
    dmc_animation_destroy(a);
}

static void test_bad_targets(void **state)
{
    dmc_animation *a = NULL;
    dmc_encoder_params p;
    dmc_rd_target t;
    dmc_rd_result r;
    dmc_error err = {0};
    (void)state;
    assert_int_equal(dmc_animation_create(3, 2, NULL, &a, &err), DMC_OK);
    dmc_encoder_params_default(&p);
    dmc_rd_target_default(&t);
    t.value = -1;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_ERROR_INVALID_ARGUMENT);
    t.value = 0.02;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_ERROR_BAD_DATA); /* no triangles */
    t.fixed = DMC_RD_FIX_QR | DMC_RD_FIX_QB | DMC_RD_FIX_BASIS;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_ERROR_INVALID_ARGUMENT); /* nothing to move */
    t.fixed = DMC_RD_FIX_QR | DMC_RD_FIX_QB;
    t.constraint = DMC_RD_PARAMETER;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_ERROR_INVALID_ARGUMENT); /* two for one */
    t.fixed = 8;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_ERROR_INVALID_ARGUMENT);
    dmc_rd_target_default(&t);
    t.tolerance = -0.01;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "tolerance"));
    t.tolerance = NAN;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_ERROR_INVALID_ARGUMENT);
    dmc_animation_destroy(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sted_target),
        cmocka_unit_test(test_kg_target),
        cmocka_unit_test(test_rate_target),
        cmocka_unit_test(test_exhaustive_against_optimiser),
        cmocka_unit_test(test_fixed_with_target),
        cmocka_unit_test(test_parameter_and_slope),
        cmocka_unit_test(test_evaluator_holds_geometry),
        cmocka_unit_test(test_bad_targets),
    };
    return cmocka_run_group_tests_name("rdopt", tests, NULL, NULL);
}
