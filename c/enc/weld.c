/*
 * weld.c - dmc_weld: vertices that stay together in every frame become one.
 *
 * Exporters split a vertex wherever its UV or normal differs (glTF keeps one
 * index per attribute tuple); the codec needs the surface those copies
 * belong to, or the Laplacian sees cracks along every seam. The copies are
 * not always bit-equal: an exporter may round their skin weights
 * differently (0.01582682 on one side of a seam, 0.0158268 on the other),
 * so after skinning they differ by a rounding in some frames. With a
 * tolerance, vertices within it of a welded vertex in every frame join it;
 * with tolerance 0 equality is bit for bit (after -0 == 0).
 *
 * Tolerant welding, deterministic and about O(n log n):
 * - vertices are taken in input order; the first of each welded vertex is
 *   its representative and gives its positions (so no vertex moves by more
 *   than the tolerance, and a representative not at all);
 * - a vertex joins the lowest-numbered representative that is within the
 *   tolerance of it in every frame, found through a grid on frame 0 of
 *   cell = tolerance (a match is in one of the 27 cells around it); a
 *   cell takes at most WELD_CELL_REPS representatives (more distinct
 *   vertices within a tolerance of each other are kept apart, which bounds
 *   the work on hostile input);
 * - comparing with the representative only (not with whoever joined it)
 *   keeps a welded vertex within one tolerance of everything in it: a
 *   chain of close vertices does not collapse;
 * - vertices equal bit for bit to an earlier one always go where it went,
 *   so tolerant welding joins at least what exact welding joins;
 * - otherwise two corners of one triangle are never welded: the tolerance
 *   never collapses an edge of the mesh, however short.
 */
#include "internal.h"
#include "dmc_io.h"

#include <math.h>
#include <stdlib.h>

/* representatives a grid cell takes (see above) */
#define WELD_CELL_REPS 16

static uint32_t bits(float x)
{
    return x == 0.0f ? 0u : dmc_float_to_bits(x); /* -0 and +0 weld */
}

/* A hash of the whole trajectory of vertex v (positions of every frame). */
static uint64_t trajectory_hash(const float *pos, uint32_t V, uint32_t F, uint32_t v)
{
    uint64_t h = 1469598103934665603ull;
    uint32_t f, a;
    for (f = 0; f < F; f++)
        for (a = 0; a < 3; a++) {
            h ^= bits(pos[((size_t)f * V + v) * 3 + a]);
            h *= 1099511628211ull;
            h ^= h >> 29;
        }
    return h;
}

static int same_trajectory(const float *pos, uint32_t V, uint32_t F, uint32_t u, uint32_t v)
{
    uint32_t f, a;
    for (f = 0; f < F; f++)
        for (a = 0; a < 3; a++)
            if (bits(pos[((size_t)f * V + u) * 3 + a]) != bits(pos[((size_t)f * V + v) * 3 + a]))
                return 0;
    return 1;
}

/* Within distance tol (Euclidean) of each other in every frame. */
static int close_trajectory(const float *pos, uint32_t V, uint32_t F, uint32_t u, uint32_t v, double tol2)
{
    uint32_t f;
    for (f = 0; f < F; f++) {
        const float *p = pos + ((size_t)f * V + u) * 3, *q = pos + ((size_t)f * V + v) * 3;
        double dx = (double)p[0] - q[0], dy = (double)p[1] - q[1], dz = (double)p[2] - q[2];
        if (dx * dx + dy * dy + dz * dz > tol2)
            return 0;
    }
    return 1;
}

/* Bit-exact welding: map, the count W and the first input vertex of each
 * welded vertex. */
static dmc_status weld_exact(const dmc_alloc *alloc, const dmc_animation *in, uint32_t *map, uint32_t *first,
                             uint32_t *W_out, dmc_error *err)
{
    uint32_t V = in->vertex_count, F = in->frame_count, W = 0, v;
    size_t cap, mask, i;
    uint64_t *hashes;
    uint32_t *table;
    for (cap = 16; cap < 2 * (size_t)V; cap *= 2)
        ;
    mask = cap - 1;
    hashes = dmc_alloc_array(alloc, V, sizeof *hashes);
    table = dmc_alloc_zeroed(alloc, cap, sizeof *table); /* open addressing: welded index + 1, 0 = empty */
    if (!hashes || !table) {
        dmc_free(alloc, hashes);
        dmc_free(alloc, table);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for welding %u vertices", V);
    }
    for (v = 0; v < V; v++) {
        uint64_t h = trajectory_hash(in->positions, V, F, v);
        hashes[v] = h;
        for (i = (size_t)h & mask;; i = (i + 1) & mask) {
            uint32_t w = table[i];
            if (w == 0) {
                table[i] = ++W;
                first[W - 1] = v;
                map[v] = W - 1;
                break;
            }
            if (hashes[first[w - 1]] == h && same_trajectory(in->positions, V, F, first[w - 1], v)) {
                map[v] = w - 1;
                break;
            }
        }
    }
    dmc_free(alloc, hashes);
    dmc_free(alloc, table);
    *W_out = W;
    return DMC_OK;
}

/* A grid cell of the tolerant weld: its representatives (welded indices,
 * in increasing order) as a list through weld_grid.next; its coordinates
 * are those of its first representative's frame-0 position. */
typedef struct weld_cell {
    uint32_t head, tail, count;
} weld_cell;

typedef struct weld_grid {
    uint32_t *slots;   /* open addressing: cell index + 1, 0 = empty */
    weld_cell *cells;
    uint32_t *next;    /* per welded vertex: the next representative of its cell */
    uint32_t cell_count;
    size_t mask;
    double size;
    const float *pos;  /* frame 0 */
    const uint32_t *first;
} weld_grid;

static uint64_t cell_hash(const int64_t *k)
{
    uint64_t h = (uint64_t)k[0] * 0x9E3779B97F4A7C15ull;
    h ^= (uint64_t)k[1] * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
    h ^= (uint64_t)k[2] * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
    return h ^ (h >> 31);
}

static void cell_of(const float *p, double cell, int64_t *k)
{
    int a;
    for (a = 0; a < 3; a++) {
        double q = floor((double)p[a] / cell);
        /* far beyond any real tolerance cell: clamped (the key only has to
         * put close points in neighbouring cells) */
        if (q > 4e15)
            q = 4e15;
        if (q < -4e15)
            q = -4e15;
        k[a] = (int64_t)q;
    }
}

/* The slot of cell k in the grid: holding it, or the empty one where it
 * would go. */
static size_t find_cell(const weld_grid *g, const int64_t *k)
{
    size_t i;
    for (i = (size_t)cell_hash(k) & g->mask;; i = (i + 1) & g->mask) {
        int64_t o[3];
        if (!g->slots[i])
            return i;
        cell_of(g->pos + 3 * (size_t)g->first[g->cells[g->slots[i] - 1].head], g->size, o);
        if (o[0] == k[0] && o[1] == k[1] && o[2] == k[2])
            return i;
    }
}

static int compare_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : x > y;
}

static dmc_status weld_tolerant(const dmc_alloc *alloc, const dmc_animation *in, double tol, uint32_t *map,
                                uint32_t *first, uint32_t *W_out, dmc_error *err)
{
    uint32_t V = in->vertex_count, F = in->frame_count, T = in->triangle_count, W = 0, v, t;
    const float *pos = in->positions;
    size_t cap, mask, n3 = (size_t)T * 3, i;
    weld_grid g;
    uint64_t *hashes = NULL;
    uint32_t *exact = NULL, *start = NULL, *incident = NULL, cand[27 * WELD_CELL_REPS];
    double tol2 = tol * tol;
    dmc_status st = DMC_OK;
    for (cap = 16; cap < 2 * (size_t)V; cap *= 2)
        ;
    mask = cap - 1;
    memset(&g, 0, sizeof g);
    g.mask = mask;
    g.size = tol;
    g.pos = pos;
    g.first = first;
    g.slots = dmc_alloc_zeroed(alloc, cap, sizeof *g.slots);
    g.cells = dmc_alloc_array(alloc, V, sizeof *g.cells);
    g.next = dmc_alloc_array(alloc, V, sizeof *g.next);
    hashes = dmc_alloc_array(alloc, V, sizeof *hashes);
    exact = dmc_alloc_zeroed(alloc, cap, sizeof *exact); /* first vertex of each trajectory + 1, 0 = empty */
    /* the triangles of each vertex (CSR): corners of one triangle stay apart */
    start = dmc_alloc_zeroed(alloc, (size_t)V + 1, sizeof *start);
    incident = dmc_alloc_array(alloc, n3, sizeof *incident);
    if (!g.slots || !g.cells || !g.next || !hashes || !exact || !start || !incident) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for welding %u vertices", V);
        goto done;
    }
    for (i = 0; i < n3; i++)
        start[in->triangles[i] + 1]++;
    for (v = 0; v < V; v++)
        start[v + 1] += start[v];
    for (t = 0; t < T; t++) {
        int c;
        for (c = 0; c < 3; c++) {
            uint32_t u = in->triangles[3 * (size_t)t + c];
            incident[start[u]++] = t;
        }
    }
    for (v = V; v > 0; v--) /* start[v] was advanced to the end of v's run: shift back */
        start[v] = start[v - 1];
    start[0] = 0;

    for (v = 0; v < V; v++) {
        int64_t k[3], nk[3];
        uint32_t nc = 0, j, joined = UINT32_MAX;
        int dx, dy, dz;
        size_t slot;
        uint64_t h = trajectory_hash(pos, V, F, v);
        /* an exact copy of an earlier vertex goes where that one went */
        hashes[v] = h;
        for (i = (size_t)h & mask;; i = (i + 1) & mask) {
            uint32_t u = exact[i];
            if (u == 0) {
                exact[i] = v + 1;
                break;
            }
            if (hashes[u - 1] == h && same_trajectory(pos, V, F, u - 1, v)) {
                joined = map[u - 1];
                break;
            }
        }
        if (joined != UINT32_MAX) {
            map[v] = joined;
            continue;
        }
        /* else the lowest representative within tol in every frame, among
         * those of the 27 cells around v's in frame 0 */
        cell_of(pos + 3 * (size_t)v, tol, k);
        for (dx = -1; dx <= 1; dx++)
            for (dy = -1; dy <= 1; dy++)
                for (dz = -1; dz <= 1; dz++) {
                    size_t s;
                    nk[0] = k[0] + dx;
                    nk[1] = k[1] + dy;
                    nk[2] = k[2] + dz;
                    s = find_cell(&g, nk);
                    if (g.slots[s]) {
                        const weld_cell *c = &g.cells[g.slots[s] - 1];
                        uint32_t w = c->head;
                        for (j = 0; j < c->count; j++, w = g.next[w])
                            cand[nc++] = w;
                    }
                }
        qsort(cand, nc, sizeof *cand, compare_u32);
        for (j = 0; j < nc && joined == UINT32_MAX; j++) {
            uint32_t w = cand[j], a, ok = 1;
            if (!close_trajectory(pos, V, F, first[w], v, tol2))
                continue;
            /* no corner of v's triangles already welded may be in w */
            for (a = start[v]; a < start[v + 1] && ok; a++) {
                const uint32_t *tri = in->triangles + 3 * (size_t)incident[a];
                int c;
                for (c = 0; c < 3; c++)
                    if (tri[c] < v && map[tri[c]] == w)
                        ok = 0;
            }
            if (ok)
                joined = w;
        }
        if (joined != UINT32_MAX) {
            map[v] = joined;
            continue;
        }
        /* a new welded vertex, v its representative */
        first[W] = v;
        map[v] = W;
        slot = find_cell(&g, k);
        if (!g.slots[slot]) {
            weld_cell *c = &g.cells[g.cell_count];
            c->head = c->tail = W;
            c->count = 1;
            g.slots[slot] = ++g.cell_count;
        } else {
            weld_cell *c = &g.cells[g.slots[slot] - 1];
            if (c->count < WELD_CELL_REPS) {
                g.next[c->tail] = W;
                c->tail = W;
                c->count++;
            }
        }
        W++;
    }
    *W_out = W;
done:
    dmc_free(alloc, g.slots);
    dmc_free(alloc, g.cells);
    dmc_free(alloc, g.next);
    dmc_free(alloc, hashes);
    dmc_free(alloc, exact);
    dmc_free(alloc, start);
    dmc_free(alloc, incident);
    return st;
}

dmc_status dmc_weld(const dmc_animation *in, double tolerance, const dmc_allocator *allocator,
                    dmc_animation **welded, uint32_t *map, dmc_error *err)
{
    dmc_alloc alloc;
    uint32_t V, F, W = 0, v, f;
    size_t i;
    uint32_t *first = NULL, *tris = NULL;
    dmc_animation *out = NULL;
    dmc_status st = DMC_OK;
    double tol = 0.0;
    if (!welded)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_weld: welded is NULL");
    *welded = NULL;
    if (!in || !map)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_weld: NULL argument");
    if (!(tolerance >= 0.0 && tolerance <= DMC_WELD_TOLERANCE_MAX))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_weld: tolerance %g is not in 0..%g", tolerance,
                        DMC_WELD_TOLERANCE_MAX);
    dmc_alloc_init(&alloc, allocator);
    V = in->vertex_count;
    F = in->frame_count;
    if (tolerance > 0.0) {
        /* the tolerance is a fraction of the diagonal of the box that holds
         * every frame */
        double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}, d2 = 0;
        size_t n = (size_t)V * F;
        int a;
        for (i = 0; i < n; i++)
            for (a = 0; a < 3; a++) {
                double x = in->positions[3 * i + a];
                lo[a] = x < lo[a] ? x : lo[a];
                hi[a] = x > hi[a] ? x : hi[a];
            }
        for (a = 0; n && a < 3; a++)
            d2 += (hi[a] - lo[a]) * (hi[a] - lo[a]);
        tol = tolerance * sqrt(d2);
        if (!(tol > 0.0) || !isfinite(tol))
            tol = 0.0; /* every vertex at one point (or not finite): exact welding */
    }
    first = dmc_alloc_array(&alloc, V, sizeof *first); /* first input vertex of each welded one */
    if (!first) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for welding %u vertices", V);
        goto done;
    }
    st = tol > 0.0 ? weld_tolerant(&alloc, in, tol, map, first, &W, err) : weld_exact(&alloc, in, map, first, &W, err);
    if (st != DMC_OK)
        goto done;
    st = dmc_animation_create(W, F, allocator, &out, err);
    if (st != DMC_OK)
        goto done;
    for (f = 0; f < F; f++)
        for (v = 0; v < W; v++)
            memcpy(out->positions + ((size_t)f * W + v) * 3, in->positions + ((size_t)f * V + first[v]) * 3,
                   3 * sizeof(float));
    if (in->triangle_count) {
        size_t n = (size_t)in->triangle_count * 3;
        tris = dmc_alloc_array(&alloc, n, sizeof *tris);
        if (!tris) {
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %u triangles", in->triangle_count);
            goto done;
        }
        for (i = 0; i < n; i++)
            tris[i] = map[in->triangles[i]];
        st = dmc_animation_set_triangles(out, tris, in->triangle_count, err);
    }
    if (st == DMC_OK)
        st = dmc_animation_set_timing(out, in->timing, err);
done:
    dmc_free(&alloc, first);
    dmc_free(&alloc, tris);
    if (st != DMC_OK) {
        dmc_animation_destroy(out);
        return st;
    }
    *welded = out;
    return DMC_OK;
}
