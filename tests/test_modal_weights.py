"""Tests of cfs_support.modal_weights (thesis 5.3.3, 5.7; Fig. 5.1, Tables 5.1, 5.3).

Numbers measured with these tests are in the docstrings (thesis values in
parentheses).
"""
import warnings

import numpy as np
import pytest
import scipy.linalg as sla
from coupled_chains import KP, KS, MP, MS, W, mdk_sys, modal_exact, primary_structure, with_mass

from cfs_support import connection as cn
from cfs_support import modal_weights as mw
from cfs_support.benchmark_problems import benchmark_problem
from cfs_support.experiment import exact_frf
from cfs_support.frf_model import sampled_frd
from cfs_support.identification import fit_modal
from cfs_support.modal import ModalModel
from cfs_support.modal_weights import (NON_POSITIVE_WEIGHTS, attach_mass_frd, attachment_weights,
                                       identify_modal_weights)


@pytest.fixture(scope="module")
def primary():
    return primary_structure()


def _relerr(a, b):
    return np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.abs(np.asarray(b)))


def _chain(m, d, k):
    """Table 5.1 chain: k1, d1 to ground at mass 1; k2, d2 between the masses."""
    M = np.diag(np.asarray(m, float))
    K = np.array([[k[0] + k[1], -k[1]], [-k[1], k[1]]], float)
    D = np.array([[d[0] + d[1], -d[1]], [-d[1], d[1]]], float)
    return M, D, K


def _accelerance(M, D, K, w):
    return np.stack([-(x**2) * np.linalg.inv(K - x**2 * M + 1j * x * D) for x in w])


def _data():
    P = benchmark_problem("table_3_2")
    return P["omega"], P["H"], P["initial"]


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


def test_bad_input_modal_weights():
    w, H, ini = _data()
    with pytest.raises(ValueError, match="c_attach has 3 columns"):
        identify_modal_weights(ini, w, H, np.ones((1, 3)), 0.3, progress=False)
    with pytest.raises(ValueError, match="H_modified has"):
        identify_modal_weights(ini, w, H[:, :1], ini.c[[0]], 0.3, progress=False)
    with pytest.raises(ValueError, match="alpha must hold"):
        attach_mass_frd(ini, w, ini.c[[0]], [1.0], 0.3)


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


def test_partial_identification_recovers_inverse_modal_masses(primary):
    base, wt = primary
    assert wt.converged
    # alpha = 1/s^2 in kg^-1 for gauge s; in the mass unit 0.5 kg: alpha' = alpha * 0.5
    assert np.allclose(wt.alpha, 0.5 / np.array([1.7, 0.4]) ** 2, rtol=1e-6)
    kg = mw.mass_ratio_normalisation(wt, 1.0)
    assert np.allclose(kg.alpha, 1 / np.array([1.7, 0.4]) ** 2, rtol=1e-6)
    assert kg.mass == pytest.approx(0.5)


def test_mass_ratio_normalisation_equals_a_fit_in_kg():
    base = modal_exact(MP, KP, gauge=[0.3, 2.0], inputs=[0])
    Hm = exact_frf(mdk_sys(with_mass(MP, 1, 0.5), KP), W)[:, :, :1]
    ports = {"m2": np.array([[0.0, 1.0]])}
    a_kg = mw.identify_attachment_weights(base, W, Hm, ports, "m2", 0.5).alpha
    a_unit = mw.identify_attachment_weights(base, W, Hm, ports, "m2", 1.0, mass_unit=0.5)
    assert np.allclose(mw.mass_ratio_normalisation(a_unit, 1.0).alpha, a_kg, rtol=1e-7)


def test_sampled_data_partial_identification():
    """hold_fs: data of the modified structure measured through a ZOH (exact
    discretisation); the base is the continuous structure, as fit_modal(hold_fs=...)
    gives.  The alpha match 1/s^2, and ignoring the hold biases them."""
    fs = 4.0                                  # slow hold: a strong effect at 6 rad/s
    base = modal_exact(MP, KP, gauge=[1.0, 1.0], inputs=[0])
    H0 = exact_frf(mdk_sys(MP, KP), W, fs=fs)[:, :, :1]
    assert np.max(np.abs(sampled_frd(base, W, fs) - H0)) < 0.02 * np.max(np.abs(H0))
    Hm = exact_frf(mdk_sys(with_mass(MP, 1, 0.5), KP), W, fs=fs)[:, :, :1]
    ports = {"m2": np.array([[0.0, 1.0]])}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = mw.identify_attachment_weights(base, W, Hm, ports, "m2", 0.5, hold_fs=fs)
        r0 = mw.identify_attachment_weights(base, W, Hm, ports, "m2", 0.5)
    e = np.max(np.abs(r.alpha - 1))
    e0 = np.max(np.abs(r0.alpha - 1))
    assert r.converged and e < 2e-2
    assert e < 0.5 * e0


def test_residual_modal_weight_recovered_for_a_free_structure():
    """S free with a calibrated input at mass 2: the rigid mode is the residual; a mass at
    mass 1 is explained by alpha and alpha_res = 1/s_r^2 (c^r = s_r phi0, b^r = 1)."""
    base = modal_exact(MS, KS, gauge=[0.7], inputs=[1])
    Hm = exact_frf(mdk_sys(with_mass(MS, 0, 0.2), KS), W)[:, :, 1:2]
    ports = {"m1": np.array([[1.0, 0.0]])}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = mw.identify_attachment_weights(base, W, Hm, ports, "m1", 0.2, fit_residual=True)
    assert r.converged
    assert r.alpha_res == pytest.approx(0.8, rel=1e-4)    # 1/phi0[1]^2 = total mass (b^r = 1)
    assert r.alpha[0] == pytest.approx(1 / 0.7 ** 2, rel=1e-4)
    assert r.alpha_res_identifiable and 0 < r.alpha_res_std < 1e-3 * r.alpha_res
    # the weighed-mass fallback gives the same static port inertance 1/M here (M = 0.8)
    wm = mw.weighed_mass_residual(base, r, 0.8)
    assert mw.static_port_inertance(base, wm) == pytest.approx(1 / 0.8, rel=1e-12)
    assert mw.static_port_inertance(base, r) == pytest.approx(1 / 0.8, rel=1e-4)
    assert wm.alpha_res_identifiable and "weighed mass" in wm.warnings[-1]
    with pytest.raises(ValueError, match="total_mass must be a positive"):
        mw.weighed_mass_residual(base, r, 0.0)
    with pytest.raises(ValueError, match="sensor must index"):
        mw.weighed_mass_residual(base, r, 0.8, sensor=3)


def test_residual_weight_a_test_cannot_see_is_flagged():
    """Data in which the added mass leaves the quasi-static term unchanged (Fig. 5.1 with
    alpha_res = 0, plus 0.5 % noise): the fitted alpha_res is noise about zero, i.e. the
    test does not see the port's inertia.  It is reported as not identifiable, and a
    prediction from these weights is flagged."""
    base = modal_exact(MS, KS, gauge=[0.7], inputs=[1])
    ports = {"m1": np.array([[1.0, 0.0]])}
    alpha = np.array([1 / 0.7 ** 2])
    H0 = mw.attach_mass_frd_with_residual(base, W, ports["m1"], alpha, 0.0, 0.2)
    fits = []
    for seed in range(10):          # alpha_res / std should look like a standard normal draw
        rng = np.random.default_rng(seed)
        Hm = H0 * (1 + 0.005 * (rng.standard_normal(H0.shape) + 1j * rng.standard_normal(H0.shape)))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            r = mw.identify_attachment_weights(base, W, Hm, ports, "m1", 0.2, fit_residual=True)
        assert r.converged and 0 < r.alpha_res_std < 1e-2
        assert r.alpha == pytest.approx(alpha, rel=0.01)          # the modal weight is still found
        assert (not r.alpha_res_identifiable) == any("not identifiable" in str(c.message) for c in caught)
        fits.append(r)
    z = np.array([f.alpha_res / f.alpha_res_std for f in fits])
    assert np.mean(np.abs(z)) < 1.5
    assert sum(not f.alpha_res_identifiable for f in fits) >= 8
    r = next(f for f in fits if not f.alpha_res_identifiable)
    assert any("not identifiable" in m for m in r.warnings)
    rs = mw.mass_ratio_normalisation(r, 2.0)
    assert not rs.alpha_res_identifiable and rs.alpha_res_std == pytest.approx(r.alpha_res_std * 2.0)
    # the prediction from it is flagged and says why
    S_sys, S_port = cn.attachment_model(base, r, ports["m1"], inputs=[0])
    P_base = modal_exact(MP, KP, inputs=[0])
    wP_ = mw.AttachmentWeights(alpha=np.ones(P_base.n_modes), alpha_res=0.0, converged=True, message="",
                               location="p", mass=1.0)
    P_sys, P_port = cn.attachment_model(P_base, wP_, [[0.0, 1.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pred = cn.predict_connection(P_sys, S_sys, P_port, S_port, weights=[wP_, r])
    assert pred.flagged and any("not identifiable" in m for m in pred.messages)


def test_sensor_map_recovers_rigid_platform_motion():
    rng = np.random.default_rng(3)
    sensors = []
    for _ in range(4):
        ang = rng.uniform(0, 2 * np.pi)
        sensors.append({"platform": 3, "position": rng.normal(size=2) * 0.2, "direction": [np.cos(ang), np.sin(ang)]})
    sensors.insert(1, {"platform": 2, "position": [0.1, 0.0], "direction": [1.0, 0.0]})
    p = np.array([0.03, -0.02])
    ax, ay, th = 0.7, -1.1, 2.3
    y = []
    for s in sensors:
        d = np.asarray(s["direction"]) / np.linalg.norm(s["direction"])
        r = np.asarray(s["position"]) - p
        y.append(d[0] * (ax - th * r[1]) + d[1] * (ay + th * r[0]) if s["platform"] == 3 else 99.0)
    S = mw.sensor_map_at_point(sensors, 3, p)
    assert np.allclose(S @ np.array(y), [ax, ay, th], atol=1e-12)
    assert S[:, 1].tolist() == [0, 0, 0]


def test_generalised_mass_port():
    """A (mass, inertia-like) two-direction port: diag(m1, m2) on both masses of P."""
    base = modal_exact(MP, KP, gauge=[0.9, 1.4], inputs=[0])
    Mm = MP + np.diag([0.2, 0.5])
    Hm = exact_frf(mdk_sys(Mm, KP), W)[:, :, :1]
    r = mw.identify_attachment_weights(base, W, Hm, {"both": np.eye(2)}, "both", [0.2, 0.5])
    assert r.converged and np.allclose(r.alpha, 1 / np.array([0.9, 1.4]) ** 2, rtol=1e-6)
    with pytest.raises(ValueError, match="port has 2 directions"):
        mw.identify_attachment_weights(base, W, Hm, {"both": np.eye(2)}, "both", [0.2, 0.5, 1.0])
    with pytest.raises(ValueError, match=r"mass\[1\] must be a positive"):
        mw.identify_attachment_weights(base, W, Hm, {"both": np.eye(2)}, "both", [0.2, -0.5])


def test_attachment_weights_from_sensor_geometry():
    base = benchmark_problem("table_3_2")["exact"]
    S = np.array([[0.5, 0.5]])
    assert np.allclose(attachment_weights(base, S), 0.5 * (base.c[0] + base.c[1]))
    with pytest.raises(ValueError, match="sensor_map has 3 columns"):
        attachment_weights(base, np.ones((1, 3)))


def test_port_helpers_validate_the_base():
    base = modal_exact(MS, KS, gauge=[0.7], inputs=[1])
    r, rx = mw.residual_port_weights(base, np.array([[1.0, 0.0]]))
    assert np.allclose(r, base.residual[:, 0]) and np.allclose(rx, base.residual[0, 0])
    with pytest.raises(ValueError, match="single-input base"):
        mw.residual_port_weights(modal_exact(MS, KS), np.array([[1.0, 0.0]]))
    with pytest.raises(ValueError, match="form='inertance'"):
        mw.check_inertance_base(ModalModel(f=[1.0], zeta=[0.01], c=[[1.0]], b=[[1.0]], form="mobility"))
    with pytest.raises(TypeError, match="ModalModel"):
        mw.check_inertance_base("model")
    with pytest.raises(ValueError, match="alpha must hold"):
        mw.attach_mass_frd_with_residual(base, W, [[1.0, 0.0]], [1.0, 2.0], 0.0, 0.2)


def test_exact_modal_weights_are_inverse_modal_masses_in_the_gauge():
    from cfs_support.assembly import chain_mdk
    from cfs_support.modal import real_mode_model
    from cfs_support.modal_weights import exact_modal_weights, inverse_modal_masses

    M, D, K = chain_mdk((1.0, 2.0), (0.001, 0.002), (1.0, 3.0))
    alpha = exact_modal_weights(M, K, gauge_dof=0)
    # the real-mode model normalised to b_1 = 1 carries c = phi / phi_1; alpha = 1 / (c^T M c)
    base, _ = real_mode_model(M, D, K).normalized(input=0)
    assert np.allclose(inverse_modal_masses(base.c, M), alpha, rtol=1e-12)
    # and b_attach = alpha c_attach at every degree of freedom (5.3.3)
    assert np.allclose(base.b.T, alpha * base.c, rtol=1e-12)
    # mass-normalised shapes have unit modal mass
    phi = real_mode_model(M, D, K).c
    assert np.allclose(inverse_modal_masses(phi, M), 1.0, rtol=1e-12)
    with pytest.raises(ValueError, match="gauge_dof"):
        exact_modal_weights(M, K, gauge_dof=2)
    with pytest.raises(ValueError, match="zero modal mass"):
        inverse_modal_masses(np.zeros((2, 1)), M)


def _hanging_bending_torsion(added, weight):
    """A hanging structure like the CFS (5.5.1): a lateral chain (x1..x3) and a torsion chain
    (theta1..theta3) from the ceiling, decoupled; each bay's lateral stiffness is elastic plus
    the tension ``g/L`` times the mass hanging below it, its twist stiffness elastic plus
    ``g R^2/L`` times that mass.  ``added`` is a point mass at x3 (no polar inertia); with
    ``weight`` its weight also hangs from every bay (the truth's ``gravity_stiffening``)."""
    m, J = np.array([1.0, 0.8, 0.6]), np.array([0.05, 0.04, 0.03])
    g_L, R2 = 2.0, 0.005
    hang = np.cumsum(m[::-1])[::-1] + (added if weight else 0.0)

    def chain(kb):
        K = np.diag(kb + np.append(kb[1:], 0.0))
        return K - np.diag(kb[1:], 1) - np.diag(kb[1:], -1)
    K = sla.block_diag(chain(np.array([1.0, 1.5, 1.0]) + g_L * hang),
                       chain(np.array([0.1, 0.12, 0.1]) + g_L * R2 * hang))
    return sla.block_diag(np.diag(m + [0.0, 0.0, added]), np.diag(J)), K


def test_a_weight_that_stiffens_the_structure_is_refused_by_the_mass_lft():
    """Why the CFS alpha fit of 05b fails since the truth hangs the test mass's weight from the
    bays (diagnosis in the commit message).  Fig. 5.1's LFT is a pure mass: it can only lower
    frequencies and moves only modes the mass loads.  An off-centre force excites both chains
    of :func:`_hanging_bending_torsion`; 0.3 at x3.  As a pure mass: the three loaded (lateral)
    weights 1/s^2 are recovered (measured rel. error 1.5e-15) and the fit converges.  With its
    weight in the tensions the torsion modes, which the mass does not load, rise by 1.2-1.3 %
    (damping 0.4-1.6 %), the first lateral one falls 5.6 % instead of 12.3 % and the others
    rise 2.6 and 6.6 % (gravity-dominated): the fit must not say converged,
    from the start at the true modified frequencies (measured error 0.78 of the unmodified
    model's) nor from the true weights (0.95).  (The lateral chain alone is 'explained' with a
    negative weight.)"""
    M0, K0 = _hanging_bending_torsion(0.0, False)
    lam, phi = sla.eigh(K0, M0)
    gauge = np.array([1.3, 0.7, 2.1, 0.9, 1.6, 0.5])
    Bf = np.zeros((6, 1))
    Bf[2, 0], Bf[5, 0] = 1.0, 0.1                      # force at x3 with a 0.1 arm
    f = np.sqrt(lam)
    base = ModalModel(f=f, zeta=0.005 * f, c=phi * gauge, b=(phi / gauge).T @ Bf)
    a_true = 1 / gauge ** 2

    def accelerance(M, K):
        return _accelerance(M, 0.01 * K, K, W) @ Bf
    assert np.max(np.abs(base.frd(W) - accelerance(M0, K0))) < 1e-10 * np.max(np.abs(accelerance(M0, K0)))
    for weight in (False, True):
        M1, K1 = _hanging_bending_torsion(0.3, weight)
        f1 = np.sqrt(sla.eigh(K1, M1)[0])
        Hm = accelerance(M1, K1)
        if not weight:
            res = identify_modal_weights(base, W, Hm, base.c[[2]], 0.3, f_modified=f1, progress=False)
            assert res.converged, res.message
            loaded = res.identifiable
            assert loaded.tolist() == (np.abs(phi[2]) > 1e-8).tolist() and loaded.sum() == 3
            assert _relerr(res.alpha[loaded], a_true[loaded]) < 1e-8
            continue
        assert np.all(f1[~loaded] > 1.01 * f[~loaded])   # both sorted, the chains interleave alike
        for start in ({"f_modified": f1}, {"alpha0": a_true}):
            with pytest.warns(RuntimeWarning, match="did NOT converge"):
                res = identify_modal_weights(base, W, Hm, base.c[[2]], 0.3, progress=False, **start)
            assert not res.converged
            assert res.relative_error > 0.5


def test_a_converged_fit_with_a_non_positive_weight_says_so():
    """The lateral chain of :func:`_hanging_bending_torsion` alone (every mode loaded by the mass at x3):
    as a pure mass, the weights are recovered with no warning; with the mass's weight in the tensions
    the fit reaches 5 % of the unmodified error -- below ``max_relative_error`` -- only with a negative
    weight (measured: mode 2, -0.58 against 2.04).  That is not a mass, so the result must say so
    (message and warning), not pass silently."""
    M0, K0 = (X[:3, :3] for X in _hanging_bending_torsion(0.0, False))
    lam, phi = sla.eigh(K0, M0)
    gauge = np.array([1.3, 0.7, 2.1])
    Bf = np.zeros((3, 1))
    Bf[2, 0] = 1.0
    f = np.sqrt(lam)
    base = ModalModel(f=f, zeta=0.005 * f, c=phi * gauge, b=(phi / gauge).T @ Bf)
    for weight in (False, True):
        M1, K1 = (X[:3, :3] for X in _hanging_bending_torsion(0.3, weight))
        Hm = _accelerance(M1, 0.01 * K1, K1, W) @ Bf
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = identify_modal_weights(base, W, Hm, base.c[[2]], 0.3, progress=False)
        said = [str(c.message) for c in caught if NON_POSITIVE_WEIGHTS in str(c.message)]
        assert res.converged, res.message
        if not weight:
            assert _relerr(res.alpha, 1 / gauge ** 2) < 1e-8 and not said
            continue
        bad = np.flatnonzero(res.alpha <= 0).tolist()
        assert bad, "the stiffening weight was absorbed without a non-positive weight: the test lost its point"
        assert len(said) == 1 and f"{NON_POSITIVE_WEIGHTS} {bad}" in said[0] and said[0] == res.message
