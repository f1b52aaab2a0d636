"""Tests of cfs_book.runner on two tiny notebooks: parallel, cached, failures reported (marked ``pipeline``).

Each execution starts a kernel (about two seconds), hence the marker.
"""
from __future__ import annotations

import io
import json

import nbformat
import pytest

from cfs_book.cache import NotebookCache, execution_key
from cfs_book import nofigures
from cfs_book.runner import (BLAS_THREAD_VARS, NO_FIGURES_BACKEND, ChapterFailures, Job, run_jobs,
                             worker_environment)

pytestmark = pytest.mark.pipeline


def _notebook(path, body):
    nb = nbformat.v4.new_notebook()
    params = nbformat.v4.new_code_cell('stem = "x"\nresults_dir = "."')
    params.metadata["tags"] = ["parameters"]
    nb.cells = [nbformat.v4.new_markdown_cell("# tiny"), params, nbformat.v4.new_code_cell(body)]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, path)
    return path


_WRITE = '''import json, os, pathlib
env = {k: os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_CORETYPE")}
pathlib.Path(results_dir, stem + ".json").write_text(json.dumps({"notebook": stem, "env": env}))'''


def _job(tmp_path, stem, body, coretype=None, figures=True):
    nb = _notebook(tmp_path / f"{stem}.ipynb", body)
    return Job(name=stem, stem=stem, notebook=nb,
               parameters={"stem": stem, "results_dir": str(tmp_path / "res")},
               output=tmp_path / "out" / f"{stem}.ipynb", results=tmp_path / "res" / f"{stem}.json",
               cwd=tmp_path, coretype=coretype, figures=figures)


def test_worker_environment_has_single_threaded_blas_and_the_kernel():
    env = worker_environment("Nehalem", base={"PATH": "/bin", "OPENBLAS_NUM_THREADS": "8"})
    assert all(env[v] == "1" for v in BLAS_THREAD_VARS)
    assert env["OPENBLAS_CORETYPE"] == "Nehalem" and env["PATH"] == "/bin" and env["CFS_SWEEP_JOBS"] == "1"
    assert "OPENBLAS_CORETYPE" not in worker_environment(None, base={})
    # figures: the book's kernels render inline whatever the caller's MPLBACKEND; figures=False selects
    # the backend that renders nothing
    assert "MPLBACKEND" not in worker_environment(None, base={"MPLBACKEND": "Agg"})
    assert worker_environment(None, base={}, figures=False)["MPLBACKEND"] == nofigures.BACKEND == NO_FIGURES_BACKEND


def test_parallel_run_caches_successes_and_reports_failures(tmp_path):
    cache = NotebookCache(tmp_path / "cache")
    ok = _job(tmp_path, "ok", _WRITE, coretype="Sandybridge")
    bad = _job(tmp_path, "bad", "value = 1\nraise ValueError('singular pencil')")
    bad.results.parent.mkdir(parents=True, exist_ok=True)
    bad.results.write_text("{}")  # a stale results file of an earlier run
    log = io.StringIO()
    report = run_jobs([ok, bad], n_jobs=2, cache=cache, stream=log, inputs="x")
    assert [o.status for o in report.outcomes] == ["executed", "failed"]
    data = json.loads(ok.results.read_text())
    assert data["env"] == {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_CORETYPE": "Sandybridge"}
    err = report.outcomes[1].error
    assert err.error_type == "ValueError" and "singular pencil" in err.message
    assert err.first_line == "value = 1"
    assert not bad.results.exists(), "a failed run must not leave a results file"
    assert bad.output.exists(), "the failed executed copy is kept for inspection"
    text = log.getvalue()
    assert "[ok ] executed in" in text and "[bad] FAILED" in text and "value = 1" in text
    with pytest.raises(ChapterFailures, match=r"bad .*\n.*cell 3: value = 1\n.*ValueError: singular pencil"):
        report.raise_for_failures()

    # a second run: the success comes from the cache, the failure runs again (never cached)
    ok.results.unlink()
    again = run_jobs([ok, bad], n_jobs=2, cache=cache, progress=False, inputs="x")
    assert [o.status for o in again.outcomes] == ["cached", "failed"]
    assert json.loads(ok.results.read_text()) == data
    # fresh: executed again, whatever the cache holds; another input digest is another key
    assert run_jobs([ok], cache=cache, fresh=True, progress=False, inputs="x").outcomes[0].status == "executed"
    assert run_jobs([ok], cache=cache, progress=False, inputs="y").outcomes[0].status == "executed"


def test_jobs_must_not_share_files_and_n_jobs_is_checked(tmp_path):
    a = _job(tmp_path, "a", _WRITE)
    with pytest.raises(ValueError, match="same output file"):
        run_jobs([a, a], progress=False, inputs="x")
    with pytest.raises(ValueError, match="n_jobs must be at least 1"):
        run_jobs([a], n_jobs=0, progress=False, inputs="x")


_FIGURE = _WRITE + '''
import matplotlib.pyplot as plt
fig, ax = plt.subplots()
ax.plot([0, 1], [1, 0])
fig.tight_layout()
plt.show()
print("open figures", len(plt.get_fignums()))'''


def _images(path):
    nb = nbformat.read(path, as_version=4)
    return [m for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
            for m in o.get("data", {}) if m.startswith("image/")]


def test_an_execution_without_figures_builds_them_renders_none_and_is_cached_apart(tmp_path):
    cache = NotebookCache(tmp_path / "cache")
    shown = _job(tmp_path, "shown", _FIGURE)
    built = _job(tmp_path, "built", _FIGURE, figures=False)
    report = run_jobs([shown, built], n_jobs=2, cache=cache, progress=False, inputs="x")
    assert [o.status for o in report.outcomes] == ["executed", "executed"]
    assert _images(shown.output) == ["image/svg+xml"]          # the book's kernel profile: SVG inline
    assert _images(built.output) == []
    assert "open figures 0" in built.output.read_text()         # plt.show() closed the figure unrendered
    assert all(o.cpu_seconds > 0 for o in report.outcomes)
    # the same notebook rendering its figures is another cache entry than the one without
    assert report.outcomes[1].key == execution_key(built.notebook, built.parameters, "x", None, figures=False)
    assert report.outcomes[1].key != execution_key(built.notebook, built.parameters, "x", None)
    assert cache.lookup(execution_key(built.notebook, built.parameters, "x", None)) is None
