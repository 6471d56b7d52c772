/*
 * io_file.c - whole-file reads, atomic writes, format guessing and the
 * dispatch of dmc_read_animation / dmc_write_animation.
 */
#include "io.h"

#include <ctype.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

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
    snprintf(out->temp_path, n + 16, "%s.dmc-partial", path);
    out->file = fopen(out->temp_path, "wb");
    if (!out->file) {
        int e = errno;
        dmc_out_discard(out);
        return dmc_fail(err, DMC_ERROR_IO, "%s: cannot create: %s", path, strerror(e));
    }
    return DMC_OK;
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

static int has_extension(const char *path, const char *ext)
{
    size_t n = strlen(path), m = strlen(ext), i;
    if (n < m)
        return 0;
    for (i = 0; i < m; i++)
        if (tolower((unsigned char)path[n - m + i]) != ext[i])
            return 0;
    return 1;
}

dmc_file_format dmc_guess_format(const char *path)
{
    struct stat st;
    if (!path)
        return DMC_FORMAT_UNKNOWN;
    if (strchr(path, '%') || (stat(path, &st) == 0 && S_ISDIR(st.st_mode)))
        return DMC_FORMAT_OBJ_SEQUENCE;
    if (has_extension(path, ".pc2"))
        return DMC_FORMAT_PC2;
    if (has_extension(path, ".mdd"))
        return DMC_FORMAT_MDD;
    if (has_extension(path, ".obj"))
        return DMC_FORMAT_OBJ;
    if (has_extension(path, ".gltf") || has_extension(path, ".glb"))
        return DMC_FORMAT_GLTF;
    return DMC_FORMAT_UNKNOWN;
}

typedef dmc_status (*memory_reader)(const uint8_t *, size_t, const char *, const dmc_allocator *,
                                    dmc_animation **, dmc_error *);

static dmc_status read_whole(const char *path, memory_reader reader, const dmc_allocator *allocator,
                             dmc_animation **out, dmc_error *err)
{
    dmc_alloc alloc;
    uint8_t *data;
    size_t size;
    dmc_status st;

    dmc_alloc_init(&alloc, allocator);
    st = dmc_read_file(path, &alloc, &data, &size, err);
    if (st != DMC_OK)
        return st;
    st = reader(data, size, path, allocator, out, err);
    dmc_free(&alloc, data);
    return st;
}

dmc_status dmc_read_animation(const char *path, dmc_file_format format,
                              const dmc_allocator *allocator, dmc_animation **out,
                              dmc_error *err)
{
    dmc_alloc alloc;
    if (!out)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_read_animation: out is NULL");
    *out = NULL;
    if (!path)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_read_animation: path is NULL");
    if (format == DMC_FORMAT_UNKNOWN)
        format = dmc_guess_format(path);
    switch (format) {
    case DMC_FORMAT_PC2: return read_whole(path, dmc_read_pc2_memory, allocator, out, err);
    case DMC_FORMAT_MDD: return read_whole(path, dmc_read_mdd_memory, allocator, out, err);
    case DMC_FORMAT_OBJ: return read_whole(path, dmc_read_obj_memory, allocator, out, err);
    case DMC_FORMAT_OBJ_SEQUENCE:
        dmc_alloc_init(&alloc, allocator);
        return dmc_read_obj_sequence(path, &alloc, out, err);
    case DMC_FORMAT_GLTF: {
        /* the first clip at 30 fps, glTF vertex order */
        dmc_gltf *g = NULL;
        dmc_status st = dmc_gltf_open(path, allocator, &g, err);
        if (st == DMC_OK)
            st = dmc_gltf_bake(g, 0, 30.0, allocator, out, err);
        dmc_gltf_close(g);
        return st;
    }
    case DMC_FORMAT_UNKNOWN:
        break;
    }
    return dmc_fail(err, DMC_ERROR_UNSUPPORTED,
                    "%s: unknown format (expected .pc2, .mdd, .obj, .gltf, .glb, a directory of OBJs or a %%d pattern)",
                    path);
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
