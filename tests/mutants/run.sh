#!/bin/sh
# tests/mutants/run.sh [ID...] - the mutation check (`make mutants`).
#
# Each mutant of tests/mutants/mutants.txt (or only the IDs given) is one
# line of c/ changed in a scratch copy of the working tree; the copy is
# built and the test suites run on it, cheapest first, until one test
# fails: the mutant is then killed. A mutant no test notices survives. Exit
# status 0 only when every mutant is killed.
#
#   scratch copy   build/mutants/src (tracked and untracked, not ignored,
#                  files of the working tree; refreshed at each run, one
#                  copy for every mutant: the mutated file is put back after
#                  each, so only its object and the links rebuild)
#   its build      OUT=build/mut-$BUILD inside the copy: `make unit-tests js`
#                  with the flags of BUILD (release by default) and SANITIZE
#   results        build/mutants/results.md (markdown, for docs/TESTING.md),
#                  build/mutants/results.tsv, logs in build/mutants/logs/
#
# The suites are tests/run.sh's, one by one (each cmocka binary, fuzz
# replay, tests/cli script and node test file), in the order of their run
# time on the unmutated copy, measured first (the baseline; it must build,
# and a suite that fails there has those failures ignored for the mutants).
#
# The baseline is kept and reused by the next run while the tree, BUILD,
# SANITIZE and the suites are unchanged.
#
# Environment: FULL=1 runs every suite for every mutant (to see all the
# tests that kill it); SOURCE=head copies the last commit instead of the
# working tree (when the tree is half-edited), UNTRACKED=0 only its tracked
# files; BASELINE=1 reruns the baseline; JOBS (make -j); SUITE_TIMEOUT
# (seconds; default 4 x the suite's baseline time, at least 120: a suite
# that hangs counts as failed); BUILD, SANITIZE; DMC_SHARED_DATA (default
# ../shared/data of the repository); MUTANTS_DIR (default build/mutants).
set -u

ROOT=$(cd "$(dirname "$0")/../.." && pwd)
LIST=$ROOT/tests/mutants/mutants.txt
WORK=${MUTANTS_DIR:-$ROOT/build/mutants}
SRC=$WORK/src
LOGS=$WORK/logs
BUILD=${BUILD:-release}
SANITIZE=${SANITIZE:-0}
OUT=build/mut-$BUILD
[ "$SANITIZE" = 1 ] && OUT=$OUT-san
FULL=${FULL:-0}
UNTRACKED=${UNTRACKED:-1}
SOURCE=${SOURCE:-worktree}
JOBS=${JOBS:-$(nproc 2>/dev/null || echo 2)}
# as tests/run.sh: the pinned figures were measured with one BLAS thread
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 GOTO_NUM_THREADS=1
if [ -z "${DMC_SHARED_DATA:-}" ]; then
    DMC_SHARED_DATA=$(cd "$ROOT/.." && pwd)/shared/data
fi
export DMC_SHARED_DATA
unset CI # a skip is not a failure here: the baseline shows the skips

die() { echo "mutants: $*" >&2; exit 2; }
now() { date +%s; }
T0=$(now)

[ -r "$LIST" ] || die "no $LIST"
mkdir -p "$SRC" "$LOGS" || die "cannot create $WORK"
[ -d "$DMC_SHARED_DATA" ] || echo "mutants: warning: $DMC_SHARED_DATA is missing: the tests that need the shared data skip, and mutants only they would kill survive"

# ---- the mutant list ---------------------------------------------------------

# field ID KEY: the value of KEY in entry ID
field() {
    awk -v id="$1" -v key="$2" '
        /^#/ { next }
        /^[ \t]*$/ { cur = ""; next }
        substr($0, 1, 4) == "id: " { cur = substr($0, 5); next }
        cur == id && substr($0, 1, length(key) + 2) == key ": " { print substr($0, length(key) + 3); exit }
    ' "$LIST"
}

ALL_IDS=$(awk '/^id: /{ print substr($0, 5) }' "$LIST")
dups=$(echo "$ALL_IDS" | sort | uniq -d)
[ -z "$dups" ] || die "duplicate ids in $LIST: $dups"
if [ $# -gt 0 ]; then
    IDS="$*"
    for id in $IDS; do
        echo "$ALL_IDS" | grep -qx -- "$id" || die "no mutant '$id' in $LIST"
    done
else
    IDS=$ALL_IDS
fi
for id in $IDS; do
    for key in kind file from to side what; do
        [ -n "$(field "$id" "$key")" ] || die "mutant $id: no '$key:' line"
    done
done

# occurrences FILE TEXT: how many times TEXT occurs in FILE (literally, within lines)
occurrences() {
    FROM=$2 awk 'BEGIN { s = ENVIRON["FROM"] }
        { x = $0; while ((i = index(x, s)) > 0) { n++; x = substr(x, i + length(s)) } }
        END { print n + 0 }' "$1"
}

# apply FILE FROM TO: FROM, found exactly once, replaced by TO (literally)
apply() {
    FROM=$2 TO=$3 awk 'BEGIN { s = ENVIRON["FROM"]; r = ENVIRON["TO"] }
        { i = index($0, s); if (i > 0) $0 = substr($0, 1, i - 1) r substr($0, i + length(s)); print }' \
        "$1" > "$1.mutant" && mv "$1.mutant" "$1"
}

# ---- the scratch copy ----------------------------------------------------------

# FROM: the working tree, or (SOURCE=head) the last commit exported
FROM_DIR=$ROOT
case $SOURCE in
    worktree)
        if [ "$UNTRACKED" = 1 ]; then
            (cd "$ROOT" && git ls-files -z --cached --others --exclude-standard) > "$WORK/files.z" || die "git ls-files failed"
        else
            (cd "$ROOT" && git ls-files -z --cached) > "$WORK/files.z" || die "git ls-files failed"
        fi ;;
    head)
        FROM_DIR=$WORK/head
        rm -rf "$FROM_DIR" && mkdir -p "$FROM_DIR" || die "cannot create $FROM_DIR"
        git -C "$ROOT" archive HEAD | tar -x -C "$FROM_DIR" || die "git archive HEAD failed"
        git -C "$ROOT" ls-tree -r -z --name-only HEAD > "$WORK/files.z" || die "git ls-tree failed" ;;
    *) die "SOURCE must be worktree or head, not '$SOURCE'" ;;
esac
echo "mutants: refreshing the scratch copy $SRC from $( [ "$SOURCE" = head ] && echo "HEAD ($(git -C "$ROOT" rev-parse --short HEAD))" || echo "the working tree")"
# copy what differs (cp gives it a new mtime, so make rebuilds what depends on it)
(cd "$FROM_DIR" && xargs -0 sh -c '
    for f; do
        [ -f "$f" ] || continue
        cmp -s "$f" "$0/$f" 2>/dev/null && continue
        mkdir -p "$0/$(dirname "$f")" && cp "$f" "$0/$f" || exit 1
    done' "$SRC" < "$WORK/files.z") || die "copying the tree failed"
# drop what the tree no longer has (the copy's build/ stays)
tr '\0' '\n' < "$WORK/files.z" | sort > "$WORK/files.txt"
(cd "$SRC" && find . -path ./build -prune -o -type f -print | sed 's|^\./||' | sort) |
    comm -23 - "$WORK/files.txt" | while IFS= read -r f; do rm -f "$SRC/$f"; done
# the npm packages of the browser and glTF tests, shared with the tree's build/
mkdir -p "$SRC/build"
mkdir -p "$SRC/build/bench"
for d in node node-gltf bench/node; do
    [ -d "$ROOT/build/$d" ] && [ ! -e "$SRC/build/$d" ] && ln -s "$ROOT/build/$d" "$SRC/build/$d"
done
cd "$SRC" || die "no $SRC"

# every mutant applies exactly once, before anything is built
for id in $IDS; do
    f=$(field "$id" file)
    from=$(field "$id" from)
    n=0
    [ -f "$f" ] && n=$(occurrences "$f" "$from")
    if [ "$n" -ne 1 ]; then
        where=$(grep -rlF -- "$from" c 2>/dev/null | tr '\n' ' ')
        [ -f "$f" ] || die "mutant $id: no file $f (tests/mutants/mutants.txt; its 'from' text is now in: ${where:-no file of c/})"
        die "mutant $id: its 'from' text occurs $n times in $f, must be exactly once (tests/mutants/mutants.txt; files of c/ that have it: ${where:-none}): $from"
    fi
done

build() { # build LOG
    make -s --no-print-directory -j"$JOBS" OUT="$OUT" BUILD="$BUILD" SANITIZE="$SANITIZE" unit-tests js > "$1" 2>&1
}

# the object a source file compiles to (empty for headers)
object_of() {
    case $1 in
        *.c) echo "$OUT/obj/${1%.c}.o" ;;
        *.cpp) echo "$OUT/obj/${1%.cpp}.o" ;;
        *) echo "" ;;
    esac
}

# ---- the suites ----------------------------------------------------------------

list_suites() {
    # (built now from a source the tree has: no stale binary of a removed test)
    for t in "$OUT"/tests/test_*; do [ -x "$t" ] && [ -f "tests/unit/${t##*/}.c" ] && echo "unit/${t##*/}"; done
    for t in "$OUT"/fuzz/replay_*; do [ -x "$t" ] && [ -f "tests/fuzz/${t##*/replay_}.c" ] && echo "fuzz/${t##*/replay_}"; done
    for s in tests/cli/test_*.sh; do [ -f "$s" ] && echo "cli/$(basename "$s" .sh | sed s/^test_//)"; done
    for d in js browser bench; do
        for s in tests/$d/*.test.mjs; do [ -f "$s" ] && echo "$d/$(basename "$s" .test.mjs)"; done
    done
}

# node's TAP without the YAML of passing tests (as tests/run.sh)
node_tap() {
    awk '/^ *ok /{y=1; print; next} y && /^ *---$/{s=1; next} s{if (/^ *\.\.\.$/) {s=0; y=0}; next}
         /^# (Subtest:|tests|suites|pass|fail|cancelled|skipped|todo|duration_ms)( |$)/{next} {y=0; print}'
}

# run_suite NAME LOG LIMIT: runs it; writes its failures, one a line, to LOG.fail
run_suite() {
    name=$1 log=$2 limit=$3
    case $name in
        unit/*) CMOCKA_MESSAGE_OUTPUT=TAP timeout -k 10 "$limit" "$OUT/tests/${name#unit/}" > "$log" 2>&1 ;;
        fuzz/*) timeout -k 10 "$limit" "$OUT/fuzz/replay_${name#fuzz/}" "tests/fuzz/corpus/${name#fuzz/}" > "$log" 2>&1 ;;
        cli/*) OUT=$OUT timeout -k 10 "$limit" sh "tests/cli/test_${name#cli/}.sh" > "$log" 2>&1 ;;
        js/* | browser/* | bench/*)
            OUT=$OUT timeout -k 10 "$limit" node --test --test-reporter=tap "tests/${name%%/*}/${name#*/}.test.mjs" > "$log.raw" 2>&1
            rc=$?
            node_tap < "$log.raw" > "$log"
            rm -f "$log.raw"
            (exit $rc) ;;
    esac
    rc=$?
    {
        if [ "$rc" -eq 124 ] || [ "$rc" -eq 137 ]; then echo "(timeout after ${limit}s)"; fi
        grep -E '^not ok ' "$log" | grep -v '# SKIP' | sed 's/^not ok [0-9]* *-* *//'
        plan=$(sed -n 's/^1\.\.\([0-9]*\).*/\1/p' "$log" | head -n 1)
        seen=$(grep -E -c '^(not )?ok ' "$log")
        if [ -z "$plan" ]; then echo "(no TAP plan: crash or early exit, status $rc)"
        elif [ "$seen" -ne "$plan" ]; then echo "($seen of $plan results: crash or early exit, status $rc)"; fi
        if [ "$rc" -ne 0 ] && ! grep -q -E '^not ok ' "$log"; then echo "(exit status $rc)"; fi
    } | awk '!seen[$0]++' > "$log.fail"
    grep -E -c '^(not )?ok [0-9]+.*# SKIP' "$log" > "$log.skip"
}

# ---- the baseline --------------------------------------------------------------

B0=$(now)
echo "mutants: building the unmutated copy ($OUT, BUILD=$BUILD SANITIZE=$SANITIZE)"
build "$LOGS/baseline.build" || { tail -n 30 "$LOGS/baseline.build"; die "the unmutated copy does not build (see $LOGS/baseline.build)"; }
# the unmutated objects, to tell a mutant that compiles to the same code
find "$OUT/obj" -name '*.o' -exec cksum {} + > "$WORK/objects.cksum"
list_suites > "$WORK/suites.new"

run_baseline() {
    rm -f "$WORK/baseline.key"
    rm -rf "$LOGS/baseline"
    mkdir -p "$LOGS/baseline"
    mv "$WORK/suites.new" "$WORK/suites.txt"
    : > "$WORK/suites.tsv"
    echo "mutants: baseline: running the $(wc -l < "$WORK/suites.txt" | tr -d ' ') suites unmutated"
    while IFS= read -r s; do
        log=$LOGS/baseline/$(echo "$s" | tr / _)
        t=$(now)
        run_suite "$s" "$log" 3600
        printf '%s\t%s\n' "$(( $(now) - t ))" "$s" >> "$WORK/suites.tsv"
        if [ -s "$log.fail" ]; then
            echo "mutants: warning: $s fails unmutated (these failures are ignored below):"
            sed 's/^/    /' "$log.fail" | head -n 5
        fi
        if [ "$(cat "$log.skip")" -gt 0 ]; then echo "mutants: note: $s skips $(cat "$log.skip") test(s) unmutated"; fi
    done < "$WORK/suites.txt"
    echo "$key" > "$WORK/baseline.key"
}

# the baseline is reused while the tree, the flags and the suites are those it ran on
key=$( { echo "$BUILD $SANITIZE $DMC_SHARED_DATA"; xargs -0 cksum < "$WORK/files.z" 2>/dev/null; cat "$WORK/suites.new"; } | cksum)
if [ "${BASELINE:-auto}" != 1 ] && [ -f "$WORK/baseline.key" ] && [ "$(cat "$WORK/baseline.key")" = "$key" ] &&
   [ -f "$WORK/suites.tsv" ] && cmp -s "$WORK/suites.new" "$WORK/suites.txt"; then
    echo "mutants: baseline: the tree is unchanged since the last one ($(date -u -r "$WORK/baseline.key" '+%Y-%m-%d %H:%M UTC')): reused (BASELINE=1 reruns it)"
    rm -f "$WORK/suites.new"
else
    run_baseline
fi
base_failing=0
for f in "$LOGS"/baseline/*.fail; do [ -s "$f" ] && base_failing=$((base_failing + 1)); done
# cheapest first (stable: run.sh's order among equals)
ORDER=$(awk -F '\t' '{ printf "%d\t%06d\t%s\n", $1, NR, $2 }' "$WORK/suites.tsv" | sort -n -k1,1 -k2,2 | cut -f 3)
BASELINE_TIME=$(( $(now) - B0 ))
echo "mutants: baseline done in ${BASELINE_TIME}s"

baseline_time() { awk -F '\t' -v s="$1" '$2 == s { print $1 }' "$WORK/suites.tsv"; }

# ---- the mutants ---------------------------------------------------------------

RESULTS=$WORK/results.tsv
printf 'id\tkind\tfile\tside\tresult\tkilled_by\tseconds\n' > "$RESULTS"
restore_file="" orig=$WORK/original
restore() {
    if [ -n "$restore_file" ]; then
        cp "$orig" "$restore_file" && touch "$restore_file"
        restore_file=""
    fi
}
trap 'restore; exit 130' INT TERM HUP

survivors=0
for id in $IDS; do
    m0=$(now)
    f=$(field "$id" file)
    obj=$(object_of "$f")
    before=""
    [ -n "$obj" ] && before=$(awk -v o="$obj" '$3 == o { print $1, $2 }' "$WORK/objects.cksum")
    cp "$f" "$orig" || die "cannot save $f"
    restore_file=$f
    apply "$f" "$(field "$id" from)" "$(field "$id" to)"
    if cmp -s "$f" "$orig"; then restore; die "mutant $id: applying it changed nothing"; fi
    mlog=$LOGS/$id
    rm -rf "$mlog"
    mkdir -p "$mlog"
    diff -u "$orig" "$f" > "$mlog/diff" 2>&1
    result="" by=""
    if ! build "$mlog/build"; then
        result="not killed: does not build"
    elif [ -n "$before" ] && [ "$(cksum < "$obj")" = "$before" ]; then # cksum < FILE: "CRC SIZE"
        result="not killed: equivalent (object unchanged)"
    else
        for s in $ORDER; do
            bt=$(baseline_time "$s")
            limit=${SUITE_TIMEOUT:-$(( 4 * bt > 120 ? 4 * bt : 120 ))}
            log=$mlog/$(echo "$s" | tr / _)
            run_suite "$s" "$log" "$limit"
            base=$LOGS/baseline/$(echo "$s" | tr / _).fail
            new=$(awk 'FILENAME == ARGV[1] { b[$0] = 1; next } !($0 in b)' "$base" "$log.fail")
            if [ -n "$new" ]; then
                tests=$(echo "$new" | head -n 3 | awk '{ printf "%s%s", (NR > 1 ? "; " : ""), $0 }')
                more=$(( $(echo "$new" | wc -l) - 3 ))
                [ "$more" -gt 0 ] && tests="$tests; +$more more"
                by="$by${by:+ || }$s: $tests"
                result=killed
                [ "$FULL" = 1 ] || break
            fi
        done
        [ -n "$result" ] || result="SURVIVED"
    fi
    restore
    [ "$result" = killed ] || survivors=$((survivors + 1))
    secs=$(( $(now) - m0 ))
    printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$id" "$(field "$id" kind)" "$f" "$(field "$id" side)" "$result" "$by" "$secs" >> "$RESULTS"
    printf '%-20s %-8s %4ss  %s\n' "$id" "$(echo "$result" | cut -c 1-8)" "$secs" "${by:-$result}" | cut -c 1-200
done
trap - INT TERM HUP

# ---- the report ----------------------------------------------------------------

TOTAL=$(( $(now) - T0 ))
n_all=$(echo "$IDS" | wc -w | tr -d ' ')
killed=$((n_all - survivors))
md() { sed 's/|/\\|/g'; } # a table cell
{
    echo "Mutants of tests/mutants/mutants.txt, \`tests/mutants/run.sh${*:+ $*}\`$( [ "$FULL" = 1 ] && echo " with FULL=1"), $(date -u '+%Y-%m-%d %H:%M UTC'), BUILD=$BUILD: **$killed of $n_all killed** in ${TOTAL}s (baseline ${BASELINE_TIME}s)."
    if [ "$base_failing" -gt 0 ]; then echo; echo "$base_failing suite(s) failed unmutated; their failures were ignored (see build/mutants/logs/baseline)."; fi
    echo
    echo "| id | kind | file | change | side |"
    echo "|---|---|---|---|---|"
    for id in $IDS; do
        printf '| %s | %s | `%s` | `%s` &rarr; `%s` | %s |\n' "$id" "$(field "$id" kind | md)" "$(field "$id" file)" \
            "$(field "$id" from | md)" "$(field "$id" to | md)" "$(field "$id" side)"
    done
    echo
    echo "| id | what it breaks | result | killed by (suite: first failing tests) | s |"
    echo "|---|---|---|---|---|"
    tail -n +2 "$RESULTS" | while IFS="$(printf '\t')" read -r id kind file side result by secs; do
        printf '| %s | %s | %s | %s | %s |\n' "$id" "$(field "$id" what | md)" "$result" "$(echo "$by" | md)" "$secs"
    done
} > "$WORK/results.md"

echo
printf '%-20s %-10s %s\n' id result "killed by (suite: first failing tests)"
tail -n +2 "$RESULTS" | while IFS="$(printf '\t')" read -r id kind file side result by secs; do
    printf '%-20s %-10s %s\n' "$id" "$(echo "$result" | cut -c 1-10)" "${by:-$result}" | cut -c 1-220
done
echo
echo "mutants: $killed of $n_all killed, $survivors not; ${TOTAL}s in all (baseline ${BASELINE_TIME}s); $WORK/results.md"
[ "$survivors" -eq 0 ]
