"""Time-domain simulation of the docking under control (thesis Section 7.3.2).

Section 7.3.2 runs the 200 Hz controller while the secondary structure
(Str2) is bolted to the CFS: the plant switches from the free structures to
the docked one at one sample, the state carried across the switch by a map.
This module simulates that exactly at the samples:

* :func:`docking_simulation` -- the discrete closed loop of each phase
  (plant ZOH-discretised exactly, one-sample computation delay as in
  :func:`cfs_support.implementation.closed_loop_discrete`), stepped with numpy;
* the plants and state maps: :func:`append_secondary` (free plant: the
  primary with an undriven secondary appended), :func:`mdk_switch_map`
  (plastic impact of M, D, K structures), :func:`assemble_state_map`
  (switch map from blocks); for identified input/output models use
  :func:`cfs_support.docking.lft_docking_pair`.

Sign convention: ``u = sign * K y`` with ``sign = +1`` as in
:mod:`cfs_support.implementation`.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import warnings

import numpy as np
import numpy.typing as npt
import scipy.linalg as sla
import control

from .validation import as_finite_matrix
from .implementation import highest_mode_hz
from .lft import relative_condition
from .systems import make_ss, norm2, ss_matrices

__all__ = [
    "append_secondary",
    "mdk_switch_map",
    "assemble_state_map",
    "DockingSimulation",
    "docking_simulation",
]


def append_secondary(plant: control.StateSpace, secondary: control.StateSpace) -> control.StateSpace:
    """Free plant for :func:`docking_simulation`: ``plant`` and an undriven ``secondary``.

    States ``(x_plant, x_secondary)``; inputs: ``plant``'s; outputs:
    ``plant``'s then ``secondary``'s (e.g. Str2's accelerometers, zero while
    it rests before the docking).  ``secondary``'s inputs are dropped (it
    is not driven before docking); the result has the same channels as a
    docked truth model whose extra outputs are the secondary's sensors.

    Parameters
    ----------
    plant, secondary : control.StateSpace
        Continuous-time systems.

    Returns
    -------
    control.StateSpace
    """
    G = _cont_plant(plant, "plant")
    S = _cont_plant(secondary, "secondary")
    A, B, C, D = ss_matrices(G)
    As, _, Cs, _ = ss_matrices(S)
    n, ns = A.shape[0], As.shape[0]
    Af = sla.block_diag(A, As).reshape(n + ns, n + ns)
    Bf = np.vstack([B, np.zeros((ns, B.shape[1]))])
    Cf = sla.block_diag(C, Cs).reshape(C.shape[0] + Cs.shape[0], n + ns)
    Df = np.vstack([D, np.zeros((Cs.shape[0], D.shape[1]))])
    return make_ss(Af, Bf, Cf, Df, 0, inputs=list(G.input_labels),
                    outputs=list(G.output_labels) + [f"sec_{s}" for s in S.output_labels])


def mdk_switch_map(L: npt.ArrayLike, M: npt.ArrayLike | None = None) -> np.ndarray:
    """State map at a docking of M, D, K structures (state ``(q, q')`` both sides).

    The free structures have coordinates ``q_f`` (both structures stacked),
    the docked one ``r`` with ``q_f = L r`` (e.g. ``L`` of
    :func:`cfs_support.truth.bolted_assembly`, or ``[L1; L2]`` of
    :func:`cfs_support.assembly.join_mdk`).  At the switch
    ``r = Pm q_f`` and ``r' = Pm q_f'`` with

    * ``M`` given: ``Pm = (L^T M L)^-1 L^T M`` -- the perfectly inelastic
      (plastic) impact: generalised momentum ``L^T M q'`` is conserved
      (``L^T M L r' = L^T M q_f'``), kinetic energy is lost;
    * ``M`` None: ``Pm = pinv(L)`` (least squares; ``L^T`` for an
      orthonormal ``L``).

    If the free state already satisfies the constraint (``q_f = L r``,
    the structures touch with equal velocity), both maps give it exactly.

    Parameters
    ----------
    L : array_like (n_free, n_docked)
    M : array_like (n_free, n_free), optional
        Mass matrix of the free structures (block diagonal).

    Returns
    -------
    ndarray (2 n_docked, 2 n_free)
        ``blockdiag(Pm, Pm)``; embed it with :func:`assemble_state_map` when
        the plants have more states (actuator loops, filters) or another order.
    """
    L = as_finite_matrix(np.asarray(L, dtype=float), name="L")
    nf, nd = L.shape
    if nd > nf:
        raise ValueError(f"L must be tall (n_free x n_docked), got {nf} x {nd}")
    if np.linalg.matrix_rank(L) < nd:
        raise ValueError("L does not have full column rank: the docked coordinates are not independent")
    if M is None:
        Pm = np.linalg.pinv(L)
    else:
        M = as_finite_matrix(np.asarray(M, dtype=float), name="M", shape=(nf, nf))
        Mr = L.T @ M @ L
        try:
            np.linalg.cholesky(0.5 * (Mr + Mr.T))
        except np.linalg.LinAlgError:
            raise ValueError("L^T M L is not positive definite: M must be a mass matrix") from None
        Pm = np.linalg.solve(Mr, L.T @ M)
    return sla.block_diag(Pm, Pm)


def assemble_state_map(n_docked: int, n_free: int,
                       pieces: Sequence[tuple[Sequence[int], Sequence[int], npt.ArrayLike | str]]) -> np.ndarray:
    """Build a ``(n_docked, n_free)`` switch map from blocks.

    Parameters
    ----------
    n_docked, n_free : int
        State dimensions of the docked and the free plant.
    pieces : sequence of (rows, cols, matrix)
        ``rows`` (docked state indices), ``cols`` (free state indices) and a
        ``len(rows) x len(cols)`` matrix (or the string ``"identity"``);
        e.g. for the CFS truth with Str2 appended:
        ``[(r_q_and_v, q_and_v_cols, mdk_switch_map(L, M)), (pm_rows, pm_cols, "identity")]``.
        Docked states covered by no piece start at zero.

    Returns
    -------
    ndarray (n_docked, n_free)
    """
    T = np.zeros((int(n_docked), int(n_free)))
    for k, piece in enumerate(pieces):
        try:
            rows, cols, X = piece
        except (TypeError, ValueError):
            raise ValueError(f"pieces[{k}] must be (rows, cols, matrix)") from None
        rows = np.atleast_1d(np.asarray(rows, dtype=int))
        cols = np.atleast_1d(np.asarray(cols, dtype=int))
        if rows.size and (rows.min() < 0 or rows.max() >= n_docked):
            raise ValueError(f"pieces[{k}]: rows out of range 0..{n_docked - 1}")
        if cols.size and (cols.min() < 0 or cols.max() >= n_free):
            raise ValueError(f"pieces[{k}]: cols out of range 0..{n_free - 1}")
        if isinstance(X, str):
            if X != "identity" or rows.size != cols.size:
                raise ValueError(f"pieces[{k}]: 'identity' needs len(rows) == len(cols)")
            X = np.eye(rows.size)
        X = as_finite_matrix(np.asarray(X, dtype=float), name=f"pieces[{k}] matrix",
                             shape=(rows.size, cols.size))
        T[np.ix_(rows, cols)] += X
    return T


@dataclass
class DockingSimulation:
    """Result of :func:`docking_simulation`.

    Attributes
    ----------
    t : ndarray (N+1,)
        Sample instants [s], ``t[k] = k/fs``.
    y : ndarray (N+1, p)
        All plant outputs (free plant for ``k < k_switch``, docked from
        ``k_switch`` on).
    u : ndarray (N+1, nu)
        Control inputs applied to the plant (held over each sample).
    x_free : ndarray (k_switch+1, n_free)
        Free-plant state for ``k = 0..k_switch`` (the last row is the state
        at the switch instant, before mapping).
    x_docked : ndarray (N-k_switch+1, n_docked)
        Docked-plant state for ``k = k_switch..N`` (first row =
        ``switch_map @ x_free[-1]``).
    x_controller : ndarray (N+1, nk)
    k_switch : int
    t_switch : float
        Actual switch instant ``k_switch/fs`` (``t0`` rounded to a sample).
    closed_loop_free, closed_loop_docked : control.StateSpace
        Discrete closed loops (state ``[x, x_K, u_delay]``, inputs
        ``[d, noise]``, outputs ``[y, u]``).
    stable_free, stable_docked : bool
        Spectral radius of each closed loop < 1.
    """

    t: np.ndarray
    y: np.ndarray
    u: np.ndarray
    x_free: np.ndarray
    x_docked: np.ndarray
    x_controller: np.ndarray
    k_switch: int
    t_switch: float
    closed_loop_free: control.StateSpace
    closed_loop_docked: control.StateSpace
    stable_free: bool
    stable_docked: bool

    def rms(self, t_start: float | None = None, t_stop: float | None = None,
            channels: Sequence[int] | None = None) -> np.ndarray:
        """RMS of the recorded outputs over ``t_start <= t <= t_stop`` (per channel).

        E.g. ``sim.rms(None, sim.t_switch)`` against ``sim.rms(sim.t_switch)``
        for the response before and after the docking.
        """
        a = -np.inf if t_start is None else float(t_start)
        b = np.inf if t_stop is None else float(t_stop)
        sel = (self.t >= a - 1e-12) & (self.t <= b + 1e-12)
        if not np.any(sel):
            raise ValueError(f"no sample in [{t_start}, {t_stop}] (t = {self.t[0]}..{self.t[-1]} s)")
        Y = self.y[sel] if channels is None else self.y[sel][:, _idx_list(channels, self.y.shape[1], "channels")]
        return np.sqrt(np.mean(Y ** 2, axis=0))


def _idx_list(idx, n, what, default_all=True):
    if idx is None:
        return list(range(n)) if default_all else []
    out = [int(i) for i in np.atleast_1d(idx)]
    if any(i < 0 or i >= n for i in out):
        raise ValueError(f"{what}: channel indices must be in 0..{n - 1}, got {out}")
    return out


def _cl_matrices(Gd, Kd, cu, my, du, s, delay):
    """Closed-loop discrete matrices; inputs [d, noise], outputs [y_all, u]."""
    Ap, Bp, Cp, Dp = (np.asarray(M, float) for M in (Gd.A, Gd.B, Gd.C, Gd.D))
    Ak, Bk, Ck, Dk = (np.asarray(M, float) for M in (Kd.A, Kd.B, Kd.C, Kd.D))
    n, nk, nu, ny, nd, p = Ap.shape[0], Ak.shape[0], len(cu), len(my), len(du), Cp.shape[0]
    Bu, Bw = Bp[:, cu], Bp[:, du]
    Du, Dw = Dp[:, cu], Dp[:, du]               # all outputs
    Cy, Dyu, Dyw = Cp[my], Dp[np.ix_(my, cu)], Dp[np.ix_(my, du)]
    En = np.eye(ny)                              # measurement noise on y_meas
    if delay:
        A = np.block([[Ap, np.zeros((n, nk)), Bu],
                      [Bk @ Cy, Ak, Bk @ Dyu],
                      [s * Dk @ Cy, s * Ck, s * Dk @ Dyu]])
        B = np.block([[Bw, np.zeros((n, ny))],
                      [Bk @ Dyw, Bk @ En],
                      [s * Dk @ Dyw, s * Dk @ En]])
        C = np.block([[Cp, np.zeros((p, nk)), Du],
                      [np.zeros((nu, n + nk)), np.eye(nu)]])
        D = np.block([[Dw, np.zeros((p, ny))], [np.zeros((nu, nd + ny))]])
        return A, B, C, D
    Lm = np.eye(nu) - s * Dk @ Dyu
    if relative_condition(Lm, 1.0 + norm2(s * Dk @ Dyu)) > 1e12:
        raise ValueError("I - Dk*Dyu is singular: the loop without computation delay is ill-posed")
    Li = np.linalg.inv(Lm)
    Ux, Uk = Li @ (s * Dk @ Cy), Li @ (s * Ck)
    Uw, Un = Li @ (s * Dk @ Dyw), Li @ (s * Dk @ En)
    Yx, Yk, Yw, Yn = Cy + Dyu @ Ux, Dyu @ Uk, Dyw + Dyu @ Uw, En + Dyu @ Un
    A = np.block([[Ap + Bu @ Ux, Bu @ Uk], [Bk @ Yx, Ak + Bk @ Yk]])
    B = np.block([[Bw + Bu @ Uw, Bu @ Un], [Bk @ Yw, Bk @ Yn]])
    C = np.block([[Cp + Du @ Ux, Du @ Uk], [Ux, Uk]])
    D = np.block([[Dw + Du @ Uw, Du @ Un], [Uw, Un]])
    return A, B, C, D


def _cont_plant(G, name):
    if isinstance(G, control.TransferFunction):
        G = control.ss(G)
    if not isinstance(G, control.StateSpace):
        raise TypeError(f"{name} must be a continuous control.StateSpace, got {type(G).__name__}")
    if G.isdtime(strict=True):
        raise ValueError(f"{name} must be continuous-time (it is discretised exactly by ZOH here)")
    for M, nm in ((G.A, "A"), (G.B, "B"), (G.C, "C"), (G.D, "D")):
        if not np.all(np.isfinite(np.asarray(M, float))):
            raise ValueError(f"{name}.{nm} contains NaN or inf")
    return G


def _signal(sig, t, ncols, name):
    """Sampled signal (N+1, ncols) from None, an array or a callable of t."""
    N1 = t.size
    if sig is None:
        return np.zeros((N1, ncols))
    if callable(sig):
        vals = np.asarray(sig(t), dtype=float)
    else:
        vals = np.asarray(sig, dtype=float)
    if vals.ndim == 1 and ncols == 1:
        vals = vals[:, None]
    if vals.shape != (N1, ncols):
        raise ValueError(
            f"{name} must have shape (len(t), {ncols}) = ({N1}, {ncols}) (one row per "
            f"sample), got {vals.shape}"
        )
    if not np.all(np.isfinite(vals)):
        raise ValueError(f"{name} contains NaN or inf")
    return vals


def docking_simulation(plant_free: control.StateSpace, plant_docked: control.StateSpace, Kd: control.StateSpace,
                       fs: float = 200.0, *, t0: float, t_end: float,
                       disturbance: npt.ArrayLike | Callable[[np.ndarray], npt.ArrayLike] | None = None,
                       disturbance_inputs: Sequence[int] | None = None,
                       control_inputs: Sequence[int] | None = None,
                       measured_outputs: Sequence[int] | None = None,
                       switch_map: npt.ArrayLike | None = None, x0: npt.ArrayLike | None = None,
                       measurement_noise: npt.ArrayLike | Callable[[np.ndarray], npt.ArrayLike] | None = None,
                       computation_delay: bool = True, sign: int = 1,
                       alias_check: str = "error") -> DockingSimulation:
    """200 Hz closed-loop simulation while the secondary structure docks (7.3).

    The controller runs throughout; the plant is ``plant_free`` up to the
    sample instant ``k_switch = round(t0 fs)`` and ``plant_docked`` from it
    on, its state initialised as ``x_docked[k_switch] = switch_map @
    x_free[k_switch]``.  Both plants are discretised exactly by a zero-order
    hold at ``fs`` (inputs held between samples, as by the D/A converter);
    with ``computation_delay`` the controller output computed from
    ``y[k]`` is applied from sample ``k+1`` on (like
    :func:`cfs_support.implementation.closed_loop_discrete`)::

        y[k]   = C x[k] + D_u u[k] + D_d d[k]
        v[k]   = Kd(y[meas] + noise)[k]
        u[k+1] = sign * v[k]

    Implemented as a plain numpy loop over the samples on the closed-loop
    matrices of each phase (thousands of steps take milliseconds).

    Parameters
    ----------
    plant_free, plant_docked : control.StateSpace
        Continuous plants with the *same* inputs and outputs (same physical
        channels, same order) -- e.g. from :func:`lft_docking_pair`, or the
        CFS truth with the free Str2 appended (``control.append``) and the
        bolted truth, with a :func:`mdk_switch_map`-based state map.
    Kd : control.StateSpace
        Discrete controller, ``dt = 1/fs``, ``len(control_inputs)`` outputs
        and ``len(measured_outputs)`` inputs.
    fs : float
        Sampling rate [Hz] (default 200, the CFS computer, 6.5.1).
    t0 : float
        Docking instant [s] (rounded to the nearest sample; 0 <= t0 <= t_end).
    t_end : float
        End of the simulation [s].
    disturbance : array_like (N+1, nd) or callable, optional
        Disturbance at ``disturbance_inputs`` per sample ``t[k] = k/fs``
        (held over the sample), or ``f(t) -> (N+1, nd)``.  Default zero.
    disturbance_inputs : sequence of int, optional
        Plant inputs where the disturbance acts (default: none unless a
        disturbance is given, then the control inputs).
    control_inputs, measured_outputs : sequence of int, optional
        Channels used by the controller (default all inputs / outputs).
    switch_map : array_like (n_docked, n_free), optional
        State map at the switch; default the identity (only if both plants
        have the same number of states).
    x0 : array_like (n_free,), optional
        Initial free-plant state (default zero).  Controller and delay start
        at zero.
    measurement_noise : array_like (N+1, n_meas) or callable, optional
        Added to the measured outputs (not to the recorded ``y``).
    computation_delay : bool
        One-sample delay on the controller output (default True).
    sign : {1, -1}
        ``u = sign * Kd y``.
    alias_check : {"error", "warn", "off"}
        What to do if ``fs`` is below twice the highest modelled mode of a
        plant.  The exact ZOH discretisation stays exact at the samples, but
        the sampled loop cannot tell such a mode from an aliased one.
        Truth models with very stiff modes far above the band (e.g. the CFS
        with Str2 bolted on has a ~390 Hz Str2 mode) need ``"warn"`` or
        ``"off"``, a conscious choice.

    Returns
    -------
    DockingSimulation

    Raises
    ------
    ValueError
        Controller dimensions that do not match the channels, a controller
        sample time other than ``1/fs``, a sampling rate below twice the
        highest modelled mode of either plant, plants with different
        channels, a switch map of the wrong shape, ``t0`` outside
        ``[0, t_end]``, signals of the wrong shape or with NaN.
    """
    Gf = _cont_plant(plant_free, "plant_free")
    Gk = _cont_plant(plant_docked, "plant_docked")
    if not isinstance(Kd, control.StateSpace):
        if isinstance(Kd, control.TransferFunction):
            Kd = control.ss(Kd)
        else:
            raise TypeError(f"Kd must be a discrete control.StateSpace, got {type(Kd).__name__}")
    if not Kd.isdtime(strict=True) or Kd.dt is True:
        raise ValueError("Kd must be a discrete-time controller with a numeric dt (see "
                         "implementation.discretize)")
    if not (np.isfinite(fs) and fs > 0):
        raise ValueError(f"fs must be a positive sampling rate in Hz, got {fs!r}")
    dt = 1.0 / float(fs)
    if not np.isclose(float(Kd.dt), dt, rtol=1e-9, atol=0):
        raise ValueError(f"controller sample time Kd.dt={Kd.dt!r} s does not match fs={fs!r} Hz "
                         f"(1/fs = {dt!r} s)")
    if sign not in (1, -1):
        raise ValueError(f"sign must be +1 or -1, got {sign!r}")
    if alias_check not in ("error", "warn", "off"):
        raise ValueError(f"alias_check must be 'error', 'warn' or 'off', got {alias_check!r}")
    for G, nm in ((Gf, "plant_free"), (Gk, "plant_docked")):
        fmax = highest_mode_hz(G)
        if alias_check != "off" and fs < 2.0 * fmax:
            msg = (f"sampling rate {fs:.4g} Hz is below twice the highest modelled mode of {nm} "
                   f"({fmax:.4g} Hz): the discrete loop would alias it")
            if alias_check == "error":
                raise ValueError(msg + " (alias_check='warn' or 'off' to simulate anyway)")
            warnings.warn(msg, RuntimeWarning, stacklevel=2)
    if (Gf.ninputs, Gf.noutputs) != (Gk.ninputs, Gk.noutputs):
        raise ValueError(
            f"plant_free has {Gf.ninputs} inputs / {Gf.noutputs} outputs but plant_docked has "
            f"{Gk.ninputs} / {Gk.noutputs}: both must have the same channels"
        )
    m, p = Gf.ninputs, Gf.noutputs
    cu = _idx_list(control_inputs, m, "control_inputs")
    my = _idx_list(measured_outputs, p, "measured_outputs")
    if not cu or not my:
        raise ValueError("control_inputs and measured_outputs must not be empty")
    if disturbance_inputs is None:
        du = list(cu) if disturbance is not None else []
    else:
        du = _idx_list(disturbance_inputs, m, "disturbance_inputs")
    if Kd.ninputs != len(my) or Kd.noutputs != len(cu):
        raise ValueError(
            f"controller is {Kd.noutputs}x{Kd.ninputs} (outputs x inputs) but the loop needs "
            f"{len(cu)}x{len(my)} ({len(cu)} control inputs, {len(my)} measured outputs)"
        )
    if not (np.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end must be a positive time [s], got {t_end!r}")
    if not (np.isfinite(t0) and 0 <= t0 <= t_end):
        raise ValueError(f"t0={t0!r} must lie in [0, t_end={t_end!r}]")
    N = int(round(t_end * fs))
    k0 = int(round(t0 * fs))
    k0 = min(max(k0, 0), N)
    t = np.arange(N + 1) * dt
    nfr, ndk = Gf.nstates, Gk.nstates
    if switch_map is None:
        if nfr != ndk:
            raise ValueError(
                f"plant_free has {nfr} states and plant_docked {ndk}: give switch_map "
                f"({ndk} x {nfr}), e.g. from mdk_switch_map / assemble_state_map"
            )
        T = np.eye(ndk)
    else:
        T = as_finite_matrix(np.asarray(switch_map, dtype=float), name="switch_map",
                             shape=(ndk, nfr))
    xf0 = np.zeros(nfr) if x0 is None else np.asarray(x0, dtype=float).reshape(-1)
    if xf0.shape != (nfr,) or not np.all(np.isfinite(xf0)):
        raise ValueError(f"x0 must be a finite vector of length {nfr} (free-plant states)")
    d = _signal(disturbance, t, len(du), "disturbance")
    nz = _signal(measurement_noise, t, len(my), "measurement_noise")
    wv = np.hstack([d, nz])

    mats = []
    for G in (Gf, Gk):
        Gd = control.sample_system(control.StateSpace(G.A, G.B, G.C, G.D), dt, method="zoh")
        mats.append(_cl_matrices(Gd, Kd, cu, my, du, float(sign), computation_delay))
    nk, nu = Kd.nstates, len(cu)
    nextra = nk + (nu if computation_delay else 0)
    cls = [control.StateSpace(A, B, C, D, dt) for A, B, C, D in mats]
    stab = [(np.max(np.abs(np.linalg.eigvals(A))) < 1.0) if A.size else True
            for A, _, _, _ in mats]

    def run(A, B, C, D, xi0, ks):
        X = np.empty((ks.size, xi0.size))
        X[0] = xi0
        BW = wv[ks] @ B.T
        for j in range(ks.size - 1):
            X[j + 1] = A @ X[j] + BW[j]
        Y = X @ C.T + wv[ks] @ D.T
        return X, Y

    xi0 = np.concatenate([xf0, np.zeros(nextra)])
    X1, Y1 = run(*mats[0], xi0, np.arange(0, k0 + 1))
    xi_sw = np.concatenate([T @ X1[-1, :nfr], X1[-1, nfr:]])
    X2, Y2 = run(*mats[1], xi_sw, np.arange(k0, N + 1))
    Y = np.vstack([Y1[:-1], Y2])
    xc = np.vstack([X1[:-1, nfr:nfr + nk], X2[:, ndk:ndk + nk]])
    return DockingSimulation(
        t=t, y=Y[:, :p], u=Y[:, p:], x_free=X1[:, :nfr], x_docked=X2[:, :ndk],
        x_controller=xc, k_switch=k0, t_switch=k0 * dt,
        closed_loop_free=cls[0], closed_loop_docked=cls[1],
        stable_free=bool(stab[0]), stable_docked=bool(stab[1]))
