# One-command set-up: `make demo` runs the default scenario, `make test` runs the whole suite.
PY ?= python3
VENV := .venv
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast lint bench scenarios clean chromium

$(STAMP): pyproject.toml
	test -x $(VENV)/bin/python || $(PY) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --upgrade pip
	$(VENV)/bin/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/desim run scenarios/lane_change/setting1.toml --out runs/demo --overwrite

test: $(STAMP) chromium
	$(VENV)/bin/ruff check .
	$(VENV)/bin/python -m pytest -q -n 2 --dist worksteal

# the browser test of `desim view` needs a headless Chromium: Debian's package, installed when absent
chromium:
	command -v chromium >/dev/null || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium)

test-fast: $(STAMP)
	$(VENV)/bin/python -m pytest -q -n 2 --dist worksteal -m "not slow"

lint: $(STAMP)
	$(VENV)/bin/ruff check .

bench: $(STAMP)
	$(VENV)/bin/python benchmarks/kernel_overhead.py
	$(VENV)/bin/python benchmarks/medium_throughput.py
	$(VENV)/bin/python benchmarks/radio_run.py

scenarios: $(STAMP)
	$(VENV)/bin/python scenarios/build.py

clean:
	rm -rf runs .pytest_cache
