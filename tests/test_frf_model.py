"""Tests of cfs_support.frf_model: the modal forward model, continuous and sampled-data (thesis 3.2, 3.4.4, 5.1)."""
import numpy as np
import pytest
from scipy.linalg import eigh

from cfs_support import assembly as asm
from cfs_support.benchmark_problems import benchmark_problem
from cfs_support.experiment import exact_frf
from cfs_support.frf_model import (
    ModalParameterLayout,
    channel_errors,
    rms_response,
    sampled_frd,
    sampled_inertance_basis,
    total_error,
    window_relative_errors,
)
from cfs_support.identification import fit_modal
from cfs_support.modal import ModalModel

def _zoh_model():
    rng = np.random.default_rng(7)
    return ModalModel(f=[5.0, 5.2, 14.0, 24.0], zeta=[0.012, 0.011, 0.019, 0.013], c=rng.normal(size=(3, 4)),
                      b=rng.normal(size=(4, 3)), residual=0.05 * rng.normal(size=(3, 3)), actuator_inputs=(2,),
                      actuator_gain=[0.15 * 31 * 160], actuator_poles=[[31.0, 160.0]])


def test_channel_errors_eq_3_5():
    P = benchmark_problem("table_3_2")
    w, H, ini = P["omega"], P["H"], P["initial"]
    F = channel_errors(ini, w, H)
    E = ini.frd(w) - H
    assert F.shape == (2, 2)
    assert np.allclose(F, np.sum(np.conj(E) * E, axis=0).real)
    assert np.isclose(total_error(ini, w, H), F.sum())
    assert np.allclose(rms_response(H), np.sqrt(np.sum(np.abs(H) ** 2, axis=(1, 2))))


def test_sampled_frd_matches_exact_zoh_discretisation():
    """sampled_frd vs the exact ZOH sampled-data FRF of the model's state space (independent:
    scipy cont2discrete via experiment.exact_frf): measured 2e-5 of each channel's peak; the
    continuous FRF is off by ~25 %."""
    from cfs_support.experiment import exact_frf

    m = _zoh_model()
    w = np.linspace(3, 45, 400)
    Hd = exact_frf(m.to_statespace(), w, fs=200.0)
    scale = np.max(np.abs(Hd), axis=0)
    err_hold = np.max(np.abs(sampled_frd(m, w, 200.0) - Hd) / scale)
    err_cont = np.max(np.abs(m.frd(w) - Hd) / scale)
    assert err_hold < 2e-4 < 0.05 < err_cont
    assert np.allclose(sampled_frd(m, w, None), m.frd(w))
    # as T -> 0 the hold disappears
    assert np.max(np.abs(sampled_frd(m, w, 1e6) - m.frd(w)) / scale) < 1e-3


def test_hold_model_jacobian_matches_finite_differences():
    m = _zoh_model()
    w = np.geomspace(2, 40, 40)
    for residual in ("full", "rank1"):
        lay = ModalParameterLayout(4, 3, 3, "inertance", residual, (2,), hold_T=1 / 200.0)
        x = lay.pack(m)
        T, d = lay.evaluate(x, w, jac=True)
        assert np.allclose(T, sampled_frd(lay.model(x), w, 200.0), atol=1e-12)
        for n in range(lay.N):
            h = 1e-6 * max(1.0, abs(x[n]))
            xp, xm = x.copy(), x.copy()
            xp[n] += h
            xm[n] -= h
            fd = (lay.evaluate(xp, w)[0] - lay.evaluate(xm, w)[0]) / (2 * h)
            assert np.max(np.abs(fd - d[..., n])) <= 1e-5 * max(np.max(np.abs(fd)), 1e-9), lay.names()[n]


def test_on_grid_is_evaluate_and_the_jacobian_free_path_gives_the_same_frf():
    """on_grid(w)(x, jac) is evaluate(x, w, jac) (the same arithmetic: bitwise), for the continuous and the
    hold model; without the Jacobian the hold model's actuator factor skips its finite-difference
    derivatives, and T is bitwise the same as with it; T is sampled_frd of the model (independent path)."""
    m = _zoh_model()
    w = np.geomspace(2, 40, 40)
    for hold_T in (None, 1 / 200.0):
        lay = ModalParameterLayout(4, 3, 3, "inertance", "rank1", (2,), hold_T=hold_T)
        x = lay.pack(m)
        T_of = lay.on_grid(w)
        T, d = T_of(x, jac=True)
        T0, none = T_of(x)
        assert none is None and np.array_equal(T0, T)
        Te, de = lay.evaluate(x, w, jac=True)
        assert np.array_equal(Te, T) and np.array_equal(de, d)
        assert np.array_equal(lay.evaluate(x, w)[0], T0)
        ref = sampled_frd(lay.model(x), w, None if hold_T is None else 1 / hold_T)
        assert np.allclose(T0, ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))
        # the hold model keeps the sampled actuator factor of poles it has seen: again, and after a pole move
        assert np.array_equal(T_of(x)[0], T0)
        x2 = x.copy()
        x2[lay.sl["a1"]] *= 1.1
        assert np.array_equal(T_of(x2)[0], lay.evaluate(x2, w)[0]) and not np.array_equal(T_of(x2)[0], T0)
        assert np.array_equal(T_of(x)[0], T0)


def test_bad_input_hold_fs():
    m = _zoh_model()
    w = np.linspace(3, 45, 50)
    with pytest.raises(ValueError, match="hold_fs must be a positive sampling rate"):
        sampled_frd(m, w, -200.0)
    with pytest.raises(ValueError, match="reach the Nyquist frequency"):
        sampled_frd(m, w, 10.0)
    with pytest.raises(ValueError, match="hold_fs must be a positive sampling rate"):
        fit_modal(w, m.frd(w), 4, hold_fs=float("nan"), progress=False)


def test_window_relative_errors():
    """Zero on the model's own data; a 10 % gain error gives 0.1^2 / 1.1^2 in every channel; only the window counts."""
    rng = np.random.default_rng(4)
    model = ModalModel(f=[5.5, 6.1, 12.0], zeta=[0.01, 0.012, 0.02], c=rng.normal(size=(2, 3)),
                       b=rng.normal(size=(3, 2)))
    w = np.linspace(3.0, 20.0, 300)
    H = model.frd(w)
    assert np.allclose(window_relative_errors(model, w, H, (5.0, 6.5)), 0, atol=1e-28)
    H2 = H.copy()
    H2[(w >= 5.0) & (w <= 6.5)] *= 1.1
    H2[w > 8.0] *= 3.0                                  # outside the window: ignored
    e = window_relative_errors(model, w, H2, (5.0, 6.5))
    assert e.shape == (2, 2) and np.allclose(e, 0.01 / 1.21, rtol=1e-12)
    with pytest.raises(ValueError, match="band must be two finite frequencies"):
        window_relative_errors(model, w, H, (6.5, 5.0))
    with pytest.raises(ValueError, match="no measured frequency inside the band"):
        window_relative_errors(model, w, H, (30.0, 40.0))
    with pytest.raises(ValueError, match="zero data in the band"):
        window_relative_errors(model, w, np.zeros_like(H), (5.0, 6.5))


FS_HOLD = 10.0                                   # Hz: Nyquist 31.4 rad/s


W_HOLD = np.geomspace(0.5, 25.0, 200)


def suspended_chain(k_local=80.0, m_local=0.02, beta=0.008):
    """Three masses on a soft suspension (a mode below the band), a flexible
    mode in the band and a stiff local mode (above the Nyquist frequency for
    the default k_local); Rayleigh damping, so real modes are exact.  Forces
    at masses 1-2, accelerations at all three."""
    M = np.diag([0.5, 0.3, m_local])
    K = np.array([[0.002 + 2.0, -2.0, 0.0], [-2.0, 2.0 + k_local, -k_local], [0.0, -k_local, k_local]])
    sys = asm.mdk_statespace(M, 0.02 * M + beta * K, K, force_map=np.eye(3)[:, :2], outputs=("acceleration",))
    w = np.sqrt(eigh(K, M, eigvals_only=True))
    return sys, w, (0.02 / w + beta * w) / 2


def test_sampled_inertance_basis_is_the_exact_hold():
    """Residues on the basis reproduce exact_frf of the model's realisation through
    the hold, also for a mode above the Nyquist frequency; no hold: modal_factor."""
    mm = ModalModel(f=np.array([0.05, 3.0, 65.0]), zeta=np.array([0.2, 0.01, 0.3]),
                    c=np.array([[1.0, 0.5, 2.0], [0.3, -1.0, 4.0]]), b=np.array([[1.0], [0.7], [1.5]]),
                    residual=np.array([[0.2], [-0.1]]))
    Q = sampled_inertance_basis(W_HOLD, mm.f, mm.zeta, FS_HOLD)
    H = exact_frf(mm.to_statespace(), W_HOLD, fs=FS_HOLD)
    T = np.einsum("fm,im,mj->fij", Q, mm.c, mm.b) + mm.residual[None]
    assert np.max(np.abs(T - H)) < 1e-10 * np.max(np.abs(H))
    # the first-order hold model is far off here (the 65 rad/s mode aliases into the band)
    assert np.max(np.abs(sampled_frd(mm, W_HOLD, hold_fs=FS_HOLD) - H) / np.abs(H)) > 0.1
    Qc = sampled_inertance_basis(W_HOLD, mm.f, mm.zeta)                 # no hold: the continuous eq. 5.1
    Tc = np.einsum("fm,im,mj->fij", Qc, mm.c, mm.b) + mm.residual[None]
    assert np.max(np.abs(Tc - mm.frd(W_HOLD))) < 1e-12 * np.max(np.abs(Tc))
    with pytest.raises(ValueError, match="below 1"):
        sampled_inertance_basis(W_HOLD, [1.0], [1.0], FS_HOLD)
    with pytest.raises(ValueError, match="positive"):
        sampled_inertance_basis(W_HOLD, [0.0], [0.1])
    with pytest.raises(ValueError, match="one length"):
        sampled_inertance_basis(W_HOLD, [1.0, 2.0], [0.1])
    with pytest.raises(ValueError, match="Nyquist"):
        sampled_inertance_basis(W_HOLD, [1.0], [0.1], 1.0)


def test_actuator_terms_derivatives_match_finite_differences():
    """Analytic (continuous) and central-difference (ZOH) derivatives of the eq. 5.2 factor wrt
    g, a1, a0 against independent finite differences (step 1e-6 relative: agreement ~1e-7)."""
    from cfs_support.frf_model import actuator_terms, zoh_actuator_terms

    w = np.linspace(2.0, 40.0, 50)
    g, a1, a0 = 2.0, 37.0, 4960.0
    for fn, extra in ((actuator_terms, ()), (zoh_actuator_terms, (1 / 200.0,))):
        A, dg, d1, d0 = fn(w, g, a1, a0, *extra)
        for k, (d, x) in enumerate(((dg, g), (d1, a1), (d0, a0))):
            h = 1e-6 * x
            p = [g, a1, a0]
            q = list(p)
            p[k] += h
            q[k] -= h
            fd = (fn(w, *p, *extra)[0] - fn(w, *q, *extra)[0]) / (2 * h)
            assert np.max(np.abs(fd - d)) <= 1e-5 * np.max(np.abs(fd))


def test_actuator_coefficients_round_trip_and_hold_terms():
    """poles_from_coefficients inverts actuator_coefficients; hold_terms reproduces sampled_frd
    from the continuous pieces (Z S A + K S_inf)."""
    from cfs_support.frf_model import actuator_coefficients, hold_terms, poles_from_coefficients

    m = _zoh_model()
    g, a1, a0 = actuator_coefficients(m)
    assert np.allclose(np.sort(poles_from_coefficients(a1[0], a0[0]).real), [31.0, 160.0], rtol=1e-12)
    assert np.allclose(poles_from_coefficients(2.0, 5.0), [1 - 2j, 1 + 2j])    # complex pair
    w = np.linspace(3, 45, 60)
    Z, K = hold_terms(m, w, 200.0)
    Sinf = m.c @ m.b + m.residual
    assert np.allclose(Z[:, None, None] * m.frd(w) + K[:, None, :] * Sinf[None], sampled_frd(m, w, 200.0))
    with pytest.raises(ValueError, match="Nyquist"):
        hold_terms(m, w, 10.0)


def test_free_parameter_mask_blocks_and_errors():
    from cfs_support.frf_model import free_parameter_mask

    lay = ModalParameterLayout(2, 3, 2, "inertance", "rank1", (1,))
    assert lay.N == 2 * 2 + 2 * 3 + 2 + 2 + 2 + 3 + 3 and len(lay.names()) == lay.N
    m = free_parameter_mask(lay, None, default_fixed=("a1", "a0"))
    assert m.sum() == lay.N - 2
    m = free_parameter_mask(lay, {"f": [True, False]})
    assert not m[lay.sl["f"]][1] and m[lay.sl["f"]][0]
    with pytest.raises(ValueError, match="unknown parameter block"):
        free_parameter_mask(lay, {"q": True})
    with pytest.raises(ValueError, match="must have 2 entries"):
        free_parameter_mask(lay, {"f": [True, False, True]})
    with pytest.raises(ValueError, match="boolean vector of length"):
        free_parameter_mask(lay, np.ones(3, bool))
    with pytest.raises(ValueError, match="residual must be"):
        ModalParameterLayout(2, 3, 2, "inertance", "bogus", ())


def test_inverse_rms_weight_and_input_relative_errors():
    from cfs_support.frf_model import input_relative_errors, inverse_rms_weight

    w = np.linspace(1.0, 10.0, 40)
    model = ModalModel(f=[3.0, 7.0], zeta=[0.02, 0.03], c=[[1.0, 0.5], [0.2, -1.0]], b=[[1.0, 0.3], [0.4, 2.0]])
    H = model.frd(w)
    W = inverse_rms_weight(H)
    assert W.shape == (2, 2)
    # the weighted data have unit RMS in every channel
    assert np.allclose(np.sqrt(np.mean(np.abs(H * W) ** 2, axis=0)), 1.0, rtol=1e-13)
    assert np.allclose(input_relative_errors(model, w, H), 0.0)
    # a 10 % error in input column 1 only
    H2 = H.copy()
    H2[:, :, 1] *= 1.1
    e = input_relative_errors(model, w, H2)
    assert e[0] == pytest.approx(0.0, abs=1e-15)
    assert e[1] == pytest.approx(0.1 / 1.1, rel=1e-12)
    with pytest.raises(ValueError, match="identically zero"):
        inverse_rms_weight(np.zeros((4, 1, 1)))
    with pytest.raises(ValueError):
        input_relative_errors(model, w, H[:, :1])


def test_relative_misfit_is_pointwise():
    from cfs_support.frf_model import relative_misfit

    w = np.linspace(1.0, 10.0, 25)
    model = ModalModel(f=[3.0], zeta=[0.05], c=[[1.0], [0.5]], b=[[1.0, 2.0]])
    H = model.frd(w)
    assert np.all(relative_misfit(model, w, H) == 0)
    H2 = H.copy()
    H2[4, 1, 0] *= 1.25          # one value 25 % high: misfit 0.2 there only
    mis = relative_misfit(model, w, H2)
    assert mis[4, 1, 0] == pytest.approx(0.2, rel=1e-12)
    assert np.count_nonzero(mis) == 1
    H2[0, 0, 0] = 0.0
    with pytest.raises(ValueError, match="zero entries"):
        relative_misfit(model, w, H2)


def test_relative_total_error_and_error_power():
    from cfs_support.frf_model import relative_error_power, relative_total_error, total_error

    w = np.linspace(1.0, 10.0, 30)
    model = ModalModel(f=[3.0, 7.0], zeta=[0.02, 0.03], c=[[1.0, 0.5]], b=[[1.0], [0.4]])
    H = model.frd(w)
    assert relative_total_error(model, w, H) == 0.0
    # data 10 % larger everywhere: relative error power (0.1/1.1)^2
    assert relative_total_error(model, w, 1.1 * H) == pytest.approx((0.1 / 1.1) ** 2, rel=1e-12)
    assert relative_total_error(model, w, 1.1 * H) == pytest.approx(
        total_error(model, w, 1.1 * H) / np.sum(np.abs(1.1 * H) ** 2), rel=1e-14)
    assert relative_error_power(H, 1.1 * H) == pytest.approx((0.1 / 1.1) ** 2, rel=1e-12)
    with pytest.raises(ValueError, match="identically zero"):
        relative_error_power(H, np.zeros_like(H))
    with pytest.raises(ValueError, match="shapes"):
        relative_error_power(H, H[:3])
