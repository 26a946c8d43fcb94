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
PYTEST := $(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile

.PHONY: venv browser geoid test test-fast test-sitl check-deps fuzz demo missions bench clean

venv: $(STAMP)

$(STAMP): pyproject.toml
	@echo "installing gcs-planner and its dependencies into $(VENV) (a few minutes on a fresh machine)"
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install --progress-bar off -e '.[dev]'
	$(PY) -m pip install --progress-bar off --no-deps 'mavproxy>=1.8.70,<2'  # see pyproject's dev
	touch $(STAMP)

# headless Chromium for tests/test_report_browser.py (Debian's package; needs root to install)
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	  else echo "chromium missing: run 'sudo apt-get install -y chromium'" >&2; fi; }

# the EGM96 geoid grid for DJI WPML's ellipsoid heights (gcs_planner/geoid.py): Debian's
# proj-data ships /usr/share/proj/egm96_15.gtx (needs root to install)
geoid:
	@[ -f /usr/share/proj/egm96_15.gtx ] || [ -f /usr/share/proj/us_nga_egm96_15.tif ] || \
	  [ -n "$$PROJ_DATA" ] || { \
	  if [ "$$(id -u)" = 0 ]; then apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq proj-data >/dev/null; \
	  else echo "EGM96 grid missing (plan --dji needs it): run 'sudo apt-get install -y proj-data'" >&2; fi; }

# Two pytest runs, each with its own summary line and time: the suite without the real
# firmware, then the real-firmware smoke set: the tests marked `sitl` but not `sitl_full`
# (ArduCopter SITL from ../shared/sitl; each skips, saying why, where there is none). The
# second runs even when the first failed; both must pass. make test-sitl runs every `sitl`
# test (the smoke set and the `sitl_full` ones): run it before merging a change to link/,
# sim/ or mission/.
SITL_SMOKE := -m 'sitl and not sitl_full'
test: $(STAMP) browser geoid
	@rc=0; echo "== make test: the suite without the real firmware (-m 'not sitl')"; \
	$(PYTEST) -m 'not sitl' || rc=1; \
	echo "== make test: the real-firmware smoke set ($(SITL_SMOKE); make test-sitl runs them all)"; \
	$(PYTEST) $(SITL_SMOKE) || rc=1; exit $$rc

test-fast: $(STAMP) browser geoid
	$(PYTEST) -m 'not sitl'

test-sitl: $(STAMP) geoid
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
