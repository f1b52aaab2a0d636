"""The executed-book pipeline: papermill profiles, notebook execution, book build.

Command line (what ``make`` calls)::

    python -m cfs_book.pipeline chapter 05a_sdm_coupling --profile quick
    python -m cfs_book.pipeline book --profile full
    python -m cfs_book.pipeline book --profile quick --build-dir build/quick

Layout
------
* ``notebooks/<stem>.ipynb`` -- chapter sources, committed without outputs,
  each with a cell tagged ``parameters``.
* ``notebooks/profiles.yaml`` -- the ``quick`` and ``full`` parameter sets of
  every notebook; papermill injects them (plus ``profile`` and
  ``results_dir``).
* ``book/`` -- the Jupyter Book sources (config, landing page, rerun page).
* ``build/<profile>/book/`` -- staging copy of the book with the executed
  notebooks in ``chapters/``, the generated ``scorecard.md`` and ``_toc.yml``.
* ``results/<stem>.json`` (full profile and ``make chapter``) or
  ``build/<profile>/results/`` -- the claims.

The book is built by Jupyter Book 1.x with ``execute_notebooks: off`` from
the papermill-executed copies, with warnings as errors.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from cfs_support.results import load_results, scorecard_markdown

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"
BOOK_SRC = ROOT / "book"
PROFILES_FILE = NOTEBOOKS / "profiles.yaml"
PROFILES = ("quick", "full")

#: Chapter order of the book; a stem appears once its notebook exists.
CHAPTER_ORDER = (
    "03_identification",
    "04_lft_modification",
    "05a_sdm_coupling",
    "05b_connection_cases",
    "06_synthesis_setup",
    "07_docked_control",
    "A_full_information",
)

__all__ = [
    "ROOT", "NOTEBOOKS", "BOOK_SRC", "PROFILES_FILE", "PROFILES", "CHAPTER_ORDER",
    "available_notebooks", "load_profiles", "notebook_parameters",
    "execute_notebook", "build_book", "write_toc", "main",
]


def available_notebooks() -> list[str]:
    """Stems of the chapter notebooks present, in book order.

    Returns
    -------
    list of str
        The stems of ``notebooks/*.ipynb``, ordered as :data:`CHAPTER_ORDER`.

    Raises
    ------
    ValueError
        If ``notebooks/`` holds a notebook whose stem is not a known chapter.
    """
    present = {p.stem for p in NOTEBOOKS.glob("*.ipynb")}
    unknown = present - set(CHAPTER_ORDER)
    if unknown:
        raise ValueError(f"unknown notebook stems {sorted(unknown)}; known: {CHAPTER_ORDER}")
    return [s for s in CHAPTER_ORDER if s in present]


def load_profiles(path: str | os.PathLike = PROFILES_FILE) -> dict[str, dict[str, dict[str, Any]]]:
    """Read ``profiles.yaml``.

    Parameters
    ----------
    path : path-like
        The profiles file; default ``notebooks/profiles.yaml``.

    Returns
    -------
    dict
        ``{stem: {"quick": {...}, "full": {...}}}``.

    Raises
    ------
    ValueError
        If a notebook's entry lacks one of :data:`PROFILES`.
    """
    data = yaml.safe_load(Path(path).read_text()) or {}
    for stem, prof in data.items():
        missing = [p for p in PROFILES if p not in (prof or {})]
        if missing:
            raise ValueError(f"profiles.yaml: notebook {stem!r} lacks profile(s) {missing}")
    return data


def notebook_parameters(stem: str, profile: str, results_dir: str | os.PathLike) -> dict[str, Any]:
    """The parameters papermill injects into ``stem`` for ``profile``.

    Parameters
    ----------
    stem : str
        Notebook stem, e.g. ``"05a_sdm_coupling"``.
    profile : {"quick", "full"}
        Parameter set from ``profiles.yaml``.
    results_dir : path-like
        Where the notebook writes its results JSON; injected relative to
        ``notebooks/`` (papermill's working directory).

    Returns
    -------
    dict
        The profile's parameters plus ``profile`` and ``results_dir``.

    Raises
    ------
    ValueError
        For an unknown profile or a notebook without a profiles entry.
    """
    if profile not in PROFILES:
        raise ValueError(f"profile must be one of {PROFILES}, got {profile!r}")
    profiles = load_profiles()
    if stem not in profiles:
        raise ValueError(f"profiles.yaml has no entry for notebook {stem!r}")
    params = dict(profiles[stem][profile] or {})
    params["profile"] = profile
    # relative to notebooks/ (papermill's cwd) so the rendered book shows no machine paths
    params["results_dir"] = os.path.relpath(Path(results_dir).resolve(), NOTEBOOKS)
    return params


def execute_notebook(stem: str, profile: str, out_dir: str | os.PathLike, results_dir: str | os.PathLike,
                     log: bool = True) -> Path:
    """Execute ``notebooks/<stem>.ipynb`` with papermill.

    Parameters
    ----------
    stem : str
        Notebook stem.
    profile : {"quick", "full"}
        Parameter set injected from ``profiles.yaml``.
    out_dir : path-like
        Directory of the executed copy ``out_dir/<stem>.ipynb``.
    results_dir : path-like
        Where the notebook itself writes ``<stem>.json``.
    log : bool
        Print the wall time when done.

    Returns
    -------
    Path
        The executed copy.

    Raises
    ------
    ValueError
        If the notebook does not exist.
    papermill.PapermillExecutionError
        If a cell raises.
    """
    import papermill as pm

    src = NOTEBOOKS / f"{stem}.ipynb"
    if not src.exists():
        raise ValueError(f"no notebook {src}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    Path(results_dir).mkdir(parents=True, exist_ok=True)
    params = notebook_parameters(stem, profile, results_dir)
    t0 = time.perf_counter()
    pm.execute_notebook(
        str(src), str(out_dir / f"{stem}.ipynb"), parameters=params,
        cwd=str(NOTEBOOKS), kernel_name="python3", progress_bar=False,
        log_output=False,
    )
    if log:
        print(f"executed {stem} ({profile}) in {time.perf_counter() - t0:.1f} s", flush=True)
    return out_dir / f"{stem}.ipynb"


def write_toc(book_dir: str | os.PathLike, stems: Sequence[str]) -> None:
    """Write ``_toc.yml``: landing page, the chapters present, scorecard, rerun.

    Parameters
    ----------
    book_dir : path-like
        The staging directory of the book sources.
    stems : sequence of str
        The chapter notebooks, in book order.
    """
    toc = {
        "format": "jb-book",
        "root": "intro",
        "parts": [
            {"caption": "Chapters", "chapters": [{"file": f"chapters/{s}"} for s in stems]},
            {"caption": "Results", "chapters": [{"file": "scorecard"}, {"file": "rerun"}]},
        ],
    }
    (Path(book_dir) / "_toc.yml").write_text(yaml.safe_dump(toc, sort_keys=False))


def build_book(profile: str = "full", build_dir: str | os.PathLike | None = None,
               results_dir: str | os.PathLike | None = None, stems: Sequence[str] | None = None,
               execute: bool = True) -> Path:
    """Execute the notebooks and build the static HTML book.

    Parameters
    ----------
    profile : {"quick", "full"}
    build_dir : path, optional
        Staging directory; default ``build/<profile>``.
    results_dir : path, optional
        Where the notebooks write results JSON; default ``results/`` for the
        full profile and ``<build_dir>/results`` otherwise.
    stems : list of str, optional
        Notebooks to include; default all present.
    execute : bool
        Execute the notebooks (False: reuse executed copies in the staging dir).

    Returns
    -------
    Path
        The built ``index.html``.

    Raises
    ------
    RuntimeError
        If the Jupyter Book build fails (warnings are errors).
    """
    build_dir = Path(build_dir or ROOT / "build" / profile)
    if results_dir is None:
        results_dir = ROOT / "results" if profile == "full" else build_dir / "results"
    results_dir = Path(results_dir)
    stems = list(stems or available_notebooks())
    book_dir = build_dir / "book"
    chapters = book_dir / "chapters"
    if book_dir.exists():
        keep = chapters if not execute else None
        for p in book_dir.iterdir():
            if p != keep:
                shutil.rmtree(p) if p.is_dir() else p.unlink()
    book_dir.mkdir(parents=True, exist_ok=True)
    for p in BOOK_SRC.iterdir():
        if p.name in ("_build", "chapters", "scorecard.md", "_toc.yml"):
            continue
        dst = book_dir / p.name
        shutil.copytree(p, dst) if p.is_dir() else shutil.copy2(p, dst)
    if execute:
        for stem in stems:
            execute_notebook(stem, profile, chapters, results_dir)
    results = [r for r in load_results(results_dir) if r["notebook"] in stems]
    (book_dir / "scorecard.md").write_text(scorecard_markdown(results))
    write_toc(book_dir, stems)
    cmd = [str(Path(sys.executable).parent / "jupyter-book"), "build", str(book_dir), "-W", "-n", "--keep-going", "-q"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(
            "jupyter-book build failed (warnings are errors):\n" + proc.stdout[-6000:] + proc.stderr[-6000:]
        )
    index = book_dir / "_build" / "html" / "index.html"
    if not index.exists():
        raise RuntimeError(f"jupyter-book reported success but {index} is missing")
    return index


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: ``chapter <stem>`` or ``book`` (see the module docstring).

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments; default ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit status.
    """
    ap = argparse.ArgumentParser(prog="python -m cfs_book.pipeline", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("chapter", help="execute one notebook")
    c.add_argument("stem")
    c.add_argument("--profile", default="quick", choices=PROFILES)
    b = sub.add_parser("book", help="execute every notebook and build the HTML book")
    b.add_argument("--profile", default="full", choices=PROFILES)
    b.add_argument("--build-dir", default=None)
    b.add_argument("--publish", action="store_true",
                   help="copy the HTML to book/_build/html")
    args = ap.parse_args(argv)
    if args.cmd == "chapter":
        if args.stem not in available_notebooks():
            ap.error(f"no notebook {args.stem!r}; available: {available_notebooks()}")
        out = execute_notebook(args.stem, args.profile, ROOT / "build" / args.profile / "book" / "chapters",
                               ROOT / "results")
        print(f"executed copy: {out}")
        print(f"results: {ROOT / 'results' / (args.stem + '.json')}")
        return 0
    index = build_book(args.profile, build_dir=args.build_dir)
    if args.publish:
        dst = BOOK_SRC / "_build" / "html"
        if dst.exists():
            shutil.rmtree(dst)
        shutil.copytree(index.parent, dst)
        index = dst / "index.html"
    print(f"book: {index}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
