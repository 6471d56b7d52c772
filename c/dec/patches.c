/*
 * patches.c - see patches.h.
 */
#include "patches.h"

#define NONE UINT32_MAX

/* The region a merged region went into, with path halving. */
static uint32_t root(uint32_t *parent, uint32_t r)
{
    while (parent[r] != r) {
        parent[r] = parent[parent[r]];
        r = parent[r];
    }
    return r;
}

/* Breadth-first regions of at most P vertices; size[r] their sizes.
 * Returns the region count. */
static uint32_t grow_regions(uint32_t V, const uint32_t *offsets, const uint32_t *neighbours, uint32_t P,
                             uint32_t *label, uint32_t *queue, uint32_t *size)
{
    uint32_t v, regions = 0;
    for (v = 0; v < V; v++)
        label[v] = NONE;
    for (v = 0; v < V; v++) {
        uint32_t head = 0, tail = 1;
        if (label[v] != NONE)
            continue;
        label[v] = regions;
        queue[0] = v;
        while (head < tail && tail < P) {
            uint32_t x = queue[head++], k;
            for (k = offsets[x]; k < offsets[x + 1] && tail < P; k++) {
                uint32_t y = neighbours[k];
                if (label[y] == NONE) {
                    label[y] = regions;
                    queue[tail++] = y;
                }
            }
        }
        size[regions++] = tail;
    }
    return regions;
}

uint32_t dmc_patch_labels(uint32_t V, const uint32_t *offsets, const uint32_t *neighbours, uint32_t P,
                          uint32_t *label, uint32_t *scratch1, uint32_t *scratch2)
{
    uint32_t *size = scratch1, *parent = scratch2, regions, r, v, k, patches = 0;
    regions = grow_regions(V, offsets, neighbours, P, label, parent, size);
    for (r = 0; r < regions; r++)
        parent[r] = r;
    /* small regions (the leftovers between grown ones) join a neighbour:
     * each patch costs an anchor and a seam */
    for (v = 0; v < V; v++) {
        uint32_t a = root(parent, label[v]);
        if (size[a] >= P / 4)
            continue;
        for (k = offsets[v]; k < offsets[v + 1]; k++) {
            uint32_t b = root(parent, label[neighbours[k]]);
            if (b != a) {
                parent[a] = b;
                size[b] += size[a];
                break;
            }
        }
    }
    /* what is still small touches no other region (a small component):
     * one patch for all of them, so that a patch costs its vertices */
    {
        uint32_t first = NONE;
        for (v = 0; v < V; v++) {
            uint32_t a = root(parent, label[v]);
            if (size[a] >= P / 4)
                continue;
            if (first == NONE)
                first = a;
            else if (a != first) {
                parent[a] = first;
                size[first] += size[a];
                if (size[first] >= P / 4)
                    first = NONE; /* full: the next small one starts another */
            }
        }
    }
    /* numbered by their lowest vertex: size[] now maps roots to numbers */
    for (r = 0; r < regions; r++)
        size[r] = NONE;
    for (v = 0; v < V; v++) {
        uint32_t a = root(parent, label[v]);
        if (size[a] == NONE)
            size[a] = patches++;
        label[v] = size[a];
    }
    return patches;
}
