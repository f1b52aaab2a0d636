"""Synthesis setup of thesis Chapter 6 (Sections 6.4-6.5, Figs. 6.4-6.10): weights and generalized plant.

:func:`synthesis_setup` assembles the *generalized plant* ``P`` of
eq. (6.1)/(6.2) from named pieces -- nominal model, additive uncertainty
(eqs. 6.7-6.8), 6 % multiplicative output uncertainty, disturbances at the
plant inputs (single/double integration for proof-mass disturbances,
Fig. 6.4), sensor noise, controller effort weight 0.1, second-order Pade
model of the 200 Hz computer delay (6.5.1), and optionally a
structural/docking uncertainty block (Chapter 7).  It returns ``P`` together
with its Delta block structure, built from the same channel bookkeeping, so
the two cannot disagree.  The weights are public (:func:`additive_weight`,
:func:`multiplicative_weight`, :func:`disturbance_weight`,
:func:`band_emphasis_weight`, :func:`effort_weight`, :func:`noise_weight`,
:func:`delay_model`), and :func:`sensing_comparison_example` is the two-mode
system of Fig. 6.2.

The H-infinity solver the setup feeds (6.3.1, 6.5.3) lives in
:mod:`cfs_support.hinf`; its public names (:func:`hinfsyn_checked`,
:class:`HinfResult`, :func:`check_hinf_assumptions`,
:func:`hinf_hamiltonians`, :func:`hinf_riccati`, :class:`RiccatiResult`,
:func:`hinf_gamma_opt`) are re-exported here, so
``from cfs_support.synthesis import hinfsyn_checked`` keeps working.

Channel ordering (Fig. 6.10)
----------------------------
Exogenous inputs ``w`` then controls ``u``; error outputs ``z`` then
measurements ``y``.  ``w`` and ``z`` are grouped per Delta block, in the order
additive, output multiplicative, input multiplicative (if any), structural
(if any), performance::

    w = [w_add (ny_p) | w_mult (ny_p) | w_imult (nu) | w_struct (p) | d (nd) , n (ny)]
    z = [z_add (nu)   | z_mult (ny_p) | z_imult (nu) | z_struct (q) | e (ne) , z_u (nu)]

where the Delta blocks map ``z_i -> w_i``.  The performance block is the last
one, a full complex block from ``z_perf = [e; z_u]`` to ``w_perf = [d; n]``
(6.5.6: "The performance specifications are fed through a Delta-block for
performance").

Decisions where the thesis is not explicit (documented here once)
-----------------------------------------------------------------
* The additive-uncertainty block is driven by the controller output ``u``
  (Fig. 6.5: "the input to the additive scaling ... is a control signal"); its
  output is added to the *true* plant output, which is both measured (after
  noise) and weighted as performance (6.4.4: "fed into the sensed signal y
  which in many cases is also part of the performance measure z").
* The 6 % multiplicative output weight is constant and, like the additive
  weight, split ``sqrt(0.06)`` on each side of the block (6.4.4: "additive
  along with all other uncertainty weights should be split").
* The proof-mass disturbance "integrations" (Fig. 6.4) are realised as
  ``g/(s+a)`` or ``g/(s+a)^2`` with a small corner ``a`` (default 1 rad/s,
  below the first CFS modes at ~5.5 rad/s): a pure integrator would be an
  uncontrollable pole on the imaginary axis and violate assumption (A1).
* The computer delay is modelled as 1.5 samples of the 200 Hz computer
  (7.5 ms: one sample of computation plus the half-sample lag of the
  zero-order hold) by a second-order Pade approximation placed between the
  controller and the plant, i.e. inside ``P22`` (it is a physical part of the
  loop, 6.5.1).  This is exactly what
  :func:`cfs_support.implementation.closed_loop_discrete` later evaluates
  (ZOH-discretised truth plant plus a one-sample computation delay).
* Sensor noise weight default 0.01 (not given in the thesis; it must be
  nonzero so that ``D21`` has full row rank).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from collections.abc import Sequence

import numpy as np

import control

from .hinf import (HinfResult, RiccatiResult, check_hinf_assumptions, hinf_gamma_opt, hinf_hamiltonians,
                   hinf_riccati, hinfsyn_checked)

__all__ = [
    "FS_CFS",
    "DeltaBlock",
    "SynthesisSetup",
    "additive_weight",
    "multiplicative_weight",
    "disturbance_weight",
    "band_emphasis_weight",
    "effort_weight",
    "noise_weight",
    "delay_model",
    "synthesis_setup",
    "sensing_comparison_example",
    # re-exported from cfs_support.hinf (backward compatible)
    "HinfResult",
    "RiccatiResult",
    "check_hinf_assumptions",
    "hinf_hamiltonians",
    "hinf_riccati",
    "hinf_gamma_opt",
    "hinfsyn_checked",
]

FS_CFS = 200.0  #: sampling rate of the CFS real-time computer [Hz] (6.5.1)


# ---------------------------------------------------------------------------
# Block structure bookkeeping
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class DeltaBlock:
    """One block of the Delta structure (6.3.2).

    ``Delta_i`` maps ``n_in`` error outputs of ``P`` (its input signal, a slice
    of ``z``) to ``n_out`` exogenous inputs of ``P`` (a slice of ``w``); it is
    an ``n_out x n_in`` matrix.

    Attributes
    ----------
    name : str
        ``"additive"``, ``"multiplicative"``, ``"input_multiplicative"``,
        ``"structural"``, ``"performance"``.
    n_in, n_out : int
        Number of z-channels feeding the block / w-channels it drives.
    kind : str
        ``"full"`` (full complex), ``"repeated_real"`` (``delta*I``, real) or
        ``"repeated_complex"`` (``delta*I``, complex).
    """

    name: str
    n_in: int
    n_out: int
    kind: str = "full"

    def __post_init__(self) -> None:
        if self.kind not in ("full", "repeated_real", "repeated_complex"):
            raise ValueError(
                f"block {self.name!r}: kind must be 'full', 'repeated_real' or "
                f"'repeated_complex', got {self.kind!r}"
            )
        if self.n_in < 1 or self.n_out < 1:
            raise ValueError(f"block {self.name!r}: sizes must be >= 1")
        if self.kind != "full" and self.n_in != self.n_out:
            raise ValueError(
                f"block {self.name!r}: a repeated scalar block must be square, "
                f"got {self.n_out} x {self.n_in}"
            )

    @property
    def mussv(self) -> list[int]:
        """MATLAB ``mussv``-style row ``[rows, cols]`` of this Delta block.

        ``[n_out, n_in]`` for a full block, ``[-r, 0]`` for a repeated real
        scalar, ``[r, 0]`` for a repeated complex scalar.
        """
        if self.kind == "full":
            return [self.n_out, self.n_in]
        if self.kind == "repeated_real":
            return [-self.n_in, 0]
        return [self.n_in, 0]


@dataclass
class SynthesisSetup:
    """Generalized plant with its block structure (Fig. 6.10).

    Attributes
    ----------
    P : control.StateSpace
        Generalized plant ``[z; y] = P [w; u]`` (eq. 6.2).
    nmeas, ncon : int
        Number of measurements ``y`` (last outputs) and controls ``u`` (last inputs).
    blocks : list of DeltaBlock
        Delta structure, in the order of the ``w``/``z`` channels; the last one
        is the performance block.
    input_names, output_names : list of str
        One name per input/output of ``P``.
    input_groups, output_groups : dict of str -> slice
        Channel ranges of each named group (``"w_add"``, ``"d"``, ``"u"``, ...).
    weights : dict
        The weights that were used (StateSpace or float), for plotting.
    """

    P: control.StateSpace
    nmeas: int
    ncon: int
    blocks: list[DeltaBlock]
    input_names: list[str]
    output_names: list[str]
    input_groups: dict[str, slice]
    output_groups: dict[str, slice]
    weights: dict[str, object] = field(default_factory=dict)

    @property
    def n_w(self) -> int:
        """Number of exogenous inputs ``w`` (= sum of block ``n_out``)."""
        return self.P.ninputs - self.ncon

    @property
    def n_z(self) -> int:
        """Number of error outputs ``z`` (= sum of block ``n_in``)."""
        return self.P.noutputs - self.nmeas

    def mu_spec(self) -> list[tuple]:
        """Block list for :class:`cfs_support.mu.BlockStructure`: ``(p, q)`` per
        full block, ``(n, n, "real")`` / ``(n, n, "scalar")`` per repeated one."""
        out = []
        for b in self.blocks:
            if b.kind == "full":
                out.append((b.n_out, b.n_in))
            else:
                out.append((b.n_in, b.n_in, "real" if b.kind == "repeated_real" else "scalar"))
        return out

    def block_slices(self) -> list[tuple[slice, slice]]:
        """Return ``[(z_slice, w_slice), ...]`` of each block, in order."""
        out, iz, iw = [], 0, 0
        for b in self.blocks:
            out.append((slice(iz, iz + b.n_in), slice(iw, iw + b.n_out)))
            iz += b.n_in
            iw += b.n_out
        return out


def _ss(sys):
    """Plain :class:`control.StateSpace` copy of an LTI system (no labels)."""
    s = control.ss(sys)
    return control.StateSpace(np.asarray(s.A, float), np.asarray(s.B, float),
                              np.asarray(s.C, float), np.asarray(s.D, float))


def _diag_copies(siso, n):
    """``n`` decoupled copies of a SISO StateSpace (block diagonal)."""
    s = _ss(siso)
    if s.ninputs != 1 or s.noutputs != 1:
        raise ValueError("weight must be SISO to be repeated on channels")
    return control.append(*([s] * n)) if n > 1 else s


# ---------------------------------------------------------------------------
# Weights (Figs. 6.4, 6.6; eqs. 6.7-6.8)
# ---------------------------------------------------------------------------
def additive_weight(level: float = 0.06, zero: float = 50.0, pole: float = 250.0,
                    split: bool = True) -> control.StateSpace:
    """Additive uncertainty weight, eq. (6.7) (split) or eq. (6.8) (total).

    Parameters
    ----------
    level : float
        Low-frequency uncertainty level (thesis: 3 %-10 %, example 0.06).
    zero, pole : float
        Corner frequencies [rad/s] of ``(s+zero)/(s+pole)``.
    split : bool
        If True return the per-side weight ``sqrt(level)(s+zero)/(s+pole)``
        (eq. 6.7) used on both block input and output; otherwise the total
        weight ``level (s+zero)^2/(s+pole)^2`` of eq. (6.8) (Fig. 6.6).

    Returns
    -------
    control.StateSpace
    """
    for v, nm in ((level, "level"), (zero, "zero"), (pole, "pole")):
        if not np.isfinite(v) or v <= 0:
            raise ValueError(f"additive_weight: {nm} must be positive and finite, got {v!r}")
    w = control.tf([np.sqrt(level), np.sqrt(level) * zero], [1.0, pole])
    return _ss(w if split else w * w)


def multiplicative_weight(level: float = 0.06, split: bool = True) -> float:
    """Constant multiplicative output-uncertainty weight (6.4.4, Fig. 6.7: 6 % on the CFS).

    Parameters
    ----------
    level : float
        Relative uncertainty level (positive).
    split : bool
        Split the weight on both sides of the block (6.4.4).

    Returns
    -------
    float
        ``sqrt(level)`` per side if ``split`` else ``level``.
    """
    if not np.isfinite(level) or level <= 0:
        raise ValueError(f"multiplicative_weight: level must be positive, got {level!r}")
    return float(np.sqrt(level) if split else level)


def disturbance_weight(n_integrators: int = 0, gain: float = 1.0, corner: float = 1.0) -> control.StateSpace:
    """Disturbance scaling of Fig. 6.4.

    ``gain`` (voice-coil disturbances, ``n_integrators=0``) or
    ``gain/(s+corner)^k`` with ``k = 1, 2`` -- the "single or double
    integration" that moves the proof-mass disturbance emphasis to the lowest
    modes, counteracting the two-zero roll-up of the proof-mass dynamics.  The
    small ``corner`` keeps the weight stable (a pure integrator would violate
    assumption (A1) of :func:`hinfsyn_checked`).

    Parameters
    ----------
    n_integrators : {0, 1, 2}
        Number of (approximate) integrations.
    gain : float
        Disturbance level (positive).
    corner : float
        Corner ``a`` [rad/s] of ``1/(s+a)`` (positive).

    Returns
    -------
    control.StateSpace
    """
    if n_integrators not in (0, 1, 2):
        raise ValueError(f"disturbance_weight: n_integrators must be 0, 1 or 2, got {n_integrators!r}")
    if not np.isfinite(gain) or gain <= 0:
        raise ValueError(f"disturbance_weight: gain must be positive, got {gain!r}")
    if not np.isfinite(corner) or corner <= 0:
        raise ValueError(
            f"disturbance_weight: corner must be positive (a pure integrator is not "
            f"stabilisable), got {corner!r}"
        )
    den = np.poly1d([1.0])
    for _ in range(n_integrators):
        den = den * np.poly1d([1.0, corner])
    return _ss(control.tf([gain], den.coeffs))


def band_emphasis_weight(center: float, gain: float, width: float = 0.3) -> control.StateSpace:
    """Second-order band emphasis ``(s^2 + 2 g z w0 s + w0^2) / (s^2 + 2 z w0 s + w0^2)``.

    Unity far from ``center`` (rad/s), ``gain`` (> 1) at it, with the
    relative half-power width of the bump set by ``width`` (``z = width/2``).
    A shape for :func:`synthesis_setup`'s ``performance_weight``: it lifts
    a band whose modes the flat weighting leaves below the H-infinity level
    (7.2.3: "the first five modes").

    Parameters
    ----------
    center : float
        Centre frequency ``w0`` [rad/s].
    gain : float
        Peak gain (>= 1).
    width : float
        Relative width, in (0, 2).

    Returns
    -------
    control.StateSpace
    """
    if not (np.isfinite(center) and center > 0):
        raise ValueError(f"band_emphasis_weight: center must be a positive frequency, got {center!r}")
    if not (np.isfinite(gain) and gain >= 1):
        raise ValueError(f"band_emphasis_weight: gain must be >= 1, got {gain!r}")
    if not (np.isfinite(width) and 0 < width < 2):
        raise ValueError(f"band_emphasis_weight: width must be in (0, 2), got {width!r}")
    z = width / 2
    return _ss(control.tf([1.0, 2 * gain * z * center, center ** 2], [1.0, 2 * z * center, center ** 2]))


def effort_weight(max_gain: float = 10.0) -> float:
    """Controller-effort weight ``1/max_gain`` (6.4.3: gain about 10 -> 0.1).

    Parameters
    ----------
    max_gain : float
        Largest controller gain wanted (positive).

    Returns
    -------
    float
    """
    if not np.isfinite(max_gain) or max_gain <= 0:
        raise ValueError(f"effort_weight: max_gain must be positive, got {max_gain!r}")
    return 1.0 / max_gain


def noise_weight(level: float = 0.01) -> float:
    """Constant sensor-noise weight (Fig. 6.3; nonzero, so that ``D21`` has full row rank).

    Parameters
    ----------
    level : float
        Noise level (positive).

    Returns
    -------
    float
    """
    if not np.isfinite(level) or level <= 0:
        raise ValueError(f"noise_weight: level must be positive (D21 full row rank), got {level!r}")
    return float(level)


def delay_model(delay: float = 1.5 / FS_CFS, order: int = 2) -> control.StateSpace:
    """Pade approximation of the computer delay (6.5.1), via :func:`control.pade`.

    Parameters
    ----------
    delay : float
        Delay in seconds (default 1.5 samples of the 200 Hz computer: one
        sample of computation plus the half-sample lag of the ZOH).
    order : int
        Pade order (thesis: second order).

    Returns
    -------
    control.StateSpace
        All-pass SISO model.
    """
    if not np.isfinite(delay) or delay <= 0:
        raise ValueError(f"delay_model: delay must be positive seconds, got {delay!r}")
    if int(order) != order or order < 1:
        raise ValueError(f"delay_model: order must be a positive integer, got {order!r}")
    num, den = control.pade(delay, int(order))
    return _ss(control.tf(num, den))


# ---------------------------------------------------------------------------
# Generalized plant assembly (Figs. 6.9-6.10)
# ---------------------------------------------------------------------------
def _indices(idx, n, what):
    if idx is None:
        return list(range(n))
    out = [int(i) for i in np.atleast_1d(idx)]
    if len(out) == 0:
        raise ValueError(f"{what}: at least one channel is needed")
    if any(i < 0 or i >= n for i in out):
        raise ValueError(f"{what}: index out of range 0..{n - 1}: {out}")
    if len(set(out)) != len(out):
        raise ValueError(f"{what}: repeated channel index in {out}")
    return out


def _sel(rows, n):
    S = np.zeros((len(rows), n))
    S[np.arange(len(rows)), rows] = 1.0
    return S


def synthesis_setup(
    plant: control.StateSpace,
    control_inputs: Sequence[int] | None = None,
    disturbance_inputs: Sequence[int] | None = None,
    measured_outputs: Sequence[int] | None = None,
    performance_outputs: Sequence[int] | None = None,
    *,
    additive: float | None = 0.06,
    additive_zero: float = 50.0,
    additive_pole: float = 250.0,
    multiplicative: float | None = 0.06,
    input_multiplicative: float | None = None,
    disturbance_integrators: int = 0,
    disturbance_gain: float = 1.0,
    disturbance_corner: float = 1.0,
    performance_gain: float = 1.0,
    performance_weight: control.StateSpace | control.TransferFunction | None = None,
    noise: float = 0.01,
    max_controller_gain: float = 10.0,
    delay: float | None = 1.5 / FS_CFS,
    pade_order: int = 2,
    structural: dict | None = None,
) -> SynthesisSetup:
    """Assemble the CFS synthesis setup of Figs. 6.9-6.10.

    Parameters
    ----------
    plant : control.StateSpace
        Nominal model (e.g. an identified CFS model, Chapter 3): inputs are
        actuators (3 voice coils, 3 proof masses, ...), outputs accelerometers.
        If ``structural`` is given, some of its inputs/outputs are the
        structural-uncertainty channels.
    control_inputs : sequence of int, optional
        Plant inputs driven by the controller (default: all regular inputs).
    disturbance_inputs : sequence of int, optional
        Plant inputs where the disturbances ``d`` act (default: the control
        inputs -- "disturbances acting at the nominal model inputs", 6.4.2).
        They may be other actuators, e.g. proof mass 1 with voice-coil control.
    measured_outputs : sequence of int, optional
        Plant outputs fed to the controller (default: all regular outputs).
    performance_outputs : sequence of int, optional
        Plant outputs weighted as performance ``e`` (default: measured outputs).
    additive : float or None
        Low-frequency additive uncertainty level; weight eq. (6.7) split on
        both sides of a full complex ``ny_p x nu`` block.  ``None`` omits it.
    additive_zero, additive_pole : float
        Corners of eq. (6.7) [rad/s].
    multiplicative : float or None
        Output multiplicative uncertainty level (6 %), full ``ny_p x ny_p``
        block, split ``sqrt`` on both sides.  ``None`` omits it.
    input_multiplicative : float or None
        Input multiplicative (actuator) uncertainty level, full ``nu x nu``
        block at the plant control inputs (after the delay), split ``sqrt``
        on both sides -- "significant actuator uncertainty ... is needed
        because the proof masses have nonlinear responses" (6.5.2).  Default
        None (not used for the voice coils).
    disturbance_integrators, disturbance_gain, disturbance_corner
        Disturbance weight, see :func:`disturbance_weight` (Fig. 6.4).
    performance_gain : float
        Constant weight on the performance outputs.
    performance_weight : control.StateSpace or control.TransferFunction, optional
        SISO, stable, proper frequency shape applied (times
        ``performance_gain``) to every performance output, e.g. a band
        emphasis: the H-infinity design flattens the *weighted* closed loop,
        so a mode whose weighted open-loop peak is low is hardly reduced
        unless the weight lifts it (see :func:`band_emphasis_weight`).
        Default: constant.
    noise : float
        Sensor-noise weight on every measured output.
    max_controller_gain : float
        Controller effort weight ``1/max_controller_gain`` (default 0.1).
    delay : float or None
        Computer delay [s] modelled by a Pade approximation in the control
        path; ``None`` omits it.
    pade_order : int
        Order of the Pade approximation (thesis: 2).
    structural : dict, optional
        Structural/docking uncertainty block (Chapter 7):
        ``{"inputs": [...], "outputs": [...], "kind": "repeated_real"}`` --
        the plant inputs driven by the block output and the plant outputs
        feeding the block.  ``kind`` defaults to ``"full"`` if the block is not
        square, else ``"repeated_real"`` (``delta*I``, 7.3.1).

    Returns
    -------
    SynthesisSetup
        Generalized plant, block structure, channel names and weights.

    Notes
    -----
    The true (perturbed) plant output is
    ``y_t = G v + W_a w_add + sqrt(m) w_mult`` with ``v = S_u pade(u) + S_d W_d d``
    the plant input, ``z_add = W_a u`` and ``z_mult = sqrt(m) G v``.
    Performance ``e = performance_gain * y_t[perf]``, effort
    ``z_u = u/max_controller_gain``, measurement ``y = y_t[meas] + noise*n``.
    """
    if not isinstance(plant, control.StateSpace):
        raise TypeError(f"plant must be a control.StateSpace, got {type(plant).__name__}")
    if plant.dt not in (0, None):
        raise ValueError("plant must be continuous-time (dt=0)")
    G = _ss(plant)
    n_in, n_out = G.ninputs, G.noutputs

    s_in, s_out = [], []
    if structural is not None:
        if not isinstance(structural, dict) or "inputs" not in structural or "outputs" not in structural:
            raise ValueError("structural must be a dict with keys 'inputs' and 'outputs'")
        s_in = _indices(structural["inputs"], n_in, "structural inputs")
        s_out = _indices(structural["outputs"], n_out, "structural outputs")
    reg_in = [i for i in range(n_in) if i not in s_in]
    reg_out = [i for i in range(n_out) if i not in s_out]
    if not reg_in or not reg_out:
        raise ValueError("plant has no regular (non-structural) inputs or outputs left")

    def _pick(idx, pool, ntot, what):
        if idx is None:
            return list(pool)
        out = _indices(idx, ntot, what)
        bad = [i for i in out if i not in pool]
        if bad:
            raise ValueError(f"{what}: channels {bad} are structural-uncertainty channels")
        return out

    cu = _pick(control_inputs, reg_in, n_in, "control_inputs")
    du = _pick(disturbance_inputs if disturbance_inputs is not None else cu, reg_in, n_in,
               "disturbance_inputs")
    my = _pick(measured_outputs, reg_out, n_out, "measured_outputs")
    py = _pick(performance_outputs if performance_outputs is not None else my, reg_out, n_out,
               "performance_outputs")
    nu, nd, ny, ne = len(cu), len(du), len(my), len(py)
    nyp = len(reg_out)  # perturbed plant outputs

    # --- pieces ----------------------------------------------------------
    weights = {}
    Wd = disturbance_weight(disturbance_integrators, disturbance_gain, disturbance_corner)
    weights["disturbance"] = Wd
    wu = effort_weight(max_controller_gain)
    weights["effort"] = wu
    wn = noise_weight(noise)
    weights["noise"] = wn
    if not np.isfinite(performance_gain) or performance_gain <= 0:
        raise ValueError(f"performance_gain must be positive, got {performance_gain!r}")
    weights["performance"] = float(performance_gain)
    Wp = None
    if performance_weight is not None:
        Wp = _ss(performance_weight)
        if Wp.ninputs != 1 or Wp.noutputs != 1:
            raise ValueError(f"performance_weight must be SISO, got {Wp.noutputs}x{Wp.ninputs}")
        if Wp.nstates and np.max(np.linalg.eigvals(Wp.A).real) >= 0:
            raise ValueError("performance_weight must be stable (a weight with a pole on or right of the "
                             "imaginary axis makes the synthesis setup unstabilisable)")
        weights["performance_shape"] = Wp

    blocks = []
    # state-space pieces collected as (name, system, input signals, output signals)
    # Signals: each named signal is a vector; we build one big static
    # interconnection with control.interconnect.
    def names(prefix, n):
        return [f"{prefix}[{i}]" for i in range(n)]

    syslist = []
    # nominal plant: inputs = all plant inputs, outputs = all plant outputs
    syslist.append(control.ss(G.A, G.B, G.C, G.D, inputs=names("v", n_in),
                              outputs=names("g", n_out), name="G"))
    # delay in control path
    if delay is not None:
        Pd = _diag_copies(delay_model(delay, pade_order), nu)
        weights["delay"] = delay_model(delay, pade_order)
    else:
        Pd = control.StateSpace(np.zeros((0, 0)), np.zeros((0, nu)), np.zeros((nu, 0)), np.eye(nu))
    syslist.append(control.ss(Pd.A, Pd.B, Pd.C, Pd.D, inputs=names("u", nu),
                              outputs=names("up", nu), name="delay"))
    Wds = _diag_copies(Wd, nd)
    syslist.append(control.ss(Wds.A, Wds.B, Wds.C, Wds.D, inputs=names("d", nd),
                              outputs=names("dw", nd), name="Wd"))

    # plant input v = S_u^T up + S_d^T dw (+ structural w)
    v_expr = {i: [] for i in range(n_in)}
    for k, i in enumerate(cu):
        v_expr[i].append(f"up[{k}]")
    for k, i in enumerate(du):
        v_expr[i].append(f"dw[{k}]")

    # true plant output yt[j] for j in reg_out
    yt_expr = {j: [f"g[{j}]"] for j in reg_out}

    in_groups, out_groups = {}, {}
    inplist, outlist = [], []

    def add_group(groups, lst, key, sig_names):
        groups[key] = slice(len(lst), len(lst) + len(sig_names))
        lst.extend(sig_names)

    if additive is not None:
        Wa = additive_weight(additive, additive_zero, additive_pole, split=True)
        weights["additive"] = Wa
        Wa_in = _diag_copies(Wa, nu)
        Wa_out = _diag_copies(Wa, nyp)
        syslist.append(control.ss(Wa_in.A, Wa_in.B, Wa_in.C, Wa_in.D, inputs=names("u", nu),
                                  outputs=names("z_add", nu), name="Wa_in"))
        syslist.append(control.ss(Wa_out.A, Wa_out.B, Wa_out.C, Wa_out.D,
                                  inputs=names("w_add", nyp), outputs=names("ya", nyp),
                                  name="Wa_out"))
        for k, j in enumerate(reg_out):
            yt_expr[j].append(f"ya[{k}]")
        add_group(in_groups, inplist, "w_add", names("w_add", nyp))
        add_group(out_groups, outlist, "z_add", names("z_add", nu))
        blocks.append(DeltaBlock("additive", n_in=nu, n_out=nyp, kind="full"))

    if multiplicative is not None:
        wm = multiplicative_weight(multiplicative, split=True)
        weights["multiplicative"] = wm
        # z_mult = wm * g[reg_out]; y_t += wm * w_mult
        syslist.append(control.ss([], [], [], wm * np.eye(nyp), inputs=[f"g[{j}]" for j in reg_out],
                                  outputs=names("z_mult", nyp), name="Wm_in"))
        syslist.append(control.ss([], [], [], wm * np.eye(nyp), inputs=names("w_mult", nyp),
                                  outputs=names("ym", nyp), name="Wm_out"))
        for k, j in enumerate(reg_out):
            yt_expr[j].append(f"ym[{k}]")
        add_group(in_groups, inplist, "w_mult", names("w_mult", nyp))
        add_group(out_groups, outlist, "z_mult", names("z_mult", nyp))
        blocks.append(DeltaBlock("multiplicative", n_in=nyp, n_out=nyp, kind="full"))

    if input_multiplicative is not None:
        wi = multiplicative_weight(input_multiplicative, split=True)
        weights["input_multiplicative"] = wi
        # actuator uncertainty (6.5.2): z_imult = wi * up; v[cu] += wi * w_imult
        syslist.append(control.ss([], [], [], wi * np.eye(nu), inputs=names("up", nu),
                                  outputs=names("z_imult", nu), name="Wmi_in"))
        syslist.append(control.ss([], [], [], wi * np.eye(nu), inputs=names("w_imult", nu),
                                  outputs=names("vi", nu), name="Wmi_out"))
        for k, i in enumerate(cu):
            v_expr[i].append(f"vi[{k}]")
        add_group(in_groups, inplist, "w_imult", names("w_imult", nu))
        add_group(out_groups, outlist, "z_imult", names("z_imult", nu))
        blocks.append(DeltaBlock("input_multiplicative", n_in=nu, n_out=nu, kind="full"))

    if structural is not None:
        p, q = len(s_in), len(s_out)
        kind = structural.get("kind", "repeated_real" if p == q else "full")
        for k, i in enumerate(s_in):
            v_expr[i].append(f"w_struct[{k}]")
        # z_struct = g[s_out]
        syslist.append(control.ss([], [], [], np.eye(q), inputs=[f"g[{j}]" for j in s_out],
                                  outputs=names("z_struct", q), name="S_struct"))
        add_group(in_groups, inplist, "w_struct", names("w_struct", p))
        add_group(out_groups, outlist, "z_struct", names("z_struct", q))
        blocks.append(DeltaBlock("structural", n_in=q, n_out=p, kind=kind))

    # performance: e = gain * y_t[perf], z_u = wu * u, y = y_t[meas] + wn * n
    add_group(in_groups, inplist, "d", names("d", nd))
    add_group(in_groups, inplist, "n", names("n", ny))
    add_group(out_groups, outlist, "e", names("e", ne))
    add_group(out_groups, outlist, "z_u", names("z_u", nu))
    blocks.append(DeltaBlock("performance", n_in=ne + nu, n_out=nd + ny, kind="full"))
    in_groups["u"] = slice(len(inplist), len(inplist) + nu)
    inplist.extend(names("u", nu))
    out_groups["y"] = slice(len(outlist), len(outlist) + ny)
    outlist.extend(names("y", ny))

    # summing junctions as static systems
    v_in = sorted({s for i in range(n_in) for s in v_expr[i]})
    Dv = np.zeros((n_in, len(v_in)))
    for i in range(n_in):
        for s in v_expr[i]:
            Dv[i, v_in.index(s)] = 1.0
    syslist.append(control.ss([], [], [], Dv, inputs=v_in, outputs=names("v", n_in), name="sum_v"))
    yt_in = sorted({s for j in reg_out for s in yt_expr[j]})
    Dy = np.zeros((nyp, len(yt_in)))
    for k, j in enumerate(reg_out):
        for s in yt_expr[j]:
            Dy[k, yt_in.index(s)] = 1.0
    syslist.append(control.ss([], [], [], Dy, inputs=yt_in, outputs=names("yt", nyp), name="sum_yt"))
    pos = {j: k for k, j in enumerate(reg_out)}
    if Wp is None:
        We = control.ss([], [], [], performance_gain * np.eye(ne))
    else:
        We = control.append(*([performance_gain * Wp] * ne))
    syslist.append(control.ss(We.A, We.B, We.C, We.D, inputs=[f"yt[{pos[j]}]" for j in py],
                              outputs=names("e", ne), name="We"))
    syslist.append(control.ss([], [], [], wu * np.eye(nu), inputs=names("u", nu),
                              outputs=names("z_u", nu), name="Wu"))
    Dm = np.hstack([_sel([pos[j] for j in my], nyp), wn * np.eye(ny)])
    syslist.append(control.ss([], [], [], Dm, inputs=names("yt", nyp) + names("n", ny),
                              outputs=names("y", ny), name="sum_y"))

    IC = control.interconnect(syslist, inplist=inplist, outlist=outlist, check_unused=False)
    P = _ss(IC)
    setup = SynthesisSetup(P=P, nmeas=ny, ncon=nu, blocks=blocks, input_names=list(inplist),
                           output_names=list(outlist), input_groups=in_groups,
                           output_groups=out_groups, weights=weights)
    _check_setup_consistency(setup)
    return setup


def _check_setup_consistency(setup):
    nw = sum(b.n_out for b in setup.blocks)
    nz = sum(b.n_in for b in setup.blocks)
    if nw != setup.n_w or nz != setup.n_z:  # pragma: no cover - construction invariant
        raise RuntimeError(
            f"internal error: blocks cover {nz} z / {nw} w channels, plant has "
            f"{setup.n_z} / {setup.n_w}"
        )


# ---------------------------------------------------------------------------
# Sensing types (Fig. 6.2)
# ---------------------------------------------------------------------------
def sensing_comparison_example(omegas: Sequence[float] = (3.0, 12.0),
                               zetas: Sequence[float] = (0.02, 0.02)) -> tuple[control.StateSpace, control.StateSpace]:
    """Two-mode system of Fig. 6.2: force input, acceleration and displacement outputs.

    Parameters
    ----------
    omegas, zetas : sequence of two floats
        Modal frequencies [rad/s] and damping ratios (positive).

    Returns
    -------
    G_acc, G_disp : control.StateSpace
        Force-to-acceleration (proper, flat: no roll-off) and
        force-to-displacement (strictly proper, -40 dB/decade) models of the
        same two modes (input participations 1 and 0.5, unit output ones).
    """
    w = np.asarray(omegas, float)
    z = np.asarray(zetas, float)
    if w.shape != (2,) or z.shape != (2,) or np.any(w <= 0) or np.any(z <= 0):
        raise ValueError("omegas and zetas must be two positive values each")
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.diag(w ** 2), -np.diag(2 * z * w)]])
    b = np.array([[1.0], [0.5]])
    B = np.vstack([np.zeros((2, 1)), b])
    c = np.array([[1.0, 1.0]])
    G_disp = control.StateSpace(A, B, np.hstack([c, np.zeros((1, 2))]), np.zeros((1, 1)))
    G_acc = control.StateSpace(A, B, c @ A[2:, :], c @ b)
    return G_acc, G_disp
