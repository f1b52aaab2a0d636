# Entry points (see README.md):
#   make book [FRESH=1] [JOBS=n]   execute every chapter (full profile; in parallel, cached), build book/_build/html
#   make test                      ruff, unit tests (also under two other OpenBLAS kernels), quick-profile
#                                  notebooks twice (second run under another kernel), book build, browser check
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
# the OpenBLAS kernels the unit tests also run under (the machine's own is its default);
# the second execution of the quick book runs under KERNEL_A (tests/test_book.py)
KERNEL_A ?= Sandybridge
KERNEL_B ?= Nehalem
export CFS_SECOND_KERNEL ?= $(KERNEL_A)
export PYDEVD_DISABLE_FILE_VALIDATION := 1
# one BLAS thread per process: parallelism is one process per chapter, and results stay bit-for-bit repeatable
export OPENBLAS_NUM_THREADS := 1
export OMP_NUM_THREADS := 1
export MKL_NUM_THREADS := 1
LOGS := build/test-logs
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

# Stages, two at a time on two cores (each stage's own processes are single-threaded):
#   1. unit tests (default kernel)            | unit tests under OPENBLAS_CORETYPE=$(KERNEL_A)
#   2. pipeline tests (notebooks executed      | unit tests under OPENBLAS_CORETYPE=$(KERNEL_B)
#      twice in parallel workers, book, browser)
# Every stage runs whatever an earlier one gave; the exit status is non-zero if any failed.
test: setup
	@mkdir -p $(LOGS); status=0; \
	echo "== ruff"; $(PY) -m ruff check . || status=1; \
	echo "== unit tests (default OpenBLAS kernel) | in the background: unit tests under $(KERNEL_A)"; \
	OPENBLAS_CORETYPE=$(KERNEL_A) $(PY) -m pytest -q -m "not pipeline" -p no:cacheprovider \
	  > $(LOGS)/unit-$(KERNEL_A).log 2>&1 & bg=$$!; \
	$(PY) -m pytest -q -m "not pipeline" || status=1; \
	wait $$bg; rc_a=$$?; \
	echo "== pipeline tests (quick book, second execution under $(CFS_SECOND_KERNEL)) | in the background: unit tests under $(KERNEL_B)"; \
	OPENBLAS_CORETYPE=$(KERNEL_B) $(PY) -m pytest -q -m "not pipeline" -p no:cacheprovider \
	  > $(LOGS)/unit-$(KERNEL_B).log 2>&1 & bg=$$!; \
	$(PY) -m pytest -q -m pipeline || status=1; \
	wait $$bg; rc_b=$$?; \
	for k in $(KERNEL_A):$$rc_a $(KERNEL_B):$$rc_b; do \
	  name=$${k%%:*}; rc=$${k##*:}; \
	  echo "== unit tests under OPENBLAS_CORETYPE=$$name (log: $(LOGS)/unit-$$name.log)"; \
	  if [ "$$rc" != 0 ]; then status=1; grep -E '^(FAILED|ERROR) ' $(LOGS)/unit-$$name.log || true; fi; \
	  tail -n 1 $(LOGS)/unit-$$name.log; \
	done; \
	exit $$status

bench-book: $(STAMP)
	$(PY) benchmarks/bench_book.py

clean:
	rm -rf build book/_build artifacts results/*.json
