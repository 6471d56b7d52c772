/*
 * connectivity_enc.c - the connectivity coder's encoder (dmc_connectivity_encode):
 * two passes over the triangles, the first to plan the trees that repeat
 * earlier ones. The method is in c/dec/connectivity.c; the model both
 * directions share in c/dec/connectivity_model.h.
 */
#include "connectivity_model.h"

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
