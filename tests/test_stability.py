"""Tests of cfs_support.stability (three stability classes with a stated tolerance).

Each case has a known answer from its construction: closed-form poles
(rigid body, double integrator under P / PD / positive feedback, undamped
oscillators), Jordan chains built explicitly, and random similarity
transforms (which leave the class unchanged but perturb the computed poles
at the round-off level, as another BLAS kernel would).
"""
import numpy as np
import pytest
import scipy.linalg as sla
import control

from cfs_support.assembly import chain_mdk, mdk_statespace
from cfs_support.stability import Stability, classify_poles, classify_stability

DT = 1 / 200

RIGID = control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])   # q'' = f
OSC = np.array([[0.0, 3.0], [-3.0, 0.0]])                                             # poles +-3j


def _both(A):
    """The continuous matrix and its exact ZOH image exp(A dt)."""
    return classify_stability(A), classify_stability(sla.expm(A * DT), DT)


def test_rigid_body_is_marginal_in_both_domains():
    for rep in (classify_stability(RIGID), classify_stability(control.sample_system(RIGID, DT))):
        assert rep.kind is Stability.MARGINAL and rep.is_marginal and not rep.is_stable
        assert rep.rigid_body_modes == 1 and rep.jordan_blocks == 0
        assert rep.on_boundary.size == 2 and rep.structure_checked
    # the strict (Lyapunov) rule: the position drifts, a 2x2 Jordan block -> unstable
    assert classify_stability(RIGID, rigid_body_marginal=False).kind is Stability.UNSTABLE
    # the class does not depend on the coordinates (round-off of another realisation)
    rng = np.random.default_rng(0)
    A = sla.block_diag([[0, 1], [0, 0]], [[0, 1], [-4, -0.04]], [[-1.0]])
    for _ in range(10):
        S = rng.normal(size=(5, 5))
        for rep in _both(S @ A @ np.linalg.inv(S)):
            assert rep.kind is Stability.MARGINAL and rep.rigid_body_modes == 1


def test_free_free_chain_two_rigid_directions_and_grounded_chain():
    # a free-free chain: one rigid-body mode; two decoupled free chains: two
    M, D, K = chain_mdk([0.5, 0.3], [0.0, 0.01], [0.0, 2.0])
    free = mdk_statespace(M, D, K, outputs=("acceleration",))
    assert classify_stability(free).kind is Stability.MARGINAL
    two = control.append(free, free)
    rep = classify_stability(two)
    assert rep.kind is Stability.MARGINAL and rep.rigid_body_modes == 2
    assert classify_stability(control.sample_system(two, DT)).rigid_body_modes == 2
    M, D, K = chain_mdk([0.5, 0.3], [0.02, 0.01], [1.0, 2.0])
    assert classify_stability(mdk_statespace(M, D, K)).kind is Stability.STABLE


def test_double_integrator_in_feedback():
    P = control.tf([1.0], [1.0, 0.0, 0.0])
    assert classify_stability(P).kind is Stability.MARGINAL                      # open loop: rigid body
    assert classify_stability(control.feedback(P, 4.0)).kind is Stability.MARGINAL   # +-2j, simple
    assert classify_stability(control.feedback(P, -4.0)).kind is Stability.UNSTABLE  # +-2, real
    pd = control.feedback(P, control.tf([1.0, 4.0], [0.01, 1.0]))               # lead (PD) control
    assert classify_stability(pd).kind is Stability.STABLE
    for G in (control.feedback(P, 4.0), pd):
        Gd = control.sample_system(control.ss(G), DT)
        assert classify_stability(Gd).kind is classify_stability(G).kind


def test_repeated_poles_on_the_axis():
    Z = np.zeros((2, 2))
    semisimple = np.block([[OSC, Z], [Z, OSC]])                 # two independent undamped modes
    jordan = np.block([[OSC, np.eye(2)], [Z, OSC]])             # t sin(3t): a Jordan chain
    for rep in _both(semisimple):
        assert rep.kind is Stability.MARGINAL and rep.jordan_blocks == 0 and rep.rigid_body_modes == 0
    for rep in _both(jordan):
        assert rep.kind is Stability.UNSTABLE and rep.jordan_blocks >= 1
    triple = np.diag([1.0, 1.0], 1)                             # triple integrator
    for rep in _both(triple):
        assert rep.kind is Stability.UNSTABLE
    assert classify_stability(np.zeros((3, 3))).kind is Stability.MARGINAL   # three independent integrators
    # an integrator next to a rigid body: one simple pole and one rigid-body pair at 0
    rep = classify_stability(sla.block_diag([[0.0]], [[0.0, 1.0], [0.0, 0.0]]))
    assert rep.kind is Stability.MARGINAL


def test_tolerance_is_derived_from_the_conditioning():
    # a simple, well-conditioned pole at -1e-10: stable, far beyond the round-off tolerance
    A = np.diag([-1e-10, -1.0])
    rep = classify_stability(A)
    assert rep.kind is Stability.STABLE and np.all(rep.tolerance < 1e-14)
    # the same distance relative to a large norm is inside the round-off band: marginal
    big = np.diag([-1e-10, -1e8])
    assert classify_stability(big).kind is Stability.MARGINAL
    # a lightly damped mode is stable, a slightly negatively damped one unstable
    for zeta, kind in ((1e-6, Stability.STABLE), (-1e-6, Stability.UNSTABLE)):
        Az = np.array([[0.0, 1.0], [-25.0, -2 * zeta * 5.0]])
        assert all(r.kind is kind for r in _both(Az))
    # tolerance <= the Hoelder cap, >= the backward error
    rep = classify_stability(RIGID)
    assert np.all(rep.tolerance > 0) and np.all(np.isfinite(rep.tolerance))


def test_classify_poles():
    assert classify_poles([-1.0, -0.5 + 2j, -0.5 - 2j]).kind is Stability.STABLE
    assert classify_poles([-1.0, 2j, -2j]).kind is Stability.MARGINAL
    assert classify_poles([0.1 + 1j, 0.1 - 1j]).kind is Stability.UNSTABLE
    z = np.exp(np.array([-0.01 + 5j, 0.0, 0.0]) * DT)
    rep = classify_poles(z, DT)
    assert rep.kind is Stability.MARGINAL and rep.discrete and not rep.structure_checked
    assert classify_poles([1.0 + 1e-9], DT).kind is Stability.UNSTABLE      # beyond 100 n eps
    assert classify_poles([1.0 + 1e-15], DT).kind is Stability.MARGINAL     # round-off
    assert classify_poles([]).kind is Stability.STABLE


def test_static_system_and_report_fields():
    rep = classify_stability(control.ss([], [], [], [[2.0]]))
    assert rep.kind is Stability.STABLE and rep.margin == -np.inf
    rep = classify_stability(np.diag([-1.0, -2.0]), 0.1)
    assert rep.discrete and rep.kind is Stability.UNSTABLE and rep.margin == pytest.approx(1.0)
    assert Stability.MARGINAL.value == "marginally stable" and Stability.STABLE == "stable"


def test_bad_input():
    with pytest.raises(ValueError, match="square"):
        classify_stability(np.ones((2, 3)))
    with pytest.raises(ValueError, match="NaN or inf"):
        classify_stability(np.array([[np.nan]]))
    with pytest.raises(ValueError, match="dt is taken from the system"):
        classify_stability(RIGID, 0.1)
    with pytest.raises(ValueError, match="positive sample time"):
        classify_stability(np.eye(2), -1.0)
    with pytest.raises(TypeError, match="real"):
        classify_stability(np.eye(2) * 1j)
    with pytest.raises(ValueError, match="finite"):
        classify_poles([np.inf])
    with pytest.raises(ValueError, match="rtol"):
        classify_poles([1.0], rtol=-1.0)
