# What the three tools do alike: --version, the two-line usage error, every
# message naming its tool; where output may go (never over an input, .dmc
# from dmcenc, a directory that exists) and how it gets there (a unique
# partial name, renamed when complete); the OBJ reader's messages; dmcdec's
# --frames and its report (frames written, vertex order). Needs no shared data.
. tests/cli/lib.sh
E=$BIN/dmcenc
D=$BIN/dmcdec
M=$BIN/dmcmetric
plan 42

# a small OBJ sequence: a 6 x 5 grid bending over 12 frames, and its first
# frame alone (with triangles, so it also serves as a mesh)
grid_sequence "$TMP/seq"
S=$TMP/seq/frame_01.obj

# ---- --version and usage errors ----
version=$(sed -n 's/^#define DMC_VERSION_\(MAJOR\|MINOR\|PATCH\) \([0-9]*\)$/\2/p' include/dmc.h | paste -sd.)
format=$(sed -n 's/^#define DMC_FORMAT_VERSION_\(MAJOR\|MINOR\) \([0-9]*\)$/\2/p' include/dmc.h | paste -sd.)
for t in dmcenc dmcdec dmcmetric; do
    expect "$t --version" 0 "^$t $(echo "$version" | sed 's/\./\\./g') \\(dmc format $(echo "$format" | sed 's/\./\\./g')\\)$" "$BIN/$t" --version
done
# usage_error NAME TOOL MESSAGE-REGEX ARGS...: exit 2, nothing on stdout, and
# on stderr exactly "TOOL: message" and "Try 'TOOL --help'." (not the help)
usage_error() {
    _name=$1 _tool=$2 _re=$3
    shift 3
    "$BIN/$_tool" "$@" > "$TMP/stdout" 2> "$TMP/stderr"
    _rc=$?
    if [ "$_rc" -eq 2 ] && [ ! -s "$TMP/stdout" ] && [ "$(wc -l < "$TMP/stderr")" -eq 2 ] &&
       head -n 1 "$TMP/stderr" | grep -E -q -- "^$_tool: $_re" &&
       [ "$(sed -n 2p "$TMP/stderr")" = "Try '$_tool --help'." ]; then
        ok "$_name"
    else
        not_ok "$_name" "exit $_rc: $_tool $*" "$(head -c 400 "$TMP/stderr")"
    fi
}
usage_error "dmcenc: a usage error is two lines" dmcenc "unknown option: --fast$" "$S" -o "$TMP/x.dmc" --fast
usage_error "dmcdec: a usage error is two lines" dmcdec "no input$"
usage_error "dmcmetric: a usage error is two lines" dmcmetric "--width needs an integer 1\.\.64: 0$" a.pc2 b.pc2 --width 0

# ---- where the output may go ----
usage_error "dmcenc -o the input is refused" dmcenc "-o $TMP/seq/frame_01\.obj is the same file as the input $TMP/seq/frame_01\.obj \(it would be overwritten\)$" \
    "$S" -o "$S"
cp "$S" "$TMP/mesh.obj"
usage_error "dmcenc -o the mesh, by another path, is refused" dmcenc "-o $TMP/\./mesh\.obj is the same file as the mesh $TMP/mesh\.obj " \
    "$TMP/seq" --mesh "$TMP/mesh.obj" -o "$TMP/./mesh.obj"
ln "$TMP/mesh.obj" "$TMP/hard.dmc"
usage_error "dmcenc -o a hard link to the mesh is refused" dmcenc "-o $TMP/hard\.dmc is the same file as the mesh $TMP/mesh\.obj " \
    "$TMP/seq" --mesh "$TMP/mesh.obj" -o "$TMP/hard.dmc"
if cmp -s "$S" "$TMP/mesh.obj"; then ok "the mesh is untouched"; else not_ok "the mesh is untouched"; fi
usage_error "dmcenc -o x.pc2 is refused" dmcenc "-o $TMP/x\.pc2: dmcenc writes a \.dmc file \(or - for standard output\)$" \
    "$S" -o "$TMP/x.pc2"
usage_error "dmcenc -o without an extension is refused" dmcenc "-o $TMP/x: dmcenc writes a \.dmc file" "$S" -o "$TMP/x"
if [ ! -e "$TMP/x.pc2" ] && [ ! -e "$TMP/x" ]; then ok "nothing written for a refused -o"; else not_ok "nothing written for a refused -o" "$(ls "$TMP")"; fi
# the directory is checked before the input is read: a missing input is not what is reported
expect "dmcenc: a missing output directory, before reading" 1 "^dmcenc: -o $TMP/none/x\.dmc: the directory $TMP/none does not exist$" \
    $E "$TMP/missing.pc2" -o "$TMP/none/x.dmc" --sted 0.01
expect "dmcenc: an output directory that is a file" 1 "^dmcenc: -o $TMP/mesh\.obj/x\.dmc: $TMP/mesh\.obj is not a directory$" \
    $E "$S" -o "$TMP/mesh.obj/x.dmc"
expect "dmcenc --csv in a missing directory, before the curve" 1 "^dmcenc: --csv $TMP/none/rd\.csv: the directory $TMP/none does not exist$" \
    $E "$TMP/seq" --rd-curve 8:12:4 --csv "$TMP/none/rd.csv"
expect_number "dmcenc -o X.DMC (any case) is written" 0 ': ([0-9]+) bytes, ' 400 600 $E "$TMP/seq" -o "$TMP/S.DMC" -b 8 -k 8 --keep-order
cp "$TMP/S.DMC" "$TMP/s.dmc"
usage_error "dmcdec -o the input is refused" dmcdec "-o $TMP/s\.dmc is the same file as the input $TMP/s\.dmc \(it would be overwritten\)$" \
    "$TMP/s.dmc" -o "$TMP/s.dmc"
ln -s s.dmc "$TMP/link.pc2"
usage_error "dmcdec -o a symbolic link to the input is refused" dmcdec "-o $TMP/link\.pc2 is the same file as the input $TMP/s\.dmc " \
    "$TMP/s.dmc" -o "$TMP/link.pc2"
if cmp -s "$TMP/s.dmc" "$TMP/S.DMC"; then ok "the input is untouched"; else not_ok "the input is untouched"; fi
expect "dmcdec: a missing output directory" 1 "^dmcdec: -o $TMP/none/y\.pc2: the directory $TMP/none does not exist$" \
    $D "$TMP/s.dmc" -o "$TMP/none/y.pc2"

# ---- partial files: a unique name beside the output, gone afterwards ----
partials() { find "$TMP" -name '*partial*' ! -name '*.dmc-partial' | wc -l | tr -d ' '; }
# the former fixed names, taken: a run no longer needs them
mkdir "$TMP/p.dmc.dmc-partial" "$TMP/p.pc2.dmc-partial"
expect "dmcenc does not use the fixed name OUT.dmc-partial" 0 ": [0-9]+ bytes, " $E "$TMP/seq" -o "$TMP/p.dmc" -b 8 -k 8 --reorder
expect "dmcdec does not use the fixed name OUT.dmc-partial" 0 ": 30 vertices x 12 frames, " $D "$TMP/p.dmc" -o "$TMP/p.pc2"
if [ "$(partials)" = 0 ]; then ok "no partial file after success"; else not_ok "no partial file after success" "$(find "$TMP" -name '*partial*')"; fi
# the rename fails (OUT is a directory) after the whole encode: the partial goes
mkdir "$TMP/dir.dmc"
expect "dmcenc: a failed rename names the file" 1 "^dmcenc: $TMP/dir\.dmc: cannot rename the finished file into place: " \
    $E "$TMP/seq" -o "$TMP/dir.dmc" -b 8 -k 8
head -c 300 "$TMP/s.dmc" > "$TMP/cut.dmc"
$D "$TMP/cut.dmc" -o "$TMP/cut.pc2" > /dev/null 2>&1
if [ "$(partials)" = 0 ] && [ ! -e "$TMP/cut.pc2" ]; then ok "no partial file after failures"; else not_ok "no partial file after failures" "$(find "$TMP" -name '*partial*')"; fi

# ---- every message starts with the tool's name ----
# named TOOL CMD...: every line CMD writes on stderr starts with "TOOL: "
# (or is the Try line); appends failures to $TMP/unnamed
named() {
    _t=$1
    shift
    "$@" 2>&1 > /dev/null | grep -v -E "^($_t: |Try '$_t --help'\.$)" >> "$TMP/unnamed"
}
: > "$TMP/unnamed"
named dmcenc $E
named dmcenc $E "$TMP/missing.pc2" -o "$TMP/x.dmc"
named dmcenc $E "$TMP/seq" -o "$TMP/dir.dmc" -b 8 -k 8
named dmcenc $E "$TMP/seq/frame_%02d.pc2" -o "$TMP/x.dmc"
named dmcenc $E "$TMP/seq" --mesh "$TMP/none.obj" -o "$TMP/x.dmc"
named dmcdec $D "$TMP/missing.dmc" -o "$TMP/y.pc2"
named dmcdec $D "$TMP/cut.dmc" -o "$TMP/y.pc2"
named dmcdec $D "$TMP/s.dmc" -o "$TMP/y.xyz"
named dmcdec $D "$TMP/s.dmc" -o "$TMP/y.pc2" --frames 20:
named dmcmetric $M "$TMP/missing.pc2" "$S"
named dmcmetric $M "$TMP/seq" "$S"
if [ ! -s "$TMP/unnamed" ]; then ok "every message starts with its tool's name"; else not_ok "every message starts with its tool's name" "$(head -n 5 "$TMP/unnamed")"; fi

# ---- OBJ reader messages ----
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n' > "$TMP/zero.obj"
expect "an index 0 says OBJ counts from 1, with the line" 1 "^dmcenc: $TMP/zero\.obj:4: face index 0 is not valid: OBJ indices start at 1" $E "$TMP/zero.obj" -o "$TMP/x.dmc"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -5\n' > "$TMP/neg.obj"
expect "a negative index out of range is quoted as written" 1 "^dmcenc: $TMP/neg\.obj:4: face index -5 out of range \(3 vertices defined so far\)$" $E "$TMP/neg.obj" -o "$TMP/x.dmc"
tr '\n' '\r' < "$S" > "$TMP/mac.obj"
expect "CR line ends (old Mac files) are read" 0 ": [0-9]+ bytes, .*, 30 vertices x 1 frames$" $E "$TMP/mac.obj" -o "$TMP/mac.dmc" -b 2
printf 'v 0 0 0\r\r\nv 1 0 0\rv 0 1 0\r\nf 1 2 4\r' > "$TMP/mixed.obj"
expect "mixed line ends count lines right" 1 "^dmcenc: $TMP/mixed\.obj:5: face index 4 out of range" $E "$TMP/mixed.obj" -o "$TMP/x.dmc"
printf 'v 0 0 0\nv 1 0 0 junk\nv 0 1 0\nf 1 2 3\n' > "$TMP/junk.obj"
expect "text after the coordinates is refused, with the line" 1 "^dmcenc: $TMP/junk\.obj:2: vertex has \"junk\" after its coordinates \(a vertex is x y z, x y z w or x y z r g b\)$" \
    $E "$TMP/junk.obj" -o "$TMP/x.dmc"
printf 'v 0 0 0 1 1\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' > "$TMP/five.obj"
expect "five numbers on a v line are refused" 1 "^dmcenc: $TMP/five\.obj:1: vertex has 5 numbers " $E "$TMP/five.obj" -o "$TMP/x.dmc"
printf 'v 0 0 1e-3x\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' > "$TMP/glued.obj"
expect "a coordinate with text glued on is named" 1 "^dmcenc: $TMP/glued\.obj:1: vertex z coordinate \"1e-3x\" is not a number$" $E "$TMP/glued.obj" -o "$TMP/x.dmc"
printf 'v 0 0 0 1.0\nv 1 0 0 0.8 0.2 0.1  # a colour\nv 0 1 0\t1 1 1\nv 1 1 0 # a comment\nf 1 2 3 4\n' > "$TMP/ext.obj"
expect "x y z w and x y z r g b (vertex colours) are read" 0 ": [0-9]+ bytes, .*, 4 vertices x 1 frames$" $E "$TMP/ext.obj" -o "$TMP/ext.dmc" -b 2

# ---- dmcdec: --frames, and the report ----
usage_error "--frames beyond 32 bits says out of range" dmcdec "--frames 0:99999999999: 99999999999 is out of range \(B is at most 4294967295\)$" \
    "$TMP/s.dmc" -o "$TMP/y.pc2" --frames 0:99999999999
usage_error "--frames 5:5 needs A < B" dmcdec "--frames 5:5: needs A < B" "$TMP/s.dmc" -o "$TMP/y.pc2" --frames 5:5
usage_error "--frames a:5 needs numbers" dmcdec "--frames needs A:B with whole numbers .*: a:5$" "$TMP/s.dmc" -o "$TMP/y.pc2" --frames a:5
expect "an .obj output reports the one frame it holds" 0 "^$TMP/one\.obj: frame 3 of 12 \(an \.obj holds one frame; use $TMP/one_%04d\.obj for all\), 30 vertices, 40 triangles, input order$" \
    $D "$TMP/s.dmc" -o "$TMP/one.obj" --frames 3:
# frame 3's first vertex has z = 0.1 sin(0.9) = 0.078 (frame 0's: 0)
if [ "$(grep -c '^v ' "$TMP/one.obj")" -eq 30 ] && [ "$(grep -c '^f ' "$TMP/one.obj")" -eq 40 ] &&
   awk 'NR == 1 { exit !($1 == "v" && $4 > 0.07 && $4 < 0.087) }' "$TMP/one.obj"; then
    ok "the .obj holds frame 3"
else
    not_ok "the .obj holds frame 3" "$(head -n 3 "$TMP/one.obj")"
fi
expect "a file with its order: input order" 0 ": 30 vertices x 12 frames, 40 triangles, input order$" $D "$TMP/s.dmc" -o "$TMP/s.pc2"
expect "a file made with --reorder: coder order, and why" 0 ": 30 vertices x 12 frames, 40 triangles, coder order \(the file stores no vertex order: dmcenc --reorder or glTF input\)$" \
    $D "$TMP/p.dmc" -o "$TMP/q.pc2"
