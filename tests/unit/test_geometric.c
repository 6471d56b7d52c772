/*
 * test_geometric.c - the geometric weights (c/dec/geometric.c) and the weighted
 * Laplacian (c/dec/laplacian.c): linear precision on irregular planar and
 * curved meshes where Tutte's weights have none, the blend and its tripling
 * in weakly anchored components, the fallbacks, the weighted normal matrix
 * against a dense L~^T L~, and the stage frame's arithmetic.
 */
#include "testutil.h"

#include "geometric.h"
#include "anchors.h"

/* An nx x ny grid of triangles over [0, 1]^2, interior points jittered (so
 * Tutte's weights lose linear precision), lifted to z = curve (x^2 + y^2). */
typedef struct mesh {
    uint32_t V, T, *tris;
    float *pos;
} mesh;

static dmc_alloc al; /* the library's default allocator, set up in main */

static mesh jittered_grid(uint32_t nx, uint32_t ny, double curve)
{
    mesh m;
    uint32_t x, y, t = 0;
    uint64_t state = 7;
    m.V = nx * ny;
    m.T = 2 * (nx - 1) * (ny - 1);
    m.pos = malloc((size_t)m.V * 3 * sizeof *m.pos);
    m.tris = malloc((size_t)m.T * 3 * sizeof *m.tris);
    assert_true(m.pos && m.tris);
    for (y = 0; y < ny; y++)
        for (x = 0; x < nx; x++) {
            double px = (double)x / (nx - 1), py = (double)y / (ny - 1);
            if (x > 0 && y > 0 && x + 1 < nx && y + 1 < ny) {
                px += 0.3 / (nx - 1) * ((double)(dmc_splitmix64(&state) % 1000) / 1000.0 - 0.5);
                py += 0.3 / (ny - 1) * ((double)(dmc_splitmix64(&state) % 1000) / 1000.0 - 0.5);
            }
            m.pos[3 * (y * nx + x) + 0] = (float)px;
            m.pos[3 * (y * nx + x) + 1] = (float)py;
            m.pos[3 * (y * nx + x) + 2] = (float)(curve * (px * px + py * py));
        }
    for (y = 0; y + 1 < ny; y++)
        for (x = 0; x + 1 < nx; x++) {
            uint32_t a = y * nx + x, b = a + 1, c = a + nx, d = c + 1;
            m.tris[t++] = a; m.tris[t++] = b; m.tris[t++] = d;
            m.tris[t++] = a; m.tris[t++] = d; m.tris[t++] = c;
        }
    return m;
}

static void mesh_free(mesh *m)
{
    free(m->pos);
    free(m->tris);
}

/* |sum_k w_k (p_u - p_i)| over the x and y axes: 0 with linear precision. */
static double planar_residual(const dmc_laplacian *lap, const double *w, const float *pos, uint32_t i)
{
    double r[2] = {0, 0};
    uint32_t k, a;
    for (k = lap->offsets[i]; k < lap->offsets[i + 1]; k++)
        for (a = 0; a < 2; a++)
            r[a] += w[k] * ((double)pos[3 * lap->neighbours[k] + a] - (double)pos[3 * i + a]);
    return fabs(r[0]) + fabs(r[1]);
}

static int interior(uint32_t i, uint32_t nx, uint32_t ny)
{
    uint32_t x = i % nx, y = i / nx;
    return x > 0 && y > 0 && x + 1 < nx && y + 1 < ny;
}

/* The encoder's way to a Laplacian: neighbours, then placed anchors. */
static dmc_status build_placed(uint32_t V, const uint32_t *tris, uint32_t T, uint32_t anchors, uint64_t seed,
                               dmc_laplacian *lap, dmc_error *err)
{
    dmc_laplacian mesh;
    uint32_t *list = NULL, count = 0;
    dmc_status st = dmc_laplacian_build(&al, V, tris, T, 0, NULL, 0, &mesh, err);
    if (st == DMC_OK)
        st = dmc_anchors_place(&al, &mesh, anchors, seed, &list, &count, err);
    if (st == DMC_OK)
        st = dmc_laplacian_build(&al, V, tris, T, 0, list, count, lap, err);
    dmc_free(&al, list);
    dmc_laplacian_free(&al, &mesh);
    return st;
}

static void test_linear_precision(void **state)
{
    mesh m = jittered_grid(12, 10, 0.0);
    dmc_laplacian lap;
    dmc_error err = {0};
    double *w = NULL, *tutte;
    uint32_t i, k, checked = 0;
    (void)state;
    assert_int_equal(build_placed(m.V, m.tris, m.T, 8, 1, &lap, &err), DMC_OK);
    assert_int_equal(dmc_geometric_weights(&al, &lap, m.tris, m.T, m.pos, 0, 2, &w, &err), DMC_OK);
    tutte = malloc(lap.offsets[m.V] * sizeof *tutte);
    for (i = 0; i < m.V; i++)
        for (k = lap.offsets[i]; k < lap.offsets[i + 1]; k++)
            tutte[k] = 1.0 / (lap.offsets[i + 1] - lap.offsets[i]);
    for (i = 0; i < m.V; i++) {
        double sum = 0;
        if (!interior(i, 12, 10))
            continue;
        for (k = lap.offsets[i]; k < lap.offsets[i + 1]; k++)
            sum += w[k];
        assert_true(fabs(sum - 1.0) < 1e-12);
        /* the positions' float rounding is the only residual */
        assert_true(planar_residual(&lap, w, m.pos, i) < 1e-6);
        if (planar_residual(&lap, tutte, m.pos, i) > 1e-3)
            checked++; /* Tutte's weights miss where the jitter moved i */
    }
    assert_true(checked > 40);
    free(tutte);
    free(w);
    dmc_laplacian_free(&al, &lap);
    mesh_free(&m);
}

/* A stronger prior (1 / length^(p / 4)) moves weight to the nearer
 * neighbours, and every prior keeps the sum and the linear precision. */
static void test_prior(void **state)
{
    static const uint32_t priors[] = {0, 2, 4, 7};
    mesh m = jittered_grid(12, 10, 0.0);
    dmc_laplacian lap;
    dmc_error err = {0};
    double before = HUGE_VAL;
    uint32_t p, i, k;
    (void)state;
    assert_int_equal(build_placed(m.V, m.tris, m.T, 8, 1, &lap, &err), DMC_OK);
    for (p = 0; p < sizeof priors / sizeof *priors; p++) {
        double *w = NULL, reach = 0; /* the weights' mean edge length over the interior rows */
        assert_int_equal(dmc_geometric_weights(&al, &lap, m.tris, m.T, m.pos, 0, priors[p], &w, &err), DMC_OK);
        for (i = 0; i < m.V; i++) {
            double sum = 0;
            if (!interior(i, 12, 10))
                continue;
            for (k = lap.offsets[i]; k < lap.offsets[i + 1]; k++) {
                double l2 = 0;
                uint32_t a;
                for (a = 0; a < 3; a++) {
                    double d = (double)m.pos[3 * lap.neighbours[k] + a] - (double)m.pos[3 * i + a];
                    l2 += d * d;
                }
                sum += w[k];
                reach += w[k] * sqrt(l2);
            }
            assert_true(fabs(sum - 1.0) < 1e-12);
            assert_true(planar_residual(&lap, w, m.pos, i) < 1e-6);
        }
        print_message("prior %u/4: mean weighted edge length %.6f\n", priors[p], reach);
        assert_true(reach < before);
        before = reach;
        free(w);
    }
    dmc_laplacian_free(&al, &lap);
    mesh_free(&m);
}

/* On a curved surface the weights reproduce i's position in the tangent
 * plane: the residual is along the normal (second order), much smaller
 * than Tutte's in-plane one. */
static void test_curved_tangent_plane(void **state)
{
    mesh m = jittered_grid(12, 12, 0.5);
    dmc_laplacian lap;
    dmc_error err = {0};
    double *w = NULL, geo = 0, tutte = 0;
    uint32_t i, k, a;
    (void)state;
    assert_int_equal(build_placed(m.V, m.tris, m.T, 8, 1, &lap, &err), DMC_OK);
    assert_int_equal(dmc_geometric_weights(&al, &lap, m.tris, m.T, m.pos, 0, 2, &w, &err), DMC_OK);
    for (i = 0; i < m.V; i++) {
        double rg[3] = {0, 0, 0}, rt[3] = {0, 0, 0};
        uint32_t d = lap.offsets[i + 1] - lap.offsets[i];
        if (!interior(i, 12, 12))
            continue;
        for (k = lap.offsets[i]; k < lap.offsets[i + 1]; k++)
            for (a = 0; a < 3; a++) {
                double off = (double)m.pos[3 * lap.neighbours[k] + a] - (double)m.pos[3 * i + a];
                rg[a] += w[k] * off;
                rt[a] += off / d;
            }
        {
            /* the part in the surface's tangent plane (normal of z = 0.5 (x^2 + y^2)) */
            double px = m.pos[3 * i], py = m.pos[3 * i + 1], n[3] = {-px, -py, 1.0}, nn = px * px + py * py + 1.0;
            double dg = (rg[0] * n[0] + rg[1] * n[1] + rg[2] * n[2]) / nn;
            double dt = (rt[0] * n[0] + rt[1] * n[1] + rt[2] * n[2]) / nn;
            double tg = 0, tt = 0;
            for (a = 0; a < 3; a++) {
                tg += (rg[a] - dg * n[a]) * (rg[a] - dg * n[a]);
                tt += (rt[a] - dt * n[a]) * (rt[a] - dt * n[a]);
            }
            geo += sqrt(tg);
            tutte += sqrt(tt);
        }
    }
    print_message("in-plane residual: geometric %.3g, Tutte %.3g\n", geo, tutte);
    assert_true(geo < 0.2 * tutte);
    free(w);
    dmc_laplacian_free(&al, &lap);
    mesh_free(&m);
}

/* Blend 16 is Tutte exactly; a component with one anchor takes at least
 * 4 / 16 (blend 2 there equals blend 4 with two anchors or more). */
static void test_blend(void **state)
{
    mesh m = jittered_grid(9, 8, 0.2);
    dmc_laplacian one, many;
    dmc_error err = {0};
    double *w1 = NULL, *w4 = NULL, *full = NULL;
    uint32_t i, k;
    (void)state;
    assert_int_equal(build_placed(m.V, m.tris, m.T, 1, 1, &one, &err), DMC_OK);
    assert_int_equal(build_placed(m.V, m.tris, m.T, 5, 1, &many, &err), DMC_OK);
    assert_int_equal(dmc_geometric_weights(&al, &one, m.tris, m.T, m.pos, 2, 2, &w1, &err), DMC_OK);
    assert_int_equal(dmc_geometric_weights(&al, &many, m.tris, m.T, m.pos, 4, 2, &w4, &err), DMC_OK);
    assert_int_equal(dmc_geometric_weights(&al, &many, m.tris, m.T, m.pos, 16, 2, &full, &err), DMC_OK);
    for (i = 0; i < m.V; i++)
        for (k = one.offsets[i]; k < one.offsets[i + 1]; k++) {
            assert_true(w1[k] == w4[k]);
            assert_true(full[k] == 1.0 / (one.offsets[i + 1] - one.offsets[i]));
        }
    free(w1);
    free(w4);
    free(full);
    dmc_laplacian_free(&al, &one);
    dmc_laplacian_free(&al, &many);
    mesh_free(&m);
}

/* Degenerate frames keep Tutte's weights: every vertex at one point (no
 * normal), and a vertex pulled far outside its ring (weights beyond the
 * bounds). */
static void test_fallbacks(void **state)
{
    mesh m = jittered_grid(6, 6, 0.0);
    dmc_laplacian lap;
    dmc_error err = {0};
    double *w = NULL;
    uint32_t i, k, centre = 2 * 6 + 2;
    float *flat = calloc((size_t)m.V * 3, sizeof *flat);
    (void)state;
    assert_int_equal(build_placed(m.V, m.tris, m.T, 4, 1, &lap, &err), DMC_OK);
    assert_int_equal(dmc_geometric_weights(&al, &lap, m.tris, m.T, flat, 0, 2, &w, &err), DMC_OK);
    for (i = 0; i < m.V; i++)
        for (k = lap.offsets[i]; k < lap.offsets[i + 1]; k++)
            assert_true(w[k] == 1.0 / (lap.offsets[i + 1] - lap.offsets[i]));
    free(w);
    m.pos[3 * centre] += 3.0f; /* far outside its neighbours */
    assert_int_equal(dmc_geometric_weights(&al, &lap, m.tris, m.T, m.pos, 0, 2, &w, &err), DMC_OK);
    for (k = lap.offsets[centre]; k < lap.offsets[centre + 1]; k++)
        assert_true(w[k] == 1.0 / (lap.offsets[centre + 1] - lap.offsets[centre]));
    free(w);
    free(flat);
    dmc_laplacian_free(&al, &lap);
    mesh_free(&m);
}

/* The weighted normal matrix against a dense L~^T L~, and apply against
 * apply_transpose (<L x, y> = <x, L^T y>). */
static void test_weighted_normal_matrix(void **state)
{
    mesh m = jittered_grid(5, 4, 0.3);
    dmc_laplacian lap;
    dmc_error err = {0};
    double *w = NULL, *L, *M, *x, *y, *lx, *lty, dot1 = 0, dot2 = 0;
    uint32_t *cp = NULL, *ri = NULL, V = m.V, N, R, i, j, k;
    double *val = NULL;
    (void)state;
    assert_int_equal(build_placed(V, m.tris, m.T, 3, 1, &lap, &err), DMC_OK);
    assert_int_equal(dmc_geometric_weights(&al, &lap, m.tris, m.T, m.pos, 2, 2, &w, &err), DMC_OK);
    lap.weights = w;
    N = lap.anchor_count;
    R = V + N;
    L = calloc((size_t)R * V, sizeof *L);
    M = calloc((size_t)V * V, sizeof *M);
    for (i = 0; i < V; i++) {
        L[(size_t)i * V + i] = 1.0;
        for (k = lap.offsets[i]; k < lap.offsets[i + 1]; k++)
            L[(size_t)i * V + lap.neighbours[k]] -= w[k];
    }
    for (i = 0; i < N; i++)
        L[(size_t)(V + i) * V + lap.anchors[i]] = 1.0;
    for (i = 0; i < V; i++)
        for (j = 0; j < V; j++)
            for (k = 0; k < R; k++)
                M[(size_t)i * V + j] += L[(size_t)k * V + i] * L[(size_t)k * V + j];
    assert_int_equal(dmc_laplacian_normal_matrix(&al, &lap, &cp, &ri, &val, &err), DMC_OK);
    for (j = 0; j < V; j++)
        for (k = cp[j]; k < cp[j + 1]; k++)
            assert_true(fabs(val[k] - M[(size_t)ri[k] * V + j]) < 1e-12);
    {
        /* every nonzero of the lower triangle is stored */
        uint32_t stored = cp[V], nonzero = 0;
        for (j = 0; j < V; j++)
            for (i = j; i < V; i++)
                nonzero += fabs(M[(size_t)i * V + j]) > 1e-15;
        assert_true(stored >= nonzero);
    }
    x = malloc(V * sizeof *x);
    y = malloc(R * sizeof *y);
    lx = malloc(R * sizeof *lx);
    lty = malloc(V * sizeof *lty);
    for (i = 0; i < V; i++)
        x[i] = sin(1.3 * i);
    for (i = 0; i < R; i++)
        y[i] = cos(0.7 * i);
    dmc_laplacian_apply(&lap, x, 1, lx);
    dmc_laplacian_apply_transpose(&lap, y, 1, lty);
    for (i = 0; i < R; i++)
        dot1 += lx[i] * y[i];
    for (i = 0; i < V; i++)
        dot2 += x[i] * lty[i];
    assert_true(fabs(dot1 - dot2) < 1e-12);
    free(x); free(y); free(lx); free(lty);
    free(cp); free(ri); free(val);
    free(L); free(M); free(w);
    lap.weights = NULL;
    dmc_laplacian_free(&al, &lap);
    mesh_free(&m);
}

/* The stage frame sums the mean and the first C columns, in float. */
static void test_stage_frame(void **state)
{
    /* V = 2, F = 2, B = 3, C = 2: basis[(a F) B + j], features[j V + v] */
    const float mean[6] = {1, 9, 2, 9, 3, 9};
    float basis[18], features[6] = {1, 2, 10, 20, 100, 200}, frame[6];
    uint32_t i;
    (void)state;
    for (i = 0; i < 18; i++)
        basis[i] = (float)(i + 1);
    dmc_stage_frame(mean, basis, features, 2, 2, 3, 2, frame);
    /* vertex 0, axis 0: 1 + 1 x basis[0] + 10 x basis[1] = 1 + 1 + 20 */
    assert_true(frame[0] == 22.0f);
    /* vertex 1, axis 2: 3 + 2 x basis[12] + 20 x basis[13] = 3 + 26 + 280 */
    assert_true(frame[5] == 309.0f);
}

int main(void)
{
    dmc_alloc_init(&al, NULL);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_linear_precision),
        cmocka_unit_test(test_prior),
        cmocka_unit_test(test_curved_tangent_plane),
        cmocka_unit_test(test_blend),
        cmocka_unit_test(test_fallbacks),
        cmocka_unit_test(test_weighted_normal_matrix),
        cmocka_unit_test(test_stage_frame),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
