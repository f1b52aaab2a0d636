"""The package's layout rules (issue 10), checked on the source tree.

* No module of ``cfs_support`` imports another module's private (underscore)
  name: a helper two modules need is public where its idea lives.
* Every ``cfs_support`` module declares an ``__all__`` whose names exist, and
  every name a notebook, a benchmark or a tool imports from ``cfs_support`` is
  in its module's ``__all__`` (public).
* Every public function of a module listed in its ``__all__`` carries type
  hints on its parameters and its return value.
* The package map in ``cfs_support/__init__.py`` names every module.

The checks read the source with :mod:`ast`, so they see the code as written
and each failure names the file, the line and the name.
"""
from __future__ import annotations

import ast
import functools
import importlib
import inspect
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PKG = ROOT / "cfs_support"
MODULE_FILES = sorted(p for p in PKG.rglob("*.py") if "__pycache__" not in p.parts)


@functools.cache
def _tree(source: str) -> ast.Module:
    """The AST of a source text, parsed once per text (each file is read by two checks; the trees are only
    walked, never changed)."""
    return ast.parse(source)


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _resolve(node: ast.ImportFrom, importer: str, is_package: bool) -> str:
    """Absolute module name of a ``from X import ...`` statement."""
    if not node.level:
        return node.module or ""
    base = importer.split(".")
    # a package's own __init__ counts as level 1 = the package itself
    drop = node.level - 1 if is_package else node.level
    base = base[: len(base) - drop] if drop else base
    return ".".join(base + ([node.module] if node.module else []))


def _private_imports(path: Path) -> list[str]:
    importer = _module_name(path)
    tree = _tree(path.read_text())
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            mod = _resolve(node, importer, path.name == "__init__.py")
            if not mod.startswith("cfs_support"):
                continue
            for a in node.names:
                if a.name.startswith("_") and not a.name.startswith("__"):
                    bad.append(f"{path.relative_to(ROOT)}:{node.lineno} imports {mod}.{a.name}")
    return bad


def _attribute_privates(path: Path) -> list[str]:
    """``import cfs_support.x as m`` / ``from . import x`` then ``m._name``."""
    importer = _module_name(path)
    tree = _tree(path.read_text())
    aliases = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            mod = _resolve(node, importer, path.name == "__init__.py")
            if mod.startswith("cfs_support"):
                for a in node.names:
                    full = f"{mod}.{a.name}"
                    if (ROOT / Path(*full.split("."))).with_suffix(".py").exists() or (
                        ROOT / Path(*full.split(".")) / "__init__.py"
                    ).exists():
                        aliases[a.asname or a.name] = full
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("cfs_support"):
                    aliases[a.asname or a.name.split(".")[0]] = a.name if a.asname else a.name.split(".")[0]
    bad = []
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases
                and node.attr.startswith("_") and not node.attr.startswith("__")
                and aliases[node.value.id] != importer):
            bad.append(f"{path.relative_to(ROOT)}:{node.lineno} uses {aliases[node.value.id]}.{node.attr}")
    return bad


def test_layout_checker_sees_a_private_import(tmp_path):
    """The checker itself: a private import and a private attribute are both caught."""
    pkg = tmp_path / "cfs_support"
    pkg.mkdir()
    p = pkg / "leaky.py"
    (pkg / "mu.py").write_text("_hidden = 1\n")
    p.write_text("from .lft import _make_ss\nfrom . import mu as m\nx = m._hidden\n")
    global ROOT
    old = ROOT
    ROOT = tmp_path
    try:
        assert _private_imports(p) and _attribute_privates(p)
    finally:
        ROOT = old


@pytest.mark.parametrize("path", MODULE_FILES, ids=lambda p: str(p.relative_to(PKG)))
def test_no_module_imports_another_modules_private_name(path):
    bad = _private_imports(path) + _attribute_privates(path)
    assert not bad, "private names imported across modules:\n" + "\n".join(bad)


def _public_modules() -> list[str]:
    return [_module_name(p) for p in MODULE_FILES if not p.name.startswith("_") or p.name == "__init__.py"]


@pytest.mark.parametrize("name", [m for m in _public_modules() if m != "cfs_support"])
def test_every_module_declares_an_accurate_all(name):
    mod = importlib.import_module(name)
    assert hasattr(mod, "__all__"), f"{name} has no __all__"
    missing = [n for n in mod.__all__ if not hasattr(mod, n)]
    assert not missing, f"{name}.__all__ names that do not exist: {missing}"
    assert len(set(mod.__all__)) == len(mod.__all__), f"{name}.__all__ repeats names"
    # every public function or class defined in the module is exported
    defined = [n for n, obj in vars(mod).items()
               if not n.startswith("_") and (inspect.isfunction(obj) or inspect.isclass(obj))
               and getattr(obj, "__module__", None) == name]
    unexported = sorted(set(defined) - set(mod.__all__))
    assert not unexported, f"{name} defines public names missing from __all__: {unexported}"


def _annotated(fn) -> list[str]:
    sig = inspect.signature(fn)
    # *args/**kwargs that are forwarded to another public function are exempt
    missing = [p for p, par in sig.parameters.items()
               if par.annotation is inspect.Parameter.empty and p not in ("self", "cls")
               and par.kind not in (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)]
    if sig.return_annotation is inspect.Signature.empty and fn.__name__ != "__init__":
        missing.append("return")
    return missing


@pytest.mark.parametrize("name", [m for m in _public_modules() if m != "cfs_support"])
def test_public_signatures_carry_type_hints(name):
    mod = importlib.import_module(name)
    bad = []
    for n in getattr(mod, "__all__", []):
        obj = getattr(mod, n, None)
        if inspect.isfunction(obj) and obj.__module__ == name:
            miss = _annotated(obj)
            if miss:
                bad.append(f"{n}: {miss}")
        elif inspect.isclass(obj) and obj.__module__ == name:
            for m, meth in vars(obj).items():
                if inspect.isfunction(meth) and not m.startswith("_"):
                    miss = _annotated(meth)
                    if miss:
                        bad.append(f"{n}.{m}: {miss}")
    assert not bad, f"{name}: public signatures without type hints:\n" + "\n".join(bad)


def _imports_from_cfs_support(path: Path) -> list[tuple[str, str, int]]:
    tree = _tree(path.read_text())
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("cfs_support"):
            for a in node.names:
                out.append((node.module, a.name, node.lineno))
    return out


CONSUMERS = sorted(
    list((ROOT / "notebooks" / "src").glob("*.py")) + list((ROOT / "benchmarks").glob("*.py"))
    + list((ROOT / "tools").glob("*.py"))
)


@pytest.mark.parametrize("path", CONSUMERS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_name_a_notebook_imports_is_public(path):
    bad = []
    for module, name, line in _imports_from_cfs_support(path):
        mod = importlib.import_module(module)
        sub = f"{module}.{name}"
        if (ROOT / Path(*sub.split("."))).with_suffix(".py").exists() or (
                ROOT / Path(*sub.split(".")) / "__init__.py").exists():
            if name.startswith("_"):
                bad.append(f"line {line}: private module {sub}")
            continue  # importing a public module
        if name not in getattr(mod, "__all__", ()):
            bad.append(f"line {line}: {module}.{name} is not in {module}.__all__")
    # module aliases: ``from cfs_support import identification as idf`` then ``idf.fit_modal``
    tree = _tree(path.read_text())
    aliases = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("cfs_support"):
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                if (ROOT / Path(*sub.split("."))).with_suffix(".py").exists() or (
                        ROOT / Path(*sub.split(".")) / "__init__.py").exists():
                    aliases[a.asname or a.name] = sub
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases:
            module = aliases[node.value.id]
            sub = f"{module}.{node.attr}"
            if (ROOT / Path(*sub.split("."))).with_suffix(".py").exists():
                continue
            if node.attr not in getattr(importlib.import_module(module), "__all__", ()):
                bad.append(f"line {node.lineno}: {module}.{node.attr} is not in {module}.__all__")
    assert not bad, f"{path.relative_to(ROOT)} imports non-public names:\n" + "\n".join(bad)


def test_package_map_names_every_module():
    doc = importlib.import_module("cfs_support").__doc__ or ""
    missing = [m for m in _public_modules() if m != "cfs_support" and f":mod:`{m}`" not in doc]
    assert not missing, f"cfs_support/__init__.py's map does not name: {missing}"
