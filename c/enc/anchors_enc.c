/*
 * anchors_enc.c - where the encoder puts the anchors, and the ANCH
 * list's encoder (see anchors.h; the decoder is c/dec/anchors.c).
 *
 * Why farthest points: the decoder's solve turns the rounding errors of the
 * Laplacian coordinates into a smooth error field that is held at zero only
 * at the anchors and grows with the distance from them. Random anchors
 * leave some regions (limb ends, thin parts) far from every pin; sampling
 * the farthest vertex each time bounds that distance. On the shared
 * sequences, at STED 0.02, it saves 0.8-2.7% of the Laplacian rate against
 * random placement with the same count (docs/BENCHMARKS.md).
 */
#include "anchors.h"
#include "rangecoder.h"

#include <stdlib.h>
#include <string.h>

#define NONE UINT32_MAX

uint32_t dmc_anchors_default_count(uint32_t vertex_count, uint32_t component_count)
{
    uint64_t n = (uint64_t)component_count + ((uint64_t)vertex_count + 40) / 80;
    return n > vertex_count ? vertex_count : (uint32_t)n;
}

/* Vertices kept in buckets by their hop distance to the nearest anchor
 * (doubly linked, so that a vertex moves in O(1) when a new anchor comes
 * closer); distances only fall, so the farthest bucket is found by walking
 * down from the last one. */
typedef struct buckets {
    uint32_t *dist, *next, *prev, *head;
} buckets;

static void bucket_unlink(buckets *b, uint32_t v)
{
    uint32_t d = b->dist[v];
    if (b->prev[v] != NONE)
        b->next[b->prev[v]] = b->next[v];
    else
        b->head[d] = b->next[v];
    if (b->next[v] != NONE)
        b->prev[b->next[v]] = b->prev[v];
}

static void bucket_insert(buckets *b, uint32_t v, uint32_t d)
{
    b->dist[v] = d;
    b->prev[v] = NONE;
    b->next[v] = b->head[d];
    if (b->head[d] != NONE)
        b->prev[b->head[d]] = v;
    b->head[d] = v;
}

/* Breadth-first from the `count` sources in queue[0..count): every vertex
 * whose distance falls is moved to its new bucket. A vertex enters the
 * queue at most once per call (its first visit is its shortest). Within
 * patches: a patch is solved before the later ones that list it, so their
 * anchors do not hold its seam. */
static void relax_from(const dmc_laplacian *mesh, buckets *b, uint32_t *queue, uint32_t count)
{
    uint32_t head = 0, tail = count;
    while (head < tail) {
        uint32_t x = queue[head++], k;
        for (k = mesh->offsets[x]; k < mesh->offsets[x + 1]; k++) {
            uint32_t y = mesh->neighbours[k];
            if (mesh->patch && mesh->patch[y] != mesh->patch[x])
                continue;
            if (b->dist[x] + 1 < b->dist[y]) {
                if (b->dist[y] != NONE)
                    bucket_unlink(b, y);
                bucket_insert(b, y, b->dist[x] + 1);
                queue[tail++] = y;
            }
        }
    }
}

/* One anchor per component: member number next() mod size of its
 * ascending members. */
static dmc_status component_anchors(const dmc_alloc *alloc, uint32_t V, uint32_t c, const uint32_t *label,
                                    uint64_t *state, uint32_t *anchors, dmc_error *err)
{
    uint32_t v, k, sum = 0;
    uint32_t *start = dmc_alloc_zeroed(alloc, (size_t)c + 1, sizeof *start);
    uint32_t *members = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *members);
    if (!start || !members) {
        dmc_free(alloc, start);
        dmc_free(alloc, members);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the anchors");
    }
    for (v = 0; v < V; v++)
        start[label[v]]++;
    for (k = 0; k < c; k++) {
        uint32_t size = start[k];
        start[k] = sum;
        sum += size;
    }
    for (v = 0; v < V; v++)
        members[start[label[v]]++] = v; /* start[k] ends at component k's end */
    for (k = 0, sum = 0; k < c; k++) {
        uint32_t size = start[k] - sum;
        anchors[k] = members[sum + (uint32_t)(dmc_splitmix64(state) % size)];
        sum = start[k];
    }
    dmc_free(alloc, start);
    dmc_free(alloc, members);
    return DMC_OK;
}

static int compare_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : x > y;
}

dmc_status dmc_anchors_place(const dmc_alloc *alloc, const dmc_laplacian *mesh, uint32_t requested, uint64_t seed,
                             uint32_t **anchors_out, uint32_t *count_out, dmc_error *err)
{
    uint32_t V = mesh->vertex_count, c, count, v, far;
    uint64_t state = seed;
    uint32_t *anchors = NULL, *queue = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *queue);
    buckets b;
    dmc_status st = DMC_OK;
    b.dist = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *b.dist);
    b.next = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *b.next);
    b.prev = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *b.prev);
    b.head = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *b.head);
    *anchors_out = NULL;
    *count_out = 0;
    if (!queue || !b.dist || !b.next || !b.prev || !b.head) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the anchors");
        goto done;
    }
    c = dmc_laplacian_components(mesh, b.dist, queue); /* b.dist: the labels, for now */
    count = requested < c ? c : requested;
    if (count > V) {
        st = dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "%u anchors for %u vertices", count, V);
        goto done;
    }
    anchors = dmc_alloc_array(alloc, (size_t)count + 1, sizeof *anchors);
    if (!anchors) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the anchors");
        goto done;
    }
    st = component_anchors(alloc, V, c, b.dist, &state, anchors, err);
    if (st != DMC_OK)
        goto done;
    for (v = 0; v <= V; v++)
        b.head[v] = NONE;
    for (v = 0; v < V; v++)
        b.dist[v] = NONE;
    for (v = 0; v < c; v++) {
        bucket_insert(&b, anchors[v], 0);
        queue[v] = anchors[v];
    }
    relax_from(mesh, &b, queue, c);
    /* every vertex is now in a bucket: its component holds an anchor */
    for (far = V, v = c; v < count; v++) {
        uint32_t a;
        while (far > 0 && b.head[far] == NONE)
            far--;
        a = b.head[far]; /* far > 0: fewer than V anchors so far */
        bucket_unlink(&b, a);
        bucket_insert(&b, a, 0);
        anchors[v] = a;
        queue[0] = a;
        relax_from(mesh, &b, queue, 1);
    }
    qsort(anchors, count, sizeof *anchors, compare_u32);
    *anchors_out = anchors;
    *count_out = count;
    anchors = NULL;
done:
    dmc_free(alloc, anchors);
    dmc_free(alloc, queue);
    dmc_free(alloc, b.dist);
    dmc_free(alloc, b.next);
    dmc_free(alloc, b.prev);
    dmc_free(alloc, b.head);
    return st;
}

void dmc_anchors_encode(dmc_buf *out, const uint32_t *anchors, uint32_t count)
{
    dmc_rc_encoder rc;
    dmc_int_model m;
    uint32_t r, next = 0;
    dmc_int_model_init(&m);
    dmc_rc_encoder_init(&rc, out);
    for (r = 0; r < count; r++) {
        dmc_rc_encode_uint(&rc, &m, anchors[r] - next);
        next = anchors[r] + 1;
    }
    dmc_rc_encoder_finish(&rc);
}
