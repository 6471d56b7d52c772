/*
 * testutil.h - shared helpers for the cmocka unit tests.
 */
#ifndef DMC_TESTUTIL_H
#define DMC_TESTUTIL_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dmc.h"
#include "dmc_io.h"
#include "dmc_metric.h"

/* ../shared/data, or $DMC_SHARED_DATA. NULL when absent: tests that need
 * it are then skipped and counted as such, never passed silently. */
static inline const char *shared_data_dir(void)
{
    static char path[4096];
    const char *env = getenv("DMC_SHARED_DATA");
    if (env && *env)
        snprintf(path, sizeof path, "%s", env);
    else
        snprintf(path, sizeof path, "../shared/data");
    return access(path, R_OK) == 0 ? path : NULL;
}

/* Fills buf with shared_data_dir()/rel, or skips the test. */
static inline const char *shared_path(char *buf, size_t size, const char *rel)
{
    const char *dir = shared_data_dir();
    if (!dir) {
        print_message("../shared/data not found: skipped\n");
        skip();
    }
    {
        int n = snprintf(buf, size, "%s/%s", dir, rel);
        assert_true(n > 0 && (size_t)n < size);
    }
    return buf;
}

/* A fresh temporary directory for one test, removed by the caller with
 * remove_tree(). */
static inline void make_temp_dir(char *buf, size_t size)
{
    snprintf(buf, size, "/tmp/dmc-test-XXXXXX");
    assert_non_null(mkdtemp(buf));
}

static inline void remove_tree(const char *dir)
{
    char cmd[4200];
    int n = snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    assert_true(n > 0 && (size_t)n < sizeof cmd);
    assert_int_equal(system(cmd), 0);
}

static inline void write_bytes(const char *path, const void *data, size_t size)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(data, 1, size, f), size);
    assert_int_equal(fclose(f), 0);
}

static inline void assert_rel_close(double got, double want, double rel)
{
    double err = fabs(got - want) / fabs(want);
    if (!(err <= rel))
        fail_msg("got %.17g, want %.17g (relative error %.3g > %.3g)", got, want, err, rel);
}

/* An allocator that counts the bytes live and their peak, and can fail the
 * fail_at-th allocation (1-based, once; 0: never). opaque: a test_counter. */
typedef struct test_counter {
    size_t current, peak;
    long allocs, frees, fail_at;
} test_counter;

static inline void *test_count_alloc(void *op, size_t n)
{
    test_counter *c = op;
    size_t *p;
    if (c->fail_at && c->allocs + 1 == c->fail_at) {
        c->fail_at = -1; /* fail once */
        return NULL;
    }
    p = malloc(n + 16);
    if (!p)
        return NULL;
    p[0] = n;
    c->allocs++;
    c->current += n;
    if (c->current > c->peak)
        c->peak = c->current;
    return (char *)p + 16;
}

static inline void test_count_free(void *op, void *ptr)
{
    test_counter *c = op;
    size_t *p;
    if (!ptr)
        return;
    p = (size_t *)((char *)ptr - 16);
    c->current -= p[0];
    c->frees++;
    free(p);
}

/* A shared sequence with its triangles (the test fails without ../shared). */
static inline dmc_animation *load_shared_sequence(const char *name)
{
    char pc2[4096], obj[4096], rel[64];
    dmc_animation *a = NULL, *mesh = NULL;
    dmc_error err = {0};
    snprintf(rel, sizeof rel, "seq/%s.pc2", name);
    shared_path(pc2, sizeof pc2, rel);
    snprintf(rel, sizeof rel, "seq/%s.obj", name);
    shared_path(obj, sizeof obj, rel);
    assert_int_equal(dmc_read_animation(pc2, DMC_FORMAT_UNKNOWN, NULL, &a, &err), DMC_OK);
    assert_int_equal(dmc_read_animation(obj, DMC_FORMAT_UNKNOWN, NULL, &mesh, &err), DMC_OK);
    assert_int_equal(dmc_animation_take_connectivity(a, mesh, &err), DMC_OK);
    dmc_animation_destroy(mesh);
    return a;
}

/* Encodes a with p into a buffer the caller frees (dmc_buffer_free). */
static inline uint8_t *encode_bytes(const dmc_animation *a, const dmc_encoder_params *p, size_t *size)
{
    dmc_error err = {0};
    uint8_t *bytes = NULL;
    assert_int_equal(dmc_encode(a, p, NULL, &bytes, size, NULL, &err), DMC_OK);
    return bytes;
}

/* Decodes a file made without the stored order and puts its frames back
 * in the input's order (dmc_vertex_order), so that the metric compares
 * corresponding vertices: the figures are those of the file a user gets. */
static inline dmc_animation *decode_in_input_order(const dmc_animation *a, const uint8_t *bytes, size_t size)
{
    uint32_t V = dmc_animation_vertex_count(a), F = dmc_animation_frame_count(a), i, f;
    uint32_t *new_to_old = malloc((size_t)V * sizeof *new_to_old);
    dmc_animation *coded = NULL, *out = NULL;
    dmc_error err = {0};
    assert_non_null(new_to_old);
    assert_int_equal(dmc_decode(bytes, size, NULL, &coded, &err), DMC_OK);
    assert_int_equal(dmc_vertex_order(a, NULL, new_to_old, &err), DMC_OK);
    assert_int_equal(dmc_animation_vertex_count(coded), V);
    assert_int_equal(dmc_animation_create(V, F, NULL, &out, &err), DMC_OK);
    for (f = 0; f < F; f++) {
        const float *src = dmc_animation_positions_const(coded) + (size_t)f * V * 3;
        float *dst = dmc_animation_positions(out) + (size_t)f * V * 3;
        for (i = 0; i < V; i++)
            memcpy(dst + (size_t)new_to_old[i] * 3, src + (size_t)i * 3, 3 * sizeof *src);
    }
    dmc_animation_destroy(coded);
    free(new_to_old);
    return out;
}

#endif
