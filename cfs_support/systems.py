"""Generic state-space utilities shared by the modelling and control modules.

Every chapter of the thesis manipulates linear systems in state space
``(A, B, C, D)``: the modal models of Chapters 3 and 5, the LFT
interconnections of Chapter 4 (eqs. 4.1-4.12), the docking family of
Section 7.3.1 and the 200 Hz controllers of Section 7.2.2.  This module
holds the few operations they all need, so that each idea is written once:

* :func:`ss_matrices` -- ``(A, B, C, D)`` of a system as float arrays of
  consistent shape (also for zero states or zero channels);
* :func:`make_ss` -- the inverse: a :class:`control.StateSpace` from four
  matrices, coping with empty dimensions, optionally with signal labels;
* :func:`norm2` -- the spectral norm of a matrix or of each matrix of a
  stack (the scale of :func:`cfs_support.lft.relative_condition`);
* :func:`channel_indices` -- validated integer channel indices;
* :func:`subsystem` -- the channels ``outputs x inputs`` of a system (same
  state, labels kept): e.g. the accelerometers 4-6 of the identified CFS
  model (notebook 07);
* :func:`discretize` -- the exact sampled-data model with a zero- (or
  first-) order hold, the D/A converter of the 200 Hz CFS computer
  (Sections 3.2 and 7.2.2).
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
import control

from .validation import as_finite_matrix

__all__ = [
    "ss_matrices",
    "make_ss",
    "norm2",
    "channel_indices",
    "subsystem",
    "discretize",
]


def ss_matrices(sys: control.StateSpace) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C, D)`` of a state-space system as float arrays of proper shape.

    Parameters
    ----------
    sys : control.StateSpace

    Returns
    -------
    A, B, C, D : ndarray
        Shapes ``(n, n)``, ``(n, m)``, ``(p, n)``, ``(p, m)`` even when ``n``,
        ``m`` or ``p`` is zero.
    """
    n, m, p = sys.nstates, sys.ninputs, sys.noutputs
    A = np.asarray(sys.A, dtype=float).reshape(n, n)
    B = np.asarray(sys.B, dtype=float).reshape(n, m)
    C = np.asarray(sys.C, dtype=float).reshape(p, n)
    D = np.asarray(sys.D, dtype=float).reshape(p, m)
    return A, B, C, D


def make_ss(A: npt.ArrayLike, B: npt.ArrayLike, C: npt.ArrayLike, D: npt.ArrayLike,
            dt: float | bool | None = 0, **names: object) -> control.StateSpace:
    """A :class:`control.StateSpace` from its four matrices, coping with empty dimensions.

    Parameters
    ----------
    A, B, C, D : array_like
        State-space matrices; ``D`` fixes the numbers of outputs and inputs,
        so ``A``, ``B``, ``C`` may be empty (a static gain).
    dt : float, bool or None
        Time base (0: continuous).
    **names
        Passed to :class:`control.StateSpace`, e.g. ``inputs=[...]``,
        ``outputs=[...]`` signal labels.

    Returns
    -------
    control.StateSpace
    """
    D = np.asarray(D, dtype=float)
    p, m = D.shape
    n = np.asarray(A).shape[0] if np.asarray(A).size else 0
    A = np.asarray(A, dtype=float).reshape(n, n)
    B = np.asarray(B, dtype=float).reshape(n, m)
    C = np.asarray(C, dtype=float).reshape(p, n)
    return control.StateSpace(A, B, C, D, dt, **names)


def norm2(X: npt.ArrayLike) -> float | np.ndarray:
    """Spectral norm (largest singular value) of a matrix or of each matrix of a stack.

    Parameters
    ----------
    X : array_like, shape (..., p, m)

    Returns
    -------
    float or ndarray
        ``||X||_2`` (0 for an empty matrix); an array of shape ``X.shape[:-2]``
        for a stack (e.g. an FRD ``(nf, p, m)``).
    """
    X = np.asarray(X)
    if X.size == 0:
        return np.zeros(X.shape[:-2]) if X.ndim > 2 else 0.0
    return np.linalg.norm(X, ord=2, axis=(-2, -1))


def channel_indices(idx: int | Sequence[int] | npt.ArrayLike, n: int, name: str = "channels",
                    what: str = "channels") -> np.ndarray:
    """Validated integer channel indices ``0 <= i < n``.

    Parameters
    ----------
    idx : int or sequence of int
    n : int
        Number of channels of the system.
    name : str
        Name of the argument, for the error message.
    what : str
        What the channels are ("inputs", "outputs"), for the error message.

    Returns
    -------
    ndarray of int, shape (k,)

    Raises
    ------
    ValueError
        Non-integer or out-of-range indices.
    """
    arr = np.atleast_1d(np.asarray(idx))
    if arr.ndim != 1 or (arr.size and not np.issubdtype(arr.dtype, np.integer)):
        raise ValueError(f"{name} must be a sequence of integer channel indices, got {idx!r}")
    arr = arr.astype(int)
    if arr.size and (arr.min() < 0 or arr.max() >= n):
        raise ValueError(
            f"{name}={arr.tolist()} is out of range: the system has {n} {what} "
            f"(valid indices 0..{n - 1})"
        )
    return arr


def subsystem(sys: control.StateSpace, outputs: Sequence[int] | None = None,
              inputs: Sequence[int] | None = None) -> control.StateSpace:
    """The channels ``outputs x inputs`` of a state-space system (same state).

    ``subsystem(G, [3, 4, 5])`` is ``(A, B, C[[3, 4, 5]], D[[3, 4, 5]])``: the
    transfer matrix rows 3-5 (e.g. the accelerometers 4-6 of the CFS model,
    Section 7.2), all states kept (no minimal realisation), signal labels of
    the chosen channels kept.

    Parameters
    ----------
    sys : control.StateSpace
    outputs, inputs : sequence of int, optional
        Channel indices, in the order wanted (default: all).

    Returns
    -------
    control.StateSpace
        Same time base as ``sys``.

    Raises
    ------
    TypeError
        ``sys`` is not a state-space system.
    ValueError
        Out-of-range or non-integer indices, or an empty selection.
    """
    if isinstance(sys, control.TransferFunction):
        sys = control.ss(sys)
    if not isinstance(sys, control.StateSpace):
        raise TypeError(f"sys must be a control.StateSpace, got {type(sys).__name__}")
    o = (np.arange(sys.noutputs) if outputs is None
         else channel_indices(outputs, sys.noutputs, "outputs", "outputs"))
    i = (np.arange(sys.ninputs) if inputs is None
         else channel_indices(inputs, sys.ninputs, "inputs", "inputs"))
    if o.size == 0 or i.size == 0:
        raise ValueError("subsystem needs at least one output and one input channel")
    A, B, C, D = ss_matrices(sys)
    return control.StateSpace(A, B[:, i], C[o], D[np.ix_(o, i)], sys.dt,
                              inputs=[sys.input_labels[k] for k in i],
                              outputs=[sys.output_labels[k] for k in o],
                              states=list(sys.state_labels))


def discretize(sys: control.StateSpace | control.TransferFunction, fs: float = 200.0,
               hold: str = "zoh") -> control.StateSpace:
    """Exact sampled-data model of a continuous system at ``fs`` Hz.

    With the zero-order hold (a D/A converter holding each sample, the CFS
    computer of Section 6.5.1; the controllers of Section 7.2.2 are
    "transformed to the discrete domain (using a zero order hold)") this is
    ``Ad = exp(A/fs)``, ``Bd = int_0^{1/fs} exp(A t) dt B``, ``Cd = C``,
    ``Dd = D``, computed by :func:`control.sample_system` (i.e.
    :func:`scipy.signal.cont2discrete`, the matrix exponential of the
    augmented ``[[A, B], [0, 0]] / fs``).  The first-order hold is available
    for the experiment simulations of Chapter 3.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Continuous-time system (``dt = 0``) with finite matrices.
    fs : float
        Sampling rate [Hz] (default 200, the CFS computer).
    hold : {"zoh", "foh"}
        Zero- or first-order hold.

    Returns
    -------
    control.StateSpace
        Discrete system with ``dt = 1/fs`` (signal labels kept).

    Raises
    ------
    TypeError
        ``sys`` is not a system.
    ValueError
        A discrete ``sys``, non-finite matrices, a non-positive ``fs`` or an
        unknown hold.
    """
    if hold not in ("zoh", "foh"):
        raise ValueError(f"hold must be 'zoh' or 'foh', got {hold!r}")
    if not isinstance(sys, (control.StateSpace, control.TransferFunction)):
        raise TypeError(f"sys must be a control.StateSpace, got {type(sys).__name__}")
    s = control.ss(sys)
    for M, nm in ((s.A, "A"), (s.B, "B"), (s.C, "C"), (s.D, "D")):
        as_finite_matrix(M, name=f"sys.{nm}")
    if s.dt not in (0, None):
        raise ValueError("discretize needs a continuous-time system (dt=0)")
    if not np.isscalar(fs) or not np.isfinite(fs) or fs <= 0:
        raise ValueError(f"fs must be a positive sampling rate in Hz, got {fs!r}")
    return control.sample_system(s, 1.0 / fs, method=hold)
