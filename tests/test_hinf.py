"""Tests for cfs_support.hinf: H-infinity synthesis with checks (thesis 6.3.1, 6.5.3, eq. 6.3).

Independent references: control.hinfsyn / SLICOT SB10AD (controller, own gamma
search), scipy.linalg.solve_continuous_are (X_inf, Y_inf by the extended
pencil, not the Hamiltonian Schur form) and SLICOT AB13DD norms.
"""
import numpy as np
import pytest
import scipy.linalg
import control

from cfs_support import hinf
from cfs_support.hinf import (
    check_hinf_assumptions, hinf_hamiltonians, hinf_riccati, hinfsyn_checked,
)
from cfs_support.synthesis import synthesis_setup

from _plants import flex_plant, small_problem


@pytest.fixture(scope="module")
def setup3():
    return synthesis_setup(flex_plant(), disturbance_gain=10.0, delay=1.5 / 200)



# --------------------------------------------------------------------- assumptions
def _never_call_slicot(monkeypatch):
    import slycot

    def boom(*a, **k):  # pragma: no cover - must not be reached
        raise AssertionError("SLICOT SB10AD was called")

    monkeypatch.setattr(slycot, "sb10ad", boom)


def test_rank_deficient_D12_is_caught_before_slicot(monkeypatch):
    _never_call_slicot(monkeypatch)
    P, (A, B1, B2, C1, C2, D12, D21) = small_problem()
    D = np.array(P.D)
    D[:2, 2] = 0.0  # D12 = 0
    Pbad = control.StateSpace(P.A, P.B, P.C, D)
    with pytest.raises(ValueError, match=r"D12 \(2x1\) is rank deficient: rank 0 < 1"):
        hinfsyn_checked(Pbad, 1, 1)


def test_rank_deficient_D21_is_caught_before_slicot(monkeypatch, setup3):
    _never_call_slicot(monkeypatch)
    S = setup3
    D = np.array(S.P.D)
    D[S.output_groups["y"], :S.n_w] = 0.0   # no noise, no direct feedthrough
    D[S.output_groups["y"], S.input_groups["n"].start] = 1.0  # rank 1 of 3
    Pbad = control.StateSpace(S.P.A, S.P.B, S.P.C, D)
    with pytest.raises(ValueError, match=r"D21 \(3x12\) is rank deficient: rank 1 < 3"):
        hinfsyn_checked(Pbad, S.nmeas, S.ncon)


def test_stabilisability_and_axis_zero_checks():
    # (A, B2) not stabilisable: unstable mode 1 not reached by u
    A = np.diag([1.0, -1.0])
    P = control.StateSpace(A, np.array([[1.0, 0.0], [0.0, 1.0]]), np.array([[1.0, 1.0], [1.0, 1.0]]),
                           np.array([[0.0, 1.0], [1.0, 0.0]]))
    with pytest.raises(ValueError, match="not stabilisable"):
        check_hinf_assumptions(P, 1, 1)
    # P12 = s/(s+1) has an invariant zero at s = 0 on the imaginary axis (A3)
    P = control.StateSpace([[-1.0]], [[1.0, 1.0]], [[-1.0], [1.0]], [[0.0, 1.0], [1.0, 0.0]])
    with pytest.raises(ValueError, match=r"\(A3\)"):
        check_hinf_assumptions(P, 1, 1)
    # dual: P21 = s/(s+1) -> (A4)
    P = control.StateSpace([[-1.0]], [[1.0, 1.0]], [[1.0], [-1.0]], [[0.0, 1.0], [1.0, 0.0]])
    with pytest.raises(ValueError, match=r"\(A4\)"):
        check_hinf_assumptions(P, 1, 1)
    with pytest.raises(ValueError, match="ncon"):
        check_hinf_assumptions(P, 1, 0)


# --------------------------------------------------------------------- synthesis
def test_gamma_matches_control_hinfsyn():
    """Accelerometer plant with the thesis defaults: our bisection gamma agrees
    with control.hinfsyn (SB10AD's own search) to the bisection tolerance."""
    S = synthesis_setup(flex_plant(n=2, accel=True), delay=1.5 / 200)
    res = hinfsyn_checked(S.P, S.nmeas, S.ncon)
    K, CL, gam, rcond = control.hinfsyn(S.P, S.nmeas, S.ncon)
    assert np.isclose(res.gamma_opt, gam, rtol=2e-4)
    assert np.isclose(res.clnorm, hinf.hinf_norm(CL), rtol=2e-4)
    # closed loop is stable and its H-inf norm does not exceed gamma
    assert np.max(np.linalg.eigvals(res.CL.A).real) < 0
    assert res.clnorm <= res.gamma * (1 + 1e-6)
    assert 0 < res.rho < 1


def test_gamma_opt_is_a_true_lower_bound(setup3):
    """gamma_opt is achieved (closed-loop norm) and SB10AD (job=4) itself
    rejects 0.99 * gamma_opt."""
    S = setup3
    res = hinfsyn_checked(S.P, S.nmeas, S.ncon)
    assert res.clnorm >= res.gamma_opt * (1 - 1e-3)
    assert res.clnorm <= res.gamma * (1 + 1e-6)
    with pytest.raises(ValueError, match="SB10AD failed"):
        hinf.sb10ad_synthesis(S.P, S.nmeas, S.ncon, 0.99 * res.gamma_opt, job=4)
    # and a fixed gamma below the optimum is rejected before SLICOT
    with pytest.raises(ValueError, match="infeasible"):
        hinfsyn_checked(S.P, S.nmeas, S.ncon, gamma=0.99 * res.gamma_opt)


def test_riccati_from_hamiltonian_matches_scipy_are(setup3):
    """X_inf, Y_inf (with D11 != 0, general D12/D21) vs scipy's indefinite ARE."""
    S = setup3
    P = S.P
    g = 1.3 * hinfsyn_checked(S.P, S.nmeas, S.ncon).gamma_opt
    ric = hinf_riccati(P, S.nmeas, S.ncon, g)
    assert ric.feasible
    A, B1, B2, C1, C2, D11, D12, D21, D22 = hinf.partition_plant(P, S.nmeas, S.ncon)
    m1, p1 = B1.shape[1], C1.shape[0]
    B, C = np.hstack([B1, B2]), np.vstack([C1, C2])
    D1d, Dd1 = np.hstack([D11, D12]), np.vstack([D11, D21])
    R = D1d.T @ D1d - scipy.linalg.block_diag(g ** 2 * np.eye(m1), np.zeros((S.ncon,) * 2))
    X = scipy.linalg.solve_continuous_are(A, B, C1.T @ C1, R, s=C1.T @ D1d)
    Rt = Dd1 @ Dd1.T - scipy.linalg.block_diag(g ** 2 * np.eye(p1), np.zeros((S.nmeas,) * 2))
    Y = scipy.linalg.solve_continuous_are(A.T, C.T, B1 @ B1.T, Rt, s=B1 @ Dd1.T)
    assert np.allclose(ric.X, X, rtol=1e-6, atol=1e-8 * np.abs(X).max())
    assert np.allclose(ric.Y, Y, rtol=1e-6, atol=1e-8 * np.abs(Y).max())
    assert np.isclose(ric.rho, np.max(np.abs(np.linalg.eigvals(X @ Y))) / g ** 2, rtol=1e-6)
    # the Hamiltonian's stable subspace is spanned by [I; X]
    H, _ = hinf_hamiltonians(P, S.nmeas, S.ncon, g)
    n = A.shape[0]
    V = np.vstack([np.eye(n), X])
    HV = H @ V
    Acl = HV[:n]
    assert np.allclose(HV[n:], X @ Acl, atol=1e-6 * np.abs(HV).max())
    assert np.max(np.linalg.eigvals(Acl).real) < 0


def test_central_controller_from_X_Y_matches_slicot():
    """Rebuild the central controller from our X_inf, Y_inf (DGKF formulas) and
    compare with SB10AD's controller at the same gamma."""
    P, (A, B1, B2, C1, C2, D12, D21) = small_problem()
    res0 = hinfsyn_checked(P, 1, 1)
    g = 1.5 * res0.gamma_opt
    res = hinfsyn_checked(P, 1, 1, gamma=g)
    X, Y = res.X, res.Y
    F = -B2.T @ X
    L = -Y @ C2.T
    Z = np.linalg.inv(np.eye(2) - Y @ X / g ** 2)
    Ak = A + B1 @ B1.T @ X / g ** 2 + B2 @ F + Z @ L @ C2
    Kc = control.StateSpace(Ak, -Z @ L, F, np.zeros((1, 1)))
    w = np.logspace(-2, 3, 40)
    assert np.allclose(Kc(1j * w), res.K(1j * w), rtol=1e-6, atol=1e-9)
    # gamma below the optimum is rejected with a clear message
    with pytest.raises(ValueError, match="infeasible"):
        hinfsyn_checked(P, 1, 1, gamma=0.9 * res0.gamma_opt)


def test_rho_max_backs_gamma_off(setup3):
    S = setup3
    res = hinfsyn_checked(S.P, S.nmeas, S.ncon, rho_max=0.3)
    assert res.rho <= 0.3
    assert res.gamma > res.gamma_opt
    ric = hinf_riccati(S.P, S.nmeas, S.ncon, res.gamma * 0.99)
    assert (not ric.feasible) or ric.rho > 0.3 * 0.98  # near-minimal gamma for rho_max
    with pytest.raises(ValueError, match="rho_max"):
        hinfsyn_checked(S.P, S.nmeas, S.ncon, rho_max=1.5)
    with pytest.raises(ValueError, match="gamma_factor"):
        hinfsyn_checked(S.P, S.nmeas, S.ncon, gamma_factor=0.5)



def test_hinfsyn_bad_plant_inputs(setup3):
    S = setup3
    A = np.array(S.P.A)
    A[0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        hinfsyn_checked(control.StateSpace(A, S.P.B, S.P.C, S.P.D), S.nmeas, S.ncon)
    with pytest.raises(ValueError, match="nmeas"):
        hinfsyn_checked(S.P, 0, 3)
    with pytest.raises(ValueError, match="D21 is 3x2"):
        hinfsyn_checked(control.StateSpace(S.P.A, S.P.B[:, -5:], S.P.C, S.P.D[:, -5:]), 3, 3)
    with pytest.raises(TypeError, match="StateSpace"):
        hinfsyn_checked(np.eye(3), 1, 1)
