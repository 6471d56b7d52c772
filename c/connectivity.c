/*
 * connectivity.c - first connectivity coder (see connectivity.h).
 *
 * Triangles are visited depth first across edges shared by exactly two
 * consistently oriented triangles. For each triangle, two adaptive bits say
 * whether the traversal continues across its "right" edge and its "left"
 * edge; a triangle reached across an edge (a, b) only needs its third vertex.
 * A vertex is coded as "new" (the next number) or as the distance back from
 * the newest number. When the traversal runs out, the next unvisited
 * triangle in input order starts a new tree with all three vertices coded.
 * Degenerate triangles and non-manifold or inconsistently oriented edges are
 * never crossed, so every triangle list is accepted.
 */
#include "connectivity.h"

#include "rangecoder.h"

#include <stdlib.h>

typedef struct conn_models {
    dmc_prob child[4][2];  /* [previous triangle's children][which child] */
    dmc_prob root_third;   /* a tree's root continues across its third edge */
    dmc_prob is_new[2];    /* [vertex is an entry-triangle apex] */
    dmc_int_model back[2]; /* distance back from the newest vertex */
} conn_models;

static void init_models(conn_models *m)
{
    int i, j;
    for (i = 0; i < 4; i++)
        for (j = 0; j < 2; j++)
            m->child[i][j] = DMC_PROB_INIT;
    m->root_third = DMC_PROB_INIT;
    for (i = 0; i < 2; i++) {
        m->is_new[i] = DMC_PROB_INIT;
        dmc_int_model_init(&m->back[i]);
    }
}

/* ---- encoder ------------------------------------------------------------------ */

typedef struct half_edge_key {
    uint64_t key; /* (from << 32) | to */
    uint32_t corner; /* 3 * triangle + k: the edge from corner k to k + 1 */
} half_edge_key;

static int compare_keys(const void *a, const void *b)
{
    const half_edge_key *x = a, *y = b;
    if (x->key != y->key)
        return x->key < y->key ? -1 : 1;
    return x->corner < y->corner ? -1 : x->corner > y->corner;
}

static int is_degenerate(const uint32_t *t)
{
    return t[0] == t[1] || t[1] == t[2] || t[2] == t[0];
}

/* opposite[c] = corner of the neighbouring triangle's edge that runs back
 * along corner c's edge, or UINT32_MAX where the edge is not crossable. */
static dmc_status build_opposites(const dmc_alloc *alloc, const uint32_t *tris, uint32_t T,
                                  uint32_t *opposite, dmc_error *err)
{
    size_t n = (size_t)T * 3, i, count = 0;
    half_edge_key *keys = dmc_alloc_array(alloc, n ? n : 1, sizeof *keys);
    if (!keys)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the connectivity coder");
    for (i = 0; i < n; i++)
        opposite[i] = UINT32_MAX;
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
        while (lo < hi) { /* first key >= rev */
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

typedef struct conn_encoder {
    dmc_rc_encoder rc;
    conn_models m;
    uint32_t *old_to_new; /* UINT32_MAX until seen */
    uint32_t *new_to_old;
    uint32_t next;        /* next new number */
} conn_encoder;

static void encode_vertex(conn_encoder *e, uint32_t v, int ctx)
{
    if (e->old_to_new[v] == UINT32_MAX) {
        dmc_rc_encode_bit(&e->rc, &e->m.is_new[ctx], 1);
        e->new_to_old[e->next] = v;
        e->old_to_new[v] = e->next++;
    } else {
        dmc_rc_encode_bit(&e->rc, &e->m.is_new[ctx], 0);
        dmc_rc_encode_uint(&e->rc, &e->m.back[ctx], e->next - 1 - e->old_to_new[v]);
    }
}

/* Traversal entry: a triangle and the corner whose edge it was entered by. */
typedef struct gate {
    uint32_t triangle, corner;
} gate;

dmc_status dmc_connectivity_encode(const dmc_alloc *alloc, uint32_t V, const uint32_t *tris,
                                   uint32_t T, dmc_buf *out, uint32_t *new_to_old, dmc_error *err)
{
    conn_encoder e;
    uint32_t *opposite = dmc_alloc_array(alloc, (size_t)T * 3 + 1, sizeof *opposite);
    unsigned char *visited = dmc_alloc_zeroed(alloc, (size_t)T + 1, 1);
    gate *stack = dmc_alloc_array(alloc, (size_t)T + 1, sizeof *stack);
    uint32_t root = 0, v, prev_children = 0;
    dmc_status st;

    e.old_to_new = dmc_alloc_array(alloc, (size_t)V, sizeof *e.old_to_new);
    if (!opposite || !visited || !stack || !e.old_to_new) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the connectivity coder");
        goto done;
    }
    st = build_opposites(alloc, tris, T, opposite, err);
    if (st != DMC_OK)
        goto done;
    for (v = 0; v < V; v++)
        e.old_to_new[v] = UINT32_MAX;
    e.new_to_old = new_to_old;
    e.next = 0;
    init_models(&e.m);
    dmc_rc_encoder_init(&e.rc, out);

    for (;;) {
        size_t depth = 0;
        while (root < T && visited[root])
            root++;
        if (root == T)
            break;
        /* a new tree: all three corners, then whether the traversal also
         * leaves across the third edge (corner 2's; the others are the
         * root's right and left edges) */
        visited[root] = 1;
        encode_vertex(&e, tris[3 * root], 0);
        encode_vertex(&e, tris[3 * root + 1], 0);
        encode_vertex(&e, tris[3 * root + 2], 0);
        {
            uint32_t opp = opposite[3 * root + 2];
            unsigned has = opp != UINT32_MAX && !visited[opp / 3];
            dmc_rc_encode_bit(&e.rc, &e.m.root_third, has);
            if (has) {
                visited[opp / 3] = 1;
                encode_vertex(&e, tris[3 * (opp / 3) + (opp % 3 + 2) % 3], 1);
                stack[depth].triangle = opp / 3;
                stack[depth].corner = opp;
                depth++;
            }
        }
        stack[depth].triangle = root;
        stack[depth].corner = 3 * root + 2; /* right, left: corners 0 and 1 */
        depth++;
        while (depth) {
            gate g = stack[--depth];
            /* Entered across the edge of corner g.corner; the two other edges
             * start at the next two corners (right, then left). */
            uint32_t t = g.triangle, base = 3 * t;
            uint32_t right = base + (g.corner - base + 1) % 3, left = base + (g.corner - base + 2) % 3;
            uint32_t r_opp = opposite[right], l_opp = opposite[left];
            unsigned has_r = r_opp != UINT32_MAX && !visited[r_opp / 3];
            unsigned has_l = l_opp != UINT32_MAX && !visited[l_opp / 3] && (!has_r || l_opp / 3 != r_opp / 3);
            dmc_rc_encode_bit(&e.rc, &e.m.child[prev_children][0], has_r);
            dmc_rc_encode_bit(&e.rc, &e.m.child[prev_children][1], has_l);
            prev_children = has_r | (has_l << 1);
            /* visit order: the left subtree waits on the stack */
            if (has_l) {
                visited[l_opp / 3] = 1;
                stack[depth].triangle = l_opp / 3;
                stack[depth].corner = l_opp;
                depth++;
            }
            if (has_r) {
                visited[r_opp / 3] = 1;
                stack[depth].triangle = r_opp / 3;
                stack[depth].corner = r_opp;
                depth++;
            }
            /* the apex of each child is coded when the child is pushed:
             * the decoder needs it to build the child's edges */
            if (has_l)
                encode_vertex(&e, tris[3 * (l_opp / 3) + (l_opp % 3 + 2) % 3], 1);
            if (has_r)
                encode_vertex(&e, tris[3 * (r_opp / 3) + (r_opp % 3 + 2) % 3], 1);
        }
    }
    dmc_rc_encoder_finish(&e.rc);
    /* vertices no triangle uses keep their relative order at the end */
    for (v = 0; v < V; v++)
        if (e.old_to_new[v] == UINT32_MAX) {
            new_to_old[e.next] = v;
            e.old_to_new[v] = e.next++;
        }
    if (out->failed)
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the connectivity stream");
done:
    dmc_free(alloc, opposite);
    dmc_free(alloc, visited);
    dmc_free(alloc, stack);
    dmc_free(alloc, e.old_to_new);
    return st;
}

/* ---- decoder ------------------------------------------------------------------ */

typedef struct conn_decoder {
    dmc_rc_decoder rc;
    conn_models m;
    uint32_t vertex_count, next;
    int bad;
} conn_decoder;

static uint32_t decode_vertex(conn_decoder *d, int ctx)
{
    if (dmc_rc_decode_bit(&d->rc, &d->m.is_new[ctx])) {
        if (d->next >= d->vertex_count) {
            d->bad = 1;
            return 0;
        }
        return d->next++;
    } else {
        uint32_t back = dmc_rc_decode_uint(&d->rc, &d->m.back[ctx]);
        if (d->next == 0 || back > d->next - 1) {
            d->bad = 1;
            return 0;
        }
        return d->next - 1 - back;
    }
}

dmc_status dmc_connectivity_decode(const dmc_alloc *alloc, const uint8_t *data, size_t size,
                                   uint32_t V, uint32_t T, uint32_t *tris, dmc_error *err)
{
    conn_decoder d;
    gate *stack = dmc_alloc_array(alloc, (size_t)T + 1, sizeof *stack);
    uint32_t count = 0, prev_children = 0;
    size_t depth = 0;

    if (!stack)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %u triangles", T);
    d.vertex_count = V;
    d.next = 0;
    d.bad = 0;
    init_models(&d.m);
    dmc_rc_decoder_init(&d.rc, data, size);

    /* Every pass creates a triangle or pops a gate, and a gate is pushed
     * only with a new triangle, so this ends after at most 2T passes. */
    while ((count < T || depth) && !d.bad && !d.rc.error) {
        if (depth == 0) {
            uint32_t *t = tris + 3 * (size_t)count;
            t[0] = decode_vertex(&d, 0);
            t[1] = decode_vertex(&d, 0);
            t[2] = decode_vertex(&d, 0);
            count++;
            if (dmc_rc_decode_bit(&d.rc, &d.m.root_third)) {
                uint32_t *c = tris + 3 * (size_t)count;
                if (count == T) {
                    d.bad = 1;
                    break;
                }
                c[0] = t[0];
                c[1] = t[2];
                c[2] = decode_vertex(&d, 1);
                stack[depth].triangle = count++;
                stack[depth].corner = 0;
                depth++;
            }
            stack[depth].triangle = (uint32_t)((t - tris) / 3);
            stack[depth].corner = 2;
            depth++;
        } else {
            gate g = stack[--depth];
            const uint32_t *p = tris + 3 * (size_t)g.triangle;
            /* right edge: corners g+1 -> g+2; left edge: g+2 -> g */
            uint32_t a = p[(g.corner + 1) % 3], b = p[(g.corner + 2) % 3], c = p[g.corner];
            unsigned has_r = dmc_rc_decode_bit(&d.rc, &d.m.child[prev_children][0]);
            unsigned has_l = dmc_rc_decode_bit(&d.rc, &d.m.child[prev_children][1]);
            uint32_t apex_l = 0, apex_r = 0;
            prev_children = has_r | (has_l << 1);
            if ((uint64_t)count + has_r + has_l > T) {
                d.bad = 1;
                break;
            }
            if (has_l)
                apex_l = decode_vertex(&d, 1);
            if (has_r)
                apex_r = decode_vertex(&d, 1);
            if (has_l) { /* across b -> c, entered as c -> b */
                uint32_t *n = tris + 3 * (size_t)count;
                n[0] = c; n[1] = b; n[2] = apex_l;
                stack[depth].triangle = count++;
                stack[depth].corner = 0;
                depth++;
            }
            if (has_r) { /* across a -> b, entered as b -> a */
                uint32_t *n = tris + 3 * (size_t)count;
                n[0] = b; n[1] = a; n[2] = apex_r;
                stack[depth].triangle = count++;
                stack[depth].corner = 0;
                depth++;
            }
        }
    }
    dmc_free(alloc, stack);
    if (d.bad || d.rc.error)
        return dmc_fail(err, DMC_ERROR_FORMAT,
                        "connectivity chunk is corrupt (after %u of %u triangles)", count, T);
    return DMC_OK;
}
