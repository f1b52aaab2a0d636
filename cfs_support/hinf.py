"""H-infinity optimal control of thesis Section 6.3.1 (eq. 6.3) with the checks of 6.5.3.

The K-step of the D-K iteration (6.3.4) and the complete solution that
Appendix i motivates ([DGK], Glover & Doyle 1988), for a generalized plant
``[z; y] = P [w; u]`` of eqs. (6.1)/(6.2):

* :func:`check_hinf_assumptions` -- the standard assumptions (A1)-(A4),
  checked *before* calling Fortran (a rank-deficient ``D12``/``D21`` has been
  seen to make SLICOT SB10AD spin silently);
* :func:`partition_plant` -- the blocks ``A, B1, B2, C1, C2, D11, D12, D21,
  D22`` of eq. (6.1);
* :func:`hinf_hamiltonians`, :func:`hinf_riccati` -- the two Hamiltonians
  ``H_X``, ``J_Y`` at a level gamma and their Riccati solutions ``X_inf``,
  ``Y_inf`` (through the kernel :mod:`cfs_support.riccati`), with the three
  failure modes of 6.5.3 ("The first two involve finding solutions of
  Riccati equations related to the full information ... and the output
  estimation ... problem. The third condition is related to the combination
  of the FI and the OE results");
* :func:`hinf_gamma_opt` -- the optimal level by bisection on those tests
  ("an iterative search for the smallest value gamma", 6.5.3);
* :func:`hinfsyn_checked` -- the guarded front end: the gamma search, the
  optimality indicator ``rho(X_inf Y_inf)/gamma^2`` of 6.5.3 (optionally
  backing gamma away from the optimum until the thesis's rule of thumb
  ``rho <= 0.45`` holds) and the controller from SLICOT SB10AD
  (:func:`sb10ad_synthesis`, the routine behind :func:`control.hinfsyn`);
* :func:`hinf_norm` -- ``||G||_inf`` (SLICOT AB13DD), the check of what is
  returned.

Scale invariance (6.5.3: "The problem may be scaled so that gamma ~ 1")
-----------------------------------------------------------------------
The optimal level does not depend on the units of the states, controls and
measurements (state similarity, nonsingular ``u``/``y`` transformations) and
scales by ``a*b`` when ``z`` is scaled by ``a`` and ``w`` by ``b``.  The
numerics should not either: :func:`balance_plant` rescales the plant by these
invariances (powers of two, exact) before the gamma search and the Riccati
tests, which then use relative tolerances (the ``D11`` inertia condition in
the blockwise form ``gamma > ||(I - D12 D12^+) D11||``, imaginary-axis and
graph tests relative to the Hamiltonian, ``X, Y >= 0`` on the balanced
solutions); the controller is transformed back.  Measured (tests/test_hinf.py):
gamma_opt unchanged to 3e-9 relative (bisection bracket 1e-8) under random
state scalings spread over 12 decades and ``u``/``y``/``w``/``z`` scalings by
up to 1e6, where the same tests on the unbalanced data were off by up to 92 %
or found no admissible gamma; on the plant of issue 13 (``B`` times 1e6)
gamma_opt = 2.6125, achieved by the returned controller, where the
unbalanced search reported 938.7.

Named errors and warnings: every gamma-like argument is validated
(:func:`check_gamma`, :func:`check_positive`, :func:`check_gamma_array`:
``TypeError`` for a non-number such as ``"2"``, ``ValueError`` for NaN, inf,
zero or negative values); :class:`HinfAccuracyWarning` when the returned
controller's independently computed norm contradicts the reported levels.

The optimality indicator reported as ``rho`` is the *normalised*
``rho(X_inf Y_inf)/gamma^2``, the quantity the MUSYN toolbox printed as
``nrho_xy``; it is < 1 for every admissible gamma and tends to 1 at the
optimum, matching 6.5.3 ("just slightly smaller than 1.0 ... values greater
than 1.0 mean failure").
"""
from __future__ import annotations

import itertools
import numbers
import warnings
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.linalg

import control

from .lft import lft_lower
from .riccati import psd_test, riccati_from_hamiltonian
from .validation import as_finite_matrix

__all__ = [
    "HinfAccuracyWarning",
    "check_positive",
    "PlantScaling",
    "balance_plant",
    "check_hinf_assumptions",
    "partition_plant",
    "hinf_hamiltonians",
    "RiccatiResult",
    "hinf_riccati",
    "hinf_gamma_opt",
    "HinfResult",
    "hinfsyn_checked",
    "sb10ad_synthesis",
    "hinf_norm",
    "NORM_RTOL",
    "check_gamma",
    "check_gamma_array",
]


class HinfAccuracyWarning(UserWarning):
    """The controller returned by :func:`hinfsyn_checked` does not achieve what is reported.

    Raised as a warning when the independently computed closed-loop norm
    ``||F_l(P, K)||_inf`` exceeds the reported ``gamma`` by more than the
    stated tolerance, or lies below the reported ``gamma_opt`` (which must be
    a lower bound on every stabilising controller's norm).  Turn it into an
    error with ``warnings.simplefilter("error", HinfAccuracyWarning)``.
    """


def _real_scalar(value: object, name: str) -> float:
    """``value`` as a float, or a TypeError naming ``name`` (strings, complex, None, arrays)."""
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be a real number, got a bool ({value!r})")
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        return float(value)
    raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")


def check_positive(value: float, name: str, *, minimum: float = 0.0, inclusive: bool = False) -> float:
    """Validated real scalar ``> minimum`` (or ``>= minimum`` if ``inclusive``), finite.

    Parameters
    ----------
    value : float
        Candidate (a Python or numpy real number).
    name : str
        Name used in error messages.
    minimum : float
        Lower bound.
    inclusive : bool
        Accept ``value == minimum``.

    Returns
    -------
    float

    Raises
    ------
    TypeError
        Not a real number (e.g. the string ``"2"``).
    ValueError
        NaN, infinite or below the bound.
    """
    v = _real_scalar(value, name)
    if not np.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if v < minimum or (v == minimum and not inclusive):
        op = ">=" if inclusive else ">"
        raise ValueError(f"{name} must be {op} {minimum:g}, got {value!r}")
    return v


def check_gamma(gamma: float, name: str = "gamma") -> float:
    """Validated H-infinity level: a positive, finite real number.

    Parameters
    ----------
    gamma : float
        Candidate level.
    name : str
        Name used in error messages.

    Returns
    -------
    float

    Raises
    ------
    TypeError
        Not a real number (a string, complex, None, an array).
    ValueError
        Not positive and finite.
    """
    v = _real_scalar(gamma, name)
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be positive and finite, got {gamma!r}")
    return v


def check_gamma_array(gammas: npt.ArrayLike, name: str = "gammas") -> np.ndarray:
    """Validated non-empty 1-D array of levels, each positive and finite.

    Parameters
    ----------
    gammas : array_like of float
        Candidate levels (a scalar is read as one level).
    name : str
        Name used in error messages.

    Returns
    -------
    ndarray of float

    Raises
    ------
    TypeError
        Non-numeric entries (strings, complex, objects).
    ValueError
        Empty, not 1-D, or an entry that is not positive and finite.
    """
    g = np.atleast_1d(np.asarray(gammas))
    if g.dtype.kind not in "iuf" or g.dtype == bool:
        raise TypeError(f"{name} must be real numbers, got an array of dtype {g.dtype}")
    g = g.astype(float)
    if g.ndim != 1 or g.size == 0 or not np.all(np.isfinite(g)) or np.any(g <= 0):
        raise ValueError(f"{name} must be a non-empty 1-D array of positive finite values")
    return g


def _plain(P: control.StateSpace) -> control.StateSpace:
    """Float copy of ``P`` without signal labels."""
    return control.StateSpace(*(np.asarray(M, float) for M in (P.A, P.B, P.C, P.D)))


def partition_plant(P: control.StateSpace, nmeas: int, ncon: int) -> tuple[np.ndarray, ...]:
    """Blocks of the generalized plant, eq. (6.1).

    Parameters
    ----------
    P : control.StateSpace
        ``[z; y] = P [w; u]``, measurements ``y`` and controls ``u`` last.
    nmeas, ncon : int
        Number of measurements and controls.

    Returns
    -------
    A, B1, B2, C1, C2, D11, D12, D21, D22 : ndarray
        Float arrays (no validation: see :func:`check_hinf_assumptions`).
    """
    A = np.asarray(P.A, float)
    B = np.asarray(P.B, float)
    C = np.asarray(P.C, float)
    D = np.asarray(P.D, float)
    m1 = B.shape[1] - ncon
    p1 = C.shape[0] - nmeas
    return (A, B[:, :m1], B[:, m1:], C[:p1], C[p1:], D[:p1, :m1], D[:p1, m1:],
            D[p1:, :m1], D[p1:, m1:])


def _validate_plant(P, nmeas, ncon):
    if not isinstance(P, control.StateSpace):
        raise TypeError(f"P must be a control.StateSpace, got {type(P).__name__}")
    if P.dt not in (0, None):
        raise ValueError("P must be continuous-time (dt=0): hinfsyn is continuous")
    for v, nm in ((nmeas, "nmeas"), (ncon, "ncon")):
        if int(v) != v or v < 1:
            raise ValueError(f"{nm} must be a positive integer, got {v!r}")
    nmeas, ncon = int(nmeas), int(ncon)
    for M, nm in ((P.A, "A"), (P.B, "B"), (P.C, "C"), (P.D, "D")):
        as_finite_matrix(M, name=f"P.{nm}")
    if P.nstates == 0:
        raise ValueError("P has no states; hinfsyn needs a dynamic plant")
    m1 = P.ninputs - ncon
    p1 = P.noutputs - nmeas
    if m1 < 1 or p1 < 1:
        raise ValueError(
            f"P has {P.ninputs} inputs/{P.noutputs} outputs: too few for ncon={ncon}, nmeas={nmeas}"
        )
    if p1 < ncon:
        raise ValueError(f"D12 is {p1}x{ncon}: needs at least ncon={ncon} error outputs (full column rank)")
    if m1 < nmeas:
        raise ValueError(f"D21 is {nmeas}x{m1}: needs at least nmeas={nmeas} exogenous inputs (full row rank)")
    return nmeas, ncon


def _pow2(x: np.ndarray | float) -> np.ndarray | float:
    """Nearest power of two (scaling by it is exact in binary floating point)."""
    return 2.0 ** np.round(np.log2(x))


@dataclass(frozen=True)
class PlantScaling:
    """A generalized plant rescaled by the invariances of the H-infinity problem (6.5.3).

    6.5.3: "The problem may be scaled so that gamma ~ 1".  The scaled plant
    ``P_s`` has states ``x_s``, inputs ``(w_s, u_s)``, outputs ``(z_s, y_s)``
    with::

        x = diag(t) x_s,   u = Ru u_s,   y_s = Ly y,   w = w_scale w_s,   z_s = z_scale z

    State similarity and the (nonsingular) ``u``/``y`` transformations leave
    the problem unchanged; the scalar ``w``/``z`` scalings multiply every
    closed-loop norm by ``gain = z_scale * w_scale``, so a level ``gamma`` of
    ``P`` is the level ``gain * gamma`` of ``P_s``.  Every factor is a power
    of two, so applying and undoing the scaling is exact in floating point.

    Attributes
    ----------
    P : control.StateSpace
        The scaled plant ``P_s``.
    nmeas, ncon : int
        Number of measurements and controls.
    t : ndarray, shape (n,)
        State scaling.
    Ru : ndarray, shape (ncon, ncon)
        Control scaling (diagonal).
    Ly : ndarray, shape (nmeas, nmeas)
        Measurement scaling (diagonal).
    w_scale, z_scale : float
        Exogenous-input and error-output scalings.
    """

    P: control.StateSpace
    nmeas: int
    ncon: int
    t: np.ndarray
    Ru: np.ndarray
    Ly: np.ndarray
    w_scale: float
    z_scale: float

    @property
    def gain(self) -> float:
        """``z_scale * w_scale``: a level ``gamma`` of ``P`` is ``gain * gamma`` for ``P_s``."""
        return float(self.z_scale * self.w_scale)

    def controller(self, K_s: control.StateSpace) -> control.StateSpace:
        """Controller of the original plant from one of ``P_s``: ``K = Ru K_s Ly``.

        A controller with as many states as the plant (the central controller
        of SB10AD, whose state estimates ``x_s``) is also brought back to the
        plant's state coordinates, ``x_K = diag(t) x_K,s``.
        """
        Ak, Bk = np.asarray(K_s.A, float), np.asarray(K_s.B, float) @ self.Ly
        Ck, Dk = self.Ru @ np.asarray(K_s.C, float), self.Ru @ np.asarray(K_s.D, float) @ self.Ly
        if Ak.shape[0] == self.t.size:
            t = self.t
            Ak, Bk, Ck = Ak * np.outer(t, 1.0 / t), t[:, None] * Bk, Ck / t[None, :]
        return control.StateSpace(Ak, Bk, Ck, Dk)

    def X_original(self, X_s: np.ndarray) -> np.ndarray:
        """``X_inf`` of ``P`` from that of ``P_s``: ``diag(1/t) X_s diag(1/t) / z_scale^2``."""
        it = 1.0 / self.t
        return X_s * np.outer(it, it) / self.z_scale ** 2

    def Y_original(self, Y_s: np.ndarray) -> np.ndarray:
        """``Y_inf`` of ``P`` from that of ``P_s``: ``diag(t) Y_s diag(t) / w_scale^2``."""
        return Y_s * np.outer(self.t, self.t) / self.w_scale ** 2

    def H_original(self, H_s: np.ndarray) -> np.ndarray:
        """``H_X`` of ``P`` from that of ``P_s`` (similarity by ``diag(t, 1/(t z_scale^2))``)."""
        d = np.concatenate([self.t, 1.0 / (self.t * self.z_scale ** 2)])
        return H_s * np.outer(d, 1.0 / d)

    def J_original(self, J_s: np.ndarray) -> np.ndarray:
        """``J_Y`` of ``P`` from that of ``P_s`` (similarity by ``diag(1/t, t/w_scale^2)``)."""
        d = np.concatenate([1.0 / self.t, self.t / self.w_scale ** 2])
        return J_s * np.outer(d, 1.0 / d)


def _unit_columns(M: np.ndarray) -> np.ndarray:
    """Power-of-two diagonal ``S`` with the columns of ``M S`` of norm in [1/sqrt2, sqrt2] (zero columns kept)."""
    nrm = np.linalg.norm(M, axis=0)
    return np.diag(np.where(nrm > 0, _pow2(1.0 / np.where(nrm > 0, nrm, 1.0)), 1.0))


def balance_plant(P: control.StateSpace, nmeas: int, ncon: int, iterations: int = 3) -> PlantScaling:
    """Rescale a generalized plant for the gamma search and the Riccati tests (6.5.3).

    The H-infinity problem is invariant under state similarity and
    nonsingular transformations of ``u`` and ``y``, and scalar scalings of
    ``w`` and ``z`` scale gamma (see :class:`PlantScaling`).  This uses them
    to balance the data, so that the Hamiltonians ``H_X``, ``J_Y`` and their
    Riccati solutions are computed from numbers of comparable size:

    1. ``u``, ``y``: unit-norm columns of ``D12`` and rows of ``D21``;
    2. states: SLICOT TB01ID (through slycot) balancing of
       ``[A B; C 0]``;
    3. ``z``, ``w``: ``||C1|| = ||B2||`` (the two off-diagonal blocks of
       ``H_X``) and ``||B1|| = ||C2||`` (those of ``J_Y``);

    steps 2-3 repeated ``iterations`` times.  All factors are rounded to
    powers of two.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (eq. 6.1).
    nmeas, ncon : int
        Number of measurements (last outputs) and controls (last inputs).
    iterations : int
        Rounds of steps 2-3.

    Returns
    -------
    PlantScaling

    Raises
    ------
    TypeError, ValueError
        Bad plant or channel counts.
    """
    nmeas, ncon = _validate_plant(P, nmeas, ncon)
    if int(iterations) != iterations or iterations < 0:
        raise ValueError(f"iterations must be a non-negative integer, got {iterations!r}")
    from slycot import tb01id

    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition_plant(P, nmeas, ncon)
    n = A.shape[0]
    Ru = _unit_columns(D12)
    Ly = _unit_columns(D21.T).T
    t = np.ones(n)
    za = wb = 1.0

    def scaled():
        it = 1.0 / t
        return (A * np.outer(it, t), it[:, None] * B1 * wb, it[:, None] * B2 @ Ru / za,
                za * C1 * t[None, :], Ly @ C2 * t[None, :] / wb)

    for _ in range(int(iterations)):
        As, B1s, B2s, C1s, C2s = scaled()
        B = np.hstack([B1s, B2s])
        C = np.vstack([C1s, C2s])
        if np.any(B) and np.any(C):
            sc = np.asarray(tb01id(n, B.shape[1], C.shape[0], 0.0, As.copy(), B.copy(), C.copy(), job="A")[-1])
            if np.all(np.isfinite(sc)) and np.all(sc > 0):
                t = t * _pow2(sc)
        As, B1s, B2s, C1s, C2s = scaled()
        nb2, nc1 = np.linalg.norm(B2s), np.linalg.norm(C1s)
        if nb2 > 0 and nc1 > 0:
            za *= _pow2(np.sqrt(nb2 / nc1))
        As, B1s, B2s, C1s, C2s = scaled()
        nb1, nc2 = np.linalg.norm(B1s), np.linalg.norm(C2s)
        if nb1 > 0 and nc2 > 0:
            wb *= _pow2(np.sqrt(nc2 / nb1))
    As, B1s, B2s, C1s, C2s = scaled()
    Ru_s, Ly_s = Ru / za, Ly / wb
    D = np.block([[za * wb * D11, za * D12 @ Ru_s], [wb * Ly_s @ D21, Ly_s @ D22 @ Ru_s]])
    Ps = control.StateSpace(As, np.hstack([B1s, B2s]), np.vstack([C1s, C2s]), D)
    return PlantScaling(P=Ps, nmeas=nmeas, ncon=ncon, t=t, Ru=Ru_s, Ly=Ly_s, w_scale=float(wb), z_scale=float(za))


def _identity_scaling(P: control.StateSpace, nmeas: int, ncon: int) -> PlantScaling:
    return PlantScaling(P=_plain(P), nmeas=nmeas, ncon=ncon, t=np.ones(P.nstates), Ru=np.eye(ncon),
                        Ly=np.eye(nmeas), w_scale=1.0, z_scale=1.0)


def _rank(M, rtol):
    if M.size == 0:
        return 0
    s = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(s > rtol * max(1.0, s[0])))


def _pbh_fail(A, B, lam_filter, rtol, mode):
    """Eigenvalues of A with lam_filter(lam) True at which PBH rank fails."""
    n = A.shape[0]
    lam = np.linalg.eigvals(A)
    bad = []
    for l in lam[lam_filter(lam)]:
        if mode == "ctrb":
            M = np.hstack([A - l * np.eye(n), B])
        else:
            M = np.vstack([A - l * np.eye(n), B])
        if _rank(M, rtol) < n:
            bad.append(l)
    return bad


def check_hinf_assumptions(P: control.StateSpace, nmeas: int, ncon: int, rtol: float = 1e-9,
                           axis_tol: float = 1e-8) -> bool:
    """Check the standard H-infinity assumptions (A1)-(A4) of SB10AD.

    (A1) ``(A, B2)`` stabilisable and ``(C2, A)`` detectable;
    (A2) ``D12`` full column rank and ``D21`` full row rank;
    (A3) ``[A - jwI, B2; C1, D12]`` full column rank for all real ``w``;
    (A4) ``[A - jwI, B1; C2, D21]`` full row rank for all real ``w``.

    (A3)/(A4) are tested, given (A2), as: no eigenvalue of
    ``A - B2 D12^+ C1`` on the imaginary axis is unobservable from
    ``(I - D12 D12^+) C1`` (and the dual for (A4)) -- the jw-axis invariant
    zeros of ``P12``/``P21``.  The tests run on the plant rescaled by
    :func:`balance_plant` (the assumptions are invariant under it), so a
    control or measurement in small units is not mistaken for a
    rank-deficient ``D12``/``D21``.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (eq. 6.1).
    nmeas, ncon : int
        Number of measurements (last outputs) and controls (last inputs).
    rtol : float
        Relative singular-value tolerance of the rank tests.
    axis_tol : float
        An eigenvalue ``lam`` counts as on the axis / unstable if
        ``Re(lam) >= -axis_tol * (1 + |lam|)``.

    Returns
    -------
    bool
        True (every assumption holds).

    Raises
    ------
    ValueError
        Naming the failed assumption (D12/D21 and their rank, or the
        offending eigenvalue).
    """
    nmeas, ncon = _validate_plant(P, nmeas, ncon)
    rtol = check_positive(rtol, "rtol")
    axis_tol = check_positive(axis_tol, "axis_tol", inclusive=True)
    # the assumptions are invariant under the rescaling; the rank tests are better posed after it
    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition_plant(balance_plant(P, nmeas, ncon).P, nmeas, ncon)
    r12 = _rank(D12, rtol)
    if r12 < D12.shape[1]:
        raise ValueError(
            f"D12 ({D12.shape[0]}x{D12.shape[1]}) is rank deficient: rank {r12} < {D12.shape[1]} "
            f"(full column rank needed; add a control-effort weight)"
        )
    r21 = _rank(D21, rtol)
    if r21 < D21.shape[0]:
        raise ValueError(
            f"D21 ({D21.shape[0]}x{D21.shape[1]}) is rank deficient: rank {r21} < {D21.shape[0]} "
            f"(full row rank needed; add sensor noise)"
        )
    unstable = lambda lam: lam.real >= -axis_tol * (1 + np.abs(lam))
    bad = _pbh_fail(A, B2, unstable, rtol, "ctrb")
    if bad:
        raise ValueError(f"(A, B2) is not stabilisable: uncontrollable eigenvalue {bad[0]:.6g}")
    bad = _pbh_fail(A, C2, unstable, rtol, "obsv")
    if bad:
        raise ValueError(f"(C2, A) is not detectable: unobservable eigenvalue {bad[0]:.6g}")
    on_axis = lambda lam: np.abs(lam.real) <= axis_tol * (1 + np.abs(lam))
    D12p = np.linalg.pinv(D12)
    At = A - B2 @ D12p @ C1
    Ct = (np.eye(D12.shape[0]) - D12 @ D12p) @ C1
    bad = _pbh_fail(At, Ct, on_axis, rtol, "obsv")
    if bad:
        raise ValueError(
            f"assumption (A3) fails: P12 = (A, B2, C1, D12) has an invariant zero on the "
            f"imaginary axis at {bad[0]:.6g}"
        )
    D21p = np.linalg.pinv(D21)
    At = A - B1 @ D21p @ C2
    Bt = B1 @ (np.eye(D21.shape[1]) - D21p @ D21)
    bad = _pbh_fail(At, Bt, on_axis, rtol, "ctrb")
    if bad:
        raise ValueError(
            f"assumption (A4) fails: P21 = (A, B1, C2, D21) has an invariant zero on the "
            f"imaginary axis at {bad[0]:.6g}"
        )
    return True


def hinf_hamiltonians(P: control.StateSpace, nmeas: int, ncon: int,
                      gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """Hamiltonian matrices ``H_X`` and ``J_Y`` of the H-infinity problem at ``gamma``.

    General (non-normalised, ``D11 != 0`` allowed) form of Glover & Doyle
    (1988), cf. Appendix i (Fig. i.1)::

        R   = D1.^T D1. - diag(gamma^2 I, 0),    D1. = [D11 D12]
        H_X = [A 0; -C1^T C1  -A^T] - [B; -C1^T D1.] R^-1 [D1.^T C1  B^T]
        Rt  = D.1 D.1^T - diag(gamma^2 I, 0),    D.1 = [D11; D21]
        J_Y = [A^T 0; -B1 B1^T  -A] - [C^T; -B1 D.1^T] Rt^-1 [D.1 B1^T  C]

    These are invariant under the input/output normalisations that SB10AD
    applies (orthogonal on w and z, nonsingular on u and y), so ``Ric(H_X)``
    and ``Ric(J_Y)`` are the ``X_inf``, ``Y_inf`` of the normalised problem.
    ``D22`` does not enter.  With ``D11 = 0``, ``D12^T D12 = I`` ``H_X``
    is the Hamiltonian of Fig. i.1 (:func:`cfs_support.fullinfo.fi_hamiltonian`)
    and ``J_Y`` is ``-Pi H Pi`` of Fig. i.3 (``Pi = [0 I; I 0]``).

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (eq. 6.1); not validated here (see :func:`hinf_riccati`).
    nmeas, ncon : int
        Number of measurements (last outputs) and controls (last inputs).
    gamma : float
        Level.

    Returns
    -------
    H_X, J_Y : ndarray, shape (2n, 2n)

    Raises
    ------
    ValueError
        ``R`` or ``Rt`` has the wrong inertia (gamma too small for ``D11``:
        ``gamma <= ||(I - D12 D12^+) D11||`` or ``<= ||D11 (I - D21^+ D21)||``,
        tested in this blockwise form so that it holds for any size of gamma
        relative to ``D12``, ``D21``), or ``D12``/``D21`` is rank deficient.
    """
    gamma = check_gamma(gamma)
    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition_plant(P, nmeas, ncon)
    n = A.shape[0]
    m1, m2 = B1.shape[1], B2.shape[1]
    p1, p2 = C1.shape[0], C2.shape[0]
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    D1d = np.hstack([D11, D12])
    R = D1d.T @ D1d - scipy.linalg.block_diag(gamma ** 2 * np.eye(m1), np.zeros((m2, m2)))
    Dd1 = np.vstack([D11, D21])
    Rt = Dd1 @ Dd1.T - scipy.linalg.block_diag(gamma ** 2 * np.eye(p1), np.zeros((p2, p2)))
    # Inertia of R (m1 negative, m2 positive eigenvalues) and of Rt, tested blockwise so that it
    # holds for any size of gamma against D12, D21: D12 full column rank and
    # gamma > ||(I - D12 D12^+) D11||  (and the dual) -- the D11 condition of Glover & Doyle.
    for D, Dx, nm, side in ((D12, D11, "R = D1.'D1. - diag(gamma^2 I, 0)", "col"),
                            (D21.T, D11.T, "Rt = D.1 D.1' - diag(gamma^2 I, 0)", "row")):
        U, sv, _ = np.linalg.svd(D, full_matrices=False)
        if sv.size == 0 or sv[-1] <= 1e-12 * sv[0]:
            what = "D12 is not of full column rank" if side == "col" else "D21 is not of full row rank"
            raise ValueError(f"{nm} is singular at gamma={gamma:.6g}: {what}")
        bound = float(np.linalg.norm(Dx - U @ (U.T @ Dx), 2)) if Dx.size else 0.0
        if gamma <= bound * (1 + 1e-12):
            dname = "||(I - D12 D12^+) D11||" if side == "col" else "||D11 (I - D21^+ D21)||"
            raise ValueError(f"{nm} has the wrong inertia at gamma={gamma:.6g} (gamma <= {dname} = "
                             f"{bound:.6g}): gamma too small for D11")
    H = np.block([[A, np.zeros((n, n))], [-C1.T @ C1, -A.T]]) - np.vstack([B, -C1.T @ D1d]) @ \
        np.linalg.solve(R, np.hstack([D1d.T @ C1, B.T]))
    J = np.block([[A.T, np.zeros((n, n))], [-B1 @ B1.T, -A]]) - np.vstack([C.T, -B1 @ Dd1.T]) @ \
        np.linalg.solve(Rt, np.hstack([Dd1 @ B1.T, C]))
    return H, J


@dataclass
class RiccatiResult:
    """``X_inf``, ``Y_inf`` and the coupling indicator at one ``gamma`` (6.5.3).

    Attributes
    ----------
    gamma : float
        The level.
    X, Y : ndarray or None
        ``X_inf``, ``Y_inf`` (None where the Hamiltonian is not in dom(Ric)).
    H_X, J_Y : ndarray
        The Hamiltonians (NaN if ``R``/``Rt`` has the wrong inertia).
    rho : float
        ``rho(X Y)/gamma^2`` (see module notes).
    rho_raw : float
        ``rho(X Y)``.
    feasible : bool
        Both Hamiltonians are in dom(Ric), ``X, Y >= 0`` and
        ``rho(XY) < gamma^2``.
    reason : str
        Which test failed ("" if feasible).
    """

    gamma: float
    X: np.ndarray | None
    Y: np.ndarray | None
    H_X: np.ndarray
    J_Y: np.ndarray
    rho: float
    rho_raw: float
    feasible: bool
    reason: str = ""


def _riccati_scaled(S: PlantScaling, gamma: float, psd_tol: float) -> RiccatiResult:
    """Riccati tests of the scaled plant ``S.P`` at the level ``S.gain * gamma``; results for ``P``."""
    gs = S.gain * gamma
    nmeas, ncon, Ps = S.nmeas, S.ncon, S.P
    X = Y = None
    rho = rho_raw = np.inf
    reason = ""
    try:
        H, J = hinf_hamiltonians(Ps, nmeas, ncon, gs)
    except ValueError as exc:
        n = Ps.nstates
        msg = str(exc).replace(f"gamma={gs:.6g}", f"gamma={gamma:.6g}")
        return RiccatiResult(gamma=float(gamma), X=None, Y=None, H_X=np.full((2 * n,) * 2, np.nan),
                             J_Y=np.full((2 * n,) * 2, np.nan), rho=np.inf, rho_raw=np.inf,
                             feasible=False, reason=msg)
    try:
        X = riccati_from_hamiltonian(H, what="X_inf (H_X) Hamiltonian")
        Y = riccati_from_hamiltonian(J, what="Y_inf (J_Y) Hamiltonian")
    except ValueError as exc:
        reason = f"{exc}: gamma too small"
    if X is not None and Y is not None:
        okx, minx = psd_test(X, psd_tol)
        oky, miny = psd_test(Y, psd_tol)
        if not okx:
            reason = f"X_inf is not positive semidefinite (min eig {minx:.3g}, balanced): gamma too small"
        elif not oky:
            reason = f"Y_inf is not positive semidefinite (min eig {miny:.3g}, balanced): gamma too small"
        rho_raw = float(np.max(np.abs(np.linalg.eigvals(X @ Y))))
        rho = rho_raw / gs ** 2
        rho_raw = rho * gamma ** 2
        if not reason and rho >= 1.0:
            reason = f"coupling condition fails: rho(X_inf Y_inf)/gamma^2 = {rho:.4g} >= 1"
        X, Y = S.X_original(X), S.Y_original(Y)
    return RiccatiResult(gamma=float(gamma), X=X, Y=Y, H_X=S.H_original(H), J_Y=S.J_original(J), rho=float(rho),
                         rho_raw=float(rho_raw), feasible=not reason, reason=reason)


def hinf_riccati(P: control.StateSpace, nmeas: int, ncon: int, gamma: float,
                 psd_tol: float = 1e-8, *, balance: bool = True) -> RiccatiResult:
    """Solve the two H-infinity Riccati equations at ``gamma`` from their Hamiltonians.

    ``X_inf = Ric(H_X)``, ``Y_inf = Ric(J_Y)`` by the ordered real Schur
    kernel :func:`cfs_support.riccati.riccati_from_hamiltonian`, see
    :func:`hinf_hamiltonians`; then the three conditions of 6.5.3: both
    solutions exist, ``X_inf, Y_inf >= 0`` (:func:`cfs_support.riccati.psd_test`)
    and ``rho(X_inf Y_inf) < gamma^2``.  With ``balance=True`` (default) the
    tests run on the plant rescaled by :func:`balance_plant` (at the
    corresponding level), so that they do not depend on the units of the
    problem; ``X``, ``Y``, ``H_X``, ``J_Y`` are returned for ``P``.  Does not
    raise on infeasibility: returns ``feasible=False`` with the reason.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (eq. 6.1).
    nmeas, ncon : int
        Number of measurements (last outputs) and controls (last inputs).
    gamma : float
        Level.
    psd_tol : float
        Relative tolerance of the ``X_inf, Y_inf >= 0`` tests (on the
        balanced solutions).
    balance : bool
        Rescale the plant first (:func:`balance_plant`).

    Returns
    -------
    RiccatiResult

    Raises
    ------
    ValueError, TypeError
        Bad plant, channel counts, gamma or tolerance.
    """
    nmeas, ncon = _validate_plant(P, nmeas, ncon)
    gamma = check_gamma(gamma)
    psd_tol = check_positive(psd_tol, "psd_tol", inclusive=True)
    S = balance_plant(P, nmeas, ncon) if balance else _identity_scaling(P, nmeas, ncon)
    return _riccati_scaled(S, gamma, psd_tol)


@dataclass
class HinfResult:
    """Result of :func:`hinfsyn_checked`.

    Attributes
    ----------
    K : control.StateSpace
        Controller (``u = K y``, positive feedback as in ``F_l(P, K)``).
    CL : control.StateSpace
        Closed loop ``F_l(P, K)`` from w to z.
    gamma : float
        Gamma at which ``K`` was computed.
    gamma_opt : float or None
        Optimal gamma from :func:`hinf_gamma_opt` (None if a fixed gamma was
        requested).
    rho : float
        ``rho(X_inf Y_inf)/gamma^2`` at ``gamma`` (6.5.3; rule of thumb <= 0.45).
    rho_raw : float
        ``rho(X_inf Y_inf)``.
    X, Y : ndarray
        ``X_inf``, ``Y_inf`` from the Hamiltonians.
    H_X, J_Y : ndarray
        The Hamiltonians.
    clnorm : float
        H-infinity norm of ``CL`` (SLICOT AB13DD; ``inf`` if ``CL`` is
        unstable), the check that ``clnorm <= gamma``.
    rcond : ndarray
        SB10AD's reciprocal condition numbers (of the balanced problem).
    achieved_ok : bool
        The achieved-norm check of :func:`hinfsyn_checked` passed (else a
        :class:`HinfAccuracyWarning` was issued).
    scaling : PlantScaling or None
        The rescaling of the gamma search and the Riccati tests
        (:func:`balance_plant`).
    controller_from_balanced : bool
        ``K`` was computed by SB10AD from the balanced plant (because the
        controller from the original data failed the achieved-norm check or
        SB10AD failed on it).
    """

    K: control.StateSpace
    CL: control.StateSpace
    gamma: float
    gamma_opt: float | None
    rho: float
    rho_raw: float
    X: np.ndarray
    Y: np.ndarray
    H_X: np.ndarray
    J_Y: np.ndarray
    clnorm: float
    rcond: np.ndarray
    achieved_ok: bool = True
    scaling: PlantScaling | None = None
    controller_from_balanced: bool = True


def sb10ad_synthesis(P: control.StateSpace, nmeas: int, ncon: int, gamma: float, job: int = 4,
                     gtol: float = 0.0) -> tuple[float, control.StateSpace, control.StateSpace, np.ndarray]:
    """H-infinity controller from SLICOT SB10AD (slycot) at level ``gamma``, errors as ``ValueError``.

    The [DGK] central controller of eq. (6.3)'s sub-optimal problem
    (``job=4``: exactly at ``gamma``; SB10AD's own gamma search with
    ``job=1..3``), without the checks of :func:`hinfsyn_checked`.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (eq. 6.1).
    nmeas, ncon : int
        Number of measurements (last outputs) and controls (last inputs).
    gamma : float
        Level (the starting value for ``job < 4``).
    job : int
        SB10AD ``JOB``.
    gtol : float
        SB10AD's gamma tolerance (``job < 4``).

    Returns
    -------
    gamma : float
        Level of the controller.
    K : control.StateSpace
        Controller, ``u = K y``.
    CL : control.StateSpace
        Closed loop ``F_l(P, K)``.
    rcond : ndarray
        SB10AD's reciprocal condition numbers.

    Raises
    ------
    ValueError
        SB10AD fails (the message names gamma and SLICOT's reason).
    """
    from slycot import sb10ad
    from slycot.exceptions import SlycotError

    n, m, p = P.nstates, P.ninputs, P.noutputs
    try:
        out = sb10ad(n, m, p, ncon, nmeas, gamma, np.asarray(P.A, float), np.asarray(P.B, float),
                     np.asarray(P.C, float), np.asarray(P.D, float), job=job, gtol=gtol)
    except (SlycotError, ArithmeticError, ValueError) as exc:
        raise ValueError(f"SLICOT SB10AD failed at gamma={gamma:.6g}: {exc}") from exc
    gam, Ak, Bk, Ck, Dk, Ac, Bc, Cc, Dc, rcond = out
    return (float(gam), control.StateSpace(Ak, Bk, Ck, Dk), control.StateSpace(Ac, Bc, Cc, Dc),
            np.asarray(rcond))


def hinf_norm(sys: control.StateSpace) -> float:
    """H-infinity norm ``||G||_inf`` (SLICOT AB13DD through :func:`control.system_norm`).

    Falls back to the peak of the largest singular value on a
    ``logspace(-3, 4, 2000)`` grid if slycot is unavailable.

    Parameters
    ----------
    sys : control.StateSpace
        Stable continuous-time system.

    Returns
    -------
    float
    """
    try:
        return float(control.system_norm(sys, p="inf", print_warning=False))
    except Exception:  # pragma: no cover - slycot unavailable
        w = np.logspace(-3, 4, 2000)
        H = sys(1j * w)
        return float(np.max([np.linalg.norm(H[:, :, k], 2) for k in range(len(w))]))


def _gamma_opt_scaled(S: PlantScaling, rtol: float, gamma_max: float | None,
                      psd_tol: float = 1e-8) -> tuple[float, RiccatiResult]:
    """Bisection of :func:`hinf_gamma_opt` on the scaled plant.

    The search runs on the level ``g_s`` of ``S.P`` (start 1, the level the
    scaling aims at; bounds ``[1e-8, 1e8]`` or ``S.gain * gamma_max``) and
    reports ``g_s / S.gain`` (exact: the gain is a power of two).
    """
    gain = S.gain
    gs_max = 1e8 if gamma_max is None else gamma_max * gain

    def ric(gs):
        return _riccati_scaled(S, gs / gain, psd_tol)

    lo = 0.0
    hi = 1.0
    ric_hi = ric(hi)
    while not ric_hi.feasible:
        lo = hi
        hi *= 4.0
        if hi > gs_max:
            lim = gs_max / gain
            raise ValueError(f"no admissible gamma below {lim:g}: {ric_hi.reason}")
        ric_hi = ric(hi)
    if lo == 0.0:
        # shrink from above
        g = hi
        while g > 1e-8:
            r = ric(g / 4.0)
            if not r.feasible:
                lo = g / 4.0
                break
            g /= 4.0
            hi, ric_hi = g, r
    while hi - lo > rtol * hi:
        mid = np.sqrt(lo * hi) if lo > 0 else 0.5 * hi
        r = ric(mid)
        if r.feasible:
            hi, ric_hi = mid, r
        else:
            lo = mid
    return float(hi / gain), ric_hi


def hinf_gamma_opt(P: control.StateSpace, nmeas: int, ncon: int, rtol: float = 1e-3,
                   gamma_max: float | None = None, _checked: bool = False, *,
                   balance: bool = True) -> tuple[float, RiccatiResult]:
    """Optimal H-infinity level by bisection on the Riccati tests of :func:`hinf_riccati`.

    gamma is admissible iff ``R``, ``Rt`` have the right inertia (D11
    condition), both Hamiltonians are in dom(Ric) with ``X_inf, Y_inf >= 0``,
    and ``rho(X_inf Y_inf) < gamma^2``; the admissible set is
    ``(gamma_opt, inf)``.  Written here instead of using SB10AD's own search
    (``job=3``, what :func:`control.hinfsyn` calls) because that estimate was
    found unreliable: on a 2-state test problem it returned 0.26, 0.54 or
    0.64 depending on the initial gamma, while the true optimum is ~0.85
    (SB10AD ``job=4`` itself rejects gamma = 0.8).  The tests run on the
    plant rescaled once by :func:`balance_plant` (``balance=True``), so
    the result does not depend on the units of states, controls and
    measurements; the bisection points are the same in any units.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (eq. 6.1).
    nmeas, ncon : int
        Number of measurements (last outputs) and controls (last inputs).
    rtol : float
        Relative width of the final bracket, in (0, 1).
    gamma_max : float, optional
        Give up above this level (default: ``1e8`` times the level the
        scaling aims at, i.e. ``1e8 / PlantScaling.gain``).
    _checked : bool
        Internal: the plant was validated by the caller.
    balance : bool
        Rescale the plant first (:func:`balance_plant`).

    Returns
    -------
    gamma : float
        Smallest admissible gamma found (within ``rtol``; admissible).
    ric : RiccatiResult
        Riccati solutions at that gamma.

    Raises
    ------
    ValueError
        No admissible gamma below ``gamma_max`` (with the last reason).
    TypeError
        Non-numeric ``rtol`` or ``gamma_max``.
    """
    nmeas, ncon = _validate_plant(P, nmeas, ncon)
    rtol = check_positive(rtol, "rtol")
    if rtol >= 1:
        raise ValueError(f"rtol must be in (0, 1), got {rtol!r}")
    if gamma_max is not None:
        gamma_max = check_gamma(gamma_max, "gamma_max")
    S = balance_plant(P, nmeas, ncon) if balance else _identity_scaling(P, nmeas, ncon)
    return _gamma_opt_scaled(S, rtol, gamma_max)


#: Relative tolerance of the achieved-norm check of :func:`hinfsyn_checked`:
#: ``||F_l(P, K)||_inf <= gamma (1 + NORM_RTOL)`` and, at the optimum,
#: ``>= gamma_opt (1 - gamma_tol) (1 - NORM_RTOL)``.  AB13DD computes the norm
#: to a relative accuracy of 1e-6 (:func:`hinf_norm`), hence 1e-5.
NORM_RTOL = 1e-5


def hinfsyn_checked(P: control.StateSpace, nmeas: int, ncon: int, gamma: float | None = None, *,
                    gamma_factor: float = 1.0, rho_max: float | None = None, gamma_tol: float = 1e-4,
                    check: bool = True, balance: bool = True) -> HinfResult:
    """H-infinity synthesis (eq. 6.3) with the assumptions checked first and the result checked last.

    The plant is rescaled once by :func:`balance_plant` (``balance=True``):
    the gamma search, the Riccati tests and SB10AD run on the balanced plant,
    and the controller is transformed back, so the result does not depend on
    the units of the states, controls and measurements (6.5.3: "The problem
    may be scaled so that gamma ~ 1").  What is returned is then checked
    independently: the closed loop ``F_l(P, K)`` is formed from the
    *original* plant and the returned controller
    (:func:`cfs_support.lft.lft_lower`), its stability tested and its norm
    computed (:func:`hinf_norm`, SLICOT AB13DD).  SB10AD is run on the
    original data first and its controller kept if it passes this check
    (state balancing can make SB10AD's own computations worse on plants
    whose realization is already well scaled, and the controller's
    realization then stays in the user's coordinates); otherwise the
    controller from the balanced data is used.  A norm above
    ``gamma (1 + NORM_RTOL)`` or an unstable loop, or (gamma search) a norm
    below ``gamma_opt (1 - gamma_tol)(1 - NORM_RTOL)`` -- impossible if
    ``gamma_opt`` were right -- issues a :class:`HinfAccuracyWarning` and
    sets ``HinfResult.achieved_ok = False``.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant ``[z; y] = P [w; u]`` (eq. 6.1).
    nmeas, ncon : int
        Number of measurements (last outputs) and controls (last inputs).
    gamma : float, optional
        Fixed gamma: synthesise a sub-optimal controller at exactly this
        value (SB10AD ``job=4``); raises ``ValueError`` if it is infeasible.
        If omitted the optimal gamma is found by :func:`hinf_gamma_opt`
        (bisection on our Riccati tests, relative tolerance ``gamma_tol``).
    gamma_factor : float
        With ``gamma=None``: use ``gamma_factor * gamma_opt`` (>= 1) --
        a slightly sub-optimal controller (6.5.3).
    rho_max : float, optional
        With ``gamma=None``: increase gamma from ``gamma_factor*gamma_opt``
        until ``rho(X_inf Y_inf)/gamma^2 <= rho_max`` (thesis rule of thumb
        0.45), by bisection on gamma.  In (0, 1).
    gamma_tol : float
        Relative tolerance of the bisections, in (0, 1).
    check : bool
        Run :func:`check_hinf_assumptions` first (default True).
    balance : bool
        Rescale the plant first (:func:`balance_plant`, default True).

    Returns
    -------
    HinfResult

    Raises
    ------
    TypeError
        A non-numeric gamma, gamma_factor, rho_max or gamma_tol (e.g. ``"2"``).
    ValueError
        Failed assumption (names D12/D21 and the rank, or the eigenvalue),
        infeasible fixed gamma (names the failing Riccati/coupling condition),
        NaN/negative/out-of-range gamma-like arguments.

    Warns
    -----
    HinfAccuracyWarning
        The achieved closed-loop norm contradicts the reported gamma or
        gamma_opt (see above).
    """
    nmeas, ncon = _validate_plant(P, nmeas, ncon)
    if gamma is not None:
        gamma = check_gamma(gamma)
    gamma_factor = check_positive(gamma_factor, "gamma_factor", minimum=1.0, inclusive=True)
    gamma_tol = check_positive(gamma_tol, "gamma_tol")
    if gamma_tol >= 1:
        raise ValueError(f"gamma_tol must be in (0, 1), got {gamma_tol!r}")
    if rho_max is not None:
        rho_max = check_positive(rho_max, "rho_max")
        if rho_max >= 1:
            raise ValueError(f"rho_max must be in (0, 1), got {rho_max!r}")
    if check:
        check_hinf_assumptions(P, nmeas, ncon)
    P = _plain(P)
    S = balance_plant(P, nmeas, ncon) if balance else _identity_scaling(P, nmeas, ncon)
    psd_tol = 1e-8
    gamma_opt = None
    if gamma is not None:
        ric = _riccati_scaled(S, gamma, psd_tol)
        if not ric.feasible:
            raise ValueError(f"gamma={gamma:.6g} is infeasible: {ric.reason}")
        g_use = float(gamma)
    else:
        gamma_opt, ric = _gamma_opt_scaled(S, gamma_tol, None, psd_tol)
        g_use = gamma_opt
        if gamma_factor > 1.0:
            g_use = gamma_opt * gamma_factor
            ric = _riccati_scaled(S, g_use, psd_tol)
        if rho_max is not None and ric.rho > rho_max:
            lo, hi = g_use, g_use
            ric_hi = ric
            while ric_hi.rho > rho_max:
                lo, hi = hi, hi * 2.0
                ric_hi = _riccati_scaled(S, hi, psd_tol)
                if hi > 1e8 * gamma_opt:
                    raise ValueError(f"rho <= {rho_max} not reachable by increasing gamma")
            while (hi - lo) > gamma_tol * hi:
                mid = 0.5 * (lo + hi)
                r = _riccati_scaled(S, mid, psd_tol)
                if r.feasible and r.rho <= rho_max:
                    hi, ric_hi = mid, r
                else:
                    lo = mid
            g_use, ric = hi, ric_hi
    # SB10AD's own tests are slightly stricter in floating point right at the
    # optimum: back off geometrically (fixed gamma: no back-off, clear error).
    # The controller is computed by SB10AD from the original data first (its
    # realization is in the user's coordinates) and kept if the independent
    # achieved-norm check below passes; otherwise from the balanced data.
    plants = [S] if not balance else [_identity_scaling(P, nmeas, ncon), S]

    def controllers():
        for Sc in plants:
            try:
                _, K_s, _, rc = sb10ad_synthesis(Sc.P, nmeas, ncon, Sc.gain * g_use, job=4)
            except ValueError as exc:
                errors.append(str(exc).replace(f"gamma={Sc.gain * g_use:.6g}", f"gamma={g_use:.6g}"))
                continue
            yield Sc, K_s, np.asarray(rc)

    k = 0
    while True:
        errors = []
        gen = controllers()
        first = next(gen, None)
        if first is not None:
            break
        if gamma is not None or k >= 20:
            raise ValueError(errors[0])
        g_use *= 1.0 + max(gamma_tol, 1e-6) * 2 ** k
        ric = _riccati_scaled(S, g_use, psd_tol)
        k += 1
    checked = []
    for Sc, K_s, rc in itertools.chain([first], gen):
        K = Sc.controller(K_s)
        CL = lft_lower(P, K)
        stable = CL.nstates == 0 or float(np.max(np.linalg.eigvals(np.asarray(CL.A)).real)) < 0
        clnorm = hinf_norm(CL) if stable else np.inf
        problems = []
        if not stable:
            problems.append("the closed loop F_l(P, K) is unstable")
        elif clnorm > g_use * (1 + NORM_RTOL):
            problems.append(f"||F_l(P, K)||_inf = {clnorm:.6g} exceeds gamma = {g_use:.6g} "
                            f"(by {clnorm / g_use - 1:.2e}, tolerance {NORM_RTOL:g})")
        if gamma_opt is not None and stable and clnorm < gamma_opt * (1 - gamma_tol) * (1 - NORM_RTOL):
            problems.append(f"||F_l(P, K)||_inf = {clnorm:.6g} is below the reported gamma_opt = "
                            f"{gamma_opt:.6g}: gamma_opt is not a lower bound")
        checked.append((problems, clnorm, K, CL, rc, balance and Sc is S))
        if not problems:
            break
    problems, clnorm, K, CL, rcond, from_balanced = min(checked, key=lambda c: (len(c[0]), c[1]))
    if problems:
        warnings.warn("hinfsyn_checked: " + "; ".join(problems), HinfAccuracyWarning, stacklevel=2)
    return HinfResult(K=K, CL=CL, gamma=float(g_use), gamma_opt=gamma_opt, rho=ric.rho,
                      rho_raw=ric.rho_raw, X=ric.X, Y=ric.Y, H_X=ric.H_X, J_Y=ric.J_Y,
                      clnorm=clnorm, rcond=rcond, achieved_ok=not problems, scaling=S,
                      controller_from_balanced=from_balanced)
