# Entry points (see README.md):
#   make book [FRESH=1] [JOBS=n]   execute every chapter (full profile; in parallel, cached), build book/_build/html
#   make test                      ruff, unit tests, quick-profile notebooks twice (in parallel), book build,
#                                  browser check
#   make chapter NB=<stem> PROFILE=quick|full [FRESH=1]
#   make bench-book                cold / warm / one-chapter-changed book timings -> benchmarks/results_book.json
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
NB ?= 04_lft_modification
PROFILE ?= quick
FRESH ?=
JOBS ?=
export PYDEVD_DISABLE_FILE_VALIDATION := 1
# one BLAS thread per process: parallelism is one process per chapter, and results stay bit-for-bit repeatable
export OPENBLAS_NUM_THREADS := 1
export OMP_NUM_THREADS := 1
export MKL_NUM_THREADS := 1
BOOK_FLAGS := $(if $(FRESH),--fresh) $(if $(JOBS),--jobs $(JOBS))

.PHONY: book test chapter venv browser clean data bench bench-book lint setup

$(STAMP): requirements.txt pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.txt
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps -e .
	touch $(STAMP)

venv: $(STAMP)

# Headless Chromium for the browser check of the rendered book (Debian package).
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  echo "installing chromium (Debian package) for the browser check"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; }

# the virtualenv and the browser are independent: install them side by side
setup:
	@$(MAKE) --no-print-directory -j2 venv browser

book: $(STAMP)
	$(PY) -m cfs_book book --profile full --publish $(BOOK_FLAGS)

chapter: $(STAMP)
	$(PY) -m cfs_book chapter $(NB) --profile $(PROFILE) $(if $(FRESH),--fresh)

lint: $(STAMP)
	$(PY) -m ruff check .

# Every stage runs whatever an earlier one gave; the exit status is non-zero if any failed.
test: setup
	@status=0; \
	echo "== ruff"; $(PY) -m ruff check . || status=1; \
	echo "== pytest"; $(PY) -m pytest -q || status=1; \
	exit $$status

bench-book: $(STAMP)
	$(PY) benchmarks/bench_book.py

clean:
	rm -rf build book/_build artifacts results/*.json
