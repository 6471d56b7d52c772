# dmc - Makefile. `make help` lists the targets.
#
#   make BUILD=debug      debug flavour (-O0 -g), default BUILD=release (-O3)
#   make SANITIZE=1       build with AddressSanitizer and UBSan
#   make V=1              show the full commands

BUILD    ?= release
SANITIZE ?= 0
PREFIX   ?= /usr/local
DESTDIR  ?=
CC       ?= cc
AR       ?= ar

ifeq ($(V),1)
  Q :=
else
  Q := @
endif

OUT := build/$(BUILD)$(if $(filter 1,$(SANITIZE)),-san)

# Determinism: no FMA contraction and no fast-math, so that the same input
# gives the same bits on every compiler and on WebAssembly.
WARN     := -Wall -Wextra -Wpedantic -Werror
CSTD     := -std=c99 -D_POSIX_C_SOURCE=200809L
FPFLAGS  := -ffp-contract=off -fno-fast-math
ifeq ($(BUILD),debug)
  OPT := -O0 -g
else ifeq ($(BUILD),release)
  # -O3 vectorises loops over independent elements (the optimiser's
  # position sums, the metric); without fast-math GCC never reassociates a
  # floating-point sum, so the bits are those of -O2 (the vectors and the
  # shared sequences encode and decode identically), 10-25% faster
  OPT := -O3 -DNDEBUG
else
  $(error BUILD must be release or debug, not '$(BUILD)')
endif
ifeq ($(SANITIZE),1)
  OPT += -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all
  SANLDFLAGS := -fsanitize=address,undefined
endif
ALL_CFLAGS  := $(CSTD) $(WARN) $(FPFLAGS) $(OPT) -fPIC -Iinclude $(CFLAGS)
ALL_LDFLAGS := $(SANLDFLAGS) $(LDFLAGS)
# LAPACK/BLAS for the encoder's PCA (its solves use the decoder's own
# Cholesky, faster than CHOLMOD's: docs/ARCHITECTURE.md); the decoder
# needs only libm. meshoptimizer and Draco decode compressed glTF input
# (c/io/io_gltf.cpp): libdmc and the tools, never libdmc_dec or the wasm.
LIBS        := -llapack -lblas -lm -lpthread -ltinygltf -ldraco -lmeshoptimizer -lstdc++

# one version, the header's (DMC_VERSION_*)
VERSION := $(shell sed -n 's/^\#define DMC_VERSION_\(MAJOR\|MINOR\|PATCH\) \([0-9]*\)$$/\2/p' include/dmc.h | paste -sd.)

# Library sources, one file per concern, by layer (docs/ARCHITECTURE.md):
# c/common (status, allocator, buffer, range coder, container, the
# animation object), c/dec (the decoder and what only it needs), c/enc (the
# encoder and the optimiser), c/metric (STED and KG), c/io (files, glTF),
# c/cli (the tools). The decoder (common + dec) needs only libc and libm: it
# is libdmc_dec, and the WebAssembly build compiles exactly DEC_SRC.
DEC_SRC := $(sort $(wildcard c/common/*.c)) $(sort $(wildcard c/dec/*.c))
ENC_SRC := $(sort $(wildcard c/enc/*.c)) $(sort $(wildcard c/metric/*.c)) $(sort $(wildcard c/io/*.c))
LIB_SRC := $(DEC_SRC) $(ENC_SRC)
# What each layer may include: dec never sees enc, io or metric; a file
# that reaches across is a compile error, not a convention.
INC_common := -Ic/common
INC_dec    := -Ic/common -Ic/dec
INC_enc    := -Ic/common -Ic/dec -Ic/enc
INC_metric := -Ic/common -Ic/metric
INC_io     := -Ic/common -Ic/io
INC_cli    := -Ic/cli
layer_inc = $(INC_$(word 2,$(subst /, ,$(1))))
# tests, fuzz targets and benchmarks see every internal header
INC_ALL    := -Ic/common -Ic/dec -Ic/enc -Ic/metric -Ic/io
PUB_HDR    := include/dmc.h include/dmc_io.h include/dmc_metric.h
LIB_HDR    := $(PUB_HDR) $(wildcard c/*/*.h)
# what the decoder's sources may include (the wasm build depends on these alone)
DEC_HDR    := include/dmc.h $(wildcard c/common/*.h) $(wildcard c/dec/*.h)
CLI_COMMON := c/cli/cliutil.c
CLIS := dmcmetric dmcenc dmcdec

LIB_OBJ := $(LIB_SRC:%.c=$(OUT)/obj/%.o)
DEC_OBJ := $(DEC_SRC:%.c=$(OUT)/obj/%.o)
CLI_BIN := $(CLIS:%=$(OUT)/bin/%)

UNIT_TESTS := $(patsubst tests/unit/%.c,$(OUT)/tests/%,$(wildcard tests/unit/test_*.c))
# test_targets runs the optimiser to STED 0.02 on the shared sequences (about
# two minutes at -O3, far longer under the sanitizers): the sanitizer flavour
# leaves it out, the release run of `make test` (and CI's) has it
ifeq ($(SANITIZE),1)
  UNIT_TESTS := $(filter-out $(OUT)/tests/test_targets,$(UNIT_TESTS))
endif
FUZZ_TARGETS := $(patsubst tests/fuzz/%.c,%,$(wildcard tests/fuzz/fuzz_*.c))
FUZZ_REPLAY  := $(FUZZ_TARGETS:%=$(OUT)/fuzz/replay_%)
BENCH_BIN  := $(OUT)/bench/bench_metric
BENCH_BIN  += $(OUT)/bench/bench_cholesky $(OUT)/bench/bench_connectivity
# subdivide: issue 23's big inputs (pdance subdivided 1-3 times), for the scale figures
BENCH_BIN  += $(OUT)/bench/subdivide $(OUT)/bench/bench_patches

# Debian packages the project builds and tests with (README: "Dependencies").
DEB_PACKAGES := build-essential pkg-config libcmocka-dev libsuitesparse-dev liblapack-dev \
                libopenblas-dev libtinygltf-dev nlohmann-json3-dev libstb-dev libmeshoptimizer-dev \
                libdraco-dev clang \
                libclang-rt-14-dev emscripten binaryen nodejs node-typescript terser chromium

.SECONDARY:

.PHONY: all lib cli test unit-tests bench demo deps install uninstall clean help

## all: static and shared libdmc and the command-line tools
all: lib cli

## lib: build/FLAVOUR/lib/libdmc.a and .so (everything), libdmc_dec.a and .so (the decoder alone: libc and libm)
lib: $(OUT)/lib/libdmc.a $(OUT)/lib/libdmc.so $(OUT)/lib/libdmc_dec.a $(OUT)/lib/libdmc_dec.so

## cli: the command-line tools dmcenc, dmcdec and dmcmetric
cli: $(CLI_BIN)

$(OUT)/obj/%.o: %.c $(LIB_HDR)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALL_CFLAGS) $(call layer_inc,$<) -c $< -o $@

$(OUT)/lib/libdmc.a: $(LIB_OBJ)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  AR      $@")
	$(Q)rm -f $@ && $(AR) rcs $@ $^

$(OUT)/lib/libdmc.so: $(LIB_OBJ)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CC) -shared -Wl,-soname,libdmc.so.0 $(ALL_LDFLAGS) -o $@ $^ $(LIBS)

$(OUT)/lib/libdmc_dec.a: $(DEC_OBJ)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  AR      $@")
	$(Q)rm -f $@ && $(AR) rcs $@ $^

$(OUT)/lib/libdmc_dec.so: $(DEC_OBJ)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CC) -shared -Wl,-soname,libdmc_dec.so.0 -Wl,--no-undefined $(ALL_LDFLAGS) -o $@ $^ -lm

$(OUT)/bin/%: $(OUT)/obj/c/cli/%.o $(CLI_COMMON:%.c=$(OUT)/obj/%.o) $(OUT)/lib/libdmc.a
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CC) $(ALL_LDFLAGS) -o $@ $^ $(LIBS)

$(OUT)/obj/c/cli/%.o: c/cli/%.c $(PUB_HDR) c/cli/cliutil.h
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALL_CFLAGS) $(INC_cli) -c $< -o $@

$(OUT)/tests/%: tests/unit/%.c tests/unit/testutil.h $(OUT)/lib/libdmc.a
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALL_CFLAGS) $(INC_ALL) -Itests/unit $(ALL_LDFLAGS) -o $@ $< $(OUT)/lib/libdmc.a -lcmocka $(LIBS)

$(OUT)/tests/distort: tests/tools/distort.c $(OUT)/lib/libdmc.a
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALL_CFLAGS) $(INC_metric) $(ALL_LDFLAGS) -o $@ $< $(OUT)/lib/libdmc.a $(LIBS)

$(OUT)/bench/%: tests/bench/%.c $(OUT)/lib/libdmc.a
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALL_CFLAGS) $(INC_ALL) $(ALL_LDFLAGS) -o $@ $< $(OUT)/lib/libdmc.a $(LIBS)

# bench_cholesky compares the library's sparse Cholesky with CHOLMOD's
$(OUT)/bench/bench_patches: tests/bench/bench_patches.c c/dec/laplacian.h $(OUT)/lib/libdmc.a
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALL_CFLAGS) $(INC_ALL) $(ALL_LDFLAGS) -o $@ $< $(OUT)/lib/libdmc.a $(LIBS)

$(OUT)/bench/bench_cholesky: tests/bench/bench_cholesky.c c/dec/cholesky.h $(OUT)/lib/libdmc.a
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALL_CFLAGS) $(INC_ALL) $(ALL_LDFLAGS) -o $@ $< $(OUT)/lib/libdmc.a -lcholmod $(LIBS)

## test: install missing dependencies, build, run every test; ends with "N passed, N failed"
test: deps
	$(Q)$(MAKE) --no-print-directory unit-tests
	$(Q)OUT=$(OUT) sh tests/run.sh

unit-tests: all $(UNIT_TESTS) $(OUT)/tests/distort $(FUZZ_REPLAY)

## bench: speed figures, then dmc against gltfpack, Draco, naive into docs/BENCHMARKS.md (QUICK=1: a few minutes); needs ../shared/data
bench: all $(BENCH_BIN) $(OUT)/tests/distort
	$(Q)OUT=$(OUT) sh tests/bench/run.sh

## bench-scale: issue 23's table, pdance subdivided up to LEVELS times (default 2: 113k vertices; 3: 452k), FLAGS= for dmcenc
bench-scale: all $(OUT)/bench/subdivide
	$(Q)OUT=$(OUT) sh tests/bench/scale.sh $(or $(LEVELS),2) $(FLAGS)

## demo: the web player: encode pdance (or INPUT=, or a generated sample), serve it, print the URL (examples/demo.sh)
demo: deps
	$(Q)$(MAKE) -s --no-print-directory all js $(OUT)/tests/distort
	@# three.js for three.html and gltf.html; without npm's registry they say what is missing
	$(Q)$(MAKE) -s --no-print-directory web-npm || echo "demo: npm could not install three.js: three.html and gltf.html will say so"
	$(Q)OUT=$(OUT) PORT=$(PORT) THROTTLE=$(THROTTLE) SEGMENT=$(SEGMENT) MEASURE=$(MEASURE) sh examples/demo.sh $(INPUT)

## deps: install missing Debian packages (as root), else print the apt-get line and fail
deps:
	@missing=""; for p in $(DEB_PACKAGES); do \
	  dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || missing="$$missing $$p"; \
	done; \
	if [ -z "$$missing" ]; then exit 0; fi; \
	if [ "$$(id -u)" = 0 ]; then \
	  echo "deps: installing$$missing"; \
	  apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends $$missing; \
	else \
	  echo "deps: missing Debian packages. Run:"; \
	  echo "  sudo apt-get update && sudo apt-get install -y --no-install-recommends$$missing"; \
	  exit 1; \
	fi

## install: headers, libdmc and libdmc_dec, the tools, dmc.pc and dmc_dec.pc under $(DESTDIR)$(PREFIX)
install: all
	install -d $(DESTDIR)$(PREFIX)/include $(DESTDIR)$(PREFIX)/lib/pkgconfig $(DESTDIR)$(PREFIX)/bin
	install -m 644 $(PUB_HDR) $(DESTDIR)$(PREFIX)/include/
	$(Q)for l in libdmc libdmc_dec; do \
	  install -m 644 $(OUT)/lib/$$l.a $(DESTDIR)$(PREFIX)/lib/$$l.a && \
	  install -m 755 $(OUT)/lib/$$l.so $(DESTDIR)$(PREFIX)/lib/$$l.so.$(VERSION) && \
	  ln -sf $$l.so.$(VERSION) $(DESTDIR)$(PREFIX)/lib/$$l.so.0 && \
	  ln -sf $$l.so.0 $(DESTDIR)$(PREFIX)/lib/$$l.so || exit 1; \
	done
	install -m 755 $(CLI_BIN) $(DESTDIR)$(PREFIX)/bin/
	$(call pkgconfig,dmc,codec for animated triangle meshes (trajectory PCA + Laplacian coding$(PKG_COMMA) tuned for STED),-ldmc,$(LIBS)) > $(DESTDIR)$(PREFIX)/lib/pkgconfig/dmc.pc
	$(call pkgconfig,dmc_dec,the dmc decoder alone (libc and libm),-ldmc_dec,-lm) > $(DESTDIR)$(PREFIX)/lib/pkgconfig/dmc_dec.pc

PKG_COMMA := ,
# pkgconfig NAME,DESCRIPTION,LIBS,PRIVATE: a .pc file on standard output
# (an rpath in Libs: a program built with it runs from a prefix the dynamic
# linker does not search, with no ldconfig and no LD_LIBRARY_PATH)
pkgconfig = printf '%s\n' 'prefix=$(PREFIX)' 'libdir=$${prefix}/lib' 'includedir=$${prefix}/include' '' \
	'Name: $(1)' 'Description: $(2)' 'Version: $(VERSION)' 'Libs: -L$${libdir} -Wl,-rpath,$${libdir} $(3)' \
	'Libs.private: $(4)' 'Cflags: -I$${includedir}'

## uninstall: remove what install put under $(DESTDIR)$(PREFIX)
uninstall:
	rm -f $(PUB_HDR:include/%=$(DESTDIR)$(PREFIX)/include/%) $(DESTDIR)$(PREFIX)/lib/libdmc.* $(DESTDIR)$(PREFIX)/lib/libdmc_dec.* \
	      $(DESTDIR)$(PREFIX)/lib/pkgconfig/dmc.pc $(DESTDIR)$(PREFIX)/lib/pkgconfig/dmc_dec.pc \
	      $(CLIS:%=$(DESTDIR)$(PREFIX)/bin/%)

## clean: remove build/
clean:
	rm -rf build

## help: this list
help:
	@echo "dmc - make targets (BUILD=release|debug, SANITIZE=1, V=1, PREFIX=, DESTDIR=):"
	@sed -n 's/^## \([a-z-]*\): \(.*\)/  \1\t\2/p' $(MAKEFILE_LIST) | expand -t 12

# ---- fuzzing --------------------------------------------------------------
# tests/fuzz/fuzz_*.c: one libFuzzer target per file. `make test` replays
# their corpora (tests/fuzz/corpus/TARGET) with the ordinary build;
# `make fuzz FUZZ_SECONDS=N` runs each target under libFuzzer with ASan and
# UBSan (clang), starting from a copy of its corpus in build/fuzz/.
FUZZ_SECONDS ?= 60
FUZZ_CFLAGS  := $(CSTD) $(FPFLAGS) -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
                -DFUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION -Iinclude $(INC_ALL) -Itests/fuzz

$(OUT)/fuzz/replay_%: tests/fuzz/%.c tests/fuzz/replay.c tests/fuzz/fuzz.h $(OUT)/lib/libdmc.a
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $@")
	$(Q)$(CC) $(ALL_CFLAGS) $(INC_ALL) -Itests/fuzz $(ALL_LDFLAGS) -o $@ $< tests/fuzz/replay.c $(OUT)/lib/libdmc.a $(LIBS)

$(OUT)/fuzz/make_corpus: tests/fuzz/make_corpus.c $(OUT)/lib/libdmc.a
	@mkdir -p $(dir $@)
	$(Q)$(CC) $(ALL_CFLAGS) $(INC_ALL) $(ALL_LDFLAGS) -o $@ $< $(OUT)/lib/libdmc.a $(LIBS)

build/fuzz/%: tests/fuzz/%.c tests/fuzz/fuzz.h $(LIB_SRC) $(LIB_HDR)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CLANG   $@")
	$(Q)clang $(FUZZ_CFLAGS) -o $@ $< $(LIB_SRC) $(LIBS)

.PHONY: fuzz fuzz-corpus
## fuzz: run every fuzz target for FUZZ_SECONDS (default 60) under libFuzzer, ASan and UBSan
fuzz: deps $(FUZZ_TARGETS:%=build/fuzz/%)
	$(Q)for t in $(FUZZ_TARGETS); do \
	  mkdir -p build/fuzz/corpus-$$t && cp tests/fuzz/corpus/$$t/* build/fuzz/corpus-$$t/ && \
	  echo "== $$t ($(FUZZ_SECONDS) s)" && \
	  build/fuzz/$$t -max_total_time=$(FUZZ_SECONDS) -rss_limit_mb=2048 -malloc_limit_mb=1024 -artifact_prefix=build/fuzz/$$t- \
	    build/fuzz/corpus-$$t > build/fuzz/$$t.log 2>&1; rc=$$?; \
	  grep -E "DONE|SUMMARY|ERROR" build/fuzz/$$t.log | tail -n 3; \
	  [ $$rc -eq 0 ] || { echo "fuzz: $$t failed, see build/fuzz/$$t.log"; exit 1; }; \
	done

## fuzz-corpus: regenerate the committed seed corpora in tests/fuzz/corpus
fuzz-corpus: $(OUT)/fuzz/make_corpus
	$(Q)$(OUT)/fuzz/make_corpus tests/fuzz/corpus

# ---- wasm and js (begin)
# The WebAssembly decoder (wasm/), the npm package dmc-decoder (js/) and the
# test vectors (tests/vectors/); docs/WASM.md explains the choices. js/dist/
# is generated here (and by `npm pack`), never committed, so the wasm cannot
# drift from c/.
EMCC ?= emcc
NODE ?= node
# Debian's emcc runs its JS passes with node and needs Debian's node modules (acorn)
WASM_ENV := NODE_PATH=/usr/share/nodejs
WASM_OUT := build/wasm
# The default modules are built with -DDMC_NO_FAMC -DDMC_NO_PATCHES and
# without FAMC's sources (c/dec/famc_*.c) and patches.c: FAMC's decoder and
# the patches of big meshes would take the default web decoder over its
# size budget, so they live in a second module, the whole decoder, which
# the package loads only for FAMC files and files with patches
# (docs/WASM.md, "Two decoders: the FAMC module")
WASM_SMALL := -DDMC_NO_FAMC -DDMC_NO_PATCHES
WASM_FAMC_SRC := $(filter c/dec/famc_%.c c/dec/patches.c,$(DEC_SRC))
WASM_SRC := $(filter-out $(WASM_FAMC_SRC),$(DEC_SRC)) wasm/malloc.c
# the exports, one by one (js/src/decoder.js calls nothing else)
WASM_EXPORTS := malloc free dmc_status_string dmc_decoder_create dmc_decoder_destroy dmc_decoder_set_memory_limit \
                dmc_decoder_push dmc_decoder_finish dmc_decoder_next dmc_decoder_info \
                dmc_decoder_triangles dmc_decoder_original_index dmc_decoder_segment \
                dmc_decoder_release_segment dmc_decoder_frame_positions dmc_decoder_vertex_map
WASM_COMMA := ,
WASM_EMPTY :=
WASM_SPACE := $(WASM_EMPTY) $(WASM_EMPTY)
# the same determinism flags as the native build: native and wasm decode to the same bits
WASM_CFLAGS := -std=c99 $(WARN) $(FPFLAGS) -DNDEBUG -DDMC_DECODE_ONLY -Iinclude
# -Oz at the link runs Debian's wasm-opt (binaryen) -Oz, which also strips
# names and debug sections (--converge: its passes again until the module
# stops shrinking, 0.25 KB gzipped; then twice --flatten --rereloop -Oz,
# which rebuilds the control flow: 0.25-0.3 KB gzipped; and -Oz once more,
# which the second round leaves room for: 0.11-0.13 KB); malloc and free
# are wasm/malloc.c's (-sMALLOC=none), 0.7 KB gzipped smaller than emmalloc
# (itself 5 KB smaller than dlmalloc); the decoder never reads errno
WASM_PASSES := --converge,--flatten,--rereloop,-Oz,--flatten,--rereloop,-Oz,-Oz
WASM_LDFLAGS := -Oz --no-entry -sSTANDALONE_WASM -sALLOW_MEMORY_GROWTH -sTOTAL_STACK=1MB \
                -sINITIAL_MEMORY=4MB -sMALLOC=none -sSUPPORT_ERRNO=0 -sBINARYEN_EXTRA_PASSES=$(WASM_PASSES) \
                -sEXPORTED_FUNCTIONS=$(subst $(WASM_SPACE),$(WASM_COMMA),$(strip $(WASM_EXPORTS:%=_%)))
# WASM_SIMD=1: also build with -msimd128; WASM_SIMD_DEFAULT=true:
# createDecoder() picks it where the engine validates it (set from the
# measurements in docs/WASM.md; `make wasm-bench` repeats them)
WASM_SIMD ?= 1
WASM_SIMD_DEFAULT ?= true
# the SIMD build also has bulk memory (memcpy and memset are memory.copy and
# memory.fill, not emscripten's functions) and sign extension: 0.3 KB
# gzipped; every engine with SIMD has both, and the loader's probe checks
# the three (js/src/decoder.js)
WASM_SIMD_ARCH := -msimd128 -mbulk-memory -msign-ext
WASM_DEFAULT_BIN := $(WASM_OUT)/dmc_decoder.wasm $(if $(filter 1,$(WASM_SIMD)),$(WASM_OUT)/dmc_decoder_simd.wasm)
# the FAMC module: scalar only, for every engine (SIMD decodes FAMC files
# 7% faster, not worth a fourth file: docs/WASM.md)
WASM_FAMC_BIN := $(WASM_OUT)/dmc_decoder_famc.wasm
WASM_BIN := $(WASM_DEFAULT_BIN) $(WASM_FAMC_BIN)
# -Oz everywhere: a page fetches the wasm (against -Os/-O2 it costs 4-8% of
# decode time and saves 2.4 and 11.6 KB gzipped). The SIMD build compiles
# the per-frame sum (dmc_decoder_frame_positions, what a player pays every
# frame) at -O2, where clang's loop vectorizer runs: 3x faster frames for
# 0.3 KB (docs/WASM.md)
WASM_HOT := c/dec/reconstruct.c
JS_DIST := $(addprefix js/dist/,index.mjs index.cjs embedded.mjs embedded.cjs dmc_decoder.js index.d.mts index.d.cts dmc_decoder.d.ts \
             $(notdir $(WASM_BIN)))

.PHONY: bench-scale wasm js vectors wasm-bench wasm-sizes js-clean

## wasm: the decoder as standalone WebAssembly: scalar and SIMD without FAMC, the FAMC module (build/wasm/)
wasm: $(WASM_BIN)

# objects: build/wasm/default/{scalar,simd}/ (with $(WASM_SMALL)), build/wasm/famc/scalar/
$(WASM_OUT)/default/scalar/%.o: %.c $(DEC_HDR)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  EMCC    $<")
	$(Q)$(WASM_ENV) $(EMCC) $(WASM_CFLAGS) $(WASM_SMALL) $(INC_dec) -Oz -c $< -o $@

$(WASM_OUT)/default/simd/%.o: %.c $(DEC_HDR)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  EMCC    $< (simd)")
	$(Q)$(WASM_ENV) $(EMCC) $(WASM_CFLAGS) $(WASM_SMALL) $(INC_dec) $(if $(filter $<,$(WASM_HOT)),-O2,-Oz) $(WASM_SIMD_ARCH) -c $< -o $@

$(WASM_OUT)/famc/scalar/%.o: %.c $(DEC_HDR)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  EMCC    $< (famc)")
	$(Q)$(WASM_ENV) $(EMCC) $(WASM_CFLAGS) $(INC_dec) -Oz -c $< -o $@

$(WASM_OUT)/dmc_decoder.wasm $(WASM_OUT)/dmc_decoder_famc.wasm: WASM_ARCH :=
$(WASM_OUT)/dmc_decoder_simd.wasm: WASM_ARCH := $(WASM_SIMD_ARCH)
$(WASM_OUT)/dmc_decoder.wasm: $(WASM_SRC:%.c=$(WASM_OUT)/default/scalar/%.o)
$(WASM_OUT)/dmc_decoder_simd.wasm: $(WASM_SRC:%.c=$(WASM_OUT)/default/simd/%.o)
$(WASM_OUT)/dmc_decoder_famc.wasm: $(DEC_SRC:%.c=$(WASM_OUT)/famc/scalar/%.o) $(WASM_OUT)/famc/scalar/wasm/malloc.o
# (and the Makefile: the objects are secondary, .SECONDARY above, so a
# module built with other flags or sources is relinked only through it)
$(WASM_BIN): wasm/layout_check.c Makefile
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(WASM_ENV) $(EMCC) $(WASM_CFLAGS) $(WASM_ARCH) -fsyntax-only wasm/layout_check.c
	$(Q)$(WASM_ENV) $(EMCC) $(WASM_ARCH) $(filter %.o,$^) $(WASM_LDFLAGS) -o $@.tmp.wasm
	$(Q)mv $@.tmp.wasm $@

## js: the npm package dmc-decoder in js/ (js/dist/: ESM, CommonJS, classic script, wasm, types)
js: $(JS_DIST)

$(JS_DIST) &: $(WASM_BIN) wasm/pack.mjs $(wildcard js/src/*.js) js/src/index.d.ts
	@$(if $(Q),echo "  PACK    js/dist")
	$(Q)$(NODE) wasm/pack.mjs --wasm $(WASM_OUT)/dmc_decoder.wasm --famc $(WASM_OUT)/dmc_decoder_famc.wasm \
	  $(if $(filter 1,$(WASM_SIMD)),--simd $(WASM_OUT)/dmc_decoder_simd.wasm --simd-default $(WASM_SIMD_DEFAULT)) \
	  --version $(VERSION) --src js/src --out js/dist $(if $(Q),> /dev/null)

# dmc-decoder/three: js/src/three.js and its types, shipped as they are (an ES
# module beside index.mjs, which it imports; three is a peer dependency)
JS_THREE := js/dist/three.mjs js/dist/three.d.mts
js: $(JS_THREE)
js/dist/three.mjs: js/src/three.js | $(JS_DIST)
	$(Q)cp $< $@
js/dist/three.d.mts: js/src/three.d.ts | $(JS_DIST)
	$(Q)cp $< $@

## vectors: regenerate tests/vectors/ (only when the decoder's output changes on purpose)
vectors: $(OUT)/vectors/make_vectors
	$(Q)$(OUT)/vectors/make_vectors tests/vectors

$(OUT)/vectors/make_vectors: tests/vectors/make_vectors.c tests/vectors/vectors.h $(OUT)/lib/libdmc.a
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALL_CFLAGS) -Itests/vectors $(ALL_LDFLAGS) -o $@ $< $(OUT)/lib/libdmc.a $(LIBS)

$(OUT)/tests/test_vectors: tests/vectors/vectors.h

$(OUT)/vectors/decode_time: wasm/bench/decode_time.c tests/vectors/vectors.h $(OUT)/lib/libdmc.a
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALL_CFLAGS) $(ALL_LDFLAGS) -o $@ $< $(OUT)/lib/libdmc.a $(LIBS)

## wasm-bench: sizes and decode times native vs wasm (scalar, SIMD), into docs/WASM.md; pdance from ../shared/data
wasm-bench: js $(OUT)/bin/dmcenc $(OUT)/vectors/decode_time
	$(Q)OUT=$(OUT) sh wasm/bench/run.sh

## wasm-sizes: only the size table of docs/WASM.md, from js/dist (what a page fetches, raw and gzip -9)
wasm-sizes: js
	$(Q)$(NODE) wasm/bench/sizes.mjs --write docs/WASM.md

js-clean:
	rm -rf js/dist

# the tests need js/dist; the vector generator and the bench tool are built
# (not run) so that they cannot rot
test: js $(OUT)/vectors/make_vectors $(OUT)/vectors/decode_time
clean: js-clean
# ---- wasm and js (end)

# ---- gltf (begin)
# glTF in and out (c/io/io_gltf.cpp, gltf_scene.cpp, gltf_compact.cpp, the only C++: the bridge to Debian's
# libtinygltf behind the C interface c/io/io_gltf.h; encoder side, never in the
# wasm build). LIBS above links -ltinygltf -lstdc++ for it.
CXX ?= g++
GLTF_CXXFLAGS := -std=c++14 $(WARN) $(FPFLAGS) $(OPT) -fPIC -Iinclude -I/usr/include/stb $(CXXFLAGS)
GLTF_OBJ := $(OUT)/obj/c/io/io_gltf.o $(OUT)/obj/c/io/gltf_scene.o $(OUT)/obj/c/io/gltf_compact.o

$(GLTF_OBJ): $(OUT)/obj/c/io/%.o: c/io/%.cpp c/io/io_gltf.h c/io/gltf_bake.h c/common/internal.h $(PUB_HDR)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CXX     $<")
	$(Q)$(CXX) $(GLTF_CXXFLAGS) $(INC_io) -c $< -o $@

$(OUT)/lib/libdmc.a $(OUT)/lib/libdmc.so: $(GLTF_OBJ)

# the fuzz targets compile LIB_SRC themselves; the bridge comes as an object
# (linked by the C driver: no C++ UBSan runtime, so no vptr/function checks)
GLTF_FUZZ_OBJ := build/fuzz/io_gltf.o build/fuzz/gltf_scene.o build/fuzz/gltf_compact.o
$(GLTF_FUZZ_OBJ): build/fuzz/%.o: c/io/%.cpp c/io/io_gltf.h c/io/gltf_bake.h c/common/internal.h $(PUB_HDR)
	@mkdir -p $(dir $@)
	$(Q)clang++ -std=c++14 -O1 -g -fsanitize=address,undefined -fno-sanitize=vptr,function -Iinclude $(INC_io) -I/usr/include/stb -c $< -o $@
$(FUZZ_TARGETS:%=build/fuzz/%): $(GLTF_FUZZ_OBJ)
$(FUZZ_TARGETS:%=build/fuzz/%): LIBS += $(GLTF_FUZZ_OBJ)

# dmcdec's glTF output checked by others' code (tests/js/gltf_output.test.mjs):
# Khronos' glTF-Validator and three.js's GLTFLoader, from npm into build/; the
# test skips itself when they could not be installed (no network)
GLTF_NODE := build/node-gltf
GLTF_NPM  := gltf-validator@2.0.0-dev.3.10 three@0.160.1
.PHONY: gltf-node gltf-check
## gltf-node: install glTF-Validator and three.js into build/node-gltf (for the glTF output test)
gltf-node:
	$(Q)[ -f $(GLTF_NODE)/node_modules/three/package.json ] && [ -d $(GLTF_NODE)/node_modules/gltf-validator ] || \
	  npm install --no-audit --no-fund --no-save --prefix $(GLTF_NODE) $(GLTF_NPM) > /dev/null 2>&1 || \
	  echo "gltf-node: npm install failed; the glTF output checks will be skipped"
## gltf-check: validate and play dmcdec's GLB output (glTF-Validator, three.js); needs ../shared/data/gltf
gltf-check: all js gltf-node
	$(Q)OUT=$(OUT) node --test tests/js/gltf_output.test.mjs
test: gltf-node
# ---- gltf (end)
# ---- web (begin)
# The web player (examples/web), its browser tests (tests/browser) and its
# benchmark (tests/bench/web_first_frame.mjs). npm packages, pinned, go into
# build/node (never global): playwright-core drives Debian's chromium (no
# downloaded browser); three, meshoptimizer and gltfpack are for the
# glTF comparison of the benchmark and the three.js example.
NPM ?= npm
WEB_NPM_DIR := build/node
WEB_NPM_PKGS := playwright-core@1.66.0 three@0.187.0 meshoptimizer@1.3.0 gltfpack@1.3.0

.PHONY: web-npm web-test web-bench

## web-npm: install the pinned npm packages of the browser tests and benchmark into build/node
web-npm:
	@mkdir -p $(WEB_NPM_DIR)
	$(Q)if [ "$$(cat $(WEB_NPM_DIR)/.installed 2>/dev/null)" != "$(WEB_NPM_PKGS)" ]; then \
	  command -v $(NPM) > /dev/null || { echo "web-npm: npm is missing (it comes with nodejs)"; exit 1; }; \
	  echo "  NPM     $(WEB_NPM_PKGS)"; \
	  $(NPM) install --prefix $(WEB_NPM_DIR) --no-save --no-audit --no-fund --loglevel=error $(WEB_NPM_PKGS) > /dev/null && \
	  echo "$(WEB_NPM_PKGS)" > $(WEB_NPM_DIR)/.installed; \
	fi

## web-test: only the browser tests (headless chromium, build/browser/ has the screenshots)
web-test: all js web-npm
	$(Q)OUT=$(OUT) $(NODE) --test --test-reporter=spec tests/browser/*.test.mjs

## web-bench: time to first frame at 10 Mbit/s, dmc against gltfpack'd morph targets; playback fps
web-bench: all js web-npm
	$(Q)OUT=$(OUT) $(NODE) tests/bench/web_first_frame.mjs

# for `make test` a failed npm install (no network) is not fatal: the
# browser suite then reports its tests as skipped, saying why
.PHONY: web-npm-for-test
web-npm-for-test:
	$(Q)$(MAKE) --no-print-directory web-npm || echo "web-npm: npm install failed; the browser tests will be skipped"
test: web-npm-for-test
# ---- web (end)
# ---- conn (begin)
# Draco's Edgebreaker on the shared meshes, for docs/BENCHMARKS.md
# ("Connectivity"); draco3d (npm) goes into build/draco and serves only this.
DRACO_DIR := build/draco
.PHONY: draco-bench
## draco-bench: Draco Edgebreaker bits per vertex on ../shared/data/seq (installs draco3d into build/draco)
draco-bench:
	$(Q)mkdir -p $(DRACO_DIR) && [ -d $(DRACO_DIR)/node_modules/draco3d ] || \
	  (cd $(DRACO_DIR) && npm install --no-audit --no-fund draco3d@1.5.7 > npm.log)
	$(Q)NODE_PATH=$(DRACO_DIR)/node_modules node tests/bench/draco_connectivity.js ../shared/data/seq
# ---- conn (end)
# ---- bench (begin)
# `make bench` also compares dmc with gltfpack, Draco and naive coding
# (tests/bench/compare.mjs; docs/BENCHMARKS.md says how). The peers are npm
# packages pinned in tests/bench/package.json, installed into build/bench/node
# (never globally); the wasm timings need js/dist, the native ones
# decode_time. QUICK=1: only the comparison, on pcow, in a few minutes.
BENCH_NODE := build/bench/node

$(BENCH_NODE)/node_modules/.dmc-installed: tests/bench/package.json
	@mkdir -p $(BENCH_NODE)
	@$(if $(Q),echo "  NPM     $(BENCH_NODE) (gltfpack, meshoptimizer, draco3d)")
	$(Q)cp tests/bench/package.json $(BENCH_NODE)/package.json
	$(Q)cd $(BENCH_NODE) && npm install --no-audit --no-fund --no-package-lock --loglevel=error $(if $(Q),> /dev/null)
	$(Q)touch $@

bench: js $(OUT)/vectors/decode_time $(BENCH_NODE)/node_modules/.dmc-installed

# `make test` runs the peers' round trips (tests/bench/tools.test.mjs) too; a
# failed install (no network) is not fatal here: those tests then report a
# skip, which tests/run.sh counts as a failure under CI
.PHONY: bench-npm-for-test
bench-npm-for-test:
	$(Q)$(MAKE) --no-print-directory $(BENCH_NODE)/node_modules/.dmc-installed || \
	  echo "bench-npm: npm install failed; the peers' round trips will be skipped"
test: bench-npm-for-test
# ---- bench (end)
# ---- mutants (begin)
# The mutation check (issue 22; docs/TESTING.md): each one-line mutation of
# c/ in tests/mutants/mutants.txt applied to a scratch copy of the tree
# (build/mutants/src), built with this BUILD's flags and run against the
# suites, cheapest first, until a test fails. MUTANTS=id1,id2 runs only
# those; FULL=1 runs every suite for every mutant. Results in
# build/mutants/results.md; fails if a mutant survives.
MUTANTS_COMMA := ,
.PHONY: mutants
## mutants: mutation check: each mutant of tests/mutants/mutants.txt must fail a test (MUTANTS=ids, FULL=1)
mutants:
	$(Q)BUILD=$(BUILD) SANITIZE=$(SANITIZE) FULL=$(FULL) sh tests/mutants/run.sh $(subst $(MUTANTS_COMMA), ,$(MUTANTS))
# ---- mutants (end)
