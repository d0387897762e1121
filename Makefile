# Two set-up commands on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test test-pythons bench golden clean

RUNTIME := $(VENV)/.installed-runtime

# The runtime only (make demo) ...
$(RUNTIME): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e .
	touch $(RUNTIME)

# ... and with the test extra (make test, bench, golden).
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP) $(RUNTIME)

demo: $(RUNTIME)
	mkdir -p out
	$(BIN)/anisonav plan sample_maps/hillside-gain/hillside-gain.tif \
	    --legend sample_maps/hillside-gain/legend.yaml \
	    --pixel --start 10,70 --goal 70,10 \
	    -o out/demo.geojson --png out/demo.png
	@echo "wrote out/demo.geojson and out/demo.png"

test: $(STAMP)
	$(BIN)/ruff check anisonav tests bench
	$(BIN)/python -m pytest -q

# `make test` in a fresh venv for each Python that anisonav supports (requires-python), where the
# interpreter exists (pyenv's shims or the system's); the others are reported as skipped.
PYTHONS ?= python3.10 python3.11 python3.12 python3.13
test-pythons:
	@failed=""; ran=""; \
	for name in $(PYTHONS); do \
	  py=$$name; \
	  if ! $$py -c 'import sys' >/dev/null 2>&1; then \
	    py=$$(ls -d $${PYENV_ROOT:-$$HOME/.pyenv}/versions/$${name#python}.*/bin/$$name 2>/dev/null | tail -n 1); \
	  fi; \
	  if [ -z "$$py" ] || ! $$py -c 'import sys' >/dev/null 2>&1; then \
	    echo "== $$name: not installed, skipped"; continue; fi; \
	  echo "== $$name ($$py): fresh .venv-$$name, make test"; rm -rf .venv-$$name; \
	  if $(MAKE) --no-print-directory test PYTHON=$$py VENV=.venv-$$name; then \
	    ran="$$ran $$name"; else failed="$$failed $$name"; fi; \
	done; \
	echo "== passed:$${ran:- none}; failed:$${failed:- none}"; test -z "$$failed"

bench: $(STAMP)
	$(BIN)/python bench/run.py
	$(BIN)/python bench/scale_bench.py
	$(BIN)/python bench/batch_bench.py
	$(BIN)/python bench/legend_bench.py
	$(BIN)/python bench/startup.py

golden: $(STAMP)
	$(BIN)/python tests/golden/regenerate.py

clean:
	rm -rf $(VENV) .venv-python3.* out
