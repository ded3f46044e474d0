# spmtrack front door. `make reproduce` (= `make`): set-up, build, every study, reports.
# `make test`: set-up, build, ctest. See README.md.
SHELL := /bin/bash
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
BIN := $(BUILD_DIR)/bin
RESULTS := results
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release

# Debian packages the build needs (GoogleTest and Google Benchmark included for fresh machines).
APT_PACKAGES := cmake g++ make pkg-config git libeigen3-dev coinor-libipopt-dev libnlopt-cxx-dev \
  libsundials-dev libopencv-dev libfftw3-dev libtomlplusplus-dev nlohmann-json3-dev libcli11-dev \
  libfmt-dev libmatio-dev zlib1g-dev liblapack-dev libssl-dev gnuplot-nox libgtest-dev libgmock-dev libbenchmark-dev ccache

.PHONY: all reproduce setup build test bench bench-check bench-native bench-peers benchmarks-doc test-slurm reports studies clean clean-results test-asan fuzz

all: reproduce

setup:
	@bash scripts/setup.sh $(APT_PACKAGES)

$(BUILD_DIR)/CMakeCache.txt: | setup
	cmake -S . -B $(BUILD_DIR) $(CMAKE_FLAGS)

build: setup $(BUILD_DIR)/CMakeCache.txt
	cmake --build $(BUILD_DIR) -j $(JOBS)
	@touch $(STAGES_STAMP)

# Stage executables come from the build; studies depend on them. One cmake invocation makes all
# of them when a source is newer than the stamp (so `make -j` never runs two builds in one tree);
# the executables themselves then "remake" with an empty recipe: cmake relinks only what changed,
# and an executable whose mtime stays the same does not rerun the studies that depend on it (GNU
# make compares mtimes after the recipe). A second run with nothing changed does nothing.
SOURCES := $(shell find libsim libident libdesign libplants pipelines cmake -name '*.cpp' -o -name '*.h' -o -name '*.cmake' -o -name CMakeLists.txt 2>/dev/null) CMakeLists.txt
STAGES := $(notdir $(wildcard pipelines/spm-*))
STAGE_BINS := $(addprefix $(BIN)/,$(STAGES))
STAGES_STAMP := $(BUILD_DIR)/stages.stamp
$(STAGES_STAMP): $(SOURCES) | setup $(BUILD_DIR)/CMakeCache.txt
	cmake --build $(BUILD_DIR) -j $(JOBS) --target $(STAGES)
	@touch $@
$(STAGE_BINS): $(STAGES_STAMP) ;

test: build
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

# Google Benchmark table on the console and as JSON in $(BENCH_JSON), then one line per benchmark
# with an issue-17 target (counters target_ms, today_ms): figure, target, ratio to today, met or
# NOT met (scripts/bench_summary.py). `make bench` is informational (exit 0 whatever the figures);
# `make bench-check` exits 1 when a target is not met. BENCH_FILTER=regex runs a subset.
BENCH_JSON ?= $(BUILD_DIR)/bench.json
BENCH_BIN = $(BIN)/spm_bench
BENCH_FILTER ?=
# The study targets of issue 17 (tests/bench/study_targets.tsv: the study phase and afm_rc,
# stm_preview, afm_z_grating alone), timed by scripts/bench_studies.sh after the benchmarks, about
# a minute; BENCH_STUDIES=no leaves them out (also left out when BENCH_FILTER is given).
BENCH_STUDIES ?= $(if $(BENCH_FILTER),no,yes)
BENCH_STUDIES_JSON ?= $(BUILD_DIR)/bench_studies.json
define run_bench
$(BENCH_BIN) --benchmark_out=$(BENCH_JSON) --benchmark_out_format=json $(if $(BENCH_FILTER),--benchmark_filter='$(BENCH_FILTER)')
$(if $(filter yes,$(BENCH_STUDIES)),bash scripts/bench_studies.sh $(BENCH_STUDIES_JSON))
python3 scripts/bench_summary.py $(1) $(BENCH_JSON) $(if $(filter yes,$(BENCH_STUDIES)),$(BENCH_STUDIES_JSON))
endef
bench: build
	@bash scripts/setup.sh python3
	$(call run_bench)

bench-check: build
	@bash scripts/setup.sh python3
	$(call run_bench,--check)

# The benchmarks (not the studies) of an opt-in -march=native build in its own tree, for the figure
# beside the portable one (issue 17: "an opt-in -march build option ... its figure shown beside the
# portable one"); builds only spm_bench there.
NATIVE_BUILD_DIR ?= build-native
bench-native: BENCH_BIN = $(NATIVE_BUILD_DIR)/bin/spm_bench
bench-native: BENCH_JSON = $(NATIVE_BUILD_DIR)/bench.json
bench-native: BENCH_STUDIES = no
bench-native: setup
	cmake -S . -B $(NATIVE_BUILD_DIR) $(CMAKE_FLAGS) -DSPM_NATIVE=ON
	cmake --build $(NATIVE_BUILD_DIR) -j $(JOBS) --target spm_bench
	@bash scripts/setup.sh python3
	$(call run_bench)

# The same problems in GNU Octave (qp, an RC loop script, dare, place) and in C++, timed in the
# same run (scripts/bench_peers.sh; installs octave and octave-control).
bench-peers: build
	@bash scripts/bench_peers.sh

# docs/BENCHMARKS.md from one run of make bench and make bench-peers (machine, date, revision).
benchmarks-doc: build
	@bash scripts/benchmarks_doc.sh

# The sharded afm_rc sweep of docs/SWEEPS.md as a Slurm array job on a one-node cluster started on
# localhost (scripts/test_slurm.sh; installs slurm-wlm and munge; as root). CPUS_PER_TASK=c, SHARDS=n.
test-slurm: build
	@bash scripts/test_slurm.sh

test-asan: setup
	cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" -DSPM_SANITIZE=ON
	cmake --build build-asan -j $(JOBS)
	cd build-asan && ctest --output-on-failure -j $(JOBS)

# libFuzzer (clang) on the input readers: FUZZ_SECONDS per target (default 60); crashers are
# copied into tests/fuzz/corpus/<target>/ and replayed by ctest from then on. tests/fuzz/README.md.
FUZZ_SECONDS ?= 60
# FUZZ_RUNS=N: stop each target after N executions instead (the recorded deep run: 1000000).
FUZZ_RUNS ?=
FUZZ_TARGETS := frf_csv frf_mat config model_json
fuzz: setup
	@bash scripts/setup.sh clang libclang-rt-14-dev
	cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DSPM_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
	cmake --build build-fuzz -j $(JOBS) --target $(addprefix fuzz_,$(FUZZ_TARGETS))
	FUZZ_RUNS=$(FUZZ_RUNS) bash scripts/fuzz.sh build-fuzz/bin $(FUZZ_SECONDS) $(FUZZ_TARGETS)

clean:
	rm -rf $(BUILD_DIR) build-asan build-fuzz

clean-results:
	rm -rf $(RESULTS)

include studies/studies.mk

# build first, then studies and reports (a recursive make, so that `make -j reproduce` does not
# run the build and the studies' executables rule at the same time).
reproduce:
	@$(MAKE) --no-print-directory build
	@$(MAKE) --no-print-directory studies reports
