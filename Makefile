# mfmlab — two commands on a fresh machine:
#   make lab    set everything up and open the course in JupyterLab at notebook 00
#   make test   set everything up and run every test (all notebooks included)
# Both reuse an up-to-date .venv: it is rebuilt only when environment.txt or pyproject.toml changes.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.mfmlab-installed
JOBS   ?= 2
PYTEST_ARGS ?=

.PHONY: lab test setup system-deps helpers bench clean assign

setup: $(STAMP)

$(STAMP): environment.txt pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r environment.txt
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	$(PY) -m ipykernel install --sys-prefix --name mfmlab --display-name "Python (mfmlab)" >/dev/null
	@touch $@

# Debian packages the tests need (avr toolchain + simavr for the rig firmware, PostgreSQL for the
# shared logbook, Chromium for the browser tests). Installs only what is missing; where apt-get is
# not available the affected tests skip and say exactly why.
system-deps:
	@bash tools/system-deps.sh

# Compiled helpers: the Arduino firmware (.elf) and the simavr harness.
helpers: setup
	@if [ -f mfmlab/rig/firmware/Makefile ] && command -v avr-gcc >/dev/null; then \
	    $(MAKE) --no-print-directory -C mfmlab/rig/firmware all; \
	else echo "helpers: avr-gcc or firmware Makefile missing; simavr tests will skip"; fi

lab: setup
	$(VENV)/bin/jupyter lab --notebook-dir=. notebooks/00-welcome.ipynb

test: setup system-deps helpers
	MPLBACKEND=Agg MFMLAB_SHORT=1 $(PY) -m pytest -n $(JOBS) --dist loadgroup $(PYTEST_ARGS)

bench: setup helpers
	@for b in benchmarks/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

assign: setup
	$(VENV)/bin/mfmlab assign solutions/ --out exercises/ --tests-out build/tests/

clean:
	rm -rf $(VENV) .pytest_cache build
