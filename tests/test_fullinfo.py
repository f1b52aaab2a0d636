"""Tests for cfs_support.fullinfo (thesis Appendix i, Figs. i.1-i.3, eqs. i.11-i.21).

Independent references: scipy.linalg.solve_continuous_are (extended-pencil
QZ, not the Hamiltonian Schur form), SLICOT SB10AD's central controller
(through cfs_support.hinf.hinfsyn_checked) and SLICOT AB13DD norms.
"""
import numpy as np
import pytest
import scipy.linalg as sla
import control
from hypothesis import given, settings, strategies as st

from cfs_support import fullinfo as fi
from cfs_support import hinf
from cfs_support.riccati import riccati_from_hamiltonian

from _plants import small_problem

W_GRID = np.logspace(-2, 2, 300)


@pytest.fixture(scope="module")
def plant():
    ap = fi.appendix_plant((1.0, 1.0, 1.0), (0.02,) * 3, (1.0, 1.0, 1.0),
                           performance_mass=1, noise_level=0.5)
    g_opt, _ = hinf.hinf_gamma_opt(ap.P, 1, 1, rtol=1e-9)
    return ap, g_opt


def cross_plant(cross=0.3, noise_drive=0.2):
    """Appendix plant with D12^T C1 != 0 and B1 D21^T != 0 (still D12'D12 = I, D21 D21' = I)."""
    ap = fi.appendix_plant((1.0, 2.0), (0.05, 0.05), (1.0, 3.0), noise_level=0.5)
    A, B1, B2, C1, C2, D12, D21 = ap.A, ap.B1.copy(), ap.B2, ap.C1.copy(), ap.C2, ap.D12, ap.D21
    C1[1, 3] = cross                     # z_u = u + cross * v_2
    B1[:, 1] = noise_drive * B2[:, 0]    # the sensor noise also shakes mass 2
    P = control.StateSpace(A, np.hstack([B1, B2]), np.vstack([C1, C2]),
                           np.block([[np.zeros((2, 2)), D12], [D21, np.zeros((1, 1))]]))
    return P, (A, B1, B2, C1, C2, D12, D21)


def rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


# ------------------------------------------------------------------ plant
def test_appendix_plant_meets_assumptions(plant):
    ap, g_opt = plant
    A, B1, B2, C1, C2, D12, D21 = fi.appendix_partition(ap.P, 1, 1)
    assert np.allclose(D12.T @ C1, 0) and np.allclose(B1 @ D21.T, 0)
    assert hinf.check_hinf_assumptions(ap.P, 1, 1)
    assert A.shape == (6, 6) and 0.5 < g_opt < 10


def test_appendix_plant_bad_input():
    with pytest.raises(ValueError, match="actuator_mass=5 is not a mass index"):
        fi.appendix_plant((1, 1), (0.1, 0.1), (1, 1), actuator_mass=5)
    with pytest.raises(ValueError, match="noise_level must be positive"):
        fi.appendix_plant((1, 1), (0.1, 0.1), (1, 1), noise_level=0.0)


def test_appendix_partition_errors(plant):
    ap, _ = plant
    P = ap.P
    D = np.asarray(P.D).copy()
    with pytest.raises(TypeError, match="control.StateSpace"):
        fi.appendix_partition(np.eye(2), 1, 1)
    with pytest.raises(ValueError, match="nmeas must be a positive integer"):
        fi.appendix_partition(P, 0, 1)
    for (i, j, v), msg in (((0, 0, 0.1), "D11 = 0"), ((2, 2, 0.1), "D22 = 0"),
                           ((1, 2, 2.0), "D12\\^T D12 = I"), ((2, 1, 2.0), "D21 D21\\^T = I")):
        D2 = D.copy()
        D2[i, j] = v
        with pytest.raises(ValueError, match=msg):
            fi.appendix_partition(control.StateSpace(P.A, P.B, P.C, D2), 1, 1)


# ------------------------------------------------------------------ Fig. i.1 / (i.11)
def test_full_information_matrices():
    A, B1, B2 = -np.eye(2), np.ones((2, 1)), np.array([[0.0], [1.0]])
    C1, D12 = np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])
    out = fi.full_information_matrices(A, B1, B2, C1, D12)
    assert all(np.array_equal(a, b) for a, b in zip(out, (A, B1, B2, C1, D12)))
    with pytest.raises(ValueError, match="A must be square"):
        fi.full_information_matrices(np.ones((2, 3)), B1, B2, C1, D12)
    with pytest.raises(ValueError, match="D12"):
        fi.full_information_matrices(A, B1, B2, C1, 2 * D12)
    with pytest.raises(ValueError, match="B2"):
        fi.full_information_matrices(A, B1, np.ones((3, 1)), C1, D12)


def test_appendix_i_full_information_hamiltonian_matches_hinf_hamiltonian():
    P, (A, B1, B2, C1, C2, D12, D21) = small_problem()
    g = 1.7
    H = fi.fi_hamiltonian(A, B1, B2, C1, D12, gamma=g)
    HX, _ = hinf.hinf_hamiltonians(P, 1, 1, g)
    assert np.allclose(H, HX)
    X = riccati_from_hamiltonian(H)
    # Riccati equation (i.11), generalised with 1/gamma^2 on B1 B1^T
    At = A - B2 @ D12.T @ C1
    Pp = np.eye(2) - D12 @ D12.T
    res = X @ At + At.T @ X + C1.T @ Pp.T @ Pp @ C1 + X @ (B1 @ B1.T / g ** 2 - B2 @ B2.T) @ X
    assert np.allclose(res, 0, atol=1e-10)
    assert np.allclose(X, hinf.hinfsyn_checked(P, 1, 1, gamma=g).X)
    with pytest.raises(ValueError, match="D12"):
        fi.fi_hamiltonian(A, B1, B2, C1, 2 * D12)


def test_fi_riccati_three_ways(plant):
    ap, g_opt = plant
    g = 1.3 * g_opt
    X_schur = riccati_from_hamiltonian(fi.fi_hamiltonian(ap.A, ap.B1, ap.B2, ap.C1, ap.D12, g))
    X_scipy = fi.fi_riccati_scipy(ap.A, ap.B1, ap.B2, ap.C1, ap.D12, g)
    X_dgk = hinf.hinf_riccati(ap.P, 1, 1, g).X
    assert rel(X_schur, X_scipy) < 1e-10
    assert rel(X_schur, X_dgk) < 1e-10
    assert fi.fi_riccati_residual(X_scipy, ap.A, ap.B1, ap.B2, ap.C1, ap.D12, g) < 1e-12
    assert np.linalg.eigvalsh(X_scipy).min() > 0


@settings(max_examples=15, deadline=None, derandomize=True)
@given(cross=st.floats(-1.0, 1.0), gfac=st.floats(1.5, 4.0))
def test_fi_riccati_scipy_with_cross_term(cross, gfac):
    """(i.11) with D12^T C1 != 0: scipy (QZ) vs the Schur form of Fig. i.1 and vs H_X."""
    P, (A, B1, B2, C1, C2, D12, D21) = cross_plant(cross=cross)
    g = gfac * fi.fi_gamma_bound(A, B1, B2, C1, D12, rtol=1e-6)
    X1 = fi.fi_riccati_scipy(A, B1, B2, C1, D12, g)
    X2 = riccati_from_hamiltonian(fi.fi_hamiltonian(A, B1, B2, C1, D12, g))
    H_X, _ = hinf.hinf_hamiltonians(P, 1, 1, g)
    X3 = riccati_from_hamiltonian(H_X)
    X4 = fi.fi_riccati_slicot(A, B1, B2, C1, D12, g)
    assert rel(X1, X2) < 1e-8 and rel(X2, X3) < 1e-8 and rel(X4, X1) < 1e-8
    assert fi.fi_riccati_residual(X1, A, B1, B2, C1, D12, g) < 1e-10


def test_fi_gamma_bound_bracketed_by_state_feedback(plant):
    ap, _ = plant
    args = (ap.A, ap.B1, ap.B2, ap.C1, ap.D12)
    g_fi = fi.fi_gamma_bound(*args, rtol=1e-9)
    g = g_fi * 1.001
    X = fi.fi_riccati_scipy(*args, g)
    nrm = fi.fi_state_feedback_norm(*args, X)
    # achieved norm <= gamma (theory) and >= gamma_FI (optimality of the bound)
    assert g_fi * (1 - 1e-6) <= nrm <= g
    scan = fi.fi_gamma_scan(*args, [g_fi * 0.999, g_fi * 1.001, 10 * g_fi])
    assert scan.admissible.tolist() == [False, True, True]
    assert np.isnan(scan.x_norm[0]) and scan.x_min_eig[2] > 0
    with pytest.raises(ValueError, match="no stabilising X_inf"):
        fi.fi_riccati_scipy(*args, 0.5 * g_fi)
    with pytest.raises(ValueError, match="SB02MD.*no stabilising X_inf"):
        fi.fi_riccati_slicot(*args, 0.5 * g_fi)
    with pytest.raises(ValueError, match="SB02MD.*eigenvalues on the imaginary axis"):
        fi.fi_riccati_slicot(*args, 0.99 * g_fi)
    assert rel(fi.fi_riccati_slicot(*args, g), X) < 1e-9


def test_fi_gamma_scan_large_gamma_is_lq(plant):
    """gamma -> inf: X_inf tends to the LQ Riccati solution (B1 term vanishes)."""
    ap, _ = plant
    args = (ap.A, ap.B1, ap.B2, ap.C1, ap.D12)
    X_lq = sla.solve_continuous_are(ap.A, ap.B2, ap.C1.T @ ap.C1, np.eye(1))
    X_big = fi.fi_riccati_scipy(*args, 1e4)
    assert rel(X_big, X_lq) < 1e-6


def test_fi_bad_input(plant):
    ap, _ = plant
    args = (ap.A, ap.B1, ap.B2, ap.C1, ap.D12)
    with pytest.raises(ValueError, match="gammas must be a non-empty"):
        fi.fi_gamma_scan(*args, [1.0, -2.0])
    with pytest.raises(ValueError, match="gamma must be positive"):
        fi.fi_riccati_scipy(*args, 0.0)
    with pytest.raises(ValueError, match="D12\\^T D12 = I"):
        fi.fi_riccati_scipy(ap.A, ap.B1, ap.B2, ap.C1, 2 * ap.D12, 2.0)
    with pytest.raises(ValueError, match="B2 has 5 rows"):
        fi.fi_riccati_scipy(ap.A, ap.B1, np.ones((5, 1)), ap.C1, ap.D12, 2.0)
    with pytest.raises(ValueError, match="not admissible even at gamma_max"):
        fi.fi_gamma_bound(*args, gamma_max=0.1)


# ------------------------------------------------------------------ Fig. i.3
def test_oe_hamiltonian_is_dgk_J_permuted(plant):
    ap, g_opt = plant
    g = 1.2 * g_opt
    H3 = fi.oe_hamiltonian(ap.A, ap.B1, ap.C1, ap.C2, ap.D21, g)
    _, J = hinf.hinf_hamiltonians(ap.P, 1, 1, g)
    n = ap.A.shape[0]
    Pi = np.block([[np.zeros((n, n)), np.eye(n)], [np.eye(n), np.zeros((n, n))]])
    assert np.allclose(H3, -Pi @ J @ Pi, atol=1e-13)
    Hp = fi.oe_hamiltonian(ap.A, ap.B1, ap.C1, ap.C2, ap.D21, g, as_printed=True)
    assert np.allclose(Hp[n:, :n], -H3[n:, :n]) and np.allclose(Hp[:n], H3[:n])


@pytest.mark.parametrize("which", ["appendix", "cross"])
def test_oe_riccati_vs_dgk_and_scipy(plant, which):
    if which == "appendix":
        ap, g_opt = plant
        P, (A, B1, B2, C1, C2, D12, D21) = ap.P, fi.appendix_partition(ap.P, 1, 1)
        g = 1.2 * g_opt
    else:
        P, (A, B1, B2, C1, C2, D12, D21) = cross_plant()
        g = 1.5 * hinf.hinf_gamma_opt(P, 1, 1)[0]
    oe = fi.oe_riccati(A, B1, C1, C2, D21, g)
    Y_dgk = hinf.hinf_riccati(P, 1, 1, g).Y
    # independent: dual Riccati A Y + Y A' + Y (C1'C1/g^2 - C2'C2) Y + B1 B1' = 0 with cross term
    Y_sp = sla.solve_continuous_are(A.T, np.hstack([C1.T, C2.T]), B1 @ B1.T,
                                    sla.block_diag(-g ** 2 * np.eye(C1.shape[0]), np.eye(C2.shape[0])),
                                    s=np.hstack([np.zeros((A.shape[0], C1.shape[0])), B1 @ D21.T]))
    assert rel(oe.Y, Y_dgk) < 1e-9
    assert rel(oe.Y, Y_sp) < 1e-8
    assert rel(oe.W, np.linalg.inv(Y_sp)) < 1e-8


def test_oe_gamma_bound(plant):
    ap, _ = plant
    g_oe = fi.oe_gamma_bound(ap.A, ap.B1, ap.C1, ap.C2, ap.D21, rtol=1e-9)
    Y = fi.oe_riccati(ap.A, ap.B1, ap.C1, ap.C2, ap.D21, g_oe * 1.001).Y
    assert np.linalg.eigvalsh(Y).min() >= -1e-8
    try:  # just below the bound: no solution, or an indefinite one
        Y2 = fi.oe_riccati(ap.A, ap.B1, ap.C1, ap.C2, ap.D21, g_oe * 0.99).Y
        fails = np.linalg.eigvalsh(Y2).min() < -1e-8
    except ValueError:
        fails = True
    assert fails
    with pytest.raises(ValueError, match="D21 D21\\^T = I"):
        fi.oe_hamiltonian(ap.A, ap.B1, ap.C1, ap.C2, 2 * ap.D21)


# ------------------------------------------------------------------ (i.18)-(i.21)
def test_i21_missing_term_identity_and_variational_solution(plant):
    ap, g_opt = plant
    g = 1.2 * g_opt
    A, B1, C1, C2, D21 = ap.A, ap.B1, ap.C1, ap.C2, ap.D21
    X = hinf.hinf_riccati(ap.P, 1, 1, g).X
    W = fi.oe_riccati(A, B1, C1, C2, D21, g).W
    r = fi.i21_residual(W, X, A, B1, C1, C2, D21, g)
    mt = fi.i21_missing_term(W, X, A, B1, C1, C2, D21, g)
    assert np.linalg.norm(r + mt) < 1e-10 * np.linalg.norm(mt)
    assert np.linalg.norm(mt) > 0.1
    Wv = fi.i21_variational_solution(X, A, B1, C1, C2, D21, g)
    assert np.linalg.norm(fi.i21_residual(Wv, X, A, B1, C1, C2, D21, g)) < 1e-9 * np.linalg.norm(Wv)
    assert rel(Wv, W) > 0.5


def test_i21_singular_sylvester():
    A = np.zeros((2, 2))
    B1 = np.zeros((2, 2))
    with pytest.raises(ValueError, match="singular Sylvester"):
        fi.i21_variational_solution(np.zeros((2, 2)), A, B1, np.eye(2), np.ones((1, 2)),
                                    np.array([[0.0, 1.0]]))


@pytest.mark.parametrize("which", ["appendix", "cross"])
def test_i18_gain_and_central_controller_match_slicot(plant, which):
    if which == "appendix":
        ap, g_opt = plant
        P, (A, B1, B2, C1, C2, D12, D21) = ap.P, fi.appendix_partition(ap.P, 1, 1)
        g = 1.1 * g_opt
    else:
        P, (A, B1, B2, C1, C2, D12, D21) = cross_plant()
        g = 1.2 * hinf.hinf_gamma_opt(P, 1, 1)[0]
    hs = hinf.hinfsyn_checked(P, 1, 1, gamma=g)
    X = fi.fi_riccati_scipy(A, B1, B2, C1, D12, g)
    oe = fi.oe_riccati(A, B1, C1, C2, D21, g)
    K = fi.central_controller(A, B1, B2, C1, C2, D12, D21, X, oe.Y, g)
    Kr = hs.K(1j * W_GRID)
    assert np.abs(K(1j * W_GRID) - Kr).max() < 1e-8 * np.abs(Kr).max()
    # (i.18) with the appendix's Y_inf = inv(Y_DGK) is exactly Z_inf L_inf
    H = fi.observer_gain_i18(oe.W, X, B1, C2, D21, g)
    K2 = fi.appendix_compensator(A, B1, B2, C1, C2, D12, D21, X, H, g)
    assert np.abs(K2(1j * W_GRID) - Kr).max() < 1e-8 * np.abs(Kr).max()
    nrm, a = fi.closed_loop_norm(P, K)
    assert a < 0 and abs(nrm - hs.clnorm) < 1e-6 * nrm and nrm < g


def test_coupling_window(plant):
    """gamma between max(gamma_FI, gamma_OE) and gamma_opt: X, Y >= 0 but rho(XY) >= gamma^2."""
    ap, g_opt = plant
    A, B1, B2, C1, C2, D12, D21 = fi.appendix_partition(ap.P, 1, 1)
    g_lo = max(fi.fi_gamma_bound(A, B1, B2, C1, D12), fi.oe_gamma_bound(A, B1, C1, C2, D21))
    assert g_lo < 0.99 * g_opt
    g = 0.5 * (g_lo + g_opt)
    ric = hinf.hinf_riccati(ap.P, 1, 1, g)
    assert np.linalg.eigvalsh(ric.X).min() > 0 and np.linalg.eigvalsh(ric.Y).min() > 0
    assert ric.rho >= 1 and not ric.feasible
    K = fi.central_controller(A, B1, B2, C1, C2, D12, D21, ric.X, ric.Y, g)
    assert fi.closed_loop_norm(ap.P, K)[0] > g
    with pytest.raises(ValueError, match="coupling condition"):
        hinf.hinfsyn_checked(ap.P, 1, 1, gamma=g)


def test_variational_controller_fails(plant):
    ap, g_opt = plant
    A, B1, B2, C1, C2, D12, D21 = fi.appendix_partition(ap.P, 1, 1)
    g = 1.5 * g_opt
    X = fi.fi_riccati_scipy(A, B1, B2, C1, D12, g)
    Wv = fi.i21_variational_solution(X, A, B1, C1, C2, D21, g)
    H = fi.observer_gain_i18(Wv, X, B1, C2, D21, g)
    K = fi.appendix_compensator(A, B1, B2, C1, C2, D12, D21, X, H, g)
    assert fi.closed_loop_norm(ap.P, K)[0] > g


def test_controller_bad_input(plant):
    ap, _ = plant
    A, B1, B2, C1, C2, D12, D21 = fi.appendix_partition(ap.P, 1, 1)
    n = A.shape[0]
    g = 2.0
    with pytest.raises(ValueError, match="Z_inf does not exist"):
        fi.central_controller(A, B1, B2, C1, C2, D12, D21, np.eye(n), g ** 2 * np.eye(n), g)
    with pytest.raises(ValueError, match="Y_tmp = W - X/gamma\\^2 is singular"):
        fi.observer_gain_i18(np.eye(n) / g ** 2, np.eye(n), B1, C2, D21, g)
    with pytest.raises(ValueError, match="H has 2 columns, expected 1"):
        fi.appendix_compensator(A, B1, B2, C1, C2, D12, D21, np.eye(n), np.ones((n, 2)), g)
    with pytest.raises(TypeError, match="control.StateSpace"):
        fi.closed_loop_norm(ap.P, np.eye(1))


def test_compensator_sweep(plant):
    ap, g_opt = plant
    gs = [0.99 * g_opt, 1.5 * g_opt]
    sw = fi.compensator_sweep(ap.P, 1, 1, gs, progress=False)
    assert sw.riccati_ok.tolist() == [True, True]
    assert sw.rho[0] >= 1 > sw.rho[1]
    # above gamma_opt the central controller achieves gamma, and matches SLICOT's norm
    hs = hinf.hinfsyn_checked(ap.P, 1, 1, gamma=gs[1])
    assert abs(sw.central[1] - hs.clnorm) < 1e-6 * hs.clnorm and sw.central[1] < gs[1]
    assert sw.central[0] > gs[0]
    assert np.all(sw.variational > np.array(gs))
    with pytest.raises(ValueError, match="gammas must be"):
        fi.compensator_sweep(ap.P, 1, 1, [np.nan], progress=False)


@pytest.mark.parametrize("a", [-1.0, 0.5])
def test_hamiltonian_riccati_scalar_closed_form(a):
    """x' = a x + w + u, z = (x, u): 0 = 2 a X + 1 + (g^-2 - 1) X^2, roots by the quadratic formula."""
    g = 1.5
    A, B1, B2 = np.array([[a]]), np.array([[1.0]]), np.array([[1.0]])
    C1, D12 = np.array([[1.0], [0.0]]), np.array([[0.0], [1.0]])
    q = g ** -2 - 1.0
    roots = np.roots([q, 2 * a, 1.0]).real
    stable = [r for r in roots if a + q * r < 0]
    anti = [r for r in roots if a + q * r > 0]
    H = fi.fi_hamiltonian(A, B1, B2, C1, D12, g)
    assert riccati_from_hamiltonian(H)[0, 0] == pytest.approx(stable[0], rel=1e-12)
    assert riccati_from_hamiltonian(H, "antistable")[0, 0] == pytest.approx(anti[0], rel=1e-12)
    assert fi.fi_riccati_scipy(A, B1, B2, C1, D12, g)[0, 0] == pytest.approx(stable[0], rel=1e-12)


def test_antistabilising_solution_negative_definite(plant):
    ap, g_opt = plant
    H = fi.fi_hamiltonian(ap.A, ap.B1, ap.B2, ap.C1, ap.D12, 1.2 * g_opt)
    Xa = riccati_from_hamiltonian(H, "antistable")
    assert fi.fi_riccati_residual(Xa, ap.A, ap.B1, ap.B2, ap.C1, ap.D12, 1.2 * g_opt) < 1e-12
    assert np.linalg.eigvalsh(Xa).max() < 0
