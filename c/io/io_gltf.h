/*
 * io_gltf.h - the C interface of the C++ bridge to tinygltf (io_gltf.cpp),
 * the project's only C++. No exception crosses it: every failure comes back
 * as a dmc_status with a message. Encoder side only (not in DEC_SRC).
 */
#ifndef DMC_IO_GLTF_H
#define DMC_IO_GLTF_H

#include "gltf_bake.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Parses GLB or glTF JSON bytes and fills *scene (allocated with alloc,
 * freed with dmc_gltf_scene_free, also on error) after checking every
 * accessor and cross reference, with its warnings. base_dir: where external
 * buffers are read from (NULL: external buffers are refused). flags:
 * DMC_GLTF_CLIPS_ONLY (dmc_io.h) or 0. */
dmc_status dmc_gltf_scene_load(const uint8_t *data, size_t size, const char *base_dir, const char *name,
                               uint32_t flags, const dmc_alloc *alloc, dmc_gltf_scene *scene, dmc_error *err);

/* Writes F frames of V vertices as glTF 2.0 (binary: GLB, else .gltf with
 * an embedded buffer) to path, atomically: frame 0 is the mesh, frame f > 0
 * is morph target f - 1, and an animation "dmc" of STEP weights shows
 * frame f from time (start_frame + f sampling) / fps, so a clip baked from
 * its start time (dmc_gltf_bake keeps it in start_frame) starts there
 * again. texcoords (V * 2) may be NULL. */
dmc_status dmc_gltf_write_file_timed(const char *path, int binary, uint32_t V, uint32_t F, dmc_timing timing,
                                     const float *positions, const uint32_t *triangles, uint32_t T,
                                     const float *texcoords, dmc_error *err);
/* The same from time 0: frame f at f / fps. */
dmc_status dmc_gltf_write_file(const char *path, int binary, uint32_t V, uint32_t F, double fps,
                               const float *positions, const uint32_t *triangles, uint32_t T,
                               const float *texcoords, dmc_error *err);

/* The smaller GLB of dmcdec --compress (gltf_compact.cpp): the same frames
 * and LINEAR weights, positions and per-frame normals as quantised morph
 * targets (KHR_mesh_quantization), every vertex and index view compressed
 * with meshopt (EXT_meshopt_compression; both required). Positions on a
 * grid of 2^14 - 1 steps over the largest extent of all frames: error at
 * most half a step per axis. T > 0. */
dmc_status dmc_gltf_write_compact(const char *path, uint32_t V, uint32_t F, dmc_timing timing,
                                  const float *positions, const uint32_t *triangles, uint32_t T,
                                  const float *texcoords, dmc_error *err);

/* dmcdec model.dmc.glb -o out.glb (gltf_scene.cpp): the scene of a file
 * with DMC_vertex_animation streams written back as a GLB without the
 * extension, each stream's frames morph targets of its target primitives
 * (in their own space at the rest pose, so skins and the other clips still
 * work) driven by LINEAR weights in the stream's clip. plain: float views;
 * else quantised, meshopt-compressed target views (EXT_meshopt_compression
 * and KHR_mesh_quantization required). */
dmc_status dmc_gltf_unstream_scene(const char *in_path, const char *out_path, int plain, dmc_error *err);

#ifdef __cplusplus
}
#endif

#endif
