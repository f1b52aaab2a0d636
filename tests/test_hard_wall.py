"""The hard wall: no module of cfs_support outside cfs_support/truth/ imports the truth.

The truth simulators (``cfs_support/truth/``) are the only code that knows the
"real" hardware.  Every other module of the package -- found by globbing, so
a new estimation module is covered without editing this file -- must not
import ``cfs_support.truth`` or anything in it, whether absolutely
(``import cfs_support.truth.str2``), relatively (``from .truth import x``,
``from .. import truth``) or by name (``importlib.import_module("cfs_support.truth")``).
The converse is allowed: the truth uses the estimation side's experiment code.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PKG = ROOT / "cfs_support"
WALL = PKG / "truth"
TRUTH_PACKAGE = "cfs_support.truth"


def _module_name(path: Path, root: Path) -> str:
    """Dotted name of the module at ``path`` (a file under ``root``)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imported_modules(path: Path, root: Path = ROOT) -> set[str]:
    """Absolute dotted names of every module (and module.name) imported by ``path``.

    Relative imports are resolved against the module's own package, so
    ``from .truth import cfs_truth`` in ``cfs_support/x.py`` gives
    ``cfs_support.truth`` and ``cfs_support.truth.cfs_truth``.  String arguments
    of ``importlib.import_module`` / ``__import__`` calls are included.
    """
    tree = ast.parse(path.read_text())
    name = _module_name(path, root)
    is_pkg = path.name == "__init__.py"
    package = name.split(".") if is_pkg else name.split(".")[:-1]
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)] if node.level > 1 else package
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            names.add(mod)
            names.update(f"{mod}.{a.name}" if mod else a.name for a in node.names)
        elif isinstance(node, ast.Call):
            f = node.func
            fname = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            if fname in ("import_module", "__import__") and node.args and \
                    isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str):
                names.add(node.args[0].value)
    return names


def _truth_imports(path: Path, root: Path = ROOT) -> list[str]:
    return sorted(n for n in _imported_modules(path, root)
                  if n == TRUTH_PACKAGE or n.startswith(TRUTH_PACKAGE + "."))


OUTSIDE = sorted(p for p in PKG.rglob("*.py") if WALL not in p.parents)


def test_the_wall_is_a_folder():
    assert (WALL / "__init__.py").exists()
    for stem in ("cfs", "str2", "proofmass", "parameters"):
        assert (WALL / f"{stem}.py").exists(), f"cfs_support/truth/{stem}.py missing"
    for stem in ("truth", "str2", "proofmass"):
        assert not (PKG / f"{stem}.py").exists(), f"cfs_support/{stem}.py left outside the wall"
    # the glob finds the estimation side (a sample of modules that must be covered)
    found = {p.relative_to(PKG).as_posix() for p in OUTSIDE}
    assert "experiment.py" in found and "validation.py" in found and len(found) > 10


@pytest.mark.parametrize("path", OUTSIDE, ids=lambda p: p.relative_to(PKG).as_posix())
def test_module_outside_the_wall_does_not_import_truth(path):
    bad = _truth_imports(path)
    assert not bad, f"cfs_support/{path.relative_to(PKG).as_posix()} imports truth simulators: {bad}"


@pytest.mark.parametrize("source", [
    "from .truth import cfs_truth\n",
    "from . import truth\n",
    "from .truth.str2 import str2_mdk\n",
    "import cfs_support.truth.str2 as s\n",
    "from cfs_support import truth\n",
    "from cfs_support.truth import proofmass\n",
    "import importlib\nm = importlib.import_module('cfs_support.truth.cfs')\n",
])
def test_the_wall_check_sees_a_truth_import(tmp_path, source):
    pkg = tmp_path / "cfs_support"
    pkg.mkdir()
    p = pkg / "leaky.py"
    p.write_text(source)
    assert _truth_imports(p, tmp_path), f"missed a truth import in {source!r}"


def test_the_wall_check_resolves_relative_imports_in_subpackages(tmp_path):
    sub = tmp_path / "cfs_support" / "estimation"
    sub.mkdir(parents=True)
    leaky, clean = sub / "leaky.py", sub / "clean.py"
    leaky.write_text("from ..truth import cfs_truth\n")
    clean.write_text("from .truth import x\nfrom ..experiment import measure_frf\nimport truth\n")
    assert _truth_imports(leaky, tmp_path) == ["cfs_support.truth", "cfs_support.truth.cfs_truth"]
    # cfs_support.estimation.truth is not the wall; a top-level `truth` is not this package
    assert _truth_imports(clean, tmp_path) == []
