# Blender targets (issue 10), included from the top-level Makefile, which
# defines BUILD_DIR and the `build` target. Neither is part of `make test`.
#
#   make test-blender   round trip: bpy-built scenes -> tools/blender/export.py
#                       -> our render, against two Cycles renders (tests/blender/)
#   make bench-cycles   time and relMSE at equal spp, ours against Cycles, and
#                       the ratio of time to equal error
#
# Both need the `bpy` module (Blender 4.5 as a Python module, ~370 MB, Python
# 3.11): it is pip-installed into $(BLENDER_VENV) the first time.

BLENDER_PYTHON_HOST ?= python3.11
BPY_VERSION ?= 4.5.3
BLENDER_VENV ?= $(BUILD_DIR)/blender-venv
BLENDER_PY := $(BLENDER_VENV)/bin/python
BLENDER_THREADS ?= 2
BLENDER_TEST_ARGS ?=
BENCH_CYCLES_SPP ?= 128
BENCH_CYCLES_ARGS ?=

$(BLENDER_VENV)/.bpy-$(BPY_VERSION):
	@command -v $(BLENDER_PYTHON_HOST) >/dev/null || { echo "blender: needs $(BLENDER_PYTHON_HOST) (bpy $(BPY_VERSION) is built for Python 3.11)" >&2; exit 1; }
	$(BLENDER_PYTHON_HOST) -m venv $(BLENDER_VENV)
	$(BLENDER_PY) -m pip install --quiet bpy==$(BPY_VERSION)
	@touch $@

.PHONY: blender-venv test-blender bench-cycles
blender-venv: $(BLENDER_VENV)/.bpy-$(BPY_VERSION)

test-blender: build blender-venv
	$(BLENDER_PY) tests/blender/roundtrip.py --build $(BUILD_DIR) --threads $(BLENDER_THREADS) \
	  --json $(BUILD_DIR)/blender-test/roundtrip.json $(BLENDER_TEST_ARGS)

bench-cycles: build blender-venv
	$(BLENDER_PY) tests/blender/bench_cycles.py --build $(BUILD_DIR) --threads $(BLENDER_THREADS) \
	  --spp $(BENCH_CYCLES_SPP) --json $(BUILD_DIR)/blender-bench/bench.json $(BENCH_CYCLES_ARGS)
