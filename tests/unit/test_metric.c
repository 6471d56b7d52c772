/*
 * test_metric.c - STED, KG and vertex errors against docs/METRICS.md's
 * check values and against a deliberately naive reference implementation.
 */
#include "testutil.h"

/* ---- the check values of the STED definition -------------------------------- */

static dmc_animation *load_chicken(void)
{
    char pc2[4096], obj[4096];
    dmc_animation *anim = NULL, *mesh = NULL;
    dmc_error err = {0};
    shared_path(pc2, sizeof pc2, "seq/chickenCrossing.pc2");
    shared_path(obj, sizeof obj, "seq/chickenCrossing.obj");
    assert_int_equal(dmc_read_animation(pc2, DMC_FORMAT_UNKNOWN, NULL, &anim, &err), DMC_OK);
    assert_int_equal(dmc_read_animation(obj, DMC_FORMAT_UNKNOWN, NULL, &mesh, &err), DMC_OK);
    assert_int_equal(dmc_animation_take_connectivity(anim, mesh, &err), DMC_OK);
    dmc_animation_destroy(mesh);
    return anim;
}

static void check_values(double amplitude, double sted, double spat, double temp, double kg,
                         uint32_t threads)
{
    dmc_animation *anim = load_chicken();
    const uint32_t V = dmc_animation_vertex_count(anim), F = 20;
    const float *x = dmc_animation_positions_const(anim);
    double *y = malloc((size_t)V * F * 3 * sizeof *y);
    dmc_sted_params params;
    dmc_metric *m = NULL;
    dmc_metric_result r;
    dmc_error err = {0};
    double D;
    uint32_t f, v;

    assert_non_null(y);
    dmc_sted_params_default(&params);
    params.threads = threads;
    assert_int_equal(dmc_metric_create(&params, V, F, x, DMC_FLOAT32, dmc_animation_triangles(anim),
                                       dmc_animation_triangle_count(anim), NULL, &m, &err),
                     DMC_OK);
    /* D first, from an identity evaluation, to build Y exactly as specified */
    assert_int_equal(dmc_metric_evaluate(m, x, DMC_FLOAT32, &r, &err), DMC_OK);
    D = r.diameter;
    assert_true(fabs(D - 1.95708055) < 5e-9);
    assert_true(r.sted == 0.0 && r.kg == 0.0 && r.max_error == 0.0);
    for (f = 0; f < F; f++)
        for (v = 0; v < V; v++) {
            size_t b = ((size_t)f * V + v) * 3;
            y[b] = (double)x[b] + amplitude * D * sin(1.7 * v + 0.3 * f);
            y[b + 1] = (double)x[b + 1] + amplitude * D * cos(2.3 * v + 0.1 * f);
            y[b + 2] = (double)x[b + 2] + amplitude * D * sin(0.7 * v - 0.2 * f);
        }
    assert_int_equal(dmc_metric_evaluate(m, y, DMC_FLOAT64, &r, &err), DMC_OK);
    print_message("a=%g threads=%u: STED %.17g spat %.17g temp %.17g KG %.12g\n", amplitude,
                  threads, r.sted, r.sted_spat, r.sted_temp, r.kg);
    assert_rel_close(r.sted, sted, 1e-9);
    assert_rel_close(r.sted_spat, spat, 1e-9);
    assert_rel_close(r.sted_temp, temp, 1e-9);
    assert_rel_close(r.kg, kg, 1e-9);
    dmc_metric_destroy(m);
    dmc_animation_destroy(anim);
    free(y);
}

static void test_check_values_small(void **state)
{
    (void)state;
    check_values(1e-4, 0.009224511719905291, 0.009224511717395722, 0.0023531526331578593,
                 0.0378313817, 1);
}

static void test_check_values_large(void **state)
{
    (void)state;
    check_values(1e-3, 0.09951683383347719, 0.09951683378074057, 0.03543098148860688,
                 0.378313817, 1);
}

static void test_check_values_threads(void **state)
{
    (void)state;
    check_values(1e-3, 0.09951683383347719, 0.09951683378074057, 0.03543098148860688,
                 0.378313817, 3);
}

/* ---- a naive reference, written straight from the definition ---------------- */

typedef struct ref_mesh {
    uint32_t V, F, T;
    const double *x, *y;
    const uint32_t *tri;
} ref_mesh;

static int ref_adjacent(const ref_mesh *m, uint32_t a, uint32_t b)
{
    uint32_t t;
    int k;
    for (t = 0; t < m->T; t++)
        for (k = 0; k < 3; k++) {
            uint32_t p = m->tri[3 * t + k], q = m->tri[3 * t + (k + 1) % 3];
            if ((p == a && q == b) || (p == b && q == a))
                return 1;
        }
    return 0;
}

static double ref_len(const double *p, uint32_t V, uint32_t f, uint32_t a, uint32_t b)
{
    const double *u = p + ((size_t)f * V + a) * 3, *w = p + ((size_t)f * V + b) * 3;
    return sqrt((u[0] - w[0]) * (u[0] - w[0]) + (u[1] - w[1]) * (u[1] - w[1]) +
                (u[2] - w[2]) * (u[2] - w[2]));
}

static void reference_sted(const ref_mesh *m, uint32_t width, double dt, uint32_t ws, double c,
                           double *sted, double *spat_out, double *temp_out)
{
    uint32_t V = m->V, F = m->F, v, f, a, b, i, j;
    unsigned char *in_set = malloc(V), *grow = malloc(V);
    double D = 0.0, spat = 0.0, temp = 0.0;

    for (i = 0; i < V; i++)
        for (j = 0; j < V; j++) {
            double d = ref_len(m->x, V, 0, i, j);
            if (d > D)
                D = d;
        }
    for (v = 0; v < V; v++) {
        uint32_t step;
        memset(in_set, 0, V);
        in_set[v] = 1;
        for (step = 0; step < width; step++) {
            memcpy(grow, in_set, V);
            for (a = 0; a < V; a++)
                if (in_set[a])
                    for (b = 0; b < V; b++)
                        if (ref_adjacent(m, a, b))
                            grow[b] = 1;
            memcpy(in_set, grow, V);
        }
        for (f = 0; f < F; f++) {
            double W = 0, WD = 0, var = 0, mu;
            for (a = 0; a < V; a++)
                for (b = a + 1; b < V; b++)
                    if ((in_set[a] || in_set[b]) && ref_adjacent(m, a, b)) {
                        double l = ref_len(m->x, V, f, a, b), l2 = ref_len(m->y, V, f, a, b);
                        double d = l > 0 ? (l - l2) / l : 0;
                        W += l;
                        WD += l * d;
                    }
            if (W == 0)
                continue;
            mu = WD / W;
            for (a = 0; a < V; a++)
                for (b = a + 1; b < V; b++)
                    if ((in_set[a] || in_set[b]) && ref_adjacent(m, a, b)) {
                        double l = ref_len(m->x, V, f, a, b), l2 = ref_len(m->y, V, f, a, b);
                        double d = l > 0 ? (l - l2) / l : 0;
                        var += l * (d - mu) * (d - mu);
                    }
            spat += sqrt(var / W);
        }
    }
    spat /= (double)V * F;
    for (v = 0; v < V && F > 1; v++)
        for (f = 1; f < F; f++) {
            double L, L2, A = 0;
            int g, n = 0;
            const double *p0 = m->x + ((size_t)(f - 1) * V + v) * 3, *p1 = m->x + ((size_t)f * V + v) * 3;
            const double *q0 = m->y + ((size_t)(f - 1) * V + v) * 3, *q1 = m->y + ((size_t)f * V + v) * 3;
            double dx = (p1[0] - p0[0]) / D, dy = (p1[1] - p0[1]) / D, dz = (p1[2] - p0[2]) / D;
            double ex = (q1[0] - q0[0]) / D, ey = (q1[1] - q0[1]) / D, ez = (q1[2] - q0[2]) / D;
            L = sqrt(dx * dx + dy * dy + dz * dz + dt * dt);
            L2 = sqrt(ex * ex + ey * ey + ez * ez + dt * dt);
            for (g = (int)f - (int)ws + 1; g <= (int)(f + ws); g++) {
                const double *r0, *r1;
                if (g < 1 || g > (int)F - 1)
                    continue;
                r0 = m->x + ((size_t)(g - 1) * V + v) * 3;
                r1 = m->x + ((size_t)g * V + v) * 3;
                dx = (r1[0] - r0[0]) / D; dy = (r1[1] - r0[1]) / D; dz = (r1[2] - r0[2]) / D;
                A += sqrt(dx * dx + dy * dy + dz * dz + dt * dt);
                n++;
            }
            temp += fabs(L2 - L) / (A / n);
        }
    if (F > 1)
        temp /= (double)V * (F - 1);
    *spat_out = spat;
    *temp_out = temp;
    *sted = sqrt(spat * spat + c * c * temp * temp);
    free(in_set);
    free(grow);
}

/* A bent, moving grid of nx * ny vertices (two triangles a cell), plus a
 * distorted copy that mixes noise with a smooth warp. */
static void make_grid(uint32_t nx, uint32_t ny, uint32_t F, double **x, double **y, uint32_t **tri,
                      uint32_t *T)
{
    uint32_t V = nx * ny, i, j, f, t = 0;
    *x = malloc((size_t)V * F * 3 * sizeof **x);
    *y = malloc((size_t)V * F * 3 * sizeof **y);
    *tri = malloc((size_t)(nx - 1) * (ny - 1) * 6 * sizeof **tri);
    for (f = 0; f < F; f++)
        for (j = 0; j < ny; j++)
            for (i = 0; i < nx; i++) {
                size_t b = ((size_t)f * V + j * nx + i) * 3;
                double u = i * 0.1, w = j * 0.13, ph = 0.2 * f;
                (*x)[b] = u + 0.05 * sin(ph + w);
                (*x)[b + 1] = w + 0.02 * f;
                (*x)[b + 2] = 0.1 * sin(3 * u + ph) * cos(2 * w);
                (*y)[b] = (*x)[b] + 0.003 * sin(12.9898 * (b + 1));
                (*y)[b + 1] = (*x)[b + 1] + 0.002 * cos(78.233 * (b + 1)) + 0.001 * u;
                (*y)[b + 2] = (*x)[b + 2] + 0.004 * sin(0.5 * i + 0.3 * f);
            }
    for (j = 0; j + 1 < ny; j++)
        for (i = 0; i + 1 < nx; i++) {
            uint32_t a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
            uint32_t *p = *tri + 6 * t++;
            p[0] = a; p[1] = b; p[2] = d;
            p[3] = a; p[4] = d; p[5] = c;
        }
    *T = t * 2;
}

static void compare_with_reference(uint32_t width, uint32_t ws, double dt, double c, uint32_t F,
                                   uint32_t threads)
{
    uint32_t nx = 7, ny = 6, T, V = 42;
    double *x, *y, sted, spat, temp;
    uint32_t *tri;
    ref_mesh rm;
    dmc_sted_params p;
    dmc_metric *m = NULL;
    dmc_metric_result r;
    dmc_error err = {0};

    make_grid(nx, ny, F, &x, &y, &tri, &T);
    rm.V = V; rm.F = F; rm.T = T; rm.x = x; rm.y = y; rm.tri = tri;
    reference_sted(&rm, width, dt, ws, c, &sted, &spat, &temp);
    p.width = width; p.window = ws; p.dt = dt; p.c = c; p.threads = threads;
    assert_int_equal(dmc_metric_create(&p, V, F, x, DMC_FLOAT64, tri, T, NULL, &m, &err), DMC_OK);
    assert_int_equal(dmc_metric_evaluate(m, y, DMC_FLOAT64, &r, &err), DMC_OK);
    assert_rel_close(r.sted_spat, spat, 1e-12);
    if (F > 1)
        assert_rel_close(r.sted_temp, temp, 1e-12);
    else
        assert_true(r.sted_temp == 0.0);
    assert_rel_close(r.sted, sted, 1e-12);
    dmc_metric_destroy(m);
    free(x);
    free(y);
    free(tri);
}

static void test_reference_defaults(void **state)
{
    (void)state;
    compare_with_reference(1, 5, 0.0003, 9.144e-05, 13, 1);
}

static void test_reference_parameters(void **state)
{
    (void)state;
    /* every parameter is honoured: other widths, windows, dt, c */
    compare_with_reference(2, 2, 0.01, 0.5, 9, 1);
    compare_with_reference(3, 7, 0.1, 2.0, 4, 1);
    compare_with_reference(1, 1, 0.001, 1.0, 2, 1);
}

static void test_reference_frames_and_threads(void **state)
{
    (void)state;
    compare_with_reference(1, 5, 0.0003, 9.144e-05, 1, 1);  /* one frame: no temporal part */
    compare_with_reference(1, 5, 0.0003, 9.144e-05, 23, 2);
    compare_with_reference(1, 3, 0.002, 0.7, 23, 5);
    compare_with_reference(2, 6, 0.002, 0.7, 11, 11);
}

static void test_kg_and_vertex_errors(void **state)
{
    /* two triangles; frame-constant offsets make every value hand-checkable */
    const uint32_t tri[6] = {0, 1, 2, 0, 2, 3};
    const float x[2 * 4 * 3] = {0, 0, 0, 2, 0, 0, 2, 2, 0, 0, 2, 0,
                                0, 0, 1, 2, 0, 1, 2, 2, 1, 0, 2, 1};
    float y[24];
    dmc_metric *m = NULL;
    dmc_metric_result r;
    dmc_error err = {0};
    int i;
    (void)state;
    memcpy(y, x, sizeof y);
    y[0] += 0.3f; /* vertex 0, frame 0, moved by 0.3 in x */
    assert_int_equal(dmc_metric_create(NULL, 4, 2, x, DMC_FLOAT32, tri, 2, NULL, &m, &err), DMC_OK);
    assert_int_equal(dmc_metric_evaluate(m, y, DMC_FLOAT32, &r, &err), DMC_OK);
    /* D = diagonal of the 2x2 square; spread: 8 vertices at distance sqrt(2) */
    assert_rel_close(r.diameter, sqrt(8.0), 1e-15);
    assert_rel_close(r.kg, 100.0 * (double)0.3f / sqrt(16.0), 1e-7);
    assert_rel_close(r.max_error, (double)0.3f / sqrt(8.0), 1e-7);
    assert_rel_close(r.rms_error, sqrt((double)0.3f * 0.3f / 8.0) / sqrt(8.0), 1e-7);
    assert_true(r.sted > 0.0);
    /* a pure translation of every frame changes no edge: spatial part 0 */
    for (i = 0; i < 24; i++)
        y[i] = x[i] + (i % 3 == 1 ? 0.5f : 0.0f);
    assert_int_equal(dmc_metric_evaluate(m, y, DMC_FLOAT32, &r, &err), DMC_OK);
    assert_true(r.sted_spat == 0.0);
    assert_true(r.kg > 0.0);
    dmc_metric_destroy(m);
}

static void test_metric_errors(void **state)
{
    const uint32_t tri[3] = {0, 1, 2}, bad_tri[3] = {0, 1, 3};
    float x[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0}, y[9], same[9] = {0};
    dmc_sted_params p;
    dmc_metric *m = NULL;
    dmc_metric_result r;
    dmc_error err = {0};
    (void)state;
    memcpy(y, x, sizeof y);
    assert_int_equal(dmc_metric_create(NULL, 3, 1, x, DMC_FLOAT32, bad_tri, 1, NULL, &m, &err),
                     DMC_ERROR_BAD_DATA);
    assert_null(m);
    assert_non_null(strstr(err.message, "vertex 3"));
    assert_int_equal(dmc_metric_create(NULL, 3, 1, x, DMC_FLOAT32, tri, 0, NULL, &m, &err),
                     DMC_ERROR_BAD_DATA);
    assert_int_equal(dmc_metric_create(NULL, 3, 1, same, DMC_FLOAT32, tri, 1, NULL, &m, &err),
                     DMC_ERROR_BAD_DATA);
    assert_non_null(strstr(err.message, "diameter"));
    dmc_sted_params_default(&p);
    p.width = 0;
    assert_int_equal(dmc_metric_create(&p, 3, 1, x, DMC_FLOAT32, tri, 1, NULL, &m, &err),
                     DMC_ERROR_INVALID_ARGUMENT);
    dmc_sted_params_default(&p);
    p.dt = -1;
    assert_int_equal(dmc_metric_create(&p, 3, 1, x, DMC_FLOAT32, tri, 1, NULL, &m, &err),
                     DMC_ERROR_INVALID_ARGUMENT);
    x[4] = NAN;
    assert_int_equal(dmc_metric_create(NULL, 3, 1, x, DMC_FLOAT32, tri, 1, NULL, &m, &err),
                     DMC_ERROR_BAD_DATA);
    x[4] = 0;
    assert_int_equal(dmc_metric_create(NULL, 3, 1, x, DMC_FLOAT32, tri, 1, NULL, &m, &err), DMC_OK);
    y[7] = INFINITY;
    assert_int_equal(dmc_metric_evaluate(m, y, DMC_FLOAT32, &r, &err), DMC_ERROR_BAD_DATA);
    assert_non_null(strstr(err.message, "vertex 2"));
    dmc_metric_destroy(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_check_values_small),
        cmocka_unit_test(test_check_values_large),
        cmocka_unit_test(test_check_values_threads),
        cmocka_unit_test(test_reference_defaults),
        cmocka_unit_test(test_reference_parameters),
        cmocka_unit_test(test_reference_frames_and_threads),
        cmocka_unit_test(test_kg_and_vertex_errors),
        cmocka_unit_test(test_metric_errors),
    };
    return cmocka_run_group_tests_name("metric", tests, NULL, NULL);
}
