/*
 * test_threads.c - dmc_encoder_params.threads: the encoder's threads (the
 * PCA projection by blocks of vertices, the quantisers and the decoder's
 * solves by basis columns, the anchor trials, the geometric stage's
 * candidates, the step exponents by blocks of vertices) give the same bytes for any thread count, in
 * every mode, and the optimiser the same answer.
 */
#include "testutil.h"

#include <math.h>
#include <unistd.h>

/* A rippling grid of nx x ny vertices (more than one projection block,
 * DMC_PCA_BLOCK = 1024, when nx ny > 1024), F frames. */
static dmc_animation *make_grid(uint32_t nx, uint32_t ny, uint32_t F)
{
    uint32_t V = nx * ny, i, j, f, t = 0;
    uint32_t *tris = malloc((size_t)(nx - 1) * (ny - 1) * 6 * sizeof *tris);
    dmc_animation *a = NULL;
    dmc_error err = {0};
    float *p;
    assert_non_null(tris);
    assert_int_equal(dmc_animation_create(V, F, NULL, &a, &err), DMC_OK);
    p = dmc_animation_positions(a);
    for (f = 0; f < F; f++)
        for (j = 0; j < ny; j++)
            for (i = 0; i < nx; i++) {
                float *q = p + ((size_t)f * V + j * nx + i) * 3;
                q[0] = (float)i * 0.1f + 0.01f * (float)sin(0.2 * f + j);
                q[1] = (float)j * 0.1f;
                q[2] = 0.2f * (float)sin(0.5 * i + 0.15 * f) * (float)cos(0.3 * j - 0.1 * f) +
                       0.05f * (float)sin(0.07 * i * j + 0.2 * f);
            }
    for (j = 0; j + 1 < ny; j++)
        for (i = 0; i + 1 < nx; i++) {
            uint32_t v = j * nx + i;
            uint32_t tri[6] = {v, v + 1, v + nx + 1, v, v + nx + 1, v + nx};
            memcpy(tris + 6 * t++, tri, sizeof tri);
        }
    assert_int_equal(dmc_animation_set_triangles(a, tris, 2 * t, &err), DMC_OK);
    free(tris);
    return a;
}

static const uint32_t thread_counts[] = {0, 2, 3, 5, 64, 1000};

/* Encodes a with p at one thread, then at every count of thread_counts:
 * the same bytes. */
static void assert_same_bytes(const dmc_animation *a, dmc_encoder_params p, const char *what)
{
    size_t size = 0, size_t1 = 0, i;
    uint8_t *one, *bytes;
    p.threads = 1;
    one = encode_bytes(a, &p, &size_t1);
    for (i = 0; i < sizeof thread_counts / sizeof *thread_counts; i++) {
        p.threads = thread_counts[i];
        bytes = encode_bytes(a, &p, &size);
        print_message("%s, %u threads: %zu bytes\n", what, p.threads, size);
        assert_int_equal(size, size_t1);
        assert_memory_equal(bytes, one, size);
        dmc_buffer_free(NULL, bytes);
    }
    dmc_buffer_free(NULL, one);
}

static void test_laplacian_default(void **state)
{
    dmc_animation *a = make_grid(48, 40, 45);
    dmc_encoder_params p;
    (void)state;
    dmc_encoder_params_default(&p);
    assert_int_equal(p.threads, 0);
    p.segment_frames = 20; /* three segments */
    assert_same_bytes(a, p, "laplacian, automatic geometry columns");
    p.geometry_columns = 0;
    p.step_adapt = 0.0; /* KG's steps: no vertex steps, eigenvalue basis steps */
    assert_same_bytes(a, p, "laplacian, Tutte weights, one step");
    p.geometry_columns = 3;
    p.basis_count = 7; /* an odd count of columns to share out */
    p.anchor_trials = 1;
    assert_same_bytes(a, p, "laplacian, 3 geometry columns, B 7");
    dmc_animation_destroy(a);
}

/* One segment: the chosen anchor trial's factor kept as Tutte's, the
 * geometric stage's candidates for the first C coded at once (each with a
 * factor of its own) and the last refactored into Tutte's own: the bytes
 * of one thread. */
static void test_geometric_stage(void **state)
{
    dmc_animation *a = make_grid(48, 40, 45);
    dmc_encoder_params p;
    (void)state;
    dmc_encoder_params_default(&p);
    assert_same_bytes(a, p, "laplacian, one segment, automatic geometry columns");
    p.anchor_trials = 3; /* rounds of 2 and 1 trials on 2 threads */
    assert_same_bytes(a, p, "laplacian, one segment, 3 anchor trials");
    dmc_animation_destroy(a);
}

/* The anchor trials run at once (up to `threads`, each with its own
 * arrays and factor): the seed chosen, and so the bytes, of one thread,
 * whether the trials share the threads evenly or not; and the step
 * exponents by blocks of vertices (more than one block, STEP_BLOCK =
 * 2048, at 64 x 40). */
static void test_anchor_trials(void **state)
{
    dmc_animation *a = make_grid(64, 40, 24);
    dmc_encoder_params p;
    size_t size1 = 0, size = 0;
    uint8_t *one, *bytes;
    uint32_t trials[] = {4, 3, 2}, i;
    (void)state;
    dmc_encoder_params_default(&p);
    p.basis_count = 12;
    for (i = 0; i < sizeof trials / sizeof *trials; i++) {
        p.anchor_trials = trials[i];
        p.threads = 1;
        one = encode_bytes(a, &p, &size1);
        p.threads = 3;
        bytes = encode_bytes(a, &p, &size);
        print_message("%u anchor trials, 3 threads: %zu bytes\n", trials[i], size);
        assert_int_equal(size, size1);
        assert_memory_equal(bytes, one, size);
        dmc_buffer_free(NULL, bytes);
        p.threads = 2;
        bytes = encode_bytes(a, &p, &size);
        assert_int_equal(size, size1);
        assert_memory_equal(bytes, one, size);
        dmc_buffer_free(NULL, bytes);
        dmc_buffer_free(NULL, one);
    }
    dmc_animation_destroy(a);
}

static void test_coddyc(void **state)
{
    dmc_animation *a = make_grid(40, 33, 30);
    dmc_encoder_params p;
    (void)state;
    dmc_encoder_params_default(&p);
    p.mode = DMC_MODE_CODDYC;
    assert_same_bytes(a, p, "coddyc");
    dmc_animation_destroy(a);
}

/* The optimiser's invocations (the evaluator's projections and solves)
 * reach the same answer with the encoder's threads. */
static void test_optimise(void **state)
{
    dmc_animation *a = make_grid(36, 32, 24);
    dmc_encoder_params p1, p2;
    dmc_rd_target t;
    dmc_rd_result r1, r2;
    dmc_error err = {0};
    (void)state;
    dmc_encoder_params_default(&p1);
    dmc_rd_target_default(&t);
    t.value = 0.02;
    t.max_iterations = 3;
    p1.basis_count = 16;
    p2 = p1;
    p1.threads = 1;
    p2.threads = 3;
    assert_int_equal(dmc_optimise(a, &t, &p1, &r1, &err), DMC_OK);
    assert_int_equal(dmc_optimise(a, &t, &p2, &r2, &err), DMC_OK);
    assert_true(p1.k == p2.k && p1.qb == p2.qb);
    assert_int_equal(p1.basis_count, p2.basis_count);
    assert_true(r1.rate == r2.rate && r1.distortion == r2.distortion);
    assert_int_equal(r1.invocations, r2.invocations);
    dmc_animation_destroy(a);
}

/* A shared sequence (skipped without ../shared/data). */
static void test_shared_sequence(void **state)
{
    char path[4096];
    dmc_animation *a;
    dmc_encoder_params p;
    (void)state;
    shared_path(path, sizeof path, "seq/chickenCrossing.pc2");
    if (access(path, R_OK) != 0) {
        skip();
        return;
    }
    a = load_shared_sequence("chickenCrossing");
    dmc_encoder_params_default(&p);
    assert_same_bytes(a, p, "chickenCrossing");
    dmc_animation_destroy(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_laplacian_default),
        cmocka_unit_test(test_geometric_stage),
        cmocka_unit_test(test_anchor_trials),
        cmocka_unit_test(test_coddyc),
        cmocka_unit_test(test_optimise),
        cmocka_unit_test(test_shared_sequence),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
