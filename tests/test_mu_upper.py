"""Tests of cfs_support.mu_upper: the D / D-G scaling upper bound of eq. 6.5 (Section 6.3.3)."""
import numpy as np
import slycot

from cfs_support.mu_structure import BlockStructure, as_mu_matrix, block_diag_scales
from cfs_support.mu_upper import dscale_upper_bound


def _crandn(rng, *shape):
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


def test_returned_scales_achieve_the_bound_and_match_ab13md():
    rng = np.random.default_rng(30)
    s = BlockStructure([2, 1, 3])
    M = as_mu_matrix(_crandn(rng, 5, 6, 6) * np.exp(rng.standard_normal((5, 6, 1))), s)
    sol = dscale_upper_bound(M, s, progress=False)
    DL = block_diag_scales(sol.d_scales, s, left=True)
    DR = block_diag_scales(sol.d_scales, s, left=False)
    A = DL @ M @ np.linalg.inv(DR)
    np.testing.assert_allclose(sol.scaled, A, rtol=1e-12, atol=1e-14 * np.abs(A).max())
    np.testing.assert_allclose(np.linalg.svd(A, compute_uv=False)[:, 0], sol.upper, rtol=1e-12)
    nb, it = s.to_ab13md()
    ab = np.array([slycot.ab13md(m, nb, it)[0] for m in M])
    np.testing.assert_allclose(sol.upper, ab, rtol=1e-4)
    assert sol.g_scales == [None, None, None]


def test_complex_treatment_of_real_blocks_is_not_below_dg():
    rng = np.random.default_rng(31)
    s = BlockStructure([(1, 1, "real"), 2])
    M = as_mu_matrix(_crandn(rng, 4, 3, 3), s)
    dg = dscale_upper_bound(M, s, progress=False, mixed=True)
    cx = dscale_upper_bound(M, s, progress=False, mixed=False)
    # the D-G bound starts at the complex optimum: never above it
    assert np.all(dg.upper <= cx.upper * (1 + 1e-12))
    np.testing.assert_array_equal(cx.g_scales[0], 0.0)


def test_single_matrix_default_is_ab13md_certificate_polished_only_where_it_improves():
    """One matrix, mixed AB13MD structure: the default starts from AB13MD's certificate and
    polishes where a probe step improves it -- never above the certificate alone
    (method="ab13md"), and on this seeded purely real case (AB13MD stops early) lower by
    more than 1e-4 relative; on a case where AB13MD's point is optimal, the same value."""
    for seed, structure, gain in ((521, [(1, 1, "real")] * 2, True), (502, [(1, 1, "real"), 2], False)):
        rng = np.random.default_rng(seed)
        if seed == 521:
            int(rng.integers(2, 6))
        s = BlockStructure(structure)
        M = as_mu_matrix(_crandn(rng, s.n_rows, s.n_cols), s)
        auto = dscale_upper_bound(M, s, progress=False).upper[0]
        cert = dscale_upper_bound(M, s, progress=False, method="ab13md").upper[0]
        nb, it = s.to_ab13md()
        ab = slycot.ab13md(M[0], nb, it)[0]
        assert auto <= cert * (1 + 1e-12) and auto <= ab * (1 + 1e-6)
        if gain:
            assert auto < ab * (1 - 1e-4)
        else:
            np.testing.assert_allclose(auto, cert, rtol=1e-9)


def test_ab13md_failure_falls_back_to_the_own_optimisation():
    """If SLICOT AB13MD raises, the single-matrix path (and method="ab13md") uses this module's
    D-G optimisation: never above the complex bound, and within 1e-4 of the normal result."""
    from unittest import mock

    rng = np.random.default_rng(3)
    s = BlockStructure([(1, 1, "real"), (1, 1, "real"), 2])
    M = as_mu_matrix(_crandn(rng, 4, 4), s)
    ref = dscale_upper_bound(M, s, progress=False).upper
    cx = dscale_upper_bound(M, s, progress=False, mixed=False).upper
    with mock.patch.object(slycot, "ab13md", side_effect=ArithmeticError("SLICOT failure")):
        for method in ("auto", "ab13md"):
            up = dscale_upper_bound(M, s, progress=False, method=method).upper
            assert np.all(up <= cx * (1 + 1e-12))
            np.testing.assert_allclose(up, ref, rtol=1e-4)
