/*
 * plan.h - what the encoder's files share: the state of one encode (the
 * parameters in force, the mesh in coder order), a segment's PCA and
 * features, what coding a segment leaves for the optimiser, and the plan
 * (everything k, QB and B do not change). encoder.c prepares segments,
 * places anchors and writes files; quantise.c holds the quantisers and the
 * geometric stage; evaluator.c the optimiser's cheap invocation.
 */
#ifndef DMC_ENC_PLAN_H
#define DMC_ENC_PLAN_H

#include "buffer.h"
#include "cholesky.h"
#include "feature_coding.h"
#include "laplacian.h"
#include "pca.h"

/* the geometric weights' blend with Tutte's, in sixteenths (geometric.h) */
#define GEOMETRY_BLEND 1u
/* The candidates of the automatic geometry columns (geometric_choose). */
#define GEOMETRY_AUTO_FIRST 3u

typedef struct encoder_state {
    const dmc_alloc *alloc;
    const dmc_animation *anim;
    const dmc_encoder_params *params;
    const uint32_t *new_to_old;
    const dmc_laplacian *lap;
    const dmc_laplacian *neighbours; /* the mesh's neighbour lists, coder order (cut into patches) */
    uint32_t patch_vertices;    /* HEAD.patch_vertices: the patch size in force, 0 for none */
    double edge_length;
    double k, qb;               /* the quantisers in force (the optimiser varies them) */
    uint32_t basis_count;       /* the basis vectors in force */
    const uint32_t *predictors; /* Coddyc: the traversal's parallelograms */
    const uint32_t *tris;       /* the triangles in coder numbering */
    dmc_lap_factor *tutte;        /* the decoder's factor of the Tutte normal matrix
                                   (Laplacian mode with geometry columns) */
    dmc_lap_factor *geometric;    /* the same pattern, refactored with each segment's
                                   geometric weights */
    int tutte_last_use;         /* nothing needs tutte after this segment's geometric
                                   stage, which may then refactor tutte itself */
} encoder_state;

/* One segment's PCA and the features in its dequantised basis: everything
 * that does not depend on the anchors. The PCA may hold more vectors than
 * are coded (the optimiser computes it once for its largest B). */
typedef struct segment_work {
    uint32_t first, frames, basis_count;
    double feature_step, mean_step, basis_step;
    dmc_pca pca;
    double *features;  /* V x B row-major, against the dequantised basis */
    int32_t *step_exp; /* V per-vertex step exponents, or NULL (one step) */
    int32_t *basis_lambda_exp; /* per-basis-vector exponents from the eigenvalues (PCA's count), or NULL */
    int32_t *basis_exp; /* the exponents coded: those, capped for the step in force */
    /* the evaluator's: with hold_columns, the automatic geometry columns
     * are not chosen again but held at held_columns and the prior at
     * held_prior (the optimiser's samples around a point, whose choice
     * it made) */
    uint32_t held_columns, held_prior;
    int hold_columns;
} segment_work;

/* What segment_write leaves for a caller that rebuilds the decoder's
 * result (the optimiser); NULL members are not wanted. */
typedef struct segment_coded {
    int32_t *q;        /* Laplacian: (V + N) x B quantised coordinates */
    double *rec;       /* Coddyc: V x B decoded features */
    float *features;   /* geometric stage: the decoder's features, V x B, column j at j * V */
    double *mean_q;    /* 3F dequantised mean */
    double *basis_q;   /* 3F x B dequantised basis, column-major */
    uint32_t geometry_columns; /* the geometry columns coded (0: Tutte alone or Coddyc) */
    uint32_t geometry_prior;   /* and their weights' prior (geometric.h) */
} segment_coded;

/* Everything of an encode that k, QB and B do not change: the connectivity
 * (and so the vertex order), the Laplacian with its anchors, the edge
 * length, the segmentation, and the first segment's PCA. dmc_encode opens
 * one per call; the optimiser's evaluator keeps one for all its runs. */
typedef struct encoder_plan {
    dmc_alloc alloc;
    encoder_state e;
    dmc_laplacian lap;
    dmc_laplacian neighbours; /* built once, for the edge lengths */
    uint32_t *new_to_old, *tris, *predictors;
    uint64_t seed;
    uint32_t segment_count, segment_frames;
    dmc_buf conn;      /* the CONN payload, padded */
    segment_work first; /* segment 0, projected with the plan's parameters */
    dmc_lap_factor *tutte; /* the decoder's factor (geometry columns only) */
    uint64_t factor_flops; /* the decoder's factorisation work (mode 0), for rule 5 */
    dmc_lap_factor *geometric; /* its pattern, for the geometric stage's factors
                                (dmc_enc_plan_geometric; NULL with one segment
                                in dmc_encode, which refactors tutte) */
} encoder_plan;

/* Parameters (encoder.c): the checks dmc_encode and the evaluator make
 * before any work, and the automatic settings resolved. */
dmc_status dmc_enc_check_params(const dmc_encoder_params *p, dmc_error *err);
void dmc_enc_resolve_params(dmc_encoder_params *p);
dmc_status dmc_enc_check_input(const dmc_animation *anim, const dmc_encoder_params *params, dmc_error *err);

/* Segments (encoder.c): PCA, projection onto the dequantised basis, and
 * the row step of a Laplacian row (vertex or anchor). */
void dmc_enc_segment_coded_free(const dmc_alloc *alloc, segment_coded *c);
void dmc_enc_segment_free(const dmc_alloc *alloc, segment_work *w);
dmc_status dmc_enc_segment_pca(const encoder_state *e, uint32_t first, uint32_t frames, uint32_t basis_count,
                               segment_work *w, dmc_error *err);
double dmc_enc_row_step(const dmc_laplacian *lap, const segment_work *w, uint32_t V, size_t row);
dmc_status dmc_enc_segment_project(const encoder_state *e, segment_work *w, dmc_error *err);

/* Quantisers and the geometric stage (quantise.c). */
dmc_neighbours dmc_enc_coder_neighbours(const encoder_state *e);
dmc_status dmc_enc_coddyc_quantise(const encoder_state *e, const segment_work *w, int32_t **q_out,
                                   double **rec_out, dmc_error *err);
void dmc_enc_round_column(const encoder_state *e, const dmc_laplacian *lap, const double *steps,
                          const double *parts, double *y, int32_t *q, int weight);
dmc_status dmc_enc_segment_quantise(const encoder_state *e, const dmc_laplacian *lap,
                                    const segment_work *w, int32_t **q_out, dmc_error *err);
dmc_status dmc_enc_decoder_solve(const encoder_state *e, const dmc_laplacian *lap, dmc_lap_factor *chol,
                                 const segment_work *w, const int32_t *q, uint32_t c0, uint32_t c1,
                                 float *features, dmc_error *err);
uint32_t dmc_enc_geometry_columns(const encoder_state *e, uint32_t B);
dmc_status dmc_enc_geometric_choose(const encoder_state *e, const segment_work *w, uint32_t first, uint32_t last,
                                    const uint32_t *priors, uint32_t prior_count, int guard, segment_coded *c,
                                    uint32_t *C_out, uint32_t *prior_out, dmc_error *err);

/* The plan and the file (encoder.c). */
void dmc_enc_plan_close(encoder_plan *p);
dmc_status dmc_enc_plan_open(encoder_plan *p, const dmc_animation *anim, const dmc_encoder_params *params,
                             const dmc_allocator *allocator, uint32_t pca_basis, dmc_error *err);
/* The geometric stage's own factor object, for plans that need Tutte's
 * factor after a geometric stage (more segments; the evaluator). */
dmc_status dmc_enc_plan_geometric(encoder_plan *p, dmc_error *err);
void dmc_enc_plan_segment(const encoder_plan *p, uint32_t i, uint32_t *first, uint32_t *frames);
dmc_status dmc_enc_plan_write_prefix(const encoder_plan *p, int keep_order, const dmc_vertex_map_input *vm,
                                     dmc_buf *file, dmc_encode_stats *s, dmc_error *err);
dmc_status dmc_enc_plan_write_segment(const encoder_plan *p, const segment_work *w, uint32_t index,
                                      int *factored, dmc_buf *file, dmc_buf *chunk, dmc_encode_stats *s,
                                      segment_coded *coded, dmc_error *err);

#endif
