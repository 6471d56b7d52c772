/*
 * test_anchors.c - anchor placement by farthest points and the ANCH list
 * (c/dec/anchors.c), and the Laplacian's checks of a list (c/dec/laplacian.c).
 */
#include "testutil.h"

#include "anchors.h"
#include "buffer.h"
#include "laplacian.h"

static dmc_alloc al; /* the library's default allocator, set up in main */

/* A strip of 2 x n vertices (2 (n - 1) triangles), then `islands` lone
 * triangles: 1 + islands components. */
static uint32_t *strip(uint32_t n, uint32_t islands, uint32_t *V, uint32_t *T)
{
    uint32_t *t = malloc(((size_t)2 * n + islands) * 3 * sizeof *t), i, k = 0;
    for (i = 0; i + 1 < n; i++) {
        uint32_t a = i, b = i + 1, c = n + i, d = n + i + 1;
        t[k++] = a; t[k++] = b; t[k++] = c;
        t[k++] = b; t[k++] = d; t[k++] = c;
    }
    for (i = 0; i < islands; i++) {
        t[k++] = 2 * n + 3 * i;
        t[k++] = 2 * n + 3 * i + 1;
        t[k++] = 2 * n + 3 * i + 2;
    }
    *V = 2 * n + 3 * islands;
    *T = k / 3;
    return t;
}

/* The largest hop distance from a vertex to its nearest anchor. */
static uint32_t covering_radius(const dmc_laplacian *mesh, const uint32_t *anchors, uint32_t count)
{
    uint32_t V = mesh->vertex_count, *dist = malloc(V * sizeof *dist), *queue = malloc(V * sizeof *queue);
    uint32_t head = 0, tail = 0, i, radius = 0;
    for (i = 0; i < V; i++)
        dist[i] = UINT32_MAX;
    for (i = 0; i < count; i++) {
        dist[anchors[i]] = 0;
        queue[tail++] = anchors[i];
    }
    while (head < tail) {
        uint32_t x = queue[head++], k;
        for (k = mesh->offsets[x]; k < mesh->offsets[x + 1]; k++)
            if (dist[mesh->neighbours[k]] == UINT32_MAX) {
                dist[mesh->neighbours[k]] = dist[x] + 1;
                queue[tail++] = mesh->neighbours[k];
            }
    }
    for (i = 0; i < V; i++) {
        assert_true(dist[i] != UINT32_MAX); /* every component is anchored */
        if (dist[i] > radius)
            radius = dist[i];
    }
    free(dist);
    free(queue);
    return radius;
}

/* On a strip of 100 x 2, four farthest points cover every vertex within
 * twice the best possible radius (12: four anchors each covering 25
 * columns; measured 17-23 over the seeds), whatever the seed; the list
 * ascends and repeats per seed. */
static void test_farthest_points(void **state)
{
    uint32_t V, T, *tris = strip(100, 0, &V, &T), *a = NULL, *b = NULL, n = 0, m = 0, seed, radius;
    dmc_laplacian mesh;
    dmc_error err = {0};
    (void)state;
    assert_int_equal(dmc_laplacian_build(&al, V, tris, T, 0, NULL, 0, &mesh, &err), DMC_OK);
    assert_int_equal(mesh.component_count, 1);
    for (seed = 1; seed <= 8; seed++) {
        uint32_t i;
        assert_int_equal(dmc_anchors_place(&al, &mesh, 4, seed, &a, &n, &err), DMC_OK);
        assert_int_equal(n, 4);
        for (i = 1; i < n; i++)
            assert_true(a[i] > a[i - 1]);
        radius = covering_radius(&mesh, a, n);
        assert_true(radius <= 2 * 12);
        assert_int_equal(dmc_anchors_place(&al, &mesh, 4, seed, &b, &m, &err), DMC_OK);
        assert_memory_equal(a, b, n * sizeof *a);
        dmc_free(&al, a);
        dmc_free(&al, b);
    }
    /* one anchor per component at least; more than V is refused */
    assert_int_equal(dmc_anchors_place(&al, &mesh, 0, 1, &a, &n, &err), DMC_OK);
    assert_int_equal(n, 1);
    dmc_free(&al, a);
    assert_int_equal(dmc_anchors_place(&al, &mesh, V + 1, 1, &a, &n, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_null(a);
    dmc_laplacian_free(&al, &mesh);
    free(tris);
}

/* Every component gets an anchor, and the extra anchors go to the strip,
 * the one component with room for them. */
static void test_components(void **state)
{
    uint32_t V, T, *tris = strip(40, 5, &V, &T), *a = NULL, n = 0, i, on_strip = 0;
    dmc_laplacian mesh, lap;
    dmc_error err = {0};
    (void)state;
    assert_int_equal(dmc_laplacian_build(&al, V, tris, T, 0, NULL, 0, &mesh, &err), DMC_OK);
    assert_int_equal(mesh.component_count, 6);
    assert_int_equal(dmc_anchors_default_count(V, 6), 6 + (V + 40) / 80);
    assert_int_equal(dmc_anchors_place(&al, &mesh, 9, 3, &a, &n, &err), DMC_OK);
    assert_int_equal(n, 9);
    for (i = 0; i < n; i++)
        on_strip += a[i] < 80;
    assert_int_equal(on_strip, 4); /* 1 + the 3 extra */
    /* four anchors on a 40 x 2 strip: the best radius is 5, the islands'
     * 1; farthest points stay within twice that (measured: 7) */
    assert_true(covering_radius(&mesh, a, n) <= 2 * 5);
    assert_int_equal(dmc_laplacian_build(&al, V, tris, T, 0, a, n, &lap, &err), DMC_OK);
    assert_int_equal(lap.anchor_count, 9);
    dmc_laplacian_free(&al, &lap);
    /* a list that leaves a component out, or does not ascend, is refused */
    assert_int_equal(dmc_laplacian_build(&al, V, tris, T, 0, a, n - 1, &lap, &err), DMC_ERROR_FORMAT);
    assert_non_null(strstr(err.message, "1 of the mesh's 6 components hold no anchor"));
    {
        uint32_t t = a[0];
        a[0] = a[1];
        a[1] = t;
        assert_int_equal(dmc_laplacian_build(&al, V, tris, T, 0, a, n, &lap, &err), DMC_ERROR_FORMAT);
        assert_non_null(strstr(err.message, "not ascending"));
    }
    dmc_free(&al, a);
    dmc_laplacian_free(&al, &mesh);
    free(tris);
}

/* The ANCH list round-trips, and a count beyond what the stream holds or
 * an anchor beyond V is refused. */
static void test_list_coding(void **state)
{
    const uint32_t list[6] = {0, 1, 17, 400, 401, 9999};
    uint32_t back[40];
    dmc_buf buf;
    dmc_error err = {0};
    (void)state;
    dmc_buf_init(&buf, &al);
    dmc_anchors_encode(&buf, list, 6);
    assert_false(buf.failed);
    assert_true(buf.size < 6 * 4);
    assert_int_equal(dmc_anchors_decode(buf.data, buf.size, 10000, 6, back, &err), DMC_OK);
    assert_memory_equal(list, back, sizeof list);
    assert_int_equal(dmc_anchors_decode(buf.data, buf.size, 9999, 6, back, &err), DMC_ERROR_FORMAT);
    assert_non_null(strstr(err.message, "beyond the 9999 vertices"));
    assert_int_equal(dmc_anchors_decode(buf.data, buf.size, 10000, 40, back, &err), DMC_ERROR_FORMAT);
    assert_int_equal(dmc_anchors_decode(buf.data, buf.size, 5, 6, back, &err), DMC_ERROR_FORMAT);
    assert_int_equal(dmc_anchors_decode(NULL, 0, 10000, 6, back, &err), DMC_ERROR_FORMAT);
    dmc_buf_free(&buf);
}

int main(void)
{
    dmc_alloc_init(&al, NULL);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_farthest_points),
        cmocka_unit_test(test_components),
        cmocka_unit_test(test_list_coding),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
