/*
 * gltf_scene.cpp - glTF output that keeps the scene (dmcenc model.glb -o
 * model.dmc.glb, dmc_gltf_write_scene): the source's own JSON, edited with
 * nlohmann-json (ordered, so keys, extensions and extras stay as they were),
 * with streamed clips' vertex animation replaced by .dmc streams in buffer
 * views that the DMC_vertex_animation extension names
 * (docs/GLTF_EXTENSION.md). tinygltf is not used here: it drops what it does
 * not model, and this file must keep everything else byte for byte.
 *
 * The source is untrusted: every index and byte range read from it is
 * checked; a broken one fails with a message naming it.
 *
 * At the end, the way back (dmcdec model.dmc.glb -o out.glb,
 * dmc_gltf_unstream_scene): the streams as morph targets any player plays.
 */
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <memory>
#include <map>
#include <new>
#include <set>
#include <string>
#include <vector>

#include <meshoptimizer.h>
#include <nlohmann/json.hpp>

extern "C" {
#include "internal.h"
#include "io.h"
}
#include "gltf_bake.h"
#include "io_gltf.h"
#include "dmc_io.h"

#include "gltf_failure.h"

namespace {

using json = nlohmann::ordered_json;
const char *const EXTENSION = "DMC_vertex_animation";

using dmc_gltf_io::failure;
using dmc_gltf_io::fail;

/* ---- reading the source ---- */

std::vector<uint8_t> read_whole(const std::string &path, const char *what)
{
    FILE *f = fopen(path.c_str(), "rb");
    if (!f)
        fail(DMC_ERROR_IO, "%s: cannot open %s: %s", path.c_str(), what, strerror(errno));
    std::vector<uint8_t> data;
    uint8_t buf[1 << 16];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0) {
        if (data.size() + n > (size_t{1} << 31)) {
            fclose(f);
            fail(DMC_ERROR_TOO_LARGE, "%s: %s is larger than 2 GB", path.c_str(), what);
        }
        data.insert(data.end(), buf, buf + n);
    }
    bool bad = ferror(f) != 0;
    fclose(f);
    if (bad)
        fail(DMC_ERROR_IO, "%s: read error", path.c_str());
    return data;
}

int base64_value(unsigned char c)
{
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+' || c == '-') return 62;
    if (c == '/' || c == '_') return 63;
    return -1;
}

std::vector<uint8_t> base64_decode(const std::string &s, size_t from, const std::string &what)
{
    std::vector<uint8_t> out;
    out.reserve((s.size() - from) / 4 * 3 + 3);
    uint32_t acc = 0;
    int bits = 0;
    for (size_t i = from; i < s.size(); i++) {
        unsigned char c = static_cast<unsigned char>(s[i]);
        if (c == '=')
            break;
        int v = base64_value(c);
        if (v < 0)
            fail(DMC_ERROR_FORMAT, "%s: its data URI is not base64 (byte %zu)", what.c_str(), i);
        acc = (acc << 6) | static_cast<uint32_t>(v);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(static_cast<uint8_t>(acc >> bits));
        }
    }
    return out;
}

std::string base64_encode(const std::vector<uint8_t> &d)
{
    static const char t[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((d.size() + 2) / 3 * 4);
    for (size_t i = 0; i < d.size(); i += 3) {
        uint32_t v = static_cast<uint32_t>(d[i]) << 16;
        if (i + 1 < d.size()) v |= static_cast<uint32_t>(d[i + 1]) << 8;
        if (i + 2 < d.size()) v |= d[i + 2];
        out.push_back(t[v >> 18]);
        out.push_back(t[(v >> 12) & 63]);
        out.push_back(i + 1 < d.size() ? t[(v >> 6) & 63] : '=');
        out.push_back(i + 2 < d.size() ? t[v & 63] : '=');
    }
    return out;
}

/* A URI's bytes: a data URI decoded (its media type in *mime), else the
 * file relative to the source's directory, percent escapes undone. */
std::vector<uint8_t> uri_bytes(const std::string &uri, const std::string &dir, const std::string &what,
                               std::string *mime, uint64_t *external_bytes)
{
    if (uri.compare(0, 5, "data:") == 0) {
        size_t comma = uri.find(',');
        if (comma == std::string::npos || uri.rfind(";base64", comma) == std::string::npos)
            fail(DMC_ERROR_FORMAT, "%s: a data URI that is not base64", what.c_str());
        *mime = uri.substr(5, uri.find(';') - 5);
        return base64_decode(uri, comma + 1, what);
    }
    if (uri.find("://") != std::string::npos || uri.empty() || uri[0] == '/')
        fail(DMC_ERROR_FORMAT, "%s: URI \"%.80s\" is not relative to the file", what.c_str(), uri.c_str());
    std::string path;
    for (size_t i = 0; i < uri.size(); i++) {
        if (uri[i] == '%' && i + 2 < uri.size() && isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
            isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
            path.push_back(static_cast<char>(std::stoi(uri.substr(i + 1, 2), nullptr, 16)));
            i += 2;
        } else {
            path.push_back(uri[i]);
        }
    }
    mime->clear();
    std::vector<uint8_t> d = read_whole(dir + "/" + path, what.c_str());
    *external_bytes += d.size();
    return d;
}

/* The source: JSON, each buffer's bytes, each image's bytes when it is a
 * URI (for a GLB output, which takes them in). */
struct source {
    json j;
    std::string name, dir;
    std::vector<std::vector<uint8_t>> buffers;
    std::vector<std::vector<uint8_t>> images; /* empty: the image is in a buffer view */
    std::vector<std::string> image_mime;
    uint64_t bytes = 0;
};

/* The JSON and BIN chunks of a GLB (BIN may be absent). */
void split_glb(const std::vector<uint8_t> &d, const std::string &name, std::string *js, std::vector<uint8_t> *bin,
               bool *has_bin)
{
    if (d.size() < 20 || dmc_load_le32(d.data() + 4) != 2)
        fail(DMC_ERROR_FORMAT, "%s: not a GLB of version 2", name.c_str());
    size_t total = std::min<size_t>(dmc_load_le32(d.data() + 8), d.size());
    size_t len = dmc_load_le32(d.data() + 12);
    if (dmc_load_le32(d.data() + 16) != 0x4E4F534Au || len > total - 20)
        fail(DMC_ERROR_FORMAT, "%s: the GLB's first chunk is not a complete JSON chunk", name.c_str());
    js->assign(reinterpret_cast<const char *>(d.data()) + 20, len);
    size_t at = 20 + len;
    *has_bin = false;
    if (at + 8 <= total && dmc_load_le32(d.data() + at + 4) == 0x004E4942u) {
        size_t blen = dmc_load_le32(d.data() + at);
        if (blen > total - at - 8)
            fail(DMC_ERROR_FORMAT, "%s: the GLB's BIN chunk (%zu bytes) runs past the file", name.c_str(), blen);
        bin->assign(d.begin() + static_cast<std::ptrdiff_t>(at + 8),
                    d.begin() + static_cast<std::ptrdiff_t>(at + 8 + blen));
        *has_bin = true;
    }
}

const json *member(const json &o, const char *key)
{
    return o.is_object() && o.contains(key) ? &o[key] : nullptr;
}

/* An index member: -1 when absent; a failure when it is not a valid index below `limit`. */
long index_of(const json &o, const char *key, size_t limit, const std::string &what)
{
    const json *v = member(o, key);
    if (!v)
        return -1;
    if (!v->is_number_unsigned() || v->get<uint64_t>() >= limit)
        fail(DMC_ERROR_FORMAT, "%s: \"%s\" is not an index below %zu", what.c_str(), key, limit);
    return static_cast<long>(v->get<uint64_t>());
}

size_t array_size(const json &j, const char *key)
{
    const json *a = member(j, key);
    return a && a->is_array() ? a->size() : 0;
}

void read_buffers(source &s, std::vector<uint8_t> &bin, bool has_bin, bool glb)
{
    const json *bufs = member(s.j, "buffers");
    if (!bufs)
        return;
    if (!bufs->is_array())
        fail(DMC_ERROR_FORMAT, "%s: \"buffers\" is not an array", s.name.c_str());
    for (size_t i = 0; i < bufs->size(); i++) {
        const json &b = (*bufs)[i];
        std::string what = s.name + ": buffer " + std::to_string(i);
        const json *len = member(b, "byteLength");
        if (!len || !len->is_number_unsigned())
            fail(DMC_ERROR_FORMAT, "%s has no byteLength", what.c_str());
        if (member(b, "extensions") && ((*member(b, "extensions")).contains("EXT_meshopt_compression") ||
                                        (*member(b, "extensions")).contains("KHR_meshopt_compression")))
            fail(DMC_ERROR_UNSUPPORTED, "%s is a meshopt fallback buffer: dmc does not write the scene of meshopt "
                 "compressed files (gltfpack -noq or without -c gives one it does)", what.c_str());
        std::vector<uint8_t> d;
        const json *uri = member(b, "uri");
        std::string mime;
        if (!uri) {
            if (i != 0 || !glb || !has_bin)
                fail(DMC_ERROR_FORMAT, "%s has no uri and is not the GLB's BIN chunk", what.c_str());
            d = bin;
        } else if (!uri->is_string()) {
            fail(DMC_ERROR_FORMAT, "%s: its uri is not a string", what.c_str());
        } else {
            d = uri_bytes(uri->get<std::string>(), s.dir, what, &mime, &s.bytes);
        }
        if (d.size() < len->get<uint64_t>())
            fail(DMC_ERROR_FORMAT, "%s holds %zu bytes, less than its byteLength %llu", what.c_str(), d.size(),
                 static_cast<unsigned long long>(len->get<uint64_t>()));
        d.resize(static_cast<size_t>(len->get<uint64_t>()));
        s.buffers.push_back(std::move(d));
    }
}

/* The media type of image bytes from their signature ("" when unknown). */
std::string sniff_mime(const std::vector<uint8_t> &d)
{
    if (d.size() >= 8 && !memcmp(d.data(), "\x89PNG\r\n\x1a\n", 8)) return "image/png";
    if (d.size() >= 3 && d[0] == 0xFF && d[1] == 0xD8 && d[2] == 0xFF) return "image/jpeg";
    if (d.size() >= 12 && !memcmp(d.data(), "RIFF", 4) && !memcmp(d.data() + 8, "WEBP", 4)) return "image/webp";
    if (d.size() >= 12 && !memcmp(d.data(), "\xABKTX 20\xBB\r\n\x1a\n", 12)) return "image/ktx2";
    if (d.size() >= 12 && !memcmp(d.data() + 4, "ftypavif", 8)) return "image/avif";
    return "";
}

void read_images(source &s)
{
    size_t n = array_size(s.j, "images");
    s.images.resize(n);
    s.image_mime.resize(n);
    for (size_t i = 0; i < n; i++) {
        const json *uri = member(s.j["images"][i], "uri");
        if (!uri || !uri->is_string())
            continue;
        std::string what = s.name + ": image " + std::to_string(i);
        std::string mime;
        s.images[i] = uri_bytes(uri->get<std::string>(), s.dir, what, &mime, &s.bytes);
        if (mime.empty() || mime == "application/octet-stream")
            mime = sniff_mime(s.images[i]);
        s.image_mime[i] = mime;
    }
}

void read_source(const char *path, source &s)
{
    s.name = path;
    size_t slash = s.name.find_last_of('/');
    s.dir = slash == std::string::npos ? std::string(".") : s.name.substr(0, slash);
    std::vector<uint8_t> d = read_whole(s.name, "the glTF");
    s.bytes = d.size();
    std::string js;
    std::vector<uint8_t> bin;
    bool glb = d.size() >= 4 && !memcmp(d.data(), "glTF", 4), has_bin = false;
    if (glb)
        split_glb(d, s.name, &js, &bin, &has_bin);
    else
        js.assign(d.begin(), d.end());
    s.j = json::parse(js, nullptr, false);
    if (s.j.is_discarded() || !s.j.is_object())
        fail(DMC_ERROR_FORMAT, "%s: not glTF (the JSON does not parse)", s.name.c_str());
    read_buffers(s, bin, has_bin, glb);
    read_images(s);
    for (size_t i = 0; i < array_size(s.j, "bufferViews"); i++) {
        const json *e = member(s.j["bufferViews"][i], "extensions");
        if (e && e->is_object() && (e->contains("EXT_meshopt_compression") || e->contains("KHR_meshopt_compression")))
            fail(DMC_ERROR_UNSUPPORTED, "%s: buffer view %zu is meshopt compressed: dmc does not write the scene of "
                 "meshopt compressed files", s.name.c_str(), i);
    }
}

/* ---- which channels only move streamed vertices ---- */

struct target {
    long node, mesh, primitive;
    uint32_t first, count;
};

struct analysis {
    std::vector<std::vector<long>> children;
    std::vector<target> targets;          /* the streamed primitives, in glTF vertex order */
    std::vector<char> in_scene, streamed_node, joint_ok;
    std::vector<std::vector<size_t>> removable; /* per animation: channel indices */
    uint32_t vertex_count = 0;
};

bool is_triangles(const json &prim)
{
    const json *m = member(prim, "mode");
    return !m || (m->is_number_unsigned() && m->get<uint64_t>() >= 4 && m->get<uint64_t>() <= 6);
}

/* The default scene's roots (the first scene; no scenes: every node
 * without a parent), as the reader takes them (io_gltf.cpp, load). */
std::vector<long> scene_roots(const json &j, const std::vector<char> &has_parent, const std::string &name)
{
    size_t nodes = has_parent.size(), scenes = array_size(j, "scenes");
    std::vector<long> roots;
    if (!scenes) {
        for (size_t i = 0; i < nodes; i++)
            if (!has_parent[i])
                roots.push_back(static_cast<long>(i));
        return roots;
    }
    long s = member(j, "scene") && j["scene"].is_number_unsigned() && j["scene"].get<uint64_t>() < scenes
                 ? static_cast<long>(j["scene"].get<uint64_t>()) : 0;
    const json *list = member(j["scenes"][static_cast<size_t>(s)], "nodes");
    if (list && list->is_array())
        for (const json &n : *list) {
            if (!n.is_number_unsigned() || n.get<uint64_t>() >= nodes)
                fail(DMC_ERROR_FORMAT, "%s: scene %ld lists a node that does not exist", name.c_str(), s);
            roots.push_back(static_cast<long>(n.get<uint64_t>()));
        }
    return roots;
}

/* Nodes in depth-first pre-order from the roots, marking in_scene. */
std::vector<long> scene_order(const analysis &an, const std::vector<long> &roots, std::vector<char> &in_scene,
                              const std::string &name)
{
    std::vector<long> order;
    for (long r : roots) {
        std::vector<long> stack{r};
        while (!stack.empty()) {
            long n = stack.back();
            stack.pop_back();
            if (in_scene[static_cast<size_t>(n)])
                fail(DMC_ERROR_FORMAT, "%s: node %ld is reached twice from the scene's roots", name.c_str(), n);
            in_scene[static_cast<size_t>(n)] = 1;
            order.push_back(n);
            const std::vector<long> &c = an.children[static_cast<size_t>(n)];
            for (auto it = c.rbegin(); it != c.rend(); ++it)
                stack.push_back(*it);
        }
    }
    return order;
}

/* The streamed primitives: the triangle primitives of every mesh node of
 * the scene, in the order of the glTF vertices (dmc_io.h, dmc_gltf). */
void find_targets(const json &j, analysis &an, const std::vector<long> &order, const std::string &name)
{
    size_t meshes = array_size(j, "meshes"), accessors = array_size(j, "accessors");
    for (long n : order) {
        const json &node = j["nodes"][static_cast<size_t>(n)];
        long mi = index_of(node, "mesh", meshes, name + ": node " + std::to_string(n));
        if (mi < 0)
            continue;
        const json *prims = member(j["meshes"][static_cast<size_t>(mi)], "primitives");
        if (!prims || !prims->is_array())
            fail(DMC_ERROR_FORMAT, "%s: mesh %ld has no primitives", name.c_str(), mi);
        size_t driven = 0;
        for (size_t p = 0; p < prims->size(); p++) {
            const json &pr = (*prims)[p];
            if (!is_triangles(pr))
                continue;
            std::string what = name + ": mesh " + std::to_string(mi) + " primitive " + std::to_string(p);
            const json *attrs = member(pr, "attributes");
            long pos = attrs ? index_of(*attrs, "POSITION", accessors, what) : -1;
            const json *count = pos >= 0 ? member(j["accessors"][static_cast<size_t>(pos)], "count") : nullptr;
            if (!count || !count->is_number_unsigned() || count->get<uint64_t>() > (1u << 28))
                fail(DMC_ERROR_FORMAT, "%s has no POSITION accessor with a count", what.c_str());
            uint32_t c = static_cast<uint32_t>(count->get<uint64_t>());
            an.targets.push_back(target{n, mi, static_cast<long>(p), an.vertex_count, c});
            an.vertex_count += c;
            driven++;
        }
        an.streamed_node[static_cast<size_t>(n)] = driven > 0 && driven == prims->size();
    }
}

/* joint_ok[d]: d is a joint, and every skin that lists it is used only
 * by streamed nodes (so its motion shows nowhere else). */
void find_joints(const json &j, analysis &an)
{
    size_t nodes = an.children.size(), skins = array_size(j, "skins");
    std::vector<char> skin_ok(skins, 1), skin_used(skins, 0);
    for (size_t n = 0; n < nodes; n++) {
        const json *s = member(j["nodes"][n], "skin");
        if (s && s->is_number_unsigned() && s->get<uint64_t>() < skins) {
            skin_used[s->get<size_t>()] = 1;
            if (!an.streamed_node[n])
                skin_ok[s->get<size_t>()] = 0;
        }
    }
    std::vector<char> joint(nodes, 0), bad(nodes, 0);
    for (size_t s = 0; s < skins; s++) {
        const json *js = member(j["skins"][s], "joints");
        if (!js || !js->is_array())
            continue;
        for (const json &d : *js)
            if (d.is_number_unsigned() && d.get<uint64_t>() < nodes) {
                joint[d.get<size_t>()] = 1;
                if (!skin_ok[s] || !skin_used[s])
                    bad[d.get<size_t>()] = 1;
            }
    }
    for (size_t n = 0; n < nodes; n++)
        an.joint_ok[n] = joint[n] && !bad[n];
}

/* A node whose motion is all in the streams: in the scene, no camera and
 * no extension (a light, say), a streamed mesh or none, and itself a
 * streamed mesh, a joint of streamed skins only, or a parent. A leaf that
 * is none of them (an attachment point an application follows) keeps its
 * ancestors' channels. */
bool node_serves(const json &j, const analysis &an, size_t d)
{
    const json &node = j["nodes"][d];
    if (!an.in_scene[d] || member(node, "camera") || member(node, "extensions"))
        return false;
    if (member(node, "mesh") && !an.streamed_node[d])
        return false;
    return an.streamed_node[d] || an.joint_ok[d] || !an.children[d].empty();
}

bool subtree_serves(const json &j, const analysis &an, long n)
{
    std::vector<long> stack{n};
    size_t seen = 0;
    while (!stack.empty()) {
        long d = stack.back();
        stack.pop_back();
        if (++seen > an.children.size() || !node_serves(j, an, static_cast<size_t>(d)))
            return false;
        stack.insert(stack.end(), an.children[static_cast<size_t>(d)].begin(),
                     an.children[static_cast<size_t>(d)].end());
    }
    return true;
}

/* The channels of each animation that only move streamed vertices: TRS
 * of nodes whose subtree serves the streams, weights of streamed nodes.
 * Others (pointers, cameras, lights, other meshes) are kept. */
void find_removable(const json &j, analysis &an)
{
    size_t nodes = an.children.size(), anims = array_size(j, "animations");
    an.removable.resize(anims);
    for (size_t a = 0; a < anims; a++) {
        const json *chs = member(j["animations"][a], "channels");
        if (!chs || !chs->is_array())
            continue;
        for (size_t c = 0; c < chs->size(); c++) {
            const json *t = member((*chs)[c], "target");
            const json *path = t ? member(*t, "path") : nullptr;
            const json *node = t ? member(*t, "node") : nullptr;
            if (!path || !path->is_string() || !node || !node->is_number_unsigned() || node->get<uint64_t>() >= nodes ||
                member(*t, "extensions"))
                continue;
            std::string p = path->get<std::string>();
            long n = static_cast<long>(node->get<uint64_t>());
            bool ok = p == "weights" ? an.streamed_node[static_cast<size_t>(n)] != 0
                      : p == "translation" || p == "rotation" || p == "scale" ? subtree_serves(j, an, n)
                                                                              : false;
            if (ok)
                an.removable[a].push_back(c);
        }
    }
}

void analyse(const source &s, analysis &an)
{
    const json &j = s.j;
    size_t nodes = array_size(j, "nodes");
    an.children.assign(nodes, {});
    std::vector<char> has_parent(nodes, 0);
    for (size_t i = 0; i < nodes; i++) {
        const json *c = member(j["nodes"][i], "children");
        if (!c)
            continue;
        if (!c->is_array())
            fail(DMC_ERROR_FORMAT, "%s: node %zu: \"children\" is not an array", s.name.c_str(), i);
        for (const json &k : *c) {
            if (!k.is_number_unsigned() || k.get<uint64_t>() >= nodes || has_parent[k.get<size_t>()] ||
                k.get<size_t>() == i)
                fail(DMC_ERROR_FORMAT, "%s: node %zu has a child that does not exist or has another parent",
                     s.name.c_str(), i);
            has_parent[k.get<size_t>()] = 1;
            an.children[i].push_back(static_cast<long>(k.get<uint64_t>()));
        }
    }
    an.in_scene.assign(nodes, 0);
    an.streamed_node.assign(nodes, 0);
    an.joint_ok.assign(nodes, 0);
    std::vector<long> order = scene_order(an, scene_roots(j, has_parent, s.name), an.in_scene, s.name);
    find_targets(j, an, order, s.name);
    find_joints(j, an);
    find_removable(j, an);
}

/* ---- editing a copy of the JSON ---- */

/* Calls f on every member that holds an accessor index. */
template <class J, class F> void accessor_refs(J &j, F f)
{
    if (j.contains("meshes") && j["meshes"].is_array())
        for (auto &m : j["meshes"]) {
            if (!m.is_object() || !m.contains("primitives") || !m["primitives"].is_array())
                continue;
            for (auto &p : m["primitives"]) {
                if (!p.is_object())
                    continue;
                if (p.contains("attributes") && p["attributes"].is_object())
                    for (auto &a : p["attributes"]) f(a);
                if (p.contains("indices")) f(p["indices"]);
                if (p.contains("targets") && p["targets"].is_array())
                    for (auto &t : p["targets"])
                        if (t.is_object())
                            for (auto &a : t) f(a);
            }
        }
    if (j.contains("skins") && j["skins"].is_array())
        for (auto &s : j["skins"])
            if (s.is_object() && s.contains("inverseBindMatrices")) f(s["inverseBindMatrices"]);
    if (j.contains("animations") && j["animations"].is_array())
        for (auto &a : j["animations"])
            if (a.is_object() && a.contains("samplers") && a["samplers"].is_array())
                for (auto &s : a["samplers"]) {
                    if (!s.is_object())
                        continue;
                    if (s.contains("input")) f(s["input"]);
                    if (s.contains("output")) f(s["output"]);
                }
    if (j.contains("nodes") && j["nodes"].is_array())
        for (auto &n : j["nodes"])
            if (n.is_object() && n.contains("extensions") && n["extensions"].is_object() &&
                n["extensions"].contains("EXT_mesh_gpu_instancing") &&
                n["extensions"]["EXT_mesh_gpu_instancing"].is_object() &&
                n["extensions"]["EXT_mesh_gpu_instancing"].contains("attributes") &&
                n["extensions"]["EXT_mesh_gpu_instancing"]["attributes"].is_object())
                for (auto &a : n["extensions"]["EXT_mesh_gpu_instancing"]["attributes"]) f(a);
}

/* Calls f on every member that holds a buffer view index. */
template <class J, class F> void view_refs(J &j, F f)
{
    if (j.contains("accessors") && j["accessors"].is_array())
        for (auto &a : j["accessors"]) {
            if (!a.is_object())
                continue;
            if (a.contains("bufferView")) f(a["bufferView"]);
            if (a.contains("sparse") && a["sparse"].is_object())
                for (const char *k : {"indices", "values"})
                    if (a["sparse"].contains(k) && a["sparse"][k].is_object() && a["sparse"][k].contains("bufferView"))
                        f(a["sparse"][k]["bufferView"]);
        }
    if (j.contains("images") && j["images"].is_array())
        for (auto &i : j["images"])
            if (i.is_object() && i.contains("bufferView")) f(i["bufferView"]);
    if (j.contains("meshes") && j["meshes"].is_array())
        for (auto &m : j["meshes"])
            if (m.is_object() && m.contains("primitives") && m["primitives"].is_array())
                for (auto &p : m["primitives"])
                    if (p.is_object() && p.contains("extensions") && p["extensions"].is_object() &&
                        p["extensions"].contains("KHR_draco_mesh_compression") &&
                        p["extensions"]["KHR_draco_mesh_compression"].is_object() &&
                        p["extensions"]["KHR_draco_mesh_compression"].contains("bufferView"))
                        f(p["extensions"]["KHR_draco_mesh_compression"]["bufferView"]);
}

template <class J, class F> std::vector<char> marked(J &j, size_t n, F refs)
{
    std::vector<char> used(n, 0);
    refs(j, [&](const json &r) {
        if (r.is_number_unsigned() && r.get<uint64_t>() < n)
            used[r.get<size_t>()] = 1;
    });
    return used;
}

/* Removes the entries of array `key` that were referenced in the source
 * (was) and are not any more (now), renumbering the references. */
template <class F> void collect(json &j, const char *key, const std::vector<char> &was, F refs)
{
    size_t n = array_size(j, key);
    if (was.size() != n)
        return;
    std::vector<char> now = marked(j, n, refs);
    std::vector<long> renumber(n, -1);
    json kept = json::array();
    for (size_t i = 0; i < n; i++)
        if (!was[i] || now[i]) {
            renumber[i] = static_cast<long>(kept.size());
            kept.push_back(j[key][i]);
        }
    if (kept.size() == n)
        return;
    refs(j, [&](json &r) {
        if (r.is_number_unsigned() && r.get<uint64_t>() < n && renumber[r.get<size_t>()] >= 0)
            r = renumber[r.get<size_t>()];
    });
    if (kept.empty())
        j.erase(key);
    else
        j[key] = kept;
}

/* Bytes of one element of an accessor (0: a type or component type glTF does not define). */
size_t element_bytes(const json &a)
{
    const json *ct = member(a, "componentType"), *ty = member(a, "type");
    if (!ct || !ct->is_number_unsigned() || !ty || !ty->is_string())
        return 0;
    uint64_t c = ct->get<uint64_t>();
    size_t cs = c == 5120 || c == 5121 ? 1 : c == 5122 || c == 5123 ? 2 : c == 5125 || c == 5126 ? 4 : 0;
    std::string t = ty->get<std::string>();
    size_t n = t == "SCALAR" ? 1 : t == "VEC2" ? 2 : t == "VEC3" ? 3 : t == "VEC4" ? 4 : t == "MAT2" ? 4
               : t == "MAT3" ? 9 : t == "MAT4" ? 16 : 0;
    return cs * n;
}

/* A byte range of a buffer view that an accessor (or its sparse part) reads. */
struct range {
    size_t view, start, length;
    json *offset; /* the member to renumber (created when absent) */
    json *owner;
    const char *key;
};

uint64_t unsigned_or(const json &o, const char *key, uint64_t def)
{
    const json *v = member(o, key);
    return v && v->is_number_unsigned() ? v->get<uint64_t>() : def;
}

/* The ranges accessors read from tightly packed views; views read whole
 * (images, Draco, strided vertex data) are marked in whole[]. */
void accessor_ranges(json &o, std::vector<range> &out, std::vector<char> &whole)
{
    size_t nv = whole.size();
    view_refs(o, [&](json &r) {
        if (r.is_number_unsigned() && r.get<uint64_t>() < nv)
            whole[r.get<size_t>()] = 1; /* cleared below for what accessors alone read */
    });
    std::vector<char> by_other(nv, 0);
    for (size_t i = 0; i < array_size(o, "images"); i++)
        if (member(o["images"][i], "bufferView") && o["images"][i]["bufferView"].is_number_unsigned() &&
            o["images"][i]["bufferView"].get<uint64_t>() < nv)
            by_other[o["images"][i]["bufferView"].get<size_t>()] = 1;
    std::vector<char> counted(nv, 0);
    view_refs(o, [&](json &r) {
        if (r.is_number_unsigned() && r.get<uint64_t>() < nv)
            counted[r.get<size_t>()]++;
    });
    for (size_t i = 0; i < array_size(o, "accessors"); i++) {
        json &a = o["accessors"][i];
        size_t elem = element_bytes(a), count = static_cast<size_t>(unsigned_or(a, "count", 0));
        if (member(a, "bufferView") && a["bufferView"].is_number_unsigned() && a["bufferView"].get<uint64_t>() < nv) {
            size_t v = a["bufferView"].get<size_t>();
            const json *off = member(a, "byteOffset");
            if (!elem || count > (1u << 28) || member(o["bufferViews"][v], "byteStride") ||
                (off && !off->is_number_unsigned()))
                by_other[v] = 1;
            else
                out.push_back(range{v, static_cast<size_t>(unsigned_or(a, "byteOffset", 0)), elem * count, nullptr, &a,
                                    "byteOffset"});
        }
        if (member(a, "sparse") && a["sparse"].is_object()) {
            size_t n = static_cast<size_t>(unsigned_or(a["sparse"], "count", 0));
            for (const char *k : {"indices", "values"}) {
                if (!member(a["sparse"], k) || !member(a["sparse"][k], "bufferView") ||
                    !a["sparse"][k]["bufferView"].is_number_unsigned() || a["sparse"][k]["bufferView"].get<uint64_t>() >= nv)
                    continue;
                size_t v = a["sparse"][k]["bufferView"].get<size_t>();
                uint64_t ct = unsigned_or(a["sparse"][k], "componentType", 0);
                size_t isz = ct == 5121 ? 1 : ct == 5123 ? 2 : ct == 5125 ? 4 : 0;
                size_t e = !strcmp(k, "indices") ? isz : elem;
                if (!e || n > (1u << 28))
                    by_other[v] = 1;
                else
                    out.push_back(range{v, static_cast<size_t>(unsigned_or(a["sparse"][k], "byteOffset", 0)), e * n,
                                        nullptr, &a["sparse"][k], "byteOffset"});
            }
        }
    }
    for (size_t v = 0; v < nv; v++)
        whole[v] = by_other[v] || !counted[v];
}

/* Views that exporters share between many accessors (all of a file's
 * keyframes, say) keep only the bytes their remaining accessors read, so
 * that a removed clip's keyframes leave the file even when they shared a
 * view with a kept one. Offsets keep their alignment modulo 4. */
void shrink_views(json &o, const source &s)
{
    size_t nv = array_size(o, "bufferViews");
    std::vector<char> whole(nv, 0);
    std::vector<range> rs;
    accessor_ranges(o, rs, whole);
    std::vector<std::vector<range *>> per(nv);
    for (range &r : rs)
        if (!whole[r.view])
            per[r.view].push_back(&r);
    for (size_t v = 0; v < nv; v++) {
        if (per[v].empty())
            continue;
        json &bv = o["bufferViews"][v];
        size_t len = static_cast<size_t>(unsigned_or(bv, "byteLength", 0));
        long b = index_of(bv, "buffer", s.buffers.size(), s.name + ": buffer view " + std::to_string(v));
        size_t at = static_cast<size_t>(unsigned_or(bv, "byteOffset", 0));
        if (b < 0 || at > s.buffers[static_cast<size_t>(b)].size() || len > s.buffers[static_cast<size_t>(b)].size() - at)
            fail(DMC_ERROR_FORMAT, "%s: buffer view %zu lies outside its buffer", s.name.c_str(), v);
        std::vector<range *> &list = per[v];
        std::sort(list.begin(), list.end(), [](const range *a, const range *b) { return a->start < b->start; });
        for (const range *r : list)
            if (r->start > len || r->length > len - r->start)
                fail(DMC_ERROR_FORMAT, "%s: an accessor reads past the end of buffer view %zu", s.name.c_str(), v);
        /* merged blocks of overlapping ranges, each moved down */
        size_t out = 0, i = 0, used = 0;
        std::vector<std::pair<size_t, size_t>> moves; /* (old start, new start) of each block */
        while (i < list.size()) {
            size_t b0 = list[i]->start, b1 = b0 + list[i]->length, j = i;
            while (j + 1 < list.size() && list[j + 1]->start <= b1) {
                j++;
                b1 = std::max(b1, list[j]->start + list[j]->length);
            }
            while (out % 4 != b0 % 4)
                out++;
            for (size_t k = i; k <= j; k++)
                (*list[k]->owner)[list[k]->key] = out + (list[k]->start - b0);
            moves.emplace_back(b0, out);
            moves.emplace_back(b1, out + (b1 - b0));
            out += b1 - b0;
            used += b1 - b0;
            i = j + 1;
        }
        if (used == len)
            continue; /* nothing to drop: offsets were rewritten to the same values */
        bv["dmcMoves"] = moves; /* read by pack_views, then erased */
        bv["byteLength"] = out;
    }
}

const std::set<std::string> &known_extensions()
{
    /* extensions that hold no accessor or buffer view index, or whose
     * indices accessor_refs and view_refs renumber */
    static const std::set<std::string> k = {
        "KHR_materials_anisotropy", "KHR_materials_clearcoat", "KHR_materials_diffuse_transmission",
        "KHR_materials_dispersion", "KHR_materials_emissive_strength", "KHR_materials_ior",
        "KHR_materials_iridescence", "KHR_materials_pbrSpecularGlossiness", "KHR_materials_sheen",
        "KHR_materials_specular", "KHR_materials_transmission", "KHR_materials_unlit", "KHR_materials_variants",
        "KHR_materials_volume", "KHR_texture_transform", "KHR_texture_basisu", "EXT_texture_webp",
        "EXT_texture_avif", "MSFT_texture_dds", "KHR_lights_punctual", "EXT_lights_image_based",
        "KHR_xmp_json_ld", "KHR_xmp", "KHR_mesh_quantization", "KHR_draco_mesh_compression",
        "EXT_mesh_gpu_instancing", "KHR_animation_pointer", EXTENSION};
    return k;
}

/* An extension the file uses that could hold indices dmc cannot renumber, or "". */
std::string unknown_extension(const json &j)
{
    const json *used = member(j, "extensionsUsed");
    if (used && used->is_array())
        for (const json &e : *used)
            if (e.is_string() && !known_extensions().count(e.get<std::string>()))
                return e.get<std::string>();
    return "";
}

/* Drops the removable channels of the streamed clips, then the samplers
 * left unused and the animations left empty. anim_index[a]: animation
 * a's new index (-1: removed). weights_mesh[m]: a weights channel on a
 * node of mesh m went. */
void drop_channels(json &o, const analysis &an, const std::vector<char> &clip_on, std::vector<long> &anim_index,
                   std::vector<char> &weights_mesh)
{
    size_t anims = array_size(o, "animations"), meshes = array_size(o, "meshes");
    anim_index.assign(anims, -1);
    weights_mesh.assign(meshes, 0);
    json kept = json::array();
    for (size_t a = 0; a < anims; a++) {
        json an_json = o["animations"][a];
        if (clip_on[a] && an_json.contains("channels") && an_json["channels"].is_array()) {
            json chs = json::array();
            const std::vector<size_t> &rm = an.removable[a];
            for (size_t c = 0; c < an_json["channels"].size(); c++) {
                if (!std::binary_search(rm.begin(), rm.end(), c)) {
                    chs.push_back(an_json["channels"][c]);
                    continue;
                }
                const json &t = an_json["channels"][c]["target"];
                if (t["path"] == "weights") {
                    const json &node = o["nodes"][t["node"].get<size_t>()];
                    if (node.contains("mesh") && node["mesh"].is_number_unsigned() && node["mesh"].get<uint64_t>() < meshes)
                        weights_mesh[node["mesh"].get<size_t>()] = 1;
                }
            }
            an_json["channels"] = chs;
            /* samplers no kept channel uses go, the others are renumbered */
            size_t ns = an_json.contains("samplers") && an_json["samplers"].is_array() ? an_json["samplers"].size() : 0;
            std::vector<long> renumber(ns, -1);
            json samplers = json::array();
            for (json &c : an_json["channels"]) {
                if (!c.contains("sampler") || !c["sampler"].is_number_unsigned() || c["sampler"].get<uint64_t>() >= ns)
                    continue;
                size_t s = c["sampler"].get<size_t>();
                if (renumber[s] < 0) {
                    renumber[s] = static_cast<long>(samplers.size());
                    samplers.push_back(an_json["samplers"][s]);
                }
                c["sampler"] = renumber[s];
            }
            an_json["samplers"] = samplers;
        }
        if (an_json.contains("channels") && an_json["channels"].is_array() && an_json["channels"].empty())
            continue;
        anim_index[a] = static_cast<long>(kept.size());
        kept.push_back(an_json);
    }
    if (anims && kept.empty())
        o.erase("animations");
    else if (anims)
        o["animations"] = kept;
}

bool all_zero(const json *w)
{
    if (!w || !w->is_array())
        return true;
    for (const json &x : *w)
        if (!x.is_number() || x.get<double>() != 0)
            return false;
    return true;
}

/* Removes the morph targets of mesh m once no kept animation moves them
 * and the static scene does not show them (every default weight 0):
 * they served the streamed clips only. */
void drop_targets(json &o, const std::vector<char> &weights_mesh)
{
    size_t meshes = array_size(o, "meshes"), nodes = array_size(o, "nodes");
    std::vector<char> keep(meshes, 0);
    bool pointer = false;
    for (size_t n = 0; n < nodes; n++) {
        const json &node = o["nodes"][n];
        const json *m = member(node, "mesh");
        if (!m || !m->is_number_unsigned() || m->get<uint64_t>() >= meshes)
            continue;
        size_t mi = m->get<size_t>();
        const json *w = member(node, "weights");
        if (w ? !all_zero(w) : !all_zero(member(o["meshes"][mi], "weights")))
            keep[mi] = 1;
    }
    for (size_t a = 0; a < array_size(o, "animations"); a++) {
        const json *chs = member(o["animations"][a], "channels");
        for (size_t c = 0; chs && chs->is_array() && c < chs->size(); c++) {
            const json *t = member((*chs)[c], "target");
            const json *node = t ? member(*t, "node") : nullptr;
            if (t && member(*t, "path") && (*t)["path"] != "weights" && (*t)["path"] != "translation" &&
                (*t)["path"] != "rotation" && (*t)["path"] != "scale")
                pointer = true; /* KHR_animation_pointer: it may reach any weights */
            if (t && member(*t, "path") && (*t)["path"] == "weights" && node && node->is_number_unsigned() &&
                node->get<uint64_t>() < nodes) {
                const json *m = member(o["nodes"][node->get<size_t>()], "mesh");
                if (m && m->is_number_unsigned() && m->get<uint64_t>() < meshes)
                    keep[m->get<size_t>()] = 1;
            }
        }
    }
    if (pointer)
        return;
    for (size_t mi = 0; mi < meshes; mi++) {
        if (!weights_mesh[mi] || keep[mi])
            continue;
        json &mesh = o["meshes"][mi];
        if (mesh.contains("primitives") && mesh["primitives"].is_array())
            for (json &p : mesh["primitives"])
                if (p.is_object())
                    p.erase("targets");
        mesh.erase("weights");
        if (mesh.contains("extras") && mesh["extras"].is_object())
            mesh["extras"].erase("targetNames"); /* names of the targets that went */
        for (size_t n = 0; n < nodes; n++)
            if (o["nodes"][n].contains("mesh") && o["nodes"][n]["mesh"] == mi)
                o["nodes"][n].erase("weights");
    }
}

/* ---- the output's one buffer ---- */

/* Appends bytes at an offset congruent to `phase` modulo 4 (a view keeps
 * its alignment, so its accessors keep theirs); returns the offset. */
size_t append(std::vector<uint8_t> &bin, const uint8_t *d, size_t n, size_t phase)
{
    while (bin.size() % 4 != phase % 4)
        bin.push_back(0);
    size_t at = bin.size();
    bin.insert(bin.end(), d, d + n);
    return at;
}

/* Every buffer view's bytes into one buffer (then buffer 0). */
void pack_views(json &o, const source &s, std::vector<uint8_t> &bin)
{
    for (size_t i = 0; i < array_size(o, "bufferViews"); i++) {
        json &bv = o["bufferViews"][i];
        std::string what = s.name + ": buffer view " + std::to_string(i);
        long b = index_of(bv, "buffer", s.buffers.size(), what);
        const json *off = member(bv, "byteOffset"), *len = member(bv, "byteLength");
        uint64_t at = off && off->is_number_unsigned() ? off->get<uint64_t>() : 0;
        if (b < 0 || !len || !len->is_number_unsigned() || (off && !off->is_number_unsigned()))
            fail(DMC_ERROR_FORMAT, "%s has no buffer or byteLength", what.c_str());
        const std::vector<uint8_t> &buf = s.buffers[static_cast<size_t>(b)];
        uint64_t n = len->get<uint64_t>();
        if (at > buf.size() || n > buf.size() - at)
            fail(DMC_ERROR_FORMAT, "%s (%llu bytes at %llu) lies outside buffer %ld of %zu bytes", what.c_str(),
                 static_cast<unsigned long long>(n), static_cast<unsigned long long>(at), b, buf.size());
        bv["buffer"] = 0;
        if (!bv.contains("dmcMoves")) {
            bv["byteOffset"] = append(bin, buf.data() + at, static_cast<size_t>(n), static_cast<size_t>(at));
            continue;
        }
        /* a shrunk view (shrink_views): its blocks, each to its new place */
        const json moves = bv["dmcMoves"];
        bv.erase("dmcMoves");
        size_t base = append(bin, nullptr, 0, static_cast<size_t>(at));
        bin.resize(base + bv["byteLength"].get<size_t>(), 0);
        for (size_t k = 0; k + 1 < moves.size(); k += 2) {
            size_t from = moves[k][0].get<size_t>(), to = moves[k][1].get<size_t>();
            size_t length = moves[k + 1][0].get<size_t>() - from;
            memcpy(bin.data() + base + to, buf.data() + at + from, length);
        }
        bv["byteOffset"] = base;
    }
}

size_t add_view(json &o, std::vector<uint8_t> &bin, const std::vector<uint8_t> &d)
{
    json bv = json::object();
    bv["buffer"] = 0;
    bv["byteOffset"] = append(bin, d.data(), d.size(), 0);
    bv["byteLength"] = d.size();
    if (!o.contains("bufferViews"))
        o["bufferViews"] = json::array();
    o["bufferViews"].push_back(bv);
    return o["bufferViews"].size() - 1;
}

/* GLB output: the images that were URIs go into buffer views (same bytes). */
void embed_images(json &o, const source &s, std::vector<uint8_t> &bin, std::vector<std::string> *notes)
{
    for (size_t i = 0; i < s.images.size() && i < array_size(o, "images"); i++) {
        json &im = o["images"][i];
        if (!member(im, "uri"))
            continue;
        if (s.image_mime[i].empty()) {
            notes->push_back("image " + std::to_string(i) + " is of a type dmc does not know; it stays a URI");
            continue;
        }
        im.erase("uri");
        im["bufferView"] = add_view(o, bin, s.images[i]);
        im["mimeType"] = s.image_mime[i];
    }
}

/* ---- the streams ---- */

struct stream_in {
    const dmc_gltf_stream *s;
    std::vector<char> mirrored; /* per target */
};

/* The extension's entry for one stream (docs/GLTF_EXTENSION.md). */
json stream_json(const stream_in &st, const analysis &an, const dmc_gltf *g, long animation, size_t view)
{
    const dmc_gltf_stream *s = st.s;
    json e = json::object();
    e["name"] = dmc_gltf_clip_name(g, s->clip);
    e["bufferView"] = view;
    if (animation >= 0)
        e["animation"] = animation;
    e["startTime"] = dmc_gltf_clip_start(g, s->clip);
    e["endTime"] = dmc_gltf_clip_end(g, s->clip);
    e["fps"] = s->timing.fps;
    e["frameCount"] = s->frame_count;
    e["vertexCount"] = an.vertex_count;
    json ts = json::array();
    for (size_t i = 0; i < an.targets.size(); i++) {
        const target &t = an.targets[i];
        json tj = json::object();
        tj["node"] = t.node;
        tj["mesh"] = t.mesh;
        tj["primitive"] = t.primitive;
        tj["firstVertex"] = t.first;
        tj["vertexCount"] = t.count;
        if (st.mirrored[i])
            tj["mirrored"] = true;
        ts.push_back(tj);
    }
    e["targets"] = ts;
    return e;
}

void add_extension(json &o, const json &streams)
{
    if (!o.contains("extensions") || !o["extensions"].is_object())
        o["extensions"] = json::object();
    json ext = json::object();
    ext["streams"] = streams;
    o["extensions"][EXTENSION] = ext;
    if (!o.contains("extensionsUsed") || !o["extensionsUsed"].is_array())
        o["extensionsUsed"] = json::array();
    for (const json &e : o["extensionsUsed"])
        if (e == EXTENSION)
            return;
    o["extensionsUsed"].push_back(EXTENSION);
}

/* ---- one output ---- */

struct build_in {
    const source *src;
    const analysis *an;
    const dmc_gltf *g;
    const std::vector<stream_in> *streams;
    std::vector<char> was_accessor, was_view; /* referenced in the source */
    bool collect_unused;                      /* no unknown extension: unused accessors and views may go */
    bool binary;
    bool other_dir;                           /* the output is not beside the source */
};

std::vector<uint8_t> serialise(const json &o, const std::vector<uint8_t> &bin, bool binary)
{
    std::string js = o.dump();
    if (!binary)
        return std::vector<uint8_t>(js.begin(), js.end());
    while (js.size() % 4)
        js.push_back(' ');
    size_t bin_len = (bin.size() + 3) / 4 * 4, total = 12 + 8 + js.size() + (bin.empty() ? 0 : 8 + bin_len);
    if (total > 0xFFFFFFFFu)
        fail(DMC_ERROR_TOO_LARGE, "the GLB would have %zu bytes, more than GLB's 4 GB", total);
    std::vector<uint8_t> out(total, 0);
    memcpy(out.data(), "glTF", 4);
    dmc_store_le32(out.data() + 4, 2);
    dmc_store_le32(out.data() + 8, static_cast<uint32_t>(total));
    dmc_store_le32(out.data() + 12, static_cast<uint32_t>(js.size()));
    dmc_store_le32(out.data() + 16, 0x4E4F534Au);
    memcpy(out.data() + 20, js.data(), js.size());
    if (!bin.empty()) {
        uint8_t *b = out.data() + 20 + js.size();
        dmc_store_le32(b, static_cast<uint32_t>(bin_len));
        dmc_store_le32(b + 4, 0x004E4942u);
        memcpy(b + 8, bin.data(), bin.size());
    }
    return out;
}

/* The output with the streams whose on[] is set. */
std::vector<uint8_t> build(const build_in &in, const std::vector<char> &on, std::vector<std::string> *notes)
{
    const source &s = *in.src;
    json o = s.j;
    std::vector<char> clip_on(array_size(o, "animations"), 0);
    for (size_t i = 0; i < in.streams->size(); i++)
        if (on[i])
            clip_on[(*in.streams)[i].s->clip] = 1;
    std::vector<long> anim_index;
    std::vector<char> weights_mesh;
    drop_channels(o, *in.an, clip_on, anim_index, weights_mesh);
    drop_targets(o, weights_mesh);
    if (in.collect_unused) {
        collect(o, "accessors", in.was_accessor, [](json &j, auto f) { accessor_refs(j, f); });
        collect(o, "bufferViews", in.was_view, [](json &j, auto f) { view_refs(j, f); });
        shrink_views(o, s);
    }
    std::vector<uint8_t> bin;
    pack_views(o, s, bin);
    if (in.binary)
        embed_images(o, s, bin, notes);
    else if (in.other_dir)
        for (size_t i = 0; i < array_size(o, "images"); i++)
            if (member(o["images"][i], "uri") && o["images"][i]["uri"].is_string() &&
                o["images"][i]["uri"].get<std::string>().compare(0, 5, "data:") != 0)
                notes->push_back("image " + std::to_string(i) + "'s URI is relative to the source's directory, "
                                 "not the output's");
    json streams = json::array();
    for (size_t i = 0; i < in.streams->size(); i++) {
        if (!on[i])
            continue;
        const dmc_gltf_stream *st = (*in.streams)[i].s;
        size_t view = add_view(o, bin, std::vector<uint8_t>(st->data, st->data + st->size));
        streams.push_back(stream_json((*in.streams)[i], *in.an, in.g, anim_index[st->clip], view));
    }
    if (!streams.empty())
        add_extension(o, streams);
    json buffer = json::object();
    if (member(s.j, "buffers") && s.j["buffers"].is_array() && !s.j["buffers"].empty())
        for (const char *k : {"name", "extras"})
            if (member(s.j["buffers"][0], k))
                buffer[k] = s.j["buffers"][0][k];
    buffer["byteLength"] = bin.size();
    if (!in.binary)
        buffer["uri"] = "data:application/octet-stream;base64," + base64_encode(bin);
    if (bin.empty())
        o.erase("buffers");
    else
        o["buffers"] = json::array({buffer});
    return serialise(o, bin, in.binary);
}

/* ---- checks of the caller's streams ---- */

/* G and the input-order flag of a .dmc's vmap chunk (right after HEAD). */
bool stream_layout(const uint8_t *d, size_t n, uint32_t *G, bool *ordered)
{
    if (!d || n < 8 + 12 || memcmp(d, "\x89" "DMC", 4) || memcmp(d + 8, "HEAD", 4))
        return false;
    size_t at = 8 + 12 + static_cast<size_t>(dmc_load_le32(d + 12));
    if (at < 20 || at + 8 + 8 > n || memcmp(d + at, "vmap", 4) || dmc_load_le32(d + at + 4) < 8)
        return false;
    *G = dmc_load_le32(d + at + 8);
    *ordered = (dmc_load_le32(d + at + 12) & 2u) != 0;
    return true;
}

void check_streams(const dmc_gltf *g, const analysis &an, const dmc_gltf_stream *streams, uint32_t count,
                   std::vector<stream_in> &out, const std::string &name)
{
    if (an.vertex_count != dmc_gltf_vertex_count(g) || an.targets.empty())
        fail(DMC_ERROR_MISMATCH, "%s: its triangle primitives have %u vertices, the glTF handle %u: not the same file",
             name.c_str(), an.vertex_count, dmc_gltf_vertex_count(g));
    std::vector<char> seen(dmc_gltf_clip_count(g), 0);
    const dmc_gltf_scene *sc = &g->scene;
    std::vector<double> scratch(dmc_gltf_bake_scratch_size(sc) + 1);
    for (uint32_t i = 0; i < count; i++) {
        const dmc_gltf_stream *s = &streams[i];
        uint32_t G = 0;
        bool ordered = false;
        if (s->clip >= seen.size() || seen[s->clip] || !(s->timing.fps > 0) || !std::isfinite(s->timing.fps) ||
            s->frame_count == 0)
            fail(DMC_ERROR_INVALID_ARGUMENT, "dmc_gltf_write_scene: stream %u: clip %u is out of range or given "
                 "twice, or its fps or frame count is not positive", i, s->clip);
        seen[s->clip] = 1;
        if (!stream_layout(s->data, s->size, &G, &ordered) || G != an.vertex_count || !ordered)
            fail(DMC_ERROR_MISMATCH, "dmc_gltf_write_scene: stream %u (clip \"%s\") has no vertex map in glTF "
                 "order of %u vertices (encode it with dmc_vertex_map_input.keep_order 1)", i,
                 dmc_gltf_clip_name(g, s->clip), an.vertex_count);
        stream_in st{s, {}};
        std::vector<uint8_t> mirrored(sc->instance_count + 1, 0);
        dmc_gltf_mirrored_instances(sc, s->clip, sc->clips[s->clip].start, scratch.data(), mirrored.data());
        /* instances in order, as the targets: an instance's targets share its flag */
        size_t inst = 0;
        for (size_t t = 0; t < an.targets.size(); t++) {
            if (t > 0 && an.targets[t].node != an.targets[t - 1].node)
                inst++;
            st.mirrored.push_back(inst < sc->instance_count && mirrored[inst]);
        }
        out.push_back(st);
    }
}

/* Which streams go in: all first, then each one whose absence makes the
 * file no larger is left out, until none changes. replaced_bytes: what
 * leaving the clip's animation out saves, the stream not counted. */
std::vector<char> choose(const build_in &in, dmc_gltf_stream *streams, uint32_t count)
{
    std::vector<char> on(count, 1);
    std::vector<std::string> ignored;
    for (bool changed = true; changed;) {
        changed = false;
        for (uint32_t i = 0; i < count; i++) {
            if (!on[i])
                continue;
            size_t with = build(in, on, &ignored).size();
            on[i] = 0;
            size_t without = build(in, on, &ignored).size();
            if (without > with) {
                on[i] = 1;
            } else {
                changed = true;
            }
        }
    }
    for (uint32_t i = 0; i < count; i++) {
        std::vector<char> a = on, b = on;
        a[i] = 1;
        b[i] = 0;
        size_t with = build(in, a, &ignored).size(), without = build(in, b, &ignored).size();
        /* the stream as stored: base64 in a .gltf */
        size_t stored = in.binary ? streams[i].size : (streams[i].size + 2) / 3 * 4;
        streams[i].streamed = on[i];
        streams[i].replaced_bytes = without + stored > with ? without + stored - with : 0;
    }
    return on;
}

void note(dmc_gltf_scene_report *r, const std::string &text)
{
    if (r->note_count < DMC_GLTF_SCENE_MAX_NOTES)
        snprintf(r->notes[r->note_count++], sizeof r->notes[0], "%s", text.c_str());
}

void write_scene(const dmc_gltf *g, const char *source_path, const char *out_path, dmc_gltf_stream *streams,
                 uint32_t count, dmc_gltf_scene_report *report)
{
    source s;
    read_source(source_path, s);
    analysis an;
    analyse(s, an);
    std::vector<stream_in> checked;
    check_streams(g, an, streams, count, checked, s.name);
    build_in in{&s, &an, g, &checked, {}, {}, true, false, false};
    std::string out_name(out_path);
    size_t slash = out_name.find_last_of('/');
    in.other_dir = (slash == std::string::npos ? std::string(".") : out_name.substr(0, slash)) != s.dir;
    size_t len = strlen(out_path);
    in.binary = len >= 4 && tolower(static_cast<unsigned char>(out_path[len - 3])) == 'g' &&
                tolower(static_cast<unsigned char>(out_path[len - 2])) == 'l' &&
                tolower(static_cast<unsigned char>(out_path[len - 1])) == 'b' && out_path[len - 4] == '.';
    in.was_accessor = marked(s.j, array_size(s.j, "accessors"), [](const json &j, auto f) { accessor_refs(j, f); });
    in.was_view = marked(s.j, array_size(s.j, "bufferViews"), [](const json &j, auto f) { view_refs(j, f); });
    std::string unknown = unknown_extension(s.j);
    in.collect_unused = unknown.empty();
    std::vector<char> on = choose(in, streams, count);
    std::vector<std::string> notes;
    std::vector<uint8_t> out = build(in, on, &notes);
    if (!unknown.empty())
        notes.push_back("the file uses " + unknown + ", which dmc does not know and which may refer to accessors "
                        "by index: the replaced animation's accessors are kept");
    dmc_error e = {DMC_OK, {0}};
    if (dmc_write_bytes(out_path, out.data(), out.size(), &e) != DMC_OK)
        fail(e.status, "%s", e.message);
    report->source_bytes = s.bytes;
    report->output_bytes = out.size();
    for (const std::string &n : notes)
        note(report, n);
}

} // namespace

extern "C" dmc_status dmc_gltf_write_scene(const dmc_gltf *gltf, const char *source_path, const char *out_path,
                                           dmc_gltf_stream *streams, uint32_t stream_count,
                                           dmc_gltf_scene_report *report, dmc_error *err)
{
    dmc_gltf_scene_report local;
    if (!report)
        report = &local;
    memset(report, 0, sizeof *report);
    if (!gltf || !source_path || !out_path || !streams || !stream_count || gltf->scene.clips_only)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_gltf_write_scene: NULL argument, no stream, or a "
                        "glTF opened with DMC_GLTF_CLIPS_ONLY");
    try {
        write_scene(gltf, source_path, out_path, streams, stream_count, report);
    } catch (const failure &f) {
        return dmc_fail(err, f.status, "%s", f.message.c_str());
    } catch (const std::bad_alloc &) {
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "%s: out of memory writing the scene", out_path);
    } catch (const std::exception &e) {
        return dmc_fail(err, DMC_ERROR_FORMAT, "%s: %s", source_path, e.what());
    }
    return DMC_OK;
}

/* ---- the way back: a scene with streams to morph targets any player plays ----
 *
 * dmcdec model.dmc.glb -o out.glb (dmc_gltf_unstream_scene, dmc_io.h). Each
 * stream's world-space frames become morph targets of its target primitives,
 * in the primitive's own space: at the static pose the clip plays in (the
 * channels a stream replaced are gone, so its nodes and joints stay at their
 * rest transforms) a vertex's local-to-world map is affine (the node's world
 * matrix, or its blended skin matrix), so local = M^-1 world is exact, and
 * skins, materials and the other clips keep working. Position deltas as
 * SHORT integers on a power-of-two grid per node, which the node's scale or
 * its skin's inverse bind matrices put back (write_positions; 32-bit words
 * through meshopt's exponential filter where that cannot be exact), normal
 * deltas as normalised bytes (EXT_meshopt_compression, KHR_mesh_quantization);
 * LINEAR weights, one-hot per frame at the extension's frame times. */

namespace {

struct unstream_stream {
    const json *e;
    uint32_t G = 0, F = 0;
    std::vector<float> pos;      /* F * G * 3, world space, glTF vertex order */
    std::vector<uint32_t> group; /* G: the welded (coded) vertex, for seamless normals */
    std::vector<uint32_t> tris;  /* vmap triangles, G-vertex indices */
};

/* Decodes a whole .dmc into its G glTF vertices per frame (vmap, input order). */
void decode_whole(const uint8_t *d, size_t n, const std::string &what, unstream_stream &st)
{
    dmc_decoder *dec = nullptr;
    dmc_error err = {};
    dmc_vertex_map vm = {};
    dmc_stream_info info = {};
    std::vector<float> frame;
    bool done = false, pushed = false;
    auto bad = [&](const char *m) {
        std::string msg = what + ": " + m;
        dmc_decoder_destroy(dec);
        fail(DMC_ERROR_BAD_DATA, "%s", msg.c_str());
    };
    if (dmc_decoder_create(nullptr, &dec, &err) != DMC_OK)
        bad(err.message);
    while (!done) {
        dmc_event ev;
        if (dmc_decoder_next(dec, &ev, &err) != DMC_OK)
            bad(err.message);
        if (ev.type == DMC_EVENT_NEED_DATA) {
            if (pushed)
                dmc_decoder_finish(dec);
            else if (dmc_decoder_push(dec, d, n, &err) != DMC_OK)
                bad(err.message);
            pushed = true;
        } else if (ev.type == DMC_EVENT_HEADER) {
            dmc_decoder_info(dec, &info);
            if (dmc_decoder_vertex_map(dec, &vm) != DMC_OK || !vm.original_order)
                bad("the stream has no vertex map in glTF order (docs/GLTF_EXTENSION.md)");
            st.G = vm.vertex_count;
            st.F = info.frame_count;
            /* as the standalone GLB: the frames must fit a GLB's 4 GB as floats */
            if (!st.G || !st.F || static_cast<uint64_t>(st.G) * st.F > (uint64_t{1} << 31) / 12)
                bad("its vertex and frame counts are zero or do not fit a GLB");
            st.pos.resize(static_cast<size_t>(st.G) * st.F * 3);
            st.group.assign(vm.source, vm.source + st.G);
            st.tris.assign(vm.triangles, vm.triangles + static_cast<size_t>(info.triangle_count) * 3);
            frame.resize(static_cast<size_t>(info.vertex_count) * 3);
        } else if (ev.type == DMC_EVENT_SEGMENT) {
            dmc_segment_view view;
            dmc_decoder_segment(dec, ev.segment, &view);
            for (uint32_t k = view.first_frame; k < view.first_frame + view.frame_count; k++) {
                if (dmc_decoder_frame_positions(dec, k, 0, frame.data(), &err) != DMC_OK)
                    bad(err.message);
                float *o = st.pos.data() + static_cast<size_t>(k) * st.G * 3;
                for (uint32_t g = 0; g < st.G; g++)
                    memcpy(o + 3 * static_cast<size_t>(g), frame.data() + 3 * static_cast<size_t>(st.group[g]), 12);
            }
            dmc_decoder_release_segment(dec, ev.segment);
        } else if (ev.type == DMC_EVENT_END) {
            done = true;
        }
    }
    dmc_decoder_destroy(dec);
}

/* Node world matrices at the rest pose (the scene a stream plays in). */
void rest_world(const dmc_gltf_scene &sc, std::vector<double> &world)
{
    std::vector<char> done(sc.node_count, 0);
    world.assign(static_cast<size_t>(sc.node_count) * 16, 0.0);
    for (uint32_t n = 0; n < sc.node_count; n++) {
        std::vector<uint32_t> chain; /* n and its ancestors not done yet, the root last */
        for (int32_t a = static_cast<int32_t>(n); a >= 0 && !done[a]; a = sc.nodes[a].parent)
            chain.push_back(static_cast<uint32_t>(a));
        for (size_t i = chain.size(); i-- > 0;) {
            const dmc_gltf_node &nd = sc.nodes[chain[i]];
            double local[16];
            if (nd.has_matrix)
                memcpy(local, nd.matrix, sizeof local);
            else
                dmc_mat4_trs(nd.t, nd.r, nd.s, local);
            if (nd.parent >= 0)
                dmc_mat4_mul(&world[16 * static_cast<size_t>(nd.parent)], local, &world[16 * static_cast<size_t>(chain[i])]);
            else
                memcpy(&world[16 * static_cast<size_t>(chain[i])], local, sizeof local);
            done[chain[i]] = 1;
        }
    }
}

/* The inverse of the 3x3 part of a column-major affine matrix (false when singular). */
bool invert3(const double *m, double *inv)
{
    double a = m[0], b = m[4], c = m[8], d = m[1], e = m[5], f = m[9], g = m[2], h = m[6], i = m[10];
    double det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
    if (!(std::fabs(det) > 1e-300))
        return false;
    double r[9] = {e * i - f * h, c * h - b * i, b * f - c * e, f * g - d * i, a * i - c * g,
                   c * d - a * f, d * h - e * g, b * g - a * h, a * e - b * d}; /* row-major adjugate */
    for (int k = 0; k < 9; k++)
        inv[k] = r[k] / det;
    return true;
}

/* Area-weighted normals of the stream's G vertices in one frame, summed over
 * the copies of a welded vertex (group) so that UV seams do not crease. */
void stream_normals(const unstream_stream &st, uint32_t f, std::vector<float> &out)
{
    const float *p = st.pos.data() + static_cast<size_t>(f) * st.G * 3;
    uint32_t groups = 0;
    for (uint32_t g : st.group)
        groups = std::max(groups, g + 1);
    std::vector<double> acc(static_cast<size_t>(groups) * 3, 0.0);
    for (size_t t = 0; t + 2 < st.tris.size(); t += 3) {
        const float *a = p + 3 * static_cast<size_t>(st.tris[t]), *b = p + 3 * static_cast<size_t>(st.tris[t + 1]),
                    *c = p + 3 * static_cast<size_t>(st.tris[t + 2]);
        double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
        for (int k = 0; k < 3; k++)
            for (int q = 0; q < 3; q++)
                acc[3 * static_cast<size_t>(st.group[st.tris[t + k]]) + q] += n[q];
    }
    out.resize(static_cast<size_t>(st.G) * 3);
    for (uint32_t g = 0; g < st.G; g++)
        for (int q = 0; q < 3; q++)
            out[3 * static_cast<size_t>(g) + q] = static_cast<float>(acc[3 * static_cast<size_t>(st.group[g]) + q]);
}

/* The output's new bytes: plain views and meshopt views (buffer 0 holds the
 * bytes, buffer 1 is the decoded sizes' fallback without data). */
struct new_bytes {
    json &o;
    std::vector<uint8_t> &bin;
    bool plain;
    size_t fallback = 0;

    /* A plain view; stride: for vertex data shared by several accessors
     * (glTF requires it then), 0 for none. */
    size_t view(const void *d, size_t n, size_t stride = 0)
    {
        json bv = json::object();
        bv["buffer"] = 0;
        bv["byteOffset"] = append(bin, static_cast<const uint8_t *>(d), n, 0);
        bv["byteLength"] = n;
        if (stride)
            bv["byteStride"] = stride;
        o["bufferViews"].push_back(bv);
        return o["bufferViews"].size() - 1;
    }

    /* count float VEC3s on a grid of 2^e (meshopt's exponential filter
     * with one exponent for all: the mantissas are the grid integers, which
     * the vertex codec compresses as it does shorts), or plain floats. The
     * values are replaced by what a decoder gets back (min, max exact). */
    size_t vec3(std::vector<float> &v, int exp2)
    {
        size_t count = v.size() / 3;
        if (plain)
            return view(v.data(), v.size() * 4, 12);
        std::vector<uint32_t> filtered(v.size());
        for (size_t i = 0; i < v.size(); i++) {
            double k = std::nearbyint(std::ldexp(static_cast<double>(v[i]), -exp2));
            if (!(std::fabs(k) < 8388608.0))
                fail(DMC_ERROR_TOO_LARGE, "a morph target value %g does not fit 24 bits of a 2^%d grid", v[i], exp2);
            filtered[i] = (static_cast<uint32_t>(exp2) << 24) | (static_cast<uint32_t>(static_cast<int32_t>(k)) & 0xFFFFFFu);
            v[i] = static_cast<float>(std::ldexp(k, exp2));
        }
        return compressed_view(dmc_gltf_io::meshopt_encode(filtered.data(), count, 12, false), count, 12, "EXPONENTIAL");
    }

    /* count VEC3s as SHORT integers k, the values k 2^e (4 shorts a vertex,
     * meshopt compressed); the values are replaced by the k. */
    size_t short3(std::vector<float> &v, int exp2)
    {
        size_t count = v.size() / 3;
        std::vector<int16_t> q(count * 4, 0);
        for (size_t i = 0; i < v.size(); i++) {
            double k = std::nearbyint(std::ldexp(static_cast<double>(v[i]), -exp2));
            if (!(std::fabs(k) <= 32767.0))
                fail(DMC_ERROR_TOO_LARGE, "a morph target value %g does not fit 16 bits of a 2^%d grid", v[i], exp2);
            q[i / 3 * 4 + i % 3] = static_cast<int16_t>(k);
            v[i] = static_cast<float>(k);
        }
        return compressed_view(dmc_gltf_io::meshopt_encode(q.data(), count, 8, false), count, 8, nullptr);
    }

    /* Normal deltas as normalised bytes (KHR_mesh_quantization), 4 a vertex,
     * meshopt compressed; plain: floats. */
    size_t snorm8(const std::vector<float> &v)
    {
        size_t count = v.size() / 3;
        if (plain)
            return view(v.data(), v.size() * 4, 12);
        std::vector<int8_t> q(count * 4, 0);
        for (size_t i = 0; i < v.size(); i++)
            q[i / 3 * 4 + i % 3] = static_cast<int8_t>(std::lround(std::max(-1.0f, std::min(1.0f, v[i])) * 127.0f));
        return compressed_view(dmc_gltf_io::meshopt_encode(q.data(), count, 4, false), count, 4, nullptr);
    }

    size_t compressed_view(const std::vector<uint8_t> &enc, size_t count, size_t stride, const char *filter)
    {
        o["bufferViews"].push_back(dmc_gltf_io::meshopt_view<json>(bin, &fallback, enc, count, stride, false, filter));
        return o["bufferViews"].size() - 1;
    }

    size_t accessor(json a)
    {
        if (!o.contains("accessors"))
            o["accessors"] = json::array();
        o["accessors"].push_back(a);
        return o["accessors"].size() - 1;
    }
};

json vec3_accessor(size_t view, size_t offset, uint32_t count, const float *v, bool minmax)
{
    json a = json::object();
    a["bufferView"] = view;
    a["byteOffset"] = offset;
    a["componentType"] = 5126;
    a["count"] = count;
    a["type"] = "VEC3";
    if (minmax) {
        std::vector<float> lo(3, HUGE_VALF), hi(3, -HUGE_VALF);
        for (size_t i = 0; i < static_cast<size_t>(count) * 3; i++) {
            lo[i % 3] = std::min(lo[i % 3], v[i]);
            hi[i % 3] = std::max(hi[i % 3], v[i]);
        }
        a["min"] = lo;
        a["max"] = hi;
    }
    return a;
}

/* Area-weighted normals of a primitive at rest (its positions, no
 * targets), summed over the copies of a welded vertex (group). */
void rest_normals(const dmc_gltf_primitive &p, const uint32_t *group, std::vector<float> &out)
{
    std::vector<uint32_t> ids(group, group + p.vertex_count);
    std::vector<uint32_t> sorted(ids);
    std::sort(sorted.begin(), sorted.end());
    sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
    for (uint32_t &g : ids)
        g = static_cast<uint32_t>(std::lower_bound(sorted.begin(), sorted.end(), g) - sorted.begin());
    std::vector<double> acc(sorted.size() * 3, 0.0);
    for (size_t t = 0; t < static_cast<size_t>(p.triangle_count) * 3; t += 3) {
        const float *a = p.positions + 3 * static_cast<size_t>(p.triangles[t]),
                    *b = p.positions + 3 * static_cast<size_t>(p.triangles[t + 1]),
                    *d = p.positions + 3 * static_cast<size_t>(p.triangles[t + 2]);
        double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
        double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
        for (int k = 0; k < 3; k++)
            for (int q = 0; q < 3; q++)
                acc[3 * static_cast<size_t>(ids[p.triangles[t + k]]) + q] += n[q];
    }
    out.resize(static_cast<size_t>(p.vertex_count) * 3);
    for (uint32_t i = 0; i < p.vertex_count; i++) {
        const double *n = &acc[3 * static_cast<size_t>(ids[i])];
        double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int q = 0; q < 3; q++)
            out[3 * static_cast<size_t>(i) + q] = len > 0 ? static_cast<float>(n[q] / len) : q == 2 ? 1.0f : 0.0f;
    }
}

/* What one target primitive of one stream contributes. */
/* The position targets of one stream on one primitive, written once every
 * stream has added its own (the compressed output: the node's grid depends
 * on all of them). */
struct pending_positions {
    long node, mesh, primitive; /* the output's node, mesh, primitive */
    long reader_mesh;           /* the reader's mesh and primitive (it skips points and lines) */
    uint32_t reader_primitive;
    bool skinned;
    std::vector<float> dp; /* F * count * 3 local deltas, frame-major */
    uint32_t count;
    int exp2;                 /* this one's own grid: 2^exp2 */
    std::vector<size_t> accessors; /* one a frame, filled by write_positions */
};

struct unstream_ctx {
    const source &s;
    const dmc_gltf_scene &sc;
    const std::vector<double> &world, &joint_mats; /* per node; per skin joint (skin_base) */
    const std::vector<size_t> &skin_base;
    new_bytes &nb;
    std::vector<pending_positions> pending; /* compressed only */
};

/* The F position (and normal) targets of one target primitive: local =
 * M^-1 world at the rest pose, minus what the primitive shows there. */
void add_stream_targets(unstream_ctx &c, json &prim, long out_mesh, const unstream_stream &st, const json &t,
                        const std::string &what, const std::vector<std::vector<float>> &normals)
{
    long node = t["node"].get<long>(), mesh = t["mesh"].get<long>(), pi = t["primitive"].get<long>();
    uint32_t first = t["firstVertex"].get<uint32_t>(), count = t["vertexCount"].get<uint32_t>();
    if (static_cast<uint64_t>(node) >= c.sc.node_count || static_cast<uint64_t>(mesh) >= c.sc.mesh_count)
        fail(DMC_ERROR_BAD_DATA, "%s: node %ld or mesh %ld is not one the scene's reader knows", what.c_str(), node,
             mesh);
    const json &jm = c.s.j["meshes"][static_cast<size_t>(mesh)];
    uint32_t bp = 0; /* the reader's index: it skips points and lines */
    for (long k = 0; k < pi; k++)
        bp += is_triangles(jm["primitives"][static_cast<size_t>(k)]);
    if (bp >= c.sc.meshes[mesh].primitive_count || c.sc.meshes[mesh].primitives[bp].vertex_count != count ||
        static_cast<uint64_t>(first) + count > st.G)
        fail(DMC_ERROR_BAD_DATA, "%s: its primitive (mesh %ld, primitive %ld) does not have %u vertices from %u of "
             "the stream's %u", what.c_str(), mesh, pi, count, first, st.G);
    const dmc_gltf_primitive &p = c.sc.meshes[mesh].primitives[bp];
    const dmc_gltf_node &nd = c.sc.nodes[node];
    const double *dw = nd.weight_count ? nd.weights : c.sc.meshes[mesh].weights;
    uint32_t dwn = nd.weight_count ? nd.weight_count : c.sc.meshes[mesh].weight_count;
    bool skinned = nd.skin >= 0 && p.influences;
    /* normal targets are deltas from the rest pose's computed normals (not
     * the authored ones, whatever their storage): zero where nothing moves,
     * and the authored shading kept. A primitive without NORMAL gets none:
     * a player shades it flat from the positions it draws (glTF 2.0 asks so),
     * as the source is shown, and that follows the targets by itself */
    std::vector<float> base_n;
    const json *attrs = member(jm["primitives"][static_cast<size_t>(pi)], "attributes");
    const json *old_targets = member(prim, "targets");
    bool no_targets = !old_targets || old_targets->empty();
    bool want_normals = attrs && attrs->contains("NORMAL") && (no_targets || (*old_targets)[0].contains("NORMAL"));
    if (want_normals)
        rest_normals(p, &st.group[first], base_n);
    std::vector<float> dp(static_cast<size_t>(count) * st.F * 3), dn(want_normals ? dp.size() : 0);
    for (uint32_t v = 0; v < count; v++) {
        double m[16] = {0}, inv[9], rest[3];
        if (skinned) {
            double sum = 0;
            for (uint32_t k = 0; k < p.influences; k++)
                sum += p.joint_weights[v * p.influences + k];
            for (uint32_t k = 0; k < p.influences && sum > 0; k++) {
                double w = p.joint_weights[v * p.influences + k] / sum;
                const double *jm4 = &c.joint_mats[16 * (c.skin_base[nd.skin] + p.joints[v * p.influences + k])];
                for (int i = 0; i < 16 && w != 0; i++)
                    m[i] += w * jm4[i];
            }
            if (!(sum > 0))
                memcpy(m, &c.world[16 * static_cast<size_t>(node)], sizeof m);
        } else {
            memcpy(m, &c.world[16 * static_cast<size_t>(node)], sizeof m);
        }
        if (!invert3(m, inv))
            fail(DMC_ERROR_UNSUPPORTED, "%s: vertex %u of node %ld has a singular world (skin) matrix at the rest "
                 "pose: its local position cannot be recovered", what.c_str(), v, node);
        for (int q = 0; q < 3; q++) {
            rest[q] = p.positions[3 * static_cast<size_t>(v) + q];
            for (uint32_t k = 0; k < p.target_count && k < dwn; k++)
                rest[q] += dw[k] * p.targets[(static_cast<size_t>(k) * count + v) * 3 + q];
        }
        for (uint32_t f = 0; f < st.F; f++) {
            const float *w = &st.pos[(static_cast<size_t>(f) * st.G + first + v) * 3];
            double d[3] = {w[0] - m[12], w[1] - m[13], w[2] - m[14]};
            float *o = &dp[(static_cast<size_t>(f) * count + v) * 3];
            for (int q = 0; q < 3; q++)
                o[q] = static_cast<float>(inv[3 * q] * d[0] + inv[3 * q + 1] * d[1] + inv[3 * q + 2] * d[2] - rest[q]);
            if (!want_normals)
                continue;
            /* normals go back by the transpose (the inverse of the inverse transpose) */
            const float *nw = &normals[f][3 * static_cast<size_t>(first + v)];
            double nl[3], len = 0;
            for (int q = 0; q < 3; q++) {
                nl[q] = m[4 * q] * nw[0] + m[4 * q + 1] * nw[1] + m[4 * q + 2] * nw[2];
                len += nl[q] * nl[q];
            }
            len = std::sqrt(len);
            float *on = &dn[(static_cast<size_t>(f) * count + v) * 3];
            for (int q = 0; q < 3; q++)
                on[q] = len > 0 ? static_cast<float>(nl[q] / len - base_n[3 * static_cast<size_t>(v) + q]) : 0.0f;
        }
    }
    /* the grid: a power of two at most 1/16383 of the largest local extent
     * over all frames (as fine as the 14-bit grid of the standalone GLB);
     * normal deltas in steps of 1/128 (as normalised bytes) */
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}, extent = 0;
    for (size_t i = 0; i < dp.size(); i++) {
        double x = dp[i] + p.positions[(i / 3) % count * 3 + i % 3];
        lo[i % 3] = std::min(lo[i % 3], x);
        hi[i % 3] = std::max(hi[i % 3], x);
    }
    for (int q = 0; q < 3; q++)
        extent = std::max(extent, hi[q] - lo[q]);
    int e = extent > 0 ? static_cast<int>(std::floor(std::log2(extent / 16383.0))) : -20;
    e = std::max(-100, std::min(100, e));
    size_t pv = c.nb.plain ? c.nb.vec3(dp, e) : 0, nv = want_normals ? c.nb.snorm8(dn) : 0;
    pending_positions pend{node, out_mesh, pi, mesh, bp, skinned, {}, count, e, {}};
    json extra = json::object(); /* attributes of the older targets we do not compute: zero */
    if (old_targets && !old_targets->empty())
        for (auto it = (*old_targets)[0].begin(); it != (*old_targets)[0].end(); ++it)
            if (it.key() != "POSITION" && !(want_normals && it.key() == "NORMAL")) {
                const json &oa = c.s.j["accessors"][it.value().get<size_t>()];
                json z = json::object();
                z["componentType"] = 5126;
                z["count"] = count;
                z["type"] = oa.value("type", "VEC3");
                extra[it.key()] = c.nb.accessor(z);
            }
    if (!prim.contains("targets"))
        prim["targets"] = json::array();
    for (uint32_t f = 0; f < st.F; f++) {
        json tj = json::object();
        size_t off = static_cast<size_t>(f) * count;
        if (c.nb.plain)
            tj["POSITION"] = c.nb.accessor(vec3_accessor(pv, off * 12, count, &dp[off * 3], true));
        else
            pend.accessors.push_back(tj["POSITION"] = c.nb.accessor(json::object())); /* write_positions fills it */
        if (want_normals) {
            json na = vec3_accessor(nv, off * (c.nb.plain ? 12 : 4), count, nullptr, false);
            if (!c.nb.plain) {
                na["componentType"] = 5120;
                na["normalized"] = true;
            }
            tj["NORMAL"] = c.nb.accessor(na);
        }
        for (auto it = extra.begin(); it != extra.end(); ++it)
            tj[it.key()] = it.value();
        prim["targets"].push_back(tj);
    }
    if (!c.nb.plain) {
        pend.dp = std::move(dp);
        c.pending.push_back(std::move(pend));
    }
}

/* How many times the output refers to accessor a (meshes, skins, animations,
 * instancing): a rewrite in place needs one. */
size_t accessor_uses(const json &o, size_t a)
{
    size_t n = 0;
    auto count = [&](const json *x) {
        if (x && x->is_object())
            for (auto it = x->begin(); it != x->end(); ++it)
                n += it.value().is_number_unsigned() && it.value().get<size_t>() == a;
    };
    for (const json &m : o.value("meshes", json::array()))
        for (const json &p : m.value("primitives", json::array())) {
            count(member(p, "attributes"));
            n += member(p, "indices") && p["indices"].is_number_unsigned() && p["indices"].get<size_t>() == a;
            for (const json &t : p.value("targets", json::array()))
                count(&t);
        }
    for (const json &k : o.value("skins", json::array()))
        n += member(k, "inverseBindMatrices") && k["inverseBindMatrices"] == a;
    for (const json &an : o.value("animations", json::array()))
        for (const json &sp : an.value("samplers", json::array()))
            n += (sp.value("input", json()) == a) + (sp.value("output", json()) == a);
    for (const json &nd : o.value("nodes", json::array()))
        if (const json *e = member(nd, "extensions"))
            if (const json *i = member(*e, "EXT_mesh_gpu_instancing"))
                count(member(*i, "attributes"));
    return n;
}

/* Can the node's mesh take integer targets on a grid 2^e, its positions
 * divided by 2^e and 2^e put back by a transform? Only where that is exact,
 * and the same for glTF and three.js: every primitive of the node's (own)
 * mesh is a stream's, none had targets of the source's; a skinned node
 * (whose transform glTF ignores) through its inverse bind matrices, when
 * its rest world matrix has no translation (three applies it before the
 * skin, and a scale then commutes with it); another node through its own
 * scale, when it has no children, camera, extensions or animated TRS. */
bool can_scale(const unstream_ctx &c, const json &o, long node, const std::vector<pending_positions *> &list,
               size_t targets_before)
{
    const json &nd = o["nodes"][static_cast<size_t>(node)];
    const json &m = o["meshes"][static_cast<size_t>(list[0]->mesh)];
    std::set<long> prims;
    for (const pending_positions *p : list) {
        prims.insert(p->primitive);
        if (p->skinned != list[0]->skinned)
            return false;
    }
    if (targets_before != 0 || prims.size() != array_size(m, "primitives"))
        return false;
    for (const json &p : m["primitives"]) {
        const json *a = member(p, "attributes");
        if (!a || !member(*a, "POSITION") || !(*a)["POSITION"].is_number_unsigned())
            return false;
    }
    if (list[0]->skinned) {
        const double *w = &c.world[16 * static_cast<size_t>(node)];
        return w[12] == 0 && w[13] == 0 && w[14] == 0 && member(nd, "skin") && nd["skin"].is_number_unsigned() &&
               nd["skin"].get<size_t>() < c.sc.skin_count;
    }
    if (member(nd, "skin") || array_size(nd, "children") || member(nd, "camera") || member(nd, "extensions"))
        return false;
    for (const json &e : o.value("extensionsUsed", json::array()))
        if (e == "KHR_animation_pointer")
            return false;
    for (const json &an : o.value("animations", json::array()))
        for (const json &ch : an.value("channels", json::array())) {
            const json *t = member(ch, "target");
            if (t && t->value("node", json()) == node && t->value("path", std::string()) != "weights")
                return false;
        }
    return true;
}

/* Divides a primitive's POSITION by 2^e (exact: a power of two), in place
 * when it is float data only it uses, else as a new float accessor. */
void scale_positions(unstream_ctx &c, json &o, json &prim, const dmc_gltf_primitive &p, int e)
{
    size_t a = prim["attributes"]["POSITION"].get<size_t>();
    json &acc = o["accessors"][a];
    bool in_place = acc.value("componentType", 0) == 5126 && !acc.value("normalized", false) && !member(acc, "sparse") &&
                    member(acc, "bufferView") && accessor_uses(o, a) == 1 && acc.value("count", uint64_t{0}) == p.vertex_count;
    std::vector<float> v(static_cast<size_t>(p.vertex_count) * 3);
    for (size_t i = 0; i < v.size(); i++)
        v[i] = static_cast<float>(std::ldexp(static_cast<double>(p.positions[i]), -e));
    if (in_place) {
        const json &bv = o["bufferViews"][acc["bufferView"].get<size_t>()];
        size_t stride = bv.value("byteStride", size_t{12}), at = bv.value("byteOffset", size_t{0}) + acc.value("byteOffset", size_t{0});
        if (at + (p.vertex_count ? (p.vertex_count - 1) * stride + 12 : 0) > c.nb.bin.size())
            in_place = false;
        else
            for (size_t i = 0; i < p.vertex_count; i++)
                memcpy(c.nb.bin.data() + at + i * stride, &v[3 * i], 12);
    }
    json na = vec3_accessor(in_place ? acc["bufferView"].get<size_t>() : c.nb.view(v.data(), v.size() * 4), 0,
                            p.vertex_count, v.data(), true);
    if (in_place) {
        acc["min"] = na["min"];
        acc["max"] = na["max"];
    } else {
        prim["attributes"]["POSITION"] = c.nb.accessor(na);
    }
}

/* The compressed position targets, once every stream has added its own: per
 * node, SHORT integers on one grid 2^e (the coarsest of its views' own, then
 * coarser until every delta fits 16 bits) with 2^e in a transform and the
 * positions divided by it (can_scale); elsewhere each view in 32-bit words
 * through meshopt's EXPONENTIAL filter on its own grid. */
void write_positions(unstream_ctx &c, json &o, const std::map<long, size_t> &first_new)
{
    std::map<long, std::vector<pending_positions *>> by_node;
    for (pending_positions &p : c.pending)
        by_node[p.node].push_back(&p);
    for (auto &entry : by_node) {
        long node = entry.first;
        std::vector<pending_positions *> &list = entry.second;
        bool scaled = can_scale(c, o, node, list, first_new.at(list[0]->mesh));
        int e = -100;
        double big = 0;
        for (const pending_positions *p : list) {
            e = std::max(e, p->exp2);
            for (float x : p->dp)
                big = std::max(big, std::fabs(static_cast<double>(x)));
        }
        while (std::ldexp(big, -e) >= 32767.0 && e < 100)
            e++;
        for (pending_positions *p : list) {
            size_t pv = scaled ? c.nb.short3(p->dp, e) : c.nb.vec3(p->dp, p->exp2);
            for (size_t f = 0; f < p->accessors.size(); f++) {
                size_t off = f * p->count;
                json a = vec3_accessor(pv, off * (scaled ? 8 : 12), p->count, &p->dp[off * 3], true);
                if (scaled) {
                    a["componentType"] = 5122;
                    for (const char *k : {"min", "max"})
                        for (json &x : a[k])
                            x = static_cast<int>(x.get<float>());
                }
                o["accessors"][p->accessors[f]] = a;
            }
            std::vector<float>().swap(p->dp);
        }
        if (!scaled)
            continue;
        json &nd = o["nodes"][static_cast<size_t>(node)];
        json &m = o["meshes"][static_cast<size_t>(list[0]->mesh)];
        std::set<long> done;
        for (const pending_positions *p : list)
            if (done.insert(p->primitive).second)
                scale_positions(c, o, m["primitives"][static_cast<size_t>(p->primitive)],
                                c.sc.meshes[p->reader_mesh].primitives[p->reader_primitive], e);
        double k = std::ldexp(1.0, e);
        if (list[0]->skinned) {
            /* IBM' = IBM diag(2^e, 2^e, 2^e, 1): the joints see the positions they saw */
            size_t skin = nd["skin"].get<size_t>();
            const dmc_gltf_skin &sk = c.sc.skins[skin];
            std::vector<float> ibm(static_cast<size_t>(sk.joint_count) * 16);
            for (size_t i = 0; i < ibm.size(); i++)
                ibm[i] = static_cast<float>(sk.inverse_bind[i] * (i % 16 < 12 ? k : 1.0));
            size_t users = 0;
            for (const json &n : o["nodes"])
                users += n.value("skin", json()) == skin;
            json &js = o["skins"][skin];
            const json *old = member(js, "inverseBindMatrices");
            size_t oa = old && old->is_number_unsigned() ? old->get<size_t>() : SIZE_MAX;
            const json *acc = oa < array_size(o, "accessors") ? &o["accessors"][oa] : nullptr;
            const json *bv = acc && member(*acc, "bufferView") ? &o["bufferViews"][(*acc)["bufferView"].get<size_t>()] : nullptr;
            size_t at = bv ? bv->value("byteOffset", size_t{0}) + acc->value("byteOffset", size_t{0}) : 0;
            if (users == 1 && bv && accessor_uses(o, oa) == 1 && acc->value("componentType", 0) == 5126 &&
                !member(*acc, "sparse") && acc->value("count", uint64_t{0}) == sk.joint_count &&
                bv->value("byteStride", size_t{64}) == 64 && at + ibm.size() * 4 <= c.nb.bin.size()) {
                memcpy(c.nb.bin.data() + at, ibm.data(), ibm.size() * 4); /* its only user: in place */
                json &a = o["accessors"][oa];
                if (member(a, "min") || member(a, "max")) {
                    std::vector<float> lo(16, HUGE_VALF), hi(16, -HUGE_VALF);
                    for (size_t i = 0; i < ibm.size(); i++) {
                        lo[i % 16] = std::min(lo[i % 16], ibm[i]);
                        hi[i % 16] = std::max(hi[i % 16], ibm[i]);
                    }
                    a["min"] = lo;
                    a["max"] = hi;
                }
            } else {
                json a = json::object();
                a["bufferView"] = c.nb.view(ibm.data(), ibm.size() * 4);
                a["componentType"] = 5126;
                a["count"] = sk.joint_count;
                a["type"] = "MAT4";
                if (users > 1) { /* the other nodes keep theirs */
                    o["skins"].push_back(js);
                    nd["skin"] = o["skins"].size() - 1;
                }
                o["skins"][nd["skin"].get<size_t>()]["inverseBindMatrices"] = c.nb.accessor(a);
            }
        } else if (member(nd, "matrix")) {
            for (int i = 0; i < 12; i++)
                nd["matrix"][static_cast<size_t>(i)] = nd["matrix"][static_cast<size_t>(i)].get<double>() * k;
        } else {
            json sc = member(nd, "scale") ? nd["scale"] : json::array({1.0, 1.0, 1.0});
            for (json &x : sc)
                x = x.get<double>() * k;
            nd["scale"] = sc;
        }
    }
}

/* Key times of a stream (docs/GLTF_EXTENSION.md, "Time"), strictly increasing. */
std::vector<float> stream_times(const json &e, uint32_t F)
{
    double start = e["startTime"].get<double>(), end = e["endTime"].get<double>(), fps = e["fps"].get<double>();
    std::vector<float> t(F);
    for (uint32_t i = 0; i < F; i++) {
        t[i] = static_cast<float>(i + 1 == F && F > 1 ? end : start + i / fps);
        if (i && t[i] <= t[i - 1])
            t[i] = std::nextafter(t[i - 1], HUGE_VALF);
    }
    return t;
}

/* The LINEAR weights of one node for one stream: W weights per key, the
 * older targets at their defaults, target base + f one-hot at key f (a
 * sparse accessor: only those are stored). Returns the sampler's output. */
size_t weights_output(new_bytes &nb, uint32_t F, uint32_t W, uint32_t base, const std::vector<double> &defaults)
{
    if (static_cast<uint64_t>(F) * W >= (uint64_t{1} << 32))
        fail(DMC_ERROR_TOO_LARGE, "%u keys of %u morph weights do not fit a glTF sparse accessor", F, W);
    std::vector<uint32_t> idx;
    std::vector<float> val;
    for (uint32_t f = 0; f < F; f++) {
        for (uint32_t k = 0; k < defaults.size(); k++)
            if (defaults[k] != 0) {
                idx.push_back(f * W + k);
                val.push_back(static_cast<float>(defaults[k]));
            }
        idx.push_back(f * W + base + f);
        val.push_back(1.0f);
    }
    json a = json::object();
    a["componentType"] = 5126;
    a["count"] = static_cast<size_t>(F) * W;
    a["type"] = "SCALAR";
    json sp = json::object();
    sp["count"] = idx.size();
    sp["indices"] = {{"bufferView", nb.view(idx.data(), idx.size() * 4)}, {"componentType", 5125}};
    sp["values"] = {{"bufferView", nb.view(val.data(), val.size() * 4)}};
    a["sparse"] = sp;
    return nb.accessor(a);
}

/* glTF wants as many targets in every primitive of a mesh: the points and
 * lines primitives a stream does not drive get zero position targets. */
void pad_targets(new_bytes &nb, json &mesh)
{
    size_t W = 0;
    for (const json &p : mesh["primitives"])
        W = std::max(W, array_size(p, "targets"));
    for (json &p : mesh["primitives"]) {
        const json *a = member(p, "attributes");
        const json *pos = a ? member(*a, "POSITION") : nullptr;
        if (array_size(p, "targets") == W || !pos || !pos->is_number_unsigned() ||
            pos->get<size_t>() >= array_size(nb.o, "accessors"))
            continue;
        json z = json::object();
        z["componentType"] = 5126;
        z["count"] = nb.o["accessors"][pos->get<size_t>()].value("count", uint64_t{0});
        z["type"] = "VEC3";
        z["min"] = {0.0, 0.0, 0.0};
        z["max"] = {0.0, 0.0, 0.0};
        size_t zero = nb.accessor(z);
        if (!p.contains("targets"))
            p["targets"] = json::array();
        while (p["targets"].size() < W)
            p["targets"].push_back({{"POSITION", zero}});
    }
}

void drop_extension(json &o)
{
    if (o.contains("extensions") && o["extensions"].is_object()) {
        o["extensions"].erase(EXTENSION);
        if (o["extensions"].empty())
            o.erase("extensions");
    }
    for (const char *k : {"extensionsUsed", "extensionsRequired"})
        if (o.contains(k) && o[k].is_array()) {
            json kept = json::array();
            for (const json &e : o[k])
                if (e != EXTENSION)
                    kept.push_back(e);
            if (kept.empty())
                o.erase(k);
            else
                o[k] = kept;
        }
}

void add_required(json &o, const char *name)
{
    for (const char *k : {"extensionsUsed", "extensionsRequired"}) {
        if (!o.contains(k))
            o[k] = json::array();
        if (std::find(o[k].begin(), o[k].end(), json(name)) == o[k].end())
            o[k].push_back(name);
    }
}

void unstream(const char *in_path, const char *out_path, bool plain)
{
    source s;
    read_source(in_path, s);
    const json *ext = member(s.j, "extensions");
    ext = ext ? member(*ext, EXTENSION) : nullptr;
    const json *streams = ext ? member(*ext, "streams") : nullptr;
    if (!streams || !streams->is_array() || streams->empty())
        fail(DMC_ERROR_FORMAT, "%s: no %s streams (a scene written by dmcenc model.glb -o model.dmc.glb)", in_path,
             EXTENSION);
    dmc_gltf *g = nullptr;
    dmc_error err = {};
    if (dmc_gltf_create(in_path, nullptr, &g, &err) != DMC_OK)
        fail(err.status, "%s", err.message);
    std::unique_ptr<dmc_gltf, void (*)(dmc_gltf *)> keep(g, dmc_gltf_destroy);
    const dmc_gltf_scene &sc = g->scene;
    std::vector<double> world, joint_mats;
    std::vector<size_t> skin_base;
    rest_world(sc, world);
    for (uint32_t k = 0; k < sc.skin_count; k++) {
        skin_base.push_back(joint_mats.size() / 16);
        for (uint32_t j = 0; j < sc.skins[k].joint_count; j++) {
            double m[16];
            dmc_mat4_mul(&world[16 * static_cast<size_t>(sc.skins[k].joints[j])], sc.skins[k].inverse_bind + 16 * j, m);
            joint_mats.insert(joint_mats.end(), m, m + 16);
        }
    }
    json o = s.j;
    drop_extension(o);
    /* the streams' views go (nothing else refers to them) */
    std::vector<char> was = marked(s.j, array_size(s.j, "bufferViews"), [](const json &j, auto f) { view_refs(j, f); });
    std::vector<unstream_stream> st(streams->size());
    for (size_t i = 0; i < st.size(); i++) {
        const json &e = (*streams)[i];
        std::string what = std::string(in_path) + ": stream " + std::to_string(i);
        for (const char *k : {"bufferView", "startTime", "endTime", "fps", "frameCount", "targets"})
            if (!member(e, k))
                fail(DMC_ERROR_FORMAT, "%s has no \"%s\"", what.c_str(), k);
        long v = index_of(e, "bufferView", was.size(), what);
        const json &bv = s.j["bufferViews"][static_cast<size_t>(v)];
        long b = index_of(bv, "buffer", s.buffers.size(), what + "'s buffer view");
        uint64_t at = bv.value("byteOffset", uint64_t{0}), n = bv.value("byteLength", uint64_t{0});
        if (b < 0 || at > s.buffers[b].size() || n > s.buffers[b].size() - at)
            fail(DMC_ERROR_FORMAT, "%s: its buffer view lies outside its buffer", what.c_str());
        was[static_cast<size_t>(v)] = 1;
        st[i].e = &e;
        decode_whole(s.buffers[b].data() + at, static_cast<size_t>(n), what, st[i]);
        if (st[i].F != e["frameCount"].get<uint32_t>() || !(e["fps"].get<double>() > 0))
            fail(DMC_ERROR_BAD_DATA, "%s: %u frames decoded, frameCount says %u (or fps is not positive)", what.c_str(),
                 st[i].F, e["frameCount"].get<uint32_t>());
    }
    collect(o, "bufferViews", was, [](json &j, auto f) { view_refs(j, f); });
    std::vector<uint8_t> bin;
    pack_views(o, s, bin);
    std::vector<std::string> notes;
    embed_images(o, s, bin, &notes);
    if (!o.contains("bufferViews"))
        o["bufferViews"] = json::array();
    new_bytes nb{o, bin, plain};
    unstream_ctx c{s, sc, world, joint_mats, skin_base, nb, {}};
    /* a mesh used by several nodes gets a copy per streamed node: the local
     * positions differ with the node */
    std::vector<long> users(array_size(o, "meshes"), 0), out_mesh(array_size(o, "nodes"), -1);
    struct pending_channel {
        size_t stream;
        long node;
        uint32_t base;
        size_t input;
    };
    std::vector<pending_channel> pending;
    std::map<long, size_t> first_new; /* per output mesh: its first target added here */
    for (size_t n = 0; n < array_size(o, "nodes"); n++)
        if (member(o["nodes"][n], "mesh") && o["nodes"][n]["mesh"].is_number_unsigned() &&
            o["nodes"][n]["mesh"].get<size_t>() < users.size())
            users[o["nodes"][n]["mesh"].get<size_t>()]++;
    for (size_t i = 0; i < st.size(); i++) {
        const json &targets = (*st[i].e)["targets"];
        std::vector<std::vector<float>> normals(st[i].F);
        for (uint32_t f = 0; f < st[i].F; f++)
            stream_normals(st[i], f, normals[f]);
        std::set<long> nodes_done;
        std::vector<float> times = stream_times(*st[i].e, st[i].F);
        json times_acc = json::object();
        times_acc["bufferView"] = nb.view(times.data(), times.size() * 4);
        times_acc["componentType"] = 5126;
        times_acc["count"] = st[i].F;
        times_acc["type"] = "SCALAR";
        times_acc["min"] = {times.front()};
        times_acc["max"] = {times.back()};
        size_t input = nb.accessor(times_acc);
        std::vector<std::pair<long, size_t>> channels; /* node, weights output */
        for (size_t k = 0; k < targets.size(); k++) {
            const json &t = targets[k];
            std::string what = std::string(in_path) + ": stream " + std::to_string(i) + " target " + std::to_string(k);
            long node = index_of(t, "node", array_size(o, "nodes"), what);
            long mesh = index_of(t, "mesh", array_size(s.j, "meshes"), what);
            long pi = index_of(t, "primitive", mesh >= 0 ? array_size(s.j["meshes"][static_cast<size_t>(mesh)], "primitives") : 0, what);
            if (node < 0 || mesh < 0 || pi < 0 || !member(t, "firstVertex") || !member(t, "vertexCount") ||
                o["nodes"][static_cast<size_t>(node)].value("mesh", -1L) != (out_mesh[node] >= 0 ? out_mesh[node] : mesh))
                fail(DMC_ERROR_FORMAT, "%s: node, mesh, primitive, firstVertex or vertexCount is missing or wrong",
                     what.c_str());
            if (out_mesh[node] < 0) {
                out_mesh[node] = mesh;
                if (users[mesh] > 1) {
                    users[mesh]--;
                    o["meshes"].push_back(o["meshes"][static_cast<size_t>(mesh)]);
                    out_mesh[node] = static_cast<long>(o["meshes"].size() - 1);
                    o["nodes"][static_cast<size_t>(node)]["mesh"] = out_mesh[node];
                }
            }
            json &m = o["meshes"][static_cast<size_t>(out_mesh[node])];
            json &prim = m["primitives"][static_cast<size_t>(pi)];
            uint32_t before = static_cast<uint32_t>(array_size(prim, "targets"));
            first_new.emplace(out_mesh[node], before);
            add_stream_targets(c, prim, out_mesh[node], st[i], t, what, normals);
            if (nodes_done.insert(node).second)
                channels.push_back({node, before});
        }
        for (auto &ch : channels) {
            pending.push_back({i, ch.first, static_cast<uint32_t>(ch.second), input});
            pad_targets(nb, o["meshes"][static_cast<size_t>(out_mesh[ch.first])]);
        }
    }
    write_positions(c, o, first_new);
    /* the weights, once every stream has added its targets (the width is the final count) */
    std::vector<json> samplers(st.size(), json::array()), chans(st.size(), json::array());
    for (const pending_channel &pc : pending) {
        size_t i = pc.stream;
        long node = pc.node;
        json &m = o["meshes"][static_cast<size_t>(out_mesh[node])];
        uint32_t W = static_cast<uint32_t>(array_size(m["primitives"][0], "targets"));
        json &nd = o["nodes"][static_cast<size_t>(node)];
        std::vector<double> defaults;
        const json *dw = member(nd, "weights") ? member(nd, "weights") : member(m, "weights");
        if (dw && dw->is_array())
            for (const json &w : *dw)
                defaults.push_back(w.is_number() ? w.get<double>() : 0.0);
        /* the source's targets at their defaults (the defaults are not
         * extended yet), an earlier stream's at 0 in this clip */
        defaults.resize(std::min<size_t>(defaults.size(), first_new[out_mesh[node]]));
        defaults.resize(pc.base, 0.0);
        size_t out = weights_output(nb, st[i].F, W, pc.base, defaults);
        samplers[i].push_back({{"input", pc.input}, {"output", out}, {"interpolation", "LINEAR"}});
        chans[i].push_back({{"target", {{"node", node}, {"path", "weights"}}}});
    }
    /* the defaults grow with zeros for the new targets (names too, when given) */
    for (size_t n = 0; n < out_mesh.size(); n++) {
        if (out_mesh[n] < 0)
            continue;
        json &m = o["meshes"][static_cast<size_t>(out_mesh[n])];
        json &nd = o["nodes"][n];
        size_t W = array_size(m["primitives"][0], "targets");
        for (json *w : {member(nd, "weights") ? &nd["weights"] : nullptr, &m["weights"]}) {
            if (!w)
                continue;
            if (!w->is_array())
                *w = json::array();
            while (w->size() < W)
                w->push_back(0.0);
        }
        if (m.contains("extras") && m["extras"].is_object() && m["extras"].contains("targetNames") &&
            m["extras"]["targetNames"].is_array())
            while (m["extras"]["targetNames"].size() < W)
                m["extras"]["targetNames"].push_back("dmc " + std::to_string(m["extras"]["targetNames"].size()));
    }
    for (size_t i = 0; i < st.size(); i++) {
        long anim = index_of(*st[i].e, "animation", array_size(s.j, "animations"), std::string(in_path) + ": stream");
        if (anim < 0) {
            if (!o.contains("animations"))
                o["animations"] = json::array();
            o["animations"].push_back({{"name", (*st[i].e).value("name", std::string("dmc"))},
                                       {"channels", json::array()}, {"samplers", json::array()}});
            anim = static_cast<long>(o["animations"].size() - 1);
        }
        json &a = o["animations"][static_cast<size_t>(anim)];
        for (size_t k = 0; k < chans[i].size(); k++) {
            chans[i][k]["sampler"] = a["samplers"].size();
            a["samplers"].push_back(samplers[i][k]);
            a["channels"].push_back(chans[i][k]);
        }
    }
    json buffers = json::array({{{"byteLength", bin.size()}}});
    if (!plain && nb.fallback) {
        buffers.push_back({{"byteLength", nb.fallback},
                           {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}});
        add_required(o, "EXT_meshopt_compression");
        add_required(o, "KHR_mesh_quantization"); /* the normal targets' bytes */
    }
    o["buffers"] = buffers;
    std::vector<uint8_t> out = serialise(o, bin, true);
    dmc_error werr = {};
    if (dmc_write_bytes(out_path, out.data(), out.size(), &werr) != DMC_OK)
        fail(werr.status, "%s", werr.message);
}

} // namespace

extern "C" dmc_status dmc_gltf_unstream_scene(const char *in_path, const char *out_path, int plain, dmc_error *err)
{
    if (!in_path || !out_path)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_gltf_unstream_scene: NULL path");
    try {
        unstream(in_path, out_path, plain != 0);
    } catch (const failure &f) {
        return dmc_fail(err, f.status, "%s", f.message.c_str());
    } catch (const std::bad_alloc &) {
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "%s: out of memory writing the morph targets", out_path);
    } catch (const std::exception &e) {
        return dmc_fail(err, DMC_ERROR_FORMAT, "%s: %s", in_path, e.what());
    }
    return DMC_OK;
}
