# Thin layer over the CMake presets (CMakePresets.json). The two commands of
# the README:
#   make demo   install missing Debian packages (as root), build, run the demo
#   make test   the same set-up, then build and run the whole test suite
# and the benchmark suite (docs/benchmarks.md):
#   make bench  build the benchmark programs, run them, rewrite the tables of
#               docs/benchmarks.md and README.md and the showcase pictures;
#               quick run: make bench BENCH_SIZES=50000
PRESET ?= release
BUILD_DIR := build/$(PRESET)
JOBS ?= $(shell nproc)
PACKAGES := $(shell grep -v '^\#' cmake/debian-packages.txt)

.PHONY: all deps configure build demo test bench install clean

all: build

deps:
	@missing=""; \
	for p in $(PACKAGES); do dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "ok installed" || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing Debian packages:$$missing"; \
	    apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends $$missing; \
	  else \
	    echo "missing Debian packages:$$missing"; \
	    echo "run 'make deps' as root, or: sudo apt-get install$$missing"; exit 1; \
	  fi; \
	fi

configure: deps
	cmake --preset $(PRESET)

build: configure
	cmake --build --preset $(PRESET) -j $(JOBS)

demo: build
	$(BUILD_DIR)/tools/vdb_segment/vdb_segment demo --output-dir build/demo

test: build
	ctest --preset $(PRESET)

# Every BENCH_* variable given to make reaches tests/benchmarks/run_suite.sh,
# which lists them.
export BENCH_SIZES BENCH_THREADS BENCH_ALL_THREADS_MAX BENCH_SHAPE BENCH_QUALITY_POINTS BENCH_PCL_SIZES \
       BENCH_SHOWCASE_POINTS BENCH_SCANS BENCH_SCALING_ROUNDS BENCH_BUNNY_RUNS BENCH_DOCS BENCH_OUT
bench: configure
	cmake --build --preset $(PRESET) -j $(JOBS) --target bench_suite_programs
	BUILD_DIR=$(BUILD_DIR) tests/benchmarks/run_suite.sh

install: build
	cmake --install $(BUILD_DIR) $(if $(PREFIX),--prefix $(PREFIX))

clean:
	rm -rf $(BUILD_DIR)
