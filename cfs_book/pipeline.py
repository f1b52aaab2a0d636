"""The executed-book pipeline: papermill profiles, parallel cached execution, book build.

Command line (what ``make`` calls; ``python -m cfs_book`` is the same)::

    python -m cfs_book.pipeline book --profile full [--fresh] [--jobs N]
    python -m cfs_book.pipeline book --profile quick --build-dir build/quick
    python -m cfs_book.pipeline chapter 05a_sdm_coupling --profile quick [--fresh]

``book`` executes every chapter notebook -- in parallel, one worker process
per chapter, as many at once as there are cores, longest first, each with
single-threaded BLAS (:mod:`cfs_book.runner`) -- reusing every execution whose
inputs have not changed (:mod:`cfs_book.cache`), then builds the book.  A
failing chapter is reported (name, failing cell, error) after the others have
finished, the book is not built and the exit status is 1.

Layout
------
* ``notebooks/<stem>.ipynb`` -- chapter sources, committed without outputs,
  each with a cell tagged ``parameters``.
* ``notebooks/profiles.yaml`` -- the ``quick`` and ``full`` parameter sets of
  every notebook; papermill injects them (plus ``profile`` and
  ``results_dir``).
* ``book/`` -- the Jupyter Book sources (config, landing page, rerun page).
* ``build/<profile>/book/`` -- staging copy of the book with the executed
  notebooks in ``chapters/``, the generated ``scorecard.md``, ``errata.md`` and
  ``conclusions.md`` (:mod:`cfs_book.pages`, from ``data/errata.yaml`` and
  ``data/conclusions.yaml``; when every chapter is in the build) and ``_toc.yml``;
  kept between builds (files are rewritten only when their content changes),
  so Sphinx rebuilds only the pages that changed.
* ``build/cache/`` -- the executed notebooks and results JSON by content key,
  worker logs, measured wall times.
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

from . import pages
from .cache import NotebookCache, copy_if_changed, inputs_digest
from .runner import ChapterFailures, Job, RunReport, run_jobs

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"
BOOK_SRC = ROOT / "book"
PROFILES_FILE = NOTEBOOKS / "profiles.yaml"
PROFILES = ("quick", "full")

#: Chapter order of the book; a stem appears once its notebook exists.
CHAPTER_ORDER = (
    "02_testbed",
    "03_identification",
    "04_lft_modification",
    "05a_sdm_coupling",
    "05b_connection_cases",
    "06_synthesis_setup",
    "07_docked_control",
    "A_full_information",
)

#: Wall times (s) of the full-profile chapters measured on 2 cores (issue 12), used to
#: schedule longest first until the cache has measured them on this machine.
TYPICAL_SECONDS = {
    "03_identification": 130.0, "07_docked_control": 105.0, "06_synthesis_setup": 38.0,
    "05b_connection_cases": 30.0, "05a_sdm_coupling": 17.0, "A_full_information": 14.0,
    "04_lft_modification": 9.0, "02_testbed": 10.0,
}

_GENERATED = ("_build", "chapters", "scorecard.md", "_toc.yml", "errata.md", "conclusions.md")

__all__ = [
    "ROOT", "NOTEBOOKS", "BOOK_SRC", "PROFILES_FILE", "PROFILES", "CHAPTER_ORDER", "TYPICAL_SECONDS",
    "available_notebooks", "load_profiles", "notebook_parameters", "execute_notebook", "chapter_jobs",
    "execute_chapters", "stage_book_sources", "build_book", "write_toc", "main",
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


def write_toc(book_dir: str | os.PathLike, stems: Sequence[str], generated_pages: bool = False) -> None:
    """Write ``_toc.yml``: landing page, the chapters present, scorecard, rerun.

    Parameters
    ----------
    book_dir : path-like
        The staging directory of the book sources.
    stems : sequence of str
        The chapter notebooks, in book order.
    generated_pages : bool
        Also list the pages generated from the results (:mod:`cfs_book.pages`):
        ``conclusions`` after the chapters and ``errata`` after the scorecard.
    """
    chapters = [{"file": f"chapters/{s}"} for s in stems]
    results = [{"file": "scorecard"}, {"file": "rerun"}]
    if generated_pages:
        chapters.append({"file": "conclusions"})
        results.insert(1, {"file": "errata"})
    toc = {
        "format": "jb-book",
        "root": "intro",
        "parts": [
            {"caption": "Chapters", "chapters": chapters},
            {"caption": "Results", "chapters": results},
        ],
    }
    _write_if_changed(Path(book_dir) / "_toc.yml", yaml.safe_dump(toc, sort_keys=False))


def chapter_jobs(profile: str, out_dir: str | os.PathLike, results_dir: str | os.PathLike,
                 stems: Sequence[str] | None = None, coretype: str | None = None,
                 use_cache: bool = True, figures: bool = True) -> list[Job]:
    """The :class:`cfs_book.runner.Job` of each chapter notebook for one profile.

    Parameters
    ----------
    profile : {"quick", "full"}
        Parameter set.
    out_dir : path-like
        Directory of the executed copies.
    results_dir : path-like
        Where the notebooks write their results JSON.
    stems : sequence of str, optional
        Notebooks; default all present, in book order.
    coretype : str, optional
        ``OPENBLAS_CORETYPE`` to run them under (e.g. ``"Sandybridge"``);
        default the caller's setting.
    use_cache : bool
        Whether a stored execution may stand in for running the job.
    figures : bool
        Render the figures (``False``: built, never rendered -- for an
        execution whose only product is its results JSON; see
        :attr:`cfs_book.runner.Job.figures`).

    Returns
    -------
    list of Job
    """
    stems = list(stems or available_notebooks())
    out_dir, results_dir = Path(out_dir), Path(results_dir)
    jobs = []
    for stem in stems:
        src = NOTEBOOKS / f"{stem}.ipynb"
        if not src.exists():
            raise ValueError(f"no notebook {src}")
        jobs.append(Job(
            name=stem if not coretype else f"{stem}@{coretype}", stem=stem, notebook=src,
            parameters=notebook_parameters(stem, profile, results_dir), output=out_dir / f"{stem}.ipynb",
            results=results_dir / f"{stem}.json", cwd=NOTEBOOKS, coretype=coretype, use_cache=use_cache,
            expected_seconds=TYPICAL_SECONDS.get(stem, 0.0), figures=figures,
        ))
    return jobs


def execute_chapters(jobs: Sequence[Job], fresh: bool = False, n_jobs: int | None = None,
                     cache: NotebookCache | None = None, progress: bool = True) -> RunReport:
    """Execute chapter jobs in parallel with the cache, print the summary, raise on failure.

    Parameters
    ----------
    jobs : sequence of Job
        From :func:`chapter_jobs` (several profiles or kernels may be mixed:
        they share one pool of workers).
    fresh : bool
        Ignore the cache (every job runs; the runs replace the entries).
    n_jobs : int, optional
        Workers at once; default the number of cores.
    cache : NotebookCache, optional
        Default ``build/cache``.
    progress : bool
        Live line per chapter.

    Returns
    -------
    RunReport
        When every job succeeded.

    Raises
    ------
    cfs_book.runner.ChapterFailures
        After every job has finished, if any failed; it names each failed
        notebook, its failing cell's first line and the error.
    """
    report = run_jobs(jobs, n_jobs=n_jobs, cache=cache, fresh=fresh, progress=progress,
                      inputs=inputs_digest(ROOT))
    if progress:
        print(report.summary(), flush=True)
    report.raise_for_failures()
    return report


def stage_book_sources(book_dir: str | os.PathLike) -> None:
    """Mirror ``book/`` into ``book_dir``, writing only the files that changed.

    Unchanged files keep their times, so Sphinx's incremental build skips
    them; files no longer in ``book/`` are removed.  The generated parts
    (``_build``, ``chapters``, ``scorecard.md``, ``_toc.yml``) are left alone.

    Parameters
    ----------
    book_dir : path-like
        The staging directory.
    """
    book_dir = Path(book_dir)
    wanted = set()
    for src in BOOK_SRC.rglob("*"):
        rel = src.relative_to(BOOK_SRC)
        if rel.parts[0] in _GENERATED or "__pycache__" in rel.parts or not src.is_file():
            continue
        wanted.add(rel)
        copy_if_changed(src, book_dir / rel)
    for dst in sorted(book_dir.rglob("*"), reverse=True):
        rel = dst.relative_to(book_dir)
        if rel.parts[0] in _GENERATED or "__pycache__" in rel.parts:
            continue
        if dst.is_file() and rel not in wanted:
            dst.unlink()
        elif dst.is_dir() and not any(dst.iterdir()):
            dst.rmdir()


def _write_if_changed(path: Path, text: str) -> None:
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def build_book(profile: str = "full", build_dir: str | os.PathLike | None = None,
               results_dir: str | os.PathLike | None = None, stems: Sequence[str] | None = None,
               execute: bool = True, fresh: bool = False, n_jobs: int | None = None,
               cache: NotebookCache | None = None,
               progress: bool = True) -> Path:
    """Execute the notebooks (parallel, cached) and build the static HTML book.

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
    fresh : bool
        Execute every notebook whatever the cache holds, and rebuild every
        page.
    n_jobs : int, optional
        Notebooks executed at once; default the number of cores.
    cache : NotebookCache, optional
        Default ``build/cache``.
    progress : bool
        Live line per chapter.

    Returns
    -------
    Path
        The built ``index.html``.

    Raises
    ------
    cfs_book.runner.ChapterFailures
        If a notebook failed (after all have finished; the book is not built).
    RuntimeError
        If the Jupyter Book build fails (warnings are errors), or the errata or
        conclusions name a claim no notebook recorded.
    """
    build_dir = Path(build_dir or ROOT / "build" / profile)
    if results_dir is None:
        results_dir = ROOT / "results" if profile == "full" else build_dir / "results"
    results_dir = Path(results_dir)
    stems = list(stems or available_notebooks())
    book_dir = build_dir / "book"
    chapters = book_dir / "chapters"
    if fresh and (book_dir / "_build").exists():
        shutil.rmtree(book_dir / "_build")
    book_dir.mkdir(parents=True, exist_ok=True)
    stage_book_sources(book_dir)
    chapters.mkdir(exist_ok=True)
    for p in chapters.iterdir():
        if p.stem not in stems:
            shutil.rmtree(p) if p.is_dir() else p.unlink()
    if execute:
        jobs = chapter_jobs(profile, chapters, results_dir, stems)
        execute_chapters(jobs, fresh=fresh, n_jobs=n_jobs, cache=cache, progress=progress)
    results = [r for r in load_results(results_dir) if r["notebook"] in stems]
    _write_if_changed(book_dir / "scorecard.md", scorecard_markdown(results))
    # errata and conclusions cite claims of every chapter: generated when the build has them all
    complete = set(available_notebooks()) <= set(stems)
    if complete:
        try:
            _write_if_changed(book_dir / "errata.md", pages.errata_markdown(pages.load_errata(), results))
            _write_if_changed(book_dir / "conclusions.md",
                              pages.conclusions_markdown(pages.load_conclusions(), results))
        except ValueError as exc:
            raise RuntimeError(f"generating the errata/conclusions pages failed: {exc}") from exc
    else:
        for name in ("errata.md", "conclusions.md"):
            (book_dir / name).unlink(missing_ok=True)
    write_toc(book_dir, stems, generated_pages=complete)
    t0 = time.perf_counter()
    cmd = [str(Path(sys.executable).parent / "jupyter-book"), "build", str(book_dir), "-W", "-n", "--keep-going", "-q"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        # the saved Sphinx environment would hide these warnings from the next incremental build
        shutil.rmtree(book_dir / "_build", ignore_errors=True)
        raise RuntimeError(
            "jupyter-book build failed (warnings are errors):\n" + proc.stdout[-6000:] + proc.stderr[-6000:]
        )
    index = book_dir / "_build" / "html" / "index.html"
    if not index.exists():
        raise RuntimeError(f"jupyter-book reported success but {index} is missing")
    if progress:
        print(f"book built in {time.perf_counter() - t0:.1f} s", flush=True)
    return index


def _publish(index: Path) -> Path:
    """Copy the built HTML to ``book/_build/html`` (only the files that changed)."""
    src, dst = index.parent, BOOK_SRC / "_build" / "html"
    wanted = set()
    for p in src.rglob("*"):
        if p.is_file():
            rel = p.relative_to(src)
            wanted.add(rel)
            copy_if_changed(p, dst / rel)
    for p in sorted(dst.rglob("*"), reverse=True):
        rel = p.relative_to(dst)
        if p.is_file() and rel not in wanted:
            p.unlink()
        elif p.is_dir() and not any(p.iterdir()):
            p.rmdir()
    return dst / "index.html"


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: ``chapter <stem>`` or ``book`` (see the module docstring).

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments; default ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit status: 0, or 1 if a notebook or the book build failed.
    """
    ap = argparse.ArgumentParser(prog="python -m cfs_book", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("chapter", help="execute one notebook")
    c.add_argument("stem")
    c.add_argument("--profile", default="quick", choices=PROFILES)
    b = sub.add_parser("book", help="execute every notebook and build the HTML book")
    b.add_argument("--profile", default="full", choices=PROFILES)
    b.add_argument("--build-dir", default=None)
    b.add_argument("--publish", action="store_true",
                   help="copy the HTML to book/_build/html")
    b.add_argument("--jobs", type=int, default=None, help="notebooks at once (default: the number of cores)")
    for p in (b, c):
        p.add_argument("--fresh", action="store_true", help="execute again even if the cache holds a run")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    try:
        if args.cmd == "chapter":
            if args.stem not in available_notebooks():
                ap.error(f"no notebook {args.stem!r}; available: {available_notebooks()}")
            out_dir = ROOT / "build" / args.profile / "book" / "chapters"
            jobs = chapter_jobs(args.profile, out_dir, ROOT / "results", [args.stem])
            execute_chapters(jobs, fresh=args.fresh)
            print(f"executed copy: {jobs[0].output}")
            print(f"results: {jobs[0].results}")
            return 0
        index = build_book(args.profile, build_dir=args.build_dir, fresh=args.fresh, n_jobs=args.jobs)
    except ChapterFailures as exc:
        print(f"\n{exc}", file=sys.stderr, flush=True)
        return 1
    except RuntimeError as exc:
        print(f"\n{exc}", file=sys.stderr, flush=True)
        return 1
    if args.publish:
        index = _publish(index)
    print(f"book: {index}  ({time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
