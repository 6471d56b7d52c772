/*
 * famc_stream.c - FAMC mode's coded stream (famc_stream.h): the header,
 * the binarisation and the adaptive contexts, written once for both
 * directions (dmc_famc_walk; c/enc/famc_code.c drives it to encode), and
 * the hostile-input decoder.
 */
#include "famc_stream.h"

#include <math.h>

/* ---- adaptive binary contexts ----------------------------------------------------- */

/* Two estimates of P(bit = 0) in 1/65536 and the count of bits seen. Both
 * adapt at 1/4 while the context is young and slow down as the count
 * grows (about a running average), the slow one to 1/256, the fast one
 * only to 1/16; the coder gets their mean. On the shared sequences this
 * codes 1-4% below either alone and below the range coder's fixed 1/16:
 * the statistics drift along the frequencies and across the mesh. The
 * probability handed to the coder is clamped to [15, 4081] / 4096, so a
 * decision costs at least 1/190 bit (FORMAT.md "Limits", rule 1). */
typedef struct famc_bit {
    uint16_t fast, slow;
    uint16_t n;
} famc_bit;

#define FAMC_RATE_FAST 4
#define FAMC_RATE_MAX 8
#define FAMC_P_MIN 15u
#define FAMC_P_MAX 4081u

static unsigned ilog2_u64(uint64_t x) /* floor(log2 x), x >= 1 */
{
    unsigned n = 0;
    while (x >> 1) {
        x >>= 1;
        n++;
    }
    return n;
}

static void bit_init(famc_bit *b, size_t count)
{
    size_t i;
    for (i = 0; i < count; i++) {
        b[i].fast = b[i].slow = 32768;
        b[i].n = 0;
    }
}

static uint16_t adapt(uint16_t p, unsigned bit, unsigned shift)
{
    return bit ? (uint16_t)(p - (p >> shift)) : (uint16_t)(p + ((65536u - p) >> shift));
}

static unsigned code_bit(dmc_famc_coder *c, famc_bit *b, unsigned bit)
{
    uint32_t p12 = ((uint32_t)b->fast + b->slow) >> 5;
    unsigned shift = 1 + ilog2_u64((uint64_t)b->n + 2);
    dmc_prob tmp;
    p12 = p12 < FAMC_P_MIN ? FAMC_P_MIN : p12 > FAMC_P_MAX ? FAMC_P_MAX : p12;
    tmp = (dmc_prob)p12;
    if (c->enc)
        DMC_RC_ENCODE_BIT(c->enc, &tmp, bit);
    else
        bit = dmc_rc_decode_bit(c->dec, &tmp);
    shift = shift > FAMC_RATE_MAX ? FAMC_RATE_MAX : shift;
    b->slow = adapt(b->slow, bit, shift);
    b->fast = adapt(b->fast, bit, shift < FAMC_RATE_FAST ? shift : FAMC_RATE_FAST);
    if (b->n < 1000)
        b->n++;
    return bit;
}

/* `bits` (<= 32) equiprobable bits of v, most significant first. */
static uint32_t code_bypass(dmc_famc_coder *c, uint32_t v, unsigned bits)
{
    if (!bits)
        return 0;
    if (c->enc) {
        DMC_RC_ENCODE_DIRECT(c->enc, v, bits);
        return v;
    }
    return dmc_rc_decode_direct(c->dec, bits);
}

static int coder_failed(const dmc_famc_coder *c)
{
    return c->dec && c->dec->error;
}

/* ---- integers ---------------------------------------------------------------------- */

/* Magnitudes stay below 2^(FAMC_MAX_EXPONENT + 1): int32 symbols and
 * their first-frame prediction differences (< 2^34) fit. */
#define FAMC_MAX_EXPONENT 40
#define FAMC_EXPONENT_CONTEXTS 18

/* An integer's contexts: zero flag, sign, the unary exponent n =
 * floor(log2 |v|) (bit j: n > j; bits past the last share its context;
 * no terminating bit after 40 ones), the mantissa's top bit per exponent
 * and its second bit per exponent and top bit (the magnitudes still fall
 * within an octave); the other mantissa bits are bypass. */
typedef struct famc_int {
    famc_bit zero, sign, exponent[FAMC_EXPONENT_CONTEXTS], mantissa[FAMC_EXPONENT_CONTEXTS],
        second[2 * FAMC_EXPONENT_CONTEXTS];
} famc_int;

static void int_init(famc_int *m, size_t count)
{
    size_t i;
    for (i = 0; i < count; i++) {
        bit_init(&m[i].zero, 1);
        bit_init(&m[i].sign, 1);
        bit_init(m[i].exponent, FAMC_EXPONENT_CONTEXTS);
        bit_init(m[i].mantissa, FAMC_EXPONENT_CONTEXTS);
        bit_init(m[i].second, 2 * FAMC_EXPONENT_CONTEXTS);
    }
}

static uint64_t code_magnitude(dmc_famc_coder *c, famc_int *m, uint64_t v)
{
    unsigned n = 0, j, low, ctx;
    uint64_t rest;
    if (c->enc)
        n = ilog2_u64(v);
    for (j = 0; j < FAMC_MAX_EXPONENT; j++)
        if (!code_bit(c, &m->exponent[j < FAMC_EXPONENT_CONTEXTS ? j : FAMC_EXPONENT_CONTEXTS - 1], n > j))
            break;
    n = j;
    if (n == 0)
        return 1;
    ctx = n < FAMC_EXPONENT_CONTEXTS ? n : FAMC_EXPONENT_CONTEXTS - 1;
    rest = code_bit(c, &m->mantissa[ctx], (unsigned)((v >> (n - 1)) & 1u));
    low = n - 1;
    if (low) { /* the next bit too: the distribution still falls across the octave */
        rest = (rest << 1) | code_bit(c, &m->second[2 * ctx + (unsigned)rest], (unsigned)((v >> (n - 2)) & 1u));
        low--;
    }
    if (low > 32) {
        rest = (rest << (low - 32)) | code_bypass(c, (uint32_t)((v >> 32) & ((1u << (low - 32)) - 1u)), low - 32);
        low = 32;
    }
    rest = (rest << low) | code_bypass(c, (uint32_t)(v & (low == 32 ? 0xFFFFFFFFu : (1u << low) - 1u)), low);
    return ((uint64_t)1 << n) | rest;
}

static int64_t code_int(dmc_famc_coder *c, famc_int *m, int64_t v)
{
    unsigned neg;
    uint64_t mag;
    if (!code_bit(c, &m->zero, v != 0))
        return 0;
    neg = code_bit(c, &m->sign, v < 0);
    mag = code_magnitude(c, m, v < 0 ? (uint64_t)0 - (uint64_t)v : (uint64_t)v);
    return neg ? -(int64_t)mag : (int64_t)mag;
}

/* ---- contexts from what is already decoded ---------------------------------------- */

#define FAMC_BANDS 8
#define FAMC_CLASSES 16
#define FAMC_MAG_CAP ((uint64_t)1 << 20)

/* DCT band floor(log2(k + 1)), the last collecting the rest. */
static unsigned band_of(uint32_t k)
{
    unsigned b = ilog2_u64((uint64_t)k + 1);
    return b < FAMC_BANDS ? b : FAMC_BANDS - 1;
}

static uint64_t mag_of(int64_t v)
{
    uint64_t m = v < 0 ? (uint64_t)0 - (uint64_t)v : (uint64_t)v;
    return m < FAMC_MAG_CAP ? m : FAMC_MAG_CAP;
}

/* A weighted mean of neighbouring magnitudes, accumulated in integers. */
typedef struct famc_mean {
    uint64_t num, den;
} famc_mean;

static void mean_add(famc_mean *e, uint64_t mag, uint64_t weight)
{
    e->num += mag * weight;
    e->den += weight;
}

/* The context class of a mean: 0 for none or 0, else 1 + floor(log2(16
 * mean)), capped: classes double from a sixteenth. */
static unsigned class_of(const famc_mean *e)
{
    uint64_t e16;
    unsigned c;
    if (!e->den)
        return 0;
    e16 = 16 * e->num / e->den;
    if (!e16)
        return 0;
    c = 1 + ilog2_u64(e16);
    return c < FAMC_CLASSES ? c : FAMC_CLASSES - 1;
}

/* ---- the walk's state ------------------------------------------------------------- */

#define FAMC_CONTEXT_NEIGHBOURS 8
#define FAMC_RESIDUAL_CLASSES 8

typedef struct famc_models {
    famc_int first[2][3][FAMC_CLASSES];           /* parallelogram or not, axis */
    famc_int translation[FAMC_BANDS][FAMC_CLASSES];
    famc_int transform[2][2][FAMC_BANDS][FAMC_CLASSES]; /* linear, offset; parent or not */
    famc_int residual[FAMC_BANDS][FAMC_RESIDUAL_CLASSES][FAMC_RESIDUAL_CLASSES]; /* time, space */
    famc_int weight[3];
    famc_bit own_candidate[4], own_new[2];
    famc_bit extra_count[4][DMC_FAMC_MAX_INFLUENCES], extra_candidate[4];
} famc_models;

typedef struct famc_walk {
    dmc_famc_coder *c;
    const dmc_alloc *alloc;
    const dmc_famc_header *h;
    const dmc_famc_mesh *mesh;
    dmc_famc_symbols *s;
    famc_models *m;
    uint32_t *off, *nbr;   /* the mesh's neighbours (CSR, sorted, distinct), or NULL */
    uint32_t *coff, *cnbr; /* each vertex's context neighbours: earlier ones, at most 8 */
    dmc_error *err;
} famc_walk;

static dmc_status walk_oom(famc_walk *w, const char *what)
{
    return dmc_fail(w->err, DMC_ERROR_OUT_OF_MEMORY, "famc: out of memory for %s", what);
}

/* The distinct neighbours of every vertex from the triangles, sorted. */
static dmc_status build_neighbours(famc_walk *w)
{
    uint32_t V = w->h->vertex_count, T = w->mesh->triangle_count, t, k, i;
    const uint32_t *tri = w->mesh->triangles;
    uint32_t *fill;
    size_t n = (size_t)T * 6, j;
    if ((uint64_t)T * 6 > UINT32_MAX)
        return dmc_fail(w->err, DMC_ERROR_TOO_LARGE, "famc: %u triangles are too many", T);
    w->off = dmc_alloc_zeroed(w->alloc, (size_t)V + 1, sizeof *w->off);
    w->nbr = dmc_alloc_array(w->alloc, n + 1, sizeof *w->nbr);
    fill = dmc_alloc_zeroed(w->alloc, (size_t)V + 1, sizeof *fill);
    if (!w->off || !w->nbr || !fill) {
        dmc_free(w->alloc, fill);
        return walk_oom(w, "the neighbours");
    }
    for (t = 0; t < T; t++)
        for (k = 0; k < 3; k++) {
            uint32_t a = tri[3 * (size_t)t + k];
            if (a >= V) {
                dmc_free(w->alloc, fill);
                return dmc_fail(w->err, DMC_ERROR_INVALID_ARGUMENT, "famc: triangle %u names vertex %u of %u", t,
                                a, V);
            }
            w->off[a + 1] += 2;
        }
    for (i = 0; i < V; i++)
        w->off[i + 1] += w->off[i];
    for (t = 0; t < T; t++)
        for (k = 0; k < 3; k++) {
            uint32_t a = tri[3 * (size_t)t + k];
            w->nbr[w->off[a] + fill[a]++] = tri[3 * (size_t)t + (k + 1) % 3];
            w->nbr[w->off[a] + fill[a]++] = tri[3 * (size_t)t + (k + 2) % 3];
        }
    /* sort each list, drop repeats and the vertex itself, compact */
    j = 0;
    for (i = 0; i < V; i++) {
        uint32_t b = w->off[i], e = w->off[i + 1], x;
        dmc_sort_u32(w->nbr + b, e - b);
        w->off[i] = (uint32_t)j;
        for (x = b; x < e; x++)
            if (w->nbr[x] != i && (x == b || w->nbr[x] != w->nbr[x - 1]))
                w->nbr[j++] = w->nbr[x];
    }
    w->off[V] = (uint32_t)j;
    dmc_free(w->alloc, fill);
    return DMC_OK;
}

/* Context neighbours: the (up to 8) latest earlier mesh neighbours, else
 * the parallelogram's vertices, else the previous vertex. */
static dmc_status build_context_neighbours(famc_walk *w)
{
    uint32_t V = w->h->vertex_count, i, j;
    size_t n = 0;
    w->coff = dmc_alloc_array(w->alloc, (size_t)V + 1, sizeof *w->coff);
    w->cnbr = dmc_alloc_array(w->alloc, (size_t)V * FAMC_CONTEXT_NEIGHBOURS + 1, sizeof *w->cnbr);
    if (!w->coff || !w->cnbr)
        return walk_oom(w, "the context neighbours");
    for (i = 0; i < V; i++) {
        size_t start = n;
        w->coff[i] = (uint32_t)n;
        if (w->off) {
            for (j = w->off[i + 1]; j-- > w->off[i] && n - start < FAMC_CONTEXT_NEIGHBOURS;)
                if (w->nbr[j] < i)
                    w->cnbr[n++] = w->nbr[j];
        } else if (w->mesh->predictors && w->mesh->predictors[3 * (size_t)i] < i &&
                   w->mesh->predictors[3 * (size_t)i + 1] < i && w->mesh->predictors[3 * (size_t)i + 2] < i) {
            for (j = 0; j < 3; j++)
                w->cnbr[n++] = w->mesh->predictors[3 * (size_t)i + j];
        }
        if (n == start && i > 0)
            w->cnbr[n++] = i - 1;
    }
    w->coff[V] = (uint32_t)n;
    return DMC_OK;
}

/* Reads or writes one int32 symbol: q[idx] is read when encoding, the
 * coded value returned (decoding: checked against int32). */
static int32_t symbol_in(const famc_walk *w, const int32_t *q, size_t idx)
{
    return w->c->enc ? q[idx] : 0;
}

static int store(famc_walk *w, int32_t *q, size_t idx, int64_t v, const char *field)
{
    if (v < INT32_MIN || v > INT32_MAX) {
        dmc_fail(w->err, DMC_ERROR_FORMAT, "famc: %s symbol %zu is out of range", field, idx);
        return 0;
    }
    if (!w->c->enc)
        q[idx] = (int32_t)v;
    return 1;
}

static dmc_status ended(const famc_walk *w, const char *part)
{
    if (coder_failed(w->c))
        return dmc_fail(w->err, DMC_ERROR_FORMAT, "famc: the coded stream ends inside the %s", part);
    return DMC_OK;
}

/* ---- 1. the first frame ---------------------------------------------------------- */

/* The integer prediction of vertex i: the parallelogram when it has one
 * (all three vertices earlier), else the previous vertex, else 0. */
static int64_t first_prediction(const famc_walk *w, const int32_t *q, uint32_t i, uint32_t a, int *para)
{
    const uint32_t *p = w->mesh ? w->mesh->predictors : NULL;
    *para = 0;
    if ((w->h->flags & DMC_FAMC_FLAG_PARALLELOGRAM) && p && p[3 * (size_t)i] < i && p[3 * (size_t)i + 1] < i &&
        p[3 * (size_t)i + 2] < i) {
        *para = 1;
        return (int64_t)q[3 * (size_t)p[3 * (size_t)i] + a] + q[3 * (size_t)p[3 * (size_t)i + 1] + a] -
               q[3 * (size_t)p[3 * (size_t)i + 2] + a];
    }
    return i ? q[3 * (size_t)(i - 1) + a] : 0;
}

/* Each difference's context: the mean magnitude of the differences of
 * the vertex's context neighbours on the same axis (weight 2), and of its
 * previous axis (weight 1). */
static dmc_status walk_first(famc_walk *w)
{
    int32_t *q = (int32_t *)w->s->first;
    uint32_t V = w->h->vertex_count, i, a, j;
    uint32_t *dmag = dmc_alloc_array(w->alloc, (size_t)V * 3, sizeof *dmag);
    if (!dmag)
        return walk_oom(w, "the first frame");
    for (i = 0; i < V; i++) {
        for (a = 0; a < 3; a++) {
            int para;
            int64_t pred = first_prediction(w, q, i, a, &para), d = 0;
            famc_mean e = {0, 0}, nb = {0, 0};
            size_t idx = 3 * (size_t)i + a;
            for (j = w->coff[i]; j < w->coff[i + 1]; j++)
                mean_add(&nb, dmag[3 * (size_t)w->cnbr[j] + a], 1);
            if (nb.den) {
                mean_add(&e, 2 * nb.num / nb.den, 1);
                e.den++;
            }
            if (a)
                mean_add(&e, dmag[idx - 1], 1);
            if (w->c->enc)
                d = (int64_t)q[idx] - pred;
            d = code_int(w->c, &w->m->first[para][a][class_of(&e)], d);
            if (!store(w, q, idx, pred + d, "first")) {
                dmc_free(w->alloc, dmag);
                return DMC_ERROR_FORMAT;
            }
            dmag[idx] = (uint32_t)mag_of(d);
        }
    }
    dmc_free(w->alloc, dmag);
    return ended(w, "first frame");
}

/* ---- 2, 3. translations and transforms -------------------------------------------- */

/* The mean of a series' magnitudes at the two frequencies below k
 * (weights 4 and 2). */
static void add_lower_frequencies(famc_mean *e, const int32_t *q, size_t idx, size_t stride, uint32_t k)
{
    if (k >= 1)
        mean_add(e, mag_of(q[idx - stride]), 4);
    if (k >= 2)
        mean_add(e, mag_of(q[idx - 2 * stride]), 2);
}

static dmc_status walk_translations(famc_walk *w)
{
    int32_t *q = (int32_t *)w->s->translation;
    uint32_t F = w->h->frame_count, k, a;
    for (k = 0; k < F; k++)
        for (a = 0; a < 3; a++) {
            size_t idx = 3 * (size_t)k + a;
            famc_mean e = {0, 0};
            add_lower_frequencies(&e, q, idx, 3, k);
            if (!store(w, q, idx, code_int(w->c, &w->m->translation[band_of(k)][class_of(&e)], symbol_in(w, q, idx)),
                       "translation"))
                return DMC_ERROR_FORMAT;
        }
    return ended(w, "translations");
}

/* ---- 4. clusters and weights ------------------------------------------------------ */

typedef struct famc_candidate {
    uint32_t cluster, votes;
} famc_candidate;

/* Distinct clusters of vertex i's neighbours (those below `below`, with
 * own[] known), but not `skip`, by votes then cluster: the encoder's
 * candidate order (c/enc/famc_fit.c). At most `max` kept. */
static uint32_t candidates(const famc_walk *w, const uint32_t *own, uint32_t i, uint32_t below, uint32_t skip,
                           famc_candidate *cand, uint32_t max)
{
    uint32_t n = 0, j, k;
    if (!w->off)
        return 0;
    for (j = w->off[i]; j < w->off[i + 1]; j++) {
        uint32_t v = w->nbr[j], c;
        if (v >= below)
            continue;
        c = own[v];
        if (c == skip)
            continue;
        for (k = 0; k < n && cand[k].cluster != c; k++)
            ;
        if (k == n) {
            if (n == max)
                continue;
            cand[n].cluster = c;
            cand[n].votes = 0;
            n++;
        }
        cand[k].votes++;
    }
    for (j = 1; j < n; j++) { /* insertion sort */
        famc_candidate x = cand[j];
        for (k = j; k > 0 && (cand[k - 1].votes < x.votes ||
                              (cand[k - 1].votes == x.votes && cand[k - 1].cluster > x.cluster)); k--)
            cand[k] = cand[k - 1];
        cand[k] = x;
    }
    return n;
}

/* The explicit form of a cluster: ceil(log2 K) bypass bits, < K. */
static int code_cluster_index(famc_walk *w, uint32_t *cluster)
{
    uint32_t K = w->h->cluster_count;
    unsigned bits = K > 1 ? ilog2_u64((uint64_t)K - 1) + 1 : 0;
    *cluster = code_bypass(w->c, *cluster, bits);
    if (*cluster >= K) {
        dmc_fail(w->err, DMC_ERROR_FORMAT, "famc: weight_cluster names cluster %u of %u", *cluster, K);
        return 0;
    }
    return 1;
}

#define FAMC_OWN_CANDIDATES 4
/* The other clusters' candidates: the first 32 distinct clusters met
 * among the neighbours (a cap that bounds the time per vertex; past it the
 * explicit form codes any cluster). */
#define FAMC_EXTRA_CANDIDATES 32u

/* Each vertex's own cluster: one of its earlier neighbours' (or, without
 * neighbours, the previous vertex's), else the next cluster not seen yet
 * (clusters are numbered by their lowest vertex), else explicit. */
static int walk_own(famc_walk *w, uint32_t *own)
{
    uint32_t V = w->h->vertex_count, K = w->h->cluster_count, i, j, top = 0;
    famc_candidate cand[FAMC_OWN_CANDIDATES];
    for (i = 0; i < V; i++) {
        uint32_t n = candidates(w, own, i, i, UINT32_MAX, cand, FAMC_OWN_CANDIDATES), x = 0, found = 0;
        if (w->c->enc)
            x = w->s->weight_cluster[w->s->weight_offsets[i]];
        if (!w->off && i > 0) {
            cand[0].cluster = own[i - 1];
            n = 1;
        }
        for (j = 0; j < n && !found; j++)
            if (code_bit(w->c, &w->m->own_candidate[j], x == cand[j].cluster)) {
                x = cand[j].cluster;
                found = 1;
            }
        if (!found && top < K && code_bit(w->c, &w->m->own_new[n > 0], x == top)) {
            x = top;
            found = 1;
        }
        if (!found && !code_cluster_index(w, &x))
            return 0;
        own[i] = x;
        top = x + 1 > top ? x + 1 : top;
    }
    return 1;
}

/* Vertex i's other clusters: how many (unary), each an index into its
 * neighbours' clusters by votes past the previous one (unary, or explicit
 * when past the list), then its weight. Writes its list at entry `at`. */
static int walk_extras(famc_walk *w, const uint32_t *own, uint32_t i, uint32_t at, uint32_t *count,
                       famc_candidate *cand, uint32_t max_cand)
{
    dmc_famc_symbols *s = w->s;
    uint32_t V = w->h->vertex_count, E = w->h->entry_count, n, m = 0, j, pos = 0;
    uint32_t *cl = (uint32_t *)s->weight_cluster;
    int32_t *wt = (int32_t *)s->weight;
    n = candidates(w, own, i, V, own[i], cand, max_cand);
    if (w->c->enc)
        m = s->weight_offsets[i + 1] - s->weight_offsets[i] - 1;
    for (j = 0; j + 1 < DMC_FAMC_MAX_INFLUENCES; j++)
        if (!code_bit(w->c, &w->m->extra_count[n < 3 ? n : 3][j], m > j))
            break;
    m = j;
    if ((uint64_t)at + 1 + m + (V - 1 - i) > E) { /* each vertex after i needs an entry too */
        dmc_fail(w->err, DMC_ERROR_FORMAT, "famc: weight lists hold more than the header's %u entries", E);
        return 0;
    }
    cl[at] = own[i];
    for (j = 0; j < m; j++) {
        uint32_t x = w->c->enc ? s->weight_cluster[s->weight_offsets[i] + 1 + j] : 0, found = 0, p;
        size_t widx = (size_t)at + j - i; /* entry 1 + j of the list */
        for (p = pos; p < n && !found; p++)
            if (code_bit(w->c, &w->m->extra_candidate[p - pos < 3 ? p - pos : 3], x == cand[p].cluster)) {
                x = cand[p].cluster;
                pos = p + 1;
                found = 1;
            }
        if (!found && !code_cluster_index(w, &x))
            return 0;
        cl[at + 1 + j] = x;
        if (!store(w, wt, widx, code_int(w->c, &w->m->weight[j < 2 ? j : 2], symbol_in(w, wt, widx)), "weight"))
            return 0;
    }
    *count = 1 + m;
    return 1;
}

static dmc_status walk_clusters(famc_walk *w)
{
    uint32_t V = w->h->vertex_count, i, at = 0, degree = 0;
    uint32_t *own = dmc_alloc_array(w->alloc, V, sizeof *own), *offs = (uint32_t *)w->s->weight_offsets;
    famc_candidate *cand;
    if (w->off)
        for (i = 0; i < V; i++)
            degree = w->off[i + 1] - w->off[i] > degree ? w->off[i + 1] - w->off[i] : degree;
    degree = degree < FAMC_EXTRA_CANDIDATES ? degree : FAMC_EXTRA_CANDIDATES;
    cand = dmc_alloc_array(w->alloc, (size_t)degree + 1, sizeof *cand);
    if (!own || !cand) {
        dmc_free(w->alloc, own);
        dmc_free(w->alloc, cand);
        return walk_oom(w, "the clusters");
    }
    if (!walk_own(w, own))
        goto fail;
    if (!w->c->enc)
        offs[0] = 0;
    for (i = 0; i < V; i++) {
        uint32_t count;
        if (!walk_extras(w, own, i, at, &count, cand, degree + 1))
            goto fail;
        at += count;
        if (!w->c->enc)
            offs[i + 1] = at;
    }
    dmc_free(w->alloc, own);
    dmc_free(w->alloc, cand);
    if (at != w->h->entry_count)
        return dmc_fail(w->err, DMC_ERROR_FORMAT, "famc: weight lists hold %u entries, the header says %u", at,
                        w->h->entry_count);
    return ended(w, "weights");
fail:
    dmc_free(w->alloc, own);
    dmc_free(w->alloc, cand);
    return coder_failed(w->c) ? ended(w, "weights") : DMC_ERROR_FORMAT;
}

/* Each cluster's parent: the cluster before it sharing the most mesh
 * edges with it (ties: the lower), or UINT32_MAX; its transform predicts
 * this one's. own: each vertex's cluster. O(V + neighbours). */
static dmc_status cluster_parents(famc_walk *w, const uint32_t *own, uint32_t *parent)
{
    uint32_t V = w->h->vertex_count, K = w->h->cluster_count, i, j, c, x;
    uint32_t *start = dmc_alloc_zeroed(w->alloc, (size_t)K + 1, sizeof *start);
    uint32_t *member = dmc_alloc_array(w->alloc, V, sizeof *member);
    uint32_t *votes = dmc_alloc_zeroed(w->alloc, K, sizeof *votes);
    uint32_t *touched = dmc_alloc_array(w->alloc, K, sizeof *touched);
    if (!start || !member || !votes || !touched) {
        dmc_free(w->alloc, start);
        dmc_free(w->alloc, member);
        dmc_free(w->alloc, votes);
        dmc_free(w->alloc, touched);
        return walk_oom(w, "the cluster graph");
    }
    for (i = 0; i < V; i++)
        start[own[i] + 1]++;
    for (c = 0; c < K; c++)
        start[c + 1] += start[c];
    for (i = 0; i < V; i++) /* counting sort; votes as the fill count */
        member[start[own[i]] + votes[own[i]]++] = i;
    memset(votes, 0, (size_t)K * sizeof *votes);
    for (c = 0; c < K; c++) {
        uint32_t n = 0, best = UINT32_MAX, most = 0;
        for (x = start[c]; x < start[c + 1] && w->off; x++)
            for (j = w->off[member[x]]; j < w->off[member[x] + 1]; j++) {
                uint32_t d = own[w->nbr[j]];
                if (d >= c)
                    continue;
                if (!votes[d]++)
                    touched[n++] = d;
            }
        for (x = 0; x < n; x++) {
            uint32_t d = touched[x];
            if (votes[d] > most || (votes[d] == most && d < best)) {
                most = votes[d];
                best = d;
            }
            votes[d] = 0;
        }
        parent[c] = best;
    }
    dmc_free(w->alloc, start);
    dmc_free(w->alloc, member);
    dmc_free(w->alloc, votes);
    dmc_free(w->alloc, touched);
    return DMC_OK;
}

/* floor(x) for |x| < 2^31, exact, without libm. */
static int64_t floor_i64(double x)
{
    int64_t t = (int64_t)x; /* truncates towards 0 */
    return (double)t > x ? t - 1 : t;
}

/* The symbol of entry r of cluster c predicted from its parent p's at the
 * same frequency (qp: p's 12 symbols): a linear part is the parent's; an
 * offset is the parent's map moved to c's centroid, b_p + L_p (o_c - o_p),
 * in this order, rounded to a step (0 if that is out of range). */
static int64_t transform_prediction(const dmc_famc_symbols *s, const int32_t *qp, const double *oc, const double *op,
                                    uint32_t r)
{
    const int32_t *row = qp + 4 * (r / 4);
    double v, x;
    if (r % 4 != 3)
        return qp[r];
    v = (double)row[3] * s->step_offset;
    v = v + ((double)row[0] * s->step_linear) * (oc[0] - op[0]);
    v = v + ((double)row[1] * s->step_linear) * (oc[1] - op[1]);
    v = v + ((double)row[2] * s->step_linear) * (oc[2] - op[2]);
    x = v / s->step_offset + 0.5;
    if (!(x > -2147483648.0 && x < 2147483648.0)) /* NaN fails too */
        return 0;
    return floor_i64(x);
}

/* Context of a transform entry: its prediction errors at the two lower
 * frequencies and those of the entries of its kind before it in this
 * cluster and frequency. */
static unsigned transform_class(const uint32_t *dmag, size_t idx, size_t pidx, size_t stride, uint32_t k, uint32_t r)
{
    famc_mean e = {0, 0}, same = {0, 0};
    unsigned kind = r % 4 == 3;
    uint32_t x;
    for (x = 0; x < r; x++)
        if ((x % 4 == 3) == kind)
            mean_add(&same, dmag[idx - r + x], 1);
    if (k >= 1)
        mean_add(&e, dmag[idx - stride], 4);
    if (k >= 2)
        mean_add(&e, dmag[idx - 2 * stride], 2);
    if (same.den)
        mean_add(&e, same.num / same.den, 2);
    if (pidx != SIZE_MAX)
        mean_add(&e, dmag[pidx], 2);
    return class_of(&e);
}

/* Transforms after the clusters: each entry is coded as the difference
 * from its parent cluster's prediction. */
static dmc_status walk_transforms(famc_walk *w)
{
    const dmc_famc_symbols *s = w->s;
    int32_t *q = (int32_t *)s->transform;
    uint32_t V = w->h->vertex_count, F = w->h->frame_count, K = w->h->cluster_count, k, c, r;
    size_t stride = (size_t)K * 12;
    uint32_t *parent = dmc_alloc_array(w->alloc, K, sizeof *parent), *count = dmc_alloc_array(w->alloc, K, sizeof *count);
    uint32_t *dmag = dmc_alloc_array(w->alloc, (size_t)F * stride, sizeof *dmag);
    uint32_t *own = dmc_alloc_array(w->alloc, V, sizeof *own), i;
    double *p0 = dmc_alloc_array(w->alloc, (size_t)V * 3, sizeof *p0), *o = dmc_alloc_array(w->alloc, (size_t)K * 3, sizeof *o);
    dmc_status st = DMC_OK;
    if (!parent || !count || !dmag || !p0 || !o || !own)
        st = walk_oom(w, "the transforms");
    for (i = 0; i < V && st == DMC_OK; i++)
        own[i] = s->weight_cluster[s->weight_offsets[i]];
    if (st == DMC_OK)
        st = cluster_parents(w, own, parent);
    if (st == DMC_OK) {
        dmc_famc_first_frame(s, p0);
        dmc_famc_cluster_origins(s, p0, count, o);
    }
    for (k = 0; k < F && st == DMC_OK; k++) {
        unsigned band = band_of(k);
        for (c = 0; c < K && st == DMC_OK; c++) {
            size_t base = ((size_t)k * K + c) * 12;
            uint32_t p = parent[c];
            for (r = 0; r < 12; r++) {
                int64_t pred = p == UINT32_MAX ? 0 : transform_prediction(s, q + ((size_t)k * K + p) * 12, o + 3 * (size_t)c,
                                                                          o + 3 * (size_t)p, r);
                famc_int *m = &w->m->transform[r % 4 == 3][p != UINT32_MAX][band][transform_class(dmag, base + r, p == UINT32_MAX ? SIZE_MAX : ((size_t)k * K + p) * 12 + r, stride, k, r)];
                int64_t d = code_int(w->c, m, w->c->enc ? (int64_t)q[base + r] - pred : 0);
                if (!store(w, q, base + r, pred + d, "transform")) {
                    st = DMC_ERROR_FORMAT;
                    break;
                }
                dmag[base + r] = (uint32_t)mag_of(d);
            }
        }
        if (coder_failed(w->c))
            break;
    }
    dmc_free(w->alloc, parent);
    dmc_free(w->alloc, count);
    dmc_free(w->alloc, dmag);
    dmc_free(w->alloc, p0);
    dmc_free(w->alloc, o);
    dmc_free(w->alloc, own);
    return st == DMC_OK ? ended(w, "transforms") : st;
}

/* ---- 5. residuals ------------------------------------------------------------------- */

/* A class for the 2-D residual contexts: 0 for means below 1/8, then
 * doubling up to RESIDUAL_CLASSES - 1 (means of 4 and more). */
static unsigned residual_class(const famc_mean *e)
{
    unsigned c = class_of(e);
    return c < 2 ? 0 : c - 1 < FAMC_RESIDUAL_CLASSES ? c - 1 : FAMC_RESIDUAL_CLASSES - 1;
}

/* round(n / d) for d > 0, halves away from 0 */
static int64_t div_round(int64_t n, int64_t d)
{
    return n >= 0 ? (2 * n + d) / (2 * d) : -((-2 * n + d) / (2 * d));
}

/* Residual (k, i, a) is predicted, with mesh neighbours, by half the mean
 * of its context neighbours' at frequency k (measured: 0.6-3% smaller on
 * pdance, pcow and horse-gallop, 0.5% larger on chickenCrossing; weights
 * 3/8 and 5/8 trade between them, a least-squares weight fitted on the
 * fly did worse), and the difference is coded in the context of its band
 * and of two classes kept apart (1-3% smaller than one merged mean): its
 * own series at the two lower frequencies, and at frequency k its context
 * neighbours' (mean, weight 4) with its own previous axis. */
static dmc_status walk_residuals(famc_walk *w)
{
    int32_t *q = (int32_t *)w->s->residual;
    uint32_t F = w->h->frame_count, V = w->h->vertex_count, k, i, a, j;
    size_t stride = (size_t)V * 3;
    for (k = 0; k < F; k++) {
        famc_int(*models)[FAMC_RESIDUAL_CLASSES][FAMC_RESIDUAL_CLASSES] = &w->m->residual[band_of(k)];
        for (i = 0; i < V; i++) {
            size_t base = ((size_t)k * V + i) * 3;
            uint32_t cnt = w->coff[i + 1] - w->coff[i];
            for (a = 0; a < 3; a++) {
                famc_mean time = {0, 0}, space = {0, 0}, nb = {0, 0};
                int64_t sum = 0, pred = 0, d;
                add_lower_frequencies(&time, q, base + a, stride, k);
                for (j = w->coff[i]; j < w->coff[i + 1]; j++) {
                    int32_t x = q[((size_t)k * V + w->cnbr[j]) * 3 + a];
                    mean_add(&nb, mag_of(x), 1);
                    sum += x;
                }
                if (nb.den) {
                    mean_add(&space, 4 * nb.num / nb.den, 1); /* weight 4, exact to a quarter */
                    space.den += 3;
                }
                if (a)
                    mean_add(&space, mag_of(q[base + a - 1]), 1);
                if (cnt && w->off)
                    pred = div_round(sum, 2 * (int64_t)cnt);
                d = code_int(w->c, &(*models)[residual_class(&time)][residual_class(&space)],
                             w->c->enc ? (int64_t)q[base + a] - pred : 0);
                if (!store(w, q, base + a, pred + d, "residual"))
                    return DMC_ERROR_FORMAT;
            }
        }
        if (coder_failed(w->c))
            break;
    }
    return ended(w, "residuals");
}

/* ---- the walk ---------------------------------------------------------------------- */

static void part_done(const famc_walk *w, size_t part_end[DMC_FAMC_PARTS], int part)
{
    if (part_end && w->c->enc)
        part_end[part] = w->c->enc->out->size;
}

dmc_status dmc_famc_walk(dmc_famc_coder *c, const dmc_alloc *alloc, const dmc_famc_header *h,
                         const dmc_famc_mesh *mesh, dmc_famc_symbols *s, size_t part_end[DMC_FAMC_PARTS],
                         dmc_error *err)
{
    static const dmc_famc_mesh none = {0, NULL, 0, NULL};
    famc_walk w;
    dmc_status st = DMC_OK;
    memset(&w, 0, sizeof w);
    w.c = c;
    w.alloc = alloc;
    w.h = h;
    w.mesh = mesh ? mesh : &none;
    w.s = s;
    w.err = err;
    if (mesh && mesh->vertex_count != h->vertex_count)
        return dmc_fail(err, c->enc ? DMC_ERROR_INVALID_ARGUMENT : DMC_ERROR_FORMAT,
                        "famc: vertex_count %u, the mesh has %u vertices", h->vertex_count, mesh->vertex_count);
    if (((h->flags & DMC_FAMC_FLAG_PARALLELOGRAM) && !w.mesh->predictors) ||
        ((h->flags & DMC_FAMC_FLAG_NEIGHBOURS) && (!w.mesh->triangles || !w.mesh->triangle_count)))
        return dmc_fail(err, c->enc ? DMC_ERROR_INVALID_ARGUMENT : DMC_ERROR_FORMAT,
                        "famc: the stream needs the mesh's %s, not given",
                        (h->flags & DMC_FAMC_FLAG_PARALLELOGRAM) && !w.mesh->predictors ? "predictors" : "triangles");
    w.m = dmc_alloc_array(alloc, 1, sizeof *w.m);
    if (!w.m)
        return walk_oom(&w, "the contexts");
    int_init(&w.m->first[0][0][0], sizeof w.m->first / sizeof(famc_int));
    int_init(&w.m->translation[0][0], sizeof w.m->translation / sizeof(famc_int));
    int_init(&w.m->transform[0][0][0][0], sizeof w.m->transform / sizeof(famc_int));
    int_init(&w.m->residual[0][0][0], sizeof w.m->residual / sizeof(famc_int));
    int_init(w.m->weight, 3);
    bit_init(w.m->own_candidate, FAMC_OWN_CANDIDATES);
    bit_init(w.m->own_new, 2);
    bit_init(&w.m->extra_count[0][0], 4 * DMC_FAMC_MAX_INFLUENCES);
    bit_init(w.m->extra_candidate, 4);
    if (h->flags & DMC_FAMC_FLAG_NEIGHBOURS)
        st = build_neighbours(&w);
    if (st == DMC_OK)
        st = build_context_neighbours(&w);
    if (st == DMC_OK && (st = walk_first(&w)) == DMC_OK)
        part_done(&w, part_end, DMC_FAMC_PART_FIRST);
    if (st == DMC_OK && (st = walk_translations(&w)) == DMC_OK)
        part_done(&w, part_end, DMC_FAMC_PART_TRANSLATION);
    if (st == DMC_OK && (st = walk_clusters(&w)) == DMC_OK)
        part_done(&w, part_end, DMC_FAMC_PART_CLUSTERS);
    if (st == DMC_OK && (st = walk_transforms(&w)) == DMC_OK)
        part_done(&w, part_end, DMC_FAMC_PART_TRANSFORM);
    if (st == DMC_OK && (st = walk_residuals(&w)) == DMC_OK)
        part_done(&w, part_end, DMC_FAMC_PART_RESIDUAL);
    dmc_free(alloc, w.m);
    dmc_free(alloc, w.off);
    dmc_free(alloc, w.nbr);
    dmc_free(alloc, w.coff);
    dmc_free(alloc, w.cnbr);
    return st;
}

/* ---- header -------------------------------------------------------------------------- */

/* x 2^(-e/256), e = 256 q + r (0 <= r < 256): x times h_j for each bit j
 * of r that is set, in ascending j, h_j = 2^(-2^j / 256) by square roots
 * (h_7 = sqrt(1/2), h_j = sqrt(h_{j+1}): IEEE sqrt is correctly rounded
 * everywhere), then q halvings (or -q doublings), exact while the result
 * is a normal double; the same bits everywhere; no libm. */
static double scale_pow2(double x, int e)
{
    int r = e & 255, q = (e - r) / 256, j; /* two's complement */
    double h[8];
    h[7] = sqrt(0.5);
    for (j = 6; j >= 0; j--)
        h[j] = sqrt(h[j + 1]);
    for (j = 0; j < 8; j++)
        if (r & (1 << j))
            x *= h[j];
    for (; q > 0; q--)
        x *= 0.5;
    for (; q < 0; q++)
        x *= 2.0;
    return x;
}

void dmc_famc_step_code_apply(const dmc_famc_step_code *code, dmc_famc_symbols *s)
{
    s->step_first = scale_pow2(code->length, code->first);
    s->step_translation = scale_pow2(code->length, code->translation);
    s->step_offset = scale_pow2(code->length, code->transform);
    s->step_linear = s->step_offset / code->linear_divisor;
    s->step_weight = scale_pow2(1.0, code->weight);
    s->step_residual = scale_pow2(code->length, code->residual);
}

static void store_f64(uint8_t *p, double v)
{
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    dmc_store_le32(p, (uint32_t)bits);
    dmc_store_le32(p + 4, (uint32_t)(bits >> 32));
}

static double load_f64(const uint8_t *p)
{
    uint64_t bits = (uint64_t)dmc_load_le32(p) | ((uint64_t)dmc_load_le32(p + 4) << 32);
    double v;
    memcpy(&v, &bits, sizeof v);
    return v;
}

static void store_i16(uint8_t *p, int16_t v)
{
    uint16_t u = (uint16_t)v;
    p[0] = (uint8_t)u;
    p[1] = (uint8_t)(u >> 8);
}

static int16_t load_i16(const uint8_t *p)
{
    int v = p[0] | (p[1] << 8);
    return (int16_t)(v < 32768 ? v : v - 65536);
}

void dmc_famc_header_write(const dmc_famc_header *h, uint8_t *out)
{
    memset(out, 0, DMC_FAMC_HEADER_BYTES);
    out[0] = DMC_FAMC_STREAM_VERSION;
    out[1] = (uint8_t)h->flags;
    dmc_store_le32(out + 4, h->vertex_count);
    dmc_store_le32(out + 8, h->frame_count);
    dmc_store_le32(out + 12, h->cluster_count);
    dmc_store_le32(out + 16, h->entry_count);
    store_f64(out + 20, h->steps.length);
    store_f64(out + 28, h->steps.linear_divisor);
    store_i16(out + 36, h->steps.first);
    store_i16(out + 38, h->steps.translation);
    store_i16(out + 40, h->steps.transform);
    store_i16(out + 42, h->steps.weight);
    store_i16(out + 44, h->steps.residual);
}

uint64_t dmc_famc_claimed_values(const dmc_famc_header *h)
{
    uint64_t V = h->vertex_count, F = h->frame_count, K = h->cluster_count, E = h->entry_count;
    return 3 * V + 3 * F + 12 * F * K + 2 * E - V + 3 * F * V;
}

/* ceil(x / per) - 16, at least 0: the bytes c with per (c + 16) >= x */
static uint64_t bytes_paying(uint64_t x, uint64_t per)
{
    uint64_t n = (x + per - 1) / per;
    return n > 16 ? n - 16 : 0;
}

uint64_t dmc_famc_min_coded_bytes(const dmc_famc_header *h)
{
    uint64_t F = h->frame_count, S = 3 + 12 * (uint64_t)h->cluster_count + 3 * (uint64_t)h->vertex_count;
    uint64_t need = bytes_paying(dmc_famc_claimed_values(h), DMC_FAMC_VALUES_PER_BYTE), b;
    /* S < 2^36 and F <= 4096 (checked before): S F^2 < 2^60 */
    b = bytes_paying(S * F * F, DMC_FAMC_WORK_PER_BYTE);
    need = b > need ? b : need;
    b = bytes_paying(F * F, DMC_FAMC_TABLE_PER_BYTE);
    return b > need ? b : need;
}

static dmc_status read_header(const uint8_t *data, size_t size, dmc_famc_header *h, dmc_error *err)
{
    uint64_t claimed, paid, need;
    if (size < DMC_FAMC_HEADER_BYTES)
        return dmc_fail(err, DMC_ERROR_FORMAT, "famc: %zu bytes, shorter than the %u-byte header", size,
                        DMC_FAMC_HEADER_BYTES);
    if (data[0] != DMC_FAMC_STREAM_VERSION)
        return dmc_fail(err, DMC_ERROR_FORMAT, "famc: version %u (this decoder reads %u)", data[0],
                        DMC_FAMC_STREAM_VERSION);
    if ((data[1] & ~3u) || data[2] || data[3] || data[46] || data[47])
        return dmc_fail(err, DMC_ERROR_FORMAT, "famc: reserved header bits are not 0");
    h->flags = data[1];
    h->vertex_count = dmc_load_le32(data + 4);
    h->frame_count = dmc_load_le32(data + 8);
    h->cluster_count = dmc_load_le32(data + 12);
    h->entry_count = dmc_load_le32(data + 16);
    h->steps.length = load_f64(data + 20);
    h->steps.linear_divisor = load_f64(data + 28);
    h->steps.first = load_i16(data + 36);
    h->steps.translation = load_i16(data + 38);
    h->steps.transform = load_i16(data + 40);
    h->steps.weight = load_i16(data + 42);
    h->steps.residual = load_i16(data + 44);
    if (!h->vertex_count || !h->frame_count || !h->cluster_count || h->cluster_count > h->vertex_count)
        return dmc_fail(err, DMC_ERROR_FORMAT, "famc: %u vertices, %u frames, %u clusters", h->vertex_count,
                        h->frame_count, h->cluster_count);
    if (h->frame_count > DMC_FAMC_MAX_FRAMES)
        return dmc_fail(err, DMC_ERROR_FORMAT, "famc: frame_count %u (at most %u)", h->frame_count,
                        DMC_FAMC_MAX_FRAMES);
    if (h->entry_count < h->vertex_count || (uint64_t)h->entry_count > (uint64_t)h->vertex_count * DMC_FAMC_MAX_INFLUENCES)
        return dmc_fail(err, DMC_ERROR_FORMAT, "famc: entry_count %u for %u vertices", h->entry_count,
                        h->vertex_count);
    if (!(h->steps.length > 0.0 && h->steps.length <= 1e300) ||
        !(h->steps.linear_divisor > 0.0 && h->steps.linear_divisor <= 1e300))
        return dmc_fail(err, DMC_ERROR_FORMAT, "famc: length %g or linear_divisor %g is not positive and finite",
                        h->steps.length, h->steps.linear_divisor);
    {
        dmc_famc_symbols t;
        double steps[6];
        static const char *const names[6] = {"first", "translation", "linear", "offset", "weight", "residual"};
        int i;
        dmc_famc_step_code_apply(&h->steps, &t);
        steps[0] = t.step_first;
        steps[1] = t.step_translation;
        steps[2] = t.step_linear;
        steps[3] = t.step_offset;
        steps[4] = t.step_weight;
        steps[5] = t.step_residual;
        for (i = 0; i < 6; i++)
            if (!(steps[i] > 0.0 && steps[i] <= 1e300)) /* also refuses NaN */
                return dmc_fail(err, DMC_ERROR_FORMAT, "famc: step_%s %g from the header is not positive and finite",
                                names[i], steps[i]);
    }
    claimed = dmc_famc_claimed_values(h);
    paid = (uint64_t)DMC_FAMC_VALUES_PER_BYTE * ((uint64_t)(size - DMC_FAMC_HEADER_BYTES) + 16);
    if (claimed > paid)
        return dmc_fail(err, DMC_ERROR_FORMAT, "famc: %llu values claimed by %zu coded bytes (at most %llu)",
                        (unsigned long long)claimed, size - DMC_FAMC_HEADER_BYTES, (unsigned long long)paid);
    need = dmc_famc_min_coded_bytes(h);
    if (need > (uint64_t)(size - DMC_FAMC_HEADER_BYTES))
        return dmc_fail(err, DMC_ERROR_FORMAT,
                        "famc: %u frames of %u vertices and %u clusters need at least %llu coded bytes for their "
                        "inverse DCTs, the stream has %zu",
                        h->frame_count, h->vertex_count, h->cluster_count, (unsigned long long)need,
                        size - DMC_FAMC_HEADER_BYTES);
    return DMC_OK;
}

/* ---- the decoder ------------------------------------------------------------------- */

void dmc_famc_decoded_destroy(dmc_famc_decoded *d)
{
    dmc_alloc al;
    if (!d)
        return;
    al = d->alloc;
    dmc_free(&al, d->first);
    dmc_free(&al, d->translation);
    dmc_free(&al, d->transform);
    dmc_free(&al, d->weight);
    dmc_free(&al, d->residual);
    dmc_free(&al, d->weight_offsets);
    dmc_free(&al, d->weight_cluster);
    dmc_free(&al, d);
}

static int allocate(dmc_famc_decoded *d, const dmc_famc_header *h)
{
    const dmc_alloc *al = &d->alloc;
    size_t V = h->vertex_count, F = h->frame_count, K = h->cluster_count, E = h->entry_count;
    d->first = dmc_alloc_array(al, V * 3, sizeof *d->first);
    d->translation = dmc_alloc_array(al, F * 3, sizeof *d->translation);
    d->transform = dmc_alloc_array(al, F * K * 12, sizeof *d->transform);
    d->weight = dmc_alloc_array(al, E - V + 1, sizeof *d->weight);
    d->residual = dmc_alloc_array(al, F * V * 3, sizeof *d->residual);
    d->weight_offsets = dmc_alloc_array(al, V + 1, sizeof *d->weight_offsets);
    d->weight_cluster = dmc_alloc_array(al, E, sizeof *d->weight_cluster);
    return d->first && d->translation && d->transform && d->weight && d->residual && d->weight_offsets &&
           d->weight_cluster;
}

/* Every dequantised symbol must be a finite float: the largest magnitude
 * times the step, per array. */
static dmc_status check_finite(const int32_t *q, size_t n, double step, const char *field, dmc_error *err)
{
    size_t i;
    uint32_t top = 0;
    for (i = 0; i < n; i++) {
        uint32_t m = q[i] < 0 ? (uint32_t)0 - (uint32_t)q[i] : (uint32_t)q[i];
        top = m > top ? m : top;
    }
    if (!((double)top * step <= 3.4028234663852886e38))
        return dmc_fail(err, DMC_ERROR_FORMAT, "famc: %s symbols (up to %u steps of %g) overflow a float", field,
                        top, step);
    return DMC_OK;
}

static dmc_status check_decoded(const dmc_famc_symbols *s, uint32_t E, dmc_error *err)
{
    size_t V = s->vertex_count, F = s->frame_count, K = s->cluster_count;
    dmc_error local;
    dmc_status st = dmc_famc_check(s, &local);
    if (st != DMC_OK) /* a bad list is a bad stream */
        return dmc_fail(err, st == DMC_ERROR_BAD_DATA ? DMC_ERROR_FORMAT : st, "%s", local.message);
    if (st == DMC_OK)
        st = check_finite(s->first, V * 3, s->step_first, "first", err);
    if (st == DMC_OK)
        st = check_finite(s->translation, F * 3, s->step_translation, "translation", err);
    if (st == DMC_OK)
        st = check_finite(s->transform, F * K * 12, s->step_linear > s->step_offset ? s->step_linear : s->step_offset,
                          "transform", err);
    if (st == DMC_OK)
        st = check_finite(s->weight, E - V, s->step_weight, "weight", err);
    if (st == DMC_OK)
        st = check_finite(s->residual, F * V * 3, s->step_residual, "residual", err);
    return st;
}

dmc_status dmc_famc_stream_decode(const uint8_t *data, size_t size, const dmc_famc_mesh *mesh,
                                  const dmc_allocator *allocator, dmc_famc_decoded **out, dmc_error *err)
{
    dmc_famc_header h;
    dmc_famc_decoded *d;
    dmc_rc_decoder rc;
    dmc_famc_coder c;
    dmc_alloc al;
    dmc_status st;
    if (out)
        *out = NULL;
    if (!data || !out)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "famc: NULL data or out");
    st = read_header(data, size, &h, err);
    if (st != DMC_OK)
        return st;
    if (mesh && mesh->vertex_count != h.vertex_count)
        return dmc_fail(err, DMC_ERROR_FORMAT, "famc: vertex_count %u, the mesh has %u vertices", h.vertex_count,
                        mesh->vertex_count);
    dmc_alloc_init(&al, allocator);
    d = dmc_alloc_zeroed(&al, 1, sizeof *d);
    if (!d)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "famc: out of memory for the decoder");
    d->alloc = al;
    if (!allocate(d, &h)) {
        dmc_famc_decoded_destroy(d);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "famc: out of memory for %u frames of %u vertices",
                        h.frame_count, h.vertex_count);
    }
    d->symbols.vertex_count = h.vertex_count;
    d->symbols.frame_count = h.frame_count;
    d->symbols.cluster_count = h.cluster_count;
    dmc_famc_step_code_apply(&h.steps, &d->symbols);
    d->symbols.first = d->first;
    d->symbols.translation = d->translation;
    d->symbols.transform = d->transform;
    d->symbols.weight_offsets = d->weight_offsets;
    d->symbols.weight_cluster = d->weight_cluster;
    d->symbols.weight = d->weight;
    d->symbols.residual = d->residual;
    dmc_rc_decoder_init(&rc, data + DMC_FAMC_HEADER_BYTES, size - DMC_FAMC_HEADER_BYTES);
    c.enc = NULL;
    c.dec = &rc;
    st = dmc_famc_walk(&c, &d->alloc, &h, mesh, &d->symbols, NULL, err);
    if (st == DMC_OK)
        st = check_decoded(&d->symbols, h.entry_count, err);
    if (st != DMC_OK) {
        dmc_famc_decoded_destroy(d);
        return st;
    }
    *out = d;
    return DMC_OK;
}
