"""Appendix i: the variational ("incomplete") derivation of the H-infinity controller.

Computational helpers for the notebook ``A_full_information``; they take the
appendix's equations literally and compare them with the complete solution
of Doyle, Glover, Khargonekar & Francis [DGK] (:mod:`cfs_support.hinf`,
SLICOT SB10AD).

Contents, in the order of the appendix:

* :func:`appendix_plant` -- a small spring-damper-mass generalized plant
  (eq. i.1) that meets the appendix's assumptions ``D11 = D22 = 0``,
  ``D12^T D12 = I``, ``D21 D21^T = I``; :func:`appendix_partition` checks
  those assumptions on any plant.
* Full information (i.2, Fig. i.1, eq. i.11): :func:`full_information_matrices`
  (the appendix's assumptions), :func:`fi_hamiltonian` (the Hamiltonian of
  Fig. i.1, solved by the package's one Riccati kernel
  :func:`cfs_support.riccati.riccati_from_hamiltonian`), :func:`fi_riccati_scipy`
  (independent solution of (i.11) by scipy's extended-pencil solver),
  :func:`fi_riccati_residual`, :func:`fi_gamma_scan` and
  :func:`fi_gamma_bound` (how ``X_inf`` behaves as gamma decreases).
* Output estimation (i.3, Fig. i.3, eqs. i.18-i.21):
  :func:`oe_hamiltonian`, :func:`oe_riccati`, :func:`oe_gamma_bound`,
  :func:`i21_residual`, :func:`i21_missing_term`,
  :func:`i21_variational_solution` (eq. i.21 solved as derived, without the
  missing term) and :func:`observer_gain_i18`.
* The compensator (i.12-i.13, i.4): :func:`appendix_compensator`,
  :func:`central_controller` (with or without the coupling matrix
  ``Z_inf = (I - gamma^-2 Y_inf X_inf)^-1``) and :func:`closed_loop_norm`.

Scaling of gamma
----------------
The appendix works at ``gamma = 1`` (cost ``||z||^2 - ||w||^2``, eq. i.2).
A level ``gamma`` is reduced to that case by ``C1 -> C1/gamma`` and
``u -> gamma u`` (so ``B2 -> gamma B2`` and ``D12`` stays orthonormal); in
that scaling the appendix's ``X_inf`` is ``X/gamma^2``, where ``X`` is the
[DGK] ``X_inf`` (what :func:`fi_hamiltonian` and
:func:`cfs_support.hinf.hinf_riccati` give), while ``Y`` is unchanged.
Functions here take the [DGK] ``X`` and ``gamma`` and apply the scaling
internally; the docstrings say where.

The appendix's ``Y_inf`` is not [DGK]'s
---------------------------------------
The appendix sets up the estimator in the error coordinates ``e`` with
``lambda = Y_tmp e`` (Fig. i.2), so its Riccati equation (i.21, with the
missing term restored) is the *primal* equation

    0 = C1^T C1/gamma^2 - C2^T C2 + W F + F^T W + W B1 P B1^T W,
    F = A - B1 D21^T C2,   P = I - D21^T D21,

whose solution ``W`` related to [DGK]'s (dual) ``Y_inf`` is
``W = Y_inf^-1``: multiply the [DGK] equation
``F Y + Y F^T + Y (C1^T C1/gamma^2 - C2^T C2) Y + B1 P B1^T = 0`` by
``Y^-1`` on both sides.  The Hamiltonian of Fig. i.3 is ``-Pi J_Y Pi`` with
``Pi = [0 I; I 0]`` and ``J_Y`` the [DGK] Hamiltonian, so ``Y_inf`` spans its
*anti-stable* invariant subspace as ``[Y_inf; I]`` (the ``(Y; I)`` form of
Fig. i.2).  With this identification the observer gain (i.18),
``H = -Y_tmp^-1 [C2^T + W B1 D21^T]``, ``Y_tmp = W - X/gamma^2``, is exactly
[DGK]'s ``Z_inf L_inf``.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.linalg as sla
import control

from tqdm import tqdm

from .assembly import sdm_chain
from .hinf import check_gamma, hinf_riccati
from .lft import lft_lower
from .riccati import GRAPH_COND, invariant_subspace, psd_test, subspace_graph
from .validation import as_finite_matrix

__all__ = [
    "AppendixPlant",
    "appendix_plant",
    "appendix_partition",
    "full_information_matrices",
    "fi_hamiltonian",
    "fi_riccati_scipy",
    "fi_riccati_slicot",
    "fi_riccati_residual",
    "FIScan",
    "fi_gamma_scan",
    "fi_gamma_bound",
    "fi_state_feedback_norm",
    "oe_hamiltonian",
    "OEResult",
    "oe_riccati",
    "oe_gamma_bound",
    "i21_residual",
    "i21_missing_term",
    "i21_variational_solution",
    "observer_gain_i18",
    "appendix_compensator",
    "central_controller",
    "closed_loop_norm",
    "CompensatorSweep",
    "compensator_sweep",
]


# ---------------------------------------------------------------------------
# The plant (eq. i.1)
# ---------------------------------------------------------------------------
@dataclass
class AppendixPlant:
    """Generalized plant of eq. (i.1) in the appendix's normalised form.

    Attributes
    ----------
    P : control.StateSpace
        ``[z; y] = P [w; u]``; inputs ``(w_1..w_m1, u)``, outputs
        ``(z_1..z_p1, y)``.
    A, B1, B2, C1, C2, D12, D21 : ndarray
        The partition of eq. (i.1) (``D11 = D22 = 0``).
    """

    P: control.StateSpace
    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D12: np.ndarray
    D21: np.ndarray


def appendix_plant(m: Sequence[float], d: Sequence[float], k: Sequence[float], disturbance_mass: int = 0,
                   actuator_mass: int = -1, performance_mass: int = -1, sensor_mass: int = -1,
                   disturbance_gain: float = 1.0, noise_level: float = 1.0,
                   performance_gain: float = 1.0) -> AppendixPlant:
    """Spring-damper-mass generalized plant meeting the assumptions of Appendix i.

    The structure is the grounded chain :func:`cfs_support.assembly.sdm_chain`
    (eq. 4.2), state ``(x_1..x_n, v_1..v_n)``.  Exogenous inputs
    ``w = (w_d, w_n)``: a disturbance force ``disturbance_gain * w_d`` at
    ``disturbance_mass`` and sensor noise ``noise_level * w_n``.  Control: a
    force ``u`` at ``actuator_mass``.  Errors
    ``z = (performance_gain * x_p, u)`` (displacement of
    ``performance_mass``, control effort); measurement: displacement of
    ``sensor_mass`` plus noise.  The measurement is divided by
    ``noise_level`` so that ``D21 = [0 1]``; hence ``D11 = 0``, ``D22 = 0``,
    ``D12^T [C1 D12] = [0 I]``, ``D21 [B1^T D21^T] = [0 I]`` -- the
    simplifying assumptions of eq. (i.1) (and of [DGK]).

    Parameters
    ----------
    m, d, k : sequence of float
        Chain parameters (see :func:`cfs_support.assembly.sdm_chain`).
    disturbance_mass, actuator_mass, performance_mass, sensor_mass : int
        Mass indices (negative indices count from the end).
    disturbance_gain, noise_level, performance_gain : float
        Positive weights.

    Returns
    -------
    AppendixPlant

    Raises
    ------
    ValueError
        Non-positive weight or a mass index out of range.
    """
    G = sdm_chain(m, d, k, outputs=("displacement",))
    A = np.asarray(G.A, float)
    Bf = np.asarray(G.B, float)
    Cx = np.asarray(G.C, float)
    nm = Bf.shape[1]
    idx = {}
    for name, v in (("disturbance_mass", disturbance_mass), ("actuator_mass", actuator_mass),
                    ("performance_mass", performance_mass), ("sensor_mass", sensor_mass)):
        if int(v) != v or not -nm <= v < nm:
            raise ValueError(f"{name}={v!r} is not a mass index of a {nm}-mass chain")
        idx[name] = int(v) % nm
    for name, v in (("disturbance_gain", disturbance_gain), ("noise_level", noise_level),
                    ("performance_gain", performance_gain)):
        if not np.isfinite(v) or v <= 0:
            raise ValueError(f"{name} must be positive and finite, got {v!r}")
    n = A.shape[0]
    B1 = np.hstack([disturbance_gain * Bf[:, [idx["disturbance_mass"]]], np.zeros((n, 1))])
    B2 = Bf[:, [idx["actuator_mass"]]]
    C1 = np.vstack([performance_gain * Cx[[idx["performance_mass"]]], np.zeros((1, n))])
    D12 = np.array([[0.0], [1.0]])
    C2 = Cx[[idx["sensor_mass"]]] / noise_level
    D21 = np.array([[0.0, 1.0]])
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    D = np.block([[np.zeros((2, 2)), D12], [D21, np.zeros((1, 1))]])
    P = control.StateSpace(A, B, C, D, inputs=["w_d", "w_n", "u"], outputs=["z_x", "z_u", "y"])
    return AppendixPlant(P=P, A=A, B1=B1, B2=B2, C1=C1, C2=C2, D12=D12, D21=D21)


def appendix_partition(P: control.StateSpace, nmeas: int, ncon: int, atol: float = 1e-10) -> tuple[np.ndarray, ...]:
    """Partition ``P`` as in eq. (i.1) and check the appendix's assumptions.

    Parameters
    ----------
    P : control.StateSpace
        Continuous-time generalized plant, measurements and controls last.
    nmeas, ncon : int
    atol : float
        Absolute tolerance of the identity checks.

    Returns
    -------
    A, B1, B2, C1, C2, D12, D21 : ndarray

    Raises
    ------
    TypeError
        ``P`` is not a StateSpace.
    ValueError
        ``D11 != 0``, ``D22 != 0``, ``D12^T D12 != I`` or
        ``D21 D21^T != I`` (named), or bad channel counts.
    """
    if not isinstance(P, control.StateSpace):
        raise TypeError(f"P must be a control.StateSpace, got {type(P).__name__}")
    for v, nm in ((nmeas, "nmeas"), (ncon, "ncon")):
        if int(v) != v or v < 1:
            raise ValueError(f"{nm} must be a positive integer, got {v!r}")
    nmeas, ncon = int(nmeas), int(ncon)
    m1, p1 = P.ninputs - ncon, P.noutputs - nmeas
    if m1 < 1 or p1 < 1:
        raise ValueError(f"P has {P.ninputs} inputs/{P.noutputs} outputs: too few for "
                         f"ncon={ncon}, nmeas={nmeas}")
    A = as_finite_matrix(np.asarray(P.A, float), "P.A")
    B = as_finite_matrix(np.asarray(P.B, float), "P.B")
    C = as_finite_matrix(np.asarray(P.C, float), "P.C")
    D = as_finite_matrix(np.asarray(P.D, float), "P.D")
    B1, B2, C1, C2 = B[:, :m1], B[:, m1:], C[:p1], C[p1:]
    D11, D12, D21, D22 = D[:p1, :m1], D[:p1, m1:], D[p1:, :m1], D[p1:, m1:]
    if np.abs(D11).max() > atol:
        raise ValueError("Appendix i assumes D11 = 0 (eq. i.1); this plant has D11 != 0")
    if np.abs(D22).max() > atol:
        raise ValueError("Appendix i assumes D22 = 0 (eq. i.1); this plant has D22 != 0")
    if not np.allclose(D12.T @ D12, np.eye(ncon), atol=atol, rtol=0):
        raise ValueError("Appendix i assumes D12^T D12 = I; normalise the control input first")
    if not np.allclose(D21 @ D21.T, np.eye(nmeas), atol=atol, rtol=0):
        raise ValueError("Appendix i assumes D21 D21^T = I; normalise the measurement first")
    return A, B1, B2, C1, C2, D12, D21


# ---------------------------------------------------------------------------
# Full information (i.2)
# ---------------------------------------------------------------------------
def full_information_matrices(A: npt.ArrayLike, B1: npt.ArrayLike, B2: npt.ArrayLike, C1: npt.ArrayLike,
                              D12: npt.ArrayLike) -> tuple[np.ndarray, ...]:
    """Validated ``A, B1, B2, C1, D12`` of the full-information problem (i.2, eq. i.1).

    Parameters
    ----------
    A, B1, B2, C1, D12 : array_like
        Plant matrices of eq. (i.1).

    Returns
    -------
    A, B1, B2, C1, D12 : ndarray
        Finite 2-D arrays of consistent shapes.

    Raises
    ------
    ValueError
        NaN/inf, inconsistent shapes, or ``D12^T D12 != I`` (the appendix's
        assumption, used in eq. i.7).
    """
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


def fi_hamiltonian(A: npt.ArrayLike, B1: npt.ArrayLike, B2: npt.ArrayLike, C1: npt.ArrayLike,
                   D12: npt.ArrayLike, gamma: float = 1.0) -> np.ndarray:
    """Full-information Hamiltonian of Appendix i, Fig. i.1 (``D11 = 0``, ``D12^T D12 = I``).

    ::

        [ A - B2 D12^T C1                    B1 B1^T / gamma^2 - B2 B2^T ]
        [ -C1^T (I - D12 D12^T)^T (I - D12 D12^T) C1   -(A - B2 D12^T C1)^T ]

    (the appendix has ``gamma = 1``: cost ``||z||^2 - ||w||^2``, eq. i.2).  Its
    stable invariant subspace ``[I; X_inf]`` gives the Riccati equation
    (i.11) (:func:`cfs_support.riccati.riccati_from_hamiltonian`); in this
    normalised case it equals ``H_X`` of
    :func:`cfs_support.hinf.hinf_hamiltonians`.

    Parameters
    ----------
    A, B1, B2, C1, D12 : array_like
        Plant matrices of eq. (i.1).
    gamma : float
        Level.

    Returns
    -------
    ndarray, shape (2n, 2n)

    Raises
    ------
    ValueError
        Bad shapes, or ``D12^T D12 != I`` (the appendix's assumption).
    """
    A, B1, B2, C1, D12 = full_information_matrices(A, B1, B2, C1, D12)
    gamma = check_gamma(gamma)
    At = A - B2 @ D12.T @ C1
    Pp = np.eye(D12.shape[0]) - D12 @ D12.T
    return np.block([[At, B1 @ B1.T / gamma ** 2 - B2 @ B2.T],
                     [-C1.T @ Pp.T @ Pp @ C1, -At.T]])


def fi_riccati_scipy(A: npt.ArrayLike, B1: npt.ArrayLike, B2: npt.ArrayLike, C1: npt.ArrayLike, D12: npt.ArrayLike,
                     gamma: float = 1.0) -> np.ndarray:
    """``X_inf`` of eq. (i.11) from :func:`scipy.linalg.solve_continuous_are` (independent).

    Eq. (i.11) (with ``B1 B1^T / gamma^2``) is the "LQ" Riccati equation of
    the stacked input ``[w; u]`` with the *indefinite* weight
    ``R = diag(-gamma^2 I, I)``, ``Q = C1^T C1`` and cross term
    ``S = [0, C1^T D12]``; scipy solves it through the extended symplectic
    pencil (QZ), a different algorithm from the ordered Schur form of the
    Hamiltonian (Fig. i.1).

    Returns
    -------
    X : ndarray, shape (n, n)

    Raises
    ------
    ValueError
        Bad shapes, ``D12^T D12 != I``, or scipy finds no stabilising
        solution (gamma below the full-information bound).
    """
    A, B1, B2, C1, D12 = full_information_matrices(A, B1, B2, C1, D12)
    gamma = check_gamma(gamma)
    m1, m2 = B1.shape[1], B2.shape[1]
    B = np.hstack([B1, B2])
    R = sla.block_diag(-gamma ** 2 * np.eye(m1), np.eye(m2))
    S = np.hstack([np.zeros((A.shape[0], m1)), C1.T @ D12])
    try:
        X = sla.solve_continuous_are(A, B, C1.T @ C1, R, s=S)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ValueError(f"scipy solve_continuous_are found no stabilising X_inf at "
                         f"gamma={gamma:.6g}: {exc}") from exc
    return 0.5 * (X + X.T)


def fi_riccati_slicot(A: npt.ArrayLike, B1: npt.ArrayLike, B2: npt.ArrayLike, C1: npt.ArrayLike, D12: npt.ArrayLike,
                      gamma: float = 1.0) -> np.ndarray:
    """``X_inf`` of eq. (i.11) from SLICOT's Riccati solver SB02MD (via slycot).

    SB02MD solves ``Q + At^T X + X At - X G X = 0`` by the Schur vectors of
    its Hamiltonian (with SLICOT's scaling), here with the blocks of
    Fig. i.1: ``At = A - B2 D12^T C1``, ``G = B2 B2^T - B1 B1^T/gamma^2``
    (indefinite) and ``Q = C1^T P^T P C1``, ``P = I - D12 D12^T``.  It is the
    Fortran implementation of the same method as
    :func:`cfs_support.riccati.riccati_from_hamiltonian`, and of the
    Riccati step SLICOT's H-infinity routines use.

    Returns
    -------
    X : ndarray, shape (n, n)

    Raises
    ------
    ValueError
        Bad shapes, ``D12^T D12 != I``, or SB02MD fails or selects
        imaginary-axis eigenvalues (no stabilising solution).  ``X`` is not
        tested for ``X >= 0``: below the bound a stabilising but indefinite
        solution may be returned (see :func:`fi_gamma_scan`).
    """
    from slycot import sb02md
    from slycot.exceptions import SlycotError

    A, B1, B2, C1, D12 = full_information_matrices(A, B1, B2, C1, D12)
    gamma = check_gamma(gamma)
    n = A.shape[0]
    At = A - B2 @ D12.T @ C1
    Pp = np.eye(D12.shape[0]) - D12 @ D12.T
    G = B2 @ B2.T - B1 @ B1.T / gamma ** 2
    Q = C1.T @ Pp.T @ Pp @ C1
    try:
        X, rcond, w = sb02md(n, At.copy(), 0.5 * (G + G.T), 0.5 * (Q + Q.T), "C", hinv="D", uplo="U",
                             scal="G", sort="S")[:3]
    except (SlycotError, ArithmeticError, ValueError) as exc:
        raise ValueError(f"SLICOT SB02MD found no stabilising X_inf at gamma={gamma:.6g}: {exc}") from exc
    w = np.asarray(w)[:n]  # the n eigenvalues SB02MD selected as stable (it returns all 2n)
    if np.max(w.real) >= -1e-9 * max(1.0, float(np.abs(w).max())):
        raise ValueError(f"SLICOT SB02MD found no stabilising X_inf at gamma={gamma:.6g}: the "
                         f"Hamiltonian has eigenvalues on the imaginary axis")
    if not np.all(np.isfinite(X)):
        raise ValueError(f"SLICOT SB02MD returned a non-finite X_inf at gamma={gamma:.6g}")
    return 0.5 * (X + X.T)


def fi_riccati_residual(X: npt.ArrayLike, A: npt.ArrayLike, B1: npt.ArrayLike, B2: npt.ArrayLike, C1: npt.ArrayLike,
                        D12: npt.ArrayLike, gamma: float = 1.0) -> float:
    """Relative residual of the full-information Riccati equation (i.11).

    ``X At + At^T X + C1^T P^T P C1 + X (B1 B1^T/gamma^2 - B2 B2^T) X`` with
    ``At = A - B2 D12^T C1`` and ``P = I - D12 D12^T``, divided by the sum of
    the norms of its terms.

    Returns
    -------
    float
    """
    A, B1, B2, C1, D12 = full_information_matrices(A, B1, B2, C1, D12)
    gamma = check_gamma(gamma)
    X = as_finite_matrix(X, "X", shape=A.shape)
    At = A - B2 @ D12.T @ C1
    Pp = np.eye(D12.shape[0]) - D12 @ D12.T
    terms = [X @ At, At.T @ X, C1.T @ Pp.T @ Pp @ C1, X @ (B1 @ B1.T / gamma ** 2 - B2 @ B2.T) @ X]
    return float(np.linalg.norm(sum(terms)) / max(sum(np.linalg.norm(t) for t in terms), 1e-300))


@dataclass
class FIScan:
    """How the full-information problem (Fig. i.1) behaves over gamma.

    Attributes
    ----------
    gamma : ndarray
        The gamma values, as given.
    axis_distance : ndarray
        ``min |Re lambda(H)|`` of the Fig. i.1 Hamiltonian (0 when it has
        imaginary-axis eigenvalues).
    basis_cond : ndarray
        Condition number of the top block ``U1`` of the stable subspace
        (infinite when there is no n-dimensional stable subspace); it
        diverges where ``X_inf = U2 U1^-1`` blows up.
    x_norm : ndarray
        ``||X_inf||_2`` (NaN where ``X_inf`` does not exist).
    x_min_eig : ndarray
        Smallest eigenvalue of ``X_inf`` (NaN where it does not exist).
    admissible : ndarray of bool
        ``X_inf`` exists and is positive semidefinite.
    """

    gamma: np.ndarray
    axis_distance: np.ndarray
    basis_cond: np.ndarray
    x_norm: np.ndarray
    x_min_eig: np.ndarray
    admissible: np.ndarray


def _fi_point(A, B1, B2, C1, D12, gamma, psd_tol):
    H = fi_hamiltonian(A, B1, B2, C1, D12, gamma)
    ev = np.linalg.eigvals(H)
    dist = float(np.min(np.abs(ev.real)))
    try:
        U1, U2, _ = invariant_subspace(H, "stable")
    except ValueError:
        return dist, np.inf, np.nan, np.nan, False
    cond = float(np.linalg.cond(U1))
    if cond > GRAPH_COND:
        return dist, cond, np.nan, np.nan, False
    X = subspace_graph(U1, U2, "X_inf")
    ok, min_eig = psd_test(X, psd_tol)
    return dist, cond, float(np.linalg.norm(X, 2)), min_eig, ok


def fi_gamma_scan(A: npt.ArrayLike, B1: npt.ArrayLike, B2: npt.ArrayLike, C1: npt.ArrayLike, D12: npt.ArrayLike,
                  gammas: npt.ArrayLike, psd_tol: float = 1e-8) -> FIScan:
    """Scan the Fig. i.1 Hamiltonian and its ``X_inf`` over a set of gamma values.

    Parameters
    ----------
    A, B1, B2, C1, D12 : array_like
        Plant matrices of eq. (i.1) (``D12^T D12 = I``).
    gammas : array_like of float
        Positive gamma values (any order).
    psd_tol : float
        Relative tolerance of the ``X_inf >= 0`` test.

    Returns
    -------
    FIScan
    """
    A, B1, B2, C1, D12 = full_information_matrices(A, B1, B2, C1, D12)
    g = np.atleast_1d(np.asarray(gammas, float))
    if g.ndim != 1 or g.size == 0 or not np.all(np.isfinite(g)) or np.any(g <= 0):
        raise ValueError("gammas must be a non-empty 1-D array of positive finite values")
    rows = [_fi_point(A, B1, B2, C1, D12, gi, psd_tol) for gi in g]
    cols = list(zip(*rows))
    return FIScan(gamma=g, axis_distance=np.array(cols[0]), basis_cond=np.array(cols[1]),
                  x_norm=np.array(cols[2]), x_min_eig=np.array(cols[3]),
                  admissible=np.array(cols[4], bool))


def _bisect(ok, gamma_max, rtol, what):
    hi = float(gamma_max)
    if not ok(hi):
        raise ValueError(f"{what} is not admissible even at gamma_max={gamma_max:g}")
    lo = hi
    while ok(lo):
        hi = lo
        lo /= 4.0
        if lo < 1e-12 * gamma_max:
            return 0.0
    while hi - lo > rtol * hi:
        mid = np.sqrt(lo * hi)
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return float(hi)


def fi_gamma_bound(A: npt.ArrayLike, B1: npt.ArrayLike, B2: npt.ArrayLike, C1: npt.ArrayLike, D12: npt.ArrayLike,
                   gamma_max: float = 1e6, rtol: float = 1e-9,
                   psd_tol: float = 1e-8) -> float:
    """Smallest gamma at which the full-information problem (Fig. i.1) is solvable.

    Bisection on "the Hamiltonian has no imaginary-axis eigenvalues, its
    stable subspace is a graph and ``X_inf >= 0``" (the conditions the
    appendix states after eq. i.11, plus the graph condition it leaves
    implicit), which holds on ``(gamma_FI, inf)``.

    Returns
    -------
    float
        ``gamma_FI`` within ``rtol`` (an admissible value; 0.0 if every
        gamma down to ``1e-12 gamma_max`` is admissible).

    Raises
    ------
    ValueError
        Not admissible even at ``gamma_max``.
    """
    A, B1, B2, C1, D12 = full_information_matrices(A, B1, B2, C1, D12)
    return _bisect(lambda g: _fi_point(A, B1, B2, C1, D12, g, psd_tol)[4], gamma_max, rtol,
                   "the full-information problem")


def fi_state_feedback_norm(A: npt.ArrayLike, B1: npt.ArrayLike, B2: npt.ArrayLike, C1: npt.ArrayLike,
                           D12: npt.ArrayLike, X: npt.ArrayLike) -> float:
    """Closed-loop H-infinity norm of the full-information feedback of eq. (i.12).

    ``u = K_FI x``, ``K_FI = -(D12^T C1 + B2^T X)``: the norm of
    ``(A + B2 K_FI, B1, C1 + D12 K_FI, 0)`` (SLICOT AB13DD via
    :func:`control.system_norm`), ``inf`` if ``A + B2 K_FI`` is unstable.
    For ``X = X_inf(gamma)`` it lies in ``[gamma_FI, gamma)`` -- an
    independent check of :func:`fi_gamma_bound`.

    Returns
    -------
    float
    """
    A, B1, B2, C1, D12 = full_information_matrices(A, B1, B2, C1, D12)
    X = as_finite_matrix(X, "X", shape=A.shape)
    K = -(D12.T @ C1 + B2.T @ X)
    Acl = A + B2 @ K
    if np.max(np.linalg.eigvals(Acl).real) >= 0:
        return np.inf
    T = control.StateSpace(Acl, B1, C1 + D12 @ K, np.zeros((C1.shape[0], B1.shape[1])))
    return float(control.system_norm(T, p="inf", print_warning=False))


# ---------------------------------------------------------------------------
# Output estimation (i.3)
# ---------------------------------------------------------------------------
def _oe_mats(A, B1, C1, C2, D21):
    A = as_finite_matrix(A, "A")
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"A must be square, got shape {A.shape}")
    B1 = as_finite_matrix(B1, "B1", shape=(n, None))
    C1 = as_finite_matrix(C1, "C1", shape=(None, n))
    C2 = as_finite_matrix(C2, "C2", shape=(None, n))
    D21 = as_finite_matrix(D21, "D21", shape=(C2.shape[0], B1.shape[1]))
    if not np.allclose(D21 @ D21.T, np.eye(D21.shape[0]), atol=1e-10):
        raise ValueError("Appendix i assumes D21 D21^T = I; normalise D21 first")
    F = A - B1 @ D21.T @ C2
    Pp = np.eye(D21.shape[1]) - D21.T @ D21
    R = B1 @ Pp @ Pp @ B1.T
    return A, B1, C1, C2, D21, F, R


def oe_hamiltonian(A: npt.ArrayLike, B1: npt.ArrayLike, C1: npt.ArrayLike, C2: npt.ArrayLike, D21: npt.ArrayLike,
                   gamma: float = 1.0,
                   as_printed: bool = False) -> np.ndarray:
    """Hamiltonian of the output-estimation Riccati equation, Fig. i.3.

    ::

        [ A - B1 D21^T C2                   B1 (I - D21^T D21)(I - D21^T D21) B1^T ]
        [ s (C1^T C1/gamma^2 - C2^T C2)      -(A - B1 D21^T C2)^T                  ]

    with ``s = -1`` (default): the sign that makes it the Hamiltonian of
    eq. (i.21) with the missing term restored, under the convention of
    Fig. i.1/eq. (i.11) (lower-left block = minus the constant term).  The
    figure as printed has ``s = +1`` (``as_printed=True``).  The default is
    ``-Pi J_Y Pi`` (module notes), so [DGK]'s ``Y_inf`` spans its
    anti-stable subspace as ``[Y_inf; I]``; see :func:`oe_riccati`.

    Returns
    -------
    ndarray, shape (2n, 2n)
    """
    A, B1, C1, C2, D21, F, R = _oe_mats(A, B1, C1, C2, D21)
    gamma = check_gamma(gamma)
    Q = C1.T @ C1 / gamma ** 2 - C2.T @ C2
    s = 1.0 if as_printed else -1.0
    return np.block([[F, R], [s * Q, -F.T]])


@dataclass
class OEResult:
    """Output-estimation solution read off the Fig. i.3 Hamiltonian.

    Attributes
    ----------
    Y : ndarray
        [DGK]'s ``Y_inf`` (``[Y; I]`` spans the anti-stable subspace).
    W : ndarray
        The appendix's ``Y_inf`` (``X_inf + Y_tmp`` of eq. i.21):
        ``W = Y^-1``, the anti-stabilising solution of (i.21) with the
        missing term restored.  ``None`` if ``Y`` is singular.
    H : ndarray
        The Hamiltonian used.
    """

    Y: np.ndarray
    W: np.ndarray | None
    H: np.ndarray


def oe_riccati(A: npt.ArrayLike, B1: npt.ArrayLike, C1: npt.ArrayLike, C2: npt.ArrayLike, D21: npt.ArrayLike,
               gamma: float = 1.0) -> OEResult:
    """Solve the output-estimation problem from the Fig. i.3 Hamiltonian.

    Takes the anti-stable invariant subspace ``[U1; U2]`` of
    :func:`oe_hamiltonian` and returns ``Y = U1 U2^-1`` (the ``(Y; I)``
    graph form of Fig. i.2) -- [DGK]'s ``Y_inf`` -- and ``W = Y^-1``.

    Returns
    -------
    OEResult

    Raises
    ------
    ValueError
        Imaginary-axis eigenvalues, or the subspace is not a graph (gamma
        below the output-estimation bound).
    """
    H = oe_hamiltonian(A, B1, C1, C2, D21, gamma)
    U1, U2, _ = invariant_subspace(H, "antistable")
    Y = subspace_graph(U2, U1, "Y_inf (Fig. i.3)")
    W = None
    if np.linalg.cond(Y) < 1e12:
        W = np.linalg.inv(Y)
        W = 0.5 * (W + W.T)
    return OEResult(Y=Y, W=W, H=H)


def oe_gamma_bound(A: npt.ArrayLike, B1: npt.ArrayLike, C1: npt.ArrayLike, C2: npt.ArrayLike, D21: npt.ArrayLike,
                   gamma_max: float = 1e6, rtol: float = 1e-9,
                   psd_tol: float = 1e-8) -> float:
    """Smallest gamma at which the output-estimation Riccati equation has ``Y_inf >= 0``.

    Bisection as in :func:`fi_gamma_bound`, on :func:`oe_riccati`.

    Returns
    -------
    float
    """
    _oe_mats(A, B1, C1, C2, D21)

    def ok(g):
        try:
            Y = oe_riccati(A, B1, C1, C2, D21, g).Y
        except ValueError:
            return False
        return psd_test(Y, psd_tol)[0]

    return _bisect(ok, gamma_max, rtol, "the output-estimation problem")


def _x_thesis(X, n, gamma):
    X = as_finite_matrix(X, "X", shape=(n, n))
    return X / check_gamma(gamma) ** 2


def i21_residual(W: npt.ArrayLike, X: npt.ArrayLike, A: npt.ArrayLike, B1: npt.ArrayLike, C1: npt.ArrayLike,
                 C2: npt.ArrayLike, D21: npt.ArrayLike, gamma: float = 1.0) -> np.ndarray:
    """Right-hand side of eq. (i.21) as derived (without the missing term).

    ``C1^T C1/gamma^2 - C2^T C2 + W F + F^T W + W B1 P B1^T X/gamma^2`` with
    ``W = X/gamma^2 + Y_tmp`` (the appendix's ``Y_inf``), ``F = A - B1 D21^T
    C2``, ``P = (I - D21^T D21)^2``; ``X`` is [DGK]'s ``X_inf`` (scaled to
    the appendix's ``X/gamma^2`` here).

    Returns
    -------
    ndarray, shape (n, n)
    """
    A, B1, C1, C2, D21, F, R = _oe_mats(A, B1, C1, C2, D21)
    n = A.shape[0]
    W = as_finite_matrix(W, "W", shape=(n, n))
    Xt = _x_thesis(X, n, gamma)
    return C1.T @ C1 / gamma ** 2 - C2.T @ C2 + W @ F + F.T @ W + W @ R @ Xt


def i21_missing_term(W: npt.ArrayLike, X: npt.ArrayLike, A: npt.ArrayLike, B1: npt.ArrayLike, C1: npt.ArrayLike,
                     C2: npt.ArrayLike, D21: npt.ArrayLike, gamma: float = 1.0) -> np.ndarray:
    """The term the variational derivation misses, ``(X + Y_tmp) B1 P B1^T Y_tmp``.

    With ``X + Y_tmp = W`` and ``Y_tmp = W - X/gamma^2`` (end of i.3).  Adding
    it to :func:`i21_residual` gives the Riccati equation of Fig. i.3.

    Returns
    -------
    ndarray, shape (n, n)
    """
    A, B1, C1, C2, D21, F, R = _oe_mats(A, B1, C1, C2, D21)
    n = A.shape[0]
    W = as_finite_matrix(W, "W", shape=(n, n))
    Xt = _x_thesis(X, n, gamma)
    return W @ R @ (W - Xt)


def i21_variational_solution(X: npt.ArrayLike, A: npt.ArrayLike, B1: npt.ArrayLike, C1: npt.ArrayLike,
                             C2: npt.ArrayLike, D21: npt.ArrayLike, gamma: float = 1.0) -> np.ndarray:
    """Solve eq. (i.21) exactly as the variational argument derives it.

    Without the missing term, (i.21) is *linear* in ``W = X + Y_tmp``: the
    Sylvester equation ``F^T W + W (F + B1 P B1^T X/gamma^2) = -(C1^T
    C1/gamma^2 - C2^T C2)``, solved by :func:`scipy.linalg.solve_sylvester`.

    Returns
    -------
    ndarray, shape (n, n)
        The (generally unsymmetric) solution ``W``.

    Raises
    ------
    ValueError
        The Sylvester equation is singular (``F^T`` and
        ``-(F + B1 P B1^T X)`` share an eigenvalue).
    """
    A, B1, C1, C2, D21, F, R = _oe_mats(A, B1, C1, C2, D21)
    n = A.shape[0]
    Xt = _x_thesis(X, n, gamma)
    M = F + R @ Xt
    lam1, lam2 = np.linalg.eigvals(F.T), np.linalg.eigvals(M)
    sep = np.min(np.abs(lam1[:, None] + lam2[None, :]))
    if sep <= 1e-12 * max(1.0, np.abs(lam1).max(), np.abs(lam2).max()):
        raise ValueError("eq. (i.21) without the missing term is a singular Sylvester equation")
    Q = C1.T @ C1 / gamma ** 2 - C2.T @ C2
    return sla.solve_sylvester(F.T, M, -Q)


def observer_gain_i18(W: npt.ArrayLike, X: npt.ArrayLike, B1: npt.ArrayLike, C2: npt.ArrayLike, D21: npt.ArrayLike,
                      gamma: float = 1.0) -> np.ndarray:
    """Observer gain ``H`` of eq. (i.18).

    ``H = -Y_tmp^-1 [C2^T + W B1 D21^T]`` with ``Y_tmp = W - X/gamma^2``,
    where ``W`` is the appendix's ``Y_inf = X_inf + Y_tmp`` (printed as
    ``(X_inf + Y_tmp) B1 D21^T``) and ``X`` [DGK]'s ``X_inf``.

    Returns
    -------
    ndarray, shape (n, nmeas)

    Raises
    ------
    ValueError
        ``Y_tmp`` singular ("must be sign definite so that the inverse
        exists", after eq. i.18).
    """
    W = as_finite_matrix(W, "W")
    n = W.shape[0]
    B1 = as_finite_matrix(B1, "B1", shape=(n, None))
    C2 = as_finite_matrix(C2, "C2", shape=(None, n))
    D21 = as_finite_matrix(D21, "D21", shape=(C2.shape[0], B1.shape[1]))
    Ytmp = W - _x_thesis(X, n, gamma)
    if np.linalg.cond(Ytmp) > 1e12:
        raise ValueError("Y_tmp = W - X/gamma^2 is singular: the gain of eq. (i.18) does not exist")
    return -np.linalg.solve(Ytmp, C2.T + W @ B1 @ D21.T)


# ---------------------------------------------------------------------------
# The compensator (i.12-i.13, i.4)
# ---------------------------------------------------------------------------
def appendix_compensator(A: npt.ArrayLike, B1: npt.ArrayLike, B2: npt.ArrayLike, C1: npt.ArrayLike, C2: npt.ArrayLike,
                         D12: npt.ArrayLike, D21: npt.ArrayLike, X: npt.ArrayLike, H: npt.ArrayLike,
                         gamma: float = 1.0) -> control.StateSpace:
    """Compensator assembled from the FI gain and an observer gain ``H`` (eqs. i.12-i.13).

    ``u = F x_hat``, ``F = -(D12^T C1 + B2^T X)`` (i.12);
    ``w_hat = B1^T X x_hat / gamma^2``; ``y_hat = C2 x_hat + D21 w_hat``;
    ``x_hat' = A x_hat + B1 w_hat + B2 u + H (y_hat - y)`` (i.13).  As a
    system ``u = K y`` (positive feedback, as in ``F_l(P, K)``)::

        K = [ A + B1 B1^T X/g^2 + B2 F + H (C2 + D21 B1^T X/g^2) | -H ]
            [ F                                                  |  0 ]

    With ``H = Z_inf L_inf`` this is [DGK]'s central controller.

    Returns
    -------
    control.StateSpace
    """
    A, B1, B2, C1, D12 = full_information_matrices(A, B1, B2, C1, D12)
    n = A.shape[0]
    C2 = as_finite_matrix(C2, "C2", shape=(None, n))
    D21 = as_finite_matrix(D21, "D21", shape=(C2.shape[0], B1.shape[1]))
    H = as_finite_matrix(H, "H", shape=(n, C2.shape[0]))
    X = as_finite_matrix(X, "X", shape=(n, n))
    Xt = _x_thesis(X, n, gamma)
    F = -(D12.T @ C1 + B2.T @ X)
    Ak = A + B1 @ B1.T @ Xt + B2 @ F + H @ (C2 + D21 @ B1.T @ Xt)
    return control.StateSpace(Ak, -H, F, np.zeros((F.shape[0], C2.shape[0])))


def central_controller(A: npt.ArrayLike, B1: npt.ArrayLike, B2: npt.ArrayLike, C1: npt.ArrayLike, C2: npt.ArrayLike,
                       D12: npt.ArrayLike, D21: npt.ArrayLike, X: npt.ArrayLike, Y: npt.ArrayLike, gamma: float,
                       coupling: bool = True) -> control.StateSpace:
    """[DGK] central controller, optionally without the coupling matrix ``Z_inf``.

    Observer gain ``H = Z L``, ``L = -(Y C2^T + B1 D21^T)``,
    ``Z = (I - Y X/gamma^2)^-1`` (``coupling=True``); ``coupling=False``
    uses ``Z = I`` -- the "separation" an FI gain and an OE filter derived
    independently would give.  Assembled by :func:`appendix_compensator`.

    Returns
    -------
    control.StateSpace

    Raises
    ------
    ValueError
        ``I - Y X/gamma^2`` singular (``rho(X Y) = gamma^2``).
    """
    A = as_finite_matrix(A, "A")
    n = A.shape[0]
    X = as_finite_matrix(X, "X", shape=(n, n))
    Y = as_finite_matrix(Y, "Y", shape=(n, n))
    gamma = check_gamma(gamma)
    B1 = as_finite_matrix(B1, "B1", shape=(n, None))
    C2 = as_finite_matrix(C2, "C2", shape=(None, n))
    D21 = as_finite_matrix(D21, "D21", shape=(C2.shape[0], B1.shape[1]))
    L = -(Y @ C2.T + B1 @ D21.T)
    if coupling:
        M = np.eye(n) - Y @ X / gamma ** 2
        if np.linalg.cond(M) > 1e12:
            raise ValueError("I - Y X/gamma^2 is singular (rho(X Y) = gamma^2): Z_inf does not exist")
        H = np.linalg.solve(M, L)
    else:
        H = L
    return appendix_compensator(A, B1, B2, C1, C2, D12, D21, X, H, gamma)


def closed_loop_norm(P: control.StateSpace, K: control.StateSpace) -> tuple[float, float]:
    """H-infinity norm of ``F_l(P, K)``, or ``inf`` if the closed loop is unstable.

    Closed loop by :func:`cfs_support.lft.lft_lower`; norm by
    :func:`control.system_norm` (SLICOT AB13DD).

    Returns
    -------
    norm : float
    max_real_pole : float
        Largest real part of the closed-loop poles.
    """
    if not isinstance(P, control.StateSpace) or not isinstance(K, control.StateSpace):
        raise TypeError("P and K must be control.StateSpace")
    CL = lft_lower(P, K)
    a = float(np.max(np.linalg.eigvals(np.asarray(CL.A)).real)) if CL.nstates else -np.inf
    if a >= 0:
        return np.inf, a
    return float(control.system_norm(CL, p="inf", print_warning=False)), a


@dataclass
class CompensatorSweep:
    """Closed-loop H-infinity norms of three compensators over gamma (:func:`compensator_sweep`).

    Attributes
    ----------
    gamma : ndarray
    rho : ndarray
        ``rho(X_inf Y_inf)/gamma^2`` (NaN where ``X_inf`` or ``Y_inf`` does
        not exist).
    riccati_ok : ndarray of bool
        ``X_inf`` and ``Y_inf`` exist and are positive semidefinite.
    central, separated, variational : ndarray
        ``||F_l(P, K)||_inf`` (``inf``: unstable closed loop, NaN: the
        compensator could not be formed) for [DGK]'s central controller
        (with ``Z_inf``), the same without ``Z_inf`` (``Z = I``), and the
        compensator of eqs. i.13/i.18 with ``W`` from eq. (i.21) as derived
        (:func:`i21_variational_solution`).
    """

    gamma: np.ndarray
    rho: np.ndarray
    riccati_ok: np.ndarray
    central: np.ndarray
    separated: np.ndarray
    variational: np.ndarray


def compensator_sweep(P: control.StateSpace, nmeas: int, ncon: int, gammas: npt.ArrayLike, progress: bool = True,
                      psd_tol: float = 1e-8) -> CompensatorSweep:
    """Compare the complete and the incomplete compensators over a set of gammas.

    At each gamma: ``X_inf``, ``Y_inf`` by :func:`cfs_support.hinf.hinf_riccati`,
    then the three compensators of :class:`CompensatorSweep` and their
    closed-loop norms (:func:`closed_loop_norm`).  Interrupting (Ctrl-C)
    returns the gammas done so far.

    Parameters
    ----------
    P : control.StateSpace
        Plant meeting :func:`appendix_partition`.
    nmeas, ncon : int
    gammas : array_like of float
        Positive values.
    progress : bool
        Show a tqdm progress bar.

    Returns
    -------
    CompensatorSweep
    """
    A, B1, B2, C1, C2, D12, D21 = appendix_partition(P, nmeas, ncon)
    g = np.atleast_1d(np.asarray(gammas, float))
    if g.ndim != 1 or g.size == 0 or not np.all(np.isfinite(g)) or np.any(g <= 0):
        raise ValueError("gammas must be a non-empty 1-D array of positive finite values")
    out = {k: [] for k in ("gamma", "rho", "riccati_ok", "central", "separated", "variational")}

    def norm_of(make):
        try:
            return closed_loop_norm(P, make())[0]
        except ValueError:
            return np.nan

    try:
        for gi in tqdm(g, disable=not progress, desc="compensators"):
            ric = hinf_riccati(P, nmeas, ncon, gi, psd_tol=psd_tol)
            X, Y = ric.X, ric.Y
            ok = X is not None and Y is not None and not ric.reason.startswith(("X_inf is not", "Y_inf is not"))
            row = dict(gamma=gi, rho=ric.rho if X is not None and Y is not None else np.nan,
                       riccati_ok=bool(ok), central=np.nan, separated=np.nan, variational=np.nan)
            if X is not None and Y is not None:
                row["central"] = norm_of(lambda X=X, Y=Y, gi=gi: central_controller(A, B1, B2, C1, C2, D12, D21,
                                                                                    X, Y, gi))
                row["separated"] = norm_of(lambda X=X, Y=Y, gi=gi: central_controller(A, B1, B2, C1, C2, D12, D21,
                                                                                      X, Y, gi, coupling=False))

                def variational(X=X, gi=gi):
                    Wv = i21_variational_solution(X, A, B1, C1, C2, D21, gi)
                    H = observer_gain_i18(Wv, X, B1, C2, D21, gi)
                    return appendix_compensator(A, B1, B2, C1, C2, D12, D21, X, H, gi)

                row["variational"] = norm_of(variational)
            for k, v in row.items():
                out[k].append(v)
    except KeyboardInterrupt:
        pass
    return CompensatorSweep(gamma=np.array(out["gamma"], float), rho=np.array(out["rho"], float),
                            riccati_ok=np.array(out["riccati_ok"], bool),
                            central=np.array(out["central"], float),
                            separated=np.array(out["separated"], float),
                            variational=np.array(out["variational"], float))
