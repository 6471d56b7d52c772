/*
 * famc_chunk.c - FAMC mode's segments in a .dmc file (docs/FORMAT.md,
 * "FAMC"): each segment's frames, in the decoder's vertex order, coded by
 * the FAMC encoder (famc_fit.c) and written as one FAMC chunk, its first
 * frame and the FAMC stream (famc_code.c) with the triangles and
 * parallelograms the decoder has from CONN.
 */
#include "famc.h"
#include "famc_chunk.h"
#include "container.h"

#include <math.h>
#include <string.h>

double dmc_enc_famc_exponent(double q)
{
    return floor(256.0 * q + 0.5) / 256.0;
}

void dmc_enc_famc_params(const dmc_encoder_params *params, dmc_famc_params *out)
{
    dmc_famc_params_default(out);
    out->q_first = dmc_enc_famc_exponent(params->famc_first);
    out->q_translation = dmc_enc_famc_exponent(params->famc_translation);
    out->q_transform = dmc_enc_famc_exponent(params->famc_transform);
    out->q_weight = dmc_enc_famc_exponent(params->famc_weight);
    out->q_residual = dmc_enc_famc_exponent(params->famc_residual);
    out->threshold = params->famc_threshold;
}

/* Frames first .. first + frames - 1 of the animation in coder order. */
static float *coder_order_frames(const encoder_plan *p, uint32_t first, uint32_t frames)
{
    const dmc_animation *anim = p->e.anim;
    uint32_t V = anim->vertex_count, t, i;
    float *pos = dmc_alloc_array(&p->alloc, (size_t)frames * V * 3, sizeof *pos);
    if (!pos)
        return NULL;
    for (t = 0; t < frames; t++) {
        const float *src = anim->positions + (size_t)(first + t) * V * 3;
        float *dst = pos + (size_t)t * V * 3;
        for (i = 0; i < V; i++)
            memcpy(dst + 3 * (size_t)i, src + 3 * (size_t)p->new_to_old[i], 3 * sizeof *dst);
    }
    return pos;
}

/* The decoder's positions (coder order, `frames` frames) into the caller's
 * input-order frames. */
static void to_input_order(const encoder_plan *p, const float *coder, uint32_t first, uint32_t frames,
                           float *positions)
{
    uint32_t V = p->e.anim->vertex_count, t, i;
    for (t = 0; t < frames; t++) {
        const float *src = coder + (size_t)t * V * 3;
        float *dst = positions + (size_t)(first + t) * V * 3;
        for (i = 0; i < V; i++)
            memcpy(dst + 3 * (size_t)p->new_to_old[i], src + 3 * (size_t)i, 3 * sizeof *dst);
    }
}

dmc_status dmc_enc_famc_write_segment(const encoder_plan *p, const dmc_famc_params *fp, uint32_t index,
                                      dmc_buf *file, dmc_buf *chunk, dmc_encode_stats *s, float *positions,
                                      dmc_error *err)
{
    const dmc_animation *anim = p->e.anim;
    uint32_t V = anim->vertex_count, first, frames;
    dmc_famc_result *r = NULL;
    dmc_famc_mesh mesh;
    float *pos;
    size_t before = file->size;
    dmc_status st;

    dmc_enc_plan_segment(p, index, &first, &frames);
    pos = coder_order_frames(p, first, frames);
    if (!pos)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for segment %u's %u frames", index, frames);
    st = dmc_famc_encode(fp, V, frames, pos, p->tris, anim->triangle_count, &p->alloc.a, &r, err);
    dmc_free(&p->alloc, pos);
    if (st != DMC_OK)
        return st;
    mesh.vertex_count = V;
    mesh.triangles = p->tris;
    mesh.triangle_count = anim->triangle_count;
    mesh.predictors = p->predictors;
    chunk->size = 0;
    dmc_buf_u32(chunk, first);
    st = dmc_famc_result_encode_stream(r, &mesh, DMC_FAMC_FLAG_PARALLELOGRAM | DMC_FAMC_FLAG_NEIGHBOURS, chunk,
                                       NULL, err);
    if (st == DMC_OK && chunk->size > DMC_MAX_CHUNK_PAYLOAD)
        st = dmc_fail(err, DMC_ERROR_TOO_LARGE, "segment %u codes to more than 1 GiB: use shorter segments", index);
    if (st == DMC_OK) {
        dmc_write_chunk(file, DMC_TAG_FAMC, chunk->data, chunk->size);
        s->segment_bytes += file->size - before;
        if (index == 0)
            s->cluster_count = r->symbols.cluster_count;
        if (positions)
            to_input_order(p, r->positions, first, frames, positions);
    }
    dmc_famc_result_destroy(r);
    return st;
}

/* ---- the optimiser's invocation ---- */

struct dmc_famc_evaluator {
    dmc_alloc alloc;
    encoder_plan plan;
    dmc_encoder_params params;
    uint64_t prefix_bytes; /* signature, HEAD, CONN, PERM: the same in every run */
    dmc_buf file, chunk;
};

dmc_status dmc_famc_evaluator_create(const dmc_animation *anim, const dmc_encoder_params *params,
                                     const dmc_allocator *allocator, dmc_famc_evaluator **out, dmc_error *err)
{
    dmc_alloc alloc;
    dmc_famc_evaluator *ev;
    dmc_encode_stats s;
    dmc_status st;
    *out = NULL;
    dmc_alloc_init(&alloc, allocator);
    ev = dmc_alloc_zeroed(&alloc, 1, sizeof *ev);
    if (!ev)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the FAMC evaluator");
    ev->alloc = alloc;
    ev->params = *params;
    ev->params.vertex_map = NULL; /* the optimiser's rates exclude it (dmc_encoder_params) */
    st = dmc_enc_check_input(anim, &ev->params, err);
    if (st == DMC_OK)
        st = dmc_enc_plan_open(&ev->plan, anim, &ev->params, allocator, 0, err);
    if (st != DMC_OK) {
        dmc_free(&alloc, ev);
        return st;
    }
    dmc_buf_init(&ev->file, &ev->alloc);
    dmc_buf_init(&ev->chunk, &ev->alloc);
    memset(&s, 0, sizeof s);
    st = dmc_enc_plan_write_prefix(&ev->plan, ev->params.keep_order, NULL, &ev->file, &s, err);
    ev->prefix_bytes = ev->file.size;
    if (st == DMC_OK && ev->file.failed)
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the FAMC evaluator");
    if (st != DMC_OK) {
        dmc_famc_evaluator_destroy(ev);
        return st;
    }
    *out = ev;
    return DMC_OK;
}

dmc_status dmc_famc_evaluator_run(dmc_famc_evaluator *ev, const dmc_encoder_params *params, uint64_t *bytes,
                                  float *positions, dmc_error *err)
{
    dmc_famc_params fp;
    dmc_encode_stats s;
    uint32_t i;
    dmc_status st = dmc_enc_check_params(params, err);
    if (st != DMC_OK)
        return st;
    dmc_enc_famc_params(params, &fp);
    memset(&s, 0, sizeof s);
    *bytes = ev->prefix_bytes;
    for (i = 0; i < ev->plan.segment_count && st == DMC_OK; i++) {
        ev->file.size = 0; /* only the byte count matters here */
        st = dmc_enc_famc_write_segment(&ev->plan, &fp, i, &ev->file, &ev->chunk, &s, positions, err);
    }
    if (st == DMC_OK && (ev->file.failed || ev->chunk.failed))
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for a FAMC segment");
    *bytes += s.segment_bytes;
    return st;
}

void dmc_famc_evaluator_destroy(dmc_famc_evaluator *ev)
{
    dmc_alloc alloc;
    if (!ev)
        return;
    alloc = ev->alloc;
    dmc_buf_free(&ev->file);
    dmc_buf_free(&ev->chunk);
    dmc_enc_plan_close(&ev->plan);
    dmc_free(&alloc, ev);
}
