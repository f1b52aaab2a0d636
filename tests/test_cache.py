"""Tests of cfs_book.cache: what the key covers, and that only complete runs are served."""
from __future__ import annotations

import json
import os

import pytest

from cfs_book.cache import NotebookCache, copy_if_changed, execution_key, input_files, inputs_digest


def _repo(tmp_path):
    """A miniature repository with the files the key must cover."""
    root = tmp_path / "repo"
    (root / "cfs_support" / "truth").mkdir(parents=True)
    (root / "cfs_support" / "__init__.py").write_text("")
    (root / "cfs_support" / "truth" / "cfs.py").write_text("K = 1.0\n")
    (root / "data").mkdir()
    (root / "data" / "cfs_truth.json").write_text('{"k": 1}')
    (root / "benchmarks").mkdir()
    (root / "benchmarks" / "results_identification.json").write_text("{}")
    (root / "benchmarks" / "results_book.json").write_text("{}")
    (root / "benchmarks" / "results_ci.json").write_text("{}")
    (root / "requirements.txt").write_text("numpy==2.4.6\n")
    (root / "README.md").write_text("docs\n")
    nb = root / "nb.ipynb"
    nb.write_text('{"cells": []}')
    return root, nb


def test_input_files_cover_package_data_benchmarks_and_requirements(tmp_path):
    root, _ = _repo(tmp_path)
    rel = [p.relative_to(root).as_posix() for p in input_files(root)]
    assert rel == ["benchmarks/results_identification.json", "cfs_support/__init__.py", "cfs_support/truth/cfs.py",
                   "data/cfs_truth.json", "requirements.txt"]


@pytest.mark.parametrize("change", ["package", "data", "requirements", "benchmark"])
def test_key_changes_with_every_input(tmp_path, change):
    root, nb = _repo(tmp_path)
    params = {"profile": "quick", "results_dir": "../results"}
    before = execution_key(nb, params, inputs_digest(root), None)
    target = {"package": "cfs_support/truth/cfs.py", "data": "data/cfs_truth.json",
              "requirements": "requirements.txt", "benchmark": "benchmarks/results_identification.json"}[change]
    with open(root / target, "a") as fh:
        fh.write(" ")
    assert execution_key(nb, params, inputs_digest(root), None) != before


def test_key_ignores_what_does_not_feed_a_chapter(tmp_path):
    root, nb = _repo(tmp_path)
    digest = inputs_digest(root)
    (root / "README.md").write_text("other docs\n")
    (root / "benchmarks" / "results_book.json").write_text('{"cold": 1}')
    os.makedirs(root / "cfs_support" / "__pycache__")
    (root / "cfs_support" / "__pycache__" / "x.py").write_text("")
    assert inputs_digest(root) == digest


def test_key_covers_notebook_parameters_and_kernel(tmp_path):
    root, nb = _repo(tmp_path)
    d = inputs_digest(root)
    p = {"profile": "quick", "results_dir": "../results", "n_freq": 300}
    k = execution_key(nb, p, d, None)
    assert execution_key(nb, dict(reversed(list(p.items()))), d, None) == k  # order does not matter
    assert execution_key(nb, {**p, "n_freq": 301}, d, None) != k
    assert execution_key(nb, {**p, "profile": "full"}, d, None) != k
    assert execution_key(nb, p, d, "Sandybridge") != k
    assert execution_key(nb, p, d, "default") == k
    # an execution that renders no figures is another key; one that renders them keeps the key it always had
    assert execution_key(nb, p, d, None, figures=False) != k
    assert execution_key(nb, p, d, None, figures=True) == k
    nb.write_text('{"cells": [1]}')
    assert execution_key(nb, p, d, None) != k


def test_store_lookup_and_incomplete_entries(tmp_path):
    cache = NotebookCache(tmp_path / "cache")
    key = "ab" * 32
    assert cache.lookup(key) is None
    nb, res = tmp_path / "04.ipynb", tmp_path / "04.json"
    nb.write_text("executed")
    with pytest.raises(ValueError, match="results JSON .* does not exist"):
        cache.store(key, "04", nb, res, 1.0)
    assert cache.lookup(key) is None
    res.write_text(json.dumps({"claims": []}))
    entry = cache.store(key, "04", nb, res, 9.26, "Nehalem")
    assert entry.notebook.read_text() == "executed" and entry.meta["seconds"] == 9.26
    assert entry.meta["coretype"] == "Nehalem"
    again = cache.lookup(key)
    assert again is not None and again.results.read_text() == res.read_text()
    (entry.path / "meta.json").unlink()  # an entry without its meta is incomplete: never served
    assert cache.lookup(key) is None
    cache.store(key, "04", nb, res, 1.0)
    cache.discard(key)
    assert cache.lookup(key) is None
    with pytest.raises(ValueError, match="hex digest"):
        cache.lookup("../../etc")


def test_durations_are_merged(tmp_path):
    cache = NotebookCache(tmp_path / "cache")
    assert cache.durations() == {}
    cache.record_durations({"a|quick|default": 3.0})
    cache.record_durations({"b|quick|default": 5.0})
    assert cache.durations() == {"a|quick|default": 3.0, "b|quick|default": 5.0}


def test_copy_if_changed_keeps_the_time_of_an_unchanged_file(tmp_path):
    src, dst = tmp_path / "a.txt", tmp_path / "out" / "a.txt"
    src.write_text("one")
    assert copy_if_changed(src, dst) is True
    os.utime(dst, (1_000_000, 1_000_000))
    assert copy_if_changed(src, dst) is False
    assert dst.stat().st_mtime == 1_000_000
    src.write_text("two")
    assert copy_if_changed(src, dst) is True
    assert dst.read_text() == "two" and dst.stat().st_mtime > 1_000_000


_STYLE_FILES = ["notebooks/matplotlibrc", "notebooks/ipython/profile_default/ipython_kernel_config.py"]


@pytest.mark.parametrize("target", _STYLE_FILES)
def test_key_changes_with_the_figure_house_style(tmp_path, target):
    """The executed figures depend on the matplotlibrc and the kernel profile: they are inputs."""
    root, nb = _repo(tmp_path)
    for t in _STYLE_FILES:
        (root / t).parent.mkdir(parents=True, exist_ok=True)
        (root / t).write_text("# style\n")
    params = {"profile": "quick", "results_dir": "../results"}
    before = execution_key(nb, params, inputs_digest(root), None)
    with open(root / target, "a") as fh:
        fh.write("lines.linewidth: 2\n")
    assert execution_key(nb, params, inputs_digest(root), None) != before


def test_key_ignores_the_data_of_the_generated_pages(tmp_path):
    """Errata and conclusions are read when the book's pages are written, never by a chapter."""
    from cfs_book.cache import BOOK_PAGE_DATA

    root, _ = _repo(tmp_path)
    digest = inputs_digest(root)
    for name in BOOK_PAGE_DATA:
        (root / "data" / name).write_text("version: 1\n")
    assert inputs_digest(root) == digest
