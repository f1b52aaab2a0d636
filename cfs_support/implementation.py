"""Controller implementation chain of thesis Section 7.2.2.

"The controllers are synthesized in the continuous domain ... model-reduced
down to around 30 states using Hankel singular value methods.  Only those
states with Hankel singular values greater than 1e-4 are kept.  The
controllers are then put in block diagonal real form, are transformed to the
discrete domain (using a zero order hold)" (7.2.2), and run on a 200 Hz
computer (6.5.1).  This module does each step with python-control/slycot and
evaluates the discrete controller against a continuous *truth* plant:

* :func:`reduce_controller` -- balanced truncation keeping HSV > 1e-4
  (SLICOT AB09MD through slycot: it splits off the unstable part, which is
  kept exactly, and truncates the stable part; error bound
  ``||K - K_r||_inf <= 2 * sum(discarded HSV)``).
* :func:`modal_realization` -- block-diagonal real (modal) form
  (:func:`control.modal_form`, i.e. SLICOT MB03RD ``bdschur``).
* :func:`discretize` -- zero-order hold at 200 Hz (:func:`control.sample_system`);
  defined in :mod:`cfs_support.systems` (one sampled-data model for the
  experiments of Chapter 3 and the controllers here) and re-exported.
* :func:`implement_controller` -- the three in a row.
* :func:`closed_loop_discrete` -- truth plant discretised exactly (ZOH) at the
  controller rate, one-sample computation delay on the controller output,
  closed-loop poles, stability, and frequency response from chosen
  disturbance inputs to chosen performance outputs (open and closed loop).

Sign convention: ``u = K y`` (positive feedback), as in ``F_l(P, K)`` and
:func:`control.hinfsyn`; pass ``sign=-1`` for ``u = -K y``.
"""
from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

import control

from .validation import as_finite_matrix, as_frequency_grid
from .systems import discretize

__all__ = [
    "ReductionResult",
    "reduce_controller",
    "modal_realization",
    "discretize",
    "implement_controller",
    "ClosedLoopResult",
    "closed_loop_discrete",
    "highest_mode_hz",
    "discrete_frd",
    "FS_CFS",
]

FS_CFS = 200.0


def _ss(sys, name="system"):
    if not isinstance(sys, (control.StateSpace, control.TransferFunction)):
        raise TypeError(f"{name} must be a control.StateSpace, got {type(sys).__name__}")
    s = control.ss(sys)
    for M, nm in ((s.A, "A"), (s.B, "B"), (s.C, "C"), (s.D, "D")):
        as_finite_matrix(M, name=f"{name}.{nm}")
    return s


@dataclass
class ReductionResult:
    """Result of :func:`reduce_controller`.

    Attributes
    ----------
    K : control.StateSpace
        Reduced controller.
    hsv : ndarray
        Hankel singular values of the stable part (decreasing).
    n_unstable : int
        Number of unstable (kept) states (Re >= alpha).
    n_kept_stable : int
        Stable states kept (HSV > threshold).
    error_bound : float
        ``2 * sum(discarded HSV)``, the H-infinity bound on ``K - K_r``.
    """

    K: control.StateSpace
    hsv: np.ndarray
    n_unstable: int
    n_kept_stable: int
    error_bound: float


def reduce_controller(K: control.StateSpace, hsv_threshold: float = 1e-4, *, order: int | None = None,
                      alpha: float = 0.0) -> ReductionResult:
    """Balanced truncation keeping the states with HSV > ``hsv_threshold`` (7.2.2).

    Uses SLICOT AB09MD (square-root balanced truncation with additive
    stable/unstable decomposition): the part with poles ``Re(s) >= alpha``
    is kept exactly, the stable part is truncated ("Hankel singular value
    truncation work[s] only for stable systems", 6.5.3).

    Parameters
    ----------
    K : control.StateSpace
        Continuous-time controller.
    hsv_threshold : float
        Absolute HSV threshold (thesis: 1e-4).
    order : int, optional
        Force the number of kept stable states instead of using the threshold.
    alpha : float
        Stability boundary of the split (default 0).

    Returns
    -------
    ReductionResult
    """
    from slycot import ab09md

    K = _ss(K, "K")
    if K.dt not in (0, None):
        raise ValueError("reduce_controller needs a continuous-time controller (dt=0)")
    if not np.isfinite(hsv_threshold) or hsv_threshold < 0:
        raise ValueError(f"hsv_threshold must be >= 0, got {hsv_threshold!r}")
    n, m, p = K.nstates, K.ninputs, K.noutputs
    if n == 0:
        return ReductionResult(K, np.zeros(0), 0, 0, 0.0)
    A, B, C, D = (np.array(M, float) for M in (K.A, K.B, K.C, K.D))
    # First pass with nr = n to get all HSVs and the unstable count.
    _, _, _, _, ns, hsv = ab09md("C", "B", "N", n, m, p, A.copy(), B.copy(), C.copy(),
                                 alpha=alpha, nr=n, tol=0.0)
    hsv = np.asarray(hsv[:ns], float)
    nu = n - ns
    if order is None:
        keep = int(np.sum(hsv > hsv_threshold))
    else:
        if int(order) != order or not (0 <= order <= ns):
            raise ValueError(f"order must be an integer in 0..{ns} (stable states), got {order!r}")
        keep = int(order)
    if keep == ns:
        Kr = control.StateSpace(A, B, C, D)
    else:
        nr, Ar, Br, Cr, _, _ = ab09md("C", "B", "N", n, m, p, A.copy(), B.copy(), C.copy(),
                                      alpha=alpha, nr=nu + keep, tol=0.0)
        Kr = control.StateSpace(Ar[:nr, :nr], Br[:nr], Cr[:, :nr], D)
    bound = 2.0 * float(np.sum(hsv[keep:]))
    return ReductionResult(K=Kr, hsv=hsv, n_unstable=nu, n_kept_stable=keep, error_bound=bound)


def modal_realization(K: control.StateSpace) -> control.StateSpace:
    """Block-diagonal real (modal) form of ``K`` (7.2.2), via :func:`control.modal_form`.

    "The controllers are then put in block diagonal real form" (7.2.2) before
    the discretisation: 1x1 and 2x2 blocks on the diagonal of ``A`` (SLICOT
    MB03RD through :func:`control.modal_form`).

    Parameters
    ----------
    K : control.StateSpace
        Controller (continuous or discrete).

    Returns
    -------
    control.StateSpace
        Same transfer function, same time base; ``K`` itself if it has no state.
    """
    K = _ss(K, "K")
    if K.nstates == 0:
        return K
    Km, _ = control.modal_form(K)
    return control.StateSpace(Km.A, Km.B, Km.C, Km.D, K.dt)


def implement_controller(K: control.StateSpace, fs: float = FS_CFS,
                         hsv_threshold: float = 1e-4) -> tuple[control.StateSpace, ReductionResult]:
    """Reduce (HSV > threshold), put in modal form and ZOH-discretise a controller (7.2.2).

    Parameters
    ----------
    K : control.StateSpace
        Continuous controller from the synthesis.
    fs : float
        Controller rate [Hz] (default 200, the CFS computer of 6.5.1).
    hsv_threshold : float
        Hankel singular values kept (7.2.2: "greater than 1e-4").

    Returns
    -------
    Kd : control.StateSpace
        Discrete controller with ``dt = 1/fs``.
    red : ReductionResult
        Reduction details (HSVs, error bound).
    """
    red = reduce_controller(K, hsv_threshold)
    Kd = discretize(modal_realization(red.K), fs)
    return Kd, red


def highest_mode_hz(G: control.StateSpace) -> float:
    """Highest natural frequency [Hz] of the oscillatory (complex) poles of ``G``.

    Real poles are not "modes" and are ignored; 0 if there are none.  A
    200 Hz loop (6.5.1) cannot tell a mode above ``fs/2`` from an aliased one.

    Parameters
    ----------
    G : control.StateSpace
        Continuous plant.

    Returns
    -------
    float
        ``max |s| / (2 pi)`` over the complex poles.
    """
    lam = np.linalg.eigvals(np.asarray(G.A, float)) if G.nstates else np.zeros(0)
    osc = lam[np.abs(lam.imag) > 1e-9 * (1 + np.abs(lam))]
    return float(np.max(np.abs(osc)) / (2 * np.pi)) if osc.size else 0.0


@dataclass
class ClosedLoopResult:
    """Result of :func:`closed_loop_discrete`.

    Attributes
    ----------
    sys : control.StateSpace
        Discrete closed loop (dt = 1/fs) from the disturbance inputs to the
        performance outputs; states ``[plant, controller, delay]``.
    open_loop : control.StateSpace
        Discretised plant from the same inputs to the same outputs (no control).
    poles : ndarray
        Closed-loop poles (z-plane).
    stable : bool
        ``max|pole| < 1``.
    spectral_radius : float
        ``max|pole|``.
    omega : ndarray or None
        Frequency grid [rad/s] of the FRDs.
    frd, frd_open : ndarray or None
        Closed-/open-loop frequency response, shape ``(nf, ny, nu)``, at the
        sampling instants, ``z = exp(j omega / fs)``, for the disturbance
        entry chosen in :func:`closed_loop_discrete` (held or analogue).
    """

    sys: control.StateSpace
    open_loop: control.StateSpace
    poles: np.ndarray
    stable: bool
    spectral_radius: float
    omega: np.ndarray | None
    frd: np.ndarray | None
    frd_open: np.ndarray | None


def _analog_disturbance_frd(G, Gd, Kd, cu, my, du, py, w, delay, s):
    """Sampled response to a continuous sinusoidal disturbance (see
    :func:`closed_loop_discrete`, ``disturbance="analog"``)."""
    Hc = np.moveaxis(np.asarray(G(1j * w)).reshape(G.noutputs, G.ninputs, -1), -1, 0)
    Hd = discrete_frd(control.StateSpace(Gd.A, Gd.B[:, cu], Gd.C, Gd.D[:, cu], Gd.dt), w)
    Kf = discrete_frd(Kd, w)
    if delay:
        Kf = Kf * np.exp(-1j * w * Gd.dt)[:, None, None]
    L = s * Kf                                          # u = L y
    Gyd, Gzd = Hc[:, my][:, :, du], Hc[:, py][:, :, du]
    Gyu, Gzu = Hd[:, my], Hd[:, py]
    eye = np.eye(len(cu))
    u = np.linalg.solve(eye[None] - L @ Gyu, L @ Gyd)
    return Gzd + Gzu @ u, Gzd


def _idx(idx, n, what):
    out = list(range(n)) if idx is None else [int(i) for i in np.atleast_1d(idx)]
    if not out or any(i < 0 or i >= n for i in out):
        raise ValueError(f"{what}: channel indices must be in 0..{n - 1}, got {out}")
    return out


def discrete_frd(sys: control.StateSpace, omega: npt.ArrayLike) -> np.ndarray:
    """Frequency response of a discrete system at ``z = exp(j omega dt)`` (the 200 Hz loops of 7.2).

    Parameters
    ----------
    sys : control.StateSpace
        Discrete system with a numeric ``dt``.
    omega : array_like
        Frequencies [rad/s], strictly increasing.

    Returns
    -------
    ndarray, complex, shape (nf, ny, nu)
    """
    w = as_frequency_grid(omega)
    z = np.exp(1j * w * sys.dt)
    return np.moveaxis(np.asarray(sys(z)).reshape(sys.noutputs, sys.ninputs, -1), -1, 0)


def closed_loop_discrete(plant: control.StateSpace, Kd: control.StateSpace, *,
                         control_inputs: Sequence[int] | None = None,
                         measured_outputs: Sequence[int] | None = None,
                         disturbance_inputs: Sequence[int] | None = None,
                         performance_outputs: Sequence[int] | None = None,
                         omega: npt.ArrayLike | None = None, computation_delay: bool = True, sign: int = 1,
                         disturbance: str = "held") -> ClosedLoopResult:
    """Discrete controller on a continuous truth plant at the controller's rate.

    The plant is discretised exactly with a zero-order hold at ``Kd.dt``
    (:func:`control.sample_system`), so the loop is exact at the sampling
    instants.  With ``computation_delay`` the controller output computed from
    ``y[k]`` is applied at ``k+1`` (one-sample delay: the 200 Hz computer
    needs the sample period to compute, 6.5.1)::

        y[k]   = Cd x[k] + Dd u[k]
        v[k]   = Kd(y)[k]
        u[k+1] = sign * v[k]

    Parameters
    ----------
    plant : control.StateSpace
        Continuous truth plant (all actuator inputs, all sensor outputs).
    Kd : control.StateSpace
        Discrete controller (``Kd.dt > 0``), ``len(control_inputs)`` outputs
        and ``len(measured_outputs)`` inputs.
    control_inputs, measured_outputs : sequence of int, optional
        Plant channels used by the controller (default all).
    disturbance_inputs, performance_outputs : sequence of int, optional
        Channels of the evaluated closed loop (default: all inputs/outputs).
    omega : array_like, optional
        Frequencies [rad/s] for the FRDs (should stay below the Nyquist
        frequency ``pi*fs``).
    computation_delay : bool
        Include the one-sample delay (default True).
    sign : {1, -1}
        Feedback sign, ``u = sign * K y``.
    disturbance : {"held", "analog"}
        How the disturbance reaches the plant in ``frd``/``frd_open``.
        ``"held"`` (default): through the same zero-order hold as the
        control (a disturbance written by the computer's D/A); ``sys`` and
        ``open_loop`` are then exactly these FRDs.  ``"analog"``: a
        continuous sinusoid ``d(t) = exp(j w t)`` (a physical disturbance or
        an analogue signal generator), outputs read at the sampling
        instants.  The sampled response is then exactly at ``exp(j w k T)``:
        open loop ``G_zd(j w)``; closed loop
        ``G_zd(j w) + G_zu(z) u`` with
        ``u = (I - L(z) G_yu(z))^{-1} L(z) G_yd(j w)``, ``L = sign z^-1 Kd``
        (``z^-1`` only with the delay) and ``G_yu``, ``G_zu`` the ZOH
        equivalents (:func:`control.sample_system`, exact at the samples).
        The two differ where the plant has a large direct feed-through from
        the disturbance input: a held staircase puts its jumps straight into
        the sampled outputs (the proof-mass inputs of the CFS truth, whose
        force is flat above the local-loop poles, eq. 3.14).  Stability and
        the poles do not depend on this choice.

    Raises
    ------
    ValueError
        Controller dimensions that do not match the chosen channels, a
        continuous ``Kd``, a sampling rate below twice the highest modelled
        mode of the plant, or an unknown ``disturbance``.
    """
    G = _ss(plant, "plant")
    Kd = _ss(Kd, "Kd")
    if G.dt not in (0, None):
        raise ValueError("plant must be continuous-time (the truth model); it is discretised here")
    if not Kd.dt or Kd.dt is True:
        raise ValueError("Kd must be a discrete-time controller with a numeric dt (see discretize)")
    if sign not in (1, -1):
        raise ValueError(f"sign must be +1 or -1, got {sign!r}")
    if disturbance not in ("held", "analog"):
        raise ValueError(f"disturbance must be 'held' (through the D/A hold) or 'analog' (continuous), "
                         f"got {disturbance!r}")
    dt = float(Kd.dt)
    fs = 1.0 / dt
    fmax = highest_mode_hz(G)
    if fs < 2.0 * fmax:
        raise ValueError(
            f"sampling rate {fs:.4g} Hz is below twice the highest modelled mode "
            f"({fmax:.4g} Hz): the discrete loop would alias it"
        )
    cu = _idx(control_inputs, G.ninputs, "control_inputs")
    my = _idx(measured_outputs, G.noutputs, "measured_outputs")
    du = _idx(disturbance_inputs, G.ninputs, "disturbance_inputs")
    py = _idx(performance_outputs, G.noutputs, "performance_outputs")
    if Kd.ninputs != len(my) or Kd.noutputs != len(cu):
        raise ValueError(
            f"controller is {Kd.noutputs}x{Kd.ninputs} (outputs x inputs) but the loop needs "
            f"{len(cu)}x{len(my)} ({len(cu)} control inputs, {len(my)} measured outputs)"
        )
    Gd = control.sample_system(control.StateSpace(G.A, G.B, G.C, G.D), dt, method="zoh")
    Ap, Bp, Cp, Dp = (np.asarray(M, float) for M in (Gd.A, Gd.B, Gd.C, Gd.D))
    Bu, Bw = Bp[:, cu], Bp[:, du]
    Cy, Cz = Cp[my], Cp[py]
    Dyu, Dyw, Dzu, Dzw = Dp[np.ix_(my, cu)], Dp[np.ix_(my, du)], Dp[np.ix_(py, cu)], Dp[np.ix_(py, du)]
    Ak, Bk, Ck, Dk = (np.asarray(M, float) for M in (Kd.A, Kd.B, Kd.C, Kd.D))
    npl, nk, nu = Ap.shape[0], Ak.shape[0], len(cu)
    s = float(sign)
    if computation_delay:
        # states [x, xk, ud]; u[k] = ud[k]
        # y = Cy x + Dyu ud + Dyw w
        # xk+ = Ak xk + Bk y;  ud+ = s (Ck xk + Dk y)
        A = np.block([
            [Ap, np.zeros((npl, nk)), Bu],
            [Bk @ Cy, Ak, Bk @ Dyu],
            [s * Dk @ Cy, s * Ck, s * Dk @ Dyu],
        ])
        B = np.vstack([Bw, Bk @ Dyw, s * Dk @ Dyw])
        C = np.hstack([Cz, np.zeros((len(py), nk)), Dzu])
        D = Dzw
    else:
        # u = s (Ck xk + Dk y), y = Cy x + Dyu u + Dyw w  -> algebraic loop
        Lm = np.eye(nu) - s * Dk @ Dyu
        if np.linalg.cond(Lm) > 1e12:
            raise ValueError("I - Dk*Dyu is singular: the loop without delay is ill-posed")
        Li = np.linalg.inv(Lm)
        # u = Li s (Ck xk + Dk Cy x + Dk Dyw w)
        Ux, Uk, Uw = Li @ (s * Dk @ Cy), Li @ (s * Ck), Li @ (s * Dk @ Dyw)
        Yx, Yk, Yw = Cy + Dyu @ Ux, Dyu @ Uk, Dyw + Dyu @ Uw
        A = np.block([[Ap + Bu @ Ux, Bu @ Uk], [Bk @ Yx, Ak + Bk @ Yk]])
        B = np.vstack([Bw + Bu @ Uw, Bk @ Yw])
        C = np.hstack([Cz + Dzu @ Ux, Dzu @ Uk])
        D = Dzw + Dzu @ Uw
    CL = control.StateSpace(A, B, C, D, dt)
    OL = control.StateSpace(Ap, Bw, Cz, Dzw, dt)
    poles = np.linalg.eigvals(A) if A.size else np.zeros(0)
    rad = float(np.max(np.abs(poles))) if poles.size else 0.0
    frd = frd_open = w = None
    if omega is not None:
        w = as_frequency_grid(omega)
        if disturbance == "held":
            frd = discrete_frd(CL, w)
            frd_open = discrete_frd(OL, w)
        else:
            frd, frd_open = _analog_disturbance_frd(G, Gd, Kd, cu, my, du, py, w, computation_delay, s)
    return ClosedLoopResult(sys=CL, open_loop=OL, poles=poles, stable=rad < 1.0,
                            spectral_radius=rad, omega=w, frd=frd, frd_open=frd_open)
