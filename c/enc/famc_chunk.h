/*
 * famc_chunk.h - FAMC mode's segments in a .dmc file (famc_chunk.c): the
 * encoder's parameters mapped to the FAMC encoder's, and one segment coded
 * and written as a FAMC chunk, and the optimiser's invocation.
 */
#ifndef DMC_FAMC_CHUNK_H
#define DMC_FAMC_CHUNK_H

#include "famc.h"
#include "plan.h"

/* q rounded to the nearest whole 256th (halves up): what the stream
 * holds of an exponent. */
double dmc_enc_famc_exponent(double q);

/* The FAMC encoder's parameters from dmc_encoder_params' famc_* fields
 * (the exponents rounded to whole 256ths, as the stream holds them). */
void dmc_enc_famc_params(const dmc_encoder_params *params, dmc_famc_params *out);

/* Codes segment `index` of the plan (opened in FAMC mode) and appends its
 * FAMC chunk to file (chunk: scratch). Adds its bytes to s->segment_bytes
 * (and the first segment's clusters to s->cluster_count). positions (may
 * be NULL): F x V x 3 floats of the whole animation in input order, whose
 * frames of this segment receive what the decoder will output. Errors:
 * those of dmc_famc_encode and dmc_famc_stream_encode, DMC_ERROR_TOO_LARGE
 * (a chunk over 1 GiB), DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_enc_famc_write_segment(const encoder_plan *p, const dmc_famc_params *fp, uint32_t index,
                                      dmc_buf *file, dmc_buf *chunk, dmc_encode_stats *s, float *positions,
                                      dmc_error *err);

/* The optimiser's invocation in FAMC mode: the plan (connectivity, vertex
 * order, segments) once; each run codes every segment with the FAMC
 * parameters of `params` (its other fields are those of creation), counts
 * the file's bytes (without a vertex map, as dmc_optimise reports rates)
 * and writes the decoder's positions (F x V x 3, input order; may be
 * NULL). Not thread-safe; memory from `allocator`. */
typedef struct dmc_famc_evaluator dmc_famc_evaluator;
dmc_status dmc_famc_evaluator_create(const dmc_animation *anim, const dmc_encoder_params *params,
                                     const dmc_allocator *allocator, dmc_famc_evaluator **out, dmc_error *err);
dmc_status dmc_famc_evaluator_run(dmc_famc_evaluator *ev, const dmc_encoder_params *params, uint64_t *bytes,
                                  float *positions, dmc_error *err);
void dmc_famc_evaluator_destroy(dmc_famc_evaluator *ev);

#endif
