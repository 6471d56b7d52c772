# dmcenc --threads: the same bytes for any thread count (the encoder's
# threads share out independent work, the anchor trials among it;
# tests/unit/test_threads.c covers the library), and its usage errors.
. tests/cli/lib.sh
E=$BIN/dmcenc
C=$SHARED/seq/chickenCrossing
plan 6

grid_sequence "$TMP/seq"
expect "dmcenc --threads 0 is refused" 2 "--threads needs an integer 1..64" $E "$TMP/seq" -o "$TMP/x.dmc" --threads 0
expect "dmcenc --threads 65 is refused" 2 "--threads needs an integer 1..64" $E "$TMP/seq" -o "$TMP/x.dmc" --threads 65
if have_shared; then
    $E "$C.pc2" --mesh "$C.obj" -o "$TMP/t1.dmc" -q --threads 1
    $E "$C.pc2" --mesh "$C.obj" -o "$TMP/t2.dmc" -q --threads 2
    $E "$C.pc2" --mesh "$C.obj" -o "$TMP/t5.dmc" -q --threads 5 --mode coddyc
    $E "$C.pc2" --mesh "$C.obj" -o "$TMP/c1.dmc" -q --mode coddyc
    if [ -s "$TMP/t1.dmc" ] && cmp -s "$TMP/t1.dmc" "$TMP/t2.dmc"; then ok "chickenCrossing: --threads 2 gives the bytes of --threads 1"
    else not_ok "chickenCrossing: --threads 2 gives the bytes of --threads 1" "$(ls -l "$TMP"/t*.dmc)"; fi
    if [ -s "$TMP/c1.dmc" ] && cmp -s "$TMP/c1.dmc" "$TMP/t5.dmc"; then ok "chickenCrossing, Coddyc: --threads 5 gives the bytes of the default"
    else not_ok "chickenCrossing, Coddyc: --threads 5 gives the bytes of the default" "$(ls -l "$TMP"/*.dmc)"; fi
else
    skip_case "chickenCrossing: --threads 2 gives the bytes of --threads 1" "no shared data"
    skip_case "chickenCrossing, Coddyc: --threads 5 gives the bytes of the default" "no shared data"
fi
$E "$TMP/seq" -o "$TMP/g1.dmc" -q -b 8
$E "$TMP/seq" -o "$TMP/g3.dmc" -q -b 8 --threads 3
if [ -s "$TMP/g1.dmc" ] && cmp -s "$TMP/g1.dmc" "$TMP/g3.dmc"; then ok "an OBJ sequence: --threads 3 gives the default's bytes"
else not_ok "an OBJ sequence: --threads 3 gives the default's bytes" "$(ls -l "$TMP"/g*.dmc)"; fi
$E "$TMP/seq" -o "$TMP/a1.dmc" -q -b 8 --anchor-trials 3 --threads 1
$E "$TMP/seq" -o "$TMP/a3.dmc" -q -b 8 --anchor-trials 3 --threads 3
if [ -s "$TMP/a1.dmc" ] && cmp -s "$TMP/a1.dmc" "$TMP/a3.dmc"; then ok "an OBJ sequence, 3 anchor trials: --threads 3 gives the bytes of --threads 1"
else not_ok "an OBJ sequence, 3 anchor trials: --threads 3 gives the bytes of --threads 1" "$(ls -l "$TMP"/a*.dmc)"; fi
