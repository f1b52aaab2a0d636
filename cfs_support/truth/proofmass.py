"""Nonlinear proof-mass actuators on the CFS truth (thesis 3.4.2, 7.2.4, Figs. 7.5-7.6).

The linear truth (:mod:`cfs_support.truth`) models each proof-mass actuator
by its closed local loop, eq. 3.14: the moving mass ``m_p`` follows the
displacement command ``d`` through ``G(s) = p1 p2 / ((s+p1)(s+p2))`` and the
structure feels ``F = m_p s^2 G(s) d``.  The thesis gives three reasons why
the proof masses nevertheless control the CFS poorly (7.2.4, caption of
Fig. 7.5) and a fourth in Fig. 7.6:

(i)   they impart force inertially, not in the structural load path;
(ii)  they are small (``m_p`` of a 0.45 kg actuator moves);
(iii) they are nonlinear because of stiction ("at low amplitudes of motion,
      stiction overwhelms the inductive force trying to move the mass",
      3.4.2);
(iv)  "signals at nearby accelerometers are corrupted by noise in the proof
      mass bearings" (Fig. 7.6).

(i) and (ii) are already in the linear truth.  This module adds the physics
behind (iii) and (iv) so that they *follow from* a simulation rather than
being asserted.

Physical actuator model
-----------------------
Each actuator ``j`` is a mass ``m_p`` (``proof_mass_loop.moving_mass`` of the
truth parameters) on a linear bearing fixed to the bottom platform at the
mid-point of side ``j``, free to slide along the side direction ``n_j``.
``s_j`` is its displacement *relative to the platform*, measured by the LVDT,
positive against ``n_j`` (so that a positive ``s_j`` pushes the structure
along ``+n_j``, the truth's sign convention).  Its absolute position along
``n_j`` is ``u_j - s_j`` with ``u_j = b_j^T q`` the platform motion at the
actuator (``b_j`` = column ``j`` of the truth's ``B_pm``).  Forces on the
mass along ``s_j``:

* motor ``f_j = sat(k_p (d_j - s_j) - k_m s_j')`` - the local
  displacement-tracking loop (a PD on the LVDT reading, derivative on the
  measurement, as for an analog loop-shaped controller) saturated at the
  rated force ``+-6.5 N`` (3.4.2);
* bearing friction ``-b_v s_j' - phi_j`` with ``phi_j`` the Coulomb +
  stiction (Stribeck) part, :class:`BearingFriction`;
* bearing (rolling) noise ``n_j(t)``, broadband.

All of them are *internal* forces between mass and platform: the platform
feels the reaction ``F_j = f_j - b_v s_j' - phi_j + n_j = m_p (s_j'' - u_j'')``
along ``+n_j``.  The structure is the truth's ``M, D, K`` (:func:`truth.build_mdk`)
whose ``M`` lumps the whole 0.45 kg actuator (housing *and* moving mass) as
a point mass at the actuator.  Taking the moving mass out along ``n_j``
(``M_s = M - m_p B_pm B_pm^T``) and writing its own equation gives exactly::

    M q'' - m_p B_pm s''       = -D q' - K q + B_vc w          (structure)
    m_p s'' - c m_p B_pm^T q'' = k_p (d - s) - k_d s' + g      (proof masses)

with ``k_d = k_m + b_v`` and ``g = n - phi - (f_lin - sat(f_lin))``.  The
gains are ``k_p = m_p p1 p2`` and ``k_d = m_p (p1 + p2)``, so the sliding,
unsaturated loop is exactly ``s = G(s) d`` on a fixed base.  ``c = 1``
(``platform_feedback=True``, default) is the physical system: the platform's
acceleration ``u''`` disturbs the local loop.  ``c = 0`` drops that term -
the truth's assumption ("the feedback of the platform's own acceleration
into the local loop is neglected", truth/cfs.py) - and then the friction-free
model *is* :func:`truth.cfs_truth` (tested).  With ``c = 1`` the mass matrix
is symmetric positive definite (the kinetic energy
``1/2 q'^T M_s q' + 1/2 m_p sum (u_j' - s_j')^2``), so the mechanical energy
``1/2 z'^T M z' + 1/2 q^T K q + 1/2 k_p |s|^2`` can only be dissipated (by
``D``, ``k_d`` and friction) when ``d = 0``: :meth:`ProofMassModel.energy`.

Friction (:class:`BearingFriction`): Stribeck curve
``phi = sign(v) (F_c + (F_s - F_c) exp(-(v/v_s)^2))`` while sliding and a
Karnopp-type stick phase: a stuck mass stays stuck while the friction force
needed to keep it stuck is below the breakaway force ``F_s``.  Defaults:
``F_s = 0.20 N`` (3 % of the rated 6.5 N), ``F_c = 0.15 N``,
``v_s = 2 mm/s``, ``b_v = 0.5 N s/m`` (of the loop's total 28.7 N s/m).  With
a PD loop a stuck mass breaks away only if ``|k_p (d - s)| > F_s``: commands
below ``F_s / k_p = 0.27 mm`` produce *no* force at all (3.4.2's "stiction
overwhelms the inductive force").  The thesis's cure, "a nonlinear
controller which gives a large gain at low velocities", is available as
:class:`StictionCompensation` (off by default: the truth's local loop is the
linear one).  These numbers are engineering estimates, not thesis values.
The motor saturates at the rated ``+-6.5 N`` (``force_limit``); an optional
command limiter ``stroke`` models the finite travel (no default: the thesis
gives none).

Bearing noise: independent white Gaussian force of RMS ``bearing_noise``
(N) per actuator, held over each internal step (bandwidth ``fs_internal/2``
= 1 kHz).  Being an internal force pair it reaches the platform through the
local loop's high-pass ``s^2/((s+p1)(s+p2))`` (the mass is free above
``p1``), so it shows up most on the colocated accelerometer on the same
platform and is filtered by the bays before reaching platform 2.

Time integration
----------------
The system is linear except for the friction ``phi`` and the saturation
excess, which enter as a held (zero-order) force ``g`` over each internal
step ``h = 1/fs_internal`` (default 2 kHz = 10 steps per 200 Hz controller
sample).  The linear part is integrated *exactly* (matrix exponential of the
augmented ``[A B; 0 0]``), so with friction off the simulation is the exact
ZOH solution.  Friction is an implicit, event-free time-stepping law (in the
spirit of Moreau/Stewart): per step, the friction forces of the actuators in
the stick set ``S`` are those that make their relative velocity at the end
of the step zero (one small linear solve with the exact 3x3 velocity
sensitivity ``dv/dg``, so the three actuators, coupled through the
structure, stick consistently); an actuator leaves ``S`` when that force
exceeds ``F_s`` (breakaway, or a reversal through zero velocity) and enters
``S`` when its velocity would change sign within the step and the stick
force is admissible.  Sliding actuators get the Stribeck force at the
step's initial velocity.  A mass that stays stuck through a step has its
``s`` held exactly (otherwise the held stick force would let it creep by
``O(h^2)`` per step).  Errors are first order in ``h`` at stick/slip
transitions only.  Between transitions the stepping law is linear, and a
whole 200 Hz period is done as one stacked matrix product per stick/slide
pattern (``integrator="auto"``, identical to ``"step"`` to ~1e-9 relative,
tested).  Cost on this machine: ~0.7 s per 40.96 s record when the masses
stay in one regime, 2-4 s with frequent stick-slip.

API
---
* :func:`proof_mass_model` -> :class:`ProofMassModel` (linear part,
  :meth:`~ProofMassModel.linear_system`, :meth:`~ProofMassModel.energy`).
* :func:`simulate_proof_mass_loop` -> :class:`ProofMassSimulation`: the
  200 Hz closed (or open) loop in the time domain.
* :func:`measure_proof_mass_frf` / :func:`effective_gain_vs_amplitude`:
  chirp FRFs through the nonlinear actuator at a given amplitude and the
  describing-function gain vs amplitude; :func:`sine_describing_function`:
  the sinusoidal-input describing function of a local loop.
* :func:`disturbance_frf` -> :class:`DisturbanceFRF`: Fig. 7.5's open- vs
  closed-loop RMS disturbance response through the nonlinear actuators.
* :func:`noise_floor`: Welch PSD of the sampled accelerometers (Fig. 7.6).

Typical use (Chapter 7 notebook)::

    from cfs_support.truth import proofmass as pm
    model = pm.proof_mass_model()                  # build once, reuse (caches)
    # Fig. 7.5: controller Kd (3 accelerometers 4-6 -> 3 proof-mass commands, dt = 1/200)
    r = pm.disturbance_frf(Kd, amplitude=2.0, model=model)     # vc1 chirp, 2 N peak
    r.omega, r.rms_open, r.rms_closed                           # RMS over all six sensors
    # small vs large disturbance, finite travel
    pm.disturbance_frf(Kd, 0.05, model=model); pm.disturbance_frf(Kd, 13.0, model=model, stroke=0.0127)
    # Fig. 7.6: proof mass 1 -> accelerometers, with bearing noise, 3 averages
    f = pm.measure_proof_mass_frf(5e-3, actuator=0, n_avg=3, model=model)
    f.H[:, 3, 0], f.H_ref[:, 3, 0]                             # colocated: noisy vs linear
    # describing function of the stiction
    g = pm.effective_gain_vs_amplitude([1e-4, 1e-3, 1e-2], bearing_noise=0.0, model=model)

Effect of the platform feedback (``platform_feedback=True`` vs the truth's
approximation): structural modes shift by at most 0.14 % (mode 6), modal
dampings rise slightly (mode 6: 1.86 % -> 1.98 %), and the local-loop poles
move from (31, 160) to about (30.4, 181) rad/s - the identified ``p1, p2``
of a real rig are those of the coupled loop.

Discrete controller
-------------------
As :func:`implementation.closed_loop_discrete`: the accelerometers are
sampled at ``fs`` (200 Hz), the controller output computed from sample
``k`` is applied (held) from sample ``k+1`` on (one-sample computation
delay), ``d = sign * K y`` (+ an optional open-loop command).  The external
disturbance acts at voice coil 1 (7.2.4), or at any voice coil.

Everything is SI (kg, m, s, N); frequencies in rad/s.  This module is part
of the truth side of the hard wall: estimation and control code must not
import it.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
import scipy.linalg as sla

import control
from tqdm import tqdm

from ..validation import as_finite_matrix, as_rng
from . import cfs

__all__ = [
    "FORCE_RANGE",
    "DEFAULT_BEARING_NOISE",
    "BearingFriction",
    "StictionCompensation",
    "ProofMassModel",
    "proof_mass_model",
    "ProofMassSimulation",
    "simulate_proof_mass_loop",
    "ProofMassFRF",
    "measure_proof_mass_frf",
    "effective_gain_vs_amplitude",
    "sine_describing_function",
    "noise_floor",
    "DisturbanceFRF",
    "disturbance_frf",
]

#: Rated proof-mass force, N (+-1.5 lb at +-5 V, 3.4.2).
FORCE_RANGE = 6.5
#: Default RMS bearing-noise force per actuator, N (white, 1 kHz band).  An
#: engineering estimate (a quarter of the breakaway force): with it a 5 mm
#: chirp on proof mass 1 gives an FRF to the colocated accelerometer 4 whose
#: low-frequency part (1-5 rad/s) is off by ~50 % (median), while
#: accelerometers 1-3 on platform 2 stay within ~1 % - Fig. 7.6.
DEFAULT_BEARING_NOISE = 0.05


# ----------------------------------------------------------------------------
# friction law
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class BearingFriction:
    """Coulomb + stiction (Stribeck) + viscous friction in a proof-mass bearing.

    Sliding friction force (opposing the relative velocity ``v``)::

        phi(v) = sign(v) * (coulomb + (static - coulomb) * exp(-(v / stribeck_velocity)**2))
                 + viscous * v

    and, at rest, any force up to ``static`` (the breakaway force).

    Attributes
    ----------
    static : float
        Breakaway (stiction) force ``F_s``, N.  Default 0.20 N = 3 % of the
        rated 6.5 N (3.4.2); an engineering estimate.
    coulomb : float
        Kinetic (Coulomb) force ``F_c <= F_s``, N.  Default 0.15 N.
    stribeck_velocity : float
        Stribeck velocity ``v_s``, m/s (default 2 mm/s).
    viscous : float
        Viscous bearing coefficient ``b_v``, N s/m (default 0.5).  It is part
        of the local loop's total damping ``m_p (p1 + p2)`` (the motor's
        derivative gain is reduced by ``b_v``), so it does not change the
        sliding small-signal loop ``G(s)``.
    """

    static: float = 0.20
    coulomb: float = 0.15
    stribeck_velocity: float = 2e-3
    viscous: float = 0.5

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not np.isscalar(v) or not np.isfinite(v):
                raise ValueError(f"friction {f.name} must be a finite number, got {v!r}")
            if v < 0:
                raise ValueError(f"friction {f.name} must be non-negative, got {v!r}")
        if self.stribeck_velocity <= 0:
            raise ValueError(f"friction stribeck_velocity must be positive, got {self.stribeck_velocity!r}")
        if self.coulomb > self.static:
            raise ValueError(
                f"friction coulomb force ({self.coulomb}) must not exceed the static "
                f"(breakaway) force ({self.static})")

    @property
    def active(self) -> bool:
        """True if there is any dry (Coulomb/stiction) friction."""
        return self.static > 0

    def sliding_force(self, v: ArrayLike) -> np.ndarray:
        """Dry part of the sliding friction, ``sign(v) (F_c + (F_s-F_c) exp(-(v/v_s)^2))``."""
        v = np.asarray(v, float)
        return np.sign(v) * (self.coulomb + (self.static - self.coulomb)
                             * np.exp(-(v / self.stribeck_velocity) ** 2))


FRICTIONLESS = BearingFriction(static=0.0, coulomb=0.0, stribeck_velocity=1.0, viscous=0.0)


@dataclass(frozen=True)
class StictionCompensation:
    """Low-velocity gain boost of the local loop (3.4.2's nonlinear local controller).

    "At low amplitudes of motion, stiction overwhelms the inductive force
    trying to move the mass.  Here, a large gain is necessary ... a nonlinear
    controller which gives a large gain at low velocities and a small gain
    for large velocities is necessary" (3.4.2).  Modelled as a boost of the
    position gain, ``k_p (1 + gain * max(0, 1 - |s'|/velocity)**2) (d - s)``:
    ``1 + gain`` times the stiffness at rest (breakaway for
    ``|d - s| > F_s / (k_p (1 + gain))``), exactly the linear loop ``G`` once
    ``|s'| >= velocity``.  Off by default (the truth's loop is the linear
    one); the thesis gives no numbers, so ``gain`` and ``velocity`` are free.

    Attributes
    ----------
    gain : float
        Extra relative stiffness at zero velocity (>= 0), default 5.
    velocity : float
        Velocity above which the boost vanishes, m/s (> 0), default 5 mm/s.
    """

    gain: float = 5.0
    velocity: float = 5e-3

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not np.isscalar(v) or not np.isfinite(v) or v < 0:
                raise ValueError(f"stiction compensation {f.name} must be a finite non-negative "
                                 f"number, got {v!r}")
        if self.velocity <= 0:
            raise ValueError(f"stiction compensation velocity must be positive, got {self.velocity!r}")


def _as_compensation(comp):
    if comp is None or comp is False:
        return None
    if comp is True or comp == "default":
        return StictionCompensation()
    if isinstance(comp, StictionCompensation):
        return comp if comp.gain > 0 else None
    if isinstance(comp, dict):
        names = {f.name for f in fields(StictionCompensation)}
        bad = set(comp) - names
        if bad:
            raise ValueError(f"unknown stiction_compensation parameter(s) {sorted(bad)}; "
                             f"allowed: {sorted(names)}")
        c = StictionCompensation(**comp)
        return c if c.gain > 0 else None
    raise TypeError(f"stiction_compensation must be None, True, a dict or a StictionCompensation, "
                    f"got {type(comp).__name__}")


def _as_friction(friction):
    if friction is None:
        return FRICTIONLESS
    if isinstance(friction, str):
        if friction == "default":
            return BearingFriction()
        if friction in ("none", "off"):
            return FRICTIONLESS
        raise ValueError(f"friction must be 'default', None, a dict or a BearingFriction, got {friction!r}")
    if isinstance(friction, BearingFriction):
        return friction
    if isinstance(friction, dict):
        names = {f.name for f in fields(BearingFriction)}
        bad = set(friction) - names
        if bad:
            raise ValueError(f"unknown friction parameter(s) {sorted(bad)}; allowed: {sorted(names)}")
        return BearingFriction(**friction)
    raise TypeError(f"friction must be 'default', None, a dict or a BearingFriction, got "
                    f"{type(friction).__name__}")


def _nonneg(x, name):
    if not np.isscalar(x) or not np.isfinite(x) or x < 0:
        raise ValueError(f"{name} must be a finite non-negative number, got {x!r}")
    return float(x)


# ----------------------------------------------------------------------------
# the coupled linear part
# ----------------------------------------------------------------------------
@dataclass
class ProofMassModel:
    """Structure + three proof masses + their linear local loops (continuous time).

    States ``x = [q (9), s (3), q' (9), s' (3)]`` (+ 24 anti-alias filter
    states); inputs ``u = [d (3) commands, w (3) voice-coil forces, g (3)
    internal mass-platform forces]``.  See the module docstring for the
    equations.

    Attributes
    ----------
    A, B : ndarray
        ``x' = A x + B u``.
    C_acc, D_acc : ndarray
        Accelerometer outputs (6) ``y = C_acc x + D_acc u`` (through the
        Butterworth if ``antialias``).
    C_force, D_force : ndarray
        Reaction forces on the platform along ``+n_j`` (3).
    M, K, D : ndarray
        12x12 mechanical matrices of ``z = [q, s]`` (``M`` symmetric only if
        ``platform_feedback``).
    m_p, p1, p2, k_p, k_d : float
        Moving mass, loop poles, loop stiffness ``m_p p1 p2`` and total loop
        damping ``m_p (p1 + p2)``.
    platform_feedback, antialias : bool
    i_s, i_v : ndarray
        Indices of ``s`` and ``s'`` in ``x``.
    n_mech : int
        Number of mechanical states (24).
    """

    A: np.ndarray
    B: np.ndarray
    C_acc: np.ndarray
    D_acc: np.ndarray
    C_force: np.ndarray
    D_force: np.ndarray
    M: np.ndarray
    K: np.ndarray
    D: np.ndarray
    m_p: float
    p1: float
    p2: float
    k_p: float
    k_d: float
    platform_feedback: bool
    antialias: bool
    i_s: np.ndarray
    i_v: np.ndarray
    n_mech: int
    _disc: dict = field(default_factory=dict, repr=False)

    @property
    def nstates(self) -> int:
        """Number of states of the linear part."""
        return self.A.shape[0]

    def linear_system(self) -> control.StateSpace:
        """Friction-free small-signal model as a :class:`control.StateSpace`.

        Inputs ``vc1..vc3`` (N), ``pm1..pm3`` (displacement commands, m);
        outputs ``acc1..acc6`` (m/s^2) - the same channels as
        ``truth.cfs_truth()`` (equal to it when ``platform_feedback=False``
        and ``antialias=False``).
        """
        Bm = np.hstack([self.B[:, 3:6], self.B[:, 0:3]])
        Dm = np.hstack([self.D_acc[:, 3:6], self.D_acc[:, 0:3]])
        return control.ss(self.A, Bm, self.C_acc, Dm, inputs=list(cfs.INPUT_NAMES),
                          outputs=list(cfs.OUTPUT_NAMES), name="cfs_proof_mass_linear")

    def energy(self, x: ArrayLike) -> np.ndarray:
        """Mechanical energy ``1/2 z'^T M z' + 1/2 z^T K z`` of states ``x`` (..., nstates).

        ``K`` includes the local loop's stiffness ``k_p`` (the energy of the
        position loop with ``d = 0``).  Needs ``platform_feedback=True``
        (otherwise the equations are not those of a mechanical system).
        """
        if not self.platform_feedback:
            raise ValueError("energy is defined only for platform_feedback=True "
                             "(the truth's approximation is not a mechanical system)")
        x = np.asarray(x, float)
        if x.shape[-1] != self.nstates:
            raise ValueError(f"x must have {self.nstates} states in its last axis, got shape {x.shape}")
        z, zd = x[..., :12], x[..., 12:24]
        return 0.5 * np.einsum("...i,ij,...j->...", zd, self.M, zd) + \
            0.5 * np.einsum("...i,ij,...j->...", z, self.K, z)

    def discretized(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact ZOH transition ``(Phi, Gamma)`` for step ``h`` (cached)."""
        key = float(h)
        if key not in self._disc:
            n, m = self.B.shape
            E = np.zeros((n + m, n + m))
            E[:n, :n] = self.A * h
            E[:n, n:] = self.B * h
            F = sla.expm(E)
            self._disc[key] = (F[:n, :n].copy(), F[:n, n:].copy())
        return self._disc[key]


def proof_mass_model(params: dict[str, Any] | None = None, platform_feedback: bool = True,
                     antialias: bool = False) -> ProofMassModel:
    """Build the coupled structure/proof-mass model (module docstring, eq. 3.14).

    Parameters
    ----------
    params : dict, optional
        Truth parameters (default ``data/cfs_truth.json``); ``m_p``, ``p1``,
        ``p2`` come from its ``proof_mass_loop`` entry.
    platform_feedback : bool
        Include the platform acceleration in the proof masses' relative
        dynamics (physical, default).  ``False`` is the truth's
        approximation; the friction-free model then equals
        :func:`truth.cfs_truth`.
    antialias : bool
        4-pole 100 Hz Butterworth on the accelerometers (3.4.3), as in the
        truth.

    Returns
    -------
    ProofMassModel
    """
    params = cfs.parameters_or_default(params)
    pl = params["proof_mass_loop"]
    m_p, p1, p2 = float(pl["moving_mass"]), float(pl["p1"]), float(pl["p2"])
    if not (m_p > 0 and p1 > 0 and p2 > 0):
        raise ValueError("proof_mass_loop needs positive moving_mass, p1 and p2")
    d = cfs.build_mdk(params)
    M9, D9, K9 = d["M"], d["D"], d["K"]
    Bpm, Bvc, Cacc = d["B_pm"], d["B_vc"], d["C_acc"]
    Ms = M9 - m_p * Bpm @ Bpm.T
    if np.min(np.linalg.eigvalsh(0.5 * (Ms + Ms.T))) <= 0:
        raise ValueError(f"moving mass m_p={m_p} kg exceeds the actuator mass lumped in the platform")
    k_p, k_d = m_p * p1 * p2, m_p * (p1 + p2)
    c = 1.0 if platform_feedback else 0.0
    I3, Z3 = np.eye(3), np.zeros((3, 3))
    Mb = np.block([[M9, -m_p * Bpm], [-c * m_p * Bpm.T, m_p * I3]])
    Kb = sla.block_diag(K9, k_p * I3)
    Db = sla.block_diag(D9, k_d * I3)
    Bb = np.block([[np.zeros((9, 3)), Bvc, np.zeros((9, 3))], [k_p * I3, Z3, I3]])
    Mi = np.linalg.inv(Mb)
    A = np.block([[np.zeros((12, 12)), np.eye(12)], [-Mi @ Kb, -Mi @ Db]])
    B = np.vstack([np.zeros((12, 9)), Mi @ Bb])
    acc_rows = np.hstack([Cacc, np.zeros((6, 3))]) @ np.hstack([-Mi @ Kb, -Mi @ Db])
    C_acc = acc_rows
    D_acc = np.hstack([Cacc, np.zeros((6, 3))]) @ Mi @ Bb
    # reaction on the platform along +n: k_p (d - s) - k_d s' + g
    C_force = np.zeros((3, 24))
    C_force[:, 9:12] = -k_p * I3
    C_force[:, 21:24] = -k_d * I3
    D_force = np.hstack([k_p * I3, Z3, I3])
    n_mech = 24
    if antialias:
        Af, Bf, Cf, Df = cfs.butterworth_bank(6)
        nf = Af.shape[0]
        A = np.block([[A, np.zeros((n_mech, nf))], [Bf @ C_acc, Af]])
        B = np.vstack([B, Bf @ D_acc])
        C_acc = np.hstack([Df @ C_acc, Cf])
        D_acc = Df @ D_acc
        C_force = np.hstack([C_force, np.zeros((3, nf))])
    for X, nm in ((A, "A"), (B, "B"), (C_acc, "C"), (D_acc, "D")):
        as_finite_matrix(X, name=nm)
    return ProofMassModel(A=A, B=B, C_acc=C_acc, D_acc=D_acc, C_force=C_force, D_force=D_force,
                          M=Mb, K=Kb, D=Db, m_p=m_p, p1=p1, p2=p2, k_p=k_p, k_d=k_d,
                          platform_feedback=bool(platform_feedback), antialias=bool(antialias),
                          i_s=np.arange(9, 12), i_v=np.arange(21, 24), n_mech=n_mech)


# ----------------------------------------------------------------------------
# friction time stepping
# ----------------------------------------------------------------------------
class _StickSolver:
    """Stick-set solves ``Gv[S,S] phi_S = rhs`` for the 7 non-empty sets (precomputed).

    Pure-Python 3x3 arithmetic: for three channels it is several times
    faster than numpy's per-call overhead.
    """

    def __init__(self, Gv):
        self.Gv = [list(map(float, row)) for row in np.asarray(Gv)]
        self.inv = {}
        for mask in range(1, 8):
            S = [j for j in range(3) if mask >> j & 1]
            sub = np.asarray(Gv)[np.ix_(S, S)]
            if np.linalg.cond(sub) > 1e12:
                raise ValueError("singular proof-mass velocity sensitivity (internal step too small?)")
            self.inv[mask] = (S, [list(map(float, row)) for row in np.linalg.inv(sub)])


def _friction_step(v0, vfree, stuck, fr, solver):
    """Dry-friction forces of one internal step (module docstring).

    Parameters
    ----------
    v0 : list of 3 float
        Relative velocities at the start of the step.
    vfree : list of 3 float
        End-of-step velocities without dry friction.
    stuck : list of 3 bool
        Stick flags at the start of the step (updated in place).
    fr : BearingFriction
    solver : _StickSolver

    Returns
    -------
    phi : list of 3 float
        Dry friction forces (opposing ``s'``) held over the step.
    """
    Gv = solver.Gv
    Fs, Fc, vs = fr.static, fr.coulomb, fr.stribeck_velocity
    phi = [0.0, 0.0, 0.0]
    inS = [False, False, False]
    tried = [False, False, False]
    for j in range(3):
        if stuck[j] or v0[j] == 0.0:
            inS[j] = tried[j] = True
        else:
            phi[j] = math.copysign(Fc + (Fs - Fc) * math.exp(-(v0[j] / vs) ** 2), v0[j])
    for _ in range(8):
        changed = False
        mask = inS[0] | inS[1] << 1 | inS[2] << 2
        if mask:
            S, Ainv = solver.inv[mask]
            rhs = []
            for j in S:
                r = vfree[j]
                row = Gv[j]
                for l in range(3):
                    if not inS[l]:
                        r -= row[l] * phi[l]
                rhs.append(r)
            nS = len(S)
            for a, j in enumerate(S):
                row = Ainv[a]
                acc = 0.0
                for b in range(nS):
                    acc += row[b] * rhs[b]
                phi[j] = acc
            for j in S:
                if abs(phi[j]) > Fs:            # breakaway / reversal through v = 0
                    inS[j] = False
                    phi[j] = math.copysign(Fs, phi[j])
                    changed = True
            if changed:
                continue
        for j in range(3):
            if not inS[j] and not tried[j]:
                row = Gv[j]
                vn = vfree[j] - row[0] * phi[0] - row[1] * phi[1] - row[2] * phi[2]
                if vn * v0[j] < 0.0:
                    inS[j] = tried[j] = True
                    changed = True
        if not changed:
            break
    stuck[0], stuck[1], stuck[2] = inS
    return phi


class _Records:
    """Preallocated internal-rate records filled by the integrator."""

    def __init__(self, nfine, nx):
        self.X = np.full((nfine, nx), np.nan)
        self.U = np.zeros((nfine, 9))
        self.phi = np.zeros((nfine, 3))
        self.stuck = np.zeros((nfine, 3), bool)
        self.motor = np.zeros((nfine, 3))


class _Integrator:
    """Exact-ZOH linear part + implicit stick/slip friction, one controller period at a time.

    ``slow_period`` applies the step-by-step law of the module docstring.
    ``fast_period`` exploits that, between stick/slip transitions and
    without saturation, the stepping law is *linear*: with the stick set
    ``S`` fixed, the stick forces are a linear function of the state and
    inputs, and the sliding masses (``|v| >= 4 v_s``, where the Stribeck
    term is below ``1e-7 (F_s - F_c)``) feel a constant ``F_c``.  The whole
    period is then one stacked matrix product per stick/slide pattern
    (``3^3`` patterns, built lazily); it is accepted only if the result
    satisfies the pattern's assumptions at every internal step (stick
    forces within ``+-F_s``, sliding velocities of constant sign above
    ``4 v_s``, motor force within the limit), otherwise the period is redone
    by ``slow_period``.  Both give the same result to rounding (tested).
    """

    def __init__(self, model, h, substeps, fr, force_limit, comp=None):
        Phi, Gam = model.discretized(h)
        self.Phi, self.Gam = Phi, Gam
        self.nx = model.nstates
        self.PG = np.hstack([Phi, Gam])
        self.Gg = Gam[:, 6:9]
        self.iv = slice(int(model.i_v[0]), int(model.i_v[-1]) + 1)
        self.i_s = slice(int(model.i_s[0]), int(model.i_s[-1]) + 1)
        self.fr = fr
        self.solver = _StickSolver(self.Gg[self.iv]) if fr.active else None
        self.k_p = model.k_p
        self.k_m = model.k_d - fr.viscous
        self.limit = force_limit
        self.ss = substeps
        self.comp = comp
        self.vthr = 4.0 * fr.stribeck_velocity
        if comp is not None:
            self.vthr = max(self.vthr, comp.velocity)
        self._C_acc, self._D_acc = model.C_acc, model.D_acc
        self._sv_idx = np.r_[np.arange(self.i_s.start, self.i_s.stop),
                             np.arange(self.iv.start, self.iv.stop)]
        self.modes = {}
        self.n_fast = 0
        self.n_slow = 0

    def _mode(self, key):
        """Stacked linear maps of one period for a stick/slide pattern.

        ``key[j]`` is 0 (stuck), +1 or -1 (sliding in that direction) for
        each actuator, or ``None`` for the frictionless system.  The period
        is linear in ``z = [x0 (nx), d (3), w (3), f_slide (3), nb (3 ss)]``.
        Returns ``(step, check_b, recon)``: ``step @ z`` stacks the end
        state, the accelerometers at the first internal step and the
        constraint values (accepted if ``<= check_b``); ``recon @ z`` stacks
        the internal states, dry friction forces and motor forces.
        """
        if key in self.modes:
            return self.modes[key]
        nx, ss, fr = self.nx, self.ss, self.fr
        Phi, Gam, Gg = self.Phi, self.Gam, self.Gg
        Phiv, Gamv = Phi[self.iv], Gam[self.iv]
        Gv = Gamv[:, 6:9]
        S = [] if key is None else [j for j in range(3) if key[j] == 0]
        R = [] if key is None else [j for j in range(3) if key[j] != 0]
        P = np.zeros((3, nx))
        Qc = np.zeros((3, 9))
        Qn = np.zeros((3, 3))
        if S:
            Ainv = np.linalg.inv(Gv[np.ix_(S, S)])
            P[S] = Ainv @ Phiv[S]
            Qc[np.ix_(S, range(6))] = Ainv @ Gamv[S, 0:6]
            if R:
                Qc[np.ix_(S, [6 + j for j in R])] = -Ainv @ Gv[np.ix_(S, R)]
            Qn[S] = Ainv @ Gv[S]
        for j in R:
            Qc[j, 6 + j] = 1.0
        As = Phi - Gg @ P
        Bc = np.hstack([Gam[:, 0:6], np.zeros((nx, 3))]) - Gg @ Qc
        Bn = Gg @ (np.eye(3) - Qn)
        for j in S:                     # stuck: s held, s' = 0 (the projection of slow_period)
            js, jv = self.i_s.start + j, self.iv.start + j
            for M_ in (As, Bc, Bn):
                M_[js] = 0.0
                M_[jv] = 0.0
            As[js, js] = 1.0
        nz = nx + 9 + 3 * ss
        Xz = np.zeros((ss + 1, nx, nz))           # state at internal step i as a map of z
        Xz[0, :, :nx] = np.eye(nx)
        for i in range(ss):
            Xz[i + 1] = As @ Xz[i]
            Xz[i + 1][:, nx:nx + 9] += Bc
            Xz[i + 1][:, nx + 9 + 3 * i:nx + 12 + 3 * i] += Bn
        phiz = np.zeros((ss, 3, nz))              # dry friction at step i
        motz = np.zeros((ss, 3, nz))              # (unsaturated) motor force at step i
        for i in range(ss):
            phiz[i] = P @ Xz[i]
            phiz[i][:, nx:nx + 9] += Qc
            phiz[i][:, nx + 9 + 3 * i:nx + 12 + 3 * i] += Qn
            motz[i] = -self.k_p * Xz[i][self.i_s] - self.k_m * Xz[i][self.iv]
            motz[i][:, nx:nx + 3] += self.k_p * np.eye(3)
        # accelerometers at step 0: C x0 + D [d, w, nb0 - phi0]
        C, D = self._C_acc, self._D_acc
        yz = C @ Xz[0] - D[:, 6:9] @ phiz[0]
        yz[:, nx:nx + 6] += D[:, 0:6]
        yz[:, nx + 9:nx + 12] += D[:, 6:9]
        rows, bnd = [], []
        if self.limit is not None:
            M_ = motz.reshape(-1, nz)
            rows += [M_, -M_]
            bnd += [np.full(2 * M_.shape[0], self.limit)]
        for j in S:
            F_ = phiz[:, j, :]
            rows += [F_, -F_]
            bnd += [np.full(2 * ss, fr.static)]
        for j in R:
            V_ = Xz[1:, self.iv][:, j, :]
            rows += [-key[j] * V_]
            bnd += [np.full(ss, -self.vthr)]
        Cz = np.vstack(rows) if rows else np.zeros((0, nz))
        step = np.vstack([Xz[ss], yz, Cz])
        check_b = np.concatenate(bnd) if bnd else np.zeros(0)
        recon = np.vstack([Xz[:ss].reshape(-1, nz), phiz.reshape(-1, nz), motz.reshape(-1, nz)])
        mode = (step, check_b, recon)
        self.modes[key] = mode
        return mode

    def fast_period(self, x0, d, w, nb, stuck):
        """Try the block update; return ``(x_end, y0, key, z, extra)`` or None.

        With stiction compensation, a stuck mass (``s' = 0``, so the boost is
        exactly ``gain``) gets the constant extra motor force
        ``k_p gain (d - s)`` over the period, added to the internal-force
        input; sliding masses must stay above the boost velocity.
        """
        fr, nx, comp = self.fr, self.nx, self.comp
        fsl = [0.0, 0.0, 0.0]
        extra = None
        if fr.active:
            key = [0, 0, 0]
            for j in range(3):
                if not stuck[j]:
                    vj = x0[self.iv.start + j]
                    if abs(vj) < self.vthr:
                        return None
                    key[j] = 1 if vj > 0 else -1
                    fsl[j] = key[j] * fr.coulomb
            key = tuple(key)
            if comp is not None:
                extra = np.array([self.k_p * comp.gain * (d[j] - x0[self.i_s.start + j])
                                  if key[j] == 0 else 0.0 for j in range(3)])
                nb = nb + extra
        else:
            if comp is not None:
                return None
            key = None
        step, check_b, _ = self._mode(key)
        z = np.concatenate([x0, d, w, fsl, nb.ravel()])
        res = step @ z
        if check_b.size:
            if extra is not None and self.limit is not None:
                e_rep = np.tile(extra, self.ss)
                check_b = check_b.copy()
                check_b[:e_rep.size] -= e_rep
                check_b[e_rep.size:2 * e_rep.size] += e_rep
            if not np.all(res[nx + 6:] <= check_b):
                return None
        self.n_fast += 1
        return res[:nx], res[nx:nx + 6], key, z, extra

    def reconstruct(self, key, Z, R0, out, E=None):
        """Fill the internal-rate records of the fast periods ``Z`` (rows) starting at rows ``R0``.

        ``E`` (n_periods, 3): extra (compensation) motor forces of the periods.
        """
        if not len(Z):
            return
        nx, ss = self.nx, self.ss
        recon = self._mode(key)[2]
        Zm = np.asarray(Z)
        res = Zm @ recon.T
        npd = Zm.shape[0]
        Xs = res[:, :ss * nx].reshape(npd, ss, nx)
        ph = res[:, ss * nx:ss * nx + 3 * ss].reshape(npd, ss, 3)
        mo = res[:, ss * nx + 3 * ss:].reshape(npd, ss, 3)
        if key is None:
            ph = np.zeros_like(ph)
        if E is not None:
            mo = mo + np.asarray(E)[:, None, :]
        rows = (np.asarray(R0)[:, None] + np.arange(ss)[None, :]).ravel()
        out.X[rows] = Xs.reshape(-1, nx)
        out.phi[rows] = ph.reshape(-1, 3)
        out.motor[rows] = mo.reshape(-1, 3)
        out.U[rows, 0:3] = np.repeat(Zm[:, nx:nx + 3], ss, axis=0)
        out.U[rows, 3:6] = np.repeat(Zm[:, nx + 3:nx + 6], ss, axis=0)
        nbz = Zm[:, nx + 9:].reshape(npd, ss, 3)
        out.U[rows, 6:9] = (nbz - ph).reshape(-1, 3)
        out.stuck[rows] = False if key is None else np.array([k == 0 for k in key])

    def slow_period(self, x0, d, w, nb, stuck, out, r0):
        """Step-by-step friction law over one period; returns ``(x_end, y0)``.

        The three-channel logic runs on Python floats (numpy's per-call
        overhead dominates for 3-vectors); the state update is one matrix
        product per step.
        """
        fr, nx = self.fr, self.nx
        PG, Gg, iv, i_s = self.PG, self.Gg, self.iv, self.i_s
        js0, jv0 = i_s.start, iv.start
        sv_idx = self._sv_idx
        kp, km, lim, comp = self.k_p, self.k_m, self.limit, self.comp
        dl = [float(v) for v in d]
        nbl = nb.tolist()
        xu = np.empty(nx + 9)
        xu[nx:nx + 3] = d
        xu[nx + 3:nx + 6] = w
        x = x0.copy()
        rows = slice(r0, r0 + self.ss)
        Xrec = out.X[rows]
        Grec = out.U[rows, 6:9]
        Prec = out.phi[rows]
        Srec = out.stuck[rows]
        Mrec = out.motor[rows]
        for i in range(self.ss):
            sv = x[sv_idx].tolist()
            g = [0.0, 0.0, 0.0]
            fs_ = [0.0, 0.0, 0.0]
            for j in range(3):
                err = dl[j] - sv[j]
                v = sv[3 + j]
                f_lin = kp * err - km * v
                f_tot = f_lin
                if comp is not None:
                    b_ = 1.0 - abs(v) / comp.velocity
                    if b_ > 0.0:
                        f_tot += kp * comp.gain * b_ * b_ * err
                if lim is not None:
                    f_tot = lim if f_tot > lim else (-lim if f_tot < -lim else f_tot)
                fs_[j] = f_tot
                g[j] = nbl[i][j] + (f_tot - f_lin)
            xu[:nx] = x
            xu[nx + 6:] = g
            xf = PG @ xu
            if fr.active:
                was = list(stuck)
                phi = _friction_step(sv[3:], xf[iv].tolist(), stuck, fr, self.solver)
                xf -= Gg @ phi
                for j in range(3):
                    if was[j] and stuck[j]:
                        # stuck through the whole step: hold s exactly (the held
                        # stick force only zeroes s' at the step's end, leaving an
                        # O(h^2) creep per step otherwise)
                        xf[js0 + j] = x[js0 + j]
                        xf[jv0 + j] = 0.0
                Prec[i] = phi
                Srec[i] = stuck
                g = [g[j] - phi[j] for j in range(3)]
            Xrec[i] = x
            Grec[i] = g
            Mrec[i] = fs_
            x = xf
        out.U[rows, 0:3] = d
        out.U[rows, 3:6] = w
        out.U[rows, 6:9] = Grec
        self.n_slow += 1
        return x, self._C_acc @ out.X[r0] + self._D_acc @ out.U[r0]


def _integrator(model, h, substeps, fr, force_limit, comp=None):
    key = ("integrator", float(h), int(substeps), fr, force_limit, comp)
    if key not in model._disc:
        model._disc[key] = _Integrator(model, h, substeps, fr, force_limit, comp)
    integ = model._disc[key]
    integ.n_fast = integ.n_slow = 0
    return integ


# ----------------------------------------------------------------------------
# closed-loop simulation
# ----------------------------------------------------------------------------
@dataclass
class ProofMassSimulation:
    """Result of :func:`simulate_proof_mass_loop`.

    Sampled (``fs``) series, one row per controller sample ``t[k] = k/fs``:

    Attributes
    ----------
    t : ndarray (n,)
    acc : ndarray (n, 6)
        Sampled accelerometers (with sensor noise), m/s^2 - what the
        controller sees.
    command : ndarray (n, 3)
        Total proof-mass displacement commands ``d`` applied (controller +
        open-loop command, after the ``stroke`` limiter), m.
    controller_output : ndarray (n, 3)
        ``sign * K y`` applied at each sample (after the computation delay).
    disturbance : ndarray (n, 3)
        Voice-coil forces, N.
    proof_mass_displacement, proof_mass_velocity : ndarray (n, 3)
        LVDT relative displacement ``s`` (m) and its rate at the samples.
    reaction_force : ndarray (n, 3)
        Force of each actuator on the platform along ``+n_j``, N (held value
        over the first internal step of each sample).
    friction_force : ndarray (n, 3)
        Total bearing friction (dry + viscous) opposing ``s'``, N.
    stuck : ndarray (n, 3) of bool
        Stick state of each proof mass.
    diverged : bool
        The loop blew up (states beyond 1e3); later samples are NaN.
    t_fine, s_fine, v_fine, friction_fine, stuck_fine, acc_fine, force_fine,
    bearing_fine, motor_fine : ndarray
        The same at the internal rate (``acc_fine`` noise-free;
        ``bearing_fine`` the bearing noise, ``motor_fine`` the saturated
        motor force).
    x_fine : ndarray (n_fine, nstates) or None
        Full state history (``return_states=True``).
    model : ProofMassModel
    friction : BearingFriction
    fs, fs_internal : float
    fast_periods, slow_periods : int
        Controller periods integrated by the piecewise-linear block update /
        by the step-by-step friction law (bookkeeping, see the module
        docstring).
    """

    t: np.ndarray
    acc: np.ndarray
    command: np.ndarray
    controller_output: np.ndarray
    disturbance: np.ndarray
    proof_mass_displacement: np.ndarray
    proof_mass_velocity: np.ndarray
    reaction_force: np.ndarray
    friction_force: np.ndarray
    stuck: np.ndarray
    diverged: bool
    t_fine: np.ndarray
    s_fine: np.ndarray
    v_fine: np.ndarray
    friction_fine: np.ndarray
    stuck_fine: np.ndarray
    acc_fine: np.ndarray
    force_fine: np.ndarray
    bearing_fine: np.ndarray
    motor_fine: np.ndarray
    x_fine: np.ndarray | None
    model: ProofMassModel
    friction: BearingFriction
    fs: float
    fs_internal: float
    fast_periods: int = 0
    slow_periods: int = 0

    @property
    def stuck_fraction(self) -> np.ndarray:
        """Fraction of internal steps each proof mass was stuck, shape (3,)."""
        return np.mean(self.stuck_fine, axis=0)

    def friction_work(self) -> np.ndarray:
        """Energy dissipated by each bearing (``int phi s' dt``, trapezoid), J, shape (3,).

        Non-negative for a passive friction law (the dry force opposes the
        motion; a stuck mass does no work).
        """
        h = 1.0 / self.fs_internal
        v = self.v_fine
        vm = 0.5 * (v[:-1] + v[1:])
        return np.sum(self.friction_fine[:-1] * vm, axis=0) * h


def _signal(x, n, name, ncol, default_col=0):
    """A (n, ncol) held input from None, a 1-D or a 2-D array (zero-padded / truncated)."""
    out = np.zeros((n, ncol))
    if x is None:
        return out
    a = np.asarray(x, float)
    if a.ndim == 1 or (a.ndim == 2 and a.shape[1] == 1 and ncol != 1):
        a = a.reshape(-1, 1)
        cols = [default_col]
    elif a.ndim == 2 and a.shape[1] == ncol:
        cols = list(range(ncol))
    else:
        raise ValueError(f"{name} must be 1-D or have {ncol} columns, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or inf")
    m = min(n, a.shape[0])
    out[:m, cols] = a[:m]
    return out


_as_rng = as_rng  # shared validator (cfs_support.validation)


def _controller(controller_d, fs, n_meas):
    if controller_d is None:
        return None
    if not isinstance(controller_d, (control.StateSpace, control.TransferFunction)):
        raise TypeError(f"controller_d must be a discrete control.StateSpace, got "
                        f"{type(controller_d).__name__}")
    K = control.ss(controller_d)
    if not K.dt or K.dt is True:
        raise ValueError("controller_d must be discrete-time with a numeric dt (e.g. implementation.discretize)")
    if not math.isclose(float(K.dt), 1.0 / fs, rel_tol=1e-9):
        raise ValueError(f"controller_d has dt={K.dt} s but fs={fs} Hz needs dt={1.0 / fs} s")
    if K.ninputs != n_meas or K.noutputs != 3:
        raise ValueError(f"controller_d is {K.noutputs}x{K.ninputs} (outputs x inputs) but the loop needs "
                         f"3x{n_meas} (3 proof-mass commands, {n_meas} measured accelerometers)")
    mats = tuple(np.asarray(X, float) for X in (K.A, K.B, K.C, K.D))
    for X, nm in zip(mats, "ABCD"):
        as_finite_matrix(X, name=f"controller_d.{nm}")
    return mats


def _disturbance_signal(disturbance, amplitude, n, fs, rng, disturbance_input, band):
    from ..experiment import excitation_signal
    if isinstance(disturbance, str):
        dur = n / fs
        _, u = excitation_signal(disturbance, fs, dur, band, rng=rng)
        disturbance = u
    w = _signal(disturbance, n, "disturbance", 3, disturbance_input)
    return amplitude * w


def simulate_proof_mass_loop(controller_d: control.StateSpace | None = None, t_end: float = 40.96,
                             disturbance: str | ArrayLike | None = None, amplitude: float = 1.0, *,
                             command: ArrayLike | None = None,
                             friction: str | dict[str, Any] | BearingFriction | None = "default",
                             bearing_noise: float | ArrayLike = DEFAULT_BEARING_NOISE,
                             sensor_noise: float = 0.0, force_limit: float | None = FORCE_RANGE,
                             rng: np.random.Generator | int | None = None, fs: float = 200.0,
                             substeps: int = 10, measured_outputs: Sequence[int] = (3, 4, 5),
                             sign: int = 1, disturbance_input: int = 0,
                             band: tuple[float, float] = (0.2, 20.0),
                             computation_delay: bool = True, platform_feedback: bool = True,
                             antialias: bool = False, params: dict[str, Any] | None = None,
                             initial_offset: ArrayLike | None = None, return_states: bool = False,
                             model: ProofMassModel | None = None, integrator: str = "auto",
                             stiction_compensation: bool | dict[str, Any] | StictionCompensation | None = None,
                             stroke: float | None = None) -> ProofMassSimulation:
    """Time-domain CFS truth with three nonlinear proof-mass actuators and a 200 Hz controller.

    Thesis 7.2.2/7.2.4: the proof masses (local displacement loops, stiction,
    bearing noise; module docstring) control the bottom-bay accelerations
    while voice coil 1 disturbs the structure.

    Parameters
    ----------
    controller_d : control.StateSpace, optional
        Discrete controller, ``dt = 1/fs``, inputs = the ``measured_outputs``
        accelerometers (m/s^2), outputs = the 3 proof-mass displacement
        commands (m).  ``None``: open loop.
    t_end : float
        Record length, s (a whole number of samples).
    disturbance : {"chirp", "pseudo_random"} or array_like, optional
        Voice-coil force history per unit ``amplitude`` at ``fs`` (held):
        1-D -> voice coil ``disturbance_input`` (default 0 = voice coil 1,
        7.2.4), ``(n, 3)`` -> all three.  Strings: the eq. 3.13 chirp (or the
        pseudo-random signal) over ``band`` lasting the whole record.  Shorter
        arrays are zero-padded.
    amplitude : float
        Scale of ``disturbance`` (N).
    command : array_like, optional
        Open-loop proof-mass displacement commands (m), 1-D (actuator 1) or
        ``(n, 3)``, added to the controller output.
    friction : "default", None, dict or BearingFriction
        Bearing friction (:class:`BearingFriction`; None = frictionless).
    bearing_noise : float or array_like (3,)
        RMS of the white bearing-noise force, N, for all or for each
        actuator (0 = off; default :data:`DEFAULT_BEARING_NOISE` = 0.05 N).
        White at the internal rate (1 kHz band).  A stuck mass absorbs it in
        the stick force, so in practice it is rolling noise.
    sensor_noise : float
        RMS of white accelerometer noise added to the samples, m/s^2.
    force_limit : float or None
        Motor saturation, N (default 6.5 N, 3.4.2; None = no limit).
    rng : numpy.random.Generator or int, optional
        Noise source (default seed 0); also the pseudo-random phases.
    fs : float
        Controller / sampling rate, Hz (200 Hz).
    substeps : int
        Internal steps per sample (default 10: 2 kHz).
    measured_outputs : sequence of int
        Accelerometer indices fed to the controller (default sensors 4-6).
    sign : {1, -1}
        ``d = sign * K y`` as in :func:`implementation.closed_loop_discrete`.
    disturbance_input : int
        Voice coil (0-2) driven by a 1-D ``disturbance``.
    band : (float, float)
        Band of the string disturbances, Hz.
    computation_delay : bool
        One-sample delay on the controller output (default True).
    platform_feedback, antialias, params
        See :func:`proof_mass_model` (ignored if ``model`` is given).
    initial_offset : array_like (3,), optional
        Initial proof-mass displacements ``s(0)`` (m), released from rest.
    return_states : bool
        Keep the full internal state history in ``x_fine``.
    model : ProofMassModel, optional
        Pre-built model (saves the ~10 ms build and the discretisation).
    stiction_compensation : None, True, dict or StictionCompensation
        The thesis's low-velocity high-gain local loop (3.4.2,
        :class:`StictionCompensation`); default None (linear local loop).
    stroke : float, optional
        Command limiter of the local loops, m: the displacement command is
        clipped to ``+-stroke`` before it reaches the loop (the proof masses
        have a finite travel; the thesis gives no value - ``0.0127``, half an
        inch, is plausible).  Default None (unlimited).
    integrator : {"auto", "step"}
        ``"auto"``: block updates between stick/slip transitions, step-by-step
        around them (fast); ``"step"``: step-by-step everywhere (reference;
        same result to rounding, ~10x slower).

    Returns
    -------
    ProofMassSimulation

    Raises
    ------
    ValueError
        Bad record length, rates, noise levels, friction parameters,
        controller dimensions/sampling time, signal shapes.
    """
    fs = _nonneg(fs, "fs")
    if fs <= 0:
        raise ValueError(f"fs must be positive, got {fs!r}")
    if not isinstance(substeps, (int, np.integer)) or substeps < 1:
        raise ValueError(f"substeps must be a positive integer, got {substeps!r}")
    t_end = _nonneg(t_end, "t_end")
    n = int(round(t_end * fs))
    if n < 2 or abs(n - t_end * fs) > 1e-6 * max(1.0, t_end * fs):
        raise ValueError(f"t_end={t_end} s must be a whole number (>= 2) of samples at fs={fs} Hz")
    amplitude = float(amplitude)
    if not np.isfinite(amplitude):
        raise ValueError(f"amplitude must be finite, got {amplitude!r}")
    bn = np.asarray(bearing_noise, float)
    if bn.ndim == 0:
        bn = np.full(3, float(bn))
    if bn.shape != (3,) or not np.all(np.isfinite(bn)) or np.any(bn < 0):
        raise ValueError(f"bearing_noise must be a non-negative RMS force (N), scalar or one per "
                         f"actuator, got {bearing_noise!r}")
    sensor_noise = _nonneg(sensor_noise, "sensor_noise")
    if force_limit is not None:
        force_limit = _nonneg(force_limit, "force_limit")
        if force_limit == 0:
            raise ValueError("force_limit must be positive (or None for no saturation)")
    if sign not in (1, -1):
        raise ValueError(f"sign must be +1 or -1, got {sign!r}")
    if disturbance_input not in (0, 1, 2):
        raise ValueError(f"disturbance_input must be a voice coil index 0, 1 or 2, got {disturbance_input!r}")
    meas = [int(i) for i in np.atleast_1d(measured_outputs)]
    if not meas or any(i < 0 or i > 5 for i in meas):
        raise ValueError(f"measured_outputs must be accelerometer indices in 0..5, got {meas}")
    fr = _as_friction(friction)
    rng = _as_rng(rng)
    if model is None:
        model = proof_mass_model(params, platform_feedback=platform_feedback, antialias=antialias)
    elif not isinstance(model, ProofMassModel):
        raise TypeError(f"model must be a ProofMassModel, got {type(model).__name__}")
    if fr.viscous >= model.k_d:
        raise ValueError(f"friction viscous={fr.viscous} N s/m must be below the loop damping "
                         f"m_p (p1+p2) = {model.k_d:.4g} N s/m")
    if stroke is not None:
        stroke = _nonneg(stroke, "stroke")
        if stroke == 0:
            raise ValueError("stroke must be positive (or None for unlimited travel)")
    Kmat = _controller(controller_d, fs, len(meas))
    if Kmat is not None and not computation_delay:
        raise ValueError("computation_delay=False is not supported with a controller: the "
                         "accelerometers have direct feedthrough from the commands (algebraic loop)")

    # --- input signals -----------------------------------------------------
    w = _disturbance_signal(disturbance, amplitude, n, fs, rng, disturbance_input, band)
    d_ol = _signal(command, n, "command", 3, 0)
    nfine = n * substeps
    h = 1.0 / (fs * substeps)
    nb = rng.standard_normal((nfine, 3)) * bn if np.any(bn > 0) else np.zeros((nfine, 3))
    sn = rng.standard_normal((n, 6)) * sensor_noise if sensor_noise > 0 else np.zeros((n, 6))

    # --- integration -----------------------------------------------------------
    if integrator not in ("auto", "step"):
        raise ValueError(f"integrator must be 'auto' or 'step', got {integrator!r}")
    use_fast = integrator == "auto"
    comp = _as_compensation(stiction_compensation)
    integ = _integrator(model, h, substeps, fr, force_limit, comp)
    nx = model.nstates
    i_s, iv = model.i_s, model.i_v
    x = np.zeros(nx)
    if initial_offset is not None:
        off = np.asarray(initial_offset, float).ravel()
        if off.shape != (3,) or not np.all(np.isfinite(off)):
            raise ValueError(f"initial_offset must be 3 finite displacements, got {initial_offset!r}")
        x[i_s] = off
    stuck = [fr.active and initial_offset is None] * 3
    if Kmat is not None:
        Ak, Bk, Ck, Dk = Kmat
        xk = np.zeros(Ak.shape[0])
    ctrl = np.zeros((n, 3))
    d_all = np.zeros((n, 3))
    y_s = np.full((n, 6), np.nan)
    out = _Records(nfine, nx)
    u_prev = np.zeros(3)                 # delayed controller output
    if Kmat is not None:
        KK = np.block([[Ck, Dk], [Ak, Bk]])
        nko = 3
    pending = {}                         # fast periods to reconstruct, per mode
    diverged = False
    n_done = 0
    for k in range(n):
        dk = d_ol[k] + u_prev
        if stroke is not None:
            dk = np.clip(dk, -stroke, stroke)
        d_all[k] = dk
        ctrl[k] = u_prev
        r0 = k * substeps
        nbk = nb[r0:r0 + substeps]
        fast = integ.fast_period(x, dk, w[k], nbk, stuck) if use_fast else None
        if fast is None:
            x, y0 = integ.slow_period(x, dk, w[k], nbk, stuck, out, r0)
        else:
            x, y0, key, z, extra = fast
            lst = pending.setdefault(key, ([], [], []))
            lst[0].append(z)
            lst[1].append(r0)
            lst[2].append(np.zeros(3) if extra is None else extra)
        yk = y0 + sn[k]
        y_s[k] = yk
        if Kmat is not None:
            res = KK @ np.concatenate([xk, yk[meas]])
            u_prev = sign * res[:nko]
            xk = res[nko:]
        n_done = r0 + substeps
        if not (x @ x < 1e6):
            diverged = True
            break
    for key, (Z, R0, E) in pending.items():
        integ.reconstruct(key, Z, R0, out, E)
    X, U, phi_f, stuck_f, motor_f = out.X, out.U, out.phi, out.stuck, out.motor
    integ_stats = (integ.n_fast, integ.n_slow)
    # --- post-processing (vectorised) ---------------------------------------
    valid = n_done
    acc_fine = np.full((nfine, 6), np.nan)
    acc_fine[:valid] = X[:valid] @ model.C_acc.T + U[:valid] @ model.D_acc.T
    force_fine = np.full((nfine, 3), np.nan)
    force_fine[:valid] = X[:valid] @ model.C_force.T + U[:valid] @ model.D_force.T
    # C_force uses the total damping k_d s'; the viscous bearing part is friction
    s_fine = X[:, i_s]
    v_fine = X[:, iv]
    fric_fine = phi_f + fr.viscous * v_fine
    if valid < nfine:
        for A_ in (fric_fine, motor_f):
            A_[valid:] = np.nan
    idx = np.arange(n) * substeps
    return ProofMassSimulation(
        t=np.arange(n) / fs, acc=y_s, command=d_all, controller_output=ctrl, disturbance=w,
        proof_mass_displacement=s_fine[idx], proof_mass_velocity=v_fine[idx],
        reaction_force=force_fine[idx], friction_force=fric_fine[idx], stuck=stuck_f[idx],
        diverged=diverged, t_fine=np.arange(nfine) * h, s_fine=s_fine, v_fine=v_fine,
        friction_fine=fric_fine, stuck_fine=stuck_f, acc_fine=acc_fine, force_fine=force_fine,
        bearing_fine=nb, motor_fine=motor_f, x_fine=X if return_states else None,
        model=model, friction=fr, fs=float(fs), fs_internal=float(fs * substeps),
        fast_periods=integ_stats[0], slow_periods=integ_stats[1])


# ----------------------------------------------------------------------------
# describing-function style measurements
# ----------------------------------------------------------------------------
@dataclass
class ProofMassFRF:
    """Empirical FRF through a nonlinear proof-mass actuator (:func:`measure_proof_mass_frf`).

    Attributes
    ----------
    omega : ndarray (nf,)
        DFT bins inside the band, rad/s.
    H : ndarray (nf, 6, 1)
        Command ``d_j`` (m) -> accelerometers (m/s^2), ``FFT(y)/FFT(d)``.
    H_loop : ndarray (nf,)
        Command -> LVDT displacement ``s_j`` (the local loop, ``G`` if linear).
    H_force : ndarray (nf,)
        Command -> reaction force on the platform (``m_p s^2 G`` if linear).
    H_ref, H_ref_loop, H_ref_force : ndarray
        The same from the identical friction-free, noise-free experiment
        (the linear reference; its record-length bias is the same).
    effective_gain : complex
        Describing-function gain of the local loop: least-squares scalar
        ``g`` with ``S ~ g S_ref`` for the LVDT spectra ``S = H_loop D``
        (energy weighted, so the bins the excitation really drives dominate);
        1 = linear, 0 = the proof mass never moves.
    accelerometer_gain : complex
        The same fit for the six accelerometer spectra (includes the
        platform-motion part, so it tends to a value near, not exactly, 1).
    command_spectrum : ndarray (nf,)
        DFT of the command on the grid (``D``).
    loop_gain : ndarray (nf,)
        ``H_loop / H_ref_loop`` per frequency (describing function of the
        local loop relative to ``G``).
    stuck_fraction : ndarray (3,)
        Fraction of the record each proof mass was stuck.
    amplitude : float
        Peak command amplitude, m.
    actuator : int
    simulation : ProofMassSimulation or None
    """

    omega: np.ndarray
    H: np.ndarray
    H_loop: np.ndarray
    H_force: np.ndarray
    H_ref: np.ndarray
    H_ref_loop: np.ndarray
    H_ref_force: np.ndarray
    effective_gain: complex
    accelerometer_gain: complex
    command_spectrum: np.ndarray
    loop_gain: np.ndarray
    stuck_fraction: np.ndarray
    amplitude: float
    actuator: int
    simulation: ProofMassSimulation | None = None


def _frf_records(sim, actuator, sel, ss):
    d = sim.command[:, actuator]
    Dd = np.fft.rfft(d)[sel]
    Y = np.fft.rfft(sim.acc, axis=0)[sel] / Dd[:, None]
    S = np.fft.rfft(sim.s_fine[::ss, actuator])[sel] / Dd
    F = np.fft.rfft(sim.force_fine[::ss, actuator])[sel] / Dd
    return Y[:, :, None], S, F, Dd


def measure_proof_mass_frf(amplitude: float, actuator: int = 0, *, excitation: str = "chirp",
                           duration: float = 40.96, record: float | None = None,
                           band: tuple[float, float] = (0.2, 20.0),
                           friction: str | dict[str, Any] | BearingFriction | None = "default",
                           bearing_noise: float | ArrayLike = DEFAULT_BEARING_NOISE,
                           sensor_noise: float = 0.0, force_limit: float | None = FORCE_RANGE,
                           rng: np.random.Generator | int | None = None, fs: float = 200.0,
                           substeps: int = 10, platform_feedback: bool = True,
                           params: dict[str, Any] | None = None, model: ProofMassModel | None = None,
                           stiction_compensation: bool | dict[str, Any] | StictionCompensation | None = None,
                           n_avg: int = 1, reference: ProofMassFRF | None = None,
                           keep_simulation: bool = False) -> ProofMassFRF:
    """FRF from one proof-mass command to the accelerometers at a given amplitude.

    The proof-mass-excited experiments of 3.5.1 (eq. 3.13 chirp on one
    proof-mass command, accelerometers recorded at 200 Hz, FFT division),
    run through the nonlinear actuator: at small amplitude stiction holds
    the mass (low effective gain), at large amplitude it tracks like the
    linear model (describing-function behaviour, 3.4.2, 7.2.4).

    Parameters
    ----------
    amplitude : float
        Peak displacement command, m (> 0).
    actuator : {0, 1, 2}
        Proof mass driven.
    excitation : {"chirp", "pseudo_random"}
    duration : float
        Excitation length, s (40.96 s).
    record : float, optional
        Record length, s (>= duration; zero-padded command).  Default
        ``duration``.
    band : (float, float)
        Excitation band, Hz.
    friction, bearing_noise, sensor_noise, force_limit, rng, fs, substeps
        See :func:`simulate_proof_mass_loop`.
    platform_feedback, params, model, stiction_compensation
        See :func:`simulate_proof_mass_loop`.
    n_avg : int
        Repetitions (each from rest, new noise) averaged in the frequency
        domain (3 in 3.5.1).
    reference : ProofMassFRF, optional
        A previous result of the same experiment whose friction-free
        reference is reused (saves one simulation).
    keep_simulation : bool
        Attach the (last) :class:`ProofMassSimulation`.

    Returns
    -------
    ProofMassFRF
    """
    from ..experiment import excitation_signal
    amplitude = float(amplitude)
    if not np.isfinite(amplitude) or amplitude <= 0:
        raise ValueError(f"amplitude must be a positive peak displacement in m, got {amplitude!r}")
    if actuator not in (0, 1, 2):
        raise ValueError(f"actuator must be 0, 1 or 2, got {actuator!r}")
    if not isinstance(n_avg, (int, np.integer)) or n_avg < 1:
        raise ValueError(f"n_avg must be a positive integer, got {n_avg!r}")
    record = duration if record is None else record
    if record < duration:
        raise ValueError(f"record={record} s is shorter than the excitation duration {duration} s")
    rng = _as_rng(rng)
    if model is None:
        model = proof_mass_model(params, platform_feedback=platform_feedback)
    _, u = excitation_signal(excitation, fs, duration, band, rng=rng)
    u = u / np.max(np.abs(u))
    n = int(round(record * fs))
    cmd = np.zeros((n, 3))
    cmd[:len(u), actuator] = amplitude * u
    f = np.fft.rfftfreq(n, 1 / fs)
    f0, f1 = float(band[0]), float(band[1])
    sel = (f >= f0 - 1e-12) & (f <= f1 + 1e-12)
    H = S = F = 0.0
    stuck = np.zeros(3)
    for _ in range(n_avg):
        sim = simulate_proof_mass_loop(None, record, command=cmd, friction=friction,
                                       bearing_noise=bearing_noise, sensor_noise=sensor_noise,
                                       force_limit=force_limit, rng=rng, fs=fs, substeps=substeps,
                                       model=model, stiction_compensation=stiction_compensation)
        Hk, Sk, Fk, Dd = _frf_records(sim, actuator, sel, substeps)
        H, S, F = H + Hk / n_avg, S + Sk / n_avg, F + Fk / n_avg
        stuck = stuck + sim.stuck_fraction / n_avg
    if reference is not None:
        if not isinstance(reference, ProofMassFRF) or reference.H_ref.shape != H.shape \
                or reference.actuator != actuator:
            raise ValueError("reference must be a ProofMassFRF of the same experiment (grid, actuator)")
        Hr, Sr, Fr = reference.H_ref, reference.H_ref_loop, reference.H_ref_force
    else:
        ref = simulate_proof_mass_loop(None, record, command=cmd, friction=None, bearing_noise=0.0,
                                       sensor_noise=0.0, force_limit=None, fs=fs,
                                       substeps=substeps, model=model)
        Hr, Sr, Fr, _ = _frf_records(ref, actuator, sel, substeps)
    a2 = np.abs(Dd) ** 2
    g = complex(np.sum(a2 * np.conj(Sr) * S) / np.sum(a2 * np.abs(Sr) ** 2))
    ga = complex(np.sum(a2[:, None] * np.conj(Hr[:, :, 0]) * H[:, :, 0])
                 / np.sum(a2[:, None] * np.abs(Hr[:, :, 0]) ** 2))
    return ProofMassFRF(omega=2 * np.pi * f[sel], H=H, H_loop=S, H_force=F, H_ref=Hr,
                        H_ref_loop=Sr, H_ref_force=Fr, effective_gain=g, accelerometer_gain=ga,
                        command_spectrum=Dd, loop_gain=S / Sr,
                        stuck_fraction=stuck, amplitude=amplitude, actuator=actuator,
                        simulation=sim if keep_simulation else None)


def effective_gain_vs_amplitude(amplitudes: ArrayLike, actuator: int = 0, progress: bool = True,
                                **kwargs: Any) -> dict[str, np.ndarray]:
    """Effective actuator gain (describing function) versus command amplitude.

    Runs :func:`measure_proof_mass_frf` at each amplitude (the friction-free
    reference is simulated once and reused).

    Parameters
    ----------
    amplitudes : array_like
        Positive peak command amplitudes, m.
    actuator : int
    progress : bool
        tqdm progress bar.
    **kwargs
        Passed to :func:`measure_proof_mass_frf`.

    Returns
    -------
    dict
        ``amplitude`` (n,), ``gain`` (complex effective loop gains),
        ``magnitude`` (``|gain|``), ``accelerometer_gain``, ``stuck_fraction`` (n, 3), ``frf`` (list of
        :class:`ProofMassFRF`).
    """
    amps = np.atleast_1d(np.asarray(amplitudes, float))
    if amps.ndim != 1 or amps.size == 0 or not np.all(np.isfinite(amps)) or np.any(amps <= 0):
        raise ValueError(f"amplitudes must be a 1-D array of positive values, got {amplitudes!r}")
    if "model" not in kwargs or kwargs["model"] is None:
        kwargs["model"] = proof_mass_model(kwargs.pop("params", None),
                                           platform_feedback=kwargs.pop("platform_feedback", True))
    out, ref = [], None
    for a in tqdm(amps, desc="proof-mass amplitude sweep", disable=not progress):
        r = measure_proof_mass_frf(a, actuator, reference=ref, **kwargs)
        ref = r if ref is None else ref
        out.append(r)
    g = np.array([r.effective_gain for r in out])
    return {"amplitude": amps, "gain": g, "magnitude": np.abs(g),
            "accelerometer_gain": np.array([r.accelerometer_gain for r in out]),
            "stuck_fraction": np.array([r.stuck_fraction for r in out]), "frf": out}


def sine_describing_function(amplitudes: ArrayLike, omega: float, actuator: int = 0, *,
                             n_periods: int = 20,
                             friction: str | dict[str, Any] | BearingFriction | None = "default",
                             bearing_noise: float | ArrayLike = 0.0, rng: np.random.Generator | int | None = None,
                             force_limit: float | None = FORCE_RANGE, fs: float = 200.0,
                             substeps: int = 10, model: ProofMassModel | None = None,
                             params: dict[str, Any] | None = None, platform_feedback: bool = True,
                             stiction_compensation: bool | dict[str, Any] | StictionCompensation | None = None,
                             progress: bool = False) -> dict[str, np.ndarray]:
    """Sinusoidal-input describing function of a proof-mass local loop on the CFS.

    Commands ``d_j = A sin(omega t)`` (open loop), and over the second half
    of ``n_periods`` periods takes the first harmonic of the LVDT
    displacement ``s_j`` and of the reaction force.  ``N = S1 / (G(j omega)
    D1)`` is 1 for the linear loop and 0 for a proof mass that never moves.

    Parameters
    ----------
    amplitudes : array_like
        Positive command amplitudes, m.
    omega : float
        Frequency, rad/s (below the Nyquist frequency ``pi fs``).
    n_periods : int
        Periods simulated (>= 4).
    friction, bearing_noise, rng, force_limit, fs, substeps, model, params, platform_feedback, stiction_compensation
        See :func:`simulate_proof_mass_loop` (bearing noise off by default).
    progress : bool
        tqdm progress bar over the amplitudes.

    Returns
    -------
    dict
        ``amplitude``, ``N`` (complex, relative to ``G``), ``N_force``
        (reaction-force first harmonic relative to ``m_p (j w)^2 G D1``),
        ``stuck_fraction`` (n,) of the driven mass.
    """
    amps = np.atleast_1d(np.asarray(amplitudes, float))
    if amps.ndim != 1 or amps.size == 0 or not np.all(np.isfinite(amps)) or np.any(amps <= 0):
        raise ValueError(f"amplitudes must be a 1-D array of positive values, got {amplitudes!r}")
    omega = float(omega)
    if not np.isfinite(omega) or omega <= 0 or omega >= np.pi * fs:
        raise ValueError(f"omega must be in (0, pi*fs) = (0, {np.pi * fs:.4g}) rad/s, got {omega!r}")
    if not isinstance(n_periods, (int, np.integer)) or n_periods < 4:
        raise ValueError(f"n_periods must be an integer >= 4, got {n_periods!r}")
    if actuator not in (0, 1, 2):
        raise ValueError(f"actuator must be 0, 1 or 2, got {actuator!r}")
    if model is None:
        model = proof_mass_model(params, platform_feedback=platform_feedback)
    n = int(math.ceil(n_periods * 2 * np.pi / omega * fs))
    t = np.arange(n) / fs
    G = model.p1 * model.p2 / ((1j * omega + model.p1) * (1j * omega + model.p2))
    N, NF, st = [], [], []
    for a in tqdm(amps, desc="describing function", disable=not progress):
        cmd = np.zeros((n, 3))
        cmd[:, actuator] = a * np.sin(omega * t)
        sim = simulate_proof_mass_loop(None, n / fs, command=cmd, friction=friction,
                                       bearing_noise=bearing_noise, rng=rng,
                                       force_limit=force_limit, fs=fs, substeps=substeps,
                                       model=model, stiction_compensation=stiction_compensation)
        tf = sim.t_fine
        # the command is held over each sample: compare with the held sine
        dfine = np.repeat(cmd[:, actuator], substeps)
        # a whole number of periods at the end, at least half the record
        T = 2 * np.pi / omega
        k0 = np.searchsorted(tf, tf[-1] - T * math.floor((tf[-1] - tf[-1] / 2) / T))
        m = slice(k0, len(tf))
        e = np.exp(-1j * omega * tf[m])
        D1 = np.mean(dfine[m] * e)
        S1 = np.mean(sim.s_fine[m, actuator] * e)
        F1 = np.mean(sim.force_fine[m, actuator] * e)
        N.append(S1 / (G * D1))
        NF.append(F1 / (model.m_p * (1j * omega) ** 2 * G * D1))
        st.append(np.mean(sim.stuck_fine[m, actuator]))
    return {"amplitude": amps, "N": np.array(N), "N_force": np.array(NF),
            "stuck_fraction": np.array(st)}


def noise_floor(sim: ProofMassSimulation, nperseg: int = 1024,
                start: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Welch PSD of the sampled accelerometers of a simulation ((m/s^2)^2/Hz).

    Parameters
    ----------
    sim : ProofMassSimulation
    nperseg : int
        Welch segment length (samples at ``sim.fs``).
    start : float
        Discard the record before this time, s.

    Returns
    -------
    omega : ndarray (nf,)
        rad/s (excluding 0).
    psd : ndarray (nf, 6)
    """
    from scipy.signal import welch
    if not isinstance(sim, ProofMassSimulation):
        raise TypeError(f"sim must be a ProofMassSimulation, got {type(sim).__name__}")
    y = sim.acc[sim.t >= start]
    if not np.all(np.isfinite(y)):
        raise ValueError("the simulation diverged or holds NaN samples: no noise floor")
    if not isinstance(nperseg, (int, np.integer)) or nperseg < 8 or nperseg > y.shape[0]:
        raise ValueError(f"nperseg must be an integer in 8..{y.shape[0]}, got {nperseg!r}")
    f, P = welch(y, fs=sim.fs, nperseg=nperseg, axis=0)
    return 2 * np.pi * f[1:], P[1:]


# ----------------------------------------------------------------------------
# closed-loop disturbance response (Fig. 7.5)
# ----------------------------------------------------------------------------
@dataclass
class DisturbanceFRF:
    """Open- and closed-loop disturbance FRFs through the nonlinear proof masses.

    Attributes
    ----------
    omega : ndarray (nf,)
        DFT bins inside the band, rad/s.
    H_closed : ndarray (nf, 6, 1)
        Voice coil -> accelerometers with the controller on (N -> m/s^2).
    H_open : ndarray (nf, 6, 1) or None
        The same experiment without the controller (proof masses held by
        their local loops at zero command).
    rms_closed, rms_open : ndarray (nf,)
        RMS sum over ``sensors`` at each frequency (7.2.1; Fig. 7.5 uses all
        six accelerometers).
    sensors : list of int
    diverged : bool
        The closed loop blew up (then ``H_closed`` is NaN).
    stuck_fraction : ndarray (3,)
        Closed-loop fraction of the time each proof mass was stuck.
    saturation_fraction : ndarray (3,)
        Closed-loop fraction of the time each motor was at its force limit.
    peak_command : ndarray (3,)
        Largest closed-loop displacement command, m.
    amplitude : float
        Peak disturbance force, N.
    closed, open : ProofMassSimulation or None
        The simulations (``keep_simulation=True``).
    """

    omega: np.ndarray
    H_closed: np.ndarray
    H_open: np.ndarray | None
    rms_closed: np.ndarray
    rms_open: np.ndarray | None
    sensors: list
    diverged: bool
    stuck_fraction: np.ndarray
    saturation_fraction: np.ndarray
    peak_command: np.ndarray
    amplitude: float
    closed: ProofMassSimulation | None = None
    open: ProofMassSimulation | None = None


def disturbance_frf(controller_d: control.StateSpace, amplitude: float, *,
                    disturbance_input: int = 0, excitation: str = "chirp",
                    duration: float = 40.96, record: float | None = None,
                    band: tuple[float, float] = (0.2, 20.0),
                    sensors: Sequence[int] = (0, 1, 2, 3, 4, 5), open_loop: bool = True,
                    keep_simulation: bool = False, rng: np.random.Generator | int | None = None, fs: float = 200.0,
                    model: ProofMassModel | None = None, params: dict[str, Any] | None = None,
                    platform_feedback: bool = True, **kwargs: Any) -> DisturbanceFRF:
    """Disturbance-to-accelerometer FRFs with the proof-mass controller on and off (Fig. 7.5).

    The 7.2.1 performance measure: a chirp (eq. 3.13) of peak ``amplitude``
    at a voice coil (voice coil 1, 7.2.4), FFT of the accelerometers divided
    by the FFT of the disturbance, the RMS sum over the sensors frequency by
    frequency - here with the nonlinear actuators, so that it can be
    repeated at small and large disturbance levels ("when large
    disturbances are applied to the proof mass controller, it becomes
    unstable at higher frequencies. For small motions, performance can
    still be obtained", 7.2.4).

    Parameters
    ----------
    controller_d : control.StateSpace
        Discrete controller (see :func:`simulate_proof_mass_loop`).
    amplitude : float
        Peak disturbance force, N (> 0).
    disturbance_input : {0, 1, 2}
        Voice coil driven.
    excitation, duration, record, band
        As in :func:`measure_proof_mass_frf` (``record`` >= ``duration``
        zero-pads the disturbance).
    sensors : sequence of int
        Accelerometers in the RMS sum (default all six, Fig. 7.5).
    open_loop : bool
        Also run the experiment without the controller.
    keep_simulation : bool
        Attach the simulations.
    rng, fs, model, params, platform_feedback
        See :func:`simulate_proof_mass_loop`; both runs use the same noise
        seed.
    **kwargs
        Further :func:`simulate_proof_mass_loop` options (``friction``,
        ``bearing_noise``, ``sensor_noise``, ``force_limit``,
        ``measured_outputs``, ``sign``, ``stiction_compensation``, ...).

    Returns
    -------
    DisturbanceFRF
    """
    from ..experiment import excitation_signal
    amplitude = float(amplitude)
    if not np.isfinite(amplitude) or amplitude <= 0:
        raise ValueError(f"amplitude must be a positive peak force in N, got {amplitude!r}")
    sens = [int(i) for i in np.atleast_1d(sensors)]
    if not sens or any(i < 0 or i > 5 for i in sens):
        raise ValueError(f"sensors must be accelerometer indices in 0..5, got {sens}")
    for k in ("command", "disturbance", "t_end"):
        if k in kwargs:
            raise ValueError(f"disturbance_frf sets {k!r} itself")
    record = duration if record is None else record
    if record < duration:
        raise ValueError(f"record={record} s is shorter than the excitation duration {duration} s")
    if model is None:
        model = proof_mass_model(params, platform_feedback=platform_feedback)
    seed = rng if isinstance(rng, (int, np.integer)) else None
    if seed is None:
        seed = int(_as_rng(rng).integers(2 ** 31))
    _, u = excitation_signal(excitation, fs, duration, band, rng=np.random.default_rng(seed))
    u = u / np.max(np.abs(u))
    n = int(round(record * fs))
    dist = np.zeros(n)
    dist[:len(u)] = u
    f = np.fft.rfftfreq(n, 1 / fs)
    sel = (f >= float(band[0]) - 1e-12) & (f <= float(band[1]) + 1e-12)
    W = np.fft.rfft(amplitude * dist)[sel]

    def run(K):
        sim = simulate_proof_mass_loop(K, n / fs, dist, amplitude, disturbance_input=disturbance_input,
                                       rng=seed, fs=fs, model=model, **kwargs)
        if sim.diverged:
            H = np.full((int(sel.sum()), 6, 1), np.nan + 0j)
        else:
            H = (np.fft.rfft(sim.acc, axis=0)[sel] / W[:, None])[:, :, None]
        return sim, H

    simc, Hc = run(controller_d)
    simo, Ho = run(None) if open_loop else (None, None)
    rms = lambda H: np.sqrt(np.sum(np.abs(H[:, sens, 0]) ** 2, axis=1))
    lim = kwargs.get("force_limit", FORCE_RANGE)
    sat = np.zeros(3) if lim is None else \
        np.nanmean(np.abs(simc.motor_fine) >= lim * (1 - 1e-12), axis=0)
    return DisturbanceFRF(omega=2 * np.pi * f[sel], H_closed=Hc, H_open=Ho, rms_closed=rms(Hc),
                          rms_open=None if Ho is None else rms(Ho), sensors=sens,
                          diverged=simc.diverged, stuck_fraction=simc.stuck_fraction,
                          saturation_fraction=sat,
                          peak_command=np.nanmax(np.abs(simc.command), axis=0),
                          amplitude=amplitude, closed=simc if keep_simulation else None,
                          open=simo if keep_simulation else None)
