# dmcenc and dmcdec with glTF: clips, baking options, --convert, the vertex
# map through dmcdec, glTF output read back, and bad glTF input (messages
# naming the reason, exit 1, no crash).
. tests/cli/lib.sh
E=$BIN/dmcenc
D=$BIN/dmcdec
G=$SHARED/gltf
plan 61

# pc2 header: vertex and frame counts
pc2_counts() { python3 -c 'import struct,sys; b=open(sys.argv[1],"rb").read(16+16); print(*struct.unpack_from("<i",b,16), struct.unpack_from("<i",b,28)[0])' "$1"; }
# largest coordinate difference of two PC2 files, relative to the extent of the first
pc2_diff() {
    python3 - "$1" "$2" <<'PY'
import struct, sys
def rd(p):
    b = open(p, "rb").read(); V, = struct.unpack_from("<i", b, 16); F, = struct.unpack_from("<i", b, 28)
    return V, F, struct.unpack_from("<%df" % (V * F * 3), b, 32)
a, b = rd(sys.argv[1]), rd(sys.argv[2])
if a[:2] != b[:2]: print("counts differ", a[:2], b[:2]); sys.exit(0)
print("%.6f" % (max(abs(x - y) for x, y in zip(a[2], b[2])) / (max(a[2]) - min(a[2]))))
PY
}

# small hand-made files: no animation, broken Draco data, garbage; with a
# clip: from 1/24 s, with lines beside the triangle, requiring an unknown
# extension, broken Draco data with a clip, clips named "1" and "Walk", a seam copy one float step
# away
python3 - "$TMP" <<'PY'
import base64, json, struct, sys
d = sys.argv[1]
blob = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<4H", 0, 1, 2, 0)
doc = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
       "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
       "buffers": [{"byteLength": len(blob), "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
       "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
       "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                     {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]}
json.dump(doc, open(d + "/still.gltf", "w"))
# a Draco primitive whose bytes are no Draco data
draco = {"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}}
doc["extensionsUsed"] = doc["extensionsRequired"] = ["KHR_draco_mesh_compression"]
doc["meshes"][0]["primitives"][0]["extensions"] = draco
json.dump(doc, open(d + "/draco.gltf", "w"))
del doc["extensionsUsed"], doc["extensionsRequired"], doc["meshes"][0]["primitives"][0]["extensions"]
doc["nodes"] = [{"mesh": 0, "skin": 0}]
json.dump(doc, open(d + "/noskin.gltf", "w"))
open(d + "/garbage.glb", "wb").write(b"glTF\x02\x00\x00\x00" + bytes(range(256)) * 4)
# a clip from 1/24 s to 2 s moving the triangle by 2 in x
blob += struct.pack("<2f", 1 / 24, 2) + struct.pack("<6f", 0, 0, 0, 2, 0, 0)
doc["nodes"] = [{"mesh": 0}]
doc["buffers"] = [{"byteLength": len(blob), "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}]
doc["bufferViews"] += [{"buffer": 0, "byteOffset": 44, "byteLength": 8}, {"buffer": 0, "byteOffset": 52, "byteLength": 24}]
doc["accessors"] += [{"bufferView": 2, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [1 / 24], "max": [2]},
                     {"bufferView": 3, "componentType": 5126, "count": 2, "type": "VEC3"}]
move = {"name": "move", "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}],
        "samplers": [{"input": 2, "output": 3}]}
doc["animations"] = [move]
json.dump(doc, open(d + "/late.gltf", "w"))
doc["meshes"][0]["primitives"].append({"attributes": {"POSITION": 0}, "indices": 1, "mode": 1})
json.dump(doc, open(d + "/lines.gltf", "w"))
doc["meshes"][0]["primitives"].pop()
doc["extensionsRequired"] = ["KHR_materials_unlit", "VENDOR_x"]
json.dump(doc, open(d + "/required.gltf", "w"))
doc["extensionsUsed"] = doc["extensionsRequired"] = ["KHR_draco_mesh_compression"]
doc["meshes"][0]["primitives"][0]["extensions"] = draco
json.dump(doc, open(d + "/draco_clip.gltf", "w"))
del doc["extensionsUsed"], doc["extensionsRequired"], doc["meshes"][0]["primitives"][0]["extensions"]
doc["animations"] = [dict(move, name="1"), dict(move, name="Walk")]
json.dump(doc, open(d + "/named.gltf", "w"))
# a quad of two triangles (0 1 2) (3 4 5): 3 is 2, 4 is 1 one float step away in x
seam = struct.pack("<18f", 0, 0, 0, 1, 0, 0, 1, 1, 0, 1, 1, 0, 1.0000001192092896, 0, 0, 0, 1, 0) + struct.pack("<6H", 0, 1, 2, 3, 5, 4)
seam += struct.pack("<2f", 1 / 24, 2) + struct.pack("<6f", 0, 0, 0, 2, 0, 0)
doc["buffers"] = [{"byteLength": len(seam), "uri": "data:application/octet-stream;base64," + base64.b64encode(seam).decode()}]
doc["bufferViews"] = [{"buffer": 0, "byteLength": 72}, {"buffer": 0, "byteOffset": 72, "byteLength": 12},
                      {"buffer": 0, "byteOffset": 84, "byteLength": 8}, {"buffer": 0, "byteOffset": 92, "byteLength": 24}]
doc["accessors"][0]["count"] = 6
doc["accessors"][1]["count"] = 6
doc["animations"] = [move]
json.dump(doc, open(d + "/seam.gltf", "w"))
PY

expect "--list-clips needs glTF" 2 "need a .gltf or .glb" $E "$TMP/still.gltf.pc2" --list-clips
expect "--fps needs a rate" 2 "--fps needs" $E "$TMP/still.gltf" -o "$TMP/x.dmc" --fps fast
expect "a glTF without animation is listed" 0 ", 0 clip\(s\)$" $E "$TMP/still.gltf" --list-clips
expect "a glTF without animation is not encoded" 1 "no animation" $E "$TMP/still.gltf" -o "$TMP/x.dmc"
expect "broken Draco data is refused, naming the primitive" 1 "draco\.gltf: mesh 0 primitive 0 \(Draco\): Draco cannot decode its 36 bytes: " \
    $E "$TMP/draco.gltf" -o "$TMP/x.dmc"
expect "... and listed all the same" 0 "^$TMP/draco\.gltf: meshes not read, 0 clip\(s\)$" $E "$TMP/draco.gltf" --list-clips
expect "... saying why the meshes are not read" 0 "^dmcenc: warning: $TMP/draco\.gltf: mesh 0 primitive 0 \(Draco\): Draco cannot decode .* \(the clips are listed from the JSON; the meshes are not read\)$" \
    $E "$TMP/draco.gltf" --list-clips
expect "a Draco file's clips" 0 '^  0 "move": 0\.0417 s to 2\.0000 s \(1\.9583 s\)$' $E "$TMP/draco_clip.gltf" --list-clips
expect "an unknown required extension is refused, by name" 1 "^dmcenc: $TMP/required\.gltf: requires the glTF extension VENDOR_x, which dmc does not implement$" \
    $E "$TMP/required.gltf" -o "$TMP/x.dmc"
expect "... and listed" 0 '^  0 "move": 0\.0417 s to 2\.0000 s \(1\.9583 s\)$' $E "$TMP/required.gltf" --list-clips
expect "lines beside triangles are skipped, with a warning" 0 "^dmcenc: warning: $TMP/lines\.gltf: mesh 0 primitive 1 is lines \(mode 1\): skipped, dmc codes triangles$" \
    $E "$TMP/lines.gltf" --convert -o "$TMP/lines.pc2"
expect "a clip from 1/24 s: 60 frames to the end pose" 0 ": 3 glTF vertices x 60 frames at 30 fps, " $E "$TMP/late.gltf" --convert -o "$TMP/late.pc2"
# PC2 start frame (float32 at byte 20)
pc2_start() { python3 -c 'import struct,sys; print(struct.unpack_from("<f",open(sys.argv[1],"rb").read(),20)[0])' "$1"; }
if [ "$(pc2_start "$TMP/late.pc2")" = "1.25" ]; then ok "... starting at frame 1.25 (1/24 s at 30 fps)"; else not_ok "... starting at frame 1.25" "$(pc2_start "$TMP/late.pc2")"; fi
expect "--clip 1: the clip named \"1\", with a warning" 0 '^dmcenc: warning: --clip 1: a clip is named "1"; using it \(index 1 is "Walk"\)$' \
    $E "$TMP/named.gltf" --clip 1 --convert -o "$TMP/named.pc2"
expect "a seam copy one float step away is welded" 0 ": 4 welded vertices x 60 frames" $E "$TMP/seam.gltf" --convert --weld -o "$TMP/seam.pc2"
expect "... not with --weld-tolerance 0" 0 ": 5 welded vertices x 60 frames" $E "$TMP/seam.gltf" --convert --weld --weld-tolerance 0 -o "$TMP/seam.pc2"
expect "--weld-tolerance out of range" 2 "^dmcenc: --weld-tolerance needs a fraction of the diagonal from 0 to 0\.01: 0\.5$" \
    $E "$TMP/seam.gltf" --convert --weld --weld-tolerance 0.5 -o "$TMP/seam.pc2"
expect "--weld-tolerance needs glTF" 2 "need a \.gltf or \.glb input" $E "$TMP/late.pc2" --weld-tolerance 0 -o "$TMP/x.dmc"
expect "a missing skin is named" 1 "skin 0, which does not exist" $E "$TMP/noskin.gltf" -o "$TMP/x.dmc"
expect "a garbage GLB" 1 "garbage.glb: " $E "$TMP/garbage.glb" -o "$TMP/x.dmc"
expect "a missing file" 1 "cannot open" $E "$TMP/none.glb" -o "$TMP/x.dmc"
if [ -f "$TMP/x.dmc" ]; then not_ok "nothing written on failure"; else ok "nothing written on failure"; fi
expect "--convert -o the input is refused" 2 "^dmcenc: -o $TMP/still\.gltf is the same file as the input $TMP/still\.gltf \(it would be overwritten\)$" \
    $E "$TMP/still.gltf" --convert -o "$TMP/still.gltf"
expect "--convert -o x.dmc is refused before baking" 2 "^dmcenc: -o $TMP/x\.dmc: --convert writes \.pc2, \.mdd, \.obj, an OBJ pattern" \
    $E "$TMP/still.gltf" --convert -o "$TMP/x.dmc"
expect "--fps 5e-324 is refused (the clip would last forever)" 2 "^dmcenc: --fps needs frames per second from 0\.001 to 10000, or keys: 5e-324$" \
    $E "$TMP/still.gltf" -o "$TMP/x.dmc" --fps 5e-324

if [ ! -r "$G/Fox.glb" ] || [ ! -r "$G/SimpleSkin.gltf" ]; then
    for c in $(seq 26 57); do skip_case "case $c" "no ../shared/data/gltf"; done
    exit 0
fi
ln -s "$(cd "$G" && pwd)/Fox.glb" "$TMP/fox.glb"
expect "--convert -o a link to the input is refused" 2 "^dmcenc: -o $TMP/fox\.glb is the same file as the input $G/Fox\.glb " \
    $E "$G/Fox.glb" --convert -o "$TMP/fox.glb"
expect "Fox has three clips" 0 '^  2 "Run": 0\.0000 s to 1\.1583 s \(1\.1583 s\)$' $E "$G/Fox.glb" --list-clips
expect "an unknown clip lists the clips" 2 'no clip "Jump"; the clips are 0 "Survey", 1 "Walk", 2 "Run"' $E "$G/Fox.glb" --clip Jump -o "$TMP/x.dmc"
# Walk ends at 0.7083 s: 23 frames to its end pose (22 before, to 0.7 s)
expect "Fox Walk welds 1728 glTF vertices to 290" 0 "^  glTF: 1728 vertices welded to 290, 23 frames baked at 30 fps " \
    $E "$G/Fox.glb" --clip Walk -o "$TMP/walk.dmc" -b 16
# sizes at fixed parameters: 0.5% of the value measured with one BLAS thread
check_number "Fox Walk at -b 16: its size" ': ([0-9]+) bytes, ' 4310 4354 # 4332 (4647 with 22 frames)
check_number "Fox Walk: the vertex map's size" 'vertex map ([0-9]+) B \(with UVs\)' 1248 1248
expect "--clip by index" 0 "^  glTF: 1728 vertices welded to 290, 36 frames baked " $E "$G/Fox.glb" --clip 2 -o "$TMP/run.dmc" -b 16
expect "Survey to its end pose, 3.4167 s: 104 frames" 0 ": 1728 glTF vertices x 104 frames at 30 fps, " $E "$G/Fox.glb" --clip Survey --convert -o "$TMP/survey.pc2"
# a search whose held samples drift (the optimiser repeats them unheld):
# it used to stop at "distorted: ... not finite"
expect_number "--sted 0.02 on Survey from -b 16 -k 3 --qb 10 lands within 0.5%" 0 '^  STED ([0-9.]+), KG' 0.0199 0.0201 \
    $E "$G/Fox.glb" --clip Survey --sted 0.02 -b 16 -k 3 --qb 10 -o "$TMP/survey.dmc" --no-progress -v # 0.020008
expect "--fps keys" 0 "^  glTF: 1728 vertices welded to 290, 18 frames baked at 24 fps " $E "$G/Fox.glb" --clip Walk --fps keys -o "$TMP/k.dmc" -b 16
expect "--convert writes the baked glTF vertices" 0 ": 1728 glTF vertices x 23 frames at 30 fps, " \
    $E "$G/Fox.glb" --clip Walk --convert -o "$TMP/walk_ref.pc2"
if [ "$(pc2_counts "$TMP/walk_ref.pc2")" = "1728 23" ]; then ok "the PC2 has 1728 vertices x 23 frames"; else not_ok "the PC2 has 1728 vertices x 23 frames" "$(pc2_counts "$TMP/walk_ref.pc2")"; fi
expect "--convert --weld writes the welded vertices" 0 ": 290 welded vertices x 23 frames at 30 fps, " \
    $E "$G/Fox.glb" --clip Walk --convert --weld -o "$TMP/walk_welded.pc2"
expect "--weld without --convert is refused" 2 "--weld goes with --convert" \
    $E "$G/Fox.glb" --weld -o "$TMP/x.dmc"
expect "--fps 60" 0 ": 1728 glTF vertices x 44 frames at 60 fps, " $E "$G/Fox.glb" --clip Walk --convert --fps 60 -o "$TMP/w60.pc2"
expect "dmcdec gives the glTF vertices back" 0 ": 434 vertices x 23 frames, 576 triangles, glTF vertices \(the file has no stored glTF order: dmcenc --gltf-order\)$" $D "$TMP/walk.dmc" -o "$TMP/walk.pc2"
expect "dmcdec --welded gives the coded vertices" 0 ": 290 vertices x 23 frames, 576 triangles, coder order \(the file stores no vertex order: dmcenc --reorder or glTF input\)$" $D "$TMP/walk.dmc" -o "$TMP/welded.pc2" --welded
expect_number "--gltf-order keeps the glTF order: a larger vertex map" 0 'vertex map ([0-9]+) B \(with UVs\)' 5604 5604 \
    $E "$G/Fox.glb" --clip Walk -o "$TMP/walko.dmc" -b 24 --gltf-order
check_number "--gltf-order at -b 24: its size" ': ([0-9]+) bytes, ' 9104 9196 # 9150 (9179 with 22 frames)
expect "dmcdec in glTF order" 0 ": 1728 vertices x 23 frames, 576 triangles, glTF vertex order$" $D "$TMP/walko.dmc" -o "$TMP/walko.pc2"
diff=$(pc2_diff "$TMP/walk_ref.pc2" "$TMP/walko.pc2")
# the coding error of that encode: 0.016370 of the extent (0.011559 with 22 frames), pinned to 0.5%
if in_range "$diff" 0.016288 0.016452; then ok "decoded glTF-order frames match --convert (max error $diff of the extent)"; else not_ok "decoded glTF-order frames match --convert" "$diff"; fi
expect "dmcdec --plain writes a float32 GLB" 0 ": 1728 vertices x 23 frames, 576 triangles, glTF vertex order$" $D "$TMP/walko.dmc" -o "$TMP/walk.glb" --plain
# 23 frames at 30 fps: the end pose at 22/30 s (the clip's end is 0.7083 s)
expect "the GLB reads back: its clip" 0 '^  0 "dmc": 0\.0000 s to 0\.7333 s \(0\.7333 s\)$' $E "$TMP/walk.glb" --list-clips
check_number "the GLB reads back: one clip" ', ([0-9]+) clip\(s\)$' 1 1
$E "$TMP/walk.glb" --convert -o "$TMP/back.pc2" -q
diff=$(pc2_diff "$TMP/walko.pc2" "$TMP/back.pc2")
if in_range "$diff" 0 0; then ok "the GLB's frames are the decoded frames ($diff)"; else not_ok "the GLB's frames are the decoded frames" "$diff"; fi
# the default GLB is the compressed one (test_gltf_scene.sh checks it further)
expect "dmcdec writes a compressed GLB by default" 0 ": 1728 vertices x 23 frames, 576 triangles, glTF vertex order$" $D "$TMP/walko.dmc" -o "$TMP/walkc.glb"
if grep -q '"EXT_meshopt_compression"' "$TMP/walkc.glb" && ! grep -q '"EXT_meshopt_compression"' "$TMP/walk.glb"; then ok "the default GLB requires EXT_meshopt_compression, the --plain one does not"
else not_ok "the default GLB is compressed, --plain is not"; fi
expect "--plain with --compress is refused" 2 'plain and --compress contradict' $D "$TMP/walko.dmc" -o "$TMP/x.glb" --plain --compress
expect "--plain with a .gltf output is refused" 2 'plain needs a .glb output' $D "$TMP/walko.dmc" -o "$TMP/x.gltf" --plain
expect "dmcdec writes a .gltf" 0 ": 434 vertices x 23 frames, 576 triangles, glTF vertices \(the file has no stored glTF order: dmcenc --gltf-order\)$" $D "$TMP/walk.dmc" -o "$TMP/walk.gltf"
if grep -q '"TEXCOORD_0"' "$TMP/walk.gltf" && grep -q 'data:application/octet-stream;base64' "$TMP/walk.gltf"; then ok "the .gltf has UVs and an embedded buffer"; else not_ok "the .gltf has UVs and an embedded buffer"; fi
# an optimised answer: within the 0.5% tolerance above the target, not far below
expect_number "SimpleSkin at STED 0.02: the answer" 0 '^optimised for STED = 0\.02: .* bpfv, STED ([0-9.]+) ' 0.019 0.0201 \
    $E "$G/SimpleSkin.gltf" -o "$TMP/ss.dmc" --sted 0.02 --no-progress -v # 0.01993
check_number "SimpleSkin at STED 0.02: the file's STED" '^  STED ([0-9.]+), KG' 0.019 0.0201 # 0.019928
expect "a file without a vertex map to GLB" 0 ": 290 vertices x 23 frames, 576 triangles, coder order \(the file stores no vertex order: dmcenc --reorder or glTF input\)$" $D "$TMP/walk.dmc" -o "$TMP/w.glb" --welded
head -c 3000 "$G/Fox.glb" > "$TMP/cut.glb"
expect "a truncated GLB" 1 "cut.glb: " $E "$TMP/cut.glb" -o "$TMP/x.dmc"
python3 -c 'import sys; b=bytearray(open(sys.argv[1],"rb").read()); b[12:16]=(10**9).to_bytes(4,"little"); open(sys.argv[2],"wb").write(b)' "$G/Fox.glb" "$TMP/badlen.glb"
expect "a GLB whose JSON chunk claims 1 GB" 1 "badlen.glb: " $E "$TMP/badlen.glb" -o "$TMP/x.dmc"
