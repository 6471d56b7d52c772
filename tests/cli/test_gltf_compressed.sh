# glTF input as people have it: gltfpack's outputs of the shared Fox and
# CesiumMan (default: KHR_mesh_quantization; -c, -cc: EXT_meshopt_compression
# with filters; -cf: an external fallback buffer; -ce khr:
# KHR_meshopt_compression) and Draco files (KHR_draco_mesh_compression, made
# here with Debian's libdraco encoder, and with gltf-pipeline when
# $GLTF_PIPELINE or PATH has it), baked and compared with the bake of the
# original (or of gltfpack -noq, which changes the animation the same way
# without quantising) within the quantisation error computed from the files.
. tests/cli/lib.sh
E=$BIN/dmcenc
G=$SHARED/gltf
MODELS="Fox CesiumMan"
PER_GLTFPACK=8 PER_DRACO=3
GLTFPACK=
for p in build/node/node_modules/gltfpack/cli.js build/bench/node/node_modules/gltfpack/cli.js; do
    if [ -r "$p" ] && command -v node > /dev/null; then GLTFPACK=$p; break; fi
done
GLTF_PIPELINE=${GLTF_PIPELINE:-$(command -v gltf-pipeline || true)}
PER_PIPELINE=0
[ -n "$GLTF_PIPELINE" ] && PER_PIPELINE=1
plan $((2 * (PER_GLTFPACK + PER_DRACO + PER_PIPELINE) + 1))
[ -n "$GLTF_PIPELINE" ] || echo "# no gltf-pipeline (GLTF_PIPELINE or PATH): its Draco files are not checked, the libdraco ones are"

if [ ! -r "$G/Fox.glb" ] || [ ! -r "$G/CesiumMan.glb" ]; then
    for c in $(seq 1 $((2 * (PER_GLTFPACK + PER_DRACO + PER_PIPELINE) + 1))); do skip_case "case $c" "no ../shared/data/gltf"; done
    exit 0
fi

# err REF.pc2 OTHER.pc2: the largest coordinate difference between the
# frames of OTHER and REF, relative to the diagonal of REF's first frame,
# each vertex of OTHER against the vertex of REF near it in the first frame
# that stays closest over every frame (gltfpack and Draco reorder, merge
# and split vertices; seam copies move alike)
cat > "$TMP/err.py" <<'PY'
import os, struct, sys
if not (os.path.exists(sys.argv[1]) and os.path.exists(sys.argv[2])): print("(not baked)"); sys.exit(0)
def rd(p):
    b = open(p, "rb").read(); V, = struct.unpack_from("<i", b, 16); F, = struct.unpack_from("<i", b, 28)
    d = struct.unpack_from("<%df" % (V * F * 3), b, 32)
    return V, F, [d[f * V * 3:(f + 1) * V * 3] for f in range(F)]
Vs, Fs, src = rd(sys.argv[1]); Vp, Fp, pk = rd(sys.argv[2])
if Fs != Fp: print("frames differ: %d and %d" % (Fs, Fp)); sys.exit(0)
lo = [min(src[0][k::3]) for k in range(3)]; hi = [max(src[0][k::3]) for k in range(3)]
diag = sum((h - l) ** 2 for l, h in zip(lo, hi)) ** 0.5
cell = diag * 1e-2
grid = {}
for i in range(Vs):
    grid.setdefault(tuple(int(c // cell) for c in src[0][3 * i:3 * i + 3]), []).append(i)
worst = 0.0
for i in range(Vp):
    c = [int(x // cell) for x in pk[0][3 * i:3 * i + 3]]
    cand = [j for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)
            for j in grid.get((c[0] + dx, c[1] + dy, c[2] + dz), [])]
    if not cand: print("vertex %d has no counterpart" % i); sys.exit(0)
    worst = max(worst, min(max(max(abs(pk[f][3 * i + k] - src[f][3 * j + k]) for k in range(3)) for f in range(Fs))
                           for j in cand))
print("%.3g" % (worst / diag))
PY
err() { python3 "$TMP/err.py" "$1" "$2"; }
# position_bound FILE.glb: half a quantisation step of gltfpack's integer
# positions along a world axis, sqrt(3)/2 grid units (a skin turns the
# grid), relative to the grid's diagonal (the first POSITION accessor's min
# and max: the grid units the node or inverse bind matrices scale)
position_bound() {
    python3 - "$1" <<'PY'
import json, struct, sys
b = open(sys.argv[1], "rb").read(); n, = struct.unpack_from("<I", b, 12); j = json.loads(b[20:20 + n])
a = j["accessors"][j["meshes"][0]["primitives"][0]["attributes"]["POSITION"]]
print("%.4g" % (3 ** 0.5 / 2 / sum((h - l) ** 2 for l, h in zip(a["min"], a["max"])) ** 0.5))
PY
}
# le X Y: X <= Y (decimal numbers)
le() { awk -v x="$1" -v y="$2" 'BEGIN { exit !(x ~ /^[0-9.e+-]+$/ && y ~ /^[0-9.e+-]+$/ && x + 0 <= y + 0) }'; }
sum() { awk -v x="$1" -v y="$2" 'BEGIN { printf "%.4g", x + y }'; }
half() { awk -v x="$1" 'BEGIN { printf "%.4g", x / 2 }'; }
# within NAME ERR BOUND [LOW]: ERR <= BOUND (and >= LOW: the error is the
# quantisation's, not a far smaller one that would leave the bound unchecked)
within() {
    if le "$2" "$3" && { [ -z "${4:-}" ] || le "$4" "$2"; }; then ok "$1 (max error $2 of the diagonal, bound $3)"
    else not_ok "$1" "max error $2 of the diagonal, bound $3${4:+, at least $4}"; fi
}

# the Draco encoder: Debian's libdraco, one primitive at a time (to_draco.py)
cat > "$TMP/draco_enc.cpp" <<'CPP'
// draco_enc IN OUT BITS: Draco-encodes one primitive read from IN (counts,
// attributes, indices; raw little-endian) to OUT, positions at BITS bits,
// other attributes exact; prints each attribute's Draco id and the counts
// the decoder gives back (Edgebreaker splits non-manifold vertices).
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>
static uint32_t u32(FILE *f) { uint32_t v = 0; if (fread(&v, 4, 1, f) != 1) exit(2); return v; }
int main(int argc, char **argv)
{
    if (argc != 4) return 2;
    FILE *f = fopen(argv[1], "rb");
    if (!f) return 2;
    uint32_t points = u32(f), indices = u32(f), attrs = u32(f);
    std::unique_ptr<draco::Mesh> mesh(new draco::Mesh());
    mesh->set_num_points(points);
    for (uint32_t a = 0; a < attrs; a++) {
        uint32_t len = u32(f);
        std::string name(len, ' ');
        if (fread(&name[0], 1, len, f) != len) return 2;
        uint32_t ncomp = u32(f), dtype = u32(f); /* 0 float, 1 uint8, 2 uint16 */
        draco::DataType dt = dtype == 0 ? draco::DT_FLOAT32 : dtype == 1 ? draco::DT_UINT8 : draco::DT_UINT16;
        size_t csize = dtype == 0 ? 4 : dtype == 1 ? 1 : 2;
        draco::GeometryAttribute::Type type = name == "POSITION" ? draco::GeometryAttribute::POSITION
                                              : name.compare(0, 9, "TEXCOORD_") == 0 ? draco::GeometryAttribute::TEX_COORD
                                              : draco::GeometryAttribute::GENERIC;
        draco::GeometryAttribute ga;
        ga.Init(type, nullptr, static_cast<uint8_t>(ncomp), dt, false, static_cast<int64_t>(csize * ncomp), 0);
        int id = mesh->AddAttribute(ga, true, points);
        std::vector<unsigned char> v(csize * ncomp);
        for (uint32_t i = 0; i < points; i++) {
            if (fread(v.data(), 1, v.size(), f) != v.size()) return 2;
            mesh->attribute(id)->SetAttributeValue(draco::AttributeValueIndex(i), v.data());
        }
        printf("%s %u\n", name.c_str(), mesh->attribute(id)->unique_id());
    }
    for (uint32_t t = 0; t < indices / 3; t++) {
        draco::Mesh::Face face;
        for (int k = 0; k < 3; k++) face[k] = draco::PointIndex(u32(f));
        mesh->AddFace(face);
    }
    fclose(f);
    draco::Encoder enc;
    enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, atoi(argv[3]));
    enc.SetSpeedOptions(5, 5);
    draco::EncoderBuffer out;
    draco::Status st = enc.EncodeMeshToBuffer(*mesh, &out);
    if (!st.ok()) { fprintf(stderr, "draco: %s\n", st.error_msg()); return 1; }
    draco::DecoderBuffer in;
    in.Init(out.data(), out.size());
    draco::Decoder dec;
    auto back = dec.DecodeMeshFromBuffer(&in);
    if (!back.ok()) return 1;
    printf("points %u\nfaces %u\n", back.value()->num_points(), back.value()->num_faces());
    FILE *o = fopen(argv[2], "wb");
    if (!o || fwrite(out.data(), 1, out.size(), o) != out.size() || fclose(o)) return 1;
    return 0;
}
CPP
# to_draco.py IN.glb OUT.glb BITS: every primitive Draco-compressed as
# gltf-pipeline does (accessors keep count, type, min and max, no buffer
# view); prints the bound of the position error relative to the mesh's
# diagonal: sqrt(3)/2 of a step (the largest extent / (2^BITS - 1))
cat > "$TMP/to_draco.py" <<'PY'
import json, struct, subprocess, sys, os
src, dst, helper, bits = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
b = open(src, "rb").read()
jl, = struct.unpack_from("<I", b, 12); j = json.loads(b[20:20 + jl])
bl, = struct.unpack_from("<I", b, 20 + jl); bin_ = bytearray(b[28 + jl:28 + jl + bl])
SIZE = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
NC = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}
def raw(ai):
    a = j["accessors"][ai]; bv = j["bufferViews"][a["bufferView"]]
    es = SIZE[a["componentType"]] * NC[a["type"]]; st = bv.get("byteStride", es)
    o = bv.get("byteOffset", 0) + a.get("byteOffset", 0)
    return b"".join(bytes(bin_[o + i * st:o + i * st + es]) for i in range(a["count"]))
bound = 0
for me in j["meshes"]:
    for pr in me["primitives"]:
        names = [n for n in pr["attributes"] if n in ("POSITION", "TEXCOORD_0", "JOINTS_0", "WEIGHTS_0")]
        pos = j["accessors"][pr["attributes"]["POSITION"]]; n = pos["count"]
        if "indices" in pr:
            ia = j["accessors"][pr["indices"]]
            idx = struct.unpack("<%d%s" % (ia["count"], {5121: "B", 5123: "H", 5125: "I"}[ia["componentType"]]), raw(pr["indices"]))
        else:
            idx = range(n)
        out = struct.pack("<3I", n, len(idx), len(names))
        for nm in names:
            a = j["accessors"][pr["attributes"][nm]]
            out += struct.pack("<I", len(nm)) + nm.encode() + struct.pack("<2I", NC[a["type"]], {5126: 0, 5121: 1, 5123: 2}[a["componentType"]])
            out += raw(pr["attributes"][nm])
        out += struct.pack("<%dI" % len(idx), *idx)
        open(dst + ".raw", "wb").write(out)
        ids = subprocess.run([helper, dst + ".raw", dst + ".drc", str(bits)], check=True, capture_output=True, text=True).stdout.split()
        points, faces, ids = int(ids[-3]), int(ids[-1]), ids[:-4]
        drc = open(dst + ".drc", "rb").read()
        os.remove(dst + ".raw"); os.remove(dst + ".drc")
        while len(bin_) % 4: bin_.append(0)
        j["bufferViews"].append({"buffer": 0, "byteOffset": len(bin_), "byteLength": len(drc)})
        bin_ += drc
        attrs = {}
        for k in range(0, len(ids), 2):
            a = dict(j["accessors"][pr["attributes"][ids[k]]])
            for key in ("bufferView", "byteOffset", "sparse"): a.pop(key, None)
            a["count"] = points
            j["accessors"].append(a); pr["attributes"][ids[k]] = len(j["accessors"]) - 1; attrs[ids[k]] = int(ids[k + 1])
        j["accessors"].append({"componentType": 5125, "count": 3 * faces, "type": "SCALAR"}); pr["indices"] = len(j["accessors"]) - 1
        pr["extensions"] = {"KHR_draco_mesh_compression": {"bufferView": len(j["bufferViews"]) - 1, "attributes": attrs}}
        ext = [h - l for l, h in zip(pos["min"], pos["max"])]
        bound = max(bound, 3 ** 0.5 / 2 * max(ext) / (2 ** bits - 1) / sum(e * e for e in ext) ** 0.5)
for k in ("extensionsUsed", "extensionsRequired"):
    j[k] = sorted(set(j.get(k, []) + ["KHR_draco_mesh_compression"]))
while len(bin_) % 4: bin_.append(0)
j["buffers"][0]["byteLength"] = len(bin_)
js = json.dumps(j).encode()
while len(js) % 4: js += b" "
glb = struct.pack("<4sII", b"glTF", 2, 28 + len(js) + len(bin_)) + struct.pack("<I4s", len(js), b"JSON") + js
open(dst, "wb").write(glb + struct.pack("<I4s", len(bin_), b"BIN\0") + bin_)
print("%.4g" % bound)
PY
DRACO_ENC=$TMP/draco_enc
${CXX:-g++} -std=c++14 -O1 -o "$DRACO_ENC" "$TMP/draco_enc.cpp" -ldraco 2> "$TMP/cxx.log" || DRACO_ENC=

for m in $MODELS; do
    $E "$G/$m.glb" --convert -o "$TMP/$m.src.pc2" -q
    # ---- gltfpack
    if [ -z "$GLTFPACK" ]; then
        for c in $(seq 1 $PER_GLTFPACK); do skip_case "$m: gltfpack case $c" "no gltfpack in build/ (make web-npm)"; done
    else
        for v in "q:" "noq:-noq" "vpf:-vpf" "c:-c" "cc:-cc" "ccvpf:-cc -vpf" "cf:-cf" "khr:-c -ce khr"; do
            # shellcheck disable=SC2086
            node "$GLTFPACK" -i "$G/$m.glb" -o "$TMP/$m.${v%%:*}.glb" ${v#*:} > /dev/null 2>&1
        done
        expect "$m: gltfpack -c (meshopt, quantised) lists its clip" 0 '^  0 "[A-Za-z]*": 0\.0000 s to ' $E "$TMP/$m.c.glb" --list-clips
        for v in q noq vpf c cc ccvpf; do $E "$TMP/$m.$v.glb" --convert -o "$TMP/$m.$v.pc2" -q; done
        # default: positions on a 14-bit grid, rotations as normalised
        # shorts; the error against -noq is at most the grid's half step
        # plus the rotations' error (that of -vpf, float positions)
        pb=$(position_bound "$TMP/$m.q.glb")
        e_rot=$(err "$TMP/$m.noq.pc2" "$TMP/$m.vpf.pc2")
        within "$m: gltfpack default (KHR_mesh_quantization) against -noq" "$(err "$TMP/$m.noq.pc2" "$TMP/$m.q.pc2")" \
            "$(sum "$pb" "$e_rot")" "$(half "$pb")"
        # against the original: gltfpack's own resampling (-noq's error) on top
        e_noq=$(err "$TMP/$m.src.pc2" "$TMP/$m.noq.pc2")
        within "$m: gltfpack default against the original (-noq: $e_noq)" "$(err "$TMP/$m.src.pc2" "$TMP/$m.q.pc2")" \
            "$(sum "$(sum "$pb" "$e_rot")" "$e_noq")"
        if cmp -s "$TMP/$m.q.pc2" "$TMP/$m.c.pc2"; then ok "$m: gltfpack -c (EXT_meshopt_compression) bakes what the default does, bit for bit"
        else not_ok "$m: gltfpack -c bakes what the default does" "$(err "$TMP/$m.q.pc2" "$TMP/$m.c.pc2")"; fi
        # -cc: 12-bit quaternion filter and exponential filter on top
        within "$m: gltfpack -cc (filters) against -noq" "$(err "$TMP/$m.noq.pc2" "$TMP/$m.cc.pc2")" \
            "$(sum "$pb" "$(err "$TMP/$m.noq.pc2" "$TMP/$m.ccvpf.pc2")")" "$(half "$pb")"
        # -cf names an external fallback buffer, never read: removed here
        rm -f "$TMP/$m.cf.fallback.bin"
        $E "$TMP/$m.cf.glb" --convert -o "$TMP/$m.cf.pc2" -q 2> "$TMP/out"
        if cmp -s "$TMP/$m.c.pc2" "$TMP/$m.cf.pc2"; then ok "$m: gltfpack -cf reads without its fallback file"
        else not_ok "$m: gltfpack -cf reads without its fallback file" "$(head -c 300 "$TMP/out")"; fi
        # KHR_meshopt_compression: gltfpack 1.3 writes the vertex codec's
        # version 1, newer than Debian 12's libmeshoptimizer 0.18
        expect "$m: gltfpack -ce khr is refused, naming the codec version" 1 \
            "KHR_meshopt_compression\): encoded with version 1 of meshopt's vertex codec" $E "$TMP/$m.khr.glb" -o "$TMP/x.dmc"
        expect "$m: ... and its clips are listed" 0 '^  0 "[A-Za-z]*": 0\.0000 s to ' $E "$TMP/$m.khr.glb" --list-clips
    fi
    # ---- Draco, libdraco's encoder: positions at 11 bits (gltf-pipeline's
    # default) and 14, the rest exact
    if [ -z "$DRACO_ENC" ]; then
        for c in $(seq 1 $PER_DRACO); do not_ok "$m: Draco case $c" "cannot build the Draco encoder: $(head -c 300 "$TMP/cxx.log")"; done
    else
        for bits in 11 14; do
            db=$(python3 "$TMP/to_draco.py" "$G/$m.glb" "$TMP/$m.d$bits.glb" "$DRACO_ENC" "$bits")
            $E "$TMP/$m.d$bits.glb" --convert -o "$TMP/$m.d$bits.pc2" -q 2> "$TMP/out" || cat "$TMP/out"
            within "$m: Draco, positions at $bits bits, against the original" "$(err "$TMP/$m.src.pc2" "$TMP/$m.d$bits.pc2")" \
                "$db" "$(half "$db")"
        done
        expect "$m: a Draco file lists its clip" 0 '^  0 "[A-Za-z]*": 0\.0000 s to ' $E "$TMP/$m.d11.glb" --list-clips
    fi
    if [ -n "$GLTF_PIPELINE" ]; then
        "$GLTF_PIPELINE" -i "$G/$m.glb" -o "$TMP/$m.gp.glb" -d > /dev/null 2>&1
        $E "$TMP/$m.gp.glb" --convert -o "$TMP/$m.gp.pc2" -q 2> "$TMP/out" || cat "$TMP/out"
        db=$(python3 "$TMP/to_draco.py" "$G/$m.glb" "$TMP/$m.bound.glb" "$DRACO_ENC" 11)
        within "$m: gltf-pipeline -d (Draco, 11 bits) against the original" "$(err "$TMP/$m.src.pc2" "$TMP/$m.gp.pc2")" \
            "$db" "$(half "$db")"
    fi
done

# quantised morph targets: AnimatedMorphCube's two targets as SHORT deltas
# on the positions' grid, weights in [0, 1]: at most (1 + 2) half steps
if [ -z "$GLTFPACK" ]; then
    skip_case "AnimatedMorphCube: gltfpack default" "no gltfpack in build/ (make web-npm)"
else
    for v in "q:" "noq:-noq"; do
        # shellcheck disable=SC2086
        node "$GLTFPACK" -i "$G/AnimatedMorphCube.gltf" -o "$TMP/cube.${v%%:*}.glb" ${v#*:} > /dev/null 2>&1
        $E "$TMP/cube.${v%%:*}.glb" --convert -o "$TMP/cube.${v%%:*}.pc2" -q
    done
    pb=$(position_bound "$TMP/cube.q.glb")
    within "AnimatedMorphCube: gltfpack default (quantised morph targets) against -noq" \
        "$(err "$TMP/cube.noq.pc2" "$TMP/cube.q.pc2")" "$(awk -v x="$pb" 'BEGIN { printf "%.4g", 3 * x }')" "$(half "$pb")"
fi
