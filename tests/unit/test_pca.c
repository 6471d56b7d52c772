/*
 * test_pca.c - the PCA of the trajectories (c/enc/pca.c): the Gram matrix
 * summed over blocks of vertices, as big inputs take it, against one sum.
 */
#include "testutil.h"

#include "laplacian.h"
#include "pca.h"

#include <math.h>

static dmc_alloc al; /* the library's default allocator, set up in main */

/* V vertices over F frames: a few smooth motions of a random cloud. */
static float *trajectories(uint32_t V, uint32_t F)
{
    float *p = malloc((size_t)V * F * 3 * sizeof *p);
    uint64_t seed = 11;
    uint32_t v, f, a;
    double *base = malloc((size_t)V * 3 * sizeof *base);
    for (v = 0; v < 3 * V; v++)
        base[v] = (double)(dmc_splitmix64(&seed) >> 11) / 9007199254740992.0;
    for (f = 0; f < F; f++)
        for (v = 0; v < V; v++)
            for (a = 0; a < 3; a++) {
                double x = base[3 * v + a], t = (double)f / F;
                p[((size_t)f * V + v) * 3 + a] =
                    (float)(x + 0.3 * sin(6.0 * t + 4.0 * x) + 0.1 * t * base[3 * v + (a + 1) % 3] + 0.02 * cos(17.0 * t * x));
            }
    free(base);
    return p;
}

/* Blocks of 64 and 100 vertices give the one sum's mean bit for bit and
 * its eigenvalues and basis to rounding; a block of V or more is the one
 * sum exactly. */
static void test_blocked_gram(void **state)
{
    uint32_t V = 500, F = 20, blocks[2] = {64, 100}, k, j, i;
    float *p = trajectories(V, F);
    dmc_pca_input in = {p, V, 0, F, NULL, 0};
    dmc_pca whole, part;
    dmc_error err = {0};
    (void)state;
    assert_int_equal(dmc_pca_compute(&al, &in, 12, &whole, &err), DMC_OK);
    assert_int_equal(whole.basis_count, 12);
    for (k = 0; k < 2; k++) {
        double worst = 0.0, eworst = 0.0;
        in.gram_block = blocks[k];
        assert_int_equal(dmc_pca_compute(&al, &in, 12, &part, &err), DMC_OK);
        assert_int_equal(part.basis_count, whole.basis_count);
        assert_memory_equal(part.mean, whole.mean, 3 * F * sizeof *part.mean);
        for (j = 0; j < part.basis_count; j++) {
            double e = fabs(part.eigenvalues[j] - whole.eigenvalues[j]) / whole.eigenvalues[0];
            eworst = e > eworst ? e : eworst;
            for (i = 0; i < 3 * F; i++) {
                double d = fabs(part.basis[(size_t)j * 3 * F + i] - whole.basis[(size_t)j * 3 * F + i]);
                worst = d > worst ? d : worst;
            }
        }
        assert_true(eworst < 1e-12);
        assert_true(worst < 1e-8);
        dmc_pca_free(&al, &part);
    }
    in.gram_block = V;
    assert_int_equal(dmc_pca_compute(&al, &in, 12, &part, &err), DMC_OK);
    assert_memory_equal(part.basis, whole.basis, (size_t)12 * 3 * F * sizeof *part.basis);
    assert_memory_equal(part.eigenvalues, whole.eigenvalues, 12 * sizeof *part.eigenvalues);
    dmc_pca_free(&al, &part);
    dmc_pca_free(&al, &whole);
    free(p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_blocked_gram),
    };
    dmc_alloc_init(&al, NULL);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
