#!/bin/sh
# make demo [INPUT=file.pc2]: encodes a sequence with dmc at three settings
# and, beside it, quantises its positions uniformly (the naive way, without
# entropy coding), measuring each with STED and KG.
# The web player replaces this text demo when it lands. Needs
# ../shared/data unless INPUT (with a matching OBJ beside it) is given.
set -eu
OUT=${OUT:-build/release}
SHARED=${DMC_SHARED_DATA:-../shared/data}
IN=${1:-$SHARED/seq/chickenCrossing.pc2}
MESH=${IN%.*}.obj
if [ ! -r "$IN" ]; then
    echo "demo: $IN not found. Give INPUT=some.pc2 (with some.obj beside it), or provide ../shared/data." >&2
    exit 1
fi
TMP=$(mktemp -d /tmp/dmc-demo-XXXXXX)
trap 'rm -rf "$TMP"' EXIT
MESHOPT=
[ -r "$MESH" ] && MESHOPT="--mesh $MESH"
echo "dmc demo: $IN"
echo
echo "dmc (trajectory PCA + Laplacian coding), connectivity included:"
for setting in "-b 32 -k 3" "" "-b 64 -k 5 --qb 13"; do
    # shellcheck disable=SC2086
    "$OUT/bin/dmcenc" "$IN" $MESHOPT -o "$TMP/x.dmc" -v --json $setting |
        python3 -c 'import json,sys; d=json.load(sys.stdin); print("  %-22s %7d bytes  %.3f bpfv  STED %.4f  KG %.3f  (encode %.0f ms, decode %.0f ms)" % (sys.argv[1], d["bytes"], d["bpfv"], d["sted"], d["kg"], d["encode_ms"], d["decode_ms"]))' "${setting:-defaults}"
done
echo
echo "for comparison, positions quantised uniformly over the bounding box (no entropy coding):"
for bits in 10 12 14; do
    "$OUT/tests/distort" "$IN" "$TMP/q.pc2" --quantise $bits
    # shellcheck disable=SC2086
    "$OUT/bin/dmcmetric" "$IN" "$TMP/q.pc2" $MESHOPT --json |
        python3 -c 'import json,sys; d=json.load(sys.stdin); print("  %2s bits per coordinate   %2d bpfv  STED %.4f  KG %.3f" % (sys.argv[1], 3 * int(sys.argv[1]), d["sted"], d["kg"]))' $bits
done
echo
echo "STED about 0.02 is visually lossless."
