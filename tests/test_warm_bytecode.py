"""tools/warm_bytecode.py: the set-up's bytecode warm-up imports every project module and refuses a no-op run."""
from __future__ import annotations

import importlib.util
import pkgutil

import cfs_book
import cfs_support
from cfs_book import pipeline

_spec = importlib.util.spec_from_file_location("warm_bytecode", pipeline.ROOT / "tools" / "warm_bytecode.py")
warm_bytecode = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(warm_bytecode)


def test_every_project_module_is_warmed_and_no_entry_point_runs():
    names = set(warm_bytecode.project_modules())
    for pkg in (cfs_support, cfs_book):
        expected = {m.name for m in pkgutil.walk_packages(pkg.__path__, prefix=pkg.__name__ + ".")}
        assert expected - {pkg.__name__ + ".__main__"} <= names
    assert {"cfs_support", "cfs_book", "cfs_support.truth.cfs"} <= names
    assert not any(n.endswith("__main__") for n in names)


def test_refuses_to_run_when_bytecode_writing_is_off(monkeypatch, capsys):
    monkeypatch.setenv("PYTHONDONTWRITEBYTECODE", "1")
    assert warm_bytecode.main() == 2
    assert "PYTHONDONTWRITEBYTECODE" in capsys.readouterr().err


def test_third_party_modules_are_installed():
    missing = [name for name in warm_bytecode.THIRD_PARTY if importlib.util.find_spec(name.split(".")[0]) is None]
    assert not missing, f"not installed: {missing}"
