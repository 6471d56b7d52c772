# Helpers for the CLI test suites: each case prints one TAP line.
# Usage in a suite: . tests/cli/lib.sh; plan N; then expect, expect_number, ...
OUT=${OUT:-build/release}
BIN=$OUT/bin
TOOLS=$OUT/tests
SHARED=${DMC_SHARED_DATA:-../shared/data}
# as tests/run.sh: the pinned figures were measured with one BLAS thread
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 GOTO_NUM_THREADS=1
TMP=$(mktemp -d /tmp/dmc-cli-XXXXXX)
trap 'rm -rf "$TMP"' EXIT
n=0

plan() { echo "1..$1"; }

ok() { n=$((n + 1)); echo "ok $n - $1"; }
not_ok() { n=$((n + 1)); echo "not ok $n - $1"; shift; for l in "$@"; do echo "#   $l"; done; }
skip_case() { n=$((n + 1)); echo "ok $n - $1 # SKIP $2"; }

have_shared() { [ -r "$SHARED/seq/chickenCrossing.pc2" ]; }

# expect NAME CODE PATTERN CMD...: runs CMD, checks the exit code and that
# stdout+stderr match the extended regex PATTERN (empty: no check).
expect() {
    name=$1 code=$2 pattern=$3
    shift 3
    "$@" > "$TMP/out" 2>&1
    rc=$?
    if [ "$rc" -ne "$code" ]; then
        not_ok "$name" "exit code $rc, expected $code: $*" "$(head -c 400 "$TMP/out")"
    elif [ -n "$pattern" ] && ! grep -E -q -- "$pattern" "$TMP/out"; then
        not_ok "$name" "output does not match /$pattern/: $*" "$(head -c 400 "$TMP/out")"
    else
        ok "$name"
    fi
}

# number REGEX FILE: the first group of the first match of the Python
# regular expression REGEX in FILE (multiline: ^ and $ match at lines), or "".
number() {
    python3 -c 'import re, sys
m = re.search(sys.argv[1], open(sys.argv[2], errors="replace").read(), re.M)
print(m.group(1) if m else "")' "$1" "$2"
}

# in_range X LO HI: X is a decimal number and LO <= X <= HI
in_range() {
    awk -v x="$1" -v lo="$2" -v hi="$3" 'BEGIN {
        exit !(x ~ /^[-+]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?$/ && x + 0 >= lo + 0 && x + 0 <= hi + 0) }'
}

# check_number NAME REGEX LO HI: the number REGEX captures in the last
# command's output ($TMP/out) lies in [LO, HI].
check_number() {
    _x=$(number "$2" "$TMP/out")
    if [ -z "$_x" ]; then
        not_ok "$1" "output does not match /$2/" "$(head -c 400 "$TMP/out")"
    elif in_range "$_x" "$3" "$4"; then
        ok "$1"
    else
        not_ok "$1" "$_x is outside [$3, $4] (/$2/)" "$(head -c 400 "$TMP/out")"
    fi
}

# expect_number NAME CODE REGEX LO HI CMD...: runs CMD, checks the exit code,
# then that the number REGEX's one group captures in stdout+stderr lies in [LO, HI].
expect_number() {
    _name=$1 _code=$2 _re=$3 _lo=$4 _hi=$5
    shift 5
    "$@" > "$TMP/out" 2>&1
    _rc=$?
    if [ "$_rc" -ne "$_code" ]; then
        not_ok "$_name" "exit code $_rc, expected $_code: $*" "$(head -c 400 "$TMP/out")"
    else
        check_number "$_name" "$_re" "$_lo" "$_hi"
    fi
}

# grid_sequence DIR: a small OBJ sequence in DIR, a 6 x 5 grid bending over
# 12 frames (frame_01.obj .. frame_12.obj, quads)
grid_sequence() {
    mkdir -p "$1"
    python3 - "$1" <<'PY'
import math, sys
d = sys.argv[1]
for f in range(12):
    with open("%s/frame_%02d.obj" % (d, f + 1), "w") as o:
        for j in range(5):
            for i in range(6):
                o.write("v %.6f %.6f %.6f\n" % (i * 0.2, j * 0.2, 0.1 * math.sin(0.6 * i + 0.3 * f)))
        for j in range(4):
            for i in range(5):
                a = j * 6 + i + 1
                o.write("f %d %d %d %d\n" % (a, a + 1, a + 7, a + 6))
PY
}
