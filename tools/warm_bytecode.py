"""Compile the bytecode of the modules ``make test`` imports, and nothing else.

``make setup`` used to byte-compile the whole virtualenv (``compileall``:
7,700 files, 44 s of CPU on 2 cores), most of which no test, notebook or
book build ever imports (test suites shipped inside packages, solver
back-ends only the benchmarks use, ...).  Python compiles a module on first
import anyway and caches the bytecode, so the only work worth doing up front
is what the four test runs of ``make test`` would otherwise all compile at
the same moment when they start together: the project's own modules and the
libraries they, pytest, papermill's kernels, Jupyter Book and the browser
check import.  This script imports exactly those once, in one process
(measured: about 1,500 files, 8 s of CPU); whatever else a run needs later is
compiled by the first process that imports it.

Run with bytecode writing enabled (``PYTHONDONTWRITEBYTECODE`` unset or
empty); it prints how many modules it imported.  A module that fails to
import is an installation error and stops the set-up, naming the module.
"""
from __future__ import annotations

import importlib
import os
import pkgutil
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Third-party modules the test runs import at start-up (unit tests, the notebook kernels papermill starts,
#: the Jupyter Book build and the browser check).
THIRD_PARTY = (
    "numpy", "scipy.linalg", "scipy.optimize", "scipy.signal", "scipy.integrate", "scipy.interpolate",
    "scipy.sparse", "scipy.stats", "control", "slycot", "matplotlib.pyplot", "yaml", "tqdm", "joblib",
    "pyuff", "hypothesis", "pytest", "papermill", "nbclient", "nbformat", "ipykernel.kernelapp",
    "IPython", "jupyter_cache", "sphinx.application", "jupyter_book", "myst_nb", "playwright.sync_api",
)

#: The project's own packages: every submodule is imported.
PROJECT = ("cfs_support", "cfs_book")


def project_modules() -> list[str]:
    """Every module of the project's packages (imported by walking them)."""
    sys.path.insert(0, str(ROOT))
    names = []
    for package in PROJECT:
        pkg = importlib.import_module(package)
        names.append(package)
        names += [m.name for m in pkgutil.walk_packages(pkg.__path__, prefix=package + ".")
                  if not m.name.endswith("__main__")]
    return names


def main() -> int:
    if os.environ.get("PYTHONDONTWRITEBYTECODE"):
        print("warm_bytecode: PYTHONDONTWRITEBYTECODE is set, so nothing would be cached; unset it", file=sys.stderr)
        return 2
    warnings.simplefilter("ignore")  # import-time warnings (e.g. tqdm's about ipywidgets) are not this script's concern
    names = list(THIRD_PARTY) + project_modules()
    for name in names:
        try:
            importlib.import_module(name)
        except Exception as exc:  # an installation error: name the module
            print(f"warm_bytecode: importing {name} failed: {type(exc).__name__}: {exc}", file=sys.stderr)
            return 1
    print(f"warm_bytecode: imported {len(names)} modules ({len(sys.modules)} in sys.modules)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
