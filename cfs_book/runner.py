"""Parallel execution of chapter notebooks: one process per chapter, cached, reported.

:func:`run_jobs` executes a list of :class:`Job` (one notebook with its
papermill parameters each):

* **cache first** -- a job whose :func:`cfs_book.cache.execution_key` is
  stored is not executed: its executed copy and results JSON are copied out
  of :class:`cfs_book.cache.NotebookCache` (``fresh=True`` or
  ``Job.use_cache=False`` skips the look-up; the new run replaces the entry);
* **in parallel** -- the others run as separate worker processes
  (``python -m cfs_book.runner``, each starting its own kernel), as many at
  once as there are cores (``n_jobs``), longest first (the last measured wall
  time of each job -- or of the same chapter under another kernel -- else
  ``Job.expected_seconds``), each with single-threaded
  BLAS (``OPENBLAS_NUM_THREADS=OMP_NUM_THREADS=MKL_NUM_THREADS=1``) and, if
  the job asks for one, its own OpenBLAS kernel (``OPENBLAS_CORETYPE``);
* **a live line per chapter** -- a tqdm bar per job on a terminal (cell
  ``i/n``), plain lines (start, every quarter, end) in a log;
* **failures reported, not fatal to the others** -- a failing notebook is
  reported with its name, the failing cell's first source line and the
  error; the other jobs still run to the end; :meth:`RunReport.raise_for_failures`
  then raises :class:`ChapterFailures`.  A failed run is never cached, its
  results JSON is removed, and the executed copy (with the traceback) is left
  at ``Job.output`` for inspection.

Ctrl-C stops the workers (and their kernels) and re-raises.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures import TimeoutError as _FutureTimeout
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .cache import NotebookCache, copy_if_changed, execution_key, inputs_digest

#: ``MPLBACKEND`` of a job with ``figures=False`` (the value of :data:`cfs_book.nofigures.BACKEND`; the
#: backend module imports matplotlib, which the parent process does not need).
NO_FIGURES_BACKEND = "module://cfs_book.nofigures"

__all__ = [
    "BLAS_THREAD_VARS", "NO_FIGURES_BACKEND", "Job", "ChapterError", "Outcome", "RunReport", "ChapterFailures",
    "available_cores", "worker_environment", "run_jobs", "worker_main",
]

_ROOT = Path(__file__).resolve().parent.parent
_TAG = "@@cfs"

#: Environment variables that cap the BLAS/OpenMP threads of a worker at one.
BLAS_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


@dataclass
class Job:
    """One notebook execution.

    Attributes
    ----------
    name : str
        Display name (the notebook stem, with the kernel where one is forced).
    stem : str
        The notebook's stem; its results file is ``results``.
    notebook : Path
        The source notebook.
    parameters : dict
        What papermill injects.
    output : Path
        Where the executed copy goes.
    results : Path
        The results JSON the notebook writes (from ``parameters``).
    cwd : Path
        The kernel's working directory.
    coretype : str or None
        ``OPENBLAS_CORETYPE`` for this execution; ``None`` inherits the
        caller's setting (usually unset: the CPU's own kernel).
    use_cache : bool
        Look the job up in the cache before executing it.
    expected_seconds : float
        Wall time assumed for scheduling until one has been measured.
    figures : bool
        Render the notebook's figures (the default).  ``False`` runs the
        kernel with the :mod:`cfs_book.nofigures` matplotlib backend: every
        figure is built but none is rendered, for an execution whose only
        product is its results JSON (the determinism check's second run).
    """

    name: str
    stem: str
    notebook: Path
    parameters: dict[str, Any]
    output: Path
    results: Path
    cwd: Path
    coretype: str | None = None
    use_cache: bool = True
    expected_seconds: float = 0.0
    figures: bool = True

    @property
    def effective_coretype(self) -> str | None:
        """The OpenBLAS kernel the job runs under (``None``: the CPU's default)."""
        return self.coretype or os.environ.get("OPENBLAS_CORETYPE") or None

    @property
    def timing_key(self) -> str:
        """Label of the job's measured wall time in the cache's ``durations.json``."""
        return f"{self.stem}|{self.parameters.get('profile', '')}|{self.effective_coretype or 'default'}"


@dataclass
class ChapterError:
    """Where and how a notebook failed.

    Attributes
    ----------
    error_type : str
        Exception class name (``ValueError``, ...).
    message : str
        The exception's message.
    cell_index : int or None
        Index of the failing cell in the executed notebook (``None`` when the
        failure is outside a cell, e.g. the kernel died).
    first_line : str
        The failing cell's first non-blank source line.
    detail : str
        Extra text: the worker's traceback or the tail of its log.
    """

    error_type: str
    message: str
    cell_index: int | None = None
    first_line: str = ""
    detail: str = ""

    def describe(self) -> str:
        """Two lines: the failing cell and the error."""
        where = (f"cell {self.cell_index}: {self.first_line}" if self.cell_index is not None
                 else "outside any cell")
        msg = self.message.strip().splitlines()
        return f"{where}\n{self.error_type}: {msg[0] if msg else ''}" + (
            "" if len(msg) <= 1 else f" (+{len(msg) - 1} more lines)")


@dataclass
class Outcome:
    """What became of one :class:`Job`.

    Attributes
    ----------
    job : Job
    status : {"executed", "cached", "failed"}
    seconds : float
        Wall time of this run (for ``cached``: of the stored execution).
    key : str
        The job's cache key.
    error : ChapterError or None
        Set when ``status == "failed"``.
    cpu_seconds : float or None
        CPU time (user + system) of the worker and its kernel, for an
        execution of this run; ``None`` when not measured (cached, or the
        worker died).
    """

    job: Job
    status: str
    seconds: float
    key: str
    error: ChapterError | None = None
    cpu_seconds: float | None = None

    def line(self) -> str:
        """One line for the summary."""
        if self.status == "failed":
            assert self.error is not None
            return f"{self.job.name}: FAILED after {self.seconds:.1f} s -- " + self.error.describe().replace(
                "\n", " -- ")
        if self.status == "cached":
            return f"{self.job.name}: cached (executed in {self.seconds:.1f} s, key {self.key[:12]})"
        cpu = "" if self.cpu_seconds is None else f" ({self.cpu_seconds:.1f} s CPU)"
        return f"{self.job.name}: executed in {self.seconds:.1f} s{cpu}"


@dataclass
class RunReport:
    """The outcomes of :func:`run_jobs`, in the order the jobs were given.

    Attributes
    ----------
    outcomes : list of Outcome
    wall_seconds : float
        Wall time of the whole run.
    """

    outcomes: list[Outcome] = field(default_factory=list)
    wall_seconds: float = 0.0

    @property
    def failures(self) -> list[Outcome]:
        """The failed jobs."""
        return [o for o in self.outcomes if o.status == "failed"]

    @property
    def executed_seconds(self) -> float:
        """Sum of the wall times of the jobs executed in this run."""
        return sum(o.seconds for o in self.outcomes if o.status != "cached")

    @property
    def cpu_seconds(self) -> float:
        """Sum of the measured CPU times of the jobs executed in this run."""
        return sum(o.cpu_seconds or 0.0 for o in self.outcomes if o.status != "cached")

    def summary(self) -> str:
        """One line per job and a total."""
        n = {s: sum(o.status == s for o in self.outcomes) for s in ("executed", "cached", "failed")}
        lines = [o.line() for o in self.outcomes]
        lines.append(f"{len(self.outcomes)} notebooks: {n['executed']} executed, {n['cached']} cached, "
                     f"{n['failed']} failed; {self.wall_seconds:.1f} s wall, "
                     f"{self.executed_seconds:.1f} s of execution ({self.cpu_seconds:.1f} s CPU)")
        return "\n".join(lines)

    def raise_for_failures(self) -> None:
        """Raise :class:`ChapterFailures` if any job failed.

        Raises
        ------
        ChapterFailures
            Naming every failed notebook, its failing cell and error.
        """
        if self.failures:
            raise ChapterFailures(self.failures)


class ChapterFailures(RuntimeError):
    """One or more notebooks failed; the message names each, its cell and error.

    Parameters
    ----------
    failures : list of Outcome
        The failed outcomes.
    """

    def __init__(self, failures: Sequence[Outcome]) -> None:
        self.failures = list(failures)
        parts = []
        for o in self.failures:
            assert o.error is not None
            parts.append(f"{o.job.name} (executed copy: {o.job.output})\n  "
                         + o.error.describe().replace("\n", "\n  "))
        super().__init__(f"{len(self.failures)} notebook(s) failed:\n" + "\n".join(parts))


def available_cores() -> int:
    """The number of CPU cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def worker_environment(coretype: str | None = None, base: Mapping[str, str] | None = None,
                       figures: bool = True) -> dict[str, str]:
    """The environment of a worker process and its kernel.

    Parameters
    ----------
    coretype : str, optional
        ``OPENBLAS_CORETYPE`` to force (e.g. ``"Sandybridge"``); ``None``
        keeps ``base``'s setting.
    base : mapping, optional
        Starting environment; default ``os.environ``.
    figures : bool
        ``True``: no ``MPLBACKEND`` (a caller's setting is dropped), so the
        kernel renders its figures inline as the book needs; ``False``:
        ``MPLBACKEND`` selects :data:`cfs_book.nofigures.BACKEND` (figures
        built, never rendered).

    Returns
    -------
    dict
        ``base`` with one BLAS/OpenMP thread, ``CFS_SWEEP_JOBS=1`` unless
        set (no process pools inside a chapter), the repository first on
        ``PYTHONPATH`` (the kernel imports this checkout's ``cfs_support``, the
        one the cache key hashed), ``IPYTHONDIR`` the book's kernel profile
        (``notebooks/ipython``: SVG inline figures, no history database) and
        the kernel set; ``MPLBACKEND`` as ``figures`` says.
    """
    env = dict(os.environ if base is None else base)
    env.pop("MPLBACKEND", None)
    if not figures:
        env["MPLBACKEND"] = NO_FIGURES_BACKEND
    for var in BLAS_THREAD_VARS:
        env[var] = "1"
    env["PYDEVD_DISABLE_FILE_VALIDATION"] = "1"
    env["IPYTHONDIR"] = str(_ROOT / "notebooks" / "ipython")  # the book's figure format (house style)
    env.setdefault("CFS_SWEEP_JOBS", "1")  # the chapters already run one per core: no nested pools
    paths = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    env["PYTHONPATH"] = os.pathsep.join([str(_ROOT)] + [p for p in paths if Path(p).resolve() != _ROOT])
    if coretype:
        env["OPENBLAS_CORETYPE"] = coretype
    return env


class _Progress:
    """A tqdm bar per job on a terminal, plain lines otherwise."""

    def __init__(self, jobs: Sequence[Job], enabled: bool, stream: Any = None) -> None:
        self.stream = stream if stream is not None else sys.stdout
        self.enabled = enabled
        self.tty = enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.lock = threading.Lock()
        self.bars: dict[int, Any] = {}
        self.quarter: dict[int, int] = {}
        self.width = max((len(j.name) for j in jobs), default=10)
        self.index = {id(j): i for i, j in enumerate(jobs)}
        if self.tty:
            import shutil

            from tqdm.auto import tqdm

            size = shutil.get_terminal_size((100, 24))  # falls back where the terminal reports 0 x 0
            ncols, nrows = size.columns, max(size.lines, len(jobs) + 2)
            for i, j in enumerate(jobs):
                self.bars[i] = tqdm(total=1, desc=j.name.ljust(self.width), position=i, leave=True,
                                    unit="cell", file=self.stream, ncols=ncols, nrows=nrows,
                                    bar_format="{desc} {bar:20} {n_fmt}/{total_fmt} cells "
                                               "[{elapsed}]{postfix}")
                self.bars[i].set_postfix_str("waiting", refresh=True)

    def _say(self, job: Job, text: str) -> None:
        with self.lock:
            print(f"[{job.name.ljust(self.width)}] {text}", file=self.stream, flush=True)

    def started(self, job: Job, n_cells: int) -> None:
        if not self.enabled:
            return
        i = self.index[id(job)]
        if self.tty:
            bar = self.bars[i]
            bar.reset(total=n_cells)
            bar.set_postfix_str("running", refresh=True)
        else:
            self._say(job, f"started ({n_cells} cells)")

    def cell(self, job: Job, done: int, n_cells: int) -> None:
        if not self.enabled:
            return
        i = self.index[id(job)]
        if self.tty:
            bar = self.bars[i]
            bar.n = done
            bar.refresh()
        else:
            q = (4 * done) // max(n_cells, 1)
            if q > self.quarter.get(i, 0) and q < 4:
                self.quarter[i] = q
                self._say(job, f"cell {done}/{n_cells}")

    def finished(self, outcome: Outcome) -> None:
        if not self.enabled:
            return
        i = self.index[id(outcome.job)]
        text = outcome.line().split(": ", 1)[1]
        if self.tty:
            bar = self.bars[i]
            if outcome.status != "failed":
                bar.n = bar.total
            bar.set_postfix_str(text.split(" -- ")[0], refresh=True)
        else:
            self._say(outcome.job, text)

    def close(self) -> None:
        for bar in self.bars.values():
            bar.close()


def _first_line(source: str) -> str:
    for line in source.splitlines():
        if line.strip():
            return line.strip()
    return ""


def _log_tail(path: Path, n: int = 15) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-n:])
    except OSError:
        return ""


class _Runner:
    def __init__(self, cache: NotebookCache, progress: _Progress) -> None:
        self.cache = cache
        self.progress = progress
        self.procs: dict[int, subprocess.Popen] = {}
        self.lock = threading.Lock()
        self.stopping = False

    def execute(self, job: Job, key: str) -> Outcome:
        """Run one job in a worker process and report it (called from a pool thread)."""
        outcome = self._execute(job, key)
        self.progress.finished(outcome)
        return outcome

    def _execute(self, job: Job, key: str) -> Outcome:
        if self.stopping:
            return Outcome(job, "failed", 0.0, key, ChapterError("KeyboardInterrupt", "interrupted"))
        staging = self.cache.root / "staging"
        logs = self.cache.root / "logs"
        staging.mkdir(parents=True, exist_ok=True)
        logs.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f"{job.stem}.", dir=staging))
        executed = tmp / f"{job.stem}.ipynb"
        status_file = tmp / "status.json"
        spec = {"notebook": str(job.notebook), "output": str(executed), "parameters": job.parameters,
                "cwd": str(job.cwd)}
        (tmp / "job.json").write_text(json.dumps(spec))
        job.results.parent.mkdir(parents=True, exist_ok=True)
        job.results.unlink(missing_ok=True)  # a stale file must not pass for this run's
        log = logs / f"{job.name.replace('@', '-')}.log"
        t0 = time.perf_counter()
        with open(log, "w") as log_fh:
            proc = subprocess.Popen(
                [sys.executable, "-m", "cfs_book.runner", str(tmp / "job.json"), str(status_file)],
                stdout=subprocess.PIPE, stderr=log_fh, stdin=subprocess.DEVNULL, text=True, cwd=str(_ROOT),
                env=worker_environment(job.coretype, figures=job.figures), start_new_session=True,
            )
            with self.lock:
                self.procs[proc.pid] = proc
            n_cells = 1
            try:
                assert proc.stdout is not None
                for line in proc.stdout:
                    parts = line.split()
                    if len(parts) >= 3 and parts[0] == _TAG:
                        if parts[1] == "start":
                            n_cells = int(parts[2])
                            self.progress.started(job, n_cells)
                        elif parts[1] == "cell":
                            self.progress.cell(job, int(parts[2]), n_cells)
                    else:
                        log_fh.write(line)
                rc = proc.wait()
            finally:
                with self.lock:
                    self.procs.pop(proc.pid, None)
        seconds = time.perf_counter() - t0
        error = None
        try:
            status = json.loads(status_file.read_text())
        except (OSError, ValueError):
            status = None
        if status is None:
            error = ChapterError("WorkerDied", f"worker exited with code {rc} without a status",
                                 detail=_log_tail(log))
        elif not status.get("ok"):
            error = ChapterError(status.get("error_type", "Error"), status.get("error", ""),
                                 status.get("cell_index"), status.get("first_line", ""),
                                 status.get("traceback", "") or _log_tail(log))
        elif not job.results.is_file():
            error = ChapterError("MissingResults", f"the notebook ran but wrote no results file {job.results}")
        cpu = None if status is None else status.get("cpu_seconds")
        if executed.is_file():
            copy_if_changed(executed, job.output)
        if error is not None:
            job.results.unlink(missing_ok=True)
            _rmtree(tmp)
            return Outcome(job, "failed", seconds, key, error, cpu)
        self.cache.store(key, job.stem, executed, job.results, seconds, job.effective_coretype)
        _rmtree(tmp)
        return Outcome(job, "executed", seconds, key, cpu_seconds=cpu)

    def stop(self) -> None:
        self.stopping = True
        with self.lock:
            procs = list(self.procs.values())
        for proc in procs:
            try:
                os.killpg(proc.pid, signal.SIGTERM)
            except (ProcessLookupError, PermissionError):
                pass


def _rmtree(path: Path) -> None:
    import shutil

    shutil.rmtree(path, ignore_errors=True)


def _expected(job: Job, known: Mapping[str, float]) -> float:
    """Wall time to schedule by: measured for this job, else for the same chapter and profile
    under another kernel, else the job's own hint."""
    if job.timing_key in known:
        return known[job.timing_key]
    prefix = job.timing_key.rsplit("|", 1)[0] + "|"
    other = [v for k, v in known.items() if k.startswith(prefix)]
    return max(other) if other else job.expected_seconds


def run_jobs(jobs: Sequence[Job], n_jobs: int | None = None, cache: NotebookCache | None = None,
             fresh: bool = False, progress: bool = True, stream: Any = None,
             inputs: str | None = None) -> RunReport:
    """Execute notebooks in parallel worker processes, reusing cached executions.

    Parameters
    ----------
    jobs : sequence of Job
        The executions; their ``output`` and ``results`` paths must be
        distinct.
    n_jobs : int, optional
        Workers at once; default :func:`available_cores`.
    cache : NotebookCache, optional
        Default ``NotebookCache()`` (``build/cache``).
    fresh : bool
        Execute every job, whatever the cache holds (the new runs replace
        the entries).
    progress : bool
        Show a live line per job.
    stream : file-like, optional
        Where progress goes; default ``sys.stdout``.
    inputs : str, optional
        :func:`cfs_book.cache.inputs_digest` (computed if not given).

    Returns
    -------
    RunReport
        One outcome per job, in the order given.  Failures do not raise here:
        call :meth:`RunReport.raise_for_failures`.

    Raises
    ------
    ValueError
        For ``n_jobs < 1`` or two jobs writing the same file.
    KeyboardInterrupt
        After stopping the workers, on Ctrl-C.
    """
    jobs = list(jobs)
    n_jobs = available_cores() if n_jobs is None else int(n_jobs)
    if n_jobs < 1:
        raise ValueError(f"n_jobs must be at least 1, got {n_jobs}")
    for attr in ("output", "results"):
        paths = [Path(getattr(j, attr)).resolve() for j in jobs]
        if len(set(paths)) != len(paths):
            raise ValueError(f"two jobs write the same {attr} file; give each job its own")
    cache = cache or NotebookCache()
    inputs = inputs or inputs_digest()
    t0 = time.perf_counter()
    show = _Progress(jobs, progress, stream)
    outcomes: dict[int, Outcome] = {}
    todo: list[tuple[int, Job, str]] = []
    try:
        for i, job in enumerate(jobs):
            key = execution_key(job.notebook, job.parameters, inputs, job.effective_coretype, job.figures)
            entry = cache.lookup(key) if (job.use_cache and not fresh) else None
            if entry is not None:
                copy_if_changed(entry.notebook, job.output)
                copy_if_changed(entry.results, job.results)
                outcomes[i] = Outcome(job, "cached", float(entry.meta.get("seconds", 0.0)), key)
                show.finished(outcomes[i])
            else:
                todo.append((i, job, key))
        known = cache.durations()
        todo.sort(key=lambda t: -_expected(t[1], known))
        runner = _Runner(cache, show)
        pool = ThreadPoolExecutor(max_workers=n_jobs, thread_name_prefix="cfs-book")
        futures = {}
        try:
            for i, job, key in todo:
                futures[i] = pool.submit(runner.execute, job, key)
            for i, fut in futures.items():
                while True:
                    try:
                        outcomes[i] = fut.result(timeout=0.5)
                        break
                    except _FutureTimeout:
                        continue
        except BaseException:
            runner.stop()
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
        done = {o.job.timing_key: o.seconds for o in outcomes.values() if o.status == "executed"}
        if done:
            cache.record_durations(done)
    finally:
        show.close()
    return RunReport([outcomes[i] for i in range(len(jobs))], time.perf_counter() - t0)


# ---------------------------------------------------------------- worker side
def _execute(spec: Mapping[str, Any]) -> dict[str, Any]:
    import papermill as pm
    from papermill.exceptions import PapermillExecutionError

    state = {"n": 0}

    def on_notebook_start(notebook: Any = None, **_: Any) -> None:
        state["n"] = len(notebook.cells)
        print(_TAG, "start", state["n"], flush=True)

    def on_cell_start(cell: Any = None, cell_index: int = 0, **_: Any) -> None:
        print(_TAG, "cell", cell_index, state["n"], flush=True)

    status: dict[str, Any] = {"ok": False}
    try:
        pm.execute_notebook(
            spec["notebook"], spec["output"], parameters=spec["parameters"], cwd=spec["cwd"],
            kernel_name="python3", progress_bar=False, log_output=False,
            on_notebook_start=on_notebook_start, on_cell_start=on_cell_start,
        )
        status["ok"] = True
    except PapermillExecutionError as exc:
        status.update(error_type=exc.ename, error=str(exc.evalue), cell_index=exc.cell_index,
                      first_line=_first_line(exc.source or ""))
    except Exception as exc:  # noqa: BLE001 - reported to the parent, which decides
        status.update(error_type=type(exc).__name__, error=str(exc), traceback=traceback.format_exc())
    return status


def _cpu_seconds() -> float:
    """User + system CPU time of this process and of its finished children (the kernel)."""
    import resource

    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def worker_main(argv: Sequence[str] | None = None) -> int:
    """Worker entry: ``python -m cfs_book.runner JOB_JSON STATUS_JSON``.

    Executes the notebook described in ``JOB_JSON`` (``notebook``, ``output``,
    ``parameters``, ``cwd``) with papermill, printing ``@@cfs start <n>`` and
    ``@@cfs cell <i> <n>`` progress lines, and writes ``STATUS_JSON``
    (``ok``, or the error with the failing cell; ``cpu_seconds``, the CPU
    time of the worker and its kernel).

    Parameters
    ----------
    argv : sequence of str, optional
        The two paths; default ``sys.argv[1:]``.

    Returns
    -------
    int
        0 if the notebook ran through, 1 otherwise.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if len(argv) != 2:
        print("usage: python -m cfs_book.runner JOB_JSON STATUS_JSON", file=sys.stderr)
        return 2
    spec = json.loads(Path(argv[0]).read_text())
    status = _execute(spec)
    status["cpu_seconds"] = round(_cpu_seconds(), 2)
    Path(argv[1]).write_text(json.dumps(status))
    return 0 if status["ok"] else 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(worker_main())
