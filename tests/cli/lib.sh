# Helpers for the CLI test suites: each case prints one TAP line.
# Usage in a suite: . tests/cli/lib.sh; plan N; expect ...; done_testing
OUT=${OUT:-build/release}
BIN=$OUT/bin
TOOLS=$OUT/tests
SHARED=${DMC_SHARED_DATA:-../shared/data}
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
