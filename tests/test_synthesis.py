"""Tests for cfs_support.synthesis (thesis 6.4-6.5, Figs. 6.9-6.10)."""
import numpy as np
import pytest
import scipy.linalg
import control

from cfs_support import synthesis as syn
from cfs_support.synthesis import (
    DeltaBlock, additive_weight, check_hinf_assumptions, delay_model, disturbance_weight,
    hinf_hamiltonians, hinf_riccati, hinfsyn_checked, synthesis_setup,
)

from _plants import flex_plant




@pytest.fixture(scope="module")
def setup3():
    return synthesis_setup(flex_plant(), disturbance_gain=10.0, delay=1.5 / 200)


def small_problem():
    """Normalised 2-state problem: D11=0, D12'[C1 D12]=[0 I], D21[B1' D21']=[0 I], D22=0."""
    A = np.array([[0.0, 1.0], [-4.0, -0.4]])
    B1 = np.array([[0.0, 0.0], [1.0, 0.0]])
    B2 = np.array([[0.0], [1.0]])
    C1 = np.array([[1.0, 0.0], [0.0, 0.0]])
    D12 = np.array([[0.0], [1.0]])
    C2 = np.array([[1.0, 0.0]])
    D21 = np.array([[0.0, 1.0]])
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    D = np.block([[np.zeros((2, 2)), D12], [D21, np.zeros((1, 1))]])
    return control.StateSpace(A, B, C, D), (A, B1, B2, C1, C2, D12, D21)


# --------------------------------------------------------------------- weights
def test_additive_weight_eq_6_7_and_6_8():
    w = np.array([1.0, 50.0, 250.0, 1e4])
    W = additive_weight(0.06)
    Wt = additive_weight(0.06, split=False)
    expect = np.sqrt(0.06) * np.abs(1j * w + 50) / np.abs(1j * w + 250)
    assert np.allclose(np.abs(W(1j * w)).ravel(), expect, rtol=1e-12)
    assert np.allclose(np.abs(Wt(1j * w)).ravel(), expect ** 2, rtol=1e-12)
    # low-frequency level 0.06*(50/250)^2, high-frequency level 0.06 (Fig. 6.6)
    assert np.isclose(abs(Wt(0j)[0, 0] if np.ndim(Wt(0j)) else Wt(0j)), 0.06 * 0.04, rtol=1e-12)


def test_disturbance_weight_integrations():
    for k in (0, 1, 2):
        W = disturbance_weight(k, gain=3.0, corner=0.5)
        wv = np.array([10.0, 100.0])
        mag = np.abs(W(1j * wv)).ravel()
        assert np.allclose(mag, 3.0 / np.abs(1j * wv + 0.5) ** k)
    with pytest.raises(ValueError, match="n_integrators"):
        disturbance_weight(3)
    with pytest.raises(ValueError, match="corner"):
        disturbance_weight(1, corner=0.0)


def test_delay_model_is_allpass_pade():
    P = delay_model(1.5 / 200, 2)
    w = np.logspace(0, 3, 5)
    assert np.allclose(np.abs(P(1j * w)).ravel(), 1.0)
    num, den = control.pade(1.5 / 200, 2)
    assert np.allclose(P(1j * w).ravel(), control.tf(num, den)(1j * w).ravel())
    with pytest.raises(ValueError, match="delay"):
        delay_model(-1.0)


# --------------------------------------------------------------------- setup
def test_setup_block_sizes_add_up(setup3):
    S = setup3
    assert sum(b.n_out for b in S.blocks) == S.P.ninputs - S.ncon
    assert sum(b.n_in for b in S.blocks) == S.P.noutputs - S.nmeas
    assert [b.name for b in S.blocks] == ["additive", "multiplicative", "performance"]
    assert [b.mussv for b in S.blocks] == [[3, 3], [3, 3], [6, 6]]
    # block slices tile w and z in order
    sl = S.block_slices()
    assert sl[0] == (S.output_groups["z_add"], S.input_groups["w_add"])
    assert sl[-1][0] == slice(S.output_groups["e"].start, S.output_groups["z_u"].stop)
    assert len(S.input_names) == S.P.ninputs and len(S.output_names) == S.P.noutputs
    # states: plant 6 + Pade 2x3 + additive weights 3 in + 3 out
    assert S.P.nstates == 6 + 6 + 6


def test_setup_channels_have_the_thesis_meaning(setup3):
    """Check individual channels of P against the pieces (Fig. 6.9 wiring)."""
    S, G = setup3, flex_plant()
    w = np.array([0.7, 3.0, 40.0])
    H = np.moveaxis(S.P(1j * w), -1, 0)
    ig, og = S.input_groups, S.output_groups
    Gf = np.moveaxis(G(1j * w), -1, 0)
    Wa = additive_weight(0.06)(1j * w).ravel()
    Wd = disturbance_weight(0, 10.0)(1j * w).ravel()
    pade = delay_model(1.5 / 200)(1j * w).ravel()
    # z_u = 0.1 u ; z_add = Wa u
    assert np.allclose(H[:, og["z_u"], ig["u"]], 0.1 * np.eye(3))
    assert np.allclose(H[:, og["z_add"], ig["u"]], Wa[:, None, None] * np.eye(3))
    # y from u: G * pade (nominal P22), y from n: 0.01 I
    assert np.allclose(H[:, og["y"], ig["u"]], Gf * pade[:, None, None])
    assert np.allclose(H[:, og["y"], ig["n"]], 0.01 * np.eye(3))
    # e from d: G * Wd ; e from w_add: Wa ; z_mult from d: sqrt(.06) G Wd
    assert np.allclose(H[:, og["e"], ig["d"]], Gf * Wd[:, None, None])
    assert np.allclose(H[:, og["e"], ig["w_add"]], Wa[:, None, None] * np.eye(3))
    assert np.allclose(H[:, og["z_mult"], ig["d"]], np.sqrt(0.06) * Gf * Wd[:, None, None])
    assert np.allclose(H[:, og["e"], ig["w_mult"]], np.sqrt(0.06) * np.eye(3))


def test_band_emphasis_weight_shape():
    Wb = syn.band_emphasis_weight(14.0, 5.0, 0.3)
    mag = lambda w: float(np.abs(np.squeeze(Wb(1j * w))))   # noqa: E731
    assert mag(14.0) == pytest.approx(5.0, rel=1e-12)
    assert mag(1e-3) == pytest.approx(1.0, rel=1e-6) and mag(1e5) == pytest.approx(1.0, rel=1e-6)
    # the bump's relative half-width is of the order of `width`: at +-40 % it is below half its peak
    assert mag(14.0 * 1.4) < 0.5 * 5.0 and mag(14.0 / 1.4) < 0.5 * 5.0
    assert mag(14.0 * 1.05) > 0.8 * 5.0
    for bad in (dict(center=0.0, gain=2.0), dict(center=10.0, gain=0.5), dict(center=10.0, gain=2.0, width=3.0)):
        with pytest.raises(ValueError, match="band_emphasis_weight"):
            syn.band_emphasis_weight(**bad)


def test_performance_weight_shapes_only_the_performance_channels(setup3):
    """With a shaped performance weight, every e-row of P is the constant-weight e-row
    times W(jw); every other channel is unchanged."""
    Wb = syn.band_emphasis_weight(6.0, 4.0, 0.4)
    S = synthesis_setup(flex_plant(), disturbance_gain=10.0, delay=1.5 / 200, performance_weight=Wb)
    w = np.array([0.7, 6.0, 40.0])
    H = np.moveaxis(S.P(1j * w), -1, 0)
    H0 = np.moveaxis(setup3.P(1j * w), -1, 0)
    og = S.output_groups
    assert S.P.nstates == setup3.P.nstates + 3 * Wb.nstates
    wv = np.squeeze(Wb(1j * w))
    assert np.allclose(H[:, og["e"], :], wv[:, None, None] * H0[:, og["e"], :])
    others = [k for k in range(S.P.noutputs) if k not in range(og["e"].start, og["e"].stop)]
    assert np.allclose(H[:, others, :], H0[:, others, :])
    with pytest.raises(ValueError, match="SISO"):
        synthesis_setup(flex_plant(), performance_weight=control.append(Wb, Wb))
    with pytest.raises(ValueError, match="stable"):
        synthesis_setup(flex_plant(), performance_weight=control.tf([1.0], [1.0, -1.0]))


def test_setup_structural_block_and_other_disturbance_input():
    G0 = flex_plant()
    # extra plant input 3 (force on mass 2) and output 3 (its displacement) as
    # the structural channels; disturbance on input 0, control on 1..2.
    B = np.hstack([G0.B, G0.B[:, [2]]])
    C = np.vstack([G0.C, G0.C[[2]]])
    D = np.zeros((4, 4))
    G = control.StateSpace(G0.A, B, C, D)
    S = synthesis_setup(G, control_inputs=[1, 2], disturbance_inputs=[0],
                        structural={"inputs": [3], "outputs": [3]}, delay=None)
    names = [b.name for b in S.blocks]
    assert names == ["additive", "multiplicative", "structural", "performance"]
    st = S.blocks[2]
    assert (st.n_in, st.n_out, st.kind) == (1, 1, "repeated_real")
    assert S.blocks[0].n_in == 2 and S.blocks[0].n_out == 3
    assert sum(b.n_out for b in S.blocks) == S.n_w
    assert sum(b.n_in for b in S.blocks) == S.n_z
    assert S.ncon == 2 and S.nmeas == 3
    # structural output channel = plant output 3 driven by disturbance weight
    wv = np.array([2.0])
    H = S.P(1j * wv)[..., 0]
    Gf = G(1j * wv)[..., 0]
    assert np.allclose(H[S.output_groups["z_struct"], S.input_groups["d"]], Gf[3, 0])
    assert np.allclose(H[S.output_groups["e"], S.input_groups["w_struct"]], Gf[:3, [3]])
    with pytest.raises(ValueError, match="structural"):
        synthesis_setup(G, control_inputs=[3], structural={"inputs": [3], "outputs": [3]})


def test_setup_bad_inputs():
    with pytest.raises(TypeError, match="StateSpace"):
        synthesis_setup(np.eye(2))
    with pytest.raises(ValueError, match="out of range"):
        synthesis_setup(flex_plant(), control_inputs=[0, 7])
    with pytest.raises(ValueError, match="noise"):
        synthesis_setup(flex_plant(), noise=0.0)
    with pytest.raises(ValueError, match="kind"):
        DeltaBlock("x", 2, 2, kind="diagonal")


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
    assert np.isclose(res.clnorm, syn._hinf_norm(CL), rtol=2e-4)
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
        syn._sb10ad(syn._ss(S.P), S.nmeas, S.ncon, 0.99 * res.gamma_opt, job=4)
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
    A, B1, B2, C1, C2, D11, D12, D21, D22 = syn._partition(P, S.nmeas, S.ncon)
    m1, p1 = B1.shape[1], C1.shape[0]
    B = np.hstack([B1, B2]); C = np.vstack([C1, C2])
    D1d = np.hstack([D11, D12]); Dd1 = np.vstack([D11, D21])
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


def test_appendix_i_full_information_hamiltonian_matches_hinf_hamiltonian():
    P, (A, B1, B2, C1, C2, D12, D21) = small_problem()
    g = 1.7
    H = syn.fi_hamiltonian(A, B1, B2, C1, D12, gamma=g)
    HX, _ = hinf_hamiltonians(P, 1, 1, g)
    assert np.allclose(H, HX)
    X = syn.riccati_from_hamiltonian(H)
    # Riccati equation (i.11), generalised with 1/gamma^2 on B1 B1^T
    At = A - B2 @ D12.T @ C1
    Pp = np.eye(2) - D12 @ D12.T
    res = X @ At + At.T @ X + C1.T @ Pp.T @ Pp @ C1 + X @ (B1 @ B1.T / g ** 2 - B2 @ B2.T) @ X
    assert np.allclose(res, 0, atol=1e-10)
    assert np.allclose(X, hinfsyn_checked(P, 1, 1, gamma=g).X)
    with pytest.raises(ValueError, match="D12"):
        syn.fi_hamiltonian(A, B1, B2, C1, 2 * D12)


def test_sensing_comparison_fig_6_2():
    Ga, Gd = syn.sensing_comparison_example()
    w = np.array([100.0, 1000.0])
    # acceleration stays flat at high frequency, displacement rolls off 40 dB/dec
    ma, md = np.abs(Ga(1j * w)).ravel(), np.abs(Gd(1j * w)).ravel()
    assert np.isclose(ma[1] / ma[0], 1.0, rtol=0.05)
    assert np.isclose(md[1] / md[0], 0.01, rtol=0.05)
    assert np.allclose(Ga(1j * w).ravel(), -(w ** 2) * Gd(1j * w).ravel())


def test_input_multiplicative_block_for_proof_masses():
    G = flex_plant()
    S = synthesis_setup(G, input_multiplicative=0.2, delay=None)
    assert [b.name for b in S.blocks] == ["additive", "multiplicative", "input_multiplicative",
                                          "performance"]
    assert S.mu_spec() == [(3, 3), (3, 3), (3, 3), (6, 6)]
    wv = np.array([1.5])
    H = S.P(1j * wv)[..., 0]
    ig, og = S.input_groups, S.output_groups
    Gf = G(1j * wv)[..., 0]
    assert np.allclose(H[og["z_imult"], ig["u"]], np.sqrt(0.2) * np.eye(3))
    assert np.allclose(H[og["e"], ig["w_imult"]], np.sqrt(0.2) * Gf)
    assert sum(b.n_out for b in S.blocks) == S.n_w and sum(b.n_in for b in S.blocks) == S.n_z


def test_hinfsyn_bad_plant_inputs(setup3):
    S = setup3
    A = np.array(S.P.A); A[0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        hinfsyn_checked(control.StateSpace(A, S.P.B, S.P.C, S.P.D), S.nmeas, S.ncon)
    with pytest.raises(ValueError, match="nmeas"):
        hinfsyn_checked(S.P, 0, 3)
    with pytest.raises(ValueError, match="D21 is 3x2"):
        hinfsyn_checked(control.StateSpace(S.P.A, S.P.B[:, -5:], S.P.C, S.P.D[:, -5:]), 3, 3)
    with pytest.raises(TypeError, match="StateSpace"):
        hinfsyn_checked(np.eye(3), 1, 1)
