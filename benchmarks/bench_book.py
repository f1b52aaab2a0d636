"""Wall times of the book build: cold, warm, one chapter changed (run by hand, not a test).

usage: python benchmarks/bench_book.py [--profile full|quick] [--changed STEM] [--jobs N]

Copies the sources of the repository (package, book machinery, notebooks,
book, data, requirements) to ``build/bench/repo`` so that its cache, results
and built book are its own and a notebook can be changed without touching the
checkout, then times ``python -m cfs_book book --profile <profile>`` there,
exactly as ``make book`` runs it:

1. **cold** -- empty cache, nothing built;
2. **warm** -- again, nothing changed (every chapter from the cache, Sphinx
   incremental);
3. **one chapter changed** -- a markdown cell appended to ``STEM`` (default
   ``04_lft_modification``): only that notebook executes again.

Also recorded: each chapter's wall time in the cold run and their sum (what a
serial build would spend executing), and the machine's core count and load.
Writes ``benchmarks/results_book.json``.
"""
from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import nbformat

ROOT = Path(__file__).resolve().parent.parent
COPY = ROOT / "build" / "bench" / "repo"
OUT = Path(__file__).resolve().parent / "results_book.json"
_SOURCES = ("cfs_support", "cfs_book", "notebooks", "book", "data", "benchmarks", "requirements.txt",
            "pyproject.toml")
_IGNORE = shutil.ignore_patterns("_build", "__pycache__", "*.pyc", "chapters", "scorecard.md", "_toc.yml")
_SUMMARY = re.compile(r"(\d+) notebooks: (\d+) executed, (\d+) cached, (\d+) failed")


def _copy_sources() -> None:
    if COPY.exists():
        shutil.rmtree(COPY)
    COPY.mkdir(parents=True)
    for name in _SOURCES:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, COPY / name, ignore=_IGNORE)
        elif src.exists():
            shutil.copy2(src, COPY / name)


def _run(profile: str, jobs: int | None) -> dict:
    cmd = [sys.executable, "-m", "cfs_book", "book", "--profile", profile]
    if jobs:
        cmd += ["--jobs", str(jobs)]
    env = dict(os.environ, PYTHONPATH=str(COPY), OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1",
               MKL_NUM_THREADS="1")
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=COPY, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"book build failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}")
    m = _SUMMARY.search(proc.stdout)
    counts = dict(zip(("notebooks", "executed", "cached", "failed"), map(int, m.groups()))) if m else {}
    return {"wall_s": round(wall, 1), **counts}


def _touch_notebook(stem: str) -> None:
    path = COPY / "notebooks" / f"{stem}.ipynb"
    nb = nbformat.read(path, as_version=4)
    nb.cells.append(nbformat.v4.new_markdown_cell("*(benchmark: one chapter changed)*"))
    nbformat.write(nb, path)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--profile", default="full", choices=("quick", "full"))
    ap.add_argument("--changed", default="04_lft_modification")
    ap.add_argument("--jobs", type=int, default=None)
    args = ap.parse_args()
    _copy_sources()
    load = os.getloadavg()
    print(f"cold build ({args.profile}) in {COPY} ...", flush=True)
    cold = _run(args.profile, args.jobs)
    durations = json.loads((COPY / "build" / "cache" / "durations.json").read_text())
    per_chapter = {k.split("|")[0]: v for k, v in durations.items() if k.split("|")[1] == args.profile}
    print(f"  {cold}\nwarm build ...", flush=True)
    warm = _run(args.profile, args.jobs)
    print(f"  {warm}\none chapter changed ({args.changed}) ...", flush=True)
    _touch_notebook(args.changed)
    changed = _run(args.profile, args.jobs)
    print(f"  {changed}", flush=True)
    result = {
        "what": "wall time of `python -m cfs_book book` (what `make book` runs), in a copy of the sources",
        "date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
        "profile": args.profile,
        "cores": len(os.sched_getaffinity(0)),
        "load_average_at_start": [round(x, 2) for x in load],
        "cold": cold,
        "warm": warm,
        "one_chapter_changed": {"notebook": args.changed, **changed},
        "per_chapter_s": dict(sorted(per_chapter.items(), key=lambda kv: -kv[1])),
        "sum_of_chapter_times_s": round(sum(per_chapter.values()), 1),
    }
    OUT.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
