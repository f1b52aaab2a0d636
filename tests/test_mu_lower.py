"""Tests of cfs_support.mu_lower: power-iteration lower bound of eq. 6.5 (Section 6.3.3)."""
import numpy as np

from cfs_support.mu_lower import lower_bound_search
from cfs_support.mu_structure import BlockStructure, as_mu_matrix


def _crandn(rng, *shape):
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


def test_lower_bound_is_attained_by_its_perturbation():
    rng = np.random.default_rng(40)
    s = BlockStructure([2, (2, 2, "scalar"), 1])
    M = as_mu_matrix(_crandn(rng, 5, 5, 5), s)
    lo, Q = lower_bound_search(M, s, [], 30, np.random.default_rng(0), 3)
    assert np.all(np.linalg.svd(Q, compute_uv=False)[:, 0] <= 1 + 1e-12)
    np.testing.assert_allclose(np.abs(np.linalg.eigvals(M @ Q)).max(axis=1), lo, rtol=1e-10)
    # below the unstructured bound sigma_max(M), above the spectral radius of M for full blocks only
    assert np.all(lo <= np.linalg.svd(M, compute_uv=False)[:, 0] * (1 + 1e-12))


def test_single_full_block_gives_sigma_max():
    rng = np.random.default_rng(41)
    s = BlockStructure([(3, 4)])
    M = as_mu_matrix(_crandn(rng, 4, 4, 3), s)
    # power iteration converges like (sigma_2 / sigma_1)^(2 iters): 200 iterations
    # reach rounding level for these gaps (the smallest ratio here is below 0.9)
    sv = np.linalg.svd(M, compute_uv=False)
    assert np.all(sv[:, 1] / sv[:, 0] < 0.9)
    lo, _ = lower_bound_search(M, s, [], 200, np.random.default_rng(0), 2)
    np.testing.assert_allclose(lo, np.linalg.svd(M, compute_uv=False)[:, 0], rtol=1e-8)
