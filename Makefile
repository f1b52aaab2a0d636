# Entry points (see README.md):
#   make book [FRESH=1] [JOBS=n]   execute every chapter (full profile; in parallel, cached), build book/_build/html
#   make test                      ruff, unit tests (the numeric ones also under two other OpenBLAS kernels),
#                                  quick-profile notebooks twice (second run under another kernel), book build,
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

# requirements.txt is a complete freeze, so pip installs it without resolving (--no-deps; `pip check` then
# fails loudly if a dependency is missing) and without compiling (--no-compile).  Two pip processes install
# alternate lines of it side by side, one per core: pip works one package at a time, and most of its CPU is
# reading the registries' index pages (measured: 43 s of CPU with the index pages, 19 s installing the same
# wheels from a local directory).  The packages are disjoint and installed without dependencies, so the two
# never write the same file.  Bytecode: tools/warm_bytecode.py imports, in one process, what the test runs
# import when they start together, and Python caches the rest on first import (measured: compiling the whole
# virtualenv was 7,700 files and 44 s of CPU; the warm-up 2,400 files and 10 s).  `pip freeze` leaves out
# wheel, which sphinx-togglebutton requires: it is pinned in requirements.txt by hand, at the version the
# resolver chose.
PIP_INSTALL := $(PY) -m pip install --quiet --disable-pip-version-check --no-deps --no-compile
$(STAMP): requirements.txt pyproject.toml
	$(PYTHON) -m venv $(VENV)
	grep -vE '^[[:space:]]*(#|$$)' requirements.txt | awk 'NR % 2 == 1' > $(VENV)/requirements-odd.txt
	grep -vE '^[[:space:]]*(#|$$)' requirements.txt | awk 'NR % 2 == 0' > $(VENV)/requirements-even.txt
	$(PIP_INSTALL) -r $(VENV)/requirements-odd.txt & odd=$$!; \
	  $(PIP_INSTALL) -r $(VENV)/requirements-even.txt; even=$$?; wait $$odd && [ $$even = 0 ]
	$(PIP_INSTALL) -e .
	$(PY) -m pip check --disable-pip-version-check
	env -u PYTHONDONTWRITEBYTECODE $(PY) tools/warm_bytecode.py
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

# `make test` runs four pytest processes at once from the start, on two cores (each single-threaded):
#   pipeline   tests marked `pipeline`: every quick notebook executed twice in a pool of two workers
#              (the second time under OPENBLAS_CORETYPE=$(CFS_SECOND_KERNEL), rendering no figures), the
#              determinism check, the book build and the browser check
#   unit       every unit test, under the machine's own OpenBLAS kernel
#   unit-$(KERNEL_A), unit-$(KERNEL_B)
#              the unit tests under the two other kernels: every test module except the kernel-free ones
#              (KERNEL_FREE_TESTS: layout, imports, caching, page generation, parallel-map and runner plumbing,
#              figure captions, plotting, validation and file formats -- no floating-point linear algebra, so nothing
#              a BLAS kernel can change); a new test module runs under all three kernels unless listed.
#              These two run at the lowest priority (nice 19): they take the CPU the others leave
#              (while a notebook worker waits for its last chapter, during the book build and the
#              browser check) and finish together at the end, so no core idles while work remains.
# Logs: $(LOGS)/<run>.log.  The exit status is non-zero if ruff or any run failed.
KERNEL_FREE_TESTS := test_package_layout.py test_hard_wall.py test_pipeline.py test_pages.py test_cache.py \
  test_determinism.py test_nofigures.py test_plotting.py test_sweep.py test_results.py test_uff.py \
  test_validation.py test_truth_parameters.py test_warm_bytecode.py test_figures.py test_runner.py
KERNEL_IGNORE := $(foreach t,$(KERNEL_FREE_TESTS),--ignore=tests/$(t))
PYTEST := $(PY) -m pytest -q -p no:cacheprovider
RUNS := unit unit-$(KERNEL_A) unit-$(KERNEL_B) pipeline

test: export PYTHONDONTWRITEBYTECODE :=
test:
	@mkdir -p $(LOGS); rm -f $(LOGS)/*.rc $(LOGS)/*.times $(LOGS)/*.wall $(LOGS)/loadavg*; t0=$$(date +%s); \
	( $(MAKE) --no-print-directory setup; rc=$$?; times > $(LOGS)/setup.times; exit $$rc ) || exit 1; \
	echo "== set-up finished after $$(( $$(date +%s) - t0 )) s, CPU user/sys $$(tail -n 1 $(LOGS)/setup.times)"; \
	echo $$(( $$(date +%s) - t0 )) > $(LOGS)/setup.wall; status=0; t0=$$(date +%s); \
	cut -d' ' -f1-3 /proc/loadavg > $(LOGS)/loadavg-start; \
	echo "== ruff"; $(PY) -m ruff check . || status=1; \
	run() { name=$$1; shift; ( "$$@" > $(LOGS)/$$name.log 2>&1; rc=$$?; echo $$rc > $(LOGS)/$$name.rc; \
	  times > $(LOGS)/$$name.times; cpu=$$(tail -n 1 $(LOGS)/$$name.times); echo $$(( $$(date +%s) - t0 )) > $(LOGS)/$$name.wall; \
	  echo "== $$name finished after $$(( $$(date +%s) - t0 )) s, CPU user/sys $$cpu (exit $$rc):" \
	    "$$(tail -n 1 $(LOGS)/$$name.log)" ) & }; \
	echo "== started together (logs in $(LOGS)/): pipeline tests (quick book twice, book, browser) | unit tests" \
	  "| unit tests under $(KERNEL_A) and $(KERNEL_B) (numeric modules, lowest priority)"; \
	run pipeline $(PYTEST) -m pipeline; \
	run unit $(PYTEST) -m "not pipeline"; \
	run unit-$(KERNEL_A) env OPENBLAS_CORETYPE=$(KERNEL_A) nice -n 19 $(PYTEST) -m "not pipeline" $(KERNEL_IGNORE); \
	run unit-$(KERNEL_B) env OPENBLAS_CORETYPE=$(KERNEL_B) nice -n 19 $(PYTEST) -m "not pipeline" $(KERNEL_IGNORE); \
	wait; \
	for name in $(RUNS); do \
	  log=$(LOGS)/$$name.log; rc=$$(cat $(LOGS)/$$name.rc 2>/dev/null || echo 1); \
	  echo "== $$name (log: $$log)"; \
	  if [ "$$rc" != 0 ]; then status=1; grep -E '^(FAILED|ERROR) ' $$log || tail -n 40 $$log; fi; \
	  tail -n 1 $$log; \
	done; \
	echo $$(( $$(date +%s) - t0 )) > $(LOGS)/runs.wall; cut -d' ' -f1-3 /proc/loadavg > $(LOGS)/loadavg; \
	echo "== make test: $$(( $$(date +%s) - t0 )) s after set-up, load average $$(cat $(LOGS)/loadavg)"; \
	exit $$status

bench-book: $(STAMP)
	$(PY) benchmarks/bench_book.py

clean:
	rm -rf build book/_build artifacts results/*.json
