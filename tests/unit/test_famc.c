/*
 * test_famc.c - FAMC mode's numeric core (issue 21): the decoder's cosine
 * and DCT, the ridge fit, the segmentation of a piecewise-affine mesh, the
 * closed loop (encoder positions == decoder positions, bit for bit),
 * determinism, the symbol checks, allocation failures, and chickenCrossing
 * at the defaults; the coded stream (c/dec/famc_stream.h): exact round
 * trips, every truncation, random bytes, bit flips, hostile headers,
 * allocation failures, and chickenCrossing's size pinned.
 */
#include "testutil.h"

#include "../../c/enc/famc.h"
#include "connectivity.h"

/* the exact cosine's reference: long double, pi to 21 digits */
#define PI_L 3.14159265358979323846264L

static uint64_t rng = 0x9E3779B97F4A7C15ull;
static double next_uniform(void) /* in [-1, 1) */
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (double)(rng >> 11) / 4503599627370496.0 - 1.0;
}

/* ---- cosine and DCT --------------------------------------------------------------- */

/* Long double arithmetic wider than double (x87)? Not under valgrind,
 * which computes it in double. */
static int long_double_is_extended(void)
{
    volatile long double one = 1.0L, tiny = 1e-17L;
    return one + tiny != one;
}

/* Every angle pi r / (2N) a DCT of length N uses (k (2t + 1) mod 4N covers
 * them), for every N up to 2048, against cosl; where long double is no
 * wider than double, against cos of the rounded angle, whose own error
 * (the angle's rounding, up to an ulp of 2 pi) sets a looser bound. */
static void test_cos_accuracy(void **state)
{
    double worst = 0.0, bound = DMC_FAMC_COS_MAX_ERROR;
    uint64_t n, r;
    int extended = long_double_is_extended();
    (void)state;
    if (!extended) {
        bound = 1.2e-15; /* measured natively against cos(): 1.14e-15 */
        print_message("long double is double here: the reference is cos() of the rounded angle\n");
    }
    for (n = 1; n <= 2048; n++)
        for (r = 0; r < 4 * n; r++) {
            double e;
            if (extended)
                e = fabs((double)((long double)dmc_famc_cos(r, n) - cosl(PI_L * (long double)r / (long double)(2 * n))));
            else
                e = fabs(dmc_famc_cos(r, n) - cos(3.141592653589793 * (double)r / (double)(2 * n)));
            if (e > worst)
                worst = e;
        }
    print_message("dmc_famc_cos: largest error %.3g (bound %.3g)\n", worst, bound);
    assert_true(worst <= bound);
    /* exact at multiples of pi/2, reduced exactly for any m */
    assert_true(dmc_famc_cos(0, 7) == 1.0);
    assert_true(dmc_famc_cos(7, 7) == 0.0);
    assert_true(dmc_famc_cos(14, 7) == -1.0);
    assert_true(dmc_famc_cos(21, 7) == 0.0);
    assert_true(dmc_famc_cos(5 + 28 * 1000003ull, 7) == dmc_famc_cos(5, 7));
    assert_true(dmc_famc_cos(3, 0) == 1.0);
}

static void test_dct_round_trip(void **state)
{
    static const uint32_t lengths[] = {1, 2, 3, 7, 48, 201, 400, 2048};
    dmc_alloc alloc;
    size_t li;
    (void)state;
    dmc_alloc_init(&alloc, NULL);
    for (li = 0; li < sizeof lengths / sizeof *lengths; li++) {
        uint32_t n = lengths[li], S = 5;
        size_t i, count = (size_t)n * S;
        double *x = malloc(count * sizeof *x), *c = malloc(count * sizeof *c), *y = malloc(count * sizeof *y);
        double worst = 0.0, ex = 0.0, ec = 0.0;
        dmc_famc_dct dct;
        dmc_error err = {0};
        assert_int_equal(dmc_famc_dct_init(&dct, &alloc, n, &err), DMC_OK);
        for (i = 0; i < count; i++)
            x[i] = next_uniform();
        dmc_famc_dct_forward(&dct, x, S, c);
        dmc_famc_dct_inverse(&dct, c, S, y);
        for (i = 0; i < count; i++) {
            worst = fmax(worst, fabs(y[i] - x[i]));
            ex += x[i] * x[i];
            ec += c[i] * c[i];
        }
        /* inverse(forward(x)) == x; energy kept (orthonormal) */
        assert_true(worst <= 4e-15 * sqrt((double)n));
        assert_rel_close(ec, ex, 1e-13);
        dmc_famc_dct_free(&dct, &alloc);
        free(x);
        free(c);
        free(y);
    }
}

/* The inverse's normative order (famc.h), written out plainly: sums over k
 * ascending from +0, zero rows and block boundaries change no bit. */
static void test_dct_inverse_order(void **state)
{
    enum { N = 37, S = 600 };
    static double c[N * S], x[N * S];
    dmc_alloc alloc;
    dmc_famc_dct dct;
    dmc_error err = {0};
    uint32_t k, t, s;
    (void)state;
    dmc_alloc_init(&alloc, NULL);
    assert_int_equal(dmc_famc_dct_init(&dct, &alloc, N, &err), DMC_OK);
    for (k = 0; k < N; k++)
        for (s = 0; s < S; s++)
            c[k * S + s] = (k % 3 == 1 || (s > 300 && k > 5)) ? 0.0 : next_uniform();
    dmc_famc_dct_inverse(&dct, c, S, x);
    for (t = 0; t < N; t++)
        for (s = 0; s < S; s++) {
            double acc = 0.0;
            for (k = 0; k < N; k++)
                acc = acc + dct.basis[k * N + t] * c[k * S + s];
            assert_memory_equal(&acc, &x[t * S + s], sizeof acc);
        }
    /* the basis is the single product s_k * cos */
    assert_true(dct.basis[0] == sqrt(1.0 / N));
    assert_true(dct.basis[3 * N + 5] == sqrt(2.0 / N) * dmc_famc_cos(3 * 11, N));
    dmc_famc_dct_free(&dct, &alloc);
    assert_int_equal(dmc_famc_dct_init(&dct, &alloc, DMC_FAMC_MAX_FRAMES + 1, &err), DMC_ERROR_TOO_LARGE);
    assert_null(dct.basis);
    assert_int_equal(dmc_famc_dct_init(&dct, &alloc, 0, &err), DMC_ERROR_INVALID_ARGUMENT);
}

/* ---- the ridge fit ---------------------------------------------------------------- */

static void add_point(double P[16], double B[12], const double p[3], const double y[3])
{
    double h[4] = {p[0], p[1], p[2], 1.0};
    int i, j;
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++)
            P[4 * i + j] += h[i] * h[j];
    for (i = 0; i < 3; i++)
        for (j = 0; j < 4; j++)
            B[4 * i + j] += y[i] * h[j];
}

static void fit(const double P[16], const double B[12], double lambda, double M[12])
{
    double R[16];
    int i, j, k;
    assert_int_equal(dmc_famc_ridge_inverse(P, lambda, R, NULL), 1);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 4; j++) {
            M[4 * i + j] = 0.0;
            for (k = 0; k < 4; k++)
                M[4 * i + j] += B[4 * i + k] * R[4 * k + j];
        }
}

static void test_ridge_fit(void **state)
{
    static const double A[12] = {0.1, -0.2, 0.05, 1.0, 0.3, 0.0, -0.1, -2.0, 0.0, 0.2, 0.4, 0.5};
    static const double pts[5][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
    double P[16] = {0}, B[12] = {0}, M[12], R[16], W[16];
    int i, j;
    (void)state;
    /* five general points, an exact affine displacement: recovered */
    for (i = 0; i < 5; i++) {
        double y[3];
        for (j = 0; j < 3; j++)
            y[j] = A[4 * j] * pts[i][0] + A[4 * j + 1] * pts[i][1] + A[4 * j + 2] * pts[i][2] + A[4 * j + 3];
        add_point(P, B, pts[i], y);
    }
    fit(P, B, 1e-9, M);
    for (i = 0; i < 12; i++)
        assert_true(fabs(M[i] - A[i]) < 1e-8);
    /* two points along x moving apart and up: exact on the points, no
     * linear motion across the unseen directions (y, z columns 0) */
    memset(P, 0, sizeof P);
    memset(B, 0, sizeof B);
    {
        const double p1[3] = {0, 0, 0}, p2[3] = {1, 0, 0}, y1[3] = {0, 0, 1}, y2[3] = {0.5, 0, 1};
        add_point(P, B, p1, y1);
        add_point(P, B, p2, y2);
    }
    fit(P, B, 1e-6, M);
    for (i = 0; i < 12; i++)
        assert_true(isfinite(M[i]));
    assert_true(fabs(M[0] - 0.5) < 1e-5 && fabs(M[3]) < 1e-5 && fabs(M[11] - 1.0) < 1e-5);
    for (i = 0; i < 3; i++)
        assert_true(fabs(M[4 * i + 1]) < 1e-12 && fabs(M[4 * i + 2]) < 1e-12);
    /* one point: a translation */
    memset(P, 0, sizeof P);
    memset(B, 0, sizeof B);
    {
        const double p[3] = {3, 4, 5}, y[3] = {1, 2, 3};
        add_point(P, B, p, y);
    }
    fit(P, B, 1e-6, M);
    for (i = 0; i < 3; i++)
        assert_true(fabs((M[4 * i] * 3 + M[4 * i + 1] * 4 + M[4 * i + 2] * 5 + M[4 * i + 3]) - (i + 1)) < 1e-5);
    /* no points: refused, and lambda 0 with a degenerate set too */
    memset(P, 0, sizeof P);
    assert_int_equal(dmc_famc_ridge_inverse(P, 1e-6, R, W), 0);
    P[15] = 1.0;
    assert_int_equal(dmc_famc_ridge_inverse(P, 0.0, R, W), 0);
}

/* ---- a piecewise-affine mesh ------------------------------------------------------ */

enum { GX = 30, GY = 10, GV = GX * GY, GF = 32, PARTS = 3 };

typedef struct synthetic {
    float *positions; /* GF * GV * 3 */
    uint32_t tris[2 * (GX - 1) * (GY - 1) * 3];
    uint32_t T;
} synthetic;

static uint32_t part_of(uint32_t v)
{
    return (v % GX) / (GX / PARTS);
}

/* A bumpy 30 x 10 grid (spacing 0.1) cut across x into three 10 x 10 parts;
 * part b is rotated about its own centre by an angle that swings with
 * time, scaled and translated, all by its own amounts. */
static void make_synthetic(synthetic *s)
{
    uint32_t x, y, f, v;
    s->positions = malloc((size_t)GF * GV * 3 * sizeof *s->positions);
    assert_non_null(s->positions);
    s->T = 0;
    for (y = 0; y + 1 < GY; y++)
        for (x = 0; x + 1 < GX; x++) {
            uint32_t a = y * GX + x;
            uint32_t t1[3] = {a, a + 1, a + GX + 1}, t2[3] = {a, a + GX + 1, a + GX};
            memcpy(s->tris + 3 * s->T++, t1, sizeof t1);
            memcpy(s->tris + 3 * s->T++, t2, sizeof t2);
        }
    for (f = 0; f < GF; f++)
        for (v = 0; v < GV; v++) {
            double px = 0.1 * (v % GX), py = 0.1 * (v / GX), pz = 0.05 * sin(3.0 * px) * cos(4.0 * py);
            uint32_t b = part_of(v);
            double ph = 2.0 * 3.141592653589793 * f / GF, th = 0.3 * (b + 1) * sin(ph + b);
            double sc = 1.0 + 0.1 * b * sin(ph), cx = 0.1 * (10 * b + 4.5), cy = 0.45;
            double dx = px - cx, dy = py - cy;
            float *o = s->positions + ((size_t)f * GV + v) * 3;
            o[0] = (float)(cx + sc * (cos(th) * dx - sin(th) * dy) + 0.2 * b * sin(ph));
            o[1] = (float)(cy + sc * (sin(th) * dx + cos(th) * dy) + 0.01 * f);
            o[2] = (float)(pz * (1.0 + 0.2 * b * cos(ph)) + 0.1 * b * (1 - cos(ph)));
        }
}

static void fine_params(dmc_famc_params *p)
{
    dmc_famc_params_default(p);
    p->q_first = p->q_translation = p->q_transform = p->q_residual = 20.0;
    p->q_weight = 12.0;
}

/* max and RMS distance of b from a, as absolute values */
static void errors(const float *a, const float *b, size_t n, double *max, double *rms)
{
    size_t i;
    double s = 0.0;
    *max = 0.0;
    for (i = 0; i < n; i++) {
        double e = fabs((double)a[i] - (double)b[i]);
        assert_true(isfinite(b[i]));
        *max = e > *max ? e : *max;
        s += e * e;
    }
    *rms = sqrt(s / (double)n);
}

/* What the steps imply: the positions' error is the residuals'
 * quantisation error (everything before them is closed loop), at most
 * (0.5 + dead_zone) steps a DCT coefficient, so by Parseval that per
 * series in RMS and sqrt(F) times that at most; plus the float rounding. */
static void assert_within_steps(const dmc_famc_result *r, const dmc_famc_params *p, const float *orig)
{
    const dmc_famc_symbols *s = &r->symbols;
    size_t n = (size_t)s->frame_count * s->vertex_count * 3, i;
    double max, rms, top = 0.0, coef = (0.5 + p->dead_zone) * s->step_residual, ulp;
    for (i = 0; i < n; i++)
        top = fmax(top, fabs(orig[i]));
    ulp = top * 1.2e-7; /* two float roundings */
    errors(orig, r->positions, n, &max, &rms);
    print_message("error max %.3g rms %.3g; bounds %.3g %.3g\n", max, rms, sqrt((double)s->frame_count) * coef + ulp,
                  coef + ulp);
    assert_true(rms <= coef + ulp);
    assert_true(max <= sqrt((double)s->frame_count) * coef + ulp);
}

static void test_segment_piecewise_affine(void **state)
{
    synthetic s;
    dmc_famc_params p;
    dmc_famc_result *r = NULL;
    dmc_error err = {0};
    uint32_t v, c, seen[PARTS];
    (void)state;
    make_synthetic(&s);
    fine_params(&p);
    assert_int_equal(dmc_famc_encode(&p, GV, GF, s.positions, s.tris, s.T, NULL, &r, &err), DMC_OK);
    assert_int_equal(r->symbols.cluster_count, PARTS);
    /* the clusters are the parts (numbered by lowest vertex: part order) */
    for (c = 0; c < PARTS; c++)
        seen[c] = 0;
    for (v = 0; v < GV; v++) {
        assert_int_equal(r->cluster_of[v], part_of(v));
        seen[r->cluster_of[v]]++;
    }
    for (c = 0; c < PARTS; c++)
        assert_int_equal(seen[c], GV / PARTS);
    assert_within_steps(r, &p, s.positions);
    {
        double max, rms;
        errors(s.positions, r->positions, (size_t)GF * GV * 3, &max, &rms);
        assert_true(max < 2e-6); /* the parts' extent is 1: a float's rounding */
    }
    dmc_famc_result_destroy(r);
    /* a threshold far too high merges everything; target_clusters = 2 stops at two */
    p.threshold = 1e9;
    assert_int_equal(dmc_famc_encode(&p, GV, GF, s.positions, s.tris, s.T, NULL, &r, &err), DMC_OK);
    assert_int_equal(r->symbols.cluster_count, 1);
    assert_within_steps(r, &p, s.positions);
    dmc_famc_result_destroy(r);
    p.threshold = 1.0;
    p.target_clusters = 2;
    assert_int_equal(dmc_famc_encode(&p, GV, GF, s.positions, s.tris, s.T, NULL, &r, &err), DMC_OK);
    assert_int_equal(r->symbols.cluster_count, 2);
    dmc_famc_result_destroy(r);
    free(s.positions);
}

static void assert_same_symbols(const dmc_famc_result *a, const dmc_famc_result *b)
{
    const dmc_famc_symbols *x = &a->symbols, *y = &b->symbols;
    size_t V = x->vertex_count, F = x->frame_count, K = x->cluster_count, E;
    assert_int_equal(x->vertex_count, y->vertex_count);
    assert_int_equal(x->frame_count, y->frame_count);
    assert_int_equal(x->cluster_count, y->cluster_count);
    assert_memory_equal(&x->step_first, &y->step_first, sizeof(double));
    assert_memory_equal(&x->step_linear, &y->step_linear, sizeof(double));
    assert_memory_equal(x->first, y->first, V * 3 * sizeof(int32_t));
    assert_memory_equal(x->translation, y->translation, F * 3 * sizeof(int32_t));
    assert_memory_equal(x->transform, y->transform, F * K * 12 * sizeof(int32_t));
    assert_memory_equal(x->weight_offsets, y->weight_offsets, (V + 1) * sizeof(uint32_t));
    E = x->weight_offsets[V];
    assert_memory_equal(x->weight_cluster, y->weight_cluster, E * sizeof(uint32_t));
    if (E > V)
        assert_memory_equal(x->weight, y->weight, (E - V) * sizeof(int32_t));
    assert_memory_equal(x->residual, y->residual, F * V * 3 * sizeof(int32_t));
}

/* The decoder's positions from the symbols alone are the encoder's
 * closed-loop positions, bit for bit; a second encode gives the same
 * symbols. At coarse steps, where the loop matters. */
static void test_closed_loop_and_determinism(void **state)
{
    synthetic s;
    dmc_famc_params p;
    dmc_famc_result *r1 = NULL, *r2 = NULL;
    dmc_error err = {0};
    size_t n = (size_t)GF * GV * 3;
    float *dec = malloc(n * sizeof *dec);
    (void)state;
    make_synthetic(&s);
    dmc_famc_params_default(&p);
    p.target_clusters = 6; /* clusters that do not fit: weights and residuals at work */
    assert_int_equal(dmc_famc_encode(&p, GV, GF, s.positions, s.tris, s.T, NULL, &r1, &err), DMC_OK);
    assert_int_equal(dmc_famc_encode(&p, GV, GF, s.positions, s.tris, s.T, NULL, &r2, &err), DMC_OK);
    assert_int_equal(r1->symbols.cluster_count, 6);
    assert_true(r1->symbols.weight_offsets[GV] > GV); /* some vertices blend clusters */
    assert_same_symbols(r1, r2);
    assert_int_equal(dmc_famc_result_reconstruct(r1, dec, &err), DMC_OK);
    assert_memory_equal(dec, r1->positions, n * sizeof *dec);
    assert_within_steps(r1, &p, s.positions);
    dmc_famc_result_destroy(r1);
    dmc_famc_result_destroy(r2);
    free(dec);
    free(s.positions);
}

/* Every allocation of an encode and of a reconstruction failed in turn:
 * DMC_ERROR_OUT_OF_MEMORY, no result, nothing left allocated. */
static void test_allocation_failures(void **state)
{
    synthetic s;
    dmc_famc_params p;
    test_counter c;
    dmc_allocator a = {test_count_alloc, test_count_free, &c};
    dmc_alloc alloc;
    dmc_famc_result *r = NULL;
    dmc_error err = {0};
    float *dec = malloc((size_t)GF * GV * 3 * sizeof *dec);
    long i, total;
    (void)state;
    make_synthetic(&s);
    dmc_famc_params_default(&p);
    memset(&c, 0, sizeof c);
    assert_int_equal(dmc_famc_encode(&p, GV, GF, s.positions, s.tris, s.T, &a, &r, &err), DMC_OK);
    dmc_famc_result_destroy(r);
    assert_int_equal(c.current, 0);
    total = c.allocs;
    for (i = 1; i <= total; i++) {
        memset(&c, 0, sizeof c);
        c.fail_at = i;
        r = NULL;
        assert_int_equal(dmc_famc_encode(&p, GV, GF, s.positions, s.tris, s.T, &a, &r, &err),
                         DMC_ERROR_OUT_OF_MEMORY);
        assert_null(r);
        assert_int_equal(c.current, 0);
    }
    memset(&c, 0, sizeof c);
    assert_int_equal(dmc_famc_encode(&p, GV, GF, s.positions, s.tris, s.T, NULL, &r, &err), DMC_OK);
    dmc_alloc_init(&alloc, &a);
    for (i = 1; i <= 16; i++) {
        dmc_status st;
        memset(&c, 0, sizeof c);
        c.fail_at = i;
        st = dmc_famc_reconstruct(&r->symbols, &alloc, dec, &err);
        assert_int_equal(c.current, 0);
        if (st == DMC_OK)
            break;
        assert_int_equal(st, DMC_ERROR_OUT_OF_MEMORY);
    }
    assert_true(i > 2 && i <= 16); /* every allocation of the reconstruction fails in turn */
    dmc_famc_result_destroy(r);
    free(dec);
    free(s.positions);
}

/* A lone vertex, a lone triangle: one cluster each, finite transforms. */
static void test_tiny_inputs(void **state)
{
    static const float one[3 * 3] = {1, 2, 3, 1.5f, 2, 3, 1, 2.5f, 3};
    static const float tri[4 * 3 * 3] = {0, 0, 0, 1, 0, 0, 0, 1, 0,  0, 0, 1, 1, 0, 1, 0, 1, 1,
                                         0, 0, 2, 1.2f, 0, 2, 0, 1, 2,  0.1f, 0, 3, 1, 0.1f, 3, 0, 1, 3};
    static const uint32_t t[3] = {0, 1, 2};
    dmc_famc_params p;
    dmc_famc_result *r = NULL;
    dmc_error err = {0};
    size_t i;
    (void)state;
    dmc_famc_params_default(&p);
    assert_int_equal(dmc_famc_encode(&p, 1, 3, one, NULL, 0, NULL, &r, &err), DMC_OK);
    assert_int_equal(r->symbols.cluster_count, 1);
    assert_within_steps(r, &p, one);
    dmc_famc_result_destroy(r);
    assert_int_equal(dmc_famc_encode(&p, 3, 4, tri, t, 1, NULL, &r, &err), DMC_OK);
    for (i = 0; i < (size_t)4 * r->symbols.cluster_count * 12; i++)
        assert_true(abs(r->transform[i]) < 1000000);
    assert_within_steps(r, &p, tri);
    dmc_famc_result_destroy(r);
    /* refused */
    assert_int_equal(dmc_famc_encode(&p, 3, 4, tri, NULL, 1, NULL, &r, &err), DMC_ERROR_INVALID_ARGUMENT);
    {
        const uint32_t bad[3] = {0, 1, 3};
        assert_int_equal(dmc_famc_encode(&p, 3, 4, tri, bad, 1, NULL, &r, &err), DMC_ERROR_BAD_DATA);
    }
    p.max_influences = 0;
    assert_int_equal(dmc_famc_encode(&p, 3, 4, tri, t, 1, NULL, &r, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_null(r);
}

/* ---- the symbols' checks ---------------------------------------------------------- */

static void test_check(void **state)
{
    int32_t zeros[64] = {0};
    uint32_t off[3] = {0, 1, 3}, cl[3] = {0, 1, 0};
    dmc_famc_symbols s;
    dmc_error err = {0};
    float out[2 * 2 * 3];
    dmc_alloc alloc;
    (void)state;
    dmc_alloc_init(&alloc, NULL);
    memset(&s, 0, sizeof s);
    s.vertex_count = 2;
    s.frame_count = 2;
    s.cluster_count = 2;
    s.step_first = s.step_translation = s.step_linear = s.step_offset = s.step_weight = s.step_residual = 0.5;
    s.first = s.translation = s.transform = s.weight = s.residual = zeros;
    s.weight_offsets = off;
    s.weight_cluster = cl;
    assert_int_equal(dmc_famc_check(&s, &err), DMC_OK);
    assert_int_equal(dmc_famc_reconstruct(&s, &alloc, out, &err), DMC_OK);
    {
        /* coefficients that are finite floats (3e38) but whose inverse DCT
         * is not ((3e38 + 3e38) / sqrt 2 at frame 0): refused, named */
        int32_t big[12] = {0};
        big[0] = big[6] = 3;
        s.residual = big;
        s.step_residual = 1e38;
        assert_int_equal(dmc_famc_reconstruct(&s, &alloc, out, &err), DMC_ERROR_FORMAT);
        assert_string_equal(err.message, "famc: frame 0: vertex 0's position leaves float's range");
        big[6] = -3; /* frame 0's sum is 0 now; frame 1's is (3e38 + 3e38) / sqrt 2 */
        assert_int_equal(dmc_famc_reconstruct(&s, &alloc, out, &err), DMC_ERROR_FORMAT);
        assert_string_equal(err.message, "famc: frame 1: vertex 0's position leaves float's range");
        s.residual = zeros;
        s.step_residual = 0.5;
    }
    cl[2] = 1; /* cluster 1 twice in vertex 1's list */
    assert_int_equal(dmc_famc_check(&s, &err), DMC_ERROR_BAD_DATA);
    cl[2] = 2; /* cluster 2 of 2 */
    assert_int_equal(dmc_famc_check(&s, &err), DMC_ERROR_BAD_DATA);
    cl[2] = 0;
    off[1] = 0; /* an empty list */
    assert_int_equal(dmc_famc_check(&s, &err), DMC_ERROR_BAD_DATA);
    off[1] = 1;
    s.step_weight = NAN;
    assert_int_equal(dmc_famc_check(&s, &err), DMC_ERROR_BAD_DATA);
    assert_non_null(strstr(err.message, "step_weight"));
    s.step_weight = 0.0;
    assert_int_equal(dmc_famc_check(&s, &err), DMC_ERROR_BAD_DATA);
    s.step_weight = 0.5;
    s.cluster_count = 3; /* more clusters than vertices */
    assert_int_equal(dmc_famc_check(&s, &err), DMC_ERROR_BAD_DATA);
    s.cluster_count = 2;
    s.frame_count = DMC_FAMC_MAX_FRAMES + 1;
    assert_int_equal(dmc_famc_check(&s, &err), DMC_ERROR_TOO_LARGE);
    s.frame_count = 2;
    s.residual = NULL;
    assert_int_equal(dmc_famc_check(&s, &err), DMC_ERROR_INVALID_ARGUMENT);
}

/* ---- a real animation ------------------------------------------------------------- */

static void test_chicken_defaults(void **state)
{
    dmc_animation *a = load_shared_sequence("chickenCrossing");
    uint32_t V = dmc_animation_vertex_count(a), F = dmc_animation_frame_count(a);
    size_t n = (size_t)V * F * 3;
    dmc_famc_params p;
    dmc_famc_result *r = NULL;
    dmc_error err = {0};
    float *dec = malloc(n * sizeof *dec);
    dmc_metric *m = NULL;
    dmc_metric_result mr;
    dmc_sted_params sp;
    (void)state;
    dmc_famc_params_default(&p);
    assert_int_equal(dmc_famc_encode(&p, V, F, dmc_animation_positions_const(a), dmc_animation_triangles(a),
                                     dmc_animation_triangle_count(a), NULL, &r, &err), DMC_OK);
    print_message("chickenCrossing: %u clusters, %.3f list entries a vertex\n", r->symbols.cluster_count,
                  (double)r->symbols.weight_offsets[V] / V);
    /* measured: 78 clusters, 1.22 entries */
    assert_true(r->symbols.cluster_count >= 65 && r->symbols.cluster_count <= 95);
    assert_within_steps(r, &p, dmc_animation_positions_const(a));
    assert_int_equal(dmc_famc_result_reconstruct(r, dec, &err), DMC_OK);
    assert_memory_equal(dec, r->positions, n * sizeof *dec);
    dmc_sted_params_default(&sp);
    assert_int_equal(dmc_metric_create(&sp, V, F, dmc_animation_positions_const(a), DMC_FLOAT32,
                                       dmc_animation_triangles(a), dmc_animation_triangle_count(a), NULL, &m, &err),
                     DMC_OK);
    assert_int_equal(dmc_metric_evaluate(m, dec, DMC_FLOAT32, &mr, &err), DMC_OK);
    print_message("chickenCrossing: STED %.4f\n", mr.sted);
    assert_true(mr.sted > 0.012 && mr.sted < 0.024); /* measured 0.0188 */
    dmc_metric_destroy(m);
    dmc_famc_result_destroy(r);
    free(dec);
    dmc_animation_destroy(a);
}

/* measured: the coder is deterministic, so any change of the stream or of
 * the encoder's symbols shows here */
#define CHICKEN_STREAM_BYTES 342551u

/* ---- the coded stream ------------------------------------------------------------ */

/* The grid's parallelograms: vertex (x, y) from (x-1, y), (x, y-1) and
 * (x-1, y-1), all earlier; the first row and column have none. */
static uint32_t *grid_predictors(void)
{
    uint32_t *p = malloc((size_t)GV * 3 * sizeof *p), v;
    assert_non_null(p);
    for (v = 0; v < GV; v++) {
        int inner = v % GX && v / GX;
        p[3 * v] = inner ? v - 1 : DMC_NO_VERTEX;
        p[3 * v + 1] = inner ? v - GX : DMC_NO_VERTEX;
        p[3 * v + 2] = inner ? v - GX - 1 : DMC_NO_VERTEX;
    }
    return p;
}

static void assert_same_symbol_arrays(const dmc_famc_symbols *x, const dmc_famc_symbols *y)
{
    size_t V = x->vertex_count, F = x->frame_count, K = x->cluster_count, E;
    assert_int_equal(x->vertex_count, y->vertex_count);
    assert_int_equal(x->frame_count, y->frame_count);
    assert_int_equal(x->cluster_count, y->cluster_count);
    assert_memory_equal(&x->step_first, &y->step_first, sizeof(double));
    assert_memory_equal(&x->step_translation, &y->step_translation, sizeof(double));
    assert_memory_equal(&x->step_linear, &y->step_linear, sizeof(double));
    assert_memory_equal(&x->step_offset, &y->step_offset, sizeof(double));
    assert_memory_equal(&x->step_weight, &y->step_weight, sizeof(double));
    assert_memory_equal(&x->step_residual, &y->step_residual, sizeof(double));
    assert_memory_equal(x->first, y->first, V * 3 * sizeof(int32_t));
    assert_memory_equal(x->translation, y->translation, F * 3 * sizeof(int32_t));
    assert_memory_equal(x->transform, y->transform, F * K * 12 * sizeof(int32_t));
    assert_memory_equal(x->weight_offsets, y->weight_offsets, (V + 1) * sizeof(uint32_t));
    E = x->weight_offsets[V];
    assert_memory_equal(x->weight_cluster, y->weight_cluster, E * sizeof(uint32_t));
    if (E > V)
        assert_memory_equal(x->weight, y->weight, (E - V) * sizeof(int32_t));
    assert_memory_equal(x->residual, y->residual, F * V * 3 * sizeof(int32_t));
}

/* The synthetic grid at coarse steps with six clusters (blended weights),
 * its stream with the given flags. */
typedef struct stream_case {
    synthetic syn;
    uint32_t *predictors;
    dmc_famc_mesh mesh;
    dmc_famc_result *r;
    dmc_alloc alloc;
    dmc_buf buf;
    dmc_famc_stream_stats stats;
} stream_case;

static void stream_case_make(stream_case *c, uint32_t flags)
{
    dmc_famc_params p;
    dmc_error err = {0};
    make_synthetic(&c->syn);
    c->predictors = grid_predictors();
    c->mesh.vertex_count = GV;
    c->mesh.triangles = c->syn.tris;
    c->mesh.triangle_count = c->syn.T;
    c->mesh.predictors = c->predictors;
    dmc_famc_params_default(&p);
    p.target_clusters = 6;
    assert_int_equal(dmc_famc_encode(&p, GV, GF, c->syn.positions, c->syn.tris, c->syn.T, NULL, &c->r, &err), DMC_OK);
    dmc_alloc_init(&c->alloc, NULL);
    dmc_buf_init(&c->buf, &c->alloc);
    assert_int_equal(dmc_famc_result_encode_stream(c->r, &c->mesh, flags, &c->buf, &c->stats, &err), DMC_OK);
}

static void stream_case_free(stream_case *c)
{
    dmc_buf_free(&c->buf);
    dmc_famc_result_destroy(c->r);
    free(c->predictors);
    free(c->syn.positions);
}

/* Symbols -> bytes -> symbols, exactly, with every combination of flags
 * and without a mesh; the decoded symbols reconstruct the encoder's
 * positions bit for bit; a second encode gives the same bytes. */
static void test_stream_round_trip(void **state)
{
    uint32_t flags;
    (void)state;
    for (flags = 0; flags < 5; flags++) {
        stream_case c;
        dmc_famc_decoded *d = NULL;
        dmc_error err = {0};
        dmc_buf again;
        const dmc_famc_mesh *mesh = flags == 4 ? NULL : &c.mesh;
        float *dec = malloc((size_t)GF * GV * 3 * sizeof *dec);
        stream_case_make(&c, flags == 4 ? 3 : flags);
        if (flags == 4) { /* without a mesh the flags are dropped */
            dmc_buf_free(&c.buf);
            dmc_buf_init(&c.buf, &c.alloc);
            assert_int_equal(dmc_famc_result_encode_stream(c.r, NULL, 3, &c.buf, &c.stats, &err), DMC_OK);
            assert_int_equal(c.buf.data[1], 0);
        } else {
            assert_int_equal(c.buf.data[1], flags);
        }
        print_message("flags %u: %zu bytes (parts %zu %zu %zu %zu %zu, padding %zu)\n", flags, c.stats.total_bytes,
                      c.stats.part_bytes[0], c.stats.part_bytes[1], c.stats.part_bytes[2], c.stats.part_bytes[3],
                      c.stats.part_bytes[4], c.stats.padding_bytes);
        assert_int_equal(c.stats.total_bytes, c.buf.size);
        assert_int_equal(dmc_famc_stream_decode(c.buf.data, c.buf.size, mesh, NULL, &d, &err), DMC_OK);
        assert_same_symbol_arrays(&c.r->symbols, &d->symbols);
        assert_int_equal(dmc_famc_reconstruct(&d->symbols, &c.alloc, dec, &err), DMC_OK);
        assert_memory_equal(dec, c.r->positions, (size_t)GF * GV * 3 * sizeof *dec);
        dmc_buf_init(&again, &c.alloc);
        assert_int_equal(dmc_famc_result_encode_stream(c.r, mesh, flags == 4 ? 3 : flags, &again, NULL, &err), DMC_OK);
        assert_int_equal(again.size, c.buf.size);
        assert_memory_equal(again.data, c.buf.data, again.size);
        dmc_buf_free(&again);
        dmc_famc_decoded_destroy(d);
        if (mesh) { /* a mesh of another vertex count */
            dmc_famc_mesh other = c.mesh;
            other.vertex_count = GV + 1;
            assert_int_equal(dmc_famc_stream_decode(c.buf.data, c.buf.size, &other, NULL, &d, &err), DMC_ERROR_FORMAT);
            assert_null(d);
            assert_non_null(strstr(err.message, "vertex_count"));
        }
        if (flags & 1) { /* the predictors are needed and missing */
            dmc_famc_mesh tri_only = c.mesh;
            tri_only.predictors = NULL;
            d = (dmc_famc_decoded *)&c; /* overwritten with NULL on error */
            assert_int_equal(dmc_famc_stream_decode(c.buf.data, c.buf.size, &tri_only, NULL, &d, &err),
                             DMC_ERROR_FORMAT);
            assert_null(d);
            assert_non_null(strstr(err.message, "predictors"));
        }
        free(dec);
        stream_case_free(&c);
    }
}

/* Symbols no encoder writes but the stream must carry: large and negative
 * values in every array, explicit clusters (no mesh), weights of any
 * sign; steps whose code does not match are refused. */
static void test_stream_extremes(void **state)
{
    enum { V = 5, F = 3, K = 3 };
    int32_t first[V * 3], translation[F * 3], transform[F * K * 12], residual[F * V * 3], weight[4];
    uint32_t off[V + 1] = {0, 1, 3, 4, 7, 9}, cl[9] = {2, 0, 1, 1, 1, 0, 2, 0, 2};
    dmc_famc_symbols s;
    dmc_famc_step_code code = {0.25, 3.0, 512, 0, -256, 1280, 1808}; /* 256ths; 1808: not a whole octave */
    dmc_famc_decoded *d = NULL;
    dmc_alloc alloc;
    dmc_buf buf;
    dmc_error err = {0};
    size_t i;
    (void)state;
    for (i = 0; i < V * 3; i++)
        first[i] = (int32_t)(i * 2654435761u);
    first[4] = INT32_MIN;
    first[5] = INT32_MAX;
    for (i = 0; i < F * 3; i++)
        translation[i] = (int32_t)i - 4;
    for (i = 0; i < F * K * 12; i++)
        transform[i] = (int32_t)((i * 40503u) % 2001u) - 1000;
    transform[7] = INT32_MAX;
    transform[8] = INT32_MIN;
    for (i = 0; i < F * V * 3; i++)
        residual[i] = i % 7 ? 0 : (int32_t)(i * 977u) - 30000;
    residual[1] = INT32_MIN;
    weight[0] = -31;
    weight[1] = 100000;
    weight[2] = 0;
    weight[3] = INT32_MAX;
    memset(&s, 0, sizeof s);
    s.vertex_count = V;
    s.frame_count = F;
    s.cluster_count = K;
    dmc_famc_step_code_apply(&code, &s);
    s.first = first;
    s.translation = translation;
    s.transform = transform;
    s.weight_offsets = off;
    s.weight_cluster = cl;
    s.weight = weight;
    s.residual = residual;
    dmc_alloc_init(&alloc, NULL);
    dmc_buf_init(&buf, &alloc);
    assert_int_equal(dmc_famc_stream_encode(&s, &code, NULL, 3, &buf, NULL, &err), DMC_OK);
    assert_int_equal(dmc_famc_stream_decode(buf.data, buf.size, NULL, NULL, &d, &err), DMC_OK);
    assert_same_symbol_arrays(&s, &d->symbols);
    dmc_famc_decoded_destroy(d);
    /* a step code that does not give the symbols' steps */
    s.step_residual *= 2.0;
    assert_int_equal(dmc_famc_stream_encode(&s, &code, NULL, 0, &buf, NULL, &err), DMC_ERROR_INVALID_ARGUMENT);
    /* an encode with a fractional exponent has no step code */
    {
        static const float one[3 * 2] = {1, 2, 3, 1.5f, 2, 3};
        dmc_famc_params p;
        dmc_famc_result *r = NULL;
        dmc_famc_params_default(&p);
        p.q_residual = 4.5301; /* not a whole 256th */
        assert_int_equal(dmc_famc_encode(&p, 1, 2, one, NULL, 0, NULL, &r, &err), DMC_OK);
        assert_int_equal(r->step_code_ok, 0);
        assert_int_equal(dmc_famc_result_encode_stream(r, NULL, 0, &buf, NULL, &err), DMC_ERROR_INVALID_ARGUMENT);
        assert_non_null(strstr(err.message, "whole 256ths"));
        dmc_famc_result_destroy(r);
    }
    dmc_buf_free(&buf);
}

/* Every prefix of a stream fails with DMC_ERROR_FORMAT or decodes (the
 * last bytes of a range-coded stream may not be needed), leaking nothing;
 * random bytes and single bit flips never crash and fail cleanly. */
static dmc_status decode_counted(const uint8_t *data, size_t size, const dmc_famc_mesh *mesh, test_counter *c)
{
    dmc_allocator a = {test_count_alloc, test_count_free, c};
    dmc_famc_decoded *d = NULL;
    dmc_error err = {0};
    dmc_status st;
    memset(c, 0, sizeof *c);
    st = dmc_famc_stream_decode(data, size, mesh, &a, &d, &err);
    if (st == DMC_OK) {
        dmc_alloc al;
        float *out = malloc((size_t)d->symbols.frame_count * d->symbols.vertex_count * 3 * sizeof *out);
        dmc_alloc_init(&al, NULL);
        assert_non_null(out);
        assert_int_equal(dmc_famc_reconstruct(&d->symbols, &al, out, &err), DMC_OK);
        free(out);
    } else {
        assert_null(d);
        assert_true(err.message[0] != 0);
    }
    dmc_famc_decoded_destroy(d);
    assert_int_equal(c->current, 0);
    return st;
}

static void test_stream_truncation(void **state)
{
    stream_case c;
    test_counter cnt;
    size_t n, ok = 0;
    (void)state;
    stream_case_make(&c, 3);
    for (n = 0; n < c.buf.size; n++) {
        dmc_status st = decode_counted(c.buf.data, n, &c.mesh, &cnt);
        assert_true(st == DMC_OK || st == DMC_ERROR_FORMAT);
        ok += st == DMC_OK;
    }
    print_message("%zu prefixes of %zu bytes: %zu decode\n", c.buf.size, c.buf.size, ok);
    assert_true(ok < 8);
    stream_case_free(&c);
}

static void test_stream_hostile_bytes(void **state)
{
    stream_case c;
    test_counter cnt;
    uint8_t *bytes;
    size_t i, n, decoded = 0;
    (void)state;
    stream_case_make(&c, 3);
    n = c.buf.size;
    bytes = malloc(n);
    assert_non_null(bytes);
    /* every bit of the header and 3000 of the rest flipped in turn */
    for (i = 0; i < 8 * DMC_FAMC_HEADER_BYTES + 3000; i++) {
        size_t bit = i < 8 * DMC_FAMC_HEADER_BYTES ? i : (size_t)((next_uniform() + 1.0) * 0.5 * (double)(8 * n)) % (8 * n);
        dmc_status st;
        memcpy(bytes, c.buf.data, n);
        bytes[bit / 8] ^= (uint8_t)(1u << (bit % 8));
        st = decode_counted(bytes, n, &c.mesh, &cnt);
        assert_true(st == DMC_OK || st == DMC_ERROR_FORMAT);
        decoded += st == DMC_OK;
    }
    /* the valid header, random bytes after it; random bytes altogether */
    for (i = 0; i < 300; i++) {
        size_t j;
        dmc_status st;
        memcpy(bytes, c.buf.data, DMC_FAMC_HEADER_BYTES);
        for (j = i < 200 ? DMC_FAMC_HEADER_BYTES : 0; j < n; j++)
            bytes[j] = (uint8_t)(next_uniform() * 256.0);
        if (i >= 200)
            bytes[0] = 1;
        st = decode_counted(bytes, n, &c.mesh, &cnt);
        assert_true(st == DMC_OK || st == DMC_ERROR_FORMAT);
        decoded += st == DMC_OK;
    }
    print_message("hostile bytes: %zu of %zu decoded to valid symbols\n", decoded,
                  (size_t)(8 * DMC_FAMC_HEADER_BYTES + 3300));
    free(bytes);
    stream_case_free(&c);
}

/* Headers that claim more than their bytes pay for, or break a field's
 * range, are refused before any allocation; a field that overflows a
 * float is refused by name. */
static void test_stream_header_limits(void **state)
{
    dmc_famc_header h;
    uint8_t bytes[DMC_FAMC_HEADER_BYTES + 64];
    test_counter cnt;
    dmc_allocator a = {test_count_alloc, test_count_free, &cnt};
    dmc_famc_decoded *d = NULL;
    dmc_error err = {0};
    (void)state;
    memset(&h, 0, sizeof h);
    memset(bytes, 0, sizeof bytes);
    h.vertex_count = 1000000;
    h.frame_count = 1000;
    h.cluster_count = 10;
    h.entry_count = 1000000;
    h.steps.length = 1.0;
    h.steps.linear_divisor = 1.0;
    dmc_famc_header_write(&h, bytes);
    memset(&cnt, 0, sizeof cnt);
    assert_int_equal(dmc_famc_stream_decode(bytes, sizeof bytes, NULL, &a, &d, &err), DMC_ERROR_FORMAT);
    assert_non_null(strstr(err.message, "values claimed"));
    assert_int_equal(cnt.allocs, 0);
    /* one value too many for 64 coded bytes, and exactly enough */
    h.vertex_count = 1;
    h.cluster_count = 1;
    h.entry_count = 1;
    h.frame_count = 1;
    assert_int_equal(dmc_famc_claimed_values(&h), 3 + 3 + 12 + 1 + 3);
    h.frame_count = DMC_FAMC_MAX_FRAMES + 1;
    dmc_famc_header_write(&h, bytes);
    assert_int_equal(dmc_famc_stream_decode(bytes, sizeof bytes, NULL, &a, &d, &err), DMC_ERROR_FORMAT);
    assert_non_null(strstr(err.message, "frame_count"));
    /* the most frames: 73,732 values, which 20 coded bytes pay for (the
     * stream has 64), but 19 F^2 = 319M multiply-adds of inverse DCT (4,848
     * bytes) and a 128 MiB table (262,128) */
    h.frame_count = DMC_FAMC_MAX_FRAMES;
    assert_int_equal(dmc_famc_claimed_values(&h), 3 + 3 * 4096 + 12 * 4096 + 1 + 3 * 4096);
    assert_int_equal(dmc_famc_min_coded_bytes(&h), 4096 * 4096 / DMC_FAMC_TABLE_PER_BYTE - 16);
    dmc_famc_header_write(&h, bytes);
    assert_int_equal(dmc_famc_stream_decode(bytes, sizeof bytes, NULL, &a, &d, &err), DMC_ERROR_FORMAT);
    assert_string_equal(err.message, "famc: 4096 frames of 1 vertices and 1 clusters need at least 262128 coded "
                                     "bytes for their inverse DCTs, the stream has 64");
    h.frame_count = 1;
    h.entry_count = 17;
    dmc_famc_header_write(&h, bytes);
    assert_int_equal(dmc_famc_stream_decode(bytes, sizeof bytes, NULL, &a, &d, &err), DMC_ERROR_FORMAT);
    assert_non_null(strstr(err.message, "entry_count"));
    h.entry_count = 1;
    h.steps.length = INFINITY;
    dmc_famc_header_write(&h, bytes);
    assert_int_equal(dmc_famc_stream_decode(bytes, sizeof bytes, NULL, &a, &d, &err), DMC_ERROR_FORMAT);
    h.steps.length = 1e300;
    h.steps.residual = -25600; /* l 2^100 overflows */
    dmc_famc_header_write(&h, bytes);
    assert_int_equal(dmc_famc_stream_decode(bytes, sizeof bytes, NULL, &a, &d, &err), DMC_ERROR_FORMAT);
    assert_non_null(strstr(err.message, "step_residual"));
    h.steps.residual = 0;
    h.steps.length = 1.0;
    dmc_famc_header_write(&h, bytes);
    bytes[0] = 2;
    assert_int_equal(dmc_famc_stream_decode(bytes, sizeof bytes, NULL, &a, &d, &err), DMC_ERROR_FORMAT);
    assert_non_null(strstr(err.message, "version"));
    bytes[0] = 1;
    bytes[46] = 1;
    assert_int_equal(dmc_famc_stream_decode(bytes, sizeof bytes, NULL, &a, &d, &err), DMC_ERROR_FORMAT);
    assert_int_equal(dmc_famc_stream_decode(bytes, 10, NULL, &a, &d, &err), DMC_ERROR_FORMAT);
    assert_int_equal(cnt.allocs, 0);
    /* a residual of a huge step: finite as a double, not as a float */
    {
        int32_t zeros[12] = {0}, res[3] = {0, 2, 0};
        uint32_t off[2] = {0, 1}, cl[1] = {0};
        dmc_famc_symbols s;
        dmc_famc_step_code code = {1e30, 1.0, 0, 0, 0, 0, -25600};
        dmc_alloc al;
        dmc_buf buf;
        memset(&s, 0, sizeof s);
        s.vertex_count = s.frame_count = s.cluster_count = 1;
        dmc_famc_step_code_apply(&code, &s);
        s.first = s.translation = s.transform = s.weight = zeros;
        s.residual = res;
        s.weight_offsets = off;
        s.weight_cluster = cl;
        dmc_alloc_init(&al, NULL);
        dmc_buf_init(&buf, &al);
        assert_int_equal(dmc_famc_stream_encode(&s, &code, NULL, 0, &buf, NULL, &err), DMC_OK);
        assert_true(buf.size >= DMC_FAMC_HEADER_BYTES);
        memset(&cnt, 0, sizeof cnt);
        assert_int_equal(dmc_famc_stream_decode(buf.data, buf.size, NULL, &a, &d, &err), DMC_ERROR_FORMAT);
        assert_non_null(strstr(err.message, "residual"));
        assert_int_equal(cnt.current, 0);
        dmc_buf_free(&buf);
    }
}

/* Every allocation of a stream encode and decode failed in turn. */
static void test_stream_allocation_failures(void **state)
{
    stream_case c;
    test_counter cnt;
    dmc_allocator a = {test_count_alloc, test_count_free, &cnt};
    dmc_alloc al;
    dmc_famc_decoded *d = NULL;
    dmc_error err = {0};
    long i, total;
    (void)state;
    stream_case_make(&c, 3);
    memset(&cnt, 0, sizeof cnt);
    assert_int_equal(dmc_famc_stream_decode(c.buf.data, c.buf.size, &c.mesh, &a, &d, &err), DMC_OK);
    dmc_famc_decoded_destroy(d);
    total = cnt.allocs;
    assert_true(total > 5);
    for (i = 1; i <= total; i++) {
        memset(&cnt, 0, sizeof cnt);
        cnt.fail_at = i;
        assert_int_equal(dmc_famc_stream_decode(c.buf.data, c.buf.size, &c.mesh, &a, &d, &err),
                         DMC_ERROR_OUT_OF_MEMORY);
        assert_null(d);
        assert_int_equal(cnt.current, 0);
    }
    dmc_alloc_init(&al, &a);
    for (i = 1; i < 100; i++) {
        dmc_buf buf;
        dmc_status st;
        memset(&cnt, 0, sizeof cnt);
        cnt.fail_at = i;
        dmc_buf_init(&buf, &al);
        st = dmc_famc_result_encode_stream(c.r, &c.mesh, 3, &buf, NULL, &err);
        dmc_buf_free(&buf);
        assert_int_equal(cnt.current, 0);
        if (st == DMC_OK)
            break;
        assert_int_equal(st, DMC_ERROR_OUT_OF_MEMORY);
    }
    assert_true(i > 5 && i < 100);
    stream_case_free(&c);
}

/* chickenCrossing in CONN's decoder order (its triangles and predictors
 * as the decoder gets them) at the defaults: an exact round trip, the
 * positions bit for bit, and the size pinned (the coder is deterministic). */
static void test_stream_chicken(void **state)
{
    dmc_animation *a = load_shared_sequence("chickenCrossing");
    uint32_t V = dmc_animation_vertex_count(a), F = dmc_animation_frame_count(a), T = dmc_animation_triangle_count(a);
    uint32_t *n2o = malloc((size_t)V * sizeof *n2o), *tri = NULL, *pred = NULL, i, f;
    float *pos = malloc((size_t)F * V * 3 * sizeof *pos), *dec = malloc((size_t)F * V * 3 * sizeof *dec);
    dmc_alloc al;
    dmc_buf conn, buf;
    dmc_famc_params p;
    dmc_famc_result *r = NULL;
    dmc_famc_decoded *d = NULL;
    dmc_famc_mesh mesh;
    dmc_famc_stream_stats st;
    dmc_error err = {0};
    (void)state;
    dmc_alloc_init(&al, NULL);
    dmc_buf_init(&conn, &al);
    assert_int_equal(dmc_connectivity_encode(&al, V, dmc_animation_triangles(a), T, &conn, n2o, NULL, &err), DMC_OK);
    assert_int_equal(dmc_connectivity_decode(&al, conn.data, conn.size, V, T, &tri, &pred, &err), DMC_OK);
    for (f = 0; f < F; f++)
        for (i = 0; i < V; i++)
            memcpy(pos + ((size_t)f * V + i) * 3, dmc_animation_positions_const(a) + ((size_t)f * V + n2o[i]) * 3,
                   3 * sizeof *pos);
    dmc_famc_params_default(&p);
    assert_int_equal(dmc_famc_encode(&p, V, F, pos, tri, T, NULL, &r, &err), DMC_OK);
    mesh.vertex_count = V;
    mesh.triangles = tri;
    mesh.triangle_count = T;
    mesh.predictors = pred;
    dmc_buf_init(&buf, &al);
    assert_int_equal(dmc_famc_result_encode_stream(r, &mesh, DMC_FAMC_FLAG_PARALLELOGRAM | DMC_FAMC_FLAG_NEIGHBOURS,
                                                   &buf, &st, &err), DMC_OK);
    print_message("chickenCrossing: %zu bytes, %.4f bpfv (first %zu, translations %zu, clusters %zu, transforms %zu, "
                  "residuals %zu)\n", buf.size, 8.0 * (double)buf.size / ((double)F * V), st.part_bytes[0],
                  st.part_bytes[1], st.part_bytes[2], st.part_bytes[3], st.part_bytes[4]);
    assert_int_equal(buf.size, CHICKEN_STREAM_BYTES);
    assert_int_equal(dmc_famc_stream_decode(buf.data, buf.size, &mesh, NULL, &d, &err), DMC_OK);
    assert_same_symbol_arrays(&r->symbols, &d->symbols);
    assert_int_equal(dmc_famc_reconstruct(&d->symbols, &al, dec, &err), DMC_OK);
    assert_memory_equal(dec, r->positions, (size_t)F * V * 3 * sizeof *dec);
    dmc_famc_decoded_destroy(d);
    dmc_famc_result_destroy(r);
    dmc_buf_free(&buf);
    dmc_buf_free(&conn);
    dmc_free(&al, tri);
    dmc_free(&al, pred);
    free(n2o);
    free(pos);
    free(dec);
    dmc_animation_destroy(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cos_accuracy),
        cmocka_unit_test(test_dct_round_trip),
        cmocka_unit_test(test_dct_inverse_order),
        cmocka_unit_test(test_ridge_fit),
        cmocka_unit_test(test_segment_piecewise_affine),
        cmocka_unit_test(test_closed_loop_and_determinism),
        cmocka_unit_test(test_allocation_failures),
        cmocka_unit_test(test_tiny_inputs),
        cmocka_unit_test(test_check),
        cmocka_unit_test(test_chicken_defaults),
        cmocka_unit_test(test_stream_round_trip),
        cmocka_unit_test(test_stream_extremes),
        cmocka_unit_test(test_stream_truncation),
        cmocka_unit_test(test_stream_hostile_bytes),
        cmocka_unit_test(test_stream_header_limits),
        cmocka_unit_test(test_stream_allocation_failures),
        cmocka_unit_test(test_stream_chicken),
    };
    if (getenv("FAMC_TEST_FILTER")) /* e.g. "test_stream_*" under valgrind */
        cmocka_set_test_filter(getenv("FAMC_TEST_FILTER"));
    return cmocka_run_group_tests(tests, NULL, NULL);
}
