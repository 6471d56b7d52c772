#!/bin/sh
# Runs every test suite and closes with one line "N passed, N failed".
# Each suite speaks TAP: the cmocka binaries (CMOCKA_MESSAGE_OUTPUT=TAP) and
# the shell suites in tests/cli. A suite that crashes or reports fewer
# results than it planned has the missing ones counted as failed, and one
# that reports more has the surplus counted as failed. With CI set, a
# skipped result is a failure unless the shared data is absent.
set -u
# dmc_encode's bytes depend on the BLAS thread count; the pinned figures need one count.
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 GOTO_NUM_THREADS=1
OUT=${OUT:-build/release}
SHARED=${DMC_SHARED_DATA:-../shared/data}
passed=0 failed=0 skipped=0
log=$(mktemp)
trap 'rm -f "$log"' EXIT

n_lines() { grep -E -c "$1" "$log" | tr -d ' '; }

count() { # count NAME, reading the suite's TAP from $log
    plan=$(sed -n 's/^1\.\.\([0-9]*\).*/\1/p' "$log" | head -n 1)
    skip=$(n_lines '^(not )?ok [0-9]+.*# SKIP')
    ok=$(( $(n_lines '^ok ') - $(n_lines '^ok [0-9]+.*# SKIP') ))
    bad=$(( $(n_lines '^not ok ') - $(n_lines '^not ok [0-9]+.*# SKIP') ))
    seen=$((ok + bad + skip))
    missing=0 extra=0
    if [ -z "$plan" ]; then missing=1
    elif [ "$seen" -lt "$plan" ]; then missing=$((plan - seen))
    elif [ "$seen" -gt "$plan" ]; then extra=$((seen - plan)); fi
    grep -E '^not ok ' "$log" | grep -v '# SKIP' | sed "s|^|  FAIL $1: |"
    if [ "$missing" -gt 0 ]; then
        echo "  FAIL $1: $missing result(s) missing (crash or early exit); last output:"
        tail -n 20 "$log" | sed 's/^/    | /'
    fi
    if [ "$extra" -gt 0 ]; then echo "  FAIL $1: $extra result(s) more than planned"; fi
    # in CI a skip hides a suite that should run, unless the data is not there at all
    if [ -n "${CI:-}" ] && [ -d "$SHARED" ] && [ "$skip" -gt 0 ]; then
        echo "  FAIL $1: $skip skipped in CI (the suite must run here)"
        grep -E '^(not )?ok [0-9]+.*# SKIP' "$log" | sed 's/^/    | /' | head -n 10
        bad=$((bad + skip)) skip=0
    fi
    grep -E '^#|^  ' "$log" | grep -v '^# ok' | sed 's/^/    /' | head -n 40
    passed=$((passed + ok))
    failed=$((failed + bad + missing + extra))
    skipped=$((skipped + skip))
    printf '%-24s %3d passed, %d failed, %d skipped\n' "$1" "$ok" "$((bad + missing + extra))" "$skip"
}

for t in "$OUT"/tests/test_*; do
    [ -x "$t" ] || continue
    CMOCKA_MESSAGE_OUTPUT=TAP "$t" > "$log" 2>&1
    count "$(basename "$t")"
done
for t in "$OUT"/fuzz/replay_*; do
    [ -x "$t" ] || continue
    target=${t##*/replay_}
    "$t" "tests/fuzz/corpus/$target" > "$log" 2>&1
    count "fuzz/$target"
done
for s in tests/cli/test_*.sh; do
    OUT=$OUT sh "$s" > "$log" 2>&1
    count "cli/$(basename "$s" .sh | sed s/^test_//)"
done
# The JS suites (tests/js: the wasm decoder, the npm package), node's runner in
# TAP, less the YAML of passing tests and the runner's own comment lines.
OUT=$OUT node --test --test-reporter=tap tests/js/*.test.mjs 2>&1 |
    awk '/^ *ok /{y=1; print; next} y && /^ *---$/{s=1; next} s{if (/^ *\.\.\.$/) {s=0; y=0}; next}
         /^# (Subtest:|tests|suites|pass|fail|cancelled|skipped|todo|duration_ms)( |$)/{next} {y=0; print}' > "$log"
count js
# The browser suite (tests/browser: the web player in headless chromium)
OUT=$OUT node --test --test-reporter=tap tests/browser/*.test.mjs 2>&1 |
    awk '/^ *ok /{y=1; print; next} y && /^ *---$/{s=1; next} s{if (/^ *\.\.\.$/) {s=0; y=0}; next}
         /^# (Subtest:|tests|suites|pass|fail|cancelled|skipped|todo|duration_ms)( |$)/{next} {y=0; print}' > "$log"
count browser
# the benchmark's tools (tests/bench/*.test.mjs: GLB generator, naive codec,
# vertex matching, RD interpolation, plots; gltfpack/Draco once make bench installed them)
node --test --test-reporter=tap tests/bench/*.test.mjs 2>&1 |
    awk '/^ *ok /{y=1; print; next} y && /^ *---$/{s=1; next} s{if (/^ *\.\.\.$/) {s=0; y=0}; next}
         /^# (Subtest:|tests|suites|pass|fail|cancelled|skipped|todo|duration_ms)( |$)/{next} {y=0; print}' > "$log"
count bench-tools

if [ "$skipped" -gt 0 ]; then
    echo "$skipped test(s) skipped: ../shared/data is missing or incomplete, or (browser tests) chromium or the npm packages are unavailable; the suite logs say which"
fi
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
