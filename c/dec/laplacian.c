/*
 * laplacian.c - see laplacian.h.
 */
#include "laplacian.h"

#include "cholesky.h"
#include "patches.h"

#include <string.h>

uint64_t dmc_splitmix64(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

#ifndef DMC_NO_PATCHES
/* Keeps of each vertex's neighbours those in its own patch or an earlier
 * one (FORMAT.md "Patches"), compacting the CSR (offsets, to) in place,
 * and the labels in lap->patch. */
static dmc_status cut_patches(const dmc_alloc *alloc, dmc_laplacian *lap, uint32_t *to, uint32_t P,
                              dmc_error *err)
{
    uint32_t V = lap->vertex_count, v, k, u = 0, first;
    uint32_t *label = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *label);
    uint32_t *s1 = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *s1);
    uint32_t *s2 = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *s2);
    if (!label || !s1 || !s2) {
        dmc_free(alloc, label);
        dmc_free(alloc, s1);
        dmc_free(alloc, s2);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the Laplacian's patches");
    }
    lap->patch_count = dmc_patch_labels(V, lap->offsets, to, P, label, s1, s2);
    for (v = 0, first = 0; v < V; v++) {
        uint32_t end = lap->offsets[v + 1];
        lap->offsets[v] = u;
        for (k = first; k < end; k++)
            if (label[to[k]] <= label[v])
                to[u++] = to[k];
        first = end;
    }
    lap->offsets[V] = u;
    lap->patch = label;
    dmc_free(alloc, s1);
    dmc_free(alloc, s2);
    return DMC_OK;
}
#endif

/* Neighbour CSR from the unique undirected edges: the half-edges bucketed
 * by their first vertex (a counting sort), each bucket sorted and its
 * repeats dropped. The result is the sorted unique (from, to) list, as a
 * comparison sort of the pairs would give, in linear time. */
static dmc_status build_neighbours(const dmc_alloc *alloc, dmc_laplacian *lap, const uint32_t *tris,
                                   uint32_t T, uint32_t patch_vertices, dmc_error *err)
{
    uint32_t V = lap->vertex_count, v;
    size_t i, u, n;
    uint32_t *start = dmc_alloc_zeroed(alloc, (size_t)V + 1, sizeof *start);
    uint32_t *to = dmc_alloc_array(alloc, (size_t)T * 6 + 1, sizeof *to);
    int k;
    lap->offsets = dmc_alloc_zeroed(alloc, (size_t)V + 1, sizeof(uint32_t));
    if (!start || !to || !lap->offsets) {
        dmc_free(alloc, start);
        dmc_free(alloc, to);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the Laplacian");
    }
    for (i = 0; i < T; i++)
        for (k = 0; k < 3; k++) {
            uint32_t a = tris[3 * i + k], b = tris[3 * i + (k + 1) % 3];
            if (a != b) {
                start[a + 1]++;
                start[b + 1]++;
            }
        }
    for (v = 0; v < V; v++)
        start[v + 1] += start[v];
    for (i = 0; i < T; i++)
        for (k = 0; k < 3; k++) {
            uint32_t a = tris[3 * i + k], b = tris[3 * i + (k + 1) % 3];
            if (a != b) {
                to[lap->offsets[a]++ + start[a]] = b;
                to[lap->offsets[b]++ + start[b]] = a;
            }
        }
    /* each bucket sorted and made unique, compacted in place */
    for (v = 0, u = 0; v < V; v++) {
        size_t first = u;
        n = start[v + 1] - start[v];
        dmc_sort_u32(to + start[v], n);
        for (i = 0; i < n; i++)
            if (u == first || to[start[v] + i] != to[u - 1])
                to[u++] = to[start[v] + i];
        lap->offsets[v] = (uint32_t)first;
    }
    lap->offsets[V] = (uint32_t)u;
    dmc_free(alloc, start);
#ifdef DMC_NO_PATCHES
    (void)patch_vertices; /* the decoder refuses such files at HEAD */
#else
    if (patch_vertices > 0 && patch_vertices < V) {
        dmc_status st = cut_patches(alloc, lap, to, patch_vertices, err);
        if (st != DMC_OK) {
            dmc_free(alloc, to);
            return st;
        }
        u = lap->offsets[V];
    }
#endif
    lap->neighbours = dmc_alloc_array(alloc, u + 1, sizeof(uint32_t));
    if (!lap->neighbours) {
        dmc_free(alloc, to);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the Laplacian");
    }
    memcpy(lap->neighbours, to, u * sizeof(uint32_t));
    dmc_free(alloc, to);
    return DMC_OK;
}

/* Labels components in order of their lowest vertex, breadth-first. */
uint32_t dmc_laplacian_components(const dmc_laplacian *lap, uint32_t *label, uint32_t *queue)
{
    uint32_t V = lap->vertex_count, v, c = 0;
    for (v = 0; v < V; v++)
        label[v] = UINT32_MAX;
    for (v = 0; v < V; v++) {
        uint32_t head = 0, tail = 0;
        if (label[v] != UINT32_MAX)
            continue;
        label[v] = c;
        queue[tail++] = v;
        while (head < tail) {
            uint32_t x = queue[head++], j;
            for (j = lap->offsets[x]; j < lap->offsets[x + 1]; j++) {
                uint32_t y = lap->neighbours[j];
                if (label[y] == UINT32_MAX) {
                    label[y] = c;
                    queue[tail++] = y;
                }
            }
        }
        c++;
    }
    return c;
}

/* Takes the anchors (ascending, each < V: dmc_anchors_decode and
 * dmc_anchors_place give them so) after checking that every component
 * holds one, which keeps the normal matrix positive definite. */
static dmc_status set_anchors(const dmc_alloc *alloc, dmc_laplacian *lap, const uint32_t *anchors, uint32_t count,
                              dmc_error *err)
{
    uint32_t V = lap->vertex_count, c, i, missing = 0;
    uint32_t *label = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *label);
    uint32_t *queue = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *queue);
    unsigned char *held = NULL;
    dmc_status st = DMC_OK;
    if (!label || !queue) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the anchors");
        goto done;
    }
    c = dmc_laplacian_components(lap, label, queue);
    lap->component_count = c;
    if (count == 0)
        goto done; /* neighbours only */
    held = dmc_alloc_zeroed(alloc, (size_t)c + 1, 1);
    lap->anchors = dmc_alloc_array(alloc, count, sizeof(uint32_t));
    if (!held || !lap->anchors) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the anchors");
        goto done;
    }
    for (i = 0; i < count; i++) {
        if (anchors[i] >= V || (i > 0 && anchors[i] <= anchors[i - 1])) {
            st = dmc_fail(err, DMC_ERROR_FORMAT, "anchor %u (vertex %u) is not ascending below %u", i, anchors[i], V);
            goto done;
        }
        lap->anchors[i] = anchors[i];
        held[label[anchors[i]]] = 1;
    }
    lap->anchor_count = count;
    for (i = 0; i < c; i++)
        missing += !held[i];
    if (missing)
        st = dmc_fail(err, DMC_ERROR_FORMAT, "%u of the mesh's %u components hold no anchor", missing, c);
done:
    dmc_free(alloc, label);
    dmc_free(alloc, queue);
    dmc_free(alloc, held);
    return st;
}

void dmc_laplacian_free(const dmc_alloc *alloc, dmc_laplacian *lap)
{
    dmc_free(alloc, lap->offsets);
    dmc_free(alloc, lap->neighbours);
    dmc_free(alloc, lap->anchors);
    dmc_free(alloc, lap->patch);
    memset(lap, 0, sizeof *lap);
}

dmc_status dmc_laplacian_build(const dmc_alloc *alloc, uint32_t V, const uint32_t *tris, uint32_t T,
                               uint32_t patch_vertices, const uint32_t *anchors, uint32_t anchor_count,
                               dmc_laplacian *lap, dmc_error *err)
{
    dmc_status st;
    memset(lap, 0, sizeof *lap);
    lap->vertex_count = V;
    st = build_neighbours(alloc, lap, tris, T, patch_vertices, err);
    if (st == DMC_OK)
        st = set_anchors(alloc, lap, anchors, anchor_count, err);
    if (st != DMC_OK)
        dmc_laplacian_free(alloc, lap);
    return st;
}

void dmc_laplacian_apply(const dmc_laplacian *lap, const double *x, uint32_t cols, double *y)
{
    uint32_t V = lap->vertex_count, i, j, k;
    for (i = 0; i < V; i++) {
        uint32_t begin = lap->offsets[i], end = lap->offsets[i + 1];
        double *out = y + (size_t)i * cols;
        const double *xi = x + (size_t)i * cols;
        double w = end > begin ? 1.0 / (double)(end - begin) : 0.0;
        for (k = 0; k < cols; k++)
            out[k] = 0.0;
        if (lap->weights) {
            for (j = begin; j < end; j++) {
                const double *xn = x + (size_t)lap->neighbours[j] * cols;
                for (k = 0; k < cols; k++)
                    out[k] += lap->weights[j] * xn[k];
            }
            for (k = 0; k < cols; k++)
                out[k] = xi[k] - out[k];
            continue;
        }
        for (j = begin; j < end; j++) {
            const double *xn = x + (size_t)lap->neighbours[j] * cols;
            for (k = 0; k < cols; k++)
                out[k] += xn[k];
        }
        for (k = 0; k < cols; k++)
            out[k] = xi[k] - w * out[k];
    }
    for (i = 0; i < lap->anchor_count; i++)
        memcpy(y + ((size_t)V + i) * cols, x + (size_t)lap->anchors[i] * cols, cols * sizeof(double));
}

void dmc_laplacian_apply_transpose(const dmc_laplacian *lap, const double *y, uint32_t cols,
                                   double *x)
{
    /* (L^T y)_v = y_v - sum over rows i with v in n(i) of y_i / deg(i),
     * accumulated row by row in ascending i: a fixed order. */
    uint32_t V = lap->vertex_count, i, j, k;
    memcpy(x, y, (size_t)V * cols * sizeof(double));
    for (i = 0; i < V; i++) {
        uint32_t begin = lap->offsets[i], end = lap->offsets[i + 1];
        double w;
        const double *yi = y + (size_t)i * cols;
        if (end == begin)
            continue;
        w = 1.0 / (double)(end - begin);
        for (j = begin; j < end; j++) {
            double *xn = x + (size_t)lap->neighbours[j] * cols;
            double wj = lap->weights ? lap->weights[j] : w;
            for (k = 0; k < cols; k++)
                xn[k] -= wj * yi[k];
        }
    }
    for (i = 0; i < lap->anchor_count; i++) {
        double *xa = x + (size_t)lap->anchors[i] * cols;
        const double *ya = y + ((size_t)V + i) * cols;
        for (k = 0; k < cols; k++)
            xa[k] += ya[k];
    }
}

/* Column v of L^T L has entries at v's 2-ring: M[u][v] = sum over rows i of
 * L[i][u] L[i][v], where row i has 1 at i and -1/deg(i) at each neighbour. */
dmc_status dmc_laplacian_normal_matrix(const dmc_alloc *alloc, const dmc_laplacian *lap,
                                       uint32_t **colptr_out, uint32_t **rowind_out,
                                       double **values_out, dmc_error *err)
{
    uint32_t V = lap->vertex_count, v, i, j, k;
    uint32_t *colptr = NULL, *rowind = NULL, *mark = NULL, *list = NULL;
    double *values = NULL, *acc = NULL;
    unsigned char *anchored = NULL;
    uint64_t nnz = 0;
    int pass;

    colptr = dmc_alloc_zeroed(alloc, (size_t)V + 1, sizeof *colptr);
    mark = dmc_alloc_array(alloc, V, sizeof *mark);
    list = dmc_alloc_array(alloc, V, sizeof *list);
    acc = dmc_alloc_zeroed(alloc, V, sizeof *acc);
    anchored = dmc_alloc_zeroed(alloc, V, 1);
    if (!colptr || !mark || !list || !acc || !anchored)
        goto oom;
    for (i = 0; i < lap->anchor_count; i++)
        anchored[lap->anchors[i]]++;
    /* pass 0 counts, pass 1 fills */
    for (pass = 0; pass < 2; pass++) {
        for (v = 0; v < V; v++)
            mark[v] = UINT32_MAX;
        for (v = 0; v < V; v++) {
            /* rows i with L[i][v] != 0: v itself and v's neighbours */
            uint32_t n = 0, r;
            uint32_t rows_begin = lap->offsets[v], rows_end = lap->offsets[v + 1];
            for (r = 0; r <= rows_end - rows_begin; r++) {
                uint32_t row = r == 0 ? v : lap->neighbours[rows_begin + r - 1];
                uint32_t b = lap->offsets[row], e = lap->offsets[row + 1];
                double deg = (double)(e - b);
                double lv = row == v ? 1.0 : -1.0 / deg;
                if (row != v && lap->weights) { /* L[row][v]: v's entry in row's list (symmetric lists) */
                    uint32_t at = b;
                    while (at < e && lap->neighbours[at] != v)
                        at++;
                    lv = at < e ? -lap->weights[at] : 0.0;
                }
                /* entries of row `row`: (row, 1) and (neighbours, -weight) */
                for (j = 0; j <= e - b; j++) {
                    uint32_t u = j == 0 ? row : lap->neighbours[b + j - 1];
                    double lu = j == 0 ? 1.0 : lap->weights ? -lap->weights[b + j - 1] : -1.0 / deg;
                    if (u < v)
                        continue; /* lower triangle only */
                    if (mark[u] != v) {
                        mark[u] = v;
                        list[n++] = u;
                        acc[u] = 0.0;
                    }
                    if (pass == 1)
                        acc[u] += lv * lu;
                }
            }
            if (pass == 0) {
                colptr[v + 1] = n;
                continue;
            }
            /* sort the column's rows (insertion sort: columns are short) */
            for (i = 1; i < n; i++) {
                uint32_t x = list[i];
                k = i;
                while (k > 0 && list[k - 1] > x) {
                    list[k] = list[k - 1];
                    k--;
                }
                list[k] = x;
            }
            for (i = 0; i < n; i++) {
                uint32_t u = list[i];
                rowind[colptr[v] + i] = u;
                values[colptr[v] + i] = acc[u] + (u == v ? (double)anchored[v] : 0.0);
            }
        }
        if (pass == 0) {
            uint64_t limit = DMC_NORMAL_MAX_ENTRIES(V, lap->offsets[V]);
            for (v = 0; v < V; v++) {
                nnz += colptr[v + 1];
                if (nnz > UINT32_MAX || nnz > limit) {
                    dmc_free(alloc, colptr); dmc_free(alloc, mark); dmc_free(alloc, list);
                    dmc_free(alloc, acc); dmc_free(alloc, anchored);
                    return dmc_fail(err, DMC_ERROR_TOO_LARGE,
                                    "the Laplacian's normal matrix would have more than %llu entries "
                                    "(vertices of very high valence)", (unsigned long long)limit);
                }
                colptr[v + 1] = (uint32_t)nnz;
            }
            rowind = dmc_alloc_array(alloc, nnz + 1, sizeof *rowind);
            values = dmc_alloc_array(alloc, nnz + 1, sizeof *values);
            if (!rowind || !values)
                goto oom;
        }
    }
    dmc_free(alloc, mark);
    dmc_free(alloc, list);
    dmc_free(alloc, acc);
    dmc_free(alloc, anchored);
    *colptr_out = colptr;
    *rowind_out = rowind;
    *values_out = values;
    return DMC_OK;
oom:
    dmc_free(alloc, colptr);
    dmc_free(alloc, rowind);
    dmc_free(alloc, values);
    dmc_free(alloc, mark);
    dmc_free(alloc, list);
    dmc_free(alloc, acc);
    dmc_free(alloc, anchored);
    return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the normal matrix");
}

