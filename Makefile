# `make demo` and `make test` set up everything on a fresh Debian/Ubuntu machine, then run.
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
# Debian packages: headless EGL (Mesa llvmpipe on a CPU-only machine), LLVM >= 16 for Dr.Jit,
# OpenEXR's tools (exrheader), and Chromium for the review page's browser test.
DEBS := libegl1 libegl-mesa0 libgl1-mesa-dri libllvm19 openexr chromium
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: demo test bench bench-setup setup debs clean

demo: setup
	$(VENV)/bin/hairpass demo -o out

test: setup
	$(PY) -m pytest -q tests

# the fuzz campaign (tests/fuzzlib.py): FUZZ_CASES mutated inputs for every reader from FUZZ_SEED;
# failing cases are kept in fuzz-findings/, the counts in fuzz-report.json (make test runs 200 a reader)
.PHONY: fuzz
FUZZ_CASES ?= 10000
FUZZ_SEED ?= 18
fuzz: setup
	$(PY) tests/fuzzlib.py --cases $(FUZZ_CASES) --seed $(FUZZ_SEED) --save fuzz-findings --report fuzz-report.json

bench: bench-setup
	for b in bench/bench_*.py; do $(PY) $$b || exit 1; done

setup: debs $(VENV)/.installed

# bench/bench_vs_raytracer.py runs Mitsuba 3 (it pins its own drjit) from a virtual environment of its own
BENCH_VENV := .venv-bench
bench-setup: setup $(BENCH_VENV)/.installed

$(BENCH_VENV)/.installed:
	@[ -x $(BENCH_VENV)/bin/python ] || python3 -m venv $(BENCH_VENV)
	$(BENCH_VENV)/bin/python -m pip install -q --upgrade pip
	$(BENCH_VENV)/bin/python -m pip install -q 'mitsuba>=3.5' numpy
	touch $@

debs:
	@missing=""; for p in $(DEBS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $$missing; \
	fi

$(VENV)/.installed: pyproject.toml
	@[ -x $(PY) ] || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	$(PY) -m compileall -q hairpass comp   # bytecode, as a wheel's install makes it (an editable one does not)
	touch $@

clean:
	rm -rf $(VENV) $(BENCH_VENV) out build dist *.egg-info
