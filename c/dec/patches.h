/*
 * patches.h - the Laplacian's patches (docs/FORMAT.md, "Patches"): a big
 * mesh's vertices split into connected pieces of about P vertices whose
 * Laplacians are solved independently, so the normal matrix is block
 * diagonal and its factor fills in per patch, not over the whole mesh.
 */
#ifndef DMC_PATCHES_H
#define DMC_PATCHES_H

#include "internal.h"

/* Labels the V vertices of the graph (offsets, neighbours: CSR, symmetric)
 * with patches of about P >= 1 vertices: breadth-first regions of at most
 * P grown from the lowest unlabelled vertex (neighbours in list order),
 * then, in vertex order, each vertex of a region still under P / 4 that has
 * a neighbour in another region merges its region into the first such
 * neighbour's; what is then still under P / 4 (small components) is
 * gathered, in vertex order, into patches of at least P / 4 (the last may
 * have fewer). Patches are numbered in order of their lowest vertex; each
 * is connected but those gathered. label, scratch1, scratch2: V entries
 * each. Returns the patch count. Integer work only, O(V + edges). */
uint32_t dmc_patch_labels(uint32_t V, const uint32_t *offsets, const uint32_t *neighbours, uint32_t P,
                          uint32_t *label, uint32_t *scratch1, uint32_t *scratch2);

#endif
