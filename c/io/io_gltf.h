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

#ifdef __cplusplus
}

/* For the C++ writers (gltf_compact.cpp, gltf_scene.cpp; after internal.h):
 * their EXT_meshopt_compression buffer views, written one way. */
#include <algorithm>
#include <vector>

#include <meshoptimizer.h>

#include "gltf_failure.h"

namespace dmc_gltf_io {

/* count elements of stride bytes encoded by libmeshoptimizer: a vertex
 * buffer, or (triangles) an index buffer of 2- or 4-byte indices. */
inline std::vector<uint8_t> meshopt_encode(const void *d, size_t count, size_t stride, bool triangles)
{
    std::vector<uint8_t> enc;
    if (triangles) {
        size_t vertices = 0;
        for (size_t i = 0; i < count; i++)
            vertices = std::max<size_t>(vertices, 1 + (stride == 2 ? static_cast<const uint16_t *>(d)[i]
                                                                  : static_cast<const uint32_t *>(d)[i]));
        enc.resize(meshopt_encodeIndexBufferBound(count, vertices));
        enc.resize(stride == 2 ? meshopt_encodeIndexBuffer(enc.data(), enc.size(), static_cast<const uint16_t *>(d), count)
                               : meshopt_encodeIndexBuffer(enc.data(), enc.size(), static_cast<const uint32_t *>(d), count));
    } else {
        enc.resize(meshopt_encodeVertexBufferBound(count, stride));
        enc.resize(meshopt_encodeVertexBuffer(enc.data(), enc.size(), d, count, stride));
    }
    if (enc.empty())
        fail(DMC_ERROR_INVALID_ARGUMENT, "meshopt could not encode a buffer view");
    return enc;
}

/* The buffer view of meshopt's bytes enc: they go to bin (buffer 0, at a
 * multiple of 4), the count * stride decoded bytes are laid out in buffer 1
 * (the fallback without data) from *fallback rounded up to 4, which then
 * moves past them. triangles: mode TRIANGLES (no byteStride on the view),
 * else ATTRIBUTES with filter (or none: NULL). Json: nlohmann's json or
 * ordered_json; the keys in the order buffer, byteOffset, byteLength,
 * byteStride, extensions (as the scene writer has always written them). */
template <class Json>
Json meshopt_view(std::vector<uint8_t> &bin, size_t *fallback, const std::vector<uint8_t> &enc, size_t count,
                  size_t stride, bool triangles, const char *filter)
{
    while (bin.size() % 4)
        bin.push_back(0);
    size_t at = bin.size();
    bin.insert(bin.end(), enc.begin(), enc.end());
    while (*fallback % 4)
        (*fallback)++;
    Json bv = Json::object();
    bv["buffer"] = 1;
    bv["byteOffset"] = *fallback;
    bv["byteLength"] = count * stride;
    if (!triangles)
        bv["byteStride"] = stride;
    Json e = Json::object();
    e["buffer"] = 0;
    e["byteOffset"] = at;
    e["byteLength"] = enc.size();
    e["byteStride"] = stride;
    e["mode"] = triangles ? "TRIANGLES" : "ATTRIBUTES";
    if (filter)
        e["filter"] = filter;
    e["count"] = count;
    bv["extensions"]["EXT_meshopt_compression"] = e;
    *fallback += count * stride;
    return bv;
}

} // namespace dmc_gltf_io
#endif

#endif
