/*
 * dmc_metric.h - the perceptual metrics dmc is tuned for, in libdmc (not in
 * libdmc_dec): STED, KG and per-vertex errors of a distorted animation
 * against its original (docs/METRICS.md gives the definitions and check
 * values). dmcmetric and the rate-distortion optimiser use them.
 *
 * The conventions of dmc.h (errors, memory, lifetimes, ownership, threads,
 * units, layout) hold for every function here.
 */
#ifndef DMC_METRIC_H
#define DMC_METRIC_H

#include "dmc.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------ */
/* Metrics: STED, KG, vertex errors                                         */
/* ------------------------------------------------------------------------ */

/* STED parameters (docs/METRICS.md and the STED definition it cites). */
typedef struct dmc_sted_params {
    uint32_t width;   /* topological neighbourhood width w, >= 1; default 1 */
    double dt;        /* temporal edge time step, > 0; default 0.0003 */
    uint32_t window;  /* temporal window half-width ws, >= 1; default 5 */
    double c;         /* temporal weight, >= 0; default 9.144e-05 */
    uint32_t threads; /* worker threads, 1..64; default 1. Results do not
                         depend on it (per-frame sums are added in order). */
} dmc_sted_params;

/* Fills the defaults above. */
void dmc_sted_params_default(dmc_sted_params *params);

typedef struct dmc_metric_result {
    double sted;       /* sqrt(sted_spat^2 + c^2 sted_temp^2) */
    double sted_spat;  /* mean deviation of relative edge-length change */
    double sted_temp;  /* mean relative change of temporal edge length */
    double kg;         /* KG error in percent */
    double max_error;  /* largest vertex displacement / D */
    double rms_error;  /* RMS vertex displacement / D */
    double diameter;   /* D: exact diameter of the original's frame 0 */
} dmc_metric_result;

/* Scalar type of a positions array handed to the metric. */
typedef enum dmc_scalar { DMC_FLOAT32 = 0, DMC_FLOAT64 = 1 } dmc_scalar;

/* A metric prepared for one original animation: neighbourhoods, diameter and
 * the original's temporal statistics are computed once, so that evaluating
 * many distorted versions (as a rate-distortion search does) costs only the
 * per-frame work. */
typedef struct dmc_metric dmc_metric;

/* Prepares the metric. `original` holds frame_count * vertex_count * 3
 * values of `type`, frame-major; it is borrowed, not copied, and must stay
 * unchanged until the metric is destroyed. `triangles` (triangle_count * 3
 * indices) is copied into the neighbourhood structure.
 * Errors: DMC_ERROR_INVALID_ARGUMENT (NULL, zero counts, bad parameters),
 * DMC_ERROR_BAD_DATA (triangle index out of range, NaN/Inf in the
 * original), DMC_ERROR_TOO_LARGE, DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_metric_create(const dmc_sted_params *params, uint32_t vertex_count,
                             uint32_t frame_count, const void *original,
                             dmc_scalar type, const uint32_t *triangles,
                             uint32_t triangle_count, const dmc_allocator *allocator,
                             dmc_metric **out, dmc_error *err);

void dmc_metric_destroy(dmc_metric *metric);

/* Evaluates a distorted version with the same layout as the original.
 * Errors: DMC_ERROR_INVALID_ARGUMENT, DMC_ERROR_BAD_DATA (NaN/Inf in
 * `distorted`), DMC_ERROR_OUT_OF_MEMORY. Not safe to call on one metric from
 * two threads at once (it reuses scratch space). */
dmc_status dmc_metric_evaluate(dmc_metric *metric, const void *distorted,
                               dmc_scalar type, dmc_metric_result *result,
                               dmc_error *err);

#ifdef __cplusplus
}
#endif

#endif /* DMC_METRIC_H */
