/*
 * famc_chunk.h - FAMC mode's segments in a .dmc file (famc_chunk.c): the
 * encoder's parameters mapped to the FAMC encoder's, and one segment coded
 * and written as a FAMC chunk.
 */
#ifndef DMC_FAMC_CHUNK_H
#define DMC_FAMC_CHUNK_H

#include "famc.h"
#include "plan.h"

/* The FAMC encoder's parameters from dmc_encoder_params' famc_* fields
 * (the exponents rounded to whole sixteenths, as the stream holds them). */
void dmc_enc_famc_params(const dmc_encoder_params *params, dmc_famc_params *out);

/* Codes segment `index` of the plan (opened in FAMC mode) and appends its
 * FAMC chunk to file (chunk: scratch). Adds its bytes to s->segment_bytes
 * (and the first segment's clusters to s->cluster_count). positions (may
 * be NULL): F x V x 3 floats of the whole animation in input order, whose
 * frames of this segment receive what the decoder will output. Errors:
 * those of dmc_famc_encode and dmc_famc_stream_encode, DMC_ERROR_TOO_LARGE
 * (a chunk over 1 GiB), DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_enc_famc_write_segment(const encoder_plan *p, uint32_t index, dmc_buf *file, dmc_buf *chunk,
                                      dmc_encode_stats *s, float *positions, dmc_error *err);

#endif
