"""Tests of cfs_support.connection (thesis 5.3, 5.5-5.7) on fast synthetic structures.

Primary structure P: a grounded two-mass chain; secondary S: a free two-mass
structure attached at its mass 1 (like Str2 under the CFS).  Both have
stiffness-proportional damping with the same coefficient, so the joined
structure is classically damped and real-mode models (eq. 5.1) are exact.
"""
import warnings

import numpy as np
import pytest
from scipy.linalg import eigh

import control

from cfs_support import assembly as asm
from cfs_support import connection as cn
from cfs_support.experiment import exact_frf
from cfs_support.identification import sampled_frd
from cfs_support.modal import ModalModel

BETA = 0.01
W = np.geomspace(0.2, 6.0, 500)
MP, KP = np.diag([1.0, 2.0]), np.array([[4.0, -3.0], [-3.0, 3.0]])   # chain k = (1, 3)
MS = np.diag([0.5, 0.3])
KS = 2.0 * np.array([[1.0, -1.0], [-1.0, 1.0]])


def modal_exact(M, K, gauge=None, beta=BETA, inputs=None):
    """Exact real-mode inertance model (forces and accelerations at every DOF);
    rigid modes go to the residual; an arbitrary gauge c = s phi, b = phi / s."""
    lam, phi = eigh(K, M)
    flex = lam > 1e-9 * lam.max()
    R = phi[:, ~flex] @ phi[:, ~flex].T
    f = np.sqrt(lam[flex])
    s = np.ones(f.size) if gauge is None else np.asarray(gauge, float)
    c, b = phi[:, flex] * s, (phi[:, flex] / s).T
    inputs = list(range(M.shape[0])) if inputs is None else inputs
    return ModalModel(f=f, zeta=beta * f / 2, c=c, b=b[:, inputs], residual=R[:, inputs])


def mdk_sys(M, K, beta=BETA):
    return asm.mdk_statespace(M, beta * K, K, outputs=("acceleration",))


def with_mass(M, dof, m):
    M = M.copy()
    M[dof, dof] += m
    return M


def joined_truth():
    Mj, Dj, Kj, _ = asm.join_mdk(MP, BETA * KP, KP, MS, BETA * KS, KS, dofs1=[1], dofs2=[0])
    return exact_frf(asm.mdk_statespace(Mj, Dj, Kj, outputs=("acceleration",)), W)[:, :, :1]


@pytest.fixture(scope="module")
def primary():
    """P's identified base (gauge unknown to the procedure) and its weights from a
    0.5 mass at mass 2 (its own mass unit)."""
    base = modal_exact(MP, KP, gauge=[1.7, 0.4], inputs=[0])
    Hm = exact_frf(mdk_sys(with_mass(MP, 1, 0.5), KP), W)[:, :, :1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        wt = cn.identify_attachment_weights(base, W, Hm, {"m2": np.array([[0.0, 1.0]])}, "m2", 1.0, mass_unit=0.5)
    return base, wt


def fixture_model(k_fixture, gauge, m_test=0.2):
    """S identified in a fixture: a spring k_fixture from mass 2 to ground stays in the
    'identified' structure (the fixture error of 5.6); weights from m_test at mass 2."""
    Kf = KS.copy()
    Kf[1, 1] += k_fixture
    base = modal_exact(MS, Kf, gauge=gauge, inputs=[1])
    Hm = exact_frf(mdk_sys(with_mass(MS, 1, m_test), Kf), W)[:, :, 1:2]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        wt = cn.identify_attachment_weights(base, W, Hm, {"m1": np.array([[1.0, 0.0]]), "m2": np.array([[0.0, 1.0]])},
                                            "m2", 1.0, mass_unit=m_test)
    return base, wt


def predict(primary, S_sys, S_port, extra_weights=(), n_drop=None, unit=0.5):
    """Connect P (weights in the mass unit `unit`) to S at P's mass 2."""
    baseP, wP = primary
    wP = cn.mass_ratio_normalisation(wP, unit)
    P_sys, P_port = cn.attachment_model(baseP, wP, np.array([[0.0, 1.0]]))
    pred = cn.predict_connection(P_sys, S_sys, P_port, S_port, weights=[wP, *extra_weights], n_drop=n_drop)
    H = exact_frf(pred.joined, W, inputs=[0])
    return pred, H[:, [0, 1, P_sys.noutputs + 1], :]


def case_metric(primary, k_fixture, gauge):
    base, wt = fixture_model(k_fixture, gauge)
    wt = cn.mass_ratio_normalisation(wt, 0.5)
    S_sys, S_port = cn.attachment_model(base, wt, np.array([[1.0, 0.0]]), inputs=[])
    pred, H = predict(primary, S_sys, S_port, [wt])
    return cn.log_magnitude_rms_error(W, H, joined_truth(), band=(0.2, 6.0)), base, wt


# ---------------------------------------------------------------------------- partial identification
def test_partial_identification_recovers_inverse_modal_masses(primary):
    base, wt = primary
    assert wt.converged
    # alpha = 1/s^2 in kg^-1 for gauge s; in the mass unit 0.5 kg: alpha' = alpha * 0.5
    assert np.allclose(wt.alpha, 0.5 / np.array([1.7, 0.4]) ** 2, rtol=1e-6)
    kg = cn.mass_ratio_normalisation(wt, 1.0)
    assert np.allclose(kg.alpha, 1 / np.array([1.7, 0.4]) ** 2, rtol=1e-6)
    assert kg.mass == pytest.approx(0.5)


def test_mass_ratio_normalisation_equals_a_fit_in_kg():
    base = modal_exact(MP, KP, gauge=[0.3, 2.0], inputs=[0])
    Hm = exact_frf(mdk_sys(with_mass(MP, 1, 0.5), KP), W)[:, :, :1]
    ports = {"m2": np.array([[0.0, 1.0]])}
    a_kg = cn.identify_attachment_weights(base, W, Hm, ports, "m2", 0.5).alpha
    a_unit = cn.identify_attachment_weights(base, W, Hm, ports, "m2", 1.0, mass_unit=0.5)
    assert np.allclose(cn.mass_ratio_normalisation(a_unit, 1.0).alpha, a_kg, rtol=1e-7)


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
        r = cn.identify_attachment_weights(base, W, Hm, ports, "m2", 0.5, hold_fs=fs)
        r0 = cn.identify_attachment_weights(base, W, Hm, ports, "m2", 0.5)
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
        r = cn.identify_attachment_weights(base, W, Hm, ports, "m1", 0.2, fit_residual=True)
    assert r.converged
    assert r.alpha_res == pytest.approx(0.8, rel=1e-4)    # 1/phi0[1]^2 = total mass (b^r = 1)
    assert r.alpha[0] == pytest.approx(1 / 0.7 ** 2, rel=1e-4)
    assert r.alpha_res_identifiable and 0 < r.alpha_res_std < 1e-3 * r.alpha_res
    # the weighed-mass fallback gives the same static port inertance 1/M here (M = 0.8)
    wm = cn.weighed_mass_residual(base, r, 0.8)
    assert cn.static_port_inertance(base, wm) == pytest.approx(1 / 0.8, rel=1e-12)
    assert cn.static_port_inertance(base, r) == pytest.approx(1 / 0.8, rel=1e-4)
    assert wm.alpha_res_identifiable and "weighed mass" in wm.warnings[-1]
    with pytest.raises(ValueError, match="total_mass must be a positive"):
        cn.weighed_mass_residual(base, r, 0.0)
    with pytest.raises(ValueError, match="sensor must index"):
        cn.weighed_mass_residual(base, r, 0.8, sensor=3)


def test_residual_weight_a_test_cannot_see_is_flagged():
    """Data in which the added mass leaves the quasi-static term unchanged (Fig. 5.1 with
    alpha_res = 0, plus 0.5 % noise): the fitted alpha_res is noise about zero, i.e. the
    test does not see the port's inertia.  It is reported as not identifiable, and a
    prediction from these weights is flagged."""
    base = modal_exact(MS, KS, gauge=[0.7], inputs=[1])
    ports = {"m1": np.array([[1.0, 0.0]])}
    alpha = np.array([1 / 0.7 ** 2])
    H0 = cn._mod_frd_res(base, W, ports["m1"], alpha, 0.0, 0.2)
    fits = []
    for seed in range(10):          # alpha_res / std should look like a standard normal draw
        rng = np.random.default_rng(seed)
        Hm = H0 * (1 + 0.005 * (rng.standard_normal(H0.shape) + 1j * rng.standard_normal(H0.shape)))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            r = cn.identify_attachment_weights(base, W, Hm, ports, "m1", 0.2, fit_residual=True)
        assert r.converged and 0 < r.alpha_res_std < 1e-2
        assert r.alpha == pytest.approx(alpha, rel=0.01)          # the modal weight is still found
        assert (not r.alpha_res_identifiable) == any("not identifiable" in str(c.message) for c in caught)
        fits.append(r)
    z = np.array([f.alpha_res / f.alpha_res_std for f in fits])
    assert np.mean(np.abs(z)) < 1.5
    assert sum(not f.alpha_res_identifiable for f in fits) >= 8
    r = next(f for f in fits if not f.alpha_res_identifiable)
    assert any("not identifiable" in m for m in r.warnings)
    rs = cn.mass_ratio_normalisation(r, 2.0)
    assert not rs.alpha_res_identifiable and rs.alpha_res_std == pytest.approx(r.alpha_res_std * 2.0)
    # the prediction from it is flagged and says why
    S_sys, S_port = cn.attachment_model(base, r, ports["m1"], inputs=[0])
    P_base = modal_exact(MP, KP, inputs=[0])
    wP_ = cn.AttachmentWeights(alpha=np.ones(P_base.n_modes), alpha_res=0.0, converged=True, message="",
                               location="p", mass=1.0)
    P_sys, P_port = cn.attachment_model(P_base, wP_, [[0.0, 1.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pred = cn.predict_connection(P_sys, S_sys, P_port, S_port, weights=[wP_, r])
    assert pred.flagged and any("not identifiable" in m for m in pred.messages)


# ---------------------------------------------------------------------------- connection and ordering
def test_case3_exact_port_reproduces_the_joined_truth(primary):
    S_sys, S_port = cn.port_model(modal_exact(MS, KS, gauge=[2.5]), [0], [0])
    pred, H = predict(primary, S_sys, S_port, n_drop=0, unit=1.0)    # S's port is calibrated (kg)
    Ht = joined_truth()
    assert np.max(np.abs(H - Ht)) < 1e-6 * np.max(np.abs(Ht))
    assert cn.log_magnitude_rms_error(W, H, Ht, band=(0.2, 6.0)) < 1e-6


def test_metric_ordering_case1_case2_improved_case3(primary):
    """The required ordering: fixture errors (Case 1: stiff fixture spring, Case 2:
    a soft one) > a posteriori improved Case 2 > Case 3 (exact port)."""
    e1, _, _ = case_metric(primary, 1.0, [0.8, 1.3])
    e2, base2, wt2 = case_metric(primary, 0.1, [1.1, 0.6])
    S3, p3 = cn.port_model(modal_exact(MS, KS), [0], [0])
    _, H3 = predict(primary, S3, p3, n_drop=0, unit=1.0)
    Ht = joined_truth()
    e3 = cn.log_magnitude_rms_error(W, H3, Ht, band=(0.2, 6.0))

    def predict_x(x):
        b = base2.copy()
        b.f = b.f * x[0]
        S_sys, S_port = cn.attachment_model(b, wt2, np.array([[1.0, 0.0]]), inputs=[])
        return predict(primary, S_sys, S_port, [wt2])[1]

    imp = cn.a_posteriori_improvement(predict_x, [1.0], W, Ht, band=(0.2, 6.0), bounds=([0.5], [1.5]),
                                      max_nfev=30, progress=False)
    assert imp.cost0 == pytest.approx(e2, rel=1e-9)
    e2i = imp.cost
    assert e1 > e2 > e2i > e3
    assert e3 < 1e-6


def test_improvement_freezes_an_undetermined_parameter(primary):
    """A second parameter the prediction ignores is screened out (frozen at x0); the
    determined one moves as when it is the only parameter; the metric along the ignored
    parameter is flat, along the determined one it is not."""
    e2, base2, wt2 = case_metric(primary, 0.1, [1.1, 0.6])
    Ht = joined_truth()

    def predict_x(x):
        b = base2.copy()
        b.f = b.f * x[0]                     # x[1] has no effect at all
        S_sys, S_port = cn.attachment_model(b, wt2, np.array([[1.0, 0.0]]), inputs=[])
        return predict(primary, S_sys, S_port, [wt2])[1]

    kw = dict(band=(0.2, 6.0), max_nfev=40, progress=False)
    one = cn.a_posteriori_improvement(lambda x: predict_x([x[0], 1.2]), [1.0], W, Ht, bounds=([0.5], [1.5]), **kw)
    two = cn.a_posteriori_improvement(predict_x, [1.0, 1.2], W, Ht, bounds=([0.5, 0.5], [1.5, 1.5]),
                                      freeze_below=1e-6, **kw)
    assert two.frozen == (1,) and two.x[1] == 1.2
    assert two.x[0] == pytest.approx(one.x[0], rel=1e-6) and two.x[0] != 1.0
    assert two.cost == pytest.approx(one.cost, rel=1e-9) and two.cost < two.cost0
    with pytest.raises(ValueError, match="freeze_below needs finite bounds"):
        cn.a_posteriori_improvement(predict_x, [1.0, 1.2], W, Ht, freeze_below=1e-6, **kw)
    with pytest.raises(ValueError, match="within the bounds"):
        cn.a_posteriori_improvement(predict_x, [2.0, 1.2], W, Ht, bounds=([0.5, 0.5], [1.5, 1.5]), **kw)
    flat = cn.metric_along(predict_x, two.x, 1, [0.6, 1.0, 1.4], W, Ht, band=(0.2, 6.0))
    steep = cn.metric_along(predict_x, two.x, 0, [0.6, two.x[0], 1.4], W, Ht, band=(0.2, 6.0))
    assert np.ptp(flat) < 1e-12 and np.ptp(steep) > 0.05
    assert steep[1] == pytest.approx(two.cost, rel=1e-9)
    with pytest.raises(ValueError, match="index"):
        cn.metric_along(predict_x, two.x, 2, [1.0], W, Ht)


def test_mode_origins_from_eigenvectors(primary):
    """A very soft joint-like secondary: its flexible mode is 'Second', P's are 'LSS'."""
    S_sys, S_port = cn.port_model(modal_exact(MS, KS), [0], [0])
    baseP, wP = primary
    P_sys, P_port = cn.attachment_model(baseP, wP, np.array([[0.0, 1.0]]))
    pred = cn.predict_connection(P_sys, S_sys, P_port, S_port, n_drop=0)
    wts = np.concatenate([cn.modal_state_weights(wP.alpha), cn.modal_state_weights([1.0])])
    org = cn.mode_origins(pred.full, P_sys.nstates, wts)
    assert len(org) == 3
    assert all(0 <= o["fraction_first"] <= 1 for o in org)
    om = asm.modal_properties(pred.full)[0]
    assert np.allclose([o["omega"] for o in org], om, rtol=1e-9)
    # the highest joined mode is dominated by S's flexible motion (3.3 rad/s alone)
    assert org[-1]["origin"] == "Second" and org[0]["origin"] == "LSS"


def test_negative_residual_weight_warns_and_predicts_unstable_poles(primary):
    base = modal_exact(MS, KS, gauge=[0.7], inputs=[1])
    wt = cn.AttachmentWeights(alpha=np.array([1 / 0.49]), alpha_res=-0.5, converged=True, message="",
                              location="m1", mass=1.0)
    S_sys, S_port = cn.attachment_model(base, wt, np.array([[1.0, 0.0]]), inputs=[])
    baseP, wP = primary
    P_sys, P_port = cn.attachment_model(baseP, wP, np.array([[0.0, 1.0]]))
    with pytest.warns(RuntimeWarning, match="unstable poles"):
        pred = cn.predict_connection(P_sys, S_sys, P_port, S_port, weights=[wt], n_drop=0)
    assert pred.flagged and pred.unstable_poles.size > 0
    wt.alpha_res = 0.5
    S_sys, S_port = cn.attachment_model(base, wt, np.array([[1.0, 0.0]]), inputs=[])
    pred = cn.predict_connection(P_sys, S_sys, P_port, S_port, weights=[wt], n_drop=0)
    assert pred.unstable_poles.size == 0


def test_ground_channels_constrain_motion_to_zero(primary):
    """A ground port (n_ground) on P: connecting S's mass 1 to it clamps it; S then
    has the grounded mode sqrt(ks / ms2)."""
    baseP, wP = primary
    P_sys, P_port = cn.attachment_model(baseP, wP, np.array([[0.0, 1.0]]), n_ground=1)
    Pg = asm.Port(inputs=(P_port.inputs[1],), outputs=(P_port.outputs[1],))
    S_sys, S_port = cn.port_model(modal_exact(MS, KS), [0], [0])
    pred = cn.predict_connection(P_sys, S_sys, Pg, S_port, n_drop=0)
    om = asm.modal_properties(pred.full)[0]
    assert np.min(np.abs(om - np.sqrt(2.0 / 0.3))) < 1e-6


# ---------------------------------------------------------------------------- helpers
def test_sensor_map_recovers_rigid_platform_motion():
    rng = np.random.default_rng(3)
    sensors = []
    for k in range(4):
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
    S = cn.sensor_map_at_point(sensors, 3, p)
    assert np.allclose(S @ np.array(y), [ax, ay, th], atol=1e-12)
    assert S[:, 1].tolist() == [0, 0, 0]


def test_log_magnitude_metric_value():
    H = np.ones((5, 2, 1), complex)
    H2 = H.copy()
    H2[:, 0] *= 10.0
    w = np.linspace(1, 5, 5)
    assert cn.log_magnitude_rms_error(w, H2, H, band=(0, 10)) == pytest.approx(np.sqrt(0.5))
    assert cn.log_magnitude_rms_error(w, H2 * 1j, H2, band=(0, 10)) == pytest.approx(0.0)


def test_match_modes_and_frequency_start():
    pairs, err = cn.match_modes([10.5, 4.0, 20.0], [4.2, 10.0])
    assert pairs == [(1, 0), (0, 1)]
    assert np.allclose(err, [4.0 / 4.2 - 1, 0.05])
    assert np.allclose(cn.modified_frequency_start([5.5, 5.6, 10.0, 40.0], [5.0, 9.99, 12.0]),
                       [5.0, 5.0, 9.99, 40.0])


# ---------------------------------------------------------------------------- bad input
def test_bad_input_messages(primary):
    baseP, wP = primary
    P_sys, P_port = cn.attachment_model(baseP, wP, np.array([[0.0, 1.0]]))
    S_sys, S_port = cn.port_model(modal_exact(MS, KS), [0, 1], [0, 1])
    with pytest.raises(ValueError, match="attachment ports do not match"):
        cn.predict_connection(P_sys, S_sys, P_port, S_port)
    Hm = exact_frf(mdk_sys(with_mass(MP, 1, 0.5), KP), W)[:, :, :1]
    ports = {"m2": np.array([[0.0, 1.0]])}
    with pytest.raises(ValueError, match="no port for modification location 'm1'"):
        cn.identify_attachment_weights(baseP, W, Hm, ports, "m1", 0.5)
    for bad in (0.0, -0.3):
        with pytest.raises(ValueError, match="positive finite mass"):
            cn.identify_attachment_weights(baseP, W, Hm, ports, "m2", bad)
    with pytest.raises(ValueError, match="positive finite mass"):
        cn.mass_ratio_normalisation(wP, 0.0)
    with pytest.raises(ValueError, match="fit_residual and hold_fs cannot be combined"):
        cn.identify_attachment_weights(baseP, W, Hm, ports, "m2", 0.5, fit_residual=True, hold_fs=200.0)
    bad_w = cn.AttachmentWeights(alpha=wP.alpha, alpha_res=0.0, converged=False, message="stalled",
                                 location="m2", mass=1.0)
    S1, p1 = cn.port_model(modal_exact(MS, KS), [0], [0])
    with pytest.raises(ValueError, match="did not converge"):
        cn.predict_connection(P_sys, S1, P_port, p1, weights=[bad_w], n_drop=0)
    pred = cn.predict_connection(P_sys, S1, P_port, p1, weights=[bad_w], n_drop=0, allow_unconverged=True)
    assert pred.flagged and "did not converge" in pred.messages[0]
    with pytest.raises(ValueError, match="modal weights but the model has"):
        cn.attachment_model(baseP, cn.AttachmentWeights(np.ones(3), 0.0, True, "", "m2", 1.0), [[0.0, 1.0]])
    with pytest.raises(ValueError, match="at least three independent"):
        cn.sensor_map_at_point([{"platform": 1, "position": [0, 0], "direction": [1, 0]}], 1)
    with pytest.raises(ValueError, match="channels must match"):
        cn.log_magnitude_rms_error(W, np.ones((W.size, 2, 1)), np.ones((W.size, 3, 1)))
    with pytest.raises(ValueError, match="no frequency"):
        cn.log_magnitude_rms_error(W, np.ones((W.size, 2, 1)), np.ones((W.size, 2, 1)), band=(100, 200))
    with pytest.raises(ValueError, match="single-input base"):
        cn.attachment_model(modal_exact(MS, KS), cn.AttachmentWeights(np.ones(1), -1.0, True, "", "m1", 1.0),
                            [[1.0, 0.0]])
    with pytest.raises(TypeError, match="ModalModel"):
        cn.identify_attachment_weights(P_sys, W, Hm, ports, "m2", 0.5)


def test_generalised_mass_port():
    """A (mass, inertia-like) two-direction port: diag(m1, m2) on both masses of P."""
    base = modal_exact(MP, KP, gauge=[0.9, 1.4], inputs=[0])
    Mm = MP + np.diag([0.2, 0.5])
    Hm = exact_frf(mdk_sys(Mm, KP), W)[:, :, :1]
    r = cn.identify_attachment_weights(base, W, Hm, {"both": np.eye(2)}, "both", [0.2, 0.5])
    assert r.converged and np.allclose(r.alpha, 1 / np.array([0.9, 1.4]) ** 2, rtol=1e-6)
    with pytest.raises(ValueError, match="port has 2 directions"):
        cn.identify_attachment_weights(base, W, Hm, {"both": np.eye(2)}, "both", [0.2, 0.5, 1.0])
    with pytest.raises(ValueError, match=r"mass\[1\] must be a positive"):
        cn.identify_attachment_weights(base, W, Hm, {"both": np.eye(2)}, "both", [0.2, -0.5])


# ---------------------------------------------------------------------------- chapter-5 workflow helpers
SA_GAUGE, SB_GAUGE = 0.7, 1.3


def two_directions():
    """Two copies of the free S, each 'identified' alone (calibrated input at its mass 2,
    rigid mode in the residual: alpha = 1/s^2, alpha_res = total mass 0.8), to be bolted
    at their mass 1 to P's mass 1 and mass 2 - a two-direction port like Str2's."""
    models = [modal_exact(MS, KS, gauge=[g], inputs=[1]) for g in (SA_GAUGE, SB_GAUGE)]
    weights = [cn.AttachmentWeights(alpha=np.array([1 / g ** 2]), alpha_res=0.8, converged=True, message="",
                                    location="m1", mass=1.0) for g in (SA_GAUGE, SB_GAUGE)]
    return models, weights


def two_direction_truth():
    Z = np.zeros((2, 2))
    M2, K2 = np.block([[MS, Z], [Z, MS]]), np.block([[KS, Z], [Z, KS]])
    Mj, Dj, Kj, _ = asm.join_mdk(MP, BETA * KP, KP, M2, BETA * K2, K2, dofs1=[0, 1], dofs2=[0, 2])
    return Mj, Kj, exact_frf(asm.mdk_statespace(Mj, Dj, Kj, outputs=("acceleration",)), W)[:, :, :1]


@pytest.fixture(scope="module")
def directional(primary):
    baseP, wP = primary
    wP = cn.mass_ratio_normalisation(wP, 1.0)           # S's weights are in kg
    P_sys, P_port = cn.attachment_model(baseP, wP, np.eye(2))
    models, weights = two_directions()
    pred = cn.predict_directional_connection(P_sys, P_port, models, weights, [[1.0, 0.0]], p_weights=wP, n_drop=0)
    return P_sys, P_port, wP, models, weights, pred


def test_frequencies_in_band_and_modified_frequencies(primary):
    assert cn.frequencies_in_band([5.0, 0.1, 2.0, 150.0, 151.0]).tolist() == [2.0, 5.0, 150.0]
    assert cn.frequencies_in_band([3.0, 1.0], (1.0, 1.0)).tolist() == [1.0]
    base, wt = primary                          # weights from 0.5 kg at mass 2 (unit 0.5 kg, mass 1.0)
    f_lft = cn.modified_frequencies(base, wt, np.array([[0.0, 1.0]]))
    f_true = np.sqrt(eigh(KP, with_mass(MP, 1, 0.5), eigvals_only=True))
    assert np.allclose(f_lft, f_true, rtol=1e-6)    # |lambda| = undamped frequency (proportional damping)
    assert np.all(np.diff(f_lft) > 0)
    with pytest.raises(ValueError, match="lo <= hi"):
        cn.frequencies_in_band([1.0], (2.0, 1.0))
    with pytest.raises(ValueError, match="pair"):
        cn.frequencies_in_band([1.0], 3.0)
    with pytest.raises(ValueError, match="NaN"):
        cn.frequencies_in_band([1.0, np.nan])


def test_directional_connection_reproduces_the_joined_truth(directional):
    """Two separately identified directions appended at one port map, connected to P's
    two-direction port: the joined FRF and natural frequencies are those of the
    directly assembled structure (the connection is exact for exact models)."""
    P_sys, P_port, wP, models, weights, pred = directional
    Mj, Kj, Ht = two_direction_truth()
    no = P_sys.noutputs
    H = cn.prediction_frf(pred, W, inputs=[0], outputs=[0, 1, no + 1, no + 4])
    assert np.max(np.abs(H - Ht)) < 1e-6 * np.max(np.abs(Ht))
    f_true = np.sqrt(eigh(Kj, Mj, eigvals_only=True))
    om, pairs, err = cn.predicted_mode_errors(pred, f_true, band=(0.1, 100.0))
    assert np.max(np.abs(err)) < 1e-6 and len(pairs) == f_true.size
    # the appended model is the block-diagonal union of the per-direction attachment models
    K, k_port, offs = cn.directional_attachment_model(models, weights, [[1.0, 0.0]])
    Ka, _ = cn.attachment_model(models[0], weights[0], [[1.0, 0.0]], inputs=[])
    assert K.nstates == 2 * Ka.nstates and offs[1] == (Ka.nstates, Ka.ninputs, Ka.noutputs)
    assert k_port.outputs == (Ka.noutputs - 1, 2 * Ka.noutputs - 1)
    # an unconverged weight is refused unless the weights are not checked
    bad = [weights[0], cn.AttachmentWeights(**{**weights[1].__dict__, "converged": False, "message": "x"})]
    with pytest.raises(ValueError, match="did not converge"):
        cn.predict_directional_connection(P_sys, P_port, models, bad, [[1.0, 0.0]], n_drop=0)
    un = cn.predict_directional_connection(P_sys, P_port, models, bad, [[1.0, 0.0]], check_weights=False, n_drop=0)
    assert np.allclose(np.sort_complex(np.linalg.eigvals(un.joined.A)), np.sort_complex(np.linalg.eigvals(pred.joined.A)))
    with pytest.raises(ValueError, match="equal length"):
        cn.directional_attachment_model(models, weights[:1], [[1.0, 0.0]])
    with pytest.raises(ValueError, match="outputs must be"):
        cn.prediction_frf(pred, W, [0], [pred.joined.noutputs])


def test_prediction_mode_origins_weights_by_inverse_modal_mass(directional):
    P_sys, P_port, wP, models, weights, pred = directional
    org = cn.prediction_mode_origins(pred, [wP], weights)
    manual = cn.mode_origins(pred.full, pred.n_states_P, np.concatenate(
        [cn.modal_state_weights(wP.alpha)] + [cn.modal_state_weights(w.alpha) for w in weights]))
    assert [o["fraction_first"] for o in org] == pytest.approx([o["fraction_first"] for o in manual], rel=1e-12)
    assert len(org) == 4 and all(0 <= o["fraction_first"] <= 1 for o in org)
    assert org[-1]["origin"] == "Second"        # the highest joined mode is the S flexible motion
    # a non-positive weight is no modal mass: its states get no energy (as alpha = inf)
    neg = cn.prediction_mode_origins(pred, [wP], [weights[0], np.array([-1.0])])
    inf = cn.prediction_mode_origins(pred, [wP], [weights[0], np.array([np.inf])])
    assert [o["fraction_first"] for o in neg] == pytest.approx([o["fraction_first"] for o in inf], rel=1e-12)
    with pytest.raises(ValueError, match="state count mismatch"):
        cn.prediction_mode_origins(pred, [wP], weights, n_extra_first=2)
    with pytest.raises(ValueError, match="n_extra"):
        cn.prediction_mode_origins(pred, [wP], weights, n_extra_second=[0])
    with pytest.raises(TypeError, match="ConnectionPrediction"):
        cn.prediction_mode_origins(pred.full, [wP], weights)


def test_improvement_variant_round_trip_and_parameters(directional):
    """x0 of improvement_start (not clipped) reproduces the identified models; each
    parameter acts on what 5.6.3 adjusted."""
    P_sys, P_port, wP, models, weights, pred = directional
    assert cn.static_port_inertance(models[0], weights[0]) == pytest.approx(
        0.8 * float(models[0].residual[0, 0]) ** 2, rel=1e-14)
    x0 = cn.improvement_start(models, weights, passive=False)
    assert x0[2] == models[0].f[0] and x0[3] == 1.0
    m0, w0 = cn.improvement_variant(models, weights, x0)
    assert [w.alpha_res for w in w0] == pytest.approx([0.8, 0.8], rel=1e-12)
    assert np.array_equal(m0[0].f, models[0].f) and np.array_equal(m0[0].c, models[0].c)
    x = np.array([0.3, 0.5, 1.1 * x0[2], 2.0])
    m1, w1 = cn.improvement_variant(models, weights, x)
    assert [cn.static_port_inertance(m, w) for m, w in zip(m1, w1)] == pytest.approx([0.3, 0.5], rel=1e-12)
    assert m1[0].f[0] == pytest.approx(1.1 * models[0].f[0]) and np.allclose(m1[0].c, 2.0 * models[0].c)
    assert np.array_equal(m1[1].f, models[1].f) and np.array_equal(models[0].c, m0[0].c)   # inputs not mutated
    assert all(w.converged and w.message == "a posteriori" for w in w1)
    neg = [weights[0], cn.AttachmentWeights(**{**weights[1].__dict__, "alpha_res": -0.1})]
    assert cn.improvement_start(models, neg)[1] == 0.0 < -cn.improvement_start(models, neg, passive=False)[1]
    with pytest.raises(ValueError, match="must be 4 finite numbers"):
        cn.improvement_variant(models, weights, [1.0, 2.0])
    with pytest.raises(ValueError, match="sensor must index"):
        cn.static_port_inertance(models[0], weights[0], sensor=5)


# ---------------------------------------------------------------------------- exact-hold modal fits (Case 3)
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


def noisy(H, level, seed):
    rng = np.random.default_rng(seed)
    return H * (1 + level * (rng.standard_normal(H.shape) + 1j * rng.standard_normal(H.shape)) / np.sqrt(2))


def test_sampled_inertance_basis_is_the_exact_hold():
    """Residues on the basis reproduce exact_frf of the model's realisation through
    the hold, also for a mode above the Nyquist frequency; no hold: modal_factor."""
    mm = ModalModel(f=np.array([0.05, 3.0, 65.0]), zeta=np.array([0.2, 0.01, 0.3]),
                    c=np.array([[1.0, 0.5, 2.0], [0.3, -1.0, 4.0]]), b=np.array([[1.0], [0.7], [1.5]]),
                    residual=np.array([[0.2], [-0.1]]))
    Q = cn.sampled_inertance_basis(W_HOLD, mm.f, mm.zeta, FS_HOLD)
    H = exact_frf(mm.to_statespace(), W_HOLD, fs=FS_HOLD)
    T = np.einsum("fm,im,mj->fij", Q, mm.c, mm.b) + mm.residual[None]
    assert np.max(np.abs(T - H)) < 1e-10 * np.max(np.abs(H))
    # the first-order hold model is far off here (the 65 rad/s mode aliases into the band)
    assert np.max(np.abs(sampled_frd(mm, W_HOLD, hold_fs=FS_HOLD) - H) / np.abs(H)) > 0.1
    Qc = cn.sampled_inertance_basis(W_HOLD, mm.f, mm.zeta)                 # no hold: the continuous eq. 5.1
    Tc = np.einsum("fm,im,mj->fij", Qc, mm.c, mm.b) + mm.residual[None]
    assert np.max(np.abs(Tc - mm.frd(W_HOLD))) < 1e-12 * np.max(np.abs(Tc))
    with pytest.raises(ValueError, match="below 1"):
        cn.sampled_inertance_basis(W_HOLD, [1.0], [1.0], FS_HOLD)
    with pytest.raises(ValueError, match="positive"):
        cn.sampled_inertance_basis(W_HOLD, [0.0], [0.1])
    with pytest.raises(ValueError, match="one length"):
        cn.sampled_inertance_basis(W_HOLD, [1.0, 2.0], [0.1])
    with pytest.raises(ValueError, match="Nyquist"):
        cn.sampled_inertance_basis(W_HOLD, [1.0], [0.1], 1.0)


def test_fit_sampled_modal_recovers_the_continuous_structure():
    """Sampled data with 0.1 % noise: the suspension, the flexible mode and the
    local mode above the Nyquist frequency are found, the fit is at the noise
    level, the *continuous* model matches the structure (the hold is removed
    exactly) and the colocated port residues are positive (passive)."""
    sys, wt, zt = suspended_chain()
    H = noisy(exact_frf(sys, W_HOLD, fs=FS_HOLD), 1e-3, 0)
    m = cn.fit_sampled_modal_auto(W_HOLD, H, 1, n_below=1, n_above=1, hold_fs=FS_HOLD)
    assert m.f[1] == pytest.approx(wt[1], rel=1e-4) and m.zeta[1] == pytest.approx(zt[1], rel=1e-2)
    # outside the band only the in-band effect of a mode is seen: the classes are kept, the values are loose
    assert m.f[0] == pytest.approx(wt[0], rel=0.2) and m.f[2] > W_HOLD[-1]
    assert m.info["cost"] < 1.5 * 1e-3 ** 2 / 2 and m.info["n_refits"] == 0
    assert np.all(m.residual == 0)
    Hc = exact_frf(sys, W_HOLD)
    assert np.max(np.abs(m.frd(W_HOLD) - Hc) / np.abs(Hc)) < 0.01
    assert np.all(m.c[:2] * m.b.T > 0)                       # colocated residues (forces at masses 1, 2)
    # explicit starts and bounds give the same model
    m2 = cn.fit_sampled_modal(W_HOLD, H, [0.1, 3.0, 60.0], [0.1, 0.05, 0.1], hold_fs=FS_HOLD,
                              freq_bounds=[(0.005, 0.5), (0.5, 25.0), (25.0, 2500.0)])
    assert m2.f[:2] == pytest.approx(m.f[:2], rel=1e-3) and m2.info["cost"] == pytest.approx(m.info["cost"], rel=0.01)
    # a constant residual is an option (and fits as well)
    m3 = cn.fit_sampled_modal(W_HOLD, H, m.f, m.zeta, hold_fs=FS_HOLD, residual=True)
    assert m3.info["cost"] <= 1.01 * m.info["cost"] and np.any(m3.residual != 0)
    with pytest.raises(ValueError, match="equal-length positive"):
        cn.fit_sampled_modal(W_HOLD, H, [1.0, 2.0], [0.1], hold_fs=FS_HOLD)
    with pytest.raises(ValueError, match="outside their bounds"):
        cn.fit_sampled_modal(W_HOLD, H, [1.0], [0.1], freq_bounds=[(2.0, 3.0)])
    with pytest.raises(ValueError, match="no non-zero channel"):
        cn.fit_sampled_modal(W_HOLD, np.zeros_like(H), [1.0], [0.1])
    with pytest.raises(ValueError, match="damping bounds"):
        cn.fit_sampled_modal(W_HOLD, H, [1.0], [0.1], zeta_bounds=(0.1, 1.0))
    with pytest.raises(ValueError, match="als_iterations must be a positive integer"):
        cn.fit_sampled_modal(W_HOLD, H, [1.0], [0.1], als_iterations=0)


def test_fit_sampled_modal_auto_adds_a_mode_without_peak():
    """A heavily damped in-band mode makes no peak: it is added where the fit
    misses most and found; bad arguments are refused."""
    sys, wt, zt = suspended_chain(k_local=2.0, m_local=0.01, beta=0.04)
    H = noisy(exact_frf(sys, W_HOLD, fs=FS_HOLD), 1e-3, 1)
    m = cn.fit_sampled_modal_auto(W_HOLD, H, 2, n_below=1, hold_fs=FS_HOLD)
    assert m.info["n_refits"] == 1
    assert m.f[1:] == pytest.approx(wt[1:], rel=1e-3) and m.zeta[1:] == pytest.approx(zt[1:], rel=1e-2)
    with pytest.raises(ValueError, match="non-negative integer"):
        cn.fit_sampled_modal_auto(W_HOLD, H, -1)
    with pytest.raises(ValueError, match="no modes requested"):
        cn.fit_sampled_modal_auto(W_HOLD, H, 0, n_below=0)
    with pytest.raises(ValueError, match="sets the frequency bounds"):
        cn.fit_sampled_modal_auto(W_HOLD, H, 1, freq_bounds=0.1)
    with pytest.raises(ValueError, match="0 < lo < hi"):
        cn.fit_sampled_modal_auto(W_HOLD, H, 1, band=(0.0, 10.0))


def test_fit_sampled_modal_groups_joins_decoupled_directions():
    """Two decoupled chains (like Str2's two directions) and a sensor that sees
    both (cross-axis): one model, each group's modes driven only by its own
    inputs, every channel fitted (the cross sensor included)."""
    sa, wa, _ = suspended_chain()
    sb, wb, _ = suspended_chain(k_local=150.0, m_local=0.03)
    sys = control.append(sa, sb)
    cross = np.zeros((1, sys.noutputs))
    cross[0, 0], cross[0, 3] = 1.0, 0.05                    # mass 1 of A with 5 % of mass 1 of B
    sys = control.ss(sys.A, sys.B, np.vstack([sys.C, cross @ sys.C]), np.vstack([sys.D, cross @ sys.D]))
    H = noisy(exact_frf(sys, W_HOLD, fs=FS_HOLD), 1e-3, 2)
    m = cn.fit_sampled_modal_groups(W_HOLD, H, [([0, 1], 1, 1, 1), ([2, 3], 1, 1, 1)], hold_fs=FS_HOLD)
    ga, gb = m.info["groups"]
    assert ga["inputs"] == [0, 1] and gb["modes"] == [3, 4, 5]
    assert m.f[ga["modes"]][1] == pytest.approx(wa[1], rel=1e-4)
    assert m.f[gb["modes"]][1] == pytest.approx(wb[1], rel=1e-4)
    assert np.all(m.f[ga["modes"] + gb["modes"]][[2, 5]] > W_HOLD[-1])
    assert np.all(m.b[ga["modes"]][:, 2:] == 0) and np.all(m.b[gb["modes"]][:, :2] == 0)
    assert max(ga["cost"], gb["cost"]) < 1.5 * 1e-3 ** 2 / 2
    T = exact_frf(m.to_statespace(), W_HOLD, fs=FS_HOLD)
    assert np.max(np.abs(T[:, 6, 2] - H[:, 6, 2]) / np.abs(H[:, 6, 2])) < 0.01     # the cross channel
    # the continuous structure (up to 15 rad/s: near the top of the band B's local mode above the Nyquist
    # frequency is not resolved - several poles fit the sampled data at the noise level)
    lo = W_HOLD <= 15.0
    Hc = exact_frf(sys, W_HOLD[lo])
    peak = np.max(np.abs(Hc), axis=0)
    nz = peak > 1e-9 * np.max(peak)
    assert np.max((np.max(np.abs(m.frd(W_HOLD[lo]) - Hc), axis=0) / np.where(nz, peak, 1))[nz]) < 0.01
    assert np.max(np.abs(m.frd(W_HOLD)[:, ~nz])) == 0                                # uncoupled channels stay empty
    with pytest.raises(ValueError, match="each in one group only"):
        cn.fit_sampled_modal_groups(W_HOLD, H, [([0, 1], 1, 1, 1), ([1, 2], 1, 1, 1)])
    with pytest.raises(ValueError, match=r"must be \(inputs, n_in_band"):
        cn.fit_sampled_modal_groups(W_HOLD, H, [([0, 1], 1)])
    with pytest.raises(ValueError, match="groups is empty"):
        cn.fit_sampled_modal_groups(W_HOLD, H, [])
