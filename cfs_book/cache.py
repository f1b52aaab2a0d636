"""A content-addressed cache of executed chapter notebooks and their results JSON.

A chapter's execution is a pure function of what goes into it, so it is
stored under a key that hashes all of that (:func:`execution_key`):

* the notebook file (``notebooks/<stem>.ipynb``, code and markdown);
* the parameters papermill injects (the profile's values, ``profile`` and
  ``results_dir``);
* the science package's source: every ``cfs_support/**/*.py``;
* the data the notebooks read: every file under ``data/`` and the benchmark
  results a notebook quotes (``benchmarks/results_*.json``, except the book's
  own timing file ``results_book.json``, which is an output of the book);
* ``requirements.txt`` (every dependency is pinned there) and the Python
  version;
* the OpenBLAS kernel set for the execution (``OPENBLAS_CORETYPE``, or
  ``"default"`` for the CPU's own choice): a different kernel may change the
  last digits of a result.

An entry is a directory ``<cache>/<key[:2]>/<key>/`` holding the executed
notebook, the results JSON and ``meta.json`` (stem, wall time, date).  It is
written to a temporary directory and renamed into place only after a
successful execution, so the cache never holds, and never serves, a failed or
half-written run.  The default location is ``build/cache/`` (gitignored);
``make book FRESH=1`` executes every chapter again and replaces its entries.

Why not jupyter-cache
---------------------
Jupyter Book ships jupyter-cache, and it is the right tool for a book whose
notebooks are self-contained; it is not used here because

* its key hashes a notebook's code cells and kernelspec only: the package
  source, the data files, the pinned requirements and the BLAS kernel that
  decide a chapter's numbers are outside it (they could be smuggled in as
  notebook metadata, but the key would then no longer be what jupyter-cache
  says it is);
* its executors run notebooks through nbclient, not papermill, so the
  per-profile parameter injection (and papermill's record of the failing cell)
  would have to be rebuilt around it;
* a chapter's product is two files, the executed notebook *and* the results
  JSON the notebook writes to ``results_dir`` outside the notebook's folder;
  jupyter-cache's artifacts are files under the notebook's own execution
  folder, and the scorecard needs the JSON next to the other chapters';
* its store is one SQLite database, written to from parallel workers.

A directory per key with an atomic rename does all of this in a page of code.
"""
from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
import platform
import shutil
import tempfile
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = [
    "CACHE_VERSION", "DEFAULT_CACHE_DIR", "BOOK_PAGE_DATA", "input_files", "inputs_digest", "execution_key",
    "CacheEntry", "NotebookCache", "copy_if_changed",
]

#: Bumped when the layout of an entry or the meaning of the key changes.
CACHE_VERSION = 1

_ROOT = Path(__file__).resolve().parent.parent
#: Where ``make book`` and the tests keep the cache (gitignored with ``build/``).
DEFAULT_CACHE_DIR = _ROOT / "build" / "cache"

#: Timings of the book and of ``make test`` (no notebook reads them).
_EXCLUDED_BENCHMARKS = ("results_book.json", "results_ci.json")


#: Data files read only when the book's generated pages are written (:mod:`cfs_book.pages`), never by a
#: notebook: editing them must not re-execute the chapters.
BOOK_PAGE_DATA = ("errata.yaml", "conclusions.yaml")


def input_files(root: str | os.PathLike = _ROOT) -> list[Path]:
    """The repository files, besides the notebook itself, a chapter's results depend on.

    Parameters
    ----------
    root : path-like
        The repository root.

    Returns
    -------
    list of Path
        ``cfs_support/**/*.py``, every file under ``data/`` (except the
        book-only pages' data, :data:`BOOK_PAGE_DATA`),
        ``benchmarks/results_*.json`` (without the book's and the CI's own
        timings), the
        figure house style (``notebooks/matplotlibrc``, the kernel profile
        ``notebooks/ipython/**/*.py``) and ``requirements.txt``, sorted.
    """
    root = Path(root)
    files = [p for p in (root / "cfs_support").rglob("*.py") if "__pycache__" not in p.parts]
    files += [p for p in (root / "data").rglob("*") if p.is_file() and p.name not in BOOK_PAGE_DATA]
    files += [p for p in [root / "notebooks" / "matplotlibrc"] if p.is_file()]
    files += [p for p in (root / "notebooks" / "ipython").rglob("*.py") if "__pycache__" not in p.parts]
    files += [p for p in (root / "benchmarks").glob("results_*.json") if p.name not in _EXCLUDED_BENCHMARKS]
    req = root / "requirements.txt"
    if req.exists():
        files.append(req)
    return sorted(files)


def _digest_files(files: Iterable[Path], root: Path) -> str:
    h = hashlib.sha256()
    for p in files:
        rel = p.relative_to(root).as_posix()
        data = p.read_bytes()
        h.update(f"{rel}\0{len(data)}\0".encode())
        h.update(data)
    return h.hexdigest()


def inputs_digest(root: str | os.PathLike = _ROOT) -> str:
    """SHA-256 over the path and content of every file of :func:`input_files`.

    Computed once per book build and shared by every chapter's key.

    Parameters
    ----------
    root : path-like
        The repository root.

    Returns
    -------
    str
        Hex digest.
    """
    root = Path(root).resolve()
    return _digest_files(input_files(root), root)


def execution_key(notebook: str | os.PathLike, parameters: Mapping[str, Any], inputs: str,
                  coretype: str | None, figures: bool = True) -> str:
    """The cache key of one execution of one notebook.

    Parameters
    ----------
    notebook : path-like
        The source notebook (its bytes are hashed).
    parameters : mapping
        The parameters papermill injects (JSON-serialisable).
    inputs : str
        :func:`inputs_digest` of the repository.
    coretype : str or None
        The OpenBLAS kernel (``OPENBLAS_CORETYPE``) of the execution; ``None``
        for the CPU's default.
    figures : bool
        Whether the execution renders its figures (``False``: the
        :mod:`cfs_book.nofigures` backend; such an execution is never served
        for one that renders them).  The key of a rendering execution is the
        same as before this option existed.

    Returns
    -------
    str
        Hex SHA-256 key.
    """
    nb_hash = hashlib.sha256(Path(notebook).read_bytes()).hexdigest()
    payload = {
        "version": CACHE_VERSION,
        "notebook": nb_hash,
        "parameters": json.loads(json.dumps(dict(parameters), sort_keys=True, default=str)),
        "inputs": inputs,
        "openblas_coretype": coretype or "default",
        "python": platform.python_version(),
    }
    if not figures:
        payload["figures"] = False
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def copy_if_changed(src: str | os.PathLike, dst: str | os.PathLike) -> bool:
    """Copy ``src`` to ``dst`` unless ``dst`` already holds the same bytes.

    An unchanged file keeps its modification time, so Sphinx's incremental
    build does not read it again; a changed one gets a new time.

    Parameters
    ----------
    src, dst : path-like
        Source and destination files.

    Returns
    -------
    bool
        Whether ``dst`` was written.
    """
    src, dst = Path(src), Path(dst)
    data = src.read_bytes()
    if dst.exists() and dst.read_bytes() == data:
        return False
    dst.parent.mkdir(parents=True, exist_ok=True)
    tmp = dst.with_name(f".{dst.name}.tmp{os.getpid()}")
    tmp.write_bytes(data)
    os.replace(tmp, dst)
    return True


@dataclass(frozen=True)
class CacheEntry:
    """One stored successful execution.

    Attributes
    ----------
    key : str
        The :func:`execution_key`.
    path : Path
        The entry's directory.
    notebook : Path
        The executed notebook.
    results : Path
        The results JSON the notebook wrote.
    meta : dict
        ``stem``, ``seconds`` (wall time of the execution), ``created`` (UTC,
        ISO 8601) and ``coretype``.
    """

    key: str
    path: Path
    notebook: Path
    results: Path
    meta: dict


class NotebookCache:
    """The directory store of executed notebooks (see the module docstring).

    Parameters
    ----------
    root : path-like, optional
        The cache directory; default :data:`DEFAULT_CACHE_DIR`.
    """

    def __init__(self, root: str | os.PathLike | None = None) -> None:
        self.root = Path(root) if root is not None else DEFAULT_CACHE_DIR

    def _dir(self, key: str) -> Path:
        if len(key) < 8 or not all(c in "0123456789abcdef" for c in key):
            raise ValueError(f"cache key must be a hex digest, got {key!r}")
        return self.root / key[:2] / key

    def lookup(self, key: str) -> CacheEntry | None:
        """The entry stored under ``key``, or ``None``.

        Parameters
        ----------
        key : str
            An :func:`execution_key`.

        Returns
        -------
        CacheEntry or None
            ``None`` when nothing complete is stored under the key.
        """
        d = self._dir(key)
        meta_file = d / "meta.json"
        if not meta_file.is_file():
            return None
        try:
            meta = json.loads(meta_file.read_text())
        except (OSError, ValueError):
            return None
        nb, res = d / meta.get("notebook_file", ""), d / meta.get("results_file", "")
        if not (meta.get("ok") is True and nb.is_file() and res.is_file()):
            return None
        return CacheEntry(key, d, nb, res, meta)

    def store(self, key: str, stem: str, executed: str | os.PathLike, results: str | os.PathLike,
              seconds: float, coretype: str | None = None) -> CacheEntry:
        """Store a successful execution (atomically; an existing entry is replaced).

        Parameters
        ----------
        key : str
            The :func:`execution_key` of the execution.
        stem : str
            The notebook's stem.
        executed : path-like
            The executed notebook.
        results : path-like
            The results JSON it wrote.
        seconds : float
            Wall time of the execution.
        coretype : str or None
            The OpenBLAS kernel it ran under.

        Returns
        -------
        CacheEntry
            The stored entry.

        Raises
        ------
        ValueError
            If the executed notebook or the results file is missing.
        """
        executed, results = Path(executed), Path(results)
        for p, what in ((executed, "executed notebook"), (results, "results JSON")):
            if not p.is_file():
                raise ValueError(f"cannot cache {stem}: its {what} {p} does not exist")
        final = self._dir(key)
        final.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{key[:12]}.", dir=final.parent))
        shutil.copyfile(executed, tmp / executed.name)
        shutil.copyfile(results, tmp / results.name)
        meta = {
            "ok": True, "stem": stem, "seconds": round(float(seconds), 2), "coretype": coretype or "default",
            "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "notebook_file": executed.name, "results_file": results.name,
        }
        # meta.json last: an entry without it is incomplete and never served
        (tmp / "meta.json").write_text(json.dumps(meta, indent=1))
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)
        entry = self.lookup(key)
        assert entry is not None
        return entry

    def discard(self, key: str) -> None:
        """Remove the entry stored under ``key``, if any.

        Parameters
        ----------
        key : str
            An :func:`execution_key`.
        """
        d = self._dir(key)
        if d.exists():
            shutil.rmtree(d)

    def durations(self) -> dict[str, float]:
        """The last recorded wall time of each job label (for longest-first scheduling).

        Returns
        -------
        dict
            ``{label: seconds}`` from ``<cache>/durations.json`` (empty if absent).
        """
        f = self.root / "durations.json"
        try:
            data = json.loads(f.read_text())
        except (OSError, ValueError):
            return {}
        return {str(k): float(v) for k, v in data.items()}

    def record_durations(self, seconds: Mapping[str, float]) -> None:
        """Merge measured wall times into ``<cache>/durations.json``.

        Parameters
        ----------
        seconds : mapping
            ``{label: seconds}`` of the executions just run.
        """
        data = self.durations()
        data.update({k: round(float(v), 2) for k, v in seconds.items()})
        self.root.mkdir(parents=True, exist_ok=True)
        tmp = self.root / f".durations.{os.getpid()}.tmp"
        tmp.write_text(json.dumps(dict(sorted(data.items())), indent=1))
        os.replace(tmp, self.root / "durations.json")
