"""Truth simulator of the secondary structure "Str2" and of its test fixtures.

This module is the stand-in for the laboratory hardware of thesis sections
5.5-5.7: the small beam-like structure "Str2" (5.5.1), the fixtures it was
identified in (5.5.2-5.5.3: suspension wire, displacement-tracking voice-coil
exciter with LVDT, o-ring flexure or threaded-rod connector, modification
mass), an idealised fixture suggested by 5.7 ("Case 3"), and Str2 bolted to
the Caltech Flexible Structure (CFS) truth of :mod:`cfs_support.truth`
(5.5.4-5.6).  Like :mod:`cfs_support.truth` it is on the *truth* side of the
hard wall: estimation / identification / modification code must never import
it; it only sees simulated measurements (:func:`cfs_support.experiment.measure_frf`).

The errors that the thesis diagnoses (5.6-5.7) are *not* written into any
result: they come out of simulating these fixtures --

* Case 1: the soft o-ring flexure and the suspension wire leave pendulum
  modes that dominate the response, and the flexible mode is not seen
  (with nothing restraining the rotation of mass #1 it is a pendulum mode
  itself, 5.6.1);
* Case 2: the exciter is not rigidly grounded; the whole exciter/structure
  assembly has a mode near 28 rad/s in direction 2 (5.6.2), and the clamps
  give modes near 100 rad/s in direction 1 (Fig. 5.7);
* rotation about direction 2 at mass #1 is not sensed in Cases 1-2, so a
  prediction can only join by a hinge where the truth has a bolt (5.6.1);
* the Str2 accelerometers have cross-axis sensitivity (5.6.2) and sit off
  the vertical axis (they see the CFS twist, 5.6.2).

Coordinates, DOFs and sign conventions
--------------------------------------
Str2 hangs vertically: mass #1 on top (it carries the suspension wire, or is
bolted to the centre of the CFS bottom plate), mass #2 below, joined by two
thin aluminium strips.  ``z`` is up; direction 1 is the CFS ``x`` axis,
direction 2 the CFS ``y`` axis (the orientation in the combined test is an
assumption: Fig. 5.5 is not reproduced).  Nine DOFs (SI: m, rad)::

    0 u1    mass #1 c.g. translation, direction 1
    1 phi1  mass #1 rotation about direction 2 (= slope du/dz, about +y)
    2 v1    mass #1 c.g. translation, direction 2
    3 psi1  mass #1 rotation about direction 1 (= slope dv/dz, about -x)
    4 u2, 5 phi2, 6 v2, 7 psi2   the same for mass #2
    8 theta twist of the whole Str2 about the vertical axis

A point at offset ``(px, py, pz)`` from the c.g. of mass ``k`` moves by
``u_k + pz phi_k - py theta`` along direction 1 and ``v_k + pz psi_k +
px theta`` along direction 2 (small rotations).

Physical model of Str2 (5.5.1)
------------------------------
* Two steel blocks, 50.8 x 50.8 mm in plan and 34.5 mm high (0.699 kg each),
  rigid bodies with their own rotary inertias; two aluminium strips, 19 mm
  wide, side by side in direction 2 (centres at +-15.5 mm), free length
  0.311 m, so the overall length is 0.38 m (5.5.1: "about 0.38m").  The
  strips are thin along direction 1 and wide along direction 2, so they bend
  easily in direction 1 (one flexible mode) and are ~ (width/thickness)^2
  stiffer in direction 2 (no flexible mode in 5-40 rad/s, 5.5.1).
* The strips are Euler-Bernoulli beam elements (consistent mass) between
  the bottom face of mass #1 and the top face of mass #2, in both
  directions.  Note the topology: with mass #1 free to rotate, mass #2's
  lateral motion is a rigid rotation of the whole Str2 (no strip strain),
  so the "flexible mode" exists only while the rotation of mass #1 is
  restrained (clamp, bolt, stiff rod).  Hanging freely it becomes a
  pendulum mode - which is the thesis's own explanation of Case 1 (5.6.1:
  "the pendulum modes were constrained by the connection bolt ... The
  primary motion of Str2 then became flexible modes, which had not been
  detected").
* Strip thickness, tuned (:func:`tune_parameters`): 5.5.1's "about 12
  rad/sec when the structure hangs with the upper mass clamped" and 5.6's
  11.0 rad/s in the combined experiment cannot both hold for a structure
  *rigidly* bolted to this CFS truth: bolting it on raises the mode by ~6 %
  (its coupling with the CFS first bending pair, which it pushes down to
  ~4.6 rad/s).  The thickness (1.51 mm) is set, with a rigid bolt, so that
  both are missed by the same ratio (7.4 %): clamped 11.15 rad/s, rigidly
  bolted 11.84 rad/s.
* Bolted joint (issue 14): the bolt is compliant, a rotational spring (and
  dashpot, loss factor 0.02) on each tilt of mass #1 to the non-tilting
  plate, calibrated (:func:`calibrate_fixtures`, target
  ``str2.bolted.flexible_mode``) to the combined experiment's 11.0 rad/s.
  The calibrated joint is soft (~34 N m/rad; a bolt through a 6.4 mm plate
  would be of order 1e4): it is what the 12 (clamped) and 11.0 (bolted)
  figures demand together, and it adds a joined mode of Str2 rocking in
  direction 2 on the joint (~20.6 rad/s) that the thesis's combined data
  do not report.  ``bolt.rotational_stiffness = None`` restores the rigid
  bolt (the limit of the compliant one, tested).
* The two accelerometers (10 g each, 5.5.2) and the strip-clamp screws are
  lumped into the blocks; the screws close the mass budget to the thesis's
  1.48 kg (5.5.1).
* Gravity: Str2 always hangs from the top face of mass #1 (wire, bolt or
  suspension).  The geometric (load) stiffness is included: the strips carry
  the weight below them (beam geometric stiffness, constant tension), and
  every rigid body gets ``F dz`` on its rotation for each vertical load
  ``F`` (upward positive) applied at a point at height ``dz`` above its c.g.
  (the weight carried at mass #1's top face, the strips' pull at the faces).
  These terms make a freely hanging Str2 a compound pendulum and raise the
  clamped flexible mode.  A modification mass also adds its weight
  (``modification_gravity=True``), as it did on the hardware; the pure-mass
  LFT of Chapter 4 does not contain that stiffening.
* Twist about the vertical is one rigid DOF (the torsion of the strip pair
  is not modelled); it matters only through the polar inertia that the bolt
  adds to the CFS and through the accelerometers' offsets.
* Damping: stiffness-proportional damping of each strip element (a property
  of the strips, kept in every configuration), with the coefficient set so
  the clamped flexible mode of each direction has 1.0 % of critical damping
  (the thesis gives no Str2 damping values).  Rigid-body motion is damped
  only by light air drag on the blocks (``air_damping``, ~0.2 % on the
  pendulum modes).

Fixtures (5.5.2-5.5.3, 5.7)
---------------------------
See :func:`str2_case_truth`.  Case 1: wire at mass #1 (1.5 m), exciter at
mass #2 through an o-ring-stock flexure, exciter rigidly clamped to the
table, 0.614 kg modification mass at mass #1.  Case 2: wire at mass #1
(1.2 m; "the length of the suspension wire had to be changed"), exciter at
mass #1 through a steel threaded rod (axially stiff, restrains the rotation
of mass #1), exciter *not* rigidly grounded (base mass on compliant clamps),
modification mass at mass #2.  Case 3 (ideal, after 5.7): exciter rigidly
grounded with a load cell, i.e. a measured force (and torque) input at the
top face of mass #1 where the bolt will be, translation *and rotation*
sensed there, no wire: a soft suspension (rate ``suspension_rate``) carries
the weight without pendulum stiffness of its own.  Data acquisition (5.5.1):
4-pole 100 Hz Butterworth on the sensor channels and a 4-pole 20 Hz
smoothing filter on the exciter command (both cancel in ``acc / lvdt``).

The 5.6.1 text says Case 1 was excited "at mass #1"; 5.5.2 says Case 1 used
"excitations at mass #2" and 5.5.3 puts Case 1's modification mass at mass #1
("the actuator and the attachment locations were different").  We follow
5.5.2-5.5.3: Case 1 is excited at mass #2; ``exciter_at=1`` gives the 5.6.1
reading (both are computed in Chapter 5b; errata ``case-1-excitation``).

Two fixture variants of Cases 1-2 (``fixture``, :func:`case_spec`):

* ``"today"`` (default, ``cases``): the book's idealised fixtures above.
* ``"thesis"`` (``thesis_fixtures``): the fixtures as the thesis ran them,
  calibrated with :mod:`cfs_support.truth.calibration` to its measured
  fixture modes (Table 5.5's Str2 rows; :data:`FIXTURE_CALIBRATION`), never
  to a 5.6 outcome.  Case 1: the suspension and the flexure put the very low
  modes at Table 5.5's 0.113 / 0.085 rad/s, below the 0.1 Hz (0.63 rad/s)
  chirp start; that takes an effective wire of ~1.4 km and a ~0.008 N/m
  flexure - no laboratory wire, so those thesis figures are best read as
  what its fit put below its data, and the variant reproduces the fact that
  the suspension is not seen in band.  Case 2: the threaded rod's coupling
  to the push rod is axially compliant (~2.6e3 N/m) and 30 g of rod and
  nuts move with mass #1, so mass #1 rides on the rod inside the band
  (~54 rad/s in direction 1) instead of being held kinematically.

What the simulation gives (default parameters; Table 5.5/5.6 in brackets)
-------------------------------------------------------------------------
* Bolted to the CFS (rigid bolt, the committed choice): first bending pair
  4.58, 4.68 rad/s ("about 4.7", 5.6); Str2 flexible mode 11.84 rad/s
  (thesis 11.0: target missed, reported), nothing at 15-31 rad/s.  A
  compliant joint calibrated to 11.0 comes out at 34 N m/rad (a bolt through
  a plate is ~1e4) and adds Str2 rocking on the joint at 20.6 rad/s, which
  the thesis's combined data do not show; so it is an option, not the twin.
  Hinged instead: pair at 4.15, 4.16, two pendulum modes of Str2 under the
  plate at 6.52, 6.55, no flexible mode.
* Case 1 (both directions alike): pendulum modes 3.65 and 8.83 rad/s
  [8.347, 8.347]; with 0.614 kg at mass #1: 3.36, 7.98 [6.600, 6.935]; no
  mode near 11-12 rad/s (the flexible mode needs the rotation restraint).
* Case 2, direction 1: flexible mode 11.08 rad/s [10.637], exciter clamps
  100 rad/s [105.0]; with 0.614 kg at mass #2: 9.08 [8.969].  Direction 2:
  exciter/structure assembly 28.0 rad/s [29.71], Str2 rocking on the rod's
  bending stiffness 90.5 rad/s [110.9]; modified: 24.9 [22.17].
* Case 3: pendulum-free except Str2's own gravity rocking (7.95 rad/s,
  the hanging rigid body's rotation; the bolt clamps it), suspension modes
  near 0.1 rad/s, below the chirp band.  Joining the exact Case-3 model to
  the CFS ports by the bolt's five constraints reproduces the bolted truth
  (tested to ~1e-3), and by the translations and twist only, the hinged one.

Every number lives in :func:`default_parameters` / ``data/str2_truth.json``
with a note.  SI units, frequencies in rad/s.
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
from scipy.optimize import brentq

import control

from ..validation import as_frequency_grid
from . import cfs
from .parameters import DATA_DIR, load_parameter_file, resolve_parameters, save_parameter_file

__all__ = [
    "DOF_NAMES",
    "CASES",
    "default_parameters",
    "tune_parameters",
    "FIXTURE_CALIBRATION",
    "calibrate_fixtures",
    "load_parameters",
    "save_parameters",
    "mass_budget",
    "str2_mdk",
    "clamped_modes",
    "bolt_rotational_stiffness",
    "str2_bolted_mdk",
    "str2_bolted_to_cfs",
    "str2_case_truth",
    "FIXTURES",
    "case_spec",
    "case_description",
    "case_modes",
    "bolted_flexible_mode",
    "top_face_map",
    "sensor_rows",
    "scaled_strips",
    "varied_parameters",
    "measure_case_frf",
    "measure_bolted_frf",
    "damped_modes",
    "frequency_response",
]

DOF_NAMES = ("u1", "phi1", "v1", "psi1", "u2", "phi2", "v2", "psi2", "theta")
_N = 9
# translation and rotation DOF of mass k (1, 2) in direction d (1, 2)
_T = {(1, 1): 0, (1, 2): 2, (2, 1): 4, (2, 2): 6}
_R = {(1, 1): 1, (1, 2): 3, (2, 1): 5, (2, 2): 7}
_TH = 8
#: Known fixture cases (1, 2: thesis 5.5.2-5.5.3; 3: ideal fixture after 5.7).
CASES = (1, 2, 3)

_DATA_FILE = DATA_DIR / "str2_truth.json"
_TARGET_ZETA = 0.010        # assumption (no Str2 damping in the thesis)


# ----------------------------------------------------------------------------
# parameters
# ----------------------------------------------------------------------------
def default_parameters() -> dict[str, Any]:
    """Physical parameters of Str2 and its fixtures, before tuning.

    Returns a JSON-serialisable dict; every entry has a ``note``.  The strip
    thickness and the strip damping coefficients are ``None`` until
    :func:`tune_parameters` fills them in.
    """
    rho_steel, rho_al = 7850.0, 2700.0
    a_blk, h_blk = 0.0508, 0.0345
    m_blk = rho_steel * a_blk * a_blk * h_blk
    length = 0.38
    L_free = length - 2 * h_blk
    acc_mass = 0.010
    s_acc = a_blk / 2 + 0.008           # accelerometer centre from the block's axis
    p = {
        "description": "Str2 secondary structure and its test fixtures (thesis 5.5-5.7)",
        "version": 1,
        "gravity": 9.80665,
        "total_mass_target": 1.48,
        "length_target": length,
        "blocks": [
            {"name": "mass1", "mass": m_blk, "side": a_blk, "height": h_blk,
             "note": "steel block 50.8 x 50.8 x 34.5 mm, rho 7850 kg/m^3 (assumed dimensions)"},
            {"name": "mass2", "mass": m_blk, "side": a_blk, "height": h_blk,
             "note": "steel block 50.8 x 50.8 x 34.5 mm, rho 7850 kg/m^3 (assumed dimensions)"},
        ],
        "strips": {
            "count": 2, "width": 0.019, "thickness": None, "free_length": L_free,
            "y_offset": 0.0155, "density": rho_al, "E": 69.0e9, "G": 26.0e9,
            "zeta_clamped_dir1": _TARGET_ZETA, "zeta_clamped_dir2": _TARGET_ZETA,
            "beta_dir1": None, "beta_dir2": None,
            "note": "two thin Al strips side by side in direction 2; thickness along direction 1 "
                    "tuned by the rule under 'tuning'; "
                    "stiffness-proportional damping beta*K_strip per direction, beta set for "
                    "1 % damping of the clamped mode (assumption)",
        },
        "accelerometers": [
            {"name": "acc1", "on_mass": 1, "mass": acc_mass,
             "offset_dir1_sensing": [0.0, s_acc, 0.0], "offset_dir2_sensing": [s_acc, 0.0, 0.0],
             "cross_axis": 0.03,
             "note": "NOVA NAS-002G (5.5.1), 10 g (5.5.2), on a side face at c.g. height, "
                     "re-oriented along the direction under test; cross-axis sensitivity 3 % "
                     "to the other horizontal direction (assumed, typical of the type)"},
            {"name": "acc2", "on_mass": 2, "mass": acc_mass,
             "offset_dir1_sensing": [0.0, s_acc, 0.0], "offset_dir2_sensing": [s_acc, 0.0, 0.0],
             "cross_axis": 0.04,
             "note": "as acc1; cross-axis sensitivity 4 % (assumed)"},
        ],
        "air_damping": {"value": 0.02,
                        "note": "viscous air drag on each block's translations (N s/m), "
                                "~0.2 % on the pendulum modes (assumption)"},
        "tuning": {"clamped_target": 12.0, "bolted_target": 11.0,
                   "note": "strip thickness: log(w_clamped/12) + log(w_bolted/11) = 0 - the "
                           "clamped (5.5.1, 'about 12') and the bolted-to-CFS (5.6, 11.0) "
                           "figures cannot both hold: bolting onto the CFS pushes the mode up "
                           "by ~6 % (coupling with the CFS first bending pair), so both are "
                           "missed by the same ratio (7.4 %: clamped 11.15, bolted 11.84 rad/s)"},
        "fasteners": {"mass": None,
                      "note": "strip clamp plates and screws, half on each block; closes the "
                              "budget to 1.48 kg (5.5.1)"},
        "wire": {
            "diameter": 0.0005, "G": 79.0e9, "damping": 0.02,
            "torsion_damping": 2.0e-5,
            "note": "steel suspension wire at the top face of mass #1 (5.5.2); horizontal "
                    "stiffness T/L, torsional stiffness G J/L; light air/attachment damping "
                    "(N s/m, N m s/rad)",
        },
        "exciter": {
            "moving_mass": 0.05, "suspension_stiffness": 150.0, "friction_damping": 3.0,
            "controller": {"kp": 30000.0, "w_i": 10.0, "w_z": 100.0, "w_p": 1500.0},
            "note": "voice-coil exciter (5.5.2): coil/push-rod mass, spider stiffness, friction "
                    "modelled as viscous; LVDT measures push-rod displacement relative to the "
                    "exciter body; displacement-tracking loop (loop-shaping [DFT]) "
                    "C(s) = kp (1 + w_i/s)(1 + s/w_z)/(1 + s/w_p): integral action against "
                    "friction, lead around a 300 rad/s crossover for a ~1 kg load (tracking over the "
                    "0.1-15 Hz chirp band)",
        },
        "daq": {
            "antialias_order": 4, "antialias_cutoff_hz": 100.0,
            "command_filter_order": 4, "command_filter_cutoff_hz": 20.0,
            "note": "5.5.1: every sensor signal (both accelerometers and, assumed, the LVDT) goes "
                    "through a 4-pole 100 Hz Butterworth before the A/D; the exciter command "
                    "passes a 4-pole 20 Hz Butterworth (D/A smoothing / reference prefilter of "
                    "the local loop, assumed).  Without them the 200 Hz zero-order hold drives "
                    "the stiff displacement loop with a staircase whose images alias back into "
                    "the accelerations.  Both cancel in acc/LVDT (same filter on all channels)"},
        "connectors": {
            "o_ring_flexure": {
                "axial_stiffness": 10.0, "axial_damping": 0.12,
                "note": "0.066 cm (0.026 in) o-ring-stock strand (5.5.2), ~50 mm long, "
                        "E ~ 1.5 MPa: EA/L ~ 10 N/m, loss ~ 0.1 near 8 rad/s; no bending or lateral "
                        "stiffness ('flexures were used so that pendulum modes would be minimally "
                        "affected')"},
            "threaded_rod": {
                "axial_stiffness": 1.0e7, "axial_damping": 50.0,
                "rotational_stiffness": 965.0, "rotational_damping": 0.02,
                "lateral_stiffness": 4.6e6, "lateral_damping": 50.0,
                "torsional_stiffness": 190.0, "torsional_damping": 0.005,
                "twist_stiffness": 965.0, "twist_damping": 0.02,
                "note": "steel 1/4-20 threaded rod (4.98 mm minor diameter), 25 mm free length, "
                        "nutted to the push rod: axial EA/L with thread compliance ~ 1e7 N/m; "
                        "bending 4EI/L ~ 965 N m/rad on the rotation of the mass about the normal "
                        "axis ('significantly constrained this direction', 5.6.2); lateral "
                        "12EI/L^3 ~ 4.6e6 N/m; torsion GJ/L ~ 190 N m/rad on the rotation about the rod "
                        "axis; bending in the horizontal plane 4EI/L on the twist; all to the "
                        "push rod, taken as ground for rotations; rod translation-rotation "
                        "coupling neglected"},
            "o_ring_flexure_thesis": {
                "axial_stiffness": 0.005, "axial_damping": 6.0e-5,
                "note": "Case 1 of the thesis (5.5.2): the o-ring flexure 'so that pendulum modes would "
                        "be minimally affected'; axial stiffness calibrated with the suspension (see "
                        "thesis_fixtures); damping with the same loss as o_ring_flexure"},
            "threaded_rod_thesis": {
                "axial_stiffness": 3000.0, "axial_damping": 1.0, "mass": 0.03,
                "rotational_stiffness": 965.0, "rotational_damping": 0.02,
                "lateral_stiffness": 4.6e6, "lateral_damping": 50.0,
                "torsional_stiffness": 190.0, "torsional_damping": 0.005,
                "twist_stiffness": 965.0, "twist_damping": 0.02,
                "note": "Case 2 of the thesis (5.5.2): the threaded rod as threaded_rod, but the axial "
                        "path from the push rod to mass #1 (nuts, thread, coupling and the coil's "
                        "guidance) is compliant, calibrated to Table 5.5's Case-2 rows; 30 g of rod, "
                        "nuts and coupling move with mass #1 (assumed)"},
        },
        "cases": {
            "1": {"wire_length": 1.5, "exciter_at": 2, "connector": "o_ring_flexure",
                  "modification_at": 1, "base": None,
                  "note": "5.5.2: o-ring flexure, excitation at mass #2 (5.6.1's 'mass #1' "
                          "contradicts 5.5.2-5.5.3); 5.5.3: 0.614 kg at mass #1; exciter clamped "
                          "rigidly to the laboratory table (5.5.1)"},
            "2": {"wire_length": 1.2, "exciter_at": 1, "connector": "threaded_rod",
                  "modification_at": 2,
                  "base": {"mass": 1.5,
                           "target_frequency": {"1": 100.0, "2": 28.0}, "zeta": 0.03,
                           "stiffness": {"1": None, "2": None}},
                  "note": "5.5.2: steel threaded rod at mass #1; 5.5.3: 0.614 kg at mass #2; "
                          "5.6.2: the exciter was not rigidly grounded -> the exciter body "
                          "(1.5 kg with bracket) sits on compliant clamps; their stiffness per "
                          "test direction is tuned so that the closed-loop fixture mode with the "
                          "most exciter-body energy is at 28 rad/s in direction 2 (5.6.2) and "
                          "100 rad/s in direction 1 ('modes at around 100 rad/sec are due to the "
                          "clamps', Fig. 5.7); clamp damping 3 %"},
            "3": {"wire_length": None, "exciter_at": 1, "connector": "load_cell",
                  "modification_at": 2, "base": None,
                  "suspension_rate": 0.01, "suspension_damping": 0.002,
                  "suspension_torsion_rate": 2.0e-5, "suspension_torsion_damping": 2.0e-6,
                  "note": "ideal fixture after 5.7: rigidly grounded exciter through a load "
                          "cell (measured force input) and a torque port at the top face of "
                          "mass #1 (the bolt location); translation and rotation sensed there; "
                          "the weight is carried by an ideal soft suspension at the same point "
                          "(horizontal rate 0.01 N/m, no pendulum length; modes near 0.1 rad/s, "
                          "far below the band), so only Str2's own gravity terms remain"},
        },
        "bolt": {
            "rotational_stiffness": None, "loss_factor": 0.02, "loss_reference_frequency": 11.0,
            "note": "compliance of the bolted joint of mass #1 to the CFS bottom plate (5.5.4, issue 14); "
                    "None = rigid bolt, the committed choice (a joint calibrated to 11.0 rad/s comes out ~300x "
                    "softer than a bolt and adds a 20.6 rad/s mode the thesis's combined data do not show): "
                    "a rotational spring on each tilt of mass #1 to the (non-tilting) plate, calibrated "
                    "(calibration.fit) to the combined structure's measured Str2 mode, 11.0 rad/s (5.6, "
                    "target str2.bolted.flexible_mode); None = rigid bolt.  Joint damping: loss factor "
                    "0.02 at 11 rad/s (assumption; the thesis gives no Str2 or joint damping)"},
        "thesis_fixtures": {
            "1": {"wire_length": 1000.0, "connector": "o_ring_flexure_thesis",
                  "note": "Case 1 as the thesis ran it: the suspension and the flexure calibrated "
                          "(calibration.fit) to Table 5.5's Case-1 low modes 0.113 / 0.085 rad/s, below "
                          "the 0.1 Hz (0.63 rad/s) start of the chirp; see case_spec"},
            "2": {"connector": "threaded_rod_thesis",
                  "note": "Case 2 as the thesis ran it: the threaded rod with the compliance of its "
                          "coupling to the push rod and its own mass, calibrated to Table 5.5's Case-2 "
                          "rows (the flexible mode and the direction-2 assembly mode, unmodified and "
                          "with 0.614 kg at mass #2)"},
        },
        "modification_mass": 0.614,
        "modification_mass_note": "5.5.3: 0.614 kg (1.35 lb) attached at mass #1 (Case 1) or "
                                  "mass #2 (Case 2), rigid, at the block's c.g. (translations "
                                  "only; its own rotary inertia is neglected)",
        "notes": [
            "SI units (kg, m, s, N, rad); frequencies rad/s.",
            "Direction 1 = CFS x, direction 2 = CFS y in the combined test (assumption).",
            "DOFs: " + ", ".join(DOF_NAMES) + "; phi = du/dz (about +y), psi = dv/dz (about -x).",
            "Str2 always hangs from the top face of mass #1; gravity load stiffness included.",
            "The bolt to the CFS clamps both rotations of mass #1 (the CFS platform does not tilt) "
            "and ties x, y and the twist; a hinge leaves the rotations free.",
        ],
    }
    return p


def _strip_mass(p):
    s = p["strips"]
    return s["count"] * s["density"] * s["width"] * s["thickness"] * s["free_length"]


def _close_budget(p, check=True):
    """Set the fastener mass so the total is ``total_mass_target``."""
    m = sum(b["mass"] for b in p["blocks"]) + _strip_mass(p) + \
        sum(a["mass"] for a in p["accelerometers"])
    fm = p["total_mass_target"] - m
    if check and fm < 0:
        raise ValueError(f"Str2 components weigh {m:.4f} kg, more than the "
                         f"{p['total_mass_target']} kg target")
    p["fasteners"]["mass"] = fm


def tune_parameters(params: dict[str, Any] | None = None, cfs_params: dict[str, Any] | None = None) -> dict[str, Any]:
    """Tune the strip thickness, the strip damping and Case 2's clamp stiffnesses.

    1. Strip thickness (:func:`scipy.optimize.brentq`): the direction-1
       flexible mode with mass #1 clamped (``w_c``) and bolted to the CFS
       (``w_b``) satisfy ``log(w_c / 12) + log(w_b / 11) = 0`` (5.5.1's
       "about 12 rad/sec" clamped, 5.6's 11.0 rad/s in the combined
       experiment; the bolt on the CFS raises the mode by ~6 %, so the two
       figures are missed by the same ratio).  The fastener mass then closes
       the budget to 1.48 kg.
    2. Stiffness-proportional strip damping: 1 % on the clamped modes.
    3. Case 2's exciter clamp stiffness per direction: the closed-loop
       fixture mode with the most exciter-body energy at 100 rad/s
       (direction 1) and 28 rad/s (direction 2).
    4. :func:`calibrate_fixtures`: the thesis's fixtures and the bolt's
       compliance, fitted with :func:`cfs_support.truth.calibration.fit` to
       the declared targets (``data/calibration_targets.yaml``).

    Steps 1-3 use a rigid bolt and the book's ("today") fixtures, so they
    are unchanged by step 4.

    Returns
    -------
    dict
        A tuned copy of ``params`` (default :func:`default_parameters`).
    """
    p = copy.deepcopy(default_parameters() if params is None else params)
    bolt_k = (p.get("bolt") or {}).get("rotational_stiffness")
    if "bolt" in p:
        p["bolt"]["rotational_stiffness"] = None          # steps 1-3 with the rigid bolt
    s = p["strips"]
    s["beta_dir1"] = s["beta_dir2"] = 0.0
    tg = p["tuning"]
    base = p["cases"]["2"]["base"]
    for dd in ("1", "2"):
        base["stiffness"][dd] = 1.0        # placeholder, tuned below

    def f(t):
        s["thickness"] = t
        _close_budget(p, check=False)
        wc = clamped_modes(p, damped=False)["dir1"][0]
        wb = bolted_flexible_mode(p, cfs_params, damped=False)
        return math.log(wc / tg["clamped_target"]) + math.log(wb / tg["bolted_target"])

    s["thickness"] = brentq(f, 1.0e-3, 2.5e-3, xtol=1e-12)
    _close_budget(p)
    w = clamped_modes(p, damped=False)
    for key, d in (("beta_dir1", 1), ("beta_dir2", 2)):
        target = s[f"zeta_clamped_dir{d}"]

        def g(beta, key=key, d=d, target=target):
            s[key] = beta
            return clamped_modes(p, damped=True)[f"zeta_dir{d}"][0] - target
        s[key] = brentq(g, 1e-9, 20 * target / w[f"dir{d}"][0], xtol=1e-14)
    for dd in (1, 2):
        wt = float(base["target_frequency"][str(dd)])
        d0 = str2_mdk(p)
        m_str = sum(d0["masses"]) if dd == 2 else d0["masses"][0]
        k0 = wt ** 2 * (base["mass"] + p["exciter"]["moving_mass"] + m_str)
        kb = brentq(lambda k, dd=dd, wt=wt: _base_mode(p, dd, k) - wt, 0.2 * k0, 3.0 * k0, xtol=1e-6)
        if abs(_base_mode(p, dd, kb) / wt - 1.0) > 1e-4:
            raise ValueError(f"Case 2 clamp tuning failed in direction {dd}: the exciter-body "
                             f"mode jumps across {wt} rad/s")
        base["stiffness"][str(dd)] = kb
    if "bolt" in p:
        p["bolt"]["rotational_stiffness"] = bolt_k
    if "thesis_fixtures" in p:
        p = calibrate_fixtures(p, cfs_params)[0]
    return p


#: What :func:`calibrate_fixtures` fits: parameter paths -> the declared targets that set them.
FIXTURE_CALIBRATION = (
    (("str2:bolt.rotational_stiffness",), ("str2.bolted.flexible_mode",)),
    (("str2:thesis_fixtures.1.wire_length", "str2:connectors.o_ring_flexure_thesis.axial_stiffness"),
     ("str2.table_5_5.case1.low_d1", "str2.table_5_5.case1.low_d2", "str2.table_5_5.case1.pendulum",
      "str2.table_5_5.case1.pendulum_modified")),
    (("str2:connectors.threaded_rod_thesis.axial_stiffness",
      "str2:connectors.threaded_rod_thesis.rotational_stiffness"),
     ("str2.table_5_5.case2.d1.flexible", "str2.table_5_5.case2.d1.flexible_modified", "str2.table_5_5.case2.d1.clamps",
      "str2.table_5_5.case2.d2.assembly", "str2.table_5_5.case2.d2.assembly_modified",
      "str2.table_5_5.case2.d2.rocking")),
)


def calibrate_fixtures(params: dict[str, Any] | None = None, cfs_params: dict[str, Any] | None = None,
                       targets: Any = None) -> tuple[dict[str, Any], list[Any]]:
    """Calibrate the bolt's compliance and the thesis's fixtures to declared targets.

    Each group of :data:`FIXTURE_CALIBRATION` is fitted in turn with
    :func:`cfs_support.truth.calibration.fit` (least squares in the
    targets' tolerances), starting from the values in ``params``:

    * the bolt's rotational stiffness to the combined structure's measured
      Str2 mode (11.0 rad/s, 5.6);
    * Case 1 as the thesis ran it (wire length and flexure stiffness) to the
      two very low Case-1 modes of Table 5.5 (0.113 and 0.085 rad/s);
    * Case 2 as the thesis ran it (the axial compliance of the rod's
      coupling and the rod's bending restraint) to every Case-2 row of
      Table 5.5 (flexible, clamp, assembly and rocking modes, with and
      without the 0.614 kg at mass #2).

    Only fixture facts are targets; no 5.6 outcome is (``load_targets``
    refuses one).  A group whose parameter is declared absent (``None``) is
    skipped: the committed Str2 has a rigid bolt (see ``bolt`` in
    :func:`default_parameters`), so its joint is not fitted.

    Parameters
    ----------
    params : dict, optional
        Str2 parameters with ``bolt`` and ``thesis_fixtures`` entries
        (default: the committed file).
    cfs_params : dict, optional
        CFS truth parameters (default: the committed file).
    targets : cfs_support.truth.calibration.TargetSet, optional
        Declared targets (default ``data/calibration_targets.yaml``).

    Returns
    -------
    (dict, list of CalibrationFit)
        The calibrated copy of the parameters and each group's fit (its
        ``converged``, ``message`` and residuals are for the report).
    """
    from . import calibration as cal
    p = copy.deepcopy(_resolve(params))
    ts = cal.load_targets() if targets is None else targets
    fits = []
    for names, ids in FIXTURE_CALIBRATION:
        if any(cal.get_parameter(p, n.split(":", 1)[1]) is None for n in names):
            continue      # a parameter declared absent (``bolt.rotational_stiffness = None``: rigid bolt)
        f = cal.fit(list(names), ts, ids=list(ids), cfs_params=cfs_params, str2_params=p)
        p = f.str2_params
        fits.append(f)
    return p, fits


def scaled_strips(params: dict[str, Any] | None = None, thickness_factor: float = 1.0) -> dict[str, Any]:
    """Str2 parameters with the strip thickness scaled, for sensitivity studies.

    The direction-1 bending stiffness of the strips goes as the thickness
    cubed, so the flexible mode moves roughly as ``thickness_factor**1.5``
    (e.g. to put the bolted mode at the thesis's 11.0 rad/s instead of the
    tuned compromise, see ``tuning`` in :func:`default_parameters`).  The
    fastener mass is re-closed so the total stays 1.48 kg; the strip damping
    coefficients are kept.

    Parameters
    ----------
    params : dict, optional
        Tuned parameters (default: the committed ``data/str2_truth.json``).
    thickness_factor : float
        Positive factor on the strip thickness.

    Returns
    -------
    dict
        A modified deep copy.
    """
    if not (np.isfinite(thickness_factor) and thickness_factor > 0):
        raise ValueError(f"thickness_factor must be a positive number, got {thickness_factor!r}")
    p = copy.deepcopy(_resolve(params))
    p["strips"]["thickness"] = float(p["strips"]["thickness"]) * float(thickness_factor)
    _close_budget(p)
    return p


def varied_parameters(params: dict[str, Any] | None = None, thickness_factor: float = 1.0,
                      damping_factor: float = 1.0, mass_factor: float = 1.0) -> dict[str, Any]:
    """Str2 parameters varied for a docking study (the Chapter 7 map, issue 14).

    Stiffness by the strip thickness (:func:`scaled_strips`), damping by a
    factor on both strip damping coefficients (``beta_dir1``, ``beta_dir2``),
    mass by a factor on the two blocks; the fasteners keep their mass, so
    the total mass target moves with the blocks.

    Parameters
    ----------
    params : dict, optional
        Tuned parameters (default: the committed ``data/str2_truth.json``).
    thickness_factor, damping_factor, mass_factor : float
        Positive factors (1 = the committed Str2).

    Returns
    -------
    dict
        A modified deep copy.
    """
    for v, name in ((thickness_factor, "thickness_factor"), (damping_factor, "damping_factor"),
                    (mass_factor, "mass_factor")):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) \
                or not np.isfinite(v) or v <= 0:
            raise ValueError(f"{name} must be a positive number, got {v!r}")
    p = copy.deepcopy(_resolve(params))
    for blk in p["blocks"]:
        p["total_mass_target"] += (mass_factor - 1.0) * blk["mass"]
        blk["mass"] *= mass_factor
    for key in ("beta_dir1", "beta_dir2"):
        p["strips"][key] *= damping_factor
    return scaled_strips(p, thickness_factor=thickness_factor)


def bolted_flexible_mode(params: dict[str, Any] | None = None, cfs_params: dict[str, Any] | None = None,
                         damped: bool = True) -> tuple[float, float] | float:
    """Str2's direction-1 flexible mode with Str2 bolted to the CFS.

    The mode below 60 rad/s of the bolted assembly (:func:`str2_bolted_mdk`)
    with the largest fraction of its kinetic energy in mass #2's direction-1
    translation.

    Parameters
    ----------
    params : dict, optional
        Str2 parameters (default ``data/str2_truth.json``).
    cfs_params : dict, optional
        CFS truth parameters (default ``data/cfs_truth.json``).
    damped : bool
        Return ``(omega, zeta)`` from the damped eigenvalues (default) or the
        undamped frequency only.

    Returns
    -------
    (float, float) or float
        ``(omega, zeta)`` (rad/s, fraction of critical) if ``damped``, else
        the undamped ``omega`` (rad/s).
    """
    p = _resolve(params)
    a = str2_bolted_mdk(p, cfs_params)
    M, D, K, L = a["M"], a["D"], a["K"], a["L"]
    keep = a["keep"]
    n_cfs = L.shape[0] - len(keep)
    sel = [n_cfs + keep.index(_T[2, 1])]      # mass #2 translation, direction 1
    Mfull = a["M_full"]
    if not damped:
        w2, Phi = sla.eigh(K, M)
        Q = L @ Phi
        e = np.array([np.real(Q[sel, i] @ (Mfull[np.ix_(sel, sel)] @ Q[sel, i])) /
                      np.real(Q[:, i] @ (Mfull @ Q[:, i])) for i in range(len(w2))])
        e[np.sqrt(np.abs(w2)) > 60.0] = -1.0
        return float(np.sqrt(w2[int(np.argmax(e))]))
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    lam, V = np.linalg.eig(A)
    sel_l = lam.imag > 0
    lam, V = lam[sel_l], V[:n, sel_l]
    Q = L @ V
    frac = np.array([np.real(np.conj(Q[sel, i]) @ (Mfull[np.ix_(sel, sel)] @ Q[sel, i])) /
                     np.real(np.conj(Q[:, i]) @ (Mfull @ Q[:, i])) for i in range(V.shape[1])])
    frac[np.abs(lam) > 60.0] = -1.0
    k = int(np.argmax(frac))
    return float(abs(lam[k])), float(-lam[k].real / abs(lam[k]))


def save_parameters(params: dict[str, Any], path: str | Path | None = None) -> Path:
    """Write the Str2 parameters as pretty JSON.

    Parameters
    ----------
    params : dict
        Parameters (e.g. from :func:`tune_parameters`).
    path : str or pathlib.Path, optional
        Target file (default ``data/str2_truth.json``).

    Returns
    -------
    pathlib.Path
        The path written.
    """
    return save_parameter_file(params, _DATA_FILE if path is None else path)


def load_parameters(path: str | Path | None = None) -> dict[str, Any]:
    """Read the Str2 parameters (default ``data/str2_truth.json``).

    If the default file is absent the parameters are rebuilt with
    ``tune_parameters()``.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        Parameter file (default ``data/str2_truth.json``).

    Returns
    -------
    dict

    Raises
    ------
    ValueError
        If the file does not exist, lacks an entry or is not tuned.
    """
    if path is None and not _DATA_FILE.exists():
        return tune_parameters()
    path = Path(_DATA_FILE if path is None else path)
    p = load_parameter_file(path, ("blocks", "strips", "accelerometers", "fasteners", "wire", "exciter",
                                   "connectors", "cases", "gravity"), "Str2")
    if p["strips"].get("thickness") is None:
        raise ValueError(f"Str2 parameter file {path} is not tuned (strip thickness missing)")
    return p


_CACHE = {}


def _resolve(params):
    return resolve_parameters(params, _CACHE, load_parameters, "Str2")


def _validate(p):
    """Check the physical entries that must be positive (masses, sizes, stiffness)."""
    for b in p["blocks"]:
        for key in ("mass", "side", "height"):
            v = b.get(key)
            if not isinstance(v, (int, float)) or not np.isfinite(v) or v <= 0:
                raise ValueError(f"Str2 block {b.get('name')!r}: {key} must be a positive number, "
                                 f"got {v!r}")
    for a in p["accelerometers"]:
        if not np.isfinite(a["mass"]) or a["mass"] < 0:
            raise ValueError(f"accelerometer {a['name']!r}: mass must be >= 0 kg, got {a['mass']!r}")
    s = p["strips"]
    for key in ("width", "thickness", "free_length", "density", "E"):
        v = s.get(key)
        if v is None or not np.isfinite(v) or v <= 0:
            raise ValueError(f"strips: {key} must be a positive number, got {v!r}")
    ex = p["exciter"]
    if not np.isfinite(ex["moving_mass"]) or ex["moving_mass"] <= 0:
        raise ValueError(f"exciter moving_mass must be a positive mass in kg, got {ex['moving_mass']!r}")
    base = p["cases"]["2"]["base"]
    if base is not None and (not np.isfinite(base["mass"]) or base["mass"] <= 0):
        raise ValueError(f"case 2 exciter body mass must be a positive mass in kg, got {base['mass']!r}")


def mass_budget(params: dict[str, Any] | None = None) -> dict[str, Any]:
    """Mass bookkeeping of Str2 (5.5.1: 1.48 kg in total).

    Parameters
    ----------
    params : dict, optional
        Str2 parameters (default ``data/str2_truth.json``).

    Returns
    -------
    dict
        ``blocks`` (list), ``strips``, ``accelerometers`` (list),
        ``fasteners``, ``mass1``, ``mass2`` (the lumped masses #1 and #2) and
        ``total``, in kg.
    """
    p = _resolve(params)
    blocks = [b["mass"] for b in p["blocks"]]
    strips = _strip_mass(p)
    acc = [a["mass"] for a in p["accelerometers"]]
    fast = p["fasteners"]["mass"]
    return {"blocks": blocks, "strips": strips, "accelerometers": acc, "fasteners": fast,
            "mass1": blocks[0] + acc[0] + fast / 2, "mass2": blocks[1] + acc[1] + fast / 2,
            "total": sum(blocks) + strips + sum(acc) + fast}


# ----------------------------------------------------------------------------
# matrices
# ----------------------------------------------------------------------------
def _check_mass(value, name):
    if isinstance(value, bool) or not np.isscalar(value):
        raise ValueError(f"{name} must be a number in kg, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number in kg, got {value!r}") from exc
    if not np.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def _beam_matrices(EI, rhoA, L):
    k = EI / L ** 3 * np.array([[12, 6 * L, -12, 6 * L],
                                [6 * L, 4 * L * L, -6 * L, 2 * L * L],
                                [-12, -6 * L, 12, -6 * L],
                                [6 * L, 2 * L * L, -6 * L, 4 * L * L]])
    m = rhoA * L / 420.0 * np.array([[156, 22 * L, 54, -13 * L],
                                     [22 * L, 4 * L * L, 13 * L, -3 * L * L],
                                     [54, 13 * L, 156, -22 * L],
                                     [-13 * L, -3 * L * L, -22 * L, 4 * L * L]])
    g = 1.0 / (30.0 * L) * np.array([[36, 3 * L, -36, 3 * L],
                                     [3 * L, 4 * L * L, -3 * L, -L * L],
                                     [-36, -3 * L, 36, -3 * L],
                                     [3 * L, -L * L, -3 * L, 4 * L * L]])
    return k, m, g


def str2_mdk(params: dict[str, Any] | None = None, modification_mass: float = 0.0, modification_at: int = 1,
             modification_gravity: bool = True, gravity: bool = True) -> dict[str, Any]:
    """Mass, damping and stiffness matrices of Str2 (9 DOFs, see module doc).

    Parameters
    ----------
    params : dict, optional
        Tuned parameters (default ``data/str2_truth.json``).
    modification_mass : float
        Rigid mass (kg) added at the c.g. of mass ``modification_at``
        (5.5.3: 0.614 kg).  Must be >= 0.
    modification_at : {1, 2}
    modification_gravity : bool
        Include the added mass's weight in the gravity load stiffness (the
        hardware does; default True).  False gives a pure mass modification.
    gravity : bool
        Include the gravity load stiffness at all (default True: Str2 hangs).

    Returns
    -------
    dict
        ``M``, ``D``, ``K`` (9x9), ``K_elastic``, ``K_gravity``, ``weight``
        (N, carried at the top face of mass #1), ``c1``, ``c2`` (half block
        heights: the top face of mass #1 is ``c1`` above its c.g.),
        ``masses`` (lumped rigid masses of mass #1, #2 incl. modification).
    """
    p = _resolve(params)
    _validate(p)
    dm = _check_mass(modification_mass, "modification_mass")
    if dm < 0:
        raise ValueError(f"modification_mass must be >= 0 kg, got {dm}")
    if isinstance(modification_at, bool) or modification_at not in (1, 2):
        raise ValueError(f"modification_at must be mass 1 or 2, got {modification_at!r}")
    g = p["gravity"] if gravity else 0.0
    mb = mass_budget(p)
    s = p["strips"]
    E, t, w, L = s["E"], s["thickness"], s["width"], s["free_length"]
    n = s["count"]
    I1 = n * w * t ** 3 / 12.0                         # bending in direction 1 (thin way)
    I2 = n * t * w ** 3 / 12.0         # direction 2: in-plane bending of each strip
    rhoA = n * s["density"] * w * t
    m_strip = rhoA * L
    blk = p["blocks"]
    c1, c2 = blk[0]["height"] / 2.0, blk[1]["height"] / 2.0
    m1 = mb["mass1"] + (dm if modification_at == 1 else 0.0)
    m2 = mb["mass2"] + (dm if modification_at == 2 else 0.0)
    M = np.zeros((_N, _N))
    Jz = 0.0
    for k, (mk, b) in enumerate(((m1, blk[0]), (m2, blk[1])), start=1):
        J = mk * (b["side"] ** 2 + b["height"] ** 2) / 12.0     # about a horizontal axis
        M[_T[k, 1], _T[k, 1]] = M[_T[k, 2], _T[k, 2]] = mk
        M[_R[k, 1], _R[k, 1]] = M[_R[k, 2], _R[k, 2]] = J
        Jz += mk * (b["side"] ** 2 + b["side"] ** 2) / 12.0
    # strips: twist inertia about the vertical axis (thin plates at +-y_offset)
    Jz += m_strip * (s["y_offset"] ** 2 + w ** 2 / 12.0)
    M[_TH, _TH] = Jz
    # weights (N): below the strips, and total
    W_total = g * (m1 + m2 + m_strip)
    if not modification_gravity:
        W_total -= g * dm
    W_below = g * (m2 + m_strip / 2.0)
    if not modification_gravity and modification_at == 2:
        W_below -= g * dm
    K_el = np.zeros((_N, _N))
    K_geo = np.zeros((_N, _N))
    D = np.zeros((_N, _N))
    for d, I, beta in ((1, I1, s["beta_dir1"]), (2, I2, s["beta_dir2"])):
        ke, me, ge = _beam_matrices(E * I, rhoA, L)
        # element DOFs: lower node a (mass 2 top face), upper node b (mass 1 bottom face)
        Te = np.zeros((4, _N))
        Te[0, _T[2, d]] = 1.0
        Te[0, _R[2, d]] = c2
        Te[1, _R[2, d]] = 1.0
        Te[2, _T[1, d]] = 1.0
        Te[2, _R[1, d]] = -c1
        Te[3, _R[1, d]] = 1.0
        Ke = Te.T @ ke @ Te
        K_el += Ke
        M += Te.T @ me @ Te
        K_geo += W_below * (Te.T @ ge @ Te)
        D += (beta or 0.0) * Ke
        # rigid-body load terms F*dz on the rotations
        K_geo[_R[1, d], _R[1, d]] += W_total * c1 + W_below * c1
        K_geo[_R[2, d], _R[2, d]] += W_below * c2
    c_air = float(p.get("air_damping", {}).get("value", 0.0))
    for k in (1, 2):
        for dd in (1, 2):
            D[_T[k, dd], _T[k, dd]] += c_air
    K = K_el + K_geo
    for X in (M, D, K):
        X[:] = 0.5 * (X + X.T)
    return {"M": M, "D": D, "K": K, "K_elastic": K_el, "K_gravity": K_geo,
            "weight": W_total, "weight_below_strips": W_below, "c1": c1, "c2": c2,
            "masses": (m1, m2), "strip_mass": m_strip}


def top_face_map(c1: float) -> np.ndarray:
    """Kinematic map of Str2's attachment point (the bolt of 5.5.4).

    The top-face centre of mass #1 is where Str2 hangs from its wire or is
    bolted to the CFS bottom plate; its horizontal translations are those of
    mass #1's c.g. plus ``c1`` times the rotations (small angles).

    Parameters
    ----------
    c1 : float
        Height of the top face above mass #1's c.g., m (``str2_mdk()["c1"]``).

    Returns
    -------
    numpy.ndarray
        Shape (3, 9): rows x (direction 1), y (direction 2), theta (twist)
        of the point in terms of the nine Str2 DOFs (:data:`DOF_NAMES`).
    """
    if isinstance(c1, bool) or not np.isscalar(c1) or not np.isfinite(c1):
        raise ValueError(f"c1 must be a finite height in m, got {c1!r}")
    T = np.zeros((3, _N))
    T[0, _T[1, 1]] = 1.0
    T[0, _R[1, 1]] = c1
    T[1, _T[1, 2]] = 1.0
    T[1, _R[1, 2]] = c1
    T[2, _TH] = 1.0
    return T


def sensor_rows(p: dict[str, Any], direction: int, cross_axis: bool = True) -> np.ndarray:
    """Output rows of Str2's two accelerometers (5.5.2, 5.6.2).

    Each accelerometer (one per mass, at the offsets in ``p``) senses the
    acceleration of its mounting point along ``direction``, plus, with
    ``cross_axis``, its cross-axis sensitivity times the acceleration along
    the other direction (5.6.2).

    Parameters
    ----------
    p : dict
        Str2 parameters (e.g. :func:`load_parameters`).
    direction : {1, 2}
        Sensing direction.
    cross_axis : bool
        Include the cross-axis sensitivity (default True).

    Returns
    -------
    numpy.ndarray
        Shape (2, 9): one row per accelerometer, acting on the DOF
        accelerations (:data:`DOF_NAMES`).
    """
    if isinstance(direction, bool) or direction not in (1, 2):
        raise ValueError(f"direction must be 1 or 2, got {direction!r}")
    rows = []
    for acc in p["accelerometers"]:
        k = int(acc["on_mass"])
        px, py, pz = acc[f"offset_dir{direction}_sensing"]
        a1 = np.zeros(_N)   # acceleration of the sensor point along direction 1
        a1[_T[k, 1]] = 1.0
        a1[_R[k, 1]] = pz
        a1[_TH] = -py
        a2 = np.zeros(_N)
        a2[_T[k, 2]] = 1.0
        a2[_R[k, 2]] = pz
        a2[_TH] = px
        eps = float(acc["cross_axis"]) if cross_axis else 0.0
        rows.append(a1 + eps * a2 if direction == 1 else a2 + eps * a1)
    return np.array(rows)


def _directions(direction):
    if direction in (1, 2):
        return (direction,)
    if direction == "both":
        return (1, 2)
    raise ValueError(f"direction must be 1, 2 or 'both', got {direction!r}")


def _eig_freqs(K, M):
    w2 = sla.eigh(K, M, eigvals_only=True)
    return np.sqrt(np.abs(w2)) * np.sign(w2)


def clamped_modes(params: dict[str, Any] | None = None, damped: bool = True, modification_mass: float = 0.0,
                  modification_at: int = 2) -> dict[str, Any]:
    """Modes of Str2 hanging with mass #1 clamped (5.5.1's 12 rad/s test).

    Mass #1 (all its DOFs) and the twist are held; the remaining DOFs are
    those of mass #2 in each direction (2 modes per direction).

    Returns
    -------
    dict
        ``dir1``, ``dir2``: undamped natural frequencies (rad/s) per
        direction; with ``damped`` also ``zeta_dir1``, ``zeta_dir2`` and the
        damped ``omega_dir1``, ``omega_dir2`` (from the complex eigenvalues).
    """
    p = _resolve(params)
    d = str2_mdk(p, modification_mass=modification_mass, modification_at=modification_at)
    out = {}
    for dd in (1, 2):
        idx = [_T[2, dd], _R[2, dd]]
        M, K, D = (X[np.ix_(idx, idx)] for X in (d["M"], d["K"], d["D"]))
        out[f"dir{dd}"] = _eig_freqs(K, M)
        if damped:
            w, z = _mdk_modes(M, D, K)
            out[f"omega_dir{dd}"], out[f"zeta_dir{dd}"] = w, z
    return out


def _mdk_modes(M, D, K):
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    return damped_modes(A)


def damped_modes(sys_or_A: control.StateSpace | ArrayLike,
                 band: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequencies and damping ratios from a state matrix.

    Parameters
    ----------
    sys_or_A : control.StateSpace or array_like
    band : (float, float), optional
        Keep only modes with ``band[0] <= omega <= band[1]`` (rad/s).

    Returns
    -------
    omega, zeta : ndarray
        Of the complex-conjugate pole pairs (one per pair), sorted by
        frequency.  Real poles are not modes and are left out.
    """
    A = sys_or_A.A if isinstance(sys_or_A, control.StateSpace) else np.asarray(sys_or_A, float)
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 1e-9 * np.maximum(1.0, np.abs(lam))]
    lam = lam[np.argsort(np.abs(lam))]
    w = np.abs(lam)
    z = -lam.real / w
    if band is not None:
        sel = (w >= band[0]) & (w <= band[1])
        w, z = w[sel], z[sel]
    return w, z


def frequency_response(sys: control.StateSpace, omega: ArrayLike) -> np.ndarray:
    """Exact continuous-time frequency response ``C (j w I - A)^-1 B + D``.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system.
    omega : array_like
        Frequencies, rad/s (1-D, strictly increasing).

    Returns
    -------
    numpy.ndarray
        Complex, shape ``(nf, ny, nu)``.

    Raises
    ------
    TypeError
        If ``sys`` is not a StateSpace.
    """
    w = as_frequency_grid(omega)
    if not isinstance(sys, control.StateSpace):
        raise TypeError(f"sys must be a control.StateSpace, got {type(sys).__name__}")
    A, B, C, D = (np.asarray(X) for X in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    H = np.empty((w.size, C.shape[0], B.shape[1]), complex)
    I = np.eye(n)
    for i, wi in enumerate(w):
        H[i] = C @ np.linalg.solve(1j * wi * I - A, B) + D
    return H


# ----------------------------------------------------------------------------
# Str2 bolted (or hinged) to the CFS
# ----------------------------------------------------------------------------
_ATTACH = ("bolt", "hinge")


def _str2_reduced(p, attachment, modification_mass=0.0, modification_at=1):
    """Str2 matrices with the bolt's clamped rotations removed.

    Returns (M2, D2, K2, interface (3 x n2), keep (indices into the 9 DOFs)).
    The interface is the top-face centre of mass #1.
    """
    if attachment not in _ATTACH:
        raise ValueError(f"attachment must be 'bolt' or 'hinge', got {attachment!r}")
    d = str2_mdk(p, modification_mass, modification_at)
    keep = list(range(_N))
    k_bolt, c_bolt = bolt_rotational_stiffness(p)
    K_add, D_add = np.zeros((_N, _N)), np.zeros((_N, _N))
    if attachment == "bolt":
        if k_bolt is None:          # rigid bolt: mass #1's rotations clamped (eliminated)
            keep = [i for i in keep if i not in (_R[1, 1], _R[1, 2])]
        else:                       # compliant bolt: rotational springs to the (non-tilting) plate
            for dd in (1, 2):
                K_add[_R[1, dd], _R[1, dd]] = k_bolt
                D_add[_R[1, dd], _R[1, dd]] = c_bolt
    ix = np.ix_(keep, keep)
    T = top_face_map(d["c1"])[:, keep]
    return d["M"][ix], (d["D"] + D_add)[ix], (d["K"] + K_add)[ix], T, keep, d


def bolt_rotational_stiffness(params: dict[str, Any] | None = None) -> tuple[float | None, float]:
    """Rotational stiffness and damping of the bolted joint of Str2 to the CFS plate (5.5.4).

    The bolt holds the top face of mass #1 to the bottom plate; the plate
    does not tilt in the CFS truth, so the joint's compliance is a
    rotational spring (and dashpot) on each of mass #1's two tilts, to
    ground.  ``None`` stiffness = a rigid bolt (the tilts are eliminated).

    Parameters
    ----------
    params : dict, optional
        Str2 parameters (default ``data/str2_truth.json``); entry ``bolt``.

    Returns
    -------
    (float or None, float)
        ``(k, c)`` in N m/rad and N m s/rad; ``k`` None for a rigid bolt.
        ``c = eta k / omega_ref`` (loss factor ``eta`` at ``omega_ref``).
    """
    p = _resolve(params)
    b = p.get("bolt") or {}
    k = b.get("rotational_stiffness")
    if k is None:
        return None, 0.0
    k = float(k)
    if not (np.isfinite(k) and k > 0):
        raise ValueError(f"bolt rotational_stiffness must be a positive number (N m/rad) or None, got {k!r}")
    eta = float(b.get("loss_factor", 0.0))
    w_ref = float(b.get("loss_reference_frequency", 11.0))
    return k, eta * k / w_ref


def _oriented(T, orientation):
    """Rotate the interface map's translation rows by ``orientation`` about the vertical.

    Str2's direction 1 then points at angle ``orientation`` (rad, counter-
    clockwise seen from above) from the CFS ``x`` axis (Fig. 5.5): the CFS
    ``x, y`` of the attachment point are ``R(orientation)`` times Str2's
    direction-1/2 translations.  Str2's own matrices, sensors and forces stay
    in its own frame (its gravity terms are isotropic about the vertical).
    ``orientation == 0`` returns ``T`` itself (the unrotated result, bit for bit).
    """
    if isinstance(orientation, bool) or not np.isscalar(orientation) or not np.isfinite(orientation):
        raise ValueError(f"orientation must be a finite angle in rad, got {orientation!r}")
    if orientation == 0:
        return T
    c, s = math.cos(float(orientation)), math.sin(float(orientation))
    T = T.copy()
    T[:2] = np.array([[c, -s], [s, c]]) @ T[:2]
    return T


def str2_bolted_mdk(params: dict[str, Any] | None = None, cfs_params: dict[str, Any] | None = None,
                    attachment: str = "bolt", gravity_stiffening: bool = True,
                    orientation: float = 0.0) -> dict[str, Any]:
    """Reduced M, D, K of the CFS with Str2 attached at the bottom-plate centre.

    Parameters
    ----------
    params, cfs_params : dict, optional
        Str2 and CFS truth parameters (defaults: the committed JSON files).
    attachment : {"bolt", "hinge"}
        ``"bolt"`` (the hardware, 5.5.4): the top face of mass #1 moves with
        the bottom-plate centre in x, y and twist, and both its rotations
        about horizontal axes are clamped - the CFS platform does not tilt
        (no tilt DOF in :mod:`cfs_support.truth`), so a bolt is a clamp in
        rotation.  ``"hinge"``: x, y and twist tied, rotations about
        directions 1 and 2 free - the joint that a prediction without
        rotation sensing implies (5.6.1); gravity makes the hinged Str2 a
        pendulum under the plate.
    gravity_stiffening : bool
        True (default, the hanging hardware): Str2's whole weight (its
        :func:`mass_budget` total, 1.48 kg, passed to
        :func:`cfs_support.truth.bolted_assembly` as ``hanging_mass``) hangs
        from the bottom plate and raises every CFS bay's tension, as the
        0.953 kg of 5.5.3 does in the mass-modified data.  False: the CFS
        bays keep their own tension (the pure-structure assembly).  Str2's
        own gravity terms are always included.
    orientation : float
        Angle (rad) of Str2's principal bending axes about the vertical: its
        direction 1 points at this angle from the CFS ``x`` axis (Fig. 5.5;
        default 0: direction 1 = CFS ``x``).  Rotates only the attachment
        map; Str2's sensors and forces stay in its own frame.

    Returns
    -------
    dict
        The :func:`cfs_support.truth.bolted_assembly` dict plus ``keep``
        (Str2 DOFs retained), ``str2`` (the :func:`str2_mdk` dict), ``C2``
        maps for the sensors (``C2_dir1``, ``C2_dir2`` on the reduced
        coordinates) and ``B2`` (forces along direction 1 and 2 at the c.g.
        of mass #1 and #2, columns ``F1_m1, F2_m1, F1_m2, F2_m2``).
    """
    p = _resolve(params)
    M2, D2, K2, T, keep, d = _str2_reduced(p, attachment)
    T = _oriented(T, orientation)
    a = cfs.bolted_assembly(M2, D2, K2, T, cfs_params, constrain=("x", "y", "theta"),
                              gravity_stiffening=gravity_stiffening,
                              hanging_mass=mass_budget(p)["total"] if gravity_stiffening else None)
    L = a["L"]
    n_cfs = L.shape[0] - len(keep)
    E2 = np.vstack([np.zeros((n_cfs, len(keep))), np.eye(len(keep))])
    for dd in (1, 2):
        a[f"C2_dir{dd}"] = sensor_rows(p, dd)[:, keep] @ E2.T @ L
    B2 = np.zeros((_N, 4))
    for j, (k, dd) in enumerate(((1, 1), (1, 2), (2, 1), (2, 2))):
        B2[_T[k, dd], j] = 1.0
    a["B2"] = L.T @ E2 @ B2[keep]
    a["keep"] = keep
    a["str2"] = d
    a["M_full"] = sla.block_diag(cfs.build_mdk(cfs_params)["M"], M2)
    return a


def str2_bolted_to_cfs(params: dict[str, Any] | None = None, cfs_params: dict[str, Any] | None = None,
                       attachment: str = "bolt", direction: int | str = "both",
                       str2_inputs: bool = False, proof_mass_input: str = "displacement",
                       gravity_stiffening: bool = True, cross_axis: bool = True,
                       antialias: bool = False, orientation: float = 0.0) -> control.StateSpace:
    """StateSpace of the CFS truth with Str2 bolted on (the 5.5.4 experiment).

    Built with :func:`cfs_support.truth.cfs_truth_with_structure` (exact
    constraint elimination), Str2's bolt-clamped rotations removed first.

    Parameters
    ----------
    params, cfs_params, attachment, gravity_stiffening
        See :func:`str2_bolted_mdk`.
    direction : {1, 2, "both"}
        Sensing direction(s) of the two Str2 accelerometers (they were
        re-oriented per direction, 5.5.2); ``"both"`` gives four outputs.
    str2_inputs : bool
        Also return force inputs on Str2 (N): ``F1_m1, F2_m1, F1_m2, F2_m2``
        (direction 1/2 at the c.g. of mass #1/#2), e.g. a Str2 exciter.
    proof_mass_input : {"displacement", "force"}
        See :func:`cfs_support.truth.cfs_truth`.
    cross_axis : bool
        Include the accelerometers' cross-axis sensitivity (default True).
    antialias : bool
        Put the 4-pole 100 Hz Butterworth (3.4.3, 5.5.1) on *every* output,
        CFS and Str2 accelerometers alike (default False, as
        :func:`cfs_support.truth.cfs_truth`).
    orientation : float
        Angle (rad) of Str2's direction 1 from the CFS ``x`` axis, see
        :func:`str2_bolted_mdk` (default 0).

    Returns
    -------
    control.StateSpace
        Inputs ``vc1..vc3, pm1..pm3`` [+ Str2 forces]; outputs
        ``acc1..acc6`` then ``str2_acc1_d1, str2_acc2_d1`` and/or
        ``str2_acc1_d2, str2_acc2_d2`` (m/s^2).
    """
    p = _resolve(params)
    dirs = _directions(direction)
    M2, D2, K2, T, keep, _ = _str2_reduced(p, attachment)
    T = _oriented(T, orientation)
    C2 = np.vstack([sensor_rows(p, dd, cross_axis)[:, keep] for dd in dirs])
    out_names = [f"str2_acc{k}_d{dd}" for dd in dirs for k in (1, 2)]
    B2 = in_names = None
    if str2_inputs:
        B2 = np.zeros((_N, 4))
        for j, (k, dd) in enumerate(((1, 1), (1, 2), (2, 1), (2, 2))):
            B2[_T[k, dd], j] = 1.0
        B2 = B2[keep]
        in_names = ["F1_m1", "F2_m1", "F1_m2", "F2_m2"]
    sys = cfs.cfs_truth_with_structure(
        M2, D2, K2, T, B2=B2, C2=C2, params=cfs_params, constrain=("x", "y", "theta"),
        proof_mass_input=proof_mass_input, gravity_stiffening=gravity_stiffening,
        hanging_mass=mass_budget(p)["total"] if gravity_stiffening else None,
        input_names2=in_names, output_names2=out_names)
    if antialias:
        aa = _with_daq(p, sys, False, True)
        sys = control.ss(aa.A, aa.B, aa.C, aa.D, inputs=list(sys.input_labels),
                         outputs=list(sys.output_labels))
    sys.name = f"cfs_with_str2_{attachment}"
    return sys


# ----------------------------------------------------------------------------
# fixtures
# ----------------------------------------------------------------------------
def _check_case(case):
    if isinstance(case, bool) or case not in CASES:
        raise ValueError(f"unknown case {case!r}: Str2 fixture cases are 1, 2 (thesis 5.5.2) "
                         f"and 3 (ideal fixture, 5.7)")
    return int(case)


def case_description(case: int, params: dict[str, Any] | None = None, fixture: str = "today") -> dict[str, Any]:
    """The fixture of a case as a dict (for tables in the notebooks).

    Keys: ``case``, ``exciter_at``, ``connector``, ``modification_at``,
    ``wire_length`` (m or None), ``base`` (compliant exciter mount or None),
    ``inputs``, ``note``.

    Parameters
    ----------
    case : {1, 2, 3}
        Fixture case.
    params : dict, optional
        Str2 parameters (default ``data/str2_truth.json``).
    fixture : {"today", "thesis"}
        Fixture variant (:func:`case_spec`).

    Returns
    -------
    dict
    """
    case = _check_case(case)
    p = _resolve(params)
    c = case_spec(case, p, fixture)
    c["case"] = case
    c["inputs"] = ("exciter displacement command (m)",) if case in (1, 2) else \
        ("force at the top face of mass #1 (N)", "torque about the normal axis there (N m)")
    return c


def _controller(p):
    c = p["exciter"]["controller"]
    kp, wi, wz, wp = c["kp"], c["w_i"], c["w_z"], c["w_p"]
    # kp (s + wi)(s/wz + 1) / (s (s/wp + 1))
    num = kp * np.polymul([1.0, wi], [1.0 / wz, 1.0])
    den = np.polymul([1.0, 0.0], [1.0 / wp, 1.0])
    return control.tf2ss(control.tf(num, den))


def _second_order_ss(M, D, K, B, C_acc, C_disp):
    """States [q, qd]; outputs: C_acc qdd (accelerations), then C_disp q."""
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ D]])
    Bs = np.vstack([np.zeros((n, B.shape[1])), Minv @ B])
    Ca = C_acc @ np.hstack([-Minv @ K, -Minv @ D])
    Da = C_acc @ Minv @ B
    Cd = np.hstack([C_disp, np.zeros((C_disp.shape[0], n))])
    Dd = np.zeros((C_disp.shape[0], B.shape[1]))
    return A, Bs, np.vstack([Ca, Cd]), np.vstack([Da, Dd])


#: Fixture variants of Cases 1-2: ``"today"`` (the book's idealised fixtures, ``cases`` of the
#: parameters) and ``"thesis"`` (the fixtures as the thesis ran them, ``thesis_fixtures``).
FIXTURES = ("today", "thesis")


def case_spec(case: int, params: dict[str, Any] | None = None, fixture: str = "today",
              exciter_at: int | None = None) -> dict[str, Any]:
    """The fixture of Case 1 or 2 in one of its variants, as a merged dict.

    Parameters
    ----------
    case : {1, 2, 3}
    params : dict, optional
        Str2 parameters (default ``data/str2_truth.json``).
    fixture : {"today", "thesis"}
        ``"today"``: the entries of ``cases`` (wire 1.5 m / 1.2 m, 10 N/m
        o-ring flexure, kinematically stiff threaded rod).  ``"thesis"``:
        the same with the overrides of ``thesis_fixtures`` (5.5.2-5.5.3 as
        calibrated to the thesis's measured fixture modes, Table 5.5: the
        Case-1 suspension whose pendulum modes lie below the 0.1 Hz chirp
        start, the compliant Case-2 rod and its coupling mass).
    exciter_at : {1, 2}, optional
        Override the mass the exciter acts on (5.6.1 says Case 1 was excited
        "at mass #1", 5.5.2 "at mass #2").

    Returns
    -------
    dict
        The case entries; ``connector`` names an entry of ``connectors``.
    """
    case = _check_case(case)
    if fixture not in FIXTURES:
        raise ValueError(f"fixture must be one of {FIXTURES}, got {fixture!r}")
    if exciter_at is not None and (isinstance(exciter_at, bool) or exciter_at not in (1, 2)):
        raise ValueError(f"exciter_at must be mass 1 or 2, got {exciter_at!r}")
    p = _resolve(params)
    cs = copy.deepcopy(p["cases"][str(case)])
    if fixture == "thesis" and case in (1, 2):
        over = p.get("thesis_fixtures", {}).get(str(case))
        if over is None:
            raise ValueError("the Str2 parameters have no 'thesis_fixtures' entry: rebuild them with "
                             "tune_parameters()")
        for key, v in over.items():
            if key != "note":
                cs[key] = copy.deepcopy(v)
    if exciter_at is not None:
        cs["exciter_at"] = int(exciter_at)
    return cs


def _fixture_plant(p, case, dd, dm, modification_gravity, cross_axis, base_stiffness=None,
                   modification_at=None, fixture="today", exciter_at=None):
    """Second-order model of Str2 in the fixture of case 1 or 2 (open loop).

    DOFs: Str2's nine, the exciter push rod, [the exciter body (case 2)].
    Returns a dict with ``M, D, K`` (n x n), ``B`` (coil force: +1 on the
    rod, -1 on the body), ``C_lvdt`` (rod - body), ``C_acc`` (2 x n) and the
    indices ``rod``, ``body``.
    """
    cs = case_spec(case, p, fixture, exciter_at)
    other = 2 if dd == 1 else 1
    at = int(cs["modification_at"]) if modification_at is None else modification_at
    d = str2_mdk(p, dm, at, modification_gravity)
    Ttop = top_face_map(d["c1"])
    ex = p["exciter"]
    has_base = cs["base"] is not None
    n = _N + 1 + (1 if has_base else 0)
    ir, ib = _N, (_N + 1 if has_base else None)
    M, D, K = (np.zeros((n, n)) for _ in range(3))
    M[:_N, :_N], D[:_N, :_N], K[:_N, :_N] = d["M"], d["D"], d["K"]
    M[ir, ir] = ex["moving_mass"]
    con = p["connectors"][cs["connector"]]
    k_at = int(cs["exciter_at"])
    # the connector's own mass moves with the mass it is fastened to (thesis rod: nuts, coupling)
    m_con = float(con.get("mass", 0.0))
    M[_T[k_at, dd], _T[k_at, dd]] += m_con

    def element(v, k, c):
        K[:] += k * np.outer(v, v)
        D[:] += c * np.outer(v, v)

    def spring(i, j, k, c):
        """Spring-damper between DOF i and DOF j (j None: ground)."""
        v = np.zeros(n)
        v[i] = 1.0
        if j is not None:
            v[j] = -1.0
        element(v, k, c)

    # suspension wire at the top face of mass #1
    Lw = float(cs["wire_length"])
    wire = p["wire"]
    Tt = np.hstack([Ttop, np.zeros((3, n - _N))])
    for r in (0, 1):
        element(Tt[r], d["weight"] / Lw, wire["damping"])
    Jw = math.pi * wire["diameter"] ** 4 / 32.0
    element(Tt[2], wire["G"] * Jw / Lw, wire["torsion_damping"])
    # exciter: push rod on its spider/friction, body fixed or on compliant clamps
    spring(ir, ib, ex["suspension_stiffness"], ex["friction_damping"])
    if has_base:
        b = cs["base"]
        M[ib, ib] = b["mass"]
        kb = float(b["stiffness"][str(dd)]) if base_stiffness is None else float(base_stiffness)
        cb = 2.0 * b["zeta"] * math.sqrt(kb * b["mass"])
        spring(ib, None, kb, cb)
    # connector
    spring(_T[k_at, dd], ir, con["axial_stiffness"], con["axial_damping"])
    if "rotational_stiffness" in con:
        spring(_R[k_at, dd], None, con["rotational_stiffness"], con["rotational_damping"])
    if "lateral_stiffness" in con:
        spring(_T[k_at, other], None, con["lateral_stiffness"], con["lateral_damping"])
    if "torsional_stiffness" in con:
        spring(_R[k_at, other], None, con["torsional_stiffness"], con["torsional_damping"])
    if "twist_stiffness" in con:
        spring(_TH, None, con["twist_stiffness"], con["twist_damping"])
    B = np.zeros((n, 1))
    B[ir, 0] = 1.0
    C_lvdt = np.zeros((1, n))
    C_lvdt[0, ir] = 1.0
    if has_base:
        B[ib, 0] = -1.0
        C_lvdt[0, ib] = -1.0
    C_acc = np.hstack([sensor_rows(p, dd, cross_axis), np.zeros((2, n - _N))])
    return {"M": M, "D": 0.5 * (D + D.T), "K": 0.5 * (K + K.T), "B": B, "C_lvdt": C_lvdt,
            "C_acc": C_acc, "rod": ir, "body": ib, "n": n}


def _butterworth(order, cutoff_hz, n_channels=1):
    """Block-diagonal bank of analog Butterworth low-passes (unit DC gain).

    Written here (rather than reusing the CFS module's private helper) for
    the fixture's command and DAQ filters; the companion form is balanced
    with :func:`scipy.linalg.matrix_balance` (coefficients up to wc^4).
    """
    from scipy.signal import butter, zpk2ss
    a, b, c, d = zpk2ss(*butter(int(order), 2 * np.pi * float(cutoff_hz), analog=True,
                                output="zpk"))
    _, (sc, _) = sla.matrix_balance(a, permute=False, separate=True)
    a = a * (1.0 / sc)[:, None] * sc[None, :]
    b = b / sc[:, None]
    c = c * sc[None, :]
    A = sla.block_diag(*([a] * n_channels))
    B = sla.block_diag(*([b] * n_channels))
    C = sla.block_diag(*([c] * n_channels))
    D = np.eye(n_channels) * float(d[0, 0])
    return control.ss(A, B, C, D)


def _with_daq(p, plant, command_filter, antialias):
    """Cascade the command filter (input) and the DAQ anti-alias bank (outputs)."""
    q = p["daq"]
    sys = plant
    if command_filter:
        cf = _butterworth(q["command_filter_order"], q["command_filter_cutoff_hz"], plant.ninputs)
        sys = control.series(cf, sys)
    if antialias:
        aa = _butterworth(q["antialias_order"], q["antialias_cutoff_hz"], plant.noutputs)
        sys = control.series(sys, aa)
    return sys


def _closed_loop(p, f):
    """Close the displacement-tracking loop ``F = C(s) (cmd - lvdt)``.

    States: ``[q, q_dot, controller]``; outputs: the two accelerometers and
    the LVDT.
    """
    Ap, Bp, Cp, Dp = _second_order_ss(f["M"], f["D"], f["K"], f["B"], f["C_acc"], f["C_lvdt"])
    ctl = _controller(p)
    Ac, Bc, Cc, Dc = (np.asarray(X, float) for X in (ctl.A, ctl.B, ctl.C, ctl.D))
    Cl = Cp[2:3]                       # LVDT row (no feedthrough)
    A = np.block([[Ap - Bp @ Dc @ Cl, Bp @ Cc],
                  [-Bc @ Cl, Ac]])
    B = np.vstack([Bp @ Dc, Bc])
    C = np.hstack([Cp - Dp @ Dc @ Cl, Dp @ Cc])
    return A, B, C, Dp @ Dc


def _mode_energy(A, M, n, band):
    """Modes of a state matrix whose first n states are displacements.

    Returns (omega, zeta, energy fractions (n_modes x n)) of the pole pairs
    with omega in band; kinetic-energy fractions ``Re(conj(q) * M q)``.
    """
    lam, V = np.linalg.eig(A)
    sel = lam.imag > 1e-9 * np.maximum(1.0, np.abs(lam))
    lam, V = lam[sel], V[:, sel]
    order = np.argsort(np.abs(lam))
    lam, V = lam[order], V[:, order]
    w = np.abs(lam)
    keep = (w >= band[0]) & (w <= band[1])
    q = V[:n, keep]
    e = np.real(np.conj(q) * (M @ q)).T
    e = e / e.sum(axis=1, keepdims=True)
    return w[keep], -lam.real[keep] / w[keep], e


def _base_mode(p, dd, kb):
    """Frequency of Case 2's exciter-body mode for clamp rate kb.

    The closed-loop fixture mode with the largest exciter-body energy
    fraction within a factor 3 of the direction's target frequency.
    """
    wt = float(p["cases"]["2"]["base"]["target_frequency"][str(dd)])
    f = _fixture_plant(p, 2, dd, 0.0, True, True, base_stiffness=kb)
    A = _closed_loop(p, f)[0]
    w, _, e = _mode_energy(A, f["M"], f["n"], (wt / 3.0, 3.0 * wt))
    return w[int(np.argmax(e[:, f["body"]]))]


def case_modes(case: int, modification_mass: float = 0.0, direction: int = 1, params: dict[str, Any] | None = None,
               band: tuple[float, float] = (0.05, 500.0), fixture: str = "today",
               exciter_at: int | None = None) -> list[dict[str, Any]]:
    """Modes of a fixture case with their kinetic-energy distribution.

    ``fixture`` and ``exciter_at`` select the fixture variant of Cases 1-2
    (:func:`case_spec`).

    Returns
    -------
    list of dict
        One per mode with ``omega`` in ``band``: ``omega`` (rad/s),
        ``zeta``, ``energy`` (dict DOF name -> kinetic-energy fraction;
        names of :data:`DOF_NAMES` plus ``rod`` and ``body``) and
        ``direction`` (1 or 2: the direction holding most of the Str2
        translational/rotational energy; 0 for twist, -1 for the exciter).
        A diagnostic of the truth (which mode is a pendulum, a fixture or a
        flexible mode), not for the estimation side.
    """
    case = _check_case(case)
    p = _resolve(params)
    dm = _check_mass(modification_mass, "modification_mass")
    if case == 3:
        M, D, K = _case3_mdk(p, dm)
        n = _N
        A = np.block([[np.zeros((n, n)), np.eye(n)],
                      [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
        names = list(DOF_NAMES)
    else:
        if direction not in (1, 2):
            raise ValueError(f"direction must be 1 or 2, got {direction!r}")
        f = _fixture_plant(p, case, direction, dm, True, True, fixture=fixture, exciter_at=exciter_at)
        A = _closed_loop(p, f)[0]
        M, n = f["M"], f["n"]
        names = list(DOF_NAMES) + ["rod"] + (["body"] if f["body"] is not None else [])
    w, z, e = _mode_energy(A, M, n, band)
    out = []
    d1 = [_T[1, 1], _R[1, 1], _T[2, 1], _R[2, 1]]
    d2 = [_T[1, 2], _R[1, 2], _T[2, 2], _R[2, 2]]
    for wi, zi, ei in zip(w, z, e):
        groups = [ei[_TH], ei[d1].sum(), ei[d2].sum(), ei[_N:].sum()]
        k = int(np.argmax(groups))
        out.append({"omega": float(wi), "zeta": float(zi),
                    "energy": {nm: float(x) for nm, x in zip(names, ei)},
                    "direction": (0, 1, 2, -1)[k]})
    return out


def _case3_mdk(p, dm, modification_at=None, modification_gravity=True):
    cs = p["cases"]["3"]
    at = int(cs["modification_at"]) if modification_at is None else modification_at
    d = str2_mdk(p, dm, at, modification_gravity)
    M, D, K = d["M"].copy(), d["D"].copy(), d["K"].copy()
    Ttop = top_face_map(d["c1"])
    ks, cd = float(cs["suspension_rate"]), float(cs["suspension_damping"])
    for r in (0, 1):
        K += ks * np.outer(Ttop[r], Ttop[r])
        D += cd * np.outer(Ttop[r], Ttop[r])
    K += float(cs["suspension_torsion_rate"]) * np.outer(Ttop[2], Ttop[2])
    D += float(cs["suspension_torsion_damping"]) * np.outer(Ttop[2], Ttop[2])
    return M, D, K


def str2_case_truth(case: int, modification_mass: float = 0.0, direction: int | str = 1,
                    params: dict[str, Any] | None = None, lvdt_output: bool = True,
                    modification_gravity: bool = True, cross_axis: bool = True,
                    modification_at: int | None = None, antialias: bool | None = None,
                    command_filter: bool = True, twist_port: bool = False, fixture: str = "today",
                    exciter_at: int | None = None) -> control.StateSpace:
    """StateSpace of Str2 mounted in the test fixture of a case (5.5.2-5.5.3, 5.7).

    Parameters
    ----------
    case : {1, 2, 3}
        1, 2: the thesis's Cases 1 and 2; 3: the ideal fixture of 5.7.
    modification_mass : float
        Rigid mass (kg) at the case's modification location (5.5.3:
        0.614 kg at mass #1 in Case 1, at mass #2 in Cases 2 and 3), or 0
        (unmodified).  Negative -> ValueError.
    direction : {1, 2}, or also "both" for case 3
        Direction of excitation; the accelerometers are aligned with it
        (5.5.2: "change the system configuration to align the
        accelerometers in the direction of excitation").
    lvdt_output : bool
        Cases 1-2: also output the LVDT (push-rod displacement relative to
        the exciter body, m), so it can be divided out as in 5.5.2.
    modification_gravity : bool
        Include the modification mass's weight (default True, physical).
    cross_axis : bool
        Accelerometer cross-axis sensitivity (default True).
    modification_at : {1, 2}, optional
        Override the case's modification location (e.g. to show that a mass
        colocated with Case 2's displacement-tracking exciter is invisible,
        5.5.3).
    antialias : bool, optional
        Put the DAQ's 4-pole 100 Hz Butterworth (5.5.1) on every output.
        Default: True for Cases 1-2 (it cancels in ``acc / lvdt``), False
        for the ideal Case 3 (like the CFS truth's default, so that the two
        models can be joined without a filter phase).
    command_filter : bool
        Cases 1-2: put the 4-pole 20 Hz command smoothing filter before the
        local loop (default True).  Both filters cancel in ``acc / lvdt``;
        without them the zero-order hold of a sampled experiment aliases
        badly into the accelerations of the displacement-driven structure.
    twist_port : bool
        Case 3 only: also a torque about the vertical at the port
        (``torque_z_m1``) and the twist acceleration (``rotacc_z_m1``), the
        last of the bolt's constrained motions.
    fixture : {"today", "thesis"}
        Cases 1-2: the fixture variant (:func:`case_spec`).
    exciter_at : {1, 2}, optional
        Cases 1-2: override the excited mass (the 5.5.2 / 5.6.1 readings of
        Case 1).

    Returns
    -------
    control.StateSpace
        Cases 1-2: input ``cmd`` (displacement command of the local loop,
        m); outputs ``str2_acc1_d<dir>``, ``str2_acc2_d<dir>`` (m/s^2)
        [, ``lvdt`` (m)].  Case 3: inputs ``force_d<dir>_m1`` (N, at the top
        face of mass #1, where the bolt goes) and ``torque_r<axis>_m1``
        (N m, about the normal axis: direction 2 for direction-1 tests,
        direction 1 for direction-2 tests); outputs ``str2_acc1_d<dir>``,
        ``str2_acc2_d<dir>``, ``acc_d<dir>_m1`` (translation at the port,
        colocated with the force) and ``rotacc_r<axis>_m1`` (rad/s^2), per
        direction.

    Notes
    -----
    *Wire* (Cases 1-2): a string of length ``wire_length`` from the ceiling
    to the top face of mass #1, horizontal rate ``W/L`` in both directions,
    torsion ``G J/L``; the weight ``W`` is carried there (gravity terms in
    :func:`str2_mdk`).

    *Exciter* (Cases 1-2): push-rod mass ``m_r`` on the spider spring and
    friction (viscous), driven by the coil force ``F``; the reaction ``-F``
    acts on the exciter body, which is the ground (Case 1) or a mass on
    compliant clamps (Case 2).  LVDT ``y = x_rod - x_body``; local loop
    ``F = C(s) (cmd - y)``, ``C(s) = kp (1 + w_i/s)(1 + s/w_z)/(1 + s/w_p)``.

    *Connectors*: o-ring flexure (Case 1): axial spring-damper between the
    push rod and mass #2's side face, nothing else.  Threaded rod (Case 2):
    stiff axial spring-damper to mass #1, a rotational spring on mass #1's
    rotation about the normal axis, a lateral spring in the other
    horizontal direction, the rod's torsion on the rotation about the rod
    axis and its horizontal bending on the twist (to the push rod, taken as
    ground for these).

    *Case 3*: no exciter dynamics (measured force), no wire; a soft
    suspension of rate ``suspension_rate`` (N/m) in both directions and
    ``suspension_torsion_rate`` on the twist at the top face of mass #1.
    """
    case = _check_case(case)
    p = _resolve(params)
    dm = _check_mass(modification_mass, "modification_mass")
    if dm < 0:
        raise ValueError(f"modification_mass must be >= 0 kg (0 = unmodified), got {dm}")
    if twist_port and case != 3:
        raise ValueError("twist_port is only available on the ideal fixture (case 3)")
    if case in (1, 2) and direction not in (1, 2):
        raise ValueError(f"direction must be 1 or 2 for case {case} (one exciter), got {direction!r}")
    if modification_at is not None and (isinstance(modification_at, bool) or
                                        modification_at not in (1, 2)):
        raise ValueError(f"modification_at must be mass 1 or 2, got {modification_at!r}")
    dirs = _directions(direction)
    if antialias is None:
        antialias = case in (1, 2)
    if case == 3:
        M, D, K = _case3_mdk(p, dm, modification_at, modification_gravity)
        Ttop = top_face_map(str2_mdk(p)["c1"])
        B, Cacc, in_names, out_names = [], [], [], []
        for dd in dirs:
            other = 2 if dd == 1 else 1
            rot = np.zeros(_N)
            rot[_R[1, dd]] = 1.0
            B += [Ttop[dd - 1], rot]
            in_names += [f"force_d{dd}_m1", f"torque_r{other}_m1"]
            Cacc += list(sensor_rows(p, dd, cross_axis)) + [Ttop[dd - 1], rot]
            out_names += [f"str2_acc1_d{dd}", f"str2_acc2_d{dd}", f"acc_d{dd}_m1",
                          f"rotacc_r{other}_m1"]
        if twist_port:
            B.append(Ttop[2])
            Cacc.append(Ttop[2])
            in_names.append("torque_z_m1")
            out_names.append("rotacc_z_m1")
        A, Bs, Cs, Ds = _second_order_ss(M, D, K, np.array(B).T, np.array(Cacc),
                                         np.zeros((0, _N)))
        sys = _with_daq(p, control.ss(A, Bs, Cs, Ds), False, antialias)
        return control.ss(sys.A, sys.B, sys.C, sys.D, inputs=in_names, outputs=out_names,
                          name=f"str2_case3_d{direction}")
    dd = dirs[0]
    f = _fixture_plant(p, case, dd, dm, modification_gravity, cross_axis,
                       modification_at=modification_at, fixture=fixture, exciter_at=exciter_at)
    A, B, C, Dm = _closed_loop(p, f)
    out_names = [f"str2_acc1_d{dd}", f"str2_acc2_d{dd}", "lvdt"]
    if not lvdt_output:
        C, Dm, out_names = C[:2], Dm[:2], out_names[:2]
    sys = _with_daq(p, control.ss(A, B, C, Dm), command_filter, antialias)
    return control.ss(sys.A, sys.B, sys.C, sys.D, inputs=["cmd"], outputs=out_names,
                      name=f"str2_case{case}_d{dd}")


# ----------------------------------------------------------------------------
# simulated experiments (convenience for the notebooks)
# ----------------------------------------------------------------------------
def measure_case_frf(case: int, direction: int | str = 1, modification_mass: float = 0.0,
                     rng: np.random.Generator | int | None = None, noise: float = 0.01,
                     n_avg: int = 3, record: float = 40.96,
                     band: tuple[float, float] = (0.1, 15.0), divide_lvdt: bool = True,
                     params: dict[str, Any] | None = None, twist_port: bool = False,
                     fixture: str = "today", exciter_at: int | None = None,
                     **kwargs: Any) -> tuple[np.ndarray, np.ndarray, dict[str, list[str]]]:
    """Simulated Str2 identification experiment of 5.5.2 on a fixture case.

    Runs :func:`cfs_support.experiment.measure_frf` (time-domain chirp at
    200 Hz, sensor noise, FFT division, ``n_avg`` averages) on
    :func:`str2_case_truth` and, for Cases 1-2, divides the LVDT response
    out of the accelerometer FRFs frequency by frequency, as the thesis did
    ("the response of the LVDT on the actuator was also divided out"), which
    gives actuator-displacement-to-acceleration FRFs.

    Parameters
    ----------
    case, direction, modification_mass, twist_port, fixture, exciter_at
        See :func:`str2_case_truth`.
    rng, noise, n_avg, record, band, **kwargs
        Passed to :func:`cfs_support.experiment.measure_frf`; ``band``
        defaults to 5.5.2's 0.1-15 Hz chirp.
    divide_lvdt : bool
        Cases 1-2: return ``acc / lvdt`` (default) or the raw
        ``[acc1, acc2, lvdt] / cmd``.

    Returns
    -------
    omega : ndarray (nf,)
    H : ndarray
        Cases 1-2: ``(nf, 2, 1)`` (``divide_lvdt``) or ``(nf, 3, 1)``;
        Case 3: ``(nf, 4 n_dir [+1], 2 n_dir [+1])`` for all force/torque
        inputs (``+1``: the twist port).
    labels : dict
        ``inputs`` and ``outputs`` names of the returned channels.
    """
    from ..experiment import measure_frf
    sys = str2_case_truth(case, modification_mass, direction, params, twist_port=twist_port, fixture=fixture,
                          exciter_at=exciter_at)
    omega, H = measure_frf(sys, rng=rng, noise=noise, n_avg=n_avg, record=record, band=band,
                           **kwargs)
    inputs, outputs = list(sys.input_labels), list(sys.output_labels)
    if case in (1, 2) and divide_lvdt:
        H = H[:, :2, :] / H[:, 2:3, :]
        inputs, outputs = ["lvdt"], outputs[:2]
    return omega, H, {"inputs": inputs, "outputs": outputs}


def measure_bolted_frf(rng: np.random.Generator | int | None = None, noise: float = 0.01,
                       n_avg: int = 3, params: dict[str, Any] | None = None, cfs_params: dict[str, Any] | None = None,
                       attachment: str = "bolt", direction: int | str = "both",
                       inputs: Sequence[int | str] | int | str | None = None,
                       **kwargs: Any) -> tuple[np.ndarray, np.ndarray, dict[str, list[str]]]:
    """Simulated "experimental" FRFs of the joined CFS + Str2 (5.5.4).

    :func:`cfs_support.experiment.measure_frf` on :func:`str2_bolted_to_cfs`
    (default: all six CFS inputs; outputs the six CFS and the Str2
    accelerometers).

    Parameters
    ----------
    rng : numpy.random.Generator or int, optional
        Noise source (default seed 0).
    noise, n_avg
        Relative sensor noise and number of averages, as in
        :func:`cfs_support.experiment.measure_frf`.
    params, cfs_params : dict, optional
        Str2 and CFS parameters (defaults: the committed files).
    attachment, direction
        See :func:`str2_bolted_to_cfs`.
    inputs : int, str or sequence of them, optional
        Inputs excited (default all six CFS inputs).
    **kwargs
        Passed to :func:`cfs_support.experiment.measure_frf`.

    Returns
    -------
    omega : numpy.ndarray
        Frequencies, rad/s.
    H : numpy.ndarray
        FRF, ``(nf, ny, nu)``.
    labels : dict
        ``inputs`` and ``outputs`` channel names.
    """
    from ..experiment import measure_frf
    sys = str2_bolted_to_cfs(params, cfs_params, attachment=attachment, direction=direction)
    omega, H = measure_frf(sys, inputs=inputs, rng=rng, noise=noise, n_avg=n_avg, **kwargs)
    ins = list(sys.input_labels) if inputs is None else \
        [sys.input_labels[i] if isinstance(i, (int, np.integer)) else i for i in
         ([inputs] if isinstance(inputs, (str, int)) else inputs)]
    return omega, H, {"inputs": ins, "outputs": list(sys.output_labels)}
