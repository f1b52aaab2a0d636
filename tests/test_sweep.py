"""Tests of cfs_support.sweep: the parallel map equals the serial one on every engine."""
from __future__ import annotations

import numpy as np
import pytest

from cfs_support.sweep import JOBS_ENV, SCHEDULER_ENV, SweepError, case_generators, sweep


def _square_plus(case):
    """A deterministic case function with some float work."""
    x = np.linspace(0.0, 1.0, 50) * case
    return float(np.sum(x**2)) + case


def _noisy_mean(case, rng):
    """A seeded case: its value depends on the case's own generator."""
    return float(case + rng.standard_normal(200).mean())


def _fails_on_three(case):
    if case == 3:
        raise ValueError("singular pencil at this case")
    return case * 2


CASES = list(range(12))


def test_local_parallel_equals_serial_map():
    serial = [_square_plus(c) for c in CASES]
    assert sweep(_square_plus, CASES, n_jobs=2, progress=False) == serial
    assert sweep(_square_plus, CASES, n_jobs=1, progress=False) == serial
    assert sweep(_square_plus, [], progress=False) == []


def test_seeded_cases_do_not_depend_on_workers():
    expected = [_noisy_mean(c, np.random.default_rng(s)) for c, s in zip(CASES, case_generators(7, len(CASES)))]
    assert sweep(_noisy_mean, CASES, seed=7, n_jobs=1, progress=False) == expected
    assert sweep(_noisy_mean, CASES, seed=7, n_jobs=2, progress=False) == expected
    other = sweep(_noisy_mean, CASES, seed=8, n_jobs=1, progress=False)
    assert other != expected
    # every case has its own stream: no two cases draw the same numbers
    draws = [np.random.default_rng(s).standard_normal(3).tolist() for s in case_generators(7, 4)]
    assert len({tuple(d) for d in draws}) == 4


def test_worker_exception_names_the_case():
    with pytest.raises(SweepError, match=r"case 3 \(#3\) failed: ValueError: singular pencil") as info:
        sweep(_fails_on_three, range(6), n_jobs=2, progress=False)
    assert info.value.index == 3 and info.value.error_type == "ValueError"
    assert "_fails_on_three" in info.value.worker_traceback
    with pytest.raises(SweepError, match="case gamma"):
        sweep(_fails_on_three, [1, 2, 3], names=["alpha", "beta", "gamma"], n_jobs=1, progress=False)


def test_default_workers_from_the_environment(monkeypatch):
    serial = [_square_plus(c) for c in CASES]
    monkeypatch.setenv(JOBS_ENV, "1")
    assert sweep(_square_plus, CASES, progress=False) == serial
    monkeypatch.setenv(JOBS_ENV, "many")
    with pytest.raises(ValueError, match="CFS_SWEEP_JOBS must be a positive integer"):
        sweep(_square_plus, CASES, progress=False)
    monkeypatch.setenv(JOBS_ENV, "0")
    with pytest.raises(ValueError, match="n_jobs must be a positive integer"):
        sweep(_square_plus, CASES, progress=False)


def test_bad_arguments_are_named():
    with pytest.raises(TypeError, match="func must be callable"):
        sweep(3, CASES)
    with pytest.raises(ValueError, match="n_jobs must be a positive integer"):
        sweep(_square_plus, CASES, n_jobs=0)
    with pytest.raises(ValueError, match="names has 2 labels for 12 cases"):
        sweep(_square_plus, CASES, names=["a", "b"])
    with pytest.raises(TypeError, match="scheduler must be an address"):
        sweep(_square_plus, CASES, scheduler=8786)


@pytest.fixture(scope="module")
def local_cluster():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp://",
                                       host="127.0.0.1", dashboard_address=None)
    yield cluster
    cluster.close()


def test_dask_backend_gives_the_same_results(local_cluster, monkeypatch):
    serial = [_square_plus(c) for c in CASES]
    addr = local_cluster.scheduler_address
    assert sweep(_square_plus, CASES, scheduler=addr, progress=False) == serial
    seeded = sweep(_noisy_mean, CASES, seed=7, n_jobs=1, progress=False)
    monkeypatch.setenv(SCHEDULER_ENV, addr)
    assert sweep(_noisy_mean, CASES, seed=7, progress=False) == seeded
    with pytest.raises(SweepError, match=r"case 3 \(#3\) failed: ValueError"):
        sweep(_fails_on_three, range(6), progress=False)
