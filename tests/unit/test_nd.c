/*
 * test_nd.c - the nested-dissection ordering (c/dec/nd.c) and its use by
 * the sparse Cholesky (dmc_cholesky_analyze_opts): valid permutations on
 * varied graphs, dense rows, determinism, the fill on 2D grids against
 * AMD's, solutions that match AMD's, the default left unchanged, and
 * allocation failures.
 */
#include "testutil.h"

#include "amd.h"
#include "cholesky.h"
#include "nd.h"

/* ---- graphs ------------------------------------------------------------------- */

typedef struct graph {
    int32_t n;
    size_t *gp;
    int32_t *gi;
} graph;

typedef struct edges {
    size_t count, cap;
    int32_t *e; /* pairs */
} edges;

static void edge_add(edges *E, int32_t a, int32_t b)
{
    if (a == b)
        return;
    if (E->count == E->cap) {
        E->cap = E->cap ? 2 * E->cap : 64;
        E->e = realloc(E->e, E->cap * 2 * sizeof *E->e);
        assert_non_null(E->e);
    }
    E->e[2 * E->count] = a;
    E->e[2 * E->count + 1] = b;
    E->count++;
}

static int cmp_i32(const void *p, const void *q)
{
    int32_t a = *(const int32_t *)p, b = *(const int32_t *)q;
    return a < b ? -1 : a > b;
}

/* The symmetric adjacency of the edges (duplicates merged), under the
 * relabelling label[] (NULL: none); frees E. */
static graph from_edges(int32_t n, edges *E, const int32_t *label)
{
    graph g;
    size_t k, *pos;
    int32_t v;
    g.n = n;
    g.gp = calloc((size_t)n + 1, sizeof *g.gp);
    pos = calloc((size_t)n + 1, sizeof *pos);
    assert_true(g.gp && pos);
    for (k = 0; k < E->count; k++) {
        g.gp[(label ? label[E->e[2 * k]] : E->e[2 * k]) + 1]++;
        g.gp[(label ? label[E->e[2 * k + 1]] : E->e[2 * k + 1]) + 1]++;
    }
    for (v = 0; v < n; v++)
        g.gp[v + 1] += g.gp[v];
    g.gi = malloc((g.gp[n] + 1) * sizeof *g.gi);
    assert_non_null(g.gi);
    for (v = 0; v < n; v++)
        pos[v] = g.gp[v];
    for (k = 0; k < E->count; k++) {
        int32_t a = E->e[2 * k], b = E->e[2 * k + 1];
        if (label) {
            a = label[a];
            b = label[b];
        }
        g.gi[pos[a]++] = b;
        g.gi[pos[b]++] = a;
    }
    /* sort and dedupe each list, compacting */
    {
        size_t w = 0, start = 0;
        for (v = 0; v < n; v++) {
            size_t b = start, e = g.gp[v + 1], i;
            qsort(g.gi + b, e - b, sizeof *g.gi, cmp_i32);
            start = e;
            g.gp[v] = w;
            for (i = b; i < e; i++)
                if (i == b || g.gi[i] != g.gi[i - 1])
                    g.gi[w++] = g.gi[i];
        }
        g.gp[n] = w;
    }
    free(pos);
    free(E->e);
    memset(E, 0, sizeof *E);
    return g;
}

static void graph_free(graph *g)
{
    free(g->gp);
    free(g->gi);
}

/* r x c grid, 5-point (diag = 0) or 9-point (diag = 1) stencil, vertices
 * numbered from offset. */
static void grid_edges(edges *E, int32_t offset, int32_t r, int32_t c, int diag)
{
    int32_t i, j;
    for (i = 0; i < r; i++)
        for (j = 0; j < c; j++) {
            int32_t v = offset + i * c + j;
            if (j + 1 < c)
                edge_add(E, v, v + 1);
            if (i + 1 < r)
                edge_add(E, v, v + c);
            if (diag && i + 1 < r && j + 1 < c)
                edge_add(E, v, v + c + 1);
            if (diag && i + 1 < r && j > 0)
                edge_add(E, v, v + c - 1);
        }
}

static graph grid(int32_t r, int32_t c, int diag)
{
    edges E = {0, 0, NULL};
    grid_edges(&E, 0, r, c, diag);
    return from_edges(r * c, &E, NULL);
}

static uint64_t rng = 88172645463325252ull;

static uint32_t xorshift(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (uint32_t)(rng >> 11);
}

/* a random permutation of 0..n-1 (malloc'ed) */
static int32_t *shuffle(int32_t n)
{
    int32_t *p = malloc(((size_t)n + 1) * sizeof *p), i;
    assert_non_null(p);
    for (i = 0; i < n; i++)
        p[i] = i;
    for (i = n - 1; i > 0; i--) {
        int32_t j = (int32_t)(xorshift() % (uint32_t)(i + 1)), t = p[i];
        p[i] = p[j];
        p[j] = t;
    }
    return p;
}

/* ---- orderings ---------------------------------------------------------------- */

static void assert_permutation(const int32_t *perm, int32_t n)
{
    unsigned char *seen = calloc((size_t)n + 1, 1);
    int32_t k;
    assert_non_null(seen);
    for (k = 0; k < n; k++) {
        assert_true(perm[k] >= 0 && perm[k] < n);
        assert_false(seen[perm[k]]);
        seen[perm[k]] = 1;
    }
    free(seen);
}

/* ND-orders g (leaf as given), checks the permutation, returns it */
static int32_t *nd(const graph *g, int32_t leaf, int32_t *ndense)
{
    dmc_alloc al;
    int32_t *perm = malloc(((size_t)g->n + 1) * sizeof *perm), d = -1;
    assert_non_null(perm);
    dmc_alloc_init(&al, NULL);
    assert_int_equal(dmc_nd_order(&al, g->n, g->gp, g->gi, leaf, perm, &d), DMC_OK);
    assert_permutation(perm, g->n);
    if (ndense)
        *ndense = d;
    return perm;
}

static void check_graph(const graph *g, const char *name)
{
    static const int32_t leaves[] = {0, 1, 8, 64, 100000};
    size_t k;
    for (k = 0; k < sizeof leaves / sizeof *leaves; k++) {
        int32_t d1, d2, *p1 = nd(g, leaves[k], &d1), *p2 = nd(g, leaves[k], &d2);
        /* deterministic: the same order twice */
        assert_int_equal(d1, d2);
        assert_memory_equal(p1, p2, (size_t)g->n * sizeof *p1);
        free(p1);
        free(p2);
    }
    print_message("%s: n = %d, %zu edges: valid and reproducible\n", name, g->n, g->gp[g->n] / 2);
}

static void test_varied_graphs(void **state)
{
    graph g;
    edges E = {0, 0, NULL};
    int32_t i, *label;
    (void)state;

    /* empty and single-vertex graphs */
    {
        size_t gp0[1] = {0}, gp1[2] = {0, 0};
        int32_t gi[1] = {0}, perm[1] = {-1}, d = -1;
        dmc_alloc al;
        dmc_alloc_init(&al, NULL);
        assert_int_equal(dmc_nd_order(&al, 0, gp0, gi, 0, perm, &d), DMC_OK);
        assert_int_equal(d, 0);
        assert_int_equal(dmc_nd_order(&al, 1, gp1, gi, 0, perm, &d), DMC_OK);
        assert_int_equal(perm[0], 0);
        assert_int_equal(d, 0);
    }
    /* no edges at all */
    g = from_edges(1000, &E, NULL);
    check_graph(&g, "1000 isolated vertices");
    graph_free(&g);
    /* path */
    for (i = 0; i + 1 < 2000; i++)
        edge_add(&E, i, i + 1);
    g = from_edges(2000, &E, NULL);
    check_graph(&g, "path");
    graph_free(&g);
    /* grids, the 9-point one with shuffled labels */
    g = grid(30, 40, 0);
    check_graph(&g, "30 x 40 grid");
    graph_free(&g);
    grid_edges(&E, 0, 45, 45, 1);
    label = shuffle(45 * 45);
    g = from_edges(45 * 45, &E, label);
    free(label);
    check_graph(&g, "45 x 45 9-point grid, shuffled");
    graph_free(&g);
    /* complete graphs: below and above the leaf size (no separator) */
    for (i = 0; i < 2; i++) {
        int32_t n = i ? 300 : 20, a, b;
        for (a = 0; a < n; a++)
            for (b = a + 1; b < n; b++)
                edge_add(&E, a, b);
        g = from_edges(n, &E, NULL);
        check_graph(&g, i ? "K300" : "K20");
        graph_free(&g);
    }
    /* disconnected: two grids, a path, a triangle and isolated vertices,
     * labels shuffled */
    grid_edges(&E, 0, 20, 20, 0);
    grid_edges(&E, 400, 25, 30, 1);
    for (i = 0; i + 1 < 300; i++)
        edge_add(&E, 1150 + i, 1151 + i);
    edge_add(&E, 1450, 1451);
    edge_add(&E, 1451, 1452);
    edge_add(&E, 1450, 1452);
    label = shuffle(1500);
    g = from_edges(1500, &E, label);
    free(label);
    check_graph(&g, "components");
    graph_free(&g);
    /* many small components (pairs): grouped into AMD leaves */
    for (i = 0; i + 1 < 5000; i += 2)
        edge_add(&E, i, i + 1);
    g = from_edges(5000, &E, NULL);
    check_graph(&g, "2500 pairs");
    graph_free(&g);
}

static void test_dense_rows(void **state)
{
    /* a star's hub is dense (degree > max(16, 10 sqrt n)): ordered last, as
     * AMD does; a ring around the hub keeps the rest connected */
    edges E = {0, 0, NULL};
    graph g;
    int32_t i, n = 3000, d, da, *perm, *pa = malloc((size_t)n * sizeof *pa);
    dmc_alloc al;
    (void)state;
    assert_non_null(pa);
    for (i = 1; i < n; i++) {
        edge_add(&E, 0, i);
        edge_add(&E, i, i + 1 < n ? i + 1 : 1);
    }
    g = from_edges(n, &E, NULL);
    check_graph(&g, "star with a rim");
    perm = nd(&g, 0, &d);
    dmc_alloc_init(&al, NULL);
    assert_int_equal(dmc_amd_order(&al, n, g.gp, g.gi, pa, &da), DMC_OK);
    assert_int_equal(d, 1);
    assert_int_equal(da, 1);
    assert_int_equal(perm[n - 1], 0);
    free(perm);
    free(pa);
    graph_free(&g);
}

/* ---- through the Cholesky ------------------------------------------------------ */

typedef struct csc {
    uint32_t n, *cp, *ri;
    double *val;
} csc;

/* shift I + Laplacian of g: lower triangle by columns */
static csc laplacian(const graph *g, double shift)
{
    csc A;
    int32_t v;
    size_t p, nz = 0;
    A.n = (uint32_t)g->n;
    A.cp = malloc(((size_t)g->n + 1) * sizeof *A.cp);
    A.ri = malloc((g->gp[g->n] / 2 + (size_t)g->n + 1) * sizeof *A.ri);
    A.val = malloc((g->gp[g->n] / 2 + (size_t)g->n + 1) * sizeof *A.val);
    assert_true(A.cp && A.ri && A.val);
    A.cp[0] = 0;
    for (v = 0; v < g->n; v++) {
        A.ri[nz] = (uint32_t)v;
        A.val[nz++] = shift + (double)(g->gp[v + 1] - g->gp[v]);
        for (p = g->gp[v]; p < g->gp[v + 1]; p++)
            if (g->gi[p] > v) {
                A.ri[nz] = (uint32_t)g->gi[p];
                A.val[nz++] = -1.0;
            }
        A.cp[v + 1] = (uint32_t)nz;
    }
    return A;
}

static void csc_free(csc *A)
{
    free(A->cp);
    free(A->ri);
    free(A->val);
}

static dmc_cholesky *analyze(const csc *A, dmc_cholesky_ordering ord, uint32_t leaf, uint32_t min_n)
{
    dmc_cholesky_options o;
    dmc_cholesky *ch = NULL;
    dmc_error err = {0};
    o.ordering = ord;
    o.nd_leaf = leaf;
    o.nd_min_n = min_n;
    if (dmc_cholesky_analyze_opts(NULL, A->n, A->cp, A->ri, &o, &ch, &err) != DMC_OK)
        fail_msg("analyze: %s", err.message);
    return ch;
}

static void test_grid_fill(void **state)
{
    /* nnz(L) on 2D grids against bounds: the measured figures plus 3%
     * (100 x 100 5-point: ND 213933, AMD 206332; 200 x 200 5-point: ND
     * 1053409, AMD 1081911; 100 x 100 9-point: ND 354457, AMD 306189). ND
     * fills less than AMD from about 150 x 150 on the 5-point grid; on the
     * 9-point grid its separators come out slanted (a straight cut is not
     * found from the BFS and grown initial separators), and it fills more
     * than AMD: documented, not hidden. */
    static const struct {
        int32_t side;
        int diag, beats_amd;
        uint64_t bound;
    } cases[] = {{100, 0, 0, 220400}, {200, 0, 1, 1085000}, {100, 1, 0, 365100}};
    size_t k;
    (void)state;
    for (k = 0; k < sizeof cases / sizeof *cases; k++) {
        graph g = grid(cases[k].side, cases[k].side, cases[k].diag);
        csc A = laplacian(&g, 0.01);
        dmc_cholesky *ca = analyze(&A, DMC_CHOLESKY_ORDER_AMD, 0, 0);
        dmc_cholesky *cn = analyze(&A, DMC_CHOLESKY_ORDER_ND, 0, 0);
        dmc_cholesky_info ia, in;
        dmc_cholesky_get_info(ca, &ia);
        dmc_cholesky_get_info(cn, &in);
        print_message("%d x %d %d-point grid: nnz(L) AMD %llu, ND %llu; flops AMD %.3g, ND %.3g\n",
                      cases[k].side, cases[k].side, cases[k].diag ? 9 : 5,
                      (unsigned long long)ia.nnz_l, (unsigned long long)in.nnz_l,
                      (double)ia.flops, (double)in.flops);
        assert_int_equal(ia.ordering, DMC_CHOLESKY_ORDER_AMD);
        assert_int_equal(in.ordering, DMC_CHOLESKY_ORDER_ND);
        assert_true(in.nnz_l < cases[k].bound);
        if (cases[k].beats_amd) {
            assert_true(in.nnz_l < ia.nnz_l);
            assert_true(in.flops < ia.flops);
        }
        dmc_cholesky_destroy(ca);
        dmc_cholesky_destroy(cn);
        csc_free(&A);
        graph_free(&g);
    }
}

static double *solve(const csc *A, dmc_cholesky *ch, const double *B, uint32_t R)
{
    dmc_error err = {0};
    double *X = malloc((size_t)A->n * R * sizeof *X);
    assert_non_null(X);
    memcpy(X, B, (size_t)A->n * R * sizeof *X);
    if (dmc_cholesky_numeric(ch, A->val, &err) != DMC_OK ||
        dmc_cholesky_solve(ch, X, R, &err) != DMC_OK)
        fail_msg("factor/solve: %s", err.message);
    return X;
}

static void test_solution_matches_amd(void **state)
{
    /* a shuffled 9-point grid and a 5-point one with components */
    edges E = {0, 0, NULL};
    int t;
    (void)state;
    for (t = 0; t < 2; t++) {
        graph g;
        csc A;
        uint32_t R = 3, i;
        double *B, *Xa, *Xn, num = 0, den = 0;
        dmc_cholesky *ca, *cn;
        if (t == 0) {
            int32_t *label = shuffle(80 * 90);
            grid_edges(&E, 0, 80, 90, 1);
            g = from_edges(80 * 90, &E, label);
            free(label);
        } else {
            grid_edges(&E, 0, 50, 50, 0);
            grid_edges(&E, 2500, 40, 70, 0);
            g = from_edges(2500 + 2800 + 7, &E, NULL);
        }
        A = laplacian(&g, 0.05);
        B = malloc((size_t)A.n * R * sizeof *B);
        assert_non_null(B);
        for (i = 0; i < A.n * R; i++)
            B[i] = (double)(xorshift() % 2001) / 1000.0 - 1.0;
        ca = analyze(&A, DMC_CHOLESKY_ORDER_AMD, 0, 0);
        cn = analyze(&A, DMC_CHOLESKY_ORDER_ND, 32, 0);
        Xa = solve(&A, ca, B, R);
        Xn = solve(&A, cn, B, R);
        for (i = 0; i < A.n * R; i++) {
            num += (Xa[i] - Xn[i]) * (Xa[i] - Xn[i]);
            den += Xa[i] * Xa[i];
        }
        print_message("n = %u: ND against AMD solution, relative difference %.2e\n", A.n,
                      sqrt(num / den));
        assert_true(sqrt(num / den) < 1e-12);
        /* the ND factor is reproducible bit for bit */
        {
            dmc_cholesky *c2 = analyze(&A, DMC_CHOLESKY_ORDER_ND, 32, 0);
            double *X2 = solve(&A, c2, B, R);
            assert_memory_equal(X2, Xn, (size_t)A.n * R * sizeof *X2);
            assert_memory_equal(dmc_cholesky_permutation(c2), dmc_cholesky_permutation(cn),
                                (size_t)A.n * sizeof(uint32_t));
            free(X2);
            dmc_cholesky_destroy(c2);
        }
        free(B);
        free(Xa);
        free(Xn);
        dmc_cholesky_destroy(ca);
        dmc_cholesky_destroy(cn);
        csc_free(&A);
        graph_free(&g);
    }
}

static void test_default_and_auto(void **state)
{
    /* NULL options and AMD are dmc_cholesky_analyze exactly; AUTO switches
     * on n */
    graph g = grid(60, 70, 1);
    csc A = laplacian(&g, 0.01);
    dmc_cholesky *c0 = NULL, *c1 = NULL, *ca, *cn;
    dmc_error err = {0};
    dmc_cholesky_info i0, ia, in;
    (void)state;
    assert_int_equal(dmc_cholesky_analyze(NULL, A.n, A.cp, A.ri, &c0, &err), DMC_OK);
    assert_int_equal(dmc_cholesky_analyze_opts(NULL, A.n, A.cp, A.ri, NULL, &c1, &err), DMC_OK);
    ca = analyze(&A, DMC_CHOLESKY_ORDER_AUTO, 0, A.n + 1);
    cn = analyze(&A, DMC_CHOLESKY_ORDER_AUTO, 0, A.n);
    dmc_cholesky_get_info(c0, &i0);
    dmc_cholesky_get_info(ca, &ia);
    dmc_cholesky_get_info(cn, &in);
    assert_int_equal(i0.ordering, DMC_CHOLESKY_ORDER_AMD);
    assert_int_equal(ia.ordering, DMC_CHOLESKY_ORDER_AMD);
    assert_int_equal(in.ordering, DMC_CHOLESKY_ORDER_ND);
    assert_memory_equal(dmc_cholesky_permutation(c0), dmc_cholesky_permutation(c1),
                        (size_t)A.n * sizeof(uint32_t));
    assert_memory_equal(dmc_cholesky_permutation(c0), dmc_cholesky_permutation(ca),
                        (size_t)A.n * sizeof(uint32_t));
    dmc_cholesky_destroy(c0);
    dmc_cholesky_destroy(c1);
    dmc_cholesky_destroy(ca);
    dmc_cholesky_destroy(cn);
    csc_free(&A);
    graph_free(&g);
}

/* ---- allocation failures -------------------------------------------------------- */

static void test_out_of_memory(void **state)
{
    /* two components, one large enough to be dissected down to leaves */
    edges E = {0, 0, NULL};
    graph g;
    int32_t *ref, *perm, d;
    int k, ok = 0, oom = 0;
    (void)state;
    grid_edges(&E, 0, 24, 24, 1);
    grid_edges(&E, 576, 3, 3, 0);
    g = from_edges(576 + 9, &E, NULL);
    ref = nd(&g, 16, NULL);
    perm = malloc((size_t)g.n * sizeof *perm);
    assert_non_null(perm);
    for (k = 1; k < 100000 && !ok; k++) {
        test_counter c = {0, 0, 0, 0, k};
        dmc_allocator user = {test_count_alloc, test_count_free, &c};
        dmc_alloc al;
        dmc_status st;
        dmc_alloc_init(&al, &user);
        st = dmc_nd_order(&al, g.n, g.gp, g.gi, 16, perm, &d);
        if (st == DMC_OK) {
            assert_memory_equal(perm, ref, (size_t)g.n * sizeof *perm);
            ok = 1;
        } else {
            assert_int_equal(st, DMC_ERROR_OUT_OF_MEMORY);
            oom++;
        }
        assert_int_equal(c.allocs, c.frees);
        assert_int_equal(c.current, 0);
    }
    print_message("%d allocation failures handled\n", oom);
    assert_true(ok && oom > 50);
    free(ref);
    free(perm);
    graph_free(&g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_varied_graphs),
        cmocka_unit_test(test_dense_rows),
        cmocka_unit_test(test_grid_fill),
        cmocka_unit_test(test_solution_matches_amd),
        cmocka_unit_test(test_default_and_auto),
        cmocka_unit_test(test_out_of_memory),
    };
    return cmocka_run_group_tests_name("nd", tests, NULL, NULL);
}
