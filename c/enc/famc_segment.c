/*
 * famc_segment.c - FAMC's motion-based segmentation (famc.h): the mesh's
 * neighbours, the ridge-regularised affine fit, and the greedy half-edge
 * collapses over a heap of cluster-pair costs.
 */
#include "famc.h"

#include <math.h>
#include <stdlib.h>

/* ---- neighbours ----------------------------------------------------------------- */

static int compare_u64(const void *x, const void *y)
{
    uint64_t a = *(const uint64_t *)x, b = *(const uint64_t *)y;
    return a < b ? -1 : a > b;
}

dmc_status dmc_famc_neighbours(const dmc_alloc *alloc, uint32_t V, const uint32_t *triangles, uint32_t T,
                               uint32_t **off_out, uint32_t **nbr_out, dmc_error *err)
{
    size_t n = (size_t)T * 6, i, u = 0;
    uint64_t *pairs;
    uint32_t *off, *nbr, t, k;
    *off_out = *nbr_out = NULL;
    if ((uint64_t)T * 6 > SIZE_MAX / sizeof *pairs)
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "famc: %u triangles are too many", T);
    pairs = dmc_alloc_array(alloc, n + 1, sizeof *pairs);
    off = dmc_alloc_zeroed(alloc, (size_t)V + 1, sizeof *off);
    if (!pairs || !off) {
        dmc_free(alloc, pairs);
        dmc_free(alloc, off);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "famc: out of memory for the neighbours");
    }
    /* both directions of every triangle edge as (from << 32 | to), sorted, unique */
    for (t = 0; t < T; t++)
        for (k = 0; k < 3; k++) {
            uint32_t a = triangles[3 * (size_t)t + k], b = triangles[3 * (size_t)t + (k + 1) % 3];
            if (a >= V || b >= V) {
                dmc_free(alloc, pairs);
                dmc_free(alloc, off);
                return dmc_fail(err, DMC_ERROR_BAD_DATA, "famc: triangle %u names vertex %u of %u", t,
                                a >= V ? a : b, V);
            }
            if (a == b)
                continue;
            pairs[u++] = ((uint64_t)a << 32) | b;
            pairs[u++] = ((uint64_t)b << 32) | a;
        }
    qsort(pairs, u, sizeof *pairs, compare_u64);
    n = 0;
    for (i = 0; i < u; i++)
        if (i == 0 || pairs[i] != pairs[i - 1])
            pairs[n++] = pairs[i];
    nbr = dmc_alloc_array(alloc, n + 1, sizeof *nbr);
    if (!nbr) {
        dmc_free(alloc, pairs);
        dmc_free(alloc, off);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "famc: out of memory for the neighbours");
    }
    for (i = 0; i < n; i++) {
        off[(pairs[i] >> 32) + 1]++;
        nbr[i] = (uint32_t)pairs[i];
    }
    for (t = 0; t < V; t++)
        off[t + 1] += off[t];
    dmc_free(alloc, pairs);
    *off_out = off;
    *nbr_out = nbr;
    return DMC_OK;
}

/* ---- the affine fit ------------------------------------------------------------- */

/* Cholesky factor of a 4x4 SPD matrix (lower, row-major); 0 if not SPD. */
static int cholesky4(const double A[16], double L[16])
{
    int i, j, k;
    memset(L, 0, 16 * sizeof *L);
    for (j = 0; j < 4; j++) {
        double d = A[5 * j];
        for (k = 0; k < j; k++)
            d -= L[4 * j + k] * L[4 * j + k];
        if (!(d > 0.0))
            return 0;
        L[5 * j] = sqrt(d);
        for (i = j + 1; i < 4; i++) {
            double s = A[4 * i + j];
            for (k = 0; k < j; k++)
                s -= L[4 * i + k] * L[4 * j + k];
            L[4 * i + j] = s / L[5 * j];
        }
    }
    return 1;
}

int dmc_famc_ridge_inverse(const double P[16], double lambda, double R[16], double W[16])
{
    double A[16], L[16];
    int i, j, k;
    memcpy(A, P, sizeof A);
    for (i = 0; i < 3; i++)
        A[5 * i] += lambda;
    /* relative pivot floor: a set whose spread is lost in rounding is singular */
    if (!cholesky4(A, L) || !(L[0] * L[5] * L[10] * L[15] > 0.0))
        return 0;
    for (j = 0; j < 4; j++) { /* column j of A^-1: L L^T x = e_j */
        double y[4], x[4];
        for (i = 0; i < 4; i++) {
            double s = i == j ? 1.0 : 0.0;
            for (k = 0; k < i; k++)
                s -= L[4 * i + k] * y[k];
            y[i] = s / L[5 * i];
        }
        for (i = 3; i >= 0; i--) {
            double s = y[i];
            for (k = i + 1; k < 4; k++)
                s -= L[4 * k + i] * x[k];
            x[i] = s / L[5 * i];
        }
        for (i = 0; i < 4; i++)
            R[4 * i + j] = x[i];
    }
    if (W)
        for (i = 0; i < 4; i++)
            for (j = 0; j < 4; j++)
                W[4 * i + j] = R[4 * i + j] + lambda * (R[4 * i] * R[j] + R[4 * i + 1] * R[4 + j] +
                                                        R[4 * i + 2] * R[8 + j]);
    return 1;
}

/* ---- clusters ------------------------------------------------------------------- */

typedef struct adj_list {
    uint32_t *v, n, cap;
} adj_list;

typedef struct heap_entry {
    double cost;
    uint32_t a, b;   /* a < b */
    uint32_t va, vb; /* the clusters' versions when the cost was computed */
} heap_entry;

typedef struct seg_state {
    const dmc_alloc *alloc;
    uint32_t V, F;
    double lambda;
    double *P;      /* V * 16 */
    double *B;      /* V * F * 12 */
    double *Y;      /* V */
    uint32_t *size, *ver, *parent;
    unsigned char *alive;
    adj_list *adj;
    heap_entry *heap;
    size_t heap_n, heap_cap;
    int failed;     /* out of memory */
} seg_state;

static int entry_less(const heap_entry *x, const heap_entry *y)
{
    if (x->cost != y->cost)
        return x->cost < y->cost;
    if (x->a != y->a)
        return x->a < y->a;
    return x->b < y->b;
}

static void heap_push(seg_state *s, heap_entry e)
{
    size_t i;
    if (s->heap_n == s->heap_cap) {
        size_t cap = s->heap_cap ? 2 * s->heap_cap : 1024;
        heap_entry *h = dmc_alloc_array(s->alloc, cap, sizeof *h);
        if (!h) {
            s->failed = 1;
            return;
        }
        if (s->heap_n)
            memcpy(h, s->heap, s->heap_n * sizeof *h);
        dmc_free(s->alloc, s->heap);
        s->heap = h;
        s->heap_cap = cap;
    }
    i = s->heap_n++;
    while (i > 0 && entry_less(&e, &s->heap[(i - 1) / 2])) {
        s->heap[i] = s->heap[(i - 1) / 2];
        i = (i - 1) / 2;
    }
    s->heap[i] = e;
}

static heap_entry heap_pop(seg_state *s)
{
    heap_entry top = s->heap[0], last = s->heap[--s->heap_n];
    size_t i = 0, n = s->heap_n;
    for (;;) {
        size_t c = 2 * i + 1;
        if (c >= n)
            break;
        if (c + 1 < n && entry_less(&s->heap[c + 1], &s->heap[c]))
            c++;
        if (!entry_less(&s->heap[c], &last))
            break;
        s->heap[i] = s->heap[c];
        i = c;
    }
    if (n)
        s->heap[i] = last;
    return top;
}

/* Eq. 1 for the union of clusters a and b: the error of its best
 * regularised affine maps, summed over the frames. */
static double merged_cost(const seg_state *s, uint32_t a, uint32_t b)
{
    double P[16], R[16], W[16], G[16] = {0}, cost;
    const double *Ba = s->B + (size_t)a * s->F * 12, *Bb = s->B + (size_t)b * s->F * 12;
    uint32_t f;
    int i, j, r;
    for (i = 0; i < 16; i++)
        P[i] = s->P[16 * (size_t)a + i] + s->P[16 * (size_t)b + i];
    if (!dmc_famc_ridge_inverse(P, s->lambda, R, W))
        return s->Y[a] + s->Y[b];
    for (f = 0; f < s->F; f++) {
        double M[12];
        for (r = 0; r < 12; r++)
            M[r] = Ba[12 * (size_t)f + r] + Bb[12 * (size_t)f + r];
        for (i = 0; i < 4; i++)
            for (j = i; j < 4; j++)
                G[4 * i + j] += M[i] * M[j] + M[4 + i] * M[4 + j] + M[8 + i] * M[8 + j];
    }
    cost = s->Y[a] + s->Y[b];
    for (i = 0; i < 4; i++) {
        cost -= W[5 * i] * G[5 * i];
        for (j = i + 1; j < 4; j++)
            cost -= 2.0 * W[4 * i + j] * G[4 * i + j];
    }
    return cost > 0.0 ? cost : 0.0;
}

static void push_pair(seg_state *s, uint32_t a, uint32_t b)
{
    heap_entry e;
    if (a > b) {
        uint32_t t = a;
        a = b;
        b = t;
    }
    e.cost = merged_cost(s, a, b);
    e.a = a;
    e.b = b;
    e.va = s->ver[a];
    e.vb = s->ver[b];
    heap_push(s, e);
}

static int adj_find(const adj_list *l, uint32_t x)
{
    uint32_t i;
    for (i = 0; i < l->n; i++)
        if (l->v[i] == x)
            return (int)i;
    return -1;
}

static void adj_add(seg_state *s, adj_list *l, uint32_t x)
{
    if (l->n == l->cap) {
        uint32_t cap = l->cap ? 2 * l->cap : 8;
        uint32_t *v = dmc_alloc_array(s->alloc, cap, sizeof *v);
        if (!v) {
            s->failed = 1;
            return;
        }
        if (l->n)
            memcpy(v, l->v, l->n * sizeof *v);
        dmc_free(s->alloc, l->v);
        l->v = v;
        l->cap = cap;
    }
    l->v[l->n++] = x;
}

static void adj_remove(adj_list *l, uint32_t x)
{
    int i = adj_find(l, x);
    if (i >= 0)
        l->v[i] = l->v[--l->n];
}

/* Cluster o goes into cluster k: sums, sizes, and the cluster graph (o's
 * neighbours become k's). */
static void merge(seg_state *s, uint32_t k, uint32_t o)
{
    size_t F12 = (size_t)s->F * 12, i;
    double *Bk = s->B + k * F12;
    const double *Bo = s->B + o * F12;
    adj_list *lo = &s->adj[o];
    uint32_t j;
    for (i = 0; i < 16; i++)
        s->P[16 * (size_t)k + i] += s->P[16 * (size_t)o + i];
    for (i = 0; i < F12; i++)
        Bk[i] += Bo[i];
    s->Y[k] += s->Y[o];
    s->size[k] += s->size[o];
    s->parent[o] = k;
    s->alive[o] = 0;
    s->ver[k]++;
    adj_remove(&s->adj[k], o);
    for (j = 0; j < lo->n; j++) {
        uint32_t n = lo->v[j];
        if (n == k)
            continue;
        adj_remove(&s->adj[n], o);
        if (adj_find(&s->adj[n], k) < 0) {
            adj_add(s, &s->adj[n], k);
            adj_add(s, &s->adj[k], n);
        }
    }
    dmc_free(s->alloc, lo->v);
    lo->v = NULL;
    lo->n = lo->cap = 0;
}

static void state_free(seg_state *s)
{
    uint32_t i;
    if (s->adj)
        for (i = 0; i < s->V; i++)
            dmc_free(s->alloc, s->adj[i].v);
    dmc_free(s->alloc, s->adj);
    dmc_free(s->alloc, s->P);
    dmc_free(s->alloc, s->B);
    dmc_free(s->alloc, s->Y);
    dmc_free(s->alloc, s->size);
    dmc_free(s->alloc, s->ver);
    dmc_free(s->alloc, s->parent);
    dmc_free(s->alloc, s->alive);
    dmc_free(s->alloc, s->heap);
}

/* Every vertex a cluster of its own: its sums, relative to the centroid of
 * p0 (which keeps the normal equations well scaled). */
static int state_init(seg_state *s, const double *p0, const double *disp, const uint32_t *off,
                      const uint32_t *nbr)
{
    uint32_t V = s->V, F = s->F, i, f, j;
    double c[3] = {0, 0, 0};
    int a, r;
    s->P = dmc_alloc_array(s->alloc, (size_t)V * 16, sizeof *s->P);
    s->B = dmc_alloc_array(s->alloc, (size_t)V * F * 12, sizeof *s->B);
    s->Y = dmc_alloc_array(s->alloc, V, sizeof *s->Y);
    s->size = dmc_alloc_array(s->alloc, V, sizeof *s->size);
    s->ver = dmc_alloc_zeroed(s->alloc, V, sizeof *s->ver);
    s->parent = dmc_alloc_array(s->alloc, V, sizeof *s->parent);
    s->alive = dmc_alloc_array(s->alloc, V, sizeof *s->alive);
    s->adj = dmc_alloc_zeroed(s->alloc, V, sizeof *s->adj);
    if (!s->P || !s->B || !s->Y || !s->size || !s->ver || !s->parent || !s->alive || !s->adj)
        return 0;
    for (i = 0; i < V; i++)
        for (a = 0; a < 3; a++)
            c[a] += p0[3 * (size_t)i + a];
    for (a = 0; a < 3; a++)
        c[a] /= (double)V;
    for (i = 0; i < V; i++) {
        double p[4] = {p0[3 * (size_t)i] - c[0], p0[3 * (size_t)i + 1] - c[1], p0[3 * (size_t)i + 2] - c[2], 1.0};
        double yy = 0.0;
        for (a = 0; a < 4; a++)
            for (r = 0; r < 4; r++)
                s->P[16 * (size_t)i + 4 * a + r] = p[a] * p[r];
        for (f = 0; f < F; f++) {
            const double *y = disp + ((size_t)f * V + i) * 3;
            double *B = s->B + ((size_t)i * F + f) * 12;
            for (a = 0; a < 3; a++) {
                for (r = 0; r < 4; r++)
                    B[4 * a + r] = y[a] * p[r];
                yy += y[a] * y[a];
            }
        }
        s->Y[i] = yy;
        s->size[i] = 1;
        s->parent[i] = i;
        s->alive[i] = 1;
        for (j = off[i]; j < off[i + 1]; j++)
            adj_add(s, &s->adj[i], nbr[j]);
    }
    return !s->failed;
}

static uint32_t find_root(uint32_t *parent, uint32_t i)
{
    uint32_t r = i;
    while (parent[r] != r)
        r = parent[r];
    while (parent[i] != r) {
        uint32_t n = parent[i];
        parent[i] = r;
        i = n;
    }
    return r;
}

/* Clusters numbered by their lowest vertex. */
static uint32_t label(seg_state *s, uint32_t *cluster_of)
{
    uint32_t V = s->V, i, K = 0;
    uint32_t *id = s->ver; /* reused: the root's new number + 1 */
    for (i = 0; i < V; i++)
        id[i] = 0;
    for (i = 0; i < V; i++) {
        uint32_t r = find_root(s->parent, i);
        if (!id[r])
            id[r] = ++K;
        cluster_of[i] = id[r] - 1;
    }
    return K;
}

dmc_status dmc_famc_segment(const dmc_alloc *alloc, const dmc_famc_segment_params *params, uint32_t V,
                            uint32_t F, const double *p0, const double *disp, const uint32_t *off,
                            const uint32_t *nbr, uint32_t *cluster_of, uint32_t *cluster_count,
                            dmc_error *err)
{
    seg_state s;
    uint32_t i, j, K = V;
    double max_cost;
    if (!params || !p0 || !disp || !off || !nbr || !cluster_of || !cluster_count || !V || !F)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "famc: segmentation needs its arrays and counts");
    if (!(params->length > 0.0) || !(params->threshold >= 0.0) || !(params->ridge > 0.0))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "famc: segmentation length %g, threshold %g, ridge %g",
                        params->length, params->threshold, params->ridge);
    memset(&s, 0, sizeof s);
    s.alloc = alloc;
    s.V = V;
    s.F = F;
    s.lambda = params->ridge * params->length * params->length;
    max_cost = params->threshold * (double)F * params->length * params->length;
    if (!state_init(&s, p0, disp, off, nbr)) {
        state_free(&s);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "famc: out of memory for the segmentation of %u vertices",
                        V);
    }
    for (i = 0; i < V && !s.failed; i++)
        for (j = off[i]; j < off[i + 1]; j++)
            if (nbr[j] > i)
                push_pair(&s, i, nbr[j]);
    while (s.heap_n && !s.failed) {
        heap_entry e;
        uint32_t k, o;
        if (params->target_clusters && K <= params->target_clusters)
            break;
        e = heap_pop(&s);
        if (!s.alive[e.a] || !s.alive[e.b] || s.ver[e.a] != e.va || s.ver[e.b] != e.vb)
            continue; /* stale: one of the clusters has changed since */
        if (!params->target_clusters && e.cost > max_cost)
            break;
        k = s.size[e.b] > s.size[e.a] ? e.b : e.a;
        o = k == e.a ? e.b : e.a;
        merge(&s, k, o);
        K--;
        for (j = 0; j < s.adj[k].n && !s.failed; j++)
            push_pair(&s, k, s.adj[k].v[j]);
    }
    if (s.failed) {
        state_free(&s);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "famc: out of memory in the segmentation");
    }
    *cluster_count = label(&s, cluster_of);
    state_free(&s);
    return DMC_OK;
}
