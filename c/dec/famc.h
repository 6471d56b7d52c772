/*
 * famc.h - the decoder side of FAMC mode (frame-based animated mesh
 * compression, Mamou, Zaharia and Preteux; MPEG-4 AFX amendment 2): the
 * reconstruction of positions from integer symbols. The symbols are the
 * interface between the encoder's analysis (c/enc/famc.h) and this file;
 * the coded stream (c/dec/famc_stream.h) carries exactly them.
 *
 * The model. Vertex i of frame f (0-based, F frames, V vertices, K
 * clusters) is
 *
 *     v_f^i = p0_i + sum_j w_ij d_{c_ij,f}(p0_i) + t_f + eps_f^i
 *     d_{c,f}(p) = L_{c,f} (p - o_c) + b_{c,f}
 *
 * with p0 the decoded first frame, o_c the centroid of cluster c's members
 * in p0, A_{c,f} = [L_{c,f} | b_{c,f}] (3x4) cluster c's displacement
 * transform of frame f, t_f the global translation, w_ij vertex i's weights
 * (sum_j w_ij = 1, the first being its own cluster's) and eps the
 * residuals. With sum w = 1 this is the paper's sum_j w_ij M_{c_ij,f} p0_i
 * + t_f + eps (eq. 5) for the affine maps M p = p + L (p - o) + b: the
 * transforms are coded as displacements from the first frame about the
 * cluster's centroid, so a still cluster is all zeros and an error of the
 * linear part moves a vertex by its distance from the centroid, not from
 * the origin of the coordinates.
 *
 * Translations, transforms and residuals are coded as orthonormal DCT-II
 * coefficients along time; every series is dequantised (symbol * step) and
 * inverse transformed (DCT-III) here.
 *
 * Determinism (normative): every function below defines the order of its
 * floating-point operations, uses only + - * / and sqrt on doubles (no
 * other libm function: the cosine is dmc_famc_cos), and the build has no
 * FMA contraction, so native and WebAssembly decoders give the same bits.
 *
 * Conventions: counts are uint32_t; arrays are the caller's unless a
 * function allocates through the dmc_alloc it is given; no global state.
 * Layout: time series are frame-major (value s of frame f at f * S + s),
 * like the positions.
 */
#ifndef DMC_FAMC_DEC_H
#define DMC_FAMC_DEC_H

#include "internal.h"

#include <stddef.h>
#include <stdint.h>

/* Frames per DCT: the basis is a table of F * F doubles (128 MiB at the
 * limit); longer animations are cut into segments by the stream. */
#define DMC_FAMC_MAX_FRAMES 4096u
/* Clusters a vertex's weights may name. */
#define DMC_FAMC_MAX_INFLUENCES 16u
/* dmc_famc_cos's largest error against the exact cosine, measured over
 * every angle of every DCT length up to 2048 (tests/unit/test_famc.c). */
#define DMC_FAMC_COS_MAX_ERROR 2.1e-16

/* cos(pi m / (2 n)) for n >= 1 (n = 0 gives 1). The range reduction is
 * exact, in integers: m mod 4n, then the symmetries of the circle down to
 * an angle x = pi r / (2 n) in [0, pi/4], where cos x or sin x is the
 * Taylor polynomial to x^16 or x^17 (truncation below 5e-17), evaluated by
 * Horner's rule in x^2. Exact at the multiples of pi/2 (0, 1, -1).
 * Largest error DMC_FAMC_COS_MAX_ERROR. n and the residue must be below
 * 2^52 (always true for n <= 2^32). */
double dmc_famc_cos(uint64_t m, uint64_t n);

/* The orthonormal DCT of length n: basis[k * n + t] = s_k cos(pi k (2t + 1)
 * / (2n)), s_0 = sqrt(1/n), s_k = sqrt(2/n) otherwise, each entry the
 * single rounded product s_k * dmc_famc_cos(k (2t + 1), n). */
typedef struct dmc_famc_dct {
    uint32_t n;
    double *basis; /* n * n, owned */
    double *work;  /* 2 n: one series' sums and its non-zero coefficients, owned
                      (so a table serves one thread at a time) */
    uint32_t *rows; /* n: their frequencies, owned */
} dmc_famc_dct;

/* Builds the table. Errors: DMC_ERROR_INVALID_ARGUMENT (n = 0),
 * DMC_ERROR_TOO_LARGE (n > DMC_FAMC_MAX_FRAMES), DMC_ERROR_OUT_OF_MEMORY.
 * On error dct->basis is NULL. */
dmc_status dmc_famc_dct_init(dmc_famc_dct *dct, const dmc_alloc *alloc, uint32_t n, dmc_error *err);
/* Frees the table; accepts a zeroed or failed one. */
void dmc_famc_dct_free(dmc_famc_dct *dct, const dmc_alloc *alloc);

/* Inverse DCT (DCT-III) of `series` series of length n at once, both
 * frame-major: x[t * series + s] = sum over k ascending of
 * basis[k * n + t] * c[k * series + s], accumulated from +0 as
 * acc = acc + product. One series at a time, over its non-zero
 * coefficients only (exact: adding +-0 to the accumulator, which is never
 * -0, changes nothing; most quantised coefficients are 0): O(n) per
 * non-zero coefficient, each a contiguous row of the table (a fast
 * transform can replace it if it keeps these bits). c and x must not
 * overlap; uses dct's work arrays. */
void dmc_famc_dct_inverse(const dmc_famc_dct *dct, const double *c, size_t series, double *x);

/* out[i] = q[i] * steps[i % period] (one rounded product), i < count. */
void dmc_famc_dequantise(const int32_t *q, size_t count, const double *steps, uint32_t period, double *out);

/* Everything the reconstruction needs: the steps and the symbol arrays
 * (borrowed). Counts V, F, K >= 1. */
typedef struct dmc_famc_symbols {
    uint32_t vertex_count;  /* V */
    uint32_t frame_count;   /* F, <= DMC_FAMC_MAX_FRAMES */
    uint32_t cluster_count; /* K */
    double step_first;       /* first-frame positions (length) */
    double step_translation; /* translations' DCT coefficients (length) */
    double step_linear;      /* L's DCT coefficients (dimensionless) */
    double step_offset;      /* b's DCT coefficients (length) */
    double step_weight;      /* weights (dimensionless) */
    double step_residual;    /* residuals' DCT coefficients (length) */
    const int32_t *first;          /* V * 3: p0_i axis a at i * 3 + a */
    const int32_t *translation;    /* F * 3: coefficient k of axis a at k * 3 + a */
    const int32_t *transform;      /* F * K * 12: coefficient k of cluster c's entry
                                      r at (k * K + c) * 12 + r; r = 4 row + col,
                                      row the output axis, col 0-2 L, col 3 b */
    const uint32_t *weight_offsets; /* V + 1: vertex i's clusters are
                                       weight_cluster[weight_offsets[i] ..
                                       weight_offsets[i + 1] - 1]; at least one
                                       and at most DMC_FAMC_MAX_INFLUENCES */
    const uint32_t *weight_cluster; /* weight_offsets[V]: the first of each
                                       vertex is its own cluster (which
                                       defines the centroids) */
    const int32_t *weight;          /* weight_offsets[V] - V: the weights of
                                       all but the first cluster of each vertex,
                                       in order (vertex i's j-th, j >= 1, at
                                       weight_offsets[i] - i + j - 1); the first
                                       is 1 minus their sum */
    const int32_t *residual;        /* F * V * 3: coefficient k of vertex i axis
                                       a at (k * V + i) * 3 + a */
} dmc_famc_symbols;

/* Checks counts, steps (finite, > 0), the sizes (V * F * 3 and F * K * 12
 * within size_t and 2^40) and the weight lists (offsets[0] = 0, lists of
 * 1..DMC_FAMC_MAX_INFLUENCES entries, clusters < K, no cluster twice in a
 * list). Errors: DMC_ERROR_INVALID_ARGUMENT (NULL arrays),
 * DMC_ERROR_BAD_DATA (the message names the field and value),
 * DMC_ERROR_TOO_LARGE. */
dmc_status dmc_famc_check(const dmc_famc_symbols *s, dmc_error *err);

/* The dequantised first frame: p0[i * 3 + a] = first[i * 3 + a] * step_first. */
void dmc_famc_first_frame(const dmc_famc_symbols *s, double *p0);

/* Cluster centroids o (K * 3) of p0 by each vertex's own cluster: per
 * cluster and axis the members' coordinates summed in vertex order from
 * +0, divided by the member count; 0 for a cluster without members.
 * count: K uint32_t of scratch. */
void dmc_famc_cluster_origins(const dmc_famc_symbols *s, const double *p0, uint32_t *count, double *origins);

/* Dequantised, inverse-transformed series: translations (F * 3, frame f
 * axis a at f * 3 + a), transforms (F * K * 12, frame f cluster c entry r
 * at (f * K + c) * 12 + r; steps step_linear for r % 4 < 3, step_offset for
 * r % 4 = 3) and residuals (F * V * 3). scratch: as many doubles as the
 * output. */
void dmc_famc_translations(const dmc_famc_symbols *s, const dmc_famc_dct *dct, double *scratch, double *t);
void dmc_famc_transforms(const dmc_famc_symbols *s, const dmc_famc_dct *dct, double *scratch, double *a);
void dmc_famc_residuals(const dmc_famc_symbols *s, const dmc_famc_dct *dct, double *scratch, double *eps);

/* The weights of every list entry (weight_offsets[V] doubles): entry j >= 1
 * of vertex i is its symbol * step_weight; entry 0 is 1 - (w_1 + w_2 + ...),
 * summed in order from +0. */
void dmc_famc_weights(const dmc_famc_symbols *s, double *w);

/* The prediction of frame f (V * 3 doubles), in this order for vertex i,
 * axis a: for each list entry j in order, with c its cluster and A =
 * a_frame + (c * 12 + 4 a) (a_frame: frame f's K * 12 transform values),
 * u = p0_i - o_c (per axis), m = ((A[0] u_x + A[1] u_y) + A[2] u_z) + A[3],
 * d = d + w_j m from d = +0; then pred = (p0_i[a] + d) + t_f[a]. */
void dmc_famc_predict_frame(const dmc_famc_symbols *s, const double *p0, const double *origins,
                            const double *a_frame, const double *t_frame, const double *w, double *pred);

/* Positions of frame f: out[i] = (float)(pred[i] + eps[i]) for the V * 3
 * values (eps: frame f's residuals). Returns count, or the index of the
 * first sum that is not a finite float (NaN, or beyond FLT_MAX, which a
 * sum of many finite coefficients can reach): that value and those after
 * it are not written. */
size_t dmc_famc_add_residuals(size_t count, const double *pred, const double *eps, float *out);

/* The whole reconstruction: checks s (dmc_famc_check), then positions
 * (F * V * 3 floats, the caller's) from the functions above in the order
 * they are declared. Peak memory about 8 (F V 3 + max(F V 3, F K 12) +
 * F K 12 + F F + 10 V) bytes. Errors: those of dmc_famc_check and dmc_famc_dct_init,
 * DMC_ERROR_FORMAT (a position beyond float's range, named by frame and
 * vertex), DMC_ERROR_OUT_OF_MEMORY; positions are then unspecified. */
dmc_status dmc_famc_reconstruct(const dmc_famc_symbols *s, const dmc_alloc *alloc, float *positions,
                                dmc_error *err);

#endif /* DMC_FAMC_DEC_H */
