/*
 * test_targets.c - the optimiser's answers to `dmcenc --sted 0.02` on the
 * shared sequences, Laplacian and Coddyc, pinned: README.md and
 * docs/BENCHMARKS.md ("Encoding to a target") quote them, and the
 * Laplacian's saving against Coddyc is the codec's headline figure.
 *
 * Each answer meets the target within the tolerance (0.5%, from below at
 * most 5 tolerances: the polish lands near it), its rate is the pinned
 * one within the tolerance, and the average saving against Coddyc at
 * least 35.5%. Measured with OPENBLAS_NUM_THREADS=1 (set by
 * tests/run.sh; dmc_encode's bytes depend on the BLAS thread count).
 * About two minutes at -O3: the sanitizer flavour of `make test` leaves
 * this suite out (Makefile, UNIT_TESTS).
 */
#include "testutil.h"

typedef struct answer {
    const char *sequence;
    double laplacian, coddyc; /* bpfv at STED 0.02 */
} answer;

static const answer answers[] = {
    {"chickenCrossing", 0.457888, 0.680495},
    {"pdance", 0.28257, 0.493333},
    {"pcow", 1.43367, 1.99394},
    {"horse-gallop", 1.08425, 1.85824},
};

/* the savings the sequence tests measured, for the average */
static double saving[4];
static int measured;

static double optimise(const dmc_animation *a, dmc_mode mode, double pinned)
{
    dmc_encoder_params p;
    dmc_rd_target t;
    dmc_rd_result r;
    dmc_error err = {0};
    dmc_encoder_params_default(&p);
    p.mode = mode;
    dmc_rd_target_default(&t);
    t.value = 0.02;
    if (dmc_optimise(a, &t, &p, &r, &err) != DMC_OK)
        fail_msg("dmc_optimise: %s", err.message);
    print_message("  %s: -b %u -k %.3f --qb %.3f -> %.6g bpfv, STED %.6g, %u invocations (pinned %.6g)\n",
                  mode == DMC_MODE_CODDYC ? "coddyc" : "laplacian", p.basis_count, p.k, p.qb, r.rate,
                  r.distortion, r.invocations, pinned);
    assert_true(r.met);
    assert_true(r.distortion <= 0.02 * (1 + t.tolerance));
    assert_true(r.distortion >= 0.02 * (1 - 5 * t.tolerance));
    assert_rel_close(r.rate, pinned, t.tolerance);
    return r.rate;
}

static void check(size_t k)
{
    const answer *ans = &answers[k];
    dmc_animation *a = load_shared_sequence(ans->sequence);
    double lap, cod;
    print_message("%s, STED 0.02:\n", ans->sequence);
    lap = optimise(a, DMC_MODE_LAPLACIAN, ans->laplacian);
    cod = optimise(a, DMC_MODE_CODDYC, ans->coddyc);
    saving[k] = 1 - lap / cod;
    measured++;
    print_message("  Laplacian saves %.2f%%\n", 100 * saving[k]);
    dmc_animation_destroy(a);
}

static void test_chicken_crossing(void **state)
{
    (void)state;
    check(0);
}

static void test_pdance(void **state)
{
    (void)state;
    check(1);
}

static void test_pcow(void **state)
{
    (void)state;
    check(2);
}

static void test_horse_gallop(void **state)
{
    (void)state;
    check(3);
}

/* The headline: the Laplacian's average saving against Coddyc over the
 * four sequences, from the answers the tests above measured (the pinned
 * rates give 35.7%, docs/BENCHMARKS.md). */
static void test_average_saving(void **state)
{
    double sum = 0;
    size_t k;
    (void)state;
    assert_int_equal(measured, 4);
    for (k = 0; k < 4; k++)
        sum += saving[k];
    print_message("average saving: %.2f%%\n", 100 * sum / 4);
    assert_true(sum / 4 >= 0.355);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_chicken_crossing),
        cmocka_unit_test(test_pdance),
        cmocka_unit_test(test_pcow),
        cmocka_unit_test(test_horse_gallop),
        cmocka_unit_test(test_average_saving),
    };
    return cmocka_run_group_tests_name("targets", tests, NULL, NULL);
}
