# brakegen — every target creates (on first use) and reuses the project-local virtual
# environment in .venv; nothing needs to be installed by hand.
PYTHON  ?= python3
VENV    := .venv
PY      := $(VENV)/bin/python
STAMP   := $(VENV)/.installed
OUT     ?= report

.PHONY: run test regenerate bench blocks clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,tables]'
	touch $(STAMP)

## run: the main job — the full report on the embedded reference brake, written to $(OUT)/
run: $(STAMP)
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(VENV)/bin/brakegen report --out $(OUT)

## test: the whole test suite (includes the check that generated/ is up to date). One BLAS
## thread: the suite solves many small eigenproblems, which threads only slow down (measured:
## a 77-DOF onset scan 63 s with the default threads on this 2-core machine, 17 s with one).
test: $(STAMP)
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(PY) -m pytest -q --durations=15

## regenerate: derive, lower, emit and write generated/ (byte-identical on every run)
regenerate: $(STAMP)
	PYTHONPATH=$(CURDIR) $(PY) -m brakegen.codegen --out generated

## blocks: the optional compiled block kernels and their plan executor build/brakegen_blocks.so
## (-O3 -march=native, never fast-math, no FMA contraction: the numbers of -O2 to the bit) that
## brakegen.ritz_assembly uses when present (brakegen/block_library.py)
BLOCKS_C := generated/brakegen_blocks/brakegen_blocks.c
PLAN_C := src/brakegen/_c/plan_executor.c
blocks: build/brakegen_blocks.so
build/brakegen_blocks.so: $(BLOCKS_C) generated/brakegen_blocks/brakegen_blocks.h $(PLAN_C)
	mkdir -p build
	$${CC:-cc} -std=c99 -Wall -Wextra -Werror -pedantic -O3 -march=native -ffp-contract=off -fPIC -shared \
		-Igenerated/brakegen_blocks $(BLOCKS_C) $(PLAN_C) -o $@.tmp -lm && mv $@.tmp $@

## bench: side-by-side timings against the baselines a user would otherwise use
bench: $(STAMP) blocks
	PYTHONPATH=$(CURDIR) $(PY) bench/run.py

clean:
	rm -rf $(VENV) build src/*.egg-info
