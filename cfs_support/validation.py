"""Input validation shared by every ``cfs_support`` module.

Every public function of the package validates its inputs here, so that bad
input raises a :class:`ValueError` (or :class:`TypeError`) whose message names
the problem -- a shape, a NaN, an unsorted frequency grid -- instead of a
traceback from deep inside numpy.

Conventions used throughout the package
---------------------------------------
* Frequencies are in rad/s, as a 1-D, finite, strictly increasing array.
* Frequency-response data ("FRD") are complex arrays of shape ``(nf, ny, nu)``:
  one ``ny x nu`` matrix per frequency.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["as_frequency_grid", "as_frd_array", "frd_layout", "FRD_LAYOUT", "as_finite_matrix", "as_rng"]


def as_frequency_grid(omega: ArrayLike, name: str = "omega") -> np.ndarray:
    """Return ``omega`` as a 1-D float array, checking it is a valid grid.

    Parameters
    ----------
    omega : array_like
        Frequencies in rad/s.
    name : str
        Name used in error messages.

    Raises
    ------
    ValueError
        If the grid is not 1-D, is empty, holds NaN/inf, or is not strictly
        increasing.
    """
    w = np.asarray(omega)
    if np.iscomplexobj(w):
        raise ValueError(f"{name} must be real frequencies in rad/s, got complex values")
    try:
        w = w.astype(float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric frequencies in rad/s") from exc
    if w.ndim != 1:
        raise ValueError(f"{name} must be a 1-D frequency grid, got shape {w.shape}")
    if w.size == 0:
        raise ValueError(f"{name} is empty: at least one frequency is needed")
    if not np.all(np.isfinite(w)):
        raise ValueError(f"{name} contains NaN or inf")
    if w.size > 1 and np.any(np.diff(w) <= 0):
        k = int(np.argmax(np.diff(w) <= 0))
        raise ValueError(
            f"{name} must be strictly increasing; {name}[{k + 1}]={w[k + 1]!r} "
            f"does not exceed {name}[{k}]={w[k]!r}"
        )
    return w


FRD_LAYOUT = ("nf", "ny", "nu")
_AXIS_ALIASES = {"nf": "nf", "n_freq": "nf", "freq": "nf", "frequency": "nf", "frequencies": "nf",
                 "ny": "ny", "n_out": "ny", "out": "ny", "output": "ny", "outputs": "ny",
                 "nu": "nu", "n_in": "nu", "in": "nu", "input": "nu", "inputs": "nu"}


def frd_layout(layout: str | tuple | list | None) -> tuple[str, str, str]:
    """The axis order of an FRF array as a tuple of ``'nf'``, ``'ny'``, ``'nu'``.

    ``layout`` names the three axes in storage order, e.g. ``"nf,ny,nu"``
    (the package's convention, also ``None``), ``"(n_out, n_freq, n_in)"``
    or ``("ny", "nf", "nu")``; ``n_freq``/``n_out``/``n_in`` are aliases.

    Raises
    ------
    ValueError
        If ``layout`` is not a permutation of the three axes.
    """
    if layout is None:
        return FRD_LAYOUT
    if isinstance(layout, str):
        parts = [p for p in layout.replace("(", " ").replace(")", " ").replace(",", " ").split() if p]
    else:
        parts = [str(p) for p in layout]
    axes = tuple(_AXIS_ALIASES.get(p.strip().lower(), p) for p in parts)
    if sorted(axes) != sorted(FRD_LAYOUT):
        raise ValueError(
            f"layout must name the axes nf (frequencies), ny (outputs), nu (inputs) in storage order, "
            f"e.g. 'nf,ny,nu' (default) or 'ny,nf,nu' (= (n_out, n_freq, n_in)); got {layout!r}")
    return axes


def as_frd_array(H: ArrayLike, nf: int | None = None, name: str = "H",
                 shape: tuple[int | None, int | None] | None = None,
                 layout: str | tuple | None = None) -> np.ndarray:
    """Return frequency-response data as a complex ``(nf, ny, nu)`` array.

    A 1-D array of length ``nf`` is read as a SISO response ``(nf, 1, 1)``.

    Parameters
    ----------
    H : array_like
        Frequency-response data.
    nf : int, optional
        Expected number of frequencies (length of the grid).
    name : str
        Name used in error messages.
    shape : tuple of (int or None), optional
        Expected ``(ny, nu)``; ``None`` entries are not checked.
    layout : str or tuple, optional
        Storage order of the axes of ``H`` (:func:`frd_layout`); default
        ``'nf,ny,nu'``.  E.g. ``layout='ny,nf,nu'`` accepts an
        ``(n_out, n_freq, n_in)`` array, returned transposed to ``(nf, ny, nu)``.

    Raises
    ------
    ValueError
        Wrong number of dimensions, a length that does not match the grid,
        a channel count that does not match ``shape``, or NaN/inf entries.
        The messages state the layout expected and, when another axis of
        ``H`` matches the frequency grid, the ``layout`` that reads it.
    """
    axes = frd_layout(layout)
    A = np.asarray(H)
    if A.ndim == 1:
        A = A[:, None, None]
        axes = FRD_LAYOUT
    shown = "(" + ", ".join(axes) + ")"
    if A.ndim != 3:
        raise ValueError(
            f"{name} must be frequency-response data of shape {shown} (nf frequencies, ny outputs, "
            f"nu inputs), got shape {A.shape}"
        )
    if axes != FRD_LAYOUT:
        A = np.transpose(A, [axes.index(a) for a in FRD_LAYOUT])
    A = A.astype(complex)
    if nf is not None and A.shape[0] != nf:
        hint = ""
        stored = np.asarray(H).shape
        fits = [k for k in range(3) if stored[k] == nf and k != axes.index("nf")]
        if fits:
            k = fits[0]
            rest = [a for a in FRD_LAYOUT if a != "nf"]
            alt = rest[:k] + ["nf"] + rest[k:]
            hint = (f"; its axis {k} has {nf} entries: if H is stored as ({', '.join(alt)}), "
                    f"pass layout='{','.join(alt)}'")
        raise ValueError(
            f"{name} has {A.shape[0]} frequencies but the frequency grid has {nf}: {name} must have shape "
            f"{shown} with the frequencies along axis {axes.index('nf')} (got shape {stored}){hint}"
        )
    if shape is not None:
        for axis, (want, got) in enumerate(zip(shape, A.shape[1:])):
            if want is not None and want != got:
                what = "outputs (ny)" if axis == 0 else "inputs (nu)"
                raise ValueError(f"{name} has {got} {what}, expected {want} (layout {shown})")
    if not np.all(np.isfinite(A)):
        raise ValueError(f"{name} contains NaN or inf")
    return A


def as_finite_matrix(X: ArrayLike, name: str = "X",
                     shape: tuple[int | None, int | None] | None = None) -> np.ndarray:
    """Return ``X`` as a finite 2-D array, optionally checking its shape."""
    A = np.atleast_2d(np.asarray(X))
    if A.ndim != 2:
        raise ValueError(f"{name} must be a 2-D matrix, got shape {A.shape}")
    if shape is not None:
        for want, got, what in zip(shape, A.shape, ("rows", "columns")):
            if want is not None and want != got:
                raise ValueError(f"{name} has {got} {what}, expected {want}")
    if not np.all(np.isfinite(A)):
        raise ValueError(f"{name} contains NaN or inf")
    return A


def as_rng(rng: np.random.Generator | int | None) -> np.random.Generator:
    """Return a :class:`numpy.random.Generator` from ``rng``.

    ``None`` gives the fixed seed 0 (every simulated experiment is
    reproducible), an int is used as a seed, a Generator is returned as is.

    Raises
    ------
    TypeError
        For anything else.
    """
    if rng is None:
        return np.random.default_rng(0)
    if isinstance(rng, np.random.Generator):
        return rng
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool):
        return np.random.default_rng(int(rng))
    raise TypeError(f"rng must be a numpy Generator or an int seed, got {type(rng).__name__}")


def full_information_matrices(A, B1, B2, C1, D12):
    """Validated ``A, B1, B2, C1, D12`` of the full-information problem of
    Appendix i (shapes consistent, finite, ``D12^T D12 = I``)."""
    A = as_finite_matrix(A, "A")
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"A must be square, got shape {A.shape}")
    B1 = as_finite_matrix(B1, "B1", shape=(n, None))
    B2 = as_finite_matrix(B2, "B2", shape=(n, None))
    C1 = as_finite_matrix(C1, "C1", shape=(None, n))
    D12 = as_finite_matrix(D12, "D12", shape=(C1.shape[0], B2.shape[1]))
    if not np.allclose(D12.T @ D12, np.eye(D12.shape[1]), atol=1e-10):
        raise ValueError("Appendix i assumes D12^T D12 = I; normalise D12 first")
    return A, B1, B2, C1, D12


def load_parameter_file(path, required, what):
    """JSON parameters of a truth simulator, with the required top-level
    entries checked (``what`` names the simulator in the errors)."""
    import json
    from pathlib import Path

    path = Path(path)
    if not path.exists():
        raise ValueError(f"{what} parameter file {path} does not exist")
    with open(path) as fh:
        params = json.load(fh)
    for key in required:
        if key not in params:
            raise ValueError(f"{what} parameter file {path} lacks the '{key}' entry")
    return params


def resolve_parameters(params, cache, loader, what):
    """``params`` if given (a dict), else the default ones, loaded once into ``cache``."""
    if params is None:
        if "default" not in cache:
            cache["default"] = loader()
        return cache["default"]
    if not isinstance(params, dict):
        raise TypeError(f"params must be a {what} parameter dict, got {type(params).__name__}")
    return params


def save_parameter_file(params, path):
    """Write a truth simulator's parameters as pretty, sorted JSON; returns the path."""
    import json
    from pathlib import Path

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as fh:
        json.dump(params, fh, indent=1, sort_keys=True)
        fh.write("\n")
    return path
