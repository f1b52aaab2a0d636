"""Tests for cfs_support.lft (eq. 4.1, upper LFT, Redheffer star product)."""
import numpy as np
import pytest
import control
from hypothesis import given, settings, strategies as st

from cfs_support.lft import (
    IllPosedInterconnectionError,
    LFTDimensionError,
    feedback_static,
    frd,
    lft_lower,
    lft_upper,
    star_product,
    static_system,
)

W = np.logspace(-1, 1.3, 23)
HSET = settings(max_examples=20, deadline=None, derandomize=True)


def rand_stable(rng, n, p, m, d_scale=0.5):
    """Random stable continuous-time StateSpace (eigenvalues shifted left)."""
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.3 + rng.uniform()) * np.eye(n)
    return control.ss(A, rng.standard_normal((n, m)), rng.standard_normal((p, n)),
                      d_scale * rng.standard_normal((p, m)))


def direct_frd(sys, w):
    A, B, C, D = (np.asarray(x) for x in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    return np.stack([C @ np.linalg.solve(1j * wk * np.eye(n) - A, B) + D for wk in w])


def fl_loop(G, K, ny2, nu2):
    """Eq. (4.1) frequency by frequency with explicit inverses (reference)."""
    out = []
    for Gk, Kk in zip(G, K):
        p1, m1 = Gk.shape[0] - ny2, Gk.shape[1] - nu2
        G11, G12, G21, G22 = Gk[:p1, :m1], Gk[:p1, m1:], Gk[p1:, :m1], Gk[p1:, m1:]
        out.append(G11 + G12 @ Kk @ np.linalg.inv(np.eye(ny2) - G22 @ Kk) @ G21)
    return np.stack(out)


dims = st.tuples(st.integers(0, 2**31 - 1), st.integers(1, 4), st.integers(1, 3),
                 st.integers(1, 3), st.integers(1, 2), st.integers(1, 2))


def test_frd_matches_direct_formula():
    rng = np.random.default_rng(1)
    G = rand_stable(rng, 5, 3, 2)
    H = frd(G, W)
    assert H.shape == (W.size, 3, 2)
    np.testing.assert_allclose(H, direct_frd(G, W), rtol=1e-12, atol=1e-12)
    # static matrix is repeated over the grid
    np.testing.assert_array_equal(frd(np.eye(2), W[:3]), np.broadcast_to(np.eye(2), (3, 2, 2)))


@HSET
@given(dims)
def test_lft_lower_state_space_equals_frd_and_reference(d):
    seed, n, p1, m1, ny2, nu2 = d
    rng = np.random.default_rng(seed)
    G = rand_stable(rng, n, p1 + ny2, m1 + nu2)
    K = rand_stable(rng, 2, nu2, ny2, d_scale=0.2)
    L = lft_lower(G, K)
    assert (L.noutputs, L.ninputs, L.nstates) == (p1, m1, n + 2)
    HG, HK = frd(G, W), frd(K, W)
    ref = fl_loop(HG, HK, ny2, nu2)
    np.testing.assert_allclose(frd(L, W), ref, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(lft_lower(HG, HK), ref, rtol=1e-8, atol=1e-9)
    # independent implementation: python-control's StateSpace.lft
    np.testing.assert_allclose(frd(G.lft(K, nu=nu2, ny=ny2), W), ref, rtol=1e-8, atol=1e-9)


@HSET
@given(dims)
def test_static_lower_block_and_zero_gives_G11(d):
    seed, n, p1, m1, ny2, nu2 = d
    rng = np.random.default_rng(seed)
    G = rand_stable(rng, n, p1 + ny2, m1 + nu2)
    Ks = 0.3 * rng.standard_normal((nu2, ny2))
    HG = frd(G, W)
    ref = fl_loop(HG, np.broadcast_to(Ks, (W.size,) + Ks.shape), ny2, nu2)
    np.testing.assert_allclose(frd(lft_lower(G, Ks), W), ref, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(lft_lower(HG, Ks), ref, rtol=1e-8, atol=1e-9)
    # F_l(G, 0) = G11
    Z = np.zeros((nu2, ny2))
    np.testing.assert_allclose(frd(lft_lower(G, Z), W), HG[:, :p1, :m1], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(lft_lower(HG, Z), HG[:, :p1, :m1], rtol=1e-12, atol=1e-12)


@HSET
@given(dims)
def test_star_product_reduces_to_lft_and_matches_frd(d):
    seed, n, p1, m1, ny2, nu2 = d
    rng = np.random.default_rng(seed)
    G = rand_stable(rng, n, p1 + ny2, m1 + nu2)
    K = rand_stable(rng, 2, nu2, ny2, d_scale=0.2)
    ref = frd(lft_lower(G, K), W)
    np.testing.assert_allclose(frd(star_product(G, K), W), ref, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(star_product(frd(G, W), frd(K, W)), ref, rtol=1e-8, atol=1e-9)
    # a P with no extra channels: star product = upper LFT of K by P
    Pd = rand_stable(rng, 1, nu2, ny2, d_scale=0.2)
    Kbig = rand_stable(rng, n, ny2 + p1, nu2 + m1)
    ref_u = frd(lft_upper(Kbig, Pd), W)
    np.testing.assert_allclose(frd(star_product(Pd, Kbig), W), ref_u, rtol=1e-8, atol=1e-9)


def upper_loop(G, Dl, ny1, nu1):
    out = []
    for Gk, Dk in zip(G, Dl):
        G11, G12, G21, G22 = Gk[:ny1, :nu1], Gk[:ny1, nu1:], Gk[ny1:, :nu1], Gk[ny1:, nu1:]
        out.append(G22 + G21 @ Dk @ np.linalg.inv(np.eye(ny1) - G11 @ Dk) @ G12)
    return np.stack(out)


@HSET
@given(dims)
def test_lft_upper_matches_formula(d):
    seed, n, p1, m1, ny2, nu2 = d
    rng = np.random.default_rng(seed)
    G = rand_stable(rng, n, ny2 + p1, nu2 + m1)
    Delta = rand_stable(rng, 1, nu2, ny2, d_scale=0.2)
    HG, HD = frd(G, W), frd(Delta, W)
    ref = upper_loop(HG, HD, ny2, nu2)
    np.testing.assert_allclose(frd(lft_upper(G, Delta), W), ref, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(lft_upper(HG, HD), ref, rtol=1e-8, atol=1e-9)
    Ds = 0.2 * rng.standard_normal((nu2, ny2))
    np.testing.assert_allclose(frd(lft_upper(G, Ds), W),
                               upper_loop(HG, np.broadcast_to(Ds, (W.size, nu2, ny2)), ny2, nu2),
                               rtol=1e-8, atol=1e-9)


@settings(max_examples=15, deadline=None, derandomize=True)
@given(st.integers(0, 2**31 - 1), st.integers(1, 2), st.integers(1, 2), st.integers(1, 2),
       st.integers(1, 2), st.integers(1, 2), st.integers(1, 2))
def test_star_product_associative(seed, a, b, c, dd, e, f):
    """(P * K) * L == P * (K * L), state space and FRD."""
    rng = np.random.default_rng(seed)
    # P: outputs (z, a to K), inputs (w, b from K)
    P = rand_stable(rng, 2, 1 + a, 1 + b, 0.3)
    # K: upper inputs a, upper outputs b; lower outputs c to L, lower inputs dd from L
    K = rand_stable(rng, 2, b + c, a + dd, 0.3)
    # L: upper inputs c, upper outputs dd; extra outputs e, extra inputs f
    L = rand_stable(rng, 2, dd + e, c + f, 0.3)
    PK = star_product(P, K, n_outputs=a, n_inputs=b)
    left = star_product(PK, L, n_outputs=c, n_inputs=dd)
    KL = star_product(K, L, n_outputs=c, n_inputs=dd)
    right = star_product(P, KL, n_outputs=a, n_inputs=b)
    HL, HR = frd(left, W), frd(right, W)
    np.testing.assert_allclose(HL, HR, rtol=1e-8, atol=1e-9)
    HP, HK, HLL = frd(P, W), frd(K, W), frd(L, W)
    Hf = star_product(star_product(HP, HK, a, b), HLL, c, dd)
    np.testing.assert_allclose(Hf, HL, rtol=1e-8, atol=1e-9)


def test_feedback_static_closes_known_loop():
    G = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])   # 1/(s+1)
    H = feedback_static(G, [[-3.0]], [0], [0])
    np.testing.assert_allclose(frd(H, W), frd(control.ss([[-4.0]], [[1.0]], [[1.0]], [[0.0]]), W),
                               rtol=1e-12)
    # FRD version agrees
    np.testing.assert_allclose(feedback_static(frd(G, W), [[-3.0]], [0], [0]), frd(H, W), rtol=1e-12)


def test_static_system_and_transfer_function_input():
    S = static_system([[1.0, 2.0]])
    assert (S.nstates, S.noutputs, S.ninputs) == (0, 1, 2)
    G = control.tf([1.0], [1.0, 1.0])
    np.testing.assert_allclose(frd(lft_lower(control.append(control.ss(G), control.ss(G)), [[0.5]]), W),
                               frd(control.ss(G), W), rtol=1e-12)


# --- errors -----------------------------------------------------------------
def test_dimension_errors():
    rng = np.random.default_rng(3)
    G = rand_stable(rng, 2, 2, 2)
    with pytest.raises(LFTDimensionError, match=r"K has 3 inputs and 1 outputs, but G has only 2 outputs"):
        lft_lower(G, np.ones((1, 3)))
    with pytest.raises(LFTDimensionError, match="Delta has 3 inputs"):
        lft_upper(G, np.ones((1, 3)))
    with pytest.raises(LFTDimensionError, match="same frequency grid"):
        lft_lower(frd(G, W), np.ones((W.size - 1, 1, 1)))
    with pytest.raises(LFTDimensionError, match="cannot infer the star-product partition"):
        star_product(G, rand_stable(rng, 1, 3, 1))
    with pytest.raises(LFTDimensionError, match="give both n_outputs and n_inputs"):
        star_product(G, G, n_outputs=1)
    with pytest.raises(LFTDimensionError, match="does not fit"):
        star_product(G, G, n_outputs=3, n_inputs=1)
    with pytest.raises(LFTDimensionError, match="shape"):
        lft_lower(G, np.ones((1, 1, 1, 1)))


def test_type_errors():
    rng = np.random.default_rng(4)
    G = rand_stable(rng, 2, 2, 2)
    with pytest.raises(TypeError, match=r"evaluate K on the grid first with frd\(K, omega\)"):
        lft_lower(frd(G, W), rand_stable(rng, 1, 1, 1))
    with pytest.raises(TypeError, match=r"evaluate G on the grid first"):
        lft_lower(G, frd(rand_stable(rng, 1, 1, 1), W))
    with pytest.raises(TypeError, match="static matrix"):
        lft_lower(np.eye(2), np.eye(1))
    with pytest.raises(TypeError, match="got str"):
        lft_lower(G, "K")
    with pytest.raises(ValueError, match="strictly increasing"):
        frd(G, [1.0, 0.5])
    with pytest.raises(ValueError, match="NaN or inf"):
        lft_lower(G, np.array([[np.nan]]))


def test_ill_posed_state_space():
    # D22 = 1, K = 1: I - D22 K(inf) = 0
    G = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 1.0]])
    with pytest.raises(IllPosedInterconnectionError, match=r"I - D22 K\(inf\).*singular at infinite frequency"):
        lft_lower(G, np.array([[1.0]]))
    # nearly singular: caught by the condition number, not an exact zero
    with pytest.raises(IllPosedInterconnectionError, match="condition number"):
        lft_lower(G, np.array([[1.0 + 1e-15]]))
    # a dynamic K with K(inf) = 1
    Kd = control.ss([[-2.0]], [[1.0]], [[1.0]], [[1.0]])
    with pytest.raises(IllPosedInterconnectionError, match="I - D22 K"):
        lft_lower(G, Kd)
    with pytest.raises(IllPosedInterconnectionError, match="I - D_P22 D_K11"):
        star_product(G, Kd)
    # slightly away from singular is fine
    lft_lower(G, np.array([[0.5]]))


def test_ill_posed_frd_names_frequency():
    nf = 6
    G = np.zeros((nf, 2, 2), complex)
    G[:, 1, 1] = 0.5
    G[3, 1, 1] = 2.0           # G22 K = 1 at index 3 for K = 0.5
    with pytest.raises(IllPosedInterconnectionError, match="singular at frequency index 3"):
        lft_lower(G, np.array([[0.5]]))
    with pytest.raises(IllPosedInterconnectionError, match="frequency index 3"):
        star_product(G, np.full((nf, 1, 1), 0.5))
