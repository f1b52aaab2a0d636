"""Support package for the executable edition of the 1992 Caltech thesis
"An Experimental Investigation of Modeling and Optimal Control of Modified
Space Structures".

A map of the package: one module per idea of the thesis, listed by the
chapter whose question it answers.  Import the module you need
(``from cfs_support import identification``); this file exports nothing.

Shared foundations
------------------
* :mod:`cfs_support.validation` -- input validation every module uses: frequency
  grids, frequency-response arrays and their layout, matrices, seeds, bounds.
* :mod:`cfs_support.systems` -- generic ``StateSpace`` utilities: construction,
  channel selection (``subsystem``), 2-norms, discretisation.
* :mod:`cfs_support.results` -- claims against thesis targets, the results
  JSON of every chapter and the scorecard.
* :mod:`cfs_support.plotting` -- figures and tables in the thesis's style.
* :mod:`cfs_support.figures` -- the book's figures numbered like the thesis's,
  each caption quoting the thesis statement it checks (``data/figures.yaml``).
* :mod:`cfs_support.sweep` -- one parallel map for studies that sweep many
  cases (joblib locally, its Dask backend on a cluster).
* :mod:`cfs_support.uff` -- measured FRF sets as Universal File Format
  type-58 files.
* :mod:`cfs_support.mode_animation` -- animated mode shapes as self-contained
  HTML/JS (inline SVG, plays offline).

Chapter 3 -- MIMO modal identification ("how do I get a modal model from a modal test?")
------------------------------------------------------------------------------------------
* :mod:`cfs_support.experiment` -- the simulated modal test of 3.5.1-3.5.2:
  excitation signals, sampled measurement, noise, FRF estimation.
* :mod:`cfs_support.modal` -- the modal model (eqs. 3.1, 5.1, 5.2) and the
  real-mode model of a mass-damper-spring system.
* :mod:`cfs_support.frf_model` -- the forward model: what a modal model
  predicts a measurement to be, continuous and sampled-data (ZOH), and the
  error measures of 3.4.4.
* :mod:`cfs_support.initial_estimation` -- initial estimates: peak picking,
  resonance-grid refinement, LSCF poles, residues.
* :mod:`cfs_support.identification` -- the fitters: the thesis's algorithm
  (3.3), variable projection + Levenberg-Marquardt, the staged fit.
* :mod:`cfs_support.sampled_modal` -- modal fits with the exact hold model
  (the fixture fits of 5.5).
* :mod:`cfs_support.benchmark_problems` -- the benchmark problems of Tables
  3.1 and 3.2.
* :mod:`cfs_support.modal_test` -- your own modal test: the automatic
  identification of a UFF file or FRF arrays and its outputs (model, diagram,
  report, overlays); ``python -m cfs_support identify my.uff`` (:mod:`cfs_support.__main__`).

Chapters 4-5 -- modification and assembly with LFTs ("what does the modified or connected structure do?")
------------------------------------------------------------------------------------------------------------
* :mod:`cfs_support.lft` -- linear fractional transformations (eq. 4.1) and
  the Redheffer star product, on state space and frequency-response data.
* :mod:`cfs_support.assembly` -- spring-damper-mass chains, modification by
  mass, stiffness and damping, the plate-on-beam model and the connection of
  substructures (Chapter 4).
* :mod:`cfs_support.modal_weights` -- modal weights from a mass-modification
  test: alpha, alpha_res with its standard error, the weighed-mass residual
  (5.2, 5.3.3, 5.7).
* :mod:`cfs_support.complex_modes` -- complex modes: the modal model with a
  full (non-proportional) damping matrix, identified from the original and
  mass-modified structures' poles, for connections that predict the dampings
  a real-mode model cannot (Table 5.4, 2.2.5).
* :mod:`cfs_support.connection` -- connection of identified structures:
  prediction, its assessment against the measured connection, a-posteriori
  improvement (4.4, 5.2-5.7).

Chapters 6-7 and Appendix i -- robust control ("which controller, and does it survive docking?")
---------------------------------------------------------------------------------------------------
* :mod:`cfs_support.riccati` -- the Hamiltonian -> Riccati kernel used by the
  H-infinity solver and by Appendix i.
* :mod:`cfs_support.hinf` -- H-infinity optimal control (6.3.1, eq. 6.3) with
  the checks of 6.5.3.
* :mod:`cfs_support.synthesis` -- the synthesis set-up of 6.4-6.5: weights and
  the generalized plant.
* :mod:`cfs_support.mu_structure` -- the block structure of the uncertainty
  (6.3.2, Fig. 6.1).
* :mod:`cfs_support.mu_upper` -- the D (and D-G) scaling upper bound of mu.
* :mod:`cfs_support.mu_lower` -- the lower bound of mu: power iteration and
  real-parameter search.
* :mod:`cfs_support.mu` -- mu bounds on frequency-response data, the public
  entry (6.3.3).
* :mod:`cfs_support.dk` -- D-scale fitting and the D-K iteration (6.3.3-6.3.4).
* :mod:`cfs_support.fullinfo` -- Appendix i: the variational derivation of the
  H-infinity controller.
* :mod:`cfs_support.implementation` -- the implementation chain of 7.2.2:
  reduction, discretisation, delay.
* :mod:`cfs_support.control_design` -- the Chapter 7 design flow on identified
  models.
* :mod:`cfs_support.docking` -- the docking uncertainty of 7.3.1.
* :mod:`cfs_support.docking_simulation` -- the time-domain docking simulation
  of 7.3.2.
* :mod:`cfs_support.docking_map` -- implemented controllers over a grid of
  docked plants (Str2's orientation, stiffness, damping, mass) and the
  mechanism: the modal loop gain and root locus of the Str2 mode (7.3.2,
  Fig. 7.11).
* :mod:`cfs_support.evaluation` -- Chapter 7 evaluation of closed loops: peak
  reduction and least-damped poles.
* :mod:`cfs_support.stability` -- stable / marginally stable / unstable, with a
  tolerance from the eigenvalue conditioning (every loop and model judged in
  Chapter 7; the free-floating Str2 before the docking is marginal).

Behind the hard wall
--------------------
* :mod:`cfs_support.truth` -- the truth simulators of the hardware, the only
  code that knows the "real" structure: :mod:`cfs_support.truth.cfs` (the CFS),
  :mod:`cfs_support.truth.str2` (Str2 and its fixtures),
  :mod:`cfs_support.truth.proofmass` (the nonlinear proof-mass actuators),
  :mod:`cfs_support.truth.parameters` (their parameter files),
  :mod:`cfs_support.truth.calibration` (the thesis's physical facts as
  declared calibration targets, the truth's residuals, a fit),
  :mod:`cfs_support.truth.drawing` (the simulators' geometry, parts and mode
  shapes for the testbed chapter's drawings).  No module
  outside ``cfs_support/truth/`` imports them (``tests/test_hard_wall.py``);
  the estimation code sees only simulated measurements.
* :mod:`cfs_support.truth.lumped_chain` -- a peer-style MIMO modal test (two lumped
  chains joined by a weak spring, periodic random, H1 estimation) with its true
  modal parameters: a truth-side simulator for tests and benchmarks of the
  identification.
"""
__version__ = "0.1.0"
__all__: list[str] = []
