#!/bin/sh
# glTF figures for docs/BENCHMARKS.md: per shared glTF (each Fox clip),
# glTF and welded vertices, frames, bake time, .dmc size and bpfv at STED
# about 0.02 (dmcenc --sted 0.02, from the default start and from -b 16 -k 3
# --qb 10), the vertex map's share, and the size of the GLB dmcdec writes
# against the other layouts it could write. Needs ../shared/data/gltf.
set -eu
OUT=${OUT:-build/release}
SHARED=${DMC_SHARED_DATA:-../shared/data}
G=$SHARED/gltf
if [ ! -r "$G/Fox.glb" ]; then
    echo "bench_gltf: $G not found" >&2
    exit 1
fi
TMP=$(mktemp -d /tmp/dmc-bench-gltf-XXXXXX)
trap 'rm -rf "$TMP"' EXIT
echo "| input | clip | glTF vertices | welded | frames | bake ms | start | .dmc bytes | bpfv | STED | vertex map B | GLB vertices | GLB bytes | raw frames | flipbook est. | PCA targets est. |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for spec in Fox.glb:Survey Fox.glb:Walk Fox.glb:Run CesiumMan.glb:0 MorphStressTest.gltf:0 AnimatedMorphCube.gltf:0 SimpleSkin.gltf:0; do
    file=${spec%%:*} clip=${spec#*:}
    # bake time: best of 3 (--convert bakes and writes a PC2)
    bake=
    for i in 1 2 3; do
        ms=$("$OUT/bin/dmcenc" "$G/$file" --clip "$clip" --convert -o "$TMP/b.pc2" | sed -n 's/.*baked in \([0-9]*\) ms.*/\1/p')
        if [ -z "$bake" ] || [ "$ms" -lt "$bake" ]; then bake=$ms; fi
    done
    for start in default "-b 16 -k 3 --qb 10"; do
        opts=""
        [ "$start" = default ] || opts=$start
        # shellcheck disable=SC2086
        "$OUT/bin/dmcenc" "$G/$file" --clip "$clip" -o "$TMP/x.dmc" --sted 0.02 -v --json --no-progress $opts \
            > "$TMP/enc.txt" 2>&1
        "$OUT/bin/dmcdec" "$TMP/x.dmc" -o "$TMP/x.glb" -q --plain
        glb=$(wc -c < "$TMP/x.glb" | tr -d ' ')
        python3 - "$TMP/enc.txt" "$file" "$clip" "$start" "$glb" "$TMP/x.glb" "$bake" <<'PY'
import json, struct, sys
enc, name, clip, start, glb, path, bake = sys.argv[1:8]
line = [l for l in open(enc) if l.startswith("{")][-1]
d = json.loads(line)
b = open(path, "rb").read()
jl, = struct.unpack_from("<I", b, 12)
doc = json.loads(b[20:20 + jl])
G = doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]]["count"]
T = doc["accessors"][doc["meshes"][0]["primitives"][0]["indices"]]["count"] // 3
uv = 8 * G if "TEXCOORD_0" in doc["meshes"][0]["primitives"][0]["attributes"] else 0
F, B = int(d["frames"]), d["basis"]
idx = 6 * T if G < 65536 else 12 * T
# flipbook: one mesh per frame, shown by STEP scale keys; PCA: 3B axis targets, weights per frame, mean as translation
flip = F * G * 12 + idx + uv + F * (3 * 4 + 3 * 12) + 2000
pca = 3 * B * G * 12 + G * 12 + idx + uv + F * 4 * (3 * B + 1) + F * 12 + 2000
# the raw frames alone, for scale
raw = F * G * 12
print("| %s | %s | %d | %d | %d | %.0f | %s | %d | %.3f | %.4f | %d | %d | %s | %d | %d | %d |" % (
    name, clip, d["gltf_vertices"], d["vertices"], F, float(bake), start, d["bytes"], d["bpfv"], d["sted"],
    d["vertex_map_bytes"], G, glb, raw, flip, pca))
PY
    done
done
