# Two set-up commands on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test bench golden clean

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

bench: $(STAMP)
	$(BIN)/python bench/run.py
	$(BIN)/python bench/scale_bench.py
	$(BIN)/python bench/batch_bench.py
	$(BIN)/python bench/startup.py

golden: $(STAMP)
	$(BIN)/python tests/golden/regenerate.py

clean:
	rm -rf $(VENV) out
