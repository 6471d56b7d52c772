/*
 * vmap_enc.c - dmc_add_vertex_map: writes the vmap chunk (vmap.h,
 * docs/FORMAT.md) into an encoded file.
 *
 * The chunk is expressed in the decoder's terms (its vertex order, its
 * triangle order), so it works with or without PERM: the decoder's vertex
 * order comes from dmc_vertex_order, its triangles from decoding the file's
 * CONN chunk, and each decoded triangle is matched to the input triangle it
 * came from (the connectivity coder keeps every triangle, possibly rotated).
 */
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

/* The byte offset of the chunk after HEAD (the file was just decoded, so
 * its framing is sound): the vmap chunk goes there, so that a streaming
 * decoder has it when CONN completes the header. */
static size_t after_head_offset(const uint8_t *data)
{
    return DMC_SIGNATURE_SIZE + (size_t)dmc_load_le32(data + DMC_SIGNATURE_SIZE + 4) + DMC_CHUNK_OVERHEAD;
}

/* Reads the file up to its header: the decoder's triangles (copied). */
static dmc_status decoder_triangles(const dmc_alloc *alloc, const uint8_t *data, size_t size, uint32_t V,
                                    uint32_t T, uint32_t **out, dmc_error *err)
{
    dmc_decoder *d = NULL;
    dmc_event ev = {DMC_EVENT_NEED_DATA, 0};
    dmc_stream_info info;
    dmc_vertex_map existing;
    dmc_status st = dmc_decoder_create(&alloc->a, &d, err);
    *out = NULL;
    if (st == DMC_OK)
        st = dmc_decoder_push(d, data, size, err);
    dmc_decoder_finish(d);
    while (st == DMC_OK && ev.type != DMC_EVENT_HEADER) {
        st = dmc_decoder_next(d, &ev, err);
        if (st == DMC_OK && (ev.type == DMC_EVENT_END || ev.type == DMC_EVENT_NEED_DATA))
            st = dmc_fail(err, DMC_ERROR_FORMAT, "dmc_add_vertex_map: the file has no header");
    }
    if (st == DMC_OK) {
        dmc_decoder_info(d, &info);
        if (info.vertex_count != V || info.triangle_count != T)
            st = dmc_fail(err, DMC_ERROR_MISMATCH,
                          "dmc_add_vertex_map: the file has %u vertices and %u triangles, the welded animation %u and %u",
                          info.vertex_count, info.triangle_count, V, T);
        else if (dmc_decoder_vertex_map(d, &existing) == DMC_OK)
            st = dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_add_vertex_map: the file already has a vertex map");
    }
    if (st == DMC_OK) {
        *out = dmc_alloc_array(alloc, (size_t)T * 3 + 1, sizeof(uint32_t));
        if (!*out)
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %u triangles", T);
        else
            memcpy(*out, dmc_decoder_triangles(d), (size_t)T * 3 * sizeof(uint32_t));
    }
    dmc_decoder_destroy(d);
    return st;
}

static dmc_status check_inputs(const dmc_animation *welded, const uint32_t *map, uint32_t G,
                               const uint32_t *out_tris, const float *uv, dmc_error *err)
{
    uint32_t V = welded->vertex_count, g;
    size_t i;
    for (g = 0; g < G; g++)
        if (map[g] >= V)
            return dmc_fail(err, DMC_ERROR_MISMATCH, "vertex map: output vertex %u maps to %u of %u", g, map[g], V);
    for (i = 0; i < (size_t)welded->triangle_count * 3; i++)
        if (out_tris[i] >= G || map[out_tris[i]] != welded->triangles[i])
            return dmc_fail(err, DMC_ERROR_MISMATCH,
                            "vertex map: corner %zu of the output triangles is not the welded triangles' corner", i);
    for (i = 0; uv && i < (size_t)G * 2; i++)
        if (!isfinite(uv[i]))
            return dmc_fail(err, DMC_ERROR_BAD_DATA, "vertex map: texture coordinate of vertex %zu is not finite", i / 2);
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

dmc_status dmc_add_vertex_map(const uint8_t *data, size_t size, const dmc_animation *welded, const uint32_t *map,
                              uint32_t G, const uint32_t *out_tris, const float *uv, uint32_t bits, int keep_order,
                              const dmc_allocator *allocator, uint8_t **out, size_t *out_size, dmc_error *err)
{
    dmc_alloc alloc;
    uint32_t V, T, g, *new_to_old = NULL, *old_to_new = NULL, *source = NULL, *dec = NULL, *corner_out = NULL;
    uint32_t *out_of = NULL, *order = NULL;
    dmc_vmap_lists l = {NULL, NULL, NULL};
    vmap_input in = {0, 0, 0, NULL, NULL, NULL, NULL, 0, 0, NULL, NULL, NULL, NULL};
    dmc_buf payload, file;
    dmc_status st;
    size_t off;
    if (!out || !out_size)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_add_vertex_map: out is NULL");
    *out = NULL;
    *out_size = 0;
    if (!data || !welded || !map || !out_tris || !welded->triangle_count ||
        G < welded->vertex_count || G > DMC_MAX_VERTICES || (uv && (bits < 1 || bits > DMC_VMAP_MAX_UV_BITS)))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "dmc_add_vertex_map: NULL argument, %u output vertices for %u welded, or uv_bits %u not 1..%d",
                        G, welded ? welded->vertex_count : 0, bits, DMC_VMAP_MAX_UV_BITS);
    dmc_alloc_init(&alloc, allocator);
    V = welded->vertex_count;
    T = welded->triangle_count;
    dmc_buf_init(&payload, &alloc);
    dmc_buf_init(&file, &alloc);
    st = check_inputs(welded, map, G, out_tris, uv, err);
    if (st == DMC_OK)
        st = decoder_triangles(&alloc, data, size, V, T, &dec, err);
    if (st != DMC_OK)
        goto done;
    new_to_old = dmc_alloc_array(&alloc, V, sizeof *new_to_old);
    old_to_new = dmc_alloc_array(&alloc, V, sizeof *old_to_new);
    source = dmc_alloc_array(&alloc, G, sizeof *source);
    corner_out = dmc_alloc_array(&alloc, (size_t)T * 3, sizeof *corner_out);
    out_of = dmc_alloc_array(&alloc, G, sizeof *out_of);
    order = dmc_alloc_array(&alloc, G, sizeof *order);
    l.head = dmc_alloc_array(&alloc, V, sizeof *l.head);
    l.count = dmc_alloc_zeroed(&alloc, V, sizeof *l.count);
    l.next = dmc_alloc_array(&alloc, G, sizeof *l.next);
    in.final_tris = dmc_alloc_array(&alloc, (size_t)T * 3, sizeof *in.final_tris);
    in.recipes = dmc_alloc_array(&alloc, G, sizeof *in.recipes);
    in.q = dmc_alloc_array(&alloc, (size_t)G * 2, sizeof *in.q);
    if (!new_to_old || !old_to_new || !source || !corner_out || !out_of || !order || !l.head || !l.count || !l.next ||
        !in.final_tris || !in.recipes || !in.q) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for a vertex map of %u vertices", G);
        goto done;
    }
    st = dmc_vertex_order(welded, allocator, new_to_old, err);
    if (st != DMC_OK)
        goto done;
    for (g = 0; g < V; g++)
        old_to_new[new_to_old[g]] = g;
    for (g = 0; g < G; g++)
        source[g] = old_to_new[map[g]];
    for (g = 0; g < V; g++)
        l.head[g] = DMC_VMAP_NONE;
    st = match_corners(&alloc, welded, old_to_new, dec, out_tris, corner_out, err);
    if (st == DMC_OK && !keep_order)
        st = merge_duplicates(&alloc, map, G, uv, corner_out, T, err);
    if (st != DMC_OK)
        goto done;
    in.V = V;
    in.T = T;
    in.G = G;
    in.source = source;
    in.dec = dec;
    in.corner_in = corner_out;
    in.uv = uv;
    in.bits = bits;
    in.keep_order = keep_order;
    in.alloc = &alloc;
    encode_payload(&payload, &in, &l, out_of, order);
    off = after_head_offset(data);
    if (payload.failed || !dmc_buf_reserve(&file, size + payload.size + DMC_CHUNK_OVERHEAD)) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the file with its vertex map");
        goto done;
    }
    dmc_buf_put(&file, data, off);
    dmc_write_chunk(&file, DMC_TAG_VMAP, payload.data, payload.size);
    dmc_buf_put(&file, data + off, size - off);
    if (file.failed) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the file with its vertex map");
        goto done;
    }
    *out = file.data;
    *out_size = file.size;
    file.data = NULL;
done:
    dmc_buf_free(&payload);
    dmc_buf_free(&file);
    dmc_free(&alloc, new_to_old);
    dmc_free(&alloc, old_to_new);
    dmc_free(&alloc, source);
    dmc_free(&alloc, dec);
    dmc_free(&alloc, corner_out);
    dmc_free(&alloc, out_of);
    dmc_free(&alloc, order);
    dmc_free(&alloc, l.head);
    dmc_free(&alloc, l.count);
    dmc_free(&alloc, l.next);
    dmc_free(&alloc, in.final_tris);
    dmc_free(&alloc, in.recipes);
    dmc_free(&alloc, in.q);
    return st;
}
