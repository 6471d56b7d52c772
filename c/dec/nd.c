/*
 * nd.c - nested-dissection ordering (see nd.h): the graph is split by a
 * small vertex separator into two parts ordered before it, recursively,
 * until the parts are small enough for approximate minimum degree.
 *
 * A separator is found on a multilevel hierarchy (as in METIS): the graph
 * is coarsened by heavy-edge matching, the coarsest graph is split by the
 * best of a few BFS level structures (rooted at pseudo-peripheral
 * vertices) and greedily grown separators, and the separator is projected
 * back level by level, each time improved by Fiduccia-Mattheyses-like
 * passes that move separator vertices into a part (pulling that vertex's
 * neighbours on the other side into the separator). The leaves are
 * ordered by AMD with their separator neighbours as a halo that counts in
 * the degrees. Everything is integer and sequential, ties are broken by
 * vertex index and the matchings visit the vertices in a fixed-seed
 * pseudo-random order: every platform orders alike.
 */
#include "nd.h"

#include "amd.h"

#include <math.h>
#include <string.h>

/* The parameters below are fixed, as the orderings depend on them. Coarsen
 * until this many vertices, or until a level keeps more than ND_SHRINK / 20
 * of the vertices. */
#define ND_COARSEN_TO 120
#define ND_SHRINK 17
#define ND_MAX_LEVELS 64
/* initial separators tried on the coarsest graph: ND_TRIALS BFS level
 * structures and as many grown separators */
#define ND_TRIALS 8
/* refinement passes per level (ND_TRIAL_PASSES for each trial on the
 * coarsest graph); a pass stops after n / ND_LIMDIV moves
 * (clamped to ND_LIMMIN..ND_LIMMAX) without improvement */
#define ND_PASSES 8
#define ND_TRIAL_PASSES 2
#define ND_LIMDIV 50
#define ND_LIMMIN 25
#define ND_LIMMAX 200
/* either part weighs at most ND_UB_NUM / ND_UB_DEN of the total */
#define ND_UB_NUM 3
#define ND_UB_DEN 5

typedef struct nd_graph {
    int32_t n;
    size_t *xadj;
    int32_t *adj, *adjw, *vw;
    int32_t *cmap;       /* vertex -> vertex of the next coarser graph */
    unsigned char *part; /* 0, 1, or 2 (separator) */
} nd_graph;

/* Indexed binary max-heap of vertices by key, ties to the lower index. */
typedef struct nd_heap {
    int32_t n;
    int32_t *h, *pos, *key;
} nd_heap;

typedef struct nd_work {
    const dmc_alloc *al;
    int32_t *queue, *level, *mark, *ed0, *ed1, *lock, *logv, *ebuf, *wbuf;
    unsigned char *logp, *best;
    nd_heap q[2];
    int32_t stamp;
    size_t logcap;
    uint64_t rng; /* xorshift64 state of the matchings' visit order */
} nd_work;

/* ------------------------------------------------------------------------ */
/* Heaps                                                                    */
/* ------------------------------------------------------------------------ */

static int heap_before(const nd_heap *q, int32_t a, int32_t b)
{
    return q->key[a] > q->key[b] || (q->key[a] == q->key[b] && a < b);
}

static void heap_up(nd_heap *q, int32_t i)
{
    int32_t v = q->h[i];
    while (i > 0) {
        int32_t p = (i - 1) / 2;
        if (!heap_before(q, v, q->h[p]))
            break;
        q->h[i] = q->h[p];
        q->pos[q->h[i]] = i;
        i = p;
    }
    q->h[i] = v;
    q->pos[v] = i;
}

static void heap_down(nd_heap *q, int32_t i)
{
    int32_t v = q->h[i];
    for (;;) {
        int32_t c = 2 * i + 1;
        if (c >= q->n)
            break;
        if (c + 1 < q->n && heap_before(q, q->h[c + 1], q->h[c]))
            c++;
        if (!heap_before(q, q->h[c], v))
            break;
        q->h[i] = q->h[c];
        q->pos[q->h[i]] = i;
        i = c;
    }
    q->h[i] = v;
    q->pos[v] = i;
}

static void heap_insert(nd_heap *q, int32_t v, int32_t key)
{
    q->key[v] = key;
    q->h[q->n] = v;
    q->pos[v] = q->n;
    q->n++;
    heap_up(q, q->n - 1);
}

static void heap_add(nd_heap *q, int32_t v, int32_t delta)
{
    if (q->pos[v] < 0 || delta == 0)
        return;
    q->key[v] += delta;
    if (delta > 0)
        heap_up(q, q->pos[v]);
    else
        heap_down(q, q->pos[v]);
}

static void heap_remove(nd_heap *q, int32_t v)
{
    int32_t i = q->pos[v], last;
    if (i < 0)
        return;
    q->pos[v] = -1;
    q->n--;
    if (i == q->n)
        return;
    last = q->h[q->n];
    q->h[i] = last;
    q->pos[last] = i;
    heap_up(q, i);
    heap_down(q, q->pos[last]);
}

static void heap_clear(nd_heap *q)
{
    int32_t i;
    for (i = 0; i < q->n; i++)
        q->pos[q->h[i]] = -1;
    q->n = 0;
}

/* ------------------------------------------------------------------------ */
/* Graphs                                                                   */
/* ------------------------------------------------------------------------ */

static void graph_free(const dmc_alloc *al, nd_graph *g)
{
    dmc_free(al, g->xadj);
    dmc_free(al, g->adj);
    dmc_free(al, g->adjw);
    dmc_free(al, g->vw);
    dmc_free(al, g->cmap);
    dmc_free(al, g->part);
    memset(g, 0, sizeof *g);
}

/* xadj is given; allocates the rest for n vertices and xadj[n] edges */
static dmc_status graph_alloc_rest(const dmc_alloc *al, nd_graph *g)
{
    ALLOC(g->adj, g->xadj[g->n]);
    ALLOC(g->adjw, g->xadj[g->n]);
    ALLOC(g->vw, g->n);
    ALLOC(g->part, g->n);
    return DMC_OK;
oom:
    return DMC_ERROR_OUT_OF_MEMORY;
}

/* BFS from root: level[v] (-1: unreached), queue in visiting order; returns
 * the number of levels, *count the vertices reached. */
static int32_t bfs(const nd_graph *g, int32_t root, int32_t *level, int32_t *queue, int32_t *count)
{
    int32_t v, head = 0, tail = 0;
    for (v = 0; v < g->n; v++)
        level[v] = -1;
    level[root] = 0;
    queue[tail++] = root;
    while (head < tail) {
        size_t p;
        v = queue[head++];
        for (p = g->xadj[v]; p < g->xadj[v + 1]; p++) {
            int32_t u = g->adj[p];
            if (level[u] < 0) {
                level[u] = level[v] + 1;
                queue[tail++] = u;
            }
        }
    }
    *count = tail;
    return level[queue[tail - 1]] + 1;
}

/* A pseudo-peripheral vertex (George and Liu): BFS again from a vertex of
 * least degree in the last level while the eccentricity grows. */
static int32_t peripheral(const nd_graph *g, int32_t start, nd_work *w)
{
    int32_t r = start, cnt, h = bfs(g, r, w->level, w->queue, &cnt), it;
    for (it = 0; it < 8; it++) {
        int32_t i, x = -1, h2;
        size_t dx = 0;
        for (i = cnt - 1; i >= 0 && w->level[w->queue[i]] == h - 1; i--) {
            int32_t v = w->queue[i];
            size_t d = g->xadj[v + 1] - g->xadj[v];
            if (x < 0 || d < dx || (d == dx && v < x)) {
                x = v;
                dx = d;
            }
        }
        if (x == r)
            break;
        h2 = bfs(g, x, w->level, w->queue, &cnt);
        if (h2 <= h)
            break;
        r = x;
        h = h2;
    }
    return r;
}

/* ------------------------------------------------------------------------ */
/* Separators                                                               */
/* ------------------------------------------------------------------------ */

typedef struct nd_score {
    int64_t viol, sep, diff;
} nd_score;

static nd_score score(int64_t pw0, int64_t pw1, int64_t sep, int64_t maxpw)
{
    nd_score s;
    int64_t big = pw0 > pw1 ? pw0 : pw1;
    s.viol = big > maxpw ? big - maxpw : 0;
    s.sep = sep;
    s.diff = pw0 > pw1 ? pw0 - pw1 : pw1 - pw0;
    return s;
}

static int score_less(nd_score a, nd_score b)
{
    if (a.viol != b.viol)
        return a.viol < b.viol;
    if (a.sep != b.sep)
        return a.sep < b.sep;
    return a.diff < b.diff;
}

static nd_score graph_score(const nd_graph *g, int64_t maxpw)
{
    int64_t pw[3] = {0, 0, 0};
    int32_t v;
    for (v = 0; v < g->n; v++)
        pw[g->part[v]] += g->vw[v];
    return score(pw[0], pw[1], pw[2], maxpw);
}

/* The separator of a BFS level structure from root: the level that best
 * splits the weight, thinned (a separator vertex with no neighbour in one
 * part joins the other). Returns 0 if there are fewer than three levels. */
static int level_separator(nd_graph *g, int32_t root, int64_t total, int64_t maxpw, nd_work *w)
{
    int32_t cnt, h = bfs(g, root, w->level, w->queue, &cnt), k, v, bestk = -1;
    int32_t *lw = w->mark;
    int64_t a = 0;
    nd_score best = {0, 0, 0};
    if (h < 3)
        return 0;
    for (k = 0; k < h; k++)
        lw[k] = 0;
    for (v = 0; v < g->n; v++)
        if (w->level[v] >= 0)
            lw[w->level[v]] += g->vw[v];
    for (k = 0; k + 1 < h; k++) {
        if (k >= 1) {
            nd_score s = score(a, total - a - lw[k], lw[k], maxpw);
            if (bestk < 0 || score_less(s, best)) {
                best = s;
                bestk = k;
            }
        }
        a += lw[k];
    }
    for (v = 0; v < g->n; v++) {
        int32_t l = w->level[v];
        g->part[v] = (unsigned char)(l < 0 || l > bestk ? 1 : l == bestk ? 2 : 0);
    }
    for (k = 0; k < 2; k++) {
        unsigned char other = (unsigned char)(1 - k);
        for (v = 0; v < g->n; v++) {
            size_t p;
            int touches = 0;
            if (g->part[v] != 2)
                continue;
            for (p = g->xadj[v]; p < g->xadj[v + 1] && !touches; p++)
                touches = g->part[g->adj[p]] == other;
            if (!touches)
                g->part[v] = (unsigned char)k;
        }
    }
    return 1;
}

/* Moves separator vertex v into part `to`; its neighbours in the other part
 * enter the separator. Logs every change of part. */
static void fm_move(nd_graph *g, nd_work *w, int32_t v, int to, int64_t *pw, int64_t *sep,
                    size_t *nlog)
{
    int other = 1 - to;
    int32_t *edto = to ? w->ed1 : w->ed0, *edother = to ? w->ed0 : w->ed1;
    size_t p, q;
    heap_remove(&w->q[0], v);
    heap_remove(&w->q[1], v);
    w->lock[v] = w->stamp;
    w->logv[*nlog] = v;
    w->logp[(*nlog)++] = 2;
    g->part[v] = (unsigned char)to;
    pw[to] += g->vw[v];
    *sep -= g->vw[v];
    for (p = g->xadj[v]; p < g->xadj[v + 1]; p++) {
        int32_t x = g->adj[p];
        if (g->part[x] == 2) {
            edto[x] += g->vw[v];
            heap_add(&w->q[other], x, -g->vw[v]);
        }
    }
    for (p = g->xadj[v]; p < g->xadj[v + 1]; p++) {
        int32_t u = g->adj[p];
        if (g->part[u] != other)
            continue;
        w->logv[*nlog] = u;
        w->logp[(*nlog)++] = (unsigned char)other;
        g->part[u] = 2;
        pw[other] -= g->vw[u];
        *sep += g->vw[u];
        w->ed0[u] = 0;
        w->ed1[u] = 0;
        for (q = g->xadj[u]; q < g->xadj[u + 1]; q++) {
            int32_t y = g->adj[q];
            if (g->part[y] == 2) {
                edother[y] -= g->vw[u];
                heap_add(&w->q[to], y, g->vw[u]);
            } else if (g->part[y] == 0) {
                w->ed0[u] += g->vw[y];
            } else {
                w->ed1[u] += g->vw[y];
            }
        }
        if (w->lock[u] != w->stamp) {
            heap_insert(&w->q[0], u, g->vw[u] - w->ed1[u]);
            heap_insert(&w->q[1], u, g->vw[u] - w->ed0[u]);
        }
    }
}

/* Fiduccia-Mattheyses-like refinement of the separator in g->part: each
 * pass moves separator vertices by best gain (weight leaving the
 * separator minus weight entering it) while the balance allows, each
 * vertex at most once, and keeps the best prefix of the moves. */
static void fm_refine(nd_graph *g, int64_t maxpw, int passes, nd_work *w)
{
    int32_t n = g->n, v, pass;
    int32_t limit = n / ND_LIMDIV < ND_LIMMIN ? ND_LIMMIN : n / ND_LIMDIV > ND_LIMMAX ? ND_LIMMAX : n / ND_LIMDIV;
    for (pass = 0; pass < passes; pass++) {
        int64_t pw[2] = {0, 0}, sep = 0;
        size_t nlog = 0, bestlog = 0;
        int32_t moves = 0, lastimp = 0;
        nd_score best;
        w->stamp++;
        for (v = 0; v < n; v++) {
            if (g->part[v] < 2) {
                pw[g->part[v]] += g->vw[v];
                continue;
            }
            sep += g->vw[v];
        }
        for (v = 0; v < n; v++) {
            size_t p;
            if (g->part[v] != 2)
                continue;
            w->ed0[v] = 0;
            w->ed1[v] = 0;
            for (p = g->xadj[v]; p < g->xadj[v + 1]; p++) {
                int32_t u = g->adj[p];
                if (g->part[u] == 0)
                    w->ed0[v] += g->vw[u];
                else if (g->part[u] == 1)
                    w->ed1[v] += g->vw[u];
            }
            heap_insert(&w->q[0], v, g->vw[v] - w->ed1[v]);
            heap_insert(&w->q[1], v, g->vw[v] - w->ed0[v]);
        }
        best = score(pw[0], pw[1], sep, maxpw);
        for (;;) {
            int32_t v0 = w->q[0].n ? w->q[0].h[0] : -1, v1 = w->q[1].n ? w->q[1].h[0] : -1;
            int ok0 = v0 >= 0 && (pw[0] + g->vw[v0] <= maxpw || pw[0] + g->vw[v0] <= pw[1]);
            int ok1 = v1 >= 0 && (pw[1] + g->vw[v1] <= maxpw || pw[1] + g->vw[v1] <= pw[0]);
            int to;
            nd_score s;
            if (!ok0 && !ok1)
                break;
            if (ok0 && ok1) {
                int32_t k0 = w->q[0].key[v0], k1 = w->q[1].key[v1];
                to = k0 > k1 ? 0 : k1 > k0 ? 1 : pw[0] <= pw[1] ? 0 : 1;
            } else {
                to = ok0 ? 0 : 1;
            }
            v = to ? v1 : v0;
            if (nlog + 1 + (g->xadj[v + 1] - g->xadj[v]) > w->logcap)
                break;
            fm_move(g, w, v, to, pw, &sep, &nlog);
            moves++;
            s = score(pw[0], pw[1], sep, maxpw);
            if (score_less(s, best)) {
                best = s;
                bestlog = nlog;
                lastimp = moves;
            } else if (moves - lastimp >= limit) {
                break;
            }
        }
        heap_clear(&w->q[0]);
        heap_clear(&w->q[1]);
        while (nlog > bestlog) {
            nlog--;
            g->part[w->logv[nlog]] = w->logp[nlog];
        }
        if (bestlog == 0)
            break;
    }
}

/* A separator grown from seed: part 0 starts as {seed}'s side of the
 * separator {seed} and takes, one at a time, the separator vertex that
 * pulls the least weight into the separator, until it holds half of the
 * weight. */
static void grow_separator(nd_graph *g, int32_t seed, int64_t total, nd_work *w)
{
    int64_t pw[2], sep;
    int32_t v;
    size_t p, nlog;
    for (v = 0; v < g->n; v++)
        g->part[v] = 1;
    g->part[seed] = 2;
    pw[0] = 0;
    pw[1] = total - g->vw[seed];
    sep = g->vw[seed];
    w->stamp++;
    w->ed0[seed] = 0;
    w->ed1[seed] = 0;
    for (p = g->xadj[seed]; p < g->xadj[seed + 1]; p++)
        w->ed1[seed] += g->vw[g->adj[p]];
    heap_insert(&w->q[0], seed, g->vw[seed] - w->ed1[seed]);
    while (w->q[0].n > 0 && 2 * pw[0] + sep < total) {
        nlog = 0;
        fm_move(g, w, w->q[0].h[0], 0, pw, &sep, &nlog);
    }
    heap_clear(&w->q[0]);
    heap_clear(&w->q[1]);
}

/* ------------------------------------------------------------------------ */
/* Coarsening                                                               */
/* ------------------------------------------------------------------------ */

/* Heavy-edge matching, vertices visited in a fixed pseudo-random order, each matched to its unmatched neighbour of heaviest edge (ties:
 * lightest, then lowest index), the coarse graph c built from the pairs. */
static dmc_status coarsen(const dmc_alloc *al, nd_graph *g, nd_graph *c, int64_t total,
                          nd_work *w)
{
    int32_t n = g->n, v, t, nc = 0, *match = w->level, *order = w->queue, *cnt = w->mark;
    int32_t *slot = w->ed0;
    int64_t maxvw = 3 * total / (2 * ND_COARSEN_TO);
    size_t p;
    if (maxvw < 2)
        maxvw = 2;
    /* visit order: a fixed-seed shuffle (xorshift64), the same everywhere */
    for (v = 0; v < n; v++)
        order[v] = v;
    for (v = n - 1; v > 0; v--) {
        int32_t j, x;
        w->rng ^= w->rng << 13;
        w->rng ^= w->rng >> 7;
        w->rng ^= w->rng << 17;
        j = (int32_t)(w->rng % (uint64_t)(v + 1));
        x = order[v];
        order[v] = order[j];
        order[j] = x;
    }
    for (v = 0; v < n; v++)
        match[v] = -1;
    for (t = 0; t < n; t++) {
        int32_t best = -1, bw = 0;
        v = order[t];
        if (match[v] >= 0)
            continue;
        for (p = g->xadj[v]; p < g->xadj[v + 1]; p++) {
            int32_t u = g->adj[p], ew = g->adjw[p];
            if (match[u] >= 0 || (int64_t)g->vw[v] + g->vw[u] > maxvw)
                continue;
            if (best < 0 || ew > bw ||
                (ew == bw && (g->vw[u] < g->vw[best] || (g->vw[u] == g->vw[best] && u < best)))) {
                best = u;
                bw = ew;
            }
        }
        if (best < 0) {
            match[v] = v;
        } else {
            match[v] = best;
            match[best] = v;
        }
    }
    ALLOC(g->cmap, n);
    for (v = 0; v < n; v++)
        if (match[v] >= v) {
            g->cmap[v] = nc;
            g->cmap[match[v]] = nc;
            nc++;
        }
    memset(c, 0, sizeof *c);
    c->n = nc;
    ALLOC(c->xadj, (size_t)nc + 1);
    ALLOC(c->vw, nc);
    ALLOC(c->part, nc);
    /* the lists into the scratch ebuf/wbuf, then copied: cnt[] marks the
     * coarse neighbours seen, slot[] their place in the current list */
    for (t = 0; t < nc; t++)
        cnt[t] = -1;
    {
        size_t e = 0;
        c->xadj[0] = 0;
        for (v = 0, t = 0; v < n; v++) {
            int32_t k, x;
            size_t e0 = e;
            if (match[v] < v)
                continue;
            c->vw[t] = g->vw[v] + (match[v] != v ? g->vw[match[v]] : 0);
            for (k = 0, x = v; k < 2; k++, x = match[v]) {
                for (p = g->xadj[x]; p < g->xadj[x + 1]; p++) {
                    int32_t cu = g->cmap[g->adj[p]], ew = g->adjw[p];
                    if (cu == t)
                        continue;
                    if (cnt[cu] != t) {
                        cnt[cu] = t;
                        slot[cu] = (int32_t)(e - e0);
                        w->ebuf[e] = cu;
                        w->wbuf[e] = ew;
                        e++;
                    } else {
                        int32_t *aw = &w->wbuf[e0 + (size_t)slot[cu]];
                        *aw = *aw > INT32_MAX - ew ? INT32_MAX : *aw + ew;
                    }
                }
                if (match[v] == v)
                    break;
            }
            c->xadj[++t] = e;
        }
        ALLOC(c->adj, e);
        ALLOC(c->adjw, e);
        memcpy(c->adj, w->ebuf, e * sizeof *c->adj);
        memcpy(c->adjw, w->wbuf, e * sizeof *c->adjw);
    }
    return DMC_OK;
oom:
    graph_free(al, c);
    return DMC_ERROR_OUT_OF_MEMORY;
}

/* A multilevel bisection of levels[0] into its part[]; *found = 0 if the
 * coarsest graph has no level structure to cut. */
static dmc_status bisect_once(const dmc_alloc *al, nd_graph *levels, int64_t total, int64_t maxpw,
                              nd_work *w, int *found)
{
    int32_t nl = 1, l, v, t;
    dmc_status status = DMC_OK;
    nd_graph *c;
    nd_score best = {0, 0, 0};
    *found = 0;
    while (nl < ND_MAX_LEVELS && levels[nl - 1].n > ND_COARSEN_TO) {
        status = coarsen(al, &levels[nl - 1], &levels[nl], total, w);
        if (status != DMC_OK)
            goto done;
        if ((int64_t)levels[nl].n * 20 > (int64_t)levels[nl - 1].n * ND_SHRINK) {
            graph_free(al, &levels[nl]);
            break;
        }
        nl++;
    }
    c = &levels[nl - 1];
    for (t = 0; t < 2 * ND_TRIALS; t++) {
        int32_t root = (int32_t)((int64_t)(t / 2) * c->n / ND_TRIALS);
        nd_score s;
        if (t % 2 == 0) {
            if (!level_separator(c, peripheral(c, root, w), total, maxpw, w))
                continue;
        } else {
            grow_separator(c, root, total, w);
        }
        fm_refine(c, maxpw, ND_TRIAL_PASSES, w);
        s = graph_score(c, maxpw);
        if (s.viol == 0 && s.sep > 0 && s.sep < total && (!*found || score_less(s, best))) {
            *found = 1;
            best = s;
            memcpy(w->best, c->part, (size_t)c->n);
        }
    }
    if (!*found)
        goto done;
    memcpy(c->part, w->best, (size_t)c->n);
    fm_refine(c, maxpw, ND_PASSES, w);
    for (l = nl - 1; l > 0; l--) {
        nd_graph *f = &levels[l - 1];
        for (v = 0; v < f->n; v++)
            f->part[v] = levels[l].part[f->cmap[v]];
        fm_refine(f, maxpw, ND_PASSES, w);
    }
done:
    for (l = 1; l < nl; l++)
        graph_free(al, &levels[l]);
    if (nl < ND_MAX_LEVELS)
        graph_free(al, &levels[nl]);
    dmc_free(al, levels[0].cmap);
    levels[0].cmap = NULL;
    return status;
}

/* A vertex separator of the connected graph levels[0] into its part[];
 * *ok = 0 if none leaves both parts non-empty. */
static dmc_status bisect(const dmc_alloc *al, nd_graph *levels, nd_work *w, int *ok)
{
    int32_t v, n = levels[0].n;
    int64_t total = 0;
    int found, has[3] = {0, 0, 0};
    dmc_status status;
    for (v = 0; v < n; v++)
        total += levels[0].vw[v];
    *ok = 0;
    status = bisect_once(al, levels, total, total * ND_UB_NUM / ND_UB_DEN, w, &found);
    if (status != DMC_OK || !found)
        return status;
    for (v = 0; v < n; v++)
        has[levels[0].part[v]] = 1;
    *ok = has[0] && has[1];
    return DMC_OK;
}

/* ------------------------------------------------------------------------ */
/* Driver                                                                   */
/* ------------------------------------------------------------------------ */

/* Orders verts[0..m) (loc[] maps them to 0..m-1; -1: outside, -2: dense)
 * by AMD on their subgraph, with the outside neighbours (separators,
 * ordered later) as a halo that counts in the degrees; hloc[] (all -1) is
 * scratch. */
static dmc_status order_amd(const dmc_alloc *al, const size_t *gp, const int32_t *gi,
                            int32_t *verts, int32_t m, const int32_t *loc, int32_t *hloc,
                            int32_t *tmp)
{
    size_t *lp = NULL, e = 0, p;
    int32_t *li = NULL, *lperm = NULL, *hdeg = NULL, i, nd, nh = 0;
    dmc_status status = DMC_ERROR_OUT_OF_MEMORY;
    if (m <= 1)
        return DMC_OK;
    /* the halo, in order of first appearance */
    for (i = 0; i < m; i++)
        for (p = gp[verts[i]]; p < gp[verts[i] + 1]; p++) {
            int32_t u = gi[p];
            if (loc[u] >= 0)
                e++;
            else if (loc[u] == -1) {
                e += 2;
                if (hloc[u] < 0)
                    hloc[u] = m + nh++;
            }
        }
    ALLOC(lp, (size_t)m + (size_t)nh + 1);
    ALLOC(li, e);
    ALLOC(lperm, m);
    ALLOC(hdeg, (size_t)nh + 1);
    for (i = 0; i < nh; i++)
        hdeg[i] = 0;
    for (i = 0; i < m; i++)
        for (p = gp[verts[i]]; p < gp[verts[i] + 1]; p++)
            if (loc[gi[p]] == -1)
                hdeg[hloc[gi[p]] - m]++;
    e = 0;
    for (i = 0; i < m; i++) {
        lp[i] = e;
        for (p = gp[verts[i]]; p < gp[verts[i] + 1]; p++) {
            int32_t u = gi[p];
            if (loc[u] >= 0)
                li[e++] = loc[u];
            else if (loc[u] == -1)
                li[e++] = hloc[u];
        }
    }
    /* each halo vertex's list: its inner neighbours */
    for (i = 0; i < nh; i++) {
        lp[m + i] = e;
        e += (size_t)hdeg[i];
        hdeg[i] = 0;
    }
    lp[m + nh] = e;
    for (i = 0; i < m; i++)
        for (p = gp[verts[i]]; p < gp[verts[i] + 1]; p++) {
            int32_t u = gi[p];
            if (loc[u] == -1) {
                int32_t h = hloc[u] - m;
                li[lp[m + h] + (size_t)hdeg[h]++] = i;
            }
        }
    status = dmc_amd_order_halo(al, m + nh, m, lp, li, lperm, &nd);
    if (status == DMC_OK) {
        memcpy(tmp, verts, (size_t)m * sizeof *tmp);
        for (i = 0; i < m; i++)
            verts[i] = tmp[lperm[i]];
    }
oom:
    for (i = 0; i < m; i++)
        for (p = gp[verts[i]]; p < gp[verts[i] + 1]; p++)
            hloc[gi[p]] = -1;
    dmc_free(al, lp);
    dmc_free(al, li);
    dmc_free(al, lperm);
    dmc_free(al, hdeg);
    return status;
}

dmc_status dmc_nd_order(const dmc_alloc *al, int32_t n, const size_t *gp, const int32_t *gi,
                        int32_t leaf, int32_t *perm, int32_t *ndense_out)
{
    nd_work W, *w = &W;
    nd_graph levels[ND_MAX_LEVELS];
    int32_t *loc = NULL, *hloc = NULL, *stack = NULL, *tmp = NULL, i, nn = 0, sp = 0, dense;
    dmc_status status = DMC_ERROR_OUT_OF_MEMORY;

    memset(w, 0, sizeof *w);
    memset(levels, 0, sizeof levels);
    *ndense_out = 0;
    if (n == 0)
        return DMC_OK;
    if (leaf <= 0)
        leaf = DMC_ND_LEAF_DEFAULT;
    {
        double d = 10.0 * sqrt((double)n);
        dense = d < 16.0 ? 16 : (d >= (double)n ? n : (int32_t)d);
    }
    for (i = 0; i < n; i++)
        if (gp[i + 1] - gp[i] <= (size_t)dense)
            perm[nn++] = i;
    {
        int32_t k = nn;
        for (i = 0; i < n; i++)
            if (gp[i + 1] - gp[i] > (size_t)dense)
                perm[k++] = i;
    }
    w->al = al;
    w->rng = 88172645463325252ull;
    w->logcap = 3 * (size_t)nn + 1;
    ALLOC(loc, n);
    ALLOC(hloc, n);
    ALLOC(stack, 2 * (size_t)nn + 2);
    ALLOC(tmp, (size_t)nn + 1);
    ALLOC(w->queue, (size_t)nn + 1);
    ALLOC(w->level, (size_t)nn + 1);
    ALLOC(w->mark, (size_t)nn + 1);
    ALLOC(w->ed0, (size_t)nn + 1);
    ALLOC(w->ed1, (size_t)nn + 1);
    ALLOC(w->lock, (size_t)nn + 1);
    ALLOC(w->logv, w->logcap);
    ALLOC(w->logp, w->logcap);
    ALLOC(w->best, (size_t)nn + 1);
    for (i = 0; i < 2; i++) {
        ALLOC(w->q[i].h, (size_t)nn + 1);
        ALLOC(w->q[i].pos, (size_t)nn + 1);
        ALLOC(w->q[i].key, (size_t)nn + 1);
    }
    for (i = 0; i < n; i++) {
        loc[i] = -1;
        hloc[i] = -1;
    }
    for (i = nn; i < n; i++)
        loc[perm[i]] = -2;
    /* scratch for the coarse graphs' lists: at most the edges among the
     * non-dense vertices */
    {
        size_t e = 0, p;
        for (i = 0; i < nn; i++)
            for (p = gp[perm[i]]; p < gp[perm[i] + 1]; p++)
                e += loc[gi[p]] != -2;
        ALLOC(w->ebuf, e + 1);
        ALLOC(w->wbuf, e + 1);
    }
    for (i = 0; i <= nn; i++) {
        w->q[0].pos[i] = -1;
        w->q[1].pos[i] = -1;
        w->lock[i] = 0;
    }
    if (nn > 0) {
        stack[sp++] = 0;
        stack[sp++] = nn;
    }
    while (sp > 0) {
        int32_t hi = stack[--sp], lo = stack[--sp], m = hi - lo, *verts = perm + lo;
        nd_graph *g = &levels[0];
        int ok = 0, cnt;
        for (i = 0; i < m; i++)
            loc[verts[i]] = i;
        if (m <= leaf) {
            status = order_amd(al, gp, gi, verts, m, loc, hloc, tmp);
            for (i = 0; i < m; i++)
                loc[verts[i]] = -1;
            if (status != DMC_OK)
                goto done;
            continue;
        }
        /* the subgraph, unit weights */
        g->n = m;
        ALLOC(g->xadj, (size_t)m + 1);
        {
            size_t e = 0, p;
            for (i = 0; i < m; i++)
                for (p = gp[verts[i]]; p < gp[verts[i] + 1]; p++)
                    e += loc[gi[p]] >= 0;
            g->xadj[m] = e;
            if (graph_alloc_rest(al, g) != DMC_OK)
                goto oom;
            e = 0;
            for (i = 0; i < m; i++) {
                g->xadj[i] = e;
                g->vw[i] = 1;
                for (p = gp[verts[i]]; p < gp[verts[i] + 1]; p++)
                    if (loc[gi[p]] >= 0) {
                        g->adj[e] = loc[gi[p]];
                        g->adjw[e++] = 1;
                    }
            }
        }
        bfs(g, 0, w->level, w->queue, &cnt);
        if (cnt < m) {
            /* components, in order of their first vertex; small ones are
             * grouped into ranges of at most leaf vertices */
            int32_t *comp = w->mark, *start = w->ed0, nc = 0, c, run0 = 0, runsz = 0;
            for (i = 0; i < m; i++)
                comp[i] = -1;
            for (i = 0; i < m; i++) {
                int32_t j;
                if (comp[i] >= 0)
                    continue;
                bfs(g, i, w->level, w->queue, &cnt);
                for (j = 0; j < cnt; j++)
                    comp[w->queue[j]] = nc;
                start[nc++] = cnt;
            }
            {
                int32_t sum = 0;
                for (c = 0; c < nc; c++) {
                    int32_t x = start[c];
                    start[c] = sum;
                    sum += x;
                }
                start[nc] = sum;
            }
            memcpy(tmp, verts, (size_t)m * sizeof *tmp);
            {
                int32_t *fill = w->ed1;
                for (c = 0; c < nc; c++)
                    fill[c] = start[c];
                for (i = 0; i < m; i++)
                    verts[fill[comp[i]]++] = tmp[i];
            }
            for (c = 0; c < nc; c++) {
                int32_t sz = start[c + 1] - start[c];
                if (runsz > 0 && runsz + sz > leaf) {
                    stack[sp++] = lo + run0;
                    stack[sp++] = lo + run0 + runsz;
                    runsz = 0;
                }
                if (runsz == 0)
                    run0 = start[c];
                runsz += sz;
            }
            stack[sp++] = lo + run0;
            stack[sp++] = lo + run0 + runsz;
        } else {
            status = bisect(al, levels, w, &ok);
            if (status != DMC_OK)
                goto done;
            if (ok) {
                /* part 0, part 1, then the separator */
                int32_t k = 0, n0 = 0, n1 = 0, part;
                for (part = 0; part < 3; part++)
                    for (i = 0; i < m; i++)
                        if (g->part[i] == part) {
                            tmp[k++] = verts[i];
                            n0 += part == 0;
                            n1 += part == 1;
                        }
                memcpy(verts, tmp, (size_t)m * sizeof *tmp);
                stack[sp++] = lo + n0;
                stack[sp++] = lo + n0 + n1;
                stack[sp++] = lo;
                stack[sp++] = lo + n0;
            }
        }
        graph_free(al, g);
        if (!ok && cnt == m) {
            /* no separator (a near-clique): minimum degree on the whole */
            status = order_amd(al, gp, gi, verts, m, loc, hloc, tmp);
            if (status != DMC_OK)
                goto done;
        }
        for (i = 0; i < m; i++)
            loc[verts[i]] = -1;
    }
    *ndense_out = n - nn;
    status = DMC_OK;
    goto done;
oom:
    status = DMC_ERROR_OUT_OF_MEMORY;
done:
    graph_free(al, &levels[0]);
    dmc_free(al, loc);
    dmc_free(al, hloc);
    dmc_free(al, stack);
    dmc_free(al, tmp);
    dmc_free(al, w->queue);
    dmc_free(al, w->level);
    dmc_free(al, w->mark);
    dmc_free(al, w->ed0);
    dmc_free(al, w->ed1);
    dmc_free(al, w->lock);
    dmc_free(al, w->logv);
    dmc_free(al, w->logp);
    dmc_free(al, w->best);
    dmc_free(al, w->ebuf);
    dmc_free(al, w->wbuf);
    for (i = 0; i < 2; i++) {
        dmc_free(al, w->q[i].h);
        dmc_free(al, w->q[i].pos);
        dmc_free(al, w->q[i].key);
    }
    return status;
}
