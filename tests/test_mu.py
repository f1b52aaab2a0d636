"""Tests of cfs_support.mu: bounds of eq. 6.5 against SLICOT AB13MD and exact cases."""
import numpy as np
import pytest
import slycot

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
                                       [(2, 2, "scalar"), (1, 1, "scalar")]])
def test_bounds_meet_when_2s_plus_f_at_most_3(structure):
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
    with pytest.raises(ValueError, match="must be square"):
        BlockStructure([(2, 3, "scalar")])
    with pytest.raises(ValueError, match="unknown kind"):
        BlockStructure([(2, 2, "diagonal")])
    with pytest.raises(ValueError, match="sizes must be positive"):
        BlockStructure([0, 2])
    with pytest.raises(ValueError, match="empty"):
        BlockStructure([])
    with pytest.raises(ValueError, match="FRD array"):
        mu_lower_bound(np.zeros((2, 2, 2, 2)), [2], progress=False)
