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

The optimality indicator reported as ``rho`` is the *normalised*
``rho(X_inf Y_inf)/gamma^2``, the quantity the MUSYN toolbox printed as
``nrho_xy``; it is < 1 for every admissible gamma and tends to 1 at the
optimum, matching 6.5.3 ("just slightly smaller than 1.0 ... values greater
than 1.0 mean failure").
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

import control

from .riccati import psd_test, riccati_from_hamiltonian
from .validation import as_finite_matrix

__all__ = [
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
    "check_gamma",
]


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
    ValueError
        Not positive and finite.
    """
    if not np.isfinite(gamma) or gamma <= 0:
        raise ValueError(f"{name} must be positive and finite, got {gamma!r}")
    return float(gamma)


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
    zeros of ``P12``/``P21``.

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
    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition_plant(P, nmeas, ncon)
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
        ``R`` or ``Rt`` has the wrong inertia (gamma too small for ``D11``).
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
    for M, nm, nneg in ((R, "R = D1.'D1. - diag(gamma^2 I, 0)", m1),
                        (Rt, "Rt = D.1 D.1' - diag(gamma^2 I, 0)", p1)):
        ev = np.linalg.eigvalsh(0.5 * (M + M.T))
        tol = 1e-12 * max(1.0, np.abs(ev).max())
        if np.any(np.abs(ev) <= tol) or np.sum(ev < 0) != nneg:
            raise ValueError(
                f"{nm} has the wrong inertia at gamma={gamma:.6g} ({np.sum(ev < 0)} negative "
                f"eigenvalues, {nneg} needed): gamma too small for D11"
            )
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


def hinf_riccati(P: control.StateSpace, nmeas: int, ncon: int, gamma: float,
                 psd_tol: float = 1e-8) -> RiccatiResult:
    """Solve the two H-infinity Riccati equations at ``gamma`` from their Hamiltonians.

    ``X_inf = Ric(H_X)``, ``Y_inf = Ric(J_Y)`` by the ordered real Schur
    kernel :func:`cfs_support.riccati.riccati_from_hamiltonian`, see
    :func:`hinf_hamiltonians`; then the three conditions of 6.5.3: both
    solutions exist, ``X_inf, Y_inf >= 0`` (:func:`cfs_support.riccati.psd_test`)
    and ``rho(X_inf Y_inf) < gamma^2``.  Does not raise on infeasibility:
    returns ``feasible=False`` with the reason.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (eq. 6.1).
    nmeas, ncon : int
        Number of measurements (last outputs) and controls (last inputs).
    gamma : float
        Level.
    psd_tol : float
        Relative tolerance of the ``X_inf, Y_inf >= 0`` tests.

    Returns
    -------
    RiccatiResult

    Raises
    ------
    ValueError, TypeError
        Bad plant, channel counts or gamma.
    """
    nmeas, ncon = _validate_plant(P, nmeas, ncon)
    gamma = check_gamma(gamma)
    X = Y = None
    rho = rho_raw = np.inf
    reason = ""
    try:
        H, J = hinf_hamiltonians(P, nmeas, ncon, gamma)
    except ValueError as exc:
        n = P.nstates
        return RiccatiResult(gamma=float(gamma), X=None, Y=None, H_X=np.full((2 * n,) * 2, np.nan),
                             J_Y=np.full((2 * n,) * 2, np.nan), rho=np.inf, rho_raw=np.inf,
                             feasible=False, reason=str(exc))
    try:
        X = riccati_from_hamiltonian(H, what="X_inf (H_X) Hamiltonian")
        Y = riccati_from_hamiltonian(J, what="Y_inf (J_Y) Hamiltonian")
    except ValueError as exc:
        reason = f"{exc}: gamma too small"
    if X is not None and Y is not None:
        okx, minx = psd_test(X, psd_tol)
        oky, miny = psd_test(Y, psd_tol)
        if not okx:
            reason = f"X_inf is not positive semidefinite (min eig {minx:.3g}): gamma too small"
        elif not oky:
            reason = f"Y_inf is not positive semidefinite (min eig {miny:.3g}): gamma too small"
        rho_raw = float(np.max(np.abs(np.linalg.eigvals(X @ Y))))
        rho = rho_raw / gamma ** 2
        if not reason and rho >= 1.0:
            reason = f"coupling condition fails: rho(X_inf Y_inf)/gamma^2 = {rho:.4g} >= 1"
    return RiccatiResult(gamma=float(gamma), X=X, Y=Y, H_X=H, J_Y=J, rho=float(rho),
                         rho_raw=float(rho_raw), feasible=not reason, reason=reason)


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
        H-infinity norm of ``CL`` (SLICOT AB13DD), a check that ``clnorm <= gamma``.
    rcond : ndarray
        SB10AD's reciprocal condition numbers.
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


def hinf_gamma_opt(P: control.StateSpace, nmeas: int, ncon: int, rtol: float = 1e-3, gamma_max: float = 1e8,
                   _checked: bool = False) -> tuple[float, RiccatiResult]:
    """Optimal H-infinity level by bisection on the Riccati tests of :func:`hinf_riccati`.

    gamma is admissible iff ``R``, ``Rt`` have the right inertia (D11
    condition), both Hamiltonians are in dom(Ric) with ``X_inf, Y_inf >= 0``,
    and ``rho(X_inf Y_inf) < gamma^2``; the admissible set is
    ``(gamma_opt, inf)``.  Written here instead of using SB10AD's own search
    (``job=3``, what :func:`control.hinfsyn` calls) because that estimate was
    found unreliable: on a 2-state test problem it returned 0.26, 0.54 or
    0.64 depending on the initial gamma, while the true optimum is ~0.85
    (SB10AD ``job=4`` itself rejects gamma = 0.8).

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (eq. 6.1).
    nmeas, ncon : int
        Number of measurements (last outputs) and controls (last inputs).
    rtol : float
        Relative width of the final bracket.
    gamma_max : float
        Give up above this level.
    _checked : bool
        Internal: the plant was validated by the caller.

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
    """
    if not _checked:
        nmeas, ncon = _validate_plant(P, nmeas, ncon)
    lo = 0.0
    hi = 1.0
    ric_hi = hinf_riccati(P, nmeas, ncon, hi)
    while not ric_hi.feasible:
        lo = hi
        hi *= 4.0
        if hi > gamma_max:
            raise ValueError(f"no admissible gamma below {gamma_max:g}: {ric_hi.reason}")
        ric_hi = hinf_riccati(P, nmeas, ncon, hi)
    if lo == 0.0:
        # shrink from above
        g = hi
        while g > 1e-8:
            r = hinf_riccati(P, nmeas, ncon, g / 4.0)
            if not r.feasible:
                lo = g / 4.0
                break
            g /= 4.0
            hi, ric_hi = g, r
    while hi - lo > rtol * hi:
        mid = np.sqrt(lo * hi) if lo > 0 else 0.5 * hi
        r = hinf_riccati(P, nmeas, ncon, mid)
        if r.feasible:
            hi, ric_hi = mid, r
        else:
            lo = mid
    return float(hi), ric_hi


def hinfsyn_checked(P: control.StateSpace, nmeas: int, ncon: int, gamma: float | None = None, *,
                    gamma_factor: float = 1.0, rho_max: float | None = None, gamma_tol: float = 1e-4,
                    check: bool = True) -> HinfResult:
    """H-infinity synthesis (eq. 6.3) with the assumptions checked first.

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
        0.45), by bisection on gamma.
    gamma_tol : float
        Relative tolerance of that bisection.
    check : bool
        Run :func:`check_hinf_assumptions` first (default True).

    Returns
    -------
    HinfResult

    Raises
    ------
    ValueError
        Failed assumption (names D12/D21 and the rank, or the eigenvalue),
        infeasible fixed gamma (names the failing Riccati/coupling condition).
    """
    nmeas, ncon = _validate_plant(P, nmeas, ncon)
    if check:
        check_hinf_assumptions(P, nmeas, ncon)
    P = _plain(P)
    gamma_opt = None
    if gamma is not None:
        gamma = check_gamma(gamma)
        ric = hinf_riccati(P, nmeas, ncon, gamma)
        if not ric.feasible:
            raise ValueError(f"gamma={gamma:.6g} is infeasible: {ric.reason}")
        g_use = float(gamma)
    else:
        if not np.isfinite(gamma_factor) or gamma_factor < 1.0:
            raise ValueError(f"gamma_factor must be >= 1, got {gamma_factor!r}")
        gamma_opt, ric = hinf_gamma_opt(P, nmeas, ncon, rtol=gamma_tol, _checked=True)
        g_use = gamma_opt
        if gamma_factor > 1.0:
            g_use = gamma_opt * gamma_factor
            ric = hinf_riccati(P, nmeas, ncon, g_use)
        if rho_max is not None:
            if not (0 < rho_max < 1):
                raise ValueError(f"rho_max must be in (0, 1), got {rho_max!r}")
            if ric.rho > rho_max:
                lo, hi = g_use, g_use
                ric_hi = ric
                while ric_hi.rho > rho_max:
                    lo, hi = hi, hi * 2.0
                    ric_hi = hinf_riccati(P, nmeas, ncon, hi)
                    if hi > 1e8 * gamma_opt:
                        raise ValueError(f"rho <= {rho_max} not reachable by increasing gamma")
                while (hi - lo) > gamma_tol * hi:
                    mid = 0.5 * (lo + hi)
                    r = hinf_riccati(P, nmeas, ncon, mid)
                    if r.feasible and r.rho <= rho_max:
                        hi, ric_hi = mid, r
                    else:
                        lo = mid
                g_use, ric = hi, ric_hi
    # SB10AD's own tests are slightly stricter in floating point right at the
    # optimum: back off geometrically (fixed gamma: no back-off, clear error).
    k = 0
    while True:
        try:
            _, K, CL, rcond = sb10ad_synthesis(P, nmeas, ncon, g_use, job=4)
            break
        except ValueError:
            if gamma is not None or k >= 20:
                raise
            g_use *= 1.0 + max(gamma_tol, 1e-6) * 2 ** k
            ric = hinf_riccati(P, nmeas, ncon, g_use)
            k += 1
    clnorm = hinf_norm(CL)
    return HinfResult(K=K, CL=CL, gamma=float(g_use), gamma_opt=gamma_opt, rho=ric.rho,
                      rho_raw=ric.rho_raw, X=ric.X, Y=ric.Y, H_X=ric.H_X, J_Y=ric.J_Y,
                      clnorm=clnorm, rcond=rcond)
