"""Tests of cfs_support.identification (thesis Chapter 3 and 5.3).

Numbers measured with these tests are in the docstrings (thesis values in
parentheses).
"""

import numpy as np
import pytest
import scipy.linalg as sla

import cfs_support.identification as ident
from cfs_support.identification import (
    assemble_simo,
    attach_mass_frd,
    benchmark_problem,
    channel_errors,
    fit_modal,
    fit_residues,
    fit_staged,
    fit_thesis,
    identify_modal_weights,
    initial_estimates,
    peak_pick,
    rms_response,
    thesis_benchmarks,
    total_error,
)
from cfs_support.modal import ModalModel


def _residues(model):
    """Gauge-free parameters: residue matrices c^(m) b^(m), modes sorted by frequency."""
    m = model.sorted()
    return np.einsum("im,mj->mij", m.c, m.b)


def _relerr(a, b):
    return np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.abs(np.asarray(b)))


# ------------------------------------------------------------------ basics
def test_channel_errors_eq_3_5():
    P = benchmark_problem("table_3_2")
    w, H, ini = P["omega"], P["H"], P["initial"]
    F = channel_errors(ini, w, H)
    E = ini.frd(w) - H
    assert F.shape == (2, 2)
    assert np.allclose(F, np.sum(np.conj(E) * E, axis=0).real)
    assert np.isclose(total_error(ini, w, H), F.sum())
    assert np.allclose(rms_response(H), np.sqrt(np.sum(np.abs(H) ** 2, axis=(1, 2))))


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


# ------------------------------------------------------ exact recovery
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


# --------------------------------------------------- thesis benchmarks 3.3
def test_benchmark_definitions_are_thesis_values():
    tb = thesis_benchmarks()
    assert tb["table_3_1"]["exact"]["f"] == 18.8496
    assert tb["table_3_1"]["initial"] == {"f": 18.00, "zeta": 0.140, "gain": 0.30}
    t2 = tb["table_3_2"]
    assert t2["exact"]["b"] == [[1.00, 0.50], [1.00, -15.00]]
    assert t2["exact"]["c"] == [[0.80, 0.10], [-0.20, -1.00]]
    assert t2["initial"]["c"] == [[1e-4, 1e-4], [1e-4, 1e-4]]
    P = benchmark_problem("table_3_1_uncorrupted")
    # our grid (the thesis gives none) gives an initial error close to the thesis's 916.4
    assert abs(total_error(P["initial"], P["omega"], P["H"]) - 916.4) < 0.01 * 916.4
    assert np.allclose(benchmark_problem("table_3_2", damping_reading="percent")["exact"].zeta, 1e-4)


def test_table_3_1_best_method():
    """Uncorrupted: exact (error 922 -> 0 in ~10 LM steps). Corrupted: error 1032 -> 204.2 < noise 207.7."""
    P = benchmark_problem("table_3_1_uncorrupted")
    res = fit_modal(P["omega"], P["H"], initial=P["initial"], residual="none", progress=False)
    m = res.model
    assert abs(m.f[0] / 18.8496 - 1) < 1e-8 and abs(m.zeta[0] / 0.0166667 - 1) < 1e-8
    assert abs(m.c[0, 0] * m.b[0, 0] - 1.0) < 1e-8
    P = benchmark_problem("table_3_1_corrupted")
    res = fit_modal(P["omega"], P["H"], initial=P["initial"], residual="none", progress=False)
    noise_error = total_error(P["exact"], P["omega"], P["H"])
    assert res.final_error <= noise_error
    assert abs(res.model.f[0] / 18.8496 - 1) < 2e-3


def test_table_3_1_thesis_algorithm_behaves_as_described():
    """150 iterations (N,N,S): uncorrupted 922.5 -> 1.08, f 18.851, zeta 1.83 %, gain 1.08
    (thesis: 916.4 -> 0.367, 18.850, 1.714 %, 1.028); corrupted 1032 -> 208.2 with the
    noise floor at 207.7 (thesis 1231 -> 237.7, floor 228.7)."""
    P = benchmark_problem("table_3_1_uncorrupted")
    res = fit_thesis(P["omega"], P["H"], P["initial"], residual="none", max_iter=150, progress=False)
    assert res.n_iter == 150 and res.info["steps"][:6] == "NNSNNS"
    assert np.all(np.diff(res.history) <= 1e-9 * res.history[0])  # line minimisation never increases
    assert res.final_error < 2.0 < 900 < res.initial_error
    m = res.model
    assert abs(m.f[0] / 18.8496 - 1) < 1e-3
    assert 0.0166667 < m.zeta[0] < 0.02  # like the thesis: damping ends slightly high
    assert 1.0 < m.c[0, 0] * m.b[0, 0] < 1.15  # and the gain slightly high
    P = benchmark_problem("table_3_1_corrupted")
    res = fit_thesis(P["omega"], P["H"], P["initial"], residual="none", max_iter=150, progress=False)
    floor = total_error(P["exact"], P["omega"], P["H"])
    assert res.final_error < 1.05 * floor
    assert abs(res.model.f[0] / 18.8496 - 1) < 2e-3


@pytest.mark.parametrize("reading", ["fraction", "percent"])
def test_table_3_2_best_method_recovers_exact(reading):
    """From the thesis's initial estimates (tiny / wrong-sign weights): all parameters < 0.1 %
    (measured < 1e-9 with either damping reading)."""
    P = benchmark_problem("table_3_2", damping_reading=reading)
    res = fit_modal(P["omega"], P["H"], initial=P["initial"], residual="none", progress=False)
    m, _ = res.model.normalized(input=0)  # Table 3.2 normalisation: actuator 1 weights = 1
    ex = P["exact"]
    for got, want in ((m.f, ex.f), (m.zeta, ex.zeta), (m.c, ex.c), (m.b, ex.b)):
        assert _relerr(got, want) < 1e-3


def test_table_3_2_thesis_algorithm():
    """150 iterations: error 6.47e5 -> 3.8e3, f = 18.840 / 37.7025 (mode 2 weights within 15 %).
    The thesis reports near-exact values after 150 iterations; here that takes ~600
    (then c = 0.90, 0.10, -0.24, -1.00; b2 = 0.51, -15.08; zeta = 1.13 %, 1.00 %, compare
    Table 3.2's final 0.853, 0.099, -0.206, -0.998; 0.484, -15.02; 0.011, 0.010)."""
    P = benchmark_problem("table_3_2")
    res = fit_thesis(P["omega"], P["H"], P["initial"], residual="none", max_iter=150, progress=False)
    assert res.final_error < 0.01 * res.initial_error
    m, _ = res.model.normalized(input=0)
    assert _relerr(m.f, P["exact"].f) < 1e-3
    assert abs(m.b[1, 1] / -15.0 - 1) < 0.15 and abs(m.c[1, 1] / -1.0 - 1) < 0.15
    # the wrong initial sign of sensor 2 was corrected
    assert m.c[1, 0] < 0 and m.c[1, 1] < 0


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


# ------------------------------------------- automatic estimates, close modes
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


# ---------------------------------------------------- modal weights (5.3)
def _chain(m, d, k):
    """Table 5.1 chain: k1, d1 to ground at mass 1; k2, d2 between the masses."""
    M = np.diag(np.asarray(m, float))
    K = np.array([[k[0] + k[1], -k[1]], [-k[1], k[1]]], float)
    D = np.array([[d[0] + d[1], -d[1]], [-d[1], d[1]]], float)
    return M, D, K


def _accelerance(M, D, K, w):
    return np.stack([-(x**2) * np.linalg.inv(K - x**2 * M + 1j * x * D) for x in w])


def test_modal_weights_structure_I():
    """Table 5.1 Structure I, 0.3 added at m2 (and, as a check, at m1).  With the base model
    normalised to b[:, 0] = 1 (force at mass 1) the true modal weights are 1/phi_1m^2 of the
    mass-normalised modes = 4.0623, 1.3265 (thesis Table 5.3: 4.054 / 4.056, 1.325);
    recovered to < 1e-4 for both attachment locations."""
    M, D, K = _chain((1.0, 2.0), (0.001, 0.002), (1.0, 3.0))
    lam, Phi = sla.eigh(K, M)
    assert np.allclose(np.sqrt(lam), [0.5365, 2.2830], atol=1e-4)  # Table 5.1
    alpha_true = 1 / Phi[0] ** 2
    grid_f = list(np.sqrt(lam))
    for at in (0, 1):
        Mm = M.copy()
        Mm[at, at] += 0.3
        grid_f += list(np.sqrt(sla.eigh(K, Mm)[0]))
    w = np.concatenate([np.geomspace(0.2, 4, 200)] + [p * (1 + np.linspace(-0.01, 0.01, 41)) for p in grid_f])
    w = np.unique(w)
    base = fit_modal(w, _accelerance(M, D, K, w), 2, progress=False).model
    base, _ = base.normalized(input=0)
    assert np.allclose(base.zeta, [2.553e-4, 8.160e-4], rtol=2e-3)  # Table 5.1
    for at in (1, 0):
        Mm = M.copy()
        Mm[at, at] += 0.3
        Hm = _accelerance(Mm, D, K, w)
        res = identify_modal_weights(base, w, Hm, base.c[[at]], 0.3, progress=False)
        assert res.converged, res.message
        assert _relerr(res.alpha, alpha_true) < 1e-4
        assert np.allclose(np.abs(np.asarray([4.055, 1.325]) / res.alpha - 1), 0, atol=3e-3)
        pred = attach_mass_frd(base, w, base.c[[at]], res.alpha, 0.3)
        assert np.sum(np.abs(pred - Hm) ** 2) < 1e-4 * np.sum(np.abs(Hm) ** 2)


def test_modal_weight_fit_flags_failure():
    P = benchmark_problem("table_3_2")
    base, w = P["exact"], P["omega"]
    rng = np.random.default_rng(0)
    junk = rng.normal(size=P["H"].shape) + 1j * rng.normal(size=P["H"].shape)
    with pytest.warns(RuntimeWarning, match="did NOT converge"):
        res = identify_modal_weights(base, w, junk, base.c[[0]], 0.5, alpha0=[1.0, 1.0], progress=False)
    assert not res.converged
    with pytest.raises(RuntimeError, match="did NOT converge"):
        identify_modal_weights(base, w, junk, base.c[[0]], 0.5, alpha0=[1.0, 1.0], strict=True, progress=False)


def test_attach_mass_lft_matches_direct_formula_2d():
    """Fig. 5.1 with two directions: compare with the formula evaluated per frequency."""
    rng = np.random.default_rng(5)
    base = ModalModel(f=[2.0, 3.0, 5.0], zeta=[0.01, 0.02, 0.01], c=rng.normal(size=(2, 3)), b=rng.normal(size=(3, 2)))
    cx = rng.normal(size=(2, 3))
    alpha = np.array([0.5, 2.0, 1.5])
    w = np.linspace(1, 6, 7)
    T = attach_mass_frd(base, w, cx, alpha, 0.2)
    for k, x in enumerate(w):
        Q = -(x**2) / ((base.f**2 - x**2) + 2j * base.f * base.zeta * x)
        Tij = (base.c * Q) @ base.b
        Tix = (base.c * Q * alpha) @ cx.T
        Txj = (cx * Q) @ base.b
        Txx = (cx * Q * alpha) @ cx.T
        Km = -0.2 * np.eye(2)
        direct = Tij + Tix @ Km @ np.linalg.inv(np.eye(2) - Txx @ Km) @ Txj
        assert np.allclose(T[k], direct)


# ---------------------------------------------------- interruption, progress
def test_keyboard_interrupt_returns_best_so_far(monkeypatch):
    P = benchmark_problem("table_3_1_uncorrupted")
    orig = ident._Layout.evaluate
    calls = {"n": 0}

    def flaky(self, x, w, jac=False):
        calls["n"] += 1
        if calls["n"] == 200:  # once, as a user pressing Ctrl-C mid-fit
            raise KeyboardInterrupt
        return orig(self, x, w, jac)

    monkeypatch.setattr(ident._Layout, "evaluate", flaky)
    res = fit_thesis(P["omega"], P["H"], P["initial"], residual="none", max_iter=150, progress=True)
    assert not res.converged and "interrupted" in res.message
    assert 0 < res.n_iter < 150 and res.final_error < res.initial_error


# --------------------------------------------------------------- bad input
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


def test_bad_input_modal_weights():
    w, H, ini = _data()
    with pytest.raises(ValueError, match="c_attach has 3 columns"):
        identify_modal_weights(ini, w, H, np.ones((1, 3)), 0.3, progress=False)
    with pytest.raises(ValueError, match="H_modified has"):
        identify_modal_weights(ini, w, H[:, :1], ini.c[[0]], 0.3, progress=False)
    with pytest.raises(ValueError, match="alpha must hold"):
        attach_mass_frd(ini, w, ini.c[[0]], [1.0], 0.3)


def test_fit_modal_interrupt_returns_a_model(monkeypatch):
    P = benchmark_problem("table_3_2")
    orig = ident._Layout.evaluate
    calls = {"n": 0}

    def flaky(self, x, w, jac=False):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return orig(self, x, w, jac)

    monkeypatch.setattr(ident._Layout, "evaluate", flaky)
    res = fit_modal(P["omega"], P["H"], initial=P["initial"], residual="none", progress=False)
    assert not res.converged and "interrupted" in res.message
    assert res.final_error < res.initial_error  # the poles were already found by variable projection


def test_run_benchmark_and_attachment_weights():
    out = ident.run_benchmark("table_3_1_uncorrupted", method="best")
    assert out["final_error"] < 1e-12 and np.isclose(out["model"].c[0, 0], 1.0)
    base = benchmark_problem("table_3_2")["exact"]
    S = np.array([[0.5, 0.5]])
    assert np.allclose(ident.attachment_weights(base, S), 0.5 * (base.c[0] + base.c[1]))
    with pytest.raises(ValueError, match="sensor_map has 3 columns"):
        ident.attachment_weights(base, np.ones((1, 3)))


def test_modal_weights_two_directions_fig_5_1():
    """Fig. 5.1 with two directions: a 4-DOF chain with Rayleigh damping, the same mass 0.2
    added at DOFs 1 and 2 (x and y); alphas = 1/phi_0m^2 recovered (measured ~1e-9)."""
    Mb = np.diag([1.0, 1.5, 0.8, 1.2])
    k = [2.0, 3.0, 1.5, 2.5, 1.0]
    K = np.zeros((4, 4))
    for i in range(4):
        K[i, i] += k[i] + k[i + 1]
        if i < 3:
            K[i, i + 1] -= k[i + 1]
            K[i + 1, i] -= k[i + 1]
    D = 0.002 * Mb + 0.001 * K
    lam, Phi = sla.eigh(K, Mb)
    Mmod = Mb.copy()
    Mmod[1, 1] += 0.2
    Mmod[2, 2] += 0.2
    w = np.geomspace(0.3, 5, 300)
    for p in np.concatenate([np.sqrt(lam), np.sqrt(sla.eigh(K, Mmod)[0])]):
        w = np.concatenate([w, p * (1 + np.linspace(-0.02, 0.02, 41))])
    w = np.unique(w)
    B = np.eye(4)[:, [0, 3]]
    H = _accelerance(Mb, D, K, w) @ B
    Hm = _accelerance(Mmod, D, K, w) @ B
    base, _ = fit_modal(w, H, 4, progress=False).model.normalized(input=0)
    res = identify_modal_weights(base, w, Hm, base.c[[1, 2]], 0.2, progress=False)
    assert res.converged and np.all(res.identifiable)
    assert _relerr(res.alpha, 1 / Phi[0] ** 2) < 1e-6


def test_modal_weight_of_unloaded_mode_is_flagged():
    """A mode with c_attach = 0 (e.g. torsion under a central mass) is held and flagged;
    the others are recovered exactly from self-consistent LFT data."""
    rng = np.random.default_rng(4)
    base = ModalModel(f=[2.0, 3.0, 5.0], zeta=[0.01, 0.02, 0.01], c=rng.normal(size=(3, 3)), b=rng.normal(size=(3, 2)))
    cx = rng.normal(size=(1, 3))
    cx[0, 1] = 0.0
    alpha = np.array([0.7, 5.0, 1.8])
    w = np.linspace(0.5, 7, 400)
    Hm = attach_mass_frd(base, w, cx, alpha, 0.3)
    res = identify_modal_weights(base, w, Hm, cx, 0.3, progress=False)
    assert res.converged
    assert list(res.identifiable) == [True, False, True]
    assert np.allclose(res.alpha[[0, 2]], alpha[[0, 2]], rtol=1e-8)


# ------------------------------------------- sampled-data (ZOH) measurement
def _zoh_model():
    rng = np.random.default_rng(7)
    return ModalModel(f=[5.0, 5.2, 14.0, 24.0], zeta=[0.012, 0.011, 0.019, 0.013], c=rng.normal(size=(3, 4)),
                      b=rng.normal(size=(4, 3)), residual=0.05 * rng.normal(size=(3, 3)), actuator_inputs=(2,),
                      actuator_gain=[0.15 * 31 * 160], actuator_poles=[[31.0, 160.0]])


def test_sampled_frd_matches_exact_zoh_discretisation():
    """sampled_frd vs the exact ZOH sampled-data FRF of the model's state space (independent:
    scipy cont2discrete via experiment.exact_frf): measured 2e-5 of each channel's peak; the
    continuous FRF is off by ~25 %."""
    from cfs_support.experiment import exact_frf

    m = _zoh_model()
    w = np.linspace(3, 45, 400)
    Hd = exact_frf(m.to_statespace(), w, fs=200.0)
    scale = np.max(np.abs(Hd), axis=0)
    err_hold = np.max(np.abs(ident.sampled_frd(m, w, 200.0) - Hd) / scale)
    err_cont = np.max(np.abs(m.frd(w) - Hd) / scale)
    assert err_hold < 2e-4 < 0.05 < err_cont
    assert np.allclose(ident.sampled_frd(m, w, None), m.frd(w))
    # as T -> 0 the hold disappears
    assert np.max(np.abs(ident.sampled_frd(m, w, 1e6) - m.frd(w)) / scale) < 1e-3


def test_hold_model_jacobian_matches_finite_differences():
    m = _zoh_model()
    w = np.geomspace(2, 40, 40)
    for residual in ("full", "rank1"):
        lay = ident._Layout(4, 3, 3, "inertance", residual, (2,), hold_T=1 / 200.0)
        x = lay.pack(m)
        T, d = lay.evaluate(x, w, jac=True)
        assert np.allclose(T, ident.sampled_frd(lay.model(x), w, 200.0), atol=1e-12)
        for n in range(lay.N):
            h = 1e-6 * max(1.0, abs(x[n]))
            xp, xm = x.copy(), x.copy()
            xp[n] += h
            xm[n] -= h
            fd = (lay.evaluate(xp, w)[0] - lay.evaluate(xm, w)[0]) / (2 * h)
            assert np.max(np.abs(fd - d[..., n])) <= 1e-5 * max(np.max(np.abs(fd)), 1e-9), lay.names()[n]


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


def test_bad_input_hold_fs():
    m = _zoh_model()
    w = np.linspace(3, 45, 50)
    with pytest.raises(ValueError, match="hold_fs must be a positive sampling rate"):
        ident.sampled_frd(m, w, -200.0)
    with pytest.raises(ValueError, match="reach the Nyquist frequency"):
        ident.sampled_frd(m, w, 10.0)
    with pytest.raises(ValueError, match="hold_fs must be a positive sampling rate"):
        fit_modal(w, m.frd(w), 4, hold_fs=float("nan"), progress=False)


# ------------------------------------------- stepped-sine zoom grid (5.4)
def _light_model():
    """Two modes with zeta = 1e-4 / 3e-4 (Table 5.1-like light damping), 2 x 2."""
    return ModalModel(f=[0.53, 1.8], zeta=[1e-4, 3e-4], c=[[1.0, 0.5], [0.7, -1.2]], b=[[1.0, 0.4], [1.0, -0.8]])


def test_refine_resonance_grid_resolves_half_power_bands():
    """Survey of 300 log points (spacing 1e-2 relative, 100x the bandwidth): after zooming every
    TRUE half-power band [f(1 - zeta), f(1 + zeta)] holds >= points_per_bandwidth samples, each
    frequency is measured once, and a noise-free fit on the refined grid recovers zeta to 1e-6
    (measured: 4 rounds, 684 frequencies)."""
    from cfs_support.identification import refine_resonance_grid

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
    from cfs_support.identification import refine_resonance_grid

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


def test_window_relative_errors():
    """Zero on the model's own data; a 10 % gain error gives 0.1^2 / 1.1^2 in every channel; only the window counts."""
    rng = np.random.default_rng(4)
    model = ModalModel(f=[5.5, 6.1, 12.0], zeta=[0.01, 0.012, 0.02], c=rng.normal(size=(2, 3)),
                       b=rng.normal(size=(3, 2)))
    w = np.linspace(3.0, 20.0, 300)
    H = model.frd(w)
    assert np.allclose(ident.window_relative_errors(model, w, H, (5.0, 6.5)), 0, atol=1e-28)
    H2 = H.copy()
    H2[(w >= 5.0) & (w <= 6.5)] *= 1.1
    H2[w > 8.0] *= 3.0                                  # outside the window: ignored
    e = ident.window_relative_errors(model, w, H2, (5.0, 6.5))
    assert e.shape == (2, 2) and np.allclose(e, 0.01 / 1.21, rtol=1e-12)
    with pytest.raises(ValueError, match="band must be two finite frequencies"):
        ident.window_relative_errors(model, w, H, (6.5, 5.0))
    with pytest.raises(ValueError, match="no measured frequency inside the band"):
        ident.window_relative_errors(model, w, H, (30.0, 40.0))
    with pytest.raises(ValueError, match="zero data in the band"):
        ident.window_relative_errors(model, w, np.zeros_like(H), (5.0, 6.5))
