"""Tests for cfs_support.hinf: H-infinity synthesis with checks (thesis 6.3.1, 6.5.3, eq. 6.3).

Independent references: control.hinfsyn / SLICOT SB10AD (controller, own gamma
search), scipy.linalg.solve_continuous_are (X_inf, Y_inf by the extended
pencil, not the Hamiltonian Schur form) and SLICOT AB13DD norms.
"""
import warnings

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


# --------------------------------------------------------------------- scale invariance (issue 13)
def _transform(P, nmeas, ncon, T=None, su=None, sy=None, Qw=None, Qz=None, z_scale=1.0, w_scale=1.0):
    """The same H-infinity problem in other units: x = T x', u = su u', y' = sy y, w = Qw w', z' = Qz z,
    then z' -> z_scale z', w' -> w' / w_scale (a level gamma becomes z_scale * w_scale * gamma)."""
    A, B1, B2, C1, C2, D11, D12, D21, D22 = hinf.partition_plant(P, nmeas, ncon)
    if T is not None:
        Ti = np.linalg.inv(T)
        A, B1, B2, C1, C2 = Ti @ A @ T, Ti @ B1, Ti @ B2, C1 @ T, C2 @ T
    if su is not None:
        B2, D12, D22 = B2 @ su, D12 @ su, D22 @ su
    if sy is not None:
        C2, D21, D22 = sy @ C2, sy @ D21, sy @ D22
    if Qw is not None:
        B1, D11, D21 = B1 @ Qw, D11 @ Qw, D21 @ Qw
    if Qz is not None:
        C1, D11, D12 = Qz @ C1, Qz @ D11, Qz @ D12
    B1, D11, D21 = B1 * w_scale, D11 * w_scale, D21 * w_scale
    C1, D11, D12 = C1 * z_scale, D11 * z_scale, D12 * z_scale
    return control.StateSpace(A, np.hstack([B1, B2]), np.vstack([C1, C2]), np.block([[D11, D12], [D21, D22]]))


def _orth(rng, n):
    return np.linalg.qr(rng.normal(size=(n, n)))[0]


@pytest.fixture(scope="module")
def flex2():
    S = synthesis_setup(flex_plant(n=2, accel=True), delay=1.5 / 200)
    return S.P, S.nmeas, S.ncon


RTOL_BISECT = 1e-8
# gamma_opt is the upper end of a bisection bracket of relative width RTOL_BISECT; the same
# problem in other units moves the feasibility boundary only by rounding of the (balanced,
# power-of-two scaled) data, far below the bracket, so two answers differ by at most a few
# brackets: tolerance 10 * RTOL_BISECT.
INV_TOL = 10 * RTOL_BISECT


@pytest.mark.parametrize("which", ["small", "flex2"])
@pytest.mark.parametrize("decades", [3, 6])
def test_gamma_opt_invariant_under_units(which, decades, flex2):
    """gamma_opt unchanged under state similarity x = Q diag(d) x' and diagonal scalings of u and y
    spread over 2 * decades decades, and under orthogonal transformations of w and z; it scales by
    z_scale * w_scale under scalar scalings of z and w (here over 2 * decades decades)."""
    P, nm, nc = (small_problem()[0], 1, 1) if which == "small" else flex2
    rng = np.random.default_rng(decades)
    g0, _ = hinf.hinf_gamma_opt(P, nm, nc, rtol=RTOL_BISECT)
    n, m1, p1 = P.nstates, P.ninputs - nc, P.noutputs - nm
    d = 10.0 ** rng.uniform(-decades, decades, n)
    cases = {
        "state": (dict(T=_orth(rng, n) @ np.diag(d)), 1.0),
        "dense state (cond ~ 30)": (dict(T=np.eye(n) + 0.3 * rng.normal(size=(n, n))), 1.0),
        "u": (dict(su=np.diag(10.0 ** rng.uniform(-decades, decades, nc))), 1.0),
        "u mixed": (dict(su=_orth(rng, nc) @ np.diag(10.0 ** rng.uniform(-decades, decades, nc))), 1.0),
        "y": (dict(sy=np.diag(10.0 ** rng.uniform(-decades, decades, nm))), 1.0),
        "w, z orthogonal": (dict(Qw=_orth(rng, m1), Qz=_orth(rng, p1)), 1.0),
        "z up, w down": (dict(z_scale=10.0 ** decades, w_scale=10.0 ** -decades * 3.0), 3.0),
        "z down": (dict(z_scale=10.0 ** -decades), 10.0 ** -decades),
    }
    for name, (kw, factor) in cases.items():
        g, _ = hinf.hinf_gamma_opt(_transform(P, nm, nc, **kw), nm, nc, rtol=RTOL_BISECT)
        assert g / factor == pytest.approx(g0, rel=INV_TOL), name


def test_without_balancing_the_units_matter():
    """The same problems with balance=False: the answer moves with the units (what issue 13 reported)."""
    P, _ = small_problem()
    g0, _ = hinf.hinf_gamma_opt(P, 1, 1, rtol=RTOL_BISECT)
    Pu = _transform(P, 1, 1, T=np.diag([1e-6, 1.0]))
    g_bal, _ = hinf.hinf_gamma_opt(Pu, 1, 1, rtol=RTOL_BISECT)
    g_raw, _ = hinf.hinf_gamma_opt(Pu, 1, 1, rtol=RTOL_BISECT, balance=False)
    assert g_bal == pytest.approx(g0, rel=INV_TOL)
    assert abs(g_raw / g0 - 1) > 0.01


def test_controller_follows_the_units():
    """At a fixed gamma the controller of the rescaled problem is the rescaled controller,
    K' = su^-1 K sy^-1, and X_inf, Y_inf transform as T' X T and T^-1 Y T^-T."""
    P, _ = small_problem()
    g = 1.2 * hinf.hinf_gamma_opt(P, 1, 1)[0]
    su, sy, T = np.array([[1e-5]]), np.array([[1e4]]), np.diag([1e3, 1e-2])
    Pt = _transform(P, 1, 1, T=T, su=su, sy=sy)
    r0 = hinfsyn_checked(P, 1, 1, gamma=g)
    rt = hinfsyn_checked(Pt, 1, 1, gamma=g)
    w = np.logspace(-2, 3, 30)
    K0 = r0.K(1j * w).ravel()
    Kt = rt.K(1j * w).ravel() * su[0, 0] * sy[0, 0]
    # SB10AD's controller is a smooth function of the (balanced) data: agreement to ~1e-8 relative
    assert np.abs(Kt - K0).max() < 1e-7 * np.abs(K0).max()
    assert np.allclose(T.T @ r0.X @ T, rt.X, rtol=1e-7, atol=1e-9 * np.abs(rt.X).max())
    Ti = np.linalg.inv(T)
    assert np.allclose(Ti @ r0.Y @ Ti.T, rt.Y, rtol=1e-7, atol=1e-9 * np.abs(rt.Y).max())
    assert rt.rho == pytest.approx(r0.rho, rel=1e-7)
    assert rt.clnorm == pytest.approx(r0.clnorm, rel=1e-5)   # AB13DD tolerance 1e-6


@pytest.mark.parametrize("c", [1e5, 3e5, 1e6, 1e8])
def test_issue_13_badly_scaled_plant(c):
    """Issue 13: the 2-state problem with B = [B1 B2] multiplied by c.  (Not an invariance: the
    problem itself changes with c; gamma_opt tends to a limit ~2.61.)  gamma_opt must be a lower
    bound on what any controller achieves -- here the controller of control.hinfsyn (SB10AD's own
    search, on the unbalanced data) and our own -- and must be achieved."""
    P0, _ = small_problem()
    P = control.StateSpace(P0.A, P0.B * c, P0.C, P0.D)
    with warnings.catch_warnings():
        warnings.simplefilter("error", hinf.HinfAccuracyWarning)
        res = hinfsyn_checked(P, 1, 1, gamma_tol=1e-6)
    assert res.achieved_ok
    # SB10AD's controller from the raw data misses the level here; the balanced one is kept
    assert res.controller_from_balanced
    assert res.gamma_opt * (1 - 1e-6) <= res.clnorm * (1 + 1e-5) and res.clnorm <= res.gamma * (1 + 1e-5)
    _, CL_ref, _, _ = control.hinfsyn(P, 1, 1)
    assert res.gamma_opt <= hinf.hinf_norm(CL_ref) * (1 + 1e-5)
    # SB10AD (on the balanced data) itself rejects a level 0.1 % below gamma_opt
    S = res.scaling
    with pytest.raises(ValueError, match="SB10AD failed"):
        hinf.sb10ad_synthesis(S.P, 1, 1, S.gain * res.gamma_opt * 0.999)
    assert 2.5 < res.gamma_opt < 2.7


def test_issue_13_at_1e6_was_wrong_without_balancing():
    """The reported failure, reproduced with balance=False: gamma_opt ~ 939 while the controller
    achieves ~4.4; the achieved-norm check says so (HinfAccuracyWarning, achieved_ok False)."""
    P0, _ = small_problem()
    P = control.StateSpace(P0.A, P0.B * 1e6, P0.C, P0.D)
    with pytest.warns(hinf.HinfAccuracyWarning, match="not a lower bound"):
        res = hinfsyn_checked(P, 1, 1, balance=False)
    assert not res.achieved_ok and res.gamma_opt > 100 * res.clnorm
    ric = hinf_riccati(P, 1, 1, 5.0, balance=False)
    assert not ric.feasible and "not positive semidefinite" in ric.reason
    assert hinf_riccati(P, 1, 1, 5.0).feasible


def test_agreement_with_sb10ad_on_well_scaled_problems(flex2):
    """Where SB10AD's own tests are reliable (well-scaled data), its job=4 verdicts bracket gamma_opt."""
    for P, nm, nc in ((small_problem()[0], 1, 1), flex2):
        g, _ = hinf.hinf_gamma_opt(P, nm, nc, rtol=1e-6)
        hinf.sb10ad_synthesis(P, nm, nc, 1.001 * g)
        with pytest.raises(ValueError, match="SB10AD failed"):
            hinf.sb10ad_synthesis(P, nm, nc, 0.999 * g)


def test_balance_plant_is_exact_and_consistent(flex2):
    """The scaled plant is the same problem: same frequency response after undoing the
    power-of-two scalings, and the Hamiltonians map back to those of the original."""
    P, nm, nc = flex2
    S = hinf.balance_plant(P, nm, nc)
    assert np.all(np.log2(S.t) == np.round(np.log2(S.t)))
    w = np.array([0.3, 7.0, 120.0])
    Hs = np.moveaxis(S.P(1j * w), -1, 0)
    H = np.moveaxis(P(1j * w), -1, 0)
    m1, p1 = P.ninputs - nc, P.noutputs - nm
    Lout = np.diag(np.r_[np.full(p1, S.z_scale), np.diag(S.Ly)])
    Rin = np.diag(np.r_[np.full(m1, S.w_scale), np.diag(S.Ru)])
    assert np.allclose(Hs, Lout @ H @ Rin, rtol=1e-12, atol=1e-12 * np.abs(Hs).max())
    g = 2.0 * hinf.hinf_gamma_opt(P, nm, nc)[0]
    Hx, Jy = hinf_hamiltonians(P, nm, nc, g)
    Hxs, Jys = hinf_hamiltonians(S.P, nm, nc, S.gain * g)
    assert np.allclose(S.H_original(Hxs), Hx, rtol=1e-9, atol=1e-9 * np.abs(Hx).max())
    assert np.allclose(S.J_original(Jys), Jy, rtol=1e-9, atol=1e-9 * np.abs(Jy).max())


# --------------------------------------------------------------------- achieved-norm check
def test_achieved_norm_check_fires_on_a_broken_controller(monkeypatch):
    """A controller that does not achieve the level (SB10AD's, deliberately mis-scaled by 3)
    is reported: HinfAccuracyWarning naming the norm and gamma, achieved_ok False."""
    P, _ = small_problem()
    good = hinf.sb10ad_synthesis

    def broken(Pp, nmeas, ncon, gamma, job=4, gtol=0.0):
        gam, K, CL, rcond = good(Pp, nmeas, ncon, gamma, job, gtol)
        return gam, 3.0 * K, CL, rcond

    g = 1.01 * hinf.hinf_gamma_opt(P, 1, 1)[0]
    monkeypatch.setattr(hinf, "sb10ad_synthesis", broken)
    with pytest.warns(hinf.HinfAccuracyWarning, match=r"exceeds gamma"):
        res = hinfsyn_checked(P, 1, 1, gamma=g)
    assert not res.achieved_ok
    assert res.clnorm > g * (1 + hinf.NORM_RTOL)


def test_achieved_norm_check_is_silent_when_right(flex2):
    P, nm, nc = flex2
    with warnings.catch_warnings():
        warnings.simplefilter("error", hinf.HinfAccuracyWarning)
        res = hinfsyn_checked(P, nm, nc)
        res45 = hinfsyn_checked(P, nm, nc, rho_max=0.45)
    assert res.achieved_ok and res45.achieved_ok and res45.rho <= 0.45
    # well-scaled data: SB10AD's controller from the original data passes and is kept
    assert not res.controller_from_balanced and not res45.controller_from_balanced


# --------------------------------------------------------------------- gamma-like arguments
@pytest.mark.parametrize("bad, err", [("2", TypeError), (None, TypeError), (1 + 2j, TypeError),
                                      (np.nan, ValueError), (-1.0, ValueError), (0.0, ValueError),
                                      (np.inf, ValueError), (True, TypeError), ([2.0], TypeError)])
def test_gamma_like_arguments_give_named_errors(bad, err):
    P, _ = small_problem()
    if bad is None:
        calls = [lambda: hinf.check_gamma(None), lambda: hinf_riccati(P, 1, 1, None),
                 lambda: hinfsyn_checked(P, 1, 1, gamma_factor=None)]
    else:
        calls = [lambda: hinfsyn_checked(P, 1, 1, gamma=bad), lambda: hinf_riccati(P, 1, 1, bad),
                 lambda: hinf_hamiltonians(P, 1, 1, bad), lambda: hinf.check_gamma(bad)]
    for call in calls:
        with pytest.raises(err, match="gamma"):
            call()
    for kw in ("gamma_factor", "rho_max", "gamma_tol"):
        with pytest.raises((TypeError, ValueError), match=kw):
            hinfsyn_checked(P, 1, 1, **{kw: bad if bad is not None else "x"})
    with pytest.raises((TypeError, ValueError), match="rtol|gamma_max"):
        hinf.hinf_gamma_opt(P, 1, 1, rtol=bad if bad is not None else "x")
    with pytest.raises((TypeError, ValueError), match="gamma_max"):
        hinf.hinf_gamma_opt(P, 1, 1, gamma_max=bad if bad is not None else "x")
    with pytest.raises((TypeError, ValueError), match="psd_tol"):
        hinf_riccati(P, 1, 1, 2.0, psd_tol=bad if bad not in (0.0, None) else "x")


def test_gamma_arrays():
    assert hinf.check_gamma_array([1, 2.5]).tolist() == [1.0, 2.5]
    with pytest.raises(TypeError, match="gammas must be real numbers"):
        hinf.check_gamma_array(["2", "3"])
    with pytest.raises(ValueError, match="positive finite"):
        hinf.check_gamma_array([1.0, np.nan])
    assert hinf.check_positive(1.0, "x", minimum=1.0, inclusive=True) == 1.0
    with pytest.raises(ValueError, match="x must be > 1"):
        hinf.check_positive(1.0, "x", minimum=1.0)


def test_d11_inertia_condition_blockwise():
    """R, Rt have the right inertia iff gamma > ||(I - D12 D12^+) D11|| and > ||D11 (I - D21^+ D21)||
    (here both 0.5); the blockwise test holds however large gamma is against a small D12, where the
    eigenvalues of R (entries ~gamma^2 next to ~|D12|^2) cannot resolve the inertia."""
    P, _ = small_problem()
    D = np.array(P.D)
    D[0, 0] = 0.5
    P11 = control.StateSpace(P.A, P.B, P.C, D)
    hinf_hamiltonians(P11, 1, 1, 0.5 * (1 + 1e-9))
    with pytest.raises(ValueError, match=r"wrong inertia .*0\.5\): gamma too small for D11"):
        hinf_hamiltonians(P11, 1, 1, 0.5 * (1 - 1e-9))
    D = np.array(P.D)
    D[:2, 2:] *= 1e-9                    # control effort weight 1e-9: D12 = [0; 1e-9]
    Psmall = control.StateSpace(P.A, P.B, P.C, D)
    H, J = hinf_hamiltonians(Psmall, 1, 1, 1e3)
    assert np.all(np.isfinite(H)) and np.all(np.isfinite(J))
    A, B1, B2, C1, C2, D11, D12, D21, D22 = hinf.partition_plant(Psmall, 1, 1)
    R = np.block([[D11, D12]]).T @ np.block([[D11, D12]]) - np.diag([1e6, 1e6, 0.0])
    ev = np.linalg.eigvalsh(R)
    assert np.min(np.abs(ev)) <= 1e-12 * np.abs(ev).max()   # what the eigenvalue test could not resolve
    D = np.array(P.D)
    D[:2, 2:] = 0.0
    with pytest.raises(ValueError, match="D12 is not of full column rank"):
        hinf_hamiltonians(control.StateSpace(P.A, P.B, P.C, D), 1, 1, 2.0)
