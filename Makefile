# crawl6 front door: drives CMake out of tree (build/host, build/asan, build/armhf).
# `make V=1 ...` shows the compiler commands.
.DELETE_ON_ERROR:
.PHONY: all deps build test test-host test-asan test-armhf fuzz cross bench sim tables deb deploy clean help

BUILD   ?= build
HOSTDIR := $(BUILD)/host
ASAN    := $(BUILD)/asan
ARMHF   := $(BUILD)/armhf
FUZZ    := $(BUILD)/fuzz
JOBS    ?= $(shell nproc)
CMAKE_GEN := -G Ninja
ifeq ($(V),1)
  VERBOSE_FLAG := -v
  CTEST_VERBOSE := -V
endif
CTEST := ctest --output-on-failure $(CTEST_VERBOSE) -j $(JOBS)

all: build

help:
	@echo "make          host build ($(HOSTDIR))"
	@echo "make test     all tests: host, host under ASan+UBSan, armhf under qemu-arm"
	@echo "make fuzz     libFuzzer harnesses, FUZZ_S seconds each (default 30; clang, $(FUZZ))"
	@echo "make cross    armhf build for the BeagleBone ($(ARMHF))"
	@echo "make bench    benchmarks, figures printed"
	@echo "make sim      host simulation walking the default gait"
	@echo "make tables   rerun the gait search and regenerate the compiled-in gait tables"
	@echo "make deb      armhf Debian package in $(BUILD)/deb"
	@echo "make deploy HOST=user@host   install the package on the BeagleBone over ssh"
	@echo "make deps     install missing Debian packages (root or sudo)"

deps:
	@sh tools/install-deps.sh

$(HOSTDIR)/build.ninja: CMakeLists.txt | deps
	cmake -S . -B $(HOSTDIR) $(CMAKE_GEN) -DCMAKE_BUILD_TYPE=RelWithDebInfo

$(ASAN)/build.ninja: CMakeLists.txt | deps
	cmake -S . -B $(ASAN) $(CMAKE_GEN) -DCMAKE_BUILD_TYPE=Debug -DCRAWL6_SANITIZE=ON

$(ARMHF)/build.ninja: CMakeLists.txt toolchain.cmake | deps
	cmake -S . -B $(ARMHF) $(CMAKE_GEN) -DCMAKE_TOOLCHAIN_FILE=$(CURDIR)/toolchain.cmake \
	  -DCMAKE_BUILD_TYPE=RelWithDebInfo

build: $(HOSTDIR)/build.ninja
	cmake --build $(HOSTDIR) -j $(JOBS) $(VERBOSE_FLAG)

cross: $(ARMHF)/build.ninja
	cmake --build $(ARMHF) -j $(JOBS) $(VERBOSE_FLAG)

test-host: build
	cd $(HOSTDIR) && $(CTEST)

test-asan: $(ASAN)/build.ninja
	cmake --build $(ASAN) -j $(JOBS) $(VERBOSE_FLAG)
	cd $(ASAN) && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 $(CTEST) -LE no-asan

test-armhf: cross
	cd $(ARMHF) && $(CTEST)

# libFuzzer harnesses of tests/fuzz (clang, ASan+UBSan): each runs FUZZ_S seconds on a copy of
# its seed corpus; `make fuzz FUZZ_S=3600` for a long run. FUZZ_SEED=1 (default) replays the
# same inputs every run, as `make test` wants; FUZZ_SEED=0 lets libFuzzer pick (exploration).
FUZZ_S  ?= 30
FUZZ_SEED ?= 1
FUZZERS := fuzz_control_protocol fuzz_config fuzz_calibration fuzz_gait_table
$(FUZZ)/build.ninja: CMakeLists.txt | deps
	CC=clang CXX=clang++ cmake -S . -B $(FUZZ) $(CMAKE_GEN) -DCMAKE_BUILD_TYPE=Debug -DCRAWL6_FUZZ=ON

fuzz: $(FUZZ)/build.ninja
	cmake --build $(FUZZ) -j $(JOBS) $(VERBOSE_FLAG) --target fuzzers
	@FUZZ_SEED=$(FUZZ_SEED) sh tests/fuzz/run_fuzzers.sh $(FUZZ) $(FUZZ_S) $(FUZZERS)

test: test-host test-asan test-armhf fuzz
	@echo "make test: host, asan and armhf suites and the fuzz runs passed"

# bench_daemon also counts the armhf build's instructions per tick under qemu-arm: needs `cross`.
bench: build cross
	@set -e; found=0; for b in $(HOSTDIR)/tests/bench/bench_*; do \
	  [ -x "$$b" ] || continue; found=1; echo "== $$(basename $$b)"; \
	  CRAWL6_ARMHF_BUILD=$(abspath $(ARMHF)) "$$b"; done; \
	[ $$found = 1 ] || echo "bench: no benchmarks built yet"

sim: build
	@if [ -x $(HOSTDIR)/host_sim/crawl6-sim ]; then $(HOSTDIR)/host_sim/crawl6-sim; \
	else echo "sim: crawl6-sim was not built (it needs libmujoco-dev: make deps)" >&2; exit 1; fi

# Gait search -> tables/selection.json -> tables/generated/builtin_tables.cpp. Rerun after
# changing the robot description; the configuration table is cached in $(BUILD)/tables.
ROBOT ?= gait/robots/reference.json
tables: build
	@mkdir -p $(BUILD)/tables
	$(HOSTDIR)/tools/gait/crawl6-gait configs --robot $(ROBOT) --out $(BUILD)/tables/configs.bin
	$(HOSTDIR)/tools/tablegen/crawl6-tablegen select --robot $(ROBOT) --configs $(BUILD)/tables/configs.bin --requests tables/gaits.json --out tables/selection.json
	$(HOSTDIR)/tools/tablegen/crawl6-tablegen generate --robot $(ROBOT) --selection tables/selection.json --out tables/generated/builtin_tables.cpp
	cmake --build $(HOSTDIR) -j $(JOBS)

# +git<commits>.<hash>: the commit count makes a newer build sort newer for dpkg.
VERSION := 0.1.0+git$(shell git rev-list --count HEAD 2>/dev/null || echo 0).$(shell git rev-parse --short HEAD 2>/dev/null || echo unknown)
deb: cross
	@sh tools/deb/build-deb.sh $(ARMHF) $(BUILD)/deb $(VERSION)

# make deploy HOST=user@beaglebone.local [SSH="ssh -p 22"] [SCP="scp -P 22"]: check the host is
# armhf, copy the package, install it (apt resolves its dependencies), restart the service and
# show its state (tools/deb/deploy.sh).
deploy: deb
	@[ -n "$(HOST)" ] || { echo "deploy: set HOST, e.g. make deploy HOST=debian@beaglebone.local" >&2; exit 2; }
	@SSH="$(SSH)" SCP="$(SCP)" sh tools/deb/deploy.sh "$(HOST)" $(BUILD)/deb/crawl6_$(VERSION)_armhf.deb

clean:
	rm -rf $(BUILD)
