"""Tests of cfs_support.identification: the fitters fit_thesis, fit_modal, fit_staged (thesis Chapter 3).

Numbers measured with these tests are in the docstrings (thesis values in
parentheses).
"""
import numpy as np
import pytest

from cfs_support import frf_model
from cfs_support.benchmark_problems import benchmark_problem
from cfs_support.frf_model import total_error
from cfs_support.identification import assemble_simo, fit_modal, fit_staged, fit_thesis
from cfs_support.initial_estimation import initial_estimates
from cfs_support.modal import ModalModel

def _residues(model):
    """Gauge-free parameters: residue matrices c^(m) b^(m), modes sorted by frequency."""
    m = model.sorted()
    return np.einsum("im,mj->mij", m.c, m.b)


def _relerr(a, b):
    return np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.abs(np.asarray(b)))


def test_best_method_exact_recovery_from_automatic_estimates():
    """Noiseless 3x2, 4 modes, residual: recovered to < 1e-6 (measured ~1e-12)."""
    rng = np.random.default_rng(11)
    true = ModalModel(f=[4.0, 6.5, 11.0, 17.0], zeta=[0.01, 0.02, 0.015, 0.01], c=rng.normal(size=(3, 4)),
                      b=rng.normal(size=(4, 2)), residual=0.1 * rng.normal(size=(3, 2)))
    w = np.geomspace(2, 25, 400)
    res = fit_modal(w, true.frd(w), 4, progress=False)
    m = res.model
    assert res.converged, res.message
    assert _relerr(m.f, true.f) < 1e-6
    assert _relerr(m.zeta, true.zeta) < 1e-6
    assert np.max(np.abs(_residues(m) - _residues(true))) < 1e-6 * np.max(np.abs(_residues(true)))
    assert np.allclose(m.residual, true.residual, atol=1e-6)
    assert res.history[-1] < 1e-12 * res.history[0]
    assert res.n_iter == len(res.history) - 1 and res.wall_time > 0


def test_actuator_dynamics_and_poles_identified():
    """Proof-mass actuator factors (eq. 5.2) on 2 of 3 inputs; poles fitted from a wrong start."""
    rng = np.random.default_rng(3)
    true = ModalModel(f=[5.0, 9.0, 14.0, 22.0], zeta=[0.01, 0.015, 0.012, 0.02], c=rng.normal(size=(3, 4)),
                      b=rng.normal(size=(4, 3)), residual=0.05 * rng.normal(size=(3, 3)), actuator_inputs=(1, 2),
                      actuator_gain=[1.0, 1.0], actuator_poles=[[6.0, 30.0], [12.0, 40.0]])
    w = np.geomspace(2, 40, 300)
    H = true.frd(w)
    res = fit_modal(w, H, 4, actuator_inputs=(1, 2), actuator_poles=[[8.0, 25.0], [10.0, 50.0]],
                    fit_actuator_poles=True, progress=False)
    m = res.model
    assert _relerr(m.f, true.f) < 1e-6
    assert np.allclose(np.sort(m.actuator_poles.real, axis=1), [[6.0, 30.0], [12.0, 40.0]], rtol=1e-6)
    assert np.max(np.abs(m.frd(w) - H)) < 1e-8 * np.max(np.abs(H))
    # the exact state-space conversion carries the actuator states
    sys = m.to_statespace()
    assert sys.nstates == 2 * 4 + 2 * 2
    assert np.allclose(np.moveaxis(sys(1j * w), -1, 0), m.frd(w), atol=1e-10 * np.max(np.abs(H)))


def test_staged_procedure_3_5_2():
    """SIMO -> restricted MIMO -> full MIMO on Table 3.2 data."""
    P = benchmark_problem("table_3_2")
    res = fit_staged(P["omega"], P["H"], P["initial"], method="lm", residual="none", progress=False)
    m, _ = res.model.normalized(input=0)
    assert _relerr(m.b, P["exact"].b) < 1e-6 and _relerr(m.f, P["exact"].f) < 1e-9
    st = res.info["stages"]
    # the restricted stage changed only the second input's weights
    assert np.allclose(st["restricted_mimo"].model.f, st["simo"].model.f)
    assert np.allclose(st["restricted_mimo"].model.c, st["simo"].model.c)
    res_t = fit_staged(P["omega"], P["H"], P["initial"], method="thesis", residual="none",
                       max_iter=(60, 30, 60), progress=False)
    assert res_t.final_error < 0.01 * total_error(P["initial"], P["omega"], P["H"])


def test_keyboard_interrupt_returns_best_so_far(monkeypatch):
    P = benchmark_problem("table_3_1_uncorrupted")
    orig = frf_model.ModalParameterLayout.evaluate
    calls = {"n": 0}

    def flaky(self, x, w, jac=False):
        calls["n"] += 1
        if calls["n"] == 200:  # once, as a user pressing Ctrl-C mid-fit
            raise KeyboardInterrupt
        return orig(self, x, w, jac)

    monkeypatch.setattr(frf_model.ModalParameterLayout, "evaluate", flaky)
    res = fit_thesis(P["omega"], P["H"], P["initial"], residual="none", max_iter=150, progress=True)
    assert not res.converged and "interrupted" in res.message
    assert 0 < res.n_iter < 150 and res.final_error < res.initial_error


def _data():
    P = benchmark_problem("table_3_2")
    return P["omega"], P["H"], P["initial"]


def test_bad_input_nan():
    w, H, ini = _data()
    H = H.copy()
    H[3, 0, 1] = np.nan
    with pytest.raises(ValueError, match="NaN or inf"):
        fit_modal(w, H, 2, progress=False)
    with pytest.raises(ValueError, match="NaN or inf"):
        fit_thesis(w, H, ini, progress=False)


def test_bad_input_grid_not_increasing():
    w, H, ini = _data()
    w = w.copy()
    w[[4, 5]] = w[[5, 4]]
    with pytest.raises(ValueError, match="strictly increasing"):
        fit_modal(w, H, 2, progress=False)
    with pytest.raises(ValueError, match="strictly increasing"):
        initial_estimates(w, H, 2)


def test_bad_input_shapes():
    w, H, ini = _data()
    with pytest.raises(ValueError, match="frequencies but the frequency grid has"):
        fit_modal(w[:-1], H, 2, progress=False)
    with pytest.raises(ValueError, match="outputs"):
        fit_thesis(w, H[:, :1, :], ini, progress=False)
    with pytest.raises(ValueError, match="initial model has"):
        fit_modal(w, H[:, :, :1], initial=ini, progress=False)
    with pytest.raises(ValueError, match=r"shape \(nf, ny, nu\)"):
        fit_modal(w, H[:, :, :, None], 2, progress=False)
    with pytest.raises(ValueError, match="SIMO FRF 1 has shape"):
        assemble_simo([H[:, :, 0], H[:, :1, 1]])


def test_bad_input_too_many_modes():
    w, H, ini = _data()
    P1 = benchmark_problem("table_3_1_uncorrupted")
    with pytest.raises(ValueError, match="more modes than the data can support"):
        fit_modal(w[:10], H[:10], 5, progress=False)
    with pytest.raises(ValueError, match="more modes than the data can support"):
        initial_estimates(P1["omega"], P1["H"], 3)  # one resonance cannot support three modes
    with pytest.raises(ValueError, match="positive integer"):
        fit_modal(w, H, 0, progress=False)


def test_bad_input_damping_bounds():
    w, H, ini = _data()
    for bounds in [(0.0, 0.5), (0.01, 1.0), (0.2, 0.1), (-0.1, 0.5)]:
        with pytest.raises(ValueError, match="damping bounds"):
            fit_modal(w, H, initial=ini, zeta_bounds=bounds, progress=False)
        with pytest.raises(ValueError, match="damping bounds"):
            fit_thesis(w, H, ini, zeta_bounds=bounds, progress=False)


def test_fit_modal_interrupt_returns_a_model(monkeypatch):
    P = benchmark_problem("table_3_2")
    orig = frf_model.ModalParameterLayout.evaluate
    calls = {"n": 0}

    def flaky(self, x, w, jac=False):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return orig(self, x, w, jac)

    monkeypatch.setattr(frf_model.ModalParameterLayout, "evaluate", flaky)
    res = fit_modal(P["omega"], P["H"], initial=P["initial"], residual="none", progress=False)
    assert not res.converged and "interrupted" in res.message
    assert res.final_error < res.initial_error  # the poles were already found by variable projection


def _zoh_model():
    rng = np.random.default_rng(7)
    return ModalModel(f=[5.0, 5.2, 14.0, 24.0], zeta=[0.012, 0.011, 0.019, 0.013], c=rng.normal(size=(3, 4)),
                      b=rng.normal(size=(4, 3)), residual=0.05 * rng.normal(size=(3, 3)), actuator_inputs=(2,),
                      actuator_gain=[0.15 * 31 * 160], actuator_poles=[[31.0, 160.0]])


def test_fit_with_hold_recovers_continuous_model_from_zoh_data():
    """Exact ZOH data: with hold_fs the fit recovers f within 1e-4 and zeta within 1e-3 (measured
    ~1e-6 / ~1e-4); without it the dampings are biased (measured > 1 %)."""
    from cfs_support.experiment import exact_frf

    m = _zoh_model()
    w = np.linspace(3, 45, 300)
    Hd = exact_frf(m.to_statespace(), w, fs=200.0)
    kw = dict(actuator_inputs=(2,), actuator_poles=[[25.0, 120.0]], actuator_gain=m.actuator_gain,
              fit_actuator_poles=True, progress=False)
    fit = fit_modal(w, Hd, 4, hold_fs=200.0, **kw).model
    assert _relerr(fit.f, m.f) < 1e-4 and _relerr(fit.zeta, m.zeta) < 1e-3
    assert np.allclose(np.sort(fit.actuator_poles.real.ravel()), [31.0, 160.0], rtol=1e-2)
    plain = fit_modal(w, Hd, 4, **kw).model
    assert _relerr(plain.zeta, m.zeta) > 1e-2
    # the thesis engine accepts the hold model too and lowers the sampled-data error
    r = fit_thesis(w, Hd, fit, residual="none", max_iter=3, hold_fs=200.0, progress=False)
    start = ModalModel(f=fit.f, zeta=fit.zeta, c=fit.c, b=fit.b, actuator_inputs=(2,),
                       actuator_gain=fit.actuator_gain, actuator_poles=fit.actuator_poles)
    assert abs(r.initial_error - total_error(start, w, Hd, hold_fs=200.0)) <= 1e-9 * r.initial_error
    assert r.final_error <= r.initial_error


def test_fit_modal_frequency_bounds():
    """freq_bounds (3.2.4) hold every frequency inside its interval; relative or explicit."""
    true = _zoh_model()
    w = np.linspace(3, 45, 200)
    H = true.frd(w)
    start = ModalModel(f=[5.05, 5.3, 14.5, 23.0], zeta=[0.02] * 4, c=np.ones((3, 4)), b=np.ones((4, 3)),
                       actuator_inputs=(2,), actuator_gain=true.actuator_gain, actuator_poles=true.actuator_poles)
    r = fit_modal(w, H, initial=start, freq_bounds=0.2, progress=False)
    assert _relerr(np.sort(r.model.f), true.f) < 1e-6
    box = np.array([[4.0, 5.1], [5.1, 6.0], [13.0, 15.0], [22.0, 26.0]])
    r = fit_modal(w, H, initial=start, freq_bounds=box, progress=False)
    f = np.sort(r.model.f)
    assert np.all((f >= box[:, 0]) & (f <= box[:, 1]))
    tight = np.array([[5.06, 5.1], [5.1, 6.0], [13.0, 15.0], [22.0, 26.0]])  # excludes mode 1 at 5.0
    f = np.sort(fit_modal(w, H, initial=start, freq_bounds=tight, progress=False).model.f)
    assert f[0] >= 5.06 - 1e-12
    with pytest.raises(ValueError, match="freq_bounds must be a relative tolerance"):
        fit_modal(w, H, initial=start, freq_bounds=np.ones((2, 2)), progress=False)
