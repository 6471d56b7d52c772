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

/* run: the answer lands on the target and is pinned: `answer` is the
 * rate it found (the distortion under a rate target), measured with
 * OPENBLAS_NUM_THREADS=1 (tests/run.sh), within the tolerance. */
static void run(dmc_rd_metric metric, dmc_rd_constraint constraint, double value, double answer)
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
    print_message("%s %s %g: -b %u -k %.3f --qb %.3f -> %.6g bpfv, distortion %.6g, %u invocations\n",
                  metric == DMC_RD_KG ? "KG" : "STED", constraint == DMC_RD_RATE ? "bpfv" : "=", value,
                  p.basis_count, p.k, p.qb, r.rate, r.distortion, r.invocations);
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
    assert_rel_close(constraint == DMC_RD_RATE ? r.distortion : r.rate, answer, t.tolerance);
    /* the library's metric-dependent default: no per-vertex steps for KG */
    assert_true(p.step_adapt == (metric == DMC_RD_KG ? 0.0 : 1.0));
    /* what it reports is what the configuration gives */
    measure(a, &p, &rate, &sted, &kg);
    assert_true(rate == r.rate);
    /* to the bit: the evaluator rebuilds positions with the decoder's own
     * functions (reconstruct.h), so they are a decode's */
    assert_true((metric == DMC_RD_KG ? kg : sted) == r.distortion);
    dmc_animation_destroy(a);
}

static void test_sted_target(void **state)
{
    (void)state;
    run(DMC_RD_STED, DMC_RD_DISTORTION, 0.03, 0.490363);
}

/* The metric's threads and the caller's allocator change nothing of the
 * answer, and every byte the search takes comes back. */
static void test_threads_and_allocator(void **state)
{
    dmc_animation *a = chicken_cut(40);
    dmc_encoder_params p, q;
    dmc_rd_target t;
    dmc_rd_result r, s;
    dmc_error err = {0};
    test_counter c = {0};
    dmc_allocator counting = {test_count_alloc, test_count_free, &c};
    (void)state;
    dmc_encoder_params_default(&p);
    dmc_rd_target_default(&t);
    t.value = 0.03;
    q = p;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_OK);
    t.threads = 2;
    t.allocator = &counting;
    assert_int_equal(dmc_optimise(a, &t, &q, &s, &err), DMC_OK);
    assert_memory_equal(&p, &q, sizeof p);
    assert_true(r.rate == s.rate && r.distortion == s.distortion && r.invocations == s.invocations);
    print_message("peak %zu bytes through the caller's allocator, %zu left\n", c.peak, c.current);
    assert_true(c.peak > (size_t)dmc_animation_vertex_count(a) * 40 * 3 * sizeof(float));
    assert_int_equal(c.current, 0);
    assert_int_equal(c.allocs, c.frees);
    t.threads = 65;
    assert_int_equal(dmc_optimise(a, &t, &q, &s, &err), DMC_ERROR_INVALID_ARGUMENT);
    dmc_animation_destroy(a);
}

static void test_kg_target(void **state)
{
    (void)state;
    run(DMC_RD_KG, DMC_RD_DISTORTION, 0.5, 0.602376);
}

static void test_rate_target(void **state)
{
    (void)state;
    run(DMC_RD_STED, DMC_RD_RATE, 1.5, 0.0018795);
}

/* The grid search finds a configuration meeting the target, and the
 * equal-slopes optimiser finds one no more expensive (a check of the
 * optimiser on the same data). */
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
    /* the optimiser is no more expensive than the grid (measured 2.2881
     * against 2.3135 bpfv, 1.1% below it) in a quarter of the invocations */
    assert_true(r.rate <= rx.rate);
    assert_true(r.invocations <= 216 / 4);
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
    print_message("STED 0.03, QB held at 11: -b %u -k %.3f -> %.6g bpfv, STED %.5f, %u invocations\n",
                  p.basis_count, p.k, r.rate, r.distortion, r.invocations);
    assert_true(p.qb == 11.0);
    assert_true(r.met);
    assert_rel_close(r.rate, 0.495776, t.tolerance); /* measured */
    assert_true(r.distortion <= 0.03 * (1 + t.tolerance));
    measure(a, &p, &rate, &sted, &kg);
    assert_true(rate == r.rate);
    assert_true(sted == r.distortion);
    dmc_animation_destroy(a);
}

/* The evaluator's positions for the configuration dmc_optimise returns are
 * a decode of the file dmc_encode writes for it, byte for byte, and give
 * its STED to the bit. */
static void test_evaluator_is_the_decoder(void **state)
{
    dmc_animation *a = chicken_cut(40), *b = NULL;
    dmc_encoder_params p;
    dmc_rd_target t;
    dmc_rd_result r;
    dmc_encoder_evaluator *ev = NULL;
    dmc_error err = {0};
    uint32_t V = dmc_animation_vertex_count(a), F = dmc_animation_frame_count(a), mode;
    size_t n = (size_t)V * F * 3, size = 0;
    float *positions = malloc(n * sizeof *positions);
    uint8_t *bytes = NULL;
    uint64_t count = 0;
    (void)state;
    for (mode = 0; mode < 2; mode++) {
        dmc_metric *m = NULL;
        dmc_metric_result mr;
        dmc_encoder_params_default(&p);
        p.mode = (dmc_mode)mode;
        dmc_rd_target_default(&t);
        t.value = 0.03;
        t.max_iterations = 2; /* any configuration will do */
        assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_OK);
        assert_int_equal(dmc_encoder_evaluator_create(a, &p, p.basis_count, NULL, &ev, &err), DMC_OK);
        assert_int_equal(dmc_encoder_evaluator_run(ev, p.k, p.qb, p.basis_count, 0, &count, positions, &err), DMC_OK);
        p.keep_order = 1;
        assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &size, NULL, &err), DMC_OK);
        assert_int_equal(dmc_decode(bytes, size, NULL, &b, &err), DMC_OK);
        assert_memory_equal(positions, dmc_animation_positions_const(b), n * sizeof *positions);
        assert_int_equal(dmc_metric_create(NULL, V, F, dmc_animation_positions_const(a), DMC_FLOAT32,
                                           dmc_animation_triangles(a), dmc_animation_triangle_count(a), NULL, &m,
                                           &err),
                         DMC_OK);
        assert_int_equal(dmc_metric_evaluate(m, positions, DMC_FLOAT32, &mr, &err), DMC_OK);
        assert_true(mr.sted == r.distortion);
        print_message("%s: -b %u -k %.3f --qb %.3f: the evaluator's %zu floats are the decode's, STED %.17g\n",
                      mode ? "coddyc" : "laplacian", p.basis_count, p.k, p.qb, n, mr.sted);
        dmc_metric_destroy(m);
        dmc_animation_destroy(b);
        dmc_buffer_free(NULL, bytes);
        dmc_encoder_evaluator_destroy(ev);
    }
    free(positions);
    dmc_animation_destroy(a);
}

/* Local slope of the k curve at the configuration: (D(k+h) - D(k-h)) /
 * (R(k+h) - R(k-h)), by real encodes. */
static double k_slope(const dmc_animation *a, const dmc_encoder_params *p)
{
    dmc_encoder_params q = *p;
    double r0, d0, r1, d1, kg;
    q.k = p->k - 0.25;
    measure(a, &q, &r0, &d0, &kg);
    q.k = p->k + 0.25;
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
                      p.k, p.qb, r.rate, r.distortion, r.invocations, r.met, sb, s);
        assert_int_equal(p.basis_count, 16);
        /* on this cut the search stops at its 8 rounds without settling
         * (it settled after 6 before the progressive format's 0.3% more
         * bytes nudged its path; the slopes still agree below), and says
         * so: met is 0, checked so that a change of the stop rule shows */
        assert_false(r.met);
        assert_int_equal(r.invocations, 56);
        /* equal slopes: k's curve has the slope of B's within the
         * optimiser's 30% (measured by these wider steps: -0.0086 against
         * -0.0069, 1.25) */
        assert_true(sb < 0 && s < 0 && s / sb > 1 / 1.3 && s / sb < 1.3);
    }

    dmc_encoder_params_default(&p);
    t.constraint = DMC_RD_SLOPE;
    t.fixed = 0;
    t.value = 0.03;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_OK);
    s = k_slope(a, &p);
    print_message("slope 0.03: -b %u -k %.3f --qb %.3f -> %.4f bpfv, STED %.5f, k-curve slope %.4f, settled %d, %u inv\n",
                  p.basis_count, p.k, p.qb, r.rate, r.distortion, s, r.met, r.invocations);
    /* the search does not settle on these 40 frames (B's curve stays
     * flatter than 0.03 down to B = 8, so B keeps shrinking), and says so:
     * met is 0, checked so that a change of the stop rule shows. Where it
     * stops after its 8 rounds the k curve's slope is the target's within
     * 15% (measured -0.0263; -0.0295 with format 1.0's single chunk per
     * segment, -0.0371 with 2.0's order in one chunk: an unsettled search's
     * landing moves with any change of the rates) */
    assert_true(-s > 0.03 / 1.15 && -s < 0.03 * 1.15);
    assert_false(r.met);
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
    assert_int_equal(dmc_encoder_evaluator_create(a, &p, 64, NULL, &ev, &err), DMC_OK);
    p.seed = dmc_encoder_evaluator_seed(ev);
    p.anchor_trials = 1;
    /* the choosing run, and the columns it took */
    assert_int_equal(dmc_encoder_evaluator_run(ev, 4.0, 12.0, 24, 0, &chose, NULL, &err), DMC_OK);
    at = p;
    at.k = 4.0;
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
    at.k = 2.5;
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
    t.fixed = DMC_RD_FIX_K | DMC_RD_FIX_QB | DMC_RD_FIX_BASIS;
    assert_int_equal(dmc_optimise(a, &t, &p, &r, &err), DMC_ERROR_INVALID_ARGUMENT); /* nothing to move */
    t.fixed = DMC_RD_FIX_K | DMC_RD_FIX_QB;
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
        cmocka_unit_test(test_threads_and_allocator),
        cmocka_unit_test(test_kg_target),
        cmocka_unit_test(test_rate_target),
        cmocka_unit_test(test_exhaustive_against_optimiser),
        cmocka_unit_test(test_fixed_with_target),
        cmocka_unit_test(test_parameter_and_slope),
        cmocka_unit_test(test_evaluator_holds_geometry),
        cmocka_unit_test(test_evaluator_is_the_decoder),
        cmocka_unit_test(test_bad_targets),
    };
    return cmocka_run_group_tests_name("rdopt", tests, NULL, NULL);
}
