"""Tests of the peer-style two-chain modal-test generator (a truth-side simulator)."""
import ast
from pathlib import Path

import numpy as np
import pytest

from cfs_support.truth.lumped_chain import chain_modal_test, chain_pair, pair_separations


def test_modal_sum_is_the_exact_receptance():
    s = chain_pair()
    w = np.linspace(5.0, 200.0, 97)
    H = s.frf(w)
    # both sides are O(1/(2 zeta k)) with condition ~ 1/zeta: 1e-12 relative is round-off
    assert np.max(np.abs(H - s.modal_frf(w))) <= 1e-12 * np.max(np.abs(H))
    # mass-normalised shapes: Phi^T M Phi = I, Phi^T K Phi = diag(f^2)
    V = s.shapes
    assert np.allclose(V.T @ s.M @ V, np.eye(6), atol=1e-12)
    assert np.allclose(V.T @ s.K @ V, np.diag(s.f**2), rtol=1e-12, atol=1e-9 * s.f.max() ** 2)
    assert np.all(np.diff(s.f) > 0)


@pytest.mark.parametrize("sep", [0.05, 0.2, 1.0])
def test_closest_pair_has_the_requested_separation(sep):
    s = chain_pair(separation=sep)
    seps = pair_separations(s.f, s.zeta)
    assert np.isclose(seps.min(), sep, rtol=1e-9)
    assert s.k_coupling < 5000.0                # weaker than the chain springs


def test_noise_free_h1_is_exact():
    t = chain_modal_test(1, noise=0.0, n_realizations=2)
    # H1 = Gyu Guu^-1 with exact spectra: round-off of an FFT and a 2x2 solve
    assert np.max(np.abs(t.H - t.H_exact)) <= 1e-10 * np.max(np.abs(t.H_exact))
    assert t.H.shape == (t.omega.size, 6, 2)
    assert t.form == "receptance"


def test_noisy_h1_error_matches_its_noise_floor_and_is_seeded():
    t = chain_modal_test(3)
    t2 = chain_modal_test(3)
    assert np.array_equal(t.H, t2.H)
    err = float(np.sum(np.abs(t.H - t.H_exact) ** 2))
    # the floor estimates E|H1 - H|^2 from 16 - 2 residual degrees of freedom per line
    # over ~1150 lines x 12 channels: a chi-square spread of a few per cent; 30 % is generous
    assert 0.7 * t.noise_floor < err < 1.3 * t.noise_floor
    rel = np.linalg.norm(t.H - t.H_exact) / np.linalg.norm(t.H_exact)
    assert 1e-3 < rel < 0.05                    # 2 % time-signal noise, 16 averages


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="separation"):
        chain_pair(separation=-1)
    with pytest.raises(ValueError, match="zeta must be"):
        chain_pair(zeta=[0.01, 0.02])
    with pytest.raises(ValueError, match="input DOFs"):
        chain_pair(inputs=(0, 9))
    with pytest.raises(ValueError, match="n_realizations"):
        chain_modal_test(0, n_realizations=1)
    with pytest.raises(ValueError, match="band_hz"):
        chain_modal_test(0, band_hz=(2.0, 40.0))
    with pytest.raises(TypeError, match="rng"):
        chain_modal_test("seed")


def test_imports_only_validation_from_the_package():
    src = Path(__file__).resolve().parent.parent / "cfs_support" / "truth" / "lumped_chain.py"
    tree = ast.parse(src.read_text())
    mods = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level > 0}
    assert mods <= {"validation"}
