#!/bin/sh
# make demo [INPUT=file.pc2]: what dmc can show today. Until the codec and the
# web player land (issues "The codec" and "Web player"), the demo quantises a
# sequence uniformly at a few bit depths and measures each copy with
# dmcmetric, which is the measurement every later rate-distortion decision
# uses. Needs ../shared/data unless INPUT (with a matching OBJ beside it) is
# given.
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
echo "bits per coordinate -> STED, KG (uniform quantisation over the bounding box, no entropy coding)"
for bits in 8 10 12 14; do
    "$OUT/tests/distort" "$IN" "$TMP/q.pc2" --quantise $bits
    # shellcheck disable=SC2086
    "$OUT/bin/dmcmetric" "$IN" "$TMP/q.pc2" $MESHOPT --json |
        python3 -c 'import json,sys; d=json.load(sys.stdin); print("  %2s bits: STED %.5f  KG %.4f  max error %.2e D" % (sys.argv[1], d["sted"], d["kg"], d["max_error"]))' $bits
done
echo "A STED around 0.02 is visually lossless; dmc's codec aims to reach it at about 1 bit per frame and vertex."
