"""The truth simulators: the only code that knows the "real" hardware.

This subpackage stands in for the laboratory of the thesis.  It is the *hard
wall* of the book: everything here knows the hardware's true masses,
stiffnesses and dampings; everything outside it (identification,
modification, connection, synthesis, D-K iteration, implementation, docking,
plotting...) only ever sees *simulated measurements*
(:func:`cfs_support.experiment.measure_frf`) and never imports
``cfs_support.truth`` or any of its modules.  ``tests/test_hard_wall.py``
checks this for every module of ``cfs_support`` outside this folder (found by
globbing, so a new estimation module is covered automatically).  The converse
is allowed: the truth simulators use the estimation side's experiment code
(e.g. :func:`cfs_support.experiment.measure_frf`) to produce measurements.

Modules
-------
:mod:`cfs_support.truth.cfs`
    The Caltech Flexible Structure (3.4-3.5, Table 3.3): the three-bay
    hanging truss, voice coils, proof-mass actuators, accelerometers, the
    bottom-plate ports of Chapter 5.  Its public names are re-exported here,
    so ``from cfs_support import truth; truth.cfs_truth()`` works.
:mod:`cfs_support.truth.str2`
    The secondary structure Str2 and its test fixtures (5.5-5.7), and Str2
    bolted to the CFS.
:mod:`cfs_support.truth.proofmass`
    The nonlinear proof-mass actuators (stiction, bearing noise; 3.4.2,
    7.2.4, Figs. 7.5-7.6).
:mod:`cfs_support.truth.parameters`
    JSON I/O of the simulators' parameter files (``data/cfs_truth.json``,
    ``data/str2_truth.json``).
:mod:`cfs_support.truth.calibration`
    The declared calibration targets (``data/calibration_targets.yaml``: every
    independent physical fact of the thesis about the hardware, and the
    outcomes that must never be targets), the truth's residual on each, and a
    least-squares fit of declared truth parameters to them (issue 14).
:mod:`cfs_support.truth.drawing`
    Drawing data of the simulators (issue 17): the geometry with sensors,
    actuators, ports and the Str2 attachment, the parts list, the mode table
    and the mode shapes as node displacements.
"""
from __future__ import annotations

from .cfs import (
    INPUT_NAMES,
    OUTPUT_NAMES,
    PORT_INPUT_NAMES,
    PORT_OUTPUT_NAMES,
    TABLE_3_3_DAMPINGS,
    TABLE_3_3_FREQUENCIES,
    TABLE_3_3_SHAPES,
    added_mass_inertia,
    bolted_assembly,
    bottom_centre_map,
    build_mdk,
    butterworth_bank,
    cfs_truth,
    cfs_truth_matrices,
    cfs_truth_with_structure,
    default_parameters,
    load_parameters,
    mass_budget,
    modal_properties,
    parameters_or_default,
    proof_mass_loop,
    save_parameters,
    tune_parameters,
)

__all__ = [
    "INPUT_NAMES",
    "OUTPUT_NAMES",
    "PORT_INPUT_NAMES",
    "PORT_OUTPUT_NAMES",
    "TABLE_3_3_DAMPINGS",
    "TABLE_3_3_FREQUENCIES",
    "TABLE_3_3_SHAPES",
    "added_mass_inertia",
    "bolted_assembly",
    "bottom_centre_map",
    "build_mdk",
    "butterworth_bank",
    "cfs_truth",
    "cfs_truth_matrices",
    "cfs_truth_with_structure",
    "default_parameters",
    "load_parameters",
    "mass_budget",
    "modal_properties",
    "parameters_or_default",
    "proof_mass_loop",
    "save_parameters",
    "tune_parameters",
]
