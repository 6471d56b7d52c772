/*
 * encoder.c - the .dmc encoder: connectivity, then per segment the PCA of
 * the trajectories, the quantised basis, and the Laplacian-coded features
 * (paper section 4; docs/FORMAT.md).
 */
#include "basis.h"
#include "connectivity.h"
#include "permutation.h"
#include "container.h"
#include "feature_coding.h"
#include "laplacian.h"
#include "pca.h"
#include "solver.h"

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
    p->anchor_trials = 4;
    p->mode = DMC_MODE_LAPLACIAN;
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
                                 &scratch, new_to_old, NULL, err);
    dmc_buf_free(&scratch);
    return st;
}

static dmc_status check_params(const dmc_encoder_params *p, dmc_error *err)
{
    if (!isfinite(p->qr) || p->qr < -30.0 || p->qr > 30.0)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "feature quantisation k = %g: must be within -30..30", p->qr);
    if (!isfinite(p->qb) || p->qb < 2.0 || p->qb > 28.0)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "basis quantisation QB = %g: must be within 2..28", p->qb);
    if (p->mode != DMC_MODE_LAPLACIAN && p->mode != DMC_MODE_CODDYC)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "coding mode %d: must be 0 (Laplacian) or 1 (Coddyc)", (int)p->mode);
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

typedef struct encoder_state {
    const dmc_alloc *alloc;
    const dmc_animation *anim;
    const dmc_encoder_params *params;
    const uint32_t *new_to_old;
    const dmc_laplacian *lap;
    double edge_length;
    const uint32_t *predictors; /* Coddyc: the traversal's parallelograms */
} encoder_state;

/* One segment's PCA and the features in its dequantised basis: everything
 * that does not depend on the anchors. */
typedef struct segment_work {
    uint32_t first, frames, basis_count;
    double feature_step, mean_step, basis_step;
    dmc_pca pca;
    double *centred;   /* V x 3F column-major */
    double *features;  /* V x B row-major, against the dequantised basis */
} segment_work;

static void segment_free(const dmc_alloc *alloc, segment_work *w)
{
    dmc_pca_free(alloc, &w->pca);
    dmc_free(alloc, w->centred);
    dmc_free(alloc, w->features);
    memset(w, 0, sizeof *w);
}

static dmc_status segment_prepare(const encoder_state *e, uint32_t first, uint32_t frames,
                                  segment_work *w, dmc_error *err)
{
    const dmc_alloc *alloc = e->alloc;
    uint32_t V = e->anim->vertex_count, B;
    double *basis_q = NULL, *mean_q = NULL;
    dmc_buf scratch;
    dmc_rc_encoder rc;
    dmc_status st;

    memset(w, 0, sizeof *w);
    w->first = first;
    w->frames = frames;
    w->feature_step = e->edge_length / pow(2.0, e->params->qr);
    /* The mean moves every vertex of a frame together, which STED's spatial
     * part does not see; it is cheap (3F values), so it gets a finer step. */
    w->mean_step = w->feature_step / 8.0;
    w->basis_step = pow(2.0, -e->params->qb);
    st = dmc_pca_compute(alloc, e->anim->positions, V, first, frames, e->new_to_old,
                         e->params->basis_count, &w->pca, &w->centred, err);
    if (st != DMC_OK)
        return st;
    B = w->basis_count = w->pca.basis_count;
    basis_q = dmc_alloc_array(alloc, (size_t)3 * frames * B + 1, sizeof *basis_q);
    mean_q = dmc_alloc_array(alloc, (size_t)3 * frames, sizeof *mean_q);
    w->features = dmc_alloc_array(alloc, (size_t)V * B + 1, sizeof *w->features);
    if (!basis_q || !mean_q || !w->features) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for a segment of %u frames", frames);
        goto done;
    }
    /* the dequantised basis, exactly as segment_write will code it */
    dmc_buf_init(&scratch, alloc);
    dmc_rc_encoder_init(&rc, &scratch);
    dmc_basis_encode(alloc, &rc, w->pca.basis, frames, B, w->basis_step, basis_q);
    if (scratch.failed) {
        dmc_buf_free(&scratch);
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the basis");
        goto done;
    }
    dmc_buf_free(&scratch);
    if (B > 0)
        /* features against the dequantised basis, so its error is not paid twice */
        st = dmc_pca_project(alloc, w->centred, V, frames, basis_q, B, w->features, err);
done:
    dmc_free(alloc, basis_q);
    dmc_free(alloc, mean_q);
    if (st != DMC_OK)
        segment_free(alloc, w);
    return st;
}

/* Coddyc: each vertex's features predicted by the parallelogram rule from
 * already decoded ones (paper eq. 7), the residual quantised and the
 * decoder's value used for later predictions (closed loop). Tree roots and
 * unused vertices are predicted by the vertex before them. */
static dmc_status coddyc_quantise(const encoder_state *e, const segment_work *w, int32_t **q_out,
                                  dmc_error *err)
{
    uint32_t V = e->anim->vertex_count, B = w->basis_count, v, j;
    double *rec = dmc_alloc_array(e->alloc, (size_t)V * B + 1, sizeof *rec);
    int32_t *q = dmc_alloc_array(e->alloc, (size_t)V * B + 1, sizeof *q);
    if (!rec || !q) {
        dmc_free(e->alloc, rec);
        dmc_free(e->alloc, q);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the Coddyc residuals");
    }
    for (v = 0; v < V; v++) {
        const uint32_t *p = e->predictors + 3 * (size_t)v;
        for (j = 0; j < B; j++) {
            double pred = dmc_parallelogram_prediction(rec, p, v, j, B);
            int32_t k = dmc_quantise(w->features[(size_t)v * B + j] - pred, w->feature_step);
            q[(size_t)v * B + j] = k;
            rec[(size_t)v * B + j] = pred + k * w->feature_step;
        }
    }
    dmc_free(e->alloc, rec);
    *q_out = q;
    return DMC_OK;
}

/* The quantised Laplacian coordinates of the features: (V + N) x B. */
static dmc_status segment_quantise(const encoder_state *e, const dmc_laplacian *lap,
                                   const segment_work *w, int32_t **q_out, dmc_error *err)
{
    uint32_t V = e->anim->vertex_count, N = lap->anchor_count, B = w->basis_count;
    size_t i, n = ((size_t)V + N) * B;
    double *y = dmc_alloc_array(e->alloc, n + 1, sizeof *y);
    int32_t *q = dmc_alloc_array(e->alloc, n + 1, sizeof *q);
    if (!y || !q) {
        dmc_free(e->alloc, y);
        dmc_free(e->alloc, q);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the Laplacian coordinates");
    }
    if (B > 0)
        dmc_laplacian_apply(lap, w->features, B, y);
    for (i = 0; i < n; i++)
        q[i] = dmc_quantise(y[i], w->feature_step);
    dmc_free(e->alloc, y);
    *q_out = q;
    return DMC_OK;
}

static dmc_status segment_write(const encoder_state *e, const segment_work *w, dmc_buf *payload,
                                uint64_t *mean_basis_bytes, dmc_error *err)
{
    const dmc_alloc *alloc = e->alloc;
    uint32_t V = e->anim->vertex_count, N = e->lap ? e->lap->anchor_count : 0, B = w->basis_count;
    double *basis_q = dmc_alloc_array(alloc, (size_t)3 * w->frames * B + 1, sizeof *basis_q);
    double *mean_q = dmc_alloc_array(alloc, (size_t)3 * w->frames, sizeof *mean_q);
    int32_t *q = NULL;
    dmc_rc_encoder rc;
    dmc_status st;
    size_t start;

    if (!basis_q || !mean_q) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for a segment");
        goto done;
    }
    st = e->predictors ? coddyc_quantise(e, w, &q, err) : segment_quantise(e, e->lap, w, &q, err);
    if (st != DMC_OK)
        goto done;
    if (e->predictors)
        N = 0; /* no anchor rows */
    dmc_buf_u32(payload, w->first);
    dmc_buf_u32(payload, w->frames);
    dmc_buf_u32(payload, B);
    dmc_buf_u32(payload, 0);
    dmc_buf_f64(payload, w->mean_step);
    dmc_buf_f64(payload, w->basis_step);
    dmc_buf_f64(payload, w->feature_step);
    start = payload->size;
    dmc_rc_encoder_init(&rc, payload);
    dmc_mean_encode(alloc, &rc, w->pca.mean, w->frames, w->mean_step, mean_q);
    dmc_basis_encode(alloc, &rc, w->pca.basis, w->frames, B, w->basis_step, basis_q);
    *mean_basis_bytes += payload->size - start;
    dmc_features_encode(alloc, &rc, q, V, N, B);
    dmc_rc_encoder_finish(&rc);
    if (payload->failed)
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the output");
done:
    dmc_free(alloc, basis_q);
    dmc_free(alloc, mean_q);
    dmc_free(alloc, q);
    return st;
}

/* Squared error of the features as the decoder would rebuild them with this
 * anchor placement (CHOLMOD solve; the decoder's own solver agrees to
 * rounding). Lower is better; it is what the position error follows, since
 * the basis is nearly orthonormal. */
static dmc_status placement_error(const encoder_state *e, const dmc_laplacian *lap,
                                  const segment_work *w, double *error, dmc_error *err)
{
    uint32_t V = e->anim->vertex_count, N = lap->anchor_count, B = w->basis_count;
    size_t i, n = ((size_t)V + N) * B;
    int32_t *q = NULL;
    double *y = NULL, *x = NULL, sum = 0.0;
    dmc_solver *solver = NULL;
    dmc_status st = segment_quantise(e, lap, w, &q, err);
    if (st != DMC_OK)
        return st;
    y = dmc_alloc_array(e->alloc, n + 1, sizeof *y);
    x = dmc_alloc_array(e->alloc, (size_t)V * B + 1, sizeof *x);
    if (!y || !x) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for anchor placement");
        goto done;
    }
    for (i = 0; i < n; i++)
        y[i] = q[i] * w->feature_step;
    st = dmc_solver_create(e->alloc, lap, &solver, err);
    if (st == DMC_OK)
        st = dmc_solver_reconstruct(solver, y, B, x, err);
    if (st == DMC_OK)
        for (i = 0; i < (size_t)V * B; i++) {
            double d = x[i] - w->features[i];
            sum += d * d;
        }
    *error = sum;
done:
    dmc_solver_destroy(solver);
    dmc_free(e->alloc, q);
    dmc_free(e->alloc, y);
    dmc_free(e->alloc, x);
    return st;
}

/* Tries anchor_trials seeds (seed, seed + 1, ...) on the first segment and
 * keeps the placement whose reconstruction is closest; the seed is all the
 * file needs to reproduce it. */
static dmc_status choose_anchors(encoder_state *e, const uint32_t *tris, uint32_t T, uint32_t anchors,
                                 const segment_work *w, dmc_laplacian *lap, uint64_t *seed_out,
                                 dmc_error *err)
{
    uint32_t trials = e->params->anchor_trials ? e->params->anchor_trials : 1, t;
    uint64_t best_seed = e->params->seed;
    double best = HUGE_VAL;
    dmc_status st;
    if (w->basis_count == 0)
        trials = 1;
    for (t = 0; t < trials && trials > 1; t++) {
        dmc_laplacian trial;
        double error = 0.0;
        st = dmc_laplacian_build(e->alloc, e->anim->vertex_count, tris, T, anchors, e->params->seed + t,
                                 &trial, err);
        if (st == DMC_OK)
            st = placement_error(e, &trial, w, &error, err);
        dmc_laplacian_free(e->alloc, &trial);
        if (st != DMC_OK)
            return st;
        if (error < best) {
            best = error;
            best_seed = e->params->seed + t;
        }
    }
    *seed_out = best_seed;
    return dmc_laplacian_build(e->alloc, e->anim->vertex_count, tris, T, anchors, best_seed, lap, err);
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
    segment_work work;
    uint64_t seed = 0;
    uint32_t *new_to_old = NULL, *old_to_new = NULL, *tris = NULL, *predictors = NULL;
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
    memset(&work, 0, sizeof work);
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
    if (params->mode == DMC_MODE_CODDYC) {
        predictors = dmc_alloc_array(&alloc, (size_t)V * 3, sizeof *predictors);
        if (!predictors) {
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %u vertices", V);
            goto done;
        }
    }
    st = dmc_connectivity_encode(&alloc, V, anim->triangles, T, &chunk, new_to_old, predictors, err);
    if (st != DMC_OK)
        goto done;
    for (i = 0; i < V; i++)
        old_to_new[new_to_old[i]] = i;
    for (i = 0; i < 3 * T; i++)
        tris[i] = old_to_new[anim->triangles[i]];
    anchors = params->anchor_count ? params->anchor_count : (V + 50) / 100;
    if (anchors > V)
        anchors = V;
    /* the neighbours (not the anchors) give the edge length */
    st = dmc_laplacian_build(&alloc, V, tris, T, anchors, params->seed, &lap, err);
    if (st != DMC_OK)
        goto done;
    e.alloc = &alloc;
    e.anim = anim;
    e.params = params;
    e.new_to_old = new_to_old;
    e.edge_length = average_edge_length(anim, &lap, new_to_old);
    if (!(e.edge_length > 0.0))
        e.edge_length = bounding_diagonal(anim);
    if (!(e.edge_length > 0.0))
        e.edge_length = 1.0;
    dmc_laplacian_free(&alloc, &lap);

    seg_len = params->segment_frames ? params->segment_frames : DEFAULT_SEGMENT_FRAMES;
    if (seg_len > F)
        seg_len = F;
    segs = (F + seg_len - 1) / seg_len;
    seg_len = (F + segs - 1) / segs; /* equal lengths within one frame */

    st = segment_prepare(&e, 0, (uint32_t)((uint64_t)F / segs), &work, err);
    if (st != DMC_OK)
        goto done;
    if (params->mode == DMC_MODE_CODDYC) {
        e.predictors = predictors; /* no Laplacian, no anchors, no solve */
        seed = 0;
    } else {
    st = choose_anchors(&e, tris, T, anchors, &work, &lap, &seed, err);
    if (st != DMC_OK)
        goto done;
    e.lap = &lap;
    {
        /* refuse what the decoder would refuse: the same limits, checked
         * with the decoder's own symbolic factorisation */
        struct dmc_cholesky *none = NULL;
        st = dmc_laplacian_factor(&alloc, &lap, 1, &none, err);
        if (st != DMC_OK)
            goto done;
    }
    }

    memset(&h, 0, sizeof h);
    h.vertex_count = V;
    h.triangle_count = T;
    h.frame_count = F;
    h.segment_count = segs;
    h.segment_frames = seg_len;
    h.anchor_count = params->mode == DMC_MODE_CODDYC ? 1 : lap.anchor_count;
    h.flags = params->keep_order ? DMC_FLAG_PERMUTATION : 0;
    h.mode = (uint32_t)params->mode;
    h.anchor_seed = seed;
    h.fps = anim->timing.fps;
    h.start_frame = anim->timing.start_frame;
    h.sampling = anim->timing.sampling;
    h.average_edge_length = e.edge_length;
    dmc_header_serialise(&h, head);
    dmc_write_signature(&file);
    dmc_write_chunk(&file, DMC_TAG_HEAD, head, sizeof head);
    s.header_bytes = file.size;
    {
        /* Vertices that no triangle uses cost the range coder nothing, so
         * the chunk is padded (the decoder ignores bytes after the coded
         * stream) until its length pays for them: a decoder checks that
         * before it allocates anything per vertex (FORMAT.md, "Limits"). */
        uint32_t used = 0;
        uint64_t need;
        for (i = 0; i < 3 * T; i++)
            if (tris[i] + 1 > used)
                used = tris[i] + 1;
        need = ((uint64_t)(V - used) + 2047) / 2048;
        while ((uint64_t)chunk.size + 16 < need)
            dmc_buf_byte(&chunk, 0);
    }
    dmc_write_chunk(&file, DMC_TAG_CONN, chunk.data, chunk.size);
    s.connectivity_bytes = file.size - s.header_bytes;
    if (params->keep_order) {
        size_t before = file.size;
        chunk.size = 0;
        st = dmc_permutation_encode(&alloc, new_to_old, V, &chunk, err);
        if (st == DMC_OK)
            dmc_write_chunk(&file, DMC_TAG_PERM, chunk.data, chunk.size);
        s.permutation_bytes = file.size - before;
    }
    /* segments of equal length (within one frame) */
    for (i = 0, first = 0; i < segs && st == DMC_OK; i++) {
        uint32_t frames = (uint32_t)((uint64_t)F * (i + 1) / segs) - first, used;
        size_t before = file.size;
        chunk.size = 0;
        if (i > 0) { /* segment 0 was prepared for the anchor placement */
            segment_free(&alloc, &work);
            st = segment_prepare(&e, first, frames, &work, err);
            if (st != DMC_OK)
                break;
        }
        used = work.basis_count;
        st = segment_write(&e, &work, &chunk, &s.mean_basis_bytes, err);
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
    segment_free(&alloc, &work);
    dmc_free(&alloc, predictors);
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
    s.anchor_count = params->mode == DMC_MODE_CODDYC ? 0 : lap.anchor_count;
    s.average_edge_length = e.edge_length;
    dmc_laplacian_free(&alloc, &lap);
    if (stats)
        *stats = s;
    *out = file.data;
    *out_size = file.size;
    return DMC_OK;
}
