/*
 * test_diameter.c - the exact diameter against brute force.
 */
#include "testutil.h"
#include "diameter.h"

static double brute_force(const double *p, uint32_t n)
{
    double best = 0.0;
    uint32_t i, j;
    for (i = 0; i < n; i++)
        for (j = i + 1; j < n; j++) {
            double dx = p[3 * i] - p[3 * j], dy = p[3 * i + 1] - p[3 * j + 1], dz = p[3 * i + 2] - p[3 * j + 2];
            double d = dx * dx + dy * dy + dz * dz;
            if (d > best)
                best = d;
        }
    return sqrt(best);
}

static uint64_t rng_state = 88172645463325252ull;
static double uniform(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}

static void check(const double *p, uint32_t n)
{
    double d = -1.0;
    dmc_error err = {0};
    assert_int_equal(dmc_point_diameter(p, n, NULL, &d, &err), DMC_OK);
    /* exact: the same double as the all-pairs maximum */
    assert_true(d == brute_force(p, n));
}

static void test_random_clouds(void **state)
{
    uint32_t sizes[] = {2, 3, 7, 9, 50, 333, 2000};
    uint32_t s, i;
    (void)state;
    for (s = 0; s < sizeof sizes / sizeof *sizes; s++) {
        double *p = malloc(sizes[s] * 3 * sizeof *p);
        for (i = 0; i < 3 * sizes[s]; i++)
            p[i] = uniform() * (i % 3 == 0 ? 5.0 : 1.0) - 0.5; /* elongated box */
        check(p, sizes[s]);
        free(p);
    }
}

static void test_sphere_and_degenerate(void **state)
{
    /* points on a sphere: every point is extreme, the hardest case for pruning */
    uint32_t n = 3000, i;
    double *p = malloc(n * 3 * sizeof *p);
    (void)state;
    for (i = 0; i < n; i++) {
        double z = 2.0 * uniform() - 1.0, t = 6.283185307179586 * uniform(), r = sqrt(1 - z * z);
        p[3 * i] = r * cos(t);
        p[3 * i + 1] = r * sin(t);
        p[3 * i + 2] = z;
    }
    check(p, n);
    /* all points equal, collinear points, duplicates */
    for (i = 0; i < 3 * n; i++)
        p[i] = 1.25;
    check(p, n);
    for (i = 0; i < n; i++) {
        p[3 * i] = (double)(i % 17);
        p[3 * i + 1] = 2.0 * (double)(i % 17);
        p[3 * i + 2] = -1.0;
    }
    check(p, n);
    free(p);
}

static void test_small_and_bad_input(void **state)
{
    double one[3] = {1, 2, 3}, d = -1, bad[6] = {0, 0, 0, 1, NAN, 0};
    dmc_error err = {0};
    (void)state;
    assert_int_equal(dmc_point_diameter(one, 1, NULL, &d, &err), DMC_OK);
    assert_true(d == 0.0);
    assert_int_equal(dmc_point_diameter(NULL, 0, NULL, &d, &err), DMC_OK);
    assert_true(d == 0.0);
    assert_int_equal(dmc_point_diameter(bad, 2, NULL, &d, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_int_equal(dmc_point_diameter(one, 1, NULL, NULL, &err), DMC_ERROR_INVALID_ARGUMENT);
}

static void test_shared_meshes(void **state)
{
    const char *names[] = {"seq/chickenCrossing.obj", "seq/pcow.obj", "seq/pdance.obj",
                           "seq/horse-gallop.obj"};
    size_t k;
    (void)state;
    for (k = 0; k < sizeof names / sizeof *names; k++) {
        char path[4096];
        dmc_animation *a = NULL;
        dmc_error err = {0};
        uint32_t V, i;
        double *p;
        shared_path(path, sizeof path, names[k]);
        assert_int_equal(dmc_read_animation(path, DMC_FORMAT_UNKNOWN, NULL, &a, &err), DMC_OK);
        V = dmc_animation_vertex_count(a);
        p = malloc((size_t)V * 3 * sizeof *p);
        for (i = 0; i < 3 * V; i++)
            p[i] = dmc_animation_positions_const(a)[i];
        check(p, V);
        free(p);
        dmc_animation_destroy(a);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random_clouds),
        cmocka_unit_test(test_sphere_and_degenerate),
        cmocka_unit_test(test_small_and_bad_input),
        cmocka_unit_test(test_shared_meshes),
    };
    return cmocka_run_group_tests_name("diameter", tests, NULL, NULL);
}
