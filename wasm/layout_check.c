/*
 * layout_check.c - compiled (syntax only) by emcc before every wasm build:
 * fails if the wasm32 layout of the structs the JS loader reads from wasm
 * memory is not the one js/src/decoder.js hard-codes.
 */
#include "dmc.h"

#include <stddef.h>

#define CHECK(name, cond) typedef char layout_##name[(cond) ? 1 : -1]

CHECK(pointer, sizeof(void *) == 4 && sizeof(size_t) == 4);
CHECK(error_size, sizeof(dmc_error) <= 520);            /* EVENT_OFF 520 */
CHECK(error_status, offsetof(dmc_error, status) == 0 && sizeof(dmc_status) == 4);
CHECK(error_message, offsetof(dmc_error, message) == 4);
CHECK(event_size, sizeof(dmc_event) == 8);              /* INFO_OFF 528 */
CHECK(event_type, offsetof(dmc_event, type) == 0 && sizeof(dmc_event_type) == 4);
CHECK(event_segment, offsetof(dmc_event, segment) == 4);
CHECK(info_size, sizeof(dmc_stream_info) <= 56);        /* VIEW_OFF 584 */
CHECK(info_counts, offsetof(dmc_stream_info, vertex_count) == 0 &&
                   offsetof(dmc_stream_info, triangle_count) == 4 &&
                   offsetof(dmc_stream_info, frame_count) == 8 &&
                   offsetof(dmc_stream_info, segment_count) == 12 &&
                   offsetof(dmc_stream_info, anchor_count) == 16);
CHECK(info_timing, offsetof(dmc_stream_info, fps) == 24 && offsetof(dmc_stream_info, start_frame) == 32 &&
                   offsetof(dmc_stream_info, sampling) == 40);
CHECK(info_order, offsetof(dmc_stream_info, has_original_order) == 48);
CHECK(info_mode, offsetof(dmc_stream_info, mode) == 52);
CHECK(view_size, sizeof(dmc_segment_view) <= 40);       /* VMAP_OFF 624 */
CHECK(view_fields, offsetof(dmc_segment_view, first_frame) == 0 &&
                   offsetof(dmc_segment_view, frame_count) == 4 &&
                   offsetof(dmc_segment_view, basis_count) == 8 &&
                   offsetof(dmc_segment_view, mean) == 12 &&
                   offsetof(dmc_segment_view, basis) == 16 &&
                   offsetof(dmc_segment_view, features) == 20 &&
                   offsetof(dmc_segment_view, basis_total) == 24 &&
                   offsetof(dmc_segment_view, basis_stride) == 28 &&
                   offsetof(dmc_segment_view, positions) == 32);
CHECK(vmap_size, sizeof(dmc_vertex_map) <= 24);          /* VMAP_OFF 624, SCRATCH_SIZE 648 */
CHECK(vmap_fields, offsetof(dmc_vertex_map, vertex_count) == 0 &&
                   offsetof(dmc_vertex_map, original_order) == 4 &&
                   offsetof(dmc_vertex_map, source) == 8 &&
                   offsetof(dmc_vertex_map, triangles) == 12 &&
                   offsetof(dmc_vertex_map, texcoords) == 16);
