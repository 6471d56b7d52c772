/*
 * vmap.c - decoding the optional vmap chunk (vmap.h, docs/FORMAT.md).
 * Hostile input: counts are checked against the payload's length before
 * anything is allocated, every decoded value against its range.
 */
#include "container.h"
#include "vmap.h"

#include <math.h>

#define VALUES_PER_BYTE 2048u /* as decoder.c: a decision costs more than 1/190 bit */

void dmc_vmap_models_init(dmc_vmap_models *m)
{
    int i;
    for (i = 0; i < 4; i++)
        m->is_new[i] = DMC_PROB_INIT;
    dmc_int_model_init(&m->which);
}

uint32_t dmc_vmap_take(dmc_vmap_lists *l, uint32_t w, uint32_t i)
{
    uint32_t g = l->head[w], prev = DMC_VMAP_NONE;
    while (i--) {
        prev = g;
        g = l->next[g];
    }
    if (prev != DMC_VMAP_NONE) { /* move to front */
        l->next[prev] = l->next[g];
        l->next[g] = l->head[w];
        l->head[w] = g;
    }
    return g;
}

void dmc_vmap_push(dmc_vmap_lists *l, uint32_t w, uint32_t g)
{
    l->next[g] = l->head[w];
    l->head[w] = g;
    l->count[w]++;
}

void dmc_vmap_free(const dmc_alloc *alloc, dmc_vmap *m)
{
    dmc_free(alloc, m->source);
    dmc_free(alloc, m->triangles);
    dmc_free(alloc, m->texcoords);
    memset(m, 0, sizeof *m);
}

/* ---- texture coordinate prediction (shared with the encoder) ---- */

typedef struct dir_edge {
    uint32_t from, to, tri, third;
} dir_edge;

/* Stable counting sort of n edges from `in` to `out` by their origin
 * (from) or their end (to), every one below G; cnt has G + 1 entries. */
static void sort_edges_by(const dir_edge *in, dir_edge *out, size_t n, uint32_t *cnt, uint32_t G, int by_from)
{
    size_t c;
    uint32_t g, sum = 0;
    for (g = 0; g <= G; g++)
        cnt[g] = 0;
    for (c = 0; c < n; c++)
        cnt[by_from ? in[c].from : in[c].to]++;
    for (g = 0; g <= G; g++) {
        uint32_t t = cnt[g];
        cnt[g] = sum;
        sum += t;
    }
    for (c = 0; c < n; c++)
        out[cnt[by_from ? in[c].from : in[c].to]++] = in[c];
}

#define UV_EDGE_LIMIT 16 /* triangles looked at per edge, so that hostile meshes stay linear */

dmc_status dmc_vmap_uv_recipes(const dmc_alloc *alloc, const uint32_t *tris, uint32_t T, uint32_t G,
                               dmc_uv_recipe *out, dmc_error *err)
{
    size_t n = (size_t)T * 3, c;
    dir_edge *e = dmc_alloc_array(alloc, n + 1, sizeof *e), *by_to = dmc_alloc_array(alloc, n + 1, sizeof *by_to);
    uint32_t *cnt = dmc_alloc_array(alloc, (size_t)G + 1, sizeof *cnt);
    uint32_t g;
    if (!e || !by_to || !cnt) {
        dmc_free(alloc, e);
        dmc_free(alloc, by_to);
        dmc_free(alloc, cnt);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %u triangles' edges", T);
    }
    for (g = 0; g < G; g++)
        out[g].kind = UINT32_MAX; /* no creating corner yet */
    for (c = 0; c < n; c++) {
        uint32_t t = (uint32_t)(c / 3), k = (uint32_t)(c % 3);
        e[c].from = tris[c];
        e[c].to = tris[3 * (size_t)t + (k + 1) % 3];
        e[c].third = tris[3 * (size_t)t + (k + 2) % 3];
        e[c].tri = t;
    }
    /* by (from, to, tri): the corners come in triangle order and each
     * counting pass is stable, so sorting by `to` and then by `from` is
     * that order (equal keys are equal edges, so any sort gives the same
     * array); linear, and no libc qsort in the WebAssembly modules */
    sort_edges_by(e, by_to, n, cnt, G, 0);
    sort_edges_by(by_to, e, n, cnt, G, 1);
    dmc_free(alloc, by_to);
    dmc_free(alloc, cnt);
    for (c = 0; c < n; c++) {
        uint32_t v = tris[c], t = (uint32_t)(c / 3), k = (uint32_t)(c % 3), u, w;
        dmc_uv_recipe *r = &out[v];
        if (r->kind != UINT32_MAX)
            continue; /* not the vertex's first corner */
        u = tris[3 * (size_t)t + (k + 1) % 3];
        w = tris[3 * (size_t)t + (k + 2) % 3];
        r->a = r->b = r->c = 0;
        if (u < v && w < v) {
            /* the triangle across edge u -> w runs w -> u */
            size_t lo = 0, hi = n, i, seen = 0;
            while (lo < hi) {
                size_t mid = lo + (hi - lo) / 2;
                if (e[mid].from < w || (e[mid].from == w && e[mid].to < u))
                    lo = mid + 1;
                else
                    hi = mid;
            }
            r->kind = DMC_UV_MIDPOINT;
            r->a = u;
            r->b = w;
            for (i = lo; i < n && e[i].from == w && e[i].to == u && seen < UV_EDGE_LIMIT; i++, seen++)
                if (e[i].tri != t && e[i].third < v) {
                    r->kind = DMC_UV_PARALLELOGRAM;
                    r->c = e[i].third;
                    break;
                }
        } else if (u < v || w < v) {
            r->kind = DMC_UV_COPY;
            r->a = u < v ? u : w;
        } else {
            r->kind = DMC_UV_PREVIOUS;
        }
    }
    for (g = 0; g < G; g++)
        if (out[g].kind == UINT32_MAX)
            out[g].kind = DMC_UV_PREVIOUS; /* no triangle uses it */
    dmc_free(alloc, e);
    return DMC_OK;
}

int64_t dmc_vmap_uv_predict(const dmc_uv_recipe *r, const int64_t *q, uint32_t g, int axis, int64_t max)
{
    int64_t p;
    switch (r[g].kind) {
    case DMC_UV_COPY: return q[2 * (size_t)r[g].a + axis];
    case DMC_UV_MIDPOINT: return (q[2 * (size_t)r[g].a + axis] + q[2 * (size_t)r[g].b + axis]) / 2;
    case DMC_UV_PARALLELOGRAM:
        p = q[2 * (size_t)r[g].a + axis] + q[2 * (size_t)r[g].b + axis] - q[2 * (size_t)r[g].c + axis];
        return p < 0 ? 0 : p > max ? max : p; /* clamped to the range */
    default: return g ? q[2 * (size_t)(g - 1) + axis] : 0;
    }
}

typedef struct vmap_header {
    uint32_t G, flags, bits;
    double origin[2], step[2];
} vmap_header;

static dmc_status parse_header(const uint8_t *p, size_t n, uint32_t V, vmap_header *h, dmc_error *err)
{
    dmc_reader r;
    uint32_t reserved;
    size_t coded;
    if (n < DMC_VMAP_FIXED_SIZE)
        return dmc_fail(err, DMC_ERROR_FORMAT, "vmap: %zu bytes, shorter than its fixed part", n);
    dmc_reader_init(&r, p, n);
    h->G = dmc_read_u32(&r);
    h->flags = dmc_read_u32(&r);
    h->bits = dmc_read_u32(&r);
    reserved = dmc_read_u32(&r);
    h->origin[0] = dmc_read_f64(&r);
    h->origin[1] = dmc_read_f64(&r);
    h->step[0] = dmc_read_f64(&r);
    h->step[1] = dmc_read_f64(&r);
    coded = n - DMC_VMAP_FIXED_SIZE;
    if ((h->flags & ~(DMC_VMAP_TEXCOORDS | DMC_VMAP_ORDER)) || reserved)
        return dmc_fail(err, DMC_ERROR_FORMAT, "vmap: reserved flags or field set");
    if (h->G < V || h->G > DMC_MAX_VERTICES)
        return dmc_fail(err, DMC_ERROR_FORMAT, "vmap: %u output vertices for %u coded ones (must be %u..%u)", h->G,
                        V, V, DMC_MAX_VERTICES);
    if (h->flags & DMC_VMAP_TEXCOORDS) {
        if (h->bits < 1 || h->bits > DMC_VMAP_MAX_UV_BITS || !isfinite(h->origin[0]) || !isfinite(h->origin[1]) ||
            !isfinite(h->step[0]) || !isfinite(h->step[1]) || !(h->step[0] > 0) || !(h->step[1] > 0))
            return dmc_fail(err, DMC_ERROR_FORMAT,
                            "vmap: texture coordinate quantisation (%u bits, steps %g %g) is invalid", h->bits,
                            h->step[0], h->step[1]);
    } else if (h->bits || h->origin[0] != 0 || h->origin[1] != 0 || h->step[0] != 0 || h->step[1] != 0) {
        return dmc_fail(err, DMC_ERROR_FORMAT, "vmap: quantisation fields set without texture coordinates");
    }
    /* output vertices beyond the coded ones each cost at least a decision */
    if ((uint64_t)(h->G - V) > (uint64_t)VALUES_PER_BYTE * (coded + 16))
        return dmc_fail(err, DMC_ERROR_FORMAT, "vmap: %u output vertices cannot fit in %zu bytes", h->G, coded);
    return DMC_OK;
}

/* Steps 1-3 of FORMAT.md: corners, vertices no corner uses, extra ones. */
static dmc_status decode_vertices(dmc_rc_decoder *rc, uint32_t V, const uint32_t *tris, uint32_t T,
                                  dmc_vmap_lists *l, dmc_vmap *out, dmc_error *err)
{
    dmc_vmap_models m;
    dmc_int_model ms;
    uint32_t G = out->count, created = 0, w;
    int64_t prev = 0;
    size_t c;
    dmc_vmap_models_init(&m);
    dmc_int_model_init(&ms);
    for (c = 0; c < (size_t)T * 3 && !rc->error; c++) {
        uint32_t k;
        w = tris[c];
        k = l->count[w];
        if (k == 0 || dmc_rc_decode_bit(rc, &m.is_new[k < 4 ? k - 1 : 3])) {
            if (created == G)
                return dmc_fail(err, DMC_ERROR_FORMAT, "vmap: the corners create more than %u output vertices", G);
            out->source[created] = w;
            dmc_vmap_push(l, w, created);
            out->triangles[c] = created++;
        } else {
            uint32_t i = k > 1 ? dmc_rc_decode_uint(rc, &m.which) : 0;
            if (i >= k)
                return dmc_fail(err, DMC_ERROR_FORMAT, "vmap: corner %zu chooses output vertex %u of %u", c, i, k);
            out->triangles[c] = dmc_vmap_take(l, w, i);
        }
    }
    for (w = 0; w < V && !rc->error; w++)
        if (l->count[w] == 0) {
            /* a vertex no triangle uses: its one output vertex */
            if (created == G)
                return dmc_fail(err, DMC_ERROR_FORMAT, "vmap: %u output vertices cannot cover the %u coded ones", G, V);
            out->source[created] = w;
            dmc_vmap_push(l, w, created++);
        }
    for (; created < G && !rc->error; created++) {
        int64_t s = prev + dmc_rc_decode_int(rc, &ms);
        if (s < 0 || s >= (int64_t)V)
            return dmc_fail(err, DMC_ERROR_FORMAT, "vmap: extra output vertex %u maps to vertex %lld of %u", created,
                            (long long)s, V);
        out->source[created] = (uint32_t)s;
        prev = s;
    }
    return rc->error ? dmc_fail(err, DMC_ERROR_FORMAT, "vmap: the coded data ends early") : DMC_OK;
}

/* Step 4: the input order, then everything is moved into it. */
static dmc_status decode_order(const dmc_alloc *alloc, dmc_rc_decoder *rc, uint32_t T, dmc_vmap *out,
                               uint32_t *orig, dmc_error *err)
{
    dmc_int_model m;
    uint32_t G = out->count, g;
    int64_t prev = -1;
    unsigned char *seen = dmc_alloc_zeroed(alloc, G, 1);
    uint32_t *moved = dmc_alloc_array(alloc, G, sizeof *moved);
    size_t c;
    dmc_status st = DMC_OK;
    if (!seen || !moved) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the vertex map's order");
        goto done;
    }
    dmc_int_model_init(&m);
    for (g = 0; g < G && !rc->error; g++) {
        int64_t v = prev + dmc_rc_decode_int(rc, &m);
        if (v < 0 || v >= (int64_t)G || seen[v]) {
            st = dmc_fail(err, DMC_ERROR_FORMAT, "vmap: the order is not a permutation of the %u output vertices", G);
            goto done;
        }
        seen[v] = 1;
        orig[g] = (uint32_t)v;
        prev = v;
    }
    if (rc->error) {
        st = dmc_fail(err, DMC_ERROR_FORMAT, "vmap: the coded data ends early");
        goto done;
    }
    for (g = 0; g < G; g++)
        moved[orig[g]] = out->source[g];
    memcpy(out->source, moved, (size_t)G * sizeof *moved);
    for (c = 0; c < (size_t)T * 3; c++)
        out->triangles[c] = orig[out->triangles[c]];
    out->ordered = 1;
done:
    dmc_free(alloc, seen);
    dmc_free(alloc, moved);
    return st;
}

dmc_status dmc_vmap_decode(const dmc_alloc *alloc, const uint8_t *p, size_t n, uint32_t V, const uint32_t *tris,
                           uint32_t T, dmc_vmap *out, dmc_error *err)
{
    vmap_header h = {0, 0, 0, {0, 0}, {0, 0}};
    dmc_rc_decoder rc;
    dmc_vmap_lists l = {NULL, NULL, NULL};
    uint32_t g, *orig = NULL;
    int64_t *q = NULL;
    dmc_uv_recipe *recipes = NULL;
    dmc_int_model mu[2];
    dmc_status st;
    memset(out, 0, sizeof *out);
    st = parse_header(p, n, V, &h, err);
    if (st != DMC_OK)
        return st;
    out->count = h.G;
    out->source = dmc_alloc_array(alloc, h.G, sizeof(uint32_t));
    out->triangles = dmc_alloc_array(alloc, (size_t)T * 3 + 1, sizeof(uint32_t));
    l.head = dmc_alloc_array(alloc, V, sizeof(uint32_t));
    l.count = dmc_alloc_zeroed(alloc, V, sizeof(uint32_t));
    l.next = dmc_alloc_array(alloc, h.G, sizeof(uint32_t));
    if (h.flags & DMC_VMAP_TEXCOORDS)
        out->texcoords = dmc_alloc_array(alloc, (size_t)h.G * 2, sizeof(float));
    if (h.flags & DMC_VMAP_ORDER)
        orig = dmc_alloc_array(alloc, h.G, sizeof *orig);
    if (!out->source || !out->triangles || !l.head || !l.count || !l.next ||
        ((h.flags & DMC_VMAP_TEXCOORDS) && !out->texcoords) || ((h.flags & DMC_VMAP_ORDER) && !orig)) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for a vertex map of %u vertices", h.G);
        goto done;
    }
    for (g = 0; g < V; g++)
        l.head[g] = DMC_VMAP_NONE;
    dmc_rc_decoder_init(&rc, p + DMC_VMAP_FIXED_SIZE, n - DMC_VMAP_FIXED_SIZE);
    st = decode_vertices(&rc, V, tris, T, &l, out, err);
    if (st == DMC_OK && orig)
        st = decode_order(alloc, &rc, T, out, orig, err);
    /* step 5: texture coordinates (in the final order), predicted */
    if (st == DMC_OK && out->texcoords) {
        recipes = dmc_alloc_array(alloc, h.G, sizeof *recipes);
        q = dmc_alloc_array(alloc, (size_t)h.G * 2, sizeof *q);
        if (!recipes || !q)
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %u texture coordinates", h.G);
        else
            st = dmc_vmap_uv_recipes(alloc, out->triangles, T, h.G, recipes, err);
    }
    dmc_int_model_init(&mu[0]);
    dmc_int_model_init(&mu[1]);
    for (g = 0; st == DMC_OK && out->texcoords && g < h.G; g++) {
        int a;
        int64_t max = ((int64_t)1 << h.bits) - 1;
        for (a = 0; a < 2; a++) {
            int64_t v = dmc_vmap_uv_predict(recipes, q, g, a, max) + dmc_rc_decode_int(&rc, &mu[a]);
            if (v < 0 || v > max) {
                st = dmc_fail(err, DMC_ERROR_FORMAT, "vmap: texture coordinate %u is outside its %u-bit range", g,
                              h.bits);
                break;
            }
            q[2 * (size_t)g + a] = v;
            out->texcoords[2 * (size_t)g + a] = (float)(h.origin[a] + (double)v * h.step[a]);
        }
        if (rc.error)
            st = dmc_fail(err, DMC_ERROR_FORMAT, "vmap: the coded data ends early");
    }
done:
    dmc_free(alloc, l.head);
    dmc_free(alloc, l.count);
    dmc_free(alloc, l.next);
    dmc_free(alloc, orig);
    dmc_free(alloc, q);
    dmc_free(alloc, recipes);
    if (st != DMC_OK)
        dmc_vmap_free(alloc, out);
    return st;
}
