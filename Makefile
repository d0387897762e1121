# Two set-up commands on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test test-cpu-features test-pythons bench golden battery-pictures test-overlay-versions clean

RUNTIME := $(VENV)/.installed-runtime
# The compiled engine's sources: an edit rebuilds the extension (incrementally: build/ is kept).
ENGINE := CMakeLists.txt $(shell find engine -name '*.cpp' -o -name '*.hpp' 2>/dev/null)

# The runtime only (make demo) ...
$(RUNTIME): pyproject.toml $(ENGINE)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e .
	touch $(RUNTIME)

# ... and with the test extra (make test, bench, golden).
$(STAMP): pyproject.toml $(ENGINE)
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
	$(MAKE) --no-print-directory test-cpu-features PYTHON=$(PYTHON) VENV=$(VENV)

# The golden and numeric tests again with numpy's SIMD extensions that this CPU has turned off
# (NPY_DISABLE_CPU_FEATURES, the list from tools/cpu_features.py: numpy refuses to disable a
# baseline feature and warns about one the CPU lacks), so that a result that depends on the CPU
# fails here rather than in a user's CI. The engine itself is compiled for a portable baseline
# (x86-64-v2, no fused multiply-add contraction), never for the host CPU, and the model's
# elementary functions are the C library's (anisonav/model/libm.py), never numpy's own SIMD ones.
CPU_FEATURE_TESTS := tests/test_golden.py tests/test_geojson_matches.py tests/test_docs_examples.py
test-cpu-features: $(STAMP)
	@features=$$($(BIN)/python tools/cpu_features.py) || exit 1; \
	if [ -z "$$features" ]; then \
	  echo "== numpy dispatches no SIMD extension beyond its baseline on this CPU: skipped"; \
	  exit 0; fi; \
	echo "== NPY_DISABLE_CPU_FEATURES=$$features: $(CPU_FEATURE_TESTS)"; \
	NPY_DISABLE_CPU_FEATURES=$$features $(BIN)/python -m pytest -q \
	    -p no:cacheprovider $(CPU_FEATURE_TESTS)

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
	$(BIN)/python bench/roads_bench.py
	$(BIN)/python bench/batch_bench.py
	$(BIN)/python bench/eikonal_bench.py
	$(BIN)/python bench/eikonal2_bench.py
	$(BIN)/python bench/legend_bench.py
	$(BIN)/python bench/arcslope_bench.py
	$(BIN)/python bench/continuum_bench.py
	$(BIN)/python bench/startup.py
	$(BIN)/python bench/max_cost_bench.py
	$(BIN)/python bench/overlay_bench.py
	$(BIN)/python bench/grass_bench.py
	$(BIN)/python bench/battery_bench.py

golden: $(STAMP)
	$(BIN)/python tests/golden/regenerate.py

# The pictures of docs/battery.md (tests/test_battery.py checks they are current).
battery-pictures: $(STAMP)
	$(BIN)/python docs/battery/pictures.py

# The overlay's pixels must not depend on the versions of matplotlib, Pillow or numpy: the
# golden, render and compare tests in two venvs, the oldest supported versions on the oldest
# Python and the newest on the newest (pyenv's interpreters are found when pyenv is there).
PY_OLDEST ?= python3.10
PY_NEWEST ?= python3.13
OLDEST_PINS := numpy==1.24.4 matplotlib==3.7.0 pillow==9.4.0 rasterio==1.3.9 \
               imageio==2.28.0 click==8.2.0 pyyaml==6.0.1 scipy==1.11.4 scikit-image==0.22.0
PYENV_ALL := $(shell pyenv versions --bare 2>/dev/null | paste -sd: -)
OVERLAY_TESTS := tests/test_golden.py tests/test_render.py tests/test_compare.py

.venv-oldest/.installed: pyproject.toml
	PYENV_VERSION=$(PYENV_ALL) $(PY_OLDEST) -m venv .venv-oldest
	.venv-oldest/bin/python -m pip install --quiet $(OLDEST_PINS) -e '.[test]'
	touch $@

.venv-newest/.installed: pyproject.toml
	PYENV_VERSION=$(PYENV_ALL) $(PY_NEWEST) -m venv .venv-newest
	.venv-newest/bin/python -m pip install --quiet --upgrade pip
	.venv-newest/bin/python -m pip install --quiet --upgrade -e '.[test]' matplotlib pillow numpy
	touch $@

test-overlay-versions: .venv-oldest/.installed .venv-newest/.installed
	@for venv in .venv-oldest .venv-newest; do \
	    $$venv/bin/python -c "import sys, numpy, matplotlib, PIL, zlib; \
	print('$$venv: Python', sys.version.split()[0], '| numpy', numpy.__version__, \
	'| matplotlib', matplotlib.__version__, '| Pillow', PIL.__version__, \
	'| zlib', zlib.ZLIB_RUNTIME_VERSION)"; \
	    $$venv/bin/python -m pytest -q -p no:cacheprovider -W ignore $(OVERLAY_TESTS) \
	        -k "from_the_golden_paths or test_render or test_compare" || exit 1; \
	done
	@echo "the renderer gives the golden pixels with both sets of versions"
	@# The whole golden suite too, for information: it also needs the search to find the same
	@# paths, which last-bit arithmetic may break between tied paths of equal cost.
	@for venv in .venv-oldest .venv-newest; do \
	    echo "$$venv: the whole golden suite (paths and GeoJSON too):"; \
	    $$venv/bin/python -m pytest -q -p no:cacheprovider -W ignore tests/test_golden.py \
	        | grep -E "^FAILED|passed|failed" | sed 's/ - .*//' || true; \
	done

clean:
	rm -rf $(VENV) .venv-python3.* .venv-oldest .venv-newest out build
