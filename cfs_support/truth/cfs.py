"""The "truth" simulator of the Caltech Flexible Structure (CFS).

This module is the stand-in for the laboratory hardware of thesis section 3.4:
a physical, lumped model of the three-bay hanging truss of Figure 3.7, with
the actuators of 3.4.1-3.4.2 and the sensors of 3.4.3.  Everything else in the
book only sees *simulated measurements* of it (see
:mod:`cfs_support.experiment`); estimation, identification, modification and
control code must never import this module or anything else in
:mod:`cfs_support.truth` (the "hard wall").  Its public names are re-exported
by :mod:`cfs_support.truth` itself (``from cfs_support import truth;
truth.cfs_truth()``).

Physical model
--------------
Geometry (3.4): total height 2.32 m, three equal bays of 2.32/3 m, equilateral
triangular cross-section of side ``a`` = 0.4064 m.  Bay 1 is the top bay,
bolted to the (rigid, fixed) ceiling plate; platform 1 is between bays 1 and 2,
platform 2 between bays 2 and 3, platform 3 is the bottom platform.

Degrees of freedom: each platform is a rigid body that moves in its own
horizontal plane: ``x``, ``y`` of its geometric centre and the twist
``theta`` about the vertical axis (counter-clockwise seen from above), i.e.
9 DOF ordered ``[x1, y1, th1, x2, y2, th2, x3, y3, th3]`` (SI: m and rad).
Rotations are small, so every relation is linearised (eq. 4.7 without the
``theta_dot**2`` term, which condition (ii) below removes anyway).  Axial
(vertical) motion and platform tilt are not degrees of freedom: the bays are
modelled as shear-type springs (the measured frequency ratios, 1 : 2.5 : 4.5,
are those of a shear chain, not of an Euler-Bernoulli cantilever), so a
platform translates without tilting.  Something bolted to the bottom plate
therefore sees a base that does not tilt.

Mass (3.4, 3.5.3, 5.5.1): lumped masses and rotational inertias, as the FEM
models of 3.5.3 did ("modeled as lumped masses and lumped rotational
inertias").  The mass budget (plates from the thicknesses of 3.4 and the
density of aluminium, truss tubes, joint brackets, voice coils, proof-mass
actuators, accelerometers, cabling) adds up to the 7.78 kg quoted in 5.5.1;
half of every member's mass goes to each end, so the top half of bay 1 (and
its three brackets) sits on the fixed ceiling and does not move.  Each item
is listed, with its position, in :func:`default_parameters` and in
``data/cfs_truth.json``.  A small cable clamp sits off-centre on the bottom
platform, so the bottom platform's centre of mass is not exactly at its
geometric centre (a realistic imperfection that couples bending and torsion
slightly).

Stiffness: each bay is a shear spring between the platforms above and below
it, with lateral stiffness ``k_u`` and ``k_v`` along principal axes rotated by
``psi`` from the structure x-axis (fabrication asymmetry - this is what splits
each bending pair into two modes of *different* shape, 3.5.4) and a torsional
stiffness ``k_theta``.  Gravity adds the geometric (pendulum) stiffness of a
hanging chain: bay ``k`` carries the weight ``T_k`` of everything below it,
which adds ``T_k / L`` laterally and ``T_k R**2 / L`` torsionally
(``R = a/sqrt(3)``: each of the three longerons carries ``T_k/3`` at radius
``R``).  The nine elastic stiffnesses are tuned (:func:`tune_parameters`) so
that the undamped natural frequencies equal Table 3.3's "Experimental" column;
among the branches of this inverse eigenvalue problem the one with the most
nearly uniform bay stiffnesses is taken (bays 2 and 3 are of identical
construction).

Gravity and added mass (Table 5.5): mass placed on the bottom platform (the
0.953 kg of 5.5.3, Str2) also hangs from the bays, so by default
(``gravity_stiffening=True``) its weight is added to every bay's tension
(``m g / L`` laterally, ``m g R**2 / L`` in twist, per bay).  This is a
stiffness change as well as a mass change: Chapter 4's pure-mass LFT does
not contain it, which gives the book's mass-modification predictions a
physical model error, as the thesis's had.

Why not a truss with tilt (measured, issue 14): a prototype with two tilt
DOFs per platform (15 DOF), bays as Timoshenko beams (bending ``EI`` +
shear ``GA`` per bay and direction), a rotational spring at the ceiling, the
platforms' tilt inertia from the mass budget and gravity strings, fitted to
Table 3.3 and Table 5.5's x-chain ratios (modes 1, 4, 7) from 200 random
starts, reached ratios 0.9075 / 0.9974 / 0.9910 (thesis 0.9361 / 1.0037 /
1.0018; this model: 0.9049 / 0.9959 / 0.9899), and only with a bottom bay of
``EI`` = 68 N m^2 (a hinge: the longerons' axial stiffness gives ~2.5e5);
with the added mass's centre of gravity 5 cm below the plate 0.9107 / 1.0015
/ 1.0059.  Mode 1 came near the thesis only with tilt inertias 15 times the
platforms'.  The ceiling spring went to the rigid limit (the data do not ask
for a compliant suspension).  Redistributing the platform masses of this
model over all branches of the inverse problem gave at best 0.906 / 0.992 /
1.006.  The reason is the sum rule of
:func:`cfs_support.truth.calibration.mass_modification_bound`: a point mass
``m`` changes ``sum 1/omega_k**2`` by ``m`` times the static flexibility at
its point, at least ``m S / M_moving`` = 0.0108 s^2 for the CFS (``S`` =
Table 3.3's bending ``sum 1/omega**2``), while Table 5.5 gives 0.0085 s^2 -
no pure mass can do that (the first pair's mean ratio is at most 0.924 with
modes 3-9 as measured; thesis 0.939).  Gravity stiffening removes 0.0042
s^2 here, but this model's bottom is about 1.7 times more flexible than that
minimum (the change is 0.0183 s^2 as a pure mass, 0.0141 with gravity), and
with Table 3.3's nine frequencies and the 5.5.1 mass budget that
flexibility is fixed.  So the 9-DOF model is kept, with gravity stiffening
on, and the Table 5.5 misses are reported, not forced.  A
:func:`~cfs_support.truth.calibration.fit` of the proof-mass actuator and
voice-coil masses (``retune=True``, every ``cfs.*`` target) moved only the
actuators, 0.45 -> 0.49 kg, for a total residual 535 -> 490 (tolerances
squared; 514 with the cabling still closing 7.78 kg) and no target newly
met; it is not adopted: the gain is small against the Table 5.5 misses, and
it would change the nominal data and Str2's tuning (its bolted mode depends
on the CFS) for it.

Damping: classical modal damping, exactly Table 3.3's values:
``D = M Phi diag(2 zeta_m omega_m) Phi^T M`` with ``Phi`` the mass-normalised
mode shapes of the nominal structure (``Phi^T M Phi = I``).  ``D`` is a
property of the structure and is *kept* when mass or another structure is
attached, so the modified system's damping follows physically.

Actuators
^^^^^^^^^
* Voice coils (3.4.1): the three diagonals of bay 1, one in each side face,
  from a ceiling vertex to the next platform-1 vertex counter-clockwise.  A
  positive force ``f`` extends the strut; its horizontal part,
  ``f * a / L_diag`` along the side, acts on platform 1 at the lower vertex
  (so it also twists platform 1, lever arm = in-radius).  The vertical part is
  ignored (no axial DOF).  Ideal force sources (bandwidth 60 Hz >> band).
* Proof-mass actuators (3.4.2, 3.5.2, eq. 5.2 / 3.14): three, on the bottom
  platform, at the mid-points of the triangle's sides, acting along the sides
  (counter-clockwise).  Their mass is lumped into platform 3 (as in 3.5.3).
  Each is driven by its local displacement-tracking loop, modelled as in the
  thesis's eq. 3.14: the proof mass ``m_p`` follows the displacement command
  ``d`` through ``G(s) = p1 p2 / ((s+p1)(s+p2))``, and the reaction force on
  the structure is ``F = m_p s**2 G(s) d`` (``d`` measured so that a positive
  command pushes the structure along the positive actuator direction).  At
  ``s = j w`` this is ``m_j (-w**2) / ((j w + p1)(j w + p2))`` with
  ``m_j = m_p p1 p2`` - the two-zero roll-up at low frequency.  ``p1`` lies
  between modes 8 and 9 (the 90 degree phase shift of 3.5.2; also the ~5 Hz
  effective bandwidth of 3.4.2), ``p2`` above the 20 Hz band.  The feedback of
  the platform's own acceleration into the local loop is neglected (the
  thesis's model makes the same assumption).  Stiction (3.4.2, 7.2.4) is not
  modelled; ``proof_mass_input="force"`` exposes the raw force inputs for
  nonlinear studies.

Sensors
^^^^^^^
Six uniaxial accelerometers (3.4.3): 1-3 on platform 2, 4-6 on platform 3,
each at the mid-point of a side ("half way between the longerons"), with its
axis along that side (counter-clockwise).  The axis is then perpendicular to
the sensor's radius from the platform centre: condition (ii) of 4.4.1,
``theta_i - phi_i = pi/2``, so no radial (centripetal) acceleration is sensed
and the output is linear (eq. 4.10).  On an equilateral-triangle frame this
puts the axes at 0 and +-60 degrees to the structure x-axis (the thesis's
"+-45 degrees" cannot be met at a mid-side together with condition (ii); we
honour (ii)).  Sensors 4-6 are colocated with proof masses 1-3 (Fig. 7.6).
Sensor dynamics are not modelled (3.4.3); the 4-pole 100 Hz Butterworth
anti-alias filter is optional (``antialias=True``).

Ports at the bottom-plate centre (5.5.3-5.6)
^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^
Force ``Fx``, ``Fy`` and torque ``Mz`` inputs and ``x``, ``y``, ``theta``
acceleration outputs at the geometric centre of platform 3, where Chapter 5's
0.953 kg mass and Str2 attach.  ``cfs_truth(mass_at_bottom_centre=m)`` adds a
rigid mass there; :func:`bottom_centre_map` gives the 3x9 kinematic map for
bolting another M-D-K structure on (exact assembly at matrix level).

All quantities are SI (kg, m, s, N, rad).  Frequencies are rad/s.
"""
from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
import scipy.linalg as sla
from scipy.optimize import least_squares

import control

from ..validation import as_finite_matrix
from .parameters import DATA_DIR, load_parameter_file, resolve_parameters, save_parameter_file

__all__ = [
    "TABLE_3_3_FREQUENCIES",
    "TABLE_3_3_DAMPINGS",
    "TABLE_3_3_SHAPES",
    "default_parameters",
    "tune_parameters",
    "load_parameters",
    "save_parameters",
    "parameters_or_default",
    "mass_budget",
    "added_mass_inertia",
    "build_mdk",
    "modal_properties",
    "bottom_centre_map",
    "bolted_assembly",
    "proof_mass_loop",
    "butterworth_bank",
    "cfs_truth",
    "cfs_truth_with_structure",
    "cfs_truth_matrices",
    "INPUT_NAMES",
    "OUTPUT_NAMES",
    "PORT_INPUT_NAMES",
    "PORT_OUTPUT_NAMES",
]

#: Table 3.3, "Experimental" frequency column (rad/s), modes 1-9.
TABLE_3_3_FREQUENCIES = (5.557, 5.602, 10.2577, 14.04, 14.50, 22.81, 24.75, 24.88, 39.99)
#: Table 3.3, "Experimental" damping column (fraction of critical), modes 1-9.
TABLE_3_3_DAMPINGS = (0.0118, 0.0107, 0.0111, 0.0190, 0.0190, 0.0186, 0.0132, 0.0135, 0.0151)
#: Table 3.3, "Mode shape" column.
TABLE_3_3_SHAPES = ("bending", "bending", "torsion", "bending", "bending",
                    "torsion", "bending", "bending", "torsion")

INPUT_NAMES = ("vc1", "vc2", "vc3", "pm1", "pm2", "pm3")
OUTPUT_NAMES = ("acc1", "acc2", "acc3", "acc4", "acc5", "acc6")
PORT_INPUT_NAMES = ("Fx_bc", "Fy_bc", "Mz_bc")
PORT_OUTPUT_NAMES = ("ax_bc", "ay_bc", "ath_bc")

_DATA_FILE = DATA_DIR / "cfs_truth.json"
_NDOF = 9


# ----------------------------------------------------------------------------
# geometry helpers
# ----------------------------------------------------------------------------
def _triangle(a):
    """Vertices (counter-clockwise), side mid-points and unit side directions.

    Vertex 0 at 210 deg, vertex 1 at 330 deg, vertex 2 at 90 deg, so side 0
    (vertex 0 -> vertex 1) is parallel to the structure x-axis.  Side ``k``
    runs from vertex ``k`` to vertex ``k+1``.
    """
    R = a / math.sqrt(3.0)
    ang = np.deg2rad([210.0, 330.0, 90.0])
    V = R * np.column_stack([np.cos(ang), np.sin(ang)])
    mids = 0.5 * (V + np.roll(V, -1, axis=0))
    t = np.roll(V, -1, axis=0) - V
    t = t / np.linalg.norm(t, axis=1, keepdims=True)
    return V, mids, t


def _influence(point, direction):
    """Row ``[n_x, n_y, p_x n_y - p_y n_x]`` of a point/direction on a platform.

    It maps the platform's (x, y, theta) to the motion of ``point`` along the
    unit vector ``direction`` (eq. 4.7 linearised), and, transposed, a force
    along ``direction`` at ``point`` to the platform's generalised forces.
    """
    p = np.asarray(point, float)
    n = np.asarray(direction, float)
    n = n / np.linalg.norm(n)
    return np.array([n[0], n[1], p[0] * n[1] - p[1] * n[0]])


def _dof_vector(platform, row):
    """Embed a 3-vector of platform ``platform`` (1..3) in the 9-DOF space."""
    v = np.zeros(_NDOF)
    v[3 * (platform - 1): 3 * platform] = row
    return v


# ----------------------------------------------------------------------------
# parameters
# ----------------------------------------------------------------------------
def default_parameters() -> dict[str, Any]:
    """Physical parameters of the CFS before stiffness tuning.

    Returns a JSON-serialisable dict.  Every number carries a note in
    ``params["notes"]`` or in the component's ``"note"``.  The bay stiffnesses
    are filled in by :func:`tune_parameters`.

    Returns
    -------
    dict
    """
    a = 0.4064                       # side of the cross-section (3.4)
    H = 2.32                         # total height (3.4)
    L = H / 3.0                      # bay height
    rho = 2700.0                     # aluminium density, kg/m^3
    lam = 0.12                       # truss tube, kg/m (12.7 mm x 1.2 mm Al tube)
    R = a / math.sqrt(3.0)
    r_in = a / (2.0 * math.sqrt(3.0))
    L_diag = math.hypot(a, L)
    area = math.sqrt(3.0) / 4.0
    b_cut = 0.3556                   # cut-out side of platforms 2, 3 (3.4)
    t1, t23 = 0.00953, 0.0064        # plate thicknesses (3.4)
    m_plate1 = rho * t1 * area * a ** 2
    m_outer = rho * t23 * area * a ** 2
    m_inner = rho * t23 * area * b_cut ** 2
    m_plate23 = m_outer - m_inner
    # polar moment of an equilateral triangle of side s about its centroid: m s^2/12
    J_plate1 = m_plate1 * a ** 2 / 12.0
    J_plate23 = (m_outer * a ** 2 - m_inner * b_cut ** 2) / 12.0

    V, mids, tdir = _triangle(a)
    m_bracket = 0.08
    m_vc = 0.40
    m_pm = 0.45
    m_acc = 0.04
    m_half_long = lam * L / 2.0      # half a longeron segment
    m_half_diag = lam * L_diag / 2.0  # half a tubular diagonal

    comps = []

    def add(name, platform, mass, pos=(0.0, 0.0), inertia=0.0, note=""):
        comps.append({"name": name, "platform": int(platform), "mass": float(mass),
                      "position": [float(pos[0]), float(pos[1])],
                      "inertia": float(inertia), "note": note})

    # plates
    add("plate1", 1, m_plate1, inertia=J_plate1,
        note="solid Al plate 0.00953 m thick, triangle side 0.4064 m (3.4)")
    for p in (2, 3):
        add(f"plate{p}", p, m_plate23, inertia=J_plate23,
            note="Al plate 0.0064 m thick, side 0.4064 m with 0.3556 m triangle cut out (3.4)")
    # joint brackets at every vertex (ceiling ones are fixed: platform 0)
    for p in (0, 1, 2, 3):
        for k in range(3):
            add(f"bracket_p{p}_v{k}", p, m_bracket, V[k],
                note="longeron/diagonal joint bracket bolted to the plate (3.5.3)")
    # longerons: half of each bay's segment to each end
    for bay in (1, 2, 3):
        for k in range(3):
            add(f"longeron_b{bay}_v{k}_top", bay - 1, m_half_long, V[k],
                note="half of a 0.773 m Al-tube longeron segment")
            add(f"longeron_b{bay}_v{k}_bot", bay, m_half_long, V[k],
                note="half of a 0.773 m Al-tube longeron segment")
    # diagonals: bay 1 = voice coils, bays 2-3 = tubes; face k from vertex k (top)
    # to vertex k+1 (bottom)
    for bay in (1, 2, 3):
        for k in range(3):
            m_half = m_vc / 2.0 if bay == 1 else m_half_diag
            what = "voice-coil actuator strut" if bay == 1 else "Al-tube diagonal"
            add(f"diagonal_b{bay}_f{k}_top", bay - 1, m_half, V[k],
                note=f"half of bay-{bay} {what}")
            add(f"diagonal_b{bay}_f{k}_bot", bay, m_half, V[(k + 1) % 3],
                note=f"half of bay-{bay} {what}")
    # accelerometers (3.4.3): 1-3 on platform 2, 4-6 on platform 3, at mid-sides
    for i in range(6):
        p = 2 if i < 3 else 3
        add(f"accelerometer{i + 1}", p, m_acc, mids[i % 3],
            note="Sundstrand QA700 with mounting block")
    # proof-mass actuators at the mid-sides of the bottom platform (3.4.2)
    for j in range(3):
        add(f"proof_mass_actuator{j + 1}", 3, m_pm, mids[j], inertia=0.0,
            note="housing + moving proof mass, lumped (3.5.3)")
    # cabling: closes the budget to 7.78 kg (5.5.1); the bottom one is off-centre
    subtotal = sum(c["mass"] for c in comps)
    m_misc = 7.78 - subtotal
    for p in (1, 2):
        add(f"cabling_p{p}", p, m_misc / 3.0, (0.0, 0.0),
            note="cables, connectors, fasteners (closes the 7.78 kg budget of 5.5.1)")
    add("cable_clamp_p3", 3, m_misc / 3.0, (0.06, 0.04),
        note="cable clamp, off-centre: bottom platform c.g. not at its geometric centre")

    sensors = []
    for i in range(6):
        p = 2 if i < 3 else 3
        sensors.append({"name": OUTPUT_NAMES[i], "platform": p,
                        "position": mids[i % 3].tolist(),
                        "direction": tdir[i % 3].tolist()})
    voice_coils = []
    for k in range(3):
        voice_coils.append({"name": INPUT_NAMES[k], "platform": 1,
                            "position": V[(k + 1) % 3].tolist(),
                            "direction": tdir[k].tolist(),
                            "horizontal_fraction": a / L_diag})
    proof_masses = []
    for j in range(3):
        proof_masses.append({"name": INPUT_NAMES[3 + j], "platform": 3,
                             "position": mids[j].tolist(),
                             "direction": tdir[j].tolist()})

    params = {
        "description": "Caltech Flexible Structure truth model (thesis 3.4-3.5, Table 3.3)",
        "version": 1,
        "geometry": {"side": a, "height": H, "bay_height": L, "n_bays": 3,
                     "longeron_radius": R, "in_radius": r_in, "diagonal_length": L_diag},
        "gravity": 9.80665,
        "added_mass": {"radius_of_gyration": 0.0,
                       "note": "radius of gyration (m) about the vertical of the laboratory modification masses "
                               "placed at the bottom-plate centre (5.5.3's 0.953 kg, 7.3.2's 430 and 953 g); "
                               "the thesis does not describe their shape: calibrated to Table 5.5's torsion "
                               "ratios (calibration.fit, cfs:added_mass.radius_of_gyration)"},
        "components": comps,
        "bays": [
            {"bay": 1, "psi_deg": 20.0, "k_u": None, "k_v": None, "k_theta": None},
            {"bay": 2, "psi_deg": 26.0, "k_u": None, "k_v": None, "k_theta": None},
            {"bay": 3, "psi_deg": 14.0, "k_u": None, "k_v": None, "k_theta": None},
        ],
        "modal_targets": {"frequencies": list(TABLE_3_3_FREQUENCIES),
                          "dampings": list(TABLE_3_3_DAMPINGS),
                          "shapes": list(TABLE_3_3_SHAPES),
                          "source": "Table 3.3, Experimental column"},
        "sensors": sensors,
        "voice_coils": voice_coils,
        "proof_masses": proof_masses,
        "proof_mass_loop": {"moving_mass": 0.15, "p1": 31.0, "p2": 160.0,
                            "note": "F = m_p s^2 p1 p2/((s+p1)(s+p2)) d (eq. 3.14/5.2); "
                                    "p1 between modes 8 and 9 (3.5.2), p2 above 20 Hz"},
        "bottom_centre": {"platform": 3, "position": [0.0, 0.0]},
        "notes": [
            "SI units throughout (kg, m, s, N, rad); frequencies in rad/s.",
            "DOF order [x1, y1, th1, x2, y2, th2, x3, y3, th3] at the platforms' geometric centres.",
            "Platforms are rigid and move in their own plane; small, linear rotations; no axial or tilt DOF.",
            "Bays are shear springs (principal axes at psi from x) plus gravity pendulum stiffness T/L, T R^2/L.",
            "Elastic bay stiffnesses k_u, k_v, k_theta are tuned to Table 3.3 frequencies (most uniform branch).",
            "Damping is classical modal damping set exactly to Table 3.3 from the nominal mass-normalised shapes.",
            "Masses lumped at platforms: half of each member to each end; "
            "the top half of bay 1 is on the fixed ceiling.",
            "Truss tubes 0.12 kg/m, brackets 0.08 kg, voice coils 0.40 kg, proof-mass actuators 0.45 kg, "
            "accelerometers 0.04 kg (engineering estimates); cabling closes the total to 7.78 kg (5.5.1).",
            "Voice coils: bay-1 diagonals; only the horizontal force component (a/L_diag) on platform 1 is modelled.",
            "Proof masses: cascade local loop of eq. 3.14; platform-acceleration feedback into the loop neglected.",
            "Accelerometers at mid-sides along the sides: condition (ii) of 4.4.1 (axis perpendicular to radius); "
            "axes at 0/+-60 deg (the thesis's +-45 deg is incompatible with (ii) at a mid-side).",
            "Sensor dynamics neglected (3.4.3); the 4-pole 100 Hz Butterworth is optional.",
            "Mass added at the bottom centre adds to M (D kept) and, by default (gravity_stiffening=True), "
            "its weight to every bay's tension (K); gravity_stiffening=False gives a pure mass modification.",
            "Secondary structures bolt to the bottom-plate centre (x, y, theta constrained; the platform "
            "does not tilt): bolted_assembly / cfs_truth_with_structure.",
        ],
    }
    return params


def mass_budget(params: dict[str, Any] | None = None) -> dict[str, Any]:
    """Mass bookkeeping of the parameter set (3.4, 5.5.1: 7.78 kg in total).

    Parameters
    ----------
    params : dict, optional
        Truth parameters (default ``data/cfs_truth.json``).

    Returns
    -------
    dict
        ``total`` (all components, incl. the fixed top half of bay 1),
        ``moving`` (platforms 1-3), ``fixed`` and ``platform`` (list of the
        three lumped platform masses), in kg.
    """
    params = parameters_or_default(params)
    comps = params["components"]
    plat = [sum(c["mass"] for c in comps if c["platform"] == p) for p in (1, 2, 3)]
    fixed = sum(c["mass"] for c in comps if c["platform"] == 0)
    return {"total": fixed + sum(plat), "moving": sum(plat), "fixed": fixed, "platform": plat}


def _platform_mass_matrices(params):
    """3x3 rigid-body mass matrices of the platforms about their centres."""
    blocks = [np.zeros((3, 3)) for _ in range(3)]
    for c in params["components"]:
        p = c["platform"]
        if p == 0:
            continue
        m = c["mass"]
        x, y = c["position"]
        blk = blocks[p - 1]
        blk[0, 0] += m
        blk[1, 1] += m
        blk[0, 2] += -m * y
        blk[2, 0] += -m * y
        blk[1, 2] += m * x
        blk[2, 1] += m * x
        blk[2, 2] += m * (x * x + y * y) + c.get("inertia", 0.0)
    return blocks


def _mass_matrix(params):
    return sla.block_diag(*_platform_mass_matrices(params))


def _stiffness_matrix(params, elastic=None, extra_hanging_mass=0.0):
    """Assemble K from bay shear/torsion springs plus gravity stiffness.

    ``elastic`` (optional, shape (3, 3): rows = bays, columns = k_u, k_v,
    k_theta) overrides the values in ``params`` (used by the tuner).
    ``extra_hanging_mass`` (kg) hangs from the bottom platform and adds its
    weight to the tension of every bay (pendulum stiffening).
    """
    g = params["gravity"]
    L = params["geometry"]["bay_height"]
    R = params["geometry"]["longeron_radius"]
    plat_mass = list(mass_budget(params)["platform"])
    plat_mass[2] += extra_hanging_mass
    K = np.zeros((_NDOF, _NDOF))
    for b, bay in enumerate(params["bays"]):
        if elastic is not None:
            ku, kv, kt = elastic[b]
        else:
            ku, kv, kt = bay["k_u"], bay["k_v"], bay["k_theta"]
            if ku is None or kv is None or kt is None:
                raise ValueError(
                    f"bay {b + 1} stiffness is not set: call tune_parameters() first")
        T = g * sum(plat_mass[b:])           # weight carried by bay b+1
        psi = math.radians(bay["psi_deg"])
        c, s = math.cos(psi), math.sin(psi)
        Rot = np.array([[c, -s], [s, c]])
        kb = np.zeros((3, 3))
        kb[:2, :2] = Rot @ np.diag([ku, kv]) @ Rot.T + (T / L) * np.eye(2)
        kb[2, 2] = kt + T * R ** 2 / L
        lo = slice(3 * b, 3 * b + 3)          # platform below bay b+1 (platform b+1)
        K[lo, lo] += kb
        if b > 0:
            up = slice(3 * (b - 1), 3 * b)    # platform above
            K[up, up] += kb
            K[up, lo] -= kb
            K[lo, up] -= kb
    return K


def _eig(K, M):
    w2, Phi = sla.eigh(K, M)
    if np.any(w2 <= 0):
        raise ValueError("stiffness matrix is not positive definite: some mode has omega^2 <= 0")
    return np.sqrt(w2), Phi


def _torsion_fraction(Phi, M):
    """Fraction of each mode's kinetic energy in the theta DOFs."""
    MPhi = M @ Phi
    th = np.zeros(_NDOF, bool)
    th[2::3] = True
    return np.sum(Phi[th] * MPhi[th], axis=0) / np.sum(Phi * MPhi, axis=0)


def _chain_branches(masses, geo, targets, n_starts=60):
    """All positive-stiffness solutions of a 3-mass fixed-free chain inverse problem."""
    masses = np.asarray(masses, float)
    targets = np.asarray(targets, float)

    def chain_freqs(k):
        Kc = np.zeros((3, 3))
        Kc[0, 0] += k[0]
        for b in (1, 2):
            Kc[b - 1:b + 1, b - 1:b + 1] += k[b] * np.array([[1.0, -1.0], [-1.0, 1.0]])
        return np.sqrt(sla.eigh(Kc, np.diag(masses), eigvals_only=True))

    scale = targets[0] ** 2 * masses.sum()
    def resid(lk):
        return np.log(chain_freqs(np.exp(lk) + geo) / targets)
    rng = np.random.default_rng(12345)
    sols = []
    for _ in range(n_starts):
        x0 = np.log(scale * rng.uniform(0.05, 20.0, 3))
        r = least_squares(resid, x0, xtol=1e-14, ftol=1e-14, gtol=1e-14)
        if r.cost < 1e-20:
            k = np.exp(r.x)
            if not any(np.allclose(k, q, rtol=1e-6) for q in sols):
                sols.append(k)
    if not sols:
        raise ValueError(f"no positive bay stiffnesses reproduce the target frequencies {targets}")
    return sols


def tune_parameters(params: dict[str, Any] | None = None, progress: bool = False,
                    warm_start: bool = False) -> dict[str, Any]:
    """Tune the nine elastic bay stiffnesses to Table 3.3's frequencies.

    Step 1 solves the decoupled u-, v- and torsion-chain inverse eigenvalue
    problems (bending pairs: the lower member of each pair is the u-chain)
    and picks, for each chain, the branch with the most nearly uniform
    stiffnesses.  Step 2 refines all nine stiffnesses with
    :func:`scipy.optimize.least_squares` on the full coupled 9-DOF model
    (rotated principal axes, off-centre c.g.), matching the sorted natural
    frequencies to the sorted targets.

    Parameters
    ----------
    params : dict, optional
        Parameters from :func:`default_parameters` (default).
    progress : bool
        Unused (the tuning takes well under a second); kept for the package
        convention.
    warm_start : bool
        Skip step 1 and refine from the stiffnesses already in ``params``
        (all nine must be set): the branch they lie on is followed
        continuously.  Used by :func:`cfs_support.truth.calibration.fit`
        when masses change (``retune=True``).

    Returns
    -------
    dict
        A copy of ``params`` with ``k_u``, ``k_v``, ``k_theta`` set.

    Raises
    ------
    ValueError
        If the targets cannot be met or the mode order differs from Table 3.3.
    """
    params = copy.deepcopy(default_parameters() if params is None else params)
    tgt = np.asarray(params["modal_targets"]["frequencies"], float)
    shapes = params["modal_targets"]["shapes"]
    if tgt.shape != (_NDOF,) or np.any(np.diff(tgt) <= 0):
        raise ValueError("modal_targets.frequencies must be 9 strictly increasing values")
    M = _mass_matrix(params)
    blocks = _platform_mass_matrices(params)
    m_lat = np.array([blk[0, 0] for blk in blocks])
    J = np.array([blk[2, 2] for blk in blocks])
    g = params["gravity"]
    L = params["geometry"]["bay_height"]
    R = params["geometry"]["longeron_radius"]
    plat = mass_budget(params)["platform"]
    T = g * np.array([sum(plat[b:]) for b in range(3)])
    bend = [i for i, s in enumerate(shapes) if s == "bending"]
    tors = [i for i, s in enumerate(shapes) if s == "torsion"]
    if len(bend) != 6 or len(tors) != 3:
        raise ValueError("modal_targets.shapes must list 6 bending and 3 torsion modes")
    t_u, t_v = tgt[bend[0::2]], tgt[bend[1::2]]
    t_t = tgt[tors]

    def most_uniform(sols):
        return min(sols, key=lambda k: np.std(np.log(k)))

    if warm_start:
        try:
            x0 = np.log(np.array([[float(b[k]) for k in ("k_u", "k_v", "k_theta")] for b in params["bays"]]).ravel())
        except (TypeError, KeyError) as exc:
            raise ValueError("warm_start=True needs all nine bay stiffnesses set") from exc
        if not np.all(np.isfinite(x0)):
            raise ValueError("warm_start=True needs positive bay stiffnesses")
    else:
        k_u = most_uniform(_chain_branches(m_lat, T / L, t_u))
        k_v = most_uniform(_chain_branches(m_lat, T / L, t_v))
        k_t = most_uniform(_chain_branches(J, T * R ** 2 / L, t_t))
        x0 = np.log(np.column_stack([k_u, k_v, k_t]).ravel())

    def resid(lx):
        K = _stiffness_matrix(params, np.exp(lx).reshape(3, 3))
        w = np.sqrt(np.abs(sla.eigh(K, M, eigvals_only=True)))
        return np.log(w / tgt)

    r = least_squares(resid, x0, xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=2000)
    el = np.exp(r.x).reshape(3, 3)
    K = _stiffness_matrix(params, el)
    w, Phi = _eig(K, M)
    if np.max(np.abs(w / tgt - 1)) > 1e-9:
        raise ValueError(f"stiffness tuning did not reach the targets: {w} vs {tgt}")
    tf = _torsion_fraction(Phi, M)
    got = ["torsion" if f > 0.5 else "bending" for f in tf]
    if got != list(shapes):
        raise ValueError(f"tuned mode order {got} differs from Table 3.3 {list(shapes)}")
    for b in range(3):
        params["bays"][b]["k_u"] = float(el[b, 0])
        params["bays"][b]["k_v"] = float(el[b, 1])
        params["bays"][b]["k_theta"] = float(el[b, 2])
    return params


def save_parameters(params: dict[str, Any], path: str | Path | None = None) -> Path:
    """Write a CFS truth parameter dict as pretty JSON.

    Parameters
    ----------
    params : dict
        Parameters (e.g. from :func:`tune_parameters`).
    path : str or pathlib.Path, optional
        Target file (default ``data/cfs_truth.json``).

    Returns
    -------
    pathlib.Path
        The path written.
    """
    return save_parameter_file(params, _DATA_FILE if path is None else path)


def load_parameters(path: str | Path | None = None) -> dict[str, Any]:
    """Read the CFS truth parameters.

    If the default file is absent, the parameters are rebuilt with
    ``tune_parameters(default_parameters())`` (identical to what
    ``tools/make_data.py`` writes).

    Parameters
    ----------
    path : str or pathlib.Path, optional
        Parameter file (default ``data/cfs_truth.json``).

    Returns
    -------
    dict

    Raises
    ------
    ValueError
        If the file does not exist or lacks a required entry.
    """
    if path is None and not _DATA_FILE.exists():
        return tune_parameters(default_parameters())
    path = Path(_DATA_FILE if path is None else path)
    params = load_parameter_file(path, ("components", "bays", "modal_targets", "sensors", "voice_coils",
                                        "proof_masses", "proof_mass_loop", "geometry", "gravity"), "truth")
    return params


_CACHE = {}


def parameters_or_default(params: dict[str, Any] | None = None) -> dict[str, Any]:
    """The given CFS parameters, or the committed default ones (loaded once).

    Every function of the CFS truth (and of the simulators built on it,
    :mod:`cfs_support.truth.str2`, :mod:`cfs_support.truth.proofmass`)
    resolves its ``params`` argument through this function.

    Parameters
    ----------
    params : dict, optional
        Explicit parameters (returned as is, not copied).

    Returns
    -------
    dict

    Raises
    ------
    TypeError
        If ``params`` is neither None nor a dict.
    """
    return resolve_parameters(params, _CACHE, load_parameters, "truth")


# ----------------------------------------------------------------------------
# structural matrices
# ----------------------------------------------------------------------------
def bottom_centre_map(params: dict[str, Any] | None = None) -> np.ndarray:
    """3x9 map from the DOFs to (x, y, theta) of the bottom-plate centre.

    Its transpose maps a force/force/torque at the bottom-plate centre to the
    generalised forces.  Use it to bolt another structure on (5.5-5.6): with
    that structure's interface DOFs ``q2_i = T q``, assemble
    ``M_tot = blkdiag(M, M2)`` etc. under the constraint (or add the 3x3
    interface impedance through ``T.T @ Z @ T``).

    Parameters
    ----------
    params : dict, optional
        Truth parameters (default ``data/cfs_truth.json``).

    Returns
    -------
    numpy.ndarray
        Shape (3, 9); rows x (m), y (m), theta (rad).
    """
    params = parameters_or_default(params)
    bc = params.get("bottom_centre", {"platform": 3, "position": [0.0, 0.0]})
    p = int(bc["platform"])
    x, y = bc["position"]
    rows = [_dof_vector(p, _influence((x, y), (1.0, 0.0))),
            _dof_vector(p, _influence((x, y), (0.0, 1.0))),
            _dof_vector(p, [0.0, 0.0, 1.0])]
    return np.array(rows)


def added_mass_inertia(mass: float, inertia: float | None = None,
                       params: dict[str, Any] | None = None) -> float:
    """Polar inertia (kg m^2) of a modification mass placed at the bottom-plate centre.

    Parameters
    ----------
    mass : float
        The mass (kg), e.g. 5.5.3's 0.953 kg.
    inertia : float, optional
        An explicit inertia, returned unchanged; None (default) gives
        ``mass * r_g**2`` with ``r_g = params["added_mass"]["radius_of_gyration"]``
        (m; 0 if the parameters have no ``added_mass`` entry).
    params : dict, optional
        Truth parameters (default: the committed file).

    Returns
    -------
    float
    """
    if inertia is not None:
        return inertia
    params = parameters_or_default(params)
    if not np.isscalar(mass) or not np.isfinite(mass) or mass < 0:
        raise ValueError(f"mass_at_bottom_centre must be a finite non-negative number, got {mass!r}")
    rg = float((params.get("added_mass") or {}).get("radius_of_gyration", 0.0))
    if not np.isfinite(rg) or rg < 0:
        raise ValueError(f"added_mass.radius_of_gyration must be a finite non-negative length, got {rg!r}")
    return float(mass) * rg ** 2


def build_mdk(params: dict[str, Any] | None = None, mass_at_bottom_centre: float = 0.0,
              inertia_at_bottom_centre: float | None = None,
              gravity_stiffening: bool = True) -> dict[str, np.ndarray]:
    """Build M, D, K and the input/output maps of the CFS from a parameter dict.

    Parameters
    ----------
    params : dict, optional
        Tuned parameters (default: ``data/cfs_truth.json``).
    mass_at_bottom_centre : float
        Rigid mass (kg) added at the bottom-plate centre (Chapter 5 uses
        0.953 kg, 5.5.3).  It adds to M; D is kept (a property of the
        structure).
    inertia_at_bottom_centre : float, optional
        Its own polar moment of inertia (kg m^2) about the vertical axis.
        Default None: ``m * r_g**2`` with ``r_g`` the laboratory
        modification masses' radius of gyration,
        ``params["added_mass"]["radius_of_gyration"]`` (0 if absent).  A
        real mass is a body, not a point: its inertia lowers the torsion
        modes while its weight raises them (``gravity_stiffening``); ``r_g``
        is calibrated to Table 5.5's torsion ratios
        (:mod:`cfs_support.truth.calibration`, targets
        ``cfs.table_5_5.ratio_3/6/9``; the thesis does not describe the
        mass's shape).
    gravity_stiffening : bool
        Add the pendulum (geometric) stiffening by the added mass's weight,
        which raises the tension of every bay by ``m g``: ``m g / L``
        laterally and ``m g R**2 / L`` in twist per bay (about +12 N/m per
        bay for 0.953 kg).  Default True: the hardware hangs (3.4), so a mass
        placed on it also loads the bays.  This is *not* a pure mass
        modification, so Chapter 4's mass LFT does not contain it - a
        physical model error of the LFT prediction, as the thesis's had.
        With 0.953 kg the torsion modes rise by about 1 % and the first
        pair falls by 9.5 % instead of 11.4 % (a pure mass can only lower
        frequencies; Table 5.5's "Modified" torsion frequencies rise).
        False gives the pure mass modification.

    Returns
    -------
    dict
        ``M``, ``D``, ``K`` (9x9), ``B_vc`` (9x3: voice-coil forces),
        ``B_pm`` (9x3: proof-mass forces along the sides), ``B_bc`` (9x3:
        Fx, Fy, Mz at the bottom centre), ``C_acc`` (6x9: accelerometer axes),
        ``C_bc`` (3x9: bottom-centre x, y, theta), ``omega``, ``zeta``,
        ``Phi`` of the *nominal* structure (damping is built from these).
    """
    params = parameters_or_default(params)
    inertia_at_bottom_centre = added_mass_inertia(mass_at_bottom_centre, inertia_at_bottom_centre, params)
    for val, name in ((mass_at_bottom_centre, "mass_at_bottom_centre"),
                      (inertia_at_bottom_centre, "inertia_at_bottom_centre")):
        if not np.isscalar(val) or not np.isfinite(val) or val < 0:
            raise ValueError(f"{name} must be a finite non-negative number, got {val!r}")
    M0 = _mass_matrix(params)
    K0 = _stiffness_matrix(params)
    w, Phi = _eig(K0, M0)
    zeta = np.asarray(params["modal_targets"]["dampings"], float)
    if zeta.shape != (_NDOF,):
        raise ValueError("modal_targets.dampings must hold 9 values")
    # classical damping with exactly the target modal dampings
    D = M0 @ Phi @ np.diag(2.0 * zeta * w) @ Phi.T @ M0
    D = 0.5 * (D + D.T)
    K = _stiffness_matrix(params, extra_hanging_mass=mass_at_bottom_centre) \
        if gravity_stiffening else K0
    T_bc = bottom_centre_map(params)
    M = M0 + T_bc.T @ np.diag([mass_at_bottom_centre, mass_at_bottom_centre,
                               inertia_at_bottom_centre]) @ T_bc
    B_vc = np.column_stack([
        vc["horizontal_fraction"] * _dof_vector(vc["platform"], _influence(vc["position"], vc["direction"]))
        for vc in params["voice_coils"]])
    B_pm = np.column_stack([
        _dof_vector(pm["platform"], _influence(pm["position"], pm["direction"]))
        for pm in params["proof_masses"]])
    C_acc = np.array([
        _dof_vector(s["platform"], _influence(s["position"], s["direction"]))
        for s in params["sensors"]])
    return {"M": M, "D": D, "K": K, "B_vc": B_vc, "B_pm": B_pm, "B_bc": T_bc.T.copy(),
            "C_acc": C_acc, "C_bc": T_bc, "omega": w, "zeta": zeta, "Phi": Phi}


def cfs_truth_matrices(params: dict[str, Any] | None = None, mass_at_bottom_centre: float = 0.0,
                       inertia_at_bottom_centre: float | None = None,
                       gravity_stiffening: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, damping and stiffness matrices of the truth, optionally with added mass.

    Parameters
    ----------
    params, mass_at_bottom_centre, inertia_at_bottom_centre, gravity_stiffening
        See :func:`build_mdk`.

    Returns
    -------
    M, D, K : numpy.ndarray
        9x9 each, SI (kg, kg m^2; N s/m; N/m).
    """
    d = build_mdk(params, mass_at_bottom_centre, inertia_at_bottom_centre, gravity_stiffening)
    return d["M"], d["D"], d["K"]


def _damped_modes(M, D, K):
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(np.abs(lam))]
    w = np.abs(lam)
    return w, -lam.real / w


def modal_properties(params: dict[str, Any] | None = None, mass_at_bottom_centre: float = 0.0,
                     inertia_at_bottom_centre: float | None = None,
                     gravity_stiffening: bool = True) -> dict[str, Any]:
    """Natural frequencies, dampings, mass-normalised shapes and participations.

    For the nominal structure the frequencies and dampings are Table 3.3's;
    with added mass they are those of the modified damped system (from the
    complex eigenvalues of the state matrix, sorted by frequency).

    Returns
    -------
    dict
        ``omega`` (rad/s), ``zeta``, ``Phi`` (9x9, undamped mass-normalised
        shapes of the given M, K: ``Phi.T M Phi = I``), ``shape`` (bending /
        torsion labels by kinetic-energy fraction), ``torsion_fraction``,
        ``bottom_centre`` (3x9: x, y, theta of each mode at the bottom-plate
        centre = input and output participation there, since a mass-
        normalised modal model reads ``a = sum phi phi^T s^2/(s^2+2 zeta w s + w^2) F``),
        ``accelerometers`` (6x9 output participation ``C_acc Phi``),
        ``voice_coils`` and ``proof_masses`` (9x3 input participation
        ``Phi^T B``).
    """
    d = build_mdk(params, mass_at_bottom_centre, inertia_at_bottom_centre, gravity_stiffening)
    M, D, K = d["M"], d["D"], d["K"]
    w_u, Phi = _eig(K, M)
    if mass_at_bottom_centre == 0 and added_mass_inertia(0.0, inertia_at_bottom_centre, params) == 0:
        w, z = d["omega"], d["zeta"]
    else:
        w, z = _damped_modes(M, D, K)
    tf = _torsion_fraction(Phi, M)
    return {"omega": w, "zeta": z, "Phi": Phi, "undamped_omega": w_u,
            "shape": ["torsion" if f > 0.5 else "bending" for f in tf],
            "torsion_fraction": tf,
            "bottom_centre": d["C_bc"] @ Phi,
            "accelerometers": d["C_acc"] @ Phi,
            "voice_coils": Phi.T @ d["B_vc"],
            "proof_masses": Phi.T @ d["B_pm"]}


_PORT_AXES = {"x": 0, "y": 1, "theta": 2}


def bolted_assembly(M2: ArrayLike, D2: ArrayLike, K2: ArrayLike, interface: ArrayLike,
                    params: dict[str, Any] | None = None,
                    constrain: Sequence[str] = ("x", "y", "theta"),
                    gravity_stiffening: bool = True,
                    hanging_mass: float | None = None) -> dict[str, Any]:
    """Bolt a secondary M-D-K structure to the bottom-plate centre (5.5-5.6).

    The secondary structure (e.g. Str2) has ``n2`` DOFs; ``interface`` (3 x
    n2) maps them to the (x, y, theta) of its attachment point.  The joint
    enforces ``interface[a] q2 = bottom_centre_map[a] q`` for every axis
    ``a`` in ``constrain`` (all three: a bolt; dropping ``"theta"``: a
    hinge about the vertical, as in 5.6.1's discussion; the CFS platform
    does not tilt, so rotations about horizontal axes are locked by the
    model itself).  The constraint is eliminated exactly with an orthonormal
    null-space basis ``L`` of the constraint matrix:
    ``[q; q2] = L r``, ``M_r = L^T blkdiag(M, M2) L`` (and D, K alike).

    Parameters
    ----------
    M2, D2, K2 : array_like (n2, n2)
        Secondary structure's matrices (symmetric; K2 may be singular for
        free-free rigid-body modes).
    interface : array_like (3, n2)
    params : dict, optional
    constrain : sequence of {"x", "y", "theta"}
    gravity_stiffening : bool
        Add the secondary structure's weight to the tension of every bay
        (pendulum stiffening).  Default True (the hardware hangs, 3.4).
    hanging_mass : float, optional
        The mass (kg) whose weight hangs from the bottom plate.  Default:
        estimated as in the Notes (exact for a rigid secondary structure);
        give it explicitly for a flexible one (e.g. Str2's 1.48 kg).

    Returns
    -------
    dict
        ``M``, ``D``, ``K`` (reduced), ``L`` ((9+n2) x nr), and the maps
        ``B_vc``, ``B_pm``, ``B_bc``, ``C_acc``, ``C_bc`` expressed on the
        reduced coordinates, plus ``n2``.

    Notes
    -----
    With ``gravity_stiffening`` the hanging weight is taken as the mass
    that moves with a unit x translation of the interface, i.e.
    ``m2 = t^T M2 t`` with ``t`` the least-squares DOF vector realising a
    unit interface x displacement (exact for a rigid secondary structure).
    """
    d = build_mdk(params)
    M2 = as_finite_matrix(M2, name="M2")
    n2 = M2.shape[0]
    D2 = as_finite_matrix(D2, name="D2", shape=(n2, n2))
    K2 = as_finite_matrix(K2, name="K2", shape=(n2, n2))
    T2 = as_finite_matrix(interface, name="interface", shape=(3, n2))
    if M2.shape != (n2, n2):
        raise ValueError(f"M2 must be square, got shape {M2.shape}")
    for X, nm in ((M2, "M2"), (D2, "D2"), (K2, "K2")):
        if not np.allclose(X, X.T, rtol=1e-10, atol=1e-12 * max(1.0, np.max(np.abs(X)))):
            raise ValueError(f"{nm} must be symmetric")
    if np.min(np.linalg.eigvalsh(M2)) <= 0:
        raise ValueError("M2 must be positive definite")
    constrain = list(constrain)
    if not constrain or any(c not in _PORT_AXES for c in constrain) or len(set(constrain)) != len(constrain):
        raise ValueError(f"constrain must list distinct axes among 'x', 'y', 'theta', got {constrain!r}")
    rows = [_PORT_AXES[c] for c in constrain]
    K = d["K"]
    if hanging_mass is not None and (isinstance(hanging_mass, bool)
                                     or not isinstance(hanging_mass, (int, float, np.integer, np.floating))
                                     or not np.isfinite(hanging_mass) or hanging_mass < 0):
        raise ValueError(f"hanging_mass must be a finite non-negative number, got {hanging_mass!r}")
    if gravity_stiffening:
        if hanging_mass is None:
            t = np.linalg.lstsq(T2, np.array([1.0, 0.0, 0.0]), rcond=None)[0]
            hanging_mass = float(t @ M2 @ t)
        K = _stiffness_matrix(parameters_or_default(params), extra_hanging_mass=float(hanging_mass))
    G = np.hstack([d["C_bc"][rows], -T2[rows]])
    L = sla.null_space(G)
    M_all = sla.block_diag(d["M"], M2)
    D_all = sla.block_diag(d["D"], D2)
    K_all = sla.block_diag(K, K2)
    out = {"M": L.T @ M_all @ L, "D": L.T @ D_all @ L, "K": L.T @ K_all @ L, "L": L, "n2": n2}
    Z = np.zeros
    out["B_vc"] = L.T @ np.vstack([d["B_vc"], Z((n2, 3))])
    out["B_pm"] = L.T @ np.vstack([d["B_pm"], Z((n2, 3))])
    out["B_bc"] = L.T @ np.vstack([d["B_bc"], Z((n2, 3))])
    out["C_acc"] = np.hstack([d["C_acc"], Z((d["C_acc"].shape[0], n2))]) @ L
    out["C_bc"] = np.hstack([d["C_bc"], Z((3, n2))]) @ L
    for k in ("M", "D", "K"):
        out[k] = 0.5 * (out[k] + out[k].T)
    return out


def proof_mass_loop(params: dict[str, Any] | None = None) -> control.StateSpace:
    """State space of the three proof-mass local loops (eq. 3.14 / 5.2).

    Input: displacement commands ``d`` (m); output: reaction forces on the
    structure (N) along the actuator directions,
    ``F_j = m_p s^2 p1 p2 / ((s+p1)(s+p2)) d_j`` (diagonal, 6 states).

    Parameters
    ----------
    params : dict, optional
        Truth parameters (default ``data/cfs_truth.json``); uses
        ``params["proof_mass_loop"]``.

    Returns
    -------
    control.StateSpace
        3 inputs ``pm*_cmd``, 3 outputs ``pm*_force``, 6 states.

    Raises
    ------
    ValueError
        If ``moving_mass``, ``p1`` or ``p2`` is not positive.
    """
    params = parameters_or_default(params)
    pl = params["proof_mass_loop"]
    mp, p1, p2 = float(pl["moving_mass"]), float(pl["p1"]), float(pl["p2"])
    if not (mp > 0 and p1 > 0 and p2 > 0):
        raise ValueError("proof_mass_loop needs positive moving_mass, p1 and p2")
    a0, a1 = p1 * p2, p1 + p2
    Af = np.array([[0.0, 1.0], [-a0, -a1]])
    Bf = np.array([[0.0], [1.0]])
    Cf = mp * a0 * np.array([[-a0, -a1]])
    Df = np.array([[mp * a0]])
    n = len(params["proof_masses"])
    A = sla.block_diag(*([Af] * n))
    B = sla.block_diag(*([Bf] * n))
    C = sla.block_diag(*([Cf] * n))
    D = np.eye(n) * Df[0, 0]
    names = [pm["name"] for pm in params["proof_masses"]]
    return control.ss(A, B, C, D, inputs=[f"{nm}_cmd" for nm in names],
                      outputs=[f"{nm}_force" for nm in names], name="proof_mass_loops")


def butterworth_bank(n_channels: int, cutoff_hz: float = 100.0,
                     order: int = 4) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Block-diagonal bank of analog Butterworth low-passes (3.4.3).

    The anti-alias filter of the CFS accelerometer channels (4-pole, 100 Hz),
    in a balanced state-space form (unit DC gain per channel).

    Parameters
    ----------
    n_channels : int
        Number of identical channels.
    cutoff_hz : float
        Cut-off frequency, Hz.
    order : int
        Filter order.

    Returns
    -------
    A, B, C, D : numpy.ndarray
        Block-diagonal state-space matrices of the bank.
    """
    from scipy.signal import butter, zpk2ss
    a, b, c, d = zpk2ss(*butter(order, 2 * np.pi * cutoff_hz, analog=True, output="zpk"))
    # balance the companion form (coefficients up to wc^4 ~ 1e11)
    _, (sc, _) = sla.matrix_balance(a, permute=False, separate=True)
    a = a * (1.0 / sc)[:, None] * sc[None, :]
    b = b / sc[:, None]
    c = c * sc[None, :]
    wc = 2 * np.pi * cutoff_hz
    b, c = b * wc ** 2, c / wc ** 2
    A = sla.block_diag(*([a] * n_channels))
    B = sla.block_diag(*([b] * n_channels))
    C = sla.block_diag(*([c] * n_channels))
    D = np.eye(n_channels) * float(d[0, 0])
    return A, B, C, D


def _mdk_state_space(M, D, K, Bq, C_out, i_pm, params, proof_mass_input, antialias,
                     n_acc, inputs, outputs, name):
    """Second-order model -> StateSpace with acceleration outputs.

    States ``[q, q_dot]``; outputs ``C_out q_ddot``; the proof-mass inputs
    (columns ``i_pm`` of ``Bq``) are optionally put behind the local loop
    (eq. 3.14) and the first ``n_acc`` outputs behind the anti-alias filter.
    """
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A_s = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ D]])
    B_s = np.vstack([np.zeros((n, Bq.shape[1])), Minv @ Bq])
    C_s = C_out @ np.hstack([-Minv @ K, -Minv @ D])
    D_s = C_out @ Minv @ Bq
    A, B, C, Dm = A_s, B_s, C_s, D_s
    if proof_mass_input == "displacement":
        pml = proof_mass_loop(params)
        nf = pml.nstates
        pl_A, pl_B, pl_C, pl_D = (np.asarray(X) for X in (pml.A, pml.B, pml.C, pml.D))
        if antialias:
            # Physical coordinates of the local loops: the companion-form states of
            # proof_mass_loop are x = s / (p1 p2) (s = proof-mass displacement), so its
            # output row carries m_p (p1 p2)^2 ~ 4e6.  Fed through the anti-alias filter,
            # that coefficient makes ||A|| ~ 1e8 and every norm-wise stable evaluation
            # (Hessenberg FRF, expm) loses ~5 digits, differently on every BLAS kernel.
            # Scaling the states by p1 p2 (an exact similarity, the transfer function is
            # unchanged) gives ||A|| ~ 6e4, as the proof-mass model has.  Without the
            # filter the realisation is kept as it is (the committed data use it).
            a0 = float(params["proof_mass_loop"]["p1"]) * float(params["proof_mass_loop"]["p2"])
            pl_B, pl_C = pl_B * a0, pl_C / a0
        Bs_pm, Ds_pm = B_s[:, i_pm], D_s[:, i_pm]
        A = np.block([[A_s, Bs_pm @ pl_C], [np.zeros((nf, 2 * n)), pl_A]])
        B = np.vstack([B_s.copy(), np.zeros((nf, B_s.shape[1]))])
        B[:2 * n, i_pm] = Bs_pm @ pl_D
        B[2 * n:, i_pm] = pl_B
        C = np.hstack([C_s, Ds_pm @ pl_C])
        Dm = D_s.copy()
        Dm[:, i_pm] = Ds_pm @ pl_D
    if antialias:
        Af, Bf, Cf, Df = butterworth_bank(n_acc)
        nx, nfil = A.shape[0], Af.shape[0]
        A = np.block([[A, np.zeros((nx, nfil))], [Bf @ C[:n_acc], Af]])
        B = np.vstack([B, Bf @ Dm[:n_acc]])
        C_new = np.zeros((C.shape[0], nx + nfil))
        C_new[:n_acc, :nx] = Df @ C[:n_acc]
        C_new[:n_acc, nx:] = Cf
        C_new[n_acc:, :nx] = C[n_acc:]
        Dm = np.vstack([Df @ Dm[:n_acc], Dm[n_acc:]])
        C = C_new
    for M_, nm in ((A, "A"), (B, "B"), (C, "C"), (Dm, "D")):
        as_finite_matrix(M_, name=nm)
    return control.ss(A, B, C, Dm, inputs=inputs, outputs=outputs, name=name)


def cfs_truth(params: dict[str, Any] | None = None, mass_at_bottom_centre: float = 0.0,
              extra_ports: bool = False, inertia_at_bottom_centre: float | None = None,
              proof_mass_input: str = "displacement", antialias: bool = False,
              gravity_stiffening: bool = True) -> control.StateSpace:
    """StateSpace of the CFS truth.

    Parameters
    ----------
    params : dict, optional
        Tuned parameter dict (default: ``data/cfs_truth.json``).
    mass_at_bottom_centre : float
        Rigid mass (kg) at the bottom-plate centre (5.5.3: 0.953 kg).
    extra_ports : bool
        Append the bottom-centre ports: inputs ``Fx_bc``, ``Fy_bc`` (N),
        ``Mz_bc`` (N m); outputs ``ax_bc``, ``ay_bc`` (m/s^2), ``ath_bc``
        (rad/s^2).
    inertia_at_bottom_centre : float
        Polar inertia (kg m^2) of the added mass.
    proof_mass_input : {"displacement", "force"}
        ``"displacement"`` (default): inputs 4-6 are the proof-mass
        displacement commands (m) through the local loop (eq. 3.14);
        ``"force"``: they are the proof-mass reaction forces (N) directly.
    antialias : bool
        Put the 4-pole 100 Hz Butterworth of 3.4.3 on the six accelerometer
        outputs (not on the port outputs).
    gravity_stiffening : bool
        See :func:`build_mdk` (default True: the added mass's weight loads
        the bays; False: a pure mass modification).

    Returns
    -------
    control.StateSpace
        Inputs ``vc1..vc3`` (N, along the bay-1 diagonals), ``pm1..pm3`` (m or
        N), [``Fx_bc, Fy_bc, Mz_bc``]; outputs ``acc1..acc6`` (m/s^2),
        [``ax_bc, ay_bc, ath_bc``].  States: 9 displacements, 9 velocities,
        then 6 proof-mass-loop states (if displacement input; with
        ``antialias`` they are the proof-mass displacements ``s_j = G d_j``
        of eq. 3.14 and their rates, without it the same divided by
        ``p1 p2``), then 24 filter states (if antialias).
    """
    if proof_mass_input not in ("displacement", "force"):
        raise ValueError(f"proof_mass_input must be 'displacement' or 'force', got {proof_mass_input!r}")
    params = parameters_or_default(params)
    d = build_mdk(params, mass_at_bottom_centre, inertia_at_bottom_centre, gravity_stiffening)
    B_in = [d["B_vc"], d["B_pm"]] + ([d["B_bc"]] if extra_ports else [])
    C_out = np.vstack([d["C_acc"], d["C_bc"]]) if extra_ports else d["C_acc"]
    inputs = list(INPUT_NAMES) + (list(PORT_INPUT_NAMES) if extra_ports else [])
    outputs = list(OUTPUT_NAMES) + (list(PORT_OUTPUT_NAMES) if extra_ports else [])
    return _mdk_state_space(d["M"], d["D"], d["K"], np.hstack(B_in), C_out, slice(3, 6), params,
                            proof_mass_input, antialias, d["C_acc"].shape[0], inputs, outputs,
                            "cfs_truth")


def cfs_truth_with_structure(M2: ArrayLike, D2: ArrayLike, K2: ArrayLike, interface: ArrayLike,
                             B2: ArrayLike | None = None, C2: ArrayLike | None = None,
                             params: dict[str, Any] | None = None,
                             constrain: Sequence[str] = ("x", "y", "theta"),
                             proof_mass_input: str = "displacement", antialias: bool = False,
                             gravity_stiffening: bool = True,
                             input_names2: Sequence[str] | None = None,
                             output_names2: Sequence[str] | None = None,
                             hanging_mass: float | None = None) -> control.StateSpace:
    """StateSpace of the CFS with a secondary structure bolted on (5.5-5.6).

    Parameters
    ----------
    M2, D2, K2, interface, constrain, gravity_stiffening, hanging_mass
        See :func:`bolted_assembly`.
    B2 : array_like (n2, m2), optional
        Force inputs acting on the secondary structure's DOFs.
    C2 : array_like (p2, n2), optional
        Acceleration outputs of the secondary structure (rows act on its
        DOF accelerations, e.g. Str2's accelerometers).
    input_names2, output_names2 : sequence of str, optional

    Returns
    -------
    control.StateSpace
        Inputs ``vc1..vc3, pm1..pm3`` [+ B2 inputs]; outputs ``acc1..acc6``
        [+ C2 outputs].
    """
    if proof_mass_input not in ("displacement", "force"):
        raise ValueError(f"proof_mass_input must be 'displacement' or 'force', got {proof_mass_input!r}")
    params = parameters_or_default(params)
    a = bolted_assembly(M2, D2, K2, interface, params, constrain, gravity_stiffening, hanging_mass)
    n2, L = a["n2"], a["L"]
    B_in = [a["B_vc"], a["B_pm"]]
    C_out = [a["C_acc"]]
    inputs, outputs = list(INPUT_NAMES), list(OUTPUT_NAMES)
    if B2 is not None:
        B2 = as_finite_matrix(B2, name="B2")
        if B2.shape[0] != n2:
            raise ValueError(f"B2 has {B2.shape[0]} rows, the secondary structure has {n2} DOFs")
        B_in.append(L.T @ np.vstack([np.zeros((_NDOF, B2.shape[1])), B2]))
        inputs += list(input_names2) if input_names2 is not None else \
            [f"str2_u{k + 1}" for k in range(B2.shape[1])]
    if C2 is not None:
        C2 = as_finite_matrix(C2, name="C2")
        if C2.shape[1] != n2:
            raise ValueError(f"C2 has {C2.shape[1]} columns, the secondary structure has {n2} DOFs")
        C_out.append(np.hstack([np.zeros((C2.shape[0], _NDOF)), C2]) @ L)
        outputs += list(output_names2) if output_names2 is not None else \
            [f"str2_y{k + 1}" for k in range(C2.shape[0])]
    Bq, Cq = np.hstack(B_in), np.vstack(C_out)
    if len(inputs) != Bq.shape[1] or len(outputs) != Cq.shape[0]:
        raise ValueError("input_names2/output_names2 do not match the columns of B2 / rows of C2")
    return _mdk_state_space(a["M"], a["D"], a["K"], Bq, Cq, slice(3, 6), params,
                            proof_mass_input, antialias, a["C_acc"].shape[0], inputs, outputs,
                            "cfs_truth_with_structure")
