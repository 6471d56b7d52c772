/*
 * connectivity.c - the connectivity coder (see connectivity.h and
 * docs/FORMAT.md, "CONN chunk").
 *
 * Triangles are visited depth first across edges shared by exactly two
 * consistently oriented triangles, as in Edgebreaker: each triangle entered
 * across an edge (a, b) only needs its third vertex, the apex, and two bits
 * saying whether the traversal leaves across its other two edges. What
 * makes it cheap is that encoder and decoder both keep the set of
 * *unmatched* half-edges of the triangles decoded so far (a half-edge whose
 * reverse no decoded triangle has yet) - the boundary of the decoded region:
 *
 * - an apex that is not new is nearly always the far end of an unmatched
 *   half-edge leaving b ("right") or entering a ("left"): it is coded as
 *   that choice, not as a vertex number;
 * - a traversal bit across an edge whose reverse is already decoded must be
 *   0, and is not coded at all.
 *
 * - an edge the traversal decides not to cross is *closed*: it leaves the
 *   lists for good, so a hole's edges do not crowd the candidates, and the
 *   next edges of that hole are predicted from it;
 * - an apex a few steps further along the boundary (Edgebreaker's split
 *   cases, mostly two steps back from b) is coded as that walk;
 * - a tree (the triangles from one root to the next) that repeats an
 *   earlier self-contained one, as the many copies of a part in a model do,
 *   is coded as a copy: the encoder makes two passes, the first to find them.
 *
 * Everything else (new vertices, far split cases, where a new tree starts)
 * is coded with adaptive binary contexts that slow down as they learn
 * (conn_prob). Degenerate triangles and
 * non-manifold or inconsistently oriented edges are never crossed, so every
 * triangle list is accepted. Lists are scanned at most LIST_LIMIT deep, so
 * a hostile mesh costs linear time.
 */
#include "connectivity.h"
#include "fenwick.h"

#include "rangecoder.h"

#include <stdlib.h>

#define NONE UINT32_MAX
#define LIST_LIMIT 16
#define DEG_CONTEXTS 8
#define RATE_LIMIT 32
#define NEW_CONTEXTS (4 * DEG_CONTEXTS * DEG_CONTEXTS)
#define RL_CONTEXTS (2 * DEG_CONTEXTS * DEG_CONTEXTS)
#define REPEAT_MIN 4   /* triangles a tree needs for the encoder to copy it */
#define WALK_LIMIT 32 /* steps along the boundary an other apex is looked for */

enum apex_kind { APEX_NEW = 0, APEX_RIGHT = 1, APEX_LEFT = 2, APEX_OTHER = 3 };

/* A binary context whose adaptation slows down as it sees more bits: 1/2,
 * 1/3, ... of the error, down to 1/RATE_LIMIT, so that the many sparse
 * contexts learn fast and the busy ones settle (FORMAT.md, "CONN"). */
typedef struct conn_prob {
    uint16_t p;     /* probability of a 0, in 1/65536 */
    uint16_t seen;  /* bits seen, up to RATE_LIMIT - 2 */
} conn_prob;

static unsigned conn_prob_12(const conn_prob *c)
{
    unsigned q = c->p >> 4;
    return q < 32 ? 32 : q > 4064 ? 4064 : q;
}

static void conn_prob_update(conn_prob *c, unsigned bit)
{
    unsigned d = c->seen + 2u;
    if (bit)
        c->p = (uint16_t)(c->p - c->p / d);
    else
        c->p = (uint16_t)(c->p + (65535u - c->p) / d);
    if (c->seen < RATE_LIMIT - 2)
        c->seen++;
}

static void conn_encode_bit(dmc_rc_encoder *rc, conn_prob *c, unsigned bit)
{
    dmc_prob q = (dmc_prob)conn_prob_12(c);
    dmc_rc_encode_bit(rc, &q, bit);
    conn_prob_update(c, bit);
}

static unsigned conn_decode_bit(dmc_rc_decoder *rc, conn_prob *c)
{
    dmc_prob q = (dmc_prob)conn_prob_12(c);
    unsigned bit = dmc_rc_decode_bit(rc, &q);
    conn_prob_update(c, bit);
    return bit;
}

typedef struct conn_models {
    conn_prob child[4][2][2][3]; /* [apex kind][which child][right child is 0][ends on a hole] */
    conn_prob root_third[2];    /* [third edge's reverse seen] */
    conn_prob resume;           /* a deferred left edge still leads somewhere */
    /* [degree of a][degree of b]: how many decoded triangles already touch
     * the entry edge's ends tells how close their fans are to closing, the
     * way a valence coder knows it */
    conn_prob is_new[NEW_CONTEXTS]; /* new_context() */
    conn_prob is_new_root;
    conn_prob is_right[RL_CONTEXTS]; /* rl_context(): [e][da][db] */
    conn_prob is_left[RL_CONTEXTS];
    dmc_int_model right_index, left_index;
    conn_prob on_boundary[2];   /* [root corner]: an other apex still has unmatched edges */
    conn_prob near;             /* an other apex is a few steps along the boundary */
    conn_prob near_forward;     /* ... forward from a, not back from b */
    dmc_int_model near_steps[2]; /* [forward]: steps - 2 */
    dmc_int_model rank[2];     /* its rank among such vertices, newest first */
    conn_prob repeat;          /* a tree repeats an earlier one */
    dmc_int_model repeat_back; /* trees back to it, less one */
    dmc_int_model back[2];     /* distance back from the newest vertex [root corner] */
} conn_models;

static void init_prob_array(conn_prob *p, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        p[i].p = 32768;
        p[i].seen = 0;
    }
}

static void init_models(conn_models *m)
{
    init_prob_array(&m->child[0][0][0][0], sizeof m->child / sizeof(conn_prob));
    init_prob_array(m->root_third, 2);
    init_prob_array(&m->resume, 1);
    init_prob_array(m->is_new, NEW_CONTEXTS);
    init_prob_array(&m->is_new_root, 1);
    init_prob_array(m->is_right, RL_CONTEXTS);
    init_prob_array(m->is_left, RL_CONTEXTS);
    dmc_int_model_init(&m->right_index);
    dmc_int_model_init(&m->left_index);
    init_prob_array(m->on_boundary, 2);
    init_prob_array(&m->repeat, 1);
    dmc_int_model_init(&m->repeat_back);
    init_prob_array(&m->near, 1);
    init_prob_array(&m->near_forward, 1);
    dmc_int_model_init(&m->near_steps[0]);
    dmc_int_model_init(&m->near_steps[1]);
    dmc_int_model_init(&m->rank[0]);
    dmc_int_model_init(&m->rank[1]);
    dmc_int_model_init(&m->back[0]);
    dmc_int_model_init(&m->back[1]);
}

/* ---- the decoded region's unmatched half-edges --------------------------------- */

/* Corner c of triangle c / 3 stands for its half-edge from tri[c] to the
 * next corner's vertex. Unmatched corners sit in two lists, by the vertex
 * they leave and by the vertex they enter, newest first. */
typedef struct boundary {
    const uint32_t *tri;      /* corners' vertices (either numbering) */
    uint32_t *out_head, *in_head;   /* per vertex */
    uint32_t *out_next, *out_prev, *in_next, *in_prev; /* per corner */
    unsigned char *matched;   /* per corner */
    uint32_t *degree;         /* per vertex: decoded triangles touching it */
    unsigned char *hole;      /* per vertex: it has a closed edge */
} boundary;

static uint32_t next_corner(uint32_t c) { return c - c % 3 + (c % 3 + 1) % 3; }
static uint32_t corner_from(const boundary *b, uint32_t c) { return b->tri[c]; }
static uint32_t corner_to(const boundary *b, uint32_t c) { return b->tri[next_corner(c)]; }

static int is_degenerate(const uint32_t *t)
{
    return t[0] == t[1] || t[1] == t[2] || t[2] == t[0];
}

static dmc_status boundary_init(boundary *b, const dmc_alloc *alloc, const uint32_t *tri,
                                uint32_t V, uint32_t T, dmc_error *err)
{
    size_t n = (size_t)T * 3 + 1, i;
    b->tri = tri;
    b->out_head = dmc_alloc_array(alloc, (size_t)V + 1, sizeof(uint32_t));
    b->in_head = dmc_alloc_array(alloc, (size_t)V + 1, sizeof(uint32_t));
    b->out_next = dmc_alloc_array(alloc, n, sizeof(uint32_t));
    b->out_prev = dmc_alloc_array(alloc, n, sizeof(uint32_t));
    b->in_next = dmc_alloc_array(alloc, n, sizeof(uint32_t));
    b->in_prev = dmc_alloc_array(alloc, n, sizeof(uint32_t));
    b->matched = dmc_alloc_zeroed(alloc, n, 1);
    b->degree = dmc_alloc_zeroed(alloc, (size_t)V + 1, sizeof(uint32_t));
    b->hole = dmc_alloc_zeroed(alloc, (size_t)V + 1, 1);
    if (!b->degree || !b->hole || !b->out_head || !b->in_head || !b->out_next || !b->out_prev || !b->in_next || !b->in_prev ||
        !b->matched)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the connectivity coder");
    for (i = 0; i <= V; i++)
        b->out_head[i] = b->in_head[i] = NONE;
    return DMC_OK;
}

static void boundary_free(boundary *b, const dmc_alloc *alloc)
{
    dmc_free(alloc, b->out_head);
    dmc_free(alloc, b->in_head);
    dmc_free(alloc, b->out_next);
    dmc_free(alloc, b->out_prev);
    dmc_free(alloc, b->in_next);
    dmc_free(alloc, b->in_prev);
    dmc_free(alloc, b->matched);
    dmc_free(alloc, b->degree);
    dmc_free(alloc, b->hole);
}

static void list_insert(uint32_t *head, uint32_t *next, uint32_t *prev, uint32_t key, uint32_t c)
{
    next[c] = head[key];
    prev[c] = NONE;
    if (head[key] != NONE)
        prev[head[key]] = c;
    head[key] = c;
}

static void list_remove(uint32_t *head, uint32_t *next, uint32_t *prev, uint32_t key, uint32_t c)
{
    if (prev[c] != NONE)
        next[prev[c]] = next[c];
    else
        head[key] = next[c];
    if (next[c] != NONE)
        prev[next[c]] = prev[c];
}

/* Adds triangle t (its corners already in tri): each half-edge either
 * matches an unmatched reverse (both become matched) or joins the lists. */
static void boundary_add(boundary *b, uint32_t t)
{
    int k;
    if (is_degenerate(b->tri + 3 * (size_t)t)) {
        /* never crossed, so never part of the boundary either: its edges
         * count as matched, and no traversal bit is spent on them */
        b->matched[3 * t] = b->matched[3 * t + 1] = b->matched[3 * t + 2] = 1;
        return;
    }
    for (k = 0; k < 3; k++) {
        uint32_t c = 3 * t + (uint32_t)k, u = corner_from(b, c), v = corner_to(b, c);
        uint32_t d = b->out_head[v], steps = 0;
        b->degree[u]++;
        while (d != NONE && steps++ < LIST_LIMIT && corner_to(b, d) != u)
            d = b->out_next[d];
        if (d != NONE && steps <= LIST_LIMIT && corner_to(b, d) == u) {
            list_remove(b->out_head, b->out_next, b->out_prev, v, d);
            list_remove(b->in_head, b->in_next, b->in_prev, u, d);
            b->matched[c] = b->matched[d] = 1;
        } else {
            list_insert(b->out_head, b->out_next, b->out_prev, u, c);
            list_insert(b->in_head, b->in_next, b->in_prev, v, c);
        }
    }
}

/* Closes unmatched corner c: the traversal said it never crosses it, so it
 * is a hole's edge (or one it cannot cross) and leaves the lists, where it
 * would only stand in the way of candidates and ranks. Its ends are marked
 * as on a hole: the next edges there likely are too. */
static void boundary_close(boundary *b, uint32_t c)
{
    uint32_t u = corner_from(b, c), v = corner_to(b, c);
    if (b->matched[c])
        return;
    list_remove(b->out_head, b->out_next, b->out_prev, u, c);
    list_remove(b->in_head, b->in_next, b->in_prev, v, c);
    b->matched[c] = 1;
    if (b->hole[u] < 2)
        b->hole[u]++;
    if (b->hole[v] < 2)
        b->hole[v]++;
}

static unsigned hole_context(const boundary *b, uint32_t c)
{
    return (unsigned)(b->hole[corner_from(b, c)] == 1) + (b->hole[corner_to(b, c)] == 1);
}

/* The boundary vertices (those with an unmatched half-edge), by decoder
 * number, in a Fenwick tree: an apex that is neither new nor a candidate is
 * nearly always one of them, and its rank among them is much smaller than
 * its distance among all vertices. */
typedef struct active_set {
    dmc_fenwick counts;
    unsigned char *flag;
    uint32_t total;
} active_set;

static dmc_status active_init(active_set *s, const dmc_alloc *alloc, uint32_t n, dmc_error *err)
{
    dmc_status st = dmc_fenwick_init(&s->counts, alloc, n, 0, "the connectivity coder", err);
    s->total = 0;
    s->flag = dmc_alloc_zeroed(alloc, (size_t)n + 1, 1);
    if (st == DMC_OK && !s->flag)
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the connectivity coder");
    return st;
}

static void active_free(active_set *s, const dmc_alloc *alloc)
{
    dmc_fenwick_free(&s->counts, alloc);
    dmc_free(alloc, s->flag);
}

static void active_set_flag(active_set *s, uint32_t i, unsigned on)
{
    if (s->flag[i] == on)
        return;
    s->flag[i] = (unsigned char)on;
    s->total += on ? 1u : (uint32_t)-1;
    dmc_fenwick_add(&s->counts, i, (int)on);
}

/* Flags set among indices [0, i). */
static uint32_t active_prefix(const active_set *s, uint32_t i)
{
    return dmc_fenwick_prefix(&s->counts, i);
}

/* The index of the flag with `before` set flags before it (before < total). */
static uint32_t active_select(const active_set *s, uint32_t before)
{
    return dmc_fenwick_select(&s->counts, before);
}

static unsigned on_boundary(const boundary *b, uint32_t v)
{
    return b->out_head[v] != NONE || b->in_head[v] != NONE;
}

/* Apex candidates for a new triangle (a, b, x) entered across its edge
 * a -> b, whose parent (with third vertex c) has the gate b -> a: x closes
 * the triangle against the boundary either through an unmatched half-edge
 * a -> x ("right" list) or x -> b ("left" list). Newest first; c is left out
 * (that apex would double the parent). */
typedef struct candidates {
    uint32_t a, b;         /* the entry edge */
    uint32_t right[LIST_LIMIT], left[LIST_LIMIT];
    uint32_t n_right, n_left;
    unsigned deg_a, deg_b; /* capped degrees of the entry edge's ends */
    int parent_kind;       /* how the parent's apex was coded */
} candidates;

static unsigned capped(uint32_t d)
{
    return d < DEG_CONTEXTS - 1 ? d : DEG_CONTEXTS - 1;
}

static void find_candidates(const boundary *b, uint32_t a, uint32_t bb, uint32_t c, candidates *out)
{
    uint32_t d, steps;
    out->n_right = out->n_left = 0;
    out->a = a;
    out->b = bb;
    out->deg_a = capped(b->degree[a]);
    out->deg_b = capped(b->degree[bb]);
    for (d = b->out_head[a], steps = 0; d != NONE && steps < LIST_LIMIT; d = b->out_next[d], steps++) {
        uint32_t w = corner_to(b, d);
        if (w != c && w != bb)
            out->right[out->n_right++] = w;
    }
    for (d = b->in_head[bb], steps = 0; d != NONE && steps < LIST_LIMIT; d = b->in_next[d], steps++) {
        uint32_t w = corner_from(b, d);
        if (w != c && w != a)
            out->left[out->n_left++] = w;
    }
}

/* The vertex `steps` steps along the boundary from v, forward (through the
 * newest unmatched half-edge leaving each vertex) or backward (entering),
 * or NONE where the boundary ends. An apex that closes a notch of the
 * boundary a few triangles wide is found this way: Edgebreaker's split
 * (S) cases are mostly two steps back from b. */
static uint32_t boundary_walk(const boundary *b, uint32_t v, int forward, uint32_t steps)
{
    while (steps-- && v != NONE) {
        uint32_t c = forward ? b->out_head[v] : b->in_head[v];
        v = c == NONE ? NONE : forward ? corner_to(b, c) : corner_from(b, c);
    }
    return v;
}

/* Contexts of the apex decisions (FORMAT.md, "CONN"). */
static unsigned new_context(const candidates *c)
{
    return ((unsigned)c->parent_kind * DEG_CONTEXTS + c->deg_a) * DEG_CONTEXTS + c->deg_b;
}

/* e: the first right and left candidates are one vertex, the boundary
 * there a triangle that only it closes (Edgebreaker's E) */
static unsigned rl_context(const candidates *c)
{
    unsigned e = c->n_right && c->n_left && c->right[0] == c->left[0];
    return (e * DEG_CONTEXTS + c->deg_a) * DEG_CONTEXTS + c->deg_b;
}

static unsigned find_in(const uint32_t *list, uint32_t n, uint32_t v)
{
    uint32_t i;
    for (i = 0; i < n; i++)
        if (list[i] == v)
            return i;
    return NONE;
}

/* ---- trees -------------------------------------------------------------------- */

/* A tree: the triangles from one root to the next. It is self-contained when
 * all its vertices are its own (numbered from first_vertex on): a later tree
 * may then repeat it, as the many copies of a part in a model do (the 28-vertex
 * spheres of chickenCrossing). */
typedef struct tree_info {
    uint32_t first_triangle, triangles, first_vertex, vertices;
    uint32_t copy_of;             /* encoder's plan: the earlier tree it repeats, or NONE */
    unsigned char self_contained;
    unsigned char closed;         /* encoder: every corner matched at its end */
} tree_info;

/* Completes tree t's record once the next tree starts; tri holds the
 * triangles, in decoder numbers through map (NULL: they already are). */
static void finish_tree(tree_info *t, const uint32_t *tri, const uint32_t *map, const boundary *b,
                        uint32_t count, uint32_t next)
{
    size_t i;
    t->triangles = count - t->first_triangle;
    t->vertices = next - t->first_vertex;
    t->self_contained = t->closed = 1;
    for (i = 3 * (size_t)t->first_triangle; i < 3 * (size_t)count; i++) {
        uint32_t v = map ? map[tri[i]] : tri[i];
        if (v < t->first_vertex)
            t->self_contained = 0;
        if (!b->matched[i])
            t->closed = 0;
    }
}

/* Vertex v of a copy takes its original's parallelogram, moved by offset. */
static void copy_predictor(uint32_t *p, uint32_t v, uint32_t offset)
{
    int k;
    for (k = 0; k < 3; k++) {
        uint32_t q = p[3 * (size_t)(v - offset) + k];
        p[3 * (size_t)v + k] = q == DMC_NO_VERTEX ? q : q + offset;
    }
}

static void predictors_none(uint32_t *p, uint32_t v)
{
    p[3 * (size_t)v] = p[3 * (size_t)v + 1] = p[3 * (size_t)v + 2] = DMC_NO_VERTEX;
}

/* ---- encoder ------------------------------------------------------------------ */

typedef struct half_edge_key {
    uint64_t key; /* (from << 32) | to */
    uint32_t corner;
} half_edge_key;

static int compare_keys(const void *a, const void *b)
{
    const half_edge_key *x = a, *y = b;
    if (x->key != y->key)
        return x->key < y->key ? -1 : 1;
    return x->corner < y->corner ? -1 : x->corner > y->corner;
}

/* opposite[c] = corner of the neighbouring triangle's edge that runs back
 * along corner c's edge, or NONE where the edge is not crossable (a
 * boundary, a non-manifold or inconsistently oriented edge, a degenerate
 * triangle). */
static dmc_status build_opposites(const dmc_alloc *alloc, const uint32_t *tris, uint32_t T,
                                  uint32_t *opposite, dmc_error *err)
{
    size_t n = (size_t)T * 3, i, count = 0;
    half_edge_key *keys = dmc_alloc_array(alloc, n ? n : 1, sizeof *keys);
    if (!keys)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the connectivity coder");
    for (i = 0; i < n; i++)
        opposite[i] = NONE;
    for (i = 0; i < T; i++) {
        int k;
        if (is_degenerate(tris + 3 * i))
            continue;
        for (k = 0; k < 3; k++) {
            keys[count].key = ((uint64_t)tris[3 * i + k] << 32) | tris[3 * i + (k + 1) % 3];
            keys[count].corner = (uint32_t)(3 * i + k);
            count++;
        }
    }
    qsort(keys, count, sizeof *keys, compare_keys);
    for (i = 0; i < count; i++) {
        uint64_t k = keys[i].key, rev = (k << 32) | (k >> 32);
        size_t lo = 0, hi = count;
        int unique = (i == 0 || keys[i - 1].key != k) && (i + 1 == count || keys[i + 1].key != k);
        if (!unique)
            continue;
        while (lo < hi) {
            size_t mid = lo + (hi - lo) / 2;
            if (keys[mid].key < rev)
                lo = mid + 1;
            else
                hi = mid;
        }
        if (lo < count && keys[lo].key == rev && (lo + 1 == count || keys[lo + 1].key != rev))
            opposite[keys[i].corner] = keys[lo].corner;
    }
    dmc_free(alloc, keys);
    return DMC_OK;
}

/* The traversal works on the decoder's picture: triangles in creation
 * order with rotated corners, in original vertex numbers. */
typedef struct conn_encoder {
    dmc_rc_encoder rc;
    conn_models m;
    const uint32_t *input;   /* input triangles */
    uint32_t *tri;           /* created triangles (rotated), original numbers */
    uint32_t *source;        /* created triangle -> input triangle */
    uint32_t count;
    boundary b;
    active_set active;
    uint32_t *old_to_new, *new_to_old, next;
    uint32_t *predictors;    /* 3 per vertex, or NULL */
    uint32_t pred[3];        /* the parallelogram of the vertex being coded */
    dmc_buf *out;
    tree_info *trees;        /* T + 2 */
    uint32_t n_trees, n_contained;
} conn_encoder;

/* After triangle t joined the boundary: its vertices' boundary flags. */
static void encoder_update_active(conn_encoder *e, uint32_t t)
{
    int k;
    for (k = 0; k < 3; k++) {
        uint32_t v = e->tri[3 * (size_t)t + k];
        active_set_flag(&e->active, e->old_to_new[v], on_boundary(&e->b, v));
    }
}

static void encoder_close(conn_encoder *e, uint32_t c)
{
    uint32_t u = corner_from(&e->b, c), v = corner_to(&e->b, c);
    boundary_close(&e->b, c);
    active_set_flag(&e->active, e->old_to_new[u], on_boundary(&e->b, u));
    active_set_flag(&e->active, e->old_to_new[v], on_boundary(&e->b, v));
}

/* The encoder's choice for an other apex k steps along the boundary: the
 * walk, unless its rank among the boundary vertices is smaller. */
static int walk_is_shorter(const conn_encoder *e, uint32_t v, uint32_t k)
{
    uint32_t x = e->old_to_new[v];
    return !e->active.flag[x] || k - 2 <= e->active.total - 1 - active_prefix(&e->active, x);
}

static void code_vertex(conn_encoder *e, uint32_t v, int root, const candidates *cand, int *kind)
{
    conn_prob *p_new = root ? &e->m.is_new_root : &e->m.is_new[new_context(cand)];
    unsigned r, l;
    if (e->old_to_new[v] == NONE) {
        conn_encode_bit(&e->rc, p_new, 1);
        e->new_to_old[e->next] = v;
        if (e->predictors) {
            uint32_t *p = e->predictors + 3 * (size_t)e->next;
            int k;
            for (k = 0; k < 3; k++) /* pred[] is in original numbers; all seen already */
                p[k] = root ? DMC_NO_VERTEX : e->old_to_new[e->pred[k]];
        }
        e->old_to_new[v] = e->next++;
        *kind = APEX_NEW;
        return;
    }
    conn_encode_bit(&e->rc, p_new, 0);
    r = find_in(cand->right, cand->n_right, v);
    l = find_in(cand->left, cand->n_left, v);
    if (cand->n_right) {
        conn_encode_bit(&e->rc, &e->m.is_right[rl_context(cand)], r != NONE);
        if (r != NONE) {
            if (cand->n_right > 1)
                dmc_rc_encode_uint(&e->rc, &e->m.right_index, r);
            *kind = APEX_RIGHT;
            return;
        }
    }
    if (cand->n_left) {
        conn_encode_bit(&e->rc, &e->m.is_left[rl_context(cand)], l != NONE);
        if (l != NONE) {
            if (cand->n_left > 1)
                dmc_rc_encode_uint(&e->rc, &e->m.left_index, l);
            *kind = APEX_LEFT;
            return;
        }
    }
    if (!root) {
        /* back from b first, then forward from a; step 1 is a candidate */
        int fwd;
        for (fwd = 0; fwd < 2; fwd++) {
            uint32_t w = boundary_walk(&e->b, fwd ? cand->a : cand->b, fwd, 1), k;
            for (k = 2; k <= WALK_LIMIT && w != NONE; k++) {
                w = boundary_walk(&e->b, w, fwd, 1);
                if (w == v)
                    break;
            }
            if (w == v && k <= WALK_LIMIT && walk_is_shorter(e, v, k)) {
                conn_encode_bit(&e->rc, &e->m.near, 1);
                conn_encode_bit(&e->rc, &e->m.near_forward, (unsigned)fwd);
                dmc_rc_encode_uint(&e->rc, &e->m.near_steps[fwd], k - 2);
                *kind = APEX_OTHER;
                return;
            }
        }
        conn_encode_bit(&e->rc, &e->m.near, 0);
    }
    {
        uint32_t x = e->old_to_new[v];
        unsigned active = e->active.flag[x];
        conn_encode_bit(&e->rc, &e->m.on_boundary[root], active);
        if (active) /* rank among boundary vertices, from the newest */
            dmc_rc_encode_uint(&e->rc, &e->m.rank[root], e->active.total - 1 - active_prefix(&e->active, x));
        else
            dmc_rc_encode_uint(&e->rc, &e->m.back[root], e->next - 1 - x);
    }
    *kind = APEX_OTHER;
}

typedef struct gate {
    uint32_t triangle, corner;
    int kind;
} gate;

/* Creates the triangle across input corner `opp` (entered from its edge),
 * rotated so that corner 0 is the entry; codes its apex. */
static void create_child(conn_encoder *e, uint32_t opp, uint32_t parent_third, int parent_kind,
                         gate *g)
{
    uint32_t src = opp / 3, k = opp % 3, t = e->count++;
    uint32_t a = e->input[3 * src + k], bb = e->input[3 * src + (k + 1) % 3];
    uint32_t apex = e->input[3 * src + (k + 2) % 3];
    candidates cand;
    /* the child's entry edge runs a -> bb; the parent's gate ran bb -> a */
    find_candidates(&e->b, a, bb, parent_third, &cand);
    cand.parent_kind = parent_kind;
    e->pred[0] = a;
    e->pred[1] = bb;
    e->pred[2] = parent_third;
    code_vertex(e, apex, 0, &cand, &g->kind);
    e->tri[3 * t] = a;
    e->tri[3 * t + 1] = bb;
    e->tri[3 * t + 2] = apex;
    e->source[t] = src;
    boundary_add(&e->b, t);
    encoder_update_active(e, t);
    g->triangle = t;
    g->corner = 0;
}

/* A new tree: the root's three corners, then whether the traversal also
 * leaves across its third edge (corner 2: t2 -> t0); pushes the root's gate
 * (and that child's, under it). */
static void start_tree(conn_encoder *e, const uint32_t *tris, const uint32_t *opposite,
                       unsigned char *visited, uint32_t root, gate *stack, size_t *depth)
{
    candidates none;
    uint32_t t = e->count++, k, third_opp;
    int kind;
    visited[root] = 1;
    none.n_right = none.n_left = 0;
    none.deg_a = none.deg_b = 0;
    for (k = 0; k < 3; k++) {
        code_vertex(e, tris[3 * root + k], 1, &none, &kind);
        e->tri[3 * t + k] = tris[3 * root + k];
    }
    e->source[t] = root;
    boundary_add(&e->b, t);
    encoder_update_active(e, t);
    third_opp = opposite[3 * root + 2];
    if (!e->b.matched[3 * t + 2]) {
        unsigned has = third_opp != NONE && !visited[third_opp / 3];
        conn_encode_bit(&e->rc, &e->m.root_third[0], has);
        if (has) {
            visited[third_opp / 3] = 1;
            create_child(e, third_opp, e->tri[3 * t + 1], APEX_OTHER, &stack[(*depth)++]);
        } else {
            encoder_close(e, 3 * t + 2);
        }
    }
    stack[*depth].triangle = t;
    stack[*depth].corner = 2;
    stack[*depth].kind = APEX_NEW;
    (*depth)++;
}

/* Closes the current tree's record (if any) and opens the next one's. */
static void begin_tree(conn_encoder *e)
{
    tree_info *t;
    if (e->n_trees) {
        t = &e->trees[e->n_trees - 1];
        finish_tree(t, e->tri, e->old_to_new, &e->b, e->count, e->next);
        e->n_contained += t->self_contained;
    }
    t = &e->trees[e->n_trees++];
    t->first_triangle = e->count;
    t->first_vertex = e->next;
    t->copy_of = NONE;
    t->self_contained = t->closed = 0;
}

typedef struct tree_key {
    uint64_t hash;
    uint32_t triangles, vertices, index;
} tree_key;

static int compare_tree_keys(const void *a, const void *b)
{
    const tree_key *x = a, *y = b;
    if (x->hash != y->hash)
        return x->hash < y->hash ? -1 : 1;
    if (x->triangles != y->triangles)
        return x->triangles < y->triangles ? -1 : 1;
    if (x->vertices != y->vertices)
        return x->vertices < y->vertices ? -1 : 1;
    return x->index < y->index ? -1 : x->index > y->index;
}

/* Tree k's corner i, relative to its first vertex. */
static uint32_t tree_corner(const conn_encoder *e, uint32_t k, size_t i)
{
    return e->old_to_new[e->tri[3 * (size_t)e->trees[k].first_triangle + i]] - e->trees[k].first_vertex;
}

/* After pass 1: each self-contained, closed tree of REPEAT_MIN triangles or
 * more that has the same triangles (relative to its first vertex) as an
 * earlier one gets copy_of = the latest such; *planned says how many do.
 * Trees are found by sorting hashes, in n log n. */
static dmc_status plan_repeats(conn_encoder *e, const dmc_alloc *alloc, uint32_t *planned, dmc_error *err)
{
    tree_key *keys = dmc_alloc_array(alloc, (size_t)e->n_trees + 1, sizeof *keys);
    uint32_t k, n = 0;
    *planned = 0;
    if (!keys)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the connectivity coder");
    for (k = 0; k < e->n_trees; k++) {
        const tree_info *t = &e->trees[k];
        uint64_t h = 1469598103934665603u;
        size_t i;
        if (!t->self_contained || !t->closed || t->triangles < REPEAT_MIN)
            continue;
        for (i = 0; i < 3 * (size_t)t->triangles; i++)
            h = (h ^ tree_corner(e, k, i)) * 1099511628211u;
        keys[n].hash = h;
        keys[n].triangles = t->triangles;
        keys[n].vertices = t->vertices;
        keys[n++].index = k;
    }
    qsort(keys, n, sizeof *keys, compare_tree_keys);
    for (k = 1; k < n; k++) {
        const tree_key *x = &keys[k - 1], *y = &keys[k];
        size_t i;
        int same = x->hash == y->hash && x->triangles == y->triangles && x->vertices == y->vertices;
        for (i = 0; same && i < 3 * (size_t)x->triangles; i++)
            same = tree_corner(e, x->index, i) == tree_corner(e, y->index, i);
        if (same) {
            e->trees[y->index].copy_of = x->index;
            (*planned)++;
        }
    }
    dmc_free(alloc, keys);
    return DMC_OK;
}

/* Pass 2's replay of a tree that repeats an earlier one (pass 1 found it):
 * the same triangles as pass 1 made, without a bit of traversal. */
static int try_repeat(conn_encoder *e, const conn_encoder *plan, unsigned char *visited)
{
    uint32_t k = e->n_trees - 1, j, i, nt, t0, offset;
    size_t c3;
    int ok;
    if (e->n_contained == 0)
        return 0;
    j = plan ? plan->trees[k].copy_of : NONE;
    ok = j != NONE && e->trees[j].self_contained && e->count == plan->trees[k].first_triangle &&
         e->next == plan->trees[k].first_vertex;
    /* the copy must give what the decoder makes of tree j */
    for (c3 = 0; ok && c3 < 3 * (size_t)e->trees[j].triangles; c3++)
        ok = plan->old_to_new[plan->tri[3 * (size_t)e->count + c3]] - e->next == tree_corner(e, j, c3);
    conn_encode_bit(&e->rc, &e->m.repeat, (unsigned)ok);
    if (!ok)
        return 0;
    dmc_rc_encode_uint(&e->rc, &e->m.repeat_back, k - 1 - j);
    nt = e->trees[j].triangles;
    t0 = e->count;
    offset = e->next - e->trees[j].first_vertex;
    for (i = 0; i < nt; i++) {
        uint32_t t = e->count++, c;
        e->source[t] = plan->source[t];
        visited[e->source[t]] = 1;
        for (c = 0; c < 3; c++) {
            uint32_t v = plan->tri[3 * (size_t)t + c];
            e->tri[3 * (size_t)t + c] = v;
            if (e->old_to_new[v] == NONE) {
                if (e->predictors)
                    copy_predictor(e->predictors, e->next, offset);
                e->new_to_old[e->next] = v;
                e->old_to_new[v] = e->next++;
            }
        }
        boundary_add(&e->b, t);
        encoder_update_active(e, t);
    }
    for (c3 = 3 * (size_t)t0; c3 < 3 * (size_t)e->count; c3++)
        encoder_close(e, (uint32_t)c3);
    return 1;
}

/* One encoding of the whole mesh into out; with a plan (pass 1's encoder,
 * its trees' copy_of filled in), trees that repeat earlier ones are
 * copied. */
static dmc_status encode_pass(conn_encoder *e, const uint32_t *tris, uint32_t T, uint32_t V,
                              const uint32_t *opposite, unsigned char *visited, gate *stack, gate *deferred,
                              const conn_encoder *plan)
{
    size_t n_deferred = 0;
    uint32_t root = 0, v;

    memset(visited, 0, (size_t)T + 1);
    for (v = 0; v < V; v++)
        e->old_to_new[v] = NONE;
    init_models(&e->m);
    dmc_rc_encoder_init(&e->rc, e->out);

    for (;;) {
        size_t depth = 0;
        /* Before a new tree, the left edges the spiral passed by (newest
         * first): one bit each says whether one still leads to an
         * unvisited triangle; the first that does resumes the traversal. */
        while (n_deferred && depth == 0 && e->count < T) {
            gate g = deferred[--n_deferred];
            uint32_t left = 3 * g.triangle + (g.corner + 2) % 3, right = 3 * g.triangle + (g.corner + 1) % 3;
            uint32_t src = e->source[g.triangle], in_left = NONE, l_opp, j;
            unsigned has;
            if (e->b.matched[left])
                continue;
            for (j = 0; j < 3; j++)
                if (tris[3 * src + j] == e->tri[left])
                    in_left = 3 * src + j;
            l_opp = opposite[in_left];
            has = l_opp != NONE && !visited[l_opp / 3];
            conn_encode_bit(&e->rc, &e->m.resume, has);
            if (has) {
                visited[l_opp / 3] = 1;
                create_child(e, l_opp, e->tri[right], g.kind, &stack[depth++]);
            } else {
                encoder_close(e, left);
            }
        }
        if (depth == 0) {
            while (root < T && visited[root])
                root++;
            if (root == T)
                break;
            begin_tree(e);
            if (try_repeat(e, plan, visited))
                continue;
            start_tree(e, tris, opposite, visited, root, stack, &depth);
        }
        while (depth) {
            gate g = stack[--depth];
            uint32_t base = 3 * g.triangle;
            uint32_t right = base + (g.corner + 1) % 3, left = base + (g.corner + 2) % 3;
            /* the input corners of the same edges */
            uint32_t src = e->source[g.triangle];
            uint32_t in_right = NONE, in_left = NONE, r_opp, l_opp, j;
            unsigned has_r = 0, has_l = 0, known_r = e->b.matched[right], known_l = e->b.matched[left];
            unsigned deferred_l;
            gate child_l, child_r;
            for (j = 0; j < 3; j++) {
                if (tris[3 * src + j] == e->tri[right])
                    in_right = 3 * src + j;
                if (tris[3 * src + j] == e->tri[left])
                    in_left = 3 * src + j;
            }
            r_opp = opposite[in_right];
            l_opp = opposite[in_left];
            if (!known_r) {
                has_r = r_opp != NONE && !visited[r_opp / 3];
                conn_encode_bit(&e->rc, &e->m.child[g.kind][0][0][hole_context(&e->b, right)], has_r);
            }
            if (!known_l) {
                has_l = l_opp != NONE && !visited[l_opp / 3] && (!has_r || (l_opp / 3 != r_opp / 3 && g.kind != APEX_NEW));
                conn_encode_bit(&e->rc, &e->m.child[g.kind][1][!has_r][hole_context(&e->b, left)], has_l);
            }
            deferred_l = !known_l && !has_l && has_r && g.kind == APEX_NEW;
            if (deferred_l)
                deferred[n_deferred++] = g; /* the spiral's rule may have passed a triangle by */
            if (has_l)
                visited[l_opp / 3] = 1;
            if (has_r)
                visited[r_opp / 3] = 1;
            /* apexes in the order left, right; the right child is visited first */
            if (has_l)
                create_child(e, l_opp, e->tri[right], g.kind, &child_l);
            if (has_r)
                create_child(e, r_opp, e->tri[base + g.corner], g.kind, &child_r);
            if (has_l)
                stack[depth++] = child_l;
            if (has_r)
                stack[depth++] = child_r;
            /* an edge the traversal does not cross now it never crosses
             * (but a deferred one), unless a child just matched it */
            if (!known_r && !has_r)
                encoder_close(e, right);
            if (!known_l && !has_l && !deferred_l)
                encoder_close(e, left);
        }
    }
    begin_tree(e); /* closes the last tree's record */
    e->n_trees--;
    dmc_rc_encoder_finish(&e->rc);
    /* vertices no triangle uses keep their relative order at the end */
    for (v = 0; v < V; v++)
        if (e->old_to_new[v] == NONE) {
            if (e->predictors)
                predictors_none(e->predictors, e->next);
            e->new_to_old[e->next] = v;
            e->old_to_new[v] = e->next++;
        }
    return e->out->failed ? DMC_ERROR_OUT_OF_MEMORY : DMC_OK;
}

static dmc_status encoder_alloc(conn_encoder *e, const dmc_alloc *alloc, const uint32_t *tris, uint32_t V,
                                uint32_t T, dmc_buf *out, uint32_t *new_to_old, uint32_t *predictors,
                                dmc_error *err)
{
    dmc_status st;
    memset(e, 0, sizeof *e);
    e->input = tris;
    e->out = out;
    e->tri = dmc_alloc_array(alloc, (size_t)T * 3 + 1, sizeof *e->tri);
    e->source = dmc_alloc_array(alloc, (size_t)T + 1, sizeof *e->source);
    e->old_to_new = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *e->old_to_new);
    e->trees = dmc_alloc_array(alloc, (size_t)T + 2, sizeof *e->trees);
    e->new_to_old = new_to_old;
    e->predictors = predictors;
    if (!e->tri || !e->source || !e->old_to_new || !e->trees)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the connectivity coder");
    st = boundary_init(&e->b, alloc, e->tri, V, T, err);
    if (st == DMC_OK)
        st = active_init(&e->active, alloc, V, err);
    return st;
}

static void encoder_free(conn_encoder *e, const dmc_alloc *alloc)
{
    boundary_free(&e->b, alloc);
    active_free(&e->active, alloc);
    dmc_free(alloc, e->tri);
    dmc_free(alloc, e->source);
    dmc_free(alloc, e->old_to_new);
    dmc_free(alloc, e->trees);
}

dmc_status dmc_connectivity_encode(const dmc_alloc *alloc, uint32_t V, const uint32_t *tris,
                                   uint32_t T, dmc_buf *out, uint32_t *new_to_old, uint32_t *predictors,
                                   dmc_error *err)
{
    conn_encoder first, second;
    uint32_t *opposite = dmc_alloc_array(alloc, (size_t)T * 3 + 1, sizeof *opposite);
    unsigned char *visited = dmc_alloc_array(alloc, (size_t)T + 1, 1);
    gate *stack = dmc_alloc_array(alloc, (size_t)T + 1, sizeof *stack);
    gate *deferred = dmc_alloc_array(alloc, (size_t)T + 1, sizeof *deferred);
    size_t start = out->size;
    uint32_t planned = 0;
    dmc_status st;

    memset(&second, 0, sizeof second);
    st = encoder_alloc(&first, alloc, tris, V, T, out, new_to_old, predictors, err);
    if (st == DMC_OK && (!opposite || !visited || !stack || !deferred))
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the connectivity coder");
    if (st == DMC_OK)
        st = build_opposites(alloc, tris, T, opposite, err);
    if (st != DMC_OK)
        goto done;
    /* pass 1 codes every tree; if some repeat earlier ones, pass 2 codes
     * the mesh again, copying those */
    st = encode_pass(&first, tris, T, V, opposite, visited, stack, deferred, NULL);
    if (st == DMC_OK)
        st = plan_repeats(&first, alloc, &planned, err);
    if (st == DMC_OK && planned > 0) {
        st = encoder_alloc(&second, alloc, tris, V, T, out, new_to_old, predictors, err);
        if (st == DMC_OK) {
            out->size = start;
            st = encode_pass(&second, tris, T, V, opposite, visited, stack, deferred, &first);
        }
    }
    /* a copy costs a few bits however many triangles it makes: the stream
     * is padded until its length pays for them (FORMAT.md, "Limits") */
    while (st == DMC_OK && !out->failed && out->size - start + 16 < ((uint64_t)T + 2047) / 2048)
        dmc_buf_byte(out, 0);
    if (st == DMC_ERROR_OUT_OF_MEMORY || out->failed)
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the connectivity coder");
done:
    encoder_free(&first, alloc);
    encoder_free(&second, alloc);
    dmc_free(alloc, opposite);
    dmc_free(alloc, visited);
    dmc_free(alloc, stack);
    dmc_free(alloc, deferred);
    return st;
}

/* ---- decoder ------------------------------------------------------------------ */

typedef struct conn_decoder {
    dmc_rc_decoder rc;
    conn_models m;
    active_set active;
    uint32_t vertex_count, next;
    int bad;
    uint32_t *predictors; /* 3 per vertex, or NULL */
} conn_decoder;

static void decoder_update_active(conn_decoder *d, const boundary *b, const uint32_t *tris, uint32_t t)
{
    int k;
    for (k = 0; k < 3; k++) {
        uint32_t v = tris[3 * (size_t)t + k];
        active_set_flag(&d->active, v, on_boundary(b, v));
    }
}

static void decoder_close(conn_decoder *d, boundary *b, uint32_t c)
{
    uint32_t u = corner_from(b, c), v = corner_to(b, c);
    boundary_close(b, c);
    active_set_flag(&d->active, u, on_boundary(b, u));
    active_set_flag(&d->active, v, on_boundary(b, v));
}

static uint32_t decode_vertex(conn_decoder *d, const boundary *b, int root, const candidates *cand, int *kind)
{
    conn_prob *p_new = root ? &d->m.is_new_root : &d->m.is_new[new_context(cand)];
    uint32_t back;
    if (conn_decode_bit(&d->rc, p_new)) {
        *kind = APEX_NEW;
        if (d->next >= d->vertex_count) {
            d->bad = 1;
            return 0;
        }
        return d->next++;
    }
    if (cand->n_right && conn_decode_bit(&d->rc, &d->m.is_right[rl_context(cand)])) {
        uint32_t i = cand->n_right > 1 ? dmc_rc_decode_uint(&d->rc, &d->m.right_index) : 0;
        *kind = APEX_RIGHT;
        if (i >= cand->n_right) {
            d->bad = 1;
            return 0;
        }
        return cand->right[i];
    }
    if (cand->n_left && conn_decode_bit(&d->rc, &d->m.is_left[rl_context(cand)])) {
        uint32_t i = cand->n_left > 1 ? dmc_rc_decode_uint(&d->rc, &d->m.left_index) : 0;
        *kind = APEX_LEFT;
        if (i >= cand->n_left) {
            d->bad = 1;
            return 0;
        }
        return cand->left[i];
    }
    *kind = APEX_OTHER;
    if (!root && conn_decode_bit(&d->rc, &d->m.near)) {
        unsigned fwd = conn_decode_bit(&d->rc, &d->m.near_forward);
        uint32_t k = dmc_rc_decode_uint(&d->rc, &d->m.near_steps[fwd]);
        uint32_t w = k <= WALK_LIMIT - 2 ? boundary_walk(b, fwd ? cand->a : cand->b, (int)fwd, k + 2) : NONE;
        if (w == NONE) {
            d->bad = 1;
            return 0;
        }
        return w;
    }
    if (conn_decode_bit(&d->rc, &d->m.on_boundary[root])) {
        uint32_t r = dmc_rc_decode_uint(&d->rc, &d->m.rank[root]);
        if (r >= d->active.total) {
            d->bad = 1;
            return 0;
        }
        return active_select(&d->active, d->active.total - 1 - r);
    }
    back = dmc_rc_decode_uint(&d->rc, &d->m.back[root]);
    if (d->next == 0 || back > d->next - 1) {
        d->bad = 1;
        return 0;
    }
    return d->next - 1 - back;
}

/* A tree that repeats an earlier, self-contained one: its triangles again,
 * with vertices numbered from next on. */
static void decode_repeat(conn_decoder *d, boundary *b, uint32_t *tris, uint32_t *count,
                          const tree_info *trees, uint32_t n_trees, uint32_t T)
{
    uint32_t back = dmc_rc_decode_uint(&d->rc, &d->m.repeat_back), offset, i, t0 = *count;
    size_t c;
    const tree_info *src;
    if (back >= n_trees - 1) {
        d->bad = 1;
        return;
    }
    src = &trees[n_trees - 2 - back];
    if (!src->self_contained || src->triangles > T - *count || src->vertices > d->vertex_count - d->next) {
        d->bad = 1;
        return;
    }
    offset = d->next - src->first_vertex;
    for (c = 0; c < 3 * (size_t)src->triangles; c++)
        tris[3 * (size_t)t0 + c] = tris[3 * (size_t)src->first_triangle + c] + offset;
    if (d->predictors)
        for (i = 0; i < src->vertices; i++)
            copy_predictor(d->predictors, d->next + i, offset);
    d->next += src->vertices;
    for (i = 0; i < src->triangles; i++) {
        boundary_add(b, t0 + i);
        decoder_update_active(d, b, tris, t0 + i);
    }
    *count += src->triangles;
    for (c = 3 * (size_t)t0; c < 3 * (size_t)*count; c++)
        decoder_close(d, b, (uint32_t)c);
}

/* Appends the triangle (a, bb, apex) entered across a -> bb. */
static void decode_child(conn_decoder *d, boundary *b, uint32_t *tris, uint32_t *count, uint32_t a,
                         uint32_t bb, uint32_t parent_third, int parent_kind, gate *g)
{
    candidates cand;
    uint32_t t = (*count)++;
    find_candidates(b, a, bb, parent_third, &cand);
    cand.parent_kind = parent_kind;
    tris[3 * (size_t)t] = a;
    tris[3 * (size_t)t + 1] = bb;
    tris[3 * (size_t)t + 2] = decode_vertex(d, b, 0, &cand, &g->kind);
    if (d->predictors && g->kind == APEX_NEW && !d->bad) {
        uint32_t *p = d->predictors + 3 * (size_t)tris[3 * (size_t)t + 2];
        p[0] = a;
        p[1] = bb;
        p[2] = parent_third;
    }
    boundary_add(b, t);
    decoder_update_active(d, b, tris, t);
    g->triangle = t;
    g->corner = 0;
}

dmc_status dmc_connectivity_decode(const dmc_alloc *alloc, const uint8_t *data, size_t size,
                                   uint32_t V, uint32_t T, uint32_t *tris, uint32_t *predictors,
                                   dmc_error *err)
{
    conn_decoder d;
    boundary b;
    gate *stack = dmc_alloc_array(alloc, (size_t)T + 1, sizeof *stack);
    gate *deferred = dmc_alloc_array(alloc, (size_t)T + 1, sizeof *deferred);
    tree_info *trees = dmc_alloc_array(alloc, (size_t)T + 2, sizeof *trees);
    uint32_t count = 0, used_max, n_trees = 0, n_contained = 0;
    size_t depth = 0, n_deferred = 0;
    dmc_status st;

    memset(&b, 0, sizeof b);
    if (!stack || !deferred || !trees) {
        dmc_free(alloc, stack);
        dmc_free(alloc, deferred);
        dmc_free(alloc, trees);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %u triangles", T);
    }
    memset(&d, 0, sizeof d);
    /* vertices are numbered as they appear, so triangles reach at most
     * 3T of them: per-vertex tables need no more, whatever V claims */
    used_max = (uint64_t)V < 3 * (uint64_t)T ? V : 3 * T;
    st = boundary_init(&b, alloc, tris, used_max, T, err);
    if (st == DMC_OK)
        st = active_init(&d.active, alloc, used_max, err);
    if (st != DMC_OK) {
        boundary_free(&b, alloc);
        active_free(&d.active, alloc);
        dmc_free(alloc, stack);
        dmc_free(alloc, deferred);
        dmc_free(alloc, trees);
        return st;
    }
    d.vertex_count = used_max; /* a new vertex beyond 3T is an error anyway */
    d.predictors = predictors;
    if (predictors) {
        size_t i;
        for (i = 0; i < 3 * (size_t)V; i++)
            predictors[i] = DMC_NO_VERTEX;
    }
    d.next = 0;
    d.bad = 0;
    init_models(&d.m);
    dmc_rc_decoder_init(&d.rc, data, size);

    /* Every pass creates a triangle or pops a gate, and a gate is pushed
     * only with a new triangle, so this ends after at most 2T passes. */
    while ((count < T || depth) && !d.bad && !d.rc.error) {
        while (depth == 0 && n_deferred && !d.bad && !d.rc.error) {
            gate g = deferred[--n_deferred];
            uint32_t base = 3 * g.triangle;
            uint32_t right = base + (g.corner + 1) % 3, left = base + (g.corner + 2) % 3;
            if (b.matched[left])
                continue;
            if (!conn_decode_bit(&d.rc, &d.m.resume)) {
                decoder_close(&d, &b, left);
                continue;
            }
            if (count == T) {
                d.bad = 1;
                break;
            }
            decode_child(&d, &b, tris, &count, tris[base + g.corner], tris[left], tris[right], g.kind,
                         &stack[depth++]);
        }
        if (d.bad || d.rc.error)
            break;
        if (depth == 0) {
            candidates none;
            uint32_t t, k;
            int kind;
            if (n_trees) {
                finish_tree(&trees[n_trees - 1], tris, NULL, &b, count, d.next);
                n_contained += trees[n_trees - 1].self_contained;
            }
            trees[n_trees].first_triangle = count;
            trees[n_trees].first_vertex = d.next;
            n_trees++;
            if (n_contained && conn_decode_bit(&d.rc, &d.m.repeat)) {
                decode_repeat(&d, &b, tris, &count, trees, n_trees, T);
                continue;
            }
            t = count++;
            none.n_right = none.n_left = 0;
            none.deg_a = none.deg_b = 0;
            for (k = 0; k < 3; k++)
                tris[3 * (size_t)t + k] = decode_vertex(&d, &b, 1, &none, &kind);
            boundary_add(&b, t);
            decoder_update_active(&d, &b, tris, t);
            if (!b.matched[3 * t + 2]) {
                if (conn_decode_bit(&d.rc, &d.m.root_third[0])) {
                    if (count == T) {
                        d.bad = 1;
                        break;
                    }
                    decode_child(&d, &b, tris, &count, tris[3 * (size_t)t], tris[3 * (size_t)t + 2],
                                 tris[3 * (size_t)t + 1], APEX_OTHER, &stack[depth++]);
                } else {
                    decoder_close(&d, &b, 3 * t + 2);
                }
            }
            stack[depth].triangle = t;
            stack[depth].corner = 2;
            stack[depth].kind = APEX_NEW;
            depth++;
        } else {
            gate g = stack[--depth], child_l, child_r;
            uint32_t base = 3 * g.triangle;
            uint32_t right = base + (g.corner + 1) % 3, left = base + (g.corner + 2) % 3;
            uint32_t pg = tris[base + g.corner], pr = tris[right], pl = tris[left];
            unsigned has_r = 0, has_l = 0, known_r = b.matched[right], known_l = b.matched[left];
            unsigned deferred_l = 0;
            if (!known_r)
                has_r = conn_decode_bit(&d.rc, &d.m.child[g.kind][0][0][hole_context(&b, right)]);
            if (!known_l) {
                has_l = conn_decode_bit(&d.rc, &d.m.child[g.kind][1][!has_r][hole_context(&b, left)]);
                deferred_l = !has_l && has_r && g.kind == APEX_NEW;
                if (deferred_l)
                    deferred[n_deferred++] = g;
            }
            if ((uint64_t)count + has_r + has_l > T) {
                d.bad = 1;
                break;
            }
            /* right edge pr -> pl, entered as pl -> pr; left edge pl -> pg,
             * entered as pg -> pl */
            if (has_l)
                decode_child(&d, &b, tris, &count, pg, pl, pr, g.kind, &child_l);
            if (has_r)
                decode_child(&d, &b, tris, &count, pl, pr, pg, g.kind, &child_r);
            if (has_l)
                stack[depth++] = child_l;
            if (has_r)
                stack[depth++] = child_r;
            if (!known_r && !has_r)
                decoder_close(&d, &b, right);
            if (!known_l && !has_l && !deferred_l)
                decoder_close(&d, &b, left);
        }
    }
    boundary_free(&b, alloc);
    active_free(&d.active, alloc);
    dmc_free(alloc, stack);
    dmc_free(alloc, deferred);
    dmc_free(alloc, trees);
    if (d.bad || d.rc.error)
        return dmc_fail(err, DMC_ERROR_FORMAT,
                        "connectivity chunk is corrupt (after %u of %u triangles)", count, T);
    return DMC_OK;
}
