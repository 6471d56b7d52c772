/*
 * diameter.h - the exact diameter of a point set, STED's normalisation D
 * (docs/METRICS.md). Internal to libdmc: the metric, its tests and benchmarks.
 */
#ifndef DMC_DIAMETER_H
#define DMC_DIAMETER_H

#include "dmc.h"

/* The exact diameter (largest distance between any two points) of
 * point_count points (x, y, z doubles). Expected O(n log n): a k-d tree
 * farthest-point search pruned by the best distance found so far.
 * Returns DMC_OK and writes *diameter (0 for fewer than two points).
 * Errors: DMC_ERROR_INVALID_ARGUMENT, DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_point_diameter(const double *points, uint32_t point_count,
                              const dmc_allocator *allocator, double *diameter,
                              dmc_error *err);

#endif /* DMC_DIAMETER_H */
