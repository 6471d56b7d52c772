/*
 * gltf_compact.cpp - the smaller fallback GLB of dmcdec --compress
 * (dmc_gltf_write_compact, io_gltf.h): frame 0 as the mesh, every other
 * frame a morph target of position and normal deltas, quantised
 * (KHR_mesh_quantization: positions on a grid of 2^14 steps over the
 * largest extent of every frame, as gltfpack's default, which the node's
 * translation and scale restore; normals as normalised bytes) and compressed with
 * Debian's libmeshoptimizer (EXT_meshopt_compression, no fallback data),
 * played by one LINEAR weights animation (between two one-hot keys the
 * weights blend exactly the two frames, so linear interpolation of the
 * frames is what a player shows). Written with nlohmann-json and a GLB of
 * our own: tinygltf does not write meshopt views.
 */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <new>
#include <string>
#include <tuple>
#include <vector>

#include <meshoptimizer.h>
#include <nlohmann/json.hpp>

extern "C" {
#include "internal.h"
#include "io.h"
}
#include "io_gltf.h"
#include "dmc_io.h"

#include "gltf_failure.h"

namespace {

using json = nlohmann::json;

using dmc_gltf_io::failure;

/* The GLB being built: compressed bytes in buffer 0 (the BIN chunk), the
 * views' decoded sizes laid out in buffer 1 (the fallback, no data). */
struct glb {
    json j = json::object();
    std::vector<uint8_t> bin;
    size_t fallback = 0;

    size_t put(const void *d, size_t n)
    {
        while (bin.size() % 4)
            bin.push_back(0);
        size_t at = bin.size();
        const uint8_t *p = static_cast<const uint8_t *>(d);
        bin.insert(bin.end(), p, p + n);
        return at;
    }

    size_t add_view(json bv)
    {
        j["bufferViews"].push_back(bv);
        return j["bufferViews"].size() - 1;
    }

    /* A plain view into the BIN chunk. */
    size_t plain(const void *d, size_t n)
    {
        size_t at = put(d, n);
        return add_view({{"buffer", 0}, {"byteOffset", at}, {"byteLength", n}});
    }

    /* A meshopt-compressed view: count elements of stride bytes, mode
     * ATTRIBUTES (vertex data) or TRIANGLES (an index buffer). */
    size_t compressed(const void *d, size_t count, size_t stride, bool triangles)
    {
        return add_view(dmc_gltf_io::meshopt_view<json>(bin, &fallback, dmc_gltf_io::meshopt_encode(d, count, stride, triangles),
                                                        count, stride, triangles, nullptr));
    }

    size_t accessor(json a)
    {
        j["accessors"].push_back(a);
        return j["accessors"].size() - 1;
    }
};

/* Area-weighted vertex normals of one frame, summed over the vertices at
 * the same place (groups: the output's copies of one decoded vertex, split
 * at UV seams), so seams do not crease. */
void frame_normals(const float *p, uint32_t V, const uint32_t *tris, uint32_t T, const std::vector<uint32_t> &group,
                   uint32_t groups, std::vector<float> &out)
{
    std::vector<double> acc(static_cast<size_t>(groups) * 3, 0.0);
    for (uint32_t t = 0; t < T; t++) {
        const uint32_t *c = tris + 3 * static_cast<size_t>(t);
        const float *a = p + 3 * static_cast<size_t>(c[0]), *b = p + 3 * static_cast<size_t>(c[1]),
                    *d = p + 3 * static_cast<size_t>(c[2]);
        double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
        double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
        for (int k = 0; k < 3; k++)
            for (int q = 0; q < 3; q++)
                acc[3 * static_cast<size_t>(group[c[k]]) + q] += n[q];
    }
    out.resize(static_cast<size_t>(V) * 3);
    for (uint32_t i = 0; i < V; i++) {
        const double *n = &acc[3 * static_cast<size_t>(group[i])];
        double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int q = 0; q < 3; q++)
            out[3 * static_cast<size_t>(i) + q] = len > 0 ? static_cast<float>(n[q] / len) : q == 2 ? 1.0f : 0.0f;
    }
}

/* Vertices with equal positions in the first, middle and last frame share
 * a group (copies of one decoded vertex are equal in every frame). */
uint32_t place_groups(const float *pos, uint32_t V, uint32_t F, std::vector<uint32_t> &group)
{
    std::map<std::vector<float>, uint32_t> seen;
    group.resize(V);
    size_t frames[3] = {0, F / 2, F - 1u};
    for (uint32_t i = 0; i < V; i++) {
        std::vector<float> key;
        for (size_t f : frames)
            key.insert(key.end(), pos + (f * V + i) * 3, pos + (f * V + i) * 3 + 3);
        auto it = seen.emplace(key, static_cast<uint32_t>(seen.size())).first;
        group[i] = it->second;
    }
    return static_cast<uint32_t>(seen.size());
}

int8_t snorm8(double x)
{
    return static_cast<int8_t>(std::lround(std::max(-1.0, std::min(1.0, x)) * 127.0));
}

/* The mesh: frame 0 (in units of the node's scale) and its normals,
 * UVs, indices; then one target per later frame. Returns the primitive. */
/* The position grid: origin and step (the node's translation and scale). */
struct grid {
    double origin[3], step;
    int32_t at(const float *p, int k) const { return static_cast<int32_t>(std::lround((p[k] - origin[k]) / step)); }
};

grid make_grid(const float *pos, size_t n)
{
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}, extent = 0;
    for (size_t i = 0; i < n; i++) {
        lo[i % 3] = std::min<double>(lo[i % 3], pos[i]);
        hi[i % 3] = std::max<double>(hi[i % 3], pos[i]);
    }
    for (int k = 0; k < 3; k++)
        extent = std::max(extent, hi[k] - lo[k]);
    grid g = {{lo[0], lo[1], lo[2]}, extent > 0 ? extent / 16383.0 : 1.0};
    return g;
}

json base_primitive(glb &g, uint32_t V, const float *p0, const grid &q, const std::vector<float> &n0,
                    const uint32_t *tris, uint32_t T, const float *uv)
{
    json prim = {{"mode", 4}};
    std::vector<uint16_t> pos(static_cast<size_t>(V) * 4, 0);
    std::vector<int32_t> lo(3, 65535), hi(3, 0);
    for (size_t i = 0; i < V; i++)
        for (int k = 0; k < 3; k++) {
            int32_t c = q.at(p0 + 3 * i, k);
            pos[4 * i + static_cast<size_t>(k)] = static_cast<uint16_t>(c);
            lo[k] = std::min(lo[k], c);
            hi[k] = std::max(hi[k], c);
        }
    prim["attributes"]["POSITION"] = g.accessor({{"bufferView", g.compressed(pos.data(), V, 8, false)},
                                                 {"componentType", 5123}, {"count", V}, {"type", "VEC3"},
                                                 {"min", lo}, {"max", hi}});
    std::vector<int8_t> nq(static_cast<size_t>(V) * 4, 0);
    for (size_t i = 0; i < V; i++)
        for (int k = 0; k < 3; k++)
            nq[4 * i + k] = snorm8(n0[3 * i + k]);
    prim["attributes"]["NORMAL"] = g.accessor({{"bufferView", g.compressed(nq.data(), V, 4, false)},
                                               {"componentType", 5120}, {"normalized", true}, {"count", V},
                                               {"type", "VEC3"}});
    if (uv)
        prim["attributes"]["TEXCOORD_0"] = g.accessor({{"bufferView", g.compressed(uv, V, 8, false)},
                                                       {"componentType", 5126}, {"count", V}, {"type", "VEC2"}});
    size_t n = static_cast<size_t>(T) * 3;
    if (V <= 65535) {
        std::vector<uint16_t> idx(tris, tris + n);
        prim["indices"] = g.accessor({{"bufferView", g.compressed(idx.data(), n, 2, true)}, {"componentType", 5123},
                                      {"count", n}, {"type", "SCALAR"}});
    } else {
        prim["indices"] = g.accessor({{"bufferView", g.compressed(tris, n, 4, true)}, {"componentType", 5125},
                                      {"count", n}, {"type", "SCALAR"}});
    }
    return prim;
}

/* Targets f = 1 .. F-1: position deltas over the scale as normalised
 * shorts (padded to 8 bytes, meshopt's stride), normal deltas as
 * normalised bytes (4), each kind in one compressed view. */
void add_targets(glb &g, json &prim, uint32_t V, uint32_t F, const float *pos, const grid &q,
                 const std::vector<uint32_t> &group, uint32_t groups, const uint32_t *tris, uint32_t T,
                 const std::vector<float> &n0)
{
    size_t count = static_cast<size_t>(V) * (F - 1);
    std::vector<int16_t> dp(count * 4, 0);
    std::vector<int8_t> dn(count * 4, 0);
    std::vector<float> nf;
    std::vector<std::vector<int32_t>> lo(F, std::vector<int32_t>(3, 32767)), hi(F, std::vector<int32_t>(3, -32768));
    for (uint32_t f = 1; f < F; f++) {
        const float *p = pos + static_cast<size_t>(f) * V * 3;
        frame_normals(p, V, tris, T, group, groups, nf);
        for (size_t i = 0; i < V; i++)
            for (int k = 0; k < 3; k++) {
                size_t at = (static_cast<size_t>(f - 1) * V + i) * 4 + static_cast<size_t>(k);
                /* grid delta from frame 0's grid point: base + delta is frame f's grid point */
                int32_t d = q.at(p + 3 * i, k) - q.at(pos + 3 * i, k);
                dp[at] = static_cast<int16_t>(d);
                dn[at] = snorm8(nf[3 * i + k] - n0[3 * i + k]);
                lo[f][k] = std::min(lo[f][k], d);
                hi[f][k] = std::max(hi[f][k], d);
            }
    }
    size_t pv = g.compressed(dp.data(), count, 8, false), nv = g.compressed(dn.data(), count, 4, false);
    for (uint32_t f = 1; f < F; f++) {
        size_t off = static_cast<size_t>(f - 1) * V;
        json t;
        t["POSITION"] = g.accessor({{"bufferView", pv}, {"byteOffset", off * 8}, {"componentType", 5122},
                                    {"count", V}, {"type", "VEC3"}, {"min", lo[f]}, {"max", hi[f]}});
        t["NORMAL"] = g.accessor({{"bufferView", nv}, {"byteOffset", off * 4}, {"componentType", 5120},
                                  {"normalized", true}, {"count", V}, {"type", "VEC3"}});
        prim["targets"].push_back(t);
    }
}

/* LINEAR weights: key f one-hot on target f - 1 (key 0 none), the F (F-1)
 * outputs a sparse accessor of F - 1 ones. Times as dmc_gltf_write_file_timed. */
void add_animation(glb &g, uint32_t F, dmc_timing timing)
{
    std::vector<float> times(F), ones(F - 1, 1.0f);
    std::vector<uint32_t> where(F - 1);
    double start = timing.start_frame / timing.fps, step = timing.sampling / timing.fps;
    if (!(start >= 0))
        start = 0;
    for (uint32_t f = 0; f < F; f++) {
        times[f] = static_cast<float>(start + f * step);
        if (f && times[f] <= times[f - 1])
            times[f] = std::nextafter(times[f - 1], 1e30f); /* strictly increasing (glTF 3.11) */
        if (f)
            where[f - 1] = f * (F - 1) + f - 1;
    }
    size_t in = g.accessor({{"bufferView", g.plain(times.data(), times.size() * 4)}, {"componentType", 5126},
                            {"count", F}, {"type", "SCALAR"}, {"min", {times.front()}}, {"max", {times.back()}}});
    json sparse = {{"count", F - 1},
                   {"indices", {{"bufferView", g.plain(where.data(), where.size() * 4)}, {"componentType", 5125}}},
                   {"values", {{"bufferView", g.plain(ones.data(), ones.size() * 4)}}}};
    size_t out = g.accessor({{"componentType", 5126}, {"count", static_cast<size_t>(F) * (F - 1)}, {"type", "SCALAR"},
                             {"sparse", sparse}});
    g.j["animations"] = json::array({{{"name", "dmc"},
                                      {"samplers", json::array({{{"input", in}, {"output", out},
                                                                 {"interpolation", "LINEAR"}}})},
                                      {"channels", json::array({{{"sampler", 0},
                                                                 {"target", {{"node", 0}, {"path", "weights"}}}}})}}});
}

std::vector<uint8_t> serialise(const glb &g)
{
    std::string js = g.j.dump();
    while (js.size() % 4)
        js.push_back(' ');
    size_t bin = (g.bin.size() + 3) / 4 * 4, total = 28 + js.size() + bin;
    if (total > 0xFFFFFFFFu)
        throw failure{DMC_ERROR_TOO_LARGE, "the GLB would exceed 4 GB"};
    std::vector<uint8_t> out(total, 0);
    memcpy(out.data(), "glTF", 4);
    dmc_store_le32(out.data() + 4, 2);
    dmc_store_le32(out.data() + 8, static_cast<uint32_t>(total));
    dmc_store_le32(out.data() + 12, static_cast<uint32_t>(js.size()));
    dmc_store_le32(out.data() + 16, 0x4E4F534Au);
    memcpy(out.data() + 20, js.data(), js.size());
    dmc_store_le32(out.data() + 20 + js.size(), static_cast<uint32_t>(bin));
    dmc_store_le32(out.data() + 24 + js.size(), 0x004E4942u);
    memcpy(out.data() + 28 + js.size(), g.bin.data(), g.bin.size());
    return out;
}

std::vector<uint8_t> compact(uint32_t V, uint32_t F, dmc_timing timing, const float *pos, const uint32_t *tris,
                             uint32_t T, const float *uv)
{
    glb g;
    g.j["asset"] = {{"version", "2.0"},
                    {"generator", "dmcdec --compress (dmc " + std::to_string(DMC_VERSION_MAJOR) + "." +
                                      std::to_string(DMC_VERSION_MINOR) + ")"}};
    g.j["extensionsUsed"] = {"KHR_mesh_quantization", "EXT_meshopt_compression"};
    g.j["extensionsRequired"] = {"KHR_mesh_quantization", "EXT_meshopt_compression"};
    g.j["bufferViews"] = json::array();
    g.j["accessors"] = json::array();
    grid q = make_grid(pos, static_cast<size_t>(V) * F * 3);
    std::vector<uint32_t> group;
    uint32_t groups = place_groups(pos, V, F, group);
    std::vector<float> n0;
    frame_normals(pos, V, tris, T, group, groups, n0);
    json prim = base_primitive(g, V, pos, q, n0, tris, T, uv);
    json mesh = {{"name", "dmc"}};
    if (F > 1) {
        add_targets(g, prim, V, F, pos, q, group, groups, tris, T, n0);
        mesh["weights"] = std::vector<double>(F - 1, 0.0);
    }
    mesh["primitives"] = json::array({prim});
    g.j["meshes"] = json::array({mesh});
    g.j["nodes"] = json::array({{{"name", "dmc"}, {"mesh", 0}, {"translation", {q.origin[0], q.origin[1], q.origin[2]}},
                                 {"scale", {q.step, q.step, q.step}}}});
    g.j["scenes"] = json::array({{{"nodes", {0}}}});
    g.j["scene"] = 0;
    if (F > 1)
        add_animation(g, F, timing);
    g.j["buffers"] = json::array({{{"byteLength", (g.bin.size() + 3) / 4 * 4}},
                                  {{"byteLength", std::max<size_t>(g.fallback, 4)},
                                   {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}}});
    return serialise(g);
}

} // namespace

extern "C" dmc_status dmc_gltf_write_compact(const char *path, uint32_t V, uint32_t F, dmc_timing timing,
                                             const float *positions, const uint32_t *triangles, uint32_t T,
                                             const float *texcoords, dmc_error *err)
{
    if (!path || !positions || !V || !F || !T || !triangles || !(timing.fps > 0) || !std::isfinite(timing.fps) ||
        !(timing.sampling > 0) || !std::isfinite(timing.start_frame))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_gltf_write_compact: bad arguments");
    if (static_cast<uint64_t>(V) * F > (uint64_t{1} << 31) / 12)
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "%s: %u vertices x %u frames do not fit a GLB", path, V, F);
    for (size_t i = 0; i < static_cast<size_t>(T) * 3; i++)
        if (triangles[i] >= V)
            return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_gltf_write_compact: index %u beyond %u vertices",
                            triangles[i], V);
    try {
        std::vector<uint8_t> out = compact(V, F, timing, positions, triangles, T, texcoords);
        return dmc_write_bytes(path, out.data(), out.size(), err);
    } catch (const failure &f) {
        return dmc_fail(err, f.status, "%s: %s", path, f.message.c_str());
    } catch (const std::bad_alloc &) {
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "%s: out of memory writing the glTF", path);
    } catch (const std::exception &e) {
        return dmc_fail(err, DMC_ERROR_IO, "%s: %s", path, e.what());
    }
}
