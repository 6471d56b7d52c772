# libdmc_dec: the decoder alone links with libc and libm only, and a
# program on it (examples/c/decode.c) decodes to dmcdec's bits.
. tests/cli/lib.sh
plan 10
LIB=$OUT/lib
case $OUT in *-san) SAN="-fsanitize=address,undefined" ;; *) SAN= ;; esac

# shellcheck disable=SC2086
if cc -std=c99 -Iinclude $SAN examples/c/decode.c "$LIB/libdmc_dec.a" -lm -o "$TMP/decode" 2> "$TMP/cc.log"; then
    ok "examples/c/decode.c links against libdmc_dec.a with -lm alone"
else
    not_ok "examples/c/decode.c links against libdmc_dec.a with -lm alone" "$(head -c 600 "$TMP/cc.log")"
fi
needed=$(readelf -d "$LIB/libdmc_dec.so" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' | grep -v -E '^(libc|libm)\.so\.6$|^lib(asan|ubsan)\.so' | tr '\n' ' ')
if [ -z "$needed" ]; then ok "libdmc_dec.so needs libc and libm only"; else not_ok "libdmc_dec.so needs libc and libm only" "also: $needed"; fi
# every object of the decoder archive: no symbol from LAPACK, BLAS, CHOLMOD, tinygltf, C++ or pthread
foreign=$(nm -u "$LIB/libdmc_dec.a" | grep -E ' U (cholmod_|dsy|dge|dpo|_Z|__cxa|pthread_|tinygltf)' | sort -u | tr '\n' ' ')
if [ -z "$foreign" ]; then ok "libdmc_dec.a refers to nothing of the encoder's libraries"; else not_ok "libdmc_dec.a refers to nothing of the encoder's libraries" "$foreign"; fi

# a file with a stored order and one without, from a small bending grid
python3 - "$TMP/grid.obj" "$TMP/grid.pc2" <<'PY'
import math, struct, sys
nx, ny, F = 9, 7, 20
with open(sys.argv[1], "w") as o:
    for j in range(ny):
        for i in range(nx):
            o.write("v %g %g 0\n" % (i * 0.1, j * 0.1))
    for j in range(ny - 1):
        for i in range(nx - 1):
            a = j * nx + i + 1
            o.write("f %d %d %d\nf %d %d %d\n" % (a, a + 1, a + nx + 1, a, a + nx + 1, a + nx))
with open(sys.argv[2], "wb") as o:
    o.write(b"POINTCACHE2\0" + struct.pack("<iiffi", 1, nx * ny, 0.0, 1.0, F))
    for f in range(F):
        for j in range(ny):
            for i in range(nx):
                o.write(struct.pack("<fff", i * 0.1, j * 0.1, 0.1 * math.sin(0.7 * i + 0.3 * f) * math.cos(0.4 * j)))
PY
$BIN/dmcenc "$TMP/grid.pc2" --mesh "$TMP/grid.obj" -o "$TMP/kept.dmc" -b 8 -k 6 --keep-order -q
$BIN/dmcenc "$TMP/grid.pc2" --mesh "$TMP/grid.obj" -o "$TMP/coded.dmc" -b 8 -k 6 -q
for f in kept coded; do
    $BIN/dmcdec "$TMP/$f.dmc" -o "$TMP/$f.dmcdec.pc2" -q
    "$TMP/decode" "$TMP/$f.dmc" "$TMP/$f.lib.pc2" > "$TMP/$f.out" 2>&1
    if cmp -s "$TMP/$f.dmcdec.pc2" "$TMP/$f.lib.pc2"; then
        ok "$f.dmc: the libdmc_dec program writes dmcdec's PC2, byte for byte"
    else
        not_ok "$f.dmc: the libdmc_dec program writes dmcdec's PC2, byte for byte" "$(cat "$TMP/$f.out")" "$(ls -l "$TMP"/$f.*.pc2)"
    fi
done
version=$(sed -n 's/^#define DMC_VERSION_\(MAJOR\|MINOR\|PATCH\) \([0-9]*\)$/\2/p' include/dmc.h | paste -sd.)
expect "dmc_version_string() is the header's version" 0 "\\(dmc $version\\)\$" cat "$TMP/kept.out"
if have_shared; then
    C=$SHARED/seq/chickenCrossing
    $BIN/dmcenc "$C.pc2" --mesh "$C.obj" -o "$TMP/chicken.dmc" -q
    $BIN/dmcdec "$TMP/chicken.dmc" -o "$TMP/chicken.dmcdec.pc2" -q
    "$TMP/decode" "$TMP/chicken.dmc" "$TMP/chicken.lib.pc2" > /dev/null 2>&1
    if cmp -s "$TMP/chicken.dmcdec.pc2" "$TMP/chicken.lib.pc2"; then
        ok "chickenCrossing: the libdmc_dec program writes dmcdec's PC2, byte for byte"
    else
        not_ok "chickenCrossing: the libdmc_dec program writes dmcdec's PC2, byte for byte"
    fi
else
    skip_case "chickenCrossing through libdmc_dec" "no ../shared/data"
fi

# installed into a temporary prefix: both libraries build and run through
# their pkg-config files alone (the rpath in Libs: no ldconfig needed)
P=$TMP/prefix
case $OUT in *-san) FLAVOUR="BUILD=debug SANITIZE=1" ;; *debug*) FLAVOUR="BUILD=debug" ;; *) FLAVOUR="BUILD=release" ;; esac
# shellcheck disable=SC2086
if make -s --no-print-directory install $FLAVOUR OUT="$OUT" PREFIX="$P" > "$TMP/install.log" 2>&1; then
    ok "make install into a temporary prefix"
else
    not_ok "make install into a temporary prefix" "$(tail -c 600 "$TMP/install.log")"
fi
export PKG_CONFIG_PATH="$P/lib/pkgconfig"
# shellcheck disable=SC2046,SC2086
cc -std=c99 $SAN examples/c/decode.c $(pkg-config --cflags --libs dmc_dec) -o "$TMP/decode_so" 2> "$TMP/cc2.log"
"$TMP/decode_so" "$TMP/kept.dmc" "$TMP/kept.so.pc2" > "$TMP/so.out" 2>&1
if cmp -s "$TMP/kept.dmcdec.pc2" "$TMP/kept.so.pc2" && ldd "$TMP/decode_so" | grep -q "$P/lib/libdmc_dec.so.0"; then
    ok "decode.c built with pkg-config dmc_dec runs on the installed libdmc_dec.so, dmcdec's bytes"
else
    not_ok "decode.c built with pkg-config dmc_dec runs on the installed libdmc_dec.so, dmcdec's bytes" "$(cat "$TMP/cc2.log" "$TMP/so.out")"
fi
# shellcheck disable=SC2046,SC2086
cc -std=c99 $SAN examples/c/measure.c $(pkg-config --cflags --libs dmc) -o "$TMP/measure" 2> "$TMP/cc3.log"
expect_number "measure.c built with pkg-config dmc measures its decode (STED)" 0 'STED ([0-9.e+-]+)' 0.0015424 0.0015579 \
    "$TMP/measure" "$TMP/grid.pc2" "$TMP/kept.dmcdec.pc2" "$TMP/grid.obj" # 0.00155014
