/*
 * io_file.c - what every reader and writer uses: whole-file reads, atomic
 * writes, frame patterns, checked position decoding. The readers build on
 * it; the dispatch over them is io_read.c (so nothing here calls a reader).
 */
#include "io.h"
#include "dmc_io.h"

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

char *dmc_strdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d)
        memcpy(d, s, n);
    return d;
}

dmc_status dmc_read_file(const char *path, const dmc_alloc *alloc, uint8_t **data,
                         size_t *size, dmc_error *err)
{
    FILE *f;
    struct stat st;
    uint8_t *buf;
    size_t n, got;

    *data = NULL;
    *size = 0;
    f = fopen(path, "rb");
    if (!f)
        return dmc_fail(err, DMC_ERROR_IO, "%s: cannot open: %s", path, strerror(errno));
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
        fclose(f);
        return dmc_fail(err, DMC_ERROR_IO, "%s: not a regular file", path);
    }
    if ((uint64_t)st.st_size >= (uint64_t)SIZE_MAX) {
        fclose(f);
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "%s: file too large", path);
    }
    n = (size_t)st.st_size;
    buf = dmc_alloc_array(alloc, n + 1, 1);
    if (!buf) {
        fclose(f);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "%s: out of memory for %zu bytes", path, n);
    }
    got = n ? fread(buf, 1, n, f) : 0;
    fclose(f);
    if (got != n) {
        dmc_free(alloc, buf);
        return dmc_fail(err, DMC_ERROR_IO, "%s: read %zu of %zu bytes", path, got, n);
    }
    buf[n] = 0;
    *data = buf;
    *size = n;
    return DMC_OK;
}

/* splitmix64's finaliser: neighbouring inputs give unrelated outputs. */
static uint64_t mix64(uint64_t x)
{
    x += 0x9e3779b97f4a7c15u;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9u;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebu;
    return x ^ (x >> 31);
}

/* Creates PATH.XXXXXX.partial, a new file beside path: a unique name, so
 * that two runs writing the same output never write into one file (every
 * writer of the library and the tools comes here). open(O_EXCL)
 * rather than mkstemp: the same uniqueness, but the mode is 0666 less the
 * umask, as fopen gives, where mkstemp's 0600 would be the published
 * file's. Returns NULL with errno set on failure. */
static FILE *create_partial(const char *path, char *tmp)
{
    size_t n = strlen(path);
    int attempt, e = EEXIST;
    for (attempt = 0; attempt < 100 && e == EEXIST; attempt++) {
        struct timespec ts;
        uint64_t r;
        int fd, i;
        clock_gettime(CLOCK_REALTIME, &ts);
        /* no shared counter (no global state): the caller's buffer tells
         * threads apart, the attempt number retries */
        r = mix64(((uint64_t)getpid() << 32) ^ ((uint64_t)ts.tv_sec << 30) ^ (uint64_t)ts.tv_nsec ^
                  (uint64_t)(uintptr_t)tmp ^ ((uint64_t)attempt << 56));
        memcpy(tmp, path, n);
        tmp[n] = '.';
        for (i = 0; i < 6; i++, r /= 36)
            tmp[n + 1 + i] = "0123456789abcdefghijklmnopqrstuvwxyz"[r % 36];
        memcpy(tmp + n + 7, ".partial", 9);
        fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL, 0666);
        if (fd >= 0) {
            FILE *f = fdopen(fd, "wb");
            if (f)
                return f;
            e = errno;
            close(fd);
            remove(tmp);
            break;
        }
        e = errno;
    }
    errno = e;
    return NULL;
}

dmc_status dmc_out_open(dmc_out *out, const char *path, dmc_error *err)
{
    size_t n = strlen(path);
    memset(out, 0, sizeof *out);
    out->final_path = dmc_strdup(path);
    out->temp_path = malloc(n + 16);
    if (!out->final_path || !out->temp_path) {
        dmc_out_discard(out);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "%s: out of memory", path);
    }
    out->file = create_partial(path, out->temp_path);
    if (!out->file) {
        int e = errno;
        free(out->temp_path); /* nothing was created under it */
        out->temp_path = NULL;
        dmc_out_discard(out);
        return dmc_fail(err, DMC_ERROR_IO, "%s: cannot create: %s", path, strerror(e));
    }
    return DMC_OK;
}

dmc_status dmc_write_bytes(const char *path, const void *data, size_t size, dmc_error *err)
{
    dmc_out out;
    dmc_status st;
    if (!path || (!data && size))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_write_bytes: NULL argument");
    st = dmc_out_open(&out, path, err);
    if (st != DMC_OK)
        return st;
    dmc_out_write(&out, data, size);
    st = dmc_out_close(&out, err);
    if (st == DMC_OK)
        st = dmc_out_publish(&out, err);
    dmc_out_discard(&out);
    return st;
}

void dmc_out_write(dmc_out *out, const void *bytes, size_t count)
{
    if (!out->failed && count && fwrite(bytes, 1, count, out->file) != count)
        out->failed = errno ? errno : EIO;
}

void dmc_out_write_floats(dmc_out *out, const float *values, size_t count,
                          void (*store)(uint8_t *, uint32_t))
{
    uint8_t block[4096];
    size_t i = 0;
    while (i < count) {
        size_t k, m = count - i < sizeof block / 4 ? count - i : sizeof block / 4;
        for (k = 0; k < m; k++)
            store(block + 4 * k, dmc_float_to_bits(values[i + k]));
        dmc_out_write(out, block, 4 * m);
        i += m;
    }
}

dmc_status dmc_out_close(dmc_out *out, dmc_error *err)
{
    if (out->file) {
        if (fclose(out->file) != 0 && !out->failed)
            out->failed = errno ? errno : EIO;
        out->file = NULL;
    }
    if (out->failed)
        return dmc_fail(err, DMC_ERROR_IO, "%s: write failed: %s", out->final_path,
                        strerror(out->failed));
    return DMC_OK;
}

dmc_status dmc_out_publish(dmc_out *out, dmc_error *err)
{
    if (rename(out->temp_path, out->final_path) != 0)
        return dmc_fail(err, DMC_ERROR_IO, "%s: cannot rename the finished file into place: %s",
                        out->final_path, strerror(errno));
    free(out->temp_path);
    out->temp_path = NULL;
    return DMC_OK;
}

void dmc_out_discard(dmc_out *out)
{
    if (out->file) {
        fclose(out->file);
        out->file = NULL;
    }
    if (out->temp_path) {
        remove(out->temp_path);
        free(out->temp_path);
        out->temp_path = NULL;
    }
    free(out->final_path);
    out->final_path = NULL;
}

int dmc_pattern_is_valid(const char *p)
{
    int conversions = 0;
    for (; *p; p++) {
        if (*p != '%')
            continue;
        p++;
        if (*p == '%')
            continue;
        while (*p == '0' || *p == '-')
            p++;
        while (isdigit((unsigned char)*p))
            p++;
        if (*p != 'd' && *p != 'i' && *p != 'u')
            return 0;
        conversions++;
    }
    return conversions == 1;
}

dmc_status dmc_decode_positions(float *dst, const uint8_t *src, size_t count,
                                uint32_t (*load)(const uint8_t *), uint32_t vertex_count,
                                const char *name, dmc_error *err)
{
    size_t i;
    for (i = 0; i < count; i++) {
        float x = dmc_bits_to_float(load(src + 4 * i));
        /* NaN and Inf are the values whose exponent bits are all ones. */
        if ((dmc_float_to_bits(x) & 0x7f800000u) == 0x7f800000u) {
            size_t v = i / 3;
            return dmc_fail(err, DMC_ERROR_BAD_DATA, "%s: frame %zu, vertex %zu: %c coordinate is %s",
                            name, v / vertex_count, v % vertex_count, "xyz"[i % 3],
                            (dmc_float_to_bits(x) & 0x007fffffu) ? "NaN" : "infinite");
        }
        dst[i] = x;
    }
    return DMC_OK;
}
