/*
 * io.h - file plumbing shared by the format readers and writers: whole-file
 * reads through the caller's allocator and writes that appear atomically
 * (temporary file renamed into place on success).
 */
#ifndef DMC_IO_INTERNAL_H
#define DMC_IO_INTERNAL_H

#include "internal.h"
#include "dmc_io.h"

#include <stdio.h>

/* Reads the whole file into a buffer from `alloc` (free with dmc_free). The
 * buffer has one extra NUL byte after `*size` bytes, for text parsers. */
dmc_status dmc_read_file(const char *path, const dmc_alloc *alloc, uint8_t **data,
                         size_t *size, dmc_error *err);

typedef struct dmc_out {
    FILE *file;
    char *final_path;  /* where the file goes when complete */
    char *temp_path;   /* where it is written meanwhile */
    int failed;        /* a write failed; reported at close */
} dmc_out;

dmc_status dmc_out_open(dmc_out *out, const char *path, dmc_error *err);
void dmc_out_write(dmc_out *out, const void *bytes, size_t count);
/* Closes the temporary file, reporting any write error. */
dmc_status dmc_out_close(dmc_out *out, dmc_error *err);
/* Renames a closed temporary file into place. */
dmc_status dmc_out_publish(dmc_out *out, dmc_error *err);
/* Closes if open and removes the temporary file. Safe after publish. */
void dmc_out_discard(dmc_out *out);

/* Writes `count` floats through `store` (dmc_store_le32 or _be32) in
 * blocks, so no copy of the whole array is needed. */
void dmc_out_write_floats(dmc_out *out, const float *values, size_t count,
                          void (*store)(uint8_t *, uint32_t));

/* Decodes count = frames * vertex_count * 3 floats with `load`
 * (dmc_load_le32 or _be32) into dst, refusing NaN and Inf with a message
 * that names the file, frame, vertex and axis. */
dmc_status dmc_decode_positions(float *dst, const uint8_t *src, size_t count,
                                uint32_t (*load)(const uint8_t *), uint32_t vertex_count,
                                const char *name, dmc_error *err);

/* Format-specific parts (io_pc2.c, io_mdd.c, io_obj.c), used by the
 * streaming writer (io_writer.c). */
void dmc_pc2_write_header(dmc_out *out, uint32_t vertex_count, uint32_t frame_count, dmc_timing timing);
void dmc_mdd_write_header(dmc_out *out, uint32_t vertex_count, uint32_t frame_count, dmc_timing timing);
void dmc_obj_write_frame(dmc_out *out, uint32_t vertex_count, const float *positions,
                         const uint32_t *triangles, uint32_t triangle_count);
/* The path of frame `frame` of a (validated) printf pattern; malloc'd. */
char *dmc_format_frame_path(const char *pattern, long frame);
dmc_status dmc_read_obj_sequence(const char *path, const dmc_alloc *alloc, dmc_animation **out,
                                 dmc_error *err);

/* A malloc'd copy of s (POSIX strdup is not C99), NULL when out of memory. */
char *dmc_strdup(const char *s);

/* Checks that a printf pattern has exactly one integer conversion
 * (%d, %i, %u with optional flags 0/- and a width) and no other
 * conversion than %%. */
int dmc_pattern_is_valid(const char *pattern);

#endif
