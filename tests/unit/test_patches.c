/*
 * test_patches.c - the Laplacian's patches (c/dec/patches.c) and the solve
 * patch by patch (c/dec/lap_factor.c), against FORMAT.md "Patches"
 * written out with dense matrices.
 */
#include "testutil.h"

#include "laplacian.h"
#include "patches.h"

#include <math.h>

static dmc_alloc al; /* the library's default allocator, set up in main */

/* An nx x ny grid (two triangles a cell), then `islands` lone triangles. */
static uint32_t *grid(uint32_t nx, uint32_t ny, uint32_t islands, uint32_t *V, uint32_t *T)
{
    uint32_t *t = malloc(((size_t)2 * nx * ny + islands) * 3 * sizeof *t), i, j, k = 0;
    for (j = 0; j + 1 < ny; j++)
        for (i = 0; i + 1 < nx; i++) {
            uint32_t a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
            t[k++] = a; t[k++] = b; t[k++] = d;
            t[k++] = a; t[k++] = d; t[k++] = c;
        }
    for (i = 0; i < islands; i++) {
        t[k++] = nx * ny + 3 * i;
        t[k++] = nx * ny + 3 * i + 1;
        t[k++] = nx * ny + 3 * i + 2;
    }
    *V = nx * ny + 3 * islands;
    *T = k / 3;
    return t;
}

/* Vertices of patch p that a search within p reaches from its lowest. */
static uint32_t reached_within(const dmc_laplacian *full, const uint32_t *label, uint32_t p)
{
    uint32_t V = full->vertex_count, *queue = malloc(V * sizeof *queue), head = 0, tail = 0, v, k;
    unsigned char *seen = calloc(V, 1);
    for (v = 0; v < V && label[v] != p; v++)
        ;
    seen[v] = 1;
    queue[tail++] = v;
    while (head < tail) {
        uint32_t x = queue[head++];
        for (k = full->offsets[x]; k < full->offsets[x + 1]; k++) {
            uint32_t y = full->neighbours[k];
            if (label[y] == p && !seen[y]) {
                seen[y] = 1;
                queue[tail++] = y;
            }
        }
    }
    free(queue);
    free(seen);
    return tail;
}

/* The labels of an nx x ny grid in patches of P: numbered by their lowest
 * vertex, each connected, none under P / 4 (the grid is one component),
 * the same again; their sizes into sizes (count returned). */
static uint32_t grid_labels(uint32_t nx, uint32_t ny, uint32_t P, uint32_t *sizes, uint32_t most)
{
    uint32_t V, T, *tris = grid(nx, ny, 0, &V, &T), *label = malloc(V * sizeof *label);
    uint32_t *again = malloc(V * sizeof *again), *s1 = malloc(V * sizeof *s1), *s2 = malloc(V * sizeof *s2);
    uint32_t count, p, v, next = 0;
    dmc_laplacian full;
    dmc_error err = {0};
    assert_int_equal(dmc_laplacian_build(&al, V, tris, T, 0, NULL, 0, &full, &err), DMC_OK);
    count = dmc_patch_labels(V, full.offsets, full.neighbours, P, label, s1, s2);
    assert_true(count <= most);
    memset(sizes, 0, most * sizeof *sizes);
    for (v = 0; v < V; v++) {
        assert_true(label[v] <= next); /* first appearances in order */
        if (label[v] == next)
            next++;
        sizes[label[v]]++;
    }
    for (p = 0; p < count; p++) {
        assert_int_equal(reached_within(&full, label, p), sizes[p]);
        assert_true(sizes[p] >= P / 4);
    }
    assert_int_equal(dmc_patch_labels(V, full.offsets, full.neighbours, P, again, s1, s2), count);
    assert_memory_equal(again, label, V * sizeof *label);
    dmc_laplacian_free(&al, &full);
    free(tris);
    free(label);
    free(again);
    free(s1);
    free(s2);
    return count;
}

/* Pinned: other sizes mean other labels, hence other decoded bits. A
 * 64 x 64 grid splits into 16 searches of 256; on a 37 x 29 grid the last
 * search reaches 49 vertices (under 64), which join a neighbour. */
static void test_labels_grid(void **state)
{
    uint32_t sizes[32], i;
    static const uint32_t odd[4] = {256, 256, 256, 305};
    (void)state;
    assert_int_equal(grid_labels(64, 64, 256, sizes, 32), 16);
    for (i = 0; i < 16; i++)
        assert_int_equal(sizes[i], 256);
    assert_int_equal(grid_labels(37, 29, 256, sizes, 32), 4);
    assert_memory_equal(sizes, odd, sizeof odd);
}

/* Lone triangles (components under P / 4) are gathered into patches of at
 * least P / 4, so that a hostile file of many small components makes few
 * patches; the grid's patches keep theirs. */
static void test_labels_islands(void **state)
{
    uint32_t V, T, *tris = grid(20, 20, 50, &V, &T), *label = malloc(V * sizeof *label);
    uint32_t *s1 = malloc(V * sizeof *s1), *s2 = malloc(V * sizeof *s2), count, v;
    dmc_laplacian full;
    dmc_error err = {0};
    (void)state;
    assert_int_equal(dmc_laplacian_build(&al, V, tris, T, 0, NULL, 0, &full, &err), DMC_OK);
    assert_int_equal(full.component_count, 51);
    count = dmc_patch_labels(V, full.offsets, full.neighbours, 256, label, s1, s2);
    /* the grid's 400 vertices: a region of 256 and one of 144 (>= 64);
     * 50 triangles of 3: gathered 22 at a time (66 >= 64): 22, 22, 6 */
    assert_int_equal(count, 5);
    for (v = 400; v < 400 + 66; v++)
        assert_int_equal(label[v], 2);
    for (v = 400 + 132; v < V; v++)
        assert_int_equal(label[v], 4);
    dmc_laplacian_free(&al, &full);
    free(tris);
    free(label);
    free(s1);
    free(s2);
}

/* Dense Cholesky solve of the n x n SPD matrix a (row-major, overwritten)
 * for the n x m right-hand sides b (row-major, overwritten). */
static void dense_solve(double *a, uint32_t n, double *b, uint32_t m)
{
    uint32_t i, j, k;
    for (j = 0; j < n; j++) {
        double d = a[j * n + j];
        for (k = 0; k < j; k++)
            d -= a[j * n + k] * a[j * n + k];
        assert_true(d > 0);
        a[j * n + j] = sqrt(d);
        for (i = j + 1; i < n; i++) {
            double s = a[i * n + j];
            for (k = 0; k < j; k++)
                s -= a[i * n + k] * a[j * n + k];
            a[i * n + j] = s / a[j * n + j];
        }
    }
    for (k = 0; k < m; k++) {
        for (i = 0; i < n; i++) {
            double s = b[i * m + k];
            for (j = 0; j < i; j++)
                s -= a[i * n + j] * b[j * m + k];
            b[i * m + k] = s / a[i * n + i];
        }
        for (i = n; i-- > 0;) {
            double s = b[i * m + k];
            for (j = i + 1; j < n; j++)
                s -= a[j * n + i] * b[j * m + k];
            b[i * m + k] = s / a[i * n + i];
        }
    }
}

/* FORMAT.md's solve, patch after patch, with dense matrices: the patch's
 * rows [L_p; A_p], the right-hand side with the earlier patches' solution,
 * the normal equations solved. Solution x: V x m, row-major. */
static void reference_solve(const dmc_laplacian *lap, const int32_t *q, uint32_t m, const double *steps, double *x)
{
    uint32_t V = lap->vertex_count, N = lap->anchor_count, p, v, k, r, j;
    uint32_t *local = malloc(V * sizeof *local);
    for (p = 0; p < lap->patch_count; p++) {
        uint32_t n = 0, na = 0, rows, i;
        double *l, *y, *a, *b;
        for (v = 0; v < V; v++)
            if (lap->patch[v] == p)
                local[v] = n++;
        for (r = 0; r < N; r++)
            na += lap->patch[lap->anchors[r]] == p;
        rows = n + na;
        l = calloc((size_t)rows * n, sizeof *l);
        y = calloc((size_t)rows * m, sizeof *y);
        a = calloc((size_t)n * n, sizeof *a);
        b = calloc((size_t)n * m, sizeof *b);
        for (v = 0; v < V; v++) {
            uint32_t i0, deg = lap->offsets[v + 1] - lap->offsets[v];
            if (lap->patch[v] != p)
                continue;
            i0 = local[v];
            l[(size_t)i0 * n + i0] = 1.0;
            for (j = 0; j < m; j++)
                y[(size_t)i0 * m + j] = q[(size_t)v * m + j] * steps[v];
            for (k = lap->offsets[v]; k < lap->offsets[v + 1]; k++) {
                uint32_t u = lap->neighbours[k];
                double w = 1.0 / deg;
                if (lap->patch[u] == p)
                    l[(size_t)i0 * n + local[u]] -= w;
                else
                    for (j = 0; j < m; j++)
                        y[(size_t)i0 * m + j] += w * x[(size_t)u * m + j];
            }
        }
        for (r = 0, i = n; r < N; r++)
            if (lap->patch[lap->anchors[r]] == p) {
                l[(size_t)i * n + local[lap->anchors[r]]] = 1.0;
                for (j = 0; j < m; j++)
                    y[(size_t)i * m + j] = q[((size_t)V + r) * m + j] * steps[V + r];
                i++;
            }
        for (i = 0; i < n; i++) {
            uint32_t c;
            for (c = 0; c < n; c++)
                for (k = 0; k < rows; k++)
                    a[(size_t)i * n + c] += l[(size_t)k * n + i] * l[(size_t)k * n + c];
            for (j = 0; j < m; j++)
                for (k = 0; k < rows; k++)
                    b[(size_t)i * m + j] += l[(size_t)k * n + i] * y[(size_t)k * m + j];
        }
        dense_solve(a, n, b, m);
        for (v = 0; v < V; v++)
            if (lap->patch[v] == p)
                for (j = 0; j < m; j++)
                    x[(size_t)v * m + j] = b[(size_t)local[v] * m + j];
        free(l);
        free(y);
        free(a);
        free(b);
    }
    free(local);
}

/* The library's solve with patches agrees with the reference to rounding,
 * and differs from the whole mesh's solve (the seams are solved from one
 * side); each row lists only neighbours in its own or an earlier patch. */
static void test_patched_solve(void **state)
{
    uint32_t V, T, *tris = grid(24, 20, 0, &V, &T), anchors[8], N = 0, i, v, k, m = 3;
    dmc_laplacian lap, whole;
    dmc_lap_factor *f = NULL, *fw = NULL;
    dmc_cholesky_info info, winfo;
    dmc_error err = {0};
    int32_t *q;
    double *steps, *ref, worst = 0.0, scale = 0.0, apart = 0.0;
    float *x, *xw;
    uint64_t seed = 7;
    (void)state;
    for (i = 0; i < 8; i++)
        anchors[N++] = i * 60 + 5;
    assert_int_equal(dmc_laplacian_build(&al, V, tris, T, 256, anchors, N, &lap, &err), DMC_OK);
    assert_int_equal(dmc_laplacian_build(&al, V, tris, T, 0, anchors, N, &whole, &err), DMC_OK);
    assert_int_equal(lap.patch_count, 2);
    for (v = 0; v < V; v++)
        for (k = lap.offsets[v]; k < lap.offsets[v + 1]; k++)
            assert_true(lap.patch[lap.neighbours[k]] <= lap.patch[v]);
    q = malloc(((size_t)V + N) * m * sizeof *q);
    steps = malloc(((size_t)V + N) * sizeof *steps);
    ref = malloc((size_t)V * m * sizeof *ref);
    x = malloc((size_t)V * m * sizeof *x);
    xw = malloc((size_t)V * m * sizeof *xw);
    for (i = 0; i < (V + N) * m; i++)
        q[i] = (int32_t)(dmc_splitmix64(&seed) % 41) - 20;
    for (i = 0; i < V + N; i++)
        steps[i] = 0.01;
    for (i = 0; i < N; i++)
        q[((size_t)V + i) * m] = (int32_t)(anchors[i] % 24) * 100;
    assert_int_equal(dmc_laplacian_factor(&al, &lap, DMC_FACTOR_NUMERIC, &f, &err), DMC_OK);
    assert_int_equal(dmc_laplacian_factor(&al, &whole, DMC_FACTOR_NUMERIC, &fw, &err), DMC_OK);
    assert_int_equal(dmc_laplacian_solve_columns(&al, &lap, f, q, m, 0, m, steps, x, &err), DMC_OK);
    assert_int_equal(dmc_laplacian_solve_columns(&al, &whole, fw, q, m, 0, m, steps, xw, &err), DMC_OK);
    reference_solve(&lap, q, m, steps, ref);
    for (v = 0; v < V; v++)
        for (k = 0; k < m; k++) {
            double d = fabs((double)x[(size_t)k * V + v] - ref[(size_t)v * m + k]);
            worst = d > worst ? d : worst;
            scale = fabs(ref[(size_t)v * m + k]) > scale ? fabs(ref[(size_t)v * m + k]) : scale;
            d = fabs((double)x[(size_t)k * V + v] - (double)xw[(size_t)k * V + v]);
            apart = d > apart ? d : apart;
        }
    assert_true(scale > 1.0);
    assert_true(worst <= 1e-6 * scale); /* float output of double solves */
    assert_true(apart > 1e-3 * scale);
    /* the factors: one per patch, summed; less fill than the whole mesh's */
    dmc_lap_factor_info(f, &info);
    dmc_lap_factor_info(fw, &winfo);
    assert_int_equal(info.n, V);
    assert_true(info.flops < winfo.flops);
    dmc_lap_factor_destroy(f);
    dmc_lap_factor_destroy(fw);
    dmc_laplacian_free(&al, &lap);
    dmc_laplacian_free(&al, &whole);
    free(tris);
    free(q);
    free(steps);
    free(ref);
    free(x);
    free(xw);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_labels_grid),
        cmocka_unit_test(test_labels_islands),
        cmocka_unit_test(test_patched_solve),
    };
    dmc_alloc_init(&al, NULL);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
