/*
 * connectivity_model.h - what the connectivity coder's two directions share
 * (c/dec/connectivity.c decodes, c/enc/connectivity_enc.c encodes): the
 * contexts, the boundary of the decoded region, the candidate apexes and
 * the trees. Private to those two files; see connectivity.c for the method.
 */
#ifndef DMC_CONNECTIVITY_MODEL_H
#define DMC_CONNECTIVITY_MODEL_H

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

static inline unsigned conn_prob_12(const conn_prob *c)
{
    unsigned q = c->p >> 4;
    return q < 32 ? 32 : q > 4064 ? 4064 : q;
}

static inline void conn_prob_update(conn_prob *c, unsigned bit)
{
    unsigned d = c->seen + 2u;
    if (bit)
        c->p = (uint16_t)(c->p - c->p / d);
    else
        c->p = (uint16_t)(c->p + (65535u - c->p) / d);
    if (c->seen < RATE_LIMIT - 2)
        c->seen++;
}

static inline void conn_encode_bit(dmc_rc_encoder *rc, conn_prob *c, unsigned bit)
{
    dmc_prob q = (dmc_prob)conn_prob_12(c);
    dmc_rc_encode_bit(rc, &q, bit);
    conn_prob_update(c, bit);
}

static inline unsigned conn_decode_bit(dmc_rc_decoder *rc, conn_prob *c)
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

static inline void init_prob_array(conn_prob *p, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        p[i].p = 32768;
        p[i].seen = 0;
    }
}

static inline void init_models(conn_models *m)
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
 * they leave and by the vertex they enter, newest first. The tables have
 * room for vertex_cap vertices (+ 1) and corner_cap corners: the encoder
 * sizes them once for the whole mesh, the decoder grows them with the
 * triangles it has decoded (boundary_reserve), never from a claimed count. */
typedef struct boundary {
    const uint32_t *tri;      /* corners' vertices (either numbering) */
    uint32_t *out_head, *in_head;   /* per vertex */
    uint32_t *out_next, *out_prev, *in_next, *in_prev; /* per corner */
    unsigned char *matched;   /* per corner */
    uint32_t *degree;         /* per vertex: decoded triangles touching it */
    unsigned char *hole;      /* per vertex: it has a closed edge */
    size_t vertex_cap, corner_cap; /* entries of the per-vertex tables less one, of the per-corner ones */
    size_t listed_end;        /* corners from here on have never been in a list */
} boundary;

static inline uint32_t next_corner(uint32_t c) { return c - c % 3 + (c % 3 + 1) % 3; }
static inline uint32_t corner_from(const boundary *b, uint32_t c) { return b->tri[c]; }
static inline uint32_t corner_to(const boundary *b, uint32_t c) { return b->tri[next_corner(c)]; }

static inline int is_degenerate(const uint32_t *t)
{
    return t[0] == t[1] || t[1] == t[2] || t[2] == t[0];
}

/* The block p of old_n entries of `size` bytes moved into a new one of
 * new_n >= old_n entries, the new entries set to the byte fill (or left
 * unset, fill < 0), p freed; NULL (p untouched) when out of memory. The
 * allocator has no realloc: the copy is what doubling amortises. */
static inline void *conn_grow_block(const dmc_alloc *alloc, void *p, size_t old_n, size_t new_n, size_t size,
                                    int fill)
{
    unsigned char *q = dmc_alloc_array(alloc, new_n, size);
    if (!q)
        return NULL;
    if (old_n)
        memcpy(q, p, old_n * size); /* old_n * size < new_n * size, checked above */
    if (fill >= 0)
        memset(q + old_n * size, fill, (new_n - old_n) * size);
    dmc_free(alloc, p);
    return q;
}

/* A corner link table of n entries with the links of the corners below l
 * that are still in a list (not matched) moved from p, which is freed; NULL
 * (p untouched) when out of memory. The other entries are never read (a
 * corner leaves the lists for good when it is matched), so they are not
 * copied: growing touches only the memory of the boundary's live corners,
 * not of every corner decoded. */
static inline uint32_t *conn_grow_links(const dmc_alloc *alloc, uint32_t *p, const unsigned char *matched, size_t l,
                                        size_t n)
{
    uint32_t *q = dmc_alloc_array(alloc, n, sizeof *q);
    size_t c, k;
    if (!q)
        return NULL;
    /* by runs of 1024 corners (a 4 KB page of links): a run with a corner
     * in the lists is copied whole, one without is skipped */
    for (c = 0; c < l; c += k) {
        k = l - c < 1024 ? l - c : 1024;
        if (memchr(matched + c, 0, k))
            memcpy(q + c, p + c, k * sizeof *q);
    }
    dmc_free(alloc, p);
    return q;
}

/* Room for vertices 0 .. vertex_cap - 1 (and one more entry) and corners
 * 0 .. corner_cap - 1, keeping what the tables hold; new vertices start off
 * the boundary, new corners unmatched. Never shrinks. On failure the tables
 * stay valid for boundary_free but the decoder must stop. */
static inline dmc_status boundary_reserve(boundary *b, const dmc_alloc *alloc, size_t vertex_cap, size_t corner_cap,
                                          dmc_error *err)
{
    if (!b->out_head || vertex_cap > b->vertex_cap) {
        size_t o = b->out_head ? b->vertex_cap + 1 : 0, n = vertex_cap + 1;
        void *q;
        if (!(q = conn_grow_block(alloc, b->out_head, o, n, sizeof(uint32_t), 0xFF)))
            goto oom;
        b->out_head = q;
        if (!(q = conn_grow_block(alloc, b->in_head, o, n, sizeof(uint32_t), 0xFF)))
            goto oom;
        b->in_head = q;
        if (!(q = conn_grow_block(alloc, b->degree, o, n, sizeof(uint32_t), 0)))
            goto oom;
        b->degree = q;
        if (!(q = conn_grow_block(alloc, b->hole, o, n, 1, 0)))
            goto oom;
        b->hole = q;
        b->vertex_cap = vertex_cap;
    }
    if (corner_cap > b->corner_cap) {
        /* only the links of corners in the lists are kept: those below
         * listed_end (corners from there on were never listed: degenerate
         * triangles never are) not yet matched */
        size_t o = b->corner_cap, n = corner_cap, l = b->listed_end < o ? b->listed_end : o;
        uint32_t *q32;
        void *q;
        if (!(q32 = conn_grow_links(alloc, b->out_next, b->matched, l, n)))
            goto oom;
        b->out_next = q32;
        if (!(q32 = conn_grow_links(alloc, b->out_prev, b->matched, l, n)))
            goto oom;
        b->out_prev = q32;
        if (!(q32 = conn_grow_links(alloc, b->in_next, b->matched, l, n)))
            goto oom;
        b->in_next = q32;
        if (!(q32 = conn_grow_links(alloc, b->in_prev, b->matched, l, n)))
            goto oom;
        b->in_prev = q32;
        if (!(q = conn_grow_block(alloc, b->matched, o, n, 1, 0)))
            goto oom;
        b->matched = q;
        b->corner_cap = corner_cap;
    }
    return DMC_OK;
oom:
    return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the connectivity coder");
}

/* Empty tables for V vertices and T triangles (the encoder's, sized once). */
static inline dmc_status boundary_init(boundary *b, const dmc_alloc *alloc, const uint32_t *tri,
                                uint32_t V, uint32_t T, dmc_error *err)
{
    memset(b, 0, sizeof *b);
    b->tri = tri;
    return boundary_reserve(b, alloc, V, (size_t)T * 3 + 1, err);
}

static inline void boundary_free(boundary *b, const dmc_alloc *alloc)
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
    memset(b, 0, sizeof *b);
}

static inline void list_insert(uint32_t *head, uint32_t *next, uint32_t *prev, uint32_t key, uint32_t c)
{
    next[c] = head[key];
    prev[c] = NONE;
    if (head[key] != NONE)
        prev[head[key]] = c;
    head[key] = c;
}

static inline void list_remove(uint32_t *head, uint32_t *next, uint32_t *prev, uint32_t key, uint32_t c)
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
static inline void boundary_add(boundary *b, uint32_t t)
{
    int k;
    if (is_degenerate(b->tri + 3 * (size_t)t)) {
        /* never crossed, so never part of the boundary either: its edges
         * count as matched, and no traversal bit is spent on them */
        b->matched[3 * t] = b->matched[3 * t + 1] = b->matched[3 * t + 2] = 1;
        return;
    }
    if (3 * (size_t)t + 3 > b->listed_end)
        b->listed_end = 3 * (size_t)t + 3;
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
static inline void boundary_close(boundary *b, uint32_t c)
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

static inline unsigned hole_context(const boundary *b, uint32_t c)
{
    return (unsigned)(b->hole[corner_from(b, c)] == 1) + (b->hole[corner_to(b, c)] == 1);
}

/* The boundary vertices (those with an unmatched half-edge), by decoder
 * number, in a Fenwick tree: an apex that is neither new nor a candidate is
 * nearly always one of them, and its rank among them is much smaller than
 * its distance among all vertices. Room for counts.n vertices; the decoder
 * grows it (active_reserve) with the vertices decoded. A select depends on
 * the flags alone, not on counts.n, so growing never changes a rank. */
typedef struct active_set {
    dmc_fenwick counts;
    unsigned char *flag;
    uint32_t total;
} active_set;

/* Room for vertices 0 .. n - 1 (flag has n + 1 entries), the new ones off
 * the set; the tree is rebuilt from the flags in O(n). Never shrinks. */
static inline dmc_status active_reserve(active_set *s, const dmc_alloc *alloc, uint32_t n, dmc_error *err)
{
    size_t o = s->flag ? (size_t)s->counts.n + 1 : 0;
    unsigned char *q;
    if (s->flag && n <= s->counts.n)
        return DMC_OK;
    q = conn_grow_block(alloc, s->flag, o, (size_t)n + 1, 1, 0);
    if (!q)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the connectivity coder");
    s->flag = q;
    return dmc_fenwick_rebuild(&s->counts, alloc, n, s->flag, "the connectivity coder", err);
}

static inline dmc_status active_init(active_set *s, const dmc_alloc *alloc, uint32_t n, dmc_error *err)
{
    memset(s, 0, sizeof *s);
    return active_reserve(s, alloc, n, err);
}

static inline void active_free(active_set *s, const dmc_alloc *alloc)
{
    dmc_fenwick_free(&s->counts, alloc);
    dmc_free(alloc, s->flag);
    memset(s, 0, sizeof *s);
}

static inline void active_set_flag(active_set *s, uint32_t i, unsigned on)
{
    if (s->flag[i] == on)
        return;
    s->flag[i] = (unsigned char)on;
    s->total += on ? 1u : (uint32_t)-1;
    dmc_fenwick_add(&s->counts, i, (int)on);
}

/* Flags set among indices [0, i). */
static inline uint32_t active_prefix(const active_set *s, uint32_t i)
{
    return dmc_fenwick_prefix(&s->counts, i);
}

/* The index of the flag with `before` set flags before it (before < total). */
static inline uint32_t active_select(const active_set *s, uint32_t before)
{
    return dmc_fenwick_select(&s->counts, before);
}

static inline unsigned on_boundary(const boundary *b, uint32_t v)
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

static inline unsigned capped(uint32_t d)
{
    return d < DEG_CONTEXTS - 1 ? d : DEG_CONTEXTS - 1;
}

static inline void find_candidates(const boundary *b, uint32_t a, uint32_t bb, uint32_t c, candidates *out)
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
static inline uint32_t boundary_walk(const boundary *b, uint32_t v, int forward, uint32_t steps)
{
    while (steps-- && v != NONE) {
        uint32_t c = forward ? b->out_head[v] : b->in_head[v];
        v = c == NONE ? NONE : forward ? corner_to(b, c) : corner_from(b, c);
    }
    return v;
}

/* Contexts of the apex decisions (FORMAT.md, "CONN"). */
static inline unsigned new_context(const candidates *c)
{
    return ((unsigned)c->parent_kind * DEG_CONTEXTS + c->deg_a) * DEG_CONTEXTS + c->deg_b;
}

/* e: the first right and left candidates are one vertex, the boundary
 * there a triangle that only it closes (Edgebreaker's E) */
static inline unsigned rl_context(const candidates *c)
{
    unsigned e = c->n_right && c->n_left && c->right[0] == c->left[0];
    return (e * DEG_CONTEXTS + c->deg_a) * DEG_CONTEXTS + c->deg_b;
}

static inline unsigned find_in(const uint32_t *list, uint32_t n, uint32_t v)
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
static inline void finish_tree(tree_info *t, const uint32_t *tri, const uint32_t *map, const boundary *b,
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
static inline void copy_predictor(uint32_t *p, uint32_t v, uint32_t offset)
{
    int k;
    for (k = 0; k < 3; k++) {
        uint32_t q = p[3 * (size_t)(v - offset) + k];
        p[3 * (size_t)v + k] = q == DMC_NO_VERTEX ? q : q + offset;
    }
}

static inline void predictors_none(uint32_t *p, uint32_t v)
{
    p[3 * (size_t)v] = p[3 * (size_t)v + 1] = p[3 * (size_t)v + 2] = DMC_NO_VERTEX;
}

/* A traversal edge waiting on the stack: the triangle and corner it
 * leaves from, and how its apex was coded. */
typedef struct gate {
    uint32_t triangle, corner;
    int kind;
} gate;

#endif
