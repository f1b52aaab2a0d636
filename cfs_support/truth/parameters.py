"""Parameter files of the truth simulators (JSON I/O behind the hard wall).

Every number of a truth simulator (the CFS of thesis 3.4-3.5 in
:mod:`cfs_support.truth.cfs`, Str2 and its fixtures of 5.5-5.7 in
:mod:`cfs_support.truth.str2`) lives in a JSON parameter file under
``data/`` (``cfs_truth.json``, ``str2_truth.json``), each entry with a note.
This module reads, caches and writes those files; it is the only place that
knows their format (pretty, key-sorted JSON with a trailing newline, so that
``tools/make_data.py`` regenerates them byte for byte).
"""
from __future__ import annotations

import json
from collections.abc import Callable, Iterable, MutableMapping
from pathlib import Path
from typing import Any

__all__ = ["DATA_DIR", "load_parameter_file", "resolve_parameters", "save_parameter_file"]

#: The repository's ``data/`` directory, where the committed parameter files live.
DATA_DIR = Path(__file__).resolve().parents[2] / "data"


def load_parameter_file(path: str | Path, required: Iterable[str], what: str) -> dict[str, Any]:
    """Read a truth simulator's JSON parameter file and check its entries.

    Parameters
    ----------
    path : str or pathlib.Path
        The JSON file.
    required : iterable of str
        Top-level entries the file must hold.
    what : str
        Name of the simulator, used in the error messages (e.g. ``"truth"``,
        ``"Str2"``).

    Returns
    -------
    dict
        The parameters.

    Raises
    ------
    ValueError
        If the file does not exist or lacks a required entry.
    """
    path = Path(path)
    if not path.exists():
        raise ValueError(f"{what} parameter file {path} does not exist")
    with open(path) as fh:
        params = json.load(fh)
    for key in required:
        if key not in params:
            raise ValueError(f"{what} parameter file {path} lacks the '{key}' entry")
    return params


def resolve_parameters(params: dict[str, Any] | None, cache: MutableMapping[str, Any],
                       loader: Callable[[], dict[str, Any]], what: str) -> dict[str, Any]:
    """Return ``params`` if given, else the default parameters (loaded once).

    Parameters
    ----------
    params : dict or None
        Explicit parameters; returned as is (not copied).
    cache : mutable mapping
        Per-simulator cache; the default parameters are stored under
        ``"default"`` on the first call.
    loader : callable
        Returns the default parameters (called at most once per cache).
    what : str
        Name of the simulator, used in the error message.

    Returns
    -------
    dict

    Raises
    ------
    TypeError
        If ``params`` is neither None nor a dict.
    """
    if params is None:
        if "default" not in cache:
            cache["default"] = loader()
        return cache["default"]
    if not isinstance(params, dict):
        raise TypeError(f"params must be a {what} parameter dict, got {type(params).__name__}")
    return params


def save_parameter_file(params: dict[str, Any], path: str | Path) -> Path:
    """Write a truth simulator's parameters as pretty, key-sorted JSON.

    Parameters
    ----------
    params : dict
        JSON-serialisable parameters.
    path : str or pathlib.Path
        Target file; missing parent directories are created.

    Returns
    -------
    pathlib.Path
        The path written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as fh:
        json.dump(params, fh, indent=1, sort_keys=True)
        fh.write("\n")
    return path
