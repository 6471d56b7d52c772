/*
 * io_writer.c - the streaming animation writer (dmc.h, dmc_writer_*) and
 * dmc_write_animation on top of it. Every file goes to a temporary name and
 * is renamed only when complete.
 */
#include "io.h"
#include "io_gltf.h"
#include "dmc_io.h"

#include <math.h>
#include <stdlib.h>

struct dmc_writer {
    dmc_file_format format;
    uint32_t vertex_count, frame_count, frames_written, triangle_count;
    uint32_t *triangles;
    char *pattern;
    dmc_out *outs;   /* one per frame for OBJ sequences, else one */
    uint32_t out_count;
    /* glTF: every frame is kept and the file written at close (its morph
     * targets and animation come after the mesh) */
    char *path;
    float *frames, *texcoords;
    dmc_timing timing; /* glTF: frame f is shown from (start_frame + f sampling) / fps */
    int finished; /* dmc_writer_finish was called: nothing more may be written */
    int compact;  /* glTF: dmc_writer_set_gltf_compression (quantised, meshopt) */
};

void dmc_writer_destroy(dmc_writer *w)
{
    uint32_t i;
    if (!w)
        return;
    for (i = 0; i < w->out_count; i++)
        dmc_out_discard(&w->outs[i]);
    free(w->outs);
    free(w->triangles);
    free(w->pattern);
    free(w->path);
    free(w->frames);
    free(w->texcoords);
    free(w);
}

dmc_status dmc_writer_create(const char *path, dmc_file_format format, uint32_t V, uint32_t F,
                             dmc_timing timing, const uint32_t *triangles, uint32_t T,
                             dmc_writer **out, dmc_error *err)
{
    dmc_writer *w;
    dmc_status st;
    if (!out)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_writer_create: out is NULL");
    *out = NULL;
    if (!path || V == 0 || F == 0 || (T && !triangles))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_writer_create: NULL path or zero counts");
    if (!isfinite(timing.fps) || !(timing.fps > 0) || !isfinite(timing.sampling) || !(timing.sampling > 0) ||
        !isfinite(timing.start_frame))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_writer_create: bad timing");
    if (format == DMC_FORMAT_UNKNOWN)
        format = strchr(path, '%') ? DMC_FORMAT_OBJ_SEQUENCE : dmc_guess_format(path);
    if (format == DMC_FORMAT_UNKNOWN)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "%s: cannot tell the output format (use .pc2, .mdd, .obj or a %%04d pattern)", path);
    if (format == DMC_FORMAT_OBJ_SEQUENCE && !dmc_pattern_is_valid(path))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "%s: an OBJ sequence pattern needs exactly one %%d conversion", path);
    w = calloc(1, sizeof *w);
    if (!w)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory");
    w->format = format;
    w->vertex_count = V;
    w->frame_count = F;
    w->triangle_count = T;
    if (T) {
        w->triangles = malloc((size_t)T * 3 * sizeof *w->triangles);
        if (!w->triangles) {
            dmc_writer_destroy(w);
            return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %u triangles", T);
        }
        memcpy(w->triangles, triangles, (size_t)T * 3 * sizeof *w->triangles);
    }
    if (format == DMC_FORMAT_OBJ_SEQUENCE) {
        w->pattern = dmc_strdup(path);
        w->outs = calloc(F, sizeof *w->outs);
        if (!w->pattern || !w->outs) {
            dmc_writer_destroy(w);
            return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory");
        }
        *out = w;
        return DMC_OK;
    }
    if (format == DMC_FORMAT_GLTF) {
        size_t n;
        w->timing = timing;
        w->path = dmc_strdup(path);
        if (!dmc_mul_size((size_t)V * F, 3 * sizeof(float), &n) || !w->path ||
            !(w->frames = malloc(n))) {
            dmc_writer_destroy(w);
            return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %u frames of %u vertices", F, V);
        }
        *out = w;
        return DMC_OK;
    }
    w->outs = calloc(1, sizeof *w->outs);
    if (!w->outs) {
        dmc_writer_destroy(w);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    st = dmc_out_open(&w->outs[0], path, err);
    if (st != DMC_OK) {
        dmc_writer_destroy(w);
        return st;
    }
    w->out_count = 1;
    if (format == DMC_FORMAT_PC2)
        dmc_pc2_write_header(&w->outs[0], V, F, timing);
    else if (format == DMC_FORMAT_MDD)
        dmc_mdd_write_header(&w->outs[0], V, F, timing);
    *out = w;
    return DMC_OK;
}

dmc_status dmc_writer_frame(dmc_writer *w, const float *pos, dmc_error *err)
{
    size_t n;
    if (!w || !pos)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_writer_frame: NULL argument");
    if (w->finished)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_writer_frame: the writer is finished");
    if (w->frames_written >= w->frame_count)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_writer_frame: all %u frames are written",
                        w->frame_count);
    n = (size_t)w->vertex_count * 3;
    switch (w->format) {
    case DMC_FORMAT_PC2:
        dmc_out_write_floats(&w->outs[0], pos, n, dmc_store_le32);
        break;
    case DMC_FORMAT_MDD:
        dmc_out_write_floats(&w->outs[0], pos, n, dmc_store_be32);
        break;
    case DMC_FORMAT_OBJ:
        if (w->frames_written == 0) /* an OBJ holds the first frame */
            dmc_obj_write_frame(&w->outs[0], w->vertex_count, pos, w->triangles, w->triangle_count);
        break;
    case DMC_FORMAT_OBJ_SEQUENCE: {
        dmc_out *o = &w->outs[w->frames_written];
        char *path = dmc_format_frame_path(w->pattern, (long)w->frames_written);
        dmc_status st;
        if (!path)
            return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory");
        st = dmc_out_open(o, path, err);
        free(path);
        if (st != DMC_OK)
            return st;
        w->out_count++;
        dmc_obj_write_frame(o, w->vertex_count, pos, w->triangles, w->triangle_count);
        /* closed now (kept under its temporary name) so that long
         * sequences do not hold a file handle per frame */
        st = dmc_out_close(o, err);
        if (st != DMC_OK)
            return st;
        break;
    }
    case DMC_FORMAT_GLTF:
        memcpy(w->frames + (size_t)w->frames_written * n, pos, n * sizeof *pos);
        break;
    case DMC_FORMAT_UNKNOWN:
        break;
    }
    w->frames_written++;
    return DMC_OK;
}

dmc_status dmc_writer_finish(dmc_writer *w, dmc_error *err)
{
    dmc_status st = DMC_OK;
    uint32_t i;
    if (!w || w->finished)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_writer_finish: %s",
                        w ? "called twice" : "NULL writer");
    w->finished = 1;
    if (w->frames_written != w->frame_count)
        st = dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "only %u of %u frames were written; nothing kept",
                      w->frames_written, w->frame_count);
    if (st == DMC_OK && w->format == DMC_FORMAT_GLTF) {
        size_t n = strlen(w->path);
        int text = n >= 5 && (!strcmp(w->path + n - 5, ".gltf") || !strcmp(w->path + n - 5, ".GLTF"));
        st = w->compact ? dmc_gltf_write_compact(w->path, w->vertex_count, w->frame_count, w->timing, w->frames,
                                                 w->triangles, w->triangle_count, w->texcoords, err)
                        : dmc_gltf_write_file_timed(w->path, !text, w->vertex_count, w->frame_count, w->timing,
                                                    w->frames, w->triangles, w->triangle_count, w->texcoords, err);
    }
    for (i = 0; i < w->out_count && st == DMC_OK; i++)
        st = dmc_out_close(&w->outs[i], err);
    for (i = 0; i < w->out_count && st == DMC_OK; i++)
        st = dmc_out_publish(&w->outs[i], err);
    /* on failure, what was not published is discarded now, not at destroy */
    for (i = 0; i < w->out_count && st != DMC_OK; i++)
        dmc_out_discard(&w->outs[i]);
    return st;
}

dmc_status dmc_writer_set_texcoords(dmc_writer *w, const float *uv, dmc_error *err)
{
    size_t n;
    if (!w || !uv || w->format != DMC_FORMAT_GLTF || w->frames_written || w->finished)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "dmc_writer_set_texcoords: only for glTF output, before the first frame");
    n = (size_t)w->vertex_count * 2;
    free(w->texcoords);
    w->texcoords = malloc(n * sizeof *uv);
    if (!w->texcoords)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for texture coordinates");
    memcpy(w->texcoords, uv, n * sizeof *uv);
    return DMC_OK;
}

dmc_status dmc_writer_set_gltf_compression(dmc_writer *w, int on, dmc_error *err)
{
    size_t n = w && w->path ? strlen(w->path) : 0;
    if (!w || w->format != DMC_FORMAT_GLTF || w->finished || n < 4 ||
        (strcmp(w->path + n - 4, ".glb") && strcmp(w->path + n - 4, ".GLB")))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "dmc_writer_set_gltf_compression: only for .glb output, before dmc_writer_finish");
    if (on && !w->triangle_count)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_writer_set_gltf_compression: needs triangles");
    w->compact = on != 0;
    return DMC_OK;
}

dmc_status dmc_write_animation(const char *path, dmc_file_format format, const dmc_animation *anim,
                               dmc_error *err)
{
    dmc_writer *w = NULL;
    dmc_status st;
    uint32_t f, frames;
    if (!path || !anim)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_write_animation: NULL argument");
    if (format == DMC_FORMAT_UNKNOWN)
        format = strchr(path, '%') ? DMC_FORMAT_OBJ_SEQUENCE : dmc_guess_format(path);
    /* an OBJ holds one frame */
    frames = format == DMC_FORMAT_OBJ ? 1 : anim->frame_count;
    st = dmc_writer_create(path, format, anim->vertex_count, frames, anim->timing, anim->triangles,
                           anim->triangle_count, &w, err);
    for (f = 0; f < frames && st == DMC_OK; f++)
        st = dmc_writer_frame(w, anim->positions + (size_t)f * anim->vertex_count * 3, err);
    if (st == DMC_OK)
        st = dmc_writer_finish(w, err);
    dmc_writer_destroy(w);
    return st;
}
