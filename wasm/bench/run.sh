#!/bin/sh
# make wasm-bench: the figures docs/WASM.md reports, written into it. The
# sizes of what a page fetches from the package (wasm/bench/sizes.mjs: the
# <!-- sizes --> block), and decode times native vs wasm (scalar and SIMD)
# in Node, on the valid test vectors and, when ../shared/data is there, on
# pdance encoded at the default settings (the <!-- times --> block).
set -eu
OUT=${OUT:-build/release}
SHARED=${DMC_SHARED_DATA:-../shared/data}
RUNS=${RUNS:-20}
TMP=$(mktemp -d /tmp/dmc-wasm-bench-XXXXXX)
trap 'rm -rf "$TMP"' EXIT

echo "== sizes (bytes, raw / gzip -9), into docs/WASM.md =="
node wasm/bench/sizes.mjs --write docs/WASM.md
(cd js && npm pack --dry-run --json --ignore-scripts 2>/dev/null) |
    node -e 'let s="";process.stdin.on("data",d=>s+=d).on("end",()=>{const p=JSON.parse(s)[0];console.log(`npm tarball ${p.filename}: ${p.size} bytes, unpacked ${p.unpackedSize}, ${p.entryCount} files`)})'

files=$(node -e 'const m=require("./tests/vectors/manifest.json");console.log(m.valid.map(v=>"tests/vectors/"+v.file).join(" "))')
note=""
if [ -r "$SHARED/seq/pdance.pc2" ]; then
    "$OUT/bin/dmcenc" "$SHARED/seq/pdance.pc2" --mesh "$SHARED/seq/pdance.obj" -o "$TMP/pdance.dmc" -q --reorder
    files="$files $TMP/pdance.dmc"
else
    note=" (../shared/data missing: no pdance)"
fi
echo
echo "== decode times, into docs/WASM.md =="
# shellcheck disable=SC2086
"$OUT/vectors/decode_time" --runs "$RUNS" $files > "$TMP/native.txt"
{
    echo "Best of $RUNS runs: Node $(node --version), $(uname -m), $(nproc) cores$note."
    echo
    # shellcheck disable=SC2086
    node wasm/bench/bench.mjs --runs "$RUNS" --native "$TMP/native.txt" $files
} > "$TMP/times.md"
cat "$TMP/times.md"
node wasm/bench/doc.mjs docs/WASM.md times < "$TMP/times.md"
