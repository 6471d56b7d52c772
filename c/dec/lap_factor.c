/*
 * lap_factor.c - the factor of a Laplacian's normal matrix and its solve
 * (laplacian.h). Without patches one Cholesky factor of the whole matrix.
 * With patches each patch's rows and columns make a Laplacian of their own
 * (its in-patch neighbours, renumbered, with the weights of the full rows),
 * factored apart; a solve goes patch by patch, each row's neighbours in
 * earlier patches moved to the right-hand side with their solved values,
 * so the error stays continuous across the seams (FORMAT.md "Patches").
 */
#include "laplacian.h"

#include <string.h>

/* The small web decoder (DMC_NO_PATCHES) refuses files with patches at
 * HEAD, so its factors never have any and the code for them goes. */
#ifdef DMC_NO_PATCHES
#define PATCHES(f) 0u
#else
#define PATCHES(f) ((f)->patches)
#endif

struct dmc_lap_factor {
    const dmc_alloc *alloc;
    uint32_t patches;        /* 0: one factor of the whole matrix */
    dmc_cholesky **chol;     /* one per patch (one without patches) */
    /* with patches: */
    uint32_t *start;         /* patch p's vertices: member[start[p] .. start[p + 1]) */
    uint32_t *member;        /* ascending within each patch */
    uint32_t *anchor_start;  /* patch p's anchors: anchor_row[anchor_start[p] ..) */
    uint32_t *anchor_row;    /* indices into lap->anchors, ascending */
    dmc_laplacian *sub;      /* per patch: local vertices, in-patch neighbours, local anchors */
    uint32_t *sub_offsets;   /* the subs' CSRs and anchors, packed */
    uint32_t *sub_neighbours;
    uint32_t *sub_anchors;
    double *sub_weights;     /* the full rows' weights of the in-patch entries */
    uint32_t *sub_entry;     /* the full row's entry of each in-patch entry */
};

void dmc_lap_factor_destroy(dmc_lap_factor *f)
{
    uint32_t p, n;
    if (!f)
        return;
    n = PATCHES(f) ? f->patches : 1;
    if (f->chol)
        for (p = 0; p < n; p++)
            dmc_cholesky_destroy(f->chol[p]);
    dmc_free(f->alloc, f->chol);
#ifndef DMC_NO_PATCHES
    dmc_free(f->alloc, f->start);
    dmc_free(f->alloc, f->member);
    dmc_free(f->alloc, f->anchor_start);
    dmc_free(f->alloc, f->anchor_row);
    dmc_free(f->alloc, f->sub);
    dmc_free(f->alloc, f->sub_offsets);
    dmc_free(f->alloc, f->sub_neighbours);
    dmc_free(f->alloc, f->sub_anchors);
    dmc_free(f->alloc, f->sub_weights);
    dmc_free(f->alloc, f->sub_entry);
#endif
    dmc_free(f->alloc, f);
}

void dmc_lap_factor_info(const dmc_lap_factor *f, dmc_cholesky_info *info)
{
#ifndef DMC_NO_PATCHES
    uint32_t p;
    dmc_cholesky_info one;
    if (f->patches) {
        memset(info, 0, sizeof *info);
        for (p = 0; p < f->patches; p++) {
            dmc_cholesky_get_info(f->chol[p], &one);
            info->n += one.n;
            info->supernodes += one.supernodes;
            info->nnz_a += one.nnz_a;
            info->nnz_l += one.nnz_l;
            info->stored += one.stored;
            info->flops += one.flops;
            info->dense += one.dense;
            info->ordering = one.ordering;
        }
        return;
    }
#endif
    dmc_cholesky_get_info(f->chol[0], info);
}

/* The weight of entry k of vertex v's full row: lap->weights', or
 * Tutte's 1 / deg(v) (as dmc_laplacian_apply takes it). */
static double row_weight(const dmc_laplacian *lap, uint32_t v, uint32_t k)
{
    return lap->weights ? lap->weights[k] : 1.0 / (double)(lap->offsets[v + 1] - lap->offsets[v]);
}

#ifndef DMC_NO_PATCHES
/* The sub-Laplacians' weights: their full rows'. */
static void sub_weights(dmc_lap_factor *f, const dmc_laplacian *lap)
{
    uint32_t p, i, k;
    for (p = 0; p < f->patches; p++) {
        const dmc_laplacian *s = &f->sub[p];
        size_t base = (size_t)(s->neighbours - f->sub_neighbours);
        for (i = 0; i < s->vertex_count; i++)
            for (k = s->offsets[i]; k < s->offsets[i + 1]; k++)
                f->sub_weights[base + k] = row_weight(lap, f->member[f->start[p] + i], f->sub_entry[base + k]);
    }
}

/* The patches' vertex lists, anchor lists and sub-Laplacians. */
static dmc_status build_patches(dmc_lap_factor *f, const dmc_laplacian *lap, dmc_error *err)
{
    const dmc_alloc *alloc = f->alloc;
    uint32_t V = lap->vertex_count, P = lap->patch_count, N = lap->anchor_count, v, p, k, r;
    uint32_t *local = NULL, *fill = NULL;
    size_t entries = 0, at;
    f->start = dmc_alloc_zeroed(alloc, (size_t)P + 1, sizeof *f->start);
    f->member = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *f->member);
    f->anchor_start = dmc_alloc_zeroed(alloc, (size_t)P + 1, sizeof *f->anchor_start);
    f->anchor_row = dmc_alloc_array(alloc, (size_t)N + 1, sizeof *f->anchor_row);
    f->sub = dmc_alloc_zeroed(alloc, P, sizeof *f->sub);
    f->sub_offsets = dmc_alloc_array(alloc, (size_t)V + P, sizeof *f->sub_offsets);
    f->sub_anchors = dmc_alloc_array(alloc, (size_t)N + 1, sizeof *f->sub_anchors);
    local = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *local);
    fill = dmc_alloc_array(alloc, (size_t)P + 1, sizeof *fill);
    if (!f->start || !f->member || !f->anchor_start || !f->anchor_row || !f->sub || !f->sub_offsets ||
        !f->sub_anchors || !local || !fill)
        goto oom;
    /* members by patch, ascending (a counting sort) */
    for (v = 0; v < V; v++)
        f->start[lap->patch[v] + 1]++;
    for (p = 0; p < P; p++)
        f->start[p + 1] += f->start[p];
    memcpy(fill, f->start, (size_t)P * sizeof *fill);
    for (v = 0; v < V; v++) {
        local[v] = fill[lap->patch[v]] - f->start[lap->patch[v]];
        f->member[fill[lap->patch[v]]++] = v;
        for (k = lap->offsets[v]; k < lap->offsets[v + 1]; k++)
            entries += lap->patch[lap->neighbours[k]] == lap->patch[v];
    }
    for (r = 0; r < N; r++)
        f->anchor_start[lap->patch[lap->anchors[r]] + 1]++;
    for (p = 0; p < P; p++)
        f->anchor_start[p + 1] += f->anchor_start[p];
    memcpy(fill, f->anchor_start, (size_t)P * sizeof *fill);
    for (r = 0; r < N; r++) {
        uint32_t a = lap->anchors[r], q = lap->patch[a];
        f->sub_anchors[fill[q]] = local[a];
        f->anchor_row[fill[q]++] = r;
    }
    f->sub_neighbours = dmc_alloc_array(alloc, entries + 1, sizeof *f->sub_neighbours);
    f->sub_entry = dmc_alloc_array(alloc, entries + 1, sizeof *f->sub_entry);
    f->sub_weights = dmc_alloc_array(alloc, entries + 1, sizeof *f->sub_weights);
    if (!f->sub_neighbours || !f->sub_entry || !f->sub_weights)
        goto oom;
    for (p = 0, at = 0; p < P; p++) {
        dmc_laplacian *s = &f->sub[p];
        uint32_t n = f->start[p + 1] - f->start[p], i, u = 0;
        s->vertex_count = n;
        s->offsets = f->sub_offsets + f->start[p] + p;
        s->neighbours = f->sub_neighbours + at;
        s->anchor_count = f->anchor_start[p + 1] - f->anchor_start[p];
        s->anchors = f->sub_anchors + f->anchor_start[p];
        s->weights = f->sub_weights + at;
        for (i = 0; i < n; i++) {
            v = f->member[f->start[p] + i];
            s->offsets[i] = u;
            for (k = lap->offsets[v]; k < lap->offsets[v + 1]; k++)
                if (lap->patch[lap->neighbours[k]] == p) {
                    s->neighbours[u] = local[lap->neighbours[k]];
                    f->sub_entry[at + u++] = k;
                }
        }
        s->offsets[n] = u;
        at += u;
    }
    dmc_free(alloc, local);
    dmc_free(alloc, fill);
    return DMC_OK;
oom:
    dmc_free(alloc, local);
    dmc_free(alloc, fill);
    return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the Laplacian's %u patches", P);
}

#endif

/* One matrix's factor as far as stage says, with the limits' checks. */
static dmc_status factor_one(const dmc_alloc *alloc, const dmc_laplacian *lap, dmc_factor_stage stage,
                             dmc_cholesky **out, dmc_error *err)
{
    uint32_t *colptr = NULL, *rowind = NULL;
    double *values = NULL;
    dmc_cholesky_info info;
    dmc_status st = dmc_laplacian_normal_matrix(alloc, lap, &colptr, &rowind, &values, err);
    *out = NULL;
    if (st == DMC_OK)
        st = dmc_cholesky_analyze(alloc, lap->vertex_count, colptr, rowind, out, err);
    if (st == DMC_OK) {
        dmc_cholesky_get_info(*out, &info);
        if (info.stored > DMC_FACTOR_MAX_ENTRIES(info.nnz_a))
            st = dmc_fail(err, DMC_ERROR_TOO_LARGE,
                          "the Laplacian's factor would need %llu entries, more than 64 times its "
                          "%llu (the mesh is not mesh-like enough to code)",
                          (unsigned long long)info.stored, (unsigned long long)info.nnz_a);
    }
    if (st == DMC_OK && stage == DMC_FACTOR_NUMERIC)
        st = dmc_cholesky_numeric(*out, values, err);
    dmc_free(alloc, colptr);
    dmc_free(alloc, rowind);
    dmc_free(alloc, values);
    return st;
}

static dmc_status refactor_one(const dmc_alloc *alloc, const dmc_laplacian *lap, dmc_cholesky *chol,
                               dmc_error *err)
{
    uint32_t *colptr = NULL, *rowind = NULL;
    double *values = NULL;
    dmc_status st = dmc_laplacian_normal_matrix(alloc, lap, &colptr, &rowind, &values, err);
    if (st == DMC_OK)
        st = dmc_cholesky_numeric(chol, values, err);
    dmc_free(alloc, colptr);
    dmc_free(alloc, rowind);
    dmc_free(alloc, values);
    return st;
}

dmc_status dmc_laplacian_factor(const dmc_alloc *alloc, const dmc_laplacian *lap, dmc_factor_stage stage,
                                dmc_lap_factor **out, dmc_error *err)
{
    dmc_lap_factor *f = dmc_alloc_zeroed(alloc, 1, sizeof *f);
    uint32_t p, n = lap->patch_count ? lap->patch_count : 1;
    dmc_status st = DMC_OK;
    *out = NULL;
    if (!f)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the Laplacian's factor");
    f->alloc = alloc;
    f->patches = lap->patch_count;
    f->chol = dmc_alloc_zeroed(alloc, n, sizeof *f->chol);
    if (!f->chol)
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the Laplacian's factor");
#ifndef DMC_NO_PATCHES
    if (st == DMC_OK && f->patches) {
        st = build_patches(f, lap, err);
        if (st == DMC_OK)
            sub_weights(f, lap);
    }
#endif
    for (p = 0; p < n && st == DMC_OK; p++)
        st = factor_one(alloc, PATCHES(f) ? &f->sub[p] : lap, stage, &f->chol[p], err);
    if (st != DMC_OK || stage == DMC_FACTOR_CHECK) {
        dmc_lap_factor_destroy(f);
        return st;
    }
    *out = f;
    return DMC_OK;
}

dmc_status dmc_laplacian_refactor(const dmc_alloc *alloc, const dmc_laplacian *lap, dmc_lap_factor *f,
                                  dmc_error *err)
{
    uint32_t p, n = PATCHES(f) ? f->patches : 1;
    dmc_status st = DMC_OK;
#ifndef DMC_NO_PATCHES
    if (f->patches)
        sub_weights(f, lap);
#endif
    for (p = 0; p < n && st == DMC_OK; p++)
        st = refactor_one(alloc, PATCHES(f) ? &f->sub[p] : lap, f->chol[p], err);
    return st;
}

/* Patch p's right-hand side rows y (its vertices, then its anchors): the
 * dequantised rows, plus with patches the weighted solved values (x, V
 * rows of n) of the neighbours in earlier patches. Without patches the one
 * patch is the whole mesh. */
static void patch_rows(const dmc_lap_factor *f, const dmc_laplacian *lap, uint32_t p, const int32_t *q,
                       uint32_t B, uint32_t c0, uint32_t n, const double *steps, const double *x, double *y)
{
    const dmc_laplacian *s = PATCHES(f) ? &f->sub[p] : lap;
    uint32_t V = lap->vertex_count, i, j, k, a;
    for (i = 0; i < s->vertex_count; i++) {
        uint32_t v = PATCHES(f) ? f->member[f->start[p] + i] : i, b = lap->offsets[v], e = lap->offsets[v + 1];
        double *out = y + (size_t)i * n;
        for (j = 0; j < n; j++)
            out[j] = q[(size_t)v * B + c0 + j] * steps[v];
        for (k = b; k < e && PATCHES(f); k++) {
            uint32_t u = lap->neighbours[k];
            double w = row_weight(lap, v, k);
            if (lap->patch[u] == p)
                continue;
            for (j = 0; j < n; j++)
                out[j] += w * x[(size_t)u * n + j];
        }
    }
    for (a = 0; a < s->anchor_count; a++) {
        size_t row = (size_t)V + (PATCHES(f) ? f->anchor_row[f->anchor_start[p] + a] : a);
        double *out = y + ((size_t)s->vertex_count + a) * n;
        for (j = 0; j < n; j++)
            out[j] = q[row * B + c0 + j] * steps[row];
    }
}

dmc_status dmc_laplacian_solve_columns(const dmc_alloc *alloc, const dmc_laplacian *lap, dmc_lap_factor *f,
                                       const int32_t *q, uint32_t B, uint32_t c0, uint32_t c1,
                                       const double *steps, float *features, dmc_error *err)
{
    uint32_t V = lap->vertex_count, n = c1 - c0, P = PATCHES(f) ? f->patches : 1, p, i, j, most = 0;
    double *x = dmc_alloc_array(alloc, (size_t)V * n + 1, sizeof *x), *y = NULL, *xs = NULL;
    dmc_status st = DMC_OK;
    for (p = 0; p < P; p++) {
        const dmc_laplacian *s = PATCHES(f) ? &f->sub[p] : lap;
        most = s->vertex_count + s->anchor_count > most ? s->vertex_count + s->anchor_count : most;
    }
    if (x) {
        y = dmc_alloc_array(alloc, (size_t)most * n + 1, sizeof *y);
        xs = PATCHES(f) ? dmc_alloc_array(alloc, (size_t)most * n + 1, sizeof *xs) : x;
    }
    if (!x || !y || !xs) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the feature solve");
        goto done;
    }
    for (p = 0; p < P && st == DMC_OK; p++) {
        const dmc_laplacian *s = PATCHES(f) ? &f->sub[p] : lap;
        patch_rows(f, lap, p, q, B, c0, n, steps, x, y);
        dmc_laplacian_apply_transpose(s, y, n, xs);
        st = dmc_cholesky_solve(f->chol[p], xs, n, err);
        for (i = 0; i < s->vertex_count && PATCHES(f); i++)
            memcpy(x + (size_t)f->member[f->start[p] + i] * n, xs + (size_t)i * n, (size_t)n * sizeof *x);
    }
    if (st == DMC_OK)
        for (i = 0; i < V; i++)
            for (j = 0; j < n; j++)
                features[(size_t)(c0 + j) * V + i] = (float)x[(size_t)i * n + j];
done:
    if (xs != x)
        dmc_free(alloc, xs);
    dmc_free(alloc, x);
    dmc_free(alloc, y);
    return st;
}
