# chasebook: two commands do all the set-up on a fresh machine.
#   make book   creates .venv, installs chasebook with its book extras, builds _build/html
#   make test   creates .venv, installs, runs every test (unit, properties, notebooks, book, browser)
SHELL := /bin/bash
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.chasebook-installed
# strict: a warning (or a broken cross-reference) fails the build, after reporting them all.
# --all re-reads every page (from the execution cache), so a warning from a page that did
# not change is reported again instead of slipping through an incremental build.
JB_FLAGS ?= --all -W -n --keep-going
CHROMIUM ?= /usr/bin/chromium

.PHONY: all install vendor book-inputs book book-student test test-unit test-notebooks \
        test-browser chromium bench lab clean reliability lock data test-machines test-qemu

all: book

# The environment is pinned: every package at the exact version of constraints.txt (the lock;
# pyproject.toml keeps the ranges for users of the package), reinstalled when the lock changes.
# `make lock` refreshes it: a fresh temporary venv, an install from the ranges, pip freeze.
EXTRAS := book,test,lab,pettingzoo,progress,sweep,dask
LOCK := constraints.txt
$(STAMP): pyproject.toml $(LOCK)
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c $(LOCK) -e ".[$(EXTRAS)]"
	touch $(STAMP)

lock:
	$(PYTHON) tools/make_lock.py --extras $(EXTRAS) --out $(LOCK)

# MathJax, RequireJS and the ipywidgets HTML manager, pinned, into book/_static/vendor
# (not committed; the script does nothing when the files are there and intact).
vendor:
	$(PYTHON) tools/vendor_static.py

install: $(STAMP) vendor

# The execution cache (_build/.jupyter_cache) is keyed on the chapters' code cells only, so a
# change inside the package (a figure size, a default, a committed table) would keep stale
# outputs: the cache is dropped whenever the package's sources or data change.
PKG_HASH_CMD := find chasebook tools/sphinxext -type f \( -name '*.py' -o -name '*.npz' -o -name '*.csv' \) \
  -not -path '*/__pycache__/*' | LC_ALL=C sort | xargs sha256sum | sha256sum | cut -c1-16
# Shared by both editions: the stale-cache rule above, then the wheel and sdist for the site.
book-inputs: install
	@h=$$($(PKG_HASH_CMD)); \
	if [ -d _build/.jupyter_cache ] && [ "$$(cat _build/.package-hash 2>/dev/null)" != "$$h" ]; then \
	  echo "package sources changed since the last build: clearing the execution cache"; \
	  rm -rf _build/.jupyter_cache; \
	fi; \
	mkdir -p _build && echo "$$h" > _build/.package-hash
	$(PY) tools/site_downloads.py

book: book-inputs
	$(VENV)/bin/jupyter-book build . $(JB_FLAGS)

# The student edition: the same book with every solution left out, into
# _build/student/_build/html (make book keeps the solutions, as dropdowns). The config is
# _config.yml with sphinx-exercise's hide_solutions on, written by tools/student_book.py
# (which also makes hide_solutions work for gated solutions); it reuses make book's
# execution cache.
STUDENT_DIR := _build/student
book-student: book-inputs
	$(PY) tools/student_book.py $(STUDENT_DIR)
	$(VENV)/bin/jupyter-book build . --config $(STUDENT_DIR)/_config.yml \
	  --path-output $(STUDENT_DIR) $(JB_FLAGS)

# Debian's Chromium for the browser test (playwright drives it; it never downloads a browser).
chromium:
	@if [ ! -x $(CHROMIUM) ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing Debian's chromium for the browser test"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; \
	  else \
	    echo "error: $(CHROMIUM) is missing; the browser test needs Debian's chromium:" >&2; \
	    echo "       sudo apt-get update && sudo apt-get install -y chromium" >&2; \
	    exit 1; \
	  fi; \
	fi

# Every test. The strict book build comes first (it is a test layer of its own, and the
# browser test opens what it built); CHASEBOOK_REQUIRE_BOOK=1 makes that test fail, not skip,
# when the book or Chromium is missing.
# The chapters run as notebooks under nbval (quick budget, asserts in cells), in the same
# pytest session as the unit, property and browser tests.
# Property tests run under the derandomised Hypothesis profile "ci" (tests/conftest.py), so a
# correct tree always passes; HYPOTHESIS_PROFILE=dev searches with random examples instead.
NBVAL_DIR := book/_nbval
HYPOTHESIS_PROFILE ?= ci
test: book chromium
	$(PY) tools/notebooks.py $(NBVAL_DIR)
	CHASEBOOK_REQUIRE_BOOK=1 CHASEBOOK_QUICK=1 $(PY) -m pytest tests $(NBVAL_DIR) \
	  --hypothesis-profile=$(HYPOTHESIS_PROFILE) \
	  --nbval-lax --nbval-current-env --nbval-cell-timeout=900 -p no:cacheprovider
	$(PY) -m chasebook.bench --quick
	$(PY) -m chasebook.bench --sweep --quick

# the quick layer: unit, property and fuzz tests without building the book (the tests that
# need the built book or Chromium skip); minutes instead of the full suite's twenty
test-unit: install
	CHASEBOOK_QUICK=1 $(PY) -m pytest tests --hypothesis-profile=$(HYPOTHESIS_PROFILE) \
	  -p no:cacheprovider --ignore=tests/test_cross_machine.py \
	  --ignore=tests/test_dask_heterogeneous.py

# the quickest layer: unit and property tests without the slow ones (pytest -m slow), the
# book, the notebooks, the browser or the emulated machines; a few minutes on two cores
.PHONY: test-fast
test-fast: install
	CHASEBOOK_QUICK=1 $(PY) -m pytest tests --hypothesis-profile=$(HYPOTHESIS_PROFILE) \
	  -p no:cacheprovider -m "not slow and not browser" --ignore-glob='tests/test_book_*.py' \
	  --ignore=tests/test_live_lab.py --ignore=tests/test_live_chapters.py \
	  --ignore=tests/test_site_downloads.py --ignore=tests/test_cross_machine.py \
	  --ignore=tests/test_dask_heterogeneous.py

test-notebooks: install
	$(PY) tools/notebooks.py $(NBVAL_DIR)
	CHASEBOOK_QUICK=1 $(PY) -m pytest $(NBVAL_DIR) --nbval-lax --nbval-current-env -p no:cacheprovider

# the built pages in headless Chromium, and chapter 7 run live in JupyterLab in the same
# browser; screenshots and a report of sizes go to _build/screenshots/
test-browser: book chromium
	CHASEBOOK_REQUIRE_BOOK=1 $(PY) -m pytest -m browser tests/test_book_browser.py tests/test_live_lab.py

# Same seeds, same bytes on emulated machines (issue 17): short trials in subprocesses under
# numba targets without AVX-512 / without AVX+FMA, NumPy dispatch without AVX-512 / AVX2, libm
# without FMA/AVX2, each with a fresh numba cache; a table of digests, exit 1 on a difference.
# test-qemu runs a tiny case under Debian's qemu-user (-cpu Nehalem, -cpu Haswell; slow).
QEMU ?= qemu-x86_64
test-machines: install
	$(PY) tools/cross_machine.py

test-qemu: install
	@if ! command -v $(QEMU) >/dev/null; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing Debian's qemu-user for the emulated CPUs"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-user; \
	  else \
	    echo "error: $(QEMU) is missing; the qemu case needs Debian's qemu-user:" >&2; \
	    echo "       sudo apt-get update && sudo apt-get install -y qemu-user" >&2; \
	    exit 1; \
	  fi; \
	fi
	$(PY) tools/cross_machine.py --qemu --qemu-binary "$$(command -v $(QEMU))"

bench: install
	$(PY) -m chasebook.bench

# Every committed artefact of chasebook/data/ regenerated by its documented command
# (chasebook.study.annealing.TABLES, CURVES, AGENTS) on every core, a provenance file beside each;
# resumable (the sweep stores stay in _build/sweeps/). A subset: make data DATA_ARGS="--only NAME".
DATA_ARGS ?=
data: install
	$(PY) tools/regenerate_data.py $(DATA_ARGS)

# the bad-input table: config, environment, files (every single-bit flip), CLI
reliability: install
	$(PY) tools/reliability_table.py

# JupyterLab on the live chapters: tools/live_chapters.py writes each chapter to live/ in a
# form jupyterlab-myst renders (numbers as inline {eval} expressions, exercises, solutions,
# listings and citations as MyST it knows); a live copy newer than its chapter is kept.
# jupytext opens the MyST .md files as notebooks (settings override in the virtualenv
# only: .md -> "Jupytext Notebook" on double-click).
LIVE_DIR := live
LAB_OVERRIDES := $(VENV)/share/jupyter/lab/settings/overrides.json
LAB_ARGS ?= $(if $(filter 0,$(shell id -u)),--allow-root)
lab: install
	@mkdir -p $(dir $(LAB_OVERRIDES))
	@test -f $(LAB_OVERRIDES) || printf '%s\n' \
	  '{"@jupyterlab/docmanager-extension:plugin": {"defaultViewers": {"markdown": "Jupytext Notebook", "myst": "Jupytext Notebook"}}}' \
	  > $(LAB_OVERRIDES)
	$(PY) tools/live_chapters.py $(LIVE_DIR)
	$(VENV)/bin/jupyter lab $(LAB_ARGS) $(LIVE_DIR)/

clean:
	rm -rf _build .pytest_cache

# What deep RL makes of the chase (chasebook.study.drl, work in progress): PPO, SAC and
# shared-parameter PPO beside the NGnet learner on the grid chasebook.study.drl.GRID, one row per run
# (resumable). Needs the extra [drl], installed here when missing; PyTorch runs on one thread
# per worker.
.PHONY: drl
DRL_ARGS ?= --workers 2
drl: install
	@$(PY) -c "import stable_baselines3" 2>/dev/null || $(PY) -m pip install --quiet -e ".[drl]"
	nice -n 19 $(PY) -m chasebook.study.drl run $(DRL_ARGS)
