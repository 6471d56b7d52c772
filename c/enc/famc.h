/*
 * famc.h - the encoder side of FAMC mode (issue 21; the model and the
 * symbols are in c/dec/famc.h): motion-based segmentation
 * (famc_segment.c), and the fits, quantisers and closed loop that turn an
 * animation into symbols (famc_fit.c), and the coded stream of the symbols
 * (famc_code.c, through the decoder's c/dec/famc_stream.c).
 *
 * Errors, memory and layout follow dmc.h: a dmc_status, a message in err
 * (may be NULL), allocation through the dmc_alloc given, frame-major
 * positions. Deterministic: the same input and parameters give the same
 * symbols (no threads, no random numbers, ties broken by index).
 */
#ifndef DMC_FAMC_ENC_H
#define DMC_FAMC_ENC_H

#include "../dec/famc.h"
#include "../dec/famc_stream.h"

/* Encoder parameters. The unit of lengths is l, the mean length of the
 * mesh's distinct edges over all frames (dmc's unit for k); a step
 * exponent q gives step l * 2^-q, so q = dmc's k means the same step; a
 * stream holds q in whole 256ths (famc_stream.h). */
typedef struct dmc_famc_params {
    double q_first;       /* first-frame positions: step l 2^-q; default 4 */
    double q_translation; /* global translations' DCT coefficients: step l 2^-q; default 8 */
    double q_transform;   /* transforms' DCT coefficients: b (the offset) step
                             l 2^-q, L (the linear part) step l 2^-q / r with
                             r the RMS distance of the vertices from their
                             cluster's centroid, so both move a typical vertex
                             alike; default 5 */
    double q_weight;      /* skinning weights: step 2^-q; default 5 */
    double q_residual;    /* residuals' DCT coefficients: step l 2^-q; default 4 */
    double threshold;     /* segmentation: collapse edges while the cheapest
                             cost (eq. 1: the merged cluster's squared fit
                             error summed over its vertices and the frames)
                             is at most threshold * F * l^2; >= 0; default 3 */
    uint32_t target_clusters; /* > 0: collapse until this many clusters
                             remain instead (or no edge is left); default 0 */
    uint32_t max_influences;  /* clusters per vertex (its own and its 1-ring
                             neighbours'), 1..DMC_FAMC_MAX_INFLUENCES; default 4 */
    double ridge;         /* the transforms' fit: the linear parts' ridge
                             lambda = ridge * l^2 (a cluster of fewer than
                             four or coplanar vertices gets L = 0 across its
                             degenerate directions, a lone vertex a
                             translation); > 0; default 1e-3 */
    double segment_ridge; /* the same in the segmentation's costs, where it
                             is a prior: up to four points fit any affine
                             map exactly, so without it a pair straddling
                             two differently moving parts costs nothing and
                             the greedy order merges it first; with lambda
                             = segment_ridge * l^2 a small cluster pays for
                             the linear motion its members need, a large
                             one hardly notices; > 0; default 1 */
    double dead_zone;     /* the transforms' and residuals' DCT coefficients
                             round away from 0 only past 0.5 + dead_zone
                             steps (encoder only: fewer non-zero symbols,
                             and on the shared sequences a lower STED too);
                             each coefficient's error is then at most
                             (0.5 + dead_zone) steps; 0..0.5, default 0.3 */
} dmc_famc_params;

void dmc_famc_params_default(dmc_famc_params *params);

/* The vertices' neighbours from the triangles: the distinct vertices
 * sharing an edge with vertex i are nbr[off[i] .. off[i + 1] - 1], sorted
 * ascending. *off (V + 1) and *nbr are allocated with alloc; the caller
 * frees them. Errors: DMC_ERROR_BAD_DATA (an index >= V),
 * DMC_ERROR_TOO_LARGE, DMC_ERROR_OUT_OF_MEMORY (nothing allocated then). */
dmc_status dmc_famc_neighbours(const dmc_alloc *alloc, uint32_t V, const uint32_t *triangles, uint32_t T,
                               uint32_t **off, uint32_t **nbr, dmc_error *err);

/* Motion-based segmentation (paper eqs. 1-4): half-edge collapses, the
 * cheapest first, the cost of an edge the squared error of the best
 * (ridge-regularised, lambda = ridge * l^2) affine map of the union of its
 * clusters from p0 to every frame; until the cheapest cost exceeds
 * threshold * F * l^2 or, with target_clusters > 0, until that many
 * clusters remain. Per cluster the normal equations (sums of p p^T, of
 * y_f p^T per frame and of |y_f|^2) add on merging and the cost is closed
 * form; costs sit in a heap with lazy deletion. Ties: lower cost, then
 * lower cluster pair; the larger cluster (then the lower index) survives.
 *   p0:    V * 3, the decoded first frame
 *   disp:  F * V * 3, each frame's displacement from p0 with the global
 *          translation removed (v_f - t_f - p0)
 *   off, nbr: the neighbours (dmc_famc_neighbours)
 *   cluster_of: V, out: the cluster of each vertex, numbered by their
 *          lowest vertex (cluster 0 holds vertex 0); *cluster_count out.
 * Memory: about 96 V F bytes. Errors: DMC_ERROR_INVALID_ARGUMENT,
 * DMC_ERROR_OUT_OF_MEMORY. */
typedef struct dmc_famc_segment_params {
    double length;     /* l, > 0 */
    double threshold;  /* as dmc_famc_params */
    uint32_t target_clusters;
    double ridge;
} dmc_famc_segment_params;

dmc_status dmc_famc_segment(const dmc_alloc *alloc, const dmc_famc_segment_params *params, uint32_t V,
                            uint32_t F, const double *p0, const double *disp, const uint32_t *off,
                            const uint32_t *nbr, uint32_t *cluster_of, uint32_t *cluster_count,
                            dmc_error *err);

/* The ridge-regularised affine fit shared by the segmentation's costs and
 * the transforms. For a point set with P = sum [p;1][p;1]^T (4x4,
 * row-major, p relative to any fixed origin) and, per frame, B_f = sum y_f
 * [p;1]^T (3x4), the fit M_f = B_f R with R = (P + lambda diag(1,1,1,0))^-1
 * minimises sum |M_f [p;1] - y_f|^2 + lambda |linear part of M_f|^2, and
 * its error summed over the frames is sum |y|^2 - sum_ij W_ij G_ij with
 * W = R + lambda R diag(1,1,1,0) R and G = sum_f B_f^T B_f. Writes R and W
 * (W may be NULL); returns 0 when P + lambda diag(1,1,1,0) is not positive
 * definite (no points, lambda <= 0 and a degenerate set). */
int dmc_famc_ridge_inverse(const double P[16], double lambda, double R[16], double W[16]);

/* What an encode produced. The arrays are owned; `symbols` views them.
 * `positions` (F * V * 3) is the encoder's closed-loop reconstruction,
 * which dmc_famc_reconstruct(&symbols) reproduces bit for bit. */
typedef struct dmc_famc_result {
    dmc_alloc alloc;
    dmc_famc_symbols symbols;
    int32_t *first, *translation, *transform, *weight, *residual;
    uint32_t *weight_offsets, *weight_cluster;
    uint32_t *cluster_of;     /* V: each vertex's cluster */
    float *positions;
    double edge_length;       /* l */
    dmc_famc_step_code step_code; /* how the header writes the steps, valid
                                     when step_code_ok (every q a whole
                                     number of 256ths, |256 q| < 2^15) */
    int step_code_ok;
    double segment_seconds;   /* wall time of the segmentation */
    double fit_seconds;       /* of everything else (fits, DCTs, residuals) */
} dmc_famc_result;

/* Encodes V vertices over F frames (positions frame-major, finite) with
 * the triangles (T * 3 indices < V). Errors: DMC_ERROR_INVALID_ARGUMENT
 * (NULL, counts 0, parameters out of range), DMC_ERROR_BAD_DATA (an index
 * or a position), DMC_ERROR_TOO_LARGE (F > DMC_FAMC_MAX_FRAMES, sizes),
 * DMC_ERROR_OUT_OF_MEMORY; *out is NULL on error. */
dmc_status dmc_famc_encode(const dmc_famc_params *params, uint32_t V, uint32_t F, const float *positions,
                           const uint32_t *triangles, uint32_t T, const dmc_allocator *allocator,
                           dmc_famc_result **out, dmc_error *err);

/* Frees a result; accepts NULL. */
void dmc_famc_result_destroy(dmc_famc_result *result);

/* Positions (F * V * 3, the caller's) from the result's symbols through
 * the decoder alone (dmc_famc_reconstruct). */
dmc_status dmc_famc_result_reconstruct(const dmc_famc_result *result, float *positions, dmc_error *err);

/* ---- the coded stream (famc_code.c; layout in c/dec/famc_stream.h) ---- */

/* Bytes of each part of a coded stream. */
typedef struct dmc_famc_stream_stats {
    size_t header_bytes;                /* DMC_FAMC_HEADER_BYTES */
    size_t part_bytes[DMC_FAMC_PARTS];  /* range-coded bytes per part (exact
                                           to a few bytes each: the coder's
                                           carry delay; their sum is exact) */
    size_t coded_bytes;                 /* the range-coded stream */
    size_t padding_bytes;               /* zeros paying for the values claimed */
    size_t total_bytes;                 /* all appended to out */
} dmc_famc_stream_stats;

/* Appends the stream of s to out (header, coded symbols, padding): what
 * dmc_famc_stream_decode(..., mesh, ...) turns back into the same symbols.
 * steps: how the header writes the steps; applying it
 * (dmc_famc_step_code_apply) must give exactly s's steps. mesh: the
 * triangles and predictors in s's vertex order, as the decoder will have
 * them (may be NULL; a vertex whose predictor names a vertex not before
 * it is predicted from the previous vertex, on both sides).
 * flags: DMC_FAMC_FLAG_* wanted, dropped when mesh lacks what they need.
 * stats may be NULL. Deterministic. Errors: DMC_ERROR_INVALID_ARGUMENT
 * (NULL, steps that do not give s's, a triangle index >= V), those of
 * dmc_famc_check, DMC_ERROR_OUT_OF_MEMORY (also when out has failed); on
 * error out keeps its size. */
dmc_status dmc_famc_stream_encode(const dmc_famc_symbols *s, const dmc_famc_step_code *steps,
                                  const dmc_famc_mesh *mesh, uint32_t flags, dmc_buf *out,
                                  dmc_famc_stream_stats *stats, dmc_error *err);

/* The same for an encoder result, with its step code (INVALID_ARGUMENT
 * when its exponents are not whole 256ths). */
dmc_status dmc_famc_result_encode_stream(const dmc_famc_result *result, const dmc_famc_mesh *mesh, uint32_t flags,
                                         dmc_buf *out, dmc_famc_stream_stats *stats, dmc_error *err);

/* Forward orthonormal DCT-II, the transpose of dmc_famc_dct_inverse:
 * c[k * series + s] = sum over t ascending of basis[k n + t] x[t series + s]. */
void dmc_famc_dct_forward(const dmc_famc_dct *dct, const double *x, size_t series, double *c);

/* The zeroth-order empirical entropy of n symbols in bits (n H, H the
 * entropy of their histogram): the rate proxy. Returns a negative value
 * when out of memory. */
double dmc_famc_entropy_bits(const dmc_alloc *alloc, const int32_t *q, size_t n);

#endif /* DMC_FAMC_ENC_H */
