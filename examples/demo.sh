#!/bin/sh
# make demo [INPUT=file.pc2] [PORT=8080] [THROTTLE=KBITS] [SEGMENT=F] [MEASURE=1]
#
# Encodes an animation with dmcenc into build/web/, starts the web player's
# static server (examples/web/server.mjs) on localhost and prints the URL to
# open; Ctrl-C stops it. The animation is INPUT (a .pc2 or .mdd with a
# matching .obj beside it), else pdance from ../shared/data, else the
# project's own generated sample (examples/sample/make_sample.mjs), so the
# demo runs on a fresh clone.
#
# The player shows each segment after its first basis vector (a coarse
# version) and refines it as the rest arrives, so one segment for the whole
# animation (the encoder's default, up to 400 frames) starts as soon as
# short ones would; SEGMENT=F cuts segments of F frames. THROTTLE limits the
# server to KBITS kilobits per second (10000 = 10 Mbit/s) to watch the
# animation start while it downloads. MEASURE=1 also prints, first, the
# rate and error of three encoder settings against naive uniform quantisation.
set -eu
OUT=${OUT:-build/release}
NODE=${NODE:-node}
SHARED=${DMC_SHARED_DATA:-../shared/data}
WEB=build/web
PORT=${PORT:-8080}
SEGMENT=${SEGMENT:-}
mkdir -p "$WEB"

IN=${1:-}
if [ -z "$IN" ]; then
    if [ -r "$SHARED/seq/pdance.pc2" ]; then
        IN=$SHARED/seq/pdance.pc2
    else
        echo "demo: no ../shared/data; generating the project's sample animation"
        "$NODE" examples/sample/make_sample.mjs "$WEB/sample"
        IN=$WEB/sample.pc2
    fi
fi
if [ ! -r "$IN" ]; then
    echo "demo: $IN not found. Give INPUT=some.pc2 (with some.obj beside it)." >&2
    exit 1
fi
MESH=${IN%.*}.obj
MESHOPT=
[ -r "$MESH" ] && MESHOPT="--mesh $MESH"
NAME=$(basename "${IN%.*}")

if [ "${MEASURE:-0}" = 1 ]; then
    TMP=$(mktemp -d /tmp/dmc-demo-XXXXXX)
    trap 'rm -rf "$TMP"' EXIT
    trap 'exit 1' INT TERM
    echo "dmc (trajectory PCA + Laplacian coding), connectivity included:"
    for setting in "-b 32 -k 3" "" "-b 64 -k 5 --qb 13"; do
        # shellcheck disable=SC2086
        "$OUT/bin/dmcenc" "$IN" $MESHOPT -o "$TMP/x.dmc" -v --json $setting |
            python3 -c 'import json,sys; d=json.load(sys.stdin); print("  %-22s %7d bytes  %.3f bpfv  STED %.4f  KG %.3f  (encode %.0f ms, decode %.0f ms)" % (sys.argv[1], d["bytes"], d["bpfv"], d["sted"], d["kg"], d["encode_ms"], d["decode_ms"]))' "${setting:-defaults}"
    done
    echo "positions quantised uniformly over the bounding box (no entropy coding):"
    for bits in 10 12 14; do
        "$OUT/tests/distort" "$IN" "$TMP/q.pc2" --quantise $bits
        # shellcheck disable=SC2086
        "$OUT/bin/dmcmetric" "$IN" "$TMP/q.pc2" $MESHOPT --json |
            python3 -c 'import json,sys; d=json.load(sys.stdin); print("  %2s bits per coordinate   %2d bpfv  STED %.4f  KG %.3f" % (sys.argv[1], 3 * int(sys.argv[1]), d["sted"], d["kg"]))' $bits
    done
    echo "(STED about 0.02 is visually lossless)"
    echo
    rm -rf "$TMP"
fi

echo "demo: encoding $IN (${SEGMENT:-the default} frames per segment)"
# shellcheck disable=SC2086
"$OUT/bin/dmcenc" "$IN" $MESHOPT ${SEGMENT:+--segment "$SEGMENT"} -o "$WEB/$NAME.dmc" -v
echo
exec "$NODE" examples/web/server.mjs --port "$PORT" --mount "/data/=$WEB" \
    --open "?src=data/$NAME.dmc" ${THROTTLE:+--throttle "$THROTTLE"}
