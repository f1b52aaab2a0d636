"""Tests of cfs_support.validation: the shared input validators."""
import numpy as np
import pytest

from cfs_support.validation import as_finite_matrix, as_frd_array, as_frequency_grid, as_rng


def test_frequency_grid_errors_name_the_problem():
    assert as_frequency_grid([1, 2, 3]).dtype == float
    with pytest.raises(ValueError, match="strictly increasing"):
        as_frequency_grid([1.0, 3.0, 2.0])
    with pytest.raises(ValueError, match="NaN or inf"):
        as_frequency_grid([1.0, np.nan])
    with pytest.raises(ValueError, match="1-D"):
        as_frequency_grid(np.ones((2, 2)))
    with pytest.raises(ValueError, match="complex"):
        as_frequency_grid([1j, 2j])
    with pytest.raises(ValueError, match="empty"):
        as_frequency_grid([])


def test_frd_array_shapes():
    H = as_frd_array(np.ones(4))
    assert H.shape == (4, 1, 1) and H.dtype == complex
    with pytest.raises(ValueError, match="3 frequencies but the frequency grid has 4"):
        as_frd_array(np.ones((3, 2, 2)), nf=4)
    with pytest.raises(ValueError, match="has 2 outputs \\(ny\\), expected 3"):
        as_frd_array(np.ones((3, 2, 2)), shape=(3, None))
    with pytest.raises(ValueError, match="NaN or inf"):
        as_frd_array(np.full((2, 1, 1), np.inf))
    with pytest.raises(ValueError, match="shape \\(nf, ny, nu\\)"):
        as_frd_array(np.ones((2, 2)))


def test_finite_matrix_and_rng():
    with pytest.raises(ValueError, match="has 2 rows, expected 3"):
        as_finite_matrix(np.ones((2, 2)), shape=(3, None))
    a = as_rng(5).normal(size=3)
    assert np.allclose(a, np.random.default_rng(5).normal(size=3))
    g = np.random.default_rng(1)
    assert as_rng(g) is g
    assert np.allclose(as_rng(None).normal(size=2), np.random.default_rng(0).normal(size=2))
    with pytest.raises(TypeError, match="Generator or an int seed"):
        as_rng("seed")
    with pytest.raises(TypeError, match="Generator or an int seed"):
        as_rng(True)


def test_frd_layout_transposes_and_the_error_names_the_remedy():
    import numpy as np
    import pytest

    from cfs_support.validation import as_frd_array, frd_layout

    H = np.arange(5 * 3 * 2).reshape(5, 3, 2) + 0j        # (nf, ny, nu)
    Hy = np.transpose(H, (1, 0, 2))                       # (n_out, n_freq, n_in)
    assert frd_layout("(n_out, n_freq, n_in)") == ("ny", "nf", "nu")
    with pytest.raises(ValueError, match=r"frequencies along axis 0 \(got shape \(3, 5, 2\)\).*layout='ny,nf,nu'"):
        as_frd_array(Hy, nf=5)
    assert np.array_equal(as_frd_array(Hy, nf=5, layout="ny,nf,nu"), H)
    assert np.array_equal(as_frd_array(np.transpose(H, (1, 2, 0)), nf=5, layout="ny,nu,nf"), H)
    with pytest.raises(ValueError, match="layout must name the axes"):
        frd_layout("nf,ny,ny")


def test_frd_array_siso_length_mismatch_names_the_grid():
    """A 1-D (SISO) response whose length does not match the grid: a named error, no IndexError."""
    from cfs_support.validation import as_frd_array
    with pytest.raises(ValueError, match="40 frequencies but the frequency grid has 50"):
        as_frd_array(np.ones(40), nf=50)
    # a 3-D array stored (ny, nf, nu) gets the layout hint
    with pytest.raises(ValueError, match="layout='ny,nf,nu'"):
        as_frd_array(np.ones((2, 50, 3)), nf=50)


def test_comparison_pair_checks_shape_and_zero_reference():
    from cfs_support.validation import as_comparison_pair
    a, b = as_comparison_pair([1.0, 2.0], [1.0, 0.0])
    assert a.shape == b.shape == (2,)
    with pytest.raises(ValueError, match=r"cannot compare FRFs of shapes \(2,\) and \(3,\)"):
        as_comparison_pair(np.ones(2), np.ones(3), what="FRFs")
    with pytest.raises(ValueError, match="H is identically zero"):
        as_comparison_pair(np.ones(2), np.zeros(2), reference="H")
