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
#include "connectivity_model.h"

/* ---- decoder ------------------------------------------------------------------ */

/* The decoder's state grows with the triangles and vertices decoded, from
 * GROW_MIN entries, doubling, up to the counts HEAD claims: a file whose
 * triangle count lies costs memory for what its bytes really make. */
#define GROW_MIN 1024u
/* A pass needs room for 3 more triangles, 4 vertices (4 / 3 triangles'
 * worth), 3 gates and 1 tree: this many triangles' worth covers them all. */
#define PASS_MAX 8u

typedef struct conn_decoder {
    dmc_rc_decoder rc;
    conn_models m;
    boundary b;
    active_set active;
    uint32_t vertex_count, next;
    int bad;
    dmc_status status;    /* DMC_OK, or why growing failed (then bad is set) */
    uint32_t *tris;       /* the triangles decoded: 3 triangle_cap + 1 entries */
    uint32_t *predictors; /* 3 vertex_cap entries, or NULL if not wanted */
    int want_predictors;
    /* the boundary's tables have room for triangle_cap triangles and
     * vertex_cap vertices; the traversal's stacks and the tree records
     * grow with their own depth and count */
    uint32_t triangle_cap, vertex_cap, triangle_limit;
    gate *stack, *deferred;
    tree_info *trees;
    uint32_t stack_cap, deferred_cap, trees_cap; /* entries */
    /* the triangle count up to which every table has room, however the
     * passes go: each triangle adds at most 3 vertices, 1 gate, 1 deferred
     * edge and 1 tree (set by reserve(); the loop calls it again only when
     * the count comes within a pass of it) */
    uint64_t count_room;
    const dmc_alloc *alloc;
    dmc_error *err;
} conn_decoder;

/* The next capacity for `need` entries (need <= limit): at least double,
 * at least GROW_MIN, at most limit. */
static uint32_t grown(uint32_t cap, uint32_t need, uint32_t limit)
{
    uint64_t c = (uint64_t)cap * 2;
    if (c < GROW_MIN)
        c = GROW_MIN;
    if (c > limit)
        c = limit;
    return c < need ? need : (uint32_t)c;
}

/* The array p of *cap entries of `size` bytes with room for need of them
 * (at most limit), moved if it grows; NULL when memory runs out. */
static void *grow_entries(const conn_decoder *d, void *p, uint32_t *cap, uint64_t need, uint32_t limit, size_t size)
{
    uint32_t n = need < limit ? (uint32_t)need : limit, c;
    void *q;
    if (p && n <= *cap)
        return p;
    c = grown(p ? *cap : 0, n, limit);
    q = conn_grow_block(d->alloc, p, p ? *cap : 0, c, size, -1);
    if (q)
        *cap = c;
    return q;
}

static uint32_t plus(uint32_t a, uint32_t k)
{
    return a > UINT32_MAX - k ? UINT32_MAX : a + k;
}

static int out_of_memory(conn_decoder *d, dmc_status st)
{
    d->status = st;
    d->bad = 1;
    return 0;
}

/* The room above `used` entries of a table of cap entries whose limit is
 * limit: unbounded once the table is at its limit. */
static uint64_t room(uint32_t cap, uint32_t limit, uint64_t used)
{
    return cap >= limit ? UINT64_MAX : cap > used ? cap - used : 0;
}

/* Room in the boundary for count + more_triangles triangles and next +
 * more_vertices vertices (both capped at what HEAD claims, within which
 * every index the traversal makes stays; vertex 0 always has room, as a
 * corrupt apex decodes as 0), and in the stacks and the tree records for
 * depth + 3, n_deferred + 1 and n_trees + 1 entries (T + 1, T + 1, T + 2
 * at most): what a pass needs. Sets count_room. Returns 0, with d->status
 * and d->bad set, when memory runs out. */
static int reserve(conn_decoder *d, uint32_t count, uint32_t more_triangles, uint32_t more_vertices, size_t depth,
                   size_t n_deferred, uint32_t n_trees)
{
    dmc_status st = DMC_OK;
    uint64_t triangles = (uint64_t)count + more_triangles, vertices = (uint64_t)d->next + more_vertices, slack, s;
    uint32_t t = triangles < d->triangle_limit ? (uint32_t)triangles : d->triangle_limit;
    uint32_t v = vertices < d->vertex_count ? (uint32_t)vertices : d->vertex_count;
    uint32_t stack_limit = plus(d->triangle_limit, 1), trees_limit = plus(d->triangle_limit, 2);
    void *q;
    if (v == 0)
        v = 1;
    if (v > d->vertex_cap) {
        uint32_t cap = grown(d->vertex_cap, v, d->vertex_count);
        st = boundary_reserve(&d->b, d->alloc, cap, d->b.corner_cap, d->err);
        if (st == DMC_OK)
            st = active_reserve(&d->active, d->alloc, cap, d->err);
        if (st != DMC_OK)
            goto oom; /* (the message is the one below, with the count) */
        if (d->want_predictors) {
            if (!(q = conn_grow_block(d->alloc, d->predictors, 3 * (size_t)d->vertex_cap, 3 * (size_t)cap,
                                      sizeof *d->predictors, 0xFF)))
                goto oom;
            d->predictors = q;
        }
        d->vertex_cap = cap;
    }
    if (t > d->triangle_cap) {
        uint32_t cap = grown(d->triangle_cap, t, d->triangle_limit);
        st = boundary_reserve(&d->b, d->alloc, d->b.vertex_cap, 3 * (size_t)cap + 1, d->err);
        if (st != DMC_OK)
            goto oom; /* (the message is the one below, with the count) */
        if (!(q = conn_grow_block(d->alloc, d->tris, d->tris ? 3 * (size_t)d->triangle_cap + 1 : 0,
                                  3 * (size_t)cap + 1, sizeof *d->tris, -1)))
            goto oom;
        d->b.tri = d->tris = q;
        d->triangle_cap = cap;
    }
    if (!(q = grow_entries(d, d->stack, &d->stack_cap, (uint64_t)depth + 3, stack_limit, sizeof *d->stack)))
        goto oom;
    d->stack = q;
    if (!(q = grow_entries(d, d->deferred, &d->deferred_cap, (uint64_t)n_deferred + 1, stack_limit,
                           sizeof *d->deferred)))
        goto oom;
    d->deferred = q;
    if (!(q = grow_entries(d, d->trees, &d->trees_cap, (uint64_t)n_trees + 1, trees_limit, sizeof *d->trees)))
        goto oom;
    d->trees = q;
    /* the passes may go on while count stays below count_room (less a
     * pass's worth, which the loop keeps back) */
    slack = room(d->triangle_cap, d->triangle_limit, count);
    s = room(d->vertex_cap, d->vertex_count, d->next);
    if (s != UINT64_MAX)
        s /= 3;
    slack = s < slack ? s : slack;
    s = room(d->stack_cap, stack_limit, depth);
    slack = s < slack ? s : slack;
    s = room(d->deferred_cap, stack_limit, n_deferred);
    slack = s < slack ? s : slack;
    s = room(d->trees_cap, trees_limit, n_trees);
    slack = s < slack ? s : slack;
    d->count_room = slack == UINT64_MAX ? UINT64_MAX : count + slack;
    return 1;
oom:
    return out_of_memory(d, dmc_fail(d->err, DMC_ERROR_OUT_OF_MEMORY,
                                     "out of memory for the connectivity coder after %u triangles", count));
}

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
static void decode_repeat(conn_decoder *d, boundary *b, uint32_t *count, uint32_t n_trees, uint32_t T)
{
    uint32_t *tris;
    uint32_t back = dmc_rc_decode_uint(&d->rc, &d->m.repeat_back), offset, i, t0 = *count;
    size_t c;
    tree_info src; /* a copy: reserve() may move the records */
    if (back >= n_trees - 1) {
        d->bad = 1;
        return;
    }
    src = d->trees[n_trees - 2 - back];
    if (!src.self_contained || src.triangles > T - *count || src.vertices > d->vertex_count - d->next) {
        d->bad = 1;
        return;
    }
    /* (a copy starts with no gate, deferred or not: depth and n_deferred are 0) */
    if (!reserve(d, *count, src.triangles, src.vertices, 0, 0, n_trees))
        return;
    tris = d->tris; /* (reserve() may have moved it) */
    offset = d->next - src.first_vertex;
    for (c = 0; c < 3 * (size_t)src.triangles; c++)
        tris[3 * (size_t)t0 + c] = tris[3 * (size_t)src.first_triangle + c] + offset;
    if (d->predictors)
        for (i = 0; i < src.vertices; i++)
            copy_predictor(d->predictors, d->next + i, offset);
    d->next += src.vertices;
    for (i = 0; i < src.triangles; i++) {
        boundary_add(b, t0 + i);
        decoder_update_active(d, b, tris, t0 + i);
    }
    *count += src.triangles;
    for (c = 3 * (size_t)t0; c < 3 * (size_t)*count; c++)
        decoder_close(d, b, (uint32_t)c);
}

/* Appends the triangle (a, bb, apex) entered across a -> bb. */
static void decode_child(conn_decoder *d, boundary *b, uint32_t *count, uint32_t a, uint32_t bb,
                         uint32_t parent_third, int parent_kind, gate *g)
{
    uint32_t *tris = d->tris;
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

/* Rule 1 (FORMAT.md, "Limits"): the chunk of size bytes pays for count
 * `what` (the triangles claimed, the vertices no triangle uses). */
static dmc_status check_paid(size_t size, uint32_t count, uint32_t per_byte, const char *what, dmc_error *err)
{
    uint64_t need = dmc_conn_bytes_needed(count, per_byte);
    if (need <= size)
        return DMC_OK;
    return dmc_fail(err, DMC_ERROR_FORMAT, "CONN: %u %s need at least %llu bytes, the chunk has %zu", count, what,
                    (unsigned long long)need, size);
}

/* After a successful traversal: the vertices no triangle uses are paid
 * for, and the arrays reach their final sizes (3 T + 1 triangle entries,
 * 3 V predictors, the new ones none). */
static dmc_status finish(conn_decoder *d, size_t size, uint32_t V, uint32_t T)
{
    dmc_status st = check_paid(size, V - d->next, DMC_CONN_UNUSED_PER_BYTE, "vertices that no triangle uses", d->err);
    void *q;
    if (st != DMC_OK)
        return st;
    if (!d->tris) {
        if (!(d->tris = dmc_alloc_array(d->alloc, (size_t)T * 3 + 1, sizeof *d->tris)))
            goto oom;
        d->triangle_cap = T;
    }
    if (d->want_predictors && d->vertex_cap < V) {
        if (!(q = conn_grow_block(d->alloc, d->predictors, 3 * (size_t)d->vertex_cap, 3 * (size_t)V,
                                  sizeof *d->predictors, 0xFF)))
            goto oom;
        d->predictors = q;
        d->vertex_cap = V;
    }
    return DMC_OK;
oom:
    return dmc_fail(d->err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the connectivity of %u vertices", V);
}

dmc_status dmc_connectivity_decode(const dmc_alloc *alloc, const uint8_t *data, size_t size,
                                   uint32_t V, uint32_t T, uint32_t **triangles_out, uint32_t **predictors_out,
                                   dmc_error *err)
{
    conn_decoder d;
    boundary *b = &d.b;
    uint32_t count = 0, n_trees = 0, n_contained = 0, *tris;
    size_t depth = 0, n_deferred = 0;
    dmc_status st;

    *triangles_out = NULL;
    if (predictors_out)
        *predictors_out = NULL;
    if ((st = check_paid(size, T, DMC_CONN_TRIANGLES_PER_BYTE, "triangles", err)) != DMC_OK)
        return st;
    memset(&d, 0, sizeof d);
    d.alloc = alloc;
    d.err = err;
    d.status = DMC_OK;
    /* vertices are numbered as they appear, so triangles reach at most
     * 3T of them: no more vertices need room, whatever V claims; a new
     * vertex beyond is an error anyway */
    d.vertex_count = (uint64_t)V < 3 * (uint64_t)T ? V : 3 * T;
    d.triangle_limit = T;
    d.want_predictors = predictors_out != NULL;
    d.next = 0;
    d.bad = 0;
    init_models(&d.m);
    dmc_rc_decoder_init(&d.rc, data, size);

    /* Every pass creates a triangle or pops a gate, and a gate is pushed
     * only with a new triangle, so this ends after at most 2T passes. */
    while ((count < T || depth) && !d.bad && !d.rc.error) {
        /* a pass makes at most 3 triangles (a deferred edge's child, then
         * two children of the gate it pops) and 4 vertices (a root and its
         * child), or a copied tree, which reserves its own; it pushes at
         * most 3 gates (net of its pops), 1 deferred edge and 1 tree */
        if ((uint64_t)count + PASS_MAX > d.count_room && !reserve(&d, count, 3, 4, depth, n_deferred, n_trees))
            break;
        tris = d.tris;
        while (depth == 0 && n_deferred && !d.bad && !d.rc.error) {
            gate g = d.deferred[--n_deferred];
            uint32_t base = 3 * g.triangle;
            uint32_t right = base + (g.corner + 1) % 3, left = base + (g.corner + 2) % 3;
            if (b->matched[left])
                continue;
            if (!conn_decode_bit(&d.rc, &d.m.resume)) {
                decoder_close(&d, b, left);
                continue;
            }
            if (count == T) {
                d.bad = 1;
                break;
            }
            decode_child(&d, b, &count, tris[base + g.corner], tris[left], tris[right], g.kind,
                         &d.stack[depth++]);
        }
        if (d.bad || d.rc.error)
            break;
        if (depth == 0) {
            candidates none;
            uint32_t t, k;
            int kind;
            if (n_trees) {
                finish_tree(&d.trees[n_trees - 1], tris, NULL, b, count, d.next);
                n_contained += d.trees[n_trees - 1].self_contained;
            }
            d.trees[n_trees].first_triangle = count;
            d.trees[n_trees].first_vertex = d.next;
            n_trees++;
            if (n_contained && conn_decode_bit(&d.rc, &d.m.repeat)) {
                decode_repeat(&d, b, &count, n_trees, T);
                continue;
            }
            t = count++;
            none.n_right = none.n_left = 0;
            none.deg_a = none.deg_b = 0;
            for (k = 0; k < 3; k++)
                tris[3 * (size_t)t + k] = decode_vertex(&d, b, 1, &none, &kind);
            boundary_add(b, t);
            decoder_update_active(&d, b, tris, t);
            if (!b->matched[3 * t + 2]) {
                if (conn_decode_bit(&d.rc, &d.m.root_third[0])) {
                    if (count == T) {
                        d.bad = 1;
                        break;
                    }
                    decode_child(&d, b, &count, tris[3 * (size_t)t], tris[3 * (size_t)t + 2],
                                 tris[3 * (size_t)t + 1], APEX_OTHER, &d.stack[depth++]);
                } else {
                    decoder_close(&d, b, 3 * t + 2);
                }
            }
            d.stack[depth].triangle = t;
            d.stack[depth].corner = 2;
            d.stack[depth].kind = APEX_NEW;
            depth++;
        } else {
            gate g = d.stack[--depth], child_l, child_r;
            uint32_t base = 3 * g.triangle;
            uint32_t right = base + (g.corner + 1) % 3, left = base + (g.corner + 2) % 3;
            uint32_t pg = tris[base + g.corner], pr = tris[right], pl = tris[left];
            unsigned has_r = 0, has_l = 0, known_r = b->matched[right], known_l = b->matched[left];
            unsigned deferred_l = 0;
            if (!known_r)
                has_r = conn_decode_bit(&d.rc, &d.m.child[g.kind][0][0][hole_context(b, right)]);
            if (!known_l) {
                has_l = conn_decode_bit(&d.rc, &d.m.child[g.kind][1][!has_r][hole_context(b, left)]);
                deferred_l = !has_l && has_r && g.kind == APEX_NEW;
                if (deferred_l)
                    d.deferred[n_deferred++] = g;
            }
            if ((uint64_t)count + has_r + has_l > T) {
                d.bad = 1;
                break;
            }
            /* right edge pr -> pl, entered as pl -> pr; left edge pl -> pg,
             * entered as pg -> pl */
            if (has_l)
                decode_child(&d, b, &count, pg, pl, pr, g.kind, &child_l);
            if (has_r)
                decode_child(&d, b, &count, pl, pr, pg, g.kind, &child_r);
            if (has_l)
                d.stack[depth++] = child_l;
            if (has_r)
                d.stack[depth++] = child_r;
            if (!known_r && !has_r)
                decoder_close(&d, b, right);
            if (!known_l && !has_l && !deferred_l)
                decoder_close(&d, b, left);
        }
    }
    boundary_free(b, alloc);
    active_free(&d.active, alloc);
    dmc_free(alloc, d.stack);
    dmc_free(alloc, d.deferred);
    dmc_free(alloc, d.trees);
    if (d.status != DMC_OK)
        st = d.status;
    else if (d.bad || d.rc.error)
        st = dmc_fail(err, DMC_ERROR_FORMAT, "connectivity chunk is corrupt (after %u of %u triangles)", count, T);
    else
        st = finish(&d, size, V, T);
    if (st != DMC_OK) {
        dmc_free(alloc, d.tris);
        dmc_free(alloc, d.predictors);
        return st;
    }
    *triangles_out = d.tris;
    if (predictors_out)
        *predictors_out = d.predictors;
    return DMC_OK;
}
