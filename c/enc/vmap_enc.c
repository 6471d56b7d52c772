/*
 * vmap_enc.c - the vmap chunk's payload (vmap.h, docs/FORMAT.md), written
 * by dmc_encode's plan when dmc_encoder_params.vertex_map is set.
 *
 * The chunk is expressed in the decoder's terms (its vertex order, its
 * triangle order), so it works with or without PERM: the plan has the
 * decoder's vertex order and its CONN payload, whose decoded triangles are
 * each matched to the input triangle they came from (the connectivity coder
 * keeps every triangle, possibly rotated).
 */
#include "connectivity.h"
#include "container.h"
#include "vmap.h"

#include <math.h>
#include <stdlib.h>

typedef struct tri_key {
    uint32_t v[3];
    uint32_t index, rotation; /* input triangle, corner the key starts at */
} tri_key;

/* The rotation of (a, b, c) that is smallest lexicographically: equal for
 * the three rotations of one triangle. */
static tri_key canonical(const uint32_t *t, uint32_t index)
{
    tri_key k, best;
    uint32_t r;
    for (r = 0; r < 3; r++) {
        k.v[0] = t[r];
        k.v[1] = t[(r + 1) % 3];
        k.v[2] = t[(r + 2) % 3];
        k.index = index;
        k.rotation = r;
        if (r == 0 || k.v[0] < best.v[0] || (k.v[0] == best.v[0] && (k.v[1] < best.v[1] ||
                                                                   (k.v[1] == best.v[1] && k.v[2] < best.v[2]))))
            best = k;
    }
    return best;
}

static int compare_keys(const void *a, const void *b)
{
    const tri_key *x = a, *y = b;
    int i;
    for (i = 0; i < 3; i++)
        if (x->v[i] != y->v[i])
            return x->v[i] < y->v[i] ? -1 : 1;
    return x->index < y->index ? -1 : x->index > y->index;
}

static int same_vertices(const tri_key *x, const tri_key *y)
{
    return x->v[0] == y->v[0] && x->v[1] == y->v[1] && x->v[2] == y->v[2];
}

dmc_status dmc_vmap_check(const dmc_animation *welded, const dmc_vertex_map_input *in, dmc_error *err)
{
    uint32_t V = welded->vertex_count, G = in->vertex_count, g;
    size_t i;
    if (!in->map || !in->triangles || G < V || G > DMC_MAX_VERTICES ||
        (in->texcoords && (in->uv_bits < 1 || in->uv_bits > DMC_VMAP_MAX_UV_BITS)))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "vertex map: NULL map or triangles, %u input vertices for %u encoded, or uv_bits %u not 1..%d",
                        G, V, in->uv_bits, DMC_VMAP_MAX_UV_BITS);
    for (g = 0; g < G; g++)
        if (in->map[g] >= V)
            return dmc_fail(err, DMC_ERROR_MISMATCH, "vertex map: input vertex %u maps to %u of %u", g, in->map[g], V);
    for (i = 0; i < (size_t)welded->triangle_count * 3; i++)
        if (in->triangles[i] >= G || in->map[in->triangles[i]] != welded->triangles[i])
            return dmc_fail(err, DMC_ERROR_MISMATCH,
                            "vertex map: corner %zu of the input triangles is not the animation's corner", i);
    for (i = 0; in->texcoords && i < (size_t)G * 2; i++)
        if (!isfinite(in->texcoords[i]))
            return dmc_fail(err, DMC_ERROR_BAD_DATA, "vertex map: texture coordinate of vertex %zu is not finite",
                            i / 2);
    return DMC_OK;
}

/* The output vertex at each decoder corner, by matching decoded triangles
 * to input triangles (both in decoder vertex numbering). */
static dmc_status match_corners(const dmc_alloc *alloc, const dmc_animation *welded, const uint32_t *old_to_new,
                                const uint32_t *dec, const uint32_t *out_tris, uint32_t *corner_out, dmc_error *err)
{
    uint32_t T = welded->triangle_count, t, j;
    tri_key *keys = dmc_alloc_array(alloc, (size_t)T + 1, sizeof *keys);
    unsigned char *used = dmc_alloc_zeroed(alloc, (size_t)T + 1, 1);
    dmc_status st = DMC_OK;
    if (!keys || !used) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for matching %u triangles", T);
        goto done;
    }
    for (t = 0; t < T; t++) {
        uint32_t v[3];
        for (j = 0; j < 3; j++)
            v[j] = old_to_new[welded->triangles[3 * (size_t)t + j]];
        keys[t] = canonical(v, t);
    }
    qsort(keys, T, sizeof *keys, compare_keys);
    for (t = 0; t < T; t++) {
        tri_key k = canonical(dec + 3 * (size_t)t, t);
        size_t lo = 0, hi = T;
        while (lo < hi) {
            size_t mid = lo + (hi - lo) / 2;
            if (compare_keys(&keys[mid], &k) < 0 && !same_vertices(&keys[mid], &k))
                lo = mid + 1;
            else
                hi = mid;
        }
        while (lo < T && same_vertices(&keys[lo], &k) && used[lo])
            lo++;
        if (lo == T || !same_vertices(&keys[lo], &k)) {
            st = dmc_fail(err, DMC_ERROR_MISMATCH, "vertex map: decoded triangle %u matches no input triangle", t);
            goto done;
        }
        used[lo] = 1;
        for (j = 0; j < 3; j++)
            corner_out[3 * (size_t)t + (k.rotation + j) % 3] =
                out_tris[3 * (size_t)keys[lo].index + (keys[lo].rotation + j) % 3];
    }
done:
    dmc_free(alloc, keys);
    dmc_free(alloc, used);
    return st;
}

/* Without the input order, input vertices equal in welded vertex and
 * TEXCOORD_0 (bit for bit) are one output vertex: exporters that write
 * unindexed triangles (Fox.glb: 1728 vertices, 434 distinct) repeat them. */
typedef struct dup_key {
    uint32_t w, u, v, g;
} dup_key;

static int compare_dups(const void *a, const void *b)
{
    const dup_key *x = a, *y = b;
    if (x->w != y->w)
        return x->w < y->w ? -1 : 1;
    if (x->u != y->u)
        return x->u < y->u ? -1 : 1;
    if (x->v != y->v)
        return x->v < y->v ? -1 : 1;
    return x->g < y->g ? -1 : x->g > y->g;
}

static dmc_status merge_duplicates(const dmc_alloc *alloc, const uint32_t *map, uint32_t G, const float *uv,
                                   uint32_t *corner_in, uint32_t T, dmc_error *err)
{
    dup_key *k = dmc_alloc_array(alloc, G, sizeof *k);
    uint32_t *rep = dmc_alloc_array(alloc, G, sizeof *rep), g;
    size_t c;
    if (!k || !rep) {
        dmc_free(alloc, k);
        dmc_free(alloc, rep);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for merging %u vertices", G);
    }
    for (g = 0; g < G; g++) {
        k[g].w = map[g];
        k[g].u = uv ? dmc_float_to_bits(uv[2 * (size_t)g] + 0.0f) : 0;
        k[g].v = uv ? dmc_float_to_bits(uv[2 * (size_t)g + 1] + 0.0f) : 0;
        k[g].g = g;
    }
    qsort(k, G, sizeof *k, compare_dups);
    for (g = 0; g < G; g++)
        rep[k[g].g] = g && k[g].w == k[g - 1].w && k[g].u == k[g - 1].u && k[g].v == k[g - 1].v ? rep[k[g - 1].g]
                                                                                               : k[g].g;
    for (c = 0; c < (size_t)T * 3; c++)
        corner_in[c] = rep[corner_in[c]];
    dmc_free(alloc, k);
    dmc_free(alloc, rep);
    return DMC_OK;
}

/* Quantisation of the texture coordinates: origin and step per axis. */
static void uv_range(const float *uv, uint32_t G, uint32_t bits, double *lo, double *step)
{
    uint32_t g, a;
    for (a = 0; a < 2; a++) {
        double hi = uv[a];
        lo[a] = uv[a];
        for (g = 0; g < G; g++) {
            lo[a] = fmin(lo[a], uv[2 * (size_t)g + a]);
            hi = fmax(hi, uv[2 * (size_t)g + a]);
        }
        step[a] = hi > lo[a] ? (hi - lo[a]) / (double)((1u << bits) - 1) : 1.0;
    }
}

typedef struct vmap_input {
    uint32_t V, T, G;            /* welded vertices, triangles, input vertices */
    const uint32_t *source;      /* G: decoder-order vertex of each input vertex */
    const uint32_t *dec;         /* the decoder's triangles */
    const uint32_t *corner_in;   /* the input vertex at each decoder corner */
    const float *uv;             /* 2 G or NULL */
    uint32_t bits;
    int keep_order;
    /* scratch for step 5 */
    const dmc_alloc *alloc;
    uint32_t *final_tris;        /* 3 T */
    dmc_uv_recipe *recipes;      /* G */
    int64_t *q;                  /* 2 G */
} vmap_input;

/* Writes the payload (FORMAT.md, "vmap") in the order the decoder reads
 * it; out_of (G) and order (G) are scratch. Returns the output count. */
static uint32_t encode_payload(dmc_buf *b, vmap_input *in, dmc_vmap_lists *l, uint32_t *out_of, uint32_t *order)
{
    dmc_rc_encoder rc;
    dmc_vmap_models m;
    dmc_int_model ms, mo, mu[2];
    double lo[2] = {0, 0}, step[2] = {0, 0};
    uint32_t g, w, created = 0, count;
    int64_t prev = 0;
    size_t c, head;
    if (in->uv)
        uv_range(in->uv, in->G, in->bits, lo, step);
    head = b->size;
    dmc_buf_u32(b, 0); /* the output count, patched below */
    dmc_buf_u32(b, (in->uv ? DMC_VMAP_TEXCOORDS : 0) | (in->keep_order ? DMC_VMAP_ORDER : 0));
    dmc_buf_u32(b, in->uv ? in->bits : 0);
    dmc_buf_u32(b, 0);
    dmc_buf_f64(b, lo[0]);
    dmc_buf_f64(b, lo[1]);
    dmc_buf_f64(b, step[0]);
    dmc_buf_f64(b, step[1]);
    dmc_rc_encoder_init(&rc, b);
    dmc_vmap_models_init(&m);
    dmc_int_model_init(&ms);
    dmc_int_model_init(&mo);
    dmc_int_model_init(&mu[0]);
    dmc_int_model_init(&mu[1]);
    for (g = 0; g < in->G; g++)
        out_of[g] = DMC_VMAP_NONE;
    /* 1. corners: a new output vertex, or which of the vertex's ones */
    for (c = 0; c < (size_t)in->T * 3; c++) {
        uint32_t k, gi = in->corner_in[c];
        w = in->dec[c];
        k = l->count[w];
        if (out_of[gi] == DMC_VMAP_NONE) {
            if (k)
                dmc_rc_encode_bit(&rc, &m.is_new[k < 4 ? k - 1 : 3], 1);
            out_of[gi] = created;
            order[created] = gi;
            dmc_vmap_push(l, w, created++);
        } else {
            uint32_t i = 0, o = l->head[w];
            dmc_rc_encode_bit(&rc, &m.is_new[k < 4 ? k - 1 : 3], 0);
            while (o != out_of[gi]) {
                o = l->next[o];
                i++;
            }
            if (k > 1)
                dmc_rc_encode_uint(&rc, &m.which, i);
            dmc_vmap_take(l, w, i);
        }
    }
    /* 2. coded vertices no corner uses: their first input vertex, no bits */
    for (g = 0; g < in->G; g++) {
        w = in->source[g];
        if (l->count[w] == 0) {
            out_of[g] = created;
            order[created] = g;
            dmc_vmap_push(l, w, created++);
        }
    }
    /* 3. with the order kept, the input vertices still missing */
    for (g = 0; in->keep_order && g < in->G; g++)
        if (out_of[g] == DMC_VMAP_NONE) {
            dmc_rc_encode_int(&rc, &ms, (int32_t)((int64_t)in->source[g] - prev));
            prev = in->source[g];
            out_of[g] = created;
            order[created++] = g;
        }
    count = created;
    /* 4. the input order, as differences */
    for (g = 0, prev = -1; in->keep_order && g < count; g++) {
        dmc_rc_encode_int(&rc, &mo, (int32_t)((int64_t)order[g] - prev));
        prev = order[g];
    }
    /* 5. texture coordinates in the final order, predicted from the
     * final triangles as the decoder will */
    for (c = 0; in->uv && c < (size_t)in->T * 3; c++)
        in->final_tris[c] = in->keep_order ? in->corner_in[c] : out_of[in->corner_in[c]];
    if (in->uv && dmc_vmap_uv_recipes(in->alloc, in->final_tris, in->T, count, in->recipes, NULL) != DMC_OK)
        b->failed = 1;
    for (g = 0; in->uv && !b->failed && g < count; g++) {
        uint32_t src = in->keep_order ? g : order[g], a, max = (1u << in->bits) - 1;
        for (a = 0; a < 2; a++) {
            double x = floor((in->uv[2 * (size_t)src + a] - lo[a]) / step[a] + 0.5);
            int64_t v = x < 0 ? 0 : x > max ? (int64_t)max : (int64_t)x;
            int64_t pred = dmc_vmap_uv_predict(in->recipes, in->q, g, (int)a, max);
            dmc_rc_encode_int(&rc, &mu[a], (int32_t)(v - pred));
            in->q[2 * (size_t)g + a] = v;
        }
    }
    dmc_rc_encoder_finish(&rc);
    if (!b->failed)
        dmc_store_le32(b->data + head, count);
    return count;
}

dmc_status dmc_vmap_encode(const dmc_alloc *alloc, const dmc_animation *welded, const uint32_t *new_to_old,
                           const uint8_t *conn, size_t conn_size, const dmc_vertex_map_input *vm, dmc_buf *payload,
                           dmc_error *err)
{
    uint32_t V = welded->vertex_count, T = welded->triangle_count, G = vm->vertex_count, g;
    uint32_t *old_to_new, *source, *dec, *corner_out, *out_of, *order;
    dmc_vmap_lists l;
    vmap_input in = {0, 0, 0, NULL, NULL, NULL, NULL, 0, 0, NULL, NULL, NULL, NULL};
    dmc_status st;
    old_to_new = dmc_alloc_array(alloc, V, sizeof *old_to_new);
    source = dmc_alloc_array(alloc, G, sizeof *source);
    dec = NULL; /* dmc_connectivity_decode allocates it */
    corner_out = dmc_alloc_array(alloc, (size_t)T * 3, sizeof *corner_out);
    out_of = dmc_alloc_array(alloc, G, sizeof *out_of);
    order = dmc_alloc_array(alloc, G, sizeof *order);
    l.head = dmc_alloc_array(alloc, V, sizeof *l.head);
    l.count = dmc_alloc_zeroed(alloc, V, sizeof *l.count);
    l.next = dmc_alloc_array(alloc, G, sizeof *l.next);
    in.final_tris = dmc_alloc_array(alloc, (size_t)T * 3, sizeof *in.final_tris);
    in.recipes = dmc_alloc_array(alloc, G, sizeof *in.recipes);
    in.q = dmc_alloc_array(alloc, (size_t)G * 2, sizeof *in.q);
    if (!old_to_new || !source || !corner_out || !out_of || !order || !l.head || !l.count || !l.next ||
        !in.final_tris || !in.recipes || !in.q) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for a vertex map of %u vertices", G);
        goto done;
    }
    /* the decoder's triangles, as it will decode them */
    st = dmc_connectivity_decode(alloc, conn, conn_size, V, T, &dec, NULL, err);
    if (st != DMC_OK)
        goto done;
    for (g = 0; g < V; g++)
        old_to_new[new_to_old[g]] = g;
    for (g = 0; g < G; g++)
        source[g] = old_to_new[vm->map[g]];
    for (g = 0; g < V; g++)
        l.head[g] = DMC_VMAP_NONE;
    st = match_corners(alloc, welded, old_to_new, dec, vm->triangles, corner_out, err);
    if (st == DMC_OK && !vm->keep_order)
        st = merge_duplicates(alloc, vm->map, G, vm->texcoords, corner_out, T, err);
    if (st != DMC_OK)
        goto done;
    in.V = V;
    in.T = T;
    in.G = G;
    in.source = source;
    in.dec = dec;
    in.corner_in = corner_out;
    in.uv = vm->texcoords;
    in.bits = vm->uv_bits;
    in.keep_order = vm->keep_order;
    in.alloc = alloc;
    encode_payload(payload, &in, &l, out_of, order);
    if (payload->failed)
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the vertex map");
done:
    dmc_free(alloc, old_to_new);
    dmc_free(alloc, source);
    dmc_free(alloc, dec);
    dmc_free(alloc, corner_out);
    dmc_free(alloc, out_of);
    dmc_free(alloc, order);
    dmc_free(alloc, l.head);
    dmc_free(alloc, l.count);
    dmc_free(alloc, l.next);
    dmc_free(alloc, in.final_tris);
    dmc_free(alloc, in.recipes);
    dmc_free(alloc, in.q);
    return st;
}
