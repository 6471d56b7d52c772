# glTF output that keeps the scene (dmcenc model.glb -o model.dmc.glb,
# docs/GLTF_EXTENSION.md) on the shared models: glTF-Validator finds nothing
# the source did not have, the scene (nodes, names, materials, textures,
# images byte for byte, skins) is the source's, the DMC_vertex_animation
# extension has its documented fields, its streams are byte for byte the
# plain .dmc encode of the same clip (dmcenc --clip C --gltf-order) and decode
# to the glTF vertices of the bake, the channels only the streams needed are
# gone, and a stream that does not pay for itself is left out. Sizes are
# printed and asserted. Then dmcdec's default GLB: the smaller fallback
# (quantised, meshopt-compressed morph targets with normals), valid, read
# back by dmcenc within half a grid step, and its size against --plain.
. tests/cli/lib.sh
E=$BIN/dmcenc
D=$BIN/dmcdec
G=$SHARED/gltf
NODE_MODULES=${GLTF_NODE:-build/node-gltf}/node_modules
# model, output, clip option, the clips, streamed (1) or kept (0) each
CASES="Fox.glb:fox.dmc.glb:all:Survey,Walk,Run:1,0,0
CesiumMan.glb:cesium.dmc.glb:0:0:1
MorphStressTest.gltf:morph.dmc.glb:all:Individuals,Pulse,TheWave:1,1,1
MorphStressTest.gltf:morph.dmc.gltf:all:Individuals,Pulse,TheWave:1,1,1
MorphStressTest.gltf:wave.dmc.glb:TheWave:TheWave:0
AnimatedMorphCube.gltf:cube.dmc.glb:0:Square:1
SimpleSkin.gltf:simple.dmc.gltf:0:0:0"
PER_CASE=7
# dmcdec's default (compressed) GLB: model, dmcenc options, the largest size against the --plain
# GLB (measured 0.462, 0.524, 0.431, 0.153; the 8-vertex cube's two accessors'
# JSON per frame outweigh its data: 1.079)
COMPRESS="Fox.glb:--clip Survey:0.47
Fox.glb:--clip Walk --gltf-order:0.53
CesiumMan.glb::0.44
MorphStressTest.gltf:--clip Individuals:0.16
AnimatedMorphCube.gltf::1.10"
PER_COMPRESS=3
# dmcdec SCENE.dmc.glb -o out.glb: model, dmcenc --clip, the streams' clips
UNSTREAM="Fox.glb:all:Survey
CesiumMan.glb:0:0
MorphStressTest.gltf:all:Individuals,Pulse,TheWave
AnimatedMorphCube.gltf:0:Square"
PER_UNSTREAM=3
TOTAL=$((7 * PER_CASE + 5 + 5 * PER_COMPRESS + 2 + 4 * PER_UNSTREAM + 4))
plan $TOTAL

if [ ! -r "$G/Fox.glb" ] || [ ! -r "$G/MorphStressTest.gltf" ]; then
    for c in $(seq 1 $TOTAL); do skip_case "case $c" "no ../shared/data/gltf"; done
    exit 0
fi
HAVE_VALIDATOR=
if [ -d "$NODE_MODULES/gltf-validator" ] && command -v node > /dev/null; then HAVE_VALIDATOR=1
else echo "# no $NODE_MODULES/gltf-validator (make gltf-node): the validator cases are skipped"; fi

# validate FILE: "errors warnings" and then the (code, pointer) of each error and warning, sorted
cat > "$TMP/validate.mjs" <<'JS'
import { readFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';
const [modules, file] = process.argv.slice(2);
const v = (await import(pathToFileURL(resolve(modules, 'gltf-validator', 'index.js')).href)).default;
const r = await v.validateBytes(new Uint8Array(readFileSync(file)), { uri: file, maxIssues: 0,
  externalResourceFunction: (u) => Promise.resolve(new Uint8Array(readFileSync(join(dirname(file), decodeURIComponent(u))))) });
console.log(`${r.issues.numErrors} ${r.issues.numWarnings}`);
for (const m of r.issues.messages.filter((m) => m.severity <= 1).map((m) => `${m.code} ${m.pointer || ''}`).sort())
  console.log(m);
JS
validate() { node "$TMP/validate.mjs" "$NODE_MODULES" "$1"; }

# scene.py: the source and the output compared, and the streams extracted
cat > "$TMP/scene.py" <<'PY'
import base64, hashlib, json, os, struct, sys

def load(p):
    b = open(p, "rb").read()
    bufs = []
    if b[:4] == b"glTF":
        n, = struct.unpack_from("<I", b, 12)
        j = json.loads(b[20:20 + n])
        m = 20 + n
        bin_ = b[m + 8:m + 8 + struct.unpack_from("<I", b, m)[0]] if m + 8 <= len(b) else b""
    else:
        j, bin_ = json.loads(b), b""
    for k, bu in enumerate(j.get("buffers", [])):
        u = bu.get("uri")
        if u is None: bufs.append(bin_)
        elif u.startswith("data:"): bufs.append(base64.b64decode(u[u.index(",") + 1:]))
        else: bufs.append(open(os.path.join(os.path.dirname(p), u), "rb").read())
    return j, bufs

def view(j, bufs, i):
    bv = j["bufferViews"][i]
    o = bv.get("byteOffset", 0)
    return bufs[bv["buffer"]][o:o + bv["byteLength"]]

def image_hashes(j, bufs):
    out = []
    for im in j.get("images", []):
        if "bufferView" in im: d = view(j, bufs, im["bufferView"])
        else: d = base64.b64decode(im["uri"][im["uri"].index(",") + 1:])
        out.append(hashlib.sha256(d).hexdigest()[:16])
    return out

def names(j, k): return [x.get("name") for x in j.get(k, [])]

cmd, src, out = sys.argv[1:4]
s, sb = load(src)
o, ob = load(out)
if cmd == "scene":
    # the scene's objects: the same count and names, the images' bytes, materials unchanged
    bad = []
    for k in ("nodes", "meshes", "materials", "textures", "images", "samplers", "skins", "cameras", "scenes"):
        if names(s, k) != names(o, k): bad.append("%s: %d %s, output %d" % (k, len(s.get(k, [])), names(s, k)[:3], len(o.get(k, []))))
    if s.get("materials") != o.get("materials"): bad.append("materials differ")
    if image_hashes(s, sb) != image_hashes(o, ob): bad.append("image bytes differ")
    for a, b in zip(s.get("nodes", []), o.get("nodes", [])):
        a = {k: v for k, v in a.items() if k != "weights"}; b = {k: v for k, v in b.items() if k != "weights"}
        if a != b: bad.append("node %s differs" % a.get("name"))
    for a, b in zip(s.get("meshes", []), o.get("meshes", [])):
        for pa, pb in zip(a["primitives"], b["primitives"]):
            if set(pa["attributes"]) != set(pb["attributes"]) or pa.get("material") != pb.get("material"):
                bad.append("mesh %s: attributes or material differ" % a.get("name"))
    print("; ".join(bad) if bad else "same scene: %d nodes, %d materials, %d textures, %d images" % (
        len(o.get("nodes", [])), len(o.get("materials", [])), len(o.get("textures", [])), len(o.get("images", []))))
elif cmd == "extension":
    # the documented fields, in extensionsUsed and not extensionsRequired; the streams to files
    clips, prefix = sys.argv[4].split(","), sys.argv[5]
    e = o.get("extensions", {}).get("DMC_vertex_animation")
    used = "DMC_vertex_animation" in o.get("extensionsUsed", [])
    req = "DMC_vertex_animation" in o.get("extensionsRequired", [])
    if e is None:
        print("no extension, used %s" % used); sys.exit(0)
    bad = [] if used and not req else ["extensionsUsed %s, extensionsRequired %s" % (used, req)]
    for st in e["streams"]:
        for f, t in (("name", str), ("bufferView", int), ("startTime", float), ("endTime", float), ("fps", float),
                     ("frameCount", int), ("vertexCount", int), ("targets", list)):
            if not isinstance(st.get(f), t): bad.append("stream field %s: %r" % (f, st.get(f)))
        first = 0
        for t in st["targets"]:
            if t.get("firstVertex") != first: bad.append("target %r starts elsewhere" % t)
            first += t.get("vertexCount", 0)
            node = o["nodes"][t["node"]]
            if node.get("mesh") != t["mesh"] or t["primitive"] >= len(o["meshes"][t["mesh"]]["primitives"]):
                bad.append("target %r is not a primitive of its node" % t)
            pos = o["accessors"][o["meshes"][t["mesh"]]["primitives"][t["primitive"]]["attributes"]["POSITION"]]
            if pos["count"] != t["vertexCount"]: bad.append("target %r: POSITION has %d" % (t, pos["count"]))
        if first != st["vertexCount"]: bad.append("targets cover %d of %d vertices" % (first, st["vertexCount"]))
        if "animation" in st and o["animations"][st["animation"]].get("name") != st["name"]:
            bad.append("stream %s names animation %d" % (st["name"], st["animation"]))
        open("%s.%s.dmc" % (prefix, st["name"] or "0"), "wb").write(view(o, ob, st["bufferView"]))
    got = [st["name"] or "0" for st in e["streams"]]
    print("; ".join(bad) if bad else "extension: streams %s, %d frames, %d vertices" % (
        ",".join(got), sum(st["frameCount"] for st in e["streams"]), e["streams"][0]["vertexCount"]))
elif cmd == "animations":
    # what is left: animations (name: channels), morph targets, skins
    print("animations %s; targets %s; skins %d" % (
        ",".join("%s:%d" % (a.get("name", ""), len(a["channels"])) for a in o.get("animations", [])) or "none",
        sum(len(p.get("targets", [])) for m in o.get("meshes", []) for p in m["primitives"]), len(o.get("skins", []))))
PY
scene() { python3 "$TMP/scene.py" "$@"; }

# err A.pc2 B.pc2: the largest coordinate difference over the frames,
# relative to the diagonal of A's first frame, the same vertex order
cat > "$TMP/err.py" <<'PY'
import struct, sys
def rd(p):
    b = open(p, "rb").read(); V, = struct.unpack_from("<i", b, 16); F, = struct.unpack_from("<i", b, 28)
    return V, F, struct.unpack_from("<%df" % (V * F * 3), b, 32)
V, F, a = rd(sys.argv[1]); W, H, b = rd(sys.argv[2])
if (V, F) != (W, H): print("shapes differ: %d x %d and %d x %d" % (V, F, W, H)); sys.exit(0)
lo = [min(a[k:V * 3:3]) for k in range(3)]; hi = [max(a[k:V * 3:3]) for k in range(3)]
print("%.3g" % (max(abs(x - y) for x, y in zip(a, b)) / sum((h - l) ** 2 for l, h in zip(lo, hi)) ** 0.5))
PY

while IFS=: read -r model out clip clips streamed; do
    src=$G/$model
    arg=$clip
    # 1. the encode, its report and the warning for each kept clip
    "$E" "$src" --clip "$arg" -o "$TMP/$out" --json > "$TMP/json" 2> "$TMP/err"
    rc=$?
    report=$(python3 -c 'import json, sys
r = json.load(open(sys.argv[1]))
print("%d %d %s %s" % (r["bytes"], r["source_bytes"], ",".join("1" if s["streamed"] else "0" for s in r["streams"]),
      " ".join("%s:%d/%d" % (s["name"] or "0", s["stream_bytes"], s["replaced_bytes"]) for s in r["streams"])))' "$TMP/json" 2>&1)
    set -- $report
    bytes=${1:-0} source=${2:-0} got=${3:-} per=$(echo "$report" | cut -d' ' -f4-)
    kept=$(grep -c 'keeps its glTF animation' "$TMP/err")
    want_kept=$(echo "$streamed" | tr ',' '\n' | grep -c 0)
    echo "# $model -> $out: $bytes bytes (source $source), streamed $got; stream/replaced bytes: $per"
    if [ "$rc" -eq 0 ] && [ "$got" = "$streamed" ] && [ "$kept" -eq "$want_kept" ] && [ -s "$TMP/$out" ] &&
       [ "$(wc -c < "$TMP/$out")" -eq "$bytes" ]; then ok "$out: streams $got (stream vs replaced: $per), $kept warning(s)"
    else not_ok "$out: encode" "rc $rc, streamed $got (want $streamed), $kept kept warnings (want $want_kept)" "$(head -c 400 "$TMP/err")"; fi
    # 2. the sizes: every streamed clip's stream is smaller than what it replaced, every kept
    # one is not; a file with streams is smaller than the source
    size_ok=$(python3 -c 'import json, sys
r = json.load(open(sys.argv[1]))
good = all((s["stream_bytes"] < s["replaced_bytes"]) == s["streamed"] for s in r["streams"])
any_on = any(s["streamed"] for s in r["streams"])
print("yes" if good and (not any_on or r["bytes"] < r["source_bytes"]) else "no")' "$TMP/json" 2>&1)
    if [ "$size_ok" = yes ]; then ok "$out: $bytes bytes against the source's $source, streams only where they pay"
    else not_ok "$out: sizes" "$bytes bytes, source $source: $per"; fi
    # 3. glTF-Validator: nothing the source did not have (0 errors and 0 warnings for a clean source)
    if [ -z "$HAVE_VALIDATOR" ]; then skip_case "$out: validator" "no glTF-Validator"
    else
        validate "$src" > "$TMP/vs" 2>&1; validate "$TMP/$out" > "$TMP/vo" 2>&1
        if cmp -s "$TMP/vs" "$TMP/vo" && [ -n "$(head -n 1 "$TMP/vo")" ]; then
            ok "$out: glTF-Validator: $(head -n 1 "$TMP/vo" | awk '{print $1 " errors, " $2 " warnings"}') (the source: the same)"
        else not_ok "$out: validator" "source: $(head -c 200 "$TMP/vs")" "output: $(head -c 300 "$TMP/vo")"; fi
    fi
    # 4. the scene is the source's
    expect "$out: nodes, names, materials, textures, images (bytes) as the source" 0 '^same scene' scene scene "$src" "$TMP/$out"
    # 5. the extension's documented fields; the streams extracted
    rm -f "$TMP/s".*.dmc
    scene extension "$src" "$TMP/$out" "$clips" "$TMP/s" > "$TMP/ext" 2>&1
    if [ "$streamed" = "0" ]; then
        if grep -q '^no extension, used False' "$TMP/ext"; then ok "$out: no stream pays, so no extension"
        else not_ok "$out: no extension expected" "$(cat "$TMP/ext")"; fi
    elif grep -q '^extension: streams' "$TMP/ext"; then ok "$out: $(cat "$TMP/ext")"
    else not_ok "$out: extension" "$(cat "$TMP/ext")"; fi
    # 6. each stream is the plain encode's bytes, and decodes to the bake's glTF vertices
    same=0 total=0 worst=0 detail=
    for c in $(echo "$clips" | tr ',' ' '); do
        [ -r "$TMP/s.$c.dmc" ] || continue
        total=$((total + 1))
        "$E" "$src" --clip "$c" --gltf-order -o "$TMP/plain.dmc" -q && cmp -s "$TMP/plain.dmc" "$TMP/s.$c.dmc" &&
            "$D" "$TMP/s.$c.dmc" -o "$TMP/a.pc2" -q && "$D" "$TMP/plain.dmc" -o "$TMP/b.pc2" -q && cmp -s "$TMP/a.pc2" "$TMP/b.pc2" &&
            same=$((same + 1))
        "$E" "$src" --clip "$c" --convert -o "$TMP/bake.pc2" -q
        e=$(python3 "$TMP/err.py" "$TMP/bake.pc2" "$TMP/a.pc2")
        detail="$detail $c:$e"
        le=$(awk -v x="$e" 'BEGIN { print (x ~ /^[0-9.e+-]+$/ && x + 0 < 0.02) ? 1 : 0 }')
        [ "$le" = 1 ] || worst=1
    done
    want=$(echo "$streamed" | tr ',' '\n' | grep -c 1)
    if [ "$same" -eq "$want" ] && [ "$total" -eq "$want" ] && [ "$worst" = 0 ]; then
        ok "$out: $same stream(s) byte for byte the plain encode, same decoded positions; largest error against the bake (of the diagonal):${detail:- none}"
    else not_ok "$out: streams" "$same of $total identical (want $want); errors against the bake:$detail"; fi
    # 7. what is left of the animations
    scene animations "$src" "$TMP/$out" > "$TMP/anim" 2>&1
    case $out in
        fox.dmc.glb) want_anim='animations Walk:21,Run:21; targets 0; skins 1' ;;
        cesium.dmc.glb) want_anim='animations none; targets 0; skins 1' ;;
        morph.dmc.glb) want_anim='animations none; targets 0; skins 0' ;;
        morph.dmc.gltf) want_anim='animations none; targets 0; skins 0' ;;
        wave.dmc.glb) want_anim='animations Individuals:1,Pulse:1,TheWave:1; targets 16; skins 0' ;;
        cube.dmc.glb) want_anim='animations none; targets 0; skins 0' ;;
        simple.dmc.gltf) want_anim='animations :1; targets 0; skins 1' ;;
    esac
    if [ "$(cat "$TMP/anim")" = "$want_anim" ]; then ok "$out: $want_anim"
    else not_ok "$out: what is left" "got: $(cat "$TMP/anim")" "want: $want_anim"; fi
done <<EOF
$CASES
EOF

# usage: --clip all needs a scene output; a scene output needs glTF input and uniform frames
expect "--clip all with a .dmc output is refused" 2 'clip all needs an output named' "$E" "$G/Fox.glb" --clip all -o "$TMP/x.dmc"
expect "a .dmc.glb output of a point cache is refused" 2 'needs a .gltf or .glb input' "$E" "$SHARED/seq/pcow.pc2" --mesh "$SHARED/seq/pcow.obj" -o "$TMP/x.dmc.glb"
expect "--fps keys with a .dmc.glb output is refused" 2 'needs uniform frames' "$E" "$G/AnimatedMorphCube.gltf" --fps keys -o "$TMP/x.dmc.glb"
expect "--help documents the scene output" 0 'OUT.dmc.glb' "$E" --help
expect "-q prints nothing on success" 0 '' sh -c "'$E' '$G/AnimatedMorphCube.gltf' -o '$TMP/q.dmc.glb' -q > '$TMP/q' 2>&1 && test ! -s '$TMP/q'"

# dmcdec's default GLB: valid, smaller than --plain, and read back (dmcenc decodes meshopt and
# quantised targets) within half a step of its 2^14-step grid
cat > "$TMP/grid.py" <<'PY'
import struct, sys
def rd(p):
    b = open(p, "rb").read(); V, = struct.unpack_from("<i", b, 16); F, = struct.unpack_from("<i", b, 28)
    return V, F, struct.unpack_from("<%df" % (V * F * 3), b, 32)
V, F, a = rd(sys.argv[1]); W, H, b = rd(sys.argv[2])
if (V, F) != (W, H): print("shapes differ"); sys.exit(0)
ext = max(max(a[k::3]) - min(a[k::3]) for k in range(3))
print("%.4f" % (max(abs(x - y) for x, y in zip(a, b)) / (ext / 16383 / 2)))
PY
while IFS=: read -r model opts ratio; do
    name="$model${opts:+ $opts}"
    "$E" "$G/$model" $opts -o "$TMP/c.dmc" -q
    "$D" "$TMP/c.dmc" -o "$TMP/plain.glb" --plain -q
    if "$D" "$TMP/c.dmc" -o "$TMP/small.glb" -q; then
        plain=$(wc -c < "$TMP/plain.glb") small=$(wc -c < "$TMP/small.glb")
        r=$(awk -v a="$small" -v b="$plain" 'BEGIN { printf "%.3f", a / b }')
        echo "# $name: dmcdec --plain GLB $plain bytes, default $small bytes ($r)"
        if in_range "$r" 0.05 "$ratio"; then ok "$name: the default GLB $small bytes, $r of the --plain GLB's $plain (at most $ratio)"
        else not_ok "$name: the default GLB's size" "$small of $plain bytes: $r, more than $ratio"; fi
    else not_ok "$name: the default GLB" "dmcdec failed"; fi
    if [ -z "$HAVE_VALIDATOR" ]; then skip_case "$name: the default GLB: validator" "no glTF-Validator"
    else
        validate "$TMP/small.glb" > "$TMP/vo" 2>&1
        if [ "$(head -n 1 "$TMP/vo")" = "0 0" ]; then ok "$name: the default GLB: glTF-Validator: 0 errors, 0 warnings"
        else not_ok "$name: the default GLB: validator" "$(head -c 300 "$TMP/vo")"; fi
    fi
    "$D" "$TMP/c.dmc" -o "$TMP/ref.pc2" -q
    "$E" "$TMP/small.glb" --convert -o "$TMP/back.pc2" -q
    q=$(python3 "$TMP/grid.py" "$TMP/ref.pc2" "$TMP/back.pc2")
    # the grid's rounding: half a step, and no less than a quarter (it is quantised)
    if in_range "$q" 0.25 1.01; then ok "$name: the default GLB reads back within $q half-steps of the grid"
    else not_ok "$name: the default GLB read back" "$q half-steps"; fi
done <<EOF
$COMPRESS
EOF
# three.js (GLTFLoader with its MeshoptDecoder, AnimationMixer) plays the
# compressed GLB: at each key time the frame dmcdec decodes, within half a step
cat > "$TMP/three.mjs" <<'JS'
import { readFileSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';
const [modules, file, pc2] = process.argv.slice(2);
const load = (p) => import(pathToFileURL(resolve(modules, p)).href);
const THREE = await load('three/build/three.module.js');
const { GLTFLoader } = await load('three/examples/jsm/loaders/GLTFLoader.js');
const { MeshoptDecoder } = await load('three/examples/jsm/libs/meshopt_decoder.module.js');
const b = readFileSync(file);
const loader = new GLTFLoader();
loader.setMeshoptDecoder(MeshoptDecoder);
const gltf = await loader.parseAsync(b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength), '');
const mesh = gltf.scene.getObjectByProperty('type', 'Mesh');
const clip = gltf.animations[0], mixer = new THREE.AnimationMixer(gltf.scene), action = mixer.clipAction(clip);
action.setLoop(THREE.LoopOnce, 1); action.clampWhenFinished = true; action.play();
gltf.scene.updateMatrixWorld(true);
const r = readFileSync(pc2), V = r.readInt32LE(16), F = r.readInt32LE(28);
const p = new Float32Array(r.buffer.slice(r.byteOffset + 32, r.byteOffset + 32 + V * F * 12));
let ext = 0, worst = 0;
for (let k = 0; k < 3; k++) {
  let lo = Infinity, hi = -Infinity;
  for (let i = k; i < p.length; i += 3) { lo = Math.min(lo, p[i]); hi = Math.max(hi, p[i]); }
  ext = Math.max(ext, hi - lo);
}
const pos = mesh.geometry.attributes.position, morph = mesh.geometry.morphAttributes.position, q = new THREE.Vector3();
for (const f of [0, 1, Math.floor(F / 2), F - 1]) {
  mixer.setTime(clip.tracks[0].times[f]);
  const w = mesh.morphTargetInfluences;
  for (let v = 0; v < V; v++) {
    q.set(pos.getX(v), pos.getY(v), pos.getZ(v));
    for (let i = 0; i < w.length; i++)
      if (w[i]) { q.x += w[i] * morph[i].getX(v); q.y += w[i] * morph[i].getY(v); q.z += w[i] * morph[i].getZ(v); }
    q.applyMatrix4(mesh.matrixWorld);
    for (const [k, c] of [[0, q.x], [1, q.y], [2, q.z]]) worst = Math.max(worst, Math.abs(c - p[(f * V + v) * 3 + k]));
  }
}
console.log(`${(worst / (ext / 16383 / 2)).toFixed(4)} ${mesh.geometry.morphAttributes.normal ? 'normals' : 'no-normals'}`);
JS
# (with --compress, the default's alias for older scripts)
if [ -z "$HAVE_VALIDATOR" ] || [ ! -d "$NODE_MODULES/three" ]; then skip_case "three.js plays the --compress GLB" "no three.js"
else
    "$E" "$G/Fox.glb" --clip Survey -o "$TMP/c.dmc" -q && "$D" "$TMP/c.dmc" -o "$TMP/small.glb" --compress -q &&
        "$D" "$TMP/c.dmc" -o "$TMP/ref.pc2" -q
    t=$(node "$TMP/three.mjs" "$NODE_MODULES" "$TMP/small.glb" "$TMP/ref.pc2" 2>&1)
    set -- $t
    if in_range "${1:-x}" 0 1.01 && [ "${2:-}" = normals ]; then ok "three.js plays the --compress GLB of Fox Survey: key frames within $1 half-steps, with normal targets"
    else not_ok "three.js plays the --compress GLB" "$t"; fi
fi
expect "--compress needs a .glb" 2 'compress needs a .glb output' "$D" "$TMP/c.dmc" -o "$TMP/x.pc2" --compress

# dmcdec SCENE.dmc.glb -o out.glb: the scene back without the extension, each
# stream morph targets of its primitives (in their space at the rest pose, so
# skins still apply) and LINEAR weights in its clip. three.js plays each clip:
# the world positions of the target nodes' vertices (morph targets, then the
# skin) at the key times against the clip's .dmc decoded (dmcenc --clip C
# --gltf-order, the stream's bytes), in half-steps of extent / 16383: the
# local grid is a power of two at most that fine, its per-axis half step
# turned by the node's or skin's rotation is at most sqrt(3) of them. (The
# grid is the node's, the coarsest of its streams' own: MorphStressTest's
# three streams on one node measure 0.998-0.9999.)
cat > "$TMP/play.mjs" <<'JS'
import { readFileSync } from 'node:fs';
import { resolve } from 'node:path';
import { pathToFileURL } from 'node:url';
const [modules, file, clipName, pc2, ...nodeArgs] = process.argv.slice(2);
const load = (p) => import(pathToFileURL(resolve(modules, p)).href);
const THREE = await load('three/build/three.module.js');
const { GLTFLoader } = await load('three/examples/jsm/loaders/GLTFLoader.js');
const { MeshoptDecoder } = await load('three/examples/jsm/libs/meshopt_decoder.module.js');
const b = readFileSync(file);
const loader = new GLTFLoader();
loader.setMeshoptDecoder(MeshoptDecoder);
// no images in Node: the textures are not what is checked
loader.register((parser) => { parser.loadTexture = () => Promise.resolve(null); return { name: 'no_textures' }; });
const gltf = await loader.parseAsync(b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength), '');
const clip = gltf.animations.find((a) => a.name === clipName) ||
  gltf.animations.find((a) => a.tracks.some((t) => t.name.endsWith('morphTargetInfluences')));
const mixer = new THREE.AnimationMixer(gltf.scene), action = mixer.clipAction(clip);
action.setLoop(THREE.LoopOnce, 1); action.clampWhenFinished = true; action.play();
const meshes = [];
for (const n of nodeArgs.map(Number)) {
  const list = [];
  gltf.scene.traverse((o) => { const a = gltf.parser.associations.get(o); if (a && a.nodes === n) o.traverse((c) => { if (c.isMesh && !list.includes(c)) list.push(c); }); });
  list.sort((x, y) => (gltf.parser.associations.get(x).primitives || 0) - (gltf.parser.associations.get(y).primitives || 0));
  meshes.push(...list);
}
const r = readFileSync(pc2), V = r.readInt32LE(16), F = r.readInt32LE(28);
const p = new Float32Array(r.buffer.slice(r.byteOffset + 32, r.byteOffset + 32 + V * F * 12));
let ext = 0;
for (let k = 0; k < 3; k++) {
  let lo = Infinity, hi = -Infinity;
  for (let i = k; i < p.length; i += 3) { lo = Math.min(lo, p[i]); hi = Math.max(hi, p[i]); }
  ext = Math.max(ext, hi - lo);
}
const times = clip.tracks.find((t) => t.name.endsWith('morphTargetInfluences')).times;
let worst = 0, count = 0;
const q = new THREE.Vector3();
for (const f of [0, 1, Math.floor(F / 2), F - 1]) {
  mixer.setTime(times[f]);
  gltf.scene.updateMatrixWorld(true);
  let g = 0;
  for (const m of meshes) {
    if (m.isSkinnedMesh) m.skeleton.update();
    for (let v = 0; v < m.geometry.attributes.position.count; v++, g++) {
      m.getVertexPosition(v, q).applyMatrix4(m.matrixWorld);
      const at = (f * V + g) * 3;
      worst = Math.max(worst, Math.abs(q.x - p[at]), Math.abs(q.y - p[at + 1]), Math.abs(q.z - p[at + 2]));
    }
  }
  count = g;
}
// normal targets where the primitive has NORMAL; where it has none (Fox), no
// normal targets and three's flat shading, as the source is drawn
const normals = meshes.every((m) => (m.geometry.attributes.normal ? !!m.geometry.morphAttributes.normal
  : !m.geometry.morphAttributes.normal && [m.material].flat().every((x) => x.flatShading)));
console.log(`${(worst / (ext / 16383 / 2)).toFixed(4)} ${count === V ? 'all' : count + '/' + V} ${normals ? 'normals' : 'no-normals'}`);
JS
# the target nodes of stream CLIP of a scene (in the stream's order; 0: the unnamed clip)
stream_nodes() {
    python3 - "$1" "$2" <<'PY'
import json, struct, sys
b = open(sys.argv[1], "rb").read(); n, = struct.unpack_from("<I", b, 12); j = json.loads(b[20:20 + n])
s = [s for s in j["extensions"]["DMC_vertex_animation"]["streams"] if s["name"] == sys.argv[2] or (sys.argv[2] == "0" and s["name"] == "")][0]
out = []
for t in s["targets"]:
    if t["node"] not in out: out.append(t["node"])
print(" ".join(map(str, out)))
PY
}
while IFS=: read -r model clip clips; do
    "$E" "$G/$model" --clip "$clip" -o "$TMP/u.dmc.glb" -q
    if "$D" "$TMP/u.dmc.glb" -o "$TMP/u.glb" -q; then
        echo "# $model: source $(wc -c < "$G/$model"), .dmc.glb $(wc -c < "$TMP/u.dmc.glb"), dmcdec of it $(wc -c < "$TMP/u.glb") bytes"
        # a primitive has NORMAL in the output where it had in the source: none
        # is added where a player shades the source flat (Fox)
        nrm=$(python3 - "$G/$model" "$TMP/u.glb" <<'PY'
import json, struct, sys
def j(p):
    b = open(p, "rb").read()
    return json.loads(b[20:20 + struct.unpack_from("<I", b, 12)[0]]) if b[:4] == b"glTF" else json.loads(b)
s, o = j(sys.argv[1]), j(sys.argv[2])
has = lambda g, m: ["NORMAL" in p["attributes"] for p in g["meshes"][m]["primitives"]]
print("same" if all(has(s, n["mesh"]) == has(o, m["mesh"]) for n, m in zip(s["nodes"], o["nodes"]) if "mesh" in n) else "differ")
PY
)
        # every shared model's target nodes take 16-bit targets (no 32-bit EXPONENTIAL views)
        if ! grep -q DMC_vertex_animation "$TMP/u.glb" && grep -q '"EXT_meshopt_compression"' "$TMP/u.glb" &&
           ! grep -q '"EXPONENTIAL"' "$TMP/u.glb" && [ "$nrm" = same ]; then
            ok "$model: dmcdec of the scene: no DMC_vertex_animation, meshopt-compressed 16-bit targets, NORMAL where the source has it"
        else not_ok "$model: dmcdec of the scene: extensions, NORMAL $nrm" "$(head -c 300 "$TMP/u.glb" | tr -c '[:print:]' ' ')"; fi
    else not_ok "$model: dmcdec of the scene" "dmcdec failed"; fi
    if [ -z "$HAVE_VALIDATOR" ]; then skip_case "$model: dmcdec of the scene: validator" "no glTF-Validator"
    else
        validate "$TMP/u.glb" > "$TMP/vu" 2>&1; validate "$G/$model" > "$TMP/vs" 2>&1
        if cmp -s "$TMP/vu" "$TMP/vs"; then ok "$model: dmcdec of the scene: glTF-Validator finds what it finds in the source ($(head -n 1 "$TMP/vu"))"
        else not_ok "$model: dmcdec of the scene: validator" "$(head -c 300 "$TMP/vu")" "source: $(head -c 300 "$TMP/vs")"; fi
    fi
    if [ -z "$HAVE_VALIDATOR" ] || [ ! -d "$NODE_MODULES/three" ]; then skip_case "$model: three.js plays the scene's clips" "no three.js"
    else
        res=
        for c in $(echo "$clips" | tr , ' '); do
            "$E" "$G/$model" --clip "$c" --gltf-order -o "$TMP/u.dmc" -q && "$D" "$TMP/u.dmc" -o "$TMP/u.pc2" -q
            name=$c; [ "$c" = 0 ] && name=
            # shellcheck disable=SC2046
            res="$res $c:$(node "$TMP/play.mjs" "$NODE_MODULES" "$TMP/u.glb" "$name" "$TMP/u.pc2" $(stream_nodes "$TMP/u.dmc.glb" "$c") 2>&1 | tr ' ' /)"
        done
        bad=$(echo "$res" | tr ' ' '\n' | awk -F'[:/]' 'NF && !($2 <= 1.8 && $3 == "all" && $4 == "normals")')
        if [ -z "$bad" ]; then ok "$model: three.js plays every streamed clip of the scene within sqrt(3) half-steps, with normal targets (flat shading without NORMAL):$res"
        else not_ok "$model: three.js plays the scene's clips" "$res"; fi
    fi
done <<UNSTREAM_CASES
$UNSTREAM
UNSTREAM_CASES
"$E" "$G/Fox.glb" -o "$TMP/u.dmc.glb" -q && "$D" "$TMP/u.dmc.glb" -o "$TMP/up.glb" --plain -q
"$E" "$G/Fox.glb" --gltf-order -o "$TMP/u.dmc" -q && "$D" "$TMP/u.dmc" -o "$TMP/u.pc2" -q
if [ -z "$HAVE_VALIDATOR" ] || [ ! -d "$NODE_MODULES/three" ]; then skip_case "--plain scene" "no three.js"
else
    # shellcheck disable=SC2046
    set -- $(node "$TMP/play.mjs" "$NODE_MODULES" "$TMP/up.glb" Survey "$TMP/u.pc2" 1 2>&1)
    v=$(validate "$TMP/up.glb" | head -n 1)
    if in_range "${1:-x}" 0 0.01 && [ "$v" = "0 0" ] && ! grep -q EXT_meshopt "$TMP/up.glb"; then ok "Fox: dmcdec --plain of the scene: float targets, valid, three.js within $1 half-steps"
    else not_ok "Fox: dmcdec --plain of the scene" "$* / validator $v"; fi
fi
# a node that cannot take a scale (here: it has a child) keeps 32-bit targets
# through meshopt's EXPONENTIAL filter, on each view's own grid: the same bound
python3 - "$G/AnimatedMorphCube.gltf" "$TMP/kid.gltf" <<'PY'
import base64, json, os, sys
j = json.load(open(sys.argv[1]))
j["nodes"].append({"name": "child"})
j["nodes"][0]["children"] = [len(j["nodes"]) - 1]
for b in j["buffers"]:  # embedded: the copy is elsewhere than its .bin
    d = open(os.path.join(os.path.dirname(sys.argv[1]), b["uri"]), "rb").read()
    b["uri"] = "data:application/octet-stream;base64," + base64.b64encode(d).decode()
json.dump(j, open(sys.argv[2], "w"))
PY
if [ -z "$HAVE_VALIDATOR" ] || [ ! -d "$NODE_MODULES/three" ]; then skip_case "32-bit targets" "no three.js"
else
    "$E" "$TMP/kid.gltf" -o "$TMP/kid.dmc.glb" -q && "$D" "$TMP/kid.dmc.glb" -o "$TMP/kid.glb" -q &&
        "$E" "$TMP/kid.gltf" --gltf-order -o "$TMP/kid.dmc" -q && "$D" "$TMP/kid.dmc" -o "$TMP/kid.pc2" -q
    # shellcheck disable=SC2046
    set -- $(node "$TMP/play.mjs" "$NODE_MODULES" "$TMP/kid.glb" Square "$TMP/kid.pc2" 0 2>&1)
    v=$(validate "$TMP/kid.glb" | head -n 1)
    if in_range "${1:-x}" 0.25 1.8 && [ "${2:-}" = all ] && [ "$v" = "0 0" ] && grep -q '"EXPONENTIAL"' "$TMP/kid.glb"; then
        ok "a streamed node with a child: 32-bit EXPONENTIAL targets, valid, three.js within $1 half-steps"
    else not_ok "a streamed node with a child" "$* / validator $v / $(grep -c EXPONENTIAL "$TMP/kid.glb") EXPONENTIAL"; fi
fi
"$E" "$G/SimpleSkin.gltf" -o "$TMP/ss.dmc.gltf" -q
expect "a scene without streams is refused" 1 'no DMC_vertex_animation streams' "$D" "$TMP/ss.dmc.gltf" -o "$TMP/x.glb"
expect "a scene input needs a .glb output" 2 'scene input .* needs a .glb output' "$D" "$TMP/u.dmc.glb" -o "$TMP/x.pc2"
