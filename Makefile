# brakegen — every target creates (on first use) and reuses the project-local virtual
# environment in .venv; nothing needs to be installed by hand.
PYTHON  ?= python3
VENV    := .venv
PY      := $(VENV)/bin/python
STAMP   := $(VENV)/.installed
OUT     ?= report

.PHONY: run test regenerate bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

## run: the main job — the full report on the embedded reference brake, written to $(OUT)/
run: $(STAMP)
	$(VENV)/bin/brakegen report --out $(OUT)

## test: the whole test suite (includes the check that generated/ is up to date)
test: $(STAMP)
	$(PY) -m pytest -q

## regenerate: derive, lower, emit and write generated/ (byte-identical on every run)
regenerate: $(STAMP)
	PYTHONPATH=$(CURDIR) $(PY) -m brakegen.codegen --out generated

## bench: side-by-side timings against the baselines a user would otherwise use
bench: $(STAMP)
	PYTHONPATH=$(CURDIR) $(PY) bench/run.py

clean:
	rm -rf $(VENV) build src/*.egg-info
