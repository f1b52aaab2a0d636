"""Tests of cfs_support.mu_structure: the block structure of Delta (Section 6.3.2)."""
import numpy as np
import pytest

from cfs_support.mu_structure import (BlockStructure, as_mu_matrix, as_structure, block_diag_scales,
                                      frequency_chunks)


def test_bad_structures():
    with pytest.raises(ValueError, match="must be square"):
        BlockStructure([(2, 3, "scalar")])
    with pytest.raises(ValueError, match="unknown kind"):
        BlockStructure([(2, 2, "diagonal")])
    with pytest.raises(ValueError, match="sizes must be positive"):
        BlockStructure([0, 2])
    with pytest.raises(ValueError, match="empty"):
        BlockStructure([])
    with pytest.raises(ValueError, match="sizes must be integers"):
        BlockStructure([(1.5, 2)])


def test_structure_conversions():
    s = BlockStructure.from_ab13md([1, 2, 3], [1, 2, 2])
    assert s.kinds == ["real", "full", "full"]
    nb, it = s.to_ab13md()
    assert list(nb) == [1, 2, 3] and list(it) == [1, 2, 2]
    with pytest.raises(ValueError, match="AB13MD handles only"):
        BlockStructure([(2, 2, "scalar")]).to_ab13md()
    with pytest.raises(ValueError, match="itype entries must be 1"):
        BlockStructure.from_ab13md([2], [3])
    assert BlockStructure([3, (2, 1)]).n_rows == 4 and BlockStructure([3, (2, 1)]).n_cols == 5


def test_rows_and_columns_of_each_block():
    s = BlockStructure([(2, 3), (2, 2, "scalar"), 1])
    # block k owns q_k rows and p_k columns of M
    assert (s.n_rows, s.n_cols) == (6, 5)
    assert s.rows == [slice(0, 3), slice(3, 5), slice(5, 6)]
    assert s.cols == [slice(0, 2), slice(2, 4), slice(4, 5)]
    assert list(s.row_block) == [0, 0, 0, 1, 1, 2] and list(s.col_block) == [0, 0, 1, 1, 2]
    assert as_structure(s) is s and as_structure([2]).blocks == [(2, 2, "full")]


def test_as_mu_matrix_shapes_and_errors():
    s = BlockStructure([1, 2])
    A = as_mu_matrix(np.eye(3), s)
    assert A.shape == (1, 3, 3) and np.iscomplexobj(A)
    with pytest.raises(ValueError, match="imply 3 x 3"):
        as_mu_matrix(np.eye(4), s)


def test_block_diag_scales_and_chunks():
    s = BlockStructure([(2, 1), (2, 2, "scalar")])
    D2 = np.array([[[2.0, 0.5], [0.5, 1.0]]])
    DL = block_diag_scales([np.array([3.0]), D2], s, left=True)
    DR = block_diag_scales([np.array([3.0]), D2], s, left=False)
    # full block (p=2, q=1): one row, two columns of M
    np.testing.assert_array_equal(DL[0], [[3, 0, 0], [0, 2, 0.5], [0, 0.5, 1]])
    np.testing.assert_array_equal(DR[0], [[3, 0, 0, 0], [0, 3, 0, 0], [0, 0, 2, 0.5], [0, 0, 0.5, 1]])
    ch = frequency_chunks(7, 3)
    assert ch == [slice(0, 3), slice(3, 6), slice(6, 7)]


def test_bad_block_entries_are_named():
    with pytest.raises(TypeError, match=r"block 0: True is a bool, not a block size"):
        BlockStructure([True, True])
    with pytest.raises(TypeError, match=r"block 0: expected an int n, \(p, q\) or \(p, q, kind\), got float 2.0"):
        BlockStructure([2.0, 3])
    with pytest.raises(TypeError, match="got str '2'"):
        BlockStructure(["2"])
    with pytest.raises(ValueError, match="sizes must be integers"):
        BlockStructure([(True, 2)])
    # numpy integers and arrays of two sizes are fine
    assert BlockStructure([np.int64(2), np.array([1, 3])]).blocks == [(2, 2, "full"), (1, 3, "full")]


def test_power_of_two_scale_is_exact():
    from cfs_support.mu_structure import power_of_two_scale
    rng = np.random.default_rng(3)
    M = rng.standard_normal((4, 3, 3)) * np.array([1e-9, 1.0, 1e9, 0.0])[:, None, None]
    c = power_of_two_scale(M)
    assert np.all(np.log2(c) == np.round(np.log2(c))) and c[3] == 1.0
    nrm = np.linalg.norm(M.reshape(4, -1), axis=1)
    assert np.all(np.abs(np.log2(nrm[:3] / c[:3])) <= 0.5 + 1e-12)
    np.testing.assert_array_equal((M / c[:, None, None]) * c[:, None, None], M)


def test_scale_free_data_is_the_same_for_multiples_of_M():
    from cfs_support.mu_structure import SCALE_FREE_BITS, scale_free_data
    rng = np.random.default_rng(4)
    M = (rng.standard_normal((6, 3, 3)) + 1j * rng.standard_normal((6, 3, 3))) \
        * np.exp(3 * rng.standard_normal((6, 3, 1)))
    M[2] = 0.0
    M[3, 0, 1] = 0.0
    Mq, s = scale_free_data(M)
    # largest modulus ~1, zeros stay zero, relative change at most 2**-bits
    assert s[2] == 1.0 and np.all(Mq[2] == 0) and Mq[3, 0, 1] == 0
    X = M / s[:, None, None]
    for part in (np.real, np.imag):
        err = np.abs(part(Mq) - part(X))
        assert np.all(err <= 2.0 ** -SCALE_FREE_BITS * np.abs(part(X)))     # mantissa in [1/2, 1)
    # multiples of M give the same data (this seeded M has no rounding ties)
    for c in (1e-8, 3.0, 1e7, 2.0 ** 40):
        np.testing.assert_array_equal(scale_free_data(c * M)[0], Mq)
    with pytest.raises(ValueError, match="bits must be"):
        scale_free_data(M, bits=60)
