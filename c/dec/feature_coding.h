/*
 * feature_coding.h - coding of the quantised feature matrix (Laplacian
 * coordinates or Coddyc residuals): the V vertex rows predicted from the
 * mesh neighbours already coded, with a weight per basis vector, and coded
 * with models per basis vector chosen by the magnitudes around them;
 * shared models for the N anchor rows (paper figure 4; docs/FORMAT.md,
 * "Features").
 */
#ifndef DMC_FEATURE_CODING_H
#define DMC_FEATURE_CODING_H

#include "rangecoder.h"

/* The mesh's distinct neighbours of each vertex (CSR, coder order), which
 * choose the contexts: the Laplacian's own lists (dmc_laplacian). */
typedef struct dmc_neighbours {
    const uint32_t *offsets;    /* V + 1 */
    const uint32_t *neighbours; /* offsets[V] */
} dmc_neighbours;

/* The coder's state across one segment's columns, which may arrive in
 * several chunks (SEGM, then PART): the anchor rows' shared models, each
 * vertex's activity and the anchor rows' values in the column before. */
#define DMC_ANCHOR_CONTEXTS 4
typedef struct dmc_feature_coder {
    dmc_int_model anchors[DMC_ANCHOR_CONTEXTS];
    uint32_t *activity;    /* V */
    int32_t *last_anchors; /* N */
    uint32_t vertex_count, anchor_count, column; /* column: the next one */
} dmc_feature_coder;

dmc_status dmc_feature_coder_init(const dmc_alloc *alloc, dmc_feature_coder *coder, uint32_t vertex_count,
                                  uint32_t anchor_count, dmc_error *err);
void dmc_feature_coder_free(const dmc_alloc *alloc, dmc_feature_coder *coder);

/* Codes the coder's next column: rows 0 .. V+N-1 of column j of q, row i
 * at q[i stride + j] (|q| <= DMC_RC_MAX_MAGNITUDE), the vertex rows then
 * the anchor rows (docs/FORMAT.md, "Features"). The decoder flags a value
 * out of range through rc->error = 1. */
void dmc_features_encode_column(dmc_rc_encoder *rc, dmc_feature_coder *coder, const int32_t *q, uint32_t stride,
                                uint32_t j, const dmc_neighbours *neighbours);
void dmc_features_decode_column(dmc_rc_decoder *rc, dmc_feature_coder *coder, int32_t *q, uint32_t stride,
                                uint32_t j, const dmc_neighbours *neighbours);

/* All B columns of q ((V + N) x B, row-major) in one go, with a coder of
 * its own. Out of memory: rc->out->failed set, DMC_ERROR_OUT_OF_MEMORY
 * returned (rc->error = 2 when decoding). */
dmc_status dmc_features_encode(const dmc_alloc *alloc, dmc_rc_encoder *rc, const int32_t *q,
                               uint32_t vertex_count, uint32_t anchor_count, uint32_t basis_count,
                               const dmc_neighbours *neighbours);
void dmc_features_decode(const dmc_alloc *alloc, dmc_rc_decoder *rc, int32_t *q,
                         uint32_t vertex_count, uint32_t anchor_count, uint32_t basis_count,
                         const dmc_neighbours *neighbours);

/* What the coder does with vertex row values, for an encoder that wants to
 * quantise towards them: the prediction weight it chooses for column j
 * of q (rows 0..V-1 final), and its prediction of row i's value from the
 * rows before it with that weight. */
unsigned dmc_features_weight(const int32_t *q, uint32_t basis_count, const dmc_neighbours *neighbours,
                             uint32_t vertex_count, uint32_t j);
int64_t dmc_features_prediction(const int32_t *q, uint32_t basis_count, const dmc_neighbours *neighbours,
                                uint32_t i, uint32_t j, unsigned weight);

/* The per-vertex step exponents e[V] (|e| <= DMC_STEP_EXP_MAX), each coded
 * as the difference from the previous vertex's (traversal neighbours have
 * similar edge lengths). The decoder flags out-of-range values through
 * rc->error = 1. */
void dmc_step_exponents_encode(dmc_rc_encoder *rc, const int32_t *e, uint32_t vertex_count);
void dmc_step_exponents_decode(dmc_rc_decoder *rc, int32_t *e, uint32_t vertex_count);

/* Coddyc's prediction of feature j of vertex v (FORMAT.md, "mode 1") from
 * the reconstructed features rec (row-major, B columns): the parallelogram
 * p = (a, b, c) if v has one, else the vertex before it, else 0. Shared by
 * the encoder and the decoder so that both predict the same bits. */
static inline double dmc_parallelogram_prediction(const double *rec, const uint32_t *p, uint32_t v,
                                                  uint32_t j, uint32_t B)
{
    if (p[0] != UINT32_MAX)
        return rec[(size_t)p[0] * B + j] + rec[(size_t)p[1] * B + j] - rec[(size_t)p[2] * B + j];
    return v > 0 ? rec[(size_t)(v - 1) * B + j] : 0.0;
}

#endif
