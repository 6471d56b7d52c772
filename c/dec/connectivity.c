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
