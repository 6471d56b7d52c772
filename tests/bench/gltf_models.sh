#!/bin/sh
# The glTF outputs' sizes on every shared glTF model (docs/BENCHMARKS.md,
# "glTF outputs per model"): the source (with its external files), the
# scene with dmc streams (dmcenc MODEL --clip all -o x.dmc.glb), the
# GLB dmcdec writes from that scene (default: compressed; and --plain), and
# from the default clip's .dmc: dmcdec's default GLB and --plain GLB, each
# with glTF-Validator's errors/warnings; gltfpack (default and -c) when
# build/node has it. Then a second table: what three.js shows of each
# streamed clip against the source's own animation (gltf_three_error.mjs: the
# plugin's positions and those of the scene's dmcdec GLB, when js/dist and
# three.js are there). BEFORE=DIR (a bin/ of an older build) adds the size
# of that build's dmcdec GLB of the scene, for a change of that writer.
# Usage: OUT=build/release [BEFORE=build/before/bin] sh tests/bench/gltf_models.sh
set -eu
OUT=${OUT:-build/release}
SHARED=${DMC_SHARED_DATA:-../shared/data}
G=$SHARED/gltf
NODE_MODULES=${GLTF_NODE:-build/node-gltf}/node_modules
GLTFPACK=
for p in build/node*/node_modules/.bin/gltfpack; do [ -x "$p" ] && GLTFPACK=$p && break; done
TMP=$(mktemp -d /tmp/dmc-bench-models-XXXXXX)
trap 'rm -rf "$TMP"' EXIT
BEFORE=${BEFORE:-}
HAVE_THREE=
[ -d "$NODE_MODULES/three" ] && [ -r js/dist/three.mjs ] && HAVE_THREE=1
: > "$TMP/errors"
cat > "$TMP/validate.mjs" <<'JS'
import { readFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';
const [modules, file] = process.argv.slice(2);
const v = (await import(pathToFileURL(resolve(modules, 'gltf-validator', 'index.js')).href)).default;
const r = await v.validateBytes(new Uint8Array(readFileSync(file)), { uri: file,
  externalResourceFunction: (u) => Promise.resolve(new Uint8Array(readFileSync(join(dirname(file), decodeURIComponent(u))))) });
console.log(`${r.issues.numErrors}/${r.issues.numWarnings}`);
JS
# size FILE: the file and the external files its JSON names (buffers, images)
size() {
    python3 - "$1" <<'PY'
import json, os, sys
p = sys.argv[1]; n = os.path.getsize(p)
if p.endswith(".gltf"):
    j = json.load(open(p))
    for x in j.get("buffers", []) + j.get("images", []):
        u = x.get("uri", "")
        if u and not u.startswith("data:"):
            n += os.path.getsize(os.path.join(os.path.dirname(p), u))
print(n)
PY
}
val() { if [ -d "$NODE_MODULES/gltf-validator" ]; then node "$TMP/validate.mjs" "$NODE_MODULES" "$1"; else echo "n/a"; fi; }
echo "| model | source B | .dmc.glb B (--clip all) | dmcdec of the .dmc.glb B |${BEFORE:+ the same before B |} its --plain B | default clip .dmc B | dmcdec GLB B (default) | --plain GLB B | default/plain | validator (source; .dmc.glb; its dmcdec; default; plain) | gltfpack B | gltfpack -c B |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|${BEFORE:+---|}"
for m in "$G"/*.glb "$G"/*.gltf; do
    b=$(basename "$m")
    "$OUT/bin/dmcenc" "$m" --clip all -o "$TMP/s.dmc.glb" -q 2> /dev/null || "$OUT/bin/dmcenc" "$m" -o "$TMP/s.dmc.glb" -q
    if "$OUT/bin/dmcdec" "$TMP/s.dmc.glb" -o "$TMP/s.glb" -q 2> "$TMP/err"; then sg=$(size "$TMP/s.glb") sv=$(val "$TMP/s.glb")
    else sg="-" sv="refused: $(sed "s/.*: //; s/ (.*//" "$TMP/err" | tr -d "|" | head -c 48)"; fi
    sb=
    if [ -n "$BEFORE" ]; then
        sb=" - |"
        "$BEFORE/dmcdec" "$TMP/s.dmc.glb" -o "$TMP/sb.glb" -q 2> /dev/null && sb=" $(size "$TMP/sb.glb") |"
    fi
    if [ -n "$HAVE_THREE" ] && [ "$sg" != "-" ]; then
        node tests/bench/gltf_three_error.mjs "$m" "$TMP/s.dmc.glb" "$TMP/s.glb" --row "$b" >> "$TMP/errors"
    fi
    sp=-
    "$OUT/bin/dmcdec" "$TMP/s.dmc.glb" -o "$TMP/sp.glb" --plain -q 2> /dev/null && sp=$(size "$TMP/sp.glb")
    "$OUT/bin/dmcenc" "$m" -o "$TMP/c.dmc" -q
    "$OUT/bin/dmcdec" "$TMP/c.dmc" -o "$TMP/c.glb" -q
    "$OUT/bin/dmcdec" "$TMP/c.dmc" -o "$TMP/p.glb" --plain -q
    c=$(size "$TMP/c.glb") p=$(size "$TMP/p.glb")
    r=$(awk -v a="$c" -v b="$p" 'BEGIN { printf "%.3f", a / b }')
    gp="not installed" gc="not installed"
    if [ -n "$GLTFPACK" ]; then
        "$GLTFPACK" -i "$m" -o "$TMP/g.glb" > /dev/null 2>&1 && gp=$(size "$TMP/g.glb") || gp=failed
        "$GLTFPACK" -i "$m" -o "$TMP/gc.glb" -c > /dev/null 2>&1 && gc=$(size "$TMP/gc.glb") || gc=failed
    fi
    echo "| $b | $(size "$m") | $(size "$TMP/s.dmc.glb") | $sg |$sb $sp | $(size "$TMP/c.dmc") | $c | $p | $r | $(val "$m"); $(val "$TMP/s.dmc.glb"); $sv; $(val "$TMP/c.glb"); $(val "$TMP/p.glb") | $gp | $gc |"
done
if [ -s "$TMP/errors" ]; then
    echo
    echo "| model | clip | vertices x frames | plugin at the frames: max / RMS | plugin between frames | dmcdec GLB of the scene at the frames | dmcdec GLB between frames |"
    echo "|---|---|---|---|---|---|---|"
    cat "$TMP/errors"
fi
