# gcs-planner: make test / make demo work on a fresh machine (they build .venv themselves).
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
GCS    := $(VENV)/bin/gcs-planner
STAMP  := $(VENV)/.installed
DEMO_SITE ?= configs/sites/line-220kv.yaml
DEMO_OUT  ?= out/demo
# pytest-xdist workers; one test file per worker at a time (--dist loadfile) so a file's
# module fixtures are built once. TEST_WORKERS=0 runs in one process.
TEST_WORKERS ?= 2

# Python caches each module's bytecode (__pycache__) on its first import, unless
# PYTHONDONTWRITEBYTECODE is set, as it is in some sandboxes and CI images. The suite starts
# some hundred Python processes (vehicles, CLI runs, batch and Dask workers); without the
# cache each one compiles pymavlink's dialect, SciPy, plotly... from source again: a
# vehicle's start-up took 2.3 s CPU instead of 0.54 s, and two test files 224 s instead of
# 97 s (tools/bench_startup.py --bytecode). Every recipe here lets Python write its cache.
unexport PYTHONDONTWRITEBYTECODE
PYTEST := $(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile

.PHONY: venv setup sysdeps browser geoid test test-fast test-sitl check-deps fuzz demo missions bench clean

venv: $(STAMP)

# uv resolves and unpacks in parallel: a cold install of '.[dev]' took 11 s with uv against
# 85 s with pip on this machine (the same 69 packages at the same versions, `pip freeze`).
# Where uv cannot be had or fails (an index only pip is configured for), pip does it.
UV_SPEC := uv>=0.9,<1
$(STAMP): pyproject.toml
	@echo "installing gcs-planner and its dependencies into $(VENV)"
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	@if $(PY) -m pip install -q --progress-bar off '$(UV_SPEC)' && \
	   $(PY) -m uv pip install -q --python $(PY) -e '.[dev]' && \
	   $(PY) -m uv pip install -q --python $(PY) --no-deps 'mavproxy>=1.8.70,<2'; then \
	  echo "installed with uv"; \
	else \
	  echo "uv install failed: installing with pip (a few minutes on a fresh machine)"; \
	  $(PY) -m pip install -q --upgrade pip && \
	  $(PY) -m pip install --progress-bar off -e '.[dev]' && \
	  $(PY) -m pip install --progress-bar off --no-deps 'mavproxy>=1.8.70,<2'; \
	fi  # mavproxy --no-deps: see pyproject's dev
	touch $(STAMP)

# Debian's packages the suite uses, in one apt-get (two would wait on each other's lock):
# headless Chromium for tests/test_report_browser.py and the EGM96 geoid grid for DJI
# WPML's ellipsoid heights (gcs_planner/geoid.py: Debian's proj-data ships
# /usr/share/proj/egm96_15.gtx). Installing needs root; otherwise it says what is missing.
SYSDEPS_MISSING = $$(command -v chromium >/dev/null 2>&1 || echo chromium) \
  $$([ -f /usr/share/proj/egm96_15.gtx ] || [ -f /usr/share/proj/us_nga_egm96_15.tif ] || \
     [ -n "$$PROJ_DATA" ] || echo proj-data)
sysdeps:
	@missing="$(SYSDEPS_MISSING)"; missing=$$(echo $$missing); [ -z "$$missing" ] || { \
	  if [ "$$(id -u)" = 0 ]; then echo "apt-get install $$missing"; apt-get update -qq && \
	    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null; \
	  else echo "missing Debian packages: run 'sudo apt-get install -y $$missing'" >&2; fi; }
browser geoid: sysdeps

# the venv and Debian's packages at the same time (one waits on the network or dpkg while
# the other unpacks)
setup:
	@$(MAKE) --no-print-directory -j2 $(STAMP) sysdeps

# Two pytest runs, each with its own summary line and time: the suite without the real
# firmware, then the real-firmware smoke set: the tests marked `sitl` but not `sitl_full`
# (ArduCopter SITL from ../shared/sitl; each skips, saying why, where there is none). The
# second runs even when the first failed; both must pass. make test-sitl runs every `sitl`
# test (the smoke set and the `sitl_full` ones): run it before merging a change to link/,
# sim/ or mission/. The first run lists its 20 slowest tests (over 3 s): where the time goes.
SITL_SMOKE := -m 'sitl and not sitl_full'
test: setup
	@rc=0; echo "== make test: the suite without the real firmware (-m 'not sitl')"; \
	$(PYTEST) -m 'not sitl' --durations=20 --durations-min=3 || rc=1; \
	echo "== make test: the real-firmware smoke set ($(SITL_SMOKE); make test-sitl runs them all)"; \
	$(PYTEST) $(SITL_SMOKE) || rc=1; exit $$rc

test-fast: setup
	$(PYTEST) -m 'not sitl'

test-sitl: setup
	$(PYTEST) -m sitl

# A clean venv with only the declared dependencies (and the dem extra): every module of
# gcs_planner must import (tests/test_dependencies.py checks the same in the suite, fast).
CLEAN_VENV ?= /tmp/gcs-planner-clean-venv
check-deps:
	rm -rf $(CLEAN_VENV) && $(PYTHON) -m venv $(CLEAN_VENV)
	$(CLEAN_VENV)/bin/python -m pip install -q '.[dem]'
	cd /tmp && $(CLEAN_VENV)/bin/python -c "import importlib, pkgutil, gcs_planner; \
	  [importlib.import_module(m.name) for m in pkgutil.walk_packages(gcs_planner.__path__, 'gcs_planner.')]; \
	  print('every module imports with the declared dependencies')"

# The hostile-input mutation fuzzers at length: sites (make test: 60 examples) and every
# file kind (make test: 12 a kind), 3000 examples a kind here.
FUZZ_EXAMPLES ?= 3000
fuzz: $(STAMP)
	GCS_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) GCS_FUZZ_KIND_EXAMPLES=$(FUZZ_EXAMPLES) $(PY) -m pytest -q -p no:cacheprovider -n $(TEST_WORKERS) --timeout 7200 tests/test_hostile_input.py -k mutant

# The example line, one sortie per tower (the whole line is more than one battery and
# more than ArduCopter's ~700 stored items): plan, fly on the built-in vehicle, report.
demo: $(STAMP)
	$(GCS) validate $(DEMO_SITE)
	$(GCS) batch configs/batch/line-220kv-sorties.yaml --fly-sim --workers 2 --force -o $(DEMO_OUT)
	@echo "demo: open $(DEMO_OUT)/index.html: per tower the plan, the flight log, track and report.html"

missions: $(STAMP)
	$(PY) tools/make_missions.py

bench: $(STAMP)
	for b in tools/bench_*.py; do $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) out .pytest_cache
