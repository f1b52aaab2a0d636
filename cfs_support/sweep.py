"""One parallel map for studies that sweep many cases.

Noise-seed benchmarks (the Monte Carlo spreads of Sections 3.3 and 5.4),
sensitivity tables and parameter maps (the docking map of Chapter 7) evaluate
one function on many independent cases.  :func:`sweep` runs them on a
well-kept engine instead of a hand-written loop or scheduler:

* by default **joblib** on the local cores (``n_jobs``; the loky process
  backend, ``n_jobs=1`` runs in this process; the environment variable
  ``CFS_SWEEP_JOBS`` sets the default -- the book's runner sets it to 1 in
  every chapter's kernel, since the chapters already run one per core);
* with **joblib's Dask backend** on a ``dask.distributed`` cluster when a
  scheduler address is given (``scheduler=`` or the environment variable
  ``CFS_DASK_SCHEDULER``, e.g. ``tcp://10.0.0.5:8786``), so a user with a
  cluster runs the same sweep there unchanged.

Whatever the engine, the results are the same list, in the order of the
cases:

* **seeded** -- with ``seed=`` each case gets its own generator
  ``numpy.random.default_rng(SeedSequence(seed).spawn(n)[i])``, passed as the
  second argument, so the draws of a case depend on the seed and the case's
  position only, never on the number of workers or the order they finish in;
* **progress** -- a tqdm bar over the cases;
* **interruptible** -- Ctrl-C stops the workers and raises
  ``KeyboardInterrupt``;
* **failures named** -- an exception in a case raises :class:`SweepError`
  naming the case (its position and label) with the worker's traceback.
"""
from __future__ import annotations

import os
import traceback
import warnings
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import joblib
import numpy as np
from tqdm.auto import tqdm

__all__ = ["SCHEDULER_ENV", "JOBS_ENV", "SweepError", "case_generators", "sweep"]

#: Environment variable holding a dask.distributed scheduler address for :func:`sweep`.
SCHEDULER_ENV = "CFS_DASK_SCHEDULER"
#: Environment variable with the default number of local workers of :func:`sweep`.
JOBS_ENV = "CFS_SWEEP_JOBS"


class SweepError(RuntimeError):
    """A case of a :func:`sweep` raised.

    Parameters
    ----------
    index : int
        Position of the failing case.
    name : str
        Its label.
    error_type : str
        The exception's class name.
    message : str
        The exception's message.
    worker_traceback : str
        The traceback in the worker.

    Attributes
    ----------
    index, name, error_type, message, worker_traceback
        As given.
    """

    def __init__(self, index: int, name: str, error_type: str, message: str, worker_traceback: str = "") -> None:
        self.index, self.name = index, name
        self.error_type, self.message, self.worker_traceback = error_type, message, worker_traceback
        super().__init__(index, name, error_type, message, worker_traceback)

    def __str__(self) -> str:
        text = f"case {self.name} (#{self.index}) failed: {self.error_type}: {self.message}"
        return text + (f"\n--- worker traceback ---\n{self.worker_traceback}" if self.worker_traceback else "")


def case_generators(seed: int | np.random.SeedSequence, n: int) -> list[np.random.SeedSequence]:
    """The independent seed sequences of ``n`` cases (what :func:`sweep` hands each case).

    Parameters
    ----------
    seed : int or numpy.random.SeedSequence
        The study's seed.
    n : int
        Number of cases.

    Returns
    -------
    list of numpy.random.SeedSequence
        ``SeedSequence(seed).spawn(n)``; ``numpy.random.default_rng(s)`` of
        the ``i``-th is case ``i``'s generator.
    """
    root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return root.spawn(n)


def _label(case: Any, width: int = 60) -> str:
    text = repr(case)
    return text if len(text) <= width else text[: width - 3] + "..."


def _run_case(func: Callable[..., Any], case: Any, seq: np.random.SeedSequence | None) -> tuple:
    """Evaluate one case in a worker; an exception comes back as data, to be named by the caller."""
    try:
        value = func(case) if seq is None else func(case, np.random.default_rng(seq))
    except Exception as exc:  # noqa: BLE001 - re-raised in the caller as SweepError naming the case
        return False, type(exc).__name__, str(exc), traceback.format_exc()
    return True, value


def _resolve_scheduler(scheduler: Any) -> Any:
    if scheduler is None:
        scheduler = os.environ.get(SCHEDULER_ENV) or None
    if scheduler is not None and not (isinstance(scheduler, str) or hasattr(scheduler, "scheduler_info")):
        raise TypeError(f"scheduler must be an address string or a dask.distributed.Client, "
                        f"got {type(scheduler).__name__}")
    if isinstance(scheduler, str) and not scheduler.strip():
        raise ValueError("scheduler address is empty")
    return scheduler


def sweep(func: Callable[..., Any], cases: Iterable[Any], *, n_jobs: int | None = None,
          seed: int | np.random.SeedSequence | None = None, scheduler: Any = None,
          names: Sequence[str] | None = None, desc: str = "sweep", progress: bool = True) -> list[Any]:
    """Evaluate ``func`` on every case, in parallel, and return the results in case order.

    Parameters
    ----------
    func : callable
        ``func(case)``, or ``func(case, rng)`` when ``seed`` is given
        (``rng`` a ``numpy.random.Generator`` of its own per case).  Must be
        picklable (module-level functions, or anything cloudpickle handles).
    cases : iterable
        The cases (materialised as a list).
    n_jobs : int, optional
        Parallel workers; default ``$CFS_SWEEP_JOBS``, else all local cores
        (joblib's ``-1``) or, with a scheduler, all of the cluster's.  ``1``
        runs in this process.
    seed : int or numpy.random.SeedSequence, optional
        Seed of the study; see :func:`case_generators`.
    scheduler : str or dask.distributed.Client, optional
        A dask.distributed scheduler address (or client) to run on through
        joblib's Dask backend; default ``$CFS_DASK_SCHEDULER``, else local.
    names : sequence of str, optional
        Labels of the cases for progress and errors; default their ``repr``.
    desc : str
        Label of the progress bar.
    progress : bool
        Show a tqdm bar.

    Returns
    -------
    list
        ``[func(case_0, ...), func(case_1, ...), ...]``.

    Raises
    ------
    TypeError
        If ``func`` is not callable or ``scheduler`` is neither an address
        nor a client.
    ValueError
        For ``n_jobs`` not a positive integer, ``names`` of the wrong length
        or an empty scheduler address.
    SweepError
        If a case raises: names the case, with the worker's traceback (the
        remaining cases are cancelled).
    KeyboardInterrupt
        On Ctrl-C, after stopping the workers.
    """
    if not callable(func):
        raise TypeError(f"func must be callable, got {type(func).__name__}")
    cases = list(cases)
    scheduler = _resolve_scheduler(scheduler)
    if n_jobs is None and scheduler is None and os.environ.get(JOBS_ENV, "").strip():
        try:
            n_jobs = int(os.environ[JOBS_ENV])
        except ValueError:
            raise ValueError(f"{JOBS_ENV} must be a positive integer, got {os.environ[JOBS_ENV]!r}") from None
    if n_jobs is not None and (isinstance(n_jobs, bool) or not isinstance(n_jobs, (int, np.integer))
                               or n_jobs < 1):
        raise ValueError(f"n_jobs must be a positive integer or None, got {n_jobs!r}")
    if names is not None:
        names = [str(s) for s in names]
        if len(names) != len(cases):
            raise ValueError(f"names has {len(names)} labels for {len(cases)} cases")
    else:
        names = [_label(c) for c in cases]
    seqs: list[np.random.SeedSequence | None] = (case_generators(seed, len(cases)) if seed is not None
                                                 else [None] * len(cases))
    if not cases:
        return []
    workers = -1 if n_jobs is None else int(n_jobs)
    tasks = (joblib.delayed(_run_case)(func, c, s) for c, s in zip(cases, seqs))

    def collect() -> list[Any]:
        out = []
        stream = joblib.Parallel(n_jobs=workers, return_as="generator")(tasks)
        bar = tqdm(total=len(cases), desc=desc, unit="case", disable=not progress)
        try:
            for i, res in enumerate(stream):
                if not res[0]:
                    raise SweepError(i, names[i], res[1], res[2], res[3])
                out.append(res[1])
                bar.update(1)
        finally:
            bar.close()
            close = getattr(stream, "close", None)
            if close is not None:
                with warnings.catch_warnings():  # joblib notes the cancelled tasks: that is the point
                    warnings.filterwarnings("ignore", message=".*tasks .*(not used|cancelled)", category=UserWarning)
                    close()  # cancels what has not run yet (after an error or Ctrl-C)
        return out

    if scheduler is None:
        return collect()
    from dask.distributed import Client

    if isinstance(scheduler, str):
        with Client(scheduler, set_as_default=False) as client, joblib.parallel_config(backend="dask",
                                                                                      client=client):
            return collect()
    with joblib.parallel_config(backend="dask", client=scheduler):
        return collect()
