"""The hard wall: estimation, modification and control code never imports the truth simulators."""
import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parent.parent / "cfs_support"
TRUTH = {"truth", "str2", "proofmass"}
ESTIMATION = ["identification", "modal", "connection", "assembly", "lft", "synthesis", "dk", "mu",
              "implementation", "docking", "control_design", "experiment", "uff", "fullinfo", "plotting",
              "results"]


def _imported_modules(path):
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            names.add(mod)
            names.update(f"{mod}.{a.name}" if mod else a.name for a in node.names)
    return names


@pytest.mark.parametrize("module", ESTIMATION)
def test_estimation_module_does_not_import_truth(module):
    path = PKG / f"{module}.py"
    assert path.exists(), f"cfs_support/{module}.py missing"
    bad = [n for n in _imported_modules(path) if set(n.replace("cfs_support.", "").split(".")) & TRUTH]
    assert not bad, f"cfs_support/{module}.py imports truth simulators: {bad}"


def test_the_wall_check_sees_a_truth_import(tmp_path):
    p = tmp_path / "leaky.py"
    p.write_text("from .truth import cfs_truth\nimport cfs_support.str2 as s\n")
    names = _imported_modules(p)
    assert any("truth" in n for n in names) and any("str2" in n for n in names)
