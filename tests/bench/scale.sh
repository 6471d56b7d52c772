#!/bin/sh
# make bench-scale: issue 23's table. pdance midpoint-subdivided 0..LEVELS
# times (tests/bench/subdivide), each encoded at the default settings and
# decoded, one dmcenc / dmcdec run each: user + system seconds, wall
# seconds and peak RSS (GNU time), bytes, bpfv and STED (dmcmetric).
#   OUT=build/release sh tests/bench/scale.sh [LEVELS [ENCODER FLAGS...]]
# LEVELS defaults to 2 (up to 113k vertices; 3 adds 452k: about 10 minutes
# and 3.5 GB). The flags go to every dmcenc, e.g. --patch-vertices none for
# the one-solve figures, or --threads 2.
set -eu
OUT=${OUT:-build/release}
LEVELS=${1:-2}
[ $# -gt 0 ] && shift
SHARED=${DMC_SHARED_DATA:-../shared/data}
TIME=/usr/bin/time
if [ ! -r "$SHARED/seq/pdance.pc2" ]; then
    echo "bench-scale: $SHARED/seq not found" >&2
    exit 1
fi
if ! $TIME -f %M true > /dev/null 2>&1; then
    echo "bench-scale: needs GNU time (/usr/bin/time, Debian package time)" >&2
    exit 1
fi
TMP=${SCALE_TMP:-$(mktemp -d /tmp/dmc-scale-XXXXXX)}
mkdir -p "$TMP"
export OPENBLAS_NUM_THREADS=1
echo "encoder flags: ${*:-(defaults)}; OPENBLAS_NUM_THREADS=1"
echo
echo "| vertices | frames | encode user + sys s / wall s / peak RSS | decode user + sys s / wall s / peak RSS | decode us a vertex (user + sys) | bytes | bpfv | STED |"
echo "|---|---|---|---|---|---|---|---|"
level=0
while [ "$level" -le "$LEVELS" ]; do
    if [ "$level" = 0 ]; then
        pc2=$SHARED/seq/pdance.pc2 obj=$SHARED/seq/pdance.obj
    else
        pc2=$TMP/sub$level.pc2 obj=$TMP/sub$level.obj
        [ -r "$pc2" ] || "$OUT/bench/subdivide" "$SHARED/seq/pdance.pc2" "$SHARED/seq/pdance.obj" "$level" "$pc2" "$obj" > /dev/null
    fi
    $TIME -f "%U %S %e %M" -o "$TMP/enc.t" "$OUT/bin/dmcenc" "$pc2" --mesh "$obj" -o "$TMP/x.dmc" -q "$@"
    $TIME -f "%U %S %e %M" -o "$TMP/dec.t" "$OUT/bin/dmcdec" "$TMP/x.dmc" -o "$TMP/x.pc2" -q
    sted=$("$OUT/bin/dmcmetric" "$pc2" "$TMP/x.pc2" --mesh "$obj" --json | sed -n 's/.*"sted": *\([0-9.e+-]*\).*/\1/p')
    rm -f "$TMP/x.pc2"
    bytes=$(wc -c < "$TMP/x.dmc")
    awk -v e="$(cat "$TMP/enc.t")" -v d="$(cat "$TMP/dec.t")" -v b="$bytes" -v s="$sted" -v pc2="$pc2" '
        function mb(kb) { return kb >= 1048576 ? sprintf("%.2f GB", kb / 1048576) : sprintf("%.0f MB", kb / 1024) }
        BEGIN {
            split(e, E, " "); split(d, D, " ");
            cmd = "od -An -tu4 -j16 -N4 \"" pc2 "\""; cmd | getline V; close(cmd);
            cmd = "od -An -tu4 -j28 -N4 \"" pc2 "\""; cmd | getline F; close(cmd);
            V += 0; F += 0;
            printf "| %d | %d | %.1f + %.1f / %.0f / %s | %.2f + %.2f / %.1f / %s | %.1f | %d | %.4f | %.5f |\n",
                V, F, E[1], E[2], E[3], mb(E[4]), D[1], D[2], D[3], mb(D[4]), (D[1] + D[2]) * 1e6 / V, b, b * 8 / (V * F), s
        }'
    level=$((level + 1))
done
[ -n "${SCALE_TMP:-}" ] || rm -rf "$TMP"
