/*
 * io_gltf.cpp - the bridge to tinygltf (Debian's libtinygltf, which holds the
 * implementation; nlohmann-json only for the pre-check of extensions): reads
 * glTF 2.0 into a dmc_gltf_scene (gltf_bake.h) and writes baked animations
 * back as glTF. C++11 (with gltf_scene.cpp the only C++), no exception leaves it.
 *
 * tinygltf parses the JSON and resolves buffers (GLB chunk, data URIs,
 * external files) but trusts accessors; every accessor is bounds-checked
 * here before a byte is read, so a broken file gives a message, not a crash.
 * Compressed storage is undone first (docs/GLTF.md): meshopt buffer views
 * with Debian's libmeshoptimizer, Draco primitives with Debian's libdraco,
 * every decoded size bounded by the declared counts and those by the
 * compressed bytes; quantised attributes are read as the integers they are.
 */
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <new>
#include <string>
#include <vector>

#include <draco/compression/decode.h>
#include <meshoptimizer.h>
#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

/* internal.h and io.h are C without extern "C" guards of their own */
extern "C" {
#include "internal.h"
#include "io.h"
}
#include "io_gltf.h"
#include "dmc_io.h"

#include "gltf_failure.h"

namespace {

using dmc_gltf_io::failure;
using dmc_gltf_io::fail;

/* Warnings: what was read but left out (dmc_gltf_warning). */
struct notes {
    std::vector<std::string> list;
    size_t total = 0;
    void add(const char *fmt, ...) DMC_PRINTF(2, 3);
};

void notes::add(const char *fmt, ...)
{
    char buf[400];
    va_list ap;
    total++;
    if (list.size() >= DMC_GLTF_MAX_WARNINGS - 1)
        return; /* the last slot says how many more (to_scene) */
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    list.push_back(buf);
}

/* ---- the JSON and its extensions ---- */

/* The JSON of a GLB (its first chunk) or of a .gltf, parsed. */
nlohmann::json parse_json(const uint8_t *data, size_t size, const std::string &name)
{
    std::string json;
    if (size >= 20 && !memcmp(data, "glTF", 4)) {
        uint32_t len = dmc_load_le32(data + 12);
        if (dmc_load_le32(data + 16) != 0x4E4F534Au || len > size - 20)
            fail(DMC_ERROR_FORMAT, "%s: the GLB's first chunk is not a complete JSON chunk", name.c_str());
        json.assign(reinterpret_cast<const char *>(data) + 20, len);
    } else {
        json.assign(reinterpret_cast<const char *>(data), size);
    }
    nlohmann::json j = nlohmann::json::parse(json, nullptr, false);
    if (j.is_discarded() || !j.is_object())
        fail(DMC_ERROR_FORMAT, "%s: not glTF (the JSON does not parse)", name.c_str());
    return j;
}

/* Extensions that change neither geometry nor animation: dmc reads
 * positions, skins, morph targets, TEXCOORD_0 and animations, and writes
 * no materials, so a file that requires one of these is read as if it did
 * not (documented in dmc_io.h and README.md; KHR_texture_transform is read
 * for quantised UVs: dequantise_uv). */
const char *const IGNORABLE_EXTENSIONS[] = {
    "KHR_materials_anisotropy", "KHR_materials_clearcoat", "KHR_materials_diffuse_transmission",
    "KHR_materials_dispersion", "KHR_materials_emissive_strength", "KHR_materials_ior",
    "KHR_materials_iridescence", "KHR_materials_pbrSpecularGlossiness", "KHR_materials_sheen",
    "KHR_materials_specular", "KHR_materials_transmission", "KHR_materials_unlit", "KHR_materials_variants",
    "KHR_materials_volume", "KHR_texture_transform", "KHR_texture_basisu", "EXT_texture_webp",
    "EXT_texture_avif", "MSFT_texture_dds", "KHR_lights_punctual", "EXT_lights_image_based",
    "KHR_xmp_json_ld", "KHR_xmp",
};

/* The extensions that change how geometry is stored, all read here:
 * quantised attributes (the node transform dequantises), meshopt-compressed
 * buffer views (decoded by Debian's libmeshoptimizer before any accessor is
 * read) and Draco-compressed primitives (decoded by Debian's libdraco). */
const char *const STORAGE_EXTENSIONS[] = {
    "KHR_mesh_quantization", "EXT_meshopt_compression", "KHR_meshopt_compression", "KHR_draco_mesh_compression",
};

/* Every required extension dmc does not know is refused (glTF 2.0, 3.12:
 * a loader must). */
void check_extensions(const nlohmann::json &j, const std::string &name)
{
    if (!j.contains("extensionsRequired") || !j["extensionsRequired"].is_array())
        return;
    std::string unknown;
    size_t count = 0;
    for (const auto &e : j["extensionsRequired"]) {
        if (!e.is_string())
            fail(DMC_ERROR_FORMAT, "%s: extensionsRequired holds something other than a name", name.c_str());
        std::string ext = e.get<std::string>();
        bool known = false;
        for (const char *k : IGNORABLE_EXTENSIONS)
            known = known || ext == k;
        for (const char *k : STORAGE_EXTENSIONS)
            known = known || ext == k;
        if (known)
            continue;
        unknown += (count++ ? ", " : "") + ext;
    }
    if (count)
        fail(DMC_ERROR_UNSUPPORTED, "%s: requires the glTF extension%s %s, which dmc does not implement",
             name.c_str(), count > 1 ? "s" : "", unknown.c_str());
}

/* ---- accessors ---- */

struct reader {
    const tinygltf::Model &m;
    std::string name;
    const nlohmann::json *json; /* the file's JSON (materials' texture transforms), or nullptr */

    size_t component_size(int type) const
    {
        switch (type) {
        case TINYGLTF_COMPONENT_TYPE_BYTE:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
        case TINYGLTF_COMPONENT_TYPE_SHORT:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
        case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
        default: return 0;
        }
    }

    /* One component as a double: floats as they are, integers as integers
     * or, when normalised, mapped to [0, 1] / [-1, 1] (glTF 3.11). */
    static double component(const uint8_t *p, int type, bool normalized)
    {
        switch (type) {
        case TINYGLTF_COMPONENT_TYPE_BYTE: {
            int8_t v = static_cast<int8_t>(p[0]);
            return normalized ? std::fmax(v / 127.0, -1.0) : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? p[0] / 255.0 : p[0];
        case TINYGLTF_COMPONENT_TYPE_SHORT: {
            int16_t v = static_cast<int16_t>(p[0] | (p[1] << 8));
            return normalized ? std::fmax(v / 32767.0, -1.0) : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            unsigned v = p[0] | (p[1] << 8);
            return normalized ? v / 65535.0 : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return dmc_load_le32(p);
        default: return dmc_bits_to_float(dmc_load_le32(p));
        }
    }

    double value(const uint8_t *p, const tinygltf::Accessor &a, const char *what, int index, size_t i) const
    {
        double v = component(p, a.componentType, a.normalized);
        if (!std::isfinite(v))
            fail(DMC_ERROR_BAD_DATA, "%s: %s: accessor %d element %zu is not finite", name.c_str(), what, index, i);
        return v;
    }

    /* The bytes of all the file's buffers. */
    size_t buffer_bytes() const
    {
        size_t n = 0;
        for (const tinygltf::Buffer &b : m.buffers)
            n += b.data.size();
        return n;
    }

    /* The bytes of `count` elements of `elem` bytes at `offset` in buffer
     * view `bv` (its stride when strided, else packed), after checking
     * that every one lies inside the view and the view inside its buffer. */
    const uint8_t *view(int bvi, size_t offset, size_t count, size_t elem, bool strided, const char *what, int index,
                        size_t *stride_out) const
    {
        if (bvi < 0 || static_cast<size_t>(bvi) >= m.bufferViews.size())
            fail(DMC_ERROR_FORMAT, "%s: %s: accessor %d: buffer view %d does not exist", name.c_str(), what, index, bvi);
        const tinygltf::BufferView &bv = m.bufferViews[bvi];
        if (bv.buffer < 0 || static_cast<size_t>(bv.buffer) >= m.buffers.size())
            fail(DMC_ERROR_FORMAT, "%s: %s: buffer view %d: buffer %d does not exist", name.c_str(), what, bvi, bv.buffer);
        const std::vector<unsigned char> &buf = m.buffers[bv.buffer].data;
        if (bv.byteOffset > buf.size() || bv.byteLength > buf.size() - bv.byteOffset)
            fail(DMC_ERROR_FORMAT, "%s: %s: buffer view %d (%zu bytes at %zu) lies outside its buffer of %zu bytes",
                 name.c_str(), what, bvi, bv.byteLength, bv.byteOffset, buf.size());
        size_t stride = strided && bv.byteStride ? bv.byteStride : elem;
        if (stride < elem)
            fail(DMC_ERROR_FORMAT, "%s: %s: buffer view %d: stride %zu is smaller than an element (%zu bytes)",
                 name.c_str(), what, bvi, stride, elem);
        if (count && (offset > bv.byteLength || (count - 1) > (bv.byteLength - offset) / stride ||
                      (count - 1) * stride + elem > bv.byteLength - offset))
            fail(DMC_ERROR_FORMAT, "%s: %s: accessor %d (%zu elements at byte %zu) runs past its buffer view of %zu bytes",
                 name.c_str(), what, index, count, offset, bv.byteLength);
        *stride_out = stride;
        return buf.data() + bv.byteOffset + offset;
    }

    /* Reads accessor `index` as doubles, checking that its type is one of
     * `types` (TINYGLTF_TYPE_*, 0-terminated), its component type one of
     * `components`, and that every byte it names lies inside its buffer. */
    std::vector<double> read(int index, const char *what, std::initializer_list<int> types,
                             std::initializer_list<int> components, size_t *count_out, int *type_out = nullptr) const
    {
        if (index < 0 || static_cast<size_t>(index) >= m.accessors.size())
            fail(DMC_ERROR_FORMAT, "%s: %s: accessor %d does not exist", name.c_str(), what, index);
        const tinygltf::Accessor &a = m.accessors[index];
        bool type_ok = false, comp_ok = false;
        for (int t : types)
            type_ok = type_ok || a.type == t;
        for (int c : components)
            comp_ok = comp_ok || a.componentType == c;
        if (!type_ok || !comp_ok)
            fail(DMC_ERROR_FORMAT, "%s: %s: accessor %d has type %d / component type %d, which is not allowed here",
                 name.c_str(), what, index, a.type, a.componentType);
        int ncomp = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type));
        size_t csize = component_size(a.componentType), elem = csize * static_cast<size_t>(ncomp);
        if (ncomp <= 0 || csize == 0)
            fail(DMC_ERROR_FORMAT, "%s: %s: accessor %d has an unknown type", name.c_str(), what, index);
        if (a.count > (1u << 28))
            fail(DMC_ERROR_TOO_LARGE, "%s: %s: accessor %d has %zu elements", name.c_str(), what, index, a.count);
        /* every count is checked against the bytes that hold it before
         * anything is allocated for it */
        size_t stride = 0;
        const uint8_t *base = nullptr;
        if (a.bufferView >= 0)
            base = view(a.bufferView, a.byteOffset, a.count, elem, true, what, index, &stride);
        else if (a.count * static_cast<size_t>(ncomp) * sizeof(double) > 64 * buffer_bytes() + (1u << 20))
            /* no buffer view: all zeros (glTF 3.6.2.1), a count no bytes
             * pay for; a real one matches attributes stored in the file */
            fail(DMC_ERROR_TOO_LARGE,
                 "%s: %s: accessor %d claims %zu elements without a buffer view, more than the file's %zu buffer "
                 "bytes can justify", name.c_str(), what, index, a.count, buffer_bytes());
        std::vector<double> out(a.count * static_cast<size_t>(ncomp), 0.0);
        *count_out = a.count;
        if (type_out)
            *type_out = a.type;
        if (base) {
            for (size_t i = 0; i < a.count; i++)
                for (int c = 0; c < ncomp; c++)
                    out[i * static_cast<size_t>(ncomp) + static_cast<size_t>(c)] =
                        value(base + i * stride + static_cast<size_t>(c) * csize, a, what, index, i);
        }
        if (a.sparse.isSparse) {
            /* sparse substitution (glTF 3.6.2.3): count increasing indices
             * and as many elements, tightly packed */
            size_t n = a.sparse.count > 0 ? static_cast<size_t>(a.sparse.count) : 0, isize = 0, stride = 0;
            int it = a.sparse.indices.componentType;
            isize = it == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE    ? 1
                    : it == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2
                    : it == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT   ? 4
                                                                   : 0;
            if (n == 0 || n > a.count || isize == 0 || a.sparse.indices.byteOffset < 0 || a.sparse.values.byteOffset < 0)
                fail(DMC_ERROR_FORMAT, "%s: %s: accessor %d: sparse count %d or index type %d is invalid", name.c_str(),
                     what, index, a.sparse.count, it);
            const uint8_t *ip = view(a.sparse.indices.bufferView, static_cast<size_t>(a.sparse.indices.byteOffset), n,
                                     isize, false, what, index, &stride);
            const uint8_t *vp = view(a.sparse.values.bufferView, static_cast<size_t>(a.sparse.values.byteOffset), n,
                                     elem, false, what, index, &stride);
            double prev = -1;
            for (size_t i = 0; i < n; i++) {
                double k = isize == 1 ? ip[i] : isize == 2 ? (ip[2 * i] | (ip[2 * i + 1] << 8)) : dmc_load_le32(ip + 4 * i);
                if (k <= prev || k >= static_cast<double>(a.count))
                    fail(DMC_ERROR_FORMAT, "%s: %s: accessor %d: sparse index %zu (%.0f) is out of order or range",
                         name.c_str(), what, index, i, k);
                prev = k;
                for (int c = 0; c < ncomp; c++)
                    out[static_cast<size_t>(k) * static_cast<size_t>(ncomp) + static_cast<size_t>(c)] =
                        value(vp + i * elem + static_cast<size_t>(c) * csize, a, what, index, i);
            }
        }
        return out;
    }
};

const std::initializer_list<int> FLOAT_ONLY = {TINYGLTF_COMPONENT_TYPE_FLOAT};
const std::initializer_list<int> FLOAT_OR_NORM = {TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                                                  TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_COMPONENT_TYPE_BYTE,
                                                  TINYGLTF_COMPONENT_TYPE_SHORT};
const std::initializer_list<int> UNSIGNED = {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                                             TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT};

/* ---- compressed storage: meshopt buffer views, Draco primitives ---- */

/* The name of the meshopt extension (EXT_ or KHR_, one layout) an object
 * carries, or nullptr. */
const char *meshopt_extension(const nlohmann::json &o)
{
    if (!o.is_object() || !o.contains("extensions") || !o["extensions"].is_object())
        return nullptr;
    const nlohmann::json &e = o["extensions"];
    return e.contains("EXT_meshopt_compression") ? "EXT_meshopt_compression"
           : e.contains("KHR_meshopt_compression") ? "KHR_meshopt_compression"
                                                   : nullptr;
}

/* An unsigned integer member: false when absent, a failure when not one. */
bool json_size(const nlohmann::json &o, const char *key, const char *what, const std::string &name, size_t *out)
{
    if (!o.contains(key))
        return false;
    if (!o[key].is_number_unsigned() || o[key].get<uint64_t>() > (uint64_t{1} << 40))
        fail(DMC_ERROR_FORMAT, "%s: %s: \"%s\" is not a byte count or index", name.c_str(), what, key);
    *out = static_cast<size_t>(o[key].get<uint64_t>());
    return true;
}

/* The bytes tinygltf is given: the same, except that meshopt fallback
 * buffers (data for loaders without the extension, which may be absent or
 * name a file that is not there) become an embedded 3-byte buffer, so that
 * nothing of them is loaded (the views into them are decoded from their
 * compressed copies: decode_meshopt), and that Draco primitives lose their
 * "indices" (an accessor without a buffer view, which tinygltf refuses;
 * undraco reads it from the JSON). A GLB keeps its BIN chunk. */
std::vector<uint8_t> for_tinygltf(const uint8_t *data, size_t size, nlohmann::json j, bool *changed)
{
    *changed = false;
    if (j.contains("buffers") && j["buffers"].is_array())
        for (nlohmann::json &b : j["buffers"]) {
            const char *ext = meshopt_extension(b);
            if (!ext || !b["extensions"][ext].is_object() || !b["extensions"][ext].contains("fallback") ||
                b["extensions"][ext]["fallback"] != true)
                continue;
            b["uri"] = "data:application/octet-stream;base64,AAAA";
            b["byteLength"] = 3;
            *changed = true;
        }
    if (j.contains("meshes") && j["meshes"].is_array())
        for (nlohmann::json &me : j["meshes"]) {
            if (!me.is_object() || !me.contains("primitives") || !me["primitives"].is_array())
                continue;
            for (nlohmann::json &pr : me["primitives"])
                if (pr.is_object() && pr.contains("extensions") && pr["extensions"].is_object() &&
                    pr["extensions"].contains("KHR_draco_mesh_compression") && pr.contains("indices")) {
                    pr.erase("indices");
                    *changed = true;
                }
        }
    if (!*changed)
        return {};
    std::string js = j.dump();
    std::vector<uint8_t> out;
    if (size >= 20 && !memcmp(data, "glTF", 4)) {
        size_t rest = 20 + static_cast<size_t>(dmc_load_le32(data + 12)); /* checked by parse_json */
        while (js.size() % 4)
            js.push_back(' ');
        out.resize(20 + js.size());
        memcpy(out.data(), data, 12);
        dmc_store_le32(out.data() + 12, static_cast<uint32_t>(js.size()));
        dmc_store_le32(out.data() + 16, 0x4E4F534Au);
        memcpy(out.data() + 20, js.data(), js.size());
        out.insert(out.end(), data + rest, data + size);
        dmc_store_le32(out.data() + 8, static_cast<uint32_t>(out.size()));
    } else {
        out.assign(js.begin(), js.end());
    }
    return out;
}

/* meshopt's codecs turn at most 64 bytes into one (a vertex block spends 2
 * header bits on 16 zero bytes; an index triangle at least 4 bits on 6 or
 * 12 bytes): a view claiming more than 64 times its compressed bytes, or
 * all views more than 64 times the file's buffer bytes, is refused before
 * anything is allocated for it. */
const size_t MESHOPT_MAX_RATIO = 64;

/* Decodes every meshopt-compressed buffer view into a buffer of its own
 * (added to the model), the view then pointing at it (byteOffset 0), so
 * that the accessors read it as any other. */
void decode_meshopt(tinygltf::Model &m, const nlohmann::json &j, const std::string &name, size_t file_bytes)
{
    if (!j.contains("bufferViews") || !j["bufferViews"].is_array() || j["bufferViews"].size() != m.bufferViews.size())
        return;
    size_t total = 0;
    for (size_t i = 0; i < m.bufferViews.size(); i++) {
        const char *ext = meshopt_extension(j["bufferViews"][i]);
        if (!ext)
            continue;
        const nlohmann::json &e = j["bufferViews"][i]["extensions"][ext];
        char what[96];
        snprintf(what, sizeof what, "buffer view %zu (%s)", i, ext);
        size_t buffer = 0, offset = 0, length = 0, stride = 0, count = 0;
        if (!e.is_object() || !json_size(e, "buffer", what, name, &buffer) || !json_size(e, "byteLength", what, name, &length) ||
            !json_size(e, "byteStride", what, name, &stride) || !json_size(e, "count", what, name, &count) ||
            !e.contains("mode") || !e["mode"].is_string())
            fail(DMC_ERROR_FORMAT, "%s: %s: buffer, byteLength, byteStride, count or mode is missing", name.c_str(), what);
        json_size(e, "byteOffset", what, name, &offset);
        std::string mode = e["mode"].get<std::string>();
        std::string filter = e.contains("filter") && e["filter"].is_string() ? e["filter"].get<std::string>() : "NONE";
        if (buffer >= m.buffers.size())
            fail(DMC_ERROR_FORMAT, "%s: %s: buffer %zu does not exist", name.c_str(), what, buffer);
        if (offset > m.buffers[buffer].data.size() || length > m.buffers[buffer].data.size() - offset)
            fail(DMC_ERROR_FORMAT, "%s: %s: its %zu compressed bytes at %zu lie outside buffer %zu of %zu bytes",
                 name.c_str(), what, length, offset, buffer, m.buffers[buffer].data.size());
        bool attributes = mode == "ATTRIBUTES", triangles = mode == "TRIANGLES", indices = mode == "INDICES";
        if (!attributes && !triangles && !indices)
            fail(DMC_ERROR_FORMAT, "%s: %s: mode \"%s\" is not ATTRIBUTES, TRIANGLES or INDICES", name.c_str(), what,
                 mode.c_str());
        if (attributes ? stride == 0 || stride > 256 || stride % 4 : stride != 2 && stride != 4)
            fail(DMC_ERROR_FORMAT, "%s: %s: byteStride %zu is not allowed in mode %s", name.c_str(), what, stride,
                 mode.c_str());
        if (triangles && count % 3)
            fail(DMC_ERROR_FORMAT, "%s: %s: %zu indices are not whole triangles", name.c_str(), what, count);
        if (filter != "NONE" &&
            (!attributes || (filter == "OCTAHEDRAL" ? stride != 4 && stride != 8
                             : filter == "QUATERNION" ? stride != 8
                             : filter == "EXPONENTIAL" ? stride % 4 != 0
                                                       : true))) {
            if (filter == "OCTAHEDRAL" || filter == "QUATERNION" || filter == "EXPONENTIAL")
                fail(DMC_ERROR_FORMAT, "%s: %s: filter %s does not go with mode %s and byteStride %zu", name.c_str(),
                     what, filter.c_str(), mode.c_str(), stride);
            fail(DMC_ERROR_UNSUPPORTED, "%s: %s: filter \"%.40s\" is not one dmc decodes (OCTAHEDRAL, QUATERNION, "
                 "EXPONENTIAL)", name.c_str(), what, filter.c_str());
        }
        /* count <= 2^40 and stride <= 256: the product cannot overflow */
        size_t bytes = count * stride;
        if (bytes != m.bufferViews[i].byteLength)
            fail(DMC_ERROR_FORMAT, "%s: %s: %zu elements of %zu bytes do not fill its byteLength %zu", name.c_str(),
                 what, count, stride, m.bufferViews[i].byteLength);
        if (bytes > MESHOPT_MAX_RATIO * length || bytes > MESHOPT_MAX_RATIO * file_bytes - total)
            fail(DMC_ERROR_TOO_LARGE, "%s: %s: %zu decoded bytes from %zu compressed ones, more than meshopt's codecs "
                 "can give (at most %zu times, and %zu times the file's buffers)", name.c_str(), what, bytes, length,
                 MESHOPT_MAX_RATIO, MESHOPT_MAX_RATIO);
        total += bytes;
        const unsigned char *src = m.buffers[buffer].data.data() + offset;
        /* the first byte names the codec and its version: the vertex
         * codec's version 1 (0xa1) is newer than Debian 12's decoder */
        unsigned version = length ? src[0] & 0x0F : 0;
        if (attributes && length && (src[0] & 0xF0) == 0xA0 && version > (MESHOPTIMIZER_VERSION >= 230 ? 1u : 0u))
            fail(DMC_ERROR_UNSUPPORTED, "%s: %s: encoded with version %u of meshopt's vertex codec, which the "
                 "meshoptimizer %d.%d library dmc uses does not decode", name.c_str(), what, version,
                 MESHOPTIMIZER_VERSION / 1000, MESHOPTIMIZER_VERSION % 1000 / 10);
        tinygltf::Buffer decoded;
        decoded.data.resize(bytes ? bytes : 1);
        int rc = attributes ? meshopt_decodeVertexBuffer(decoded.data.data(), count, stride, src, length)
                 : triangles ? meshopt_decodeIndexBuffer(decoded.data.data(), count, stride, src, length)
                             : meshopt_decodeIndexSequence(decoded.data.data(), count, stride, src, length);
        if (rc != 0)
            fail(DMC_ERROR_BAD_DATA, "%s: %s: its %zu compressed bytes do not decode as %zu elements of %zu bytes (mode "
                 "%s, meshopt error %d)", name.c_str(), what, length, count, stride, mode.c_str(), rc);
        if (filter == "OCTAHEDRAL")
            meshopt_decodeFilterOct(decoded.data.data(), count, stride);
        else if (filter == "QUATERNION")
            meshopt_decodeFilterQuat(decoded.data.data(), count, stride);
        else if (filter == "EXPONENTIAL")
            meshopt_decodeFilterExp(decoded.data.data(), count, stride);
        decoded.data.resize(bytes);
        m.buffers.push_back(std::move(decoded));
        m.bufferViews[i].buffer = static_cast<int>(m.buffers.size() - 1);
        m.bufferViews[i].byteOffset = 0;
        m.bufferViews[i].byteLength = bytes;
    }
}

/* Draco primitives declare their point and index counts in accessors
 * without buffer views; a count above this many per compressed byte is
 * refused before decoding (real files spend 1 to 20 bytes a vertex). */
const size_t DRACO_MAX_PER_BYTE = 64;

/* A Draco-decoded attribute as the accessor's own component type. */
template <class T> void draco_values(const draco::PointAttribute *att, const draco::Mesh &mesh, int ncomp,
                                     std::vector<unsigned char> &out, const char *what, const std::string &name,
                                     const std::string &attr)
{
    size_t n = mesh.num_points(), elem = sizeof(T) * static_cast<size_t>(ncomp);
    out.resize(n * elem);
    T v[16];
    for (size_t i = 0; i < n; i++) {
        if (!att->ConvertValue<T>(att->mapped_index(draco::PointIndex(static_cast<uint32_t>(i))),
                                  static_cast<int8_t>(ncomp), v))
            fail(DMC_ERROR_BAD_DATA, "%s: %s: Draco attribute %s point %zu does not convert to the accessor's type",
                 name.c_str(), what, attr.c_str(), i);
        memcpy(out.data() + i * elem, v, elem);
    }
}

/* Decodes primitive `pi` of mesh `mi` when it is Draco-compressed
 * (KHR_draco_mesh_compression): its attributes and indices become plain
 * accessors (new ones, in new buffers) in the model. */
void undraco(tinygltf::Model &m, const nlohmann::json &j, const reader &r, int mi, size_t pi)
{
    const std::string &name = r.name;
    tinygltf::Primitive &pr = m.meshes[mi].primitives[pi];
    if (!pr.extensions.count("KHR_draco_mesh_compression"))
        return;
    char what[64];
    snprintf(what, sizeof what, "mesh %d primitive %zu (Draco)", mi, pi);
    /* the extension and "indices" from the JSON (for_tinygltf hid them) */
    const nlohmann::json *e = nullptr;
    size_t indices = SIZE_MAX;
    if (j.contains("meshes") && j["meshes"].is_array() && static_cast<size_t>(mi) < j["meshes"].size() &&
        j["meshes"][mi].contains("primitives")) {
        const nlohmann::json &jp = j["meshes"][mi]["primitives"];
        if (jp.is_array() && pi < jp.size() && jp[pi].contains("extensions") &&
            jp[pi]["extensions"].contains("KHR_draco_mesh_compression"))
            e = &jp[pi]["extensions"]["KHR_draco_mesh_compression"];
        if (e && jp[pi].contains("indices") && (!json_size(jp[pi], "indices", what, name, &indices) ||
                                                indices >= m.accessors.size()))
            fail(DMC_ERROR_FORMAT, "%s: %s: its indices accessor does not exist", name.c_str(), what);
    }
    size_t bvi = 0;
    if (!e || !e->is_object() || !json_size(*e, "bufferView", what, name, &bvi) || !e->contains("attributes") ||
        !(*e)["attributes"].is_object())
        fail(DMC_ERROR_FORMAT, "%s: %s: its extension has no bufferView or no attributes", name.c_str(), what);
    if (!pr.targets.empty())
        fail(DMC_ERROR_UNSUPPORTED, "%s: %s has morph targets, which Draco does not compress and dmc cannot match to "
             "Draco's vertex order", name.c_str(), what);
    auto pos = pr.attributes.find("POSITION");
    if (pos == pr.attributes.end() || pos->second < 0 || static_cast<size_t>(pos->second) >= m.accessors.size())
        fail(DMC_ERROR_FORMAT, "%s: %s has no POSITION accessor", name.c_str(), what);
    if (bvi >= m.bufferViews.size())
        fail(DMC_ERROR_FORMAT, "%s: %s: buffer view %zu does not exist", name.c_str(), what, bvi);
    size_t stride = 0, length = m.bufferViews[bvi].byteLength;
    const uint8_t *bytes = r.view(static_cast<int>(bvi), 0, length, 1, false, what, pos->second, &stride);
    size_t points = m.accessors[pos->second].count;
    size_t index_count = indices != SIZE_MAX ? m.accessors[indices].count : 0;
    if (points > DRACO_MAX_PER_BYTE * length || index_count > 3 * DRACO_MAX_PER_BYTE * length ||
        points > (1u << 28) || index_count > (1u << 28))
        fail(DMC_ERROR_TOO_LARGE, "%s: %s: %zu points and %zu indices from %zu compressed bytes (at most %zu points "
             "and %zu triangles a byte)", name.c_str(), what, points, index_count, length, DRACO_MAX_PER_BYTE,
             DRACO_MAX_PER_BYTE);
    draco::DecoderBuffer buf;
    buf.Init(reinterpret_cast<const char *>(bytes), length);
    draco::Decoder dec;
    auto decoded = dec.DecodeMeshFromBuffer(&buf);
    if (!decoded.ok())
        fail(DMC_ERROR_BAD_DATA, "%s: %s: Draco cannot decode its %zu bytes: %.200s", name.c_str(), what, length,
             decoded.status().error_msg());
    const draco::Mesh &mesh = *decoded.value();
    if (mesh.num_points() != points || (indices != SIZE_MAX && static_cast<size_t>(mesh.num_faces()) * 3 != index_count))
        fail(DMC_ERROR_BAD_DATA, "%s: %s: Draco decodes %u points and %u triangles, the accessors say %zu and %zu indices",
             name.c_str(), what, static_cast<unsigned>(mesh.num_points()), static_cast<unsigned>(mesh.num_faces()),
             points, index_count);
    auto add = [&m](std::vector<unsigned char> &&data, const tinygltf::Accessor &like) {
        tinygltf::Buffer b;
        b.data = std::move(data);
        tinygltf::BufferView bv;
        bv.buffer = static_cast<int>(m.buffers.size());
        bv.byteLength = b.data.size();
        m.buffers.push_back(std::move(b));
        m.bufferViews.push_back(bv);
        tinygltf::Accessor a = like;
        a.bufferView = static_cast<int>(m.bufferViews.size() - 1);
        a.byteOffset = 0;
        a.sparse.isSparse = false;
        m.accessors.push_back(a);
        return static_cast<int>(m.accessors.size() - 1);
    };
    for (auto it = (*e)["attributes"].begin(); it != (*e)["attributes"].end(); ++it) {
        auto at = pr.attributes.find(it.key());
        if (at == pr.attributes.end())
            continue; /* compressed but not used by the primitive */
        if (!it.value().is_number_unsigned() || at->second < 0 || static_cast<size_t>(at->second) >= m.accessors.size())
            fail(DMC_ERROR_FORMAT, "%s: %s: attribute %.40s has no Draco id or no accessor", name.c_str(), what,
                 it.key().c_str());
        const draco::PointAttribute *att = mesh.GetAttributeByUniqueId(static_cast<uint32_t>(
            std::min<uint64_t>(it.value().get<uint64_t>(), 0xFFFFFFFFu)));
        const tinygltf::Accessor acc = m.accessors[at->second];
        int ncomp = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(acc.type));
        if (!att || ncomp <= 0 || ncomp > 16 || att->num_components() != ncomp || acc.count != points)
            fail(DMC_ERROR_BAD_DATA, "%s: %s: attribute %.40s: Draco has no attribute %llu of %d components for %zu "
                 "points", name.c_str(), what, it.key().c_str(), static_cast<unsigned long long>(it.value().get<uint64_t>()),
                 ncomp, acc.count);
        std::vector<unsigned char> data;
        switch (acc.componentType) {
        case TINYGLTF_COMPONENT_TYPE_BYTE: draco_values<int8_t>(att, mesh, ncomp, data, what, name, it.key()); break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: draco_values<uint8_t>(att, mesh, ncomp, data, what, name, it.key()); break;
        case TINYGLTF_COMPONENT_TYPE_SHORT: draco_values<int16_t>(att, mesh, ncomp, data, what, name, it.key()); break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: draco_values<uint16_t>(att, mesh, ncomp, data, what, name, it.key()); break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: draco_values<uint32_t>(att, mesh, ncomp, data, what, name, it.key()); break;
        case TINYGLTF_COMPONENT_TYPE_FLOAT: draco_values<float>(att, mesh, ncomp, data, what, name, it.key()); break;
        default:
            fail(DMC_ERROR_FORMAT, "%s: %s: attribute %.40s has component type %d", name.c_str(), what,
                 it.key().c_str(), acc.componentType);
        }
        at->second = add(std::move(data), acc);
    }
    std::vector<unsigned char> idx(static_cast<size_t>(mesh.num_faces()) * 12);
    for (uint32_t f = 0; f < mesh.num_faces(); f++)
        for (int k = 0; k < 3; k++)
            dmc_store_le32(idx.data() + 12 * static_cast<size_t>(f) + 4 * static_cast<size_t>(k),
                           mesh.face(draco::FaceIndex(f))[k].value());
    tinygltf::Accessor ia;
    ia.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    ia.type = TINYGLTF_TYPE_SCALAR;
    ia.count = static_cast<size_t>(mesh.num_faces()) * 3;
    pr.indices = add(std::move(idx), ia);
    pr.mode = TINYGLTF_MODE_TRIANGLES; /* Draco decodes triangles, also of a strip */
    pr.extensions.erase("KHR_draco_mesh_compression");
}

/* ---- copying into the C scene (allocated with the caller's allocator) ---- */

template <class T> T *alloc_array(const dmc_alloc *a, size_t n)
{
    T *p = static_cast<T *>(dmc_alloc_zeroed(a, n ? n : 1, sizeof(T)));
    if (!p)
        throw std::bad_alloc();
    return p;
}

template <class T, class S> T *copy_out(const dmc_alloc *a, const std::vector<S> &v)
{
    T *p = alloc_array<T>(a, v.size());
    for (size_t i = 0; i < v.size(); i++)
        p[i] = static_cast<T>(v[i]);
    return p;
}

/* Quantised texture coordinates (KHR_mesh_quantization) come with the
 * dequantisation in the material's KHR_texture_transform (gltfpack writes
 * it on every texture of the material): the first texture of TEXCOORD_0
 * that has one (base colour first) is applied, offset + rotation x scale,
 * as three.js does. */
void dequantise_uv(const reader &r, int material, std::vector<double> &uv)
{
    if (!r.json || material < 0 || !r.json->contains("materials") || !(*r.json)["materials"].is_array() ||
        static_cast<size_t>(material) >= (*r.json)["materials"].size())
        return;
    const nlohmann::json &mat = (*r.json)["materials"][static_cast<size_t>(material)];
    if (!mat.is_object())
        return;
    std::vector<const nlohmann::json *> infos;
    if (mat.contains("pbrMetallicRoughness") && mat["pbrMetallicRoughness"].is_object()) {
        const nlohmann::json &pbr = mat["pbrMetallicRoughness"];
        for (const char *k : {"baseColorTexture", "metallicRoughnessTexture"})
            if (pbr.contains(k))
                infos.push_back(&pbr[k]);
    }
    for (const char *k : {"normalTexture", "occlusionTexture", "emissiveTexture"})
        if (mat.contains(k))
            infos.push_back(&mat[k]);
    for (const nlohmann::json *ti : infos) {
        if (!ti->is_object() || (ti->contains("texCoord") && (*ti)["texCoord"] != 0) || !ti->contains("extensions") ||
            !(*ti)["extensions"].is_object() || !(*ti)["extensions"].contains("KHR_texture_transform"))
            continue;
        const nlohmann::json &t = (*ti)["extensions"]["KHR_texture_transform"];
        if (!t.is_object() || (t.contains("texCoord") && t["texCoord"] != 0))
            continue;
        double off[2] = {0, 0}, sc[2] = {1, 1}, rot = 0;
        auto pair = [&t](const char *k, double *out) {
            if (t.contains(k) && t[k].is_array() && t[k].size() == 2 && t[k][0].is_number() && t[k][1].is_number()) {
                out[0] = t[k][0].get<double>();
                out[1] = t[k][1].get<double>();
            }
        };
        pair("offset", off);
        pair("scale", sc);
        if (t.contains("rotation") && t["rotation"].is_number())
            rot = t["rotation"].get<double>();
        if (!std::isfinite(off[0] + off[1] + sc[0] + sc[1] + rot))
            fail(DMC_ERROR_BAD_DATA, "%s: material %d: KHR_texture_transform is not finite", r.name.c_str(), material);
        double c = std::cos(rot), s = std::sin(rot);
        for (size_t i = 0; i + 1 < uv.size(); i += 2) {
            double u = uv[i] * sc[0], v = uv[i + 1] * sc[1];
            uv[i] = off[0] + c * u + s * v;
            uv[i + 1] = off[1] - s * u + c * v;
        }
        return;
    }
}

void read_primitive(const reader &r, int mesh, size_t pi, const tinygltf::Primitive &pr, const dmc_alloc *a,
                    dmc_gltf_primitive *out)
{
    char what[64];
    snprintf(what, sizeof what, "mesh %d primitive %zu", mesh, pi);
    int mode = pr.mode < 0 ? TINYGLTF_MODE_TRIANGLES : pr.mode; /* points and lines were skipped by load */
    if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN)
        fail(DMC_ERROR_FORMAT, "%s: %s has mode %d, which glTF does not define", r.name.c_str(), what, mode);
    auto pos = pr.attributes.find("POSITION");
    if (pos == pr.attributes.end())
        fail(DMC_ERROR_FORMAT, "%s: %s has no POSITION", r.name.c_str(), what);
    size_t n = 0, c = 0;
    /* KHR_mesh_quantization: integer positions, normalised or not (the
     * node transform, or for a skin the inverse bind matrices, scale them) */
    std::vector<double> p = r.read(pos->second, what, {TINYGLTF_TYPE_VEC3}, FLOAT_OR_NORM, &n);
    if (n == 0)
        fail(DMC_ERROR_BAD_DATA, "%s: %s has no vertices", r.name.c_str(), what);
    out->vertex_count = static_cast<uint32_t>(n);
    out->positions = copy_out<float>(a, p);

    std::vector<double> idx;
    if (pr.indices >= 0) {
        idx = r.read(pr.indices, what, {TINYGLTF_TYPE_SCALAR}, UNSIGNED, &c);
    } else {
        idx.resize(n);
        for (size_t i = 0; i < n; i++)
            idx[i] = static_cast<double>(i);
    }
    std::vector<uint32_t> tris;
    for (size_t i = 0; i < idx.size(); i++)
        if (idx[i] >= static_cast<double>(n))
            fail(DMC_ERROR_BAD_DATA, "%s: %s: index %zu is %.0f, beyond its %zu vertices", r.name.c_str(), what, i,
                 idx[i], n);
    if (mode == TINYGLTF_MODE_TRIANGLES) {
        for (size_t i = 0; i + 2 < idx.size(); i += 3)
            for (int k = 0; k < 3; k++)
                tris.push_back(static_cast<uint32_t>(idx[i + k]));
    } else {
        /* strips alternate their winding, fans turn around their first vertex */
        for (size_t i = 2; i < idx.size(); i++) {
            uint32_t t[3];
            if (mode == TINYGLTF_MODE_TRIANGLE_FAN) {
                t[0] = static_cast<uint32_t>(idx[0]);
                t[1] = static_cast<uint32_t>(idx[i - 1]);
                t[2] = static_cast<uint32_t>(idx[i]);
            } else {
                bool odd = i % 2;
                t[0] = static_cast<uint32_t>(idx[i - 2]);
                t[1] = static_cast<uint32_t>(idx[odd ? i : i - 1]);
                t[2] = static_cast<uint32_t>(idx[odd ? i - 1 : i]);
            }
            tris.insert(tris.end(), t, t + 3);
        }
    }
    out->triangle_count = static_cast<uint32_t>(tris.size() / 3);
    out->triangles = copy_out<uint32_t>(a, tris);

    auto uv = pr.attributes.find("TEXCOORD_0");
    if (uv != pr.attributes.end()) {
        std::vector<double> t = r.read(uv->second, what, {TINYGLTF_TYPE_VEC2}, FLOAT_OR_NORM, &c);
        if (c != n)
            fail(DMC_ERROR_FORMAT, "%s: %s: TEXCOORD_0 has %zu elements for %zu vertices", r.name.c_str(), what, c, n);
        if (r.m.accessors[uv->second].componentType != TINYGLTF_COMPONENT_TYPE_FLOAT)
            dequantise_uv(r, pr.material, t);
        out->texcoords = copy_out<float>(a, t);
    }

    auto j0 = pr.attributes.find("JOINTS_0"), w0 = pr.attributes.find("WEIGHTS_0");
    if ((j0 == pr.attributes.end()) != (w0 == pr.attributes.end()))
        fail(DMC_ERROR_FORMAT, "%s: %s has JOINTS_0 without WEIGHTS_0 or the other way round", r.name.c_str(), what);
    if (j0 != pr.attributes.end()) {
        auto j1 = pr.attributes.find("JOINTS_1"), w1 = pr.attributes.find("WEIGHTS_1");
        bool two = j1 != pr.attributes.end() && w1 != pr.attributes.end();
        size_t inf = two ? 8 : 4;
        std::vector<uint32_t> joints(n * inf);
        std::vector<float> weights(n * inf);
        for (size_t set = 0; set < (two ? 2u : 1u); set++) {
            int ja = set ? j1->second : j0->second, wa = set ? w1->second : w0->second;
            size_t cj = 0, cw = 0;
            std::vector<double> jv = r.read(ja, what, {TINYGLTF_TYPE_VEC4},
                                            {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT}, &cj);
            std::vector<double> wv = r.read(wa, what, {TINYGLTF_TYPE_VEC4}, FLOAT_OR_NORM, &cw);
            if (cj != n || cw != n)
                fail(DMC_ERROR_FORMAT, "%s: %s: JOINTS_%zu / WEIGHTS_%zu have %zu / %zu elements for %zu vertices",
                     r.name.c_str(), what, set, set, cj, cw, n);
            for (size_t v = 0; v < n; v++)
                for (size_t k = 0; k < 4; k++) {
                    joints[v * inf + set * 4 + k] = static_cast<uint32_t>(jv[v * 4 + k]);
                    weights[v * inf + set * 4 + k] = static_cast<float>(wv[v * 4 + k]);
                    if (wv[v * 4 + k] < 0)
                        fail(DMC_ERROR_BAD_DATA, "%s: %s: vertex %zu has a negative joint weight", r.name.c_str(),
                             what, v);
                }
        }
        out->influences = static_cast<uint32_t>(inf);
        out->joints = copy_out<uint32_t>(a, joints);
        out->joint_weights = copy_out<float>(a, weights);
    }

    if (!pr.targets.empty()) {
        if (pr.targets.size() > 4096)
            fail(DMC_ERROR_TOO_LARGE, "%s: %s has %zu morph targets", r.name.c_str(), what, pr.targets.size());
        std::vector<double> all(pr.targets.size() * n * 3, 0.0);
        for (size_t t = 0; t < pr.targets.size(); t++) {
            auto tp = pr.targets[t].find("POSITION");
            if (tp == pr.targets[t].end())
                continue; /* a target that moves only normals */
            std::vector<double> d = r.read(tp->second, what, {TINYGLTF_TYPE_VEC3}, FLOAT_OR_NORM, &c);
            if (c != n)
                fail(DMC_ERROR_FORMAT, "%s: %s: morph target %zu has %zu positions for %zu vertices", r.name.c_str(),
                     what, t, c, n);
            std::copy(d.begin(), d.end(), all.begin() + static_cast<std::ptrdiff_t>(t * n * 3));
        }
        out->target_count = static_cast<uint32_t>(pr.targets.size());
        out->targets = copy_out<float>(a, all);
    }
}

/* dropped[n]: node n's mesh has only points and lines (its weights
 * channels have nothing to move). */
void read_clip(const reader &r, size_t ai, const tinygltf::Animation &an, const std::vector<char> &dropped,
               const dmc_alloc *a, dmc_gltf_clip *out)
{
    char what[64];
    snprintf(what, sizeof what, "animation %zu", ai);
    out->name = alloc_array<char>(a, an.name.size() + 1);
    memcpy(out->name, an.name.c_str(), an.name.size() + 1);
    out->sampler_count = static_cast<uint32_t>(an.samplers.size());
    out->samplers = alloc_array<dmc_gltf_sampler>(a, an.samplers.size());
    out->start = HUGE_VAL;
    out->end = -HUGE_VAL;
    for (size_t i = 0; i < an.samplers.size(); i++) {
        const tinygltf::AnimationSampler &s = an.samplers[i];
        dmc_gltf_sampler *o = &out->samplers[i];
        size_t keys = 0, values = 0;
        int type = 0;
        std::vector<double> t = r.read(s.input, what, {TINYGLTF_TYPE_SCALAR}, FLOAT_ONLY, &keys);
        std::vector<double> v = r.read(s.output, what, {TINYGLTF_TYPE_SCALAR, TINYGLTF_TYPE_VEC3, TINYGLTF_TYPE_VEC4},
                                       FLOAT_OR_NORM, &values, &type);
        o->interpolation = s.interpolation == "STEP" ? DMC_GLTF_STEP
                           : s.interpolation == "CUBICSPLINE" ? DMC_GLTF_CUBICSPLINE
                                                              : DMC_GLTF_LINEAR;
        size_t per_key = o->interpolation == DMC_GLTF_CUBICSPLINE ? 3 : 1;
        if (keys == 0 || v.size() % (keys * per_key) != 0 || v.empty())
            fail(DMC_ERROR_FORMAT, "%s sampler %zu: %zu output values do not divide into %zu keys%s", what, i,
                 v.size(), keys, per_key == 3 ? " x 3 (CUBICSPLINE)" : "");
        o->key_count = static_cast<uint32_t>(keys);
        o->width = static_cast<uint32_t>(v.size() / (keys * per_key));
        o->times = copy_out<float>(a, t);
        o->values = copy_out<float>(a, v);
        if (t.front() < out->start)
            out->start = t.front();
        if (t.back() > out->end)
            out->end = t.back();
    }
    std::vector<dmc_gltf_channel> ch;
    for (size_t i = 0; i < an.channels.size(); i++) {
        const tinygltf::AnimationChannel &c = an.channels[i];
        const std::string &p = c.target_path;
        uint32_t path = p == "translation" ? DMC_GLTF_TRANSLATION
                        : p == "rotation"  ? DMC_GLTF_ROTATION
                        : p == "scale"     ? DMC_GLTF_SCALE
                        : p == "weights"   ? DMC_GLTF_WEIGHTS
                                           : 99;
        if (path == 99 || c.target_node < 0)
            continue; /* pointer targets (KHR_animation_pointer) do not move vertices */
        if (path == DMC_GLTF_WEIGHTS && static_cast<size_t>(c.target_node) < dropped.size() && dropped[c.target_node])
            continue;
        if (c.sampler < 0 || static_cast<size_t>(c.sampler) >= an.samplers.size())
            fail(DMC_ERROR_FORMAT, "%s: %s channel %zu: sampler %d does not exist", r.name.c_str(), what, i, c.sampler);
        ch.push_back(dmc_gltf_channel{static_cast<uint32_t>(c.target_node), path, static_cast<uint32_t>(c.sampler)});
    }
    if (an.samplers.empty()) {
        out->start = out->end = 0;
    }
    out->channel_count = static_cast<uint32_t>(ch.size());
    out->channels = alloc_array<dmc_gltf_channel>(a, ch.size());
    std::copy(ch.begin(), ch.end(), out->channels);
}

bool no_images(tinygltf::Image *, const int, std::string *, std::string *, int, int, const unsigned char *, int, void *)
{
    return true; /* textures are not needed to bake positions */
}

/* tinygltf's parse of the bytes, buffers resolved. */
void load_model(const uint8_t *data, size_t size, const char *base_dir, const std::string &name, tinygltf::Model &m)
{
    tinygltf::TinyGLTF loader;
    std::string err, warn;
    loader.SetImageLoader(no_images, nullptr);
    bool glb = size >= 4 && !memcmp(data, "glTF", 4), ok;
    if (size > 0xFFFFFFFFu)
        fail(DMC_ERROR_TOO_LARGE, "%s: %zu bytes", name.c_str(), size);
    std::string dir = base_dir ? base_dir : "/nonexistent-dmc-base-dir";
    if (glb)
        ok = loader.LoadBinaryFromMemory(&m, &err, &warn, data, static_cast<unsigned int>(size), dir);
    else
        ok = loader.LoadASCIIFromString(&m, &err, &warn, reinterpret_cast<const char *>(data),
                                        static_cast<unsigned int>(size), dir);
    if (!ok) {
        while (!err.empty() && (err.back() == '\n' || err.back() == ' '))
            err.pop_back();
        for (char &ch : err)
            if (ch == '\n')
                ch = ';';
        fail(DMC_ERROR_FORMAT, "%s: not a readable glTF: %.300s", name.c_str(), err.c_str());
    }
}

/* load_model on the bytes for_tinygltf gives, meshopt-compressed buffer
 * views decoded. */
void load_decoded(const uint8_t *data, size_t size, const char *base_dir, const std::string &name,
                  const nlohmann::json &j, tinygltf::Model &m)
{
    bool changed = false;
    std::vector<uint8_t> alt = for_tinygltf(data, size, j, &changed);
    if (changed)
        load_model(alt.data(), alt.size(), base_dir, name, m);
    else
        load_model(data, size, base_dir, name, m);
    size_t file_bytes = 0;
    for (const tinygltf::Buffer &b : m.buffers)
        file_bytes += b.data.size();
    decode_meshopt(m, j, name, file_bytes);
}

const char *mode_name(int mode)
{
    return mode == TINYGLTF_MODE_POINTS ? "points" : mode == TINYGLTF_MODE_LINE ? "lines"
           : mode == TINYGLTF_MODE_LINE_LOOP ? "a line loop" : "a line strip";
}

void load(const uint8_t *data, size_t size, const char *base_dir, const std::string &name, const dmc_alloc *a,
          dmc_gltf_scene *sc, notes &warn)
{
    nlohmann::json j = parse_json(data, size, name);
    check_extensions(j, name);
    tinygltf::Model m;
    load_decoded(data, size, base_dir, name, j, m);
    reader r{m, name, &j};

    sc->node_count = static_cast<uint32_t>(m.nodes.size());
    sc->nodes = alloc_array<dmc_gltf_node>(a, m.nodes.size());
    for (size_t i = 0; i < m.nodes.size(); i++) {
        const tinygltf::Node &n = m.nodes[i];
        dmc_gltf_node *o = &sc->nodes[i];
        o->parent = -1;
        o->mesh = n.mesh;
        o->skin = n.skin;
        o->s[0] = o->s[1] = o->s[2] = 1;
        o->r[3] = 1;
        if (n.translation.size() == 3)
            std::copy(n.translation.begin(), n.translation.end(), o->t);
        if (n.rotation.size() == 4)
            std::copy(n.rotation.begin(), n.rotation.end(), o->r);
        if (n.scale.size() == 3)
            std::copy(n.scale.begin(), n.scale.end(), o->s);
        if (n.matrix.size() == 16) {
            o->has_matrix = 1;
            std::copy(n.matrix.begin(), n.matrix.end(), o->matrix);
        }
        if (n.mesh < -1 || n.skin < -1)
            fail(DMC_ERROR_FORMAT, "%s: node %zu has a negative mesh or skin index", name.c_str(), i);
        if (!n.weights.empty()) {
            o->weight_count = static_cast<uint32_t>(n.weights.size());
            o->weights = copy_out<double>(a, n.weights);
        }
    }
    for (size_t i = 0; i < m.nodes.size(); i++)
        for (int c : m.nodes[i].children) {
            if (c < 0 || static_cast<size_t>(c) >= m.nodes.size())
                fail(DMC_ERROR_BAD_DATA, "%s: node %zu has child %d, which does not exist", name.c_str(), i, c);
            if (sc->nodes[c].parent >= 0 || static_cast<size_t>(c) == i)
                fail(DMC_ERROR_BAD_DATA, "%s: node %d has more than one parent", name.c_str(), c);
            sc->nodes[c].parent = static_cast<int32_t>(i);
        }

    sc->mesh_count = static_cast<uint32_t>(m.meshes.size());
    sc->meshes = alloc_array<dmc_gltf_mesh>(a, m.meshes.size());
    for (size_t i = 0; i < m.meshes.size(); i++) {
        const tinygltf::Mesh &me = m.meshes[i];
        dmc_gltf_mesh *o = &sc->meshes[i];
        o->primitive_count = static_cast<uint32_t>(me.primitives.size());
        o->primitives = alloc_array<dmc_gltf_primitive>(a, me.primitives.size());
        if (!me.weights.empty()) {
            o->weight_count = static_cast<uint32_t>(me.weights.size());
            o->weights = copy_out<double>(a, me.weights);
        }
    }
    /* only the meshes the scene shows are read (others may be broken or huge) */
    std::vector<int> roots;
    if (!m.scenes.empty()) {
        size_t s = m.defaultScene >= 0 && static_cast<size_t>(m.defaultScene) < m.scenes.size() ? m.defaultScene : 0;
        roots = m.scenes[s].nodes;
    } else {
        for (size_t i = 0; i < m.nodes.size(); i++)
            if (sc->nodes[i].parent < 0)
                roots.push_back(static_cast<int>(i));
    }
    /* depth-first pre-order: a root's subtree before the next root's */
    std::vector<char> seen(m.nodes.size(), 0), mesh_read(m.meshes.size(), 0);
    std::vector<uint32_t> ordered;
    for (int root : roots) {
        std::vector<int> stack{root};
        while (!stack.empty()) {
            int n = stack.back();
            stack.pop_back();
            if (n < 0 || static_cast<size_t>(n) >= m.nodes.size())
                fail(DMC_ERROR_BAD_DATA, "%s: the scene lists node %d, which does not exist", name.c_str(), n);
            if (seen[n])
                fail(DMC_ERROR_BAD_DATA, "%s: node %d is reached twice from the scene's roots", name.c_str(), n);
            seen[n] = 1;
            if (m.nodes[n].mesh >= 0)
                ordered.push_back(static_cast<uint32_t>(n));
            for (auto c = m.nodes[n].children.rbegin(); c != m.nodes[n].children.rend(); ++c)
                stack.push_back(*c);
        }
    }
    /* mesh_state: 0 not read, 1 read, 2 only points and lines (skipped:
     * its nodes are no mesh nodes here) */
    std::vector<char> mesh_state(m.meshes.size(), 0), dropped(m.nodes.size(), 0);
    std::vector<uint32_t> instances;
    size_t skipped = 0;
    for (uint32_t n : ordered) {
        int mi = m.nodes[n].mesh;
        if (static_cast<size_t>(mi) >= m.meshes.size())
            fail(DMC_ERROR_BAD_DATA, "%s: node %u refers to mesh %d, which does not exist", name.c_str(), n, mi);
        if (m.nodes[n].skin >= 0 && static_cast<size_t>(m.nodes[n].skin) >= m.skins.size())
            fail(DMC_ERROR_BAD_DATA, "%s: node %u refers to skin %d, which does not exist", name.c_str(), n,
                 m.nodes[n].skin);
        if (!mesh_state[mi]) {
            const tinygltf::Mesh &me = m.meshes[mi];
            dmc_gltf_mesh *o = &sc->meshes[mi];
            uint32_t kept = 0;
            if (me.primitives.empty())
                fail(DMC_ERROR_BAD_DATA, "%s: mesh %d has no primitives", name.c_str(), mi);
            for (size_t p = 0; p < me.primitives.size(); p++) {
                int mode = me.primitives[p].mode;
                if (mode >= TINYGLTF_MODE_POINTS && mode <= TINYGLTF_MODE_LINE_STRIP) {
                    warn.add("%s: mesh %d primitive %zu is %s (mode %d): skipped, dmc codes triangles",
                             name.c_str(), mi, p, mode_name(mode), mode);
                    skipped++;
                    continue;
                }
                undraco(m, j, r, mi, p);
                read_primitive(r, mi, p, me.primitives[p], a, &o->primitives[kept++]);
            }
            o->primitive_count = kept; /* the slots after kept were never filled */
            mesh_state[mi] = kept ? 1 : 2;
            if (!kept) { /* no morph targets left for its default weights */
                dmc_free(a, o->weights);
                o->weights = nullptr;
                o->weight_count = 0;
            }
        }
        if (mesh_state[mi] == 1) {
            instances.push_back(n);
        } else {
            dmc_gltf_node *node = &sc->nodes[n];
            node->mesh = node->skin = -1;
            dmc_free(a, node->weights);
            node->weights = nullptr;
            node->weight_count = 0;
            dropped[n] = 1;
        }
    }
    if (instances.empty() && skipped)
        fail(DMC_ERROR_UNSUPPORTED, "%s: the scene's meshes have only points and lines (%zu primitive%s); dmc "
             "codes triangle meshes", name.c_str(), skipped, skipped > 1 ? "s" : "");
    sc->instance_count = static_cast<uint32_t>(instances.size());
    sc->instances = copy_out<uint32_t>(a, instances);

    sc->skin_count = static_cast<uint32_t>(m.skins.size());
    sc->skins = alloc_array<dmc_gltf_skin>(a, m.skins.size());
    for (size_t i = 0; i < m.skins.size(); i++) {
        const tinygltf::Skin &s = m.skins[i];
        dmc_gltf_skin *o = &sc->skins[i];
        std::vector<double> ibm(s.joints.size() * 16, 0.0);
        for (size_t j = 0; j < s.joints.size(); j++)
            for (int k = 0; k < 4; k++)
                ibm[j * 16 + static_cast<size_t>(k) * 5] = 1.0;
        if (s.inverseBindMatrices >= 0) {
            size_t c = 0;
            char what[32];
            snprintf(what, sizeof what, "skin %zu", i);
            std::vector<double> v = r.read(s.inverseBindMatrices, what, {TINYGLTF_TYPE_MAT4}, FLOAT_ONLY, &c);
            if (c < s.joints.size())
                fail(DMC_ERROR_FORMAT, "%s: skin %zu has %zu inverse bind matrices for %zu joints", name.c_str(), i, c,
                     s.joints.size());
            std::copy(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(ibm.size()), ibm.begin());
        }
        for (int j : s.joints)
            if (j < 0)
                fail(DMC_ERROR_BAD_DATA, "%s: skin %zu has a negative joint", name.c_str(), i);
        o->joint_count = static_cast<uint32_t>(s.joints.size());
        o->joints = copy_out<uint32_t>(a, s.joints);
        o->inverse_bind = copy_out<double>(a, ibm);
    }

    sc->clip_count = static_cast<uint32_t>(m.animations.size());
    sc->clips = alloc_array<dmc_gltf_clip>(a, m.animations.size());
    for (size_t i = 0; i < m.animations.size(); i++)
        read_clip(r, i, m.animations[i], dropped, a, &sc->clips[i]);
}

/* ---- listing only (DMC_GLTF_CLIPS_ONLY) ---- */

/* Clip names and times from the JSON: each sampler's input accessor's min
 * and max (which glTF requires); the key times themselves, through
 * tinygltf and the buffers, only for accessors without them. Nothing else
 * is read, so files whose meshes or buffers dmc cannot read still list. */
void load_clips_only(const uint8_t *data, size_t size, const char *base_dir, const std::string &name,
                     const dmc_alloc *a, dmc_gltf_scene *sc)
{
    nlohmann::json j = parse_json(data, size, name);
    sc->clips_only = 1;
    if (!j.contains("animations"))
        return;
    const nlohmann::json &anims = j["animations"];
    if (!anims.is_array())
        fail(DMC_ERROR_FORMAT, "%s: \"animations\" is not an array", name.c_str());
    const nlohmann::json empty = nlohmann::json::array();
    const nlohmann::json &acc = j.contains("accessors") && j["accessors"].is_array() ? j["accessors"] : empty;
    sc->clips = alloc_array<dmc_gltf_clip>(a, anims.size());
    sc->clip_count = static_cast<uint32_t>(anims.size());
    std::vector<std::pair<size_t, size_t>> need; /* (clip, accessor) read from the buffers */
    for (size_t i = 0; i < anims.size(); i++) {
        const nlohmann::json &an = anims[i];
        dmc_gltf_clip *o = &sc->clips[i];
        if (!an.is_object())
            fail(DMC_ERROR_FORMAT, "%s: animation %zu is not an object", name.c_str(), i);
        std::string nm = an.contains("name") && an["name"].is_string() ? an["name"].get<std::string>() : "";
        o->name = alloc_array<char>(a, nm.size() + 1);
        memcpy(o->name, nm.c_str(), nm.size() + 1);
        o->start = HUGE_VAL;
        o->end = -HUGE_VAL;
        if (!an.contains("samplers") || !an["samplers"].is_array() || an["samplers"].empty()) {
            o->start = o->end = 0;
            continue;
        }
        const nlohmann::json &samplers = an["samplers"];
        for (size_t k = 0; k < samplers.size(); k++) {
            const nlohmann::json &sm = samplers[k];
            if (!sm.is_object() || !sm.contains("input") || !sm["input"].is_number_unsigned() ||
                sm["input"].get<uint64_t>() >= acc.size() || !acc[sm["input"].get<size_t>()].is_object())
                fail(DMC_ERROR_FORMAT, "%s: animation %zu sampler %zu: its input is not an accessor", name.c_str(),
                     i, k);
            size_t ai = sm["input"].get<size_t>();
            const nlohmann::json &ac = acc[ai];
            if (ac.contains("min") && ac.contains("max") && ac["min"].is_array() && ac["max"].is_array() &&
                ac["min"].size() == 1 && ac["max"].size() == 1 && ac["min"][0].is_number() &&
                ac["max"][0].is_number()) {
                double lo = ac["min"][0].get<double>(), hi = ac["max"][0].get<double>();
                if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi)
                    fail(DMC_ERROR_BAD_DATA, "%s: animation %zu sampler %zu: accessor %zu's min %g and max %g are "
                         "no time range", name.c_str(), i, k, ai, lo, hi);
                o->start = std::fmin(o->start, lo);
                o->end = std::fmax(o->end, hi);
            } else {
                need.emplace_back(i, ai);
            }
        }
    }
    if (need.empty())
        return;
    tinygltf::Model m;
    load_decoded(data, size, base_dir, name, j, m);
    reader r{m, name, &j};
    for (const auto &n : need) {
        char what[64];
        size_t keys = 0;
        snprintf(what, sizeof what, "animation %zu", n.first);
        std::vector<double> t = r.read(static_cast<int>(n.second), what, {TINYGLTF_TYPE_SCALAR}, FLOAT_ONLY, &keys);
        if (t.empty())
            fail(DMC_ERROR_BAD_DATA, "%s: %s: accessor %zu has no key times", name.c_str(), what, n.second);
        dmc_gltf_clip *o = &sc->clips[n.first];
        o->start = std::fmin(o->start, *std::min_element(t.begin(), t.end()));
        o->end = std::fmax(o->end, *std::max_element(t.begin(), t.end()));
    }
}

/* The warnings into the scene (its allocator), the last slot saying how
 * many more there were. */
void to_scene(const notes &warn, const dmc_alloc *a, dmc_gltf_scene *sc)
{
    std::vector<std::string> list = warn.list;
    if (warn.total > list.size()) {
        char buf[96];
        snprintf(buf, sizeof buf, "%zu more warnings not shown", warn.total - list.size());
        list.push_back(buf);
    }
    if (list.empty())
        return;
    sc->warnings = alloc_array<char *>(a, list.size());
    for (const std::string &w : list) {
        char *c = alloc_array<char>(a, w.size() + 1);
        memcpy(c, w.c_str(), w.size() + 1);
        sc->warnings[sc->warning_count++] = c;
    }
}

/* ---- writing ---- */

int add_view(tinygltf::Model &m, std::vector<unsigned char> &bin, const void *data, size_t bytes, int target)
{
    while (bin.size() % 4)
        bin.push_back(0);
    tinygltf::BufferView bv;
    bv.buffer = 0;
    bv.byteOffset = bin.size();
    bv.byteLength = bytes;
    bv.target = target;
    const unsigned char *p = static_cast<const unsigned char *>(data);
    bin.insert(bin.end(), p, p + bytes);
    m.bufferViews.push_back(bv);
    return static_cast<int>(m.bufferViews.size() - 1);
}

int add_accessor(tinygltf::Model &m, int view, int comp, size_t count, int type, const float *minmax_src = nullptr)
{
    tinygltf::Accessor a;
    a.bufferView = view;
    a.componentType = comp;
    a.count = count;
    a.type = type;
    if (minmax_src) {
        /* POSITION accessors must give their bounds (glTF 3.7.2.1) */
        std::vector<double> lo(3, HUGE_VAL), hi(3, -HUGE_VAL);
        for (size_t i = 0; i < count; i++)
            for (int k = 0; k < 3; k++) {
                lo[k] = std::fmin(lo[k], minmax_src[3 * i + k]);
                hi[k] = std::fmax(hi[k], minmax_src[3 * i + k]);
            }
        a.minValues = lo;
        a.maxValues = hi;
    }
    m.accessors.push_back(a);
    return static_cast<int>(m.accessors.size() - 1);
}

void write(const char *path, bool binary, uint32_t V, uint32_t F, dmc_timing timing, const float *pos,
           const uint32_t *tris, uint32_t T, const float *uv)
{
    tinygltf::Model m;
    std::vector<unsigned char> bin;
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    if (V <= 65535) {
        std::vector<uint16_t> idx(tris, tris + static_cast<size_t>(T) * 3);
        prim.indices = add_accessor(m, add_view(m, bin, idx.data(), idx.size() * 2, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                                    TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, idx.size(), TINYGLTF_TYPE_SCALAR);
    } else {
        prim.indices = add_accessor(m, add_view(m, bin, tris, static_cast<size_t>(T) * 12, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                                    TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, static_cast<size_t>(T) * 3, TINYGLTF_TYPE_SCALAR);
    }
    prim.attributes["POSITION"] = add_accessor(m, add_view(m, bin, pos, static_cast<size_t>(V) * 12, TINYGLTF_TARGET_ARRAY_BUFFER),
                                               TINYGLTF_COMPONENT_TYPE_FLOAT, V, TINYGLTF_TYPE_VEC3, pos);
    if (uv)
        prim.attributes["TEXCOORD_0"] = add_accessor(m, add_view(m, bin, uv, static_cast<size_t>(V) * 8, TINYGLTF_TARGET_ARRAY_BUFFER),
                                                     TINYGLTF_COMPONENT_TYPE_FLOAT, V, TINYGLTF_TYPE_VEC2);
    tinygltf::Mesh mesh;
    /* frame f > 0 is a morph target: its displacement from frame 0; all
     * targets in one buffer view (one JSON entry instead of F - 1) */
    if (F > 1) {
        size_t n = static_cast<size_t>(V) * 3;
        std::vector<float> d(n * (F - 1));
        for (uint32_t f = 1; f < F; f++) {
            const float *p = pos + static_cast<size_t>(f) * n;
            for (size_t i = 0; i < n; i++)
                d[(f - 1) * n + i] = p[i] - pos[i];
        }
        int view = add_view(m, bin, d.data(), d.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER);
        m.bufferViews[view].byteStride = 12; /* required when accessors share a view */
        for (uint32_t f = 1; f < F; f++) {
            std::map<std::string, int> target;
            int acc = add_accessor(m, view, TINYGLTF_COMPONENT_TYPE_FLOAT, V, TINYGLTF_TYPE_VEC3, d.data() + (f - 1) * n);
            m.accessors[acc].byteOffset = (f - 1) * n * 4;
            target["POSITION"] = acc;
            prim.targets.push_back(target);
            mesh.weights.push_back(0.0);
        }
    }
    mesh.primitives.push_back(prim);
    mesh.name = "dmc";
    m.meshes.push_back(mesh);
    tinygltf::Node node;
    node.mesh = 0;
    node.name = "dmc";
    m.nodes.push_back(node);
    tinygltf::Scene scene;
    scene.nodes.push_back(0);
    m.scenes.push_back(scene);
    m.defaultScene = 0;
    if (F > 1) {
        /* STEP weights: at key f, weight 1 on target f - 1 and 0 elsewhere,
         * as a sparse accessor (F - 1 ones over F (F - 1) zeros), so the
         * animation costs 8 bytes per frame instead of 4 (F - 1) */
        std::vector<float> times(F), ones(F - 1, 1.0f);
        std::vector<uint32_t> where(F - 1);
        double start = timing.start_frame / timing.fps, step = timing.sampling / timing.fps;
        if (!(start >= 0))
            start = 0; /* glTF key times are not negative (3.11) */
        for (uint32_t f = 0; f < F; f++) {
            /* frame f at (start_frame + f sampling) / fps: a clip baked
             * from 0.0417 s starts there again; rounded down, so that a
             * player (or dmc_gltf_bake) sampling at exactly start + f / fps
             * (in double) sees key f, not key f - 1 */
            double exact = start + f * step;
            times[f] = static_cast<float>(exact);
            if (static_cast<double>(times[f]) > exact)
                times[f] = std::nextafter(times[f], -1.0f);
            if (f)
                where[f - 1] = f * (F - 1) + f - 1;
        }
        int in = add_accessor(m, add_view(m, bin, times.data(), times.size() * 4, 0), TINYGLTF_COMPONENT_TYPE_FLOAT, F,
                              TINYGLTF_TYPE_SCALAR);
        m.accessors[in].minValues = {times.front()};
        m.accessors[in].maxValues = {times.back()};
        int out = add_accessor(m, -1, TINYGLTF_COMPONENT_TYPE_FLOAT, static_cast<size_t>(F) * (F - 1), TINYGLTF_TYPE_SCALAR);
        m.accessors[out].sparse.isSparse = true;
        m.accessors[out].sparse.count = static_cast<int>(F - 1);
        m.accessors[out].sparse.indices.bufferView = add_view(m, bin, where.data(), where.size() * 4, 0);
        m.accessors[out].sparse.indices.byteOffset = 0;
        m.accessors[out].sparse.indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
        m.accessors[out].sparse.values.bufferView = add_view(m, bin, ones.data(), ones.size() * 4, 0);
        m.accessors[out].sparse.values.byteOffset = 0;
        tinygltf::Animation an;
        tinygltf::AnimationSampler s;
        s.input = in;
        s.output = out;
        s.interpolation = "STEP";
        an.samplers.push_back(s);
        tinygltf::AnimationChannel ch;
        ch.sampler = 0;
        ch.target_node = 0;
        ch.target_path = "weights";
        an.channels.push_back(ch);
        an.name = "dmc";
        m.animations.push_back(an);
    }
    tinygltf::Buffer buffer;
    buffer.data = bin;
    m.buffers.push_back(buffer);
    m.asset.version = "2.0";
    m.asset.generator = "dmcdec (dmc " + std::to_string(DMC_VERSION_MAJOR) + "." + std::to_string(DMC_VERSION_MINOR) +
                        ")";
    /* a unique partial file beside the output (dmc_out_open), which
     * tinygltf then writes over, renamed into place when complete */
    dmc_out out;
    dmc_error oe = {DMC_OK, {0}};
    if (dmc_out_open(&out, path, &oe) != DMC_OK || dmc_out_close(&out, &oe) != DMC_OK) {
        dmc_out_discard(&out);
        fail(oe.status, "%s", oe.message);
    }
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToFile(&m, out.temp_path, true, true, false, binary)) {
        dmc_out_discard(&out);
        fail(DMC_ERROR_IO, "%s: cannot write the glTF", path);
    }
    if (dmc_out_publish(&out, &oe) != DMC_OK) {
        dmc_out_discard(&out);
        fail(oe.status, "%s", oe.message);
    }
    dmc_out_discard(&out); /* frees the names */
}

dmc_status report(dmc_error *err, const failure &f)
{
    return dmc_fail(err, f.status, "%s", f.message.c_str());
}

} // namespace

extern "C" dmc_status dmc_gltf_scene_load(const uint8_t *data, size_t size, const char *base_dir, const char *name,
                                          uint32_t flags, const dmc_alloc *alloc, dmc_gltf_scene *sc, dmc_error *err)
{
    memset(sc, 0, sizeof *sc);
    sc->alloc = *alloc;
    std::string nm = name ? name : "glTF";
    try {
        notes warn;
        if (!data || size == 0)
            fail(DMC_ERROR_FORMAT, "%s: empty file", nm.c_str());
        if (flags & DMC_GLTF_CLIPS_ONLY)
            load_clips_only(data, size, base_dir, nm, alloc, sc);
        else
            load(data, size, base_dir, nm, alloc, sc, warn);
        to_scene(warn, alloc, sc);
    } catch (const failure &f) {
        dmc_gltf_scene_free(sc);
        return report(err, f);
    } catch (const std::bad_alloc &) {
        dmc_gltf_scene_free(sc);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "%s: out of memory", nm.c_str());
    } catch (const std::exception &e) {
        dmc_gltf_scene_free(sc);
        return dmc_fail(err, DMC_ERROR_FORMAT, "%s: %s", nm.c_str(), e.what());
    }
    dmc_status st = dmc_gltf_scene_check(sc, nm.c_str(), err);
    if (st != DMC_OK)
        dmc_gltf_scene_free(sc);
    return st;
}

extern "C" dmc_status dmc_gltf_write_file_timed(const char *path, int binary, uint32_t V, uint32_t F,
                                                dmc_timing timing, const float *positions, const uint32_t *triangles,
                                                uint32_t T, const float *texcoords, dmc_error *err)
{
    if (!path || !positions || !V || !F || !(timing.fps > 0) || !std::isfinite(timing.fps) ||
        !(timing.sampling > 0) || !std::isfinite(timing.sampling) || !std::isfinite(timing.start_frame) ||
        (T && !triangles))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_gltf_write_file: bad arguments");
    try {
        write(path, binary != 0, V, F, timing, positions, triangles, T, texcoords);
    } catch (const failure &f) {
        return report(err, f);
    } catch (const std::bad_alloc &) {
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "%s: out of memory writing the glTF", path);
    } catch (const std::exception &e) {
        return dmc_fail(err, DMC_ERROR_IO, "%s: %s", path, e.what());
    }
    return DMC_OK;
}

extern "C" dmc_status dmc_gltf_write_file(const char *path, int binary, uint32_t V, uint32_t F, double fps,
                                          const float *positions, const uint32_t *triangles, uint32_t T,
                                          const float *texcoords, dmc_error *err)
{
    dmc_timing timing = {fps, 0.0, 1.0};
    return dmc_gltf_write_file_timed(path, binary, V, F, timing, positions, triangles, T, texcoords, err);
}

/* ---- the public open functions (dmc.h) ---- */

static dmc_status open_scene(const uint8_t *data, size_t size, const char *base_dir, const char *name, uint32_t flags,
                             const dmc_allocator *allocator, dmc_gltf **out, dmc_error *err)
{
    dmc_alloc a;
    dmc_alloc_init(&a, allocator);
    if (flags & ~DMC_GLTF_CLIPS_ONLY)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_gltf_create_with_flags: unknown flags 0x%x", flags);
    dmc_gltf *g = static_cast<dmc_gltf *>(dmc_alloc_zeroed(&a, 1, sizeof *g));
    if (!g)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for a glTF");
    dmc_status st = dmc_gltf_scene_load(data, size, base_dir, name, flags, &a, &g->scene, err);
    if (st == DMC_OK && g->scene.has_texcoords) {
        /* TEXCOORD_0 of all glTF vertices, in their order */
        const dmc_gltf_scene *sc = &g->scene;
        g->texcoords = static_cast<float *>(dmc_alloc_array(&a, static_cast<size_t>(sc->vertex_count) * 2, sizeof(float)));
        if (!g->texcoords) {
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for texture coordinates");
        } else {
            size_t k = 0;
            for (uint32_t i = 0; i < sc->instance_count; i++) {
                const dmc_gltf_mesh *m = &sc->meshes[sc->nodes[sc->instances[i]].mesh];
                for (uint32_t j = 0; j < m->primitive_count; j++) {
                    memcpy(g->texcoords + k, m->primitives[j].texcoords, m->primitives[j].vertex_count * 2 * sizeof(float));
                    k += static_cast<size_t>(m->primitives[j].vertex_count) * 2;
                }
            }
        }
    }
    if (st != DMC_OK) {
        dmc_free(&a, g->texcoords);
        dmc_gltf_scene_free(&g->scene);
        dmc_free(&a, g);
        return st;
    }
    *out = g;
    return DMC_OK;
}

extern "C" dmc_status dmc_gltf_create_from_memory_with_flags(const uint8_t *data, size_t size, const char *base_dir, const char *name,
                                                             uint32_t flags, const dmc_allocator *allocator, dmc_gltf **out,
                                                             dmc_error *err)
{
    if (!out)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_gltf_create_from_memory_with_flags: out is NULL");
    *out = nullptr;
    return open_scene(data, size, base_dir, name, flags, allocator, out, err);
}

extern "C" dmc_status dmc_gltf_create_from_memory(const uint8_t *data, size_t size, const char *base_dir, const char *name,
                                                  const dmc_allocator *allocator, dmc_gltf **out, dmc_error *err)
{
    return dmc_gltf_create_from_memory_with_flags(data, size, base_dir, name, 0, allocator, out, err);
}

extern "C" dmc_status dmc_gltf_create_with_flags(const char *path, uint32_t flags, const dmc_allocator *allocator, dmc_gltf **out,
                                                 dmc_error *err)
{
    if (!out || !path)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_gltf_create_with_flags: NULL argument");
    *out = nullptr;
    FILE *f = fopen(path, "rb");
    if (!f)
        return dmc_fail(err, DMC_ERROR_IO, "%s: cannot open: %s", path, strerror(errno));
    std::vector<uint8_t> data;
    try {
        uint8_t buf[1 << 16];
        size_t n;
        while ((n = fread(buf, 1, sizeof buf, f)) > 0)
            data.insert(data.end(), buf, buf + n);
    } catch (const std::bad_alloc &) {
        fclose(f);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "%s: out of memory", path);
    }
    bool bad = ferror(f) != 0;
    fclose(f);
    if (bad)
        return dmc_fail(err, DMC_ERROR_IO, "%s: read error", path);
    std::string dir(path);
    size_t slash = dir.find_last_of('/');
    dir = slash == std::string::npos ? std::string(".") : dir.substr(0, slash);
    return open_scene(data.data(), data.size(), dir.c_str(), path, flags, allocator, out, err);
}

extern "C" dmc_status dmc_gltf_create(const char *path, const dmc_allocator *allocator, dmc_gltf **out, dmc_error *err)
{
    return dmc_gltf_create_with_flags(path, 0, allocator, out, err);
}
