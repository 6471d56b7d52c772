#!/bin/sh
# make wasm-bench: the figures docs/WASM.md reports. Sizes of the wasm builds
# and the package, and decode times native vs wasm (scalar and SIMD) in Node,
# on the valid test vectors and, when ../shared/data is there, on pdance
# encoded at the default settings.
set -eu
OUT=${OUT:-build/release}
SHARED=${DMC_SHARED_DATA:-../shared/data}
RUNS=${RUNS:-20}
TMP=$(mktemp -d /tmp/dmc-wasm-bench-XXXXXX)
trap 'rm -rf "$TMP"' EXIT

gz() { gzip -9c "$1" | wc -c | tr -d ' '; }
echo "== sizes (bytes, raw / gzip -9) =="
for f in build/wasm/*.wasm js/dist/index.mjs js/dist/dmc_decoder.js; do
    printf '%-32s %7d / %6d\n' "$f" "$(wc -c < "$f")" "$(gz "$f")"
done
(cd js && npm pack --dry-run --json --ignore-scripts 2>/dev/null) |
    node -e 'let s="";process.stdin.on("data",d=>s+=d).on("end",()=>{const p=JSON.parse(s)[0];console.log(`npm tarball ${p.filename}: ${p.size} bytes, unpacked ${p.unpackedSize}, ${p.entryCount} files`)})'

files=$(node -e 'const m=require("./tests/vectors/manifest.json");console.log(m.valid.map(v=>"tests/vectors/"+v.file).join(" "))')
if [ -r "$SHARED/seq/pdance.pc2" ]; then
    "$OUT/bin/dmcenc" "$SHARED/seq/pdance.pc2" --mesh "$SHARED/seq/pdance.obj" -o "$TMP/pdance.dmc" -q
    files="$files $TMP/pdance.dmc"
else
    echo "(../shared/data missing: no pdance)"
fi
echo
echo "== decode times, best of $RUNS ($(node --version), $(uname -m)) =="
# shellcheck disable=SC2086
"$OUT/vectors/decode_time" --runs "$RUNS" $files > "$TMP/native.txt"
# shellcheck disable=SC2086
node wasm/bench/bench.mjs --runs "$RUNS" --native "$TMP/native.txt" $files
