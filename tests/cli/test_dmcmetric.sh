# dmcmetric: usage, exit codes, messages, and values against known inputs.
. tests/cli/lib.sh
M=$BIN/dmcmetric
C=$SHARED/seq/chickenCrossing
plan 21

expect "--help prints usage on stdout" 0 "^usage: dmcmetric" $M --help
expect "no arguments is bad usage" 2 "need ORIGINAL and DISTORTED" $M
expect "unknown option is bad usage" 2 "unknown option: --frobnicate" $M a.pc2 b.pc2 --frobnicate
expect "bad --width is bad usage" 2 "--width needs an integer" $M a.pc2 b.pc2 --width 0
expect "bad --dt is bad usage" 2 "--dt needs a number" $M a.pc2 b.pc2 --dt -1
expect "missing file names the file" 1 "nonexistent.pc2: cannot open" $M "$TMP/nonexistent.pc2" "$TMP/nonexistent.pc2"

# small hand-made inputs: a unit square moving over three OBJ frames
mkdir -p "$TMP/seq"
for f in 1 2 3; do
    printf 'v 0 0 %s\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n' "0.$f" > "$TMP/seq/frame_$f.obj"
done
cp -r "$TMP/seq" "$TMP/seq2"
printf 'v 0 0 0.1\nv 1 0 0\nv 1.5 1 0\nv 0 1 0\nf 1 2 3 4\n' > "$TMP/seq2/frame_2.obj"
# the metric is deterministic double arithmetic (no BLAS): values pinned to 1e-9
expect_number "identical OBJ sequences give 0" 0 '^STED +(\S+)$' 0 0 $M "$TMP/seq" "$TMP/seq/frame_%d.obj"
expect_number "a moved vertex gives its STED" 0 '^STED +(\S+)$' 0.0682173415 0.0682173416 $M "$TMP/seq" "$TMP/seq2" # 0.0682173415644
printf 'v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n' > "$TMP/seq2/frame_3.obj"
expect "frames with other vertex counts are refused" 1 "frame_3.obj: 3 vertices, but the first frame" $M "$TMP/seq" "$TMP/seq2"
printf 'v 0 0 0\nv 1 0 nan\nv 1 1 0\nv 0 1 0\nf 1 2 3\n' > "$TMP/seq2/frame_3.obj"
expect "NaN coordinates are refused with the line" 1 "frame_3.obj:2: vertex z coordinate is NaN" $M "$TMP/seq" "$TMP/seq2"
printf 'v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 5\n' > "$TMP/bad.obj"
expect "face index out of range is refused" 1 "bad.obj:5: face index 5 out of range" $M "$TMP/bad.obj" "$TMP/bad.obj"
# vertices in another order: a number, and a warning that says why
python3 - "$TMP/grid.obj" "$TMP/grid_shuffled.obj" <<'PY'
import random, sys
n = 8
pts = [(i * 0.1, j * 0.1, 0.01 * i * j) for j in range(n) for i in range(n)]
faces = [(j * n + i, j * n + i + 1, (j + 1) * n + i + 1) for j in range(n - 1) for i in range(n - 1)]
perm = list(range(n * n))
random.Random(7).shuffle(perm)
with open(sys.argv[1], "w") as o:
    o.writelines("v %g %g %g\n" % p for p in pts)
    o.writelines("f %d %d %d\n" % (a + 1, b + 1, c + 1) for a, b, c in faces)
with open(sys.argv[2], "w") as o:
    o.writelines("v %g %g %g\n" % pts[perm[k]] for k in range(n * n))
PY
expect "shuffled vertices: a warning that they do not correspond" 0 "^dmcmetric: warning: the vertices of .*grid_shuffled.obj do not seem to correspond" $M "$TMP/grid.obj" "$TMP/grid_shuffled.obj"
$M "$TMP/seq" "$TMP/seq/frame_%d.obj" > "$TMP/same.out" 2>&1
if grep -q warning "$TMP/same.out"; then not_ok "corresponding vertices: no warning" "$(cat "$TMP/same.out")"; else ok "corresponding vertices: no warning"; fi

if ! have_shared; then
    for c in json values threads mesh-needed mesh-mismatch truncated counts sequence; do skip_case "$c" "no ../shared/data"; done
    exit 0
fi
$TOOLS/distort "$C.pc2" "$TMP/c20.pc2" --copy --frames 20
$TOOLS/distort "$C.pc2" "$TMP/c20s.pc2" --sine 1e-3 --frames 20
expect "--json gives one parsable object" 0 '"sted": ' $M "$TMP/c20.pc2" "$TMP/c20s.pc2" --mesh "$C.obj" --json
if python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert abs(d["diameter"]-1.9570805523241217)<1e-12 and abs(d["sted"]-0.099516601447617)<1e-10 and abs(d["kg"]-0.37831420731311)<4e-10 and d["frames"]==20 and d["vertices"]==3030' "$TMP/out" 2>/dev/null; then
    ok "values of the check distortion (rounded to float)"
else
    not_ok "values of the check distortion (rounded to float)" "$(cat "$TMP/out")"
fi
$M "$TMP/c20.pc2" "$TMP/c20s.pc2" --mesh "$C.obj" --json --threads 1 > "$TMP/t1" 2>&1
$M "$TMP/c20.pc2" "$TMP/c20s.pc2" --mesh "$C.obj" --json --threads 2 > "$TMP/t2" 2>&1
if cmp -s "$TMP/t1" "$TMP/t2"; then ok "results do not depend on --threads"; else not_ok "results do not depend on --threads"; fi
expect "a point cache without --mesh is bad usage" 2 "give the connectivity with --mesh" $M "$TMP/c20.pc2" "$TMP/c20s.pc2"
expect "--mesh with another vertex count is refused" 1 "the mesh has 4 vertices but the animation has 3030$" $M "$TMP/c20.pc2" "$TMP/c20s.pc2" --mesh "$TMP/seq/frame_1.obj"
head -c 1000 "$TMP/c20s.pc2" > "$TMP/cut.pc2"
expect "a truncated PC2 is refused" 1 "cut.pc2: truncated" $M "$TMP/c20.pc2" "$TMP/cut.pc2" --mesh "$C.obj"
expect "frame counts must agree" 1 "has 3030 vertices x 400 frames but .* has 3030 x 20$" $M "$C.pc2" "$TMP/c20s.pc2" --mesh "$C.obj"
$TOOLS/distort "$C.pc2" "$TMP/c3_%02d.obj" --copy --frames 3
$TOOLS/distort "$C.pc2" "$TMP/c3.mdd" --copy --frames 3
expect_number "OBJ sequence against MDD of the same frames" 0 '^STED +(\S+)$' 0 0 $M "$TMP/c3_%02d.obj" "$TMP/c3.mdd" --mesh "$C.obj"
