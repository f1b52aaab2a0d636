"""Tests of cfs_support.mu (public API): bounds of eq. 6.5 against SLICOT AB13MD and exact cases."""
import numpy as np
import pytest
import slycot
from hypothesis import given, settings
from hypothesis import strategies as st

from cfs_support.mu import BlockStructure, mu_bounds, mu_lower_bound, mu_upper_bound, scaled_matrix


def _crandn(rng, *shape):
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


def _ab13md(Ms, structure):
    nblock, itype = BlockStructure(structure).to_ab13md()
    return np.array([slycot.ab13md(M, nblock, itype)[0] for M in Ms])


STRUCTURES = [
    [6, 6, 3, 9],
    [2, 3, 1],
    [1, 1, 1, 1, 1],
    [4, 2],
]


@pytest.mark.parametrize("structure", STRUCTURES)
def test_upper_bound_agrees_with_ab13md(structure):
    rng = np.random.default_rng(sum(structure))
    n = sum(structure)
    Ms = _crandn(rng, 12, n, n)
    # scale some rows/cols so that the D-scales matter
    Ms *= np.exp(rng.standard_normal((12, n, 1))) * np.exp(rng.standard_normal((12, 1, n)))
    res = mu_bounds(Ms, structure, progress=False)
    ab = _ab13md(Ms, structure)
    # both are upper bounds: ours must not be (meaningfully) above AB13MD ...
    assert np.all(res.upper <= ab * (1 + 1e-4))
    # ... and is within 1e-4 of it (AB13MD computes the same infimum)
    np.testing.assert_allclose(res.upper, ab, rtol=1e-4)
    assert np.all(res.lower <= res.upper * (1 + 1e-12))
    assert np.all(res.lower > 0)


def test_dscales_achieve_upper_bound_and_normalisation():
    rng = np.random.default_rng(3)
    s = BlockStructure([(3, 2), (2, 2, "scalar"), (1, 3)])
    Ms = _crandn(rng, 8, s.n_rows, s.n_cols)
    res = mu_upper_bound(Ms, s, progress=False)
    A = res.D_left @ Ms @ np.linalg.inv(res.D_right)
    np.testing.assert_allclose(np.linalg.svd(A, compute_uv=False)[:, 0], res.upper, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.svd(scaled_matrix(Ms, res), compute_uv=False)[:, 0],
                               res.upper, rtol=1e-12)
    np.testing.assert_allclose(res.d_scales[-1], 1.0)
    assert res.d_scales[0].shape == (8,) and np.all(res.d_scales[0] > 0)
    D1 = res.d_scales[1]
    assert D1.shape == (8, 2, 2)
    np.testing.assert_allclose(D1, np.conj(np.swapaxes(D1, 1, 2)), atol=1e-12)
    assert np.all(np.linalg.eigvalsh(D1) > 0)


def test_single_full_block_is_sigma_max():
    rng = np.random.default_rng(4)
    Ms = _crandn(rng, 6, 4, 3)
    res = mu_bounds(Ms, [(3, 4)], progress=False)
    smax = np.linalg.svd(Ms, compute_uv=False)[:, 0]
    np.testing.assert_allclose(res.upper, smax, rtol=1e-12)
    np.testing.assert_allclose(res.lower, smax, rtol=1e-8)


def test_single_repeated_scalar_is_spectral_radius():
    rng = np.random.default_rng(5)
    Ms = _crandn(rng, 6, 5, 5)
    rho = np.abs(np.linalg.eigvals(Ms)).max(axis=1)
    res = mu_bounds(Ms, [(5, 5, "scalar")], progress=False)
    np.testing.assert_allclose(res.lower, rho, rtol=1e-8)
    np.testing.assert_allclose(res.upper, rho, rtol=1e-5)


@pytest.mark.parametrize("structure", [[2, 3], [(2, 2, "scalar"), 2], [1, 2, 2],
                                       [(2, 2, "scalar"), (1, 2)], [(2, 3), (3, 1), 1]])
def test_bounds_meet_when_2s_plus_f_at_most_3(structure):
    """mu equals its upper bound for S repeated scalars and F full blocks, 2S + F <= 3."""
    rng = np.random.default_rng(6)
    s = BlockStructure(structure)
    Ms = _crandn(rng, 10, s.n_rows, s.n_cols)
    res = mu_bounds(Ms, s, progress=False, n_restarts=4)
    np.testing.assert_allclose(res.lower, res.upper, rtol=1e-5)


def test_unitary_invariance():
    rng = np.random.default_rng(7)
    s = BlockStructure([2, (3, 3, "scalar"), 2])
    M = _crandn(rng, 4, 7, 7)
    # structure-compatible unitaries: full blocks U_k (left) / V_k (right) arbitrary,
    # repeated scalar: the same unitary on both sides
    def unitary(n):
        q, _ = np.linalg.qr(_crandn(rng, n, n))
        return q
    U2a, U3, U2b = unitary(2), unitary(3), unitary(2)
    V2a, V2b = unitary(2), unitary(2)
    from scipy.linalg import block_diag
    U = block_diag(U2a, U3, U2b)
    V = block_diag(V2a, U3.conj().T, V2b)
    r1 = mu_bounds(M, s, progress=False)
    r2 = mu_bounds(U @ M @ V, s, progress=False)
    np.testing.assert_allclose(r2.upper, r1.upper, rtol=1e-6)
    # the lower bound is a local search: both runs are valid for the invariant mu
    assert np.all(r2.lower <= r1.upper * (1 + 1e-6))
    assert np.all(r1.lower <= r2.upper * (1 + 1e-6))


def test_real_1x1_block():
    M = np.array([[[2.5 + 0j]], [[-1.5 + 0j]], [[1.0 + 1.0j]]])
    res = mu_bounds(M, [(1, 1, "real")], progress=False)
    np.testing.assert_allclose(res.upper, [2.5, 1.5, 0.0], atol=1e-6)
    np.testing.assert_allclose(res.lower, [2.5, 1.5, 0.0], atol=1e-12)


def test_mixed_agrees_with_ab13md_and_below_complex():
    rng = np.random.default_rng(8)
    structure = [(1, 1, "real"), (1, 1, "real"), (2, 2)]
    Ms = _crandn(rng, 10, 4, 4)
    res = mu_bounds(Ms, structure, progress=False)
    ab = _ab13md(Ms, structure)
    cplx = mu_upper_bound(Ms, [(1, 1, "scalar"), (1, 1, "scalar"), 2], progress=False)
    assert np.all(res.upper <= ab * (1 + 1e-4))
    np.testing.assert_allclose(res.upper, ab, rtol=1e-3)
    assert np.all(res.upper <= cplx.upper * (1 + 1e-12))
    assert np.all(res.lower <= res.upper * (1 + 1e-9))


def test_bad_input():
    rng = np.random.default_rng(9)
    M = _crandn(rng, 3, 5, 5)
    with pytest.raises(ValueError, match=r"block sizes \(2x2, 2x2\) imply 4 x 4"):
        mu_bounds(M, [2, 2], progress=False)
    with pytest.raises(ValueError, match="imply a square M but M is not square"):
        mu_bounds(M[:, :, :4], [3, 2], progress=False)
    Mn = M.copy()
    Mn[1, 2, 2] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        mu_bounds(Mn, [5], progress=False)
    with pytest.raises(ValueError, match="FRD array"):
        mu_lower_bound(np.zeros((2, 2, 2, 2)), [2], progress=False)
    with pytest.raises(TypeError, match="numeric"):
        mu_bounds([["a", "b"], ["c", "d"]], [2], progress=False)
    with pytest.raises(ValueError, match="no frequencies"):
        mu_upper_bound(np.zeros((0, 2, 2)), [2], progress=False)


def _pad_to_square_blocks(M, structure):
    """Embed non-square full blocks into square ones (zero rows / columns of M).

    For Delta_k of size p x q padded to n = max(p, q), det(I - M_pad Delta_pad)
    = det(I - M Delta_sub) with Delta_sub the leading p x q part, so mu (and
    its D-scaled upper bound) is unchanged.
    """
    s = BlockStructure(structure)
    sizes = [max(p, q) for p, q, _ in s.blocks]
    off = np.concatenate([[0], np.cumsum(sizes)])
    rows = np.concatenate([off[k] + np.arange(q) for k, (p, q, _) in enumerate(s.blocks)])
    cols = np.concatenate([off[k] + np.arange(p) for k, (p, q, _) in enumerate(s.blocks)])
    Mp = np.zeros((M.shape[0], off[-1], off[-1]), complex)
    Mp[:, rows[:, None], cols[None, :]] = M
    return Mp, sizes


def test_non_square_blocks_agree_with_padded_ab13md():
    rng = np.random.default_rng(10)
    structure = [(2, 3), (3, 1), (2, 2)]
    s = BlockStructure(structure)
    Ms = _crandn(rng, 8, s.n_rows, s.n_cols)
    res = mu_bounds(Ms, structure, progress=False)
    Mp, sizes = _pad_to_square_blocks(Ms, structure)
    ab = _ab13md(Mp, sizes)
    np.testing.assert_allclose(res.upper, ab, rtol=1e-4)
    assert np.all(res.lower <= res.upper * (1 + 1e-12))


def test_lower_bound_perturbation_is_valid():
    """delta is structured, ||delta|| <= 1 and rho(M delta) equals the lower bound."""
    rng = np.random.default_rng(11)
    s = BlockStructure([(2, 3), (2, 2, "scalar"), 2])
    Ms = _crandn(rng, 6, s.n_rows, s.n_cols)
    res = mu_bounds(Ms, s, progress=False)
    d = res.delta
    assert d.shape == (6, s.n_cols, s.n_rows)
    assert np.all(np.linalg.svd(d, compute_uv=False)[:, 0] <= 1 + 1e-12)
    # off-block-diagonal parts vanish; the scalar block is a multiple of I
    mask = np.zeros((s.n_cols, s.n_rows), bool)
    for k in range(len(s)):
        mask[s.cols[k], s.rows[k]] = True
    assert np.all(d[:, ~mask] == 0)
    sb = d[:, s.cols[1], s.rows[1]]
    np.testing.assert_allclose(sb, sb[:, :1, :1] * np.eye(2), atol=1e-14)
    rho = np.abs(np.linalg.eigvals(Ms @ d)).max(axis=1)
    np.testing.assert_allclose(rho, res.lower, rtol=1e-10)


def test_homogeneity_and_scaling_invariance():
    rng = np.random.default_rng(12)
    s = BlockStructure([2, 3, 1])
    M = _crandn(rng, 3, 6, 6)
    r1 = mu_upper_bound(M, s, progress=False)
    r2 = mu_upper_bound((2 - 1j) * M, s, progress=False)
    np.testing.assert_allclose(r2.upper, abs(2 - 1j) * r1.upper, rtol=1e-7)
    # structured D (commuting with Delta) leaves mu unchanged
    dvec = np.repeat([10.0, 0.1, 3.0], [2, 3, 1])
    r3 = mu_upper_bound(dvec[:, None] * M / dvec[None, :], s, progress=False)
    np.testing.assert_allclose(r3.upper, r1.upper, rtol=1e-7)


def test_real_repeated_scalar_with_real_matrix_is_largest_real_eigenvalue():
    """For delta*I_n real and M real, mu = max |real eigenvalue of M| (det(I - delta M) = 0)."""
    rng = np.random.default_rng(13)
    Ms = rng.standard_normal((10, 3, 3)).astype(complex)
    ev = np.linalg.eigvals(Ms)
    exact = np.where(np.abs(ev.imag) < 1e-9, np.abs(ev.real), 0.0).max(axis=1)
    keep = exact > 0
    res = mu_bounds(Ms[keep], [(3, 3, "real")], progress=False)
    np.testing.assert_allclose(res.lower, exact[keep], rtol=1e-10)
    assert np.all(res.upper >= exact[keep] * (1 - 1e-9))
    np.testing.assert_allclose(res.upper, exact[keep], rtol=1e-4)
    # the complex-scalar bound is the spectral radius, larger
    cplx = mu_upper_bound(Ms[keep], [(3, 3, "scalar")], progress=False)
    np.testing.assert_allclose(cplx.upper, np.abs(ev[keep]).max(axis=1), rtol=1e-5)


def test_mixed_dg_certificate():
    """The returned D, G satisfy M^* X_L M + j(G M - M^* G) - upper^2 X_R <= 0 (X = D^* D)."""
    rng = np.random.default_rng(14)
    s = BlockStructure([(2, 2, "real"), 2, (1, 1, "real")])
    Ms = _crandn(rng, 5, 5, 5)
    res = mu_upper_bound(Ms, s, progress=False)
    DL, DR, G = res.D_left, res.D_right, res.G
    XL = np.conj(np.swapaxes(DL, 1, 2)) @ DL
    XR = np.conj(np.swapaxes(DR, 1, 2)) @ DR
    MH = np.conj(np.swapaxes(Ms, 1, 2))
    L = MH @ XL @ Ms + 1j * (G @ Ms - MH @ np.conj(np.swapaxes(G, 1, 2))) \
        - res.upper[:, None, None] ** 2 * XR
    top = np.linalg.eigvalsh(L)[:, -1]
    scale = np.linalg.eigvalsh(XR)[:, -1] * res.upper ** 2
    assert np.all(top <= 1e-9 * scale)
    for k in (0, 2):
        g = res.g_scales[k]
        np.testing.assert_allclose(g, np.conj(np.swapaxes(g, 1, 2)), atol=1e-12)


@settings(max_examples=15, deadline=None, derandomize=True)
@given(sizes=st.lists(st.integers(1, 3), min_size=2, max_size=4), seed=st.integers(0, 10_000))
def test_random_structures_against_ab13md(sizes, seed):
    rng = np.random.default_rng(seed)
    n = sum(sizes)
    Ms = _crandn(rng, 3, n, n) * np.exp(rng.standard_normal((3, n, 1)))
    res = mu_bounds(Ms, sizes, progress=False, n_restarts=1)
    ab = _ab13md(Ms, sizes)
    assert np.all(res.upper <= ab * (1 + 1e-6))            # measured: at most 4e-8 above
    np.testing.assert_allclose(res.upper, ab, rtol=1e-4)
    assert np.all(res.lower <= res.upper * (1 + 1e-12))


def test_progress_bar_runs(capsys):
    rng = np.random.default_rng(15)
    res = mu_bounds(_crandn(rng, 2, 3, 3), [1, 2], progress=True)
    assert res.upper.shape == (2,)
    assert "mu upper bound" in capsys.readouterr().err


def test_block_triangular_is_max_of_diagonal_blocks():
    """For block-triangular M, mu = max_k mu(M_kk) (the optimal D tends to 0 / infinity)."""
    rng = np.random.default_rng(16)
    M = _crandn(rng, 5, 5, 5)
    M[:, 2:, :2] = 0.0
    exact = np.maximum(np.linalg.svd(M[:, :2, :2], compute_uv=False)[:, 0],
                       np.linalg.svd(M[:, 2:, 2:], compute_uv=False)[:, 0])
    res = mu_bounds(M, [2, 3], progress=False)
    np.testing.assert_allclose(res.upper, exact, rtol=1e-6)
    np.testing.assert_allclose(res.lower, exact, rtol=1e-8)
    zero = mu_bounds(np.zeros((2, 5, 5)), [2, 3], progress=False)
    np.testing.assert_array_equal(zero.upper, 0.0)
    np.testing.assert_array_equal(zero.lower, 0.0)


def test_mixed_block_diagonal_exact():
    """M = diag(M_r, M_c): mu = max(max |real eig(M_r)|, sigma_max(M_c)) for (real dI_2, full 2x2)."""
    rng = np.random.default_rng(17)
    Mr = np.array([[1.5, 0.4], [0.3, -0.7]])                 # real eigenvalues
    out = []
    for scale in (0.5, 3.0):                                  # either block can dominate
        Mc = scale * (rng.standard_normal((2, 2)) + 1j * rng.standard_normal((2, 2)))
        M = np.zeros((4, 4), complex)
        M[:2, :2], M[2:, 2:] = Mr, Mc
        out.append((M, max(np.abs(np.linalg.eigvals(Mr)).max(), np.linalg.norm(Mc, 2))))
    Ms = np.stack([m for m, _ in out])
    exact = np.array([e for _, e in out])
    res = mu_bounds(Ms, [(2, 2, "real"), 2], progress=False)
    np.testing.assert_allclose(res.upper, exact, rtol=1e-5)
    np.testing.assert_allclose(res.lower, exact, rtol=1e-8)


def test_frequency_grid_warm_start_against_ab13md():
    """Smooth FRD on 150 frequencies (coarse-to-fine warm starts are used) vs AB13MD everywhere."""
    rng = np.random.default_rng(18)
    n, nx = 6, 8
    A = rng.standard_normal((nx, nx))
    A -= (np.abs(np.linalg.eigvals(A).real).max() + 0.5) * np.eye(nx)     # stable
    B, C = rng.standard_normal((nx, n)), rng.standard_normal((n, nx))
    D = 0.5 * rng.standard_normal((n, n))
    omega = np.logspace(-2, 2, 150)
    M = np.stack([C @ np.linalg.solve(1j * w * np.eye(nx) - A, B) + D for w in omega])
    M = M * np.exp(rng.standard_normal(n))[None, :, None]
    structure = [2, 1, 3]
    res = mu_bounds(M, structure, progress=False, n_restarts=1)
    ab = _ab13md(M, structure)
    assert np.all(res.upper <= ab * (1 + 1e-6))            # measured: at most 4e-8 above
    np.testing.assert_allclose(res.upper, ab, rtol=1e-4)
    assert np.all(res.lower <= res.upper * (1 + 1e-12))
    A_ = res.D_left @ M @ np.linalg.inv(res.D_right)
    np.testing.assert_allclose(np.linalg.svd(A_, compute_uv=False)[:, 0], res.upper, rtol=1e-12)


def test_standalone_lower_bound_is_valid_and_seeded():
    rng = np.random.default_rng(19)
    s = BlockStructure([(1, 1, "real"), 2, (2, 1)])
    Ms = _crandn(rng, 6, s.n_rows, s.n_cols)
    lo1 = mu_lower_bound(Ms, s, progress=False, seed=3)
    lo2 = mu_lower_bound(Ms, s, progress=False, seed=3)
    np.testing.assert_array_equal(lo1.lower, lo2.lower)           # deterministic
    up = mu_upper_bound(Ms, s, progress=False)
    assert np.all(lo1.lower <= up.upper * (1 + 1e-9))
    assert np.all(np.isnan(lo1.upper)) and np.all(np.isnan(up.lower))
    # the real block of delta is real, and the largest real eigenvalue of M delta is the bound
    d = lo1.delta
    assert np.all(np.abs(d[:, 0, 0].imag) == 0) and np.all(np.abs(d[:, 0, 0]) <= 1)
    ev = np.linalg.eigvals(Ms @ d)
    real_ev = np.where(np.abs(ev.imag) <= 1e-9 * np.abs(ev), np.abs(ev.real), 0).max(axis=1)
    np.testing.assert_allclose(real_ev, lo1.lower, rtol=1e-9)


@settings(max_examples=5, deadline=None, derandomize=True)
@given(n_real=st.integers(1, 3), full=st.lists(st.integers(1, 3), min_size=1, max_size=2),
       seed=st.integers(0, 10_000))
def test_random_mixed_structures_against_ab13md(n_real, full, seed):
    """1x1 real blocks (all AB13MD supports) with complex full blocks: D-G bound vs AB13MD.

    (Purely real structures: see test_upper_bound_never_above_ab13md.)  Issue 12: 5 derandomized
    examples (was 10, 5 s of CPU); each is an independent check of the same bound and certificate,
    the fixed mixed structures of test_upper_bound_never_above_ab13md cover 1-4 real blocks with
    full blocks, and benchmarks/bench_mu.py (--only=issue13-upper) sweeps 20 mixed structures.
    """
    rng = np.random.default_rng(seed)
    structure = [(1, 1, "real")] * n_real + full
    n = n_real + sum(full)
    Ms = _crandn(rng, 3, n, n)
    res = mu_bounds(Ms, structure, progress=False, n_restarts=1)
    ab = _ab13md(Ms, structure)
    # at least as tight as SLICOT (AB13MD itself stops early on some purely
    # real cases, where ours is lower: both are valid bounds) ...
    assert np.all(res.upper <= ab * (1 + 1e-4) + 1e-9)
    assert np.all(res.lower <= res.upper * (1 + 1e-9) + 1e-12)
    # ... and ours is certified: M^* X_L M + j(G M - M^* G) - upper^2 X_R <= 0
    XL = np.conj(np.swapaxes(res.D_left, 1, 2)) @ res.D_left
    XR = np.conj(np.swapaxes(res.D_right, 1, 2)) @ res.D_right
    MH = np.conj(np.swapaxes(Ms, 1, 2))
    G = res.G
    L = MH @ XL @ Ms + 1j * (G @ Ms - MH @ np.conj(np.swapaxes(G, 1, 2))) \
        - res.upper[:, None, None] ** 2 * XR
    scale = np.linalg.eigvalsh(MH @ XL @ Ms)[:, -1] + np.linalg.eigvalsh(XR)[:, -1]
    assert np.all(np.linalg.eigvalsh(L)[:, -1] <= 1e-9 * scale)


def test_nested_log_grids_contain_the_coarse_grid():
    from cfs_support.mu import nested_log_grids

    coarse, fine = nested_log_grids(1.0, 300.0, 30, 400)
    assert coarse.size == 30 and fine.size >= 400
    k = (fine.size - 1) // (coarse.size - 1)
    assert (fine.size - 1) % (coarse.size - 1) == 0
    # every k-th fine point is a coarse point, up to the round-off of geomspace
    assert np.allclose(fine[::k], coarse, rtol=1e-13, atol=0)
    assert fine[0] == 1.0 and fine[-1] == pytest.approx(300.0, rel=1e-15)
    with pytest.raises(ValueError, match="w_min < w_max"):
        nested_log_grids(3.0, 1.0, 5, 10)
    with pytest.raises(ValueError, match="n_coarse <= n_fine"):
        nested_log_grids(1.0, 3.0, 10, 5)


# ------------------------------------------------------------ issue 13 properties
def _ab13md_each(Ms, structure):
    nblock, itype = BlockStructure(structure).to_ab13md()
    return np.array([slycot.ab13md(M, nblock, itype)[0] for M in Ms])


def _rounding_rtol(Ms, res):
    """Relative sensitivity of the reported upper bound to rounding of M, at a fixed certificate.

    With the certificate (D, G) fixed, the bound is ``beta = sqrt(lambda_max(N))``,
    ``N = A^* A + j(G~ A - A^* G~)``, ``A = D M D^-1``, ``G~ = D^-* G D^-1``
    (square blocks: ``D_left = D_right = D``).  Rounding ``c M`` (relative ``u``
    per entry; the power-of-two normalisation is exact) perturbs ``A`` elementwise
    by ``u |A|`` (diagonal ``D``), hence ``||dN|| <= 2 u ||A||_F (||A||_2 +
    ||G~||_2)``; forming ``A``, ``N`` and ``lambda_max`` adds ``~n u (||A||^2 +
    ||N||)`` (backward-stable products and eigvalsh).  With a factor 8 for the
    constants of these bounds, ``d beta / beta = d lambda / (2 lambda) <= 4 n u
    (||A||_F (||A||_2 + 2 ||G~||_2) + ||N||_2) / beta^2``, plus ``2 u`` for
    dividing the result by ``c``."""
    u = np.finfo(float).eps / 2
    n = Ms.shape[-1]
    D = res.D_right
    Di = np.linalg.inv(D)
    A = res.D_left @ Ms @ Di
    Gt = np.conj(np.swapaxes(Di, 1, 2)) @ res.G @ Di
    AH = np.conj(np.swapaxes(A, 1, 2))
    N = AH @ A + 1j * (Gt @ A - AH @ np.conj(np.swapaxes(Gt, 1, 2)))
    nA2 = np.linalg.norm(A, 2, axis=(1, 2))
    nAF = np.linalg.norm(A, axis=(1, 2))
    nG = np.linalg.norm(Gt, 2, axis=(1, 2))
    nN = np.linalg.norm(N, 2, axis=(1, 2))
    return 2 * u + 4 * n * u * (nAF * (nA2 + 2 * nG) + nN) / res.upper ** 2


@pytest.mark.parametrize("structure", [[(1, 1, "real"), (1, 1, "real"), 2],
                                       [(1, 1, "real")] * 3,
                                       [(1, 1, "real")] * 4,
                                       [2, 1, 3],
                                       [(2, 2, "scalar"), 2],
                                       [(2, 2, "real"), 1, 1]])
def test_bounds_are_invariant_to_the_scale_of_M(structure):
    """mu(c M) = c mu(M) for the upper bound, c = 1e-8, 1e-4, 1e4, 1e8 and powers of two.

    (16 decades apart; every decade 1e-8..1e8 is swept by benchmarks/bench_mu.py --only=issue13-upper,
    kept out of the suite for its CPU time.)

    The upper-bound optimisation runs on scale-free data (mu_structure.scale_free_data:
    M / max|M_ij| rounded to 30 mantissa bits), identical for M and c M (the seeded data
    have no rounding ties), so it returns the same certificate (D, G~) even where it stops
    in a flat D-G valley (purely real structures; before this normalisation runs stopped
    up to ~3e-4 apart).  The reported bound is that certificate evaluated on the exact
    data: it moves only by rounding, bounded per frequency by _rounding_rtol (derived
    there).  For c a power of two all data are exact: equal to 1e-14.  The lower bound is
    a local search that may end in another local maximum from rounding-different data:
    only its validity is asserted then."""
    rng = np.random.default_rng(50)
    s = BlockStructure(structure)
    M = _crandn(rng, 3, s.n_rows, s.n_cols)
    ref = mu_bounds(M, s, progress=False)
    rtol = _rounding_rtol(M, ref)
    assert np.all(rtol < 1e-9)           # the derived tolerance is a rounding-level one
    for c in [1e-8, 1e-4, 1e4, 1e8, 2.0 ** -27, 2.0 ** 27]:
        both = c in (1e-8, 1e8, 2.0 ** 27)           # the lower bound too (it is the slow part)
        r = mu_bounds(c * M, s, progress=False) if both else mu_upper_bound(c * M, s, progress=False)
        exact = np.log2(c) == np.round(np.log2(c))
        tol = 1e-14 if exact else rtol
        assert np.all(np.abs(r.upper / c / ref.upper - 1) <= tol), (c, r.upper / c / ref.upper - 1, tol)
        if both:
            if exact:
                np.testing.assert_allclose(r.lower / c, ref.lower, rtol=1e-14)
            assert np.all(r.lower <= r.upper * (1 + 1e-9))


def test_single_matrix_upper_bound_is_invariant_to_the_scale_of_M():
    """The single-matrix path (AB13MD certificate on the scale-free data, polished where a
    probe step improves it) is scale invariant to rounding too (_rounding_rtol), including a
    purely real case where the polish runs (AB13MD stops 1.5e-3 above it)."""
    for seed, structure in ((521, [(1, 1, "real")] * 2), (50, [(1, 1, "real")] * 3),
                            (51, [(1, 1, "real"), 2, 1])):
        rng = np.random.default_rng(seed)
        if seed == 521:                                  # the case drawn by benchmarks/bench_mu.py
            int(rng.integers(2, 6))
        s = BlockStructure(structure)
        M = _crandn(rng, s.n_rows, s.n_cols)
        ref = mu_upper_bound(M, s, progress=False)
        rtol = _rounding_rtol(M[None], ref)
        assert np.all(rtol < 1e-7)        # large G~ along the valley of the polished case: 7e-9
        for c in (1e-8, 1e-3, 7.0, 1e5, 1e8):
            r = mu_upper_bound(c * M, s, progress=False)
            assert np.all(np.abs(r.upper / c / ref.upper - 1) <= rtol), (seed, c)


@pytest.mark.parametrize("n_real, full", [(2, []), (3, []), (4, []), (5, []), (1, [2]), (2, [1, 2]),
                                          (3, [1]), (2, [3]), (0, [1, 2]), (0, [2, 1, 3]),
                                          (0, [1, 1, 1, 1]), (0, [3, 3])])
def test_upper_bound_never_above_ab13md(n_real, full):
    """Real-only, mixed and complex-only structures (1x1 real blocks and square full blocks,
    AB13MD's domain): upper <= AB13MD (1 + 1e-6) on seeded random complex M (10 each, as one
    call and, for 4 of them, one matrix per call: the single-matrix path), with a certificate
    that checks out.  (Repeated scalars and non-square blocks: AB13MD does not handle them;
    see test_non_square_blocks_agree_with_padded_ab13md.)  Measured: at most ~3e-9 above
    (AB13MD's own stopping accuracy), up to 2.5e-3 below on purely real structures.

    Issue 12: 10 matrices per structure, the first 10 of the 20 seeded draws this test used
    (11 s of CPU for the 12 structures, the batched bound's cost grows with the batch); each
    matrix is an independent check of the same inequality and certificate, and the statistics
    over many random structures are benchmarks/bench_mu.py's (--only=issue13-upper: 60
    structures, single-matrix and batched calls vs AB13MD)."""
    rng = np.random.default_rng(100 * n_real + sum(full))
    structure = [(1, 1, "real")] * n_real + full
    n = n_real + sum(full)
    Ms = (_crandn(rng, 20, n, n) * np.exp(rng.standard_normal((20, n, 1))))[:10]
    res = mu_upper_bound(Ms, structure, progress=False)
    ab = _ab13md_each(Ms, structure)
    assert np.all(res.upper <= ab * (1 + 1e-6) + 1e-12 * np.linalg.norm(Ms, 2, axis=(1, 2)))
    XL = np.conj(np.swapaxes(res.D_left, 1, 2)) @ res.D_left
    XR = np.conj(np.swapaxes(res.D_right, 1, 2)) @ res.D_right
    MH = np.conj(np.swapaxes(Ms, 1, 2))
    L = MH @ XL @ Ms + 1j * (res.G @ Ms - MH @ np.conj(np.swapaxes(res.G, 1, 2))) \
        - res.upper[:, None, None] ** 2 * XR
    scale = np.linalg.eigvalsh(MH @ XL @ Ms)[:, -1] + np.linalg.eigvalsh(XR)[:, -1] * res.upper ** 2
    assert np.all(np.linalg.eigvalsh(L)[:, -1] <= 1e-9 * scale)
    # the AB13MD-only path: AB13MD's certificate, polished where it certifies more than
    # AB13MD reports -- also never above AB13MD by more than 1e-6
    if n_real:
        fast = mu_upper_bound(Ms, structure, progress=False, method="ab13md")
        assert np.all(fast.upper <= ab * (1 + 1e-6) + 1e-12 * np.linalg.norm(Ms, 2, axis=(1, 2)))
    for M, a in zip(Ms[:4], ab[:4]):
        one = mu_upper_bound(M, structure, progress=False).upper[0]
        assert one <= a * (1 + 1e-6) + 1e-12 * np.linalg.norm(M, 2)


@pytest.mark.parametrize("structure", [[(1, 1, "real"), (1, 1, "real"), 2], [(1, 1, "real"), 1, 1],
                                       [(2, 2, "real"), 2], [(1, 1, "real")] * 3,
                                       [(2, 3), (2, 2, "scalar"), 1]])
def test_lower_bound_perturbation_destabilises(structure):
    """lower <= upper, and Delta = delta / lower is structured with sigma_max = 1 / lower and
    I - M Delta singular: sigma_min(I - M Delta) ~ 0 relative to its scale 1 + ||M|| / lower."""
    rng = np.random.default_rng(60)
    s = BlockStructure(structure)
    Ms = _crandn(rng, 12, s.n_rows, s.n_cols)
    res = mu_bounds(Ms, s, progress=False)
    assert np.all(res.lower <= res.upper * (1 + 1e-9))
    pos = res.lower > 0
    assert pos.sum() >= 6
    D = res.delta[pos] / res.lower[pos, None, None]
    np.testing.assert_allclose(np.linalg.norm(D, 2, axis=(1, 2)), 1 / res.lower[pos], rtol=1e-12)
    I = np.eye(s.n_rows)
    smin = np.linalg.svd(I - Ms[pos] @ D, compute_uv=False)[:, -1]
    scale = 1 + np.linalg.norm(Ms[pos], 2, axis=(1, 2)) / res.lower[pos]
    # the eigenvalue is accepted as real at 1e-9 relative imaginary part
    assert np.all(smin <= 1e-8 * scale)
    for k, kind in enumerate(s.kinds):
        blk = res.delta[:, s.cols[k], s.rows[k]]
        if kind == "real":
            assert np.all(blk.imag == 0)


def test_mixed_lower_bound_against_brute_force_search():
    """Two real parameters and one complex 1x1 block: mu = 1 / min max(|d|_inf, 1/|T(d)|), T the
    closed real loop.  A fine grid over d gives a valid perturbation at every point (an
    independent lower bound), never above our upper bound.  Our lower bound is a local search:
    on this seeded case it reaches 0.878 of the grid's value (measured; see the mixed lower
    bound section of benchmarks/results_mu.json for the distribution), asserted at 0.85."""
    rng = np.random.default_rng(70)
    M = _crandn(rng, 3, 3)
    s = [(1, 1, "real"), (1, 1, "real"), 1]
    res = mu_bounds(M, s, progress=False)
    g = np.linspace(-1, 1, 401) / res.upper[0] * 1.5
    d1, d2 = np.meshgrid(g, g)
    D = np.zeros(d1.shape + (2, 2))
    D[..., 0, 0], D[..., 1, 1] = d1, d2
    X = np.linalg.solve(np.eye(2) - M[:2, :2] @ D, np.broadcast_to(M[:2, 2:], d1.shape + (2, 1)))
    T = M[2, 2] + (M[2:, :2] @ D @ X)[..., 0, 0]
    val = np.maximum(np.maximum(np.abs(d1), np.abs(d2)), 1 / np.abs(T))
    brute = 1 / val.min()
    assert res.lower[0] >= 0.85 * brute
    assert brute <= res.upper[0] * (1 + 1e-9)


def test_ab13md_method_needs_an_ab13md_structure():
    M = np.eye(3, dtype=complex)
    with pytest.raises(ValueError, match="method='ab13md' needs"):
        mu_upper_bound(M, [(3, 3, "scalar")], progress=False, method="ab13md")
    with pytest.raises(ValueError, match="method must be"):
        mu_upper_bound(M, [3], progress=False, method="lmi")


def test_deferred_lower_bound_is_the_same_computation():
    """mu_bounds(defer_lower=True): nothing of the lower bound is computed until read, then the same numbers."""
    rng = np.random.default_rng(31)
    Ms = _crandn(rng, 6, 6, 6)
    structure = [(2, 2, "real"), 1, 3]
    eager = mu_bounds(Ms, structure, progress=False)
    lazy = mu_bounds(Ms, structure, progress=False, defer_lower=True)
    assert "lower" not in vars(lazy) and "delta" not in vars(lazy)
    np.testing.assert_array_equal(lazy.upper, eager.upper)
    np.testing.assert_array_equal(lazy.delta, eager.delta)     # the first read computes both fields
    assert "_pending_lower" not in vars(lazy)
    np.testing.assert_array_equal(lazy.lower, eager.lower)
