"""Tests of cfs_support.initial_estimation: starting estimates of a modal fit (thesis 3.2.4, 3.5.2, 5.4)."""
import numpy as np
import pytest

from cfs_support.identification import assemble_simo, fit_modal
from cfs_support.initial_estimation import fit_residues, initial_estimates, peak_pick, refine_resonance_grid
from cfs_support.modal import ModalModel

def _residues(model):
    """Gauge-free parameters: residue matrices c^(m) b^(m), modes sorted by frequency."""
    m = model.sorted()
    return np.einsum("im,mj->mij", m.c, m.b)


def _relerr(a, b):
    return np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.abs(np.asarray(b)))


def test_assemble_simo_and_fit_residues_exact():
    rng = np.random.default_rng(0)
    true = ModalModel(f=[3.0, 7.0], zeta=[0.02, 0.03], c=rng.normal(size=(3, 2)), b=rng.normal(size=(2, 2)),
                      residual=rng.normal(size=(3, 2)))
    w = np.linspace(1, 10, 60)
    H = true.frd(w)
    assert np.array_equal(assemble_simo([H[:, :, 0], H[:, :, 1:]]), H)
    R, D = fit_residues(w, H, true.f, true.zeta)
    assert np.allclose(R, _residues(true), atol=1e-10)
    assert np.allclose(D, true.residual, atol=1e-10)


def test_peak_pick_finds_separated_peaks():
    true = ModalModel(f=[3.0, 7.0], zeta=[0.01, 0.01], c=[[1.0, 1.0]], b=[[1.0], [1.0]])
    w = np.linspace(1, 10, 2000)
    f, z = peak_pick(w, true.frd(w), 2)
    assert np.allclose(f, [3.0, 7.0], rtol=2e-3)
    assert np.allclose(z, 0.01, rtol=0.3)


def test_automatic_estimates_cfs_like_close_modes_with_noise():
    """6x6, 9 modes with Table 3.3 frequencies (pair 5.557 / 5.602 at zeta 0.5 %, pair
    24.75 / 24.88), 1 % proportional noise: all frequencies < 0.05 % (measured max 7e-5 rel),
    dampings < 3 % (measured max 0.34 %)."""
    rng = np.random.default_rng(1)
    f = np.array([5.557, 5.602, 10.2577, 14.04, 14.50, 22.81, 24.75, 24.88, 39.99])
    z = np.array([0.005, 0.005, 0.0111, 0.019, 0.019, 0.0186, 0.0132, 0.0135, 0.0151])
    true = ModalModel(f=f, zeta=z, c=rng.normal(size=(6, 9)), b=rng.normal(size=(9, 6)),
                      residual=0.05 * rng.normal(size=(6, 6)))
    w = np.unique(np.concatenate([np.geomspace(3, 45, 300), np.linspace(5.3, 5.9, 31)]))
    H0 = true.frd(w)
    H = H0 + 0.01 * np.abs(H0) * (rng.standard_normal(H0.shape) + 1j * rng.standard_normal(H0.shape)) / np.sqrt(2)
    est, info = initial_estimates(w, H, 9, return_info=True)
    assert np.all(np.abs(est.f / f - 1) < 5e-3)  # the LSCF start already separates both pairs
    res = fit_modal(w, H, initial=est, progress=False)
    assert res.converged
    assert np.all(np.abs(res.model.f / f - 1) < 5e-4)
    assert np.all(np.abs(res.model.zeta / z - 1) < 0.03)


def _light_model():
    """Two modes with zeta = 1e-4 / 3e-4 (Table 5.1-like light damping), 2 x 2."""
    return ModalModel(f=[0.53, 1.8], zeta=[1e-4, 3e-4], c=[[1.0, 0.5], [0.7, -1.2]], b=[[1.0, 0.4], [1.0, -0.8]])


def test_refine_resonance_grid_resolves_half_power_bands():
    """Survey of 300 log points (spacing 1e-2 relative, 100x the bandwidth): after zooming every
    TRUE half-power band [f(1 - zeta), f(1 + zeta)] holds >= points_per_bandwidth samples, each
    frequency is measured once, and a noise-free fit on the refined grid recovers zeta to 1e-6
    (measured: 4 rounds, 684 frequencies)."""
    true = _light_model()
    calls = []

    def measure(w):
        calls.append(np.array(w))
        return true.frd(w)

    w0 = np.geomspace(0.2, 4.0, 300)
    w, H, info = refine_resonance_grid(measure, w0, 2, points_per_bandwidth=8)
    assert info["resolved"] and info["rounds"] >= 2
    assert np.all(np.diff(w) > 0) and np.all(np.isin(w0, w))
    allw = np.concatenate(calls)
    assert allw.size == w.size and np.unique(allw).size == w.size  # each frequency measured once
    assert np.allclose(H, true.frd(w), rtol=0, atol=1e-12 * np.abs(H).max())
    for f, z in zip(true.f, true.zeta):
        assert np.sum(np.abs(w / f - 1) < z) >= 8
    assert np.allclose(info["peaks"], true.f, rtol=2 * true.zeta.max())
    fit = fit_modal(w, H, 2, progress=False).model
    assert np.allclose(fit.zeta, true.zeta, rtol=1e-6)
    assert np.allclose(fit.f, true.f, rtol=1e-9)


def test_refine_resonance_grid_warns_when_unresolved_and_rejects_bad_input():
    true = _light_model()
    w0 = np.geomspace(0.2, 4.0, 100)
    with pytest.warns(RuntimeWarning, match="not resolved after 0 rounds"):
        w, H, info = refine_resonance_grid(true.frd, w0, 2, max_rounds=0)
    assert not info["resolved"] and w.size == w0.size
    with pytest.raises(TypeError, match="callable"):
        refine_resonance_grid(np.zeros(3), w0, 2)
    with pytest.raises(ValueError, match="n_peaks"):
        refine_resonance_grid(true.frd, w0, 0)
    with pytest.raises(ValueError, match="points_per_bandwidth"):
        refine_resonance_grid(true.frd, w0, 2, points_per_bandwidth=1)
    with pytest.raises(ValueError, match="bandwidths"):
        refine_resonance_grid(true.frd, w0, 2, bandwidths=0.5)
    with pytest.raises(ValueError, match="must return shape"):
        refine_resonance_grid(lambda w: np.ones((w.size, 2)), w0, 2)
    with pytest.raises(ValueError, match="no resonance peak"):
        refine_resonance_grid(lambda w: np.ones((w.size, 1, 1), complex), w0, 1)
    with pytest.raises(ValueError, match="NaN|finite"):
        refine_resonance_grid(lambda w: np.full((w.size, 1, 1), np.nan), w0, 1)
    with pytest.raises(ValueError):
        refine_resonance_grid(true.frd, w0[::-1], 2)
