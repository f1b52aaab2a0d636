"""Stability of a linear system in three classes: stable, marginally stable, unstable.

Chapter 7 of the thesis judges every loop by it ("the closed loop
performance is unstable", Fig. 7.11(b); "(c) is stable", 7.3.2), and the
200 Hz loops of Section 7.2.2 are judged in the z-plane.  A test like
``max|z| < 1`` decides by round-off whenever a pole lies *on* the boundary:
Structure II floating free before the docking (7.3.2) has a rigid-body mode,
a double pole at ``s = 0`` (``z = 1``), and whether the computed pole comes
out at ``|z| = 1 - 1e-9`` or ``1 + 1e-9`` depends on the BLAS kernel.  This
module gives the answer that does not:

* :func:`classify_stability` -- from the state matrix (continuous: ``Re s``;
  discrete: ``|z|``), with a tolerance derived from the conditioning of each
  computed eigenvalue, and the Jordan structure of the poles on the boundary;
* :func:`classify_poles` -- from a list of poles alone (Jordan structure
  unknown), with a relative tolerance scaled by the spectral radius.

The tolerance (stated)
----------------------
The eigenvalues are computed by the QR algorithm (LAPACK ``geev`` via
:func:`scipy.linalg.eig`) on the balanced matrix ``A_b = T^-1 A T``
(:func:`scipy.linalg.matrix_balance`).  They are the exact eigenvalues of
``A_b + E`` with ``||E||_F <= eta``, where we take the backward-error bound

.. math::  \\eta = 10\\, n\\, \\varepsilon\\, \\|A_b\\|_F,

``eps`` the machine epsilon.  A simple eigenvalue ``lambda_i`` then moves by
at most ``kappa_i eta`` to first order, ``kappa_i = ||x_i|| ||y_i|| /
|y_i^H x_i|`` its condition number (right and left eigenvectors).  For a
computed eigenvalue that belongs to a (numerically split) 2x2 Jordan block
``kappa_i`` is huge or infinite; its perturbation is bounded by the Hoelder
term ``2 sqrt(eta ||A_b||_2)`` instead.  So each eigenvalue has the tolerance

.. math::  \\tau_i = \\min\\left(2\\kappa_i\\eta,\\; 2\\sqrt{\\eta\\,\\|A_b\\|_2}\\right),

and its signed distance to the stability boundary, ``d_i = Re(lambda_i)``
(continuous) or ``|lambda_i| - 1`` (discrete), is classified as inside
(``d_i < -tau_i``), on the boundary (``|d_i| <= tau_i``) or outside
(``d_i > tau_i``).  The result is the same on any IEEE-754 machine unless a
pole lies within a few ``tau_i`` of ``+-tau_i`` itself, i.e. the answer is
kernel-independent for every pole not at a distance of the order of the
round-off from the edge of its own tolerance band.

Classes
-------
* **stable** -- every pole strictly inside (asymptotic stability);
* **marginally stable** -- none outside, some on the boundary, each of them
  semisimple (as many independent eigenvectors as the multiplicity: bounded
  free response), or a *rigid-body mode* (below);
* **unstable** -- a pole outside, or a pole on the boundary in a Jordan
  block (the free response grows like ``t^(k-1)``, e.g. ``t sin(w t)`` for
  a repeated undamped mode coupled in a Jordan chain, or a triple
  integrator).

Jordan blocks on the boundary.  The boundary poles are grouped into clusters
(poles closer to one another than their tolerances); for a cluster of ``m``
poles at ``lambda_0`` (projected onto the boundary) the geometric
multiplicity ``g`` is the numerical rank of the cluster's computed unit
eigenvectors.  A 2x2 Jordan block with coupling ``a`` split by the
round-off ``E`` has eigenvectors at an angle ``~ sqrt(||E||/a)``, two
independent modes have independent eigenvectors; the rank threshold is
``theta = sqrt(eta / (c ||N||))``, ``N = A_b - lambda_0 I``, which detects
couplings down to ``a = c ||N||`` with ``c = JORDAN_COUPLING = 1e-4``
(``||N||`` rather than ``||A_b||`` because a discrete ``A = exp(A_c dt)`` is
``I`` plus terms of order ``dt``).  ``g == m``: semisimple; ``g < m``: a
Jordan block.

Rigid-body modes.  A free structure's rigid-body mode (position and velocity
of a free mass, ``q'' = f/m``) is a 2x2 Jordan block at ``s = 0`` (``z = 1``):
the velocity stays bounded, the position drifts.  Structural dynamics calls
such a body free-floating, neutrally or marginally stable, and so does the
thesis's Structure II before the docking.  With ``rigid_body_marginal=True``
(default) a cluster at ``s = 0`` (``z = 1``) whose Jordan blocks all have size
at most 2 (``m <= 2 g`` and ``N^2`` has nullity ``m``, threshold ``theta ||N||^2``) counts as marginal,
and the report counts its rigid-body modes; ``False`` applies the strict
(Lyapunov) rule and calls it unstable.  Longer chains (a triple integrator)
and Jordan blocks at any other boundary point are unstable either way.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np
import numpy.typing as npt
import scipy.linalg as sla
import control

__all__ = [
    "Stability",
    "StabilityReport",
    "classify_stability",
    "classify_poles",
    "BACKWARD_ERROR_FACTOR",
    "JORDAN_COUPLING",
]

#: ``eta = BACKWARD_ERROR_FACTOR * n * eps * ||A_b||_F`` (see the module docstring).
BACKWARD_ERROR_FACTOR = 10.0

#: Smallest Jordan coupling, relative to ``||A_b - lambda_0 I||``, that is told
#: from two independent modes (module docstring).
JORDAN_COUPLING = 1e-4

_EPS = np.finfo(float).eps
_TINY = np.finfo(float).tiny


class Stability(str, Enum):
    """The three stability classes (compare with ``is``, or with the string value)."""

    STABLE = "stable"
    MARGINAL = "marginally stable"
    UNSTABLE = "unstable"


@dataclass(frozen=True)
class StabilityReport:
    """Result of :func:`classify_stability` / :func:`classify_poles`.

    Attributes
    ----------
    kind : Stability
        The class.
    discrete : bool
        z-plane (``|z|`` against 1) or s-plane (``Re s`` against 0).
    poles : ndarray
        The eigenvalues (poles) judged.
    distance : ndarray
        Signed distance of each pole to the boundary: ``Re s`` or ``|z| - 1``.
    tolerance : ndarray
        The tolerance ``tau_i`` of each pole (module docstring).
    margin : float
        ``max(distance)`` (spectral abscissa, or spectral radius - 1);
        ``-inf`` for a system without states.
    on_boundary : ndarray of int
        Indices of the poles within their tolerance of the boundary.
    jordan_blocks : int
        Number of boundary clusters in a Jordan block other than rigid-body
        pairs (each makes the system unstable).
    rigid_body_modes : int
        Rigid-body modes found (2x2 Jordan blocks at ``s = 0`` / ``z = 1``).
    structure_checked : bool
        False for :func:`classify_poles` (a pole list has no Jordan structure).
    """

    kind: Stability
    discrete: bool
    poles: np.ndarray = field(repr=False)
    distance: np.ndarray = field(repr=False)
    tolerance: np.ndarray = field(repr=False)
    margin: float
    on_boundary: np.ndarray
    jordan_blocks: int = 0
    rigid_body_modes: int = 0
    structure_checked: bool = True

    @property
    def is_stable(self) -> bool:
        """Asymptotically stable (class ``STABLE``)."""
        return self.kind is Stability.STABLE

    @property
    def is_marginal(self) -> bool:
        """Marginally stable (class ``MARGINAL``)."""
        return self.kind is Stability.MARGINAL

    @property
    def is_unstable(self) -> bool:
        """Unstable (class ``UNSTABLE``)."""
        return self.kind is Stability.UNSTABLE


def _state_matrix(system, dt):
    if isinstance(system, control.TransferFunction):
        system = control.ss(system)
    if isinstance(system, control.StateSpace):
        if dt is not None:
            raise ValueError("dt is taken from the system; give dt only with a bare state matrix")
        A = np.asarray(system.A, dtype=float).reshape(system.nstates, system.nstates)
        if system.isdtime(strict=True):
            return A, True
        return A, False
    A = np.asarray(system)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"the state matrix must be square, got shape {A.shape}")
    if not np.issubdtype(A.dtype, np.number) or np.iscomplexobj(A):
        raise TypeError("the state matrix must be real (a control.StateSpace or a real 2-D array)")
    A = A.astype(float)
    if dt is not None and not (np.isscalar(dt) and np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive sample time (or None: continuous), got {dt!r}")
    return A, dt is not None


def _distance(lam, discrete):
    return np.abs(lam) - 1.0 if discrete else lam.real


def _clusters(idx, lam, tol):
    """Group boundary poles whose distance is below the sum of their tolerances."""
    idx = list(idx)
    groups = []
    while idx:
        grp = [idx.pop(0)]
        grew = True
        while grew:
            grew = False
            for j in list(idx):
                if any(abs(lam[j] - lam[i]) <= tol[i] + tol[j] for i in grp):
                    grp.append(j)
                    idx.remove(j)
                    grew = True
        groups.append(grp)
    return groups


def _nullity(M, thresh):
    sv = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(sv <= thresh))


def classify_stability(system: control.StateSpace | control.TransferFunction | npt.ArrayLike,
                       dt: float | None = None, *, rigid_body_marginal: bool = True) -> StabilityReport:
    """Stable / marginally stable / unstable, from the state matrix (module docstring).

    Parameters
    ----------
    system : control.StateSpace, control.TransferFunction or array_like (n, n)
        The system (its ``A`` and time base) or a real state matrix.
    dt : float, optional
        Only with a bare matrix: sample time of a discrete system (``None``:
        continuous).
    rigid_body_marginal : bool
        Count rigid-body modes (2x2 Jordan blocks at ``s = 0`` / ``z = 1``) as
        marginal (default) or, strictly, as unstable.

    Returns
    -------
    StabilityReport

    Raises
    ------
    ValueError
        A non-square or non-finite matrix, a bad ``dt``, ``dt`` with a system.
    TypeError
        A complex or non-numeric matrix.
    """
    A, discrete = _state_matrix(system, dt)
    if not np.all(np.isfinite(A)):
        raise ValueError("the state matrix contains NaN or inf")
    n = A.shape[0]
    if n == 0:
        empty = np.zeros(0)
        return StabilityReport(Stability.STABLE, discrete, empty.astype(complex), empty, empty, -np.inf,
                               np.zeros(0, dtype=int))
    Ab, _ = sla.matrix_balance(A)
    lam, vl, vr = sla.eig(Ab, left=True, right=True)
    normA = float(np.linalg.norm(Ab, 2))
    eta = BACKWARD_ERROR_FACTOR * n * _EPS * float(np.linalg.norm(Ab, "fro"))
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.abs(np.sum(vl.conj() * vr, axis=0))
        kappa = np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0) / s
    kappa = np.where(np.isfinite(kappa), kappa, np.inf)
    cap = 2.0 * np.sqrt(eta * normA)
    tol = np.minimum(2.0 * kappa * eta, cap)
    tol = np.maximum(tol, eta)                       # never below the backward error itself
    d = _distance(lam, discrete)
    on = np.flatnonzero(np.abs(d) <= tol)
    out = np.any(d > tol)
    jordan = rigid = 0
    unstable = bool(out)
    for grp in _clusters(on, lam, tol):
        m = len(grp)
        l0 = np.mean(lam[grp])
        l0 = l0 / abs(l0) if discrete else 1j * l0.imag   # project onto the boundary
        t = float(np.max(tol[grp]))
        N = Ab - l0 * np.eye(n)
        normN = max(float(np.linalg.norm(N, 2)), _TINY)
        theta = np.sqrt(eta / (JORDAN_COUPLING * normN))
        V = vr[:, grp] / np.linalg.norm(vr[:, grp], axis=0)
        g = int(np.sum(np.linalg.svd(V, compute_uv=False) > theta)) if m > 1 else 1
        if g >= m:
            continue                                    # semisimple: bounded free response
        at_rest_point = abs(l0 - (1.0 if discrete else 0.0)) <= t
        blocks_le_2 = m <= 2 * g and _nullity(N @ N, theta * normN ** 2) >= m
        if at_rest_point and blocks_le_2:
            rigid += m - g
            if rigid_body_marginal:
                continue
        jordan += 1
        unstable = True
    if unstable:
        kind = Stability.UNSTABLE
    elif on.size:
        kind = Stability.MARGINAL
    else:
        kind = Stability.STABLE
    return StabilityReport(kind, discrete, lam, d, tol, float(np.max(d)), on, jordan_blocks=jordan,
                           rigid_body_modes=rigid)


def classify_poles(poles: npt.ArrayLike, dt: float | None = None, *, rtol: float | None = None) -> StabilityReport:
    """Stable / marginally stable / unstable, from a list of poles alone.

    Without the state matrix the conditioning of the poles is unknown: the
    tolerance is ``tau = rtol * max(1, max |p|)`` with default ``rtol = 100 n
    eps`` (the backward error of well-conditioned eigenvalues, relative to
    the spectral radius).  The Jordan structure is unknown too: poles on
    the boundary count as marginal (``structure_checked`` is False); use
    :func:`classify_stability` on the system to detect Jordan blocks.

    Parameters
    ----------
    poles : array_like
        s-plane poles, or z-plane poles if ``dt`` is given.
    dt : float, optional
        Sample time of z-plane poles.
    rtol : float, optional
        Relative tolerance (default ``100 n eps``).

    Returns
    -------
    StabilityReport

    Raises
    ------
    ValueError
        Non-finite poles, a bad ``dt`` or ``rtol``.
    """
    p = np.atleast_1d(np.asarray(poles)).astype(complex)
    if p.ndim != 1 or not np.all(np.isfinite(p)):
        raise ValueError("poles must be a 1-D array of finite numbers")
    if dt is not None and not (np.isscalar(dt) and np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive sample time (or None: continuous), got {dt!r}")
    discrete = dt is not None
    if p.size == 0:
        empty = np.zeros(0)
        return StabilityReport(Stability.STABLE, discrete, p, empty, empty, -np.inf, np.zeros(0, dtype=int),
                               structure_checked=False)
    if rtol is None:
        rtol = 100.0 * p.size * _EPS
    if not (np.isfinite(rtol) and rtol >= 0):
        raise ValueError(f"rtol must be a non-negative number, got {rtol!r}")
    scale = max(1.0, float(np.max(np.abs(p))))
    tol = np.full(p.size, rtol * scale)
    d = _distance(p, discrete)
    on = np.flatnonzero(np.abs(d) <= tol)
    if np.any(d > tol):
        kind = Stability.UNSTABLE
    elif on.size:
        kind = Stability.MARGINAL
    else:
        kind = Stability.STABLE
    return StabilityReport(kind, discrete, p, d, tol, float(np.max(d)), on, structure_checked=False)
