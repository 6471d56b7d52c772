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

#endif
