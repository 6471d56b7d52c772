/*
 * test_codec.c - range coder, connectivity coder, and whole-file encode /
 * decode: round trips, determinism, streaming, hostile bytes.
 */
#include "testutil.h"

#include "connectivity.h"
#include "permutation.h"
#include "rangecoder.h"

static uint64_t rng = 0x1234567887654321ull;
static uint32_t next_random(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (uint32_t)(rng >> 16);
}

/* ---- range coder ---------------------------------------------------------------- */

static void test_range_coder_round_trip(void **state)
{
    enum { N = 20000 };
    static int32_t values[N];
    static unsigned bits[N];
    dmc_alloc alloc;
    dmc_buf buf;
    dmc_rc_encoder e;
    dmc_rc_decoder d;
    dmc_int_model m_enc, m_dec;
    dmc_prob p_enc = DMC_PROB_INIT, p_dec = DMC_PROB_INIT;
    int i;
    (void)state;
    for (i = 0; i < N; i++) {
        uint32_t r = next_random();
        int shift = (int)(r % 31);
        int32_t mag = (int32_t)((next_random() & DMC_RC_MAX_MAGNITUDE) >> shift);
        values[i] = (r & 0x80000000u) ? -mag : mag;
        bits[i] = (next_random() % 10) < 2; /* skewed */
    }
    values[0] = (int32_t)DMC_RC_MAX_MAGNITUDE;
    values[1] = -(int32_t)DMC_RC_MAX_MAGNITUDE;
    values[2] = 0;
    dmc_alloc_init(&alloc, NULL);
    dmc_buf_init(&buf, &alloc);
    dmc_rc_encoder_init(&e, &buf);
    dmc_int_model_init(&m_enc);
    for (i = 0; i < N; i++) {
        dmc_rc_encode_int(&e, &m_enc, values[i]);
        dmc_rc_encode_bit(&e, &p_enc, bits[i]);
        dmc_rc_encode_direct(&e, (uint32_t)i & 0x3FF, 10);
        dmc_rc_encode_uint(&e, &m_enc, (uint32_t)(i % 7));
    }
    dmc_rc_encoder_finish(&e);
    assert_false(buf.failed);
    dmc_rc_decoder_init(&d, buf.data, buf.size);
    dmc_int_model_init(&m_dec);
    for (i = 0; i < N; i++) {
        assert_int_equal(dmc_rc_decode_int(&d, &m_dec), values[i]);
        assert_int_equal(dmc_rc_decode_bit(&d, &p_dec), bits[i]);
        assert_int_equal(dmc_rc_decode_direct(&d, 10), (uint32_t)i & 0x3FF);
        assert_int_equal(dmc_rc_decode_uint(&d, &m_dec), (uint32_t)(i % 7));
    }
    assert_int_equal(d.error, 0);
    /* the same stream cut short is noticed */
    dmc_rc_decoder_init(&d, buf.data, buf.size / 2);
    dmc_int_model_init(&m_dec);
    p_dec = DMC_PROB_INIT;
    for (i = 0; i < N; i++) {
        dmc_rc_decode_int(&d, &m_dec);
        dmc_rc_decode_bit(&d, &p_dec);
        dmc_rc_decode_direct(&d, 10);
        dmc_rc_decode_uint(&d, &m_dec);
    }
    assert_int_equal(d.error, 1);
    dmc_buf_free(&buf);
}

/* ---- connectivity ----------------------------------------------------------------- */

/* Canonical form of a triangle: rotated so the smallest index is first
 * (orientation kept). */
static uint64_t canonical(const uint32_t *t)
{
    int k = 0;
    if (t[1] < t[k]) k = 1;
    if (t[2] < t[k]) k = 2;
    return ((uint64_t)t[k] << 42) | ((uint64_t)t[(k + 1) % 3] << 21) | t[(k + 2) % 3];
}

static int compare_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* Round trip of a triangle list through the connectivity coder: the same
 * triangles (renumbered, rotated), the same parallelograms on both sides,
 * and every truncation refused cleanly. Returns the stream's size. */
static size_t round_trip_connectivity(uint32_t V, const uint32_t *tris, uint32_t T)
{
    uint32_t *pred_enc = malloc((3 * (size_t)V + 1) * sizeof *pred_enc);
    uint32_t *pred_dec = NULL;
    size_t size;
    dmc_alloc alloc;
    dmc_buf buf;
    dmc_error err = {0};
    uint32_t *order = malloc((V + 1) * sizeof *order), *old_to_new = malloc((V + 1) * sizeof *old_to_new);
    uint32_t *decoded = NULL;
    uint64_t *a = malloc((T + 1) * sizeof *a), *b = malloc((T + 1) * sizeof *b);
    uint32_t i;
    unsigned char *seen = calloc(V + 1, 1);
    dmc_alloc_init(&alloc, NULL);
    dmc_buf_init(&buf, &alloc);
    assert_int_equal(dmc_connectivity_encode(&alloc, V, tris, T, &buf, order, pred_enc, &err), DMC_OK);
    for (i = 0; i < V; i++) { /* a permutation */
        assert_true(order[i] < V);
        assert_false(seen[order[i]]);
        seen[order[i]] = 1;
        old_to_new[order[i]] = i;
    }
    assert_int_equal(dmc_connectivity_decode(&alloc, buf.data, buf.size, V, T, &decoded, &pred_dec, &err), DMC_OK);
    assert_memory_equal(pred_enc, pred_dec, 3 * (size_t)V * sizeof *pred_enc);
    for (i = 0; i < T; i++) {
        uint32_t t[3] = {old_to_new[tris[3 * i]], old_to_new[tris[3 * i + 1]], old_to_new[tris[3 * i + 2]]};
        a[i] = canonical(t);
        b[i] = canonical(decoded + 3 * i);
    }
    qsort(a, T, sizeof *a, compare_u64);
    qsort(b, T, sizeof *b, compare_u64);
    assert_memory_equal(a, b, T * sizeof *a);
    /* every truncation of the stream fails cleanly or decodes T triangles */
    for (i = 0; i < buf.size; i++) {
        uint32_t *cut = NULL;
        dmc_status st = dmc_connectivity_decode(&alloc, buf.data, i, V, T, &cut, NULL, &err);
        assert_true(st == DMC_OK || st == DMC_ERROR_FORMAT);
        assert_true((st == DMC_OK) == (cut != NULL));
        dmc_free(&alloc, cut);
    }
    size = buf.size;
    dmc_buf_free(&buf);
    free(pred_enc);
    dmc_free(&alloc, pred_dec);
    free(order);
    free(old_to_new);
    dmc_free(&alloc, decoded);
    free(a);
    free(b);
    free(seen);
    return size;
}

static void test_connectivity_cases(void **state)
{
    const uint32_t one[] = {0, 1, 2};
    const uint32_t quad[] = {0, 1, 2, 0, 2, 3};
    const uint32_t tetra[] = {0, 1, 2, 0, 3, 1, 1, 3, 2, 2, 3, 0};
    /* three triangles on edge 0-1 (non-manifold), one flipped triangle,
     * a degenerate one, a duplicate, two components, isolated vertex 11 */
    const uint32_t messy[] = {0, 1, 2, 1, 0, 3, 0, 1, 4, 2, 1, 5, 1, 2, 5, 6, 6, 7,
                              0, 1, 2, 8, 9, 10, 10, 9, 7};
    (void)state;
    round_trip_connectivity(3, one, 1);
    round_trip_connectivity(4, quad, 2);
    round_trip_connectivity(4, tetra, 4);
    round_trip_connectivity(12, messy, 9);
    round_trip_connectivity(5, one, 0); /* no triangles: all vertices isolated */
    {
        /* a 30 x 20 grid */
        uint32_t nx = 30, ny = 20, i, j, t = 0, *g = malloc((nx - 1) * (ny - 1) * 6 * sizeof *g);
        for (j = 0; j + 1 < ny; j++)
            for (i = 0; i + 1 < nx; i++) {
                uint32_t a = j * nx + i;
                uint32_t tri[6] = {a, a + 1, a + nx + 1, a, a + nx + 1, a + nx};
                memcpy(g + 6 * t++, tri, sizeof tri);
            }
        round_trip_connectivity(nx * ny, g, 2 * t);
        free(g);
    }
}

/* Topologies a traversal coder can trip on: a handle (torus), a
 * non-orientable strip, a non-manifold vertex, a vertex with more unmatched
 * half-edges than the coder's lists scan, and random triangle soups. */
static void test_connectivity_topologies(void **state)
{
    uint32_t n = 12, m = 8, i, j, t = 0;
    uint32_t *tri = malloc(6 * n * m * sizeof *tri);
    (void)state;
    /* torus: an n x m grid with both directions wrapped */
    for (j = 0; j < m; j++)
        for (i = 0; i < n; i++) {
            uint32_t a = j * n + i, b = j * n + (i + 1) % n, c = ((j + 1) % m) * n + i, d = ((j + 1) % m) * n + (i + 1) % n;
            uint32_t q[6] = {a, b, d, a, d, c};
            memcpy(tri + 6 * t++, q, sizeof q);
        }
    round_trip_connectivity(n * m, tri, 2 * t);
    /* Moebius strip: a strip of 10 quads whose ends meet flipped */
    t = 0;
    for (i = 0; i < 10; i++) {
        uint32_t a = i, b = i + 1, c = 11 + i, d = 12 + i;
        if (i == 9) { b = 11; d = 0; }
        {
            uint32_t q[6] = {a, b, d, a, d, c};
            memcpy(tri + 6 * t++, q, sizeof q);
        }
    }
    round_trip_connectivity(21, tri, 2 * t);
    {
        /* two fans sharing only vertex 0 (a bowtie), and a star of 40
         * separate triangles around vertex 0 of another mesh */
        const uint32_t bowtie[] = {0, 1, 2, 0, 2, 3, 0, 4, 5, 0, 5, 6};
        uint32_t star[120];
        round_trip_connectivity(7, bowtie, 4);
        for (i = 0; i < 40; i++) {
            star[3 * i] = 0;
            star[3 * i + 1] = 1 + 2 * i;
            star[3 * i + 2] = 2 + 2 * i;
        }
        round_trip_connectivity(81, star, 40);
    }
    /* random soups: any index triples at all */
    for (j = 0; j < 20; j++) {
        uint32_t V = 3 + next_random() % 60, T = next_random() % 150;
        for (i = 0; i < 3 * T; i++)
            tri[i] = next_random() % V;
        round_trip_connectivity(V, tri, T);
    }
    free(tri);
}

/* Appends copy `k` of triangles tris[0 .. 3T) over V vertices, its vertices
 * moved by k V, to out (at triangle *t). */
static void append_copy(uint32_t *out, uint32_t *t, const uint32_t *tris, uint32_t T, uint32_t V, uint32_t k)
{
    uint32_t i;
    for (i = 0; i < 3 * T; i++)
        out[3 * *t + i] = tris[i] + k * V;
    *t += T;
}

/* More topologies: a grid with several holes, a fan of four triangles on
 * one edge, a closed surface with two handles. */
static void test_connectivity_more_topologies(void **state)
{
    uint32_t n = 10, i, j, t = 0, *tri = malloc(6 * n * n * sizeof *tri);
    (void)state;
    /* a 10 x 10 grid of quads with three quads and one 2 x 2 block removed */
    for (j = 0; j + 1 < n; j++)
        for (i = 0; i + 1 < n; i++) {
            uint32_t a = j * n + i, q[6] = {a, a + 1, a + n + 1, a, a + n + 1, a + n};
            if ((i == 2 && j == 2) || (i == 6 && j == 1) || (i == 2 && j == 7) || ((i == 5 || i == 6) && (j == 5 || j == 6)))
                continue;
            memcpy(tri + 3 * t, q, sizeof q);
            t += 2;
        }
    round_trip_connectivity(n * n, tri, t);
    {
        /* four triangles on edge 0-1, two of each orientation, and a fan
         * around each of their apexes */
        const uint32_t fan[] = {0, 1, 2, 1, 0, 3, 0, 1, 4, 1, 0, 5, 2, 1, 6, 3, 0, 7, 1, 4, 8, 0, 5, 9};
        round_trip_connectivity(10, fan, 8);
    }
    {
        /* genus 2: two tori (6 x 4 grids, wrapped) glued where a quad of
         * each is removed, the holes' four vertices merged */
        uint32_t m = 6, k, T = 0, *two = malloc(2 * 6 * 24 * sizeof *two);
        for (k = 0; k < 2; k++)
            for (j = 0; j < 4; j++)
                for (i = 0; i < m; i++) {
                    uint32_t a = j * m + i, b = j * m + (i + 1) % m, c = ((j + 1) % 4) * m + i,
                             d = ((j + 1) % 4) * m + (i + 1) % m;
                    uint32_t q[6] = {a, b, d, a, d, c}, w;
                    if (i == 0 && j == 0)
                        continue; /* the hole: vertices 0, 1, 6, 7 */
                    for (w = 0; w < 6; w++)
                        /* the second torus is mirrored so that the glued
                         * holes match in orientation; its hole vertices are
                         * the first one's */
                        two[3 * T + w] = k == 0 ? q[w] : q[5 - w] < 2 || q[5 - w] == 6 || q[5 - w] == 7
                                                                ? q[5 - w]
                                                                : q[5 - w] + 24;
                    T += 2;
                }
        round_trip_connectivity(48, two, T);
        free(two);
    }
    free(tri);
}

/* Trees that repeat earlier ones are copied: twenty copies of a closed
 * octahedron and ten of an open strip cost less than a quarter of coding each
 * (the parallelograms and the truncations are checked as everywhere). */
static void test_connectivity_repeats(void **state)
{
    const uint32_t octa[] = {0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 1, 5, 2, 1, 5, 3, 2, 5, 4, 3, 5, 1, 4};
    const uint32_t strip[] = {0, 1, 5, 1, 6, 5, 1, 2, 6, 2, 7, 6, 2, 3, 7, 3, 8, 7, 3, 4, 8, 4, 9, 8};
    uint32_t tri[3 * (20 * 8 + 10 * 8)], t = 0, k;
    size_t octa_bytes, strip_bytes, many;
    (void)state;
    octa_bytes = round_trip_connectivity(6, octa, 8);
    strip_bytes = round_trip_connectivity(10, strip, 8);
    for (k = 0; k < 20; k++)
        append_copy(tri, &t, octa, 8, 6, k);
    for (k = 0; k < 10; k++) {
        uint32_t i;
        for (i = 0; i < 24; i++)
            tri[3 * t + i] = strip[i] + 120 + 10 * k;
        t += 8;
    }
    many = round_trip_connectivity(220, tri, t);
    print_message("20 octahedra and 10 strips: %zu bytes (one octahedron %zu, one strip %zu)\n", many, octa_bytes,
                  strip_bytes);
    assert_true(4 * many < 20 * octa_bytes + 10 * strip_bytes);
    /* a copy that shares a vertex with its original is no copy: a bowtie
     * of two octahedra, and a third one after it */
    t = 0;
    append_copy(tri, &t, octa, 8, 6, 0);
    append_copy(tri, &t, octa, 8, 6, 1);
    for (k = 0; k < 3 * 8; k++)
        if (tri[3 * 8 + k] == 6)
            tri[3 * 8 + k] = 5; /* vertex 5 of the first is vertex 0 of the second */
    append_copy(tri, &t, octa, 8, 6, 2);
    round_trip_connectivity(18, tri, t);
}

/* PERM's coder: permutations come back; an order that runs on costs almost
 * nothing, a shuffled one less than a plain difference code's ~log2 V
 * bits; random bytes give a permutation or a format error. */
static void test_permutation(void **state)
{
    uint32_t V = 5000, i, *perm = malloc(V * sizeof *perm), *back = malloc(V * sizeof *back);
    unsigned char *seen = malloc(V);
    dmc_alloc alloc;
    dmc_error err = {0};
    int k;
    (void)state;
    dmc_alloc_init(&alloc, NULL);
    for (k = 0; k < 4; k++) {
        dmc_buf buf;
        for (i = 0; i < V; i++)
            perm[i] = k == 0 ? i : k == 1 ? V - 1 - i : i;
        if (k >= 2) /* shuffled; k == 3 only within blocks of 8 */
            for (i = V - 1; i > 0; i--) {
                uint32_t lo = k == 3 ? i - i % 8 : 0, j = lo + next_random() % (i - lo + 1), t = perm[i];
                perm[i] = perm[j];
                perm[j] = t;
            }
        dmc_buf_init(&buf, &alloc);
        assert_int_equal(dmc_permutation_encode(&alloc, perm, NULL, V, &buf, &err), DMC_OK);
        assert_int_equal(buf.data[0], 0); /* no parallelograms: scheme 0 */
        assert_int_equal(dmc_permutation_decode(&alloc, buf.data, buf.size, V, NULL, back, &err), DMC_OK);
        assert_memory_equal(perm, back, V * sizeof *perm);
        if (k == 0)
            assert_true(buf.size < 64);
        if (k == 2)
            assert_true(buf.size * 8 < 12 * V); /* log2 5000 = 12.3 */
        dmc_buf_free(&buf);
    }
    for (k = 0; k < 500; k++) {
        uint8_t bytes[64];
        uint32_t n = 1 + next_random() % 300;
        dmc_status st;
        for (i = 0; i < sizeof bytes; i++)
            bytes[i] = (uint8_t)next_random();
        bytes[0] &= 1; /* both schemes: 1 with its guesses (from no parallelograms) */
        st = dmc_permutation_decode(&alloc, bytes, 1 + next_random() % sizeof bytes, n, NULL, back, &err);
        if (bytes[0] == 1) {
            assert_int_equal(st, DMC_ERROR_FORMAT); /* scheme 1 needs CONN's parallelograms */
            assert_non_null(strstr(err.message, "scheme 1"));
            continue;
        }
        assert_true(st == DMC_OK || st == DMC_ERROR_FORMAT);
        if (st == DMC_OK) {
            memset(seen, 0, n);
            for (i = 0; i < n; i++) {
                assert_true(back[i] < n && !seen[back[i]]);
                seen[back[i]] = 1;
            }
        }
    }
    free(perm);
    free(back);
    free(seen);
}

/* PERM scheme 1: a grid numbered row by row, in the order the connectivity
 * traversal visits it, is guessed from the parallelograms (the input index
 * A + B - C, A + 1, ...): far fewer bytes than scheme 0's rank differences,
 * and the same permutation back; a permutation the guesses do not fit
 * (shuffled) falls back to scheme 0; random scheme-1 bytes never give
 * anything but a permutation or a format error. */
static void test_permutation_guesses(void **state)
{
    enum { NX = 100, NY = 50, V = NX * NY };
    uint32_t *tris = malloc(6 * (size_t)(NX - 1) * (NY - 1) * sizeof *tris), *order = malloc(V * sizeof *order);
    uint32_t *pred = malloc(3 * (size_t)V * sizeof *pred), *back = malloc(V * sizeof *back), T = 0, x, y, i;
    unsigned char *seen = malloc(V);
    dmc_alloc alloc;
    dmc_buf conn, guessed, plain;
    dmc_error err = {0};
    int k;
    (void)state;
    dmc_alloc_init(&alloc, NULL);
    for (y = 0; y + 1 < NY; y++)
        for (x = 0; x + 1 < NX; x++) {
            uint32_t a = y * NX + x;
            tris[3 * T] = a, tris[3 * T + 1] = a + 1, tris[3 * T + 2] = a + NX, T++;
            tris[3 * T] = a + 1, tris[3 * T + 1] = a + NX + 1, tris[3 * T + 2] = a + NX, T++;
        }
    dmc_buf_init(&conn, &alloc);
    dmc_buf_init(&guessed, &alloc);
    dmc_buf_init(&plain, &alloc);
    assert_int_equal(dmc_connectivity_encode(&alloc, V, tris, T, &conn, order, pred, &err), DMC_OK);
    assert_int_equal(dmc_permutation_encode(&alloc, order, pred, V, &guessed, &err), DMC_OK);
    assert_int_equal(dmc_permutation_encode(&alloc, order, NULL, V, &plain, &err), DMC_OK);
    print_message("a %u x %u grid in traversal order: PERM %zu bytes with guesses, %zu without\n", NX, NY, guessed.size,
                  plain.size);
    assert_int_equal(guessed.data[0], 1);
    assert_true(guessed.size * 12 < plain.size); /* 85 against 1353 bytes */
    assert_int_equal(dmc_permutation_decode(&alloc, guessed.data, guessed.size, V, pred, back, &err), DMC_OK);
    assert_memory_equal(order, back, V * sizeof *order);
    assert_int_equal(dmc_permutation_decode(&alloc, guessed.data, guessed.size, V, NULL, back, &err), DMC_ERROR_FORMAT);
    /* shuffled: the guesses only cost, scheme 0 is kept */
    for (i = V - 1; i > 0; i--) {
        uint32_t j = next_random() % (i + 1), t = order[i];
        order[i] = order[j];
        order[j] = t;
    }
    guessed.size = 0;
    assert_int_equal(dmc_permutation_encode(&alloc, order, pred, V, &guessed, &err), DMC_OK);
    assert_int_equal(guessed.data[0], 0);
    assert_int_equal(dmc_permutation_decode(&alloc, guessed.data, guessed.size, V, pred, back, &err), DMC_OK);
    assert_memory_equal(order, back, V * sizeof *order);
    for (k = 0; k < 300; k++) {
        uint8_t bytes[96];
        dmc_status st;
        for (i = 0; i < sizeof bytes; i++)
            bytes[i] = (uint8_t)next_random();
        bytes[0] = 1;
        st = dmc_permutation_decode(&alloc, bytes, sizeof bytes, V, pred, back, &err);
        assert_true(st == DMC_OK || st == DMC_ERROR_FORMAT);
        if (st == DMC_OK) {
            memset(seen, 0, V);
            for (i = 0; i < V; i++) {
                assert_true(back[i] < V && !seen[back[i]]);
                seen[back[i]] = 1;
            }
        }
    }
    dmc_buf_free(&conn);
    dmc_buf_free(&guessed);
    dmc_buf_free(&plain);
    free(tris);
    free(order);
    free(pred);
    free(back);
    free(seen);
}

static void test_connectivity_random_bytes(void **state)
{
    uint8_t bytes[256];
    uint32_t *tri;
    dmc_alloc alloc;
    dmc_error err = {0};
    int k;
    size_t i;
    (void)state;
    dmc_alloc_init(&alloc, NULL);
    for (k = 0; k < 3000; k++) {
        dmc_status st;
        for (i = 0; i < sizeof bytes; i++)
            bytes[i] = (uint8_t)next_random();
        st = dmc_connectivity_decode(&alloc, bytes, 1 + next_random() % sizeof bytes, 1 + next_random() % 300,
                                     next_random() % 200, &tri, NULL, &err);
        assert_true(st == DMC_OK || st == DMC_ERROR_FORMAT);
        dmc_free(&alloc, tri);
    }
}

static void test_connectivity_shared_meshes(void **state)
{
    const char *names[] = {"seq/chickenCrossing.obj", "seq/pcow.obj", "seq/pdance.obj", "seq/horse-gallop.obj"};
    size_t k;
    (void)state;
    for (k = 0; k < 4; k++) {
        char path[4096];
        dmc_animation *a = NULL;
        dmc_error err = {0};
        shared_path(path, sizeof path, names[k]);
        assert_int_equal(dmc_read_animation(path, DMC_FORMAT_OBJ, NULL, &a, &err), DMC_OK);
        round_trip_connectivity(dmc_animation_vertex_count(a), dmc_animation_triangles(a),
                                dmc_animation_triangle_count(a));
        dmc_animation_destroy(a);
    }
}

/* ---- whole files --------------------------------------------------------------------- */

/* A waving grid of nx * ny vertices over F frames, plus isolated vertex. */
static dmc_animation *make_wave(uint32_t nx, uint32_t ny, uint32_t F, int isolated)
{
    uint32_t V = nx * ny + (isolated ? 1 : 0), i, j, f, t = 0;
    uint32_t *tris = malloc((nx - 1) * (ny - 1) * 6 * sizeof *tris);
    dmc_animation *a = NULL;
    dmc_error err = {0};
    float *p;
    assert_int_equal(dmc_animation_create(V, F, NULL, &a, &err), DMC_OK);
    p = dmc_animation_positions(a);
    for (f = 0; f < F; f++) {
        for (j = 0; j < ny; j++)
            for (i = 0; i < nx; i++) {
                float *q = p + ((size_t)f * V + j * nx + i) * 3;
                q[0] = (float)i * 0.1f;
                q[1] = (float)j * 0.1f;
                q[2] = 0.2f * (float)sin(0.5 * i + 0.15 * f) * (float)cos(0.3 * j - 0.1 * f);
            }
        if (isolated) {
            float *q = p + ((size_t)f * V + nx * ny) * 3;
            q[0] = 5.0f;
            q[1] = (float)f * 0.01f;
            q[2] = 0.0f;
        }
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

static double max_abs_error(const dmc_animation *a, const dmc_animation *b)
{
    size_t i, n = (size_t)dmc_animation_vertex_count(a) * dmc_animation_frame_count(a) * 3;
    double worst = 0;
    for (i = 0; i < n; i++) {
        double d = fabs((double)dmc_animation_positions_const(a)[i] - dmc_animation_positions_const(b)[i]);
        if (d > worst)
            worst = d;
    }
    return worst;
}

static void test_round_trip_keep_order(void **state)
{
    dmc_animation *a = make_wave(24, 17, 37, 1), *b = NULL;
    dmc_encoder_params p;
    dmc_encode_stats s;
    dmc_error err = {0};
    uint8_t *bytes = NULL, *again = NULL;
    size_t size = 0, size2 = 0;
    (void)state;
    dmc_encoder_params_default(&p);
    p.keep_order = 1;
    p.basis_count = 12;
    p.k = 12;
    p.qb = 20;
    p.segment_frames = 16; /* three segments */
    assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &size, &s, &err), DMC_OK);
    assert_int_equal(s.segment_count, 3);
    assert_int_equal(s.total_bytes, size);
    assert_true(s.permutation_bytes > 0);
    /* deterministic */
    assert_int_equal(dmc_encode(a, &p, NULL, &again, &size2, NULL, &err), DMC_OK);
    assert_int_equal(size, size2);
    assert_memory_equal(bytes, again, size);
    assert_int_equal(dmc_decode(bytes, size, NULL, &b, &err), DMC_OK);
    assert_int_equal(dmc_animation_vertex_count(b), dmc_animation_vertex_count(a));
    assert_int_equal(dmc_animation_frame_count(b), 37);
    /* input order restored: the same triangles (in coder order, corners
     * possibly rotated, orientation kept) on the same vertices */
    {
        uint32_t T = dmc_animation_triangle_count(a), i;
        uint64_t *x = malloc(T * sizeof *x), *y = malloc(T * sizeof *y);
        assert_int_equal(dmc_animation_triangle_count(b), T);
        for (i = 0; i < T; i++) {
            x[i] = canonical(dmc_animation_triangles(a) + 3 * i);
            y[i] = canonical(dmc_animation_triangles(b) + 3 * i);
        }
        qsort(x, T, sizeof *x, compare_u64);
        qsort(y, T, sizeof *y, compare_u64);
        assert_memory_equal(x, y, T * sizeof *x);
        free(x);
        free(y);
    }
    print_message("max error %g with %zu bytes\n", max_abs_error(a, b), size);
    assert_true(max_abs_error(a, b) < 5e-4); /* 0.5% of an edge */
    dmc_animation_destroy(b);
    dmc_buffer_free(NULL, bytes);
    dmc_buffer_free(NULL, again);
    dmc_animation_destroy(a);
}

/* Coddyc mode: the same round trip, features predicted along the traversal. */
static void test_round_trip_coddyc(void **state)
{
    dmc_animation *a = make_wave(24, 17, 37, 1), *b = NULL;
    dmc_encoder_params p;
    dmc_encode_stats s;
    dmc_error err = {0};
    uint8_t *bytes = NULL, *again = NULL;
    size_t size = 0, size2 = 0;
    (void)state;
    dmc_encoder_params_default(&p);
    p.mode = DMC_MODE_CODDYC;
    p.keep_order = 1;
    p.basis_count = 12;
    p.k = 12;
    p.qb = 20;
    p.segment_frames = 16;
    assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &size, &s, &err), DMC_OK);
    assert_int_equal(s.anchor_count, 0);
    assert_int_equal(dmc_encode(a, &p, NULL, &again, &size2, NULL, &err), DMC_OK);
    assert_int_equal(size, size2);
    assert_memory_equal(bytes, again, size);
    assert_int_equal(dmc_decode(bytes, size, NULL, &b, &err), DMC_OK);
    print_message("coddyc: max error %g with %zu bytes\n", max_abs_error(a, b), size);
    assert_true(max_abs_error(a, b) < 5e-4);
    dmc_animation_destroy(b);
    dmc_buffer_free(NULL, bytes);
    dmc_buffer_free(NULL, again);
    p.mode = (dmc_mode)7;
    assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &size, NULL, &err), DMC_ERROR_INVALID_ARGUMENT);
    dmc_animation_destroy(a);
}

static void test_round_trip_edge_cases(void **state)
{
    dmc_animation *a = make_wave(6, 5, 1, 0), *b = NULL;
    dmc_encoder_params p;
    dmc_error err = {0};
    uint8_t *bytes = NULL;
    size_t size = 0;
    uint32_t basis[] = {0, 1, 3, 200};
    double error[4];
    size_t k;
    (void)state;
    /* one frame; B = 0 (mean only), B clamped to 3F */
    for (k = 0; k < 4; k++) {
        dmc_encoder_params_default(&p);
        p.keep_order = 1;
        p.basis_count = basis[k];
        p.k = 10;
        assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &size, NULL, &err), DMC_OK);
        assert_int_equal(dmc_decode(bytes, size, NULL, &b, &err), DMC_OK);
        error[k] = max_abs_error(a, b);
        print_message("one frame, B = %u: max error %.6f\n", basis[k], error[k]);
        dmc_animation_destroy(b);
        dmc_buffer_free(NULL, bytes);
    }
    /* B = 0 puts every vertex at the mean: the error is the largest
     * distance from the centroid, 0.25 along x on this 6 x 5 grid of
     * spacing 0.1; one vector carries one direction of three, so B = 1
     * keeps most of the other directions' spread (0.221: 0.2 along y, and
     * z); three carry the frame exactly, up to the quantisation */
    assert_true(fabs(error[0] - 0.25) < 1e-3);
    assert_true(error[1] > 0.2 && error[1] < 0.95 * error[0]);
    assert_true(error[2] < 1e-3 && error[3] < 1e-3);
    /* refused inputs */
    dmc_encoder_params_default(&p);
    p.k = NAN;
    assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &size, NULL, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_null(bytes);
    dmc_animation_positions(a)[7] = INFINITY;
    assert_int_equal(dmc_encode(a, NULL, NULL, &bytes, &size, NULL, &err), DMC_ERROR_BAD_DATA);
    assert_non_null(strstr(err.message, "vertex 2"));
    assert_int_equal(dmc_animation_set_triangles(a, NULL, 0, &err), DMC_OK);
    assert_int_equal(dmc_encode(a, NULL, NULL, &bytes, &size, NULL, &err), DMC_ERROR_BAD_DATA);
    assert_non_null(strstr(err.message, "no triangles"));
    dmc_animation_destroy(a);
}

/* Meshes real files contain: degenerate and duplicated triangles, a
 * non-manifold edge, a flipped triangle, vertices at the same position
 * (zero-length edges), unreferenced vertices, several components. All are
 * encoded, and decode close to the input. */
static void test_messy_meshes(void **state)
{
    const uint32_t tris[] = {0, 1, 2, 1, 3, 2, 2, 3, 4, /* a strip */
                             0, 1, 2,                   /* duplicate */
                             1, 1, 3,                   /* degenerate */
                             1, 2, 5,                   /* third triangle on edge 1-2 */
                             3, 2, 4,                   /* flipped duplicate */
                             6, 7, 8, 7, 9, 8,          /* second component */
                             10, 11, 12};               /* 10 and 11 coincide */
    const uint32_t T = sizeof tris / sizeof tris[0] / 3, V = 15, F = 9; /* 13, 14 unused */
    dmc_animation *a = NULL, *b = NULL;
    dmc_encoder_params p;
    dmc_error err = {0};
    uint8_t *bytes = NULL;
    size_t size = 0;
    uint32_t f, v;
    (void)state;
    assert_int_equal(dmc_animation_create(V, F, NULL, &a, &err), DMC_OK);
    for (f = 0; f < F; f++)
        for (v = 0; v < V; v++) {
            float *q = dmc_animation_positions(a) + ((size_t)f * V + v) * 3;
            uint32_t w = v == 11 ? 10 : v;
            q[0] = (float)(w % 4) + 0.05f * (float)f;
            q[1] = (float)(w / 4) + 0.02f * (float)(f * w % 3);
            q[2] = 0.1f * (float)sin(0.3 * f + w);
        }
    assert_int_equal(dmc_animation_set_triangles(a, tris, T, &err), DMC_OK);
    {
        int mode;
        for (mode = 0; mode < 2; mode++) {
            dmc_encoder_params_default(&p);
            p.keep_order = 1;
            p.k = 14;
            p.qb = 20;
            p.mode = (dmc_mode)mode;
            assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &size, NULL, &err), DMC_OK);
            assert_int_equal(dmc_decode(bytes, size, NULL, &b, &err), DMC_OK);
            assert_int_equal(dmc_animation_triangle_count(b), T);
            print_message("messy mesh, mode %d: max error %g in %zu bytes\n", mode, max_abs_error(a, b), size);
            assert_true(max_abs_error(a, b) < 1e-3);
            dmc_animation_destroy(b);
            dmc_buffer_free(NULL, bytes);
        }
    }
    dmc_animation_destroy(a);
}

static void test_streaming_any_split(void **state)
{
    dmc_animation *a = make_wave(20, 14, 30, 0), *ref = NULL;
    dmc_encoder_params p;
    dmc_error err = {0};
    uint8_t *bytes = NULL;
    size_t size = 0, pos = 0;
    dmc_decoder *d = NULL;
    dmc_event ev;
    uint32_t V, segments_seen = 0, header_seen = 0, f;
    float *frame;
    (void)state;
    dmc_encoder_params_default(&p);
    p.segment_frames = 7;
    assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &size, NULL, &err), DMC_OK);
    assert_int_equal(dmc_decode(bytes, size, NULL, &ref, &err), DMC_OK);
    V = dmc_animation_vertex_count(a);
    frame = malloc(V * 3 * sizeof *frame);
    assert_int_equal(dmc_decoder_create(NULL, &d, &err), DMC_OK);
    while (pos < size || !header_seen || segments_seen < 5) {
        size_t n = 1 + next_random() % 97;
        if (n > size - pos)
            n = size - pos;
        assert_int_equal(dmc_decoder_push(d, bytes + pos, n, &err), DMC_OK);
        pos += n;
        if (pos == size)
            dmc_decoder_finish(d);
        for (;;) {
            assert_int_equal(dmc_decoder_next(d, &ev, &err), DMC_OK);
            if (ev.type == DMC_EVENT_NEED_DATA)
                break;
            if (ev.type == DMC_EVENT_HEADER) {
                dmc_stream_info info;
                assert_int_equal(segments_seen, 0);
                header_seen = 1;
                assert_int_equal(dmc_decoder_info(d, &info), DMC_OK);
                assert_int_equal(info.segment_count, 5);
                assert_int_equal(info.frame_count, 30);
            } else if (ev.type == DMC_EVENT_SEGMENT) {
                dmc_segment_view view;
                assert_true(header_seen);
                assert_int_equal(ev.segment, segments_seen);
                assert_int_equal(dmc_decoder_segment(d, ev.segment, &view), DMC_OK);
                for (f = view.first_frame; f < view.first_frame + view.frame_count; f++) {
                    assert_int_equal(dmc_decoder_frame_positions(d, f, 1, frame, &err), DMC_OK);
                    /* bit-identical to the one-shot decode */
                    assert_memory_equal(frame, dmc_animation_positions_const(ref) + (size_t)f * V * 3,
                                        V * 3 * sizeof *frame);
                }
                dmc_decoder_release_segment(d, ev.segment);
                assert_int_not_equal(dmc_decoder_frame_positions(d, view.first_frame, 0, frame, &err), DMC_OK);
                segments_seen++;
            } else if (ev.type == DMC_EVENT_PREVIEW) {
                assert_int_equal(ev.segment, segments_seen); /* test_progressive_previews checks them */
            } else {
                assert_int_equal(ev.type, DMC_EVENT_END);
                assert_int_equal(segments_seen, 5);
                goto out;
            }
        }
    }
out:
    dmc_decoder_destroy(d);
    free(frame);
    dmc_animation_destroy(ref);
    dmc_animation_destroy(a);
    dmc_buffer_free(NULL, bytes);
}

/* Progressive segments: a preview after each chunk of a segment, with
 * the basis vectors so far, whose positions are exactly those of the
 * complete segment's first basis_count vectors (sums in ascending j, in
 * float), and a complete segment equal to a decode in one go. */
static void test_progressive_previews(void **state)
{
    enum { MAXP = 16 };
    dmc_animation *a = make_wave(30, 24, 40, 0), *ref = NULL;
    dmc_encoder_params p;
    dmc_error err = {0};
    uint8_t *bytes = NULL;
    size_t size = 0, pos = 0, first_preview_at = 0;
    dmc_decoder *d = NULL;
    dmc_event ev;
    uint32_t V, F = 40, counts[MAXP], n_previews = 0, f, i, j, done = 0, total = 0;
    float *previews[MAXP], *frame;
    (void)state;
    dmc_encoder_params_default(&p);
    p.basis_count = 12;
    p.part_values = 64;
    assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &size, NULL, &err), DMC_OK);
    assert_int_equal(dmc_decode(bytes, size, NULL, &ref, &err), DMC_OK);
    V = dmc_animation_vertex_count(a);
    frame = malloc((size_t)V * 3 * sizeof *frame);
    assert_int_equal(dmc_decoder_create(NULL, &d, &err), DMC_OK);
    while (!done) {
        size_t n = size - pos < 37 ? size - pos : 37;
        assert_int_equal(dmc_decoder_push(d, bytes + pos, n, &err), DMC_OK);
        pos += n;
        if (pos == size)
            dmc_decoder_finish(d);
        for (;;) {
            dmc_segment_view view;
            assert_int_equal(dmc_decoder_next(d, &ev, &err), DMC_OK);
            if (ev.type == DMC_EVENT_NEED_DATA || ev.type == DMC_EVENT_HEADER)
                break;
            if (ev.type == DMC_EVENT_END) {
                done = 1;
                break;
            }
            assert_int_equal(ev.segment, 0);
            assert_int_equal(dmc_decoder_segment(d, 0, &view), DMC_OK);
            if (!total)
                total = view.basis_total; /* at most B = 12: what the wave's PCA holds */
            assert_int_equal(view.basis_total, total);
            assert_true(view.basis_stride >= view.basis_count);
            if (ev.type == DMC_EVENT_PREVIEW) {
                assert_true(n_previews < MAXP);
                assert_true(view.basis_count > (n_previews ? counts[n_previews - 1] : 0));
                assert_true(view.basis_count < total);
                if (!n_previews)
                    first_preview_at = pos;
                counts[n_previews] = view.basis_count;
                previews[n_previews] = malloc((size_t)F * V * 3 * sizeof(float));
                for (f = 0; f < F; f++)
                    assert_int_equal(dmc_decoder_frame_positions(d, f, 0, previews[n_previews] + (size_t)f * V * 3,
                                                                 &err), DMC_OK);
                n_previews++;
                continue;
            }
            assert_int_equal(ev.type, DMC_EVENT_SEGMENT);
            assert_int_equal(view.basis_count, total);
            assert_int_equal(view.basis_stride, total);
            /* each preview is the complete segment's prefix, bit for bit */
            for (i = 0; i < n_previews; i++)
                for (f = 0; f < F; f++) {
                    uint32_t v, ax;
                    for (v = 0; v < V; v++)
                        for (ax = 0; ax < 3; ax++) {
                            size_t row = (size_t)ax * F + f;
                            float q = view.mean[row];
                            for (j = 0; j < counts[i]; j++)
                                q = q + view.features[(size_t)j * V + v] * view.basis[row * total + j];
                            frame[3 * (size_t)v + ax] = q;
                        }
                    assert_memory_equal(frame, previews[i] + (size_t)f * V * 3, (size_t)V * 3 * sizeof *frame);
                }
            for (f = 0; f < F; f++) {
                assert_int_equal(dmc_decoder_frame_positions(d, f, 1, frame, &err), DMC_OK);
                assert_memory_equal(frame, dmc_animation_positions_const(ref) + (size_t)f * V * 3,
                                    (size_t)V * 3 * sizeof *frame);
            }
        }
    }
    print_message("%u previews (%u .. %u of %u basis vectors), the first after %zu of %zu bytes\n", n_previews,
                  counts[0], counts[n_previews - 1], total, first_preview_at, size);
    assert_true(total >= 6);
    assert_true(n_previews >= 3);
    assert_int_equal(counts[0], 1);
    for (i = 0; i < n_previews; i++)
        free(previews[i]);
    dmc_decoder_destroy(d);
    free(frame);
    dmc_animation_destroy(ref);
    dmc_animation_destroy(a);
    dmc_buffer_free(NULL, bytes);
}

/* A corrupt chunk met while streaming in small pieces is reported at its
 * offset in the file, not in the decoder's compacted buffer. */
static void test_streaming_error_offset(void **state)
{
    dmc_animation *a = make_wave(60, 50, 60, 0);
    dmc_encoder_params p;
    dmc_error err = {0};
    uint8_t *bytes = NULL;
    size_t size = 0, pos = 8, chunk = 0, k;
    dmc_decoder *d = NULL;
    dmc_event ev;
    dmc_status st = DMC_OK;
    char want[64];
    (void)state;
    dmc_encoder_params_default(&p);
    p.segment_frames = 12;
    assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &size, NULL, &err), DMC_OK);
    /* the last chunk: HEAD, CONN, SEGM 0 .. 4; the decoder's buffer
     * (4 KiB at first) has been compacted by then */
    print_message("%zu bytes\n", size);
    assert_true(size > 2 * 4096);
    for (k = 0; k < 7; k++) {
        chunk = pos;
        pos += 12 + (bytes[pos + 4] | bytes[pos + 5] << 8 | bytes[pos + 6] << 16 | (size_t)bytes[pos + 7] << 24);
    }
    bytes[chunk + 20] ^= 0x10;
    snprintf(want, sizeof want, "CRC mismatch in chunk %.4s at byte %zu", (const char *)bytes + chunk, chunk);
    assert_int_equal(dmc_decoder_create(NULL, &d, &err), DMC_OK);
    for (pos = 0; pos < size && st == DMC_OK; pos += 64) {
        assert_int_equal(dmc_decoder_push(d, bytes + pos, size - pos < 64 ? size - pos : 64, &err), DMC_OK);
        do
            st = dmc_decoder_next(d, &ev, &err);
        while (st == DMC_OK && ev.type != DMC_EVENT_NEED_DATA);
    }
    assert_int_equal(st, DMC_ERROR_FORMAT);
    print_message("%s\n", err.message);
    assert_string_equal(err.message, want);
    dmc_decoder_destroy(d);
    dmc_animation_destroy(a);
    dmc_buffer_free(NULL, bytes);
}

static void test_hostile_bytes(void **state)
{
    dmc_animation *a = make_wave(12, 9, 20, 1), *b = NULL;
    dmc_encoder_params p;
    dmc_error err = {0};
    uint8_t *bytes = NULL, *copy;
    size_t size = 0, i;
    int k;
    (void)state;
    dmc_encoder_params_default(&p);
    p.keep_order = 1;
    p.segment_frames = 8;
    assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &size, NULL, &err), DMC_OK);
    copy = malloc(size);
    /* every truncation is an error (and never a crash) */
    for (i = 0; i < size; i++) {
        dmc_status st = dmc_decode(bytes, i, NULL, &b, &err);
        assert_true(st == DMC_ERROR_TRUNCATED || st == DMC_ERROR_FORMAT);
        assert_null(b);
    }
    /* extra bytes, bad signature, another major version */
    memcpy(copy, bytes, size);
    assert_int_equal(dmc_decode(copy, size - 1, NULL, &b, &err), DMC_ERROR_TRUNCATED);
    copy[0] = 'X';
    assert_int_equal(dmc_decode(copy, size, NULL, &b, &err), DMC_ERROR_FORMAT);
    memcpy(copy, bytes, size);
    copy[4] = DMC_FORMAT_VERSION_MAJOR + 1;
    assert_int_equal(dmc_decode(copy, size, NULL, &b, &err), DMC_ERROR_UNSUPPORTED);
    /* single-bit flips and byte overwrites: CRC or validation catches them */
    for (k = 0; k < 2000; k++) {
        dmc_status st;
        memcpy(copy, bytes, size);
        i = next_random() % size;
        if (k & 1)
            copy[i] ^= (uint8_t)(1u << (next_random() % 8));
        else
            copy[i] = (uint8_t)next_random();
        st = dmc_decode(copy, size, NULL, &b, &err);
        if (st == DMC_OK) {
            /* only an unchanged file decodes, or one whose minor version
             * (bytes 6 and 7) changed: decoders accept every minor version */
            assert_true(i == 6 || i == 7 || copy[i] == bytes[i]);
            dmc_animation_destroy(b);
        } else {
            assert_true(st == DMC_ERROR_FORMAT || st == DMC_ERROR_TRUNCATED || st == DMC_ERROR_UNSUPPORTED);
        }
    }
    free(copy);
    dmc_buffer_free(NULL, bytes);
    dmc_animation_destroy(a);
}

/* Encodes and decodes a with p; returns the bpfv and fills r. */
static double encode_measure(const dmc_animation *a, const dmc_encoder_params *p, dmc_metric_result *r)
{
    dmc_animation *b = NULL;
    dmc_error err = {0};
    dmc_metric *m = NULL;
    size_t size = 0;
    uint8_t *bytes = encode_bytes(a, p, &size);
    assert_int_equal(dmc_decode(bytes, size, NULL, &b, &err), DMC_OK);
    assert_int_equal(dmc_metric_create(NULL, dmc_animation_vertex_count(a), dmc_animation_frame_count(a),
                                       dmc_animation_positions_const(a), DMC_FLOAT32,
                                       dmc_animation_triangles(a), dmc_animation_triangle_count(a), NULL, &m,
                                       &err),
                     DMC_OK);
    assert_int_equal(dmc_metric_evaluate(m, dmc_animation_positions_const(b), DMC_FLOAT32, r, &err), DMC_OK);
    dmc_metric_destroy(m);
    dmc_buffer_free(NULL, bytes);
    dmc_animation_destroy(b);
    return size * 8.0 / ((double)dmc_animation_vertex_count(a) * dmc_animation_frame_count(a));
}

/* --keep-order on a shared sequence adds the PERM chunk and nothing else:
 * the file is longer by exactly that chunk, and the positions are the
 * unordered file's, bit for bit, moved to the input's order. (The rates
 * and STED of the shared sequences are pinned in test_figures.c.) */
static void test_shared_keep_order(void **state)
{
    dmc_animation *a = load_shared_sequence("chickenCrossing"), *kept = NULL, *coded;
    dmc_encoder_params p;
    dmc_encode_stats s0, s1;
    dmc_error err = {0};
    uint8_t *b0 = NULL, *b1 = NULL;
    size_t n0 = 0, n1 = 0;
    (void)state;
    dmc_encoder_params_default(&p);
    assert_int_equal(dmc_encode(a, &p, NULL, &b0, &n0, &s0, &err), DMC_OK);
    p.keep_order = 1;
    assert_int_equal(dmc_encode(a, &p, NULL, &b1, &n1, &s1, &err), DMC_OK);
    assert_int_equal(s0.permutation_bytes, 0);
    assert_true(s1.permutation_bytes > 0);
    assert_int_equal(n1, n0 + s1.permutation_bytes);
    assert_int_equal(s1.segment_bytes, s0.segment_bytes);
    assert_int_equal(s1.connectivity_bytes, s0.connectivity_bytes);
    coded = decode_in_input_order(a, b0, n0);
    assert_int_equal(dmc_decode(b1, n1, NULL, &kept, &err), DMC_OK);
    assert_memory_equal(dmc_animation_positions_const(coded), dmc_animation_positions_const(kept),
                        (size_t)dmc_animation_vertex_count(a) * dmc_animation_frame_count(a) * 3 * sizeof(float));
    print_message("chickenCrossing: %zu bytes, %zu with the order (PERM %llu)\n", n0, n1,
                  (unsigned long long)s1.permutation_bytes);
    dmc_animation_destroy(coded);
    dmc_animation_destroy(kept);
    dmc_buffer_free(NULL, b0);
    dmc_buffer_free(NULL, b1);
    dmc_animation_destroy(a);
}

/* pdance's parameters near its STED 0.02 point, fixed, in input order. */
static void pdance_fixed_params(dmc_encoder_params *p)
{
    dmc_encoder_params_default(p);
    p->k = 2.8;
    p->qb = 10.5;
    p->basis_count = 37;
    p->keep_order = 1;
}

/* Error diffusion in the Laplacian quantiser: at the same parameters it
 * lowers STED (about 10% on pdance) and KG for a few percent more rate, a
 * better trade than a finer k (docs/BENCHMARKS.md); out-of-range fractions
 * are refused. */
static void test_noise_shaping(void **state)
{
    dmc_animation *a = load_shared_sequence("pdance");
    dmc_encoder_params p;
    dmc_metric_result plain, shaped;
    dmc_error err = {0};
    uint8_t *bytes = NULL;
    size_t size = 0;
    double plain_bpfv, shaped_bpfv;
    (void)state;
    pdance_fixed_params(&p);
    p.geometry_columns = 0; /* the Tutte coordinates alone */
    p.noise_shaping = 0.0;
    plain_bpfv = encode_measure(a, &p, &plain);
    p.noise_shaping = 0.5;
    shaped_bpfv = encode_measure(a, &p, &shaped);
    print_message("plain %.4f bpfv STED %.5f KG %.4f; shaped %.4f bpfv STED %.5f KG %.4f\n", plain_bpfv,
                  plain.sted, plain.kg, shaped_bpfv, shaped.sted, shaped.kg);
    /* more STED saved than rate spent (at this slope 1% of STED is worth
     * about 1% of rate) */
    assert_true(shaped.sted < 0.9 * plain.sted);
    assert_true(shaped.kg < plain.kg);
    assert_true(shaped_bpfv < 1.06 * plain_bpfv);
    p.noise_shaping = 1.5;
    assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &size, NULL, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "noise shaping"));
    dmc_animation_destroy(a);
}

/* The geometric stage on pdance: at the same parameters, against Tutte
 * weights for every basis vector, a smaller file (about 12% on pdance) at
 * about the same STED; decoded by the real decoder. */
static void test_geometric_stage(void **state)
{
    dmc_animation *a = load_shared_sequence("pdance");
    dmc_encoder_params p;
    dmc_metric_result tutte, geo;
    double tutte_bpfv, geo_bpfv;
    (void)state;
    pdance_fixed_params(&p);
    p.geometry_columns = 0;
    tutte_bpfv = encode_measure(a, &p, &tutte);
    p.geometry_columns = 3;
    geo_bpfv = encode_measure(a, &p, &geo);
    print_message("Tutte %.4f bpfv STED %.5f KG %.4f; geometric %.4f bpfv STED %.5f KG %.4f\n", tutte_bpfv,
                  tutte.sted, tutte.kg, geo_bpfv, geo.sted, geo.kg);
    assert_true(geo_bpfv < 0.93 * tutte_bpfv);
    assert_true(geo.sted < 1.05 * tutte.sted);
    {
        /* more geometry columns than the SEGM field holds */
        dmc_error err = {0};
        uint8_t *bytes = NULL;
        size_t size = 0;
        p.geometry_columns = 256;
        assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &size, NULL, &err), DMC_ERROR_INVALID_ARGUMENT);
        assert_non_null(strstr(err.message, "geometry columns 256"));
    }
    dmc_animation_destroy(a);
}

/* The automatic geometry columns code each segment as one of the fixed
 * choices, byte for byte, and take the fourth column into the first stage
 * where it carries shape: on pcow its stage frame's edges are twice as
 * accurate with four columns, and the file is smaller at a lower STED; on
 * pdance, where the fourth column adds little, three stay. */
static void test_geometry_columns_auto(void **state)
{
    static const char *names[2] = {"pcow", "pdance"};
    static const uint32_t chosen[2] = {4, 3};
    int k;
    (void)state;
    for (k = 0; k < 2; k++) {
        dmc_animation *a = load_shared_sequence(names[k]);
        dmc_encoder_params p;
        uint8_t *fixed[2], *automatic;
        size_t fixed_size[2], automatic_size;
        dmc_metric_result r3, r4;
        uint32_t c;
        pdance_fixed_params(&p);
        if (k == 0) {
            p.basis_count = 64;
            p.k = 3.5;
            p.qb = 11.0;
        }
        for (c = 3; c <= 4; c++) {
            p.geometry_columns = c;
            fixed[c - 3] = encode_bytes(a, &p, &fixed_size[c - 3]);
        }
        p.geometry_columns = DMC_GEOMETRY_COLUMNS_AUTO;
        automatic = encode_bytes(a, &p, &automatic_size);
        c = chosen[k];
        print_message("%s: C = 3 %zu bytes, C = 4 %zu bytes, auto %zu bytes\n", names[k], fixed_size[0],
                      fixed_size[1], automatic_size);
        assert_true(automatic_size == fixed_size[c - 3]);
        assert_memory_equal(automatic, fixed[c - 3], automatic_size);
        if (k == 0) {
            p.geometry_columns = 3;
            encode_measure(a, &p, &r3);
            p.geometry_columns = 4;
            encode_measure(a, &p, &r4);
            assert_true(fixed_size[1] < fixed_size[0]);
            assert_true(r4.sted < r3.sted);
        }
        dmc_buffer_free(NULL, fixed[0]);
        dmc_buffer_free(NULL, fixed[1]);
        dmc_buffer_free(NULL, automatic);
        dmc_animation_destroy(a);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_range_coder_round_trip),
        cmocka_unit_test(test_connectivity_cases),
        cmocka_unit_test(test_connectivity_topologies),
        cmocka_unit_test(test_connectivity_more_topologies),
        cmocka_unit_test(test_connectivity_repeats),
        cmocka_unit_test(test_connectivity_random_bytes),
        cmocka_unit_test(test_permutation),
        cmocka_unit_test(test_permutation_guesses),
        cmocka_unit_test(test_connectivity_shared_meshes),
        cmocka_unit_test(test_round_trip_keep_order),
        cmocka_unit_test(test_round_trip_coddyc),
        cmocka_unit_test(test_round_trip_edge_cases),
        cmocka_unit_test(test_messy_meshes),
        cmocka_unit_test(test_streaming_any_split),
        cmocka_unit_test(test_progressive_previews),
        cmocka_unit_test(test_streaming_error_offset),
        cmocka_unit_test(test_hostile_bytes),
        cmocka_unit_test(test_shared_keep_order),
        cmocka_unit_test(test_noise_shaping),
        cmocka_unit_test(test_geometric_stage),
        cmocka_unit_test(test_geometry_columns_auto),
    };
    return cmocka_run_group_tests_name("codec", tests, NULL, NULL);
}
