/*
 * io_read.c - format guessing and dmc_read_animation's dispatch over the
 * readers (io_pc2.c, io_mdd.c, io_obj.c, the glTF bridge).
 */
#include "io.h"
#include "io_gltf.h"
#include "dmc_io.h"

#include <ctype.h>
#include <string.h>
#include <sys/stat.h>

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
        dmc_status st = dmc_gltf_create(path, allocator, &g, err);
        if (st == DMC_OK)
            st = dmc_gltf_bake(g, 0, 30.0, allocator, out, err);
        dmc_gltf_destroy(g);
        return st;
    }
    case DMC_FORMAT_UNKNOWN:
        break;
    }
    return dmc_fail(err, DMC_ERROR_UNSUPPORTED,
                    "%s: unknown format (expected .pc2, .mdd, .obj, .gltf, .glb, a directory of OBJs or a %%d pattern)",
                    path);
}

