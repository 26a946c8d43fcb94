# gcs-planner: make test / make demo work on a fresh machine (they build .venv themselves).
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
GCS    := $(VENV)/bin/gcs-planner
STAMP  := $(VENV)/.installed
DEMO_SITE ?= configs/sites/line-220kv.yaml
DEMO_OUT  ?= out/demo

.PHONY: venv browser test demo missions bench clean

venv: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	touch $(STAMP)

# headless Chromium for tests/test_report_browser.py (Debian's package; needs root to install)
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	  else echo "chromium missing: run 'sudo apt-get install -y chromium'" >&2; fi; }

test: $(STAMP) browser
	$(PY) -m pytest -q

demo: $(STAMP)
	$(GCS) validate $(DEMO_SITE)
	$(GCS) fly $(DEMO_SITE) --sim --speedup 20 -o $(DEMO_OUT)

missions: $(STAMP)
	$(PY) tools/make_missions.py

bench: $(STAMP)
	for b in tools/bench_*.py; do $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) out .pytest_cache
