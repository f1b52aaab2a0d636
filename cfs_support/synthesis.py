"""H-infinity synthesis setup of thesis Chapter 6 (Sections 6.4-6.5, Figs. 6.9-6.10).

Two things live here:

* :func:`synthesis_setup` assembles the *generalized plant* ``P`` of
  eq. (6.1)/(6.2) from named pieces -- nominal model, additive uncertainty
  (eqs. 6.7-6.8), 6 % multiplicative output uncertainty, disturbances at the
  plant inputs (single/double integration for proof-mass disturbances,
  Fig. 6.4), sensor noise, controller effort weight 0.1, second-order Pade
  model of the 200 Hz computer delay (6.5.1), and optionally a
  structural/docking uncertainty block (Chapter 7).  It returns ``P`` together
  with its Delta block structure, built from the same channel bookkeeping, so
  the two cannot disagree.
* :func:`hinfsyn_checked` is a guarded front end to SLICOT ``SB10AD``
  (through slycot, the routine behind :func:`control.hinfsyn`): it checks the
  standard assumptions (A1)-(A4) *before* calling Fortran (a rank-deficient
  ``D12``/``D21`` has been seen to make SB10AD spin silently), solves the two
  H-infinity Riccati equations from their Hamiltonians itself
  (:func:`hinf_riccati`), and reports the optimality indicator
  ``rho(X_inf Y_inf)/gamma^2`` of Section 6.5.3, optionally backing gamma away
  from the optimum until the thesis's rule of thumb ``rho <= 0.45`` holds.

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
* The optimality indicator reported as ``rho`` is the *normalised*
  ``rho(X_inf Y_inf)/gamma^2``, the quantity the MUSYN toolbox printed as
  ``nrho_xy``; it is < 1 for every admissible gamma and tends to 1 at the
  optimum, matching 6.5.3 ("just slightly smaller than 1.0 ... values greater
  than 1.0 mean failure").
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np
import scipy.linalg

import control

from .validation import as_finite_matrix, full_information_matrices

__all__ = [
    "DeltaBlock",
    "SynthesisSetup",
    "HinfResult",
    "additive_weight",
    "multiplicative_weight",
    "disturbance_weight",
    "band_emphasis_weight",
    "effort_weight",
    "noise_weight",
    "delay_model",
    "synthesis_setup",
    "check_hinf_assumptions",
    "hinf_hamiltonians",
    "hinf_riccati",
    "hinf_gamma_opt",
    "fi_hamiltonian",
    "riccati_from_hamiltonian",
    "sensing_comparison_example",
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

    def __post_init__(self):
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
    def mussv(self):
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
    blocks: List[DeltaBlock]
    input_names: List[str]
    output_names: List[str]
    input_groups: Dict[str, slice]
    output_groups: Dict[str, slice]
    weights: Dict[str, object] = field(default_factory=dict)

    @property
    def n_w(self):
        """Number of exogenous inputs ``w`` (= sum of block ``n_out``)."""
        return self.P.ninputs - self.ncon

    @property
    def n_z(self):
        """Number of error outputs ``z`` (= sum of block ``n_in``)."""
        return self.P.noutputs - self.nmeas

    def mu_spec(self):
        """Block list for :class:`cfs_support.mu.BlockStructure`: ``(p, q)`` per
        full block, ``(n, n, "real")`` / ``(n, n, "scalar")`` per repeated one."""
        out = []
        for b in self.blocks:
            if b.kind == "full":
                out.append((b.n_out, b.n_in))
            else:
                out.append((b.n_in, b.n_in, "real" if b.kind == "repeated_real" else "scalar"))
        return out

    def block_slices(self):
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
def additive_weight(level=0.06, zero=50.0, pole=250.0, split=True):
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


def multiplicative_weight(level=0.06, split=True):
    """Constant multiplicative output-uncertainty weight (6.4.4: 6 % on the CFS).

    Returns ``sqrt(level)`` per side if ``split`` else ``level``.
    """
    if not np.isfinite(level) or level <= 0:
        raise ValueError(f"multiplicative_weight: level must be positive, got {level!r}")
    return float(np.sqrt(level) if split else level)


def disturbance_weight(n_integrators=0, gain=1.0, corner=1.0):
    """Disturbance scaling of Fig. 6.4.

    ``gain`` (voice-coil disturbances, ``n_integrators=0``) or
    ``gain/(s+corner)^k`` with ``k = 1, 2`` -- the "single or double
    integration" that moves the proof-mass disturbance emphasis to the lowest
    modes, counteracting the two-zero roll-up of the proof-mass dynamics.  The
    small ``corner`` keeps the weight stable (a pure integrator would violate
    assumption (A1) of :func:`hinfsyn_checked`).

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


def band_emphasis_weight(center, gain, width=0.3):
    """Second-order band emphasis ``(s^2 + 2 g z w0 s + w0^2) / (s^2 + 2 z w0 s + w0^2)``.

    Unity far from ``center`` (rad/s), ``gain`` (> 1) at it, with the
    relative half-power width of the bump set by ``width`` (``z = width/2``).
    A shape for :func:`synthesis_setup`'s ``performance_weight``: it lifts
    a band whose modes the flat weighting leaves below the H-infinity level
    (7.2.3: "the first five modes").
    """
    if not (np.isfinite(center) and center > 0):
        raise ValueError(f"band_emphasis_weight: center must be a positive frequency, got {center!r}")
    if not (np.isfinite(gain) and gain >= 1):
        raise ValueError(f"band_emphasis_weight: gain must be >= 1, got {gain!r}")
    if not (np.isfinite(width) and 0 < width < 2):
        raise ValueError(f"band_emphasis_weight: width must be in (0, 2), got {width!r}")
    z = width / 2
    return _ss(control.tf([1.0, 2 * gain * z * center, center ** 2], [1.0, 2 * z * center, center ** 2]))


def effort_weight(max_gain=10.0):
    """Controller-effort weight ``1/max_gain`` (6.4.3: gain about 10 -> 0.1)."""
    if not np.isfinite(max_gain) or max_gain <= 0:
        raise ValueError(f"effort_weight: max_gain must be positive, got {max_gain!r}")
    return 1.0 / max_gain


def noise_weight(level=0.01):
    """Constant sensor-noise weight (nonzero, so that ``D21`` has full row rank)."""
    if not np.isfinite(level) or level <= 0:
        raise ValueError(f"noise_weight: level must be positive (D21 full row rank), got {level!r}")
    return float(level)


def delay_model(delay=1.5 / FS_CFS, order=2):
    """Pade approximation of the computer delay (6.5.1), via :func:`control.pade`.

    Parameters
    ----------
    delay : float
        Delay in seconds (default 1.5 samples of the 200 Hz computer: one
        sample of computation plus the half-sample lag of the ZOH).
    order : int
        Pade order (thesis: second order).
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
    plant,
    control_inputs=None,
    disturbance_inputs=None,
    measured_outputs=None,
    performance_outputs=None,
    *,
    additive=0.06,
    additive_zero=50.0,
    additive_pole=250.0,
    multiplicative=0.06,
    input_multiplicative=None,
    disturbance_integrators=0,
    disturbance_gain=1.0,
    disturbance_corner=1.0,
    performance_gain=1.0,
    performance_weight=None,
    noise=0.01,
    max_controller_gain=10.0,
    delay=1.5 / FS_CFS,
    pade_order=2,
    structural=None,
):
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
# H-infinity synthesis with assumption checks
# ---------------------------------------------------------------------------
def _partition(P, nmeas, ncon):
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


def check_hinf_assumptions(P, nmeas, ncon, rtol=1e-9, axis_tol=1e-8):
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
    nmeas, ncon : int
    rtol : float
        Relative singular-value tolerance of the rank tests.
    axis_tol : float
        An eigenvalue ``lam`` counts as on the axis / unstable if
        ``Re(lam) >= -axis_tol * (1 + |lam|)``.

    Raises
    ------
    ValueError
        Naming the failed assumption (D12/D21 and their rank, or the
        offending eigenvalue).
    """
    nmeas, ncon = _validate_plant(P, nmeas, ncon)
    A, B1, B2, C1, C2, D11, D12, D21, D22 = _partition(P, nmeas, ncon)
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


def hinf_hamiltonians(P, nmeas, ncon, gamma):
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
    ``D22`` does not enter.

    Returns
    -------
    H_X, J_Y : ndarray, shape (2n, 2n)
    """
    A, B1, B2, C1, C2, D11, D12, D21, D22 = _partition(P, nmeas, ncon)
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


def fi_hamiltonian(A, B1, B2, C1, D12, gamma=1.0):
    """Full-information Hamiltonian of Appendix i, Fig. i.1 (``D11 = 0``, ``D12^T D12 = I``).

    ::

        [ A - B2 D12^T C1                    B1 B1^T / gamma^2 - B2 B2^T ]
        [ -C1^T (I - D12 D12^T)^T (I - D12 D12^T) C1   -(A - B2 D12^T C1)^T ]

    (the appendix has ``gamma = 1``: cost ``||z||^2 - ||w||^2``, eq. i.2).  Its
    stable invariant subspace ``[I; X_inf]`` gives the Riccati equation
    (i.11); in this normalised case it equals ``H_X`` of
    :func:`hinf_hamiltonians`.

    Raises
    ------
    ValueError
        If ``D12^T D12 != I`` (the appendix's assumption).
    """
    A, B1, B2, C1, D12 = full_information_matrices(A, B1, B2, C1, D12)
    At = A - B2 @ D12.T @ C1
    Pp = np.eye(D12.shape[0]) - D12 @ D12.T
    return np.block([[At, B1 @ B1.T / gamma ** 2 - B2 @ B2.T],
                     [-C1.T @ Pp.T @ Pp @ C1, -At.T]])


def riccati_from_hamiltonian(H):
    """Stabilising Riccati solution ``X = X2 X1^-1`` from a Hamiltonian's stable subspace.

    Ordered real Schur form (scipy), as used for ``X_inf``/``Y_inf``.

    Raises
    ------
    ValueError
        Imaginary-axis eigenvalues, or a stable subspace that is not a graph.
    """
    H = as_finite_matrix(H, "H")
    if H.shape[0] != H.shape[1] or H.shape[0] % 2:
        raise ValueError(f"H must be square of even size, got {H.shape}")
    return _ric(H, "H")


def sensing_comparison_example(omegas=(3.0, 12.0), zetas=(0.02, 0.02)):
    """Two-mode system of Fig. 6.2: force input, acceleration and displacement outputs.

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


def _ric(H, what, axis_tol=1e-9):
    """Stabilising solution ``X = X2 X1^-1`` of the Riccati eq. of Hamiltonian ``H``."""
    n = H.shape[0] // 2
    ev = np.linalg.eigvals(H)
    scale = max(1.0, np.max(np.abs(ev)))
    if np.min(np.abs(ev.real)) <= axis_tol * scale:
        raise ValueError(f"{what} Hamiltonian has eigenvalues on the imaginary axis: gamma too small")
    T, Z, sdim = scipy.linalg.schur(H, output="real", sort="lhp")
    if sdim != n:
        raise ValueError(f"{what} Hamiltonian has {sdim} stable eigenvalues, expected {n}")
    X1, X2 = Z[:n, :n], Z[n:, :n]
    if np.linalg.cond(X1) > 1e12:
        raise ValueError(f"{what}: stable subspace is not a graph (X1 singular): gamma too small")
    X = np.linalg.solve(X1.T, X2.T).T
    return 0.5 * (X + X.T)


@dataclass
class RiccatiResult:
    """``X_inf``, ``Y_inf`` and the coupling indicator at one ``gamma``.

    ``feasible`` is True if both Hamiltonians are in dom(Ric), ``X, Y >= 0``
    and ``rho(XY) < gamma^2``; ``reason`` says which test failed otherwise.
    ``rho`` is ``rho(X Y)/gamma^2`` (see module notes), ``rho_raw`` is
    ``rho(X Y)``.
    """

    gamma: float
    X: Optional[np.ndarray]
    Y: Optional[np.ndarray]
    H_X: np.ndarray
    J_Y: np.ndarray
    rho: float
    rho_raw: float
    feasible: bool
    reason: str = ""


def hinf_riccati(P, nmeas, ncon, gamma, psd_tol=1e-8):
    """Solve the two H-infinity Riccati equations at ``gamma`` from their Hamiltonians.

    ``X_inf = Ric(H_X)``, ``Y_inf = Ric(J_Y)`` by ordered real Schur
    decomposition (scipy), see :func:`hinf_hamiltonians`.  Does not raise on
    infeasibility: returns ``feasible=False`` with the reason.

    Returns
    -------
    RiccatiResult
    """
    nmeas, ncon = _validate_plant(P, nmeas, ncon)
    if not np.isfinite(gamma) or gamma <= 0:
        raise ValueError(f"gamma must be positive and finite, got {gamma!r}")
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
        X = _ric(H, "X_inf (H_X)")
        Y = _ric(J, "Y_inf (J_Y)")
    except ValueError as exc:
        reason = str(exc)
    if X is not None and Y is not None:
        ex, ey = np.linalg.eigvalsh(X), np.linalg.eigvalsh(Y)
        if ex.min() < -psd_tol * max(1.0, abs(ex).max()):
            reason = f"X_inf is not positive semidefinite (min eig {ex.min():.3g}): gamma too small"
        elif ey.min() < -psd_tol * max(1.0, abs(ey).max()):
            reason = f"Y_inf is not positive semidefinite (min eig {ey.min():.3g}): gamma too small"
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
    gamma_opt: Optional[float]
    rho: float
    rho_raw: float
    X: np.ndarray
    Y: np.ndarray
    H_X: np.ndarray
    J_Y: np.ndarray
    clnorm: float
    rcond: np.ndarray


def _sb10ad(P, nmeas, ncon, gamma, job, gtol=0.0):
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


def _hinf_norm(sys):
    try:
        return float(control.system_norm(sys, p="inf", print_warning=False))
    except Exception:  # pragma: no cover - slycot unavailable
        w = np.logspace(-3, 4, 2000)
        H = sys(1j * w)
        return float(np.max([np.linalg.norm(H[:, :, k], 2) for k in range(len(w))]))


def hinf_gamma_opt(P, nmeas, ncon, rtol=1e-3, gamma_max=1e8, _checked=False):
    """Optimal H-infinity level by bisection on the Riccati tests of :func:`hinf_riccati`.

    gamma is admissible iff ``R``, ``Rt`` have the right inertia (D11
    condition), both Hamiltonians are in dom(Ric) with ``X_inf, Y_inf >= 0``,
    and ``rho(X_inf Y_inf) < gamma^2``; the admissible set is
    ``(gamma_opt, inf)``.  Written here instead of using SB10AD's own search
    (``job=3``, what :func:`control.hinfsyn` calls) because that estimate was
    found unreliable: on a 2-state test problem it returned 0.26, 0.54 or
    0.64 depending on the initial gamma, while the true optimum is ~0.85
    (SB10AD ``job=4`` itself rejects gamma = 0.8).

    Returns
    -------
    gamma : float
        Smallest admissible gamma found (within ``rtol``; admissible).
    ric : RiccatiResult
        Riccati solutions at that gamma.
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


def hinfsyn_checked(P, nmeas, ncon, gamma=None, *, gamma_factor=1.0, rho_max=None,
                    gamma_tol=1e-4, check=True):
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
    P = _ss(P)
    gamma_opt = None
    if gamma is not None:
        if not np.isfinite(gamma) or gamma <= 0:
            raise ValueError(f"gamma must be positive and finite, got {gamma!r}")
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
            _, K, CL, rcond = _sb10ad(P, nmeas, ncon, g_use, job=4)
            break
        except ValueError:
            if gamma is not None or k >= 20:
                raise
            g_use *= 1.0 + max(gamma_tol, 1e-6) * 2 ** k
            ric = hinf_riccati(P, nmeas, ncon, g_use)
            k += 1
    clnorm = _hinf_norm(CL)
    return HinfResult(K=K, CL=CL, gamma=float(g_use), gamma_opt=gamma_opt, rho=ric.rho,
                      rho_raw=ric.rho_raw, X=ric.X, Y=ric.Y, H_X=ric.H_X, J_Y=ric.J_Y,
                      clnorm=clnorm, rcond=rcond)
