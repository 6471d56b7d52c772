# dmcenc and dmcdec: usage, exit codes, messages, round trips through files
# and pipes, determinism.
. tests/cli/lib.sh
E=$BIN/dmcenc
D=$BIN/dmcdec
M=$BIN/dmcmetric
C=$SHARED/seq/chickenCrossing
plan 47

# a small OBJ sequence: a 6 x 5 grid bending over 12 frames
grid_sequence "$TMP/seq"

expect "dmcenc --help" 0 "^usage: dmcenc" $E --help
expect "dmcdec --help" 0 "^usage: dmcdec" $D --help
expect "dmcenc without arguments" 2 "no input" $E
expect "dmcenc without -o" 2 "no output" $E "$TMP/seq"
expect "dmcenc unknown option" 2 "unknown option: --fast" $E "$TMP/seq" -o "$TMP/x.dmc" --fast
expect "dmcenc bad -k" 2 "-k needs a number" $E "$TMP/seq" -o "$TMP/x.dmc" -k 99
expect "dmcenc bad -b" 2 "-b needs an integer" $E "$TMP/seq" -o "$TMP/x.dmc" -b -3
# Figures at fixed parameters are pinned to 0.5% of the value measured with
# one BLAS thread (tests/run.sh sets it); they were byte-exact there.
expect_number "dmcenc an OBJ sequence: its size" 0 ': ([0-9]+) bytes, ' 481 485 \
    $E "$TMP/seq" -o "$TMP/s.dmc" -b 8 -k 8 --keep-order -v # 483 (490 before PERM scheme 1)
if [ "$(wc -c < "$TMP/s.dmc")" -eq "$(number ': ([0-9]+) bytes, ' "$TMP/out")" ]; then ok "the file has the size reported"; else not_ok "the file has the size reported" "$(ls -l "$TMP/s.dmc")"; fi
check_number "-v reports the STED" '^  STED ([0-9.]+), KG' 0.000622 0.000628 # 0.000625
check_number "-v reports the KG" ', KG ([0-9.]+) ' 0.131986 0.133312 # 0.132649
expect "dmcdec to PC2" 0 ": 30 vertices x 12 frames, 40 triangles, input order$" $D "$TMP/s.dmc" -o "$TMP/s.pc2"
expect_number "dmcmetric agrees with -v" 0 '^STED +([0-9.e-]+)$' 0.0006215 0.0006277 $M "$TMP/seq" "$TMP/s.pc2" # 0.000624623528154
cat "$TMP/s.dmc" | $D - -o "$TMP/s2.pc2" -q
if cmp -s "$TMP/s.pc2" "$TMP/s2.pc2"; then ok "dmcdec from standard input gives the same file"; else not_ok "dmcdec from standard input gives the same file"; fi
expect "dmcdec --frames to an OBJ pattern" 0 ": 30 vertices x 4 frames, 40 triangles, input order$" $D "$TMP/s.dmc" -o "$TMP/out_%02d.obj" --frames 3:7
if [ -f "$TMP/out_00.obj" ] && [ -f "$TMP/out_03.obj" ] && [ ! -f "$TMP/out_04.obj" ]; then ok "four OBJ frames written"; else not_ok "four OBJ frames written" "$(ls "$TMP")"; fi
# An optimised answer lies within the target's tolerance (0.5%) above it and
# not far below. 0.003 gives 0.00295 (-1.7%); at 0.01 this grid's staircase
# of rates gives 0.00642 (-36%), so that target tests nothing.
expect_number "--sted 0.003 answers within its tolerance" 0 '^optimised for STED = 0\.003: .* bpfv, STED ([0-9.]+) ' 0.00285 0.003015 \
    $E "$TMP/seq" -o "$TMP/o.dmc" --sted 0.003 --no-progress -v # 0.00295
check_number "-v: the file written has the answer's STED" '^  STED ([0-9.]+), KG' 0.00285 0.003015 # 0.002950
answer=$(number '-> ([0-9.]+) bpfv' "$TMP/out")
if [ -n "$answer" ] && [ "$answer" = "$(number ': [0-9]+ bytes, ([0-9.]+) bpfv' "$TMP/out")" ]; then
    ok "the file written has the answer's rate"
else
    not_ok "the file written has the answer's rate" "$(head -c 400 "$TMP/out")"
fi
expect_number "--mode coddyc: its size" 0 ': ([0-9]+) bytes, ' 387 389 \
    $E "$TMP/seq" -o "$TMP/c.dmc" --mode coddyc -b 8 -k 8 --keep-order -v # 388 (395 before)
check_number "--mode coddyc: its STED" '^  STED ([0-9.]+), KG' 0.000558 0.000564 # 0.000561
check_number "--mode coddyc: its KG" ', KG ([0-9.]+) ' 0.040555 0.040963 # 0.040759
$E "$TMP/seq" --rd-curve 8:12:4 --modes laplacian,coddyc --csv "$TMP/rd.csv" --no-progress > /dev/null 2>&1
# each point meets its rate (bpfv <= target within 0.5%); here they are
# 7.9556, 10.8667 (laplacian) and 7.9556, 9.7556 (coddyc) for 8 and 12
if [ "$(wc -l < "$TMP/rd.csv")" -eq 5 ] && grep -q "^coddyc,sted,12," "$TMP/rd.csv" && head -n 1 "$TMP/rd.csv" | grep -q "^mode,metric,target_bpfv,bpfv,distortion" &&
   awk -F, 'NR > 1 { n++; if (!($4 + 0 > 0 && $4 + 0 <= $3 * 1.005 && $10 == 1)) bad = 1 } END { exit bad || n != 4 }' "$TMP/rd.csv"; then
    ok "--rd-curve writes one optimised point per rate and mode"
else
    not_ok "--rd-curve writes one optimised point per rate and mode" "$(cat "$TMP/rd.csv" 2>&1)"
fi
expect "--rd-curve needs A:B:STEP" 2 "--rd-curve needs A:B:STEP" $E "$TMP/seq" --rd-curve 3:1:1
expect "--mode needs a known mode" 2 "--mode needs laplacian, coddyc or famc" $E "$TMP/seq" -o "$TMP/c.dmc" --mode fast
expect_number "--geometry-columns auto: its size" 0 ': ([0-9]+) bytes, ' 458 462 $E "$TMP/seq" -o "$TMP/g.dmc" -b 8 -k 8 --geometry-columns auto --reorder # 460
expect "--geometry-columns needs auto or a count" 2 "--geometry-columns needs auto or an integer" $E "$TMP/seq" -o "$TMP/g.dmc" --geometry-columns some
expect "dmcdec bad --frames" 2 "^dmcdec: --frames 5:5: needs A < B" $D "$TMP/s.dmc" -o "$TMP/y.pc2" --frames 5:5
expect "dmcdec unknown output format" 2 "cannot tell the output format" $D "$TMP/s.dmc" -o "$TMP/y.xyz"
head -c 200 "$TMP/s.dmc" > "$TMP/cut.dmc"
expect "dmcdec a truncated file" 1 "cut.dmc: the file ends early" $D "$TMP/cut.dmc" -o "$TMP/y.pc2"
if [ -f "$TMP/y.pc2" ]; then not_ok "nothing written on failure"; else ok "nothing written on failure"; fi
python3 -c 'import sys; b=bytearray(open(sys.argv[1],"rb").read()); b[100]^=4; open(sys.argv[2],"wb").write(b)' "$TMP/s.dmc" "$TMP/bad.dmc"
expect "dmcdec a corrupted file" 1 "CRC mismatch" $D "$TMP/bad.dmc" -o "$TMP/y.pc2"
expect "dmcdec a file that is not .dmc" 1 "not a .dmc file" $D "$TMP/seq/frame_01.obj" -o "$TMP/y.pc2"

if ! have_shared; then
    for c in mesh-needed chicken-size chicken-perm chicken-sted determinism pipes nan same-file no-directory obj-report parallel-runs max-memory-refused max-memory-nothing-written max-memory-enough; do
        skip_case "$c" "no ../shared/data"
    done
    exit 0
fi
expect "a point cache needs --mesh" 2 "give them with --mesh" $E "$C.pc2" -o "$TMP/c.dmc"
# the CLI's defaults keep the input's vertex order: 91087 bytes of codec
# (BENCHMARKS' figure, --reorder) and a 1874-byte PERM chunk
expect_number "chickenCrossing at the defaults: its size" 0 ': ([0-9]+) bytes, ' 92496 93426 \
    $E "$C.pc2" --mesh "$C.obj" -o "$TMP/c.dmc" -v # 92961
check_number "chickenCrossing at the defaults: its stored order" 'permutation ([0-9]+) B' 1875 1875
check_number "chickenCrossing at the defaults: its STED" '^  STED ([0-9.]+), KG' 0.014917 0.015067 # 0.014992
$E "$C.pc2" --mesh "$C.obj" -o "$TMP/c2.dmc" -q
if cmp -s "$TMP/c.dmc" "$TMP/c2.dmc"; then ok "the same input gives the same bytes"; else not_ok "the same input gives the same bytes"; fi
cat "$C.pc2" | $E - --mesh "$C.obj" -o - -q > "$TMP/c3.dmc"
if cmp -s "$TMP/c.dmc" "$TMP/c3.dmc"; then ok "stdin to stdout gives the same bytes"; else not_ok "stdin to stdout gives the same bytes" "$(ls -l "$TMP"/c*.dmc)"; fi
python3 -c 'import struct,sys; b=bytearray(open(sys.argv[1],"rb").read()); b[32+12*17:32+12*17+4]=struct.pack("<f", float("nan")); open(sys.argv[2],"wb").write(b)' "$C.pc2" "$TMP/nan.pc2"
expect "NaN input is refused with its place" 1 "frame 0, vertex 17: x coordinate is NaN" $E "$TMP/nan.pc2" --mesh "$C.obj" -o "$TMP/n.dmc"
# the output may not replace an input, and a bad directory is found before
# the encode (a --sted search takes minutes on chickenCrossing)
expect "-o the input is refused, naming both" 2 "^dmcenc: -o $C\.pc2 is the same file as the input $C\.pc2 \(it would be overwritten\)$" \
    $E "$C.pc2" --mesh "$C.obj" -o "$C.pc2"
expect "a missing output directory is found before the encode" 1 "^dmcenc: -o $TMP/none/c\.dmc: the directory $TMP/none does not exist$" \
    $E "$C.pc2" --mesh "$C.obj" -o "$TMP/none/c.dmc" --sted 0.01 --no-progress
expect "an .obj output says it holds frame 0 of 400 and the order" 0 \
    "^$TMP/one\.obj: frame 0 of 400 \(an \.obj holds one frame; use $TMP/one_%04d\.obj for all\), 3030 vertices, [0-9]+ triangles, input order$" \
    $D "$TMP/c.dmc" -o "$TMP/one.obj"
# runs writing one output at once: each writes its own partial file
$D "$TMP/c.dmc" -o "$TMP/ref.pc2" -q
for r in 1 2 3 4; do ($D "$TMP/c.dmc" -o "$TMP/par.pc2" -q; echo $? > "$TMP/par$r.rc") & done
wait
if [ "$(cat "$TMP"/par?.rc | tr -d '\n')" = 0000 ] && cmp -s "$TMP/ref.pc2" "$TMP/par.pc2" &&
   [ -z "$(find "$TMP" -name '*partial*')" ]; then
    ok "four dmcdec runs to one output all succeed, with the right bytes"
else
    not_ok "four dmcdec runs to one output all succeed, with the right bytes" "$(cat "$TMP"/par?.rc | tr '\n' ' ')" "$(find "$TMP" -name '*partial*')"
fi
# the decoder's memory cap: chickenCrossing's decode holds 4.1 MB at its
# peak (6.3 MB before the basis vectors came in chunks, decoded as they arrive)
expect "--max-memory below what the file needs is refused, naming the limit" 1 \
    "^dmcdec: $TMP/c\.dmc: the file needs more than the memory limit of 3145728 bytes \(cholesky: out of memory \(n = 3030\)\)$" \
    $D "$TMP/c.dmc" -o "$TMP/capped.pc2" --max-memory 3
if [ -e "$TMP/capped.pc2" ] || [ -n "$(find "$TMP" -name '*partial*')" ]; then
    not_ok "nothing is written when the cap refuses the file"
else
    ok "nothing is written when the cap refuses the file"
fi
$D "$TMP/c.dmc" -o "$TMP/capped.pc2" --max-memory 5 -q
if cmp -s "$TMP/ref.pc2" "$TMP/capped.pc2"; then ok "--max-memory 5 decodes chickenCrossing to the same bytes"; else not_ok "--max-memory 5 decodes chickenCrossing to the same bytes"; fi
