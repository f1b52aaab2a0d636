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
        # a 1-D array is a SISO response: no other axis can hold the frequencies
        fits = [k for k in range(len(stored)) if len(stored) == 3 and stored[k] == nf and k != axes.index("nf")]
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


def as_frd_data(omega: ArrayLike, H: ArrayLike, shape: tuple[int, int] | None = None,
                name: str = "H", layout: str | tuple | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Validated frequency grid and FRF data on it: ``(as_frequency_grid(omega), as_frd_array(H))``.

    Parameters
    ----------
    omega : array_like
        Frequencies in rad/s.
    H : array_like
        FRF data ``(nf, ny, nu)`` on ``omega``.
    shape : (ny, nu), optional
        Required channel shape.
    name : str
        Name of ``H`` in error messages.
    layout : str, optional
        Storage order of the axes of ``H`` (:func:`frd_layout`), e.g.
        ``'ny,nf,nu'`` for ``(n_out, n_freq, n_in)``; ``A`` is always ``(nf, ny, nu)``.

    Returns
    -------
    w : (nf,) float array
    A : (nf, ny, nu) complex array
    """
    w = as_frequency_grid(omega)
    A = as_frd_array(H, nf=w.size, name=name, shape=shape, layout=layout)
    return w, A


def as_damping_bounds(zeta_bounds: tuple[float, float]) -> tuple[float, float]:
    """Damping limits ``(low, high)`` with ``0 < low < high < 1`` (fractions of critical, 3.2.4).

    Raises
    ------
    ValueError
        Not a pair, or not inside (0, 1) in increasing order.
    """
    try:
        lo, hi = (float(v) for v in zeta_bounds)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"zeta_bounds must be a pair (low, high), got {zeta_bounds!r}") from exc
    if not (0.0 < lo < hi < 1.0):
        raise ValueError(
            f"damping bounds must satisfy 0 < low < high < 1 (fractions of critical), got ({lo}, {hi})"
        )
    return lo, hi


def check_mode_count(n_modes: int, nf: int, n_channels: int, n_unknowns: int | None = None) -> None:
    """Check that ``n_modes`` is a positive integer the data can support.

    Parameters
    ----------
    n_modes : int
        Number of modes to fit.
    nf : int
        Number of frequencies (``2 M + 1`` are needed at least).
    n_channels : int
        Number of FRF channels.
    n_unknowns : int, optional
        Real unknowns of the model; must not exceed the ``2 nf n_channels``
        real data.

    Raises
    ------
    ValueError
        With the counts in the message.
    """
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
        raise ValueError(f"n_modes must be a positive integer, got {n_modes!r}")
    if 2 * n_modes + 1 > nf:
        raise ValueError(
            f"n_modes={n_modes} is more modes than the data can support: {n_modes} modes need at "
            f"least 2*M+1={2 * n_modes + 1} frequency points, the grid has {nf}"
        )
    if n_unknowns is not None and n_unknowns > 2 * nf * n_channels:
        raise ValueError(
            f"more modes than the data can support: {n_unknowns} unknown parameters but only "
            f"{2 * nf * n_channels} real data points (2 x {nf} frequencies x {n_channels} channels)"
        )


def as_frequency_bounds(freq_bounds: float | ArrayLike | None, f0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper frequency limits per mode (3.2.4).

    Parameters
    ----------
    freq_bounds : None, float or (M, 2) array_like
        ``None``: ``(0, inf)``; a positive relative tolerance around ``f0``;
        or explicit ``(low, high)`` per mode.
    f0 : (M,) array
        Initial frequencies.

    Returns
    -------
    low, high : (M,) arrays
    """
    if freq_bounds is None:
        return np.zeros_like(f0), np.full_like(f0, np.inf)
    fb = np.asarray(freq_bounds, float)
    if fb.ndim == 0:
        if not (0 < fb):
            raise ValueError(f"a relative frequency bound must be positive, got {float(fb)}")
        return f0 * (1 - fb), f0 * (1 + fb)
    if fb.shape != (f0.size, 2) or not np.all(np.isfinite(fb)) or np.any(fb[:, 0] >= fb[:, 1]):
        raise ValueError("freq_bounds must be a relative tolerance or an (M, 2) array of (low, high), "
                         f"got shape {fb.shape}")
    return fb[:, 0], fb[:, 1]


def as_frequency_band(band: tuple[float, float]) -> tuple[float, float]:
    """A closed frequency band ``(lo, hi)``, finite with ``lo <= hi`` (rad/s).

    Raises
    ------
    ValueError
        Not a pair of finite numbers in order.
    """
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise ValueError(f"band must be a pair (lo, hi) of frequencies, got {band!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo > hi:
        raise ValueError(f"band must be finite with lo <= hi, got {band!r}")
    return lo, hi


__all__ += ["as_frd_data", "as_damping_bounds", "check_mode_count", "as_frequency_bounds", "as_frequency_band"]


def as_comparison_pair(a: ArrayLike, b: ArrayLike, what: str = "arrays",
                       reference: str = "reference array") -> tuple[np.ndarray, np.ndarray]:
    """``a`` and its reference ``b`` as arrays of one shape, ``b`` not identically zero.

    The shared check of every relative-difference measure of the package
    (:func:`cfs_support.results.max_rel_diff`,
    :func:`cfs_support.results.rel_norm_diff`,
    :func:`cfs_support.frf_model.relative_error_power`).

    Parameters
    ----------
    a, b : array_like
        The compared array and its reference.
    what : str
        What is compared, for the shape error ("arrays", "FRFs").
    reference : str
        Name of ``b`` for the zero-reference error.

    Raises
    ------
    ValueError
        If the shapes differ, or ``b`` is identically zero (a relative
        difference is then undefined).
    """
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        raise ValueError(f"cannot compare {what} of shapes {a.shape} and {b.shape}")
    if b.size == 0 or not np.any(b):
        raise ValueError(f"{reference} is identically zero: a relative difference is undefined")
    return a, b


__all__ += ["as_comparison_pair"]
