/*
 * encoder.c - the .dmc encoder: connectivity, then per segment the PCA of
 * the trajectories, the quantised basis, and the Laplacian-coded features
 * (paper section 4; docs/FORMAT.md).
 */
#include "basis.h"
#include "connectivity.h"
#include "container.h"
#include "feature_coding.h"
#include "laplacian.h"
#include "pca.h"

#include <math.h>

#define DEFAULT_SEGMENT_FRAMES 400

void dmc_encoder_params_default(dmc_encoder_params *p)
{
    if (!p)
        return;
    p->basis_count = 48;
    p->qr = 4.0;
    p->qb = 12.0;
    p->anchor_count = 0;
    p->segment_frames = 0;
    p->seed = 1;
    p->keep_order = 0;
}

void dmc_buffer_free(const dmc_allocator *allocator, void *buffer)
{
    dmc_alloc alloc;
    dmc_alloc_init(&alloc, allocator);
    dmc_free(&alloc, buffer);
}

dmc_status dmc_vertex_order(const dmc_animation *anim, const dmc_allocator *allocator,
                            uint32_t *new_to_old, dmc_error *err)
{
    dmc_alloc alloc;
    dmc_buf scratch;
    dmc_status st;
    if (!anim || !new_to_old)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_vertex_order: NULL argument");
    dmc_alloc_init(&alloc, allocator);
    dmc_buf_init(&scratch, &alloc);
    st = dmc_connectivity_encode(&alloc, anim->vertex_count, anim->triangles, anim->triangle_count,
                                 &scratch, new_to_old, err);
    dmc_buf_free(&scratch);
    return st;
}

static dmc_status check_params(const dmc_encoder_params *p, dmc_error *err)
{
    if (!isfinite(p->qr) || p->qr < -30.0 || p->qr > 30.0)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "feature quantisation k = %g: must be within -30..30", p->qr);
    if (!isfinite(p->qb) || p->qb < 2.0 || p->qb > 28.0)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "basis quantisation QB = %g: must be within 2..28", p->qb);
    if (p->basis_count > 65535)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "%u basis vectors: at most 65535", p->basis_count);
    return DMC_OK;
}

/* Average length of the mesh's distinct edges over all frames (the l of the
 * quantisation step), in input vertex numbering. */
static double average_edge_length(const dmc_animation *anim, const dmc_laplacian *lap,
                                  const uint32_t *new_to_old)
{
    uint32_t V = anim->vertex_count, F = anim->frame_count, f, i, j;
    double sum = 0.0;
    uint64_t count = 0;
    for (f = 0; f < F; f++) {
        const float *p = anim->positions + (size_t)f * V * 3;
        for (i = 0; i < V; i++)
            for (j = lap->offsets[i]; j < lap->offsets[i + 1]; j++) {
                uint32_t n = lap->neighbours[j];
                const float *a, *b;
                double dx, dy, dz;
                if (n < i)
                    continue;
                a = p + 3 * (size_t)new_to_old[i];
                b = p + 3 * (size_t)new_to_old[n];
                dx = (double)a[0] - b[0];
                dy = (double)a[1] - b[1];
                dz = (double)a[2] - b[2];
                sum += sqrt(dx * dx + dy * dy + dz * dz);
                count++;
            }
    }
    return count ? sum / (double)count : 0.0;
}

/* A length scale for meshes whose edges all have length 0. */
static double bounding_diagonal(const dmc_animation *anim)
{
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}, s = 0;
    size_t i, n = (size_t)anim->vertex_count * anim->frame_count * 3;
    for (i = 0; i < n; i++) {
        if (anim->positions[i] < lo[i % 3]) lo[i % 3] = anim->positions[i];
        if (anim->positions[i] > hi[i % 3]) hi[i % 3] = anim->positions[i];
    }
    for (i = 0; i < 3; i++)
        s += (hi[i] - lo[i]) * (hi[i] - lo[i]);
    return sqrt(s);
}

static void encode_permutation(const uint32_t *new_to_old, uint32_t V, dmc_buf *payload)
{
    dmc_rc_encoder rc;
    dmc_int_model m;
    int64_t prev = -1;
    uint32_t i;
    dmc_int_model_init(&m);
    dmc_rc_encoder_init(&rc, payload);
    for (i = 0; i < V; i++) {
        int64_t d = (int64_t)new_to_old[i] - prev;
        dmc_rc_encode_int(&rc, &m, (int32_t)d);
        prev = new_to_old[i];
    }
    dmc_rc_encoder_finish(&rc);
}

typedef struct encoder_state {
    const dmc_alloc *alloc;
    const dmc_animation *anim;
    const dmc_encoder_params *params;
    const uint32_t *new_to_old;
    const dmc_laplacian *lap;
    double edge_length;
} encoder_state;

static dmc_status encode_segment(const encoder_state *e, uint32_t first, uint32_t frames,
                                 dmc_buf *payload, uint32_t *basis_used, uint64_t *mean_basis_bytes,
                                 dmc_error *err)
{
    const dmc_alloc *alloc = e->alloc;
    uint32_t V = e->anim->vertex_count, N = e->lap->anchor_count, B, i;
    double feature_step = e->edge_length / pow(2.0, e->params->qr);
    double mean_step = feature_step / 8.0, basis_step = pow(2.0, -e->params->qb);
    dmc_pca pca;
    double *centred = NULL, *basis_q = NULL, *mean_q = NULL, *features = NULL, *lapc = NULL;
    int32_t *q = NULL;
    dmc_rc_encoder rc;
    dmc_status st;
    size_t start;

    st = dmc_pca_compute(alloc, e->anim->positions, V, first, frames, e->new_to_old,
                         e->params->basis_count, &pca, &centred, err);
    if (st != DMC_OK)
        return st;
    B = pca.basis_count;
    *basis_used = B;
    basis_q = dmc_alloc_array(alloc, (size_t)3 * frames * B + 1, sizeof *basis_q);
    mean_q = dmc_alloc_array(alloc, (size_t)3 * frames, sizeof *mean_q);
    features = dmc_alloc_array(alloc, (size_t)V * B + 1, sizeof *features);
    lapc = dmc_alloc_array(alloc, ((size_t)V + N) * B + 1, sizeof *lapc);
    q = dmc_alloc_array(alloc, ((size_t)V + N) * B + 1, sizeof *q);
    if (!basis_q || !mean_q || !features || !lapc || !q) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for segment of %u frames", frames);
        goto done;
    }
    /* fixed part */
    dmc_buf_u32(payload, first);
    dmc_buf_u32(payload, frames);
    dmc_buf_u32(payload, B);
    dmc_buf_u32(payload, 0);
    dmc_buf_f64(payload, mean_step);
    dmc_buf_f64(payload, basis_step);
    dmc_buf_f64(payload, feature_step);
    start = payload->size;
    dmc_rc_encoder_init(&rc, payload);
    dmc_mean_encode(alloc, &rc, pca.mean, frames, mean_step, mean_q);
    dmc_basis_encode(alloc, &rc, pca.basis, frames, B, basis_step, basis_q);
    *mean_basis_bytes += payload->size - start;
    if (B > 0) {
        /* features against the dequantised basis, so its error is not paid twice */
        st = dmc_pca_project(alloc, centred, V, frames, basis_q, B, features, err);
        if (st != DMC_OK)
            goto done;
        dmc_laplacian_apply(e->lap, features, B, lapc);
        for (i = 0; i < (V + N) * (size_t)B; i++)
            q[i] = dmc_quantise(lapc[i], feature_step);
    }
    dmc_features_encode(alloc, &rc, q, V, N, B);
    dmc_rc_encoder_finish(&rc);
    if (payload->failed)
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the output");
done:
    dmc_pca_free(alloc, &pca);
    dmc_free(alloc, centred);
    dmc_free(alloc, basis_q);
    dmc_free(alloc, mean_q);
    dmc_free(alloc, features);
    dmc_free(alloc, lapc);
    dmc_free(alloc, q);
    return st;
}

dmc_status dmc_encode(const dmc_animation *anim, const dmc_encoder_params *params,
                      const dmc_allocator *allocator, uint8_t **out, size_t *out_size,
                      dmc_encode_stats *stats, dmc_error *err)
{
    dmc_alloc alloc;
    dmc_encoder_params defaults;
    dmc_encode_stats s;
    dmc_buf file, chunk;
    dmc_header h;
    dmc_laplacian lap;
    encoder_state e = {0};
    uint32_t *new_to_old = NULL, *old_to_new = NULL, *tris = NULL;
    uint32_t V, T, F, segs = 0, seg_len, i, first, anchors;
    uint8_t head[DMC_HEAD_SIZE];
    dmc_status st;

    if (!out || !out_size)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_encode: out is NULL");
    *out = NULL;
    *out_size = 0;
    if (!anim)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_encode: animation is NULL");
    if (!params) {
        dmc_encoder_params_default(&defaults);
        params = &defaults;
    }
    st = check_params(params, err);
    if (st != DMC_OK)
        return st;
    V = anim->vertex_count;
    T = anim->triangle_count;
    F = anim->frame_count;
    if (T == 0)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "the animation has no triangles (a point cache needs --mesh)");
    st = dmc_animation_check_finite(anim, err);
    if (st != DMC_OK)
        return st;

    dmc_alloc_init(&alloc, allocator);
    memset(&s, 0, sizeof s);
    memset(&lap, 0, sizeof lap);
    dmc_buf_init(&file, &alloc);
    dmc_buf_init(&chunk, &alloc);
    new_to_old = dmc_alloc_array(&alloc, V, sizeof *new_to_old);
    old_to_new = dmc_alloc_array(&alloc, V, sizeof *old_to_new);
    tris = dmc_alloc_array(&alloc, (size_t)T * 3, sizeof *tris);
    if (!new_to_old || !old_to_new || !tris) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %u vertices", V);
        goto done;
    }

    /* connectivity first: it fixes the decoder's vertex order */
    st = dmc_connectivity_encode(&alloc, V, anim->triangles, T, &chunk, new_to_old, err);
    if (st != DMC_OK)
        goto done;
    for (i = 0; i < V; i++)
        old_to_new[new_to_old[i]] = i;
    for (i = 0; i < 3 * T; i++)
        tris[i] = old_to_new[anim->triangles[i]];
    anchors = params->anchor_count ? params->anchor_count : (V + 50) / 100;
    if (anchors > V)
        anchors = V;
    st = dmc_laplacian_build(&alloc, V, tris, T, anchors, params->seed, &lap, err);
    if (st != DMC_OK)
        goto done;

    e.alloc = &alloc;
    e.anim = anim;
    e.params = params;
    e.new_to_old = new_to_old;
    e.lap = &lap;
    e.edge_length = average_edge_length(anim, &lap, new_to_old);
    if (!(e.edge_length > 0.0))
        e.edge_length = bounding_diagonal(anim);
    if (!(e.edge_length > 0.0))
        e.edge_length = 1.0;

    seg_len = params->segment_frames ? params->segment_frames : DEFAULT_SEGMENT_FRAMES;
    if (seg_len > F)
        seg_len = F;
    segs = (F + seg_len - 1) / seg_len;

    memset(&h, 0, sizeof h);
    h.vertex_count = V;
    h.triangle_count = T;
    h.frame_count = F;
    h.segment_count = segs;
    h.segment_frames = seg_len;
    h.anchor_count = lap.anchor_count;
    h.flags = params->keep_order ? DMC_FLAG_PERMUTATION : 0;
    h.mode = 0;
    h.anchor_seed = params->seed;
    h.fps = anim->timing.fps;
    h.start_frame = anim->timing.start_frame;
    h.sampling = anim->timing.sampling;
    h.average_edge_length = e.edge_length;
    dmc_header_serialise(&h, head);
    dmc_write_signature(&file);
    dmc_write_chunk(&file, DMC_TAG_HEAD, head, sizeof head);
    s.header_bytes = file.size;
    dmc_write_chunk(&file, DMC_TAG_CONN, chunk.data, chunk.size);
    s.connectivity_bytes = file.size - s.header_bytes;
    if (params->keep_order) {
        size_t before = file.size;
        chunk.size = 0;
        encode_permutation(new_to_old, V, &chunk);
        dmc_write_chunk(&file, DMC_TAG_PERM, chunk.data, chunk.size);
        s.permutation_bytes = file.size - before;
    }
    /* segments of equal length (within one frame) */
    for (i = 0, first = 0; i < segs && st == DMC_OK; i++) {
        uint32_t frames = (uint32_t)((uint64_t)F * (i + 1) / segs) - first, used = 0;
        size_t before = file.size;
        chunk.size = 0;
        st = encode_segment(&e, first, frames, &chunk, &used, &s.mean_basis_bytes, err);
        if (st != DMC_OK)
            break;
        if (chunk.size > DMC_MAX_CHUNK_PAYLOAD) {
            st = dmc_fail(err, DMC_ERROR_TOO_LARGE, "segment %u codes to more than 1 GiB: use shorter segments", i);
            break;
        }
        dmc_write_chunk(&file, DMC_TAG_SEGM, chunk.data, chunk.size);
        s.segment_bytes += file.size - before;
        if (i == 0)
            s.basis_count = used;
        first += frames;
    }
    if (st == DMC_OK && (file.failed || chunk.failed))
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the output");
done:
    dmc_free(&alloc, new_to_old);
    dmc_free(&alloc, old_to_new);
    dmc_free(&alloc, tris);
    dmc_buf_free(&chunk);
    if (st != DMC_OK) {
        dmc_laplacian_free(&alloc, &lap);
        dmc_buf_free(&file);
        return st;
    }
    s.total_bytes = file.size;
    s.segment_count = segs;
    s.anchor_count = lap.anchor_count;
    s.average_edge_length = e.edge_length;
    dmc_laplacian_free(&alloc, &lap);
    if (stats)
        *stats = s;
    *out = file.data;
    *out_size = file.size;
    return DMC_OK;
}
