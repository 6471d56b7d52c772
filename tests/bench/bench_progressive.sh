#!/bin/sh
# Progressive segments for docs/BENCHMARKS.md: on every shared sequence at
# the three settings of bench_codec.sh, the bytes of one chunk per segment
# (--part-values none) against the default SEGM + PART chunks, and, for the
# default files (the input's vertex order kept, as dmcenc writes them, and
# --reorder), the share of the file before the first preview (the end of
# the SEGM chunk) and the number of PART chunks.
set -eu
export OPENBLAS_NUM_THREADS=1
OUT=${OUT:-build/release}
SHARED=${DMC_SHARED_DATA:-../shared/data}
TMP=$(mktemp -d /tmp/dmc-bench-XXXXXX)
trap 'rm -rf "$TMP"' EXIT
# prints: bytes, bytes to the end of the first SEGM, PART chunks
layout() {
    python3 - "$1" <<'PY'
import struct, sys
b = open(sys.argv[1], 'rb').read()
o, first, parts = 8, 0, 0
while o < len(b):
    tag, n = b[o:o + 4], struct.unpack('<I', b[o + 4:o + 8])[0]
    o += 12 + n
    if tag == b'SEGM' and not first:
        first = o
    parts += tag == b'PART'
print(len(b), first, parts)
PY
}
echo "| sequence | setting | one chunk per segment | progressive | cost | PART chunks |"
echo "|---|---|---|---|---|---|"
for seq in chickenCrossing pcow pdance horse-gallop; do
    for setting in "-b 32 -k 3" "" "-b 64 -k 5 --qb 13"; do
        # shellcheck disable=SC2086
        "$OUT/bin/dmcenc" "$SHARED/seq/$seq.pc2" --mesh "$SHARED/seq/$seq.obj" -o "$TMP/a.dmc" -q --reorder \
            --part-values none $setting
        # shellcheck disable=SC2086
        "$OUT/bin/dmcenc" "$SHARED/seq/$seq.pc2" --mesh "$SHARED/seq/$seq.obj" -o "$TMP/b.dmc" -q --reorder $setting
        set -- $(layout "$TMP/a.dmc") $(layout "$TMP/b.dmc")
        python3 -c "import sys; a, b, p = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]; \
print('| $seq | \`${setting:-defaults}\` | %d | %d | %+.2f%% | %s |' % (a, b, 100.0 * (b - a) / a, p))" "$1" "$4" "$6"
    done
done
echo
echo "| sequence | file | bytes | first preview after | share |"
echo "|---|---|---|---|---|"
for seq in chickenCrossing pcow pdance horse-gallop; do
    for order in "" "--reorder"; do
        # shellcheck disable=SC2086
        "$OUT/bin/dmcenc" "$SHARED/seq/$seq.pc2" --mesh "$SHARED/seq/$seq.obj" -o "$TMP/c.dmc" -q $order
        set -- $(layout "$TMP/c.dmc")
        python3 -c "import sys; n, f = int(sys.argv[1]), int(sys.argv[2]); \
print('| $seq | ${order:-defaults (order kept)} | %d | %d | %.1f%% |' % (n, f, 100.0 * f / n))" "$1" "$2"
    done
done
