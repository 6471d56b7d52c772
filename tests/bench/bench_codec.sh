#!/bin/sh
# Codec figures for docs/BENCHMARKS.md: every shared sequence at three
# settings; rate (connectivity included), STED, KG, and library encode and
# decode times (dmc_encode, dmc_decode; file I/O excluded), best of 3.
set -eu
# one BLAS thread: the bytes then repeat, and tests/unit/test_figures.c pins them
export OPENBLAS_NUM_THREADS=1
OUT=${OUT:-build/release}
SHARED=${DMC_SHARED_DATA:-../shared/data}
TMP=$(mktemp -d /tmp/dmc-bench-XXXXXX)
trap 'rm -rf "$TMP"' EXIT
echo "| sequence | V x F | setting | bytes | bpfv | STED | KG | encode ms | decode ms |"
echo "|---|---|---|---|---|---|---|---|---|"
for seq in chickenCrossing pcow pdance horse-gallop; do
    for setting in "-b 32 -k 3" "" "-b 64 -k 5 --qb 13"; do
        best=
        for rep in 1 2 3; do
            # shellcheck disable=SC2086
            "$OUT/bin/dmcenc" "$SHARED/seq/$seq.pc2" --mesh "$SHARED/seq/$seq.obj" -o "$TMP/x.dmc" -v --json --reorder $setting > "$TMP/r$rep.json"
        done
        python3 - "$seq" "${setting:-defaults}" "$TMP"/r1.json "$TMP"/r2.json "$TMP"/r3.json <<'PY'
import json, sys
runs = [json.load(open(p)) for p in sys.argv[3:]]
d = runs[0]
enc = min(r["encode_ms"] for r in runs)
dec = min(r["decode_ms"] for r in runs)
print("| %s | %d x %d | `%s` | %d | %.3f | %.4f | %.3f | %.0f | %.0f |" % (
    sys.argv[1], d["vertices"], d["frames"], sys.argv[2], d["bytes"], d["bpfv"], d["sted"], d["kg"], enc, dec))
PY
    done
done
