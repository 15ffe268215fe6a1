# Front door for the CMake build. `make render` and `make test` do all the
# set-up on a fresh Debian/Ubuntu machine (see README.md).

BUILD_DIR ?= build
BUILD_TYPE ?= Release
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
CMAKE_ARGS ?=
GENERATOR := $(shell command -v ninja >/dev/null 2>&1 && echo "-G Ninja")

SCENE ?= jsons/showcase.json
SAMPLES ?= 9
OUTPUT ?= output/showcase.png

.PHONY: all deps configure build render test testsuite bench clean

all: build

deps:
	@bash .ci/install-deps.sh

$(BUILD_DIR)/CMakeCache.txt:
	cmake -S . -B $(BUILD_DIR) $(GENERATOR) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) $(CMAKE_ARGS)

configure: $(BUILD_DIR)/CMakeCache.txt

build: deps configure
	cmake --build $(BUILD_DIR) -j $(JOBS)

render: build
	@mkdir -p $(dir $(OUTPUT))
	./$(BUILD_DIR)/raytracer $(SCENE) $(SAMPLES) $(OUTPUT)
	@echo "Rendered $(SCENE) -> $(OUTPUT)"

test: build
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

testsuite: build
	@bash TestSuite/run.sh $(BUILD_DIR)

bench: build
	@bash tests/bench/run.sh $(BUILD_DIR) $(MESH)

# Path tracer against the Mitsuba references: time and relMSE per sampler at
# PT_SPP (default 64), beside Mitsuba's when `import mitsuba` works.
PT_SPP ?= 64
.PHONY: bench-pt
bench-pt: build
	@python3 tests/bench/bench_pt.py --build $(BUILD_DIR) --spp $(PT_SPP) $(PT_ARGS)

clean:
	rm -rf $(BUILD_DIR)

# Farm render on a private one-node Slurm on 127.0.0.1 (root; installs
# slurm-wlm and munge if missing): a 16-part job array + merge, compared byte
# for byte with a one-process render. Not part of `make test`.
.PHONY: test-cluster
test-cluster: build
	@bash tests/cluster/run.sh $(BUILD_DIR)

# Issue 8's scale-out figures in one run: MPI 2 ranks x 1 thread against 1,
# checkpoint overhead, 16 farm parts against one process (bytes compared).
SCALE_SPP ?= 1024
.PHONY: bench-scale
bench-scale: build
	@python3 tests/bench/bench_scale.py --build $(BUILD_DIR) --spp $(SCALE_SPP)
