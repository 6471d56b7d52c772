/*
 * famc_fit.c - FAMC's encoder pipeline (famc.h) after the segmentation:
 * the first frame's and the translations' quantisation, the clusters'
 * transforms, the skinning weights and the residuals, each quantised in a
 * closed loop: whatever follows a quantity sees its decoded value, computed
 * with the decoder's own functions (c/dec/famc_reconstruct.c).
 */
#include "basis.h" /* dmc_quantise */
#include "famc.h"

#include <math.h>
#include <stdlib.h>
#include <time.h>

void dmc_famc_params_default(dmc_famc_params *p)
{
    p->q_first = 4.0;
    p->q_translation = 8.0;
    p->q_transform = 5.0;
    p->q_weight = 5.0;
    p->q_residual = 4.0;
    p->threshold = 3.0;
    p->target_clusters = 0;
    p->max_influences = 4;
    p->ridge = 1e-3;
    p->segment_ridge = 1.0;
    p->dead_zone = 0.3;
}

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- the DCT and the quantiser --------------------------------------------------- */

#define FIT_BLOCK 256

void dmc_famc_dct_forward(const dmc_famc_dct *dct, const double *x, size_t series, double *c)
{
    uint32_t n = dct->n, k, t;
    size_t s0, s;
    for (s0 = 0; s0 < series; s0 += FIT_BLOCK) {
        size_t len = series - s0 < FIT_BLOCK ? series - s0 : FIT_BLOCK;
        for (k = 0; k < n; k++) {
            double *out = c + (size_t)k * series + s0;
            for (s = 0; s < len; s++)
                out[s] = 0.0;
            for (t = 0; t < n; t++) {
                double b = dct->basis[(size_t)k * n + t];
                const double *in = x + (size_t)t * series + s0;
                for (s = 0; s < len; s++)
                    out[s] += b * in[s];
            }
        }
    }
}

/* q[i] = round(x[i] / steps[i % period]) */
static void quantise(const double *x, size_t count, const double *steps, uint32_t period, int32_t *q)
{
    size_t i;
    for (i = 0; i < count; i++)
        q[i] = dmc_quantise(x[i], steps[i % period]);
}

/* The DCT coefficients' quantiser: a value rounds away from 0 only past
 * 0.5 + dead_zone steps (zeros are the cheapest symbols, and zeroed
 * high-frequency noise is what STED minds least). */
static void quantise_dead_zone(const double *x, size_t count, const double *steps, uint32_t period,
                               double dead_zone, int32_t *q)
{
    size_t i;
    for (i = 0; i < count; i++) {
        double t = x[i] / steps[i % period];
        q[i] = fabs(t) < 0.5 + dead_zone ? 0 : dmc_quantise(x[i], steps[i % period]);
    }
}

static int compare_i32(const void *x, const void *y)
{
    int32_t a = *(const int32_t *)x, b = *(const int32_t *)y;
    return a < b ? -1 : a > b;
}

double dmc_famc_entropy_bits(const dmc_alloc *alloc, const int32_t *q, size_t n)
{
    int32_t *c;
    size_t i, run = 0;
    double bits = 0.0;
    if (n == 0)
        return 0.0;
    c = dmc_alloc_array(alloc, n, sizeof *c);
    if (!c)
        return -1.0;
    memcpy(c, q, n * sizeof *c);
    qsort(c, n, sizeof *c, compare_i32);
    for (i = 0; i < n; i++) {
        run++;
        if (i + 1 == n || c[i + 1] != c[i]) {
            bits += (double)run * log2((double)n / (double)run);
            run = 0;
        }
    }
    dmc_free(alloc, c);
    return bits;
}

/* ---- the encoder's state ---------------------------------------------------------- */

typedef struct famc_enc {
    const dmc_famc_params *params;
    dmc_famc_result *r;
    const dmc_alloc *alloc;
    uint32_t V, F, K;
    const float *v;          /* the input, F * V * 3 */
    uint32_t *off, *nbr;     /* mesh neighbours */
    dmc_famc_dct dct;
    double *p0;              /* V * 3, decoded first frame */
    double *t;               /* F * 3, decoded translations */
    double *disp;            /* F * V * 3: v - t - p0 */
    double *origins;         /* K * 3 */
    double *a;               /* F * K * 12, decoded transforms */
    double *w;               /* the decoded weights, per list entry */
    double *big1, *big2;     /* F * max(3V, 12K) scratch each */
} famc_enc;

static void enc_free(famc_enc *e)
{
    const dmc_alloc *al = e->alloc;
    dmc_free(al, e->off);
    dmc_free(al, e->nbr);
    dmc_famc_dct_free(&e->dct, al);
    dmc_free(al, e->p0);
    dmc_free(al, e->t);
    dmc_free(al, e->disp);
    dmc_free(al, e->origins);
    dmc_free(al, e->a);
    dmc_free(al, e->w);
    dmc_free(al, e->big1);
    dmc_free(al, e->big2);
}

static dmc_status oom(dmc_error *err, const char *what)
{
    return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "famc: out of memory for %s", what);
}

/* l: the mean length of the distinct edges over all frames (as dmc's k);
 * the bounding box's diagonal for a mesh without edges, 1 if that is 0. */
static double edge_length(const famc_enc *e)
{
    uint32_t V = e->V, F = e->F, f, i, j;
    double sum = 0.0, lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}, d2 = 0;
    uint64_t count = 0;
    int a;
    for (f = 0; f < F; f++) {
        const float *p = e->v + (size_t)f * V * 3;
        for (i = 0; i < V; i++)
            for (j = e->off[i]; j < e->off[i + 1]; j++) {
                const float *x = p + 3 * (size_t)i, *y = p + 3 * (size_t)e->nbr[j];
                double dx = (double)x[0] - y[0], dy = (double)x[1] - y[1], dz = (double)x[2] - y[2];
                if (e->nbr[j] < i)
                    continue;
                sum += sqrt(dx * dx + dy * dy + dz * dz);
                count++;
            }
    }
    if (count && sum > 0.0)
        return sum / (double)count;
    for (i = 0; i < V; i++)
        for (a = 0; a < 3; a++) {
            double x = e->v[3 * (size_t)i + a];
            lo[a] = x < lo[a] ? x : lo[a];
            hi[a] = x > hi[a] ? x : hi[a];
        }
    for (a = 0; a < 3; a++)
        d2 += (hi[a] - lo[a]) * (hi[a] - lo[a]);
    return d2 > 0.0 ? sqrt(d2) : 1.0;
}

/* ---- first frame and translations ------------------------------------------------- */

static dmc_status code_first_frame(famc_enc *e, dmc_error *err)
{
    size_t n = (size_t)e->V * 3, i;
    double *x = e->big1;
    for (i = 0; i < n; i++)
        x[i] = e->v[i];
    quantise(x, n, &e->r->symbols.step_first, 1, e->r->first);
    e->p0 = dmc_alloc_array(e->alloc, n, sizeof *e->p0);
    if (!e->p0)
        return oom(err, "the first frame");
    dmc_famc_first_frame(&e->r->symbols, e->p0);
    return DMC_OK;
}

/* The global translations (the mean displacement from the first frame),
 * their DCT quantised, and the decoded ones. */
static dmc_status code_translations(famc_enc *e, dmc_error *err)
{
    uint32_t V = e->V, F = e->F, f, i;
    double *tau = e->big1, *coef = e->big2;
    int a;
    for (f = 0; f < F; f++)
        for (a = 0; a < 3; a++) {
            double s = 0.0;
            for (i = 0; i < V; i++)
                s += (double)e->v[((size_t)f * V + i) * 3 + a] - (double)e->v[3 * (size_t)i + a];
            tau[3 * (size_t)f + a] = s / (double)V;
        }
    dmc_famc_dct_forward(&e->dct, tau, 3, coef);
    quantise(coef, (size_t)F * 3, &e->r->symbols.step_translation, 1, e->r->translation);
    e->t = dmc_alloc_array(e->alloc, (size_t)F * 3, sizeof *e->t);
    if (!e->t)
        return oom(err, "the translations");
    dmc_famc_translations(&e->r->symbols, &e->dct, e->big2, e->t);
    return DMC_OK;
}

/* What the clusters' transforms and the weights are fitted to: each
 * frame's displacement from the decoded first frame, the decoded
 * translation removed. */
static dmc_status displacements(famc_enc *e, dmc_error *err)
{
    uint32_t V = e->V, F = e->F, f, i;
    int a;
    e->disp = dmc_alloc_array(e->alloc, (size_t)F * V * 3, sizeof *e->disp);
    if (!e->disp)
        return oom(err, "the displacements");
    for (f = 0; f < F; f++)
        for (i = 0; i < V; i++)
            for (a = 0; a < 3; a++) {
                size_t k = ((size_t)f * V + i) * 3 + a;
                e->disp[k] = ((double)e->v[k] - e->t[3 * (size_t)f + a]) - e->p0[3 * (size_t)i + a];
            }
    return DMC_OK;
}

/* ---- transforms ------------------------------------------------------------------- */

/* The decoder's centroids (each vertex's own cluster alone), and the RMS
 * distance of the vertices from them, which sets the linear part's step. */
static dmc_status origins(famc_enc *e, double *rms, dmc_error *err)
{
    dmc_famc_symbols view = e->r->symbols;
    uint32_t *ident = dmc_alloc_array(e->alloc, (size_t)e->V + 1, sizeof *ident);
    uint32_t *count = dmc_alloc_array(e->alloc, e->K, sizeof *count);
    uint32_t i;
    double s = 0.0;
    e->origins = dmc_alloc_array(e->alloc, (size_t)e->K * 3, sizeof *e->origins);
    if (!ident || !count || !e->origins) {
        dmc_free(e->alloc, ident);
        dmc_free(e->alloc, count);
        return oom(err, "the centroids");
    }
    for (i = 0; i <= e->V; i++)
        ident[i] = i;
    view.weight_offsets = ident;
    view.weight_cluster = e->r->cluster_of;
    dmc_famc_cluster_origins(&view, e->p0, count, e->origins);
    for (i = 0; i < e->V; i++) {
        const double *p = e->p0 + 3 * (size_t)i, *o = e->origins + 3 * (size_t)e->r->cluster_of[i];
        s += (p[0] - o[0]) * (p[0] - o[0]) + (p[1] - o[1]) * (p[1] - o[1]) + (p[2] - o[2]) * (p[2] - o[2]);
    }
    *rms = sqrt(s / (double)e->V);
    dmc_free(e->alloc, ident);
    dmc_free(e->alloc, count);
    return DMC_OK;
}

/* Eq. 4 per cluster and frame, about the cluster's centroid: the sums P
 * (per cluster) and B (per cluster and frame), then M = B R. Writes
 * F * K * 12 values to out. */
static dmc_status fit_transforms(famc_enc *e, double *out, dmc_error *err)
{
    uint32_t V = e->V, F = e->F, K = e->K, i, f, c;
    double lambda = e->params->ridge * e->r->edge_length * e->r->edge_length;
    double *P = dmc_alloc_zeroed(e->alloc, (size_t)K * 16, sizeof *P);
    int a, b, k;
    if (!P)
        return oom(err, "the transforms");
    memset(out, 0, (size_t)F * K * 12 * sizeof *out); /* B first, M in place */
    for (i = 0; i < V; i++) {
        const double *o = e->origins + 3 * (size_t)e->r->cluster_of[i], *q = e->p0 + 3 * (size_t)i;
        double p[4] = {q[0] - o[0], q[1] - o[1], q[2] - o[2], 1.0};
        c = e->r->cluster_of[i];
        for (a = 0; a < 4; a++)
            for (b = 0; b < 4; b++)
                P[16 * (size_t)c + 4 * a + b] += p[a] * p[b];
        for (f = 0; f < F; f++) {
            const double *y = e->disp + ((size_t)f * V + i) * 3;
            double *B = out + ((size_t)f * K + c) * 12;
            for (a = 0; a < 3; a++)
                for (b = 0; b < 4; b++)
                    B[4 * a + b] += y[a] * p[b];
        }
    }
    for (c = 0; c < K; c++) {
        double R[16];
        int ok = dmc_famc_ridge_inverse(P + 16 * (size_t)c, lambda, R, NULL);
        for (f = 0; f < F; f++) {
            double *B = out + ((size_t)f * K + c) * 12, M[12];
            for (a = 0; a < 3; a++)
                for (b = 0; b < 4; b++) {
                    double s = 0.0;
                    for (k = 0; k < 4 && ok; k++)
                        s += B[4 * a + k] * R[4 * k + b];
                    M[4 * a + b] = s;
                }
            memcpy(B, M, sizeof M);
        }
    }
    dmc_free(e->alloc, P);
    return DMC_OK;
}

static dmc_status code_transforms(famc_enc *e, dmc_error *err)
{
    dmc_famc_symbols *s = &e->r->symbols;
    size_t n = (size_t)e->F * e->K * 12;
    double steps[12];
    int r;
    dmc_status st = fit_transforms(e, e->big1, err);
    if (st != DMC_OK)
        return st;
    for (r = 0; r < 12; r++)
        steps[r] = r % 4 == 3 ? s->step_offset : s->step_linear;
    dmc_famc_dct_forward(&e->dct, e->big1, (size_t)e->K * 12, e->big2);
    e->r->transform = dmc_alloc_array(e->alloc, n, sizeof *e->r->transform);
    e->a = dmc_alloc_array(e->alloc, n, sizeof *e->a);
    if (!e->r->transform || !e->a)
        return oom(err, "the transforms");
    quantise_dead_zone(e->big2, n, steps, 12, e->params->dead_zone, e->r->transform);
    s->transform = e->r->transform;
    dmc_famc_transforms(s, &e->dct, e->big2, e->a);
    return DMC_OK;
}

/* ---- skinning weights ------------------------------------------------------------- */

typedef struct candidate {
    uint32_t cluster, votes;
} candidate;

/* Vertex i's candidates: its own cluster, then its 1-ring's other clusters
 * by the number of neighbours in them (ties: lower cluster), at most max. */
static uint32_t candidates(const famc_enc *e, uint32_t i, candidate *cand, uint32_t max)
{
    uint32_t n = 1, j, k, own = e->r->cluster_of[i];
    cand[0].cluster = own;
    cand[0].votes = 0;
    for (j = e->off[i]; j < e->off[i + 1]; j++) {
        uint32_t c = e->r->cluster_of[e->nbr[j]];
        if (c == own)
            continue;
        for (k = 1; k < n && cand[k].cluster != c; k++)
            ;
        if (k == n) {
            cand[n].cluster = c;
            cand[n].votes = 0;
            n++;
        }
        cand[k].votes++;
    }
    for (j = 2; j < n; j++) { /* insertion sort of cand[1..n-1] */
        candidate x = cand[j];
        for (k = j; k > 1 && (cand[k - 1].votes < x.votes ||
                              (cand[k - 1].votes == x.votes && cand[k - 1].cluster > x.cluster)); k--)
            cand[k] = cand[k - 1];
        cand[k] = x;
    }
    return n < max ? n : max;
}

/* Cluster c's decoded displacement of vertex i over all frames (3F, the
 * decoder's per-entry formula). */
static void cluster_displacement(const famc_enc *e, uint32_t c, uint32_t i, double *d)
{
    const double *p = e->p0 + 3 * (size_t)i, *o = e->origins + 3 * (size_t)c;
    double ux = p[0] - o[0], uy = p[1] - o[1], uz = p[2] - o[2];
    uint32_t f;
    int a;
    for (f = 0; f < e->F; f++)
        for (a = 0; a < 3; a++) {
            const double *A = e->a + ((size_t)f * e->K + c) * 12 + 4 * a;
            d[3 * (size_t)f + a] = ((A[0] * ux + A[1] * uy) + A[2] * uz) + A[3];
        }
}

/* Solves the n x n SPD system G x = h in place (Cholesky); 0 if not SPD. */
static int solve_spd(double *G, double *h, uint32_t n)
{
    uint32_t i, j, k;
    for (j = 0; j < n; j++) {
        double d = G[j * n + j];
        for (k = 0; k < j; k++)
            d -= G[j * n + k] * G[j * n + k];
        if (!(d > 0.0))
            return 0;
        G[j * n + j] = sqrt(d);
        for (i = j + 1; i < n; i++) {
            double s = G[i * n + j];
            for (k = 0; k < j; k++)
                s -= G[i * n + k] * G[j * n + k];
            G[i * n + j] = s / G[j * n + j];
        }
    }
    for (i = 0; i < n; i++) {
        for (k = 0; k < i; k++)
            h[i] -= G[i * n + k] * h[k];
        h[i] /= G[i * n + i];
    }
    for (i = n; i-- > 0;) {
        for (k = i + 1; k < n; k++)
            h[i] -= G[k * n + i] * h[k];
        h[i] /= G[i * n + i];
    }
    return 1;
}

/* Relative ridge on the weights (towards the vertex's own cluster alone):
 * keeps two neighbour clusters that move alike from large opposite weights. */
#define WEIGHT_RIDGE 1e-3

/* The least-squares weights of candidates 1..m-1 under sum w = 1 (w_0 = 1 -
 * the others): min |d_0 + sum_j w_j (d_j - d_0) - y|^2 over the 3F values
 * (d: m rows of 3F, y: 3F). */
static void fit_weights(size_t n3, uint32_t m, const double *d, const double *y, double *w)
{
    double G[DMC_FAMC_MAX_INFLUENCES * DMC_FAMC_MAX_INFLUENCES], trace = 0.0;
    uint32_t j, k, u = m - 1;
    size_t t;
    const double *d0 = d;
    for (j = 1; j < m; j++) {
        double h = 0.0;
        for (t = 0; t < n3; t++)
            h += (d[j * n3 + t] - d0[t]) * (y[t] - d0[t]);
        w[j - 1] = h;
        for (k = 1; k <= j; k++) {
            double g = 0.0;
            for (t = 0; t < n3; t++)
                g += (d[j * n3 + t] - d0[t]) * (d[k * n3 + t] - d0[t]);
            G[(j - 1) * u + (k - 1)] = G[(k - 1) * u + (j - 1)] = g;
        }
        trace += G[(j - 1) * u + (j - 1)];
    }
    for (j = 0; j < u; j++)
        G[j * u + j] += WEIGHT_RIDGE * trace / u + 1e-300;
    if (!solve_spd(G, w, u))
        for (j = 0; j < u; j++)
            w[j] = 0.0;
}

/* A growable array of list entries. */
typedef struct entry_list {
    uint32_t *cluster;
    int32_t *weight;
    size_t n, cap;
} entry_list;

static int list_reserve(const dmc_alloc *al, entry_list *l, size_t need)
{
    uint32_t *c;
    int32_t *w;
    size_t cap;
    if (need <= l->cap)
        return 1;
    cap = l->cap ? 2 * l->cap : 1024;
    while (cap < need)
        cap *= 2;
    c = dmc_alloc_array(al, cap, sizeof *c);
    w = dmc_alloc_array(al, cap, sizeof *w);
    if (!c || !w) {
        dmc_free(al, c);
        dmc_free(al, w);
        return 0;
    }
    if (l->n) {
        memcpy(c, l->cluster, l->n * sizeof *c);
        memcpy(w, l->weight, l->n * sizeof *w);
    }
    dmc_free(al, l->cluster);
    dmc_free(al, l->weight);
    l->cluster = c;
    l->weight = w;
    l->cap = cap;
    return 1;
}

/* Per vertex: candidates, weights fitted to the decoded transforms,
 * quantised; clusters whose weight rounds to 0 are dropped (the own
 * cluster stays first, its weight implied). Then the decoded weights. */
static dmc_status code_weights(famc_enc *e, dmc_error *err)
{
    uint32_t V = e->V, F = e->F, max = e->params->max_influences, i, j, f;
    size_t n3 = (size_t)F * 3, extra = 0;
    dmc_famc_result *r = e->r;
    candidate *many = NULL;
    double w[DMC_FAMC_MAX_INFLUENCES];
    double *d = dmc_alloc_array(e->alloc, n3 * max, sizeof *d), *y = dmc_alloc_array(e->alloc, n3, sizeof *y);
    entry_list l = {NULL, NULL, 0, 0};
    uint32_t degree = 0;
    for (i = 0; i < V; i++)
        degree = e->off[i + 1] - e->off[i] > degree ? e->off[i + 1] - e->off[i] : degree;
    many = dmc_alloc_array(e->alloc, (size_t)degree + 1, sizeof *many);
    r->weight_offsets = dmc_alloc_array(e->alloc, (size_t)V + 1, sizeof *r->weight_offsets);
    if (!d || !y || !many || !r->weight_offsets)
        goto fail;
    r->weight_offsets[0] = 0;
    for (i = 0; i < V; i++) {
        uint32_t m = candidates(e, i, many, max);
        if (!list_reserve(e->alloc, &l, l.n + m))
            goto fail;
        for (j = 0; j < m; j++)
            cluster_displacement(e, many[j].cluster, i, d + j * n3);
        for (f = 0; f < F; f++)
            memcpy(y + 3 * (size_t)f, e->disp + ((size_t)f * V + i) * 3, 3 * sizeof *y);
        if (m > 1)
            fit_weights(n3, m, d, y, w);
        l.cluster[l.n] = many[0].cluster;
        l.weight[l.n++] = 0; /* implied */
        for (j = 1; j < m; j++) {
            int32_t q = dmc_quantise(w[j - 1], r->symbols.step_weight);
            if (q == 0)
                continue;
            l.cluster[l.n] = many[j].cluster;
            l.weight[l.n++] = q;
        }
        r->weight_offsets[i + 1] = (uint32_t)l.n;
    }
    dmc_free(e->alloc, d);
    dmc_free(e->alloc, y);
    dmc_free(e->alloc, many);
    d = y = NULL;
    many = NULL;
    /* the symbols: all clusters, the weights of all but each vertex's first */
    r->weight_cluster = l.cluster;
    l.cluster = NULL;
    r->weight = dmc_alloc_array(e->alloc, l.n - V + 1, sizeof *r->weight);
    e->w = dmc_alloc_array(e->alloc, l.n, sizeof *e->w);
    if (!r->weight || !e->w)
        goto fail;
    for (i = 0; i < V; i++)
        for (j = r->weight_offsets[i] + 1; j < r->weight_offsets[i + 1]; j++)
            r->weight[extra++] = l.weight[j];
    dmc_free(e->alloc, l.weight);
    r->symbols.weight_offsets = r->weight_offsets;
    r->symbols.weight_cluster = r->weight_cluster;
    r->symbols.weight = r->weight;
    dmc_famc_weights(&r->symbols, e->w);
    return DMC_OK;
fail:
    dmc_free(e->alloc, d);
    dmc_free(e->alloc, y);
    dmc_free(e->alloc, many);
    dmc_free(e->alloc, l.cluster);
    dmc_free(e->alloc, l.weight);
    return oom(err, "the weights");
}

/* ---- residuals -------------------------------------------------------------------- */

/* The prediction of every frame with the decoded quantities (big1), the
 * residuals' DCT quantised, and the closed-loop positions: the prediction
 * plus the decoded residuals, through the decoder's functions. */
static dmc_status code_residuals(famc_enc *e, dmc_error *err)
{
    uint32_t V = e->V, F = e->F, f;
    size_t V3 = (size_t)V * 3, n = (size_t)F * V3, k;
    dmc_famc_result *r = e->r;
    double *pred = e->big1, *eps = e->disp; /* the displacements are no longer needed */
    r->residual = dmc_alloc_array(e->alloc, n, sizeof *r->residual);
    r->positions = dmc_alloc_array(e->alloc, n, sizeof *r->positions);
    if (!r->residual || !r->positions)
        return oom(err, "the residuals");
    for (f = 0; f < F; f++)
        dmc_famc_predict_frame(&r->symbols, e->p0, e->origins, e->a + (size_t)f * e->K * 12,
                               e->t + 3 * (size_t)f, e->w, pred + f * V3);
    for (k = 0; k < n; k++)
        eps[k] = (double)e->v[k] - pred[k];
    dmc_famc_dct_forward(&e->dct, eps, V3, e->big2);
    quantise_dead_zone(e->big2, n, &r->symbols.step_residual, 1, e->params->dead_zone, r->residual);
    r->symbols.residual = r->residual;
    dmc_famc_residuals(&r->symbols, &e->dct, e->big2, eps);
    for (f = 0; f < F; f++)
        if (dmc_famc_add_residuals(V3, pred + f * V3, eps + f * V3, r->positions + f * V3) < V3)
            return dmc_fail(err, DMC_ERROR_BAD_DATA, "famc: frame %u's reconstruction leaves float's range", f);
    return DMC_OK;
}

/* ---- the pipeline ----------------------------------------------------------------- */

static dmc_status check_input(const dmc_famc_params *p, uint32_t V, uint32_t F, const float *positions,
                              const uint32_t *triangles, uint32_t T, dmc_famc_result **out, dmc_error *err)
{
    const double q[5] = {p ? p->q_first : 0, p ? p->q_translation : 0, p ? p->q_transform : 0,
                         p ? p->q_weight : 0, p ? p->q_residual : 0};
    size_t i, n;
    int k;
    if (!p || !positions || !out || (T && !triangles) || !V || !F)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "famc: NULL input or no vertices or frames");
    for (k = 0; k < 5; k++)
        if (!(q[k] >= -30.0 && q[k] <= 40.0))
            return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "famc: step exponent %g outside -30..40", q[k]);
    if (!(p->threshold >= 0.0 && p->threshold < 1e300) || !(p->ridge > 0.0 && p->ridge < 1e300) ||
        !(p->segment_ridge > 0.0 && p->segment_ridge < 1e300) ||
        !(p->dead_zone >= 0.0 && p->dead_zone <= 0.5) || p->max_influences < 1 || p->max_influences > DMC_FAMC_MAX_INFLUENCES)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "famc: threshold %g, ridge %g, dead_zone %g, max_influences %u out of range", p->threshold,
                        p->ridge, p->dead_zone, p->max_influences);
    if (F > DMC_FAMC_MAX_FRAMES)
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "famc: %u frames (at most %u)", F, DMC_FAMC_MAX_FRAMES);
    if ((uint64_t)V * F * 3 > ((uint64_t)1 << 40) || (uint64_t)V * F * 12 > SIZE_MAX / sizeof(double))
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "famc: %u frames of %u vertices are too many", F, V);
    n = (size_t)V * F * 3;
    for (i = 0; i < n; i++)
        if (!(fabs(positions[i]) <= 3.4e38f))
            return dmc_fail(err, DMC_ERROR_BAD_DATA, "famc: position %zu (frame %zu) is not finite", i,
                            i / ((size_t)V * 3));
    return DMC_OK;
}

/* Allocates the result and the arrays whose sizes are known up front. */
static dmc_status start(famc_enc *e, const dmc_allocator *allocator, dmc_error *err)
{
    dmc_famc_result *r;
    dmc_alloc al;
    size_t V = e->V, F = e->F;
    dmc_alloc_init(&al, allocator);
    r = dmc_alloc_zeroed(&al, 1, sizeof *r);
    if (!r)
        return oom(err, "the result");
    r->alloc = al;
    e->r = r;
    e->alloc = &r->alloc;
    r->first = dmc_alloc_array(e->alloc, V * 3, sizeof *r->first);
    r->translation = dmc_alloc_array(e->alloc, F * 3, sizeof *r->translation);
    r->cluster_of = dmc_alloc_array(e->alloc, V, sizeof *r->cluster_of);
    e->big1 = dmc_alloc_array(e->alloc, F * V * 3, sizeof *e->big1);
    e->big2 = dmc_alloc_array(e->alloc, F * V * 3, sizeof *e->big2);
    if (!r->first || !r->translation || !r->cluster_of || !e->big1 || !e->big2)
        return oom(err, "the encoder");
    r->symbols.vertex_count = e->V;
    r->symbols.frame_count = e->F;
    r->symbols.first = r->first;
    r->symbols.translation = r->translation;
    return DMC_OK;
}

/* A step exponent the header can hold: a whole number of 256ths of an
 * octave within int16. */
static int exponent_code(double q, int16_t *out)
{
    double e = 256.0 * q;
    if (!(e == floor(e) && e >= -32768.0 && e <= 32767.0))
        return 0;
    *out = (int16_t)e;
    return 1;
}

/* The steps: through the stream's step code (the decoder's own arithmetic)
 * when every exponent is a whole number of 256ths, else by pow (not
 * codable). */
static void set_steps(famc_enc *e)
{
    const dmc_famc_params *p = e->params;
    dmc_famc_symbols *s = &e->r->symbols;
    dmc_famc_step_code *code = &e->r->step_code;
    double l = e->r->edge_length;
    code->length = l;
    code->linear_divisor = l; /* until the clusters are known */
    e->r->step_code_ok = exponent_code(p->q_first, &code->first) &&
                         exponent_code(p->q_translation, &code->translation) &&
                         exponent_code(p->q_transform, &code->transform) &&
                         exponent_code(p->q_weight, &code->weight) && exponent_code(p->q_residual, &code->residual);
    if (e->r->step_code_ok) {
        dmc_famc_step_code_apply(code, s);
        return;
    }
    s->step_first = l * pow(2.0, -p->q_first);
    s->step_translation = l * pow(2.0, -p->q_translation);
    s->step_offset = l * pow(2.0, -p->q_transform);
    s->step_linear = s->step_offset / l; /* until the clusters are known */
    s->step_weight = pow(2.0, -p->q_weight);
    s->step_residual = l * pow(2.0, -p->q_residual);
}

static dmc_status segment(famc_enc *e, dmc_error *err)
{
    dmc_famc_segment_params sp;
    double t0 = now_seconds(), rms = 0.0;
    dmc_status st;
    sp.length = e->r->edge_length;
    sp.threshold = e->params->threshold;
    sp.target_clusters = e->params->target_clusters;
    sp.ridge = e->params->segment_ridge;
    st = dmc_famc_segment(e->alloc, &sp, e->V, e->F, e->p0, e->disp, e->off, e->nbr, e->r->cluster_of, &e->K,
                          err);
    e->r->segment_seconds = now_seconds() - t0;
    if (st != DMC_OK)
        return st;
    e->r->symbols.cluster_count = e->K;
    /* the big scratch arrays must also hold F K 12 values */
    if ((size_t)e->K * 12 > (size_t)e->V * 3) {
        dmc_free(e->alloc, e->big1);
        dmc_free(e->alloc, e->big2);
        e->big1 = dmc_alloc_array(e->alloc, (size_t)e->F * e->K * 12, sizeof *e->big1);
        e->big2 = dmc_alloc_array(e->alloc, (size_t)e->F * e->K * 12, sizeof *e->big2);
        if (!e->big1 || !e->big2)
            return oom(err, "the transforms");
    }
    st = origins(e, &rms, err);
    if (st == DMC_OK) {
        e->r->step_code.linear_divisor = rms > e->r->edge_length ? rms : e->r->edge_length;
        e->r->symbols.step_linear = e->r->symbols.step_offset / e->r->step_code.linear_divisor;
    }
    return st;
}

dmc_status dmc_famc_encode(const dmc_famc_params *params, uint32_t V, uint32_t F, const float *positions,
                           const uint32_t *triangles, uint32_t T, const dmc_allocator *allocator,
                           dmc_famc_result **out, dmc_error *err)
{
    famc_enc e;
    dmc_status st;
    double t0;
    if (out)
        *out = NULL;
    st = check_input(params, V, F, positions, triangles, T, out, err);
    if (st != DMC_OK)
        return st;
    memset(&e, 0, sizeof e);
    e.params = params;
    e.V = V;
    e.F = F;
    e.v = positions;
    st = start(&e, allocator, err);
    if (st == DMC_OK)
        st = dmc_famc_neighbours(e.alloc, V, triangles, T, &e.off, &e.nbr, err);
    if (st == DMC_OK)
        st = dmc_famc_dct_init(&e.dct, e.alloc, F, err);
    if (st == DMC_OK) {
        e.r->edge_length = edge_length(&e);
        set_steps(&e);
        st = code_first_frame(&e, err);
    }
    t0 = now_seconds();
    if (st == DMC_OK)
        st = code_translations(&e, err);
    if (st == DMC_OK)
        st = displacements(&e, err);
    if (st == DMC_OK)
        st = segment(&e, err);
    if (st == DMC_OK)
        st = code_transforms(&e, err);
    if (st == DMC_OK)
        st = code_weights(&e, err);
    if (st == DMC_OK)
        st = code_residuals(&e, err);
    if (e.r)
        e.r->fit_seconds = now_seconds() - t0 - e.r->segment_seconds;
    enc_free(&e);
    if (st != DMC_OK) {
        dmc_famc_result_destroy(e.r);
        return st;
    }
    *out = e.r;
    return DMC_OK;
}

void dmc_famc_result_destroy(dmc_famc_result *r)
{
    dmc_alloc al;
    if (!r)
        return;
    al = r->alloc;
    dmc_free(&al, r->first);
    dmc_free(&al, r->translation);
    dmc_free(&al, r->transform);
    dmc_free(&al, r->weight);
    dmc_free(&al, r->residual);
    dmc_free(&al, r->weight_offsets);
    dmc_free(&al, r->weight_cluster);
    dmc_free(&al, r->cluster_of);
    dmc_free(&al, r->positions);
    dmc_free(&al, r);
}

dmc_status dmc_famc_result_reconstruct(const dmc_famc_result *result, float *positions, dmc_error *err)
{
    if (!result)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "famc: NULL result");
    return dmc_famc_reconstruct(&result->symbols, &result->alloc, positions, err);
}
