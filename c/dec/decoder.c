/*
 * decoder.c - the streaming .dmc decoder (docs/FORMAT.md).
 *
 * Bytes are pushed in any split; dmc_decoder_next() decodes each chunk once
 * all of it has arrived and its CRC matches. The Laplacian normal matrix is
 * factored once, when the first segment with basis vectors arrives, and
 * reused by every segment.
 */
#include "basis.h"
#include "cholesky.h"
#include "connectivity.h"
#include "permutation.h"
#include "container.h"
#include "feature_coding.h"
#include "laplacian.h"
#include "anchors.h"
#include "geometric.h"
#include "vmap.h"
#include "reconstruct.h"
#ifndef DMC_NO_FAMC
#include "famc_stream.h"
#endif

#include <float.h>
#include <math.h>
#include <string.h>

/* Decoding a value costs at least one binary decision, and a decision at
 * least -log2(4081/4096) > 1/190 bit (probabilities adapted by 1/16 never
 * pass 4081/4096), so a chunk of n bytes cannot hold more than about 1520 n
 * values: counts beyond DMC_VALUES_PER_BYTE n are refused before anything
 * is allocated for them. */
#define DMC_VALUES_PER_BYTE 2048u

typedef enum stage {
    STAGE_SIGNATURE, STAGE_HEAD, STAGE_CONN, STAGE_PERM, STAGE_ANCH, STAGE_SEGMENTS, STAGE_END
} stage;

/* A segment: showable (`decoded`) from its SEGM chunk on, with `ready` of
 * its basis_count vectors, complete when ready = basis_count. The basis
 * holds 3F rows of basis_stride floats (its capacity, basis_count once
 * complete), the features `ready` columns of V. A FAMC segment (mode 2)
 * holds its positions instead (F frames of V x 3), complete at once. */
typedef struct segment {
    uint32_t first_frame, frame_count, basis_count, ready, basis_stride;
    int decoded;
    float *mean, *basis, *features;
    float *positions;
} segment;

/* What the decoder keeps of the segment whose PART chunks are still to
 * come (none when `open` is 0). */
typedef struct open_segment {
    uint32_t flags, geometry_columns, blend, prior;
    double mean_step, basis_step, feature_step;
    uint64_t coded;             /* its chunks' coded bytes so far (rule 5) */
    double bound[3];            /* rule 4's bound so far, per axis */
    dmc_basis_models basis_models;
    dmc_feature_coder coder;
    int32_t *exps;              /* V step exponents, or NULL */
    double *steps;              /* V + N row steps */
    double *geo_weights;        /* the geometric weights, once the basis vectors reach them */
} open_segment;

/* The caller's memory cap: every block the decoder allocates carries its
 * size in a header, so the bytes held are known exactly and a block that
 * would pass the cap is refused before the caller's allocator sees it. */
#define BUDGET_HEADER 16u
typedef struct budget {
    dmc_alloc user;
    uint64_t limit, used, peak; /* limit 0: none */
    int refused;                /* a block was refused for the cap */
} budget;

static void *budget_alloc(void *opaque, size_t size)
{
    budget *b = opaque;
    uint8_t *p;
    if (size > SIZE_MAX - BUDGET_HEADER || (b->limit && (uint64_t)size + BUDGET_HEADER > b->limit - b->used)) {
        b->refused = 1;
        return NULL;
    }
    p = b->user.a.alloc(b->user.a.opaque, size + BUDGET_HEADER);
    if (!p)
        return NULL;
    memcpy(p, &size, sizeof size);
    b->used += (uint64_t)size + BUDGET_HEADER;
    if (b->used > b->peak)
        b->peak = b->used;
    return p + BUDGET_HEADER;
}

static void budget_free(void *opaque, void *ptr)
{
    budget *b = opaque;
    uint8_t *p = (uint8_t *)ptr - BUDGET_HEADER;
    size_t size;
    memcpy(&size, p, sizeof size);
    b->used -= (uint64_t)size + BUDGET_HEADER;
    b->user.a.free(b->user.a.opaque, p);
}

struct dmc_decoder {
    dmc_alloc alloc;            /* through the budget: everything but the decoder itself */
    budget budget;
    /* input */
    uint8_t *buffer;
    size_t start, size, capacity;
    uint64_t dropped; /* input bytes compacted out of the buffer: file offset = dropped + start */
    int finished;
    dmc_status error;
    char error_message[512];
    /* state */
    stage stage;
    dmc_header header;
    uint32_t *triangles;
    uint32_t *original_index;
    uint32_t *anchors;          /* mode 0: the ANCH chunk's anchors, HEAD.anchor_count of them */
    uint32_t *predictors;       /* the traversal's parallelograms, 3 per vertex: modes 1 and 2,
                                   and mode 0 until PERM is decoded */
    dmc_vmap vmap;              /* the optional vmap chunk (count 0 when absent) */
    uint8_t *vmap_raw;          /* its payload, kept from before CONN until CONN is decoded */
    size_t vmap_raw_size;
    int vmap_seen;
    uint32_t next_segment, next_frame;
    segment *segments;          /* the segments received so far (grows with them) */
    uint32_t segment_capacity;
    open_segment *open;         /* segment next_segment, while its PART chunks arrive; else NULL */
    int header_reported;
    /* the shared solver, built on first use */
    int have_neighbours;        /* lap built */
    int have_solver;
    dmc_laplacian lap;
    dmc_lap_factor *chol;
    dmc_lap_factor *geo_chol;     /* the geometric stage's factor, refactored per segment */
};

static dmc_status stick(dmc_decoder *d, dmc_status st, dmc_error *err)
{
    if (st == DMC_ERROR_OUT_OF_MEMORY && d->budget.refused) {
        char what[sizeof err->message];
        dmc_copy_string(what, sizeof what, err && err->message[0] ? err->message : "memory");
        st = dmc_fail(err, DMC_ERROR_TOO_LARGE, "the file needs more than the memory limit of %llu bytes (%s)",
                      (unsigned long long)d->budget.limit, what);
    }
    if (st != DMC_OK && d->error == DMC_OK) {
        d->error = st;
        dmc_copy_string(d->error_message, sizeof d->error_message, err && err->message[0] ? err->message : dmc_status_string(st));
    }
    return st;
}

static dmc_status report_stuck(const dmc_decoder *d, dmc_error *err)
{
    return dmc_fail(err, d->error, "%s", d->error_message);
}

dmc_status dmc_decoder_create(const dmc_allocator *allocator, dmc_decoder **out, dmc_error *err)
{
    dmc_alloc alloc;
    dmc_decoder *d;
    if (!out)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_decoder_create: out is NULL");
    dmc_alloc_init(&alloc, allocator);
    d = dmc_alloc_zeroed(&alloc, 1, sizeof *d);
    *out = d;
    if (!d)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for a decoder");
    d->budget.user = alloc;
    d->alloc.a.alloc = budget_alloc;
    d->alloc.a.free = budget_free;
    d->alloc.a.opaque = &d->budget;
    return DMC_OK;
}

dmc_status dmc_decoder_set_memory_limit(dmc_decoder *d, uint64_t bytes, dmc_error *err)
{
    if (!d)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_decoder_set_memory_limit: NULL decoder");
    if (d->budget.used)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "dmc_decoder_set_memory_limit: call it before the first dmc_decoder_push");
    d->budget.limit = bytes;
    return DMC_OK;
}

void dmc_decoder_memory(const dmc_decoder *d, uint64_t *current, uint64_t *peak)
{
    if (current)
        *current = d ? d->budget.used : 0;
    if (peak)
        *peak = d ? d->budget.peak : 0;
}

static void close_segment(dmc_decoder *d);

static void free_segment(dmc_decoder *d, segment *s)
{
    dmc_free(&d->alloc, s->mean);
    dmc_free(&d->alloc, s->basis);
    dmc_free(&d->alloc, s->features);
    dmc_free(&d->alloc, s->positions);
    s->mean = s->basis = s->features = s->positions = NULL;
    s->basis_stride = s->ready = 0;
}

void dmc_decoder_destroy(dmc_decoder *d)
{
    uint32_t i;
    dmc_alloc alloc;
    if (!d)
        return;
    alloc = d->alloc;
    if (d->segments)
        for (i = 0; i < d->next_segment + (d->open ? 1u : 0u); i++)
            free_segment(d, &d->segments[i]);
    close_segment(d);
    dmc_free(&alloc, d->segments);
    dmc_free(&alloc, d->buffer);
    dmc_free(&alloc, d->triangles);
    dmc_free(&alloc, d->original_index);
    dmc_free(&alloc, d->anchors);
    dmc_free(&alloc, d->predictors);
    dmc_vmap_free(&alloc, &d->vmap);
    dmc_free(&alloc, d->vmap_raw);
    dmc_laplacian_free(&alloc, &d->lap);
    dmc_lap_factor_destroy(d->chol);
    dmc_lap_factor_destroy(d->geo_chol);
    alloc = d->budget.user;
    dmc_free(&alloc, d);
}

dmc_status dmc_decoder_push(dmc_decoder *d, const uint8_t *data, size_t size, dmc_error *err)
{
    dmc_error local = {0};
    if (!err)
        err = &local;
    if (!d || (size && !data))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_decoder_push: NULL argument");
    if (d->error)
        return report_stuck(d, err);
    if (d->finished)
        return stick(d, dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_decoder_push after finish"), err);
    if (size > d->capacity - d->size) {
        /* compact, then grow by doubling: memory follows the bytes received */
        size_t live = d->size - d->start, cap = d->capacity ? d->capacity : 4096;
        uint8_t *grown;
        if (size > SIZE_MAX / 2 - live)
            return stick(d, dmc_fail(err, DMC_ERROR_TOO_LARGE, "input too large"), err);
        while (cap < live + size)
            cap *= 2;
        if (cap <= d->capacity) {
            memmove(d->buffer, d->buffer + d->start, live);
        } else {
            grown = dmc_alloc_array(&d->alloc, cap, 1);
            if (!grown)
                return stick(d, dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %zu input bytes", live + size), err);
            if (live)
                memcpy(grown, d->buffer + d->start, live);
            dmc_free(&d->alloc, d->buffer);
            d->buffer = grown;
            d->capacity = cap;
        }
        d->dropped += d->start;
        d->start = 0;
        d->size = live;
    }
    if (size) {
        memcpy(d->buffer + d->size, data, size);
        d->size += size;
    }
    return DMC_OK;
}

void dmc_decoder_finish(dmc_decoder *d)
{
    if (d)
        d->finished = 1;
}

/* ---- chunks ---------------------------------------------------------------- */

static dmc_status decode_head(dmc_decoder *d, const uint8_t *p, size_t n, dmc_error *err)
{
    dmc_header *h = &d->header;
    dmc_status st = dmc_header_parse(p, n, h, err);
    if (st != DMC_OK)
        return st;
#ifdef DMC_NO_FAMC
    if (h->mode == DMC_MODE_FAMC)
        return dmc_fail(err, DMC_ERROR_UNSUPPORTED, "HEAD: FAMC mode (2) needs a decoder built with FAMC (this one "
                        "was built with DMC_NO_FAMC; the dmc-decoder package loads its FAMC module for such files)");
#endif
#ifdef DMC_NO_PATCHES
    if (h->patch_vertices)
        return dmc_fail(err, DMC_ERROR_UNSUPPORTED, "HEAD: patches of %u vertices need the whole decoder (this one "
                        "has DMC_NO_PATCHES; the dmc-decoder package loads its FAMC module)", h->patch_vertices);
#endif
    d->stage = STAGE_CONN;
    return DMC_OK;
}

/* What follows the connectivity and the vertex order: the anchors in mode
 * 0, the segments in modes 1 and 2. */
static stage after_vertex_order(const dmc_decoder *d)
{
    return d->header.mode == 0 ? STAGE_ANCH : STAGE_SEGMENTS;
}

static dmc_status decode_conn(dmc_decoder *d, const uint8_t *p, size_t n, dmc_error *err)
{
    /* rule 1 is checked as the triangles decode (connectivity.c); the
     * parallelograms serve modes 1 and 2 and PERM's scheme 1 */
    int perm = (d->header.flags & DMC_FLAG_PERMUTATION) != 0;
    d->stage = perm ? STAGE_PERM : after_vertex_order(d);
    return dmc_connectivity_decode(&d->alloc, p, n, d->header.vertex_count, d->header.triangle_count,
                                   &d->triangles, d->header.mode != 0 || perm ? &d->predictors : NULL, err);
}

/* PERM: the input index of each decoder-order vertex (permutation.c). */
static dmc_status decode_perm(dmc_decoder *d, const uint8_t *p, size_t n, dmc_error *err)
{
    uint32_t V = d->header.vertex_count;
    dmc_status st;
    if ((uint64_t)V > (uint64_t)DMC_VALUES_PER_BYTE * (n + 16))
        return dmc_fail(err, DMC_ERROR_FORMAT, "PERM: %u vertices cannot fit in %zu bytes", V, n);
    d->original_index = dmc_alloc_array(&d->alloc, (size_t)V + 1, sizeof(uint32_t));
    if (!d->original_index)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the vertex order");
    st = dmc_permutation_decode(&d->alloc, p, n, V, d->predictors, d->original_index, err);
    if (st != DMC_OK)
        return st;
    if (d->header.mode == 0) { /* mode 0 needed them for PERM alone */
        dmc_free(&d->alloc, d->predictors);
        d->predictors = NULL;
    }
    d->stage = after_vertex_order(d);
    return DMC_OK;
}

/* ANCH: the Laplacian's anchors (anchors.c); mode 0 only. */
static dmc_status decode_anch(dmc_decoder *d, const uint8_t *p, size_t n, dmc_error *err)
{
    uint32_t N = d->header.anchor_count;
    if ((uint64_t)N > (uint64_t)DMC_VALUES_PER_BYTE * (n + 16))
        return dmc_fail(err, DMC_ERROR_FORMAT, "ANCH: %u anchors cannot fit in %zu bytes", N, n);
    d->anchors = dmc_alloc_array(&d->alloc, (size_t)N + 1, sizeof(uint32_t));
    if (!d->anchors)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %u anchors", N);
    d->stage = STAGE_SEGMENTS;
    return dmc_anchors_decode(p, n, d->header.vertex_count, N, d->anchors, err);
}

/* The neighbour lists (and, in mode 0, the anchors): the feature contexts
 * use them in both modes. */
static dmc_status build_neighbours(dmc_decoder *d, dmc_error *err)
{
    dmc_status st = dmc_laplacian_build(&d->alloc, d->header.vertex_count, d->triangles, d->header.triangle_count,
                                        d->header.patch_vertices,
                                        d->anchors, d->header.mode == 0 ? d->header.anchor_count : 0, &d->lap, err);
    if (st == DMC_OK)
        d->have_neighbours = 1;
    return st;
}

/* A segment that makes the decoder factor must pay for it in coded bytes
 * (rule 5): checked after the symbolic analysis, before the numeric work. */
static dmc_status check_factor_paid(const dmc_decoder *d, size_t coded, const char *what, dmc_error *err)
{
    dmc_cholesky_info info;
    dmc_lap_factor_info(d->chol, &info);
    if ((uint64_t)coded + 16 < DMC_FACTOR_BYTES(info.flops))
        return dmc_fail(err, DMC_ERROR_FORMAT,
                        "SEGM %u: %s (%llu flops) needs at least %llu coded bytes, the segment has %zu",
                        d->next_segment, what, (unsigned long long)info.flops,
                        (unsigned long long)DMC_FACTOR_BYTES(info.flops) - 16, coded);
    return DMC_OK;
}

/* The Tutte factor, by the first segment with basis vectors (coded bytes). */
static dmc_status build_solver(dmc_decoder *d, size_t coded, dmc_error *err)
{
    dmc_status st = d->have_neighbours ? DMC_OK : build_neighbours(d, err);
    if (st != DMC_OK)
        return st;
    st = dmc_laplacian_factor(&d->alloc, &d->lap, DMC_FACTOR_SYMBOLIC, &d->chol, err);
    if (st == DMC_OK)
        st = check_factor_paid(d, coded, "the Laplacian's factorisation", err);
    if (st == DMC_OK)
        st = dmc_laplacian_refactor(&d->alloc, &d->lap, d->chol, err);
    if (st == DMC_OK)
        d->have_solver = 1;
    return st;
}

/* ---- segments ----------------------------------------------------------------- */

/* Row i's step: the segment's, scaled by its vertex's exponent (anchor row
 * k belongs to anchor vertex k) when the segment has them. */
static double row_step(const dmc_decoder *d, const int32_t *exps, double step, size_t row)
{
    uint32_t V = d->header.vertex_count;
    if (!exps)
        return step;
    return step * dmc_step_scale(exps[row < V ? row : d->lap.anchors[row - V]]);
}

/* Solves local columns [l0, l1) of a chunk's q (stride K) with the factor
 * chol of lap's normal matrix into features (local column l at l V). */
static dmc_status solve_columns(dmc_decoder *d, const dmc_laplacian *lap, dmc_lap_factor *chol, const int32_t *q,
                                uint32_t K, uint32_t l0, uint32_t l1, float *features, dmc_error *err)
{
    if (l0 >= l1)
        return DMC_OK;
    return dmc_laplacian_solve_columns(&d->alloc, lap, chol, q, K, l0, l1, d->open->steps, features, err);
}

/* Mode 0, geometry columns C: once the first C basis vectors are solved
 * with the Tutte Laplacian, the segment's first frame is rebuilt from them
 * (dmc_stage_frame) and the rest are solved with the geometric weights of
 * that frame (FORMAT.md, "Geometric weights"), kept for the segment's
 * later chunks. */
static dmc_status geometric_stage(dmc_decoder *d, const segment *s, dmc_error *err)
{
    open_segment *o = d->open;
    uint32_t V = d->header.vertex_count;
    dmc_laplacian geo;
    float *frame;
    dmc_status st = check_factor_paid(d, o->coded, "the geometric weights' factorisation", err);
    if (st != DMC_OK)
        return st;
    frame = dmc_alloc_array(&d->alloc, (size_t)V * 3 + 1, sizeof *frame);
    if (!frame)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the geometry frame");
    dmc_stage_frame(s->mean, s->basis, s->features, V, s->frame_count, s->basis_stride, o->geometry_columns, frame);
    st = dmc_geometric_weights(&d->alloc, &d->lap, d->triangles, d->header.triangle_count, frame, o->blend,
                               o->prior, &o->geo_weights, err);
    dmc_free(&d->alloc, frame);
    if (st != DMC_OK)
        return st;
    geo = d->lap;
    geo.weights = o->geo_weights;
    st = d->geo_chol ? dmc_laplacian_refactor(&d->alloc, &geo, d->geo_chol, err)
                     : dmc_laplacian_factor(&d->alloc, &geo, DMC_FACTOR_NUMERIC, &d->geo_chol, err);
    if (st == DMC_ERROR_BAD_DATA) /* the encoder checks this, so the file is corrupt */
        st = dmc_fail(err, DMC_ERROR_FORMAT, "SEGM %u: the normal matrix of the geometric weights is not "
                      "positive definite", d->next_segment);
    return st;
}

/* Mode 0: basis vectors [first, first + K) from a chunk's q; with geometry
 * columns C, those before C with the Tutte Laplacian, the others with the
 * geometric weights. */
static dmc_status solve_laplacian(dmc_decoder *d, segment *s, const int32_t *q, uint32_t first, uint32_t K,
                                  dmc_error *err)
{
    open_segment *o = d->open;
    uint32_t C = o->geometry_columns, last = first + K, tutte_end = C == 0 || last < C ? last : C;
    float *features = s->features + (size_t)first * d->header.vertex_count;
    dmc_laplacian geo;
    dmc_status st = DMC_OK;
    if (first < tutte_end)
        st = solve_columns(d, &d->lap, d->chol, q, K, 0, tutte_end - first, features, err);
    if (st != DMC_OK || C == 0 || last <= C)
        return st;
    if (!o->geo_weights)
        st = geometric_stage(d, s, err);
    if (st != DMC_OK)
        return st;
    geo = d->lap;
    geo.weights = o->geo_weights;
    return solve_columns(d, &geo, d->geo_chol, q, K, (first > C ? first : C) - first, K, features, err);
}

/* Mode 1: each vertex's features are its parallelogram's prediction (from
 * decoded vertices) plus the decoded residual; roots and unused vertices
 * are predicted by the vertex before them. Each basis vector on its own. */
static dmc_status solve_coddyc(dmc_decoder *d, segment *s, const int32_t *q, uint32_t first, uint32_t K,
                               dmc_error *err)
{
    uint32_t V = d->header.vertex_count;
    double *rec = dmc_alloc_array(&d->alloc, (size_t)V * K + 1, sizeof *rec);
    if (!rec)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the features");
    dmc_coddyc_features(d->predictors, q, d->open->steps, V, K, rec, s->features + (size_t)first * V);
    dmc_free(&d->alloc, rec);
    return DMC_OK;
}

static int valid_step(double s)
{
    return isfinite(s) && s > 0.0;
}

/* The largest magnitude of n floats at the given stride; infinity if one
 * is not finite. */
static double max_magnitude(const float *x, size_t n, size_t stride)
{
    double m = 0.0;
    size_t i;
    for (i = 0; i < n; i++) {
        double a = fabs((double)x[i * stride]);
        if (!(a <= FLT_MAX))
            return HUGE_VAL;
        if (a > m)
            m = a;
    }
    return m;
}

/* Finite output or an error: the dequantised mean, basis and features are
 * finite floats, and no partial sum of a position (the mean plus the
 * products in ascending j) can leave float's range: per axis, max |mean| +
 * sum over j of max |features_j| x max |basis_j| stays below FLT_MAX / 2
 * (FORMAT.md, "Limits"), checked as the basis vectors arrive. A file whose
 * steps are absurd fails here instead of decoding to Inf or NaN. */
static dmc_status check_mean(dmc_decoder *d, const segment *s, dmc_error *err)
{
    uint32_t F = s->frame_count, a;
    for (a = 0; a < 3; a++) {
        d->open->bound[a] = max_magnitude(s->mean + (size_t)a * F, F, 1);
        if (d->open->bound[a] == HUGE_VAL)
            return dmc_fail(err, DMC_ERROR_FORMAT, "SEGM %u: the mean leaves float's range (mean_step %g)",
                            d->next_segment, d->open->mean_step);
    }
    return DMC_OK;
}

static dmc_status check_columns(dmc_decoder *d, const segment *s, uint32_t c0, uint32_t c1, dmc_error *err)
{
    open_segment *o = d->open;
    uint32_t V = d->header.vertex_count, F = s->frame_count, a, j;
    for (j = c0; j < c1; j++) {
        double f = max_magnitude(s->features + (size_t)j * V, V, 1);
        if (f == HUGE_VAL)
            return dmc_fail(err, DMC_ERROR_FORMAT,
                            "SEGM %u: basis vector %u's features leave float's range (feature_step %g)",
                            d->next_segment, j, o->feature_step);
        for (a = 0; a < 3; a++) {
            double b = max_magnitude(s->basis + (size_t)a * F * s->basis_stride + j, F, s->basis_stride);
            if (b == HUGE_VAL)
                return dmc_fail(err, DMC_ERROR_FORMAT, "SEGM %u: the basis leaves float's range (basis_step %g)",
                                d->next_segment, o->basis_step);
            o->bound[a] += f * b;
            if (!(o->bound[a] < FLT_MAX / 2))
                return dmc_fail(err, DMC_ERROR_FORMAT,
                                "SEGM %u: its positions would leave float's range (|%c| up to %g; steps %g, %g, %g)",
                                d->next_segment, "xyz"[a], o->bound[a], o->mean_step, o->basis_step,
                                o->feature_step);
        }
    }
    return DMC_OK;
}

/* Room for `need` basis vectors in the segment's basis (3F rows of
 * basis_stride floats) and features (V floats each): capacities double, up
 * to B, so that each arriving chunk costs a copy at most amortised. */
static dmc_status grow_columns(dmc_decoder *d, segment *s, uint32_t need, dmc_error *err)
{
    uint32_t V = d->header.vertex_count, F = s->frame_count, cap = s->basis_stride, r;
    float *basis, *features;
    if (need <= cap)
        return DMC_OK;
    cap = cap > s->basis_count / 2 ? s->basis_count : 2 * cap;
    if (cap < need)
        cap = need;
    basis = dmc_alloc_array(&d->alloc, (size_t)3 * F * cap + 1, sizeof *basis);
    features = dmc_alloc_array(&d->alloc, (size_t)V * cap + 1, sizeof *features);
    if (!basis || !features) {
        dmc_free(&d->alloc, basis);
        dmc_free(&d->alloc, features);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for segment %u's %u basis vectors",
                        d->next_segment, need);
    }
    for (r = 0; r < 3 * F && s->ready; r++)
        memcpy(basis + (size_t)r * cap, s->basis + (size_t)r * s->basis_stride, s->ready * sizeof *basis);
    if (s->ready)
        memcpy(features, s->features, (size_t)V * s->ready * sizeof *features);
    dmc_free(&d->alloc, s->basis);
    dmc_free(&d->alloc, s->features);
    s->basis = basis;
    s->features = features;
    s->basis_stride = cap;
    return DMC_OK;
}

/* Decodes the next K basis vectors of the open segment (each vector's
 * basis values, then its feature column) from a chunk's coded stream,
 * solves for their features and checks their range. */
static dmc_status decode_columns(dmc_decoder *d, segment *s, dmc_rc_decoder *rc, uint32_t K, dmc_error *err)
{
    open_segment *o = d->open;
    uint32_t V = d->header.vertex_count, N = o->coder.anchor_count, F = s->frame_count, first = s->ready, j;
    int32_t *q = NULL, *scratch = NULL;
    dmc_neighbours nb;
    dmc_status st;
    if (K == 0)
        return DMC_OK;
    st = grow_columns(d, s, first + K, err);
    if (st != DMC_OK)
        return st;
    q = dmc_alloc_array(&d->alloc, ((size_t)V + N) * K + 1, sizeof *q);
    scratch = dmc_alloc_array(&d->alloc, (size_t)3 * F + 1, sizeof *scratch);
    if (!q || !scratch) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for segment %u", d->next_segment);
        goto done;
    }
    nb.offsets = d->lap.offsets;
    nb.neighbours = d->lap.neighbours;
    for (j = 0; j < K && !rc->error; j++) {
        dmc_basis_decode_vector(rc, &o->basis_models, F, o->basis_step, (o->flags & DMC_SEGM_BASIS_STEPS) != 0,
                                scratch, s->basis + first + j, s->basis_stride);
        if (!rc->error)
            dmc_features_decode_column(rc, &o->coder, q, K, j, &nb);
    }
    if (rc->error) {
        st = dmc_fail(err, DMC_ERROR_FORMAT, "SEGM %u: the coded data of basis vectors %u..%u is corrupt",
                      d->next_segment, first, first + K - 1);
        goto done;
    }
    st = d->header.mode == 1 ? solve_coddyc(d, s, q, first, K, err) : solve_laplacian(d, s, q, first, K, err);
    if (st == DMC_OK)
        st = check_columns(d, s, first, first + K, err);
    if (st == DMC_OK)
        s->ready += K;
done:
    dmc_free(&d->alloc, q);
    dmc_free(&d->alloc, scratch);
    return st;
}

static void close_segment(dmc_decoder *d)
{
    open_segment *o = d->open;
    if (!o)
        return;
    dmc_feature_coder_free(&d->alloc, &o->coder);
    dmc_free(&d->alloc, o->exps);
    dmc_free(&d->alloc, o->steps);
    dmc_free(&d->alloc, o->geo_weights);
    dmc_free(&d->alloc, o);
    d->open = NULL;
}

/* After a chunk: a segment with all its basis vectors is complete. */
static void after_chunk(dmc_decoder *d, segment *s)
{
    if (s->ready < s->basis_count)
        return;
    close_segment(d);
    d->next_frame += s->frame_count;
    d->next_segment++;
    if (d->next_segment == d->header.segment_count)
        d->stage = STAGE_END;
}

/* The row steps, the coder's state and (mode 0) the factor, for a segment
 * with basis vectors. */
static dmc_status open_columns(dmc_decoder *d, size_t coded, dmc_error *err)
{
    open_segment *o = d->open;
    uint32_t V = d->header.vertex_count, N = d->header.mode == 1 ? 0 : d->header.anchor_count;
    dmc_status st = DMC_OK;
    if (d->header.mode == 0 && !d->have_solver)
        st = build_solver(d, coded, err);
    if (st == DMC_OK && !d->have_neighbours)
        st = build_neighbours(d, err);
    if (st == DMC_OK)
        st = dmc_feature_coder_init(&d->alloc, &o->coder, V, N, err);
    if (st != DMC_OK)
        return st;
    o->steps = dmc_alloc_array(&d->alloc, (size_t)V + N + 1, sizeof *o->steps);
    if (!o->steps)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the feature steps");
    dmc_basis_models_init(&o->basis_models);
    return DMC_OK;
}

static dmc_status grow_segment_table(dmc_decoder *d, dmc_error *err)
{
    /* the table grows with the segments that arrive, not with the count
     * the header claims */
    uint32_t cap = d->segment_capacity ? 2 * d->segment_capacity : 8;
    segment *grown;
    if (d->next_segment < d->segment_capacity)
        return DMC_OK;
    grown = dmc_alloc_zeroed(&d->alloc, cap, sizeof *grown);
    if (!grown)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the segment table");
    if (d->segments)
        memcpy(grown, d->segments, d->next_segment * sizeof *grown);
    dmc_free(&d->alloc, d->segments);
    d->segments = grown;
    d->segment_capacity = cap;
    return DMC_OK;
}

/* The values a chunk claims against its coded bytes (Limits, rule 1). */
static int values_fit(uint64_t values, size_t coded)
{
    return values <= (uint64_t)DMC_VALUES_PER_BYTE * (coded + 16);
}

/* Checks SEGM's fixed part; the segment's first fields go to s. */
/* A segment's frames (SEGM or FAMC): they continue at the next frame,
 * and the last segment ends at the animation's last. */
static dmc_status check_frames(const dmc_decoder *d, const char *chunk, uint32_t first, uint32_t F, dmc_error *err)
{
    const dmc_header *h = &d->header;
    if (first != d->next_frame || F == 0 || F > h->frame_count - d->next_frame)
        return dmc_fail(err, DMC_ERROR_FORMAT, "%s %u: frames %u..+%u do not continue at frame %u of %u", chunk,
                        d->next_segment, first, F, d->next_frame, h->frame_count);
    if (d->next_segment + 1 == h->segment_count && d->next_frame + F != h->frame_count)
        return dmc_fail(err, DMC_ERROR_FORMAT, "the last segment ends at frame %u of %u", d->next_frame + F,
                        h->frame_count);
    return DMC_OK;
}

static dmc_status check_segm_fields(dmc_decoder *d, const segment *s, uint32_t K0, size_t coded, dmc_error *err)
{
    const dmc_header *h = &d->header;
    open_segment *o = d->open;
    uint32_t V = h->vertex_count, N = h->mode == 1 ? 0 : h->anchor_count, F = s->frame_count, B = s->basis_count;
    uint32_t flags = o->flags;
    dmc_status st = check_frames(d, "SEGM", s->first_frame, F, err);
    if (st != DMC_OK)
        return st;
    if (flags & ~(uint32_t)DMC_SEGM_KNOWN_FLAGS)
        return dmc_fail(err, DMC_ERROR_FORMAT, "SEGM %u: unknown flags 0x%x", d->next_segment, (unsigned)flags);
    if (o->geometry_columns > 0 && (h->mode != 0 || o->geometry_columns >= B))
        return dmc_fail(err, DMC_ERROR_FORMAT, "SEGM %u: %u geometry columns for %u basis vectors in mode %u "
                        "(mode 0 only, fewer than the basis vectors)", d->next_segment, o->geometry_columns, B,
                        h->mode);
    if (o->geometry_columns == 0 && (o->blend != 0 || o->prior != 0))
        return dmc_fail(err, DMC_ERROR_FORMAT, "SEGM %u: a blend or prior without geometry columns",
                        d->next_segment);
    if (B > 3 * F || B > V)
        return dmc_fail(err, DMC_ERROR_FORMAT, "SEGM %u: %u basis vectors for %u frames of %u vertices",
                        d->next_segment, B, F, V);
    if (B > 0 ? K0 == 0 || K0 > B : K0 != 0)
        return dmc_fail(err, DMC_ERROR_FORMAT, "SEGM %u: %u of its %u basis vectors in the chunk (1 .. B, or 0 "
                        "when B = 0)", d->next_segment, K0, B);
    if (!valid_step(o->mean_step) || !valid_step(o->basis_step) || !valid_step(o->feature_step))
        return dmc_fail(err, DMC_ERROR_FORMAT, "SEGM %u: quantisation steps must be finite and positive", d->next_segment);
    if (!values_fit((uint64_t)3 * F + ((flags & DMC_SEGM_VERTEX_STEPS) ? V : 0) +
                        (uint64_t)K0 * (3 * (uint64_t)F + V + N), coded))
        return dmc_fail(err, DMC_ERROR_FORMAT, "SEGM %u: %u frames x %u basis vectors cannot fit in %zu bytes",
                        d->next_segment, F, K0, coded);
    return DMC_OK;
}

/* SEGM: a segment's fixed part, its mean, step exponents and first basis
 * vectors; PART chunks bring the rest. */
static dmc_status decode_segm(dmc_decoder *d, const uint8_t *p, size_t n, dmc_error *err)
{
    const dmc_header *h = &d->header;
    open_segment *o;
    uint32_t V = h->vertex_count, K0, i;
    segment *s;
    size_t coded;
    dmc_reader r;
    dmc_rc_decoder rc;
    dmc_status st;

    if (n < DMC_SEGM_FIXED_SIZE)
        return dmc_fail(err, DMC_ERROR_FORMAT, "SEGM %u: %zu bytes, shorter than its fixed part",
                        d->next_segment, n);
    st = grow_segment_table(d, err);
    if (st != DMC_OK)
        return st;
    s = &d->segments[d->next_segment];
    o = d->open = dmc_alloc_zeroed(&d->alloc, 1, sizeof *o);
    if (!o)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for segment %u", d->next_segment);
    dmc_reader_init(&r, p, n);
    s->first_frame = dmc_read_u32(&r);
    s->frame_count = dmc_read_u32(&r);
    s->basis_count = dmc_read_u32(&r);
    o->flags = dmc_read_u32(&r);
    o->mean_step = dmc_read_f64(&r);
    o->basis_step = dmc_read_f64(&r);
    o->feature_step = dmc_read_f64(&r);
    K0 = dmc_read_u32(&r);
    o->geometry_columns = (o->flags >> DMC_SEGM_GEOMETRY_SHIFT) & DMC_SEGM_GEOMETRY_MASK;
    o->blend = (o->flags >> DMC_SEGM_BLEND_SHIFT) & DMC_SEGM_BLEND_MASK;
    o->prior = (o->flags >> DMC_SEGM_PRIOR_SHIFT) & DMC_SEGM_PRIOR_MASK;
    coded = n - DMC_SEGM_FIXED_SIZE;
    o->coded = coded;
    st = check_segm_fields(d, s, K0, coded, err);
    if (st == DMC_OK && s->basis_count > 0)
        st = open_columns(d, coded, err);
    if (st != DMC_OK)
        goto fail;
    s->mean = dmc_alloc_array(&d->alloc, (size_t)3 * s->frame_count, sizeof(float));
    if (o->flags & DMC_SEGM_VERTEX_STEPS)
        o->exps = dmc_alloc_array(&d->alloc, (size_t)V + 1, sizeof *o->exps);
    if (!s->mean || ((o->flags & DMC_SEGM_VERTEX_STEPS) && !o->exps)) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for segment %u", d->next_segment);
        goto fail;
    }
    dmc_rc_decoder_init(&rc, p + DMC_SEGM_FIXED_SIZE, coded);
    dmc_mean_decode(&d->alloc, &rc, s->frame_count, o->mean_step, s->mean);
    if (!rc.error && o->exps)
        dmc_step_exponents_decode(&rc, o->exps, V);
    if (rc.error == 2) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for segment %u", d->next_segment);
        goto fail;
    }
    if (rc.error) {
        st = dmc_fail(err, DMC_ERROR_FORMAT, "SEGM %u: the coded mean or step exponents are corrupt",
                      d->next_segment);
        goto fail;
    }
    if (o->steps)
        for (i = 0; i < V + o->coder.anchor_count; i++)
            o->steps[i] = row_step(d, o->exps, o->feature_step, i);
    st = check_mean(d, s, err);
    if (st == DMC_OK)
        st = decode_columns(d, s, &rc, K0, err);
    if (st != DMC_OK)
        goto fail;
    s->decoded = 1;
    after_chunk(d, s);
    return DMC_OK;
fail:
    close_segment(d);
    free_segment(d, s);
    return st;
}

/* PART: the next basis vectors of the open segment. */
static dmc_status decode_part(dmc_decoder *d, const uint8_t *p, size_t n, dmc_error *err)
{
    const dmc_header *h = &d->header;
    segment *s = &d->segments[d->next_segment];
    uint32_t first, K, V = h->vertex_count, N = d->open->coder.anchor_count;
    size_t coded;
    dmc_reader r;
    dmc_rc_decoder rc;
    dmc_status st;
    if (n < DMC_PART_FIXED_SIZE)
        return dmc_fail(err, DMC_ERROR_FORMAT, "PART of segment %u: %zu bytes, shorter than its fixed part",
                        d->next_segment, n);
    dmc_reader_init(&r, p, n);
    first = dmc_read_u32(&r);
    K = dmc_read_u32(&r);
    coded = n - DMC_PART_FIXED_SIZE;
    if (first != s->ready || K == 0 || K > s->basis_count - s->ready)
        return dmc_fail(err, DMC_ERROR_FORMAT, "PART of segment %u: basis vectors %u..+%u, but %u of %u are decoded",
                        d->next_segment, first, K, s->ready, s->basis_count);
    if (!values_fit((uint64_t)K * (3 * (uint64_t)s->frame_count + V + N), coded))
        return dmc_fail(err, DMC_ERROR_FORMAT, "PART of segment %u: %u basis vectors cannot fit in %zu bytes",
                        d->next_segment, K, coded);
    d->open->coded += coded;
    dmc_rc_decoder_init(&rc, p + DMC_PART_FIXED_SIZE, coded);
    st = decode_columns(d, s, &rc, K, err);
    if (st != DMC_OK)
        return st;
    after_chunk(d, s);
    return DMC_OK;
}

#ifndef DMC_NO_FAMC
/* FAMC (mode 2): a whole segment, its first frame and then the FAMC stream
 * (famc_stream.h), which pays for what it claims (rules 1 and 5) before
 * anything is allocated; the positions follow from the decoded symbols. */
static dmc_status decode_famc(dmc_decoder *d, const uint8_t *p, size_t n, dmc_error *err)
{
    const dmc_header *h = &d->header;
    dmc_famc_mesh mesh;
    dmc_famc_decoded *dec = NULL;
    uint32_t first, F;
    segment *s;
    dmc_status st;
    if (n < DMC_FAMC_FIXED_SIZE + DMC_FAMC_HEADER_BYTES)
        return dmc_fail(err, DMC_ERROR_FORMAT, "FAMC %u: %zu bytes, shorter than its fixed part and stream header",
                        d->next_segment, n);
    first = dmc_load_le32(p);
    F = dmc_load_le32(p + DMC_FAMC_FIXED_SIZE + 8); /* the stream header's frame count */
    st = check_frames(d, "FAMC", first, F, err);
    if (st == DMC_OK)
        st = grow_segment_table(d, err);
    if (st != DMC_OK)
        return st;
    mesh.vertex_count = h->vertex_count;
    mesh.triangles = d->triangles;
    mesh.triangle_count = h->triangle_count;
    mesh.predictors = d->predictors;
    st = dmc_famc_stream_decode(p + DMC_FAMC_FIXED_SIZE, n - DMC_FAMC_FIXED_SIZE, &mesh, &d->alloc.a, &dec, err);
    if (st != DMC_OK)
        return st;
    s = &d->segments[d->next_segment];
    memset(s, 0, sizeof *s);
    s->first_frame = first;
    s->frame_count = F;
    /* the stream paid for its 3 F V residuals, as many values as positions */
    s->positions = dmc_alloc_array(&d->alloc, (size_t)F * h->vertex_count * 3, sizeof *s->positions);
    if (!s->positions)
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for segment %u", d->next_segment);
    if (st == DMC_OK)
        st = dmc_famc_reconstruct(&dec->symbols, &d->alloc, s->positions, err);
    dmc_famc_decoded_destroy(dec);
    if (st != DMC_OK) {
        free_segment(d, s);
        return st;
    }
    s->decoded = 1;
    after_chunk(d, s);
    return DMC_OK;
}
#endif

/* ---- the event loop --------------------------------------------------------------- */

static int is_optional_tag(uint32_t tag)
{
    /* lower-case first letter: a chunk a decoder may skip (FORMAT.md) */
    return (tag & 0xFFu) >= 'a' && (tag & 0xFFu) <= 'z';
}

dmc_status dmc_decoder_next(dmc_decoder *d, dmc_event *ev, dmc_error *err)
{
    dmc_error local = {0};
    if (!err)
        err = &local; /* the message is kept for later calls even so */
    if (!d || !ev)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_decoder_next: NULL argument");
    ev->type = DMC_EVENT_NEED_DATA;
    ev->segment = 0;
    if (d->error)
        return report_stuck(d, err);
    for (;;) {
        const uint8_t *p = d->buffer ? d->buffer + d->start : NULL; /* no arithmetic on NULL */
        size_t avail = d->size - d->start;
        uint32_t tag, len, crc;
        dmc_status st = DMC_OK;

        if (d->stage == STAGE_SEGMENTS && !d->header_reported) {
            /* the vertex map came before CONN; it needs CONN's triangles */
            if (d->vmap_raw) {
                dmc_status st = dmc_vmap_decode(&d->alloc, d->vmap_raw, d->vmap_raw_size, d->header.vertex_count,
                                                d->triangles, d->header.triangle_count, &d->vmap, err);
                dmc_free(&d->alloc, d->vmap_raw);
                d->vmap_raw = NULL;
                if (st != DMC_OK)
                    return stick(d, st, err);
            }
            d->header_reported = 1;
            ev->type = DMC_EVENT_HEADER;
            return DMC_OK;
        }
        if (d->stage == STAGE_END) {
            if (avail > 0)
                return stick(d, dmc_fail(err, DMC_ERROR_FORMAT, "%zu bytes after the last segment", avail), err);
            if (!d->finished)
                return DMC_OK; /* NEED_DATA until the caller finishes, then END */
            ev->type = DMC_EVENT_END;
            return DMC_OK;
        }
        if (d->stage == STAGE_SIGNATURE) {
            if (avail < DMC_SIGNATURE_SIZE)
                goto need;
            if (memcmp(p, dmc_signature, sizeof dmc_signature) != 0)
                return stick(d, dmc_fail(err, DMC_ERROR_FORMAT, "not a .dmc file (no signature)"), err);
            if (p[4] != DMC_FORMAT_MAJOR || p[5] != 0)
                return stick(d, dmc_fail(err, DMC_ERROR_UNSUPPORTED, "format version %u.%u is not supported (this decoder reads %d.x)",
                                         p[4] | (p[5] << 8), p[6] | (p[7] << 8), DMC_FORMAT_MAJOR), err);
            d->start += DMC_SIGNATURE_SIZE;
            d->stage = STAGE_HEAD;
            continue;
        }
        if (avail < 8)
            goto need;
        tag = dmc_load_le32(p);
        len = dmc_load_le32(p + 4);
        if (len > DMC_MAX_CHUNK_PAYLOAD)
            return stick(d, dmc_fail(err, DMC_ERROR_FORMAT, "chunk of %u bytes is larger than the limit", len), err);
        if (avail < (size_t)len + DMC_CHUNK_OVERHEAD)
            goto need;
        crc = dmc_load_le32(p + 8 + len);
#ifdef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
        /* fuzz builds accept any CRC, so that mutations reach the chunks */
        crc = dmc_crc32(0, p, 8 + (size_t)len);
#endif
        if (dmc_crc32(0, p, 8 + (size_t)len) != crc)
            return stick(d, dmc_fail(err, DMC_ERROR_FORMAT, "CRC mismatch in chunk %.4s at byte %llu",
                                     (const char *)p, (unsigned long long)(d->dropped + d->start)), err);
        d->start += (size_t)len + DMC_CHUNK_OVERHEAD;
        if (tag == DMC_TAG_VMAP && d->stage == STAGE_CONN && !d->vmap_seen) {
            /* kept (its bytes are received, so the copy is bounded by them)
             * and decoded once CONN has given the triangles */
            d->vmap_seen = 1;
            d->vmap_raw = dmc_alloc_array(&d->alloc, (size_t)len + 1, 1);
            if (!d->vmap_raw)
                return stick(d, dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the vmap chunk"), err);
            memcpy(d->vmap_raw, p + 8, len);
            d->vmap_raw_size = len;
            continue;
        }
        if (is_optional_tag(tag))
            continue;
        if (d->stage == STAGE_HEAD && tag == DMC_TAG_HEAD)
            st = decode_head(d, p + 8, len, err);
        else if (d->stage == STAGE_CONN && tag == DMC_TAG_CONN)
            st = decode_conn(d, p + 8, len, err);
        else if (d->stage == STAGE_PERM && tag == DMC_TAG_PERM)
            st = decode_perm(d, p + 8, len, err);
        else if (d->stage == STAGE_ANCH && tag == DMC_TAG_ANCH)
            st = decode_anch(d, p + 8, len, err);
#ifndef DMC_NO_FAMC
        else if (d->stage == STAGE_SEGMENTS && d->header.mode == DMC_MODE_FAMC && tag == DMC_TAG_FAMC) {
            uint32_t index = d->next_segment;
            st = decode_famc(d, p + 8, len, err);
            if (st == DMC_OK) {
                ev->type = DMC_EVENT_SEGMENT;
                ev->segment = index;
                return DMC_OK;
            }
        }
#endif
        else if (d->stage == STAGE_SEGMENTS && d->header.mode != DMC_MODE_FAMC &&
                 (d->open ? tag == DMC_TAG_PART : tag == DMC_TAG_SEGM)) {
            uint32_t index = d->next_segment;
            st = tag == DMC_TAG_SEGM ? decode_segm(d, p + 8, len, err) : decode_part(d, p + 8, len, err);
            if (st == DMC_OK) {
                /* a preview until its last basis vector has arrived */
                ev->type = d->next_segment > index ? DMC_EVENT_SEGMENT : DMC_EVENT_PREVIEW;
                ev->segment = index;
                return DMC_OK;
            }
        } else if (d->stage == STAGE_SEGMENTS && d->open && tag == DMC_TAG_SEGM)
            st = dmc_fail(err, DMC_ERROR_FORMAT, "SEGM at byte %llu before segment %u's last PART (%u of %u basis "
                          "vectors)", (unsigned long long)(d->dropped + d->start - len - DMC_CHUNK_OVERHEAD),
                          d->next_segment, d->segments[d->next_segment].ready,
                          d->segments[d->next_segment].basis_count);
        else
            st = dmc_fail(err, DMC_ERROR_FORMAT, "unexpected chunk '%.4s' at byte %llu", (const char *)p,
                          (unsigned long long)(d->dropped + d->start - len - DMC_CHUNK_OVERHEAD));
        if (st != DMC_OK)
            return stick(d, st, err);
    }
need:
    if (d->finished)
        return stick(d, dmc_fail(err, DMC_ERROR_TRUNCATED, "the file ends early (%zu bytes into a chunk or signature)",
                                 d->size - d->start), err);
    return DMC_OK;
}

/* ---- access ----------------------------------------------------------------------- */

dmc_status dmc_decoder_info(const dmc_decoder *d, dmc_stream_info *info)
{
    if (!d || !info || !d->header_reported)
        return DMC_ERROR_INVALID_ARGUMENT;
    info->vertex_count = d->header.vertex_count;
    info->triangle_count = d->header.triangle_count;
    info->frame_count = d->header.frame_count;
    info->segment_count = d->header.segment_count;
    info->anchor_count = d->header.anchor_count;
    info->fps = d->header.fps;
    info->start_frame = d->header.start_frame;
    info->sampling = d->header.sampling;
    info->has_original_order = d->original_index != NULL;
    info->mode = d->header.mode;
    return DMC_OK;
}

const uint32_t *dmc_decoder_triangles(const dmc_decoder *d)
{
    return d && d->header_reported ? d->triangles : NULL;
}

const uint32_t *dmc_decoder_original_index(const dmc_decoder *d)
{
    return d ? d->original_index : NULL;
}

dmc_status dmc_decoder_vertex_map(const dmc_decoder *d, dmc_vertex_map *map)
{
    if (map)
        memset(map, 0, sizeof *map);
    if (!d || !map || !d->header_reported || !d->vmap.count)
        return DMC_ERROR_INVALID_ARGUMENT;
    map->vertex_count = d->vmap.count;
    map->original_order = d->vmap.ordered;
    map->source = d->vmap.source;
    map->triangles = d->vmap.triangles;
    map->texcoords = d->vmap.texcoords;
    return DMC_OK;
}

dmc_status dmc_decoder_segment(const dmc_decoder *d, uint32_t i, dmc_segment_view *view)
{
    const segment *s;
    if (!d || !view || !d->segments || i >= d->segment_capacity || !d->segments[i].decoded ||
        !(d->segments[i].mean || d->segments[i].positions))
        return DMC_ERROR_INVALID_ARGUMENT;
    s = &d->segments[i];
    view->first_frame = s->first_frame;
    view->frame_count = s->frame_count;
    view->basis_count = s->ready;
    view->mean = s->mean;
    view->basis = s->basis;
    view->features = s->features;
    view->basis_total = s->basis_count;
    view->basis_stride = s->basis_stride;
    view->positions = s->positions;
    return DMC_OK;
}

void dmc_decoder_release_segment(dmc_decoder *d, uint32_t i)
{
    /* a segment whose PART chunks are still to come is kept */
    if (d && d->segments && i < d->next_segment)
        free_segment(d, &d->segments[i]);
}

dmc_status dmc_decoder_frame_positions(const dmc_decoder *d, uint32_t frame, int original_order,
                                       float *out, dmc_error *err)
{
    const segment *s = NULL;
    uint32_t V, B, F, t, i;
    const uint32_t *map;
    if (!d || !out || !d->segments)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_decoder_frame_positions: no decoded segment");
    for (i = 0; i < d->next_segment + (d->open ? 1u : 0u); i++)
        if (d->segments[i].decoded && frame >= d->segments[i].first_frame &&
            frame - d->segments[i].first_frame < d->segments[i].frame_count)
            s = &d->segments[i];
    if (!s || !(s->mean || s->positions))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "frame %u: its segment is not decoded (or released)", frame);
    V = d->header.vertex_count;
    B = s->ready;
    F = s->frame_count;
    t = frame - s->first_frame;
    map = original_order ? d->original_index : NULL;
    if (s->positions) {
        const float *src = s->positions + (size_t)t * V * 3;
        if (!map) {
            memcpy(out, src, (size_t)V * 3 * sizeof *out);
        } else {
            for (i = 0; i < V; i++) {
                out[3 * (size_t)map[i]] = src[3 * (size_t)i];
                out[3 * (size_t)map[i] + 1] = src[3 * (size_t)i + 1];
                out[3 * (size_t)map[i] + 2] = src[3 * (size_t)i + 2];
            }
        }
        return DMC_OK;
    }
    dmc_segment_frame(s->mean, s->basis, s->features, V, F, B, s->basis_stride, t, map, out);
    return DMC_OK;
}

dmc_status dmc_decode(const uint8_t *data, size_t size, const dmc_allocator *allocator,
                      dmc_animation **out, dmc_error *err)
{
    dmc_decoder *d = NULL;
    dmc_animation *anim = NULL;
    dmc_event ev;
    dmc_status st;
    if (!out)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_decode: out is NULL");
    *out = NULL;
    st = dmc_decoder_create(allocator, &d, err);
    if (st == DMC_OK)
        st = dmc_decoder_push(d, data, size, err);
    dmc_decoder_finish(d);
    /* Decode every segment first: the output (12 V F bytes) is allocated
     * only once the whole file has shown that its counts are real. */
    while (st == DMC_OK) {
        st = dmc_decoder_next(d, &ev, err);
        if (st != DMC_OK || ev.type == DMC_EVENT_END)
            break;
        if (ev.type == DMC_EVENT_NEED_DATA)
            st = dmc_fail(err, DMC_ERROR_TRUNCATED, "the file ends early");
    }
    if (st == DMC_OK) {
        const dmc_header *h = &d->header;
        dmc_timing timing;
        size_t i, n = (size_t)h->triangle_count * 3;
        uint32_t *tris = d->triangles, s, f;
        st = dmc_animation_create(h->vertex_count, h->frame_count, allocator, &anim, err);
        /* triangles in the order the positions are written */
        if (st == DMC_OK && d->original_index) {
            tris = dmc_alloc_array(&d->alloc, n + 1, sizeof *tris);
            if (!tris)
                st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the triangles");
            else
                for (i = 0; i < n; i++)
                    tris[i] = d->original_index[d->triangles[i]];
        }
        if (st == DMC_OK)
            st = dmc_animation_set_triangles(anim, tris, h->triangle_count, err);
        if (tris != d->triangles)
            dmc_free(&d->alloc, tris);
        timing.fps = h->fps;
        timing.start_frame = h->start_frame;
        timing.sampling = h->sampling;
        if (st == DMC_OK)
            st = dmc_animation_set_timing(anim, timing, err);
        for (s = 0; s < d->next_segment && st == DMC_OK; s++) {
            const segment *seg = &d->segments[s];
            for (f = seg->first_frame; f < seg->first_frame + seg->frame_count && st == DMC_OK; f++)
                st = dmc_decoder_frame_positions(d, f, 1, anim->positions + (size_t)f * anim->vertex_count * 3, err);
            dmc_decoder_release_segment(d, s);
        }
    }
    dmc_decoder_destroy(d);
    if (st != DMC_OK) {
        dmc_animation_destroy(anim);
        return st;
    }
    *out = anim;
    return DMC_OK;
}
