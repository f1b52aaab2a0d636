# Entry points (see README.md):
#   make book                      execute every chapter (full profile), build book/_build/html
#   make test                      unit tests + quick-profile notebooks + book build + browser check
#   make chapter NB=<stem> PROFILE=quick|full
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
NB ?= 04_lft_modification
PROFILE ?= quick
export PYDEVD_DISABLE_FILE_VALIDATION := 1
# one BLAS thread: the machine has 2 cores, and results stay bit-for-bit repeatable
export OPENBLAS_NUM_THREADS := 1
export OMP_NUM_THREADS := 1
export MKL_NUM_THREADS := 1

.PHONY: book test chapter venv browser clean data bench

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

book: $(STAMP)
	$(PY) -m cfs_book.pipeline book --profile full --publish

test: $(STAMP) browser
	$(PY) -m pytest -q

chapter: $(STAMP)
	$(PY) -m cfs_book.pipeline chapter $(NB) --profile $(PROFILE)

clean:
	rm -rf build book/_build artifacts results/*.json
