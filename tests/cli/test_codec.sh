# dmcenc and dmcdec: usage, exit codes, messages, round trips through files
# and pipes, determinism.
. tests/cli/lib.sh
E=$BIN/dmcenc
D=$BIN/dmcdec
M=$BIN/dmcmetric
C=$SHARED/seq/chickenCrossing
plan 30

# a small OBJ sequence: a 6 x 5 grid bending over 12 frames
mkdir -p "$TMP/seq"
python3 - "$TMP/seq" <<'PY'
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

expect "dmcenc --help" 0 "^usage: dmcenc" $E --help
expect "dmcdec --help" 0 "^usage: dmcdec" $D --help
expect "dmcenc without arguments" 2 "no input" $E
expect "dmcenc without -o" 2 "no output" $E "$TMP/seq"
expect "dmcenc unknown option" 2 "unknown option: --fast" $E "$TMP/seq" -o "$TMP/x.dmc" --fast
expect "dmcenc bad -k" 2 "-k needs a number" $E "$TMP/seq" -o "$TMP/x.dmc" -k 99
expect "dmcenc bad -b" 2 "-b needs an integer" $E "$TMP/seq" -o "$TMP/x.dmc" -b -3
expect "dmcenc an OBJ sequence" 0 "bpfv" $E "$TMP/seq" -o "$TMP/s.dmc" -b 8 -k 8 --keep-order -v
expect "-v reports STED and KG" 0 "STED [0-9.]+, KG" $E "$TMP/seq" -o "$TMP/s.dmc" -b 8 -k 8 --keep-order -v
expect "dmcdec to PC2" 0 "30 vertices x 12 frames" $D "$TMP/s.dmc" -o "$TMP/s.pc2"
expect "the round trip measures small" 0 "^STED +0\.00" $M "$TMP/seq" "$TMP/s.pc2"
cat "$TMP/s.dmc" | $D - -o "$TMP/s2.pc2" -q
if cmp -s "$TMP/s.pc2" "$TMP/s2.pc2"; then ok "dmcdec from standard input gives the same file"; else not_ok "dmcdec from standard input gives the same file"; fi
expect "dmcdec --frames to an OBJ pattern" 0 "x 4 frames" $D "$TMP/s.dmc" -o "$TMP/out_%02d.obj" --frames 3:7
if [ -f "$TMP/out_00.obj" ] && [ -f "$TMP/out_03.obj" ] && [ ! -f "$TMP/out_04.obj" ]; then ok "four OBJ frames written"; else not_ok "four OBJ frames written" "$(ls "$TMP")"; fi
expect "--sted finds a configuration for the target" 0 "optimised for STED = 0.01: .* STED 0\.0(0|1)" $E "$TMP/seq" -o "$TMP/o.dmc" --sted 0.01 --no-progress
expect "--mode coddyc round trip" 0 "STED [0-9.]+, KG" $E "$TMP/seq" -o "$TMP/c.dmc" --mode coddyc -b 8 -k 8 --keep-order -v
$E "$TMP/seq" --rd-curve 8:12:4 --modes laplacian,coddyc --csv "$TMP/rd.csv" --no-progress > /dev/null 2>&1
if [ "$(wc -l < "$TMP/rd.csv")" -eq 5 ] && grep -q "^coddyc,sted,12," "$TMP/rd.csv" && head -n 1 "$TMP/rd.csv" | grep -q "^mode,metric,target_bpfv,bpfv,distortion"; then
    ok "--rd-curve writes one optimised point per rate and mode"
else
    not_ok "--rd-curve writes one optimised point per rate and mode" "$(cat "$TMP/rd.csv" 2>&1)"
fi
expect "--rd-curve needs A:B:STEP" 2 "--rd-curve needs A:B:STEP" $E "$TMP/seq" --rd-curve 3:1:1
expect "--mode needs a known mode" 2 "--mode needs laplacian or coddyc" $E "$TMP/seq" -o "$TMP/c.dmc" --mode fast
expect "--geometry-columns auto" 0 "bpfv" $E "$TMP/seq" -o "$TMP/g.dmc" -b 8 -k 8 --geometry-columns auto
expect "--geometry-columns needs auto or a count" 2 "--geometry-columns needs auto or an integer" $E "$TMP/seq" -o "$TMP/g.dmc" --geometry-columns some
expect "dmcdec bad --frames" 2 "--frames needs A:B" $D "$TMP/s.dmc" -o "$TMP/y.pc2" --frames 5:5
expect "dmcdec unknown output format" 2 "cannot tell the output format" $D "$TMP/s.dmc" -o "$TMP/y.xyz"
head -c 200 "$TMP/s.dmc" > "$TMP/cut.dmc"
expect "dmcdec a truncated file" 1 "cut.dmc: the file ends early" $D "$TMP/cut.dmc" -o "$TMP/y.pc2"
if [ -f "$TMP/y.pc2" ]; then not_ok "nothing written on failure"; else ok "nothing written on failure"; fi
python3 -c 'import sys; b=bytearray(open(sys.argv[1],"rb").read()); b[100]^=4; open(sys.argv[2],"wb").write(b)' "$TMP/s.dmc" "$TMP/bad.dmc"
expect "dmcdec a corrupted file" 1 "CRC mismatch" $D "$TMP/bad.dmc" -o "$TMP/y.pc2"
expect "dmcdec a file that is not .dmc" 1 "not a .dmc file" $D "$TMP/seq/frame_01.obj" -o "$TMP/y.pc2"

if ! have_shared; then
    for c in mesh-needed chicken determinism pipes nan; do skip_case "$c" "no ../shared/data"; done
    exit 0
fi
expect "a point cache needs --mesh" 2 "give them with --mesh" $E "$C.pc2" -o "$TMP/c.dmc"
expect "chickenCrossing at the defaults" 0 "STED 0\.0[0-2]" $E "$C.pc2" --mesh "$C.obj" -o "$TMP/c.dmc" -v
$E "$C.pc2" --mesh "$C.obj" -o "$TMP/c2.dmc" -q
if cmp -s "$TMP/c.dmc" "$TMP/c2.dmc"; then ok "the same input gives the same bytes"; else not_ok "the same input gives the same bytes"; fi
cat "$C.pc2" | $E - --mesh "$C.obj" -o - -q > "$TMP/c3.dmc"
if cmp -s "$TMP/c.dmc" "$TMP/c3.dmc"; then ok "stdin to stdout gives the same bytes"; else not_ok "stdin to stdout gives the same bytes" "$(ls -l "$TMP"/c*.dmc)"; fi
python3 -c 'import struct,sys; b=bytearray(open(sys.argv[1],"rb").read()); b[32+12*17:32+12*17+4]=struct.pack("<f", float("nan")); open(sys.argv[2],"wb").write(b)' "$C.pc2" "$TMP/nan.pc2"
expect "NaN input is refused with its place" 1 "frame 0, vertex 17: x coordinate is NaN" $E "$TMP/nan.pc2" --mesh "$C.obj" -o "$TMP/n.dmc"
