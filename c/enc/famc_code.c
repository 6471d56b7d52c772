/*
 * famc_code.c - FAMC mode's stream encoder (famc.h): the header, then the
 * decoder's own walk (c/dec/famc_stream.c) in the encoding direction, so
 * that both sides use one binarisation and one set of contexts, then the
 * padding Limits rule 1 asks for.
 */
#include "famc.h"

/* Do the step code's steps equal s's, bit for bit? */
static int steps_match(const dmc_famc_step_code *code, const dmc_famc_symbols *s)
{
    dmc_famc_symbols t = *s;
    dmc_famc_step_code_apply(code, &t);
    return !memcmp(&t.step_first, &s->step_first, sizeof(double)) &&
           !memcmp(&t.step_translation, &s->step_translation, sizeof(double)) &&
           !memcmp(&t.step_linear, &s->step_linear, sizeof(double)) &&
           !memcmp(&t.step_offset, &s->step_offset, sizeof(double)) &&
           !memcmp(&t.step_weight, &s->step_weight, sizeof(double)) &&
           !memcmp(&t.step_residual, &s->step_residual, sizeof(double));
}

static uint32_t usable_flags(const dmc_famc_mesh *mesh, uint32_t flags)
{
    if (!mesh || !mesh->predictors)
        flags &= ~DMC_FAMC_FLAG_PARALLELOGRAM;
    if (!mesh || !mesh->triangles || !mesh->triangle_count)
        flags &= ~DMC_FAMC_FLAG_NEIGHBOURS;
    return flags & (DMC_FAMC_FLAG_PARALLELOGRAM | DMC_FAMC_FLAG_NEIGHBOURS);
}

/* Zero bytes until the coded bytes pay for the values claimed and the
 * inverse DCTs (dmc_famc_min_coded_bytes). */
static size_t padding(const dmc_famc_header *h, size_t coded)
{
    uint64_t need = dmc_famc_min_coded_bytes(h);
    return need > coded ? (size_t)(need - coded) : 0;
}

dmc_status dmc_famc_stream_encode(const dmc_famc_symbols *s, const dmc_famc_step_code *steps,
                                  const dmc_famc_mesh *mesh, uint32_t flags, dmc_buf *out,
                                  dmc_famc_stream_stats *stats, dmc_error *err)
{
    dmc_famc_header h;
    dmc_rc_encoder rc;
    dmc_famc_coder c;
    dmc_famc_symbols view;
    size_t start, part_end[DMC_FAMC_PARTS], pad, i, prev;
    uint8_t head[DMC_FAMC_HEADER_BYTES];
    dmc_status st;
    if (!s || !steps || !out)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "famc: NULL symbols, steps or output");
    st = dmc_famc_check(s, err);
    if (st != DMC_OK)
        return st;
    if (!steps_match(steps, s))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "famc: the step code does not give the symbols' steps");
    flags = usable_flags(mesh, flags);
    memset(&h, 0, sizeof h);
    h.flags = flags;
    h.vertex_count = s->vertex_count;
    h.frame_count = s->frame_count;
    h.cluster_count = s->cluster_count;
    h.entry_count = s->weight_offsets[s->vertex_count];
    h.steps = *steps;
    start = out->size;
    dmc_famc_header_write(&h, head);
    dmc_buf_put(out, head, sizeof head);
    dmc_rc_encoder_init(&rc, out);
    c.enc = &rc;
    c.dec = NULL;
    view = *s;
    st = dmc_famc_walk(&c, out->alloc, &h, mesh, &view, part_end, err);
    if (st == DMC_OK) {
        dmc_rc_encoder_finish(&rc);
        pad = padding(&h, out->size - start - DMC_FAMC_HEADER_BYTES);
        for (i = 0; i < pad; i++)
            dmc_buf_byte(out, 0);
        if (out->failed)
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "famc: out of memory for the stream");
    }
    if (st != DMC_OK) {
        out->size = out->size < start ? out->size : start;
        return st;
    }
    if (stats) {
        stats->header_bytes = DMC_FAMC_HEADER_BYTES;
        stats->padding_bytes = pad;
        stats->total_bytes = out->size - start;
        stats->coded_bytes = stats->total_bytes - DMC_FAMC_HEADER_BYTES - pad;
        prev = start + DMC_FAMC_HEADER_BYTES;
        for (i = 0; i < DMC_FAMC_PARTS; i++) {
            size_t end = i + 1 == DMC_FAMC_PARTS ? start + DMC_FAMC_HEADER_BYTES + stats->coded_bytes : part_end[i];
            stats->part_bytes[i] = end > prev ? end - prev : 0;
            prev = end > prev ? end : prev;
        }
    }
    return DMC_OK;
}

dmc_status dmc_famc_result_encode_stream(const dmc_famc_result *r, const dmc_famc_mesh *mesh, uint32_t flags,
                                         dmc_buf *out, dmc_famc_stream_stats *stats, dmc_error *err)
{
    if (!r)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "famc: NULL result");
    if (!r->step_code_ok)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "famc: the stream needs step exponents in whole 256ths (|256 q| < 32768)");
    return dmc_famc_stream_encode(&r->symbols, &r->step_code, mesh, flags, out, stats, err);
}
