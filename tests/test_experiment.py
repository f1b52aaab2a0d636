"""Tests of the simulated modal-test experiment (thesis 3.5.1-3.5.2).

The systems here are small modal models built in the test (the experiment
module must work on any StateSpace and never sees the truth simulator).
"""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import control

from cfs_support import experiment as ex


def modal_system(freqs=(5.557, 5.602, 10.2577), zetas=(0.0118, 0.0107, 0.0111), ny=2, nu=2,
                 seed=0):
    """Acceleration-output modal model sum_m c b^T s^2 / (s^2 + 2 z w s + w^2)."""
    rng = np.random.default_rng(seed)
    n = len(freqs)
    A = np.zeros((2 * n, 2 * n))
    for m, (w, z) in enumerate(zip(freqs, zetas)):
        A[2 * m:2 * m + 2, 2 * m:2 * m + 2] = [[0, 1], [-w ** 2, -2 * z * w]]
    Bm = rng.standard_normal((n, nu))
    Cm = rng.standard_normal((ny, n))
    B = np.zeros((2 * n, nu))
    B[1::2] = Bm
    C = np.zeros((ny, 2 * n))
    # accel = -w^2 q - 2 z w qdot + b u  (per mode)
    for m, (w, z) in enumerate(zip(freqs, zetas)):
        C[:, 2 * m] = -w ** 2 * Cm[:, m]
        C[:, 2 * m + 1] = -2 * z * w * Cm[:, m]
    D = Cm @ Bm
    return control.ss(A, B, C, D, inputs=[f"u{j}" for j in range(nu)],
                      outputs=[f"y{i}" for i in range(ny)])


@pytest.fixture(scope="module")
def sys2():
    return modal_system()


def test_chirp_eq_3_13_properties():
    t, u = ex.chirp()
    assert u.size == 8192 and t[1] - t[0] == pytest.approx(1 / 200)
    assert u[0] == 0.0                       # starts at zero
    assert abs(u[-1]) < 1e-6                 # ends at zero: sin^2(pi t/T) at t = T - 1/fs
    assert np.max(np.abs(u)) <= 1.0
    # instantaneous frequency from the closed-form phase derivative: 0.2 Hz -> 20 Hz
    T = 40.96
    wi, wf = 2 * np.pi * 0.2, 2 * np.pi * 20.0
    inst = wi * np.exp(t / T * np.log(wf / wi))
    assert inst[0] == pytest.approx(wi) and wi * (wf / wi) == pytest.approx(wf)
    # phase integral matches numerical quadrature of eq. 3.13's integrand
    phase = wi * T / np.log(wf / wi) * np.expm1(t / T * np.log(wf / wi))
    num = np.concatenate([[0], np.cumsum(0.5 * (inst[1:] + inst[:-1]) * np.diff(t))])
    assert np.max(np.abs(phase - num)) < 1e-3
    assert np.allclose(u, np.sin(np.pi * t / T) ** 2 * np.sin(phase))


def test_chirp_spectrum_energy_in_band():
    w, U = ex.chirp_spectrum()
    E = np.abs(U) ** 2
    inband = (w >= 2 * np.pi * 0.2) & (w <= 2 * np.pi * 20)
    assert np.sum(E[inband]) / np.sum(E) > 0.999
    # energy concentrated where the structure has modes (Figure 3.8 caption)
    modes = (w >= 4) & (w <= 45)
    assert np.sum(E[modes]) / np.sum(E) > 0.6
    # Parseval (scaled DFT)
    _, u = ex.chirp()
    assert np.sum(np.abs(np.fft.fft(u)) ** 2) / u.size == pytest.approx(np.sum(u ** 2))


def test_pseudo_random_flat_band_and_rms():
    t, u = ex.pseudo_random(rng=5)
    _, c = ex.chirp()
    assert np.sqrt(np.mean(u ** 2)) == pytest.approx(np.sqrt(np.mean(c ** 2)))
    Uf = np.abs(np.fft.rfft(u))
    f = np.fft.rfftfreq(u.size, 1 / 200)
    inb = (f >= 0.2) & (f <= 20)
    assert np.allclose(Uf[inb], Uf[inb][0], rtol=1e-9)
    assert np.max(Uf[~inb]) < 1e-9 * Uf[inb][0]


def test_discretisation_matches_lsim(sys2):
    """The ZOH recursion equals python-control's discrete simulation."""
    t, u = ex.chirp(duration=2.56)
    y = ex.simulate_siso_experiments(sys2, u, inputs=[1])
    sd = control.c2d(sys2, 1 / 200, method="zoh")
    resp = control.forced_response(sd, T=t, U=np.vstack([np.zeros_like(u), u]))
    assert np.allclose(y[:, :, 0], resp.outputs.T, rtol=1e-9, atol=1e-12)


def test_noise_free_long_record_recovers_exact_frf(sys2):
    w, H = ex.measure_frf(sys2, noise=0.0, n_avg=1, record=8 * 40.96)
    Hx = ex.exact_frf(sys2, w, fs=200.0)
    modes = (w > 3) & (w < 60)
    scale = np.max(np.abs(Hx), axis=0)
    assert np.max(np.abs(H - Hx)[modes] / scale) < 1e-6
    # and the sampled-data FRF is close to the continuous one well below
    # Nyquist: its dynamic part lags by the ZOH half-sample delay, the
    # feedthrough D (acceleration output) does not
    Hc = ex.exact_frf(sys2, w[modes])
    D = sys2.D[None]
    lag = np.exp(-1j * w[modes] / 200 / 2)[:, None, None]
    assert np.max(np.abs((Hx[modes] - D) - (Hc - D) * lag) / scale) < 2e-3
    assert np.max(np.abs(Hx[modes] - Hc) / scale) > 1e-2     # the delay is not negligible


def test_estimate_converges_as_noise_drops_and_record_grows(sys2):
    modes = None
    errs = []
    for noise, rec in ((0.01, 40.96), (0.01, 163.84), (1e-4, 163.84), (0.0, 327.68)):
        w, H = ex.measure_frf(sys2, rng=7, noise=noise, record=rec, grid="excitation")
        Hx = ex.exact_frf(sys2, w, fs=200.0)
        if modes is None:
            modes = (w > 3) & (w < 60)
        errs.append(np.max(np.abs(H - Hx)[modes] / np.max(np.abs(Hx), axis=0)))
    assert errs[0] > errs[1] > errs[2] > errs[3]
    assert errs[3] < 1e-6


def test_record_length_bias_and_remedy(sys2):
    b = ex.record_length_bias(sys2)
    assert b["standard"]["record"] == 40.96 and b["remedy"]["record"] == 163.84
    # the lightly damped first pair has not decayed after 40.96 s: percent-level bias
    assert b["standard"]["max_rel_error_window"] > 0.05
    # chirp followed by silence removes it
    assert b["remedy"]["max_rel_error_window"] < 1e-3
    assert b["remedy"]["peak_magnitude_error"] < 0.1 * b["standard"]["peak_magnitude_error"]


def test_chirp_phase_smoother_than_pseudo_random(sys2):
    c = ex.excitation_comparison(sys2, rng=11)
    assert c["chirp"]["phase_roughness"] < c["pseudo_random"]["phase_roughness"]
    assert c["chirp"]["rms_phase_error_deg"] < c["pseudo_random"]["rms_phase_error_deg"]


def test_determinism_with_seed(sys2):
    w1, H1 = ex.measure_frf(sys2, rng=np.random.default_rng(3))
    w2, H2 = ex.measure_frf(sys2, rng=np.random.default_rng(3))
    w3, H3 = ex.measure_frf(sys2, rng=np.random.default_rng(4))
    assert np.array_equal(w1, w2) and np.array_equal(H1, H2)
    assert not np.allclose(H1, H3)


def test_noise_level_and_averaging(sys2):
    w, H, det = ex.measure_frf(sys2, rng=2, noise=0.05, n_avg=3, return_details=True)
    y = det["y_clean"]
    rms = np.sqrt(np.mean(y[:8192] ** 2, axis=0))
    assert np.allclose(det["noise_std"], 0.05 * rms)
    e = det["y_noisy"][0] - y
    assert np.std(e[:, 0, 0]) == pytest.approx(0.05 * rms[0, 0], rel=0.05)
    assert len(det["y_noisy"]) == 3
    # the averaged FRF is the mean of the three single-repetition FRFs
    f = np.fft.rfftfreq(y.shape[0], 1 / 200)
    sel = (f >= 0.2) & (f <= 20)
    U = np.fft.rfft(det["u"])[sel]
    Hr = [np.fft.rfft(yn, axis=0)[sel] / U[:, None, None] for yn in det["y_noisy"]]
    assert np.allclose(H, np.mean(Hr, axis=0), rtol=1e-10, atol=1e-14)


def test_simo_assembly(sys2):
    w, H = ex.measure_frf(sys2, noise=0.0, inputs=["u0", "u1"])
    wa, Ha = ex.measure_frf(sys2, noise=0.0, inputs=["u0"])
    wb, Hb = ex.measure_frf(sys2, noise=0.0, inputs=[1])
    wm, Hm = ex.assemble_mimo([(wa, Ha), (wb, Hb[:, :, 0])])
    assert np.array_equal(wm, w) and np.allclose(Hm, H, rtol=1e-12, atol=1e-12 * np.max(np.abs(H)))


@settings(max_examples=10, deadline=None)
@given(st.floats(2.0, 30.0), st.floats(0.005, 0.05))
def test_single_mode_exact_frf_formula(w0, z):
    """exact_frf (continuous) equals the textbook s^2/(s^2+2 z w s+w^2)."""
    s = modal_system(freqs=(w0,), zetas=(z,), ny=1, nu=1, seed=1)
    w = np.linspace(0.5, 50, 40)
    H = ex.exact_frf(s, w)[:, 0, 0]
    g = (1j * w) ** 2 / ((1j * w) ** 2 + 2 * z * w0 * 1j * w + w0 ** 2)
    assert np.allclose(H / g, H[0] / g[0], rtol=1e-9)


def test_bad_inputs(sys2):
    with pytest.raises(TypeError, match="StateSpace"):
        ex.measure_frf(np.eye(2))
    with pytest.raises(ValueError, match="continuous-time"):
        ex.measure_frf(control.c2d(sys2, 0.005))
    unstable = control.ss([[0.1]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(ValueError, match="not asymptotically stable"):
        ex.measure_frf(unstable)
    rigid = control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    with pytest.raises(ValueError, match="marginally stable, not asymptotically stable"):
        ex.measure_frf(rigid)                   # a free mass: the response does not decay
    with pytest.raises(ValueError, match="not an input"):
        ex.measure_frf(sys2, inputs=["nope"])
    with pytest.raises(ValueError, match="out of range"):
        ex.measure_frf(sys2, inputs=[5])
    with pytest.raises(ValueError, match="twice"):
        ex.measure_frf(sys2, inputs=[0, 0])
    with pytest.raises(ValueError, match="shorter than excitation_length"):
        ex.measure_frf(sys2, record=20.48)
    with pytest.raises(ValueError, match="whole number of samples"):
        ex.measure_frf(sys2, record=40.9612)
    with pytest.raises(ValueError, match="whole multiple"):
        ex.measure_frf(sys2, record=61.44, grid="excitation")
    with pytest.raises(ValueError, match="noise"):
        ex.measure_frf(sys2, noise=-0.1)
    with pytest.raises(ValueError, match="n_avg"):
        ex.measure_frf(sys2, n_avg=0)
    with pytest.raises(ValueError, match="Nyquist"):
        ex.measure_frf(sys2, band=(0.2, 150.0))
    with pytest.raises(ValueError, match="excitation must be"):
        ex.measure_frf(sys2, excitation="impulse")
    with pytest.raises(TypeError, match="rng"):
        ex.measure_frf(sys2, rng="seed")
    with pytest.raises(ValueError, match="strictly increasing"):
        ex.exact_frf(sys2, [3.0, 2.0])
    with pytest.raises(ValueError, match="empty"):
        ex.assemble_mimo([])
    w = np.linspace(1, 2, 5)
    with pytest.raises(ValueError, match="frequency grid different"):
        ex.assemble_mimo([(w, np.ones((5, 2, 1))), (w + 0.1, np.ones((5, 2, 1)))])
    with pytest.raises(ValueError, match="outputs"):
        ex.assemble_mimo([(w, np.ones((5, 2, 1))), (w, np.ones((5, 3, 1)))])
    with pytest.raises(ValueError, match="1-D excitation"):
        ex.simulate_siso_experiments(sys2, np.ones((3, 3)))
    with pytest.raises(ValueError, match="NaN"):
        ex.simulate_siso_experiments(sys2, np.array([0.0, np.nan, 1.0]))


def test_hard_wall_experiment_does_not_import_truth():
    import inspect
    src = inspect.getsource(ex)
    for bad in ("from .truth", "from . import truth", "cfs_support.truth", "import truth"):
        assert bad not in src


def test_sinusoidal_steady_state_matches_frf_and_time_simulation():
    """Phasor = FRF @ u (exact) and = the end of a long time-domain run (150 s at 1 kHz)."""
    sys = modal_system()
    w0 = 5.58
    u = np.array([0.7, -0.3])
    x, y = ex.sinusoidal_steady_state(sys, w0, u)
    H = ex.exact_frf(sys, np.array([w0]))[0]
    assert np.allclose(y, H @ u, rtol=1e-12, atol=1e-12)
    fs = 1000.0
    t = np.arange(int(150 * fs)) / fs
    resp = control.forced_response(sys, T=t, U=np.outer(u, np.cos(w0 * t)))
    y_end = resp.outputs[:, -1000:]
    y_ss = np.real(y[:, None] * np.exp(1j * w0 * t[-1000:])[None, :])
    assert np.max(np.abs(y_end - y_ss)) < 1e-2 * np.max(np.abs(y_ss))
    x2, _ = ex.sinusoidal_steady_state(sys, w0, [1.0], inputs=[1])
    assert np.allclose(x2, np.linalg.solve(1j * w0 * np.eye(sys.nstates) - sys.A, sys.B[:, 1]))
    with pytest.raises(ValueError, match="one amplitude per driven input"):
        ex.sinusoidal_steady_state(sys, w0, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="positive frequency"):
        ex.sinusoidal_steady_state(sys, -1.0, u)
    with pytest.raises(ValueError, match="NaN"):
        ex.sinusoidal_steady_state(sys, w0, [np.nan, 1.0])


def test_stepped_sine_measurement_noise_model_and_reproducibility():
    """noise=0 is the exact FRF; the relative error has unit-variance complex Gaussian statistics."""
    sys = modal_system()
    w = np.linspace(1.0, 20.0, 400)
    H0 = ex.exact_frf(sys, w)
    assert np.array_equal(ex.stepped_sine_measurement(sys, 0.0, rng=1)(w), H0)
    noise = 0.02
    Hn = ex.stepped_sine_measurement(sys, noise, rng=np.random.default_rng(3))(w)
    eps = (Hn / H0 - 1) / noise
    assert abs(np.mean(np.abs(eps) ** 2) - 1) < 0.1          # 1600 samples: std of the mean ~0.025
    assert abs(np.mean(eps.real ** 2) - 0.5) < 0.06 and abs(np.mean(eps.imag ** 2) - 0.5) < 0.06
    rng = np.random.default_rng(3)                           # draw order: real part, then imaginary part
    ref = (rng.standard_normal(H0.shape) + 1j * rng.standard_normal(H0.shape)) / np.sqrt(2)
    assert np.allclose(eps, ref, rtol=1e-9, atol=1e-9)
    meas = ex.stepped_sine_measurement(sys, noise, rng=5)    # one generator across calls
    a, b = meas(w[:3]), meas(w[:3])
    assert not np.array_equal(a, b)
    assert np.array_equal(np.concatenate([a, b]), np.concatenate(
        [f(w[:3]) for f in [ex.stepped_sine_measurement(sys, noise, rng=5)] for _ in range(2)]))
    with pytest.raises(ValueError, match="noise must be a finite relative level"):
        ex.stepped_sine_measurement(sys, -0.1)
    with pytest.raises(TypeError, match="control.StateSpace"):
        ex.stepped_sine_measurement(np.eye(2), 0.01)


def _mdk_chain():
    from cfs_support.assembly import chain_mdk, mdk_statespace
    M, _, K = chain_mdk([1.0, 1.5, 0.7], [0.0] * 3, [40.0, 25.0, 30.0])
    a, b = 0.002, 0.01
    D = a * K + b * M
    return M, D, K, a, b, mdk_statespace(M, D, K, outputs=("acceleration",))


def test_steady_state_modal_amplitudes_match_modal_formula_and_pure_drive():
    """Rayleigh damping: eta_m = phi_m^T f / (w_m^2 - w^2 + j w (a w_m^2 + b)); f = M phi_k drives mode k only."""
    import scipy.linalg as sla
    M, D, K, a, b, sys = _mdk_chain()
    lam, Phi = sla.eigh(K, M)
    w0 = 0.9 * np.sqrt(lam[1])
    u = np.array([0.3, -1.0, 0.5])
    eta = ex.steady_state_modal_amplitudes(sys, w0, u, Phi, M)
    ref = Phi.T @ u / (lam - w0 ** 2 + 1j * w0 * (a * lam + b))
    assert np.allclose(eta, ref, rtol=1e-10, atol=1e-14)
    u_pure = M @ Phi[:, 1]
    assert ex.modal_excitation_purity(sys, w0, u_pure, Phi, M, target=1, other=0) < 1e-12
    r = ex.modal_excitation_purity(sys, w0, u, Phi, M, target=1, other=2)
    assert np.isclose(r, abs(ref[2]) / abs(ref[1]), rtol=1e-10)
    with pytest.raises(ValueError, match="Phi must be"):
        ex.steady_state_modal_amplitudes(sys, w0, u, Phi[:2], M)
    with pytest.raises(ValueError, match="mode index"):
        ex.modal_excitation_purity(sys, w0, u, Phi, M, target=3, other=0)
    with pytest.raises(ValueError, match="does not excite the target"):
        ex.modal_excitation_purity(sys, w0, np.zeros(3), Phi, M, target=2, other=0)


def test_band_select_keeps_the_closed_band_thinned():
    from cfs_support.experiment import band_select

    w = np.arange(1.0, 11.0)                     # 1..10 rad/s
    H = (w + 1j)[:, None, None] * np.ones((1, 2, 3))
    wb, Hb = band_select(w, H, (3.0, 8.0))
    assert np.array_equal(wb, [3.0, 4.0, 5.0, 6.0, 7.0, 8.0])     # closed at both ends
    assert np.array_equal(Hb, H[2:8])
    wb2, Hb2 = band_select(w, H, (3.0, 8.0), stride=2)
    assert np.array_equal(wb2, [3.0, 5.0, 7.0]) and Hb2.shape == (3, 2, 3)
    with pytest.raises(ValueError, match="no measured frequency"):
        band_select(w, H, (20.0, 30.0))
    with pytest.raises(ValueError, match="stride"):
        band_select(w, H, (3.0, 8.0), stride=0)
    with pytest.raises(ValueError, match="first axis"):
        band_select(w, H[:5], (3.0, 8.0))


def test_with_relative_noise_has_the_stated_level_and_is_seeded():
    from cfs_support.experiment import with_relative_noise

    H = np.full((4000, 2, 2), 2.0 - 1.0j)
    Hn = with_relative_noise(H, 0.01, np.random.default_rng(3), n_avg=4)
    eps = Hn / H - 1
    # std of |eps| is 0.01 / sqrt(4); 16000 samples: the estimate is within a few per cent
    assert np.sqrt(np.mean(np.abs(eps) ** 2)) == pytest.approx(0.005, rel=0.05)
    # zero mean: within 10 standard errors of the mean
    assert abs(np.mean(eps)) < 10 * 0.005 / np.sqrt(eps.size)
    # same seed, same draws (real parts first, as stepped_sine_measurement)
    assert np.array_equal(Hn, with_relative_noise(H, 0.01, np.random.default_rng(3), n_avg=4))
    assert np.array_equal(with_relative_noise(H, 0.0, 1), H)
    with pytest.raises(ValueError, match="noise"):
        with_relative_noise(H, -0.1, 1)
    with pytest.raises(ValueError, match="n_avg"):
        with_relative_noise(H, 0.1, 1, n_avg=0)


def test_modal_force_ratios_decouple_the_group():
    """B @ pinv(B) = I for a full-row-rank weight block: each column drives one mode only (3.5.4)."""
    rng = np.random.default_rng(3)
    b = rng.standard_normal((4, 5))
    U = ex.modal_force_ratios(b, 2, [0, 1, 2])
    assert U.shape == (3, 2)
    B = b[:2][:, [0, 1, 2]]
    tol = 100 * np.finfo(float).eps * np.linalg.cond(B)
    np.testing.assert_allclose(B @ U, np.eye(2), atol=tol)


@pytest.mark.parametrize("args", [(np.ones(3), 1, [0]), (np.ones((2, 3)), 3, [0]), (np.ones((2, 3)), 1, [3]),
                                  (np.ones((2, 3)), 1, []), (np.full((2, 3), np.nan), 1, [0])])
def test_modal_force_ratios_rejects_bad_input(args):
    with pytest.raises(ValueError):
        ex.modal_force_ratios(*args)
