# dmcenc --mode famc: a FAMC file through dmcdec and dmcmetric (its bytes
# and STED pinned: the FAMC encoder uses no BLAS and no threads), the
# report's FAMC fields, and the usage errors of its options.
. tests/cli/lib.sh
E=$BIN/dmcenc D=$BIN/dmcdec M=$BIN/dmcmetric
P=$SHARED/seq/pdance
plan 9

grid_sequence "$TMP/seq"
expect "--famc-residual 65 is refused" 2 "FAMC step exponents need a number -64..64" \
    $E "$TMP/seq" -o "$TMP/x.dmc" --mode famc --famc-residual 65
expect "--famc-threshold -1 is refused" 2 "--famc-threshold needs a number >= 0" \
    $E "$TMP/seq" -o "$TMP/x.dmc" --mode famc --famc-threshold -1
expect "--mode foo names the three modes" 2 "--mode needs laplacian, coddyc or famc" $E "$TMP/seq" -o "$TMP/x.dmc" --mode foo
expect "--fix k is not a FAMC parameter" 1 "are not parameters of FAMC mode" \
    $E "$TMP/seq" -o "$TMP/x.dmc" --mode famc --sted 0.02 --fix k --no-progress
expect_number "an OBJ sequence in FAMC mode: one cluster (a smooth bend) in the JSON report" 0 '"clusters": ([0-9]+)' 1 1 \
    $E "$TMP/seq" -o "$TMP/g.dmc" --mode famc --json
if have_shared; then
    $E "$P.pc2" --mesh "$P.obj" -o "$TMP/p.dmc" -q --mode famc
    expect_number "pdance, FAMC defaults: 302077 bytes" 0 '^([0-9]+) bytes' 302077 302077 sh -c "wc -c < '$TMP/p.dmc' | tr -d ' ' | sed 's/$/ bytes/'"
    expect "dmcdec writes the input order" 0 "input order" $D "$TMP/p.dmc" -o "$TMP/p.pc2"
    expect_number "pdance, FAMC defaults: STED 0.0179910" 0 '^STED +([0-9.]+)' 0.0179910 0.0179911 \
        $M "$P.pc2" "$TMP/p.pc2" --mesh "$P.obj"
    expect_number "FAMC's report: the first segment's clusters" 0 'FAMC: ([0-9]+) clusters' 91 91 \
        $E "$P.pc2" --mesh "$P.obj" -o "$TMP/p2.dmc" --mode famc --famc-residual 3.5
else
    for c in "pdance, FAMC defaults: 302077 bytes" "dmcdec writes the input order" "pdance, FAMC defaults: STED 0.0179910" \
             "FAMC's report: the first segment's clusters"; do skip_case "$c" "no shared data"; done
fi
