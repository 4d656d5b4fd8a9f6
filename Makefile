# Plain Makefile: one object folder per build flavour, -MMD dependencies.
#   make            release build of ./r
#   make check      unit tests (Check) and CLI tests (pytest), normal and ASan+UBSan
#                   builds, the kd-tree's tests in the float build (build/float), the
#                   thread-count and one render test under TSan (build/tsan); built
#                   with -Werror (make WERROR=0 check to let warnings pass)
#   make unit SUITE=kd [CASE=...]   one Check suite (or test case) of the release build
#   python3 -m pytest tests/cli/test_stage.py -k environment --r build/asan/r
#                   one CLI test (or file) on one binary (--r, default ./r)
#   make tsan-tests  the thread-count test, the pilot's and one render test under TSan
#   make material-check  no file in src/transport but bsdf.c reads a material's
#                   coefficients (part of make check)
#   make format-check  which files of src/, include/, tests/unit/ differ from
#                   .clang-format (part of make check); make format rewrites them
#   make fuzz       libFuzzer harnesses of every input format (clang): build/fuzz/fuzz_*
#   make fuzz-run FUZZ_SECONDS=600   each of them for that long (tools/fuzz-all)
#   make check-slurm  the farm tests, failing (not skipping) where Slurm cannot run
CC      ?= cc
STD     := -std=c99 -D_POSIX_C_SOURCE=200809L
WARN    := -Wall -Wextra -pedantic -Wshadow -Wstrict-prototypes -Wmissing-prototypes
# make check (what CI runs, through .ci/run) turns warnings into errors; plain
# make does not, so that a newer compiler's new warning does not stop a build
ifneq ($(filter check test,$(MAKECMDGOALS)),)
WERROR ?= 1
export WERROR
endif
ifeq ($(WERROR),1)
WARN    += -Werror
endif
# -fno-math-errno: sqrt inlines as one instruction instead of a libm call
# for negative arguments (no result changes: nothing reads errno); -O3:
# the same pixels, about 1 % faster on the path tracer (doc/performance.md)
CFLAGS_release := -O3 -g -fno-math-errno
CFLAGS_asan    := -O1 -g -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all
LDFLAGS_asan   := -fsanitize=address,undefined
# ThreadSanitizer: the frame's worker threads (make check runs the thread-count
# test and one render test under it)
CFLAGS_tsan    := -O1 -g -fsanitize=thread -fno-omit-frame-pointer
LDFLAGS_tsan   := -fsanitize=thread
# the thesis' single precision in the kd-tree and triangle test (kd.h)
CFLAGS_float   := -O2 -g -DKD_FLOAT
# OpenEXR's headers use C11 anonymous unions: included as system headers
EXR_CFLAGS := $(patsubst -I%,-isystem %,$(shell pkg-config --cflags OpenEXR 2>/dev/null || echo -I/usr/include/OpenEXR))
LIBS    := -ljpeg -lpng -lstb -lOpenEXRCore-3_1 -lOSMesa -lpthread -lm

# src/ by layer (doc/design.md); include/ the library's public API (render.h
# and what it needs), the only headers the driver sees; the library, the
# tests and the tools see every layer's headers
DRIVER_SRC := $(wildcard src/driver/*.c)
LIB_SRC := $(filter-out $(DRIVER_SRC),$(wildcard src/*/*.c))
LAYER_INC := $(patsubst %/,-I%,$(sort $(dir $(wildcard src/*/*.h))))
INC := -Iinclude $(LAYER_INC)
TEST_SRC := $(wildcard tests/unit/*.c)
CHECK_LIBS := $(shell pkg-config --libs check 2>/dev/null || echo -lcheck)
L3DS_LIBS := $(shell pkg-config --libs lib3ds 2>/dev/null || echo -l3ds)

.PHONY: FORCE all check test unit unit-tests unit-release unit-asan unit-float unit-thesis cli-tests cli-release cli-asan cli-thesis tsan-tests format-check material-check format check-slurm fuzz fuzz-run clean defaults-cfg scenes bench bench-mitsuba bench-ppm doc-images pt-convergence pm-measure kernel-bias tf-measure convergence leave-out fireflies gallery

all: r

FORCE:

# build/<flavour>/flags holds the compile line's flags; it is rewritten only
# when they change (plain make, then make check's -Werror), and every object
# of the flavour depends on it, so objects never outlive the flags that made
# them (CI builds from clean with -Werror: a warning must show here too)
define flavour
build/$(1)/flags: FORCE
	@mkdir -p $$(dir $$@)
	@echo '$$(CC) $$(STD) $$(WARN) $$(CFLAGS_$(1)) $$(LDFLAGS_$(1))' | cmp -s - $$@ || \
		echo '$$(CC) $$(STD) $$(WARN) $$(CFLAGS_$(1)) $$(LDFLAGS_$(1))' > $$@
build/$(1)/%.o: %.c build/$(1)/flags
	@mkdir -p $$(dir $$@)
	$$(CC) $$(STD) $$(WARN) $$(CFLAGS_$(1)) $$(INC) -Itests/ref $$(EXR_CFLAGS) -MMD -MP -c $$< -o $$@
build/$(1)/librender.a: $$(patsubst %.c,build/$(1)/%.o,$$(LIB_SRC))
	@rm -f $$@
	ar rcs $$@ $$^
build/$(1)/r: $$(patsubst %.c,build/$(1)/%.o,$$(DRIVER_SRC)) build/$(1)/librender.a
	$$(CC) $$(LDFLAGS_$(1)) -o $$@ $$^ $$(LIBS)
build/$(1)/unit: $$(patsubst %.c,build/$(1)/%.o,$$(TEST_SRC) tests/ref/lib3ds_fix.c) build/$(1)/librender.a
	$$(CC) $$(LDFLAGS_$(1)) -o $$@ $$^ $$(CHECK_LIBS) $$(L3DS_LIBS) $$(LIBS)
endef
$(eval $(call flavour,release))
$(eval $(call flavour,asan))
$(eval $(call flavour,float))
$(eval $(call flavour,tsan))

# the driver: the public API and its own headers only
$(foreach f,release asan float tsan,build/$(f)/src/driver/%.o): INC := -Iinclude -Isrc/driver

# lib3ds' headers declare functions without prototypes
build/release/tests/%.o build/asan/tests/%.o build/float/tests/%.o build/tsan/tests/%.o: WARN += -Wno-strict-prototypes

build/release/l3ds_info: build/release/tests/ref/l3ds_info.o build/release/tests/ref/lib3ds_fix.o
	$(CC) -o $@ $^ $(L3DS_LIBS) $(LIBS)

r: build/release/r
	cp $< $@

# One make of the builds and the test runs, as many jobs as cores (-O: each
# job's output together): a test run starts as soon as its binaries are
# built, and a pytest run keeps about one core busy (it waits on processes
# starting and on files), so builds and runs share the cores.  Serially the
# runs alone took 10 minutes of CI's 2 cores (the builds 3.5 more).
CHECK_RUNS := unit-release cli-release unit-asan cli-asan unit-float unit-thesis cli-thesis \
              tsan-tests
check test: format-check material-check
	$(MAKE) -j$(shell nproc 2>/dev/null || echo 2) -O $(CHECK_RUNS)

unit-tests: unit-release unit-asan unit-float unit-thesis

unit-release: build/release/unit
	build/release/unit

unit-asan: build/asan/unit
	CK_FORK=no ASAN_OPTIONS=detect_leaks=1 build/asan/unit

unit-float: build/float/unit
	CK_RUN_SUITE=kd build/float/unit

unit-thesis: build/release/unit
	for s in surface bsdf pt photon mc; do R_PROFILE=thesis CK_RUN_SUITE=$$s build/release/unit || exit 1; done

# one suite (CK_RUN_SUITE) or one test case (CK_RUN_CASE) of the release
# build's unit tests: make unit SUITE=kd, make unit SUITE=tf CASE=tf
unit: build/release/unit
	$(if $(SUITE),CK_RUN_SUITE=$(SUITE)) $(if $(CASE),CK_RUN_CASE=$(CASE)) build/release/unit

# The command-line tests run on pytest (tests/cli/conftest.py: --r is the
# binary under test; one test alone: python3 -m pytest tests/cli/test_stage.py
# -k environment).  Debian's python3-pytest is /usr/bin/python3's; a python3
# earlier on PATH that has its own pytest may run them instead.
PYTEST := $(shell python3 -c 'import pytest' 2>/dev/null && echo python3 || echo /usr/bin/python3) -m pytest
CLI := tests/cli
# every file on ./r (test_stability.py's wall case also on the float build)
CLI_RELEASE := test_cli test_messages test_render test_stage test_stability test_batch test_auto \
               test_farm test_preview test_faults test_colour test_hostile test_memory \
               test_fuzzed test_scales test_longwork test_error test_maps
# the files that the ASan+UBSan build runs (their slow cases left out there)
CLI_ASAN := test_cli test_messages test_stage test_batch test_auto test_faults test_colour test_preview \
            test_stability test_hostile test_memory test_fuzzed test_scales test_longwork \
            test_error test_maps

cli-tests: cli-release cli-asan cli-thesis

cli-release: r build/float/r build/release/l3ds_info
	$(PYTEST) $(patsubst %,$(CLI)/%.py,$(CLI_RELEASE)) --r ./r --r-float build/float/r

cli-asan: build/asan/r build/release/l3ds_info
	$(PYTEST) $(patsubst %,$(CLI)/%.py,$(CLI_ASAN)) --r build/asan/r

# the stiff cases and analytic values in the thesis' profile too: a
# default.cfg in the working directory sets it for every run
cli-thesis: r
	mkdir -p build/thesis && echo "profile thesis" > build/thesis/default.cfg
	cd build/thesis && $(PYTEST) $(CURDIR)/$(CLI)/test_stability.py --r $(CURDIR)/r

# the frame's worker threads under ThreadSanitizer: the image is the same
# bits for any --threads (every mode), and the environment's analytic values
# in every mode; a reported race fails the run (TSAN_OPTIONS=halt_on_error=1)
tsan-tests: build/tsan/r
	$(PYTEST) $(CLI)/test_render.py::test_threads_same_bits \
	    $(CLI)/test_auto.py::test_choice_reproducible \
	    $(CLI)/test_stage.py::test_environment \
	    $(CLI)/test_stage.py::test_environment_background --r build/tsan/r

# .clang-format over the C sources of src/, include/ and tests/unit/:
# format-check lists the files that differ (and by how many lines) and fails
# if any does (make check runs it first); format rewrites them in place.
FORMAT_FILES = $(sort $(wildcard src/*/*.[ch] include/*.[ch] tests/unit/*.[ch]))
CLANG_FORMAT ?= clang-format
format-check:
	@command -v $(CLANG_FORMAT) >/dev/null || \
	    { echo "format-check: no clang-format (tools/install-deps installs it)" >&2; exit 2; }
	@n=0; l=0; for f in $(FORMAT_FILES); do \
	    d=$$($(CLANG_FORMAT) --style=file "$$f" | diff "$$f" - | grep -c '^[<>]'); \
	    if [ "$$d" -gt 0 ]; then echo "$$f: $$d lines differ"; n=$$((n+1)); l=$$((l+d)); fi; \
	done; \
	echo "format-check: $$n of $(words $(FORMAT_FILES)) files, $$l lines differ from .clang-format" \
	    "(make format rewrites them)"; \
	[ $$n -eq 0 ]

format:
	$(CLANG_FORMAT) --style=file -i $(FORMAT_FILES)

# One material model (doc/design.md): in src/transport only bsdf.c reads a
# material's coefficients (kd, ks, kr, kt, as scene_material or a bsdf's
# k[BSDF_...]); the integrators ask bsdf.h.  Input, scene building, the
# preview and --info (src/input, src/scene, src/render) may read them.
MATERIAL_READ := (->|\.)(kd|ks|ks_raw|kr|kt)\b|(->|\.)k\[BSDF_
material-check:
	@if grep -nE '$(MATERIAL_READ)' $(filter-out src/transport/bsdf.c,$(wildcard src/transport/*.[ch])); then \
	    echo "material-check: the lines above read a material's kd/ks/kr/kt outside" \
	        "src/transport/bsdf.c: ask bsdf.h instead (doc/design.md, Adding a lobe)" >&2; exit 1; \
	fi; echo "material-check: no file in src/transport but bsdf.c reads kd/ks/kr/kt"

# tools/farm-parallel and tools/farm-slurm under faults; make check skips
# the Slurm part where Slurm is not installed, this fails there
check-slurm: r
	R_SLURM=1 $(PYTEST) $(CLI)/test_farm.py::test_slurm --r ./r

# libFuzzer harnesses, one per input format (tests/fuzz/fuzz_*.c, doc/fuzzing.md):
# clang, the library built once for them (build/fuzz/librender.a) with the
# fuzzer's coverage, ASan and UBSan; make fuzz-run runs each for FUZZ_SECONDS
# (tools/fuzz-all: corpora, artifacts and logs under /tmp/r-fuzz)
FUZZ_HARNESSES := $(patsubst tests/fuzz/%.c,build/fuzz/%,$(wildcard tests/fuzz/fuzz_*.c))
CFLAGS_fuzz  := -O1 -g -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
LDFLAGS_fuzz := -fsanitize=fuzzer,address,undefined
build/fuzz/%: CC := clang
$(eval $(call flavour,fuzz))
FUZZ_SECONDS ?= 600
fuzz: $(FUZZ_HARNESSES)
build/fuzz/fuzz_%: tests/fuzz/fuzz_%.c tests/fuzz/fuzz.h build/fuzz/librender.a build/fuzz/flags
	$(CC) $(STD) $(WARN) $(CFLAGS_fuzz) $(LDFLAGS_fuzz) $(INC) $(EXR_CFLAGS) -o $@ $< \
	    build/fuzz/librender.a $(LIBS)
# make fuzz-run FUZZ_SECONDS=600 [FUZZ="cfg tex"]: the harnesses named (default all)
fuzz-run: r fuzz
	tools/fuzz-all --no-build --seconds $(FUZZ_SECONDS) $(FUZZ)

bench: r build/release/bench_rt build/release/bench_knn
	python3 tools/bench.py
	python3 tools/perf.py
	$(MAKE) bench-mitsuba

# benchmark-only: Mitsuba 3 in a virtual environment (tools/install-deps bench);
# the path tracer against it on three Cornell boxes, into doc/mitsuba.md
bench-mitsuba: r
	python3 tools/mitsuba_bench.py
	$(MAKE) bench-ppm

# benchmark-only: progressive photon mapping against both path tracers and
# the frames' own error estimate (doc/progressive.md; Mitsuba's environment)
bench-ppm: r
	python3 tools/ppm_bench.py

build/release/kernel_bias: build/release/tools/kernel_bias.o build/release/librender.a
	$(CC) -o $@ $^ $(LIBS)

# benchmark-only: Intel Embree 3 (tools/install-deps bench)
build/release/tools/bench_rt.o: WARN += -Wno-pedantic
build/release/bench_rt: build/release/tools/bench_rt.o build/release/librender.a
	$(CC) -o $@ $^ -lembree3 $(LIBS)

# benchmark-only: nanoflann (C++, header-only)
build/release/bench_knn: tools/bench_knn.cpp build/release/librender.a
	$(CXX) -std=c++17 -O2 -g -Wall -Wextra $(INC) -o $@ $^ $(LIBS)

kernel-bias: build/release/kernel_bias
	build/release/kernel_bias

tf-measure: r
	python3 tools/tf_measure.py

convergence: r
	tools/convergence --demo

# what the structural leave-out saves, then what RM_AUTO keeps against every
# fixed mode (at 160x160, and the cheapest files at the default 512x512)
leave-out: r
	python3 tools/leave_out_measure.py
	python3 tools/auto_measure.py --res 160 --runs 3
	python3 tools/auto_measure.py --res 512 --runs 3 --tag 512 \
	    --only CameraRoll,Rotating,TargetCamera,cube_with,cubes_with,fels,test1
	python3 tools/auto_measure.py --aa --res 320 --runs 3 --tag aa

fireflies: r
	python3 tools/firefly_measure.py

pm-measure: r
	python3 tools/pm_measure.py

pt-convergence: r
	python3 tools/pt_convergence.py

doc-images: r
	tools/doc-images

# doc/gallery.md: every bundled and real test file with the defaults, beside its preview
gallery: r
	tools/gallery

scenes:
	python3 tools/mk3ds.py scenes

defaults-cfg: r
	./r --print-defaults > cfg/default.cfg

clean:
	rm -rf build r

-include $(shell find build -name '*.d' 2>/dev/null)
