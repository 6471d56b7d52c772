/*
 * metric.c - STED (spatio-temporal edge difference), KG and vertex errors.
 *
 * Definitions: docs/METRICS.md. The work per frame is independent, so the
 * frames are split into contiguous ranges, one per thread; every per-frame
 * sum goes into its own slot and the slots are added in frame order at the
 * end, which makes the result independent of the thread count.
 */
#include "internal.h"
#include "diameter.h"
#include "dmc_metric.h"

#include <math.h>
#include <stdlib.h>

#ifndef DMC_NO_THREADS
#include <pthread.h>
#endif

#define MAX_THREADS 64

struct dmc_metric {
    dmc_alloc alloc;
    dmc_sted_params params;
    uint32_t vertex_count, frame_count, edge_count;
    const void *original;
    dmc_scalar original_type;
    uint32_t *edges;           /* edge_count pairs (a, b), a < b */
    uint32_t *hood_offsets;    /* vertex_count + 1: CSR of N(v) */
    uint32_t *hood_edges;      /* edge indices of N(v) */
    double diameter;
    /* per-frame results of the last evaluation */
    double *spatial;           /* sum over v of sigma(v, f) */
    double *temporal;          /* sum over v of |L' - L| / A, index f (0 unused) */
    double *sq_error;          /* sum over v of |X - Y|^2 */
    double *sq_spread;         /* sum over v of |X - centroid_f|^2 */
    double *max_error;         /* max over v of |X - Y| */
    uint32_t *bad_vertex;      /* first non-finite value of Y in the frame, or UINT32_MAX */
};

void dmc_sted_params_default(dmc_sted_params *p)
{
    if (!p)
        return;
    p->width = 1;
    p->dt = 0.0003;
    p->window = 5;
    p->c = 9.144e-05;
    p->threads = 1;
}

static void load_frame(double *dst, const void *src, dmc_scalar type, uint32_t vertex_count,
                       uint32_t frame)
{
    size_t n = (size_t)vertex_count * 3, base = (size_t)frame * n, i;
    if (type == DMC_FLOAT32) {
        const float *s = (const float *)src + base;
        for (i = 0; i < n; i++)
            dst[i] = s[i];
    } else {
        memcpy(dst, (const double *)src + base, n * sizeof(double));
    }
}

/* ---- topology ------------------------------------------------------------ */

static int compare_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* Unique undirected edges of the triangles, self-loops of degenerate
 * triangles dropped (they have length 0 and weight 0 in STED anyway). */
static dmc_status build_edges(dmc_metric *m, const uint32_t *tris, uint32_t tri_count,
                              dmc_error *err)
{
    size_t n = 0, i, u;
    uint64_t *keys = dmc_alloc_array(&m->alloc, (size_t)tri_count * 3, sizeof *keys);
    if (!keys)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %u triangles' edges", tri_count);
    for (i = 0; i < (size_t)tri_count; i++) {
        int k;
        for (k = 0; k < 3; k++) {
            uint32_t a = tris[3 * i + k], b = tris[3 * i + (k + 1) % 3];
            if (a == b)
                continue;
            if (a > b) {
                uint32_t t = a; a = b; b = t;
            }
            keys[n++] = ((uint64_t)a << 32) | b;
        }
    }
    qsort(keys, n, sizeof *keys, compare_u64);
    for (i = 0, u = 0; i < n; i++)
        if (u == 0 || keys[i] != keys[u - 1])
            keys[u++] = keys[i];
    m->edge_count = (uint32_t)u;
    m->edges = dmc_alloc_array(&m->alloc, u ? 2 * u : 1, sizeof *m->edges);
    if (!m->edges) {
        dmc_free(&m->alloc, keys);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %zu edges", u);
    }
    for (i = 0; i < u; i++) {
        m->edges[2 * i] = (uint32_t)(keys[i] >> 32);
        m->edges[2 * i + 1] = (uint32_t)keys[i];
    }
    dmc_free(&m->alloc, keys);
    return DMC_OK;
}

/* CSR of a vertex -> incident edges. */
typedef struct incidence {
    uint32_t *offsets, *edges;
} incidence;

static dmc_status build_incidence(dmc_metric *m, incidence *inc, dmc_error *err)
{
    uint32_t v, e, V = m->vertex_count;
    uint32_t *fill;
    inc->offsets = dmc_alloc_zeroed(&m->alloc, (size_t)V + 1, sizeof(uint32_t));
    inc->edges = dmc_alloc_array(&m->alloc, 2 * (size_t)m->edge_count + 1, sizeof(uint32_t));
    fill = dmc_alloc_array(&m->alloc, V, sizeof(uint32_t));
    if (!inc->offsets || !inc->edges || !fill) {
        dmc_free(&m->alloc, fill);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the edge incidence");
    }
    for (e = 0; e < m->edge_count; e++) {
        inc->offsets[m->edges[2 * e] + 1]++;
        inc->offsets[m->edges[2 * e + 1] + 1]++;
    }
    for (v = 0; v < V; v++) {
        inc->offsets[v + 1] += inc->offsets[v];
        fill[v] = inc->offsets[v];
    }
    for (e = 0; e < m->edge_count; e++) {
        inc->edges[fill[m->edges[2 * e]]++] = e;
        inc->edges[fill[m->edges[2 * e + 1]]++] = e;
    }
    dmc_free(&m->alloc, fill);
    return DMC_OK;
}

/* Collects N(v): grow S = {v} `width` times through the edges, then take
 * every edge touching S. Marks use stamps (v + 1) so no clearing is needed.
 * With `out` NULL only counts. Returns the number of edges. */
static uint32_t collect_hood(const dmc_metric *m, const incidence *inc, uint32_t v,
                             uint32_t *vertex_mark, uint32_t *edge_mark, uint32_t *set,
                             uint32_t *out)
{
    uint32_t stamp = v + 1, set_size = 1, layer_begin = 0, step, i, j, count = 0;
    set[0] = v;
    vertex_mark[v] = stamp;
    for (step = 0; step < m->params.width; step++) {
        uint32_t layer_end = set_size;
        for (i = layer_begin; i < layer_end; i++) {
            uint32_t u = set[i];
            for (j = inc->offsets[u]; j < inc->offsets[u + 1]; j++) {
                uint32_t e = inc->edges[j];
                uint32_t w = m->edges[2 * e] == u ? m->edges[2 * e + 1] : m->edges[2 * e];
                if (vertex_mark[w] != stamp) {
                    vertex_mark[w] = stamp;
                    set[set_size++] = w;
                }
            }
        }
        layer_begin = layer_end;
    }
    for (i = 0; i < set_size; i++) {
        uint32_t u = set[i];
        for (j = inc->offsets[u]; j < inc->offsets[u + 1]; j++) {
            uint32_t e = inc->edges[j];
            if (edge_mark[e] != stamp) {
                edge_mark[e] = stamp;
                if (out)
                    out[count] = e;
                count++;
            }
        }
    }
    return count;
}

static dmc_status build_hoods(dmc_metric *m, dmc_error *err)
{
    incidence inc = {NULL, NULL};
    uint32_t *vertex_mark, *edge_mark, *set;
    uint32_t V = m->vertex_count, v;
    uint64_t total = 0;
    dmc_status st = build_incidence(m, &inc, err);

    vertex_mark = dmc_alloc_zeroed(&m->alloc, V, sizeof(uint32_t));
    edge_mark = dmc_alloc_zeroed(&m->alloc, (size_t)m->edge_count + 1, sizeof(uint32_t));
    set = dmc_alloc_array(&m->alloc, V, sizeof(uint32_t));
    m->hood_offsets = dmc_alloc_array(&m->alloc, (size_t)V + 1, sizeof(uint32_t));
    if (st == DMC_OK && (!vertex_mark || !edge_mark || !set || !m->hood_offsets))
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the STED neighbourhoods");
    if (st == DMC_OK) {
        m->hood_offsets[0] = 0;
        for (v = 0; v < V && total <= UINT32_MAX; v++) {
            total += collect_hood(m, &inc, v, vertex_mark, edge_mark, set, NULL);
            m->hood_offsets[v + 1] = (uint32_t)total;
        }
        if (total > UINT32_MAX)
            st = dmc_fail(err, DMC_ERROR_TOO_LARGE,
                          "STED neighbourhoods of width %u hold more than 2^32 edges",
                          m->params.width);
    }
    if (st == DMC_OK) {
        memset(vertex_mark, 0, (size_t)V * sizeof(uint32_t));
        memset(edge_mark, 0, ((size_t)m->edge_count + 1) * sizeof(uint32_t));
        m->hood_edges = dmc_alloc_array(&m->alloc, total ? (size_t)total : 1, sizeof(uint32_t));
        if (!m->hood_edges)
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %llu neighbourhood edges",
                          (unsigned long long)total);
    }
    if (st == DMC_OK)
        for (v = 0; v < V; v++)
            collect_hood(m, &inc, v, vertex_mark, edge_mark, set, m->hood_edges + m->hood_offsets[v]);
    dmc_free(&m->alloc, inc.offsets);
    dmc_free(&m->alloc, inc.edges);
    dmc_free(&m->alloc, vertex_mark);
    dmc_free(&m->alloc, edge_mark);
    dmc_free(&m->alloc, set);
    return st;
}

/* ---- creation ------------------------------------------------------------ */

static dmc_status check_params(const dmc_sted_params *p, dmc_error *err)
{
    if (p->width < 1 || p->width > 64)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "STED width %u: must be 1..64", p->width);
    if (!(p->dt > 0.0) || !isfinite(p->dt))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "STED dt %g: must be finite and > 0", p->dt);
    if (p->window < 1 || p->window > 4096)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "STED window %u: must be 1..4096", p->window);
    if (!(p->c >= 0.0) || !isfinite(p->c))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "STED c %g: must be finite and >= 0", p->c);
    if (p->threads < 1 || p->threads > MAX_THREADS)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "threads %u: must be 1..%d", p->threads,
                        MAX_THREADS);
    return DMC_OK;
}

static int all_finite(const void *data, dmc_scalar type, size_t n, size_t *bad)
{
    size_t i;
    for (i = 0; i < n; i++) {
        double x = type == DMC_FLOAT32 ? (double)((const float *)data)[i] : ((const double *)data)[i];
        if (!isfinite(x)) {
            *bad = i;
            return 0;
        }
    }
    return 1;
}

void dmc_metric_destroy(dmc_metric *m)
{
    dmc_alloc a;
    if (!m)
        return;
    a = m->alloc;
    dmc_free(&a, m->edges);
    dmc_free(&a, m->hood_offsets);
    dmc_free(&a, m->hood_edges);
    dmc_free(&a, m->spatial);
    dmc_free(&a, m->temporal);
    dmc_free(&a, m->sq_error);
    dmc_free(&a, m->sq_spread);
    dmc_free(&a, m->max_error);
    dmc_free(&a, m->bad_vertex);
    dmc_free(&a, m);
}

dmc_status dmc_metric_create(const dmc_sted_params *params, uint32_t vertex_count,
                             uint32_t frame_count, const void *original, dmc_scalar type,
                             const uint32_t *triangles, uint32_t triangle_count,
                             const dmc_allocator *allocator, dmc_metric **out, dmc_error *err)
{
    dmc_alloc alloc;
    dmc_metric *m;
    dmc_sted_params defaults;
    dmc_status st;
    size_t i, bad, F;
    double *frame0;

    if (!out)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_metric_create: out is NULL");
    *out = NULL;
    if (!original || (triangle_count && !triangles) || (type != DMC_FLOAT32 && type != DMC_FLOAT64))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_metric_create: NULL or bad argument");
    if (!params) {
        dmc_sted_params_default(&defaults);
        params = &defaults;
    }
    st = check_params(params, err);
    if (st != DMC_OK)
        return st;
    st = dmc_check_counts(vertex_count, frame_count, "original", err);
    if (st != DMC_OK)
        return st;
    if (triangle_count == 0)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "STED needs triangles, and the original has none");
    if (triangle_count > DMC_MAX_TRIANGLES)
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "%u triangles exceed the limit", triangle_count);
    for (i = 0; i < (size_t)triangle_count * 3; i++)
        if (triangles[i] >= vertex_count)
            return dmc_fail(err, DMC_ERROR_BAD_DATA, "triangle %zu uses vertex %u of %u", i / 3,
                            triangles[i], vertex_count);
    if (!all_finite(original, type, (size_t)vertex_count * frame_count * 3, &bad))
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "original: frame %zu, vertex %zu is not finite",
                        bad / 3 / vertex_count, bad / 3 % vertex_count);

    dmc_alloc_init(&alloc, allocator);
    m = dmc_alloc_zeroed(&alloc, 1, sizeof *m);
    if (!m)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the metric");
    m->alloc = alloc;
    m->params = *params;
    m->vertex_count = vertex_count;
    m->frame_count = frame_count;
    m->original = original;
    m->original_type = type;
    F = frame_count;
    st = build_edges(m, triangles, triangle_count, err);
    if (st == DMC_OK)
        st = build_hoods(m, err);
    if (st == DMC_OK) {
        m->spatial = dmc_alloc_zeroed(&alloc, F, sizeof(double));
        m->temporal = dmc_alloc_zeroed(&alloc, F, sizeof(double));
        m->sq_error = dmc_alloc_zeroed(&alloc, F, sizeof(double));
        m->sq_spread = dmc_alloc_zeroed(&alloc, F, sizeof(double));
        m->max_error = dmc_alloc_zeroed(&alloc, F, sizeof(double));
        m->bad_vertex = dmc_alloc_zeroed(&alloc, F, sizeof(uint32_t));
        if (!m->spatial || !m->temporal || !m->sq_error || !m->sq_spread || !m->max_error ||
            !m->bad_vertex)
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for per-frame sums");
    }
    if (st == DMC_OK) {
        frame0 = dmc_alloc_array(&alloc, (size_t)vertex_count * 3, sizeof(double));
        if (!frame0) {
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for frame 0");
        } else {
            load_frame(frame0, original, type, vertex_count, 0);
            st = dmc_point_diameter(frame0, vertex_count, allocator, &m->diameter, err);
            dmc_free(&alloc, frame0);
        }
    }
    if (st == DMC_OK && !(m->diameter > 0.0))
        st = dmc_fail(err, DMC_ERROR_BAD_DATA,
                      "all vertices of the original's frame 0 coincide: the diameter is 0 and STED's "
                      "temporal part is undefined");
    if (st != DMC_OK) {
        dmc_metric_destroy(m);
        return st;
    }
    *out = m;
    return DMC_OK;
}

/* ---- evaluation ------------------------------------------------------------ */

typedef struct worker {
    dmc_metric *m;
    const void *distorted;
    dmc_scalar type;
    uint32_t frame_begin, frame_end;
    dmc_status status;
} worker;

typedef struct scratch {
    double *x_cur, *x_prev, *y_cur, *y_prev; /* frames, V * 3 each */
    double *weight, *change;                 /* per edge: l, d(e) */
    double *ring_len, *ring_diff;            /* 2 * window rows of V */
} scratch;

static void spatial_frame(dmc_metric *m, scratch *s, uint32_t f)
{
    const double *x = s->x_cur, *y = s->y_cur;
    uint32_t e, v;
    double sum = 0.0;

    for (e = 0; e < m->edge_count; e++) {
        uint32_t a = m->edges[2 * e], b = m->edges[2 * e + 1];
        double dx = x[3 * a] - x[3 * b], dy = x[3 * a + 1] - x[3 * b + 1], dz = x[3 * a + 2] - x[3 * b + 2];
        double ex = y[3 * a] - y[3 * b], ey = y[3 * a + 1] - y[3 * b + 1], ez = y[3 * a + 2] - y[3 * b + 2];
        double l = sqrt(dx * dx + dy * dy + dz * dz);
        double l2 = sqrt(ex * ex + ey * ey + ez * ez);
        s->weight[e] = l;
        s->change[e] = l > 0.0 ? (l - l2) / l : 0.0;
    }
    for (v = 0; v < m->vertex_count; v++) {
        uint32_t j, begin = m->hood_offsets[v], end = m->hood_offsets[v + 1];
        double W = 0.0, WD = 0.0, mu, var = 0.0;
        for (j = begin; j < end; j++) {
            uint32_t k = m->hood_edges[j];
            W += s->weight[k];
            WD += s->weight[k] * s->change[k];
        }
        if (!(W > 0.0))
            continue;
        mu = WD / W;
        for (j = begin; j < end; j++) {
            uint32_t k = m->hood_edges[j];
            double dev = s->change[k] - mu;
            var += s->weight[k] * dev * dev;
        }
        sum += sqrt(var / W);
    }
    m->spatial[f] = sum;
}

/* KG and vertex error sums of frame f. */
static void error_frame(dmc_metric *m, scratch *s, uint32_t f)
{
    const double *x = s->x_cur, *y = s->y_cur;
    uint32_t v, V = m->vertex_count;
    double cx = 0.0, cy = 0.0, cz = 0.0, err2 = 0.0, spread = 0.0, worst = 0.0;
    for (v = 0; v < V; v++) {
        cx += x[3 * v];
        cy += x[3 * v + 1];
        cz += x[3 * v + 2];
    }
    cx /= V;
    cy /= V;
    cz /= V;
    for (v = 0; v < V; v++) {
        double dx = x[3 * v] - y[3 * v], dy = x[3 * v + 1] - y[3 * v + 1], dz = x[3 * v + 2] - y[3 * v + 2];
        double qx = x[3 * v] - cx, qy = x[3 * v + 1] - cy, qz = x[3 * v + 2] - cz;
        double d2 = dx * dx + dy * dy + dz * dz;
        err2 += d2;
        spread += qx * qx + qy * qy + qz * qz;
        if (d2 > worst)
            worst = d2;
    }
    m->sq_error[f] = err2;
    m->sq_spread[f] = spread;
    m->max_error[f] = sqrt(worst);
}

/* Temporal edge lengths of row g (frames g-1, g) into the rings. */
static void temporal_row(dmc_metric *m, scratch *s, uint32_t g, int with_distorted)
{
    uint32_t v, V = m->vertex_count, R = 2 * m->params.window;
    double inv_d2 = 1.0 / (m->diameter * m->diameter), dt2 = m->params.dt * m->params.dt;
    double *len = s->ring_len + (size_t)(g % R) * V;
    double *diff = s->ring_diff + (size_t)(g % R) * V;
    for (v = 0; v < V; v++) {
        const double *a = s->x_prev + 3 * v, *b = s->x_cur + 3 * v;
        double dx = b[0] - a[0], dy = b[1] - a[1], dz = b[2] - a[2];
        double L = sqrt((dx * dx + dy * dy + dz * dz) * inv_d2 + dt2);
        len[v] = L;
        if (with_distorted) {
            const double *p = s->y_prev + 3 * v, *q = s->y_cur + 3 * v;
            double ex = q[0] - p[0], ey = q[1] - p[1], ez = q[2] - p[2];
            double L2 = sqrt((ex * ex + ey * ey + ez * ez) * inv_d2 + dt2);
            diff[v] = fabs(L2 - L);
        }
    }
}

/* The temporal term of target row h, once rows up to min(F-1, h+ws) exist. */
static void temporal_finish(dmc_metric *m, scratch *s, uint32_t h)
{
    uint32_t v, V = m->vertex_count, ws = m->params.window, R = 2 * ws;
    uint32_t lo = h >= ws ? h - ws + 1 : 1, hi = h + ws < m->frame_count - 1 ? h + ws : m->frame_count - 1;
    const double *diff = s->ring_diff + (size_t)(h % R) * V;
    double sum = 0.0, count = (double)(hi - lo + 1);
    for (v = 0; v < V; v++) {
        double a = 0.0;
        uint32_t g;
        for (g = lo; g <= hi; g++)
            a += s->ring_len[(size_t)(g % R) * V + v];
        a /= count;
        sum += diff[v] / a;
    }
    m->temporal[h] = sum;
}

static int load_checked(dmc_metric *m, scratch *s, const worker *w, uint32_t f)
{
    size_t bad;
    load_frame(s->x_cur, m->original, m->original_type, m->vertex_count, f);
    load_frame(s->y_cur, w->distorted, w->type, m->vertex_count, f);
    if (!all_finite(s->y_cur, DMC_FLOAT64, (size_t)m->vertex_count * 3, &bad)) {
        m->bad_vertex[f] = (uint32_t)(bad / 3);
        return 0;
    }
    return 1;
}

static void swap_frames(scratch *s)
{
    double *t = s->x_prev; s->x_prev = s->x_cur; s->x_cur = t;
    t = s->y_prev; s->y_prev = s->y_cur; s->y_cur = t;
}

static void run_range(worker *w, scratch *s)
{
    dmc_metric *m = w->m;
    uint32_t ws = m->params.window, F = m->frame_count;
    uint32_t fb = w->frame_begin, fe = w->frame_end, g;
    /* This range computes the spatial terms of frames [fb, fe) and the
     * temporal terms of rows [target_lo, fe); those need the original's
     * temporal rows [gstart, gend], one window to either side. */
    uint32_t target_lo = fb > 1 ? fb : 1;
    uint32_t gstart = target_lo > ws ? target_lo - ws + 1 : 1;
    uint32_t gend = fe - 1 + ws < F - 1 ? fe - 1 + ws : F - 1;

    if (!load_checked(m, s, w, gstart - 1)) {
        w->status = DMC_ERROR_BAD_DATA;
        return;
    }
    if (gstart - 1 >= fb) { /* only when fb == 0 */
        spatial_frame(m, s, gstart - 1);
        error_frame(m, s, gstart - 1);
    }
    if (F < 2)
        return;
    swap_frames(s);
    for (g = gstart; g <= gend; g++) {
        if (!load_checked(m, s, w, g)) {
            w->status = DMC_ERROR_BAD_DATA;
            return;
        }
        if (g >= fb && g < fe) {
            spatial_frame(m, s, g);
            error_frame(m, s, g);
        }
        temporal_row(m, s, g, g >= target_lo && g < fe);
        if (g >= ws && g - ws >= target_lo && g - ws < fe)
            temporal_finish(m, s, g - ws);
        swap_frames(s);
    }
    /* Rows whose window is cut by the last frame finish here. */
    for (g = gend >= ws ? gend - ws + 1 : 1; g <= gend; g++)
        if (g >= target_lo && g < fe)
            temporal_finish(m, s, g);
}

static void free_scratch(const dmc_alloc *a, scratch *s)
{
    dmc_free(a, s->x_cur);
    dmc_free(a, s->x_prev);
    dmc_free(a, s->y_cur);
    dmc_free(a, s->y_prev);
    dmc_free(a, s->weight);
    dmc_free(a, s->change);
    dmc_free(a, s->ring_len);
    dmc_free(a, s->ring_diff);
}

static int alloc_scratch(const dmc_metric *m, scratch *s)
{
    const dmc_alloc *a = &m->alloc;
    size_t V3 = (size_t)m->vertex_count * 3, ring = (size_t)2 * m->params.window * m->vertex_count;
    memset(s, 0, sizeof *s);
    s->x_cur = dmc_alloc_array(a, V3, sizeof(double));
    s->x_prev = dmc_alloc_array(a, V3, sizeof(double));
    s->y_cur = dmc_alloc_array(a, V3, sizeof(double));
    s->y_prev = dmc_alloc_array(a, V3, sizeof(double));
    s->weight = dmc_alloc_array(a, (size_t)m->edge_count + 1, sizeof(double));
    s->change = dmc_alloc_array(a, (size_t)m->edge_count + 1, sizeof(double));
    s->ring_len = dmc_alloc_array(a, ring, sizeof(double));
    s->ring_diff = dmc_alloc_array(a, ring, sizeof(double));
    if (!s->x_cur || !s->x_prev || !s->y_cur || !s->y_prev || !s->weight || !s->change ||
        !s->ring_len || !s->ring_diff) {
        free_scratch(a, s);
        return 0;
    }
    return 1;
}

static void *worker_main(void *arg)
{
    worker *w = arg;
    scratch s;
    if (!alloc_scratch(w->m, &s)) {
        w->status = DMC_ERROR_OUT_OF_MEMORY;
        return NULL;
    }
    run_range(w, &s);
    free_scratch(&w->m->alloc, &s);
    return NULL;
}

static uint32_t run_workers(dmc_metric *m, const void *distorted, dmc_scalar type, dmc_status *st)
{
    worker workers[MAX_THREADS];
    uint32_t T = m->params.threads, F = m->frame_count, t;
    if (T > F)
        T = F;
    for (t = 0; t < T; t++) {
        workers[t].m = m;
        workers[t].distorted = distorted;
        workers[t].type = type;
        workers[t].frame_begin = (uint32_t)((uint64_t)F * t / T);
        workers[t].frame_end = (uint32_t)((uint64_t)F * (t + 1) / T);
        workers[t].status = DMC_OK;
    }
#ifndef DMC_NO_THREADS
    if (T > 1) {
        pthread_t threads[MAX_THREADS];
        int started[MAX_THREADS];
        for (t = 1; t < T; t++)
            started[t] = pthread_create(&threads[t], NULL, worker_main, &workers[t]) == 0;
        worker_main(&workers[0]);
        for (t = 1; t < T; t++) {
            if (started[t])
                pthread_join(threads[t], NULL);
            else
                worker_main(&workers[t]); /* no thread: do its share here */
        }
    } else
#endif
    {
        for (t = 0; t < T; t++)
            worker_main(&workers[t]);
    }
    *st = DMC_OK;
    for (t = 0; t < T; t++) {
        if (workers[t].status == DMC_ERROR_OUT_OF_MEMORY)
            *st = DMC_ERROR_OUT_OF_MEMORY;
        else if (workers[t].status != DMC_OK && *st == DMC_OK)
            *st = workers[t].status;
    }
    return T;
}

dmc_status dmc_metric_evaluate(dmc_metric *m, const void *distorted, dmc_scalar type,
                               dmc_metric_result *r, dmc_error *err)
{
    uint32_t F, V, f;
    double spat = 0.0, temp = 0.0, err2 = 0.0, spread = 0.0, worst = 0.0;
    dmc_status st;

    if (!m || !distorted || !r || (type != DMC_FLOAT32 && type != DMC_FLOAT64))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_metric_evaluate: NULL or bad argument");
    F = m->frame_count;
    V = m->vertex_count;
    for (f = 0; f < F; f++)
        m->bad_vertex[f] = UINT32_MAX;
    run_workers(m, distorted, type, &st);
    if (st == DMC_OK)
        for (f = 0; f < F; f++)
            if (m->bad_vertex[f] != UINT32_MAX)
                return dmc_fail(err, DMC_ERROR_BAD_DATA,
                                "distorted: frame %u, vertex %u has a coordinate that is not finite", f,
                                m->bad_vertex[f]);
    if (st == DMC_ERROR_BAD_DATA) {
        for (f = 0; f < F; f++)
            if (m->bad_vertex[f] != UINT32_MAX)
                break;
        return dmc_fail(err, st, "distorted: frame %u, vertex %u has a coordinate that is not finite",
                        f, f < F ? m->bad_vertex[f] : 0);
    }
    if (st != DMC_OK)
        return dmc_fail(err, st, "out of memory for the metric's scratch space");

    for (f = 0; f < F; f++) {
        spat += m->spatial[f];
        err2 += m->sq_error[f];
        spread += m->sq_spread[f];
        if (m->max_error[f] > worst)
            worst = m->max_error[f];
    }
    for (f = 1; f < F; f++)
        temp += m->temporal[f];
    r->diameter = m->diameter;
    r->sted_spat = spat / ((double)V * F);
    r->sted_temp = F > 1 ? temp / ((double)V * (F - 1)) : 0.0;
    r->sted = sqrt(r->sted_spat * r->sted_spat + m->params.c * m->params.c * r->sted_temp * r->sted_temp);
    r->kg = spread > 0.0 ? 100.0 * sqrt(err2) / sqrt(spread) : (err2 > 0.0 ? HUGE_VAL : 0.0);
    r->max_error = worst / m->diameter;
    r->rms_error = sqrt(err2 / ((double)V * F)) / m->diameter;
    return DMC_OK;
}
