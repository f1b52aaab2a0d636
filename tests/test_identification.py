"""Tests of cfs_support.identification: the fitters fit_thesis, fit_modal, fit_staged (thesis Chapter 3).

Numbers measured with these tests are in the docstrings (thesis values in
parentheses).
"""
import numpy as np
import pytest

from cfs_support import frf_model
from cfs_support.benchmark_problems import benchmark_problem
from cfs_support.frf_model import total_error
from cfs_support.identification import (
    assemble_simo,
    ensemble_statistics,
    fit_modal,
    fit_staged,
    fit_thesis,
    fit_thesis_ensemble,
)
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
    orig = frf_model.ModalParameterLayout.on_grid  # what the fitters (and evaluate) evaluate the model with
    calls = {"n": 0}

    def flaky_grid(self, w):
        T_of = orig(self, w)
        return lambda x, jac=False: flaky(T_of, x, jac)

    def flaky(T_of, x, jac=False):
        calls["n"] += 1
        if calls["n"] == 200:  # once, as a user pressing Ctrl-C mid-fit
            raise KeyboardInterrupt
        return T_of(x, jac)

    monkeypatch.setattr(frf_model.ModalParameterLayout, "on_grid", flaky_grid)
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
    orig = frf_model.ModalParameterLayout.on_grid  # what the fitters (and evaluate) evaluate the model with
    calls = {"n": 0}

    def flaky_grid(self, w):
        T_of = orig(self, w)
        return lambda x, jac=False: flaky(T_of, x, jac)

    def flaky(T_of, x, jac=False):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return T_of(x, jac)

    monkeypatch.setattr(frf_model.ModalParameterLayout, "on_grid", flaky_grid)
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


# ------------------------------------------------ ensembles of perturbed starts
def test_ensemble_statistics_values():
    st = ensemble_statistics([[1.0, 10.0], [2.0, 20.0], [3.0, 30.0], [4.0, 40.0], [5.0, 50.0]])
    assert np.allclose(st["median"], [3, 30]) and np.allclose(st["q25"], [2, 20]) and np.allclose(st["q75"], [4, 40])
    assert np.allclose(st["iqr"], [2, 20]) and np.allclose(st["range"], [4, 40]) and st["n"] == 5
    assert ensemble_statistics([7.0])["median"] == 7.0
    with pytest.raises(ValueError, match="at least one sample"):
        ensemble_statistics(np.zeros((0, 2)))


def test_fit_thesis_ensemble_is_seeded_and_starts_from_the_thesis_start():
    """Table 3.1 (a well-conditioned problem, 10 iterations): member 0 is the plain run; the same
    seed gives the same ensemble; the perturbed members end within 1e-6 of it (no chaos here),
    with or without joblib workers."""
    P = benchmark_problem("table_3_1_uncorrupted")
    args = (P["omega"], P["H"], P["initial"])
    kw = dict(residual="none", max_iter=10)
    e1 = fit_thesis_ensemble(*args, n_starts=3, seed=4, progress=True, **kw)
    e2 = fit_thesis_ensemble(*args, n_starts=3, seed=4, progress=False, n_jobs=2, **kw)
    single = fit_thesis(*args, progress=False, **kw)
    assert np.array_equal(e1.results[0].history, single.history)
    for k in e1.samples:
        assert np.array_equal(e1.samples[k], e2.samples[k]), k
    assert e1.samples["f"].shape == (3, 1) and e1.samples["c"].shape == (3, 1, 1)
    assert np.all(e1.relative_spread("f") < 1e-6)
    e3 = fit_thesis_ensemble(*args, n_starts=2, seed=4, include_unperturbed=False, progress=False, **kw)
    assert not np.array_equal(e3.results[0].history, single.history)
    rows = e1.spread_rows([("f", "f", (0,)), ("error", "final_error", ())])
    assert rows[0][0] == "f" and rows[0][1] == e1.statistics["f"]["median"][0] and len(rows[1]) == 7


def test_fit_thesis_ensemble_bad_input_and_interrupt(monkeypatch):
    w, H, ini = _data()
    for kw, match in ((dict(n_starts=0), "n_starts"), (dict(perturbation=-1e-12), "perturbation"),
                      (dict(perturbation=0.1), "perturbation"), (dict(n_jobs=0), "n_jobs")):
        with pytest.raises(ValueError, match=match):
            fit_thesis_ensemble(w, H, ini, progress=False, **kw)
    with pytest.raises(TypeError, match="ModalModel"):
        fit_thesis_ensemble(w, H, "model", progress=False)
    # Ctrl-C in a member stops the ensemble after that member, flagged
    orig = frf_model.ModalParameterLayout.on_grid  # what the fitters (and evaluate) evaluate the model with
    calls = {"n": 0}

    def flaky_grid(self, w):
        T_of = orig(self, w)
        return lambda x, jac=False: flaky(T_of, x, jac)

    def flaky(T_of, x, jac=False):
        calls["n"] += 1
        if calls["n"] == 40:
            raise KeyboardInterrupt
        return T_of(x, jac)

    monkeypatch.setattr(frf_model.ModalParameterLayout, "on_grid", flaky_grid)
    e = fit_thesis_ensemble(w, H, ini, n_starts=4, residual="none", max_iter=20, progress=False)
    assert e.interrupted and e.n_members == 1 and not e.results[0].converged
