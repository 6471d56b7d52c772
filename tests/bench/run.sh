#!/bin/sh
# make bench: speed figures on the shared sequences, then dmc against
# gltfpack, Draco and naive coding (tests/bench/compare.mjs), which writes its
# results into docs/BENCHMARKS.md and docs/bench/. Needs ../shared/data.
#   make bench QUICK=1 (or run.sh --quick): only the peer comparison, on
#   pcow with fewer points, in a few minutes; written to build/bench/quick/.
set -eu
OUT=${OUT:-build/release}
QUICK=${QUICK:-0}
for a in "$@"; do
    case $a in
        --quick) QUICK=1 ;;
        *) echo "usage: run.sh [--quick]" >&2; exit 2 ;;
    esac
done
SHARED=${DMC_SHARED_DATA:-../shared/data}
if [ ! -r "$SHARED/seq/pdance.pc2" ]; then
    echo "bench: $SHARED/seq not found; the benchmarks need ../shared/data" >&2
    exit 1
fi
TMP=$(mktemp -d /tmp/dmc-bench-XXXXXX)
trap 'rm -rf "$TMP"' EXIT

if [ "$QUICK" = 1 ]; then
    echo "== dmc against gltfpack, Draco and naive coding (quick: pcow, fewer points) =="
    OUT=$OUT node tests/bench/compare.mjs --quick
    exit 0
fi

echo "== library: metric and diameter (best of 5) =="
"$OUT/bench/bench_metric" "$SHARED"

echo "== dmcmetric end to end (reading both files included), best of 5 =="
for seq in chickenCrossing pdance; do
    "$OUT/tests/distort" "$SHARED/seq/$seq.pc2" "$TMP/$seq.pc2" --sine 1e-3
    best=
    for i in 1 2 3 4 5; do
        t0=$(date +%s%N)
        "$OUT/bin/dmcmetric" "$SHARED/seq/$seq.pc2" "$TMP/$seq.pc2" --mesh "$SHARED/seq/$seq.obj" > "$TMP/out"
        t1=$(date +%s%N)
        ms=$(( (t1 - t0) / 1000000 ))
        if [ -z "$best" ] || [ "$ms" -lt "$best" ]; then best=$ms; fi
    done
    printf 'dmcmetric %-16s %5d ms   (%s)\n' "$seq" "$best" "$(head -n 1 "$TMP/out" | tr -s ' ')"
done
"$OUT/bench/bench_cholesky" "$SHARED"

echo "== connectivity coder (best of 5) =="
"$OUT/bench/bench_connectivity" "$SHARED"

echo "== codec: every sequence at three settings (best of 3) =="
OUT=$OUT sh tests/bench/bench_codec.sh

if [ -r "$SHARED/gltf/Fox.glb" ]; then
    echo "== glTF: bake, weld, encode at STED 0.02, GLB size (docs/BENCHMARKS.md) =="
    OUT=$OUT sh tests/bench/bench_gltf.sh
fi
echo "== the optimiser: Laplacian against Coddyc, the paper's tables 1-2, the grid (docs/BENCHMARKS.md) =="
node tests/bench/optimiser.mjs --bin "$OUT/bin"

echo "== FAMC against Coddyc and Laplacian: targets, times, tables 1-2, the modes' curves (docs/BENCHMARKS.md, docs/bench/modes-*.svg) =="
node tests/bench/famc.mjs --bin "$OUT/bin"

echo "== dmc against gltfpack, Draco and naive coding (docs/BENCHMARKS.md, docs/bench/) =="
OUT=$OUT node tests/bench/compare.mjs
