"""The Chapter 7 controller design flow on identified models.

Thesis Chapter 7 designs every controller on *identified* models
(Chapter 3 for the CFS, 5.5 for Str2), synthesises it in continuous time
(6.3-6.5), reduces it, puts it in block-diagonal real form, discretises it
with a zero-order hold at 200 Hz (7.2.2) and runs it on the structure.  This
module strings the existing pieces together so that notebooks 06 and 07 call
one function per step:

* :func:`identify_cfs_model` -- the two-stage modal fit of notebook 06
  (voice-coil columns first, then the proof-mass column with its actuator
  poles, eq. 5.2) on measured FRFs;
* :func:`design_controller` -- :func:`cfs_support.synthesis.synthesis_setup`
  plus :func:`cfs_support.dk.dk_iteration` (``n_iter=1`` is plain
  sub-optimal H-infinity synthesis with a mu analysis of the result);
* :func:`implement_and_evaluate` -- reduction, ZOH and the discrete closed
  loop with the one-sample computation delay on a plant that is **passed
  in** (the truth in the notebooks; this module never imports the truth
  simulators);
* :func:`clamp_channels_frd` -- a bolted (clamped) port from measured
  free-port accelerances (Schur complement, used for the Str2 bolt);
* :func:`double_differentiator_fit` -- how close a response is to the
  rigid-body ``c * omega^2`` limit of 7.2.3;
* :func:`residualize_fast_modes` -- drop truth modes above the Nyquist
  frequency (statically) so that a 200 Hz loop can be closed on them.
"""
from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt
import control

from .validation import as_frd_array, as_frequency_grid
from .dk import DKResult, dk_iteration
from .identification import fit_modal
from .implementation import ClosedLoopResult, ReductionResult, closed_loop_discrete, implement_controller
from .modal import ModalModel
from .synthesis import SynthesisSetup, synthesis_setup

__all__ = [
    "identify_cfs_model",
    "Design",
    "design_controller",
    "Implemented",
    "implement_and_evaluate",
    "clamp_channels_frd",
    "DoubleDifferentiatorFit",
    "double_differentiator_fit",
    "rigid_body_headroom",
    "residualize_fast_modes",
]


def identify_cfs_model(omega: npt.ArrayLike, H: npt.ArrayLike, n_modes: int = 9, *,
                       voice_coil_columns: Sequence[int] = (0, 1, 2), proof_mass_column: int | Sequence[int] = 3,
                       max_nfev: int = 200, stage1: ModalModel | None = None, progress: bool = False) -> ModalModel:
    """Two-stage modal identification of the CFS (Chapter 3; notebook 06).

    Stage 1 fits the voice-coil columns (inertance form, ``n_modes`` modes);
    stage 2 adds the proof-mass column with the actuator term of eq. (5.2),
    ``m s^2 / ((s + p1)(s + p2))``, starting from stage 1, the columns
    weighted by the inverse of their RMS magnitude (the proof-mass numbers,
    displacement input, would otherwise swamp the voice coils).

    Parameters
    ----------
    omega : array_like (nf,)
        Frequencies [rad/s].
    H : array_like (nf, ny, nu)
        Measured FRFs; the columns named below are used.
    n_modes : int
    voice_coil_columns : sequence of int
    proof_mass_column : int, sequence of int, or None
        Column(s) of the proof-mass inputs; ``None`` stops after stage 1.
    max_nfev : int
        Function evaluations per stage.
    stage1 : ModalModel, optional
        Skip stage 1 and start stage 2 from this model's modes and its
        first ``len(voice_coil_columns)`` input weights (e.g. an earlier
        identification, to add proof-mass columns cheaply).
    progress : bool

    Returns
    -------
    ModalModel
        Inputs: the voice-coil columns, then the proof-mass column(s).
    """
    w = as_frequency_grid(omega)
    H = as_frd_array(H, nf=w.size, name="H")
    vc = [int(i) for i in voice_coil_columns]
    if not vc or any(i < 0 or i >= H.shape[2] for i in vc):
        raise ValueError(f"voice_coil_columns must index the {H.shape[2]} input columns, got {vc}")
    pms = []
    if proof_mass_column is not None:
        pms = [int(i) for i in np.atleast_1d(proof_mass_column)]
        if not pms or any(i < 0 or i >= H.shape[2] or i in vc for i in pms) or len(set(pms)) != len(pms):
            raise ValueError(f"proof_mass_column must name other input columns (0..{H.shape[2] - 1}), got {pms}")
    if stage1 is None:
        m = fit_modal(w, H[:, :, vc], n_modes, allow_unstable=True, max_nfev=max_nfev, progress=progress).model
    else:
        if not isinstance(stage1, ModalModel) or stage1.ny != H.shape[1] or stage1.nu < len(vc):
            raise ValueError(f"stage1 must be a ModalModel with {H.shape[1]} outputs and at least {len(vc)} inputs")
        n_modes = stage1.n_modes
        m = ModalModel(f=stage1.f, zeta=stage1.zeta, c=stage1.c, b=stage1.b[:, :len(vc)],
                       residual=stage1.residual[:, :len(vc)])
    if not pms:
        return m
    Hs = H[:, :, vc + pms]
    ny, nv, npm = H.shape[1], len(vc), len(pms)
    start = ModalModel(f=m.f, zeta=m.zeta, c=m.c, b=np.hstack([m.b, np.zeros((n_modes, npm))]),
                       residual=np.hstack([m.residual, np.zeros((ny, npm))]),
                       actuator_inputs=tuple(range(nv, nv + npm)),
                       actuator_poles=np.tile([2.0 * w[-1], 4.0 * w[-1]], (npm, 1)))
    col_weight = 1.0 / np.sqrt(np.mean(np.abs(Hs) ** 2, axis=0))
    fit_all = fit_modal(w, Hs, initial=start, weight=col_weight, fit_actuator_poles=True,
                        max_nfev=max_nfev, progress=progress)
    return fit_all.model


@dataclass
class Design:
    """Result of :func:`design_controller`.

    Attributes
    ----------
    setup : SynthesisSetup
    dk : DKResult
    K : control.StateSpace
        The kept (smallest mu peak) continuous controller, ``u = K y``.
    mu_peak : float
        Its mu upper-bound peak on the analysis grid.
    """

    setup: SynthesisSetup
    dk: DKResult
    K: control.StateSpace
    mu_peak: float


def design_controller(plant: control.StateSpace, omega_mu: npt.ArrayLike, *, n_iter: int = 1, order: int = 0,
                      rho_max: float = 0.45, corner_range: float = 3.0, structural: dict | None = None,
                      progress: bool = False, **setup_kw: object) -> Design:
    """Synthesis setup (Figs. 6.9-6.10) + D-K iteration (6.3.4) on a model.

    Parameters
    ----------
    plant : control.StateSpace
        Identified nominal model (or ``P_hat`` of the docking uncertainty,
        7.3.1, with ``structural`` naming its docking channels).
    omega_mu : array_like
        mu / D-scale grid [rad/s].
    n_iter : int
        K-steps (1: plain sub-optimal H-infinity synthesis, ``D = I``).
    order : int
        D-scale fit order.
    rho_max : float
        ``rho(X Y)/gamma^2`` bound of each K-step (6.5.3 rule of thumb 0.45).
    corner_range : float
        D-fit corners within this factor of the grid.
    structural : dict, optional
        Passed to :func:`cfs_support.synthesis.synthesis_setup`.
    **setup_kw
        The other keywords of :func:`cfs_support.synthesis.synthesis_setup`.

    Returns
    -------
    Design
    """
    setup = synthesis_setup(plant, structural=structural, **setup_kw)
    dk = dk_iteration(setup, omega_mu, n_iter=n_iter, order=order, hinf_options={"rho_max": rho_max},
                      fit_options={"corner_range": corner_range}, progress=progress)
    return Design(setup=setup, dk=dk, K=dk.K, mu_peak=float(dk.mu_peak))


@dataclass
class Implemented:
    """Result of :func:`implement_and_evaluate`.

    Attributes
    ----------
    Kd : control.StateSpace
        Reduced, modal-form, ZOH-discretised controller.
    reduction : ReductionResult
    loop : ClosedLoopResult
        Discrete closed loop on the given plant (one-sample delay).
    n_states_before, n_states_after : int
    """

    Kd: control.StateSpace
    reduction: ReductionResult
    loop: ClosedLoopResult
    n_states_before: int
    n_states_after: int


def implement_and_evaluate(K: control.StateSpace, plant: control.StateSpace, *, fs: float = 200.0,
                           hsv_threshold: float = 1e-4, Kd: control.StateSpace | None = None,
                           **loop_kw: object) -> Implemented:
    """7.2.2 implementation of ``K`` and its discrete closed loop on ``plant``.

    Parameters
    ----------
    K : control.StateSpace
        Continuous controller.
    plant : control.StateSpace
        Continuous plant to evaluate on (the truth in the notebooks; passed
        in, never imported here).
    fs : float
        Controller rate [Hz].
    hsv_threshold : float
        Keep Hankel singular values above this (7.2.2: 1e-4).
    Kd : control.StateSpace, optional
        Already implemented controller (skips the reduction; e.g. the same
        controller on a second plant).
    **loop_kw
        Passed to :func:`cfs_support.implementation.closed_loop_discrete`.

    Returns
    -------
    Implemented
    """
    if Kd is None:
        Kd, red = implement_controller(K, fs=fs, hsv_threshold=hsv_threshold)
    else:
        red = None
    loop = closed_loop_discrete(plant, Kd, **loop_kw)
    return Implemented(Kd=Kd, reduction=red, loop=loop, n_states_before=int(K.nstates),
                       n_states_after=int(Kd.nstates))


def clamp_channels_frd(H: npt.ArrayLike, keep: Sequence[int], clamp: Sequence[int]) -> np.ndarray:
    """Accelerance of a port whose ``clamp`` channels are held fixed (a bolt).

    With the colocated accelerance ``a = H f`` partitioned into kept (``k``)
    and clamped (``c``) channels, holding ``a_c = 0`` needs
    ``f_c = -H_cc^{-1} H_ck f_k``, so ``a_k = (H_kk - H_kc H_cc^{-1} H_ck) f_k``
    (a Schur complement, frequency by frequency).  Used to turn the
    free-rotation Case-3 Str2 measurement (5.7) into the rotation-clamped
    model of the bolt (5.5.4).

    Parameters
    ----------
    H : array_like (nf, n, n)
        Square colocated FRD.
    keep, clamp : sequence of int
        Disjoint channel index sets.

    Returns
    -------
    ndarray (nf, len(keep), len(keep))
    """
    H = as_frd_array(H, name="H")
    n = H.shape[1]
    if H.shape[2] != n:
        raise ValueError(f"H must be square (colocated port), got {H.shape[1]}x{H.shape[2]}")
    k = [int(i) for i in keep]
    c = [int(i) for i in clamp]
    if not k or set(k) & set(c) or any(i < 0 or i >= n for i in k + c):
        raise ValueError(f"keep {k} and clamp {c} must be disjoint, non-empty index sets in 0..{n - 1}")
    if not c:
        return H[:, k][:, :, k].copy()
    Hcc = H[:, c][:, :, c]
    cond = np.linalg.cond(Hcc)
    if np.any(~np.isfinite(cond)) or np.any(cond > 1e12):
        j = int(np.argmax(~np.isfinite(cond) | (cond > 1e12)))
        raise ValueError(f"H_cc (clamped channels) is singular at frequency index {j}")
    X = np.linalg.solve(Hcc, H[:, c][:, :, k])
    return H[:, k][:, :, k] - H[:, k][:, :, c] @ X


@dataclass
class DoubleDifferentiatorFit:
    """Result of :func:`double_differentiator_fit`.

    Attributes
    ----------
    gain : float
        ``c`` of the best fit ``c * omega^2`` (log least squares).
    slope : float
        Slope of the free log-log line fit (2 = double differentiator).
    rms_db, max_db : float
        RMS and largest deviation [dB] of the data from ``c * omega^2``.
    """

    gain: float
    slope: float
    rms_db: float
    max_db: float


def _magnitude_curve(omega, magnitude):
    """Validated frequency grid and positive magnitude curve of the same length."""
    w = as_frequency_grid(omega)
    m = np.asarray(magnitude, dtype=float)
    if m.shape != w.shape:
        raise ValueError(f"magnitude has shape {m.shape}, expected {w.shape} (one value per frequency)")
    if not np.all(np.isfinite(m)) or np.any(m <= 0):
        raise ValueError("magnitude must be finite and positive")
    return w, m


def double_differentiator_fit(omega: npt.ArrayLike, magnitude: npt.ArrayLike,
                              band: tuple[float, float] | None = None) -> DoubleDifferentiatorFit:
    """How close a magnitude curve is to a double differentiator ``c omega^2``.

    7.2.3: "The response of the system appears to be approaching that of a
    double differentiator.  This corresponds to a two zero rollup of a
    rigid structural system excited by the proof mass actuator dynamics."
    The fit is in log magnitude: ``log c = mean(log|H| - 2 log omega)``; the
    deviations are in dB.  Also the free slope of a straight-line fit of
    ``log|H|`` against ``log omega``.

    Parameters
    ----------
    omega : array_like (nf,)
    magnitude : array_like (nf,)
        Positive magnitudes (e.g. an RMS sum).
    band : (float, float), optional
        Frequency band [rad/s] of the fit (default: the whole grid).

    Returns
    -------
    DoubleDifferentiatorFit
    """
    w, m = _magnitude_curve(omega, magnitude)
    sel = np.ones(w.size, bool) if band is None else (w >= band[0]) & (w <= band[1])
    if np.count_nonzero(sel) < 2:
        raise ValueError(f"band {band} contains fewer than two grid frequencies")
    lw, lm = np.log(w[sel]), np.log(m[sel])
    logc = float(np.mean(lm - 2.0 * lw))
    dev = 20.0 / np.log(10.0) * (lm - 2.0 * lw - logc)
    slope = float(np.polyfit(lw, lm, 1)[0])
    return DoubleDifferentiatorFit(gain=float(np.exp(logc)), slope=slope,
                                   rms_db=float(np.sqrt(np.mean(dev ** 2))), max_db=float(np.max(np.abs(dev))))


def rigid_body_headroom(omega: npt.ArrayLike, magnitude: npt.ArrayLike, gain: float, mode_freqs: npt.ArrayLike,
                        halfwidth: float = 0.1) -> np.ndarray:
    """Height of each open-loop modal peak above a double-differentiator line.

    A controller that removes the lightly damped peaks makes the structure
    respond like a rigid body shaken through the proof-mass dynamics, the
    line ``c omega^2`` of 7.2.3 (:func:`double_differentiator_fit`, fitted
    to the *closed* loop: the line it approaches).  The ratio of an open-loop
    peak to that line at the peak's frequency is then the peak reduction that
    removing the resonance alone buys; more needs the loop to push the
    response below the rigid-body line.  Same windows as
    :func:`cfs_support.docking.peak_reduction` (``|omega - omega_m| <=
    halfwidth omega_m``).

    Parameters
    ----------
    omega : array_like (nf,)
    magnitude : array_like (nf,)
        Positive open-loop magnitudes (e.g. an RMS sum).
    gain : float
        ``c`` of the line (``DoubleDifferentiatorFit.gain``).
    mode_freqs : array_like
        Mode frequencies [rad/s].
    halfwidth : float
        Relative half-width of each window.

    Returns
    -------
    ndarray
        ``max_window |H| / (c omega_peak^2)`` per mode.
    """
    w, m = _magnitude_curve(omega, magnitude)
    if not (np.isfinite(gain) and gain > 0):
        raise ValueError(f"gain must be a positive line constant c, got {gain!r}")
    out = []
    for f in np.atleast_1d(np.asarray(mode_freqs, dtype=float)):
        sel = np.flatnonzero(np.abs(w - f) <= halfwidth * f)
        if sel.size == 0:
            raise ValueError(f"no grid frequency within {halfwidth:.0%} of the mode at {f:.4g} rad/s")
        k = sel[np.argmax(m[sel])]
        out.append(m[k] / (gain * w[k] ** 2))
    return np.array(out)


def residualize_fast_modes(sys: control.StateSpace, f_max_hz: float) -> tuple[control.StateSpace, np.ndarray]:
    """Remove the modes above ``f_max_hz`` by static residualisation (DC matched).

    A truth model with a very stiff mode far above the band (the CFS with
    Str2 bolted on has a ~390 Hz mode of Str2 in its stiff direction) cannot
    be closed with a 200 Hz loop by
    :func:`cfs_support.implementation.closed_loop_discrete`, which refuses
    modes above the Nyquist frequency.  This keeps such a mode's static
    contribution (``control.modred(..., method="matchdc")`` on the modal
    form, i.e. singular perturbation) and drops its dynamics.  What the
    sampled loop would do with the aliased mode itself is not modelled; use
    it only for modes far above the controller bandwidth.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous system.
    f_max_hz : float
        Keep poles with ``|lambda| <= 2 pi f_max_hz``.

    Returns
    -------
    sys_r : control.StateSpace
        Same inputs/outputs (labels kept).
    removed_hz : ndarray
        Natural frequencies [Hz] of the removed poles.
    """
    if not isinstance(sys, control.StateSpace) or sys.dt not in (0, None):
        raise TypeError("sys must be a continuous-time control.StateSpace")
    if not (np.isfinite(f_max_hz) and f_max_hz > 0):
        raise ValueError(f"f_max_hz must be a positive frequency in Hz, got {f_max_hz!r}")
    Sm, _ = control.modal_form(control.StateSpace(sys.A, sys.B, sys.C, sys.D))
    lam = np.linalg.eigvals(np.asarray(Sm.A))
    A = np.asarray(Sm.A)
    # modal form is block diagonal: a state belongs to the block of the eigenvalue on its diagonal block
    fast = np.zeros(A.shape[0], bool)
    i = 0
    while i < A.shape[0]:
        blk = 2 if i + 1 < A.shape[0] and (A[i + 1, i] != 0 or A[i, i + 1] != 0) else 1
        ev = np.linalg.eigvals(A[i:i + blk, i:i + blk])
        if np.max(np.abs(ev)) > 2 * np.pi * f_max_hz:
            fast[i:i + blk] = True
        i += blk
    removed = np.abs(lam[np.abs(lam) > 2 * np.pi * f_max_hz]) / (2 * np.pi)
    if not np.any(fast):
        out = sys
    else:
        red = control.modred(Sm, np.flatnonzero(fast), method="matchdc")
        out = control.ss(red.A, red.B, red.C, red.D, inputs=list(sys.input_labels),
                         outputs=list(sys.output_labels))
    return out, np.sort(removed)


# ---------------------------------------------------------------------------
# One controller on several plants, several controllers near one mode
# (kept self-contained at the end of the file; appended for notebook 07)
# ---------------------------------------------------------------------------
__all__ += ["implement_on_plants", "stability_near_mode"]


def implement_on_plants(K: control.StateSpace, plants: Sequence[control.StateSpace], *, fs: float = 200.0,
                        hsv_threshold: float = 1e-4, Kd: control.StateSpace | None = None,
                        **loop_kw: object) -> list[Implemented]:
    """The same implemented controller on several plants (7.3.2: original and docked CFS; Fig. 7.10's masses).

    ``K`` is implemented once (7.2.2: reduction, modal form, ZOH at ``fs``;
    :func:`implement_and_evaluate`) on the first plant, or not at all if
    ``Kd`` is given; the discrete controller is then reused on every other
    plant, so all loops run the very same computer program.

    Parameters
    ----------
    K : control.StateSpace
        Continuous controller.
    plants : sequence of control.StateSpace
        Continuous plants (passed in; the truth in the notebooks).
    fs, hsv_threshold, Kd
        As in :func:`implement_and_evaluate`.
    **loop_kw
        Passed to :func:`cfs_support.implementation.closed_loop_discrete`.

    Returns
    -------
    list of Implemented
        One per plant, in order; all share one ``Kd`` (the first entry's
        ``reduction`` is the reduction's report when ``Kd`` was not given).

    Raises
    ------
    ValueError
        If ``plants`` is empty.
    """
    plants = list(plants)
    if not plants:
        raise ValueError("plants is empty: nothing to evaluate the controller on")
    out = []
    for plant in plants:
        imp = implement_and_evaluate(K, plant, fs=fs, hsv_threshold=hsv_threshold, Kd=Kd, **loop_kw)
        Kd = imp.Kd
        out.append(imp)
    return out


def stability_near_mode(case: tuple[control.StateSpace, float], controllers: Sequence[control.StateSpace], *,
                        fs: float = 200.0, halfwidth: float = 1.5,
                        **loop_kw: object) -> list[tuple[bool, float]]:
    """Stability and damping of one mode for several implemented controllers on one plant.

    The case of the docking sensitivity study of Chapter 7 (7.3.2, Fig.
    7.11: did the nominal controller destabilise the Str2 mode?): every
    discrete controller closes the loop on the plant
    (:func:`cfs_support.implementation.closed_loop_discrete`), and the
    least-damped closed-loop pole near the mode
    (:func:`cfs_support.evaluation.least_damped_near`) is reported.  Its
    signature fits :func:`cfs_support.sweep.sweep` over cases
    ``(plant, mode_frequency)``.

    Parameters
    ----------
    case : (control.StateSpace, float)
        Continuous plant (passed in; a truth in the notebooks) and the
        frequency [rad/s] of the mode looked at.
    controllers : sequence of control.StateSpace
        Discrete controllers (e.g. the ``Kd`` of :func:`implement_and_evaluate`).
    fs : float
        Sampling rate [Hz] used to map the discrete poles to ``s = fs ln z``.
    halfwidth : float
        Window half-width [rad/s] around the mode.
    **loop_kw
        Passed to :func:`cfs_support.implementation.closed_loop_discrete`.

    Returns
    -------
    list of (bool, float)
        ``(stable, damping ratio near the mode)`` per controller.

    Raises
    ------
    TypeError
        If ``case`` is not a ``(plant, frequency)`` pair.
    """
    from .evaluation import least_damped_near

    if not (isinstance(case, tuple) and len(case) == 2 and isinstance(case[0], control.StateSpace)):
        raise TypeError("case must be a (control.StateSpace plant, mode frequency in rad/s) pair")
    plant, omega_mode = case
    out = []
    for Kd in controllers:
        loop = closed_loop_discrete(plant, Kd, **loop_kw)
        out.append((bool(loop.stable), least_damped_near(loop.poles, float(omega_mode), dt=1 / fs,
                                                         halfwidth=halfwidth)[1]))
    return out


# ---------------------------------------------------------------------------
# Design (b) by the thesis's procedure: lower the performance weight until mu <= 1
# ---------------------------------------------------------------------------
__all__ += ["LevelSearch", "robust_performance_level"]


@dataclass
class LevelSearch:
    """Result of :func:`robust_performance_level`.

    Attributes
    ----------
    level : float
        The highest level tried whose design has ``mu_peak <= target`` (the
        lowest level tried if none has).
    design : Design
        The design at ``level``.
    met : bool
        A design with ``mu_peak <= target`` was found (``level`` certified).
    levels, mu_peaks : list of float
        Every level tried and its design's mu peak, in the order tried.
    """

    level: float
    design: Design
    met: bool
    levels: list
    mu_peaks: list


def robust_performance_level(design_at: Callable[[float], Design], *, high: float = 1.0, low: float = 0.1,
                             n_steps: int = 4, target: float = 1.0) -> LevelSearch:
    """Lower the performance level until the design's mu peak is at most ``target`` (6.5.3, 7.3.2).

    The thesis's procedure for a robust controller: the performance weight is
    scaled back until robust performance holds, ``mu <= 1`` ("because of the
    larger specified uncertainties, desired performance is scaled back in the
    synthesis setup", 7.3.2).  The level is a positive scale of the
    performance weight; ``design_at(level)`` runs the synthesis (e.g.
    :func:`design_controller` with the disturbance gain times ``level``).
    ``high`` is tried first (kept if it meets the target), then ``low`` (if it
    fails, nothing lower is searched: ``met`` is False), then ``n_steps``
    bisections in ``log(level)`` between the highest passing and the lowest
    failing level.  The mu peak need not be monotone in the level (each D-K
    run is a local search); bisection keeps a passing level passing.

    Parameters
    ----------
    design_at : callable
        ``design_at(level) -> Design``.
    high, low : float
        Bracket of levels, ``0 < low < high`` (default 1 = the nominal level).
    n_steps : int
        Bisection steps (>= 0).
    target : float
        mu bound (default 1: robust performance).

    Returns
    -------
    LevelSearch

    Raises
    ------
    ValueError
        For a bad bracket, ``n_steps`` or ``target``.
    """
    if not callable(design_at):
        raise TypeError(f"design_at must be callable, got {type(design_at).__name__}")
    if not (np.isfinite(low) and np.isfinite(high) and 0 < low < high):
        raise ValueError(f"need 0 < low < high, got low={low!r}, high={high!r}")
    if isinstance(n_steps, bool) or int(n_steps) != n_steps or n_steps < 0:
        raise ValueError(f"n_steps must be a non-negative integer, got {n_steps!r}")
    if not (np.isfinite(target) and target > 0):
        raise ValueError(f"target must be a positive mu bound, got {target!r}")
    levels, mus = [], []

    def run(level):
        d = design_at(float(level))
        levels.append(float(level))
        mus.append(float(d.mu_peak))
        return d

    d_hi = run(high)
    if d_hi.mu_peak <= target:
        return LevelSearch(float(high), d_hi, True, levels, mus)
    d_lo = run(low)
    if d_lo.mu_peak > target:
        return LevelSearch(float(low), d_lo, False, levels, mus)
    ok, ok_d, bad = float(low), d_lo, float(high)
    for _ in range(int(n_steps)):
        mid = float(np.sqrt(ok * bad))
        d = run(mid)
        if d.mu_peak <= target:
            ok, ok_d = mid, d
        else:
            bad = mid
    return LevelSearch(ok, ok_d, True, levels, mus)
