"""Tests of cfs_support.connection (thesis 4.4, 5.5-5.7) on fast synthetic structures
(:mod:`coupled_chains`: P a grounded two-mass chain, S a free two-mass structure)."""
import warnings

import numpy as np
import pytest
from scipy.linalg import eigh

from coupled_chains import BETA, KP, KS, MP, MS, W, mdk_sys, modal_exact, primary_structure, with_mass
from cfs_support import assembly as asm
from cfs_support import connection as cn
from cfs_support import modal_weights as mw
from cfs_support.experiment import exact_frf


@pytest.fixture(scope="module")
def primary():
    return primary_structure()


def joined_truth():
    Mj, Dj, Kj, _ = asm.join_mdk(MP, BETA * KP, KP, MS, BETA * KS, KS, dofs1=[1], dofs2=[0])
    return exact_frf(asm.mdk_statespace(Mj, Dj, Kj, outputs=("acceleration",)), W)[:, :, :1]


def fixture_model(k_fixture, gauge, m_test=0.2):
    """S identified in a fixture: a spring k_fixture from mass 2 to ground stays in the
    'identified' structure (the fixture error of 5.6); weights from m_test at mass 2."""
    Kf = KS.copy()
    Kf[1, 1] += k_fixture
    base = modal_exact(MS, Kf, gauge=gauge, inputs=[1])
    Hm = exact_frf(mdk_sys(with_mass(MS, 1, m_test), Kf), W)[:, :, 1:2]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        wt = mw.identify_attachment_weights(base, W, Hm, {"m1": np.array([[1.0, 0.0]]), "m2": np.array([[0.0, 1.0]])},
                                            "m2", 1.0, mass_unit=m_test)
    return base, wt


def predict(primary, S_sys, S_port, extra_weights=(), n_drop=None, unit=0.5):
    """Connect P (weights in the mass unit `unit`) to S at P's mass 2."""
    baseP, wP = primary
    wP = mw.mass_ratio_normalisation(wP, unit)
    P_sys, P_port = cn.attachment_model(baseP, wP, np.array([[0.0, 1.0]]))
    pred = cn.predict_connection(P_sys, S_sys, P_port, S_port, weights=[wP, *extra_weights], n_drop=n_drop)
    H = exact_frf(pred.joined, W, inputs=[0])
    return pred, H[:, [0, 1, P_sys.noutputs + 1], :]


def case_metric(primary, k_fixture, gauge):
    base, wt = fixture_model(k_fixture, gauge)
    wt = mw.mass_ratio_normalisation(wt, 0.5)
    S_sys, S_port = cn.attachment_model(base, wt, np.array([[1.0, 0.0]]), inputs=[])
    pred, H = predict(primary, S_sys, S_port, [wt])
    return cn.log_magnitude_rms_error(W, H, joined_truth(), band=(0.2, 6.0)), base, wt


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
    wt = mw.AttachmentWeights(alpha=np.array([1 / 0.49]), alpha_res=-0.5, converged=True, message="",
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
    assert np.allclose(mw.modified_frequency_start([5.5, 5.6, 10.0, 40.0], [5.0, 9.99, 12.0]),
                       [5.0, 5.0, 9.99, 40.0])
    # a resolved close pair whose lower estimate is farther than the gap: one estimate each, in order
    # (nearest-per-mode would give both 5.2155); a weight-stiffened mode that rose 0.3 % keeps its rise
    assert np.allclose(mw.modified_frequency_start([5.557, 5.602, 10.258], [5.0448, 5.2155, 10.288]),
                       [5.0448, 5.2155, 10.288])
    assert np.allclose(mw.modified_frequency_start([5.602, 5.557], [5.2155, 5.0448]), [5.2155, 5.0448])
    assert np.allclose(mw.modified_frequency_start([10.0], [10.5]), [10.0])      # a 5 % rise: not this mode
    assert np.allclose(mw.modified_frequency_start([10.0], []), [10.0])
    with pytest.raises(ValueError, match="max_rise"):
        mw.modified_frequency_start([10.0], [9.0], max_rise=-0.1)
    with pytest.raises(ValueError, match="f_estimates"):
        mw.modified_frequency_start([10.0], [float("nan")])


def test_bad_input_messages(primary):
    baseP, wP = primary
    P_sys, P_port = cn.attachment_model(baseP, wP, np.array([[0.0, 1.0]]))
    S_sys, S_port = cn.port_model(modal_exact(MS, KS), [0, 1], [0, 1])
    with pytest.raises(ValueError, match="attachment ports do not match"):
        cn.predict_connection(P_sys, S_sys, P_port, S_port)
    Hm = exact_frf(mdk_sys(with_mass(MP, 1, 0.5), KP), W)[:, :, :1]
    ports = {"m2": np.array([[0.0, 1.0]])}
    with pytest.raises(ValueError, match="no port for modification location 'm1'"):
        mw.identify_attachment_weights(baseP, W, Hm, ports, "m1", 0.5)
    for bad in (0.0, -0.3):
        with pytest.raises(ValueError, match="positive finite mass"):
            mw.identify_attachment_weights(baseP, W, Hm, ports, "m2", bad)
    with pytest.raises(ValueError, match="positive finite mass"):
        mw.mass_ratio_normalisation(wP, 0.0)
    with pytest.raises(ValueError, match="fit_residual and hold_fs cannot be combined"):
        mw.identify_attachment_weights(baseP, W, Hm, ports, "m2", 0.5, fit_residual=True, hold_fs=200.0)
    bad_w = mw.AttachmentWeights(alpha=wP.alpha, alpha_res=0.0, converged=False, message="stalled",
                                 location="m2", mass=1.0)
    S1, p1 = cn.port_model(modal_exact(MS, KS), [0], [0])
    with pytest.raises(ValueError, match="did not converge"):
        cn.predict_connection(P_sys, S1, P_port, p1, weights=[bad_w], n_drop=0)
    pred = cn.predict_connection(P_sys, S1, P_port, p1, weights=[bad_w], n_drop=0, allow_unconverged=True)
    assert pred.flagged and "did not converge" in pred.messages[0]
    with pytest.raises(ValueError, match="modal weights but the model has"):
        cn.attachment_model(baseP, mw.AttachmentWeights(np.ones(3), 0.0, True, "", "m2", 1.0), [[0.0, 1.0]])
    with pytest.raises(ValueError, match="at least three independent"):
        mw.sensor_map_at_point([{"platform": 1, "position": [0, 0], "direction": [1, 0]}], 1)
    with pytest.raises(ValueError, match="channels must match"):
        cn.log_magnitude_rms_error(W, np.ones((W.size, 2, 1)), np.ones((W.size, 3, 1)))
    with pytest.raises(ValueError, match="no frequency"):
        cn.log_magnitude_rms_error(W, np.ones((W.size, 2, 1)), np.ones((W.size, 2, 1)), band=(100, 200))
    with pytest.raises(ValueError, match="single-input base"):
        cn.attachment_model(modal_exact(MS, KS), mw.AttachmentWeights(np.ones(1), -1.0, True, "", "m1", 1.0),
                            [[1.0, 0.0]])
    with pytest.raises(TypeError, match="ModalModel"):
        mw.identify_attachment_weights(P_sys, W, Hm, ports, "m2", 0.5)


SA_GAUGE, SB_GAUGE = 0.7, 1.3


def two_directions():
    """Two copies of the free S, each 'identified' alone (calibrated input at its mass 2,
    rigid mode in the residual: alpha = 1/s^2, alpha_res = total mass 0.8), to be bolted
    at their mass 1 to P's mass 1 and mass 2 - a two-direction port like Str2's."""
    models = [modal_exact(MS, KS, gauge=[g], inputs=[1]) for g in (SA_GAUGE, SB_GAUGE)]
    weights = [mw.AttachmentWeights(alpha=np.array([1 / g ** 2]), alpha_res=0.8, converged=True, message="",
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
    wP = mw.mass_ratio_normalisation(wP, 1.0)           # S's weights are in kg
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
    bad = [weights[0], mw.AttachmentWeights(**{**weights[1].__dict__, "converged": False, "message": "x"})]
    with pytest.raises(ValueError, match="did not converge"):
        cn.predict_directional_connection(P_sys, P_port, models, bad, [[1.0, 0.0]], n_drop=0)
    un = cn.predict_directional_connection(P_sys, P_port, models, bad, [[1.0, 0.0]], check_weights=False, n_drop=0)
    assert np.allclose(np.sort_complex(np.linalg.eigvals(un.joined.A)),
                       np.sort_complex(np.linalg.eigvals(pred.joined.A)))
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
    assert mw.static_port_inertance(models[0], weights[0]) == pytest.approx(
        0.8 * float(models[0].residual[0, 0]) ** 2, rel=1e-14)
    x0 = cn.improvement_start(models, weights, passive=False)
    assert x0[2] == models[0].f[0] and x0[3] == 1.0
    m0, w0 = cn.improvement_variant(models, weights, x0)
    assert [w.alpha_res for w in w0] == pytest.approx([0.8, 0.8], rel=1e-12)
    assert np.array_equal(m0[0].f, models[0].f) and np.array_equal(m0[0].c, models[0].c)
    x = np.array([0.3, 0.5, 1.1 * x0[2], 2.0])
    m1, w1 = cn.improvement_variant(models, weights, x)
    assert [mw.static_port_inertance(m, w) for m, w in zip(m1, w1)] == pytest.approx([0.3, 0.5], rel=1e-12)
    assert m1[0].f[0] == pytest.approx(1.1 * models[0].f[0]) and np.allclose(m1[0].c, 2.0 * models[0].c)
    assert np.array_equal(m1[1].f, models[1].f) and np.array_equal(models[0].c, m0[0].c)   # inputs not mutated
    assert all(w.converged and w.message == "a posteriori" for w in w1)
    neg = [weights[0], mw.AttachmentWeights(**{**weights[1].__dict__, "alpha_res": -0.1})]
    assert cn.improvement_start(models, neg)[1] == 0.0 < -cn.improvement_start(models, neg, passive=False)[1]
    with pytest.raises(ValueError, match="must be 4 finite numbers"):
        cn.improvement_variant(models, weights, [1.0, 2.0])
    with pytest.raises(ValueError, match="sensor must index"):
        mw.static_port_inertance(models[0], weights[0], sensor=5)


def test_residual_spurious_pole_matches_the_connected_model():
    """A residual r in one attachment channel moves the dropped pair to s^2 = -r/G (5.7):
    a spurious undamped mode for r > 0, a real unstable pole for r < 0."""
    from cfs_support import assembly as asm
    from cfs_support.modal import ModalModel
    from cfs_support.systems import smallest_poles

    a = ModalModel(f=[1.0, 2.5], zeta=[1e-3, 1e-3], c=[[1.0, 0.6], [0.8, -0.5]], b=[[1.0, 0.8], [0.6, -0.5]],
                   residual=np.zeros((2, 2)))
    b = ModalModel(f=[1.5, 3.0], zeta=[1e-3, 1e-3], c=[[0.9, 0.4], [0.5, -0.7]], b=[[0.9, 0.5], [0.4, -0.7]],
                   residual=np.zeros((2, 2)))
    port = asm.Port(inputs=(1,), outputs=(1,))
    G = cn.static_port_compliance(a, 1, 1) + cn.static_port_compliance(b, 1, 1)
    assert G == pytest.approx(0.8 ** 2 / 1.0 + 0.5 ** 2 / 2.5 ** 2 + 0.5 ** 2 / 1.5 ** 2 + 0.7 ** 2 / 3.0 ** 2,
                              rel=1e-14)
    for r in (1e-4, -1e-4):
        a_r = a.copy()
        a_r.residual[1, 1] = r
        low = smallest_poles(asm.connect(a_r.to_statespace(), b.to_statespace(), port, port), 2)
        s = cn.residual_spurious_pole(r, G)
        # small-s expansion: relative error of order |s|^2 / f_1^2 ~ 1e-4
        assert np.max(np.abs(low)) == pytest.approx(abs(s), rel=1e-2)
        assert (np.max(low.real) > 0) == (r < 0)
    assert cn.residual_spurious_pole(-4.0, 1.0) == pytest.approx(2.0)
    assert cn.residual_spurious_pole(4.0, 1.0) == pytest.approx(2.0j)
    with pytest.raises(ValueError, match="nonzero compliance"):
        cn.residual_spurious_pole(1.0, 0.0)
    with pytest.raises(ValueError, match="out of range"):
        cn.static_port_compliance(a, 2, 0)


def test_shifted_mode_picks_the_moved_mode():
    # a mass lowers 10 rad/s to 8: the lowest modified frequency above 5 (not the pendulum at 3)
    assert cn.shifted_mode([3.0, 8.0, 20.0], 10.0) == 8.0
    # nothing above half the original: the highest modified frequency
    assert cn.shifted_mode([1.0, 2.0], 10.0) == 2.0
    assert cn.shifted_mode([3.0, 8.0], 10.0, min_ratio=0.9) == 8.0
    with pytest.raises(ValueError, match="non-empty"):
        cn.shifted_mode([], 10.0)
    with pytest.raises(ValueError, match="min_ratio"):
        cn.shifted_mode([1.0], 10.0, min_ratio=0.0)


def test_match_modes_breaks_exact_ties_toward_the_closest_pair():
    """Notebook 05b, Case 2: predicted 10.2557 and 11.0884 rad/s for the truth modes 4.6792 and
    10.2264.  Both pairings have the same total |log ratio| (an exact tie), so round-off used to
    pick one (1.3697 / 0.0029 under Haswell kernels, 1.1918 / 0.0843 under Sandybridge); the
    clean 0.29 % match is kept for any perturbation of the inputs at the 1e-13 level."""
    p0, r0 = np.array([10.2557, 11.0884]), np.array([4.6792, 10.2264])
    rng = np.random.default_rng(0)
    for _ in range(20):
        p = p0 * (1 + 1e-13 * rng.standard_normal(2))
        r = r0 * (1 + 1e-13 * rng.standard_normal(2))
        pairs, err = cn.match_modes(p, r)
        assert pairs == [(1, 0), (0, 1)]
        assert np.allclose(err, [11.0884 / 4.6792 - 1, 10.2557 / 10.2264 - 1], rtol=1e-9)
    # not a tie: the minimum total still decides
    assert cn.match_modes([4.0, 11.0], [4.2, 10.0])[0] == [(0, 0), (1, 1)]
